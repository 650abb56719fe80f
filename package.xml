<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>invdyn_ros</name>
  <version>0.1.0</version>
  <description>
    Feed-forward joint torques from a URDF and live joint states: recursive Newton-Euler inverse
    dynamics with gravity compensation and a tip-wrench term, an rclpy node, and offline bag checks.
  </description>
  <maintainer email="maintainers@invdyn-ros.invalid">invdyn_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- invdyn_sim's /clock. -->
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-lxml</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- What the node, the player and the recorder run on. The offline tools' optional parts
       (plots: python3-matplotlib; invdyn_excite's optimiser: python3-scipy; a progress bar:
       python3-tqdm; pip: invdyn_ros[tools]) are not run dependencies: a tool that needs one
       says which (invdyn_ros/bag/extras.py). -->
  <!-- Not in rosdep's base keys: install with pip on a Jazzy machine (see doc/install.md). -->
  <exec_depend>python3-yourdfpy-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <!-- invdyn_sim only, an optional extra (pip install mujoco, or invdyn_ros[sim]): no
       exec_depend, so that the node does not pull in a simulator. -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>
  <!-- The independent oracle of the dynamics tests (pip: pin). -->
  <test_depend>pinocchio</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
