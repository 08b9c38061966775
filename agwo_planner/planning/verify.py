# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Safety verification of a path, independent of the optimizer's cost.

The verdict is exact or conservative everywhere on the legs, not only at samples:

* No-fly cylinders (:func:`nofly_closest_approach`): for every straight leg and every
  cylinder, the exact smallest horizontal distance from the axis to the part of the
  3-D leg inside the cylinder's vertical extent ``[z_min, z_max]``.
* Terrain (eq. 3, ``Z = max(Z1, Z2)``): the legs are cut into intervals no longer than
  half a terrain cell.  On an interval the surface is bounded from above by the highest
  corner of every grid cell the interval can touch (this bounds the bilinear grid,
  which includes walls raised into it) and by eq. 2 evaluated analytically at the
  interval's ends plus a Lipschitz bound on its rise in between: the gradient of
  ``h exp(-r^2)`` is at most ``2 h / min(sigma) * g(r)`` with ``g(r) = r exp(-r^2)``,
  whose maximum ``g(1 / sqrt 2)`` gives the global ``h sqrt(2 / e) / min(sigma)``; on an
  interval whose normalised distance from the summit is at least ``r_lo`` the bound
  uses ``g(max(r_lo, 1 / sqrt 2))``.  The path's altitude is linear on an interval, so
  ``min(z_a, z_b)`` minus that bound is a lower bound of the clearance on all of it.
  Intervals whose bound does not prove ``d_t_min`` are split (into
  :data:`REFINE_SPLIT` pieces) until it does, until a sample itself fails, or until
  they are shorter than :data:`MIN_INTERVAL_M`; so a path is rejected only when its
  clearance is below ``d_t_min`` somewhere or within the remaining slack of it: at most
  ``L * MIN_INTERVAL_M / 2`` for eq. 2 (``L = sum_i h_i sqrt(2 / e) / min(sigma_i)``:
  0.2 m for a 500 m peak with sigma 50 m), plus the climb or dive of the path over
  :data:`MIN_INTERVAL_M` where it crosses into a higher cell.

The grid part is the highest-corner bound of the fused grid, as before; with the grids of
:meth:`~agwo_planner.env.model.Environment.from_dem` (eq. 2 sampled at the nodes, or walls
raised into them) that is at least eq. 1 plus the node values.  A passed path therefore has
at least ``d_t_min`` of clearance above eq. 3 (bilinear DEM + H_min, analytic eq. 2) on
every point of its legs.
"""

from dataclasses import dataclass, field
import math
from typing import Optional, Tuple

from agwo_planner.codes import Code
from agwo_planner.planning.cost import Limits
import numpy as np

#: Each interval whose clearance bound fails is split into this many pieces per round.
REFINE_SPLIT = 4

#: Intervals are not split below this horizontal length (metres): one still failing its
#: bound then fails the verdict (conservatively, with the bound in the message).
MIN_INTERVAL_M = 0.05

#: Largest number of intervals the refinement may create for one path; beyond it the
#: verdict fails conservatively (never reached by paths that clear ``d_t_min`` by metres).
MAX_REFINED_INTERVALS = 2_000_000

#: Peaks whose eq. 2 term stays below this many metres over the whole path's bounding box
#: are not evaluated; the sum of their maxima there is added to the terrain bound instead.
PEAK_PRUNE_M = 1e-3

# g(r) = r exp(-r^2) is largest at r = 1 / sqrt(2) (where 2 g = sqrt(2 / e)).
_R_STEEPEST = 1.0 / math.sqrt(2.0)

# Chunk size (legs x zones or intervals x peaks) of the vectorized kernels, to bound memory.
_CHUNK = 1 << 20

# Failure codes (agwo_planner.codes.Code, with nav2's ComputePathToPose numbers).
OK = Code.OK
START_OUTSIDE_MAP = Code.START_OUTSIDE_MAP
GOAL_OUTSIDE_MAP = Code.GOAL_OUTSIDE_MAP
START_OCCUPIED = Code.START_OCCUPIED
GOAL_OCCUPIED = Code.GOAL_OCCUPIED
OUTSIDE_MAP = Code.OUTSIDE_MAP
TERRAIN_CLEARANCE = Code.TERRAIN_CLEARANCE
NO_FLY_ZONE = Code.NO_FLY_ZONE
ALTITUDE_BAND = Code.ALTITUDE_BAND
CEILING = Code.CEILING
CLIMB_ANGLE = Code.CLIMB_ANGLE
TURN_ANGLE = Code.TURN_ANGLE
INVALID_PATH = Code.INVALID_PATH


@dataclass(frozen=True)
class VerificationReport:
    """
    Outcome of a dense path check.

    Attributes
    ----------
    ok : bool
        True when every check passed.
    code : str
        ``'OK'`` or the first failed check (``TERRAIN_CLEARANCE``, ``NO_FLY_ZONE`` ...).
    reason : str
        Human-readable explanation, with the location of the failure.
    where : tuple of float, optional
        ``(x, y, z)`` of the first failing sample.
    min_clearance_m : float
        Smallest clearance at the samples (including those the terrain bound added) above
        the highest corner of the cell under each and above the analytic eq. 2.
    max_climb_deg : float
        Steepest climb or dive between consecutive samples.
    max_turn_deg : float
        Largest horizontal heading change at a vertex of the checked polyline
        (or at the spline knots, for smoothed paths).
    length_m : float
        3-D length of the checked path.
    n_samples : int
        Number of samples checked.
    spacing_m : float
        Largest distance between consecutive samples.
    clearance_bound_m : float
        A proven lower bound of that clearance everywhere on the legs; it is only
        tightened until it proves ``d_t_min``, so it can be well below the true minimum
        far above the terrain.
    refined_samples : int
        Extra samples the terrain bound needed (included in ``n_samples``).
    nofly_margin_m : float
        Smallest horizontal distance from a leg (the part within a cylinder's vertical
        extent) to a no-fly cylinder's wall, over the legs whose bounding box comes within
        two radii of the axis; negative inside, inf when no leg comes that close.
    peak_slack_m : float
        The Lipschitz allowance for eq. 2 between samples on the interval with the
        smallest clearance bound (0 without peaks near it).
    details : dict
        Free-form extras.

    """

    ok: bool
    code: str
    reason: str
    where: Optional[Tuple[float, float, float]] = None
    min_clearance_m: float = math.nan
    max_climb_deg: float = math.nan
    max_turn_deg: float = math.nan
    length_m: float = math.nan
    n_samples: int = 0
    spacing_m: float = math.nan
    clearance_bound_m: float = math.nan
    refined_samples: int = 0
    nofly_margin_m: float = math.nan
    peak_slack_m: float = math.nan
    details: dict = field(default_factory=dict, repr=False)


def densify(points, spacing):
    """
    Insert points on straight legs so that consecutive samples are at most ``spacing`` apart.

    Parameters
    ----------
    points : numpy.ndarray
        Polyline vertices, shape ``(m, 3)``.
    spacing : float
        Maximum distance in metres.

    Returns
    -------
    numpy.ndarray
        Samples of shape ``(M, 3)`` including every vertex.

    """
    points = np.asarray(points, dtype=float)
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    pieces = np.maximum(1, np.ceil(seg / spacing).astype(int))
    owner = np.repeat(np.arange(len(seg)), pieces)
    first = np.cumsum(pieces) - pieces                   # index of each leg's first sample
    t = (np.arange(int(pieces.sum())) - first[owner]) / pieces[owner]
    dense = points[owner] + t[:, None] * (points[owner + 1] - points[owner])
    return np.vstack([dense, points[-1:]])


def turn_angles_deg(vertices):
    """
    Return the horizontal heading change at every interior vertex, in degrees.

    Parameters
    ----------
    vertices : numpy.ndarray
        Polyline vertices, shape ``(m, 3)``.

    Returns
    -------
    numpy.ndarray
        Angles of shape ``(m - 2,)``; legs without horizontal extent count as 0.

    """
    legs = np.diff(np.asarray(vertices, dtype=float)[:, :2], axis=0)
    a, b = legs[:-1], legs[1:]
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    valid = (na > 1e-9) & (nb > 1e-9)
    cos_angle = np.where(valid, (a * b).sum(1) / np.where(valid, na * nb, 1.0), 1.0)
    return np.degrees(np.arccos(np.clip(cos_angle, -1.0, 1.0)))


def nofly_closest_approach(starts, ends, zones):
    """
    Return the exact closest approach of straight 3-D legs to vertical cylinders.

    Only the part of each leg within a cylinder's vertical extent ``[z_min, z_max]``
    counts; the horizontal distance from the axis is minimised on it in closed form.

    Parameters
    ----------
    starts, ends : numpy.ndarray
        Leg end points, shape ``(n, 3)`` each (a point is a leg with equal ends).
    zones : numpy.ndarray
        Cylinders as :func:`~agwo_planner.env.model.nofly_arrays` rows, shape ``(k, 5)``:
        x, y, radius, z_min, z_max.

    Returns
    -------
    distance : numpy.ndarray
        Shape ``(n, k)``: the smallest horizontal distance to the axis, inf where the leg
        never is within the vertical extent.
    t : numpy.ndarray
        Shape ``(n, k)``: the leg parameter in [0, 1] of the point of closest approach.

    """
    starts = np.asarray(starts, dtype=float).reshape(-1, 3)
    ends = np.asarray(ends, dtype=float).reshape(-1, 3)
    zones = np.asarray(zones, dtype=float).reshape(-1, 5)
    n, k = len(starts), len(zones)
    distance = np.full((n, k), np.inf)
    param = np.zeros((n, k))
    step = max(1, _CHUNK // max(k, 1))
    for lo in range(0, n if k else 0, step):
        a = starts[lo:lo + step, None, :]
        d = ends[lo:lo + step, None, :] - a
        az, dz = a[..., 2], d[..., 2]
        # Parameter range [t_lo, t_hi] of the leg inside z_min <= z <= z_max.
        with np.errstate(divide='ignore', invalid='ignore'):
            t1 = (zones[:, 3] - az) / dz
            t2 = (zones[:, 4] - az) / dz
        level = dz == 0.0
        within = (az >= zones[:, 3]) & (az <= zones[:, 4])
        t_lo = np.where(level, np.where(within, 0.0, 1.0),
                        np.maximum(0.0, np.fmin(t1, t2)))
        t_hi = np.where(level, np.where(within, 1.0, 0.0),
                        np.minimum(1.0, np.fmax(t1, t2)))
        # Horizontal distance |P + t D| is smallest at t* = -P.D / |D|^2, clamped.
        px, py = a[..., 0] - zones[:, 0], a[..., 1] - zones[:, 1]
        dx, dy = d[..., 0], d[..., 1]
        dd = dx * dx + dy * dy
        moving = dd > 0.0
        t_star = np.where(moving, -(px * dx + py * dy) / np.where(moving, dd, 1.0), 0.0)
        t = np.minimum(np.maximum(t_star, t_lo), np.maximum(t_lo, t_hi))
        dist = np.hypot(px + t * dx, py + t * dy)
        distance[lo:lo + step] = np.where(t_lo <= t_hi, dist, np.inf)
        param[lo:lo + step] = t
    return distance, param


def _nofly_violation(env, starts, ends):
    """Return ``(first violating leg, zone, distance, t)`` or None, and the margin."""
    zones = env.nofly_array()
    lo_xy = np.minimum(starts[:, :2], ends[:, :2])
    hi_xy = np.maximum(starts[:, :2], ends[:, :2])
    lo_z = np.minimum(starts[:, 2], ends[:, 2])
    hi_z = np.maximum(starts[:, 2], ends[:, 2])
    smallest, first = math.inf, None
    for k, zone in enumerate(zones):
        # Only legs whose box reaches within a radius of the axis and into the vertical
        # extent can come closer than the radius; those beyond two radii are not computed.
        reach = 2.0 * zone[2]
        near = np.all((lo_xy <= zone[:2] + reach) & (hi_xy >= zone[:2] - reach), axis=1)
        near &= (hi_z >= zone[3]) & (lo_z <= zone[4])
        legs = np.flatnonzero(near)
        if len(legs) == 0:
            continue
        distance, t = nofly_closest_approach(starts[legs], ends[legs], zone[None])
        margin = distance[:, 0] - zone[2]
        smallest = min(smallest, float(margin.min()))
        hit = np.flatnonzero(margin < 0.0)
        if len(hit) and (first is None or legs[hit[0]] < first[0]):
            i = hit[0]
            first = (int(legs[i]), k, float(distance[i, 0]), float(t[i, 0]))
    return first, smallest


def _describe_zone(env, zone):
    z = env.no_fly[zone]
    extent = '' if (math.isinf(z.z_min) and math.isinf(z.z_max)) else \
        f', z in [{z.z_min:.1f}, {z.z_max:.1f}] m'
    return f'no-fly zone {zone} (centre ({z.x:.1f}, {z.y:.1f}), radius {z.radius:.1f} m{extent})'


class _Peaks:
    """The eq. 2 peaks that matter within a box, as arrays, plus a bound of the rest."""

    def __init__(self, env, lower, upper):
        peaks = [p for p in getattr(env, 'peaks', ()) if p.height > 0.0]
        arr = np.array([[p.x, p.y, p.height, p.sigma_x, p.sigma_y] for p in peaks],
                       dtype=float).reshape(-1, 5)
        # Largest value of each term over the box (at the box point nearest the summit);
        # negative peaks only lower eq. 2 and are left out of the upper bound.
        u = (np.clip(arr[:, 0], lower[0], upper[0]) - arr[:, 0]) / arr[:, 3]
        v = (np.clip(arr[:, 1], lower[1], upper[1]) - arr[:, 1]) / arr[:, 4]
        peak_max = arr[:, 2] * np.exp(-(u * u + v * v))
        keep = peak_max > PEAK_PRUNE_M
        self.rest = float(peak_max[~keep].sum())
        self.arr = arr[keep]
        # 2 h / min(sigma): with g(r) = r exp(-r^2) it bounds |grad| by coeff * g(r).
        self.coeff = 2.0 * self.arr[:, 2] / np.minimum(self.arr[:, 3], self.arr[:, 4])
        # Global bound: sum_i h_i sqrt(2 / e) / min(sigma_i).
        self.lipschitz = float(self.coeff.sum()) * _R_STEEPEST * math.exp(-0.5)

    def _blocks(self, n):
        step = max(1, _CHUNK // max(len(self.arr), 1))
        return range(0, n, step), step

    def value(self, x, y):
        """Return an upper bound of eq. 2 at points (exact for the evaluated peaks)."""
        out = np.full(len(x), self.rest)
        if len(self.arr) == 0:
            return out
        blocks, step = self._blocks(len(x))
        p = self.arr
        for lo in blocks:
            u = (x[lo:lo + step, None] - p[:, 0]) / p[:, 3]
            v = (y[lo:lo + step, None] - p[:, 1]) / p[:, 4]
            out[lo:lo + step] += (p[:, 2] * np.exp(-(u * u + v * v))).sum(axis=1)   # eq. 2
        return out

    def slope(self, a, b):
        """Return a bound of |grad eq. 2| on every segment ``a[i] -> b[i]`` (horizontal)."""
        out = np.zeros(len(a))
        if len(self.arr) == 0:
            return out
        blocks, step = self._blocks(len(a))
        p = self.arr
        for lo in blocks:
            # Segments in the peak's normalised coordinates; r_lo = distance to the summit.
            pu = (a[lo:lo + step, None, 0] - p[:, 0]) / p[:, 3]
            pv = (a[lo:lo + step, None, 1] - p[:, 1]) / p[:, 4]
            du = (b[lo:lo + step, None, 0] - a[lo:lo + step, None, 0]) / p[:, 3]
            dv = (b[lo:lo + step, None, 1] - a[lo:lo + step, None, 1]) / p[:, 4]
            dd = du * du + dv * dv
            t = np.clip(-(pu * du + pv * dv) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
            r = np.maximum(np.hypot(pu + t * du, pv + t * dv), _R_STEEPEST)
            out[lo:lo + step] = (self.coeff * r * np.exp(-r * r)).sum(axis=1)
        return out


def terrain_upper_bound(env, x, y, peaks=None):
    """
    Return an upper bound of the eq. 3 surface at points: max(grid cell maximum, eq. 2).

    Parameters
    ----------
    env : Environment
        The environment (its grid, and its ``peaks`` evaluated analytically).
    x, y : numpy.ndarray
        Coordinates in metres, shape ``(n,)``, inside the map.
    peaks : _Peaks, optional
        Pre-selected peaks (internal); by default those that matter near the points.

    Returns
    -------
    numpy.ndarray
        Heights in metres, shape ``(n,)``.

    """
    x = np.asarray(x, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    if peaks is None:
        peaks = _Peaks(env, (x.min(), y.min()), (x.max(), y.max()))
    return np.maximum(env.terrain.cell_max(x, y), peaks.value(x, y))


def _interval_bound(env, peaks, a, b, z2a, z2b, d_t_min):
    """Return (clearance lower bound, eq. 2 slack) on each straight interval a -> b."""
    grid = env.terrain
    # The interval is at most one cell long, so the cells it touches each hold a corner
    # of its bounding box; the bilinear grid there is below those cells' highest nodes.
    top = np.maximum(np.maximum(grid.cell_max(a[:, 0], a[:, 1]), grid.cell_max(b[:, 0], b[:, 1])),
                     np.maximum(grid.cell_max(a[:, 0], b[:, 1]), grid.cell_max(b[:, 0], a[:, 1])))
    half = 0.5 * np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    low, peak_top = np.minimum(a[:, 2], b[:, 2]), np.maximum(z2a, z2b)
    # The global Lipschitz constant first; the local one only where that is not enough.
    slack = half * peaks.lipschitz
    bound = low - np.maximum(top, peak_top + slack)
    tight = np.flatnonzero(bound < d_t_min)
    if len(tight) and len(peaks.arr):
        slack[tight] = half[tight] * peaks.slope(a[tight], b[tight])
        bound[tight] = low[tight] - np.maximum(top[tight], peak_top[tight] + slack[tight])
    return bound, slack


def _terrain_check(env, dense, d_t_min):
    """
    Return ``(failure, sample_min, bound_min, slack, extra)``.

    ``failure`` is None or ``(kind, point, value, sample index or None)`` with ``kind``
    ``'sample'`` (a sample is below d_t_min), ``'bound'`` (an interval too short to split
    further whose bound stays below) or ``'budget'``; ``sample_min`` is the smallest
    clearance at the samples, ``bound_min`` the proven lower bound on the intervals.
    """
    peaks = _Peaks(env, dense[:, :2].min(axis=0), dense[:, :2].max(axis=0))
    z2 = peaks.value(dense[:, 0], dense[:, 1])
    clearance = dense[:, 2] - np.maximum(env.terrain.cell_max(dense[:, 0], dense[:, 1]), z2)
    sample_min = float(clearance.min())
    if sample_min < d_t_min:
        k = int(np.flatnonzero(clearance < d_t_min)[0])
        return ('sample', dense[k], float(clearance[k]), k), sample_min, sample_min, 0.0, 0
    a, b, z2a, z2b = dense[:-1], dense[1:], z2[:-1], z2[1:]
    best, worst_slack, extra = math.inf, 0.0, 0
    fractions = np.arange(1, REFINE_SPLIT)[None, :, None] / REFINE_SPLIT
    while len(a):
        bound, slack = _interval_bound(env, peaks, a, b, z2a, z2b, d_t_min)
        bad = bound < d_t_min
        if not bad.all():
            k = int(np.argmin(np.where(bad, np.inf, bound)))
            if bound[k] < best:
                best, worst_slack = float(bound[k]), float(slack[k])
        if not bad.any():
            break
        a, b, z2a, z2b = a[bad], b[bad], z2a[bad], z2b[bad]
        bound = bound[bad]
        short = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]) <= MIN_INTERVAL_M
        if short.any() or extra + len(a) * (REFINE_SPLIT - 1) > MAX_REFINED_INTERVALS:
            i = int(np.flatnonzero(short)[0]) if short.any() else 0
            low = a[i] if a[i, 2] <= b[i, 2] else b[i]
            kind = 'bound' if short.any() else 'budget'
            return (kind, low, float(bound[i]), None), sample_min, min(best, float(bound[i])), \
                worst_slack, extra
        # Split every failing interval; its new samples are checked like the first ones.
        new = a[:, None, :] + fractions * (b - a)[:, None, :]
        flat = new.reshape(-1, 3)
        z2n = peaks.value(flat[:, 0], flat[:, 1])
        c = flat[:, 2] - np.maximum(env.terrain.cell_max(flat[:, 0], flat[:, 1]), z2n)
        extra += len(flat)
        sample_min = min(sample_min, float(c.min()))
        if c.min() < d_t_min:
            i = int(np.flatnonzero(c < d_t_min)[0])
            return ('sample', flat[i], float(c[i]), None), sample_min, sample_min, \
                worst_slack, extra
        pts = np.concatenate([a[:, None, :], new, b[:, None, :]], axis=1)
        zz = np.concatenate([z2a[:, None], z2n.reshape(len(a), -1), z2b[:, None]], axis=1)
        a, b = pts[:, :-1].reshape(-1, 3), pts[:, 1:].reshape(-1, 3)
        z2a, z2b = zz[:, :-1].reshape(-1), zz[:, 1:].reshape(-1)
    return None, sample_min, best, worst_slack, extra


def _fail(code, reason, point, **stats):
    where = None if point is None else tuple(float(v) for v in point)
    return VerificationReport(False, code, reason, where, **stats)


def check_endpoint(env, point, d_t_min, role):
    """
    Check that a start or goal point is usable; return a failed report or None.

    Parameters
    ----------
    env : Environment
        The environment.
    point : array_like
        ``(x, y, z)`` in metres.
    d_t_min : float
        Required terrain clearance in metres.
    role : str
        ``'start'`` or ``'goal'`` (used in codes and messages).

    Returns
    -------
    VerificationReport or None
        None when the point is fine.

    """
    p = np.asarray(point, dtype=float).reshape(-1)
    outside, occupied = (Code.endpoint(role, f) for f in ('OUTSIDE_MAP', 'OCCUPIED'))
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        return _fail(INVALID_PATH, f'{role} must be 3 finite numbers (x, y, z), got '
                     f'{np.asarray(point).tolist()}', None)
    xmin, xmax, ymin, ymax = env.extent
    if not env.terrain.contains(p[0], p[1]):
        return _fail(outside, f'{role} ({p[0]:.1f}, {p[1]:.1f}) is outside the '
                     f'map x in [{xmin:.1f}, {xmax:.1f}], y in [{ymin:.1f}, {ymax:.1f}]', p)
    ground = float(terrain_upper_bound(env, p[:1], p[1:2])[0])
    if p[2] < ground + d_t_min:
        where = 'below the terrain' if p[2] < float(env.terrain.height(p[0], p[1])) \
            else 'too close to the terrain'
        return _fail(occupied, f'{role} at z = {p[2]:.1f} m is {where}: the fused '
                     f'terrain (eq. 3) reaches {ground:.1f} m there and {d_t_min:.1f} m of '
                     f'clearance are required', p)
    hit, _ = _nofly_violation(env, p[None], p[None])
    if hit is not None:
        _, zone, dist, _ = hit
        return _fail(occupied, f'{role} is inside {_describe_zone(env, zone)}: '
                     f'{dist:.2f} m from its axis, {env.no_fly[zone].radius - dist:.2f} m '
                     f'inside', p)
    return None


def verify_path(env, points, *, d_t_min, limits=Limits(), spacing=None, turn_vertices=None):
    """
    Check a path densely against map bounds, terrain, no-fly zones and the limits.

    Parameters
    ----------
    env : Environment
        The environment.
    points : array_like
        The path, shape ``(m, 3)``; straight legs are assumed between points.
    d_t_min : float
        Required clearance above the terrain in metres.
    limits : Limits
        Optional climb, turn, altitude-band and ceiling limits.
    spacing : float, optional
        Largest sample spacing; default half the terrain cell, at most one cell (the
        terrain bound refines further where it needs to).
    turn_vertices : array_like, optional
        Vertices at which the turn limit applies (default: ``points`` themselves).

    Returns
    -------
    VerificationReport
        The report; ``ok`` is False with the first failed check otherwise.

    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        return _fail(INVALID_PATH, f'a path needs shape (m >= 2, 3), got {pts.shape}', None)
    if not np.all(np.isfinite(pts)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(pts), axis=1))[0])
        return _fail(INVALID_PATH, f'path point {bad} is not finite', None)
    # Intervals of at most one cell keep the grid bound to the cells at their box corners.
    spacing = min(0.5 * env.terrain.cell_size if spacing is None else float(spacing),
                  env.terrain.cell_size)
    dense = densify(pts, spacing)
    steps = np.diff(dense, axis=0)
    horizontal = np.hypot(steps[:, 0], steps[:, 1])
    length = float(np.sqrt(horizontal ** 2 + steps[:, 2] ** 2).sum())
    with np.errstate(divide='ignore', invalid='ignore'):
        climb = np.degrees(np.arctan2(np.abs(steps[:, 2]), horizontal))
    verts = pts if turn_vertices is None else np.asarray(turn_vertices, dtype=float)
    turns = turn_angles_deg(verts) if len(verts) >= 3 else np.zeros(0)
    stats = {'max_climb_deg': float(climb.max(initial=0.0)),
             'max_turn_deg': float(turns.max(initial=0.0)), 'length_m': length,
             'n_samples': len(dense),
             'spacing_m': float(np.linalg.norm(steps, axis=1).max(initial=0.0))}

    inside = env.terrain.contains(dense[:, 0], dense[:, 1])
    if not inside.all():
        k = int(np.flatnonzero(~inside)[0])
        xmin, xmax, ymin, ymax = env.extent
        return _fail(OUTSIDE_MAP, f'path leaves the map at ({dense[k, 0]:.1f}, '
                     f'{dense[k, 1]:.1f}); the map is x in [{xmin:.1f}, {xmax:.1f}], '
                     f'y in [{ymin:.1f}, {ymax:.1f}]', dense[k], **stats)
    failure, sample_min, bound, slack, extra = _terrain_check(env, dense, d_t_min)
    stats.update(min_clearance_m=sample_min, clearance_bound_m=bound, peak_slack_m=slack,
                 refined_samples=extra, n_samples=len(dense) + extra)
    if failure is not None:
        kind, point, value, k = failure
        at = f'({point[0]:.1f}, {point[1]:.1f}, {point[2]:.1f})'
        if kind == 'sample':
            sample = f' (sample {k} of {len(dense)})' if k is not None else \
                ' (between samples)'
            reason = (f'terrain clearance {value:.2f} m < d_t_min {d_t_min:.2f} m at {at}'
                      f'{sample}; minimum {sample_min:.2f} m')
        else:
            how = (f'on intervals of {MIN_INTERVAL_M} m' if kind == 'bound'
                   else f'after {extra} refinement samples')
            reason = (f'terrain clearance cannot be proven >= d_t_min {d_t_min:.1f} m near '
                      f'{at}: its lower bound above eq. 3 there is {value:.2f} m {how}')
        return _fail(TERRAIN_CLEARANCE, reason, point, **stats)
    hit, margin = _nofly_violation(env, pts[:-1], pts[1:])
    stats['nofly_margin_m'] = margin
    if hit is not None:
        leg, zone, dist, t = hit
        point = pts[leg] + t * (pts[leg + 1] - pts[leg])
        return _fail(NO_FLY_ZONE, f'path enters {_describe_zone(env, zone)} on leg {leg}: '
                     f'closest approach {dist:.2f} m from the axis at ({point[0]:.1f}, '
                     f'{point[1]:.1f}, {point[2]:.1f}), {env.no_fly[zone].radius - dist:.2f} m '
                     f'inside', point, **stats)
    if limits.max_agl_m is not None:
        agl = dense[:, 2] - env.terrain.height(dense[:, 0], dense[:, 1])
        if agl.max() > limits.max_agl_m:
            k = int(np.argmax(agl))
            return _fail(ALTITUDE_BAND, f'{agl[k]:.1f} m above the terrain exceeds max_agl_m '
                         f'{limits.max_agl_m:.1f} m at ({dense[k, 0]:.1f}, {dense[k, 1]:.1f})',
                         dense[k], **stats)
    if limits.ceiling_m is not None and dense[:, 2].max() > limits.ceiling_m:
        k = int(np.argmax(dense[:, 2]))
        return _fail(CEILING, f'altitude {dense[k, 2]:.1f} m exceeds the ceiling '
                     f'{limits.ceiling_m:.1f} m', dense[k], **stats)
    if limits.max_climb_deg is not None and stats['max_climb_deg'] > limits.max_climb_deg:
        k = int(np.argmax(climb))
        return _fail(CLIMB_ANGLE, f'climb angle {climb[k]:.1f} deg exceeds max_climb_deg '
                     f'{limits.max_climb_deg:.1f} at ({dense[k, 0]:.1f}, {dense[k, 1]:.1f})',
                     dense[k], **stats)
    if limits.max_turn_deg is not None and stats['max_turn_deg'] > limits.max_turn_deg:
        k = int(np.argmax(turns)) + 1
        return _fail(TURN_ANGLE, f'turn of {turns[k - 1]:.1f} deg exceeds max_turn_deg '
                     f'{limits.max_turn_deg:.1f} at vertex {k}', verts[k], **stats)
    return VerificationReport(True, OK, 'path verified', None, **stats)


def verify_polyline(env, points, *, d_t_min=10.0, limits=Limits(), spacing=None):
    """
    Check a polyline flown as straight legs (a mission) with :func:`verify_path`.

    Parameters
    ----------
    env : Environment
        The environment.
    points : array_like
        Vertices of shape ``(m, 3)``.
    d_t_min : float
        Required terrain clearance in metres.
    limits : Limits
        Optional limits; the turn limit applies at the vertices.
    spacing : float, optional
        Largest sample spacing; default half the terrain cell.

    Returns
    -------
    VerificationReport
        The report.

    """
    return verify_path(env, points, d_t_min=d_t_min, limits=limits, spacing=spacing)
