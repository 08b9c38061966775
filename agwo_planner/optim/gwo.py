# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The grey wolf family: GWO, GWO_1, NGWO, AGWO_1/2/3 and our AGWO_2R as data.

One engine, :class:`GreyWolfOptimizer`, runs every variant.  A variant is a
:class:`GwoVariant`: a convergence-factor schedule and a leader weighting (small
pure functions) plus the defect flags that its published code implies.  Two
presets exist for every variant:

``corrected`` (the default)
    The algorithms as the papers describe them: the adaptive weights of
    eq. 30 form a weighted average (no ``/3``), AGWO_2 uses GWO's linear
    schedule, and the centrifugal-distance rate has a guard for 0/0.
``paper``
    Bit-for-bit the semantics of the authors' MATLAB code (ZS-Lib/AGWO, commit
    250e8f5), including the defects B1-B5 of ``shared/reference/algorithms.md``.

Each defect is also a keyword flag (``div3_bug``, ``constant_a``,
``nan_guard``, ``inverted_a``, ``origin_leaders``) that overrides the preset.
"""

from dataclasses import dataclass, field, fields, replace
import math
from typing import Callable, Mapping

from agwo_planner.optim.base import Optimizer
import numpy as np

PRESETS = ('corrected', 'paper')


@dataclass(frozen=True)
class GwoFlags:
    """
    Defect switches of the published AGWO code (all off = corrected).

    Attributes
    ----------
    div3_bug : bool
        B1: divide the weighted leader average of eq. 30 by 3 although the weights sum to 1.
    constant_a : bool
        B2: AGWO_2's coded schedule ``a = 2 - 2/T`` (no iteration counter), so ``a`` is constant.
    nan_guard : bool
        Off = B3: let the centrifugal-distance rate become 0/0 = NaN when every wolf sits
        on the leader; on = use rate 0 and equal weights instead.
    inverted_a : bool
        B5: NGWO.m's ``a = 2 - 2 (1 - t/T)^2``, which rises from 0 to 2.
    origin_leaders : bool
        Reference GWO.m behaviour: leaders start at the origin with +inf fitness and stay
        there until a wolf beats them.  Off = an unset leader takes the best wolf of the batch.

    """

    div3_bug: bool = False
    constant_a: bool = False
    nan_guard: bool = True
    inverted_a: bool = False
    origin_leaders: bool = False


# ---------------------------------------------------------------------------------------
# Centrifugal distance change rate, eqs. 18-20 (alpha) and 22-26 (alpha, beta, delta)
# ---------------------------------------------------------------------------------------
def centrifugal_rate(X, leader, nan_guard=True):
    """
    Return lambda = (d_max - d_mean) / d_max of the distances from ``X`` to ``leader``.

    Parameters
    ----------
    X : numpy.ndarray
        Population, shape ``(n_pop, n_dim)``.
    leader : numpy.ndarray
        Leader position(s), shape ``(n_dim,)`` or ``(k, n_dim)``.
    nan_guard : bool
        If True, a zero maximum distance gives lambda = 0 instead of NaN.

    Returns
    -------
    float or numpy.ndarray
        lambda in [0, 1), one per leader.

    """
    leaders = leader[None, :] if leader.ndim == 1 else leader
    diff = X - leaders[:, None, :]
    dist = np.sqrt(np.einsum('kij,kij->ki', diff, diff))          # eqs. 18/22 summands
    d_max = dist.max(axis=1)                                       # eqs. 19/23
    d_mean = dist.sum(axis=1) / dist.shape[1]                      # eqs. 18/22
    if d_max.min() > 0.0:
        lam = (d_max - d_mean) / d_max                             # eqs. 20, 24-26
    elif nan_guard:
        lam = np.zeros_like(d_max)
        ok = d_max > 0.0
        lam[ok] = (d_max[ok] - d_mean[ok]) / d_max[ok]
    else:
        with np.errstate(invalid='ignore', divide='ignore'):
            lam = (d_max - d_mean) / d_max                         # B3: 0/0 = NaN
    return lam[0] if leader.ndim == 1 else lam


# ---------------------------------------------------------------------------------------
# Convergence-factor schedules a(t): pure functions of (t, T, lambda_alpha, flags)
# ---------------------------------------------------------------------------------------
def a_linear(t, max_iter, lam, flags):
    """Return the linear decrease a = 2 - 2 t / T of GWO (eq. 14)."""
    return 2.0 - 2.0 * t / max_iter


def a_log_lambda(t, max_iter, lam, flags):
    """Return the adaptive factor a = 2 - lg(1 + 6 lambda t / T) of AGWO (eq. 21)."""
    return 2.0 - math.log10(1.0 + 6.0 * lam * t / max_iter)


def a_refine(t, max_iter, lam, flags):
    """Return a = 1 - t / T: half of GWO's linear factor, |A| <= 1, for seeded refinement."""
    return 1.0 - t / max_iter


def a_exponential(t, max_iter, lam, flags):
    """Return the exponential decrease a = 2 - 2 (exp(t/T) - 1) / (e - 1) (NGWO_1.m)."""
    return 2.0 - 2.0 * (math.exp(t / max_iter) - 1.0) / (math.e - 1.0)


def a_quadratic(t, max_iter, lam, flags):
    """
    Return the quadratic decrease a = 2 (1 - (t/T)^2) (Mittal et al. 2016), or NGWO.m's rising law.

    With ``flags.inverted_a`` the coded ``a = 2 - 2 (1 - t/T)^2`` of ZS-Lib/AGWO NGWO.m
    is used, which rises from 0 to 2 (defect B5).
    """
    if flags.inverted_a:
        return 2.0 - 2.0 * (1.0 - t / max_iter) ** 2
    return 2.0 * (1.0 - (t / max_iter) ** 2)


# ---------------------------------------------------------------------------------------
# Leader weightings: pure functions of (lambdas, flags) -> (3,) weights
# ---------------------------------------------------------------------------------------
_EQUAL = np.full(3, 1.0 / 3.0)
_EQUAL.setflags(write=False)


def w_equal(lam, flags):
    """Return equal weights 1/3: the plain average of eq. 17."""
    return _EQUAL


def w_centrifugal(lam, flags):
    """Return the adaptive weights w_k = lambda_k / sum(lambda) of eqs. 27-29."""
    total = lam.sum()
    if total > 0.0:
        return lam / total
    if flags.nan_guard:
        return _EQUAL
    with np.errstate(invalid='ignore', divide='ignore'):
        return lam / total                                           # B3: NaN weights


@dataclass(frozen=True)
class GwoVariant:
    """
    A named member of the grey wolf family.

    Attributes
    ----------
    name : str
        Registry name (``gwo``, ``agwo3`` ...).
    title : str
        Short human-readable name as the paper prints it.
    schedule : callable
        ``schedule(t, T, lambda_alpha, flags) -> a``.
    weighting : callable
        ``weighting(lambdas, flags) -> (3,)`` leader weights from the centrifugal rates
        of alpha, beta and delta.
    reference : str
        Paper (and DOI) that defines the variant.
    deviations : str
        Every way this implementation or its ``paper`` preset departs from the paper.
    paper_flags : Mapping
        The :class:`GwoFlags` fields that the ``paper`` preset switches on.

    """

    name: str
    title: str
    schedule: Callable
    weighting: Callable
    reference: str
    deviations: str
    paper_flags: Mapping = field(default_factory=dict)

    def flags(self, preset='corrected', **overrides):
        """
        Return the :class:`GwoFlags` of ``preset`` with individual ``overrides`` applied.

        Parameters
        ----------
        preset : str
            ``'corrected'`` or ``'paper'``.
        **overrides
            Individual flag values.

        Returns
        -------
        GwoFlags
            The resolved flags.

        Raises
        ------
        ValueError
            On an unknown preset or flag name.

        """
        if preset not in PRESETS:
            raise ValueError(f'preset must be one of {PRESETS}, got {preset!r}')
        flags = GwoFlags(**self.paper_flags) if preset == 'paper' else GwoFlags()
        known = {f.name for f in fields(GwoFlags)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ValueError(f'unknown option(s) {unknown} for {self.name}; allowed: '
                             f'preset, {", ".join(sorted(known))}')
        return replace(flags, **{k: bool(v) for k, v in overrides.items()})


_REF_GWO = 'Mirjalili, Mirjalili, Lewis (2014), Grey Wolf Optimizer, Adv. Eng. Softw. 69:46-61, ' \
           'doi:10.1016/j.advengsoft.2013.12.007'
_REF_AGWO = 'Path Planning of UAV Based on Improved Adaptive Grey Wolf Optimization Algorithm ' \
            '(IEEE Access 2021), code ZS-Lib/AGWO@250e8f5'
_FAITHFUL_BASE = {'nan_guard': False, 'origin_leaders': True}

GWO_VARIANTS = {
    'gwo': GwoVariant(
        'gwo', 'GWO', a_linear, w_equal, _REF_GWO,
        'None in the update.  Corrected preset only: unset leaders start at the best wolf '
        'instead of the origin (no effect once three distinct finite values were seen).',
        _FAITHFUL_BASE),
    'gwo1': GwoVariant(
        'gwo1', 'GWO_1', a_exponential, w_equal,
        'The comparator "GWO_1" [35] of the seed paper; the reference is not recoverable from the '
        'extracted text.  We use the exponential convergence factor of ZS-Lib/AGWO NGWO_1.m, '
        'whose re-implementation matches the published GWO_1 rows best.',
        'The mapping of "GWO_1" to NGWO_1.m is our choice (the paper does not say).',
        _FAITHFUL_BASE),
    'ngwo': GwoVariant(
        'ngwo', 'NGWO', a_quadratic, w_equal,
        'The comparator "NGWO" [36] of the seed paper, coded in ZS-Lib/AGWO NGWO.m '
        '(function NGWO_2); '
        'corrected schedule a = 2(1 - (t/T)^2) after Mittal et al. (2016), Modified GWO, '
        'Appl. Comput. Intell. Soft Comput., doi:10.1155/2016/7950348.',
        'Paper preset: the coded a = 2 - 2(1 - t/T)^2 rises 0 -> 2 (B5), which reproduces the '
        'published NGWO rows (F9 about 160).  Corrected: the quadratic decrease it was meant '
        'to be (our reading).',
        {**_FAITHFUL_BASE, 'inverted_a': True}),
    'agwo1': GwoVariant(
        'agwo1', 'AGWO_1', a_log_lambda, w_equal, _REF_AGWO + ', eqs. 18-21',
        'Eq. 21 keeps a above 2 - lg 7 = 1.155 (B4); that is the formula of the paper, kept '
        'in both presets.  Corrected preset: lambda = 0 when every wolf sits on alpha (B3).',
        _FAITHFUL_BASE),
    'agwo2': GwoVariant(
        'agwo2', 'AGWO_2', a_linear, w_centrifugal, _REF_AGWO + ', eqs. 22-30',
        'Corrected: linear a of eq. 14, weighted average sum(w_k X_k) of eq. 30 without /3, '
        'guard for 0/0.  Paper preset: a = 2 - 2/T constant (B2), /3 (B1), NaN on 0/0 (B3).',
        {**_FAITHFUL_BASE, 'div3_bug': True, 'constant_a': True}),
    'agwo3': GwoVariant(
        'agwo3', 'AGWO_3', a_log_lambda, w_centrifugal, _REF_AGWO + ', eqs. 18-30',
        'Corrected: eq. 21 schedule, weighted average without /3, guard for 0/0.  Paper '
        'preset: /3 (B1), NaN on 0/0 (B3).  Both keep a >= 1.155 (B4, the formula of the paper).',
        {**_FAITHFUL_BASE, 'div3_bug': True}),
    'agwo2r': GwoVariant(
        'agwo2r', 'AGWO_2R', a_refine, w_centrifugal, _REF_AGWO + ', eqs. 22-30',
        'Ours, not in the paper: AGWO_2 (adaptive leader weights of eqs. 22-30, without /3, '
        'guard for 0/0) with a = 1 - t/T instead of 2 - 2t/T, so |A| <= 1 and the pack '
        'refines around its leaders instead of exploring: the planner default after '
        'route seeding, where the corridors already supply the basins.  The paper preset '
        'switches on the same defect flags as AGWO_2 except B2 (its schedule is ours).',
        {**_FAITHFUL_BASE, 'div3_bug': True}),
}


def update_leaders(f, X, leader_f, leader_x):
    """
    Apply GWO.m's sequential, strict, non-cascading leader update in place.

    A wolf better than alpha replaces alpha only (the old alpha is discarded); one between
    alpha and beta replaces beta; one between beta and delta replaces delta.  Because the
    three values only decrease and stay ordered, wolves with ``f >= f_delta`` at the start
    cannot change anything, so only the others are scanned in order.

    Parameters
    ----------
    f : numpy.ndarray
        Fitness of the batch, shape ``(n_pop,)``.
    X : numpy.ndarray
        The batch, shape ``(n_pop, n_dim)``.
    leader_f : numpy.ndarray
        Fitness of alpha, beta, delta, shape ``(3,)``; modified in place.
    leader_x : numpy.ndarray
        Positions of alpha, beta, delta, shape ``(3, n_dim)``; modified in place.

    """
    for i in np.flatnonzero(f < leader_f[2]):
        fi = f[i]
        if fi < leader_f[0]:
            leader_f[0] = fi
            leader_x[0] = X[i]
        if leader_f[0] < fi < leader_f[1]:
            leader_f[1] = fi
            leader_x[1] = X[i]
        if fi > leader_f[0] and fi > leader_f[1] and fi < leader_f[2]:
            leader_f[2] = fi
            leader_x[2] = X[i]


def encircle(X, leaders, a, weights, rng, div3_bug=False):
    """
    Move the pack around its leaders (eqs. 10-13, 15-17 and 30), vectorized.

    Parameters
    ----------
    X : numpy.ndarray
        Current positions, shape ``(n_pop, n_dim)``.
    leaders : numpy.ndarray
        Alpha, beta, delta positions, shape ``(3, n_dim)``.
    a : float
        Convergence factor.
    weights : numpy.ndarray
        Leader weights, shape ``(3,)``.
    rng : numpy.random.Generator
        Source of the A and C coefficients (independent per leader, wolf and dimension).
    div3_bug : bool
        Divide the combination by 3 as the published code does (B1).

    Returns
    -------
    numpy.ndarray
        New positions, shape ``(n_pop, n_dim)`` (not clipped).

    """
    shape = (3,) + X.shape
    A = rng.random(shape)
    A *= 2.0 * a
    A -= a                                                           # eq. 12
    C = rng.random(shape)
    C *= 2.0                                                         # eq. 13
    lead = leaders[:, None, :]
    C *= lead
    C -= X
    np.abs(C, out=C)                                                 # D_k, eq. 15
    C *= A
    X_k = np.subtract(lead, C, out=C)                                # eq. 16
    X_new = weights[0] * X_k[0]
    X_new += weights[1] * X_k[1]
    X_new += weights[2] * X_k[2]                                     # eqs. 17 / 30
    if div3_bug:
        X_new /= 3.0                                                 # B1: eq. 30 as printed
    return X_new


class GreyWolfOptimizer(Optimizer):
    """
    Grey wolf engine shared by every :class:`GwoVariant`.

    One iteration = ``ask()`` the clipped pack, ``tell()`` its fitness, which updates
    the leaders (sequential, strict, non-cascading as GWO.m), computes ``a`` and the
    weights from the clipped pack, and moves every wolf.  A run costs exactly
    ``pop_size * max_iter`` evaluations; positions produced by the last move are
    never evaluated, as in the reference code.

    Parameters
    ----------
    bounds : array_like
        ``(n_dim, 2)`` bounds.
    variant : GwoVariant
        The member of the family to run.
    preset : str
        ``'corrected'`` (default) or ``'paper'``.
    pop_size, max_iter, rng, init_pop, x0
        As :class:`~agwo_planner.optim.base.Optimizer`.
    **flags
        Individual :class:`GwoFlags` overrides.

    """

    min_pop_size = 4

    def __init__(self, bounds, variant, *, preset='corrected', pop_size=30, max_iter=500,
                 rng=None, init_pop=None, x0=None, **flags):
        self.variant = variant
        self.flags = variant.flags(preset, **flags)
        self.preset = preset
        self.name = variant.name
        super().__init__(bounds, pop_size=pop_size, max_iter=max_iter, rng=rng,
                         init_pop=init_pop, x0=x0)
        self.X = self.initial_population
        self.leader_f = np.full(3, math.inf)
        self.leader_x = np.zeros((3, self.n_dim))
        self.a_history = []

    def _rates(self, X):
        """Return the centrifugal rates of alpha, beta, delta (eqs. 18-26), if needed."""
        uses_rates = (self.variant.weighting is not w_equal
                      or self.variant.schedule is a_log_lambda)
        if not uses_rates:
            return None
        if self.variant.weighting is w_equal:
            return np.array([centrifugal_rate(X, self.leader_x[0], self.flags.nan_guard)])
        return centrifugal_rate(X, self.leader_x, nan_guard=self.flags.nan_guard)

    def convergence_factor(self, lam_alpha):
        """Return the convergence factor ``a`` of the current iteration."""
        t, T = self.nit, self.max_iter
        if self.flags.constant_a:
            return 2.0 - 2.0 / T                                     # B2
        return self.variant.schedule(t, T, lam_alpha, self.flags)

    def _ask(self):
        return self.clip(self.X)

    def _tell(self, X, f):
        update_leaders(f, X, self.leader_f, self.leader_x)
        if not self.flags.origin_leaders:
            unset = ~np.isfinite(self.leader_f)
            if unset.any():
                self.leader_x[unset] = X[int(np.argmin(f))]
        lam = self._rates(X)
        a = self.convergence_factor(math.nan if lam is None else float(lam[0]))
        weights = self.variant.weighting(lam, self.flags)
        with np.errstate(invalid='ignore'):
            self.X = encircle(X, self.leader_x, a, weights, self.rng,
                              div3_bug=self.flags.div3_bug)
        self.a_history.append(a)
        self._end_iteration()
