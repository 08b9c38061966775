# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""SIGINT or SIGTERM on ``planner_node`` run as a process, while it plans: a clean exit 0."""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from bridge_world import wait_for
import domain_coordinator
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

ROOT = Path(__file__).resolve().parents[1]
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _map():
    msg = OccupancyGrid()
    msg.header.frame_id = 'map'
    msg.info.width, msg.info.height, msg.info.resolution = 30, 20, 20.0
    msg.info.origin.orientation.w = 1.0
    msg.data = np.zeros(600, np.int8).tobytes()
    return msg


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_stop_signal_while_planning_exits_zero_without_hanging_threads(signum):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    with domain_coordinator.domain_id() as domain:
        env['ROS_DOMAIN_ID'] = str(domain)
        proc = subprocess.Popen(
            [sys.executable, '-m', 'agwo_planner.ros.planner_node', '--ros-args',
             '--params-file', str(ROOT / 'config' / 'planner.yaml'),
             '-p', 'pop_size:=20', '-p', 'max_iter:=10000000', '-p', 'time_budget_s:=60.0',
             '-p', 'start_x:=30.0', '-p', 'start_y:=30.0'],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        node = rclpy.create_node('sigint_tester', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spin = threading.Thread(target=executor.spin)
        spin.start()
        states = []
        try:
            node.create_subscription(String, '/agwo_planner/status',
                                     lambda m: states.append(json.loads(m.data)['state']),
                                     LATCHED)
            map_pub = node.create_publisher(OccupancyGrid, 'map', LATCHED)
            goal_pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
            deadline = time.monotonic() + 20.0
            while not states and time.monotonic() < deadline and proc.poll() is None:
                time.sleep(0.02)
            assert states == ['idle'], 'the node did not come up'
            map_pub.publish(_map())
            goal = PoseStamped()
            goal.header.frame_id = 'map'
            goal.pose.position.x, goal.pose.position.y = 500.0, 300.0
            while goal_pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                time.sleep(0.02)
            time.sleep(0.3)                      # the latched map reaches the node first
            goal_pub.publish(goal)
            while states[-1] != 'planning' and time.monotonic() < deadline:
                time.sleep(0.02)
            assert states[-1] == 'planning', states
            time.sleep(0.3)
            t0 = time.monotonic()
            proc.send_signal(signum)
            try:
                out, err = proc.communicate(timeout=15.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                out, err = proc.communicate()
                raise AssertionError(f'planner_node hangs after {signum.name}:\n{err}')
            elapsed = time.monotonic() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
            executor.shutdown()
            node.destroy_node()
            rclpy.shutdown(context=context)
            spin.join()
    assert proc.returncode == 0, err
    assert 'pop 20 x 10000000 it, budget 60.0 s' in err       # params file + overrides
    for bad in ('Traceback', 'threads still alive', 'terminate called', 'did not stop',
                'Failed to publish'):
        assert bad not in err, err
    assert elapsed < 5.0
    print(f'\n{signum.name} -> exit 0 in {elapsed * 1e3:.0f} ms while planning')


@pytest.mark.parametrize('node_class', ['PlannerNode', 'MissionBridgeNode'])
def test_a_destroyed_node_leaves_the_graph_while_python_still_holds_it(node_class):
    # rclpy 7.1 kept a destroyed lifecycle node and its ~/change_state in the graph until
    # the object was garbage-collected; a restarted node of the same name then shared it
    from agwo_planner.ros.mission_bridge_node import MissionBridgeNode
    from agwo_planner.ros.planner_node import PlannerNode

    classes = {'PlannerNode': PlannerNode, 'MissionBridgeNode': MissionBridgeNode}
    with domain_coordinator.domain_id() as domain:
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        probe = rclpy.create_node('graph_probe', context=context)
        node = classes[node_class](context=context)
        name = node.get_fully_qualified_name()

        def in_graph():
            services = {n for n, _ in probe.get_service_names_and_types()}
            return name in probe.get_fully_qualified_node_names(), \
                f'{name}/change_state' in services

        try:
            assert wait_for(lambda: in_graph() == (True, True), 10.0), in_graph()
            node.destroy_node()
            assert wait_for(lambda: in_graph() == (False, False), 10.0), in_graph()
            assert node is not None              # still referenced: not collected
        finally:
            probe.destroy_node()
            rclpy.shutdown(context=context)
