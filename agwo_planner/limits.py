# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Stated limits on every input, checked before any work starts.

Each limit keeps one plan within about 2 GiB of memory and about 60 s on one core
of a small 2-core machine (measured with ``scripts/fuzz_inputs.py``).  A value over
a limit is refused with a ``ValueError`` that names the value and the limit; nothing
is resampled or truncated silently.

=========================  ===================  ======================================
quantity                   limit                checked by
=========================  ===================  ======================================
grid cells (any terrain)   4096 x 4096 (16.8 M) :func:`check_grid_cells`: synthetic/flat
                                                from size and cell, rasters from the
                                                file's metadata before reading, and the
                                                resampled grid before it is allocated
coordinates, extents       |v| <= 1e7 m         scenario numbers, raster extents
raster cells               >= 1 mm              raster metadata
terrain smoothing          nodes x kernel       :func:`check_smoothing` (synthetic
                           <= 4e9               terrain, ``feature_m`` / ``cell``)
peaks, cones, no-fly       1000 each            :func:`check_count`
peaks x grid cells         <= 2.5e8              :func:`check_threat_fusion` (eq. 2-3)
scenario file              1 MiB, depth 32,     ``env.scenario`` (YAML aliases refused)
                           no aliases
text fields                4096 characters      ``env.scenario``
pop_size                   4 .. 5000            :func:`check_planner_budget`
max_iter                   1 .. 1e7             (from ``PlannerConfig.__post_init__``)
n_waypoints                1 .. 100
search_samples             8 .. 4096
pop_size x search_samples  <= 2 M               (memory of one batch of paths)
search work                <= 5e7               pop x iter x samples x repair factor
                                                x threat factor (:func:`plan_work`),
                                                unless time_budget_s <= 60 s bounds it
candidates_to_verify       <= 100
repair_rounds              <= 5
max_nfev                   <= 1e8
time_budget_s              <= 3600 s
seed                       0 .. 2**63 - 1
Path poses                 100 000              :func:`pose_spacing`, the cap of
                                                ``planning.encoding.sample_spline``
verification samples       5 M                  :func:`check_plan_request`: the longest
                                                path the encoding allows, at half a cell
mission items              65 535               :func:`check_mission_items` (the
                                                MAVLink ``MISSION_COUNT`` field)
=========================  ===================  ======================================

:func:`agwo_planner.planning.planner.plan` calls :func:`check_plan_request` before any
work (so the CLI, the nodes and library callers alike; the planner node reports a refusal
as ``INVALID_PARAMETERS`` with the limit's message) and the nodes get a Path
of at most :data:`MAX_PATH_POSES` poses from the planner (``sample_spline`` widens
its spacing to stay under the cap; the verification still checks the legs between
poses at half a terrain cell).
"""

import math
import reprlib

#: Largest number of grid nodes of any terrain (float64: 128 MB per copy).
MAX_GRID_CELLS = 4096 * 4096
#: Largest absolute coordinate, extent or height in metres (10 000 km).
MAX_ABS_M = 1.0e7
#: Smallest raster cell in metres.
MIN_CELL_M = 0.001
#: Largest nodes x Gaussian-kernel width of the synthetic terrain filter.
MAX_SMOOTHING_WORK = 4.0e9
#: Largest number of peaks, of cones and of no-fly zones (each).
MAX_THREATS = 1000
#: Largest peaks x grid cells (every peak is evaluated on every cell, eq. 2).
MAX_THREAT_CELL_WORK = 2.5e8
#: Largest scenario file in bytes.
MAX_SCENARIO_BYTES = 1 << 20
#: Deepest nesting of YAML collections in a scenario file.
MAX_YAML_DEPTH = 32
#: Longest text field (names, paths, descriptions) in characters.
MAX_TEXT_CHARS = 4096
#: Population size range.
MAX_POP_SIZE = 5000
#: Iterations.
MAX_ITER = 10_000_000
#: Free waypoints of the encoding.
MAX_WAYPOINTS = 100
#: Search samples per path.
MAX_SEARCH_SAMPLES = 4096
#: Population x search samples (points held at once: 2 M x 3 float64 = 48 MB).
MAX_BATCH_POINTS = 2_000_000
#: Estimated search work (see :func:`plan_work`); about 25 s at the measured rate.
MAX_PLAN_WORK = 5.0e7
#: A time budget up to this many seconds bounds the run instead of :data:`MAX_PLAN_WORK`.
WORK_FREE_TIME_BUDGET_S = 60.0
#: Candidates verified per round.
MAX_CANDIDATES = 100
#: Repair rounds.
MAX_REPAIR_ROUNDS = 5
#: Evaluation budget.
MAX_NFEV = 100_000_000
#: Wall-clock budget in seconds.
MAX_TIME_BUDGET_S = 3600.0
#: Largest seed.
MAX_SEED = 2 ** 63 - 1
#: Poses of a returned or published path.
MAX_PATH_POSES = 100_000
#: Samples of the dense verification (half a cell apart) of the longest possible path.
MAX_VERIFY_SAMPLES = 5_000_000
#: Mission items (MAVLink's MISSION_COUNT is a uint16).
MAX_MISSION_ITEMS = 65_535
#: Characters of a value quoted in an error message.
MAX_SHOWN_CHARS = 160

_SHOW = reprlib.Repr()
_SHOW.maxstring = MAX_SHOWN_CHARS
_SHOW.maxother = MAX_SHOWN_CHARS
_SHOW.maxlong = 40
_SHOW.maxlist = _SHOW.maxtuple = _SHOW.maxdict = _SHOW.maxset = 6
_SHOW.maxlevel = 3


def shown(value):
    """
    Return a short ``repr`` of ``value`` for an error message (bounded work and length).

    Parameters
    ----------
    value : object
        Any value, however large or deeply nested.

    Returns
    -------
    str
        At most about twice :data:`MAX_SHOWN_CHARS` characters, ``...`` where cut.

    """
    text = _SHOW.repr(value)
    if len(text) > 2 * MAX_SHOWN_CHARS:
        text = text[:2 * MAX_SHOWN_CHARS] + '...'
    return text


def check_count(name, count, limit=MAX_THREATS):
    """
    Raise ValueError when ``count`` items of ``name`` exceed ``limit``.

    Parameters
    ----------
    name : str
        What is counted (for the message).
    count : int
        How many there are.
    limit : int
        Most allowed.

    Raises
    ------
    ValueError
        If ``count > limit``.

    """
    if count > limit:
        raise ValueError(f'{name} has {count} entries, at most {limit} are allowed')


def check_grid_cells(rows, cols, what='the grid', hint=''):
    """
    Raise ValueError when a ``rows x cols`` grid exceeds :data:`MAX_GRID_CELLS`.

    Parameters
    ----------
    rows, cols : int or float
        Grid shape (floats allowed, so an overflowing size is caught before ``int()``).
    what : str
        What the grid is (for the message).
    hint : str
        What the user can do about it, appended to the message.

    Raises
    ------
    ValueError
        If the grid has more than :data:`MAX_GRID_CELLS` cells.

    """
    cells = rows * cols
    if not cells <= MAX_GRID_CELLS:
        raise ValueError(f'{what} would have {_count(rows)} x {_count(cols)} = {_count(cells)} '
                         f'grid nodes, more than the limit of {MAX_GRID_CELLS:,}{hint}')


def check_smoothing(nodes, sigma_cells):
    """
    Raise ValueError when the Gaussian smoothing of a synthetic terrain is too much work.

    Parameters
    ----------
    nodes : int
        Grid nodes.
    sigma_cells : float
        Kernel standard deviation in cells (``feature_m / cell``).

    Raises
    ------
    ValueError
        If ``nodes * kernel width`` exceeds :data:`MAX_SMOOTHING_WORK`.

    """
    width = 2 * int(4.0 * sigma_cells + 0.5) + 1        # scipy's truncate=4
    if nodes * width > MAX_SMOOTHING_WORK:
        raise ValueError(f'smoothing {nodes:,} nodes with a kernel of {width:,} cells is '
                         f'{nodes * width:.3g} operations, more than the limit of '
                         f'{MAX_SMOOTHING_WORK:.3g}; use a smaller feature_m or a larger cell')


def check_threat_fusion(n_peaks, cells):
    """
    Raise ValueError when fusing ``n_peaks`` Gaussian peaks on ``cells`` cells is too much work.

    Parameters
    ----------
    n_peaks : int
        Peaks of eq. 2.
    cells : int
        Grid nodes.

    Raises
    ------
    ValueError
        If ``n_peaks * cells`` exceeds :data:`MAX_THREAT_CELL_WORK`.

    """
    if n_peaks * cells > MAX_THREAT_CELL_WORK:
        raise ValueError(f'{n_peaks} peaks on {cells:,} grid cells is {n_peaks * cells:.3g} '
                         f'evaluations, more than the limit of {MAX_THREAT_CELL_WORK:.3g}; '
                         'use fewer peaks or a coarser grid')


def check_range(name, value, low, high):
    """
    Raise ValueError unless ``low <= value <= high`` (ints of any size, no float overflow).

    Parameters
    ----------
    name : str
        Field name for the message.
    value : int or float
        The value.
    low, high : int or float
        Allowed range.

    Raises
    ------
    ValueError
        If ``value`` is outside ``[low, high]``.

    """
    if not low <= value <= high:
        raise ValueError(f'{name} must be within [{_count(low)}, {_count(high)}], '
                         f'got {shown(value)}')


def plan_work(config, n_threats=0):
    """
    Return the estimated search work of a plan: sample evaluations times a threat factor.

    ``pop_size * max_iter * search_samples * (1 + repair_rounds / 2) * (1 + n_threats / 8)``:
    a repair round runs a quarter of the iterations on twice the samples, and every
    cone or no-fly zone adds about an eighth of the cost of one sample.  The paper
    scenario (30 x 500 x 64, one repair round, 7 cones) is 2.7e6; the fused numba kernel
    does about 2e6 per second on one core.

    Parameters
    ----------
    config : PlannerConfig
        Any object with ``pop_size``, ``max_iter``, ``search_samples`` and ``repair_rounds``.
    n_threats : int
        Cones plus no-fly zones of the environment.

    Returns
    -------
    float
        The estimate.

    """
    return (float(config.pop_size) * float(config.max_iter) * float(config.search_samples)
            * (1.0 + 0.5 * config.repair_rounds) * (1.0 + n_threats / 8.0))


def check_planner_budget(config):
    """
    Raise ValueError when a planner config exceeds a stated limit (see the module table).

    Called by ``PlannerConfig.__post_init__`` after its own type checks.

    Parameters
    ----------
    config : PlannerConfig
        The config (integers and numbers already type-checked).

    Raises
    ------
    ValueError
        Naming the first field over its limit and the allowed range.

    """
    for name, high in (('pop_size', MAX_POP_SIZE), ('max_iter', MAX_ITER),
                       ('n_waypoints', MAX_WAYPOINTS), ('search_samples', MAX_SEARCH_SAMPLES),
                       ('candidates_to_verify', MAX_CANDIDATES),
                       ('repair_rounds', MAX_REPAIR_ROUNDS)):
        value = getattr(config, name)
        if value is not None and value > high:       # n_waypoints None: from the route
            raise ValueError(f'{name} must be <= {high:,}, got {shown(value)}')
    if config.max_nfev is not None and config.max_nfev > MAX_NFEV:
        raise ValueError(f'max_nfev must be <= {MAX_NFEV:,}, got {shown(config.max_nfev)}')
    if config.seed is not None and config.seed > MAX_SEED:
        raise ValueError(f'seed must be within [0, 2**63 - 1], got {shown(config.seed)}')
    if config.time_budget_s is not None and config.time_budget_s > MAX_TIME_BUDGET_S:
        raise ValueError(f'time_budget_s must be <= {MAX_TIME_BUDGET_S:g} s, got '
                         f'{config.time_budget_s:g}')
    points = config.pop_size * config.search_samples
    if points > MAX_BATCH_POINTS:
        raise ValueError(f'pop_size x search_samples is {points:,} path points per batch, more '
                         f'than the limit of {MAX_BATCH_POINTS:,}')
    _check_work(plan_work(config), 'pop_size x max_iter x search_samples', config)


def _check_work(work, what, config):
    budget = config.time_budget_s
    if work > MAX_PLAN_WORK and (budget is None or budget > WORK_FREE_TIME_BUDGET_S):
        raise ValueError(f'{what} asks for about {work:.3g} sample evaluations, more than the '
                         f'limit of {MAX_PLAN_WORK:.3g} (about 25 s); lower pop_size or max_iter, '
                         f'or set a time_budget_s of at most {WORK_FREE_TIME_BUDGET_S:g} s')


def check_plan_request(env, start, goal, config):
    """
    Raise ValueError when a plan would exceed a stated limit; call it before planning.

    Checks the grid size, the threat counts, the search work with the environment's
    threats (:func:`plan_work`) and that start and goal are finite and within
    :data:`MAX_ABS_M`.  The config's own limits were checked when it was built.

    Parameters
    ----------
    env : Environment
        Terrain, cones and no-fly zones.
    start, goal : array_like
        ``(x, y, z)`` in map metres.
    config : PlannerConfig
        The settings.

    Raises
    ------
    ValueError
        Naming the first quantity over its limit.

    """
    rows, cols = env.terrain.heights.shape
    check_grid_cells(rows, cols, 'the terrain')
    check_count('cones', len(env.cones))
    check_count('no_fly', len(env.no_fly))
    for role, point in (('start', start), ('goal', goal)):
        values = [float(v) for v in point]
        if len(values) != 3 or not all(math.isfinite(v) and abs(v) <= MAX_ABS_M
                                       for v in values):
            raise ValueError(f'{role} must be 3 finite numbers within +-{MAX_ABS_M:g} m, '
                             f'got {shown(values)}')
    _check_work(plan_work(config, len(env.cones) + len(env.no_fly)),
                'the search (pop_size x max_iter x search_samples x threats)', config)
    # The spline's knots stay in the encoding box (the planner's altitude band), so a path
    # is at most about (n_waypoints + 1) box diagonals long; it is verified at half a cell.
    heights = env.terrain.heights
    z_low = float(heights.min()) + config.d_t_min
    z_high = max(float(heights.max()) + config.d_t_max + getattr(config, 'z_margin_m', 0.0),
                 float(start[2]), float(goal[2]))
    if config.ceiling_m is not None:
        z_high = min(z_high, config.ceiling_m)
    xmin, xmax, ymin, ymax = env.extent
    diagonal = math.sqrt((xmax - xmin) ** 2 + (ymax - ymin) ** 2
                         + max(z_high - z_low, 0.0) ** 2)
    from agwo_planner.planning.planner import MAX_ROUTE_WAYPOINTS   # (imports this module)
    n_waypoints = MAX_ROUTE_WAYPOINTS if config.n_waypoints is None else config.n_waypoints
    longest = (n_waypoints + 1) * diagonal
    spacing = 0.5 * env.terrain.cell_size
    if longest / spacing > MAX_VERIFY_SAMPLES:
        raise ValueError(f'a path may be up to {longest / 1000:.4g} km long here (altitudes '
                         f'{z_low:.6g} to {z_high:.6g} m, {n_waypoints} waypoints), which '
                         f'needs {longest / spacing:.3g} verification samples {spacing:g} m '
                         f'apart, more than the limit of {MAX_VERIFY_SAMPLES:,}; lower the start '
                         'or goal altitude, set a ceiling_m, or use fewer waypoints')


def pose_spacing(length_m, spacing_m, max_poses=MAX_PATH_POSES):
    """
    Return the sample spacing for a path of ``length_m``: ``spacing_m``, widened to the cap.

    Parameters
    ----------
    length_m : float
        Path length in metres.
    spacing_m : float
        Wanted spacing in metres (> 0).
    max_poses : int
        Most poses allowed (>= 2).

    Returns
    -------
    float
        ``max(spacing_m, length_m / (max_poses - 1))``.

    Raises
    ------
    ValueError
        If ``spacing_m`` is not > 0 or ``max_poses`` < 2.

    """
    if not spacing_m > 0:
        raise ValueError(f'spacing must be > 0, got {shown(spacing_m)}')
    if max_poses < 2:
        raise ValueError(f'max_poses must be >= 2, got {shown(max_poses)}')
    return max(float(spacing_m), float(length_m) / (max_poses - 1))


def check_mission_items(count):
    """
    Raise ValueError when a mission has more than :data:`MAX_MISSION_ITEMS` items.

    Parameters
    ----------
    count : int
        Items including the home item.

    Raises
    ------
    ValueError
        If ``count`` exceeds the MAVLink limit.

    """
    check_count('the mission', count, MAX_MISSION_ITEMS)


def _count(value):
    try:
        value = float(value)
    except OverflowError:
        return 'more than 1e308'
    return f'{value:,.0f}' if abs(value) < 1e15 else f'{value:.3g}'
