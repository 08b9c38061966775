# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Goal -> Path time and executor responsiveness for a goal at z = 1e6 m (no ceiling).

A PlannerNode in this process (private rclpy Context, reserved ROS domain) gets a flat
``--size`` x ``--size`` map of ``--cell`` m cells and a goal near the far corner at
``--z`` metres: a ~1000 km climb whose dense verified path has ~1e5-1e6 samples.
While it plans, a client calls ``get_parameters`` back to back.  Prints JSON: goal ->
Path seconds, the plan's own runtime, the number of poses of the Path, the number of
parameter gets and the slowest one (``null`` answers did not come within
``--get-timeout`` seconds).

    nice -n 10 .venv/bin/python scripts/bench_node_huge_goal.py
"""

import argparse
import json
import os
from pathlib import Path as FilePath
import sys
import threading
import time

sys.path.insert(0, str(FilePath(__file__).resolve().parents[1] / 'test'))

from agwo_planner.ros.conversions import heights_to_occupancy_grid  # noqa: E402
from agwo_planner.ros.planner_node import LATCHED, PlannerNode, STATUS_QOS  # noqa: E402
import domain_coordinator  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import OccupancyGrid, Path  # noqa: E402
import numpy as np  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from ros_fuzzkit import spin_in_threads  # noqa: E402
from std_msgs.msg import String  # noqa: E402


def main(argv=None):
    """
    Run the measurement and print its JSON.

    Parameters
    ----------
    argv : list of str, optional
        Command line; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0.

    """
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--size', type=int, default=100, help='cells per map side')
    parser.add_argument('--cell', type=float, default=10.0, help='cell size (m)')
    parser.add_argument('--z', type=float, default=1.0e6, help='goal altitude (m)')
    parser.add_argument('--get-timeout', type=float, default=30.0)
    parser.add_argument('--timeout', type=float, default=300.0, help='goal -> Path limit (s)')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    with domain_coordinator.domain_id() as domain:
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        node = PlannerNode(context=context, parameter_overrides=[
            Parameter('pop_size', value=20), Parameter('max_iter', value=60),
            Parameter('seed', value=3), Parameter('time_budget_s', value=10.0),
            Parameter('start_x', value=2.0 * args.cell),
            Parameter('start_y', value=2.0 * args.cell), Parameter('map_mode', value='elevation')])
        client = rclpy.create_node('bench_huge_goal', context=context)
        paths, finals = [], []
        arrived = threading.Event()

        def on_path(msg):
            paths.append((time.monotonic(), len(msg.poses)))
            arrived.set()

        def on_status(msg):
            status = json.loads(msg.data)
            if status['state'] in ('succeeded', 'failed', 'cancelled'):
                finals.append(status)

        client.create_subscription(Path, 'plan', on_path, 1)
        client.create_subscription(String, '/agwo_planner/status', on_status, STATUS_QOS)
        map_pub = client.create_publisher(OccupancyGrid, 'map', LATCHED)
        goal_pub = client.create_publisher(PoseStamped, 'goal_pose', 10)
        getter = client.create_client(GetParameters, '/agwo_planner/get_parameters')
        stop = spin_in_threads(context, (node, client))
        try:
            getter.wait_for_service(timeout_sec=10.0)
            map_pub.publish(heights_to_occupancy_grid(
                np.zeros((args.size, args.size)), resolution=args.cell, origin_x=0.0,
                origin_y=0.0, scale_m=1.0))
            deadline = time.monotonic() + 10.0
            while not node.inputs['map'] and time.monotonic() < deadline:
                time.sleep(0.01)
            goal = PoseStamped()
            goal.header.frame_id = 'map'
            goal.pose.position.x = goal.pose.position.y = (args.size - 5) * args.cell
            goal.pose.position.z = args.z
            t0 = time.monotonic()
            goal_pub.publish(goal)
            gets = []
            while not arrived.is_set() and time.monotonic() - t0 < args.timeout:
                done = threading.Event()
                t = time.monotonic()
                future = getter.call_async(GetParameters.Request(names=['pop_size']))
                future.add_done_callback(lambda _, done=done: done.set())
                gets.append(time.monotonic() - t if done.wait(args.get_timeout) else None)
            arrived.wait(max(0.0, args.timeout - (time.monotonic() - t0)))
            answered = [g for g in gets if g is not None]
            out = {'goal_z_m': args.z, 'map': f'{args.size} x {args.size} x {args.cell:g} m',
                   'goal_to_path_s': round(paths[0][0] - t0, 3) if paths else None,
                   'poses': paths[0][1] if paths else None,
                   'plan_runtime_s': finals[-1]['runtime_s'] if finals else None,
                   'length_m': finals[-1].get('length_m') if finals else None,
                   'state': finals[-1]['state'] if finals else None,
                   'parameter_gets': len(gets), 'unanswered_gets': len(gets) - len(answered),
                   'max_parameter_get_s': round(max(answered), 3) if answered else None}
        finally:
            stop()
    print(json.dumps(out, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
