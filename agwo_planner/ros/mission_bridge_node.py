# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ``mission_bridge`` executable: the planner's verified Path in, a MAVLink mission out.

Inputs: ``plan`` (nav_msgs/Path in the ENU ``map`` frame, the planner's output), the
terrain to verify against (``scenario_path`` / ``dem_path`` parameters, or the
``map`` OccupancyGrid and ``elevation`` Image topics read exactly like the planner
node reads them), and the planner's ``~/status`` (parameter ``planner_status_topic``).
Outputs: ``~/status`` (std_msgs/String holding JSON, transient local; its
``verification`` holds the deviation, crash probabilities, costs, home offset, RTL
altitude and every flight part of the last check) and ``/diagnostics``
(``'<node>: mission'``); services ``~/upload`` and ``~/cancel``
(std_srvs/Trigger).  Parameters: :data:`SPECS`, declared in :func:`declare_parameters`.

Every Path is turned into a mission by the pure
:func:`~agwo_planner.mavlink.flight.build_verified`, exactly as ``agwo mission`` does:
the thinned polyline stays within ``max_deviation_h_m`` / ``max_deviation_v_m`` of the
Path and, flown as straight legs with the track envelope (``envelope_h_m`` /
``envelope_v_m``), must pass ``verify_path`` on the environment, never exceed the
Path's largest crash probability and cost at most ``cost_tolerance`` more (eq. 4); the
takeoff, the first leg and the end action (``return``: a return path planned and
verified; ``rtl`` at the RTL altitude; ``land``; ``none``) are verified too.  A mission
is first built with the Path's start as home (and ``rtl_alt_m``); at upload the
vehicle's home and RTL altitude are read (``read_vehicle_state``) and the mission is
rebuilt and re-verified with them: no home, a home farther than ``max_home_offset_m``
from the start (unless ``allow_home_offset``) or a failed check refuses the upload.
Without any terrain the bridge refuses (``'no terrain to verify against'``) unless
``allow_unverified`` (then nothing around the mission is verified either).
When the planner's status topic has a publisher (or a status was received), a Path is
only used once a ``succeeded`` planner status describes it (same start, goal and
number of poses); a terminal planner status that does not describe it, or none
within ``planner_status_timeout_s``, refuses it.

Threading: the Path and service callbacks only start a worker ``threading.Thread``
(gate on the planner status, build, upload) with a ``threading.Event`` for
cancellation, so ``~/upload`` answers at once.  A new Path cancels the running
worker (``upload_mission``'s ``cancel_event``: the vehicle is told
``MAV_MISSION_OPERATION_CANCELLED``).  Workers publish their status under the node
lock and only while they are the current job, so a superseded or cancelled upload
can never report ``uploaded``; ``uploaded`` is published only after
``upload_mission`` returned (final ``MISSION_ACK`` ``MAV_MISSION_ACCEPTED`` and, with
``verify_download``, a matching download).

Link: one pymavlink connection is opened at the first upload and kept, with the
autopilot found by its heartbeat, for the next ones (its input is drained first); a
failed upload closes it, so the next one reconnects and waits for a heartbeat
again.  It is closed when the node is destroyed.  The node is a plain
``rclpy.node.Node`` (no lifecycle).
"""

import collections
from dataclasses import dataclass
import json
import math
import threading
import time
from typing import Optional

from agwo_planner.env.model import Grid
from agwo_planner.mavlink import uploader
from agwo_planner.mavlink.flight import (build_verified, DEFAULT_COST_TOLERANCE,
                                         DEFAULT_ENVELOPE_H_M, DEFAULT_ENVELOPE_V_M,
                                         DEFAULT_MAX_HOME_OFFSET_M, FlightModel,
                                         MissionRefused, plan_return_path)
from agwo_planner.mavlink.geodesy import geodetic_to_map_xy, GeoPoint
from agwo_planner.mavlink.items import (AltFrame, Autopilot, build_mission, DEFAULT_MAX_ITEMS,
                                        EndAction)
from agwo_planner.mavlink.thinning import (DEFAULT_MAX_DEVIATION_H_M,
                                           DEFAULT_MAX_DEVIATION_V_M, UnsafePathError)
from agwo_planner.ros.conversions import (add_walls, diagnostic_status, fuse, GridGeometry,
                                          image_to_array, occupancy_grid_values,
                                          path_msg_to_array, TerrainSource, values_to_terrain)
from agwo_planner.ros.params import (descriptor, parameter_values, ParameterSpec,
                                     planner_options_to_parameters, settings_from_parameters,
                                     validation_result)
from agwo_planner.ros.params import SPECS as PLANNER_SPECS
from agwo_planner.ros.runtime import spin_until_shutdown
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger

#: Default node name (also the key of config/mission_bridge.yaml).
NODE_NAME = 'mission_bridge'

#: States published on ``~/status``.
IDLE, BUILDING, UPLOADING, UPLOADED, FAILED, CANCELLED = (
    'idle', 'building', 'uploading', 'uploaded', 'failed', 'cancelled')

#: Reason of a refusal without any terrain (and ``allow_unverified`` false).
NO_TERRAIN = 'no terrain to verify against'

#: How long shutdown waits for a worker thread to notice its cancel event.
JOIN_TIMEOUT_S = 5.0
#: Planner statuses kept to match Paths against.
PLANNER_HISTORY = 32
#: Largest distance (m) between a Path's end points and a planner status's start/goal.
MATCH_TOLERANCE_M = 1e-6
#: Statuses kept in :attr:`MissionBridgeNode.status_log` (the topic itself is depth 1).
STATUS_HISTORY = 256
#: Shortest interval between two ``uploading`` progress statuses.
PROGRESS_PERIOD_S = 0.1
#: Most messages discarded from a kept link before an upload.
DRAIN_LIMIT = 10000

LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
PLANNER_STATUS_QOS = QoSProfile(depth=PLANNER_HISTORY, history=HistoryPolicy.KEEP_LAST,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)

_URL_PREFIXES = ('udpin:', 'udpout:', 'udp:', 'udpbcast:', 'tcp:', 'tcpin:', '/dev/', 'COM')
_ORIGIN_SOURCES = ('auto', 'parameters', 'terrain')
_HOME_ALT_SOURCES = ('auto', 'origin', 'parameter')
_BIG = 1.0e6
_Spec = ParameterSpec          # the planner's specification type, so descriptor() applies


def _choices(kind):
    return 'one of ' + ', '.join(m.value for m in kind)


_OWN_SPECS = (
    # ---- behaviour
    _Spec('auto_upload', False, 'Upload every verified plan as soon as its mission is built; '
          'false = only when ~/upload is called.'),
    _Spec('allow_unverified', False, 'Build and upload missions even without any terrain to '
          'verify the path against (a warning is logged). Never bypasses a failed '
          'verification.'),
    _Spec('planner_status_topic', '/agwo_planner/status', "The planner's ~/status topic; a "
          'Path is used only once a succeeded status describes it (when the topic is '
          "available). '' = do not check.", read_only=True),
    _Spec('planner_status_timeout_s', 2.0, 'How long a Path waits for its planner status '
          'before it is refused (when the status topic is available).', 0.0, 60.0),
    _Spec('diagnostics_period_s', 1.0, 'Period of the /diagnostics status in seconds.', 0.01,
          60.0, read_only=True),
    # ---- georeference
    _Spec('origin_source', 'auto', 'Geodetic origin of the map frame: auto (the origin.* '
          "parameters if any is non-zero, else the scenario's / DEM's georeference), "
          'parameters or terrain.', constraints='one of ' + ', '.join(_ORIGIN_SOURCES)),
    _Spec('origin.lat', 0.0, 'Latitude of the map origin (0, 0, 0) in degrees (WGS 84).',
          -90.0, 90.0),
    _Spec('origin.lon', 0.0, 'Longitude of the map origin in degrees.', -180.0, 180.0),
    _Spec('origin.alt', 0.0, 'Altitude (AMSL) of map z = 0 in metres: absolute item '
          'altitudes are origin.alt + z.', -1.0e4, 1.0e5),
    _Spec('home_alt_source', 'auto', 'Ground altitude (AMSL) at home before the vehicle '
          'reports its own: auto (origin.alt + the terrain under the first pose), origin '
          "(the origin's altitude) or parameter (home_alt_m). At upload the vehicle's home "
          'is used.', constraints='one of ' + ', '.join(_HOME_ALT_SOURCES)),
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

#: Planner parameters the bridge shares (same names, defaults, ranges and meaning), so one
#: terrain is read the same way by both nodes.
SHARED_PARAMETERS = (
    'frame_id', 'map_mode', 'elevation_scale_m', 'elevation_offset_m', 'occupied_threshold',
    'allow_unknown', 'elevation.resolution', 'elevation.origin_x', 'elevation.origin_y',
    'elevation.flip_rows', 'dem_path', 'dem_resolution_m', 'scenario_path', 'h_min_m',
    'threats.x', 'threats.y', 'threats.height', 'threats.sigma', 'no_fly.x', 'no_fly.y',
    'no_fly.radius', 'no_fly.z_min', 'no_fly.z_max', 'd_t_min', 'd_t_max', 'max_climb_deg',
    'max_turn_deg', 'max_agl_m', 'ceiling_m', 'fuel_weight', 'threat_weight', 'fuel_per_km',
    'algorithm', 'pop_size', 'max_iter', 'seed')

#: Every parameter of the bridge by name: its own and the shared planner ones.
SPECS = {**{s.name: s for s in _OWN_SPECS}, **{n: PLANNER_SPECS[n] for n in SHARED_PARAMETERS}}

#: Shared parameters a scenario file sets when they are still at their defaults.
_SCENARIO_OPTIONS = ('d_t_min', 'd_t_max', 'max_climb_deg', 'max_turn_deg', 'max_agl_m',
                     'ceiling_m', 'fuel_weight', 'threat_weight', 'fuel_per_km', 'algorithm',
                     'pop_size', 'max_iter', 'seed')


@dataclass(frozen=True)
class BridgeSettings:
    """
    The bridge's parameters as plain, validated values.

    Attributes
    ----------
    terrain : agwo_planner.ros.params.NodeSettings
        The shared planner parameters (map interpretation, files, threats, ``d_t_min``
        and limits in ``terrain.planner``).
    auto_upload, allow_unverified, clear_first, set_current_and_start : bool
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
    link : dict
        Timing keywords of :func:`agwo_planner.mavlink.uploader.upload_mission`.

    """

    terrain: object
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

    @property
    def build_key(self):
        """Return the settings a built mission depends on (equal keys = same mission)."""
        return (self.terrain, self.origin_source, self.origin, self.origin_explicit,
                self.home_alt_source, self.home_alt_m, self.autopilot, self.alt_frame,
                self.end_action, self.speed_m_s, self.takeoff_alt_m, self.max_items,
                self.max_deviation_h_m, self.max_deviation_v_m, self.envelope_h_m,
                self.envelope_v_m, self.cost_tolerance, self.rtl_alt_m, self.allow_unverified)

    @property
    def link_key(self):
        """Return the settings a kept connection depends on."""
        return (self.url, self.target_system, self.target_component)


def declare_parameters(node):
    """
    Declare every parameter of the bridge on ``node``, with its descriptor.

    Parameters
    ----------
    node : rclpy.node.Node
        The node.

    Returns
    -------
    dict
        Parameter name -> value after overrides.

    """
    return {name: node.declare_parameter(name, spec.default, descriptor(spec)).value
            for name, spec in SPECS.items()}


def _enum(kind, name, value):
    try:
        return kind(str(value).lower())
    except ValueError:
        raise ValueError(f'{name} must be {_choices(kind)}, got {value!r}') from None


def settings_from_values(values):
    """
    Turn parameter values into validated :class:`BridgeSettings`.

    Parameters
    ----------
    values : Mapping
        Parameter name -> value (missing names keep their defaults).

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
    merged = {name: spec.default for name, spec in SPECS.items()}
    merged.update(values)
    shared = {name: merged[name] for name in SHARED_PARAMETERS}
    # Planner-only checks on parameters the bridge does not have must not fire here.
    shared['default_altitude_agl_m'] = max(PLANNER_SPECS['default_altitude_agl_m'].default,
                                           float(merged['d_t_min']))
    terrain = settings_from_parameters(shared)
    autopilot = _enum(Autopilot, 'autopilot', merged['autopilot'])
    alt_frame = _enum(AltFrame, 'alt_frame', merged['alt_frame'])
    end_action = _enum(EndAction, 'end_action', merged['end_action'])
    if autopilot is Autopilot.PX4 and alt_frame is AltFrame.TERRAIN:
        raise ValueError("alt_frame 'terrain' is not supported by PX4 (it answers "
                         "MAV_MISSION_UNSUPPORTED_FRAME); use 'relative' or 'absolute'")
    for name, allowed in (('origin_source', _ORIGIN_SOURCES),
                          ('home_alt_source', _HOME_ALT_SOURCES)):
        if merged[name] not in allowed:
            raise ValueError(f'{name} must be one of {", ".join(allowed)}, got '
                             f'{merged[name]!r}')
    url = str(merged['connection_url']).strip()
    if not url.startswith(_URL_PREFIXES):
        raise ValueError('connection_url must be a pymavlink connection such as '
                         f'udpout:127.0.0.1:14550, got {merged["connection_url"]!r}')
    topic = str(merged['planner_status_topic']).strip()
    origin_values = (merged['origin.lat'], merged['origin.lon'], merged['origin.alt'])
    try:
        origin = GeoPoint(*origin_values)
    except ValueError as exc:
        raise ValueError(f'origin.{exc}') from None
    for name in ('home_alt_m', 'speed_m_s', 'takeoff_alt_m', 'max_deviation_h_m',
                 'max_deviation_v_m', 'envelope_h_m', 'envelope_v_m', 'cost_tolerance',
                 'rtl_alt_m', 'max_home_offset_m', 'planner_status_timeout_s'):
        if not math.isfinite(float(merged[name])):
            raise ValueError(f'{name} must be finite, got {merged[name]}')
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
        terrain=terrain, auto_upload=bool(merged['auto_upload']),
        allow_unverified=bool(merged['allow_unverified']), planner_status_topic=topic,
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
        verify_download=bool(merged['verify_download']), link=link)


@dataclass(frozen=True)
class _Terrain:
    """The verification environment and what comes with it."""

    env: object                      # Environment, blocked cells not yet walled
    dem: object                      # raw ground Grid (home and terrain altitudes)
    blocked: Optional[np.ndarray]
    origin: Optional[tuple]          # georeference of the file, if any
    description: str


class _Refused(Exception):
    """A plan that must not be uploaded; the message is the status reason."""

    def __init__(self, reason, verified=None):
        super().__init__(reason)
        self.verified = verified


class _Job:
    """One worker: gate a plan on the planner status, build its mission, upload it."""

    def __init__(self, job_id, plan, kind, upload, settings, snapshot):
        self.id = job_id
        self.plan = plan                # dict: id, path, received, status_index
        self.kind = kind                # 'plan' (a new Path) or 'upload' (~/upload)
        self.upload = upload
        self.settings = settings
        self.snapshot = snapshot        # terrain inputs at the start
        self.event = threading.Event()
        self.thread = None
        self.started = time.monotonic()
        self.last_progress = 0.0
        self.last_phase = None


class MissionBridgeNode(Node):
    """
    Verified nav_msgs/Path in, MAVLink mission out (see the module docstring).

    Parameters
    ----------
    node_name : str
        Node name (default ``mission_bridge``).
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``,
        ``cli_args`` ...).

    """

    def __init__(self, node_name=NODE_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        self._lock = threading.RLock()
        self._changed = threading.Condition(self._lock)
        self._link_lock = threading.Lock()
        values = declare_parameters(self)
        self._settings = None
        self._config_error = ''
        try:
            self._settings = settings_from_values(values)
        except ValueError as exc:
            self._config_error = f'invalid parameters: {exc}'
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._version = 0
        self._file = self._map = self._image = None
        self._terrain_cache = None
        self._plan = None               # the latest plan record (dict)
        self._plan_counter = 0
        self._job = None
        self._job_counter = 0
        self._threads = []
        self._planner = collections.deque(maxlen=PLANNER_HISTORY)   # (index, status)
        self._planner_count = 0
        self._conn = None
        self._conn_key = None
        self._target = None
        self._closed = False
        self._stats = {'uploads': 0, 'failures': 0, 'cancelled': 0, 'refused': 0,
                       'last_latency_s': None, 'last_upload_s': None}
        self._status = {}
        self._history = collections.deque(maxlen=STATUS_HISTORY)   # (monotonic, status)

        if self._settings is not None:
            self._load_files()
        settings = self._settings
        self._cb_main = MutuallyExclusiveCallbackGroup()
        self._cb_timer = MutuallyExclusiveCallbackGroup()
        group = self._cb_main
        self._status_pub = self.create_publisher(String, '~/status', LATCHED)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(Path, 'plan', self._on_plan, 10, callback_group=group)
        self.create_subscription(OccupancyGrid, 'map', self._on_map, LATCHED,
                                 callback_group=group)
        self.create_subscription(Image, 'elevation', self._on_elevation, LATCHED,
                                 callback_group=group)
        topic = settings.planner_status_topic if settings is not None else ''
        self._planner_topic = topic
        if topic:
            self.create_subscription(String, topic, self._on_planner_status,
                                     PLANNER_STATUS_QOS, callback_group=group)
        self.create_service(Trigger, '~/upload', self._on_upload, callback_group=group)
        self.create_service(Trigger, '~/cancel', self._on_cancel, callback_group=group)
        period = settings.diagnostics_period_s if settings is not None else 1.0
        self.create_timer(period, self._publish_diagnostics, callback_group=self._cb_timer)
        with self._lock:
            if self._config_error:
                self.get_logger().error(self._config_error)
                self._publish_status(FAILED, self._config_error)
            else:
                self._publish_status(IDLE, 'waiting for a plan')
                self.get_logger().info(
                    f'ready: {settings.autopilot.value} missions, altitude '
                    f'{settings.alt_frame.value}, end {settings.end_action.value}, '
                    f'{"auto upload" if settings.auto_upload else "upload on ~/upload"} to '
                    f'{settings.url}; terrain: {self._terrain_summary()}')

    # ------------------------------------------------------------------ parameters

    def _parameter_values(self, changes=()):
        return parameter_values(self, SPECS, changes)

    def _validate_parameters(self, params):
        return validation_result(settings_from_values, self._parameter_values(params))

    def _apply_parameters(self, params):
        try:
            settings = settings_from_values(self._parameter_values())
        except ValueError as exc:           # cannot happen after validation
            self.get_logger().error(f'parameters not applied: {exc}')
            return
        with self._lock:
            self._settings = settings

    def _load_files(self):
        """Load scenario_path / dem_path (read-only parameters) once, at start-up."""
        terrain = self._settings.terrain
        try:
            if terrain.scenario_path:
                self._load_scenario(terrain.scenario_path)
            elif terrain.dem_path:
                self._load_dem(terrain)
        except (ValueError, ImportError, OSError) as exc:
            self._config_error = f'cannot load the terrain: {exc}'

    def _load_scenario(self, path):
        from agwo_planner.env.scenario import load_scenario

        scenario = load_scenario(path)
        env = scenario.environment
        options = {k: v for k, v in scenario.planner_options.items() if k in _SCENARIO_OPTIONS}
        changes = [Parameter(name, value=value)
                   for name, value in planner_options_to_parameters(options).items()
                   if self.get_parameter(name).value == SPECS[name].default]
        for result in self.set_parameters(changes):
            if not result.successful:
                raise ValueError(f'scenario {path}: option rejected: {result.reason}')
        dem = env.dem if env.dem is not None else env.terrain
        source = TerrainSource(
            dem, None, env.h_min if env.dem is not None else 0.0,
            peaks=tuple(scenario.peaks) if env.dem is not None else (),
            cones=tuple(scenario.cones) if env.dem is not None else env.cones,
            no_fly=env.no_fly, name=scenario.name, origin=env.origin, crs=env.crs,
            description=f'scenario {scenario.name} ({path})', geodetic=env.geodetic)
        self._version += 1
        self._file = (self._version, source)

    def _load_dem(self, terrain):
        from agwo_planner.env.raster import load_raster

        raster = load_raster(terrain.dem_path, target_resolution=terrain.dem_resolution_m or None)
        source = TerrainSource(raster.grid, None, terrain.h_min_m, name=raster.path,
                               origin=raster.georef.origin, crs=raster.georef.crs_string,
                               description=f'DEM {raster.path}',
                               geodetic=raster.georef.local_to_geo)
        self._version += 1
        self._file = (self._version, source)

    # ------------------------------------------------------------------ terrain inputs

    def _on_map(self, msg):
        with self._lock:
            settings = self._settings
            if settings is None:
                return
            t = settings.terrain
            try:
                if msg.header.frame_id != t.frame_id:
                    raise ValueError(f'map frame {msg.header.frame_id!r} is not '
                                     f'{t.frame_id!r}')
                geometry, values = occupancy_grid_values(msg)
                values_to_terrain(values, t.map_mode, scale_m=t.elevation_scale_m,
                                  offset_m=t.elevation_offset_m,
                                  occupied_threshold=t.occupied_threshold,
                                  allow_unknown=t.allow_unknown)
            except ValueError as exc:
                self.get_logger().error(f'map rejected: {exc}; keeping the previous terrain')
                return
            if (self._map is not None and self._map[1] == geometry
                    and np.array_equal(self._map[2], values)):
                return
            self._version += 1
            self._map = (self._version, geometry, values)
            self.get_logger().info(f'map {geometry.width} x {geometry.height} cells at '
                                   f'{geometry.resolution:g} m')

    def _on_elevation(self, msg):
        with self._lock:
            settings = self._settings
            if settings is None:
                return
            t = settings.terrain
            try:
                if msg.header.frame_id != t.frame_id:
                    raise ValueError(f'elevation frame {msg.header.frame_id!r} is not '
                                     f'{t.frame_id!r}')
                heights = image_to_array(msg, flip_rows=t.elevation_flip_rows)
                ny, nx = heights.shape
                geometry = None               # paired with a map of the same size
                if t.elevation_resolution > 0.0:
                    geometry = GridGeometry(nx, ny, t.elevation_resolution,
                                            t.elevation_origin_x, t.elevation_origin_y,
                                            t.frame_id)
            except ValueError as exc:
                self.get_logger().error(f'elevation rejected: {exc}')
                return
            if (self._image is not None and self._image[1] == geometry
                    and np.array_equal(self._image[2], heights, equal_nan=True)):
                return
            self._version += 1
            self._image = (self._version, geometry, heights)
            self.get_logger().info(f'elevation image {nx} x {ny}')

    def _snapshot(self):
        return {'file': self._file, 'map': self._map, 'image': self._image}

    def _terrain(self, snapshot, settings):
        """Return the _Terrain of the newest terrain input (cached), or None."""
        key = (snapshot['file'], snapshot['map'], snapshot['image'], settings.terrain)
        with self._lock:
            cache = self._terrain_cache
            if cache is not None and cache[0][0] is key[0] and cache[0][1] is key[1] \
                    and cache[0][2] is key[2] and cache[0][3] == key[3]:
                return cache[1]
        terrain = _assemble_terrain(snapshot, settings.terrain)
        with self._lock:
            self._terrain_cache = (key, terrain)
        return terrain

    def _terrain_summary(self):
        parts = []
        if self._map is not None:
            g = self._map[1]
            parts.append(f'map {g.width}x{g.height}@{g.resolution:g}m')
        if self._image is not None:
            parts.append('elevation image')
        if self._file is not None:
            parts.append(self._file[1].description)
        return ', '.join(parts) or 'none'

    # ------------------------------------------------------------------ planner status

    def _on_planner_status(self, msg):
        try:
            status = json.loads(msg.data)
        except ValueError:
            self.get_logger().warning(f'planner status is not JSON: {msg.data[:80]!r}')
            return
        if not isinstance(status, dict):
            return
        with self._changed:
            self._planner_count += 1
            self._planner.append((self._planner_count, status))
            self._changed.notify_all()

    def _planner_available(self):
        if not self._planner_topic:
            return False
        if self._planner:
            return True
        try:
            return self.count_publishers(self._planner_topic) > 0
        except Exception:                   # noqa: B902 - context shutting down
            return False

    def _planner_verdict(self, plan):
        """Return ('ok', note), ('refuse', reason) or ('wait', None) for a plan."""
        path = plan['path']
        for _, status in reversed(self._planner):
            if _describes(status, path):
                return 'ok', f'planner status succeeded (goal {status.get("goal_id")})'
        for index, status in self._planner:
            if index > plan['status_index'] and status.get('state') in (
                    'succeeded', 'failed', 'cancelled'):
                return 'refuse', (
                    f'the planner status after this path is {status.get("state")!r} '
                    f'({status.get("reason") or status.get("code") or "no reason"}) and does '
                    'not describe it: not a verified planner output')
        if not self._planner_available():
            return 'ok', 'planner status not available'
        return 'wait', None

    def _wait_planner_status(self, job):
        """Block until the plan's planner status decides; return the note or raise."""
        deadline = job.started + job.settings.planner_status_timeout_s
        with self._changed:
            while True:
                if job.event.is_set():
                    return None
                verdict, text = self._planner_verdict(job.plan)
                if verdict == 'ok':
                    return text
                if verdict == 'refuse':
                    raise _Refused(text, verified=False)
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    raise _Refused(f'no planner status describes this path within '
                                   f'{job.settings.planner_status_timeout_s:g} s '
                                   f'({self._planner_topic}): not a verified planner output',
                                   verified=False)
                self._changed.wait(min(remaining, 0.05))

    # ------------------------------------------------------------------ plan, services

    def _on_plan(self, msg):
        with self._lock:
            self._plan_counter += 1
            plan_id = self._plan_counter
            received = time.monotonic()
            self._cancel_job(f'superseded by plan {plan_id}')
            settings = self._settings
            path = path_msg_to_array(msg)
            reason = ''
            if self._config_error:
                reason = self._config_error
            elif msg.header.frame_id != settings.terrain.frame_id:
                reason = (f'plan frame {msg.header.frame_id!r} is not '
                          f'{settings.terrain.frame_id!r} (no tf2)')
            elif len(path) < 2:
                reason = f'plan has {len(path)} poses; at least 2 are needed'
            elif not np.all(np.isfinite(path)):
                reason = 'plan has non-finite positions'
            self._plan = {'id': plan_id, 'path': path, 'received': received,
                          'status_index': self._planner_count, 'mission': None,
                          'mission_key': None, 'verified': None, 'reason': reason}
            if reason:
                self._stats['refused'] += 1
                self.get_logger().error(f'plan {plan_id} refused: {reason}')
                self._publish_status(FAILED, reason, plan=self._plan)
                return
            self._start_job(self._plan, 'plan', settings.auto_upload)

    def _on_upload(self, request, response):
        with self._lock:
            job, plan = self._job, self._plan
            if self._config_error:
                response.success, response.message = False, self._config_error
            elif job is not None and job.upload:
                response.success = False
                response.message = f'already uploading plan {job.plan["id"]}'
            elif job is not None:
                job.upload = True
                response.success = True
                response.message = (f'upload of plan {plan["id"]} starts when its mission is '
                                    'built')
            elif plan is None:
                response.success, response.message = False, 'nothing to upload: no plan received'
            elif plan['mission'] is None and plan['verified'] is False:
                response.success = False
                response.message = f'not verified: {plan["reason"]}'
            elif plan['mission'] is None:
                response.success = False
                response.message = (f'nothing to upload: plan {plan["id"]} has no mission'
                                    + (f' ({plan["reason"]})' if plan['reason'] else ''))
            else:
                self._start_job(plan, 'upload', True)
                response.success = True
                response.message = (f'upload of plan {plan["id"]} '
                                    f'({len(plan["mission"].items)} items) started')
        self.get_logger().info(f'~/upload: {response.message}')
        return response

    def _on_cancel(self, request, response):
        with self._lock:
            job = self._job
            if job is None:
                response.success, response.message = False, 'nothing to cancel'
            else:
                response.success = True
                response.message = f'cancelling plan {job.plan["id"]}'
                self._cancel_job('cancelled by ~/cancel')
        self.get_logger().info(f'~/cancel: {response.message}')
        return response

    # ------------------------------------------------------------------ jobs

    def _cancel_job(self, reason):
        job = self._job
        if job is None:
            return
        job.event.set()
        self._job = None
        self._stats['cancelled'] += 1
        if self.context.ok():
            self.get_logger().info(f'plan {job.plan["id"]}: {reason}')
        self._publish_status(CANCELLED, reason, plan=job.plan, settings=job.settings)

    def _start_job(self, plan, kind, upload):
        self._job_counter += 1
        job = _Job(self._job_counter, plan, kind, upload, self._settings, self._snapshot())
        self._job = job
        waiting = kind == 'plan' and bool(job.settings.planner_status_topic)
        self._publish_status(BUILDING if kind == 'plan' else UPLOADING,
                             'waiting for the planner status' if waiting else
                             ('building the mission' if kind == 'plan' else 'upload started'),
                             plan=plan, settings=job.settings)
        job.thread = threading.Thread(target=self._worker, args=(job,),
                                      name=f'agwo_mission_{job.id}', daemon=True)
        self._threads = [t for t in self._threads if t.is_alive()] + [job.thread]
        job.thread.start()

    def _current(self, job):
        return job is self._job and not job.event.is_set()

    def _worker(self, job):
        try:
            state, fields = self._execute(job)
        except _Refused as exc:
            state, fields = FAILED, {'reason': str(exc), 'refused': True,
                                     'verified': exc.verified}
        except uploader.MissionCancelledError as exc:
            state, fields = CANCELLED, {'reason': str(exc), 'result_name': exc.result_name,
                                        'phase': exc.phase}
        except uploader.MissionUploadError as exc:
            state, fields = FAILED, {'reason': f'{exc.phase} failed ({exc.result_name}): {exc}',
                                     'result_name': exc.result_name, 'seq': exc.seq,
                                     'phase': exc.phase}
        except Exception as exc:            # noqa: B902 - report, never kill the node
            state, fields = FAILED, {'reason': f'internal error: {exc!r}',
                                     'result_name': 'INTERNAL_ERROR'}
        self._finish(job, state, fields)

    def _execute(self, job):
        """Gate, build and upload; runs in the worker thread, returns (state, fields)."""
        settings, plan = job.settings, job.plan
        note = ''
        if job.kind == 'plan' and settings.planner_status_topic:
            note = self._wait_planner_status(job)
            if job.event.is_set():
                return CANCELLED, {'reason': 'cancelled while waiting for the planner status'}
            self._progress(job, BUILDING, 'building the mission', force=True)
        mission, verified, info = self._mission(job)
        with self._lock:
            if not self._current(job):
                return CANCELLED, {'reason': 'cancelled'}
            plan['mission'], plan['verified'], plan['reason'] = mission, verified, ''
            plan['info'] = info
            upload = job.upload
        fields = {'verified': verified, 'mission': mission, 'note': note}
        if not upload:
            return IDLE, dict(fields, reason=f'mission of {len(mission.items)} items ready; '
                                             'call ~/upload to upload it')
        with self._link_lock:
            if job.event.is_set():
                return CANCELLED, {'reason': 'cancelled before the upload'}
            self._progress(job, UPLOADING, f'connecting to {settings.url}', mission=mission,
                           phase='connect', force=True)
            link = dict(settings.link)
            try:
                conn, target = self._link(settings)
                if target is None:
                    target = uploader.wait_heartbeat(
                        conn, target_system=settings.target_system,
                        target_component=settings.target_component or 1,
                        timeout_s=link['heartbeat_timeout_s'], cancel_event=job.event)
                    self._target = target
                if verified:
                    state = uploader.read_vehicle_state(
                        conn, target=target, autopilot=settings.autopilot.value,
                        timeout_s=link['timeout_s'], retries=link['retries'],
                        cancel_event=job.event)
                    checked = self._for_vehicle(job, state)
                    mission = checked.mission
                    with self._lock:
                        if not self._current(job):
                            return CANCELLED, {'reason': 'cancelled'}
                        plan['report'] = checked.report()
                        plan['mission'] = mission        # what goes to the vehicle
                    fields['mission'] = mission
                result = uploader.upload_mission(
                    conn, mission, target=target, clear=settings.clear_first,
                    verify=settings.verify_download, start=settings.set_current_and_start,
                    target_system=settings.target_system,
                    target_component=settings.target_component,
                    progress=lambda p: self._on_progress(job, mission, p),
                    cancel_event=job.event, **link)
            except (uploader.MissionCancelledError, _Refused):
                raise                       # the link stays usable
            except Exception:               # noqa: B902 - reconnect next time, then re-raise
                self._close_link()
                raise
            self._target = result.target
        return UPLOADED, dict(fields, result=result, result_name=result.ack,
                              reason=f'{result.count} items accepted by '
                                     f'{result.target.autopilot_name} system '
                                     f'{result.target.system}')

    def _mission(self, job):
        """Return (mission, verified, info) for the job's plan, building it if needed."""
        settings, plan = job.settings, job.plan
        terrain = None
        try:
            terrain = self._terrain(job.snapshot, settings)
        except ValueError as exc:
            raise _Refused(f'the terrain cannot be used: {exc}', verified=False) from None
        with self._lock:
            key = plan['mission_key']
            if (plan['mission'] is not None and key is not None and key[1] is terrain
                    and key[0] == settings.build_key):
                return plan['mission'], plan['verified'], plan.get('info', {})
        path = plan['path']
        if terrain is None and not settings.allow_unverified:
            raise _Refused(NO_TERRAIN, verified=False)
        origin, origin_source = _origin(settings, terrain)
        # a raster's map frame is a shifted projected CRS: convert exactly when the origin is
        # the raster's own; an origin from parameters means an ENU tangent plane
        to_geodetic = None
        if terrain is not None and origin_source.startswith('georeference'):
            to_geodetic = getattr(terrain.env, 'geodetic', None)
        home_alt, home_source = _home_alt(settings, terrain, origin, path[0])
        dem = None if terrain is None else terrain.dem
        terrain_alt = None if dem is None else (lambda xy: dem.height(xy[:, 0], xy[:, 1]))
        t0 = time.perf_counter()
        report = None
        if terrain is None:
            self.get_logger().warning(f'plan {plan["id"]}: no terrain to verify against; '
                                      'building the mission UNVERIFIED (allow_unverified)')
            try:
                mission = build_mission(
                    path, origin, is_safe=lambda points: (True, 'unverified'),
                    autopilot=settings.autopilot, alt_frame=settings.alt_frame,
                    home_alt_m=home_alt, end_action=(EndAction.LAND if settings.end_action is
                                                     EndAction.RETURN else settings.end_action),
                    speed_m_s=settings.speed_m_s, takeoff_alt_m=settings.takeoff_alt_m,
                    max_items=settings.max_items, to_geodetic=to_geodetic,
                    max_deviation_h_m=settings.max_deviation_h_m,
                    max_deviation_v_m=settings.max_deviation_v_m)
            except UnsafePathError as exc:
                raise _Refused(f'not verified: {exc}', verified=False) from None
            except ValueError as exc:
                raise _Refused(f'cannot build the mission: {exc}') from None
        else:
            context = {'model': _flight_model(terrain, settings, float(path[:, 2].max())),
                       'origin': origin, 'to_geodetic': to_geodetic,
                       'terrain_alt': terrain_alt}
            with self._lock:
                plan['context'] = context
            checked = self._verify(job, context, home_xy=path[0, :2], home_alt=home_alt,
                                   home_latlon=None, home_source=home_source,
                                   rtl_alt=settings.rtl_alt_m)
            mission, report = checked.mission, checked.report()
        info = {'build_s': time.perf_counter() - t0, 'origin': origin_source,
                'home_alt': home_source,
                'terrain': 'none' if terrain is None else terrain.description}
        with self._lock:
            plan['mission_key'] = (settings.build_key, terrain)
            plan['report'] = report
        return mission, terrain is not None, info

    def _verify(self, job, context, *, home_xy, home_alt, home_latlon, home_source, rtl_alt):
        """Return the VerifiedMission of the job's plan for a home, or raise _Refused."""
        settings, plan = job.settings, job.plan
        path = plan['path']
        back = None
        if settings.end_action is EndAction.RETURN:
            back = plan.get('return_path')
            if back is None:
                try:
                    back = plan_return_path(context['model'].env, path[-1], path[0],
                                            settings.terrain.planner)
                except MissionRefused as exc:
                    raise _Refused(f'not verified: {exc.reason}', verified=False) from None
                with self._lock:
                    plan['return_path'] = back
        try:
            return build_verified(
                path, context['model'], context['origin'], autopilot=settings.autopilot,
                alt_frame=settings.alt_frame, end_action=settings.end_action,
                home_xy=home_xy, home_alt_m=home_alt, home_latlon=home_latlon,
                home_source=home_source, max_home_offset_m=settings.max_home_offset_m,
                allow_home_offset=settings.allow_home_offset, speed_m_s=settings.speed_m_s,
                takeoff_alt_m=settings.takeoff_alt_m, max_items=settings.max_items,
                max_deviation_h_m=settings.max_deviation_h_m,
                max_deviation_v_m=settings.max_deviation_v_m,
                to_geodetic=context['to_geodetic'], terrain_alt=context['terrain_alt'],
                rtl_alt_m=rtl_alt, return_path=back)
        except MissionRefused as exc:
            with self._lock:
                plan['report'] = exc.report or None
            raise _Refused(f'not verified: {exc.reason}', verified=False) from None
        except ValueError as exc:
            raise _Refused(f'cannot build the mission: {exc}') from None

    def _for_vehicle(self, job, state):
        """Rebuild and re-verify the mission with the vehicle's home and RTL altitude."""
        settings, plan = job.settings, job.plan
        if state.home is None:
            said = f' ({"; ".join(state.notes)})' if state.notes else ''
            raise _Refused('the vehicle reports no home position yet (no position fix?): the '
                           'takeoff and the leg to the first waypoint cannot be verified; '
                           f'nothing uploaded{said}', verified=False)
        rtl = state.rtl_alt_m
        if settings.end_action is EndAction.RTL and rtl is None:
            raise _Refused('end action rtl: the vehicle did not report its RTL altitude, so '
                           'the return leg cannot be verified; use end_action return or land',
                           verified=False)
        context = plan['context']
        home_xy = geodetic_to_map_xy(state.home.lat, state.home.lon, context['origin'],
                                     context['to_geodetic'])
        return self._verify(job, context, home_xy=home_xy, home_alt=state.home.alt,
                            home_latlon=(state.home.lat, state.home.lon),
                            home_source="the vehicle's HOME_POSITION", rtl_alt=rtl)

    # ------------------------------------------------------------------ link

    def _link(self, settings):
        """Return (connection, cached target or None); called with the link lock held."""
        if self._conn is not None and self._conn_key != settings.link_key:
            self._close_link()
        if self._conn is None:
            if self._closed:
                raise uploader.MissionCancelledError('node shutting down', phase='heartbeat',
                                                     result_name='CANCELLED')
            try:
                self._conn = uploader.connect(settings.url)
            except (OSError, ValueError) as exc:
                raise uploader.MissionUploadError(f'cannot open {settings.url}: {exc}',
                                                  phase='connect',
                                                  result_name='CONNECT_FAILED') from None
            self._conn_key = settings.link_key
            self._target = None
            return self._conn, None
        for _ in range(DRAIN_LIMIT):        # messages that arrived between two uploads
            if self._conn.recv_match(blocking=False) is None:
                break
        return self._conn, self._target

    def _close_link(self):
        conn, self._conn, self._target, self._conn_key = self._conn, None, None, None
        if conn is not None:
            try:
                conn.close()
            except OSError:
                pass

    # ------------------------------------------------------------------ status

    def _on_progress(self, job, mission, progress):
        if progress.phase == 'done':
            return
        self._progress(job, UPLOADING, progress.message, mission=mission,
                       phase=progress.phase, done=progress.done, total=progress.total,
                       retries=progress.retries)

    def _progress(self, job, state, reason, *, force=False, **fields):
        now = time.monotonic()
        phase = fields.get('phase')
        if not force and phase == job.last_phase and now - job.last_progress < \
                PROGRESS_PERIOD_S and fields.get('done') != fields.get('total'):
            return
        with self._lock:
            if not self._current(job):
                return
            job.last_progress, job.last_phase = now, phase
            self._publish_status(state, reason, plan=job.plan, settings=job.settings,
                                 **fields)

    def _finish(self, job, state, fields):
        with self._lock:
            if job is not self._job:
                if state == UPLOADED and self.context.ok():
                    self.get_logger().warning(f'plan {job.plan["id"]}: the upload completed '
                                              'after it was superseded or cancelled; not '
                                              'reported')
                return
            self._job = None
            plan = job.plan
            log = self.get_logger() if self.context.ok() else None
            refused = fields.pop('refused', False)
            if state == FAILED and refused:
                plan['verified'] = fields.get('verified')
                plan['reason'] = fields['reason']
                plan['mission'] = None
                self._stats['refused'] += 1
            elif state == FAILED:
                self._stats['failures'] += 1
            elif state == CANCELLED:
                self._stats['cancelled'] += 1
            if state == UPLOADED:
                now = time.monotonic()
                fields['latency_s'] = now - plan['received'] if job.kind == 'plan' else None
                fields['duration_s'] = fields['result'].duration_s
                self._stats['uploads'] += 1
                self._stats['last_upload_s'] = fields['duration_s']
                self._stats['last_latency_s'] = fields['latency_s']
            if log is not None:
                text = f'plan {plan["id"]}: {state}: {fields.get("reason", "")}'
                if state == FAILED:
                    log.error(text)
                elif state == UPLOADED and not fields.get('verified'):
                    log.warning(text + ' (UNVERIFIED mission)')
                else:
                    log.info(text)
            self._publish_status(state, fields.pop('reason', ''), plan=plan,
                                 settings=job.settings, **fields)

    def _publish_status(self, state, reason, *, plan=None, settings=None, mission=None,
                        result=None, verified=None, note='', result_name='', seq=None,
                        phase='', done=None, total=None, retries=None, duration_s=None,
                        latency_s=None):
        settings = settings or self._settings
        report = None if plan is None else plan.get('report')
        if mission is None and plan is not None:
            mission = plan.get('mission')
        if verified is None and plan is not None:
            verified = plan.get('verified')
        status = {
            'state': state, 'reason': reason, 'plan_id': None if plan is None else plan['id'],
            'items': 0 if mission is None else len(mission.items),
            'waypoints': 0 if mission is None else len(mission.waypoints),
            'path_points': None if plan is None else len(plan['path']),
            'verified': verified, 'result_name': result_name, 'seq': seq, 'phase': phase,
            'done': done, 'total': total, 'retries': retries,
            'duration_s': _number(duration_s), 'latency_s': _number(latency_s),
            'autopilot': None if settings is None else settings.autopilot.value,
            'alt_frame': None if settings is None else settings.alt_frame.value,
            'url': None if settings is None else settings.url,
            'home': None if mission is None else [mission.home.lat, mission.home.lon,
                                                  mission.home.alt],
            'note': note, 'stamp': self.get_clock().now().nanoseconds * 1e-9,
            'end_action': None if settings is None else settings.end_action.value,
            'verification': _status_report(report)}
        if result is not None:
            t = result.target
            status['vehicle'] = {'system': t.system, 'component': t.component,
                                 'autopilot': t.autopilot_name}
            status['retries'] = result.upload.retries
            status['upload_s'] = _number(result.upload.duration_s)
            status['download_s'] = (None if result.download is None else
                                    _number(result.download.duration_s))
            status['downloaded'] = None if result.downloaded is None else len(result.downloaded)
        self._status = status
        self._history.append((time.monotonic(), status))
        try:
            self._status_pub.publish(String(data=json.dumps(status)))
        except Exception:                   # noqa: B902 - context shutting down
            pass
        self._publish_diagnostics()

    def _publish_diagnostics(self):
        with self._lock:
            status = dict(self._status)
            settings = self._settings
            state = status.get('state', IDLE)
            if self._config_error or state == FAILED:
                level = DiagnosticStatus.ERROR
            elif state == CANCELLED or (status.get('verified') is False and state in (
                    UPLOADING, UPLOADED, IDLE) and status.get('items')):
                level = DiagnosticStatus.WARN
            else:
                level = DiagnosticStatus.OK
            message = self._config_error or state + (f': {status["reason"]}'
                                                     if status.get('reason') else '')
            values = {key: status.get(key) for key in (
                'state', 'reason', 'plan_id', 'items', 'verified', 'result_name', 'seq',
                'autopilot', 'url')}
            values.update(self._stats)
            values['terrain'] = self._terrain_summary()
            values['connected'] = self._conn is not None
            values['planner_status'] = ('not checked' if not self._planner_topic else
                                        f'{len(self._planner)} received')
            values['allow_unverified'] = None if settings is None else settings.allow_unverified
            array = DiagnosticArray()
            array.header.stamp = self.get_clock().now().to_msg()
            array.status.append(diagnostic_status(f'{self.get_name()}: mission', level,
                                                  message[:500], values))
        try:
            self._diag_pub.publish(array)
        except Exception:                   # noqa: B902 - context shutting down
            pass

    # ------------------------------------------------------------------ teardown, accessors

    def destroy_node(self):
        """Cancel and join the workers, close the MAVLink connection, destroy the node."""
        with self._lock:
            self._closed = True
            job = self._job
            if job is not None:
                job.event.set()
                self._job = None
            with self._changed:
                self._changed.notify_all()
        for thread in list(self._threads):
            if thread is not threading.current_thread():
                thread.join(JOIN_TIMEOUT_S)
        with self._link_lock:
            self._close_link()
        super().destroy_node()

    @property
    def status(self):
        """Return a copy of the last published status dict (the ``~/status`` JSON)."""
        with self._lock:
            return dict(self._status)

    @property
    def recent_statuses(self):
        """Return the last statuses, oldest first (``~/status`` keeps only the latest)."""
        with self._lock:
            return [status for _, status in self._history]

    @property
    def status_log(self):
        """Return the last ``(time.monotonic(), status)`` pairs, oldest first."""
        with self._lock:
            return list(self._history)

    @property
    def inputs(self):
        """Return the inputs held: ``map``, ``elevation``, ``file``, counters of updates."""
        with self._lock:
            return {'map': self._map is not None, 'elevation': self._image is not None,
                    'file': self._file is not None, 'terrain_version': self._version,
                    'planner_statuses': len(self._planner)}

    @property
    def mission(self):
        """Return the Mission built for the latest plan, or None."""
        with self._lock:
            return None if self._plan is None else self._plan['mission']

    @property
    def statistics(self):
        """Return counters and timings (uploads, failures, latencies)."""
        with self._lock:
            return dict(self._stats)

    @property
    def configure_error(self):
        """Return why the parameters or the terrain file were refused ('' if they were not)."""
        return self._config_error


# ---------------------------------------------------------------------- helpers (pure)


def _number(value):
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _status_report(report):
    """Return the deviation, crash probability, cost and flight parts of a report."""
    if not report:
        return None
    out = {'ok': report.get('ok'), 'reason': report.get('reason', '')}
    for name in ('fidelity', 'return_fidelity'):
        fid = report.get(name)
        if fid:
            out[name] = {'max_deviation_h_m': fid['max_deviation_h_m'],
                         'max_deviation_v_m': fid['max_deviation_v_m'],
                         'max_crash_probability': fid['max_crash_probability'],
                         'cost_path': fid['cost']['path']['total'],
                         'cost_mission': fid['cost']['mission']['total'],
                         'cost_difference': fid['cost']['difference'],
                         'cost_relative': fid['cost']['relative']}
    home = report.get('home') or {}
    out['home_offset_m'] = home.get('offset_from_start_m')
    out['home_source'] = home.get('source')
    out['rtl_alt_m'] = report.get('rtl_alt_m')
    flight = report.get('flight') or {}
    out['flight'] = [{'name': leg['name'], 'ok': leg['ok'], 'reason': leg['reason']}
                     for leg in flight.get('legs', [])]
    return out


def _describes(status, path):
    """Return True when a planner status is the succeeded status of ``path``."""
    if status.get('state') != 'succeeded' or status.get('poses') != len(path):
        return False
    try:
        start = np.asarray(status.get('start'), dtype=float)
        goal = np.asarray(status.get('goal'), dtype=float)
    except (TypeError, ValueError):
        return False
    return (start.shape == (3,) and goal.shape == (3,)
            and bool(np.all(np.abs(start - path[0]) <= MATCH_TOLERANCE_M))
            and bool(np.all(np.abs(goal - path[-1]) <= MATCH_TOLERANCE_M)))


def _merge_image(heights, blocked, image):
    unknown = np.isnan(image)
    merged = image.copy()
    merged[unknown] = np.nanmin(image)
    blocked = unknown if blocked is None else (blocked | unknown)
    return merged, blocked


def _assemble_terrain(snapshot, t):
    """
    Return the _Terrain of the newest input, as the planner node assembles it.

    Parameters
    ----------
    snapshot : dict
        ``file``, ``map`` and ``image`` inputs, each ``(version, ...)`` or None.
    t : agwo_planner.ros.params.NodeSettings
        The shared planner settings.

    Returns
    -------
    _Terrain or None
        None without any terrain input.

    Raises
    ------
    ValueError
        If the newest input cannot be turned into terrain.

    """
    file_in, map_in, image = snapshot['file'], snapshot['map'], snapshot['image']
    paired = None
    if image is not None and image[1] is None and map_in is not None:
        if image[2].shape == (map_in[1].height, map_in[1].width):
            paired = image
    candidates = []
    if file_in is not None:
        candidates.append((file_in[0], 'file'))
    if map_in is not None:
        candidates.append((max(map_in[0], paired[0] if paired else -1), 'map'))
    if image is not None and image[1] is not None:
        candidates.append((image[0], 'image'))
    if not candidates:
        return None
    kind = max(candidates)[1]
    threats = file_in[1] if file_in is not None else None
    common = {} if threats is None else {'peaks': threats.peaks, 'cones': threats.cones,
                                         'no_fly': threats.no_fly}
    if kind == 'file':
        source = file_in[1]
        blocked = None
    else:
        if kind == 'map':
            _, geometry, values = map_in
            heights, blocked = values_to_terrain(
                values, t.map_mode, scale_m=t.elevation_scale_m, offset_m=t.elevation_offset_m,
                occupied_threshold=t.occupied_threshold, allow_unknown=t.allow_unknown)
            description = f'map {geometry.width} x {geometry.height}'
            if paired is not None:
                heights, blocked = _merge_image(heights, blocked, paired[2])
                description += ' + elevation image'
        else:
            _, geometry, raw = image
            heights, blocked = _merge_image(None, None, raw)
            description = f'elevation image {geometry.width} x {geometry.height}'
        dem = Grid(heights, geometry.x0, geometry.y0, geometry.resolution, geometry.resolution)
        blocked = blocked if blocked.any() else None
        source = TerrainSource(dem, blocked, t.h_min_m, name=description,
                               description=description, **common)
    env = fuse(source, peaks=t.peaks, no_fly=t.no_fly)
    return _Terrain(env, source.dem, blocked, source.origin, source.description)


def _flight_model(terrain, settings, top_z):
    """
    Return the FlightModel of the terrain with the bridge's verification settings.

    Parameters
    ----------
    terrain : _Terrain
        The environment.
    settings : BridgeSettings
        The settings (``d_t_min``, ``d_t_max``, limits and weights in
        ``settings.terrain.planner``; envelope and cost tolerance).
    top_z : float
        Highest altitude of the dense path; blocked cells become walls high enough
        that no leg at or below it can pass them.

    Returns
    -------
    FlightModel
        The checks.

    """
    config = settings.terrain.planner
    env = terrain.env
    if terrain.blocked is not None:
        wall = max(float(env.terrain.heights.max()), top_z) + config.d_t_min + 1.0
        if config.ceiling_m is not None:
            wall = max(wall, float(config.ceiling_m))
        env = add_walls(env, terrain.blocked, wall)
    return FlightModel(env, d_t_min=config.d_t_min, d_t_max=config.d_t_max,
                       limits=config.limits, weights=config.weights,
                       envelope_h_m=settings.envelope_h_m, envelope_v_m=settings.envelope_v_m,
                       cost_tolerance=settings.cost_tolerance)


def _origin(settings, terrain):
    """Return (GeoPoint, where it came from) or raise _Refused."""
    georef = None if terrain is None else terrain.origin
    source = settings.origin_source
    if source == 'parameters' or (source == 'auto' and settings.origin_explicit):
        return settings.origin, 'parameters origin.*'
    if georef is not None:
        return GeoPoint(*georef), f'georeference of {terrain.description}'
    if source == 'terrain':
        raise _Refused("origin_source is 'terrain' but the terrain has no georeference")
    raise _Refused('no geodetic origin: set origin.lat, origin.lon and origin.alt, or use a '
                   'georeferenced scenario_path / dem_path')


def _home_alt(settings, terrain, origin, start):
    """Return (home ground altitude AMSL, where it came from) before the vehicle reports."""
    if settings.home_alt_source == 'parameter':
        return settings.home_alt_m, 'parameter home_alt_m'
    if settings.home_alt_source == 'auto' and terrain is not None:
        ground = float(terrain.dem.height(start[0], start[1]))
        if math.isfinite(ground):
            return origin.alt + ground, 'origin.alt + the terrain under the first pose'
    return origin.alt, "the origin's altitude"


# ---------------------------------------------------------------------- entry point


def main(args=None):
    """
    Run the mission bridge until SIGINT or an external shutdown.

    Parameters
    ----------
    args : list of str, optional
        Command line (``--ros-args ...``); default ``sys.argv``.

    Returns
    -------
    int
        0 after a clean shutdown.

    """
    return spin_until_shutdown(MissionBridgeNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
