# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The terrain inputs of the ROS nodes and the one place they become an Environment.

Both nodes (planner and mission bridge) hold the same four inputs: a map
(``nav_msgs/OccupancyGrid`` already converted to a :class:`GridGeometry` and an int8
array by :mod:`.conversions`), an elevation image (a float array, NaN = unknown), and a
file (``dem_path`` or ``scenario_path``, loaded at configure).  :class:`TerrainStore`
validates and versions them; :func:`assemble` turns an immutable
:class:`TerrainInputs` snapshot into a :class:`Terrain` (source, fused environment,
how the map was read); :class:`TerrainCache` builds it once per input version and
settings.  Nothing here imports rclpy, so it is unit-tested without a node.

The newest input wins: a file, a map (with an elevation image of the map's size
merged in: its NaN pixels become blocked), or an image with its own geometry
(``elevation.resolution`` > 0).  Threats of a scenario file (peaks, cones, no-fly
zones) stay in force when a map replaces its terrain.

``map_mode: auto`` (:func:`.conversions.resolve_map_mode`) reads a grid as occupancy
when every known cell is free (0) or occupied (>= ``occupied_threshold``), which is
what nav2's map_server publishes for a trinary map (-1, 0, 100); anything else is
elevation (value x ``elevation_scale_m`` metres).
"""

import dataclasses
from dataclasses import dataclass
import threading
from typing import Optional

from agwo_planner.env.model import Environment, Grid
from agwo_planner.ros.conversions import (add_walls, fuse, GridGeometry, MAX_ABS_ELEVATION_M,
                                          resolve_map_mode, TerrainSource, values_to_terrain)
import numpy as np


@dataclass(frozen=True, eq=False)
class MapInput:
    """
    An occupancy grid as cell values.

    Attributes
    ----------
    version : int
        Input version (increases with every accepted input of any kind).
    geometry : GridGeometry
        Size, resolution and origin.
    values : numpy.ndarray
        int8 cell values ``(height, width)``, row 0 at ``origin_y``.

    """

    version: int
    geometry: GridGeometry
    values: np.ndarray


@dataclass(frozen=True, eq=False)
class ImageInput:
    """
    An elevation image (metres, NaN = unknown).

    Attributes
    ----------
    version : int
        Input version.
    geometry : GridGeometry or None
        Its own geometry, or None to pair it with a map of the same size.
    heights : numpy.ndarray
        float heights ``(ny, nx)``.

    """

    version: int
    geometry: Optional[GridGeometry]
    heights: np.ndarray


@dataclass(frozen=True, eq=False)
class FileInput:
    """
    Terrain loaded from ``dem_path`` or ``scenario_path``.

    Attributes
    ----------
    version : int
        Input version.
    source : TerrainSource
        The terrain and its threats; ``h_min`` None = take ``h_min_m`` (a DEM).
    start : numpy.ndarray or None
        The scenario's start ``(x, y, z)`` (None for a DEM).

    """

    version: int
    source: TerrainSource
    start: Optional[np.ndarray] = None


@dataclass(frozen=True)
class TerrainInputs:
    """
    An immutable snapshot of the inputs (each None when absent).

    Attributes
    ----------
    grid : MapInput or None
        The map (occupancy grid).
    image : ImageInput or None
        The elevation image.
    file : FileInput or None
        The DEM or scenario.

    """

    grid: Optional[MapInput] = None
    image: Optional[ImageInput] = None
    file: Optional[FileInput] = None

    @property
    def versions(self):
        """Return the versions ``(map, image, file)``, None for a missing input."""
        return tuple(None if i is None else i.version for i in (self.grid, self.image, self.file))

    @property
    def empty(self):
        """Return True when there is no input at all."""
        return self.grid is None and self.image is None and self.file is None

    def summary(self):
        """
        Return a one-line description of the inputs held.

        Returns
        -------
        str
            E.g. ``'map 200x200@0.5m, elevation image'`` or ``'none'``.

        """
        parts = []
        if self.grid is not None:
            g = self.grid.geometry
            parts.append(f'map {g.width}x{g.height}@{g.resolution:g}m')
        if self.image is not None:
            parts.append('elevation image')
        if self.file is not None:
            parts.append(self.file.source.description)
        return ', '.join(parts) or 'none'


@dataclass(frozen=True, eq=False)
class Terrain:
    """
    The assembled terrain of one :class:`TerrainInputs` snapshot.

    Attributes
    ----------
    source : TerrainSource
        Ground heights, blocked mask and threats before fusion.
    env : Environment
        The fused environment (eqs. 1-3), blocked cells not raised.
    map_mode : str or None
        How the map was read (``elevation`` / ``occupancy``), None without a map.
    inputs : TerrainInputs
        The snapshot it was built from.

    """

    source: TerrainSource
    env: Environment
    map_mode: Optional[str]
    inputs: TerrainInputs

    @property
    def blocked(self):
        """Return the blocked-node mask of the source (None if nothing is blocked)."""
        return self.source.blocked


def map_terrain(values, settings):
    """
    Return ``(heights, blocked, mode)`` of a map under the node settings.

    Parameters
    ----------
    values : numpy.ndarray
        int8 cell values.
    settings : object
        With ``map_mode``, ``elevation_scale_m``, ``elevation_offset_m``,
        ``occupied_threshold`` and ``allow_unknown`` (e.g. ``params.NodeSettings``).

    Returns
    -------
    heights : numpy.ndarray
        float64 ground heights in metres.
    blocked : numpy.ndarray
        bool mask of the cells that must not be flown over.
    mode : str
        ``elevation`` or ``occupancy`` (``auto`` resolved).

    Raises
    ------
    ValueError
        On bad settings, no flyable cell, or heights beyond +-MAX_ABS_ELEVATION_M.

    """
    mode = resolve_map_mode(values, settings.map_mode, settings.occupied_threshold)
    heights, blocked = values_to_terrain(
        values, mode, scale_m=settings.elevation_scale_m, offset_m=settings.elevation_offset_m,
        occupied_threshold=settings.occupied_threshold, allow_unknown=settings.allow_unknown)
    lo, hi = float(heights.min()), float(heights.max())
    if max(-lo, hi) > MAX_ABS_ELEVATION_M:
        raise ValueError(f'map heights {lo:.6g}..{hi:.6g} m (elevation_scale_m '
                         f'{settings.elevation_scale_m:g}, elevation_offset_m '
                         f'{settings.elevation_offset_m:g}) exceed +-{MAX_ABS_ELEVATION_M:g} m')
    return heights, blocked, mode


def _check_frame(what, frame_id, settings):
    if frame_id != settings.frame_id:
        raise ValueError(f'{what} frame {frame_id!r} is not the planning frame '
                         f'{settings.frame_id!r} (no tf2: publish it in that frame)')


class TerrainStore:
    """
    The current terrain inputs of a node, validated and versioned (thread-safe).

    Every accepted input gets the next version number; an input identical to the
    held one is ignored (its setter returns False), so a re-published latched map
    does not trigger a replan.
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._version = 0
        self._inputs = TerrainInputs()

    def _next(self):
        self._version += 1
        return self._version

    @property
    def inputs(self):
        """Return the current :class:`TerrainInputs` snapshot."""
        return self._inputs

    def set_map(self, geometry, values, frame_id, settings):
        """
        Accept a map.

        Parameters
        ----------
        geometry : GridGeometry
            From ``conversions.occupancy_grid_values``.
        values : numpy.ndarray
            int8 cell values.
        frame_id : str
            The message's frame.
        settings : object
            Node settings (``frame_id`` and the map reading settings).

        Returns
        -------
        str or None
            How the map will be read (``elevation`` / ``occupancy``), or None if it
            equals the held map (nothing changed).

        Raises
        ------
        ValueError
            If the frame is wrong or the values cannot be read as terrain.

        """
        _check_frame('map', frame_id, settings)
        _, _, mode = map_terrain(values, settings)
        with self._lock:
            held = self._inputs.grid
            if held is not None and held.geometry == geometry and np.array_equal(
                    held.values, values):
                return None
            self._inputs = TerrainInputs(MapInput(self._next(), geometry, values),
                                         self._inputs.image, self._inputs.file)
        return mode

    def set_image(self, heights, frame_id, settings):
        """
        Accept an elevation image.

        Parameters
        ----------
        heights : numpy.ndarray
            float heights ``(ny, nx)`` (NaN = unknown), from ``conversions.image_to_array``.
        frame_id : str
            The message's frame.
        settings : object
            Node settings (``frame_id``, ``elevation_resolution``,
            ``elevation_origin_x``, ``elevation_origin_y``).

        Returns
        -------
        bool
            False if it equals the held image.

        Raises
        ------
        ValueError
            If the frame is wrong, no pixel is known, or it has no geometry: neither
            ``elevation.resolution`` nor a map of the same size.

        """
        _check_frame('elevation', frame_id, settings)
        heights = np.asarray(heights, dtype=float)
        if heights.ndim != 2 or heights.size == 0:
            raise ValueError(f'an elevation image must be 2-D and not empty, got shape '
                             f'{heights.shape}')
        if np.isnan(heights).all():
            raise ValueError('elevation image has no known pixel')
        ny, nx = heights.shape
        with self._lock:
            map_in = self._inputs.grid
            if settings.elevation_resolution > 0.0:
                geometry = GridGeometry(nx, ny, settings.elevation_resolution,
                                        settings.elevation_origin_x,
                                        settings.elevation_origin_y, settings.frame_id)
            elif map_in is None:
                raise ValueError('an elevation image needs a map with the same width and '
                                 'height, or the elevation.resolution parameter')
            elif (map_in.geometry.width, map_in.geometry.height) != (nx, ny):
                raise ValueError(f'elevation image is {nx} x {ny} but the map is '
                                 f'{map_in.geometry.width} x {map_in.geometry.height}; set '
                                 'elevation.resolution/origin for another geometry')
            else:
                geometry = None
            held = self._inputs.image
            if held is not None and held.geometry == geometry and np.array_equal(
                    held.heights, heights, equal_nan=True):
                return False
            self._inputs = TerrainInputs(self._inputs.grid,
                                         ImageInput(self._next(), geometry, heights),
                                         self._inputs.file)
        return True

    def set_file(self, source, start=None):
        """
        Accept a DEM or scenario terrain (replaces any held file).

        Parameters
        ----------
        source : TerrainSource
            From :func:`scenario_source` or :func:`raster_source`.
        start : array_like, optional
            The scenario's start.

        """
        start = None if start is None else np.asarray(start, dtype=float)
        with self._lock:
            self._inputs = TerrainInputs(self._inputs.grid, self._inputs.image,
                                         FileInput(self._next(), source, start))

    def clear(self):
        """Forget every input (versions keep increasing)."""
        with self._lock:
            self._inputs = TerrainInputs()


def scenario_source(scenario, path):
    """
    Return the TerrainSource of a loaded scenario.

    Parameters
    ----------
    scenario : agwo_planner.env.scenario.Scenario
        From ``load_scenario``.
    path : str
        Its file (for the description).

    Returns
    -------
    TerrainSource
        DEM, h_min and threats (an analytic scenario: its terrain, no h_min).

    """
    env = scenario.environment
    has_dem = env.dem is not None
    return TerrainSource(
        env.dem if has_dem else env.terrain, None, env.h_min if has_dem else 0.0,
        peaks=tuple(scenario.peaks) if has_dem else (),
        cones=tuple(scenario.cones) if has_dem else tuple(env.cones),
        no_fly=tuple(env.no_fly), name=scenario.name, origin=env.origin, crs=env.crs,
        description=f'scenario {scenario.name} ({path})', geodetic=env.geodetic)


def raster_source(raster, h_min):
    """
    Return the TerrainSource of a loaded DEM raster.

    Parameters
    ----------
    raster : agwo_planner.env.raster.Raster
        From ``load_raster``.
    h_min : float or None
        Minimum flight altitude (eq. 1); None = the ``h_min_m`` setting at assembly.

    Returns
    -------
    TerrainSource
        The raster grid with its georeference.

    """
    h_min = None if h_min is None else float(h_min)
    return TerrainSource(raster.grid, None, h_min, name=raster.path,
                         origin=raster.georef.origin, crs=raster.georef.crs_string,
                         description=f'DEM {raster.path}', geodetic=raster.georef.local_to_geo)


def _merge_image(heights, blocked, image):
    """Fill an image's NaN pixels with its lowest height and mark them blocked."""
    unknown = np.isnan(image)
    if unknown.all():
        raise ValueError('elevation image has no known pixel')
    merged = image.copy()
    merged[unknown] = np.nanmin(image)
    return merged, unknown if blocked is None else (blocked | unknown)


def _newest(inputs):
    """Return which input the terrain comes from: ``file``, ``map``, ``image`` or None."""
    map_in, image = inputs.grid, inputs.image
    candidates = []
    if inputs.file is not None:
        candidates.append((inputs.file.version, 'file'))
    if map_in is not None:
        paired = _paired(inputs)
        candidates.append((max(map_in.version, -1 if paired is None else paired.version),
                           'map'))
    if image is not None and image.geometry is not None:
        candidates.append((image.version, 'image'))
    return max(candidates)[1] if candidates else None


def _paired(inputs):
    image, map_in = inputs.image, inputs.grid
    if image is None or image.geometry is not None or map_in is None:
        return None
    if image.heights.shape != (map_in.geometry.height, map_in.geometry.width):
        return None
    return image


def assemble(inputs, settings):
    """
    Build the terrain of the newest input.

    Parameters
    ----------
    inputs : TerrainInputs
        The snapshot.
    settings : object
        Node settings: map reading (see :func:`map_terrain`), ``h_min_m``, and the
        parameter threats ``peaks`` and ``no_fly``.

    Returns
    -------
    Terrain or None
        None without any input.

    Raises
    ------
    ValueError
        If the newest input cannot be turned into terrain.

    """
    kind = _newest(inputs)
    if kind is None:
        return None
    threats = {}
    if inputs.file is not None:
        f = inputs.file.source
        threats = {'peaks': tuple(f.peaks), 'cones': tuple(f.cones), 'no_fly': tuple(f.no_fly)}
    mode = None
    if kind == 'file':
        source = inputs.file.source
        if source.h_min is None:
            source = dataclasses.replace(source, h_min=float(settings.h_min_m))
    else:
        if kind == 'map':
            geometry, values = inputs.grid.geometry, inputs.grid.values
            heights, blocked, mode = map_terrain(values, settings)
            description = f'map {geometry.width} x {geometry.height} ({mode})'
            paired = _paired(inputs)
            if paired is not None:
                heights, blocked = _merge_image(heights, blocked, paired.heights)
                description += ' + elevation image'
        else:
            geometry = inputs.image.geometry
            heights, blocked = _merge_image(None, None, inputs.image.heights)
            description = f'elevation image {geometry.width} x {geometry.height}'
        dem = Grid(heights, geometry.x0, geometry.y0, geometry.resolution, geometry.resolution)
        source = TerrainSource(dem, blocked if blocked.any() else None, settings.h_min_m,
                               name=description, description=description, **threats)
    env = fuse(source, peaks=settings.peaks, no_fly=settings.no_fly)
    return Terrain(source, env, mode, inputs)


def terrain_key(inputs, settings):
    """
    Return the cache key of a snapshot under settings.

    Parameters
    ----------
    inputs : TerrainInputs
        The snapshot.
    settings : object
        Node settings.

    Returns
    -------
    tuple
        Input versions and every setting :func:`assemble` reads.

    """
    return (inputs.versions, settings.map_mode, settings.elevation_scale_m,
            settings.elevation_offset_m, settings.occupied_threshold, settings.allow_unknown,
            settings.h_min_m, tuple(settings.peaks), tuple(settings.no_fly))


class TerrainCache:
    """
    The terrain of the newest snapshot, built once and shared (thread-safe).

    A new key replaces the cached terrain (the old arrays are freed once nothing
    holds them), so goals never copy the terrain; the walled variant (blocked cells
    raised to a ceiling) is cached beside it.
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._terrain = None          # (key, Terrain)
        self._walled = None           # (key, ceiling, Environment)

    @property
    def current(self):
        """Return the cached :class:`Terrain`, or None."""
        cached = self._terrain
        return None if cached is None else cached[1]

    def terrain(self, inputs, settings, cancelled=None):
        """
        Return the :class:`Terrain` of a snapshot, building it if needed.

        Parameters
        ----------
        inputs : TerrainInputs
            The snapshot.
        settings : object
            Node settings.
        cancelled : threading.Event, optional
            If set when a build would be needed, nothing is built.

        Returns
        -------
        tuple
            ``(terrain, key)``: terrain None without inputs; key None if cancelled.

        Raises
        ------
        ValueError
            From :func:`assemble`.

        """
        key = terrain_key(inputs, settings)
        with self._lock:
            cached = self._terrain
            if cached is not None and cached[0] == key:
                return cached[1], key
            if cancelled is not None and cancelled.is_set():
                return None, None
            # drop the old terrain before building the new one (halves the peak memory)
            self._terrain = self._walled = None
            del cached
            terrain = assemble(inputs, settings)
            if terrain is not None:
                self._terrain = (key, terrain)
            return terrain, key

    def walled(self, key, terrain, ceiling):
        """
        Return the terrain's environment with the blocked cells raised to ``ceiling``.

        Parameters
        ----------
        key : tuple
            The terrain's key from :meth:`terrain`.
        terrain : Terrain
            The terrain (with a blocked mask).
        ceiling : float
            Wall height in metres.

        Returns
        -------
        Environment
            Cached while ``key`` is the newest.

        """
        with self._lock:
            cached = self._walled
            if cached is not None and cached[0] == key and cached[1] == ceiling:
                return cached[2]
            self._walled = None
            del cached
            walled = add_walls(terrain.env, terrain.blocked, ceiling)
            if self._terrain is not None and self._terrain[0] == key:
                self._walled = (key, ceiling, walled)
            return walled

    def clear(self):
        """Drop the cached terrain."""
        with self._lock:
            self._terrain = self._walled = None
