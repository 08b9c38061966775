# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Cold start: ``agwo --help`` and ``import agwo_planner`` load none of the heavy libraries.

Each check runs in a fresh interpreter and looks at ``sys.modules``; the times these
imports cost are printed by ``scripts/bench_cold_start.py`` (no timing is asserted here).
"""

import json
import subprocess
import sys

#: Libraries no ``--help`` needs (numba, scipy and rasterio cost 0.1-0.4 s each to import).
HEAVY = ('numba', 'scipy', 'rasterio', 'pymavlink', 'matplotlib', 'pymap3d', 'rclpy',
         'llvmlite')
#: Own modules that pull in the planner (numba, scipy): not for ``--help``.
PLANNER = ('agwo_planner.mavlink.flight', 'agwo_planner.planning', 'agwo_planner.env')

_HELPS = """
import argparse, contextlib, io, json, sys
from agwo_planner.cli.main import build_parser, main

def commands(parser, prefix):
    yield prefix
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from commands(sub, prefix + [name])

added, codes, before = {}, {}, set(sys.modules)
for argv in list(commands(build_parser(), [])):
    with contextlib.redirect_stdout(io.StringIO()) as out:
        codes[' '.join(argv)] = (main(argv + ['--help']), 'usage: agwo' in out.getvalue())
    now = set(sys.modules)
    added[' '.join(argv) or '(agwo)'] = sorted(now - before)
    before = now
print(json.dumps({'added': added, 'codes': codes}))
"""


def _run(code):
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _loaded_by(statements):
    return set(_run(f'import json, sys\n{statements}\nprint(json.dumps(sorted(sys.modules)))'))


def _hits(modules, roots):
    """Return the ``roots`` (libraries or own packages) that some of ``modules`` belong to."""
    return sorted(r for r in roots if any(m == r or m.startswith(r + '.') for m in modules))


def test_help_of_every_command_imports_no_heavy_library():
    doc = _run(_HELPS)
    # every command and action was shown (exit 0, a usage line): the walk saw them all
    assert {'plan', 'demo', 'mission', 'mission upload', 'bench plan'} <= set(doc['codes'])
    assert all(code == 0 and usage for code, usage in doc['codes'].values()), doc['codes']
    bad = {cmd: _hits(mods, HEAVY + PLANNER) for cmd, mods in doc['added'].items()}
    assert not any(bad.values()), {cmd: mods for cmd, mods in bad.items() if mods}


def test_import_agwo_planner_alone_is_light():
    loaded = _loaded_by('import agwo_planner')
    assert not _hits(loaded, HEAVY + PLANNER), _hits(loaded, HEAVY + PLANNER)
    assert 'numpy' in loaded and 'agwo_planner.optim' in loaded      # what it does need


def test_environment_and_encoding_import_no_raster_or_jit_library():
    # the planning layer needs scipy.ndimage (filters); a raster reader and the spline
    # fit are imported only by the functions that read rasters or fit splines
    loaded = _loaded_by('import agwo_planner.env, agwo_planner.planning.encoding')
    assert not _hits(loaded, ('rasterio', 'numba', 'scipy.interpolate', 'pymap3d')), \
        _hits(loaded, ('rasterio', 'numba', 'scipy.interpolate', 'pymap3d'))
    assert 'agwo_planner.env.raster' in loaded and 'agwo_planner.env.scenario' in loaded


def test_plan_on_a_synthetic_scenario_imports_no_raster_plot_or_link_library():
    code = ('import json, sys\n'
            'from agwo_planner.cli.main import main\n'
            "rc = main(['plan', '--seed', '1', '--quiet'])\n"
            "print(json.dumps({'rc': rc, 'modules': sorted(sys.modules)}))")
    doc = _run(code)
    assert doc['rc'] == 0
    roots = ('rasterio', 'matplotlib', 'pymavlink', 'rclpy', 'agwo_planner.mavlink.flight')
    assert not _hits(doc['modules'], roots), _hits(doc['modules'], roots)
    assert 'numba' in doc['modules']         # the cost kernel did run (it is a numba kernel)


def test_only_the_agwo_process_tunes_the_garbage_collector():
    code = ('import contextlib, gc, io, json, sys\n'
            'from agwo_planner.cli.main import main, PROCESS_GC_THRESHOLD\n'
            'default = gc.get_threshold()\n'
            'with contextlib.redirect_stdout(io.StringIO()):\n'
            "    called = main(['--version'])\n"
            '    after_call = (gc.get_threshold(), gc.get_freeze_count())\n'
            "    sys.argv = ['agwo', '--version']\n"
            '    own = main()\n'
            "print(json.dumps({'default': default, 'call': [called, *after_call],\n"
            "                  'own': [own, gc.get_threshold(), gc.get_freeze_count()],\n"
            "                  'tuned': PROCESS_GC_THRESHOLD}))")
    doc = _run(code)
    # a caller passing argv (a test, a script) keeps its collector as it was
    assert doc['call'] == [0, doc['default'], 0]
    # the process's own command line: collected less often, and not again at exit
    assert doc['own'][:2] == [0, doc['tuned']] and doc['own'][2] > 0
    assert doc['tuned'][0] > doc['default'][0]
