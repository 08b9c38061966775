# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
I-GWO: grey wolf optimizer with dimension learning-based hunting (DLH), vectorized.

See :class:`ImprovedGreyWolfOptimizer` for the exact semantics and the deviations.
"""

import math

from agwo_planner.optim.base import Optimizer
from agwo_planner.optim.gwo import encircle, update_leaders
import numpy as np

_EQUAL = np.full(3, 1.0 / 3.0)


def midpoint_repair(V, previous, lower, upper):
    """
    Return ``V`` with out-of-bound coordinates moved halfway back from ``previous``.

    The L-SHADE ``boundConstraint`` used by the I-GWO code: a coordinate below ``lower``
    becomes ``(previous + lower) / 2``, one above ``upper`` becomes
    ``(previous + upper) / 2``.  The result is within the bounds whenever ``previous``
    is.

    Parameters
    ----------
    V : numpy.ndarray
        Candidate positions, shape ``(n_pop, n_dim)``.
    previous : numpy.ndarray
        Positions the candidates were generated from, shape ``(n_pop, n_dim)``.
    lower : numpy.ndarray
        Lower bounds, shape ``(n_dim,)``.
    upper : numpy.ndarray
        Upper bounds, shape ``(n_dim,)``.

    Returns
    -------
    numpy.ndarray
        Repaired positions, shape ``(n_pop, n_dim)``.

    """
    out = np.where(V < lower, 0.5 * (previous + lower), V)
    return np.where(V > upper, 0.5 * (previous + upper), out)


def dlh_candidates(X, X_gwo, rng):
    """
    Build the dimension learning-based hunting candidates of eqs. 10-12.

    Parameters
    ----------
    X : numpy.ndarray
        Current positions, shape ``(n_pop, n_dim)``.
    X_gwo : numpy.ndarray
        The GWO candidates of the same wolves, shape ``(n_pop, n_dim)``.
    rng : numpy.random.Generator
        Source of the permutation, the neighbour choices and the learning factors.

    Returns
    -------
    numpy.ndarray
        DLH candidates, shape ``(n_pop, n_dim)`` (not repaired).

    """
    n, d = X.shape
    radius = np.sqrt(np.einsum('ij,ij->i', X - X_gwo, X - X_gwo))   # eq. 10
    from scipy.spatial.distance import cdist      # lazy: scipy.spatial costs ~0.35 s at import

    neighbour = cdist(X, X) <= radius[:, None]                      # eq. 11 (contains i)
    count = neighbour.sum(axis=1)
    # the neighbours' indices first in each row, in index order (as MATLAB's find)
    members = np.argsort(~neighbour, axis=1, kind='stable')
    pick = rng.integers(0, count[:, None], size=(n, d))            # one neighbour per d
    nbr = np.take_along_axis(members, pick, axis=1)
    perm = rng.permutation(n)                                       # randperm(N)
    step = X[nbr, np.arange(d)[None, :]] - X[perm]
    return X + rng.random((n, d)) * step                            # eq. 12


class ImprovedGreyWolfOptimizer(Optimizer):
    """
    I-GWO with dimension learning-based hunting (DLH).

    Nadimi-Shahraki, Taghian, Mirjalili (2021), An improved grey wolf optimizer for solving
    engineering problems, Expert Systems with Applications 166:113917,
    doi:10.1016/j.eswa.2020.113917.  Reference code: the authors' ``IGWO.m`` v1.0
    (``I-GWO.zip``; public copies exist).  Per iteration ``l``:

    * leaders alpha, beta, delta from the current fitness, as GWO.m (sequential, strict,
      non-cascading, persistent; they start at the origin with +inf fitness);
    * ``a = 2 - 2 l / T``; GWO candidates ``X_GWO`` = GWO move of ``X`` (average of the
      three leader moves), repaired with the midpoint rule (:func:`midpoint_repair`)
      against ``X``, evaluated (batch 1 of the iteration);
    * DLH candidates: ``R_i = |X_i - X_GWO_i|`` (eq. 10), neighbourhood
      ``{j : |X_i - X_j| <= R_i}`` (eq. 11, contains ``i``),
      ``X_DLH_id = X_id + U (X_{n_d, d} - X_{p_i, d})`` with a neighbour ``n_d`` drawn
      independently per dimension and ``p`` a random permutation (eq. 12); repaired
      against ``X`` and evaluated (batch 2);
    * per wolf the better candidate (``X_GWO`` if strictly better, eq. 13) replaces the
      wolf's position if strictly better than its personal best; ``X`` = personal bests.

    A run costs exactly ``2 * pop_size`` evaluations per iteration, i.e. twice GWO at
    equal ``max_iter`` (``evals_per_iter = 2`` in the registry); ``nit`` advances after
    the second batch of an iteration.

    Deviations:

    * The reference evaluates the initial population outside the loop, so a run costs
      ``N + 2 N T`` evaluations.  Here the initial population *is* the first batch of
      iteration 0 and iteration 0 has no DLH step: its second batch is the GWO
      candidates, followed by the greedy selection.  Every iteration is then two
      batches of ``N`` and a run costs exactly ``2 N T``.
    * The initial population is clipped (user ``init_pop`` may lie outside the bounds);
      the reference applies the midpoint rule against itself, which cannot repair it.
    * The result is the best evaluated point (the base class), so the last iteration's
      candidates count; the reference returns its (one-iteration lagged) alpha.

    Parameters
    ----------
    bounds : array_like
        ``(n_dim, 2)`` bounds.
    pop_size, max_iter, rng, init_pop, x0
        As :class:`~agwo_planner.optim.base.Optimizer`.
    **options
        Rejected: any keyword raises ``ValueError`` naming it (I-GWO has no options).

    """

    name = 'igwo'
    min_pop_size = 2

    def __init__(self, bounds, *, pop_size=30, max_iter=500, rng=None, init_pop=None, x0=None,
                 **options):
        if options:
            raise ValueError(f'unknown option(s) {sorted(options)} for igwo; it has no options')
        super().__init__(bounds, pop_size=pop_size, max_iter=max_iter, rng=rng,
                         init_pop=init_pop, x0=x0)
        self.X = self.clip(self.initial_population)
        self.fit = None                                  # personal best fitness (= Fit)
        self.leader_f = np.full(3, math.inf)
        self.leader_x = np.zeros((3, self.n_dim))
        self._phase = 'init'                            # 'init' -> 'gwo' -> 'dlh' -> 'gwo' ...
        self._gwo_x = None
        self._gwo_f = None

    @property
    def batch_size(self):
        """Return the number of rows the next ``ask()`` returns (always ``pop_size``)."""
        return self.pop_size

    @property
    def phase(self):
        """Return which batch the next ``ask()`` returns: ``'init'``, ``'gwo'`` or ``'dlh'``."""
        return self._phase

    def _gwo_move(self):
        a = 2.0 - 2.0 * self.nit / self.max_iter
        moved = encircle(self.X, self.leader_x, a, _EQUAL, self.rng)
        return midpoint_repair(moved, self.X, self.lower, self.upper)

    def _ask(self):
        if self._phase == 'init':
            return self.X.copy()
        if self._phase == 'gwo':
            self._gwo_x = self._gwo_move()
            return self._gwo_x.copy()
        dlh = dlh_candidates(self.X, self._gwo_x, self.rng)
        return midpoint_repair(dlh, self.X, self.lower, self.upper)

    def _select(self, cand_x, cand_f):
        # replace the personal best only on strict improvement (pBestF <= candF keeps it)
        better = cand_f < self.fit
        self.X = np.where(better[:, None], cand_x, self.X)
        self.fit = np.where(better, cand_f, self.fit)
        update_leaders(self.fit, self.X, self.leader_f, self.leader_x)

    def _tell(self, X, f):
        if self._phase == 'init':
            self.fit = f.copy()
            update_leaders(self.fit, self.X, self.leader_f, self.leader_x)
            self._phase = 'gwo'
            return
        if self._phase == 'gwo':
            self._gwo_f = f.copy()
            if self.nit == 0:                           # iteration 0: init + GWO batches
                self._select(self._gwo_x, self._gwo_f)
                self._end_iteration()
                return
            self._phase = 'dlh'
            return
        # -- eq. 13: the better of the two candidates, then greedy replacement -------------
        use_gwo = self._gwo_f < f
        cand_x = np.where(use_gwo[:, None], self._gwo_x, X)
        cand_f = np.where(use_gwo, self._gwo_f, f)
        self._select(cand_x, cand_f)
        self._phase = 'gwo'
        self._end_iteration()
