# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Launch the agwo_planner planner node with config/planner.yaml (full ROS 2 installs only).

    ros2 launch agwo_planner planner.launch.py
    ros2 launch agwo_planner planner.launch.py namespace:=uav1 map_mode:=occupancy
    ros2 launch agwo_planner planner.launch.py scenario_path:=/path/to/scenario.yaml rviz:=true
    ros2 launch agwo_planner planner.launch.py dem_path:=dem.tif params_file:=my.yaml \
        autostart:=false
    ros2 launch agwo_planner planner.launch.py mission_bridge:=true \
        bridge_params_file:=my_bridge.yaml

The node is a lifecycle node that activates itself (``autostart: true``); set
``autostart:=false`` to leave the transitions to a lifecycle manager.  The parameter
files are keyed ``/**``, so they apply under any ``namespace``.  ``dem_path``,
``scenario_path`` and ``map_mode`` override the file only when given (empty = the
file's value).  With ``mission_bridge:=true`` the MAVLink mission bridge
(config/mission_bridge.yaml) runs beside it in the same namespace, reading its
``plan`` and ``agwo_planner/status``, with the same ``dem_path`` / ``scenario_path`` /
``map_mode``.
``rviz:=true`` opens RViz with config/agwo_planner.rviz (map, plan, markers).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node

#: Launch arguments that override a parameter only when they are not empty.
OPTIONAL_PARAMETERS = ('dem_path', 'scenario_path', 'map_mode')


def _flag(context, name):
    return LaunchConfiguration(name).perform(context).strip().lower() in ('1', 'true', 'yes')


def _nodes(context):
    """Build the nodes with the optional overrides that were given."""
    namespace = LaunchConfiguration('namespace').perform(context)
    given = {name: LaunchConfiguration(name).perform(context) for name in OPTIONAL_PARAMETERS}
    given = {name: value for name, value in given.items() if value}
    sim_time = _flag(context, 'use_sim_time')
    planner = LifecycleNode(
        package='agwo_planner', executable='planner_node', name='agwo_planner',
        namespace=namespace, output='screen',
        parameters=[LaunchConfiguration('params_file').perform(context),
                    {**given, 'autostart': _flag(context, 'autostart'),
                     'use_sim_time': sim_time}])
    bridge = Node(
        package='agwo_planner', executable='mission_bridge', name='mission_bridge',
        namespace=namespace, output='screen',
        condition=IfCondition(LaunchConfiguration('mission_bridge')),
        parameters=[LaunchConfiguration('bridge_params_file').perform(context),
                    {**given,
                     'planner_status_topic':
                         LaunchConfiguration('planner_status_topic').perform(context),
                     'use_sim_time': sim_time}])
    rviz = Node(
        package='rviz2', executable='rviz2', name='rviz2', namespace=namespace,
        arguments=['-d', LaunchConfiguration('rviz_config').perform(context)],
        condition=IfCondition(LaunchConfiguration('rviz')),
        parameters=[{'use_sim_time': sim_time}])
    return [planner, bridge, rviz]


def generate_launch_description():
    """Return the launch description of the planner node (and the optional bridge, RViz)."""
    share = get_package_share_directory('agwo_planner')
    config = os.path.join(share, 'config')
    arguments = [
        DeclareLaunchArgument('params_file',
                              default_value=os.path.join(config, 'planner.yaml'),
                              description='Parameter file of the planner node'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='Namespace of the nodes (e.g. uav1)'),
        DeclareLaunchArgument('dem_path', default_value='',
                              description='Elevation raster instead of the map topic '
                                          "('' = the params file's)"),
        DeclareLaunchArgument('scenario_path', default_value='',
                              description="Scenario YAML ('' = the params file's)"),
        DeclareLaunchArgument('map_mode', default_value='',
                              description="auto | elevation | occupancy ('' = the params "
                                          "file's, auto by default)"),
        DeclareLaunchArgument('autostart', default_value='true',
                              description='Configure and activate without a lifecycle manager'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='Use /clock'),
        DeclareLaunchArgument('mission_bridge', default_value='false',
                              description='Also start the MAVLink mission bridge'),
        DeclareLaunchArgument('bridge_params_file',
                              default_value=os.path.join(config, 'mission_bridge.yaml'),
                              description='Parameter file of the mission bridge'),
        DeclareLaunchArgument('planner_status_topic', default_value='agwo_planner/status',
                              description="The planner's status as the bridge reads it "
                                          '(relative: same namespace)'),
        DeclareLaunchArgument('rviz', default_value='false',
                              description='Also start RViz (needs rviz2)'),
        DeclareLaunchArgument('rviz_config',
                              default_value=os.path.join(config, 'agwo_planner.rviz'),
                              description='RViz configuration'),
    ]
    return LaunchDescription(arguments + [OpaqueFunction(function=_nodes)])
