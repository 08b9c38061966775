# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The planner node's job logic without a node: PlanRequest -> execute -> judge -> status.

These are the node's decisions (map reading, map-derived defaults, start and goal
checks, GetPlan tolerance, what a finished job means, the status JSON) run as plain
functions, without rclpy.init or spinning.
"""

import json
import threading
import time

from agwo_planner.codes import Code, JobState
from agwo_planner.env.model import Environment, Grid
from agwo_planner.planning.planner import PlanResult
from agwo_planner.planning.verify import verify_path
from agwo_planner.ros import plan_job as pj
from agwo_planner.ros import terrain_input as ti
from agwo_planner.ros.conversions import GridGeometry
from agwo_planner.ros.params import occupancy_defaults, settings_from_parameters
import numpy as np
import pytest

#: A map_server-style grid: 100 m x 100 m of 0.5 m cells, values -1 / 0 / 100.
RES, N = 0.5, 200
START = (10.0, 50.0, 0.0)
GOAL = (90.0, 50.0, 0.0)
ENCLOSED = (85.0, 85.0, 0.0)


def nav2_values():
    """Return the int8 cells: an unknown strip, a block across the line, a closed box."""
    v = np.zeros((N, N), np.int8)
    v[:, :4] = -1
    v[60:140, 90:110] = 100            # x 45..55 m, y 30..70 m: between START and GOAL
    v[150:190, 150:190] = 100          # a box around ENCLOSED ...
    v[156:184, 156:184] = 0            # ... with a free inside
    return v


def _store(values=None, settings=None):
    store = ti.TerrainStore()
    values = nav2_values() if values is None else values
    store.set_map(GridGeometry(N, N, RES, 0.0, 0.0, 'map'), values, 'map',
                  settings or settings_from_parameters({}, explicit=()))
    return store


def _request(goal=GOAL, *, params=None, start=START, tolerance=0.0, store=None, frame='map'):
    params = params or {}
    settings = settings_from_parameters(params, explicit=set(params))
    store = store or _store(settings=settings)
    start_input = None if start is None else pj.StartInput(start, 'map', 'get_plan')
    goal = pj.Goal(1, goal, frame, time.monotonic(), 'get_plan', tolerance, start_input)
    return pj.PlanRequest(goal, 'get_plan', settings, store.inputs)


def _run(request, cancelled=None):
    return pj.execute(request, ti.TerrainCache(), cancelled or threading.Event())


def _truth(walls):
    """Rebuild the planning terrain independently: flat ground, blocked cells as walls."""
    v = nav2_values()
    h = np.where((v < 0) | (v >= 65), walls, 0.0)
    return Environment.from_dem(Grid(h, RES / 2, RES / 2, RES, RES))


def test_a_nav2_occupancy_map_plans_at_metre_scale_with_default_parameters():
    outcome = _run(_request())
    result = outcome.result
    assert result.success and result.code is Code.OK, result.reason
    assert outcome.map_mode == 'occupancy'
    derived = occupancy_defaults(100.0)
    assert derived['default_altitude_agl_m'] == 5.0 and derived['d_t_min'] == 2.0
    assert outcome.settings.default_altitude_agl_m == 5.0
    assert outcome.config.d_t_min == 2.0 and outcome.config.d_t_max == 10.0
    assert outcome.ceiling == pytest.approx(15.0)               # 0 + d_t_max + z_margin
    pts = outcome.points
    np.testing.assert_allclose(pts[0], [10.0, 50.0, 5.0])
    np.testing.assert_allclose(pts[-1], [90.0, 50.0, 5.0])
    assert pts[:, 2].min() >= 2.0 and pts[:, 2].max() < 15.0
    assert verify_path(_truth(outcome.ceiling), pts, d_t_min=2.0).ok
    length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    assert 80.0 < length < 120.0 and len(pts) < 400               # around the block
    print(f'\nnav2 map, default parameters: {length:.1f} m, {len(pts)} poses, z '
          f'{pts[:, 2].min():.2f}..{pts[:, 2].max():.2f} m, plan {result.runtime_s:.2f} s')


def test_an_enclosed_goal_answers_no_route_with_the_nav2_code():
    outcome = _run(_request(ENCLOSED))
    assert outcome.result.code is Code.NO_ROUTE and outcome.points is None
    assert Code.NO_ROUTE.nav2 == 208
    verdict = pj.judge(outcome, cancelled=False, terrain_changed=False, publish_if_safe=False)
    assert (verdict.action, verdict.state, verdict.code) == ('failed', JobState.FAILED,
                                                             Code.NO_ROUTE)


def test_explicit_parameters_win_over_the_map_derived_defaults():
    outcome = _run(_request(params={'default_altitude_agl_m': 8.0, 'd_t_min': 3.0}))
    assert outcome.result.success, outcome.result.reason
    assert outcome.config.d_t_min == 3.0 and outcome.config.d_t_max == 10.0
    np.testing.assert_allclose(outcome.points[0], [10.0, 50.0, 8.0])
    # a 2 m flight altitude is accepted for a map that derives d_t_min ...
    settings_from_parameters({'default_altitude_agl_m': 2.0},
                             explicit={'default_altitude_agl_m'})
    # ... but not for elevation maps, whose d_t_min stays 10 m
    with pytest.raises(ValueError, match=r'must be >= d_t_min \(10.0\)'):
        settings_from_parameters({'default_altitude_agl_m': 2.0, 'map_mode': 'elevation'},
                                 explicit={'default_altitude_agl_m', 'map_mode'})
    elevation = np.full((N, N), 3, np.int8)
    request = _request(params={'default_altitude_agl_m': 2.0},
                       store=_store(elevation))
    outcome = _run(request)
    assert outcome.map_mode == 'elevation' and outcome.result.code is Code.INVALID_PARAMETERS
    assert 'must be >= d_t_min (10.0)' in outcome.result.reason


def test_an_occupied_goal_moves_within_the_get_plan_tolerance_only():
    inside = (45.6, 50.0, 0.0)                   # 0.6 m into the block
    outcome = _run(_request(inside))
    assert outcome.result.code is Code.GOAL_OCCUPIED and Code.GOAL_OCCUPIED.nav2 == 206
    assert 'unknown or occupied' in outcome.result.reason
    outcome = _run(_request(inside, tolerance=2.0))
    assert outcome.result.success, outcome.result.reason
    end = outcome.points[-1]
    assert end[0] < 45.0 and abs(end[0] - inside[0]) <= 2.0 and abs(end[1] - 50.0) <= 2.0


@pytest.mark.parametrize('change, code, reason', [
    ({'frame': 'base_link'}, Code.TF_ERROR, "goal frame 'base_link' is not the planning frame"),
    ({'goal': (float('nan'), 1.0, 0.0)}, Code.INVALID_GOAL, 'goal position must be finite'),
    ({'goal': (150.0, 50.0, 0.0)}, Code.GOAL_OUTSIDE_MAP, 'outside the map'),
    ({'start': (1.0, 50.0, 0.0)}, Code.START_OCCUPIED, 'start (1.0, 50.0) is in or next to'),
])
def test_bad_goals_and_starts_get_their_codes(change, code, reason):
    outcome = _run(_request(**change))
    assert outcome.result.code is code and reason in outcome.result.reason
    assert not outcome.result.success and outcome.points is None


def test_no_map_and_cancelled_jobs():
    request = _request(store=ti.TerrainStore())
    assert _run(request).result.code is Code.NO_MAP
    cancelled = threading.Event()
    cancelled.set()
    outcome = _run(_request(), cancelled)
    assert outcome.result.code is Code.CANCELLED
    verdict = pj.judge(outcome, cancelled=True, terrain_changed=False, publish_if_safe=False)
    assert (verdict.action, verdict.state, verdict.code) == ('cancelled', JobState.CANCELLED,
                                                             Code.CANCELLED)


def test_judge_publishes_rechecks_or_keeps_a_path():
    ok = PlanResult(True, Code.OK, '', path=np.zeros((2, 3)))
    outcome = pj.PlanOutcome(result=ok, points=np.zeros((2, 3)))
    judge = pj.judge
    assert judge(outcome, cancelled=False, terrain_changed=False,
                 publish_if_safe=False).action == 'publish'
    assert judge(outcome, cancelled=False, terrain_changed=True,
                 publish_if_safe=False).action == 'recheck'
    safe = pj.PlanOutcome(result=ok, points=np.zeros((2, 3)), still_safe=True)
    assert judge(safe, cancelled=False, terrain_changed=False,
                 publish_if_safe=False).action == 'still_safe'
    assert judge(safe, cancelled=False, terrain_changed=False,
                 publish_if_safe=True).action == 'publish'
    unpublishable = pj.PlanOutcome(result=ok)
    verdict = judge(unpublishable, cancelled=False, terrain_changed=False,
                    publish_if_safe=False)
    assert verdict.code is Code.VERIFICATION_FAILED and verdict.state is JobState.FAILED


def test_status_names_the_goal_id_and_the_nav2_code():
    outcome = _run(_request(ENCLOSED))
    goal = pj.Goal(7, ENCLOSED, 'map', 0.0, 'get_plan')
    status = pj.status_record(JobState.FAILED, outcome.result.code, outcome.result.reason,
                              stamp=1.5, goal=goal, trigger='get_plan', outcome=outcome)
    text = json.dumps(status)
    back = json.loads(text)
    assert back['goal_id'] == 7 and back['state'] == 'failed' and back['code'] == 'NO_ROUTE'
    assert back['nav2_error_code'] == 208 and back['goal_source'] == 'get_plan'
    assert back['map_mode'] == 'occupancy' and back['goal'] == [85.0, 85.0, 5.0]
    idle = pj.status_record(JobState.IDLE, '', 'waiting', stamp=0.0)
    assert idle['code'] == '' and idle['nav2_error_code'] is None and idle['goal_id'] is None


def test_a_plan_over_a_stated_limit_is_refused_before_any_search():
    # 100 x 5000 x 64 samples passes the config's own work check (4.8e7 < 5e7); eight
    # no-fly zones of the map double the work, which plan() refuses before searching
    # (time_budget_s 0: no budget, which would otherwise bound the work instead)
    zones = {'no_fly.x': [5.0 + 10.0 * k for k in range(8)], 'no_fly.y': [95.0] * 8,
             'no_fly.radius': [1.0] * 8}
    outcome = _run(_request(params={'pop_size': 100, 'max_iter': 5000, 'time_budget_s': 0.0,
                                    **zones}))
    result = outcome.result
    assert result.code is Code.INVALID_PARAMETERS and not result.success
    assert result.reason.startswith('plan refused: ') and 'sample evaluations' in result.reason
    assert result.nfev == 0 and result.runtime_s < 5.0 and outcome.points is None
    fewer = {key: value[:1] for key, value in zones.items()}
    assert _run(_request(params={'pop_size': 8, 'max_iter': 20, **fewer})).result.success
