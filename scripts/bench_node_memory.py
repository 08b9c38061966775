# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Memory of the planner node over many goals on large, changing maps.

Runs a PlannerNode in this process (one private rclpy Context and ROS domain), cycles
``--maps`` different ``--size`` x ``--size`` elevation OccupancyGrids (25 M cells by
default; the next one is published on ``map`` every ``--goals-per-map`` goals) and
sends ``--goals`` goals, each waited for until its final status.  Prints JSON: the
resident set size after the first goal and after the last, their ratio (target <= 1.5:
the node must not keep a terrain copy per goal), the peak RSS, the final status counts
and timings, and the RSS every 10 goals.

Example (10-20 minutes on 2 shared cores)::

    nice -n 10 .venv/bin/python scripts/bench_node_memory.py --goals 100
"""

import argparse
import array
import collections
import json
import os
from pathlib import Path
import sys
import threading
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))

from agwo_planner.ros.conversions import heights_to_occupancy_grid  # noqa: E402
from agwo_planner.ros.planner_node import PlannerNode, STATUS_QOS  # noqa: E402
import domain_coordinator  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_fuzzkit import rss_mb, spin_in_threads  # noqa: E402
from std_msgs.msg import String  # noqa: E402

MAP_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
FINAL = ('succeeded', 'failed', 'cancelled')


def make_map(size, resolution, variant):
    """
    Return an elevation OccupancyGrid of smooth hills, different for every variant.

    Parameters
    ----------
    size : int
        Cells per side.
    resolution : float
        Cell size in metres.
    variant : int
        Seed of the hill positions.

    Returns
    -------
    nav_msgs.msg.OccupancyGrid
        The map (values 0..100, 10 m per step).

    """
    rng = np.random.default_rng(variant)
    axis = (np.arange(size, dtype=np.float32) + 0.5) / size
    heights = np.zeros((size, size), np.float32)
    for cx, cy, h in zip(*rng.uniform(0.2, 0.8, (2, 4)), rng.uniform(20.0, 60.0, 4)):
        heights += h * np.exp(-((axis[None, :] - cx) / 0.15) ** 2) * \
            np.exp(-((axis[:, None] - cy) / 0.15) ** 2)
    msg = heights_to_occupancy_grid(np.zeros((2, 2)), resolution=resolution, origin_x=0.0,
                                    origin_y=0.0, scale_m=10.0)
    msg.info.width = msg.info.height = size
    values = np.clip(np.ceil(heights), 0, 100).astype(np.int8)
    msg.data = array.array('b', values.tobytes())
    return msg


def main(argv=None):
    """
    Run the benchmark and print its JSON.

    Parameters
    ----------
    argv : list of str, optional
        Command line; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0, or 2 on a bad argument.

    """
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--goals', type=int, default=100)
    parser.add_argument('--size', type=int, default=5000, help='cells per map side')
    parser.add_argument('--resolution', type=float, default=2.0, help='cell size (m)')
    parser.add_argument('--maps', type=int, default=3, help='different maps cycled')
    parser.add_argument('--goals-per-map', type=int, default=5, help='goals before the '
                        'next map is published')
    parser.add_argument('--budget', type=float, default=3.0, help='time_budget_s per plan')
    parser.add_argument('--timeout', type=float, default=120.0, help='per goal (s)')
    args = parser.parse_args(argv)
    if min(args.goals, args.maps, args.goals_per_map) < 1 or args.size < 2 or \
            args.resolution <= 0:
        print('bench_node_memory: --goals, --maps, --goals-per-map >= 1, --size >= 2, '
              '--resolution > 0',
              file=sys.stderr)
        return 2
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    maps = [make_map(args.size, args.resolution, k) for k in range(args.maps)]
    extent = args.size * args.resolution
    with domain_coordinator.domain_id() as domain:
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        node = PlannerNode(context=context, parameter_overrides=[
            Parameter('pop_size', value=10), Parameter('max_iter', value=30),
            Parameter('time_budget_s', value=args.budget), Parameter('seed', value=1),
            Parameter('start_x', value=0.05 * extent), Parameter('start_y', value=0.05 * extent),
            Parameter('replan_on_map_update', value=False),
            Parameter('map_mode', value='elevation')])
        client = rclpy.create_node('bench_node_memory', context=context)
        finals = []
        changed = threading.Condition()

        def on_status(msg):
            status = json.loads(msg.data)
            if status['state'] in FINAL:
                with changed:
                    finals.append(status)
                    changed.notify_all()

        client.create_subscription(String, '/agwo_planner/status', on_status, STATUS_QOS)
        map_pub = client.create_publisher(OccupancyGrid, 'map', MAP_QOS)
        goal_pub = client.create_publisher(PoseStamped, 'goal_pose', 10)
        stop = spin_in_threads(context, (node, client))
        out = {'goals': args.goals, 'map_cells': args.size ** 2, 'maps': args.maps,
               'goals_per_map': args.goals_per_map, 'map_changes': 0}
        try:
            deadline = time.monotonic() + 10.0
            while goal_pub.get_subscription_count() == 0 or map_pub.get_subscription_count() == 0:
                if time.monotonic() > deadline:
                    raise RuntimeError('the planner node did not subscribe')
                time.sleep(0.01)
            codes = collections.Counter()
            times = []
            for k in range(args.goals):
                version = node.terrain_inputs.versions
                change = k % args.goals_per_map == 0
                if change:
                    map_pub.publish(maps[(k // args.goals_per_map) % args.maps])
                    out['map_changes'] += 1
                # a map equal to the held one is ignored, so wait only when it changes
                if change and (args.maps > 1 or k == 0):
                    limit = time.monotonic() + args.timeout
                    while node.terrain_inputs.versions == version:
                        if time.monotonic() > limit:
                            raise RuntimeError(f'map {k % args.maps} was not taken: '
                                               f'{node.status}')
                        time.sleep(0.01)
                goal = PoseStamped()
                goal.header.frame_id = 'map'
                goal.pose.position.x = goal.pose.position.y = (0.6 + 0.3 * (k % 2)) * extent
                count = len(finals)
                t0 = time.monotonic()
                goal_pub.publish(goal)
                with changed:
                    if not changed.wait_for(lambda: len(finals) > count, args.timeout):
                        raise RuntimeError(f'goal {k + 1}: no final status in {args.timeout} s')
                times.append(time.monotonic() - t0)
                codes[finals[-1]['code']] += 1
                if k == 0:
                    out['rss_after_first_mb'] = round(rss_mb(), 1)
                if (k + 1) % 10 == 0:
                    out.setdefault('rss_every_10_goals_mb', []).append(round(rss_mb(), 1))
            out['rss_after_last_mb'] = round(rss_mb(), 1)
            out['ratio'] = round(out['rss_after_last_mb'] / out['rss_after_first_mb'], 3)
            out['target_ratio'] = 1.5
            out['peak_rss_mb'] = round(rss_mb('VmHWM'), 1)
            out['codes'] = dict(codes)
            out['goal_to_answer_s'] = {'median': round(float(np.median(times)), 3),
                                       'max': round(float(np.max(times)), 3)}
        finally:
            stop()
    print(json.dumps(out, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
