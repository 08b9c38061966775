# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The mission bridge's settings and job logic, without a node (no rclpy.init, no spinning).

The settings come from :mod:`agwo_planner.ros.bridge_params`; the gate, build,
verification for the vehicle, upload decision and status from
:mod:`agwo_planner.ros.bridge_logic`.  The upload over a kept :class:`Link` runs
against the scripted autopilot of mavlink_testkit on UDP loopback.
"""

import dataclasses
import threading
import time

from agwo_planner.env.scenario import load_scenario
from agwo_planner.mavlink import uploader
from agwo_planner.mavlink.geodesy import GeoPoint
from agwo_planner.mavlink.items import MAV_MISSION_DENIED, MAV_MISSION_OPERATION_CANCELLED
from agwo_planner.mavlink.vehicle import VehicleState
from agwo_planner.ros import bridge_logic as logic
from agwo_planner.ros.bridge_logic import Plan, Refused
from agwo_planner.ros.bridge_params import (BridgeSettings, PLANNER_PARAMETERS,
                                            settings_from_values, SPECS, TERRAIN_PARAMETERS)
from agwo_planner.ros.params import SPECS as PLANNER_SPECS
from agwo_planner.ros.terrain_input import assemble, scenario_source, TerrainStore
from bridge_world import FAST_LINK, ORIGIN, Peers, wait_for, World
from mavlink_testkit import home_near, NO_HOME
import numpy as np
import pytest

pytestmark = pytest.mark.timeout(60)


@pytest.fixture(scope='module')
def world(tmp_path_factory):
    return World(tmp_path_factory.mktemp('bridge_logic'))


@pytest.fixture(scope='module')
def terrain(world):
    store = TerrainStore()
    store.set_file(scenario_source(load_scenario(world.scenario_path), world.scenario_path))
    return assemble(store.inputs, _settings(world).terrain)


@pytest.fixture(scope='module')
def built(world, terrain):
    """Return the mission built with the start as home, with the default test settings."""
    return logic.build_mission_for_plan(world.path, _settings(world), terrain)


def _settings(world, **values):
    """Return the settings the bridge has after loading the world's scenario."""
    base = {'scenario_path': world.scenario_path, 'end_action': 'land', 'd_t_min': 10.0,
            'd_t_max': 100.0, 'pop_size': 20, 'max_iter': 60, 'seed': 1, **FAST_LINK}
    return settings_from_values({**base, **values})


def _plan(path, number=1, stamp_ns=1_797_376_584_521_802_284, status_index=0):
    return Plan(number, np.asarray(path, dtype=float), stamp_ns, time.monotonic(), status_index)


def _state(home=None, rtl=15.0, notes=()):
    """Return what a vehicle with ``home`` (lat_e7, lon_e7, alt_m) reports."""
    point = None if home is None else GeoPoint(home[0] * 1e-7, home[1] * 1e-7, home[2])
    return VehicleState(home=point, rtl_alt_m=rtl, notes=tuple(notes))


# ------------------------------------------------------------------------------ settings


def test_settings_have_only_what_the_bridge_uses():
    names = {f.name for f in dataclasses.fields(BridgeSettings)}
    # nothing of the planner's goal handling is invented
    assert not names & {'default_altitude_agl_m', 'start_source', 'start', 'max_path_poses',
                        'replan_on_map_update', 'path_spacing_m'}
    # the shared parameters are the planner's own declarations
    for name in TERRAIN_PARAMETERS + PLANNER_PARAMETERS:
        assert SPECS[name] is PLANNER_SPECS[name]
    assert 'default_altitude_agl_m' not in SPECS and 'time_budget_s' not in SPECS
    settings = settings_from_values({})
    assert settings.terrain.map_mode == PLANNER_SPECS['map_mode'].default
    assert settings.planner.d_t_max == PLANNER_SPECS['d_t_max'].default
    assert settings.speed_m_s is None and settings.target_system is None
    assert dict(settings.link)['heartbeat_timeout_s'] == uploader.DEFAULT_HEARTBEAT_TIMEOUT_S
    frozen = settings_from_values({'d_t_min': 20.0, 'd_t_max': 50.0, 'max_climb_deg': 30.0,
                                   'elevation.resolution': 2.5, 'elevation.flip_rows': True})
    assert frozen.planner.d_t_min == 20.0 and frozen.planner.limits.max_climb_deg == 30.0
    assert frozen.terrain.elevation_resolution == 2.5 and frozen.terrain.elevation_flip_rows
    with pytest.raises(dataclasses.FrozenInstanceError):
        frozen.auto_upload = True


@pytest.mark.parametrize('values, reason', [
    ({'autopilot': 'px4', 'alt_frame': 'terrain'}, 'not supported by PX4'),
    ({'autopilot': 'inav'}, "autopilot must be one of ardupilot, px4, got 'inav'"),
    ({'connection_url': 'http://vehicle'}, 'connection_url must be a pymavlink connection'),
    ({'origin_source': 'gps'}, 'origin_source must be one of auto, parameters, terrain'),
    ({'threats.x': [1.0]}, 'same length'),
    ({'takeoff_alt_m': 0.5}, 'takeoff_alt_m must be 0 (automatic) or >= 1 m'),
    ({'d_t_min': 50.0, 'd_t_max': 40.0}, 'd_t_max'),
    ({'map_mode': 'height'}, 'map_mode must be one of auto, elevation, occupancy'),
    ({'dem_path': 'a.tif', 'scenario_path': 'b.yaml'}, 'not both'),
    ({'default_altitude_agl_m': 100.0}, "unknown parameter(s) ['default_altitude_agl_m']"),
])
def test_invalid_settings_name_the_parameter(values, reason):
    with pytest.raises(ValueError) as info:
        settings_from_values(values)
    assert reason in str(info.value)


# ------------------------------------------------------------------------------ the gate


def _succeeded(plan, goal_id=4, **extra):
    return {'state': 'succeeded', 'code': 'OK', 'reason': '', 'goal_id': goal_id,
            'poses': len(plan.path), 'path_stamp': list(divmod(plan.stamp_ns, 10 ** 9)),
            **extra}


def test_planner_status_names_the_path_by_its_stamp():
    path = np.array([[0.0, 0.0, 50.0], [100.0, 0.0, 50.0], [200.0, 10.0, 60.0]])
    plan = _plan(path, status_index=1)
    idle = (1, {'state': 'idle', 'code': '', 'goal_id': None})
    verdict = logic.planner_verdict(plan, [idle, (2, _succeeded(plan))], True)
    assert (verdict.kind, verdict.goal_id) == ('ok', 4)
    assert verdict.text == 'planner status succeeded (goal 4)'
    # nothing decided yet: wait (the node waits for the next status or its timeout)
    planning = (2, {'state': 'planning', 'code': '', 'goal_id': 5})
    assert logic.planner_verdict(plan, [idle, planning], True).kind == 'wait'
    # without the planner's status topic nothing is checked
    assert logic.planner_verdict(plan, [], False) == logic.Verdict(
        'ok', 'planner status not available')
    # the next terminal status names another Path: refused
    other = _succeeded(plan, goal_id=5, path_stamp=list(divmod(plan.stamp_ns + 1, 10 ** 9)))
    refused = logic.planner_verdict(plan, [idle, (2, other)], True)
    assert refused.kind == 'refuse' and "is 'succeeded'" in refused.text
    assert 'goal 5' in refused.text
    failed = (2, {'state': 'failed', 'code': 'NO_ROUTE', 'reason': '', 'goal_id': 5})
    refused = logic.planner_verdict(plan, [idle, failed], True)
    assert refused.kind == 'refuse' and "'failed' (NO_ROUTE, goal 5)" in refused.text
    # a terminal status from before the Path does not refuse it
    old = (1, {'state': 'failed', 'code': 'NO_ROUTE', 'goal_id': 3})
    assert logic.planner_verdict(plan, [old], True).kind == 'wait'
    # the same stamp with another pose count is not this Path
    assert logic.planner_verdict(plan, [(2, _succeeded(plan, poses=2))], True).kind == \
        'refuse'


def test_a_status_without_a_path_stamp_must_have_exactly_the_end_points():
    path = np.array([[0.1, 0.2, 50.3], [100.0, 0.0, 50.0], [200.7, 10.1, 60.9]])
    plan = _plan(path)
    status = {'state': 'succeeded', 'goal_id': 2, 'poses': 3,
              'start': path[0].tolist(), 'goal': path[-1].tolist()}
    assert logic.planner_verdict(plan, [(1, status)], True).goal_id == 2
    moved = dict(status, goal=(path[-1] + [0.0, 0.0, 1e-9]).tolist())
    assert logic.planner_verdict(plan, [(1, moved)], True).kind == 'refuse'


def test_plan_problems():
    settings = settings_from_values({})
    good = np.array([[0.0, 0.0, 10.0], [10.0, 0.0, 10.0]])
    assert logic.plan_problem(good, 'map', settings) == ''
    assert logic.plan_problem(good, 'odom', settings) == \
        "plan frame 'odom' is not 'map' (no tf2)"
    assert logic.plan_problem(good[:1], 'map', settings) == \
        'plan has 1 poses; at least 2 are needed'
    bad = good.copy()
    bad[1, 2] = np.nan
    assert logic.plan_problem(bad, 'map', settings) == 'plan has non-finite positions'


def test_upload_decision(world, built):
    plan = _plan(world.path)
    build = built
    items = len(build.mission.items)
    assert logic.upload_decision(None, None, '', None) == (
        'refuse', 'nothing to upload: no plan received')
    assert logic.upload_decision(plan, None, '', (1, True)) == (
        'refuse', 'already uploading plan 1')
    assert logic.upload_decision(plan, None, '', (1, False)) == (
        'flag', 'upload of plan 1 starts when its mission is built')
    assert logic.upload_decision(plan, build, '', None) == (
        'start', f'upload of plan 1 ({items} items) started')
    assert logic.upload_decision(plan, None, 'not verified: x', None) == (
        'refuse', 'not verified: x')
    # built for other settings or terrain: built and verified again, then uploaded
    action, message = logic.upload_decision(plan, None, '', None, stale=True)
    assert action == 'start' and 'built again for the current settings' in message
    assert logic.upload_decision(plan, None, 'not verified: x', None, stale=True)[0] == \
        'refuse'
    assert logic.upload_decision(plan, None, '', None) == (
        'refuse', 'nothing to upload: plan 1 has no mission')
    assert logic.upload_decision(plan, None, NO_HOME_REASON, None)[1] == (
        f'nothing to upload: plan 1 has no mission ({NO_HOME_REASON})')


NO_HOME_REASON = 'the vehicle reports no home position yet'


# ------------------------------------------------------------------------------ build


def test_build_is_the_verified_mission_of_agwo_mission(world, built):
    settings, build = _settings(world), built
    assert build.verified and build.report['ok']
    assert build.info['origin'].startswith('georeference of scenario bridge_test')
    assert build.info['home_alt'] == 'origin.alt + the terrain under the first pose'
    # built with the start as home; for the vehicle standing there: the test's mission
    checked = logic.for_vehicle(build, world.path, settings, _state(world.home))
    assert list(checked.mission.items) == list(world.mission().items)
    report = logic.status_report(checked.report())
    assert report['home_source'] == "the vehicle's HOME_POSITION"
    assert report['fidelity']['max_deviation_h_m'] <= 10.0
    assert [leg['name'] for leg in report['flight']] == ['takeoff', 'first leg', 'mission',
                                                         'landing']


def test_refusals_of_the_build(world, terrain):
    settings = _settings(world)
    with pytest.raises(Refused) as info:
        logic.build_mission_for_plan(world.unsafe_path, settings, terrain)
    assert str(info.value).startswith('not verified: unsafe mission: the unthinned path is '
                                      'not safe: TERRAIN_CLEARANCE')
    assert info.value.verified is False
    with pytest.raises(Refused) as info:
        logic.build_mission_for_plan(world.path, settings, None)
    assert str(info.value) == logic.NO_TERRAIN
    # without terrain and origin parameters: no origin
    bare = _settings(world, scenario_path='', allow_unverified=True)
    with pytest.raises(Refused, match='no geodetic origin'):
        logic.build_mission_for_plan(world.path, bare, None)
    unverified = logic.build_mission_for_plan(
        world.path, _settings(world, scenario_path='', allow_unverified=True,
                              **{'origin.lat': ORIGIN[0], 'origin.lon': ORIGIN[1]}), None)
    assert unverified.verified is False and unverified.report is None
    assert unverified.mission.items[-1].command == 21            # the return became a landing


def test_the_vehicle_decides_home_and_rtl(world, terrain, built):
    settings, build = _settings(world), built
    with pytest.raises(Refused, match='the vehicle reports no home position yet') as info:
        logic.for_vehicle(build, world.path, settings, _state(notes=('no fix',)))
    assert '(no fix)' in str(info.value) and info.value.verified is False
    far = home_near(ORIGIN, east_m=world.path[0, 0] + 10000.0, north_m=world.path[0, 1],
                    up_m=world.home[2] - ORIGIN[2])
    with pytest.raises(Refused, match=r"home is (9999\.\d|10000\.\d) m from the plan's start "
                       r'\(limit 10 m\)'):
        logic.for_vehicle(build, world.path, settings, _state(far))
    rtl = _settings(world, end_action='rtl', rtl_alt_m=200.0)
    with pytest.raises(Refused, match='did not report its RTL altitude'):
        logic.for_vehicle(logic.build_mission_for_plan(world.path, rtl, terrain), world.path,
                          rtl, _state(world.home, rtl=None))


def test_the_vehicles_rtl_altitude_through_the_peak_is_refused(world, terrain):
    # RTL at 10 m above a home at 200 m flies through the 260 m peak
    rtl = _settings(world, end_action='rtl', rtl_alt_m=200.0)
    build = logic.build_mission_for_plan(world.path, rtl, terrain)
    assert build.report['rtl_alt_m'] == 200.0
    with pytest.raises(Refused, match='end action rtl refused: rtl leg: TERRAIN_CLEARANCE'):
        logic.for_vehicle(build, world.path, rtl, _state(world.home, rtl=10.0))


def test_the_default_end_action_is_a_verified_return_path(world, terrain):
    settings = _settings(world, end_action='return')
    build = logic.build_mission_for_plan(world.path, settings, terrain)
    assert build.return_path is not None and build.return_path[0].tolist() == \
        world.path[-1].tolist()
    report = logic.status_report(build.report)
    assert report['return_fidelity']['max_deviation_h_m'] <= 10.0
    assert [leg['name'] for leg in report['flight']] == ['takeoff', 'first leg', 'mission',
                                                         'return', 'landing']
    # the return path is planned once: the rebuild for the vehicle reuses it
    checked = logic.for_vehicle(build, world.path, settings, _state(world.home))
    assert checked.return_fidelity is not None


def test_an_occupancy_map_is_verified_with_the_planners_derived_clearances(world):
    settings = settings_from_values({'map_mode': 'auto'})
    store = TerrainStore()
    from agwo_planner.ros.conversions import GridGeometry

    values = np.zeros((21, 41), dtype=np.int8)
    values[10, 20] = 100
    store.set_map(GridGeometry(41, 21, 5.0, 0.0, 0.0, 'map'), values, 'map', settings.terrain)
    occupancy = assemble(store.inputs, settings.terrain)
    assert occupancy.map_mode == 'occupancy'
    derived = logic.for_terrain(settings, occupancy)
    # the planner's numbers for a 200 m map: altitude 10 m, d_t_min 4 m, d_t_max 20 m
    assert (derived.planner.d_t_min, derived.planner.d_t_max) == (4.0, 20.0)
    kept = settings_from_values({'d_t_min': 2.0}, explicit={'d_t_min'})
    assert logic.for_terrain(kept, occupancy).planner.d_t_min == 2.0
    assert logic.for_terrain(settings, None) is settings


# ------------------------------------------------------------------------------ upload


@pytest.fixture
def peer(world):
    started = Peers(world.home)
    yield started
    started.close()


def test_upload_over_a_kept_link(world, built, peer):
    autopilot = peer()
    settings = _settings(world, connection_url=f'udpout:127.0.0.1:{autopilot.port}')
    build = built
    link = logic.Link()
    phases = []
    try:
        for k in range(2):
            mission, report, result = logic.upload(
                link, build, world.path, settings, threading.Event(),
                lambda phase, message, mission, detail: phases.append(phase))
            assert autopilot.uploads == k + 1 and autopilot.mission == list(mission.items)
            assert list(mission.items) == list(world.mission().items)
            assert result.ack == 'MAV_MISSION_ACCEPTED' and report['ok']
            assert link.conn is not None and link.target.system == 1
        assert phases[0] == 'connect' and 'upload' in phases
    finally:
        link.close(final=True)
    with pytest.raises(uploader.MissionCancelledError, match='node shutting down'):
        logic.upload(link, build, world.path, settings, threading.Event())


def test_a_cancelled_or_failed_upload_is_never_a_success(world, built, peer):
    autopilot = peer(never_ack=True)
    settings = _settings(world, connection_url=f'udpout:127.0.0.1:{autopilot.port}',
                         item_timeout_s=5.0)
    build = built
    link, cancel = logic.Link(), threading.Event()
    last = len(build.mission.items) - 1

    def progress(phase, message, mission, detail):
        if detail is not None and detail.done == last + 1:
            cancel.set()                    # every item sent, the ACK withheld: cancel

    try:
        with pytest.raises(uploader.MissionCancelledError) as info:
            logic.upload(link, build, world.path, settings, cancel, progress)
        state, fields = logic.outcome(info.value)
        assert state == logic.CANCELLED and fields['result_name'] == 'CANCELLED'
        assert wait_for(lambda: MAV_MISSION_OPERATION_CANCELLED in autopilot.gcs_acks, 5.0)
        assert autopilot.uploads == 0 and link.conn is not None        # the link is kept
    finally:
        link.close()
    denied = peer(count_result=MAV_MISSION_DENIED)
    settings = dataclasses.replace(settings, url=f'udpout:127.0.0.1:{denied.port}')
    with pytest.raises(uploader.MissionUploadError) as info:
        logic.upload(link, build, world.path, settings, threading.Event())
    state, fields = logic.outcome(info.value)
    assert state == logic.FAILED and fields['result_name'] == 'MAV_MISSION_DENIED'
    assert fields['reason'].startswith('upload failed (MAV_MISSION_DENIED)')
    assert link.conn is None                        # closed: the next upload reconnects
    nohome = peer(home=NO_HOME)
    settings = dataclasses.replace(settings, url=f'udpout:127.0.0.1:{nohome.port}')
    try:
        with pytest.raises(Refused, match='no home position'):
            logic.upload(link, build, world.path, settings, threading.Event())
        assert not [e for e in nohome.events if e[0] == 'count']        # nothing sent
    finally:
        link.close()


# ------------------------------------------------------------------------------ status


def test_outcomes_and_diagnostic_levels():
    state, fields = logic.outcome(Refused('not verified: x', verified=False))
    assert (state, fields['refused'], fields['verified']) == (logic.FAILED, True, False)
    state, fields = logic.outcome(RuntimeError('boom'))
    assert state == logic.FAILED and fields['result_name'] == 'INTERNAL_ERROR'
    assert logic.diagnostic_level({'state': 'uploaded', 'verified': True, 'items': 5}, '') == \
        'OK'
    assert logic.diagnostic_level({'state': 'uploaded', 'verified': False, 'items': 5}, '') == \
        'WARN'
    assert logic.diagnostic_level({'state': 'cancelled'}, '') == 'WARN'
    assert logic.diagnostic_level({'state': 'idle'}, 'invalid parameters: x') == 'ERROR'
    assert logic.diagnostic_level({'state': 'failed'}, '') == 'ERROR'


def test_status_message_fields(world, built):
    settings, build = _settings(world), built
    plan = _plan(world.path, number=3)
    status = logic.status_message(logic.IDLE, 'ready', settings=settings, plan=plan,
                                  mission=build.mission, report=build.report, verified=True,
                                  stamp=12.5, goal_id=7, duration_s=float('nan'))
    assert status['plan_id'] == 3 and status['goal_id'] == 7 and status['stamp'] == 12.5
    assert status['items'] == len(build.mission.items)
    assert status['path_points'] == len(world.path) and status['duration_s'] is None
    assert status['verification']['ok'] and status['end_action'] == 'land'
    empty = logic.status_message(logic.FAILED, 'bad', settings=None)
    assert empty['plan_id'] is None and empty['autopilot'] is None and empty['items'] == 0
