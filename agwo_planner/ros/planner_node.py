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
(diagnostic_msgs/DiagnosticArray); services ``~/replan`` and ``~/cancel``
(std_srvs/Trigger).  Parameters: :mod:`.params`.

Threading: every plan runs in its own ``threading.Thread`` with a
``threading.Event`` for cooperative cancellation (checked by the optimizer every
iteration).  A new goal sets the running plan's event and starts a new thread at
once; the old thread's result is dropped.  Workers build the environment (once per
input version, shared by later goals), plan, decimate and re-verify the path, and
build the Path and MarkerArray messages; they hand them back through a
``queue.Queue`` and a guard condition, whose callback (on an executor thread, in the
same mutually exclusive callback group as the input callbacks) only publishes.  The
diagnostics timer has its own callback group, so it and the parameter services stay
responsive while a plan runs; the worker also releases the GIL every half
millisecond, without which the executor threads wait for the interpreter's 5 ms
switch interval at every hand-over.

Map updates: an identical map is ignored.  When a new map (or elevation image)
arrives while idle, the current path is re-verified on it in a worker and, if it is
no longer safe, replanned warm-started from the old path.  A plan that was running
when the terrain changed finishes, and its result is re-verified on the newest
terrain before anything is published (replanned warm-started if unsafe), so only
paths verified on the newest terrain are published and a map that changes faster
than a plan takes cannot starve the planner.

Lifecycle: the node is a ``rclpy.lifecycle.LifecycleNode``; with ``autostart``
(default) it configures and activates itself.  Only publishers are managed by
rclpy, so the input callbacks and services check the state themselves.
``/diagnostics`` is an ordinary publisher, so a node whose configuration failed
still reports why.
"""

import collections
import dataclasses
import json
import math
import os
import queue
import threading
import time

from agwo_planner.env.model import Environment, Grid
from agwo_planner.planning.planner import CANCELLED, plan, PlannerConfig, PlanResult
from agwo_planner.planning.verify import verify_path
from agwo_planner.ros.conversions import (add_walls, decimate_path, diagnostic_status, fuse,
                                          GridGeometry, image_to_array, markers_msg,
                                          MAX_ABS_ELEVATION_M, occupancy_grid_values,
                                          path_to_msg, pose_to_xyz, TerrainSource,
                                          values_to_terrain, wall_height)
from agwo_planner.ros.params import (declare_parameters, parameter_values,
                                     planner_options_to_parameters, settings_from_parameters,
                                     SPECS, validation_result)
from agwo_planner.ros.runtime import spin_until_shutdown
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

#: Default node name (also the key of config/planner.yaml).
NODE_NAME = 'agwo_planner'

#: Node-level failure codes (the planner's own codes, e.g. GOAL_OUTSIDE_MAP, pass through).
NO_MAP = 'NO_MAP'
INVALID_MAP = 'INVALID_MAP'
INVALID_GOAL = 'INVALID_GOAL'
INVALID_START = 'INVALID_START'
NO_START = 'NO_START'
TF_ERROR = 'TF_ERROR'
INTERNAL_ERROR = 'INTERNAL_ERROR'
#: The verified path could not be decimated to ``max_path_poses`` poses that verify too.
PATH_TOO_LONG = 'PATH_TOO_LONG'

#: Status states published on ``~/status``.
IDLE, PLANNING, SUCCEEDED, FAILED, CANCELLED_STATE = (
    'idle', 'planning', 'succeeded', 'failed', 'cancelled')

#: How long shutdown waits for a worker thread to notice its cancel event.
JOIN_TIMEOUT_S = 5.0
#: Period of the throttled progress log line while planning.
PROGRESS_LOG_PERIOD_S = 2.0
#: Longest stretch of optimizer iterations between two voluntary GIL releases.
YIELD_PERIOD_S = 0.0005
#: Largest accepted |altitude| of a goal or start in metres (1000 km, far above any UAV):
#: the planner samples the path densely, so its memory grows with the altitude.
MAX_ABS_ALTITUDE_M = 1.0e6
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


class _Job:
    """One planning (or map-check) request and its worker thread."""

    def __init__(self, job_id, kind, goal, trigger, snapshot, warm_start, candidate=None,
                 publish_if_safe=False):
        self.id = job_id
        self.kind = kind                # 'plan' or 'check' (verify `candidate` first)
        self.candidate = candidate      # (PlanResult, published points) to re-verify (check)
        self.publish_if_safe = publish_if_safe
        self.goal = goal                # dict: id, xyz, received
        self.trigger = trigger          # 'goal', 'replan', 'map_update'
        self.snapshot = snapshot        # immutable inputs captured on the executor thread
        self.warm_start = warm_start
        self.event = threading.Event()
        self.thread = None
        self.started = time.monotonic()
        self.preempted_at = None
        self.finished_at = None
        self.nit = 0
        self.best = math.nan


class PlannerNode(LifecycleNode):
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
        self._settings = None
        self._config_error = ''
        try:
            self._settings = settings_from_parameters(values)
        except ValueError as exc:
            self._config_error = str(exc)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._active = False
        self._lifecycle = 'unconfigured'
        self._events = queue.Queue()
        self._job = None
        self._job_counter = 0
        self._goal_counter = 0
        self._threads = []
        self._input_version = 0
        self._map = None            # (version, GridGeometry, int8 values)
        self._image = None          # (version, GridGeometry, heights)
        self._file = None           # (version, TerrainSource-like dict)
        self._start_msg = None      # (xyz, frame_id, source)
        self._last_goal = None
        self._last_success = None   # (goal id, PlanResult, published points)
        # The environment of the newest terrain, built once per input version and settings
        # (in a worker) and shared by every goal: (key, TerrainSource, Environment), and the
        # same with the blocked cells raised to a wall: (key, ceiling, Environment).
        self._env_lock = threading.Lock()
        self._env_cache = None
        self._walled_cache = None
        self._stats = {'succeeded': 0, 'failed': 0, 'cancelled': 0, 'preempted': 0,
                       'stale_results': 0, 'last_preempt_latency_ms': None,
                       'timer_max_gap_ms': None}
        self._status = {'state': IDLE, 'code': '', 'reason': 'waiting for a goal'}
        self._history = collections.deque(maxlen=STATUS_HISTORY)
        self._timer_last = None
        self._timer_gap_max = 0.0
        self._entities = []
        self._pubs = {}

        self._cb_main = MutuallyExclusiveCallbackGroup()
        self._cb_timer = MutuallyExclusiveCallbackGroup()
        self._guard = self.create_guard_condition(self._on_worker_events,
                                                  callback_group=self._cb_main)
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
        return validation_result(settings_from_parameters, self._parameter_values(params))

    def _apply_parameters(self, params):
        try:
            self._settings = settings_from_parameters(self._parameter_values())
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
            settings = settings_from_parameters(self._parameter_values())
            self._file = None
            try:
                if settings.scenario_path:
                    self._load_scenario(settings.scenario_path)
                elif settings.dem_path:
                    self._load_dem(settings)
            except (ValueError, ImportError, OSError) as exc:
                self._config_error = f'configure failed: {exc}'
                log.error(self._config_error)
                return TransitionCallbackReturn.FAILURE
            self._settings = settings = settings_from_parameters(self._parameter_values())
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
        env = scenario.environment
        changes = []
        for name, value in planner_options_to_parameters(scenario.planner_options).items():
            if self.get_parameter(name).value == SPECS[name].default:
                changes.append(Parameter(name, value=value))
        for result in self.set_parameters(changes):
            if not result.successful:
                raise ValueError(f'scenario {path}: planner option rejected: {result.reason}')
        dem = env.dem if env.dem is not None else env.terrain
        self._input_version += 1
        self._file = (self._input_version, {
            'dem': dem, 'h_min': env.h_min if env.dem is not None else 0.0,
            'peaks': tuple(scenario.peaks) if env.dem is not None else (),
            'cones': tuple(scenario.cones) if env.dem is not None else env.cones,
            'no_fly': env.no_fly, 'name': scenario.name, 'origin': env.origin,
            'crs': env.crs, 'start': np.asarray(scenario.start, dtype=float),
            'description': f'scenario {scenario.name} ({path})'})
        self.get_logger().info(f'loaded scenario {scenario.name!r} from {path}: '
                               f'{dem.shape[1]} x {dem.shape[0]} nodes, '
                               f'{len(env.cones)} cones, {len(env.no_fly)} no-fly zones')

    def _load_dem(self, settings):
        from agwo_planner.env.raster import load_raster

        raster = load_raster(settings.dem_path,
                             target_resolution=settings.dem_resolution_m or None)
        self._input_version += 1
        self._file = (self._input_version, {
            'dem': raster.grid, 'h_min': None, 'peaks': (), 'cones': (), 'no_fly': (),
            'name': raster.path, 'origin': raster.georef.origin,
            'crs': raster.georef.crs_string, 'start': None,
            'description': f'DEM {raster.path}'})
        self.get_logger().info(f'loaded DEM {raster.path}: {raster.grid.shape[1]} x '
                               f'{raster.grid.shape[0]} nodes')

    def on_activate(self, state):
        """Enable the publishers and start accepting goals."""
        result = super().on_activate(state)
        with self._lock:
            self._active = True
            self._lifecycle = 'active'
            self._publish_status(IDLE, '', 'active, waiting for a goal')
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
            self._map = self._image = self._file = self._start_msg = None
            self._last_goal = self._last_success = None
        with self._env_lock:
            self._env_cache = self._walled_cache = None

    def destroy_node(self):
        """Cancel and join the worker threads, then destroy the node."""
        with self._lock:
            self._active = False
            self._cancel_job('node destroyed')
        self._join_workers()
        super().destroy_node()

    # ------------------------------------------------------------------ inputs

    def _reject_input(self, code, reason):
        self.get_logger().error(reason)
        self._stats['failed'] += 1
        self._publish_status(FAILED, code, reason)

    def _on_map(self, msg):
        with self._lock:
            settings = self._settings
            try:
                if msg.header.frame_id != settings.frame_id:
                    raise ValueError(f'map frame {msg.header.frame_id!r} is not the planning '
                                     f'frame {settings.frame_id!r} (no tf2: publish the map in '
                                     'that frame)')
                geometry, values = occupancy_grid_values(msg)
                heights, _ = values_to_terrain(
                    values, settings.map_mode, scale_m=settings.elevation_scale_m,
                    offset_m=settings.elevation_offset_m,
                    occupied_threshold=settings.occupied_threshold,
                    allow_unknown=settings.allow_unknown)
                lo, hi = float(heights.min()), float(heights.max())
                del heights
                if max(-lo, hi) > MAX_ABS_ELEVATION_M:
                    raise ValueError(f'map heights {lo:.6g}..{hi:.6g} m (elevation_scale_m '
                                     f'{settings.elevation_scale_m:g}, elevation_offset_m '
                                     f'{settings.elevation_offset_m:g}) exceed '
                                     f'+-{MAX_ABS_ELEVATION_M:g} m')
            except ValueError as exc:
                self._reject_input(INVALID_MAP, f'map rejected: {exc}; keeping the previous map')
                return
            if (self._map is not None and self._map[1] == geometry
                    and np.array_equal(self._map[2], values)):
                self.get_logger().debug('map unchanged')
                return
            self._input_version += 1
            self._map = (self._input_version, geometry, values)
            self.get_logger().info(
                f'map {geometry.width} x {geometry.height} cells at {geometry.resolution:g} m, '
                f'origin ({geometry.origin_x:g}, {geometry.origin_y:g})')
            if self._active:
                self._after_terrain_update()

    def _on_elevation(self, msg):
        with self._lock:
            settings = self._settings
            try:
                if msg.header.frame_id != settings.frame_id:
                    raise ValueError(f'elevation frame {msg.header.frame_id!r} is not the '
                                     f'planning frame {settings.frame_id!r}')
                heights = image_to_array(msg, flip_rows=settings.elevation_flip_rows)
                ny, nx = heights.shape
                if settings.elevation_resolution > 0.0:
                    geometry = GridGeometry(nx, ny, settings.elevation_resolution,
                                            settings.elevation_origin_x,
                                            settings.elevation_origin_y, settings.frame_id)
                elif self._map is None:
                    raise ValueError('an elevation image needs a map with the same width and '
                                     'height, or the elevation.resolution parameter')
                elif (self._map[1].width, self._map[1].height) != (nx, ny):
                    raise ValueError(f'elevation image is {nx} x {ny} but the map is '
                                     f'{self._map[1].width} x {self._map[1].height}; set '
                                     'elevation.resolution/origin for another geometry')
                else:
                    geometry = None           # paired with the map
            except ValueError as exc:
                self._reject_input(INVALID_MAP, f'elevation rejected: {exc}')
                return
            if (self._image is not None and self._image[1] == geometry
                    and np.array_equal(self._image[2], heights, equal_nan=True)):
                self.get_logger().debug('elevation image unchanged')
                return
            self._input_version += 1
            self._image = (self._input_version, geometry, heights)
            self.get_logger().info(f'elevation image {nx} x {ny}'
                                   + (' (map geometry)' if geometry is None else ''))
            if self._active:
                self._after_terrain_update()

    def _on_start_pose(self, msg):
        with self._lock:
            self._start_msg = (pose_to_xyz(msg), msg.header.frame_id, 'start_pose')

    def _on_odom(self, msg):
        with self._lock:
            self._start_msg = (pose_to_xyz(msg.pose.pose), msg.header.frame_id, 'odom')

    def _on_goal(self, msg):
        with self._lock:
            if not self._active:
                self.get_logger().warning('goal ignored: the node is not active',
                                          throttle_duration_sec=5.0)
                return
            self._goal_counter += 1
            goal = {'id': self._goal_counter, 'xyz': pose_to_xyz(msg),
                    'frame_id': msg.header.frame_id, 'received': time.monotonic()}
            self._last_goal = goal
            self._start_job('plan', goal, 'goal', warm_start=None)

    def _on_replan(self, request, response):
        with self._lock:
            if not self._active:
                response.success, response.message = False, 'node is not active'
            elif self._last_goal is None:
                response.success, response.message = False, 'no goal to replan'
            else:
                warm = self._warm_start(self._last_goal)
                self._start_job('plan', self._last_goal, 'replan', warm_start=warm)
                response.success = True
                response.message = f'replanning goal {self._last_goal["id"]}'
        return response

    def _on_cancel(self, request, response):
        with self._lock:
            job = self._job
            if job is None:
                response.success, response.message = False, 'no plan running'
            else:
                job.event.set()
                response.success = True
                response.message = f'cancelling goal {job.goal["id"]}'
                self.get_logger().info(response.message)
        return response

    # ------------------------------------------------------------------ jobs

    def _warm_start(self, goal):
        if self._last_success is not None and self._last_success[0] == goal['id']:
            return self._last_success[1].path
        return None

    def _after_terrain_update(self):
        job = self._job
        settings = self._settings
        if job is not None:
            # The running plan finishes; its result is verified on the new terrain before it
            # is published (_finish), so a map that changes faster than a plan takes cannot
            # starve the planner.
            self.get_logger().info(f'terrain changed while planning goal {job.goal["id"]}: '
                                   'its result will be verified on the new terrain')
        elif (settings.replan_on_map_update and self._last_success is not None
              and self._last_goal is not None
              and self._last_success[0] == self._last_goal['id']):
            _, result, points = self._last_success
            self._start_job('check', self._last_goal, 'map_update', warm_start=result.path,
                            candidate=(result, points), announce_preemption=False)

    def _terrain_changed(self, snapshot):
        return (snapshot['map'] is not self._map or snapshot['image'] is not self._image
                or snapshot['file'] is not self._file)

    def _snapshot(self):
        return {'settings': self._settings, 'map': self._map, 'image': self._image,
                'file': self._file, 'start_msg': self._start_msg}

    def _cancel_job(self, reason):
        job = self._job
        if job is not None:
            job.event.set()
            job.preempted_at = time.monotonic()
            self._job = None
            if self.context.ok():         # after SIGINT the rosout publisher is gone
                self.get_logger().info(f'cancelled goal {job.goal["id"]}: {reason}')

    def _start_job(self, kind, goal, trigger, *, warm_start, candidate=None,
                   publish_if_safe=False, announce_preemption=True):
        old = self._job
        if old is not None:
            old.event.set()
            old.preempted_at = time.monotonic()
            self._stats['preempted'] += 1
            if announce_preemption:
                self._publish_status(CANCELLED_STATE, CANCELLED,
                                     f'preempted by goal {goal["id"]}', goal=old.goal)
        self._job_counter += 1
        job = _Job(self._job_counter, kind, goal, trigger, self._snapshot(), warm_start,
                   candidate, publish_if_safe)
        self._job = job
        self._timer_gap_max = 0.0
        action = 'checking the path of' if kind == 'check' else 'planning'
        reason = f'{trigger}: {action} goal {goal["id"]}'
        if old is not None and old.goal['id'] != goal['id']:
            reason += f' (preempts goal {old.goal["id"]})'
        self._publish_status(PLANNING, '', reason, goal=goal, job=job,
                             preempted=None if old is None else old.goal['id'])
        job.thread = threading.Thread(target=self._worker, args=(job,),
                                      name=f'agwo_plan_{job.id}', daemon=True)
        self._threads = [t for t in self._threads if t.is_alive()] + [job.thread]
        job.thread.start()

    def _join_workers(self):
        for thread in list(self._threads):
            if thread is threading.current_thread():
                continue
            thread.join(JOIN_TIMEOUT_S)
            if thread.is_alive():
                self.get_logger().error(f'worker {thread.name} did not stop within '
                                        f'{JOIN_TIMEOUT_S} s')
        self._threads = [t for t in self._threads if t.is_alive()]

    def _worker(self, job):
        try:
            outcome = self._execute(job)
        except Exception as exc:          # noqa: B902 - report, never kill the node
            self.get_logger().error(f'plan for goal {job.goal["id"]} raised {exc!r}')
            outcome = {'result': PlanResult(False, INTERNAL_ERROR, f'internal error: {exc!r}')}
        job.finished_at = time.monotonic()
        self._events.put(('done', job, outcome))
        self._wake()

    def _wake(self):
        try:
            self._guard.trigger()
        except Exception:                 # noqa: B902 - node already destroyed at shutdown
            pass

    def _environment(self, snap, cancelled):
        """
        Return ``(source, env, key)`` of the snapshot's terrain, built once per input.

        Runs in a worker.  The environment is cached for the input versions and the
        terrain settings of ``snap``; a new input replaces the cache (the old arrays are
        freed once no running plan holds them), so goals never copy the terrain.  A
        preempted job (``cancelled`` set) does not build one: ``(None, None, None)``.
        """
        settings = snap['settings']
        key = (tuple(None if snap[k] is None else snap[k][0] for k in ('map', 'image', 'file')),
               settings.map_mode, settings.elevation_scale_m, settings.elevation_offset_m,
               settings.occupied_threshold, settings.allow_unknown, settings.h_min_m,
               settings.peaks, settings.no_fly)
        with self._env_lock:
            cached = self._env_cache
            if cached is not None and cached[0] == key:
                return cached[1], cached[2], key
            if cancelled.is_set():
                return None, None, None
            # drop the old terrain before building the new one (halves the peak memory)
            self._env_cache = self._walled_cache = None
            del cached
            source = _terrain_source(snap)
            if source is None:
                return None, None, key
            env = fuse(source, peaks=settings.peaks, no_fly=settings.no_fly)
            self._env_cache = (key, source, env)
            return source, env, key

    def _walled(self, key, env, blocked, ceiling):
        """Return ``env`` with the blocked cells raised to ``ceiling`` (cached per input)."""
        with self._env_lock:
            cached = self._walled_cache
            if cached is not None and cached[0] == key and cached[1] == ceiling:
                return cached[2]
            self._walled_cache = None
            del cached
            walled = add_walls(env, blocked, ceiling)
            if self._env_cache is not None and self._env_cache[0] == key:
                self._walled_cache = (key, ceiling, walled)
            return walled

    def _execute(self, job):
        """Build the environment, check inputs, plan; runs in the worker thread."""
        snap = job.snapshot
        settings = snap['settings']
        t0 = time.perf_counter()

        def failed(code, reason, where=None):
            return {'result': PlanResult(False, code, reason, where,
                                         runtime_s=time.perf_counter() - t0)}

        goal = np.asarray(job.goal['xyz'], dtype=float)
        if job.goal['frame_id'] != settings.frame_id:
            return failed(TF_ERROR, f'goal frame {job.goal["frame_id"]!r} is not the planning '
                          f'frame {settings.frame_id!r} (no tf2: send goals in that frame)')
        if not np.all(np.isfinite(goal)):
            return failed(INVALID_GOAL, f'goal position must be finite, got {goal.tolist()}')
        if abs(goal[2]) > MAX_ABS_ALTITUDE_M:
            return failed(INVALID_GOAL, f'goal altitude {goal[2]:.6g} m is beyond '
                          f'+-{MAX_ABS_ALTITUDE_M:g} m')
        try:
            source, env, key = self._environment(snap, job.event)
        except ValueError as exc:
            return failed(INVALID_MAP, str(exc))
        if key is None:
            return failed(CANCELLED, 'plan cancelled')
        if source is None:
            return failed(NO_MAP, 'no map yet: publish a nav_msgs/OccupancyGrid on map, an '
                          'elevation image with elevation.resolution, or set dem_path or '
                          'scenario_path')
        start, problem = _resolve_start(snap, env, settings)
        if problem is not None:
            return failed(*problem)
        goal = _with_default_altitude(goal, env, settings.default_altitude_agl_m)
        config = settings.planner
        blocked = source.blocked
        for role, point in (('start', start), ('goal', goal)):
            if blocked is not None and _touches_blocked(source.dem, blocked, point):
                return failed(f'{role.upper()}_OCCUPIED', f'{role} ({point[0]:.1f}, '
                              f'{point[1]:.1f}) is in or next to a map cell that is unknown or '
                              'occupied', tuple(point))
        ceiling = config.ceiling_m
        if blocked is not None and blocked.any():
            ceiling = wall_height(env, d_t_max=config.d_t_max, z_margin_m=config.z_margin_m,
                                  ceiling_m=config.ceiling_m, altitudes=(start[2], goal[2]))
            try:
                config = config.replace(ceiling_m=ceiling)
            except ValueError as exc:
                return failed(INVALID_MAP, f'cannot raise the blocked cells to a wall: {exc}')
            env = self._walled(key, env, blocked, ceiling)
        out = {'env': env, 'config': config, 'start': start, 'goal': goal, 'ceiling': ceiling,
               'source': source.description}
        if job.kind == 'check':
            candidate, points = job.candidate
            report = verify_path(env, points, d_t_min=config.d_t_min,
                                 limits=config.limits, turn_vertices=candidate.waypoints)
            if report.ok:
                out.update(still_safe=True, result=candidate, publishable=True,
                           published=points)
                if job.publish_if_safe:
                    self._build_messages(out, settings)
                return out
            self._events.put(('replanning', job, report.reason))
            self._wake()

        clock = {'log': time.monotonic() + PROGRESS_LOG_PERIOD_S, 'yield': 0.0}

        def progress(intermediate):
            job.nit = int(intermediate.nit)
            job.best = float(intermediate.fun)
            now = time.monotonic()
            if now >= clock['log']:
                clock['log'] = now + PROGRESS_LOG_PERIOD_S
                self.get_logger().info(f'goal {job.goal["id"]}: iteration {job.nit}, best '
                                       f'cost {job.best:.4g}')
            if now >= clock['yield']:
                # Release the GIL and the CPU: the optimizer loop is mostly Python, and an
                # executor callback needs many GIL hand-overs, each otherwise waiting for the
                # 5 ms switch interval (measured: timer gaps 290 ms -> 60 ms at 20 Hz).
                clock['yield'] = now + YIELD_PERIOD_S
                os.sched_yield()

        result = plan(env, start, goal, config, stop_event=job.event,
                      warm_start=job.warm_start, callback=progress)
        out['result'] = result
        out['publishable'] = False
        if result.success and len(result.path) >= 2 and not job.event.is_set():
            points, problem = _publishable_points(env, result, config, settings)
            if problem is not None:
                out['result'] = dataclasses.replace(result, success=False, code=PATH_TOO_LONG,
                                                    reason=problem)
            else:
                out.update(publishable=True, published=points)
        self._build_messages(out, settings)
        return out

    def _build_messages(self, out, settings):
        """Build the Path and MarkerArray of a worker's outcome (worker thread)."""
        env = out['env']
        heights = env.terrain.heights
        top = out['ceiling'] if out['ceiling'] is not None else (
            float(heights.max()) + out['config'].d_t_max)
        stamp = self.get_clock().now().to_msg()
        common = {'frame_id': settings.frame_id, 'stamp': stamp, 'cones': env.cones,
                  'no_fly': env.no_fly, 'z_range': (float(heights.min()), top),
                  'line_width': max(1.0, 0.25 * env.terrain.cell_size)}
        result = out['result']
        out['markers_empty'] = markers_msg(path=None, waypoints=None, **common)
        if out.get('publishable'):
            points = out['published']
            out['path_msg'] = path_to_msg(points, frame_id=settings.frame_id, stamp=stamp)
            out['markers'] = markers_msg(path=points, waypoints=result.waypoints, **common)

    # ------------------------------------------------------------------ results (executor)

    def _on_worker_events(self):
        while True:
            try:
                kind, job, payload = self._events.get_nowait()
            except queue.Empty:
                return
            with self._lock:
                if job is not self._job:
                    if kind == 'done':
                        self._stats['stale_results'] += 1
                        if job.preempted_at is not None and job.finished_at is not None:
                            latency = 1e3 * (job.finished_at - job.preempted_at)
                            self._stats['last_preempt_latency_ms'] = latency
                            self.get_logger().debug(f'dropped result of preempted job {job.id} '
                                                    f'({latency:.1f} ms after preemption)')
                    continue
                if kind == 'replanning':
                    self.get_logger().warning(f'map update makes the path of goal '
                                              f'{job.goal["id"]} unsafe ({payload}): replanning')
                    self._publish_status(PLANNING, '', f'map update made the path unsafe: '
                                         f'{payload}; replanning', goal=job.goal, job=job)
                    continue
                self._job = None
                self._stats['timer_max_gap_ms'] = 1e3 * self._timer_gap_max
                self._finish(job, payload)

    def _finish(self, job, out):
        log = self.get_logger()
        if not self._active:
            return
        if out.get('still_safe') and not job.publish_if_safe:
            log.info(f'map update: the path of goal {job.goal["id"]} is still safe')
            self._publish_status(SUCCEEDED, 'OK', 'map updated; current path still verified',
                                 goal=job.goal, job=job, poses=len(out['published']))
            return
        result = out['result']
        cancelled = job.event.is_set() or result.code == CANCELLED
        extra = {'start': out.get('start'), 'goal_xyz': out.get('goal'), 'result': result,
                 'job': job}
        if (not cancelled and result.success and out.get('publishable')
                and self._terrain_changed(job.snapshot)):
            log.info(f'goal {job.goal["id"]}: the terrain changed during the plan; verifying '
                     'the result on the new terrain')
            self._start_job('check', job.goal, 'map_update', warm_start=result.path,
                            candidate=(result, out['published']), publish_if_safe=True,
                            announce_preemption=False)
            return
        # The messages were built by the worker: the executor only publishes them.
        publish = not cancelled and result.success and 'path_msg' in out
        if 'markers_empty' in out:
            self._pubs['markers'].publish(out['markers'] if publish else out['markers_empty'])
        if cancelled:
            self._stats['cancelled'] += 1
            log.info(f'goal {job.goal["id"]} cancelled')
            self._publish_status(CANCELLED_STATE, CANCELLED, 'plan cancelled', goal=job.goal,
                                 **extra)
            return
        if publish:
            extra.update(start=result.path[0], goal_xyz=result.path[-1])
            self._pubs['plan'].publish(out['path_msg'])
            self._last_success = (job.goal['id'], result, out['published'])
            self._stats['succeeded'] += 1
            latency = time.monotonic() - job.goal['received']
            log.info(f'goal {job.goal["id"]} ({job.trigger}): {result.algorithm} seed '
                     f'{result.seed}, nit {result.nit}, nfev {result.nfev}, cost '
                     f'{result.cost.get("total", math.nan):.4f}, length {result.length_m:.0f} m, '
                     f'{len(out["published"])} poses, plan {result.runtime_s:.2f} s, '
                     f'goal-to-path {latency:.2f} s')
            self._publish_status(SUCCEEDED, result.code, '', goal=job.goal,
                                 poses=len(out['published']), **extra)
            return
        reason = result.reason or 'the path failed the final verification'
        code = result.code if not result.success else 'VERIFICATION_FAILED'
        self._stats['failed'] += 1
        log.error(f'goal {job.goal["id"]} failed: {code}: {reason}')
        self._publish_status(FAILED, code, reason, goal=job.goal, **extra)

    # ------------------------------------------------------------------ status, diagnostics

    def _publish_status(self, state, code, reason, *, goal=None, start=None, goal_xyz=None,
                        result=None, job=None, preempted=None, poses=0):
        def vector(v):
            return None if v is None else [_number(x) for x in np.asarray(v, dtype=float)]

        status = {'state': state, 'code': code, 'reason': reason,
                  'goal_id': None if goal is None else goal['id'],
                  'goal': vector(goal_xyz if goal_xyz is not None else
                                 (None if goal is None else goal['xyz'])),
                  'start': vector(start), 'cost': None, 'runtime_s': None,
                  'trigger': None if job is None else job.trigger,
                  'warm_start': None if job is None else job.warm_start is not None,
                  'preempted_goal_id': preempted,
                  'stamp': self.get_clock().now().nanoseconds * 1e-9}
        if result is not None:
            status.update(cost=_number(result.cost.get('total')),
                          cost_terms={k: _number(v) for k, v in result.cost.items()},
                          runtime_s=_number(result.runtime_s), length_m=_number(result.length_m),
                          min_clearance_m=_number(result.min_clearance_m), nit=result.nit,
                          nfev=result.nfev, algorithm=result.algorithm, seed=result.seed,
                          poses=poses)
            if result.where is not None:
                status['where'] = vector(result.where)
        self._status = status
        self._history.append(status)
        pub = self._pubs.get('status')
        if pub is not None and self._active:
            pub.publish(String(data=json.dumps(status)))
        self._publish_diagnostics()

    def _diagnostic_level(self):
        state = self._status['state']
        if self._config_error or state == FAILED:
            return DiagnosticStatus.ERROR
        if state == CANCELLED_STATE or not self._active:
            return DiagnosticStatus.WARN
        return DiagnosticStatus.OK

    def _publish_diagnostics(self):
        status = self._status
        lifecycle = self._lifecycle
        message = self._config_error or (
            f'{status["state"]}' + (f': {status["code"]}' if status['code'] else ''))
        if not self._active and not self._config_error:
            message = f'{lifecycle}; last state {message}'
        job = self._job
        values = {'state': status['state'], 'lifecycle': lifecycle, 'code': status['code'],
                  'reason': status['reason'], 'goal_id': status.get('goal_id'),
                  'cost': status.get('cost'), 'runtime_s': status.get('runtime_s'),
                  'length_m': status.get('length_m'),
                  'iteration': None if job is None else job.nit,
                  'terrain': self._terrain_summary()}
        values.update(self._stats)
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status.append(diagnostic_status(f'{self.get_name()}: planner',
                                              self._diagnostic_level(), message, values))
        try:
            self._diag_pub.publish(array)
        except Exception:                 # noqa: B902 - context shutting down
            pass

    def _terrain_summary(self):
        parts = []
        if self._map is not None:
            g = self._map[1]
            parts.append(f'map {g.width}x{g.height}@{g.resolution:g}m')
        if self._image is not None:
            parts.append('elevation image')
        if self._file is not None:
            parts.append(self._file[1]['description'])
        return ', '.join(parts) or 'none'

    def _on_diagnostics_timer(self):
        now = time.monotonic()
        if self._timer_last is not None and self._job is not None:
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
        return {'map': self._map is not None, 'elevation': self._image is not None,
                'file': self._file is not None,
                'start': None if start is None else [float(v) for v in start[0]]}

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
        """Return counters and timings (succeeded, failed, preempted, latencies)."""
        return dict(self._stats)


# ---------------------------------------------------------------------- helpers (worker)


def _warm_up():
    """Plan once on a tiny map so that the first goal does not wait for numba's JIT cache."""
    try:
        env = Environment.from_dem(Grid(np.zeros((3, 3)), 0.0, 0.0, 10.0, 10.0))
        plan(env, (0.0, 0.0, 20.0), (20.0, 20.0, 20.0),
             PlannerConfig(pop_size=4, max_iter=2, seed=0, candidates_to_verify=1))
    except Exception:                     # noqa: B902 - best effort only
        pass


def _number(value):
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _terrain_source(snap):
    """Return the TerrainSource of the newest terrain input, or None if there is none."""
    settings = snap['settings']
    map_in, image, file_in = snap['map'], snap['image'], snap['file']
    candidates = []
    paired = None
    if image is not None and image[1] is None and map_in is not None:
        geometry = map_in[1]
        if image[2].shape == (geometry.height, geometry.width):
            paired = image
    if file_in is not None:
        candidates.append((file_in[0], 'file'))
    if map_in is not None:
        candidates.append((max(map_in[0], paired[0] if paired else -1), 'map'))
    if image is not None and image[1] is not None:
        candidates.append((image[0], 'image'))
    if not candidates:
        return None
    kind = max(candidates)[1]
    threats = file_in[1] if file_in is not None else {}
    common = {'peaks': tuple(threats.get('peaks', ())),
              'cones': tuple(threats.get('cones', ())),
              'no_fly': tuple(threats.get('no_fly', ()))}
    if kind == 'file':
        info = file_in[1]
        h_min = settings.h_min_m if info['h_min'] is None else info['h_min']
        return TerrainSource(info['dem'], None, h_min, name=info['name'], origin=info['origin'],
                             crs=info['crs'], description=info['description'], **common)
    if kind == 'map':
        _, geometry, values = map_in
        heights, blocked = values_to_terrain(
            values, settings.map_mode, scale_m=settings.elevation_scale_m,
            offset_m=settings.elevation_offset_m,
            occupied_threshold=settings.occupied_threshold, allow_unknown=settings.allow_unknown)
        description = f'map {geometry.width} x {geometry.height}'
        if paired is not None:
            heights, blocked = _merge_image(heights, blocked, paired[2])
            description += ' + elevation image'
    else:
        _, geometry, raw = image
        heights, blocked = _merge_image(None, None, raw)
        description = f'elevation image {geometry.width} x {geometry.height}'
    dem = Grid(heights, geometry.x0, geometry.y0, geometry.resolution, geometry.resolution)
    return TerrainSource(dem, blocked if blocked.any() else None, settings.h_min_m,
                         name=description, description=description, **common)


def _merge_image(heights, blocked, image):
    unknown = np.isnan(image)
    merged = image.copy()
    if unknown.all():
        raise ValueError('elevation image has no known pixel')
    merged[unknown] = np.nanmin(image)
    blocked = unknown if blocked is None else (blocked | unknown)
    return merged, blocked


def _publishable_points(env, result, config, settings):
    """
    Return ``(points, None)`` to publish for a verified plan, or ``(None, reason)``.

    The points are vertices of the verified dense path about ``path_spacing_m`` apart
    (default one terrain cell), at most ``max_path_poses``; the decimated polyline is
    verified with the plan's settings and, if a chord fails, the spacing is halved
    until the pose cap is reached.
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


def _with_default_altitude(point, env, agl):
    point = np.array(point, dtype=float)
    if point[2] == 0.0 and bool(env.terrain.contains(point[0], point[1])):
        point[2] = float(env.terrain.cell_max(point[0], point[1])) + agl
    return point


def _resolve_start(snap, env, settings):
    """Return (start, None) or (None, (code, reason))."""
    source = settings.start_source
    msg = snap['start_msg']
    file_in = snap['file']
    scenario_start = None if file_in is None else file_in[1].get('start')
    if source == 'topic' or (source == 'auto' and msg is not None):
        if msg is None:
            return None, (NO_START, "start_source is 'topic' but no start_pose or odom has "
                          'been received')
        xyz, frame_id, origin = msg
        if frame_id != settings.frame_id:
            return None, (TF_ERROR, f'{origin} frame {frame_id!r} is not the planning frame '
                          f'{settings.frame_id!r} (no tf2)')
        if not np.all(np.isfinite(xyz)):
            return None, (INVALID_START, f'{origin} position must be finite, got '
                          f'{np.asarray(xyz).tolist()}')
        if abs(xyz[2]) > MAX_ABS_ALTITUDE_M:
            return None, (INVALID_START, f'{origin} altitude {xyz[2]:.6g} m is beyond '
                          f'+-{MAX_ABS_ALTITUDE_M:g} m')
        if origin == 'odom':
            return np.asarray(xyz, dtype=float), None
        return _with_default_altitude(xyz, env, settings.default_altitude_agl_m), None
    if source == 'scenario' or (source == 'auto' and scenario_start is not None):
        if scenario_start is None:
            return None, (NO_START, 'the scenario has no start')
        return np.asarray(scenario_start, dtype=float), None
    return _with_default_altitude(settings.start, env, settings.default_altitude_agl_m), None


def _touches_blocked(grid, blocked, point):
    x, y = float(point[0]), float(point[1])
    if not bool(grid.contains(x, y)):
        return False                      # the planner reports *_OUTSIDE_MAP
    ny, nx = grid.shape
    i = min(max(int(math.floor((x - grid.x0) / grid.dx)), 0), nx - 2)
    j = min(max(int(math.floor((y - grid.y0) / grid.dy)), 0), ny - 2)
    return bool(blocked[j:j + 2, i:i + 2].any())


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
