<?xml version="1.0" encoding="UTF-8"?>
<!--
  SROS2 access-control policy for invdyn_node (ros2 security create_permission KEYSTORE ENCLAVE
  config/sros2_policy.xml). Three enclaves:
    /invdyn/inverse_dynamics  the node: subscribes to its inputs, publishes its outputs and
                              /diagnostics, answers its parameter services;
    /invdyn/robot             the robot side (driver, robot_state_publisher, controllers):
                              publishes the node's inputs, subscribes to its outputs;
    /invdyn/operator          the only enclave that may call the node's parameter services.
  Names are for the node in the root namespace with its default topics; add effort_command_topic
  and gravity_topic (or remap) as configured. test/node/test_node_security.py checks that every
  endpoint the node creates is allowed here.
-->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/invdyn/inverse_dynamics">
      <profiles>
        <profile ns="/" node="inverse_dynamics">
          <topics subscribe="ALLOW">
            <topic>joint_states</topic>
            <topic>desired_accelerations</topic>
            <topic>tip_wrench</topic>
            <topic>robot_description</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>feedforward_torques</topic>
            <topic>external_torques</topic>
            <topic>external_wrench</topic>
            <topic>collision</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
            <!-- managed:=true -->
            <topic>~/transition_event</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <!-- managed:=true -->
            <service>~/change_state</service>
            <service>~/get_state</service>
            <service>~/get_available_states</service>
            <service>~/get_available_transitions</service>
            <service>~/get_transition_graph</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/invdyn/robot">
      <profiles>
        <profile ns="/" node="robot">
          <topics publish="ALLOW">
            <topic>joint_states</topic>
            <topic>desired_accelerations</topic>
            <topic>tip_wrench</topic>
            <topic>robot_description</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>feedforward_torques</topic>
            <topic>external_torques</topic>
            <topic>external_wrench</topic>
            <topic>collision</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/invdyn/operator">
      <profiles>
        <profile ns="/" node="operator">
          <topics subscribe="ALLOW">
            <topic>diagnostics</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>rosout</topic>
          </topics>
          <services request="ALLOW">
            <service>/inverse_dynamics/describe_parameters</service>
            <service>/inverse_dynamics/get_parameter_types</service>
            <service>/inverse_dynamics/get_parameters</service>
            <service>/inverse_dynamics/list_parameters</service>
            <service>/inverse_dynamics/set_parameters</service>
            <service>/inverse_dynamics/set_parameters_atomically</service>
            <service>/inverse_dynamics/change_state</service>
            <service>/inverse_dynamics/get_state</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
