# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""``agwo plan`` and ``agwo demo``: the paper scenario, the real DEM, exit codes."""

import json
import os
from pathlib import Path

from agwo_planner.cli.main import main
from agwo_planner.env.raster import load_raster
import numpy as np
import pytest

SHARED = Path(__file__).resolve().parents[2] / 'shared' / 'data' / 'ChrismasTerrain.tif'
DEM = Path(os.environ.get('AGWO_TEST_DEM', SHARED))


def test_paper_scenario_plans_a_verified_path(tmp_path, capsys):
    out = tmp_path / 'plan.json'
    rc = main(['plan', '--seed', '3', '--json', str(out), '--plot', str(tmp_path)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc['success'] and doc['code'] == 'OK' and doc['algorithm'] == 'agwo2r'
    # route seeding (default): at most 30 x 500 (the stagnation stop may end it earlier),
    # the polish spends evaluations on top
    assert doc['nfev'] == 30 * doc['nit'] + doc['polish_nfev'] and 75 < doc['nit'] <= 500
    assert doc['route']['code'] == 'OK' and doc['route']['n_routes'] >= 1
    # fitness of the magnitude of the paper's Table 5 (about 21-35)
    assert 21.0 <= doc['cost']['total'] <= 35.0
    assert doc['cost']['total'] == pytest.approx(doc['cost']['fuel'] + doc['cost']['threat'])
    assert doc['min_clearance_m'] >= 10.0
    path = np.array(doc['path'])
    assert np.allclose(path[0], [0, 10000, 3000]) and np.allclose(path[-1], [21000, 10000, 2000])
    for name in ('plan_3d.png', 'plan_top.png', 'plan_convergence.png'):
        assert (tmp_path / name).stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert 'fitness' in printed and 'fuel' in printed and 'threat' in printed


def test_demo_writes_json_and_figures(tmp_path):
    assert main(['demo', '--out', str(tmp_path)]) == 0
    doc = json.loads((tmp_path / 'plan.json').read_text())
    assert doc['success'] and doc['scenario'] == 'paper'
    assert (tmp_path / 'plan_top.png').exists()


def test_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: x\nterrain: {type: flat, size: [1000, 1000], cell: -5}\n'
                   'start: [0, 0, 100]\ngoal: [900, 900, 100]\n')
    assert main(['plan', '--scenario', str(bad)]) == 2
    assert 'cell' in capsys.readouterr().err
    assert main(['plan', '--pop', '2']) == 2
    assert 'pop_size' in capsys.readouterr().err
    assert main(['plan', '--start', '1,2,3,4']) == 2
    assert 'two or three finite numbers' in capsys.readouterr().err
    assert main(['plan', '--goal', '-5,10000']) == 2          # no terrain under it for --agl
    assert 'outside the map' in capsys.readouterr().err
    assert main(['plan', '--goal', '21000,10000', '--agl', '-1']) == 2
    assert '--agl' in capsys.readouterr().err
    assert main(['plan', '--algorithm', 'nope']) == 2
    assert main(['plan', '--scenario', str(tmp_path / 'missing.yaml')]) == 2
    assert main(['plan', '--dem', str(bad), '--start', '0,0,0', '--goal', '1,1,1']) == 2


def test_no_safe_path_exits_1(tmp_path):
    scenario = tmp_path / 'wall.yaml'
    scenario.write_text(
        'name: wall\nterrain: {type: flat, size: [5000, 5000], cell: 100, elevation: 0}\n'
        'peaks:\n  - {x: 2500, y: 2500, height: 3000, sigma_x: 600, sigma_y: 8000}\n'
        'start: [0, 2500, 200]\ngoal: [5000, 2500, 200]\n'
        'limits: {ceiling_m: 1000}\noptimizer: {pop_size: 10, max_iter: 20, seed: 1}\n')
    out = tmp_path / 'plan.json'
    assert main(['plan', '--scenario', str(scenario), '--json', str(out)]) == 1
    doc = json.loads(out.read_text())
    assert not doc['success'] and doc['reason'] and 'path' in doc


def test_start_inside_terrain_fails_fast(tmp_path):
    out = tmp_path / 'plan.json'
    rc = main(['plan', '--start', '6500,9300,1000', '--json', str(out), '--quiet'])
    assert rc == 1
    doc = json.loads(out.read_text())
    assert doc['code'] == 'START_OCCUPIED' and doc['nfev'] == 0


@pytest.mark.skipif(not DEM.exists(), reason=f'real DEM not found at {DEM} (shared/data is '
                    'only present in the development checkout)')
def test_real_dem_plans_with_clearance_at_every_cell(tmp_path):
    raster = load_raster(DEM)
    grid = raster.grid
    xmin, xmax, ymin, ymax = grid.extent
    start_xy = (xmin + 400.0, ymin + 600.0)
    goal_xy = (xmax - 500.0, ymax - 700.0)
    start = (*start_xy, float(grid.cell_max(*start_xy)) + 80.0)
    goal = (*goal_xy, float(grid.cell_max(*goal_xy)) + 80.0)
    assert np.hypot(goal[0] - start[0], goal[1] - start[1]) > 4000.0     # several km apart
    out = tmp_path / 'dem.json'
    rc = main(['plan', '--dem', str(DEM), '--start', ','.join(map(str, start)),
               '--goal', ','.join(map(str, goal)), '--seed', '2', '--json', str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    path = np.array(doc['path'])
    # independent check at every DEM cell along the path: sample at a fifth of a cell
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    dense = [path[:1]]
    for a, b, n in zip(path[:-1], path[1:], np.ceil(seg / (grid.cell_size / 5)).astype(int) + 1):
        dense.append(a + np.linspace(0, 1, n)[1:, None] * (b - a))
    dense = np.vstack(dense)
    cols = np.floor((dense[:, 0] - grid.x0) / grid.dx).astype(int)
    rows = np.floor((dense[:, 1] - grid.y0) / grid.dy).astype(int)
    h = grid.heights
    cols = np.clip(cols, 0, h.shape[1] - 2)
    rows = np.clip(rows, 0, h.shape[0] - 2)
    cell_top = np.maximum.reduce([h[rows, cols], h[rows + 1, cols], h[rows, cols + 1],
                                  h[rows + 1, cols + 1]])
    assert (dense[:, 2] - cell_top).min() >= 10.0
    assert doc['origin'] is not None and -11 < doc['origin']['lat'] < -10


@pytest.mark.skipif(not DEM.exists(), reason=f'real DEM not found at {DEM}')
def test_mission_waypoints_of_a_dem_plan_are_exact_in_the_raster_crs(tmp_path):
    # the raster's map frame is a shifted projected CRS, not an ENU tangent plane: the
    # items must land on the planned path (a tangent plane is off by ~10 m at 5 km)
    plan_file, wpl = tmp_path / 'plan.json', tmp_path / 'mission.waypoints'
    assert main(['plan', '--dem', str(DEM), '--start', '300,500,320', '--goal', '4900,3900,330',
                 '--seed', '4', '--json', str(plan_file), '--quiet']) == 0
    assert main(['mission', 'export', '--plan', str(plan_file), '--format', 'wpl',
                 '--out', str(wpl), '--end', 'land']) == 0      # only the planned waypoints
    georef = load_raster(DEM).georef
    path = np.array(json.loads(plan_file.read_text())['path'])
    rows = [line.split('\t') for line in wpl.read_text().splitlines()[1:]]
    waypoints = [r for r in rows if r[3] == '16' and int(r[0]) > 0]     # NAV_WAYPOINT items
    assert waypoints
    for row in waypoints:
        x, y = georef.geo_to_local(float(row[8]), float(row[9]))
        assert np.hypot(path[:, 0] - x, path[:, 1] - y).min() < 0.05


def test_plan_help_states_the_planner_defaults(capsys):
    from agwo_planner.planning.planner import PlannerConfig
    from agwo_planner.planning.route import MAX_CELLS
    assert main(['plan', '--help']) == 0
    text = ' '.join(capsys.readouterr().out.split())
    d = PlannerConfig()
    for phrase in (f'default {d.algorithm};', f'default {d.encoding}:', f'default {d.seeding}:',
                   f'(default {d.n_routes})', f'(default {d.route_cells}, at most {MAX_CELLS})',
                   f'default {d.polish}:', f'(default {d.polish_nfev})',
                   f'default {d.preset};', f'else {d.pop_size} as', f'else {d.max_iter} as'):
        assert phrase in text


def test_plan_seeding_none_is_the_old_planner(tmp_path):
    out = tmp_path / 'plan.json'
    rc = main(['plan', '--seed', '3', '--seeding', 'none', '--iters', '60', '--quiet',
               '--json', str(out)])
    doc = json.loads(out.read_text())
    assert rc in (0, 1) and doc['nfev'] == 30 * 60 and doc['polish_nfev'] == 0
    assert 'route' not in doc and len(doc['waypoints']) == 8 + 2


def test_end_point_without_altitude_is_agl_above_the_terrain_as_in_ros(tmp_path):
    from agwo_planner.cli.plan_cmd import DEFAULT_AGL_M
    from agwo_planner.env.scenario import load_scenario, packaged_scenario_path
    from agwo_planner.ros.params import SPECS

    assert SPECS['default_altitude_agl_m'].default == DEFAULT_AGL_M == 100.0
    env = load_scenario(packaged_scenario_path('paper')).environment
    for extra, agl in (([], DEFAULT_AGL_M), (['--agl', '250'], 250.0)):
        out = tmp_path / f'agl{agl:g}.json'
        assert main(['plan', '--goal', '21000,10000', '--seed', '1', '--quiet',
                     '--json', str(out)] + extra) == 0
        doc = json.loads(out.read_text())
        ground = float(env.terrain.cell_max(21000.0, 10000.0))
        assert doc['path'][-1] == pytest.approx([21000.0, 10000.0, ground + agl])
        assert doc['path'][0] == pytest.approx([0.0, 10000.0, 3000.0])   # Z given: as given
