# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Best-known fitness per map of the suite: long DE and CMA-ES runs with restarts.

For every solvable map of :mod:`agwo_planner.bench.maps` (and the packaged ``paper`` and
``christmas`` scenarios) the planner's search cost (the same
:class:`~agwo_planner.planning.cost.PathCost`: weights, distances, limits and clearance
margin) is minimised over the ``free3d`` encoding (free waypoints anywhere in the map,
so detours are representable) by

* CMA-ES (pycma) with restarts: the first from the route stage's corridors
  (:func:`agwo_planner.planning.route.find_routes`, encoded as waypoints) with a small
  step, later ones from uniform means with a large step and a doubled population
  (IPOP-style);
* scipy's ``differential_evolution`` (best1bin, deferred updating, no polish), its initial
  population the encoded corridors plus uniform draws.

The search samples each path densely (``--samples``) over terrain widened by one node, so
that what it accepts passes the dense check.  Every run keeps its best distinct
candidates; they are verified densely in order of cost and only a verified path counts
(:func:`agwo_planner.bench.maps.evaluate_knots`).  The best verified fitness per map, its
knots and how it was found are written to ``agwo_planner/data/best_known.json``.  The
values are upper bounds on the optimum of the planner's fitness (better paths may exist),
not the optimum.

Usage: ``nice -n 10 python scripts/best_known_maps.py [--budget 120000] [--workers 2]``;
about 10-20 minutes of CPU with the defaults (``--help`` lists the options).  The Christmas
scenario needs ``AGWO_DATA_DIR``.
"""

import argparse
from concurrent.futures import as_completed, ProcessPoolExecutor
import datetime
import json
import math
import os
from pathlib import Path
import sys
import time
import zlib

from agwo_planner.bench.common import json_safe, machine_info
from agwo_planner.bench.maps import (evaluate_knots, get_map, grid_route, knot_cost,
                                     map_names)
import numpy as np
from scipy.optimize import differential_evolution

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / 'agwo_planner' / 'data' / 'best_known.json'
NOTE = ('Best verified fitness found per map by long DE and CMA-ES runs with restarts over '
        'the free3d encoding (scripts/best_known_maps.py). These are upper bounds on the '
        'optimum of the planner fitness (fuel + threat, eqs. 4-9, at the map search '
        'samples, for a path that passes the dense verification), not proven optima; a '
        'planner result below one is a new best.')


#: Search terrains: both lie above the highest corner of every cell (what the check tests).
TERRAINS = {'widened': 'nodes widened to the highest of their 3 x 3 neighbours',
            'cells': 'each cell at its highest corner, on a grid of half the cell size'}


def parse_args(argv=None):
    """Return the parsed command line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--maps', default='all',
                        help="'all' (suite maps + paper + christmas), 'maps' or names")
    parser.add_argument('--samples', type=int, default=128,
                        help='samples per path of the search cost (default %(default)s)')
    parser.add_argument('--budget', type=int, default=120_000,
                        help='evaluations per run (default %(default)s)')
    parser.add_argument('--cma-restarts', type=int, default=3,
                        help='CMA-ES runs per map and encoding (default %(default)s)')
    parser.add_argument('--waypoints', default='8,12',
                        help='comma-separated free waypoint counts (default %(default)s)')
    parser.add_argument('--seed', type=int, default=0, help='base seed (default %(default)s)')
    parser.add_argument('--map-seed', type=int, default=0,
                        help='seed of the generated maps (default %(default)s)')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--out', default=str(OUT))
    parser.add_argument('--merge', metavar='FILE', default=None,
                        help='run nothing: merge the best-known FILE into --out (better value '
                             'per map) and exit')
    parser.add_argument('--terrain', choices=tuple(TERRAINS), default='widened',
                        help='conservative search terrain (default %(default)s)')
    parser.add_argument('--update', action='store_true',
                        help='merge into an existing --out: keep the better value per map '
                             '(and the runs of both)')
    return parser.parse_args(argv)


class _Archive:
    """The best distinct candidates of a run (by cost), for verification."""

    def __init__(self, size=24):
        self.size = size
        self.x = []
        self.f = []

    def add(self, X, f):
        order = np.argsort(f)[:self.size]
        for k in order:
            if not math.isfinite(f[k]):
                continue
            if len(self.f) == self.size and f[k] >= self.f[-1]:
                break
            if any(abs(f[k] - g) <= 1e-12 * max(1.0, abs(g)) for g in self.f):
                continue
            self.x.append(np.array(X[k]))
            self.f.append(float(f[k]))
            idx = np.argsort(self.f)[:self.size]
            self.x = [self.x[i] for i in idx]
            self.f = [self.f[i] for i in idx]


def _verified_best(bench_map, cost, archive):
    """Return the best verified candidate of ``archive`` as (fitness record, knots)."""
    for x in archive.x:
        knots = cost.encoding.decode(x[None])[0]
        rec = evaluate_knots(bench_map, knots)
        if rec['verified']:
            return rec, knots
    return None, None


def _cma_run(cost, x0_unit, sigma, popsize, budget, seed, archive):
    import cma

    lo, hi = cost.encoding.bounds[:, 0], cost.encoding.bounds[:, 1]
    es = cma.CMAEvolutionStrategy(np.clip(x0_unit, 0.0, 1.0), sigma, {
        'bounds': [0.0, 1.0], 'popsize': popsize, 'seed': int(seed) + 1,
        'maxfevals': budget, 'verbose': -9, 'tolfun': 1e-11, 'tolx': 1e-12})
    nfev = 0
    while not es.stop() and nfev < budget:
        U = np.asarray(es.ask())
        X = lo + U * (hi - lo)
        f = cost(X)
        nfev += len(f)
        archive.add(X, f)
        es.tell(list(U), np.where(np.isfinite(f), f, 1e300).tolist())
    return nfev


def _de_run(cost, init, budget, seed, archive):
    bounds = cost.encoding.bounds
    state = {'nfev': 0}

    def fun(x):
        X = np.asarray(x).T
        f = cost(X)
        state['nfev'] += len(f)
        archive.add(X, f)
        return f

    popsize = init.shape[0]
    differential_evolution(fun, bounds, init=init, maxiter=max(1, budget // popsize - 1),
                           vectorized=True, updating='deferred', polish=False, tol=0.0,
                           atol=0.0, rng=np.random.default_rng(seed))
    return state['nfev']


def best_known(name, map_seed, budget, restarts, waypoints, seed, args_samples=128,
               terrain='widened'):
    """
    Return the best verified path found on one map, and the record of every run.

    Parameters
    ----------
    name : str
        Map name.
    map_seed : int
        Seed of the generated map.
    budget : int
        Evaluations per run.
    restarts : int
        CMA-ES runs per waypoint count.
    waypoints : sequence of int
        Free waypoint counts of the encodings.
    seed : int
        Base seed.
    args_samples : int
        Samples per path of the search cost (the reported fitness uses the map's own).
    terrain : str
        A key of :data:`TERRAINS`.

    Returns
    -------
    dict
        ``best`` (fitness, fuel, threat, length, knots, method, waypoints, seed, nfev) and
        ``runs`` (method, waypoints, seed, nfev, verified fitness or None).

    """
    t0 = time.perf_counter()
    m = get_map(name, map_seed)
    route = grid_route(m, n_routes=3)
    best, runs = None, []
    base = np.random.SeedSequence([seed, zlib.crc32(name.encode())])
    for n_w in waypoints:
        cost = knot_cost(m, n_w, n_samples=args_samples, widen=terrain)
        enc = cost.encoding
        lo, hi = enc.bounds[:, 0], enc.bounds[:, 1]
        seeds = [enc.encode(r) for r in route.routes]
        unit_seeds = [(x - lo) / (hi - lo) for x in seeds]
        children = base.spawn(restarts + 1)
        for k in range(restarts + 1):
            rng_seed = int(children[k].generate_state(1)[0])
            rng = np.random.default_rng(rng_seed)
            archive = _Archive()
            if k < restarts:
                if k < len(unit_seeds):
                    method, x0, sigma, pop = f'cma-es from route {k}', unit_seeds[k], 0.05, 30
                else:
                    method, x0, sigma, pop = 'cma-es uniform', rng.uniform(size=len(lo)), 0.3, 60
                nfev = _cma_run(cost, x0, sigma, pop, budget, rng_seed, archive)
            else:
                method = 'differential evolution'
                init = rng.uniform(lo, hi, size=(40, len(lo)))
                for j, x in enumerate(seeds):
                    init[j] = x
                nfev = _de_run(cost, init, budget, rng_seed, archive)
            rec, knots = _verified_best(m, cost, archive)
            runs.append({'method': method, 'waypoints': n_w, 'seed': rng_seed, 'nfev': nfev,
                         'fitness': None if rec is None else rec['fitness']})
            if rec is not None and (best is None or rec['fitness'] < best['fitness']):
                best = {**rec, 'knots': knots.tolist(), 'method': method, 'waypoints': n_w,
                        'seed': rng_seed, 'nfev': nfev, 'search_terrain': terrain}
    return {'name': name, 'best': best, 'runs': runs,
            'grid_route_m': route.lengths[0] if route.ok else None,
            'runtime_s': time.perf_counter() - t0}


def _merged(old, new):
    """Return ``old`` updated with the better value per map of ``new`` (runs of both kept)."""
    maps = {name: {'settings': old['settings'], **rec} for name, rec in old['maps'].items()}
    for name, rec in new['maps'].items():
        rec = {'settings': new['settings'], **rec}
        before = maps.get(name)
        runs = (before or {}).get('runs', []) + rec['runs']
        if before is None or rec['fitness'] < before['fitness']:
            maps[name] = {**rec, 'runs': runs}
        else:
            maps[name] = {**before, 'runs': runs}
    passes = old.get('passes', [{'generated': old['generated'], 'settings': old['settings']}])
    unsolved = dict.fromkeys(n for n in old.get('unsolved', []) + new['unsolved']
                             if n not in maps)
    return {**old, 'maps': maps, 'unsolved': list(unsolved),
            'passes': passes + [{'generated': new['generated'], 'settings': new['settings']}],
            'wall_s': old.get('wall_s', 0.0) + new['wall_s']}


def main(argv=None):
    """Run the searches and write the JSON; return the exit code."""
    args = parse_args(argv)
    if args.merge is not None:
        try:
            old = json.loads(Path(args.out).read_text(encoding='utf-8'))
            new = json.loads(Path(args.merge).read_text(encoding='utf-8'))
        except (OSError, ValueError) as exc:
            print(f'best_known_maps: error: {exc}', file=sys.stderr)
            return 2
        _write(args.out, _merged(old, new))
        return 0
    try:
        waypoints = [int(v) for v in args.waypoints.split(',') if v.strip()]
        names = [n for n in map_names(args.maps) if get_map(n, args.map_seed).solvable]
    except ValueError as exc:
        print(f'best_known_maps: error: {exc}', file=sys.stderr)
        return 2
    started = datetime.datetime.now().astimezone().isoformat(timespec='seconds')
    results = {}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = {pool.submit(best_known, n, args.map_seed, args.budget, args.cma_restarts,
                               waypoints, args.seed, args.samples, args.terrain): n
                   for n in names}
        for fut in as_completed(futures):
            res = fut.result()
            results[res['name']] = res
            value = '-' if res['best'] is None else f"{res['best']['fitness']:.6g}"
            print(f"{res['name']:24s} {value} ({res['runtime_s']:.0f} s)", file=sys.stderr,
                  flush=True)
    maps = {}
    for n in names:
        res = results[n]
        if res['best'] is None:
            continue
        maps[n] = {**res['best'], 'grid_route_m': res['grid_route_m'],
                   'map_seed': args.map_seed, 'runtime_s': res['runtime_s'],
                   'runs': res['runs']}
    settings = {'budget_per_run': args.budget, 'cma_restarts': args.cma_restarts,
                'waypoints': waypoints, 'seed': args.seed, 'map_seed': args.map_seed,
                'encoding': 'free3d', 'workers': args.workers, 'search_samples': args.samples,
                'search_terrain': TERRAINS[args.terrain],
                'fitness': 'fuel + threat at the map search samples, verified on the map'}
    for rec in maps.values():
        rec['settings'] = settings
    doc = {'note': NOTE, 'generated': started, 'machine': machine_info(), 'settings': settings,
           'unsolved': [n for n in names if n not in maps], 'maps': maps,
           'wall_s': sum(r['runtime_s'] for r in results.values())}
    if args.update and Path(args.out).is_file():
        doc = _merged(json.loads(Path(args.out).read_text(encoding='utf-8')), doc)
    _write(args.out, doc)
    return 0


def _write(path, doc):
    with open(path, 'w', encoding='utf-8') as fh:
        json.dump(json_safe(doc), fh, indent=1)
        fh.write('\n')
    print(f"wrote {path}: {len(doc['maps'])} maps", file=sys.stderr)


if __name__ == '__main__':
    os.environ.setdefault('OMP_NUM_THREADS', '1')
    sys.exit(main())
