# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Seeded fuzzing of ``agwo plan`` with hostile scenario files, rasters and arguments.

:func:`scenario_cases` mutates the packaged scenarios (huge, negative, NaN and
overflowing numbers, wrong types, deep nesting, YAML aliases, unknown keys, long
strings, bad paths, too many threats, raw-text damage); :func:`raster_cases` writes
rasters (tiny, one pixel, huge sizes claimed by the metadata, sparse huge GeoTIFFs,
NaN or no-data everywhere, geographic, projected and CRS-less, rotated and
degenerate transforms, corrupt files).  :func:`run_case` runs one case in a forked
child of the current process (imports already done, so a case costs what the plan
costs) under an address-space limit and a CPU alarm, and reports its exit code,
whether it ended in a traceback, its wall time and its peak RSS; a success is
re-verified (:func:`agwo_planner.planning.verify.verify_path`) in the child.

Everything is seeded: the same ``seed`` and ``n`` give the same inputs.
"""

from dataclasses import dataclass, field
import io
import math
import os
from pathlib import Path
import resource
import signal
import time
import traceback

import numpy as np
import yaml

#: Exit codes the child uses for outcomes that are not the CLI's own.
TRACEBACK_RC = 97
WRONG_SUCCESS_RC = 98
#: Address-space limit of a child (virtual memory; the RSS is reported separately).
DEFAULT_AS_LIMIT = 8 << 30
#: CPU-independent wall-clock limit of a child in seconds.
DEFAULT_TIMEOUT_S = 60

_FAST = {'pop_size': 12, 'max_iter': 25, 'seed': 1}
_HOSTILE_NUMBERS = (1e308, -1e308, 10 ** 400, -(10 ** 400), float('nan'), float('inf'),
                    float('-inf'), -5, 0, 1e-320, 2 ** 63, 2 ** 64 + 1, 1e9, -1e9, 1e7, 0.5,
                    '1e3', True, None, [], {}, 'x' * 5000)
_BAD_PATHS = ('package://os/x', 'package://no_such_pkg/x.tif', 'package://agwo_planner/',
              'package://', '/' + 'a' * 5000, '/dev/null', '/etc', '${AGWO_NO_SUCH_VAR}/x.tif',
              'missing/dem.tif', 'a\0b', '~nosuchuser/x.tif', '/proc/self/mem')


@dataclass
class Case:
    """
    One fuzz input: the ``agwo`` arguments and what kind of input it is.

    Attributes
    ----------
    kind : str
        ``scenario``, ``raster`` or ``cli``.
    label : str
        What was done to the input.
    argv : list of str
        Arguments of ``agwo`` (without the program name).

    """

    kind: str
    label: str
    argv: list = field(default_factory=list)


@dataclass
class Outcome:
    """
    What one case did.

    Attributes
    ----------
    case : Case
        The input.
    rc : int
        Exit code (``TRACEBACK_RC``, ``WRONG_SUCCESS_RC``, or -signal when killed).
    seconds : float
        Wall time.
    max_rss_mb : float
        Peak resident set size of the child.
    stderr : str
        The child's standard error (cut to 4000 characters).

    """

    case: Case
    rc: int
    seconds: float
    max_rss_mb: float
    stderr: str

    @property
    def traceback(self):
        """Return whether the child ended in (or printed) a traceback."""
        return self.rc == TRACEBACK_RC or 'Traceback (most recent call last)' in self.stderr

    @property
    def timed_out(self):
        """Return whether the child was stopped by the alarm."""
        return self.rc == -signal.SIGALRM or self.rc == -signal.SIGKILL

    @property
    def error_lines(self):
        """Return the ``agwo: error:`` lines the child printed."""
        return [ln for ln in self.stderr.splitlines() if ln.startswith('agwo: error:')]


class _NoAliasDumper(getattr(yaml, 'CSafeDumper', yaml.SafeDumper)):
    """Dumper that writes repeated objects out instead of using aliases."""

    def ignore_aliases(self, data):
        """Never emit an alias."""
        return True


def _dump(data):
    return yaml.dump(data, Dumper=_NoAliasDumper, sort_keys=False, width=1 << 20)


def _leaves(node, path=()):
    """Yield ``(path, value)`` of every scalar and collection below ``node``."""
    yield path, node
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            yield from _leaves(value, path + (k,))


def _set(node, path, value):
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def _base_scenarios():
    from agwo_planner.env.scenario import packaged_scenario_path

    bases = []
    for name in ('paper', 'christmas'):
        data = yaml.safe_load(packaged_scenario_path(name).read_text(encoding='utf-8'))
        data.setdefault('optimizer', {}).update(_FAST)
        if name == 'christmas':
            from agwo_planner.env.scenario import DATA_DIR_ENV

            folders = [f for f in os.environ.get(DATA_DIR_ENV, '').split(os.pathsep) if f]
            found = [Path(f) / 'ChrismasTerrain.tif' for f in folders
                     if (Path(f) / 'ChrismasTerrain.tif').is_file()]
            if not found:
                continue
            data['terrain']['path'] = str(found[0])
        bases.append(data)
    small = {'name': 'small', 'terrain': {'type': 'synthetic', 'size': [4000, 3000],
                                          'cell': 100, 'seed': 3, 'relief_m': 200},
             'peaks': [{'x': 2000, 'y': 1500, 'height': 900, 'sigma_x': 400, 'sigma_y': 400}],
             'cones': [{'x': 1000, 'y': 1000, 'apex_z': 600, 'base_z': 50, 'base_radius': 200}],
             'no_fly': [{'x': 3000, 'y': 2000, 'radius': 150, 'z_min': 0, 'z_max': 900}],
             'start': [100, 1500, 400], 'goal': [3900, 1500, 400],
             'optimizer': dict(_FAST), 'limits': {'ceiling_m': 1200, 'max_climb_deg': 40}}
    bases.append(small)
    return bases


def _mutate(data, rng):
    """Apply one seeded mutation to ``data`` (in place); return its label or raw text."""
    leaves = list(_leaves(data))[1:]
    what = rng.choice(['number', 'number', 'type', 'nest', 'unknown', 'string', 'path',
                       'threats', 'size', 'endpoint', 'optimizer', 'delete', 'raster_opts'])
    if what == 'number':
        numeric = [(p, v) for p, v in leaves
                   if isinstance(v, (int, float)) and not isinstance(v, bool)]
        if not numeric:
            data['h_min'] = 0
            numeric = [(('h_min',), 0)]
        path, _ = numeric[rng.integers(len(numeric))]
        value = _HOSTILE_NUMBERS[rng.integers(len(_HOSTILE_NUMBERS))]
        _set(data, path, value)
        return f'number {"/".join(map(str, path))} = {str(value)[:20]}'
    if not leaves:
        data['name'] = 'x'
        leaves = [(('name',), 'x')]
    if what == 'type':
        path, _ = leaves[rng.integers(len(leaves))]
        value = [[1, 2], {'a': 1}, 'text', 7, None, True, [[[]]], {'x': {'y': None}}][
            rng.integers(8)]
        _set(data, path, value)
        return f'type {"/".join(map(str, path))} = {str(value)[:20]}'
    if what == 'nest':
        depth = int(rng.choice([5, 31, 33, 200, 1200, 5000]))
        path, _ = leaves[rng.integers(len(leaves))]
        inner = 0
        for _ in range(min(depth, 30)):
            inner = [inner]
        _set(data, path, inner)
        return f'nest {"/".join(map(str, path))} depth {depth}', depth
    if what == 'unknown':
        maps = [p for p, v in [((), data)] + leaves if isinstance(v, dict)]
        path = maps[rng.integers(len(maps))]
        node = data
        for key in path:
            node = node[key]
        key = ['bogus', 'x' * 3000, 'Peaks', '1', 'optimizer '][rng.integers(5)]
        node[key] = 1
        return f'unknown key under {"/".join(map(str, path))}'
    if what == 'string':
        key = ['name', 'description', 'algorithm', 'encoding'][rng.integers(4)]
        length = int(rng.choice([5000, 100_000, 2_000_000]))
        text = 'é' * length if rng.random() < 0.3 else 'y' * length
        if key in ('algorithm', 'encoding'):
            _submap(data, 'optimizer')[key] = text
        else:
            data[key] = text
        return f'string {key} x{length}'
    if what == 'path':
        bad = _BAD_PATHS[rng.integers(len(_BAD_PATHS))]
        data['terrain'] = {'type': 'raster', 'path': bad}
        return f'path {bad[:30]!r}'
    if what == 'threats':
        key = ['peaks', 'cones', 'no_fly'][rng.integers(3)]
        count = int(rng.choice([200, 999, 1001, 3000]))
        items = {'peaks': {'x': 2000, 'y': 1500, 'height': 500, 'sigma_x': 300, 'sigma_y': 300},
                 'cones': {'x': 2000, 'y': 1500, 'apex_z': 600, 'base_z': 0, 'base_radius': 50},
                 'no_fly': {'x': 2000, 'y': 1500, 'radius': 10}}[key]
        data[key] = [dict(items, x=float(k % 97) * 10.0) for k in range(count)]
        return f'threats {key} x{count}'
    if what == 'size':
        size = [[1e308, 1e308], [1e7, 1e7], [4000, 4000], [-1, 5], [0, 0], [1, 1],
                [10 ** 400, 1]][rng.integers(7)]
        cell = [1e-320, 1e-3, 1, 0.7, 100, 1e7, -1, float('nan')][rng.integers(8)]
        data['terrain'] = {'type': ['flat', 'synthetic'][rng.integers(2)], 'size': size,
                           'cell': cell}
        return f'size {str(size)[:30]} cell {cell}'
    if what == 'endpoint':
        role = ['start', 'goal'][rng.integers(2)]
        value = [[0, 0, 1e6], [1e9, 0, 0], [0, 0], [float('nan'), 0, 0], 'here',
                 [0, 0, -1e6], [2000, 1500, 500], [10 ** 400, 0, 0]][rng.integers(8)]
        data[role] = value
        data.pop(f'{role}_geo', None)
        if 'limits' in data and rng.random() < 0.5:
            data['limits'] = {'ceiling_m': None}
        return f'endpoint {role} = {str(value)[:30]}'
    if what == 'optimizer':
        key = ['pop_size', 'max_iter', 'n_waypoints', 'seed', 'time_budget_s', 'algorithm',
               'encoding', 'preset'][rng.integers(8)]
        value = [10 ** 9, 10 ** 12, 10 ** 6, 3, 0, -1, 'agwo9', 'free3d', 2 ** 70, 1e-9,
                 100, 5001][rng.integers(12)]
        _submap(data, 'optimizer')[key] = value
        return f'optimizer {key} = {value}'
    if what == 'delete':
        keys = [k for k in data if k != 'name'] or ['name']
        key = keys[rng.integers(len(keys))]
        del data[key]
        return f'delete {key}'
    key = ['resolution', 'bounds', 'band', 'resampling', 'height_scale', 'nodata_fill',
           'assume_crs'][rng.integers(7)]
    value = {'resolution': [0.001, 1e-9, 1e9, 50, -1], 'bounds': [[0, 0, 1, 1], [1, 1, 0, 0],
             [-1e300, -1e300, 1e300, 1e300]], 'band': [0, 2, 10 ** 30], 'resampling':
             ['max', 'nope', 7], 'height_scale': [1e308, 0, 1e-300],
             'nodata_fill': ['max', 'zero'], 'assume_crs': ['EPSG:1', 'nope', 4326]}[key]
    chosen = value[rng.integers(len(value))]
    if _submap(data, 'terrain').get('type') == 'raster':
        data['terrain'][key] = chosen
    else:
        data['terrain'] = {'type': 'synthetic', 'size': [4000, 3000], 'cell': 100, key: chosen}
    return f'raster option {key} = {str(chosen)[:30]}'


def _submap(data, key):
    """Return ``data[key]``, made an empty mapping first when it is not one."""
    if not isinstance(data.get(key), dict):
        data[key] = {}
    return data[key]


def _raw_mutation(text, rng):
    """Return a damaged copy of YAML text and its label."""
    what = rng.choice(['truncate', 'bytes', 'laughs', 'deep_text', 'merge', 'tabs'])
    if what == 'truncate':
        cut = int(rng.integers(1, max(2, len(text))))
        return text[:cut].encode('utf-8', 'replace'), f'truncated at {cut}'
    if what == 'bytes':
        raw = bytearray(text.encode('utf-8'))
        for _ in range(int(rng.integers(1, 20))):
            raw[int(rng.integers(len(raw)))] = int(rng.integers(256))
        return bytes(raw), 'random bytes'
    if what == 'laughs':
        levels = int(rng.integers(3, 10))
        lines = ['l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
        for k in range(1, levels):
            lines.append(f'l{k}: &l{k} [' + ', '.join([f'*l{k - 1}'] * 9) + ']')
        lines.append(f'name: *l{levels - 1}')
        return ('\n'.join(lines) + '\n' + text).encode(), f'billion laughs {levels}'
    if what == 'deep_text':
        depth = int(rng.choice([33, 999, 1000, 100_000]))
        return (text + f'\ndescription: {"[" * depth}{"]" * depth}\n').encode(), \
            f'deep text {depth}'
    if what == 'merge':
        return (text.replace('weights:', 'w0: &w {fuel: 1}\nweights:\n  <<: *w\n  dummy:', 1)
                .encode()), 'merge key'
    return text.replace('  ', '\t', 3).encode(), 'tabs'


def scenario_cases(n, rng, workdir):
    """
    Return ``n`` seeded scenario-file cases written into ``workdir``.

    Parameters
    ----------
    n : int
        Number of cases.
    rng : numpy.random.Generator or int
        Seed.
    workdir : str or pathlib.Path
        Folder for the files (must exist).

    Returns
    -------
    list of Case
        The cases, each running ``agwo plan --scenario FILE --json OUT --quiet``.

    """
    import copy

    rng = np.random.default_rng(rng)
    workdir = Path(workdir)
    bases = _base_scenarios()
    cases = []
    for k in range(n):
        base = bases[int(rng.integers(len(bases)))]
        data = copy.deepcopy(base)
        file = workdir / f's{k:05d}.yaml'
        if rng.random() < 0.15:
            raw, label = _raw_mutation(_dump(data), rng)
            file.write_bytes(raw)
        else:
            labels = []
            for _ in range(int(rng.integers(1, 3))):
                label = _mutate(data, rng)
                depth = 0
                if isinstance(label, tuple):
                    label, depth = label
                labels.append(label)
            text = _dump(data)
            if depth > 30:                   # written as text: deeper than the dumper nests
                text += f'\nzz_deep: {"[" * depth}{"]" * depth}\n'
            file.write_text(text, encoding='utf-8')
            label = '; '.join(labels)
        out = workdir / f's{k:05d}.json'
        cases.append(Case('scenario', f'{base["name"]}: {label}',
                          ['plan', '--scenario', str(file), '--json', str(out), '--quiet']))
    return cases


def _write_raster(file, data, transform, crs, nodata=None, dtype='float32', **extra):
    import rasterio

    count = 1 if data.ndim == 2 else data.shape[0]
    arr = data.reshape(count, data.shape[-2], data.shape[-1])
    with rasterio.open(file, 'w', driver='GTiff', width=arr.shape[2], height=arr.shape[1],
                       count=count, dtype=dtype, crs=crs, transform=transform,
                       nodata=nodata, **extra) as ds:
        ds.write(arr.astype(dtype))


def raster_cases(n, rng, workdir):
    """
    Return ``n`` seeded raster cases written into ``workdir``.

    Parameters
    ----------
    n : int
        Number of cases.
    rng : numpy.random.Generator or int
        Seed.
    workdir : str or pathlib.Path
        Folder for the files (must exist).

    Returns
    -------
    list of Case
        The cases, each running ``agwo plan --dem FILE`` (or a raster scenario) with
        start and goal inside the raster's local frame.

    """
    from rasterio.transform import Affine

    rng = np.random.default_rng(rng)
    workdir = Path(workdir)
    kinds = ['normal', 'tiny', 'one_pixel', 'one_row', 'nan_all', 'nodata_all', 'nan_part',
             'geographic', 'polar', 'feet', 'no_crs', 'rotated', 'sheared', 'south_up',
             'identity', 'huge_vrt', 'sparse_huge', 'tiny_cells', 'huge_cells', 'inf_values',
             'huge_values', 'int16', 'multiband', 'corrupt', 'truncated', 'constant',
             'scenario_opts']
    cases = []
    for k in range(n):
        kind = kinds[k % len(kinds)] if k < len(kinds) else kinds[int(rng.integers(len(kinds)))]
        file = workdir / f'r{k:05d}.tif'
        rows, cols = int(rng.integers(20, 120)), int(rng.integers(20, 120))
        cell = float(rng.choice([1.0, 5.0, 30.0]))
        heights = rng.uniform(0, 200, (rows, cols))
        crs = 'EPSG:32648'
        transform = Affine(cell, 0, 500000, 0, -cell, 9000000 - 100000 * k % 7)
        nodata = None
        dtype = 'float32'
        if kind == 'tiny':
            heights = heights[:2, :2]
        elif kind == 'one_pixel':
            heights = heights[:1, :1]
        elif kind == 'one_row':
            heights = heights[:1]
        elif kind == 'nan_all':
            heights[:] = np.nan
        elif kind == 'nodata_all':
            heights[:] = -9999
            nodata = -9999
        elif kind == 'nan_part':
            heights[rng.random(heights.shape) < 0.7] = np.nan
        elif kind == 'geographic':
            crs = 'EPSG:4326'
            transform = Affine(1e-4, 0, 105.6, 0, -1e-4, -10.4)
            cell = 11.0
        elif kind == 'polar':
            crs = 'EPSG:4326'
            transform = Affine(1e-3, 0, 10.0, 0, -1e-4, 89.99)
            cell = 11.0
        elif kind == 'feet':
            crs = 'EPSG:2227'
            transform = Affine(cell / 0.3048, 0, 6e6, 0, -cell / 0.3048, 2e6)
        elif kind == 'no_crs':
            crs = None
        elif kind == 'rotated':
            angle = float(rng.uniform(5, 60))
            transform = Affine.translation(500000, 9000000) * Affine.rotation(angle) * \
                Affine.scale(cell, -cell)
        elif kind == 'sheared':
            transform = Affine(cell, cell * 0.5, 500000, 0, -cell, 9000000)
        elif kind == 'south_up':
            transform = Affine(cell, 0, 500000, 0, cell, 9000000)
        elif kind == 'identity':
            transform = Affine.identity()
        elif kind == 'tiny_cells':
            cell = 1e-6
            transform = Affine(cell, 0, 500000, 0, -cell, 9000000)
        elif kind == 'huge_cells':
            cell = float(rng.choice([1e6, 1e9]))
            transform = Affine(cell, 0, 500000, 0, -cell, 9000000)
        elif kind == 'inf_values':
            heights[rng.random(heights.shape) < 0.1] = np.inf
        elif kind == 'huge_values':
            heights *= float(rng.choice([1e30, -1e30, 1e7]))
        elif kind == 'int16':
            dtype = 'int16'
            nodata = -32768
            heights[rng.random(heights.shape) < 0.2] = -32768
        elif kind == 'constant':
            heights[:] = 42.0
        if kind == 'huge_vrt':
            small = workdir / f'r{k:05d}_src.tif'
            _write_raster(small, heights, transform, crs)
            side = int(rng.choice([5000, 100_000, 1_000_000, 10_000_000]))
            file = workdir / f'r{k:05d}.vrt'
            file.write_text(
                f'<VRTDataset rasterXSize="{side}" rasterYSize="{side}"><SRS>{crs}</SRS>'
                f'<GeoTransform>500000, 1, 0, 9000000, 0, -1</GeoTransform>'
                '<VRTRasterBand dataType="Float32" band="1"><SimpleSource>'
                f'<SourceFilename relativeToVRT="1">{small.name}</SourceFilename>'
                '<SourceBand>1</SourceBand>'
                f'<SrcRect xOff="0" yOff="0" xSize="{cols}" ySize="{rows}"/>'
                f'<DstRect xOff="0" yOff="0" xSize="{side}" ySize="{side}"/>'
                '</SimpleSource></VRTRasterBand></VRTDataset>', encoding='utf-8')
            cell, rows, cols = 1.0, 50, 50
        elif kind == 'sparse_huge':
            import rasterio

            side = int(rng.choice([4100, 16000, 40000]))
            with rasterio.open(file, 'w', driver='GTiff', width=side, height=side, count=1,
                               dtype='float32', crs=crs, transform=Affine(1, 0, 5e5, 0, -1, 9e6),
                               tiled=True, blockxsize=256, blockysize=256, sparse_ok=True,
                               compress='deflate'):
                pass
            cell, rows, cols = 1.0, 50, 50
        elif kind == 'corrupt':
            file.write_bytes(rng.integers(0, 256, 5000, dtype=np.uint8).tobytes())
        elif kind == 'truncated':
            _write_raster(file, heights, transform, crs)
            raw = file.read_bytes()
            file.write_bytes(raw[:len(raw) // 3])
        elif kind == 'multiband':
            _write_raster(file, np.stack([heights, heights + 10]), transform, crs)
        else:
            _write_raster(file, heights, transform, crs, nodata=nodata, dtype=dtype)
        width_m = max(cell * (min(cols, rows) - 1), 2 * cell)
        start = f'{0.1 * width_m:.3f},{0.2 * width_m:.3f},{260 + 0.0 * width_m:.1f}'
        goal = f'{0.8 * width_m:.3f},{0.7 * width_m:.3f},{300:.1f}'
        if kind == 'scenario_opts':
            _write_raster(file, heights, transform, crs)
            terrain = {'type': 'raster', 'path': str(file)}
            option = ['resolution', 'bounds', 'band', 'resampling', 'nodata_fill'][
                int(rng.integers(5))]
            terrain[option] = {'resolution': [0.001, 1e-7, 1e8, 2 * cell][int(rng.integers(4))],
                               'bounds': [500000, 8999000, 500000 + 10 * cell, 9000000],
                               'band': int(rng.choice([1, 2])), 'resampling': 'average',
                               'nodata_fill': 'max'}[option]
            scen = workdir / f'r{k:05d}.yaml'
            scen.write_text(_dump({'name': f'r{k}', 'terrain': terrain,
                                   'start': [float(v) for v in start.split(',')],
                                   'goal': [float(v) for v in goal.split(',')],
                                   'optimizer': dict(_FAST)}), encoding='utf-8')
            argv = ['plan', '--scenario', str(scen)]
            kind = f'scenario_opts {option}'
        else:
            argv = ['plan', '--dem', str(file), '--start', start, '--goal', goal,
                    '--iters', '25', '--pop', '12', '--seed', '1']
        out = workdir / f'r{k:05d}.json'
        cases.append(Case('raster', kind, argv + ['--json', str(out), '--quiet']))
    return cases


def cli_cases(workdir):
    """
    Return the fixed command-line cases (the measured ones of the fuzzing report).

    Parameters
    ----------
    workdir : str or pathlib.Path
        Folder for the files (must exist).

    Returns
    -------
    list of Case
        The cases.

    """
    workdir = Path(workdir)
    paper = ['plan', '--iters', '25', '--pop', '12', '--seed', '1', '--quiet']
    blocker = workdir / 'a_file'
    blocker.write_text('x', encoding='utf-8')
    cases = [
        Case('cli', 'json into a missing folder', paper + ['--json', str(workdir / 'no/x.json')]),
        Case('cli', 'json under a file', paper + ['--json', str(blocker / 'x.json')]),
        Case('cli', 'json is a folder', paper + ['--json', str(workdir)]),
        Case('cli', 'json in /proc', paper + ['--json', '/proc/agwo.json']),
        Case('cli', 'plot is a file', paper + ['--plot', str(blocker)]),
        Case('cli', 'plot under a missing folder', paper + ['--plot', str(workdir / 'n/m')]),
        Case('cli', 'plot in /proc', paper + ['--plot', '/proc/agwo']),
        Case('cli', 'long scenario path', paper + ['--scenario', '/' + 'a' * 5000]),
        Case('cli', 'long dem path', paper + ['--dem', '/' + 'b' * 5000, '--start', '0,0,0',
                                              '--goal', '1,1,1']),
        Case('cli', 'pop 1e9', paper + ['--pop', '1000000000']),
        Case('cli', 'iters 1e12', paper + ['--iters', '1000000000000']),
        Case('cli', 'waypoints 1e6', paper + ['--waypoints', '1000000']),
        Case('cli', 'waypoints 1e9', paper + ['--waypoints', '1000000000']),
        Case('cli', 'seed 2**70', paper + ['--seed', str(2 ** 70)]),
        Case('cli', 'time budget inf', paper + ['--time-budget', 'inf']),
        Case('cli', 'h-min nan', paper + ['--h-min', 'nan']),
        Case('cli', 'goal z 1e6', paper + ['--goal', '21000,10000,1000000']),
        Case('cli', 'start 1e300', paper + ['--start', '1e300,0,0']),
        Case('cli', 'scenario is a folder', paper + ['--scenario', str(workdir)]),
        Case('cli', 'scenario /dev/zero', paper + ['--scenario', '/dev/zero']),
    ]
    return cases


def warm_up():
    """
    Import the planner and compile its kernels in this process, so forked children start warm.

    Returns
    -------
    bool
        Whether the tiny warm-up plan succeeded.

    """
    from agwo_planner.cli import main, plan_cmd  # noqa: F401
    from agwo_planner.env import raster, scenario  # noqa: F401
    from agwo_planner.env.model import Environment
    from agwo_planner.env.synthetic import flat_dem
    from agwo_planner.planning.planner import plan, PlannerConfig

    env = Environment.from_dem(flat_dem((20, 20), 10.0))
    return plan(env, (10.0, 10.0, 50.0), (180.0, 180.0, 50.0),
                PlannerConfig(pop_size=6, max_iter=2, seed=0)).success


def run_case(case, *, timeout_s=DEFAULT_TIMEOUT_S, as_limit=DEFAULT_AS_LIMIT, verify=True):
    """
    Run one case in a forked child and return its :class:`Outcome`.

    The child sets ``RLIMIT_AS`` to ``as_limit`` and an alarm of ``timeout_s``, runs
    ``agwo_planner.cli.main.main(case.argv)`` and, on exit code 0 with ``--json``,
    re-verifies the written path against the environment loaded from the same
    arguments (exit ``WRONG_SUCCESS_RC`` if it fails or has too many poses).  An
    exception that escapes ``main`` is printed and gives ``TRACEBACK_RC``.

    Parameters
    ----------
    case : Case
        The input.
    timeout_s : int
        Wall-clock limit of the child in seconds.
    as_limit : int
        Address-space limit of the child in bytes.
    verify : bool
        Re-verify successes.

    Returns
    -------
    Outcome
        What happened.

    """
    read_fd, write_fd = os.pipe()
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:                                         # child
        rc = TRACEBACK_RC
        try:
            os.close(read_fd)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(write_fd, 2)
            import sys

            sys.stdout = open(1, 'w', closefd=False)      # also under pytest's capture
            sys.stderr = open(2, 'w', closefd=False)
            resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))
            signal.alarm(int(timeout_s))
            rc = _child(case, verify)
        except BaseException:                            # noqa: B036 - report anything
            traceback.print_exc()
            rc = TRACEBACK_RC
        finally:
            try:
                import sys

                sys.stderr.flush()
            finally:
                os._exit(rc)
    os.close(write_fd)
    chunks = []
    with io.open(read_fd, 'rb') as stream:
        while True:
            chunk = stream.read(65536)
            if not chunk:
                break
            if sum(map(len, chunks)) < 64_000:
                chunks.append(chunk)
    _, status, usage = os.wait4(pid, 0)
    seconds = time.perf_counter() - t0
    rc = os.waitstatus_to_exitcode(status)
    text = b''.join(chunks).decode('utf-8', 'replace')
    if len(text) > 4000:
        text = text[:2000] + '\n...\n' + text[-2000:]
    return Outcome(case, rc, seconds, usage.ru_maxrss / 1024.0, text)


def _child(case, verify):
    import json
    import warnings

    from agwo_planner.cli.main import build_parser, main

    warnings.simplefilter('ignore')      # warnings are not errors; tracebacks are counted
    rc = main(list(case.argv))
    if rc != 0 or not verify or '--json' not in case.argv:
        return rc
    from agwo_planner.cli.plan_cmd import load_problem
    from agwo_planner.limits import MAX_PATH_POSES
    from agwo_planner.planning.cost import Limits
    from agwo_planner.planning.verify import verify_path

    doc = json.loads(Path(case.argv[case.argv.index('--json') + 1]).read_text('utf-8'))
    args = build_parser().parse_args(list(case.argv))
    env = load_problem(args)[0]
    path = np.asarray(doc['path'], dtype=float)
    report = verify_path(env, path, d_t_min=doc['d_t_min'], limits=Limits(**doc['limits']))
    if not doc['success'] or not report.ok or len(path) > MAX_PATH_POSES:
        print(f'wrong success: {report.code} {report.reason}; {len(path)} poses',
              file=__import__('sys').stderr)
        return WRONG_SUCCESS_RC
    return rc


def summarize(outcomes):
    """
    Return the counts of a fuzz run as a JSON-ready dict.

    Parameters
    ----------
    outcomes : list of Outcome
        What the cases did.

    Returns
    -------
    dict
        ``inputs`` per kind, ``exit_codes``, ``tracebacks``, ``over_60_s``,
        ``wrong_successes``, ``multi_line_errors`` (exit 2 without exactly one error
        line), ``out_of_memory``, ``max_rss_mb``, ``max_seconds`` and examples of every
        problem.

    """
    kinds = {}
    codes = {}
    for o in outcomes:
        kinds[o.case.kind] = kinds.get(o.case.kind, 0) + 1
        codes[str(o.rc)] = codes.get(str(o.rc), 0) + 1
    problems = {
        'tracebacks': [o for o in outcomes if o.traceback],
        'over_60_s': [o for o in outcomes if o.seconds > 60.0 or o.timed_out],
        'wrong_successes': [o for o in outcomes if o.rc == WRONG_SUCCESS_RC],
        'multi_line_errors': [o for o in outcomes if o.rc == 2 and len(o.error_lines) != 1],
        'out_of_memory': [o for o in outcomes if 'out of memory' in o.stderr],
        'unexpected_exit_codes': [o for o in outcomes if o.rc not in (0, 1, 2)],
    }
    top = max(outcomes, key=lambda o: o.max_rss_mb) if outcomes else None
    slow = max(outcomes, key=lambda o: o.seconds) if outcomes else None
    out = {'inputs': len(outcomes), 'by_kind': kinds, 'exit_codes': codes}
    out.update({name: len(items) for name, items in problems.items()})
    out['max_rss_mb'] = round(top.max_rss_mb, 1) if top else math.nan
    out['max_rss_case'] = f'{top.case.kind}: {top.case.label}' if top else None
    out['max_seconds'] = round(slow.seconds, 2) if slow else math.nan
    out['slowest_case'] = f'{slow.case.kind}: {slow.case.label}' if slow else None
    out['examples'] = {name: [{'kind': o.case.kind, 'label': o.case.label[:200], 'rc': o.rc,
                               'stderr': o.stderr[-600:]} for o in items[:5]]
                       for name, items in problems.items() if items}
    return out
