# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
``colcon build`` of the package (PyPI colcon) installs what ``ros2 run``/``ros2 launch`` need.

The package is copied into a temporary workspace first (sources only), so the build
writes no build/, install/ or log/ folder into the repository; it takes about 2 s.
"""

import ast
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import threading
import time

import domain_coordinator
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_FILES = ('package.xml', 'setup.py', 'setup.cfg', 'resource', 'agwo_planner', 'config',
                 'launch', 'README.md', 'LICENSE')


def _colcon():
    exe = Path(sys.executable).with_name('colcon')
    return str(exe) if exe.exists() else shutil.which('colcon')


@pytest.mark.skipif(_colcon() is None, reason='colcon (colcon-core + colcon-ros) not installed')
@pytest.mark.timeout(180)
def test_colcon_build_installs_executables_config_and_launch_files(tmp_path):
    src = tmp_path / 'src' / 'agwo_planner'
    src.mkdir(parents=True)
    ignore = shutil.ignore_patterns('__pycache__', '*.pyc', '*.egg-info', '*.nbi', '*.nbc')
    for name in PACKAGE_FILES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=ignore)
        elif path.exists():
            shutil.copy2(path, src / name)
    before = sorted(p.name for p in ROOT.iterdir())
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}{os.pathsep}'
               f'{os.environ.get("PATH", "")}')
    proc = subprocess.run(
        [_colcon(), '--log-base', str(tmp_path / 'log'), 'build', '--base-paths',
         str(tmp_path / 'src'), '--build-base', str(tmp_path / 'build'), '--install-base',
         str(tmp_path / 'install'), '--event-handlers', 'console_direct-'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=170)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'Finished <<< agwo_planner' in proc.stdout, proc.stdout
    assert sorted(p.name for p in ROOT.iterdir()) == before, 'colcon wrote into the repo'

    prefix = tmp_path / 'install' / 'agwo_planner'
    share = prefix / 'share' / 'agwo_planner'
    for name in ('planner_node', 'mission_bridge', 'agwo'):
        exe = prefix / 'lib' / 'agwo_planner' / name
        assert exe.is_file() and os.access(exe, os.X_OK), f'{exe} missing or not executable'
    script = (prefix / 'lib' / 'agwo_planner' / 'planner_node').read_text()
    assert "'console_scripts', 'planner_node'" in script
    entry_points = list(prefix.glob('lib/python3*/site-packages/agwo_planner*/entry_points.txt'))
    assert entry_points and 'planner_node = agwo_planner.ros.planner_node:main' in \
        entry_points[0].read_text()
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' /
            'agwo_planner').is_file()
    assert (share / 'package.xml').read_text() == (ROOT / 'package.xml').read_text()
    assert (share / 'config' / 'planner.yaml').read_text() == \
        (ROOT / 'config' / 'planner.yaml').read_text()
    launch = share / 'launch' / 'planner.launch.py'
    assert launch.is_file()
    tree = ast.parse(launch.read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {'launch', 'launch_ros.actions'} <= imported
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in tree.body)
    declared = {n.args[0].value for n in ast.walk(tree) if isinstance(n, ast.Call)
                and getattr(n.func, 'id', '') == 'DeclareLaunchArgument'}
    assert {'namespace', 'dem_path', 'scenario_path', 'map_mode', 'params_file',
            'rviz'} <= declared, declared
    rviz = yaml.safe_load((share / 'config' / 'agwo_planner.rviz').read_text())
    topics = {d['Topic']['Value'] for d in rviz['Visualization Manager']['Displays']
              if 'Topic' in d}
    assert topics == {'map', 'plan', 'agwo_planner/markers'}
    site = list(prefix.glob('lib/python3*/site-packages/agwo_planner/ros/planner_node.py'))
    assert site, 'the Python package was not installed'

    # what `ros2 run agwo_planner planner_node` executes: the installed script, SIGINT -> 0
    lines = []
    with domain_coordinator.domain_id() as domain:
        run_env = dict(env, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                       PYTHONPATH=str(site[0].parents[2]))
        proc = subprocess.Popen([str(prefix / 'lib' / 'agwo_planner' / 'planner_node')],
                                env=run_env, stderr=subprocess.PIPE, text=True)
        reader = threading.Thread(target=lambda: lines.extend(proc.stderr))
        reader.start()
        deadline = time.monotonic() + 20.0
        while not any('active' in line for line in lines) and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        try:
            rc = proc.wait(15.0)
        finally:
            if proc.poll() is None:
                proc.kill()
            reader.join()
    assert any('[agwo_planner]: active' in line for line in lines), ''.join(lines)
    assert rc == 0, ''.join(lines)
