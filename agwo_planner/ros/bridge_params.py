# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Parameters of the mission bridge: its own table and a frozen :class:`BridgeSettings`.

The table holds the bridge's own parameters (upload behaviour, georeference, mission,
link) and the planner parameters the bridge really reads, declared exactly as the
planner declares them (same names, defaults, ranges and meaning, taken from
:data:`agwo_planner.ros.params.SPECS`): the map interpretation and terrain files, and
the verification settings (``d_t_min``, ``d_t_max``, limits, weights) with the
optimizer settings of the return path.  :func:`settings_from_values` is the only place
these values become settings; nothing of the planner's is invented.
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

from agwo_planner.env.model import GaussianPeak, NoFlyZone
from agwo_planner.mavlink import uploader
from agwo_planner.mavlink.flight import (DEFAULT_COST_TOLERANCE, DEFAULT_ENVELOPE_H_M,
                                         DEFAULT_ENVELOPE_V_M, DEFAULT_MAX_HOME_OFFSET_M)
from agwo_planner.mavlink.geodesy import GeoPoint
from agwo_planner.mavlink.items import AltFrame, Autopilot, DEFAULT_MAX_ITEMS, EndAction
from agwo_planner.mavlink.thinning import DEFAULT_MAX_DEVIATION_H_M, DEFAULT_MAX_DEVIATION_V_M
from agwo_planner.planning.planner import PlannerConfig
from agwo_planner.ros.conversions import MAP_MODES
from agwo_planner.ros.params import _threats as threat_peaks
from agwo_planner.ros.params import _zones as zones
from agwo_planner.ros.params import ParameterSpec, planner_config
from agwo_planner.ros.params import SPECS as PLANNER_SPECS

_URL_PREFIXES = ('udpin:', 'udpout:', 'udp:', 'udpbcast:', 'tcp:', 'tcpin:', '/dev/', 'COM')
#: Where the geodetic origin of the map frame comes from.
ORIGIN_SOURCES = ('auto', 'parameters', 'terrain')
#: Where home's ground altitude comes from before the vehicle reports its own.
HOME_ALT_SOURCES = ('auto', 'origin', 'parameter')
_Spec = ParameterSpec


def _choices(kind):
    return 'one of ' + ', '.join(m.value for m in kind)


_OWN_SPECS = (
    # ---- behaviour
    _Spec('autostart', True, 'Configure and activate the node by itself at start-up (set '
          'false when a lifecycle manager drives it).', read_only=True),
    _Spec('auto_upload', False, 'Upload every verified plan as soon as its mission is built; '
          'false = only when ~/upload is called.'),
    _Spec('allow_unverified', False, 'Build and upload missions even without any terrain to '
          'verify the path against (a warning is logged). Never bypasses a failed '
          'verification.'),
    _Spec('planner_status_topic', '/agwo_planner/status', "The planner's ~/status topic; a "
          'Path is used only once a succeeded status names it (when the topic is '
          "available). '' = do not check.", read_only=True),
    _Spec('diagnostics_period_s', 1.0, 'Period of the /diagnostics status in seconds.', 0.01,
          60.0, read_only=True),
    _Spec('planner_status_timeout_s', 2.0, 'How long a Path waits for its planner status '
          'before it is refused (when the status topic is available).', 0.0, 60.0),
    # ---- georeference
    _Spec('origin_source', 'auto', 'Geodetic origin of the map frame: auto (the origin.* '
          "parameters if any is non-zero, else the scenario's / DEM's georeference), "
          'parameters or terrain.', constraints='one of ' + ', '.join(ORIGIN_SOURCES)),
    _Spec('origin.lat', 0.0, 'Latitude of the map origin (0, 0, 0) in degrees (WGS 84).',
          -90.0, 90.0),
    _Spec('origin.lon', 0.0, 'Longitude of the map origin in degrees.', -180.0, 180.0),
    _Spec('origin.alt', 0.0, 'Altitude (AMSL) of map z = 0 in metres: absolute item '
          'altitudes are origin.alt + z.', -1.0e4, 1.0e5),
    _Spec('home_alt_source', 'auto', 'Ground altitude (AMSL) at home before the vehicle '
          'reports its own: auto (origin.alt + the terrain under the first pose), origin '
          "(the origin's altitude) or parameter (home_alt_m). At upload the vehicle's home "
          'is used.', constraints='one of ' + ', '.join(HOME_ALT_SOURCES)),
    _Spec('home_alt_m', 0.0, 'Ground altitude AMSL at home (home_alt_source parameter).',
          -1.0e4, 1.0e5),
    _Spec('max_home_offset_m', DEFAULT_MAX_HOME_OFFSET_M, 'Largest horizontal distance of the '
          "vehicle's home from the Path's start; farther refuses the upload unless "
          'allow_home_offset.', 0.0, 1.0e6),
    _Spec('allow_home_offset', False, 'Accept a home farther than max_home_offset_m: the '
          'takeoff there and the leg to the first waypoint are verified like the rest.'),
    # ---- mission
    _Spec('autopilot', Autopilot.ARDUPILOT.value, 'Autopilot flavour: ardupilot (home at seq '
          '0, takeoff at seq 1) or px4 (no home slot).', constraints=_choices(Autopilot)),
    _Spec('alt_frame', AltFrame.RELATIVE.value, 'Altitude reference of the items: relative '
          '(to home), absolute (AMSL) or terrain (above the DEM; ArduPilot only).',
          constraints=_choices(AltFrame)),
    _Spec('end_action', EndAction.RETURN.value, 'After the last waypoint: return (a return '
          'path goal -> start planned and verified, then land; default), rtl (accepted only '
          'when the climb to the RTL altitude, the straight leg home and the descent pass '
          'verification), land (at the goal) or none (hold at the last waypoint).',
          constraints=_choices(EndAction)),
    _Spec('rtl_alt_m', 15.0, 'RTL altitude above home used to verify end_action rtl before '
          "the vehicle reports its own (ArduPilot's default RTL_ALT); at upload the vehicle's "
          'RTL_ALT / RTL_RETURN_ALT is used.', 0.0, 1.0e4),
    _Spec('speed_m_s', 0.0, 'Ground speed set by DO_CHANGE_SPEED after takeoff; 0 = none.',
          0.0, 100.0),
    _Spec('takeoff_alt_m', 0.0, 'Takeoff altitude above home in metres; 0 = the height of the '
          'first pose above home.', 0.0, 1.0e4),
    _Spec('max_items', DEFAULT_MAX_ITEMS, 'Largest number of mission items (framing items '
          'included).', 4, 65535),
    _Spec('max_deviation_h_m', DEFAULT_MAX_DEVIATION_H_M, 'Largest horizontal distance (m) of '
          'the Path to the mission legs.', 0.0, 1.0e4),
    _Spec('max_deviation_v_m', DEFAULT_MAX_DEVIATION_V_M, 'Largest vertical distance (m) of '
          'the Path to the mission legs.', 0.0, 1.0e4),
    _Spec('envelope_h_m', DEFAULT_ENVELOPE_H_M, 'Horizontal half-width (m) of the track '
          'envelope verified around every leg (ArduPilot SITL: 3.1 m).', 0.0, 1.0e3),
    _Spec('envelope_v_m', DEFAULT_ENVELOPE_V_M, 'Vertical half-width (m) of the track '
          'envelope (ArduPilot SITL: 0.2 m).', 0.0, 1.0e3),
    _Spec('cost_tolerance', DEFAULT_COST_TOLERANCE, "Largest relative excess of the mission's "
          "eq. 4 cost over the Path's.", 0.0, 10.0),
    # ---- link
    _Spec('connection_url', 'udpout:127.0.0.1:14550', 'pymavlink connection: '
          'udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT, /dev/ttyACM0,115200 ...',
          constraints='a pymavlink connection string'),
    _Spec('target_system', 0, 'Autopilot system id; 0 = the first autopilot heard.', 0, 255),
    _Spec('target_component', 1, 'Autopilot component id; 0 = any.', 0, 255),
    _Spec('clear_first', False, 'Send MISSION_CLEAR_ALL before each upload.'),
    _Spec('set_current_and_start', False, 'After the upload, make the first flight item '
          'current and send MAV_CMD_MISSION_START (the vehicle may fly!).'),
    _Spec('verify_download', True, 'Download the mission back after the ACK and compare it '
          'item by item; a mismatch fails the upload.'),
    _Spec('timeout_s', uploader.DEFAULT_TIMEOUT_S, 'Protocol timeout (MISSION_COUNT, LIST, '
          'CLEAR, commands) in seconds.', 0.01, 60.0),
    _Spec('item_timeout_s', uploader.DEFAULT_ITEM_TIMEOUT_S, "Wait for the vehicle's next item "
          'request during an upload, in seconds.', 0.01, 60.0),
    _Spec('download_item_timeout_s', uploader.DEFAULT_DOWNLOAD_ITEM_TIMEOUT_S, 'Re-send '
          'period of item requests during the download, in seconds.', 0.01, 60.0),
    _Spec('retries', uploader.DEFAULT_RETRIES, 'Re-sends (or waits) per message.', 0, 100),
    _Spec('attempts', uploader.DEFAULT_ATTEMPTS, 'Whole transfers tried when one times out.',
          1, 100),
    _Spec('heartbeat_timeout_s', uploader.DEFAULT_HEARTBEAT_TIMEOUT_S, 'Wait for the '
          "autopilot's heartbeat when (re)connecting, in seconds.", 0.01, 600.0),
)


#: Planner parameters the bridge reads, declared as the planner declares them: how the
#: terrain inputs are read (so one terrain is read the same way by both nodes) ...
TERRAIN_PARAMETERS = (
    'frame_id', 'map_mode', 'elevation_scale_m', 'elevation_offset_m', 'occupied_threshold',
    'allow_unknown', 'elevation.resolution', 'elevation.origin_x', 'elevation.origin_y',
    'elevation.flip_rows', 'dem_path', 'dem_resolution_m', 'scenario_path', 'h_min_m',
    'threats.x', 'threats.y', 'threats.height', 'threats.sigma', 'no_fly.x', 'no_fly.y',
    'no_fly.radius', 'no_fly.z_min', 'no_fly.z_max')
#: ... and the verification (eq. 4 and 7, limits) and return-path optimizer settings, the
#: PlannerConfig fields of :attr:`BridgeSettings.planner` (the others keep PlannerConfig's
#: defaults).
PLANNER_PARAMETERS = (
    'd_t_min', 'd_t_max', 'max_climb_deg', 'max_turn_deg', 'max_agl_m', 'ceiling_m',
    'fuel_weight', 'threat_weight', 'fuel_per_km', 'algorithm', 'pop_size', 'max_iter', 'seed')

#: Every parameter of the bridge by name.
SPECS = {**{s.name: s for s in _OWN_SPECS},
         **{n: PLANNER_SPECS[n] for n in TERRAIN_PARAMETERS + PLANNER_PARAMETERS}}

#: Planner parameters a scenario file sets when they are still at their defaults.
SCENARIO_OPTIONS = PLANNER_PARAMETERS


@dataclass(frozen=True)
class TerrainSettings:
    """
    How the bridge reads its terrain inputs (the planner's parameters of the same names).

    Attributes
    ----------
    frame_id : str
        Frame of the map, the elevation image and the plan.
    map_mode : str
        ``elevation`` or ``occupancy``.
    elevation_scale_m, elevation_offset_m : float
        OccupancyGrid value -> metres.
    occupied_threshold : int
        Occupancy threshold.
    allow_unknown : bool
        Occupancy mode: unknown cells are free ground.
    elevation_resolution, elevation_origin_x, elevation_origin_y : float
        Geometry of an elevation Image that does not match the map (resolution 0 = it
        must match the map).
    elevation_flip_rows : bool
        The image has its northern row first.
    dem_path, scenario_path : str
        Terrain files loaded at configure ('' = none).
    dem_resolution_m : float
        Resampling of ``dem_path`` (0 = native).
    h_min_m : float
        Minimum flight altitude added to map heights (eq. 1).
    peaks : tuple of GaussianPeak
        Threat peaks from parameters.
    no_fly : tuple of NoFlyZone
        No-fly zones from parameters.

    """

    frame_id: str
    map_mode: str
    elevation_scale_m: float
    elevation_offset_m: float
    occupied_threshold: int
    allow_unknown: bool
    elevation_resolution: float
    elevation_origin_x: float
    elevation_origin_y: float
    elevation_flip_rows: bool
    dem_path: str
    dem_resolution_m: float
    scenario_path: str
    h_min_m: float
    peaks: Tuple[GaussianPeak, ...]
    no_fly: Tuple[NoFlyZone, ...]


@dataclass(frozen=True)
class BridgeSettings:
    """
    Every setting of the mission bridge, validated once by :func:`settings_from_values`.

    Attributes
    ----------
    terrain : TerrainSettings
        How the terrain inputs are read.
    planner : PlannerConfig
        ``d_t_min``, ``d_t_max``, limits and weights of the verification, and the
        optimizer settings of the return path (end action ``return``).
    autostart, auto_upload, allow_unverified, clear_first, set_current_and_start : bool
        Flags (see the parameter descriptions).
    verify_download : bool
        Download and compare after the ACK.
    planner_status_topic : str
        The planner's status topic ('' = not checked).
    planner_status_timeout_s, diagnostics_period_s : float
        Periods in seconds.
    origin_source, home_alt_source : str
        Where the origin and the home altitude come from.
    origin : GeoPoint
        The origin parameters.
    origin_explicit : bool
        True when an origin parameter is not zero.
    home_alt_m : float
        Home altitude parameter.
    autopilot : Autopilot
        Flavour.
    alt_frame : AltFrame
        Altitude reference.
    end_action : EndAction
        End action.
    speed_m_s, takeoff_alt_m : float or None
        None when 0.
    max_items : int
        Item limit.
    max_deviation_h_m, max_deviation_v_m : float
        Thinning bounds.
    envelope_h_m, envelope_v_m, cost_tolerance : float
        Track envelope and cost tolerance of the verification.
    rtl_alt_m : float
        RTL altitude assumed before the vehicle reports its own.
    max_home_offset_m : float
        Largest home offset from the start.
    allow_home_offset : bool
        Accept a farther home (verified).
    url : str
        Connection string.
    target_system, target_component : int or None
        Autopilot ids (None = any).
    link : tuple of (str, value)
        Timing keywords of :func:`agwo_planner.mavlink.uploader.upload_mission`.
    explicit : frozenset of str
        Parameters set explicitly (overrides, params file, ``set_parameters``): the
        verification settings an occupancy map derives never replace them.

    """

    terrain: TerrainSettings
    planner: PlannerConfig
    autostart: bool
    auto_upload: bool
    allow_unverified: bool
    planner_status_topic: str
    planner_status_timeout_s: float
    diagnostics_period_s: float
    origin_source: str
    origin: GeoPoint
    origin_explicit: bool
    home_alt_source: str
    home_alt_m: float
    autopilot: Autopilot
    alt_frame: AltFrame
    end_action: EndAction
    speed_m_s: Optional[float]
    takeoff_alt_m: Optional[float]
    max_items: int
    max_deviation_h_m: float
    max_deviation_v_m: float
    envelope_h_m: float
    envelope_v_m: float
    cost_tolerance: float
    rtl_alt_m: float
    max_home_offset_m: float
    allow_home_offset: bool
    url: str
    target_system: Optional[int]
    target_component: Optional[int]
    clear_first: bool
    set_current_and_start: bool
    verify_download: bool
    link: tuple
    explicit: frozenset = frozenset()

    @property
    def build_key(self):
        """Return the settings a built mission depends on (equal keys = same mission)."""
        return (self.terrain, self.planner, self.origin_source, self.origin,
                self.origin_explicit, self.home_alt_source, self.home_alt_m, self.autopilot,
                self.alt_frame, self.end_action, self.speed_m_s, self.takeoff_alt_m,
                self.max_items, self.max_deviation_h_m, self.max_deviation_v_m,
                self.envelope_h_m, self.envelope_v_m, self.cost_tolerance, self.rtl_alt_m,
                self.allow_unverified, self.max_home_offset_m, self.allow_home_offset,
                self.explicit)

    @property
    def link_key(self):
        """Return the settings a kept connection depends on."""
        return (self.url, self.target_system, self.target_component)


def default_values():
    """Return parameter name -> declared default."""
    return {name: spec.default for name, spec in SPECS.items()}


def _enum(kind, name, value):
    try:
        return kind(str(value).lower())
    except ValueError:
        raise ValueError(f'{name} must be {_choices(kind)}, got {value!r}') from None


def _finite(merged, names):
    for name in names:
        if not math.isfinite(float(merged[name])):
            raise ValueError(f'{name} must be finite, got {merged[name]}')


def terrain_settings(merged):
    """
    Return the validated :class:`TerrainSettings` of parameter values.

    Parameters
    ----------
    merged : Mapping
        Every parameter of :data:`TERRAIN_PARAMETERS` by name.

    Returns
    -------
    TerrainSettings
        The settings.

    Raises
    ------
    ValueError
        Naming the invalid parameter.

    """
    problems = (
        (merged['map_mode'] not in MAP_MODES,
         f'map_mode must be one of {", ".join(MAP_MODES)}, got {merged["map_mode"]!r}'),
        (not merged['frame_id'], 'frame_id must not be empty'),
        (merged['elevation_scale_m'] <= 0,
         f'elevation_scale_m must be > 0, got {merged["elevation_scale_m"]}'),
        (merged['dem_path'] and merged['scenario_path'],
         'set dem_path or scenario_path, not both'))
    for failed, reason in problems:
        if failed:
            raise ValueError(reason)
    _finite(merged, ('elevation_offset_m', 'elevation.origin_x', 'elevation.origin_y',
                     'h_min_m'))
    # each field is the parameter of the same name ('elevation_x' is 'elevation.x'), with
    # the parameter's type
    plain = {}
    for name in TerrainSettings.__dataclass_fields__:
        if name in ('peaks', 'no_fly'):
            continue
        dotted = name.replace('elevation_', 'elevation.', 1)
        parameter = dotted if dotted in SPECS else name
        plain[name] = type(SPECS[parameter].default)(merged[parameter])
    return TerrainSettings(peaks=threat_peaks(merged), no_fly=zones(merged), **plain)


def settings_from_values(values, explicit=()):
    """
    Turn parameter values into validated :class:`BridgeSettings`.

    Parameters
    ----------
    values : Mapping
        Parameter name -> value (missing names keep their defaults).
    explicit : iterable of str
        Names set explicitly (kept in :attr:`BridgeSettings.explicit`).

    Returns
    -------
    BridgeSettings
        The settings.

    Raises
    ------
    ValueError
        Naming the first invalid parameter and what is allowed.

    """
    unknown = sorted(set(values) - set(SPECS))
    if unknown:
        raise ValueError(f'unknown parameter(s) {unknown}')
    merged = default_values()
    merged.update(values)
    terrain = terrain_settings(merged)
    planner = planner_config({name: merged[name] for name in PLANNER_PARAMETERS})
    autopilot = _enum(Autopilot, 'autopilot', merged['autopilot'])
    alt_frame = _enum(AltFrame, 'alt_frame', merged['alt_frame'])
    end_action = _enum(EndAction, 'end_action', merged['end_action'])
    if autopilot is Autopilot.PX4 and alt_frame is AltFrame.TERRAIN:
        raise ValueError("alt_frame 'terrain' is not supported by PX4 (it answers "
                         "MAV_MISSION_UNSUPPORTED_FRAME); use 'relative' or 'absolute'")
    for name, allowed in (('origin_source', ORIGIN_SOURCES),
                          ('home_alt_source', HOME_ALT_SOURCES)):
        if merged[name] not in allowed:
            raise ValueError(f'{name} must be one of {", ".join(allowed)}, got '
                             f'{merged[name]!r}')
    url = str(merged['connection_url']).strip()
    if not url.startswith(_URL_PREFIXES):
        raise ValueError('connection_url must be a pymavlink connection such as '
                         f'udpout:127.0.0.1:14550, got {merged["connection_url"]!r}')
    origin_values = (merged['origin.lat'], merged['origin.lon'], merged['origin.alt'])
    try:
        origin = GeoPoint(*origin_values)
    except ValueError as exc:
        raise ValueError(f'origin.{exc}') from None
    _finite(merged, ('home_alt_m', 'speed_m_s', 'takeoff_alt_m', 'max_deviation_h_m',
                     'max_deviation_v_m', 'envelope_h_m', 'envelope_v_m', 'cost_tolerance',
                     'rtl_alt_m', 'max_home_offset_m', 'planner_status_timeout_s'))
    speed = float(merged['speed_m_s'])
    takeoff = float(merged['takeoff_alt_m'])
    if 0.0 < takeoff < 1.0:
        raise ValueError(f'takeoff_alt_m must be 0 (automatic) or >= 1 m, got {takeoff}')
    link = (('timeout_s', float(merged['timeout_s'])),
            ('item_timeout_s', float(merged['item_timeout_s'])),
            ('download_item_timeout_s', float(merged['download_item_timeout_s'])),
            ('retries', int(merged['retries'])), ('attempts', int(merged['attempts'])),
            ('heartbeat_timeout_s', float(merged['heartbeat_timeout_s'])))
    return BridgeSettings(
        terrain=terrain, planner=planner, autostart=bool(merged['autostart']),
        auto_upload=bool(merged['auto_upload']),
        allow_unverified=bool(merged['allow_unverified']),
        planner_status_topic=str(merged['planner_status_topic']).strip(),
        planner_status_timeout_s=float(merged['planner_status_timeout_s']),
        diagnostics_period_s=float(merged['diagnostics_period_s']),
        origin_source=merged['origin_source'], origin=origin,
        origin_explicit=any(float(v) != 0.0 for v in origin_values),
        home_alt_source=merged['home_alt_source'], home_alt_m=float(merged['home_alt_m']),
        autopilot=autopilot, alt_frame=alt_frame, end_action=end_action,
        speed_m_s=speed if speed > 0.0 else None, takeoff_alt_m=takeoff if takeoff > 0 else None,
        max_items=int(merged['max_items']),
        max_deviation_h_m=float(merged['max_deviation_h_m']),
        max_deviation_v_m=float(merged['max_deviation_v_m']),
        envelope_h_m=float(merged['envelope_h_m']), envelope_v_m=float(merged['envelope_v_m']),
        cost_tolerance=float(merged['cost_tolerance']), rtl_alt_m=float(merged['rtl_alt_m']),
        max_home_offset_m=float(merged['max_home_offset_m']),
        allow_home_offset=bool(merged['allow_home_offset']), url=url,
        target_system=int(merged['target_system']) or None,
        target_component=int(merged['target_component']) or None,
        clear_first=bool(merged['clear_first']),
        set_current_and_start=bool(merged['set_current_and_start']),
        verify_download=bool(merged['verify_download']), link=link,
        explicit=frozenset(explicit))
