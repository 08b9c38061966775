# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
MAVLink mission protocol client: upload, download back and compare, clear, start.

This is the only module of the package that imports pymavlink (``MAVLINK20=1`` is
set first, so frames carry ``mission_type``).  Every function takes an injected
connection ``conn`` with pymavlink's interface (``conn.mav.<message>_send(...)``,
``conn.recv_match(blocking=True, timeout=...)``), so tests and the ROS node can hand
in any link.  The client follows the devguide's mission protocol
(``ros_mavlink.md`` section 3):

* wait for the autopilot's HEARTBEAT (a GCS or a camera on the link is ignored);
* :func:`read_vehicle_state` (called by the caller, before the whole-flight check):
  HOME_POSITION, GLOBAL_POSITION_INT and the return-altitude parameter;
* optionally ``MISSION_CLEAR_ALL``; then ``MISSION_COUNT``, resent on timeout; a
  ``MAV_MISSION_NO_SPACE`` or ``ERROR`` answer within ``boot_retry_s`` (5 s) of the
  start is the vehicle's boot window (ArduPilot refuses for about 1.8 s after its
  first heartbeat) and is retried with backoff;
* answer every ``MISSION_REQUEST_INT`` *and* legacy ``MISSION_REQUEST`` (ArduPilot)
  with ``MISSION_ITEM_INT`` for the requested seq, re-sending on duplicate requests
  and never advancing on its own; requests for another mission type or an
  out-of-range seq are ignored;
* a ``MISSION_ACK`` ``MAV_MISSION_INVALID_SEQUENCE`` is a NACK that does not end the
  transfer (ArduPilot sends one for an item it did not ask for); any other
  non-accepted ACK ends it with :class:`MissionRejectedError`;
* success only on ``MISSION_ACK`` ``MAV_MISSION_ACCEPTED`` after every item was sent;
  timeouts raise :class:`MissionTimeoutError`, cancellation (a ``threading.Event``)
  answers the vehicle with ``MAV_MISSION_OPERATION_CANCELLED`` and raises
  :class:`MissionCancelledError`; all are :class:`MissionUploadError`, naming the
  result and the item seq;
* then the mission is downloaded back and compared item by item (on ArduPilot seq 0
  is the vehicle's home and is compared leniently; altitudes within 12 mm, since
  ArduPilot truncates to whole centimetres);
* every phase has an overall deadline (:func:`transfer_deadline_s` per attempt of
  upload and download, ``(retries + 1) * timeout`` for commands and the state
  read), so no peer, however it behaves, keeps the client busy for ever; a download
  accepts at most ``max_count`` items and rejects an invalid item
  (:class:`MissionProtocolError`).

Timeouts (devguide): 1.5 s per request, 5 retries.  During an upload the vehicle
drives the transfer and re-requests what it misses, so items are only ever sent in
answer to a request: re-sending one on our own is at best useless and at worst
harmful (MAVSDK's server silently drops a duplicate item and restarts its re-request
timer, so the transfer stalls; ArduPilot answers an item that arrives after its final
ACK with ``MAV_MISSION_ERROR``).  The per-item wait defaults to 1.5 s, not the
devguide's 0.25 s, because ArduPilot re-requests only every second; the client gives
up after ``retries + 1`` such waits without a request.  If the final ACK is lost, the
whole transfer is restarted with a new ``MISSION_COUNT`` (``attempts``).
"""

from dataclasses import dataclass, field
import math
import os
import struct
import threading
import time
from typing import Callable, Optional, Tuple

from agwo_planner.mavlink.geodesy import GeoPoint
from agwo_planner.mavlink.items import (
    Autopilot, compare_missions, Comparison, MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_INVALID, MAV_AUTOPILOT_PX4, MAV_CMD_DO_SET_MISSION_CURRENT,
    MAV_CMD_MISSION_START, MAV_MISSION_ACCEPTED, MAV_MISSION_ERROR,
    MAV_MISSION_INVALID_SEQUENCE, MAV_MISSION_NO_SPACE, MAV_MISSION_OPERATION_CANCELLED,
    MAV_MISSION_TYPE_MISSION, MAV_TYPE_GCS, Mission, mission_result_name, MissionItem)
from agwo_planner.mavlink.vehicle import RTL_ALTITUDE_PARAMS, VehicleState

# MAVLink 2 framing (mission_type, extensions) must be chosen before pymavlink loads.
os.environ['MAVLINK20'] = '1'
from pymavlink import mavutil  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != '2.0':     # imported earlier without MAVLINK20
    mavutil.set_dialect(mavutil.current_dialect)

#: Component id of a GCS / mission planner (MAV_COMP_ID_MISSIONPLANNER).
GCS_COMPONENT_ID = 190
GCS_SYSTEM_ID = 255
AUTOPILOT_COMPONENT_ID = 1
DEFAULT_TIMEOUT_S = 1.5
DEFAULT_ITEM_TIMEOUT_S = 1.5
DEFAULT_DOWNLOAD_ITEM_TIMEOUT_S = 0.25
DEFAULT_RETRIES = 5
DEFAULT_ATTEMPTS = 3
DEFAULT_HEARTBEAT_TIMEOUT_S = 10.0
#: How long NO_SPACE / ERROR answers to MISSION_COUNT are retried from the start of an
#: upload (a booting ArduPilot refuses for about 1.8 s, ros_mavlink.md 4.3), and the
#: backoff between those retries (doubling from the first to the second value).
DEFAULT_BOOT_RETRY_S = 5.0
BOOT_BACKOFF_S = 0.25
BOOT_BACKOFF_MAX_S = 1.0
#: Largest MISSION_COUNT a download accepts by default (ArduPilot boards hold a few
#: hundred items; the count field allows 65535).
DEFAULT_MAX_DOWNLOAD_ITEMS = 1000
HEARTBEAT_PERIOD_S = 1.0
#: Altitude tolerance of the read-back comparison (m): ArduPilot stores whole
#: centimetres, truncated (up to 1 cm low), and both ends round to float32 (up to half a
#: float32 step each, 0.5 mm at 8-16 km), so items.compare_missions' 0.01 m default
#: fails for about 4 in 10 000 truncated altitudes.
ALT_TOLERANCE_M = 0.012
#: Vehicle state (:func:`read_vehicle_state`): wait per request round, and rounds - 1.
DEFAULT_STATE_TIMEOUT_S = 1.0
DEFAULT_STATE_RETRIES = 2
# Longest blocking read, so that cancellation and heartbeats stay responsive.
_POLL_S = 0.05

MAV_CMD_GET_HOME_POSITION = 410
MAV_CMD_REQUEST_MESSAGE = 512
MSG_ID_GLOBAL_POSITION_INT = 33
MSG_ID_HOME_POSITION = 242
# MAV_PARAM_TYPE of integer parameters -> struct format of PX4's bytewise encoding.
_BYTEWISE_FORMATS = {1: '<B', 2: '<b', 3: '<H', 4: '<h', 5: '<I', 6: '<i'}

MAV_RESULT_NAMES = {0: 'MAV_RESULT_ACCEPTED', 1: 'MAV_RESULT_TEMPORARILY_REJECTED',
                    2: 'MAV_RESULT_DENIED', 3: 'MAV_RESULT_UNSUPPORTED',
                    4: 'MAV_RESULT_FAILED', 5: 'MAV_RESULT_IN_PROGRESS'}
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_UNSUPPORTED = 3
MAV_RESULT_IN_PROGRESS = 5
BOOT_REFUSALS = frozenset({MAV_MISSION_NO_SPACE, MAV_MISSION_ERROR})
AUTOPILOT_NAMES = {0: 'generic', MAV_AUTOPILOT_ARDUPILOTMEGA: 'ArduPilot',
                   MAV_AUTOPILOT_PX4: 'PX4'}


class MissionUploadError(RuntimeError):
    """
    A mission operation did not end with an accepted ACK.

    Attributes
    ----------
    phase : str
        ``'heartbeat'``, ``'state'``, ``'clear'``, ``'upload'``, ``'download'``,
        ``'verify'``, ``'set_current'`` or ``'start'``.
    result : int or None
        The MAV_MISSION_RESULT (or MAV_RESULT for commands) received, if any.
    result_name : str
        Its name, or ``'TIMEOUT'``, ``'CANCELLED'``, ``'MISMATCH'``, ``'WRONG_AUTOPILOT'``,
        ``'TOO_MANY_ITEMS'``, ``'BAD_ITEM'``.
    seq : int or None
        The item the failure relates to (last item sent, or the one waited for).
    deadline_s : float or None
        The phase deadline that ran out (:func:`transfer_deadline_s`), if that was
        the cause.

    """

    def __init__(self, message, *, phase, result=None, result_name='', seq=None,
                 deadline_s=None):
        super().__init__(message)
        self.phase = phase
        self.result = result
        self.result_name = result_name
        self.seq = seq
        self.deadline_s = deadline_s


class MissionTimeoutError(MissionUploadError):
    """No answer within the timeouts and retries."""


class MissionRejectedError(MissionUploadError):
    """The vehicle answered with a MISSION_ACK (or COMMAND_ACK) error code."""


class MissionCancelledError(MissionUploadError):
    """The caller's cancel event was set."""


class MissionProtocolError(MissionUploadError):
    """The vehicle sent something the protocol does not allow (a huge count, a bad item)."""


class MissionVerifyError(MissionUploadError):
    """
    The mission downloaded back differs from the one uploaded.

    Attributes
    ----------
    comparison : Comparison
        The item-by-item comparison.

    """

    def __init__(self, message, *, comparison, **kwargs):
        super().__init__(message, **kwargs)
        self.comparison = comparison


@dataclass(frozen=True)
class Target:
    """
    The autopilot found by its heartbeat.

    Attributes
    ----------
    system : int
        System id.
    component : int
        Component id.
    autopilot : int
        MAV_AUTOPILOT of its heartbeat.
    vehicle_type : int
        MAV_TYPE of its heartbeat.

    """

    system: int
    component: int
    autopilot: int = 0
    vehicle_type: int = 0

    @property
    def autopilot_name(self):
        """Return a readable name of the autopilot type."""
        return AUTOPILOT_NAMES.get(self.autopilot, f'MAV_AUTOPILOT {self.autopilot}')


@dataclass(frozen=True)
class Progress:
    """
    Progress report passed to the ``progress`` callback.

    Attributes
    ----------
    phase : str
        Current phase (see :class:`MissionUploadError`), or ``'done'``.
    done : int
        Items done in this phase.
    total : int
        Items in this phase.
    retries : int
        Retries used so far in this phase.
    message : str
        Short description.

    """

    phase: str
    done: int = 0
    total: int = 0
    retries: int = 0
    message: str = ''


@dataclass
class TransferStats:
    """
    Counters of one upload or download.

    Attributes
    ----------
    count : int
        Number of items.
    duration_s : float
        Wall time of the transfer.
    retries : int
        Messages re-sent on our own after a timeout (MISSION_COUNT, requests).
    timeouts : int
        Item timeouts waited through while the vehicle re-requested.
    restarts : int
        Whole transfers restarted after a timeout (a new MISSION_COUNT, or a new
        MISSION_REQUEST_LIST for a download).
    duplicate_requests : int
        Requests for an item already sent (answered again).
    nacks : int
        ``MAV_MISSION_INVALID_SEQUENCE`` NACKs tolerated.
    legacy_requests : int
        Legacy ``MISSION_REQUEST`` messages answered (as MISSION_ITEM_INT).
    ignored : int
        Messages ignored (wrong mission type, out-of-range seq, stale ACK).
    boot_refusals : int
        NO_SPACE / ERROR answers to MISSION_COUNT retried as a boot window.
    boot_wait_s : float
        Time from the start of the upload to the vehicle's first request, when it
        refused during its boot window (else 0).

    """

    count: int = 0
    duration_s: float = 0.0
    retries: int = 0
    timeouts: int = 0
    restarts: int = 0
    duplicate_requests: int = 0
    nacks: int = 0
    legacy_requests: int = 0
    ignored: int = 0
    boot_refusals: int = 0
    boot_wait_s: float = 0.0


@dataclass(frozen=True)
class UploadResult:
    """
    Outcome of :func:`upload_mission` (only ever returned after an accepted ACK).

    Attributes
    ----------
    target : Target
        The autopilot.
    count : int
        Items uploaded.
    ack : str
        ``'MAV_MISSION_ACCEPTED'``.
    upload : TransferStats
        Counters of the upload.
    download : TransferStats or None
        Counters of the download back, when verified.
    downloaded : tuple of MissionItem or None
        The items read back.
    comparison : Comparison or None
        The item-by-item comparison.
    current_set : int or None
        The seq made current, when requested.
    started : bool
        True when MAV_CMD_MISSION_START was accepted.
    duration_s : float
        Wall time of the whole operation.
    notes : tuple of str
        Remarks for the user (leniencies, fallbacks).

    """

    target: Target
    count: int
    ack: str
    upload: TransferStats
    download: Optional[TransferStats] = None
    downloaded: Optional[Tuple[MissionItem, ...]] = None
    comparison: Optional[Comparison] = None
    current_set: Optional[int] = None
    started: bool = False
    duration_s: float = 0.0
    notes: Tuple[str, ...] = field(default_factory=tuple)


def connect(url, *, source_system=GCS_SYSTEM_ID, source_component=GCS_COMPONENT_ID):
    """
    Open a pymavlink connection (MAVLink 2) as a ground station.

    Parameters
    ----------
    url : str
        pymavlink device string: ``udpout:HOST:PORT``, ``udpin:HOST:PORT``,
        ``tcp:HOST:PORT``, a serial device (``/dev/ttyACM0,115200``) ...
    source_system : int
        Our system id (255, a GCS).
    source_component : int
        Our component id (190, MAV_COMP_ID_MISSIONPLANNER).

    Returns
    -------
    pymavlink.mavutil.mavfile
        The connection; close it with ``.close()``.

    Raises
    ------
    ValueError
        If the url is empty or the ids are out of range.
    OSError
        If the device cannot be opened.

    """
    if not isinstance(url, str) or not url.strip():
        raise ValueError(f'url must be a pymavlink connection string, got {url!r}')
    for name, value in (('source_system', source_system),
                        ('source_component', source_component)):
        if not isinstance(value, int) or not 1 <= value <= 255:
            raise ValueError(f'{name} must be an integer in [1, 255], got {value!r}')
    return mavutil.mavlink_connection(url.strip(), source_system=source_system,
                                      source_component=source_component, autoreconnect=False)


class _Cancelled(Exception):
    pass


class _Link:
    """Receive loop with a target filter, GCS heartbeats and cancellation."""

    def __init__(self, conn, target, cancel_event):
        self.conn = conn
        self.target = target
        self.cancel_event = cancel_event
        self.sys = int(getattr(conn.mav, 'srcSystem', GCS_SYSTEM_ID))
        self.comp = int(getattr(conn.mav, 'srcComponent', GCS_COMPONENT_ID))
        self._next_heartbeat = 0.0

    def heartbeat(self, force=False):
        now = time.monotonic()
        if force or now >= self._next_heartbeat:
            self.conn.mav.heartbeat_send(type=MAV_TYPE_GCS, autopilot=MAV_AUTOPILOT_INVALID,
                                         base_mode=0, custom_mode=0, system_status=0)
            self._next_heartbeat = now + HEARTBEAT_PERIOD_S

    def cancelled(self):
        return self.cancel_event is not None and self.cancel_event.is_set()

    def recv(self, deadline, *, any_source=False):
        """Return the next message from the target addressed to us, or None at deadline."""
        while True:
            if self.cancelled():
                raise _Cancelled()
            self.heartbeat()
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            msg = self.conn.recv_match(blocking=True, timeout=min(_POLL_S, remaining))
            if msg is None or msg.get_type() == 'BAD_DATA':
                continue
            if any_source:
                return msg
            if (msg.get_srcSystem() != self.target.system
                    or msg.get_srcComponent() != self.target.component):
                continue
            if getattr(msg, 'target_system', 0) not in (0, self.sys):
                continue
            if getattr(msg, 'target_component', 0) not in (0, self.comp):
                continue
            return msg


def _progress(callback, **kwargs):
    if callback is not None:
        callback(Progress(**kwargs))


def _check_timing(timeout_s, item_timeout_s, retries, attempts=1):
    for name, value in (('timeout_s', timeout_s), ('item_timeout_s', item_timeout_s)):
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
            raise ValueError(f'{name} must be a positive number of seconds, got {value!r}')
    for name, value, lo in (('retries', retries, 0), ('attempts', attempts, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            raise ValueError(f'{name} must be an integer >= {lo}, got {value!r}')


def _check_seconds(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0 \
            or not math.isfinite(value):
        raise ValueError(f'{name} must be a finite number of seconds >= 0, got {value!r}')


def wait_heartbeat(conn, *, target_system=None, target_component=AUTOPILOT_COMPONENT_ID,
                   timeout_s=DEFAULT_HEARTBEAT_TIMEOUT_S, cancel_event=None):
    """
    Wait for an autopilot's HEARTBEAT, sending our GCS heartbeat meanwhile.

    Heartbeats of ground stations (MAV_TYPE_GCS), of components whose autopilot is
    MAV_AUTOPILOT_INVALID (cameras, gimbals, companions), and of other system or
    component ids than requested are ignored.

    Parameters
    ----------
    conn : pymavlink connection
        The link.
    target_system : int, optional
        Required system id; default the first autopilot heard.
    target_component : int or None
        Required component id (1, the autopilot); None accepts any.
    timeout_s : float
        How long to wait.
    cancel_event : threading.Event, optional
        Set it to give up at once.

    Returns
    -------
    Target
        The autopilot.

    Raises
    ------
    MissionTimeoutError
        If no autopilot heartbeat arrives in time.
    MissionCancelledError
        If ``cancel_event`` is set.

    """
    link = _Link(conn, Target(0, 0), cancel_event)
    deadline = time.monotonic() + float(timeout_s)
    seen = set()
    link.heartbeat(force=True)
    try:
        while True:
            msg = link.recv(deadline, any_source=True)
            if msg is None:
                others = ', '.join(f'{s}/{c}' for s, c in sorted(seen)) or 'none'
                raise MissionTimeoutError(
                    f'no autopilot heartbeat within {timeout_s:g} s (sysid '
                    f'{target_system or "any"}, compid {target_component}); other '
                    f'heartbeats seen: {others}', phase='heartbeat', result_name='TIMEOUT')
            if msg.get_type() != 'HEARTBEAT':
                continue
            src = (msg.get_srcSystem(), msg.get_srcComponent())
            if src == (link.sys, link.comp):
                continue
            seen.add(src)
            if msg.type == MAV_TYPE_GCS or msg.autopilot == MAV_AUTOPILOT_INVALID:
                continue
            if target_system is not None and src[0] != target_system:
                continue
            if target_component is not None and src[1] != target_component:
                continue
            return Target(src[0], src[1], int(msg.autopilot), int(msg.type))
    except _Cancelled:
        raise MissionCancelledError('cancelled while waiting for the heartbeat',
                                    phase='heartbeat', result_name='CANCELLED') from None


def _flavour(autopilot, target):
    """Return the Autopilot flavour named by ``autopilot`` or, if None, by the heartbeat."""
    if autopilot is None:
        return {MAV_AUTOPILOT_ARDUPILOTMEGA: Autopilot.ARDUPILOT,
                MAV_AUTOPILOT_PX4: Autopilot.PX4}.get(target.autopilot)
    if isinstance(autopilot, Autopilot):
        return autopilot
    try:
        return Autopilot(str(autopilot).lower())
    except ValueError:
        raise ValueError(f"autopilot must be 'ardupilot', 'px4' or None, got {autopilot!r}") \
            from None


def _param_value(msg, flavour):
    """
    Return a PARAM_VALUE's number, decoding integer parameters sent bytewise.

    ArduPilot casts an integer parameter to the float; PX4 (and MAVSDK's parameter
    server) copy its bytes into the float instead.  A cast is always a whole number,
    while the bytes of an integer below 2**23 read as a tiny non-whole float, so a
    non-whole value of an integer type is decoded bytewise whatever the flavour.
    """
    value = float(msg.param_value)
    fmt = _BYTEWISE_FORMATS.get(int(msg.param_type))
    if fmt is not None and (flavour is Autopilot.PX4 or not value.is_integer()):
        raw = struct.pack('<f', value)
        value = float(struct.unpack(fmt, raw[:struct.calcsize(fmt)])[0])
    return value


def _geo(lat_e7, lon_e7, alt_mm):
    """Return a GeoPoint of MAVLink degE7 / mm fields, or None for 0, 0 (no position)."""
    if int(lat_e7) == 0 and int(lon_e7) == 0:
        return None
    return GeoPoint(int(lat_e7) * 1e-7, int(lon_e7) * 1e-7, int(alt_mm) / 1000.0)


def read_vehicle_state(conn, *, target, autopilot=None, timeout_s=DEFAULT_STATE_TIMEOUT_S,
                       retries=DEFAULT_STATE_RETRIES, cancel_event=None, progress=None):
    """
    Read the vehicle's home, position and return altitude before an upload.

    Three requests go out together and the unanswered ones are re-sent every
    ``timeout_s``, ``retries + 1`` rounds at most, so the call ends within
    ``(retries + 1) * timeout_s`` seconds whatever the vehicle does:

    * ``HOME_POSITION`` (242) with ``MAV_CMD_REQUEST_MESSAGE``; a stack that answers the
      command UNSUPPORTED is asked with the old ``MAV_CMD_GET_HOME_POSITION``, and a
      HOME_POSITION the vehicle streams on its own is taken too.  Latitude = longitude
      = 0 (ArduPilot before its first position fix) means no home;
    * ``GLOBAL_POSITION_INT`` (33) the same way (0, 0 means no fix);
    * the return altitude with ``PARAM_REQUEST_READ``: ArduPilot ``RTL_ALT`` in
      centimetres (0 means "return at the current altitude", reported as 0 m), PX4
      ``RTL_RETURN_ALT`` in metres (integer parameters decoded from PX4's bytewise
      encoding).

    Altitudes are AMSL metres (the messages' millimetres / 1000).  What the vehicle
    does not answer stays None (with a note); deciding to refuse is the caller's.

    Parameters
    ----------
    conn : pymavlink connection
        The link.
    target : Target
        The autopilot (see :func:`wait_heartbeat`).
    autopilot : Autopilot or str, optional
        Flavour deciding the parameter; default from the heartbeat (a generic
        autopilot gets no parameter read).
    timeout_s : float
        Wait per round of requests.
    retries : int
        Rounds after the first.
    cancel_event : threading.Event, optional
        Set it to give up at once.
    progress : callable, optional
        Called with a :class:`Progress` (phase ``'state'``) per round and at the end.

    Returns
    -------
    VehicleState
        Home, position, return altitude and notes.

    Raises
    ------
    MissionCancelledError
        If ``cancel_event`` is set.
    ValueError
        If an argument is invalid.

    """
    _check_timing(timeout_s, timeout_s, retries)
    flavour = _flavour(autopilot, target)
    param_name, param_unit = RTL_ALTITUDE_PARAMS.get(flavour.value, ('', 1.0)) \
        if flavour is not None else ('', 1.0)
    link = _Link(conn, target, cancel_event)
    mav = conn.mav
    tgt = {'target_system': target.system, 'target_component': target.component}
    got = {'home': False, 'position': False, 'param': not param_name}
    home = position = rtl_alt_m = None
    notes = []
    home_command = MAV_CMD_REQUEST_MESSAGE

    def request(what):
        if what == 'home' and home_command == MAV_CMD_GET_HOME_POSITION:
            mav.command_long_send(command=MAV_CMD_GET_HOME_POSITION, confirmation=0, param1=0,
                                  param2=0, param3=0, param4=0, param5=0, param6=0, param7=0,
                                  **tgt)
        elif what in ('home', 'position'):
            message = MSG_ID_HOME_POSITION if what == 'home' else MSG_ID_GLOBAL_POSITION_INT
            mav.command_long_send(command=MAV_CMD_REQUEST_MESSAGE, confirmation=0,
                                  param1=message, param2=0, param3=0, param4=0, param5=0,
                                  param6=0, param7=0, **tgt)
        else:
            mav.param_request_read_send(param_id=param_name.encode(), param_index=-1, **tgt)

    end = time.monotonic() + (retries + 1) * timeout_s
    try:
        for rounds in range(retries + 1):
            missing = [what for what, ok in got.items() if not ok]
            if not missing:
                break
            _progress(progress, phase='state', done=3 - len(missing), total=3, retries=rounds,
                      message='requesting ' + ', '.join(missing))
            for what in missing:
                request(what)
            deadline = min(time.monotonic() + timeout_s, end)
            while not all(got.values()):
                msg = link.recv(deadline)
                if msg is None:
                    break
                kind = msg.get_type()
                if kind == 'HOME_POSITION' and not got['home']:
                    got['home'] = True
                    home = _geo(msg.latitude, msg.longitude, msg.altitude)
                    if home is None:
                        notes.append('the vehicle reports no home yet (HOME_POSITION 0, 0)')
                elif kind == 'GLOBAL_POSITION_INT' and not got['position']:
                    got['position'] = True
                    position = _geo(msg.lat, msg.lon, msg.alt)
                    if position is None:
                        notes.append('the vehicle has no position fix '
                                     '(GLOBAL_POSITION_INT 0, 0)')
                elif kind == 'PARAM_VALUE' and not got['param'] \
                        and str(msg.param_id).rstrip('\x00') == param_name:
                    got['param'] = True
                    value = _param_value(msg, flavour) * param_unit
                    if math.isfinite(value) and value >= 0:
                        rtl_alt_m = value
                    else:
                        notes.append(f'{param_name} is {value:g} m, not a return altitude')
                elif kind == 'COMMAND_ACK' and int(msg.command) == MAV_CMD_REQUEST_MESSAGE \
                        and int(msg.result) == MAV_RESULT_UNSUPPORTED \
                        and home_command == MAV_CMD_REQUEST_MESSAGE and not got['home']:
                    home_command = MAV_CMD_GET_HOME_POSITION
                    notes.append('MAV_CMD_REQUEST_MESSAGE unsupported: asked with '
                                 'MAV_CMD_GET_HOME_POSITION')
                    request('home')
    except _Cancelled:
        raise MissionCancelledError('cancelled while reading the vehicle state', phase='state',
                                    result_name='CANCELLED') from None
    plural = 's' if retries else ''
    waited = f'{retries + 1} request{plural}, {timeout_s:g} s apart'
    if not got['home']:
        notes.append(f'no HOME_POSITION after {waited}')
    if not got['position']:
        notes.append(f'no GLOBAL_POSITION_INT after {waited}')
    if not got['param']:
        notes.append(f'no PARAM_VALUE {param_name} after {waited}')
    elif not param_name:
        notes.append(f'return altitude not read: autopilot {target.autopilot_name} has no '
                     'known parameter for it')
    if rtl_alt_m == 0 and flavour is Autopilot.ARDUPILOT:
        notes.append('RTL_ALT is 0: ArduPilot returns at its current altitude')
    state = VehicleState(home=home, position=position, rtl_alt_m=rtl_alt_m,
                         rtl_param=param_name if rtl_alt_m is not None else '',
                         notes=tuple(notes))
    _progress(progress, phase='state', done=sum(got.values()), total=3,
              message='home ' + ('unknown' if home is None else 'read'))
    return state


def _send_item(link, item):
    p1, p2, p3, p4 = item.params
    link.conn.mav.mission_item_int_send(
        target_system=link.target.system, target_component=link.target.component,
        seq=item.seq, frame=item.frame, command=item.command, current=item.current,
        autocontinue=item.autocontinue, param1=p1, param2=p2, param3=p3, param4=p4,
        x=item.lat_e7, y=item.lon_e7, z=item.alt_m, mission_type=item.mission_type)


def _cancel_on_vehicle(link, mission_type):
    try:
        link.conn.mav.mission_ack_send(target_system=link.target.system,
                                       target_component=link.target.component,
                                       type=MAV_MISSION_OPERATION_CANCELLED,
                                       mission_type=mission_type)
    except OSError:
        pass


def _describe(item):
    return f'command {item.command}, frame {item.frame}'


def transfer_deadline_s(count, *, timeout_s, item_timeout_s, retries):
    """
    Return the deadline of one attempt of an upload or a download of ``count`` items.

    ``(retries + 1) * (timeout_s + item_timeout_s) + count * item_timeout_s``: the
    opening message (MISSION_COUNT or MISSION_REQUEST_LIST) with all its retries, the
    closing wait (the final ACK, the last item) with all its retries, and one item
    timeout per item, which a cooperating vehicle uses only for a lost message (a
    delivered item is answered within a round trip).  An attempt still running then
    is not making progress, whatever the peer keeps sending, and the phase fails at
    once, without a restart; a phase of ``attempts`` restarts after timeouts therefore
    ends within ``attempts`` times this.  An upload that met the vehicle's boot window
    gets ``boot_retry_s`` on top (see :func:`send_mission`).

    Parameters
    ----------
    count : int
        Items in the transfer.
    timeout_s : float
        Wait for the answer to the opening message.
    item_timeout_s : float
        Wait per item.
    retries : int
        Re-sends per message.

    Returns
    -------
    float
        Seconds.

    """
    return (retries + 1) * (timeout_s + item_timeout_s) + count * item_timeout_s


class _Budget:
    """The deadline of one attempt; raises MissionTimeoutError once it is spent."""

    def __init__(self, phase, count, *, timeout_s, item_timeout_s, retries, attempts):
        self.phase = phase
        self.timing = {'timeout_s': timeout_s, 'item_timeout_s': item_timeout_s,
                       'retries': retries}
        self.attempts = attempts
        self.attempt = 0
        self.t0 = self.start = time.monotonic()
        self.extra_s = 0.0
        self.set_count(count)

    def restart(self):
        """Start the next attempt's clock."""
        self.attempt += 1
        self.start = time.monotonic()
        self.extra_s = 0.0

    def set_count(self, count):
        self.count = count
        self.limit_s = transfer_deadline_s(count, **self.timing)

    @property
    def end(self):
        return self.start + self.limit_s + self.extra_s

    def clip(self, deadline):
        """Return the earlier of ``deadline`` and the attempt's end."""
        return min(deadline, self.end)

    def check(self, seq=None):
        """Raise MissionTimeoutError once the attempt's deadline has passed."""
        if time.monotonic() < self.end:
            return
        t = self.timing
        boot = f', plus {self.extra_s:g} s boot window' if self.extra_s else ''
        raise MissionTimeoutError(
            f'{self.phase} did not complete within {self.limit_s + self.extra_s:g} s '
            f'({self.count} items, timeout {t["timeout_s"]:g} s, item timeout '
            f'{t["item_timeout_s"]:g} s, {t["retries"]} retries{boot}; attempt '
            f'{self.attempt} of {self.attempts})', phase=self.phase, result_name='TIMEOUT',
            seq=seq, deadline_s=self.limit_s + self.extra_s)


def send_mission(conn, items, *, target, mission_type=MAV_MISSION_TYPE_MISSION,
                 timeout_s=DEFAULT_TIMEOUT_S, item_timeout_s=DEFAULT_ITEM_TIMEOUT_S,
                 retries=DEFAULT_RETRIES, attempts=DEFAULT_ATTEMPTS,
                 boot_retry_s=DEFAULT_BOOT_RETRY_S, progress=None, cancel_event=None):
    """
    Upload items with MISSION_COUNT / MISSION_REQUEST(_INT) / MISSION_ITEM_INT / MISSION_ACK.

    Boot window: an autopilot that has just started answers MISSION_COUNT with
    ``MAV_MISSION_NO_SPACE`` (ArduPilot SITL: for about 0.9 s after its first
    heartbeat, then no answer until about 1.8 s) while its mission store is not ready.
    A NO_SPACE or ERROR in answer to MISSION_COUNT within ``boot_retry_s`` of the start
    of the upload is therefore retried with backoff (0.25 s doubling to 1 s), and
    unanswered MISSION_COUNTs in between do not use up ``retries``; after
    ``boot_retry_s`` the refusal is final.  Any other refusal (DENIED ...) is final at
    once.

    Deadline: each attempt ends within :func:`transfer_deadline_s` (plus
    ``boot_retry_s`` when the vehicle refused during its boot window), with a
    :class:`MissionTimeoutError` saying so and no restart, however the vehicle behaves
    (re-requesting one item for ever, say).

    Parameters
    ----------
    conn : pymavlink connection
        The link.
    items : sequence of MissionItem
        The items, ``items[i].seq == i``.
    target : Target
        The autopilot.
    mission_type : int
        MAV_MISSION_TYPE (0, the mission).
    timeout_s : float
        Wait for the first request after MISSION_COUNT before re-sending it.
    item_timeout_s : float
        Wait for the next request (or the ACK) after an item.
    retries : int
        Re-sends per message before giving up on an attempt.
    attempts : int
        Whole transfers (a new MISSION_COUNT) tried when one times out.
    boot_retry_s : float
        How long NO_SPACE / ERROR answers to MISSION_COUNT are retried (0: never).
    progress : callable, optional
        Called with a :class:`Progress` after every item and every boot retry.
    cancel_event : threading.Event, optional
        Set it to cancel (the vehicle gets MAV_MISSION_OPERATION_CANCELLED).

    Returns
    -------
    TransferStats
        Counters of the accepted upload (``boot_refusals``, ``boot_wait_s``).

    Raises
    ------
    MissionRejectedError
        On an ACK other than ACCEPTED or INVALID_SEQUENCE (or a boot refusal that
        outlasted ``boot_retry_s``).
    MissionTimeoutError
        When every attempt timed out, or the deadline passed.
    MissionCancelledError
        If ``cancel_event`` was set.

    """
    _check_timing(timeout_s, item_timeout_s, retries, attempts)
    _check_seconds('boot_retry_s', boot_retry_s)
    items = list(items)
    for i, it in enumerate(items):
        if not isinstance(it, MissionItem):
            raise ValueError(f'items[{i}] must be a MissionItem, got {type(it).__name__}')
        if it.seq != i or it.mission_type != mission_type:
            raise ValueError(f'items[{i}] must have seq {i} and mission_type {mission_type}, '
                             f'got seq {it.seq} and mission_type {it.mission_type}')
    count = len(items)
    link = _Link(conn, target, cancel_event)
    stats = TransferStats(count=count)
    budget = _Budget('upload', count, timeout_s=timeout_s, item_timeout_s=item_timeout_s,
                     retries=retries, attempts=attempts)
    boot = {'t0': budget.t0, 'limit_s': float(boot_retry_s), 'last': None}
    sent_ever = set()
    try:
        for attempt in range(1, attempts + 1):
            budget.restart()
            result = _upload_attempt(link, items, stats, mission_type, timeout_s,
                                     item_timeout_s, retries, progress, sent_ever, budget,
                                     boot)
            if result is None:
                stats.duration_s = time.monotonic() - budget.t0
                return stats
            if attempt < attempts:
                stats.restarts += 1
                _progress(progress, phase='upload', done=0, total=count, retries=stats.retries,
                          message=f'{result.args[0]}; restarting the upload')
                continue
            raise result
    except _Cancelled:
        _cancel_on_vehicle(link, mission_type)
        raise MissionCancelledError('upload cancelled; the vehicle was sent '
                                    'MAV_MISSION_OPERATION_CANCELLED', phase='upload',
                                    result_name='CANCELLED') from None
    except MissionTimeoutError as exc:
        if exc.deadline_s is not None:              # the phase deadline: stop the vehicle
            _cancel_on_vehicle(link, mission_type)
        raise
    raise AssertionError('unreachable')


def _boot_refusal(code, count, stats, boot, budget, progress):
    """
    Handle a NO_SPACE / ERROR answer to MISSION_COUNT; return the backoff or None if final.

    Within ``boot['limit_s']`` of the upload's start the vehicle may still be booting:
    the caller waits the returned backoff and sends MISSION_COUNT again.
    """
    now = time.monotonic()
    waited = now - boot['t0']
    if code not in BOOT_REFUSALS or waited >= boot['limit_s']:
        return None
    stats.boot_refusals += 1
    boot['last'] = now
    budget.extra_s = boot['limit_s']
    backoff = min(BOOT_BACKOFF_S * 2 ** (stats.boot_refusals - 1), BOOT_BACKOFF_MAX_S,
                  max(boot['limit_s'] - waited, _POLL_S))
    _progress(progress, phase='upload', done=0, total=count, retries=stats.retries,
              message=f'vehicle not ready ({mission_result_name(code)} {waited:.2f} s into '
                      f'the upload); MISSION_COUNT again in {backoff:.2f} s')
    return backoff


def _upload_attempt(link, items, stats, mission_type, timeout_s, item_timeout_s, retries,
                    progress, sent_ever, budget, boot):
    """
    Run one transfer; return None when accepted, a MissionTimeoutError when timed out.

    ``sent_ever`` collects the seqs sent in any attempt: after a restart the vehicle
    may still be finishing the previous transfer (MAVSDK ignores a second
    MISSION_COUNT while busy), and its ACCEPTED is valid once every item of this same
    mission has reached it.  An ACCEPTED before every seq was sent cannot be for this
    mission (a late ACK of a clear, say) and is ignored.
    """
    count = len(items)
    mav = link.conn.mav
    sent = set()
    last = None                     # seq of the item sent last
    waits = 0                       # consecutive timeouts since the last sign of progress
    backoff_end = None              # boot window: when to send MISSION_COUNT again

    def send_count():
        mav.mission_count_send(target_system=link.target.system,
                               target_component=link.target.component, count=count,
                               mission_type=mission_type)

    def booting():
        return boot['last'] is not None and last is None \
            and time.monotonic() - boot['t0'] < boot['limit_s']

    send_count()
    deadline = time.monotonic() + timeout_s
    while True:
        budget.check(seq=0 if last is None else min(last + 1, count - 1))
        msg = link.recv(budget.clip(deadline if backoff_end is None else backoff_end))
        if msg is None:
            budget.check(seq=0 if last is None else min(last + 1, count - 1))
            if backoff_end is not None and time.monotonic() >= backoff_end:
                backoff_end = None          # a boot retry, not a timeout
                stats.retries += 1
                send_count()
                deadline = time.monotonic() + timeout_s
                continue
            if not booting():
                waits += 1
            if waits > retries:
                if last is None:
                    return MissionTimeoutError(
                        f'no MISSION_REQUEST for seq 0 after {retries + 1} MISSION_COUNT '
                        f'({count} items), {timeout_s:g} s apart', phase='upload',
                        result_name='TIMEOUT', seq=0)
                if len(sent_ever) == count:
                    return MissionTimeoutError(
                        f'no MISSION_ACK within {(retries + 1) * item_timeout_s:g} s after '
                        f'the last item (seq {count - 1})', phase='upload',
                        result_name='TIMEOUT', seq=count - 1)
                return MissionTimeoutError(
                    f'vehicle stopped requesting items: nothing after item seq {last} for '
                    f'{(retries + 1) * item_timeout_s:g} s ({len(sent_ever)}/{count} items sent)',
                    phase='upload', result_name='TIMEOUT', seq=last + 1)
            if last is None:
                stats.retries += 1
                send_count()
                deadline = time.monotonic() + timeout_s
            else:
                # The vehicle drives the transfer and re-requests what it misses; items
                # are never re-sent on our own (see the module doc).
                stats.timeouts += 1
                deadline = time.monotonic() + item_timeout_s
            continue
        kind = msg.get_type()
        if kind in ('MISSION_REQUEST_INT', 'MISSION_REQUEST'):
            seq = int(msg.seq)
            if getattr(msg, 'mission_type', 0) != mission_type or not 0 <= seq < count:
                stats.ignored += 1
                continue
            if last is None and boot['last'] is not None and not stats.boot_wait_s:
                stats.boot_wait_s = time.monotonic() - boot['t0']
            backoff_end = None
            if kind == 'MISSION_REQUEST':
                stats.legacy_requests += 1
            if seq in sent:
                stats.duplicate_requests += 1
            _send_item(link, items[seq])
            sent.add(seq)
            sent_ever.add(seq)
            last = seq
            waits = 0
            deadline = time.monotonic() + item_timeout_s
            _progress(progress, phase='upload', done=len(sent), total=count,
                      retries=stats.retries, message=f'item {seq}')
        elif kind == 'MISSION_ACK':
            if getattr(msg, 'mission_type', 0) != mission_type:
                stats.ignored += 1
                continue
            code = int(msg.type)
            if code == MAV_MISSION_ACCEPTED:
                if len(sent_ever) == count:
                    return None
                stats.ignored += 1          # stale (e.g. a late ACK of a clear)
                continue
            if code == MAV_MISSION_INVALID_SEQUENCE:
                stats.nacks += 1
                continue
            name = mission_result_name(code)
            if last is None:
                if backoff_end is not None:
                    stats.ignored += 1      # a second answer to the same MISSION_COUNT
                    continue
                backoff = _boot_refusal(code, count, stats, boot, budget, progress)
                if backoff is not None:
                    backoff_end = time.monotonic() + backoff
                    continue
                where = f'in answer to MISSION_COUNT ({count} items)'
                if stats.boot_refusals:
                    where += (f'; it kept refusing for {time.monotonic() - boot["t0"]:.1f} s '
                              f'({stats.boot_refusals + 1} answers; boot_retry_s '
                              f'{boot["limit_s"]:g})')
            else:
                where = f'after item seq {last} ({_describe(items[last])})'
            raise MissionRejectedError(f'vehicle rejected the mission with {name} {where}',
                                       phase='upload', result=code, result_name=name,
                                       seq=last)
        else:
            continue


def download_mission(conn, *, target, mission_type=MAV_MISSION_TYPE_MISSION,
                     timeout_s=DEFAULT_TIMEOUT_S, item_timeout_s=DEFAULT_DOWNLOAD_ITEM_TIMEOUT_S,
                     retries=DEFAULT_RETRIES, attempts=DEFAULT_ATTEMPTS,
                     max_count=DEFAULT_MAX_DOWNLOAD_ITEMS, progress=None, cancel_event=None):
    """
    Download the vehicle's mission (MISSION_REQUEST_LIST / COUNT / REQUEST_INT / ITEM_INT).

    Here the client drives: each request is re-sent after ``item_timeout_s`` (the
    devguide's 250 ms for items).  A vehicle may abandon its side when requests come
    slower than its own timeout (MAVSDK's server gives up after its 0.5 s timeout and
    retries), so when an item stays unanswered the download restarts from
    MISSION_REQUEST_LIST, up to ``attempts`` times.  Each attempt ends within
    :func:`transfer_deadline_s` of the count the vehicle reported; a count above
    ``max_count`` and an item that is not a valid MissionItem end it at once
    (:class:`MissionProtocolError`).  Every error names the phase and the seq.

    Parameters
    ----------
    conn : pymavlink connection
        The link.
    target : Target
        The autopilot.
    mission_type : int
        MAV_MISSION_TYPE.
    timeout_s : float
        Wait for MISSION_COUNT before re-sending MISSION_REQUEST_LIST.
    item_timeout_s : float
        Wait for each MISSION_ITEM_INT before re-requesting it.
    retries : int
        Re-sends per message.
    attempts : int
        Whole downloads tried.
    max_count : int
        Largest MISSION_COUNT accepted (default :data:`DEFAULT_MAX_DOWNLOAD_ITEMS`).
    progress : callable, optional
        Called with a :class:`Progress` after every item.
    cancel_event : threading.Event, optional
        Set it to cancel.

    Returns
    -------
    tuple
        ``(items, stats)``: a list of :class:`MissionItem` and the :class:`TransferStats`.

    Raises
    ------
    MissionRejectedError
        If the vehicle answers with an error ACK.
    MissionTimeoutError
        If it stops answering, or the deadline passed.
    MissionProtocolError
        If the count is above ``max_count`` or an item is invalid.
    MissionCancelledError
        If ``cancel_event`` is set.

    """
    _check_timing(timeout_s, item_timeout_s, retries, attempts)
    if isinstance(max_count, bool) or not isinstance(max_count, int) or max_count < 0:
        raise ValueError(f'max_count must be an integer >= 0, got {max_count!r}')
    link = _Link(conn, target, cancel_event)
    stats = TransferStats()
    budget = _Budget('download', 0, timeout_s=timeout_s, item_timeout_s=item_timeout_s,
                     retries=retries, attempts=attempts)
    try:
        for attempt in range(1, attempts + 1):
            budget.restart()
            outcome = _download_attempt(link, stats, mission_type, timeout_s, item_timeout_s,
                                        retries, progress, budget, max_count)
            if not isinstance(outcome, MissionTimeoutError):
                break
            if attempt == attempts:
                raise outcome
            stats.restarts += 1
        conn.mav.mission_ack_send(target_system=target.system,
                                  target_component=target.component,
                                  type=MAV_MISSION_ACCEPTED, mission_type=mission_type)
    except _Cancelled:
        _cancel_on_vehicle(link, mission_type)
        raise MissionCancelledError('download cancelled', phase='download',
                                    result_name='CANCELLED') from None
    except (MissionProtocolError, MissionTimeoutError):
        _cancel_on_vehicle(link, mission_type)
        raise
    stats.duration_s = time.monotonic() - budget.t0
    return outcome, stats


def _fail_on_ack(msg, seq, mission_type):
    if msg.get_type() == 'MISSION_ACK' and getattr(msg, 'mission_type', 0) == mission_type \
            and int(msg.type) not in (MAV_MISSION_ACCEPTED, MAV_MISSION_INVALID_SEQUENCE):
        name = mission_result_name(msg.type)
        at = 'in answer to MISSION_REQUEST_LIST' if seq is None else f'for item seq {seq}'
        raise MissionRejectedError(f'vehicle refused the download with {name} {at}',
                                   phase='download', result=int(msg.type), result_name=name,
                                   seq=seq)


def _downloaded_item(msg, seq):
    """Return the MissionItem of a MISSION_ITEM_INT, or raise MissionProtocolError."""
    try:
        return MissionItem.from_fields(
            msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.param1,
            msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z,
            getattr(msg, 'mission_type', 0))
    except ValueError as exc:
        raise MissionProtocolError(f'download: the vehicle sent an invalid item seq {seq}: '
                                   f'{exc}', phase='download', result_name='BAD_ITEM',
                                   seq=seq) from None


def _download_attempt(link, stats, mission_type, timeout_s, item_timeout_s, retries,
                      progress, budget, max_count):
    """Run one download; return the items, or a MissionTimeoutError."""
    mav = link.conn.mav
    tgt = {'target_system': link.target.system, 'target_component': link.target.component}
    count = None
    refusal = None
    for attempt in range(retries + 1):
        if attempt:
            stats.retries += 1
        mav.mission_request_list_send(mission_type=mission_type, **tgt)
        deadline = time.monotonic() + timeout_s
        while count is None:
            budget.check()
            msg = link.recv(budget.clip(deadline))
            if msg is None:
                if time.monotonic() < deadline:
                    continue
                break
            try:
                _fail_on_ack(msg, None, mission_type)
            except MissionRejectedError as exc:
                # A NACK right after an upload may answer a late duplicate item of the
                # upload (ArduPilot answers items it no longer expects with ERROR), so ask
                # again; a vehicle that really refuses keeps refusing every request.
                refusal = exc
                break
            if msg.get_type() == 'MISSION_COUNT' \
                    and getattr(msg, 'mission_type', 0) == mission_type:
                count = int(msg.count)
                refusal = None
        if count is not None:
            break
    if count is None and refusal is not None:
        raise refusal
    if count is None:
        return MissionTimeoutError(f'download: no MISSION_COUNT after {retries + 1} '
                                   f'MISSION_REQUEST_LIST, {timeout_s:g} s apart',
                                   phase='download', result_name='TIMEOUT')
    if count > max_count:
        raise MissionProtocolError(f'download: the vehicle reports {count} items, more than '
                                   f'the {max_count} accepted', phase='download',
                                   result_name='TOO_MANY_ITEMS')
    stats.count = count
    if count > budget.count:
        budget.set_count(count)
    items = []
    for seq in range(count):
        item = None
        for attempt in range(retries + 1):
            if attempt:
                stats.retries += 1
            mav.mission_request_int_send(seq=seq, mission_type=mission_type, **tgt)
            deadline = time.monotonic() + item_timeout_s
            while item is None:
                budget.check(seq=seq)
                msg = link.recv(budget.clip(deadline))
                if msg is None:
                    if time.monotonic() < deadline:
                        continue
                    break
                _fail_on_ack(msg, seq, mission_type)
                kind = msg.get_type()
                if kind == 'MISSION_ITEM_INT' and int(msg.seq) == seq \
                        and getattr(msg, 'mission_type', 0) == mission_type:
                    item = _downloaded_item(msg, seq)
                elif kind in ('MISSION_ITEM_INT', 'MISSION_ITEM'):
                    stats.ignored += 1          # out of sequence, or the float legacy item
            if item is not None:
                break
        if item is None:
            return MissionTimeoutError(f'download: no MISSION_ITEM_INT for seq {seq} after '
                                       f'{retries + 1} requests ({seq}/{count} received)',
                                       phase='download', result_name='TIMEOUT', seq=seq)
        items.append(item)
        _progress(progress, phase='download', done=seq + 1, total=count,
                  retries=stats.retries, message=f'item {seq}')
    return items


def clear_mission(conn, *, target, mission_type=MAV_MISSION_TYPE_MISSION,
                  timeout_s=DEFAULT_TIMEOUT_S, retries=DEFAULT_RETRIES, cancel_event=None):
    """
    Clear the vehicle's mission with MISSION_CLEAR_ALL and require an accepted ACK.

    Parameters
    ----------
    conn : pymavlink connection
        The link.
    target : Target
        The autopilot.
    mission_type : int
        MAV_MISSION_TYPE.
    timeout_s : float
        Wait for the ACK before re-sending.
    retries : int
        Re-sends.
    cancel_event : threading.Event, optional
        Set it to cancel.

    Returns
    -------
    int
        Retries used.

    Raises
    ------
    MissionRejectedError
        On an error ACK.
    MissionTimeoutError
        Without an ACK.
    MissionCancelledError
        If ``cancel_event`` is set.

    """
    _check_timing(timeout_s, timeout_s, retries)
    link = _Link(conn, target, cancel_event)
    try:
        for attempt in range(retries + 1):
            conn.mav.mission_clear_all_send(target_system=target.system,
                                            target_component=target.component,
                                            mission_type=mission_type)
            deadline = time.monotonic() + timeout_s
            while True:
                msg = link.recv(deadline)
                if msg is None:
                    break
                if msg.get_type() != 'MISSION_ACK' \
                        or getattr(msg, 'mission_type', 0) != mission_type:
                    continue
                if int(msg.type) == MAV_MISSION_ACCEPTED:
                    return attempt
                name = mission_result_name(msg.type)
                raise MissionRejectedError(f'vehicle refused MISSION_CLEAR_ALL with {name}',
                                           phase='clear', result=int(msg.type),
                                           result_name=name)
    except _Cancelled:
        raise MissionCancelledError('clear cancelled', phase='clear',
                                    result_name='CANCELLED') from None
    raise MissionTimeoutError(f'no MISSION_ACK for MISSION_CLEAR_ALL after {retries + 1} '
                              'tries', phase='clear', result_name='TIMEOUT')


def _command(link, command, params, *, timeout_s, retries, confirm_msg=None):
    """
    Send COMMAND_LONG until a COMMAND_ACK (or ``confirm_msg(msg)``) answers; return ACK.

    Ends within ``(retries + 1) * timeout_s``: an ``IN_PROGRESS`` ACK postpones the
    next re-send but not that end.
    """
    end = time.monotonic() + (retries + 1) * timeout_s
    for confirmation in range(retries + 1):
        if time.monotonic() >= end:
            break
        link.conn.mav.command_long_send(
            target_system=link.target.system, target_component=link.target.component,
            command=command, confirmation=min(confirmation, 255), param1=params[0],
            param2=params[1], param3=params[2], param4=params[3], param5=params[4],
            param6=params[5], param7=params[6])
        deadline = min(time.monotonic() + timeout_s, end)
        while True:
            msg = link.recv(deadline)
            if msg is None:
                break
            if confirm_msg is not None and confirm_msg(msg):
                return MAV_RESULT_ACCEPTED
            if msg.get_type() == 'COMMAND_ACK' and int(msg.command) == command:
                if int(msg.result) == MAV_RESULT_IN_PROGRESS:
                    deadline = min(time.monotonic() + timeout_s, end)
                    continue
                return int(msg.result)
    return None


def set_current(conn, seq, *, target, timeout_s=DEFAULT_TIMEOUT_S, retries=DEFAULT_RETRIES,
                cancel_event=None):
    """
    Make ``seq`` the current mission item (MAV_CMD_DO_SET_MISSION_CURRENT).

    Falls back to the legacy MISSION_SET_CURRENT message when the command is
    unsupported or unanswered; success is a COMMAND_ACK ACCEPTED or a MISSION_CURRENT
    with ``seq``.

    Parameters
    ----------
    conn : pymavlink connection
        The link.
    seq : int
        Item to make current.
    target : Target
        The autopilot.
    timeout_s : float
        Wait per try.
    retries : int
        Re-sends.
    cancel_event : threading.Event, optional
        Set it to cancel.

    Returns
    -------
    str
        How it was confirmed.

    Raises
    ------
    MissionRejectedError
        If the command is refused.
    MissionTimeoutError
        If neither way is confirmed.
    MissionCancelledError
        If ``cancel_event`` is set.

    """
    link = _Link(conn, target, cancel_event)

    def is_current(msg):
        return msg.get_type() == 'MISSION_CURRENT' and int(msg.seq) == int(seq)

    try:
        result = _command(link, MAV_CMD_DO_SET_MISSION_CURRENT,
                          (float(seq), 0, 0, 0, 0, 0, 0), timeout_s=timeout_s,
                          retries=min(retries, 1), confirm_msg=is_current)
        if result == MAV_RESULT_ACCEPTED:
            return 'MAV_CMD_DO_SET_MISSION_CURRENT accepted'
        if result not in (None, MAV_RESULT_UNSUPPORTED):
            name = MAV_RESULT_NAMES.get(result, f'MAV_RESULT {result}')
            raise MissionRejectedError(f'vehicle refused MAV_CMD_DO_SET_MISSION_CURRENT '
                                       f'({seq}) with {name}', phase='set_current',
                                       result=result, result_name=name, seq=int(seq))
        for _ in range(retries + 1):
            conn.mav.mission_set_current_send(target_system=target.system,
                                              target_component=target.component,
                                              seq=int(seq))
            deadline = time.monotonic() + timeout_s
            while True:
                msg = link.recv(deadline)
                if msg is None:
                    break
                if is_current(msg):
                    return 'MISSION_SET_CURRENT confirmed by MISSION_CURRENT'
    except _Cancelled:
        raise MissionCancelledError('set current cancelled', phase='set_current',
                                    result_name='CANCELLED') from None
    raise MissionTimeoutError(f'current item {seq} not confirmed (no COMMAND_ACK, no '
                              'MISSION_CURRENT)', phase='set_current', result_name='TIMEOUT',
                              seq=int(seq))


def start_mission(conn, *, target, first_seq=0, last_seq=0, timeout_s=DEFAULT_TIMEOUT_S,
                  retries=DEFAULT_RETRIES, cancel_event=None):
    """
    Start the mission with MAV_CMD_MISSION_START and require MAV_RESULT_ACCEPTED.

    Parameters
    ----------
    conn : pymavlink connection
        The link.
    target : Target
        The autopilot.
    first_seq : int
        First item (param1).
    last_seq : int
        Last item (param2; 0 with ``first_seq`` 0 means the whole mission).
    timeout_s : float
        Wait per try.
    retries : int
        Re-sends.
    cancel_event : threading.Event, optional
        Set it to cancel.

    Raises
    ------
    MissionRejectedError
        If the vehicle refuses (not armed, wrong mode ...).
    MissionTimeoutError
        Without a COMMAND_ACK.
    MissionCancelledError
        If ``cancel_event`` is set.

    """
    link = _Link(conn, target, cancel_event)
    try:
        result = _command(link, MAV_CMD_MISSION_START,
                          (float(first_seq), float(last_seq), 0, 0, 0, 0, 0),
                          timeout_s=timeout_s, retries=retries)
    except _Cancelled:
        raise MissionCancelledError('start cancelled', phase='start',
                                    result_name='CANCELLED') from None
    if result is None:
        raise MissionTimeoutError('no COMMAND_ACK for MAV_CMD_MISSION_START', phase='start',
                                  result_name='TIMEOUT')
    if result != MAV_RESULT_ACCEPTED:
        name = MAV_RESULT_NAMES.get(result, f'MAV_RESULT {result}')
        raise MissionRejectedError(f'vehicle refused MAV_CMD_MISSION_START with {name}',
                                   phase='start', result=result, result_name=name)


def upload_mission(conn, mission, *, target=None, autopilot=None, clear=False, verify=True,
                   set_current_seq=None, start=False, timeout_s=DEFAULT_TIMEOUT_S,
                   item_timeout_s=DEFAULT_ITEM_TIMEOUT_S,
                   download_item_timeout_s=DEFAULT_DOWNLOAD_ITEM_TIMEOUT_S,
                   retries=DEFAULT_RETRIES, attempts=DEFAULT_ATTEMPTS,
                   heartbeat_timeout_s=DEFAULT_HEARTBEAT_TIMEOUT_S,
                   boot_retry_s=DEFAULT_BOOT_RETRY_S, target_system=None,
                   target_component=AUTOPILOT_COMPONENT_ID,
                   progress: Optional[Callable[[Progress], None]] = None,
                   cancel_event: Optional[threading.Event] = None):
    """
    Upload a mission, download it back and compare, optionally set current and start.

    Blocking; run it in a worker thread and cancel through ``cancel_event``.  It
    returns only after ``MISSION_ACK`` ``MAV_MISSION_ACCEPTED`` (and a matching
    download, with ``verify``); every other outcome raises.  Each attempt of the
    upload and of the download ends within :func:`transfer_deadline_s` (the upload
    plus ``boot_retry_s`` when the vehicle was still booting); the download accepts
    at most as many items as were uploaded.

    Parameters
    ----------
    conn : pymavlink connection
        The link (see :func:`connect`).
    mission : Mission or sequence of MissionItem
        What to upload.
    target : Target, optional
        The autopilot; default: wait for its heartbeat.
    autopilot : Autopilot, optional
        Expected flavour (default the Mission's); an ArduPilot or PX4 heartbeat of the
        other flavour is refused, since the home slot would shift every item.
    clear : bool
        Send MISSION_CLEAR_ALL first.
    verify : bool
        Download the mission back and compare it item by item.
    set_current_seq : int, optional
        Make this item current after the upload (explicit request only).
    start : bool
        Send MAV_CMD_MISSION_START after the upload (explicit request only); the
        current item is set to the first flight item first unless given.
    timeout_s : float
        Protocol timeout (MISSION_COUNT, LIST, CLEAR, commands).
    item_timeout_s : float
        Upload: how long to wait for the vehicle's next request (it re-requests).
    download_item_timeout_s : float
        Download: re-send period of our item requests.
    retries : int
        Re-sends (or waits) per message.
    attempts : int
        Whole transfers (upload, download) tried when one times out.
    heartbeat_timeout_s : float
        How long to wait for the heartbeat.
    boot_retry_s : float
        How long a NO_SPACE / ERROR answer to MISSION_COUNT is retried as the
        vehicle's boot window (see :func:`send_mission`; 0 disables).
    target_system : int, optional
        Autopilot system id to wait for (default the first heard).
    target_component : int or None
        Autopilot component id (1).
    progress : callable, optional
        Called with :class:`Progress` reports.
    cancel_event : threading.Event, optional
        Set it to cancel.

    Returns
    -------
    UploadResult
        Counters, the downloaded items and the comparison.

    Raises
    ------
    MissionUploadError
        Any failure (subclasses name the kind); never returns without an accepted ACK.
    ValueError
        If an argument is invalid.

    """
    t0 = time.monotonic()
    _check_timing(timeout_s, item_timeout_s, retries, attempts)
    _check_timing(timeout_s, download_item_timeout_s, retries, attempts)
    _check_seconds('boot_retry_s', boot_retry_s)
    if isinstance(mission, Mission):
        items = list(mission.items)
        autopilot = autopilot or mission.autopilot
    else:
        items = list(mission)
    if autopilot is not None and not isinstance(autopilot, Autopilot):
        try:
            autopilot = Autopilot(str(autopilot).lower())
        except ValueError:
            raise ValueError(f"autopilot must be 'ardupilot' or 'px4', got {autopilot!r}") \
                from None
    home_at_seq0 = bool(autopilot is not None and autopilot.home_at_seq0)
    notes = []
    if target is None:
        _progress(progress, phase='heartbeat', message='waiting for the autopilot heartbeat')
        target = wait_heartbeat(conn, target_system=target_system,
                                target_component=target_component,
                                timeout_s=heartbeat_timeout_s, cancel_event=cancel_event)
    if autopilot is not None and target.autopilot in (MAV_AUTOPILOT_ARDUPILOTMEGA,
                                                      MAV_AUTOPILOT_PX4) \
            and target.autopilot != autopilot.mav_autopilot:
        raise MissionUploadError(
            f'the vehicle is {target.autopilot_name} but the mission was built for '
            f'{autopilot.value}; rebuild it with the right autopilot', phase='heartbeat',
            result_name='WRONG_AUTOPILOT')
    if clear:
        _progress(progress, phase='clear', message='MISSION_CLEAR_ALL')
        clear_mission(conn, target=target, timeout_s=timeout_s, retries=retries,
                      cancel_event=cancel_event)
    _progress(progress, phase='upload', done=0, total=len(items), message='MISSION_COUNT')
    up = send_mission(conn, items, target=target, timeout_s=timeout_s,
                      item_timeout_s=item_timeout_s, retries=retries, attempts=attempts,
                      boot_retry_s=boot_retry_s, progress=progress, cancel_event=cancel_event)
    if up.boot_refusals:
        notes.append(f'the vehicle was still booting: MISSION_COUNT refused {up.boot_refusals} '
                     f'times, items requested after {up.boot_wait_s:.2f} s')
    down = downloaded = comparison = None
    if verify:
        downloaded, down = download_mission(conn, target=target, timeout_s=timeout_s,
                                            item_timeout_s=download_item_timeout_s,
                                            retries=retries, attempts=attempts,
                                            max_count=len(items), progress=progress,
                                            cancel_event=cancel_event)
        comparison = compare_missions(items, downloaded, home_at_seq0=home_at_seq0,
                                      alt_tolerance_m=ALT_TOLERANCE_M)
        notes.extend(comparison.notes)
        if not comparison.ok:
            raise MissionVerifyError(
                'the upload was ACCEPTED but the mission read back differs: '
                + '; '.join(comparison.mismatches[:5]), comparison=comparison, phase='verify',
                result_name='MISMATCH')
    current = None
    if start and set_current_seq is None:
        set_current_seq = 1 if home_at_seq0 and len(items) > 1 else 0
    if set_current_seq is not None:
        if not 0 <= int(set_current_seq) < max(len(items), 1):
            raise ValueError(f'set_current_seq must be in [0, {len(items) - 1}], '
                             f'got {set_current_seq}')
        _progress(progress, phase='set_current', message=f'current item {set_current_seq}')
        notes.append(set_current(conn, int(set_current_seq), target=target,
                                 timeout_s=timeout_s, retries=retries,
                                 cancel_event=cancel_event))
        current = int(set_current_seq)
    if start:
        _progress(progress, phase='start', message='MAV_CMD_MISSION_START')
        start_mission(conn, target=target, timeout_s=timeout_s, retries=retries,
                      cancel_event=cancel_event)
    _progress(progress, phase='done', done=len(items), total=len(items), retries=up.retries,
              message='MAV_MISSION_ACCEPTED')
    return UploadResult(target=target, count=len(items), ack='MAV_MISSION_ACCEPTED',
                        upload=up, download=down,
                        downloaded=None if downloaded is None else tuple(downloaded),
                        comparison=comparison, current_set=current, started=bool(start),
                        duration_s=time.monotonic() - t0, notes=tuple(notes))
