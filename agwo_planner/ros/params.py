# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Parameters of the planner node: one table, declared with descriptors, turned into plain settings.

Every parameter is declared by :func:`declare_parameters` with a description, its
range and, where a change in flight would be unsafe, ``read_only``.  The only
place parameters become values the node uses is :func:`settings_from_parameters`,
which returns a frozen :class:`NodeSettings` (holding the core's
:class:`~agwo_planner.planning.planner.PlannerConfig`) or raises ValueError naming
the parameter; the node's on-set callback uses it to reject invalid changes.

ROS parameters cannot be null, so optional planner settings use a sentinel:
``seed = -1`` draws a seed per plan, ``n_waypoints = 0`` takes the number from the
route's shape (8 with ``seeding: none``), and ``0`` disables ``time_budget_s``,
``max_nfev``, ``max_climb_deg``, ``max_turn_deg``, ``max_agl_m`` and ``ceiling_m``.
"""

import dataclasses
from dataclasses import dataclass, fields
import math
from typing import Optional, Tuple

from agwo_planner.env.model import GaussianPeak, NoFlyZone
from agwo_planner.limits import MAX_POP_SIZE, MAX_SEARCH_SAMPLES, MAX_WAYPOINTS
from agwo_planner.optim.registry import REGISTRY
from agwo_planner.planning.planner import (ENCODING_CHOICES, MAX_ROUTE_WAYPOINTS,
                                           MIN_ROUTE_WAYPOINTS, PlannerConfig, POLISHES,
                                           SEEDINGS)
from agwo_planner.planning.route import MAX_CELLS
from agwo_planner.ros.conversions import MAP_MODES
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)

#: Where the start of a plan comes from (see the ``start_source`` parameter).
START_SOURCES = ('auto', 'topic', 'parameters', 'scenario')

_INT32_MAX = 2 ** 31 - 1
_BIG = 1.0e6
_DEFAULTS = PlannerConfig()


@dataclass(frozen=True)
class ParameterSpec:
    """
    Declaration of one ROS parameter: name, default, description and limits.

    Attributes
    ----------
    name : str
        Parameter name.
    default : object
        Default value (its type is the parameter's type).
    description : str
        Text shown by ``ros2 param describe``.
    low, high : float, optional
        Range for numbers.
    read_only : bool
        Whether the parameter can only be set at start-up.
    constraints : str
        Free-text constraints for the descriptor.
    array : bool
        Whether the value is a list.

    """

    name: str
    default: object
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    read_only: bool = False
    constraints: str = ''
    array: bool = False


_Spec = ParameterSpec


def _planner_default(name):
    return getattr(_DEFAULTS, name)


_SPECS = (
    # ---- node behaviour
    _Spec('autostart', True, 'Configure and activate the node by itself at start-up (set '
          'false when a lifecycle manager drives it).', read_only=True),
    _Spec('frame_id', 'map', 'Frame of the map, goals, starts and the published plan (ENU, '
          'REP-103/105). Inputs in another frame are rejected (no tf2).', read_only=True),
    _Spec('diagnostics_period_s', 1.0, 'Period of the /diagnostics status in seconds.',
          0.01, 60.0, read_only=True),
    _Spec('replan_on_map_update', True, 'When a new map makes the current path unsafe, '
          'replan (warm-started from the old path).'),
    _Spec('path_spacing_m', 0.0, 'Distance between the poses of the published Path in metres '
          '(poses are vertices of the verified dense path; the decimated polyline is verified '
          'again before it is published); 0 = one terrain cell.', 0.0, _BIG),
    _Spec('max_path_poses', 5000, 'Most poses in a published Path (and path marker points); '
          'a longer path is published with a wider spacing.', 2, 100000),
    # ---- map interpretation
    _Spec('map_mode', 'auto', 'How OccupancyGrid cells are read: auto (occupancy when every '
          'known cell is 0 or >= occupied_threshold, as map_server publishes; else elevation), '
          'elevation (value 0..100 -> offset + value * scale metres, -1 unknown = not '
          'flyable) or occupancy (cells >= occupied_threshold are not flyable, flat ground at '
          'elevation_offset_m; default_altitude_agl_m, d_t_min, d_t_max, z_margin_m and '
          'search_margin_m not set explicitly are then derived from the map size).',
          constraints=f'one of {", ".join(MAP_MODES)}'),
    _Spec('elevation_scale_m', 10.0, 'Elevation mode: metres per OccupancyGrid value step.',
          1e-6, _BIG),
    _Spec('elevation_offset_m', 0.0, 'Height of OccupancyGrid value 0 (elevation mode) or of '
          'the flat ground (occupancy mode) in metres.', -_BIG, _BIG),
    _Spec('occupied_threshold', 65, 'Occupancy mode: cell values >= this are not flyable.',
          1, 100),
    _Spec('allow_unknown', False, 'Occupancy mode: treat unknown (-1) cells as free ground '
          'instead of not flyable.'),
    _Spec('elevation.resolution', 0.0, 'Cell size of the elevation Image in metres; 0 = the '
          'image must match the last map (same width and height) and takes its geometry.',
          0.0, _BIG),
    _Spec('elevation.origin_x', 0.0, 'Outer corner x of pixel (0, 0) of the elevation Image '
          '(used when elevation.resolution > 0).', -_BIG * 1e3, _BIG * 1e3),
    _Spec('elevation.origin_y', 0.0, 'Outer corner y of pixel (0, 0) of the elevation Image '
          '(used when elevation.resolution > 0).', -_BIG * 1e3, _BIG * 1e3),
    _Spec('elevation.flip_rows', False, 'The elevation Image has its northern row first '
          '(picture orientation) instead of the OccupancyGrid row order.'),
    _Spec('dem_path', '', 'Elevation raster (GeoTIFF ...) used as the map instead of the map '
          'topic, loaded at configure.', read_only=True),
    _Spec('dem_resolution_m', 0.0, 'Resample dem_path to this cell size in metres (0 = the '
          "raster's own).", 0.0, _BIG, read_only=True),
    _Spec('scenario_path', '', 'Scenario YAML (terrain, threats, no-fly zones, start, planner '
          'options) loaded at configure; its planner options apply to parameters still at '
          'their defaults.', read_only=True),
    _Spec('h_min_m', 0.0, 'Minimum flight altitude H_min added to map/DEM heights (eq. 1).',
          0.0, _BIG),
    _Spec('default_altitude_agl_m', 100.0, 'Goal (and start_pose / start parameter) altitude '
          'above the terrain when its z is 0, in metres; must be >= d_t_min (for an '
          'occupancy map, unless set: derived from the map size).', 0.0, _BIG),
    # ---- start
    _Spec('start_source', 'auto', 'Start of a plan: auto (latest start_pose or odom, else the '
          'scenario start, else start_x/y/z), topic, parameters or scenario.',
          constraints=f'one of {", ".join(START_SOURCES)}'),
    _Spec('start_x', 0.0, 'Start x in metres (start_source parameters/auto).', -_BIG * 1e3,
          _BIG * 1e3),
    _Spec('start_y', 0.0, 'Start y in metres.', -_BIG * 1e3, _BIG * 1e3),
    _Spec('start_z', 0.0, 'Start altitude in metres (0 = default_altitude_agl_m above the '
          'terrain).', -_BIG, _BIG),
    # ---- threats and no-fly zones (flattened arrays of equal length)
    _Spec('threats.x', [], 'Threat peak centres x in metres (eq. 2).', array=True),
    _Spec('threats.y', [], 'Threat peak centres y in metres.', array=True),
    _Spec('threats.height', [], 'Threat peak heights in metres.', array=True),
    _Spec('threats.sigma', [], 'Threat peak slope parameters x_si = y_si in metres (> 0).',
          array=True),
    _Spec('no_fly.x', [], 'No-fly cylinder axes x in metres.', array=True),
    _Spec('no_fly.y', [], 'No-fly cylinder axes y in metres.', array=True),
    _Spec('no_fly.radius', [], 'No-fly cylinder radii in metres (> 0).', array=True),
    _Spec('no_fly.z_min', [], 'No-fly cylinder bottoms in metres (empty = unbounded).',
          array=True),
    _Spec('no_fly.z_max', [], 'No-fly cylinder tops in metres (empty = unbounded).',
          array=True),
    # ---- planner (PlannerConfig fields)
    _Spec('algorithm', _planner_default('algorithm'), 'Optimizer of the registry.',
          constraints='one of ' + ', '.join(sorted(REGISTRY))),
    _Spec('preset', _planner_default('preset'), 'corrected or paper (published MATLAB code) '
          'variants of the GWO family.', constraints='one of corrected, paper'),
    _Spec('pop_size', _planner_default('pop_size'), 'Population size.', 4, MAX_POP_SIZE),
    _Spec('max_iter', _planner_default('max_iter'), 'Iterations per plan.', 1, 10000000),
    _Spec('seed', -1, 'Optimizer seed; -1 draws one per plan (reported in the status).', -1,
          _INT32_MAX),
    _Spec('time_budget_s', 10.0, 'Wall-clock budget of a plan (search and verification) in '
          'seconds; 0 = unlimited.', 0.0, 3600.0),
    _Spec('max_nfev', 0, 'Cost evaluation budget; 0 = unlimited.', 0, _INT32_MAX),
    _Spec('n_waypoints', 0, 'Free waypoints of the encoding; 0 = from the shape of the route '
          f'({MIN_ROUTE_WAYPOINTS} to {MAX_ROUTE_WAYPOINTS}; 8 with seeding none).', 0,
          MAX_WAYPOINTS),
    _Spec('encoding', _planner_default('encoding'), 'Decision-vector encoding of a path: auto '
          '(stations, or free3d when the route turns back), stations or free3d.',
          constraints='one of ' + ', '.join(ENCODING_CHOICES)),
    _Spec('seeding', _planner_default('seeding'), 'Population start: route (corridors of the '
          'coarse-grid route stage; an unreachable goal answers NO_ROUTE at once) or none '
          '(the unseeded method of the paper).', constraints='one of ' + ', '.join(SEEDINGS)),
    _Spec('n_routes', _planner_default('n_routes'), 'Distinct corridors the route stage '
          'looks for.', 1, 100),
    _Spec('route_cells', _planner_default('route_cells'), 'Largest number of coarse cells '
          'of the route stage.', 1, MAX_CELLS),
    _Spec('seed_share', _planner_default('seed_share'), 'Share of the population started '
          'from the corridors (the rest at random).', 0.0, 1.0),
    _Spec('polish', _planner_default('polish'), 'Local polish of the best candidate: auto '
          '(cmaes with route seeding, off without), cmaes (a local CMA-ES, batched), powell '
          '(scipy) or off.',
          constraints='one of ' + ', '.join(POLISHES)),
    _Spec('polish_nfev', _planner_default('polish_nfev'), 'Evaluation budget of the polish.',
          1, 10000000),
    _Spec('stall_iter', _planner_default('stall_iter'), 'Route-seeded searches stop after this '
          'many iterations without progress (from half the budget on); 0 = never.', 0,
          10000000),
    _Spec('stall_tol', _planner_default('stall_tol'), 'Relative improvement of the best that '
          'counts as progress for stall_iter.', 0.0, 1.0),
    _Spec('seeded_iter_share', _planner_default('seeded_iter_share'), 'Share of max_iter a '
          'route-seeded search runs before the polish (1 = all of them).', 0.0, 1.0),
    _Spec('fuel_weight', _planner_default('fuel_weight'), 'delta_f of eq. 4.', 0.0, _BIG),
    _Spec('threat_weight', _planner_default('threat_weight'), 'delta_t of eq. 4.', 0.0, _BIG),
    _Spec('fuel_per_km', _planner_default('fuel_per_km'), 'c1 of eq. 5 (fuel per km).', 0.0,
          _BIG),
    _Spec('d_t_min', _planner_default('d_t_min'), 'd_Tmin of eq. 7 and required terrain '
          'clearance in metres.', 0.0, _BIG),
    _Spec('d_t_max', _planner_default('d_t_max'), 'd_Tmax of eq. 7 in metres (> d_t_min).',
          0.0, _BIG),
    _Spec('max_climb_deg', 0.0, 'Largest climb/dive angle in degrees; 0 = no limit.', 0.0,
          180.0),
    _Spec('max_turn_deg', 0.0, 'Largest heading change at a waypoint in degrees; 0 = no '
          'limit.', 0.0, 180.0),
    _Spec('max_agl_m', 0.0, 'Largest height above the terrain in metres; 0 = no limit.', 0.0,
          _BIG),
    _Spec('ceiling_m', 0.0, 'Altitude ceiling in metres (also the height of the walls that '
          'make blocked cells impassable); 0 = automatic.', 0.0, _BIG),
    _Spec('search_samples', _planner_default('search_samples'), 'Samples per path during the '
          'search.', 8, MAX_SEARCH_SAMPLES),
    _Spec('search_margin_m', _planner_default('search_margin_m'), 'Extra clearance required '
          'during the search in metres.', 0.0, _BIG),
    _Spec('candidates_to_verify', _planner_default('candidates_to_verify'), 'Best distinct '
          'candidates verified before giving up.', 1, 10000),
    _Spec('repair_rounds', _planner_default('repair_rounds'), 'Extra search rounds with '
          'denser samples when no candidate verifies.', 0, 100),
    _Spec('z_margin_m', _planner_default('z_margin_m'), 'Waypoint altitudes reach the highest '
          'terrain plus d_t_max plus this, in metres.', 0.0, _BIG),
)

#: Parameter specifications by name.
SPECS = {spec.name: spec for spec in _SPECS}

#: PlannerConfig fields set from parameters of the same name (a field added to the core
#: later keeps its default until it gets a parameter; a test checks that they all have one).
PLANNER_FIELDS = tuple(f.name for f in fields(PlannerConfig) if f.name in SPECS)

#: Planner parameters whose "unset" value is a sentinel, with that sentinel.
_SENTINELS = {'seed': -1, 'n_waypoints': 0, 'time_budget_s': 0.0, 'max_nfev': 0,
              'max_climb_deg': 0.0, 'max_turn_deg': 0.0, 'max_agl_m': 0.0, 'ceiling_m': 0.0}


@dataclass(frozen=True)
class NodeSettings:
    """
    The node's parameters as plain, validated values.

    Attributes
    ----------
    planner : PlannerConfig
        The core's settings.
    frame_id : str
        Frame of inputs and outputs.
    autostart, replan_on_map_update, allow_unknown, elevation_flip_rows : bool
        Flags (see the parameter descriptions).
    diagnostics_period_s : float
        Period of the /diagnostics status.
    path_spacing_m : float
        Spacing of the published Path poses (0 = one terrain cell).
    max_path_poses : int
        Most poses in a published Path.
    map_mode : str
        ``auto``, ``elevation`` or ``occupancy``.
    elevation_scale_m, elevation_offset_m : float
        Cell value -> metres.
    occupied_threshold : int
        Occupancy threshold.
    elevation_resolution, elevation_origin_x, elevation_origin_y : float
        Geometry of an elevation Image that does not match the map.
    dem_path, scenario_path : str
        Files loaded at configure ('' = none).
    dem_resolution_m : float
        Resampling of ``dem_path`` (0 = native).
    h_min_m : float
        Minimum flight altitude added to map heights.
    default_altitude_agl_m : float
        Altitude above the terrain for z = 0 goals and starts.
    start_source : str
        One of :data:`START_SOURCES`.
    start : tuple of float
        Start from parameters.
    peaks : tuple of GaussianPeak
        Threat peaks from parameters.
    no_fly : tuple of NoFlyZone
        No-fly zones from parameters.
    explicit : frozenset of str
        Parameters set explicitly (to a non-default value at start-up, or by
        ``set_parameters``): map-derived defaults (:func:`for_terrain`) never replace them.

    """

    planner: PlannerConfig
    frame_id: str = 'map'
    autostart: bool = True
    replan_on_map_update: bool = True
    diagnostics_period_s: float = 1.0
    path_spacing_m: float = 0.0
    max_path_poses: int = 5000
    map_mode: str = 'auto'
    elevation_scale_m: float = 10.0
    elevation_offset_m: float = 0.0
    occupied_threshold: int = 65
    allow_unknown: bool = False
    elevation_resolution: float = 0.0
    elevation_origin_x: float = 0.0
    elevation_origin_y: float = 0.0
    elevation_flip_rows: bool = False
    dem_path: str = ''
    dem_resolution_m: float = 0.0
    scenario_path: str = ''
    h_min_m: float = 0.0
    default_altitude_agl_m: float = 100.0
    start_source: str = 'auto'
    start: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    peaks: Tuple[GaussianPeak, ...] = ()
    no_fly: Tuple[NoFlyZone, ...] = ()
    explicit: frozenset = frozenset()


def descriptor(spec):
    """
    Return the ParameterDescriptor of a parameter specification.

    Parameters
    ----------
    spec : ParameterSpec
        The specification (an entry of :data:`SPECS`).

    Returns
    -------
    rcl_interfaces.msg.ParameterDescriptor
        Description, constraints, range and read-only flag.

    """
    d = ParameterDescriptor(description=spec.description, read_only=spec.read_only,
                            additional_constraints=spec.constraints)
    if spec.array:
        d.dynamic_typing = True
        d.additional_constraints = 'list of numbers, same length as the related lists'
    elif spec.low is not None and isinstance(spec.default, int):
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                        step=1)]
    elif spec.low is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                     to_value=float(spec.high), step=0.0)]
    return d


def declare_parameters(node):
    """
    Declare every parameter of the planner node on ``node``.

    Parameters
    ----------
    node : rclpy.node.Node
        The node.

    Returns
    -------
    dict
        Parameter name -> value after overrides (``--ros-args -p`` / ``--params-file``).

    """
    values = {}
    for spec in _SPECS:
        values[spec.name] = node.declare_parameter(spec.name, spec.default,
                                                   descriptor(spec)).value
    return values


def default_values():
    """Return parameter name -> declared default."""
    return {spec.name: spec.default for spec in _SPECS}


def _numbers(name, value):
    if value is None:
        return ()
    if isinstance(value, (str, bytes)) or not hasattr(value, '__len__'):
        raise ValueError(f'{name} must be a list of numbers, got {value!r}')
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f'{name} must be a list of finite numbers, got {list(value)!r}')
        out.append(float(v))
    return tuple(out)


def _same_length(names, lists, optional=()):
    lengths = {n: len(v) for n, v in zip(names, lists) if not (n in optional and not v)}
    if len(set(lengths.values())) > 1:
        detail = ', '.join(f'{n} has {k}' for n, k in lengths.items())
        raise ValueError(f'{", ".join(names)} must have the same length; {detail}')
    return max(lengths.values(), default=0)


def _threats(values):
    names = ('threats.x', 'threats.y', 'threats.height', 'threats.sigma')
    lists = [_numbers(n, values.get(n)) for n in names]
    count = _same_length(names, lists)
    peaks = []
    for k in range(count):
        x, y, h, s = (v[k] for v in lists)
        if s <= 0:
            raise ValueError(f'threats.sigma[{k}] must be > 0, got {s}')
        peaks.append(GaussianPeak(x, y, h, s, s))
    return tuple(peaks)


def _zones(values):
    names = ('no_fly.x', 'no_fly.y', 'no_fly.radius', 'no_fly.z_min', 'no_fly.z_max')
    lists = [_numbers(n, values.get(n)) for n in names]
    count = _same_length(names, lists, optional=('no_fly.z_min', 'no_fly.z_max'))
    zones = []
    for k in range(count):
        x, y, r = lists[0][k], lists[1][k], lists[2][k]
        z_min = lists[3][k] if lists[3] else -math.inf
        z_max = lists[4][k] if lists[4] else math.inf
        if r <= 0:
            raise ValueError(f'no_fly.radius[{k}] must be > 0, got {r}')
        if not z_min < z_max:
            raise ValueError(f'no_fly.z_min[{k}] ({z_min}) must be < no_fly.z_max[{k}] '
                             f'({z_max})')
        zones.append(NoFlyZone(x, y, r, z_min, z_max))
    return tuple(zones)


def planner_config(values):
    """
    Return the PlannerConfig of parameter values (sentinels become None).

    Parameters
    ----------
    values : Mapping
        Parameter name -> value; missing planner parameters keep their defaults.

    Returns
    -------
    PlannerConfig
        The validated config.

    Raises
    ------
    ValueError
        From PlannerConfig's validation, naming the field (= the parameter).

    """
    options = {}
    for name in PLANNER_FIELDS:
        value = values.get(name, SPECS[name].default)
        if name in _SENTINELS and value == _SENTINELS[name]:
            value = None
        options[name] = value
    return PlannerConfig(**options)


def planner_options_to_parameters(options):
    """
    Return scenario planner options (PlannerConfig fields) as parameter values.

    Parameters
    ----------
    options : Mapping
        PlannerConfig field -> value (None = unset).

    Returns
    -------
    dict
        Parameter name -> value, with sentinels for None and ints/floats matching the
        declared parameter types.

    Raises
    ------
    ValueError
        On an option that is not a planner parameter.

    """
    out = {}
    for name, value in options.items():
        if name not in PLANNER_FIELDS:
            raise ValueError(f'unknown planner option {name!r}; allowed: {PLANNER_FIELDS}')
        if value is None:
            value = _SENTINELS.get(name, SPECS[name].default)
        default = SPECS[name].default
        if isinstance(default, float) and not isinstance(value, bool):
            value = float(value)
        out[name] = value
    return out


def settings_from_parameters(values, explicit=None):
    """
    Turn parameter values into validated :class:`NodeSettings`.

    Parameters
    ----------
    values : Mapping
        Parameter name -> value (missing names keep their defaults).
    explicit : iterable of str, optional
        Names set explicitly.  None (the default) treats every value as final and
        checks ``default_altitude_agl_m >= d_t_min`` here; otherwise that check waits
        for :func:`for_terrain` unless ``map_mode`` is ``elevation`` or both are explicit
        (an occupancy map may derive either).

    Returns
    -------
    NodeSettings
        The settings.

    Raises
    ------
    ValueError
        Naming the first invalid parameter and what is allowed.

    """
    merged = default_values()
    merged.update(values)
    unknown = sorted(set(values) - set(SPECS))
    if unknown:
        raise ValueError(f'unknown parameter(s) {unknown}')
    planner = planner_config(merged)
    if merged['map_mode'] not in MAP_MODES:
        raise ValueError(f'map_mode must be one of {MAP_MODES}, got {merged["map_mode"]!r}')
    if merged['start_source'] not in START_SOURCES:
        raise ValueError(f'start_source must be one of {START_SOURCES}, got '
                         f'{merged["start_source"]!r}')
    if not merged['frame_id']:
        raise ValueError('frame_id must not be empty')
    if merged['elevation_scale_m'] <= 0:
        raise ValueError(f'elevation_scale_m must be > 0, got {merged["elevation_scale_m"]}')
    final = explicit is None or merged['map_mode'] == 'elevation' or {
        'default_altitude_agl_m', 'd_t_min'} <= set(explicit)
    if final:
        _check_default_altitude(merged['default_altitude_agl_m'], planner.d_t_min)
    if merged['dem_path'] and merged['scenario_path']:
        raise ValueError('set dem_path or scenario_path, not both')
    if merged['start_source'] == 'scenario' and not merged['scenario_path']:
        raise ValueError("start_source 'scenario' needs scenario_path")
    for name in ('elevation_offset_m', 'elevation.origin_x', 'elevation.origin_y', 'start_x',
                 'start_y', 'start_z', 'h_min_m', 'diagnostics_period_s', 'path_spacing_m'):
        if not math.isfinite(merged[name]):
            raise ValueError(f'{name} must be finite, got {merged[name]}')
    return NodeSettings(
        planner=planner, frame_id=merged['frame_id'], autostart=bool(merged['autostart']),
        replan_on_map_update=bool(merged['replan_on_map_update']),
        diagnostics_period_s=float(merged['diagnostics_period_s']),
        path_spacing_m=float(merged['path_spacing_m']),
        max_path_poses=int(merged['max_path_poses']),
        map_mode=merged['map_mode'], elevation_scale_m=float(merged['elevation_scale_m']),
        elevation_offset_m=float(merged['elevation_offset_m']),
        occupied_threshold=int(merged['occupied_threshold']),
        allow_unknown=bool(merged['allow_unknown']),
        elevation_resolution=float(merged['elevation.resolution']),
        elevation_origin_x=float(merged['elevation.origin_x']),
        elevation_origin_y=float(merged['elevation.origin_y']),
        elevation_flip_rows=bool(merged['elevation.flip_rows']),
        dem_path=merged['dem_path'], dem_resolution_m=float(merged['dem_resolution_m']),
        scenario_path=merged['scenario_path'], h_min_m=float(merged['h_min_m']),
        default_altitude_agl_m=float(merged['default_altitude_agl_m']),
        start_source=merged['start_source'],
        start=(float(merged['start_x']), float(merged['start_y']), float(merged['start_z'])),
        peaks=_threats(merged), no_fly=_zones(merged),
        explicit=frozenset(() if explicit is None else explicit))


def _check_default_altitude(altitude, d_t_min):
    if altitude < d_t_min:
        raise ValueError(f'default_altitude_agl_m ({altitude}) must be >= d_t_min ({d_t_min}): '
                         'a z = 0 goal would be too close to the terrain')


#: Parameters an occupancy map derives from its size unless they are set explicitly.
OCCUPANCY_DERIVED = ('default_altitude_agl_m', 'd_t_min', 'd_t_max', 'z_margin_m',
                     'search_margin_m')


def occupancy_defaults(extent_m):
    """
    Return metre-scale settings for a flat occupancy map of a given size.

    The flight altitude above the ground is 5 % of the map's longer side, within
    1..100 m (5 m for a 100 m map); the clearance ``d_t_min`` is 40 % of it, the
    band of eq. 7 (``d_t_max``) twice it, and waypoints may climb one altitude above
    that (``z_margin_m``), so occupied cells become walls of 3 altitudes (15 m for a
    100 m map) that a path cannot pass.

    Parameters
    ----------
    extent_m : float
        The longer side of the map in metres.

    Returns
    -------
    dict
        :data:`OCCUPANCY_DERIVED` name -> value.

    """
    altitude = min(max(0.05 * float(extent_m), 1.0), 100.0)
    return {'default_altitude_agl_m': altitude, 'd_t_min': 0.4 * altitude,
            'd_t_max': 2.0 * altitude, 'z_margin_m': altitude, 'search_margin_m': 0.2 * altitude}


def for_terrain(settings, map_mode, extent_m):
    """
    Return the settings of one plan on a terrain.

    Parameters
    ----------
    settings : NodeSettings
        The node's settings.
    map_mode : str or None
        How the map was read (``occupancy`` derives :func:`occupancy_defaults` for
        every :data:`OCCUPANCY_DERIVED` parameter not in ``settings.explicit``).
    extent_m : float
        The terrain's longer side in metres.

    Returns
    -------
    NodeSettings
        The effective settings (``settings`` itself when nothing is derived).

    Raises
    ------
    ValueError
        If ``default_altitude_agl_m < d_t_min`` in the effective settings.

    """
    derived = {}
    if map_mode == 'occupancy':
        derived = {k: v for k, v in occupancy_defaults(extent_m).items()
                   if k not in settings.explicit}
    out = settings
    if derived:
        altitude = derived.pop('default_altitude_agl_m', settings.default_altitude_agl_m)
        out = dataclasses.replace(settings, default_altitude_agl_m=altitude,
                                  planner=settings.planner.replace(**derived))
    _check_default_altitude(out.default_altitude_agl_m, out.planner.d_t_min)
    return out


def parameter_values(node, specs, changes=()):
    """
    Return the node's values of ``specs`` with pending ``changes`` applied.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that declared the parameters.
    specs : Mapping
        Parameter name -> spec; only these names are read.
    changes : sequence of rclpy.parameter.Parameter
        Changes being validated (names outside ``specs``, like ``use_sim_time``, are
        rclpy's own and ignored).

    Returns
    -------
    dict
        Name -> value.

    """
    values = {name: node.get_parameter(name).value for name in specs}
    for param in changes:
        if param.name in specs:
            values[param.name] = param.value
    return values


def validation_result(build, values):
    """
    Return a ``SetParametersResult`` telling whether ``build(values)`` accepts the values.

    Parameters
    ----------
    build : callable
        Turns parameter values into settings, raising ValueError with the reason.
    values : dict
        Parameter values.

    Returns
    -------
    rcl_interfaces.msg.SetParametersResult
        Successful, or not with the reason.

    """
    try:
        build(values)
    except ValueError as exc:
        return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)
