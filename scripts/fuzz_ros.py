# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Fuzz the planner node with seeded hostile ROS messages and print the counts.

One PlannerNode in this process (a private rclpy Context on a reserved ROS domain)
gets ``--n`` messages from test/ros_fuzzkit.py (hostile OccupancyGrids, Images,
goals, starts, Odometry, and valid ones in between), one at a time.  Prints (with
``--json`` as JSON): messages, final statuses by state:code, exceptions in the node
(callbacks that raised, goals never answered, INTERNAL_ERROR statuses: must be 0),
whether the node is alive at the end (answers a parameter get and plans a valid goal),
the longest goal -> final status time, wrong successes (a published Path that fails
the verifier on a terrain rebuilt from the node's map: must be 0) and the peak RSS.
Exit status 1 if an exception, a wrong success or a dead node was seen.

    nice -n 10 .venv/bin/python scripts/fuzz_ros.py --n 1000 --seed 1 --json
"""

import argparse
import json
import os
from pathlib import Path
import sys
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))

import domain_coordinator  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from ros_fuzzkit import FuzzRun  # noqa: E402


def main(argv=None):
    """
    Run the fuzz and print its counts.

    Parameters
    ----------
    argv : list of str, optional
        Command line; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 if clean, 1 on exceptions, wrong successes or a dead node, 2 on bad arguments.

    """
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--n', type=int, default=1000, help='messages to send')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--json', action='store_true', help='print JSON')
    args = parser.parse_args(argv)
    if args.n < 1:
        print('fuzz_ros: --n must be >= 1', file=sys.stderr)
        return 2
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    t0 = time.monotonic()
    with domain_coordinator.domain_id() as domain:
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        run = FuzzRun(context, args.seed)
        try:
            for _ in range(args.n):
                run.step()
            alive = run.alive()
            report = run.report(alive)
        finally:
            run.close()
    report.update(seed=args.seed, wall_time_s=round(time.monotonic() - t0, 1))
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for key, value in report.items():
            print(f'{key}: {value}')
    bad = report['exceptions'] or report['wrong_successes'] or not report['node_alive']
    return 1 if bad else 0


if __name__ == '__main__':
    raise SystemExit(main())
