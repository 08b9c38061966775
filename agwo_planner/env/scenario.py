# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Scenario files: terrain, threats, start, goal, weights and planner settings in one YAML file.

A scenario is a YAML mapping (all lengths in metres, map frame x east, y north,
z up; angles in degrees)::

    name: paper                      # optional, default the file name
    description: free text           # optional
    terrain:                         # required
      type: synthetic                # flat | synthetic | raster
      size: [21000, 20000]           # flat/synthetic: width (x), depth (y); multiples of cell
      cell: 100                      # flat/synthetic: node spacing
      elevation: 0                   # flat only (default 0)
      seed: 7                        # synthetic: generator seed (default 0)
      relief_m: 300                  # synthetic: highest minus lowest node (default 300)
      base_m: 0                      # synthetic: lowest node (default 0)
      feature_m: 2000                # synthetic: hill half-width (default 10 % of shorter side)
      # raster only:
      # path: dem.tif                # absolute, relative to this file or to a folder in
      #                              # $AGWO_DATA_DIR, ${VAR}/dem.tif, or
      #                              # package://agwo_planner/data/dem.tif
      # band: 1
      # resolution: 20               # resample to this cell size (default: the raster's own)
      # resampling: max              # rasterio resampling name (default max when coarsening)
      # bounds: [left, bottom, right, top]   # crop, in the raster's CRS units
      # assume_crs: EPSG:32648       # only for rasters without a CRS
      # nodata_fill: nearest         # nearest | min | max
      # height_scale: 1.0            # raster value -> metres (0.3048 for feet)
    origin: [lat, lon, alt]          # optional, flat/synthetic only: geodetic origin of (0, 0, 0)
    h_min: 0                         # eq. 1 minimum flight altitude added to the DEM (default 0)
    peaks:                           # eq. 2 threat peaks, fused with the DEM by max (eq. 3);
      - {x: 8000, y: 9500, height: 4200, sigma_x: 1800, sigma_y: 1600}   # each also a cone
    cones:                           # optional extra cone threats (eqs. 6-7)
      - {x: 1000, y: 2000, apex_z: 400, base_z: 100, base_radius: 300}   # base_z default Z1 there
    no_fly:                          # vertical cylinders; z_min/z_max optional (default unbounded)
      - {x: 3000, y: 2000, radius: 250, z_min: 0, z_max: 1000}
    start: [0, 10000, 3000]          # or start_geo: [lat, lon, alt] (raster terrain only)
    goal: [21000, 10000, 2000]       # or goal_geo: [lat, lon, alt]
    weights: {fuel: 1, threat: 10, fuel_per_km: 1}   # eq. 4 weights and c1 of eq. 5
    d_t_min: 10                      # eq. 7 (default 10)
    d_t_max: 300                     # eq. 7 (default 300)
    optimizer:                       # optional; keys passed through to the planner
      {algorithm: agwo3, preset: corrected, pop_size: 30, max_iter: 500, seed: 1,
       n_waypoints: 6, encoding: stations, time_budget_s: null}
    limits:                          # optional; null or absent = no limit
      {max_climb_deg: 30, max_turn_deg: 90, max_agl_m: 500, ceiling_m: 5000}

Every problem is reported as one :class:`ScenarioError` whose message starts with
the file and the field path, for example
``paper.yaml: peaks[2].sigma_x must be > 0, got -5``.
"""

import dataclasses
from dataclasses import dataclass
import importlib.resources
import importlib.util
import math
import os
from pathlib import Path
import re
from typing import Optional, Tuple

from agwo_planner.env.model import ConeThreat, Environment, GaussianPeak, NoFlyZone
from agwo_planner.env.raster import load_raster, NODATA_FILLS, parse_crs, RasterDEM
from agwo_planner.env.synthetic import flat_dem, synthetic_dem
from agwo_planner.limits import (check_grid_cells, check_threat_fusion, MAX_ABS_M, MAX_ITER,
                                 MAX_POP_SIZE, MAX_SCENARIO_BYTES, MAX_SEED, MAX_TEXT_CHARS,
                                 MAX_THREATS, MAX_TIME_BUDGET_S, MAX_WAYPOINTS, MAX_YAML_DEPTH,
                                 shown)
from agwo_planner.optim.registry import canonical_name
import numpy as np
import yaml

#: Environment variable: folders (``os.pathsep``-separated) searched for relative raster paths.
DATA_DIR_ENV = 'AGWO_DATA_DIR'

#: Terrain sources.
TERRAIN_TYPES = ('flat', 'synthetic', 'raster')

TOP_KEYS = ('name', 'description', 'terrain', 'origin', 'h_min', 'peaks', 'cones', 'no_fly',
            'start', 'goal', 'start_geo', 'goal_geo', 'weights', 'd_t_min', 'd_t_max',
            'optimizer', 'limits')
TERRAIN_KEYS = {
    'flat': ('type', 'size', 'cell', 'elevation'),
    'synthetic': ('type', 'size', 'cell', 'seed', 'relief_m', 'base_m', 'feature_m'),
    'raster': ('type', 'path', 'band', 'resolution', 'resampling', 'bounds', 'assume_crs',
               'nodata_fill', 'height_scale'),
}
PEAK_KEYS = ('x', 'y', 'height', 'sigma_x', 'sigma_y')
CONE_KEYS = ('x', 'y', 'apex_z', 'base_z', 'base_radius')
NO_FLY_KEYS = ('x', 'y', 'radius', 'z_min', 'z_max')
WEIGHT_KEYS = ('fuel', 'threat', 'fuel_per_km')
OPTIMIZER_KEYS = ('algorithm', 'preset', 'pop_size', 'max_iter', 'seed', 'n_waypoints',
                  'encoding', 'time_budget_s')
LIMIT_KEYS = ('max_climb_deg', 'max_turn_deg', 'max_agl_m', 'ceiling_m')
#: Every key :attr:`Scenario.planner_options` can hold.
PLANNER_OPTION_KEYS = OPTIMIZER_KEYS + ('fuel_weight', 'threat_weight', 'fuel_per_km',
                                        'd_t_min', 'd_t_max') + LIMIT_KEYS

#: Paper values (section VI) used when a scenario leaves them out.
DEFAULT_WEIGHTS = {'fuel': 1.0, 'threat': 10.0, 'fuel_per_km': 1.0}
DEFAULT_D_T_MIN = 10.0
DEFAULT_D_T_MAX = 300.0

_PACKAGE_SCENARIOS = ('data', 'scenarios')


class ScenarioError(ValueError):
    """
    A scenario file or mapping that cannot be used.

    Parameters
    ----------
    message : str
        What is wrong, starting with the field path.
    field : str, optional
        Dotted field path (``peaks[2].sigma_x``); None for file-level problems.
    source : str, optional
        The scenario file, prefixed to the message.

    Attributes
    ----------
    field : str or None
        The field path.
    source : str or None
        The scenario file.
    reason : str
        The message without the file prefix.

    """

    def __init__(self, message, field=None, source=None):
        self.reason = message
        self.field = field
        self.source = source
        super().__init__(f'{_short(source)}: {message}' if source else message)


@dataclass(frozen=True, eq=False)
class Scenario:
    """
    A loaded, validated scenario.

    Attributes
    ----------
    name : str
        Scenario name.
    environment : Environment
        Fused terrain, cones (the peaks' equivalent cones plus explicit ones) and no-fly zones.
    start, goal : numpy.ndarray
        ``(x, y, z)`` in map metres, shape ``(3,)``.
    d_t_min, d_t_max : float
        Distances of eq. 7 in metres.
    weights : dict
        ``fuel``, ``threat`` and ``fuel_per_km``.
    optimizer : dict
        The ``optimizer`` keys the file sets (subset of :data:`OPTIMIZER_KEYS`).
    limits : dict
        The ``limits`` keys the file sets (subset of :data:`LIMIT_KEYS`, None = no limit).
    description : str
        Free text.
    terrain : dict
        Normalised terrain specification (as written back by :func:`scenario_to_dict`).
    peaks : tuple of GaussianPeak
        The eq. 2 peaks.
    cones : tuple of ConeThreat
        The explicit cones only (not the peaks' equivalent cones).
    start_geo, goal_geo : tuple of float, optional
        ``(lat, lon, alt)`` when the file gave the end point that way.
    raster : RasterDEM, optional
        The loaded raster (grid, georeference, no-data count) for raster terrain.
    source : str, optional
        The file the scenario was loaded from.

    """

    name: str
    environment: Environment
    start: np.ndarray
    goal: np.ndarray
    d_t_min: float = DEFAULT_D_T_MIN
    d_t_max: float = DEFAULT_D_T_MAX
    weights: dict = dataclasses.field(default_factory=lambda: dict(DEFAULT_WEIGHTS))
    optimizer: dict = dataclasses.field(default_factory=dict)
    limits: dict = dataclasses.field(default_factory=dict)
    description: str = ''
    terrain: dict = dataclasses.field(default_factory=dict)
    peaks: Tuple[GaussianPeak, ...] = ()
    cones: Tuple[ConeThreat, ...] = ()
    start_geo: Optional[Tuple[float, float, float]] = None
    goal_geo: Optional[Tuple[float, float, float]] = None
    raster: Optional[RasterDEM] = dataclasses.field(default=None, repr=False)
    source: Optional[str] = None

    @property
    def georef(self):
        """Return the raster's :class:`GeoReference`, or None for flat/synthetic terrain."""
        return self.raster.georef if self.raster is not None else None

    @property
    def planner_options(self):
        """
        Return optimizer settings, weights, eq. 7 distances and limits in one flat dict.

        Keys are a subset of :data:`PLANNER_OPTION_KEYS`: ``fuel_weight``,
        ``threat_weight``, ``fuel_per_km``, ``d_t_min`` and ``d_t_max`` are always
        present; optimizer and limit keys only when the file sets them.
        """
        opts = dict(self.optimizer)
        opts.update(fuel_weight=self.weights['fuel'], threat_weight=self.weights['threat'],
                    fuel_per_km=self.weights['fuel_per_km'], d_t_min=self.d_t_min,
                    d_t_max=self.d_t_max)
        opts.update(self.limits)
        return opts


def load_scenario(path):
    """
    Load and validate a scenario file.

    Parameters
    ----------
    path : str or os.PathLike
        YAML file, or ``package://agwo_planner/data/scenarios/<name>.yaml``.

    Returns
    -------
    Scenario
        The scenario.

    Raises
    ------
    ScenarioError
        If the file cannot be read or parsed, or any field is invalid.

    """
    text = os.fspath(path)
    try:
        if text.startswith('package://'):
            file, _ = _resolve_path(text, None, 'scenario')
        else:
            file = Path(text)
        raw = _read_text(file)
        try:
            data = yaml.load(raw, Loader=_UniqueKeyLoader)      # a SafeLoader subclass
        except yaml.YAMLError as exc:
            raise ScenarioError(f'invalid YAML: {_yaml_problem(exc)}') from None
        except ValueError as exc:       # e.g. an integer of more than 4300 digits
            raise ScenarioError(f'invalid YAML: {shown(str(exc))}') from None
        if data is None:
            raise ScenarioError('scenario file is empty')
        return scenario_from_dict(data, base_dir=file.parent, default_name=file.stem,
                                  source=str(file))
    except ScenarioError as exc:
        raise ScenarioError(exc.reason, exc.field, text) from None


def _read_text(file):
    """Return the text of a scenario file of at most MAX_SCENARIO_BYTES bytes."""
    try:
        with open(file, 'rb') as stream:
            data = stream.read(MAX_SCENARIO_BYTES + 1)
    except FileNotFoundError:
        raise ScenarioError('scenario file not found') from None
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ScenarioError(f'scenario file cannot be read: {reason}') from None
    if len(data) > MAX_SCENARIO_BYTES:
        raise ScenarioError(f'scenario file is larger than the limit of {MAX_SCENARIO_BYTES} '
                            'bytes')
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ScenarioError(f'scenario file cannot be read: not UTF-8 text ({exc.reason} at '
                            f'byte {exc.start})') from None


def _short(text):
    """Return ``text`` (a file name) cut to at most about 160 characters."""
    text = str(text)
    return text if len(text) <= 160 else f'{text[:100]}...{text[-57:]}'


def scenario_from_dict(data, *, base_dir=None, default_name='scenario', source=None):
    """
    Validate a scenario mapping (the parsed YAML) and build the :class:`Scenario`.

    Parameters
    ----------
    data : dict
        The scenario mapping.
    base_dir : str or os.PathLike, optional
        Folder relative raster paths are resolved against (the YAML file's folder);
        default the current directory.
    default_name : str
        Name used when the mapping has no ``name``.
    source : str, optional
        Recorded as :attr:`Scenario.source`.

    Returns
    -------
    Scenario
        The scenario.

    Raises
    ------
    ScenarioError
        On the first invalid field, naming it.

    """
    top = _mapping(data, '', TOP_KEYS, required=('terrain',))
    name = _string(top.get('name', default_name), 'name')
    description = _string(top.get('description', ''), 'description', empty=True)
    base = Path(base_dir) if base_dir is not None else None
    terrain, dem, raster = _terrain(top['terrain'], base)
    origin = None
    if 'origin' in top:
        if raster is not None:
            raise ScenarioError('origin is derived from the raster for raster terrain; remove it',
                                'origin')
        origin = _geo(top['origin'], 'origin')
    h_min = _number(top.get('h_min', 0.0), 'h_min', ge=0)
    peaks = tuple(_peak(item, f'peaks[{k}]') for k, item in enumerate(_list(top, 'peaks')))
    try:
        check_threat_fusion(len(peaks), dem.heights.size)
    except ValueError as exc:
        raise ScenarioError(str(exc), 'peaks') from None
    no_fly = tuple(_no_fly(item, f'no_fly[{k}]') for k, item in enumerate(_list(top, 'no_fly')))
    cones = tuple(_cone(item, f'cones[{k}]', dem, h_min)
                  for k, item in enumerate(_list(top, 'cones')))
    start, start_geo = _end_point(top, 'start', raster)
    goal, goal_geo = _end_point(top, 'goal', raster)
    weights = dict(DEFAULT_WEIGHTS)
    for key, value in _mapping(_optional(top, 'weights'), 'weights', WEIGHT_KEYS).items():
        weights[key] = _number(value, f'weights.{key}', gt=0 if key == 'fuel_per_km' else None,
                               ge=None if key == 'fuel_per_km' else 0)
    d_t_min = _number(top.get('d_t_min', DEFAULT_D_T_MIN), 'd_t_min', ge=0)
    d_t_max = _number(top.get('d_t_max', DEFAULT_D_T_MAX), 'd_t_max')
    if not d_t_max > d_t_min:
        raise ScenarioError(f'd_t_max must be > d_t_min ({d_t_min:g}), got {d_t_max:g}',
                            'd_t_max')
    optimizer = _optimizer(_optional(top, 'optimizer'))
    limits = _limits(_optional(top, 'limits'))
    try:        # from_dem rejects a peak too narrow for the terrain cell
        if raster is not None:
            env = raster.environment(h_min=h_min, peaks=peaks, no_fly=no_fly, name=name)
        else:
            env = Environment.from_dem(dem, h_min=h_min, peaks=peaks, no_fly=no_fly,
                                       origin=origin, name=name)
    except ValueError as exc:
        raise ScenarioError(f'peaks: {exc}', 'peaks') from None
    if cones:
        env = dataclasses.replace(env, cones=env.cones + cones)
    return Scenario(name, env, start, goal, d_t_min, d_t_max, weights, optimizer, limits,
                    description, terrain, peaks, cones, start_geo, goal_geo, raster, source)


def scenario_to_dict(scenario):
    """
    Return the scenario as a mapping in the file format (plain Python types).

    Loading the result with :func:`scenario_from_dict` gives an equivalent scenario.
    Raster paths are written as given when they are absolute, ``package://`` or
    found through ``$AGWO_DATA_DIR``; paths relative to the original file are
    written as absolute paths.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    dict
        The scenario mapping.

    """
    out = {'name': scenario.name}
    if scenario.description:
        out['description'] = scenario.description
    out['terrain'] = dict(scenario.terrain)
    env = scenario.environment
    if scenario.raster is None and env.origin is not None:
        out['origin'] = [float(v) for v in env.origin]
    out['h_min'] = float(env.h_min)
    out['peaks'] = [{k: float(getattr(p, k)) for k in PEAK_KEYS} for p in scenario.peaks]
    if scenario.cones:
        out['cones'] = [{k: float(getattr(c, k)) for k in CONE_KEYS} for c in scenario.cones]
    out['no_fly'] = []
    for zone in env.no_fly:
        item = {k: float(getattr(zone, k)) for k in ('x', 'y', 'radius')}
        for k in ('z_min', 'z_max'):
            if math.isfinite(getattr(zone, k)):
                item[k] = float(getattr(zone, k))
        out['no_fly'].append(item)
    for role in ('start', 'goal'):
        geo = getattr(scenario, f'{role}_geo')
        if geo is not None:
            out[f'{role}_geo'] = [float(v) for v in geo]
        else:
            out[role] = [float(v) for v in getattr(scenario, role)]
    out['weights'] = {k: float(scenario.weights[k]) for k in WEIGHT_KEYS}
    out['d_t_min'] = float(scenario.d_t_min)
    out['d_t_max'] = float(scenario.d_t_max)
    if scenario.optimizer:
        out['optimizer'] = dict(scenario.optimizer)
    if scenario.limits:
        out['limits'] = dict(scenario.limits)
    return out


def dump(scenario, path=None):
    """
    Return the scenario as YAML text, and write it to ``path`` if given.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    path : str or os.PathLike, optional
        File to write.

    Returns
    -------
    str
        The YAML text.

    """
    text = yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False, default_flow_style=None,
                          width=99)
    if path is not None:
        Path(path).write_text(text, encoding='utf-8')
    return text


def packaged_scenario_path(name='paper'):
    """
    Return the path of a scenario shipped with the package (``paper``, ``christmas``).

    Parameters
    ----------
    name : str
        Scenario name, with or without ``.yaml``.

    Returns
    -------
    pathlib.Path
        The file.

    Raises
    ------
    ValueError
        If no such scenario is shipped.

    """
    folder = Path(str(importlib.resources.files('agwo_planner').joinpath(*_PACKAGE_SCENARIOS)))
    file = folder / (name if str(name).endswith('.yaml') else f'{name}.yaml')
    if not file.is_file():
        available = sorted(p.stem for p in folder.glob('*.yaml'))
        raise ValueError(f'name must be a packaged scenario ({", ".join(available)}), '
                         f'got {shown(name)}')
    return file


# --------------------------------------------------------------------------- terrain


def _terrain(spec, base_dir):
    spec = _mapping(spec, 'terrain', None, required=('type',))
    kind = _choice(spec['type'], 'terrain.type', TERRAIN_TYPES)
    spec = _mapping(spec, 'terrain', TERRAIN_KEYS[kind], label=f'terrain (type {kind})')
    if kind == 'raster':
        return _raster_terrain(spec, base_dir)
    for key in ('size', 'cell'):
        if key not in spec:
            raise ScenarioError(f'terrain.{key} is required for terrain type {kind}',
                                f'terrain.{key}')
    cell = _number(spec['cell'], 'terrain.cell', gt=0)
    size = _vector(spec['size'], 'terrain.size', 2, '[width, depth] in metres')
    for k, extent in enumerate(size):
        if not extent > 0:
            raise ScenarioError(f'terrain.size[{k}] must be > 0, got {extent:g}',
                                f'terrain.size[{k}]')
    try:
        check_grid_cells(size[1] / cell + 1, size[0] / cell + 1, f'terrain.cell {cell:g}',
                         '; use a larger cell')
    except ValueError as exc:
        raise ScenarioError(str(exc), 'terrain.cell') from None
    nodes = []
    for k, extent in enumerate(size):
        n = extent / cell
        if abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ScenarioError(f'terrain.size[{k}] ({extent:g}) must be a multiple of '
                                f'terrain.cell ({cell:g})', f'terrain.size[{k}]')
        nodes.append(int(round(n)) + 1)
    shape = (nodes[1], nodes[0])
    norm = {'type': kind, 'size': size, 'cell': cell}
    if kind == 'flat':
        norm['elevation'] = _number(spec.get('elevation', 0.0), 'terrain.elevation')
        return norm, flat_dem(shape, cell, elevation_m=norm['elevation']), None
    norm['seed'] = _integer(spec.get('seed', 0), 'terrain.seed', ge=0, le=MAX_SEED)
    norm['relief_m'] = _number(spec.get('relief_m', 300.0), 'terrain.relief_m', ge=0)
    norm['base_m'] = _number(spec.get('base_m', 0.0), 'terrain.base_m')
    if spec.get('feature_m') is not None:
        norm['feature_m'] = _number(spec['feature_m'], 'terrain.feature_m', gt=0)
    try:
        dem = synthetic_dem(shape, cell, rng=np.random.default_rng(norm['seed']),
                            relief_m=norm['relief_m'], base_m=norm['base_m'],
                            feature_m=norm.get('feature_m'))
    except ValueError as exc:
        raise ScenarioError(f'terrain: {exc}', 'terrain.feature_m') from None
    return norm, dem, None


def _raster_terrain(spec, base_dir):
    if 'path' not in spec:
        raise ScenarioError('terrain.path is required for terrain type raster', 'terrain.path')
    text = _string(spec['path'], 'terrain.path')
    file, how = _resolve_path(text, base_dir, 'terrain.path')
    kwargs = {}
    norm = {'type': 'raster', 'path': text if how != 'relative' else str(file)}
    if 'band' in spec:
        kwargs['band'] = norm['band'] = _integer(spec['band'], 'terrain.band', ge=1, le=65535)
    if spec.get('resolution') is not None:
        kwargs['target_resolution'] = norm['resolution'] = _number(
            spec['resolution'], 'terrain.resolution', gt=0)
    if spec.get('resampling') is not None:
        from rasterio.enums import Resampling      # only for raster terrain (~0.1 s import)

        kwargs['resampling'] = norm['resampling'] = _choice(
            spec['resampling'], 'terrain.resampling', tuple(Resampling.__members__))
    if spec.get('bounds') is not None:
        bounds = _vector(spec['bounds'], 'terrain.bounds', 4, '[left, bottom, right, top]')
        if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
            raise ScenarioError(f'terrain.bounds must have left < right and bottom < top, got '
                                f'{bounds}', 'terrain.bounds')
        kwargs['bounds'] = norm['bounds'] = bounds
    if spec.get('assume_crs') is not None:
        value = spec['assume_crs']
        try:
            parse_crs(value, 'terrain.assume_crs')
        except ValueError as exc:
            raise ScenarioError(str(exc), 'terrain.assume_crs') from None
        kwargs['assume_crs'] = norm['assume_crs'] = value
    if 'nodata_fill' in spec:
        kwargs['nodata_fill'] = norm['nodata_fill'] = _choice(
            spec['nodata_fill'], 'terrain.nodata_fill', NODATA_FILLS)
    if 'height_scale' in spec:
        kwargs['height_scale'] = norm['height_scale'] = _number(
            spec['height_scale'], 'terrain.height_scale', gt=0)
    try:
        raster = load_raster(file, **kwargs)
    except ValueError as exc:
        raise ScenarioError(f'terrain.path: {exc}', 'terrain.path') from None
    return norm, raster.grid, raster


def _resolve_path(text, base_dir, field):
    """Return ``(absolute Path, how)``, how one of package, absolute, relative, data_dir."""
    if len(text) > MAX_TEXT_CHARS:
        raise ScenarioError(f'{field} has {len(text)} characters, at most {MAX_TEXT_CHARS}',
                            field)
    if text.startswith('package://'):
        package, _, rel = text[len('package://'):].partition('/')
        if not package or not rel:
            raise ScenarioError(f'{field} {shown(text)} must look like '
                                'package://<package>/<path>', field)
        try:
            found = importlib.util.find_spec(package) is not None
            file = Path(str(importlib.resources.files(package))) / rel if found else None
        except (ImportError, ValueError, TypeError):    # TypeError: a module, not a package
            found = False
        if not found:
            raise ScenarioError(f'{field} {shown(text)}: package {shown(package)} is not '
                                'installed (or is a module, not a package)', field)
        if not _is_file(file):
            raise ScenarioError(f'{field} {shown(text)}: no file {shown(str(file))}', field)
        return file, 'package'
    expanded = os.path.expanduser(os.path.expandvars(text))
    unset = re.search(r'\$\{?(\w+)', expanded)
    if unset:
        raise ScenarioError(f'{field} {shown(text)} uses the environment variable '
                            f'{unset.group(1)}, which is not set', field)
    rel = Path(expanded)
    if rel.is_absolute():
        if not _is_file(rel):
            raise ScenarioError(f'{field}: file {shown(expanded)} not found', field)
        return rel, 'absolute'
    candidates = [((base_dir if base_dir is not None else Path.cwd()) / rel, 'relative')]
    for folder in os.environ.get(DATA_DIR_ENV, '').split(os.pathsep):
        if folder:
            candidates.append((Path(folder) / rel, 'data_dir'))
    for file, how in candidates:
        if _is_file(file):
            return file.absolute(), how
    looked = ', '.join(shown(str(f.parent)) for f, _ in candidates)
    raise ScenarioError(
        f'{field}: file {shown(text)} not found (looked in {looked}); give an absolute path, a '
        f'path relative to the scenario file, or set {DATA_DIR_ENV} to the folder that holds it',
        field)


def _is_file(path):
    """Return whether ``path`` is a file; False for names the OS rejects (too long, NUL)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


# --------------------------------------------------------------------------- threats


def _peak(item, path):
    m = _mapping(item, path, PEAK_KEYS, required=PEAK_KEYS)
    vals = {k: _number(m[k], f'{path}.{k}') for k in ('x', 'y')}
    for k in ('height', 'sigma_x', 'sigma_y'):
        vals[k] = _number(m[k], f'{path}.{k}', gt=0)
    return GaussianPeak(**vals)


def _no_fly(item, path):
    m = _mapping(item, path, NO_FLY_KEYS, required=('x', 'y', 'radius'))
    x = _number(m['x'], f'{path}.x')
    y = _number(m['y'], f'{path}.y')
    radius = _number(m['radius'], f'{path}.radius', gt=0)
    z_min = -math.inf if m.get('z_min') is None else _number(m['z_min'], f'{path}.z_min')
    z_max = math.inf if m.get('z_max') is None else _number(m['z_max'], f'{path}.z_max')
    if not z_min < z_max:
        raise ScenarioError(f'{path}.z_max must be > z_min ({z_min:g}), got {z_max:g}',
                            f'{path}.z_max')
    return NoFlyZone(x, y, radius, z_min, z_max)


def _cone(item, path, dem, h_min):
    m = _mapping(item, path, CONE_KEYS, required=('x', 'y', 'apex_z', 'base_radius'))
    x = _number(m['x'], f'{path}.x')
    y = _number(m['y'], f'{path}.y')
    apex = _number(m['apex_z'], f'{path}.apex_z')
    radius = _number(m['base_radius'], f'{path}.base_radius', gt=0)
    if m.get('base_z') is not None:
        base = _number(m['base_z'], f'{path}.base_z')
    elif dem.contains(x, y):
        base = float(dem.height(x, y)) + h_min
    else:
        raise ScenarioError(f'{path}.base_z is required when the cone axis ({x:g}, {y:g}) is '
                            'outside the map', f'{path}.base_z')
    if not apex > base:
        raise ScenarioError(f'{path}.apex_z must be above base_z ({base:g}), got {apex:g}',
                            f'{path}.apex_z')
    return ConeThreat(x, y, apex, base, radius)


# --------------------------------------------------------------------------- end points


def _end_point(top, role, raster):
    key_geo = f'{role}_geo'
    if role in top and key_geo in top:
        raise ScenarioError(f'{role}: give either {role} or {key_geo}, not both', role)
    if key_geo in top:
        if raster is None:
            raise ScenarioError(f'{key_geo} needs georeferenced terrain (terrain.type raster); '
                                f'give {role}: [x, y, z] in map metres', key_geo)
        lat, lon, alt = _geo(top[key_geo], key_geo)
        try:
            x, y = raster.georef.geo_to_local(lat, lon)
        except ValueError as exc:
            raise ScenarioError(f'{key_geo}: {exc}', key_geo) from None
        return np.array([float(x), float(y), alt]), (lat, lon, alt)
    if role not in top:
        hint = f' (or {key_geo})' if raster is not None else ''
        raise ScenarioError(f'{role} is required{hint}: [x, y, z] in map metres', role)
    return np.array(_vector(top[role], role, 3, '[x, y, z] in metres')), None


def _geo(value, path):
    lat, lon, alt = _vector(value, path, 3, '[lat, lon, alt] (degrees, degrees, metres)')
    if not -90.0 <= lat <= 90.0:
        raise ScenarioError(f'{path}[0] (latitude) must be within [-90, 90], got {lat:g}',
                            f'{path}[0]')
    if not -180.0 <= lon <= 180.0:
        raise ScenarioError(f'{path}[1] (longitude) must be within [-180, 180], got {lon:g}',
                            f'{path}[1]')
    return lat, lon, alt


# --------------------------------------------------------------------------- settings


def _optimizer(value):
    m = _mapping(value, 'optimizer', OPTIMIZER_KEYS)
    out = {}
    for key, item in m.items():
        path = f'optimizer.{key}'
        if key == 'algorithm':
            out[key] = _string(item, path)
            try:
                canonical_name(item)
            except ValueError as exc:
                raise ScenarioError(f'{path}: {exc}', path) from None
        elif key == 'preset':
            out[key] = _choice(item, path, ('corrected', 'paper'))
        elif key == 'encoding':
            out[key] = _string(item, path)
        elif key == 'seed':
            out[key] = None if item is None else _integer(item, path, ge=0, le=MAX_SEED)
        elif key == 'time_budget_s':
            out[key] = None if item is None else _number(
                item, path, gt=0, le=MAX_TIME_BUDGET_S)
        else:
            low, high = {'pop_size': (4, MAX_POP_SIZE), 'max_iter': (1, MAX_ITER),
                         'n_waypoints': (1, MAX_WAYPOINTS)}[key]
            out[key] = _integer(item, path, ge=low, le=high)
    return out


def _limits(value):
    m = _mapping(value, 'limits', LIMIT_KEYS)
    out = {}
    for key, item in m.items():
        path = f'limits.{key}'
        if item is None:
            out[key] = None
        elif key == 'max_climb_deg':
            out[key] = _number(item, path, gt=0, le=90)
        elif key == 'max_turn_deg':
            out[key] = _number(item, path, gt=0, le=180)
        elif key == 'max_agl_m':
            out[key] = _number(item, path, gt=0)
        else:
            out[key] = _number(item, path)
    return out


# --------------------------------------------------------------------------- primitives


def _where(path):
    return path if path else 'the scenario'


def _type_name(value):
    return 'null' if value is None else type(value).__name__


def _mapping(value, path, allowed, required=(), label=None):
    if not isinstance(value, dict):
        raise ScenarioError(f'{_where(path)} must be a mapping (key: value), got '
                            f'{_type_name(value)} {shown(value)}', path or None)
    prefix = f'{path}.' if path else ''
    for key in value:
        if not isinstance(key, str):
            raise ScenarioError(f'{prefix}{shown(key)}: keys must be text, got {_type_name(key)}',
                                f'{prefix}{shown(key)}')
        if allowed is not None and key not in allowed:
            raise ScenarioError(
                f'{prefix}{_short(key)} is not a known key; allowed keys of '
                f'{label or _where(path)}: {", ".join(allowed)}', f'{prefix}{_short(key)}')
    for key in required:
        if key not in value:
            raise ScenarioError(f'{prefix}{key} is required', f'{prefix}{key}')
    return value


def _optional(top, key):
    value = top.get(key)
    return {} if value is None else value


def _list(top, key):
    value = top.get(key)
    if value is None:
        return []
    if not isinstance(value, list):
        raise ScenarioError(f'{key} must be a list, got {_type_name(value)} {shown(value)}', key)
    if len(value) > MAX_THREATS:
        raise ScenarioError(f'{key} has {len(value)} entries, at most {MAX_THREATS} are allowed',
                            key)
    return value


def _number(value, path, *, gt=None, ge=None, lt=None, le=None, limit=MAX_ABS_M):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ''
        if isinstance(value, str):
            try:
                float(value)
                hint = ' (text, not a number: YAML reads 1e3 as text, write 1.0e3)'
            except ValueError:
                pass
        raise ScenarioError(f'{path} must be a number, got {_type_name(value)} '
                            f'{shown(value)}{hint}', path)
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f'{path} must be finite, got {shown(value)}', path)
    if abs(value) > limit:              # exact for ints of any size (no float overflow)
        raise ScenarioError(f'{path} must be within [-{limit:g}, {limit:g}], got '
                            f'{shown(value)}', path)
    for bound, ok, word in ((gt, lambda b: value > b, '>'), (ge, lambda b: value >= b, '>='),
                            (lt, lambda b: value < b, '<'), (le, lambda b: value <= b, '<=')):
        if bound is not None and not ok(bound):
            raise ScenarioError(f'{path} must be {word} {bound:g}, got {shown(value)}', path)
    return float(value)


def _integer(value, path, *, ge=None, le=MAX_SEED):
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(f'{path} must be an integer, got {_type_name(value)} '
                            f'{shown(value)}', path)
    if ge is not None and value < ge:
        raise ScenarioError(f'{path} must be >= {ge}, got {shown(value)}', path)
    if value > le:
        raise ScenarioError(f'{path} must be within [{ge}, {le}], got {shown(value)}', path)
    return int(value)


def _string(value, path, empty=False):
    if not isinstance(value, str) or (not empty and not value.strip()):
        raise ScenarioError(f'{path} must be {"" if empty else "non-empty "}text, got '
                            f'{_type_name(value)} {shown(value)}', path)
    if len(value) > MAX_TEXT_CHARS:
        raise ScenarioError(f'{path} has {len(value)} characters, at most {MAX_TEXT_CHARS}',
                            path)
    return value


def _choice(value, path, choices):
    if not isinstance(value, str) or value not in choices:
        raise ScenarioError(f'{path} must be one of {", ".join(choices)}, got {shown(value)}',
                            path)
    return value


def _vector(value, path, n, what):
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ScenarioError(f'{path} must be a list of {n} numbers {what}, got {shown(value)}',
                            path)
    return [_number(v, f'{path}[{k}]') for k, v in enumerate(value)]


def _yaml_problem(exc):
    mark = getattr(exc, 'problem_mark', None)
    problem = getattr(exc, 'problem', None) or str(exc)
    if mark is not None:
        return f'line {mark.line + 1}, column {mark.column + 1}: {problem}'
    return problem


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys, aliases and nesting deeper than MAX_YAML_DEPTH."""

    _depth = 0

    def compose_node(self, parent, index):
        """Compose one node; refuse an alias (``*name``) or one level too many."""
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, f'aliases (*{_short(event.anchor)}) are not allowed in scenario '
                'files; write the value out', event.start_mark)
        if self._depth >= MAX_YAML_DEPTH:
            raise yaml.composer.ComposerError(
                None, None, f'nesting deeper than {MAX_YAML_DEPTH} levels',
                self.peek_event().start_mark)
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        """Return the mapping of ``node``, raising on a repeated key."""
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        'while constructing a mapping', node.start_mark,
                        f'duplicate key {shown(key)}', key_node.start_mark)
                seen.add(key)
            except TypeError:           # unhashable key: the base class reports it
                pass
        return super().construct_mapping(node, deep=deep)
