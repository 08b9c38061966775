# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Encoding, vectorized cost, dense verification and the planner facade."""

import dataclasses
import math
import threading

from agwo_planner.env.model import Environment, GaussianPeak, Grid, NoFlyZone
from agwo_planner.planning.cost import (cost_reference, CostWeights, FUEL, LENGTH, Limits,
                                        PathCost, PENALTY, THREAT, TOTAL)
from agwo_planner.planning.encoding import PathEncoding, sample_spline, spline_basis
from agwo_planner.planning.planner import plan, PlannerConfig
from agwo_planner.planning.verify import densify, turn_angles_deg, verify_path
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

START = (0.0, 5000.0, 1500.0)
GOAL = (10000.0, 5000.0, 1200.0)
FAST = PlannerConfig(pop_size=20, max_iter=80, seed=3)


def ridge_env(peak_height=2500.0, no_fly=()):
    """Return a 10 x 10 km map with one mountain on the straight line."""
    xs = np.arange(101) * 100.0
    ys = np.arange(101) * 100.0
    gx, gy = np.meshgrid(xs, ys)
    dem = Grid(100.0 + 50.0 * np.sin(gx / 1500.0) * np.cos(gy / 1700.0), 0.0, 0.0, 100.0, 100.0)
    peaks = [GaussianPeak(5000.0, 5000.0, peak_height, 1200.0, 1200.0)]
    return Environment.from_dem(dem, peaks=peaks, no_fly=no_fly, name='ridge')


def test_spline_basis_interpolates_knots_and_reproduces_lines():
    basis = spline_basis(6, np.linspace(0, 1, 6))
    assert np.allclose(basis, np.eye(6), atol=1e-12)
    line = np.linspace(0, 1, 6)[:, None] * np.array([[10.0, -4.0, 2.0]])
    dense = spline_basis(6, 50) @ line
    assert np.allclose(dense, np.linspace(0, 1, 50)[:, None] * [[10.0, -4.0, 2.0]])


def test_station_encoding_decode_encode_round_trip():
    env = ridge_env()
    enc = PathEncoding.build('stations', START, GOAL, 5, env.extent, (150.0, 3000.0))
    assert enc.n_dim == 10
    rng = np.random.default_rng(0)
    x = enc.bounds[:, 0] + rng.random(enc.n_dim) * np.diff(enc.bounds, axis=1)[:, 0]
    knots = enc.decode(x[None])[0]
    assert np.allclose(knots[0], START) and np.allclose(knots[-1], GOAL)
    # waypoints sit at their stations along the axis, in order
    assert np.allclose(knots[1:-1, 0], np.arange(1, 6) / 6 * 10000.0)
    assert np.allclose(enc.encode(knots), x)
    M, c = enc.affine()
    assert np.allclose((x @ M + c).reshape(-1, 3), knots)
    # every waypoint allowed by the bounds is inside the map
    corners = enc.decode(np.stack([enc.bounds[:, 0], enc.bounds[:, 1]]))
    assert env.terrain.contains(corners[..., 0], corners[..., 1]).all()


def test_free3d_encoding_round_trip_and_bounds():
    env = ridge_env()
    enc = PathEncoding.build('free3d', START, GOAL, 4, env.extent, (150.0, 3000.0))
    x = np.array([1000, 1000, 500, 3000, 8000, 700, 6000, 6000, 900, 9000, 2000, 1100.0])
    knots = enc.decode(x[None])[0]
    assert np.allclose(knots[1:-1].reshape(-1), x)
    M, c = enc.affine()
    assert np.allclose(x @ M + c, knots.reshape(-1))
    with pytest.raises(ValueError, match='encoding'):
        PathEncoding.build('polar', START, GOAL, 4, env.extent, (0, 1))
    with pytest.raises(ValueError, match='n_waypoints'):
        PathEncoding.build('stations', START, GOAL, 0, env.extent, (0, 1))


@pytest.mark.parametrize('limits', [Limits(), Limits(30.0, 40.0, 800.0, 2600.0)])
def test_numba_cost_equals_numpy_reference(limits):
    env = ridge_env(no_fly=[NoFlyZone(3000.0, 6500.0, 600.0)])
    enc = PathEncoding.build('stations', START, GOAL, 6, env.extent, (150.0, 3000.0))
    cost = PathCost(env, enc, CostWeights(), 10.0, 300.0, n_samples=48, limits=limits)
    rng = np.random.default_rng(1)
    X = enc.bounds[:, 0] + rng.random((40, enc.n_dim)) * np.diff(enc.bounds, axis=1)[:, 0]
    fast = cost.breakdown(X)
    slow = cost_reference(cost, X)
    assert np.allclose(fast, slow, rtol=1e-9, atol=1e-7)
    assert fast.shape == (40, 5) and cost(X).shape == (40,)
    assert np.allclose(fast[:, TOTAL], fast[:, FUEL] + fast[:, THREAT] + fast[:, PENALTY])


def test_cost_of_a_known_path_matches_eqs_4_to_9():
    # flat ground at 0, one cone far away: a straight level path has fuel = L km and no threat
    flat = Environment.from_dem(Grid(np.zeros((11, 11)), 0, 0, 1000.0, 1000.0))
    enc = PathEncoding.build('stations', (0, 5000, 500), (10000, 5000, 500), 3, flat.extent,
                             (20.0, 900.0))
    cost = PathCost(flat, enc, CostWeights(1.0, 10.0, 1.0), 10.0, 300.0, n_samples=32)
    straight = np.array([[0, 0, 0, 500, 500, 500.0]])
    parts = cost.breakdown(straight)[0]
    assert parts[LENGTH] == pytest.approx(10000.0)
    assert parts[FUEL] == pytest.approx(10.0)            # c1 = 1 per km, delta_f = 1
    assert parts[THREAT] == 0.0 and parts[PENALTY] == 0.0
    # a path under the clearance is penalized above any feasible cost
    low = np.array([[0, 0, 0, 5, 5, 5.0]])
    assert cost(low)[0] > 10 * cost(straight)[0]


def test_threat_cost_is_length_weighted_crash_probability():
    # a cone whose influence covers the whole straight path at probability 1
    from agwo_planner.env.model import ConeThreat
    flat = Environment.from_dem(Grid(np.zeros((11, 11)), 0, 0, 1000.0, 1000.0),
                                cones=[ConeThreat(5000, 5000, 2000.0, 0.0, 20000.0)])
    enc = PathEncoding.build('stations', (0, 5000, 500), (10000, 5000, 500), 3, flat.extent,
                             (20.0, 900.0))
    cost = PathCost(flat, enc, CostWeights(1.0, 10.0, 1.0), 10.0, 300.0, n_samples=32)
    parts = cost.breakdown(np.array([[0, 0, 0, 500, 500, 500.0]]))[0]
    assert parts[THREAT] == pytest.approx(10.0)          # delta_t * 1 mountain * p = 1
    probability = flat.threat_probability([[5000, 5000, 500]], 10.0, 300.0)
    assert probability[0, 0] == 1.0


def test_crash_probability_band_of_eq_7():
    from agwo_planner.env.model import ConeThreat, crash_probability
    cone = ConeThreat(0.0, 0.0, 1000.0, 0.0, 500.0)   # R_T(h) = (1000 - h) / 2
    arr = np.array([[0.0, 0.0, 1000.0, 0.5]])
    z = np.array([[600.0]])                            # R_T = 200
    d = np.array([[205.0], [210.0], [355.0], [500.0], [501.0]])
    p = crash_probability(d, z, arr, 10.0, 300.0)[:, 0]
    assert p[0] == 1.0 and p[1] == pytest.approx(1.0)
    assert p[2] == pytest.approx((300 + 200 - 355) / 290)
    assert p[3] == pytest.approx(0.0) and p[4] == 0.0
    assert crash_probability(np.array([[0.0]]), np.array([[1001.0]]), arr, 10, 300)[0, 0] == 0
    assert cone.height == 1000.0


def test_verify_detects_terrain_between_sparse_samples():
    env = ridge_env()
    path = np.array([START, (5000.0, 5000.0, 1500.0), GOAL])      # through the 2.5 km peak
    report = verify_path(env, path, d_t_min=10.0)
    assert not report.ok and report.code == 'TERRAIN_CLEARANCE'
    assert 3500 < report.where[0] < 6500 and 'clearance' in report.reason
    high = np.array([START, (5000.0, 5000.0, 2700.0), GOAL])
    ok = verify_path(env, high, d_t_min=10.0)
    assert ok.ok and ok.min_clearance_m >= 10.0
    assert ok.spacing_m <= 50.0 + 1e-9 and ok.n_samples > 200


def test_verify_no_fly_bounds_and_limits():
    env = ridge_env(no_fly=[NoFlyZone(2000.0, 5000.0, 300.0, 0.0, 5000.0)])
    path = np.array([START, (2000.0, 5000.0, 2800.0), (5000, 5000, 2800.0), GOAL])
    assert verify_path(env, path, d_t_min=10.0).code == 'NO_FLY_ZONE'
    outside = np.array([START, (5000.0, 11000.0, 2800.0), GOAL])
    assert verify_path(env, outside, d_t_min=10.0).code == 'OUTSIDE_MAP'
    env = ridge_env()
    zigzag = np.array([START, (2500, 5000, 2800), (2600, 8000, 2800), (5000, 2000, 2800), GOAL])
    report = verify_path(env, zigzag, d_t_min=10.0, limits=Limits(max_turn_deg=60.0))
    assert report.code == 'TURN_ANGLE'
    steep = np.array([START, (3000, 5000, 2800), (7000, 5000, 2800), GOAL])
    assert verify_path(env, steep, d_t_min=10.0,
                       limits=Limits(max_climb_deg=10.0)).code == 'CLIMB_ANGLE'
    assert verify_path(env, steep, d_t_min=10.0, limits=Limits(ceiling_m=2000.0)).code == 'CEILING'
    assert verify_path(env, steep, d_t_min=10.0,
                       limits=Limits(max_agl_m=500.0)).code == 'ALTITUDE_BAND'
    assert verify_path(env, np.array([START, (1, 1, np.nan), GOAL]),
                       d_t_min=10.0).code == 'INVALID_PATH'


def test_densify_and_turn_angles():
    pts = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 50.0]])
    dense = densify(pts, 7.0)
    assert np.allclose(dense[0], pts[0]) and np.allclose(dense[-1], pts[-1])
    assert np.linalg.norm(np.diff(dense, axis=0), axis=1).max() <= 7.0 + 1e-9
    assert turn_angles_deg(pts) == pytest.approx([90.0])


def test_sample_spline_spacing():
    knots = np.array([[0, 0, 0], [500, 300, 100], [1000, 0, 50.0]])
    pts = sample_spline(knots, 5.0)
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() <= 5.0
    assert np.allclose(pts[0], knots[0]) and np.allclose(pts[-1], knots[-1])


def test_plan_blocked_line_succeeds_and_is_verified():
    env = ridge_env()
    result = plan(env, START, GOAL, FAST)
    assert result.success, result.reason
    # a route-seeded search runs seeded_iter_share of the iterations (0.2 x 80), the
    # default polish spends its evaluations on top
    assert 0 < result.polish_nfev <= FAST.polish_nfev
    assert result.code == 'OK' and result.nfev == 20 * 16 + result.polish_nfev
    assert result.nit == 16
    assert result.min_clearance_m >= 10.0
    assert result.length_m >= math.dist(START, GOAL)
    assert np.allclose(result.path[0], START) and np.allclose(result.path[-1], GOAL)
    assert result.cost['penalty'] == 0.0
    assert result.cost['total'] == pytest.approx(result.cost['fuel'] + result.cost['threat'])
    assert len(result.history) == 16 and np.all(np.diff(result.history) <= 0)
    again = plan(env, START, GOAL, FAST)
    assert np.array_equal(again.path, result.path)             # same seed, same plan
    data = result.to_dict()
    assert data['success'] and 'reason' not in data and len(data['path']) == len(result.path)


def test_plan_other_algorithms_and_warm_start():
    env = ridge_env()
    for algorithm in ('gwo', 'agwo1'):
        result = plan(env, START, GOAL, FAST.replace(algorithm=algorithm))
        assert result.success and result.algorithm == algorithm
    first = plan(env, START, GOAL, FAST)
    warm = plan(env, START, GOAL, FAST.replace(max_iter=5, seed=9), warm_start=first.path)
    assert warm.success
    assert warm.cost['total'] <= first.cost['total'] * 1.02


@pytest.mark.parametrize('start, goal, code', [
    ((-100.0, 5000.0, 1500.0), GOAL, 'START_OUTSIDE_MAP'),
    (START, (10000.0, 12000.0, 1500.0), 'GOAL_OUTSIDE_MAP'),
    ((1000.0, 5000.0, 20.0), GOAL, 'START_OCCUPIED'),           # below the ground
    (START, (5000.0, 5000.0, 1800.0), 'GOAL_OCCUPIED'),         # inside the mountain
    ((1000.0, 5000.0, np.nan), GOAL, 'INVALID_PATH'),
])
def test_impossible_requests_fail_fast(start, goal, code):
    result = plan(ridge_env(), start, goal, FAST)
    assert not result.success and result.code == code
    assert result.nfev == 0 and result.runtime_s < 0.5 and result.reason


def test_goal_in_no_fly_zone_fails_fast():
    env = ridge_env(no_fly=[NoFlyZone(10000.0, 5000.0, 400.0)])
    result = plan(env, START, GOAL, FAST)
    assert result.code == 'GOAL_OCCUPIED' and 'no-fly' in result.reason


def test_unreachable_goal_is_a_failure_not_an_unsafe_success():
    # a wall higher than the ceiling across the whole map
    heights = np.full((101, 101), 100.0)
    heights[:, 45:56] = 5000.0
    env = Environment.from_dem(Grid(heights, 0.0, 0.0, 100.0, 100.0))
    unseeded = FAST.replace(ceiling_m=3000.0, max_iter=30, seeding='none')
    result = plan(env, START, GOAL, unseeded)
    assert not result.success
    assert result.code in ('TERRAIN_CLEARANCE', 'CEILING', 'NO_VALID_PATH')
    assert result.where is not None and 'no safe path' in result.reason
    # the route stage (default) answers at once, before any evaluation, west of the wall
    result = plan(env, START, GOAL, FAST.replace(ceiling_m=3000.0, max_iter=30))
    assert not result.success and result.code == 'NO_ROUTE' and result.nfev == 0
    assert result.reason.startswith('no route') and result.where[0] < 4500.0


def test_stop_event_and_time_budget():
    env = ridge_env()
    stop = threading.Event()
    stop.set()
    cancelled = plan(env, START, GOAL, FAST, stop_event=stop)
    assert cancelled.code == 'CANCELLED' and not cancelled.success
    calls = []

    def cancel_after_five(result):
        calls.append(result.nit)
        if result.nit == 5:
            stop2.set()

    stop2 = threading.Event()
    result = plan(env, START, GOAL, FAST.replace(max_iter=500), stop_event=stop2,
                  callback=cancel_after_five)
    assert result.code == 'CANCELLED' and result.nit == 5
    timed = plan(env, START, GOAL, FAST.replace(max_iter=100000, time_budget_s=0.3))
    assert timed.runtime_s < 1.0
    assert timed.success or timed.code in ('TIMEOUT', 'TERRAIN_CLEARANCE')


def test_time_budget_covers_verification(monkeypatch):
    from agwo_planner.planning import planner as planner_module

    env = ridge_env()
    clock = {'offset': 0.0}
    real_clock = planner_module.time.perf_counter

    class Clock:
        @staticmethod
        def perf_counter():
            return real_clock() + clock['offset']

    checked = []

    def slow_refusing_verifier(env, dense, **kwargs):
        checked.append(len(dense))
        clock['offset'] += 10.0                       # each verification 'takes' 10 s
        report = verify_path(env, dense, **kwargs)
        return dataclasses.replace(report, ok=False, code='TERRAIN_CLEARANCE',
                                   reason='refused by the test verifier')

    monkeypatch.setattr(planner_module, 'time', Clock)
    monkeypatch.setattr(planner_module, 'verify_path', slow_refusing_verifier)
    config = FAST.replace(time_budget_s=15.0, candidates_to_verify=8, polish='off')
    result = plan(env, START, GOAL, config)
    # the first candidate is always checked; the second starts past the budget: none after it
    assert not result.success and result.code == 'TIMEOUT' and len(result.path) == 0
    assert len(checked) == 2 and 'while verifying candidates (2 of ' in result.reason
    assert 'refused by the test verifier' in result.reason
    clock['offset'] = 0.0
    checked.clear()
    unbounded = plan(env, START, GOAL, config.replace(time_budget_s=None, repair_rounds=0))
    assert unbounded.code == 'TERRAIN_CLEARANCE' and len(checked) == 8


def test_config_validation_names_the_field():
    for kwargs, field in [({'pop_size': 2}, 'pop_size'), ({'algorithm': 'nope'}, 'method'),
                          ({'d_t_max': 5.0}, 'd_t_max'), ({'fuel_weight': float('nan')},
                                                          'fuel_weight'),
                          ({'max_turn_deg': 200.0}, 'max_turn_deg'), ({'preset': 'x'}, 'preset'),
                          ({'encoding': 'x'}, 'encoding'), ({'seed': -1}, 'seed')]:
        with pytest.raises(ValueError, match=field):
            PlannerConfig(**kwargs)
    with pytest.raises(ValueError, match='unknown planner option'):
        PlannerConfig.from_dict({'pop': 3})
    with pytest.raises(ValueError, match='PlannerConfig'):
        plan(ridge_env(), START, GOAL, {'pop_size': 3})


def _independent_min_clearance(env, path, d_t_min):
    """Check a path with scipy's interpolator at a quarter cell (independent of verify)."""
    xs, ys = env.terrain.node_coordinates()
    terrain = RegularGridInterpolator((ys, xs), env.terrain.heights, method='linear')
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    spacing = 0.25 * env.terrain.cell_size
    dense = [path[:1]]
    for a, b, n in zip(path[:-1], path[1:], np.ceil(seg / spacing).astype(int) + 1):
        t = np.linspace(0, 1, n)[1:, None]
        dense.append(a + t * (b - a))
    dense = np.vstack(dense)
    return float((dense[:, 2] - terrain(dense[:, [1, 0]])).min())


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n_peaks=st.integers(0, 4),
       peak_height=st.floats(300.0, 2400.0), cell=st.sampled_from([50.0, 100.0, 200.0]))
def test_property_success_implies_independent_dense_clearance(seed, n_peaks, peak_height, cell):
    rng = np.random.default_rng(seed)
    n = int(8000 / cell) + 1
    dem = Grid(rng.random((n, n)) * 200.0, 0.0, 0.0, cell, cell)
    peaks = [GaussianPeak(*rng.uniform(1500, 6500, 2), peak_height, *rng.uniform(400, 1500, 2))
             for _ in range(n_peaks)]
    env = Environment.from_dem(dem, peaks=peaks)
    start = (0.0, rng.uniform(1000, 7000), 0.0)
    goal = (8000.0, rng.uniform(1000, 7000), 0.0)
    start = (*start[:2], float(env.terrain.cell_max(*start[:2])) + rng.uniform(20, 400))
    goal = (*goal[:2], float(env.terrain.cell_max(*goal[:2])) + rng.uniform(20, 400))
    result = plan(env, start, goal, PlannerConfig(pop_size=12, max_iter=25, seed=seed))
    if result.success:
        assert _independent_min_clearance(env, result.path, 10.0) >= 10.0
        assert result.min_clearance_m >= 10.0
    else:
        assert result.reason and result.code != 'OK'
