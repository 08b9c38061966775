# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""What flies is what was verified: both packaged scenarios, end actions, home, frames."""

import io
import json
import os
from pathlib import Path

from agwo_planner.cli import mission_cmd
from agwo_planner.cli.main import main
from agwo_planner.env.model import ConeThreat, Environment, Grid, NoFlyZone
from agwo_planner.mavlink.export import parse_wpl
from agwo_planner.mavlink.flight import (build_verified, EnvelopeGrid, FlightModel,
                                         MissionRefused, PROBABILITY_EPS, verify_flight)
from agwo_planner.mavlink.geodesy import GeoPoint
from agwo_planner.mavlink.items import item_map_z, MAV_CMD_NAV_WAYPOINT
from agwo_planner.mavlink.thinning import path_deviation, thin_path_indices
from agwo_planner.planning.fitness import max_crash_probability, polyline_fitness
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / 'agwo_planner' / 'data' / 'scenarios'
DEM = 'ChrismasTerrain.tif'
PAPER_ORIGIN = '--origin=-35.36,149.16,584'


def _dem_folder():
    candidates = os.environ.get('AGWO_DATA_DIR', '').split(os.pathsep) + [
        str(ROOT.parent / 'shared' / 'data')]
    found = [f for f in candidates if f and (Path(f) / DEM).is_file()]
    if not found:
        pytest.skip(f'{DEM} not found in {candidates} (set AGWO_DATA_DIR to its folder)')
    return found[0]


@pytest.fixture(scope='module')
def plans(tmp_path_factory):
    """Plan both packaged scenarios once: {name: (plan file, extra export arguments)}."""
    folder = tmp_path_factory.mktemp('plans')
    out = {}
    paper = folder / 'paper.json'
    assert main(['plan', '--scenario', str(SCENARIOS / 'paper.yaml'), '--iters', '150',
                 '--seed', '1', '--json', str(paper), '--quiet']) == 0
    out['paper'] = (paper, [PAPER_ORIGIN])
    return out


@pytest.fixture(scope='module')
def christmas(tmp_path_factory):
    data = _dem_folder()
    previous = os.environ.get('AGWO_DATA_DIR')
    os.environ['AGWO_DATA_DIR'] = data
    try:
        plan = tmp_path_factory.mktemp('xmas') / 'christmas.json'
        assert main(['plan', '--scenario', str(SCENARIOS / 'christmas.yaml'), '--json',
                     str(plan), '--quiet']) == 0
        yield plan
    finally:
        if previous is None:
            os.environ.pop('AGWO_DATA_DIR', None)
        else:
            os.environ['AGWO_DATA_DIR'] = previous


def _export(plan, tmp_path, *extra, name='m'):
    out, err = io.StringIO(), io.StringIO()
    report = tmp_path / f'{name}.json'
    wpl = tmp_path / f'{name}.waypoints'
    code = mission_cmd.main(['mission', 'export', '--plan', str(plan), '--format', 'wpl',
                             '--out', str(wpl), '--json', str(report), *extra], out=out,
                            err=err)
    doc = json.loads(report.read_text()) if report.exists() else None
    return code, out.getvalue(), err.getvalue(), doc, wpl


def _check_fidelity(plan_file, doc, bound_h=10.0, bound_v=5.0):
    plan = json.loads(Path(plan_file).read_text())
    path = np.asarray(plan['path'])
    fid = doc['fidelity']
    assert fid['path_points'] == len(path) and 2 <= fid['waypoints'] < len(path) / 5
    assert fid['max_deviation_h_m'] <= bound_h and fid['max_deviation_v_m'] <= bound_v
    p = fid['max_crash_probability']
    assert p['mission'] <= p['path'] + PROBABILITY_EPS
    assert p['mission_nominal'] <= p['path_nominal'] + PROBABILITY_EPS
    assert fid['cost']['mission']['total'] <= fid['cost']['path']['total'] * 1.01
    return plan, path


def test_paper_mission_follows_the_verified_path_and_returns_verified(plans, tmp_path):
    plan_file, extra = plans['paper']
    code, out, err, doc, wpl = _export(plan_file, tmp_path, *extra)
    assert code == 0, err
    plan, path = _check_fidelity(plan_file, doc)
    assert doc['end_action'] == 'return' and doc['ok']
    names = [leg['name'] for leg in doc['flight']['legs']]
    assert names[:3] == ['takeoff', 'first leg', 'mission'] and names[-1] == 'landing'
    assert 'return' in names and all(leg['ok'] for leg in doc['flight']['legs'])
    back = doc['return_fidelity']
    assert back['max_deviation_h_m'] <= 10.0 and back['max_deviation_v_m'] <= 5.0
    assert back['max_crash_probability']['mission'] <= \
        back['max_crash_probability']['path'] + PROBABILITY_EPS
    items = parse_wpl(wpl.read_text())
    assert len(items) <= 200 and items[-1].command == 21        # NAV_LAND at the start
    assert 'max deviation' in out and 'flight: verified' in out and 'takeoff ok' in out
    # an independent recomputation of the deviation from the items as written: map z
    # back from the relative altitudes, lat/lon back through the ENU plane
    from agwo_planner.mavlink.geodesy import global_to_map
    origin = GeoPoint(-35.36, 149.16, 584.0)
    home_alt = doc['home']['alt_amsl_m']
    wps = [it for it in items if it.command == MAV_CMD_NAV_WAYPOINT and it.seq > 0]
    n = doc['fidelity']['waypoints']
    lla = np.array([[it.lat_deg, it.lon_deg, 0.0] for it in wps[:n]])
    xy = global_to_map(lla, origin)[:, :2]
    z = item_map_z([it.alt_m for it in wps[:n]], mission_cmd.AltFrame.RELATIVE,
                   origin_alt=origin.alt, home_alt=home_alt)
    keep = [int(np.argmin(np.hypot(*(path[:, :2] - p).T))) for p in xy]
    assert np.abs(path[keep, 2] - z).max() < 0.01
    assert np.hypot(*(path[keep, :2] - xy).T).max() < 0.01
    dev_h, dev_v = path_deviation(path, keep)
    assert dev_h == pytest.approx(doc['fidelity']['max_deviation_h_m'], abs=1e-6)
    assert dev_v == pytest.approx(doc['fidelity']['max_deviation_v_m'], abs=1e-6)


def test_paper_rtl_through_the_mountains_is_refused_with_the_reason(plans, tmp_path):
    plan_file, extra = plans['paper']
    code, out, err, doc, wpl = _export(plan_file, tmp_path, *extra, '--end', 'rtl',
                                       '--rtl-alt', '15')
    assert code == 1 and not wpl.exists()
    assert 'end action rtl refused: rtl leg: TERRAIN_CLEARANCE' in err
    assert "use end action 'return'" in err and 'Traceback' not in err
    assert doc['ok'] is False and doc['flight']['legs'][-2]['name'] == 'rtl leg'
    # it returns at the goal's altitude, 2000 m, straight home
    assert {p[2] for p in doc['flight']['legs'][-2]['points']} == {2000.0}
    code, _, err, _, _ = _export(plan_file, tmp_path, *extra, '--end', 'rtl', name='x')
    assert code == 2 and '--rtl-alt' in err


def test_paper_absolute_frame_is_origin_altitude_plus_map_z(plans, tmp_path):
    plan_file, extra = plans['paper']
    code, _, err, doc, wpl = _export(plan_file, tmp_path, *extra, '--alt-frame', 'absolute',
                                     '--end', 'land')
    assert code == 0, err
    path = np.asarray(json.loads(plan_file.read_text())['path'])
    items = parse_wpl(wpl.read_text())
    wps = [it for it in items if it.command == MAV_CMD_NAV_WAYPOINT and it.seq > 0]
    assert len(wps) == doc['fidelity']['waypoints']
    assert wps[0].alt_m == pytest.approx(584.0 + path[0, 2], abs=1e-3)      # 3584 m AMSL
    assert wps[-1].alt_m == pytest.approx(584.0 + path[-1, 2], abs=1e-3)
    takeoff = items[1]
    assert takeoff.command == 22 and takeoff.alt_m == pytest.approx(584.0 + path[0, 2], abs=1e-3)
    assert [leg['name'] for leg in doc['flight']['legs']][-1] == 'landing'


def test_christmas_mission_fidelity_and_refused_rtl(christmas, tmp_path):
    code, out, err, doc, _ = _export(christmas, tmp_path, '--end', 'land')
    assert code == 0, err
    plan, path = _check_fidelity(christmas, doc)
    assert len(path) > 1000 and doc['fidelity']['waypoints'] >= 10
    assert [leg['name'] for leg in doc['flight']['legs']] == ['takeoff', 'first leg',
                                                              'mission', 'landing']
    code, out, err, doc, _ = _export(christmas, tmp_path, '--end', 'rtl', '--rtl-alt', '15',
                                     name='rtl')
    assert code == 1 and 'end action rtl refused' in err and doc['ok'] is False
    # a tighter bound keeps more waypoints and still holds
    code, _, err, tight, _ = _export(christmas, tmp_path, '--end', 'none', '--max-dev-h', '3',
                                     '--max-dev-v', '2', name='tight')
    assert code == 0, err
    _check_fidelity(christmas, tight, 3.0, 2.0)
    assert tight['fidelity']['waypoints'] > 10


# --- pure checks on a small world ----------------------------------------------------------
def _world():
    dem = Grid(np.zeros((41, 41)), 0.0, 0.0, 25.0, 25.0)                 # 1 km square, flat
    return Environment.from_dem(
        dem, cones=(ConeThreat(800.0, 800.0, 300.0, 0.0, 100.0),),
        no_fly=(NoFlyZone(500.0, 300.0, 50.0),), origin=(-35.36, 149.16, 584.0))


def _model(env=None, **kw):
    return FlightModel(env or _world(), d_t_min=10.0, d_t_max=60.0, **kw)


def test_track_envelope_is_checked_conservatively():
    m = _model()
    # passes 53 m from the no-fly axis (radius 50): nominally clear, not with 5 m of envelope
    leg = np.array([[100.0, 353.0, 60.0], [900.0, 353.0, 60.0]])
    assert m.check_track(leg, name='x', vertical=False).ok is False
    assert 'NO_FLY_ZONE' in m.check_track(leg).reason
    assert _model(envelope_h_m=1.0).check_track(leg).ok
    # the threat is scored at the worst point of the envelope: closer and lower
    p_nominal, _ = max_crash_probability(m.env, leg, d_t_min=10, d_t_max=60, spacing=12.5)
    p_envelope, _ = m.max_probability(leg)
    assert p_envelope >= p_nominal
    # the same polyline function scores the mission and the path (eq. 4-9)
    fit = polyline_fitness(m.env, leg, d_t_min=10.0, d_t_max=60.0, spacing=12.5)
    assert fit.fuel == pytest.approx(0.8) and fit.total == pytest.approx(fit.fuel + fit.threat)


def test_takeoff_landing_and_rtl_parts():
    m = _model()
    path = np.array([[100.0, 100.0, 40.0], [400.0, 100.0, 40.0], [400.0, 500.0, 40.0]])
    ok = verify_flight(m, home=(100.0, 100.0, 0.0), takeoff_z=40.0, waypoints=path,
                       end='land', max_probability=1.0)
    assert ok.ok and [g.name for g in ok.legs] == ['takeoff', 'first leg', 'mission',
                                                   'landing']
    # a takeoff inside the no-fly cylinder is refused
    bad = verify_flight(m, home=(500.0, 300.0, 0.0), takeoff_z=40.0, waypoints=path,
                        end='none', max_probability=1.0)
    assert not bad.ok and bad.reason.startswith('takeoff: the column')
    # RTL at 40 m flies straight home through the no-fly zone: refused; at 200 m it passes
    loop = np.array([[100.0, 300.0, 40.0], [100.0, 100.0, 40.0], [900.0, 100.0, 60.0],
                     [900.0, 300.0, 60.0]])
    home = (100.0, 300.0, 0.0)
    rtl = verify_flight(m, home=home, takeoff_z=40.0, waypoints=loop, end='rtl',
                        rtl_alt_m=15.0, max_probability=1.0)
    assert not rtl.ok and rtl.reason.startswith('rtl leg: NO_FLY_ZONE'), rtl.reason
    high = verify_flight(_model(_world_with_low_zone()), home=home, takeoff_z=40.0,
                         waypoints=loop, end='rtl', rtl_alt_m=200.0, max_probability=1.0)
    assert [g.name for g in high.legs][-3:] == ['rtl climb', 'rtl leg', 'rtl descent']
    assert high.ok, high.reason


def test_rtl_near_home_is_refused_where_a_return_cone_could_lower_it():
    m = _model(_world_with_low_zone())
    home = (100.0, 300.0, 0.0)
    # ends 300 m from home at 40 m: RTL at 200 m needs a climb, and a cone of slope 0.5
    # reaches 400 m out, so the return could be lower than verified
    near = np.array([[100.0, 100.0, 40.0], [400.0, 100.0, 40.0], [400.0, 300.0, 40.0]])
    rtl = verify_flight(m, home=home, takeoff_z=40.0, waypoints=near, end='rtl',
                        rtl_alt_m=200.0, max_probability=1.0)
    assert not rtl.ok and rtl.reason.startswith('rtl cone: RTL would start 300 m from home, '
                                                'within 400 m'), rtl.reason
    # no climb needed (already above the RTL altitude): no cone can lower it
    high = verify_flight(m, home=home, takeoff_z=40.0, waypoints=near, end='rtl',
                         rtl_alt_m=30.0, max_probability=1.0)
    assert 'rtl cone' not in [g.name for g in high.legs]
    # beyond the cone's reach (the loop above ends 800 m out): verified as before
    far = np.vstack([near[:2], [[900.0, 100.0, 60.0], [900.0, 300.0, 60.0]]])
    assert verify_flight(m, home=home, takeoff_z=40.0, waypoints=far, end='rtl',
                         rtl_alt_m=200.0, max_probability=1.0).ok


def _world_with_low_zone():
    dem = Grid(np.zeros((41, 41)), 0.0, 0.0, 25.0, 25.0)
    return Environment.from_dem(dem, no_fly=(NoFlyZone(500.0, 300.0, 50.0, 0.0, 150.0),))


def test_home_ten_km_off_is_refused_with_the_distance():
    big = Grid(np.zeros((5, 121)), 0.0, 0.0, 100.0, 100.0)              # 12 km x 400 m
    env = Environment.from_dem(big, origin=(-35.36, 149.16, 584.0))
    m = _model(env)
    t = np.linspace(0.0, 1.0, 200)[:, None]
    path = np.array([11000.0, 200.0, 50.0]) + t * np.array([900.0, 0.0, 0.0])
    kw = {'autopilot': 'ardupilot', 'end_action': 'none', 'home_alt_m': 584.0}
    with pytest.raises(MissionRefused, match=r"home is 10000\.0 m from the plan's start"):
        build_verified(path, m, GeoPoint(-35.36, 149.16, 584.0), home_xy=(1000.0, 200.0),
                       **kw)
    # opted in: the takeoff there and the 10 km leg are verified and reported
    done = build_verified(path, m, GeoPoint(-35.36, 149.16, 584.0), home_xy=(1000.0, 200.0),
                          allow_home_offset=True, **kw)
    legs = {g.name: g for g in done.flight.legs}
    assert legs['first leg'].ok and legs['first leg'].length_m == pytest.approx(10000.0)
    assert done.report()['home']['offset_from_start_m'] == pytest.approx(10000.0)


def test_thinning_keeps_the_corners_that_would_cut_into_the_threat_band():
    cone = ConeThreat(500.0, 500.0, 300.0, 0.0, 100.0)    # its threat band ends near 150 m
    env = Environment.from_dem(Grid(np.zeros((41, 41)), 0.0, 0.0, 25.0, 25.0), cones=(cone,))
    m = _model(env)
    a = np.linspace(np.pi, 2 * np.pi, 600)
    path = np.column_stack([500 + 150 * np.cos(a), 500 + 150 * np.sin(a), np.full(600, 50.0)])
    assert m.nominal_probability(path) == 0.0 and m.reference(path)[0] == 0.0
    checked = thin_path_indices(path, m.path_checker(path))
    bounded = thin_path_indices(path, lambda points: (True, ''))   # deviation bounds only
    assert len(checked) > len(bounded)
    fid = m.fidelity(path, checked)
    assert fid['max_crash_probability']['mission'] == 0.0
    assert fid['max_crash_probability']['mission_nominal'] == 0.0
    assert m.max_probability(path[bounded])[0] > 0.0        # what the bounds alone allow


@pytest.mark.parametrize('dx, radius', [(10.0, 5.0), (5.0, 5.0), (100.0, 5.0), (3.0, 7.5)])
def test_envelope_grid_bounds_the_terrain_within_the_square(dx, radius):
    rng = np.random.default_rng(int(dx * 10))
    heights = rng.normal(size=(30, 40)) * 50.0
    grid = Grid(heights, 0.0, 0.0, dx, 1.3 * dx)
    envelope = EnvelopeGrid(heights, 0.0, 0.0, dx, 1.3 * dx, radius=radius)
    _, xmax, _, ymax = grid.extent
    pts = rng.uniform([radius, radius], [xmax - radius, ymax - radius], size=(1500, 2))
    offsets = np.linspace(-radius, radius, 31)
    brute = np.max([grid.cell_max(pts[:, 0] + ox, pts[:, 1] + oy)
                    for ox in offsets for oy in offsets], axis=0)
    bound = envelope.cell_max(pts[:, 0], pts[:, 1])
    assert np.all(bound >= brute)
    # tight: at most one node row more than the square needs, never the whole grid's top
    assert np.mean(bound < heights.max()) > 0.5
    assert np.isnan(envelope.cell_max(np.array([xmax + 1.0]), np.array([0.0]))[0])
    with pytest.raises(ValueError, match='radius'):
        EnvelopeGrid(heights, 0.0, 0.0, dx, dx, radius=-1.0)


def test_home_a_centimetre_off_a_start_on_the_map_edge_is_snapped_onto_it():
    env = Environment.from_dem(Grid(np.zeros((5, 41)), 0.0, 0.0, 100.0, 100.0),
                               origin=(-35.36, 149.16, 584.0))
    m = _model(env)
    t = np.linspace(0.0, 1.0, 100)[:, None]
    path = np.array([0.0, 200.0, 50.0]) + t * np.array([2000.0, 0.0, 0.0])   # starts at x = 0
    kw = {'autopilot': 'ardupilot', 'end_action': 'none', 'home_alt_m': 584.0}
    done = build_verified(path, m, GeoPoint(-35.36, 149.16, 584.0), home_xy=(-0.004, 200.0),
                          **kw)
    assert {g.name: g.ok for g in done.flight.legs}['takeoff']
    # half a metre outside is not a rounding error: the takeoff there is outside the map
    with pytest.raises(MissionRefused, match='outside the map'):
        build_verified(path, m, GeoPoint(-35.36, 149.16, 584.0), home_xy=(-0.5, 200.0),
                       allow_home_offset=True, **kw)
