# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Launch invdyn_node with config/invdyn.yaml and the robot description read from a URDF file.

    ros2 launch invdyn_ros invdyn.launch.py urdf:=/path/to/robot.urdf

config/invdyn.yaml holds the robot-neutral defaults (URDF root as base, no tip_link, model joint
order). With ``urdf:=''`` (the default) the node takes the description from the
robot_description topic (robot_state_publisher). ``params_file:=`` replaces config/invdyn.yaml,
e.g. with config/arm7.yaml for the bundled arm or a file of your own for links and joints.
``managed:=true`` starts it as a lifecycle node (launch_ros's LifecycleNode action, so that
launch's lifecycle events and ``ros2 lifecycle set /inverse_dynamics configure`` drive it); it
starts unconfigured and publishes nothing until configured and activated.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node


def _node(context):
    """Return the node action; the URDF is read here, once the arguments are known."""
    params = [LaunchConfiguration('params_file').perform(context)]
    urdf = LaunchConfiguration('urdf').perform(context)
    if urdf:
        with open(urdf, encoding='utf-8') as f:
            params.append({'robot_description': f.read()})
    managed = LaunchConfiguration('managed').perform(context).lower() in ('true', '1')
    if managed:
        params.append({'managed': True})
        return [LifecycleNode(package='invdyn_ros', executable='invdyn_node',
                              name='inverse_dynamics', namespace='', parameters=params,
                              output='screen', emulate_tty=True)]
    return [Node(package='invdyn_ros', executable='invdyn_node', name='inverse_dynamics',
                 parameters=params, output='screen', emulate_tty=True)]


def generate_launch_description() -> LaunchDescription:
    """Declare the `urdf`, `params_file` and `managed` arguments and start invdyn_node."""
    config = os.path.join(get_package_share_directory('invdyn_ros'), 'config', 'invdyn.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('urdf', default_value='',
                              description='URDF file; empty: use the robot_description topic'),
        DeclareLaunchArgument('params_file', default_value=config,
                              description='parameter file of invdyn_node'),
        DeclareLaunchArgument('managed', default_value='false',
                              description='true: a lifecycle node, started unconfigured'),
        OpaqueFunction(function=_node),
    ])
