# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The mission bridge's job logic as plain functions, testable without spinning a node.

A job turns one planner Path into a mission: :func:`plan_problem` checks the Path
message, :func:`planner_verdict` matches it with the planner's statuses (by the goal id
and the Path's header stamp the planner's ``succeeded`` status carries),
:func:`build_mission_for_plan` builds and verifies the mission with the Path's start as
home, and :func:`upload` reads the vehicle's home and RTL altitude, rebuilds and
re-verifies the mission for them (:func:`for_vehicle`) and uploads it over a
:class:`Link`.  :func:`upload_decision` answers ``~/upload``; :func:`outcome` maps what
a job raised to the state it reports; :func:`status_message` and
:func:`diagnostic_level` shape what is published.  Nothing here imports rclpy.
"""

import dataclasses
from dataclasses import dataclass, field
import math
import threading
import time
from typing import Optional

from agwo_planner.codes import JobState
from agwo_planner.mavlink import uploader
from agwo_planner.mavlink.flight import (build_verified, FlightModel, MissionRefused,
                                         plan_return_path)
from agwo_planner.mavlink.geodesy import geodetic_to_map_xy, GeoPoint
from agwo_planner.mavlink.items import build_mission, EndAction
from agwo_planner.mavlink.thinning import UnsafePathError
from agwo_planner.ros.conversions import add_walls
from agwo_planner.ros.params import occupancy_defaults
import numpy as np

#: States published on ``~/status``.
IDLE, BUILDING, UPLOADING, UPLOADED, FAILED, CANCELLED = (
    'idle', 'building', 'uploading', 'uploaded', 'failed', 'cancelled')
#: Planner states that end a goal.
PLANNER_TERMINAL = (JobState.SUCCEEDED, JobState.FAILED, JobState.CANCELLED)
#: Verification settings an occupancy map derives from its size, as the planner does
#: (:func:`agwo_planner.ros.params.for_terrain`), unless they are set explicitly.
OCCUPANCY_DERIVED = ('d_t_min', 'd_t_max', 'z_margin_m', 'search_margin_m')
#: Reason of a refusal without any terrain (and ``allow_unverified`` false).
NO_TERRAIN = 'no terrain to verify against'
#: Most messages discarded from a kept link before an upload.
DRAIN_LIMIT = 10000


class Refused(Exception):
    """
    A plan that must not be uploaded; the message is the status reason.

    Parameters
    ----------
    reason : str
        Why (the status reason).
    verified : bool or None
        False when the refusal is a failed (or impossible) verification.
    report : dict, optional
        What was verified up to the refusal.

    """

    def __init__(self, reason, verified=None, report=None):
        super().__init__(reason)
        self.verified = verified
        self.report = report or None


@dataclass(frozen=True, eq=False)
class Plan:
    """
    One received Path.

    Attributes
    ----------
    number : int
        The bridge's plan number (1, 2, ...).
    path : numpy.ndarray
        The poses ``(n, 3)`` in map metres.
    stamp_ns : int
        The Path's header stamp in nanoseconds (the planner's status names it).
    received : float
        ``time.monotonic()`` at arrival.
    status_index : int
        Number of planner statuses received before the Path.

    """

    number: int
    path: np.ndarray
    stamp_ns: int
    received: float
    status_index: int


@dataclass(frozen=True)
class Verdict:
    """
    What the planner's statuses say about a Path.

    Attributes
    ----------
    kind : str
        ``'ok'`` (use it), ``'refuse'`` or ``'wait'`` (no status decides yet).
    text : str
        The note (ok) or the refusal reason.
    goal_id : int or None
        The planner goal the Path belongs to (ok with a status).

    """

    kind: str
    text: str = ''
    goal_id: Optional[int] = None


@dataclass(frozen=True, eq=False)
class Build:
    """
    A mission built and verified with the Path's start as home (or unverified).

    Attributes
    ----------
    mission : agwo_planner.mavlink.items.Mission
        The items.
    verified : bool
        False only for an ``allow_unverified`` mission without terrain.
    report : dict or None
        The verification report (None when unverified).
    model : FlightModel or None
        The checks (for the rebuild with the vehicle's home).
    origin : GeoPoint
        Geodetic origin.
    to_geodetic : callable or None
        Exact map -> WGS84 conversion of a georeferenced raster.
    terrain_alt : callable or None
        DEM height under map points.
    return_path : numpy.ndarray or None
        The verified return path (end action return).
    info : dict
        ``build_s``, ``origin``, ``home_alt`` and ``terrain`` (where things came from).

    """

    mission: object
    verified: bool
    report: Optional[dict]
    model: Optional[FlightModel]
    origin: GeoPoint
    to_geodetic: object = None
    terrain_alt: object = None
    return_path: Optional[np.ndarray] = None
    info: dict = field(default_factory=dict)


def plan_problem(path, frame_id, settings):
    """
    Return why a Path cannot be used at all ('' when it can be built).

    Parameters
    ----------
    path : numpy.ndarray
        The poses ``(n, 3)``.
    frame_id : str
        The Path's header frame.
    settings : BridgeSettings
        The settings (``terrain.frame_id``).

    Returns
    -------
    str
        The refusal reason, or ''.

    """
    expected = settings.terrain.frame_id
    if frame_id != expected:
        return f'plan frame {frame_id!r} is not {expected!r} (no tf2)'
    if len(path) < 2:
        return f'plan has {len(path)} poses; at least 2 are needed'
    if not np.all(np.isfinite(path)):
        return 'plan has non-finite positions'
    return ''


def _describes(status, plan):
    """Return True when a planner status is the succeeded status of ``plan``."""
    if status.get('state') != JobState.SUCCEEDED or status.get('poses') != len(plan.path):
        return False
    stamp = status.get('path_stamp')                # [sec, nanosec] of the Path's header
    if stamp is not None:
        return (isinstance(stamp, list) and len(stamp) == 2
                and all(isinstance(v, int) for v in stamp)
                and stamp[0] * 1_000_000_000 + stamp[1] == plan.stamp_ns)
    # a planner whose status does not name its Path: the same end points, exactly (JSON
    # numbers round-trip float64 exactly; the Path carries float64 positions)
    try:
        start = np.asarray(status.get('start'), dtype=float)
        goal = np.asarray(status.get('goal'), dtype=float)
    except (TypeError, ValueError):
        return False
    return (start.shape == (3,) and goal.shape == (3,)
            and np.array_equal(start, plan.path[0]) and np.array_equal(goal, plan.path[-1]))


def planner_verdict(plan, statuses, available):
    """
    Decide whether a Path is a verified planner output.

    A Path is used once the planner's ``succeeded`` status names it: the same number
    of poses and its ``path_stamp`` (``[sec, nanosec]``) is the Path's header stamp (a
    status without that field must have exactly the Path's first and last pose as
    ``start`` and ``goal``); the first terminal status after the Path that does not
    name it refuses it (the planner publishes a Path and then its status).

    Parameters
    ----------
    plan : Plan
        The Path.
    statuses : sequence of (int, dict)
        The planner statuses received, ``(index, status)`` oldest first.
    available : bool
        Whether the planner's status topic exists (without it nothing is checked).

    Returns
    -------
    Verdict
        ``ok``, ``refuse`` or ``wait``.

    """
    for _, status in reversed(statuses):
        if _describes(status, plan):
            goal = status.get('goal_id')
            return Verdict('ok', f'planner status succeeded (goal {goal})', goal)
    for index, status in statuses:
        if index > plan.status_index and status.get('state') in PLANNER_TERMINAL:
            said = status.get('reason') or status.get('code') or 'no reason'
            return Verdict('refuse', (
                f'the planner status after this path is {status.get("state")!r} ({said}, '
                f'goal {status.get("goal_id")}) and does not name it: not a verified '
                'planner output'))
    if not available:
        return Verdict('ok', 'planner status not available')
    return Verdict('wait')


def upload_decision(plan, build, refusal, running, stale=False):
    """
    Answer ``~/upload``: what to do and the service's message.

    Parameters
    ----------
    plan : Plan or None
        The latest Path.
    build : Build or None
        Its mission, when built.
    refusal : str
        Why its mission was refused ('' if it was not).
    running : tuple or None
        ``(plan number, uploading)`` of the running job, or None.
    stale : bool
        The plan had a mission, built for other settings or terrain than the current
        ones: it is built and verified again before the upload.

    Returns
    -------
    tuple of (str, str)
        ``('start', message)`` to start an upload job, ``('flag', message)`` to make
        the running build upload when it is done, or ``('refuse', message)``.

    """
    if running is not None and running[1]:
        return 'refuse', f'already uploading plan {running[0]}'
    if running is not None:
        return 'flag', f'upload of plan {running[0]} starts when its mission is built'
    if plan is None:
        return 'refuse', 'nothing to upload: no plan received'
    if build is None and stale and not refusal:
        return 'start', (f'upload of plan {plan.number} started (its mission is built again '
                         'for the current settings and terrain)')
    if build is None and refusal:
        return 'refuse', (refusal if refusal.startswith('not verified')
                          else f'nothing to upload: plan {plan.number} has no mission '
                               f'({refusal})')
    if build is None:
        return 'refuse', f'nothing to upload: plan {plan.number} has no mission'
    return 'start', f'upload of plan {plan.number} ({len(build.mission.items)} items) started'


def for_terrain(settings, terrain):
    """
    Return the settings a Path on ``terrain`` is verified with (the planner's).

    On an occupancy map the planner derives its clearances from the map's size for
    every parameter not set explicitly; the bridge derives the same
    (:data:`OCCUPANCY_DERIVED`), so it verifies what the planner verified.

    Parameters
    ----------
    settings : BridgeSettings
        The settings (``explicit`` names the parameters set explicitly).
    terrain : agwo_planner.ros.terrain_input.Terrain or None
        The terrain (``map_mode`` is how its map was read).

    Returns
    -------
    BridgeSettings
        ``settings`` itself, or with the derived values in ``planner``.

    """
    if terrain is None or terrain.map_mode != 'occupancy':
        return settings
    dem = terrain.source.dem
    ny, nx = dem.shape
    derived = {k: v for k, v in occupancy_defaults(max((nx - 1) * dem.dx, (ny - 1) * dem.dy))
               .items() if k in OCCUPANCY_DERIVED and k not in settings.explicit}
    if not derived:
        return settings
    return dataclasses.replace(settings, planner=settings.planner.replace(**derived))


def flight_model(terrain, settings, top_z):
    """
    Return the FlightModel of the terrain with the bridge's verification settings.

    Parameters
    ----------
    terrain : agwo_planner.ros.terrain_input.Terrain
        The assembled terrain (``env`` without walls, ``blocked`` cells or None).
    settings : BridgeSettings
        ``planner`` (``d_t_min``, ``d_t_max``, limits, weights, ceiling), envelope and
        cost tolerance.
    top_z : float
        Highest altitude of the dense path; blocked cells become walls high enough
        that no leg at or below it can pass them.

    Returns
    -------
    FlightModel
        The checks.

    """
    config = settings.planner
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


def resolve_origin(settings, terrain):
    """
    Return the geodetic origin of the map frame and where it came from.

    Parameters
    ----------
    settings : BridgeSettings
        ``origin_source`` and the ``origin.*`` parameters.
    terrain : agwo_planner.ros.terrain_input.Terrain or None
        The terrain (its source's ``origin`` georeference and ``description``).

    Returns
    -------
    tuple of (GeoPoint, str)
        The origin and its source.

    Raises
    ------
    Refused
        Without any origin.

    """
    georef = None if terrain is None else terrain.source.origin
    source = settings.origin_source
    if source == 'parameters' or (source == 'auto' and settings.origin_explicit):
        return settings.origin, 'parameters origin.*'
    if georef is not None:
        return GeoPoint(*georef), f'georeference of {terrain.source.description}'
    if source == 'terrain':
        raise Refused("origin_source is 'terrain' but the terrain has no georeference")
    raise Refused('no geodetic origin: set origin.lat, origin.lon and origin.alt, or use a '
                  'georeferenced scenario_path / dem_path')


def home_altitude(settings, terrain, origin, start):
    """
    Return home's ground altitude AMSL before the vehicle reports, and its source.

    Parameters
    ----------
    settings : BridgeSettings
        ``home_alt_source`` and ``home_alt_m``.
    terrain : agwo_planner.ros.terrain_input.Terrain or None
        The terrain (its source's ``dem``, the raw ground).
    origin : GeoPoint
        The origin.
    start : array_like
        The Path's first pose.

    Returns
    -------
    tuple of (float, str)
        Altitude and source.

    """
    if settings.home_alt_source == 'parameter':
        return settings.home_alt_m, 'parameter home_alt_m'
    if settings.home_alt_source == 'auto' and terrain is not None:
        ground = float(terrain.source.dem.height(start[0], start[1]))
        if math.isfinite(ground):
            return origin.alt + ground, 'origin.alt + the terrain under the first pose'
    return origin.alt, "the origin's altitude"


def _verify(build, path, settings, *, home_xy, home_alt, home_latlon, home_source, rtl_alt):
    """Return the VerifiedMission of ``path`` for a home, or raise Refused."""
    try:
        return build_verified(
            path, build.model, build.origin, autopilot=settings.autopilot,
            alt_frame=settings.alt_frame, end_action=settings.end_action,
            home_xy=home_xy, home_alt_m=home_alt, home_latlon=home_latlon,
            home_source=home_source, max_home_offset_m=settings.max_home_offset_m,
            allow_home_offset=settings.allow_home_offset, speed_m_s=settings.speed_m_s,
            takeoff_alt_m=settings.takeoff_alt_m, max_items=settings.max_items,
            max_deviation_h_m=settings.max_deviation_h_m,
            max_deviation_v_m=settings.max_deviation_v_m,
            to_geodetic=build.to_geodetic, terrain_alt=build.terrain_alt,
            rtl_alt_m=rtl_alt, return_path=build.return_path)
    except MissionRefused as exc:
        raise Refused(f'not verified: {exc.reason}', verified=False, report=exc.report) \
            from None
    except ValueError as exc:
        raise Refused(f'cannot build the mission: {exc}') from None


def build_mission_for_plan(path, settings, terrain):
    """
    Build and verify the mission of a Path with its start as home.

    Parameters
    ----------
    path : numpy.ndarray
        The dense verified path ``(n, 3)``.
    settings : BridgeSettings
        The settings.
    terrain : agwo_planner.ros.terrain_input.Terrain or None
        The assembled terrain, or None without any terrain input.

    Returns
    -------
    Build
        The mission, verified unless there is no terrain and ``allow_unverified``.

    Raises
    ------
    Refused
        Without terrain (unless ``allow_unverified``), without an origin, when no
        return path is found or the mission or its flight fails verification.

    """
    if terrain is None and not settings.allow_unverified:
        raise Refused(NO_TERRAIN, verified=False)
    t0 = time.perf_counter()
    settings = for_terrain(settings, terrain)
    origin, origin_source = resolve_origin(settings, terrain)
    # a raster's map frame is a shifted projected CRS: convert exactly when the origin is
    # the raster's own; an origin from parameters means an ENU tangent plane
    to_geodetic = None
    if terrain is not None and origin_source.startswith('georeference'):
        to_geodetic = terrain.source.geodetic
    home_alt, home_source = home_altitude(settings, terrain, origin, path[0])
    info = {'origin': origin_source, 'home_alt': home_source,
            'terrain': 'none' if terrain is None else terrain.source.description}
    if terrain is None:
        end = EndAction.LAND if settings.end_action is EndAction.RETURN else settings.end_action
        try:
            mission = build_mission(
                path, origin, is_safe=lambda points: (True, 'unverified'),
                autopilot=settings.autopilot, alt_frame=settings.alt_frame,
                home_alt_m=home_alt, end_action=end, speed_m_s=settings.speed_m_s,
                takeoff_alt_m=settings.takeoff_alt_m, max_items=settings.max_items,
                max_deviation_h_m=settings.max_deviation_h_m,
                max_deviation_v_m=settings.max_deviation_v_m)
        except UnsafePathError as exc:
            raise Refused(f'not verified: {exc}', verified=False) from None
        except ValueError as exc:
            raise Refused(f'cannot build the mission: {exc}') from None
        info['build_s'] = time.perf_counter() - t0
        return Build(mission, False, None, None, origin, info=info)
    model = flight_model(terrain, settings, float(path[:, 2].max()))
    dem = terrain.source.dem
    back = None
    if settings.end_action is EndAction.RETURN:
        try:
            back = plan_return_path(model.env, path[-1], path[0], settings.planner)
        except MissionRefused as exc:
            raise Refused(f'not verified: {exc.reason}', verified=False) from None
    build = Build(None, True, None, model, origin, to_geodetic=to_geodetic,
                  terrain_alt=lambda xy: dem.height(xy[:, 0], xy[:, 1]), return_path=back)
    checked = _verify(build, path, settings, home_xy=path[0, :2], home_alt=home_alt,
                      home_latlon=None, home_source=home_source, rtl_alt=settings.rtl_alt_m)
    info['build_s'] = time.perf_counter() - t0
    return Build(checked.mission, True, checked.report(), model, origin, to_geodetic,
                 build.terrain_alt, back, info)


def for_vehicle(build, path, settings, state):
    """
    Rebuild and re-verify a mission with the vehicle's home and RTL altitude.

    Parameters
    ----------
    build : Build
        The verified mission built with the start as home.
    path : numpy.ndarray
        The Path.
    settings : BridgeSettings
        The settings.
    state : agwo_planner.mavlink.uploader.VehicleState
        What the vehicle reported (``home``, ``rtl_alt_m``, ``notes``).

    Returns
    -------
    agwo_planner.mavlink.flight.VerifiedMission
        The mission that may go to this vehicle.

    Raises
    ------
    Refused
        Without a home, without an RTL altitude for end action rtl, or when the flight
        from the vehicle's home fails verification.

    """
    if state.home is None:
        said = f' ({"; ".join(state.notes)})' if state.notes else ''
        raise Refused('the vehicle reports no home position yet (no position fix?): the '
                      'takeoff and the leg to the first waypoint cannot be verified; '
                      f'nothing uploaded{said}', verified=False)
    rtl = state.rtl_alt_m
    if settings.end_action is EndAction.RTL and rtl is None:
        raise Refused('end action rtl: the vehicle did not report its RTL altitude, so the '
                      'return leg cannot be verified; use end_action return or land',
                      verified=False)
    home_xy = geodetic_to_map_xy(state.home.lat, state.home.lon, build.origin,
                                 build.to_geodetic)
    return _verify(build, path, settings, home_xy=home_xy, home_alt=state.home.alt,
                   home_latlon=(state.home.lat, state.home.lon),
                   home_source="the vehicle's HOME_POSITION", rtl_alt=rtl)


class Link:
    """
    One pymavlink connection kept between uploads, with the autopilot it found.

    Parameters
    ----------
    connect : callable, optional
        ``connect(url) -> connection`` (default :func:`uploader.connect`).

    """

    def __init__(self, connect=uploader.connect):
        self._connect = connect
        #: Held for a whole upload: a preempted upload finishes cancelling on the vehicle
        #: before the next one uses the connection.
        self.lock = threading.Lock()
        self.conn = None
        self.key = None
        self.target = None
        self.closed = False

    def connect(self, settings, cancel_event):
        """
        Return ``(connection, target)``, connecting and waiting for a heartbeat if needed.

        Parameters
        ----------
        settings : BridgeSettings
            ``url``, target ids and ``heartbeat_timeout_s``.
        cancel_event : threading.Event
            Stops the heartbeat wait.

        Returns
        -------
        tuple
            The connection and the autopilot's Target.

        Raises
        ------
        agwo_planner.mavlink.uploader.MissionUploadError
            When the connection cannot be opened or no heartbeat arrives.

        """
        if self.conn is not None and self.key != settings.link_key:
            self.close()
        if self.conn is None:
            if self.closed:
                raise uploader.MissionCancelledError('node shutting down', phase='heartbeat',
                                                     result_name='CANCELLED')
            try:
                self.conn = self._connect(settings.url)
            except (OSError, ValueError) as exc:
                raise uploader.MissionUploadError(f'cannot open {settings.url}: {exc}',
                                                  phase='connect',
                                                  result_name='CONNECT_FAILED') from None
            self.key, self.target = settings.link_key, None
        else:
            for _ in range(DRAIN_LIMIT):        # messages that arrived between two uploads
                if self.conn.recv_match(blocking=False) is None:
                    break
        if self.target is None:
            self.target = uploader.wait_heartbeat(
                self.conn, target_system=settings.target_system,
                target_component=settings.target_component or 1,
                timeout_s=dict(settings.link)['heartbeat_timeout_s'], cancel_event=cancel_event)
        return self.conn, self.target

    def close(self, final=False):
        """
        Close the connection (the next upload reconnects, unless ``final``).

        Parameters
        ----------
        final : bool
            Refuse to reconnect afterwards (node shutting down).

        """
        conn, self.conn, self.target, self.key = self.conn, None, None, None
        self.closed = self.closed or final
        if conn is not None:
            try:
                conn.close()
            except OSError:
                pass


def upload(link, build, path, settings, cancel_event, progress=None):
    """
    Upload a built mission: read the vehicle, rebuild and re-verify, send, check.

    Parameters
    ----------
    link : Link
        The kept connection (closed on a failed transfer, so the next one reconnects).
    build : Build
        The mission built for the Path.
    path : numpy.ndarray
        The Path.
    settings : BridgeSettings
        The settings.
    cancel_event : threading.Event
        Cancels the transfer (the vehicle is told ``MAV_MISSION_OPERATION_CANCELLED``).
    progress : callable, optional
        ``progress(phase, message, mission, uploader.Progress or None)``.

    Returns
    -------
    tuple
        ``(mission, report, UploadResult)``: what went to the vehicle.

    Raises
    ------
    Refused
        When the vehicle's home or the flight from it does not verify (nothing sent).
    agwo_planner.mavlink.uploader.MissionUploadError
        When the transfer fails or is cancelled (nothing reported as uploaded).

    """
    def tell(phase, message, mission, detail=None):
        if progress is not None:
            progress(phase, message, mission, detail)

    mission, report = build.mission, build.report
    timing = dict(settings.link)
    with link.lock:
        if cancel_event.is_set():
            raise uploader.MissionCancelledError('cancelled before the upload', phase='connect',
                                                 result_name='CANCELLED')
        tell('connect', f'connecting to {settings.url}', mission)
        try:
            conn, target = link.connect(settings, cancel_event)
            if build.verified:
                state = uploader.read_vehicle_state(
                    conn, target=target, autopilot=settings.autopilot.value,
                    timeout_s=timing['timeout_s'], retries=timing['retries'],
                    cancel_event=cancel_event)
                verified = for_vehicle(build, path, settings, state)
                mission, report = verified.mission, verified.report()
            result = uploader.upload_mission(
                conn, mission, target=target, clear=settings.clear_first,
                verify=settings.verify_download, start=settings.set_current_and_start,
                target_system=settings.target_system,
                target_component=settings.target_component,
                progress=lambda p: tell(p.phase, p.message, mission, p),
                cancel_event=cancel_event, **timing)
        except (uploader.MissionCancelledError, Refused):
            raise                           # the link stays usable
        except Exception:                   # noqa: B902 - reconnect next time, then re-raise
            link.close()
            raise
        link.target = result.target
    return mission, report, result


def outcome(exc):
    """
    Return ``(state, fields)`` of a job that raised ``exc``.

    Parameters
    ----------
    exc : BaseException
        What the build or upload raised.

    Returns
    -------
    tuple of (str, dict)
        ``failed`` (with ``refused`` for a refusal) or ``cancelled`` and the status
        fields (``reason``, ``result_name``, ``phase``, ``seq``, ``verified``).

    """
    if isinstance(exc, Refused):
        return FAILED, {'reason': str(exc), 'refused': True, 'verified': exc.verified}
    if isinstance(exc, uploader.MissionCancelledError):
        return CANCELLED, {'reason': str(exc), 'result_name': exc.result_name,
                           'phase': exc.phase}
    if isinstance(exc, uploader.MissionUploadError):
        return FAILED, {'reason': f'{exc.phase} failed ({exc.result_name}): {exc}',
                        'result_name': exc.result_name, 'seq': exc.seq, 'phase': exc.phase}
    return FAILED, {'reason': f'internal error: {exc!r}', 'result_name': 'INTERNAL_ERROR'}


def number(value):
    """
    Return a float for JSON, None for None and non-finite values.

    Parameters
    ----------
    value : float or None
        The value.

    Returns
    -------
    float or None
        The JSON-safe value.

    """
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def status_report(report):
    """
    Return the deviation, crash probability, cost and flight parts of a report.

    Parameters
    ----------
    report : dict or None
        :meth:`VerifiedMission.report` (or a refusal's partial report).

    Returns
    -------
    dict or None
        The ``verification`` of the status.

    """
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


def status_message(state, reason, *, settings, plan=None, mission=None, report=None,
                   verified=None, result=None, stamp=0.0, **fields):
    """
    Return the ``~/status`` JSON dict.

    Parameters
    ----------
    state : str
        One of the states.
    reason : str
        Why / what.
    settings : BridgeSettings or None
        The settings (None when the parameters were refused).
    plan : Plan, optional
        The Path the status is about.
    mission : Mission, optional
        Its mission.
    report : dict, optional
        Its verification report.
    verified : bool, optional
        Whether the mission was verified.
    result : UploadResult, optional
        The upload's result.
    stamp : float
        Time in seconds.
    **fields
        ``note``, ``result_name``, ``seq``, ``phase``, ``done``, ``total``, ``retries``,
        ``duration_s``, ``latency_s``, ``goal_id``.

    Returns
    -------
    dict
        The status.

    """
    status = {
        'state': state, 'reason': reason, 'plan_id': None if plan is None else plan.number,
        'goal_id': fields.get('goal_id'),
        'items': 0 if mission is None else len(mission.items),
        'waypoints': 0 if mission is None else len(mission.waypoints),
        'path_points': None if plan is None else len(plan.path),
        'verified': verified, 'result_name': fields.get('result_name', ''),
        'seq': fields.get('seq'), 'phase': fields.get('phase', ''),
        'done': fields.get('done'), 'total': fields.get('total'),
        'retries': fields.get('retries'), 'duration_s': number(fields.get('duration_s')),
        'latency_s': number(fields.get('latency_s')),
        'autopilot': None if settings is None else settings.autopilot.value,
        'alt_frame': None if settings is None else settings.alt_frame.value,
        'url': None if settings is None else settings.url,
        'home': None if mission is None else [mission.home.lat, mission.home.lon,
                                              mission.home.alt],
        'note': fields.get('note', ''), 'stamp': stamp,
        'end_action': None if settings is None else settings.end_action.value,
        'verification': status_report(report)}
    if result is not None:
        t = result.target
        status['vehicle'] = {'system': t.system, 'component': t.component,
                             'autopilot': t.autopilot_name}
        status['retries'] = result.upload.retries
        status['upload_s'] = number(result.upload.duration_s)
        status['download_s'] = (None if result.download is None else
                                number(result.download.duration_s))
        status['downloaded'] = None if result.downloaded is None else len(result.downloaded)
    return status


def diagnostic_level(status, config_error):
    """
    Return the diagnostic level name of the last status: ``OK``, ``WARN`` or ``ERROR``.

    Parameters
    ----------
    status : dict
        The last status.
    config_error : str
        Why the configuration failed ('' if it did not).

    Returns
    -------
    str
        ``ERROR`` for a configuration error or a failure, ``WARN`` for a cancellation or
        an unverified mission, else ``OK``.

    """
    state = status.get('state', IDLE)
    if config_error or state == FAILED:
        return 'ERROR'
    if state == CANCELLED or (status.get('verified') is False and status.get('items')
                              and state in (UPLOADING, UPLOADED, IDLE)):
        return 'WARN'
    return 'OK'
