# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Typed, immutable mission items built from a planned path (no pymavlink).

:func:`build_mission` turns a dense map-frame path into the items an autopilot
flies: the path is thinned and verified as straight legs (:func:`thin_path`), the
waypoints are converted to WGS84 with integer ``round(deg * 1e7)`` coordinates, and
the flavour's framing is added:

* ArduPilot: seq 0 is a home placeholder (ArduPilot overwrites it with the real
  home), ``NAV_TAKEOFF`` at seq 1, then the waypoints;
* PX4: no home slot, ``NAV_TAKEOFF`` at seq 0.

Both then get an optional ``DO_CHANGE_SPEED``, the waypoints and an end action
(``NAV_RETURN_TO_LAUNCH``; ``NAV_LAND`` at the goal; a verified return segment as more
waypoints and ``NAV_LAND`` where it ends; or nothing).  Map z is an altitude above the
map's datum: ``origin.alt`` is the altitude (AMSL) of map z = 0, so an item's altitude
is, per frame: absolute ``origin.alt + z``; relative ``origin.alt + z - home_alt`` (home's
ground altitude AMSL, the vehicle's when it reported one); terrain ``z - terrain(x, y)``
(the DEM under the item, map z).  :func:`item_map_z` inverts it.
The numbers of MAV_CMD, MAV_FRAME and MAV_MISSION_RESULT are the MAVLink common
dialect's, written out here so this module does not import pymavlink.
"""

from dataclasses import dataclass, field, replace
import enum
import math
from typing import Optional, Tuple

from agwo_planner.mavlink.geodesy import deg_to_e7, e7_to_deg, GeoPoint, map_to_global
from agwo_planner.mavlink.thinning import (DEFAULT_MAX_DEVIATION_H_M,
                                           DEFAULT_MAX_DEVIATION_V_M, thin_path,
                                           thin_path_indices, UnsafePathError)
import numpy as np

# --- MAV_CMD (common.xml) ---------------------------------------------------------------
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_NAV_LOITER_TURNS = 18
MAV_CMD_NAV_LOITER_TIME = 19
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_NAV_LOITER_TO_ALT = 31
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_SET_MISSION_CURRENT = 224
MAV_CMD_MISSION_START = 300

# --- MAV_FRAME ----------------------------------------------------------------------------
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_INT = 5
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
MAV_FRAME_GLOBAL_TERRAIN_ALT_INT = 11

#: Global frames and their ``_INT`` twin (ArduPilot reports the plain ones on download).
FRAME_TO_INT = {
    MAV_FRAME_GLOBAL: MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT: MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT: MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
#: ``_INT`` frames and their plain twin (the frames QGC files and WPL files use).
FRAME_FROM_INT = {v: k for k, v in FRAME_TO_INT.items()}
GLOBAL_FRAMES = frozenset(FRAME_TO_INT) | frozenset(FRAME_FROM_INT)

# --- MAV_MISSION_TYPE / MAV_AUTOPILOT / MAV_TYPE -------------------------------------
MAV_MISSION_TYPE_MISSION = 0
MAV_AUTOPILOT_GENERIC = 0
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_INVALID = 8
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_QUADROTOR = 2
MAV_TYPE_GCS = 6

# --- MAV_MISSION_RESULT ------------------------------------------------------------------
MAV_MISSION_RESULT_NAMES = {
    0: 'MAV_MISSION_ACCEPTED', 1: 'MAV_MISSION_ERROR', 2: 'MAV_MISSION_UNSUPPORTED_FRAME',
    3: 'MAV_MISSION_UNSUPPORTED', 4: 'MAV_MISSION_NO_SPACE', 5: 'MAV_MISSION_INVALID',
    6: 'MAV_MISSION_INVALID_PARAM1', 7: 'MAV_MISSION_INVALID_PARAM2',
    8: 'MAV_MISSION_INVALID_PARAM3', 9: 'MAV_MISSION_INVALID_PARAM4',
    10: 'MAV_MISSION_INVALID_PARAM5_X', 11: 'MAV_MISSION_INVALID_PARAM6_Y',
    12: 'MAV_MISSION_INVALID_PARAM7', 13: 'MAV_MISSION_INVALID_SEQUENCE',
    14: 'MAV_MISSION_DENIED', 15: 'MAV_MISSION_OPERATION_CANCELLED',
}
MAV_MISSION_ACCEPTED = 0
MAV_MISSION_ERROR = 1
MAV_MISSION_UNSUPPORTED_FRAME = 2
MAV_MISSION_NO_SPACE = 4
MAV_MISSION_INVALID_SEQUENCE = 13
MAV_MISSION_DENIED = 14
MAV_MISSION_OPERATION_CANCELLED = 15

#: Commands whose param5-7 are a position.
LOCATION_COMMANDS = frozenset({
    MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_UNLIM, MAV_CMD_NAV_LOITER_TURNS,
    MAV_CMD_NAV_LOITER_TIME, MAV_CMD_NAV_LAND, MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_LOITER_TO_ALT,
})

#: Smallest takeoff altitude above home accepted by :func:`build_mission` (m).
MIN_TAKEOFF_ALT_M = 1.0
#: Default largest number of mission items (framing items included; a return segment
#: doubles the waypoints, and ArduPilot Copter and PX4 store several hundred).
DEFAULT_MAX_ITEMS = 200


def mission_result_name(code):
    """Return the MAV_MISSION_RESULT name of ``code`` (or ``'MAV_MISSION_RESULT_<n>'``)."""
    return MAV_MISSION_RESULT_NAMES.get(int(code), f'MAV_MISSION_RESULT_{int(code)}')


def canonical_frame(frame):
    """Return the ``_INT`` variant of a global frame, other frames unchanged."""
    return FRAME_TO_INT.get(int(frame), int(frame))


class AltFrame(enum.Enum):
    """Altitude reference of mission items (after ArduPilot autotest's ``AltFrame``)."""

    RELATIVE = 'relative'
    ABSOLUTE = 'absolute'
    TERRAIN = 'terrain'

    @property
    def mav_frame(self):
        """Return the ``MAV_FRAME_*_INT`` number used in ``MISSION_ITEM_INT``."""
        return {AltFrame.RELATIVE: MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                AltFrame.ABSOLUTE: MAV_FRAME_GLOBAL_INT,
                AltFrame.TERRAIN: MAV_FRAME_GLOBAL_TERRAIN_ALT_INT}[self]

    @classmethod
    def from_frame(cls, frame):
        """Return the altitude frame of a MAV_FRAME number, or None for non-global frames."""
        return {MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: cls.RELATIVE,
                MAV_FRAME_GLOBAL_INT: cls.ABSOLUTE,
                MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: cls.TERRAIN}.get(canonical_frame(frame))


class Autopilot(enum.Enum):
    """Autopilot flavour: decides the home slot and the supported frames."""

    ARDUPILOT = 'ardupilot'
    PX4 = 'px4'

    @property
    def mav_autopilot(self):
        """Return the MAV_AUTOPILOT number of the flavour's heartbeat."""
        return MAV_AUTOPILOT_ARDUPILOTMEGA if self is Autopilot.ARDUPILOT else MAV_AUTOPILOT_PX4

    @property
    def home_at_seq0(self):
        """Return True when seq 0 is the home position (ArduPilot)."""
        return self is Autopilot.ARDUPILOT


class EndAction(enum.Enum):
    """What the vehicle does after the last waypoint."""

    RTL = 'rtl'
    RETURN = 'return'
    LAND = 'land'
    NONE = 'none'


def _enum(kind, value, name):
    if isinstance(value, kind):
        return value
    try:
        return kind(str(value).lower())
    except ValueError:
        allowed = ', '.join(repr(m.value) for m in kind)
        raise ValueError(f'{name} must be one of {allowed}, got {value!r}') from None


def _f32(value):
    """Return ``value`` rounded to float32, as MAVLink's float fields carry it."""
    return float(np.float32(value))


def _same_float(a, b):
    return (math.isnan(a) and math.isnan(b)) or a == b


@dataclass(frozen=True, eq=False)
class MissionItem:
    """
    One mission item, exactly as it travels in ``MISSION_ITEM_INT``.

    Float fields are stored rounded to float32, so an item equals the one the
    autopilot receives and reports back; equality treats NaN params as equal.

    Attributes
    ----------
    seq : int
        Sequence number (0-based position in the mission).
    frame : int
        MAV_FRAME number.
    command : int
        MAV_CMD number.
    params : tuple of float
        param1 to param4 (NaN allowed, for example "yaw unchanged").
    lat_e7 : int
        Latitude (x), degrees * 1e7 rounded; 0 for commands without a position.
    lon_e7 : int
        Longitude (y), degrees * 1e7 rounded.
    alt_m : float
        Altitude (z) in metres, in the item's frame.
    current : int
        1 for the item marked current (seq 0 here), else 0.
    autocontinue : int
        1 to continue with the next item when this one completes.
    mission_type : int
        MAV_MISSION_TYPE (0, the mission).

    """

    seq: int
    frame: int
    command: int
    params: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    lat_e7: int = 0
    lon_e7: int = 0
    alt_m: float = 0.0
    current: int = 0
    autocontinue: int = 1
    mission_type: int = MAV_MISSION_TYPE_MISSION

    def __post_init__(self):
        for name, lo, hi in (('seq', 0, 65535), ('frame', 0, 255), ('command', 0, 65535),
                             ('lat_e7', -900_000_000, 900_000_000),
                             ('lon_e7', -1_800_000_000, 1_800_000_000), ('current', 0, 1),
                             ('autocontinue', 0, 1), ('mission_type', 0, 255)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f'MissionItem.{name} must be an int, got {value!r}')
            if not lo <= value <= hi:
                raise ValueError(f'MissionItem.{name} must be in [{lo}, {hi}], got {value}')
            object.__setattr__(self, name, int(value))
        params = tuple(self.params)
        if len(params) != 4:
            raise ValueError(f'MissionItem.params must have 4 values, got {len(params)}')
        try:
            params = tuple(_f32(p) for p in params)
        except (TypeError, ValueError):
            raise ValueError(f'MissionItem.params must be numbers, got {self.params!r}') from None
        if any(math.isinf(p) for p in params):
            raise ValueError(f'MissionItem.params must not be infinite, got {params!r}')
        object.__setattr__(self, 'params', params)
        try:
            alt = _f32(self.alt_m)
        except (TypeError, ValueError):
            raise ValueError(f'MissionItem.alt_m must be a number, got {self.alt_m!r}') from None
        if not math.isfinite(alt):
            raise ValueError(f'MissionItem.alt_m must be finite, got {self.alt_m!r}')
        object.__setattr__(self, 'alt_m', alt)

    def _key(self):
        return (self.seq, self.frame, self.command,
                tuple('nan' if math.isnan(p) else p for p in self.params),
                self.lat_e7, self.lon_e7, self.alt_m, self.current, self.autocontinue,
                self.mission_type)

    def __eq__(self, other):
        if not isinstance(other, MissionItem):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    @property
    def has_location(self):
        """Return True when param5-7 are a global position."""
        return self.command in LOCATION_COMMANDS and self.frame in GLOBAL_FRAMES

    @property
    def lat_deg(self):
        """Return the latitude in degrees."""
        return e7_to_deg(self.lat_e7)

    @property
    def lon_deg(self):
        """Return the longitude in degrees."""
        return e7_to_deg(self.lon_e7)

    def replace(self, **changes):
        """Return a copy with ``changes`` applied (and validated)."""
        return replace(self, **changes)

    def to_dict(self):
        """Return the item as a dict with MISSION_ITEM_INT's field names."""
        p1, p2, p3, p4 = self.params
        return {'seq': self.seq, 'frame': self.frame, 'command': self.command,
                'current': self.current, 'autocontinue': self.autocontinue,
                'param1': p1, 'param2': p2, 'param3': p3, 'param4': p4,
                'x': self.lat_e7, 'y': self.lon_e7, 'z': self.alt_m,
                'mission_type': self.mission_type}

    @classmethod
    def from_fields(cls, seq, frame, command, current, autocontinue, param1, param2, param3,
                    param4, x, y, z, mission_type=MAV_MISSION_TYPE_MISSION):
        """
        Build an item from MISSION_ITEM_INT's fields.

        Parameters
        ----------
        seq : int
            Sequence number.
        frame : int
            MAV_FRAME.
        command : int
            MAV_CMD.
        current : int
            Current flag.
        autocontinue : int
            Autocontinue flag.
        param1 : float
            Param 1.
        param2 : float
            Param 2.
        param3 : float
            Param 3.
        param4 : float
            Param 4.
        x : int
            Latitude * 1e7.
        y : int
            Longitude * 1e7.
        z : float
            Altitude.
        mission_type : int
            MAV_MISSION_TYPE.

        Returns
        -------
        MissionItem
            The item.

        """
        return cls(seq=int(seq), frame=int(frame), command=int(command),
                   params=(param1, param2, param3, param4), lat_e7=int(x), lon_e7=int(y),
                   alt_m=z, current=int(current), autocontinue=int(autocontinue),
                   mission_type=int(mission_type))


@dataclass(frozen=True, eq=False)
class Mission:
    """
    A built mission: its items and what they were built from.

    Attributes
    ----------
    items : tuple of MissionItem
        The items, ``items[i].seq == i``.
    autopilot : Autopilot
        The flavour.
    alt_frame : AltFrame
        Altitude reference of the waypoints.
    home : GeoPoint
        Home position (lat, lon, ground altitude AMSL).
    origin : GeoPoint
        Geodetic origin of the map frame (``origin.alt`` = altitude of map z = 0).
    waypoints : numpy.ndarray
        The verified thinned polyline ``(k, 3)`` in map metres, one NAV_WAYPOINT each.
    waypoint_seqs : tuple of int
        Sequence number of the NAV_WAYPOINT of each row of ``waypoints``.
    end_action : EndAction
        The end action.
    speed_m_s : float or None
        Speed set by ``DO_CHANGE_SPEED``, if any.
    n_path_points : int
        Number of points of the dense path the mission was thinned from.
    keep : tuple of int
        Indices of ``waypoints`` in the dense path.
    home_map : tuple of float
        Home ``(x, y, ground z)`` in map metres.
    takeoff_z : float
        Map z where the takeoff climb ends.
    return_waypoints : numpy.ndarray, optional
        The verified thinned return segment (``end_action`` return).
    return_seqs : tuple of int
        Sequence numbers of the return waypoints.
    return_keep : tuple of int
        Indices of ``return_waypoints`` in the dense return path.

    """

    items: Tuple[MissionItem, ...]
    autopilot: Autopilot
    alt_frame: AltFrame
    home: GeoPoint
    origin: GeoPoint
    waypoints: np.ndarray = field(repr=False)
    waypoint_seqs: Tuple[int, ...] = ()
    end_action: EndAction = EndAction.RETURN
    speed_m_s: Optional[float] = None
    n_path_points: int = 0
    keep: Tuple[int, ...] = ()
    home_map: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    takeoff_z: float = 0.0
    return_waypoints: Optional[np.ndarray] = field(default=None, repr=False)
    return_seqs: Tuple[int, ...] = ()
    return_keep: Tuple[int, ...] = ()

    def __len__(self):
        return len(self.items)

    @property
    def home_in_items(self):
        """Return True when ``items[0]`` is the home placeholder (ArduPilot)."""
        return self.autopilot.home_at_seq0

    @property
    def flown_waypoints(self):
        """Return every NAV_WAYPOINT position in flight order (mission, then return)."""
        if self.return_waypoints is None:
            return self.waypoints
        return np.vstack([self.waypoints, self.return_waypoints])


def _framing_count(autopilot, end_action, speed_m_s):
    n = 1 + (1 if autopilot.home_at_seq0 else 0)            # takeoff (+ home)
    n += 0 if speed_m_s is None else 1
    n += 0 if end_action is EndAction.NONE else 1
    return n


def _geodetic(points, origin, to_geodetic):
    if to_geodetic is None:
        return map_to_global(points, origin)
    lat, lon = to_geodetic(points[:, 0], points[:, 1])
    return np.column_stack([np.asarray(lat, dtype=float).reshape(-1),
                            np.asarray(lon, dtype=float).reshape(-1), points[:, 2]])


def _ground(terrain_alt_m, points, name):
    if callable(terrain_alt_m):
        ground = np.asarray(terrain_alt_m(points[:, :2]), dtype=float).reshape(-1)
    else:
        ground = np.asarray(terrain_alt_m, dtype=float).reshape(-1)
    if ground.shape != (len(points),) or not np.all(np.isfinite(ground)):
        raise ValueError(f'terrain_alt_m must give {len(points)} finite altitudes '
                         f'(one per {name}), got shape {ground.shape}')
    return ground


def item_altitude(z, frame, *, origin_alt, home_alt, ground_z=None):
    """
    Return the item altitude of map altitudes ``z`` in an altitude frame.

    Parameters
    ----------
    z : array_like
        Map z (metres above the map's datum, which is ``origin_alt`` AMSL).
    frame : AltFrame
        The altitude frame.
    origin_alt : float
        AMSL altitude of map z = 0.
    home_alt : float
        Home's ground altitude AMSL (relative frame).
    ground_z : array_like, optional
        Terrain under each point in map z (terrain frame).

    Returns
    -------
    numpy.ndarray
        Item altitudes in metres.

    """
    z = np.asarray(z, dtype=float)
    if frame is AltFrame.ABSOLUTE:
        return origin_alt + z
    if frame is AltFrame.RELATIVE:
        return origin_alt + z - home_alt
    return z - np.asarray(ground_z, dtype=float)


def item_map_z(alt_m, frame, *, origin_alt, home_alt, ground_z=None):
    """Return the map z of item altitudes: the inverse of :func:`item_altitude`."""
    alt = np.asarray(alt_m, dtype=float)
    if frame is AltFrame.ABSOLUTE:
        return alt - origin_alt
    if frame is AltFrame.RELATIVE:
        return alt + home_alt - origin_alt
    return alt + np.asarray(ground_z, dtype=float)


def build_mission(path, origin, *, is_safe, autopilot, alt_frame=AltFrame.RELATIVE,
                  home_alt_m=None, end_action, speed_m_s=None,
                  terrain_alt_m=None, takeoff_alt_m=None, max_items=DEFAULT_MAX_ITEMS,
                  max_deviation_h_m=DEFAULT_MAX_DEVIATION_H_M,
                  max_deviation_v_m=DEFAULT_MAX_DEVIATION_V_M, to_geodetic=None,
                  home_xy=None, home_latlon=None, return_path=None, return_is_safe=None):
    """
    Build the mission items for a planned path.

    The path is thinned by :func:`thin_path` and the thinned polyline, flown as
    straight legs, must pass ``is_safe``; no item is built from anything else.  Home is
    ``home_xy`` (default the path's first point) on the ground at ``home_alt_m``.  The
    vehicle takes off vertically there to the first point's altitude and then flies
    one NAV_WAYPOINT per polyline point.  With ``end_action`` return, ``return_path``
    (a verified path from the goal back to the start) is thinned the same way with
    ``return_is_safe`` and appended, followed by NAV_LAND where it ends.  The takeoff,
    the first leg and the end action are checked by
    :func:`agwo_planner.mavlink.flight.verify_flight`, not here.

    Parameters
    ----------
    path : array_like
        Dense path ``(n, 3)`` in map-frame metres; z is above the map datum
        (``origin.alt`` is the AMSL altitude of z = 0).
    origin : GeoPoint or tuple
        Geodetic origin ``(lat, lon, alt)`` of the map frame.
    is_safe : callable
        ``is_safe(points (k, 3)) -> (ok, reason)``, the verifier of straight legs.
    autopilot : Autopilot or str
        ``'ardupilot'`` (home at seq 0, takeoff at seq 1) or ``'px4'`` (no home slot).
    alt_frame : AltFrame or str
        ``'relative'`` (default, ``origin.alt + z - home_alt_m``), ``'absolute'`` (AMSL,
        ``origin.alt + z``) or ``'terrain'`` (``z - terrain_alt_m``; ArduPilot only).
    home_alt_m : float, optional
        Ground altitude AMSL at home; default ``origin.alt`` (map z = 0).
    end_action : EndAction or str
        ``'return'`` (needs ``return_path``), ``'rtl'``, ``'land'`` (at the last waypoint)
        or ``'none'`` (hold at the last waypoint); required: which one is safe depends on
        the flight around the mission (:mod:`agwo_planner.mavlink.flight`).
    speed_m_s : float, optional
        Ground speed set by a DO_CHANGE_SPEED after takeoff.
    terrain_alt_m : callable or array_like, optional
        Terrain under the waypoints in map z, required for ``'terrain'``: a callable
        ``(k, 2) xy -> (k,)`` (or, without a return segment, an array aligned with the
        thinned polyline).
    takeoff_alt_m : float, optional
        Takeoff altitude above home; default the first point's.
    max_items : int
        Largest total number of items, framing items included.
    max_deviation_h_m, max_deviation_v_m : float
        Deviation bounds of the thinning (metres; see :func:`thin_path`).
    to_geodetic : callable, optional
        Exact map -> WGS84 conversion ``(x, y) -> (lat, lon)`` for a map frame that is a
        shifted projected CRS (a raster's); default the ENU tangent plane at ``origin``.
    home_xy : array_like, optional
        Home ``(x, y)`` in map metres; default the path's first point.
    home_latlon : tuple, optional
        Home ``(lat, lon)`` as reported by the vehicle (default converted from
        ``home_xy``).
    return_path : array_like, optional
        Dense verified return path ``(r, 3)`` (``end_action`` return).
    return_is_safe : callable, optional
        Verifier of the return segment's thinnings.

    Returns
    -------
    Mission
        The items and their provenance.

    Raises
    ------
    ValueError
        If an argument is invalid (the message names it).
    UnsafePathError
        If no safe thinned polyline fits in ``max_items``.

    """
    autopilot = _enum(Autopilot, autopilot, 'autopilot')
    alt_frame = _enum(AltFrame, alt_frame, 'alt_frame')
    end_action = _enum(EndAction, end_action, 'end_action')
    origin = origin if isinstance(origin, GeoPoint) else (
        GeoPoint.from_mapping(origin) if isinstance(origin, dict) else GeoPoint(*origin))
    if autopilot is Autopilot.PX4 and alt_frame is AltFrame.TERRAIN:
        raise ValueError("alt_frame 'terrain' is not supported by PX4 (it answers "
                         "MAV_MISSION_UNSUPPORTED_FRAME); use 'relative' or 'absolute'")
    if speed_m_s is not None:
        if not isinstance(speed_m_s, (int, float, np.floating)) or isinstance(speed_m_s, bool) \
                or not math.isfinite(speed_m_s) or not 0 < speed_m_s <= 100:
            raise ValueError(f'speed_m_s must be in (0, 100] m/s, got {speed_m_s!r}')
        speed_m_s = float(speed_m_s)
    home_alt = origin.alt if home_alt_m is None else float(home_alt_m)
    if not math.isfinite(home_alt):
        raise ValueError(f'home_alt_m must be finite, got {home_alt_m!r}')
    if alt_frame is AltFrame.TERRAIN and terrain_alt_m is None:
        raise ValueError("alt_frame 'terrain' needs terrain_alt_m (the terrain altitude "
                         'under each waypoint)')
    if end_action is EndAction.RETURN and (return_path is None or return_is_safe is None):
        raise ValueError("end_action 'return' needs return_path (a verified path from the "
                         'goal back to the start) and return_is_safe')
    if isinstance(max_items, bool) or not isinstance(max_items, (int, np.integer)):
        raise ValueError(f'max_items must be an integer, got {max_items!r}')
    framing = _framing_count(autopilot, end_action, speed_m_s)
    reserved = 2 if end_action is EndAction.RETURN else 0
    if max_items < framing + 2 + reserved:
        raise ValueError(f'max_items must be >= {framing + 2 + reserved} for this mission '
                         f'({framing} framing items and {2 + reserved} waypoints), '
                         f'got {max_items}')

    dense = np.asarray(path, dtype=float)
    keep = thin_path_indices(dense, is_safe, max_items=int(max_items) - framing - reserved,
                             max_deviation_h_m=max_deviation_h_m,
                             max_deviation_v_m=max_deviation_v_m)
    waypoints = dense[keep].copy()
    back, back_keep = None, ()
    if end_action is EndAction.RETURN:
        back_dense = np.asarray(return_path, dtype=float)
        back_keep = thin_path_indices(
            back_dense, return_is_safe, max_items=int(max_items) - framing - len(waypoints),
            max_deviation_h_m=max_deviation_h_m, max_deviation_v_m=max_deviation_v_m)
        back = back_dense[back_keep].copy()
    flown = waypoints if back is None else np.vstack([waypoints, back])

    lla = _geodetic(flown, origin, to_geodetic)
    lat_e7 = deg_to_e7(lla[:, 0], 'latitude')
    lon_e7 = deg_to_e7(lla[:, 1], 'longitude')
    z = flown[:, 2]
    ground = None
    if alt_frame is AltFrame.TERRAIN:
        if back is not None and not callable(terrain_alt_m):
            raise ValueError('terrain_alt_m must be a callable (xy -> terrain) with a return '
                             'segment')
        ground = _ground(terrain_alt_m, flown, 'thinned waypoint')
    alts = item_altitude(z, alt_frame, origin_alt=origin.alt, home_alt=home_alt,
                         ground_z=ground)

    hxy = dense[0, :2] if home_xy is None else np.asarray(home_xy, dtype=float).reshape(2)
    if home_latlon is not None:
        home_lat, home_lon = (float(v) for v in home_latlon)
    else:
        hlla = _geodetic(np.array([[hxy[0], hxy[1], 0.0]]), origin, to_geodetic)
        home_lat, home_lon = float(hlla[0, 0]), float(hlla[0, 1])
    home_ground_z = home_alt - origin.alt
    first_rel = float(origin.alt + z[0] - home_alt)
    takeoff = first_rel if takeoff_alt_m is None else float(takeoff_alt_m)
    if not math.isfinite(takeoff) or takeoff < MIN_TAKEOFF_ALT_M:
        raise ValueError(
            f'takeoff_alt_m must be >= {MIN_TAKEOFF_ALT_M} m above home, got {takeoff:.2f} m '
            f'(the path starts {first_rel:.2f} m above home, whose ground is at {home_alt:.2f} '
            'm AMSL); check the home altitude or pass takeoff_alt_m')

    # ArduPilot Copter ignores yaw (param4) in NAV_WAYPOINT/TAKEOFF; it stores 0.  PX4
    # reads it as a heading, NaN meaning "unchanged".
    yaw = 0.0 if autopilot is Autopilot.ARDUPILOT else math.nan
    frame = alt_frame.mav_frame
    items = []

    def add(**fields):
        items.append(MissionItem(seq=len(items), current=1 if not items else 0, **fields))

    if autopilot.home_at_seq0:
        add(frame=MAV_FRAME_GLOBAL_INT, command=MAV_CMD_NAV_WAYPOINT, params=(0, 0, 0, 0),
            lat_e7=int(deg_to_e7(home_lat, 'latitude')),
            lon_e7=int(deg_to_e7(home_lon, 'longitude')), alt_m=home_alt)
    # Takeoff altitude in the mission's frame (relative: above home; absolute: AMSL;
    # terrain: above the ground under the first point).
    if alt_frame is AltFrame.RELATIVE:
        takeoff_alt = takeoff
    elif alt_frame is AltFrame.ABSOLUTE:
        takeoff_alt = home_alt + takeoff
    else:
        takeoff_alt = float(alts[0]) + (takeoff - first_rel)
    add(frame=frame, command=MAV_CMD_NAV_TAKEOFF, params=(0, 0, 0, yaw),
        lat_e7=int(lat_e7[0]), lon_e7=int(lon_e7[0]), alt_m=takeoff_alt)
    if speed_m_s is not None:
        # param1 1 = ground speed, param3 -1 = throttle unchanged, param4 0 = absolute.
        add(frame=MAV_FRAME_MISSION, command=MAV_CMD_DO_CHANGE_SPEED,
            params=(1, speed_m_s, -1, 0))
    seqs = []
    for k in range(len(flown)):
        seqs.append(len(items))
        add(frame=frame, command=MAV_CMD_NAV_WAYPOINT, params=(0, 0, 0, yaw),
            lat_e7=int(lat_e7[k]), lon_e7=int(lon_e7[k]), alt_m=float(alts[k]))
    if end_action is EndAction.RTL:
        add(frame=MAV_FRAME_MISSION, command=MAV_CMD_NAV_RETURN_TO_LAUNCH)
    elif end_action in (EndAction.LAND, EndAction.RETURN):
        add(frame=frame, command=MAV_CMD_NAV_LAND, params=(0, 0, 0, yaw),
            lat_e7=int(lat_e7[-1]), lon_e7=int(lon_e7[-1]), alt_m=0.0)

    home = GeoPoint(home_lat, home_lon, home_alt)
    n_main = len(waypoints)
    return Mission(items=tuple(items), autopilot=autopilot, alt_frame=alt_frame, home=home,
                   origin=origin, waypoints=waypoints, waypoint_seqs=tuple(seqs[:n_main]),
                   end_action=end_action, speed_m_s=speed_m_s, n_path_points=len(dense),
                   keep=tuple(int(k) for k in keep),
                   home_map=(float(hxy[0]), float(hxy[1]), float(home_ground_z)),
                   takeoff_z=float(home_ground_z + takeoff),
                   return_waypoints=back, return_seqs=tuple(seqs[n_main:]),
                   return_keep=tuple(int(k) for k in back_keep))


@dataclass(frozen=True)
class Comparison:
    """
    Item-by-item comparison of a sent and a downloaded mission.

    Attributes
    ----------
    ok : bool
        True when no mismatch was found.
    mismatches : tuple of str
        One line per differing field (``'seq 3: lat_e7 sent ... got ...'``).
    notes : tuple of str
        Leniencies applied (for example seq 0 being the vehicle's home).

    """

    ok: bool
    mismatches: Tuple[str, ...] = ()
    notes: Tuple[str, ...] = ()


def compare_missions(sent, received, *, home_at_seq0=False, alt_tolerance_m=0.01,
                     param_tolerance=1e-4):
    """
    Compare the items sent with the items downloaded back, item by item.

    Frames are compared up to their ``_INT`` synonym (ArduPilot reports
    ``GLOBAL_RELATIVE_ALT`` for an item sent as ``GLOBAL_RELATIVE_ALT_INT``), and not at
    all for items without a position; lat/lon must match exactly; altitudes within
    ``alt_tolerance_m`` (ArduPilot stores centimetres); params within
    ``param_tolerance`` (NaN equals NaN).  The ``current`` flag is not compared: the
    vehicle reports its own current item.

    Parameters
    ----------
    sent : sequence of MissionItem
        The items uploaded.
    received : sequence of MissionItem
        The items downloaded.
    home_at_seq0 : bool
        ArduPilot: seq 0 is overwritten with the vehicle's home, so only its presence
        and command are checked.
    alt_tolerance_m : float
        Altitude tolerance in metres.
    param_tolerance : float
        Absolute tolerance of param1-4.

    Returns
    -------
    Comparison
        The verdict, mismatches and notes.

    """
    mismatches, notes = [], []
    if len(sent) != len(received):
        mismatches.append(f'count: sent {len(sent)} items, vehicle has {len(received)}')
    for a, b in zip(sent, received):
        where = f'seq {a.seq}'
        if b.seq != a.seq:
            mismatches.append(f'{where}: downloaded item has seq {b.seq}')
            continue
        if home_at_seq0 and a.seq == 0:
            if b.command != a.command:
                mismatches.append(f'{where}: home command sent {a.command} got {b.command}')
            notes.append(
                'seq 0 is the home position, which ArduPilot overwrites with its own '
                f'(sent {a.lat_deg:.7f}, {a.lon_deg:.7f}, {a.alt_m:.2f} m; vehicle reports '
                f'{b.lat_deg:.7f}, {b.lon_deg:.7f}, {b.alt_m:.2f} m): compared leniently')
            continue
        if b.command != a.command:
            mismatches.append(f'{where}: command sent {a.command} got {b.command}')
            continue
        if a.has_location or b.has_location:
            if canonical_frame(b.frame) != canonical_frame(a.frame):
                mismatches.append(f'{where}: frame sent {a.frame} got {b.frame}')
            if b.lat_e7 != a.lat_e7:
                mismatches.append(f'{where}: lat_e7 sent {a.lat_e7} got {b.lat_e7}')
            if b.lon_e7 != a.lon_e7:
                mismatches.append(f'{where}: lon_e7 sent {a.lon_e7} got {b.lon_e7}')
            if not abs(b.alt_m - a.alt_m) <= alt_tolerance_m:
                mismatches.append(f'{where}: alt sent {a.alt_m:.3f} got {b.alt_m:.3f}')
        for i, (pa, pb) in enumerate(zip(a.params, b.params)):
            if not (_same_float(pa, pb) or abs(pa - pb) <= param_tolerance):
                mismatches.append(f'{where}: param{i + 1} sent {pa} got {pb}')
        if b.autocontinue != a.autocontinue:
            mismatches.append(f'{where}: autocontinue sent {a.autocontinue} '
                              f'got {b.autocontinue}')
    return Comparison(not mismatches, tuple(mismatches), tuple(notes))


__all__ = [
    'AltFrame', 'Autopilot', 'build_mission', 'canonical_frame', 'compare_missions',
    'Comparison', 'EndAction', 'item_altitude', 'item_map_z', 'Mission', 'MissionItem',
    'mission_result_name', 'thin_path', 'UnsafePathError',
]
