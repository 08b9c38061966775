# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The results generator scripts/make_results.py (tiny budgets) and the published numbers."""

import copy
import importlib.util
import json
from pathlib import Path
import re
import shutil

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
TINY = ['--functions', 'F1,F9,F14', '--function-runs', '2', '--function-iters', '5',
        '--scenarios', 'paper', '--plan-runs', '2', '--plan-iters', '40', '--speed-quick',
        '--suite-maps', 'occ_wall_gap,occ_closed_wall', '--suite-runs', '1',
        '--workers', '2', '--no-progress']


def _script():
    spec = importlib.util.spec_from_file_location('make_results',
                                                  ROOT / 'scripts' / 'make_results.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope='module')
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp('results')
    module = _script()
    assert module.main(['--out', str(out)] + TINY) == 0
    return module, out


def test_report_has_every_section_and_its_figures(generated):
    _, out = generated
    text = (out / 'RESULTS.md').read_text()
    for needle in ('## What the numbers show', '### Table 2: unimodal functions',
                   '### Table 3: multimodal functions', '## Centre bias: shifted functions',
                   '### Table 5, scenario `paper`', 'Every reported path passed verification: '
                   'yes', '### Published Table 5', '#### Paper-budget plans',
                   '#### Vectorized against scalar', 'load averages', 'CMA-ES', 'DE',
                   'AGWO_3 corrected vs paper preset', 'Paper-budget plan time',
                   '## Map suite: old vs new default planner', '### Targets',
                   '`occ_closed_wall`', 'route-seeded'):
        assert needle in text, needle
    assert '5.3545 (4.3607)' in text                 # published GWO F14, next to ours
    assert '| **F9** | published | 2.7839 (5.6442)' in text
    links = re.findall(r'!\[[^\]]*\]\(([^)]+)\)', text)
    assert len(links) >= 10
    for link in links:
        assert (out / link).is_file(), link
    for name in ('functions_paper', 'functions_corrected', 'functions_shifted_paper',
                 'functions_shifted_corrected', 'plan', 'speed', 'a_schedule', 'meta', 'suite'):
        json.loads((out / 'data' / f'{name}.json').read_text())


def test_reuse_regenerates_the_same_report(generated):
    module, out = generated
    before = (out / 'RESULTS.md').read_text()
    (out / 'figures' / 'plan_paper_top.png').unlink()
    assert module.main(['--out', str(out), '--reuse']) == 0
    assert (out / 'RESULTS.md').read_text() == before
    assert (out / 'figures' / 'plan_paper_top.png').is_file()


def test_suite_only_reruns_the_suite_and_keeps_the_rest(generated, tmp_path):
    module, out = generated
    copy_dir = tmp_path / 'results'
    shutil.copytree(out, copy_dir)
    before = json.loads((copy_dir / 'data' / 'functions_paper.json').read_text())
    assert module.main(['--out', str(copy_dir), '--suite-only', '--suite-maps', 'occ_open',
                        '--suite-runs', '1', '--plan-iters', '20', '--workers', '2',
                        '--no-progress']) == 0
    text = (copy_dir / 'RESULTS.md').read_text()
    assert 'Updated ' in text and '`--suite-only`' in text and '`occ_open`' in text
    assert '`occ_closed_wall`' not in text
    after = json.loads((copy_dir / 'data' / 'functions_paper.json').read_text())
    assert after == before
    plan = json.loads((copy_dir / 'data' / 'plan.json').read_text())
    keys = [r['key'] for r in plan['records'] if r['scenario'] == 'paper']
    assert keys.count(module.NEW_DEFAULT.key) == 1 and 'agwo3/corrected' in keys


def test_findings_follow_the_numbers(generated):
    module, out = generated
    docs = module.load_benchmarks(out / 'data')
    _, agreement = module.function_tables(docs, yaml.safe_load(module.PUBLISHED.read_text()))
    worse = copy.deepcopy(docs)
    for rec in worse['plan']['records']:
        if rec['key'] == 'agwo3/paper':                    # make the paper preset win
            rec.update(successes=2, success_rate=1.0, mean=1.0, std=0.0, verdict='better')
        if rec['key'] == 'agwo3/corrected':
            rec.update(successes=0, success_rate=0.0, mean=None, std=None)
    bullets, facts = module.findings(worse, agreement)
    text = ' '.join(bullets)
    assert 'the corrected preset is WORSE on this scenario' in text
    assert 'corrected AGWO_3 is worse than the paper preset on `paper`' in module.conclusion(
        facts)
    bullets, facts = module.findings(docs, agreement)
    assert 'the corrected preset is not worse on this scenario' in ' '.join(bullets)


def test_missing_json_with_reuse_is_an_error(tmp_path, capsys):
    assert _script().main(['--out', str(tmp_path), '--reuse']) == 2
    assert 'run without --reuse first' in capsys.readouterr().err


def test_published_tables_are_transcribed():
    data = yaml.safe_load((ROOT / 'docs' / 'data' / 'published_tables.yaml').read_text())
    assert data['columns'] == ['gwo', 'gwo1', 'ngwo', 'lfgwo', 'igwo', 'agwo1', 'agwo2', 'agwo3']
    for key, functions in (('table3', ['F8', 'F9', 'F10', 'F11']),
                           ('table4', ['F14', 'F15', 'F16', 'F17', 'F18', 'F19'])):
        assert data[key]['functions'] == functions
        for stat in ('mean', 'std'):
            assert sorted(data[key][stat]) == sorted(functions)
            assert all(len(row) == 8 for row in data[key][stat].values())
    assert data['table2']['available'] is False
    t3, t4 = data['table3']['mean'], data['table4']['mean']
    assert t3['F8'][0] == -5735.9030 and t3['F8'][7] == -2267.3783   # algorithms.md section 5
    assert t3['F9'][6:] == [None, None] and t3['F10'][3] is None
    assert t4['F14'][6:] == [11.3396, 12.0530] and t4['F18'][7] == 30.3190
    assert t4['F17'][5] == 0.3975 < 0.397887                         # flagged: below f*
    assert data['marks']['table4']['F17'] == {'agwo1': 'below the global minimum'}
    assert all(v < 0 for v in t4['F16'] + t4['F19'])                 # restored signs
    t5 = data['table5']
    assert t5['algorithms'] == ['agwo3', 'mfo', 'pso', 'gwo', 'eo']
    assert t5['fitness'][0] == [21.5892, 31.0497, 21.6947, 27.2407, 34.1866]
    assert all(row[2] is None for row in t5['runtime_s'])            # PSO digits lost


def test_make_results_target_does_its_own_setup():
    makefile = (ROOT / 'Makefile').read_text()
    target = re.search(r'^results: (.*)$', makefile, re.M)
    assert target and '$(STAMP)' in target.group(1)
    assert 'scripts/make_results.py' in makefile
