# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Scenario files: the shipped scenarios, round trips and one clear error per bad field."""

import copy
import math
import os
from pathlib import Path

from agwo_planner.env import (dump, load_scenario, packaged_scenario_path, Scenario,
                              scenario_from_dict, scenario_to_dict, ScenarioError,
                              segment_clearance)
from agwo_planner.env.scenario import PLANNER_OPTION_KEYS
import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin
import yaml

ROOT = Path(__file__).resolve().parents[1]
DEM_NAME = 'ChrismasTerrain.tif'


def _dem_folder():
    folders = [p for p in os.environ.get('AGWO_DATA_DIR', '').split(os.pathsep) if p]
    folders.append(str(ROOT.parent / 'shared' / 'data'))
    for folder in folders:
        if (Path(folder) / DEM_NAME).is_file():
            return folder
    pytest.skip(f'{DEM_NAME} not found in {folders} (set AGWO_DATA_DIR to its folder)')


def _write_tif(path, data, crs='EPSG:32748', nodata=None, cell=10.0):
    data = np.asarray(data, dtype=np.float32)
    with rasterio.open(path, 'w', driver='GTiff', width=data.shape[1], height=data.shape[0],
                       count=1, dtype='float32', crs=crs, nodata=nodata,
                       transform=from_origin(500000.0, 8900000.0, cell, cell)) as ds:
        ds.write(data, 1)
    return path


def _line(start, goal, spacing=10.0):
    n = int(math.ceil(np.linalg.norm(goal[:2] - start[:2]) / spacing)) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    return start + t * (goal - start)


def _fitness(env, waypoints, d_t_min, d_t_max, spacing=5.0):
    """Return 1 * km + 10 * sum_k length-weighted mean p_k, and the minimum clearance."""
    pts = np.concatenate([_line(a, b, spacing)[:-1] for a, b in
                          zip(waypoints[:-1], waypoints[1:])] + [waypoints[-1:]])
    step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    p = env.threat_probability(pts, d_t_min, d_t_max)
    mean_p = (0.5 * (p[1:] + p[:-1]) * step[:, None]).sum(axis=0) / step.sum()
    clearance = pts[:, 2] - env.terrain.height(pts[:, 0], pts[:, 1])
    return step.sum() / 1000.0 + 10.0 * mean_p.sum(), float(clearance.min())


# --------------------------------------------------------------------------- paper.yaml


@pytest.fixture(scope='module')
def paper():
    return load_scenario(packaged_scenario_path('paper'))


def test_paper_scenario_matches_the_paper_settings(paper):
    assert isinstance(paper, Scenario) and paper.name == 'paper'
    env = paper.environment
    np.testing.assert_array_equal(paper.start, [0.0, 10000.0, 3000.0])
    np.testing.assert_array_equal(paper.goal, [21000.0, 10000.0, 2000.0])
    assert env.extent == (0.0, 21000.0, 0.0, 20000.0)
    assert env.terrain.dx == env.terrain.dy == 100.0
    assert env.h_min == 0.0
    assert 0.0 < env.dem.heights.min() and env.dem.heights.max() <= 500.0   # a gentle DEM
    assert len(paper.peaks) == 7 and len(env.cones) == 7
    assert all(3200.0 <= p.height <= 4500.0 for p in paper.peaks)
    assert all(1000.0 <= s <= 2500.0 for p in paper.peaks for s in (p.sigma_x, p.sigma_y))
    opts = paper.planner_options
    assert set(opts) <= set(PLANNER_OPTION_KEYS)
    assert opts == {'pop_size': 30,
                    'max_iter': 500, 'seed': 1, 'fuel_weight': 1.0, 'threat_weight': 10.0,
                    'fuel_per_km': 1.0, 'd_t_min': 10.0, 'd_t_max': 300.0,
                    'ceiling_m': 3500.0}


def test_paper_straight_line_penetrates_the_fused_terrain(paper):
    env = paper.environment
    pts = _line(paper.start, paper.goal, spacing=10.0)
    depth = env.terrain.height(pts[:, 0], pts[:, 1]) - pts[:, 2]
    assert np.all(np.isfinite(depth))                           # the line is inside the map
    assert depth.max() > 1000.0                                 # about 1070 m under a peak
    # Two separate mountains block it (two runs of samples below the terrain).
    blocked = (depth > 0).astype(int)
    assert int(np.sum(np.diff(blocked) == 1)) == 2
    clearance, _ = segment_clearance(env.terrain, paper.start, paper.goal)
    assert clearance == pytest.approx(-depth.max(), abs=1.0)


def test_paper_has_a_safe_detour_of_table_5_magnitude(paper):
    env = paper.environment
    detour = np.array([paper.start, (6500, 11200, 2700), (11000, 10000, 2480),
                       (15500, 8900, 2260), paper.goal], dtype=float)
    fitness, clearance = _fitness(env, detour, paper.d_t_min, paper.d_t_max)
    assert clearance > paper.d_t_min
    assert 21.0 <= fitness <= 35.0, fitness                     # about 21.5
    straight, straight_clearance = _fitness(env, detour[[0, -1]], paper.d_t_min, paper.d_t_max)
    assert straight_clearance < 0 and straight > 22.0           # infeasible and threatened


def test_config_copies_are_identical_to_the_packaged_scenarios():
    packaged = sorted(packaged_scenario_path('paper').parent.glob('*.yaml'))
    assert {p.name for p in packaged} >= {'paper.yaml', 'christmas.yaml'}
    for path in packaged:
        copy_path = ROOT / 'config' / 'scenarios' / path.name
        assert copy_path.read_bytes() == path.read_bytes(), f'{copy_path} differs from {path}'
    with pytest.raises(ValueError, match='paper'):
        packaged_scenario_path('nope')


def test_dump_round_trips(paper, tmp_path):
    text = dump(paper, tmp_path / 'copy.yaml')
    assert yaml.safe_load(text) == scenario_to_dict(paper)
    again = load_scenario(tmp_path / 'copy.yaml')
    np.testing.assert_array_equal(again.environment.terrain.heights,
                                  paper.environment.terrain.heights)
    np.testing.assert_array_equal(again.start, paper.start)
    np.testing.assert_array_equal(again.goal, paper.goal)
    assert again.environment.cones == paper.environment.cones
    assert again.planner_options == paper.planner_options
    assert scenario_to_dict(again) == scenario_to_dict(paper)


def test_flat_terrain_with_explicit_cones_and_no_fly():
    data = {'terrain': {'type': 'flat', 'size': [2000, 1000], 'cell': 50, 'elevation': 30},
            'origin': [47.4, 8.5, 400.0], 'h_min': 20,
            'peaks': [{'x': 1000, 'y': 500, 'height': 300, 'sigma_x': 100, 'sigma_y': 150}],
            'cones': [{'x': 300, 'y': 300, 'apex_z': 200, 'base_radius': 80}],
            'no_fly': [{'x': 1500, 'y': 500, 'radius': 100, 'z_max': 500}],
            'start': [0, 500, 100], 'goal': [2000, 500, 100],
            'limits': {'max_climb_deg': 25, 'ceiling_m': None}}
    sc = scenario_from_dict(data)
    env = sc.environment
    # The 300 m peak with sigma_x 100 m would be flattened by up to 27 m on 50 m cells:
    # from_dem refines them 4 times (12.5 m), over the same extent.
    assert env.terrain.shape == (81, 161) and env.terrain.extent == (0.0, 2000.0, 0.0, 1000.0)
    assert env.origin == (47.4, 8.5, 400.0)
    assert env.terrain.height(0.0, 0.0) == pytest.approx(50.0)           # DEM + h_min
    assert len(env.cones) == 2 and env.cones[1].base_z == pytest.approx(50.0)
    assert env.no_fly[0].z_max == 500.0 and env.no_fly[0].z_min == -math.inf
    assert sc.planner_options['max_climb_deg'] == 25.0
    assert sc.planner_options['ceiling_m'] is None
    assert 'algorithm' not in sc.planner_options
    back = scenario_from_dict(scenario_to_dict(sc))
    assert back.environment.cones == env.cones and back.environment.no_fly == env.no_fly


# --------------------------------------------------------------------------- rasters


def test_raster_path_relative_to_yaml_and_geo_end_points(tmp_path, monkeypatch):
    monkeypatch.delenv('AGWO_DATA_DIR', raising=False)
    (tmp_path / 'maps').mkdir()
    _write_tif(tmp_path / 'maps' / 'dem.tif', np.full((30, 40), 100.0))
    spec = {'name': 'tiny', 'terrain': {'type': 'raster', 'path': 'maps/dem.tif'},
            'start': [10, 10, 200], 'goal_geo': [-10.0, 106.0, 250.0]}
    local = {k: v for k, v in spec.items() if k != 'goal_geo'}
    first = scenario_from_dict({**local, 'goal': [300, 200, 250]}, base_dir=tmp_path)
    lat, lon = first.georef.local_to_geo(300.0, 200.0)
    spec['goal_geo'] = [float(lat), float(lon), 250.0]
    (tmp_path / 'tiny.yaml').write_text(yaml.safe_dump(spec))
    sc = load_scenario(tmp_path / 'tiny.yaml')
    np.testing.assert_allclose(sc.goal, [300.0, 200.0, 250.0], atol=1e-6)
    assert sc.environment.crs == 'EPSG:32748' and sc.environment.origin == sc.georef.origin
    # Dumped elsewhere: the relative path becomes absolute, goal_geo stays geographic.
    other = tmp_path / 'elsewhere'
    other.mkdir()
    dump(sc, other / 'tiny.yaml')
    again = load_scenario(other / 'tiny.yaml')
    assert Path(again.terrain['path']).is_absolute()
    assert again.goal_geo == sc.goal_geo
    np.testing.assert_allclose(again.goal, sc.goal)


def test_raster_found_through_agwo_data_dir(tmp_path, monkeypatch):
    data_dir = tmp_path / 'data'
    data_dir.mkdir()
    _write_tif(data_dir / 'dem.tif', np.full((30, 40), 100.0))
    spec = {'terrain': {'type': 'raster', 'path': 'dem.tif'},
            'start': [10, 10, 200], 'goal': [300, 200, 250]}
    monkeypatch.delenv('AGWO_DATA_DIR', raising=False)
    with pytest.raises(ScenarioError, match='AGWO_DATA_DIR') as info:
        scenario_from_dict(spec, base_dir=tmp_path)
    assert info.value.field == 'terrain.path'
    monkeypatch.setenv('AGWO_DATA_DIR', os.pathsep.join([str(tmp_path / 'x'), str(data_dir)]))
    sc = scenario_from_dict(spec, base_dir=tmp_path)
    assert sc.raster.path == str(data_dir / 'dem.tif')
    assert sc.terrain['path'] == 'dem.tif'                  # written back as given
    monkeypatch.setenv('MY_MAPS', str(data_dir))
    spec['terrain']['path'] = '${MY_MAPS}/dem.tif'
    assert scenario_from_dict(spec).environment.terrain.shape == (30, 40)


def test_christmas_scenario(monkeypatch):
    monkeypatch.setenv('AGWO_DATA_DIR', _dem_folder())
    sc = load_scenario(packaged_scenario_path('christmas'))
    env = sc.environment
    assert env.crs == 'EPSG:28348' and env.terrain.shape == (879, 1045)
    assert sc.raster.nodata_filled == 0
    for point in (sc.start, sc.goal):
        agl = point[2] - float(env.dem.height(point[0], point[1]))
        assert 60.0 <= agl <= 120.0
    assert np.linalg.norm(sc.goal[:2] - sc.start[:2]) > 4000.0
    np.testing.assert_allclose(sc.start[:2], [600.0, 500.0], atol=0.2)
    assert len(env.no_fly) == 1 and len(env.cones) == 2
    line = _line(sc.start, sc.goal, spacing=2.5)
    assert np.any(env.in_no_fly(line) >= 0)
    assert env.threat_probability(line, sc.d_t_min, sc.d_t_max).max(axis=0).min() > 0.5
    clearance, _ = segment_clearance(env.terrain, sc.start, sc.goal)
    assert clearance < 0                                     # the threat peak is on the line


# --------------------------------------------------------------------------- bad files


def _base():
    return {'name': 'bad', 'terrain': {'type': 'flat', 'size': [2000, 1000], 'cell': 100},
            'peaks': [{'x': 500, 'y': 500, 'height': 300, 'sigma_x': 100, 'sigma_y': 100},
                      {'x': 900, 'y': 500, 'height': 300, 'sigma_x': 100, 'sigma_y': 100},
                      {'x': 1500, 'y': 500, 'height': 300, 'sigma_x': 100, 'sigma_y': 100}],
            'cones': [{'x': 100, 'y': 100, 'apex_z': 200, 'base_z': 0, 'base_radius': 50}],
            'no_fly': [{'x': 1200, 'y': 800, 'radius': 50}],
            'start': [0, 500, 400], 'goal': [2000, 500, 400],
            'weights': {'fuel': 1, 'threat': 10, 'fuel_per_km': 1},
            'd_t_min': 10, 'd_t_max': 300,
            'optimizer': {'algorithm': 'agwo3', 'pop_size': 30, 'max_iter': 50, 'seed': 1},
            'limits': {'max_climb_deg': 30}}


def _set(path, value):
    def mutate(data):
        *parents, last = path
        node = data
        for key in parents:
            node = node[key]
        if value is _DELETE:
            del node[last]
        else:
            node[last] = value
    return mutate


_DELETE = object()

BAD = [
    (_set(['terrain'], _DELETE), 'terrain', 'terrain is required'),
    (_set(['start'], _DELETE), 'start', 'start is required'),
    (_set(['peaks', 2, 'sigma_x'], -5), 'peaks[2].sigma_x',
     'peaks[2].sigma_x must be > 0, got -5'),
    (_set(['peaks', 0, 'height'], _DELETE), 'peaks[0].height', 'peaks[0].height is required'),
    (_set(['peaks', 1, 'x'], 'abc'), 'peaks[1].x', "must be a number, got str 'abc'"),
    (_set(['peaks', 1, 'y'], '1e3'), 'peaks[1].y', 'write 1.0e3'),
    (_set(['peaks', 1, 'sigma_y'], float('nan')), 'peaks[1].sigma_y', 'must be finite, got nan'),
    (_set(['peaks', 0, 'width'], 3), 'peaks[0].width', 'allowed keys of peaks[0]: x, y, height'),
    (_set(['peaks'], {'x': 1}), 'peaks', 'peaks must be a list'),
    (_set(['peaks', 0], [1, 2, 3]), 'peaks[0]', 'peaks[0] must be a mapping'),
    (_set(['start'], [0, 1]), 'start', 'start must be a list of 3 numbers'),
    (_set(['goal'], '2000, 500, 400'), 'goal', 'goal must be a list of 3 numbers'),
    (_set(['start', 1], 'a'), 'start[1]', 'start[1] must be a number'),
    (_set(['goal', 2], float('inf')), 'goal[2]', 'goal[2] must be finite, got inf'),
    (_set(['d_t_min'], -1), 'd_t_min', 'd_t_min must be >= 0, got -1'),
    (_set(['d_t_max'], 5), 'd_t_max', 'd_t_max must be > d_t_min (10), got 5'),
    (_set(['no_fly', 0, 'radius'], -50), 'no_fly[0].radius', 'no_fly[0].radius must be > 0'),
    (_set(['no_fly', 0], {'x': 0, 'y': 0, 'radius': 5, 'z_min': 500, 'z_max': 100}),
     'no_fly[0].z_max', 'no_fly[0].z_max must be > z_min (500), got 100'),
    (_set(['cones', 0, 'base_radius'], 0), 'cones[0].base_radius', 'must be > 0, got 0'),
    (_set(['cones', 0, 'apex_z'], -10), 'cones[0].apex_z', 'must be above base_z'),
    (_set(['peeks'], []), 'peeks', 'allowed keys of the scenario: name, description, terrain'),
    (_set(['terrain', 'colour'], 'red'), 'terrain.colour',
     'allowed keys of terrain (type flat): type, size, cell, elevation'),
    (_set(['terrain', 'type'], 'lunar'), 'terrain.type',
     'terrain.type must be one of flat, synthetic, raster'),
    (_set(['terrain', 'type'], _DELETE), 'terrain.type', 'terrain.type is required'),
    (_set(['terrain', 'cell'], _DELETE), 'terrain.cell', 'terrain.cell is required'),
    (_set(['terrain', 'size'], [2050, 1000]), 'terrain.size[0]', 'must be a multiple of'),
    (_set(['terrain', 'cell'], 0.01), 'terrain.cell', 'use a larger cell'),
    (_set(['terrain'], 'flat'), 'terrain', 'terrain must be a mapping'),
    (_set(['weights', 'threat'], -1), 'weights.threat', 'weights.threat must be >= 0'),
    (_set(['weights', 'fuel_per_km'], 0), 'weights.fuel_per_km', 'must be > 0'),
    (_set(['optimizer', 'pop_size'], 2.5), 'optimizer.pop_size', 'must be an integer'),
    (_set(['optimizer', 'max_iter'], True), 'optimizer.max_iter', 'must be an integer'),
    (_set(['optimizer', 'algorithm'], 'nope'), 'optimizer.algorithm', 'unknown method'),
    (_set(['optimizer', 'preset'], 'fast'), 'optimizer.preset', 'corrected, paper'),
    (_set(['optimizer', 'wolves'], 3), 'optimizer.wolves', 'allowed keys of optimizer'),
    (_set(['limits', 'max_climb_deg'], 120), 'limits.max_climb_deg', 'must be <= 90'),
    (_set(['h_min'], -3), 'h_min', 'h_min must be >= 0'),
    (_set(['start_geo'], [-10.5, 105.6, 100]), 'start', 'either start or start_geo'),
    (_set(['name'], 42), 'name', 'name must be non-empty text'),
]


@pytest.mark.parametrize('mutate, field, words', BAD, ids=[b[2][:40] for b in BAD])
def test_bad_scenario_gives_one_error_naming_the_field(mutate, field, words, tmp_path):
    data = _base()
    scenario_from_dict(copy.deepcopy(data))                 # the base is valid
    mutate(data)
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert err.field == field
    assert words in str(err)
    assert str(err).startswith(f'{path}: {field}')
    assert err.__cause__ is None and err.__suppress_context__


def test_start_geo_needs_raster_terrain():
    data = _base()
    del data['start']
    data['start_geo'] = [-10.5, 105.6, 100.0]
    with pytest.raises(ScenarioError, match='start_geo needs georeferenced terrain') as info:
        scenario_from_dict(data)
    assert info.value.field == 'start_geo'


@pytest.mark.parametrize('case, field, words', [
    ('text', 'terrain.path', 'cannot read raster'),
    ('missing', 'terrain.path', 'not found'),
    ('no_crs', 'terrain.path', 'no coordinate reference system'),
    ('bad_crs', 'terrain.assume_crs', 'not a known coordinate reference system'),
    ('all_nodata', 'terrain.path', 'no valid cells'),
    ('unset_variable', 'terrain.path', 'AGWO_NO_SUCH_VARIABLE, which is not set'),
    ('bad_package', 'terrain.path', "package 'no_such_package' is not installed"),
    ('bad_resampling', 'terrain.resampling', 'terrain.resampling must be one of'),
])
def test_bad_raster_terrain_gives_one_error(case, field, words, tmp_path, monkeypatch):
    monkeypatch.delenv('AGWO_DATA_DIR', raising=False)
    terrain = {'type': 'raster', 'path': 'dem.tif'}
    if case == 'text':
        (tmp_path / 'dem.tif').write_text('not a raster')
    elif case == 'no_crs':
        _write_tif(tmp_path / 'dem.tif', np.zeros((5, 5)), crs=None)
    elif case == 'bad_crs':
        _write_tif(tmp_path / 'dem.tif', np.zeros((5, 5)), crs=None)
        terrain['assume_crs'] = 'EPSG:999999'
    elif case == 'all_nodata':
        _write_tif(tmp_path / 'dem.tif', np.full((5, 5), -1.0), nodata=-1.0)
    elif case == 'unset_variable':
        terrain['path'] = '${AGWO_NO_SUCH_VARIABLE}/dem.tif'
    elif case == 'bad_package':
        terrain['path'] = 'package://no_such_package/dem.tif'
    elif case == 'bad_resampling':
        _write_tif(tmp_path / 'dem.tif', np.zeros((5, 5)))
        terrain['resampling'] = 'biggest'
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump({'terrain': terrain, 'start': [0, 0, 10],
                                    'goal': [40, 40, 10]}))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field == field
    assert words in str(info.value) and str(info.value).startswith(f'{path}: {field}')


@pytest.mark.parametrize('text, words', [
    ('terrain: {type: flat\nstart: [0, 0, 1]\n', 'invalid YAML: line'),
    ('- just\n- a list\n', 'the scenario must be a mapping'),
    ('', 'scenario file is empty'),
    ('terrain: {type: flat}\nterrain: {type: raster}\n', "duplicate key 'terrain'"),
])
def test_unparsable_files_give_one_error(text, words, tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text(text)
    with pytest.raises(ScenarioError, match=words) as info:
        load_scenario(path)
    assert str(info.value).startswith(str(path))
    with pytest.raises(ScenarioError, match='scenario file not found'):
        load_scenario(tmp_path / 'absent.yaml')


def test_junk_anywhere_gives_scenario_error_never_a_crash():
    junk = [None, 'x', -1, 0, float('nan'), [], {}, True, [1, 2], {'a': 1}]

    def leaves(node, path=()):
        items = node.items() if isinstance(node, dict) else enumerate(node)
        for key, value in items:
            if isinstance(value, (dict, list)) and value:
                yield from leaves(value, path + (key,))
            yield path + (key,)

    base = _base()
    count = 0
    for path in list(leaves(base)):
        for value in junk:
            data = copy.deepcopy(base)
            _set(list(path), value)(data)
            try:
                scenario_from_dict(data)
            except ScenarioError as exc:
                assert exc.field, (path, value, str(exc))
            count += 1
    assert count > 500


@pytest.mark.parametrize('name', ['paper', 'christmas'])
def test_ros_config_copy_of_a_packaged_scenario_is_identical(name):
    packaged = ROOT / 'agwo_planner' / 'data' / 'scenarios' / f'{name}.yaml'
    assert (ROOT / 'config' / 'scenarios' / f'{name}.yaml').read_bytes() == packaged.read_bytes()
