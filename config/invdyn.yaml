# invdyn_node (node name: inverse_dynamics): the defaults, fit for any robot; robot-specific
# examples are commented out (config/arm7.yaml fills them in for urdf/arm7.urdf). ROS 2
# parameter files are typed: write doubles as 0.0, not 0, or the node refuses to start.
#
# Generated from invdyn_ros/live/settings.py (python -m invdyn_ros.cli.generate_docs): edit
# the declaration there, not this file.
/**/inverse_dynamics:
  ros__parameters:

    # URDF text of the robot. Empty: wait for the robot_description topic (std_msgs/String,
    # transient local). A new value is built off the torque path and swapped in; one that does not
    # load is refused (the set fails with the reason) and the running model stays. Set and emptied
    # again, the parameter's model stays until the topic publishes a new description.
    # robot_description: ''

    # Link whose frame is the fixed base: gravity is expressed in it and only the subtree below it
    # is modelled. Empty: the URDF root link. Read-only.
    base_link: ''
    # base_link: 'link0'

    # Which later robot descriptions (topic or parameter) replace the running model: any;
    # same_joints (the default): only one with the same joint names, types and order (a new tool,
    # payload or inertia), others refused; first: none, the first model stays for the node's life,
    # as ros2_control's controller manager does. A refusal is counted
    # (robot_description/not_allowed), logged as an error and shown in /diagnostics, and a refused
    # set fails with the reason; every model installed is logged with its source and the
    # description's sha256. (any or same_joints or first) Read-only.
    description_updates: 'same_joints'

    # Published torques against each joint's URDF <limit effort> (none or 0: no limit): off; warn
    # (the default): answers over a limit are counted per joint in /diagnostics (WARN) and logged
    # at most once a second; clamp: also saturated at the limit (the effort command too; the
    # observer works on the measured effort, untouched). The counts start over with each model
    # installed. (off or warn or clamp) Read-only.
    effort_limits: 'warn'

    # true: a URDF inertia that is not positive semi-definite beyond rounding is refused. false: it
    # is replaced by the nearest valid inertia (negative principal moments set to zero), with a
    # warning naming the link (doc/urdfs.md). Read-only.
    strict_inertia: true

    # Link the tip wrench acts on and the payload is fixed to. Empty: none (tip_wrench messages are
    # then refused). Read-only.
    tip_link: ''
    # tip_link: 'tool0'

    # Gravitational acceleration [m/s^2] in the base_link frame. (3 finite numbers) Read-only.
    gravity: [0.0, 0.0, -9.81]

    # Order of the joints in the outputs (feedforward_torques, effort commands); every name must be
    # a model joint; a subset of them is allowed. Unset or empty: the model joint order. (no
    # duplicates) Read-only.
    # joints: ['joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6', 'joint7']

    # When set, also publish the torques as std_msgs/Float64MultiArray on this topic in `joints`
    # order, e.g. /effort_controller/commands of a JointGroupEffortController. Read-only.
    effort_command_topic: ''
    # effort_command_topic: '/effort_controller/commands'

    # Desired accelerations older than this [s] (since receipt) count as absent (zero). Range [0,
    # 60].
    acceleration_timeout: 0.1

    # A tip wrench older than this [s] (since receipt) counts as absent (zero). Range [0, 60].
    wrench_timeout: 0.1

    payload:
      # Mass [kg] of a load rigidly attached to tip_link; 0 with zero inertia: no payload. Range
      # [0, 1000].
      mass: 0.0
      # Centre of mass [m] of the payload in the tip_link frame. (3 finite numbers, each within
      # +-10 m)
      com: [0.0, 0.0, 0.0]
      # Payload inertia [kg m^2] ixx ixy ixz iyy iyz izz about its CoM, tip_link axes. A bad set is
      # refused with the reason and the old payload stays; set mass, com and inertia together with
      # set_parameters_atomically. (6 finite numbers within +-1e+06, symmetric positive
      # semi-definite)
      inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

    # State the torques are computed at: 'measured' (the joint state's q, v with the desired
    # accelerations) or 'desired' (q_d, v_d, a_d of the trajectory on desired_accelerations,
    # sampled at the joint state stamp; the measured state where the trajectory has no positions
    # and velocities, and /diagnostics says so). (measured or desired)
    feedforward_state: 'measured'

    # Model joints outside `joints` that a joint_states message lacks take the latest value seen on
    # joint_states within this [s] (velocity zero when none was given); older or never seen: the
    # message is refused (missing_joint). Range [0, 60].
    joint_state_hold: 0.5

    # When set, gravity [m/s^2] is taken from geometry_msgs/Vector3Stamped on this topic (frame_id
    # base_link or a link fixed to it, "" = base_link) instead of the gravity parameter, from its
    # first accepted message on. Empty: off. Read-only.
    gravity_topic: ''
    # gravity_topic: '/imu/gravity'

    # A gravity_topic silent for longer than this [s] is reported stale (diagnostics WARN); the
    # last accepted vector stays in use. 0: never reported stale. Range [0, 60].
    gravity_timeout: 1.0

    observer:
      # true: run the momentum observer on the measured effort of joint_states and publish
      # external_torques (and external_wrench with a tip_link) and collision events. Read-only.
      enabled: false
      # Observer gain K [1/s]: one value for every joint or one per joint in `joints` order (then
      # `joints` must name every model joint, or the start, or the reload, is refused naming the
      # parameter). The estimate is the external torque through K/(s + K): time constant 1/K. (1 or
      # one per joint, finite, > 0) Read-only.
      gain: [50.0]
      # Collision threshold [N m | N] on |external torque|, one value for every joint or one per
      # joint in `joints` order; 0 = no collision detection for that joint. (1 or one per joint,
      # finite, >= 0) Read-only.
      collision_threshold: [0.0]

    # The rclpy executor that runs the node: events (rclpy.experimental.EventsExecutor, about a
    # third of the CPU per message), single_threaded, or auto: events where this rclpy has it.
    # $INVDYN_EXECUTOR, when set, replaces the default (developer-only). (auto or events or
    # single_threaded) Read-only.
    executor: 'auto'

    # Where joint states are answered: native, the compiled callback rcl calls on the DDS thread
    # (the Python path answers until it is built, and whatever it leaves: see doc/how_it_runs.md);
    # python, the rclpy subscription and the Python torque path (for comparison and debugging).
    # $INVDYN_HOT_PATH, when set, replaces the default (developer-only). (native or python)
    # Read-only.
    hot_path: 'native'

    # true: run invdyn_node as a managed (lifecycle) node: no subscriptions until configured and
    # activated through the lifecycle services. Read at start only. Read-only.
    managed: false

    # Path of a model-parameters file (invdyn_model_parameters: 1): joint friction, armature and
    # link inertials, applied to the model. Empty: none. A new value (or the same one set again) is
    # read and applied off the torque path; a file that does not load is refused (the set fails
    # with the reason) and the running model stays. Other parameter changes reuse the file as read.
    model_parameters_file: ''
    # model_parameters_file: '/path/to/robot_params.yaml'

    # Directories (absolute paths) a model_parameters_file must lie in, symbolic links resolved;
    # unset: any. Read at start only, so that whoever may set parameters cannot widen it. Whatever
    # the setting, only a regular file of at most 1 MiB that has a top-level
    # invdyn_model_parameters line is read, on a thread of its own for at most 2 s, and a refusal
    # quotes nothing of it. (absolute paths) Read-only.
    # model_parameters_dirs: ['/opt/robot/params']

    # true: take joint friction from the URDF <dynamics damping friction> and armature from Drake's
    # rotor tags; model_parameters_file overrides them joint by joint. Read-only.
    use_urdf_dynamics: false

    # Velocity the friction is evaluated at: measured (the joint state) or desired (the sampled
    # trajectory, while a multi-point one with positions and velocities is active and not stale;
    # otherwise the measured one). Independent of feedforward_state. (measured or desired)
    friction_velocity: 'measured'

    # What the published torque sums: inertial (M a, armature included), coriolis, gravity,
    # tip_wrench, friction. [gravity]: gravity compensation; [gravity, friction]: a transparent
    # arm. An unknown or repeated name, or none, is refused at start (exit 1) and on set (the old
    # terms stay). (a non-empty subset of inertial, coriolis, gravity, tip_wrench, friction, no
    # duplicates)
    feedforward_terms: ['inertial', 'coriolis', 'gravity', 'tip_wrench', 'friction']
