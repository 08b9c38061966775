# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Route stage (coarse-grid corridors) and the planner's route seeding."""

from agwo_planner.env.model import Environment, GaussianPeak, Grid, NoFlyZone
from agwo_planner.planning.cost import CostWeights, PathCost
from agwo_planner.planning.encoding import PathEncoding
from agwo_planner.planning.planner import plan, PlannerConfig, polish, route_waypoints
from agwo_planner.planning.route import coarse_grid, find_routes, NO_ROUTE, OK
from agwo_planner.planning.verify import verify_path
import numpy as np
import pytest

START = (20.0, 50.0, 5.0)
GOAL = (80.0, 50.0, 5.0)
ROUTE = {'top_m': 100.0, 'd_t_min': 1.0, 'd_t_max': 5.0, 'margin_m': 0.5}
WALL_PLAN = PlannerConfig(d_t_min=1.0, d_t_max=5.0, search_margin_m=0.5, z_margin_m=0.0,
                          ceiling_m=100.0, pop_size=20, max_iter=100, seed=2)


def wall_env(gap=True, closed=False):
    """Return a 100 x 100 m occupancy-style map (0.5 m cells) with a 5 m wall at x = 50 m."""
    heights = np.zeros((201, 201))
    heights[:, 100:111] = 100.0                       # the wall, raised to the ceiling
    if gap:
        heights[170:, 100:111] = 0.0                  # a gap at y >= 85 m
    if closed:                                        # a box around the goal (80, 50)
        heights[70:81, 130:191] = heights[120:131, 130:191] = 100.0
        heights[70:131, 130:141] = heights[70:131, 180:191] = 100.0
    return Environment(Grid(heights, 0.0, 0.0, 0.5, 0.5), name='wall')


def _in_box(point):
    return 65.0 <= point[0] <= 95.0 and 35.0 <= point[1] <= 65.0


def _blocked_nodes_under(env, route, clearance):
    """Return how many samples of a route's legs are closer than clearance to the terrain."""
    legs = np.concatenate([np.linspace(a, b, 200) for a, b in zip(route[:-1], route[1:])])
    return int(np.sum(legs[:, 2] < env.terrain.cell_max(legs[:, 0], legs[:, 1]) + clearance))


def test_route_goes_through_the_gap_of_a_wall():
    env = wall_env()
    result = find_routes(env, START, GOAL, **ROUTE)
    assert result.ok and result.code == OK and result.shape == (200, 200)
    route = result.routes[0]
    assert np.allclose(route[0], START) and np.allclose(route[-1], GOAL)
    # it crosses x = 50..55 m only through the gap (y >= 85 m) and never touches the wall
    crossing = route[(route[:, 0] >= 49.0) & (route[:, 0] <= 56.0)]
    assert len(crossing) and np.all(crossing[:, 1] >= 85.0)
    assert _blocked_nodes_under(env, route, ROUTE['d_t_min']) == 0
    # the shortest way through the gap is about 2 x hypot(30, 35) = 92 m
    assert 85.0 < result.lengths[0] < 110.0
    assert result.lengths[0] == pytest.approx(np.linalg.norm(np.diff(route, axis=0),
                                                             axis=1).sum())


def test_route_around_a_wall_and_distinct_corridors():
    heights = np.zeros((201, 201))
    heights[40:161, 100:111] = 100.0                  # a free-standing wall: both sides open
    env = Environment(Grid(heights, 0.0, 0.0, 0.5, 0.5))
    result = find_routes(env, START, GOAL, **ROUTE, n_routes=3)
    assert result.ok and len(result.routes) >= 2
    sides = [np.sign(r[np.argmin(np.abs(r[:, 0] - 52.0)), 1] - 50.0) for r in result.routes]
    # the first two corridors pass the wall on opposite sides
    assert sides[0] != sides[1] and 0.0 not in sides[:2]
    for r in result.routes:
        assert _blocked_nodes_under(env, r, ROUTE['d_t_min']) == 0
    assert list(result.costs) == sorted(result.costs)


def test_enclosed_goal_answers_no_route_with_where():
    env = wall_env(closed=True)
    result = find_routes(env, START, GOAL, **ROUTE)
    assert not result.ok and result.code == NO_ROUTE and not result.routes
    assert result.reason.startswith('no route')
    # the reachable cell nearest the goal lies outside the box
    assert result.where is not None and not _in_box(result.where)
    assert np.hypot(result.where[0] - GOAL[0], result.where[1] - GOAL[1]) < 20.0
    assert result.runtime_s < 1.0


def test_no_fly_zone_blocks_unless_it_can_be_overflown():
    env = Environment(Grid(np.zeros((101, 101)), 0.0, 0.0, 1.0, 1.0),
                      no_fly=(NoFlyZone(50.0, 50.0, 15.0),))
    result = find_routes(env, START, GOAL, **ROUTE)
    assert result.ok
    dist = np.hypot(result.routes[0][:, 0] - 50.0, result.routes[0][:, 1] - 50.0)
    assert dist.min() > 15.0
    low = Environment(env.terrain, no_fly=(NoFlyZone(50.0, 50.0, 15.0, z_max=20.0),))
    cells = coarse_grid(low, START, GOAL, **ROUTE)
    j, i = cells.cell_of(50.0, 50.0)
    assert not cells.blocked[j, i] and cells.altitude[j, i] >= 20.0 + ROUTE['d_t_min']


def test_route_arguments_are_checked():
    env = wall_env()
    with pytest.raises(ValueError, match='n_routes'):
        find_routes(env, START, GOAL, **ROUTE, n_routes=0)
    with pytest.raises(ValueError, match='max_cells'):
        find_routes(env, START, GOAL, **ROUTE, max_cells=10 ** 7)
    with pytest.raises(ValueError, match='differ horizontally'):
        find_routes(env, START, START, **ROUTE)


def test_route_waypoint_count_follows_the_shape():
    straight = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    assert route_waypoints(straight, 8, 5.0) == 8
    zigzag = np.array([[0.0, 0.0, 0], [50, 50, 0], [100, 0, 0], [150, 50, 0], [200, 0, 0]])
    assert route_waypoints(zigzag, 2, 5.0) in (12, 13)         # 3 turns of 90 degrees
    assert route_waypoints(np.tile(zigzag, (10, 1)), 2, 1.0) == 32


def test_seeded_plan_passes_a_wall_where_the_unseeded_fails():
    env = wall_env()
    seeded = plan(env, START, GOAL, WALL_PLAN)
    assert seeded.success, seeded.reason
    route = find_routes(env, START, GOAL, **ROUTE)
    assert seeded.length_m <= 1.1 * route.lengths[0]
    report = verify_path(env, seeded.path, d_t_min=WALL_PLAN.d_t_min)
    assert report.ok
    assert seeded.route['n_routes'] >= 1 and seeded.route['code'] == OK
    unseeded = plan(env, START, GOAL, WALL_PLAN.replace(seeding='none'))
    assert not unseeded.success and unseeded.code == 'TERRAIN_CLEARANCE'


def test_no_route_costs_no_evaluation():
    result = plan(wall_env(closed=True), START, GOAL, WALL_PLAN)
    assert not result.success and result.code == NO_ROUTE and result.nfev == 0
    assert result.where is not None and result.reason.startswith('no route')
    doc = result.to_dict(include_path=False)
    assert doc['code'] == NO_ROUTE and not _in_box(doc['where'])


def test_seeding_none_is_the_unseeded_planner_bit_for_bit():
    dem = Grid(np.full((61, 61), 100.0), 0.0, 0.0, 100.0, 100.0)
    env = Environment.from_dem(dem, peaks=[GaussianPeak(3000.0, 3000.0, 2000.0, 600.0, 600.0)])
    start, goal = (0.0, 3000.0, 900.0), (6000.0, 3000.0, 800.0)
    old = PlannerConfig(algorithm='agwo3', encoding='stations', seeding='none', pop_size=12,
                        max_iter=40, seed=5)
    a = plan(env, start, goal, old)
    b = plan(env, start, goal, old.replace(encoding='auto', polish='auto'))
    assert a.success and a.nfev == 12 * 40 and not a.route and a.polish_nfev == 0
    assert np.array_equal(a.waypoints, b.waypoints) and a.cost == b.cost
    assert np.array_equal(a.history, b.history)
    # the recorded result of this seed before the route stage existed (on the grid that
    # Environment.from_dem refines 2x for this peak's sigma)
    assert a.cost['total'] == pytest.approx(7.28700473476937, rel=1e-9)


def test_stall_stop_ends_a_seeded_search_and_not_an_unseeded_one():
    dem = Grid(np.full((61, 61), 100.0), 0.0, 0.0, 100.0, 100.0)
    env = Environment.from_dem(dem, peaks=[GaussianPeak(3000.0, 3000.0, 2000.0, 600.0, 600.0)])
    start, goal = (0.0, 3000.0, 900.0), (6000.0, 3000.0, 800.0)
    config = PlannerConfig(pop_size=12, max_iter=400, seed=3, stall_iter=10, polish='off',
                           seeded_iter_share=1.0)
    stopped = plan(env, start, goal, config)
    assert stopped.success and 200 <= stopped.nit < 400 and stopped.nfev == 12 * stopped.nit
    h = stopped.history
    # it stopped at the first iteration from 200 (half the budget) on whose last 10
    # improved by <= stall_tol (relative); flat[i] is that test at iteration i + 11
    flat = h[:-10] - h[10:] <= config.stall_tol * np.abs(h[10:])
    assert flat[-1] and not flat[200 - 11:-1].any()
    full = plan(env, start, goal, config.replace(stall_iter=0))
    assert full.nit == 400
    assert np.array_equal(full.history[:stopped.nit], h)          # the same run, cut short
    unseeded = plan(env, start, goal, config.replace(seeding='none'))
    assert unseeded.nit == 400


def test_coarse_cell_maxima_match_a_per_cell_loop():
    from agwo_planner.planning.route import _terrain_max
    rng = np.random.default_rng(4)
    for ny, nx, max_cells in ((23, 17, 30), (40, 41, 100), (9, 12, 1000)):
        grid = Grid(rng.random((ny, nx)), 0.0, 0.0, 1.0, 1.0)
        f, cell_max = _terrain_max(grid, max_cells)
        expect = np.array([[grid.heights[j * f:j * f + f + 1, i * f:i * f + f + 1].max()
                            for i in range(-(-(nx - 1) // f))] for j in range(-(-(ny - 1) // f))])
        assert f >= 1 and np.array_equal(cell_max, expect)


def test_seeded_plan_with_32_waypoints_verifies():
    dem = Grid(np.full((61, 61), 100.0), 0.0, 0.0, 100.0, 100.0)
    env = Environment.from_dem(dem, peaks=[GaussianPeak(3000.0, 3000.0, 2000.0, 600.0, 600.0)])
    config = PlannerConfig(n_waypoints=32, pop_size=20, max_iter=60, seed=1, ceiling_m=1500.0)
    result = plan(env, (0.0, 3000.0, 900.0), (6000.0, 3000.0, 800.0), config)
    assert result.success, result.reason
    assert len(result.waypoints) == 34


@pytest.mark.parametrize('field, value', [
    ('seeding', 'corridor'), ('polish', 'nelder-mead'), ('encoding', 'route'), ('n_routes', 0),
    ('route_cells', 2_000_000), ('seed_share', 0.0), ('seed_share', 1.5), ('polish_nfev', 0),
    ('n_waypoints', 0), ('stall_iter', -1), ('stall_tol', -1e-3), ('seeded_iter_share', 0.0),
    ('seeded_iter_share', 1.5), ('polish', 'nelder-mead')])
def test_new_config_fields_are_validated(field, value):
    with pytest.raises(ValueError, match=field):
        PlannerConfig(**{field: value})


def _peak_problem():
    """Return a 6 x 6 km map with one mountain on the line, a start vector and its cost."""
    dem = Grid(np.full((61, 61), 100.0), 0.0, 0.0, 100.0, 100.0)
    env = Environment.from_dem(dem, peaks=[GaussianPeak(3000.0, 3000.0, 2000.0, 600.0, 600.0)])
    start, goal = (0.0, 3000.0, 900.0), (6000.0, 3000.0, 800.0)
    enc = PathEncoding.build('stations', start, goal, 5, env.extent, (110.0, 2600.0))
    cost = PathCost(env, enc, CostWeights(), 10.0, 300.0, n_samples=64, search_margin_m=15.0)
    # a feasible detour: 1500 m to the side at 1000 m, off the mountain
    x = np.concatenate([np.full(5, 1500.0), np.full(5, 1000.0)])
    return cost, x


def test_batched_polish_never_worse_within_budget_and_deterministic():
    cost, x = _peak_problem()
    f0 = float(cost(x[None])[0])
    x1, f1, used = polish(cost, x, 500, rng=7)
    assert used == 500 and f1 < f0 - 1e-3                  # the whole budget, and a gain
    assert f1 == pytest.approx(float(cost(x1[None])[0]), rel=1e-12)
    lower, upper = cost.encoding.bounds[:, 0], cost.encoding.bounds[:, 1]
    assert np.all(x1 >= lower) and np.all(x1 <= upper)
    x2, f2, used2 = polish(cost, x, 500, rng=7)
    assert np.array_equal(x1, x2) and f1 == f2 and used2 == used      # one seed, one result
    x3, f3, _ = polish(cost, x, 500, rng=8)
    assert not np.array_equal(x1, x3)
    # budgets that end inside a batch are met exactly; a budget of 1 evaluates the start
    for budget in (1, 2, 20, 33):
        xb, fb, ub = polish(cost, x, budget, rng=1)
        assert ub == budget and fb <= f0
    xb, fb, ub = polish(cost, x, 1, rng=1)
    assert np.array_equal(xb, x) and fb == f0
    # from a local optimum (the polished point) it cannot return anything worse
    x4, f4, _ = polish(cost, x1, 200, rng=3)
    assert f4 <= f1
    with pytest.raises(ValueError, match='method'):
        polish(cost, x, 10, method='nelder-mead')
    with pytest.raises(ValueError, match='max_nfev'):
        polish(cost, x, 0)


def test_batched_polish_calls_the_cost_once_per_generation():
    from agwo_planner.planning import planner as planner_module
    rows = []

    def fun(U):
        rows.append(len(U))
        return ((U - 0.3) ** 2 * np.logspace(0, 3, U.shape[1])).sum(1)

    def run(budget):
        rows.clear()
        return planner_module._local_cmaes(fun, np.full(8, 0.5), budget,
                                           np.random.default_rng(0))

    lam = planner_module.POLISH_POPSIZE
    u, f, used = run(1 + lam * 30 + 5)
    # one start row, then whole generations of POLISH_POPSIZE; the last one cut to the budget
    assert rows[0] == 1 and set(rows[1:-1]) == {lam} and rows[-1] == 5 and len(rows) == 32
    assert sum(rows) == used == 1 + lam * 30 + 5
    # an ill-conditioned ellipsoid (axis ratio 32) from 0.2 away with a step of 0.01 of the
    # box: the step and the shape adapt, and it stops once the step is below POLISH_XTOL
    u, f, used = run(10_000)
    assert used < 10_000 and sum(rows) == used
    assert f < 1e-9 and np.abs(u - 0.3).max() < 1e-4


def test_seeded_search_runs_its_share_of_the_iterations_then_polishes():
    cost, _ = _peak_problem()
    env = cost.env
    start, goal = (0.0, 3000.0, 900.0), (6000.0, 3000.0, 800.0)
    config = PlannerConfig(pop_size=12, max_iter=100, seed=3, stall_iter=0)
    short = plan(env, start, goal, config)
    assert short.success and short.nit == 20                   # 0.2 x 100 (the default)
    assert short.nfev == 12 * 20 + short.polish_nfev and short.polish_nfev == 2000
    whole = plan(env, start, goal, config.replace(seeded_iter_share=1.0, polish='off'))
    assert whole.nit == 100 and whole.polish_nfev == 0
    unseeded = plan(env, start, goal, config.replace(seeding='none'))
    assert unseeded.nit == 100 and unseeded.polish_nfev == 0
