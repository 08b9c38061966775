# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The numerical core imports neither rclpy (nor messages) nor pymavlink."""

import json
import pkgutil
import subprocess
import sys

import agwo_planner
import pytest

# Modules allowed to import ROS (the ROS layer) or pymavlink (the protocol layer).
ROS_LAYER = 'agwo_planner.ros'
MAVLINK_PROTOCOL = ('agwo_planner.mavlink.uploader',)
ROS_NAMES = ('rclpy', 'nav_msgs', 'geometry_msgs', 'sensor_msgs', 'std_msgs', 'std_srvs',
             'visualization_msgs', 'diagnostic_msgs', 'action_msgs', 'lifecycle_msgs')


def _modules():
    return sorted(info.name for info in
                  pkgutil.walk_packages(agwo_planner.__path__, 'agwo_planner.'))


def _loaded_after_importing(modules):
    """Import ``modules`` in order in a fresh interpreter; return what each one added."""
    code = (
        'import importlib, json, sys\n'
        'added = {}\n'
        f'for name in {list(modules)!r}:\n'
        '    before = set(sys.modules)\n'
        '    importlib.import_module(name)\n'
        '    added[name] = sorted(set(sys.modules) - before)\n'
        'print(json.dumps(added))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _offenders(added, forbidden):
    bad = {}
    for module, names in added.items():
        hits = sorted(n for n in names if n.split('.')[0] in forbidden)
        if hits:
            bad[module] = hits
    return bad


@pytest.mark.parametrize('layer, forbidden', [
    ('core', ROS_NAMES + ('pymavlink',)),
    ('mavlink', ROS_NAMES),
])
def test_layers_do_not_import_what_they_must_not(layer, forbidden):
    if layer == 'core':
        modules = [m for m in _modules() if not m.startswith(ROS_LAYER)
                   and not m.startswith('agwo_planner.mavlink')
                   and not m.startswith('agwo_planner.cli.ros_demo')]
        modules += ['agwo_planner.mavlink']
        modules += [m for m in _modules() if m.startswith('agwo_planner.mavlink.')
                    and m not in MAVLINK_PROTOCOL]
        assert 'agwo_planner.optim.gwo' in modules and 'agwo_planner.planning.cost' in modules
    else:
        modules = [m for m in _modules() if m in MAVLINK_PROTOCOL]
    added = _loaded_after_importing(modules)
    # a module's imports are attributed to the first module that pulled them in, so an
    # offender anywhere in the layer shows up under the module that imports it first
    assert not _offenders(added, forbidden), _offenders(added, forbidden)


def test_package_and_cli_entry_are_ros_free():
    added = _loaded_after_importing(['agwo_planner', 'agwo_planner.cli.main',
                                     'agwo_planner.cli.ros_demo_cmd'])
    everything = {n for names in added.values() for n in names}
    assert not {n.split('.')[0] for n in everything} & set(ROS_NAMES + ('pymavlink',))


def test_ros_layer_is_where_rclpy_lives():
    ros_modules = [m for m in _modules() if m.startswith(ROS_LAYER + '.')]
    if not ros_modules:
        pytest.skip('no ROS layer modules')
    added = _loaded_after_importing(ros_modules)
    everything = {n.split('.')[0] for names in added.values() for n in names}
    assert 'rclpy' in everything
