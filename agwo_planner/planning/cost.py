# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Path cost of eqs. 4-9, vectorized over the population, with a fused numba kernel.

For a path sampled at points ``p_0 .. p_S`` (the spline through start,
waypoints and goal):

* fuel (eq. 5): ``J_f = c1 * L`` with ``L`` the 3-D length in km and ``c1`` per km;
* threat (eqs. 7-9): ``J_t = sum_k J_Tk`` where ``J_Tk`` is the length-weighted
  mean crash probability of eq. 7 under mountain ``k`` along the path (eq. 8
  averages 5 points per segment; we average over all samples, trapezoidally);
* total (eq. 4): ``J = w_f J_f + w_t J_t + penalty``.

The penalty steers the search away from infeasible paths: a path whose samples
come closer to the fused terrain than the search clearance, leave the map,
enter a no-fly zone, or break an optional altitude-band, climb or turn limit
costs ``P0 * (1 + v)``, where ``v`` measures the violation (mean depth in
100 m units plus the share of violating samples and limit excess).  ``P0`` is
ten times the cost of the straight line with every threat at probability 1, so
any infeasible path costs more than any feasible one of reasonable length.
"""

from dataclasses import dataclass
import math

from agwo_planner.env.model import Grid
from agwo_planner.planning.encoding import spline_basis
import numba
import numpy as np
from scipy import ndimage

_DILATED_CACHE = {}


def dilated_terrain(grid, radius):
    """
    Return the grid whose nodes hold the highest terrain within ``radius`` metres (or more).

    Parameters
    ----------
    grid : Grid
        Terrain.
    radius : float
        Half-width of the square window in metres; below one cell the grid is returned.

    Returns
    -------
    Grid
        The dilated terrain (cached per grid and radius).

    """
    ri, rj = int(radius // grid.dx), int(radius // grid.dy)
    if ri == 0 and rj == 0:
        return grid
    key = (id(grid.heights), ri, rj)
    hit = _DILATED_CACHE.get(key)
    if hit is not None and hit[0] is grid.heights:
        return hit[1]
    # a square window (a superset of the disc) keeps the filter separable and fast
    heights = ndimage.maximum_filter(grid.heights, size=(2 * rj + 1, 2 * ri + 1),
                                     mode='nearest')
    dilated = Grid(heights, grid.x0, grid.y0, grid.dx, grid.dy)
    if len(_DILATED_CACHE) > 16:
        _DILATED_CACHE.clear()
    _DILATED_CACHE[key] = (grid.heights, dilated)
    return dilated


def guard_radius(start, goal, n_samples):
    """
    Return the horizontal radius within which the search measures the highest terrain.

    Between two samples the path stays within half a sample spacing of one of them; the
    spacing is taken as 1.5 times the straight start-goal distance over the sample count.

    Parameters
    ----------
    start, goal : array_like
        End points ``(x, y, z)``.
    n_samples : int
        Samples per path during the search.

    Returns
    -------
    float
        The radius in metres.

    """
    straight = float(np.linalg.norm(np.asarray(goal, dtype=float)[:2]
                                    - np.asarray(start, dtype=float)[:2]))
    return 0.5 * 1.5 * straight / max(int(n_samples) - 1, 1)


# Index of the entries of the per-path breakdown returned by PathCost.breakdown().
TOTAL, FUEL, THREAT, PENALTY, LENGTH = range(5)

_P_REQ_CLEAR, _P_DTMIN, _P_DTMAX, _P_FUEL, _P_THREAT, _P_PEN0, _P_TAN_CLIMB, \
    _P_COS_TURN, _P_MAX_AGL, _P_CEILING = range(10)


@numba.njit(cache=True, nogil=True, fastmath=True)
def _cost_kernel(points, knots, heights, gx0, gy0, gdx, gdy, box, cones, nofly, params, out):
    """Evaluate the cost of every sampled path in one pass over its samples."""
    n_pop, n_samples = points.shape[0], points.shape[1]
    n_knots = knots.shape[1]
    ny, nx = heights.shape
    xmax = gx0 + (nx - 1) * gdx
    ymax = gy0 + (ny - 1) * gdy
    req = params[_P_REQ_CLEAR]
    band = params[_P_DTMAX] - params[_P_DTMIN]
    tan_climb = params[_P_TAN_CLIMB]
    cos_turn = params[_P_COS_TURN]
    max_agl = params[_P_MAX_AGL]
    ceiling = params[_P_CEILING]
    n_cones = cones.shape[0]
    n_zones = nofly.shape[0]
    for w in range(n_pop):
        length = 0.0
        threat_int = 0.0
        depth_sum = 0.0
        n_bad = 0
        excess = 0.0
        px = py = pz = 0.0
        p_prev = 0.0
        for s in range(n_samples):
            x = points[w, s, 0]
            y = points[w, s, 1]
            z = points[w, s, 2]
            # leaving the map (shrunk by the guard radius away from the end points, which
            # may sit on its edge) is a violation; terrain is bilinear, clamped
            dsx = x - box[8]
            dsy = y - box[9]
            dgx = x - box[10]
            dgy = y - box[11]
            edge = 0 if min(dsx * dsx + dsy * dsy, dgx * dgx + dgy * dgy) < box[12] else 4
            outside = max(box[edge] - x, 0.0) + max(x - box[edge + 1], 0.0)
            outside += max(box[edge + 2] - y, 0.0) + max(y - box[edge + 3], 0.0)
            xc = min(max(x, gx0), xmax)
            yc = min(max(y, gy0), ymax)
            fx = (xc - gx0) / gdx
            fy = (yc - gy0) / gdy
            i = min(int(fx), nx - 2)
            j = min(int(fy), ny - 2)
            tx = fx - i
            ty = fy - j
            h = ((heights[j, i] * (1.0 - tx) + heights[j, i + 1] * tx) * (1.0 - ty)
                 + (heights[j + 1, i] * (1.0 - tx) + heights[j + 1, i + 1] * tx) * ty)
            clearance = z - h
            bad = False
            if clearance < req or outside > 0.0:
                depth_sum += max(req - clearance, 0.0) + outside
                bad = True
            if clearance > max_agl:
                excess += (clearance - max_agl) / 100.0
                bad = True
            if z > ceiling:
                excess += (z - ceiling) / 100.0
                bad = True
            for c in range(n_zones):
                dzx = x - nofly[c, 0]
                dzy = y - nofly[c, 1]
                d2 = dzx * dzx + dzy * dzy
                if d2 < nofly[c, 2] * nofly[c, 2] and nofly[c, 3] <= z <= nofly[c, 4]:
                    depth_sum += nofly[c, 2] - math.sqrt(d2)
                    bad = True
            if bad:
                n_bad += 1
            # eqs. 6-7: crash probability summed over the mountains (eq. 9)
            p_sum = 0.0
            for c in range(n_cones):
                depth = cones[c, 2] - z
                if depth >= 0.0:
                    dcx = x - cones[c, 0]
                    dcy = y - cones[c, 1]
                    reach = params[_P_DTMAX] + depth * cones[c, 3]
                    d2 = dcx * dcx + dcy * dcy
                    if d2 >= reach * reach:
                        continue                                  # beyond R_T + d_Tmax
                    p = (reach - math.sqrt(d2)) / band
                    if p > 1.0:
                        p = 1.0
                    if p > 0.0:
                        p_sum += p
            if s > 0:
                dx = x - px
                dy = y - py
                dz = z - pz
                horizontal = math.sqrt(dx * dx + dy * dy)
                seg = math.sqrt(horizontal * horizontal + dz * dz)
                length += seg
                threat_int += 0.5 * (p_prev + p_sum) * seg
                if abs(dz) > tan_climb * horizontal:
                    excess += (abs(dz) - tan_climb * horizontal) / 100.0
            px = x
            py = y
            pz = z
            p_prev = p_sum
        # optional turn limit at the interior knots (horizontal heading change)
        if cos_turn > -1.0 and n_knots > 2:
            for k in range(1, n_knots - 1):
                ax = knots[w, k, 0] - knots[w, k - 1, 0]
                ay = knots[w, k, 1] - knots[w, k - 1, 1]
                bx = knots[w, k + 1, 0] - knots[w, k, 0]
                by = knots[w, k + 1, 1] - knots[w, k, 1]
                na = math.sqrt(ax * ax + ay * ay)
                nb = math.sqrt(bx * bx + by * by)
                if na > 0.0 and nb > 0.0:
                    cos_angle = (ax * bx + ay * by) / (na * nb)
                    if cos_angle < cos_turn:
                        excess += cos_turn - cos_angle
        fuel = params[_P_FUEL] * length
        threat = params[_P_THREAT] * (threat_int / length if length > 0.0 else 0.0)
        penalty = 0.0
        if n_bad > 0 or excess > 0.0:
            penalty = params[_P_PEN0] * (1.0 + depth_sum / (100.0 * n_samples)
                                         + n_bad / n_samples + excess)
        out[w, 0] = fuel + threat + penalty
        out[w, 1] = fuel
        out[w, 2] = threat
        out[w, 3] = penalty
        out[w, 4] = length


@dataclass(frozen=True)
class CostWeights:
    """
    Weights of eq. 4 and the constant of eq. 5.

    Attributes
    ----------
    fuel : float
        delta_f, weight of the fuel cost (paper: 1).
    threat : float
        delta_t, weight of the threat cost (paper: 10).
    fuel_per_km : float
        c1 of eq. 5, fuel per km of track (paper: 1).

    """

    fuel: float = 1.0
    threat: float = 10.0
    fuel_per_km: float = 1.0


@dataclass(frozen=True)
class Limits:
    """
    Optional hard limits; None disables a limit.

    Attributes
    ----------
    max_climb_deg : float, optional
        Steepest climb or dive angle along the path.
    max_turn_deg : float, optional
        Largest horizontal heading change at a waypoint.
    max_agl_m : float, optional
        Upper edge of the altitude band above the fused terrain.
    ceiling_m : float, optional
        Highest absolute altitude.

    """

    max_climb_deg: float = None
    max_turn_deg: float = None
    max_agl_m: float = None
    ceiling_m: float = None


class PathCost:
    """
    Vectorized cost of decision vectors: ``cost(X (n_pop, n_dim)) -> (n_pop,)``.

    Parameters
    ----------
    env : Environment
        The fused terrain, cones and no-fly zones.
    encoding : PathEncoding
        Decision vector -> knots.
    weights : CostWeights
        Weights of eq. 4.
    d_t_min, d_t_max : float
        Distances of eq. 7 in metres; ``d_t_min`` is also the required terrain clearance.
    n_samples : int
        Samples along each path during the search.
    search_margin_m : float
        Extra clearance required during the search, to absorb the coarse sampling.
    limits : Limits
        Optional hard limits.
    min_guard_m : float
        Least guard radius (see :func:`guard_radius`); one terrain cell makes the search
        measure against the highest node around each sample, as strict as the dense
        verification even where the samples are further apart than sharp walls are thick.

    """

    def __init__(self, env, encoding, weights, d_t_min, d_t_max, *, n_samples=64,
                 search_margin_m=30.0, limits=Limits(), min_guard_m=0.0):
        self.env = env
        self.encoding = encoding
        self.weights = weights
        self.n_samples = int(n_samples)
        self.basis = spline_basis(encoding.n_knots, self.n_samples)
        # decision vector -> knots -> samples is affine: samples = X @ G + g
        M, c = encoding.affine()
        K, S = encoding.n_knots, self.n_samples
        to_samples = np.zeros((3 * K, 3 * S))
        for d in range(3):
            to_samples[d::3, d::3] = self.basis.T
        self._knot_map = (M, c)
        self._sample_map = (np.ascontiguousarray(M @ to_samples), c @ to_samples)
        grid = env.terrain
        # Between two samples the path stays within half a sample spacing of one of them,
        # so the search measures clearance against the terrain maximum within that radius
        # and keeps samples that far inside the map: what the search accepts, the dense
        # verification nearly always accepts too.
        self.guard_radius = max(guard_radius(encoding.start, encoding.goal, self.n_samples),
                                float(min_guard_m))
        search = dilated_terrain(grid, self.guard_radius)
        self._grid = (search.heights, search.x0, search.y0, search.dx, search.dy)
        xmin, xmax, ymin, ymax = grid.extent
        r = min(self.guard_radius, 0.25 * (xmax - xmin), 0.25 * (ymax - ymin))
        self._box = np.array([xmin, xmax, ymin, ymax, xmin + r, xmax - r, ymin + r, ymax - r,
                              encoding.start[0], encoding.start[1], encoding.goal[0],
                              encoding.goal[1], (2.0 * r) ** 2])
        self._cones = np.ascontiguousarray(env.cone_array())
        self._nofly = _search_nofly(env.nofly_array(), self.guard_radius, search_margin_m,
                                    encoding.start, encoding.goal)
        straight = float(np.linalg.norm(encoding.goal - encoding.start)) / 1000.0
        pen0 = 10.0 * (weights.fuel * weights.fuel_per_km * straight
                       + weights.threat * max(1, len(env.cones)))
        self.penalty_base = pen0
        self.params = np.array([
            d_t_min + search_margin_m, d_t_min, d_t_max,
            weights.fuel * weights.fuel_per_km / 1000.0, weights.threat, pen0,
            math.tan(math.radians(limits.max_climb_deg)) if limits.max_climb_deg else math.inf,
            math.cos(math.radians(limits.max_turn_deg)) if limits.max_turn_deg else -2.0,
            limits.max_agl_m if limits.max_agl_m else math.inf,
            _search_ceiling(limits.ceiling_m, search_margin_m, encoding.start, encoding.goal),
        ], dtype=np.float64)

    def breakdown(self, X):
        """
        Return the cost breakdown of every decision vector.

        Parameters
        ----------
        X : numpy.ndarray
            Decision vectors, shape ``(n_pop, n_dim)``.

        Returns
        -------
        numpy.ndarray
            Shape ``(n_pop, 5)``: total, fuel, threat, penalty, length in metres.

        """
        X = np.atleast_2d(X)
        n_pop = X.shape[0]
        G, g = self._sample_map
        points = (X @ G + g).reshape(n_pop, self.n_samples, 3)
        if self.params[_P_COS_TURN] > -1.0:
            M, c = self._knot_map
            knots = (X @ M + c).reshape(n_pop, -1, 3)
        else:
            knots = np.zeros((n_pop, 0, 3))
        out = np.empty((n_pop, 5))
        heights, gx0, gy0, gdx, gdy = self._grid
        _cost_kernel(points, knots, heights, gx0, gy0, gdx, gdy, self._box, self._cones,
                     self._nofly, self.params, out)
        return out

    def __call__(self, X):
        """Return the total cost of every decision vector, shape ``(n_pop,)``."""
        return self.breakdown(X)[:, TOTAL]


def _search_nofly(zones, guard_radius, margin, start, goal):
    """
    Return the no-fly cylinders the search avoids: grown so that sampled paths pass the check.

    A chord between two samples outside radius ``hypot(r, guard_radius)`` stays outside
    radius ``r``; ``margin`` is added to the radius and to the vertical extent, like the
    terrain clearance.  A grown zone never swallows the start or the goal.
    """
    zones = np.array(zones, dtype=np.float64).reshape(-1, 5)
    if len(zones):
        grown = np.hypot(zones[:, 2], guard_radius) + margin
        ends = np.minimum(np.hypot(zones[:, 0] - start[0], zones[:, 1] - start[1]),
                          np.hypot(zones[:, 0] - goal[0], zones[:, 1] - goal[1]))
        zones[:, 2] = np.maximum(zones[:, 2], np.minimum(grown, ends))
        zones[:, 3] -= margin
        zones[:, 4] += margin
    return np.ascontiguousarray(zones)


def _search_ceiling(ceiling_m, margin, start, goal):
    """Return the ceiling the search keeps below (``margin`` lower, never below an end)."""
    if not ceiling_m:
        return math.inf
    return max(ceiling_m - margin, float(start[2]), float(goal[2]))


def cost_reference(cost, X):
    """
    Return the breakdown of :class:`PathCost` computed with plain numpy (for testing).

    Parameters
    ----------
    cost : PathCost
        The cost whose configuration to use.
    X : numpy.ndarray
        Decision vectors, shape ``(n_pop, n_dim)``.

    Returns
    -------
    numpy.ndarray
        Shape ``(n_pop, 5)`` as :meth:`PathCost.breakdown`.

    """
    prm = cost.params
    env = cost.env
    knots = cost.encoding.decode(X)
    P = np.einsum('sk,pkd->psd', cost.basis, knots)                     # (p, S, 3)
    x, y, z = P[..., 0], P[..., 1], P[..., 2]
    box = cost._box
    near_end = np.minimum((x - box[8]) ** 2 + (y - box[9]) ** 2,
                          (x - box[10]) ** 2 + (y - box[11]) ** 2) < box[12]
    bxmin, bxmax, bymin, bymax = (np.where(near_end, box[k], box[k + 4]) for k in range(4))
    outside = (np.maximum(bxmin - x, 0) + np.maximum(x - bxmax, 0)
               + np.maximum(bymin - y, 0) + np.maximum(y - bymax, 0))
    xmin, xmax, ymin, ymax = env.extent
    heights, gx0, gy0, gdx, gdy = cost._grid
    search = Grid(heights, gx0, gy0, gdx, gdy)
    h = search.height(np.clip(x, xmin, xmax), np.clip(y, ymin, ymax))
    clearance = z - h
    low = (clearance < prm[_P_REQ_CLEAR]) | (outside > 0)
    depth = np.where(low, np.maximum(prm[_P_REQ_CLEAR] - clearance, 0) + outside, 0.0)
    bad = low | (clearance > prm[_P_MAX_AGL]) | (z > prm[_P_CEILING])
    excess = (np.maximum(clearance - prm[_P_MAX_AGL], 0).sum(1)
              + np.maximum(z - prm[_P_CEILING], 0).sum(1)) / 100.0
    zones = cost._nofly
    if len(zones):
        d = np.hypot(x[..., None] - zones[:, 0], y[..., None] - zones[:, 1])
        inside = (d < zones[:, 2]) & (z[..., None] >= zones[:, 3]) & (z[..., None] <= zones[:, 4])
        depth = depth + np.where(inside, zones[:, 2] - d, 0.0).sum(-1)
        bad = bad | inside.any(-1)
    cones = cost._cones
    if len(cones):
        from agwo_planner.env.model import crash_probability
        d = np.hypot(x[..., None] - cones[:, 0], y[..., None] - cones[:, 1])
        p_sum = crash_probability(d, z[..., None], cones, prm[_P_DTMIN], prm[_P_DTMAX]).sum(-1)
    else:
        p_sum = np.zeros_like(x)
    dP = np.diff(P, axis=1)
    horizontal = np.hypot(dP[..., 0], dP[..., 1])
    seg = np.sqrt(horizontal ** 2 + dP[..., 2] ** 2)
    length = seg.sum(1)
    threat_int = (0.5 * (p_sum[:, 1:] + p_sum[:, :-1]) * seg).sum(1)
    excess = excess + np.maximum(np.abs(dP[..., 2]) - prm[_P_TAN_CLIMB] * horizontal,
                                 0).sum(1) / 100.0
    if prm[_P_COS_TURN] > -1.0:
        legs = np.diff(knots[..., :2], axis=1)
        a, b = legs[:, :-1], legs[:, 1:]
        na, nb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
        valid = (na > 0) & (nb > 0)
        cos_angle = np.where(valid, (a * b).sum(-1) / np.where(valid, na * nb, 1.0), 1.0)
        excess = excess + np.maximum(prm[_P_COS_TURN] - cos_angle, 0).sum(1)
    n = P.shape[1]
    fuel = prm[_P_FUEL] * length
    threat = prm[_P_THREAT] * np.where(length > 0, threat_int / np.where(length > 0, length, 1),
                                       0.0)
    infeasible = (bad.sum(1) > 0) | (excess > 0)
    violation = 1 + depth.sum(1) / (100.0 * n) + bad.sum(1) / n + excess
    penalty = np.where(infeasible, prm[_P_PEN0] * violation, 0.0)
    return np.stack([fuel + threat + penalty, fuel, threat, penalty, length], axis=1)
