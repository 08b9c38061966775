# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Environment model of the paper (eqs. 1-3, 6-7): terrain grid, threats, no-fly zones.

Coordinates are a local metric frame (ENU metres, "map" frame): x east, y north,
z up.  A :class:`Grid` stores node heights; node ``(row j, column i)`` sits at
``(x0 + i * dx, y0 + j * dy)``, so rows run south to north.  Heights between
nodes are bilinear.

* eq. 1: ``Z1 = f(x, y) + H_min`` (the DEM plus the minimum flight altitude);
* eq. 2: ``Z2 = sum_i h_i exp(-((x - x_i)/xs_i)^2 - ((y - y_i)/ys_i)^2)``;
* eq. 3: ``Z = max(Z1, Z2)``, the fused terrain the UAV must clear (sampled at the nodes;
  :meth:`Environment.from_dem` refines the nodes where a peak is too narrow for them, and
  keeps the peaks so that the verifier can evaluate eq. 2 analytically between nodes);
* eq. 6-7: every mountain is also a :class:`ConeThreat` whose crash probability
  is 1 within ``d_Tmin`` of the cone and falls linearly to 0 at ``d_Tmax``.
"""

from dataclasses import dataclass, field
import math
from typing import Callable, Optional, Tuple

import numpy as np

#: Radius factor of the equivalent cone of a Gaussian peak: the peak has fallen to 5 %
#: of its height at ``sqrt(ln 20) * sigma``.
CONE_RADIUS_FACTOR = math.sqrt(math.log(20.0))

#: Largest error, in metres, allowed between a Gaussian peak of eq. 2 and its bilinear
#: interpolation between grid nodes (the surface the search sees), as an absolute floor.
#: :meth:`Environment.from_dem` refines the grid until the bound
#: ``h * (dx**2 / (4 * sigma_x**2) + dy**2 / (4 * sigma_y**2))`` (the bilinear interpolation
#: error bound with ``max |d2f/dx2| = 2 h / sigma_x**2``; it is reached when the summit is at
#: a cell centre) is at most ``max(PEAK_SAMPLING_ERROR_M, PEAK_SAMPLING_ERROR_FRACTION * h)``.
PEAK_SAMPLING_ERROR_M = 1.0

#: Relative part of the allowed peak sampling error (1 % of the peak height h_i).
PEAK_SAMPLING_ERROR_FRACTION = 0.01

#: Largest number of grid nodes :meth:`Environment.from_dem` may create when it refines the
#: grid for a narrow peak (4 million nodes: 32 MB per height grid); a peak that needs more
#: is rejected with a ValueError instead of being silently flattened.
MAX_REFINED_NODES = 4_000_000


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value}')
    return value


def _positive(name, value):
    value = _finite(name, value)
    if value <= 0.0:
        raise ValueError(f'{name} must be > 0, got {value}')
    return value


@dataclass(frozen=True)
class Grid:
    """
    Regular height grid with vectorized bilinear queries.

    Attributes
    ----------
    heights : numpy.ndarray
        Node heights in metres, shape ``(ny, nx)``, float64, all finite.
    x0, y0 : float
        Coordinates of node ``(0, 0)`` (south-west corner node).
    dx, dy : float
        Node spacing in metres (> 0).

    """

    heights: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float

    def __post_init__(self):
        h = np.ascontiguousarray(self.heights, dtype=np.float64)
        if h.ndim != 2 or h.shape[0] < 2 or h.shape[1] < 2:
            raise ValueError(f'heights must be a 2-D array of at least 2 x 2, got {h.shape}')
        if not np.all(np.isfinite(h)):
            raise ValueError('heights must be finite everywhere (fill no-data cells first)')
        h.setflags(write=False)
        object.__setattr__(self, 'heights', h)
        object.__setattr__(self, 'x0', _finite('x0', self.x0))
        object.__setattr__(self, 'y0', _finite('y0', self.y0))
        object.__setattr__(self, 'dx', _positive('dx', self.dx))
        object.__setattr__(self, 'dy', _positive('dy', self.dy))

    @property
    def shape(self):
        """Return ``(ny, nx)``."""
        return self.heights.shape

    @property
    def extent(self):
        """Return ``(xmin, xmax, ymin, ymax)`` of the node area."""
        ny, nx = self.heights.shape
        return (self.x0, self.x0 + (nx - 1) * self.dx, self.y0, self.y0 + (ny - 1) * self.dy)

    @property
    def cell_size(self):
        """Return the smaller node spacing in metres."""
        return min(self.dx, self.dy)

    def node_coordinates(self):
        """Return the 1-D node coordinates ``(xs, ys)``."""
        ny, nx = self.heights.shape
        return self.x0 + self.dx * np.arange(nx), self.y0 + self.dy * np.arange(ny)

    def contains(self, x, y):
        """Return a boolean array: which points lie inside the node area (inclusive)."""
        xmin, xmax, ymin, ymax = self.extent
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        return (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)

    def _cell(self, x, y):
        ny, nx = self.heights.shape
        # NaN coordinates index cell 0 (the callers mask them as outside): casting NaN to
        # an integer would give a garbage index and an IndexError.
        fx = np.nan_to_num((np.asarray(x, dtype=float) - self.x0) / self.dx, nan=0.0)
        fy = np.nan_to_num((np.asarray(y, dtype=float) - self.y0) / self.dy, nan=0.0)
        i = np.clip(np.floor(fx), 0, nx - 2).astype(np.intp)
        j = np.clip(np.floor(fy), 0, ny - 2).astype(np.intp)
        return i, j, np.clip(fx - i, 0.0, 1.0), np.clip(fy - j, 0.0, 1.0)

    def height(self, x, y):
        """
        Return bilinear heights at points ``(x, y)``; NaN outside the grid.

        Parameters
        ----------
        x, y : array_like
            Coordinates in metres, any broadcastable shapes.

        Returns
        -------
        numpy.ndarray
            Heights in metres.

        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        i, j, tx, ty = self._cell(x, y)
        h = self.heights
        z = ((h[j, i] * (1 - tx) + h[j, i + 1] * tx) * (1 - ty)
             + (h[j + 1, i] * (1 - tx) + h[j + 1, i + 1] * tx) * ty)
        return np.where(self.contains(x, y), z, np.nan)

    def cell_max(self, x, y):
        """
        Return the highest corner of the cell that contains each point; NaN outside.

        The bilinear surface of a cell never exceeds its highest corner, so clearance
        measured against this value is a guaranteed lower bound.

        Parameters
        ----------
        x, y : array_like
            Coordinates in metres.

        Returns
        -------
        numpy.ndarray
            Upper bounds of the terrain height in metres.

        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        i, j, _, _ = self._cell(x, y)
        h = self.heights
        z = np.maximum(np.maximum(h[j, i], h[j, i + 1]), np.maximum(h[j + 1, i], h[j + 1, i + 1]))
        return np.where(self.contains(x, y), z, np.nan)


@dataclass(frozen=True)
class GaussianPeak:
    """
    One threat peak of eq. 2.

    Attributes
    ----------
    x, y : float
        Centre in metres.
    height : float
        Peak height h_i in metres (same datum as the grid).
    sigma_x, sigma_y : float
        The slope parameters x_si, y_si of eq. 2 in metres.

    """

    x: float
    y: float
    height: float
    sigma_x: float
    sigma_y: float

    def __post_init__(self):
        for name in ('x', 'y', 'height'):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        for name in ('sigma_x', 'sigma_y'):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))

    def evaluate(self, x, y):
        """Return the peak's eq. 2 term at points ``(x, y)``."""
        return self.height * np.exp(-((np.asarray(x) - self.x) / self.sigma_x) ** 2
                                    - ((np.asarray(y) - self.y) / self.sigma_y) ** 2)


@dataclass(frozen=True)
class ConeThreat:
    """
    The equivalent cone of a mountain (eq. 6) with the crash probability of eq. 7.

    Attributes
    ----------
    x, y : float
        Axis position in metres.
    apex_z : float
        Altitude of the summit in metres.
    base_z : float
        Altitude of the foot of the mountain; ``H = apex_z - base_z`` (> 0).
    base_radius : float
        R_m, the radius of the cone at ``base_z`` in metres (> 0).

    """

    x: float
    y: float
    apex_z: float
    base_z: float
    base_radius: float

    def __post_init__(self):
        for name in ('x', 'y', 'apex_z', 'base_z'):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        object.__setattr__(self, 'base_radius', _positive('base_radius', self.base_radius))
        if not self.apex_z > self.base_z:
            raise ValueError(f'cone apex_z ({self.apex_z}) must be above base_z ({self.base_z})')

    @property
    def height(self):
        """Return H, the height of the summit above the foot of the mountain."""
        return self.apex_z - self.base_z

    @classmethod
    def from_peak(cls, peak, base_z=0.0, radius_factor=CONE_RADIUS_FACTOR):
        """
        Return the equivalent cone of a Gaussian peak.

        Parameters
        ----------
        peak : GaussianPeak
            The peak.
        base_z : float
            Altitude of the foot (the surrounding ground, e.g. ``Z1`` at the centre).
        radius_factor : float
            R_m = radius_factor * sqrt(sigma_x * sigma_y); the default puts the foot where
            the peak has fallen to 5 % of its height.

        Returns
        -------
        ConeThreat
            The cone.

        """
        radius = radius_factor * math.sqrt(peak.sigma_x * peak.sigma_y)
        return cls(peak.x, peak.y, peak.height, min(base_z, peak.height - 1.0), radius)


@dataclass(frozen=True)
class NoFlyZone:
    """
    Vertical cylinder the path must not enter.

    Attributes
    ----------
    x, y : float
        Axis position in metres.
    radius : float
        Radius in metres (> 0).
    z_min, z_max : float
        Vertical extent (absolute altitude); defaults cover all altitudes.

    """

    x: float
    y: float
    radius: float
    z_min: float = -math.inf
    z_max: float = math.inf

    def __post_init__(self):
        for name in ('x', 'y'):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        object.__setattr__(self, 'radius', _positive('radius', self.radius))
        if math.isnan(self.z_min) or math.isnan(self.z_max) or not self.z_min < self.z_max:
            raise ValueError(f'no-fly zone needs z_min < z_max, got {self.z_min}, {self.z_max}')


def cone_arrays(cones):
    """
    Return cone parameters as contiguous arrays for vectorized kernels.

    Parameters
    ----------
    cones : sequence of ConeThreat
        The cones.

    Returns
    -------
    numpy.ndarray
        Shape ``(k, 4)``: columns x, y, apex_z, R_m / H (radius per metre below the apex).

    """
    return np.array([[c.x, c.y, c.apex_z, c.base_radius / c.height] for c in cones],
                    dtype=np.float64).reshape(-1, 4)


def nofly_arrays(zones):
    """
    Return no-fly cylinders as an array of shape ``(k, 5)``: x, y, radius, z_min, z_max.

    Parameters
    ----------
    zones : sequence of NoFlyZone
        The zones.

    Returns
    -------
    numpy.ndarray
        The cylinder parameters.

    """
    return np.array([[z.x, z.y, z.radius, z.z_min, z.z_max] for z in zones],
                    dtype=np.float64).reshape(-1, 5)


def crash_probability(d, z, cones_arr, d_t_min, d_t_max):
    """
    Return the crash probability of eq. 7 for every point and cone.

    Parameters
    ----------
    d : numpy.ndarray
        Horizontal distance from each point to each cone axis, shape ``(..., k)``.
    z : numpy.ndarray
        Altitude of each point, shape ``(..., 1)`` or broadcastable to ``d``.
    cones_arr : numpy.ndarray
        Output of :func:`cone_arrays`, shape ``(k, 4)``.
    d_t_min, d_t_max : float
        Distances of eq. 7 (``0 <= d_t_min < d_t_max``).

    Returns
    -------
    numpy.ndarray
        Probabilities in [0, 1], shape of ``d``.

    """
    depth = cones_arr[:, 2] - z                                   # H - h
    r_t = depth * cones_arr[:, 3]                            # eq. 6: R_T(h) = (H-h)/tan(theta)
    p = np.clip((d_t_max + r_t - d) / (d_t_max - d_t_min), 0.0, 1.0)   # eq. 7
    return np.where(depth >= 0.0, p, 0.0)


def peak_sampling_error(peak, dx, dy):
    """
    Return a bound on how far node sampling at spacing ``dx, dy`` can flatten a peak.

    The bilinear interpolation of ``f`` errs by at most ``dx**2 / 8 * max |f_xx| +
    dy**2 / 8 * max |f_yy|``; for the eq. 2 term ``max |f_xx| = 2 h / sigma_x**2``, so the
    bound is ``h * (dx**2 / (4 sigma_x**2) + dy**2 / (4 sigma_y**2))``, reached (to first
    order) when the summit lies at a cell centre.

    Parameters
    ----------
    peak : GaussianPeak
        The peak.
    dx, dy : float
        Node spacing in metres.

    Returns
    -------
    float
        The error bound in metres (0 for a peak of height <= 0).

    """
    h = max(peak.height, 0.0)
    return h * ((dx / peak.sigma_x) ** 2 + (dy / peak.sigma_y) ** 2) / 4.0


def peak_sampling_tolerance(peak):
    """
    Return the sampling error allowed for a peak (see :data:`PEAK_SAMPLING_ERROR_M`).

    Parameters
    ----------
    peak : GaussianPeak
        The peak.

    Returns
    -------
    float
        ``max(PEAK_SAMPLING_ERROR_M, PEAK_SAMPLING_ERROR_FRACTION * h)`` in metres.

    """
    return max(PEAK_SAMPLING_ERROR_M, PEAK_SAMPLING_ERROR_FRACTION * peak.height)


def peak_refinement_factor(dem, peaks, h_min=0.0):
    """
    Return the integer factor by which the DEM's cells must be split to sample the peaks.

    Peaks that cannot rise above the ``DEM + h_min`` surface by more than their tolerance
    near their centre (within 3 sigma), or whose tail stays below it over the whole grid,
    need nothing.

    Parameters
    ----------
    dem : Grid
        The DEM.
    peaks : sequence of GaussianPeak
        The eq. 2 peaks.
    h_min : float
        H_min of eq. 1.

    Returns
    -------
    int
        1 when the grid is fine enough.

    Raises
    ------
    ValueError
        Naming the peak, its sigma, the cell size and :data:`MAX_REFINED_NODES` when the
        refined grid would be larger than that.

    """
    ny, nx = dem.shape
    xs, ys = dem.node_coordinates()
    xmin, xmax, ymin, ymax = dem.extent
    factor = 1
    for k, peak in enumerate(peaks):
        tol = peak_sampling_tolerance(peak)
        # Largest value of the eq. 2 term anywhere on the grid (at the nearest grid point).
        u = (min(max(peak.x, xmin), xmax) - peak.x) / peak.sigma_x
        v = (min(max(peak.y, ymin), ymax) - peak.y) / peak.sigma_y
        if peak.height * math.exp(-(u * u + v * v)) <= tol:
            continue
        cols = (xs >= peak.x - 3 * peak.sigma_x) & (xs <= peak.x + 3 * peak.sigma_x)
        rows = (ys >= peak.y - 3 * peak.sigma_y) & (ys <= peak.y + 3 * peak.sigma_y)
        if cols.any() and rows.any():
            ground = float(dem.heights[np.ix_(rows, cols)].min()) + h_min
            if peak.height <= ground + tol:
                continue
        need = math.ceil(math.sqrt(peak_sampling_error(peak, dem.dx, dem.dy) / tol) - 1e-9)
        if need <= factor:
            continue
        nodes = ((nx - 1) * need + 1) * ((ny - 1) * need + 1)
        if nodes > MAX_REFINED_NODES:
            raise ValueError(
                f'peak {k} at ({peak.x:g}, {peak.y:g}) m, height {peak.height:g} m, with '
                f'sigma_x = {peak.sigma_x:g} m, sigma_y = {peak.sigma_y:g} m is too narrow for '
                f'the terrain cell of {dem.dx:g} x {dem.dy:g} m: sampling it within '
                f'{tol:g} m needs cells of {dem.dx / need:.3g} x {dem.dy / need:.3g} m, '
                f'{nodes} grid nodes, more than the limit MAX_REFINED_NODES = '
                f'{MAX_REFINED_NODES}; use wider sigmas, a smaller map or a finer DEM')
        factor = need
    return factor


def _refine(dem, factor):
    """Return the DEM resampled bilinearly on nodes ``factor`` times denser (exact)."""
    ny, nx = dem.shape
    xmin, xmax, ymin, ymax = dem.extent
    xs = np.linspace(xmin, xmax, (nx - 1) * factor + 1)
    ys = np.linspace(ymin, ymax, (ny - 1) * factor + 1)
    gx, gy = np.meshgrid(xs, ys)
    # The refined map must not end short of the original one by a rounding error.
    dx, dy = dem.dx / factor, dem.dy / factor
    while dem.x0 + (len(xs) - 1) * dx < xmax:
        dx = np.nextafter(dx, math.inf)
    while dem.y0 + (len(ys) - 1) * dy < ymax:
        dy = np.nextafter(dy, math.inf)
    return Grid(dem.height(gx, gy), dem.x0, dem.y0, float(dx), float(dy))


def resample_node_mask(mask, grid):
    """
    Return a node mask given on a coarser grid of the same extent on ``grid``'s nodes.

    For masks of nodes to raise into walls after :meth:`Environment.from_dem` refined the
    grid: a node of ``grid`` is set when a corner of the coarse cell holding it is set,
    so that the walls on the fine nodes are at least as high everywhere as on the coarse
    ones (the coarse surface is bilinear on every fine cell; raising nodes only adds).

    Parameters
    ----------
    mask : numpy.ndarray
        bool mask of shape ``(my, mx)`` over the nodes of a grid with ``grid.extent``.
    grid : Grid
        The target grid.

    Returns
    -------
    numpy.ndarray
        bool mask of ``grid.shape`` (``mask`` itself when the shapes already agree).

    Raises
    ------
    ValueError
        If ``mask`` is not 2-D with at least 2 x 2 nodes.

    """
    mask = np.asarray(mask, dtype=bool)
    if mask.shape == grid.shape:
        return mask
    if mask.ndim != 2 or mask.shape[0] < 2 or mask.shape[1] < 2:
        raise ValueError(f'mask must be a 2-D array of at least 2 x 2 nodes, got {mask.shape}')
    xmin, xmax, ymin, ymax = grid.extent
    coarse = Grid(np.zeros(mask.shape), xmin, ymin, (xmax - xmin) / (mask.shape[1] - 1),
                  (ymax - ymin) / (mask.shape[0] - 1))
    gx, gy = np.meshgrid(*grid.node_coordinates())
    i, j, _, _ = coarse._cell(gx, gy)
    return mask[j, i] | mask[j, i + 1] | mask[j + 1, i] | mask[j + 1, i + 1]


@dataclass(frozen=True)
class Environment:
    """
    Everything the planner needs to know about the world.

    Attributes
    ----------
    terrain : Grid
        The fused terrain Z of eq. 3 (minimum altitude and threat peaks included).
    cones : tuple of ConeThreat
        Mountain threats (eqs. 6-7).
    no_fly : tuple of NoFlyZone
        Forbidden cylinders.
    h_min : float
        The minimum flight altitude H_min already added to the DEM (for reports).
    crs : str, optional
        Coordinate reference system of the source raster (WKT or EPSG code), if any.
    origin : tuple of float, optional
        Geodetic ``(lat, lon, alt)`` of the map origin ``(0, 0, 0)``, if georeferenced.
    name : str
        Scenario name for reports.
    dem : Grid, optional
        The raw elevation before fusion, for plots.
    geodetic : callable, optional
        Exact map -> WGS84 conversion ``geodetic(x, y) -> (lat, lon)`` when the map frame is
        a shifted projected CRS (rasters); without it, consumers use the ENU tangent plane
        at ``origin``, which is off by metres at kilometres from it on a projected map.
    peaks : tuple of GaussianPeak
        The eq. 2 peaks fused into ``terrain``, kept so that the verifier can evaluate eq. 2
        analytically between grid nodes (empty when the terrain was built otherwise).
    z1 : Grid, optional
        The un-fused eq. 1 grid ``DEM + H_min`` on the nodes of ``terrain``, if known.

    """

    terrain: Grid
    cones: Tuple[ConeThreat, ...] = ()
    no_fly: Tuple[NoFlyZone, ...] = ()
    h_min: float = 0.0
    crs: Optional[str] = None
    origin: Optional[Tuple[float, float, float]] = None
    name: str = 'environment'
    dem: Optional[Grid] = field(default=None, repr=False)
    geodetic: Optional[Callable] = field(default=None, repr=False, compare=False)
    peaks: Tuple[GaussianPeak, ...] = field(default=(), repr=False)
    z1: Optional[Grid] = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, 'cones', tuple(self.cones))
        object.__setattr__(self, 'peaks', tuple(self.peaks))
        object.__setattr__(self, 'no_fly', tuple(self.no_fly))
        object.__setattr__(self, 'h_min', _finite('h_min', self.h_min))
        if self.h_min < 0:
            raise ValueError(f'h_min must be >= 0, got {self.h_min}')

    @classmethod
    def from_dem(cls, dem, *, h_min=0.0, peaks=(), cones=None, no_fly=(), crs=None,
                 origin=None, name='environment', geodetic=None):
        """
        Fuse a DEM and Gaussian peaks into an environment (eqs. 1-3).

        A peak too narrow for the DEM's cells would be flattened by sampling eq. 2 at the
        nodes only; the grid is then refined by an integer factor (the DEM resampled
        bilinearly, which reproduces its bilinear surface exactly) until every peak is
        represented within ``max(PEAK_SAMPLING_ERROR_M, PEAK_SAMPLING_ERROR_FRACTION * h)``
        (see :func:`peak_refinement_factor`), within :data:`MAX_REFINED_NODES` nodes.

        Parameters
        ----------
        dem : Grid
            Raw elevation f(x, y).
        h_min : float
            Minimum flight altitude H_min of eq. 1, added to the DEM.
        peaks : sequence of GaussianPeak
            Threat peaks of eq. 2.
        cones : sequence of ConeThreat, optional
            Mountain threats; by default the equivalent cone of every peak, its foot at
            ``Z1`` below the summit.
        no_fly : sequence of NoFlyZone
            Forbidden cylinders.
        crs : str, optional
            Coordinate reference system of the DEM.
        origin : tuple, optional
            Geodetic origin ``(lat, lon, alt)`` of the local frame.
        name : str
            Scenario name.
        geodetic : callable, optional
            Exact map -> WGS84 conversion ``(x, y) -> (lat, lon)`` (see the attribute).

        Returns
        -------
        Environment
            The fused environment; ``dem``, ``z1`` and ``terrain`` share the (possibly
            refined) nodes.

        Raises
        ------
        ValueError
            If a peak would need a grid of more than :data:`MAX_REFINED_NODES` nodes.

        """
        peaks = tuple(peaks)
        factor = peak_refinement_factor(dem, peaks, h_min)
        if factor > 1:
            dem = _refine(dem, factor)
        xs, ys = dem.node_coordinates()
        gx, gy = np.meshgrid(xs, ys)
        z1 = dem.heights + h_min                                           # eq. 1
        z2 = np.zeros_like(z1)
        for peak in peaks:
            z2 += peak.evaluate(gx, gy)                                     # eq. 2
        fused = Grid(np.maximum(z1, z2), dem.x0, dem.y0, dem.dx, dem.dy)   # eq. 3
        z1_grid = Grid(z1, dem.x0, dem.y0, dem.dx, dem.dy)
        if cones is None:
            cones = [ConeThreat.from_peak(p, base_z=float(np.nan_to_num(
                z1_grid.height(p.x, p.y), nan=0.0))) for p in peaks
                if z1_grid.contains(p.x, p.y) and p.height > z1_grid.height(p.x, p.y)]
        return cls(fused, tuple(cones), tuple(no_fly), h_min, crs, origin, name, dem, geodetic,
                   peaks, z1_grid)

    @property
    def extent(self):
        """Return ``(xmin, xmax, ymin, ymax)`` of the planning area."""
        return self.terrain.extent

    def altitude_above_terrain(self, x, y, agl):
        """
        Return the map-frame altitude ``agl`` metres above the terrain cell at ``(x, y)``.

        The one rule for an end point given without an altitude (a CLI ``--goal X,Y``, a
        ROS goal with z = 0): the highest corner of the cell of the fused terrain (eq. 3),
        plus ``agl``, so the point clears the surface anywhere in the cell.

        Parameters
        ----------
        x, y : float
            Map coordinates in metres.
        agl : float
            Height above the terrain in metres.

        Returns
        -------
        float
            The altitude.

        Raises
        ------
        ValueError
            If ``(x, y)`` is outside the map (no terrain to stand on).

        """
        if not bool(self.terrain.contains(x, y)):
            xmin, xmax, ymin, ymax = self.extent
            raise ValueError(f'({float(x):g}, {float(y):g}) is outside the map x in '
                             f'[{xmin:g}, {xmax:g}], y in [{ymin:g}, {ymax:g}]: no terrain '
                             'height to add an altitude above the ground to')
        return float(self.terrain.cell_max(x, y)) + float(agl)

    def cone_array(self):
        """Return :func:`cone_arrays` of the cones."""
        return cone_arrays(self.cones)

    def nofly_array(self):
        """Return :func:`nofly_arrays` of the no-fly zones."""
        return nofly_arrays(self.no_fly)

    def threat_probability(self, points, d_t_min, d_t_max):
        """
        Return the crash probability of every point under every cone (eq. 7).

        Parameters
        ----------
        points : array_like
            Points of shape ``(n, 3)``.
        d_t_min, d_t_max : float
            Distances of eq. 7.

        Returns
        -------
        numpy.ndarray
            Shape ``(n, k)`` for ``k`` cones.

        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        arr = self.cone_array()
        d = np.hypot(pts[:, :1] - arr[:, 0], pts[:, 1:2] - arr[:, 1])
        return crash_probability(d, pts[:, 2:3], arr, d_t_min, d_t_max)

    def in_no_fly(self, points):
        """Return, per point, the index of the no-fly zone it is in, or -1."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        arr = self.nofly_array()
        if arr.shape[0] == 0:
            return np.full(pts.shape[0], -1)
        d = np.hypot(pts[:, :1] - arr[:, 0], pts[:, 1:2] - arr[:, 1])
        inside = (d < arr[:, 2]) & (pts[:, 2:3] >= arr[:, 3]) & (pts[:, 2:3] <= arr[:, 4])
        return np.where(inside.any(axis=1), inside.argmax(axis=1), -1)
