# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Plan many seeded random scenarios and check every reported success independently.

Each scenario (random DEM size and cell, broad and narrow Gaussian peaks, small no-fly
zones on the start-goal line, random start and goal, sometimes a ceiling) is planned with
a small budget and no search margin, so the verifier alone decides; every success is
re-checked by ``test/analytic_checker.py`` (eqs. 1-3 evaluated analytically every metre,
exact cylinder distances, map bounds, ceiling).  Prints JSON: scenarios, rejected
(``Environment.from_dem`` refused a peak), successes, failures by code, unsafe
successes (must be 0), the worst clearance margin above eq. 3 minus d_t_min over the
successes, the time of every verification inside the plans (median, p99, max), the
verification time on the paper scenario's default plan, and the runtime.
"""

import argparse
import json
from pathlib import Path
import platform
import sys
import time

from agwo_planner.env.scenario import load_scenario, packaged_scenario_path
from agwo_planner.planning import planner as planner_module
from agwo_planner.planning.planner import plan, PlannerConfig
from agwo_planner.planning.verify import verify_path
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
import analytic_checker  # noqa: E402, I100


def paper_verify_time(repeats=20):
    """
    Return the median time of ``verify_path`` on the paper scenario's default plan.

    Parameters
    ----------
    repeats : int
        Timed calls.

    Returns
    -------
    dict
        ``verify_ms_median``, ``samples`` and whether the plan succeeded.

    """
    sc = load_scenario(packaged_scenario_path('paper'))
    config = PlannerConfig.from_dict(sc.planner_options)
    result = plan(sc.environment, sc.start, sc.goal, config)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        report = verify_path(sc.environment, result.path, d_t_min=config.d_t_min,
                             limits=config.limits, turn_vertices=result.waypoints)
        times.append(time.perf_counter() - t0)
    return {'plan_success': bool(result.success), 'verify_ok': bool(report.ok),
            'verify_ms_median': 1e3 * float(np.median(times)), 'samples': report.n_samples}


def main(argv=None):
    """
    Run the benchmark and print its JSON.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when no success was unsafe, 1 otherwise.

    """
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--n', type=int, default=1000, help='number of scenarios')
    parser.add_argument('--seed', type=int, default=2026, help='seed of the scenario stream')
    parser.add_argument('--pop-size', type=int, default=16)
    parser.add_argument('--max-iter', type=int, default=60)
    parser.add_argument('--json', metavar='FILE', help='also write the JSON to FILE')
    args = parser.parse_args(argv)
    if args.n < 1:
        parser.error(f'--n must be >= 1, got {args.n}')
    calls = []
    inner = planner_module.verify_path

    def timed(*a, **k):
        t0 = time.perf_counter()
        report = inner(*a, **k)
        calls.append((time.perf_counter() - t0, report.refined_samples))
        return report

    planner_module.verify_path = timed      # time every verification inside plan()
    try:
        counts = analytic_checker.run_scenarios(args.n, args.seed, pop_size=args.pop_size,
                                                max_iter=args.max_iter)
    finally:
        planner_module.verify_path = inner
    ms = 1e3 * np.array([c[0] for c in calls])
    counts['verify_calls'] = {
        'count': len(calls), 'median_ms': float(np.median(ms)) if len(ms) else None,
        'p99_ms': float(np.percentile(ms, 99)) if len(ms) else None,
        'max_ms': float(ms.max()) if len(ms) else None,
        'with_refinement': int(sum(1 for c in calls if c[1] > 0))}
    counts.update(seed=args.seed, pop_size=args.pop_size, max_iter=args.max_iter,
                  paper=paper_verify_time(), python=platform.python_version())
    text = json.dumps(counts, indent=2, sort_keys=True)
    print(text)
    if args.json:
        Path(args.json).write_text(text + '\n')
    return 0 if counts['unsafe_successes'] == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
