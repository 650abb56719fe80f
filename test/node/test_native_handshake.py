# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiled callback's mutex hand-shake, hammered; its take errors; the rcl it binds.

rcl calls ``native_kernel.pump`` once per arriving message, on whichever thread delivers it,
and the callback only ever *tries* the mutex; when it is held, R_PENDING asks the holder to
take after it unlocks (``pump`` on the DDS side, ``release`` on Python's). A lost wake-up
leaves a message in rcl's queue until the next one arrives, which may be never.

Here the real ``pump`` and ``release`` run on a table whose take function is a compiled
counter (``available`` messages wait; a take answers one, or rcl's "none waiting"); the ring,
the mutex, the clock and the eventfd are the real ones. Producer threads each add a message
and pump, then wait (yielding) until that message has been taken; a consumer thread holds and
releases the mutex in a loop, emptying the ring, the way the hot thread does. A lost wake-up
stalls every producer: the test then fails, naming how many messages were left.
"""
import ctypes
import os
import threading

from invdyn_ros.node import native_build
from invdyn_ros.node.rcl_ffi import SerializedMessage
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic
import numpy as np

k = native_build.kernel('wait')
# The counter words: messages sent and taken (PRODUCED - TAKEN wait in "rcl"), the consumer's
# rounds of lock and release, whether the producers are done, how many of them stalled.
PRODUCED, TAKEN, ROUNDS, DONE, STALLED = range(5)
STALL_NS = 2_000_000_000
"""How long a producer waits for its message to be taken before it reports a lost wake-up."""


def _atomic(op: str):
    @intrinsic
    def change(typingctx, counters, word, value):
        def codegen(context, builder, signature, args):
            table = context.make_array(signature.args[0])(context, builder, args[0])
            pointer = builder.gep(table.data, [args[1]])
            return builder.atomic_rmw(op, pointer, args[2], 'seq_cst')
        return types.uint64(counters, word, types.uint64), codegen
    return change


_add = _atomic('add')
"""Atomically add to counters[word]; answer the value before."""


@intrinsic
def _read(typingctx, counters, word):
    def codegen(context, builder, signature, args):
        table = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.load_atomic(builder.gep(table.data, [args[1]]), 'seq_cst', 8)
    return types.uint64(counters, word), codegen


@intrinsic
def _pointer(typingctx, address):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.IntType(64).as_pointer())
    return types.CPointer(types.uint64)(address), codegen


@cfunc(types.int32(types.uint64, types.uint64, types.uint64, types.uint64))
def _take(subscription, slot, info, allocator):
    """rcl_take_serialized_message's stand-in: answer one waiting message, if one waits."""
    counters = carray(_pointer(subscription), (5,))
    # Called with the mutex held only, so no other take races this one; producers only add.
    if _read(counters, PRODUCED) == _read(counters, TAKEN):
        return k.RCL_RET_SUBSCRIPTION_TAKE_FAILED
    _add(counters, TAKEN, np.uint64(1))
    return 0


@njit(nogil=True)
def _now(T, timespec) -> int:
    """Return CLOCK_MONOTONIC [ns] through this thread's own timespec (the table's is shared)."""
    k._call2(T[k.F_CLOCK], np.uint64(k.CLOCK_MONOTONIC), np.uint64(timespec.ctypes.data))
    return timespec[0] * 1_000_000_000 + timespec[1]


@njit(nogil=True)
def _produce(T, counters, count, yield_address) -> None:
    timespec = np.zeros(2, np.int64)
    for _ in range(count):
        mine = _add(counters, PRODUCED, np.uint64(1)) + np.uint64(1)   # one message arrives
        k.pump(T)
        start = _now(T, timespec)
        while _read(counters, TAKEN) < mine:
            if _now(T, timespec) - start > STALL_NS:
                _add(counters, STALLED, np.uint64(1))
                return
            k._call1(np.uint64(yield_address), np.uint64(0))


@njit(nogil=True)
def _consume(T, counters, lock_address) -> None:
    while _read(counters, DONE) == 0:
        k._call1(np.uint64(lock_address), T[k.H_MUTEX])
        T[k.R_TAIL] = T[k.R_HEAD]              # every taken message handled
        take = T[k.R_BLOCKED] != 0
        T[k.R_BLOCKED] = 0
        k.release(T, take)
        _add(counters, ROUNDS, np.uint64(1))


def _table(counters: np.ndarray, keep: list) -> np.ndarray:
    """Return a callback table on the real ring, mutex, clock and eventfd, taking from counters."""
    libc = ctypes.CDLL(None)

    def address(function) -> int:
        return int(ctypes.cast(function, ctypes.c_void_p).value)

    T = np.zeros(k.TABLE_SIZE, np.uint64)
    ring = 64
    slots = (SerializedMessage * ring)()
    mutex, tags = np.zeros(64, np.uint8), np.zeros(ring, np.uint8)
    received, timespec = np.zeros(ring, np.int64), np.zeros(2, np.int64)
    info = np.zeros(64, np.int64)                      # room for any rmw_message_info_t
    efd = os.eventfd(0, os.EFD_NONBLOCK)
    keep.extend([slots, mutex, tags, received, timespec, info, efd])
    for word, value in ((k.F_TAKE, _take.address),
                        (k.F_TRYLOCK, address(libc.pthread_mutex_trylock)),
                        (k.F_UNLOCK, address(libc.pthread_mutex_unlock)),
                        (k.F_CLOCK, address(libc.clock_gettime)),
                        (k.F_NOTIFY, address(libc.eventfd_write)),
                        (k.H_SUB, counters.ctypes.data), (k.H_MUTEX, mutex.ctypes.data),
                        (k.H_EVENTFD, efd), (k.H_TIMESPEC, timespec.ctypes.data),
                        (k.H_INFO, info.ctypes.data), (k.R_SLOTS, ctypes.addressof(slots)),
                        (k.R_CAP, ring), (k.R_TAGS, tags.ctypes.data),
                        (k.R_RECEIVED, received.ctypes.data)):
        T[word] = value
    return T


def test_no_message_is_left_untaken():
    """600 000 messages from 3 threads, a consumer locking between them: none left untaken."""
    libc = ctypes.CDLL(None)
    lock = int(ctypes.cast(libc.pthread_mutex_lock, ctypes.c_void_p).value)
    sched_yield = int(ctypes.cast(libc.sched_yield, ctypes.c_void_p).value)
    counters, keep = np.zeros(5, np.uint64), []
    T = _table(counters, keep)
    producers, each = 3, 200_000
    _produce(T, counters, 1, sched_yield)              # compile both before the threads start
    counters[DONE] = 1
    _consume(T, counters, lock)
    counters[:] = 0
    consumer = threading.Thread(target=_consume, args=(T, counters, lock))
    threads = [threading.Thread(target=_produce, args=(T, counters, each, sched_yield))
               for _ in range(producers)]
    consumer.start()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    counters[DONE] = 1
    consumer.join()
    os.close(keep[-1])
    print(f'{int(counters[PRODUCED])} messages pumped, {int(counters[ROUNDS])} rounds of the '
          'consumer holding the mutex')
    assert counters[STALLED] == 0, (f'{int(counters[STALLED])} producers waited '
                                    f'{STALL_NS / 1e9:g} s for a message nobody took')
    assert counters[TAKEN] == counters[PRODUCED] == producers * each
    assert T[k.C_TAKE_ERRORS] == 0


@cfunc(types.int32(types.uint64, types.uint64, types.uint64, types.uint64))
def _broken_take(subscription, slot, info, allocator):
    """Answer RCL_RET_ERROR (1), as rcl_take does on a failure: no message, nor "none waiting"."""
    return 1


def test_a_take_error_is_counted_and_takes_nothing():
    counters, keep = np.zeros(5, np.uint64), []
    T = _table(counters, keep)
    T[k.F_TAKE] = _broken_take.address
    for _ in range(3):
        k.pump(T)
    os.close(keep[-1])
    assert int(T[k.C_TAKE_ERRORS]) == 3
    assert int(T[k.R_HEAD]) == int(T[k.C_TAKEN]) == 0


def test_rcl_is_the_library_rclpy_runs_on():
    """The bound rcl_take lies in the librcl this process mapped for rclpy, found by address."""
    import rclpy  # noqa: F401 - what maps it
    from invdyn_ros.node import rcl_ffi
    take = rcl_ffi.bind().addr['take']
    files = set()
    for line in open('/proc/self/maps', encoding='utf-8'):
        fields = line.split()
        low, high = (int(x, 16) for x in fields[0].split('-'))
        if low <= take < high and len(fields) > 5:
            files.add(os.path.basename(fields[5]))
    assert files and all(f.startswith('librcl.so') for f in files), files


def test_each_table_word_has_one_name():
    """
    Name every index below TABLE_SIZE once.

    A name listed twice silently takes the later index (seen: an array of n values under the
    RNEA's (nb, 6) scratch, a corrupted heap).
    """
    import re
    words = {name: value for name, value in vars(k).items()
             if re.fullmatch(r'[FHRCXE]_[A-Z0-9_]+', name) and isinstance(value, int)}
    assert sorted(words.values()) == list(range(k.TABLE_SIZE)), sorted(
        name for name in words if list(words.values()).count(words[name]) > 1)
