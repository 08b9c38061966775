# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Route stage: minimum-cost corridors on a coarse grid, found before the optimizer runs.

The fused terrain (eq. 3) is reduced to a coarse grid of at most ``max_cells``
cells (default :data:`DEFAULT_MAX_CELLS`, hard limit :data:`MAX_CELLS`).  Per
cell:

* the lowest safe altitude is the highest terrain node of the cell (corners
  included) plus ``d_t_min`` plus ``margin_m``;
* the cell is blocked where that altitude exceeds the plan's top altitude
  (``top_m``: the ceiling, or the planner's ``z_high``), and inside a no-fly
  cylinder (inflated by half a cell diagonal plus ``margin_m``) that the UAV can
  neither pass over nor under;
* the flight altitude is the start-goal altitude line (interpolated by the
  cell's position along the axis) raised to the safe altitude and capped by the
  top.

Neighbouring cells (8-connected) are joined by an edge with the cost of eq. 4
on the straight leg between their centres at their flight altitudes:
``delta_f * c1 * L_km`` (3-D length, so climbs cost) plus
``delta_t * mean(p) * L / L_straight``, where ``p`` is the summed crash
probability of eq. 7 at each cell.  Dividing by the straight start-goal length
makes the length-weighted mean of eqs. 8-9 additive along the route (exact for
a route of the straight length).  The minimum-cost route is found with
:func:`scipy.sparse.csgraph.dijkstra`.  Further corridors come from penalising
the cells near the routes found so far and searching again; a new route is
kept only if most of it lies away from the earlier ones.

When the goal cannot be reached, :func:`find_routes` answers ``NO_ROUTE`` in
milliseconds with the reachable cell nearest the goal.
"""

from dataclasses import dataclass, field
import math
import time
from typing import Optional, Tuple

from agwo_planner.codes import Code
from agwo_planner.env.model import crash_probability
from agwo_planner.planning.cost import CostWeights
import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

OK = Code.OK
NO_ROUTE = Code.NO_ROUTE

#: Default number of coarse cells (about 200 x 200); the graph search then takes milliseconds.
DEFAULT_MAX_CELLS = 40_000
#: Largest accepted ``max_cells`` (one million cells, about 0.5 s per corridor).
MAX_CELLS = 1_000_000

# the 8 neighbour offsets (row, column) of a cell, in increasing order of the flat index
_NEIGHBOURS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


@dataclass(frozen=True)
class RouteResult:
    """
    Outcome of the route stage.

    Attributes
    ----------
    ok : bool
        True when at least one route joins start and goal.
    code : str
        ``'OK'`` or ``'NO_ROUTE'``.
    reason : str
        Why there is no route ('' on success); starts with ``'no route'``.
    where : tuple of float, optional
        ``(x, y, z)`` of the reachable cell nearest the goal (its flight altitude) when
        there is no route.
    routes : tuple of numpy.ndarray
        Corridors, best first, each ``(m, 3)`` from start to goal: start, coarse cell
        centres at their flight altitudes, goal.
    lengths : tuple of float
        3-D length of each route in metres.
    costs : tuple of float
        Graph cost of each route (the eq. 4 estimate, before the corridor penalties).
    cell_m : tuple of float
        ``(dx, dy)`` of a coarse cell in metres.
    shape : tuple of int
        ``(rows, columns)`` of the coarse grid.
    runtime_s : float
        Wall-clock time of the route stage.

    """

    ok: bool
    code: str
    reason: str = ''
    where: Optional[Tuple[float, float, float]] = None
    routes: Tuple[np.ndarray, ...] = field(default=(), repr=False)
    lengths: Tuple[float, ...] = ()
    costs: Tuple[float, ...] = ()
    cell_m: Tuple[float, float] = (math.nan, math.nan)
    shape: Tuple[int, int] = (0, 0)
    runtime_s: float = 0.0


@dataclass(frozen=True)
class CoarseGrid:
    """
    The coarse cell model of the route stage.

    Attributes
    ----------
    x0, y0 : float
        Centre of cell ``(0, 0)``.
    dx, dy : float
        Cell size in metres.
    safe : numpy.ndarray
        Lowest safe altitude per cell, shape ``(rows, columns)``.
    blocked : numpy.ndarray
        bool, shape ``(rows, columns)``.
    altitude : numpy.ndarray
        Flight altitude per cell.
    threat : numpy.ndarray
        Summed crash probability of eq. 7 at the flight altitude per cell.

    """

    x0: float
    y0: float
    dx: float
    dy: float
    safe: np.ndarray
    blocked: np.ndarray
    altitude: np.ndarray
    threat: np.ndarray

    @property
    def shape(self):
        """Return ``(rows, columns)``."""
        return self.safe.shape

    def centres(self):
        """Return the cell centre coordinates ``(X, Y)``, each ``(rows, columns)``."""
        rows, cols = self.shape
        return np.meshgrid(self.x0 + self.dx * np.arange(cols),
                           self.y0 + self.dy * np.arange(rows))

    def cell_of(self, x, y):
        """Return the ``(row, column)`` of the cell containing ``(x, y)`` (clamped)."""
        rows, cols = self.shape
        i = int(np.clip(np.floor((x - self.x0) / self.dx + 0.5), 0, cols - 1))
        j = int(np.clip(np.floor((y - self.y0) / self.dy + 0.5), 0, rows - 1))
        return j, i


def _check(name, value, minimum, strict=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or (value <= minimum if strict else value < minimum):
        raise ValueError(f'{name} must be a finite number {">" if strict else ">="} {minimum}, '
                         f'got {value!r}')
    return float(value)


def coarse_grid(env, start, goal, *, top_m, d_t_min=10.0, d_t_max=300.0, margin_m=0.0,
                max_cells=DEFAULT_MAX_CELLS, buffer_m=0.0):
    """
    Reduce the environment to the coarse cells of the route stage.

    Parameters
    ----------
    env : Environment
        Fused terrain, cones and no-fly zones.
    start, goal : array_like
        ``(x, y, z)`` in map metres.
    top_m : float
        Highest altitude of the plan (ceiling or the planner's top of the search box).
    d_t_min, d_t_max : float
        Distances of eq. 7; ``d_t_min`` is the required clearance.
    margin_m : float
        Extra clearance on top of ``d_t_min``, and extra radius of no-fly zones.
    max_cells : int
        Largest number of coarse cells.
    buffer_m : float
        The safe altitude of a cell is the highest within this horizontal distance
        (a square window), and no-fly zones grow by it: routes keep that far from obstacles.

    Returns
    -------
    CoarseGrid
        The cells; start and goal cells are never blocked.

    """
    f, terrain_max = _terrain_max(env.terrain, max_cells)
    return _cells(env, f, terrain_max, start, goal, top_m, d_t_min, d_t_max, margin_m, buffer_m)


def _terrain_max(grid, max_cells):
    """Return the coarsening factor and the highest node of every coarse cell."""
    ny, nx = grid.shape
    f = max(1, int(math.ceil(math.sqrt((nx - 1) * (ny - 1) / max_cells))))
    rows, cols = -(-(ny - 1) // f), -(-(nx - 1) // f)
    # cell (J, I) covers nodes [J f, J f + f] x [I f, I f + f] (shared edges, corners
    # included), clamped to the map; the f + 1 nodes of each cell as f + 1 strided views
    # (elementwise maxima: fast and exact; a view that runs off the map is shorter, and the
    # last node it misses is in another view)
    h = grid.heights
    along_x = h[:, 0:cols * f:f].copy()
    for k in range(1, f + 1):
        view = h[:, k::f][:, :cols]
        part = along_x[:, :view.shape[1]]
        np.maximum(part, view, out=part)
    out = along_x[0:rows * f:f].copy()
    for k in range(1, f + 1):
        view = along_x[k::f][:rows]
        part = out[:view.shape[0]]
        np.maximum(part, view, out=part)
    return f, out


def _cells(env, f, terrain_max, start, goal, top_m, d_t_min, d_t_max, margin_m, buffer_m,
           with_threat=True):
    grid = env.terrain
    rows, cols = terrain_max.shape
    safe = terrain_max + d_t_min + margin_m
    dx, dy = f * grid.dx, f * grid.dy
    if buffer_m > 0.0:
        size = (2 * int(math.ceil(buffer_m / dy)) + 1, 2 * int(math.ceil(buffer_m / dx)) + 1)
        safe = ndimage.maximum_filter(safe, size=size, mode='nearest')
    x0, y0 = grid.x0 + 0.5 * dx, grid.y0 + 0.5 * dy
    gx, gy = np.meshgrid(x0 + dx * np.arange(cols), y0 + dy * np.arange(rows))

    # flight altitude: the start-goal altitude line, raised to the safe altitude, capped
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    axis = goal[:2] - start[:2]
    u = np.clip(((gx - start[0]) * axis[0] + (gy - start[1]) * axis[1]) / (axis @ axis), 0, 1)
    altitude = np.minimum(np.maximum(start[2] + u * (goal[2] - start[2]), safe), top_m)
    blocked = safe > top_m

    # no-fly cylinders: fly over one when its top leaves room below top_m, else blocked
    half_diagonal = 0.5 * math.hypot(dx, dy)
    for x, y, radius, z_min, z_max in env.nofly_array():
        inside = np.hypot(gx - x, gy - y) < radius + half_diagonal + margin_m + buffer_m
        over = z_max + d_t_min + margin_m
        under = z_min - margin_m
        passes_under = safe <= under
        raise_to = inside & ~passes_under
        blocked |= raise_to & (over > top_m)
        altitude = np.where(raise_to & (over <= top_m), np.maximum(altitude, over), altitude)
        altitude = np.where(inside & passes_under, np.minimum(altitude, under), altitude)
    cones = env.cone_array() if with_threat else np.zeros((0, 4))
    if len(cones):
        d = np.hypot(gx[..., None] - cones[:, 0], gy[..., None] - cones[:, 1])
        threat = crash_probability(d, altitude[..., None], cones, d_t_min, d_t_max).sum(-1)
    else:
        threat = np.zeros_like(altitude)
    tmp = CoarseGrid(x0, y0, dx, dy, safe, blocked, altitude, threat)
    for point in (start, goal):
        j, i = tmp.cell_of(point[0], point[1])
        blocked[j, i] = False
        altitude[j, i] = point[2]
    return CoarseGrid(x0, y0, dx, dy, safe, blocked, altitude, threat)


def _graph(cells, weights, straight_m):
    """
    Return the CSR graph of the free cells (both directions stored) and each entry's row.

    Built row by row in CSR order: the 8 neighbours of a cell, in increasing index order,
    are the offsets of :data:`_NEIGHBOURS`; an entry exists where both cells are free.
    Edge cost of eqs. 4-9 on the straight leg between the cell centres (3-D length).
    """
    rows, cols = cells.shape
    n = rows * cols
    free = ~cells.blocked
    alt = cells.altitude
    p = cells.threat
    k = len(_NEIGHBOURS)
    valid = np.zeros((rows, cols, k), dtype=bool)
    cost = np.zeros((rows, cols, k))
    for e, (di, dj) in enumerate(_NEIGHBOURS[k // 2:]):
        # cells a = (r, c) and their forward neighbours b = (r + di, c + dj) in the grid; the
        # reverse entry b -> a (offset -di, -dj: index k // 2 - 1 - e) has the same cost
        a = (slice(0, rows - di), slice(max(0, -dj), cols - max(0, dj)))
        b = (slice(di, rows), slice(max(0, dj), cols + min(0, dj)))
        ok = free[a] & free[b]
        horizontal = math.hypot(di * cells.dy, dj * cells.dx)
        dz = alt[b] - alt[a]
        length = np.sqrt(horizontal ** 2 + dz ** 2)
        edge = (weights.fuel * weights.fuel_per_km * length / 1000.0               # eq. 5
                + weights.threat * 0.5 * (p[a] + p[b]) * length / straight_m)      # eqs. 7-9
        valid[a + (k // 2 + e,)] = valid[b + (k // 2 - 1 - e,)] = ok
        cost[a + (k // 2 + e,)] = cost[b + (k // 2 - 1 - e,)] = edge
    valid = valid.reshape(n, k)
    offsets = np.array([di * cols + dj for di, dj in _NEIGHBOURS])
    indices = (np.arange(n)[:, None] + offsets)[valid]
    counts = np.count_nonzero(valid, axis=1)
    indptr = np.concatenate([[0], np.cumsum(counts)])
    graph = csr_matrix((cost.reshape(n, k)[valid] + 1e-9, indices, indptr), shape=(n, n))
    return graph, np.repeat(np.arange(n), counts)


def _search(graph, source):
    # both directions are stored, so the directed search needs no conversion
    return dijkstra(graph, directed=True, indices=source, return_predecessors=True)


def _components(cells, start, goal):
    """Return the start and goal cells (flat) and the 8-connected labels of the free cells."""
    labels, _ = ndimage.label(~cells.blocked, structure=np.ones((3, 3), dtype=bool))
    return (np.ravel_multi_index(cells.cell_of(start[0], start[1]), cells.shape),
            np.ravel_multi_index(cells.cell_of(goal[0], goal[1]), cells.shape),
            labels.reshape(-1))


def _trace(pred, target):
    chain = [target]
    while pred[chain[-1]] >= 0:
        chain.append(pred[chain[-1]])
    return np.array(chain[::-1])


def find_routes(env, start, goal, *, top_m, d_t_min=10.0, d_t_max=300.0, margin_m=0.0,
                weights=CostWeights(), n_routes=3, max_cells=DEFAULT_MAX_CELLS,
                corridor_m=None, penalty=2.0, buffer_m=None):
    """
    Find up to ``n_routes`` distinct minimum-cost corridors from ``start`` to ``goal``.

    Parameters
    ----------
    env : Environment
        Fused terrain, cones and no-fly zones.
    start, goal : array_like
        ``(x, y, z)`` in map metres (checked by the caller: inside the map, clear).
    top_m : float
        Highest altitude of the plan; cells whose safe altitude exceeds it are blocked.
    d_t_min, d_t_max : float
        Distances of eq. 7 in metres; ``d_t_min`` is the required clearance.
    margin_m : float
        Extra clearance (the planner's search margin) and extra no-fly radius.
    weights : CostWeights
        delta_f, delta_t and c1 of eqs. 4-5.
    n_routes : int
        Largest number of corridors (>= 1).
    max_cells : int
        Largest number of coarse cells (1 to :data:`MAX_CELLS`).
    corridor_m : float, optional
        Half-width of the band around a found route that is penalised for the next search
        (default 5 % of the longer map side, at least 2 cells).
    penalty : float
        Edge costs inside a band are multiplied by ``1 + penalty`` (> 0).
    buffer_m : float, optional
        Horizontal distance the straightened legs of a route keep from cells whose safe
        altitude is above them (default one cell; the planner passes
        :func:`agwo_planner.planning.cost.route_buffer`: its search's guard radius, or
        one cell where the search guards none).

    Returns
    -------
    RouteResult
        The corridors (best first), or ``NO_ROUTE`` with the reachable cell nearest the goal.

    Raises
    ------
    ValueError
        On an out-of-range argument.

    """
    t0 = time.perf_counter()
    if isinstance(n_routes, bool) or not isinstance(n_routes, (int, np.integer)) \
            or n_routes < 1:
        raise ValueError(f'n_routes must be an integer >= 1, got {n_routes!r}')
    if isinstance(max_cells, bool) or not isinstance(max_cells, (int, np.integer)) \
            or not 1 <= max_cells <= MAX_CELLS:
        raise ValueError(f'max_cells must be an integer in [1, {MAX_CELLS}], got {max_cells!r}')
    top_m = _check('top_m', top_m, -math.inf)
    d_t_min = _check('d_t_min', d_t_min, 0.0)
    d_t_max = _check('d_t_max', d_t_max, d_t_min, strict=True)
    margin_m = _check('margin_m', margin_m, 0.0)
    penalty = _check('penalty', penalty, 0.0, strict=True)
    start = np.asarray(start, dtype=float).reshape(3)
    goal = np.asarray(goal, dtype=float).reshape(3)
    straight = float(np.linalg.norm(goal[:2] - start[:2]))
    if straight <= 0.0:
        raise ValueError('start and goal must differ horizontally')

    f, terrain_max = _terrain_max(env.terrain, int(max_cells))
    args = (env, f, terrain_max, start, goal, top_m, d_t_min, d_t_max, margin_m)
    rows, cols = terrain_max.shape
    n = rows * cols
    dx, dy = f * env.terrain.dx, f * env.terrain.dy
    meta = {'cell_m': (dx, dy), 'shape': (rows, cols)}
    # routes keep buffer_m from obstacles where such a route exists
    buffer_m = max(dx, dy) if buffer_m is None else _check('buffer_m', buffer_m, 0.0)
    cells = None
    if buffer_m > 0.0:
        # connected with the buffer means connected without it (its cells block a superset)
        buffered = _cells(*args, buffer_m)
        src, dst, labels = _components(buffered, start, goal)
        if labels[src] == labels[dst]:
            cells = buffered
    if cells is None:
        # connected components (milliseconds): is the goal reachable at all?
        plain = _cells(*args, 0.0, with_threat=False)
        src, dst, labels = _components(plain, start, goal)
        if labels[src] != labels[dst]:
            return _no_route(plain, labels == labels[src], goal, top_m, env, t0, meta)
        cells = _cells(*args, 0.0)
    graph, edge_rows = _graph(cells, weights, straight)
    base_weights = graph.data.copy()
    _, pred = _search(graph, src)

    xmin, xmax, ymin, ymax = env.extent
    if corridor_m is None:
        corridor_m = max(0.05 * max(xmax - xmin, ymax - ymin), 2 * max(cells.dx, cells.dy))
    corridor_m = _check('corridor_m', corridor_m, 0.0, strict=True)
    band_cells = (max(1, round(corridor_m / cells.dy)), max(1, round(corridor_m / cells.dx)))
    gx, gy = cells.centres()
    # altitude a straight leg must keep above each cell (buffered like the cells)
    clear = np.where(cells.blocked, np.inf, cells.safe)
    routes, lengths, costs, bands = [], [], [], np.zeros((rows, cols), dtype=bool)
    factor = np.ones(n)
    chain = _trace(pred, dst)
    for attempt in range(2 * n_routes):
        mask = np.zeros(n, dtype=bool)
        mask[chain] = True
        # distinct: most of the new route lies outside the bands of the earlier ones
        if not routes or bands.reshape(-1)[chain].mean() < 0.5:
            route = np.column_stack([gx.reshape(-1)[chain], gy.reshape(-1)[chain],
                                     cells.altitude.reshape(-1)[chain]])
            route[0], route[-1] = start, goal
            route = _pull(route, cells, clear, weights, straight)
            routes.append(route)
            lengths.append(float(np.linalg.norm(np.diff(route, axis=0), axis=1).sum()))
            costs.append(_chain_cost(cells, chain, weights, straight))
            if len(routes) == n_routes:
                break
        bands |= ndimage.maximum_filter(mask.reshape(rows, cols),
                                        size=(2 * band_cells[0] + 1, 2 * band_cells[1] + 1))
        factor[bands.reshape(-1)] *= 1.0 + penalty
        graph.data = base_weights * np.maximum(factor[edge_rows], factor[graph.indices])
        _, pred = _search(graph, src)
        chain = _trace(pred, dst)
    return RouteResult(True, OK, '', None, tuple(routes), tuple(lengths), tuple(costs),
                       runtime_s=time.perf_counter() - t0, **meta)


def _leg_cost(points, weights, straight_m, threat):
    """Return the eq. 4 estimate of polyline legs ``points[..., k, :] -> [..., k + 1, :]``."""
    length = np.linalg.norm(np.diff(points, axis=-2), axis=-1)
    return (weights.fuel * weights.fuel_per_km * length / 1000.0
            + weights.threat * 0.5 * (threat[..., 1:] + threat[..., :-1]) * length / straight_m)


def _pull(route, cells, clear, weights, straight_m):
    """
    Shorten a grid route with straight legs that keep clear and cost no more (string pulling).

    From each kept vertex, the farthest later vertex is taken whose straight leg stays
    above ``clear`` everywhere (sampled every half cell) and whose eq. 4 estimate is not
    above that of the grid cells it replaces.  Only the next vertex and the vertices where
    the grid route changes direction are candidates (the ends of its straight runs).
    """
    n = len(route)
    rows, cols = cells.shape
    threat = cells.threat

    def cell_values(points):
        i = np.floor((points[..., 0] - cells.x0) / cells.dx + 0.5).astype(np.intp)
        j = np.floor((points[..., 1] - cells.y0) / cells.dy + 0.5).astype(np.intp)
        np.clip(i, 0, cols - 1, out=i)
        np.clip(j, 0, rows - 1, out=j)
        return clear[j, i], threat[j, i]

    step = 0.5 * min(cells.dx, cells.dy)
    _, p_route = cell_values(route)
    cum = np.concatenate([[0.0], np.cumsum(_leg_cost(route, weights, straight_m, p_route))])
    heading = np.sign(np.diff(route[:, :2], axis=0))
    turns = np.nonzero(np.any(heading[1:] != heading[:-1], axis=1))[0] + 1
    corners = np.concatenate([turns, [n - 1]])
    keep = [0]
    while keep[-1] < n - 1:
        i = keep[-1]
        cand = corners[corners > i]                        # sorted, ends with n - 1
        if cand[0] != i + 1:
            cand = np.concatenate([[i + 1], cand])
        later = route[cand]
        d = later - route[i]
        span = math.sqrt(float((d[:, 0] ** 2 + d[:, 1] ** 2).max()))
        t = np.linspace(0.0, 1.0, max(2, int(math.ceil(span / step)) + 1))
        legs = route[i] + t[None, :, None] * (later[:, None, :] - route[i])   # (j, K, 3)
        floor, p = cell_values(legs)
        # every leg is sampled at the same parameters (at least every half cell); its end
        # cells are free by construction (start and goal cells may sit below the floor)
        ok = np.all(legs[:, 1:-1, 2] >= floor[:, 1:-1], axis=1)
        leg_3d = np.sqrt((d * d).sum(1))
        cost = (weights.fuel * weights.fuel_per_km * leg_3d / 1000.0
                + weights.threat * (p.sum(1) / p.shape[1]) * leg_3d / straight_m)
        ok &= cost <= cum[cand] - cum[i] + 1e-9
        ok[0] = True                                       # the next cell is always allowed
        keep.append(int(cand[np.nonzero(ok)[0].max()]))
    return route[keep]


def _chain_cost(cells, chain, weights, straight_m):
    """Return the graph cost of a chain of cells (the edge costs of :func:`_graph`)."""
    rows, cols = np.unravel_index(chain, cells.shape)
    xy = np.column_stack([cols * cells.dx, rows * cells.dy])
    z = cells.altitude.reshape(-1)[chain]
    p = cells.threat.reshape(-1)[chain]
    length = np.sqrt((np.diff(xy, axis=0) ** 2).sum(1) + np.diff(z) ** 2)
    cost = (weights.fuel * weights.fuel_per_km * length / 1000.0
            + weights.threat * 0.5 * (p[1:] + p[:-1]) * length / straight_m)
    return float(cost.sum())


def _no_route(cells, reach, goal, top_m, env, t0, meta):
    rows, cols = cells.shape
    gx, gy = cells.centres()
    d = np.hypot(gx.reshape(-1) - goal[0], gy.reshape(-1) - goal[1])
    d[~reach] = np.inf
    k = int(np.argmin(d))
    where = (float(gx.reshape(-1)[k]), float(gy.reshape(-1)[k]),
             float(cells.altitude.reshape(-1)[k]))
    causes = 'terrain or walls above the top altitude'
    if len(env.no_fly):
        causes += ' and no-fly zones'
    reason = (f'no route: the goal ({goal[0]:.1f}, {goal[1]:.1f}) is cut off from the start by '
              f'{causes} ({top_m:.1f} m, with the clearance); the reachable cell nearest the '
              f'goal is at ({where[0]:.1f}, {where[1]:.1f}), {d[k]:.1f} m from it '
              f'(coarse grid {rows} x {cols} cells of {cells.dx:.1f} x {cells.dy:.1f} m)')
    return RouteResult(False, NO_ROUTE, reason, where, runtime_s=time.perf_counter() - t0,
                       **meta)
