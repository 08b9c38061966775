# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
A seeded suite of planning maps of increasing difficulty (``agwo bench plan --suite maps``).

Two families, each map a pure function of its name and a seed:

Occupancy maps (metre scale, nav2 style)
    ``int8`` cell values (0 free, 100 occupied, -1 unknown) of 100 x 100 or 200 x 200
    cells at 0.5 m, turned into terrain exactly as the ROS planner node does it
    (:func:`agwo_planner.env.occupancy.occupancy_environment`: flat ground at 0 m, the
    occupied and unknown cells raised to a wall at the plan's altitude ceiling, which is
    the ground plus ``d_t_max`` plus ``z_margin_m``).  The planner settings are scaled to
    the map (:data:`OCCUPANCY_OPTIONS`): 1 m clearance, ``d_t_max`` 4 m, ``z_margin_m``
    2 m (so the walls and the ceiling are at 6 m), a 0.5 m search margin, start and goal
    2 m above the ground, and ``fuel_per_km`` 1000 so that the fitness of a map without
    threats is the path length in metres.
Elevation maps (kilometre scale)
    A seeded rolling DEM of 10 x 10 km (50 m nodes) with Gaussian peaks (eq. 2, each also
    a cone threat, eqs. 6-7) and a service ceiling below the summits, so the UAV has to
    go around them; paper-like settings (``d_t_min`` 10 m, ``d_t_max`` 300 m).

Every map states whether a path exists (``solvable``); a map without one (an enclosed
goal, a closed wall, a band of unknown cells) must be answered "no route" quickly.
:func:`free_cells_connected` is an independent check of that flag on occupancy maps
(4-connected cells whose four corner nodes are all free, the cells a path can use).
"""

import dataclasses
from dataclasses import dataclass, field
import functools
import json
import math
from pathlib import Path
from typing import Optional

from agwo_planner.env.model import Environment, GaussianPeak
from agwo_planner.env.occupancy import occupancy_environment, UNKNOWN
from agwo_planner.env.synthetic import synthetic_dem
from agwo_planner.planning.cost import dilated_terrain, FUEL, PathCost, route_buffer, THREAT
from agwo_planner.planning.encoding import sample_spline
from agwo_planner.planning.planner import PlannerConfig
from agwo_planner.planning.route import find_routes
from agwo_planner.planning.verify import check_endpoint, verify_path
import numpy as np
from scipy import ndimage

FREE = 0
OCCUPIED = 100
#: Cell size of the occupancy maps in metres.
RESOLUTION_M = 0.5
#: Planner settings of every occupancy map (metre scale).
OCCUPANCY_OPTIONS = {'d_t_min': 1.0, 'd_t_max': 4.0, 'z_margin_m': 2.0,
                     'search_margin_m': 0.5, 'fuel_per_km': 1000.0, 'fuel_weight': 1.0,
                     'threat_weight': 10.0}
#: Flight altitude of start and goal on occupancy maps (metres above the 0 m ground).
OCCUPANCY_ALTITUDE_M = 2.0
#: Planner settings of every elevation map (kilometre scale, as the paper scenario).
ELEVATION_OPTIONS = {'d_t_min': 10.0, 'd_t_max': 300.0, 'z_margin_m': 200.0,
                     'fuel_per_km': 1.0, 'fuel_weight': 1.0, 'threat_weight': 10.0}
KINDS = ('occupancy', 'elevation', 'scenario')


@dataclass(frozen=True)
class BenchMap:
    """
    One planning problem of the suite.

    Attributes
    ----------
    name : str
        Unique name.
    difficulty : int
        1 (open) .. 10 (no solution); the suite is sorted by it.
    kind : str
        ``occupancy``, ``elevation`` or ``scenario`` (a packaged scenario).
    description : str
        What makes the map hard.
    env : Environment
        The planning environment (walls raised on occupancy maps).
    start, goal : numpy.ndarray
        End points ``(x, y, z)`` in map metres.
    options : dict
        :class:`PlannerConfig` fields of the map (distances, margins, ceiling, weights).
    solvable : bool
        Whether a collision-free path exists (by construction).
    seed : int
        The seed the map was generated with.
    values : numpy.ndarray, optional
        Occupancy cell values ``(ny, nx)`` (occupancy maps only).
    blocked : numpy.ndarray, optional
        Blocked terrain nodes (occupancy maps only).

    """

    name: str
    difficulty: int
    kind: str
    description: str
    env: Environment = field(repr=False)
    start: np.ndarray = field(repr=False)
    goal: np.ndarray = field(repr=False)
    options: dict = field(default_factory=dict)
    solvable: bool = True
    seed: int = 0
    values: Optional[np.ndarray] = field(default=None, repr=False)
    blocked: Optional[np.ndarray] = field(default=None, repr=False)

    def config(self, **changes):
        """
        Return the map's :class:`PlannerConfig` with ``changes`` applied.

        Parameters
        ----------
        **changes
            Further fields (``algorithm``, ``pop_size``, ``seed`` ...).

        Returns
        -------
        PlannerConfig
            The validated settings.

        """
        return PlannerConfig.from_dict({**self.options, **changes})

    def summary(self):
        """Return the JSON-ready facts of the map (no arrays but start and goal)."""
        ny, nx = self.env.terrain.shape
        return {'name': self.name, 'difficulty': self.difficulty, 'kind': self.kind,
                'description': self.description, 'solvable': self.solvable,
                'seed': self.seed, 'nodes': [ny, nx],
                'cell_m': self.env.terrain.cell_size, 'start': self.start.tolist(),
                'goal': self.goal.tolist(), 'options': dict(self.options),
                'straight_m': float(np.linalg.norm(self.goal - self.start))}


# ---------------------------------------------------------------------------------------
# Occupancy maps
# ---------------------------------------------------------------------------------------
class _Canvas:
    """Cell values of an occupancy map painted with rectangles in metres."""

    def __init__(self, cells):
        self.values = np.full((cells, cells), FREE, dtype=np.int8)
        self.size_m = cells * RESOLUTION_M

    def _index(self, lo, hi):
        return (max(int(math.floor(lo / RESOLUTION_M + 1e-9)), 0),
                min(int(math.ceil(hi / RESOLUTION_M - 1e-9)), self.values.shape[0]))

    def rect(self, x0, x1, y0, y1, value=OCCUPIED):
        """Fill the cells whose centres lie in ``[x0, x1] x [y0, y1]`` metres."""
        i0, i1 = self._index(x0, x1)
        j0, j1 = self._index(y0, y1)
        self.values[j0:j1, i0:i1] = value

    def clear_disc(self, point, radius):
        """Free the cells within ``radius`` metres of ``point``."""
        c = (np.arange(self.values.shape[0]) + 0.5) * RESOLUTION_M
        gx, gy = np.meshgrid(c, c)
        self.values[np.hypot(gx - point[0], gy - point[1]) <= radius] = FREE


def free_cells_connected(blocked, start, goal, x0, y0, cell):
    """
    Return whether start and goal lie in one 4-connected region of free terrain cells.

    A terrain cell (between four nodes) is free when none of its corner nodes is
    blocked: the walls cover the cells around a blocked node.

    Parameters
    ----------
    blocked : numpy.ndarray
        bool mask of the terrain nodes ``(ny, nx)``.
    start, goal : array_like
        End points; only x and y are used.
    x0, y0 : float
        Coordinates of node ``(0, 0)``.
    cell : float
        Node spacing in metres.

    Returns
    -------
    bool
        True if a path of free cells joins the cells of start and goal.

    """
    b = np.asarray(blocked, dtype=bool)
    free = ~(b[:-1, :-1] | b[1:, :-1] | b[:-1, 1:] | b[1:, 1:])
    labels, _ = ndimage.label(free)

    def label_of(p):
        i = min(max(int((p[0] - x0) // cell), 0), free.shape[1] - 1)
        j = min(max(int((p[1] - y0) // cell), 0), free.shape[0] - 1)
        return labels[j, i]

    a, g = label_of(start), label_of(goal)
    return bool(a != 0 and a == g)


def _occupancy_map(name, difficulty, description, canvas, start_xy, goal_xy, seed,
                   solvable, **extra):
    z = OCCUPANCY_ALTITUDE_M
    start = np.array([start_xy[0], start_xy[1], z])
    goal = np.array([goal_xy[0], goal_xy[1], z])
    options = {**OCCUPANCY_OPTIONS, **extra}
    env, blocked, ceiling = occupancy_environment(
        canvas.values, RESOLUTION_M, d_t_max=options['d_t_max'],
        z_margin_m=options['z_margin_m'], altitudes=(z, z), name=name)
    if ceiling is not None:
        options['ceiling_m'] = float(ceiling)
    return BenchMap(name, difficulty, 'occupancy', description, env, start, goal, options,
                    solvable, seed, canvas.values.copy(), blocked)


def _open(seed):
    c = _Canvas(100)
    return _occupancy_map('occ_open', 1, 'empty 50 x 50 m map, goal 40 m away', c,
                          (5.0, 25.0), (45.0, 25.0), seed, True)


def _open_diagonal(seed):
    c = _Canvas(200)
    return _occupancy_map('occ_open_diagonal', 1, 'empty 100 x 100 m map, corner to corner',
                          c, (5.0, 5.0), (95.0, 95.0), seed, True)


def _pillar(seed):
    c = _Canvas(100)
    c.rect(22.0, 28.0, 22.0, 28.0)
    return _occupancy_map('occ_pillar', 2, 'one 6 x 6 m block on the straight line', c,
                          (5.0, 25.0), (45.0, 25.0), seed, True)


def _wall_gap(seed):
    c = _Canvas(100)
    c.rect(24.0, 26.0, 0.0, 50.0)
    c.rect(24.0, 26.0, 38.0, 44.0, FREE)
    return _occupancy_map('occ_wall_gap', 3, 'a wall across the map with a 6 m gap 15 m off '
                          'the straight line', c, (5.0, 25.0), (45.0, 25.0), seed, True)


def _staggered(seed):
    c = _Canvas(100)
    for x, (g0, g1) in ((14.0, (40.0, 48.0)), (25.0, (2.0, 10.0)), (36.0, (40.0, 48.0))):
        c.rect(x, x + 1.5, 0.0, 50.0)
        c.rect(x, x + 1.5, g0, g1, FREE)
    return _occupancy_map('occ_staggered', 5, 'three walls, their 8 m gaps at alternating '
                          'ends (a zig-zag)', c, (5.0, 25.0), (45.0, 25.0), seed, True)


def _narrow_gap(seed):
    c = _Canvas(100)
    c.rect(24.0, 26.0, 0.0, 50.0)
    c.rect(24.0, 26.0, 39.0, 41.0, FREE)
    return _occupancy_map('occ_narrow_gap', 6, 'a wall with a 2 m gap (1.5 m of wall-free '
                          'cells) 15 m off the straight line', c, (5.0, 25.0), (45.0, 25.0),
                          seed, True)


def _u_trap(seed):
    c = _Canvas(100)
    c.rect(30.0, 32.0, 10.0, 40.0)                 # bottom of the U, facing the start
    c.rect(14.0, 32.0, 10.0, 12.0)                 # arms
    c.rect(14.0, 32.0, 38.0, 40.0)
    return _occupancy_map('occ_u_trap', 6, 'a U open towards the start, the goal behind its '
                          'bottom: the straight line runs into the trap', c, (5.0, 25.0),
                          (42.0, 25.0), seed, True)


def _blocks(fraction, difficulty):
    def build(seed):
        name = f'occ_blocks_{round(100 * fraction)}'
        start, goal = (3.0, 3.0), (47.0, 47.0)
        rng = np.random.default_rng([seed, round(100 * fraction)])
        for _ in range(100):                       # seeded redraws until a route exists
            c = _Canvas(100)
            while (c.values == OCCUPIED).mean() < fraction:
                x, y = rng.uniform(0.0, 48.0, 2)
                c.rect(x, x + 2.0, y, y + 2.0)
            c.clear_disc(start, 3.0)
            c.clear_disc(goal, 3.0)
            m = _occupancy_map(name, difficulty, f'random 2 x 2 m blocks on '
                               f'{100 * fraction:.0f} % of the map, corner to corner', c,
                               start, goal, seed, True)
            t = m.env.terrain
            if free_cells_connected(m.blocked, m.start, m.goal, t.x0, t.y0, t.dx):
                return m
        raise RuntimeError(f'{name}: no connected draw in 100 tries (seed {seed})')
    return build


def _maze(seed):
    n, pitch, wall = 5, 10.0, 1.0                  # 5 x 5 lattice of 10 m cells
    c = _Canvas(100)
    rng = np.random.default_rng([seed, 7])
    opened = set()
    seen = {(0, 0)}
    stack = [(0, 0)]
    while stack:                                   # iterative depth-first maze (perfect maze)
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= i + di < n and 0 <= j + dj < n and (i + di, j + dj) not in seen]
        if not nbrs:
            stack.pop()
            continue
        nxt = nbrs[rng.integers(len(nbrs))]
        opened.add(frozenset(((i, j), nxt)))
        seen.add(nxt)
        stack.append(nxt)
    for i in range(n):
        for j in range(n):
            x, y = i * pitch, j * pitch
            if i + 1 < n and frozenset(((i, j), (i + 1, j))) not in opened:
                c.rect(x + pitch - wall / 2, x + pitch + wall / 2, y, y + pitch)
            if j + 1 < n and frozenset(((i, j), (i, j + 1))) not in opened:
                c.rect(x, x + pitch, y + pitch - wall / 2, y + pitch + wall / 2)
    for k in range(1, n):                          # posts at the lattice corners
        for m in range(1, n):
            c.rect(k * pitch - wall / 2, k * pitch + wall / 2, m * pitch - wall / 2,
                   m * pitch + wall / 2)
    return _occupancy_map('occ_maze', 8, 'a 5 x 5 corridor maze (10 m cells, 1 m walls), '
                          'one corner to the other', c, (5.0, 5.0), (45.0, 45.0), seed, True)


def _thick_wall(seed):
    c = _Canvas(200)
    c.rect(45.0, 50.0, 0.0, 85.0)
    return _occupancy_map('occ_thick_wall', 7, 'the nav2 case: 200 x 200 cells at 0.5 m, a '
                          '5 m thick wall with the goal behind it, the way round 65 m off the '
                          'line', c, (20.0, 20.0), (80.0, 20.0), seed, True)


def _unknown(seed):
    c = _Canvas(100)
    c.rect(15.0, 35.0, 0.0, 38.0, UNKNOWN)         # an unexplored block
    rng = np.random.default_rng([seed, 11])
    for _ in range(6):                             # and unexplored patches elsewhere
        x, y = rng.uniform(5.0, 40.0), rng.uniform(41.0, 47.0)
        c.rect(x, x + 2.0, y, y + 1.5, UNKNOWN)
    c.clear_disc((5.0, 20.0), 3.0)
    c.clear_disc((45.0, 20.0), 3.0)
    return _occupancy_map('occ_unknown', 5, 'unknown cells (-1, not flyable) cover the middle '
                          'and patches beside the way round', c, (5.0, 20.0), (45.0, 20.0),
                          seed, True)


def _enclosed(seed):
    c = _Canvas(100)
    c.rect(34.0, 46.0, 19.0, 31.0)
    c.rect(35.5, 44.5, 20.5, 29.5, FREE)
    return _occupancy_map('occ_enclosed', 10, 'the goal inside a closed box of 1.5 m walls: '
                          'no path exists', c, (5.0, 25.0), (40.0, 25.0), seed, False)


def _closed_wall(seed):
    c = _Canvas(100)
    c.rect(24.0, 26.0, 0.0, 50.0)
    return _occupancy_map('occ_closed_wall', 10, 'a wall from map edge to map edge: no path '
                          'exists', c, (5.0, 25.0), (45.0, 25.0), seed, False)


def _unknown_band(seed):
    c = _Canvas(100)
    c.rect(30.0, 33.0, 0.0, 50.0, UNKNOWN)
    return _occupancy_map('occ_unknown_band', 10, 'a band of unknown cells across the map: '
                          'no path exists', c, (5.0, 25.0), (45.0, 25.0), seed, False)


# ---------------------------------------------------------------------------------------
# Elevation maps
# ---------------------------------------------------------------------------------------
def _elevation_map(name, difficulty, description, seed, peaks, *, ceiling_m=None,
                   start_xy=(500.0, 5000.0), goal_xy=(9500.0, 5000.0), solvable=True,
                   dem_extra=None, altitude_m=600.0):
    dem = synthetic_dem((201, 201), 50.0, rng=np.random.default_rng([seed, 3]),
                        relief_m=250.0, base_m=100.0, feature_m=1200.0)
    if dem_extra is not None:
        xs, ys = dem.node_coordinates()
        gx, gy = np.meshgrid(xs, ys)
        dem = type(dem)(dem.heights + dem_extra(gx, gy), dem.x0, dem.y0, dem.dx, dem.dy)
    env = Environment.from_dem(dem, peaks=tuple(GaussianPeak(*p) for p in peaks), name=name)
    start = np.array([start_xy[0], start_xy[1], altitude_m])
    goal = np.array([goal_xy[0], goal_xy[1], altitude_m])
    options = dict(ELEVATION_OPTIONS)
    if ceiling_m is not None:
        options['ceiling_m'] = float(ceiling_m)
    return BenchMap(name, difficulty, 'elevation', description, env, start, goal, options,
                    solvable, seed)


def _elev_open(seed):
    return _elevation_map('elev_open', 1, 'rolling 100-350 m hills, no threats, 9 km', seed,
                          ())


def _elev_aside(seed):
    peaks = ((3000, 8000, 2000, 600, 600), (5000, 1800, 2200, 700, 600),
             (7500, 8200, 1900, 600, 700))
    return _elevation_map('elev_peaks_aside', 2, 'three threat peaks well off the straight '
                          'line, ceiling 1500 m', seed, peaks, ceiling_m=1500.0)


def _elev_on_line(seed):
    peaks = ((5000, 5100, 2400, 900, 900),)
    return _elevation_map('elev_peak_on_line', 3, 'one 2.4 km threat peak on the straight '
                          'line, ceiling 1500 m below its summit', seed, peaks,
                          ceiling_m=1500.0)


def _elev_ridge(seed):
    peaks = tuple((5000, y, 2300, 500, 500) for y in np.arange(0.0, 10001.0, 700.0)
                  if not 6800 <= y <= 8300)
    return _elevation_map('elev_ridge_gap', 5, 'a ridge of threat peaks across the map with '
                          'one gap 2.5 km off the line, ceiling 1500 m', seed, peaks,
                          ceiling_m=1500.0)


def _elev_staggered(seed):
    peaks = tuple((3300, y, 2300, 450, 450) for y in np.arange(0.0, 10001.0, 600.0)
                  if y < 7500) + tuple((6700, y, 2300, 450, 450)
                                       for y in np.arange(0.0, 10001.0, 600.0) if y > 2500)
    return _elevation_map('elev_staggered_ridges', 7, 'two ridges of threat peaks with their '
                          'gaps at opposite ends (a zig-zag), ceiling 1500 m', seed, peaks,
                          ceiling_m=1500.0)


def _elev_field(seed):
    rng = np.random.default_rng([seed, 5])
    peaks = []
    while len(peaks) < 14:
        x, y = rng.uniform(1500.0, 8500.0), rng.uniform(500.0, 9500.0)
        if all(math.hypot(x - p[0], y - p[1]) > 1500.0 for p in peaks):
            peaks.append((x, y, rng.uniform(1800.0, 2600.0), rng.uniform(350.0, 600.0),
                          rng.uniform(350.0, 600.0)))
    return _elevation_map('elev_peak_field', 6, '14 random threat peaks, ceiling 1500 m',
                          seed, peaks, ceiling_m=1500.0)


def _elev_crater(seed):
    def ring(gx, gy):
        r = np.hypot(gx - 7500.0, gy - 5000.0)
        return 2500.0 * np.exp(-((r - 1200.0) / 250.0) ** 2)
    return _elevation_map('elev_crater', 10, 'the goal on the floor of a crater whose rim '
                          '(2.6 km) stands above the 1500 m ceiling: no path exists', seed, (),
                          ceiling_m=1500.0, goal_xy=(7500.0, 5000.0), solvable=False,
                          dem_extra=ring)


#: Map builders in suite order (sorted by difficulty when built).
BUILDERS = {
    'occ_open': _open, 'occ_open_diagonal': _open_diagonal, 'occ_pillar': _pillar,
    'occ_wall_gap': _wall_gap, 'occ_blocks_10': _blocks(0.10, 3),
    'occ_blocks_20': _blocks(0.20, 4), 'occ_staggered': _staggered,
    'occ_unknown': _unknown, 'occ_narrow_gap': _narrow_gap, 'occ_u_trap': _u_trap,
    'occ_blocks_30': _blocks(0.30, 6), 'occ_thick_wall': _thick_wall, 'occ_maze': _maze,
    'occ_enclosed': _enclosed, 'occ_closed_wall': _closed_wall,
    'occ_unknown_band': _unknown_band,
    'elev_open': _elev_open, 'elev_peaks_aside': _elev_aside,
    'elev_peak_on_line': _elev_on_line, 'elev_ridge_gap': _elev_ridge,
    'elev_peak_field': _elev_field, 'elev_staggered_ridges': _elev_staggered,
    'elev_crater': _elev_crater,
}
#: The packaged scenarios the suite can include (by name).
SCENARIOS = ('paper', 'christmas')


@functools.lru_cache(maxsize=64)
def get_map(name, seed=0):
    """
    Return the map ``name`` generated with ``seed`` (cached per process).

    Parameters
    ----------
    name : str
        A key of :data:`BUILDERS` or a packaged scenario of :data:`SCENARIOS`.
    seed : int
        Seed of the random parts (>= 0); scenarios ignore it.

    Returns
    -------
    BenchMap
        The map.

    Raises
    ------
    ValueError
        On an unknown name or a bad seed.

    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f'seed must be an integer >= 0, got {seed!r}')
    if name in SCENARIOS:
        return _scenario_map(name)
    if name not in BUILDERS:
        raise ValueError(f'unknown map {name!r}; available: '
                         f'{", ".join(list(BUILDERS) + list(SCENARIOS))}')
    m = BUILDERS[name](int(seed))
    for role, point in (('start', m.start), ('goal', m.goal)):
        failure = check_endpoint(m.env, point, m.options['d_t_min'], role)
        if failure is not None:                    # a broken builder, not bad input
            raise RuntimeError(f'map {name}: {failure.reason}')
    return m


def _scenario_map(name):
    from agwo_planner.bench.planning import cached_scenario, resolve_scenario

    sc = cached_scenario(resolve_scenario(name))
    drop = ('algorithm', 'preset', 'seed', 'time_budget_s', 'max_nfev', 'pop_size',
            'max_iter')
    options = {k: v for k, v in sc.planner_options.items() if k not in drop}
    return BenchMap(name, 5, 'scenario', sc.description.strip(), sc.environment,
                    np.asarray(sc.start, dtype=float), np.asarray(sc.goal, dtype=float),
                    options, True, 0)


def map_names(selection='maps'):
    """
    Return the map names of a selection, sorted by difficulty (then name).

    Parameters
    ----------
    selection : str or sequence of str
        ``'maps'`` (every generated map), ``'all'`` (maps plus paper and christmas), or
        comma-separated / listed names.

    Returns
    -------
    list of str
        The names.

    Raises
    ------
    ValueError
        On an unknown name or an empty selection.

    """
    if isinstance(selection, str):
        if selection == 'maps':
            names = list(BUILDERS)
        elif selection == 'all':
            names = list(BUILDERS) + list(SCENARIOS)
        else:
            names = [s.strip() for s in selection.split(',') if s.strip()]
    else:
        names = [str(s) for s in selection]
    unknown = [n for n in names if n not in BUILDERS and n not in SCENARIOS]
    if unknown:
        raise ValueError(f'unknown map(s) {unknown}; available: '
                         f'{", ".join(list(BUILDERS) + list(SCENARIOS))}, or maps / all')
    if not names:
        raise ValueError('the map selection is empty')
    names = list(dict.fromkeys(names))
    order = {n: k for k, n in enumerate(list(BUILDERS) + list(SCENARIOS))}
    return sorted(names, key=lambda n: (_difficulty(n), order[n]))


def _difficulty(name):
    if name in SCENARIOS:
        return 5
    return get_map(name).difficulty


def build_suite(seed=0, selection='maps'):
    """
    Return the maps of ``selection`` generated with ``seed``, easiest first.

    Parameters
    ----------
    seed : int
        Seed of the random parts.
    selection : str or sequence of str
        See :func:`map_names`.

    Returns
    -------
    list of BenchMap
        The maps.

    """
    return [get_map(n, seed) for n in map_names(selection)]


# ---------------------------------------------------------------------------------------
# Reference values of a map
# ---------------------------------------------------------------------------------------
def plan_top(bench_map, config=None):
    """
    Return the highest altitude the planner may use on ``bench_map`` (its ``z_high``).

    Parameters
    ----------
    bench_map : BenchMap
        The map.
    config : PlannerConfig, optional
        Settings (default the map's).

    Returns
    -------
    float
        The highest terrain plus ``d_t_max`` plus ``z_margin_m`` (at least the end
        points' altitudes), capped by the ceiling, as in
        :func:`agwo_planner.planning.planner.plan`.

    """
    from agwo_planner.bench.planning import search_encoding

    config = bench_map.config() if config is None else config
    enc = search_encoding(bench_map.env, bench_map.start, bench_map.goal, config)
    return float(enc.bounds[-1, 1])


def grid_route(bench_map, n_routes=1):
    """
    Return the route stage's answer on ``bench_map`` as the planner asks for it.

    Parameters
    ----------
    bench_map : BenchMap
        The map.
    n_routes : int
        Corridors to find (>= 1).

    Returns
    -------
    RouteResult
        Of :func:`agwo_planner.planning.route.find_routes`; ``lengths[0]`` is the
        grid-route reference length of the map.

    """
    c = bench_map.config()
    # the call of agwo_planner.planning.planner.plan with route seeding
    return find_routes(bench_map.env, bench_map.start, bench_map.goal,
                       top_m=plan_top(bench_map, c), d_t_min=c.d_t_min, d_t_max=c.d_t_max,
                       margin_m=c.search_margin_m, weights=c.weights, n_routes=n_routes,
                       max_cells=c.route_cells,
                       buffer_m=route_buffer(bench_map.env.terrain, bench_map.start,
                                             bench_map.goal, c.search_samples))


def knot_encoding(bench_map, n_waypoints):
    """
    Return the ``free3d`` encoding of ``n_waypoints`` free waypoints on the map's box.

    Parameters
    ----------
    bench_map : BenchMap
        The map.
    n_waypoints : int
        Free waypoints.

    Returns
    -------
    PathEncoding
        Waypoints anywhere in the map, altitudes as the planner allows them.

    """
    from agwo_planner.bench.planning import search_encoding

    config = bench_map.config(encoding='free3d', n_waypoints=int(n_waypoints))
    return search_encoding(bench_map.env, bench_map.start, bench_map.goal, config)


def knot_cost(bench_map, n_waypoints, search_margin_m=None, n_samples=None, widen=False):
    """
    Return the planner's search cost over ``free3d`` decision vectors of ``bench_map``.

    Parameters
    ----------
    bench_map : BenchMap
        The map.
    n_waypoints : int
        Free waypoints.
    search_margin_m : float, optional
        Search clearance margin (default the map's ``search_margin_m``).
    n_samples : int, optional
        Samples per path (default the map's ``search_samples``).
    widen : bool or str
        False: the map's terrain.  True or ``'widened'``: nodes hold the highest of their
        3 x 3 neighbours.  ``'cells'``: :func:`cell_max_terrain`.  The bilinear surface of
        both lies above every cell's highest corner, the surface the dense verification
        checks, so the search cannot clip the corners of walls.

    Returns
    -------
    PathCost
        Cost with the map's weights, distances and limits.

    """
    c = bench_map.config()
    margin = c.search_margin_m if search_margin_m is None else float(search_margin_m)
    samples = c.search_samples if n_samples is None else int(n_samples)
    env = bench_map.env
    if widen == 'cells':
        env = dataclasses.replace(env, terrain=cell_max_terrain(env.terrain))
    elif widen:
        env = dataclasses.replace(env, terrain=dilated_terrain(env.terrain,
                                                               env.terrain.cell_size))
    return PathCost(env, knot_encoding(bench_map, n_waypoints), c.weights,
                    c.d_t_min, c.d_t_max, n_samples=samples,
                    search_margin_m=margin, limits=c.limits)


def cell_max_terrain(grid):
    """
    Return a grid of half the spacing whose bilinear surface bounds every cell's maximum.

    Fine node ``(a, b)`` sits at coarse position ``(a / 2, b / 2)`` and holds the highest
    corner of every coarse cell it touches (a cell centre: its cell; an edge or a node:
    the two or four cells around it).  Inside a coarse cell every fine node around a point
    holds at least that cell's highest corner, so the bilinear height does too; the excess
    reaches half a cell into the neighbours, half of what a 3 x 3 widening costs.

    Parameters
    ----------
    grid : Grid
        Terrain.

    Returns
    -------
    Grid
        Shape ``(2 ny - 1, 2 nx - 1)``, spacing ``dx / 2``, ``dy / 2``, same origin.

    """
    h = grid.heights
    cells = np.maximum(np.maximum(h[:-1, :-1], h[1:, :-1]), np.maximum(h[:-1, 1:], h[1:, 1:]))
    padded = np.pad(cells, 1, constant_values=-np.inf)
    a = np.arange(2 * h.shape[0] - 1)
    b = np.arange(2 * h.shape[1] - 1)
    rows = ((a - 1) // 2 + 1, a // 2 + 1)
    cols = ((b - 1) // 2 + 1, b // 2 + 1)
    fine = np.maximum.reduce([padded[np.ix_(r, c)] for r in rows for c in cols])
    return type(grid)(fine, grid.x0, grid.y0, 0.5 * grid.dx, 0.5 * grid.dy)


def evaluate_knots(bench_map, knots):
    """
    Verify the spline through ``knots`` densely and return its fitness.

    The fitness is the planner's: fuel + threat (eqs. 4-9) of the spline at the map's
    ``search_samples``, the value :func:`~agwo_planner.planning.planner.plan` reports
    as ``cost['total']``; it counts only if the dense verification passes.

    Parameters
    ----------
    bench_map : BenchMap
        The map.
    knots : array_like
        Spline knots ``(n + 2, 3)``: start, ``n`` waypoints, goal.

    Returns
    -------
    dict
        ``verified`` (bool), ``reason``, ``fitness``, ``fuel``, ``threat`` and
        ``length_m`` (of the dense path).

    Raises
    ------
    ValueError
        If the knots do not join the map's start and goal.

    """
    knots = np.asarray(knots, dtype=float)
    if knots.ndim != 2 or knots.shape[1] != 3 or len(knots) < 3:
        raise ValueError(f'knots must have shape (n + 2 >= 3, 3), got {knots.shape}')
    if not (np.allclose(knots[0], bench_map.start) and np.allclose(knots[-1], bench_map.goal)):
        raise ValueError(f'knots must run from the start to the goal of {bench_map.name}')
    c = bench_map.config()
    cost = knot_cost(bench_map, len(knots) - 2)
    parts = cost.breakdown(knots[1:-1].reshape(1, -1))[0]
    dense = sample_spline(knots, 0.5 * bench_map.env.terrain.cell_size)
    report = verify_path(bench_map.env, dense, d_t_min=c.d_t_min, limits=c.limits,
                         turn_vertices=knots)
    return {'verified': bool(report.ok), 'reason': report.reason,
            'fitness': float(parts[FUEL] + parts[THREAT]), 'fuel': float(parts[FUEL]),
            'threat': float(parts[THREAT]), 'length_m': float(report.length_m)}


#: The packaged best-known values (``scripts/best_known_maps.py``).
BEST_KNOWN_PATH = Path(__file__).resolve().parents[1] / 'data' / 'best_known.json'


def load_best_known(path=None):
    """
    Return the best-known document (``maps``: name -> record with ``fitness`` and ``knots``).

    Parameters
    ----------
    path : str or os.PathLike, optional
        A JSON file of ``scripts/best_known_maps.py`` (default the packaged one).

    Returns
    -------
    dict
        The document; ``{'maps': {}}`` when the packaged file is absent.

    Raises
    ------
    ValueError
        If a given file does not exist or is not such a document.

    """
    file = BEST_KNOWN_PATH if path is None else Path(path)
    if not file.is_file():
        if path is None:
            return {'maps': {}}
        raise ValueError(f'best-known file {str(file)!r} does not exist')
    doc = json.loads(file.read_text(encoding='utf-8'))
    if not isinstance(doc, dict) or not isinstance(doc.get('maps'), dict):
        raise ValueError(f'{file}: not a best-known document (no "maps" mapping)')
    return doc
