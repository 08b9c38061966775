# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Decision vector <-> waypoints, and the spline that turns waypoints into a path.

Two encodings are available:

``stations`` (default)
    ``n`` waypoints sit at fixed stations ``u_k = k / (n + 1)`` along the horizontal
    start-goal axis.  Each has a free lateral offset ``l_k`` (metres, positive to
    the left of the axis) and a free absolute altitude ``z_k``.  The decision
    vector is ``[l_1 .. l_n, z_1 .. z_n]``.  Waypoints can never swap order or
    collapse, and the box centre (the straight line at mid altitude) is not the
    optimum of a blocked scenario.
``free3d``
    ``n`` free waypoints ``[x_1, y_1, z_1, ..., x_n, y_n, z_n]`` inside the map.

In both, the path is a natural cubic spline through start, waypoints and goal
over a uniform parameter, sampled at fixed parameter values.  The spline is
linear in its knots, so sampling is one matrix product ``B @ knots`` with a
basis ``B`` computed once.
"""

from dataclasses import dataclass
import math

from agwo_planner.limits import MAX_PATH_POSES
import numpy as np

ENCODINGS = ('stations', 'free3d')
#: Waypoints of an encoding when none are asked for (the planner's unseeded default).
DEFAULT_WAYPOINTS = 8


def spline_basis(n_knots, samples):
    """
    Return the natural cubic spline basis for uniformly spaced knots.

    Parameters
    ----------
    n_knots : int
        Number of knots (start, waypoints, goal).
    samples : int or numpy.ndarray
        Number of uniformly spaced samples in [0, 1], or the sample parameters.

    Returns
    -------
    numpy.ndarray
        ``B`` of shape ``(n_samples, n_knots)``: ``points = B @ knots``.

    """
    u_knots = np.linspace(0.0, 1.0, n_knots)
    u = np.linspace(0.0, 1.0, samples) if np.isscalar(samples) else np.asarray(samples)
    if n_knots == 2:
        return np.stack([1.0 - u, u], axis=1)
    from scipy.interpolate import CubicSpline     # lazy: scipy.interpolate costs ~0.1-0.3 s

    spline = CubicSpline(u_knots, np.eye(n_knots), bc_type='natural')
    basis = spline(u)
    basis[0] = 0.0
    basis[0, 0] = 1.0
    basis[-1] = 0.0
    basis[-1, -1] = 1.0
    return np.ascontiguousarray(basis)


def sample_spline(knots, spacing, max_points=MAX_PATH_POSES):
    """
    Return the spline through ``knots`` sampled with at most ``spacing`` metres between samples.

    Parameters
    ----------
    knots : numpy.ndarray
        Knots of shape ``(K, 3)``.
    spacing : float
        Maximum distance between consecutive samples in metres.
    max_points : int
        Cap on the number of samples: a path longer than ``spacing * max_points``
        gets ``max_points`` samples, further apart than ``spacing``.

    Returns
    -------
    numpy.ndarray
        Samples of shape ``(M, 3)``, first and last equal to the first and last knot.

    """
    knots = np.asarray(knots, dtype=float)
    coarse = spline_basis(len(knots), 512) @ knots
    approx_length = float(np.linalg.norm(np.diff(coarse, axis=0), axis=1).sum())
    n = 2
    while True:
        n = min(max(n, int(math.ceil(1.3 * approx_length / spacing)) + 2), max_points)
        points = spline_basis(len(knots), n) @ knots
        step = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if step.max() <= spacing or n >= max_points:
            return points
        n = int(n * step.max() / spacing * 1.05) + 2


def _axis_frame(start, goal):
    delta = goal[:2] - start[:2]
    length = float(np.hypot(*delta))
    if length <= 0.0:
        raise ValueError('start and goal must differ horizontally')
    along = delta / length
    normal = np.array([-along[1], along[0]])
    return along, normal, length


def _segment_in_box(point, direction, extent, margin):
    """Return the parameter interval [lo, hi] where point + t * direction stays in the box."""
    xmin, xmax, ymin, ymax = extent
    lows = [xmin + margin, ymin + margin]
    highs = [xmax - margin, ymax - margin]
    lo, hi = -math.inf, math.inf
    for axis in range(2):
        if abs(direction[axis]) < 1e-12:
            if not lows[axis] <= point[axis] <= highs[axis]:
                return 0.0, 0.0
            continue
        t1 = (lows[axis] - point[axis]) / direction[axis]
        t2 = (highs[axis] - point[axis]) / direction[axis]
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    if lo > hi:
        return 0.0, 0.0
    return lo, hi


@dataclass(frozen=True)
class PathEncoding:
    """
    Map decision vectors to spline knots.

    Attributes
    ----------
    kind : str
        ``'stations'`` or ``'free3d'``.
    start, goal : numpy.ndarray
        End points, shape ``(3,)``.
    n_waypoints : int
        Number of free waypoints.
    bounds : numpy.ndarray
        Search box of the decision vector, shape ``(n_dim, 2)``.

    """

    kind: str
    start: np.ndarray
    goal: np.ndarray
    n_waypoints: int
    bounds: np.ndarray

    def __post_init__(self):
        """Precompute the station geometry used by :meth:`decode`."""
        if self.kind == 'stations':
            along, normal, length = _axis_frame(self.start, self.goal)
            u = np.arange(1, self.n_waypoints + 1) / (self.n_waypoints + 1)
            object.__setattr__(self, '_stations', self.start[:2] + (u * length)[:, None] * along)
            object.__setattr__(self, '_normal', normal)

    @property
    def n_dim(self):
        """Return the length of a decision vector."""
        return self.bounds.shape[0]

    @property
    def n_knots(self):
        """Return the number of spline knots (waypoints plus start and goal)."""
        return self.n_waypoints + 2

    @classmethod
    def build(cls, kind, start, goal, n_waypoints, extent, z_range, margin=0.0):
        """
        Create an encoding for a start, a goal and a planning area.

        Parameters
        ----------
        kind : str
            ``'stations'`` or ``'free3d'``; ``'auto'`` (the planner's default, resolved
            there from the route) means ``'stations'`` here.
        start, goal : array_like
            End points ``(x, y, z)`` in metres.
        n_waypoints : int or None
            Number of free waypoints (>= 1); None means :data:`DEFAULT_WAYPOINTS`.
        extent : tuple
            ``(xmin, xmax, ymin, ymax)`` of the map.
        z_range : tuple
            ``(z_low, z_high)`` allowed for waypoint altitudes.
        margin : float
            Keep waypoints this far inside the map edge (metres).

        Returns
        -------
        PathEncoding
            The encoding.

        Raises
        ------
        ValueError
            On an unknown kind, too few waypoints or an empty altitude range.

        """
        kind = 'stations' if kind == 'auto' else kind
        n_waypoints = DEFAULT_WAYPOINTS if n_waypoints is None else n_waypoints
        if kind not in ENCODINGS:
            raise ValueError(f'encoding must be one of {ENCODINGS}, got {kind!r}')
        if isinstance(n_waypoints, bool) or not isinstance(n_waypoints, (int, np.integer)) \
                or n_waypoints < 1:
            raise ValueError(f'n_waypoints must be an integer >= 1, got {n_waypoints!r}')
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        z_low, z_high = float(z_range[0]), float(z_range[1])
        if not z_low < z_high:
            raise ValueError(f'empty altitude range for waypoints: [{z_low}, {z_high}]')
        n = int(n_waypoints)
        if kind == 'stations':
            along, normal, length = _axis_frame(start, goal)
            lateral = []
            for k in range(1, n + 1):
                base = start[:2] + along * length * k / (n + 1)
                lo, hi = _segment_in_box(base, normal, extent, margin)
                lateral.append((lo, hi))
            bounds = np.array(lateral + [(z_low, z_high)] * n, dtype=float)
        else:
            xmin, xmax, ymin, ymax = extent
            box = [(xmin + margin, xmax - margin), (ymin + margin, ymax - margin),
                   (z_low, z_high)]
            bounds = np.array(box * n, dtype=float)
        return cls(kind, start, goal, n, bounds)

    def affine(self):
        """
        Return ``(M, c)`` with ``knots.reshape(n_pop, -1) = X @ M + c`` (decoding is affine).

        Returns
        -------
        tuple of numpy.ndarray
            ``M`` of shape ``(n_dim, 3 (n + 2))`` and ``c`` of shape ``(3 (n + 2),)``.

        """
        n = self.n_waypoints
        M = np.zeros((self.n_dim, 3 * (n + 2)))
        c = np.zeros(3 * (n + 2))
        c[:3] = self.start
        c[-3:] = self.goal
        for k in range(n):
            col = 3 * (k + 1)
            if self.kind == 'stations':
                c[col:col + 2] = self._stations[k]
                M[k, col:col + 2] = self._normal
                M[n + k, col + 2] = 1.0
            else:
                M[3 * k:3 * k + 3, col:col + 3] = np.eye(3)
        return M, c

    def decode(self, X):
        """
        Return spline knots for a population of decision vectors.

        Parameters
        ----------
        X : numpy.ndarray
            Decision vectors, shape ``(n_pop, n_dim)``.

        Returns
        -------
        numpy.ndarray
            Knots of shape ``(n_pop, n_waypoints + 2, 3)``: start, waypoints, goal.

        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n_pop, n = X.shape[0], self.n_waypoints
        knots = np.empty((n_pop, n + 2, 3))
        knots[:, 0] = self.start
        knots[:, -1] = self.goal
        if self.kind == 'stations':
            knots[:, 1:-1, :2] = self._stations + X[:, :n, None] * self._normal
            knots[:, 1:-1, 2] = X[:, n:]
        else:
            knots[:, 1:-1] = X.reshape(n_pop, n, 3)
        return knots

    def encode(self, path):
        """
        Return the decision vector whose waypoints lie on a given path (for warm starts).

        Parameters
        ----------
        path : array_like
            A previous path of shape ``(m, 3)``, ordered from start to goal.

        Returns
        -------
        numpy.ndarray
            Decision vector of shape ``(n_dim,)``, clipped to the bounds.

        """
        path = np.asarray(path, dtype=float)
        if path.ndim != 2 or path.shape[1] != 3 or len(path) < 2:
            raise ValueError(f'warm-start path must have shape (m >= 2, 3), got {path.shape}')
        n = self.n_waypoints
        if self.kind == 'stations':
            along, normal, length = _axis_frame(self.start, self.goal)
            rel = path[:, :2] - self.start[:2]
            s = rel @ along
            order = np.argsort(s, kind='stable')
            s_sorted = s[order]
            stations = np.arange(1, n + 1) / (n + 1) * length
            lateral = np.interp(stations, s_sorted, (rel @ normal)[order])
            z = np.interp(stations, s_sorted, path[order, 2])
            x = np.concatenate([lateral, z])
        else:
            seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
            arc = np.concatenate([[0.0], np.cumsum(seg)])
            targets = np.arange(1, n + 1) / (n + 1) * arc[-1]
            x = np.stack([np.interp(targets, arc, path[:, d]) for d in range(3)], axis=1)
            x = x.reshape(-1)
        return np.clip(x, self.bounds[:, 0], self.bounds[:, 1])
