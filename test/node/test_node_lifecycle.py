# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node as a managed node (managed:=true), driven through the lifecycle_msgs services.

A peer calls ``<node>/change_state`` and ``<node>/get_state`` over DDS as a launch system's
lifecycle manager would; outputs are checked on the wire (torques, external torques,
/diagnostics), subscriptions in the node's entity list and in the graph.
"""
import os
import signal
import subprocess
import time

from invdyn_ros import RobotModel
from invdyn_ros.live.procs import ros_env, VENV_BIN
from invdyn_ros.node.managed import ManagedInverseDynamicsNode
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from node_harness import ARM, BUILD_TIMEOUT, Harness, NAMES, Q, TIMEOUT
import numpy as np
from pin_oracle import urdf_text
import pytest
from rcl_interfaces.msg import Log
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
import yaml

INPUTS = ('joint_states', 'desired_accelerations', 'tip_wrench')
QUIET = 0.5
"""Seconds a peer waits to see that nothing comes."""


class Managed(Harness):
    """A harness around a managed node, with lifecycle service clients and external torques."""

    def __init__(self, context, node_overrides) -> None:
        super().__init__(context, [Parameter('managed', value=True)] + node_overrides,
                         node_class=ManagedInverseDynamicsNode)
        self.change = self.peer.create_client(ChangeState, 'inverse_dynamics/change_state')
        self.get = self.peer.create_client(GetState, 'inverse_dynamics/get_state')
        self.external = {}
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.peer.create_subscription(JointState, 'external_torques', self._on_external, qos)
        for client in (self.change, self.get):
            assert client.wait_for_service(timeout_sec=TIMEOUT), 'no lifecycle service'

    def _on_external(self, msg: JointState) -> None:
        with self.cond:
            self.external[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = msg
            self.cond.notify_all()

    def transition(self, transition_id: int) -> bool:
        """Ask for a transition through the ChangeState service; return its success."""
        future = self.change.call_async(ChangeState.Request(
            transition=Transition(id=transition_id)))
        self.wait(future.done, f'the answer to transition {transition_id}', BUILD_TIMEOUT)
        return future.result().success

    def state(self) -> str:
        """Return the node's state label through the GetState service."""
        future = self.get.call_async(GetState.Request())
        self.wait(future.done, 'the answer of get_state')
        return future.result().current_state.label

    def input_subscriptions(self):
        """Return the node's subscriptions to its three inputs (rclpy's, or the native path's)."""
        found = [s.topic_name.rsplit('/', 1)[-1] for s in self.node.subscriptions]
        if self.node.native is not None:
            found += self.node.native.topics
        return [name for name in found if name in INPUTS]

    def send_effort(self, stamp, tau) -> None:
        """Publish a state at ``Q`` with measured effort ``tau`` and the given stamp."""
        msg = JointState(name=NAMES, position=Q, velocity=[0.0] * 7, effort=list(tau))
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
        self.pub_js.publish(msg)

    def wait_active_io(self) -> None:
        """Wait until the peer's publishers and the node's torque publisher are matched."""
        self.wait(lambda: all(p.get_subscription_count() > 0
                              for p in (self.pub_js, self.pub_acc, self.pub_wrench)),
                  'the node subscribing to its inputs')
        self.wait(lambda: self.node._pub.get_subscription_count() > 0,
                  'the peer subscribing to feedforward_torques')

    def nothing_answered(self) -> None:
        """Publish a state and check that no answer comes within QUIET seconds."""
        stamp = self.send_state(NAMES, Q)
        time.sleep(QUIET)
        assert stamp not in self.answers, 'a state was answered while not active'


def start(ros_context, **values) -> Managed:
    """Return a managed harness with ``values`` as parameters (robot_description, ...)."""
    return Managed(ros_context, [Parameter(k.replace('__', '.'), value=v)
                                 for k, v in values.items()])


def test_every_transition_and_outputs_only_when_active(ros_context, model):
    h = start(ros_context, robot_description=ARM, tip_link='tool0', observer__enabled=True)
    try:
        assert h.state() == 'unconfigured'
        assert h.input_subscriptions() == [] and h.node.config is None
        assert h.pub_js.get_subscription_count() == 0
        h.nothing_answered()

        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.state() == 'inactive'
        assert h.node.config is not None and h.input_subscriptions() == []
        h.nothing_answered()

        assert h.transition(Transition.TRANSITION_ACTIVATE)
        assert h.state() == 'active'
        assert len(h.input_subscriptions()) == 3
        h.wait_active_io()
        tau = h.torques(NAMES, Q)
        np.testing.assert_allclose(tau, model.gravity_torques(Q), rtol=0, atol=1e-12)
        # The observer's output flows too: at rest with τ_m = g(q), r = 0.
        g = model.gravity_torques(Q)
        h.wait(lambda: h.node._observer_pubs['external_torques'].get_subscription_count() > 0,
               'the peer subscribing to external_torques')
        h.wait(lambda: h.node.observer.listening['external_torques'],
               'the node seeing the external_torques subscriber')
        for k in range(3):
            h.send_effort((500, k * 1_000_000), g)
        h.wait(lambda: (500, 2_000_000) in h.external, 'external torques while active')
        assert np.abs(h.external[(500, 2_000_000)].effort).max() < 1e-9
        n_diag = len(h.diagnostics)
        h.wait(lambda: len(h.diagnostics) > n_diag, 'diagnostics while active', timeout=3.0)

        assert h.transition(Transition.TRANSITION_DEACTIVATE)
        assert h.state() == 'inactive'
        assert h.input_subscriptions() == []
        h.nothing_answered()
        h.send_effort((600, 0), g)
        h.send_effort((600, 1_000_000), g)
        time.sleep(0.3)
        n_diag = len(h.diagnostics)
        time.sleep(1.5)   # more than a diagnostics period
        assert len(h.diagnostics) == n_diag, 'diagnostics published while inactive'
        assert not any(s[0] == 600 for s in h.external)

        assert h.transition(Transition.TRANSITION_ACTIVATE)   # and again
        h.wait_active_io()
        np.testing.assert_allclose(h.torques(NAMES, Q), g, rtol=0, atol=1e-12)
        assert h.transition(Transition.TRANSITION_DEACTIVATE)

        assert h.transition(Transition.TRANSITION_CLEANUP)
        assert h.state() == 'unconfigured'
        assert h.node.config is None and h.node._diag_pub not in h.node.publishers

        assert h.transition(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert h.state() == 'finalized'
        assert h.input_subscriptions() == []
    finally:
        h.close()


@pytest.mark.parametrize('from_state', ['inactive', 'active'])
def test_shutdown_from_a_configured_state(ros_context, from_state):
    h = start(ros_context, robot_description=ARM)
    try:
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        shutdown = Transition.TRANSITION_INACTIVE_SHUTDOWN
        if from_state == 'active':
            assert h.transition(Transition.TRANSITION_ACTIVATE)
            h.wait_active_io()
            h.torques(NAMES, Q)
            shutdown = Transition.TRANSITION_ACTIVE_SHUTDOWN
        assert h.transition(shutdown)
        assert h.state() == 'finalized'
        assert h.input_subscriptions() == [] and h.node.config is None
    finally:
        h.close()


@pytest.mark.parametrize('description', [
    '<robot name="broken"><link name="a"/><joint name="j" type="revolute">',
    '', urdf_text('arm7').replace('<mass value=', '<mass value="-1.0" x=', 1)])
def test_a_failed_configure_leaves_the_node_unconfigured(ros_context, description, model):
    h = start(ros_context, robot_description=description)
    logged = []
    h.peer.create_subscription(Log, '/rosout', logged.append, 100)
    try:
        time.sleep(QUIET)   # the /rosout subscription matched
        assert not h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.state() == 'unconfigured'
        h.wait(lambda: any('configure failed' in m.msg and m.level == Log.ERROR
                           for m in list(logged)), 'the reason logged as an error')
        reason = next(m.msg for m in list(logged) if 'configure failed' in m.msg)
        expected = 'robot_description parameter is empty' if not description else 'does not load'
        assert expected in reason, reason
        assert h.node.config is None and h.input_subscriptions() == []
        assert not h.transition(Transition.TRANSITION_ACTIVATE)   # not from unconfigured
        assert h.state() == 'unconfigured'
        # A good description set while unconfigured is taken at the next configure.
        assert all(r.successful for r in h.set_params(robot_description=ARM))
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.transition(Transition.TRANSITION_ACTIVATE)
        h.wait_active_io()
        np.testing.assert_allclose(h.torques(NAMES, Q), model.gravity_torques(Q), rtol=0,
                                   atol=1e-12)
    finally:
        h.close()


def test_cleanup_does_not_lift_description_updates(ros_context):
    """same_joints (the default) holds across cleanup: configure refuses another robot."""
    h = start(ros_context, robot_description=ARM)
    try:
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.transition(Transition.TRANSITION_CLEANUP)
        assert all(r.successful for r in h.set_params(robot_description=urdf_text('ur6')))
        assert not h.transition(Transition.TRANSITION_CONFIGURE)   # kept until configure
        assert h.state() == 'unconfigured' and h.node.config is None
        assert "'same_joints'" in h.node._update_refused, h.node._update_refused
        assert all(r.successful for r in h.set_params(robot_description=ARM))
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.node.config.settings.robot_description == ARM
    finally:
        h.close()


def test_reconfigure_with_another_robot(ros_context):
    h = start(ros_context, robot_description=ARM, description_updates='any')
    try:
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.transition(Transition.TRANSITION_ACTIVATE)
        h.wait_active_io()
        arm = RobotModel.from_urdf_string(ARM)
        np.testing.assert_allclose(h.torques(NAMES, Q), arm.gravity_torques(Q), atol=1e-12)
        assert h.transition(Transition.TRANSITION_DEACTIVATE)
        assert h.transition(Transition.TRANSITION_CLEANUP)
        ur = urdf_text('ur6')
        assert all(r.successful for r in h.set_params(robot_description=ur))
        assert h.node.config is None   # unconfigured: taken at configure, not built now
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.transition(Transition.TRANSITION_ACTIVATE)
        h.wait_active_io()
        ur6 = RobotModel.from_urdf_string(ur)
        q = np.linspace(-0.5, 0.5, ur6.nq)
        tau = h.torques(ur6.joint_names, q)
        np.testing.assert_allclose(tau, ur6.gravity_torques(q), rtol=0, atol=1e-12)
        assert list(h.answers[max(h.answers)].name) == list(ur6.joint_names)
    finally:
        h.close()


@pytest.mark.parametrize('where', ['command line', 'params file'])
def test_console_script_with_managed_true(ros_context, tmp_path, where):
    ns = f'/lifecycle{os.getpid()}_{where[0]}'
    params = {'robot_description': ARM}
    args = [str(VENV_BIN / 'invdyn_node'), '--ros-args', '-r', f'__ns:={ns}']
    if where == 'command line':
        args += ['-p', 'managed:=true']
    else:
        params['managed'] = True
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({'/**/inverse_dynamics': {'ros__parameters': params}}))
    proc = subprocess.Popen(args + ['--params-file', str(path)], env=ros_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    peer = rclpy.create_node('lifecycle_peer', context=ros_context, namespace=ns)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(peer)
    got = []
    peer.create_subscription(JointState, 'feedforward_torques', got.append, 10)
    pub = peer.create_publisher(JointState, 'joint_states', 10)
    change = peer.create_client(ChangeState, 'inverse_dynamics/change_state')
    get = peer.create_client(GetState, 'inverse_dynamics/get_state')

    def call(client, request, again: float = BUILD_TIMEOUT):
        # A request answered before the server's reply writer matched this client's reader is
        # answered into the void (a DDS race right after discovery): idempotent requests are
        # asked again every `again` seconds.
        deadline = time.monotonic() + BUILD_TIMEOUT
        while True:
            future = client.call_async(request)
            executor.spin_until_future_complete(
                future, timeout_sec=min(again, max(0.0, deadline - time.monotonic())))
            if future.done() or time.monotonic() >= deadline:
                break
            client.remove_pending_request(future)
        assert future.done(), f'no answer from {client.srv_name}'
        return future.result()

    try:
        assert get.wait_for_service(timeout_sec=20.0), proc.poll()
        assert change.wait_for_service(timeout_sec=20.0), proc.poll()
        assert call(get, GetState.Request(), again=2.0).current_state.label == 'unconfigured'
        for tid in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE):
            assert call(change, ChangeState.Request(transition=Transition(id=tid))).success
        deadline = time.monotonic() + 20.0
        while not got and time.monotonic() < deadline:
            pub.publish(JointState(name=NAMES, position=Q))
            executor.spin_once(timeout_sec=0.05)
        assert got, 'no torques from the activated node'
    finally:
        executor.shutdown()
        peer.destroy_node()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=15.0)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err + out, err
    assert 'managed node: unconfigured' in err + out
