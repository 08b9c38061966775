# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""``agwo ros-demo``: the node in-process on the paper scenario, and a ROS-free ``agwo``."""

import json
import math
import re
import subprocess
import sys

from agwo_planner.cli.main import main
from agwo_planner.planning.planner import PlannerConfig
import pytest


@pytest.mark.parametrize('source', ['map', 'scenario'])
def test_ros_demo_prints_the_received_path_and_status(source, capsys):
    rc = main(['ros-demo', '--source', source, '--pop', '20', '--iters', '80', '--seed', '2',
               '--timeout', '20'])
    out = capsys.readouterr().out
    assert rc == 0, out
    match = re.search(r"received Path in frame 'map' after ([\d.]+) s: (\d+) poses, "
                      r'length ([\d.]+) m', out)
    assert match, out
    assert int(match.group(2)) > 100 and float(match.group(3)) > 21000.0   # >= the S-G line
    assert 'first pose (0.0, 10000.0, 3000.0)' in out
    assert 'last pose  (21000.0, 10000.0, 2000.0)' in out
    status = json.loads(out.split('status: ', 1)[1].splitlines()[0])
    assert status['state'] == 'succeeded' and status['code'] == 'OK'
    # route seeding (the default): the search runs seeded_iter_share of --iters, then the polish
    seeded_iters = math.ceil(PlannerConfig().seeded_iter_share * 80)
    assert seeded_iters == 16
    assert status['nit'] == seeded_iters and status['seed'] == 2 and status['cost'] > 21.0


def test_ros_demo_rejects_bad_options(capsys):
    assert main(['ros-demo', '--pop', '2']) == 2
    assert '--pop must be >= 4' in capsys.readouterr().err


def test_agwo_help_does_not_import_rclpy():
    code = ('import sys; from agwo_planner.cli.main import build_parser; '
            "build_parser().format_help(); print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == 'False'
