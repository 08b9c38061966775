# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
``agwo mission``: turn a plan file into a MAVLink mission, export it, upload it.

* ``agwo mission upload --plan plan.json --url udpout:127.0.0.1:14550 [--autopilot
  ardupilot|px4] [--origin lat,lon,alt] [--alt-frame relative|absolute|terrain]
  [--end return|rtl|land|none] [--speed m/s] [--clear] [--start] [--json FILE]``
* ``agwo mission download --url ... [--out FILE] [--format qgc-plan|wpl]``
* ``agwo mission export --plan plan.json --out FILE [--format qgc-plan|wpl] [--json FILE]``

``--format`` defaults to the output file's extension in export and download alike:
``.plan`` and ``.json`` are QGroundControl plan files (JSON), ``.waypoints`` and ``.txt``
QGC WPL 110 text (MAVProxy ``wp load``); any other extension needs ``--format``.

What flies is what was verified: the dense path is thinned within a horizontal and a
vertical deviation bound, and the thinned polyline, flown as straight legs with a
track envelope, must pass the planner's verifier, never exceed the path's largest
crash probability and cost at most ``--cost-tolerance`` more (eq. 4).  Then the whole
flight is checked (:func:`agwo_planner.mavlink.flight.verify_flight`): the takeoff
column at home (the vehicle's, on upload), the leg to the first waypoint, and the end
action (``return``: a planned return path; ``rtl``: the autopilot's return at its RTL
altitude; ``land``; ``none``: hold at the goal).  Exit codes: 0 success; 1 failure
(failed plan, unsafe or unverifiable mission or flight, home too far, upload rejected or
timed out, no heartbeat); 2 bad input, also a connection URL that cannot be opened
(message on stderr, no traceback).  pymavlink is imported only
when a command needs the link.
"""

import argparse
import contextlib
import functools
import io
import json
import math
import sys
import threading

from agwo_planner.mavlink.defaults import (DEFAULT_COST_TOLERANCE, DEFAULT_ENVELOPE_H_M,
                                           DEFAULT_ENVELOPE_V_M, DEFAULT_MAX_HOME_OFFSET_M)
from agwo_planner.mavlink.export import write_mission_file
from agwo_planner.mavlink.geodesy import GeoPoint
from agwo_planner.mavlink.items import (AltFrame, Autopilot, DEFAULT_MAX_ITEMS, EndAction,
                                        MAV_AUTOPILOT_ARDUPILOTMEGA, MAV_AUTOPILOT_PX4,
                                        MAV_CMD_DO_CHANGE_SPEED, MAV_CMD_NAV_LAND,
                                        MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_CMD_NAV_TAKEOFF,
                                        MAV_CMD_NAV_WAYPOINT)
from agwo_planner.mavlink.thinning import (DEFAULT_MAX_DEVIATION_H_M,
                                           DEFAULT_MAX_DEVIATION_V_M)
import numpy as np

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2

COMMAND_NAMES = {MAV_CMD_NAV_WAYPOINT: 'NAV_WAYPOINT', MAV_CMD_NAV_TAKEOFF: 'NAV_TAKEOFF',
                 MAV_CMD_NAV_LAND: 'NAV_LAND', MAV_CMD_NAV_RETURN_TO_LAUNCH: 'NAV_RTL',
                 MAV_CMD_DO_CHANGE_SPEED: 'DO_CHANGE_SPEED'}
FORMATS = ('qgc-plan', 'wpl')
#: ``--format`` from the output file's extension (export and download).
FORMAT_BY_EXTENSION = {'.plan': 'qgc-plan', '.json': 'qgc-plan', '.waypoints': 'wpl',
                       '.txt': 'wpl'}
_URL_PREFIXES = ('udpin:', 'udpout:', 'udp:', 'udpbcast:', 'tcp:', 'tcpin:', '/dev/', 'COM')


class _Exit(Exception):
    """Stop the command with an exit code and a one-line message."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


# --- glue to the planner ---------------------------------------------------------------
@functools.lru_cache(maxsize=4)
def _plan_environment(source_json):
    """Return the Environment named by a plan's ``environment`` entry (cached)."""
    from agwo_planner.env.raster import load_raster
    from agwo_planner.env.scenario import load_scenario

    source = json.loads(source_json)
    if 'scenario' in source:
        return load_scenario(source['scenario']).environment
    return load_raster(source['dem']).environment(h_min=float(source.get('h_min') or 0))


def plan_to_geodetic(plan):
    """
    Return the exact map -> WGS84 conversion of a plan's environment, or None.

    A raster's map frame is its projected CRS shifted to the south-west node, not an
    ENU tangent plane, so its waypoints are converted with the raster's own CRS.

    Parameters
    ----------
    plan : dict
        The parsed plan file.

    Returns
    -------
    callable or None
        ``(x, y) -> (lat, lon)``, or None for non-georeferenced or unknown environments.

    """
    source = plan.get('environment')
    if not isinstance(source, dict) or not ({'scenario', 'dem'} & set(source)):
        return None
    try:
        return _plan_environment(json.dumps(source, sort_keys=True)).geodetic
    except (ImportError, OSError, TypeError, ValueError):
        return None


def planner_hooks(plan):
    """
    Return ``(model, terrain_alt)`` from the planner for a plan, each possibly None.

    The one place that knows the planner's API: it rebuilds the plan's environment from
    the plan file's ``environment`` source (``scenario`` or ``dem`` with ``h_min``) and
    wraps it, with the plan's ``d_t_min``, ``d_t_max``, ``limits`` and cost weights, in a
    :class:`~agwo_planner.mavlink.flight.FlightModel` (envelope and cost tolerance are
    set by the caller).  ``terrain_alt(xy (k, 2)) -> (k,)`` is the raw DEM's height
    (map z) when there is one.

    Parameters
    ----------
    plan : dict
        The parsed plan file.

    Returns
    -------
    tuple
        ``(dict of FlightModel arguments or None, terrain_alt or None)``; ``(None, None)``
        when the plan does not say where its environment came from.

    Raises
    ------
    ValueError
        If the environment named by the plan cannot be rebuilt.

    """
    source = plan.get('environment')
    if not isinstance(source, dict) or not ({'scenario', 'dem'} & set(source)):
        return None, None
    from agwo_planner.planning.cost import CostWeights, Limits

    try:
        env = _plan_environment(json.dumps(source, sort_keys=True))
        limits = Limits(**(plan.get('limits') or {}))
        config = plan.get('config') or {}
        weights = CostWeights(float(config.get('fuel_weight', 1.0)),
                              float(config.get('threat_weight', 10.0)),
                              float(config.get('fuel_per_km', 1.0)))
        model = {'env': env, 'd_t_min': float(plan.get('d_t_min', 10.0)),
                 'd_t_max': float(plan.get('d_t_max', config.get('d_t_max', 300.0))),
                 'limits': limits, 'weights': weights}
    except (OSError, TypeError, ValueError) as exc:
        raise ValueError(f"cannot rebuild the plan's environment from {source}: {exc}") \
            from None
    dem = getattr(env, 'dem', None)
    terrain_alt = None if dem is None else (lambda xy: dem.height(xy[:, 0], xy[:, 1]))
    return model, terrain_alt


# --- argument parsing ------------------------------------------------------------------
def _geo(text):
    try:
        return GeoPoint.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _positive(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f'expected a positive number, got {text!r}')
    return value


def _finite(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'expected a finite number, got {text!r}')
    return value


def _nonnegative(text):
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f'expected a number >= 0, got {text!r}')
    return value


def _pair(text):
    parts = str(text).split(',')
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f'expected H,V (two numbers), got {text!r}')
    return tuple(_nonnegative(p) for p in parts)


def _count(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected an integer, got {text!r}') from None
    if value < 0:
        raise argparse.ArgumentTypeError(f'expected an integer >= 0, got {text!r}')
    return value


def output_format(path, fmt):
    """
    Return the mission file format: ``fmt``, else the one of ``path``'s extension.

    Parameters
    ----------
    path : str
        The output file.
    fmt : str or None
        ``--format`` as given.

    Returns
    -------
    str
        ``'qgc-plan'`` or ``'wpl'``.

    Raises
    ------
    _Exit
        Code 2 when neither ``fmt`` nor the extension names a format.

    """
    if fmt is not None:
        return fmt
    ext = '.' + str(path).rsplit('.', 1)[-1].lower() if '.' in str(path) else ''
    if ext not in FORMAT_BY_EXTENSION:
        known = ', '.join(f'{e} ({f})' for e, f in FORMAT_BY_EXTENSION.items())
        raise _Exit(EXIT_BAD_INPUT, f'--format is needed for {path!r}: the extension does not '
                                    f'name a format (known: {known})')
    return FORMAT_BY_EXTENSION[ext]


def _add_build_options(parser):
    parser.add_argument('--plan', required=True, metavar='FILE',
                        help='plan JSON written by "agwo plan --json"')
    parser.add_argument('--autopilot', choices=[a.value for a in Autopilot],
                        default=Autopilot.ARDUPILOT.value,
                        help='autopilot flavour: ardupilot (home at seq 0, takeoff at seq 1) '
                             'or px4 (no home slot); default ardupilot')
    parser.add_argument('--origin', type=_geo, metavar='LAT,LON,ALT',
                        help='geodetic origin of the map frame, ALT = AMSL altitude of map '
                             "z = 0 (default: the plan's), e.g. --origin -35.36,149.16,584")
    parser.add_argument('--alt-frame', choices=[f.value for f in AltFrame],
                        default=AltFrame.RELATIVE.value,
                        help='altitude reference: relative (to home, default), absolute '
                             '(AMSL = origin altitude + map z) or terrain (above the DEM)')
    parser.add_argument('--end', choices=[e.value for e in EndAction],
                        default=EndAction.RETURN.value,
                        help='end action: return (default: a return path goal -> start planned '
                             'and verified like the mission, then land at the start), rtl '
                             "(the autopilot's return at its RTL altitude, accepted only when "
                             'that climb, straight leg home and descent pass verification), '
                             'land (at the goal: descent and landing spot verified) or none '
                             '(the vehicle holds at the last waypoint)')
    parser.add_argument('--speed', type=_positive, metavar='M/S',
                        help='ground speed set by DO_CHANGE_SPEED after takeoff (default: '
                             "none, the autopilot's own speed)")
    parser.add_argument('--max-items', type=int, default=DEFAULT_MAX_ITEMS,
                        help=f'largest number of mission items (default {DEFAULT_MAX_ITEMS})')
    parser.add_argument('--max-dev-h', type=_nonnegative, default=DEFAULT_MAX_DEVIATION_H_M,
                        metavar='M', help='largest horizontal distance of the planned path to '
                        f'the mission legs (default {DEFAULT_MAX_DEVIATION_H_M:g} m)')
    parser.add_argument('--max-dev-v', type=_nonnegative, default=DEFAULT_MAX_DEVIATION_V_M,
                        metavar='M', help='largest vertical distance of the planned path to '
                        f'the mission legs (default {DEFAULT_MAX_DEVIATION_V_M:g} m)')
    parser.add_argument('--envelope', type=_pair, default=(DEFAULT_ENVELOPE_H_M,
                                                           DEFAULT_ENVELOPE_V_M),
                        metavar='H,V', help='track envelope checked around every leg: '
                        'horizontal and vertical half-width in metres (default '
                        f'{DEFAULT_ENVELOPE_H_M:g},{DEFAULT_ENVELOPE_V_M:g}; ArduPilot SITL '
                        'stayed within 3.1 m / 0.2 m)')
    parser.add_argument('--cost-tolerance', type=_nonnegative, default=DEFAULT_COST_TOLERANCE,
                        metavar='FRACTION', help="largest excess of the mission's eq. 4 cost "
                        f"over the path's (default {DEFAULT_COST_TOLERANCE:g} = "
                        f'{100 * DEFAULT_COST_TOLERANCE:g} %%)')
    parser.add_argument('--json', metavar='FILE', dest='json_out',
                        help='write the verification report (deviation, crash probability, '
                             'cost, every leg of the flight) as JSON, also on refusal')


def _add_link_options(parser):
    parser.add_argument('--url', required=True,
                        help='pymavlink connection, e.g. udpout:127.0.0.1:14550, '
                             'tcp:127.0.0.1:5760, /dev/ttyACM0,115200')
    parser.add_argument('--target-system', type=int, metavar='SYSID',
                        help='autopilot system id (default: the first autopilot heard)')
    parser.add_argument('--target-component', type=int, default=1, metavar='COMPID',
                        help='autopilot component id (default 1)')
    parser.add_argument('--timeout', type=_positive, default=1.5, metavar='S',
                        help='protocol timeout before a re-send (default 1.5)')
    parser.add_argument('--item-timeout', type=_positive, default=1.5, metavar='S',
                        help='wait for the next item: its request on upload, the item itself '
                             'on download (default 1.5)')
    parser.add_argument('--retries', type=_count, default=5,
                        help='re-sends per message (default 5)')
    parser.add_argument('--heartbeat-timeout', type=_positive, default=10.0, metavar='S',
                        help='wait for the autopilot heartbeat (default 10)')


def add_parser(subparsers):
    """
    Register ``agwo mission`` and its ``upload``, ``download`` and ``export`` actions.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``agwo`` subcommand registry.

    Returns
    -------
    argparse.ArgumentParser
        The ``mission`` parser.

    """
    parser = subparsers.add_parser(
        'mission', help='build, export and upload MAVLink missions from a plan',
        description='Build MAVLink missions from an "agwo plan --json" file, export them '
                    'for QGroundControl or MAVProxy, and upload them to an autopilot.')
    actions = parser.add_subparsers(dest='mission_action', metavar='ACTION')
    actions.required = True

    up = actions.add_parser('upload', help='upload a plan as a mission, download it back '
                                           'and compare')
    _add_build_options(up)
    _add_link_options(up)
    up.add_argument('--max-home-offset', type=_nonnegative, default=DEFAULT_MAX_HOME_OFFSET_M,
                    metavar='M', help="largest horizontal distance of the vehicle's home from "
                    f"the plan's start (default {DEFAULT_MAX_HOME_OFFSET_M:g} m); farther "
                    'is refused (exit 1) unless --allow-home-offset')
    up.add_argument('--allow-home-offset', action='store_true',
                    help='accept a home farther from the start: the takeoff there and the leg '
                         'to the first waypoint are verified like the rest')
    up.add_argument('--state-timeout', type=_positive, default=1.0, metavar='S',
                    help="wait per request round for the vehicle's home and RTL altitude "
                         '(default 1; --retries rounds after the first)')
    up.add_argument('--clear', action='store_true', help='MISSION_CLEAR_ALL before uploading')
    up.add_argument('--start', action='store_true',
                    help='after the upload, set the first flight item current and send '
                         'MAV_CMD_MISSION_START (the vehicle may fly!)')
    up.set_defaults(func=run_upload)

    down = actions.add_parser('download', help="download the vehicle's mission")
    _add_link_options(down)
    down.add_argument('--autopilot', choices=[a.value for a in Autopilot],
                      help='flavour (default from the heartbeat)')
    down.add_argument('--out', metavar='FILE',
                      help='write the mission to FILE (default: print the table only)')
    down.add_argument('--format', choices=FORMATS,
                      help='file format (default from the extension: .plan/.json qgc-plan, '
                           '.waypoints/.txt wpl)')
    down.set_defaults(func=run_download)

    exp = actions.add_parser('export', help='write a plan as a QGC .plan or WPL file')
    _add_build_options(exp)
    exp.add_argument('--home-alt', type=_finite, metavar='M',
                     help='ground altitude AMSL at home (the start; default: the origin '
                          'altitude + the DEM, else the fused terrain, under the start)')
    exp.add_argument('--rtl-alt', type=_nonnegative, metavar='M',
                     help="the vehicle's RTL altitude above home (RTL_ALT / 100 or "
                          'RTL_RETURN_ALT); required for --end rtl (default: none)')
    exp.add_argument('--format', choices=FORMATS,
                     help='file format (default from the extension: .plan/.json qgc-plan, '
                          '.waypoints/.txt wpl)')
    exp.add_argument('--out', required=True, metavar='FILE', help='output file')
    exp.set_defaults(func=run_export)
    return parser


# --- plan loading and mission building -------------------------------------------------
def load_plan(path):
    """
    Read and check a plan file.

    Parameters
    ----------
    path : str
        The plan JSON.

    Returns
    -------
    dict
        The plan, with ``path`` as a float array ``(n, 3)``.

    Raises
    ------
    _Exit
        Code 2 for a file that is not a plan, 1 for a failed plan.

    """
    try:
        with open(path, encoding='utf-8') as f:
            text = f.read()
    except OSError as exc:
        raise _Exit(EXIT_BAD_INPUT, f'cannot read plan file {path}: {exc.strerror}') from None
    try:
        plan = json.loads(text)
    except ValueError as exc:
        raise _Exit(EXIT_BAD_INPUT, f'{path} is not JSON: {exc}') from None
    if not isinstance(plan, dict) or not isinstance(plan.get('success'), bool):
        raise _Exit(EXIT_BAD_INPUT, f'{path} is not an agwo plan file (no boolean "success")')
    if not plan['success']:
        reason = plan.get('reason') or plan.get('code') or 'no reason given'
        raise _Exit(EXIT_FAILURE, f'the plan in {path} failed: {reason}; nothing to upload')
    if plan.get('frame', 'map') != 'map':
        raise _Exit(EXIT_BAD_INPUT, f'{path}: frame must be "map", got {plan.get("frame")!r}')
    raw = plan.get('path')
    try:
        pts = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        pts = None
    if pts is None or pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        raise _Exit(EXIT_BAD_INPUT, f'{path}: "path" must be a list of at least two '
                                    '[x, y, z] points')
    if not np.all(np.isfinite(pts)):
        raise _Exit(EXIT_BAD_INPUT, f'{path}: "path" has non-finite coordinates')
    plan = dict(plan)
    plan['path'] = pts
    origin = plan.get('origin')
    if origin is not None:
        try:
            plan['origin'] = GeoPoint.from_mapping(origin)
        except ValueError as exc:
            raise _Exit(EXIT_BAD_INPUT, f'{path}: {exc}') from None
    return plan


def _context(args, is_safe):
    """Return the plan, origin, flight model and conversions of a build (or exit)."""
    from agwo_planner.mavlink.flight import FlightModel     # numba, scipy: not for --help

    plan = load_plan(args.plan)
    origin = args.origin or plan.get('origin')
    if origin is None:
        raise _Exit(EXIT_BAD_INPUT, f'{args.plan} has no geodetic origin (the map frame is not '
                                    'georeferenced); pass --origin lat,lon,alt')
    try:
        model_args, terrain_alt = planner_hooks(plan)
    except ValueError as exc:
        raise _Exit(EXIT_BAD_INPUT, str(exc)) from None
    if model_args is None:
        raise _Exit(EXIT_FAILURE, 'refusing to build mission items from an unverified path: '
                                  "the plan's environment (scenario or DEM) is not known, so "
                                  'the mission and the flight cannot be verified')
    try:
        model = FlightModel(**model_args, envelope_h_m=args.envelope[0],
                            envelope_v_m=args.envelope[1], cost_tolerance=args.cost_tolerance)
    except ValueError as exc:
        raise _Exit(EXIT_BAD_INPUT, str(exc)) from None
    if args.alt_frame == AltFrame.TERRAIN.value and terrain_alt is None:
        raise _Exit(EXIT_BAD_INPUT, '--alt-frame terrain needs the terrain altitude under each '
                                    'waypoint, which is not available for this plan; use '
                                    'relative or absolute')
    to_geodetic = None if args.origin else plan_to_geodetic(plan)
    return {'plan': plan, 'origin': origin, 'model': model, 'terrain_alt': terrain_alt,
            'to_geodetic': to_geodetic, 'is_safe': is_safe}


def _ground_z(ctx, xy):
    """Return the ground (map z) under ``xy``: the DEM, else the fused terrain."""
    if ctx['terrain_alt'] is not None:
        value = float(np.asarray(ctx['terrain_alt'](np.asarray([xy], dtype=float)))[0])
        if math.isfinite(value):
            return value
    return float(ctx['model'].env.terrain.height(xy[0], xy[1]))


def _verified(ctx, args, *, home_xy, home_alt, home_latlon, home_source, rtl_alt,
              allow_offset=False, max_offset=math.inf):
    """Build and verify the mission and the whole flight; exit 1 with the reason."""
    from agwo_planner.mavlink.flight import build_verified, MissionRefused, plan_return_path

    plan, model = ctx['plan'], ctx['model']
    path = plan['path']
    back = None
    if args.end == EndAction.RETURN.value:
        try:
            back = plan_return_path(model.env, path[-1], path[0], plan.get('config') or {})
        except MissionRefused as exc:
            _write_report(args, {'ok': False, 'reason': exc.reason})
            raise _Exit(EXIT_FAILURE, f'{exc.reason}; try --end land or --end none') from None
        except ValueError as exc:
            raise _Exit(EXIT_BAD_INPUT, f'cannot plan the return path: {exc}') from None
    try:
        return build_verified(
            path, model, ctx['origin'], autopilot=args.autopilot, alt_frame=args.alt_frame,
            end_action=args.end, home_xy=home_xy, home_alt_m=home_alt, home_latlon=home_latlon,
            home_source=home_source, max_home_offset_m=max_offset,
            allow_home_offset=allow_offset, speed_m_s=args.speed, max_items=args.max_items,
            max_deviation_h_m=args.max_dev_h, max_deviation_v_m=args.max_dev_v,
            to_geodetic=ctx['to_geodetic'], terrain_alt=ctx['terrain_alt'], rtl_alt_m=rtl_alt,
            return_path=back, extra_is_safe=ctx['is_safe'])
    except MissionRefused as exc:
        _write_report(args, {**exc.report, 'ok': False, 'reason': exc.reason})
        raise _Exit(EXIT_FAILURE, exc.reason) from None
    except ValueError as exc:
        raise _Exit(EXIT_BAD_INPUT, str(exc)) from None


def _write_report(args, doc):
    target = getattr(args, 'json_out', None)
    if not target:
        return
    doc = dict(doc)
    doc['plan'] = args.plan
    try:
        with open(target, 'w', encoding='utf-8') as f:
            json.dump(doc, f, indent=1)
    except OSError as exc:
        raise _Exit(EXIT_BAD_INPUT, f'cannot write {target}: {exc.strerror}') from None


def _describe_mission(plan, verified, args, out):
    mission = verified.mission
    alt = {AltFrame.RELATIVE: 'relative to home', AltFrame.ABSOLUTE: 'absolute (AMSL)',
           AltFrame.TERRAIN: 'above terrain'}[mission.alt_frame]
    algo = plan.get('algorithm')
    algo_text = f' ({algo}, seed {plan.get("seed")})' if algo else ''
    print(f'plan: {args.plan}{algo_text}: {mission.n_path_points} path points -> '
          f'{len(mission.waypoints)} waypoints, verified as straight legs', file=out)
    speed = f', speed {mission.speed_m_s:g} m/s' if mission.speed_m_s else ''
    print(f'mission: {len(mission.items)} items for {mission.autopilot.value}, altitude {alt}, '
          f'end {mission.end_action.value}{speed}', file=out)
    print(f'home: {mission.home.lat:.7f}, {mission.home.lon:.7f}, ground altitude '
          f'{mission.home.alt:.2f} m AMSL ({verified.home_source}), '
          f"{verified.home_offset_m:.1f} m from the plan's start", file=out)
    for name, fid in (('fidelity', verified.fidelity), ('return', verified.return_fidelity)):
        if fid is None:
            continue
        p, c = fid['max_crash_probability'], fid['cost']
        print(f'{name}: max deviation {fid["max_deviation_h_m"]:.2f} m horizontal (bound '
              f'{args.max_dev_h:g}), {fid["max_deviation_v_m"]:.2f} m vertical (bound '
              f'{args.max_dev_v:g}); max crash probability mission {p["mission"]:.4f}, path '
              f'{p["path"]:.4f} (track envelope; nominal {p["mission_nominal"]:.4f}, '
              f'{p["path_nominal"]:.4f}); cost mission {c["mission"]["total"]:.4f}, path '
              f'{c["path"]["total"]:.4f} ({100 * c["relative"]:+.2f} %, tolerance '
              f'{100 * c["tolerance"]:g} %)', file=out)
    if verified.rtl_alt_m is not None:
        print(f'rtl: return altitude {verified.rtl_alt_m:g} m above home', file=out)
    legs = ', '.join(f'{leg.name} ok' for leg in verified.flight.legs)
    envelope = verified.fidelity['envelope_m']
    print(f'flight: verified with a {envelope["horizontal"]:g} m / {envelope["vertical"]:g} m '
          f'track envelope: {legs}', file=out)


def item_table(items):
    """
    Return mission items as an aligned text table.

    Parameters
    ----------
    items : sequence of MissionItem
        The items.

    Returns
    -------
    str
        One header line and one line per item.

    """
    lines = [f'{"seq":>4} {"command":<16} {"frame":>5} {"lat":>12} {"lon":>13} {"alt m":>9}  '
             'params']
    for it in items:
        name = COMMAND_NAMES.get(it.command, str(it.command))
        params = ' '.join(f'{p:g}' for p in it.params)
        if it.has_location:
            pos = f'{it.lat_deg:12.7f} {it.lon_deg:13.7f} {it.alt_m:9.2f}'
        else:
            pos = f'{"":12} {"":13} {"":9}'
        lines.append(f'{it.seq:>4} {name:<16} {it.frame:>5} {pos}  {params}')
    return '\n'.join(lines)


class _ProgressPrinter:
    """Print upload progress on stderr: in place on a terminal, per phase otherwise."""

    def __init__(self, stream):
        self.stream = stream
        self.tty = bool(getattr(stream, 'isatty', lambda: False)())
        self.phase = None

    def __call__(self, p):
        if p.phase in ('upload', 'download') and p.message and 'restarting' in p.message:
            print(f'\n{p.phase}: {p.message}' if self.tty else f'{p.phase}: {p.message}',
                  file=self.stream, flush=True)
        elif p.phase in ('upload', 'download') and p.total:
            line = f'{p.phase}: {p.done}/{p.total} items'
            if p.retries:
                line += f', {p.retries} retries'
            if self.tty:
                end = '\n' if p.done == p.total else ''
                print('\r' + line, end=end, file=self.stream, flush=True)
            elif p.done == p.total or p.phase != self.phase:
                print(line, file=self.stream, flush=True)
        elif p.message:
            print(f'{p.phase}: {p.message}', file=self.stream, flush=True)
        self.phase = p.phase


def _duration(seconds):
    return f'{seconds * 1e3:.1f} ms' if seconds < 1 else f'{seconds:.2f} s'


def _check_url(url):
    if not any(url.startswith(prefix) for prefix in _URL_PREFIXES):
        raise _Exit(EXIT_BAD_INPUT, f'--url must be a pymavlink connection such as '
                                    f'udpout:127.0.0.1:14550, got {url!r}')


def _run_link(args, job, err):
    """Open the link, run ``job(conn, cancel, progress)`` in a worker; Ctrl-C cancels."""
    from agwo_planner.mavlink import uploader

    _check_url(args.url)
    noise = io.StringIO()
    try:
        with contextlib.redirect_stdout(noise):     # pymavlink prints its connect retries
            conn = uploader.connect(args.url)
    except (OSError, ValueError) as exc:
        raise _Exit(EXIT_BAD_INPUT, f'cannot open {args.url}: {exc}') from None
    cancel = threading.Event()
    box = {}

    def work():
        try:
            box['result'] = job(conn, cancel, _ProgressPrinter(err))
        except BaseException as exc:   # noqa: B902 - handed to the main thread below
            box['error'] = exc

    worker = threading.Thread(target=work, name='agwo-mission', daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.1)
    except KeyboardInterrupt:
        cancel.set()
        worker.join(5.0)
    finally:
        conn.close()
    if 'error' in box:
        exc = box['error']
        if isinstance(exc, uploader.MissionUploadError):
            raise _Exit(EXIT_FAILURE, f'{exc.phase} failed ({exc.result_name}): {exc}') from None
        if isinstance(exc, ValueError):
            raise _Exit(EXIT_BAD_INPUT, str(exc)) from None
        raise exc
    return box.get('result')


def _link_kwargs(args):
    return {'timeout_s': args.timeout, 'item_timeout_s': args.item_timeout,
            'retries': args.retries, 'heartbeat_timeout_s': args.heartbeat_timeout,
            'target_system': args.target_system, 'target_component': args.target_component}


def _guarded(fn, args, out, err, **kwargs):
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        return fn(args, out=out, err=err, **kwargs)
    except _Exit as exc:
        message = ' '.join(str(exc).split())
        print(f'agwo mission: error: {message}', file=err)
        return exc.code


# --- actions ---------------------------------------------------------------------------
def run_upload(args, *, is_safe=None, out=None, err=None):
    """
    Run ``agwo mission upload``; return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    is_safe : callable, optional
        An extra verifier of straight legs every thinning must also pass (the
        plan's own model from :func:`planner_hooks` always applies).
    out : file, optional
        Summary stream (stdout).
    err : file, optional
        Progress and error stream (stderr).

    Returns
    -------
    int
        0 success, 1 failure, 2 bad input.

    """
    return _guarded(_upload, args, out, err, is_safe=is_safe)


def _upload(args, *, out, err, is_safe):
    ctx = _context(args, is_safe)
    box = {}

    def job(conn, cancel, progress):
        from agwo_planner.mavlink import uploader
        from agwo_planner.mavlink.geodesy import geodetic_to_map_xy

        kw = _link_kwargs(args)
        target = uploader.wait_heartbeat(conn, target_system=kw['target_system'],
                                         target_component=kw['target_component'],
                                         timeout_s=kw['heartbeat_timeout_s'],
                                         cancel_event=cancel)
        state = uploader.read_vehicle_state(conn, target=target, autopilot=args.autopilot,
                                            timeout_s=args.state_timeout,
                                            retries=args.retries, cancel_event=cancel,
                                            progress=progress)
        if state.home is None:
            _write_report(args, {'ok': False, 'reason': 'no home'})
            said = f' ({"; ".join(state.notes)})' if state.notes else ''
            raise _Exit(EXIT_FAILURE, 'the vehicle reports no home position yet (no position '
                                      'fix?): the takeoff and the leg to the first waypoint '
                                      f'cannot be verified; nothing uploaded{said}')
        origin = ctx['origin']
        hx, hy = geodetic_to_map_xy(state.home.lat, state.home.lon, origin, ctx['to_geodetic'])
        rtl = state.rtl_alt_m
        if args.end == EndAction.RTL.value and rtl is None:
            _write_report(args, {'ok': False, 'reason': 'no RTL altitude'})
            raise _Exit(EXIT_FAILURE, 'end action rtl: the vehicle did not report its RTL '
                                      'altitude, so the return leg cannot be verified; use '
                                      '--end return or --end land')
        verified = _verified(ctx, args, home_xy=(hx, hy), home_alt=state.home.alt,
                             home_latlon=(state.home.lat, state.home.lon),
                             home_source="the vehicle's HOME_POSITION", rtl_alt=rtl,
                             allow_offset=args.allow_home_offset,
                             max_offset=args.max_home_offset)
        box['verified'] = verified
        _describe_mission(ctx['plan'], verified, args, out)
        result = uploader.upload_mission(conn, verified.mission, target=target,
                                         clear=args.clear, start=args.start,
                                         progress=progress, cancel_event=cancel,
                                         **{k: v for k, v in kw.items()
                                            if k not in ('target_system', 'target_component')})
        return result

    result = _run_link(args, job, err)
    doc = box['verified'].report()
    t = result.target
    doc['vehicle'] = {'system': t.system, 'component': t.component,
                      'autopilot': t.autopilot_name, 'ack': result.ack}
    _write_report(args, doc)
    print(f'vehicle: system {t.system} component {t.component} ({t.autopilot_name}, '
          f'MAV_TYPE {t.vehicle_type})', file=out)
    u = result.upload
    print(f'upload: {result.ack}, {result.count} items in {_duration(u.duration_s)} '
          f'(re-sends {u.retries}, restarts {u.restarts}, duplicate requests '
          f'{u.duplicate_requests}, INVALID_SEQUENCE NACKs {u.nacks}, legacy requests '
          f'{u.legacy_requests})', file=out)
    if result.comparison is not None:
        print(f'verify: downloaded {len(result.downloaded)} items in '
              f'{_duration(result.download.duration_s)}, all match', file=out)
    for note in result.notes:
        print(f'note: {note}', file=out)
    if result.started:
        print(f'started: MAV_CMD_MISSION_START accepted (current item {result.current_set})',
              file=out)
    return EXIT_OK


def run_download(args, *, out=None, err=None):
    """
    Run ``agwo mission download``; return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    out : file, optional
        Table stream (stdout).
    err : file, optional
        Progress and error stream (stderr).

    Returns
    -------
    int
        0 success, 1 failure, 2 bad input.

    """
    return _guarded(_download, args, out, err)


def _download(args, *, out, err):
    fmt = output_format(args.out, args.format) if args.out else None
    if args.out:
        _check_writable(args.out)

    def job(conn, cancel, progress):
        from agwo_planner.mavlink import uploader
        kw = _link_kwargs(args)
        target = uploader.wait_heartbeat(conn, target_system=kw['target_system'],
                                         target_component=kw['target_component'],
                                         timeout_s=kw['heartbeat_timeout_s'],
                                         cancel_event=cancel)
        items, stats = uploader.download_mission(conn, target=target, timeout_s=kw['timeout_s'],
                                                 item_timeout_s=kw['item_timeout_s'],
                                                 retries=kw['retries'], progress=progress,
                                                 cancel_event=cancel)
        return target, items, stats

    target, items, stats = _run_link(args, job, err)
    if args.autopilot:
        autopilot = Autopilot(args.autopilot)
    elif target.autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        autopilot = Autopilot.ARDUPILOT
    elif target.autopilot == MAV_AUTOPILOT_PX4:
        autopilot = Autopilot.PX4
    else:
        autopilot = Autopilot.PX4
    print(f'vehicle: system {target.system} component {target.component} '
          f'({target.autopilot_name}); {len(items)} items in {_duration(stats.duration_s)} '
          f'(re-sends {stats.retries})', file=out)
    if items:
        print(item_table(items), file=out)
    if args.out:
        try:
            write_mission_file(args.out, items, fmt=fmt, autopilot=autopilot)
        except OSError as exc:
            raise _Exit(EXIT_BAD_INPUT, f'cannot write {args.out}: {exc.strerror}') from None
        except ValueError as exc:
            raise _Exit(EXIT_FAILURE, f'cannot export the mission: {exc}') from None
        print(f'wrote {args.out} ({fmt})', file=out)
    return EXIT_OK


def run_export(args, *, is_safe=None, out=None, err=None):
    """
    Run ``agwo mission export``; return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    is_safe : callable, optional
        An extra verifier of straight legs every thinning must also pass (the
        plan's own model from :func:`planner_hooks` always applies).
    out : file, optional
        Summary stream (stdout).
    err : file, optional
        Error stream (stderr).

    Returns
    -------
    int
        0 success, 1 failure, 2 bad input.

    """
    return _guarded(_export, args, out, err, is_safe=is_safe)


def _check_writable(target):
    from agwo_planner.cli.main import check_output_file

    try:
        check_output_file(target, '--out')
    except ValueError as exc:
        raise _Exit(EXIT_BAD_INPUT, str(exc)) from None


def _export(args, *, out, err, is_safe):
    fmt = output_format(args.out, args.format)
    _check_writable(args.out)
    ctx = _context(args, is_safe)
    start = ctx['plan']['path'][0]
    ground = _ground_z(ctx, start[:2])
    if args.home_alt is not None:
        home_alt, source = args.home_alt, '--home-alt'
    else:
        home_alt = ctx['origin'].alt + ground
        source = ('the origin altitude + the DEM under the start'
                  if ctx['terrain_alt'] is not None else
                  'the origin altitude + the terrain under the start')
    if args.end == EndAction.RTL.value and args.rtl_alt is None:
        raise _Exit(EXIT_BAD_INPUT, "--end rtl needs --rtl-alt M (the vehicle's RTL altitude "
                                    'above home) to verify the return leg')
    verified = _verified(ctx, args, home_xy=start[:2], home_alt=home_alt, home_latlon=None,
                         home_source=source, rtl_alt=args.rtl_alt)
    mission = verified.mission
    _describe_mission(ctx['plan'], verified, args, out)
    try:
        write_mission_file(args.out, mission.items, fmt=fmt,
                           autopilot=mission.autopilot, home=mission.home,
                           hover_speed_m_s=mission.speed_m_s)
    except OSError as exc:
        raise _Exit(EXIT_BAD_INPUT, f'cannot write {args.out}: {exc.strerror}') from None
    _write_report(args, verified.report())
    print(f'wrote {args.out} ({fmt}, {len(mission.items)} items)', file=out)
    return EXIT_OK


def main(argv=None, *, is_safe=None, out=None, err=None):
    """
    Run ``agwo mission ...`` on its own (``argv`` starts with ``'mission'``).

    Parameters
    ----------
    argv : list of str, optional
        Arguments, e.g. ``['mission', 'upload', '--plan', 'p.json', ...]``.
    is_safe : callable, optional
        Verifier passed to ``upload`` and ``export``.
    out : file, optional
        Summary stream.
    err : file, optional
        Progress and error stream.

    Returns
    -------
    int
        The exit code.

    """
    parser = argparse.ArgumentParser(prog='agwo')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    subparsers.required = True
    add_parser(subparsers)
    from agwo_planner.cli.main import default_data_dirs, join_negative_values

    default_data_dirs()
    try:
        args = parser.parse_args(join_negative_values(sys.argv[1:] if argv is None else argv))
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    kwargs = {'out': out, 'err': err}
    if args.func in (run_upload, run_export):
        kwargs['is_safe'] = is_safe
    return args.func(args, **kwargs)


if __name__ == '__main__':
    sys.exit(main())
