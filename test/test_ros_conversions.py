# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Pure ROS-layer functions: message <-> array conversions and parameters (no rclpy.init)."""

import math
from pathlib import Path

from agwo_planner.env.model import (ConeThreat, Environment, GaussianPeak, Grid, NoFlyZone,
                                    resample_node_mask)
from agwo_planner.planning.planner import PlannerConfig
from agwo_planner.ros import conversions as conv
from agwo_planner.ros import params
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterDescriptor
from visualization_msgs.msg import Marker
import yaml

ROOT = Path(__file__).resolve().parents[1]


def _grid_msg(width=4, height=3, resolution=2.0, values=None):
    msg = OccupancyGrid()
    msg.header.frame_id = 'map'
    msg.info.width, msg.info.height, msg.info.resolution = width, height, resolution
    msg.info.origin.position.x, msg.info.origin.position.y = 10.0, -4.0
    msg.info.origin.orientation.w = 1.0
    data = np.arange(width * height) if values is None else np.asarray(values)
    msg.data = data.astype(np.int8).tobytes()
    return msg


def test_occupancy_grid_geometry_and_values_are_row_major_from_the_origin():
    geometry, values = conv.occupancy_grid_values(_grid_msg())
    assert (geometry.width, geometry.height, geometry.resolution) == (4, 3, 2.0)
    assert values.shape == (3, 4) and values[1, 0] == 4 and values[0, 1] == 1
    # cell centres are the terrain nodes
    assert (geometry.x0, geometry.y0) == (11.0, -3.0)
    assert geometry.node_index(11.9, -3.0) == (0, 0)
    assert geometry.node_index(17.9, 1.9) == (2, 3)
    assert geometry.node_index(18.0, 0.0) is None
    assert geometry.node_index(math.nan, 0.0) is None


@pytest.mark.parametrize('mutate, message', [
    (lambda m: setattr(m.info, 'resolution', 0.0), 'resolution must be a finite number > 0'),
    (lambda m: setattr(m.info, 'resolution', math.nan), 'resolution must be a finite number'),
    (lambda m: setattr(m.info, 'resolution', -1.0), 'resolution must be a finite number'),
    (lambda m: setattr(m, 'data', np.zeros(11, np.int8).tobytes()),
     'map data has 11 cells but width x height is 4 x 3 = 12'),
    (lambda m: setattr(m.info, 'width', 1), 'at least 2 x 2 cells'),
    (lambda m: setattr(m.info.origin.position, 'x', math.inf), 'map origin x must be finite'),
    (lambda m: setattr(m.info.origin.orientation, 'z', 0.3827), 'is rotated'),
    (lambda m: (setattr(m.info.origin.orientation, 'w', 0.0)), 'zero quaternion'),
])
def test_malformed_maps_are_rejected_with_a_reason(mutate, message):
    msg = _grid_msg()
    mutate(msg)
    with pytest.raises(ValueError, match=message):
        conv.occupancy_grid_values(msg)


def _oriented_grid(roll_deg=0.0, pitch_deg=0.0, yaw_deg=0.0):
    msg = _grid_msg()
    r, p, y = (math.radians(v) / 2 for v in (roll_deg, pitch_deg, yaw_deg))
    q = msg.info.origin.orientation       # z-y'-x'' (REP-103) composition
    q.w = math.cos(r) * math.cos(p) * math.cos(y) + math.sin(r) * math.sin(p) * math.sin(y)
    q.x = math.sin(r) * math.cos(p) * math.cos(y) - math.cos(r) * math.sin(p) * math.sin(y)
    q.y = math.cos(r) * math.sin(p) * math.cos(y) + math.sin(r) * math.cos(p) * math.sin(y)
    q.z = math.cos(r) * math.cos(p) * math.sin(y) - math.sin(r) * math.sin(p) * math.cos(y)
    return msg


@pytest.mark.parametrize('yaw_deg, shown', [(45.0, '45'), (0.16, '0.16'), (-0.001, '-0.001'),
                                            (179.0, '179')])
def test_any_yaw_beyond_the_tolerance_is_refused_naming_it_in_degrees(yaw_deg, shown):
    # 0.16 deg was accepted as "no rotation" before: 14 m of misplacement at 5 km
    with pytest.raises(ValueError, match=rf'is rotated \(yaw {shown} deg, tolerance 1e-06 rad'):
        conv.occupancy_grid_geometry(_oriented_grid(yaw_deg=yaw_deg))


@pytest.mark.parametrize('roll_deg, pitch_deg, shown', [
    (2.0, 0.0, 'roll 2 deg, pitch 0 deg'), (0.0, -0.5, 'roll 0 deg, pitch -0.5 deg'),
    (1.0, 3.0, 'roll 1 deg, pitch 3 deg')])
def test_a_tilted_map_is_refused_naming_roll_and_pitch(roll_deg, pitch_deg, shown):
    with pytest.raises(ValueError, match=rf'is tilted \({shown}') as info:
        conv.occupancy_grid_geometry(_oriented_grid(roll_deg, pitch_deg, 10.0))
    assert 'yaw' not in str(info.value)


def test_a_rotation_within_the_tolerance_is_accepted():
    tiny = math.degrees(0.5 * conv.ROTATION_TOLERANCE)
    geometry = conv.occupancy_grid_geometry(_oriented_grid(yaw_deg=tiny))
    assert geometry.width == 4
    angle, roll, pitch, yaw = conv.rotation_angles(_oriented_grid(3.0, -4.0, 30.0)
                                                   .info.origin.orientation)
    np.testing.assert_allclose(np.degrees([roll, pitch, yaw]), [3.0, -4.0, 30.0], atol=1e-9)
    assert 0.0 < angle < math.pi


def test_elevation_mode_scales_values_and_blocks_unknown_cells():
    values = np.array([[0, 10, -1], [100, 5, 7]], dtype=np.int8)
    heights, blocked = conv.values_to_terrain(values, 'elevation', scale_m=2.0, offset_m=100.0)
    assert blocked.tolist() == [[False, False, True], [False, False, False]]
    assert heights[0, 1] == 120.0 and heights[1, 0] == 300.0
    assert heights[0, 2] == 100.0          # blocked cells hold the lowest known height


def test_occupancy_mode_blocks_occupied_and_unknown_cells_on_flat_ground():
    values = np.array([[0, 64, 65], [100, -1, 3]], dtype=np.int8)
    heights, blocked = conv.values_to_terrain(values, 'occupancy', scale_m=1.0, offset_m=42.0,
                                              occupied_threshold=65)
    assert blocked.tolist() == [[False, False, True], [True, True, False]]
    assert np.all(heights == 42.0)
    _, blocked = conv.values_to_terrain(values, 'occupancy', scale_m=1.0,
                                        occupied_threshold=65, allow_unknown=True)
    assert not blocked[1, 1]


def test_terrain_interpretation_rejects_bad_settings_and_unflyable_maps():
    with pytest.raises(ValueError, match='map_mode must be one of'):
        conv.values_to_terrain(np.zeros((2, 2)), 'height', scale_m=1.0)
    with pytest.raises(ValueError, match='elevation_scale_m must be > 0'):
        conv.values_to_terrain(np.zeros((2, 2)), 'elevation', scale_m=0.0)
    with pytest.raises(ValueError, match='no flyable cell'):
        conv.values_to_terrain(np.full((2, 2), -1), 'elevation', scale_m=1.0)


def test_image_roundtrip_flip_padding_and_endianness():
    heights = np.arange(12, dtype=float).reshape(3, 4)
    heights[1, 2] = math.nan
    msg = conv.array_to_image(heights)
    assert (msg.encoding, msg.width, msg.height, msg.step) == ('32FC1', 4, 3, 16)
    back = conv.image_to_array(msg)
    np.testing.assert_array_equal(np.isnan(back), np.isnan(heights))
    np.testing.assert_allclose(np.nan_to_num(back), np.nan_to_num(heights))
    np.testing.assert_allclose(conv.image_to_array(msg, flip_rows=True)[0], heights[2])
    padded = np.zeros((3, 24), np.uint8)
    padded[:, :16] = np.frombuffer(msg.data, np.uint8).reshape(3, 16)
    msg.step, msg.data = 24, padded.tobytes()
    np.testing.assert_allclose(np.nan_to_num(conv.image_to_array(msg)), np.nan_to_num(heights))
    big = conv.array_to_image(heights)
    big.is_bigendian = 1
    big.data = np.ascontiguousarray(heights, '>f4').tobytes()
    np.testing.assert_allclose(np.nan_to_num(conv.image_to_array(big)), np.nan_to_num(heights))


@pytest.mark.parametrize('field, value, message', [
    ('encoding', 'mono8', "encoding must be '32FC1'"),
    ('step', 8, 'step 8 is smaller'),
    ('data', b'\x00' * 10, 'data has 10 bytes'),
    ('data', np.full(12, 3e38, '<f4').tobytes(),
     r'is 3e\+38 m; heights must be within \+-100000 m'),
    ('data', np.full(12, -2e5, '<f4').tobytes(), r'row 0, column 0\) is -200000 m'),
    ('data', np.full(12, np.inf, '<f4').tobytes(), 'infinite values'),
    ('data', np.full(12, np.nan, '<f4').tobytes(), 'no known pixel'),
])
def test_bad_elevation_images_are_rejected(field, value, message):
    msg = conv.array_to_image(np.zeros((3, 4)))
    setattr(msg, field, value)
    with pytest.raises(ValueError, match=message):
        conv.image_to_array(msg)


def test_elevation_occupancy_grid_never_lies_below_the_terrain():
    rng = np.random.default_rng(3)
    grid = Grid(rng.uniform(100.0, 900.0, (6, 7)), 5.0, 7.0, 10.0, 10.0)
    msg, scale, offset = conv.grid_to_occupancy_grid(grid)
    geometry, values = conv.occupancy_grid_values(msg)
    assert (geometry.x0, geometry.y0, geometry.resolution) == (5.0, 7.0, 10.0)
    assert values.min() >= 0 and values.max() <= 100
    heights, blocked = conv.values_to_terrain(values, 'elevation', scale_m=scale,
                                              offset_m=offset)
    assert not blocked.any()
    assert np.all(heights >= grid.heights - 1e-6)
    assert np.all(heights - grid.heights <= scale + 1e-6)
    with pytest.raises(ValueError, match='do not fit 0..100 steps'):
        conv.heights_to_occupancy_grid(grid.heights, resolution=10.0, origin_x=0.0,
                                       origin_y=0.0, scale_m=1.0, offset_m=100.0)


def test_path_message_roundtrip_headings_and_stamps():
    points = np.array([[0.0, 0.0, 10.0], [10.0, 0.0, 12.0], [10.0, 10.0, 14.0]])
    msg = conv.path_to_msg(points, frame_id='map')
    assert msg.header.frame_id == 'map' and len(msg.poses) == 3
    assert all(p.header.frame_id == 'map' for p in msg.poses)
    np.testing.assert_allclose(conv.path_msg_to_array(msg), points)
    q = msg.poses[1].pose.orientation            # second leg heads north: yaw 90 deg
    assert math.isclose(2 * math.atan2(q.z, q.w), math.pi / 2)
    with pytest.raises(ValueError, match='finite'):
        conv.path_to_msg(np.array([[0.0, math.nan, 1.0], [1.0, 1.0, 1.0]]))
    pose = PoseStamped()
    pose.pose.position.x, pose.pose.position.z = 3.0, -2.0
    np.testing.assert_allclose(conv.pose_to_xyz(pose), [3.0, 0.0, -2.0])


def test_decimated_path_keeps_vertices_spacing_and_the_cap():
    t = np.linspace(0.0, 1.0, 2001)
    dense = np.column_stack([1000.0 * t, 200.0 * np.sin(3.0 * t), 50.0 + 10.0 * t])
    keep = conv.decimate_path(dense, 25.0, 10000)
    assert keep[0] == 0 and keep[-1] == len(dense) - 1 and np.all(np.diff(keep) > 0)
    steps = np.linalg.norm(np.diff(dense[keep], axis=0), axis=1)
    length = np.linalg.norm(np.diff(dense, axis=0), axis=1).sum()
    assert len(keep) == pytest.approx(length / 25.0 + 1, abs=2)
    assert steps.max() < 25.0 + 2 * np.linalg.norm(np.diff(dense, axis=0), axis=1).max()
    capped = conv.decimate_path(dense, 0.01, 50)
    assert len(capped) <= 50 and capped[0] == 0 and capped[-1] == 2000
    assert len(conv.decimate_path(dense, 0.01, 100000)) == len(dense)
    assert conv.decimate_path(dense[:2], 5.0, 2).tolist() == [0, 1]
    for bad, message in (((dense, 0.0, 10), 'spacing must be'),
                         ((dense, 5.0, 1), 'max_poses must be >= 2'),
                         ((dense[:1], 5.0, 10), 'finite')):
        with pytest.raises(ValueError, match=message):
            conv.decimate_path(*bad)


def test_markers_contain_path_waypoints_cones_and_no_fly_zones():
    cone = ConeThreat(50.0, 50.0, 300.0, 0.0, 80.0)
    zones = (NoFlyZone(10.0, 10.0, 5.0), NoFlyZone(20.0, 20.0, 5.0, 50.0, 80.0))
    path = np.array([[0.0, 0.0, 10.0], [5.0, 5.0, 10.0], [9.0, 9.0, 10.0]])
    msg = conv.markers_msg(path=path, waypoints=path[[0, 2]], cones=(cone,), no_fly=zones,
                           z_range=(0.0, 500.0), line_width=2.0)
    kinds = [m.type for m in msg.markers]
    assert msg.markers[0].action == Marker.DELETEALL
    assert kinds[1:] == [Marker.LINE_STRIP, Marker.SPHERE_LIST, Marker.TRIANGLE_LIST,
                         Marker.CYLINDER, Marker.CYLINDER]
    assert len(msg.markers[1].points) == 3 and msg.markers[2].scale.x == 6.0
    assert len(msg.markers[3].points) == 3 * conv.CONE_SEGMENTS
    unbounded, bounded = msg.markers[4], msg.markers[5]
    assert (unbounded.scale.z, unbounded.pose.position.z) == (500.0, 250.0)
    assert (bounded.scale.z, bounded.pose.position.z, bounded.scale.x) == (30.0, 65.0, 10.0)
    empty = conv.markers_msg()
    assert [m.action for m in empty.markers] == [Marker.DELETEALL]


def test_walls_reach_the_ceiling_and_keep_threats():
    dem = Grid(np.zeros((4, 5)), 0.0, 0.0, 10.0, 10.0)
    blocked = np.zeros((4, 5), bool)
    blocked[2, 3] = True
    source = conv.TerrainSource(dem, blocked, 5.0, peaks=(GaussianPeak(20, 20, 50, 10, 10),),
                                no_fly=(NoFlyZone(0.0, 0.0, 3.0),))
    env = conv.fuse(source)
    assert env.terrain.heights.min() == 5.0 and len(env.cones) == 1 and len(env.no_fly) == 1
    top = conv.wall_height(env, d_t_max=300.0, z_margin_m=200.0, altitudes=(30.0, 20.0))
    assert math.isclose(top, env.terrain.heights.max() + 500.0)
    assert conv.wall_height(env, d_t_max=1.0, z_margin_m=1.0, altitudes=(9000.0,)) == 9000.0
    assert conv.wall_height(env, d_t_max=1.0, z_margin_m=1.0, ceiling_m=77.0) == 77.0
    walled = conv.add_walls(env, blocked, top)
    # The 50 m peak with sigma 10 m made from_dem refine the 10 m cells: the wall covers
    # every fine node of the cells around the blocked node.
    fine = resample_node_mask(blocked, env.terrain)
    assert env.terrain.shape != blocked.shape and fine.sum() > blocked.sum()
    assert (walled.terrain.heights[fine] == top).all()
    np.testing.assert_array_equal(walled.terrain.heights[~fine], env.terrain.heights[~fine])
    assert walled.cones == env.cones and isinstance(walled, Environment)


# --------------------------------------------------------------------------- parameters


def test_every_planner_config_field_is_a_parameter_with_a_described_range():
    from dataclasses import fields

    assert {f.name for f in fields(PlannerConfig)} <= set(params.SPECS)
    for name, spec in params.SPECS.items():
        d = params.descriptor(spec)
        assert isinstance(d, ParameterDescriptor) and len(d.description) > 10, name
        if isinstance(spec.default, bool) or isinstance(spec.default, str):
            continue
        if spec.array:
            assert d.dynamic_typing, name
        elif isinstance(spec.default, int):
            assert d.integer_range and d.integer_range[0].from_value <= spec.default, name
        else:
            assert d.floating_point_range, name
            r = d.floating_point_range[0]
            assert r.from_value <= spec.default <= r.to_value, name
    read_only = {n for n, s in params.SPECS.items() if s.read_only}
    assert read_only == {'autostart', 'frame_id', 'diagnostics_period_s', 'dem_path',
                         'dem_resolution_m', 'scenario_path'}


def test_defaults_give_the_planner_defaults_with_a_time_budget():
    settings = params.settings_from_parameters({})
    expected = PlannerConfig(time_budget_s=10.0)
    assert settings.planner == expected
    assert settings.frame_id == 'map' and settings.peaks == () and settings.no_fly == ()


def test_sentinels_threats_and_no_fly_zones_become_plain_values():
    settings = params.settings_from_parameters({
        'seed': 7, 'time_budget_s': 0.0, 'max_climb_deg': 30.0, 'ceiling_m': 0.0,
        'threats.x': [1, 2.5], 'threats.y': [3.0, 4.0], 'threats.height': [100, 200],
        'threats.sigma': [10.0, 20.0], 'no_fly.x': [5.0], 'no_fly.y': [6.0],
        'no_fly.radius': [7.0], 'no_fly.z_min': None, 'no_fly.z_max': [300.0]})
    assert settings.planner.seed == 7 and settings.planner.time_budget_s is None
    assert settings.planner.max_climb_deg == 30.0 and settings.planner.ceiling_m is None
    assert settings.peaks == (GaussianPeak(1.0, 3.0, 100.0, 10.0, 10.0),
                              GaussianPeak(2.5, 4.0, 200.0, 20.0, 20.0))
    assert settings.no_fly == (NoFlyZone(5.0, 6.0, 7.0, -math.inf, 300.0),)


@pytest.mark.parametrize('values, message', [
    ({'pop_size': 3}, 'pop_size'),
    ({'algorithm': 'nope'}, 'nope'),
    ({'d_t_min': 50.0, 'd_t_max': 40.0}, 'd_t_max must be > d_t_min'),
    ({'map_mode': 'heights'}, 'map_mode must be one of'),
    ({'start_source': 'gps'}, 'start_source must be one of'),
    ({'default_altitude_agl_m': 5.0}, 'default_altitude_agl_m'),
    ({'threats.x': [1.0], 'threats.y': []}, 'must have the same length; threats.x has 1'),
    ({'threats.x': [1.0], 'threats.y': [1.0], 'threats.height': [1.0],
      'threats.sigma': [0.0]}, r'threats.sigma\[0\] must be > 0'),
    ({'threats.x': 'abc'}, 'threats.x must be a list of numbers'),
    ({'threats.x': [math.nan]}, 'finite numbers'),
    ({'no_fly.x': [0.0], 'no_fly.y': [0.0], 'no_fly.radius': [1.0], 'no_fly.z_min': [5.0],
      'no_fly.z_max': [1.0]}, r'no_fly.z_min\[0\] \(5.0\) must be < no_fly.z_max\[0\]'),
    ({'dem_path': 'a.tif', 'scenario_path': 'b.yaml'}, 'not both'),
    ({'start_source': 'scenario'}, 'needs scenario_path'),
    ({'bogus': 1}, 'unknown parameter'),
])
def test_invalid_parameters_are_rejected_naming_the_parameter(values, message):
    with pytest.raises(ValueError, match=message):
        params.settings_from_parameters(values)


def test_scenario_options_map_to_typed_parameters():
    out = params.planner_options_to_parameters({'d_t_min': 10, 'seed': None, 'pop_size': 30,
                                                'time_budget_s': None, 'ceiling_m': 5000})
    assert out == {'d_t_min': 10.0, 'seed': -1, 'pop_size': 30, 'time_budget_s': 0.0,
                   'ceiling_m': 5000.0}
    assert isinstance(out['d_t_min'], float) and isinstance(out['pop_size'], int)
    with pytest.raises(ValueError, match='unknown planner option'):
        params.planner_options_to_parameters({'frame_id': 'x'})


def _flatten(mapping, prefix=''):
    out = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f'{prefix}{key}.'))
        else:
            out[f'{prefix}{key}'] = value
    return out


def test_planner_yaml_lists_every_parameter_with_its_default():
    data = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    assert list(data) == ['/**']           # any node name and namespace
    values = _flatten(data['/**']['ros__parameters'])
    assert set(values) == set(params.SPECS)
    for name, value in values.items():
        default = params.SPECS[name].default
        assert value == default and type(value) is type(default), name
    params.settings_from_parameters(values)
