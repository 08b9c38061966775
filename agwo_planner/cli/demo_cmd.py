# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""``agwo demo``: plan the embedded paper scenario and write its JSON and figures."""

import argparse
from pathlib import Path

from agwo_planner.cli import plan_cmd


def add_parser(subparsers):
    """
    Register ``agwo demo``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``agwo`` subcommand registry.

    """
    parser = subparsers.add_parser(
        'demo', help='plan the embedded paper scenario, write plan.json and figures',
        description='Plan the embedded paper scenario (S(0, 10, 3) km -> G(21, 10, 2) km) with '
                    'the default optimizer (route-seeded AGWO_2R, corrected), print the cost '
                    'breakdown and write plan.json and the 3-D, top-view, altitude-profile and '
                    'convergence figures.')
    parser.add_argument('--out', default='out', help='output folder (default: out)')
    parser.add_argument('--seed', type=int, default=1, help='random seed (default 1)')
    parser.set_defaults(func=run_demo)


def run_demo(args):
    """
    Execute ``agwo demo``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options.

    Returns
    -------
    int
        0 when a verified path was found, 1 otherwise.

    """
    from agwo_planner.cli.main import check_output_dir

    check_output_dir(args.out, '--out')
    out = Path(args.out)
    out.mkdir(exist_ok=True)                # the folder the user asked for, not its parents
    # the plan command's own parser fills every option with its default, so a new plan
    # option cannot break the demo
    parser = argparse.ArgumentParser(prog='agwo demo')
    plan_cmd.add_plan_arguments(parser)
    plan_args = parser.parse_args(['--seed', str(args.seed), '--json', str(out / 'plan.json'),
                                   '--plot', str(out)])
    return plan_cmd.run_plan(plan_args)
