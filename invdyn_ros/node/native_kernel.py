# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiled joint-state callback: rcl calls it on the DDS thread for each new message.

:data:`on_joint_states` is a numba ``cfunc`` registered with
``rcl_subscription_set_on_new_message_callback``. It holds one table (uint64 words, the indices
below): rcl/libc function addresses, handles, a ring of taken messages, counters and the *fast
context* Python writes (:mod:`invdyn_ros.node.native_path`). For each message it takes the CDR
bytes; if the context is on, nothing is waiting in the ring and the message matches the
context's layout byte for byte (length and structural spans, as ``cdr.Layout.matches``), it
gathers θ, θ̇, runs the same compiled RNEA (and joint terms) as ``RobotModel.inverse_dynamics``,
writes the answer into its own template (stamp and efforts) and publishes the bytes. Anything
else — another layout, NaN/inf, an overflow, a wrench that must be re-expressed — goes to the
ring untouched, and Python answers or refuses it exactly as before, in arrival order. All of it
runs under a pthread mutex that Python takes to change the context, so a message sees one
context whole (old model or new, never a mix); the callback only ever *tries* the mutex
(:func:`pump`). Nothing here allocates or touches the GIL.

Units as ``inverse_dynamics``: θ [rad | m], θ̇ [rad/s | m/s], θ̈ [rad/s² | m/s²], τ [N m | N];
times are CLOCK_MONOTONIC nanoseconds (Python's time.monotonic).
"""
from invdyn_ros.core.kernels.dynamics import _rnea_body
from invdyn_ros.core.kernels.joint_terms import add_one
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic
import numpy as np

# ---------------------------------------------------------------- the table's words
(F_TAKE, F_PUBLISH, F_TRYLOCK, F_UNLOCK, F_CLOCK, F_MEMCPY, F_NOTIFY,
 H_SUB, H_PUB, H_CMD, H_MUTEX, H_EVENTFD, H_TIMESPEC,
 R_SLOTS, R_CAP, R_HEAD, R_TAIL, R_BLOCKED, R_PENDING,
 C_TAKEN, C_ANSWERED, C_LAST_NS, C_PUBLISH_FAILED,
 X_ON, X_SIZE, X_EXPECT, X_SPANS, X_NSPANS,
 X_POS, X_NPOS, X_VEL, X_NVEL, X_TAKE, X_N, X_INPOS, X_INVEL,
 X_Q, X_V, X_TAU, X_AZERO, X_WZERO,
 X_FB, X_NB, X_FBW, X_CTX, X_NCTX, X_JT, X_JTW,
 X_R, X_P, X_VS, X_VD, X_F, X_PS,
 X_A, X_A_UNTIL, X_W, X_W_MODE, X_W_UNTIL,
 X_OUT, X_OUTIDX, X_NOUT, X_OUTBUF, X_OUTLEN, X_OUTOFF, X_OUTMSG,
 X_CMDBUF, X_CMDOFF, X_CMDMSG,
 TABLE_SIZE) = range(70)
SLOT_BYTES = 64
"""sizeof(rcutils_uint8_array_t): the ring's slots, each rcl_take'n into directly."""
W_NONE, W_TIP, W_PYTHON = 0, 1, 2
"""X_W_MODE: no held wrench; one in tip_link until X_W_UNTIL; one Python must re-express."""
CLOCK_MONOTONIC = 1
_ZERO = np.uint64(0)


# ---------------------------------------------------------------- pointers and calls
def _pointer_to(dtype):
    @intrinsic
    def as_pointer(typingctx, addr):
        sig = types.CPointer(dtype)(addr)

        def codegen(context, builder, signature, args):
            target = context.get_value_type(signature.return_type)
            if isinstance(signature.args[0], (types.RawPointer, types.CPointer)):
                return builder.bitcast(args[0], target)
            return builder.inttoptr(args[0], target)
        return sig, codegen
    return as_pointer


_f64 = _pointer_to(types.float64)
_i64 = _pointer_to(types.int64)
_u64 = _pointer_to(types.uint64)
_u8 = _pointer_to(types.uint8)


def _indirect(context, builder, signature, llargs):
    """Call the function at address llargs[0] with the other (uint64) words; answer its int."""
    word = ir.IntType(64)
    fnty = ir.FunctionType(ir.IntType(32), [word] * (len(llargs) - 1))
    return builder.call(builder.inttoptr(llargs[0], fnty.as_pointer()), list(llargs[1:]))


@intrinsic
def _call1(typingctx, fn, a):
    return types.int32(types.uint64, types.uint64), _indirect


@intrinsic
def _call2(typingctx, fn, a, b):
    return types.int32(types.uint64, types.uint64, types.uint64), _indirect


@intrinsic
def _call3(typingctx, fn, a, b, c):
    return types.int32(*([types.uint64] * 4)), _indirect


@intrinsic
def _call4(typingctx, fn, a, b, c, d):
    return types.int32(*([types.uint64] * 5)), _indirect


@njit(cache=True)
def _n(word):
    return np.int64(word)


@njit(cache=True)
def _now(T) -> np.uint64:
    _call2(T[F_CLOCK], np.uint64(CLOCK_MONOTONIC), T[H_TIMESPEC])
    ts = carray(_i64(T[H_TIMESPEC]), (2,))
    return np.uint64(ts[0] * 1_000_000_000 + ts[1])


@njit(cache=True)
def _gather(T, src_word, offset_word, count_word, take, out, buf) -> None:
    count = _n(T[count_word])
    _call3(T[F_MEMCPY], T[src_word], buf + T[offset_word], np.uint64(8 * count))
    values = carray(_f64(T[src_word]), (count,))
    for k in range(out.shape[0]):
        out[k] = values[take[k]]


@njit(cache=True)
def _answer(T, slot, now) -> bool:
    """Answer the message in ``slot`` on the fast context; False: it is Python's to handle."""
    message = carray(_u64(slot), (2,))     # buffer, buffer_length
    buf, size = message[0], _n(message[1])
    if size != _n(T[X_SIZE]):
        return False
    got = carray(_u8(buf), (size,))
    expect = carray(_u8(T[X_EXPECT]), (size,))
    spans = carray(_i64(T[X_SPANS]), (_n(T[X_NSPANS]), 2))
    for s in range(spans.shape[0]):
        for i in range(spans[s, 0], spans[s, 1]):
            if got[i] != expect[i]:
                return False
    n = _n(T[X_N])
    take = carray(_i64(T[X_TAKE]), (n,))
    q = carray(_f64(T[X_Q]), (n,))
    v = carray(_f64(T[X_V]), (n,))
    _gather(T, X_INPOS, X_POS, X_NPOS, take, q, buf)
    if T[X_NVEL] > 0:
        _gather(T, X_INVEL, X_VEL, X_NVEL, take, v, buf)
    else:
        v[:] = 0.0
    for k in range(n):
        if not (np.isfinite(q[k]) and np.isfinite(v[k])):
            return False   # Python refuses it, naming the joints
    a = carray(_f64(T[X_A] if now <= T[X_A_UNTIL] else T[X_AZERO]), (n,))
    mode = T[X_W_MODE]
    held = now <= T[X_W_UNTIL]
    if mode == W_PYTHON and held:
        return False
    w = carray(_f64(T[X_W] if (mode == W_TIP and held) else T[X_WZERO]), (6,))
    nb = _n(T[X_NB])
    fb = carray(_f64(T[X_FB]), (nb, _n(T[X_FBW])))
    ctx = carray(_f64(T[X_CTX]), (_n(T[X_NCTX]),))
    tau = carray(_f64(T[X_TAU]), (n,))
    _rnea_body(fb, ctx, q, v, a, w, tau, carray(_f64(T[X_R]), (nb, 3, 3)),
               carray(_f64(T[X_P]), (nb, 3)), carray(_f64(T[X_VS]), (nb, 6)),
               carray(_f64(T[X_VD]), (nb, 6)), carray(_f64(T[X_F]), (nb, 6)),
               carray(_f64(T[X_PS]), (6,)))
    if T[X_JT] != _ZERO:
        # Its answer is not used: compiled with fastmath, its finiteness test can fold to True
        # (numba 0.68: add_one answers True for an inf τ), so τ is checked below either way.
        add_one(carray(_f64(T[X_JT]), (n, _n(T[X_JTW]))), a, v, tau)
    for k in range(n):
        if not np.isfinite(tau[k]):
            return False   # Python refuses it as an overflow
    nout = _n(T[X_NOUT])
    out = carray(_f64(T[X_OUT]), (nout,))
    index = carray(_i64(T[X_OUTIDX]), (nout,))
    for k in range(nout):
        out[k] = tau[index[k]]
    answer = carray(_u8(T[X_OUTBUF]), (_n(T[X_OUTLEN]),))
    for i in range(4, 12):   # header.stamp: the input's (both little-endian)
        answer[i] = got[i]
    _call3(T[F_MEMCPY], T[X_OUTBUF] + T[X_OUTOFF], T[X_OUT], np.uint64(8 * nout))
    if _call3(T[F_PUBLISH], T[H_PUB], T[X_OUTMSG], _ZERO) != 0:
        T[C_PUBLISH_FAILED] += np.uint64(1)
    if T[X_CMDMSG] != _ZERO:
        _call3(T[F_MEMCPY], T[X_CMDBUF] + T[X_CMDOFF], T[X_OUT], np.uint64(8 * nout))
        if _call3(T[F_PUBLISH], T[H_CMD], T[X_CMDMSG], _ZERO) != 0:
            T[C_PUBLISH_FAILED] += np.uint64(1)
    T[C_ANSWERED] += np.uint64(1)
    return True


@njit(cache=True)
def _take_all(T) -> bool:
    """Take every waiting message (the mutex held); answer whether Python has some to do."""
    wake = False
    cap = T[R_CAP]
    while True:
        head, tail = T[R_HEAD], T[R_TAIL]
        if head - tail >= cap:
            T[R_BLOCKED] = np.uint64(1)   # left in rcl's queue until Python catches up
            break
        slot = T[R_SLOTS] + (head % cap) * np.uint64(SLOT_BYTES)
        if _call4(T[F_TAKE], T[H_SUB], slot, _ZERO, _ZERO) != 0:
            break
        now = _now(T)
        T[C_TAKEN] += np.uint64(1)
        T[C_LAST_NS] = now
        if T[X_ON] == _ZERO or head != tail or not _answer(T, slot, now):
            T[R_HEAD] = head + np.uint64(1)
            wake = True
    return wake


@njit(cache=True)
def pump(T) -> None:
    """
    Take and answer what waits, or leave it to whoever holds the mutex now.

    Never blocks: the caller may be a thread that holds the GIL (a publisher in this process
    delivers to this subscription in its own publish call) while a Python thread holding the
    mutex waits for the GIL. R_PENDING, set before each try, makes the holder (this callback
    on another thread, or Python: ``native_path._Mutex``) take again after it unlocks.
    """
    T[R_PENDING] = np.uint64(1)
    wake = False
    while _call1(T[F_TRYLOCK], T[H_MUTEX]) == 0:
        T[R_PENDING] = _ZERO
        wake = _take_all(T) or wake
        _call1(T[F_UNLOCK], T[H_MUTEX])
        if T[R_PENDING] == _ZERO:
            break
    if wake:
        _call2(T[F_NOTIFY], T[H_EVENTFD], np.uint64(1))


@cfunc(types.void(types.voidptr, types.uintp), cache=True)
def on_joint_states(user_data, count):
    """rcl_event_callback_t: ``user_data`` is the table's address."""
    pump(carray(_u64(user_data), (TABLE_SIZE,)))
