# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Seeded synthetic terrain and threat peaks that block a straight start-goal line.

:func:`synthetic_dem` low-pass filters white noise with a Gaussian kernel
(``scipy.ndimage.gaussian_filter``) and rescales it so the lowest node sits at
``base_m`` and the highest at ``base_m + relief_m``: smooth rolling hills whose
typical width is set by ``feature_m``.  The same seed always gives the same grid.

:func:`blocking_peaks` places Gaussian peaks (eq. 2) along a start-goal segment
so that at least one of them rises above the segment, and
:func:`segment_clearance` measures how far a straight segment clears (or
penetrates) a terrain grid.
"""

import math

from agwo_planner.env.model import GaussianPeak, Grid
from agwo_planner.limits import check_grid_cells, check_smoothing, MAX_GRID_CELLS
import numpy as np
from scipy import ndimage

#: Largest number of grid nodes :func:`synthetic_dem` builds (``limits.MAX_GRID_CELLS``).
MAX_NODES = MAX_GRID_CELLS


def synthetic_dem(shape, cell, *, rng, relief_m=300.0, base_m=0.0, feature_m=None,
                  x0=0.0, y0=0.0):
    """
    Return a smooth, seeded synthetic elevation grid.

    Parameters
    ----------
    shape : tuple of int
        ``(ny, nx)`` number of nodes, each at least 2.
    cell : float
        Node spacing in metres (> 0), the same along x and y.
    rng : numpy.random.Generator or int
        Random generator or seed (normalised with ``numpy.random.default_rng``).
    relief_m : float
        Height difference between the lowest and the highest node in metres (>= 0).
    base_m : float
        Height of the lowest node in metres.
    feature_m : float, optional
        Standard deviation of the smoothing kernel in metres, i.e. the typical
        half-width of a hill; default 10 % of the shorter map side (at least one cell).
    x0, y0 : float
        Coordinates of node ``(0, 0)``.

    Returns
    -------
    Grid
        The elevation grid; ``heights.min() == base_m`` and
        ``heights.max() == base_m + relief_m`` (up to rounding).

    Raises
    ------
    ValueError
        If an argument is out of range.

    """
    ny, nx = _shape(shape)
    cell = _checked('cell', cell, positive=True)
    relief_m = _checked('relief_m', relief_m)
    if relief_m < 0:
        raise ValueError(f'relief_m must be >= 0, got {relief_m}')
    base_m = _checked('base_m', base_m)
    if feature_m is None:
        feature_m = max(cell, 0.1 * cell * (min(ny, nx) - 1))
    feature_m = _checked('feature_m', feature_m, positive=True)
    check_smoothing(ny * nx, feature_m / cell)
    rng = np.random.default_rng(rng)
    noise = rng.standard_normal((ny, nx))
    smooth = ndimage.gaussian_filter(noise, sigma=feature_m / cell, mode='reflect')
    lo, hi = float(smooth.min()), float(smooth.max())
    unit = (smooth - lo) / (hi - lo) if hi > lo else np.zeros_like(smooth)
    return Grid(base_m + relief_m * unit, x0, y0, cell, cell)


def flat_dem(shape, cell, *, elevation_m=0.0, x0=0.0, y0=0.0):
    """
    Return a flat elevation grid.

    Parameters
    ----------
    shape : tuple of int
        ``(ny, nx)`` number of nodes, each at least 2.
    cell : float
        Node spacing in metres (> 0).
    elevation_m : float
        Height of every node in metres.
    x0, y0 : float
        Coordinates of node ``(0, 0)``.

    Returns
    -------
    Grid
        The flat grid.

    """
    ny, nx = _shape(shape)
    cell = _checked('cell', cell, positive=True)
    return Grid(np.full((ny, nx), _checked('elevation_m', elevation_m)), x0, y0, cell, cell)


def blocking_peaks(start, goal, *, rng, n_peaks=3, height_range=(3200.0, 4500.0),
                   sigma_range=(1000.0, 2500.0), margin_m=100.0, lateral_sigmas=1.5):
    """
    Return Gaussian peaks (eq. 2) placed so that the straight start-goal segment is blocked.

    The first peak sits on the segment (lateral offset at most 0.2 sigma) at least
    ``margin_m`` above it; the others alternate left and right of the segment at
    0.5 to ``lateral_sigmas`` of their cross-track sigma, which leaves gaps to fly
    through or around.  Peak centres are spread over the middle half of the segment.

    Parameters
    ----------
    start, goal : array_like
        ``(x, y, z)`` end points in metres.
    rng : numpy.random.Generator or int
        Random generator or seed.
    n_peaks : int
        Number of peaks (>= 1).
    height_range : tuple of float
        ``(low, high)`` peak heights h_i in metres.
    sigma_range : tuple of float
        ``(low, high)`` of the slope parameters x_si, y_si in metres (> 0).
    margin_m : float
        How far the blocking peak must rise above the segment, in metres (>= 0).
    lateral_sigmas : float
        Largest lateral offset of the other peaks in units of their sigma (>= 0.5).

    Returns
    -------
    tuple of GaussianPeak
        The peaks, the blocking one first.

    Raises
    ------
    ValueError
        If an argument is out of range, or ``height_range`` is too low to block the
        segment at its altitude.

    """
    start = _point('start', start)
    goal = _point('goal', goal)
    n_peaks = int(n_peaks)
    if n_peaks < 1:
        raise ValueError(f'n_peaks must be >= 1, got {n_peaks}')
    h_lo, h_hi = _range('height_range', height_range)
    s_lo, s_hi = _range('sigma_range', sigma_range)
    if s_lo <= 0:
        raise ValueError(f'sigma_range must be > 0, got {sigma_range!r}')
    margin_m = _checked('margin_m', margin_m)
    if margin_m < 0:
        raise ValueError(f'margin_m must be >= 0, got {margin_m}')
    lateral_sigmas = _checked('lateral_sigmas', lateral_sigmas)
    if lateral_sigmas < 0.5:
        raise ValueError(f'lateral_sigmas must be >= 0.5, got {lateral_sigmas}')
    axis = goal[:2] - start[:2]
    length = float(np.hypot(*axis))
    if length == 0.0:
        raise ValueError('start and goal must differ horizontally')
    along = axis / length
    left = np.array([-along[1], along[0]])
    rng = np.random.default_rng(rng)
    fractions = 0.25 + 0.5 * (np.arange(n_peaks) + rng.uniform(0.2, 0.8, n_peaks)) / n_peaks
    first = int(rng.integers(n_peaks))          # which station holds the blocking peak
    sigmas = rng.uniform(s_lo, s_hi, (n_peaks, 2))
    heights = rng.uniform(h_lo, h_hi, n_peaks)
    peaks = []
    for k in range(n_peaks):
        sx, sy = sigmas[k]
        cross_sigma = 1.0 / math.hypot(left[0] / sx, left[1] / sy)
        if k == 0:
            t = fractions[first]
            offset = rng.uniform(-0.2, 0.2) * cross_sigma
        else:
            t = fractions[k if k != first else 0]
            side = 1.0 if k % 2 else -1.0
            offset = side * rng.uniform(0.5, lateral_sigmas) * cross_sigma
        centre = start[:2] + t * axis + offset * left
        height = heights[k]
        if k == 0:
            line_z = start[2] + t * (goal[2] - start[2])
            needed = (line_z + margin_m) / math.exp(-(offset / cross_sigma) ** 2)
            if needed > h_hi:
                raise ValueError(
                    f'height_range upper bound {h_hi} is too low to block the segment: '
                    f'the blocking peak needs at least {needed:.1f} m')
            height = max(height, needed)
        peaks.append(GaussianPeak(float(centre[0]), float(centre[1]), float(height),
                                  float(sx), float(sy)))
    return tuple(peaks)


def segment_clearance(grid, start, goal, *, spacing=None):
    """
    Return the smallest clearance of a straight segment above a terrain grid.

    Parameters
    ----------
    grid : Grid
        Terrain (for example ``Environment.terrain``, the fused terrain).
    start, goal : array_like
        ``(x, y, z)`` end points in metres.
    spacing : float, optional
        Distance between samples in metres; default half the grid's cell size.

    Returns
    -------
    clearance : float
        ``min(z - terrain(x, y))`` over the samples inside the grid, in metres;
        negative means the segment passes through the terrain (its depth).  NaN if
        no sample lies inside the grid.
    point : numpy.ndarray
        The sample ``(x, y, z)`` where the minimum is reached.

    """
    start = _point('start', start)
    goal = _point('goal', goal)
    if spacing is None:
        spacing = 0.5 * grid.cell_size
    spacing = _checked('spacing', spacing, positive=True)
    n = max(2, int(math.ceil(np.linalg.norm(goal[:2] - start[:2]) / spacing)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = start + t * (goal - start)
    clearance = pts[:, 2] - grid.height(pts[:, 0], pts[:, 1])
    if not np.any(np.isfinite(clearance)):
        return math.nan, pts[0]
    k = int(np.nanargmin(clearance))
    return float(clearance[k]), pts[k]


def _shape(shape):
    try:
        ny, nx = (int(n) for n in shape)
    except (TypeError, ValueError):
        raise ValueError(f'shape must be (ny, nx) integers, got {shape!r}') from None
    if ny < 2 or nx < 2:
        raise ValueError(f'shape must be at least (2, 2), got {(ny, nx)}')
    check_grid_cells(ny, nx, f'shape {(ny, nx)}', '; use a larger cell')
    return ny, nx


def _checked(name, value, positive=False):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value}')
    if positive and value <= 0:
        raise ValueError(f'{name} must be > 0, got {value}')
    return value


def _point(name, value):
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be 3 finite numbers (x, y, z), got {value!r}')
    return arr


def _range(name, value):
    try:
        pair = list(value)
    except TypeError:
        pair = []
    if len(pair) != 2:
        raise ValueError(f'{name} must be a (low, high) pair, got {value!r}')
    lo, hi = (_checked(name, v) for v in pair)
    if lo > hi:
        raise ValueError(f'{name} must have low <= high, got {value!r}')
    return lo, hi
