# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""package.xml's exec_depends are exactly what the installed code imports (by rosdep key)."""

import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ET

ROOT = Path(__file__).resolve().parents[1]
#: Python import name -> rosdep key (ROS packages are their own keys).
ROSDEP = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'numba': 'python3-numba',
          'yaml': 'python3-yaml', 'rasterio': 'python3-rasterio',
          'pymap3d': 'python3-pymap3d', 'matplotlib': 'python3-matplotlib',
          'tqdm': 'python3-tqdm', 'pymavlink': 'python3-pymavlink'}
#: Imports guarded by ``except ImportError`` (features that work without them).
OPTIONAL = {'cma',                 # the optional CMA-ES baseline of the benchmarks
            'distributed',         # agwo bench --executor tcp://... (extra 'dask'; no rosdep key)
            'domain_coordinator'}  # agwo ros-demo falls back to ROS_DOMAIN_ID


def _imports(paths):
    names = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names.add(node.module.split('.')[0])
    return names - set(sys.stdlib_module_names) - {'agwo_planner'}


def test_exec_depends_match_the_imports():
    sources = sorted((ROOT / 'agwo_planner').rglob('*.py')) + sorted(
        (ROOT / 'launch').glob('*.py'))
    imported = _imports(sources) - OPTIONAL
    keys = {ROSDEP.get(name, name) for name in imported}
    root = ET.parse(ROOT / 'package.xml').getroot()
    declared = [e.text for e in root.iter('exec_depend')] + [e.text for e in root.iter('depend')]
    assert len(declared) == len(set(declared)), 'a dependency is listed twice'
    assert set(declared) == keys, (f'missing: {sorted(keys - set(declared))}, '
                                   f'not imported: {sorted(set(declared) - keys)}')


def test_test_depends_cover_the_tests_ros_imports():
    imported = _imports(sorted((ROOT / 'test').glob('*.py')))
    root = ET.parse(ROOT / 'package.xml').getroot()
    declared = {e.text for tag in ('exec_depend', 'test_depend') for e in root.iter(tag)}
    for name in ('lifecycle_msgs', 'domain_coordinator'):
        assert name in imported and name in declared, name
