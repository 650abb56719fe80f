# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's joint_states subscription answered by compiled code on the DDS thread.

The subscription is rcl's (created through rclpy's C binding, not added to any executor) and
its on-new-message callback is :data:`invdyn_ros.node.native_kernel.on_joint_states`. Per joint
state no Python runs, no thread wakes and nothing allocates while the *fast context* holds: the
configuration in use with the layout of the last message Python answered (little-endian; a
partial one takes the joints it lacks from the held values), any feed-forward terms, the held
accelerations, tip wrench and trajectory with their deadlines, the observer's arrays
(:mod:`native_context`). Everything else — the first message of a layout, a refusal — is
queued in a ring of taken messages and answered by
:class:`invdyn_ros.live.torque_path.TorquePath` on this module's hot thread, in arrival order,
with the same keys, counters and warnings as the Python path; the states queued behind it are
offered to the callback's code first (``answer_waiting``). After each input Python handles,
:meth:`NativeJointStates.sync` rewrites the fast context under the callback's mutex (or turns it
off), so a message sees one configuration whole.

The ``hot_path`` parameter set to python (or an rcl without message callbacks, or no numba)
keeps the plain rclpy subscription; the node logs which path runs and why. While the callback
is being built (:mod:`native_build`), :class:`AwaitingBuild` answers on the same subscriptions
in Python and hands them over when it is built.
"""
from __future__ import annotations

import ctypes
import os
import struct
import threading
import time
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

from invdyn_ros.live import observer as obs_mod, terms
from invdyn_ros.live.layouts import joint_state_entry, Refusal
from invdyn_ros.live.torque_path import TorquePath
from invdyn_ros.node import native_build, native_context, rcl_ffi
import numpy as np
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.type_support import check_is_valid_msg_type
from sensor_msgs.msg import JointState

RING = 1024
"""Taken messages Python may fall behind by before the rest wait in rcl's queue."""
REORDER_WINDOW = 64
"""Waiting messages the hot thread compares to apply the earliest-received first."""
SLOT_CAPACITY = 512
"""Initial bytes of a ring slot; rmw grows it for a longer message."""
INPUTS = 3
"""Input topics besides joint_states the compiled callback takes (its words H_IN1..H_IN3)."""
_NS = 1_000_000_000
_STAMP = struct.Struct('<iI')


def _address(array: np.ndarray) -> int:
    return int(array.ctypes.data)


class Input(NamedTuple):
    """Another input topic taken through the ring: ``handle(bytes)`` applies one message."""

    topic: str
    msg_type: Any
    qos: QoSProfile
    handle: Callable[[bytes], None]


class Subscriptions:
    """
    The rcl subscriptions of joint_states and the other inputs, outside any executor.

    No QoS-event handlers: waiting on a reader's events in a wait set wakes on every message
    the callback takes (measured: a busy executor thread). The graph is checked instead, in the
    diagnostics thread (:meth:`check_publishers`).
    """

    def __init__(self, node: Any, qos: QoSProfile, inputs: Sequence[Input]) -> None:
        if len(inputs) > INPUTS:
            raise ValueError(f'{len(inputs)} inputs besides joint_states: the compiled '
                             f'callback takes {INPUTS}')
        self._node, self._qos = node, qos
        self.joint_states = self._subscribe(JointState, 'joint_states', qos)
        self.inputs = [(self._subscribe(i.msg_type, i.topic, i.qos), i) for i in inputs]
        self._warned: set = set()

    def _subscribe(self, msg_type: Any, topic: str, qos: QoSProfile) -> Any:
        check_is_valid_msg_type(msg_type)
        node = self._node
        with node.handle:
            return _rclpy.Subscription(node.handle, msg_type, topic, qos.get_c_qos_profile())

    def handles(self) -> List[Any]:
        """Return the rclpy subscription handles, joint_states first."""
        return [self.joint_states] + [sub for sub, _ in self.inputs]

    @property
    def topics(self) -> List[str]:
        """Return the input topics, joint_states first."""
        return ['joint_states'] + [i.topic for _, i in self.inputs]

    def check_publishers(self) -> List[str]:
        """
        Return a warning for each new joint_states publisher this subscription cannot hear.

        What rclpy's default QoS-event handlers say: a best-effort publisher (this reader is
        reliable), or another message type.
        """
        found = []
        node = self._node
        for info in node.get_publishers_info_by_topic(node.resolve_topic_name('joint_states')):
            gid = bytes(info.endpoint_gid)
            if gid in self._warned:
                continue
            policy = ''
            if info.topic_type != 'sensor_msgs/msg/JointState':
                policy = f'TYPE ({info.topic_type})'
            elif (info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                  and self._qos.reliability == ReliabilityPolicy.RELIABLE):
                policy = 'RELIABILITY'
            if policy:
                self._warned.add(gid)
                found.append("New publisher discovered on topic 'joint_states', offering "
                             'incompatible QoS. No messages will be received from it. Last '
                             f'incompatible policy: {policy}')
        return found

    def destroy(self) -> None:
        """Destroy the subscriptions (each once nothing uses it)."""
        for sub in self.handles():
            sub.destroy_when_not_in_use()


class NativeJointStates:
    """The joint_states subscription of ``node`` on the compiled callback, or Unavailable."""

    def __init__(self, node: Any, path: TorquePath, qos: QoSProfile, hot_lock: threading.Lock,
                 inputs: Sequence[Input] = (), kernel: Any = None,
                 subscriptions: Optional[Subscriptions] = None) -> None:
        self._rcl = rcl = rcl_ffi.bind()
        self._k = k = kernel or native_build.kernel(native_build.choose())
        # The kernel's constants against the ctypes declarations, before anything is made.
        layout = (ctypes.sizeof(rcl_ffi.SerializedMessage), rcl_ffi.RECEIVED_OFFSET)
        if layout != (k.SLOT_BYTES, 8):
            raise rcl_ffi.Unavailable(f'rcutils_uint8_array_t of {layout[0]} bytes and '
                                      f'received_timestamp at byte {layout[1]}: the callback '
                                      f'reads {k.SLOT_BYTES} and 8')
        bits = tuple(int(b) for b in (k.RNEA_VELOCITY, k.RNEA_ACCELERATION, k.RNEA_WRENCH))
        if bits != (terms.RNEA_VELOCITY, terms.RNEA_ACCELERATION, terms.RNEA_WRENCH):
            raise rcl_ffi.Unavailable(f'the callback was built with the feed-forward terms '
                                      f'bits {bits}, not those of live.terms')
        self._node, self._path, self.hot_lock = node, path, hot_lock
        self._logger = node.get_logger()
        self._table = T = np.zeros(k.TABLE_SIZE, np.uint64)
        self._mutex = np.zeros(64, np.uint8)            # PTHREAD_MUTEX_INITIALIZER is zeros
        self._mutex_address, self._table_address = _address(self._mutex), _address(T)
        self._unlock = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_size_t)(
            k.unlock_for_python.address)
        self._take_on_unlock = False
        self._answer_waiting = ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_void_p)(
            k.answer_for_python.address)
        self._timespec = np.zeros(2, np.int64)
        self._slots = (rcl_ffi.SerializedMessage * RING)()
        for slot in self._slots:
            rcl.serialized(slot, SLOT_CAPACITY)
        self._efd = os.eventfd(0)
        self._stopping = False
        self._sync_lock = threading.Lock()
        self._key: Tuple[int, ...] = ()
        self._held_key: Tuple[int, ...] = ()
        self._objects: Tuple[Any, ...] = ()
        self._keep: Dict[str, Any] = {}
        self._tags = np.zeros(RING, np.uint8)
        self._received = np.zeros(RING, np.int64)
        # rmw writes a whole rmw_message_info_t here: room to spare for a larger one.
        self._info = ctypes.create_string_buffer(4 * ctypes.sizeof(rcl_ffi.MessageInfo))
        self._slot_swap = rcl_ffi.SerializedMessage()
        # Adopted from AwaitingBuild (kept if this fails), or made here (destroyed if it does).
        self._owns = subscriptions is None
        self._subs = subs = subscriptions or Subscriptions(node, qos, inputs)
        # The other inputs go through the same ring (subs.inputs, H_IN1..), so that Python
        # applies every topic in the order its messages were taken (an acceleration sent
        # before a state is used for it).
        a = rcl.addr
        for word, value in ((k.F_TAKE, a['take']), (k.F_PUBLISH, a['publish']),
                            (k.F_TRYLOCK, a['trylock']), (k.F_UNLOCK, a['unlock']),
                            (k.F_CLOCK, a['clock']), (k.F_MEMCPY, a['memcpy']),
                            (k.F_NOTIFY, a['notify']), (k.H_SUB, subs.joint_states.pointer),
                            (k.H_MUTEX, _address(self._mutex)), (k.H_EVENTFD, self._efd),
                            (k.H_TIMESPEC, _address(self._timespec)),
                            (k.R_SLOTS, ctypes.addressof(self._slots)), (k.R_CAP, RING),
                            (k.R_TAGS, _address(self._tags)),
                            (k.R_RECEIVED, _address(self._received)),
                            (k.H_INFO, ctypes.addressof(self._info))):
            T[word] = value
        for word, (sub, _) in zip((k.H_IN1, k.H_IN2, k.H_IN3), subs.inputs):
            T[word] = sub.pointer
        if path.observer is not None:
            path.observer.native = self.observer_counts
        self._thread = threading.Thread(target=self._run, name='invdyn_hot', daemon=True)
        self._thread.start()
        try:
            if not self._owns:
                self.sync()   # from the layout AwaitingBuild answered: what waits is fast
            # rmw calls the callback at once for the messages already waiting (AwaitingBuild's).
            for sub in subs.handles():
                rcl.set_callback(sub.pointer, k.on_joint_states.address, _address(T))
        except Exception:
            self.close()
            raise

    @property
    def topics(self) -> List[str]:
        """Return the input topics this path subscribes (joint_states first)."""
        return self._subs.topics

    # ------------------------------------------------------------------ counters
    def counts(self) -> Tuple[int, int, Optional[float]]:
        """Return (joint states, torques answered) by the compiled path, last receipt [s]."""
        T, k = self._table, self._k
        last = int(T[k.C_LAST_NS])
        slow = int(T[k.C_QUEUED])  # queued for Python, which counts those itself
        return (int(T[k.C_TAKEN]) - slow, int(T[k.C_ANSWERED]),
                last / _NS if last else None)

    def summary(self) -> str:
        """Return the diagnostics' 'hot path' value: who answered how many joint states."""
        T, k = self._table, self._k
        failed, errors = int(T[k.C_PUBLISH_FAILED]), int(T[k.C_TAKE_ERRORS])
        return (f'native: {int(T[k.C_ANSWERED])} of {int(T[k.C_TAKEN])} joint states answered '
                f'in the DDS callback, {int(T[k.C_QUEUED])} handed to Python'
                + (f', {failed} publishes refused by rcl' if failed else '')
                + (f', {errors} takes failed in rcl' if errors else ''))

    @property
    def publish_failures(self) -> int:
        """Return how many compiled publishes rcl refused."""
        return int(self._table[self._k.C_PUBLISH_FAILED])

    def check_publishers(self) -> List[str]:
        """Return a warning for each new joint_states publisher it cannot hear (Subscriptions)."""
        return self._subs.check_publishers()

    # ------------------------------------------------------------------ the hot thread
    def _locked(self) -> '_Mutex':
        return _Mutex(self)

    def _run(self) -> None:
        _serve(self._efd, lambda: self._stopping, self._answer, self._logger)

    def _answer(self) -> None:
        with self.hot_lock:
            self._drain_events()
        self._drain()

    def _drain(self) -> None:
        T, k, cap = self._table, self._k, RING
        while not self._stopping:
            with self._locked():
                head, tail = int(T[k.R_HEAD]), int(T[k.R_TAIL])
                if head == tail:
                    T[k.R_BLOCKED] = 0
                    return
                self._earliest_first(tail, head)
                # A state queued behind one Python handled: the callback's, if it can answer it.
                answered = self._answer_waiting(self._table_address)
                if answered:
                    self._freed()
                else:
                    slot = self._slots[tail % cap]
                    buf = ctypes.string_at(slot.buffer, slot.buffer_length)
                    tag = int(self._tags[tail % cap])
            if answered:
                if answered == 2:
                    with self.hot_lock:
                        self._drain_events()
                continue
            with self.hot_lock:
                if tag == k.TAG_JOINT_STATES:
                    self._path.joint_state(buf)
                else:
                    self._subs.inputs[tag - 1][1].handle(buf)
                self.sync()
            # Only now is the slot free: until then the compiled path queues behind it.
            with self._locked():
                T[k.R_TAIL] = tail + 1
                self._freed()

    def _freed(self) -> None:
        """After a slot is freed (the mutex held): take what the full ring left in rcl's queue."""
        T, k = self._table, self._k
        if T[k.R_BLOCKED]:
            # The callback left messages in rcl's queue (the ring was full) and rcl calls it
            # again only for a new one: leaving the mutex takes them now.
            T[k.R_BLOCKED] = 0
            self._take_on_unlock = True

    def _earliest_first(self, tail: int, head: int) -> None:
        """
        Move the earliest-received topic's next message to the ring's ``tail`` (mutex held).

        The callback takes the other inputs before the joint states, so of a state and the next
        state's acceleration, both waiting, the acceleration is taken first; applying them as
        taken would answer the state with an acceleration that arrived after it. Only each
        topic's first waiting message competes, so a topic keeps the order rcl gave (a
        retransmission stamped late cannot reorder it); ties, and an rmw that leaves the time 0,
        keep the order taken; the first REORDER_WINDOW waiting messages are looked at, so a
        backlog costs no more per message. Only slots Python has not begun are moved; the
        callback only appends at ``head``.
        """
        count = min(head - tail, REORDER_WINDOW)
        if count < 2:
            return
        ring = (tail + np.arange(count)) % RING
        heads = np.sort(np.unique(self._tags[ring], return_index=True)[1])
        if heads.size < 2:
            return
        first = int(heads[np.argmin(self._received[ring[heads]])])
        for i in range(first, 0, -1):   # adjacent swaps keep the others' order
            self._swap(int(ring[i]), int(ring[i - 1]))

    def _swap(self, i: int, j: int) -> None:
        size, slots, temp = ctypes.sizeof(rcl_ffi.SerializedMessage), self._slots, self._slot_swap
        ctypes.memmove(ctypes.byref(temp), ctypes.byref(slots[i]), size)
        ctypes.memmove(ctypes.byref(slots[i]), ctypes.byref(slots[j]), size)
        ctypes.memmove(ctypes.byref(slots[j]), ctypes.byref(temp), size)
        for array in (self._tags, self._received):
            array[i], array[j] = array[j], array[i]

    # ------------------------------------------------------------------ the fast context
    def sync(self) -> None:
        """Rewrite the compiled path's context from the torque path's state (any thread)."""
        path = self._path
        self._carry_over(path.config)
        observer = path.observer
        structure = (path.config, path.answered, None if observer is None else observer.state)
        inputs = (path._acc, path._wrench, path._traj)
        key, held = tuple(map(id, structure)), tuple(map(id, inputs))
        with self._sync_lock:
            if key == self._key and held == self._held_key:
                return
            T = self._table
            self._drain_events()   # onsets found on the context about to be replaced
            if key == self._key and self._keep:   # new held inputs only: two small copies
                with self._locked():
                    for word, value in native_context.held_inputs(self, self._keep).items():
                        T[word] = value
            else:
                words, keep = native_context.build(self, *structure[:2])
                with self._locked():
                    if words is None:
                        T[self._k.X_ON] = 0
                    else:
                        for word, value in words.items():
                            T[word] = value
                        T[self._k.X_ON] = 1
                # Old arrays go only now: the callback reads them under the mutex alone.
                self._keep = keep
            self._key, self._held_key, self._objects = key, held, structure + inputs

    def _carry_over(self, cfg) -> None:
        """
        Make a new configuration's context at once, from the last plain layout's bytes.

        So that a model install (a reload, a payload change, live gravity) does not hand the
        next states to Python, which may still share the GIL with the build that preceded it.
        The observer starts over on the new configuration, as the Python path would do on its
        first state.
        """
        path = self._path
        answered = path.answered
        if cfg is None or answered is None or answered[0] is cfg:
            return
        entry = joint_state_entry(cfg, answered[2])
        if isinstance(entry, Refusal) or entry.refusal is not None or not entry.answer:
            return
        path.answered = (cfg, entry, answered[2])
        observer = path.observer
        if observer is not None and (observer.state is None or observer.state.cfg is not cfg):
            observer.start(cfg)

    def observer_counts(self) -> Dict[str, int]:
        """Return the observer counts of the compiled path (ObserverPath.report adds them)."""
        T, k = self._table, self._k
        return {'observed': int(T[k.C_OBSERVED]), 'restarts': int(T[k.C_OBS_RESTARTS]),
                'nonfinite_effort': int(T[k.C_OBS_FAILED])}

    def listening(self, topic: str, listened: bool) -> None:
        """Publish r or F from the compiled path only while ``topic`` has subscribers."""
        word = self._k.X_LISTEN_R if topic == 'external_torques' else self._k.X_LISTEN_F
        self._table[word] = int(listened)

    def _drain_events(self) -> None:
        """Publish the collision onsets the compiled path found (the hot lock held)."""
        T, k, keep = self._table, self._k, self._keep
        if 'estamp' not in keep or T[k.E_HEAD] == T[k.E_TAIL]:
            return
        observer, state = self._path.observer, keep['state']
        while True:
            with self._locked():
                head, tail = int(T[k.E_HEAD]), int(T[k.E_TAIL])
                if head == tail:
                    return
                slot = tail % native_context.EVENTS
                stamp = int(keep['estamp'][slot])
                joints = np.flatnonzero(keep['emask'][slot])
                r = keep['er'][slot].copy()
                T[k.E_TAIL] = tail + 1
            onsets = [obs_mod.Crossing(stamp, int(j), float(r[j])) for j in joints]
            if onsets and observer is not None and state.monitor is not None:
                state.monitor.record(onsets)
                observer.collision(state, onsets, _STAMP.pack(*divmod(stamp, _NS)))

    # ------------------------------------------------------------------ teardown
    def close(self) -> None:
        """Stop the callback, then the hot thread; destroy the subscription (idempotent)."""
        if self._stopping:
            return
        self._stopping = True
        subs = self._subs.handles()
        for sub in subs:
            try:
                self._rcl.set_callback(sub.pointer, None, 0)
            except rcl_ffi.Unavailable:
                pass
        with self._locked():   # a callback still running finishes first
            self._table[self._k.X_ON] = 0
        observer = self._path.observer
        if observer is not None and observer.native == self.observer_counts:
            # What the compiled path counted stays counted: it becomes the Python side's.
            for key, value in self.observer_counts().items():
                observer.counts[key] += value
            observer.native = None
        os.eventfd_write(self._efd, 1)
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        if self._owns:
            self._subs.destroy()
        if self._thread.is_alive():
            # Still in a torque-path callback: its slot must outlive it (a leak, not a crash).
            self._logger.warning('the hot thread did not stop within 5 s; its buffers are kept')
            return
        os.close(self._efd)
        for slot in self._slots:
            self._rcl.release(slot)


class _Mutex:
    """
    ``with``: the callback's pthread mutex, taken from Python (the GIL released meanwhile).

    On leaving, a callback that found the mutex taken (R_PENDING) is run again here, with the GIL
    released (ctypes), so that its messages do not wait for the next one: the compiled
    ``release``, whose fence the hand-shake needs (a plain unlock, then a read of R_PENDING,
    may read it before the unlock is seen on a weakly ordered CPU).
    """

    __slots__ = ('_path',)

    def __init__(self, path: NativeJointStates) -> None:
        self._path = path

    def __enter__(self) -> None:
        path = self._path
        path._rcl.mutex_lock(path._mutex_address)

    def __exit__(self, *exc: object) -> None:
        path = self._path
        take, path._take_on_unlock = path._take_on_unlock, False
        if path._stopping:
            path._rcl.mutex_unlock(path._mutex_address)
        else:
            path._unlock(path._table_address, take)


class AwaitingBuild:
    """
    The joint states answered by Python on the hot thread until the compiled callback is built.

    The subscriptions are rcl's, as the compiled path's (:class:`Subscriptions`). Their
    on-new-message callback is libc's ``eventfd_write`` itself, with the eventfd as user data:
    rmw's ``callback(user_data, count)`` adds the count of new messages to it, so the DDS thread
    wakes the hot thread without the GIL or a line of Python. The hot thread takes each topic's
    next message and applies the earliest received first (ties: the other inputs before the
    joint state, as :meth:`NativeJointStates._earliest_first` orders them), one at a time under
    the hot lock, as the compiled path hands messages to Python.

    A watcher thread waits for the build (:func:`native_build.wait_until_built`) and loads the
    callback; then, under the hot lock (between two messages), the wake-ups stop, the messages
    taken and not yet applied are applied, and the same subscriptions go to a
    :class:`NativeJointStates` with its fast context made from the last layout answered, whose
    callback rmw calls at once for what waits in the queue: no message is lost, taken twice or
    answered out of turn, and the node calls ``switched(native)``. If the build fails, this
    answers for the rest of the run and says why.
    """

    def __init__(self, node: Any, path: TorquePath, qos: QoSProfile, hot_lock: threading.Lock,
                 inputs: Sequence[Input], child: Any,
                 switched: Callable[[NativeJointStates], None]) -> None:
        self._rcl = rcl_ffi.bind()
        self._node, self._path, self._qos, self.hot_lock = node, path, qos, hot_lock
        self._logger = node.get_logger()
        self._switched = switched
        self.native: Optional[NativeJointStates] = None
        self._why = ''
        self._since = time.monotonic()
        self._subs = subs = Subscriptions(node, qos, inputs)
        self._order: List[Tuple[Any, Any, Callable[[bytes], None]]] = [
            (sub, i.msg_type, i.handle) for sub, i in subs.inputs]
        self._order.append((subs.joint_states, JointState, path.joint_state))
        self._taken: List[Optional[Tuple[int, bytes]]] = [None] * len(self._order)
        """Per topic of _order: (received [ns], bytes) of a message taken, not yet applied."""
        self._efd = _eventfd()
        self._stop = threading.Event()
        self._switch_lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name='invdyn_hot', daemon=True)
        self._thread.start()
        try:
            self._wake_on_messages()
        except rcl_ffi.Unavailable:
            self.close()
            raise
        threading.Thread(target=self._await, args=(child,), name='invdyn_build_watch',
                         daemon=True).start()

    def _wake_on_messages(self) -> None:
        # eventfd_write(int fd, uint64_t value) called as rmw's void (*)(const void *, size_t):
        # on x86-64 and aarch64 both arguments travel in the first two registers, the int being
        # the low 32 bits of the first; the int return value is left unread.
        for sub in self._subs.handles():
            self._rcl.set_callback(sub.pointer, self._rcl.addr['notify'], self._efd)

    def _clear_wake_ups(self) -> None:
        for sub in self._subs.handles():
            try:
                self._rcl.set_callback(sub.pointer, None, 0)
            except rcl_ffi.Unavailable:
                pass

    def summary(self) -> str:
        """Return the diagnostics' 'hot path' value while Python answers."""
        if self._why:
            return f'python (the compiled callback is not running: {self._why})'
        return (f'python until the compiled callback is built (waiting for '
                f'{time.monotonic() - self._since:.0f} s)')

    def check_publishers(self) -> List[str]:
        """Return a warning for each new joint_states publisher it cannot hear (Subscriptions)."""
        return self._subs.check_publishers()

    # ------------------------------------------------------------------ the hot thread
    def _run(self) -> None:
        _serve(self._efd, self._stop.is_set, self._answer, self._logger)

    def _answer(self) -> None:
        while not self._stop.is_set():
            with self.hot_lock:
                if self._stop.is_set() or not self._apply_next(take=True):
                    return

    def _apply_next(self, take: bool) -> bool:
        """Apply the earliest received message (taking each topic's next); False if none."""
        taken = self._taken
        if take:
            for index, (sub, msg_type, _) in enumerate(self._order):
                if taken[index] is None:
                    message = sub.take_message(msg_type, True)
                    if message is not None:
                        taken[index] = (int(message[1].get('received_timestamp') or 0),
                                        message[0])
        ready = [index for index, message in enumerate(taken) if message is not None]
        if not ready:
            return False
        first = min(ready, key=lambda index: taken[index][0])
        buf = taken[first][1]
        taken[first] = None
        self._order[first][2](buf)
        return True

    # ------------------------------------------------------------------ the switch
    def _await(self, child: Any) -> None:
        why = native_build.wait_until_built(child, self._stop)
        kernel = None
        if why is None:
            try:
                kernel = native_build.import_kernel()
            except Exception as err:  # noqa: B902 - built elsewhere, not loadable here
                why = f'built, but it does not load: {type(err).__name__}: {err}'
        if why == 'stopped':
            return
        native = None
        with self._switch_lock:
            if self._stop.is_set():
                return
            if kernel is not None:
                with self.hot_lock:
                    native = self._switch(kernel)
                    if native is not None:
                        # Under the hot lock: a model installed meanwhile syncs the new path.
                        self._switched(native)
            if native is None:
                self._why = self._why or why or 'it does not start'
                self._logger.warning(f'hot path: python for the rest of this run ({self._why})')
                return
        self._thread.join(timeout=5.0)
        if self._thread.is_alive():
            self._logger.warning('the Python hot thread did not stop within 5 s of the switch')
        else:
            os.close(self._efd)

    def _switch(self, kernel: Any) -> Optional[NativeJointStates]:
        """Hand the subscriptions to the compiled callback between two messages (hot lock)."""
        self._clear_wake_ups()
        while self._apply_next(take=False):   # what was taken goes before what waits
            pass
        try:
            native = NativeJointStates(self._node, self._path, self._qos, self.hot_lock,
                                       kernel=kernel, subscriptions=self._subs)
        except Exception as err:  # noqa: B902 - keep answering here, say why
            self._why = f'the native path failed to start: {type(err).__name__}: {err}'
            self._wake_on_messages()
            os.eventfd_write(self._efd, 1)   # what arrived meanwhile
            return None
        self._stop.set()
        os.eventfd_write(self._efd, 1)
        self.native = native
        return native

    def close(self) -> None:
        """Stop the watcher and the hot thread; destroy the subscriptions unless handed over."""
        with self._switch_lock:
            self._stop.set()
        if self.native is not None:
            return   # the subscriptions and the hot thread's work are the native path's now
        self._clear_wake_ups()
        os.eventfd_write(self._efd, 1)
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self._subs.destroy()
        if not self._thread.is_alive():
            os.close(self._efd)


def _serve(efd: int, stopped: Callable[[], bool], answer: Callable[[], None],
           logger: Any) -> None:
    """
    Run a hot thread: wait for the eventfd, then ``answer()``; return once ``stopped()``.

    An exception is logged and the thread goes on: a bug must not end the answers.
    """
    while True:
        try:
            os.eventfd_read(efd)
        except OSError:
            return
        if stopped():
            return
        try:
            answer()
        except Exception as err:  # noqa: B902 - a bug must not end the hot thread
            logger.error(f'joint state handling failed: {err!r}')


def _eventfd() -> int:
    """Return a new eventfd, never descriptor 0 (rcl takes a null user data for none)."""
    fd = os.eventfd(0)
    if fd == 0:
        other = os.dup(fd)
        os.close(fd)
        fd = other
    return fd


def create(node: Any, path: TorquePath, qos: QoSProfile, hot_lock: threading.Lock,
           inputs: Sequence[Input] = (),
           switched: Optional[Callable[[NativeJointStates], None]] = None,
           ) -> Union[NativeJointStates, AwaitingBuild, None]:
    """
    Return the native subscription, or None (logged) where this process cannot run it.

    While the callback is being built (and ``switched`` given): an :class:`AwaitingBuild` that
    answers until it is, then calls ``switched`` with the native subscription.
    """
    try:
        return NativeJointStates(node, path, qos, hot_lock, inputs)
    except native_build.NotBuilt as err:
        node.get_logger().warning(f'hot path: python ({err})')
        if switched is None:
            return None
        try:
            return AwaitingBuild(node, path, qos, hot_lock, inputs, err.child, switched)
        except rcl_ffi.Unavailable as other:
            node.get_logger().warning(f'hot path: python, for the rest of this run ({other})')
    except rcl_ffi.Unavailable as err:
        node.get_logger().warning(f'hot path: python ({err})')
    except Exception as err:  # noqa: B902 - another numba or rclpy: run, on the Python path
        node.get_logger().warning(f'hot path: python (the native path failed to start: '
                                  f'{type(err).__name__}: {err})')
    return None


__all__: List[str] = ['AwaitingBuild', 'Input', 'NativeJointStates', 'Subscriptions', 'create']
