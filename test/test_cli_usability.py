# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The ``agwo`` command as a user meets it: negative coordinates, names, formats, exit codes."""

import json
from pathlib import Path
import socket

from agwo_planner.cli.main import join_negative_values, main
from agwo_planner.cli.mission_cmd import output_format
from agwo_planner.cli.plan_cmd import resolve_scenario
import pytest

SHARED = Path(__file__).resolve().parents[2] / 'shared' / 'data' / 'ChrismasTerrain.tif'

FLAT = """
terrain: {type: flat, size: [2000, 2000], cell: 50, elevation: 0}
origin: [-35.36, 149.16, 584]
start: [100, 100, 60]
goal: [1900, 1900, 60]
limits: {ceiling_m: %s}
optimizer: {max_iter: 20, pop_size: 10, seed: 1}
"""


def test_negative_values_are_joined_to_their_options():
    argv = ['plan', '--start-geo', '-10.5,105.6,300', '--goal-geo', '10,-105.6,300',
            '--origin', '-35.36,-149.16,584', '--h-min', '-5', '--quiet', '--seed', '3']
    assert join_negative_values(argv) == [
        'plan', '--start-geo=-10.5,105.6,300', '--goal-geo', '10,-105.6,300',
        '--origin=-35.36,-149.16,584', '--h-min=-5', '--quiet', '--seed', '3']
    # options stay options, and an explicit '=' is left alone
    assert join_negative_values(['--start-geo=-1,2,3', '-h']) == ['--start-geo=-1,2,3', '-h']
    assert join_negative_values(['--json', '-x.json']) == ['--json', '-x.json']


def test_scenario_names_resolve_to_packaged_files(tmp_path):
    assert resolve_scenario('christmas').name == 'christmas.yaml'
    assert resolve_scenario('christmas.yaml').name == 'christmas.yaml'
    assert resolve_scenario(None).name == 'paper.yaml'
    mine = tmp_path / 'paper.yaml'
    mine.write_text('x')
    assert resolve_scenario(str(mine)) == mine          # a file wins over a packaged name
    with pytest.raises(ValueError, match='packaged: christmas, paper'):
        resolve_scenario('nowhere')


@pytest.mark.skipif(not SHARED.is_file(), reason='needs ../shared/data/ChrismasTerrain.tif')
def test_southern_geo_arguments_plan_on_the_dem_found_without_set_up(tmp_path, monkeypatch):
    monkeypatch.delenv('AGWO_DATA_DIR', raising=False)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / 'p.json'
    rc = main(['plan', '--dem', 'ChrismasTerrain.tif', '--start-geo', '-10.5044,105.6152,230',
               '--goal-geo', '-10.4754,105.6526,350', '--iters', '30', '--seed', '2',
               '--json', str(out), '--quiet'])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc['success'] and doc['environment']['dem'] == str(SHARED.resolve())
    assert doc['start'][2] == 230.0 and doc['goal'][2] == 350.0


def test_start_above_the_ceiling_fails_before_the_search(tmp_path):
    scenario = tmp_path / 's.yaml'
    scenario.write_text(FLAT % 50)
    out = tmp_path / 'p.json'
    assert main(['plan', '--scenario', str(scenario), '--json', str(out), '--quiet']) == 1
    doc = json.loads(out.read_text())
    assert doc['code'] == 'CEILING' and 'start altitude 60.0 m' in doc['reason']
    assert doc['nfev'] == 0 and doc['nit'] == 0
    assert isinstance(doc['cost'], dict)


def test_plan_cost_holds_plain_floats(tmp_path):
    from agwo_planner.env.scenario import load_scenario
    from agwo_planner.planning.planner import plan, PlannerConfig

    scenario_file = tmp_path / 's.yaml'
    scenario_file.write_text(FLAT % 'null')
    scenario = load_scenario(scenario_file)
    result = plan(scenario.environment, scenario.start, scenario.goal,
                  PlannerConfig.from_dict(scenario.planner_options))
    assert result.success
    assert all(type(v) is float for v in result.cost.values()), result.cost
    assert type(result.length_m) is float and type(result.min_clearance_m) is float


def test_mission_format_follows_the_extension():
    assert output_format('m.plan', None) == 'qgc-plan'
    assert output_format('vehicle.JSON', None) == 'qgc-plan'
    assert output_format('m.waypoints', None) == 'wpl'
    assert output_format('m.txt', None) == 'wpl'
    assert output_format('m.xyz', 'wpl') == 'wpl'
    with pytest.raises(Exception, match='--format is needed'):
        output_format('m.xyz', None)


def test_export_guesses_the_format_and_json_is_json(tmp_path, capsys):
    scenario = tmp_path / 's.yaml'
    scenario.write_text(FLAT % 'null')
    plan = tmp_path / 'p.json'
    assert main(['plan', '--scenario', str(scenario), '--json', str(plan), '--quiet']) == 0
    out = tmp_path / 'mission.json'
    assert main(['mission', 'export', '--plan', str(plan), '--out', str(out), '--end',
                 'land', '--origin', '-35.36,149.16,584']) == 0
    doc = json.loads(out.read_text())
    assert doc['fileType'] == 'Plan' and doc['mission']['items']
    assert main(['mission', 'export', '--plan', str(plan), '--out',
                 str(tmp_path / 'm.bin'), '--end', 'land']) == 2
    assert '--format is needed' in capsys.readouterr().err


def test_unreachable_tcp_url_is_bad_input_without_pymavlink_noise(capfd):
    with socket.socket() as probe:                 # a port nobody listens on
        probe.bind(('127.0.0.1', 0))
        port = probe.getsockname()[1]
    rc = main(['mission', 'download', '--url', f'tcp:127.0.0.1:{port}'])
    captured = capfd.readouterr()
    assert rc == 2
    assert 'sleeping' not in captured.out + captured.err
    assert captured.err.count('\n') == 1 and 'cannot open' in captured.err


def test_failed_plan_figures_are_marked_and_warning_free(tmp_path):
    import warnings

    scenario = tmp_path / 's.yaml'
    scenario.write_text(FLAT % 50)
    with warnings.catch_warnings():
        warnings.simplefilter('error')          # e.g. matplotlib's 'No artists with labels'
        assert main(['plan', '--scenario', str(scenario), '--plot', str(tmp_path / 'f'),
                     '--quiet']) == 1
    names = sorted(p.name for p in (tmp_path / 'f').iterdir())
    assert names == ['plan_3d.png', 'plan_profile.png', 'plan_top.png']


def test_plan_figures_include_the_altitude_profile(tmp_path):
    import warnings

    scenario = tmp_path / 's.yaml'
    scenario.write_text(FLAT % 'null')
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert main(['plan', '--scenario', str(scenario), '--plot', str(tmp_path / 'f'),
                     '--quiet']) == 0
    for name in ('plan_3d.png', 'plan_top.png', 'plan_profile.png', 'plan_convergence.png'):
        assert (tmp_path / 'f' / name).stat().st_size > 10_000, name


def test_tell_refuses_positions_it_did_not_ask_for():
    from agwo_planner.optim.registry import make_optimizer
    import numpy as np

    opt = make_optimizer('gwo', [(-1.0, 1.0)] * 3, pop_size=6, max_iter=5, rng=0)
    X = opt.ask()
    with pytest.raises(ValueError, match='returned by the last ask'):
        opt.tell(X + 0.1, np.zeros(len(X)))
    opt.tell(np.array(X), (X ** 2).sum(axis=1))         # an equal copy is the same batch
    assert opt.nfev == 6
