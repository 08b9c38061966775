# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Figures of a plan: 3-D view (paper Fig. 7), top view (Fig. 8), convergence (Fig. 9).

Also the altitude profile (:func:`plot_profile`): the path's altitude over the distance
flown, above the terrain under it, with the ``d_t_min`` clearance band and the threat
exposure (eq. 7).  Every figure takes ``start``, ``goal`` and ``failed`` so that a failed
plan is drawn as one: end points labelled, no path, the failure in the title.
"""

from pathlib import Path

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402, I100  (the backend must be chosen first)
import numpy as np  # noqa: E402

_FAILED_COLOUR = 'darkred'
_COLOURS = ('tab:red', 'tab:blue', 'tab:green', 'tab:orange', 'tab:purple', 'tab:brown',
            'tab:pink', 'tab:olive', 'tab:cyan', 'tab:gray')


def _terrain_mesh(env, max_nodes=160):
    grid = env.terrain
    ny, nx = grid.shape
    step = max(1, int(np.ceil(max(nx, ny) / max_nodes)))
    xs, ys = grid.node_coordinates()
    return xs[::step], ys[::step], grid.heights[::step, ::step]


def _paths_of(paths):
    if isinstance(paths, dict):
        return list(paths.items())
    return [('path', paths)]


def _title(ax, title, failed):
    """Set the title; a failed plan's reason goes in red under it."""
    if failed:
        text = f'{title}\n{failed}' if title else failed
        ax.set_title(_wrap(text), color=_FAILED_COLOUR, fontsize=10)
    elif title:
        ax.set_title(title)


def _wrap(text, width=90):
    import textwrap

    return '\n'.join(textwrap.fill(line, width) for line in str(text).split('\n'))


def _legend(ax, **kwargs):
    """Draw the legend only when something is labelled (no matplotlib warning)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, **kwargs)


def _end_points(paths, start, goal):
    """Return the start and goal to mark: given ones, else the first path's ends."""
    for _, path in _paths_of(paths):
        path = np.asarray(path)
        if len(path):
            start = path[0] if start is None else start
            goal = path[-1] if goal is None else goal
            break
    as_array = (lambda p: None if p is None else np.asarray(p, dtype=float).reshape(3))
    return as_array(start), as_array(goal)


def plot_3d(env, paths, filename, title=None, km=True, *, start=None, goal=None,
            failed=None):
    """
    Draw terrain, threat cones and paths in 3-D (like the paper's Figure 7).

    Parameters
    ----------
    env : Environment
        The environment.
    paths : numpy.ndarray or dict
        One path ``(m, 3)`` or ``{label: path}``.
    filename : str or pathlib.Path
        PNG file to write.
    title : str, optional
        Figure title.
    km : bool
        Label axes in km instead of metres.
    start, goal : array_like, optional
        End points ``(x, y, z)`` to mark (default: the first path's ends).
    failed : str, optional
        The failure of a plan without a path, shown under the title.

    Returns
    -------
    pathlib.Path
        The written file.

    """
    scale = 1e-3 if km else 1.0
    start, goal = _end_points(paths, start, goal)
    xs, ys, zs = _terrain_mesh(env)
    gx, gy = np.meshgrid(xs, ys)
    fig = plt.figure(figsize=(9, 6.5))
    ax = fig.add_subplot(111, projection='3d')
    ax.plot_surface(gx * scale, gy * scale, zs * scale, cmap='terrain', linewidth=0,
                    antialiased=False, alpha=0.75, rcount=80, ccount=80)
    for k, (label, path) in enumerate(_paths_of(paths)):
        path = np.asarray(path)
        if len(path) == 0:
            continue
        ax.plot(path[:, 0] * scale, path[:, 1] * scale, path[:, 2] * scale,
                color=_COLOURS[k % len(_COLOURS)], linewidth=2.2, label=label, zorder=10)
    for point, marker, name in ((start, 'o', 'start'), (goal, '*', 'goal')):
        if point is not None:
            ax.scatter(*(point * scale), color='black', marker=marker,
                       s=40 if marker == 'o' else 120, label=name, depthshade=False, zorder=11)
            ax.text(*(point * scale), f'  {name[0].upper()}', fontsize=11, weight='bold',
                    zorder=12)
    unit = 'km' if km else 'm'
    ax.set_xlabel(f'x ({unit})')
    ax.set_ylabel(f'y ({unit})')
    ax.set_zlabel(f'z ({unit})')
    ax.view_init(elev=38, azim=-115)
    _title(ax, title, failed)
    _legend(ax, loc='upper left')
    return _save(fig, filename)


def plot_top(env, paths, filename, title=None, km=True, d_t_max=None, *, start=None,
             goal=None, failed=None):
    """
    Draw the top view with terrain contours, cones, no-fly zones and paths (Figure 8).

    Parameters
    ----------
    env : Environment
        The environment.
    paths : numpy.ndarray or dict
        One path ``(m, 3)`` or ``{label: path}``.
    filename : str or pathlib.Path
        PNG file to write.
    title : str, optional
        Figure title.
    km : bool
        Label axes in km instead of metres.
    d_t_max : float, optional
        If given, draw each cone's influence radius at its base plus ``d_t_max``.
    start, goal : array_like, optional
        End points ``(x, y, z)`` to mark (default: the first path's ends).
    failed : str, optional
        The failure of a plan without a path, shown under the title.

    Returns
    -------
    pathlib.Path
        The written file.

    """
    scale = 1e-3 if km else 1.0
    start, goal = _end_points(paths, start, goal)
    xs, ys, zs = _terrain_mesh(env, max_nodes=400)
    fig, ax = plt.subplots(figsize=(8.5, 7))
    filled = ax.contourf(xs * scale, ys * scale, zs, levels=24, cmap='terrain')
    ax.contour(xs * scale, ys * scale, zs, levels=12, colors='k', linewidths=0.4, alpha=0.5)
    fig.colorbar(filled, ax=ax, label='fused terrain Z (m)')
    cone_label = ('threat cone, foot + d_t_max' if d_t_max else 'threat cone foot')
    for k, cone in enumerate(env.cones):
        radius = cone.base_radius + (d_t_max or 0.0)
        ax.add_patch(plt.Circle((cone.x * scale, cone.y * scale), radius * scale, fill=False,
                                linestyle='--', color='darkred', linewidth=0.9,
                                label=None if k else cone_label))
    for k, zone in enumerate(env.no_fly):
        ax.add_patch(plt.Circle((zone.x * scale, zone.y * scale), zone.radius * scale,
                                color='red', alpha=0.35, label=None if k else 'no-fly zone'))
    for k, (label, path) in enumerate(_paths_of(paths)):
        path = np.asarray(path)
        if len(path) == 0:
            continue
        ax.plot(path[:, 0] * scale, path[:, 1] * scale, color=_COLOURS[k % len(_COLOURS)],
                linewidth=2.0, label=label)
    for point, marker, name in ((start, 'o', 'start'), (goal, '*', 'goal')):
        if point is not None:
            ax.plot(point[0] * scale, point[1] * scale, 'k' + marker, label=name,
                    markersize=7 if marker == 'o' else 14, clip_on=False, zorder=5)
            ax.annotate(name[0].upper(), (point[0] * scale, point[1] * scale),
                        xytext=(6, 6), textcoords='offset points', weight='bold',
                        annotation_clip=False)
    unit = 'km' if km else 'm'
    ax.set_xlabel(f'x ({unit})')
    ax.set_ylabel(f'y ({unit})')
    ax.set_aspect('equal')
    xmin, xmax, ymin, ymax = env.extent
    pad = 0.02 * max(xmax - xmin, ymax - ymin)     # room for markers on the map edge
    ax.set_xlim((xmin - pad) * scale, (xmax + pad) * scale)
    ax.set_ylim((ymin - pad) * scale, (ymax + pad) * scale)
    _title(ax, title, failed)
    _legend(ax, loc='upper right', fontsize=8, framealpha=0.85)
    return _save(fig, filename)


def plot_profile(env, path, filename, *, d_t_min, d_t_max=None, title=None, km=True,
                 start=None, goal=None, failed=None, samples=2000):
    """
    Draw the path's altitude over the distance flown, above the terrain under it.

    The fused terrain Z (eq. 3) and, for rasters, the raw DEM are drawn under the path,
    the band from Z to Z + ``d_t_min`` (the clearance the verifier demands) is shaded,
    and so are the stretches where the path is exposed to a threat (eq. 7 crash
    probability > 0, with its value on a second axis).  A failed plan (empty ``path``)
    shows the terrain along the straight line from ``start`` to ``goal``.

    Parameters
    ----------
    env : Environment
        The environment.
    path : array_like
        Path points ``(m, 3)``; may be empty for a failed plan.
    filename : str or pathlib.Path
        PNG file to write.
    d_t_min : float
        Minimum clearance above the fused terrain (m).
    d_t_max : float, optional
        Threat distance of eq. 7; no threat exposure is drawn without it.
    title : str, optional
        Figure title.
    km : bool
        Distance axis in km instead of metres.
    start, goal : array_like, optional
        End points ``(x, y, z)``; required when ``path`` is empty.
    failed : str, optional
        The failure of a plan without a path, shown under the title.
    samples : int
        Points along the path at which the terrain is evaluated.

    Returns
    -------
    pathlib.Path
        The written file.

    """
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    has_path = len(path) >= 2
    if not has_path:
        if start is None or goal is None:
            raise ValueError('plot_profile needs a path or both start and goal')
        path = np.array([start, goal], dtype=float).reshape(2, 3)
    # resample by horizontal distance: profile views use distance over ground
    step = np.hypot(*np.diff(path[:, :2], axis=0).T)
    dist = np.concatenate([[0.0], np.cumsum(step)])
    s = np.linspace(0.0, dist[-1], max(2, int(samples)))
    pts = np.column_stack([np.interp(s, dist, path[:, k]) for k in range(3)])
    terrain = env.terrain.height(pts[:, 0], pts[:, 1])
    scale = 1e-3 if km else 1.0
    fig, ax = plt.subplots(figsize=(9, 4.6))
    floor = float(min(terrain.min(), pts[:, 2].min()))
    floor -= 0.05 * (float(max(terrain.max(), pts[:, 2].max())) - floor + 1.0)
    ax.fill_between(s * scale, floor, terrain, color='tan', alpha=0.8,
                    label='fused terrain Z (eq. 3)')
    dem = getattr(env, 'dem', None)
    if dem is not None:
        ax.plot(s * scale, dem.height(pts[:, 0], pts[:, 1]), color='saddlebrown',
                linewidth=0.8, label='DEM')
    ax.fill_between(s * scale, terrain, terrain + d_t_min, color='orange', alpha=0.45,
                    label=f'clearance band d_t_min = {d_t_min:g} m')
    if has_path:
        ax.plot(s * scale, pts[:, 2], color=_COLOURS[0], linewidth=1.8, label='path altitude')
    else:
        ax.plot(s * scale, pts[:, 2], color=_FAILED_COLOUR, linewidth=1.0, linestyle=':',
                label='straight line start-goal (no path)')
    if d_t_max is not None and len(env.cones):
        risk = env.threat_probability(pts, d_t_min, d_t_max).max(axis=1)
        if np.any(risk > 0):
            ax.fill_between(s * scale, 0, 1, where=risk > 0, color='red', alpha=0.12,
                            step='mid', transform=ax.get_xaxis_transform(),
                            label='threat exposure (eq. 7 > 0)')
            twin = ax.twinx()
            twin.plot(s * scale, risk, color='red', linewidth=0.8, alpha=0.8)
            twin.set_ylim(0, 1.05)
            twin.set_ylabel('crash probability (eq. 7)', color='red')
    for point, at, marker, name in ((pts[0], s[0], 'o', 'start'),
                                    (pts[-1], s[-1], '*', 'goal')):
        ax.plot(at * scale, point[2], 'k' + marker, markersize=7 if marker == 'o' else 14,
                clip_on=False, zorder=5)
        ax.annotate(name, (at * scale, point[2]), xytext=(0, 9), textcoords='offset points',
                    ha='left' if name == 'start' else 'right', weight='bold')
    ax.set_xlim(0, s[-1] * scale)
    ax.set_ylim(bottom=floor)
    ax.set_xlabel(f'distance along the path, over ground ({"km" if km else "m"})')
    ax.set_ylabel('altitude z (m)')
    ax.grid(alpha=0.3)
    _title(ax, title, failed)
    _legend(ax, loc='upper center', bbox_to_anchor=(0.5, -0.16), fontsize=8, ncol=3)
    return _save(fig, filename)


def plot_convergence(curves, filename, title='Convergence', log=False):
    """
    Draw best-so-far fitness against iteration (like the paper's Figure 9).

    The penalty phase (infeasible paths cost orders of magnitude more than feasible
    ones) would flatten a linear axis, so ``log='auto'`` uses a log axis when every
    value is positive and a symmetric log axis otherwise.

    Parameters
    ----------
    curves : dict
        ``{label: curve}`` with 1-D arrays, or ``{label: 2-D array}`` of runs (mean drawn).
    filename : str or pathlib.Path
        PNG file to write.
    title : str
        Figure title.
    log : bool or str
        Logarithmic y axis: True, False (linear) or ``'auto'`` (log, or symlog when a
        value is <= 0).

    Returns
    -------
    pathlib.Path
        The written file.

    """
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    finite = []
    for k, (label, curve) in enumerate(curves.items()):
        arr = np.asarray(curve, dtype=float)
        if arr.ndim == 2:
            arr = arr.mean(axis=0)
        finite.append(arr[np.isfinite(arr)])
        ax.plot(np.arange(1, len(arr) + 1), arr, color=_COLOURS[k % len(_COLOURS)],
                label=label, linewidth=1.6)
    ax.set_xlabel('iteration')
    values = np.concatenate(finite) if finite else np.zeros(0)
    if log == 'auto':       # a penalty phase spans decades; a feasible-only run does not
        spread = len(values) and np.abs(values).max() > 10.0 * np.abs(values).min()
        log = False if not spread else ('log' if values.min() > 0 else 'symlog')
    if log == 'symlog':
        small = np.abs(values[values != 0]).min() if np.any(values != 0) else 1.0
        ax.set_yscale('symlog', linthresh=max(float(small), 1e-12))
    elif log:
        ax.set_yscale('log')
    scale_name = {'symlog': ', symlog scale', False: ''}.get(log, ', log scale')
    ax.set_ylabel(f'best fitness (search objective){scale_name}')
    ax.set_title(title)
    ax.grid(alpha=0.3, which='both')
    _legend(ax)
    return _save(fig, filename)


def _save(fig, filename):
    path = Path(filename)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches='tight')     # legends below an axis included
    plt.close(fig)
    return path
