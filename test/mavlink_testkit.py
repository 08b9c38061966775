# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Offline MAVLink peers and a small scenario for the mission tests (UDP loopback only).

* :class:`MavsdkAutopilot`: MAVSDK's ``MissionRawServer`` (PyPI ``mavsdk`` 4.x) acting
  as the autopilot, an independent implementation of the mission protocol.
* :class:`FakeAutopilot`: a scripted pymavlink autopilot in a thread, for the
  ArduPilot and PX4 quirks and the faults MAVSDK does not produce.
* :class:`LossyProxy`: a UDP relay dropping datagrams in both directions with a
  seeded numpy generator, logging every MAVLink message it sees.
* :func:`detour_path` and :func:`clearance_verifier`: a dense path around a hill and a
  verifier of straight legs against that hill, standing in for the planner's.
"""

import ctypes
import select
import socket
import struct
import threading
import time

from agwo_planner.mavlink import uploader  # noqa: F401  (sets MAVLINK20 before pymavlink)
from agwo_planner.mavlink.geodesy import deg_to_e7, enu_to_geodetic
from agwo_planner.mavlink.items import (
    MAV_AUTOPILOT_ARDUPILOTMEGA, MAV_CMD_DO_SET_MISSION_CURRENT, MAV_CMD_MISSION_START,
    MAV_MISSION_ACCEPTED, MAV_MISSION_ERROR, MAV_MISSION_INVALID_SEQUENCE, MAV_MISSION_NO_SPACE,
    MAV_MISSION_OPERATION_CANCELLED, MAV_MISSION_UNSUPPORTED_FRAME, MAV_TYPE_QUADROTOR,
    MissionItem)
from agwo_planner.mavlink.uploader import (MAV_CMD_GET_HOME_POSITION, MAV_CMD_REQUEST_MESSAGE,
                                           MSG_ID_GLOBAL_POSITION_INT, MSG_ID_HOME_POSITION)
import numpy as np
from pymavlink import mavutil

MAV_TYPE_CAMERA = 30
MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8
PX4_FRAMES = frozenset({0, 2, 3, 5, 6})
PLAIN_FRAME = {5: 0, 6: 3, 11: 10}
#: The home an ArduPilot reports before its first position fix (and at seq 0 then).
NO_HOME = (0, 0, 0.0)
#: Boot window measured on ArduPilot Copter SITL 4.7 (ros_mavlink.md 4.3): MISSION_COUNT
#: answered MAV_MISSION_NO_SPACE at +0.00, +0.32, +0.63 s after the first heartbeat,
#: unanswered at +0.93 s, a normal item request at +1.78 s.
ARDUPILOT_BOOT = {'boot_window_s': 1.8, 'boot_nospace_s': 0.9}
MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9
MAV_RESULT_UNSUPPORTED = 3


def home_near(origin, east_m=0.0, north_m=0.0, up_m=0.0):
    """
    Return a vehicle home ``(lat_e7, lon_e7, alt_m)`` offset from a geodetic origin.

    Parameters
    ----------
    origin : tuple
        ``(lat, lon, alt)`` in degrees and metres AMSL (the plan's start, say).
    east_m : float
        Offset east.
    north_m : float
        Offset north.
    up_m : float
        Altitude above the origin's.

    Returns
    -------
    tuple
        ``(lat_e7, lon_e7, alt_m)``.

    """
    lat, lon, _ = enu_to_geodetic([east_m, north_m, 0.0], origin)[0]
    return int(deg_to_e7(lat)), int(deg_to_e7(lon)), float(origin[2]) + up_m


def free_udp_port():
    """Return a UDP port that was free a moment ago on 127.0.0.1."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class MavsdkAutopilot:
    """
    MAVSDK MissionRawServer as an autopilot on ``udpin://127.0.0.1:port``.

    Parameters
    ----------
    timeout_s : float, optional
        MAVSDK's transfer timeout (its re-request period, 0.5 s by default), set through
        the C API's ``mavsdk_set_timeout_s``, which the Python binding does not wrap.
    home : tuple, optional
        ``(lat_e7, lon_e7, alt_m)`` published with ``TelemetryServer.publish_home``;
        MAVSDK then answers MAV_CMD_REQUEST_MESSAGE(HOME_POSITION) with it.  MAVSDK
        4.1 scales the altitude by 1e-3 instead of 1e3 (HOME_POSITION carries mm), so
        it is published multiplied by 1e6 to arrive right.
    params : dict, optional
        Parameters served by ``ParamServer`` (``int`` values as INT32, which MAVSDK
        sends bytewise like PX4; ``float`` values as REAL32).

    """

    def __init__(self, timeout_s=None, home=None, params=None):
        from mavsdk import ComponentType, Configuration, log_subscribe, Mavsdk
        from mavsdk.plugins.mission_raw_server import MissionRawServer

        self.log = []
        log_subscribe(self._on_log)         # keep MAVSDK's console output out of the test log
        self.port = free_udp_port()
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
        if timeout_s is not None:
            from mavsdk.cmavsdk_loader import _cmavsdk_lib as lib
            lib.mavsdk_set_timeout_s.argtypes = [ctypes.c_void_p, ctypes.c_double]
            lib.mavsdk_set_timeout_s.restype = None
            lib.mavsdk_set_timeout_s(self.mavsdk._handle, float(timeout_s))
        result = self.mavsdk.add_any_connection(f'udpin://127.0.0.1:{self.port}')
        assert int(result) == 0, f'MAVSDK connection failed: {result}'
        self.server = MissionRawServer(self.mavsdk.server_component())
        self.incoming = []
        self.clears = []
        self._event = threading.Event()
        self.server.subscribe_incoming_mission(self._on_mission)
        self.server.subscribe_clear_all(lambda clear_type, _ud: self.clears.append(clear_type))
        self.telemetry = self.params = None
        if params:
            from mavsdk.plugins.param_server import ParamServer

            self.params = ParamServer(self.mavsdk.server_component())
            for name, value in params.items():
                provide = self.params.provide_param_int if isinstance(value, int) \
                    else self.params.provide_param_float
                provide(name, value)
        if home is not None:
            from mavsdk.plugins.telemetry_server import Position, TelemetryServer

            self.telemetry = TelemetryServer(self.mavsdk.server_component())
            lat, lon, alt = home
            self.telemetry.publish_home(Position(lat * 1e-7, lon * 1e-7, alt * 1e6, 0.0))

    def _on_log(self, level, message, file, line):
        self.log.append(message)
        return True

    def _on_mission(self, result, plan, _user_data):
        self.incoming.append((result.name, [MissionItem.from_fields(
            i.seq, i.frame, i.command, i.current, i.autocontinue, i.param1, i.param2,
            i.param3, i.param4, i.x, i.y, i.z, i.mission_type) for i in plan.mission_items]))
        self._event.set()

    def successful(self, timeout_s=2.0, after=0):
        """
        Return the items of the last SUCCESS callback, waiting up to ``timeout_s``.

        MAVSDK runs the callback on its own thread, often after the client has already
        seen the ACK (and downloaded the mission back), so pass ``after=len(incoming)``
        taken before an upload to wait for that upload's callback.
        """
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            ok = [items for name, items in self.incoming[after:] if name == 'SUCCESS']
            if ok:
                return ok[-1]
            self._event.wait(0.05)
            self._event.clear()
        return None

    def close(self):
        """Destroy the MAVSDK instance (closes its socket and threads)."""
        from mavsdk import log_unsubscribe

        self.mavsdk.destroy()
        log_unsubscribe()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class FakeAutopilot(threading.Thread):
    """
    A scripted autopilot speaking the mission protocol over pymavlink.

    Parameters
    ----------
    ardupilot : bool
        ArduPilot quirks: NACK ``INVALID_SEQUENCE`` for an unexpected item, ACK ERROR for
        an item outside a transfer, seq 0 replaced by the vehicle's home on download,
        plain (non-_INT) frames and centimetre altitudes on download.
    legacy_requests : bool
        Request items with the legacy MISSION_REQUEST (ArduPilot) instead of _INT.
    home : tuple
        Vehicle home ``(lat_e7, lon_e7, alt_m)`` reported at seq 0 (ArduPilot) and in
        HOME_POSITION; :data:`NO_HOME` (0, 0, 0) is a vehicle without a fix yet.
    no_home_silent : bool
        With :data:`NO_HOME`, send no HOME_POSITION at all (instead of one at 0, 0, 0).
    params : dict, optional
        Parameters answered to PARAM_REQUEST_READ (``int`` values are INT32, PX4
        sends them bytewise; ``float`` values are REAL32); default ``RTL_ALT`` 1500
        (cm) for ArduPilot, ``RTL_RETURN_ALT`` 60.0 (m) for PX4.  Unknown names get
        no answer.
    position : tuple, optional
        ``(lat_e7, lon_e7, alt_m)`` of GLOBAL_POSITION_INT; default the home.
    request_message : bool
        Answer MAV_CMD_REQUEST_MESSAGE; if False it is UNSUPPORTED and HOME_POSITION
        comes only for the old MAV_CMD_GET_HOME_POSITION.
    stream_home : bool
        Send HOME_POSITION with every heartbeat, unasked (PX4 streams it).
    state_silent : bool
        Never answer HOME_POSITION, GLOBAL_POSITION_INT or parameter requests.
    boot_window_s : float
        For this long after the first heartbeat the mission store is not ready:
        MISSION_COUNT is answered ``MAV_MISSION_NO_SPACE`` for ``boot_nospace_s`` and
        not at all for the rest of the window (:data:`ARDUPILOT_BOOT` is the measured
        ArduPilot SITL window).
    boot_nospace_s : float, optional
        NO_SPACE part of the window (default the whole window).
    alt_readback : str
        ArduPilot download altitudes: ``'truncate'`` to whole centimetres (as measured
        on SITL) or ``'round'``.
    stuck_at_seq : int, optional
        Hostile: keep requesting this seq for ever, whatever arrives.
    download_count : int, optional
        Hostile: report this count to MISSION_REQUEST_LIST.
    download_fault : str, optional
        Hostile download: ``'bad_item'`` (item ``download_fault_seq`` has an
        out-of-range latitude), ``'wrong_seq'`` (every answer carries seq + 1) or
        ``'garbage'`` (answers are random bytes) or ``'altered'`` (item
        ``download_fault_seq`` comes back valid but 1000e-7 degrees further north).
    download_fault_seq : int
        Item the ``'bad_item'`` fault hits.
    download_result : int, optional
        Hostile download: answer MISSION_REQUEST_LIST with this MISSION_ACK code.
    upload_garbage : bool
        Hostile upload: answer MISSION_COUNT (and then periodically) with random bytes,
        requests for an out-of-range seq, another mission type and another GCS, never
        a valid request.
    mute_mission : bool
        Send heartbeats but never answer any mission message.
    supported_frames : set of int, optional
        Frames accepted; others get ``MAV_MISSION_UNSUPPORTED_FRAME`` (PX4).
    count_result : int, optional
        Answer MISSION_COUNT with this ACK instead of requesting items.
    fail_at_seq : int, optional
        Answer the item with this seq with ``fail_result``.
    fail_result : int
        The MAV_MISSION_RESULT for ``fail_at_seq``.
    never_ack : bool or callable
        Take every item but never send the final ACK (a callable decides per received
        item list).
    silent_after_seq : int, optional
        After receiving this item, stop sending anything at all.
    duplicate_request_at : int, optional
        Request this seq twice in a row (as a re-request racing the answer would).
    premature_ack : bool
        Answer MISSION_COUNT with ACK ACCEPTED without requesting items.
    duplicate_ack : bool
        Send the final ACK ACCEPTED twice.
    reply_delay_s : float
        Slow answers: wait up to this long (uniformly at random) before handling each
        received message.
    wrong_id_rate : float
        Probability that a sent message carries a wrong id: half of them (when
        addressed) go to target system 42, the rest come from system 7.
    loss : float
        Probability of dropping each message, in and out.
    seed : int
        Seed of the loss generator.
    rerequest_s : float
        Re-request period while receiving.
    upload_timeout_s : float
        Give up a transfer (ACK OPERATION_CANCELLED) after this long without an item.
    start_result : int
        COMMAND_ACK result for MAV_CMD_MISSION_START; 5 (MAV_RESULT_IN_PROGRESS) is
        then repeated with every heartbeat, for ever.
    autopilot : int
        MAV_AUTOPILOT of the heartbeat.
    decoys : bool
        Also send a camera and a GCS heartbeat from the same system.
    set_current_command : bool
        Support MAV_CMD_DO_SET_MISSION_CURRENT; if False it is UNSUPPORTED and only the
        legacy MISSION_SET_CURRENT message works.

    """

    def __init__(self, *, ardupilot=True, legacy_requests=None, home=None,
                 no_home_silent=False, params=None, position=None, request_message=True,
                 stream_home=False, state_silent=False, boot_window_s=0.0,
                 boot_nospace_s=None, alt_readback='truncate', stuck_at_seq=None,
                 download_count=None, download_fault=None, download_fault_seq=2,
                 download_result=None,
                 upload_garbage=False, mute_mission=False,
                 supported_frames=None, count_result=None, fail_at_seq=None,
                 fail_result=MAV_MISSION_ERROR, never_ack=False, silent_after_seq=None,
                 duplicate_request_at=None, premature_ack=False, duplicate_ack=False,
                 reply_delay_s=0.0, wrong_id_rate=0.0, loss=0.0, seed=0,
                 rerequest_s=0.1, upload_timeout_s=3.0, start_result=0, autopilot=None,
                 decoys=True, set_current_command=True):
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection('udpin:127.0.0.1:0', source_system=1,
                                               source_component=1)
        self.port = self.conn.port.getsockname()[1]
        self.ardupilot = ardupilot
        self.legacy = ardupilot if legacy_requests is None else legacy_requests
        self.home = tuple(home) if home is not None else (-353630000, 1491650000, 590.25)
        self.no_home_silent = no_home_silent
        if params is None:
            params = {'RTL_ALT': 1500} if ardupilot else {'RTL_RETURN_ALT': 60.0}
        self.params = dict(params)
        self.position = tuple(position) if position is not None else self.home
        self.request_message = request_message
        self.stream_home = stream_home
        self.state_silent = state_silent
        self.boot_window_s = float(boot_window_s)
        self.boot_nospace_s = self.boot_window_s if boot_nospace_s is None \
            else float(boot_nospace_s)
        if alt_readback not in ('truncate', 'round'):
            raise ValueError(f"alt_readback must be 'truncate' or 'round', got {alt_readback!r}")
        self.alt_readback = alt_readback
        self.stuck_at_seq = stuck_at_seq
        self.download_count = download_count
        if download_fault not in (None, 'bad_item', 'wrong_seq', 'garbage', 'altered'):
            raise ValueError(f'unknown download_fault {download_fault!r}')
        self.download_fault = download_fault
        self.download_fault_seq = download_fault_seq
        self.download_result = download_result
        self.upload_garbage = upload_garbage
        self.mute_mission = mute_mission
        self.first_heartbeat = None     # monotonic time of the first heartbeat sent
        self.state_requests = []        # ('home' | 'position' | 'param:<name>', t)
        self.supported_frames = supported_frames
        self.count_result = count_result
        self.fail_at_seq = fail_at_seq
        self.fail_result = fail_result
        self.never_ack = never_ack
        self.silent_after_seq = silent_after_seq
        self.duplicate_request_at = duplicate_request_at
        self.premature_ack = premature_ack
        self.duplicate_ack = duplicate_ack
        self.reply_delay_s = float(reply_delay_s)
        self.wrong_id_rate = float(wrong_id_rate)
        # a stream of its own, so the loss pattern of the other modes stays as it was
        self.hostile_rng = np.random.default_rng([seed, 7])
        self.served = {}            # download: seq -> the MISSION_ITEM_INT fields sent last
        self.loss = loss
        self.rng = np.random.default_rng(seed)
        self.rerequest_s = rerequest_s
        self.upload_timeout_s = upload_timeout_s
        self.start_result = start_result
        self.autopilot = autopilot if autopilot is not None else (
            MAV_AUTOPILOT_ARDUPILOTMEGA if ardupilot else 12)
        self.decoys = decoys
        self.set_current_command = set_current_command
        self.stop_event = threading.Event()
        self.silent = False
        self.mission = []
        self.uploads = 0
        self.events = []
        self.gcs_acks = []
        self.clears = 0
        self.current = None
        self.started = False
        self._rx = None            # receiving state: dict or None
        self._rx_garbage = False   # upload_garbage: answering a MISSION_COUNT with junk
        self.started_in_progress = False

    # -- sending ------------------------------------------------------------------------
    def _lost(self):
        return self.loss > 0 and self.rng.random() < self.loss

    def _send(self, name, **fields):
        if self.silent or not self.conn.clients or self._lost():
            return
        mav = self.conn.mav
        if self.wrong_id_rate and self.hostile_rng.random() < self.wrong_id_rate:
            if 'target_system' in fields and self.hostile_rng.random() < 0.5:
                fields['target_system'] = 42
            else:
                mav.srcSystem = 7
        try:
            getattr(mav, name + '_send')(**fields)
        finally:
            mav.srcSystem = 1

    def _heartbeats(self):
        if self.silent or not self.conn.clients:
            return
        self.conn.mav.heartbeat_send(MAV_TYPE_QUADROTOR, self.autopilot, 0, 0, 4)
        if self.first_heartbeat is None:
            self.first_heartbeat = time.monotonic()
        if self.stream_home:
            self._send_home()
        if self.started_in_progress:
            self._send('command_ack', command=MAV_CMD_MISSION_START, result=5,
                       target_system=255, target_component=190)
        if self.upload_garbage and self._rx_garbage:
            self._garbage_burst()
        if self.decoys:
            mav = self.conn.mav
            for comp, kind in ((100, MAV_TYPE_CAMERA), (190, MAV_TYPE_GCS)):
                mav.srcComponent = comp
                mav.heartbeat_send(kind, MAV_AUTOPILOT_INVALID, 0, 0, 4)
            mav.srcComponent = 1

    def _ack(self, code):
        self.events.append(('ack', code))
        self._send('mission_ack', target_system=255, target_component=190, type=code,
                   mission_type=0)

    def _request(self, seq):
        self.events.append(('request', seq))
        name = 'mission_request' if self.legacy else 'mission_request_int'
        self._send(name, target_system=255, target_component=190, seq=seq, mission_type=0)

    def _send_home(self):
        lat, lon, alt = self.home
        if (lat, lon) == (0, 0) and self.no_home_silent:
            return
        self._send('home_position', latitude=int(lat), longitude=int(lon),
                   altitude=int(round(alt * 1000)), x=0.0, y=0.0, z=0.0, q=[1.0, 0.0, 0.0, 0.0],
                   approach_x=0.0, approach_y=0.0, approach_z=0.0)

    def _send_position(self):
        lat, lon, alt = self.position
        self._send('global_position_int', time_boot_ms=int(time.monotonic() * 1e3) % 2 ** 32,
                   lat=int(lat), lon=int(lon), alt=int(round(alt * 1000)),
                   relative_alt=int(round((alt - self.home[2]) * 1000)), vx=0, vy=0, vz=0,
                   hdg=65535)

    def _on_param_request(self, msg):
        name = str(msg.param_id).rstrip('\x00')
        self.state_requests.append(('param:' + name, time.monotonic()))
        if self.state_silent or name not in self.params:
            return
        value = self.params[name]
        names = sorted(self.params)
        if isinstance(value, int):
            ptype = MAV_PARAM_TYPE_INT32
            # ArduPilot casts to float; PX4 copies the integer's bytes into the float
            number = float(value) if self.ardupilot else \
                struct.unpack('<f', struct.pack('<i', value))[0]
        else:
            ptype, number = MAV_PARAM_TYPE_REAL32, float(value)
        self._send('param_value', param_id=name.encode(), param_value=number, param_type=ptype,
                   param_count=len(names), param_index=names.index(name))

    def _garbage_burst(self):
        count = self._rx_garbage
        self.conn.write(self.rng.integers(0, 256, 40, dtype=np.uint8).tobytes())
        self._send('mission_request_int', target_system=255, target_component=190,
                   seq=count + 5, mission_type=0)
        self._send('mission_request_int', target_system=255, target_component=190, seq=0,
                   mission_type=2)
        self._send('mission_request', target_system=42, target_component=190, seq=0,
                   mission_type=0)
        self._send('mission_ack', target_system=42, target_component=190,
                   type=MAV_MISSION_ACCEPTED, mission_type=0)

    def _boot_phase(self):
        """Return ``'nospace'``, ``'silent'`` or None: where the boot window is now."""
        if self.boot_window_s <= 0:
            return None
        if self.first_heartbeat is None:
            self.first_heartbeat = time.monotonic()
        age = time.monotonic() - self.first_heartbeat
        if age < self.boot_nospace_s:
            return 'nospace'
        return 'silent' if age < self.boot_window_s else None

    # -- handling -----------------------------------------------------------------------
    def _on_count(self, msg):
        self.events.append(('count', msg.count))
        boot = self._boot_phase()
        if boot == 'nospace':
            self._ack(MAV_MISSION_NO_SPACE)
            return
        if boot == 'silent':
            self.events.append(('boot_silent', msg.count))
            return
        if self.upload_garbage:
            self._rx_garbage = max(int(msg.count), 1)
            self._garbage_burst()
            return
        if self.count_result is not None:
            self._ack(self.count_result)
            return
        if self.premature_ack:
            self._ack(MAV_MISSION_ACCEPTED)
            return
        if msg.count == 0:
            self.mission = []
            self._ack(MAV_MISSION_ACCEPTED)
            return
        now = time.monotonic()
        self._rx = {'count': msg.count, 'expected': 0, 'items': [], 'last_item': now,
                    'last_request': now}
        self._request(0 if self.stuck_at_seq is None else self.stuck_at_seq)
        if self.duplicate_request_at == 0:
            self._request(0)

    def _on_item(self, msg):
        rx = self._rx
        if rx is None:
            if self.ardupilot:
                self._ack(MAV_MISSION_ERROR)        # GCS_Common: not receiving
            return
        if self.stuck_at_seq is not None:           # hostile: never advances
            rx['last_item'] = rx['last_request'] = time.monotonic()
            self._request(self.stuck_at_seq)
            return
        if msg.seq != rx['expected']:
            if self.ardupilot:
                self.events.append(('nack', msg.seq))
                self._ack(MAV_MISSION_INVALID_SEQUENCE)
            else:
                self._request(rx['expected'])
            return
        item = MissionItem.from_fields(msg.seq, msg.frame, msg.command, msg.current,
                                       msg.autocontinue, msg.param1, msg.param2, msg.param3,
                                       msg.param4, msg.x, msg.y, msg.z, msg.mission_type)
        if self.supported_frames is not None and item.frame not in self.supported_frames:
            self._rx = None
            self._ack(MAV_MISSION_UNSUPPORTED_FRAME)
            return
        if self.fail_at_seq == msg.seq:
            self._rx = None
            self._ack(self.fail_result)
            return
        rx['items'].append(item)
        rx['expected'] += 1
        rx['last_item'] = time.monotonic()
        if self.silent_after_seq == msg.seq:
            self.silent = True
            return
        if rx['expected'] == rx['count']:
            self._rx = None
            withhold = self.never_ack(rx['items']) if callable(self.never_ack) \
                else self.never_ack
            if withhold:
                return
            self.mission = rx['items']
            self.uploads += 1
            self._ack(MAV_MISSION_ACCEPTED)
            if self.duplicate_ack:
                self._ack(MAV_MISSION_ACCEPTED)
            return
        rx['last_request'] = time.monotonic()
        self._request(rx['expected'])
        if self.duplicate_request_at == rx['expected']:
            self._request(rx['expected'])

    def _download_item(self, seq):
        if not 0 <= seq < len(self.mission):
            return None
        item = self.mission[seq]
        if self.ardupilot:
            if seq == 0:
                lat, lon, alt = self.home
                item = item.replace(frame=0, lat_e7=lat, lon_e7=lon, alt_m=alt)
            else:
                # stored as int32 centimetres (truncated), read back as float32 metres
                cm = np.float32(item.alt_m) * np.float32(100.0)
                cm = int(cm) if self.alt_readback == 'truncate' else round(float(cm))
                item = item.replace(frame=PLAIN_FRAME.get(item.frame, item.frame),
                                    alt_m=float(np.float32(cm) / np.float32(100.0)))
        return item

    def _on_download_request(self, msg):
        if self.download_fault == 'garbage':
            self.conn.write(self.rng.integers(0, 256, 40, dtype=np.uint8).tobytes())
            return
        item = self._download_item(msg.seq)
        if item is None and self.download_fault is None:
            self._ack(5)            # MAV_MISSION_INVALID
            return
        if item is None:
            item = MissionItem(seq=msg.seq, frame=3, command=16, lat_e7=self.home[0],
                               lon_e7=self.home[1], alt_m=50.0)
        fields = item.to_dict()
        if self.download_fault == 'wrong_seq':
            fields['seq'] = (msg.seq + 1) % 65536
        elif self.download_fault == 'bad_item' and msg.seq == self.download_fault_seq:
            fields['x'] = 2_000_000_000             # latitude 200 degrees
        elif self.download_fault == 'altered' and msg.seq == self.download_fault_seq:
            fields['x'] += 1000 if fields['x'] < 899_000_000 else -1000
        self.served[msg.seq] = dict(fields)
        self._send('mission_item_int', target_system=255, target_component=190, **fields)

    def _on_state_command(self, msg):
        what = {MSG_ID_HOME_POSITION: 'home', MSG_ID_GLOBAL_POSITION_INT: 'position'}.get(
            int(msg.param1)) if msg.command == MAV_CMD_REQUEST_MESSAGE else 'home'
        self.state_requests.append((what or f'message {int(msg.param1)}', time.monotonic()))
        if self.state_silent:
            return
        result = 0
        if what is None or (msg.command == MAV_CMD_REQUEST_MESSAGE and not self.request_message):
            result = MAV_RESULT_UNSUPPORTED
        self._send('command_ack', command=msg.command, result=result, target_system=255,
                   target_component=190)
        if result == 0 and what == 'home':
            self._send_home()
        elif result == 0:
            self._send_position()

    def _on_command(self, msg):
        if msg.command in (MAV_CMD_REQUEST_MESSAGE, MAV_CMD_GET_HOME_POSITION):
            self._on_state_command(msg)
            return
        result = 0
        if msg.command == MAV_CMD_DO_SET_MISSION_CURRENT and not self.set_current_command:
            result = 3
        elif msg.command == MAV_CMD_DO_SET_MISSION_CURRENT:
            self.current = int(msg.param1)
        elif msg.command == MAV_CMD_MISSION_START:
            result = self.start_result
            self.started = result == 0
            self.started_in_progress = result == 5
        else:
            result = 3
        self._send('command_ack', command=msg.command, result=result, target_system=255,
                   target_component=190)
        if msg.command == MAV_CMD_DO_SET_MISSION_CURRENT and result == 0:
            self._send('mission_current', seq=self.current, total=len(self.mission))

    def _handle(self, msg):
        kind = msg.get_type()
        if self.mute_mission and kind.startswith('MISSION'):
            return
        if kind == 'PARAM_REQUEST_READ':
            self._on_param_request(msg)
        elif kind == 'MISSION_COUNT':
            self._on_count(msg)
        elif kind == 'MISSION_ITEM_INT':
            self._on_item(msg)
        elif kind == 'MISSION_REQUEST_LIST' and self.download_result is not None:
            self._ack(self.download_result)
        elif kind == 'MISSION_REQUEST_LIST':
            count = len(self.mission) if self.download_count is None else self.download_count
            self._send('mission_count', target_system=255, target_component=190, count=count,
                       mission_type=0)
        elif kind in ('MISSION_REQUEST_INT', 'MISSION_REQUEST'):
            self._on_download_request(msg)
        elif kind == 'MISSION_CLEAR_ALL':
            self.clears += 1
            self.mission = []
            self._ack(MAV_MISSION_ACCEPTED)
        elif kind == 'COMMAND_LONG':
            self._on_command(msg)
        elif kind == 'MISSION_SET_CURRENT':
            self.current = msg.seq
            self._send('mission_current', seq=msg.seq, total=len(self.mission))

    def run(self):
        """Serve until :meth:`close`."""
        next_heartbeat = 0.0
        while not self.stop_event.is_set():
            now = time.monotonic()
            if now >= next_heartbeat:
                self._heartbeats()
                next_heartbeat = now + 0.2
            rx = self._rx
            if rx is not None and not self.silent:
                if now - rx['last_item'] > self.upload_timeout_s:
                    self._rx = None
                    self._ack(MAV_MISSION_OPERATION_CANCELLED)
                elif now - rx['last_request'] > self.rerequest_s:
                    rx['last_request'] = now
                    self._request(rx['expected'] if self.stuck_at_seq is None
                                  else self.stuck_at_seq)
            msg = self.conn.recv_match(blocking=True, timeout=0.01)
            if msg is None or msg.get_type() == 'BAD_DATA' or msg.get_srcSystem() != 255:
                continue
            if self._lost():
                continue
            if msg.get_type() == 'MISSION_ACK':
                self.gcs_acks.append(msg.type)
            if not self.silent:
                if self.reply_delay_s > 0:
                    time.sleep(self.hostile_rng.uniform(0.0, self.reply_delay_s))
                self._handle(msg)

    def close(self):
        """Stop the thread and close the socket."""
        self.stop_event.set()
        if self.is_alive():
            self.join(timeout=5)
        self.conn.close()

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.close()


class LossyProxy(threading.Thread):
    """
    Relay UDP between a client and a server port, dropping datagrams at random.

    Parameters
    ----------
    server_port : int
        The server's port on 127.0.0.1.
    loss : float
        Drop probability per datagram, each direction.
    seed : int
        Seed; each direction has its own stream.
    mission_only : bool
        Drop only mission-protocol messages (``MISSION_*``) and draw the generator
        only for them, so the drop pattern does not depend on how many heartbeats
        happened to pass: the n-th mission message of a direction is dropped or not
        whatever the timing.

    """

    def __init__(self, server_port, *, loss=0.2, seed=0, mission_only=False):
        super().__init__(daemon=True)
        self.server = ('127.0.0.1', server_port)
        self.loss = loss
        self.mission_only = mission_only
        self.rng_up = np.random.default_rng([seed, 0])
        self.rng_down = np.random.default_rng([seed, 1])
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(('127.0.0.1', 0))
        self.port = self.front.getsockname()[1]
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(('127.0.0.1', 0))
        self.client = None
        self.stop_event = threading.Event()
        self.log = []              # (direction, type, dropped, message)
        self._parsers = {'up': mavutil.mavlink.MAVLink(None),
                         'down': mavutil.mavlink.MAVLink(None)}

    def _parse(self, direction, data):
        try:
            return self._parsers[direction].parse_buffer(data) or []
        except Exception:          # noqa: B902 - a garbled datagram is just not logged
            return []

    def _relay(self, direction, data, rng, sock, dest):
        msgs = self._parse(direction, data)
        subject = not self.mission_only or any(
            m.get_type().startswith('MISSION') for m in msgs)
        dropped = bool(subject and rng.random() < self.loss)
        for m in msgs:
            self.log.append((direction, m.get_type(), dropped, m))
        if not dropped:
            sock.sendto(data, dest)

    def run(self):
        """Relay until :meth:`close`."""
        while not self.stop_event.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65536)
                except OSError:
                    continue
                if sock is self.front:
                    self.client = addr
                    self._relay('up', data, self.rng_up, self.back, self.server)
                elif self.client is not None:
                    self._relay('down', data, self.rng_down, self.front, self.client)

    def delivered(self, direction, kind):
        """Return the delivered messages of ``kind`` in ``direction`` (``'up'``/``'down'``)."""
        return [m for d, k, dropped, m in self.log if d == direction and k == kind and not dropped]

    def dropped(self):
        """Return the number of dropped mission-protocol messages per direction."""
        out = {'up': 0, 'down': 0}
        for d, k, dropped, _ in self.log:
            if dropped and k.startswith('MISSION'):
                out[d] += 1
        return out

    def close(self):
        """Stop and close both sockets."""
        self.stop_event.set()
        if self.is_alive():
            self.join(timeout=5)
        self.front.close()
        self.back.close()

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.close()


# --- a small scenario -------------------------------------------------------------------
ORIGIN = (-35.363262, 149.165237, 584.0)
HILL = (1500.0, 0.0, 300.0, 400.0)          # x, y, height, sigma (m)


def ground(x, y):
    """Return the terrain altitude: the origin's altitude plus one Gaussian hill."""
    hx, hy, h, sigma = HILL
    return ORIGIN[2] + h * np.exp(-((np.asarray(x) - hx) ** 2 + (np.asarray(y) - hy) ** 2)
                                  / (2 * sigma ** 2))


def detour_path(n=400, *, altitude=700.0, lateral=900.0, start_alt=None):
    """Return a dense path from (0, 0) to (3000, 0) that bends north around the hill."""
    t = np.linspace(0.0, 1.0, n)
    z = np.full(n, altitude)
    if start_alt is not None:
        z = start_alt + (altitude - start_alt) * np.minimum(t * 5, 1.0)
    return np.column_stack([3000.0 * t, lateral * np.sin(np.pi * t), z])


def clearance_verifier(min_clearance_m=40.0, spacing_m=5.0, calls=None):
    """
    Return ``is_safe(points) -> (ok, reason)``: straight legs keep clearance over the hill.

    Parameters
    ----------
    min_clearance_m : float
        Required clearance above the terrain.
    spacing_m : float
        Sample spacing along each leg.
    calls : list, optional
        Receives ``(points, ok)`` for every call.

    Returns
    -------
    callable
        The verifier.

    """
    def is_safe(points):
        pts = np.asarray(points, dtype=float)
        samples = [pts[:1]]
        for a, b in zip(pts[:-1], pts[1:]):
            k = max(int(np.ceil(np.linalg.norm(b - a) / spacing_m)), 1)
            samples.append(a + (b - a) * (np.arange(1, k + 1) / k)[:, None])
        dense = np.vstack(samples)
        clearance = dense[:, 2] - ground(dense[:, 0], dense[:, 1])
        i = int(np.argmin(clearance))
        ok = bool(clearance[i] >= min_clearance_m)
        if calls is not None:
            calls.append((pts.copy(), ok))
        if ok:
            return True, 'ok'
        return False, (f'clearance {clearance[i]:.1f} m < {min_clearance_m:g} m at '
                       f'({dense[i, 0]:.0f}, {dense[i, 1]:.0f})')

    return is_safe
