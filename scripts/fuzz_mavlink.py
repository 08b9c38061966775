# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Fuzz the MAVLink uploader with seeded hostile peers on UDP loopback (issue 11).

Each peer (``test/mavlink_fuzzkit.py``) runs ``upload_mission`` (with download and
compare), ``download_mission`` and ``read_vehicle_state`` in a forked child with an
address-space limit and a 60 s alarm.  Prints JSON counts: peers, outcomes per call by
result name, tracebacks (must be 0), peers over 60 s (0), calls over their stated
deadline plus the slack (0), wrong successes (0) and the peak RSS against its limit::

    python scripts/fuzz_mavlink.py --n 40 --seed 0 --json mavfuzz.json
"""

import argparse
import json
from pathlib import Path
import sys
import time

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / 'test'))

import mavlink_fuzzkit  # noqa: E402
import mavlink_testkit  # noqa: E402,F401  (imported once here, so forked children start warm)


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
        0 when there was no traceback, no run over 60 s or its deadline, no wrong success
        and the peak RSS stayed under the limit, else 1.

    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--n', type=int, default=40, help='hostile peers (default 40)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the generator')
    parser.add_argument('--json', metavar='FILE', help='also write the counts to FILE')
    args = parser.parse_args(argv)
    if args.n < 1:
        parser.error(f'--n must be >= 1, got {args.n}')
    t0 = time.monotonic()
    outcomes = []
    for k, config in enumerate(mavlink_fuzzkit.peer_configs(args.n, args.seed)):
        outcomes.append(mavlink_fuzzkit.run_peer(config))
        if (k + 1) % 10 == 0:
            print(f'{k + 1}/{args.n} peers, {time.monotonic() - t0:.0f} s', file=sys.stderr,
                  flush=True)
    summary = mavlink_fuzzkit.summarize(outcomes)
    summary.update({'seed': args.seed, 'wall_s': round(time.monotonic() - t0, 1)})
    text = json.dumps(summary, indent=1)
    print(text)
    if args.json:
        Path(args.json).write_text(text + '\n', encoding='utf-8')
    bad = (summary['tracebacks'] + summary['over_60_s'] + summary['over_deadline']
           + summary['wrong_successes'] + (not summary['rss_under_limit']))
    return 0 if bad == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
