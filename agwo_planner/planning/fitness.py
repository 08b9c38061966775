# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The fitness of eqs. 4-9 and the crash probability of eq. 7 for an arbitrary polyline.

The planner's search (:mod:`agwo_planner.planning.cost`) scores spline samples; a
mission is a polyline flown as straight legs.  To compare the two on equal terms both
are scored here by one function, at one sampling (``spacing`` metres along the legs):

* fuel (eq. 5): ``delta_f * c1 * L_km``;
* threat (eqs. 8-9): ``delta_t * sum_k J_Tk``, ``J_Tk`` the length-weighted mean
  (trapezoidal) crash probability of eq. 7 under mountain ``k``;
* total (eq. 4): fuel + threat (no search penalty: feasibility is the verifier's job).

:func:`max_crash_probability` gives the largest eq. 7 probability of any cone at any
sample, optionally at the worst point of a track envelope (``h_m`` horizontally,
``v_m`` vertically): the probability grows towards the cone axis and downwards, so the
worst point is ``h_m`` closer to the axis and ``v_m`` lower.
"""

from dataclasses import dataclass
from typing import Tuple

from agwo_planner.env.model import crash_probability
from agwo_planner.planning.cost import CostWeights
from agwo_planner.planning.verify import densify
import numpy as np


@dataclass(frozen=True)
class Fitness:
    """
    Fitness of one polyline (eqs. 4-9).

    Attributes
    ----------
    total : float
        ``fuel + threat`` (eq. 4).
    fuel : float
        ``delta_f * c1 * L_km`` (eq. 5).
    threat : float
        ``delta_t * sum_k J_Tk`` (eqs. 8-9).
    length_m : float
        3-D length of the polyline.
    per_cone : tuple of float
        ``J_Tk`` of every cone (mean crash probability along the track).
    n_samples : int
        Samples used.

    """

    total: float
    fuel: float
    threat: float
    length_m: float
    per_cone: Tuple[float, ...] = ()
    n_samples: int = 0


def _samples(points, spacing):
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 1 or not np.all(np.isfinite(pts)):
        raise ValueError(f'points must be finite with shape (m >= 1, 3), got {pts.shape}')
    if not np.isfinite(spacing) or spacing <= 0:
        raise ValueError(f'spacing must be a positive number of metres, got {spacing!r}')
    return pts if len(pts) == 1 else densify(pts, float(spacing))


def _probabilities(env, samples, d_t_min, d_t_max, h_m=0.0, v_m=0.0):
    """Return the ``(n, k)`` eq. 7 probabilities, at the worst point of the envelope."""
    cones = env.cone_array()
    if len(cones) == 0:
        return np.zeros((len(samples), 0))
    d = np.hypot(samples[:, :1] - cones[:, 0], samples[:, 1:2] - cones[:, 1])
    return crash_probability(np.maximum(d - h_m, 0.0), samples[:, 2:3] - v_m, cones,
                             d_t_min, d_t_max)


def polyline_fitness(env, points, *, d_t_min, d_t_max, weights=CostWeights(), spacing):
    """
    Return the fitness of eqs. 4-9 of a polyline flown as straight legs.

    Parameters
    ----------
    env : Environment
        The cones (eqs. 6-7).
    points : array_like
        Vertices ``(m, 3)`` in map metres.
    d_t_min, d_t_max : float
        Distances of eq. 7 in metres.
    weights : CostWeights
        delta_f, delta_t and c1.
    spacing : float
        Largest distance between samples along the legs (m); use the same value for
        polylines that are compared.

    Returns
    -------
    Fitness
        The breakdown.

    Raises
    ------
    ValueError
        If ``points`` or ``spacing`` are malformed.

    """
    s = _samples(points, spacing)
    seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
    length = float(seg.sum())
    p = _probabilities(env, s, d_t_min, d_t_max)
    if length > 0 and p.shape[1]:
        per_cone = (0.5 * (p[1:] + p[:-1]) * seg[:, None]).sum(0) / length    # eq. 8
    else:
        per_cone = np.zeros(p.shape[1])
    fuel = weights.fuel * weights.fuel_per_km * length / 1000.0                # eq. 5
    threat = weights.threat * float(per_cone.sum())                            # eq. 9
    return Fitness(fuel + threat, fuel, threat, length,
                   tuple(float(v) for v in per_cone), len(s))


def crash_probabilities(env, points, *, d_t_min, d_t_max, spacing, h_m=0.0, v_m=0.0):
    """Return ``(samples, largest eq. 7 probability at each)`` (see max_crash_probability)."""
    s = _samples(points, spacing)
    p = _probabilities(env, s, d_t_min, d_t_max, float(h_m), float(v_m))
    return s, (p.max(axis=1) if p.shape[1] else np.zeros(len(s)))


def max_crash_probability(env, points, *, d_t_min, d_t_max, spacing, h_m=0.0, v_m=0.0):
    """
    Return the largest eq. 7 crash probability along a polyline and where it occurs.

    Parameters
    ----------
    env : Environment
        The cones.
    points : array_like
        Vertices ``(m, 3)``; a single point is allowed.
    d_t_min, d_t_max : float
        Distances of eq. 7.
    spacing : float
        Largest sample spacing in metres.
    h_m, v_m : float
        Track envelope half-widths (the worst point of the envelope is scored).

    Returns
    -------
    tuple
        ``(probability, (x, y, z) of the worst sample)``.

    """
    s, p = crash_probabilities(env, points, d_t_min=d_t_min, d_t_max=d_t_max,
                               spacing=spacing, h_m=h_m, v_m=v_m)
    k = int(np.argmax(p))
    return float(p[k]), tuple(float(v) for v in s[k])
