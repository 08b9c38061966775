# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Fuzz ``agwo plan`` with seeded hostile scenario files, rasters and arguments.

Prints JSON counts: inputs (per kind), exit codes, tracebacks (must be 0), runs over
60 s (0), wrong successes (a success whose path fails the verifier: 0), error exits
without exactly one error line, out-of-memory exits and the peak RSS of the children.
Each input runs in a forked child (``agwo_planner.bench.fuzz.run_case``) with an
address-space limit and a 60 s alarm.  Run it niced on a shared machine::

    nice -n 10 python scripts/fuzz_inputs.py --n 1000 --rasters 200 --json fuzz.json
"""

import argparse
import json
import os
from pathlib import Path
import sys
import tempfile
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

from agwo_planner.bench import fuzz  # noqa: E402


def main(argv=None):
    """
    Run the fuzz campaign and print its counts as JSON.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when there was no traceback, no run over 60 s and no wrong success, else 1.

    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--n', type=int, default=1000, help='scenario inputs (default 1000)')
    parser.add_argument('--rasters', type=int, default=200, help='raster inputs (default 200)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the generators')
    parser.add_argument('--timeout', type=int, default=fuzz.DEFAULT_TIMEOUT_S,
                        help='seconds per input before the child is stopped')
    parser.add_argument('--json', metavar='FILE', help='also write the counts to FILE')
    parser.add_argument('--workdir', help='keep the generated inputs in this folder')
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    fuzz.warm_up()
    with tempfile.TemporaryDirectory(prefix='agwo_fuzz_') as tmp:
        work = Path(args.workdir or tmp)
        work.mkdir(exist_ok=True)
        cases = (fuzz.cli_cases(work) + fuzz.scenario_cases(args.n, args.seed, work)
                 + fuzz.raster_cases(args.rasters, args.seed + 1, work))
        outcomes = []
        for k, case in enumerate(cases):
            outcomes.append(fuzz.run_case(case, timeout_s=args.timeout))
            if (k + 1) % 100 == 0:
                print(f'{k + 1}/{len(cases)} inputs, {time.perf_counter() - t0:.0f} s',
                      file=sys.stderr, flush=True)
    summary = fuzz.summarize(outcomes)
    summary.update({'seed': args.seed, 'wall_s': round(time.perf_counter() - t0, 1)})
    text = json.dumps(summary, indent=1)
    print(text)
    if args.json:
        Path(args.json).write_text(text + '\n', encoding='utf-8')
    bad = summary['tracebacks'] + summary['over_60_s'] + summary['wrong_successes']
    return 0 if bad == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
