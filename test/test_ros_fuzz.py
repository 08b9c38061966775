# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
A seeded fuzz of the planner node's ROS inputs (the fast subset of scripts/fuzz_ros.py).

One PlannerNode and one client on a private rclpy Context (ROS domain reserved with
domain_coordinator) get a few hundred hostile and valid messages, one at a time
(test/ros_fuzzkit.py).  The node must never raise, never report INTERNAL_ERROR, answer
every goal, publish only Paths that verify on a terrain rebuilt from its map, and
still plan a valid goal at the end.
"""

import os
import threading

import domain_coordinator
import rclpy
from rclpy.context import Context
from ros_fuzzkit import FuzzRun

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

MESSAGES = 300
SEED = 11


def test_hostile_messages_never_break_the_node_nor_give_a_wrong_success():
    with domain_coordinator.domain_id() as domain:
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        run = FuzzRun(context, SEED)
        try:
            for _ in range(MESSAGES):
                run.step()
            alive = run.alive()
            report = run.report(alive)
        finally:
            run.close()
    assert not any(t.is_alive() for t in run.threads), 'a spin thread outlived the test'
    assert not any(t.name.startswith('agwo_plan_') for t in threading.enumerate())
    assert report['exceptions'] == 0, report['exception_details']
    assert report['wrong_successes'] == 0, report['wrong_success_details']
    assert report['node_alive']
    codes = report['statuses_by_code']
    for code in ('failed:INVALID_MAP', 'failed:INVALID_GOAL', 'failed:TF_ERROR',
                 'succeeded:OK'):
        assert codes.get(code, 0) > 0, (code, codes)
    assert not any(code.endswith('INTERNAL_ERROR') for code in codes)
    assert report['paths_published'] >= 1
    assert report['goals_answered'] == report['by_topic']['goal']
    groups = {label.split(':')[0] for label in report['labels']}
    assert {'map', 'image', 'goal', 'start', 'odom'} <= groups, groups
    print(f'\nfuzz: {report["messages"]} messages, {report["paths_published"]} paths, '
          f'max goal -> answer {report["max_goal_to_answer_s"]} s, codes {codes}')
