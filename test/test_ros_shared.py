# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The shared pure parts of the nodes: codes, terrain inputs, the job runner (no rclpy.init)."""

import json
import threading
import time

from agwo_planner.codes import Code, JobState, nav2_code
from agwo_planner.env.model import GaussianPeak, Grid
from agwo_planner.planning import planner, route, verify
from agwo_planner.planning.planner import PlannerConfig
from agwo_planner.ros import terrain_input as ti
from agwo_planner.ros.conversions import GridGeometry, TerrainSource
from agwo_planner.ros.jobs import DONE, JobRunner
from agwo_planner.ros.params import NodeSettings
import numpy as np
import pytest

SETTINGS = NodeSettings(planner=PlannerConfig(), map_mode='auto')


# ---------------------------------------------------------------------- codes


def test_codes_are_strings_with_nav2_numbers():
    assert Code.NO_ROUTE == 'NO_ROUTE' and f'{Code.TIMEOUT}' == 'TIMEOUT'
    assert str(Code.OK) == 'OK'
    assert json.dumps({'c': Code.GOAL_OCCUPIED}) == '{"c": "GOAL_OCCUPIED"}'
    assert [Code(n).nav2 for n in ('TF_ERROR', 'START_OUTSIDE_MAP', 'GOAL_OUTSIDE_MAP',
                                   'START_OCCUPIED', 'GOAL_OCCUPIED', 'TIMEOUT',
                                   'NO_VALID_PATH')] == [202, 203, 204, 205, 206, 207, 208]
    assert Code.OK.nav2 == 0 and Code.CANCELLED.nav2 is None
    assert nav2_code('NO_ROUTE') == 208 and nav2_code('SOMETHING_ELSE') == 200
    assert Code.endpoint('start', 'OCCUPIED') is Code.START_OCCUPIED
    assert Code.endpoint('goal', 'OUTSIDE_MAP') is Code.GOAL_OUTSIDE_MAP
    with pytest.raises(ValueError, match="'start' or 'goal'"):
        Code.endpoint('waypoint', 'OCCUPIED')
    assert JobState.CANCELLED == 'cancelled' and Code.CANCELLED == 'CANCELLED'


def test_planning_modules_use_the_shared_codes():
    for module in (verify, planner, route):
        for name in ('OK', 'NO_ROUTE', 'CANCELLED', 'TIMEOUT', 'NO_VALID_PATH',
                     'START_OCCUPIED', 'TERRAIN_CLEARANCE'):
            if hasattr(module, name):
                assert getattr(module, name) is Code[name]


def test_verify_reports_enum_codes_for_an_endpoint_outside_the_map():
    from agwo_planner.env.model import Environment
    env = Environment.from_dem(Grid(np.zeros((3, 3)), 0.0, 0.0, 10.0, 10.0))
    report = verify.check_endpoint(env, (50.0, 5.0, 20.0), 5.0, 'goal')
    assert report.code is Code.GOAL_OUTSIDE_MAP
    report = verify.check_endpoint(env, (5.0, 5.0, 1.0), 5.0, 'start')
    assert report.code is Code.START_OCCUPIED


# ---------------------------------------------------------------------- map mode


@pytest.mark.parametrize('values, mode', [
    ([[-1, 0], [100, 0]], 'occupancy'),        # map_server trinary
    ([[0, 0], [0, 70]], 'occupancy'),          # thresholded at 65
    ([[0, 0], [0, 0]], 'occupancy'),           # flat and free either way
    ([[0, 10], [20, 100]], 'elevation'),       # intermediate values are heights
    ([[-1, 3], [0, 0]], 'elevation'),
])
def test_auto_map_mode_reads_map_server_grids_as_occupancy(values, mode):
    assert ti.resolve_map_mode(np.array(values, dtype=np.int8), 'auto', 65) == mode
    assert ti.resolve_map_mode(np.array(values), 'elevation') == 'elevation'
    with pytest.raises(ValueError, match='map_mode must be one of'):
        ti.resolve_map_mode(np.array(values), 'height')


# ---------------------------------------------------------------------- terrain inputs


def _geometry(nx=4, ny=3, res=2.0):
    return GridGeometry(nx, ny, res, 0.0, 0.0, 'map')


def test_store_versions_inputs_ignores_repeats_and_checks_frames():
    store = ti.TerrainStore()
    values = np.zeros((3, 4), dtype=np.int8)
    values[1, 2] = 100
    assert store.set_map(_geometry(), values, 'map', SETTINGS) == 'occupancy'
    assert store.inputs.versions == (1, None, None)
    assert store.set_map(_geometry(), values.copy(), 'map', SETTINGS) is None
    assert store.inputs.versions == (1, None, None)
    with pytest.raises(ValueError, match="map frame 'odom' is not the planning frame"):
        store.set_map(_geometry(), values, 'odom', SETTINGS)
    with pytest.raises(ValueError, match='elevation image is 2 x 2 but the map is 4 x 3'):
        store.set_image(np.zeros((2, 2)), 'map', SETTINGS)
    assert store.set_image(np.full((3, 4), 5.0), 'map', SETTINGS)
    assert not store.set_image(np.full((3, 4), 5.0), 'map', SETTINGS)
    assert store.inputs.versions == (1, 2, None)
    assert store.inputs.summary() == 'map 4x3@2m, elevation image'


def test_an_image_without_a_map_or_resolution_is_rejected_with_the_remedy():
    store = ti.TerrainStore()
    with pytest.raises(ValueError, match='elevation.resolution parameter'):
        store.set_image(np.zeros((2, 2)), 'map', SETTINGS)
    with pytest.raises(ValueError, match='no known pixel'):
        store.set_image(np.full((2, 2), np.nan), 'map', SETTINGS)


def test_assemble_an_occupancy_map_blocks_cells_on_flat_ground():
    store = ti.TerrainStore()
    values = np.zeros((3, 4), dtype=np.int8)
    values[0, 0] = -1
    values[2, 3] = 100
    store.set_map(_geometry(), values, 'map', SETTINGS)
    terrain = ti.assemble(store.inputs, SETTINGS)
    assert terrain.map_mode == 'occupancy'
    assert np.all(terrain.source.dem.heights == 0.0)
    assert terrain.blocked[0, 0] and terrain.blocked[2, 3] and terrain.blocked.sum() == 2
    assert terrain.source.description == 'map 4 x 3 (occupancy)'


def test_assemble_merges_a_paired_image_and_the_newest_input_wins():
    store = ti.TerrainStore()
    store.set_map(_geometry(), np.full((3, 4), 5, dtype=np.int8), 'map', SETTINGS)
    terrain = ti.assemble(store.inputs, SETTINGS)
    assert terrain.map_mode == 'elevation' and np.all(terrain.source.dem.heights == 50.0)
    image = np.full((3, 4), 7.0)
    image[1, 1] = np.nan
    store.set_image(image, 'map', SETTINGS)
    terrain = ti.assemble(store.inputs, SETTINGS)
    assert np.all(terrain.source.dem.heights == 7.0) and terrain.blocked.sum() == 1
    peak = GaussianPeak(1.0, 1.0, 30.0, 2.0, 2.0)
    dem = Grid(np.full((3, 3), 2.0), 0.0, 0.0, 5.0, 5.0)
    store.set_file(TerrainSource(dem, None, None, peaks=(peak,), description='DEM x'),
                   start=(1.0, 1.0, 9.0))
    terrain = ti.assemble(store.inputs, NodeSettings(planner=PlannerConfig(), h_min_m=3.0))
    assert terrain.map_mode is None and terrain.source.h_min == 3.0
    assert terrain.env.terrain.shape[0] >= 3 and len(terrain.env.peaks) == 1
    # a newer map replaces the file's terrain but keeps its threats
    store.set_map(_geometry(), np.full((3, 4), 1, dtype=np.int8), 'map', SETTINGS)
    terrain = ti.assemble(store.inputs, SETTINGS)
    assert terrain.source.peaks == (peak,) and 'map 4 x 3' in terrain.source.description
    assert ti.assemble(ti.TerrainInputs(), SETTINGS) is None


def test_cache_builds_once_per_key_and_not_when_cancelled():
    store = ti.TerrainStore()
    store.set_map(_geometry(), np.zeros((3, 4), dtype=np.int8), 'map', SETTINGS)
    cache = ti.TerrainCache()
    first, key = cache.terrain(store.inputs, SETTINGS)
    again, key2 = cache.terrain(store.inputs, SETTINGS)
    assert again is first and key2 == key
    store.set_map(_geometry(), np.ones((3, 4), dtype=np.int8), 'map', SETTINGS)
    cancelled = threading.Event()
    cancelled.set()
    assert cache.terrain(store.inputs, SETTINGS, cancelled) == (None, None)
    values = np.zeros((3, 4), dtype=np.int8)
    values[1, 1] = 100
    store.set_map(_geometry(), values, 'map', SETTINGS)
    terrain, key = cache.terrain(store.inputs, SETTINGS)
    walled = cache.walled(key, terrain, 40.0)
    assert cache.walled(key, terrain, 40.0) is walled
    assert float(walled.terrain.heights.max()) == 40.0


# ---------------------------------------------------------------------- job runner


def _runner(work):
    woken = threading.Event()
    runner = JobRunner(work, woken.set, lambda job, exc: ('error', repr(exc)), name='t')
    return runner, woken


def test_runner_delivers_the_outcome_on_drain_and_clears_the_current_job():
    runner, woken = _runner(lambda job: job.request * 2)
    job, old = runner.start(21, 'plan')
    assert old is None and runner.current is job
    assert woken.wait(10.0)
    job.thread.join(10.0)
    events = runner.drain()
    assert [(e.kind, e.payload, e.current) for e in events] == [(DONE, 42, True)]
    assert runner.current is None and runner.join(1.0) == []


def test_a_new_job_preempts_the_running_one_whose_result_is_stale():
    gate = threading.Event()

    def work(job):
        if job.request == 'slow':
            job.event.wait(10.0)          # cooperative cancellation
            return 'stopped' if job.cancelled else 'finished'
        gate.wait(10.0)
        return 'fast'

    runner, _ = _runner(work)
    slow, _ = runner.start('slow')
    fast, old = runner.start('fast')
    assert old is slow and slow.cancelled and slow.preempted_at is not None
    slow.thread.join(10.0)
    gate.set()
    fast.thread.join(10.0)
    events = {e.job.request: e for e in runner.drain()}
    assert (events['slow'].payload, events['slow'].current) == ('stopped', False)
    assert (events['fast'].payload, events['fast'].current) == ('fast', True)


def test_posts_and_errors_reach_the_executor_side():
    def work(job):
        runner.post(job, 'progress', 1)
        raise RuntimeError('boom')

    runner, _ = _runner(work)
    job, _ = runner.start(None)
    job.thread.join(10.0)
    events = runner.drain()
    assert [e.kind for e in events] == ['progress', DONE]
    assert events[1].payload == ('error', "RuntimeError('boom')")
    assert runner.cancel() is None


def test_rewake_wakes_again_only_for_events_left_waiting():
    wakes = []
    runner = JobRunner(lambda job: 'done', lambda: wakes.append(time.monotonic()),
                       lambda job, exc: None, name='t')
    assert not runner.rewake(min_age_s=0.0)          # nothing queued
    job, _ = runner.start(None)
    job.thread.join(10.0)
    assert len(wakes) == 1 and runner.pending         # the one wake was "lost"
    assert not runner.rewake(min_age_s=60.0)          # too recent to count as lost
    assert runner.rewake(min_age_s=0.0) and len(wakes) == 2 and runner.rewakes == 1
    assert [e.kind for e in runner.drain()] == [DONE]
    assert not runner.rewake(min_age_s=0.0) and runner.rewakes == 1


def test_cancel_detaches_the_job():
    runner, _ = _runner(lambda job: job.event.wait(10.0))
    job, _ = runner.start(None)
    assert runner.cancel() is job and job.cancelled and runner.current is None
    job.thread.join(10.0)
    (event,) = runner.drain()
    assert event.payload is True and not event.current
