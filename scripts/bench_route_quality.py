# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Old default (unseeded) against new default (route seeding) in one run; prints JSON.

For every scenario (default: the packaged paper and Christmas scenarios; the
Christmas DEM needs ``AGWO_DATA_DIR``), both configurations plan ``--runs``
seeds with the scenario's budget, limits and weights:

* ``old``: the scenario's own optimizer settings with ``seeding='none'``
  (agwo3, corrected, stations encoding, 8 waypoints: the planner before the
  route stage);
* ``new``: the product defaults of :class:`PlannerConfig` for the algorithm,
  preset, encoding, seeding and polish (the scenario's budget kept).

Reported: median fitness / best known, verified count, the median whole-plan
time of each (wall clock, and the thread's CPU time, less sensitive to the other
processes of a shared machine) with their ratios new/old (the two configurations
alternate seed by seed, so that machine load affects both alike), and the
median time of the route stage.  The best known value of the paper
scenario is 21.1475 (CMA-ES with restarts at 20x the budget and DE 30 x 10000
agree); for other scenarios it is the best verified fitness among all runs here
and ``--reference-runs`` long runs (scipy differential evolution, 30 x
``--reference-iter``, on the free3d encoding seeded with the route corridors,
verified), stated in the output.

``--maps N``: also the solvable maps of the map suite (``agwo_planner.bench.maps``,
map seed 0), N seeds each, old and new configuration alternately (the maps'
own distances and margins, 30 x 500): verified runs, median fitness / best known
(``best_known.json``) and median plan time per map, and the totals.

Extra checks (``--extras``): a 32-waypoint plan of the paper scenario, a
200 x 200 occupancy map at 0.5 m with a 5 m wall in front of the goal (path
length against the grid route's), and an enclosed goal (time of the NO_ROUTE
answer).
"""

import argparse
import json
import os
import time

from agwo_planner.bench.planning import OLD_DEFAULT
from agwo_planner.env.model import Environment, Grid
from agwo_planner.env.scenario import load_scenario, packaged_scenario_path
from agwo_planner.planning.cost import PathCost
from agwo_planner.planning.encoding import PathEncoding, sample_spline
from agwo_planner.planning.planner import plan, PlannerConfig
from agwo_planner.planning.route import find_routes
from agwo_planner.planning.verify import verify_path
import numpy as np
from scipy.optimize import differential_evolution

PAPER_BEST_KNOWN = 21.1475
_PRODUCT = ('algorithm', 'preset', 'encoding', 'seeding', 'polish', 'polish_nfev', 'n_routes',
            'seed_share', 'route_cells', 'stall_iter', 'stall_tol', 'seeded_iter_share')


def _configs(scenario, new_options):
    # the scenario's budget, limits and weights for both; the packaged scenarios name no
    # algorithm any more, so the old default is spelled out: agwo3 corrected, unseeded
    base = PlannerConfig.from_dict(dict(scenario.planner_options))
    old = base.replace(algorithm=OLD_DEFAULT.algorithm, preset=OLD_DEFAULT.preset,
                       seeding=OLD_DEFAULT.seeding, encoding='stations')
    defaults = PlannerConfig()
    new = base.replace(**{name: getattr(defaults, name) for name in _PRODUCT})
    return old, new.replace(**new_options)


def _runs(scenario, configs, runs):
    """Plan every seed with each config in turn (interleaved: machine load hits both)."""
    env = scenario.environment
    keys = ('fitness', 'success', 'time_s', 'cpu_s', 'route_s', 'nfev', 'code', 'n_waypoints')
    out = {label: {k: [] for k in keys} for label in configs}
    for seed in range(runs):
        for label, config in configs.items():
            cpu = time.thread_time()
            result = plan(env, scenario.start, scenario.goal, config.replace(seed=seed))
            row = out[label]
            row['cpu_s'].append(time.thread_time() - cpu)
            row['route_s'].append(result.route.get('runtime_s', 0.0))
            row['fitness'].append(result.cost.get('total') if result.success else None)
            row['success'].append(bool(result.success))
            row['time_s'].append(result.runtime_s)
            row['nfev'].append(result.nfev)
            row['code'].append(result.code)
            row['n_waypoints'].append(max(0, len(result.waypoints) - 2))
    return out


def _median(values):
    finite = [v for v in values if v is not None]
    # a failed run counts as worse than any success
    padded = finite + [float('inf')] * (len(values) - len(finite))
    return float(np.median(padded)) if padded else None


def _reference(scenario, config, runs, iters):
    """Best verified fitness of long differential-evolution runs (free3d, route-seeded)."""
    env = scenario.environment
    start, goal = scenario.start, scenario.goal
    z_low = float(env.terrain.heights.min()) + config.d_t_min
    z_high = float(env.terrain.heights.max()) + config.d_t_max + config.z_margin_m
    if config.ceiling_m is not None:
        z_high = min(z_high, config.ceiling_m)
    z_high = max(z_high, start[2], goal[2])
    route = find_routes(env, start, goal, top_m=z_high, d_t_min=config.d_t_min,
                        d_t_max=config.d_t_max, margin_m=config.search_margin_m,
                        weights=config.weights)
    best = None
    for n in (6, 8):
        encoding = PathEncoding.build('free3d', start, goal, n, env.extent, (z_low, z_high))
        cost = PathCost(env, encoding, config.weights, config.d_t_min, config.d_t_max,
                        n_samples=config.search_samples, search_margin_m=config.search_margin_m,
                        limits=config.limits)
        seeds = np.array([encoding.encode(r) for r in route.routes])
        for seed in range(runs):
            rng = np.random.default_rng(seed)
            lo, hi = encoding.bounds[:, 0], encoding.bounds[:, 1]
            init = lo + rng.random((30, encoding.n_dim)) * (hi - lo)
            init[:len(seeds)] = seeds
            res = differential_evolution(lambda X: cost(X.T), encoding.bounds, maxiter=iters,
                                         popsize=1, init=init, rng=seed, tol=0, polish=False,
                                         vectorized=True, updating='deferred')
            knots = encoding.decode(res.x[None])[0]
            report = verify_path(env, sample_spline(knots, 0.5 * env.terrain.cell_size),
                                 d_t_min=config.d_t_min, limits=config.limits,
                                 turn_vertices=knots)
            parts = cost.breakdown(res.x[None])[0]
            if report.ok and (best is None or parts[1] + parts[2] < best):
                best = float(parts[1] + parts[2])
    return best


def _wall_map(closed):
    heights = np.zeros((201, 201))
    heights[:, 100:111] = 100.0                    # x 50-55 m: a 5 m thick wall
    if not closed:
        heights[170:, 100:111] = 0.0               # a gap at y 85-100 m
    return Environment(Grid(heights, 0.0, 0.0, 0.5, 0.5), name='wall')


def _extras(runs):
    out = {}
    paper = load_scenario(str(packaged_scenario_path('paper')))
    old, new = _configs(paper, {})
    res = [plan(paper.environment, paper.start, paper.goal,
                new.replace(n_waypoints=32, seed=s)) for s in range(runs)]
    out['paper_32_waypoints'] = {'verified': sum(r.success for r in res), 'runs': runs,
                                 'median_fitness': _median([r.cost.get('total') if r.success
                                                            else None for r in res])}
    wall = _wall_map(closed=False)
    config = PlannerConfig(d_t_min=1.0, d_t_max=5.0, search_margin_m=0.5, z_margin_m=0.0,
                           ceiling_m=100.0, pop_size=30, max_iter=300)
    start, goal = (20.0, 50.0, 5.0), (80.0, 50.0, 5.0)
    route = find_routes(wall, start, goal, top_m=100.0, d_t_min=1.0, d_t_max=5.0,
                        margin_m=0.5)
    rows = []
    unseeded = config.replace(seeding='none', algorithm='agwo3', encoding='stations')
    for label, cfg in (('old', unseeded), ('new', config)):
        res = [plan(wall, start, goal, cfg.replace(seed=s)) for s in range(runs)]
        lengths = [r.length_m for r in res if r.success]
        rows.append({'config': label, 'verified': sum(r.success for r in res), 'runs': runs,
                     'codes': sorted({r.code for r in res}),
                     'median_length_m': float(np.median(lengths)) if lengths else None,
                     'median_time_s': float(np.median([r.runtime_s for r in res]))})
    out['wall_map'] = {'grid_route_length_m': route.lengths[0], 'plans': rows}
    closed = _wall_map(closed=True)
    times, codes, nfev = [], set(), []
    for _ in range(5):
        t0 = time.perf_counter()
        r = plan(closed, start, goal, config.replace(seed=0))
        times.append(time.perf_counter() - t0)
        codes.add(r.code)
        nfev.append(r.nfev)
    out['enclosed_goal'] = {'codes': sorted(codes), 'median_time_s': float(np.median(times)),
                            'nfev': max(nfev), 'where': r.where}
    return out


def _maps(runs, new_options):
    """Old and new configuration on every solvable map of the suite, alternately."""
    from agwo_planner.bench.maps import get_map, load_best_known, map_names

    known = load_best_known()['maps']
    defaults = PlannerConfig()
    out, totals = {}, {'old': [0, 0], 'new': [0, 0]}
    for name in map_names('maps'):
        m = get_map(name, 0)
        if not m.solvable:
            continue
        old = m.config(pop_size=30, max_iter=500, seeding='none', algorithm='agwo3',
                       encoding='stations')
        new = m.config(pop_size=30, max_iter=500,
                       **{k: getattr(defaults, k) for k in _PRODUCT}).replace(**new_options)
        configs = {'old': old, 'new': new}
        for config in configs.values():
            plan(m.env, m.start, m.goal, config.replace(max_iter=2, seed=0))     # warm-up
        rows = {label: {'fitness': [], 'time_s': []} for label in configs}
        for seed in range(runs):
            for label, config in configs.items():
                result = plan(m.env, m.start, m.goal, config.replace(seed=seed))
                rows[label]['fitness'].append(result.cost.get('total') if result.success
                                              else None)
                rows[label]['time_s'].append(result.runtime_s)
        best = (known.get(name) or {}).get('fitness')
        out[name] = {}
        for label, row in rows.items():
            verified = sum(v is not None for v in row['fitness'])
            totals[label][0] += verified
            totals[label][1] += runs
            med = _median(row['fitness'])
            out[name][label] = {'verified': verified, 'runs': runs, 'median_fitness': med,
                                'median_over_best_known': None if best is None
                                or not np.isfinite(med) else med / best,
                                'median_time_s': float(np.median(row['time_s']))}
    return {'best_known': 'agwo_planner/data/best_known.json', 'maps': out,
            'verified': {k: f'{v[0]}/{v[1]}' for k, v in totals.items()}}


def main():
    """Run the benchmark and print its JSON report."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--scenarios', default='paper,christmas',
                        help='comma-separated packaged scenario names or YAML paths, or '
                             "'' for none "
                             '(default: %(default)s)')
    parser.add_argument('--runs', type=int, default=20, help='seeds (default: %(default)s)')
    parser.add_argument('--new-options', default='{}',
                        help='JSON PlannerConfig overrides of the new configuration')
    parser.add_argument('--reference-runs', type=int, default=2,
                        help='long DE runs per waypoint count for best known values of '
                             'scenarios other than paper (default: %(default)s)')
    parser.add_argument('--reference-iter', type=int, default=3000,
                        help='DE generations of a reference run (default: %(default)s)')
    parser.add_argument('--extras', action='store_true', help='also run the extra checks')
    parser.add_argument('--maps', type=int, default=0, metavar='N',
                        help='also the solvable maps of the map suite, N seeds each '
                             '(default: %(default)s, none)')
    args = parser.parse_args()

    report = {'benchmark': 'route_quality', 'runs': args.runs, 'scenarios': {},
              'load_average_start': os.getloadavg()}
    for name in filter(None, args.scenarios.split(',')):
        path = name if name.endswith(('.yaml', '.yml')) else str(packaged_scenario_path(name))
        scenario = load_scenario(path)
        old, new = _configs(scenario, json.loads(args.new_options))
        plan(scenario.environment, scenario.start, scenario.goal,
             new.replace(max_iter=2, seed=0))                                # JIT warm-up
        results = _runs(scenario, {'old': old, 'new': new}, args.runs)
        if scenario.name == 'paper':
            best, how = PAPER_BEST_KNOWN, 'CMA-ES with restarts (20x budget) and DE 30 x 10000'
        else:
            ref = _reference(scenario, old, args.reference_runs, args.reference_iter)
            found = [v for r in results.values() for v in r['fitness'] if v is not None]
            best = min(found + ([ref] if ref is not None else []))
            how = (f'best verified of these runs and {2 * args.reference_runs} scipy DE runs '
                   f'(30 x {args.reference_iter}, free3d 6 and 8 waypoints, route-seeded); '
                   f'DE best {ref}')
        entry = {'best_known': best, 'best_known_from': how,
                 'old_config': {k: getattr(old, k) for k in _PRODUCT + ('max_iter', 'pop_size')},
                 'new_config': {k: getattr(new, k) for k in _PRODUCT + ('max_iter', 'pop_size')}}
        for label, res in results.items():
            med = _median(res['fitness'])
            entry[label] = {'median_fitness': med, 'median_ratio': med / best,
                            'verified': sum(res['success']), 'runs': args.runs,
                            'median_time_s': float(np.median(res['time_s'])),
                            'median_cpu_s': float(np.median(res['cpu_s'])),
                            'median_route_s': float(np.median(res['route_s'])),
                            'median_nfev': float(np.median(res['nfev'])),
                            'n_waypoints': sorted(set(res['n_waypoints'])),
                            'codes': sorted(set(res['code'])), 'fitness': res['fitness']}
        entry['time_ratio_new_old'] = entry['new']['median_time_s'] / entry['old']['median_time_s']
        entry['cpu_ratio_new_old'] = entry['new']['median_cpu_s'] / entry['old']['median_cpu_s']
        entry['median_per_seed_time_ratio'] = float(np.median(
            np.array(results['new']['time_s']) / np.array(results['old']['time_s'])))
        report['scenarios'][scenario.name] = entry
    if args.extras:
        report['extras'] = _extras(min(args.runs, 7))
    if args.maps > 0:
        report['map_suite'] = _maps(args.maps, json.loads(args.new_options))
    report['load_average'] = os.getloadavg()
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
