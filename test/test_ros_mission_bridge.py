# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
End-to-end smoke tests of the mission bridge node with real rclpy and scripted peers.

Each test gets a private rclpy Context on a ROS domain reserved with domain_coordinator
(discovery limited to localhost); the bridge and a client node spin in their own
MultiThreadedExecutors on threads, torn down in the order of test_ros_node.py.  The
autopilots listen on UDP loopback.  The job logic itself (gate, build, verification,
upload decision, the upload over a link) is unit-tested without a node in
test_bridge_logic.py; these tests check that the node wires it up.  They wait on
events (statuses, counters), never sleep and then assert that nothing happened.
"""

import json
import os
from pathlib import Path as FilePath
import signal
import subprocess
import sys
import threading
import time

from agwo_planner.mavlink.items import (MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT,
                                        MAV_MISSION_OPERATION_CANCELLED)
from agwo_planner.mavlink.thinning import path_deviation
from agwo_planner.ros.conversions import (array_to_image, heights_to_occupancy_grid,
                                          path_to_msg)
from agwo_planner.ros.mission_bridge_node import (LATCHED, MissionBridgeNode, NO_TERRAIN,
                                                  NODE_NAME, SPECS)
from bridge_world import FAST_LINK, ORIGIN, Peers, wait_for, World
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import domain_coordinator
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger
import yaml

# the node publishes its status latched with depth 1; a deep reader keeps every message
DEEP_LATCHED = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
pytestmark = pytest.mark.timeout(60)

ROOT = FilePath(__file__).resolve().parents[1]
STATUS = f'/{NODE_NAME}/status'
DIAG_NAME = f'{NODE_NAME}: mission'


@pytest.fixture(scope='module')
def world(tmp_path_factory):
    return World(tmp_path_factory.mktemp('bridge'))


class Harness:
    """A private context with the bridge, a client node and helpers."""

    def __init__(self, context):
        self.context = context
        self.bridges = []
        self.closing = False
        self.executors, self.threads = [], []
        self.client = rclpy.create_node('bridge_tester', context=context)
        self.service_clients = {}             # (type, name) -> rclpy client, see _service()
        self.statuses, self.diagnostics = [], []
        c = self.client
        c.create_subscription(String, STATUS, self._on_status, DEEP_LATCHED)
        c.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 50)
        self.plan_pub = c.create_publisher(Path, 'plan', 10)
        self.planner_pub = None
        self._spin(c)

    def _spin(self, node):
        executor = MultiThreadedExecutor(context=self.context)
        executor.add_node(node)

        def spin():
            try:
                executor.spin()
            except Exception:           # noqa: B902 - InvalidHandle, RCLError at teardown
                # rclpy 7.1: MultiThreadedExecutor.shutdown() does not wait for callbacks in
                # flight, whose completion then triggers the destroyed guard condition; under
                # load a last spin_once can also meet the shut-down context.
                if not self.closing:
                    raise

        thread = threading.Thread(target=spin, daemon=True)
        thread.start()
        self.executors.append(executor)
        self.threads.append(thread)

    def _on_status(self, msg):
        self.statuses.append((time.monotonic(), json.loads(msg.data)))

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name == DIAG_NAME:
                self.diagnostics.append((time.monotonic(), status))

    def start_bridge(self, params):
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        bridge = MissionBridgeNode(context=self.context, parameter_overrides=overrides)
        self.bridges.append(bridge)
        self._spin(bridge)
        assert wait_for(lambda: self.plan_pub.get_subscription_count() > 0, 10.0)
        self.wait_status(lambda s: s['state'] in ('idle', 'failed'))
        return bridge

    def planner_status(self, **status):
        if self.planner_pub is None:
            self.planner_pub = self.client.create_publisher(String, '/agwo_planner/status',
                                                            LATCHED)
        self.planner_pub.publish(String(data=json.dumps(status)))

    def publish(self, path, frame_id='map'):
        t0 = time.monotonic()
        stamp = self.client.get_clock().now().to_msg()
        self.last_stamp_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        self.plan_pub.publish(path_to_msg(path, frame_id=frame_id, stamp=stamp))
        return t0

    def log(self, after=0.0):
        """Return the statuses published since ``after`` (the topic has depth 1: node log)."""
        log = self.bridges[0].status_log if self.bridges else list(self.statuses)
        return [s for t, s in log if t >= after]

    def wait_status(self, predicate, after=0.0, timeout=20.0):
        found = []

        def check():
            found[:] = [s for s in self.log(after) if predicate(s)]
            return bool(found)

        assert wait_for(check, timeout), f'no matching status; got {self.log(after)}'
        return found[0]

    def wait_state(self, state, after=0.0, timeout=20.0):
        return self.wait_status(lambda s: s['state'] == state, after, timeout)

    def arrival(self, state, plan_id, after=0.0):
        """Return when the status ``state`` of plan ``plan_id`` arrived on the topic."""
        def match(s):
            return s['state'] == state and s['plan_id'] == plan_id

        assert wait_for(lambda: any(t >= after and match(s) for t, s in self.statuses), 5.0)
        return next(t for t, s in self.statuses if t >= after and match(s))

    def _service(self, srv_type, name, timeout):
        # one client per service for the whole test: a new client per call has to be
        # discovered anew each time, which under load can take more than the timeout
        client = self.service_clients.get((srv_type, name))
        if client is None:
            client = self.client.create_client(srv_type, name)
            self.service_clients[(srv_type, name)] = client
        assert client.wait_for_service(timeout_sec=timeout), f'{name} not available'
        return client

    def call(self, name, timeout=5.0):
        client = self._service(Trigger, name, timeout)
        done = threading.Event()
        t0 = time.monotonic()
        future = client.call_async(Trigger.Request())
        future.add_done_callback(lambda _: done.set())
        assert done.wait(timeout), f'{name} did not answer'
        return future.result(), time.monotonic() - t0

    def set_remote(self, name, value):
        client = self._service(SetParameters, f'/{NODE_NAME}/set_parameters', 5.0)
        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()])
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        assert done.wait(5.0)
        return future.result().results[0]

    def close(self):
        self.closing = True
        for executor in self.executors:
            executor.shutdown()
        for bridge in self.bridges:
            bridge.destroy_node()
        self.client.destroy_node()
        rclpy.shutdown(context=self.context)
        for thread in self.threads:
            thread.join(10.0)
            assert not thread.is_alive()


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
        assert not thread.name.startswith('agwo_mission_'), 'a bridge worker outlived the node'


@pytest.fixture
def peers(world):
    started = Peers(world.home)
    yield started
    started.close()


def _bridge_params(world, port, **extra):
    return {'scenario_path': world.scenario_path, 'connection_url': f'udpout:127.0.0.1:{port}',
            'auto_upload': True, 'end_action': 'land', **extra}


def _counts(peer):
    return [e for e in peer.events if e[0] == 'count']


def _summary(items):
    return [(i.seq, i.command, i.frame, i.lat_e7, i.lon_e7, i.alt_m) for i in items]


# ------------------------------------------------------------------------------ tests


def test_verified_path_is_auto_uploaded_as_exactly_the_built_items(ros, world, peers):
    peer = peers()
    bridge = ros.start_bridge(_bridge_params(world, peer.port, speed_m_s=6.0, **FAST_LINK))
    expected = world.mission(speed_m_s=6.0)
    latencies = []
    for k in range(2):                   # the second upload reuses the kept link
        before = peer.uploads
        t0 = ros.publish(world.path)
        done = ros.wait_state('uploaded', t0)
        latencies.append((ros.arrival('uploaded', k + 1, t0) - t0, done['latency_s']))
        assert peer.uploads == before + 1
        received = list(peer.mission)
        # commands, frames, integer lat/lon, float32 altitudes, params and flags all equal
        assert received == list(expected.items)
        assert _summary(received) == _summary(expected.items)
        assert done['plan_id'] == k + 1 and done['items'] == len(expected.items)
        assert done['result_name'] == 'MAV_MISSION_ACCEPTED' and done['verified'] is True
        assert done['downloaded'] == len(expected.items) and done['autopilot'] == 'ardupilot'
        assert done['url'] == f'udpout:127.0.0.1:{peer.port}'
        assert done['note'] == 'planner status not available'
        assert done['vehicle']['system'] == 1 and done['vehicle']['component'] == 1
        # the status reports what was verified for the vehicle's home
        check = done['verification']
        assert check['ok'] and check['home_source'] == "the vehicle's HOME_POSITION"
        assert check['home_offset_m'] < 0.05
        assert check['fidelity']['max_deviation_h_m'] <= 10.0
        assert check['fidelity']['max_deviation_v_m'] <= 5.0
        p = check['fidelity']['max_crash_probability']
        assert p['mission'] <= p['path'] + 1e-9
        assert [leg['name'] for leg in check['flight']] == ['takeoff', 'first leg', 'mission',
                                                            'landing']
        states = [s['state'] for s in ros.log(t0)]
        assert states[0] == 'building' and states[-1] == 'uploaded'
        assert 'uploading' in states and 'failed' not in states
    items = expected.items
    assert items[1].command == MAV_CMD_NAV_TAKEOFF and items[3].command == MAV_CMD_NAV_WAYPOINT
    assert len(expected.waypoints) < len(world.path) / 5          # thinned
    assert bridge.statistics['uploads'] == 2
    assert wait_for(lambda: any(s.level == DiagnosticStatus.OK and s.message.startswith(
        'uploaded') for _, s in ros.diagnostics), 3.0)
    (first, first_node), (kept, kept_node) = latencies
    # the kept link is reused: one connection, one heartbeat wait (timings are printed, the
    # performance figure belongs to a benchmark, not to an assertion on a shared machine)
    assert done['latency_s'] is not None
    print(f'\nPath -> uploaded status: {first * 1e3:.0f} ms (node {first_node * 1e3:.0f} ms; '
          f'connect + heartbeat wait), {kept * 1e3:.0f} ms (node {kept_node * 1e3:.0f} ms) on '
          f'the kept link; {len(items)} items from {len(world.path)} poses; transfers '
          f'{done["upload_s"] * 1e3:.1f} + {done["download_s"] * 1e3:.1f} ms')


def test_upload_service_when_auto_upload_is_false(ros, world, peers):
    peer = peers(ardupilot=False)
    params = _bridge_params(world, peer.port, auto_upload=False, autopilot='px4',
                            end_action='land', **FAST_LINK)
    bridge = ros.start_bridge(params)
    expected = world.mission(world.other_path, autopilot='px4', end_action='land')
    result, _ = ros.call(f'/{NODE_NAME}/upload')
    assert not result.success and result.message == 'nothing to upload: no plan received'
    result, _ = ros.call(f'/{NODE_NAME}/cancel')
    assert not result.success and result.message == 'nothing to cancel'
    t0 = ros.publish(world.other_path)
    ready = ros.wait_state('idle', t0)
    # built and verified with the start as home, before any vehicle is heard
    assert ready['items'] == len(expected.items) and 'call ~/upload' in ready['reason']
    assert ready['verification']['home_source'].startswith('origin.alt + the terrain')
    # 'idle' is published when the job has ended: nothing was sent, nothing is running
    assert not _counts(peer) and peer.uploads == 0, 'auto_upload false must not upload'
    assert bridge.statistics['uploads'] == 0
    t0 = time.monotonic()
    result, elapsed = ros.call(f'/{NODE_NAME}/upload')
    assert result.success and result.message == (
        f'upload of plan 1 ({len(expected.items)} items) started')
    answered = time.monotonic()
    done = ros.wait_state('uploaded', t0)
    uploaded_at = next(t for t, s in ros.bridges[0].status_log
                       if t >= t0 and s['state'] == 'uploaded')
    assert answered <= uploaded_at + 0.05             # the service answers before the end
    assert peer.mission == list(expected.items) and peer.uploads == 1
    assert done['autopilot'] == 'px4' and done['latency_s'] is None
    started = next(t for t, s in ros.bridges[0].status_log if t >= t0 and s['state'] ==
                   'uploading')
    print(f'\n~/upload answered in {elapsed * 1e3:.1f} ms (upload started in the node '
          f'{(started - t0) * 1e3:.1f} ms after the call); heartbeat + upload + download '
          f'{done["duration_s"] * 1e3:.1f} ms (transfers {done["upload_s"] * 1e3:.1f} + '
          f'{done["download_s"] * 1e3:.1f} ms)')
    # a setting changed after the build: ~/upload builds and verifies the mission again
    assert ros.set_remote('speed_m_s', 4.0).successful
    t0 = time.monotonic()
    result, _ = ros.call(f'/{NODE_NAME}/upload')
    assert result.success and 'built again for the current settings' in result.message
    ros.wait_state('uploaded', t0)
    faster = world.mission(world.other_path, autopilot='px4', end_action='land',
                           speed_m_s=4.0)
    assert peer.mission == list(faster.items) and peer.uploads == 2


def test_unsafe_path_is_refused_and_nothing_is_sent(ros, world, peers):
    peer = peers()
    assert not world.is_safe(world.unsafe_path)[0]
    ros.start_bridge(_bridge_params(world, peer.port, **FAST_LINK))
    t0 = ros.publish(world.unsafe_path)
    failed = ros.wait_state('failed', t0)
    assert failed['reason'].startswith('not verified: unsafe mission: the unthinned path is '
                                       'not safe: TERRAIN_CLEARANCE'), failed['reason']
    assert failed['verified'] is False and failed['items'] == 0
    result, _ = ros.call(f'/{NODE_NAME}/upload')
    assert not result.success and result.message.startswith('not verified: ')
    # 'failed' is published when the job has ended: nothing reached the vehicle
    assert not _counts(peer), 'nothing may reach the vehicle'
    assert not [s for _, s in ros.statuses if s['state'] in ('uploading', 'uploaded')]
    # a plan in another frame is refused too
    t0 = ros.publish(world.path, frame_id='odom')
    assert "frame 'odom' is not 'map'" in ros.wait_state('failed', t0)['reason']
    assert not _counts(peer)


def test_without_terrain_it_refuses_unless_allow_unverified(ros, world, peers):
    peer = peers()
    bridge = ros.start_bridge({'connection_url': f'udpout:127.0.0.1:{peer.port}',
                               'auto_upload': True, 'origin.lat': ORIGIN[0],
                               'origin.lon': ORIGIN[1], 'origin.alt': 0.0,
                               **FAST_LINK})
    t0 = ros.publish(world.path)
    assert ros.wait_state('failed', t0)['reason'] == NO_TERRAIN
    assert not _counts(peer)                      # the job has ended without any transfer
    assert ros.set_remote('allow_unverified', True).successful
    t0 = ros.publish(world.path)
    done = ros.wait_state('uploaded', t0)
    assert done['verified'] is False and peer.uploads == 1
    # without terrain, home is at the origin's altitude; with nothing to verify against the
    # thinning is bounded only by the deviation from the Path, and the return is a landing
    commands = [i.command for i in peer.mission[1:4]]
    assert commands == [MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_WAYPOINT]
    assert peer.mission == list(bridge.mission.items) and peer.mission[-1].command == 21
    dev_h, dev_v = path_deviation(world.path, bridge.mission.keep)
    assert dev_h <= 10.0 and dev_v <= 5.0 and len(bridge.mission.waypoints) < len(world.path)
    assert peer.mission[1].alt_m == pytest.approx(world.path[0, 2], abs=1e-3)
    assert wait_for(lambda: ros.diagnostics and ros.diagnostics[-1][1].level ==
                    DiagnosticStatus.WARN, 3.0)
    assert bridge.status['state'] == 'uploaded'


def test_map_topic_terrain_verifies_and_its_blocked_cells_refuse(ros, world, peers):
    peer = peers()
    terrain = world.env.terrain                 # fused terrain, nodes = map cell centres
    scale, offset = 1.6, 100.0
    bridge = ros.start_bridge({'connection_url': f'udpout:127.0.0.1:{peer.port}',
                               'auto_upload': True, 'origin.lat': ORIGIN[0],
                               'origin.lon': ORIGIN[1], 'origin.alt': ORIGIN[2],
                               'elevation_scale_m': scale, 'elevation_offset_m': offset,
                               # no return path: the planner's search under a time budget
                               # would make the outcome depend on the machine's load
                               'end_action': 'land', **FAST_LINK})
    map_pub = ros.client.create_publisher(OccupancyGrid, 'map', LATCHED)

    def publish_map(blocked=None):
        version = bridge.inputs['terrain_version']
        map_pub.publish(heights_to_occupancy_grid(
            terrain.heights, resolution=terrain.dx, origin_x=terrain.x0 - terrain.dx / 2,
            origin_y=terrain.y0 - terrain.dy / 2, scale_m=scale, offset_m=offset,
            blocked=blocked))
        assert wait_for(lambda: bridge.inputs['terrain_version'] > version, 5.0)

    publish_map()
    # an elevation image whose size is not the map's is refused, as the planner refuses it
    elevation_pub = ros.client.create_publisher(Image, 'elevation', LATCHED)
    t0 = time.monotonic()
    elevation_pub.publish(array_to_image(np.full((10, 10), 150.0, dtype=np.float32)))
    refused = ros.wait_status(lambda s: s['reason'].startswith('elevation rejected'), t0)
    ny, nx = terrain.shape
    assert f'elevation image is 10 x 10 but the map is {nx} x {ny}' in refused['reason']
    assert not bridge.inputs['elevation']
    t0 = ros.publish(world.path)
    done = ros.wait_state('uploaded', t0)
    assert done['verified'] is True and peer.mission == list(bridge.mission.items)
    # home is the vehicle's (its HOME_POSITION altitude, AMSL)
    assert done['home'][2] == pytest.approx(world.home[2])
    # a band of unknown cells across the map becomes a wall the path cannot pass
    blocked = np.zeros(terrain.shape, dtype=bool)
    blocked[:, 18:22] = True
    publish_map(blocked)
    t0 = ros.publish(world.path)
    failed = ros.wait_state('failed', t0)
    assert failed['reason'].startswith('not verified: ') and 'terrain clearance' in \
        failed['reason'], failed['reason']
    assert peer.uploads == 1


def test_a_failing_peer_is_reported_with_the_result_never_as_uploaded(ros, world, peers):
    # (the other results are mapped by bridge_logic.outcome, unit-tested)
    result_name = 'TIMEOUT'
    peer = peers(never_ack=True)
    ros.start_bridge(_bridge_params(world, peer.port, **FAST_LINK))
    t0 = ros.publish(world.path)
    failed = ros.wait_state('failed', t0)
    assert failed['result_name'] == result_name and failed['phase'] == 'upload'
    assert f'upload failed ({result_name})' in failed['reason']
    assert failed['seq'] == len(world.mission().items) - 1         # waited for the last ACK
    # every attempt restarted with MISSION_COUNT (a slow first request may add a re-sent
    # COUNT within an attempt)
    assert FAST_LINK['attempts'] <= len(_counts(peer)) <= \
        FAST_LINK['attempts'] * (FAST_LINK['retries'] + 1)
    assert peer.uploads == 0
    assert not [s for _, s in ros.statuses if s['state'] == 'uploaded']
    assert wait_for(lambda: any(s.level == DiagnosticStatus.ERROR and
                                {kv.key: kv.value for kv in s.values}.get('result_name') ==
                                result_name for _, s in ros.diagnostics), 3.0)


def test_a_new_plan_mid_upload_cancels_it_and_cancel_service(ros, world, peers):
    peer = peers(never_ack=True)
    bridge = ros.start_bridge(_bridge_params(world, peer.port, **dict(FAST_LINK,
                                                                      item_timeout_s=5.0)))
    first = world.mission()
    second = world.mission(world.other_path)
    assert first.items != second.items
    t0 = ros.publish(world.path)
    # every item of plan 1 was requested and sent; the peer withholds the final ACK
    assert wait_for(lambda: ('request', len(first.items) - 1) in peer.events, 20.0)
    ros.wait_status(lambda s: s['state'] == 'uploading' and s['phase'] == 'upload', t0)
    result, _ = ros.call(f'/{NODE_NAME}/upload')
    assert not result.success and result.message == 'already uploading plan 1'
    # withhold the ACK of plan 1 only (a restart of plan 1 must not get accepted either)
    peer.never_ack = lambda items: list(items) != list(second.items)
    t_new = ros.publish(world.other_path)
    cancelled = ros.wait_state('cancelled', t_new)
    assert cancelled['plan_id'] == 1 and cancelled['reason'] == 'superseded by plan 2'
    done = ros.wait_state('uploaded', t_new)
    assert done['plan_id'] == 2 and peer.uploads == 1
    assert peer.mission == list(second.items)
    assert MAV_MISSION_OPERATION_CANCELLED in peer.gcs_acks     # the vehicle was told
    assert not [s for _, s in ros.statuses if s['state'] == 'uploaded' and s['plan_id'] == 1]
    # ~/cancel stops a running upload the same way
    peer.never_ack = True
    acks = len(peer.gcs_acks)
    t0 = time.monotonic()
    result, _ = ros.call(f'/{NODE_NAME}/upload')
    assert result.success
    assert wait_for(lambda: peer.events.count(('request', len(second.items) - 1)) >= 2, 20.0)
    stale = bridge.statistics['stale_results']
    result, _ = ros.call(f'/{NODE_NAME}/cancel')
    assert result.success and result.message == 'cancelling plan 2'
    assert ros.wait_state('cancelled', t0)['reason'] == 'cancelled by ~/cancel'
    # the worker sees the cancel within 50 ms; a peer thread starved by a loaded machine once
    # recorded the ACK more than 2 s later
    assert wait_for(lambda: MAV_MISSION_OPERATION_CANCELLED in peer.gcs_acks[acks:], 5.0)
    assert peer.uploads == 1 and bridge.status['state'] == 'cancelled'
    # the cancelled worker's own result arrives later and is dropped, not published
    assert wait_for(lambda: bridge.statistics['stale_results'] > stale, 5.0)
    assert bridge.status['state'] == 'cancelled', 'a cancelled upload must stay cancelled'
    print(f'\nnew plan -> plan 2 uploaded in '
          f'{(ros.arrival("uploaded", 2, t_new) - t_new) * 1e3:.0f} ms '
          '(plan 1 cancelled on the vehicle)')


def test_planner_status_gate(ros, world, peers):
    peer = peers()
    bridge = ros.start_bridge(_bridge_params(world, peer.port, planner_status_timeout_s=1.5,
                                             **FAST_LINK))

    def succeeded(path, goal_id, stamp_ns):
        return {'state': 'succeeded', 'code': 'OK', 'reason': '', 'goal_id': goal_id,
                'path_stamp': list(divmod(stamp_ns, 10 ** 9)), 'poses': len(path)}

    ros.planner_status(state='idle', code='', reason='active, waiting for a goal')
    assert wait_for(lambda: bridge.inputs['planner_statuses'] == 1, 5.0)
    # the Path arrives before its status: the bridge waits for it, then uploads
    t0 = ros.publish(world.path)
    waiting = ros.wait_state('building', t0)
    assert waiting['reason'] == 'waiting for the planner status'
    # a status that does not end a goal is taken and does not decide
    ros.planner_status(state='planning', code='', reason='goal: planning goal 1', goal_id=1)
    assert wait_for(lambda: bridge.inputs['planner_statuses'] == 2, 5.0)
    assert bridge.status['state'] == 'building' and not _counts(peer)
    # a succeeded status naming another Path (stamp) does not describe this one either
    ros.planner_status(**succeeded(world.path, 7, ros.last_stamp_ns + 1))
    refused = ros.wait_state('failed', t0)
    assert "the planner status after this path is 'succeeded'" in refused['reason']
    assert 'goal 7' in refused['reason'] and not _counts(peer)
    t0 = ros.publish(world.path)
    ros.wait_state('building', t0)
    ros.planner_status(**succeeded(world.path, 1, ros.last_stamp_ns))
    done = ros.wait_state('uploaded', t0)
    assert done['note'] == 'planner status succeeded (goal 1)' and peer.uploads == 1
    assert done['goal_id'] == 1
    # a Path followed by a status that is not its success is refused
    t0 = ros.publish(world.other_path)
    ros.wait_state('building', t0)
    ros.planner_status(state='failed', code='NO_SAFE_PATH', reason='no safe path found',
                       goal_id=2)
    refused = ros.wait_state('failed', t0)
    assert "the planner status after this path is 'failed' (no safe path found, goal 2)" in \
        refused['reason']
    # a Path no status describes is refused after planner_status_timeout_s
    shifted = world.path + [0.0, 0.0, 5.0]
    assert world.is_safe(shifted)[0]
    t0 = ros.publish(shifted)
    refused = ros.wait_state('failed', t0)
    waited = ros.arrival('failed', 4, t0) - t0
    assert 'no planner status names this path within 1.5 s' in refused['reason']
    assert waited > 1.4                               # it waited for the planner status
    assert peer.uploads == 1 and len(_counts(peer)) == 1


def test_with_the_real_planner_its_status_names_the_path(ros, world, peers):
    from agwo_planner.ros.planner_node import PlannerNode

    peer = peers()
    bridge = ros.start_bridge(_bridge_params(world, peer.port, **FAST_LINK))
    planner = PlannerNode(context=ros.context, parameter_overrides=[
        Parameter('scenario_path', value=world.scenario_path)])
    ros.bridges.append(planner)                         # destroyed with the bridge
    ros._spin(planner)
    assert wait_for(lambda: bridge.inputs['planner_statuses'] >= 1, 10.0)
    goal_pub = ros.client.create_publisher(PoseStamped, 'goal_pose', 10)
    assert wait_for(lambda: goal_pub.get_subscription_count() > 0, 10.0)
    goal = PoseStamped()
    goal.header.frame_id = 'map'
    goal.pose.position.x, goal.pose.position.y, goal.pose.position.z = world.scenario.goal
    t0 = time.monotonic()
    goal_pub.publish(goal)
    done = ros.wait_status(lambda s: s['state'] in ('uploaded', 'failed'), t0, timeout=40.0)
    assert done['state'] == 'uploaded', done['reason']
    # matched by the Path's header stamp, which the planner's succeeded status names
    assert done['note'] == 'planner status succeeded (goal 1)' and done['goal_id'] == 1
    assert peer.uploads == 1 and done['verified'] is True


def test_lifecycle_without_autostart(ros, world):
    bridge = MissionBridgeNode(context=ros.context, parameter_overrides=[
        Parameter('autostart', value=False),
        Parameter('scenario_path', value=world.scenario_path)])
    ros.bridges.append(bridge)
    ros._spin(bridge)
    assert bridge.lifecycle_state == 'unconfigured' and not bridge.inputs['file']
    assert bridge.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert bridge.lifecycle_state == 'inactive' and bridge.inputs['file']
    t0 = time.monotonic()
    assert bridge.trigger_activate() == TransitionCallbackReturn.SUCCESS
    assert ros.wait_state('idle', t0)['reason'] == 'waiting for a plan'
    assert bridge.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
    assert bridge.trigger_cleanup() == TransitionCallbackReturn.SUCCESS
    assert bridge.lifecycle_state == 'unconfigured' and not bridge.inputs['file']


def test_parameters_are_declared_once_and_invalid_changes_are_rejected(ros, world):
    params_file = ROOT / 'config' / 'mission_bridge.yaml'
    values = yaml.safe_load(params_file.read_text())['/**']['ros__parameters']

    def flat(tree, prefix=''):
        for key, value in tree.items():
            if isinstance(value, dict):
                yield from flat(value, prefix + key + '.')
            else:
                yield prefix + key, value

    in_file = dict(flat(values))
    assert set(in_file) == set(SPECS)                # the file lists every parameter
    assert {k: v for k, v in in_file.items() if v != SPECS[k].default} == {}
    bridge = MissionBridgeNode(context=ros.context, cli_args=[
        '--ros-args', '--params-file', str(params_file), '-p', 'autopilot:=px4',
        '-p', f'scenario_path:={world.scenario_path}'])
    ros.bridges.append(bridge)
    ros._spin(bridge)
    assert bridge.configure_error == ''
    assert bridge.get_parameter('autopilot').value == 'px4'
    assert bridge.get_parameter('connection_url').value == 'udpout:127.0.0.1:14550'
    described = bridge.describe_parameters(['speed_m_s'])[0]
    assert described.floating_point_range[0].to_value == 100.0 and described.description

    cases = [
        ('alt_frame', 'terrain', 'not supported by PX4'),
        ('autopilot', 'inav', "autopilot must be one of ardupilot, px4, got 'inav'"),
        ('connection_url', 'http://vehicle', 'connection_url must be a pymavlink connection'),
        ('speed_m_s', 200.0, 'out of range'),
        ('retries', 'many', 'Wrong parameter type'),
        ('scenario_path', '/other.yaml', 'read-only'),
        ('origin_source', 'gps', 'origin_source must be one of auto, parameters, terrain'),
        ('threats.x', [1.0], 'same length'),
        ('takeoff_alt_m', 0.5, 'takeoff_alt_m must be 0 (automatic) or >= 1 m'),
    ]
    for name, value, reason in cases:
        result = ros.set_remote(name, value)
        assert not result.successful and reason in result.reason, (name, result.reason)
    assert bridge._settings.autopilot.value == 'px4'
    assert ros.set_remote('speed_m_s', 5.0).successful
    assert bridge._settings.speed_m_s == 5.0
    # the scenario's d_t_min reached the parameter left at its default
    assert bridge.get_parameter('d_t_min').value == world.scenario.d_t_min
    bad = MissionBridgeNode('bad_bridge', context=ros.context, parameter_overrides=[
        Parameter('scenario_path', value='/nonexistent/scenario.yaml')])
    try:
        assert 'cannot load the terrain' in bad.configure_error
        assert bad.status['state'] == 'failed'
    finally:
        bad.destroy_node()


def test_the_params_file_applies_in_any_namespace(ros, world, tmp_path):
    # the file keys on /**: a bridge in namespace /uav1 (-r __ns:=/uav1) reads it too
    text = (ROOT / 'config' / 'mission_bridge.yaml').read_text()
    assert text.count('    auto_upload: false ') == 1
    params_file = tmp_path / 'bridge.yaml'
    text = text.replace('    auto_upload: false ', '    auto_upload: true  ')
    params_file.write_text(text.replace("    scenario_path: ''",
                                        f'    scenario_path: {world.scenario_path}'))
    bridge = MissionBridgeNode(context=ros.context, cli_args=[
        '--ros-args', '-r', '__ns:=/uav1', '--params-file', str(params_file)])
    ros.bridges.append(bridge)
    assert bridge.get_namespace() == '/uav1'
    assert bridge.get_parameter('auto_upload').value is True
    assert bridge.configure_error == '' and bridge.lifecycle_state == 'active'
    assert bridge.inputs['file']                    # the scenario named in the file is loaded


def _bridge_command():
    exe = FilePath(sys.executable).with_name('mission_bridge')
    if exe.exists():
        return [str(exe)]
    return [sys.executable, '-m', 'agwo_planner.ros.mission_bridge_node']


def test_sigint_while_uploading_exits_zero_and_cancels_on_the_vehicle(world, peers):
    peer = peers(never_ack=True)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    with domain_coordinator.domain_id() as domain:
        env['ROS_DOMAIN_ID'] = str(domain)
        proc = subprocess.Popen(
            _bridge_command() + [
                '--ros-args', '--params-file', str(ROOT / 'config' / 'mission_bridge.yaml'),
                '-p', f'scenario_path:={world.scenario_path}', '-p', 'auto_upload:=true',
                '-p', 'end_action:=land',
                '-p', f'connection_url:=udpout:127.0.0.1:{peer.port}',
                '-p', 'item_timeout_s:=30.0'],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        harness = Harness(context)
        try:
            deadline = time.monotonic() + 20.0
            while (not harness.statuses and time.monotonic() < deadline
                   and proc.poll() is None):
                time.sleep(0.02)
            assert harness.statuses and harness.statuses[-1][1]['state'] == 'idle'
            assert wait_for(lambda: harness.plan_pub.get_subscription_count() > 0, 10.0)
            harness.publish(world.path)
            harness.wait_status(lambda s: s['state'] == 'uploading' and s['phase'] == 'upload')
            assert wait_for(lambda: ('request', len(world.mission().items) - 1) in
                            peer.events, 20.0)
            t0 = time.monotonic()
            proc.send_signal(signal.SIGINT)
            try:
                out, err = proc.communicate(timeout=15.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                out, err = proc.communicate()
                raise AssertionError(f'mission_bridge hangs after SIGINT:\n{err}')
            elapsed = time.monotonic() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
            harness.close()
    assert proc.returncode == 0, err
    for bad in ('Traceback', 'threads still alive', 'terminate called', 'Failed to publish'):
        assert bad not in err, err
    assert MAV_MISSION_OPERATION_CANCELLED in peer.gcs_acks and peer.uploads == 0
    assert elapsed < 5.0
    print(f'\nSIGINT while uploading -> exit 0 in {elapsed * 1e3:.0f} ms (upload cancelled on '
          'the vehicle)')
