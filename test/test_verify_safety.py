# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Exact no-fly geometry, analytic eq. 2 in the verdict, narrow-peak refinement, property test."""

import math
from pathlib import Path
import sys

from agwo_planner.env import model
from agwo_planner.env.model import Environment, GaussianPeak, Grid, NoFlyZone
from agwo_planner.env.scenario import load_scenario, ScenarioError
from agwo_planner.planning import verify
from agwo_planner.planning.planner import plan, PlannerConfig
from agwo_planner.planning.verify import check_endpoint, nofly_closest_approach, verify_path
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import analytic_checker  # noqa: E402, I100


def _flat(n=21, cell=100.0, **kwargs):
    return Environment.from_dem(Grid(np.zeros((n, n)), 0.0, 0.0, cell, cell), **kwargs)


def test_straight_line_through_a_small_zone_on_a_coarse_grid_is_caught():
    # The line runs through the centre; the half-cell samples (every 50 m) straddle it.
    env = _flat(no_fly=[NoFlyZone(1025.0, 1000.0, 20.0)])
    path = np.array([[0.0, 1000.0, 100.0], [2000.0, 1000.0, 100.0]])
    assert (env.in_no_fly(verify.densify(path, 50.0)) < 0).all()
    report = verify_path(env, path, d_t_min=10.0)
    assert report.code == 'NO_FLY_ZONE'
    assert 'no-fly zone 0' in report.reason and '20.00 m inside' in report.reason
    assert report.where == pytest.approx((1025.0, 1000.0, 100.0))
    assert report.nofly_margin_m == pytest.approx(-20.0)


@pytest.mark.parametrize('offset, code', [(-0.3, 'NO_FLY_ZONE'), (0.3, 'OK')])
def test_leg_grazing_a_zone(offset, code):
    radius = 44.9
    env = _flat(no_fly=[NoFlyZone(1000.0, 1000.0, radius)])
    y = 1000.0 + radius + offset
    report = verify_path(env, np.array([[0.0, y, 100.0], [2000.0, y, 100.0]]), d_t_min=10.0)
    assert report.code == code
    if code == 'OK':
        assert report.nofly_margin_m == pytest.approx(0.3)
    else:
        assert '0.30 m inside' in report.reason
        assert report.where[0] == pytest.approx(1000.0)


def test_vertical_extent_is_respected():
    env = _flat(no_fly=[NoFlyZone(1000.0, 1000.0, 100.0, 0.0, 200.0)])
    above = np.array([[0.0, 1000.0, 210.0], [2000.0, 1000.0, 210.0]])
    assert verify_path(env, above, d_t_min=10.0).ok
    # Descends through z_max only after passing the zone: the part within the extent
    # (x > 1800) is 800 m from the axis.
    late = np.array([[0.0, 1000.0, 400.0], [1000.0, 1000.0, 300.0],
                     [2000.0, 1000.0, 100.0]])
    assert verify_path(env, late, d_t_min=10.0).ok
    early = np.array([[500.0, 1000.0, 100.0], [2000.0, 1000.0, 400.0]])
    report = verify_path(env, early, d_t_min=10.0)
    assert report.code == 'NO_FLY_ZONE'
    assert report.where == pytest.approx((1000.0, 1000.0, 200.0))   # at z_max, on the axis


def test_closest_approach_matches_brute_force():
    rng = np.random.default_rng(7)
    a = rng.uniform(0, 100, size=(200, 3))
    b = rng.uniform(0, 100, size=(200, 3))
    b[:20, 2] = a[:20, 2]                                  # level legs
    b[20:30] = a[20:30]                                    # points
    zones = np.array([[50.0, 50.0, 10.0, 30.0, 70.0], [20.0, 80.0, 5.0, -np.inf, np.inf]])
    dist, t = nofly_closest_approach(a, b, zones)
    s = np.linspace(0.0, 1.0, 20001)
    for i in range(len(a)):
        p = a[i] + s[:, None] * (b[i] - a[i])
        for k, z in enumerate(zones):
            within = (p[:, 2] >= z[3]) & (p[:, 2] <= z[4])
            brute = np.hypot(p[within, 0] - z[0], p[within, 1] - z[1]).min() \
                if within.any() else np.inf
            if np.isinf(brute):
                assert np.isinf(dist[i, k]) or dist[i, k] >= 0
            else:
                assert dist[i, k] <= brute + 1e-9
                assert dist[i, k] >= brute - 0.01


def test_endpoint_inside_a_zone_names_it():
    env = _flat(no_fly=[NoFlyZone(500.0, 500.0, 30.0)])
    failure = check_endpoint(env, (510.0, 500.0, 100.0), 10.0, 'start')
    assert failure.code == 'START_OCCUPIED'
    assert 'no-fly zone 0' in failure.reason and '20.00 m inside' in failure.reason
    assert check_endpoint(env, (531.0, 500.0, 100.0), 10.0, 'start') is None


def test_narrow_peak_refined_on_a_small_grid():
    peak = GaussianPeak(1050.0, 1050.0, 500.0, 50.0, 50.0)
    dem = Grid(np.zeros((21, 21)), 0.0, 0.0, 100.0, 100.0)
    node_max = peak.evaluate(*np.meshgrid(*dem.node_coordinates())).max()
    assert node_max == pytest.approx(67.7, abs=0.1)            # what plain sampling sees
    env = Environment.from_dem(dem, peaks=[peak])
    tol = max(model.PEAK_SAMPLING_ERROR_M, model.PEAK_SAMPLING_ERROR_FRACTION * 500.0)
    assert env.terrain.heights.max() >= 500.0 - tol
    assert env.terrain.extent == dem.extent and env.terrain.cell_size < 100.0 / 14
    assert env.peaks == (peak,) and env.z1.shape == env.terrain.shape
    # The refined DEM reproduces the bilinear surface of the original one exactly.
    rough = Grid(np.random.default_rng(3).uniform(0, 50, (21, 21)), 0.0, 0.0, 100.0, 100.0)
    fine = Environment.from_dem(rough, peaks=[peak]).dem
    xy = np.random.default_rng(4).uniform(0, 2000, size=(2, 500))
    np.testing.assert_allclose(fine.height(*xy), rough.height(*xy), atol=1e-9)


def test_narrow_peak_rejected_past_the_limit(tmp_path):
    peak = GaussianPeak(10050.0, 10050.0, 500.0, 50.0, 50.0)
    dem = Grid(np.zeros((201, 201)), 0.0, 0.0, 100.0, 100.0)
    with pytest.raises(ValueError, match=r'peak 0 .*sigma_x = 50 m.*100 x 100 m.*'
                                         r'MAX_REFINED_NODES = 4000000'):
        Environment.from_dem(dem, peaks=[peak])
    text = ('terrain: {type: flat, size: [20000, 20000], cell: 100, elevation: 0}\n'
            'peaks:\n  - {x: 10050, y: 10050, height: 500, sigma_x: 50, sigma_y: 50}\n'
            'start: [0, 10000, 600]\ngoal: [20000, 10000, 600]\n')
    (tmp_path / 'narrow.yaml').write_text(text)
    with pytest.raises(ScenarioError, match=r'narrow.yaml: peaks: peak 0 .*too narrow'):
        load_scenario(tmp_path / 'narrow.yaml')


def test_analytic_peak_between_nodes_is_seen_by_the_verdict():
    # A grid that flattened a 500 m peak (built directly, as a caller without from_dem could).
    peak = GaussianPeak(1050.0, 1050.0, 500.0, 50.0, 50.0)
    grid = Grid(np.zeros((21, 21)), 0.0, 0.0, 100.0, 100.0)
    xs, ys = grid.node_coordinates()
    flattened = Grid(peak.evaluate(*np.meshgrid(xs, ys)), 0.0, 0.0, 100.0, 100.0)
    env = Environment(flattened, peaks=(peak,))
    low = np.array([[0.0, 1050.0, 300.0], [2000.0, 1050.0, 300.0]])
    report = verify_path(env, low, d_t_min=10.0)
    assert report.code == 'TERRAIN_CLEARANCE' and report.where[0] == pytest.approx(1050.0)
    assert verify_path(Environment(flattened), low, d_t_min=10.0).ok    # without the peaks
    high = np.array([[0.0, 1050.0, 512.0], [2000.0, 1050.0, 512.0]])
    ok = verify_path(env, high, d_t_min=10.0)
    # Refined only until the bound proves d_t_min (the true minimum is 12 m, at a sample).
    assert ok.ok and ok.min_clearance_m == pytest.approx(12.0) and ok.refined_samples > 0
    assert 10.0 <= ok.clearance_bound_m <= 12.0
    failure = check_endpoint(env, (1050.0, 1050.0, 505.0), 10.0, 'goal')
    assert failure.code == 'GOAL_OCCUPIED' and 'reaches 500.0 m' in failure.reason


def test_peak_slope_bound_is_an_upper_bound():
    rng = np.random.default_rng(11)
    peaks = tuple(GaussianPeak(*rng.uniform(0, 1000, 2), rng.uniform(50, 900),
                               *rng.uniform(20, 300, 2)) for _ in range(5))
    env = Environment(Grid(np.zeros((11, 11)), 0.0, 0.0, 100.0, 100.0), peaks=peaks)
    bounds = verify._Peaks(env, (0.0, 0.0), (1000.0, 1000.0))
    a = rng.uniform(0, 1000, size=(300, 3))
    b = a + rng.normal(0, 40, size=(300, 3))
    slope = bounds.slope(a, b)
    s = np.linspace(0.0, 1.0, 401)
    for i in range(len(a)):
        p = a[i] + s[:, None] * (b[i] - a[i])
        z = bounds.value(p[:, 0], p[:, 1])
        step = np.hypot(*(b[i, :2] - a[i, :2])) / 400
        if step > 0:
            assert np.abs(np.diff(z)).max() / step <= slope[i] * (1 + 1e-9) + 1e-12


def test_planned_paths_over_peaks_clear_eq3():
    world = {'heights': np.zeros((21, 21)), 'x0': 0.0, 'y0': 0.0, 'cell': 100.0, 'h_min': 0.0,
             'peaks': [GaussianPeak(1050.0, 1000.0, 500.0, 60.0, 60.0)], 'no_fly': []}
    env = analytic_checker.environment(world)
    result = plan(env, (0.0, 1000.0, 100.0), (2000.0, 1000.0, 100.0),
                  PlannerConfig(pop_size=16, max_iter=40, seed=3, search_margin_m=0.0))
    assert result.success
    verdict = analytic_checker.check_path(world, result.path, 10.0)
    assert verdict['safe'] and verdict['margin_m'] >= 0.0


def test_checker_flags_what_it_should():
    world = {'heights': np.zeros((11, 11)), 'x0': 0.0, 'y0': 0.0, 'cell': 100.0, 'h_min': 0.0,
             'peaks': [GaussianPeak(500.0, 500.0, 300.0, 40.0, 40.0)],
             'no_fly': [NoFlyZone(500.0, 800.0, 10.0, 0.0, 100.0)]}
    line = np.array([[0.0, 500.0, 305.0], [1000.0, 500.0, 305.0]])
    assert analytic_checker.check_path(world, line, 10.0)['margin_m'] == pytest.approx(-5.0)
    graze = np.array([[0.0, 809.5, 50.0], [1000.0, 809.5, 50.0]])
    assert not analytic_checker.check_path(world, graze, 10.0)['safe']
    assert analytic_checker.check_path(world, graze + [0, 1.0, 0], 10.0)['safe']
    assert not analytic_checker.check_path(world, graze + [0, 1.0, 0], 10.0, 40.0)['safe']


def test_random_scenarios_never_report_an_unsafe_success():
    counts = analytic_checker.run_scenarios(300, 2026, pop_size=12, max_iter=30)
    assert counts['unsafe_successes'] == 0, counts['unsafe']
    assert counts['successes'] >= 200, counts
    assert math.isfinite(counts['worst_margin_m']) and counts['worst_margin_m'] >= 0.0


def test_walls_on_refined_nodes_are_at_least_the_coarse_walls():
    rng = np.random.default_rng(5)
    coarse = Grid(rng.uniform(0, 30, (6, 8)), 0.0, 0.0, 50.0, 50.0)
    blocked = rng.random((6, 8)) < 0.15
    blocked[2, 3] = True
    env = Environment.from_dem(coarse, peaks=[GaussianPeak(120.0, 130.0, 200.0, 30.0, 30.0)])
    assert env.terrain.shape != coarse.shape
    fine = model.resample_node_mask(blocked, env.terrain)
    walled_fine = Grid(np.where(fine, 500.0, env.terrain.heights), env.terrain.x0,
                       env.terrain.y0, env.terrain.dx, env.terrain.dy)
    walled_coarse = Grid(np.where(blocked, 500.0, coarse.heights), 0.0, 0.0, 50.0, 50.0)
    xy = rng.uniform(0, [350.0, 250.0], size=(4000, 2)).T
    assert (walled_fine.height(*xy) >= walled_coarse.height(*xy) - 1e-9).all()
    np.testing.assert_array_equal(model.resample_node_mask(blocked, coarse), blocked)
    with pytest.raises(ValueError, match='mask must be'):
        model.resample_node_mask(np.zeros(5, bool), env.terrain)
