# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The speed benchmark ``agwo bench speed`` at tiny sizes."""

import json

from agwo_planner.bench.speed import (format_speed_tables, plot_speed, random_cones,
                                      run_speed_benchmark, synthetic_environment)
from agwo_planner.cli.main import main
from agwo_planner.env.scenario import load_scenario, packaged_scenario_path
import numpy as np
import pytest

TINY = {'quick': True, 'dem_sizes': [32, 64], 'pop_sizes': [6], 'waypoints': [2],
        'threats': [0, 3], 'max_iter': 4, 'progress': False}


@pytest.fixture(scope='module')
def speed():
    return run_speed_benchmark(**TINY)


def test_speed_result_has_every_measurement(speed):
    assert speed['settings']['dem_sizes'] == [32, 64] and speed['settings']['max_iter'] == 4
    (budget,) = speed['paper_budget']
    assert budget['scenario'] == 'paper' and (budget['pop_size'], budget['max_iter']) == (30, 500)
    assert 0.0 < budget['min_s'] <= budget['median_s'] <= budget['max_s']
    assert budget['per_iter_us'] * 500 * 1e-6 < budget['median_s']
    assert 0.0 < budget['cost_share'] < 1.0 and budget['success_rate'] == 1.0
    sph, path = speed['optimizer_speedup']['sphere'], speed['optimizer_speedup']['path']
    assert sph['trajectory_rel_diff_after_10_iters'] < 1e-9             # the same algorithm
    assert path['trajectory_rel_diff_after_10_iters'] < 1e-9
    assert sph['speedup'] > 1.0 and path['speedup'] > 1.0
    assert sph['speedup'] == pytest.approx(sph['scalar_loop_s_per_iter']
                                           / sph['vectorized_s_per_iter'])
    cost = speed['cost_speedup']
    assert cost['max_rel_diff_python'] < 1e-9 and cost['max_rel_diff_numpy'] < 1e-9
    assert cost['speedup_vs_python_loop'] > 10.0
    sweeps = speed['sweeps']
    assert [p['value'] for p in sweeps['dem_size']] == [32, 64]
    assert [p['nodes'] for p in sweeps['dem_size']] == [32 * 32, 64 * 64]
    assert [p['value'] for p in sweeps['threats']] == [0, 3]
    for points in sweeps.values():
        for p in points:
            assert p['plan_median_s'] > 0.0 and p['plan_peak_mb'] > 0.0
            assert p['iter_median_us'] > 0.0 and p['nfev'] > 0
    assert speed['max_rss_mb'] > 50.0
    json.dumps(speed)


def test_tables_and_plot(speed, tmp_path):
    text = format_speed_tables(speed)
    for needle in ('Paper-budget plans', 'Vectorized vs scalar', 'Sweep: DEM side',
                   'numba vs Python loop', 'load average'):
        assert needle in text
    (png,) = plot_speed(speed, tmp_path)
    assert png.name == 'speed_sweeps.png' and png.stat().st_size > 10_000


def test_synthetic_environment_and_random_cones():
    paper = load_scenario(packaged_scenario_path('paper'))
    env = synthetic_environment(100, paper.peaks)
    # 202 m cells would flatten the paper's narrowest peak (sigma_x 1000 m) by up to 47 m,
    # more than 1 % of its 3200 m: from_dem halves them.
    assert env.terrain.shape == (199, 199)
    assert env.extent == pytest.approx((0.0, 20000.0, 0.0, 20000.0))
    assert env.terrain.heights.max() > 3000.0 and len(env.cones) == len(paper.peaks)
    cones = random_cones(env, 5, 1)
    assert len(cones) == 5 and cones == random_cones(env, 5, 1)
    assert all(0 <= c.x <= 20000 and 500 <= c.height <= 3000 for c in cones)
    with pytest.raises(ValueError, match='nodes'):
        synthetic_environment(4, ())


def test_cli_prints_tables_and_writes_json(tmp_path, capsys):
    out = tmp_path / 'speed.json'
    rc = main(['bench', 'speed', '--quick', '--dem-sizes', '32', '--pop-sizes', '6',
               '--waypoints', '2', '--threats', '0', '--iters', '3', '--json', str(out),
               '--plot', str(tmp_path), '--no-progress'])
    assert rc == 0
    printed = capsys.readouterr().out
    assert 'Paper-budget plans' in printed and 'Speed-up' in printed
    data = json.loads(out.read_text())
    assert data['benchmark'] == 'speed' and data['settings']['pop_sizes'] == [6]
    assert (tmp_path / 'speed_sweeps.png').is_file()
    assert np.isfinite(data['paper_budget'][0]['median_s'])


@pytest.mark.parametrize('argv, needle', [
    (['--dem-sizes', '4'], 'dem_sizes must be integers >= 8'),
    (['--pop-sizes', 'x'], '--pop-sizes must be comma-separated integers'),
    (['--threats', ','], '--threats selects nothing'),
])
def test_cli_bad_input_exits_2(argv, needle, capsys):
    assert main(['bench', 'speed', '--quick', '--no-progress'] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
