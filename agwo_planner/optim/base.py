# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Ask/tell optimizer protocol, the shared ``minimize`` loop and the result object.

Every algorithm of the package is an :class:`Optimizer`: ``ask()`` returns a
``(n, n_dim)`` batch of candidate positions, ``tell(X, f)`` takes their costs,
and the optimizer advances its iteration counter ``nit`` once a whole iteration
has been told (IGWO asks twice per iteration).  :func:`minimize` drives any of
them with budgets, cancellation and a callback, and returns an
:class:`OptimizeResult` with scipy's field names.
"""

from dataclasses import dataclass, field
import math
import threading
import time
from typing import Callable, Optional

import numpy as np

STATUS_MAX_ITER = 0
STATUS_MAX_NFEV = 1
STATUS_TIME_BUDGET = 2
STATUS_CALLBACK = 3
STATUS_CANCELLED = 4
STATUS_NO_FINITE = 5
STATUS_CONVERGED = 6

_STATUS = {
    STATUS_MAX_ITER: 'Maximum number of iterations reached.',
    STATUS_MAX_NFEV: 'Maximum number of function evaluations reached.',
    STATUS_TIME_BUDGET: 'Time budget exhausted.',
    STATUS_CALLBACK: 'Stopped by the callback.',
    STATUS_CANCELLED: 'Cancelled through stop_event.',
    STATUS_NO_FINITE: 'No finite objective value was found.',
    STATUS_CONVERGED: 'Converged: the best value improved by at most tol over stall_iter '
                      'iterations.',
}

#: Statuses of a run that ended normally (``x`` is the best point found); only
#: ``STATUS_CONVERGED`` is a success in scipy's sense, a spent budget is not.
_NORMAL_ENDS = (STATUS_MAX_ITER, STATUS_MAX_NFEV, STATUS_TIME_BUDGET, STATUS_CALLBACK,
                STATUS_CONVERGED)


@dataclass(frozen=True)
class OptimizeResult:
    """
    Outcome of an optimization run, with scipy's field names.

    Attributes
    ----------
    x : numpy.ndarray
        Best position found, shape ``(n_dim,)``.
    fun : float
        Objective value at ``x``.
    nit : int
        Number of completed iterations.
    nfev : int
        Number of objective evaluations (rows evaluated).
    success : bool
        True when the convergence test (``tol`` over ``stall_iter`` iterations) stopped the
        run with a finite ``fun``, as in scipy: a run stopped by ``max_iter``,
        ``max_nfev``, the time budget, the callback or ``stop_event`` is not a success,
        though ``x`` is still the best point it found (see ``status``).
    status : int
        Termination code, a key of ``_STATUS``.
    message : str
        Human-readable termination reason.
    history : numpy.ndarray
        Best-so-far objective value after each completed iteration, shape ``(nit,)``.
    algorithm : str
        Registered name of the algorithm.
    runtime_s : float
        Wall-clock time of the run in seconds.

    """

    x: np.ndarray
    fun: float
    nit: int
    nfev: int
    success: bool
    status: int
    message: str
    history: np.ndarray = field(repr=False)
    algorithm: str = ''
    runtime_s: float = 0.0


def check_bounds(bounds):
    """
    Validate bounds and return them as a float array of shape ``(n_dim, 2)``.

    Parameters
    ----------
    bounds : array_like
        Sequence of ``(lower, upper)`` pairs, one per dimension.

    Returns
    -------
    numpy.ndarray
        The bounds, shape ``(n_dim, 2)``.

    Raises
    ------
    ValueError
        If the shape is wrong, a bound is not finite or a lower bound exceeds its upper bound.

    """
    try:
        arr = np.array(bounds, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f'bounds must be a sequence of (lower, upper) pairs: {exc}') from None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
        raise ValueError(
            f'bounds must have shape (n_dim, 2) with n_dim >= 1, got shape {arr.shape}')
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise ValueError(f'bounds must be finite, dimension {bad} is {arr[bad].tolist()}')
    if np.any(arr[:, 0] > arr[:, 1]):
        bad = int(np.flatnonzero(arr[:, 0] > arr[:, 1])[0])
        raise ValueError(
            f'bounds must have lower <= upper, dimension {bad} has '
            f'lower {arr[bad, 0]} > upper {arr[bad, 1]}')
    return arr


def check_int(name, value, minimum):
    """
    Return ``value`` as an int after checking that it is an integer >= ``minimum``.

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : object
        The value to check.
    minimum : int
        Smallest allowed value.

    Returns
    -------
    int
        The validated value.

    Raises
    ------
    ValueError
        If ``value`` is not an integer or is smaller than ``minimum``.

    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f'{name} must be an integer >= {minimum}, got {value!r}')
    if value < minimum:
        raise ValueError(f'{name} must be >= {minimum}, got {value}')
    return int(value)


def check_positive_float(name, value, allow_none=True):
    """
    Return ``value`` as a float after checking that it is finite and > 0 (or None).

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : object
        The value to check.
    allow_none : bool
        Whether None is accepted (and returned unchanged).

    Returns
    -------
    float or None
        The validated value.

    Raises
    ------
    ValueError
        If ``value`` is not a positive finite number.

    """
    if value is None and allow_none:
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a positive number, got {value!r}') from None
    if not math.isfinite(out) or out <= 0.0:
        raise ValueError(f'{name} must be a positive finite number, got {value!r}')
    return out


def uniform_population(rng, bounds, n_pop):
    """
    Draw ``n_pop`` positions uniformly inside ``bounds``.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of randomness.
    bounds : numpy.ndarray
        Bounds of shape ``(n_dim, 2)``.
    n_pop : int
        Number of positions.

    Returns
    -------
    numpy.ndarray
        Positions of shape ``(n_pop, n_dim)``.

    """
    lower, upper = bounds[:, 0], bounds[:, 1]
    return lower + rng.random((n_pop, bounds.shape[0])) * (upper - lower)


class Optimizer:
    """
    Base class of the ask/tell protocol.

    Subclasses implement ``_ask()`` and ``_tell(X, f)`` and call
    ``_end_iteration()`` when an iteration is complete.  The base class keeps
    the best point seen, the evaluation counter and the convergence history.

    Parameters
    ----------
    bounds : array_like
        ``(n_dim, 2)`` lower and upper bounds.
    pop_size : int
        Number of search agents (wolves, particles, moths ...).
    max_iter : int
        Planned number of iterations; schedules such as GWO's convergence factor use it.
    rng : None, int or numpy.random.Generator
        Seed or generator; normalised once with ``numpy.random.default_rng``.
    init_pop : array_like, optional
        Initial population ``(pop_size, n_dim)`` instead of a uniform draw, so that
        several algorithms can start from the same positions; every entry must lie
        within the bounds (a ValueError names the first that does not).
    x0 : array_like, optional
        One or more ``(n_dim,)`` positions (warm start) that replace the first rows
        of the initial population; they are clipped to the bounds (a previous path
        may leave a new search box slightly).

    """

    name = 'base'
    min_pop_size = 1

    def __init__(self, bounds, *, pop_size=30, max_iter=500, rng=None, init_pop=None, x0=None):
        self.bounds = check_bounds(bounds)
        self.n_dim = self.bounds.shape[0]
        self.pop_size = check_int('pop_size', pop_size, self.min_pop_size)
        self.max_iter = check_int('max_iter', max_iter, 1)
        self.rng = np.random.default_rng(rng)
        self.lower = self.bounds[:, 0].copy()
        self.upper = self.bounds[:, 1].copy()
        self.nit = 0
        self.nfev = 0
        self.best_x = np.zeros(self.n_dim)
        self.best_f = math.inf
        self._history = np.empty(self.max_iter)
        self._pending = None
        self.initial_population = self._make_initial_population(init_pop, x0)

    def _make_initial_population(self, init_pop, x0):
        if init_pop is None:
            pop = uniform_population(self.rng, self.bounds, self.pop_size)
        else:
            pop = np.array(init_pop, dtype=float)
            if pop.shape != (self.pop_size, self.n_dim):
                raise ValueError(
                    f'init_pop must have shape (pop_size, n_dim) = '
                    f'{(self.pop_size, self.n_dim)}, got {pop.shape}')
            if not np.all(np.isfinite(pop)):
                raise ValueError('init_pop must contain only finite values')
            outside = np.argwhere((pop < self.lower) | (pop > self.upper))
            if len(outside):
                row, col = (int(v) for v in outside[0])
                value, low, high = (float(v) for v in (pop[row, col], self.lower[col],
                                                       self.upper[col]))
                raise ValueError(
                    f'init_pop must lie within the bounds: {len(outside)} entries are '
                    f'outside, the first init_pop[{row}, {col}] = {value!r} not in '
                    f'[{low!r}, {high!r}]')
            pop = pop.copy()
        if x0 is not None:
            starts = np.atleast_2d(np.array(x0, dtype=float))
            if starts.ndim != 2 or starts.shape[1] != self.n_dim:
                raise ValueError(
                    f'x0 must have shape (n_dim,) or (k, n_dim) with n_dim = {self.n_dim}, '
                    f'got {np.shape(x0)}')
            if not np.all(np.isfinite(starts)):
                raise ValueError('x0 must contain only finite values')
            if len(starts) > self.pop_size:
                raise ValueError(f'x0 has {len(starts)} rows but pop_size is {self.pop_size}')
            pop[:len(starts)] = np.clip(starts, self.lower, self.upper)
        return pop

    def clip(self, X):
        """Return ``X`` clipped to the bounds (the reference 'return back' repair)."""
        return np.clip(X, self.lower, self.upper)

    # -- protocol -----------------------------------------------------------------------
    def ask(self):
        """
        Return the next batch of positions to evaluate.

        Returns
        -------
        numpy.ndarray
            Candidate positions, shape ``(n, n_dim)``; they are within the bounds.

        """
        if self._pending is not None:
            raise RuntimeError('ask() called twice without tell()')
        X = self._ask()
        X.setflags(write=False)          # the objective must not edit the optimizer's batch
        self._pending = X
        return X

    def tell(self, X, f):
        """
        Report the objective values of the batch returned by the last ``ask()``.

        Parameters
        ----------
        X : numpy.ndarray
            The positions returned by ``ask()``, shape ``(n, n_dim)`` (the values are
            checked: the optimizer's state follows the batch it asked for, so told
            positions that differ from it are refused instead of silently ignored).
        f : array_like
            Their objective values, shape ``(n,)``; NaN is treated as +inf.

        Raises
        ------
        ValueError
            If ``X`` is not the asked batch or ``f`` has the wrong length.

        """
        if self._pending is None:
            raise RuntimeError('tell() called without a preceding ask()')
        if X is not self._pending:
            told = np.asarray(X, dtype=float)
            if told.shape != self._pending.shape or not np.array_equal(
                    told, self._pending, equal_nan=True):
                got = ('other values' if told.shape == self._pending.shape
                       else f'shape {told.shape}')
                raise ValueError('tell() must receive the positions returned by the last '
                                 f'ask() (shape {self._pending.shape}); got {got}')
        f = np.asarray(f, dtype=float).reshape(-1)
        if f.shape[0] != self._pending.shape[0]:
            raise ValueError(
                f'tell() expects {self._pending.shape[0]} objective values, got {f.shape[0]}')
        f = np.where(np.isnan(f), math.inf, f)
        X = self._pending
        self._pending = None
        self.nfev += f.shape[0]
        best = int(np.argmin(f))
        if f[best] < self.best_f:
            self.best_f = float(f[best])
            self.best_x = X[best].copy()
        self._tell(X, f)

    def _end_iteration(self):
        if self.nit == len(self._history):                 # a driver went past max_iter
            self._history = np.concatenate([self._history, np.empty(len(self._history))])
        self._history[self.nit] = self.best_f
        self.nit += 1

    @property
    def history(self):
        """Best-so-far objective value after each completed iteration (a copy)."""
        return self._history[:self.nit].copy()

    @property
    def batch_size(self):
        """Return the number of rows the next ``ask()`` returns (for ``max_nfev``)."""
        return self.pop_size

    def _ask(self):
        raise NotImplementedError

    def _tell(self, X, f):
        raise NotImplementedError

    def result(self, status=STATUS_MAX_ITER, runtime_s=0.0, copy=True):
        """
        Build the :class:`OptimizeResult` of the current state.

        Parameters
        ----------
        status : int
            Termination code.
        runtime_s : float
            Wall-clock time spent so far.
        copy : bool
            If False, ``x`` and ``history`` are read-only views of the live state (cheap;
            used for the per-iteration callback).

        Returns
        -------
        OptimizeResult
            The result.

        """
        if not math.isfinite(self.best_f) and status in _NORMAL_ENDS:
            status = STATUS_NO_FINITE
        if copy:
            x, history = self.best_x.copy(), self.history
        else:
            x, history = self.best_x.view(), self._history[:self.nit]
            x.flags.writeable = False
            history.flags.writeable = False
        return OptimizeResult(
            x=x, fun=float(self.best_f), nit=self.nit, nfev=self.nfev,
            success=status == STATUS_CONVERGED and math.isfinite(self.best_f),
            status=status, message=_STATUS[status], history=history,
            algorithm=self.name, runtime_s=float(runtime_s))


def _as_vectorized(fun, vectorized):
    if vectorized:
        return fun

    def evaluate_rows(X):
        return np.array([fun(row) for row in X], dtype=float)

    return evaluate_rows


def minimize(fun, bounds, *, method='agwo3', pop_size=30, max_iter=500, max_nfev=None,
             time_budget=None, tol=None, atol=0.0, stall_iter=20, rng=None, callback=None,
             stop_event=None, vectorized=True, **options):
    """
    Minimize ``fun`` over a box with one of the registered population optimizers.

    Parameters
    ----------
    fun : callable
        Objective.  With ``vectorized=True`` (the default) it takes positions of shape
        ``(n, n_dim)`` and returns ``(n,)`` values; otherwise it takes one ``(n_dim,)``
        position and returns a float.
    bounds : array_like
        ``(n_dim, 2)`` lower and upper bounds.
    method : str
        Registered algorithm name (see ``agwo_planner.optim.REGISTRY``).
    pop_size : int
        Population size.
    max_iter : int
        Maximum number of iterations.
    max_nfev : int, optional
        Maximum number of evaluations; a batch that would exceed it is not evaluated.
    time_budget : float, optional
        Wall-clock budget in seconds, checked before every batch.
    tol, atol, stall_iter :
        Convergence test, off while ``tol`` is None (the paper's fixed iteration
        count): the run converges, with ``success`` True, once the best value improved
        by at most ``atol + tol * |best|`` over the last ``stall_iter`` iterations.
        See :func:`run`.
    rng : None, int or numpy.random.Generator
        Seed or generator.  The same seed gives bit-identical results.
    callback : callable, optional
        ``callback(intermediate_result)`` after every iteration; returning True or
        raising ``StopIteration`` stops the run (scipy semantics).
    stop_event : threading.Event, optional
        Checked before every batch; when set, the run ends with status ``STATUS_CANCELLED``.
    vectorized : bool
        Whether ``fun`` evaluates a whole population in one call.
    **options
        Algorithm options, for example ``preset='paper'`` or ``div3_bug=False``.

    Returns
    -------
    OptimizeResult
        Best point, value, counters, termination status and convergence history;
        ``success`` is True only when the convergence test stopped the run (scipy's
        meaning: a spent budget is not a success).

    Raises
    ------
    ValueError
        On an unknown method, invalid sizes, bounds, budgets or tolerances.

    """
    from agwo_planner.optim.registry import make_optimizer

    if max_nfev is not None:
        max_nfev = check_int('max_nfev', max_nfev, 1)
    time_budget = check_positive_float('time_budget', time_budget)
    if callback is not None and not callable(callback):
        raise ValueError(f'callback must be callable, got {callback!r}')
    if stop_event is not None and not isinstance(stop_event, threading.Event):
        if not hasattr(stop_event, 'is_set'):
            raise ValueError('stop_event must be a threading.Event (or have is_set())')
    opt = make_optimizer(method, bounds, pop_size=pop_size, max_iter=max_iter, rng=rng,
                         **options)
    evaluate = _as_vectorized(fun, vectorized)
    return run(opt, evaluate, max_nfev=max_nfev, time_budget=time_budget, tol=tol,
               atol=atol, stall_iter=stall_iter, callback=callback, stop_event=stop_event)


def _check_tolerances(tol, atol, stall_iter):
    if tol is None:
        return None
    for name, value in (('tol', tol), ('atol', atol)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or \
                not math.isfinite(value) or value < 0.0:
            raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
    return float(tol), float(atol), check_int('stall_iter', stall_iter, 1)


def run(opt: Optimizer, evaluate: Callable, *, max_nfev: Optional[int] = None,
        time_budget: Optional[float] = None, tol: Optional[float] = None, atol: float = 0.0,
        stall_iter: int = 20, callback=None, stop_event=None):
    """
    Drive an :class:`Optimizer` until a budget, the callback or ``stop_event`` stops it.

    Parameters
    ----------
    opt : Optimizer
        A freshly constructed optimizer.
    evaluate : callable
        Vectorized objective ``(n, n_dim) -> (n,)``.
    max_nfev : int, optional
        Evaluation budget.
    time_budget : float, optional
        Wall-clock budget in seconds.
    tol : float, optional
        Relative convergence tolerance; None (default) runs to a budget.
    atol : float
        Absolute convergence tolerance (with ``tol`` set).
    stall_iter : int
        Iterations over which the best value must improve by more than
        ``atol + tol * |best|`` for the run to go on (with ``tol`` set).
    callback : callable, optional
        Called with an intermediate :class:`OptimizeResult` after every iteration.
    stop_event : threading.Event, optional
        Cancellation flag.

    Returns
    -------
    OptimizeResult
        The result.

    """
    t0 = time.perf_counter()
    convergence = _check_tolerances(tol, atol, stall_iter)
    if max_nfev is not None and max_nfev < opt.batch_size:
        raise ValueError(f'max_nfev must be at least one batch ({opt.batch_size} evaluations), '
                         f'got {max_nfev}')
    status = STATUS_MAX_ITER
    while True:
        if opt.nit >= opt.max_iter:
            status = STATUS_MAX_ITER
            break
        if stop_event is not None and stop_event.is_set():
            status = STATUS_CANCELLED
            break
        if time_budget is not None and time.perf_counter() - t0 >= time_budget:
            status = STATUS_TIME_BUDGET
            break
        if max_nfev is not None and opt.nfev + opt.batch_size > max_nfev:
            status = STATUS_MAX_NFEV
            break
        nit_before = opt.nit
        X = opt.ask()
        f = np.asarray(evaluate(X), dtype=float)
        if f.shape != (X.shape[0],):
            raise ValueError(
                f'the objective must return shape ({X.shape[0]},) for a batch of shape '
                f'{X.shape}, got {f.shape}')
        opt.tell(X, f)
        if callback is not None and opt.nit > nit_before:
            intermediate = opt.result(STATUS_CALLBACK, time.perf_counter() - t0, copy=False)
            try:
                stop = callback(intermediate)
            except StopIteration:
                stop = True
            if stop:
                status = STATUS_CALLBACK
                break
        if convergence is not None and opt.nit > nit_before and _converged(opt, *convergence):
            status = STATUS_CONVERGED
            break
    return opt.result(status, time.perf_counter() - t0)


def _converged(opt, tol, atol, stall_iter):
    """Return True when the best value improved <= atol + tol * |best| in stall_iter steps."""
    if opt.nit <= stall_iter or not math.isfinite(opt.best_f):
        return False
    before = opt._history[opt.nit - 1 - stall_iter]
    return bool(before - opt.best_f <= atol + tol * abs(opt.best_f))
