# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Measure the cold start: ``import agwo_planner``, ``agwo --help`` and ``agwo plan``; print JSON.

Usage: ``.venv/bin/python scripts/bench_cold_start.py [--repeat N] [--compare BIN]``.
Each number is the median wall time of N fresh processes, the commands interleaved (one
of each per round, so that a change of load hits all alike); numba's on-disk cache is
warm (one plan is run before timing); the plan is the paper scenario at its budget.
``--compare`` times the ``agwo`` of another install too (e.g. ``/work/main/.venv/bin``),
interleaved with this one.  Python's bytecode cache is warm as well (as in any installed
copy): the runs read and write it under ``--pycache`` (``PYTHONPYCACHEPREFIX``, so that no
source tree is written to) with ``PYTHONDONTWRITEBYTECODE`` unset; without it, as in a shell
that sets that variable, every run compiles agwo_planner from source (about 0.1 s more).

``plan_breakdown`` explains the plan's process time: the import time of its process
(``python -X importtime``, each module's own time summed per top-level package, so the
attribution does not depend on the import order), and in one process the import of the
CLI and the planner, a first plan (numba loads the cached kernel: its typing and target
registries are built then) and a second, warm plan.  The load average is printed with the
numbers, since a shared machine inflates them.
"""

import argparse
import importlib.util
import json
import os
from pathlib import Path
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

BIN = Path(sys.executable).parent
TARGET_S = 0.6
PLAN_ARGS = ['plan', '--seed', '1', '--quiet']
#: Environment of the timed processes (main() sets up the bytecode cache in it).
ENV = dict(os.environ)

# One process: import what `agwo plan` imports, then plan twice (first: numba's cache load).
_STAGES = f"""
import gc, json, time
marks = [(time.perf_counter(), time.process_time())]
from agwo_planner.cli.main import build_parser, PROCESS_GC_THRESHOLD
gc.set_threshold(*PROCESS_GC_THRESHOLD)             # as main() does in an agwo process
parser = build_parser()
marks.append((time.perf_counter(), time.process_time()))
import agwo_planner.env.scenario, agwo_planner.planning.planner, scipy.interpolate
marks.append((time.perf_counter(), time.process_time()))
args = parser.parse_args({PLAN_ARGS!r})
assert args.func(args) == 0
marks.append((time.perf_counter(), time.process_time()))
assert args.func(args) == 0
marks.append((time.perf_counter(), time.process_time()))
names = ('import_cli_parser', 'import_planner_scipy_numba', 'first_plan', 'second_plan')
print(json.dumps({{clock: {{n: marks[i + 1][c] - marks[i][c] for i, n in enumerate(names)}}
                  for c, clock in enumerate(('wall_s', 'cpu_s'))}}))
"""
_IMPORT_LINE = re.compile(r'^import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)')


def _run(argv, **kwargs):
    return subprocess.run(argv, check=True, capture_output=True, text=True, env=ENV, **kwargs)


def _run_time(argv):
    """Return the wall time and the CPU time (user + system) of one process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    _run(argv)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _summary(runs):
    wall = [w for w, _ in runs]
    # CPU time is what a busy machine inflates least (waiting for a core is not counted)
    return {'median_s': round(statistics.median(wall), 4), 'min_s': round(min(wall), 4),
            'cpu_median_s': round(statistics.median(c for _, c in runs), 4), 'runs': len(runs)}


def _time_interleaved(commands, repeat):
    runs = {name: [] for name in commands}
    for _ in range(repeat):
        for name, argv in commands.items():
            runs[name].append(_run_time(argv))
    return {name: _summary(r) for name, r in runs.items()}


def _import_self_times(agwo, repeat):
    """Return the median import time of an ``agwo plan`` process per top-level package."""
    runs = []
    for _ in range(repeat):
        out = _run([sys.executable, '-X', 'importtime', agwo] + PLAN_ARGS)
        per = {}
        for line in out.stderr.splitlines():
            match = _IMPORT_LINE.match(line)
            if match:
                root = match[4].split('.')[0].lstrip('_') or match[4]
                per[root] = per.get(root, 0.0) + int(match[1]) * 1e-6
        runs.append(per)
    names = {n for per in runs for n in per}
    med = {n: statistics.median(per.get(n, 0.0) for per in runs) for n in names}
    big = {n: round(v, 4) for n, v in sorted(med.items(), key=lambda kv: -kv[1]) if v >= 0.005}
    big['(others, each < 5 ms)'] = round(sum(v for n, v in med.items() if v < 0.005), 4)
    return {'self_s_by_package': big, 'total_s': round(sum(med.values()), 4)}


def _stages(repeat):
    """Return the median wall and CPU time of each stage of one plan process."""
    runs = [json.loads(_run([sys.executable, '-c', _STAGES]).stdout.strip().splitlines()[-1])
            for _ in range(repeat)]
    doc = {}
    for clock in ('wall_s', 'cpu_s'):
        med = {k: round(statistics.median(r[clock][k] for r in runs), 4)
               for k in runs[0][clock]}
        med['numba_cache_load_and_first_calls'] = round(statistics.median(
            r[clock]['first_plan'] - r[clock]['second_plan'] for r in runs), 4)
        doc[clock] = med
    return doc


def main():
    """Run the measurements and print one JSON document."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=5, help='processes per number (5)')
    parser.add_argument('--compare', metavar='BIN',
                        help="also time this folder's agwo (another install), interleaved")
    parser.add_argument('--no-breakdown', action='store_true',
                        help='skip plan_breakdown (the import and stage times)')
    parser.add_argument('--pycache', default=str(Path(tempfile.gettempdir())
                                                 / 'agwo_bench_pycache'),
                        help='bytecode cache folder of the runs (default: in the temp folder)')
    parser.add_argument('--no-pycache', action='store_true',
                        help='run with the environment as it is (no bytecode cache set up)')
    args = parser.parse_args()
    if not args.no_pycache:
        ENV.pop('PYTHONDONTWRITEBYTECODE', None)
        ENV['PYTHONPYCACHEPREFIX'] = args.pycache
    load_start = [round(v, 2) for v in os.getloadavg()]
    agwo = str(BIN / 'agwo')
    _run([agwo] + PLAN_ARGS)                  # warm numba's cache (and the bytecode cache)
    commands = {
        'python_startup': [sys.executable, '-c', 'pass'],
        'import_agwo_planner': [sys.executable, '-c', 'import agwo_planner'],
        'agwo_help': [agwo, '--help'],
        'agwo_plan_help': [agwo, 'plan', '--help'],
        'agwo_plan_paper': [agwo] + PLAN_ARGS,
    }
    if args.compare:
        other = str(Path(args.compare) / 'agwo')
        _run([other] + PLAN_ARGS)
        commands.update({'compare_agwo_help': [other, '--help'],
                         'compare_agwo_plan_paper': [other] + PLAN_ARGS})
    for argv in commands.values():
        _run(argv)                             # every command's bytecode compiled once
    doc = _time_interleaved(commands, args.repeat)
    if args.compare:
        doc['compare_bin'] = args.compare
    if not args.no_breakdown:
        stages = _stages(args.repeat)
        doc['plan_breakdown'] = {
            'imports': _import_self_times(agwo, args.repeat),
            'stages': stages,
            # python + every import + numba's cached-kernel load + a warm plan (CPU time)
            'startup_plus_stages_cpu_s': round(
                doc['python_startup']['cpu_median_s'] + sum(
                    stages['cpu_s'][k] for k in ('import_cli_parser',
                                                 'import_planner_scipy_numba', 'first_plan')),
                4),
        }
    doc.update({
        # numba imports coverage when it is installed (a test dependency, not a user's)
        'coverage_installed': importlib.util.find_spec('coverage') is not None,
        'bytecode_cache': (None if args.no_pycache else args.pycache),
        'PYTHONDONTWRITEBYTECODE': ENV.get('PYTHONDONTWRITEBYTECODE'),
        'load_average_start': load_start,
        'load_average_end': [round(v, 2) for v in os.getloadavg()],
        'target_s': TARGET_S,
    })
    print(json.dumps(doc, indent=1))


if __name__ == '__main__':
    main()
