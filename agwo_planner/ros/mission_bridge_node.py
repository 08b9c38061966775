# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ``mission_bridge`` executable: the planner's verified Path in, a MAVLink mission out.

Inputs: ``plan`` (nav_msgs/Path in the ENU ``map`` frame, the planner's output), the
terrain to verify against (``scenario_path`` / ``dem_path`` parameters, or the ``map``
OccupancyGrid and ``elevation`` Image topics, read by the planner's own
:mod:`.terrain_input`), and the planner's ``~/status`` (parameter
``planner_status_topic``).  Outputs: ``~/status`` (std_msgs/String holding JSON,
transient local; its ``verification`` holds the deviation, crash probabilities, costs,
home offset, RTL altitude and every flight part of the last check) and
``/diagnostics`` (``'<node>: mission'``); services ``~/upload`` and ``~/cancel``
(std_srvs/Trigger).  Parameters: :mod:`.bridge_params`.

Every Path is turned into a mission by the pure :mod:`.bridge_logic`, exactly as
``agwo mission`` does: the thinned polyline stays within ``max_deviation_h_m`` /
``max_deviation_v_m`` of the Path and, flown as straight legs with the track envelope
(``envelope_h_m`` / ``envelope_v_m``), must pass ``verify_path`` on the environment,
never exceed the Path's largest crash probability and cost at most ``cost_tolerance``
more (eq. 4); the takeoff, the first leg and the end action (``return``: a return path
planned and verified; ``rtl`` at the RTL altitude; ``land``; ``none``) are verified
too.  A mission is first built with the Path's start as home (and ``rtl_alt_m``); at
upload the vehicle's home and RTL altitude are read and the mission is rebuilt and
re-verified with them: no home, a home farther than ``max_home_offset_m`` from the
start (unless ``allow_home_offset``) or a failed check refuses the upload.  Without any
terrain the bridge refuses (``'no terrain to verify against'``) unless
``allow_unverified`` (then nothing around the mission is verified either).  When the
planner's status topic has a publisher (or a status was received), a Path is only
used once the planner's ``succeeded`` status names it (its ``path_stamp`` is the
Path's header stamp); a terminal planner status that does not, or none within
``planner_status_timeout_s``, refuses it.

Threading: the planner's :class:`~agwo_planner.ros.jobs.JobRunner`.  The Path, status
and service callbacks decide on the executor (the planner-status gate waits for
status messages and a one-shot timer, nothing polls); a job builds and uploads in a
worker thread and hands its progress and result back through a guard condition, whose
callback publishes.  A new Path (or ``~/cancel``) preempts the running job: its
cancel event reaches ``upload_mission`` (the vehicle is told
``MAV_MISSION_OPERATION_CANCELLED``) and its results are dropped, so a superseded or
cancelled upload can never report ``uploaded``; ``uploaded`` is published only after
``upload_mission`` returned (final ``MISSION_ACK`` ``MAV_MISSION_ACCEPTED`` and, with
``verify_download``, a matching download).

Link: one pymavlink connection is opened at the first upload and kept, with the
autopilot found by its heartbeat, for the next ones; a failed upload closes it.

Lifecycle: a ``rclpy.lifecycle.LifecycleNode`` like the planner; with ``autostart``
(default) it configures (loads the terrain file, creates topics and services) and
activates itself.  ``/diagnostics`` is an ordinary publisher, so a node whose
configuration failed still reports why.
"""

import collections
import json
import threading
import time

from agwo_planner.mavlink import uploader
from agwo_planner.ros import bridge_logic as logic
from agwo_planner.ros.bridge_logic import (BUILDING, CANCELLED, FAILED, IDLE, NO_TERRAIN,
                                           Plan, Refused, UPLOADED, UPLOADING)
from agwo_planner.ros.bridge_params import SCENARIO_OPTIONS, settings_from_values, SPECS
from agwo_planner.ros.conversions import (diagnostic_status, image_to_array,
                                          occupancy_grid_values, path_msg_to_array)
from agwo_planner.ros.jobs import DONE, JobRunner
from agwo_planner.ros.params import (descriptor, parameter_values,
                                     planner_options_to_parameters, validation_result)
from agwo_planner.ros.runtime import ManagedNode, spin_until_shutdown
from agwo_planner.ros.terrain_input import (raster_source, scenario_source, TerrainCache,
                                            TerrainStore)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger

__all__ = ['LATCHED', 'MissionBridgeNode', 'NO_TERRAIN', 'NODE_NAME', 'SPECS', 'main']

#: Default node name.
NODE_NAME = 'mission_bridge'
#: Planner statuses kept to match Paths against.
PLANNER_HISTORY = 32
#: Statuses kept in :attr:`MissionBridgeNode.status_log` (the topic itself is depth 1).
STATUS_HISTORY = 256
#: Shortest interval between two ``uploading`` progress statuses of one phase.
PROGRESS_PERIOD_S = 0.1
#: How long shutdown waits for a worker thread to notice its cancel event.
JOIN_TIMEOUT_S = 5.0


def _kept_for_late_joiners(depth):
    """Return a reliable, transient-local QoS keeping the last ``depth`` messages."""
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


#: ``~/status``, ``map`` and ``elevation``: the latest message, also for late joiners.
LATCHED = _kept_for_late_joiners(1)
#: The planner's ``~/status`` as the bridge reads it (the planner keeps a history).
PLANNER_STATUS_QOS = _kept_for_late_joiners(PLANNER_HISTORY)
_LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN,
           'ERROR': DiagnosticStatus.ERROR}


class _Request:
    """What one job does: build (``plan``) and maybe upload, or upload a built mission."""

    def __init__(self, plan, kind, settings, inputs, build=None, upload=False):
        self.plan = plan
        self.kind = kind                # 'plan' (a new Path) or 'upload' (~/upload)
        self.settings = settings
        self.inputs = inputs            # TerrainInputs snapshot at the start
        self.build = build              # a Build still valid for these settings and inputs
        self.upload = threading.Event()
        if upload:
            self.upload.set()
        self.last_progress = (None, 0.0)


class MissionBridgeNode(ManagedNode):
    """
    Verified nav_msgs/Path in, MAVLink mission out (see the module docstring).

    Built like any :class:`rclpy.lifecycle.LifecycleNode` (``context``,
    ``parameter_overrides``, ``cli_args`` ...); the name defaults to :data:`NODE_NAME`.
    """

    def __init__(self, node_name=NODE_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        values = {name: self.declare_parameter(name, spec.default, descriptor(spec)).value
                  for name, spec in SPECS.items()}
        # parameters given on the command line, in a params file or as overrides
        overrides = getattr(self, '_parameter_overrides', {}) or {}
        self._explicit = frozenset(name for name in SPECS if name in overrides)
        self._settings = None
        self._config_error = ''
        try:
            self._settings = settings_from_values(values, self._explicit)
        except ValueError as exc:
            self._config_error = f'invalid parameters: {exc}'
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._link = logic.Link()
        self._store, self._cache = TerrainStore(), TerrainCache()
        self._active, self._lifecycle = False, 'unconfigured'
        self._plan = None               # the latest Plan
        self._built = None              # (Plan, Build, build key, input versions)
        self._refusal = ''              # why the latest plan has no mission
        self._mission = None            # the latest plan's mission (as uploaded, once it is)
        self._pending_upload = False    # ~/upload called while the plan waits for its gate
        self._pending = None            # (Plan, timer): waiting for its planner status
        self._plan_counter = 0
        self._planner = collections.deque(maxlen=PLANNER_HISTORY)   # (index, status)
        self._planner_count = 0
        self._planner_topic = '' if self._settings is None else \
            self._settings.planner_status_topic
        self._stats = {'uploads': 0, 'failures': 0, 'cancelled': 0, 'refused': 0,
                       'stale_results': 0, 'last_latency_s': None, 'last_upload_s': None}
        self._status = {}
        self._history = collections.deque(maxlen=STATUS_HISTORY)   # (monotonic, status)
        self._entities = ([], [])      # (subscriptions, services) while configured
        self._status_pub = None

        self._cb_main = MutuallyExclusiveCallbackGroup()
        self._guard = self.create_guard_condition(self._on_worker_events,
                                                  callback_group=self._cb_main)
        self._runner = JobRunner(self._work, self._guard.trigger,
                                 lambda job, exc: ('error', exc), name='agwo_mission')
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        period = float(values['diagnostics_period_s'])
        self.create_timer(period, self._on_timer, callback_group=MutuallyExclusiveCallbackGroup())
        if self._config_error:
            self.get_logger().error(self._config_error)
            self._publish_status(FAILED, self._config_error)
        elif values['autostart'] and \
                self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
            self.trigger_activate()

    # ------------------------------------------------------------------ parameters

    def _validate_parameters(self, params):
        explicit = self._explicit | {p.name for p in params}
        return validation_result(lambda values: settings_from_values(values, explicit),
                                 parameter_values(self, SPECS, params))

    def _apply_parameters(self, params):
        self._explicit |= {p.name for p in params if p.name in SPECS}
        try:
            self._settings = settings_from_values(parameter_values(self, SPECS),
                                                  self._explicit)
        except ValueError as exc:           # cannot happen after validation
            self.get_logger().error(f'parameters not applied: {exc}')

    # ------------------------------------------------------------------ lifecycle

    def on_configure(self, state):
        """Load the terrain file and create the topics and services."""
        try:
            self._load_file(self._settings.terrain)
        except Exception as exc:            # noqa: B902 - rclpy would swallow it silently
            self._config_error = f'cannot load the terrain: {exc}'
            self.get_logger().error(self._config_error)
            self._publish_status(FAILED, self._config_error)
            return TransitionCallbackReturn.FAILURE
        group = self._cb_main
        self._status_pub = self.create_lifecycle_publisher(String, '~/status', LATCHED)
        subscriptions = [
            self.create_subscription(Path, 'plan', self._on_plan, 10, callback_group=group),
            self.create_subscription(OccupancyGrid, 'map', self._on_map, LATCHED,
                                     callback_group=group),
            self.create_subscription(Image, 'elevation', self._on_elevation, LATCHED,
                                     callback_group=group)]
        if self._planner_topic:
            subscriptions.append(self.create_subscription(
                String, self._planner_topic, self._on_planner_status, PLANNER_STATUS_QOS,
                callback_group=group))
        self._entities = (subscriptions, [
            self.create_service(Trigger, '~/upload', self._on_upload, callback_group=group),
            self.create_service(Trigger, '~/cancel', self._on_cancel, callback_group=group)])
        self._lifecycle = 'inactive'
        return TransitionCallbackReturn.SUCCESS

    def _load_file(self, terrain):
        """Load scenario_path / dem_path (read-only parameters) into the terrain store."""
        if terrain.scenario_path:
            from agwo_planner.env.scenario import load_scenario

            scenario = load_scenario(terrain.scenario_path)
            options = {k: v for k, v in scenario.planner_options.items()
                       if k in SCENARIO_OPTIONS}
            changes = [Parameter(name, value=value)
                       for name, value in planner_options_to_parameters(options).items()
                       if self.get_parameter(name).value == SPECS[name].default]
            for result in self.set_parameters(changes):
                if not result.successful:
                    raise ValueError(f'scenario {terrain.scenario_path}: option rejected: '
                                     f'{result.reason}')
            self._store.set_file(scenario_source(scenario, terrain.scenario_path))
        elif terrain.dem_path:
            from agwo_planner.env.raster import load_raster

            raster = load_raster(terrain.dem_path,
                                 target_resolution=terrain.dem_resolution_m or None)
            self._store.set_file(raster_source(raster, terrain.h_min_m))

    def on_activate(self, state):
        """Enable the status publisher and start accepting plans."""
        result = super().on_activate(state)
        self._active = True
        self._lifecycle = 'active'
        settings = self._settings
        self._publish_status(IDLE, 'waiting for a plan')
        self.get_logger().info(
            f'ready: {settings.autopilot.value} missions, altitude {settings.alt_frame.value}, '
            f'end {settings.end_action.value}, '
            f'{"auto upload" if settings.auto_upload else "upload on ~/upload"} to '
            f'{settings.url}; terrain: {self._store.inputs.summary()}')
        return result

    def on_deactivate(self, state):
        """Cancel the running job and stop accepting plans."""
        self._stop('node deactivated')
        self._lifecycle = 'inactive'
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        """Destroy the topics and services and forget the inputs."""
        return self._teardown('unconfigured')

    def on_shutdown(self, state):
        """Cancel the running job and destroy the topics and services."""
        return self._teardown('finalized')

    def _stop(self, reason):
        self._active = False
        self._drop_pending()
        if self._runner.cancel() is not None and self.context.ok():
            self.get_logger().info(f'upload job cancelled: {reason}')
        self._runner.join(JOIN_TIMEOUT_S)

    def _teardown(self, lifecycle):
        self._stop('node shutting down')
        subscriptions, services = self._entities
        self._entities = ([], [])
        for subscription in subscriptions:
            self.destroy_subscription(subscription)
        for service in services:
            self.destroy_service(service)
        if self._status_pub is not None:
            self.destroy_lifecycle_publisher(self._status_pub)
            self._status_pub = None
        self._store.clear()
        self._cache.clear()
        self._plan = self._built = self._mission = None
        self._lifecycle = lifecycle
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self):
        """Cancel and join the workers, close the MAVLink connection, destroy the node."""
        self._stop('node destroyed')
        with self._link.lock:
            self._link.close(final=True)
        super().destroy_node()

    # ------------------------------------------------------------------ terrain inputs

    def _refuse_input(self, what, exc):
        reason = f'{what} rejected: {exc}'
        self.get_logger().error(reason)
        self._publish_status(self._status.get('state', IDLE), reason)

    def _on_map(self, msg):
        try:
            geometry, values = occupancy_grid_values(msg)
            mode = self._store.set_map(geometry, values, msg.header.frame_id,
                                       self._settings.terrain)
        except ValueError as exc:
            self._refuse_input('map', f'{exc}; keeping the previous terrain')
            return
        if mode is not None:
            self.get_logger().info(f'map {geometry.width} x {geometry.height} cells at '
                                   f'{geometry.resolution:g} m ({mode})')

    def _on_elevation(self, msg):
        terrain = self._settings.terrain
        try:
            heights = image_to_array(msg, flip_rows=terrain.elevation_flip_rows)
            changed = self._store.set_image(heights, msg.header.frame_id, terrain)
        except ValueError as exc:
            self._refuse_input('elevation', exc)
            return
        if changed:
            self.get_logger().info(f'elevation image {heights.shape[1]} x {heights.shape[0]}')

    # ------------------------------------------------------------------ planner status gate

    def _on_planner_status(self, msg):
        try:
            status = json.loads(msg.data)
        except ValueError:
            self.get_logger().warning(f'planner status is not JSON: {msg.data[:80]!r}')
            return
        if not isinstance(status, dict):
            return
        self._planner_count += 1
        self._planner.append((self._planner_count, status))
        if self._pending is not None:
            self._gate(self._pending[0])

    def _planner_available(self):
        if not self._planner_topic:
            return False
        if self._planner:
            return True
        try:
            return self.count_publishers(self._planner_topic) > 0
        except Exception:                   # noqa: B902 - context shutting down
            return False

    def _gate(self, plan):
        """Start, refuse or keep waiting for a plan by the planner's statuses."""
        verdict = logic.planner_verdict(plan, list(self._planner), self._planner_available())
        if verdict.kind == 'wait':
            return False
        self._drop_pending()
        if verdict.kind == 'refuse':
            self._refuse(plan, verdict.text)
        else:
            self._start(plan, 'plan', self._settings.auto_upload, note=verdict.text,
                        goal_id=verdict.goal_id)
        return True

    def _drop_pending(self):
        if self._pending is not None:
            self.destroy_timer(self._pending[1])
            self._pending = None

    def _on_gate_timeout(self, plan):
        if self._pending is None or self._pending[0] is not plan:
            return
        if not self._gate(plan):
            self._drop_pending()
            self._refuse(plan, f'no planner status names this path within '
                               f'{self._settings.planner_status_timeout_s:g} s '
                               f'({self._planner_topic}): not a verified planner output')

    # ------------------------------------------------------------------ plan, services

    def _on_plan(self, msg):
        if not self._active:
            self.get_logger().warning('plan ignored: the node is not active',
                                      throttle_duration_sec=5.0)
            return
        self._plan_counter += 1
        stamp = msg.header.stamp
        plan = Plan(self._plan_counter, path_msg_to_array(msg),
                    stamp.sec * 1_000_000_000 + stamp.nanosec, time.monotonic(),
                    self._planner_count)
        self._cancel(f'superseded by plan {plan.number}')
        self._plan, self._built, self._refusal, self._mission = plan, None, '', None
        problem = logic.plan_problem(plan.path, msg.header.frame_id, self._settings)
        if problem:
            self._refuse(plan, problem)
        elif not self._settings.planner_status_topic or not self._gate(plan):
            if self._settings.planner_status_topic:
                timer = self.create_timer(self._settings.planner_status_timeout_s,
                                          lambda: self._on_gate_timeout(plan),
                                          callback_group=self._cb_main)
                self._pending = (plan, timer)
                self._publish_status(BUILDING, 'waiting for the planner status', plan=plan)
            else:
                self._start(plan, 'plan', self._settings.auto_upload)

    def _on_upload(self, request, response):
        job = self._runner.current
        running = None if job is None else (job.request.plan.number,
                                            job.request.upload.is_set())
        if self._pending is not None:
            running = (self._pending[0].number, False)
        build = self._valid_build()
        stale = build is None and self._built is not None and self._built[0] is self._plan
        action, message = logic.upload_decision(self._plan, build, self._refusal, running,
                                                stale)
        if self._config_error or not self._active:
            action, message = 'refuse', self._config_error or 'node is not active'
        if action == 'flag' and job is not None:
            job.request.upload.set()
        elif action == 'flag':
            self._pending_upload = True
        elif action == 'start':
            self._start(self._plan, 'upload', True, build=build)
        response.success, response.message = action != 'refuse', message
        self.get_logger().info(f'~/upload: {message}')
        return response

    def _on_cancel(self, request, response):
        job = self._runner.current
        plan = self._pending[0] if self._pending is not None else (
            None if job is None else job.request.plan)
        if plan is None:
            response.success, response.message = False, 'nothing to cancel'
        else:
            response.success, response.message = True, f'cancelling plan {plan.number}'
            self._cancel('cancelled by ~/cancel')
        self.get_logger().info(f'~/cancel: {response.message}')
        return response

    # ------------------------------------------------------------------ jobs (executor side)

    def _valid_build(self):
        """Return the latest plan's Build if the settings and terrain are unchanged."""
        if self._built is None or self._built[0] is not self._plan:
            return None
        _, build, key, versions = self._built
        if key != self._settings.build_key or versions != self._store.inputs.versions:
            return None
        return build

    def _refuse(self, plan, reason, verified=False, report=None):
        self._refusal = reason
        self._stats['refused'] += 1
        self.get_logger().error(f'plan {plan.number} refused: {reason}')
        self._publish_status(FAILED, reason, plan=plan, verified=verified, report=report)

    def _cancel(self, reason):
        plan = None
        if self._pending is not None:
            plan = self._pending[0]
            self._drop_pending()
        job = self._runner.cancel()
        if job is not None:
            plan = job.request.plan
        if plan is not None:
            self._stats['cancelled'] += 1
            self.get_logger().info(f'plan {plan.number}: {reason}')
            self._publish_status(CANCELLED, reason, plan=plan)

    def _start(self, plan, kind, upload, build=None, note='', goal_id=None):
        upload = upload or self._pending_upload
        self._pending_upload = False
        request = _Request(plan, kind, self._settings, self._store.inputs, build, upload)
        request.note, request.goal_id = note, goal_id
        self._runner.start(request, kind)
        self._publish_status(BUILDING if kind == 'plan' else UPLOADING,
                             'building the mission' if kind == 'plan' else 'upload started',
                             plan=plan, note=note, goal_id=goal_id)

    def _on_worker_events(self):
        for event in self._runner.drain():
            request = event.job.request
            if not event.current:
                if event.kind == DONE:
                    self._stats['stale_results'] += 1
                if event.kind == DONE and event.payload[0] == UPLOADED:
                    self.get_logger().warning(f'plan {request.plan.number}: the upload '
                                              'completed after it was superseded or '
                                              'cancelled; not reported')
                continue
            if event.kind == 'built':
                self._built = (request.plan, event.payload, request.settings.build_key,
                               request.inputs.versions)
                self._mission = event.payload.mission
            elif event.kind == 'progress':
                phase, message, mission, report = event.payload
                self._publish_status(UPLOADING, message, plan=request.plan, mission=mission,
                                     report=report, phase=phase, request=request)
            elif event.kind == DONE:
                self._finish(request, *event.payload)

    def _finish(self, request, state, payload):
        plan = request.plan
        if state == 'ready' and request.upload.is_set():
            self._start(plan, 'upload', True, build=payload, note=request.note,
                        goal_id=request.goal_id)
            return
        if state == 'ready':
            self._publish_status(IDLE, f'mission of {len(payload.mission.items)} items ready; '
                                       'call ~/upload to upload it', plan=plan,
                                 mission=payload.mission, report=payload.report,
                                 verified=payload.verified, request=request)
            return
        if state == UPLOADED:
            mission, report, result, verified = payload
            self._mission = mission
            latency = time.monotonic() - plan.received if request.kind == 'plan' else None
            self._stats.update(uploads=self._stats['uploads'] + 1,
                               last_upload_s=result.duration_s, last_latency_s=latency)
            text = (f'{result.count} items accepted by {result.target.autopilot_name} system '
                    f'{result.target.system}')
            log = self.get_logger().info if verified else self.get_logger().warning
            log(f'plan {plan.number}: uploaded: {text}' + ('' if verified else
                                                           ' (UNVERIFIED mission)'))
            self._publish_status(UPLOADED, text, plan=plan, mission=mission, report=report,
                                 verified=verified, result=result, result_name=result.ack,
                                 duration_s=result.duration_s, latency_s=latency,
                                 request=request)
            return
        state, fields = logic.outcome(payload)
        if fields.pop('refused', False):
            self._built = None
            self._refuse(plan, fields['reason'], fields.get('verified'),
                         report=getattr(payload, 'report', None))
            return
        self._stats['failures' if state == FAILED else 'cancelled'] += 1
        log = self.get_logger().error if state == FAILED else self.get_logger().info
        log(f'plan {plan.number}: {state}: {fields["reason"]}')
        build = self._valid_build()
        self._publish_status(state, fields.pop('reason'), plan=plan, request=request,
                             mission=None if build is None else build.mission,
                             verified=None if build is None else build.verified, **fields)

    # ------------------------------------------------------------------ jobs (worker side)

    def _work(self, job):
        """Build (kind ``plan``) and upload if asked; runs in the worker thread."""
        request = job.request
        settings, path = request.settings, request.plan.path
        build = request.build
        if build is None:
            try:
                terrain, key = self._cache.terrain(request.inputs, settings.terrain, job.event)
            except ValueError as exc:
                raise Refused(f'the terrain cannot be used: {exc}', verified=False) from None
            if key is None:                 # preempted before the terrain was built
                raise uploader.MissionCancelledError('cancelled before the build',
                                                     phase='build', result_name='CANCELLED')
            build = logic.build_mission_for_plan(path, settings, terrain)
            self._runner.post(job, 'built', build)
        if not request.upload.is_set():
            return 'ready', build

        def progress(phase, message, mission, detail):
            last_phase, last_time = request.last_progress
            now = time.monotonic()
            if detail is not None and phase == last_phase and \
                    now - last_time < PROGRESS_PERIOD_S and detail.done != detail.total:
                return
            request.last_progress = (phase, now)
            self._runner.post(job, 'progress', (phase, message, mission, build.report))

        mission, report, result = logic.upload(self._link, build, path, settings, job.event,
                                               progress)
        return UPLOADED, (mission, report, result, build.verified)

    # ------------------------------------------------------------------ status, diagnostics

    def _publish_status(self, state, reason, *, plan=None, request=None, mission=None,
                        report=None, verified=None, **fields):
        build = None
        if self._built is not None and plan is not None and self._built[0] is plan:
            build = self._built[1]
        if build is not None:
            mission = build.mission if mission is None else mission
            report = build.report if report is None else report
            verified = build.verified if verified is None else verified
        if request is not None:
            fields.setdefault('note', request.note)
            fields.setdefault('goal_id', request.goal_id)
        status = logic.status_message(
            state, reason, settings=self._settings, plan=plan, mission=mission, report=report,
            verified=verified, stamp=self.get_clock().now().nanoseconds * 1e-9, **fields)
        self._status = status
        self._history.append((time.monotonic(), status))
        if self._status_pub is not None and self._active:
            try:
                self._status_pub.publish(String(data=json.dumps(status)))
            except Exception:               # noqa: B902 - context shutting down
                pass
        self._publish_diagnostics()

    def _on_timer(self):
        if self._runner.rewake():
            self.get_logger().warning('worker events waited without a wakeup: woke the '
                                      'executor again')
        self._publish_diagnostics()

    def _publish_diagnostics(self):
        status, settings = dict(self._status), self._settings
        level = logic.diagnostic_level(status, self._config_error)
        message = self._config_error or status.get('state', IDLE) + (
            f': {status["reason"]}' if status.get('reason') else '')
        values = {key: status.get(key) for key in (
            'state', 'reason', 'plan_id', 'goal_id', 'items', 'verified', 'result_name', 'seq',
            'autopilot', 'url')}
        values.update(self.statistics)
        values.update(lifecycle=self._lifecycle, terrain=self._store.inputs.summary(),
                      connected=self._link.conn is not None,
                      planner_status=('not checked' if not self._planner_topic else
                                      f'{len(self._planner)} received'),
                      allow_unverified=None if settings is None else settings.allow_unverified)
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status.append(diagnostic_status(f'{self.get_name()}: mission', _LEVELS[level],
                                              message[:500], values))
        try:
            self._diag_pub.publish(array)
        except Exception:                   # noqa: B902 - context shutting down
            pass

    # ------------------------------------------------------------------ accessors

    status = property(lambda self: dict(self._status),
                      doc='The last ``~/status`` dict published (a copy).')
    status_log = property(lambda self: list(self._history),
                          doc='The last ``(time.monotonic(), status)`` pairs, oldest first.')
    mission = property(lambda self: self._mission,
                       doc="The latest plan's Mission (as uploaded, once it was), or None.")
    lifecycle_state = property(lambda self: self._lifecycle,
                               doc='``unconfigured``, ``inactive``, ``active`` or '
                                   '``finalized``.')
    statistics = property(lambda self: dict(self._stats, rewakes=self._runner.rewakes),
                          doc='Counters and timings (uploads, failures, latencies).')
    configure_error = property(lambda self: self._config_error,
                               doc="Why the parameters or the terrain file were refused ('' "
                                   'if they were not).')

    @property
    def inputs(self):
        """Return the inputs held: ``map``, ``elevation``, ``file``, versions, statuses."""
        inputs = self._store.inputs
        return {'map': inputs.grid is not None, 'elevation': inputs.image is not None,
                'file': inputs.file is not None,
                'terrain_version': max((v for v in inputs.versions if v is not None),
                                       default=0),
                'planner_statuses': len(self._planner)}


def main(args=None):
    """Spin a bridge on the command line ``args`` (default sys.argv) until shutdown: 0."""
    return spin_until_shutdown(MissionBridgeNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
