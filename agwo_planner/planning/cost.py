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

from collections import OrderedDict
from dataclasses import dataclass
import math
import threading
import weakref

from agwo_planner.env.model import Grid
from agwo_planner.planning.encoding import spline_basis
import numba
import numpy as np
from scipy import ndimage

#: Most bytes of dilated grids kept by :func:`dilated_terrain` (the source grids are not kept).
DILATED_CACHE_MAX_BYTES = 512 << 20
#: Most dilated grids kept by :func:`dilated_terrain`.
DILATED_CACHE_MAX_ENTRIES = 8

# (id(heights), ri, rj) -> (weakref to heights, dilated Grid), least recently used first.
# Entries whose source heights were freed go at the next call, and the oldest go when it holds
# more than DILATED_CACHE_MAX_BYTES or DILATED_CACHE_MAX_ENTRIES: it never grows with the
# number of goals or maps.
_DILATED_CACHE = OrderedDict()
_DILATED_LOCK = threading.Lock()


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
        The dilated terrain (cached per grid and radius, bounded by
        :data:`DILATED_CACHE_MAX_BYTES` and :data:`DILATED_CACHE_MAX_ENTRIES`).

    """
    ri, rj = int(radius // grid.dx), int(radius // grid.dy)
    if ri == 0 and rj == 0:
        return grid
    key = (id(grid.heights), ri, rj)
    with _DILATED_LOCK:
        hit = _DILATED_CACHE.get(key)
        if hit is not None and hit[0]() is grid.heights:
            _DILATED_CACHE.move_to_end(key)
            return hit[1]
    # a square window (a superset of the disc) keeps the filter separable and fast
    heights = ndimage.maximum_filter(grid.heights, size=(2 * rj + 1, 2 * ri + 1),
                                     mode='nearest')
    dilated = Grid(heights, grid.x0, grid.y0, grid.dx, grid.dy)
    if heights.nbytes > DILATED_CACHE_MAX_BYTES:
        return dilated
    try:
        ref = weakref.ref(grid.heights)
    except TypeError:                       # heights that cannot be weakly referenced
        return dilated
    with _DILATED_LOCK:
        for old_key in [k for k, entry in _DILATED_CACHE.items() if entry[0]() is None]:
            del _DILATED_CACHE[old_key]
        _DILATED_CACHE[key] = (ref, dilated)
        _DILATED_CACHE.move_to_end(key)
        total = sum(entry[1].heights.nbytes for entry in _DILATED_CACHE.values())
        while (len(_DILATED_CACHE) > DILATED_CACHE_MAX_ENTRIES
               or total > DILATED_CACHE_MAX_BYTES):
            _, (_, old) = _DILATED_CACHE.popitem(last=False)
            total -= old.heights.nbytes
    return dilated


def dilated_cache_bytes():
    """Return the bytes held by the dilated-terrain cache (for tests and diagnostics)."""
    with _DILATED_LOCK:
        return sum(entry[1].heights.nbytes for entry in _DILATED_CACHE.values())


def guard_radius(start, goal, n_samples, length_m=None):
    """
    Return the horizontal radius within which the search measures the highest terrain.

    Between two samples the path stays within half a sample spacing of one of them; the
    spacing is taken as 1.5 times the path length over the sample count, the path length
    being the straight start-goal distance, or ``length_m`` when that is longer.

    Parameters
    ----------
    start, goal : array_like
        End points ``(x, y, z)``.
    n_samples : int
        Samples per path during the search.
    length_m : float, optional
        Expected length of the path (e.g. the route stage's corridor) in metres.

    Returns
    -------
    float
        The radius in metres.

    """
    straight = float(np.linalg.norm(np.asarray(goal, dtype=float)[:2]
                                    - np.asarray(start, dtype=float)[:2]))
    if length_m is not None:
        straight = max(straight, float(length_m))
    return 0.5 * 1.5 * straight / max(int(n_samples) - 1, 1)


#: Fewest whole cells of guard radius a search with ``cover`` keeps (else none, see below).
MIN_GUARD_CELLS = 2


def covered_radius(grid, radius):
    """
    Return the guard radius, in whole cells, that a search with ``cover`` dilates by.

    ``radius`` rounded down to whole cells (the window of :func:`dilated_terrain`), or 0
    below :data:`MIN_GUARD_CELLS` cells.  At 0, :class:`PathCost` measures each sample
    against the highest corner of its own cell (the surface the dense verification
    checks) and every chord between samples in pieces of half a cell, with the cells each
    piece crosses: samples that close to each other cost few such pieces, and a guard of
    one cell would close the corridors one cell wide that the verification accepts
    (random blocks on occupancy maps).

    Parameters
    ----------
    grid : Grid
        Terrain.
    radius : float
        Guard radius in metres (:func:`guard_radius`).

    Returns
    -------
    float
        The radius in metres.

    """
    cells = min(radius // grid.dx, radius // grid.dy)
    if cells < MIN_GUARD_CELLS:
        return 0.0
    return float(min(cells * grid.dx, cells * grid.dy))


def route_buffer(grid, start, goal, n_samples):
    """
    Return the distance the route stage keeps from obstacles for a route-seeded search.

    The guard radius of the straight line (:func:`guard_radius`, as before cover), or one
    cell where the search guards no radius (:func:`covered_radius` 0): there the corridors
    one cell wide that the search may use stay open to the route stage too, and it finds
    corridors a cell clear of obstacles where they exist.

    Parameters
    ----------
    grid : Grid
        Terrain.
    start, goal : array_like
        End points ``(x, y, z)``.
    n_samples : int
        Search samples of the straight line (``search_samples``).

    Returns
    -------
    float
        ``buffer_m`` for :func:`agwo_planner.planning.route.find_routes`, in metres.

    """
    radius = max(guard_radius(start, goal, n_samples), grid.cell_size)
    return radius if covered_radius(grid, radius) > 0.0 else float(grid.cell_size)


#: A route longer than this times the straight distance gets more search samples.
ROUTE_STRETCH = 1.25
#: Most search samples of a long route, as a multiple of the configured number.
MAX_SAMPLE_FACTOR = 4


def route_samples(grid, start, goal, n_samples, length_m):
    """
    Return the search samples of a path about ``length_m`` long, and the length to guard.

    A path no longer than :data:`ROUTE_STRETCH` times the straight start-goal distance
    keeps ``n_samples`` and the straight distance's guard (the paper scenario's route is
    1.05 times its straight line), and so does any path where the straight distance's
    guard is under :data:`MIN_GUARD_CELLS` cells of ``grid`` (the search then checks every
    chord in half cells, see :func:`covered_radius`).  A longer one gets samples in
    proportion to its length, so that they are as far apart as on the straight line (at
    most :data:`MAX_SAMPLE_FACTOR` times ``n_samples``), and its guard from its length.

    Parameters
    ----------
    grid : Grid
        Terrain.
    start, goal : array_like
        End points ``(x, y, z)``.
    n_samples : int
        Samples of a straight path (the planner's ``search_samples``).
    length_m : float
        Expected path length in metres (the route's).

    Returns
    -------
    tuple
        ``(samples, length)``: the sample count and the ``length_m`` to pass to
        :func:`guard_radius` (None for a path that keeps the straight distance's guard).

    """
    n_samples = int(n_samples)
    straight = float(np.linalg.norm(np.asarray(goal, dtype=float)[:2]
                                    - np.asarray(start, dtype=float)[:2]))
    guard = max(guard_radius(start, goal, n_samples), grid.cell_size)
    if not length_m > ROUTE_STRETCH * straight or covered_radius(grid, guard) == 0.0:
        return n_samples, None
    wanted = int(math.ceil((n_samples - 1) * float(length_m) / straight)) + 1
    return min(MAX_SAMPLE_FACTOR * n_samples, wanted), float(length_m)


# Index of the entries of the per-path breakdown returned by PathCost.breakdown().
TOTAL, FUEL, THREAT, PENALTY, LENGTH = range(5)

_P_REQ_CLEAR, _P_DTMIN, _P_DTMAX, _P_FUEL, _P_THREAT, _P_PEN0, _P_TAN_CLIMB, \
    _P_COS_TURN, _P_MAX_AGL, _P_MAX_STEP, _P_CELL_MAX, _P_CEILING = range(12)


@numba.njit(cache=True, nogil=True, fastmath=True)
def _outside(x, y, box):
    """Return how far a point lies outside the search box (see PathCost._box)."""
    dsx = x - box[8]
    dsy = y - box[9]
    dgx = x - box[10]
    dgy = y - box[11]
    edge = 0 if min(dsx * dsx + dsy * dsy, dgx * dgx + dgy * dgy) < box[12] else 4
    outside = max(box[edge] - x, 0.0) + max(x - box[edge + 1], 0.0)
    outside += max(box[edge + 2] - y, 0.0) + max(y - box[edge + 3], 0.0)
    return outside


@numba.njit(cache=True, nogil=True, fastmath=True, inline='always')
def _terrain_at(x, y, heights, gx0, gy0, gdx, gdy, cell_max):
    """Return the search terrain at a point: bilinear, or its cell's highest corner."""
    ny, nx = heights.shape
    xc = min(max(x, gx0), gx0 + (nx - 1) * gdx)
    yc = min(max(y, gy0), gy0 + (ny - 1) * gdy)
    fx = (xc - gx0) / gdx
    fy = (yc - gy0) / gdy
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    if cell_max:
        return max(max(heights[j, i], heights[j, i + 1]),
                   max(heights[j + 1, i], heights[j + 1, i + 1]))
    tx = fx - i
    ty = fy - j
    return ((heights[j, i] * (1.0 - tx) + heights[j, i + 1] * tx) * (1.0 - ty)
            + (heights[j + 1, i] * (1.0 - tx) + heights[j + 1, i + 1] * tx) * ty)


@numba.njit(cache=True, nogil=True, fastmath=True, inline='always')
def _chord_violation(x, y, z, heights, gx0, gy0, gdx, gdy, box, nofly, req, cell_max):
    """Return the violation depth of a point between two samples (0.0: clear)."""
    h = _terrain_at(x, y, heights, gx0, gy0, gdx, gdy, cell_max)
    depth = max(req - (z - h), 0.0) + _outside(x, y, box)
    for c in range(nofly.shape[0]):
        dzx = x - nofly[c, 0]
        dzy = y - nofly[c, 1]
        d2 = dzx * dzx + dzy * dzy
        if d2 < nofly[c, 2] * nofly[c, 2] and nofly[c, 3] <= z <= nofly[c, 4]:
            depth += nofly[c, 2] - math.sqrt(d2)
    return depth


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
    max_step = params[_P_MAX_STEP]
    cross = params[_P_CELL_MAX] > 0.0
    n_cones = cones.shape[0]
    n_zones = nofly.shape[0]
    for w in range(n_pop):
        length = 0.0
        threat_int = 0.0
        depth_sum = 0.0
        n_bad = 0
        chord_sum = 0.0                     # violations between samples (cover only)
        n_chord = 0
        excess = 0.0
        px = py = pz = 0.0
        p_prev = 0.0
        for s in range(n_samples):
            x = points[w, s, 0]
            y = points[w, s, 1]
            z = points[w, s, 2]
            # leaving the map (shrunk by the guard radius away from the end points, which
            # may sit on its edge) is a violation; terrain is bilinear, clamped
            outside = _outside(x, y, box)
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
                if horizontal > max_step or cross:
                    # samples further apart than the guard covers: check the chord too, in
                    # pieces; without a guard radius also the cells each piece crosses
                    # (the other two corners of its bounding box, as the verification)
                    n_sub = max(1, int(math.ceil(horizontal / max_step)))
                    for k in range(n_sub):
                        t = (k + 1) / n_sub
                        vx = px + t * dx
                        vy = py + t * dy
                        vz = pz + t * dz
                        depth = 0.0
                        if k < n_sub - 1:
                            depth = _chord_violation(vx, vy, vz, heights, gx0, gy0, gdx, gdy,
                                                     box, nofly, req, cross)
                        if cross:
                            # the highest corner of the cells the piece crosses (its end
                            # points' cells, and at the sample its own cell)
                            ux = px + k / n_sub * dx
                            uy = py + k / n_sub * dy
                            low = min(pz + k / n_sub * dz, vz)
                            h = max(_terrain_at(ux, vy, heights, gx0, gy0, gdx, gdy, True),
                                    _terrain_at(vx, uy, heights, gx0, gy0, gdx, gdy, True))
                            if k == 0 and s > 1:
                                h = max(h, _terrain_at(ux, uy, heights, gx0, gy0, gdx, gdy,
                                                       True))
                            depth += 2.0 * max(req - (low - h), 0.0)
                        if depth > 0.0:
                            chord_sum += depth
                            n_chord += 1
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
        if n_chord > 0:
            penalty = params[_P_PEN0] * (1.0 + (depth_sum + chord_sum) / (100.0 * n_samples)
                                         + (n_bad + n_chord) / n_samples + excess)
        elif n_bad > 0 or excess > 0.0:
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
    max_guard_m : float, optional
        Largest guard radius (applied after ``min_guard_m``); with ``cover``, 0 measures
        each sample against its own cell only, for corridors one cell wide.
    length_m : float, optional
        Expected path length the guard radius is sized for (see :func:`guard_radius`;
        default the straight start-goal distance).
    cover : bool
        False (default, the paper's planner): the clearance is measured at the samples
        only, on the bilinear terrain dilated by the guard radius (rounded down to whole
        cells).  True (route-seeded plans): also at points along the chord of any two
        samples further apart horizontally than twice the guard radius (a candidate longer
        than the guard was sized for), so that the guard holds for a path of any length;
        and where the guard is under :data:`MIN_GUARD_CELLS` cells, against the highest
        corner of each point's cell with no dilation, along every chord in pieces of half a
        cell (see :func:`covered_radius`).

    """

    def __init__(self, env, encoding, weights, d_t_min, d_t_max, *, n_samples=64,
                 search_margin_m=30.0, limits=Limits(), min_guard_m=0.0, max_guard_m=None,
                 length_m=None, cover=False):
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
        self.guard_radius = max(guard_radius(encoding.start, encoding.goal, self.n_samples,
                                             length_m), float(min_guard_m))
        if max_guard_m is not None:
            self.guard_radius = min(self.guard_radius, float(max_guard_m))
        #: Radius the terrain maximum of the search covers in full (metres).
        self.covered_m = self.guard_radius
        #: Horizontal sample spacing beyond which the chord is checked (inf: never).
        self.max_step = math.inf
        if cover:
            # chords checked wherever samples are further apart than the guard covers
            self.covered_m = covered_radius(grid, self.guard_radius)
            self.max_step = (2.0 * self.guard_radius if self.covered_m > 0.0
                             else 0.5 * min(grid.dx, grid.dy))
        search = dilated_terrain(grid, self.covered_m)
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
            self.max_step, 1.0 if cover and self.covered_m == 0.0 else 0.0,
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

    def polyline_clear(self, points):
        """
        Return whether a polyline keeps the search's terrain clearance (with ``cover``).

        The legs are sampled every half cell and measured as the search measures samples
        (the highest corner of their cell of the dilated terrain, plus the required
        clearance); the end points, which may sit closer (start and goal), are skipped.

        Parameters
        ----------
        points : array_like
            Polyline ``(m, 3)``, e.g. a route of the route stage.

        Returns
        -------
        bool
            True if every interior sample is clear.

        """
        points = np.asarray(points, dtype=float)
        heights, gx0, gy0, gdx, gdy = self._grid
        search = Grid(heights, gx0, gy0, gdx, gdy)
        step = 0.5 * min(gdx, gdy)
        legs = [np.linspace(a, b, max(2, int(math.ceil(np.linalg.norm(b[:2] - a[:2]) / step))
                                      + 1))[1:] for a, b in zip(points[:-1], points[1:])]
        dense = np.concatenate(legs)[:-1]
        if not len(dense):
            return True
        xmin, xmax, ymin, ymax = self.env.extent
        x, y = np.clip(dense[:, 0], xmin, xmax), np.clip(dense[:, 1], ymin, ymax)
        surface = search.cell_max if self.params[_P_CELL_MAX] > 0.0 else search.height
        return bool(np.all(dense[:, 2] - surface(x, y) >= self.params[_P_REQ_CLEAR]))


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
    chord_depth, chord_bad = np.zeros(len(P)), np.zeros(len(P))
    cross = prm[_P_CELL_MAX] > 0.0
    surface = search.cell_max if cross else search.height
    for w, k in zip(*np.nonzero((horizontal > cost.max_step) | cross)):
        # chords longer than the guard covers (cover=True), in pieces
        n_sub = max(1, math.ceil(horizontal[w, k] / cost.max_step))
        ends = P[w, k] + (np.arange(n_sub + 1) / n_sub)[:, None] * dP[w, k]
        q = ends[1:-1]
        near = np.minimum((q[:, 0] - box[8]) ** 2 + (q[:, 1] - box[9]) ** 2,
                          (q[:, 0] - box[10]) ** 2 + (q[:, 1] - box[11]) ** 2) < box[12]
        lo_x, hi_x, lo_y, hi_y = (np.where(near, box[c], box[c + 4]) for c in range(4))
        d = (np.maximum(prm[_P_REQ_CLEAR] - q[:, 2] + surface(
            np.clip(q[:, 0], xmin, xmax), np.clip(q[:, 1], ymin, ymax)), 0)
            + np.maximum(lo_x - q[:, 0], 0) + np.maximum(q[:, 0] - hi_x, 0)
            + np.maximum(lo_y - q[:, 1], 0) + np.maximum(q[:, 1] - hi_y, 0))
        if len(zones):
            dz = np.hypot(q[:, None, 0] - zones[:, 0], q[:, None, 1] - zones[:, 1])
            inside = ((dz < zones[:, 2]) & (q[:, None, 2] >= zones[:, 3])
                      & (q[:, None, 2] <= zones[:, 4]))
            d = d + np.where(inside, zones[:, 2] - dz, 0.0).sum(-1)
        d = np.append(d, 0.0)                       # piece k ends at point k + 1
        if cross:
            u, v = ends[:-1], ends[1:]
            low = np.minimum(u[:, 2], v[:, 2])
            h = np.maximum(search.cell_max(np.clip(u[:, 0], xmin, xmax),
                                           np.clip(v[:, 1], ymin, ymax)),
                           search.cell_max(np.clip(v[:, 0], xmin, xmax),
                                           np.clip(u[:, 1], ymin, ymax)))
            if k > 0:                               # the sample's own cell (not the start)
                h[0] = max(h[0], search.cell_max(np.clip(u[0, 0], xmin, xmax),
                                                 np.clip(u[0, 1], ymin, ymax)))
            d = d + 2.0 * np.maximum(prm[_P_REQ_CLEAR] - (low - h), 0)
        chord_depth[w] += d[d > 0].sum()
        chord_bad[w] += np.count_nonzero(d > 0)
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
    n_bad = bad.sum(1) + chord_bad
    infeasible = (n_bad > 0) | (excess > 0)
    violation = 1 + (depth.sum(1) + chord_depth) / (100.0 * n) + n_bad / n + excess
    penalty = np.where(infeasible, prm[_P_PEN0] * violation, 0.0)
    return np.stack([fuel + threat + penalty, fuel, threat, penalty, length], axis=1)
