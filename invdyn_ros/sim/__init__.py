# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_sim: a robot of a URDF simulated in MuJoCo, driven by joint torques over ROS.

:class:`~invdyn_ros.sim.robot.SimRobot` is the simulation without rclpy (also an independent
forward and inverse dynamics oracle); :mod:`invdyn_ros.sim.node` puts it on the ROS graph with
the effort interface of a ros2_control robot, a PD tracking controller and two clocks.
"""
from invdyn_ros.sim.robot import mujoco_urdf, SimRobot

__all__ = ['mujoco_urdf', 'SimRobot']
