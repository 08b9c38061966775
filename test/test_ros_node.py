# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
End-to-end tests of the planner node with real rclpy.

Each test gets a private rclpy Context on a ROS domain reserved with
domain_coordinator (discovery limited to localhost); the planner node and a client
node spin in their own MultiThreadedExecutors on threads.  Teardown order (avoids the
rc=134 abort): executors shut down -> nodes destroyed -> context shut down -> spin
threads joined.
"""

import json
import math
import os
from pathlib import Path as FilePath
import threading
import time

from agwo_planner.env.model import Environment, Grid
from agwo_planner.planning.verify import verify_path
from agwo_planner.ros.conversions import array_to_image, heights_to_occupancy_grid
from agwo_planner.ros.planner_node import LATCHED, NODE_NAME, PlannerNode, STATUS_QOS
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import domain_coordinator
from geometry_msgs.msg import PoseStamped
from lifecycle_msgs.srv import ChangeState
from nav_msgs.msg import OccupancyGrid, Odometry, Path
import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin
from rcl_interfaces.srv import GetParameters, SetParameters
import rclpy
from rclpy.context import Context
from rclpy.exceptions import InvalidHandle
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

ROOT = FilePath(__file__).resolve().parents[1]
DIAG_NAME = f'{NODE_NAME}: planner'

# A 40 x 30 map of 25 m cells (nodes at 12.5 .. 987.5 x 12.5 .. 737.5), 1 m per value step,
# with a 50 m hill in the middle.
CELL = 25.0
NX, NY = 40, 30
ORIGIN = (0.0, 0.0)
START = (60.0, 60.0)
GOAL = (900.0, 680.0)
AGL = 30.0
FAST = {'pop_size': 20, 'max_iter': 60, 'seed': 3, 'time_budget_s': 2.0,
        'default_altitude_agl_m': AGL, 'elevation_scale_m': 1.0, 'start_x': START[0],
        'start_y': START[1], 'map_mode': 'elevation'}
# A plan that runs until its time budget (for preemption, cancel and responsiveness tests).
SLOW = {'max_iter': 10_000_000, 'time_budget_s': 2.0}
# Walls up to the ceiling make the search harder: a larger budget for those maps.
WALLS = {'pop_size': 30, 'max_iter': 100}


def _hill_heights():
    xs = ORIGIN[0] + CELL * (np.arange(NX) + 0.5)
    ys = ORIGIN[1] + CELL * (np.arange(NY) + 0.5)
    gx, gy = np.meshgrid(xs, ys)
    return np.round(50.0 * np.exp(-((gx - 500.0) / 150.0) ** 2 - ((gy - 380.0) / 150.0) ** 2))


def _map_msg(heights, *, unknown=None, frame_id='map'):
    msg = heights_to_occupancy_grid(heights, resolution=CELL, origin_x=ORIGIN[0],
                                    origin_y=ORIGIN[1], scale_m=1.0, blocked=unknown,
                                    frame_id=frame_id)
    return msg


def _environment(heights, blocked=None, wall=None):
    """Rebuild the planning terrain independently of the node (cell centres = nodes)."""
    h = np.array(heights, dtype=float)
    if blocked is not None:
        h[blocked] = wall
    return Environment.from_dem(Grid(h, ORIGIN[0] + CELL / 2, ORIGIN[1] + CELL / 2, CELL, CELL))


def _points(path_msg):
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in path_msg.poses])


class Harness:
    """A private context with the planner node, a client node and helpers."""

    def __init__(self, context):
        self.context = context
        self.planner = None
        self.closing = False
        self.executors, self.threads = [], []
        self.client = rclpy.create_node('tester', context=context)
        self.service_clients = {}             # (type, name) -> rclpy client, see call()
        self.paths, self.statuses, self.diagnostics, self.markers = [], [], [], []
        self.status_changed = threading.Condition()
        self.all_diagnostics = []
        c = self.client
        c.create_subscription(Path, 'plan', lambda m: self.paths.append((time.monotonic(), m)),
                              10)
        c.create_subscription(String, f'/{NODE_NAME}/status', self._on_status, STATUS_QOS)
        c.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 50)
        c.create_subscription(MarkerArray, f'/{NODE_NAME}/markers',
                              lambda m: self.markers.append(m), LATCHED)
        self.map_pub = c.create_publisher(OccupancyGrid, 'map', LATCHED)
        self.image_pub = c.create_publisher(Image, 'elevation', LATCHED)
        self.goal_pub = c.create_publisher(PoseStamped, 'goal_pose', 10)
        self.start_pub = c.create_publisher(PoseStamped, 'start_pose', 10)
        self.odom_pub = c.create_publisher(Odometry, 'odom', 10)
        self._spin(c)

    def _spin(self, node):
        executor = MultiThreadedExecutor(context=self.context)
        executor.add_node(node)

        def spin():
            try:
                executor.spin()
            except InvalidHandle:
                # rclpy 7.1: MultiThreadedExecutor.shutdown() does not wait for callbacks in
                # flight, whose completion then triggers the destroyed guard condition.
                if not self.closing:
                    raise

        thread = threading.Thread(target=spin, daemon=True)
        thread.start()
        self.executors.append(executor)
        self.threads.append(thread)

    def _on_status(self, msg):
        with self.status_changed:
            self.statuses.append((time.monotonic(), json.loads(msg.data)))
            self.status_changed.notify_all()

    def _on_diagnostics(self, msg):
        for status in msg.status:
            self.all_diagnostics.append(status)
            if status.name == DIAG_NAME:
                self.diagnostics.append((time.monotonic(), status))

    def start_planner(self, params=None, **kwargs):
        overrides = [Parameter(k, value=v) for k, v in {**FAST, **(params or {})}.items()]
        self.planner = PlannerNode(context=self.context, parameter_overrides=overrides,
                                   **kwargs)
        self._spin(self.planner)
        if (params or {}).get('autostart', True):
            self.wait_connected()
        return self.planner

    def wait_connected(self):
        assert wait_for(lambda: self.goal_pub.get_subscription_count() > 0
                        and self.map_pub.get_subscription_count() > 0
                        and self.start_pub.get_subscription_count() > 0
                        and self.client.count_publishers('/plan') > 0, 10.0)

    def publish_map(self, msg):
        count = len(self.statuses)
        self.map_pub.publish(msg)
        return count

    def send_goal(self, x, y, z=0.0, frame_id='map'):
        msg = PoseStamped()
        msg.header.frame_id = frame_id
        msg.header.stamp = self.client.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)
        return time.monotonic()

    def send_start(self, x, y, z):
        msg = PoseStamped()
        msg.header.frame_id = 'map'
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
        self.start_pub.publish(msg)

    def wait_status(self, predicate, since=0, timeout=5.0):
        found = []

        def check():
            found[:] = [s for _, s in self.statuses[since:] if predicate(s)]
            return bool(found)

        with self.status_changed:               # woken by every status, no polling
            assert self.status_changed.wait_for(check, timeout), (
                f'no matching status; got {[s for _, s in self.statuses[since:]]}')
        return found[0]

    def call(self, srv_type, name, request, timeout=5.0):
        # one client per service for the whole test: a new client per call has to be
        # discovered anew each time, which under load took more than the timeout
        client = self.service_clients.get((srv_type, name))
        if client is None:
            client = self.client.create_client(srv_type, name)
            self.service_clients[(srv_type, name)] = client
        assert client.wait_for_service(timeout_sec=timeout), f'{name} not available'
        done = threading.Event()
        t0 = time.monotonic()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        assert done.wait(timeout), f'{name} did not answer'
        return future.result(), time.monotonic() - t0

    def close(self):
        self.closing = True
        for executor in self.executors:
            executor.shutdown()
        if self.planner is not None:
            self.planner.destroy_node()
        self.client.destroy_node()
        rclpy.shutdown(context=self.context)
        for thread in self.threads:
            thread.join(10.0)
            assert not thread.is_alive()


def wait_for(predicate, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.005)
    return bool(predicate())


@pytest.fixture
def ros():
    with domain_coordinator.domain_id() as domain:
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        harness = Harness(context)
        try:
            yield harness
        finally:
            harness.close()
    for thread in threading.enumerate():
        assert not thread.name.startswith('agwo_plan_'), 'a planner worker outlived the node'


def _error_diagnostic_after(ros, t0, code):
    def seen():
        return any(t >= t0 and s.level == DiagnosticStatus.ERROR
                   and {kv.key: kv.value for kv in s.values}.get('code') == code
                   for t, s in ros.diagnostics)
    return wait_for(seen, 3.0)


# ------------------------------------------------------------------------------ tests


def test_map_and_goal_give_a_verified_path_within_the_budget(ros):
    heights = _hill_heights()
    params = {'threats.x': [300.0], 'threats.y': [600.0], 'threats.height': [80.0],
              'threats.sigma': [60.0], 'no_fly.x': [700.0], 'no_fly.y': [200.0],
              'no_fly.radius': [60.0]}
    node = ros.start_planner(params)
    ros.publish_map(_map_msg(heights))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    t0 = ros.send_goal(*GOAL)
    assert wait_for(lambda: ros.paths, FAST['time_budget_s'] + 1.0), 'no path within budget + 1 s'
    latency = ros.paths[0][0] - t0
    path = ros.paths[0][1]
    pts = _points(path)
    assert path.header.frame_id == 'map' and path.header.stamp.sec > 0
    env = Environment.from_dem(
        Grid(heights, CELL / 2, CELL / 2, CELL, CELL), peaks=node._settings.peaks,
        no_fly=node._settings.no_fly)
    report = verify_path(env, pts, d_t_min=10.0)
    assert report.ok, report.reason
    ground = env.terrain.cell_max
    np.testing.assert_allclose(pts[0], [*START, float(ground(*START)) + AGL], atol=1e-6)
    np.testing.assert_allclose(pts[-1], [*GOAL, float(ground(*GOAL)) + AGL], atol=1e-6)
    status = ros.wait_status(lambda s: s['state'] == 'succeeded')
    assert status['code'] == 'OK' and status['cost'] > 0 and status['poses'] == len(pts)
    assert status['goal_id'] == 1 and status['runtime_s'] < FAST['time_budget_s']
    assert wait_for(lambda: any(s.level == DiagnosticStatus.OK and
                                {kv.key: kv.value for kv in s.values}.get('state') ==
                                'succeeded' for _, s in ros.diagnostics), 3.0)
    assert wait_for(lambda: any(len(m.markers) > 3 for m in ros.markers), 3.0)
    markers = [m for m in ros.markers if len(m.markers) > 3][-1].markers
    assert markers[0].action == Marker.DELETEALL
    assert [m.type for m in markers[1:]] == [Marker.LINE_STRIP, Marker.SPHERE_LIST,
                                             Marker.TRIANGLE_LIST, Marker.CYLINDER]
    assert len(markers[1].points) == len(pts) and markers[1].header.frame_id == 'map'
    print(f'\nlatency goal -> Path: {latency * 1e3:.0f} ms (plan {status["runtime_s"]:.3f} s)')


def test_second_goal_mid_plan_preempts_the_first(ros):
    node = ros.start_planner(SLOW)
    ros.publish_map(_map_msg(_hill_heights()))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    ros.send_goal(900.0, 100.0)
    ros.wait_status(lambda s: s['state'] == 'planning' and s['goal_id'] == 1)
    result, _ = ros.call(SetParameters, f'/{NODE_NAME}/set_parameters', SetParameters.Request(
        parameters=[Parameter('max_iter', value=60).to_parameter_msg()]))
    assert result.results[0].successful
    t_second = ros.send_goal(*GOAL)
    assert wait_for(lambda: ros.paths, 3.0)
    # the preempted plan's result has come back to the executor and been dropped
    assert wait_for(lambda: node.statistics['stale_results'] == 1, SLOW['time_budget_s'] + 3.0)
    assert node.statistics['succeeded'] == 1 and len(ros.paths) == 1, \
        'the preempted plan must never be published'
    np.testing.assert_allclose(_points(ros.paths[0][1])[-1][:2], GOAL)
    assert ros.wait_status(lambda s: s['state'] == 'succeeded')['goal_id'] == 2
    history = [(s['state'], s['goal_id']) for s in node.recent_statuses]
    assert history[-4:] == [('planning', 1), ('cancelled', 1), ('planning', 2),
                            ('succeeded', 2)]
    assert node.recent_statuses[-3]['reason'] == 'preempted by goal 2'
    assert node.recent_statuses[-2]['preempted_goal_id'] == 1
    stats = node.statistics
    assert stats['preempted'] == 1 and stats['stale_results'] == 1
    assert stats['last_preempt_latency_ms'] < 1000.0
    print(f'\npreempted plan stopped {stats["last_preempt_latency_ms"]:.1f} ms after the new '
          f'goal; second path {1e3 * (ros.paths[0][0] - t_second):.0f} ms after it')


def test_parameters_and_timers_stay_responsive_while_planning(ros):
    node = ros.start_planner({**SLOW, 'diagnostics_period_s': 0.05})
    ros.publish_map(_map_msg(_hill_heights()))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    ros.send_goal(*GOAL)
    ros.wait_status(lambda s: s['state'] == 'planning')
    t_start = time.monotonic()
    answers = []
    while time.monotonic() - t_start < 1.5:
        result, elapsed = ros.call(GetParameters, f'/{NODE_NAME}/get_parameters',
                                   GetParameters.Request(names=['pop_size', 'frame_id']))
        assert result.values[0].integer_value == FAST['pop_size']
        assert result.values[1].string_value == 'map'
        answers.append(elapsed)
        time.sleep(0.1)
    t_end = time.monotonic()
    assert node.status['state'] == 'planning', 'the plan must still be running'
    stamps = [t for t, _ in ros.diagnostics if t_start <= t <= t_end]
    # 20 Hz diagnostics over a 1.5 s window: a silence of 1 s (20x the period), counted from
    # the window's edges too, fails.  Client-side gaps include the test's own GIL waits; 1 run
    # in 8 here had a 0.6 s stall (node-side too), so the number of messages is not asserted
    # (a loaded CI machine once delivered 4)
    gaps = np.diff([t_start, *stamps, t_end])
    assert len(stamps) >= 2 and gaps.max() < 1.0
    assert max(answers) < 1.0                         # answered while the plan runs
    ros.wait_status(lambda s: s['state'] == 'succeeded', timeout=SLOW['time_budget_s'] + 2.0)
    internal = node.statistics['timer_max_gap_ms']
    assert internal is not None and internal < 1000.0
    print(f'\nwhile planning: {len(stamps)} diagnostics, max gap {gaps.max() * 1e3:.0f} ms '
          f'(node-side timer max gap {internal:.0f} ms); {len(answers)} parameter gets, max '
          f'{max(answers) * 1e3:.0f} ms')


def test_bad_input_is_reported_and_survived(ros):
    heights = _hill_heights()
    ros.start_planner()

    def expect_failure(action, code, reason_part):
        since = len(ros.statuses)
        t0 = time.monotonic()
        action()
        status = ros.wait_status(lambda s: s['state'] == 'failed' and s['code'] == code,
                                 since=since)
        assert reason_part in status['reason'], status['reason']
        assert _error_diagnostic_after(ros, t0, code), f'no ERROR diagnostic for {code}'

    expect_failure(lambda: ros.send_goal(*GOAL), 'NO_MAP', 'no map yet')
    short = _map_msg(heights)
    short.data = short.data[:-1]
    expect_failure(lambda: ros.publish_map(short), 'INVALID_MAP',
                   f'map data has {NX * NY - 1} cells but width x height is {NX} x {NY}')
    for resolution in (0.0, math.nan):
        bad = _map_msg(heights)
        bad.info.resolution = resolution
        expect_failure(lambda: ros.publish_map(bad), 'INVALID_MAP',
                       'resolution must be a finite number > 0')
    rotated = _map_msg(heights)
    rotated.info.origin.orientation.z, rotated.info.origin.orientation.w = 0.5, 0.866
    expect_failure(lambda: ros.publish_map(rotated), 'INVALID_MAP', 'is rotated')
    expect_failure(lambda: ros.publish_map(_map_msg(heights, frame_id='odom')), 'INVALID_MAP',
                   "map frame 'odom' is not the planning frame 'map'")
    expect_failure(lambda: ros.image_pub.publish(array_to_image(np.zeros((5, 5)))),
                   'INVALID_MAP', 'needs a map with the same width and height')
    assert not ros.planner.inputs['map']

    ros.publish_map(_map_msg(heights))
    assert wait_for(lambda: ros.planner.inputs['map'], 5.0)
    expect_failure(lambda: ros.send_goal(*GOAL, frame_id='base_link'), 'TF_ERROR',
                   "goal frame 'base_link' is not the planning frame 'map'")
    expect_failure(lambda: ros.send_goal(2000.0, 300.0, 100.0), 'GOAL_OUTSIDE_MAP',
                   'is outside the map')
    expect_failure(lambda: ros.send_goal(math.nan, 300.0, 100.0), 'INVALID_GOAL',
                   'goal position must be finite')
    expect_failure(lambda: ros.send_goal(500.0, 380.0, 20.0), 'GOAL_OCCUPIED',
                   'below the terrain')
    ros.send_start(60.0, 60.0, -20.0)
    assert wait_for(lambda: ros.planner.inputs['start'] == [60.0, 60.0, -20.0], 3.0)
    expect_failure(lambda: ros.send_goal(*GOAL), 'START_OCCUPIED', 'start at z = -20.0 m')
    ros.send_start(math.nan, 60.0, 40.0)
    assert wait_for(lambda: math.isnan(ros.planner.inputs['start'][0]), 3.0)
    expect_failure(lambda: ros.send_goal(*GOAL), 'INVALID_START',
                   'start_pose position must be finite')
    assert not ros.paths, 'no path may be published for a failed plan'

    ros.send_start(*START, 0.0)
    assert wait_for(lambda: ros.planner.inputs['start'] == [*START, 0.0], 3.0)
    ros.send_goal(*GOAL)
    assert wait_for(lambda: ros.paths, FAST['time_budget_s'] + 1.0)
    assert ros.wait_status(lambda s: s['state'] == 'succeeded')['code'] == 'OK'
    assert wait_for(lambda: ros.diagnostics[-1][1].level == DiagnosticStatus.OK, 3.0)


def test_unknown_and_occupied_cells_are_walls(ros):
    node = ros.start_planner(WALLS)
    flat = np.zeros((NY, NX))
    wall = np.zeros((NY, NX), bool)
    wall[:, 18:21] = True
    wall[2:10, 18:21] = False                       # a gap near the southern edge
    ros.publish_map(_map_msg(flat, unknown=wall))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    ros.send_goal(900.0, 600.0)
    assert wait_for(lambda: ros.paths, FAST['time_budget_s'] + 1.0), ros.statuses[-1]
    pts = _points(ros.paths[-1][1])
    ceiling = 0.0 + node._settings.planner.d_t_max + node._settings.planner.z_margin_m
    assert verify_path(_environment(flat, wall, ceiling), pts, d_t_min=10.0).ok
    assert pts[:, 2].max() <= ceiling
    i = np.floor(pts[:, 0] / CELL).astype(int)
    j = np.floor(pts[:, 1] / CELL).astype(int)
    assert not wall[j, i].any(), 'the path crosses a blocked cell'
    assert (j[(i >= 18) & (i <= 20)] < 10).all(), 'the path must use the gap'
    since = len(ros.statuses)
    ros.send_goal(475.0, 500.0, 40.0)                 # inside the wall
    status = ros.wait_status(lambda s: s['state'] == 'failed', since=since)
    assert status['code'] == 'GOAL_OCCUPIED' and 'unknown or occupied' in status['reason']

    # occupancy mode: values >= occupied_threshold block; here a block on the straight line
    occupancy = np.zeros((NY, NX), np.int8)
    occupancy[11:20, 17:23] = 100
    result = node.set_parameters([Parameter('map_mode', value='occupancy'),
                                  Parameter('elevation_offset_m', value=100.0)])
    assert all(r.successful for r in result)
    msg = _map_msg(flat)
    msg.data = occupancy.tobytes()
    ros.publish_map(msg)
    count = len(ros.paths)
    ros.send_goal(900.0, 600.0)
    assert wait_for(lambda: len(ros.paths) > count, FAST['time_budget_s'] + 1.0)
    pts = _points(ros.paths[-1][1])
    assert pts[0, 2] == pytest.approx(100.0 + AGL)
    i = np.clip(np.floor(pts[:, 0] / CELL).astype(int), 0, NX - 1)
    j = np.clip(np.floor(pts[:, 1] / CELL).astype(int), 0, NY - 1)
    assert not (occupancy[j, i] >= 65).any(), 'the path crosses an occupied cell'


def test_elevation_image_refines_the_map_and_its_nan_cells_block(ros):
    node = ros.start_planner(WALLS)
    heights = _hill_heights()
    precise = heights + 0.4
    precise[:, 18:21] = math.nan
    precise[2:10, 18:21] = 0.4
    ros.publish_map(_map_msg(heights))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    ros.image_pub.publish(array_to_image(precise))
    assert wait_for(lambda: node.inputs['elevation'], 5.0)
    ros.send_goal(900.0, 600.0)
    assert wait_for(lambda: ros.paths, FAST['time_budget_s'] + 1.0), ros.statuses[-1]
    pts = _points(ros.paths[-1][1])
    assert pts[0, 2] == pytest.approx(0.4 + AGL, abs=1e-3)      # image heights, not the map's
    i = np.floor(pts[:, 0] / CELL).astype(int)
    j = np.floor(pts[:, 1] / CELL).astype(int)
    assert not np.isnan(precise[j, i]).any()


def test_map_update_that_blocks_the_path_triggers_a_warm_started_replan(ros):
    node = ros.start_planner({'seed': 5})
    flat = np.zeros((NY, NX))
    ros.publish_map(_map_msg(flat))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    ros.send_goal(*GOAL)
    assert wait_for(lambda: len(ros.paths) == 1, FAST['time_budget_s'] + 1.0)
    ros.wait_status(lambda s: s['state'] == 'succeeded')
    first = _points(ros.paths[0][1])
    ridge = flat.copy()
    ridge[:, 18:22] = 100.0                            # across the whole map, above the path
    assert not verify_path(_environment(ridge), first, d_t_min=10.0).ok
    since = len(ros.statuses)
    ros.publish_map(_map_msg(ridge))
    assert wait_for(lambda: len(ros.paths) == 2, FAST['time_budget_s'] + 1.0)
    second = _points(ros.paths[1][1])
    assert verify_path(_environment(ridge), second, d_t_min=10.0).ok
    done = ros.wait_status(lambda s: s['state'] == 'succeeded', since=since)
    assert done['trigger'] == 'map_update' and done['warm_start'] and done['goal_id'] == 1
    replanning = [s for s in node.recent_statuses if 'unsafe' in s['reason']]
    assert replanning and 'terrain clearance' in replanning[-1]['reason']
    # the same map again is ignored; a change away from the path keeps it (no new Path)
    count = len(node.recent_statuses)
    ros.publish_map(_map_msg(ridge))
    assert wait_for(lambda: node.statistics['inputs_unchanged'] == 1, 5.0)
    assert len(node.recent_statuses) == count
    since = len(ros.statuses)
    ridge[0, 39] = 50.0
    ros.publish_map(_map_msg(ridge))
    kept = ros.wait_status(lambda s: s['state'] == 'succeeded', since=since)
    assert 'still verified' in kept['reason'] and kept['trigger'] == 'map_update'
    # decided in the callback that would have published a Path: none was
    assert node.statistics['succeeded'] == 2 and len(ros.paths) == 2


def test_a_map_changed_during_a_plan_is_checked_before_the_result_is_published(ros):
    node = ros.start_planner({**SLOW, 'time_budget_s': 1.0, 'seed': 5})
    flat = np.zeros((NY, NX))
    ros.publish_map(_map_msg(flat))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    ros.send_goal(*GOAL)
    ros.wait_status(lambda s: s['state'] == 'planning')
    ridge = flat.copy()
    ridge[:, 18:22] = 100.0
    ros.publish_map(_map_msg(ridge))              # the running plan still uses the flat map
    assert wait_for(lambda: ros.paths, 3 * 1.0 + 1.0)
    ros.wait_status(lambda s: s['state'] in ('succeeded', 'failed') and s['goal_id'] == 1)
    assert node.statistics['succeeded'] == 1 and len(ros.paths) == 1, \
        'only the path verified on the newest map is published'
    assert verify_path(_environment(ridge), _points(ros.paths[0][1]), d_t_min=10.0).ok
    reasons = [s['reason'] for s in node.recent_statuses]
    assert any('checking the path of goal 1' in r for r in reasons)
    assert any('unsafe' in r for r in reasons), reasons
    assert node.status['state'] == 'succeeded' and node.status['warm_start']


def test_lifecycle_services_cancel_and_replan(ros):
    node = ros.start_planner({**SLOW, 'autostart': False, 'start_source': 'topic'})
    assert node.status['state'] == 'idle' and not node.inputs['map']

    def transition(label):
        request = ChangeState.Request()
        request.transition.label = label
        result, _ = ros.call(ChangeState, f'/{NODE_NAME}/change_state', request)
        return result.success

    assert transition('configure') and transition('activate')
    ros.wait_connected()
    ros.wait_status(lambda s: s['state'] == 'idle')
    odom = Odometry()
    odom.header.frame_id = 'map'
    odom.pose.pose.position.x, odom.pose.pose.position.y = START
    odom.pose.pose.position.z = 45.0
    ros.publish_map(_map_msg(_hill_heights()))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    assert wait_for(lambda: ros.odom_pub.get_subscription_count() > 0, 5.0)

    def odom_received():                 # odom is subscribed best effort: resend until seen
        ros.odom_pub.publish(odom)
        return wait_for(lambda: node.inputs['start'] == [*START, 45.0], 0.2)

    assert wait_for(odom_received, 5.0)
    ros.send_goal(*GOAL)
    ros.wait_status(lambda s: s['state'] == 'planning')
    result, _ = ros.call(Trigger, f'/{NODE_NAME}/cancel', Trigger.Request())
    assert result.success and 'goal 1' in result.message
    status = ros.wait_status(lambda s: s['state'] == 'cancelled')
    assert status['code'] == 'CANCELLED'
    assert node.statistics['succeeded'] == 0 and not ros.paths, \
        'a cancelled plan must not be published'
    result, _ = ros.call(Trigger, f'/{NODE_NAME}/cancel', Trigger.Request())
    assert not result.success and result.message == 'no plan running'

    node.set_parameters([Parameter('max_iter', value=60)])
    result, _ = ros.call(Trigger, f'/{NODE_NAME}/replan', Trigger.Request())
    assert result.success
    assert wait_for(lambda: ros.paths, FAST['time_budget_s'] + 1.0)
    np.testing.assert_allclose(_points(ros.paths[0][1])[0], [*START, 45.0])   # odom start
    assert ros.wait_status(lambda s: s['state'] == 'succeeded')['trigger'] == 'replan'

    assert transition('deactivate')
    assert wait_for(lambda: ros.diagnostics and ros.diagnostics[-1][1].level ==
                    DiagnosticStatus.WARN, 3.0)
    count = len(ros.statuses)
    ros.send_goal(*GOAL)
    assert wait_for(lambda: node.statistics['goals_ignored'] == 1, 5.0)
    assert len(ros.paths) == 1 and len(ros.statuses) == count
    result, _ = ros.call(Trigger, f'/{NODE_NAME}/replan', Trigger.Request())
    assert not result.success and result.message == 'node is not active'
    assert transition('cleanup') and not node.inputs['map']


def test_parameter_file_loads_with_command_line_overrides(ros):
    node = ros.start_planner(cli_args=[
        '--ros-args', '--params-file', str(ROOT / 'config' / 'planner.yaml'),
        '-p', 'pop_size:=24', '-p', 'threats.x:=[100.0, 200.0]',
        '-p', 'threats.y:=[50.0, 60.0]', '-p', 'threats.height:=[80.0, 90.0]',
        '-p', 'threats.sigma:=[30.0, 40.0]'])
    # parameter_overrides (FAST) win over the file; the file still sets the rest
    assert node.get_parameter('pop_size').value == FAST['pop_size']
    assert node.get_parameter('d_t_max').value == 300.0
    assert node.get_parameter('map_mode').value == 'elevation'       # FAST overrides 'auto'
    assert node.get_parameter('threats.x').value == [100.0, 200.0]
    assert node.get_parameter('no_fly.x').value in (None, [])        # [] in YAML
    assert node.lifecycle_state == 'active'
    assert [p.sigma_x for p in node._settings.peaks] == [30.0, 40.0]
    fresh = PlannerNode('agwo_planner', context=ros.context, cli_args=[
        '--ros-args', '--params-file', str(ROOT / 'config' / 'planner.yaml'),
        '-p', 'pop_size:=24', '-p', 'threats.x:=[1.0]', '-r', '__node:=other_planner'])
    try:
        assert fresh.get_name() == 'other_planner'
        assert fresh.get_parameter('pop_size').value == 24
        # an inconsistent file is reported, not a crash: configure fails with the reason
        assert fresh.lifecycle_state == 'unconfigured'
        assert 'threats.x, threats.y, threats.height, threats.sigma must have the same ' \
            'length' in fresh.configure_error
    finally:
        fresh.destroy_node()


def test_invalid_runtime_parameters_are_rejected_with_a_reason(ros):
    node = ros.start_planner()

    def set_remote(name, value):
        request = SetParameters.Request(parameters=[Parameter(name, value=value)
                                                    .to_parameter_msg()])
        result, _ = ros.call(SetParameters, f'/{NODE_NAME}/set_parameters', request)
        return result.results[0]

    cases = [
        ('pop_size', 2, 'out of range'),
        ('d_t_max', 5.0, 'd_t_max must be > d_t_min'),
        ('algorithm', 'simplex', 'simplex'),
        ('frame_id', 'odom', 'read-only'),
        ('pop_size', 'many', 'Wrong parameter type'),
        ('threats.x', [1.0, 2.0], 'same length'),
        ('default_altitude_agl_m', 2.0, 'must be >= d_t_min'),
    ]
    for name, value, reason in cases:
        result = set_remote(name, value)
        assert not result.successful and reason in result.reason, (name, result.reason)
    assert node._settings.planner.pop_size == FAST['pop_size']
    result = set_remote('pop_size', 26)
    assert result.successful
    assert node._settings.planner.pop_size == 26
    assert set_remote('use_sim_time', True).successful          # rclpy's own parameter


def test_dem_file_replaces_the_map_topic_and_a_bad_scenario_is_reported(ros, tmp_path):
    heights = np.full((20, 30), 100.0, dtype=np.float32)
    heights[8:12, 12:18] = 180.0
    dem = tmp_path / 'dem.tif'
    with rasterio.open(dem, 'w', driver='GTiff', height=20, width=30, count=1,
                       dtype='float32', crs='EPSG:32633',
                       transform=from_origin(500000.0, 4000400.0, 20.0, 20.0)) as ds:
        ds.write(heights[::-1], 1)                  # raster row 0 is the northern row
    node = ros.start_planner({'dem_path': str(dem), 'start_x': 20.0, 'start_y': 20.0})
    assert node.inputs['file'] and not node.inputs['map']
    ros.send_goal(560.0, 360.0)
    assert wait_for(lambda: ros.paths, FAST['time_budget_s'] + 1.0), node.status
    pts = _points(ros.paths[0][1])
    np.testing.assert_allclose(pts[0], [20.0, 20.0, 100.0 + AGL], atol=1e-3)
    env = Environment.from_dem(Grid(heights.astype(float), 0.0, 0.0, 20.0, 20.0))
    assert verify_path(env, pts, d_t_min=10.0).ok

    bad = PlannerNode('bad_planner', context=ros.context, parameter_overrides=[
        Parameter('scenario_path', value=str(tmp_path / 'missing.yaml'))])
    try:
        assert bad.lifecycle_state == 'unconfigured'
        assert 'scenario file not found' in bad.configure_error
        ros.executors[0].add_node(bad)
        assert wait_for(lambda: any(d.name == 'bad_planner: planner' and
                                    d.level == DiagnosticStatus.ERROR and
                                    'scenario file not found' in d.message
                                    for d in ros.all_diagnostics), 3.0)
    finally:
        ros.executors[0].remove_node(bad)
        bad.destroy_node()


def test_every_status_reaches_a_subscriber_and_a_late_joiner_gets_the_history(ros):
    node = ros.start_planner(SLOW)
    ros.publish_map(_map_msg(_hill_heights()))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    # the 'idle' of the activation is latched and may arrive after the map: wait for it, so
    # that only this test's goals follow `since`
    ros.wait_status(lambda s: s['state'] == 'idle')
    since = len(ros.statuses)
    ros.send_goal(900.0, 100.0)
    ros.wait_status(lambda s: s['state'] == 'planning' and s['goal_id'] == 1, since=since)
    node.set_parameters([Parameter('max_iter', value=60)])
    ros.send_goal(*GOAL)                 # preempts goal 1: 'cancelled' then 'planning' at once
    ros.wait_status(lambda s: s['state'] == 'succeeded' and s['goal_id'] == 2, since=since,
                    timeout=FAST['time_budget_s'] + 2.0)
    seen = [(s['state'], s['goal_id']) for _, s in ros.statuses[since:]]
    assert seen == [('planning', 1), ('cancelled', 1), ('planning', 2), ('succeeded', 2)]
    late, done = [], threading.Event()

    def on_late(msg):
        late.append(json.loads(msg.data))
        if len(late) >= 5:
            done.set()

    ros.client.create_subscription(String, f'/{NODE_NAME}/status', on_late, STATUS_QOS)
    assert done.wait(5.0), late
    assert [(s['state'], s['goal_id']) for s in late[-4:]] == seen


def test_a_lost_wakeup_still_delivers_the_plan_within_a_timer_period(ros):
    node = ros.start_planner()
    ros.publish_map(_map_msg(_hill_heights()))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    wake = node._runner._wake

    def lossy_wake():                          # every wakeup from a worker thread is lost
        if not threading.current_thread().name.startswith('agwo_plan'):
            wake()

    node._runner._wake = lossy_wake
    since = len(ros.statuses)
    ros.send_goal(*GOAL)
    timeout = FAST['time_budget_s'] + 3 * node.settings.diagnostics_period_s
    status = ros.wait_status(lambda s: s['state'] == 'succeeded', since=since, timeout=timeout)
    assert status['goal_id'] == 1 and wait_for(lambda: ros.paths, 2.0)
    assert node.statistics['rewakes'] >= 1 and not node.busy


def test_diagnostics_return_to_ok_after_a_rejected_goal_and_a_good_plan(ros):
    node = ros.start_planner()
    ros.publish_map(_map_msg(_hill_heights()))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    t0 = time.monotonic()
    since = len(ros.statuses)
    ros.send_goal(math.nan, 1.0, 2.0)
    ros.wait_status(lambda s: s['code'] == 'INVALID_GOAL', since=since)
    assert _error_diagnostic_after(ros, t0, 'INVALID_GOAL')
    t1 = time.monotonic()
    ros.send_goal(*GOAL)
    ros.wait_status(lambda s: s['state'] == 'succeeded', since=since,
                    timeout=FAST['time_budget_s'] + 2.0)
    assert wait_for(lambda: any(t > t1 and s.level == DiagnosticStatus.OK
                                for t, s in ros.diagnostics), 3.0)
    assert wait_for(lambda: ros.diagnostics[-1][1].level == DiagnosticStatus.OK, 3.0)


def test_a_huge_goal_gives_a_bounded_verified_path_while_the_node_answers(ros):
    node = ros.start_planner({'max_path_poses': 300, 'max_iter': 40})
    heights = _hill_heights()
    ros.publish_map(_map_msg(heights))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    since = len(ros.statuses)
    ros.send_goal(*GOAL, 1.0e6)          # no ceiling: a ~1000 km climb, ~1e5 dense samples
    ros.wait_status(lambda s: s['state'] == 'planning', since=since)
    result, elapsed = ros.call(GetParameters, f'/{NODE_NAME}/get_parameters',
                               GetParameters.Request(names=['max_path_poses']), timeout=10.0)
    assert result.values[0].integer_value == 300
    status = ros.wait_status(lambda s: s['state'] in ('succeeded', 'failed'), since=since,
                             timeout=30.0)
    assert status['state'] == 'succeeded', status
    assert wait_for(lambda: ros.paths, 5.0)
    pts = _points(ros.paths[-1][1])
    assert 2 <= len(pts) <= 300 and status['poses'] == len(pts)
    assert pts[-1][2] == pytest.approx(1.0e6)
    assert verify_path(_environment(heights), pts, d_t_min=10.0).ok
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
    assert 0.99 * status['length_m'] <= chords <= status['length_m'] * (1 + 1e-9)
    markers = [m for m in ros.markers if len(m.markers) > 1]
    assert wait_for(lambda: any(len(m.markers[1].points) == len(pts)
                                for m in ros.markers if len(m.markers) > 1), 3.0), markers
    print(f'\nz = 1e6 goal: {len(pts)} poses for {status["length_m"] / 1e3:.0f} km; '
          f'parameter get while planning {elapsed * 1e3:.0f} ms')


def test_the_environment_is_built_once_per_map_and_shared_by_goals(ros):
    node = ros.start_planner()
    ros.publish_map(_map_msg(_hill_heights()))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    envs = []
    for goal in (GOAL, (900.0, 100.0)):
        since = len(ros.statuses)
        ros.send_goal(*goal)
        ros.wait_status(lambda s: s['state'] == 'succeeded', since=since,
                        timeout=FAST['time_budget_s'] + 2.0)
        envs.append(node._cache.current.env)
    assert envs[0] is envs[1]
    since = len(ros.statuses)
    ros.publish_map(_map_msg(_hill_heights() + 1.0))
    ros.send_goal(*GOAL)
    ros.wait_status(lambda s: s['state'] == 'succeeded' and s['trigger'] == 'goal',
                    since=since, timeout=2 * FAST['time_budget_s'] + 2.0)
    assert node._cache.current.env is not envs[0]
    assert node._cache.current.env.terrain.heights.max() == envs[0].terrain.heights.max() + 1.0


def test_rotated_maps_absurd_heights_and_images_are_refused_with_a_reason(ros):
    heights = _hill_heights()
    node = ros.start_planner()

    def refused(publish, reason_part):
        since = len(ros.statuses)
        publish()
        status = ros.wait_status(lambda s: s['state'] == 'failed', since=since)
        assert status['code'] == 'INVALID_MAP' and reason_part in status['reason'], status

    tilted = _map_msg(heights)
    tilted.info.origin.orientation.z = math.sin(math.radians(0.16) / 2)
    tilted.info.origin.orientation.w = math.cos(math.radians(0.16) / 2)
    refused(lambda: ros.publish_map(tilted), 'is rotated (yaw 0.16 deg')
    tilted.info.origin.orientation.z = 0.0
    tilted.info.origin.orientation.x = math.sin(math.radians(1.0) / 2)
    tilted.info.origin.orientation.w = math.cos(math.radians(1.0) / 2)
    refused(lambda: ros.publish_map(tilted), 'is tilted (roll 1 deg, pitch 0 deg')
    ros.publish_map(_map_msg(heights))
    assert wait_for(lambda: node.inputs['map'], 5.0)
    for value in (3e38, -3e38):
        image = array_to_image(np.full((NY, NX), value))
        refused(lambda: ros.image_pub.publish(image), 'heights must be within +-100000 m')
    assert not node.inputs['elevation']
    assert node.set_parameters([Parameter('elevation_scale_m', value=5000.0)])[0].successful
    refused(lambda: ros.publish_map(_map_msg(heights + 1.0)), 'exceed +-100000 m')
    assert all(s['code'] != 'INTERNAL_ERROR' for _, s in ros.statuses)
