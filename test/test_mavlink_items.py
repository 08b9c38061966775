# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Mission model: path thinning with re-verification, typed items, mission framing."""

import dataclasses
import math

from agwo_planner.mavlink import (AltFrame, Autopilot, build_mission, compare_missions,
                                  EndAction, MissionItem, thin_path, UnsafePathError)
from agwo_planner.mavlink import items as mi
from agwo_planner.mavlink.thinning import (douglas_peucker, leg_deviation, path_deviation,
                                           thin_path_indices)
from mavlink_testkit import clearance_verifier, detour_path, ORIGIN
import numpy as np
import pymap3d
import pytest


def _always_safe(points):
    return True, ''


# --- thinning ----------------------------------------------------------------------------
def test_dense_straight_path_thins_to_its_endpoints():
    t = np.linspace(0.0, 1.0, 1000)[:, None]
    path = np.array([10.0, -20.0, 950.0]) + t * np.array([2500.0, 1200.0, 150.0])
    calls = []
    out = thin_path(path, clearance_verifier(calls=calls))
    assert out.shape == (2, 3)
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    assert calls[-1][1] is True and np.array_equal(calls[-1][0], out)


def test_corner_is_kept_when_cutting_it_is_unsafe_or_too_far():
    leg1 = np.column_stack([np.linspace(0, 1000, 200), np.zeros(200), np.full(200, 650.0)])
    leg2 = np.column_stack([np.full(200, 1000.0), np.linspace(0, 1000, 200), np.full(200, 650.0)])
    path = np.vstack([leg1, leg2[1:]])
    corner = np.array([1000.0, 0.0, 650.0])

    def no_cut(points):            # a no-fly box on the chord that cuts the corner
        pts = np.asarray(points)
        s = np.linspace(0, 1, 200)[:, None]
        dense = np.vstack([a + s * (b - a) for a, b in zip(pts[:-1], pts[1:])])
        inside = (dense[:, 0] > 400) & (dense[:, 0] < 600) & (dense[:, 1] > 400) \
            & (dense[:, 1] < 600)
        return (not inside.any(), 'crosses the no-fly box')

    out = thin_path(path, no_cut)
    assert out.tolist() == [path[0].tolist(), corner.tolist(), path[-1].tolist()]
    # a verifier that accepts everything merges the corner away with unbounded deviation ...
    assert len(thin_path(path, _always_safe, max_deviation_h_m=1e6,
                         max_deviation_v_m=1e6)) == 2
    # ... but not within the default bounds (10 m / 5 m) from the planned path
    bounded = thin_path(path, _always_safe)
    assert bounded.tolist() == [path[0].tolist(), corner.tolist(), path[-1].tolist()]


def test_refuses_when_even_the_unthinned_path_is_unsafe():
    path = detour_path(lateral=0.0)            # straight through the hill
    with pytest.raises(UnsafePathError, match='unthinned path is not safe: clearance') as info:
        thin_path(path, clearance_verifier())
    assert 'clearance' in info.value.reason


@pytest.mark.parametrize('seed', [0, 1, 2, 3])
def test_result_always_passes_the_verifier(seed):
    rng = np.random.default_rng(seed)
    path = detour_path(n=int(rng.integers(150, 600)), lateral=float(rng.uniform(700, 1100)),
                       altitude=float(rng.uniform(690, 720)))
    path[:, 2] += rng.normal(0.0, 1.0, len(path))
    calls = []
    verifier = clearance_verifier(calls=calls)
    bound_h, bound_v = float(rng.uniform(5.0, 40.0)), float(rng.uniform(4.0, 8.0))
    keep = thin_path_indices(path, verifier, max_deviation_h_m=bound_h,
                             max_deviation_v_m=bound_v)
    out = path[keep]
    assert np.array_equal(out, thin_path(path, verifier, max_deviation_h_m=bound_h,
                                         max_deviation_v_m=bound_v))
    assert 3 <= len(out) < len(path) // 4           # the straight line is unsafe
    dev_h, dev_v = path_deviation(path, keep)       # every dense point near its leg
    assert dev_h <= bound_h and dev_v <= bound_v
    assert verifier(out)[0]                          # an independent re-check
    # what is returned is exactly a polyline the verifier accepted, made of path points
    assert any(ok and np.array_equal(pts, out) for pts, ok in calls)
    assert all(any(np.array_equal(p, q) for q in path) for p in out)
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    # no chord can be merged further without failing the verifier or the bounds
    for k in range(1, len(out) - 1):
        merged = np.delete(keep, k)
        h, v = path_deviation(path, merged)
        assert not verifier(path[merged])[0] or h > bound_h or v > bound_v


def test_max_items_that_cannot_be_met_raise():
    with pytest.raises(UnsafePathError, match='at most 2 points'):
        thin_path(detour_path(), clearance_verifier(), max_items=2)


def test_thin_path_argument_errors():
    with pytest.raises(ValueError, match=r'path must have shape \(n, 3\)'):
        thin_path(np.zeros((5, 2)), _always_safe)
    with pytest.raises(ValueError, match='at least 2 points'):
        thin_path(np.zeros((1, 3)), _always_safe)
    with pytest.raises(ValueError, match='path must be finite, point 1'):
        thin_path([[0, 0, 0], [np.nan, 0, 0], [1, 1, 1]], _always_safe)
    with pytest.raises(ValueError, match='is_safe must be callable'):
        thin_path(detour_path(), None)
    with pytest.raises(ValueError, match='max_items must be an integer >= 2'):
        thin_path(detour_path(), _always_safe, max_items=1)
    with pytest.raises(ValueError, match='max_deviation_h_m must be a finite number'):
        thin_path(detour_path(), _always_safe, max_deviation_h_m=-1.0)
    with pytest.raises(ValueError, match='max_deviation_v_m'):
        thin_path(detour_path(), _always_safe, max_deviation_v_m=math.nan)


def test_douglas_peucker_tolerance():
    x = np.linspace(0, 100, 101)
    path = np.column_stack([x, np.where(x < 50, 0.0, 3.0), np.zeros_like(x)])
    assert douglas_peucker(path, 10.0).tolist() == [0, 100]
    kept = douglas_peucker(path, 1.0).tolist()
    assert kept[0] == 0 and kept[-1] == 100 and {49, 50} <= set(kept)
    # the vertical bound applies to the altitude along the leg, separately
    climb = np.column_stack([x, np.zeros_like(x), np.where(x < 50, 0.0, 3.0)])
    assert douglas_peucker(climb, 10.0, 5.0).tolist() == [0, 100]
    assert {49, 50} <= set(douglas_peucker(climb, 10.0, 1.0).tolist())


def test_leg_deviation_is_horizontal_distance_and_altitude_along_the_leg():
    a, b = np.array([0.0, 0.0, 100.0]), np.array([100.0, 0.0, 200.0])
    pts = np.array([[50.0, 4.0, 152.0], [-10.0, 0.0, 100.0], [25.0, -3.0, 120.0]])
    h, v = leg_deviation(pts, a, b)
    assert h.tolist() == pytest.approx([4.0, 10.0, 3.0])
    assert v.tolist() == pytest.approx([2.0, 0.0, 5.0])
    assert path_deviation(np.vstack([a, pts[:1], b]), [0, 2]) == pytest.approx((4.0, 2.0))


# --- mission items ----------------------------------------------------------------------
def test_mission_item_is_frozen_float32_and_nan_aware():
    a = MissionItem(seq=0, frame=6, command=16, params=(0, 0, 0, math.nan), lat_e7=1,
                    lon_e7=2, alt_m=30.7)
    b = MissionItem(seq=0, frame=6, command=16, params=(0, 0, 0, float('nan')), lat_e7=1,
                    lon_e7=2, alt_m=float(np.float32(30.7)))
    assert a == b and hash(a) == hash(b)
    assert a.alt_m == float(np.float32(30.7)) != 30.7
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.alt_m = 1.0
    assert a.replace(alt_m=31.0) != a


@pytest.mark.parametrize('kwargs, match', [
    ({'lat_e7': 900_000_001}, 'lat_e7 must be in'),
    ({'lon_e7': 1.5}, 'lon_e7 must be an int'),
    ({'seq': True}, 'seq must be an int'),
    ({'params': (0, 0, 0)}, 'params must have 4 values'),
    ({'params': (0, 0, 0, math.inf)}, 'must not be infinite'),
    ({'alt_m': math.nan}, 'alt_m must be finite'),
    ({'current': 2}, 'current must be in'),
])
def test_mission_item_validation(kwargs, match):
    fields = {'seq': 0, 'frame': 6, 'command': 16}
    fields.update(kwargs)
    with pytest.raises(ValueError, match=match):
        MissionItem(**fields)


def _expected_e7(point):
    lat, lon, _ = pymap3d.enu2geodetic(point[0], point[1], 0.0, *ORIGIN)
    return round(lat * 1e7), round(lon * 1e7)


def test_ardupilot_mission_framing_and_values():
    path = detour_path()
    m = build_mission(path, ORIGIN, is_safe=clearance_verifier(), autopilot='ardupilot',
                      speed_m_s=7.5, end_action='rtl')
    items = m.items
    assert [it.seq for it in items] == list(range(len(items)))
    assert [it.current for it in items] == [1] + [0] * (len(items) - 1)
    home, takeoff, speed = items[:3]
    # seq 0: the home placeholder (absolute altitude), seq 1: the takeoff
    assert (home.command, home.frame) == (mi.MAV_CMD_NAV_WAYPOINT, mi.MAV_FRAME_GLOBAL_INT)
    assert (home.lat_e7, home.lon_e7) == _expected_e7(path[0]) and home.alt_m == ORIGIN[2]
    assert (takeoff.command, takeoff.frame) == (mi.MAV_CMD_NAV_TAKEOFF, 6)
    # relative: origin altitude + map z - home's ground (the origin altitude by default)
    assert takeoff.alt_m == pytest.approx(path[0, 2], abs=1e-4)
    assert (speed.command, speed.frame, speed.params) == (178, 2, (1.0, 7.5, -1.0, 0.0))
    wps = items[3:-1]
    assert [it.seq for it in wps] == list(m.waypoint_seqs)
    assert len(wps) == len(m.waypoints) and all(it.command == 16 for it in wps)
    for it, p in zip(wps, m.waypoints):
        assert (it.lat_e7, it.lon_e7) == _expected_e7(p)
        assert it.alt_m == float(np.float32(ORIGIN[2] + p[2] - ORIGIN[2]))   # relative
        assert it.frame == mi.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT and it.params[3] == 0.0
    assert items[-1].command == mi.MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert clearance_verifier()(m.waypoints)[0]
    assert m.home.lat == pytest.approx(home.lat_deg, abs=1e-7)


def test_px4_mission_has_no_home_slot_and_free_yaw():
    path = detour_path()
    m = build_mission(path, ORIGIN, is_safe=clearance_verifier(), autopilot=Autopilot.PX4,
                      alt_frame='absolute', end_action=EndAction.LAND, home_alt_m=590.0)
    first, last = m.items[0], m.items[-1]
    assert first.seq == 0 and first.command == mi.MAV_CMD_NAV_TAKEOFF
    assert first.frame == mi.MAV_FRAME_GLOBAL_INT
    # absolute = origin altitude + map z (home 590 + takeoff (584 + z0 - 590))
    assert first.alt_m == float(np.float32(ORIGIN[2] + path[0, 2]))
    assert math.isnan(first.params[3])
    assert all(it.alt_m == float(np.float32(ORIGIN[2] + p[2]))
               for it, p in zip(m.items[1:-1], m.waypoints))
    assert last.command == mi.MAV_CMD_NAV_LAND and last.alt_m == 0.0
    assert (last.lat_e7, last.lon_e7) == _expected_e7(path[-1])
    assert m.home.alt == 590.0


def test_terrain_frame_and_end_none():
    path = detour_path()
    m = build_mission(path, ORIGIN, is_safe=clearance_verifier(), autopilot='ardupilot',
                      alt_frame=AltFrame.TERRAIN, end_action='none',
                      terrain_alt_m=lambda xy: np.full(len(xy), 600.0))
    assert m.items[-1].command == mi.MAV_CMD_NAV_WAYPOINT
    assert all(it.frame == mi.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT for it in m.items[1:])
    assert m.items[-1].alt_m == float(np.float32(path[-1, 2] - 600.0))


def test_build_mission_refusals():
    path = detour_path()
    safe = clearance_verifier()
    with pytest.raises(ValueError, match="'terrain' is not supported by PX4"):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='px4', alt_frame='terrain',
                      terrain_alt_m=np.zeros(3), end_action='rtl')
    with pytest.raises(ValueError, match='needs terrain_alt_m'):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='ardupilot', alt_frame='terrain',
                      end_action='rtl')
    with pytest.raises(ValueError, match='autopilot must be one of'):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='inav', end_action='rtl')
    with pytest.raises(ValueError, match=r'speed_m_s must be in \(0, 100\]'):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='px4', speed_m_s=0,
                      end_action='rtl')
    with pytest.raises(ValueError, match='takeoff_alt_m must be >= 1.0 m above home'):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='px4', end_action='rtl',
                      home_alt_m=ORIGIN[2] + 800.0)
    with pytest.raises(ValueError, match='max_items must be >= 5'):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='ardupilot', max_items=4,
                      end_action='rtl')
    with pytest.raises(ValueError, match="end_action 'return' needs return_path"):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='px4', end_action='return')
    with pytest.raises(TypeError, match='end_action'):
        build_mission(path, ORIGIN, is_safe=safe, autopilot='px4')     # no default
    with pytest.raises(UnsafePathError):
        build_mission(detour_path(lateral=0.0), ORIGIN, is_safe=safe, autopilot='px4',
                      end_action='rtl')


def test_compare_missions_frames_home_and_mismatches():
    m = build_mission(detour_path(), ORIGIN, is_safe=clearance_verifier(),
                      autopilot='ardupilot', end_action='rtl')
    sent = list(m.items)
    # what ArduPilot reports: its own home at seq 0, plain frames, centimetre altitudes
    back = [sent[0].replace(lat_e7=sent[0].lat_e7 + 500, alt_m=600.0, frame=0)]
    back += [it.replace(frame=mi.FRAME_FROM_INT.get(it.frame, it.frame),
                        alt_m=round(it.alt_m * 100) / 100, current=0) for it in sent[1:]]
    ok = compare_missions(sent, back, home_at_seq0=True)
    assert ok.ok and 'seq 0 is the home position' in ok.notes[0]
    strict = compare_missions(sent, back, home_at_seq0=False)
    assert not strict.ok and any(s.startswith('seq 0: lat_e7') for s in strict.mismatches)
    moved = list(back)
    moved[3] = moved[3].replace(lon_e7=moved[3].lon_e7 + 1)
    bad = compare_missions(sent, moved[:-1], home_at_seq0=True)
    assert not bad.ok
    assert f'count: sent {len(sent)} items, vehicle has {len(sent) - 1}' in bad.mismatches
    assert any(s.startswith('seq 3: lon_e7') for s in bad.mismatches)


@pytest.mark.parametrize('frame', ['relative', 'absolute', 'terrain'])
def test_item_altitudes_round_trip_to_the_verified_map_z(frame):
    """Build -> items -> map z equals the verified polyline's z within a centimetre."""
    path = detour_path(start_alt=650.0)
    home_alt = ORIGIN[2] + 3.5                     # home's ground AMSL, not the origin's

    def ground(xy):                                # DEM under the items, map z
        return 20.0 + 0.013 * np.asarray(xy)[:, 0]

    m = build_mission(path, ORIGIN, is_safe=clearance_verifier(), autopilot='ardupilot',
                      alt_frame=frame, end_action='land', home_alt_m=home_alt,
                      terrain_alt_m=ground)
    wps = [m.items[s] for s in m.waypoint_seqs]
    # what ArduPilot stores: float32 on the wire, then centimetres truncated toward zero
    stored = [math.trunc(float(np.float32(it.alt_m)) * 100.0) / 100.0 for it in wps]
    z = mi.item_map_z(stored, AltFrame(frame), origin_alt=ORIGIN[2], home_alt=home_alt,
                      ground_z=ground(m.waypoints[:, :2]))
    assert np.abs(z - m.waypoints[:, 2]).max() <= 0.01
    expected = {'absolute': ORIGIN[2] + m.waypoints[:, 2],
                'relative': ORIGIN[2] + m.waypoints[:, 2] - home_alt,
                'terrain': m.waypoints[:, 2] - ground(m.waypoints[:, :2])}[frame]
    assert [it.alt_m for it in wps] == [float(np.float32(v)) for v in expected]
    assert m.home.alt == home_alt and m.home_map[2] == pytest.approx(3.5)
