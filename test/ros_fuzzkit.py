# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Seeded hostile ROS messages for the planner node, and a driver that feeds them to one.

Generators return ``(topic, message, label)``: OccupancyGrids with wrong sizes,
NaN/inf/huge resolutions and origins, huge size claims, rotated or tilted origins,
bad frames and unflyable values; 32FC1 Images with wrong encodings, sizes, steps and
absurd values; PoseStamped goals and starts and Odometry with NaN, huge, outside,
underground positions and other frames; and valid messages in between so that
plans happen.  :class:`FuzzRun` sends them one at a time to a :class:`PlannerNode`
in this process, waits for the node to take each one (an input version, a status or
the stored start), and checks every published Path against a terrain rebuilt from
the last map the node accepted (blocked cells as towers), independently of the node.
Used by test/test_ros_fuzz.py (a fast subset) and scripts/fuzz_ros.py.
"""

import collections
import json
import math
import threading
import time

from agwo_planner.env.model import Environment, Grid
from agwo_planner.planning.verify import verify_path
from agwo_planner.ros.conversions import array_to_image, heights_to_occupancy_grid
from agwo_planner.ros.planner_node import PlannerNode, STATUS_QOS
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
import numpy as np
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import String

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The fuzzed map: 40 x 30 cells of 25 m, 1 m per value step.
NX, NY, CELL = 40, 30, 25.0
#: Fast plans (the fuzz is about input handling, not plan quality).
PARAMS = {'pop_size': 10, 'max_iter': 30, 'time_budget_s': 1.0, 'seed': 7,
          'elevation_scale_m': 1.0, 'default_altitude_agl_m': 30.0, 'start_x': 60.0,
          'start_y': 60.0, 'max_path_poses': 400, 'map_mode': 'elevation'}
FINAL = ('succeeded', 'failed', 'cancelled')
#: Longest wait for a goal's final status (a 1e6 m climb over walls plans for ~40 s on a
#: loaded 2-core machine: the planner's dense verification is outside its time budget).
GOAL_TIMEOUT_S = 180.0
WALL = 1.0e7                      # truth terrain of blocked cells: no path may pass them


def _pick(rng, options):
    return options[int(rng.integers(len(options)))]


def _heights(rng):
    xs = (np.arange(NX) + 0.5) * CELL
    ys = (np.arange(NY) + 0.5) * CELL
    gx, gy = np.meshgrid(xs, ys)
    h = np.zeros((NY, NX))
    for _ in range(int(rng.integers(0, 4))):
        cx, cy = rng.uniform(0, NX * CELL), rng.uniform(0, NY * CELL)
        h += rng.uniform(5, 80) * np.exp(-((gx - cx) ** 2 + (gy - cy) ** 2)
                                         / rng.uniform(50, 200) ** 2)
    return np.round(np.clip(h, 0, 100))


def good_map(rng):
    """
    Return a valid elevation map with random hills and sometimes unknown cells.

    Parameters
    ----------
    rng : numpy.random.Generator
        Randomness.

    Returns
    -------
    nav_msgs.msg.OccupancyGrid
        The map.

    """
    blocked = None
    if rng.random() < 0.3:
        blocked = np.zeros((NY, NX), bool)
        i = int(rng.integers(5, NX - 5))
        blocked[int(rng.integers(0, NY // 2)):, i:i + 2] = True
    return heights_to_occupancy_grid(_heights(rng), resolution=CELL, origin_x=0.0,
                                     origin_y=0.0, scale_m=1.0, blocked=blocked)


def _quaternion(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def hostile_map(rng):
    """
    Return a malformed or hostile OccupancyGrid and a label saying how.

    Parameters
    ----------
    rng : numpy.random.Generator
        Randomness.

    Returns
    -------
    msg : nav_msgs.msg.OccupancyGrid
        The map.
    label : str
        The mutation.

    """
    msg = good_map(rng)
    kind = _pick(rng, ('short_data', 'long_data', 'tiny', 'huge_claim', 'resolution',
                       'origin', 'yaw', 'tilt', 'quaternion', 'frame', 'unflyable',
                       'random_values'))
    info = msg.info
    if kind == 'short_data':
        msg.data = msg.data[:int(rng.integers(0, NX * NY))]
    elif kind == 'long_data':
        msg.data = bytes(msg.data) + bytes(int(rng.integers(1, 100)))
    elif kind == 'tiny':
        info.width, info.height = _pick(rng, ((0, 0), (1, 30), (40, 1), (0, 5)))
    elif kind == 'huge_claim':
        info.width, info.height = _pick(rng, ((100000, 100000), (2 ** 31, 2), (50000, 600),
                                              (4294967295, 4294967295)))
    elif kind == 'resolution':
        info.resolution = _pick(rng, (math.nan, math.inf, -math.inf, 0.0, -25.0, 1e-300,
                                      1e300, 5e-324))
    elif kind == 'origin':
        setattr(info.origin.position, _pick(rng, ('x', 'y', 'z')),
                _pick(rng, (math.nan, math.inf, -math.inf, 1e300, -1e300, 1e15)))
    elif kind in ('yaw', 'tilt'):
        angle = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-5.5, 0.5))
        roll, pitch = (angle, 0.0) if kind == 'tilt' and rng.random() < 0.5 else (
            (0.0, angle) if kind == 'tilt' else (0.0, 0.0))
        q = _quaternion(roll, pitch, angle if kind == 'yaw' else 0.0)
        o = info.origin.orientation
        o.x, o.y, o.z, o.w = q
    elif kind == 'quaternion':
        o = info.origin.orientation
        o.x, o.y, o.z, o.w = _pick(rng, ((0.0, 0.0, 0.0, 0.0), (math.nan, 0.0, 0.0, 1.0),
                                         (0.0, 0.0, 0.0, math.inf), (0.0, 0.0, 0.0, -1.0),
                                         (0.0, 0.0, 0.0, 1e-300), (0.0, 0.0, 0.0, 7.0)))
    elif kind == 'frame':
        msg.header.frame_id = _pick(rng, ('', 'odom', 'base_link', ' map', 'MAP', 'm\u00e4p'))
    elif kind == 'unflyable':
        msg.data = np.full(NX * NY, _pick(rng, (-1, -128, -5)), np.int8).tobytes()
    else:
        msg.data = rng.integers(-128, 128, NX * NY).astype(np.int8).tobytes()
    return msg, f'map:{kind}'


def hostile_image(rng):
    """
    Return a malformed, absurd or valid 32FC1 elevation image and a label.

    Parameters
    ----------
    rng : numpy.random.Generator
        Randomness.

    Returns
    -------
    msg : sensor_msgs.msg.Image
        The image.
    label : str
        The mutation.

    """
    heights = _heights(rng) + rng.uniform(0.0, 0.9)
    kind = _pick(rng, ('valid', 'valid_nan', 'encoding', 'size', 'step', 'data',
                       'absurd', 'inf', 'all_nan', 'frame', 'bigendian'))
    if kind == 'valid_nan':
        heights[int(rng.integers(0, NY)):, int(rng.integers(0, NX - 2)):][:, :2] = math.nan
    if kind == 'absurd':
        heights.flat[int(rng.integers(heights.size))] = float(
            rng.choice([-1, 1]) * _pick(rng, (1.0001e5, 3e38, 1e20, 2e5)))
    elif kind == 'inf':
        heights.flat[int(rng.integers(heights.size))] = float(rng.choice([-1, 1]) * math.inf)
    elif kind == 'all_nan':
        heights[:] = math.nan
    elif kind == 'size':
        heights = heights[:int(rng.integers(1, NY)), :int(rng.integers(1, NX))]
    msg = array_to_image(heights)
    if kind == 'encoding':
        msg.encoding = _pick(rng, ('mono8', 'rgb8', '32FC3', '', '64FC1', '16UC1', '32fc1 '))
    elif kind == 'step':
        msg.step = _pick(rng, (0, 4, msg.step - 1, msg.step + 4, 2 ** 32 - 1))
    elif kind == 'data':
        msg.data = bytes(msg.data)[:int(rng.integers(0, len(msg.data)))]
    elif kind == 'frame':
        msg.header.frame_id = _pick(rng, ('', 'odom', 'camera'))
    elif kind == 'bigendian':
        msg.is_bigendian = 1              # the bytes are little endian: garbage heights
    return msg, f'image:{kind}'


def _position(rng):
    kind = _pick(rng, ('valid', 'valid', 'valid', 'nan', 'inf', 'huge', 'outside', 'under',
                       'high', 'edge'))
    x, y = rng.uniform(30.0, NX * CELL - 30.0), rng.uniform(30.0, NY * CELL - 30.0)
    z = 0.0 if rng.random() < 0.7 else float(rng.uniform(120.0, 300.0))
    if kind == 'nan':
        x = math.nan
    elif kind == 'inf':
        z = _pick(rng, (math.inf, -math.inf))
    elif kind == 'huge':
        x, y = _pick(rng, ((1e300, 0.0), (-1e15, 1e15), (1.7e308, 1.7e308)))
    elif kind == 'outside':
        x = _pick(rng, (-500.0, NX * CELL + 100.0, 5.0, NX * CELL - 5.0))
    elif kind == 'under':
        z = _pick(rng, (-100.0, 1.0, 5.0))
    elif kind == 'high':
        z = _pick(rng, (1e6, 5e4, 1e12))
    elif kind == 'edge':
        x, y = 12.5, NY * CELL - 12.5
    return (x, y, z), kind


def _frame(rng):
    return 'map' if rng.random() < 0.85 else _pick(rng, ('odom', '', 'base_link', 'world'))


def hostile_pose(rng):
    """
    Return a PoseStamped with a hostile or valid position and frame, and a label.

    Parameters
    ----------
    rng : numpy.random.Generator
        Randomness.

    Returns
    -------
    msg : geometry_msgs.msg.PoseStamped
        The pose.
    label : str
        The mutation.

    """
    (x, y, z), kind = _position(rng)
    msg = PoseStamped()
    msg.header.frame_id = _frame(rng)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    if rng.random() < 0.1:
        msg.pose.orientation.w = math.nan
    else:
        msg.pose.orientation.w = 1.0
    return msg, f'{kind}:{msg.header.frame_id or "empty"}'


def hostile_odom(rng):
    """
    Return an Odometry with a hostile or valid position and frame, and a label.

    Parameters
    ----------
    rng : numpy.random.Generator
        Randomness.

    Returns
    -------
    msg : nav_msgs.msg.Odometry
        The odometry.
    label : str
        The mutation.

    """
    (x, y, z), kind = _position(rng)
    msg = Odometry()
    msg.header.frame_id = _frame(rng)
    if z == 0.0:
        z = 150.0                         # odometry altitude is absolute
    msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = x, y, z
    msg.pose.pose.orientation.w = 1.0
    return msg, f'odom:{kind}'


#: Message kinds and their weights.
KINDS = (('map', 0.12), ('good_map', 0.08), ('image', 0.15), ('goal', 0.40),
         ('start', 0.15), ('odom', 0.10))


def truth_environment(values, image=None):
    """
    Rebuild the terrain of the node's map values (and paired image) without the node's code.

    Parameters
    ----------
    values : numpy.ndarray
        int8 cell values the node holds, shape ``(NY, NX)`` (1 m per value step).
    image : numpy.ndarray, optional
        Paired elevation image heights of the same shape (NaN = not flyable).

    Returns
    -------
    Environment
        Terrain with every unknown cell raised to :data:`WALL`.

    """
    heights = values.astype(float)
    blocked = values < 0
    if image is not None:
        blocked = blocked | np.isnan(image)
        heights = image
    heights = np.where(blocked, WALL, heights)
    return Environment.from_dem(Grid(heights, CELL / 2, CELL / 2, CELL, CELL))


def rss_mb(field='VmRSS'):
    """
    Return a memory figure of this process in MB.

    Parameters
    ----------
    field : str
        ``VmRSS`` (current) or ``VmHWM`` (peak) of /proc/self/status.

    Returns
    -------
    float
        Megabytes.

    """
    with open('/proc/self/status') as f:
        for line in f:
            if line.startswith(field + ':'):
                return int(line.split()[1]) / 1024.0
    return math.nan


def spin_in_threads(context, nodes):
    """
    Spin every node on its own MultiThreadedExecutor thread.

    Parameters
    ----------
    context : rclpy.context.Context
        The nodes' context.
    nodes : sequence of rclpy.node.Node
        The nodes.

    Returns
    -------
    callable
        ``stop()``: shuts the executors down, destroys the nodes, shuts the context
        down and joins the spin threads (in that order).

    """
    executors, threads = [], []
    for node in nodes:
        executor = MultiThreadedExecutor(context=context)
        executor.add_node(node)
        thread = threading.Thread(target=executor.spin, daemon=True)
        thread.start()
        executors.append(executor)
        threads.append(thread)

    def stop():
        for executor in executors:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown(context=context)
        for thread in threads:
            thread.join(10.0)

    return stop


class FuzzRun:
    """
    One planner node and a client on a private context, fed hostile messages.

    Parameters
    ----------
    context : rclpy.context.Context
        An initialised private context (its domain reserved by the caller).
    seed : int
        Seed of the message generators.

    """

    def __init__(self, context, seed):
        self.context = context
        self.rng = np.random.default_rng(seed)
        self.exceptions = []
        self.closing = False
        self.paths = []
        self.statuses = []
        self.changed = threading.Condition()
        self.messages = collections.Counter()
        self.labels = collections.Counter()
        self.answer_times = []
        self.wrong_successes = []
        self.node = PlannerNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in PARAMS.items()])
        self.client = rclpy.create_node('fuzz_client', context=context)
        c = self.client
        c.create_subscription(Path, 'plan', self._on_path, 50)
        c.create_subscription(String, '/agwo_planner/status', self._on_status, STATUS_QOS)
        self.pubs = {'map': c.create_publisher(OccupancyGrid, 'map', LATCHED),
                     'image': c.create_publisher(Image, 'elevation', LATCHED),
                     'goal': c.create_publisher(PoseStamped, 'goal_pose', 10),
                     'start': c.create_publisher(PoseStamped, 'start_pose', 10),
                     'odom': c.create_publisher(Odometry, 'odom', 10)}
        self.executors, self.threads = [], []
        for node in (self.node, self.client):
            self._spin(node)
        deadline = time.monotonic() + 10.0
        while not all(p.get_subscription_count() for p in self.pubs.values()):
            if time.monotonic() > deadline:
                raise RuntimeError('the planner node did not subscribe')
            time.sleep(0.01)

    def _spin(self, node):
        executor = MultiThreadedExecutor(context=self.context)
        executor.add_node(node)

        def spin():
            try:
                executor.spin()
            except Exception as exc:      # noqa: B902 - counted: a callback raised
                if not self.closing:
                    self.exceptions.append(repr(exc))

        thread = threading.Thread(target=spin, daemon=True)
        thread.start()
        self.executors.append(executor)
        self.threads.append(thread)

    def _on_status(self, msg):
        with self.changed:
            self.statuses.append((time.monotonic(), json.loads(msg.data)))
            self.changed.notify_all()

    def _on_path(self, msg):
        pts = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                        for p in msg.poses]).reshape(-1, 3)
        problem = None
        inputs = self.node.terrain_inputs             # what the node holds, unchanged
        held, image = inputs.grid, inputs.image       # until the next message is sent
        if held is None:
            problem = 'a Path was published without an accepted map'
        elif len(pts) > PARAMS['max_path_poses']:
            problem = f'{len(pts)} poses > max_path_poses'
        else:
            paired = None
            if (image is not None and image.geometry is None
                    and image.heights.shape == held.values.shape):
                paired = image.heights
            report = verify_path(truth_environment(held.values, paired), pts, d_t_min=10.0)
            if not report.ok:
                problem = report.reason
        with self.changed:
            self.paths.append(pts)
            if problem is not None:
                self.wrong_successes.append(problem)
            self.changed.notify_all()

    def _wait(self, predicate, timeout):
        with self.changed:
            return self.changed.wait_for(predicate, timeout)

    def _idle(self, timeout):
        return _poll(lambda: not self.node.busy, timeout)

    def send(self, topic, msg, label, timeout=GOAL_TIMEOUT_S):
        """
        Publish one message and wait until the node has taken it (and is idle again).

        Parameters
        ----------
        topic : str
            ``map``, ``image``, ``goal``, ``start`` or ``odom``.
        msg : object
            The message.
        label : str
            Its mutation (counted).
        timeout : float
            Longest wait in seconds.

        """
        node = self.node
        self.messages[topic] += 1
        self.labels[label] += 1
        count = len(self.statuses)
        version = node.terrain_inputs.versions
        goals = node.goals_received
        t0 = time.monotonic()
        self.pubs[topic].publish(msg)
        if topic == 'goal':
            goal = goals + 1
            ok = self._wait(lambda: any(s['goal_id'] == goal and s['state'] in FINAL
                                        and s['trigger'] == 'goal'
                                        for _, s in self.statuses[count:]), timeout)
            if ok:
                self.answer_times.append(time.monotonic() - t0)
            else:
                self.exceptions.append(f'goal {goal} ({label}): no final status in '
                                       f'{timeout} s')
        elif topic in ('map', 'image'):
            # taken: a new input version, or a refusal; an identical map changes nothing
            _poll(lambda: node.terrain_inputs.versions != version
                  or any(s['code'] == 'INVALID_MAP' for _, s in self.statuses[count:]), 2.0)
        else:
            _poll(lambda: node.start_input is not None and _same(node.start_input.xyz, msg), 2.0)
        if not self._idle(timeout):
            runner = node._runner
            raise AssertionError(
                f'{label}: the node is still busy {timeout} s later (current job '
                f'{runner.current}, events pending {runner.pending}, re-wakes '
                f'{runner.rewakes}, threads {[t.name for t in threading.enumerate()]})')
        # every Path of a success is checked before the next message can change the map
        self._wait(lambda: len(self.paths) >= self._published(), 2.0)

    def _published(self):
        return sum(1 for _, s in self.statuses if s['state'] == 'succeeded'
                   and not s['reason'].startswith('map updated;'))

    def step(self):
        """Send one seeded random message."""
        rng = self.rng
        kinds, weights = zip(*KINDS)
        kind = kinds[int(rng.choice(len(kinds), p=np.array(weights) / sum(weights)))]
        early = rng.random() < 0.5           # drawn always: the sequence depends on the seed only
        if kind == 'good_map' or self.node.terrain_inputs.grid is None and early:
            self.send('map', good_map(rng), 'map:valid')
        elif kind == 'map':
            self.send('map', *hostile_map(rng))
        elif kind == 'image':
            self.send('image', *hostile_image(rng))
        elif kind == 'odom':
            self.send('odom', *hostile_odom(rng))
        else:
            msg, label = hostile_pose(rng)
            self.send(kind, msg, f'{kind}:{label}')

    def alive(self, timeout=60.0):
        """
        Return True if the node still answers a parameter get and plans a valid goal.

        Parameters
        ----------
        timeout : float
            Longest wait for the plan in seconds.

        Returns
        -------
        bool
            Whether it is alive and well.

        """
        client = self.client.create_client(GetParameters, '/agwo_planner/get_parameters')
        try:
            if not client.wait_for_service(timeout_sec=5.0):
                return False
            done = threading.Event()
            future = client.call_async(GetParameters.Request(names=['pop_size']))
            future.add_done_callback(lambda _: done.set())
            if not done.wait(5.0) or future.result().values[0].integer_value != 10:
                return False
        finally:
            self.client.destroy_client(client)
        start = PoseStamped()
        start.header.frame_id = 'map'
        start.pose.position.x = start.pose.position.y = 60.0
        self.send('start', start, 'final:start')
        self.send('map', heights_to_occupancy_grid(np.zeros((NY, NX)), resolution=CELL,
                                                   origin_x=0.0, origin_y=0.0, scale_m=1.0),
                  'final:map')
        count = len(self.statuses)
        goal = PoseStamped()
        goal.header.frame_id = 'map'
        goal.pose.position.x, goal.pose.position.y = 900.0, 150.0
        self.send('goal', goal, 'final:goal', timeout)
        return any(s['state'] == 'succeeded' for _, s in self.statuses[count:])

    def report(self, alive):
        """
        Return the counts of the run as a dict (JSON-ready).

        Parameters
        ----------
        alive : bool
            Result of :meth:`alive`.

        Returns
        -------
        dict
            messages, labels, statuses by state and code, exceptions, wrong successes,
            paths, node alive, max goal -> answer time, peak RSS.

        """
        finals = collections.Counter(f'{s["state"]}:{s["code"]}' for _, s in self.statuses
                                     if s['state'] in FINAL)
        internal = [s['reason'] for _, s in self.statuses if s['code'] == 'INTERNAL_ERROR']
        return {'messages': sum(self.messages.values()), 'by_topic': dict(self.messages),
                'labels': dict(sorted(self.labels.items())),
                'statuses_by_code': dict(sorted(finals.items())),
                'exceptions': len(self.exceptions) + len(internal),
                'exception_details': (self.exceptions + internal)[:10],
                'paths_published': len(self.paths),
                'wrong_successes': len(self.wrong_successes),
                'wrong_success_details': self.wrong_successes[:10],
                'node_alive': bool(alive) and all(t.is_alive() for t in self.threads),
                'max_goal_to_answer_s': round(max(self.answer_times, default=0.0), 3),
                'goals_answered': len(self.answer_times),
                'peak_rss_mb': round(rss_mb('VmHWM'), 1)}

    def close(self):
        """Shut the executors down, destroy the nodes and join the spin threads."""
        self.closing = True
        for executor in self.executors:
            executor.shutdown()
        self.node.destroy_node()
        self.client.destroy_node()
        rclpy.shutdown(context=self.context)
        for thread in self.threads:
            thread.join(10.0)


def _poll(predicate, timeout):
    # for node state that no message announces (an input version, the stored start)
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


def _same(xyz, msg):
    p = msg.pose.pose.position if isinstance(msg, Odometry) else msg.pose.position
    return np.array_equal(np.asarray(xyz, float), [p.x, p.y, p.z], equal_nan=True)
