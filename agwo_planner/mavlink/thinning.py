# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Thin a dense planned path to the few waypoints a vehicle needs, verified as flown.

A vehicle flies a mission as straight legs between its items, with the altitude
changing linearly along each leg, not along the planner's dense spline, so the thinned
polyline is what must be safe.  Two things bound it:

* the deviation from the dense path: every dense point between two kept points lies
  within ``max_deviation_h_m`` horizontally of the leg between them, and within
  ``max_deviation_v_m`` vertically of the leg's altitude at that point (the point is
  projected horizontally onto the leg, where the leg's altitude is interpolated);
* ``is_safe(points) -> (ok, reason)``, the caller's check of the whole polyline (the
  planner's verifier of straight legs against terrain, no-fly zones and limits, and the
  threat and cost criteria of :mod:`agwo_planner.mavlink.flight`).

:func:`thin_path` only ever returns a polyline for which ``is_safe`` returned True and
the deviation bounds hold, and raises :class:`UnsafePathError` otherwise.
"""

import numpy as np

#: Default largest horizontal distance (m) of a dense path point to its mission leg.
DEFAULT_MAX_DEVIATION_H_M = 10.0
#: Default largest vertical distance (m) of a dense path point to its mission leg.
DEFAULT_MAX_DEVIATION_V_M = 5.0
#: Default largest number of points of a thinned polyline.
DEFAULT_MAX_POINTS = 50
# Bound refinements tried when the Douglas-Peucker result is unsafe (halving each).
_REFINEMENTS = 8
# Whole-polyline checks allowed per kept point while greedily merging.
_MERGE_CALLS_PER_POINT = 4


class UnsafePathError(RuntimeError):
    """
    No safe thinned polyline exists under the requested limits.

    Attributes
    ----------
    reason : str
        The verifier's reason (or the limit that could not be met).

    """

    def __init__(self, message, reason=''):
        super().__init__(message)
        self.reason = reason


def _check_path(path):
    arr = np.asarray(path, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f'path must have shape (n, 3), got {np.shape(path)}')
    if len(arr) < 2:
        raise ValueError(f'path must have at least 2 points, got {len(arr)}')
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise ValueError(f'path must be finite, point {bad} is {arr[bad].tolist()}')
    return arr


def _check_bound(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not np.isfinite(value) or value < 0:
        raise ValueError(f'{name} must be a finite number of metres >= 0, got {value!r}')
    return float(value)


def leg_deviation(points, a, b):
    """
    Return the horizontal and vertical distances of ``points`` to the leg from ``a`` to ``b``.

    Each point is projected horizontally onto the leg (clamped to its ends); the
    horizontal deviation is the distance to that foot, the vertical one the difference
    to the leg's altitude there (altitude linear along the leg, as an autopilot flies
    it).  A vertical leg is parametrised by its altitude instead.

    Parameters
    ----------
    points : numpy.ndarray
        Points ``(n, 3)``.
    a, b : numpy.ndarray
        Leg ends ``(3,)``.

    Returns
    -------
    tuple of numpy.ndarray
        ``(horizontal (n,), vertical (n,))`` in metres.

    """
    ab = b[:2] - a[:2]
    denom = float(ab @ ab)
    if denom > 0.0:
        t = np.clip((points[:, :2] - a[:2]) @ ab / denom, 0.0, 1.0)
    elif b[2] != a[2]:
        t = np.clip((points[:, 2] - a[2]) / (b[2] - a[2]), 0.0, 1.0)
    else:
        t = np.zeros(len(points))
    horizontal = np.hypot(*(points[:, :2] - (a[:2] + t[:, None] * ab)).T)
    vertical = np.abs(points[:, 2] - (a[2] + t * (b[2] - a[2])))
    return horizontal, vertical


def path_deviation(path, keep):
    """
    Return the largest horizontal and vertical deviation of a dense path from its thinning.

    Parameters
    ----------
    path : array_like
        Dense path ``(n, 3)``.
    keep : array_like of int
        Sorted indices of the kept points (first and last included).

    Returns
    -------
    tuple of float
        ``(max horizontal, max vertical)`` in metres, over every dense point.

    """
    pts = _check_path(path)
    keep = np.asarray(keep, dtype=int)
    worst_h = worst_v = 0.0
    for i, j in zip(keep[:-1], keep[1:]):
        if j - i >= 2:
            h, v = leg_deviation(pts[i + 1:j], pts[i], pts[j])
            worst_h, worst_v = max(worst_h, float(h.max())), max(worst_v, float(v.max()))
    return worst_h, worst_v


def _score(pts, i, j, bound_h, bound_v):
    """Return ``(max ratio to the bounds, index of the worst point)`` for leg i-j."""
    if j - i < 2:
        return 0.0, i
    h, v = leg_deviation(pts[i + 1:j], pts[i], pts[j])
    with np.errstate(divide='ignore', invalid='ignore'):
        rh = np.where(h > 0, h / bound_h, 0.0) if bound_h > 0 else np.where(h > 0, np.inf, 0.0)
        rv = np.where(v > 0, v / bound_v, 0.0) if bound_v > 0 else np.where(v > 0, np.inf, 0.0)
    ratio = np.maximum(rh, rv)
    k = int(np.argmax(ratio))
    return float(ratio[k]), i + 1 + k


def douglas_peucker(path, max_deviation_h_m, max_deviation_v_m=None):
    """
    Return the indices kept by Douglas-Peucker with a horizontal and a vertical bound.

    Parameters
    ----------
    path : array_like
        Points of shape ``(n, 3)``.
    max_deviation_h_m : float
        Largest horizontal distance (m) of a dropped point to its leg.
    max_deviation_v_m : float, optional
        Largest vertical distance (m) of a dropped point to its leg's altitude; default
        ``max_deviation_h_m``.

    Returns
    -------
    numpy.ndarray
        Sorted indices into ``path``, always including ``0`` and ``n - 1``.

    """
    pts = _check_path(path)
    bound_h = _check_bound('max_deviation_h_m', max_deviation_h_m)
    bound_v = bound_h if max_deviation_v_m is None else \
        _check_bound('max_deviation_v_m', max_deviation_v_m)
    keep = np.zeros(len(pts), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        ratio, m = _score(pts, i, j, bound_h, bound_v)
        if ratio > 1.0:
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return np.flatnonzero(keep)


def _split_until_safe(pts, is_safe, bound_h, bound_v):
    """Return the indices of a top-down split whose legs are in bounds and safe alone."""
    keep = np.zeros(len(pts), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        ratio, m = _score(pts, i, j, bound_h, bound_v)
        if ratio > 1.0 or not _call(is_safe, pts[[i, j]])[0]:
            if not i < m < j:
                m = (i + j) // 2
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return np.flatnonzero(keep)


def _call(is_safe, points):
    verdict = is_safe(np.array(points, dtype=float))
    if isinstance(verdict, tuple):
        ok, reason = (verdict + ('',))[:2]
    else:
        ok, reason = verdict, ''
    return bool(ok), str(reason)


def thin_path_indices(path, is_safe, *, max_items=DEFAULT_MAX_POINTS,
                      max_deviation_h_m=DEFAULT_MAX_DEVIATION_H_M,
                      max_deviation_v_m=DEFAULT_MAX_DEVIATION_V_M):
    """Return the indices into ``path`` of the points :func:`thin_path` keeps (same arguments)."""
    pts = _check_path(path)
    if not callable(is_safe):
        raise ValueError(f'is_safe must be callable, got {is_safe!r}')
    if isinstance(max_items, bool) or not isinstance(max_items, (int, np.integer)) \
            or max_items < 2:
        raise ValueError(f'max_items must be an integer >= 2, got {max_items!r}')
    bound_h = _check_bound('max_deviation_h_m', max_deviation_h_m)
    bound_v = _check_bound('max_deviation_v_m', max_deviation_v_m)

    ok, reason = _call(is_safe, pts)
    if not ok:
        raise UnsafePathError(f'the unthinned path is not safe: {reason}', reason)

    # 1. Top-down splitting: a leg is split at its worst point while it is outside the
    # bounds or unsafe on its own (legs between neighbouring dense points are parts of the
    # safe path, so this ends); then the whole polyline is checked (turns at vertices,
    # total cost).  If that fails, Douglas-Peucker with bounds halved until safe.
    idx = _split_until_safe(pts, is_safe, bound_h, bound_v)
    ok, reason = _call(is_safe, pts[idx])
    if not ok:
        idx = np.arange(len(pts))
        scale = 0.5
        for _ in range(_REFINEMENTS):
            cand = douglas_peucker(pts, bound_h * scale, bound_v * scale)
            if len(cand) == len(pts):
                break
            ok, reason = _call(is_safe, pts[cand])
            if ok:
                idx = cand
                break
            scale /= 2.0
    keep = [int(i) for i in idx]

    # 2. Greedy merging within the bounds: the interior point whose removal moves the
    # polyline least (relative to the bounds) is dropped while the result stays safe.
    # A removal rejected once for the same neighbourhood is not retried: this only
    # skips safe removals, it never accepts an unchecked polyline.
    rejected = set()
    calls_left = _MERGE_CALLS_PER_POINT * len(keep)       # a bounded number of checks
    while len(keep) > 2 and calls_left > 0:
        order = []
        for pos in range(1, len(keep) - 1):
            ratio, _ = _score(pts, keep[pos - 1], keep[pos + 1], bound_h, bound_v)
            if ratio <= 1.0:
                order.append((ratio, pos))
        order.sort()
        removed = False
        for _, pos in order:
            key = (keep[max(pos - 2, 0)], keep[pos - 1], keep[pos], keep[pos + 1],
                   keep[min(pos + 2, len(keep) - 1)])
            if key in rejected:
                continue
            if calls_left <= 0:
                break
            calls_left -= 1
            trial = keep[:pos] + keep[pos + 1:]
            ok, _ = _call(is_safe, pts[trial])
            if ok:
                keep = trial
                removed = True
                break
            rejected.add(key)
        if not removed:
            break

    if len(keep) > max_items:
        raise UnsafePathError(
            f'no safe polyline within {bound_h:g} m horizontally and {bound_v:g} m '
            f'vertically of the path has at most {max_items} points: the shortest one has '
            f'{len(keep)}; raise the item limit or the deviation bounds', 'too many waypoints')
    return np.asarray(keep, dtype=int)


def thin_path(path, is_safe, *, max_items=DEFAULT_MAX_POINTS,
              max_deviation_h_m=DEFAULT_MAX_DEVIATION_H_M,
              max_deviation_v_m=DEFAULT_MAX_DEVIATION_V_M):
    """
    Reduce a dense path to few waypoints whose straight legs pass ``is_safe``.

    1. The unthinned path must pass ``is_safe``; otherwise nothing can be thinned.
    2. Top-down splitting: starting from the straight start-goal leg, a leg is split
       at its worst dense point while that point is outside the horizontal or vertical
       bound or the leg alone fails ``is_safe``; the polyline is then checked whole.
       Only if that fails (a turn limit, the total cost): Douglas-Peucker with the
       bounds halved until the polyline is safe (in the limit, the unthinned path).
    3. Greedy merging: the interior point whose removal moves the polyline least is
       dropped, as long as every dense point stays within the bounds of its leg and the
       result still passes ``is_safe`` (at most four whole checks per kept point).
    4. The result must have at most ``max_items`` points.

    Parameters
    ----------
    path : array_like
        Dense path of shape ``(n, 3)`` (map-frame metres), ``n >= 2``.
    is_safe : callable
        ``is_safe(points) -> (ok, reason)`` for a polyline ``(k, 3)`` flown as straight
        legs; a bare bool is accepted too.
    max_items : int
        Largest number of points of the result (endpoints included), >= 2.
    max_deviation_h_m : float
        Largest horizontal distance (m) of any dense point to its leg, >= 0.
    max_deviation_v_m : float
        Largest vertical distance (m) of any dense point to its leg, >= 0.

    Returns
    -------
    numpy.ndarray
        The thinned polyline ``(k, 3)``, a subset of ``path`` with both endpoints, for
        which the last ``is_safe`` call returned True.

    Raises
    ------
    ValueError
        If an argument is malformed.
    UnsafePathError
        If ``is_safe`` rejects the unthinned path, or no safe polyline within the
        bounds has at most ``max_items`` points.

    """
    keep = thin_path_indices(path, is_safe, max_items=max_items,
                             max_deviation_h_m=max_deviation_h_m,
                             max_deviation_v_m=max_deviation_v_m)
    return _check_path(path)[keep].copy()
