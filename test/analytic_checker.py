# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Independent analytic safety checker and random-scenario generator (tests and benchmark).

The checker is deliberately simple and shares no code with ``planning/verify.py``:

* eqs. 1-3 at every point: ``Z = max(f(x, y) + H_min, sum_i h_i exp(...))`` with the raw
  DEM interpolated bilinearly by :class:`scipy.interpolate.RegularGridInterpolator` and
  the Gaussian sum evaluated exactly (no grid);
* the path resampled every metre on each straight leg (every vertex kept);
* no-fly cylinders: the smallest horizontal distance of each leg's part inside the
  cylinder's vertical extent, found with :func:`scipy.optimize.minimize_scalar` (the
  squared distance is convex in the leg parameter), plus the 1 m samples;
* map bounds and the ceiling.

:func:`random_scenario` draws seeded scenarios (random DEM size and cell, broad and narrow
peaks, small no-fly zones on the start-goal line), :func:`run_scenarios` plans each with a
small budget and checks every reported success.
"""

import math
import time

from agwo_planner.env.model import Environment, GaussianPeak, Grid, NoFlyZone
from agwo_planner.planning.planner import plan, PlannerConfig
import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.ndimage import gaussian_filter
from scipy.optimize import minimize_scalar

#: Resampling step of the checker along every leg, metres.
STEP_M = 1.0


def eq3_surface(heights, x0, y0, cell, h_min, peaks, x, y):
    """
    Return eq. 3 at points, from the raw DEM and the peaks (no grid for eq. 2).

    Parameters
    ----------
    heights : numpy.ndarray
        Raw DEM node heights ``(ny, nx)``, rows south to north.
    x0, y0, cell : float
        South-west node and node spacing in metres.
    h_min : float
        H_min of eq. 1.
    peaks : sequence of GaussianPeak
        The eq. 2 peaks.
    x, y : numpy.ndarray
        Coordinates, shape ``(n,)``.

    Returns
    -------
    numpy.ndarray
        ``max(Z1, Z2)`` at the points.

    """
    ny, nx = heights.shape
    interp = RegularGridInterpolator((y0 + cell * np.arange(ny), x0 + cell * np.arange(nx)),
                                     heights, method='linear')
    z1 = interp(np.column_stack([y, x])) + h_min                                    # eq. 1
    z2 = np.zeros_like(z1)
    for p in peaks:
        z2 += p.height * np.exp(-((x - p.x) / p.sigma_x) ** 2
                                - ((y - p.y) / p.sigma_y) ** 2)                     # eq. 2
    return np.maximum(z1, z2)                                                       # eq. 3


def resample(path, step=STEP_M):
    """
    Return the path's straight legs resampled every ``step`` metres (vertices kept).

    Parameters
    ----------
    path : numpy.ndarray
        Vertices ``(m, 3)``.
    step : float
        Largest spacing in metres.

    Returns
    -------
    numpy.ndarray
        Samples ``(M, 3)``.

    """
    counts = np.maximum(1, np.ceil(np.linalg.norm(np.diff(path, axis=0), axis=1) / step))
    legs = np.repeat(np.arange(len(path) - 1), counts.astype(int))
    # Position of every sample within its leg: 1 / n, 2 / n, ..., n / n.
    within = np.arange(len(legs)) - np.searchsorted(legs, legs) + 1.0
    frac = within / counts[legs]
    out = path[legs] + frac[:, None] * (path[legs + 1] - path[legs])
    return np.vstack([path[:1], out])


def leg_cylinder_distance(a, b, zone):
    """
    Return the smallest horizontal axis distance of leg ``a -> b`` within a zone's extent.

    Parameters
    ----------
    a, b : numpy.ndarray
        Leg ends ``(3,)``.
    zone : NoFlyZone
        The cylinder.

    Returns
    -------
    float
        The distance in metres, inf when the leg never is within ``[z_min, z_max]``.

    """
    if a[2] == b[2]:
        if not zone.z_min <= a[2] <= zone.z_max:
            return math.inf
        lo, hi = 0.0, 1.0
    else:
        ta = (zone.z_min - a[2]) / (b[2] - a[2])
        tb = (zone.z_max - a[2]) / (b[2] - a[2])
        lo, hi = max(0.0, min(ta, tb)), min(1.0, max(ta, tb))
        if lo > hi:
            return math.inf

    def dist2(t):
        p = a + t * (b - a)
        return (p[0] - zone.x) ** 2 + (p[1] - zone.y) ** 2

    ends = min(dist2(lo), dist2(hi))
    if hi - lo < 1e-12:
        return math.sqrt(ends)
    res = minimize_scalar(dist2, bounds=(lo, hi), method='bounded',
                          options={'xatol': 1e-10 * max(1.0, hi - lo)})
    return math.sqrt(min(ends, float(res.fun)))


def check_path(world, path, d_t_min, ceiling_m=None):
    """
    Check a path against eq. 3, the no-fly cylinders, the map and the ceiling.

    Parameters
    ----------
    world : dict
        ``heights, x0, y0, cell, h_min, peaks, no_fly`` (see :func:`random_scenario`).
    path : numpy.ndarray
        Vertices ``(m, 3)`` flown as straight legs.
    d_t_min : float
        Required clearance above eq. 3 in metres.
    ceiling_m : float, optional
        Highest allowed altitude.

    Returns
    -------
    dict
        ``safe`` (bool), ``problems`` (list of str) and ``margin_m``: the smallest
        clearance above eq. 3 minus ``d_t_min`` on the 1 m samples.

    """
    path = np.asarray(path, dtype=float)
    pts = resample(path)
    heights, cell = world['heights'], world['cell']
    ny, nx = heights.shape
    x0, y0 = world['x0'], world['y0']
    problems = []
    inside = ((pts[:, 0] >= x0) & (pts[:, 0] <= x0 + (nx - 1) * cell)
              & (pts[:, 1] >= y0) & (pts[:, 1] <= y0 + (ny - 1) * cell))
    if not inside.all():
        return {'safe': False, 'problems': ['leaves the map'], 'margin_m': -math.inf}
    surface = eq3_surface(heights, x0, y0, cell, world['h_min'], world['peaks'],
                          pts[:, 0], pts[:, 1])
    margin = float((pts[:, 2] - surface).min() - d_t_min)
    if margin < -1e-6:
        problems.append(f'clearance {margin + d_t_min:.3f} m < d_t_min {d_t_min}')
    for k, zone in enumerate(world['no_fly']):
        near = np.hypot(pts[:, 0] - zone.x, pts[:, 1] - zone.y) < zone.radius
        near &= (pts[:, 2] >= zone.z_min) & (pts[:, 2] <= zone.z_max)
        if near.any():
            problems.append(f'sample inside no-fly zone {k}')
            continue
        # Exact distances on the legs that come anywhere near the zone.
        lo = np.minimum(path[:-1, :2], path[1:, :2])
        hi = np.maximum(path[:-1, :2], path[1:, :2])
        c = np.array([zone.x, zone.y])
        close = np.all((lo <= c + zone.radius) & (hi >= c - zone.radius), axis=1)
        for leg in np.flatnonzero(close):
            d = leg_cylinder_distance(path[leg], path[leg + 1], zone)
            if d < zone.radius - 1e-9:
                problems.append(f'leg {leg} enters no-fly zone {k} by {zone.radius - d:.3f} m')
                break
    if ceiling_m is not None and pts[:, 2].max() > ceiling_m + 1e-9:
        problems.append(f'altitude {pts[:, 2].max():.1f} m above the ceiling {ceiling_m}')
    return {'safe': not problems, 'problems': problems, 'margin_m': margin}


def random_scenario(rng, *, max_nodes=40):
    """
    Draw a random scenario (seeded through ``rng``).

    Parameters
    ----------
    rng : numpy.random.Generator
        The random generator.
    max_nodes : int
        Largest DEM side in nodes.

    Returns
    -------
    dict
        The world of :func:`check_path` plus ``start``, ``goal``, ``d_t_min``,
        ``d_t_max`` and ``ceiling_m``.

    """
    cell = float(rng.choice([20.0, 50.0, 100.0]))
    ny, nx = (int(v) for v in rng.integers(12, max_nodes + 1, size=2))
    relief = rng.uniform(20.0, 400.0)
    noise = gaussian_filter(rng.standard_normal((ny, nx)), sigma=rng.uniform(1.0, 4.0))
    heights = (noise - noise.min()) / max(np.ptp(noise), 1e-9) * relief
    x0, y0 = rng.uniform(-1000.0, 1000.0, size=2)
    width, depth = (nx - 1) * cell, (ny - 1) * cell
    h_min = float(rng.choice([0.0, rng.uniform(0.0, 50.0)]))
    start = np.array([x0 + rng.uniform(0, 0.25) * width, y0 + rng.uniform(0, 1) * depth, 0.0])
    goal = np.array([x0 + rng.uniform(0.75, 1) * width, y0 + rng.uniform(0, 1) * depth, 0.0])
    peaks = []
    for _ in range(int(rng.integers(0, 5))):
        narrow = rng.random() < 0.4
        scale = cell * (rng.uniform(0.6, 1.5) if narrow else rng.uniform(2.0, 8.0))
        if rng.random() < 0.5:      # on the start-goal line
            c = start[:2] + rng.uniform(0.2, 0.8) * (goal[:2] - start[:2])
        else:
            c = (x0 + rng.uniform(0, width), y0 + rng.uniform(0, depth))
        peaks.append(GaussianPeak(c[0], c[1], relief + h_min + rng.uniform(30.0, 500.0),
                                  scale * rng.uniform(0.8, 1.25), scale * rng.uniform(0.8, 1.25)))
    no_fly = []
    for _ in range(int(rng.integers(0, 4))):
        # Small zones on the start-goal line, some with a finite vertical extent.
        t = rng.uniform(0.25, 0.75)
        c = start[:2] + t * (goal[:2] - start[:2]) + rng.normal(0.0, cell * 0.3, size=2)
        radius = float(rng.choice([rng.uniform(3.0, 0.5 * cell), rng.uniform(0.5, 3.0) * cell]))
        if rng.random() < 0.3:
            z_min = float(rng.uniform(0.0, relief))
            no_fly.append(NoFlyZone(c[0], c[1], radius, z_min, z_min + rng.uniform(50, 400)))
        else:
            no_fly.append(NoFlyZone(c[0], c[1], radius))
    d_t_min = float(rng.uniform(5.0, 30.0))
    world = {'heights': heights, 'x0': float(x0), 'y0': float(y0), 'cell': cell,
             'h_min': h_min, 'peaks': peaks, 'no_fly': no_fly}
    for p in (start, goal):
        ground = eq3_surface(heights, x0, y0, cell, h_min, peaks, p[:1], p[1:2])[0]
        p[2] = ground + d_t_min + rng.uniform(20.0, 300.0)
    ceiling = None
    if rng.random() < 0.3:
        ceiling = float(max(start[2], goal[2]) + rng.uniform(50.0, 600.0))
    world.update(start=start, goal=goal, d_t_min=d_t_min,
                 d_t_max=d_t_min + float(rng.uniform(100.0, 300.0)), ceiling_m=ceiling)
    return world


def environment(world):
    """
    Return the planner's environment of a drawn world (``Environment.from_dem``).

    Parameters
    ----------
    world : dict
        Output of :func:`random_scenario`.

    Returns
    -------
    Environment
        The fused environment (may raise ValueError for a too-narrow peak).

    """
    dem = Grid(world['heights'], world['x0'], world['y0'], world['cell'], world['cell'])
    return Environment.from_dem(dem, h_min=world['h_min'], peaks=world['peaks'],
                                no_fly=world['no_fly'])


def run_scenarios(n, seed, *, pop_size=16, max_iter=60, max_nodes=40):
    """
    Plan ``n`` random scenarios with a small budget and check every success.

    Parameters
    ----------
    n : int
        Number of scenarios.
    seed : int
        Seed of the scenario stream (scenario k uses ``[seed, k]``).
    pop_size, max_iter : int
        Planner budget.
    max_nodes : int
        Largest DEM side in nodes.

    Returns
    -------
    dict
        Counts: ``scenarios``, ``rejected`` (from_dem ValueError), ``successes``,
        ``failures`` by code, ``unsafe_successes``, ``unsafe`` (details of the first
        ones), ``worst_margin_m`` (smallest clearance above eq. 3 minus d_t_min over the
        successes) and ``runtime_s``.

    """
    t0 = time.perf_counter()
    counts = {'scenarios': n, 'rejected': 0, 'successes': 0, 'failures': {},
              'unsafe_successes': 0, 'unsafe': [], 'worst_margin_m': math.inf}
    for k in range(n):
        rng = np.random.default_rng([seed, k])
        world = random_scenario(rng, max_nodes=max_nodes)
        try:
            env = environment(world)
        except ValueError:
            counts['rejected'] += 1
            continue
        # No search margin: the verifier alone stands between the search and a success.
        config = PlannerConfig(pop_size=pop_size, max_iter=max_iter, seed=k,
                               d_t_min=world['d_t_min'], d_t_max=world['d_t_max'],
                               ceiling_m=world['ceiling_m'], search_margin_m=0.0)
        result = plan(env, world['start'], world['goal'], config)
        if not result.success:
            counts['failures'][result.code] = counts['failures'].get(result.code, 0) + 1
            continue
        counts['successes'] += 1
        verdict = check_path(world, result.path, world['d_t_min'], world['ceiling_m'])
        counts['worst_margin_m'] = min(counts['worst_margin_m'], verdict['margin_m'])
        if not verdict['safe']:
            counts['unsafe_successes'] += 1
            if len(counts['unsafe']) < 10:
                counts['unsafe'].append({'scenario': k, 'problems': verdict['problems']})
    counts['runtime_s'] = time.perf_counter() - t0
    return counts
