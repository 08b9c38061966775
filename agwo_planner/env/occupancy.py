# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Occupancy maps as planning terrain (numpy only; the ROS node and the benchmarks share it).

A nav_msgs/OccupancyGrid-style array of cell values (row 0 at the origin, +y rows,
+x columns) becomes ground heights plus a *blocked* mask (:func:`values_to_terrain`):
in ``'occupancy'`` mode cells with ``v >= occupied_threshold`` and unknown cells
(``-1``, unless allowed) are blocked and the ground is flat; in ``'elevation'`` mode a
value is a height step and negative values are blocked.  :func:`fuse` builds the
environment of eqs. 1-3 and :func:`add_walls` raises the blocked nodes to the plan's
altitude ceiling (:func:`wall_height`), so no path can cross them.
:func:`occupancy_environment` chains these steps the way the planner node does.
"""

import dataclasses
from dataclasses import dataclass
import math
from typing import Optional, Tuple

from agwo_planner.env.model import (ConeThreat, Environment, Grid, NoFlyZone,
                                    resample_node_mask)
import numpy as np

#: Cell value of an unknown cell in a nav_msgs/OccupancyGrid.
UNKNOWN = -1
#: How OccupancyGrid cell values are read.
MAP_MODES = ('auto', 'elevation', 'occupancy')


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value}')
    return value


def resolve_map_mode(values, mode, occupied_threshold=65):
    """
    Return how a grid is read: ``elevation`` or ``occupancy``.

    Parameters
    ----------
    values : numpy.ndarray
        int8 cell values.
    mode : str
        One of :data:`MAP_MODES`; ``auto`` decides from the values.
    occupied_threshold : int
        Cells ``>=`` this are occupied (1..100).

    Returns
    -------
    str
        ``occupancy`` when ``mode`` is ``occupancy``, or ``auto`` and every known
        cell is 0 or ``>= occupied_threshold`` (map_server's trinary -1/0/100);
        ``elevation`` otherwise.

    Raises
    ------
    ValueError
        On an unknown mode.

    """
    if mode not in MAP_MODES:
        raise ValueError(f'map_mode must be one of {MAP_MODES}, got {mode!r}')
    if mode != 'auto':
        return mode
    v = np.asarray(values)
    known = v[v >= 0]
    between = (known > 0) & (known < int(occupied_threshold))
    return 'elevation' if bool(between.any()) else 'occupancy'


def values_to_terrain(values, mode, *, scale_m, offset_m=0.0, occupied_threshold=65,
                      allow_unknown=False):
    """
    Turn OccupancyGrid cell values into ground heights and a blocked mask.

    Parameters
    ----------
    values : numpy.ndarray
        int8 cell values, shape ``(ny, nx)``.
    mode : str
        ``'elevation'`` (value = height step), ``'occupancy'`` (value = occupancy %) or
        ``'auto'`` (:func:`resolve_map_mode`).
    scale_m : float
        Metres per value step in elevation mode (> 0).
    offset_m : float
        Height of value 0 (elevation mode) or of the flat ground (occupancy mode).
    occupied_threshold : int
        Occupancy mode: cells with a value ``>=`` this are blocked (1..100).
    allow_unknown : bool
        Occupancy mode: treat unknown cells as free ground instead of blocked.

    Returns
    -------
    heights : numpy.ndarray
        float64 heights in metres; blocked cells hold the lowest known height.
    blocked : numpy.ndarray
        bool mask of the cells that must not be flown over.

    Raises
    ------
    ValueError
        On an unknown mode or a bad scale/threshold, or if no cell is flyable.

    """
    values = np.asarray(values)
    mode = resolve_map_mode(values, mode, occupied_threshold)
    scale_m = _finite('elevation_scale_m', scale_m)
    offset_m = _finite('elevation_offset_m', offset_m)
    if mode == 'elevation':
        if scale_m <= 0.0:
            raise ValueError(f'elevation_scale_m must be > 0, got {scale_m}')
        blocked = values < 0
        heights = offset_m + scale_m * values.astype(np.float64)
    else:
        if not 1 <= int(occupied_threshold) <= 100:
            raise ValueError(f'occupied_threshold must be in 1..100, got {occupied_threshold}')
        blocked = values >= int(occupied_threshold)
        if not allow_unknown:
            blocked |= values < 0
        heights = np.full(values.shape, offset_m, dtype=np.float64)
    if blocked.all():
        raise ValueError('the map has no flyable cell (every cell is unknown or occupied)')
    if blocked.any():
        heights[blocked] = heights[~blocked].min()
    return heights, blocked


@dataclass(frozen=True)
class TerrainSource:
    """
    Everything needed to build the planning :class:`Environment`, before fusion.

    Attributes
    ----------
    dem : Grid
        Raw ground elevation (eq. 1's f(x, y)).
    blocked : numpy.ndarray, optional
        bool mask ``dem.shape`` of nodes that must not be flown over.
    h_min : float
        Minimum flight altitude added to the DEM (eq. 1).
    peaks : tuple of GaussianPeak
        Threat peaks (eq. 2); each also becomes a cone threat.
    cones : tuple of ConeThreat
        Extra cone threats (beyond the peaks' own cones).
    no_fly : tuple of NoFlyZone
        No-fly cylinders.
    name : str
        Name for reports.
    origin : tuple of float, optional
        Geodetic origin ``(lat, lon, alt)``.
    crs : str, optional
        CRS of the source raster.
    description : str
        Where the terrain came from (for the status).
    geodetic : callable, optional
        Exact map -> WGS84 conversion of a raster's map frame (``Environment.geodetic``).

    """

    dem: Grid
    blocked: Optional[np.ndarray] = None
    h_min: float = 0.0
    peaks: Tuple = ()
    cones: Tuple[ConeThreat, ...] = ()
    no_fly: Tuple[NoFlyZone, ...] = ()
    name: str = 'map'
    origin: Optional[Tuple[float, float, float]] = None
    crs: Optional[str] = None
    description: str = ''
    geodetic: Optional[object] = None


def fuse(source, *, peaks=(), no_fly=()):
    """
    Fuse a terrain source and extra threats into an environment (without walls).

    Parameters
    ----------
    source : TerrainSource
        The terrain.
    peaks : sequence of GaussianPeak
        Extra threat peaks (e.g. from parameters).
    no_fly : sequence of NoFlyZone
        Extra no-fly zones.

    Returns
    -------
    Environment
        The fused environment (eqs. 1-3), blocked cells not yet raised.

    """
    env = Environment.from_dem(source.dem, h_min=source.h_min,
                               peaks=tuple(source.peaks) + tuple(peaks),
                               no_fly=tuple(source.no_fly) + tuple(no_fly), crs=source.crs,
                               origin=source.origin, name=source.name,
                               geodetic=source.geodetic)
    if source.cones:
        env = dataclasses.replace(env, cones=env.cones + tuple(source.cones))
    return env


def wall_height(env, *, d_t_max, z_margin_m, ceiling_m=None, altitudes=()):
    """
    Return the altitude ceiling of a plan over a map with blocked cells.

    Parameters
    ----------
    env : Environment
        The fused environment without walls.
    d_t_max, z_margin_m : float
        The planner's settings: its search reaches the highest terrain plus both.
    ceiling_m : float, optional
        An explicit ceiling (PlannerConfig.ceiling_m), used as it is.
    altitudes : sequence of float
        Start and goal altitudes, which the ceiling must not cut off.

    Returns
    -------
    float
        The ceiling; walls of this height cannot be passed (a path needs
        ``d_t_min`` of clearance above them and must stay below the ceiling).

    """
    if ceiling_m is not None:
        return float(ceiling_m)
    top = float(env.terrain.heights.max()) + d_t_max + z_margin_m
    return max([top] + [float(z) for z in altitudes])


def add_walls(env, blocked, height):
    """
    Return ``env`` with the blocked nodes raised to ``height``.

    Parameters
    ----------
    env : Environment
        The fused environment.
    blocked : numpy.ndarray
        bool mask of the terrain's shape.
    height : float
        Wall height in metres.

    Returns
    -------
    Environment
        A new environment (same cones, no-fly zones and metadata).

    """
    t = env.terrain
    blocked = resample_node_mask(blocked, t)       # from_dem may have refined the nodes
    heights = np.where(blocked, np.maximum(t.heights, height), t.heights)
    return dataclasses.replace(env, terrain=Grid(heights, t.x0, t.y0, t.dx, t.dy))


def occupancy_environment(values, resolution, *, origin=(0.0, 0.0), mode='occupancy',
                          scale_m=1.0, offset_m=0.0, occupied_threshold=65,
                          allow_unknown=False, h_min=0.0, d_t_max, z_margin_m,
                          ceiling_m=None, altitudes=(), name='map'):
    """
    Build the walled planning environment of an occupancy map, as the planner node does.

    Parameters
    ----------
    values : array_like
        int8 cell values, shape ``(ny, nx)``, row 0 at the origin.
    resolution : float
        Cell size in metres (> 0).
    origin : tuple of float
        Outer corner ``(x, y)`` of cell ``(0, 0)``; terrain nodes sit at cell centres.
    mode : str
        ``'occupancy'`` or ``'elevation'`` (see :func:`values_to_terrain`).
    scale_m, offset_m : float
        Elevation step and offset (the ground height in occupancy mode).
    occupied_threshold : int
        Occupancy mode: blocked from this value on (1..100).
    allow_unknown : bool
        Treat unknown cells as free ground.
    h_min : float
        Minimum flight altitude added to the ground (eq. 1).
    d_t_max, z_margin_m : float
        The planner's settings that set the wall height (:func:`wall_height`).
    ceiling_m : float, optional
        An explicit ceiling, used as the wall height.
    altitudes : sequence of float
        Start and goal altitudes the ceiling must not cut off.
    name : str
        Environment name.

    Returns
    -------
    env : Environment
        The environment with blocked nodes raised to the wall height.
    blocked : numpy.ndarray
        bool mask of the blocked nodes.
    ceiling : float or None
        The wall height (the plan's ``ceiling_m``), or ``ceiling_m`` if nothing is blocked.

    Raises
    ------
    ValueError
        On a bad resolution or origin, or the errors of :func:`values_to_terrain`.

    """
    resolution = _finite('resolution', resolution)
    if resolution <= 0.0:
        raise ValueError(f'resolution must be > 0, got {resolution}')
    ox, oy = (_finite('origin', v) for v in origin)
    heights, blocked = values_to_terrain(values, mode, scale_m=scale_m, offset_m=offset_m,
                                         occupied_threshold=occupied_threshold,
                                         allow_unknown=allow_unknown)
    dem = Grid(heights, ox + 0.5 * resolution, oy + 0.5 * resolution, resolution, resolution)
    env = fuse(TerrainSource(dem, blocked, h_min, name=name, description=name))
    if not blocked.any():
        return env, blocked, ceiling_m
    ceiling = wall_height(env, d_t_max=d_t_max, z_margin_m=z_margin_m, ceiling_m=ceiling_m,
                          altitudes=altitudes)
    return add_walls(env, blocked, ceiling), blocked, ceiling
