# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Pure conversions between ROS messages and the planner's arrays (no Node, no rclpy).

Map conventions (nav_msgs/OccupancyGrid, REP-103):

* ``data`` is row-major int8, row ``j`` runs along +y, column ``i`` along +x;
  ``info.origin`` is the pose of the outer corner of cell ``(0, 0)`` (no rotation
  is supported: a rotated origin is rejected with a reason).
* Cell ``(j, i)`` becomes terrain node ``(j, i)`` of a :class:`~agwo_planner.env.model.Grid`
  at the cell *centre* ``(origin.x + (i + 0.5) res, origin.y + (j + 0.5) res)``, so the
  planning area is the rectangle of cell centres (half a cell inside the map edge).
* ``map_mode='elevation'``: a cell value ``v`` in 0..100 is a height
  ``offset_m + v * scale_m``; negative values (-1 = unknown) are not flyable.
* ``map_mode='occupancy'``: cells with ``v >= occupied_threshold`` (and unknown cells,
  unless allowed) are not flyable; the ground is flat at ``offset_m`` (or comes from
  an elevation image).

Cells that are not flyable are *blocked*: :func:`add_walls` raises them to a wall
height at or above the altitude ceiling of the plan, so no path can pass them (the
wall also covers the cells around a blocked node, a conservative half-cell margin).

sensor_msgs/Image ``32FC1`` elevation: one float per cell in metres, NaN = unknown,
laid out like the OccupancyGrid data (row 0 = the southern row at the origin) unless
``flip_rows`` (row 0 = north, the usual picture orientation).
"""

from dataclasses import dataclass
import math

# The occupancy -> terrain conversion is pure (agwo_planner.env.occupancy); its names stay
# importable from here for the nodes.
from agwo_planner.env.occupancy import (add_walls, fuse, MAP_MODES,  # noqa: F401
                                        resolve_map_mode, TerrainSource, UNKNOWN,
                                        values_to_terrain, wall_height)
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np
from sensor_msgs.msg import Image
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

#: Largest accepted grid (cells); a bigger map is rejected instead of exhausting memory.
MAX_CELLS = 25_000_000
#: Largest tolerated rotation angle of a map origin, in radians (about 5e-3 m at 5 km).
ROTATION_TOLERANCE = 1e-6
#: Largest accepted magnitude of an elevation (image pixel or map height) in metres; beyond
#: it a value is a unit or encoding error (Earth's relief is within +-11 km).
MAX_ABS_ELEVATION_M = 1.0e5
#: Segments of the cone meshes drawn for threats.
CONE_SEGMENTS = 24


@dataclass(frozen=True)
class GridGeometry:
    """
    Geometry of a map grid.

    Attributes
    ----------
    width, height : int
        Number of cells along x and y.
    resolution : float
        Cell size in metres (> 0).
    origin_x, origin_y : float
        Outer corner of cell ``(0, 0)`` in metres.
    frame_id : str
        Frame of the map.

    """

    width: int
    height: int
    resolution: float
    origin_x: float
    origin_y: float
    frame_id: str = ''

    @property
    def x0(self):
        """Return the x of the centre of cell ``(0, 0)`` (terrain node ``(0, 0)``)."""
        return self.origin_x + 0.5 * self.resolution

    @property
    def y0(self):
        """Return the y of the centre of cell ``(0, 0)``."""
        return self.origin_y + 0.5 * self.resolution

    def node_index(self, x, y):
        """
        Return the ``(j, i)`` of the cell containing ``(x, y)``, or None outside the map.

        Parameters
        ----------
        x, y : float
            Coordinates in metres.

        Returns
        -------
        tuple of int or None
            Row and column.

        """
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        i = math.floor((x - self.origin_x) / self.resolution)
        j = math.floor((y - self.origin_y) / self.resolution)
        if 0 <= i < self.width and 0 <= j < self.height:
            return j, i
        return None

    def same_shape(self, other):
        """Return True when ``other`` has the same number of cells."""
        return other is not None and (self.width, self.height) == (other.width, other.height)


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value}')
    return value


def occupancy_grid_geometry(msg):
    """
    Validate the header and metadata of a nav_msgs/OccupancyGrid and return its geometry.

    Parameters
    ----------
    msg : nav_msgs.msg.OccupancyGrid
        The map.

    Returns
    -------
    GridGeometry
        Its geometry.

    Raises
    ------
    ValueError
        On a non-positive or non-finite resolution, an empty or too large grid,
        a data length other than width x height, a non-finite or rotated origin.

    """
    info = msg.info
    width, height = int(info.width), int(info.height)
    resolution = float(info.resolution)
    if not math.isfinite(resolution) or resolution <= 0.0:
        raise ValueError(f'map resolution must be a finite number > 0, got {resolution}')
    if width < 2 or height < 2:
        raise ValueError(f'map must have at least 2 x 2 cells, got width {width}, '
                         f'height {height}')
    if width * height > MAX_CELLS:
        raise ValueError(f'map has {width * height} cells; at most {MAX_CELLS} are supported')
    if len(msg.data) != width * height:
        raise ValueError(f'map data has {len(msg.data)} cells but width x height is '
                         f'{width} x {height} = {width * height}')
    origin = info.origin
    x = _finite('map origin x', origin.position.x)
    y = _finite('map origin y', origin.position.y)
    _finite('map origin z', origin.position.z)
    _check_identity(origin.orientation, 'map origin')
    return GridGeometry(width, height, resolution, x, y, msg.header.frame_id)


def rotation_angles(q):
    """
    Return the rotation angle and the roll, pitch and yaw of a quaternion, in radians.

    Parameters
    ----------
    q : geometry_msgs.msg.Quaternion
        Any non-zero, finite quaternion (normalised here).

    Returns
    -------
    angle : float
        Rotation angle about the quaternion's axis, in ``[0, pi]``.
    roll, pitch, yaw : float
        Intrinsic z-y'-x'' Euler angles (REP-103).

    Raises
    ------
    ValueError
        On a non-finite or zero quaternion.

    """
    values = np.array([q.x, q.y, q.z, q.w], dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f'orientation must be finite, got {values.tolist()}')
    norm = float(np.linalg.norm(values))
    if norm == 0.0:
        raise ValueError('orientation is a zero quaternion')
    x, y, z, w = values / norm
    # the angle from the vector part is exact near 0, unlike 2 acos(w)
    angle = 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return angle, roll, pitch, yaw


def _degrees(radians):
    value = math.degrees(radians)
    return f'{0.0 if abs(value) < 1e-9 else value:.6g}'


def _check_identity(q, what):
    try:
        angle, roll, pitch, yaw = rotation_angles(q)
    except ValueError as exc:
        raise ValueError(f'{what} {exc}') from None
    if angle <= ROTATION_TOLERANCE:
        return
    tolerance = f'tolerance {ROTATION_TOLERANCE:g} rad'
    if max(abs(roll), abs(pitch)) > ROTATION_TOLERANCE:
        raise ValueError(f'{what} is tilted (roll {_degrees(roll)} deg, pitch '
                         f'{_degrees(pitch)} deg, {tolerance}); a map must be '
                         'horizontal: publish it with an identity origin orientation')
    raise ValueError(f'{what} is rotated (yaw {_degrees(yaw)} deg, {tolerance}); '
                     'only axis-aligned maps are supported: publish the map with an identity '
                     'origin orientation')


def occupancy_grid_values(msg):
    """
    Return the geometry and the cell values of an OccupancyGrid.

    Parameters
    ----------
    msg : nav_msgs.msg.OccupancyGrid
        The map.

    Returns
    -------
    geometry : GridGeometry
        Its geometry (validated).
    values : numpy.ndarray
        int8 cell values, shape ``(height, width)``, row 0 at the origin (a copy).

    Raises
    ------
    ValueError
        If the map is malformed (see :func:`occupancy_grid_geometry`).

    """
    geometry = occupancy_grid_geometry(msg)
    values = np.frombuffer(msg.data, dtype=np.int8).reshape(geometry.height, geometry.width)
    return geometry, values.copy()


def image_to_array(msg, *, flip_rows=False):
    """
    Return a sensor_msgs/Image ``32FC1`` as a float64 array in map row order.

    Parameters
    ----------
    msg : sensor_msgs.msg.Image
        The elevation image (metres, NaN = unknown).
    flip_rows : bool
        True if image row 0 is the northern row (picture orientation).

    Returns
    -------
    numpy.ndarray
        Heights, shape ``(height, width)``, row 0 at the map origin.

    Raises
    ------
    ValueError
        On another encoding, a bad step or data length, infinite values or values
        beyond +-:data:`MAX_ABS_ELEVATION_M`.

    """
    if msg.encoding.lower() != '32fc1':
        raise ValueError(f"elevation image encoding must be '32FC1', got {msg.encoding!r}")
    width, height, step = int(msg.width), int(msg.height), int(msg.step)
    if width < 2 or height < 2:
        raise ValueError(f'elevation image must be at least 2 x 2, got {width} x {height}')
    if width * height > MAX_CELLS:
        raise ValueError(f'elevation image has {width * height} pixels; at most {MAX_CELLS}')
    if step < 4 * width:
        raise ValueError(f'elevation image step {step} is smaller than 4 x width = '
                         f'{4 * width}')
    if len(msg.data) != step * height:
        raise ValueError(f'elevation image data has {len(msg.data)} bytes, expected step x '
                         f'height = {step * height}')
    raw = np.frombuffer(msg.data, dtype=np.uint8).reshape(height, step)[:, :4 * width]
    dtype = np.dtype('>f4') if msg.is_bigendian else np.dtype('<f4')
    heights = np.ascontiguousarray(raw).view(dtype).reshape(height, width).astype(np.float64)
    if np.isinf(heights).any():
        raise ValueError('elevation image contains infinite values (use NaN for unknown)')
    if np.isnan(heights).all():
        raise ValueError('elevation image has no known pixel (all NaN)')
    magnitude = np.abs(heights)
    if np.nanmax(magnitude) > MAX_ABS_ELEVATION_M:
        k = int(np.nanargmax(magnitude))
        raise ValueError(f'elevation image pixel (row {k // width}, column {k % width}) is '
                         f'{heights.flat[k]:.6g} m; heights must be within '
                         f'+-{MAX_ABS_ELEVATION_M:g} m (NaN = unknown)')
    return heights[::-1].copy() if flip_rows else heights


def array_to_image(heights, *, frame_id='map', stamp=None):
    """
    Return heights as a sensor_msgs/Image ``32FC1`` (row 0 = the map origin row).

    Parameters
    ----------
    heights : array_like
        Heights in metres, shape ``(height, width)``; NaN = unknown.
    frame_id : str
        Header frame.
    stamp : builtin_interfaces.msg.Time, optional
        Header stamp.

    Returns
    -------
    sensor_msgs.msg.Image
        The image.

    """
    data = np.ascontiguousarray(heights, dtype='<f4')
    msg = Image()
    msg.header = _header(frame_id, stamp)
    msg.height, msg.width = data.shape
    msg.encoding = '32FC1'
    msg.is_bigendian = 0
    msg.step = 4 * data.shape[1]
    msg.data = data.tobytes()
    return msg


def heights_to_occupancy_grid(heights, *, resolution, origin_x, origin_y, scale_m,
                              offset_m=0.0, blocked=None, frame_id='map', stamp=None):
    """
    Quantise heights into an elevation OccupancyGrid (the inverse of elevation mode).

    Values are rounded *up* (``ceil((h - offset) / scale)``) so that the map is never
    below the true terrain; heights above ``offset + 100 scale`` are rejected.

    Parameters
    ----------
    heights : array_like
        Heights in metres, shape ``(ny, nx)``, row 0 at the origin.
    resolution : float
        Cell size in metres.
    origin_x, origin_y : float
        Outer corner of cell ``(0, 0)``.
    scale_m : float
        Metres per value step (> 0).
    offset_m : float
        Height of value 0.
    blocked : array_like, optional
        bool mask of cells published as unknown (-1).
    frame_id : str
        Header frame.
    stamp : builtin_interfaces.msg.Time, optional
        Header stamp.

    Returns
    -------
    nav_msgs.msg.OccupancyGrid
        The map.

    Raises
    ------
    ValueError
        If a height does not fit into 0..100 steps.

    """
    h = np.asarray(heights, dtype=np.float64)
    steps = np.ceil((h - offset_m) / scale_m - 1e-9)
    if np.nanmin(steps) < 0 or np.nanmax(steps) > 100:
        raise ValueError(f'heights {np.nanmin(h):.1f}..{np.nanmax(h):.1f} m do not fit 0..100 '
                         f'steps of {scale_m} m above {offset_m} m')
    values = np.nan_to_num(steps, nan=UNKNOWN).astype(np.int8)
    if blocked is not None:
        values[np.asarray(blocked, dtype=bool)] = UNKNOWN
    msg = OccupancyGrid()
    msg.header = _header(frame_id, stamp)
    msg.info.resolution = float(resolution)
    msg.info.height, msg.info.width = values.shape
    msg.info.origin.position.x = float(origin_x)
    msg.info.origin.position.y = float(origin_y)
    msg.info.origin.orientation.w = 1.0
    msg.data = values.tobytes()
    return msg


def grid_to_occupancy_grid(grid, *, scale_m=None, offset_m=None, frame_id='map', stamp=None):
    """
    Return a :class:`Grid` as an elevation OccupancyGrid whose cell centres are its nodes.

    Parameters
    ----------
    grid : Grid
        Square-celled terrain grid (``dx == dy``).
    scale_m : float, optional
        Metres per step; default the smallest that fits the height range in 100 steps.
    offset_m : float, optional
        Height of value 0; default the lowest node.
    frame_id : str
        Header frame.
    stamp : builtin_interfaces.msg.Time, optional
        Header stamp.

    Returns
    -------
    msg : nav_msgs.msg.OccupancyGrid
        The map.
    scale_m : float
        The scale used.
    offset_m : float
        The offset used.

    Raises
    ------
    ValueError
        If the grid cells are not square.

    """
    if not math.isclose(grid.dx, grid.dy, rel_tol=1e-9):
        raise ValueError(f'grid cells must be square for an OccupancyGrid, got dx {grid.dx}, '
                         f'dy {grid.dy}')
    lo, hi = float(grid.heights.min()), float(grid.heights.max())
    offset_m = lo if offset_m is None else float(offset_m)
    if scale_m is None:
        scale_m = max((hi - offset_m) / 100.0, 1e-3) * (1.0 + 1e-9)
    msg = heights_to_occupancy_grid(grid.heights, resolution=grid.dx,
                                    origin_x=grid.x0 - 0.5 * grid.dx,
                                    origin_y=grid.y0 - 0.5 * grid.dy, scale_m=scale_m,
                                    offset_m=offset_m, frame_id=frame_id, stamp=stamp)
    return msg, scale_m, offset_m


def pose_to_xyz(pose):
    """
    Return the position of a geometry_msgs Pose (or PoseStamped) as an array ``(3,)``.

    Parameters
    ----------
    pose : geometry_msgs.msg.Pose or geometry_msgs.msg.PoseStamped
        The pose.

    Returns
    -------
    numpy.ndarray
        ``(x, y, z)`` (may contain NaN; callers validate).

    """
    if isinstance(pose, PoseStamped):
        pose = pose.pose
    p = pose.position
    return np.array([p.x, p.y, p.z], dtype=float)


def yaw_to_quaternion(yaw):
    """
    Return the quaternion of a rotation by ``yaw`` radians about +z (ENU, REP-103).

    Parameters
    ----------
    yaw : float
        Heading in radians, 0 = east, counter-clockwise.

    Returns
    -------
    geometry_msgs.msg.Quaternion
        The rotation.

    """
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def decimate_path(points, spacing, max_poses):
    """
    Return the indices of the vertices of a dense path kept about ``spacing`` apart.

    The kept vertices are vertices of the input (so every published pose lies on the
    verified path), the first and last included, chosen at the vertices nearest to
    equal steps of arc length.  Straight chords between them are *not* the input
    polyline: the caller verifies the decimated polyline before publishing it.

    Parameters
    ----------
    points : array_like
        Dense path, shape ``(m, 3)``, m >= 2, finite.
    spacing : float
        Target distance between kept vertices in metres (> 0); widened so that at most
        ``max_poses`` vertices are kept.
    max_poses : int
        Largest number of kept vertices (>= 2).

    Returns
    -------
    numpy.ndarray
        Increasing int indices into ``points``, at most ``max_poses`` of them.

    Raises
    ------
    ValueError
        On a malformed path, a non-positive spacing or ``max_poses < 2``.

    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2 or not np.all(np.isfinite(pts)):
        raise ValueError(f'points must be a finite (m >= 2, 3) array, got shape {pts.shape}')
    spacing = float(spacing)
    if not math.isfinite(spacing) or spacing <= 0.0:
        raise ValueError(f'spacing must be a finite number > 0, got {spacing}')
    if int(max_poses) < 2:
        raise ValueError(f'max_poses must be >= 2, got {max_poses}')
    if len(pts) <= 2:
        return np.arange(len(pts))
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    count = min(int(max_poses), max(2, int(math.ceil(arc[-1] / spacing)) + 1))
    if count >= len(pts):
        return np.arange(len(pts))
    targets = np.linspace(0.0, arc[-1], count)
    right = np.clip(np.searchsorted(arc, targets), 1, len(pts) - 1)
    nearer_left = (targets - arc[right - 1]) <= (arc[right] - targets)
    keep = np.unique(np.where(nearer_left, right - 1, right))
    keep[0], keep[-1] = 0, len(pts) - 1
    return np.unique(keep)


def path_to_msg(points, *, frame_id='map', stamp=None):
    """
    Return an ``(m, 3)`` ENU path as a nav_msgs/Path, each pose heading along the path.

    Parameters
    ----------
    points : array_like
        Path points in metres, shape ``(m, 3)``.
    frame_id : str
        Frame of the path and of every pose.
    stamp : builtin_interfaces.msg.Time, optional
        Stamp of the path and of every pose.

    Returns
    -------
    nav_msgs.msg.Path
        The path.

    Raises
    ------
    ValueError
        If ``points`` is not ``(m, 3)`` and finite.

    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
        raise ValueError(f'points must be a finite (m, 3) array, got shape {pts.shape}')
    header = _header(frame_id, stamp)
    msg = Path(header=header)
    if len(pts) >= 2:
        d = np.diff(pts[:, :2], axis=0)
        yaw = np.arctan2(d[:, 1], d[:, 0])
        yaw = np.append(yaw, yaw[-1])
    else:
        yaw = np.zeros(len(pts))
    qz, qw = np.sin(0.5 * yaw).tolist(), np.cos(0.5 * yaw).tolist()
    msg.poses = [PoseStamped(header=header, pose=Pose(position=Point(x=x, y=y, z=z),
                                                      orientation=Quaternion(z=c, w=d)))
                 for (x, y, z), c, d in zip(pts.tolist(), qz, qw)]
    return msg


def path_msg_to_array(msg):
    """
    Return the positions of a nav_msgs/Path as an ``(m, 3)`` array.

    Parameters
    ----------
    msg : nav_msgs.msg.Path
        The path.

    Returns
    -------
    numpy.ndarray
        Positions in metres.

    """
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in msg.poses], dtype=float).reshape(-1, 3)


def _header(frame_id, stamp):
    return Header(frame_id=frame_id, stamp=stamp if stamp is not None else Time())


def _color(r, g, b, a):
    return ColorRGBA(r=float(r), g=float(g), b=float(b), a=float(a))


def _points(array):
    return [Point(x=x, y=y, z=z) for x, y, z in np.asarray(array, dtype=float).tolist()]


def _cone_triangles(cone, segments=CONE_SEGMENTS):
    angles = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    ring = np.column_stack([cone.x + cone.base_radius * np.cos(angles),
                            cone.y + cone.base_radius * np.sin(angles),
                            np.full(segments + 1, cone.base_z)])
    apex = np.array([cone.x, cone.y, cone.apex_z])
    tris = np.empty((segments, 3, 3))
    tris[:, 0] = apex
    tris[:, 1] = ring[:-1]
    tris[:, 2] = ring[1:]
    return tris.reshape(-1, 3)


def markers_msg(*, frame_id='map', stamp=None, path=None, waypoints=None, cones=(),
                no_fly=(), z_range=(0.0, 1000.0), line_width=1.0, namespace='agwo_planner'):
    """
    Return a MarkerArray for RViz: path, waypoints, threat cones and no-fly zones.

    The first marker is a DELETEALL so stale markers of an earlier plan disappear.

    Parameters
    ----------
    frame_id : str
        Frame of every marker.
    stamp : builtin_interfaces.msg.Time, optional
        Stamp of every marker.
    path : array_like, optional
        Dense path ``(m, 3)``, drawn as a LINE_STRIP.
    waypoints : array_like, optional
        Spline knots ``(n, 3)``, drawn as a SPHERE_LIST.
    cones : sequence of ConeThreat
        Threat cones, drawn as one TRIANGLE_LIST.
    no_fly : sequence of NoFlyZone
        No-fly cylinders, one CYLINDER each (unbounded ends clipped to ``z_range``).
    z_range : tuple of float
        Lowest and highest altitude drawn for unbounded no-fly zones.
    line_width : float
        Width of the path line in metres (waypoint spheres are three times as large).
    namespace : str
        Prefix of the marker namespaces.

    Returns
    -------
    visualization_msgs.msg.MarkerArray
        The markers.

    """
    header = _header(frame_id, stamp)
    out = MarkerArray()
    out.markers.append(Marker(header=header, action=Marker.DELETEALL))

    def marker(ns, kind, marker_id=0):
        m = Marker(header=header, ns=f'{namespace}/{ns}', id=marker_id, type=kind,
                   action=Marker.ADD)
        m.pose.orientation.w = 1.0
        return m

    if path is not None and len(path) >= 2:
        m = marker('path', Marker.LINE_STRIP)
        m.scale.x = float(line_width)
        m.color = _color(0.1, 0.9, 0.2, 1.0)
        m.points = _points(path)
        out.markers.append(m)
    if waypoints is not None and len(waypoints):
        m = marker('waypoints', Marker.SPHERE_LIST)
        m.scale.x = m.scale.y = m.scale.z = 3.0 * float(line_width)
        m.color = _color(1.0, 0.6, 0.0, 1.0)
        m.points = _points(waypoints)
        out.markers.append(m)
    if cones:
        m = marker('threats', Marker.TRIANGLE_LIST)
        m.scale.x = m.scale.y = m.scale.z = 1.0
        m.color = _color(0.9, 0.1, 0.1, 0.35)
        m.points = _points(np.vstack([_cone_triangles(c) for c in cones]))
        out.markers.append(m)
    z_lo, z_hi = (float(v) for v in z_range)
    for k, zone in enumerate(no_fly):
        lo = max(zone.z_min, z_lo) if math.isfinite(zone.z_min) else z_lo
        hi = min(zone.z_max, z_hi) if math.isfinite(zone.z_max) else z_hi
        if not hi > lo:
            continue
        m = marker('no_fly', Marker.CYLINDER, k)
        m.pose.position = Point(x=zone.x, y=zone.y, z=0.5 * (lo + hi))
        m.scale.x = m.scale.y = 2.0 * zone.radius
        m.scale.z = hi - lo
        m.color = _color(0.6, 0.2, 0.8, 0.3)
        out.markers.append(m)
    return out


def diagnostic_status(name, level, message, values, *, hardware_id=''):
    """
    Return a diagnostic_msgs/DiagnosticStatus with string key-values.

    Parameters
    ----------
    name : str
        Status name (``'<node name>: planner'``).
    level : bytes
        ``DiagnosticStatus.OK``, ``WARN``, ``ERROR`` or ``STALE``.
    message : str
        Summary.
    values : Mapping
        Key-values; None becomes ``''`` and floats are printed with 6 significant digits.
    hardware_id : str
        Hardware id (empty for software components).

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticStatus
        The status.

    """
    def text(value):
        if value is None:
            return ''
        if isinstance(value, float):
            return f'{value:.6g}'
        return str(value)

    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=text(v))
                                    for k, v in values.items()])
