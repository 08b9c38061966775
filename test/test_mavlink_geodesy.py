# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Geodesy of the mission bridge: ENU <-> WGS84 round trips and 1e7 rounding."""

from agwo_planner.mavlink.geodesy import (deg_to_e7, e7_to_deg, enu_to_geodetic,
                                          geodetic_to_enu, GeoPoint, global_to_map,
                                          map_to_global)
import numpy as np
import pymap3d
import pytest

ORIGINS = [GeoPoint(-35.363262, 149.165237, 584.0),     # ArduPilot SITL's home
           GeoPoint(69.69, 18.95, 10.0),                # far north
           GeoPoint(0.5, 179.9, 0.0)]                   # next to the antimeridian


def _offsets(rng, n=500, reach=50_000.0):
    enu = np.column_stack([rng.uniform(-reach, reach, n), rng.uniform(-reach, reach, n),
                           rng.uniform(-100.0, 3000.0, n)])
    corners = np.array([[reach, reach, 0.0], [-reach, reach, 120.0], [reach, -reach, 3000.0],
                        [-reach, -reach, -50.0], [0.0, 0.0, 0.0]])
    return np.vstack([enu, corners])


@pytest.mark.parametrize('origin', ORIGINS, ids=['sitl', 'north', 'antimeridian'])
def test_enu_round_trip_within_a_millimetre_up_to_50_km(origin):
    enu = _offsets(np.random.default_rng(7))
    back = geodetic_to_enu(enu_to_geodetic(enu, origin), origin)
    assert np.max(np.abs(back - enu)) < 1e-3


@pytest.mark.parametrize('origin', ORIGINS, ids=['sitl', 'north', 'antimeridian'])
def test_map_frame_round_trip_through_wire_integers_within_a_centimetre(origin):
    pts = _offsets(np.random.default_rng(11))
    lla = map_to_global(pts, origin)
    assert np.array_equal(lla[:, 2], pts[:, 2])                 # altitude passes unchanged
    lat = e7_to_deg(deg_to_e7(lla[:, 0]))
    lon = e7_to_deg(deg_to_e7(lla[:, 1]))
    back = global_to_map(np.column_stack([lat, lon, lla[:, 2]]), origin)
    horizontal = np.hypot(*(back[:, :2] - pts[:, :2]).T)
    # half a wire unit in lat and in lon: at most 0.56 cm each, 0.79 cm together
    assert horizontal.max() < 0.01
    # without the integer step the inverse is exact
    exact = global_to_map(lla, origin)
    assert np.max(np.abs(exact[:, :2] - pts[:, :2])) < 1e-6


def test_map_frame_axes_and_vertical_columns():
    o = ORIGINS[0]
    lla = map_to_global([[0.0, 1000.0, 700.0], [1000.0, 0.0, 700.0], [1000.0, 0.0, 5000.0]], o)
    # 1 km north is ~1/111 degree of latitude, 1 km east changes only the longitude
    assert lla[0, 0] - o.lat == pytest.approx(1000.0 / 110_900.0, rel=2e-3)
    assert lla[0, 1] == pytest.approx(o.lon, abs=1e-9)
    assert lla[1, 0] == pytest.approx(o.lat, abs=1e-4)
    assert lla[1, 1] > o.lon
    # a vertical segment in the map stays vertical: same lat/lon at any altitude
    assert np.array_equal(lla[1, :2], lla[2, :2])
    # and agrees with pymap3d's tangent-plane point at u = 0
    lat, lon, _ = pymap3d.enu2geodetic(1000.0, 0.0, 0.0, o.lat, o.lon, o.alt)
    assert lla[1, 0] == pytest.approx(lat, abs=1e-12)
    assert lla[1, 1] == pytest.approx(lon, abs=1e-12)


def test_rounding_not_truncation():
    # 12.34567896 * 1e7 = 123456789.6: rounding gives ...790, int() would give ...789
    assert int(12.34567896 * 1e7) == 123456789
    assert deg_to_e7(12.34567896) == 123456790
    assert deg_to_e7(-12.34567896) == -123456790
    assert deg_to_e7(12.34567894) == 123456789            # .4 rounds down
    assert deg_to_e7(-12.34567894) == -123456789
    # the devguide's example, and the value ros_mavlink.md found truncated by int()
    assert deg_to_e7(69.69) == 696900000
    assert deg_to_e7(-35.3627619) == -353627619
    arr = deg_to_e7(np.array([12.34567896, -12.34567896, 0.0]))
    assert arr.dtype == np.int64 and arr.tolist() == [123456790, -123456790, 0]
    assert isinstance(deg_to_e7(1.0), int)


def test_e7_bad_values_raise():
    with pytest.raises(ValueError, match='finite'):
        deg_to_e7(float('nan'))
    with pytest.raises(ValueError, match='int32'):
        deg_to_e7(215.0)
    assert e7_to_deg(-353632620) == pytest.approx(-35.363262, abs=1e-12)


def test_geopoint_validation_and_parsing():
    assert GeoPoint.parse('-35.36, 149.16, 584').as_tuple() == (-35.36, 149.16, 584.0)
    assert GeoPoint.parse('1,2').alt == 0.0
    for text in ('1,2,3,4', 'a,b,c', ''):
        with pytest.raises(ValueError, match='lat,lon,alt'):
            GeoPoint.parse(text)
    with pytest.raises(ValueError, match='lat must be within'):
        GeoPoint(91.0, 0.0)
    with pytest.raises(ValueError, match='lon must be within'):
        GeoPoint(0.0, -181.0)
    with pytest.raises(ValueError, match='alt must be finite'):
        GeoPoint(0.0, 0.0, float('inf'))
    with pytest.raises(ValueError, match='missing alt'):
        GeoPoint.from_mapping({'lat': 1.0, 'lon': 2.0})


def test_geodetic_to_map_xy_inverts_an_exact_map_conversion():
    from agwo_planner.mavlink.geodesy import geodetic_to_map_xy, map_to_global

    origin = (-10.509, 105.610, 0.0)
    shifted = (-10.5, 105.62, 0.0)           # a map frame that is not the origin's ENU plane

    def to_geodetic(x, y):
        lla = map_to_global(np.column_stack([np.asarray(x) * 1.0004 + 300.0,
                                             np.asarray(y) * 0.9996 - 120.0,
                                             np.zeros(np.size(x))]), shifted)
        return lla[:, 0], lla[:, 1]

    for x, y in [(0.0, 0.0), (5200.0, 4300.0), (-800.0, 2500.0)]:
        lat, lon = to_geodetic(np.array([x]), np.array([y]))
        got = geodetic_to_map_xy(float(lat[0]), float(lon[0]), origin, to_geodetic)
        assert np.hypot(got[0] - x, got[1] - y) < 1e-3
    # without a conversion it is the ENU plane's inverse
    lla = map_to_global([[1234.5, -678.9, 0.0]], origin)[0]
    assert np.allclose(geodetic_to_map_xy(lla[0], lla[1], origin), (1234.5, -678.9),
                       atol=1e-6)
