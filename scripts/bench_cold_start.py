# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Measure the cold start: ``import agwo_planner`` and ``agwo plan`` as processes; print JSON.

Usage: ``.venv/bin/python scripts/bench_cold_start.py [--repeat N]``.  Each number is
the median wall time of N fresh processes (numba's on-disk cache is warm after the first
plan, which is run once before timing); the plan is the paper scenario at its budget.
The load average is printed with the numbers, since a shared machine inflates them.
"""

import argparse
import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import time

BIN = Path(sys.executable).parent


def _time(argv, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return {'median_s': round(statistics.median(times), 4), 'min_s': round(min(times), 4),
            'runs': repeat}


def main():
    """Run the measurements and print one JSON document."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=5, help='processes per number (5)')
    args = parser.parse_args()
    agwo = str(BIN / 'agwo')
    plan = [agwo, 'plan', '--seed', '1', '--quiet']
    subprocess.run(plan, check=True, capture_output=True)       # warm the numba cache
    doc = {
        'python_startup': _time([sys.executable, '-c', 'pass'], args.repeat),
        'import_agwo_planner': _time([sys.executable, '-c', 'import agwo_planner'],
                                     args.repeat),
        'agwo_help': _time([agwo, '--help'], args.repeat),
        'agwo_plan_paper': _time(plan, args.repeat),
        'load_average': [round(v, 2) for v in os.getloadavg()],
        'target_s': 0.6,
    }
    print(json.dumps(doc, indent=1))


if __name__ == '__main__':
    main()
