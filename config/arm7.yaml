# invdyn_node (node name: inverse_dynamics) for a 7-DoF arm: the bundled urdf/arm7.urdf, a
# Panda-like arm with joints joint1..joint7, base link0 and tool centre point tool0.
#   ros2 launch invdyn_ros invdyn.launch.py \
#       urdf:=$(ros2 pkg prefix invdyn_ros)/share/invdyn_ros/urdf/arm7.urdf \
#       params_file:=$(ros2 pkg prefix invdyn_ros)/share/invdyn_ros/config/arm7.yaml
# ROS 2 parameter files are typed: write doubles as 0.0, not 0, or the node refuses to start.
/**/inverse_dynamics:
  ros__parameters:
    # URDF text. Left out (empty), the node waits for the robot_description topic, latched by
    # robot_state_publisher. launch/invdyn.launch.py sets it from its `urdf` argument.
    # robot_description: ""

    # Base frame: gravity is expressed in it and only the links below it are modelled.
    # "" = the URDF root.
    base_link: link0
    # The link that exerts tip_wrench on the environment and carries the payload. "" = none.
    tip_link: tool0
    # Gravitational acceleration [m/s^2] in base_link (here: arm mounted upright).
    gravity: [0.0, 0.0, -9.81]

    # Order of the torques in feedforward_torques and in the effort commands. Every name must
    # be a model joint; leave it out for the model order.
    joints: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]
    # Also publish std_msgs/Float64MultiArray in `joints` order here, for a ros2_control
    # effort_controllers/JointGroupEffortController named effort_controller. "" = off.
    effort_command_topic: ""
    # effort_command_topic: /effort_controller/commands

    # Inputs older than this [s] count as absent: zero desired acceleration, zero tip wrench.
    acceleration_timeout: 0.1
    wrench_timeout: 0.1

    # A load rigidly attached to tip_link (settable at runtime with `ros2 param set`).
    # mass [kg]; com [m] in the tip_link frame; inertia [kg m^2] ixx ixy ixz iyy iyz izz about
    # the CoM, tip_link axes. Zero mass and inertia: no payload.
    payload:
      mass: 0.0
      com: [0.0, 0.0, 0.0]
      inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

    # Friction and armature (see config/invdyn.yaml): none by default for the bundled arm.
    model_parameters_file: ""
    use_urdf_dynamics: false
    friction_velocity: measured
    feedforward_terms: [inertial, coriolis, gravity, tip_wrench, friction]
