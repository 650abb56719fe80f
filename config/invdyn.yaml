# invdyn_node (node name: inverse_dynamics): the defaults, fit for any robot. The robot-specific
# lines are commented out; config/arm7.yaml fills them in for the bundled urdf/arm7.urdf.
# ROS 2 parameter files are typed: write doubles as 0.0, not 0, or the node refuses to start.
/**/inverse_dynamics:
  ros__parameters:
    # URDF text. Left out (empty), the node waits for the robot_description topic, latched by
    # robot_state_publisher. launch/invdyn.launch.py sets it from its `urdf` argument.
    # robot_description: ""

    # Base frame: gravity is expressed in it and only the links below it are modelled.
    # "" = the URDF root.
    base_link: ""
    # base_link: link0
    # The link that exerts tip_wrench on the environment and carries the payload. "" = none
    # (tip_wrench is then refused, and a payload cannot be set).
    tip_link: ""
    # tip_link: tool0
    # Gravitational acceleration [m/s^2] in base_link (here: mounted upright).
    gravity: [0.0, 0.0, -9.81]
    # true: a URDF inertia that is not positive semi-definite beyond rounding is refused (the
    # node does not start). false: it is replaced by the nearest valid inertia, with a warning
    # naming the link (logged once, and listed in /diagnostics).
    strict_inertia: true
    # Which later descriptions may replace the model: any | same_joints (same joint names,
    # types and order: a new tool, payload or inertia) | first (the first model stays).
    description_updates: same_joints
    # Torques over a joint's URDF <limit effort>: off | warn (counted in /diagnostics, logged)
    # | clamp (also saturated at the limit).
    effort_limits: warn

    # Order of the torques in feedforward_torques and in the effort commands. Every name must
    # be a model joint; left out, the model order.
    # joints: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]
    # Also publish std_msgs/Float64MultiArray in `joints` order here, for a ros2_control
    # effort_controllers/JointGroupEffortController named effort_controller. "" = off.
    effort_command_topic: ""
    # effort_command_topic: /effort_controller/commands

    # Inputs older than this [s] count as absent: zero desired acceleration, zero tip wrench.
    acceleration_timeout: 0.1
    wrench_timeout: 0.1

    # measured: torques at the joint state's (q, v) with the desired accelerations. desired:
    # at (q_d, v_d, a_d) of the trajectory on desired_accelerations, sampled at each joint
    # state's stamp (the measured state when the trajectory has no positions and velocities).
    feedforward_state: measured
    # Model joints outside `joints` (a gripper on its own publisher) keep their latest
    # joint_states value this long [s] for messages that lack them; older: missing_joint.
    joint_state_hold: 0.5
    # geometry_msgs/Vector3Stamped gravity [m/s^2] (frame base_link or a link fixed to it)
    # replacing the gravity parameter from its first message on. "" = off.
    gravity_topic: ""
    # gravity_topic: /imu/gravity
    # Silence [s] on gravity_topic after which /diagnostics warns "gravity stale since ...";
    # the last vector stays in use. 0.0 = never reported stale.
    gravity_timeout: 1.0

    # A load rigidly attached to tip_link (settable at runtime with `ros2 param set`).
    # mass [kg]; com [m] in the tip_link frame; inertia [kg m^2] ixx ixy ixz iyy iyz izz about
    # the CoM, tip_link axes. Zero mass and inertia: no payload.
    payload:
      mass: 0.0
      com: [0.0, 0.0, 0.0]
      inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

    # Joint friction, armature and link inertials from a model-parameters file
    # (invdyn_model_parameters: 1, e.g. written by invdyn_identify). "" = none. Settable at
    # runtime: the new file is applied off the torque path, a bad one refused (the old stays).
    model_parameters_file: ""
    # model_parameters_file: /path/to/robot_params.yaml
    # Directories (absolute) the file must lie in, links resolved; unset = any. Read-only.
    # Whatever this says, only a regular file of at most 1 MiB is read.
    # model_parameters_dirs: [/opt/robot/params]
    # true: also read friction from the URDF's <dynamics damping friction> and armature from
    # Drake's rotor tags (many URDFs carry simulation values there); the file overrides them.
    use_urdf_dynamics: false
    # Friction evaluated at the measured velocity, or "desired" (the sampled trajectory's).
    friction_velocity: measured
    # What the published torque sums (any non-empty subset). [gravity]: pure gravity
    # compensation; [gravity, friction]: the "transparent arm".
    feedforward_terms: [inertial, coriolis, gravity, tip_wrench, friction]

    # The momentum observer (all off by default): external joint torques estimated from the
    # measured effort of joint_states, published on external_torques (and external_wrench
    # with a tip_link), collision events on `collision`. gain K [1/s] and collision_threshold
    # [N m | N]: one value for all joints, or one per joint in `joints` order (then `joints`
    # must list every model joint); threshold 0 = no collision detection for that joint.
    observer:
      enabled: false
      gain: [50.0]
      collision_threshold: [0.0]

    # true: a managed (lifecycle) node, started unconfigured: configure (loads the model from
    # robot_description) and activate it through its lifecycle services. Read at start only.
    managed: false
