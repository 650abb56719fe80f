# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node as a managed (lifecycle) node: ``invdyn_node --ros-args -p managed:=true``.

The same node as :class:`invdyn_ros.node.node.InverseDynamicsNode`, its set-up spread over the
ROS 2 lifecycle states (https://design.ros2.org/articles/node_lifecycle.html), driven through
the standard lifecycle_msgs services (``<node>/change_state``, ``<node>/get_state``, ...):

- **unconfigured** (at start, and after cleanup): parameters declared and checked, compiled
  kernels loaded; no model, no subscription, no publisher but the lifecycle's and parameters'.
- **configuring**: the model is built from the ``robot_description`` parameter (in the child
  process, as always). If it does not load, or the parameter is empty, the transition fails with
  the reason logged as an error and the node stays unconfigured. The publishers are created.
- **inactive**: the model is loaded; no input is subscribed, nothing is published (not even
  /diagnostics). Parameters may change (a new robot_description is built and swapped in).
- **activating**: the input subscriptions are created, the observer starts afresh;
  **active**: torques (and the observer's outputs) flow, diagnostics at 1 Hz.
- **deactivating**: outputs stop at once (a callback already running publishes nothing), the
  subscriptions are destroyed.
- **cleaningup**: the publishers are destroyed and the model is dropped (back to unconfigured;
  a new robot_description may be set, then configure again).
- **shuttingdown** (from any primary state): deactivate and clean up as needed; **finalized**.
  The process stays until SIGINT/SIGTERM, as a C++ lifecycle node's does (its launcher ends it).
- **errorprocessing**: everything is dropped, back to unconfigured.

A managed node never follows the ``robot_description`` topic: what it runs is decided by the
parameter at configure, so that a launch system's transitions are the only thing that changes it.
"""
import sys
from typing import Any, List, Optional

from invdyn_ros.errors import SettingsError
from invdyn_ros.live import feedforward
from invdyn_ros.live import settings as settings_mod
from invdyn_ros.node import lean
from invdyn_ros.node import node as node_mod
from invdyn_ros.node.node import InverseDynamicsNode, NODE_NAME, StartupError
from invdyn_ros.node.params import DESCRIPTORS
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.lifecycle.node import LifecycleNodeMixin
from rclpy.node import Node
from rclpy.parameter import Parameter

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE


class ManagedInverseDynamicsNode(InverseDynamicsNode, LifecycleNode):
    """The ``inverse_dynamics`` node as a lifecycle node; starts unconfigured."""

    def _setup(self) -> None:
        self._configured = self._active = False
        self._subs: List[Any] = []
        self._prepare()
        feedforward.warm_up()   # at start, so that configure only builds the model
        self._check_context()
        self._follows_topic = False
        self._start()
        self.get_logger().info('managed node: unconfigured; configure and activate it through '
                               'its lifecycle services')

    # ------------------------------------------------------------------ transitions
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Build the model from robot_description and create the publishers, or fail."""
        settings = self._settings
        if not settings.robot_description:
            self.get_logger().error('configure failed: the robot_description parameter is '
                                    'empty (a managed node loads its model at configure)')
            return FAILURE
        try:
            self._load_model(settings, warm=False)
        except StartupError as err:
            self.get_logger().error(f'configure failed: {err}')
            return FAILURE
        self._create_publishers()
        self._configured = True
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Subscribe to the inputs: torques flow."""
        if self.observer is not None:
            self.observer.reset()
        self._active = True
        self._subs = self._create_subscriptions()
        if self._freeze_gc:
            lean.trim_compiler()  # the compiled callback is loaded: node/lean.py
        return SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop publishing, then drop the input subscriptions."""
        self._active = False
        self._close_native()
        for sub in self._subs:
            self.destroy_subscription(sub)
        self._subs = []
        return SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Destroy the publishers and drop the model: back to unconfigured."""
        self._drop()
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Leave whatever state the node is in for finalized."""
        self._drop()
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Drop everything; the node goes back to unconfigured."""
        self._drop()
        return SUCCESS

    def _drop(self) -> None:
        if self._active:
            self.on_deactivate(None)
        if self._configured:
            for pub in [self._pub, self._cmd_pub, self._diag_pub,
                        *self._observer_pubs.values()]:
                if pub is not None:
                    self.destroy_publisher(pub)
            self._observer_pubs = {}
        self._configured = False
        self.path.config = None
        self.path.answered = None
        if self.observer is not None:
            self.observer.reset()

    def _LifecycleNodeMixin__on_change_state(self, request, response):
        # rclpy 7.1.6 raises RCLError out of the change_state service for a transition that is
        # not valid from the current state (activate while unconfigured), which ends the
        # executor thread that runs the services; rclcpp answers success = false. So do we.
        try:
            return LifecycleNodeMixin._LifecycleNodeMixin__on_change_state(self, request, response)
        except _rclpy.RCLError:
            state = self._state_machine.current_state[1]
            self.get_logger().warning(
                f'transition {request.transition.id} {request.transition.label!r} refused: '
                f'not valid from the {state} state')
            response.success = False
            return response

    # ------------------------------------------------------------------ outputs, parameters
    def _publish(self, torques: bytes, command: Optional[bytes]) -> None:
        if self._active:
            super()._publish(torques, command)

    def _publish_observer(self, topic: str, message: bytes) -> None:
        if self._active:
            super()._publish_observer(topic, message)

    def _publish_diagnostics(self) -> None:
        if self._active:
            super()._publish_diagnostics()

    def _check_parameters(self, changed: List[Parameter]) -> SetParametersResult:
        if self._configured:
            return super()._check_parameters(changed)
        # Unconfigured: no model to rebuild; the values are checked and kept for configure.
        values = dict(self._values)
        for p in changed:
            if p.name in values:
                values[p.name] = p.value
        try:
            settings = settings_mod.validate(values)
        except SettingsError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self._pending = (values, settings, None)
        return SetParametersResult(successful=True)


def requested(context=None) -> bool:
    """
    Return whether the ``managed`` parameter is true for the node main() is about to create.

    A node's parameter overrides (``-p managed:=true``, ``--params-file`` under the node's name
    or ``/**``, a node name remapped by ``__node:=``) are resolved by rcl when a node is created,
    so a short-lived node of the same name, without parameter services or rosout, reads them
    exactly as the real node will. A value of the wrong type answers False: the real node then
    refuses it with the parameter's name (exit status 1).
    """
    probe = Node(NODE_NAME, context=context, start_parameter_services=False,
                 enable_rosout=False)
    try:
        return probe.declare_parameter('managed', False, DESCRIPTORS['managed']).value is True
    except ParameterException:
        return False
    finally:
        probe.destroy_node()


def node_class() -> type:
    """Return the class invdyn_node runs: the lifecycle node when ``managed`` is true."""
    return ManagedInverseDynamicsNode if requested() else InverseDynamicsNode


def main(args=None) -> int:
    """Run invdyn_node (the console script): :func:`invdyn_ros.node.node.main`, either class."""
    return node_mod.main(args, node_class=node_class)


if __name__ == '__main__':
    sys.exit(main())
