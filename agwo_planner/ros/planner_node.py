# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ``planner_node`` executable: a managed ROS 2 node wrapping the AGWO planner.

Inputs: ``map`` (nav_msgs/OccupancyGrid, reliable + transient local), ``elevation``
(sensor_msgs/Image 32FC1), ``goal_pose``/``start_pose`` (geometry_msgs/PoseStamped),
``odom`` (nav_msgs/Odometry), or a DEM / scenario file named by a parameter.
Outputs: ``plan`` (nav_msgs/Path, only verified paths), ``~/markers``
(visualization_msgs/MarkerArray), ``~/status`` (std_msgs/String holding JSON,
reliable, transient local, depth :data:`STATUS_DEPTH`), ``/diagnostics``
(diagnostic_msgs/DiagnosticArray).  Services: ``~/get_plan`` (nav_msgs/srv/GetPlan),
``~/replan`` and ``~/cancel`` (std_srvs/Trigger).  Parameters: :mod:`.params`.

Like nav2's planner_server, the node only orchestrates: the terrain lives in
:mod:`.terrain_input` (:class:`TerrainStore` / :class:`TerrainCache`), one job is
the pure :func:`.plan_job.execute` over a frozen :class:`PlanRequest`, the threads
are :class:`.jobs.JobRunner`'s, and codes come from :mod:`agwo_planner.codes`.

Goals and preemption: every goal gets a number (``goal_id``, 1, 2, ... per node)
named in each status of it.  A new goal -- ``goal_pose`` or a ``~/get_plan``
request -- preempts the running plan at once (as nav2 preempts a goal): the
preempted goal gets a ``cancelled`` status with code ``CANCELLED``, and a preempted
``~/get_plan`` request is answered with an empty Path.  ``~/get_plan`` answers with
the verified Path (the one also published on ``plan``) or an empty Path, the failure
code being in the ``~/status`` of its goal and in the log; an empty
``start.header.frame_id`` means the current start (``start_source``).  Its
``tolerance`` lets an occupied goal move to the nearest free cell that close.  The
service callback is a coroutine in its own reentrant callback group: it awaits a
future that the executor-side result handler completes, so no executor thread
waits while a plan runs.

Threading: every plan runs in its own worker thread with a cancel event checked by
the optimizer every iteration; the worker builds the environment (once per input
version), plans, decimates and re-verifies the path and builds the messages, then
wakes a guard condition whose callback (in the same mutually exclusive group as the
input callbacks) only publishes.  The diagnostics timer has its own group; the
worker releases the GIL every half millisecond so that the executor threads do not
wait for the interpreter's 5 ms switch interval at every hand-over.

Map updates: an identical map is ignored.  A new map (or image) while idle re-verifies
the current path and replans (warm-started) only if it is unsafe; a plan running
when the terrain changes finishes and is re-verified on the newest terrain before
anything is published.  So only paths verified on the newest terrain are published.

Maps: ``map_mode: auto`` (default) reads map_server's occupancy grids (only -1, 0 and
occupied values) as occupancy on flat ground and derives metre-scale altitudes and
clearances from the map size for every such parameter not set explicitly
(:func:`.params.for_terrain`); other grids are elevation.

Lifecycle: a ``rclpy.lifecycle.LifecycleNode``; with ``autostart`` (default) it
configures and activates itself.
"""

import collections
from dataclasses import dataclass
import json
import math
import os
import threading
import time
from typing import Optional

from agwo_planner.codes import Code, JobState
from agwo_planner.env.model import Environment, Grid
from agwo_planner.planning.planner import plan, PlannerConfig, PlanResult
from agwo_planner.ros.conversions import (diagnostic_status, image_to_array, markers_msg,
                                          occupancy_grid_values, path_to_msg, pose_to_xyz)
from agwo_planner.ros.jobs import DONE, JobRunner
from agwo_planner.ros.params import (declare_parameters, parameter_values,
                                     planner_options_to_parameters, settings_from_parameters,
                                     SPECS, validation_result)
from agwo_planner.ros.plan_job import (Candidate, execute, Goal, judge, PlanOutcome,
                                       PlanRequest, StartInput, status_record)
from agwo_planner.ros.runtime import ManagedNode, spin_until_shutdown
from agwo_planner.ros.terrain_input import (raster_source, scenario_source, TerrainCache,
                                            TerrainStore)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from nav_msgs.srv import GetPlan
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from rclpy.task import Future
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

#: Default node name (config/planner.yaml applies to any name: ``/**``).
NODE_NAME = 'agwo_planner'

#: How long shutdown waits for a worker thread to notice its cancel event.
JOIN_TIMEOUT_S = 5.0
#: Period of the throttled progress log line while planning.
PROGRESS_LOG_PERIOD_S = 2.0
#: Longest stretch of optimizer iterations between two voluntary GIL releases.
YIELD_PERIOD_S = 0.0005
#: Statuses kept in :attr:`PlannerNode.recent_statuses`.
STATUS_HISTORY = 64
#: Statuses the ``~/status`` topic keeps for (late-joining) subscribers.
STATUS_DEPTH = 20

LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: ``~/status``: reliable and transient local with a history, so that a subscriber whose
#: reader depth is at least this sees every state (a preempted goal's 'cancelled' too).
STATUS_QOS = QoSProfile(depth=STATUS_DEPTH, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass(frozen=True)
class Messages:
    """
    The messages of a finished job, built by the worker.

    Attributes
    ----------
    path : nav_msgs.msg.Path or None
        The verified Path (None: nothing to publish).
    markers : visualization_msgs.msg.MarkerArray or None
        Markers with the path.
    markers_empty : visualization_msgs.msg.MarkerArray or None
        Markers without a path (after a failure).

    """

    path: Optional[Path] = None
    markers: Optional[MarkerArray] = None
    markers_empty: Optional[MarkerArray] = None


class _Progress:
    """The optimizer callback of one job: iteration count, log line, GIL release."""

    def __init__(self, job, logger):
        self.job = job
        self.logger = logger
        self.nit = 0
        self.best = math.nan
        self._log_at = time.monotonic() + PROGRESS_LOG_PERIOD_S
        self._yield_at = 0.0

    def __call__(self, intermediate):
        self.nit = int(intermediate.nit)
        self.best = float(intermediate.fun)
        now = time.monotonic()
        if now >= self._log_at:
            self._log_at = now + PROGRESS_LOG_PERIOD_S
            self.logger.info(f'goal {self.job.request.goal.number}: iteration {self.nit}, '
                             f'best cost {self.best:.4g}')
        if now >= self._yield_at:
            # Release the GIL and the CPU: the optimizer loop is mostly Python, and an
            # executor callback needs many GIL hand-overs, each otherwise waiting for the
            # 5 ms switch interval (measured: timer gaps 290 ms -> 60 ms at 20 Hz).
            self._yield_at = now + YIELD_PERIOD_S
            os.sched_yield()


class PlannerNode(ManagedNode):
    """
    Managed planner node: map and goal in, verified nav_msgs/Path out.

    Parameters
    ----------
    node_name : str
        Node name (default ``agwo_planner``).
    **kwargs
        Passed to :class:`rclpy.lifecycle.LifecycleNode` (``context``,
        ``parameter_overrides``, ``namespace`` ...).

    """

    def __init__(self, node_name=NODE_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        self._lock = threading.RLock()
        values = declare_parameters(self)
        # Explicit: given a value other than the default (command line, params file,
        # overrides) or set at run time; map-derived defaults never replace those.  A params
        # file that lists the defaults (config/planner.yaml) leaves them derivable.
        overrides = getattr(self, '_parameter_overrides', {}) or {}
        self._explicit = {name for name in SPECS
                          if name in overrides and values[name] != SPECS[name].default}
        self._settings = None
        self._config_error = ''
        try:
            self._settings = settings_from_parameters(values, self._explicit)
        except ValueError as exc:
            self._config_error = str(exc)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._active = False
        self._lifecycle = 'unconfigured'
        self._terrain = TerrainStore()
        self._cache = TerrainCache()
        self._goal_counter = 0
        self._start_msg = None      # StartInput of start_pose / odom
        self._last_goal = None
        self._last_success = None   # (goal number, Candidate, Path message)
        self._waiters = {}          # goal number -> Future of a ~/get_plan request
        self._progress = None
        self._stats = {'succeeded': 0, 'failed': 0, 'cancelled': 0, 'preempted': 0,
                       'stale_results': 0, 'last_preempt_latency_ms': None,
                       'timer_max_gap_ms': None, 'inputs_unchanged': 0, 'goals_ignored': 0}
        self._status = {'state': str(JobState.IDLE), 'code': '',
                        'reason': 'waiting for a goal'}
        self._history = collections.deque(maxlen=STATUS_HISTORY)
        self._timer_last = None
        self._timer_gap_max = 0.0
        self._entities = []
        self._pubs = {}
        self._threads = []

        self._cb_main = MutuallyExclusiveCallbackGroup()
        self._cb_timer = MutuallyExclusiveCallbackGroup()
        self._cb_service = ReentrantCallbackGroup()
        self._guard = self.create_guard_condition(self._on_worker_events,
                                                  callback_group=self._cb_main)
        self._runner = JobRunner(self._work, self._guard.trigger, self._worker_failed,
                                 name='agwo_plan')
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        period = float(values['diagnostics_period_s'])
        self._diag_timer = self.create_timer(period, self._on_diagnostics_timer,
                                             callback_group=self._cb_timer)
        if values['autostart']:
            if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
                self.trigger_activate()

    # ------------------------------------------------------------------ parameters

    def _parameter_values(self, changes=()):
        return parameter_values(self, SPECS, changes)

    def _validate_parameters(self, params):
        explicit = self._explicit | {p.name for p in params}
        return validation_result(lambda values: settings_from_parameters(values, explicit),
                                 self._parameter_values(params))

    def _apply_parameters(self, params):
        self._explicit |= {p.name for p in params if p.name in SPECS}
        try:
            self._settings = settings_from_parameters(self._parameter_values(), self._explicit)
            self._config_error = ''
        except ValueError as exc:          # cannot happen after validation; keep the old ones
            self.get_logger().error(f'parameters not applied: {exc}')

    # ------------------------------------------------------------------ lifecycle

    def on_configure(self, state):
        """Load the optional DEM/scenario and create the topics and services."""
        try:
            return self._configure()
        except Exception as exc:          # noqa: B902 - rclpy would swallow it silently
            self._config_error = f'configure failed: {exc}'
            self.get_logger().error(self._config_error)
            return TransitionCallbackReturn.FAILURE

    def _configure(self):
        log = self.get_logger()
        with self._lock:
            settings = settings_from_parameters(self._parameter_values(), self._explicit)
            try:
                if settings.scenario_path:
                    self._load_scenario(settings.scenario_path)
                elif settings.dem_path:
                    self._load_dem(settings)
            except (ValueError, ImportError, OSError) as exc:
                self._config_error = f'configure failed: {exc}'
                log.error(self._config_error)
                return TransitionCallbackReturn.FAILURE
            self._settings = settings = settings_from_parameters(self._parameter_values(),
                                                                 self._explicit)
            self._config_error = ''
            group = self._cb_main
            pubs = self._pubs
            pubs['plan'] = self.create_lifecycle_publisher(Path, 'plan', 1)
            pubs['markers'] = self.create_lifecycle_publisher(MarkerArray, '~/markers', LATCHED)
            pubs['status'] = self.create_lifecycle_publisher(String, '~/status', STATUS_QOS)
            self._entities = [
                self.create_subscription(OccupancyGrid, 'map', self._on_map, LATCHED,
                                         callback_group=group),
                self.create_subscription(Image, 'elevation', self._on_elevation, LATCHED,
                                         callback_group=group),
                self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, 10,
                                         callback_group=group),
                self.create_subscription(PoseStamped, 'start_pose', self._on_start_pose, 10,
                                         callback_group=group),
                self.create_subscription(Odometry, 'odom', self._on_odom,
                                         qos_profile_sensor_data, callback_group=group),
                self.create_service(GetPlan, '~/get_plan', self._on_get_plan,
                                    callback_group=self._cb_service),
                self.create_service(Trigger, '~/replan', self._on_replan, callback_group=group),
                self.create_service(Trigger, '~/cancel', self._on_cancel, callback_group=group),
            ]
            log.info(f'configured: frame {settings.frame_id}, map_mode {settings.map_mode}, '
                     f'{settings.planner.algorithm} pop {settings.planner.pop_size} x '
                     f'{settings.planner.max_iter} it, budget '
                     f'{settings.planner.time_budget_s} s')
            self._lifecycle = 'inactive'
            warm_up = threading.Thread(target=_warm_up, name='agwo_warm_up', daemon=True)
            self._threads.append(warm_up)
            warm_up.start()
        return TransitionCallbackReturn.SUCCESS

    def _load_scenario(self, path):
        from agwo_planner.env.scenario import load_scenario

        scenario = load_scenario(path)
        changes = []
        for name, value in planner_options_to_parameters(scenario.planner_options).items():
            if self.get_parameter(name).value == SPECS[name].default:
                changes.append(Parameter(name, value=value))
        for result in self.set_parameters(changes):
            if not result.successful:
                raise ValueError(f'scenario {path}: planner option rejected: {result.reason}')
        source = scenario_source(scenario, path)
        self._terrain.set_file(source, start=scenario.start)
        dem = source.dem
        self.get_logger().info(f'loaded scenario {scenario.name!r} from {path}: '
                               f'{dem.shape[1]} x {dem.shape[0]} nodes, '
                               f'{len(source.cones) + len(source.peaks)} cones, '
                               f'{len(source.no_fly)} no-fly zones')

    def _load_dem(self, settings):
        from agwo_planner.env.raster import load_raster

        raster = load_raster(settings.dem_path,
                             target_resolution=settings.dem_resolution_m or None)
        self._terrain.set_file(raster_source(raster, None))
        self.get_logger().info(f'loaded DEM {raster.path}: {raster.grid.shape[1]} x '
                               f'{raster.grid.shape[0]} nodes')

    def on_activate(self, state):
        """Enable the publishers and start accepting goals."""
        result = super().on_activate(state)
        with self._lock:
            self._active = True
            self._lifecycle = 'active'
            self._publish_status(JobState.IDLE, '', 'active, waiting for a goal')
        self.get_logger().info('active')
        return result

    def on_deactivate(self, state):
        """Cancel the running plan and stop accepting goals."""
        with self._lock:
            self._active = False
            self._lifecycle = 'inactive'
            self._cancel_job('node deactivated')
        self._join_workers()
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        """Destroy the topics and services and forget the inputs."""
        self._teardown()
        self._lifecycle = 'unconfigured'
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """Cancel the running plan and destroy the topics and services."""
        self._teardown()
        self._lifecycle = 'finalized'
        return TransitionCallbackReturn.SUCCESS

    def _teardown(self):
        with self._lock:
            self._active = False
            self._cancel_job('node shutting down')
        self._join_workers()
        with self._lock:
            for entity in self._entities:
                if hasattr(entity, 'srv_type'):
                    self.destroy_service(entity)
                else:
                    self.destroy_subscription(entity)
            self._entities = []
            for pub in self._pubs.values():
                self.destroy_lifecycle_publisher(pub)
            self._pubs = {}
            self._terrain.clear()
            self._start_msg = self._last_goal = self._last_success = None
            self._answer_all()
        self._cache.clear()

    def destroy_node(self):
        """Cancel and join the worker threads, then destroy the node."""
        with self._lock:
            self._active = False
            self._cancel_job('node destroyed')
            self._answer_all()
        self._join_workers()
        super().destroy_node()

    # ------------------------------------------------------------------ inputs

    def _reject_input(self, code, reason):
        self.get_logger().error(reason)
        self._stats['failed'] += 1
        self._publish_status(JobState.FAILED, code, reason)

    def _on_map(self, msg):
        with self._lock:
            try:
                geometry, values = occupancy_grid_values(msg)
                mode = self._terrain.set_map(geometry, values, msg.header.frame_id,
                                             self._settings)
            except ValueError as exc:
                self._reject_input(Code.INVALID_MAP,
                                   f'map rejected: {exc}; keeping the previous map')
                return
            if mode is None:
                self._stats['inputs_unchanged'] += 1
                self.get_logger().debug('map unchanged')
                return
            self.get_logger().info(
                f'map {geometry.width} x {geometry.height} cells at {geometry.resolution:g} m, '
                f'origin ({geometry.origin_x:g}, {geometry.origin_y:g}), read as {mode}'
                + (' (map_mode auto)' if self._settings.map_mode == 'auto' else ''))
            if self._active:
                self._after_terrain_update()

    def _on_elevation(self, msg):
        with self._lock:
            try:
                heights = image_to_array(msg, flip_rows=self._settings.elevation_flip_rows)
                changed = self._terrain.set_image(heights, msg.header.frame_id,
                                                  self._settings)
            except ValueError as exc:
                self._reject_input(Code.INVALID_MAP, f'elevation rejected: {exc}')
                return
            if not changed:
                self._stats['inputs_unchanged'] += 1
                self.get_logger().debug('elevation image unchanged')
                return
            ny, nx = heights.shape
            self.get_logger().info(f'elevation image {nx} x {ny}')
            if self._active:
                self._after_terrain_update()

    def _on_start_pose(self, msg):
        with self._lock:
            self._start_msg = StartInput(pose_to_xyz(msg), msg.header.frame_id, 'start_pose')

    def _on_odom(self, msg):
        with self._lock:
            self._start_msg = StartInput(pose_to_xyz(msg.pose.pose), msg.header.frame_id,
                                         'odom')

    def _new_goal(self, pose, source, tolerance=0.0, start=None):
        self._goal_counter += 1
        return Goal(self._goal_counter, pose_to_xyz(pose), pose.header.frame_id,
                    time.monotonic(), source, float(tolerance), start)

    def _on_goal(self, msg):
        with self._lock:
            if not self._active:
                self._stats['goals_ignored'] += 1
                self.get_logger().warning('goal ignored: the node is not active',
                                          throttle_duration_sec=5.0)
                return
            goal = self._new_goal(msg, 'goal_pose')
            self._last_goal = goal
            self._start_job(goal, 'goal')

    async def _on_get_plan(self, request, response):
        """Answer nav_msgs/srv/GetPlan with the verified Path or an empty one."""
        with self._lock:
            response.plan = self._empty_path()
            if not self._active:
                self.get_logger().warning('get_plan refused: the node is not active')
                return response
            start = None
            if request.start.header.frame_id:
                start = StartInput(pose_to_xyz(request.start), request.start.header.frame_id,
                                   'get_plan')
            goal = self._new_goal(request.goal, 'get_plan', request.tolerance, start)
            future = Future()
            self._waiters[goal.number] = future
            self._last_goal = goal
            self._start_job(goal, 'get_plan')
        path = await future
        if path is not None:
            response.plan = path
        return response

    def _answer(self, goal, path=None):
        """Complete the ~/get_plan request of ``goal`` (None = an empty Path)."""
        future = self._waiters.pop(goal.number, None)
        if future is not None and not future.done():
            future.set_result(path)

    def _answer_all(self):
        for future in self._waiters.values():
            if not future.done():
                future.set_result(None)
        self._waiters = {}

    def _empty_path(self):
        msg = Path()
        msg.header.frame_id = self._settings.frame_id if self._settings else 'map'
        msg.header.stamp = self.get_clock().now().to_msg()
        return msg

    def _on_replan(self, request, response):
        with self._lock:
            if not self._active:
                response.success, response.message = False, 'node is not active'
            elif self._last_goal is None:
                response.success, response.message = False, 'no goal to replan'
            else:
                goal = self._last_goal
                warm = None
                if self._last_success is not None and self._last_success[0] == goal.number:
                    warm = self._last_success[1].result.path
                self._start_job(goal, 'replan', warm_start=warm)
                response.success = True
                response.message = f'replanning goal {goal.number}'
        return response

    def _on_cancel(self, request, response):
        with self._lock:
            job = self._runner.current
            if job is None:
                response.success, response.message = False, 'no plan running'
            else:
                job.event.set()
                response.success = True
                response.message = f'cancelling goal {job.request.goal.number}'
                self.get_logger().info(response.message)
        return response

    # ------------------------------------------------------------------ jobs

    def _after_terrain_update(self):
        job = self._runner.current
        if job is not None:
            # The running plan finishes; its result is verified on the new terrain before it
            # is published (_finish), so a map that changes faster than a plan takes cannot
            # starve the planner.
            self.get_logger().info(f'terrain changed while planning goal '
                                   f'{job.request.goal.number}: its result will be verified '
                                   'on the new terrain')
        elif (self._settings.replan_on_map_update and self._last_success is not None
              and self._last_goal is not None
              and self._last_success[0] == self._last_goal.number):
            candidate = self._last_success[1]
            self._start_job(self._last_goal, 'map_update', warm_start=candidate.result.path,
                            candidate=candidate, announce_preemption=False)

    def _cancel_job(self, reason):
        job = self._runner.cancel()
        if job is not None:
            self._answer(job.request.goal)
            if self.context.ok():         # after SIGINT the rosout publisher is gone
                self.get_logger().info(f'cancelled goal {job.request.goal.number}: {reason}')

    def _start_job(self, goal, trigger, *, warm_start=None, candidate=None,
                   publish_if_safe=False, announce_preemption=True):
        request = PlanRequest(goal, trigger, self._settings, self._terrain.inputs,
                              start=self._start_msg, warm_start=warm_start,
                              candidate=candidate, publish_if_safe=publish_if_safe)
        job, old = self._runner.start(request, request.kind)
        self._timer_gap_max = 0.0
        old_goal = None if old is None else old.request.goal
        if old is not None:
            self._stats['preempted'] += 1
            if announce_preemption:
                self._publish_status(JobState.CANCELLED, Code.CANCELLED,
                                     f'preempted by goal {goal.number}', goal=old_goal,
                                     trigger=old.request.trigger)
            if old_goal.number != goal.number:
                self._answer(old_goal)
        action = 'checking the path of' if candidate is not None else 'planning'
        reason = f'{trigger}: {action} goal {goal.number}'
        if old_goal is not None and old_goal.number != goal.number:
            reason += f' (preempts goal {old_goal.number})'
        self._publish_status(JobState.PLANNING, '', reason, goal=goal, request=request,
                             preempted=None if old_goal is None else old_goal.number)

    def _join_workers(self):
        alive = self._runner.join(JOIN_TIMEOUT_S)
        for thread in list(self._threads):
            if thread is not threading.current_thread():
                thread.join(JOIN_TIMEOUT_S)
                if thread.is_alive():
                    alive.append(thread.name)
        self._threads = [t for t in self._threads if t.is_alive()]
        for name in alive:
            self.get_logger().error(f'worker {name} did not stop within {JOIN_TIMEOUT_S} s')

    def _work(self, job):
        """Run one job in the worker thread: plan, then build its messages."""
        request = job.request
        progress = _Progress(job, self.get_logger())
        self._progress = progress
        outcome = execute(request, self._cache, job.event, callback=progress,
                          replanning=lambda reason: self._runner.post(job, 'replanning',
                                                                      reason))
        return outcome, self._messages(outcome)

    def _worker_failed(self, job, exc):
        self.get_logger().error(f'plan for goal {job.request.goal.number} raised {exc!r}')
        return PlanOutcome(PlanResult(False, Code.INTERNAL_ERROR, f'internal error: {exc!r}')), \
            Messages()

    def _messages(self, outcome):
        """Build the Path and MarkerArray of an outcome (worker thread)."""
        env = outcome.env
        if env is None:
            return Messages()
        settings = outcome.settings
        heights = env.terrain.heights
        top = outcome.ceiling if outcome.ceiling is not None else (
            float(heights.max()) + outcome.config.d_t_max)
        stamp = self.get_clock().now().to_msg()
        common = {'frame_id': settings.frame_id, 'stamp': stamp, 'cones': env.cones,
                  'no_fly': env.no_fly, 'z_range': (float(heights.min()), top),
                  'line_width': max(1.0, 0.25 * env.terrain.cell_size)}
        empty = markers_msg(path=None, waypoints=None, **common)
        if outcome.points is None:
            return Messages(markers_empty=empty)
        return Messages(path_to_msg(outcome.points, frame_id=settings.frame_id, stamp=stamp),
                        markers_msg(path=outcome.points, waypoints=outcome.result.waypoints,
                                    **common), empty)

    # ------------------------------------------------------------------ results (executor)

    def _on_worker_events(self):
        for event in self._runner.drain():
            job = event.job
            with self._lock:
                if not event.current:
                    if event.kind == DONE:
                        self._stats['stale_results'] += 1
                        if job.preempted_at is not None and job.finished_at is not None:
                            latency = 1e3 * (job.finished_at - job.preempted_at)
                            self._stats['last_preempt_latency_ms'] = latency
                            self.get_logger().debug(f'dropped result of preempted job '
                                                    f'{job.number} ({latency:.1f} ms after '
                                                    'preemption)')
                    continue
                goal = job.request.goal
                if event.kind == 'replanning':
                    self.get_logger().warning(f'map update makes the path of goal '
                                              f'{goal.number} unsafe ({event.payload}): '
                                              'replanning')
                    self._publish_status(JobState.PLANNING, '', f'map update made the path '
                                         f'unsafe: {event.payload}; replanning', goal=goal,
                                         request=job.request)
                    continue
                self._stats['timer_max_gap_ms'] = 1e3 * self._timer_gap_max
                self._finish(job, *event.payload)

    def _finish(self, job, outcome, messages):
        if not self._active:
            self._answer(job.request.goal)
            return
        log = self.get_logger()
        request = job.request
        goal = request.goal
        verdict = judge(outcome, cancelled=job.cancelled,
                        terrain_changed=self._terrain.inputs is not request.terrain,
                        publish_if_safe=request.publish_if_safe)
        status = {'goal': goal, 'request': request, 'outcome': outcome}
        if verdict.action == 'publish':
            stamp = messages.path.header.stamp
            status['path_stamp'] = (stamp.sec, stamp.nanosec)
        if verdict.action == 'still_safe':
            log.info(f'map update: the path of goal {goal.number} is still safe')
            self._publish_status(verdict.state, verdict.code, verdict.reason, **status)
            self._answer(goal, self._last_success[2] if self._last_success else None)
            return
        if verdict.action == 'recheck':
            log.info(f'goal {goal.number}: {verdict.reason}')
            self._start_job(goal, 'map_update', warm_start=outcome.result.path,
                            candidate=Candidate(outcome.result, outcome.points),
                            publish_if_safe=True, announce_preemption=False)
            return
        publish = verdict.action == 'publish'
        if messages.markers_empty is not None:
            self._pubs['markers'].publish(messages.markers if publish else
                                          messages.markers_empty)
        if publish:
            result = outcome.result
            self._pubs['plan'].publish(messages.path)
            self._last_success = (goal.number, Candidate(result, outcome.points), messages.path)
            self._stats['succeeded'] += 1
            log.info(f'goal {goal.number} ({request.trigger}): {result.algorithm} seed '
                     f'{result.seed}, nit {result.nit}, nfev {result.nfev}, cost '
                     f'{result.cost.get("total", math.nan):.4f}, length {result.length_m:.0f} m, '
                     f'{len(outcome.points)} poses, plan {result.runtime_s:.2f} s, '
                     f'goal-to-path {time.monotonic() - goal.received:.2f} s')
            self._answer(goal, messages.path)
        elif verdict.action == 'cancelled':
            self._stats['cancelled'] += 1
            log.info(f'goal {goal.number} cancelled')
            self._answer(goal)
        else:
            self._stats['failed'] += 1
            log.error(f'goal {goal.number} failed: {verdict.code}: {verdict.reason}')
            self._answer(goal)
        self._publish_status(verdict.state, verdict.code, verdict.reason, **status)

    # ------------------------------------------------------------------ status, diagnostics

    def _publish_status(self, state, code, reason, *, goal=None, request=None, outcome=None,
                        preempted=None, trigger=None, path_stamp=None):
        status = status_record(
            state, code, reason, stamp=self.get_clock().now().nanoseconds * 1e-9, goal=goal,
            trigger=trigger if request is None else request.trigger,
            warm_start=None if request is None else request.warm_start is not None,
            outcome=outcome, preempted=preempted, path_stamp=path_stamp)
        self._status = status
        self._history.append(status)
        pub = self._pubs.get('status')
        if pub is not None and self._active:
            pub.publish(String(data=json.dumps(status)))
        self._publish_diagnostics()

    def _diagnostic_level(self):
        state = self._status['state']
        if self._config_error or state == JobState.FAILED:
            return DiagnosticStatus.ERROR
        if state == JobState.CANCELLED or not self._active:
            return DiagnosticStatus.WARN
        return DiagnosticStatus.OK

    def _publish_diagnostics(self):
        status = self._status
        lifecycle = self._lifecycle
        message = self._config_error or (
            f'{status["state"]}' + (f': {status["code"]}' if status['code'] else ''))
        if not self._active and not self._config_error:
            message = f'{lifecycle}; last state {message}'
        progress = self._progress if self._runner.current is not None else None
        values = {'state': status['state'], 'lifecycle': lifecycle, 'code': status['code'],
                  'nav2_error_code': status.get('nav2_error_code'),
                  'reason': status['reason'], 'goal_id': status.get('goal_id'),
                  'cost': status.get('cost'), 'runtime_s': status.get('runtime_s'),
                  'length_m': status.get('length_m'),
                  'iteration': None if progress is None else progress.nit,
                  'terrain': self._terrain.inputs.summary()}
        values.update(self.statistics)
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status.append(diagnostic_status(f'{self.get_name()}: planner',
                                              self._diagnostic_level(), message, values))
        try:
            self._diag_pub.publish(array)
        except Exception:                 # noqa: B902 - context shutting down
            pass

    def _on_diagnostics_timer(self):
        if self._runner.rewake():
            self.get_logger().warning('worker events waited without a wakeup: woke the '
                                      'executor again')
        now = time.monotonic()
        if self._timer_last is not None and self._runner.current is not None:
            self._timer_gap_max = max(self._timer_gap_max, now - self._timer_last)
        self._timer_last = now
        with self._lock:
            self._publish_diagnostics()

    @property
    def status(self):
        """Return a copy of the last published status dict (the ``~/status`` JSON)."""
        return dict(self._status)

    @property
    def inputs(self):
        """Return which inputs are held: ``map``, ``elevation``, ``file``, last ``start``."""
        start = self._start_msg
        held = self._terrain.inputs
        return {'map': held.grid is not None, 'elevation': held.image is not None,
                'file': held.file is not None,
                'start': None if start is None else [float(v) for v in start.xyz]}

    @property
    def terrain_inputs(self):
        """Return the current :class:`~.terrain_input.TerrainInputs` snapshot."""
        return self._terrain.inputs

    @property
    def goals_received(self):
        """Return how many goals (topic and service) the node has numbered."""
        return self._goal_counter

    @property
    def start_input(self):
        """Return the latest ``start_pose``/``odom`` :class:`~.plan_job.StartInput`, or None."""
        return self._start_msg

    @property
    def busy(self):
        """Return True while a job runs or its result waits for the executor."""
        return self._runner.current is not None or self._runner.pending

    @property
    def settings(self):
        """Return the node's :class:`~.params.NodeSettings`."""
        return self._settings

    @property
    def recent_statuses(self):
        """Return the last statuses, oldest first (``~/status`` keeps only the latest)."""
        return list(self._history)

    @property
    def lifecycle_state(self):
        """Return the lifecycle state label (``unconfigured``, ``inactive``, ``active`` ...)."""
        return self._lifecycle

    @property
    def configure_error(self):
        """Return why the last configuration failed ('' if it did not)."""
        return self._config_error

    @property
    def statistics(self):
        """Return counters and timings (succeeded, failed, preempted, ignored, latencies)."""
        return dict(self._stats, rewakes=self._runner.rewakes)


# ---------------------------------------------------------------------- helpers (worker)


def _warm_up():
    """Plan once on a tiny map so that the first goal does not wait for numba's JIT cache."""
    try:
        env = Environment.from_dem(Grid(np.zeros((3, 3)), 0.0, 0.0, 10.0, 10.0))
        plan(env, (0.0, 0.0, 20.0), (20.0, 20.0, 20.0),
             PlannerConfig(pop_size=4, max_iter=2, seed=0, candidates_to_verify=1))
    except Exception:                     # noqa: B902 - best effort only
        pass


# ---------------------------------------------------------------------- entry point


def main(args=None):
    """
    Run the planner node until SIGINT or an external shutdown (Jazzy idiom).

    Parameters
    ----------
    args : list of str, optional
        Command line (``--ros-args ...``); default ``sys.argv``.

    Returns
    -------
    int
        0 after a clean shutdown.

    """
    return spin_until_shutdown(PlannerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
