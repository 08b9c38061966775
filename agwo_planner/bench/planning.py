# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The path-planning benchmark: the paper's Table 5 and Figures 7-9 (``agwo bench plan``).

Every (scenario, algorithm, preset, run) is one task on a
:class:`concurrent.futures.Executor`.  A task plans with
:func:`agwo_planner.planning.planner.plan` at the paper's budget (30 agents x 500
iterations = 15 000 evaluations of the same :class:`~agwo_planner.planning.cost.PathCost`),
so every algorithm, including the reference optimizers DE and CMA-ES of
:mod:`agwo_planner.bench.optimizers`, gets the same cost, budget, repair round and
dense verification.

Seeds and the shared start.  Run ``r`` of scenario ``s`` uses
``SeedSequence(seed, spawn_key=(crc32(s), r))``; its first child draws the initial
population (uniform in the search box of the encoding), which every algorithm and
preset of that run receives as ``init_pop``; its second child gives the optimizer seed,
also shared (common random numbers, so the comparison is paired).  Seeds depend only on
``(seed, scenario name, run)``, not on the selection.

Fitness.  A run that returns a verified path has the fitness ``cost['total']``
(fuel + threat, eqs. 4-9, no penalty).  The runner verifies the returned path once more
with :func:`~agwo_planner.planning.verify.verify_path` and refuses (``RuntimeError``) if a
"successful" plan does not pass.  A failed run has no fitness: it is counted as a failure
with its code; mean, std, best and worst are over successful runs only.

Test.  Each algorithm is compared with AGWO_3 (corrected) by the two-sided Wilcoxon
rank-sum test (:func:`scipy.stats.mannwhitneyu`) over runs; a failed run ranks behind
every successful one (it is not given a fitness, only a rank).
"""

from concurrent.futures import as_completed, ProcessPoolExecutor
from dataclasses import dataclass, field
import functools
import math
import os
from pathlib import Path
import sys
import time
from typing import Optional
import zlib

from agwo_planner.bench.common import json_safe, machine_info
from agwo_planner.bench.optimizers import BENCH_ALGORITHMS, bench_algorithms
from agwo_planner.optim.base import check_int, uniform_population
from agwo_planner.optim.registry import canonical_name, REGISTRY
from agwo_planner.planning.encoding import DEFAULT_WAYPOINTS, PathEncoding, sample_spline
from agwo_planner.planning.planner import plan, PlannerConfig
from agwo_planner.planning.verify import verify_path
import numpy as np

#: The algorithms of the paper's Table 5 plus the two reference optimizers, in table order.
DEFAULT_ALGORITHMS = ('agwo3', 'mfo', 'pso', 'gwo', 'eo', 'de', 'cmaes')
DEFAULT_SCENARIOS = ('paper', 'christmas')
PRESET_CHOICES = ('corrected', 'paper', 'both')
REFERENCE = ('agwo3', 'corrected')
SEEDINGS = ('none', 'route')
#: Planner options a scenario may set that the benchmark replaces or drops.
_DROPPED_OPTIONS = ('algorithm', 'preset', 'seed', 'time_budget_s', 'max_nfev')


# ---------------------------------------------------------------------------------------
# Selection
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Entry:
    """
    One column of the benchmark: an algorithm with a preset.

    Attributes
    ----------
    algorithm : str
        Registry name (``de`` and ``cmaes`` included).
    preset : str
        ``corrected`` or ``paper`` for the GWO family, ``'-'`` for the others.
    seeding : str
        ``none`` (the optimizer alone, from the shared initial population) or ``route``
        (the route-seeded planner: route stage, corridor seeds, polish).

    """

    algorithm: str
    preset: str
    seeding: str = 'none'

    @property
    def key(self):
        """Return ``algorithm/preset`` (``+route`` when route-seeded), the id in records."""
        return f'{self.algorithm}/{self.preset}' + ('' if self.seeding == 'none' else
                                                    f'+{self.seeding}')

    @property
    def label(self):
        """Return the printed name (``AGWO_3 (corrected)``, ``PSO``)."""
        with bench_algorithms():
            title = REGISTRY[self.algorithm].title
        text = title if self.preset == '-' else f'{title} ({self.preset})'
        return text if self.seeding == 'none' else f'{text} {self.seeding}-seeded'


def parse_entries(algorithms=None, preset='both'):
    """
    Return the benchmark entries for ``algorithms`` and ``preset``.

    Parameters
    ----------
    algorithms : None, str or iterable of str
        Registry names or ``de``/``cmaes``, each optionally with ``+route`` (the
        route-seeded planner); None selects :data:`DEFAULT_ALGORITHMS`.
    preset : str
        ``corrected``, ``paper`` or ``both`` (GWO-family algorithms only; the others
        have no preset and appear once; ``both`` gives a route-seeded entry its
        corrected preset only).

    Returns
    -------
    list of Entry
        In the order given, a GWO-family algorithm with ``both`` as corrected then paper.

    Raises
    ------
    ValueError
        On an unknown algorithm or preset, or an empty selection.

    """
    if preset not in PRESET_CHOICES:
        raise ValueError(f'preset must be one of {PRESET_CHOICES}, got {preset!r}')
    if algorithms is None:
        algorithms = DEFAULT_ALGORITHMS
    if isinstance(algorithms, str):
        algorithms = algorithms.split(',')
    entries = []
    with bench_algorithms():
        for name in algorithms:
            name, _, seeding = str(name).strip().partition('+')
            if not name:
                continue
            seeding = seeding or 'none'
            if seeding not in SEEDINGS:
                raise ValueError(f'algorithm suffix must be +route (route-seeded), got '
                                 f'{name}+{seeding}')
            key = canonical_name(name)
            if REGISTRY[key].has_presets and seeding != 'none' and preset == 'both':
                presets = ('corrected',)             # the route-seeded planner is a product
            elif REGISTRY[key].has_presets:
                presets = ('corrected', 'paper') if preset == 'both' else (preset,)
            else:
                presets = ('-',)
            entries.extend(Entry(key, p, seeding) for p in presets)
    entries = list(dict.fromkeys(entries))
    if not entries:
        raise ValueError('algorithms selects nothing; available: '
                         f'{", ".join(sorted(REGISTRY) + list(BENCH_ALGORITHMS))}')
    return entries


def resolve_scenario(spec):
    """
    Return the scenario file of ``spec``: a packaged name (``paper``) or a YAML path.

    Parameters
    ----------
    spec : str or os.PathLike
        Scenario name or file.

    Returns
    -------
    str
        Absolute path of the file.

    Raises
    ------
    ValueError
        If it is neither a packaged scenario nor an existing file.

    """
    from agwo_planner.env.scenario import packaged_scenario_path

    text = os.fspath(spec)
    path = Path(text).expanduser()
    if path.suffix in ('.yaml', '.yml') and path.is_file():
        return str(path.resolve())
    if path.suffix in ('.yaml', '.yml') and (os.sep in text or '/' in text):
        raise ValueError(f'scenarios: file {text!r} does not exist')
    try:
        return str(packaged_scenario_path(text))
    except ValueError:
        raise ValueError(f'scenarios: {text!r} is neither a packaged scenario (paper, '
                         'christmas) nor a YAML file') from None


@functools.lru_cache(maxsize=8)
def cached_scenario(path):
    """Return the scenario of file ``path``, loaded once per process."""
    from agwo_planner.env.scenario import load_scenario

    return load_scenario(path)


def base_config(scenario, pop_size=30, max_iter=500, **overrides):
    """
    Return the scenario's planner settings at the benchmark budget.

    Parameters
    ----------
    scenario : Scenario
        The loaded scenario.
    pop_size : int
        Agents per iteration (paper: 30).
    max_iter : int
        Iterations (paper: 500).
    **overrides
        Further :class:`PlannerConfig` fields (``n_waypoints`` ...).

    Returns
    -------
    PlannerConfig
        The scenario's weights, distances, limits and encoding; no time or evaluation
        budget (the budget is ``pop_size * max_iter``), no seed; unseeded (the optimizer
        alone, as the paper plans) unless ``overrides`` set ``seeding``.

    """
    options = {k: v for k, v in scenario.planner_options.items() if k not in _DROPPED_OPTIONS}
    options.update(pop_size=pop_size, max_iter=max_iter, **overrides)
    config = PlannerConfig.from_dict(options)
    return config if 'seeding' in overrides else with_seeding(config, 'none')


def search_encoding(env, start, goal, config):
    """
    Return the encoding whose box the planner gives the optimizer.

    It mirrors :func:`~agwo_planner.planning.planner.plan`: waypoint altitudes from the
    lowest terrain plus ``d_t_min`` to the highest terrain plus ``d_t_max`` plus
    ``z_margin_m`` (at least the end points' altitudes), capped by the ceiling.

    Parameters
    ----------
    env : Environment
        The environment.
    start, goal : array_like
        End points.
    config : PlannerConfig
        Settings (encoding, waypoints, distances, ceiling).

    Returns
    -------
    PathEncoding
        The encoding; ``bounds`` is the search box ``(n_dim, 2)``.

    Raises
    ------
    ValueError
        If the ceiling leaves no altitude range.

    """
    start = np.asarray(start, dtype=float).reshape(3)
    goal = np.asarray(goal, dtype=float).reshape(3)
    heights = env.terrain.heights
    z_low = float(heights.min()) + config.d_t_min
    z_high = max(float(heights.max()) + config.d_t_max + config.z_margin_m, start[2], goal[2])
    if config.ceiling_m is not None:
        z_high = min(z_high, config.ceiling_m)
    kind = getattr(config, 'resolved_encoding', config.encoding)
    n_waypoints = DEFAULT_WAYPOINTS if config.n_waypoints is None else config.n_waypoints
    return PathEncoding.build(kind, start, goal, n_waypoints, env.extent,
                              (z_low, z_high), margin=0.0)


def search_bounds(env, start, goal, config):
    """
    Return the search box of :func:`search_encoding` (to draw a shared ``init_pop``).

    Parameters
    ----------
    env : Environment
        The environment.
    start, goal : array_like
        End points.
    config : PlannerConfig
        Settings.

    Returns
    -------
    numpy.ndarray
        Bounds ``(n_dim, 2)``.

    """
    return search_encoding(env, start, goal, config).bounds


def run_seed_sequence(seed, scenario_name, run):
    """
    Return the seed sequence of run ``run`` on ``scenario_name``.

    Parameters
    ----------
    seed : int
        Base seed.
    scenario_name : str
        Scenario name.
    run : int
        Run index.

    Returns
    -------
    numpy.random.SeedSequence
        ``SeedSequence(seed, spawn_key=(crc32(scenario_name), run))``.

    """
    return np.random.SeedSequence(seed, spawn_key=(zlib.crc32(scenario_name.encode()), run))


def with_seeding(config, seeding):
    """
    Return ``config`` with the planner's ``seeding`` set explicitly.

    Parameters
    ----------
    config : PlannerConfig
        Settings.
    seeding : str
        ``none`` or ``route``.

    Returns
    -------
    PlannerConfig
        The settings; the peers and the old default run with ``seeding='none'`` whatever
        the planner's default is.

    Raises
    ------
    ValueError
        On an unknown seeding.

    """
    if seeding not in SEEDINGS:
        raise ValueError(f'seeding must be one of {SEEDINGS}, got {seeding!r}')
    return config.replace(seeding=seeding)


def optimizer_seed(seed, scenario_name, run):
    """
    Return the optimizer seed of run ``run`` on ``scenario_name`` (shared by every entry).

    Parameters
    ----------
    seed : int
        Base seed.
    scenario_name : str
        Scenario name.
    run : int
        Run index.

    Returns
    -------
    int
        The seed :func:`run_start` returns with the initial population.

    """
    return int(run_seed_sequence(seed, scenario_name, run).spawn(2)[1].generate_state(1)[0])


def run_start(seed, scenario_name, run, bounds, pop_size):
    """
    Return the shared initial population and optimizer seed of one run.

    Parameters
    ----------
    seed : int
        Base seed.
    scenario_name : str
        Scenario name.
    run : int
        Run index.
    bounds : numpy.ndarray
        Search box ``(n_dim, 2)``.
    pop_size : int
        Population size.

    Returns
    -------
    tuple
        ``(init_pop (pop_size, n_dim), optimizer_seed int)``.

    """
    pop_seq, _ = run_seed_sequence(seed, scenario_name, run).spawn(2)
    init_pop = uniform_population(np.random.default_rng(pop_seq), np.asarray(bounds), pop_size)
    return init_pop, optimizer_seed(seed, scenario_name, run)


# ---------------------------------------------------------------------------------------
# Tasks
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlanTask:
    """
    One (scenario, entry, run): a picklable unit of work.

    Attributes
    ----------
    scenario : str
        Scenario file.
    scenario_name : str
        Its name (used for the seeds).
    algorithm : str
        Registry name.
    preset : str
        ``corrected``, ``paper`` or ``'-'``.
    run : int
        Run index.
    seed : int
        Base seed.
    pop_size : int
        Population size.
    max_iter : int
        Iterations.
    overrides : tuple
        Extra :class:`PlannerConfig` fields as ``(name, value)`` pairs.
    seeding : str
        ``none`` or ``route`` (see :class:`Entry`).
    map_seed : int, optional
        Set for a map of :mod:`agwo_planner.bench.maps`: ``scenario`` is then the map's
        name and the map is generated with this seed.

    """

    scenario: str
    scenario_name: str
    algorithm: str
    preset: str
    run: int
    seed: int
    pop_size: int
    max_iter: int
    overrides: tuple = ()
    seeding: str = 'none'
    map_seed: Optional[int] = None


_WARM = set()


def _warm_up(env, start, goal, config):
    """Run a 2-iteration plan once per process and algorithm (imports, JIT) before timing."""
    key = (config.algorithm, id(env))
    if key in _WARM:
        return
    plan(env, start, goal, config.replace(max_iter=2, seed=0, repair_rounds=0))
    _WARM.add(key)


def _problem(task):
    """Return ``(env, start, goal, base config)`` of a task's scenario or map."""
    if task.map_seed is not None:
        from agwo_planner.bench.maps import get_map

        m = get_map(task.scenario, task.map_seed)
        config = m.config(pop_size=task.pop_size, max_iter=task.max_iter,
                          **dict(task.overrides))
        return m.env, m.start, m.goal, config
    scenario = cached_scenario(task.scenario)
    config = base_config(scenario, task.pop_size, task.max_iter, **dict(task.overrides))
    return scenario.environment, scenario.start, scenario.goal, config


def execute_plan_task(task):
    """
    Plan one run and check its result (top-level, so that process pools can pickle it).

    An unseeded entry starts from the run's shared initial population; a route-seeded one
    builds its own from the corridors (its encoding depends on the route) and shares only
    the optimizer seed.

    Parameters
    ----------
    task : PlanTask
        The task.

    Returns
    -------
    dict
        The run record: ``success``, ``fitness`` (None on failure), ``runtime_s``,
        ``nfev``, ``nit``, ``code``, ``reason``, ``repair_rounds_used``, ``fuel``,
        ``threat``, ``length_m``, ``min_clearance_m``, ``knots`` (spline knots of the
        path, None on failure), ``history`` (best-so-far search objective of the first
        round, one value per iteration), ``route`` (route-stage statistics, empty
        unseeded) and the task's fields.

    Raises
    ------
    RuntimeError
        If a plan reports success for a path that fails the dense verification.

    """
    env, start, goal, config = _problem(task)
    with bench_algorithms():
        config = with_seeding(config, task.seeding)
        opt_seed = optimizer_seed(task.seed, task.scenario_name, task.run)
        init_pop = None
        if task.seeding == 'none':
            bounds = search_bounds(env, start, goal, config)
            init_pop, _ = run_start(task.seed, task.scenario_name, task.run, bounds,
                                    task.pop_size)
        preset = 'corrected' if task.preset == '-' else task.preset
        config = config.replace(algorithm=task.algorithm, preset=preset, seed=opt_seed)
        _warm_up(env, start, goal, config)
        result = plan(env, start, goal, config, init_pop=init_pop)
    record = {'scenario': task.scenario_name, 'algorithm': task.algorithm,
              'preset': task.preset, 'seeding': task.seeding, 'run': task.run,
              'success': bool(result.success),
              'fitness': None, 'runtime_s': float(result.runtime_s), 'nfev': int(result.nfev),
              'nit': int(result.nit), 'code': result.code, 'reason': result.reason,
              'repair_rounds_used': result.verification.get('repair_rounds_used'),
              'fuel': None, 'threat': None, 'length_m': None, 'min_clearance_m': None,
              'knots': None, 'verified': False, 'seed': opt_seed,
              'route': dict(getattr(result, 'route', None) or {}),
              'history': _padded(result.history, task.max_iter)}
    if result.success:
        report = verify_path(env, result.path, d_t_min=config.d_t_min, limits=config.limits,
                             turn_vertices=result.waypoints)
        ends_ok = (np.allclose(result.path[0], start, atol=1e-6)
                   and np.allclose(result.path[-1], goal, atol=1e-6))
        if not report.ok or not ends_ok:
            raise RuntimeError(
                f'{task.algorithm} ({task.preset}) run {task.run} on {task.scenario_name} '
                f'reported success for a path that fails verification: '
                f'{report.reason if not report.ok else "it does not join start and goal"}')
        fitness = float(result.cost['total'])
        if not math.isfinite(fitness):
            raise RuntimeError(f'{task.algorithm} run {task.run}: non-finite fitness {fitness}')
        record.update(fitness=fitness, fuel=float(result.cost['fuel']),
                      threat=float(result.cost['threat']), length_m=float(report.length_m),
                      min_clearance_m=float(report.min_clearance_m),
                      knots=np.asarray(result.waypoints, dtype=float).tolist(), verified=True)
    return record


def _padded(history, n):
    """Return the first ``n`` values of a convergence curve, padded with its last (or NaN)."""
    h = np.asarray(history, dtype=float)[:n]
    if h.size == n:
        return h
    fill = h[-1] if h.size else math.nan
    return np.concatenate([h, np.full(n - h.size, fill)])


# ---------------------------------------------------------------------------------------
# Statistics
# ---------------------------------------------------------------------------------------
def rank_sum_test(values, reference):
    """
    Return the two-sided Wilcoxon rank-sum (Mann-Whitney U) test of two samples of runs.

    Parameters
    ----------
    values, reference : sequence of float or None
        Fitness per run; None (a failed run) ranks behind every number.

    Returns
    -------
    dict
        ``p`` (None if undefined, e.g. all values tied), ``U`` and ``n``/``n_ref``.

    """
    from scipy.stats import mannwhitneyu

    def ranked(vals):
        return np.array([math.inf if v is None else float(v) for v in vals])

    a, b = ranked(values), ranked(reference)
    out = {'p': None, 'U': None, 'n': int(a.size), 'n_ref': int(b.size)}
    if a.size == 0 or b.size == 0:
        return out
    if np.all(np.concatenate([a, b]) == a[0]):
        return out
    # finite stand-in for failures so that ties among them are handled as ties
    top = np.max(np.abs(np.concatenate([a, b])[np.isfinite(np.concatenate([a, b]))]),
                 initial=1.0)
    a = np.where(np.isfinite(a), a, 10.0 * top + 1.0)
    b = np.where(np.isfinite(b), b, 10.0 * top + 1.0)
    res = mannwhitneyu(a, b, alternative='two-sided')
    out.update(p=float(res.pvalue), U=float(res.statistic))
    return out


def verdict(test, alpha=0.05):
    """Return better/worse/similar: U below n m / 2 means the first sample ranks lower."""
    if test['p'] is None or test['p'] >= alpha:
        return 'similar'
    return 'better' if test['U'] < 0.5 * test['n'] * test['n_ref'] else 'worse'


def _stats(runs):
    values = [r['fitness'] for r in runs if r['success']]
    vals = np.asarray(values, dtype=float)
    times = np.asarray([r['runtime_s'] for r in runs], dtype=float)
    codes = {}
    for r in runs:
        if not r['success']:
            codes[r['code']] = codes.get(r['code'], 0) + 1
    out = {
        'runs': len(runs), 'successes': int(vals.size),
        'success_rate': float(vals.size / len(runs)) if runs else 0.0,
        'mean': float(vals.mean()) if vals.size else None,
        'std': float(vals.std(ddof=1)) if vals.size > 1 else (0.0 if vals.size else None),
        'median': float(np.median(vals)) if vals.size else None,
        'best': float(vals.min()) if vals.size else None,
        'worst': float(vals.max()) if vals.size else None,
        'runtime_mean_s': float(times.mean()), 'runtime_std_s': float(times.std(ddof=1))
        if times.size > 1 else 0.0,
        'nfev_mean': float(np.mean([r['nfev'] for r in runs])),
        'repair_runs': int(sum(1 for r in runs if r['repair_rounds_used'])),
        'failures': codes,
    }
    return out


# ---------------------------------------------------------------------------------------
# Runner
# ---------------------------------------------------------------------------------------
@dataclass
class PlanBenchmarkResult:
    """
    Outcome of :func:`run_plan_benchmark`.

    Attributes
    ----------
    records : list of dict
        One JSON-ready record per (scenario, entry), scenarios outer: ``scenario``,
        ``algorithm``, ``preset``, ``label``, the statistics of the successful runs
        (``mean``, ``std``, ``median``, ``best``, ``worst``), ``success_rate``,
        ``runtime_mean_s``, ``nfev_mean``, ``failures`` (code -> count), the rank-sum
        test against AGWO_3 (corrected) (``test``: ``p``, ``U``; ``verdict``),
        ``values``/``runtimes``/``codes`` per run, ``curve_mean`` (mean best-so-far search
        objective per iteration over all runs) and the best run's ``best_knots``.
    runs : list of dict
        Every run record of :func:`execute_plan_task` (without histories).
    settings : dict
        The arguments of the run.
    runtime_s : float
        Wall-clock time of the whole benchmark.
    machine : dict
        :func:`~agwo_planner.bench.common.machine_info` at the start and the load at the end.

    """

    records: list
    runs: list = field(repr=False)
    settings: dict = field(default_factory=dict)
    runtime_s: float = 0.0
    machine: dict = field(default_factory=dict)

    def record(self, scenario, algorithm, preset='-', seeding='none'):
        """Return the record of ``algorithm``/``preset`` on ``scenario`` (KeyError if absent)."""
        with bench_algorithms():
            key = canonical_name(algorithm)
        for rec in self.records:
            if rec['scenario'] == scenario and rec['algorithm'] == key and \
                    rec['preset'] == preset and rec.get('seeding', 'none') == seeding:
                return rec
        raise KeyError((scenario, algorithm, preset, seeding))

    def to_dict(self):
        """Return a JSON-serialisable dict (settings, machine, records, runs)."""
        return json_safe({'benchmark': 'plan', 'settings': self.settings,
                          'runtime_s': self.runtime_s, 'machine': self.machine,
                          'records': self.records, 'runs': self.runs})


def _execute(tasks, executor, progress, desc='bench plan'):
    """Run ``tasks`` on ``executor``; return ``{task: record}`` (cancel the rest on error)."""
    from tqdm import tqdm

    results, futures = {}, {}
    try:
        futures = {executor.submit(execute_plan_task, task): task for task in tasks}
        with tqdm(total=len(tasks), desc=desc, unit='plan', file=sys.stderr,
                  disable=not progress) as bar:
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                bar.update(1)
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    return results


def run_plan_benchmark(scenarios=DEFAULT_SCENARIOS, algorithms=None, *, runs=10,
                       preset='both', pop_size=30, max_iter=500, seed=0, executor=None,
                       progress=True, **overrides):
    """
    Run the Table 5 experiment: ``runs`` plans of every entry on every scenario.

    Parameters
    ----------
    scenarios : str or sequence of str
        Packaged names or YAML files (``'paper,christmas'`` or a list).
    algorithms : None, str or iterable of str
        Algorithms (default :data:`DEFAULT_ALGORITHMS`).
    runs : int
        Independent runs (seeds) per scenario.
    preset : str
        ``corrected``, ``paper`` or ``both`` for the GWO family.
    pop_size : int
        Agents per iteration (paper: 30).
    max_iter : int
        Iterations (paper: 500).
    seed : int
        Base seed (>= 0).
    executor : concurrent.futures.Executor, optional
        Where tasks run; default a ``ProcessPoolExecutor`` with ``os.cpu_count()``
        workers, shut down at the end.  A given executor is left running.
    progress : bool
        Show a tqdm progress bar on stderr.
    **overrides
        Further :class:`PlannerConfig` fields for every plan (``n_waypoints`` ...).

    Returns
    -------
    PlanBenchmarkResult
        Records, runs, settings, runtime and machine load.

    Raises
    ------
    ValueError
        On an unknown scenario, algorithm or preset, or invalid sizes.

    """
    runs = check_int('runs', runs, 1)
    pop_size = check_int('pop_size', pop_size, 5)
    max_iter = check_int('max_iter', max_iter, 1)
    seed = check_int('seed', seed, 0)
    entries = parse_entries(algorithms, preset)
    if isinstance(scenarios, (str, os.PathLike)):
        scenarios = str(scenarios).split(',')
    files = [resolve_scenario(s) for s in scenarios if str(s).strip()]
    if not files:
        raise ValueError('scenarios selects nothing')
    loaded = [cached_scenario(f) for f in files]          # fail fast on a bad file
    names = [sc.name for sc in loaded]
    if len(set(names)) != len(names):
        raise ValueError(f'scenarios must have distinct names, got {names}')
    for sc in loaded:                                     # fail fast on bad overrides
        base_config(sc, pop_size, max_iter, **overrides)
    extra = tuple(sorted(overrides.items()))
    tasks = [PlanTask(f, sc.name, e.algorithm, e.preset, r, seed, pop_size, max_iter, extra,
                      e.seeding)
             for f, sc in zip(files, loaded) for r in range(runs) for e in entries]
    settings = {'scenarios': names, 'scenario_files': files,
                'entries': [e.key for e in entries], 'runs': runs, 'preset': preset,
                'pop_size': pop_size, 'max_iter': max_iter, 'budget_nfev': pop_size * max_iter,
                'seed': seed, 'overrides': dict(overrides), 'reference': '/'.join(REFERENCE)}
    machine = {'start': machine_info()}
    t0 = time.perf_counter()
    own = executor is None
    if own:
        executor = ProcessPoolExecutor(max_workers=max(1, min(os.cpu_count() or 1, len(tasks))))
    try:
        results = _execute(tasks, executor, progress)
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    runtime = time.perf_counter() - t0
    machine['end_loadavg_1_5_15'] = machine_info()['loadavg_1_5_15']
    records, all_runs = [], []
    for sc in loaded:
        by_entry = {e: [results[t] for t in tasks
                        if t.scenario_name == sc.name and (t.algorithm, t.preset, t.seeding)
                        == (e.algorithm, e.preset, e.seeding)] for e in entries}
        ref_entry = Entry(*REFERENCE)
        ref_values = ([r['fitness'] for r in by_entry[ref_entry]]
                      if ref_entry in by_entry else None)
        for e in entries:
            mine = sorted(by_entry[e], key=lambda r: r['run'])
            rec = {'scenario': sc.name, 'algorithm': e.algorithm, 'preset': e.preset,
                   'seeding': e.seeding, 'key': e.key, 'label': e.label, **_stats(mine)}
            values = [r['fitness'] for r in mine]
            rec['values'] = values
            rec['runtimes'] = [r['runtime_s'] for r in mine]
            rec['codes'] = [r['code'] for r in mine]
            if ref_values is not None and e != ref_entry:
                rec['test'] = rank_sum_test(values, ref_values)
                rec['verdict'] = verdict(rec['test'])
            else:
                rec['test'] = None
                rec['verdict'] = 'reference' if e == ref_entry else None
            curves = np.array([r['history'] for r in mine])
            rec['curve_mean'] = curves.mean(axis=0).tolist()
            rec['curve_median'] = np.median(curves, axis=0).tolist()
            ok = [r for r in mine if r['success']]
            best = min(ok, key=lambda r: r['fitness']) if ok else None
            rec['best_run'] = None if best is None else best['run']
            rec['best_knots'] = None if best is None else best['knots']
            rec['all_verified'] = all(r['verified'] for r in ok)
            records.append(rec)
            all_runs.extend({k: v for k, v in r.items() if k != 'history'} for r in mine)
    return PlanBenchmarkResult(records, all_runs, settings, runtime, machine)


# ---------------------------------------------------------------------------------------
# Presentation
# ---------------------------------------------------------------------------------------
def _fmt(value, digits=4):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    return f'{value:.{digits}f}'


def _fmt_p(p):
    if p is None:
        return '-'
    return f'{p:.2e}' if p < 1e-3 else f'{p:.3f}'


def table_rows(records, scenario):
    """
    Return the Table 5 summary of one scenario as a header and rows of strings.

    Parameters
    ----------
    records : list of dict
        Records of :func:`run_plan_benchmark` (or its JSON).
    scenario : str
        Scenario name.

    Returns
    -------
    tuple
        ``(header, rows)``.

    """
    header = ['Algorithm', 'Success', 'Mean', 'Std', 'Best', 'Worst', 'Median',
              'Runtime (s)', 'p vs AGWO_3 (corr.)', 'Verdict']
    rows = []
    for rec in records:
        if rec['scenario'] != scenario:
            continue
        test = rec.get('test') or {}
        rows.append([rec['label'], f"{rec['successes']}/{rec['runs']}", _fmt(rec['mean']),
                     _fmt(rec['std']), _fmt(rec['best']), _fmt(rec['worst']),
                     _fmt(rec['median']), _fmt(rec['runtime_mean_s'], 3),
                     _fmt_p(test.get('p')), rec.get('verdict') or '-'])
    return header, rows


def format_plan_table(result):
    """
    Format the records as one Table 5 per scenario (plain text).

    Parameters
    ----------
    result : PlanBenchmarkResult or dict
        The result or its JSON dict.

    Returns
    -------
    str
        The tables, separated by blank lines.

    """
    data = result.to_dict() if isinstance(result, PlanBenchmarkResult) else result
    s = data['settings']
    blocks = []
    for name in s['scenarios']:
        header, rows = table_rows(data['records'], name)
        widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]

        def line(cells, widths=widths):
            left = str(cells[0]).ljust(widths[0])
            return '  '.join([left] + [str(c).rjust(w) for c, w in
                                       zip(cells[1:], widths[1:])]).rstrip()

        caption = (f"scenario {name}: {s['runs']} runs, pop {s['pop_size']}, "
                   f"{s['max_iter']} iterations ({s['budget_nfev']} evaluations), seed "
                   f"{s['seed']}; fitness = fuel + threat of the verified path")
        fails = [f"{rec['label']}: {', '.join(f'{k} x{v}' for k, v in rec['failures'].items())}"
                 for rec in data['records'] if rec['scenario'] == name and rec['failures']]
        block = [caption, line(header), '-' * len(line(header))] + [line(r) for r in rows]
        if fails:
            block.append('failures: ' + '; '.join(fails))
        blocks.append('\n'.join(block))
    return '\n\n'.join(blocks)


def best_paths(data, scenario, env):
    """
    Return ``{label: dense path}`` of the best verified run of every entry on ``scenario``.

    Parameters
    ----------
    data : dict
        JSON dict of a :class:`PlanBenchmarkResult`.
    scenario : str
        Scenario name.
    env : Environment
        Its environment (for the sample spacing).

    Returns
    -------
    dict
        Label -> ``(m, 3)`` path; entries without a successful run are left out.

    """
    out = {}
    for rec in data['records']:
        if rec['scenario'] == scenario and rec.get('best_knots') is not None:
            out[rec['label']] = sample_spline(np.asarray(rec['best_knots']),
                                              0.5 * env.terrain.cell_size)
    return out


def plot_plan_figures(result, outdir, prefix='plan'):
    """
    Draw Figures 7-9 for every scenario: best paths in 3-D and top view, mean convergence.

    Parameters
    ----------
    result : PlanBenchmarkResult or dict
        The result or its JSON dict (``scenario_files`` locate the scenarios).
    outdir : str or pathlib.Path
        Output directory, created if missing.
    prefix : str
        File name prefix.

    Returns
    -------
    list of pathlib.Path
        ``<prefix>_<scenario>_3d.png``, ``_top.png`` and ``_convergence.png`` per scenario.

    """
    from agwo_planner.planning.plots import plot_3d, plot_convergence, plot_top

    data = result.to_dict() if isinstance(result, PlanBenchmarkResult) else result
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    s = data['settings']
    for name, file in zip(s['scenarios'], s['scenario_files']):
        if not Path(file).is_file():               # JSON from another machine: by name
            file = resolve_scenario(name)
        scenario = cached_scenario(file)
        env = scenario.environment
        paths = best_paths(data, name, env)
        budget = f"{s['pop_size']} x {s['max_iter']}"
        written.append(plot_3d(env, paths, out / f'{prefix}_{name}_3d.png',
                               title=f'Best verified path per algorithm, {name} ({budget})'))
        written.append(plot_top(env, paths, out / f'{prefix}_{name}_top.png',
                                title=f'Best verified paths, top view, {name}',
                                d_t_max=scenario.d_t_max))
        curves = {rec['label']: np.asarray(rec['curve_mean'], dtype=float)
                  for rec in data['records'] if rec['scenario'] == name}
        written.append(plot_convergence(
            curves, out / f'{prefix}_{name}_convergence.png', log=True,
            title=f"Mean best-so-far search objective over {s['runs']} runs, {name}"))
    return written


# ---------------------------------------------------------------------------------------
# The map suite (``agwo bench plan --suite maps``)
# ---------------------------------------------------------------------------------------
#: The peers of the map suite (unseeded, from the shared initial population).
SUITE_PEERS = ('pso', 'gwo', 'de', 'cmaes')
#: Old default (the paper's unseeded AGWO_3, corrected) and new default of the planner: the
#: algorithm, preset and seeding of ``PlannerConfig()`` (route-seeded since issue 10).
OLD_DEFAULT = Entry('agwo3', 'corrected', 'none')
NEW_DEFAULT = Entry(PlannerConfig.algorithm, PlannerConfig.preset,
                    getattr(PlannerConfig, 'seeding', 'none'))
#: Targets of issue 10, printed (not asserted).
TARGET_LENGTH_RATIO = 1.1
TARGET_NO_ROUTE_S = 0.05
TARGET_BEST_KNOWN_RATIO = 1.002
TARGET_TIME_RATIO = 1.0


def suite_entries(peers=SUITE_PEERS):
    """
    Return the entries of the map suite: old default, new default, then the peers.

    Parameters
    ----------
    peers : str or iterable of str
        Peer algorithms (unseeded; a GWO-family peer runs its corrected preset).

    Returns
    -------
    list of Entry
        ``[OLD_DEFAULT, NEW_DEFAULT, *peers]`` without repeats.

    """
    extra = parse_entries(peers, 'corrected') if peers else []
    return list(dict.fromkeys([OLD_DEFAULT, NEW_DEFAULT] + extra))


def _median(values):
    vals = [v for v in values if v is not None]
    return float(np.median(vals)) if vals else None


def _ratio(a, b):
    return None if a is None or b is None or not b else float(a / b)


def run_map_suite(maps='maps', peers=SUITE_PEERS, *, runs=5, pop_size=30, max_iter=500,
                  seed=0, map_seed=0, executor=None, progress=True, best_known=None):
    """
    Run the old default, the new default and the peers on every map of the suite.

    Parameters
    ----------
    maps : str or sequence of str
        Selection of :func:`agwo_planner.bench.maps.map_names` (``maps``, ``all`` =
        maps plus paper and christmas, or names).
    peers : str or iterable of str
        Peer algorithms (default :data:`SUITE_PEERS`).
    runs : int
        Runs per map and entry.
    pop_size, max_iter : int
        Budget of every plan.
    seed : int
        Base seed of the runs.
    map_seed : int
        Seed of the generated maps.
    executor : concurrent.futures.Executor, optional
        Where plans run (default a process pool over the cores, shut down at the end).
    progress : bool
        Show a progress bar.
    best_known : dict, optional
        Best-known document (default the packaged ``best_known.json``).

    Returns
    -------
    PlanBenchmarkResult
        ``records`` one per (map, entry) with ``verified``, ``median``, ``best_known``,
        ``median_over_best_known``, ``median_length_m``, ``length_over_grid_route``,
        ``no_route`` (runs answered NO_ROUTE) and ``no_route_time_s``, ``runtime_median_s``;
        ``settings['maps']`` the per-map facts (solvable, grid route length and time).

    Raises
    ------
    ValueError
        On an unknown map or algorithm, or bad sizes.

    """
    from agwo_planner.bench.maps import get_map, grid_route, load_best_known, map_names

    runs = check_int('runs', runs, 1)
    pop_size = check_int('pop_size', pop_size, 5)
    max_iter = check_int('max_iter', max_iter, 1)
    seed = check_int('seed', seed, 0)
    map_seed = check_int('map_seed', map_seed, 0)
    names = map_names(maps)
    entries = suite_entries(peers)
    known = (load_best_known() if best_known is None else best_known)['maps']
    facts = {}
    for name in names:
        m = get_map(name, map_seed)
        route = grid_route(m)
        facts[name] = {**m.summary(), 'grid_route_ok': bool(route.ok),
                       'grid_route_m': float(route.lengths[0]) if route.ok else None,
                       'grid_route_time_s': float(route.runtime_s),
                       'best_known': (known.get(name) or {}).get('fitness')}
        if route.ok != m.solvable:
            raise RuntimeError(f'map {name}: the route stage says {route.code} but the map is '
                               f'built {"solvable" if m.solvable else "unsolvable"}')
    tasks = [PlanTask(n, n, e.algorithm, e.preset, r, seed, pop_size, max_iter, (),
                      e.seeding, map_seed)
             for n in names for r in range(runs) for e in entries]
    machine = {'start': machine_info()}
    t0 = time.perf_counter()
    own = executor is None
    if own:
        executor = ProcessPoolExecutor(max_workers=max(1, min(os.cpu_count() or 1, len(tasks))))
    try:
        results = _execute(tasks, executor, progress, desc='bench maps')
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    runtime = time.perf_counter() - t0
    machine['end_loadavg_1_5_15'] = machine_info()['loadavg_1_5_15']
    records, all_runs = [], []
    for name in names:
        f = facts[name]
        for e in entries:
            mine = sorted((results[t] for t in tasks if t.scenario_name == name and
                           (t.algorithm, t.preset, t.seeding) ==
                           (e.algorithm, e.preset, e.seeding)), key=lambda r: r['run'])
            ok = [r for r in mine if r['success']]
            no_route = [r for r in mine if r['code'] == 'NO_ROUTE']
            med = _median([r['fitness'] for r in ok])
            med_len = _median([r['length_m'] for r in ok])
            rec = {'scenario': name, 'algorithm': e.algorithm, 'preset': e.preset,
                   'seeding': e.seeding, 'key': e.key, 'label': e.label,
                   'solvable': f['solvable'], 'runs': len(mine), 'verified': len(ok),
                   'median': med, 'best': min((r['fitness'] for r in ok), default=None),
                   'best_known': f['best_known'],
                   'median_over_best_known': _ratio(med, f['best_known']),
                   'median_length_m': med_len, 'grid_route_m': f['grid_route_m'],
                   'length_over_grid_route': _ratio(med_len, f['grid_route_m']),
                   'no_route': len(no_route),
                   'no_route_time_s': _median([r['runtime_s'] for r in no_route]),
                   'runtime_median_s': _median([r['runtime_s'] for r in mine]),
                   'runtime_mean_s': float(np.mean([r['runtime_s'] for r in mine])),
                   'nfev_mean': float(np.mean([r['nfev'] for r in mine])),
                   'codes': [r['code'] for r in mine], 'values': [r['fitness'] for r in mine],
                   'runtimes': [r['runtime_s'] for r in mine],
                   'all_verified': all(r['verified'] for r in ok)}
            best_run = min(ok, key=lambda r: r['fitness']) if ok else None
            rec['best_knots'] = None if best_run is None else best_run['knots']
            records.append(rec)
            all_runs.extend({k: v for k, v in r.items() if k != 'history'} for r in mine)
    settings = {'suite': maps if isinstance(maps, str) else list(maps), 'scenarios': names,
                'maps': facts, 'entries': [e.key for e in entries],
                'labels': {e.key: e.label for e in entries}, 'runs': runs,
                'pop_size': pop_size, 'max_iter': max_iter, 'budget_nfev': pop_size * max_iter,
                'seed': seed, 'map_seed': map_seed, 'old_default': OLD_DEFAULT.key,
                'new_default': NEW_DEFAULT.key}
    out = PlanBenchmarkResult(records, all_runs, settings, runtime, machine)
    out.settings['targets'] = suite_targets(out.to_dict())
    return out


def refresh_best_known(data, best_known):
    """
    Set the best-known values of a map-suite result from ``best_known`` (in place).

    Updates every map's ``best_known``, every record's ``best_known`` and
    ``median_over_best_known`` and the targets, so that a report made later uses the
    newest ``best_known.json``.

    Parameters
    ----------
    data : dict
        JSON dict of :func:`run_map_suite`.
    best_known : dict
        A best-known document (``maps``: name -> record with ``fitness``).

    Returns
    -------
    dict
        ``data``.

    """
    known = best_known['maps']
    for name, f in data['settings']['maps'].items():
        f['best_known'] = (known.get(name) or {}).get('fitness')
    for rec in data['records']:
        rec['best_known'] = data['settings']['maps'][rec['scenario']]['best_known']
        rec['median_over_best_known'] = _ratio(rec['median'], rec['best_known'])
    data['settings']['targets'] = suite_targets(data)
    return data


def suite_targets(data):
    """
    Return issue 10's targets evaluated on a map-suite result (printed, not asserted).

    Parameters
    ----------
    data : dict
        JSON dict of :func:`run_map_suite`.

    Returns
    -------
    list of dict
        ``target``, ``value`` (text), ``met`` (bool or None when not measurable).

    """
    recs = {(r['scenario'], r['key']): r for r in data['records']}
    new, old = data['settings']['new_default'], data['settings']['old_default']
    facts = data['settings']['maps']
    out = []

    def add(target, value, met):
        out.append({'target': target, 'value': value, 'met': met})

    solvable = [n for n, f in facts.items() if f['grid_route_ok'] and n in
                {s for s, _ in recs}]
    unsolvable = [n for n, f in facts.items() if not f['grid_route_ok']]
    missed = [n for n in solvable if recs[(n, new)]['verified'] < recs[(n, new)]['runs']]
    add('new default: a verified path in every run on every map with a grid route',
        f'{len(solvable) - len(missed)}/{len(solvable)} maps'
        + (f' (short: {", ".join(missed)})' if missed else ''), not missed)
    slow = [n for n in unsolvable if recs[(n, new)]['no_route'] < recs[(n, new)]['runs']
            or (recs[(n, new)]['no_route_time_s'] or math.inf) >= TARGET_NO_ROUTE_S]
    times = [recs[(n, new)]['no_route_time_s'] for n in unsolvable]
    add(f'new default: "no route" on every map without one, in < '
        f'{1e3 * TARGET_NO_ROUTE_S:.0f} ms',
        f'{len(unsolvable) - len(slow)}/{len(unsolvable)} maps, median times '
        + ', '.join('-' if t is None else f'{1e3 * t:.1f} ms' for t in times),
        not slow if unsolvable else None)
    ratios = {n: recs[(n, new)]['length_over_grid_route'] for n in solvable}
    over = [n for n, v in ratios.items() if v is None or v > TARGET_LENGTH_RATIO]
    worst = max((v for v in ratios.values() if v is not None), default=None)
    add(f'new default: median path length <= {TARGET_LENGTH_RATIO} x the grid route',
        f'{len(solvable) - len(over)}/{len(solvable)} maps, worst '
        f'{"-" if worst is None else f"{worst:.3f}"}'
        + (f' (over: {", ".join(over)})' if over else ''), not over)
    for name in ('paper', 'christmas'):
        if (name, new) not in recs:
            continue
        r = recs[(name, new)]
        ratio = r['median_over_best_known']
        add(f'{name}: median <= {TARGET_BEST_KNOWN_RATIO} x best known, all runs verified',
            f"median/best known {'-' if ratio is None else f'{ratio:.4f}'}, "
            f"{r['verified']}/{r['runs']} verified",
            None if ratio is None else bool(ratio <= TARGET_BEST_KNOWN_RATIO
                                            and r['verified'] == r['runs']))
    if ('paper', new) in recs and ('paper', old) in recs:
        a, b = recs[('paper', new)]['runtime_median_s'], recs[('paper', old)]['runtime_median_s']
        ratio = _ratio(a, b)
        add(f'paper: plan time new/old <= {TARGET_TIME_RATIO}',
            f'{a:.3f} s / {b:.3f} s = {ratio:.3f}', bool(ratio <= TARGET_TIME_RATIO))
    return out


def _cell(rec):
    text = f"{rec['verified']}/{rec['runs']}"
    if rec['median_over_best_known'] is not None:
        text += f" {rec['median_over_best_known']:.3f}"
    elif not rec['solvable']:
        text += f" NR {rec['no_route']}"
    return text


def _failures(rec):
    """Return the failure codes of a record's runs as ``CODE xk`` (NO_ROUTE where expected)."""
    counts = {}
    for code in rec['codes']:
        if code != 'OK' and not (code == 'NO_ROUTE' and not rec['solvable']):
            counts[code] = counts.get(code, 0) + 1
    return ', '.join(f'{k} x{v}' for k, v in counts.items()) or '-'


def suite_rows(data):
    """
    Return the map-suite tables as ``{name: (header, rows)}`` of strings.

    ``overview``: per map, its difficulty, grid route and best known, and per entry
    ``verified/runs`` and median / best known (``NR k``: k runs answered no route).
    ``defaults``: the old and the new default side by side (verified, median / best known,
    median length / grid route, median plan time, no-route time, failure codes).

    Parameters
    ----------
    data : dict
        JSON dict of :func:`run_map_suite`.

    Returns
    -------
    dict
        The two tables.

    """
    s = data['settings']
    recs = {(r['scenario'], r['key']): r for r in data['records']}
    labels = s['labels']
    head = ['Map', 'Diff.', 'Grid route (m)', 'Best known'] + [labels[k] for k in s['entries']]
    rows = []
    for name in s['scenarios']:
        f = s['maps'][name]
        rows.append([name, str(f['difficulty']), _fmt(f['grid_route_m'], 1)
                     if f['grid_route_ok'] else 'none', _fmt(f['best_known'], 4)]
                    + [_cell(recs[(name, k)]) for k in s['entries']])
    dhead = ['Map', 'Verified old/new', 'Median/best known old', 'new',
             'Length/grid route old', 'new', 'Plan time old (s)', 'new (s)',
             'No route new (ms)', 'Failures new']
    drows = []
    for name in s['scenarios']:
        o, n = recs[(name, s['old_default'])], recs[(name, s['new_default'])]
        drows.append([name, f"{o['verified']}/{o['runs']} / {n['verified']}/{n['runs']}",
                      _fmt(o['median_over_best_known']), _fmt(n['median_over_best_known']),
                      _fmt(o['length_over_grid_route'], 3),
                      _fmt(n['length_over_grid_route'], 3),
                      _fmt(o['runtime_median_s'], 3), _fmt(n['runtime_median_s'], 3),
                      '-' if n['no_route_time_s'] is None
                      else f"{1e3 * n['no_route_time_s']:.1f}", _failures(n)])
    return {'overview': (head, rows), 'defaults': (dhead, drows)}


def _text_table(header, rows):
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]

    def line(cells):
        left = str(cells[0]).ljust(widths[0])
        return '  '.join([left] + [str(c).rjust(w) for c, w in zip(cells[1:],
                                                                   widths[1:])]).rstrip()

    return '\n'.join([line(header), '-' * len(line(header))] + [line(r) for r in rows])


def format_suite_table(result):
    """
    Format a map-suite result as plain-text tables and the targets.

    Parameters
    ----------
    result : PlanBenchmarkResult or dict
        Of :func:`run_map_suite`, or its JSON dict.

    Returns
    -------
    str
        Caption, the two tables of :func:`suite_rows` and one line per target.

    """
    data = result.to_dict() if isinstance(result, PlanBenchmarkResult) else result
    s = data['settings']
    tables = suite_rows(data)
    caption = (f"map suite: {len(s['scenarios'])} maps, {s['runs']} runs, pop {s['pop_size']} "
               f"x {s['max_iter']} iterations, seed {s['seed']}, map seed {s['map_seed']}; "
               'cells: verified/runs and median fitness / best known (NR k: k runs answered '
               '"no route")')
    targets = '\n'.join(f"[{'met' if t['met'] else ('n/a' if t['met'] is None else 'MISSED')}]"
                        f" {t['target']}: {t['value']}" for t in s['targets'])
    return '\n\n'.join([caption, _text_table(*tables['overview']),
                        'old default (seeding none) vs new default (route-seeded):',
                        _text_table(*tables['defaults']), 'targets:\n' + targets])


def plot_suite_maps(data, filename, columns=6):
    """
    Draw every map of a suite result in top view with its grid route and the best paths.

    Parameters
    ----------
    data : dict
        JSON dict of :func:`run_map_suite`.
    filename : str or pathlib.Path
        Output PNG.
    columns : int
        Panels per row.

    Returns
    -------
    pathlib.Path
        The file written.

    """
    from agwo_planner.bench.maps import get_map, grid_route
    from agwo_planner.planning import plots  # noqa: F401  (selects the Agg backend)
    import matplotlib.pyplot as plt

    s = data['settings']
    recs = {(r['scenario'], r['key']): r for r in data['records']}
    names = s['scenarios']
    rows = int(math.ceil(len(names) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(3.0 * columns, 3.0 * rows), squeeze=False)
    for ax in axes.ravel()[len(names):]:
        ax.axis('off')
    for ax, name in zip(axes.ravel(), names):
        m = get_map(name, s['map_seed'])
        t = m.env.terrain
        xmin, xmax, ymin, ymax = t.extent
        ax.imshow(t.heights, origin='lower', extent=(xmin, xmax, ymin, ymax), cmap='terrain')
        route = grid_route(m)
        if route.ok:
            ax.plot(route.routes[0][:, 0], route.routes[0][:, 1], 'k--', lw=1.0,
                    label='grid route')
        for key, style, text in ((s['old_default'], 'r-', 'old default'),
                                 (s['new_default'], 'b-', 'new default')):
            knots = recs[(name, key)].get('best_knots')
            if knots is not None:
                path = sample_spline(np.asarray(knots), 0.5 * t.cell_size)
                ax.plot(path[:, 0], path[:, 1], style, lw=1.2, label=text)
        ax.plot(*m.start[:2], 'go', ms=5)
        ax.plot(*m.goal[:2], 'm*', ms=8)
        ax.set_title(f'{name} (d{m.difficulty})', fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    for ax in axes.ravel():
        h, lab = ax.get_legend_handles_labels()
        if len(h) > len(handles):
            handles, labels = h, lab
    fig.legend(handles, labels, loc='lower right', fontsize=9)
    fig.suptitle('Map suite: grid route (dashed) and the best verified path of the old '
                 '(red) and new (blue) default', fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    out = Path(filename)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
