# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
One planning job of the planner node as pure functions over typed requests (no rclpy).

The node turns a goal (topic ``goal_pose`` or service ``~/get_plan``) into a frozen
:class:`PlanRequest` (goal, start, settings and a :class:`TerrainInputs` snapshot,
all captured on the executor thread); :func:`execute` runs in the worker thread and
returns a :class:`PlanOutcome`; :func:`judge` decides, on the executor, what the
outcome means (publish, fail, cancelled, re-check on newer terrain), and
:func:`status_record` builds the ``~/status`` JSON.  Like nav2's planner_server,
the node only orchestrates: the map lives in :mod:`.terrain_input`, the planning in
:func:`agwo_planner.planning.planner.plan`.
"""

from dataclasses import dataclass, replace
import math
import time
from typing import Callable, Optional

from agwo_planner.codes import Code, JobState
from agwo_planner.env.model import Environment
from agwo_planner.planning.planner import plan, PlannerConfig, PlanResult
from agwo_planner.planning.verify import verify_path
from agwo_planner.ros.conversions import decimate_path, wall_height
from agwo_planner.ros.params import for_terrain, NodeSettings
from agwo_planner.ros.terrain_input import TerrainInputs
import numpy as np

#: Largest accepted |altitude| of a goal or start in metres (1000 km, far above any UAV):
#: the planner samples the path densely, so its memory grows with the altitude.
MAX_ABS_ALTITUDE_M = 1.0e6


@dataclass(frozen=True)
class StartInput:
    """
    A start position from a topic or a request.

    Attributes
    ----------
    xyz : tuple of float
        Position (z = 0: ``default_altitude_agl_m`` above the terrain, except odometry).
    frame_id : str
        Its frame.
    source : str
        ``start_pose``, ``odom`` or ``get_plan``.

    """

    xyz: tuple
    frame_id: str
    source: str


@dataclass(frozen=True)
class Goal:
    """
    A goal as the node received it.

    Attributes
    ----------
    number : int
        The goal id the node gave it (1, 2, ... per node), named in every status.
    xyz : tuple of float
        Position; z = 0 means ``default_altitude_agl_m`` above the terrain.
    frame_id : str
        Its frame.
    received : float
        ``time.monotonic()`` at arrival.
    source : str
        ``goal_pose`` or ``get_plan``.
    tolerance : float
        ``GetPlan`` tolerance: an occupied goal may move this far in x/y (metres).
    start : StartInput or None
        The request's own start (``GetPlan.start``), replacing the current start.

    """

    number: int
    xyz: tuple
    frame_id: str
    received: float
    source: str = 'goal_pose'
    tolerance: float = 0.0
    start: Optional[StartInput] = None


@dataclass(frozen=True)
class Candidate:
    """
    A verified plan to re-check on newer terrain.

    Attributes
    ----------
    result : PlanResult
        The plan.
    points : numpy.ndarray
        The published poses ``(m, 3)``.

    """

    result: PlanResult
    points: np.ndarray


@dataclass(frozen=True)
class PlanRequest:
    """
    Everything a worker needs, captured on the executor thread.

    Attributes
    ----------
    goal : Goal
        The goal.
    trigger : str
        ``goal``, ``get_plan``, ``replan`` or ``map_update``.
    settings : NodeSettings
        The node's settings at the request.
    terrain : TerrainInputs
        The terrain snapshot.
    start : StartInput or None
        The latest ``start_pose``/``odom`` (a ``goal.start`` wins over it), or None.
    warm_start : numpy.ndarray or None
        A previous path to seed the population with.
    candidate : Candidate or None
        Set for a check job: verify this plan first, replan only if it fails.
    publish_if_safe : bool
        A check job whose candidate has not been published yet.

    """

    goal: Goal
    trigger: str
    settings: NodeSettings
    terrain: TerrainInputs
    start: Optional[StartInput] = None
    warm_start: Optional[np.ndarray] = None
    candidate: Optional[Candidate] = None
    publish_if_safe: bool = False

    @property
    def kind(self):
        """Return ``check`` for a re-verification job, else ``plan``."""
        return 'plan' if self.candidate is None else 'check'


@dataclass(frozen=True)
class PlanOutcome:
    """
    What a worker produced.

    Attributes
    ----------
    result : PlanResult
        The plan, or why there is none (``result.code`` from :class:`Code`).
    start, goal : numpy.ndarray or None
        The resolved endpoints (goal possibly moved within the tolerance).
    env : Environment or None
        The environment planned on (walls raised).
    config : PlannerConfig or None
        The effective planner settings.
    settings : NodeSettings or None
        The effective node settings (map-derived defaults applied).
    ceiling : float or None
        The wall height of blocked cells (None without blocked cells).
    points : numpy.ndarray or None
        The verified poses to publish (None: nothing to publish).
    still_safe : bool
        A check job whose candidate passed on the newer terrain.
    map_mode : str or None
        How the map was read.
    terrain : str
        Description of the terrain.

    """

    result: PlanResult
    start: Optional[np.ndarray] = None
    goal: Optional[np.ndarray] = None
    env: Optional[Environment] = None
    config: Optional[PlannerConfig] = None
    settings: Optional[NodeSettings] = None
    ceiling: Optional[float] = None
    points: Optional[np.ndarray] = None
    still_safe: bool = False
    map_mode: Optional[str] = None
    terrain: str = ''


def _failure(code, reason, t0, where=None, **fields):
    result = PlanResult(False, code, reason, where, runtime_s=time.perf_counter() - t0)
    return PlanOutcome(result=result, **fields)


def check_point(xyz, frame_id, settings, role):
    """
    Return None if a goal or start is usable, else ``(code, reason)``.

    Parameters
    ----------
    xyz : sequence of float
        Position.
    frame_id : str
        Its frame (must be the planning frame: no tf2).
    settings : NodeSettings
        The settings (``frame_id``).
    role : str
        ``goal`` or the start's source (``start_pose``, ``odom``, ``get_plan``).

    Returns
    -------
    tuple or None
        ``(Code, reason)`` on a problem.

    """
    invalid = Code.INVALID_GOAL if role == 'goal' else Code.INVALID_START
    if frame_id != settings.frame_id:
        return Code.TF_ERROR, (f'{role} frame {frame_id!r} is not the planning frame '
                               f'{settings.frame_id!r} (no tf2: send it in that frame)')
    point = np.asarray(xyz, dtype=float)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        return invalid, f'{role} position must be finite, got {point.tolist()}'
    if abs(point[2]) > MAX_ABS_ALTITUDE_M:
        return invalid, f'{role} altitude {point[2]:.6g} m is beyond +-{MAX_ABS_ALTITUDE_M:g} m'
    return None


def with_default_altitude(point, env, agl):
    """
    Return ``point`` with z = 0 replaced by ``agl`` above the terrain cell.

    Parameters
    ----------
    point : sequence of float
        ``(x, y, z)``.
    env : Environment
        The environment.
    agl : float
        Height above the highest terrain node of the cell in metres.

    Returns
    -------
    numpy.ndarray
        A new point.

    """
    point = np.array(point, dtype=float)
    if point[2] == 0.0 and bool(env.terrain.contains(point[0], point[1])):
        point[2] = env.altitude_above_terrain(point[0], point[1], agl)
    return point


def resolve_start(request, env, settings):
    """
    Return ``(start, None)`` or ``(None, (code, reason))``.

    Parameters
    ----------
    request : PlanRequest
        The request (its start and the scenario's).
    env : Environment
        The environment (for the default altitude).
    settings : NodeSettings
        Effective settings (``start_source``, ``start``, ``default_altitude_agl_m``).

    Returns
    -------
    tuple
        The start ``(3,)`` or the problem.

    """
    source = settings.start_source
    msg = request.goal.start or request.start
    file_in = request.terrain.file
    scenario_start = None if file_in is None else file_in.start
    if msg is not None and msg.source == 'get_plan':
        source = 'topic'                  # a request's own start always wins
    if source == 'topic' or (source == 'auto' and msg is not None):
        if msg is None:
            return None, (Code.NO_START, "start_source is 'topic' but no start_pose or odom "
                          'has been received')
        problem = check_point(msg.xyz, msg.frame_id, settings, msg.source)
        if problem is not None:
            return None, problem
        if msg.source == 'odom':
            return np.asarray(msg.xyz, dtype=float), None
        return with_default_altitude(msg.xyz, env, settings.default_altitude_agl_m), None
    if source == 'scenario' or (source == 'auto' and scenario_start is not None):
        if scenario_start is None:
            return None, (Code.NO_START, 'the scenario has no start')
        return np.asarray(scenario_start, dtype=float), None
    return with_default_altitude(settings.start, env, settings.default_altitude_agl_m), None


def _free_cells(grid, blocked):
    """Return the bool mask of cells none of whose four nodes is blocked."""
    return ~(blocked[:-1, :-1] | blocked[1:, :-1] | blocked[:-1, 1:] | blocked[1:, 1:])


def touches_blocked(grid, blocked, point):
    """
    Return True if the terrain cell of ``point`` has a blocked node.

    Parameters
    ----------
    grid : Grid
        The DEM the mask belongs to.
    blocked : numpy.ndarray
        bool mask of ``grid.shape``.
    point : sequence of float
        ``(x, y, ...)``; outside the grid is False (the planner reports it).

    Returns
    -------
    bool
        Whether the cell is (next to) a blocked node.

    """
    x, y = float(point[0]), float(point[1])
    if not bool(grid.contains(x, y)):
        return False
    ny, nx = grid.shape
    i = min(max(int(math.floor((x - grid.x0) / grid.dx)), 0), nx - 2)
    j = min(max(int(math.floor((y - grid.y0) / grid.dy)), 0), ny - 2)
    return bool(blocked[j:j + 2, i:i + 2].any())


def relax_goal(grid, blocked, point, tolerance):
    """
    Return the nearest free cell centre within ``tolerance`` of a blocked goal.

    Parameters
    ----------
    grid : Grid
        The DEM of the mask.
    blocked : numpy.ndarray
        bool node mask.
    point : numpy.ndarray
        The goal ``(x, y, z)``.
    tolerance : float
        Largest x/y move in metres (``nav_msgs/srv/GetPlan`` tolerance).

    Returns
    -------
    numpy.ndarray or None
        The moved goal (same z), or None if no free cell is that close.

    """
    if not tolerance > 0.0:
        return None
    free = _free_cells(grid, blocked)
    cx = grid.x0 + grid.dx * (np.arange(free.shape[1]) + 0.5)
    cy = grid.y0 + grid.dy * (np.arange(free.shape[0]) + 0.5)
    dist = np.hypot(cx[None, :] - point[0], cy[:, None] - point[1])
    dist[~free] = np.inf
    j, i = np.unravel_index(int(np.argmin(dist)), dist.shape)
    if not dist[j, i] <= tolerance:
        return None
    return np.array([cx[i], cy[j], point[2]], dtype=float)


def publishable_points(env, result, config, settings):
    """
    Return ``(points, None)`` to publish for a verified plan, or ``(None, reason)``.

    The points are vertices of the verified dense path about ``path_spacing_m`` apart
    (default one terrain cell), at most ``max_path_poses``; the decimated polyline is
    verified with the plan's settings and, if a chord fails, the spacing is halved
    until the pose cap is reached.

    Parameters
    ----------
    env : Environment
        The environment the plan was verified on.
    result : PlanResult
        The successful plan.
    config : PlannerConfig
        Its settings.
    settings : NodeSettings
        ``path_spacing_m`` and ``max_path_poses``.

    Returns
    -------
    tuple
        ``(points, None)`` or ``(None, reason)``.

    """
    dense = np.asarray(result.path, dtype=float)
    cap = settings.max_path_poses
    spacing = settings.path_spacing_m or env.terrain.cell_size
    length = float(np.linalg.norm(np.diff(dense, axis=0), axis=1).sum())
    most = min(cap, len(dense))

    def verified(keep):
        return verify_path(env, dense[keep], d_t_min=config.d_t_min, limits=config.limits,
                           turn_vertices=result.waypoints)

    while True:
        keep = decimate_path(dense, spacing, cap)
        report = verified(keep)
        if report.ok:
            return dense[keep], None
        if len(keep) >= most or length / spacing + 1.0 >= most:
            break
        spacing *= 0.5
    if most == len(dense) and len(keep) < most:     # every vertex of the dense path
        keep = np.arange(len(dense))
        report = verified(keep)
        if report.ok:
            return dense, None
    return None, (f'the verified path ({len(dense)} samples, {length:.0f} m) cannot be '
                  f'published in at most max_path_poses = {cap} poses: the decimated '
                  f'polyline fails verification ({report.reason})')


def _extent(grid):
    """Return the longer side of the area the grid's cells cover (nodes = cell centres)."""
    ny, nx = grid.shape
    return max(nx * grid.dx, ny * grid.dy)


def execute(request, cache, cancelled, *, callback=None,
            replanning: Optional[Callable[[str], None]] = None):
    """
    Run one job: terrain, checks, plan (or re-check), publishable poses.

    Parameters
    ----------
    request : PlanRequest
        The job.
    cache : agwo_planner.ros.terrain_input.TerrainCache
        Shared terrain cache.
    cancelled : threading.Event
        Set when the job is cancelled or preempted (checked by the optimizer).
    callback : callable, optional
        Optimizer progress callback ``callback(intermediate)``.
    replanning : callable, optional
        Called with the reason when a check job's candidate fails and it replans.

    Returns
    -------
    PlanOutcome
        The outcome; ``result.code`` is a :class:`Code`.

    """
    t0 = time.perf_counter()
    settings = request.settings
    goal = np.asarray(request.goal.xyz, dtype=float)
    problem = check_point(goal, request.goal.frame_id, settings, 'goal')
    if problem is not None:
        return _failure(*problem, t0)
    try:
        terrain, key = cache.terrain(request.terrain, settings, cancelled)
    except ValueError as exc:
        return _failure(Code.INVALID_MAP, str(exc), t0)
    if key is None:
        return _failure(Code.CANCELLED, 'plan cancelled', t0)
    if terrain is None:
        return _failure(Code.NO_MAP, 'no map yet: publish a nav_msgs/OccupancyGrid on map, an '
                        'elevation image with elevation.resolution, or set dem_path or '
                        'scenario_path', t0)
    common = {'map_mode': terrain.map_mode, 'terrain': terrain.source.description}
    try:
        settings = for_terrain(settings, terrain.map_mode, _extent(terrain.source.dem))
    except ValueError as exc:
        return _failure(Code.INVALID_PARAMETERS, str(exc), t0, **common)
    env = terrain.env
    common['settings'] = settings
    start, problem = resolve_start(request, env, settings)
    if problem is not None:
        return _failure(*problem, t0, **common)
    goal = with_default_altitude(goal, env, settings.default_altitude_agl_m)
    config = settings.planner
    blocked = terrain.blocked
    dem = terrain.source.dem
    if blocked is not None and touches_blocked(dem, blocked, goal):
        moved = relax_goal(dem, blocked, goal, request.goal.tolerance)
        if moved is not None:
            goal = moved
    for role, point in (('start', start), ('goal', goal)):
        if blocked is not None and touches_blocked(dem, blocked, point):
            return _failure(Code.endpoint(role, 'OCCUPIED'), f'{role} ({point[0]:.1f}, '
                            f'{point[1]:.1f}) is in or next to a map cell that is unknown or '
                            'occupied', t0, tuple(point), start=start, goal=goal, **common)
    ceiling = None
    if blocked is not None and blocked.any():
        ceiling = wall_height(env, d_t_max=config.d_t_max, z_margin_m=config.z_margin_m,
                              ceiling_m=config.ceiling_m, altitudes=(start[2], goal[2]))
        try:
            config = config.replace(ceiling_m=ceiling)
        except ValueError as exc:
            return _failure(Code.INVALID_MAP, f'cannot raise the blocked cells to a wall: '
                            f'{exc}', t0, **common)
        env = cache.walled(key, terrain, ceiling)
    common.update(start=start, goal=goal, env=env, config=config, ceiling=ceiling)
    candidate = request.candidate
    if candidate is not None:
        report = verify_path(env, candidate.points, d_t_min=config.d_t_min,
                             limits=config.limits, turn_vertices=candidate.result.waypoints)
        if report.ok:
            return PlanOutcome(result=candidate.result, points=candidate.points,
                               still_safe=True, **common)
        if replanning is not None:
            replanning(report.reason)
    try:
        result = plan(env, start, goal, config, stop_event=cancelled,
                      warm_start=request.warm_start, callback=callback)
    except ValueError as exc:       # a stated limit (limits.check_plan_request), before work
        return _failure(Code.INVALID_PARAMETERS, f'plan refused: {exc}', t0, **common)
    if not (result.success and len(result.path) >= 2) or cancelled.is_set():
        return PlanOutcome(result=result, **common)
    points, problem = publishable_points(env, result, config, settings)
    if problem is not None:
        return PlanOutcome(result=replace(result, success=False, code=Code.PATH_TOO_LONG,
                                          reason=problem), **common)
    return PlanOutcome(result=result, points=points, **common)


@dataclass(frozen=True)
class Verdict:
    """
    What a finished job means for the node.

    Attributes
    ----------
    action : str
        ``still_safe`` (nothing new to publish), ``recheck`` (verify on the newer
        terrain first), ``cancelled``, ``publish`` or ``failed``.
    state : JobState
        The status state to report.
    code : Code
        The result code.
    reason : str
        Why (empty on success).

    """

    action: str
    state: JobState
    code: Code
    reason: str


def judge(outcome, *, cancelled, terrain_changed, publish_if_safe):
    """
    Decide what a finished job's outcome means.

    Parameters
    ----------
    outcome : PlanOutcome
        The outcome.
    cancelled : bool
        The job was cancelled or preempted.
    terrain_changed : bool
        The terrain inputs are newer than the job's snapshot.
    publish_if_safe : bool
        The job re-checked a plan that has not been published yet.

    Returns
    -------
    Verdict
        The decision.

    """
    result = outcome.result
    if outcome.still_safe and not publish_if_safe:
        return Verdict('still_safe', JobState.SUCCEEDED, Code.OK,
                       'map updated; current path still verified')
    if cancelled or result.code == Code.CANCELLED:
        return Verdict('cancelled', JobState.CANCELLED, Code.CANCELLED, 'plan cancelled')
    if result.success and outcome.points is not None:
        if terrain_changed:
            return Verdict('recheck', JobState.PLANNING, Code.OK,
                           'the terrain changed during the plan; verifying the result on '
                           'the new terrain')
        return Verdict('publish', JobState.SUCCEEDED, Code.OK, '')
    code = Code(result.code) if not result.success else Code.VERIFICATION_FAILED
    return Verdict('failed', JobState.FAILED, code,
                   result.reason or 'the path failed the final verification')


def _number(value):
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _vector(v):
    return None if v is None else [_number(x) for x in np.asarray(v, dtype=float)]


def status_record(state, code, reason, *, stamp, goal=None, trigger=None, warm_start=None,
                  outcome=None, preempted=None, goal_xyz=None, path_stamp=None):
    """
    Return the ``~/status`` JSON object of a state change.

    Parameters
    ----------
    state : JobState
        The state.
    code : Code or str
        The result code (``''`` while planning or idle).
    reason : str
        Why.
    stamp : float
        ROS time in seconds.
    goal : Goal, optional
        The goal it concerns (its ``number`` becomes ``goal_id``).
    trigger : str, optional
        What started the job.
    warm_start : bool, optional
        Whether the job was warm-started.
    outcome : PlanOutcome, optional
        A finished job's outcome (cost, runtime, poses ...).
    preempted : int, optional
        The goal id this job preempted.
    goal_xyz : sequence of float, optional
        The goal position to report (default: the outcome's or the goal's).
    path_stamp : tuple of int, optional
        ``(sec, nanosec)`` of the published Path's header stamp: a topic client
        matches the Path to this status (and so to its goal id) exactly.

    Returns
    -------
    dict
        JSON-ready values.

    """
    code = Code(code) if code else code
    if goal_xyz is None and outcome is not None and outcome.goal is not None:
        goal_xyz = outcome.goal
    if goal_xyz is None and goal is not None:
        goal_xyz = goal.xyz
    status = {'state': str(state), 'code': str(code), 'nav2_error_code':
              code.nav2 if isinstance(code, Code) else None, 'reason': reason,
              'goal_id': None if goal is None else goal.number,
              'goal_source': None if goal is None else goal.source,
              'goal': _vector(goal_xyz),
              'start': _vector(None if outcome is None else outcome.start),
              'cost': None, 'runtime_s': None, 'trigger': trigger, 'warm_start': warm_start,
              'preempted_goal_id': preempted, 'stamp': stamp,
              'path_stamp': None if path_stamp is None else [int(v) for v in path_stamp]}
    if outcome is not None:
        result = outcome.result
        if result.success and len(result.path) >= 2:
            status.update(start=_vector(result.path[0]), goal=_vector(result.path[-1]))
        status.update(cost=_number(result.cost.get('total')),
                      cost_terms={k: _number(v) for k, v in result.cost.items()},
                      runtime_s=_number(result.runtime_s), length_m=_number(result.length_m),
                      min_clearance_m=_number(result.min_clearance_m), nit=result.nit,
                      nfev=result.nfev, algorithm=result.algorithm, seed=result.seed,
                      poses=0 if outcome.points is None else len(outcome.points),
                      map_mode=outcome.map_mode)
        if result.where is not None:
            status['where'] = _vector(result.where)
    return status
