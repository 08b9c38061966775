# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Run every ``agwo`` command of README.md as written, so that the README cannot drift.

Every line of every ```bash block is classified by one stated rule:

* ``.venv/bin/agwo ...`` is run as written, as a process (this worktree's
  ``.venv/bin/agwo``), in one temporary folder for the whole README (later commands
  read the files earlier ones wrote), without AGWO_DATA_DIR;
* ``mission upload`` / ``mission download`` need a vehicle: the scripted autopilot of
  test/mavlink_testkit.py stands in, and the URL's port is replaced by the stand-in's
  free port;
* ``--executor tcp://127.0.0.1:PORT`` needs a Dask scheduler: a LocalCluster (one worker
  process) stands in, and PORT is replaced by its port (the only other rewriting done);
* skipped: ``make`` targets (set-up and whole-suite runs), ROS commands (``ros2``, the
  ``planner_node`` executable, ``agwo ros-demo``: test/test_ros_*.py cover them), the
  colcon workspace set-up (``~/ws``, ``rosdep``, ``colcon``, ``source install/``),
  ``dask scheduler`` / ``dask worker`` (servers; the LocalCluster stands in) and
  ``scripts/*.py`` benchmarks (long by design; they print JSON).

Any other kind of line fails the test, so a new kind of example has to be given a rule.
"""

from contextlib import ExitStack
import os
from pathlib import Path
import re
import shlex
import subprocess

import pytest

from mavlink_testkit import FakeAutopilot, home_near   # noqa: I100 (test helper here)

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'
DEM = ROOT.parent / 'shared' / 'data' / 'ChrismasTerrain.tif'
# The README's mission example: the paper scenario under --origin -35.36,149.16,584; the
# vehicle's home is 1 m east of the plan's start (0, 10000) on the map's west edge (at the
# start itself, the geodetic round trip gives x = -1e-9: off the map), on the ground
ORIGIN = (-35.36, 149.16, 584.0)
SKIP = (re.compile(r'^make\b'), re.compile(r'^ros2\b'), re.compile(r'^\.venv/bin/planner_node\b'),
        re.compile(r'^\.venv/bin/agwo ros-demo\b'),
        re.compile(r'^(nice( -n \d+)? )?\.venv/bin/python scripts/\S+\.py\b'),
        re.compile(r"^((mkdir -p|cd) '?~/ws|rosdep |colcon |source install/)"),
        re.compile(r'^\.venv/bin/dask (scheduler|worker)\b'))
CLUSTER = re.compile(r'\btcp://127\.0\.0\.1:\d+\b')


def readme_commands():
    """
    Return ``(line number, command)`` of every command line in README's ```bash blocks.

    Returns
    -------
    list of tuple
        Line number (1-based) and the command without its comment.

    """
    commands, inside, pending = [], False, None
    for number, line in enumerate(README.read_text(encoding='utf-8').splitlines(), 1):
        if line.strip().startswith('```'):
            inside = line.strip() == '```bash' if not inside else False
            continue
        if not (inside and line.strip()):
            continue
        if pending is not None:                      # a continued line (trailing backslash)
            first, line = pending[0], pending[1] + ' ' + line
        else:
            first = number
        if line.rstrip().endswith('\\'):
            pending = (first, line.rstrip()[:-1])
            continue
        pending = None
        words = shlex.split(line, comments=True)
        if words:
            commands.append((first, shlex.join(words)))
    return commands


def classify(command):
    """
    Return ``'run'``, ``'vehicle'``, ``'cluster'`` or ``'skip'`` for a README command, or None.

    Parameters
    ----------
    command : str
        One command line.

    Returns
    -------
    str or None
        The rule that applies, None when none does.

    """
    if any(rule.match(command) for rule in SKIP):
        return 'skip'
    if re.match(r'^\.venv/bin/agwo mission (upload|download)\b', command):
        return 'vehicle'
    if command.startswith('.venv/bin/agwo bench ') and '--executor tcp://' in command:
        return 'cluster'
    if command.startswith('.venv/bin/agwo '):
        return 'run'
    return None


def test_every_readme_command_has_a_rule():
    commands = readme_commands()
    unknown = [(n, c) for n, c in commands if classify(c) is None]
    assert not unknown, f'README lines without a rule in test_readme.py: {unknown}'
    assert sum(classify(c) == 'run' for _, c in commands) >= 12


@pytest.mark.skipif(not DEM.is_file(), reason='the README examples use the Christmas DEM')
def test_readme_commands_run_as_written(tmp_path):
    from agwo_planner.env.scenario import load_scenario, packaged_scenario_path

    ground = float(load_scenario(packaged_scenario_path('paper')).environment.terrain.height(
        0.0, 10000.0))
    ran = []
    home = home_near(ORIGIN, east_m=1.0, north_m=10000.0, up_m=ground)
    with FakeAutopilot(ardupilot=True, home=home) as vehicle, ExitStack() as stack:
        cluster = None
        for number, command in readme_commands():
            rule = classify(command)
            if rule == 'skip':
                continue
            argv = shlex.split(command)
            argv[0] = str(ROOT / argv[0])
            if rule == 'vehicle':
                argv = [re.sub(r'^(udpout:127\.0\.0\.1:)\d+$', rf'\g<1>{vehicle.port}', a)
                        for a in argv]
            if rule == 'cluster':
                if cluster is None:
                    from distributed import LocalCluster

                    cluster = stack.enter_context(LocalCluster(
                        n_workers=1, threads_per_worker=1, protocol='tcp://',
                        host='127.0.0.1', dashboard_address=':0'))
                argv = [CLUSTER.sub(cluster.scheduler_address, a) for a in argv]
            env = {k: v for k, v in os.environ.items() if k != 'AGWO_DATA_DIR'}
            done = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True,
                                  timeout=120)
            assert done.returncode == 0, (f'README.md:{number}: {command} exited '
                                          f'{done.returncode}:\n{done.stderr[-2000:]}')
            assert 'Traceback' not in done.stderr
            ran.append(command)
        assert vehicle.uploads == 1
    assert any('mission upload' in c for c in ran) and any('download' in c for c in ran)
    assert any('--executor tcp://' in c for c in ran)
    for name in ('plan.json', 'mission.plan', 'mission.waypoints', 'report.json',
                 'vehicle.plan', 'f.json', 'speed.json', 'f_dask.json'):
        assert (tmp_path / name).stat().st_size > 100, name
