# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Verify the whole flight an autopilot will fly, not only the planned segment (no pymavlink).

An autopilot flies a mission as straight legs between its items, altitude linear along
each leg; it takes off vertically where it stands and flies straight to the first
waypoint; at the end it holds, lands, or returns (RTL: climb to the return altitude,
straight home at that altitude, land vertically).  Measured against ArduPilot Copter
SITL, the flown track stayed within 3.1 m horizontally and 0.2 m vertically of those
straight lines, so every leg is checked with a track envelope around it (default
:data:`DEFAULT_ENVELOPE_H_M` horizontally, :data:`DEFAULT_ENVELOPE_V_M` vertically),
conservatively:

* terrain: clearance ``>= d_t_min + v`` above the highest fused terrain within ``h``
  (:class:`EnvelopeGrid`: the verifier's highest-cell-corner rule taken over every
  cell that the square of half-width ``h`` around a point touches; the eq. 2 peaks are
  on that grid at its nodes, within the sampling error ``from_dem`` guarantees, and
  analytic at the nominal track);
* no-fly zones grown by ``h`` in radius and ``v`` up and down; ceiling lowered by ``v``;
* threat: the eq. 7 crash probability at the worst point of the envelope (``h`` closer
  to each cone axis, ``v`` lower), which must not exceed the verified path's (scored the
  same way) by more than :data:`PROBABILITY_EPS`;
* map bounds, climb and turn limits on the nominal legs (vertical columns have no climb
  or turn limit), with :func:`agwo_planner.planning.verify.verify_path`.

The planned segment must also stay close to the verified path and cost no more than
it: :meth:`FlightModel.path_checker` gives the ``is_safe`` used by the thinning, and
:meth:`FlightModel.fidelity` the numbers reported (deviation, crash probability, eq. 4
cost of the mission and of the path, both from
:func:`agwo_planner.planning.fitness.polyline_fitness` at the same sampling).
"""

from dataclasses import dataclass, field, replace
import math
from typing import Optional, Tuple

from agwo_planner.env.model import Grid, NoFlyZone
from agwo_planner.mavlink.defaults import (DEFAULT_COST_TOLERANCE, DEFAULT_ENVELOPE_H_M,
                                           DEFAULT_ENVELOPE_V_M, DEFAULT_MAX_HOME_OFFSET_M)
from agwo_planner.mavlink.items import build_mission, EndAction
from agwo_planner.mavlink.thinning import path_deviation, UnsafePathError
from agwo_planner.planning.cost import CostWeights, Limits
from agwo_planner.planning.fitness import max_crash_probability, polyline_fitness
from agwo_planner.planning.verify import verify_path
import numpy as np
from scipy import ndimage

#: Numerical slack of the crash-probability comparison.
PROBABILITY_EPS = 1e-9
#: Legs shorter than this (m) are not checked as legs (their ends are).
_MIN_LEG_M = 1e-3


@dataclass(frozen=True)
class LegReport:
    """
    Verdict on one part of the flight.

    Attributes
    ----------
    name : str
        ``takeoff``, ``first leg``, ``mission``, ``return``, ``landing``, ``rtl climb``,
        ``rtl leg``, ``rtl descent``, ``rtl cone`` (a refusal: see
        :func:`verify_flight`) or ``hold``.
    ok : bool
        True when the part passed every check.
    reason : str
        What failed, or what was checked.
    points : tuple
        Vertices of the part ``((x, y, z), ...)`` in map metres.
    min_clearance_m : float
        Smallest clearance above the envelope's terrain (NaN when not computed).
    max_crash_probability : float
        Largest eq. 7 probability at the worst point of the envelope.
    length_m : float
        3-D length.

    """

    name: str
    ok: bool
    reason: str
    points: Tuple[Tuple[float, float, float], ...] = ()
    min_clearance_m: float = math.nan
    max_crash_probability: float = math.nan
    length_m: float = 0.0

    def to_dict(self):
        """Return the report as JSON-ready values."""
        return {'name': self.name, 'ok': self.ok, 'reason': self.reason,
                'points': [list(p) for p in self.points],
                'min_clearance_m': _num(self.min_clearance_m),
                'max_crash_probability': _num(self.max_crash_probability),
                'length_m': _num(self.length_m)}


@dataclass(frozen=True)
class FlightReport:
    """
    Verdict on the whole flight: every part, in flight order.

    Attributes
    ----------
    ok : bool
        True when every part passed.
    legs : tuple of LegReport
        The parts.

    """

    ok: bool
    legs: Tuple[LegReport, ...] = field(default_factory=tuple)

    @property
    def reason(self):
        """Return the first failure (``'<part>: <reason>'``), or '' when all passed."""
        bad = [leg for leg in self.legs if not leg.ok]
        return '' if not bad else f'{bad[0].name}: {bad[0].reason}'

    def to_dict(self):
        """Return the report as JSON-ready values."""
        return {'ok': self.ok, 'reason': self.reason, 'legs': [g.to_dict() for g in self.legs]}


def _num(value):
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class EnvelopeGrid(Grid):
    """
    A terrain grid whose upper bound covers a horizontal square around every point.

    :meth:`cell_max` returns the highest node of a node window that holds every cell
    the square of half-width ``radius`` centred on the point touches: the window starts
    at the cell of the square's south-west corner and spans ``ceil(2 r / cell) + 2``
    nodes per axis (a sliding maximum computed once), so a clearance measured against it
    holds for every position within ``radius`` of the nominal one, at the cost of at
    most one extra node row.  Heights and bilinear queries are the grid's own.

    Attributes
    ----------
    radius : float
        Half-width of the square in metres (>= 0).

    """

    radius: float = 0.0

    def __post_init__(self):
        super().__post_init__()
        radius = float(self.radius)
        if not math.isfinite(radius) or radius < 0:
            raise ValueError(f'radius must be finite and >= 0, got {self.radius!r}')
        object.__setattr__(self, 'radius', radius)
        top = self.heights
        for axis, cell in ((1, self.dx), (0, self.dy)):
            width = int(math.ceil(2.0 * radius / cell)) + 2
            # window [i, i + width - 1] (origin -(width // 2)); nearest beyond the edge
            top = ndimage.maximum_filter1d(top, width, axis=axis, mode='nearest',
                                           origin=-(width // 2))
        top.setflags(write=False)
        object.__setattr__(self, '_window_max', top)

    def cell_max(self, x, y):
        """
        Return the highest node of the cells within ``radius`` of each point; NaN outside.

        Parameters
        ----------
        x, y : array_like
            Coordinates in metres.

        Returns
        -------
        numpy.ndarray
            Upper bounds of the terrain height within the square around each point.

        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        ny, nx = self.heights.shape
        fx = np.nan_to_num((x - self.radius - self.x0) / self.dx, nan=0.0)
        fy = np.nan_to_num((y - self.radius - self.y0) / self.dy, nan=0.0)
        i = np.clip(np.floor(fx), 0, nx - 1).astype(np.intp)
        j = np.clip(np.floor(fy), 0, ny - 1).astype(np.intp)
        return np.where(self.contains(x, y), self._window_max[j, i], np.nan)


def _envelope_grid(grid, radius):
    """Return ``grid`` as an :class:`EnvelopeGrid` of half-width ``radius``."""
    if radius <= 0.0:
        return grid
    return EnvelopeGrid(grid.heights, grid.x0, grid.y0, grid.dx, grid.dy, radius=radius)


class FlightModel:
    """
    The checks of every leg, with the track envelope, on one environment.

    Parameters
    ----------
    env : Environment
        The fused terrain, cones and no-fly zones the path was verified against.
    d_t_min, d_t_max : float
        Distances of eq. 7; ``d_t_min`` is the required terrain clearance.
    limits : Limits
        The plan's hard limits.
    weights : CostWeights
        Weights of eq. 4.
    envelope_h_m, envelope_v_m : float
        Horizontal and vertical half-widths of the track envelope (>= 0).
    cost_tolerance : float
        Largest relative excess of a mission's eq. 4 cost over its path's (>= 0).
    spacing : float, optional
        Sample spacing of the threat and cost (default half a terrain cell, the
        verifier's).

    """

    def __init__(self, env, *, d_t_min, d_t_max, limits=Limits(), weights=CostWeights(),
                 envelope_h_m=DEFAULT_ENVELOPE_H_M, envelope_v_m=DEFAULT_ENVELOPE_V_M,
                 cost_tolerance=DEFAULT_COST_TOLERANCE, spacing=None):
        for name, value in (('envelope_h_m', envelope_h_m), ('envelope_v_m', envelope_v_m),
                            ('cost_tolerance', cost_tolerance), ('d_t_min', d_t_min)):
            if not isinstance(value, (int, float, np.integer, np.floating)) \
                    or isinstance(value, bool) or not math.isfinite(value) or value < 0:
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
        if not d_t_max > d_t_min:
            raise ValueError(f'd_t_max must be > d_t_min, got {d_t_max!r} and {d_t_min!r}')
        self.env = env
        self.d_t_min, self.d_t_max = float(d_t_min), float(d_t_max)
        self.limits = limits
        self.weights = weights
        self.h, self.v = float(envelope_h_m), float(envelope_v_m)
        self.cost_tolerance = float(cost_tolerance)
        self.spacing = float(spacing) if spacing else 0.5 * env.terrain.cell_size
        zones = tuple(NoFlyZone(z.x, z.y, z.radius + self.h, z.z_min - self.v,
                                z.z_max + self.v) for z in env.no_fly)
        self.envelope_env = replace(env, terrain=_envelope_grid(env.terrain, self.h), no_fly=zones)

    # ---------------------------------------------------------------- single checks
    def _limits(self, vertical):
        ceiling = self.limits.ceiling_m
        ceiling = None if ceiling is None else ceiling - self.v
        if vertical:
            return Limits(None, None, None, ceiling)
        return Limits(self.limits.max_climb_deg, self.limits.max_turn_deg, None, ceiling)

    def max_probability(self, points):
        """
        Return the largest eq. 7 probability at the worst point of the envelope.

        Parameters
        ----------
        points : array_like
            Vertices ``(m, 3)``.

        Returns
        -------
        tuple
            ``(probability, (x, y, z))``.

        """
        return max_crash_probability(self.env, points, d_t_min=self.d_t_min,
                                     d_t_max=self.d_t_max, spacing=self.spacing, h_m=self.h,
                                     v_m=self.v)

    def nominal_probability(self, points):
        """Return the largest eq. 7 probability on the nominal track ``points (m, 3)``."""
        return max_crash_probability(self.env, points, d_t_min=self.d_t_min,
                                     d_t_max=self.d_t_max, spacing=self.spacing)[0]

    def fitness(self, points):
        """Return the eq. 4-9 fitness of a polyline ``points (m, 3)`` at the model's sampling."""
        return polyline_fitness(self.env, points, d_t_min=self.d_t_min, d_t_max=self.d_t_max,
                                weights=self.weights, spacing=self.spacing)

    def check_track(self, points, *, name='track', max_probability=None, vertical=False):
        """
        Check a polyline flown as straight legs, with the envelope.

        Parameters
        ----------
        points : array_like
            Vertices ``(m >= 2, 3)``.
        name : str
            Name of the part (in the report).
        max_probability : float, optional
            Largest allowed crash probability (plus :data:`PROBABILITY_EPS`).
        vertical : bool
            True for a vertical column (no climb or turn limit).

        Returns
        -------
        LegReport
            The verdict.

        """
        pts = np.asarray(points, dtype=float)
        verts = tuple(tuple(float(c) for c in p) for p in pts)
        report = verify_path(self.envelope_env, pts, d_t_min=self.d_t_min + self.v,
                             limits=self._limits(vertical))
        prob, where = self.max_probability(pts)
        stats = {'points': verts, 'min_clearance_m': report.min_clearance_m,
                 'max_crash_probability': prob, 'length_m': report.length_m}
        if not report.ok:
            return LegReport(name, False, f'{report.code}: {report.reason} (track envelope '
                             f'{self.h:g} m / {self.v:g} m)', **stats)
        if self.limits.max_agl_m is not None and not vertical:
            band = verify_path(self.env, pts, d_t_min=self.d_t_min,
                               limits=Limits(max_agl_m=self.limits.max_agl_m - self.v))
            if not band.ok:
                return LegReport(name, False, f'{band.code}: {band.reason}', **stats)
        if max_probability is not None and prob > max_probability + PROBABILITY_EPS:
            return LegReport(name, False, f'crash probability {prob:.4f} at ({where[0]:.1f}, '
                             f'{where[1]:.1f}, {where[2]:.1f}) exceeds the verified path maximum '
                             f'{max_probability:.4f} (eq. 7, worst point of the '
                             'track envelope)', **stats)
        return LegReport(name, True, f'verified: clearance >= {report.min_clearance_m:.1f} m '
                         f'within the {self.h:g} m / {self.v:g} m envelope, crash probability '
                         f'<= {prob:.4f}', **stats)

    def check_column(self, x, y, z_from, z_to, *, name, ground_z=None, max_probability=None):
        """
        Check a vertical climb or descent at ``(x, y)`` between two altitudes.

        The part of the column within ``d_t_min`` of the ground is the takeoff or
        landing itself: it is checked for no-fly zones, the map, and threat; everything
        above is checked like any leg (terrain within the envelope, ceiling).

        Parameters
        ----------
        x, y : float
            Position in map metres.
        z_from, z_to : float
            Altitudes (map z) where the column starts and ends.
        name : str
            Name of the part.
        ground_z : float, optional
            Ground under the column (map z) when the column reaches the ground (takeoff,
            landing); None for a climb or descent in the air.
        max_probability : float, optional
            Largest allowed crash probability.

        Returns
        -------
        LegReport
            The verdict.

        """
        lo, hi = sorted((float(z_from), float(z_to)))
        verts = ((float(x), float(y), float(z_from)), (float(x), float(y), float(z_to)))
        env = self.envelope_env
        if not env.terrain.contains(x, y):
            return LegReport(name, False, f'({x:.1f}, {y:.1f}) is outside the map', verts)
        column = np.array([[x, y, lo], [x, y, max(hi, lo + _MIN_LEG_M)]])
        prob, where = self.max_probability(column)
        zone = env.in_no_fly(np.column_stack([np.full(64, x), np.full(64, y),
                                              np.linspace(lo, hi, 64)]))
        stats = {'points': verts, 'max_crash_probability': prob, 'length_m': hi - lo}
        if (zone >= 0).any():
            return LegReport(name, False, f'the column at ({x:.1f}, {y:.1f}) from z {lo:.1f} '
                             f'to {hi:.1f} m enters no-fly zone {int(zone[zone >= 0][0])} '
                             f'(grown by the {self.h:g} m envelope)', **stats)
        if max_probability is not None and prob > max_probability + PROBABILITY_EPS:
            return LegReport(name, False, f'crash probability {prob:.4f} at z {where[2]:.1f} '
                             f'exceeds the verified path maximum {max_probability:.4f}',
                             **stats)
        top_ground = float(env.terrain.cell_max(x, y))
        need = top_ground + self.d_t_min + self.v
        air_from = lo if ground_z is None else max(lo, need)
        if hi < need:
            return LegReport(name, False, f'the column at ({x:.1f}, {y:.1f}) tops out at z '
                             f'{hi:.1f} m, below the {need:.1f} m needed for {self.d_t_min:g} m '
                             f'of clearance above the terrain within {self.h:g} m', **stats)
        if lo < need and ground_z is None:
            return LegReport(name, False, f'the column at ({x:.1f}, {y:.1f}) reaches z '
                             f'{lo:.1f} m, below the {need:.1f} m needed for clearance',
                             **stats)
        if hi - air_from > _MIN_LEG_M:
            air = self.check_track([[x, y, air_from], [x, y, hi]], name=name, vertical=True,
                                   max_probability=max_probability)
            if not air.ok:
                return replace(air, points=verts)
            stats['min_clearance_m'] = air.min_clearance_m
        return LegReport(name, True, f'verified from z {lo:.1f} to {hi:.1f} m', **stats)

    # ---------------------------------------------------------------- the planned segment
    def reference(self, path):
        """
        Return the verified path's crash-probability maximum and fitness.

        Parameters
        ----------
        path : array_like
            The dense verified path ``(n, 3)``.

        Returns
        -------
        tuple
            ``(max probability, Fitness)``.

        """
        return self.max_probability(path)[0], self.fitness(path)

    def path_checker(self, path):
        """
        Return ``is_safe(points) -> (ok, reason)`` for thinnings of ``path``.

        A polyline is safe when it passes :meth:`check_track`, its crash probability
        never exceeds the path's maximum (both at the worst point of the envelope, and
        both on the nominal tracks), and its eq. 4 cost exceeds the path's by at most
        ``cost_tolerance`` (relative).

        Parameters
        ----------
        path : array_like
            The dense verified path.

        Returns
        -------
        callable
            The check.

        """
        limit_p, ref = self.reference(path)
        limit_nominal = self.nominal_probability(path)
        budget = ref.total * (1.0 + self.cost_tolerance)

        def is_safe(points):
            leg = self.check_track(points, name='mission', max_probability=limit_p)
            if not leg.ok:
                return False, leg.reason
            nominal = self.nominal_probability(points)
            if nominal > limit_nominal + PROBABILITY_EPS:
                return False, (f'crash probability {nominal:.4f} on the nominal track exceeds '
                               f'the path maximum {limit_nominal:.4f} (eq. 7)')
            total = self.fitness(points).total
            if total > budget + 1e-12:
                return False, (f'eq. 4 cost {total:.4f} exceeds the path cost {ref.total:.4f} by '
                               f'more than {100 * self.cost_tolerance:g} %')
            return True, ''

        return is_safe

    def fidelity(self, path, keep):
        """
        Return how closely a thinning follows its verified path.

        Parameters
        ----------
        path : array_like
            The dense verified path ``(n, 3)``.
        keep : array_like of int
            Indices of the mission's waypoints in ``path``.

        Returns
        -------
        dict
            ``max_deviation_h_m``, ``max_deviation_v_m``, ``max_crash_probability``
            (``path`` and ``mission`` at the worst point of the envelope,
            ``path_nominal`` and ``mission_nominal`` on the nominal tracks),
            ``cost`` (``path`` and ``mission`` fitness breakdowns, ``difference`` and
            ``relative``), ``waypoints`` and ``path_points``.

        """
        pts = np.asarray(path, dtype=float)
        keep = np.asarray(keep, dtype=int)
        mission = pts[keep]
        dev_h, dev_v = path_deviation(pts, keep)
        p_path, f_path = self.reference(pts)
        p_mission = self.max_probability(mission)[0]
        f_mission = self.fitness(mission)

        def breakdown(f):
            return {'total': f.total, 'fuel': f.fuel, 'threat': f.threat,
                    'length_m': f.length_m}

        diff = f_mission.total - f_path.total
        return {'path_points': len(pts), 'waypoints': len(keep),
                'max_deviation_h_m': dev_h, 'max_deviation_v_m': dev_v,
                'max_crash_probability': {'path': p_path, 'mission': p_mission,
                                          'path_nominal': self.nominal_probability(pts),
                                          'mission_nominal':
                                              self.nominal_probability(mission)},
                'cost': {'path': breakdown(f_path), 'mission': breakdown(f_mission),
                         'difference': diff,
                         'relative': diff / f_path.total if f_path.total > 0 else 0.0,
                         'tolerance': self.cost_tolerance},
                'envelope_m': {'horizontal': self.h, 'vertical': self.v},
                'sample_spacing_m': self.spacing}


def rtl_altitude(home_ground_z, rtl_alt_m, last_z):
    """
    Return the map altitude of the return leg of RTL.

    ArduPilot climbs to at least ``RTL_ALT`` above home and stays higher if it already
    is (PX4's ``RTL_RETURN_ALT`` likewise), then flies straight home at that altitude.

    Parameters
    ----------
    home_ground_z : float
        Home (the ground) in map z.
    rtl_alt_m : float
        Return altitude above home (m).
    last_z : float
        Altitude (map z) where RTL starts.

    Returns
    -------
    float
        Map z of the return leg.

    """
    return max(float(last_z), float(home_ground_z) + float(rtl_alt_m))


def verify_flight(model, *, home, takeoff_z, waypoints, end, return_waypoints=None,
                  rtl_alt_m=None, max_probability=None, return_max_probability=None):
    """
    Verify every part of the flight, in flight order.

    Parameters
    ----------
    model : FlightModel
        The checks.
    home : array_like
        ``(x, y, ground z)`` of the vehicle's home in map metres.
    takeoff_z : float
        Map z where the takeoff climb ends.
    waypoints : array_like
        The planned segment's waypoints ``(k, 3)``, flown in order.
    end : str
        ``'none'`` (hold at the last waypoint), ``'land'`` (land there), ``'rtl'``
        (return at the RTL altitude and land at home; refused where an RTL cone could
        lower that altitude, see :data:`RTL_MIN_CONE_SLOPE`) or ``'return'`` (fly
        ``return_waypoints`` and land at the last one).
    return_waypoints : array_like, optional
        The verified return segment ``(r, 3)`` (``end='return'``).
    rtl_alt_m : float, optional
        Return altitude above home (``end='rtl'``).
    max_probability : float, optional
        Largest crash probability allowed (the verified path's maximum, scored with the
        envelope).
    return_max_probability : float, optional
        The same for the return segment and its landing (the verified return path's
        maximum); default ``max_probability``.

    Returns
    -------
    FlightReport
        Every part's verdict.

    Raises
    ------
    ValueError
        If ``end`` is unknown or its input is missing.

    """
    hx, hy, hz = (float(v) for v in np.asarray(home, dtype=float).reshape(3))
    wps = np.asarray(waypoints, dtype=float)
    kw = {'max_probability': max_probability}
    legs = [model.check_column(hx, hy, hz, takeoff_z, name='takeoff', ground_z=hz, **kw)]
    top = np.array([hx, hy, float(takeoff_z)])
    if np.linalg.norm(wps[0] - top) > _MIN_LEG_M:
        legs.append(model.check_track([top, wps[0]], name='first leg', **kw))
    else:
        legs.append(LegReport('first leg', True, 'the takeoff ends at the first waypoint',
                              (tuple(top), tuple(wps[0]))))
    legs.append(model.check_track(wps, name='mission', **kw))
    last = wps[-1]
    if end == 'none':
        legs.append(LegReport('hold', True, 'the vehicle holds (loiters) at the last '
                              'waypoint, which is verified', (tuple(last),)))
    elif end == 'land':
        legs.append(_landing(model, last, kw))
    elif end == 'return':
        if return_waypoints is None:
            raise ValueError("end 'return' needs return_waypoints")
        back = np.asarray(return_waypoints, dtype=float)
        if return_max_probability is not None:
            kw = {'max_probability': return_max_probability}
        if np.linalg.norm(back[0] - last) > _MIN_LEG_M:
            legs.append(model.check_track([last, back[0]], name='return leg', **kw))
        legs.append(model.check_track(back, name='return', **kw))
        legs.append(_landing(model, back[-1], kw))
    elif end == 'rtl':
        if rtl_alt_m is None:
            raise ValueError("end 'rtl' needs rtl_alt_m (the return altitude above home)")
        z_rtl = rtl_altitude(hz, rtl_alt_m, last[2])
        cone = _rtl_cone_refusal(last, (hx, hy, hz), z_rtl)
        if cone is not None:
            legs.append(cone)
        if z_rtl - last[2] > _MIN_LEG_M:
            legs.append(model.check_column(last[0], last[1], last[2], z_rtl,
                                           name='rtl climb', **kw))
        legs.append(model.check_track([[last[0], last[1], z_rtl], [hx, hy, z_rtl]],
                                      name='rtl leg', **kw))
        legs.append(model.check_column(hx, hy, z_rtl, hz, name='rtl descent', ground_z=hz,
                                       **kw))
    else:
        raise ValueError(f"end must be 'none', 'land', 'rtl' or 'return', got {end!r}")
    return FlightReport(all(leg.ok for leg in legs), tuple(legs))


#: The shallowest RTL cone slope ArduPilot applies (``RTL_CONE_SLOPE`` below it is off).
RTL_MIN_CONE_SLOPE = 0.5


def _rtl_cone_refusal(last, home, z_rtl):
    """
    Return a failed ``rtl cone`` leg when a return cone could lower the verified RTL altitude.

    ArduPilot's ``RTL_CONE_SLOPE`` (default 3) caps the climb at the distance to home times
    the slope, and PX4's cone (``RTL_CONE_ANG``) does the like: then the vehicle returns
    somewhere between its altitude and the RTL altitude, which is not what was verified.
    That can happen only when RTL needs a climb and starts within
    ``(RTL altitude above home) / RTL_MIN_CONE_SLOPE`` of home; there the end is refused.
    """
    hx, hy, hz = home
    distance = math.hypot(last[0] - hx, last[1] - hy)
    radius = (z_rtl - hz) / RTL_MIN_CONE_SLOPE
    if z_rtl - last[2] <= _MIN_LEG_M or distance >= radius:
        return None
    return LegReport('rtl cone', False,
                     f'RTL would start {distance:.0f} m from home, within {radius:.0f} m (the '
                     f'RTL altitude {z_rtl - hz:.0f} m above home / the shallowest cone slope '
                     f'{RTL_MIN_CONE_SLOPE:g}): an RTL cone (ArduPilot RTL_CONE_SLOPE, PX4 '
                     'RTL_CONE_ANG) may return below the verified altitude; use end return or '
                     'land', (tuple(float(v) for v in last), (hx, hy, float(z_rtl))))


def _landing(model, point, kw):
    x, y, z = (float(v) for v in point)
    ground = float(model.env.dem.height(x, y)) if model.env.dem is not None \
        else float(model.env.terrain.height(x, y))
    if not math.isfinite(ground):
        ground = float(model.env.terrain.height(x, y))
    return model.check_column(x, y, z, ground, name='landing', ground_z=ground, **kw)


#: A home this close (m) outside the map is moved onto its edge: a start on the edge comes back
#: from the vehicle's 1e-7 degree integers up to about a centimetre off.
HOME_SNAP_M = 0.05


def _snap_to_map(env, home_xy):
    """Return ``home_xy`` moved onto the map when it is at most HOME_SNAP_M outside."""
    xy = np.asarray(home_xy, dtype=float).reshape(-1)[:2]
    xmin, xmax, ymin, ymax = env.extent
    snapped = np.clip(xy, [xmin, ymin], [xmax, ymax])
    if float(np.max(np.abs(snapped - xy))) <= HOME_SNAP_M:
        return snapped
    return xy


def home_offset_m(home_xy, start_xy):
    """
    Return the horizontal distance between the vehicle's home and the plan's start.

    Parameters
    ----------
    home_xy, start_xy : array_like
        Map ``(x, y)`` in metres.

    Returns
    -------
    float
        Distance in metres.

    """
    a = np.asarray(home_xy, dtype=float).reshape(-1)[:2]
    b = np.asarray(start_xy, dtype=float).reshape(-1)[:2]
    return float(np.hypot(*(a - b)))


class MissionRefused(RuntimeError):
    """
    The mission or the flight around it did not pass verification; nothing may fly.

    Attributes
    ----------
    reason : str
        What failed (one line).
    report : dict
        What was verified up to the refusal (JSON-ready), possibly empty.

    """

    def __init__(self, reason, report=None):
        super().__init__(reason)
        self.reason = reason
        self.report = report or {}


@dataclass(frozen=True)
class VerifiedMission:
    """
    A mission whose planned segment and whole flight passed verification.

    Attributes
    ----------
    mission : agwo_planner.mavlink.items.Mission
        The items.
    fidelity : dict
        :meth:`FlightModel.fidelity` of the planned segment.
    return_fidelity : dict or None
        The same for the return segment (end action return).
    flight : FlightReport
        Every part of the flight.
    home_source : str
        Where home came from.
    home_offset_m : float
        Horizontal distance of home from the plan's start.
    rtl_alt_m : float or None
        The RTL altitude verified (end action rtl).

    """

    mission: object
    fidelity: dict
    return_fidelity: Optional[dict]
    flight: FlightReport
    home_source: str
    home_offset_m: float
    rtl_alt_m: Optional[float] = None

    def report(self):
        """Return the verification report as JSON-ready values."""
        m = self.mission
        return {'ok': True, 'reason': '', 'items': len(m.items),
                'autopilot': m.autopilot.value, 'alt_frame': m.alt_frame.value,
                'end_action': m.end_action.value, 'rtl_alt_m': self.rtl_alt_m,
                'home': {'lat': m.home.lat, 'lon': m.home.lon, 'alt_amsl_m': m.home.alt,
                         'map': list(m.home_map), 'source': self.home_source,
                         'offset_from_start_m': self.home_offset_m},
                'origin': {'lat': m.origin.lat, 'lon': m.origin.lon, 'alt': m.origin.alt},
                'takeoff_z': m.takeoff_z, 'fidelity': self.fidelity,
                'return_fidelity': self.return_fidelity, 'flight': self.flight.to_dict()}


def plan_return_path(env, goal, start, config):
    """
    Plan a verified return path from the goal back to the start with the planner.

    Parameters
    ----------
    env : Environment
        The plan's environment.
    goal, start : array_like
        The plan's goal (where the return starts) and start (where it ends).
    config : PlannerConfig or dict
        The plan's planner settings (the plan file's ``config``).

    Returns
    -------
    numpy.ndarray
        The dense verified return path ``(n, 3)``.

    Raises
    ------
    MissionRefused
        If the planner finds no verified return path.

    """
    from agwo_planner.planning.planner import plan, PlannerConfig

    if isinstance(config, dict):
        config = PlannerConfig.from_dict(config)
    result = plan(env, tuple(float(v) for v in goal), tuple(float(v) for v in start), config)
    if not result.success:
        raise MissionRefused(f'no verified return path from the goal to the start '
                             f'({result.code}: {result.reason})')
    return np.asarray(result.path, dtype=float)


def build_verified(path, model, origin, *, autopilot, alt_frame='relative', end_action,
                   home_xy, home_alt_m, home_latlon=None, home_source='',
                   max_home_offset_m=DEFAULT_MAX_HOME_OFFSET_M, allow_home_offset=False,
                   speed_m_s=None, takeoff_alt_m=None, max_items=None,
                   max_deviation_h_m=None, max_deviation_v_m=None, to_geodetic=None,
                   terrain_alt=None, rtl_alt_m=None, return_path=None, extra_is_safe=None):
    """
    Build a mission and verify it and the whole flight around it; refuse otherwise.

    Parameters
    ----------
    path : array_like
        The dense verified path ``(n, 3)`` in map metres.
    model : FlightModel
        The checks.
    origin : GeoPoint
        Geodetic origin (``origin.alt`` = AMSL altitude of map z = 0).
    autopilot, alt_frame, end_action : str or enum
        As in :func:`agwo_planner.mavlink.items.build_mission`.
    home_xy : array_like
        Home ``(x, y)`` in map metres (the vehicle's, or the plan's start).
    home_alt_m : float
        Home's ground altitude AMSL.
    home_latlon : tuple, optional
        Home ``(lat, lon)`` as the vehicle reported it.
    home_source : str
        Where home came from (for the report).
    max_home_offset_m : float
        Largest horizontal distance of home from the plan's start.
    allow_home_offset : bool
        Accept a farther home (its takeoff and the leg to the first waypoint are
        verified like the rest).
    speed_m_s, takeoff_alt_m : float, optional
        As in ``build_mission``.
    max_items : int, optional
        Largest number of items (default ``build_mission``'s).
    max_deviation_h_m, max_deviation_v_m : float, optional
        Thinning bounds (default the thinning's).
    to_geodetic : callable, optional
        Exact map -> WGS84 conversion.
    terrain_alt : callable, optional
        DEM height under ``(k, 2)`` map points (map z), for the terrain frame.
    rtl_alt_m : float, optional
        The return altitude above home (required for end action rtl).
    return_path : array_like, optional
        Dense verified return path (required for end action return).
    extra_is_safe : callable, optional
        An additional verifier every thinning must also pass.

    Returns
    -------
    VerifiedMission
        The mission and its reports.

    Raises
    ------
    MissionRefused
        If home is too far, the thinning finds no mission that passes, or a part of
        the flight fails (the reason names it and, for rtl, the alternatives).
    ValueError
        If an argument is invalid.

    """
    pts = np.asarray(path, dtype=float)
    end = EndAction(end_action) if not isinstance(end_action, EndAction) else end_action
    home_xy = _snap_to_map(model.env, home_xy)
    offset = home_offset_m(home_xy, pts[0])
    if offset > max_home_offset_m and not allow_home_offset:
        raise MissionRefused(
            f"the vehicle's home is {offset:.1f} m from the plan's start (limit "
            f'{max_home_offset_m:g} m): the takeoff there and the {offset:.0f} m leg to the '
            'first waypoint were not planned; fly from the start, or allow the home offset '
            'to have that takeoff and leg verified too')
    if end is EndAction.RTL and rtl_alt_m is None:
        raise ValueError('end action rtl needs the RTL altitude above home (RTL_ALT / '
                         'RTL_RETURN_ALT of the vehicle, or given)')

    def combined(check):
        if extra_is_safe is None:
            return check

        def both(points):
            ok, reason = check(points)
            if not ok:
                return ok, reason
            verdict = extra_is_safe(points)
            return verdict if isinstance(verdict, tuple) else (bool(verdict), '')
        return both

    kwargs = {k: v for k, v in (('max_items', max_items),
                                ('max_deviation_h_m', max_deviation_h_m),
                                ('max_deviation_v_m', max_deviation_v_m)) if v is not None}
    back = None if return_path is None else np.asarray(return_path, dtype=float)
    try:
        mission = build_mission(
            pts, origin, is_safe=combined(model.path_checker(pts)), autopilot=autopilot,
            alt_frame=alt_frame, home_alt_m=home_alt_m, end_action=end, speed_m_s=speed_m_s,
            terrain_alt_m=terrain_alt, takeoff_alt_m=takeoff_alt_m, to_geodetic=to_geodetic,
            home_xy=home_xy, home_latlon=home_latlon,
            return_path=back if end is EndAction.RETURN else None,
            return_is_safe=None if back is None else combined(model.path_checker(back)),
            **kwargs)
    except UnsafePathError as exc:
        raise MissionRefused(f'unsafe mission: {exc}') from None
    fidelity = model.fidelity(pts, mission.keep)
    back_fidelity = None
    if mission.return_waypoints is not None:
        back_fidelity = model.fidelity(back, mission.return_keep)
    limit_p = fidelity['max_crash_probability']['path']
    report = verify_flight(model, home=mission.home_map, takeoff_z=mission.takeoff_z,
                           waypoints=mission.waypoints, end=end.value,
                           return_waypoints=mission.return_waypoints, rtl_alt_m=rtl_alt_m,
                           max_probability=limit_p, return_max_probability=None if
                           back_fidelity is None else
                           back_fidelity['max_crash_probability']['path'])
    verified = VerifiedMission(mission, fidelity, back_fidelity, report, home_source, offset,
                               None if rtl_alt_m is None else float(rtl_alt_m))
    if not report.ok:
        doc = verified.report()
        doc.update({'ok': False, 'reason': report.reason})
        hint = ''
        if end is EndAction.RTL:
            hint = ("; use end action 'return' (a planned, verified return path) or 'land' "
                    '(land at the goal)')
        head = 'end action rtl refused: ' if end is EndAction.RTL else 'flight refused: '
        raise MissionRefused(head + report.reason + hint, doc)
    return verified
