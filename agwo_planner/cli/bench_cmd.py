# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ``agwo bench`` subcommand group.

``agwo bench functions`` runs the F1-F23 suite (Tables 2-4), ``agwo bench plan`` the
path-planning comparison (Table 5, Figures 7-9; ``--suite maps`` the map suite of
increasing difficulty, old against new default planner) and ``agwo bench speed`` the
timing and memory benchmark.

``--executor`` says where the runs of ``functions`` and ``plan`` go: a local process
pool (``process``, the default, ``--workers`` processes) or the workers of a Dask
distributed cluster (``tcp://HOST:PORT``, the scheduler's address), through
``distributed``'s :class:`concurrent.futures.Executor`.  Every run's seed depends only
on the run, never on the worker, so both give the same records.

Heavy imports (the runner, matplotlib, tqdm, distributed) happen only when a benchmark
runs, so that ``agwo --help`` stays fast.
"""

import contextlib
import json
import math
import os
import sys
from urllib.parse import urlsplit

#: What ``--executor`` accepts (its help and the message of a bad value).
EXECUTORS = ("'process' (a local process pool of --workers processes, the default) or a "
             'Dask scheduler address tcp://HOST:PORT (dask://HOST:PORT means the same)')
#: URL schemes of a Dask scheduler address; both mean Dask's TCP transport.
DASK_SCHEMES = ('tcp', 'dask')
#: Seconds to wait for the scheduler to answer (and for it to have a worker).
DEFAULT_EXECUTOR_TIMEOUT_S = 10.0
DASK_INSTALL = "pip install 'agwo_planner[dask]' (or pip install 'dask[distributed]')"
_WORKERS_WITH_DASK = ('--workers sizes the local process pool; with --executor {address} the '
                      "cluster's workers run the tasks (dask worker --nworkers N)")


def add_parser(subparsers):
    """
    Register ``bench`` (with its ``functions`` subcommand) on ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommand registry of the ``agwo`` parser.

    Returns
    -------
    argparse.ArgumentParser
        The ``bench`` parser (other benchmark subcommands may be added to it).

    """
    bench = subparsers.add_parser('bench', help='run benchmarks',
                                  description='Run optimizer benchmarks.')
    bench_sub = bench.add_subparsers(dest='bench_command', metavar='BENCHMARK')
    bench_sub.required = True
    fun = bench_sub.add_parser(
        'functions', help='the F1-F23 suite (paper Tables 2-4, Figure 6)',
        description='Run every selected algorithm on every selected benchmark function '
                    'and print mean and std over the runs, like Tables 2-4 of the paper.')
    fun.add_argument('--runs', type=int, default=20,
                     help='independent runs per cell (default %(default)s)')
    fun.add_argument('--pop', type=int, default=30, help='population size (default %(default)s)')
    fun.add_argument('--iters', type=int, default=500,
                     help='iterations per run (default %(default)s)')
    fun.add_argument('--algorithms', default=None,
                     help='comma-separated registry names (e.g. gwo,agwo3); '
                          'default: every registered algorithm')
    fun.add_argument('--functions', default='all',
                     help="comma-separated names and ranges, e.g. F1,F14-F19, or 'all' (default)")
    fun.add_argument('--preset', choices=('paper', 'corrected'), default='corrected',
                     help='paper = the published MATLAB code with its defects '
                          '(default %(default)s)')
    fun.add_argument('--shifted', action='store_true',
                     help='use shifted functions f(x - o) (exposes origin bias)')
    fun.add_argument('--seed', type=int, default=0, help='base seed >= 0 (default %(default)s)')
    _add_executor(fun)
    fun.add_argument('--json', metavar='FILE', default=None,
                     help='write settings and records as JSON to FILE')
    fun.add_argument('--plot', metavar='DIR', default=None,
                     help='write mean convergence plots (PNG) into DIR')
    fun.add_argument('--no-progress', action='store_true', help='hide the progress bar')
    fun.set_defaults(func=run_functions)
    _add_plan_parser(bench_sub)
    _add_speed_parser(bench_sub)
    return bench


def _add_executor(parser):
    parser.add_argument('--executor', default='process', metavar='EXECUTOR',
                        help=f'where the runs go: {EXECUTORS}')
    parser.add_argument('--executor-timeout', type=float, default=DEFAULT_EXECUTOR_TIMEOUT_S,
                        metavar='SECONDS',
                        help='seconds to wait for a Dask scheduler and its first worker '
                             '(default %(default)s)')
    parser.add_argument('--workers', type=int, default=None,
                        help='processes of the local pool (default: os.cpu_count()); a Dask '
                             "cluster's workers are started with the cluster")


def _add_common(parser, workers=True):
    if workers:
        _add_executor(parser)
    parser.add_argument('--json', metavar='FILE', default=None,
                        help='write settings and records as JSON to FILE')
    parser.add_argument('--plot', metavar='DIR', default=None,
                        help='write the figures (PNG) into DIR')
    parser.add_argument('--no-progress', action='store_true', help='hide the progress bar')


def _add_plan_parser(bench_sub):
    plan = bench_sub.add_parser(
        'plan', help='path planning: AGWO vs MFO, PSO, GWO, EO, DE, CMA-ES (paper Table 5)',
        description='Plan every scenario with every selected algorithm from one shared '
                    'initial population per run, at the same budget, and print fitness '
                    '(of the verified path), success rate, runtime and a Wilcoxon rank-sum '
                    'test against AGWO_3 (corrected), like Table 5 of the paper.')
    plan.add_argument('--scenarios', default='paper,christmas',
                      help='comma-separated packaged names or YAML files (default '
                           '%(default)s; christmas needs AGWO_DATA_DIR)')
    plan.add_argument('--algorithms', default=None,
                      help='comma-separated names (default: agwo3,mfo,pso,gwo,eo,de,cmaes)')
    plan.add_argument('--runs', type=int, default=10,
                      help='independent runs per scenario (default %(default)s)')
    plan.add_argument('--preset', choices=('paper', 'corrected', 'both'), default='both',
                      help='preset of the GWO family (default %(default)s)')
    plan.add_argument('--pop', type=int, default=30, help='population size (default %(default)s)')
    plan.add_argument('--iters', type=int, default=500,
                      help='iterations per plan (default %(default)s)')
    plan.add_argument('--waypoints', type=int, default=None,
                      help="free waypoints of the encoding (default: the scenario's)")
    plan.add_argument('--seed', type=int, default=0, help='base seed >= 0 (default %(default)s)')
    plan.add_argument('--suite', choices=('maps', 'all'), default=None,
                      help='run the map suite instead of --scenarios: the old default '
                           '(AGWO_3, no seeding), the new default (route-seeded) and the '
                           'peers (--algorithms, default pso,gwo,de,cmaes) on 23 generated '
                           "occupancy and elevation maps ('all': plus paper and christmas)")
    plan.add_argument('--maps', default=None,
                      help='with --suite: comma-separated map names instead of the whole suite')
    plan.add_argument('--map-seed', type=int, default=0,
                      help='seed of the generated maps (default %(default)s)')
    _add_common(plan)
    plan.set_defaults(func=run_plan)


def _add_speed_parser(bench_sub):
    speed = bench_sub.add_parser(
        'speed', help='time per iteration and per plan, memory, vectorized/scalar speed-ups',
        description='Time the planner against population size, waypoints, threats and DEM '
                    'size, measure peak memory, the paper-budget plan time and the speed-up '
                    'of the vectorized AGWO_3 and of the numba path cost over Python loops.')
    speed.add_argument('--quick', action='store_true',
                       help='small sweeps and few repeats (seconds; for smoke tests)')
    speed.add_argument('--repeat', type=int, default=None,
                       help='timed plans per configuration (default 5, quick 2)')
    speed.add_argument('--dem-sizes', default=None,
                       help='comma-separated DEM sides in nodes (default 256,1024,2048,4096)')
    speed.add_argument('--pop-sizes', default=None,
                       help='comma-separated population sizes (default 10,30,100,300)')
    speed.add_argument('--waypoints', default=None,
                       help='comma-separated waypoint counts (default 4,8,16,32)')
    speed.add_argument('--threats', default=None,
                       help='comma-separated threat counts (default 0,7,30,100)')
    speed.add_argument('--iters', type=int, default=None,
                       help='iterations per swept plan (default 500, quick 50)')
    _add_common(speed, workers=False)
    speed.set_defaults(func=run_speed)


def _check_output_paths(args):
    from agwo_planner.cli.main import check_output_dir, check_output_file

    if args.json is not None:
        check_output_file(args.json, '--json')
    if args.plot is not None:
        check_output_dir(args.plot, '--plot')


def _check_executor_args(args):
    """Validate the output paths, ``--executor``, ``--executor-timeout`` and ``--workers``."""
    _check_output_paths(args)
    address = parse_executor(args.executor)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f'--workers must be >= 1, got {args.workers}')
    if address is not None and args.workers is not None:
        raise ValueError(_WORKERS_WITH_DASK.format(address=address))
    timeout = args.executor_timeout
    if not (math.isfinite(timeout) and timeout > 0):
        raise ValueError(f'--executor-timeout must be a positive number of seconds, '
                         f'got {timeout}')


def parse_executor(text):
    """
    Return the Dask scheduler address that ``--executor`` names, None for the process pool.

    Parameters
    ----------
    text : str
        ``process`` or ``tcp://HOST:PORT`` / ``dask://HOST:PORT`` (scheme case-insensitive;
        an IPv6 host in brackets).

    Returns
    -------
    str or None
        ``tcp://HOST:PORT``, or None for ``process``.

    Raises
    ------
    ValueError
        On any other value, or an address without a host or a port in 1-65535.

    """
    value = str(text).strip()
    if value.lower() == 'process':
        return None
    scheme, sep, rest = value.partition('://')
    if not (sep and scheme.lower() in DASK_SCHEMES):
        raise ValueError(f'--executor must be {EXECUTORS}, got {text!r}')
    parts = urlsplit(f'tcp://{rest}')
    try:
        port = parts.port
    except ValueError:                      # not a number, or out of 0-65535
        port = None
    extra = parts.path or parts.query or parts.fragment or parts.username is not None
    if not parts.hostname or not port or extra:
        raise ValueError(f'--executor {text!r}: a Dask scheduler address is tcp://HOST:PORT '
                         '(a host name or IP address and a port in 1-65535, nothing after '
                         'it), e.g. tcp://127.0.0.1:8786')
    return f'tcp://{parts.netloc}'


@contextlib.contextmanager
def open_executor(spec, workers=None, timeout_s=DEFAULT_EXECUTOR_TIMEOUT_S):
    """
    Open the executor that ``--executor`` names and close it (and its client) afterwards.

    Parameters
    ----------
    spec : str
        ``process`` or a Dask scheduler address (see :func:`parse_executor`).
    workers : int, optional
        Processes of the local pool (default ``os.cpu_count()``); must be None with Dask.
    timeout_s : float
        Seconds to wait for the scheduler to answer and for its first worker.

    Yields
    ------
    tuple
        ``(executor, info)``: a :class:`concurrent.futures.Executor` and a JSON-ready dict
        (``kind`` ``process`` or ``dask``, ``workers``; for Dask also ``address`` and
        ``threads``).

    Raises
    ------
    ValueError
        On a bad ``spec``, when ``distributed`` is not installed, when the scheduler does
        not answer or has no worker within ``timeout_s``, or when a worker lacks
        agwo_planner (or has another version of it).

    """
    address = parse_executor(spec)
    if address is None:
        from concurrent.futures import ProcessPoolExecutor

        count = workers or os.cpu_count() or 1
        with ProcessPoolExecutor(max_workers=count) as pool:
            yield pool, {'kind': 'process', 'workers': count}
        return
    if workers is not None:
        raise ValueError(_WORKERS_WITH_DASK.format(address=address))
    try:
        from distributed import Client
    except ImportError:
        raise ValueError(f'--executor {address} needs Dask distributed, which is not '
                         f'installed: {DASK_INSTALL}') from None
    try:
        _handshake(address, timeout_s)
        client = Client(address, timeout=timeout_s, set_as_default=False)
    except OSError as exc:                  # refused, silent, unresolvable (TimeoutError)
        raise ValueError(f'cannot reach the Dask scheduler at {address} within '
                         f'{timeout_s:g} s (--executor-timeout): {exc}') from None
    with client:
        yield client.get_executor(pure=False), _cluster_info(client, address, timeout_s)


def _handshake(address, timeout_s):
    """
    Connect to ``address`` and complete Dask's handshake within ``timeout_s`` seconds.

    ``Client(timeout=...)`` bounds the TCP connect but not the handshake after it
    (dask/distributed#7698), so a port that accepts and never answers (not a scheduler)
    would hang it; this probe is bounded as a whole.

    Raises
    ------
    OSError
        When nothing answers (``TimeoutError`` when no handshake came in time).

    """
    import asyncio

    from distributed.comm import connect

    async def probe():
        comm = await connect(address, timeout=timeout_s)
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(probe(), timeout_s))
    except asyncio.TimeoutError:            # not an OSError before Python 3.11
        raise TimeoutError('no Dask handshake') from None


def _cluster_info(client, address, timeout_s):
    """Wait for a worker, check that every worker has this agwo_planner; describe them."""
    from pkgutil import resolve_name

    from agwo_planner import __version__ as mine

    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        raise ValueError(f'the Dask scheduler at {address} has no worker after {timeout_s:g} s '
                         f'(--executor-timeout); start some: dask worker {address}') from None
    try:                                    # imports agwo_planner on every worker
        theirs = client.run(resolve_name, 'agwo_planner:__version__')
    except ImportError:
        raise ValueError(f'a worker of the Dask cluster at {address} cannot import '
                         'agwo_planner: install it on every worker (pip install '
                         "'agwo_planner[dask]')") from None
    other = sorted({v for v in theirs.values() if v != mine})
    if other:
        raise ValueError(f'workers of the Dask cluster at {address} run agwo_planner '
                         f'{", ".join(other)}, this command {mine}: install one version')
    threads = client.nthreads()
    return {'kind': 'dask', 'address': address, 'workers': len(threads),
            'threads': int(sum(threads.values()))}


def _where(info):
    """Return ``'on 2 worker(s)'`` or the Dask cluster's address, workers and threads."""
    if info['kind'] == 'dask':
        return (f"on the Dask cluster at {info['address']} ({info['workers']} worker(s), "
                f"{info['threads']} thread(s))")
    return f"on {info['workers']} worker(s)"


def run_functions(args):
    """
    Run ``agwo bench functions`` and return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.

    Returns
    -------
    int
        0 on success.

    Raises
    ------
    ValueError
        On bad input (reported by ``main`` with exit code 2).

    """
    from agwo_planner.bench.functions import (format_table, plot_convergence,
                                              run_function_benchmark)

    _check_executor_args(args)
    with open_executor(args.executor, args.workers, args.executor_timeout) as (executor, info):
        result = run_function_benchmark(
            args.algorithms, args.functions, runs=args.runs, pop_size=args.pop,
            max_iter=args.iters, preset=args.preset, shifted=args.shifted, seed=args.seed,
            executor=executor, progress=not args.no_progress)
    print(format_table(result))
    print(f'runtime {result.runtime_s:.1f} s {_where(info)}')
    if args.json is not None:
        _write_json(args.json, {**result.to_dict(), 'executor': info})
    if args.plot is not None:
        paths = plot_convergence(result, args.plot)
        print(f'wrote {len(paths)} plot(s) to {args.plot}', file=sys.stderr)
    return 0


def _write_json(path, data):
    with open(path, 'w', encoding='utf-8') as fh:
        json.dump(data, fh, indent=1)
        fh.write('\n')
    print(f'wrote {path}', file=sys.stderr)


def run_plan(args):
    """
    Run ``agwo bench plan`` and return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.

    Returns
    -------
    int
        0 on success.

    Raises
    ------
    ValueError
        On bad input (reported by ``main`` with exit code 2).

    """
    from agwo_planner.bench.planning import (format_plan_table, plot_plan_figures,
                                             run_plan_benchmark)

    _check_executor_args(args)
    if args.suite is not None or args.maps is not None:
        return _run_suite(args)
    overrides = {} if args.waypoints is None else {'n_waypoints': args.waypoints}
    with open_executor(args.executor, args.workers, args.executor_timeout) as (executor, info):
        result = run_plan_benchmark(
            args.scenarios, args.algorithms, runs=args.runs, preset=args.preset,
            pop_size=args.pop, max_iter=args.iters, seed=args.seed, executor=executor,
            progress=not args.no_progress, **overrides)
    print(format_plan_table(result))
    load = result.machine['start']['loadavg_1_5_15']
    print(f'runtime {result.runtime_s:.1f} s {_where(info)}; load average at start '
          f'{load}, at end {result.machine["end_loadavg_1_5_15"]}')
    if args.json is not None:
        _write_json(args.json, {**result.to_dict(), 'executor': info})
    if args.plot is not None:
        paths = plot_plan_figures(result, args.plot)
        print(f'wrote {len(paths)} plot(s) to {args.plot}', file=sys.stderr)
    return 0


def _run_suite(args):
    """Run ``agwo bench plan --suite``: the map suite, its tables and targets."""
    from agwo_planner.bench.planning import format_suite_table, run_map_suite, SUITE_PEERS

    if args.plot is not None:
        raise ValueError('--plot is not available with --suite (the tables and --json are)')
    if args.waypoints is not None:
        raise ValueError('--waypoints is not available with --suite (each map sets its own)')
    if args.preset != 'both':
        raise ValueError('--preset is not available with --suite (the suite runs the '
                         'corrected presets)')
    selection = args.maps if args.maps is not None else (args.suite or 'maps')
    peers = SUITE_PEERS if args.algorithms is None else args.algorithms
    with open_executor(args.executor, args.workers, args.executor_timeout) as (executor, info):
        result = run_map_suite(selection, peers, runs=args.runs, pop_size=args.pop,
                               max_iter=args.iters, seed=args.seed, map_seed=args.map_seed,
                               executor=executor, progress=not args.no_progress)
    print(format_suite_table(result))
    print(f'runtime {result.runtime_s:.1f} s {_where(info)}; load average at start '
          f"{result.machine['start']['loadavg_1_5_15']}, at end "
          f"{result.machine['end_loadavg_1_5_15']}")
    if args.json is not None:
        _write_json(args.json, {**result.to_dict(), 'executor': info})
    return 0


def _int_list(option, text):
    if text is None:
        return None
    try:
        values = [int(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise ValueError(f'{option} must be comma-separated integers, got {text!r}') from None
    if not values:
        raise ValueError(f'{option} selects nothing')
    return values


def run_speed(args):
    """
    Run ``agwo bench speed`` and return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.

    Returns
    -------
    int
        0 on success.

    Raises
    ------
    ValueError
        On bad input (reported by ``main`` with exit code 2).

    """
    from agwo_planner.bench.speed import format_speed_tables, plot_speed, run_speed_benchmark

    _check_output_paths(args)
    result = run_speed_benchmark(
        quick=args.quick, repeat=args.repeat, max_iter=args.iters,
        dem_sizes=_int_list('--dem-sizes', args.dem_sizes),
        pop_sizes=_int_list('--pop-sizes', args.pop_sizes),
        waypoints=_int_list('--waypoints', args.waypoints),
        threats=_int_list('--threats', args.threats), progress=not args.no_progress)
    print(format_speed_tables(result))
    if args.json is not None:
        _write_json(args.json, result)
    if args.plot is not None:
        paths = plot_speed(result, args.plot)
        print(f'wrote {len(paths)} plot(s) to {args.plot}', file=sys.stderr)
    return 0
