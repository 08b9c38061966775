# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The planner's ROS interface as a nav2 user meets it: ~/get_plan, map_server maps, namespaces.

A client node calls ``nav_msgs/srv/GetPlan`` on ``/agwo_planner/get_plan`` after
publishing a map_server-style OccupancyGrid (-1 / 0 / 100, 100 m x 100 m of 0.5 m
cells) with the planner on its default parameters.  Tests wait on events (service
futures, statuses), never a fixed time.
"""

import time

from agwo_planner.codes import Code
from agwo_planner.planning.verify import verify_path
from agwo_planner.ros.planner_node import NODE_NAME, PlannerNode
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetPlan
import numpy as np
import pytest
from rclpy.parameter import Parameter
from test_ros_node import _points, Harness, ROOT, wait_for
from test_ros_plan_job import _truth, ENCLOSED, GOAL, N, nav2_values, RES, START
import yaml

SERVICE = f'/{NODE_NAME}/get_plan'


@pytest.fixture
def ros():
    import domain_coordinator
    import rclpy
    from rclpy.context import Context

    with domain_coordinator.domain_id() as domain:
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        harness = Harness(context)
        try:
            yield harness
        finally:
            harness.close()


def _start_defaults(ros, params=None):
    """Start the planner with its declared defaults (no test overrides)."""
    overrides = [Parameter(k, value=v) for k, v in (params or {}).items()]
    ros.planner = PlannerNode(context=ros.context, parameter_overrides=overrides)
    ros._spin(ros.planner)
    ros.wait_connected()
    return ros.planner


def _nav2_map():
    """Return the grid as nav2's map_server publishes it (trinary, origin at 0, 0)."""
    msg = OccupancyGrid()
    msg.header.frame_id = 'map'
    msg.info.resolution = RES
    msg.info.width = msg.info.height = N
    msg.info.origin.orientation.w = 1.0
    msg.data = nav2_values().tobytes()
    return msg


def _pose(xyz, frame_id='map'):
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = xyz
    msg.pose.orientation.w = 1.0
    return msg


def _get_plan(ros, goal, start=START, timeout=30.0):
    request = GetPlan.Request()
    request.goal = _pose(goal)
    if start is not None:
        request.start = _pose(start)
    response, _ = ros.call(GetPlan, SERVICE, request, timeout=timeout)
    return response.plan


def test_get_plan_on_a_map_server_grid_with_default_parameters(ros):
    node = _start_defaults(ros)
    assert node.get_parameter('map_mode').value == 'auto'
    ros.publish_map(_nav2_map())
    assert wait_for(lambda: node.inputs['map'], 5.0)
    plan = _get_plan(ros, GOAL)
    pts = _points(plan)
    assert plan.header.frame_id == 'map' and len(pts) >= 2
    np.testing.assert_allclose(pts[0], [10.0, 50.0, 5.0], atol=1e-6)
    np.testing.assert_allclose(pts[-1], [90.0, 50.0, 5.0], atol=1e-6)
    assert pts[:, 2].max() < 15.0                               # metre scale, below the walls
    assert verify_path(_truth(15.0), pts, d_t_min=2.0).ok
    done = ros.wait_status(lambda s: s['state'] == 'succeeded')
    assert done['goal_id'] == 1 and done['code'] == 'OK' and done['nav2_error_code'] == 0
    assert done['goal_source'] == 'get_plan' and done['map_mode'] == 'occupancy'
    assert done['poses'] == len(pts)
    # the same Path went out on the plan topic; its stamp names it in the goal's status
    assert wait_for(lambda: ros.paths, 5.0)
    np.testing.assert_allclose(_points(ros.paths[-1][1]), pts)
    stamp = ros.paths[-1][1].header.stamp
    assert done['path_stamp'] == [stamp.sec, stamp.nanosec] == [plan.header.stamp.sec,
                                                                plan.header.stamp.nanosec]

    # an enclosed goal: an empty Path, the code in the goal's status
    since = len(ros.statuses)
    plan = _get_plan(ros, ENCLOSED)
    assert plan.poses == [] and plan.header.frame_id == 'map'
    failed = ros.wait_status(lambda s: s['goal_id'] == 2 and s['state'] == 'failed',
                             since=since)
    assert failed['code'] == Code.NO_ROUTE and failed['nav2_error_code'] == 208
    assert 'cut off from the start' in failed['reason']


def test_a_new_goal_preempts_a_get_plan_request_which_gets_an_empty_path(ros):
    node = _start_defaults(ros, {'max_iter': 10_000_000, 'time_budget_s': 20.0,
                                 'start_x': START[0], 'start_y': START[1]})
    ros.publish_map(_nav2_map())
    assert wait_for(lambda: node.inputs['map'], 5.0)
    client = ros.client.create_client(GetPlan, SERVICE)
    assert client.wait_for_service(timeout_sec=5.0)
    request = GetPlan.Request(goal=_pose(GOAL), start=_pose(START))
    future = client.call_async(request)
    ros.wait_status(lambda s: s['state'] == 'planning' and s['goal_id'] == 1, timeout=10.0)
    node.set_parameters([Parameter('max_iter', value=50)])
    t0 = time.monotonic()
    ros.goal_pub.publish(_pose((90.0, 40.0, 0.0)))              # a topic goal preempts it
    assert wait_for(future.done, 10.0), 'the preempted request was not answered'
    assert future.result().plan.poses == [], 'a preempted request gets an empty Path'
    latency = time.monotonic() - t0
    cancelled = ros.wait_status(lambda s: s['goal_id'] == 1 and s['state'] == 'cancelled')
    assert cancelled['code'] == 'CANCELLED' and cancelled['reason'] == 'preempted by goal 2'
    assert ros.wait_status(lambda s: s['goal_id'] == 2 and s['state'] == 'succeeded',
                           timeout=20.0)['goal_source'] == 'goal_pose'
    ros.client.destroy_client(client)
    print(f'\npreempted get_plan answered {latency * 1e3:.0f} ms after the new goal')


def _namespaced_file(tmp_path, key):
    data = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    values = data['/**']['ros__parameters']
    values['pop_size'] = 24                           # not the default (30)
    path = tmp_path / f'planner_{key.strip("/*") or "any"}.yaml'
    path.write_text(yaml.safe_dump({key: {'ros__parameters': values}}))
    return str(path)


def test_a_namespaced_node_reads_the_params_file(ros, tmp_path):
    assert list(yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())) == ['/**']
    args = ['--ros-args', '-r', '__ns:=/uav1', '--params-file']
    node = PlannerNode(context=ros.context, cli_args=args + [_namespaced_file(tmp_path, '/**')])
    try:
        assert node.get_namespace() == '/uav1' and node.lifecycle_state == 'active'
        assert node.get_parameter('pop_size').value == 24
        assert node.settings.planner.pop_size == 24
    finally:
        node.destroy_node()
    # the old key (the node name) silently misses a namespaced node: the reason for '/**'
    old = PlannerNode(context=ros.context,
                      cli_args=args + [_namespaced_file(tmp_path, NODE_NAME)])
    try:
        assert old.get_parameter('pop_size').value == 30
    finally:
        old.destroy_node()


def test_node_logic_runs_without_spinning(ros):
    """Drive the node's callbacks by hand: no executor, the worker joined, events drained."""
    node = PlannerNode('unspun', context=ros.context, parameter_overrides=[
        Parameter('start_x', value=START[0]), Parameter('start_y', value=START[1])])
    try:
        assert node.lifecycle_state == 'active'
        node._on_map(_nav2_map())
        assert node.terrain_inputs.versions == (1, None, None)
        node._on_goal(_pose(GOAL))
        node._runner.current.thread.join(30.0)
        node._on_worker_events()                  # what the guard condition's callback does
        assert node.status['state'] == 'succeeded' and node.status['goal_id'] == 1
        assert node.statistics['succeeded'] == 1
        # the GetPlan coroutine: runs up to its await, is answered by the drained result
        request = GetPlan.Request(goal=_pose(ENCLOSED))
        coroutine = node._on_get_plan(request, GetPlan.Response())
        coroutine.send(None)
        assert node.status['state'] == 'planning' and node.status['goal_id'] == 2
        node._runner.current.thread.join(30.0)
        node._on_worker_events()
        with pytest.raises(StopIteration) as answered:
            coroutine.send(None)
        assert answered.value.value.plan.poses == []
        assert node.status['code'] == 'NO_ROUTE' and node.status['goal_id'] == 2
    finally:
        node.destroy_node()
