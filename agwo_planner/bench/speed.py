# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Speed and memory benchmark of the planner (``agwo bench speed``).

Everything runs in this process, one plan at a time (no pool, so timings are not
shared between cores).  Measured:

* **paper budget**: wall time of full plans (AGWO_3 corrected, 30 wolves x 500
  iterations, search + dense verification) on the paper scenario, and on the Christmas
  Island DEM when ``AGWO_DATA_DIR`` finds it; with the share of the time spent in the
  path cost;
* **sweeps** from the paper scenario, one parameter at a time: population size,
  number of waypoints, number of threats (random cones replacing the scenario's
  cones) and DEM size (synthetic square DEMs up to 4096 x 4096 nodes over 20 x 20 km
  with the paper's seven peaks).  Per point: the median plan time, the median time
  per iteration inside the plan (intervals between the planner's per-iteration
  callbacks, so it includes the candidate archive), the first (cold) plan time, which
  includes dilating the terrain for the search, and the peak memory traced by
  :mod:`tracemalloc` during that cold plan (a separate, untimed pass); for DEM sizes
  also the time and peak memory of building the environment;
* **vectorized vs scalar AGWO_3**: one iteration of the vectorized engine against the
  per-wolf Python loop of :mod:`agwo_planner.bench.scalar`, on the sphere (30 x 30)
  and on the paper path problem (the scalar loop calls the path cost once per wolf);
  both follow the same trajectory (checked);
* **numba vs Python path cost**: the cost of a population through the fused numba
  kernel against the same kernel run as plain Python (``py_func``: a loop over paths
  and samples) and against the numpy reference :func:`~agwo_planner.planning.cost.cost_reference`.
"""

import dataclasses
import math
import resource
import statistics
import sys
import time
import tracemalloc

from agwo_planner.bench.common import json_safe, machine_info
from agwo_planner.bench.planning import base_config, search_encoding
from agwo_planner.bench.scalar import (check_equivalence, optimizer_speedup, ScalarAgwo3,
                                       time_per_iteration, vectorized_iteration)
from agwo_planner.env.model import ConeThreat, Environment
from agwo_planner.optim.registry import make_optimizer
from agwo_planner.planning import cost as cost_module
from agwo_planner.planning import planner as planner_module
from agwo_planner.planning.planner import plan
import numpy as np

DEFAULTS = {'pop_sizes': (10, 30, 100, 300), 'waypoints': (4, 8, 16, 32),
            'threats': (0, 7, 30, 100), 'dem_sizes': (256, 1024, 2048, 4096),
            'repeat': 5, 'max_iter': 500}
QUICK = {'pop_sizes': (8, 16), 'waypoints': (2, 4), 'threats': (0, 5), 'dem_sizes': (48, 96),
         'repeat': 1, 'max_iter': 20}


def _paper():
    from agwo_planner.env.scenario import load_scenario, packaged_scenario_path

    return load_scenario(packaged_scenario_path('paper'))


def _christmas():
    from agwo_planner.env.scenario import load_scenario, packaged_scenario_path

    try:
        return load_scenario(packaged_scenario_path('christmas'))
    except ValueError:                 # the DEM is not on AGWO_DATA_DIR
        return None


def _timed_plans(env, start, goal, config, repeat):
    """Return (plan times, per-iteration intervals, successes, nfevs) of ``repeat`` plans."""
    times, intervals, success, nfev = [], [], [], []
    for k in range(repeat):
        stamps = []

        def stamp(_result, stamps=stamps):
            stamps.append(time.perf_counter())

        result = plan(env, start, goal, config.replace(seed=k), callback=stamp)
        times.append(result.runtime_s)
        intervals.extend(np.diff(stamps).tolist())
        success.append(result.success)
        nfev.append(result.nfev)
    return times, intervals, success, nfev


def _traced_plan(env, start, goal, config):
    """Return (wall time, peak traced MB) of one plan with tracemalloc on."""
    tracemalloc.start()
    try:
        t0 = time.perf_counter()
        plan(env, start, goal, config.replace(seed=0))
        wall = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return wall, peak / 2 ** 20


def _point(env, start, goal, config, repeat):
    cost_module._DILATED_CACHE.clear()            # a cold first plan dilates the terrain
    t0 = time.perf_counter()
    plan(env, start, goal, config.replace(seed=0))
    first = time.perf_counter() - t0
    times, intervals, success, nfev = _timed_plans(env, start, goal, config, repeat)
    cost_module._DILATED_CACHE.clear()
    _, peak_mb = _traced_plan(env, start, goal, config)
    cost_module._DILATED_CACHE.clear()
    return {'plan_median_s': statistics.median(times), 'plan_min_s': min(times),
            'iter_median_us': 1e6 * statistics.median(intervals) if intervals else None,
            'first_plan_s': first, 'plan_peak_mb': peak_mb,
            'success_rate': float(np.mean(success)), 'nfev': int(np.median(nfev))}


def random_cones(env, count, rng):
    """
    Return ``count`` random cone threats over the map of ``env``.

    Parameters
    ----------
    env : Environment
        The environment (its extent and terrain give positions and feet).
    count : int
        Number of cones.
    rng : numpy.random.Generator or int
        Source of positions, heights (500-3000 m above the foot) and radii (500-1500 m).

    Returns
    -------
    tuple of ConeThreat
        The cones.

    """
    rng = np.random.default_rng(rng)
    xmin, xmax, ymin, ymax = env.extent
    cones = []
    for _ in range(count):
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        base = float(env.terrain.height(x, y))
        cones.append(ConeThreat(float(x), float(y), base + float(rng.uniform(500.0, 3000.0)),
                                base, float(rng.uniform(500.0, 1500.0))))
    return tuple(cones)


def synthetic_environment(nodes, peaks, *, side_m=20000.0, seed=2021):
    """
    Return a square synthetic environment of ``nodes`` x ``nodes`` with Gaussian ``peaks``.

    The rolling hills (100-400 m) are drawn on a 256 x 256 grid and interpolated to the
    requested size, so building a 4096 x 4096 DEM takes seconds, not minutes.

    Parameters
    ----------
    nodes : int
        Nodes per side (>= 8).
    peaks : sequence of GaussianPeak
        Threat peaks of eq. 2.
    side_m : float
        Side of the square map in metres.
    seed : int
        Seed of the hills.

    Returns
    -------
    Environment
        The fused environment.

    """
    from scipy import ndimage

    from agwo_planner.env.model import Grid
    from agwo_planner.env.synthetic import synthetic_dem

    if nodes < 8:
        raise ValueError(f'nodes must be >= 8, got {nodes}')
    coarse = synthetic_dem((256, 256), side_m / 255.0, rng=seed, relief_m=300.0, base_m=100.0,
                           feature_m=2500.0)
    heights = ndimage.zoom(coarse.heights, nodes / 256.0, order=1)
    cell = side_m / (nodes - 1)
    return Environment.from_dem(Grid(heights, 0.0, 0.0, cell, cell), peaks=peaks,
                                name=f'synthetic{nodes}')


class _TimedCost(cost_module.PathCost):
    """PathCost that accumulates the time of its calls."""

    elapsed = 0.0

    def __call__(self, X):
        t0 = time.perf_counter()
        out = super().__call__(X)
        _TimedCost.elapsed += time.perf_counter() - t0
        return out


def paper_budget_plans(scenario, repeat):
    """
    Time full-budget AGWO_3 plans on ``scenario`` at its own budget settings.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    repeat : int
        Timed plans (seeds 0 .. repeat - 1).

    Returns
    -------
    dict
        ``median_s``, ``min_s``, ``max_s``, ``per_iter_us``, ``cost_share`` (of the plan
        time spent in the path cost, from a second pass), ``success_rate``.

    """
    config = base_config(scenario, 30, 500).replace(algorithm='agwo3', preset='corrected')
    env = scenario.environment
    plan(env, scenario.start, scenario.goal, config.replace(max_iter=2, seed=0))   # warm-up
    times, intervals, success, _ = _timed_plans(env, scenario.start, scenario.goal, config,
                                                repeat)
    original = planner_module.PathCost
    planner_module.PathCost = _TimedCost
    _TimedCost.elapsed = 0.0
    try:
        t0 = time.perf_counter()
        for k in range(repeat):
            plan(env, scenario.start, scenario.goal, config.replace(seed=k))
        total = time.perf_counter() - t0
    finally:
        planner_module.PathCost = original
    return {'scenario': scenario.name, 'algorithm': 'agwo3', 'preset': 'corrected',
            'pop_size': 30, 'max_iter': 500, 'runs': repeat,
            'median_s': statistics.median(times), 'min_s': min(times), 'max_s': max(times),
            'per_iter_us': 1e6 * statistics.median(intervals),
            'cost_share': _TimedCost.elapsed / total, 'success_rate': float(np.mean(success))}


def path_problem(scenario, **overrides):
    """
    Return ``(config, encoding, cost)`` of the first search round of a plan of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    **overrides
        :class:`PlannerConfig` fields.

    Returns
    -------
    tuple
        The settings, the encoding and the :class:`PathCost` the planner would search.

    """
    config = base_config(scenario, **overrides)
    encoding = search_encoding(scenario.environment, scenario.start, scenario.goal, config)
    cost = cost_module.PathCost(scenario.environment, encoding, config.weights,
                                config.d_t_min, config.d_t_max,
                                n_samples=config.search_samples,
                                search_margin_m=config.search_margin_m, limits=config.limits)
    return config, encoding, cost


def path_speedup(scenario, repeat, number=(50, 3)):
    """
    Time one AGWO_3 iteration on the path problem: vectorized against the scalar loop.

    Parameters
    ----------
    scenario : Scenario
        The scenario (paper).
    repeat : int
        Timing repeats.
    number : tuple of int
        Iterations per repeat (vectorized, scalar).

    Returns
    -------
    dict
        Seconds per iteration of both, the speed-up and the trajectory check.

    """
    _, encoding, cost = path_problem(scenario)
    bounds = encoding.bounds
    pop, dim = 30, bounds.shape[0]
    rel_diff = check_equivalence(pop, dim, iterations=10, bounds=bounds, objective=cost)
    init = np.random.default_rng(1).uniform(bounds[:, 0], bounds[:, 1], (pop, dim))
    opt = make_optimizer('agwo3', bounds, pop_size=pop, max_iter=10 ** 6, preset='corrected',
                         rng=np.random.default_rng(0), init_pop=init)

    def one_path(row):
        return float(cost(np.array(row)[None])[0])

    ref = ScalarAgwo3(init, bounds[:, 0], bounds[:, 1], 10 ** 6, np.random.default_rng(0),
                      objective=one_path)
    for _ in range(3):
        vectorized_iteration(opt, cost)
        ref.iteration()
    vec = time_per_iteration(lambda: vectorized_iteration(opt, cost), number[0], repeat)
    scalar = time_per_iteration(ref.iteration, number[1], repeat)
    return {'algorithm': 'agwo3', 'preset': 'corrected', 'function': 'path cost (paper)',
            'pop_size': pop, 'dim': dim, 'vectorized_s_per_iter': vec,
            'scalar_loop_s_per_iter': scalar, 'speedup': scalar / vec,
            'timing': f'median of {repeat} repeats ({number[0]} / {number[1]} iterations each)',
            'trajectory_rel_diff_after_10_iters': rel_diff}


def cost_speedup(scenario, repeat, pop=30):
    """
    Time the path cost of a population: numba kernel, the same kernel in Python, numpy.

    Parameters
    ----------
    scenario : Scenario
        The scenario (paper).
    repeat : int
        Timing repeats.
    pop : int
        Paths per call.

    Returns
    -------
    dict
        Seconds per population call of each, the speed-ups of the kernel and the largest
        relative difference between the three results.

    """
    _, encoding, cost = path_problem(scenario)
    b = encoding.bounds
    X = np.random.default_rng(3).uniform(b[:, 0], b[:, 1], (pop, b.shape[0]))
    fast = cost.breakdown(X)
    kernel = cost_module._cost_kernel
    numba_s = time_per_iteration(lambda: cost.breakdown(X), 200, repeat)
    cost_module._cost_kernel = kernel.py_func
    try:
        slow = cost.breakdown(X)
        python_s = time_per_iteration(lambda: cost.breakdown(X), 1, max(repeat, 3))
    finally:
        cost_module._cost_kernel = kernel
    ref = cost_module.cost_reference(cost, X)
    numpy_s = time_per_iteration(lambda: cost_module.cost_reference(cost, X), 10, repeat)
    scale = np.maximum(np.abs(fast), 1.0)
    return {'pop_size': pop, 'samples': cost.n_samples, 'cones': len(scenario.environment.cones),
            'numba_s_per_call': numba_s, 'python_loop_s_per_call': python_s,
            'numpy_s_per_call': numpy_s, 'speedup_vs_python_loop': python_s / numba_s,
            'speedup_vs_numpy': numpy_s / numba_s,
            'max_rel_diff_python': float(np.max(np.abs(slow - fast) / scale)),
            'max_rel_diff_numpy': float(np.max(np.abs(ref - fast) / scale))}


def _sizes(name, values, minimum):
    values = [int(v) for v in values]
    bad = [v for v in values if v < minimum]
    if bad or not values:
        raise ValueError(f'{name} must be integers >= {minimum}, got {values}')
    return values


def run_speed_benchmark(*, quick=False, repeat=None, max_iter=None, pop_sizes=None,
                        waypoints=None, threats=None, dem_sizes=None, progress=True):
    """
    Run the speed and memory benchmark.

    Parameters
    ----------
    quick : bool
        Small sweeps, 20 iterations and one repeat (a smoke test of a few seconds).
    repeat : int, optional
        Timed plans per configuration (default 5, quick 1).
    max_iter : int, optional
        Iterations of the swept plans (default 500, quick 20); the paper-budget plans
        always use 500.
    pop_sizes, waypoints, threats, dem_sizes : sequence of int, optional
        Sweep values (defaults in :data:`DEFAULTS`, or :data:`QUICK`).
    progress : bool
        Show a tqdm progress bar on stderr.

    Returns
    -------
    dict
        JSON-ready: ``settings``, ``machine``, ``paper_budget`` (list), ``optimizer_speedup``
        (``sphere``, ``path``), ``cost_speedup``, ``sweeps`` (``pop_size``,
        ``n_waypoints``, ``threats``, ``dem_size``: lists of rows), ``max_rss_mb``,
        ``runtime_s``.

    Raises
    ------
    ValueError
        On invalid sweep values.

    """
    from tqdm import tqdm

    table = QUICK if quick else DEFAULTS
    repeat = table['repeat'] if repeat is None else int(repeat)
    max_iter = table['max_iter'] if max_iter is None else int(max_iter)
    if repeat < 1 or max_iter < 1:
        raise ValueError(f'repeat and max_iter must be >= 1, got {repeat} and {max_iter}')
    pops = _sizes('pop_sizes', pop_sizes or table['pop_sizes'], 5)
    wpts = _sizes('waypoints', waypoints or table['waypoints'], 1)
    thr = _sizes('threats', threats if threats is not None else table['threats'], 0)
    dems = _sizes('dem_sizes', dem_sizes or table['dem_sizes'], 8)
    settings = {'quick': bool(quick), 'repeat': repeat, 'max_iter': max_iter,
                'pop_sizes': pops, 'waypoints': wpts, 'threats': thr, 'dem_sizes': dems,
                'algorithm': 'agwo3', 'preset': 'corrected'}
    out = {'benchmark': 'speed', 'settings': settings, 'machine': {'start': machine_info()}}
    t_start = time.perf_counter()
    paper = _paper()
    scenarios = [paper] if quick else [s for s in (paper, _christmas()) if s is not None]
    steps = (len(scenarios) + 2 + len(pops) + len(wpts) + len(thr) + len(dems))
    bar = tqdm(total=steps, desc='bench speed', unit='step', file=sys.stderr,
               disable=not progress)
    try:
        out['paper_budget'] = []
        for sc in scenarios:
            out['paper_budget'].append(paper_budget_plans(sc, 2 if quick else max(repeat, 10)))
            bar.update(1)
        number = (10, 1) if quick else (50, 3)
        out['optimizer_speedup'] = {'sphere': optimizer_speedup(30, 30, 3 if quick else 7,
                                                                number),
                                    'path': path_speedup(paper, 3 if quick else 7, number)}
        bar.update(1)
        out['cost_speedup'] = cost_speedup(paper, 3 if quick else 7)
        bar.update(1)
        env, start, goal = paper.environment, paper.start, paper.goal
        base = base_config(paper, 30, max_iter).replace(algorithm='agwo3', preset='corrected')
        sweeps = {'pop_size': [], 'n_waypoints': [], 'threats': [], 'dem_size': []}
        for value in pops:
            row = _point(env, start, goal, base.replace(pop_size=value), repeat)
            sweeps['pop_size'].append({'value': value, **row})
            bar.update(1)
        for value in wpts:
            row = _point(env, start, goal, base.replace(n_waypoints=value), repeat)
            sweeps['n_waypoints'].append({'value': value, **row})
            bar.update(1)
        for value in thr:
            threatened = dataclasses.replace(env, cones=random_cones(env, value, 7))
            row = _point(threatened, start, goal, base, repeat)
            sweeps['threats'].append({'value': value, **row})
            bar.update(1)
        peaks = paper.peaks
        for value in dems:
            tracemalloc.start()
            try:
                t0 = time.perf_counter()
                big = synthetic_environment(value, peaks)
                build_s = time.perf_counter() - t0
                build_peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
            finally:
                tracemalloc.stop()
            row = _point(big, (0.0, 10000.0, 3000.0), (20000.0, 10000.0, 2000.0), base, repeat)
            sweeps['dem_size'].append({'value': value, 'nodes': value * value,
                                       'grid_nodes': big.terrain.heights.size,
                                       'cell_m': big.terrain.dx, 'env_build_s': build_s,
                                       'env_peak_mb': build_peak, **row})
            del big
            bar.update(1)
        out['sweeps'] = sweeps
    finally:
        bar.close()
    out['max_rss_mb'] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out['runtime_s'] = time.perf_counter() - t_start
    out['machine']['end_loadavg_1_5_15'] = machine_info()['loadavg_1_5_15']
    return json_safe(out)


# ---------------------------------------------------------------------------------------
# Presentation
# ---------------------------------------------------------------------------------------
def _ms(seconds):
    return '-' if seconds is None else f'{1e3 * seconds:.1f}'


SWEEP_TITLES = {'pop_size': 'population size', 'n_waypoints': 'waypoints',
                'threats': 'threat cones', 'dem_size': 'DEM side (nodes)'}


def speed_rows(result):
    """
    Return the speed tables as ``{name: (header, rows)}`` of strings.

    Parameters
    ----------
    result : dict
        Output of :func:`run_speed_benchmark`.

    Returns
    -------
    dict
        ``paper_budget``, ``speedups`` and one entry per sweep.

    """
    tables = {}
    rows = [[r['scenario'], f"{r['pop_size']} x {r['max_iter']}", str(r['runs']),
             _ms(r['median_s']), _ms(r['min_s']), _ms(r['max_s']), f"{r['per_iter_us']:.0f}",
             f"{100 * r['cost_share']:.0f} %", f"{100 * r['success_rate']:.0f} %"]
            for r in result['paper_budget']]
    tables['paper_budget'] = (['Scenario', 'Budget', 'Plans', 'Median (ms)', 'Min (ms)',
                               'Max (ms)', 'Per iteration (us)', 'Cost share', 'Verified'],
                              rows)
    sph, path = result['optimizer_speedup']['sphere'], result['optimizer_speedup']['path']
    cs = result['cost_speedup']
    rows = [
        ['AGWO_3 iteration, sphere 30 x 30', f"{1e6 * sph['vectorized_s_per_iter']:.0f} us",
         f"{1e6 * sph['scalar_loop_s_per_iter']:.0f} us", f"{sph['speedup']:.1f}x"],
        ['  (scalar with MATLAB-style rand() per element)', '',
         f"{1e6 * sph['scalar_loop_per_element_rand_s_per_iter']:.0f} us",
         f"{sph['speedup_vs_per_element_rand']:.1f}x"],
        [f"AGWO_3 iteration, paper path problem 30 x {path['dim']}",
         f"{1e6 * path['vectorized_s_per_iter']:.0f} us",
         f"{1e6 * path['scalar_loop_s_per_iter']:.0f} us", f"{path['speedup']:.1f}x"],
        [f"Path cost, {cs['pop_size']} paths x {cs['samples']} samples, numba vs Python loop",
         f"{1e6 * cs['numba_s_per_call']:.0f} us", f"{1e6 * cs['python_loop_s_per_call']:.0f} us",
         f"{cs['speedup_vs_python_loop']:.0f}x"],
        ['Path cost, numba vs numpy (vectorized reference)', '',
         f"{1e6 * cs['numpy_s_per_call']:.0f} us", f"{cs['speedup_vs_numpy']:.1f}x"],
    ]
    tables['speedups'] = (['Comparison', 'Vectorized / numba', 'Scalar / reference',
                           'Speed-up'], rows)
    for name, points in result['sweeps'].items():
        header = [SWEEP_TITLES[name], 'Plan median (ms)', 'Per iteration (us)',
                  'Cold plan (ms)', 'Peak memory (MB)', 'Verified']
        if name == 'dem_size':
            header += ['Cell (m)', 'Build (s)', 'Build peak (MB)']
        rows = []
        for p in points:
            row = [str(p['value']), _ms(p['plan_median_s']),
                   '-' if p['iter_median_us'] is None else f"{p['iter_median_us']:.0f}",
                   _ms(p['first_plan_s']), f"{p['plan_peak_mb']:.1f}",
                   f"{100 * p['success_rate']:.0f} %"]
            if name == 'dem_size':
                row += [f"{p['cell_m']:.2f}", f"{p['env_build_s']:.2f}",
                        f"{p['env_peak_mb']:.0f}"]
            rows.append(row)
        tables[name] = (header, rows)
    return tables


def format_speed_tables(result):
    """Return the speed tables of :func:`run_speed_benchmark` as plain text."""
    blocks = []
    s = result['settings']
    titles = {'paper_budget': 'Paper-budget plans (AGWO_3 corrected, search + verification)',
              'speedups': 'Vectorized vs scalar'}
    for name, (header, rows) in speed_rows(result).items():
        title = titles.get(name, f'Sweep: {SWEEP_TITLES.get(name, name)} '
                                 f"({s['max_iter']} iterations, {s['repeat']} plans per point)")
        widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]

        def line(cells, widths=widths):
            return '  '.join([str(cells[0]).ljust(widths[0])]
                             + [str(c).rjust(w) for c, w in zip(cells[1:], widths[1:])]).rstrip()

        blocks.append('\n'.join([title, line(header), '-' * len(line(header))]
                                + [line(r) for r in rows]))
    m = result['machine']
    blocks.append(f"machine: {m['start']['cpu']}, {m['start']['cpu_count']} cores; load average "
                  f"{m['start']['loadavg_1_5_15']} at start, {m['end_loadavg_1_5_15']} at end; "
                  f"peak RSS {result['max_rss_mb']:.0f} MB; {result['runtime_s']:.0f} s")
    return '\n\n'.join(blocks)


def plot_speed(result, outdir):
    """
    Draw plan time and time per iteration against every swept parameter.

    Parameters
    ----------
    result : dict
        Output of :func:`run_speed_benchmark`.
    outdir : str or pathlib.Path
        Output directory, created if missing.

    Returns
    -------
    list of pathlib.Path
        ``speed_sweeps.png``.

    """
    from pathlib import Path

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(11, 7.5))
    FigureCanvasAgg(fig)
    sweeps = result['sweeps']
    for k, name in enumerate(('pop_size', 'n_waypoints', 'threats', 'dem_size')):
        ax = fig.add_subplot(2, 2, k + 1)
        pts = sweeps[name]
        x = [p['value'] for p in pts]
        ax.plot(x, [1e3 * p['plan_median_s'] for p in pts], 'o-', label='plan (ms)')
        ax.plot(x, [p['iter_median_us'] / 1e3 if p['iter_median_us'] else math.nan
                    for p in pts], 's--', label='per iteration (ms)')
        ax.plot(x, [p['plan_peak_mb'] for p in pts], '^:', label='peak memory (MB)')
        ax.set_xscale('log' if min(x) > 0 else 'symlog')
        ax.set_xticks(x)
        ax.set_xticklabels([str(v) for v in x])
        ax.minorticks_off()
        ax.set_yscale('log')
        ax.set_xlabel(SWEEP_TITLES[name])
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize='small')
    fig.suptitle(f"AGWO_3 plans, {result['settings']['max_iter']} iterations "
                 '(paper scenario; DEM sweep: synthetic 20 x 20 km)')
    fig.tight_layout()
    path = out / 'speed_sweeps.png'
    fig.savefig(path, dpi=110)
    return [path]
