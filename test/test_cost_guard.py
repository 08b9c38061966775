# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The search guard of route-seeded plans: long paths, long routes, one-cell corridors."""

import json

from agwo_planner.bench.maps import BEST_KNOWN_PATH, get_map, grid_route
from agwo_planner.bench.planning import optimizer_seed
from agwo_planner.env.model import Environment, Grid
from agwo_planner.planning.cost import (cost_reference, CostWeights, covered_radius,
                                        guard_radius, MAX_SAMPLE_FACTOR, PathCost, PENALTY,
                                        route_buffer, route_samples)
from agwo_planner.planning.encoding import PathEncoding
from agwo_planner.planning.planner import plan
import numpy as np
import pytest

START = np.array([5.0, 25.0, 2.0])
GOAL = np.array([45.0, 25.0, 2.0])


def _flat(cells=100, cell=0.5):
    return Grid(np.zeros((cells + 1, cells + 1)), 0.0, 0.0, cell, cell)


def test_guard_and_samples_follow_a_route_three_times_the_straight_line():
    grid = Grid(np.zeros((401, 401)), 0.0, 0.0, 0.05, 0.05)     # guard >= 2 cells here
    straight = float(np.linalg.norm(GOAL[:2] - START[:2]))
    assert guard_radius(START, GOAL, 64, 3 * straight) == pytest.approx(
        3 * guard_radius(START, GOAL, 64))
    samples, length = route_samples(grid, START, GOAL, 64, 3 * straight)
    assert length == 3 * straight and samples == 3 * 63 + 1
    # the samples of the long route are as far apart as those of the straight line, so the
    # guard radius (half of 1.5 x the spacing) is the straight line's
    spacing = length / (samples - 1)
    assert spacing <= straight / 63 * (1 + 1e-12)
    assert guard_radius(START, GOAL, samples, length) <= guard_radius(START, GOAL, 64) + 1e-12
    # a short detour keeps the paper planner's count; a huge one stops at the cap
    assert route_samples(grid, START, GOAL, 64, 1.2 * straight) == (64, None)
    assert route_samples(grid, START, GOAL, 64, 50 * straight)[0] == MAX_SAMPLE_FACTOR * 64
    # where the guard is under two cells the chords are checked instead: no extra samples
    assert route_samples(_flat(), START, GOAL, 64, 3 * straight) == (64, None)


def test_covered_radius_and_route_buffer():
    grid = _flat()                                              # 0.5 m cells
    assert covered_radius(grid, 0.74) == 0.0                    # under two cells: none
    assert covered_radius(grid, 1.3) == 1.0                     # whole cells, rounded down
    assert route_buffer(grid, START, GOAL, 64) == 0.5           # one cell, not the guard
    coarse = Grid(np.zeros((101, 101)), 0.0, 0.0, 0.1, 0.1)
    assert route_buffer(coarse, START, GOAL, 64) == pytest.approx(guard_radius(START, GOAL,
                                                                               64))


def _zigzag_cost(heights, cover, n_samples=16):
    env = Environment(Grid(heights, 0.0, 0.0, 0.5, 0.5))
    enc = PathEncoding.build('stations', START, GOAL, 3, env.extent, (1.0, 6.0))
    cost = PathCost(env, enc, CostWeights(1.0, 10.0, 1000.0), 1.0, 4.0,
                    n_samples=n_samples, search_margin_m=0.5, cover=cover)
    x = np.array([[18.0, -18.0, 18.0, 2.0, 2.0, 2.0]])          # lateral zig-zag at 2 m
    return cost, x


def test_a_block_between_the_samples_of_a_long_detour_is_seen_with_cover():
    cost, x = _zigzag_cost(np.zeros((101, 101)), cover=False)
    points = cost.basis @ cost.encoding.decode(x)[0]
    length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
    assert length > 2.8 * np.linalg.norm(GOAL - START)          # about 3x the straight line
    # a 1 m block halfway between the two samples furthest apart
    steps = np.linalg.norm(np.diff(points[:, :2], axis=0), axis=1)
    k = int(np.argmax(steps))
    assert steps[k] > 2 * cost.guard_radius                    # the old guard's blind spot
    mid = 0.5 * (points[k, :2] + points[k + 1, :2])
    i, j = int(mid[0] / 0.5), int(mid[1] / 0.5)
    heights = np.zeros((101, 101))
    heights[j - 1:j + 2, i - 1:i + 2] = 6.0
    blind, x = _zigzag_cost(heights, cover=False)
    seen, _ = _zigzag_cost(heights, cover=True)
    assert blind.breakdown(x)[0, PENALTY] == 0.0                # the samples skip the block
    assert seen.breakdown(x)[0, PENALTY] > 0.0                  # the chord check does not
    np.testing.assert_allclose(seen.breakdown(x), cost_reference(seen, x), rtol=1e-9)
    # and the block-free zig-zag stays feasible with cover
    clear, _ = _zigzag_cost(np.zeros((101, 101)), cover=True)
    assert clear.breakdown(x)[0, PENALTY] == 0.0


@pytest.mark.parametrize('name, max_guard', [('occ_blocks_30', None),
                                             ('occ_open_diagonal', None),
                                             ('elev_peak_field', None),
                                             ('occ_open_diagonal', 0.0)])
def test_cover_kernel_matches_the_numpy_reference(name, max_guard):
    m = get_map(name)
    c = m.config()
    enc = PathEncoding.build('free3d', m.start, m.goal, 5, m.env.extent,
                             (c.d_t_min, 0.5 * (c.d_t_max + c.z_margin_m) + c.d_t_min))
    cost = PathCost(m.env, enc, c.weights, c.d_t_min, c.d_t_max, n_samples=48,
                    search_margin_m=c.search_margin_m, limits=c.limits,
                    min_guard_m=m.env.terrain.cell_size, max_guard_m=max_guard, cover=True)
    rng = np.random.default_rng(3)
    lo, hi = enc.bounds[:, 0], enc.bounds[:, 1]
    X = lo + rng.random((40, enc.n_dim)) * (hi - lo)
    fast = cost.breakdown(X)
    np.testing.assert_allclose(fast, cost_reference(cost, X), rtol=1e-9, atol=1e-9)
    assert (fast[:, PENALTY] > 0).any() and np.isfinite(fast).all()


def test_a_verified_path_through_one_cell_corridors_is_feasible_for_the_search():
    m = get_map('occ_blocks_30')
    c = m.config()
    knots = np.array(json.loads(BEST_KNOWN_PATH.read_text())['maps']['occ_blocks_30']['knots'])
    enc = PathEncoding.build('free3d', m.start, m.goal, len(knots) - 2, m.env.extent,
                             (c.d_t_min, 6.0))
    x = knots[1:-1].reshape(1, -1)
    kw = {'n_samples': 64, 'search_margin_m': c.search_margin_m, 'limits': c.limits,
          'min_guard_m': m.env.terrain.cell_size}
    guarded = PathCost(m.env, enc, c.weights, c.d_t_min, c.d_t_max, **kw)
    covered = PathCost(m.env, enc, c.weights, c.d_t_min, c.d_t_max, cover=True, **kw)
    assert covered.covered_m == 0.0 and covered.max_step == 0.25
    # the one-cell guard of the unseeded search closes its corridors; cover keeps them
    assert guarded.breakdown(x)[0, PENALTY] > 0.0
    assert covered.breakdown(x)[0, PENALTY] == 0.0
    route = grid_route(m)
    assert covered.polyline_clear(route.routes[0])


def test_random_blocks_map_plans_a_verified_path_where_it_failed_before():
    # run 0 of the map suite on occ_blocks_30 failed (TERRAIN_CLEARANCE) before cover
    m = get_map('occ_blocks_30')
    result = plan(m.env, m.start, m.goal, m.config(pop_size=30, max_iter=500,
                                                   seed=optimizer_seed(0, m.name, 0)))
    assert result.success, result.reason
    assert result.length_m <= 1.1 * grid_route(m).lengths[0]
