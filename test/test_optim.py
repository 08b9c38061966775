# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Behaviour of every registered optimizer: bounds, budgets, seeds, stopping, convergence."""

import math
import threading
import time

from agwo_planner.optim import make_optimizer, minimize, REGISTRY
from agwo_planner.optim.base import (STATUS_CALLBACK, STATUS_CANCELLED, STATUS_CONVERGED,
                                     STATUS_MAX_ITER, STATUS_MAX_NFEV, STATUS_TIME_BUDGET)
from agwo_planner.optim.eo import update_candidates
from agwo_planner.optim.gwo import centrifugal_rate, encircle, GreyWolfOptimizer
from agwo_planner.optim.igwo import midpoint_repair
from agwo_planner.optim.lfgwo import levy_steps, mantegna_sigma
from agwo_planner.optim.mfo import flame_count, MothFlameOptimizer
from agwo_planner.optim.pso import ParticleSwarmOptimizer
import numpy as np
import pytest

NAMES = sorted(REGISTRY)
GWO_FAMILY = ('gwo', 'gwo1', 'ngwo', 'agwo1', 'agwo2', 'agwo3')

BRANIN_BOUNDS = [[-5.0, 10.0], [0.0, 15.0]]
ODD_BOUNDS = [[1.0, 3.0], [-10.0, -2.0], [0.0, 100.0], [2.5, 2.5], [-0.5, 0.25]]
SPHERE_BOUNDS = [[-100.0, 100.0]] * 10
SHIFT = 37.5


def sphere(X):
    """Return the sphere function of every row of ``X``."""
    return np.einsum('ij,ij->i', X, X)


def shifted_sphere(X):
    """Return the sphere function centred at ``SHIFT`` in every coordinate."""
    return sphere(X - SHIFT)


class Counting:
    """Vectorized objective wrapper that records every batch it evaluates."""

    def __init__(self, fun=sphere, sleep=0.0):
        self.fun = fun
        self.sleep = sleep
        self.batches = []

    def __call__(self, X):
        """Evaluate ``X`` and remember it."""
        self.batches.append(np.array(X, copy=True))
        if self.sleep:
            time.sleep(self.sleep)
        return self.fun(X)

    @property
    def rows(self):
        """Return the total number of rows evaluated."""
        return sum(len(b) for b in self.batches)


def _epi(name):
    return REGISTRY[name].evals_per_iter


# ---------------------------------------------------------------------------------------
# Bounds
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('bounds', [BRANIN_BOUNDS, ODD_BOUNDS], ids=['branin', 'odd'])
@pytest.mark.parametrize('name', NAMES)
def test_every_asked_position_is_within_bounds(name, bounds):
    b = np.array(bounds)
    lower, upper = b[:, 0], b[:, 1]
    # optimum outside the box (alternately above and below) pushes the search to the walls
    target = np.where(np.arange(len(b)) % 2 == 0, upper + 10.0, lower - 10.0)
    opt = make_optimizer(name, bounds, pop_size=12, max_iter=40, rng=3)
    while opt.nit < opt.max_iter:
        X = opt.ask()
        assert X.shape == (12, len(b))
        assert np.all(X >= lower) and np.all(X <= upper), f'{name} asked outside the bounds'
        opt.tell(X, sphere(X - target))
    res = opt.result()
    assert np.all(res.x >= lower) and np.all(res.x <= upper)
    res = minimize(lambda X: sphere(X - target), bounds, method=name, pop_size=12,
                   max_iter=40, rng=4)
    assert np.all(res.x >= lower) and np.all(res.x <= upper)


# ---------------------------------------------------------------------------------------
# Evaluation accounting
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('name', NAMES)
def test_full_run_counts_evaluations_exactly(name):
    fun = Counting()
    res = minimize(fun, BRANIN_BOUNDS, method=name, pop_size=7, max_iter=13, rng=0)
    expected = 7 * 13 * _epi(name)
    assert res.status == STATUS_MAX_ITER and not res.success      # scipy: budget spent
    assert res.nfev == expected
    assert fun.rows == expected
    assert all(len(b) == 7 for b in fun.batches)
    assert res.nit == 13 and res.history.shape == (13,)


@pytest.mark.parametrize('name', NAMES)
def test_max_nfev_is_respected_exactly(name):
    fun = Counting()
    max_nfev = 5 * 8 + 3
    res = minimize(fun, SPHERE_BOUNDS, method=name, pop_size=8, max_iter=100, rng=0,
                   max_nfev=max_nfev)
    assert res.status == STATUS_MAX_NFEV and not res.success
    assert res.nfev == fun.rows == 5 * 8                 # no partial batch, none beyond
    assert res.nfev <= max_nfev
    assert res.nit == 5 // _epi(name)


# ---------------------------------------------------------------------------------------
# Seeds
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('name', NAMES)
def test_seed_reproduces_bit_for_bit_and_seeds_differ(name):
    def go(seed):
        return minimize(shifted_sphere, SPHERE_BOUNDS, method=name, pop_size=10, max_iter=30,
                        rng=seed)

    a, b, c = go(123), go(123), go(124)
    assert np.array_equal(a.x, b.x) and a.fun == b.fun and a.nfev == b.nfev
    assert np.array_equal(a.history, b.history)
    assert not np.array_equal(a.x, c.x)
    gen = minimize(shifted_sphere, SPHERE_BOUNDS, method=name, pop_size=10, max_iter=30,
                   rng=np.random.default_rng(123))
    assert np.array_equal(gen.x, a.x)


# ---------------------------------------------------------------------------------------
# Stopping
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('name', NAMES)
def test_stop_event_set_before_the_run(name):
    event = threading.Event()
    event.set()
    fun = Counting()
    res = minimize(fun, SPHERE_BOUNDS, method=name, pop_size=6, max_iter=50, rng=0,
                   stop_event=event)
    assert res.status == STATUS_CANCELLED and not res.success
    assert res.nit == 0 and res.nfev == 0 and fun.rows == 0


@pytest.mark.parametrize('name', NAMES)
def test_stop_event_set_from_the_callback(name):
    event = threading.Event()
    k = 4
    seen = []

    def callback(intermediate):
        seen.append(intermediate.nit)
        if intermediate.nit == k:
            event.set()

    res = minimize(sphere, SPHERE_BOUNDS, method=name, pop_size=6, max_iter=50, rng=0,
                   stop_event=event, callback=callback)
    assert res.status == STATUS_CANCELLED
    assert res.nit == k and seen == [1, 2, 3, 4]
    assert res.nfev == k * 6 * _epi(name)


@pytest.mark.parametrize('name', NAMES)
def test_time_budget_stops_the_run(name):
    budget, nap = 0.12, 0.01
    fun = Counting(sleep=nap)
    t0 = time.perf_counter()
    res = minimize(fun, SPHERE_BOUNDS, method=name, pop_size=5, max_iter=10_000, rng=0,
                   time_budget=budget)
    elapsed = time.perf_counter() - t0
    assert res.status == STATUS_TIME_BUDGET and not res.success
    assert budget <= res.runtime_s <= elapsed
    assert elapsed < budget + 1.0                        # at most one batch past the budget
    assert 1 <= len(fun.batches) <= budget / nap + 1


@pytest.mark.parametrize('name', NAMES)
def test_callback_returning_true_or_raising_stopiteration_stops(name):
    def stop_at_two(intermediate):
        return intermediate.nit >= 2

    def raise_at_three(intermediate):
        if intermediate.nit >= 3:
            raise StopIteration

    for callback, nit in ((stop_at_two, 2), (raise_at_three, 3)):
        res = minimize(sphere, SPHERE_BOUNDS, method=name, pop_size=6, max_iter=50, rng=0,
                       callback=callback)
        assert res.status == STATUS_CALLBACK and not res.success
        assert res.nit == nit and math.isfinite(res.fun)


@pytest.mark.parametrize('name', NAMES)
def test_convergence_test_is_the_only_success(name):
    # a flat objective cannot improve: with tol set the run converges after stall_iter
    res = minimize(lambda X: np.ones(len(X)), SPHERE_BOUNDS, method=name, pop_size=6,
                   max_iter=50, rng=0, tol=0.0, stall_iter=3)
    assert res.status == STATUS_CONVERGED and res.success
    assert res.nit == 4 and res.message.startswith('Converged')
    # on the sphere the best keeps improving by more than 1e-9 relative: the budget ends it
    res = minimize(sphere, SPHERE_BOUNDS, method=name, pop_size=6, max_iter=8, rng=0,
                   tol=1e-9, stall_iter=50)
    assert res.status == STATUS_MAX_ITER and not res.success and res.nit == 8


def test_convergence_uses_the_relative_and_absolute_tolerances():
    steps = iter(range(1000))

    def slowly_better(X):                     # best drops by exactly 1 per batch
        return np.full(len(X), 1000.0 - next(steps))

    res = minimize(slowly_better, SPHERE_BOUNDS, method='gwo', pop_size=4, max_iter=100,
                   rng=0, tol=0.0, atol=2.0, stall_iter=2)   # 2 per 2 iterations: converged
    assert res.status == STATUS_CONVERGED and res.nit == 3
    steps = iter(range(1000))
    res = minimize(slowly_better, SPHERE_BOUNDS, method='gwo', pop_size=4, max_iter=10,
                   rng=0, tol=0.0, atol=1.5, stall_iter=2)
    assert res.status == STATUS_MAX_ITER and res.nit == 10


# ---------------------------------------------------------------------------------------
# Convergence sanity: sphere and shifted sphere, dim 10, 30 x 200, median of 3 seeds.
# Thresholds are ~10-1000x above the medians measured over 30 seeds (comments), loose
# but far below a failed run.  The shifted thresholds document centre bias: GWO-type
# updates reach 1e-20 at the origin but only ~0.1-200 at x* = 37.5.
# ---------------------------------------------------------------------------------------
THRESHOLDS = {
    # name: (sphere, shifted)          measured medians (sphere, shifted)
    'gwo': (1e-15, 10.0),              # 1.4e-21, 0.14
    'gwo1': (1e-18, 10.0),             # 1.9e-26, 0.27
    'ngwo': (1e-20, 10.0),             # 1.5e-29, 0.39
    'agwo1': (1e-30, 1e3),             # 3.4e-43, 168  (a >= 1.155: keeps exploring)
    'agwo2': (1e-15, 10.0),            # 1.8e-21, 0.10
    'agwo3': (1e-30, 1e3),             # 2.0e-43, 189
    'pso': (1e-4, 1e-4),               # 3.4e-07, 4.4e-07 (shift invariant)
    'mfo': (0.1, 0.1),                 # 1.5e-03, 1.6e-03 (shift invariant)
    'eo': (1e-20, 1e-3),               # 6.2e-26, 4.5e-06
    'igwo': (1e-18, 1.0),              # 4.9e-23, 0.041
    'lfgwo': (1e-12, 10.0),            # 4.8e-17, 0.31
}
DEFAULT_THRESHOLD = (1e-2, 1e2)


@pytest.mark.parametrize('name', NAMES)
def test_convergence_on_sphere_and_shifted_sphere(name):
    sphere_max, shifted_max = THRESHOLDS.get(name, DEFAULT_THRESHOLD)
    for fun, limit in ((sphere, sphere_max), (shifted_sphere, shifted_max)):
        values = [minimize(fun, SPHERE_BOUNDS, method=name, pop_size=30, max_iter=200,
                           rng=seed).fun for seed in range(3)]
        assert np.median(values) < limit, f'{name} on {fun.__name__}: {values}'


def test_faithful_agwo2_fails_on_the_shifted_sphere_and_corrected_does_not():
    kw = {'pop_size': 30, 'max_iter': 200, 'rng': 0}
    paper_sphere = minimize(sphere, SPHERE_BOUNDS, method='agwo2', preset='paper', **kw)
    paper_shift = minimize(shifted_sphere, SPHERE_BOUNDS, method='agwo2', preset='paper', **kw)
    fixed_shift = minimize(shifted_sphere, SPHERE_BOUNDS, method='agwo2', **kw)
    assert paper_sphere.fun < 1e-100                   # the /3 pull to 0 looks spectacular
    assert paper_shift.fun > 1e3                       # ... and is pure origin bias
    assert fixed_shift.fun < 10.0


# ---------------------------------------------------------------------------------------
# Argument validation
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('name', NAMES)
@pytest.mark.parametrize('kwargs, word', [
    ({'pop_size': 0}, 'pop_size'),
    ({'pop_size': -3}, 'pop_size'),
    ({'pop_size': 2.5}, 'pop_size'),
    ({'max_iter': 0}, 'max_iter'),
    ({'max_iter': -1}, 'max_iter'),
    ({'bounds': [[1.0, 0.0], [0.0, 1.0]]}, 'bounds'),
    ({'bounds': [[0.0, np.nan], [0.0, 1.0]]}, 'bounds'),
    ({'bounds': [[-np.inf, 1.0], [0.0, 1.0]]}, 'bounds'),
    ({'bounds': [0.0, 1.0]}, 'bounds'),
    ({'bounds': [[0.0, 1.0, 2.0]]}, 'bounds'),
    ({'init_pop': np.zeros((3, 2))}, 'init_pop'),
    ({'init_pop': np.zeros((6, 3))}, 'init_pop'),
    ({'init_pop': np.full((6, 2), 5.0)}, r'init_pop\[0, 0\] = 5\.0 not in \[0\.0, 1\.0\]'),
    ({'init_pop': np.full((6, 2), -1e-9)}, 'init_pop.*12 entries are outside'),
    ({'tol': -0.1}, 'tol'),
    ({'tol': np.nan}, 'tol'),
    ({'tol': 1e-3, 'atol': -1.0}, 'atol'),
    ({'tol': 1e-3, 'stall_iter': 0}, 'stall_iter'),
    ({'bogus_option': 1}, 'bogus_option'),
    ({'preset': 'bogus'}, 'preset'),
    ({'max_nfev': 0}, 'max_nfev'),
    ({'time_budget': 0.0}, 'time_budget'),
    ({'time_budget': -1.0}, 'time_budget'),
    ({'callback': 42}, 'callback'),
])
def test_bad_arguments_raise_valueerror_naming_them(name, kwargs, word):
    args = {'bounds': [[0.0, 1.0], [0.0, 1.0]], 'method': name, 'pop_size': 6, 'max_iter': 5,
            'rng': 0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=word):
        minimize(sphere, **args)


def test_unknown_method_raises_valueerror():
    with pytest.raises(ValueError, match='method'):
        minimize(sphere, BRANIN_BOUNDS, method='no_such_algorithm')
    with pytest.raises(ValueError, match='method'):
        minimize(sphere, BRANIN_BOUNDS, method=None)


@pytest.mark.parametrize('name, option, value', [
    ('pso', 'vmax_fraction', 0.0), ('pso', 'vmax_fraction', 1.5), ('pso', 'c1', -1.0),
    ('eo', 'gp', 1.5), ('eo', 'a1', 0.0), ('lfgwo', 'beta', 2.5), ('lfgwo', 'beta', 0.0),
    ('lfgwo', 'step_scale', -0.01),
])
def test_bad_option_values_raise_valueerror(name, option, value):
    with pytest.raises(ValueError, match=option):
        make_optimizer(name, BRANIN_BOUNDS, **{option: value})


@pytest.mark.parametrize('name', NAMES)
def test_presets_are_accepted_by_every_algorithm(name):
    for preset in ('paper', 'corrected'):
        res = minimize(sphere, BRANIN_BOUNDS, method=name, pop_size=6, max_iter=3, rng=0,
                       preset=preset)
        assert res.nit == 3


# ---------------------------------------------------------------------------------------
# Initial population, warm start, objective contract
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('name', NAMES)
def test_init_pop_is_the_first_batch(name):
    init = np.random.default_rng(99).uniform([-5.0, 0.0], [10.0, 15.0], size=(9, 2))
    fun = Counting()
    minimize(fun, BRANIN_BOUNDS, method=name, pop_size=9, max_iter=2, rng=5,
             init_pop=init.copy())
    assert np.array_equal(fun.batches[0], init)       # same batch for every algorithm


@pytest.mark.parametrize('name', NAMES)
def test_warm_start_x0_is_evaluated_first(name):
    x0 = np.array([3.25, 7.5])
    fun = Counting()
    minimize(fun, BRANIN_BOUNDS, method=name, pop_size=6, max_iter=2, rng=5, x0=x0)
    assert np.array_equal(fun.batches[0][0], x0)
    fun = Counting()
    minimize(fun, BRANIN_BOUNDS, method=name, pop_size=6, max_iter=2, rng=5,
             x0=[[50.0, -50.0], [1.0, 2.0]])
    assert np.array_equal(fun.batches[0][:2], [[10.0, 0.0], [1.0, 2.0]])   # clipped


@pytest.mark.parametrize('name', NAMES)
def test_non_vectorized_objective(name):
    calls = []

    def scalar_sphere(x):
        assert x.shape == (2,)
        calls.append(1)
        return float(np.dot(x, x))

    res = minimize(scalar_sphere, BRANIN_BOUNDS, method=name, pop_size=6, max_iter=20, rng=0,
                   vectorized=False)
    assert res.status == STATUS_MAX_ITER and math.isfinite(res.fun)
    assert len(calls) == res.nfev == 6 * 20 * _epi(name)
    assert res.fun < 1.0                               # f(x) >= 0 on the box, min 0 at (0, 0)


@pytest.mark.parametrize('name', NAMES)
def test_objective_returning_the_wrong_shape_raises(name):
    bad = (lambda X: sphere(X)[:, None], lambda X: float(sphere(X).sum()),
           lambda X: np.append(sphere(X), 1.0))
    for fun in bad:
        with pytest.raises(ValueError, match='shape'):
            minimize(fun, BRANIN_BOUNDS, method=name, pop_size=6, max_iter=5, rng=0)


@pytest.mark.parametrize('name', NAMES)
def test_nan_never_becomes_the_best(name):
    def half_nan(X):
        f = sphere(X - 1.0)
        return np.where(X[:, 0] > 0.0, np.nan, f - 100.0)   # NaN where it would be best

    res = minimize(half_nan, SPHERE_BOUNDS, method=name, pop_size=10, max_iter=30, rng=0)
    assert res.status == STATUS_MAX_ITER and math.isfinite(res.fun) and res.x[0] <= 0.0
    assert np.all(np.isfinite(res.history))
    assert res.fun == pytest.approx(half_nan(res.x[None, :])[0])


# ---------------------------------------------------------------------------------------
# GWO family specifics
# ---------------------------------------------------------------------------------------
def _a_history(name, preset, max_iter=500, pop_size=20, fun=sphere):
    opt = make_optimizer(name, SPHERE_BOUNDS, pop_size=pop_size, max_iter=max_iter, rng=0,
                         preset=preset)
    assert isinstance(opt, GreyWolfOptimizer)
    while opt.nit < opt.max_iter:
        X = opt.ask()
        opt.tell(X, fun(X))
    return np.array(opt.a_history)


@pytest.mark.parametrize('preset', ['paper', 'corrected'])
def test_agwo1_convergence_factor_stays_in_its_range(preset):
    a = _a_history('agwo1', preset, max_iter=300, fun=shifted_sphere)
    assert a.shape == (300,)
    assert np.all(a > 2.0 - math.log10(7.0)) and np.all(a <= 2.0)
    assert a[0] == 2.0 and a[-1] < 1.9                 # it moves, but never below 1.155


def test_agwo2_paper_preset_has_constant_a():
    a = _a_history('agwo2', 'paper', max_iter=500, pop_size=6)
    assert np.all(a == 2.0 - 2.0 / 500) and a[0] == pytest.approx(1.996)


def test_agwo2_corrected_a_decreases_linearly():
    a = _a_history('agwo2', 'corrected', max_iter=200, pop_size=6)
    assert np.allclose(a, 2.0 - 2.0 * np.arange(200) / 200, rtol=0, atol=1e-15)


def test_centrifugal_rate_range_and_scale_invariance():
    rng = np.random.default_rng(7)
    for _ in range(20):
        X = rng.normal(size=(15, 4)) * rng.uniform(0.1, 50.0)
        L = X[rng.integers(15)] + rng.normal(size=4) * 0.1
        lam = centrifugal_rate(X, L)
        assert 0.0 <= lam < 1.0
        assert centrifugal_rate(X * 4.0, L * 4.0) == lam            # power of two: exact
        assert centrifugal_rate(X * 3.7, L * 3.7) == pytest.approx(lam, rel=1e-12)
    lams = centrifugal_rate(X, X[:3])
    assert lams.shape == (3,) and np.all((lams >= 0.0) & (lams < 1.0))


def test_centrifugal_rate_on_a_collapsed_pack():
    X = np.full((8, 3), 2.5)
    with np.errstate(invalid='ignore'):
        assert math.isnan(centrifugal_rate(X, X[0], nan_guard=False))     # B3
    assert centrifugal_rate(X, X[0], nan_guard=True) == 0.0


def test_div3_bug_contracts_the_pack_toward_the_origin():
    X = np.full((10, 3), 50.0)
    leaders = np.full((3, 3), 50.0)
    w = np.full(3, 1.0 / 3.0)
    bug = encircle(X, leaders, 1e-3, w, np.random.default_rng(0), div3_bug=True)
    fixed = encircle(X, leaders, 1e-3, w, np.random.default_rng(0), div3_bug=False)
    assert np.allclose(bug, 50.0 / 3.0, atol=0.1)
    assert np.allclose(fixed, 50.0, atol=0.2)
    assert np.allclose(bug, fixed / 3.0)


# ---------------------------------------------------------------------------------------
# Comparator specifics
# ---------------------------------------------------------------------------------------
def test_pso_velocity_limit_is_relative_to_the_range():
    opt = ParticleSwarmOptimizer(BRANIN_BOUNDS, pop_size=20, max_iter=10, rng=0,
                                 vmax_fraction=0.1)
    assert np.allclose(opt.vmax, [1.5, 1.5])
    opt = ParticleSwarmOptimizer(ODD_BOUNDS, pop_size=20, max_iter=10, rng=0)
    assert np.allclose(opt.vmax, 0.2 * np.array([2.0, 8.0, 100.0, 0.0, 0.75]))
    for _ in range(5):
        X = opt.ask()
        opt.tell(X, sphere(X - 1000.0))
        assert np.all(np.abs(opt.V) <= opt.vmax)
    assert opt.inertia(0) == 0.9 and opt.inertia(10) == pytest.approx(0.2)


def test_mfo_flame_schedule_and_one_iteration_lag():
    assert flame_count(1, 30, 500) == 30 and flame_count(500, 30, 500) == 1
    assert flame_count(3, 4, 6) == 3                       # MATLAB round(2.5) = 3, not 2
    opt = MothFlameOptimizer([[-1.0, 1.0]] * 2, pop_size=4, max_iter=10, rng=0)
    opt.tell(opt.ask(), [3.0, 1.0, 2.0, 0.0])
    assert np.array_equal(opt.flame_f, [0.0, 1.0, 2.0, 3.0])
    opt.tell(opt.ask(), [-10.0] * 4)
    # iteration 2 merges the moths of iteration 1, not the ones just evaluated (the lag)
    assert np.array_equal(opt.flame_f, [0.0, 0.0, 1.0, 1.0])
    opt.tell(opt.ask(), [5.0] * 4)
    assert np.array_equal(opt.flame_f, [-10.0] * 4)


def test_eo_candidate_update_is_non_cascading():
    cand_f = np.full(4, math.inf)
    cand_x = np.zeros((4, 1))
    f = np.array([5.0, 3.0, 4.0, 6.0, 1.0, 4.0])
    update_candidates(f, np.arange(6.0)[:, None], cand_f, cand_x)
    # 5 -> Ceq1; 3 -> Ceq1 (5 discarded); 4 -> Ceq2; 6 -> Ceq3; 1 -> Ceq1; 4 (tie) ignored
    assert np.array_equal(cand_f, [1.0, 4.0, 6.0, math.inf])
    assert np.array_equal(cand_x[:, 0], [4.0, 2.0, 3.0, 0.0])


def test_igwo_midpoint_repair():
    V = np.array([[-2.0, 5.0, 12.0]])
    prev = np.array([[0.0, 5.0, 8.0]])
    out = midpoint_repair(V, prev, np.array([-1.0, 0.0, 0.0]), np.array([1.0, 10.0, 10.0]))
    assert np.array_equal(out, [[-0.5, 5.0, 9.0]])


def test_igwo_asks_two_batches_per_iteration():
    opt = make_optimizer('igwo', BRANIN_BOUNDS, pop_size=5, max_iter=3, rng=0)
    trace = []
    while opt.nit < opt.max_iter:
        assert opt.batch_size == 5
        phase = opt.phase
        X = opt.ask()
        opt.tell(X, sphere(X))
        trace.append((phase, opt.nit))
    assert trace == [('init', 0), ('gwo', 1), ('gwo', 1), ('dlh', 2), ('gwo', 2), ('dlh', 3)]


def test_mantegna_levy_steps_have_the_right_scale_and_tail():
    assert mantegna_sigma(1.5) == pytest.approx(0.6966, abs=1e-4)
    steps = np.abs(levy_steps(np.random.default_rng(0), (400_000,), beta=1.5))
    # P(|s| > x) ~ x^-beta: a decade further out is 10^-1.5 = 0.032 times as likely
    # (with the port's u/|v|^beta it would be 10^-(1/1.5) = 0.22)
    ratio = np.mean(steps > 100.0) / np.mean(steps > 10.0)
    assert 0.02 < ratio < 0.05
    assert np.all(np.isfinite(steps))
