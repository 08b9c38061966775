# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Generate docs/RESULTS.md, its figures and its benchmark JSON (``make results``).

Runs ``agwo bench functions`` (Tables 2-4 with both presets, and the shifted functions),
``agwo bench plan`` (Table 5 on the paper scenario and the Christmas Island DEM) and
``agwo bench speed`` through their Python runners, writes every result as JSON under
``<out>/data/``, draws the figures into ``<out>/figures/`` and writes ``<out>/RESULTS.md``
from the JSON and the published numbers of ``docs/data/published_tables.yaml``.
``--reuse`` skips the benchmarks and rebuilds the report and figures from the JSON.

Usage: ``python scripts/make_results.py [--out docs] [--function-runs 20] [--plan-runs 20]``
(``--help`` lists every option).  The Christmas scenario needs ``AGWO_DATA_DIR``.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import datetime
import json
import math
import os
from pathlib import Path
import shutil
import sys
import time

from agwo_planner.bench.common import json_safe, machine_info
from agwo_planner.bench.functions import format_value, plot_convergence, run_function_benchmark
from agwo_planner.bench.maps import load_best_known
from agwo_planner.bench.planning import (cached_scenario, DEFAULT_ALGORITHMS, NEW_DEFAULT,
                                         OLD_DEFAULT, plot_plan_figures, plot_suite_maps,
                                         rank_sum_test, refresh_best_known,
                                         resolve_scenario, run_map_suite,
                                         run_plan_benchmark, suite_rows, table_rows,
                                         TARGET_BEST_KNOWN_RATIO, TARGET_TIME_RATIO, verdict)
from agwo_planner.bench.speed import plot_speed, run_speed_benchmark, speed_rows
from agwo_planner.optim.benchmarks import get_function, parse_function_names
from agwo_planner.optim.registry import make_optimizer, REGISTRY
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
PUBLISHED = ROOT / 'docs' / 'data' / 'published_tables.yaml'
TABLES = (('table2', 'Table 2: unimodal functions'),
          ('table3', 'Table 3: multimodal functions'),
          ('table4', 'Table 4: fixed-dimension multimodal functions'))
PAPER_COLUMNS = ('gwo', 'gwo1', 'ngwo', 'lfgwo', 'igwo', 'agwo1', 'agwo2', 'agwo3')
GWO_FAMILY = ('gwo', 'gwo1', 'ngwo', 'agwo1', 'agwo2', 'agwo3')
EXTRA_CORRECTED = ('lfgwo', 'igwo', 'pso', 'mfo', 'eo')
SHIFT_COLUMNS = (('gwo', 'corrected'), ('agwo1', 'corrected'), ('agwo2', 'paper'),
                 ('agwo2', 'corrected'), ('agwo3', 'paper'), ('agwo3', 'corrected'),
                 ('pso', 'corrected'), ('mfo', 'corrected'), ('eo', 'corrected'))
CONVERGENCE_FUNCTIONS = ('F1', 'F9', 'F10', 'F14', 'F17', 'F19')
A_FUNCTIONS = ('F1', 'F9', 'F17', 'F19')
DEFAULT_FUNCTIONS = 'F1-F11,F14-F19'
#: AGWO's two ingredients one at a time (eq. 21 schedule; adaptive weights), for Table 5.
ABLATION = 'agwo1,agwo2'
#: Table 5's algorithms plus the new default planner (route-seeded, issue 10).
PLAN_ALGORITHMS = DEFAULT_ALGORITHMS + (f'{NEW_DEFAULT.algorithm}+{NEW_DEFAULT.seeding}',)


# ---------------------------------------------------------------------------------------
# Running the benchmarks
# ---------------------------------------------------------------------------------------
def parse_args(argv=None):
    """Return the parsed command line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--out', default=str(ROOT / 'docs'),
                        help='output folder for RESULTS.md, figures/ and data/ (default docs)')
    parser.add_argument('--functions', default=DEFAULT_FUNCTIONS,
                        help='functions of Tables 2-4 (default %(default)s)')
    parser.add_argument('--function-runs', type=int, default=20)
    parser.add_argument('--function-iters', type=int, default=500)
    parser.add_argument('--scenarios', default='paper,christmas')
    parser.add_argument('--plan-runs', type=int, default=20)
    parser.add_argument('--plan-iters', type=int, default=500)
    parser.add_argument('--suite-runs', type=int, default=3,
                        help='runs per map and entry of the map suite (default %(default)s)')
    parser.add_argument('--suite-maps', default='maps',
                        help="maps of the suite: 'maps' (all generated) or names")
    parser.add_argument('--no-suite', action='store_true', help='skip the map suite')
    parser.add_argument('--suite-only', action='store_true',
                        help='keep <out>/data of the other sections; run the map suite and '
                             'the new default on the Table 5 scenarios, then the report')
    parser.add_argument('--speed-quick', action='store_true',
                        help='the quick speed benchmark (smoke tests)')
    parser.add_argument('--workers', type=int, default=None)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--reuse', action='store_true',
                        help='do not run the benchmarks; rebuild the report from <out>/data')
    parser.add_argument('--no-progress', action='store_true')
    return parser.parse_args(argv)


def _rounded(values, digits=6):
    """Return ``values`` rounded to ``digits`` significant digits (curves only, for size)."""
    return [None if v is None or not math.isfinite(v) else float(f'{v:.{digits}g}')
            for v in values]


def _function_curves(result, functions):
    keep = set(functions)
    return {f'{alg}|{fn}': _rounded(np.nanmean(arr, axis=0).tolist())
            for (alg, fn), arr in result.curves.items() if fn in keep}


def _round_plan_curves(doc):
    for rec in doc['records']:
        for key in ('curve_mean', 'curve_median'):
            rec[key] = _rounded(rec[key])
    return doc


def a_schedule(functions, seed=0, max_iter=500):
    """
    Return the convergence factor ``a`` of one AGWO_3 run per function and preset.

    Parameters
    ----------
    functions : sequence of str
        Function names.
    seed : int
        Seed of the runs.
    max_iter : int
        Iterations.

    Returns
    -------
    dict
        ``{preset: {function: {'last': a(T), 'min': min a}}}``.

    """
    from agwo_planner.optim.base import run

    out = {}
    for preset in ('corrected', 'paper'):
        out[preset] = {}
        for name in functions:
            fn = get_function(name)
            opt = make_optimizer('agwo3', fn.bounds, pop_size=30, max_iter=max_iter, rng=seed,
                                 preset=preset)
            run(opt, fn.objective(np.random.SeedSequence(seed)))
            a = np.asarray(opt.a_history, dtype=float)
            out[preset][name] = {'last': float(a[-1]), 'min': float(np.nanmin(a))}
    return out


def run_benchmarks(args, data_dir):
    """
    Run every benchmark and write its JSON into ``data_dir``.

    Parameters
    ----------
    args : argparse.Namespace
        Options of the command line.
    data_dir : pathlib.Path
        Output folder of the JSON files.

    Returns
    -------
    dict
        The JSON documents by name (``functions_paper`` ... ``plan``, ``speed``, ``meta``).

    """
    names = parse_function_names(args.functions)
    progress = not args.no_progress
    workers = args.workers or os.cpu_count() or 1
    meta = {'started': datetime.datetime.now().astimezone().isoformat(timespec='seconds'),
            'machine': machine_info(), 'sections': {}, 'argv': sys.argv[1:]}
    docs = {}
    common = {'runs': args.function_runs, 'max_iter': args.function_iters, 'seed': args.seed,
              'progress': progress}
    jobs = (('functions_paper', GWO_FAMILY, 'paper', False),
            ('functions_corrected', GWO_FAMILY + EXTRA_CORRECTED, 'corrected', False),
            ('functions_shifted_paper', ('agwo2', 'agwo3'), 'paper', True),
            ('functions_shifted_corrected',
             tuple(a for a, p in SHIFT_COLUMNS if p == 'corrected'), 'corrected', True))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for key, algorithms, preset, shifted in jobs:
            t0, load0 = time.perf_counter(), machine_info()['loadavg_1_5_15']
            res = run_function_benchmark(list(algorithms), names, preset=preset,
                                         shifted=shifted, executor=pool, **common)
            doc = res.to_dict()
            doc['curves_mean'] = _function_curves(res, CONVERGENCE_FUNCTIONS)
            docs[key] = doc
            meta['sections'][key] = {'runtime_s': time.perf_counter() - t0,
                                     'load_start': load0,
                                     'load_end': machine_info()['loadavg_1_5_15']}
        t0 = time.perf_counter()
        plan = run_plan_benchmark(args.scenarios, PLAN_ALGORITHMS, runs=args.plan_runs,
                                  preset='both',
                                  max_iter=args.plan_iters, seed=args.seed, executor=pool,
                                  progress=progress)
        docs['plan'] = _round_plan_curves(plan.to_dict())
        meta['sections']['plan'] = {'runtime_s': time.perf_counter() - t0,
                                    'load_start': plan.machine['start']['loadavg_1_5_15'],
                                    'load_end': plan.machine['end_loadavg_1_5_15']}
        t0 = time.perf_counter()
        ablation = run_plan_benchmark(args.scenarios, ABLATION, runs=args.plan_runs,
                                      preset='corrected', max_iter=args.plan_iters,
                                      seed=args.seed, executor=pool, progress=progress)
        docs['plan_ablation'] = _round_plan_curves(ablation.to_dict())
        meta['sections']['plan_ablation'] = {
            'runtime_s': time.perf_counter() - t0,
            'load_start': ablation.machine['start']['loadavg_1_5_15'],
            'load_end': ablation.machine['end_loadavg_1_5_15']}
        if not args.no_suite:
            _run_suite(args, pool, docs, meta)
    t0 = time.perf_counter()
    docs['speed'] = run_speed_benchmark(quick=args.speed_quick, progress=progress)
    meta['sections']['speed'] = {'runtime_s': time.perf_counter() - t0,
                                 'load_start': docs['speed']['machine']['start'][
                                     'loadavg_1_5_15'],
                                 'load_end': docs['speed']['machine']['end_loadavg_1_5_15']}
    docs['a_schedule'] = a_schedule([f for f in A_FUNCTIONS if f in names] or names[:1],
                                    seed=args.seed, max_iter=args.function_iters)
    meta['benchmarks_runtime_s'] = sum(s['runtime_s'] for s in meta['sections'].values())
    meta['finished'] = datetime.datetime.now().astimezone().isoformat(timespec='seconds')
    docs['meta'] = meta
    data_dir.mkdir(parents=True, exist_ok=True)
    # a --suite-only update's separate old/new run is superseded by this Table 5 run
    (data_dir / 'plan_defaults.json').unlink(missing_ok=True)
    for key, doc in docs.items():
        with open(data_dir / f'{key}.json', 'w', encoding='utf-8') as fh:
            json.dump(json_safe(doc), fh, separators=(',', ':'))
            fh.write('\n')
    return json.loads(json.dumps(json_safe(docs)))


def _run_suite(args, pool, docs, meta):
    """Run the map suite into ``docs['suite']`` and time it in ``meta``."""
    t0 = time.perf_counter()
    res = run_map_suite(args.suite_maps, runs=args.suite_runs, max_iter=args.plan_iters,
                        seed=args.seed, executor=pool, progress=not args.no_progress)
    doc = res.to_dict()
    for run in doc['runs']:
        run.pop('knots', None)
    docs['suite'] = doc
    meta['sections']['suite'] = {'runtime_s': time.perf_counter() - t0,
                                 'load_start': res.machine['start']['loadavg_1_5_15'],
                                 'load_end': res.machine['end_loadavg_1_5_15']}


def update_suite(args, data_dir):
    """
    Run only the map suite and the new default's Table 5 runs; keep the other sections.

    The new default's records replace any earlier ones in ``plan.json``; they are
    comparable with the kept records because a run's seeds depend only on the base seed,
    the scenario and the run index.  ``meta`` records which sections were updated when.

    Parameters
    ----------
    args : argparse.Namespace
        Options of the command line.
    data_dir : pathlib.Path
        Folder of the JSON files (all of :func:`load_benchmarks` must exist).

    Returns
    -------
    dict
        The JSON documents.

    """
    docs = load_benchmarks(data_dir)
    plan = docs['plan']
    s = plan['settings']
    progress = not args.no_progress
    workers = args.workers or os.cpu_count() or 1
    meta = docs['meta']
    meta.setdefault('updates', [])
    with ProcessPoolExecutor(max_workers=workers) as pool:
        t0 = time.perf_counter()
        # old and new default together, so that their plan times share one machine load
        new = run_plan_benchmark(s['scenarios'], ['agwo3', PLAN_ALGORITHMS[-1]],
                                 runs=s['runs'], preset='corrected', pop_size=s['pop_size'],
                                 max_iter=s['max_iter'], seed=s['seed'], executor=pool,
                                 progress=progress)
        doc = _round_plan_curves(new.to_dict())
        docs['plan_defaults'] = doc
        plan['records'] = [r for r in plan['records'] if r['key'] != NEW_DEFAULT.key]
        plan['records'] += [r for r in doc['records'] if r['key'] == NEW_DEFAULT.key]
        plan['runs'] = [r for r in plan['runs'] if r.get('seeding', 'none') == 'none']
        plan['runs'] += [r for r in doc['runs'] if r.get('seeding', 'none') != 'none']
        s['entries'] = [e for e in s['entries'] if e != NEW_DEFAULT.key] + [NEW_DEFAULT.key]
        meta['sections']['plan_new_default'] = {
            'runtime_s': time.perf_counter() - t0,
            'load_start': new.machine['start']['loadavg_1_5_15'],
            'load_end': new.machine['end_loadavg_1_5_15']}
        _run_suite(args, pool, docs, meta)
    meta['updates'].append({
        'at': datetime.datetime.now().astimezone().isoformat(timespec='seconds'),
        'sections': ['plan_new_default', 'suite'], 'argv': sys.argv[1:]})
    meta['benchmarks_runtime_s'] = sum(v['runtime_s'] for v in meta['sections'].values())
    for key in ('plan', 'plan_defaults', 'suite', 'meta'):
        with open(data_dir / f'{key}.json', 'w', encoding='utf-8') as fh:
            json.dump(json_safe(docs[key]), fh, separators=(',', ':'))
            fh.write('\n')
    return json.loads(json.dumps(json_safe(docs)))


def load_benchmarks(data_dir):
    """Return the JSON documents written by :func:`run_benchmarks`."""
    keys = ('functions_paper', 'functions_corrected', 'functions_shifted_paper',
            'functions_shifted_corrected', 'plan', 'plan_ablation', 'speed', 'a_schedule',
            'meta')
    docs = {}
    for key in keys:
        path = data_dir / f'{key}.json'
        if not path.is_file():
            raise ValueError(f'--reuse: {path} is missing; run without --reuse first')
        docs[key] = json.loads(path.read_text(encoding='utf-8'))
    for key in ('suite', 'plan_defaults'):                # optional (older data lack them)
        if (data_dir / f'{key}.json').is_file():
            docs[key] = json.loads((data_dir / f'{key}.json').read_text(encoding='utf-8'))
    return docs


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------
def draw_figures(docs, fig_dir):
    """
    Draw every figure of the report into ``fig_dir`` (emptied first).

    Parameters
    ----------
    docs : dict
        The JSON documents.
    fig_dir : pathlib.Path
        Figure folder.

    Returns
    -------
    dict
        Figure group -> list of paths relative to the report folder.

    """
    if fig_dir.exists():
        shutil.rmtree(fig_dir)
    fig_dir.mkdir(parents=True)
    figures = {}
    for preset in ('paper', 'corrected'):
        curves = {}
        for key, arr in docs[f'functions_{preset}']['curves_mean'].items():
            alg, fn = key.split('|')
            if alg in PAPER_COLUMNS:
                curves[(alg, fn)] = np.asarray([arr], dtype=float)
        if preset == 'paper':                      # lfgwo and igwo have no preset
            for key, arr in docs['functions_corrected']['curves_mean'].items():
                alg, fn = key.split('|')
                if alg in ('lfgwo', 'igwo'):
                    curves[(alg, fn)] = np.asarray([arr], dtype=float)
        paths = plot_convergence(curves, fig_dir / f'functions_{preset}',
                                 title_suffix=f', {preset} preset')
        figures[f'functions_{preset}'] = [p.relative_to(fig_dir.parent) for p in paths]
    paths = plot_plan_figures(docs['plan'], fig_dir, prefix='plan')
    figures['plan'] = [p.relative_to(fig_dir.parent) for p in paths]
    figures['speed'] = [p.relative_to(fig_dir.parent) for p in plot_speed(docs['speed'],
                                                                          fig_dir)]
    if 'suite' in docs:
        path = plot_suite_maps(docs['suite'], fig_dir / 'suite_maps.png')
        figures['suite'] = [path.relative_to(fig_dir.parent)]
    return figures


# ---------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------
def _title(alg):
    return REGISTRY[alg].title if alg in REGISTRY else alg


def _records(doc):
    return {(r['algorithm'], r['function']): r for r in doc['records']}


def _cell(mean, std, mark=''):
    if mean is None:
        return '-'
    text = format_value(mean)
    if std is not None:
        text += f' ({format_value(std)})'
    return text + mark


def _md_table(header, rows):
    lines = ['| ' + ' | '.join(header) + ' |',
             '|' + '|'.join('---' if k == 0 else '---:' for k in range(len(header))) + '|']
    lines += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def _rounding(value):
    """Return half a unit of the last digit the paper prints (4 decimals or 4-digit mantissa)."""
    if value == 0 or abs(value) >= 1e-2:
        return 5e-5
    return 5e-5 * 10.0 ** math.floor(math.log10(abs(value)))


def _z(ours, published, runs):
    """Return |ours - published| beyond the print rounding, in combined standard errors."""
    if ours is None or published is None or published.get('mean') is None:
        return None
    se = math.sqrt((ours['std'] ** 2 + (published.get('std') or 0.0) ** 2) / runs)
    diff = max(0.0, abs(ours['mean'] - published['mean']) - _rounding(published['mean']))
    if se == 0.0:
        return 0.0 if diff == 0.0 else math.inf
    return diff / se


def function_tables(docs, published):
    """
    Return the markdown of Tables 2-4 and the agreement statistics with the paper.

    Parameters
    ----------
    docs : dict
        The JSON documents.
    published : dict
        The published tables.

    Returns
    -------
    tuple
        ``(markdown, agreement)`` with ``agreement = {'within': k, 'cells': n, 'far': [...]}``
        for the paper preset against the published means (3 combined standard errors).

    """
    paper, corr = _records(docs['functions_paper']), _records(docs['functions_corrected'])
    runs = docs['functions_paper']['settings']['runs']
    selected = docs['functions_paper']['settings']['functions']
    cols = published['columns']
    blocks, within, cells, far = [], 0, 0, []
    for key, title in TABLES:
        table = published[key]
        names = [f for f in table['functions'] if f in selected]
        if not names:
            continue
        marks = published.get('marks', {}).get(key, {})
        rows = []
        for fn in names:
            pub_row = []
            for k, alg in enumerate(cols):
                mean = table.get('mean', {}).get(fn, [None] * 8)[k] if table.get(
                    'available', True) else None
                std = table.get('std', {}).get(fn, [None] * 8)[k] if table.get(
                    'available', True) else None
                mark = ' †' if alg in marks.get(fn, {}) else ''
                pub_row.append(_cell(mean, std, mark))
                ours = (paper if alg in GWO_FAMILY else corr).get((alg, fn))
                z = _z(ours, {'mean': mean, 'std': std}, runs)
                if z is not None and not marks.get(fn, {}).get(alg):
                    cells += 1
                    if z <= 3.0:
                        within += 1
                    else:
                        far.append((fn, alg, z))
            rows.append([f'**{fn}**', 'published'] + pub_row)
            for label, src in (('paper preset', paper), ('corrected', corr)):
                row = []
                for alg in cols:
                    rec = (src if alg in GWO_FAMILY else corr).get((alg, fn))
                    row.append('-' if rec is None else _cell(rec['mean'], rec['std']))
                rows.append(['', label] + row)
        header = ['F', 'source'] + [_title(a) for a in cols]
        text = f'### {title}\n\n'
        if not table.get('available', True):
            text += f"Published values: none ({table['note']})\n\n"
        blocks.append(text + _md_table(header, rows))
    note = ('Cells are mean (std) over the runs of the final best value.  LFGWO and IGWO have '
            'no paper preset: both of their rows show the same runs.  † marks a published cell '
            'restored from the garbled extraction or impossible as printed (see '
            '`docs/data/published_tables.yaml`).')
    return '\n\n'.join(blocks) + '\n\n' + note, {'within': within, 'cells': cells, 'far': far}


def shifted_table(docs):
    """Return the markdown of the centre-bias table (error f - f* plain and shifted)."""
    plain = {'paper': _records(docs['functions_paper']),
             'corrected': _records(docs['functions_corrected'])}
    shifted = {'paper': _records(docs['functions_shifted_paper']),
               'corrected': _records(docs['functions_shifted_corrected'])}
    names = docs['functions_shifted_corrected']['settings']['functions']
    rows = []
    for fn in names:
        row = [f'**{fn}**']
        for alg, preset in SHIFT_COLUMNS:
            a, b = plain[preset].get((alg, fn)), shifted[preset].get((alg, fn))
            if a is None or b is None:
                row.append('-')
                continue
            row.append(f"{format_value(a['mean'] - a['f_star'])} → "
                       f"{format_value(b['mean'] - b['f_star'])}")
        rows.append(row)
    header = ['F'] + [f'{_title(a)} ({p})' if REGISTRY[a].has_presets else _title(a)
                      for a, p in SHIFT_COLUMNS]
    return _md_table(header, rows)


def _pct(x):
    return f'{100 * x:.0f} %'


def plan_tables(docs, published):
    """Return the markdown of Table 5 (both scenarios) and of the published Table 5."""
    data = docs['plan']
    s = data['settings']
    blocks = []
    for name in s['scenarios']:
        header, rows = table_rows(data['records'], name)
        recs = [r for r in data['records'] if r['scenario'] == name]
        fails = [f"{r['label']}: " + ', '.join(f'{k} x{v}' for k, v in r['failures'].items())
                 for r in recs if r['failures']]
        text = f'### Table 5, scenario `{name}`\n\n' + _md_table(header, rows)
        if fails:
            text += '\n\nFailed runs (no verified path; no fitness): ' + '; '.join(fails) + '.'
        five = [r for r in recs if r['algorithm'] in ('agwo3', 'mfo', 'pso', 'gwo', 'eo')
                and r['preset'] in ('corrected', '-') and r.get('seeding', 'none') == 'none']
        n = min(5, s['runs'])
        per_run = []
        for k in range(n):
            row = [str(k + 1)]
            row += [f"{r['runtimes'][k]:.3f}" for r in five]
            row += ['failed' if r['values'][k] is None else f"{r['values'][k]:.4f}" for r in five]
            per_run.append(row)
        head = (['Run'] + [f"{r['label']} time (s)" for r in five]
                + [f"{r['label']} fitness" for r in five])
        text += (f"\n\nFirst {n} runs in the layout of the paper's Table 5 (corrected presets):"
                 '\n\n' + _md_table(head, per_run))
        blocks.append(text)
    t5 = published['table5']
    algs = t5['algorithms']
    rows = []
    for k, (times, fits) in enumerate(zip(t5['runtime_s'], t5['fitness'])):
        rows.append([str(k + 1)] + ['?' if v is None else f'{v:.4f}' for v in times]
                    + [f'{v:.4f}' for v in fits])
    means = [float(np.mean([f[i] for f in t5['fitness']])) for i in range(len(algs))]
    rows.append(['mean', '', '', '', '', ''] + [f'{m:.4f}' for m in means])
    head = (['Experiment'] + [f'{_title(a)} time (s)' for a in algs]
            + [f'{_title(a)} fitness' for a in algs])
    blocks.append("### Published Table 5 (the paper's own map; not comparable in absolute "
                  'terms)\n\n' + _md_table(head, rows)
                  + '\n\n`?`: leading digit lost in the extracted text (probably 1.x s: the '
                  'paper calls PSO\'s running time "too long").')
    return '\n\n'.join(blocks)


ABLATION_ROWS = (('gwo', 'plan', 'linear 2 -> 0 (eq. 14)', 'equal (eq. 17)'),
                 ('agwo1', 'plan_ablation', 'eq. 21, a > 1.155', 'equal (eq. 17)'),
                 ('agwo2', 'plan_ablation', 'linear 2 -> 0 (eq. 14)', 'adaptive (eqs. 27-30)'),
                 ('agwo3', 'plan', 'eq. 21, a > 1.155', 'adaptive (eqs. 27-30)'))


def ablation(docs):
    """
    Return, per scenario, GWO, AGWO_1, AGWO_2 and AGWO_3 (corrected) tested against GWO.

    Parameters
    ----------
    docs : dict
        The JSON documents (``plan`` and ``plan_ablation``).

    Returns
    -------
    dict
        ``{scenario: [row dict with alg, schedule, weights, record, test, verdict]}``; the
        runs share their seeds and initial populations, so the rows are comparable.

    """
    out = {}
    if 'plan_ablation' not in docs:
        return out
    for name in docs['plan']['settings']['scenarios']:
        recs = {}
        for alg, key, _, _ in ABLATION_ROWS:
            for rec in docs[key]['records']:
                if rec['scenario'] == name and rec['algorithm'] == alg and \
                        rec['preset'] == 'corrected' and rec.get('seeding', 'none') == 'none':
                    recs[alg] = rec
        if len(recs) < len(ABLATION_ROWS):
            continue
        rows = []
        for alg, _, schedule, weights in ABLATION_ROWS:
            rec = recs[alg]
            test = None if alg == 'gwo' else rank_sum_test(rec['values'], recs['gwo']['values'])
            rows.append({'alg': alg, 'schedule': schedule, 'weights': weights, 'record': rec,
                         'test': test, 'verdict': 'baseline' if test is None else verdict(test)})
        out[name] = rows
    return out


def ablation_table(docs):
    """Return the markdown of the ablation of AGWO's two ingredients on the paths."""
    blocks = []
    for name, rows in ablation(docs).items():
        body = []
        for row in rows:
            rec, test = row['record'], row['test'] or {}
            body.append([_title(row['alg']), row['schedule'], row['weights'],
                         f"{rec['successes']}/{rec['runs']}", _plain(rec['mean']),
                         _plain(rec['std']), _plain(rec['median']),
                         '-' if test.get('p') is None else f"{test['p']:.2g}", row['verdict']])
        header = ['Algorithm (corrected)', 'Convergence factor a', 'Leader weights', 'Success',
                  'Mean', 'Std', 'Median', 'p vs GWO', 'Verdict vs GWO']
        blocks.append(f'#### Scenario `{name}`\n\n' + _md_table(header, body))
    return '\n\n'.join(blocks)


def _plain(value):
    return '-' if value is None else f'{value:.4f}'


def speed_tables(docs):
    """Return the markdown of the speed tables."""
    titles = {'paper_budget': 'Paper-budget plans (AGWO_3 corrected, 30 x 500, search + '
                              'dense verification), one plan at a time',
              'speedups': 'Vectorized against scalar', 'pop_size': 'Population size',
              'n_waypoints': 'Number of waypoints', 'threats': 'Number of threat cones',
              'dem_size': 'DEM size (synthetic, 20 x 20 km, nodes per side)'}
    blocks = []
    s = docs['speed']['settings']
    for name, (header, rows) in speed_rows(docs['speed']).items():
        extra = '' if name in ('paper_budget', 'speedups') else (
            f" ({s['max_iter']} iterations, median of {s['repeat']} plans)")
        blocks.append(f'#### {titles.get(name, name)}{extra}\n\n' + _md_table(header, rows))
    return '\n\n'.join(blocks)


def _rec(docs, key, alg, fn):
    return _records(docs[key]).get((alg, fn))


def _err(rec):
    return None if rec is None else rec['mean'] - rec['f_star']


def _p_text(rec):
    test = rec.get('test') or {}
    return '-' if test.get('p') is None else f"{test['p']:.2g}"


def _fmt_mean(rec):
    if rec is None or rec['mean'] is None:
        return 'no verified path'
    return f"mean {rec['mean']:.4f} (std {rec['std']:.4f})"


def findings(docs, agreement):
    """
    Return the plain-language findings, each computed from the JSON.

    Every claim is conditional on the numbers: where the data do not support the
    expected statement, the opposite is written.

    Parameters
    ----------
    docs : dict
        The JSON documents.
    agreement : dict
        Output of :func:`function_tables`.

    Returns
    -------
    tuple
        ``(bullets, summary)``: markdown bullet texts and a dict of the facts the closing
        paragraph uses.

    """
    out, facts = [], {}
    fv = format_value
    names = docs['functions_paper']['settings']['functions']
    # 1. the /3 pull on origin-optimum functions
    origin = [f for f in ('F1', 'F2', 'F3', 'F4', 'F9', 'F10', 'F11') if f in names]
    parts, n_far_below, n_lost = [], 0, 0
    for fn in origin:
        p = _rec(docs, 'functions_paper', 'agwo3', fn)
        g = _rec(docs, 'functions_paper', 'gwo', fn)
        ps = _rec(docs, 'functions_shifted_paper', 'agwo3', fn)
        cs = _rec(docs, 'functions_shifted_corrected', 'agwo3', fn)
        if None in (p, g, ps, cs):
            continue
        far_below = _err(p) <= 0.1 * _err(g)
        lost = _err(ps) >= 10.0 * max(_err(p), 1e-12) and _err(ps) >= 0.5 * _err(cs)
        n_far_below += far_below
        n_lost += far_below and lost
        parts.append(f'{fn} {fv(_err(p))} (GWO {fv(_err(g))}), shifted {fv(_err(ps))} '
                     f'(corrected AGWO_3 shifted {fv(_err(cs))})')
    if parts:
        facts['origin_artefact'] = n_far_below > 0 and n_lost >= 0.5 * n_far_below
        head = ("**AGWO_2/AGWO_3's brilliance on the origin-optimum functions is the `/3` "
                'pull, not search ability.**' if facts['origin_artefact'] else
                '**The origin-optimum rows do not show the expected `/3` artefact clearly.**')
        out.append(
            f'{head}  The paper preset (the published code divides the weighted leader '
            'average by 3 although the weights sum to 1) gives AGWO_3 an error at least ten '
            f"times below GWO's on {n_far_below} of {len(parts)} origin-optimum functions; "
            f'shifted by a random offset, {n_lost} of those {n_far_below} lose the advantage '
            '(the error grows at least tenfold, to the level of the corrected algorithm or '
            'above).  AGWO_3 error f - f*, paper preset: ' + '; '.join(parts) + '.')
    off = [f for f in ('F5', 'F6', 'F8', 'F14', 'F15', 'F16', 'F17', 'F18', 'F19')
           if f in names]
    worse, compared = [], 0
    for fn in off:
        p = _rec(docs, 'functions_paper', 'agwo3', fn)
        c = _rec(docs, 'functions_corrected', 'agwo3', fn)
        if p and c:
            compared += 1
            if _err(p) > _err(c) + 1e-9:
                worse.append(f'{fn} {fv(_err(p))} vs {fv(_err(c))}')
    if compared:
        out.append(f'**Where the optimum is not at the origin the paper preset is worse on '
                   f'{len(worse)} of {compared} functions** (the pull drags the pack away from '
                   'the optimum; the paper attributes its poor AGWO_2/AGWO_3 rows of Table 4 to '
                   'the adaptive weights instead).  AGWO_3 error, paper vs corrected preset: '
                   + ('; '.join(worse) if worse else 'none worse') + '.')
    wins = {}
    shifted_names = docs['functions_shifted_corrected']['settings']['functions']
    for fn in shifted_names:
        errs = {}
        for alg, preset in SHIFT_COLUMNS:
            rec = _rec(docs, f'functions_shifted_{preset}', alg, fn)
            if rec is not None:
                errs[f'{_title(alg)} ({preset})' if REGISTRY[alg].has_presets else
                     _title(alg)] = _err(rec)
        if errs:
            best = min(errs.values())
            for label, e in errs.items():
                if e <= best + 1e-12 * max(1.0, abs(best)):
                    wins[label] = wins.get(label, 0) + 1
    if wins:
        ranked = sorted(wins.items(), key=lambda kv: -kv[1])
        out.append('**On the shifted functions** the lowest mean error (ties counted for each) '
                   f'is reached by {", ".join(f"{k} on {v}" for k, v in ranked)} of '
                   f'{len(shifted_names)} functions; AGWO_3 (corrected) on '
                   f"{wins.get('AGWO_3 (corrected)', 0)}, AGWO_3 (paper) on "
                   f"{wins.get('AGWO_3 (paper)', 0)}.")
    if agreement['cells']:
        share = agreement['within'] / agreement['cells']
        far = ', '.join(f'{fn} {_title(a)} ({z:.1f})' for fn, a, z in agreement['far'][:8])
        verb = 'reproduces' if share >= 0.8 else 'only partly reproduces'
        out.append(f'**The paper preset {verb} the published Tables 3-4**: '
                   f"{agreement['within']} of {agreement['cells']} published means (marked "
                   'cells excluded) lie within 3 combined standard errors of ours'
                   + (f'; the others, in standard errors: {far}' if far else '') + '.')
    # 2. a >= 1.155
    sched = docs['a_schedule']
    if sched.get('corrected'):
        lows = ', '.join(f"{fn} {v['last']:.3f}" for fn, v in sched['corrected'].items())
        lowest = min(v['min'] for v in sched['corrected'].values())
        comp, slower = [], 0
        for fn in ('F1', 'F2', 'F3', 'F4'):
            a = _rec(docs, 'functions_corrected', 'agwo3', fn)
            g = _rec(docs, 'functions_corrected', 'gwo', fn)
            if a and g:
                comp.append(f'{fn} {fv(a["mean"])} vs GWO {fv(g["mean"])}')
                slower += a['mean'] > g['mean']
        text = ("**AGWO's convergence factor never drops below 2 - lg 7 = 1.155**: eq. 21 is "
                'a = 2 - lg(1 + 6 lambda t / T) with lambda < 1, so |A| > 1 stays possible to '
                'the end.  In the last iteration of one corrected AGWO_3 run a was '
                f'{lows} (lowest value seen {lowest:.3f}).')
        if comp and slower >= 0.5 * len(comp):
            text += (f'  On the unimodal functions the corrected AGWO_3 ends above GWO on '
                     f'{slower} of {len(comp)}: ' + '; '.join(comp) + '.')
        elif comp:
            text += ('  This does not stop it converging on the unimodal functions: the '
                     f'corrected AGWO_3 ends below GWO on {len(comp) - slower} of {len(comp)} '
                     '(' + '; '.join(comp) + '), because the step A D shrinks with the '
                     'distance D to the leaders as the pack contracts, whatever a is, and eq. 21 '
                     "lowers a faster than GWO's linear law early in the run.")
        facts['a_unimodal_slower'] = bool(comp) and slower >= 0.5 * len(comp)
        out.append(text)
    abl = ablation(docs)
    facts['schedule_hurts'], facts['weights_hurt'] = [], []
    for name, rows in abl.items():
        by = {r['alg']: r for r in rows}
        parts = []
        for alg, label in (('agwo1', 'eq. 21 schedule only (AGWO_1)'),
                           ('agwo2', 'adaptive weights only (AGWO_2)'),
                           ('agwo3', 'both (AGWO_3)')):
            r = by[alg]
            parts.append(f"{label} {_fmt_mean(r['record'])}, {r['verdict']} "
                         f'(p = {_p_text(r)})')
        if by['agwo1']['verdict'] == 'worse':
            facts['schedule_hurts'].append(name)
        if by['agwo2']['verdict'] == 'worse':
            facts['weights_hurt'].append(name)
        culprit = []
        if by['agwo1']['verdict'] == 'worse':
            culprit.append('the eq. 21 schedule')
        if by['agwo2']['verdict'] == 'worse':
            culprit.append('the adaptive weights')
        out.append(f'**Which part of AGWO costs fitness on the paths (`{name}`)**, each against '
                   f"GWO ({_fmt_mean(by['gwo']['record'])}) on the same runs: "
                   + '; '.join(parts) + '.  '
                   + (f"Worse than GWO: {' and '.join(culprit)}." if culprit else
                      'Neither ingredient alone is worse than GWO at p < 0.05.'))
    # 3. paths
    plan = docs['plan']
    facts['path_best_other'] = []
    facts['runtime'] = []
    for name in plan['settings']['scenarios']:
        recs = {r['key']: r for r in plan['records'] if r['scenario'] == name}
        ref = recs.get('agwo3/corrected')
        if ref is None:
            continue
        groups = {v: [r['label'] for r in recs.values() if r.get('verdict') == v]
                  for v in ('better', 'similar', 'worse')}
        ranked = sorted((r for r in recs.values() if r['mean'] is not None
                         and r.get('seeding', 'none') == 'none'),
                        key=lambda r: (-r['success_rate'], r['mean']))
        order = ', '.join(f"{r['label']} {r['mean']:.3f} ({r['successes']}/{r['runs']})"
                          for r in ranked)
        text = (f'**Paths, `{name}`**: AGWO_3 (corrected) fitness {_fmt_mean(ref)}, '
                f"{ref['successes']}/{ref['runs']} verified.  Rank-sum test against it: better "
                f"{', '.join(groups['better']) or 'none'}; similar "
                f"{', '.join(groups['similar']) or 'none'}; worse "
                f"{', '.join(groups['worse']) or 'none'}.  Ranking (success rate, then mean "
                f'fitness, unseeded optimizers at equal budget): {order}.')
        if ranked and ranked[0]['key'] != 'agwo3/corrected':
            facts['path_best_other'].append((name, ranked[0]['label']))
        refs = [r for r in recs.values() if r['algorithm'] in ('de', 'cmaes', 'pso')]
        if refs:
            text += '  Against the references: ' + '; '.join(
                f"{r['label']} {r.get('verdict')} (p = {_p_text(r)})" for r in refs) + '.'
        paper_rec = recs.get('agwo3/paper')
        if paper_rec is not None:
            ok = (ref['success_rate'] >= paper_rec['success_rate']
                  and paper_rec.get('verdict') != 'better')
            facts.setdefault('corrected_not_worse', []).append((name, ok))
            text += (f"  **AGWO_3 corrected vs paper preset: {ref['successes']}/{ref['runs']} "
                     f"vs {paper_rec['successes']}/{paper_rec['runs']} verified paths, "
                     f'{_fmt_mean(ref)} vs {_fmt_mean(paper_rec)}: the corrected preset is '
                     + ('not worse' if ok else 'WORSE') + ' on this scenario.**')
            if paper_rec['success_rate'] < 1.0:
                text += ("  The paper preset's `/3` pulls every waypoint towards the origin of "
                         'the decision space (lateral offset 0 = the straight line, altitude 0 = '
                         'below the terrain), so its searches end in or near the terrain and '
                         'most fail verification.')
        gwo = recs.get('gwo/corrected')
        if gwo is not None:
            facts['runtime'].append((name, ref['runtime_mean_s'], gwo['runtime_mean_s']))
            text += (f"  Mean plan time: AGWO_3 {ref['runtime_mean_s']:.3f} s, GWO "
                     f"{gwo['runtime_mean_s']:.3f} s (two plans ran at a time on the 2 cores).")
        out.append(text)
    # 4. speed
    sp = docs['speed']
    for pb in sp['paper_budget']:
        out.append(f"**Paper-budget plan time** ({pb['scenario']}, AGWO_3, 30 x 500, search and "
                   f"verification, one plan at a time): median {1e3 * pb['median_s']:.0f} ms "
                   f"over {pb['runs']} plans ({1e3 * pb['min_s']:.0f}-{1e3 * pb['max_s']:.0f} "
                   f"ms), {pb['per_iter_us']:.0f} us per iteration, "
                   f"{_pct(pb['cost_share'])} of the time in the path cost.")
    sph, path = sp['optimizer_speedup']['sphere'], sp['optimizer_speedup']['path']
    cs = sp['cost_speedup']
    out.append(f"**Speed-ups**: one vectorized AGWO_3 iteration is {sph['speedup']:.1f}x faster "
               'than the per-wolf Python loop of the same algorithm (same trajectory) on the '
               f"30-D sphere ({sph['speedup_vs_per_element_rand']:.0f}x against the loop with "
               'MATLAB-style per-element rand() calls) and '
               f"{path['speedup']:.1f}x on the paper path problem, where the scalar loop still "
               'calls the numba path cost once per wolf.  The fused numba kernel costs a '
               f"population {cs['speedup_vs_python_loop']:.0f}x faster than the same kernel run "
               f"as a Python loop and {cs['speedup_vs_numpy']:.1f}x faster than the vectorized "
               'numpy reference.')
    return out, facts


def conclusion(facts):
    """Return the closing paragraph on where the paper's conclusions do not hold."""
    parts = []
    if facts.get('origin_artefact'):
        parts.append('its recommendation of AGWO_2/AGWO_3 for unimodal and multimodal problems '
                     'rests on the `/3` defect, an artefact of origin-centred benchmarks that '
                     'vanishes under a shift')
    if facts.get('schedule_hurts'):
        parts.append('the AGWO_1/AGWO_3 schedule keeps a >= 1.155, and on the paths that '
                     'schedule alone ends worse than GWO (' + ', '.join(
                         f'`{n}`' for n in facts['schedule_hurts']) + ')'
                     + ('' if facts.get('a_unimodal_slower') else
                        ', although it does not stop convergence on the unimodal functions'))
    if facts.get('weights_hurt'):
        parts.append('the adaptive leader weights alone end worse than GWO on the paths ('
                     + ', '.join(f'`{n}`' for n in facts['weights_hurt']) + ')')
    if facts.get('path_best_other'):
        parts.append('on path planning at equal budget AGWO_3 is not the best optimizer ('
                     + ', '.join(f'best on `{n}`: {lab}' for n, lab in facts['path_best_other'])
                     + ')')
    slower = [n for n, a, g in facts.get('runtime', []) if a >= 0.95 * g]
    if slower:
        parts.append('its running-time advantage over GWO is not reproduced ('
                     + ', '.join(f'`{n}`' for n in slower) + ')')
    bad = [n for n, ok in facts.get('corrected_not_worse', []) if not ok]
    text = ("Where the paper's conclusions do not hold: " + '; '.join(parts) + '.'
            if parts else "The data above do not contradict the paper's conclusions.")
    if bad:
        text += ('  Note: the corrected AGWO_3 is worse than the paper preset on '
                 + ', '.join(f'`{n}`' for n in bad) + ' (see the Table 5 findings).')
    return text


def _gwo_presets(docs):
    """Return a sentence on whether GWO's two presets gave the same paths."""
    recs = {(r['scenario'], r['key']): r for r in docs['plan']['records']}
    same = [name for name in docs['plan']['settings']['scenarios']
            if (name, 'gwo/corrected') in recs and (name, 'gwo/paper') in recs
            and recs[(name, 'gwo/corrected')]['values'] == recs[(name, 'gwo/paper')]['values']]
    if not same:
        return ''
    return ("GWO's paper and corrected presets differ only while fewer than three leaders "
            'exist (origin leaders), which never happens after the first batch of the path '
            f"problem: their rows coincide ({', '.join(f'`{n}`' for n in same)}).")


def scenario_targets(plan, best_known):
    """
    Return issue 10's targets on the Table 5 scenarios (new vs old default, best known).

    Parameters
    ----------
    plan : dict
        The Table 5 JSON (with the route-seeded entry).
    best_known : dict
        The best-known document.

    Returns
    -------
    list of dict
        ``target``, ``value``, ``met`` per check.

    """
    out = []
    recs = {(r['scenario'], r['key']): r for r in plan['records']}
    for name in plan['settings']['scenarios']:
        new, old = recs.get((name, NEW_DEFAULT.key)), recs.get((name, OLD_DEFAULT.key))
        if new is None:
            continue
        known = (best_known['maps'].get(name) or {}).get('fitness')
        med = new['median']
        ratio = None if med is None or known is None else med / known
        out.append({'target': f'{name}: new default median <= {TARGET_BEST_KNOWN_RATIO} x '
                              'best known, every run verified',
                    'value': f'median {_plain(med)} / best known {_plain(known)} = '
                             f"{'-' if ratio is None else f'{ratio:.4f}'}, "
                             f"{new['successes']}/{new['runs']} verified",
                    'met': None if ratio is None else bool(
                        ratio <= TARGET_BEST_KNOWN_RATIO and new['successes'] == new['runs'])})
        if old is not None:
            a, b = float(np.median(new['runtimes'])), float(np.median(old['runtimes']))
            out.append({'target': f'{name}: median plan time new/old <= {TARGET_TIME_RATIO}',
                        'value': f'{a:.3f} s / {b:.3f} s = {a / b:.3f}',
                        'met': bool(a / b <= TARGET_TIME_RATIO)})
    return out


def _target_lines(targets):
    mark = {True: 'met', False: '**missed**', None: 'not measurable'}
    return [f"- {t['target']}: {t['value']} ({mark[t['met']]})" for t in targets]


def suite_section(docs, figures):
    """
    Return the markdown of the map-suite section (issue 10: old vs new default).

    Parameters
    ----------
    docs : dict
        The JSON documents (``suite`` and ``plan``).
    figures : dict
        Output of :func:`draw_figures` (its ``suite`` figure is linked).

    Returns
    -------
    list of str
        Lines; empty without a ``suite`` document.

    """
    if 'suite' not in docs:
        return []
    best_known = load_best_known()
    data = refresh_best_known(docs['suite'], best_known)
    s = data['settings']
    plan_runs = docs['plan']['settings']['runs']
    recs = {(r['scenario'], r['key']): r for r in data['records']}
    new, old = s['new_default'], s['old_default']
    solvable = [n for n in s['scenarios'] if s['maps'][n]['grid_route_ok']]
    unsolvable = [n for n in s['scenarios'] if not s['maps'][n]['grid_route_ok']]
    found_new = sum(recs[(n, new)]['verified'] > 0 for n in solvable)
    found_old = sum(recs[(n, old)]['verified'] > 0 for n in solvable)
    map_rows = []
    for name in s['scenarios']:
        f = s['maps'][name]
        map_rows.append([f'`{name}`', f['kind'], str(f['difficulty']),
                         f"{f['nodes'][1]} x {f['nodes'][0]} @ {f['cell_m']:g} m",
                         'yes' if f['solvable'] else '**no**',
                         '-' if f['grid_route_m'] is None else f"{f['grid_route_m']:.1f}",
                         _plain(f['best_known']), f['description']])
    tables = suite_rows(data)
    lines = [
        '## Map suite: old vs new default planner (issue 10)',
        '',
        f"{len(s['scenarios'])} generated maps of increasing difficulty "
        '(`agwo_planner/bench/maps.py`, map seed '
        f"{s['map_seed']}): occupancy maps (nav2 style, 100 x 100 or 200 x 200 cells at 0.5 m; "
        'occupied and unknown cells raised to a wall at the altitude ceiling as the ROS planner '
        'node does it; 1 m clearance, `d_t_max` 4 m, `z_margin_m` 2 m, so walls and ceiling at '
        '6 m, 0.5 m search margin, fitness = path length in metres) and elevation maps (10 x '
        '10 km, 50 m nodes, Gaussian threat peaks with their cones, a 1500 m ceiling below the '
        'summits; paper settings).  **Old default**: AGWO_3 (corrected), no seeding (the '
        f"paper's method); **new default**: `PlannerConfig()`, {s['labels'][new]} (route "
        'stage, corridor seeds, polish); peers unseeded from the shared initial population.  '
        f"{s['runs']} runs per map and entry (reduced from the {plan_runs} of Table 5 to keep "
        f"`make results` short), {s['pop_size']} x {s['max_iter']} = {s['budget_nfev']} "
        'evaluations per plan.  Grid route = length of the best corridor of the route stage on '
        'the coarse grid (`agwo_planner/planning/route.py`).  Best known = '
        '`agwo_planner/data/best_known.json` (`scripts/best_known_maps.py`: CMA-ES with '
        'restarts and DE over the free3d encoding, seeded from the route stage, verified '
        'paths only; the budget, waypoints and seed of each value are in the file); these '
        'are upper bounds on the optimum, so a ratio below 1 is a new best.',
        '',
        f'A verified path on {found_new}/{len(solvable)} maps with a grid route with the new '
        f'default, {found_old}/{len(solvable)} with the old one; on the {len(unsolvable)} maps '
        'without one the new default answers "no route" in '
        + ', '.join('-' if recs[(n, new)]['no_route_time_s'] is None else
                    f"{1e3 * recs[(n, new)]['no_route_time_s']:.0f} ms" for n in unsolvable)
        + ' (median plan time), the old default searches its whole budget ('
        + ', '.join(f"{recs[(n, old)]['runtime_median_s']:.2f} s" for n in unsolvable)
        + ') and fails.',
        '',
    ]
    run = docs.get('meta', {}).get('sections', {}).get('suite')
    if run:
        lines += [f"The suite ran in {run['runtime_s']:.0f} s with load average (1, 5, 15 min) "
                  f"{', '.join(f'{v:.2f}' for v in run['load_start'])} at its start and "
                  f"{', '.join(f'{v:.2f}' for v in run['load_end'])} at its end (a shared "
                  'machine: plan times compare only within one run).', '']
    lines += [
        '### Targets',
        '',
    ]
    defaults = docs.get('plan_defaults', docs['plan'])
    lines += _target_lines(s['targets'] + scenario_targets(defaults, best_known))
    lines += ['', f"(Paper and Christmas: {defaults['settings']['runs']} runs of "
              + ('the Table 5 run above' if defaults is docs['plan'] else
                 'the old and the new default together, after the Table 5 run (same seeds)')
              + '; plan times of old and new are measured in the same run.)', '',
              '### The maps', '',
              _md_table(['Map', 'Kind', 'Difficulty', 'Nodes', 'Solvable', 'Grid route (m)',
                         'Best known', 'What makes it hard'], map_rows), '',
              '### Every entry', '',
              'Cells: verified runs / runs, then median fitness / best known; `NR k`: k runs '
              'answered "no route" (maps without a solution).', '',
              _md_table(*tables['overview']), '', '### Old against new default', '',
              _md_table(*tables['defaults']), '']
    lines += [f'![{p.stem}]({p.as_posix()})' for p in figures.get('suite', [])]
    return lines


def write_report(docs, figures, published, out_dir):
    """
    Write ``out_dir/RESULTS.md`` and return its text.

    Parameters
    ----------
    docs : dict
        The JSON documents.
    figures : dict
        Output of :func:`draw_figures`.
    published : dict
        The published tables.
    out_dir : pathlib.Path
        Report folder.

    Returns
    -------
    str
        The markdown.

    """
    meta = docs['meta']
    fs = docs['functions_paper']['settings']
    ps = docs['plan']['settings']
    ss = docs['speed']['settings']
    fun_md, agreement = function_tables(docs, published)
    m = meta['machine']
    sections = meta['sections']
    loads = '; '.join(f"{k}: {v['load_start']} -> {v['load_end']}" for k, v in sections.items())
    lines = [
        '# Results: reproduction of the AGWO paper, comparison with peers, speed',
        '',
        '<!-- Generated by `make results` (scripts/make_results.py); do not edit by hand. -->',
        '',
        f"Generated {meta['started']} on {m['cpu']} ({m['cpu_count']} cores), Python "
        f"{m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, numba {m['numba']}.  The "
        f"benchmarks took {meta['benchmarks_runtime_s'] / 60:.1f} min ("
        + ', '.join(f"{k} {v['runtime_s']:.0f} s" for k, v in sections.items()) + ').'
        + ''.join(f"  Updated {u['at']}: {', '.join(u['sections'])} re-run with "
                  f"{u.get('how', '`--suite-only`')} (the other sections are from the "
                  'generation above, with the same seeds).' for u in meta.get('updates', [])),
        '',
        'The machine is shared (other engineers run tests on it): load averages (1, 5, 15 min) '
        f'at the start and end of each section were {loads}.  A load above 2 on these 2 cores '
        'means the timings, and only the timings, are inflated; fitness values do not depend '
        'on the load.',
        '',
        f"Settings: Tables 2-4 {fs['runs']} runs x {fs['pop_size']} wolves x {fs['max_iter']} "
        f"iterations, seed {fs['seed']}; Table 5 {ps['runs']} runs per scenario, "
        f"{ps['pop_size']} x {ps['max_iter']} = {ps['budget_nfev']} evaluations per plan; speed "
        f"sweeps {ss['max_iter']} iterations, {ss['repeat']} plans per point.  JSON of every "
        'number: `docs/data/`; published numbers: `docs/data/published_tables.yaml`.',
        '',
        '## What the numbers show',
        '',
    ]
    bullets, facts = findings(docs, agreement)
    lines += [f'- {text}' for text in bullets]
    lines += [
        '',
        conclusion(facts),
        '',
        '## Tables 2-4: benchmark functions',
        '',
        'Paper preset = the published MATLAB code with its defects (B1 `/3`, B2 constant a of '
        "AGWO_2, B3 0/0, B5 NGWO's rising a, origin leaders); corrected = the algorithms as the "
        "paper describes them.  Published = the paper's tables.",
        '',
        fun_md,
        '',
        '## Centre bias: shifted functions',
        '',
        'Mean error f - f* on the function as published → on the shifted function f(x - o) '
        '(one random offset per function, bounds kept; algorithms.md section 3.5).  An '
        '"improvement" that disappears under the shift is a bias towards the centre of the box, '
        'not search ability.',
        '',
        shifted_table(docs),
        '',
    ]
    conv = figures.get('functions_paper', []) + figures.get('functions_corrected', [])
    if conv:
        lines += ['### Convergence curves (Figure 6)', '']
        lines += [f'![{p.stem}]({p.as_posix()})' for p in conv]
        lines += ['']
    lines += [
        '## Table 5: path planning (Figures 7-9)',
        '',
        'Every algorithm of a run starts from the same initial population (uniform in the '
        'search box) and the same optimizer seed, with the same budget of '
        f"{ps['budget_nfev']} evaluations of the same path cost and the same repair round and "
        "dense verification.  DE is scipy's `differential_evolution` (best1bin, mutation "
        'U(0.5, 1), CR 0.7, `init=` the shared population, deferred updating, no polish); '
        'CMA-ES is pycma, which evaluates the shared population first and then starts at its '
        "mean with sigma = 0.3 of every coordinate's range (restarts with the same population "
        'size when a termination criterion fires).  Fitness = fuel + threat (eqs. 4-9) of the '
        'returned path, reported only for paths that passed the dense verification (re-checked '
        'by the benchmark); failed runs have no fitness and count against the success rate.  '
        'p: two-sided Wilcoxon rank-sum (Mann-Whitney U) test against AGWO_3 (corrected), '
        'failed runs ranked behind every success; verdict at p < 0.05.  ' + _gwo_presets(docs),
        '',
        f'Every reported path passed verification: '
        f"{'yes' if all(r['all_verified'] for r in docs['plan']['records']) else 'NO'} "
        f"({sum(r['successes'] for r in docs['plan']['records'])} verified paths).",
        '',
        plan_tables(docs, published),
        '',
    ]
    abl = ablation_table(docs)
    if abl:
        lines += ["### Ablation: AGWO's two ingredients on the paths", '',
                  'AGWO_1 has only the eq. 21 convergence factor, AGWO_2 (corrected) only the '
                  'adaptive leader weights; both run on the same seeds and initial populations '
                  'as Table 5 and are tested against GWO (rank-sum, failures ranked last).', '',
                  abl, '']
    for p in figures.get('plan', []):
        lines.append(f'![{p.stem}]({p.as_posix()})')
    lines += [''] + suite_section(docs, figures)
    lines += ['', '## Speed', '', speed_tables(docs), '']
    for p in figures.get('speed', []):
        lines.append(f'![{p.stem}]({p.as_posix()})')
    lines += [
        '',
        '## Reproduce',
        '',
        '```bash',
        'make results                                   # set-up, benchmarks, this report',
        '.venv/bin/python scripts/make_results.py --reuse   # report and figures from docs/data',
        f'.venv/bin/agwo bench functions --preset paper --functions {DEFAULT_FUNCTIONS} --runs 20',
        '.venv/bin/agwo bench plan --runs 20 --json plan.json --plot figs/',
        '.venv/bin/agwo bench plan --suite maps --runs 3 --json suite.json',
        'nice -n 10 .venv/bin/python scripts/best_known_maps.py   # best_known.json',
        '.venv/bin/agwo bench speed --json speed.json',
        '```',
        '',
    ]
    text = '\n'.join(lines)
    (out_dir / 'RESULTS.md').write_text(text, encoding='utf-8')
    return text


def main(argv=None):
    """Run the benchmarks (or read them) and write the report; return the exit code."""
    args = parse_args(argv)
    t0 = time.perf_counter()
    out_dir = Path(args.out).resolve()
    data_dir = out_dir / 'data'
    published = yaml.safe_load(PUBLISHED.read_text(encoding='utf-8'))
    try:
        if args.reuse:
            docs = load_benchmarks(data_dir)
        elif args.suite_only:
            docs = update_suite(args, data_dir)
        else:
            for spec in args.scenarios.split(','):
                cached_scenario(resolve_scenario(spec))     # fail fast (e.g. a missing DEM)
            docs = run_benchmarks(args, data_dir)
    except ValueError as exc:
        print(f'make_results: error: {exc}', file=sys.stderr)
        return 2
    figures = draw_figures(docs, out_dir / 'figures')
    write_report(docs, figures, published, out_dir)
    print(f'wrote {out_dir / "RESULTS.md"} and {sum(len(v) for v in figures.values())} '
          f'figures in {time.perf_counter() - t0:.0f} s', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
