# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Planner facade: environment + start + goal + config -> verified :class:`PlanResult`.

The planner validates the request (fails fast on impossible start or goal),
runs the chosen optimizer on the vectorized path cost, then verifies the best
candidates densely (:mod:`agwo_planner.planning.verify`).  Only a verified path
is reported as a success; if the best candidates fail, one repair round with
denser search samples and a larger margin is tried within the budget, and
otherwise the failure is returned with its reason and location.
"""

from dataclasses import asdict, dataclass, field, fields
import functools
import math
import threading
import time
from typing import Optional

from agwo_planner.codes import Code
from agwo_planner.limits import (check_plan_request, check_planner_budget, MAX_BATCH_POINTS,
                                 MAX_PLAN_WORK, MAX_SEARCH_SAMPLES, plan_work,
                                 WORK_FREE_TIME_BUDGET_S)
from agwo_planner.optim.base import check_int, run, STATUS_CANCELLED
from agwo_planner.optim.registry import canonical_name, make_optimizer, REGISTRY
from agwo_planner.planning.cost import (CostWeights, FUEL, LENGTH, Limits, PathCost, PENALTY,
                                        route_buffer, route_samples, THREAT, TOTAL)
from agwo_planner.planning.encoding import (DEFAULT_WAYPOINTS, ENCODINGS, PathEncoding,
                                            sample_spline)
from agwo_planner.planning.route import DEFAULT_MAX_CELLS, find_routes, MAX_CELLS, NO_ROUTE
from agwo_planner.planning.verify import (CEILING, check_endpoint, INVALID_PATH, OK,
                                          verify_path)
import numpy as np

CANCELLED = Code.CANCELLED
TIMEOUT = Code.TIMEOUT
NO_VALID_PATH = Code.NO_VALID_PATH

#: Population initialisation: from the route stage's corridors, or none (the paper's method).
SEEDINGS = ('route', 'none')
#: Encodings a config may name; ``auto`` = ``stations``, or ``free3d`` for a route that turns back.
ENCODING_CHOICES = ('auto',) + ENCODINGS
#: Local polish of the best candidate; ``auto`` = ``cmaes`` with route seeding, else ``off``.
POLISHES = ('auto', 'cmaes', 'powell', 'off')
#: Local CMA-ES polish: initial step (share of the search box), candidates per cost call,
#: and the step (share of the box) below which it stops.
POLISH_SIGMA = 0.01
POLISH_POPSIZE = 24
POLISH_XTOL = 1e-6
#: Fewest and most waypoints the route's shape may ask for (``n_waypoints=None``).
MIN_ROUTE_WAYPOINTS = 4
MAX_ROUTE_WAYPOINTS = 32
#: Heading change along a route that earns one more waypoint, in degrees.
TURN_PER_WAYPOINT_DEG = 22.5
#: Stagnation stop of a route-seeded search: iterations, relative improvement.
STALL_ITER = 75
STALL_TOL = 1e-5
#: Share of ``max_iter`` that a route-seeded search runs before the polish.
SEEDED_ITER_SHARE = 0.2


@dataclass(frozen=True)
class PlannerConfig:
    """
    Every setting of a plan, as plain values (the ROS node and the CLI fill it).

    Attributes
    ----------
    algorithm : str
        Registered optimizer name (default ``agwo2r``, see Notes; the paper's is ``agwo3``).
    preset : str
        ``corrected`` (default) or ``paper`` for the GWO family.
    pop_size : int
        Population size (paper: 30).
    max_iter : int
        Iterations (paper: 500).
    seed : int, optional
        Seed of the optimizer; None draws one and reports it.
    time_budget_s : float, optional
        Wall-clock budget of the whole plan (search and verification).
    max_nfev : int, optional
        Evaluation budget.
    n_waypoints : int, optional
        Free waypoints of the encoding.  None (default): 8 without route seeding; with it,
        one per ``TURN_PER_WAYPOINT_DEG`` (22.5) degrees of heading change along the best
        route, clamped to [``MIN_ROUTE_WAYPOINTS``, ``MAX_ROUTE_WAYPOINTS``] = [4, 32]
        (the paper scenario gets 6).  A number is used as it is.
    encoding : str
        ``auto`` (default: ``stations``, unless route seeding finds a best route that
        turns back along the start-goal axis, e.g. around a wall: then ``free3d``, which
        can represent it), ``stations`` or ``free3d``.
    fuel_weight, threat_weight, fuel_per_km : float
        delta_f, delta_t and c1 of eqs. 4-5 (paper: 1, 10, 1 per km).
    d_t_min, d_t_max : float
        Distances of eq. 7 in metres (paper: 10, 300); d_t_min is the required clearance.
    max_climb_deg, max_turn_deg, max_agl_m, ceiling_m : float, optional
        Optional hard limits, checked by the cost and by the verification.
    search_samples : int
        Samples per path during the search (the dense check happens at verification).
        With route seeding, a route more than 1.25 times the straight line raises it in
        proportion to the route's length (at most 4x, within the limits), and the search
        checks the chords of samples further apart than its guard covers
        (:class:`~agwo_planner.planning.cost.PathCost` with ``cover``).
    search_margin_m : float
        Extra clearance required during the search.
    candidates_to_verify : int
        How many of the best distinct candidates are verified before giving up.
    repair_rounds : int
        Extra search rounds with denser samples if no candidate verifies.
    z_margin_m : float
        Waypoint altitudes range up to the highest terrain plus ``d_t_max`` plus this.
    seeding : str
        ``route`` (default): run the route stage (:mod:`agwo_planner.planning.route`) first;
        answer ``NO_ROUTE`` at once when the goal is cut off, else start ``seed_share`` of the
        population from its corridors (perturbed), the rest at random.  ``none``: the
        paper's unseeded method, bit for bit the planner before the route stage (use it,
        with ``encoding='auto'`` and ``polish='auto'``, to reproduce earlier results).
    n_routes : int
        Distinct corridors the route stage looks for (default 3).
    route_cells : int
        Largest number of coarse cells of the route stage (default 40 000, at most 1e6).
    seed_share : float
        Share of the population started from the corridors, in (0, 1] (default 0.5).
    polish : str
        ``auto`` (default: ``cmaes`` with route seeding, ``off`` without), ``cmaes`` (a
        local CMA-ES from the best candidate after the optimizer, on the same cost, 24
        candidates per cost call, within ``polish_nfev`` evaluations; it never returns a
        worse point), ``powell`` (scipy's bounded Powell, one candidate per call) or ``off``.
    polish_nfev : int
        Evaluation budget of the polish (counted in ``nfev``; default 2000).
    stall_iter : int
        Stagnation stop of a route-seeded search (ignored with ``seeding='none'``, which
        always runs ``max_iter``): from half its iterations on, the optimizer stops
        once its best objective improved by no more than ``stall_tol`` (relative) over the
        last ``stall_iter`` iterations (default 75); the polish then finishes.  0 turns the
        stop off.
    stall_tol : float
        Relative improvement that counts as progress for ``stall_iter`` (>= 0).
    seeded_iter_share : float
        Share of ``max_iter`` that a route-seeded search runs (its schedule spans these
        iterations), in (0, 1] (default 0.2: 100 of the paper's 500); the polish then
        refines its best.  The corridors already supply the basins, and the local polish
        gains more per evaluation than the pack's last iterations (see Notes).  Ignored
        with ``seeding='none'``; repair rounds keep ``max_iter // 4``.

    Notes
    -----
    Product default, chosen from ``scripts/bench_route_quality.py`` (20 seeds, paper
    budget): route seeding, ``agwo2r`` (corrected), the ``auto`` encoding, a route-shaped
    waypoint count, ``seeded_iter_share`` 0.2 of the iterations, then the ``cmaes`` polish
    (2000 evaluations).  Paper scenario median 21.1581 = 1.0005 x the best known 21.1475
    (seeds 100-119: 1.0005; agwo3 unseeded: 1.0344; the earlier default, the whole budget
    with the stall stop and a Powell polish: 1.0014), Christmas 1.0012 x 5.2885 (seeds
    100-119: 1.0010; unseeded agwo3: 1.1413); whole plan on the paper scenario about 0.6 x
    the time of the unseeded agwo3 (Christmas about 1.2-1.3: the route stage on its
    176 x 209 coarse cells takes most of the old plan's time).  ``agwo3`` and the
    ``paper`` presets stay selectable and unchanged; ``seeding='none'`` reproduces the
    planner before the route stage, and ``seeded_iter_share=1.0, polish='powell',
    polish_nfev=1000`` the earlier route-seeded default.

    """

    algorithm: str = 'agwo2r'
    preset: str = 'corrected'
    pop_size: int = 30
    max_iter: int = 500
    seed: Optional[int] = None
    time_budget_s: Optional[float] = None
    max_nfev: Optional[int] = None
    n_waypoints: Optional[int] = None
    encoding: str = 'auto'
    fuel_weight: float = 1.0
    threat_weight: float = 10.0
    fuel_per_km: float = 1.0
    d_t_min: float = 10.0
    d_t_max: float = 300.0
    max_climb_deg: Optional[float] = None
    max_turn_deg: Optional[float] = None
    max_agl_m: Optional[float] = None
    ceiling_m: Optional[float] = None
    search_samples: int = 64
    search_margin_m: float = 15.0
    candidates_to_verify: int = 8
    repair_rounds: int = 1
    z_margin_m: float = 200.0
    seeding: str = 'route'
    n_routes: int = 3
    route_cells: int = DEFAULT_MAX_CELLS
    seed_share: float = 0.5
    polish: str = 'auto'
    polish_nfev: int = 2000
    stall_iter: int = STALL_ITER
    stall_tol: float = STALL_TOL
    seeded_iter_share: float = SEEDED_ITER_SHARE

    def __post_init__(self):
        """Validate every field; raise ValueError naming the first bad one."""
        canonical_name(self.algorithm)
        if self.preset not in ('corrected', 'paper'):
            raise ValueError(f"preset must be 'corrected' or 'paper', got {self.preset!r}")
        if self.encoding not in ENCODING_CHOICES:
            raise ValueError(f'encoding must be one of {ENCODING_CHOICES}, got '
                             f'{self.encoding!r}')
        if self.seeding not in SEEDINGS:
            raise ValueError(f'seeding must be one of {SEEDINGS}, got {self.seeding!r}')
        if self.polish not in POLISHES:
            raise ValueError(f'polish must be one of {POLISHES}, got {self.polish!r}')
        check_int('n_routes', self.n_routes, 1)
        check_int('route_cells', self.route_cells, 1)
        if self.route_cells > MAX_CELLS:
            raise ValueError(f'route_cells must be <= {MAX_CELLS}, got {self.route_cells}')
        check_int('polish_nfev', self.polish_nfev, 1)
        check_int('stall_iter', self.stall_iter, 0)
        _check_number('stall_tol', self.stall_tol, minimum=0.0)
        _check_number('seeded_iter_share', self.seeded_iter_share, minimum=0.0, strict=True)
        if self.seeded_iter_share > 1.0:
            raise ValueError(f'seeded_iter_share must be <= 1, got {self.seeded_iter_share}')
        _check_number('seed_share', self.seed_share, minimum=0.0, strict=True)
        if self.seed_share > 1.0:
            raise ValueError(f'seed_share must be <= 1, got {self.seed_share}')
        check_int('pop_size', self.pop_size, 4)
        check_int('max_iter', self.max_iter, 1)
        if self.n_waypoints is not None:
            check_int('n_waypoints', self.n_waypoints, 1)
        check_int('search_samples', self.search_samples, 8)
        check_int('candidates_to_verify', self.candidates_to_verify, 1)
        check_int('repair_rounds', self.repair_rounds, 0)
        if self.seed is not None:
            check_int('seed', self.seed, 0)
        if self.max_nfev is not None:
            check_int('max_nfev', self.max_nfev, 1)
        for name in ('fuel_weight', 'threat_weight', 'fuel_per_km', 'd_t_min',
                     'search_margin_m', 'z_margin_m'):
            _check_number(name, getattr(self, name), minimum=0.0)
        _check_number('d_t_max', self.d_t_max, minimum=0.0)
        if not self.d_t_max > self.d_t_min:
            raise ValueError(f'd_t_max must be > d_t_min, got d_t_max {self.d_t_max} and '
                             f'd_t_min {self.d_t_min}')
        for name in ('time_budget_s', 'max_agl_m', 'ceiling_m'):
            value = getattr(self, name)
            if value is not None:
                _check_number(name, value, minimum=0.0, strict=True)
        for name in ('max_climb_deg', 'max_turn_deg'):
            value = getattr(self, name)
            if value is not None:
                _check_number(name, value, minimum=0.0, strict=True)
                if value > 180.0:
                    raise ValueError(f'{name} must be <= 180 degrees, got {value}')
        check_planner_budget(self)          # the stated limits of agwo_planner.limits

    @property
    def resolved_encoding(self):
        """Return the encoding without a route (``auto`` = ``stations``)."""
        return 'stations' if self.encoding == 'auto' else self.encoding

    @property
    def limits(self):
        """Return the optional limits as a :class:`Limits`."""
        return Limits(self.max_climb_deg, self.max_turn_deg, self.max_agl_m, self.ceiling_m)

    @property
    def weights(self):
        """Return the cost weights as :class:`CostWeights`."""
        return CostWeights(self.fuel_weight, self.threat_weight, self.fuel_per_km)

    @classmethod
    def from_dict(cls, options):
        """
        Build a config from a mapping, rejecting unknown keys.

        Parameters
        ----------
        options : Mapping
            Field values; None values are dropped (keep the default).

        Returns
        -------
        PlannerConfig
            The config.

        Raises
        ------
        ValueError
            On an unknown key or an invalid value.

        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f'unknown planner option(s) {unknown}; allowed: {sorted(known)}')
        return cls(**{k: v for k, v in options.items() if v is not None})

    def replace(self, **changes):
        """Return a copy with ``changes`` applied (validated)."""
        return type(self)(**{**asdict(self), **changes})


def _check_number(name, value, minimum=None, strict=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f'{name} must be a number, got {value!r}')
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value}')
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ValueError(f'{name} must be {">" if strict else ">="} {minimum}, got {value}')


@dataclass(frozen=True)
class PlanResult:
    """
    Outcome of a plan.

    Attributes
    ----------
    success : bool
        True only when the returned path passed the dense verification.
    code : str
        ``OK`` or a failure code (``START_OCCUPIED``, ``TERRAIN_CLEARANCE``, ``CANCELLED`` ...).
    reason : str
        Human-readable explanation of a failure ('' on success).
    where : tuple, optional
        Location of the failure, if any.
    path : numpy.ndarray
        Dense smoothed path, shape ``(m, 3)`` (empty when no search ran).
    waypoints : numpy.ndarray
        Spline knots: start, waypoints, goal, shape ``(n + 2, 3)``.
    cost : dict
        ``total`` = ``fuel`` + ``threat``, the fitness of eqs. 4-9 of the returned path;
        ``penalty`` and ``objective`` (total + penalty) are what the search saw, with its
        conservative clearance guard (a verified path may still carry a search penalty).
    length_m : float
        3-D length of the dense path.
    min_clearance_m : float
        Smallest clearance above the terrain cells under the path.
    nit, nfev : int
        Iterations and evaluations spent (all rounds).
    runtime_s : float
        Wall-clock time of the plan.
    algorithm, preset : str
        Optimizer used.
    seed : int
        Seed used (drawn and reported when none was given).
    history : numpy.ndarray
        Best-so-far objective per iteration (the convergence curve of Fig. 9).
    verification : dict
        Statistics of the dense check (samples, spacing, climb and turn maxima).
    polish_nfev : int
        Evaluations of the polish (included in ``nfev``; 0 without a polish).
    route : dict
        Statistics of the route stage (empty when ``seeding='none'``): corridors found,
        their lengths, the coarse cell size and grid shape, and its run time.

    """

    success: bool
    code: str
    reason: str
    where: Optional[tuple] = None
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    cost: dict = field(default_factory=dict)
    length_m: float = math.nan
    min_clearance_m: float = math.nan
    nit: int = 0
    nfev: int = 0
    runtime_s: float = 0.0
    algorithm: str = ''
    preset: str = ''
    seed: Optional[int] = None
    history: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    verification: dict = field(default_factory=dict)
    route: dict = field(default_factory=dict)
    polish_nfev: int = 0

    def to_dict(self, include_path=True):
        """
        Return a JSON-ready dict (the ``agwo plan --json`` format).

        Parameters
        ----------
        include_path : bool
            Whether to include the dense path and the convergence curve.

        Returns
        -------
        dict
            Plain Python values only.

        """
        def number(v):
            return None if v is None or not math.isfinite(v) else float(v)

        out = {
            'success': bool(self.success), 'code': str(self.code),
            'cost': {k: number(v) for k, v in self.cost.items()},
            'length_m': number(self.length_m), 'min_clearance_m': number(self.min_clearance_m),
            'waypoints': np.asarray(self.waypoints).tolist(),
            'runtime_s': float(self.runtime_s), 'nit': int(self.nit), 'nfev': int(self.nfev),
            'algorithm': self.algorithm, 'preset': self.preset, 'seed': self.seed,
            'verification': self.verification, 'polish_nfev': int(self.polish_nfev),
        }
        if self.route:
            out['route'] = self.route
        if not self.success:
            out['reason'] = self.reason
            out['where'] = None if self.where is None else [float(v) for v in self.where]
        if include_path:
            out['path'] = np.asarray(self.path).tolist()
            out['history'] = [number(v) for v in np.asarray(self.history)]
        return out


def _failed(code, reason, where=None, t0=None, **kwargs):
    runtime = 0.0 if t0 is None else time.perf_counter() - t0
    return PlanResult(False, code, reason, where, runtime_s=runtime, **kwargs)


class _Archive:
    """Keep the best distinct decision vectors seen during a run (for verification)."""

    def __init__(self, size):
        self.size = size
        self.x = np.zeros((0, 0))
        self.f = np.zeros(0)

    def add(self, X, f):
        X = np.asarray(X)
        if self.x.size == 0:
            self.x = np.zeros((0, X.shape[1]))
        if len(self.f) == self.size:
            better = f < self.f[-1]
            if not better.any():
                return
            X, f = X[better], f[better]
        allx = np.vstack([self.x, X])
        allf = np.concatenate([self.f, f])
        finite = np.isfinite(allf)
        allx, allf = allx[finite], allf[finite]
        # distinct candidates: equal costs come from equal paths (e.g. wolves clipped to
        # the same corner of the box), so the first of each cost value is kept
        _, first = np.unique(allf, return_index=True)
        keep = first[:self.size]
        self.x, self.f = allx[keep], allf[keep]


def plan(env, start, goal, config=PlannerConfig(), *, stop_event=None, warm_start=None,
         callback=None, init_pop=None):
    """
    Plan a verified 3D path from ``start`` to ``goal``.

    Parameters
    ----------
    env : Environment
        Terrain, cones and no-fly zones.
    start, goal : array_like
        ``(x, y, z)`` in map metres (absolute altitude).
    config : PlannerConfig
        Settings.
    stop_event : threading.Event, optional
        Set it to cancel the plan at the next iteration.
    warm_start : array_like, optional
        A previous path ``(m, 3)`` to seed the population (replanning).
    callback : callable, optional
        ``callback(intermediate OptimizeResult)`` after every iteration; True stops.
    init_pop : array_like, optional
        Initial population ``(pop_size, n_dim)`` (to compare algorithms from one start).
        It implies ``seeding='none'`` (and the unseeded ``auto`` encoding, waypoint count
        and polish), so that its rows mean what the caller's encoding says.

    Returns
    -------
    PlanResult
        ``success`` is True only for a path that passed verification.

    Raises
    ------
    ValueError
        If ``config`` is not a :class:`PlannerConfig`, or the request exceeds a stated
        limit (:func:`agwo_planner.limits.check_plan_request`: grid, threats, search work
        with this map's threats, verification samples), checked before any work starts.

    """
    t0 = time.perf_counter()
    if not isinstance(config, PlannerConfig):
        raise ValueError(f'config must be a PlannerConfig, got {type(config).__name__}')
    if stop_event is not None and not hasattr(stop_event, 'is_set'):
        raise ValueError('stop_event must be a threading.Event')
    stop_event = stop_event if stop_event is not None else threading.Event()
    algorithm = canonical_name(config.algorithm)
    seed = config.seed if config.seed is not None else int(
        np.random.SeedSequence().generate_state(1)[0])
    base = {'algorithm': algorithm, 'preset': config.preset, 'seed': seed}

    for role, point in (('start', start), ('goal', goal)):
        failure = check_endpoint(env, point, config.d_t_min, role)
        if failure is not None:
            return _failed(failure.code, failure.reason, failure.where, t0, **base)
        if config.ceiling_m is not None and float(point[2]) > config.ceiling_m:
            # fail fast: no path can start or end above the ceiling
            return _failed(CEILING, f'{role} altitude {float(point[2]):.1f} m exceeds the '
                           f'ceiling {config.ceiling_m:.1f} m', tuple(float(v) for v in point),
                           t0, **base)
    start = np.asarray(start, dtype=float).reshape(3)
    goal = np.asarray(goal, dtype=float).reshape(3)
    check_plan_request(env, start, goal, config)     # every caller: CLI, nodes, library
    if math.hypot(*(goal[:2] - start[:2])) < env.terrain.cell_size:
        return _failed(INVALID_PATH, 'start and goal are less than one terrain cell apart '
                       'horizontally; nothing to plan', None, t0, **base)

    heights = env.terrain.heights
    z_low = float(heights.min()) + config.d_t_min
    z_high = max(float(heights.max()) + config.d_t_max + config.z_margin_m, start[2], goal[2])
    if config.ceiling_m is not None:
        z_high = min(z_high, config.ceiling_m)
        if z_high <= z_low:
            return _failed(NO_VALID_PATH, f'ceiling_m {config.ceiling_m} m leaves no altitude '
                           f'above the lowest terrain plus d_t_min ({z_low:.1f} m)', None, t0,
                           **base)
    route, route_stats = None, {}
    # a given initial population fixes the encoding and the start: no route seeding then
    seeded = config.seeding == 'route' and init_pop is None
    if seeded:
        # route stage: corridors on a coarse grid, or NO_ROUTE in milliseconds
        route = find_routes(env, start, goal, top_m=z_high, d_t_min=config.d_t_min,
                            d_t_max=config.d_t_max, margin_m=config.search_margin_m,
                            weights=config.weights, n_routes=config.n_routes,
                            max_cells=config.route_cells,
                            buffer_m=route_buffer(env.terrain, start, goal,
                                                  config.search_samples))
        route_stats = _route_stats(route)
        base['route'] = route_stats
        if not route.ok:
            return _failed(NO_ROUTE, route.reason, route.where, t0, **base)
    n_waypoints = config.n_waypoints
    if n_waypoints is None:
        n_waypoints = DEFAULT_WAYPOINTS if route is None else route_waypoints(
            route.routes[0], MIN_ROUTE_WAYPOINTS, 3.0 * max(route.cell_m))
    kind = config.resolved_encoding
    if route is not None and config.encoding == 'auto':
        kind = 'stations' if _monotone(route.routes[0], start, goal) else 'free3d'
    encoding = PathEncoding.build(kind, start, goal, n_waypoints, env.extent,
                                  (z_low, z_high), margin=0.0)
    rng = np.random.default_rng(seed)
    x0 = None
    if warm_start is not None:
        x0 = encoding.encode(warm_start)
    if route is not None:
        x0 = _route_seeds(encoding, route.routes, x0, config, rng)

    nit = nfev = polish_nfev = 0
    history = []
    archive = _Archive(config.candidates_to_verify)
    samples, margin = config.search_samples, config.search_margin_m
    guard_length = None
    if seeded:
        # a long route gets samples (and a guard) sized for its length, not the straight line
        samples, guard_length = _route_sampling(config, route, env, start, goal)
    report = None
    max_guard = None
    rounds = 1 + config.repair_rounds
    for round_index in range(rounds):
        # seeded: at least one cell of guard, covering the whole radius and every chord of
        # a candidate longer than the guard was sized for (unseeded: as before, bit for bit)
        search_cost = functools.partial(
            PathCost, env, encoding, config.weights, config.d_t_min, config.d_t_max,
            n_samples=samples, search_margin_m=margin, limits=config.limits,
            min_guard_m=env.terrain.cell_size if seeded else 0.0, length_m=guard_length,
            cover=seeded)
        cost = search_cost(max_guard_m=max_guard)
        if seeded and round_index == 0 and not cost.polyline_clear(route.routes[0]):
            # the best corridor is narrower than the guard (one cell wide): guard each
            # sample's own cell only, with chords checked every half cell
            max_guard = 0.0
            cost = search_cost(max_guard_m=max_guard)
        remaining = None
        if config.time_budget_s is not None:
            remaining = config.time_budget_s - (time.perf_counter() - t0)
            if remaining <= 0:
                break
        iters = config.max_iter if round_index == 0 else max(1, config.max_iter // 4)
        if seeded and round_index == 0:
            # the corridors supply the basins: a short refinement, then the polish
            iters = max(1, math.ceil(config.seeded_iter_share * config.max_iter))
        seeds = x0 if round_index == 0 else (archive.x[:config.pop_size]
                                             if len(archive.x) else None)
        opt = make_optimizer(algorithm, encoding.bounds, pop_size=config.pop_size,
                             max_iter=iters, rng=rng, x0=seeds,
                             init_pop=init_pop if round_index == 0 else None,
                             **({'preset': config.preset}
                                if REGISTRY[algorithm].has_presets else {}))
        round_archive = _Archive(config.candidates_to_verify)

        def evaluate(X, cost=cost, round_archive=round_archive):
            f = cost(X)
            round_archive.add(X, f)
            return f

        budget_nfev = None if config.max_nfev is None else max(1, config.max_nfev - nfev)
        watch = callback
        if seeded and config.stall_iter > 0:
            watch = _stall_stop(config.stall_iter, config.stall_tol, iters // 2, callback)
        result = run(opt, evaluate, max_nfev=budget_nfev, time_budget=remaining,
                     callback=watch, stop_event=stop_event)
        nit += result.nit
        nfev += result.nfev
        history.extend(result.history.tolist())
        if result.status == STATUS_CANCELLED:
            return _failed(CANCELLED, 'plan cancelled', None, t0, nit=nit, nfev=nfev,
                           history=np.array(history), **base)
        archive = round_archive
        candidates = archive.x
        method = 'cmaes' if config.polish == 'auto' else config.polish
        if (config.polish != 'off' and (seeded or config.polish != 'auto')
                and len(archive.x)):
            budget = config.polish_nfev
            if config.max_nfev is not None:
                budget = min(budget, config.max_nfev - nfev)
            if budget > 0 and not _spent(config.time_budget_s, t0):
                x_polished, f_polished, used = polish(cost, archive.x[0], budget,
                                                      method=method, rng=rng)
                nfev += used
                polish_nfev += used
                if f_polished < archive.f[0]:
                    candidates = np.vstack([x_polished[None], archive.x])
        best = None
        out_of_time = False
        for k, x in enumerate(candidates):
            # the budget covers verification too: after the first candidate, stop checking
            # more once it is spent (or the plan is cancelled); nothing unverified is returned
            if k and (stop_event.is_set() or _spent(config.time_budget_s, t0)):
                out_of_time = not stop_event.is_set()
                break
            knots = encoding.decode(x[None])[0]
            dense = sample_spline(knots, 0.5 * env.terrain.cell_size)
            report = verify_path(env, dense, d_t_min=config.d_t_min, limits=config.limits,
                                 turn_vertices=knots)
            if report.ok:
                best = (x, knots, dense, report)
                break
        if best is not None:
            x, knots, dense, report = best
            parts = [float(v) for v in cost.breakdown(x[None])[0]]     # plain floats
            return PlanResult(
                True, OK, '', None, dense, knots,
                {'total': parts[FUEL] + parts[THREAT], 'fuel': parts[FUEL],
                 'threat': parts[THREAT], 'penalty': parts[PENALTY],
                 'objective': parts[TOTAL], 'search_length_m': parts[LENGTH]},
                float(report.length_m), float(report.min_clearance_m), nit, nfev,
                time.perf_counter() - t0, history=np.array(history),
                verification=_verification_stats(report, round_index),
                polish_nfev=polish_nfev, **base)
        if out_of_time:
            return _failed(TIMEOUT, f'time budget of {config.time_budget_s} s exhausted while '
                           f'verifying candidates ({k} of {len(candidates)} checked, none '
                           f'safe; the last: {report.reason})', report.where, t0, nit=nit,
                           nfev=nfev, history=np.array(history),
                           min_clearance_m=report.min_clearance_m,
                           verification=_verification_stats(report, round_index), **base)
        samples, margin = samples * 2, margin * 2 + config.d_t_min
        if stop_event.is_set():
            return _failed(CANCELLED, 'plan cancelled', None, t0, nit=nit, nfev=nfev,
                           history=np.array(history), **base)

    if report is None:
        return _failed(TIMEOUT, f'time budget of {config.time_budget_s} s exhausted before a '
                       'candidate could be verified', None, t0, nit=nit, nfev=nfev,
                       history=np.array(history), **base)
    return _failed(report.code, f'no safe path found: the best candidate fails verification: '
                   f'{report.reason}', report.where, t0, nit=nit, nfev=nfev,
                   history=np.array(history), min_clearance_m=report.min_clearance_m,
                   verification=_verification_stats(report, rounds - 1), **base)


def _spent(budget_s, t0):
    """Return True when a time budget (None: no budget) started at ``t0`` is spent."""
    return budget_s is not None and time.perf_counter() - t0 >= budget_s


def _stall_stop(k, tol, min_nit, callback):
    """Return a run callback that stops once the best improved <= tol (relative) in k steps."""
    def watch(intermediate):
        stop = callback(intermediate) if callback is not None else False
        h = intermediate.history
        if len(h) > k and len(h) >= min_nit and h[-k - 1] - h[-1] <= tol * abs(h[-1]):
            return True
        return stop
    return watch


def _route_sampling(config, route, env, start, goal):
    """
    Return the search samples and the guard length of a route-seeded plan.

    :func:`~agwo_planner.planning.cost.route_samples` of the best route, capped so that
    the search stays within the stated limits of :mod:`agwo_planner.limits` (samples,
    batch points and, without a short time budget, search work) that ``config`` itself
    met; a capped count keeps the route's guard length, so its guard grows instead.
    """
    samples, length = route_samples(env.terrain, start, goal, config.search_samples,
                                    route.lengths[0])
    if samples > config.search_samples:
        n_threats = len(env.cones) + len(env.no_fly)
        cap = min(MAX_SEARCH_SAMPLES, MAX_BATCH_POINTS // config.pop_size)
        if config.time_budget_s is None or config.time_budget_s > WORK_FREE_TIME_BUDGET_S:
            per_sample = plan_work(config, n_threats) / config.search_samples
            cap = min(cap, int(MAX_PLAN_WORK / per_sample))
        samples = max(config.search_samples, min(samples, cap))
    return samples, length


def _route_stats(route):
    return {'code': str(route.code), 'n_routes': len(route.routes),
            'lengths_m': [float(v) for v in route.lengths],
            'cell_m': [float(v) for v in route.cell_m], 'shape': [int(v) for v in route.shape],
            'runtime_s': float(route.runtime_s)}


def route_waypoints(route, n_min, spacing):
    """
    Return the number of waypoints a route's shape asks for.

    One waypoint per ``TURN_PER_WAYPOINT_DEG`` of horizontal heading change along the
    route (resampled every ``spacing`` metres, which irons out the 45-degree steps of the
    grid), at most :data:`MAX_ROUTE_WAYPOINTS`, at least ``n_min``.

    Parameters
    ----------
    route : numpy.ndarray
        Route polyline, shape ``(m, 3)``.
    n_min : int
        Least number of waypoints.
    spacing : float
        Resampling distance in metres (> 0).

    Returns
    -------
    int
        The number of waypoints.

    """
    xy = np.asarray(route, dtype=float)[:, :2]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    n = max(3, int(arc[-1] / spacing) + 1)
    s = np.linspace(0.0, arc[-1], n)
    pts = np.column_stack([np.interp(s, arc, xy[:, 0]), np.interp(s, arc, xy[:, 1])])
    heading = np.unwrap(np.arctan2(*np.diff(pts, axis=0).T[::-1]))
    turn = float(np.degrees(np.abs(np.diff(heading)).sum()))
    wanted = min(MAX_ROUTE_WAYPOINTS, int(math.ceil(turn / TURN_PER_WAYPOINT_DEG)))
    return max(int(n_min), wanted)


def _monotone(route, start, goal):
    """Return True when a route advances along the start-goal axis at every vertex."""
    axis = goal[:2] - start[:2]
    s = (np.asarray(route)[:, :2] - start[:2]) @ axis / (axis @ axis)
    return bool(np.all(np.diff(s) > 0.0))


def _route_seeds(encoding, routes, x0, config, rng):
    """Return the seeded rows: warm start, each corridor, then perturbed corridors."""
    rows = [] if x0 is None else [np.atleast_2d(x0)]
    rows.append(np.array([encoding.encode(r) for r in routes]))
    seeds = np.vstack(rows)
    share = int(round(config.seed_share * config.pop_size))
    n_seed = max(len(seeds), min(config.pop_size, share))
    lower, upper = encoding.bounds[:, 0], encoding.bounds[:, 1]
    if n_seed > len(seeds):
        # perturbed copies of the corridors: 2 % of the box per coordinate
        base = np.resize(np.arange(len(seeds) - len(routes), len(seeds)), n_seed - len(seeds))
        noise = rng.normal(0.0, 0.02, (len(base), encoding.n_dim)) * (upper - lower)
        seeds = np.vstack([seeds, np.clip(seeds[base] + noise, lower, upper)])
    return seeds[:config.pop_size]


def polish(cost, x, max_nfev, *, method='cmaes', rng=None):
    """
    Polish a decision vector on the same cost: a local CMA-ES in batches, or scipy's Powell.

    Both work in unit-cube coordinates of the search box (one step size and one tolerance
    for metres of any magnitude).  ``cmaes`` (the default) evaluates
    :data:`POLISH_POPSIZE` candidates per call of the vectorized cost and returns the best
    point it evaluated, so never a worse one than ``x``; ``powell`` (scipy's bounded Powell)
    evaluates one row per call and may return a point worse than ``x`` (its bounded line
    searches need not sample the current point), which the planner then ignores.

    Parameters
    ----------
    cost : PathCost
        The vectorized cost.
    x : numpy.ndarray
        Start, shape ``(n_dim,)``.
    max_nfev : int
        Evaluation budget (>= 1), never exceeded.
    method : str
        ``cmaes`` or ``powell``.
    rng : numpy.random.Generator, optional
        Source of the CMA-ES samples (the planner passes its seeded generator).

    Returns
    -------
    tuple
        ``(x, f, nfev)``: the best vector found, its cost and the evaluations used.

    Raises
    ------
    ValueError
        On an unknown method or a budget below 1.

    """
    check_int('max_nfev', max_nfev, 1)
    bounds = cost.encoding.bounds
    lower, width = bounds[:, 0], np.maximum(bounds[:, 1] - bounds[:, 0], 1e-12)
    if method == 'cmaes':
        u, f, used = _local_cmaes(lambda U: cost(lower + U * width), (x - lower) / width,
                                  int(max_nfev), np.random.default_rng(rng))
        return lower + u * width, f, used
    if method != 'powell':
        raise ValueError(f"method must be 'cmaes' or 'powell', got {method!r}")
    from scipy.optimize import minimize

    count = [0]

    def scaled(u):
        count[0] += 1
        return float(cost((lower + u * width)[None])[0])

    res = minimize(scaled, (x - lower) / width, method='Powell',
                   bounds=[(0.0, 1.0)] * len(x),
                   options={'maxfev': int(max_nfev), 'xtol': 1e-4, 'ftol': 1e-6})
    return lower + np.clip(res.x, 0.0, 1.0) * width, float(res.fun), count[0]


def _local_cmaes(fun, u0, max_nfev, rng, sigma0=POLISH_SIGMA, popsize=POLISH_POPSIZE,
                 xtol=POLISH_XTOL):
    """
    Minimise ``fun`` near ``u0`` in the unit cube with a (mu/mu_w, lambda)-CMA-ES.

    Hansen, The CMA Evolution Strategy: A Tutorial (arXiv:1604.00772), with its default
    parameters (Table 1) for ``popsize`` = lambda.  Samples are drawn as ``m + sigma A z``
    with ``A`` the Cholesky factor of ``C`` (the same distribution as ``B D z``), and the
    step-size path accumulates ``z`` (``A^-1 y``) in place of ``C^-1/2 y``, as Cholesky
    variants of the method do: a Cholesky factorisation costs microseconds where an
    eigendecomposition of 24 or more dimensions can take milliseconds in a multi-threaded
    BLAS on a busy machine.  Samples are clipped to the cube (the clipped points are
    evaluated and enter the update).  One call of ``fun`` per generation:
    ``fun(U (k, n)) -> (k,)``.  Returns ``(u, f, nfev)`` of the best point evaluated,
    ``u0`` included; stops when the budget is spent or every coordinate's step is below
    ``xtol``.

    Why not pycma (``cma``, used by the benchmarks): measured on the paper path (2000
    evaluations, 24 per generation, 2026-12-16, load 1.4), pycma's ask/tell loop took
    158-163 ms where this one takes 13-15 ms for the same cost calls and a fitness within
    0.005 of it, and ``import cma`` takes 1.1-1.4 s, more than a whole plan's cold start.
    """
    n = len(u0)
    f_best = float(fun(u0[None])[0])
    u_best, used = u0.copy(), 1
    lam = max(int(popsize), 4 + int(3 * math.log(n)))
    mu = lam // 2
    w = math.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    w /= w.sum()                                                      # recombination weights
    mueff = 1.0 / float(w @ w)
    cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
    cs = (mueff + 2) / (n + mueff + 5)
    c1 = 2 / ((n + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    damps = 1 + 2 * max(0.0, math.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))     # E||N(0, I)||
    m, sigma = u0.astype(float).copy(), float(sigma0)
    C, A = np.eye(n), np.eye(n)
    pc, ps = np.zeros(n), np.zeros(n)
    decay = 1.0
    while used < max_nfev and sigma * math.sqrt(float(C.diagonal().max())) > xtol:
        k = min(lam, max_nfev - used)
        Z = rng.standard_normal((k, n))
        U = np.clip(m + sigma * (Z @ A.T), 0.0, 1.0)                 # m + sigma A z
        F = np.asarray(fun(U), dtype=float)
        used += k
        order = np.argsort(F)
        if F[order[0]] < f_best:
            f_best, u_best = float(F[order[0]]), U[order[0]].copy()
        if k < lam:                                                   # the budget's last batch
            break
        sel = order[:mu]
        Y = (U[sel] - m) / sigma
        y_w = w @ Y
        m = m + sigma * y_w                                           # mean update
        ps = (1 - cs) * ps + math.sqrt(cs * (2 - cs) * mueff) * (w @ Z[sel])
        decay *= (1 - cs) ** 2
        norm_ps = math.sqrt(float(ps @ ps))
        h_sigma = norm_ps / math.sqrt(1 - decay) < (1.4 + 2 / (n + 1)) * chi_n
        pc = (1 - cc) * pc + (math.sqrt(cc * (2 - cc) * mueff) * y_w if h_sigma else 0.0)
        C *= 1 - c1 - cmu + (0.0 if h_sigma else c1 * cc * (2 - cc))
        C += c1 * np.outer(pc, pc) + cmu * (Y.T * w) @ Y            # rank-one and rank-mu
        sigma *= math.exp(cs / damps * (norm_ps / chi_n - 1))         # step-size control
        try:
            A = np.linalg.cholesky(C)
        except np.linalg.LinAlgError:                                 # rounding: keep the last
            pass
    return u_best, f_best, used


def _verification_stats(report, round_index):
    return {'samples': report.n_samples, 'spacing_m': report.spacing_m,
            'max_climb_deg': report.max_climb_deg, 'max_turn_deg': report.max_turn_deg,
            'min_clearance_m': report.min_clearance_m, 'repair_rounds_used': round_index}
