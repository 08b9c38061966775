# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The map suite (bench/maps.py), its occupancy core, best_known.json and the suite runner."""

from concurrent.futures import ThreadPoolExecutor
import json
import math

from agwo_planner.bench import maps as suite
from agwo_planner.bench.planning import (format_suite_table, NEW_DEFAULT, OLD_DEFAULT,
                                         run_map_suite)
from agwo_planner.cli.main import main
from agwo_planner.env.model import Grid
from agwo_planner.env.occupancy import (add_walls, fuse, occupancy_environment, TerrainSource,
                                        UNKNOWN, values_to_terrain, wall_height)
from agwo_planner.planning.verify import verify_path
import numpy as np
import pytest

MAPS = list(suite.BUILDERS)


@pytest.fixture(scope='module')
def built():
    return {name: suite.get_map(name) for name in MAPS}


# ---------------------------------------------------------------------------------------
# Occupancy core
# ---------------------------------------------------------------------------------------
def test_occupancy_environment_is_the_node_chain():
    values = np.zeros((20, 30), dtype=np.int8)
    values[5:15, 10:12] = 100
    values[0, 0] = UNKNOWN
    env, blocked, ceiling = occupancy_environment(values, 0.5, origin=(-2.0, 3.0), d_t_max=4.0,
                                                  z_margin_m=2.0, altitudes=(2.0, 2.0))
    heights, mask = values_to_terrain(values, 'occupancy', scale_m=1.0)
    dem = Grid(heights, -1.75, 3.25, 0.5, 0.5)
    plain = fuse(TerrainSource(dem, mask))
    top = wall_height(plain, d_t_max=4.0, z_margin_m=2.0, altitudes=(2.0, 2.0))
    expected = add_walls(plain, mask, top)
    assert ceiling == top == 6.0
    np.testing.assert_array_equal(blocked, mask)
    np.testing.assert_array_equal(env.terrain.heights, expected.terrain.heights)
    assert (env.terrain.x0, env.terrain.y0) == (-1.75, 3.25)
    assert blocked[0, 0] and blocked[10, 11] and not blocked[10, 12]
    assert env.terrain.heights[10, 11] == 6.0 and env.terrain.heights[10, 12] == 0.0


def test_occupancy_environment_without_obstacles_keeps_the_ceiling_and_rejects_bad_input():
    env, blocked, ceiling = occupancy_environment(np.zeros((4, 4), np.int8), 1.0, d_t_max=3.0,
                                                  z_margin_m=1.0, ceiling_m=None)
    assert ceiling is None and not blocked.any() and env.terrain.heights.max() == 0.0
    with pytest.raises(ValueError, match='resolution must be > 0'):
        occupancy_environment(np.zeros((4, 4), np.int8), 0.0, d_t_max=3.0, z_margin_m=1.0)
    with pytest.raises(ValueError, match='no flyable cell'):
        occupancy_environment(np.full((4, 4), 100, np.int8), 1.0, d_t_max=3.0, z_margin_m=1.0)


def test_conversions_reexports_the_core_names():
    conv = pytest.importorskip('agwo_planner.ros.conversions')
    from agwo_planner.env import occupancy

    for name in ('values_to_terrain', 'wall_height', 'add_walls', 'fuse', 'TerrainSource',
                 'UNKNOWN', 'MAP_MODES'):
        assert getattr(conv, name) is getattr(occupancy, name)


# ---------------------------------------------------------------------------------------
# Maps
# ---------------------------------------------------------------------------------------
def test_suite_has_twenty_maps_of_both_kinds_sorted_by_difficulty(built):
    names = suite.map_names('maps')
    assert len(names) >= 20 and sorted(names) == sorted(MAPS)
    kinds = {built[n].kind for n in names}
    assert kinds == {'occupancy', 'elevation'}
    diffs = [built[n].difficulty for n in names]
    assert diffs == sorted(diffs) and diffs[0] == 1
    assert sum(not built[n].solvable for n in names) >= 3
    assert suite.map_names('all')[-1] != 'paper' and {'paper', 'christmas'} <= set(
        suite.map_names('all'))
    with pytest.raises(ValueError, match='unknown map'):
        suite.map_names('occ_open,atlantis')


@pytest.mark.parametrize('name', MAPS)
def test_every_map_builds_with_clear_end_points_and_valid_settings(name, built):
    m = built[name]
    config = m.config(pop_size=10, max_iter=2)
    assert config.d_t_min == m.options['d_t_min']
    assert m.env.terrain.contains(m.start[0], m.start[1])
    assert m.env.terrain.contains(m.goal[0], m.goal[1])
    if m.kind == 'occupancy':
        ny, nx = m.values.shape
        assert (ny, nx) in ((100, 100), (200, 200)) and m.env.terrain.cell_size == 0.5
        assert m.blocked.shape == m.env.terrain.shape
        if m.blocked.any():
            assert np.all(m.env.terrain.heights[m.blocked] == m.options['ceiling_m'])
            assert m.options['ceiling_m'] == m.options['d_t_max'] + m.options['z_margin_m']
    else:
        assert m.env.terrain.cell_size == 50.0


@pytest.mark.parametrize('name', ['occ_blocks_10', 'occ_blocks_30', 'occ_maze', 'occ_unknown',
                                  'elev_peak_field'])
def test_maps_are_deterministic_per_seed(name):
    a, b = suite.BUILDERS[name](3), suite.BUILDERS[name](3)
    other = suite.BUILDERS[name](4)
    np.testing.assert_array_equal(a.env.terrain.heights, b.env.terrain.heights)
    assert not np.array_equal(a.env.terrain.heights, other.env.terrain.heights)


@pytest.mark.parametrize('name', MAPS)
def test_solvable_agrees_with_the_route_stage_and_the_free_cells(name, built):
    m = built[name]
    route = suite.grid_route(m)
    assert route.ok == m.solvable, route.reason
    if m.kind == 'occupancy':
        t = m.env.terrain
        assert suite.free_cells_connected(m.blocked, m.start, m.goal, t.x0, t.y0,
                                          t.dx) == m.solvable
    if m.solvable:
        straight = float(np.linalg.norm(m.goal[:2] - m.start[:2]))
        assert route.lengths[0] >= straight - 1e-6
    else:
        assert route.code == 'NO_ROUTE' and route.runtime_s < 1.0


def test_hard_maps_block_the_straight_line(built):
    for name in ('occ_wall_gap', 'occ_u_trap', 'occ_thick_wall', 'occ_maze', 'elev_ridge_gap'):
        m = built[name]
        c = m.config()
        line = np.linspace(m.start, m.goal, 400)
        assert not verify_path(m.env, line, d_t_min=c.d_t_min, limits=c.limits).ok, name


# ---------------------------------------------------------------------------------------
# Best-known values
# ---------------------------------------------------------------------------------------
def _best_known():
    if not suite.BEST_KNOWN_PATH.is_file():
        pytest.fail(f'{suite.BEST_KNOWN_PATH} is missing: run scripts/best_known_maps.py')
    return suite.load_best_known()


def test_best_known_is_well_formed_and_says_upper_bound():
    doc = _best_known()
    assert 'upper bound' in doc['note']
    assert {'budget_per_run', 'seed', 'encoding'} <= set(doc['settings'])
    assert len(doc['maps']) >= 15
    for name, rec in doc['maps'].items():
        assert name in suite.BUILDERS or name in suite.SCENARIOS
        assert {'fitness', 'knots', 'method', 'nfev', 'seed', 'waypoints'} <= set(rec)
        assert rec['verified'] is True and rec['nfev'] > 0
        assert len(rec['knots']) == rec['waypoints'] + 2
        if name in suite.BUILDERS:
            assert suite.get_map(name).solvable


@pytest.mark.parametrize('name', ['occ_u_trap', 'occ_thick_wall', 'occ_maze', 'elev_ridge_gap',
                                  'paper'])
def test_best_known_paths_reverify_with_their_stored_fitness(name):
    doc = _best_known()
    if name not in doc['maps']:
        pytest.fail(f'{name} has no best-known value')
    rec = doc['maps'][name]
    m = suite.get_map(name, rec.get('map_seed', 0))
    got = suite.evaluate_knots(m, rec['knots'])
    assert got['verified'], got['reason']
    assert math.isclose(got['fitness'], rec['fitness'], rel_tol=1e-9)
    c = m.config()
    straight_km = float(np.linalg.norm(m.goal - m.start)) / 1000.0
    assert rec['fitness'] >= c.fuel_weight * c.fuel_per_km * straight_km - 1e-9
    if m.kind == 'occupancy':                      # fuel_per_km 1000: fitness in metres
        assert rec['fitness'] <= 1.2 * rec['grid_route_m']


def test_paper_best_known_is_at_most_the_known_value():
    rec = _best_known()['maps'].get('paper')
    assert rec is not None and rec['fitness'] <= 21.1475 * 1.002


def test_evaluate_knots_rejects_knots_of_another_problem(built):
    m = built['occ_open']
    with pytest.raises(ValueError, match='start to the goal'):
        suite.evaluate_knots(m, [[0.0, 0.0, 2.0], [1.0, 1.0, 2.0], [2.0, 2.0, 2.0]])


# ---------------------------------------------------------------------------------------
# Suite runner and CLI
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope='module')
def small_suite():
    with ThreadPoolExecutor(max_workers=2) as pool:
        return run_map_suite('occ_wall_gap,occ_closed_wall', 'pso', runs=2, pop_size=10,
                             max_iter=15, executor=pool, progress=False)


def test_suite_runner_records_every_field(small_suite):
    data = json.loads(json.dumps(small_suite.to_dict()))
    s = data['settings']
    assert s['entries'] == [OLD_DEFAULT.key, NEW_DEFAULT.key, 'pso/-']
    assert s['scenarios'] == ['occ_wall_gap', 'occ_closed_wall']
    assert s['maps']['occ_wall_gap']['grid_route_ok'] is True
    assert s['maps']['occ_closed_wall']['grid_route_m'] is None
    assert len(data['records']) == 6 and len(data['runs']) == 12
    for rec in data['records']:
        for key in ('verified', 'runs', 'median', 'best_known', 'median_over_best_known',
                    'median_length_m', 'grid_route_m', 'length_over_grid_route', 'no_route',
                    'no_route_time_s', 'runtime_median_s', 'codes', 'all_verified'):
            assert key in rec
        assert rec['runs'] == 2 and rec['all_verified']
    new = small_suite.record('occ_closed_wall', NEW_DEFAULT.algorithm, NEW_DEFAULT.preset,
                             NEW_DEFAULT.seeding)
    assert new['verified'] == 0 and new['no_route'] == 2 and new['no_route_time_s'] < 5.0
    old = small_suite.record('occ_closed_wall', 'agwo3', 'corrected', 'none')
    assert old['verified'] == 0 and old['no_route'] == 0
    targets = {t['target'].split(':')[0] for t in s['targets']}
    assert 'new default' in targets
    text = format_suite_table(data)
    assert 'occ_closed_wall' in text and 'targets:' in text


def test_cli_suite_writes_json(tmp_path, capsys):
    out = tmp_path / 'suite.json'
    rc = main(['bench', 'plan', '--suite', 'maps', '--maps', 'occ_open', '--algorithms', 'de',
               '--runs', '1', '--pop', '8', '--iters', '5', '--workers', '1', '--json',
               str(out), '--no-progress'])
    captured = capsys.readouterr()
    assert rc == 0 and 'map suite: 1 maps' in captured.out
    data = json.loads(out.read_text())
    assert data['settings']['entries'] == [OLD_DEFAULT.key, NEW_DEFAULT.key, 'de/-']


@pytest.mark.parametrize('argv, needle', [
    (['--maps', 'atlantis'], 'unknown map'),
    (['--suite', 'maps', '--plot', 'figs'], '--plot is not available with --suite'),
    (['--suite', 'maps', '--algorithms', 'agwo3+fast'], 'suffix must be +route'),
])
def test_cli_suite_bad_input_exits_2(argv, needle, capsys):
    assert main(['bench', 'plan', '--no-progress', '--workers', '1'] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_entries_carry_their_seeding():
    from agwo_planner.bench.planning import parse_entries, suite_entries

    keys = [e.key for e in parse_entries('agwo3,agwo3+route,pso+route', 'both')]
    assert keys == ['agwo3/corrected', 'agwo3/paper', 'agwo3/corrected+route', 'pso/-+route']
    assert [e.key for e in suite_entries('de,agwo3')] == [OLD_DEFAULT.key, NEW_DEFAULT.key,
                                                          'de/-']
    assert NEW_DEFAULT.seeding == 'route' and OLD_DEFAULT.seeding == 'none'
