# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
``agwo plan``: plan one path from a scenario file or a DEM raster.

Exit codes: 0 a verified path was found, 1 no safe path was found, 2 bad input.
"""

import json
import math
from pathlib import Path
import sys

EXIT_OK = 0
EXIT_NO_PATH = 1
EXIT_BAD_INPUT = 2
#: Height above the terrain of an end point given without an altitude (the ROS node's
#: ``default_altitude_agl_m`` default; a test keeps them equal).
DEFAULT_AGL_M = 100.0
# PlannerConfig field <- argparse destination of the route-stage flags (agwo demo has none)
_ROUTE_FLAGS = (('seeding', 'seeding'), ('n_routes', 'routes'), ('route_cells', 'route_cells'),
                ('polish', 'polish'), ('polish_nfev', 'polish_nfev'))


def add_parser(subparsers):
    """
    Register ``agwo plan``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``agwo`` subcommand registry.

    """
    parser = subparsers.add_parser(
        'plan', help='plan a verified 3-D path',
        description='Plan a verified 3-D path with AGWO (or another registered optimizer) on '
                    'a scenario file (default: the embedded paper scenario) or a DEM raster.')
    add_plan_arguments(parser)
    parser.set_defaults(func=run_plan)


def add_plan_arguments(parser):
    """
    Add the options shared by ``agwo plan`` and ``agwo demo``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser to extend.

    """
    source = parser.add_argument_group('problem')
    source.add_argument('--scenario', metavar='FILE|NAME',
                        help='scenario YAML, or a packaged scenario name: paper, christmas '
                             '(default: paper, the embedded paper scenario)')
    source.add_argument('--dem', metavar='RASTER',
                        help='plan on a DEM raster (GeoTIFF ...) instead of a scenario; a '
                             'relative name not found here is looked up in AGWO_DATA_DIR and '
                             "a source checkout's ../shared/data")
    source.add_argument('--start', metavar='X,Y[,Z]',
                        help='start in map metres, Z the altitude in the map frame (above the '
                             "DEM's datum, not above the ground); without Z: --agl above the "
                             "terrain (default: the scenario's start)")
    source.add_argument('--goal', metavar='X,Y[,Z]',
                        help="goal in map metres, like --start (default: the scenario's)")
    source.add_argument('--start-geo', metavar='LAT,LON[,ALT]',
                        help='start in WGS84 degrees and metres (georeferenced rasters), e.g. '
                             '-10.5044,105.6152,230; without ALT: --agl above the terrain')
    source.add_argument('--goal-geo', metavar='LAT,LON[,ALT]', help='goal in WGS84')
    source.add_argument('--agl', type=float, default=DEFAULT_AGL_M, metavar='M',
                        help='height above the terrain of a start or goal given without an '
                             f"altitude (default {DEFAULT_AGL_M:g} m, as the ROS node's "
                             'default_altitude_agl_m for a z = 0 goal)')
    source.add_argument('--h-min', type=float, default=0.0,
                        help='minimum flight altitude H_min added to the DEM (eq. 1), metres '
                             '(default 0; with --dem only)')
    opt = parser.add_argument_group('optimizer')
    # the defaults below are PlannerConfig's (test_cli_plan checks them); the planner
    # itself is imported only when a plan runs, to keep 'agwo --help' fast
    opt.add_argument('--algorithm', help='registered optimizer (default agwo2r; a scenario '
                     'file may name its own)')
    opt.add_argument('--preset', choices=('corrected', 'paper'),
                     help='GWO-family preset (default corrected; paper = the published code '
                          'with its defects)')
    opt.add_argument('--seed', type=int, help='random seed (default: drawn and reported)')
    opt.add_argument('--iters', type=int,
                     help="iterations (default: the scenario's, else 500 as in the paper)")
    opt.add_argument('--pop', type=int,
                     help="population size (default: the scenario's, else 30 as in the paper)")
    opt.add_argument('--waypoints', type=int,
                     help='free waypoints of the encoding (default: from the route shape, '
                          '4-32; 8 with --seeding none)')
    opt.add_argument('--encoding', choices=('auto', 'stations', 'free3d'),
                     help='path encoding (default auto: stations, or free3d '
                          'when the route turns back)')
    opt.add_argument('--seeding', choices=('route', 'none'),
                     help='population start (default route: corridors of the '
                          'route stage; none: the unseeded method of the paper)')
    opt.add_argument('--routes', type=int, metavar='N',
                     help='corridors of the route stage (default 3)')
    opt.add_argument('--route-cells', type=int, metavar='N',
                     help='largest coarse grid of the route stage in cells (default '
                          '40000, at most 1000000)')
    opt.add_argument('--polish', choices=('auto', 'cmaes', 'powell', 'off'),
                     help='local polish of the best candidate (default auto: '
                          'cmaes, a batched local CMA-ES, with route seeding, off without)')
    opt.add_argument('--polish-nfev', type=int, metavar='N',
                     help='evaluation budget of the polish (default 2000)')
    opt.add_argument('--time-budget', type=float, metavar='S',
                     help='wall-clock budget in seconds (default: none, the iterations bound '
                          'the run)')
    out = parser.add_argument_group('output')
    out.add_argument('--json', metavar='FILE',
                     help='write the PlanResult as JSON (default: none)')
    out.add_argument('--plot', metavar='DIR',
                     help='write 3-D, top-view, altitude-profile and convergence PNGs (paper '
                          'Figs. 7-9) into DIR (default: none)')
    out.add_argument('--quiet', action='store_true', help='print nothing but errors')


def parse_point(text, name, counts=(2, 3)):
    """
    Return the comma-separated floats of ``text``: ``'a,b'`` or ``'a,b,c'``.

    Parameters
    ----------
    text : str
        Comma-separated numbers.
    name : str
        Option name for the error message.
    counts : tuple of int
        How many numbers are allowed (default: two, the altitude left out, or three).

    Returns
    -------
    tuple of float
        The numbers.

    Raises
    ------
    ValueError
        If the text is not finite numbers of an allowed count.

    """
    try:
        values = tuple(float(v) for v in text.split(','))
    except ValueError:
        values = ()
    if len(values) not in counts or not all(math.isfinite(v) for v in values):
        forms = ' or '.join('"' + ','.join('abcd'[:n]) + '"' for n in counts)
        words = ' or '.join(str(n) for n in counts).replace('2', 'two').replace('3', 'three')
        raise ValueError(f'{name} must be {words} finite numbers {forms}, got {text!r}')
    return values


def load_problem(args):
    """
    Return ``(environment, start, goal, planner options, description)`` from the arguments.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options.

    Returns
    -------
    tuple
        Environment, start, goal, planner options (dict) and a JSON-ready description
        of the problem source (so the plan can be re-verified later).

    Raises
    ------
    ValueError
        On conflicting or invalid options, or a bad scenario/raster.

    """
    from agwo_planner.env.scenario import load_scenario
    from agwo_planner.limits import MAX_ABS_M

    if args.scenario and args.dem:
        raise ValueError('give either --scenario or --dem, not both')
    if not (math.isfinite(args.h_min) and 0.0 <= args.h_min <= MAX_ABS_M):
        raise ValueError(f'--h-min must be within [0, {MAX_ABS_M:g}] m, got {args.h_min}')
    georef = None
    if args.dem:
        from agwo_planner.env.raster import load_raster

        dem = resolve_data_file(args.dem)
        raster = load_raster(dem)
        env = raster.environment(h_min=args.h_min, name=Path(dem).stem)
        georef = raster.georef
        start = goal = None
        options = {}
        source = {'dem': str(Path(dem).resolve()), 'h_min': args.h_min}
    else:
        path = resolve_scenario(args.scenario)
        scenario = load_scenario(path)
        env, start, goal = scenario.environment, scenario.start, scenario.goal
        georef = scenario.georef
        options = dict(scenario.planner_options)
        source = {'scenario': str(Path(path).resolve())}
    agl = getattr(args, 'agl', DEFAULT_AGL_M)
    if not (math.isfinite(agl) and 0.0 <= agl <= MAX_ABS_M):
        raise ValueError(f'--agl must be within [0, {MAX_ABS_M:g}] m, got {agl}')
    start = _end_point(args.start, args.start_geo, start, georef, 'start', env, agl)
    goal = _end_point(args.goal, args.goal_geo, goal, georef, 'goal', env, agl)
    for key, value in (('algorithm', args.algorithm), ('preset', args.preset),
                       ('seed', args.seed), ('max_iter', args.iters), ('pop_size', args.pop),
                       ('n_waypoints', args.waypoints), ('encoding', args.encoding),
                       ('time_budget_s', args.time_budget)) + tuple(
            (field, getattr(args, flag, None)) for field, flag in _ROUTE_FLAGS):
        if value is not None:
            options[key] = value
    return env, start, goal, options, source


def resolve_data_file(name):
    """
    Return ``name`` if it is a file, else the first folder of ``AGWO_DATA_DIR`` holding it.

    Parameters
    ----------
    name : str
        A raster file name (``--dem``), absolute or relative.

    Returns
    -------
    str
        The file to read (``name`` itself when it is nowhere else, so that the raster
        reader reports it missing).

    """
    import os

    try:
        if Path(name).is_file() or Path(name).is_absolute():
            return name
        for folder in os.environ.get('AGWO_DATA_DIR', '').split(os.pathsep):
            if folder and (Path(folder) / name).is_file():
                return str(Path(folder) / name)
    except OSError:              # e.g. a name too long for the file system: the reader says so
        pass
    return name


def resolve_scenario(name):
    """
    Return the scenario file for ``--scenario``: a file, else a packaged scenario name.

    Parameters
    ----------
    name : str or None
        A file name, or ``paper`` / ``christmas`` (with or without ``.yaml``); None is
        the paper scenario.

    Returns
    -------
    pathlib.Path
        The file to load.

    Raises
    ------
    ValueError
        If ``name`` is neither an existing file nor a packaged scenario.

    """
    from agwo_planner.env.scenario import packaged_scenario_path

    if name is None:
        return packaged_scenario_path('paper')
    if Path(name).is_file() or Path(name).parent != Path('.'):
        return Path(name)
    try:
        return packaged_scenario_path(name)
    except ValueError:
        raise ValueError(f'--scenario: no file {name!r} and no packaged scenario of that '
                         'name (packaged: christmas, paper)') from None


def _end_point(local, geo, default, georef, role, env, agl):
    if local and geo:
        raise ValueError(f'give either --{role} or --{role}-geo, not both')
    if local:
        point = parse_point(local, f'--{role}')
        name = f'--{role}'
    elif geo:
        if georef is None:
            raise ValueError(f'--{role}-geo needs a georeferenced raster (--dem or a raster '
                             'scenario)')
        values = parse_point(geo, f'--{role}-geo')
        x, y = georef.geo_to_local(*values[:2])
        point = (float(x), float(y)) + values[2:]
        name = f'--{role}-geo'
    if local or geo:
        if len(point) == 3:
            return point
        try:    # no altitude given: --agl above the terrain, the ROS node's z = 0 rule
            return point + (env.altitude_above_terrain(point[0], point[1], agl),)
        except ValueError as exc:
            raise ValueError(f'{name}: {exc}') from None
    if default is None:
        raise ValueError(f'--{role} (or --{role}-geo) is required with --dem')
    return tuple(float(v) for v in default)


def plan_to_json(result, env, start, goal, config, source):
    """
    Return the JSON document of ``agwo plan --json`` (read by ``agwo mission``).

    Parameters
    ----------
    result : PlanResult
        The plan.
    env : Environment
        Its environment.
    start, goal : tuple
        End points in map metres.
    config : PlannerConfig
        Settings used.
    source : dict
        Where the environment came from (``scenario`` or ``dem`` path).

    Returns
    -------
    dict
        JSON-ready document.

    """
    from dataclasses import asdict

    doc = result.to_dict()
    origin = None
    if env.origin is not None:
        lat, lon, alt = env.origin
        origin = {'lat': float(lat), 'lon': float(lon), 'alt': float(alt)}
    doc.update({'frame': 'map', 'origin': origin, 'environment': source,
                'scenario': env.name, 'start': [float(v) for v in start],
                'goal': [float(v) for v in goal], 'd_t_min': config.d_t_min,
                'd_t_max': config.d_t_max, 'limits': asdict(config.limits),
                'config': asdict(config)})
    return doc


def print_summary(result, env, out=None):
    """
    Print the cost breakdown and the verification of a plan.

    Parameters
    ----------
    result : PlanResult
        The plan.
    env : Environment
        Its environment.
    out : file, optional
        Where to print (default: standard output).

    """
    out = sys.stdout if out is None else out
    head = f'{env.name}: {result.algorithm} ({result.preset}), seed {result.seed}'
    print(head, file=out)
    if result.success:
        c = result.cost
        print(f'  fitness {c["total"]:.4f} = fuel {c["fuel"]:.4f} + threat {c["threat"]:.4f}'
              f' (penalty {c["penalty"]:.1f})', file=out)
        print(f'  length {result.length_m / 1000:.3f} km, min clearance '
              f'{result.min_clearance_m:.1f} m, verified on {result.verification["samples"]} '
              f'samples ({result.verification["spacing_m"]:.1f} m apart)', file=out)
    else:
        print(f'  NO SAFE PATH ({result.code}): {result.reason}', file=out)
    print(f'  {result.nit} iterations, {result.nfev} evaluations, '
          f'{result.runtime_s * 1000:.1f} ms', file=out)


def write_plots(result, env, folder, d_t_max=None, *, start=None, goal=None, d_t_min=10.0):
    """
    Write the 3-D view, top view, altitude profile and convergence curve of a plan.

    A failed plan is drawn as one: start and goal marked, no path, the code and
    reason in the titles.

    Parameters
    ----------
    result : PlanResult
        The plan.
    env : Environment
        Its environment.
    folder : str or pathlib.Path
        Output folder.
    d_t_max : float, optional
        Draw cone influence radii and the threat exposure with this band.
    start, goal : array_like, optional
        End points (needed to draw a failed plan; default the path's ends).
    d_t_min : float
        The clearance band of the altitude profile.

    Returns
    -------
    list of pathlib.Path
        The files written.

    """
    from agwo_planner.planning import plots

    folder = Path(folder)
    label = f'{result.algorithm.upper()} ({result.preset})'
    paths = {label: result.path} if len(result.path) else {}
    failed = None if result.success else f'NO SAFE PATH ({result.code}): {result.reason}'
    km = max(env.extent[1] - env.extent[0], env.extent[3] - env.extent[2]) > 8000
    ends = {'start': start, 'goal': goal, 'failed': failed}
    files = [plots.plot_3d(env, paths, folder / 'plan_3d.png', title=env.name, km=km, **ends),
             plots.plot_top(env, paths, folder / 'plan_top.png', title=env.name, km=km,
                            d_t_max=d_t_max, **ends)]
    if len(result.path) >= 2 or (start is not None and goal is not None):
        files.append(plots.plot_profile(env, result.path, folder / 'plan_profile.png',
                                        d_t_min=d_t_min, d_t_max=d_t_max,
                                        title=f'{env.name}: altitude profile ({label})',
                                        km=km, **ends))
    if len(result.history):
        files.append(plots.plot_convergence({label: result.history},
                                            folder / 'plan_convergence.png', log='auto',
                                            title=f'{env.name}: convergence'))
    return files


def run_plan(args):
    """
    Execute ``agwo plan``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options.

    Returns
    -------
    int
        0 success, 1 no safe path, 2 bad input.

    """
    from agwo_planner.cli.main import check_output_dir, check_output_file
    from agwo_planner.limits import check_plan_request
    from agwo_planner.planning.planner import plan, PlannerConfig

    if args.json:
        check_output_file(args.json, '--json')      # outputs checked before any work
    if args.plot:
        check_output_dir(args.plot, '--plot')
    env, start, goal, options, source = load_problem(args)
    config = PlannerConfig.from_dict(options)
    # plan() checks this too, but after its end-point codes: here absurd inputs are bad
    # input (exit 2) before they could become a GOAL_OUTSIDE_MAP (exit 1)
    check_plan_request(env, start, goal, config)
    result = plan(env, start, goal, config)
    if not args.quiet:
        print_summary(result, env)
    if args.json:
        doc = plan_to_json(result, env, start, goal, config, source)
        Path(args.json).write_text(json.dumps(doc, indent=1), encoding='utf-8')
        if not args.quiet:
            print(f'  wrote {args.json}')
    if args.plot:
        for file in write_plots(result, env, args.plot, config.d_t_max, start=start,
                                goal=goal, d_t_min=config.d_t_min):
            if not args.quiet:
                print(f'  wrote {file}')
    return EXIT_OK if result.success else EXIT_NO_PATH
