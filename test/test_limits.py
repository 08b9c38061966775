# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Stated limits: every measured hostile input ends in exit 2 with one line, before work."""

import gc

from agwo_planner import limits
from agwo_planner.cli.main import main
from agwo_planner.env.model import Grid
from agwo_planner.env.raster import load_raster
from agwo_planner.env.scenario import packaged_scenario_path
from agwo_planner.env.synthetic import synthetic_dem
from agwo_planner.planning import cost
from agwo_planner.planning.encoding import sample_spline
from agwo_planner.planning.planner import PlannerConfig
import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin

FAST = ['--iters', '20', '--pop', '10', '--seed', '1', '--quiet']


def _paper(tmp_path, old, new, name='s.yaml'):
    text = packaged_scenario_path('paper').read_text(encoding='utf-8')
    assert old in text
    file = tmp_path / name
    file.write_text(text.replace(old, new, 1), encoding='utf-8')
    return str(file)


def _one_error_line(capsys, argv, *words):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('agwo: error: '), err
    assert 'Traceback' not in err
    for word in words:
        assert word in lines[0], lines[0]
    assert len(lines[0]) < 2100
    return lines[0]


def _sparse_tif(path, side):
    with rasterio.open(path, 'w', driver='GTiff', width=side, height=side, count=1,
                       dtype='float32', crs='EPSG:32648', transform=from_origin(5e5, 9e6, 1, 1),
                       tiled=True, blockxsize=256, blockysize=256, sparse_ok=True,
                       compress='deflate'):
        pass
    return str(path)


def _small_tif(path, cell=10.0, side=40):
    heights = np.random.default_rng(0).uniform(0, 50, (1, side, side)).astype('float32')
    with rasterio.open(path, 'w', driver='GTiff', width=side, height=side, count=1,
                       dtype='float32', crs='EPSG:32648',
                       transform=from_origin(5e5, 9e6, cell, cell)) as ds:
        ds.write(heights)
    return str(path)


@pytest.mark.parametrize('old, new, words', [
    ('h_min: 0 ', 'h_min: ' + '9' * 400 + ' ', ('h_min', '1e+07')),       # beyond float range
    ('cell: 100', 'cell: 1.0e-320', ('terrain.cell', '16,777,216')),       # size / cell overflow
    ('size: [21000, 20000]', 'size: [1.0e+308, 1.0e+308]', ('terrain.size[0]',)),
    ('pop_size: 30', 'pop_size: 1000000000', ('optimizer.pop_size', '5000')),
    ('max_iter: 500', 'max_iter: 1000000000000', ('optimizer.max_iter', '10000000')),
    ('seed: 1\n', 'seed: 1\n  n_waypoints: 1000000\n', ('optimizer.n_waypoints', '100')),
    ('seed: 1\n', 'seed: ' + '7' * 30 + '\n', ('optimizer.seed',)),
    ('size: [21000, 20000]\n  cell: 100', 'size: [4998, 4998]\n  cell: 1', ('16,777,216',)),
    ('size: [21000, 20000]\n  cell: 100', 'size: [20000, 20000]\n  cell: 10',
     ('feature_m', 'smoothing')),
])
def test_scenario_numbers_out_of_range_exit_2(tmp_path, capsys, old, new, words):
    _one_error_line(capsys, ['plan', '--scenario', _paper(tmp_path, old, new)] + FAST, *words)


def test_billion_laughs_refused(tmp_path, capsys):
    lines = ['l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, 10):
        lines.append(f'l{k}: &l{k} [' + ', '.join([f'*l{k - 1}'] * 9) + ']')
    lines.append('terrain: *l9')
    file = tmp_path / 'laughs.yaml'
    file.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    _one_error_line(capsys, ['plan', '--scenario', str(file)], 'aliases', 'line 2')


@pytest.mark.parametrize('depth', [33, 1000, 50_000])
def test_deep_nesting_refused(tmp_path, capsys, depth):
    file = tmp_path / 'deep.yaml'
    file.write_text(f'terrain: {"[" * depth}{"]" * depth}\n', encoding='utf-8')
    _one_error_line(capsys, ['plan', '--scenario', str(file)], 'nesting deeper than 32')


def test_huge_value_is_not_formatted(tmp_path, capsys):
    file = tmp_path / 'long.yaml'
    file.write_text('terrain: ' + repr(['x' * 1000] * 500) + '\n', encoding='utf-8')
    line = _one_error_line(capsys, ['plan', '--scenario', str(file)], 'terrain')
    assert len(line) < 700


def test_oversized_scenario_file_refused(tmp_path, capsys):
    file = tmp_path / 'big.yaml'
    file.write_text('description: "' + 'y' * (limits.MAX_SCENARIO_BYTES + 10) + '"\n')
    _one_error_line(capsys, ['plan', '--scenario', str(file)], 'larger than the limit')


def test_too_many_peaks(tmp_path, capsys):
    peaks = ''.join('\n  - {x: 100, y: 100, height: 500, sigma_x: 100, sigma_y: 100}'
                    for _ in range(limits.MAX_THREATS + 1))
    scenario = _paper(tmp_path, 'peaks:                   # eq. 2', 'peaks:' + peaks +
                      '\npeaks_old:')
    text = open(scenario, encoding='utf-8').read().replace('peaks_old:', 'cones:', 1)
    text = text.replace('\n  - {x: 4000', '\n  - {x: 4000', 1)
    file = tmp_path / 'peaks.yaml'
    file.write_text(text.split('\ncones:')[0] + '\nstart: [0, 10000, 3000]\n'
                    'goal: [21000, 10000, 2000]\n', encoding='utf-8')
    _one_error_line(capsys, ['plan', '--scenario', str(file)], 'peaks has 1001 entries',
                    'at most 1000')


@pytest.mark.parametrize('path', ['package://os/x', '/' + 'a' * 5000, 'a\0b'])
def test_bad_raster_paths(tmp_path, capsys, path):
    file = tmp_path / 'p.yaml'
    file.write_text('terrain: {type: raster, path: "' + path.replace('\0', '\\0') + '"}\n'
                    'start: [0, 0, 0]\ngoal: [1, 1, 1]\n', encoding='utf-8')
    _one_error_line(capsys, ['plan', '--scenario', str(file)], 'terrain.path')


@pytest.mark.parametrize('argv, words', [
    (['--pop', '1000000000'], ('pop_size', '5,000')),
    (['--iters', '1000000000000'], ('max_iter',)),
    (['--waypoints', '1000000'], ('n_waypoints',)),
    (['--waypoints', '1000000000'], ('n_waypoints',)),
    (['--seed', str(2 ** 70)], ('seed',)),
    (['--h-min', 'nan'], ('--h-min',)),
    (['--start', '1e300,0,0'], ('start',)),
    (['--scenario', '/' + 'a' * 5000], ('File name too long',)),
    (['--dem', '/' + 'b' * 5000, '--start', '0,0,0', '--goal', '1,1,1'], ('raster',)),
])
def test_cli_arguments_out_of_range_exit_2(capsys, argv, words):
    _one_error_line(capsys, ['plan'] + FAST + argv, *words)


def test_outputs_checked_before_planning(tmp_path, capsys, monkeypatch):
    from agwo_planner.planning import planner

    def no_plan(*args, **kwargs):
        raise AssertionError('planned before the outputs were checked')

    monkeypatch.setattr(planner, 'plan', no_plan)
    blocker = tmp_path / 'a_file'
    blocker.write_text('x')
    missing = tmp_path / 'missing' / 'x.json'
    _one_error_line(capsys, ['plan', '--json', str(missing)] + FAST, 'does not exist',
                    str(missing.parent))
    assert not missing.parent.exists()                  # no folder the user did not ask for
    _one_error_line(capsys, ['plan', '--json', str(blocker / 'x.json')] + FAST, '--json')
    _one_error_line(capsys, ['plan', '--json', str(tmp_path)] + FAST, 'is a folder')
    _one_error_line(capsys, ['plan', '--json', '/proc/agwo_x.json'] + FAST, 'cannot be written')
    _one_error_line(capsys, ['plan', '--plot', str(blocker)] + FAST, 'not a folder')
    _one_error_line(capsys, ['plan', '--plot', str(tmp_path / 'n' / 'm')] + FAST,
                    'does not exist')
    _one_error_line(capsys, ['plan', '--plot', '/proc/agwo_x'] + FAST, 'cannot be written')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['a_file']


def test_metadata_huge_raster_refused_without_reading(tmp_path, monkeypatch):
    tif = _sparse_tif(tmp_path / 'sparse.tif', 16000)
    vrt = tmp_path / 'huge.vrt'
    src = _small_tif(tmp_path / 'small.tif')
    vrt.write_text(
        '<VRTDataset rasterXSize="1000000" rasterYSize="1000000"><SRS>EPSG:32648</SRS>'
        '<GeoTransform>500000, 1, 0, 9000000, 0, -1</GeoTransform>'
        '<VRTRasterBand dataType="Float32" band="1"><SimpleSource>'
        f'<SourceFilename relativeToVRT="1">{src}</SourceFilename><SourceBand>1</SourceBand>'
        '<SrcRect xOff="0" yOff="0" xSize="40" ySize="40"/>'
        '<DstRect xOff="0" yOff="0" xSize="1000000" ySize="1000000"/></SimpleSource>'
        '</VRTRasterBand></VRTDataset>', encoding='utf-8')

    def no_read(self, *args, **kwargs):
        raise AssertionError('the raster was read')

    monkeypatch.setattr(rasterio.io.DatasetReader, 'read', no_read)
    with pytest.raises(ValueError, match='256,000,000 grid nodes, more than the limit'):
        load_raster(tif)
    with pytest.raises(ValueError, match='1,000,000,000,000 grid nodes'):
        load_raster(vrt)


def test_raster_resolution_and_cells_limits(tmp_path, capsys):
    src = _small_tif(tmp_path / 'small.tif')
    with pytest.raises(ValueError, match='at 0.001 m cells would have'):
        load_raster(src, target_resolution=0.001)
    big = _small_tif(tmp_path / 'bigcells.tif', cell=1e9, side=20)
    _one_error_line(capsys, ['plan', '--dem', big, '--start', '0,0,0', '--goal', '1,1,1'],
                    'extent of at most')
    # inside the limits the raster still loads
    assert load_raster(src).grid.heights.shape == (40, 40)


def test_planner_config_budget():
    for kwargs, word in (({'pop_size': 10 ** 9}, 'pop_size'), ({'max_iter': 10 ** 12}, 'max_iter'),
                         ({'n_waypoints': 10 ** 6}, 'n_waypoints'),
                         ({'pop_size': 5000, 'max_iter': 10_000}, 'sample evaluations'),
                         ({'pop_size': 4000, 'search_samples': 4000}, 'path points'),
                         ({'time_budget_s': 1e6}, 'time_budget_s')):
        with pytest.raises(ValueError, match=word):
            PlannerConfig(**kwargs)
    # a short time budget bounds a long run instead of the work limit
    assert PlannerConfig(max_iter=100_000, time_budget_s=1.0).max_iter == 100_000
    assert limits.plan_work(PlannerConfig(), 7) < limits.MAX_PLAN_WORK / 10


def test_sample_spline_cap():
    knots = np.array([[0.0, 0.0, 0.0], [5e5, 1e3, 1e6], [1e6, 0.0, 0.0]])
    pts = sample_spline(knots, 1.0, max_points=5000)
    assert len(pts) == 5000
    np.testing.assert_allclose(pts[[0, -1]], knots[[0, -1]])
    assert len(sample_spline(knots, 1.0)) <= limits.MAX_PATH_POSES
    short = sample_spline(knots[:, :] * 1e-4, 1.0)     # under the cap: spacing kept
    assert np.linalg.norm(np.diff(short, axis=0), axis=1).max() <= 1.0
    assert limits.pose_spacing(1e6, 0.5) == pytest.approx(1e6 / (limits.MAX_PATH_POSES - 1))
    assert limits.pose_spacing(10.0, 0.5) == 0.5


def test_dilated_cache_bounded_by_bytes_and_entries(monkeypatch):
    monkeypatch.setattr(cost, 'DILATED_CACHE_MAX_BYTES', 3 * 200 * 200 * 8)
    cost._DILATED_CACHE.clear()
    grids = []
    for k in range(12):                         # 12 maps, 2 radii each, all alive
        grid = Grid(np.random.default_rng(k).uniform(0, 10, (200, 200)), 0.0, 0.0, 1.0, 1.0)
        grids.append(grid)
        first = cost.dilated_terrain(grid, 3.0)
        assert cost.dilated_terrain(grid, 3.0) is first         # cached
        cost.dilated_terrain(grid, 7.0)
        assert cost.dilated_cache_bytes() <= 3 * 200 * 200 * 8
        assert len(cost._DILATED_CACHE) <= cost.DILATED_CACHE_MAX_ENTRIES
    np.testing.assert_array_equal(
        cost.dilated_terrain(grids[0], 3.0).heights,
        np.asarray(__import__('scipy.ndimage', fromlist=['x']).maximum_filter(
            grids[0].heights, size=7, mode='nearest')))
    # freed maps leave the cache: it does not keep them alive
    del grids, grid, first
    gc.collect()
    other = Grid(np.zeros((50, 50)), 0.0, 0.0, 1.0, 1.0)
    cost.dilated_terrain(other, 2.0)
    assert len(cost._DILATED_CACHE) == 1


def test_synthetic_limits():
    with pytest.raises(ValueError, match='grid nodes'):
        synthetic_dem((5000, 5000), 1.0, rng=0)
    with pytest.raises(ValueError, match='smoothing'):
        synthetic_dem((3000, 3000), 1.0, rng=0, feature_m=3000.0)


def test_shown_is_bounded():
    huge = [list(range(1000))] * 1000
    assert len(limits.shown(huge)) < 400
    assert len(limits.shown('z' * 10 ** 6)) < 400
    assert len(limits.shown(10 ** 4000)) < 100


def test_plan_to_absurd_altitude_has_capped_path():
    from agwo_planner.env.model import Environment
    from agwo_planner.env.synthetic import flat_dem
    from agwo_planner.planning.planner import plan

    env = Environment.from_dem(flat_dem((201, 201), 10.0))
    config = PlannerConfig(pop_size=8, max_iter=5, seed=1, n_waypoints=2)
    result = plan(env, (100.0, 100.0, 50.0), (1900.0, 1900.0, 1e6), config)
    assert result.success, result.reason
    assert len(result.path) <= limits.MAX_PATH_POSES
    assert result.length_m > 9e5


def test_plan_request_limits():
    from agwo_planner.env.model import Environment
    from agwo_planner.env.synthetic import flat_dem

    env = Environment.from_dem(flat_dem((201, 201), 10.0))
    config = PlannerConfig(pop_size=8, max_iter=5, seed=1, n_waypoints=2)
    limits.check_plan_request(env, (100.0, 100.0, 50.0), (1900.0, 1900.0, 1e6), config)
    with pytest.raises(ValueError, match='verification samples'):
        limits.check_plan_request(env, (100.0, 100.0, 50.0), (1900.0, 1900.0, 9e6), config)
    with pytest.raises(ValueError, match='goal must be 3 finite numbers'):
        limits.check_plan_request(env, (100.0, 100.0, 50.0), (1900.0, 1900.0, 2e7), config)
    # plan() itself refuses it before any work, for every caller (CLI, nodes, library)
    from agwo_planner.planning.planner import plan
    with pytest.raises(ValueError, match='verification samples'):
        plan(env, (100.0, 100.0, 50.0), (1900.0, 1900.0, 9e6), config)
    # a ceiling bounds the altitude band, and so the path
    limits.check_plan_request(env, (100.0, 100.0, 50.0), (1900.0, 1900.0, 9e6),
                              config.replace(ceiling_m=1000.0))
