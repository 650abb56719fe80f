# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node: feed-forward joint torques from JointState, desired accelerations and a tip wrench.

For every accepted ``joint_states`` message the node publishes, in its callback,
τ = M(θ)θ̈_d + c(θ, θ̇) + g(θ) + J_tipᵀ F_tip on ``feedforward_torques`` (sensor_msgs/JointState,
``effort`` in ``joints`` order, the input's stamp), θ̈_d and F_tip being zero when absent or
older than their timeouts. The three inputs arrive as CDR bytes and the answers leave as bytes
(:class:`invdyn_ros.live.torque_path.TorquePath`); they run on the hot thread of
:mod:`invdyn_ros.node.executor`, model (re)builds and parameter changes on another, and the URDF
is parsed in a child process (:mod:`invdyn_ros.live.builder`), so a build never blocks a torque.
"""
import dataclasses
import functools
import gc
import hashlib
import sys
import threading
import time
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from invdyn_ros.errors import SettingsError
from invdyn_ros.live import feedforward
from invdyn_ros.live import observer_path
from invdyn_ros.live import settings as settings_mod
from invdyn_ros.live.builder import ModelBuilder
from invdyn_ros.live.feedforward import Config
from invdyn_ros.live.observer_path import ObserverPath
from invdyn_ros.live.torque_path import TorquePath
from invdyn_ros.node import executor as executors
from invdyn_ros.node import lean, native_build, native_path, params
from invdyn_ros.node.diagnostics import Activity, inputs_status, observer_status
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory

NODE_NAME = 'inverse_dynamics'
WARN_PERIOD = 1.0
"""Seconds between two warnings about the same kind of refused message."""
REFUSALS_KEPT = 16
"""Refused descriptions remembered (by digest) so that their repetition is not built again."""
DIAGNOSTICS_PERIOD = 1.0
"""Seconds between two /diagnostics messages."""
STREAM_DEPTH = 100
"""History depth of joint_states in and of the answers out (the other topics keep 10): a pause of
the process (the scheduler, a reload's child on the same core) up to 50 ms at 2 kHz loses no
state. Every answer carries its input's stamp, so a controller can tell a late one."""
SWITCH_INTERVAL = 0.0005
"""The process's GIL switch interval [s] (sys.setswitchinterval), set by main()."""


class StartupError(RuntimeError):
    """The node cannot start: bad parameters or a robot_description that does not load."""


class InverseDynamicsNode(Node):
    """
    The ``inverse_dynamics`` node; raises StartupError if it cannot start.

    ``freeze_gc`` (main() sets it: the process is the node's): after start-up and after each
    model install, gc.freeze() keeps what exists out of Python's cyclic collector, whose full
    pass over a process with numba loaded takes ~0.1 s, during which no torque goes out.
    """

    def __init__(self, freeze_gc: bool = False, **kwargs) -> None:
        self._freeze_gc = freeze_gc
        super().__init__(NODE_NAME, **kwargs)
        try:
            self._setup()
        except BaseException as err:  # a signal may also end the context during set-up
            if isinstance(err, StartupError):
                self.get_logger().fatal(str(err))  # the node's own logger: namespaced
            self.destroy_node()
            raise

    # ------------------------------------------------------------------ set-up
    def _check_context(self) -> None:
        # A SIGINT/SIGTERM during the slow steps (model build, kernel warm-up) shuts the
        # context down without raising here: leave as a shutdown, not as a failed start.
        if not self.context.ok():
            raise ExternalShutdownException()

    def _setup(self) -> None:
        settings = self._prepare()
        self._load_model(settings, warm=True)
        self._create_publishers()
        self._create_subscriptions()
        # Following the topic is decided once: a node started with a description never
        # switches to whatever robot_state_publisher happens to latch.
        self._follows_topic = not settings.robot_description
        if self._follows_topic:
            latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self._description_sub = self.create_subscription(
                String, 'robot_description', self._on_description, latched)
            self.get_logger().info('robot_description parameter empty: waiting for the '
                                   'robot_description topic')
        self._start()

    # The steps of _setup, which the managed node (node/managed.py) runs at its transitions.
    def _prepare(self) -> settings_mod.Settings:
        try:
            params.declare(self)
        except ParameterException as err:
            raise StartupError(f'bad parameter: {err}') from None
        self._values = params.read(self)
        try:
            settings = settings_mod.validate(self._values)
        except SettingsError as err:
            raise StartupError(f'bad parameter: {err}') from None
        self._settings = settings
        self._pending = None
        self._set_budget = params.SetBudget()
        self._update_refused = ''
        """The last reason description_updates refused a description for ('' = none)."""
        self._limits_seen: Tuple[Any, int] = (None, 0)
        """(EffortLimits, its count) at the last diagnostics."""
        self._installed: Optional[Tuple[str, Any]] = None
        """(robot_description, base model) last installed, kept for description_updates."""
        self._refusals: Dict[bytes, Tuple[str, str, str]] = {}
        """Recently refused descriptions by sha256: a flood of one is not built again."""
        try:
            native_build.choose()   # a bad $INVDYN_NATIVE_BUILD stops the start, named
        except ValueError as err:
            raise StartupError(str(err)) from None
        self.hot_path = settings.hot_path
        self.activity = Activity(WARN_PERIOD)
        self.path = TorquePath(self.activity, self._reject, self._publish)
        # The torque path's callbacks run one at a time: the compiled path's hot thread and the
        # executor's hold this lock around them (node/native_path.py).
        self.hot_lock = threading.Lock()
        self._native: Optional[native_path.NativeJointStates] = None
        self._awaiting: Optional[native_path.AwaitingBuild] = None
        self.observer = None
        if settings.observer_enabled:
            self.observer = self.path.observer = ObserverPath(self._publish_observer)
        self._builder = ModelBuilder()
        self.hot_group = MutuallyExclusiveCallbackGroup()
        return settings

    def _load_model(self, settings: settings_mod.Settings, warm: bool) -> None:
        if settings.robot_description and warm:
            # The child parses the URDF while this process loads the compiled kernels.
            xml, kwargs = feedforward.model_arguments(settings)
            self._builder.prefetch(xml, **kwargs)
        if warm:
            feedforward.warm_up()
        self._check_context()
        if settings.robot_description:
            cfg, _, _ = self._update(settings.robot_description, lambda: self._load(settings))
            self._check_context()
            if isinstance(cfg, str):
                if _culprit(cfg) == feedforward.PARAMETERS_FILE:
                    raise StartupError(f'{cfg}; the node does not start')
                raise StartupError(f'robot_description parameter does not load: {cfg}')
            self._install(cfg, 'the robot_description parameter')
        elif settings.model_parameters_file:
            problem = feedforward.read_parameters_file(settings)
            if isinstance(problem, str):  # the robot and joint checks wait for the model
                raise StartupError(f'{problem}; the node does not start')

    def _load(self, settings: settings_mod.Settings, base_model=None,
              file_parameters=None) -> Union[Config, str]:
        """Build a configuration (feedforward.load) and check the observer settings on it."""
        path = settings.model_parameters_file
        if path and (file_parameters is None or file_parameters.source != path):
            file_parameters = feedforward.read_parameters_file(settings)   # not on this thread
            if isinstance(file_parameters, str):
                return file_parameters
        cfg = feedforward.load(settings, base_model, build=self._builder,
                               file_parameters=file_parameters)
        if isinstance(cfg, str) or not settings.observer_enabled:
            return cfg
        problem = observer_path.check(cfg)
        if problem:
            return problem
        observer_path.warm_up(cfg)
        return cfg

    def _create_publishers(self) -> None:
        settings = self._settings
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        stream = QoSProfile(depth=STREAM_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        # The fallback executor rebuilds its wait set in Python on every turn, at a cost per
        # entity: the QoS-event handlers (one waitable each) are kept only on joint_states,
        # where an incompatible publisher is the likely mistake, and diagnostics run on a
        # thread. The inputs are taken as CDR bytes (raw) and answered with bytes.
        quiet_pub = {'event_callbacks': PublisherEventCallbacks(use_default_callbacks=False)}
        self._pub = self.create_publisher(JointState, 'feedforward_torques', stream, **quiet_pub)
        self._cmd_pub = None
        if settings.effort_command_topic:
            self._cmd_pub = self.create_publisher(
                Float64MultiArray, settings.effort_command_topic, stream, **quiet_pub)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10, **quiet_pub)
        self._observer_pubs = {}
        if settings.observer_enabled:
            # A publish costs ~50 us of CPU: r and F go out only while someone subscribes.
            for topic, kind in (('external_torques', JointState), ('collision', JointState),
                                ('external_wrench', WrenchStamped)):
                if topic in self.observer.listening:
                    self.observer.listening[topic] = False
                    events = PublisherEventCallbacks(
                        matched=functools.partial(self._on_matched, topic),
                        use_default_callbacks=False)
                if topic != 'external_wrench' or settings.tip_link:
                    self._observer_pubs[topic] = self.create_publisher(
                        kind, topic, qos, **(quiet_pub if topic == 'collision' else
                                             {'event_callbacks': events}))

    def _on_matched(self, topic: str, info) -> None:
        self.observer.listening[topic] = info.current_count > 0
        native = self.native
        if native is not None:
            native.listening(topic, info.current_count > 0)

    def _create_subscriptions(self) -> list:
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        stream = QoSProfile(depth=STREAM_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        quiet_sub = {'event_callbacks': SubscriptionEventCallbacks(use_default_callbacks=False),
                     'callback_group': self.hot_group, 'raw': True}
        path = self.path
        if self.hot_path == 'native':
            inputs = [native_path.Input('desired_accelerations', JointTrajectory, qos,
                                        path.accelerations),
                      native_path.Input('tip_wrench', WrenchStamped, qos, path.wrench)]
            topic = self._settings.gravity_topic
            if topic:
                inputs.append(native_path.Input(topic, Vector3Stamped, qos, self._gravity_bytes))
            made = native_path.create(self, path, stream, self.hot_lock, inputs,
                                      self._switched)
            if isinstance(made, native_path.AwaitingBuild):
                self._awaiting = made
            else:
                self._native = made
        self.get_logger().info(f'hot path: {"native" if self._native else "python"}')
        if self._native is not None:
            self.activity.native = self._native.counts
            return []
        self.hot_path = 'python'
        self.activity.native = None
        if self._awaiting is not None:
            return []
        return [
            self.create_subscription(JointState, 'joint_states', path.joint_state, stream,
                                     callback_group=self.hot_group, raw=True),
            self.create_subscription(JointTrajectory, 'desired_accelerations',
                                     path.accelerations, qos, **quiet_sub),
            self.create_subscription(WrenchStamped, 'tip_wrench', path.wrench, qos,
                                     **quiet_sub)] + self._gravity_subscription(qos)

    def _gravity_bytes(self, buf: bytes) -> None:
        self._on_gravity(deserialize_message(buf, Vector3Stamped))

    def _sync(self) -> None:
        native = self._native
        if native is not None:
            native.sync()

    def _switched(self, native: native_path.NativeJointStates) -> None:
        """Run the compiled path from now on (AwaitingBuild's watcher thread, at the switch)."""
        self._native = native
        self.activity.native = native.counts
        self.hot_path = 'native'
        if self.observer is not None:
            for topic, listened in self.observer.listening.items():
                native.listening(topic, listened)
        self.get_logger().info('hot path: native (the compiled callback is built: the '
                               'subscriptions moved to it, no state lost or answered twice)')
        if self._freeze_gc:
            lean.trim_compiler()   # the callback is loaded now

    def _close_native(self) -> None:
        awaiting, self._awaiting = self._awaiting, None
        if awaiting is not None:
            awaiting.close()   # waits for a switch under way, which sets _native
        native, self._native = self._native, None
        if native is not None:
            native.close()
            self.activity.retire_native()  # its counts, final now, stay in the totals

    @property
    def settings(self) -> settings_mod.Settings:
        """Return the parameter set in force (validated, frozen)."""
        return self._settings

    @property
    def native(self) -> Optional[native_path.NativeJointStates]:
        """Return the compiled joint_states path, None while the Python path (or none) runs."""
        return getattr(self, '_native', None)

    def publisher_pointer(self, which: str) -> int:
        """Return the rcl_publisher_t address of 'torques', 'command' or an observer topic."""
        pub = {'torques': self._pub, 'command': self._cmd_pub, **self._observer_pubs}.get(which)
        return 0 if pub is None else int(pub.handle.pointer)

    def _gravity_subscription(self, qos: QoSProfile) -> list:
        # Low rate: a plain (deserialising) subscription.
        topic = self._settings.gravity_topic
        if not topic:
            return []
        return [self.create_subscription(Vector3Stamped, topic, self._on_gravity, qos,
                                         callback_group=self.hot_group)]

    def _start(self) -> None:
        self._diag_stop = threading.Event()
        self._diag_thread = threading.Thread(target=self._diagnostics_loop, daemon=True,
                                             name='invdyn_diagnostics')
        self._diag_thread.start()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._post_set_parameters)
        if self._freeze_gc:
            gc.freeze()  # start-up's objects: imports, kernels
            lean.trim_compiler()  # the kernels are loaded: node/lean.py

    @property
    def config(self) -> Optional[Config]:
        """Return the configuration the torque path uses now (None before a model)."""
        return self.path.config

    def _install(self, cfg: Config, source: str) -> None:
        old = self.path.config
        self.path.install(cfg)  # one reference: the torque path sees the old or the new, whole
        self._installed = (cfg.settings.robot_description, cfg.base_model)
        self._refusals.clear()   # they were refusals against the model now replaced
        with self.hot_lock:
            self._sync()
        if self._freeze_gc:
            gc.freeze()
        digest = hashlib.sha256(cfg.settings.robot_description.encode()).hexdigest()[:16]
        self.get_logger().info(f'model from {source}: {cfg.model.summary()}; output joints '
                               f'{", ".join(cfg.joints)}; robot_description sha256 {digest}…')
        # What the loader fixed up in the URDF, once per loaded description (not per payload).
        if old is None or old.base_model is not cfg.base_model:
            for text in cfg.base_model.warnings:
                self.get_logger().warning(f'robot_description from {source}: {text}')

    def _on_gravity(self, msg: Vector3Stamped) -> None:
        g = msg.vector
        self.path.gravity(msg.header.frame_id, (g.x, g.y, g.z))

    def _publish(self, torques: bytes, command: Optional[bytes]) -> None:
        self._pub.publish(torques)
        if command is not None:
            self._cmd_pub.publish(command)

    def _publish_observer(self, topic: str, message: bytes) -> None:
        self._observer_pubs[topic].publish(message)

    # ------------------------------------------------------------------ refusals
    def _reject(self, topic: str, key: str, detail: str, error: bool = False) -> None:
        suppressed = self.activity.refuse(f'{topic}/{key}', time.monotonic())
        if suppressed is None or not self.context.ok():  # shutting down: builds were stopped
            return
        more = f' ({suppressed} more since the last warning)' if suppressed else ''
        text = f'refused a {topic} message ({key}): {detail}{more}'
        # One call site per severity: rclpy's logger raises when one site changes it.
        if error:
            self.get_logger().error(text)
        else:
            self.get_logger().warning(text)

    # ------------------------------------------------------------------ model reloads (worker)
    def _on_description(self, msg: String) -> None:
        self.activity.counts['robot_description'] += 1
        if self._settings.robot_description:
            self.get_logger().info('robot_description topic ignored: the parameter is set')
            return
        cur = self.config
        if cur is not None and msg.data == cur.settings.robot_description:
            return
        source = f'the robot_description topic ({self._description_publishers()})'
        cfg, culprit, key = self._update(msg.data, lambda: self._load(
            dataclasses.replace(self._settings, robot_description=msg.data),
            file_parameters=cur.file_parameters if cur else None))
        if isinstance(cfg, str):
            kept = 'the running model stays' if cur else 'still no model'
            self._reject(culprit, key, f'{cfg}; from {source}; {kept}', error=True)
            return
        self._install(cfg, source)

    def _update(self, xml: str, load: Callable[[], Union[Config, str]]
                ) -> Tuple[Union[Config, str], str, str]:
        """
        Build a configuration for description ``xml`` if ``description_updates`` allows it.

        The description is compared with the last one installed, also after a managed node's
        cleanup dropped it: ``first`` refuses a new description before anything is built;
        ``same_joints`` once its model shows its joints. Answer (the configuration or the
        refusal, the topic or parameter a refusal is counted under, its reason key).
        """
        digest = hashlib.sha256(xml.encode()).digest()
        known = self._refusals.get(digest)
        if known is not None:   # refused already, and nothing changed since: not built again
            return known
        installed = self._installed
        changes = installed is not None and xml != installed[0]
        policy = self._settings.description_updates
        if changes and policy == 'first':
            refusal = feedforward.update_problem(policy, installed[1], installed[1])
        else:
            cfg = load()
            if isinstance(cfg, str):
                answer = (cfg, _culprit(cfg), 'invalid')
                if answer[1] == 'robot_description':   # a file's refusal may be mended on disk
                    self._remember(digest, answer)
                return answer
            refusal = (feedforward.update_problem(policy, installed[1], cfg.base_model)
                       if changes else '')
            if not refusal:
                return cfg, '', ''
        self._update_refused = refusal
        self._remember(digest, (refusal, 'robot_description', 'not_allowed'))
        return refusal, 'robot_description', 'not_allowed'

    def _remember(self, digest: bytes, refusal: Tuple[str, str, str]) -> None:
        """Keep a refusal (the last REFUSALS_KEPT) until the model or the settings change."""
        if len(self._refusals) >= REFUSALS_KEPT:
            self._refusals.pop(next(iter(self._refusals)))
        self._refusals[digest] = refusal

    def _effort_status(self, status) -> None:
        """Add the effort-limit counts to ``status``; WARN and log when they grew since."""
        cfg = self.config
        status.values.append(KeyValue(key='effort limits', value=self._settings.effort_limits))
        if cfg is None or cfg.limits is None:
            return
        over = cfg.limits.counts(cfg.model.joint_names)
        status.values += [KeyValue(key=f'effort limit exceeded {name}', value=str(count))
                          for name, count in over]
        seen, before = self._limits_seen
        total = sum(count for _, count in over)
        self._limits_seen = (cfg.limits, total)
        if total <= (before if seen is cfg.limits else 0):
            return
        text = ('effort limit exceeded (answers per joint' + (', clamped' if cfg.limits.clamp
                                                              else '') + '): '
                + ', '.join(f'{name} {count}' for name, count in over))
        self.get_logger().warning(text)   # once per diagnostics period at most
        if status.level == DiagnosticStatus.OK:
            status.level, status.message = DiagnosticStatus.WARN, text
        elif status.level == DiagnosticStatus.WARN:
            status.message = f'{status.message}; {text}'

    def _description_publishers(self) -> str:
        """Name the nodes publishing robot_description, from the graph (who sent it)."""
        infos = self.get_publishers_info_by_topic(self._description_sub.topic_name)
        # rmw names a node it has not learned yet _NODE_NAME_UNKNOWN_: say so plainly.
        names = sorted({f'{i.node_namespace.rstrip("/")}/{i.node_name}' for i in infos
                        if not i.node_name.startswith('_NODE_NAME_UNKNOWN')})
        unnamed = len(infos) - len(names)
        if unnamed:
            names.append(f'{unnamed} the graph does not name yet')
        return 'published by ' + (', '.join(names) if names else 'a publisher gone already')

    def _on_set_parameters(self, changed: List[Parameter]) -> SetParametersResult:
        self._pending = None
        if not self._set_budget.take():
            reason = (f'more than {params.PARAMETER_SETS} parameter sets a second: refused '
                      'unchecked; set it again')
            self._reject('parameters', 'flood', reason)
            return SetParametersResult(successful=False, reason=reason)
        try:
            return self._check_parameters(changed)
        except Exception as err:  # noqa: B902 - the service must answer, whatever went wrong
            self._pending = None
            reason = f'{type(err).__name__} while checking the parameters: {err}'
            self.get_logger().error(f'parameter set refused: {reason}')
            return SetParametersResult(successful=False, reason=reason)

    def _check_parameters(self, changed: List[Parameter]) -> SetParametersResult:
        values = dict(self._values)
        ours = [p for p in changed if p.name in values]
        if not ours:
            return SetParametersResult(successful=True)
        for p in ours:
            values[p.name] = p.value
        try:
            settings = settings_mod.validate(values)
        except SettingsError as err:
            return SetParametersResult(successful=False, reason=str(err))
        if not self._follows_topic and not settings.robot_description:
            return SetParametersResult(successful=False, reason=(
                'robot_description cannot be emptied: this node was started with one '
                'and does not follow the robot_description topic'))
        cur = self.config
        xml = settings.robot_description or (cur.settings.robot_description if cur else '')
        cfg = None
        # Setting model_parameters_file, even to the same path, reads the file again.
        reread = any(p.name == 'model_parameters_file' for p in ours)
        if xml:
            same = (cur is not None and cur.settings.robot_description == xml
                    and cur.settings.use_urdf_dynamics == settings.use_urdf_dynamics)
            known = cur.file_parameters if cur is not None and not reread else None
            cfg, culprit, key = self._update(xml, lambda: self._load(
                dataclasses.replace(settings, robot_description=xml),
                cur.base_model if same else None, file_parameters=known))
            if isinstance(cfg, str):
                kept = 'the running model stays' if cur else 'still no model'
                self._reject(culprit, key,
                             f'{cfg}; set through the parameter, refused; {kept}', error=True)
                return SetParametersResult(successful=False, reason=cfg)
        elif reread and settings.model_parameters_file:
            problem = feedforward.read_parameters_file(settings)
            if isinstance(problem, str):
                self._reject('model_parameters_file', 'invalid', f'{problem}; refused',
                             error=True)
                return SetParametersResult(successful=False, reason=problem)
        self._pending = (values, settings, cfg)
        return SetParametersResult(successful=True)

    def _post_set_parameters(self, changed: List[Parameter]) -> None:
        pending, self._pending = self._pending, None
        if pending is None:
            return
        self._refusals.clear()   # another setting may make a refused description load
        self._values, self._settings, cfg = pending
        if cfg is not None:
            self._install(cfg, 'a parameter change (' + ', '.join(p.name for p in changed)
                          + ')')

    def stop_builds(self) -> None:
        """Stop the model builds still running (their reloads are then refused)."""
        builder = getattr(self, '_builder', None)
        if builder is not None:
            builder.close()

    def destroy_node(self) -> None:
        """Stop the diagnostics thread, then destroy the node."""
        stop = getattr(self, '_diag_stop', None)
        if stop is not None:
            stop.set()
            self._diag_thread.join()
        if getattr(self, '_native', None) or getattr(self, '_awaiting', None):
            self._close_native()
        self.stop_builds()
        super().destroy_node()

    # ------------------------------------------------------------------ diagnostics (thread)
    def _diagnostics_loop(self) -> None:
        while not self._diag_stop.wait(DIAGNOSTICS_PERIOD):
            try:
                if self.context.ok():
                    self._publish_diagnostics()
                    continue
                # rclpy's SIGTERM handler can end the context just after the executor checked
                # it and before it waits, without waking it: wake it, so the node exits.
                if self.executor is not None:
                    self.executor.wake()
                return
            except Exception as err:  # noqa: B902 - the context may end between two checks
                if self.context.ok():
                    self.get_logger().error(f'diagnostics failed: {err!r}')

    def _publish_diagnostics(self) -> None:
        native = self._native
        subscriptions = native or self._awaiting
        if subscriptions is not None:
            for text in subscriptions.check_publishers():
                self.get_logger().warning(text)
        now = time.monotonic()
        name = self.get_fully_qualified_name()
        status = self.activity.status(name, self.config, now)
        inputs_status(status, self.path, self._settings, now)
        text = self.hot_path
        if subscriptions is not None:
            text = subscriptions.summary()
        status.values.append(KeyValue(key='hot path', value=text))
        updates = self._settings.description_updates
        if self._update_refused:
            updates += f'; last refused: {self._update_refused}'
        status.values.append(KeyValue(key='description updates', value=updates))
        self._effort_status(status)
        diag = DiagnosticArray(status=[status])
        if self.observer is not None:
            diag.status.append(observer_status(name, self.observer.report(), self.config))
        diag.header.stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(diag)


def _culprit(reason: str) -> str:
    """
    Return the topic/parameter a load's refusal is counted under (``<it>/invalid``).

    The parameters file's own refusals count under it; every other (the URDF, the joints, an
    observer gain that does not fit the model) under the description that was being loaded.
    """
    file = feedforward.PARAMETERS_FILE
    if isinstance(reason, feedforward.LoadRefusal) and reason.parameter == file:
        return file
    return 'robot_description'


def main(args=None, node_class: Optional[Callable[[], type]] = None) -> int:
    """
    Run invdyn_node until SIGINT/SIGTERM; answer 1 if it cannot start, 2 for bad args.

    ``node_class()``, called once rclpy is initialised, answers the class to run (the console
    script's :func:`invdyn_ros.node.managed.main` picks the lifecycle node with it).
    """
    try:
        rclpy.init(args=args)
    except Exception as err:  # noqa: B902 - rcl's RCLError is not part of rclpy's API
        hint = ''
        if any('robot_description:=' in a for a in (sys.argv if args is None else args)):
            hint = ('\nA URDF given as -p robot_description:=... must also parse as YAML; pass '
                    'it in a --params-file, with launch/invdyn.launch.py or on the '
                    'robot_description topic instead.')
        print(f'invdyn_node: {err}{hint}', file=sys.stderr)
        return 2
    # Python hands the GIL between threads every 5 ms by default; the parameter and diagnostics
    # threads then could hold a joint state back that long. 0.5 ms keeps it under a period.
    sys.setswitchinterval(SWITCH_INTERVAL)
    node = executor = None
    rc = 0
    try:
        node = (node_class() if node_class else InverseDynamicsNode)(freeze_gc=True)
        try:
            executor = executors.make(node, node.settings.executor)
        except ValueError as err:   # events asked of an rclpy without the EventsExecutor
            node.get_logger().error(f'bad parameter: {err}')
            raise StartupError(str(err)) from None
        node.get_logger().info(f'executor: {executor.kind}')
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError:
        rc = 1  # logged by the node
    except Exception:  # noqa: B902 - see below
        # SIGTERM shuts the context down without raising in this thread: whatever rcl raises
        # afterwards (a publish, a wait set, a create_*) is the shutdown, not a failure.
        if rclpy.ok():
            raise
    finally:
        try:
            if node is not None:
                node.stop_builds()  # a reload's child would hold the shutdown up
            if executor is not None:
                executor.shutdown()
            if node is not None:
                node.destroy_node()
        finally:
            rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())
