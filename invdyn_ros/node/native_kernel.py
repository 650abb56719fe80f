# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiled joint-state callback: rcl calls it on the DDS thread for each new message.

:data:`on_joint_states` is a numba ``cfunc`` registered with
``rcl_subscription_set_on_new_message_callback``. It holds one table (uint64 words, the indices
below): rcl/libc function addresses, handles, a ring of taken messages, counters and the *fast
context* Python writes (:mod:`invdyn_ros.node.native_path`). For each message it takes the CDR
bytes; if the context is on, nothing is waiting in the ring and the message matches the
context's layout byte for byte (length and structural spans, as ``cdr.Layout.matches``), it
gathers θ, θ̇ (with a held trajectory: samples it at the state's stamp; with a held wrench in
another link's frame: re-expresses it at θ), runs the same compiled RNEA (and joint terms) as
``RobotModel.inverse_dynamics``, writes the answer into its own template (stamp and efforts)
and publishes the bytes. Anything else — another layout, NaN/inf, an overflow — goes to the
ring untouched, and Python answers or refuses it as it would any other, in arrival order. All
of it runs under a pthread mutex that Python takes to change the context, so a message sees one
context whole (old model or new, never a mix); the callback only ever *tries* the mutex
(:func:`pump`). Nothing here allocates or touches the GIL. The compiled functions it shares
with the Python path (the RNEA, the joint terms, the trajectory sample, the wrench
re-expression, the observer) are core kernels, called by both.

Units as ``inverse_dynamics``: θ [rad | m], θ̇ [rad/s | m/s], θ̈ [rad/s² | m/s²], τ [N m | N];
times are CLOCK_MONOTONIC nanoseconds (Python's time.monotonic).
"""
from invdyn_ros.core.kernels.coriolis import OK
from invdyn_ros.core.kernels.dynamics import _rnea_body, wrench_to_tip_one
from invdyn_ros.core.kernels.joint_terms import add_one
from invdyn_ros.core.kernels.momentum import observer_into
from invdyn_ros.core.kernels.sampling import sample_trajectory
from invdyn_ros.core.kernels.wrench import wrench_into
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
 X_Q, X_V, X_TAU, X_ZEROS, X_WZERO,
 X_FB, X_NB, X_FBW, X_CTX, X_NCTX, X_JT, X_JTW,
 X_R, X_P, X_VS, X_VD, X_F, X_PS,
 X_A, X_A_UNTIL, X_W, X_W_MODE, X_W_UNTIL,
 X_OUT, X_OUTIDX, X_NOUT, X_OUTBUF, X_OUTLEN, X_OUTOFF, X_OUTMSG,
 X_CMDBUF, X_CMDOFF, X_CMDMSG,
 # the momentum observer, on the same configuration and layout
 X_OBS, X_EFF, X_NEFF, X_INEFF, X_TAUM,
 X_CB, X_NCB, X_CBW, X_GRAV, X_OJT, X_OJTN, X_OJTW, X_GAIN, X_MEM, X_CLOCK, X_RESET_NS,
 X_LISTEN_R, X_LISTEN_F, H_RPUB, H_WPUB,
 X_ROUT, X_RBUF, X_RLEN, X_ROFF, X_RMSG,
 X_TIPB, X_TBT, X_FW, X_WBUF, X_WLEN, X_WOFF, X_WMSG, X_OPAR,
 X_MON, X_LIMIT, X_HOLD, X_ACTIVE, X_ANY,
 E_STAMP, E_MASK, E_R, E_CAP, E_HEAD, E_TAIL,
 C_OBSERVED, C_OBS_RESTARTS, C_OBS_FAILED, C_EVENTS_LOST,
 X_ORW, X_OPW, X_OS, X_OV, X_ODS, X_OHC, X_OCC, X_OJ, X_OA, X_OU,
 # joints outside `joints` that the message names: held for later partial messages
 X_NREC, X_REC, X_HOLDQ, X_HOLDV, X_HOLDT,
 # the other inputs (desired_accelerations, tip_wrench, gravity): taken into the ring, tagged
 R_TAGS, H_IN1, H_IN2, H_IN3, C_QUEUED,
 # rmw's received_timestamp of each ring slot's message, read from the take's message info
 R_RECEIVED, H_INFO,
 # effort limits (EffortLimits): the limits (0: off), clamp or count only, the per-joint counts
 X_ELIM, X_ECLAMP, X_ECOUNT,
 # rcl_take's answers other than a message or "none waiting"
 C_TAKE_ERRORS,
 # feedforward_terms: which of θ̇, θ̈_d and F_tip the RNEA is given (terms.RNEA_* bits)
 X_TERMS,
 # a held trajectory (inputs.TrajectoryInput's arrays, sampled at each state's stamp): on,
 # t, its K points, qva, ends, dst, its m joints, start and stale stamps [ns], whether θ, θ̇
 # and the friction velocity are the desired ones (inputs.desired_use); q_d, v_d scratch
 X_TRAJ, X_TT, X_TK, X_TQVA, X_TENDS, X_TDST, X_TM, X_TSTART, X_TSTALE, X_TSTATE, X_TFRIC,
 X_QDES, X_VDES,
 # a held wrench in another link's frame, re-expressed in tip_link at each state's θ: the
 # frame's and the tip's (body, T_body_link), the poses' scratch, the wrench in tip_link
 X_WFBODY, X_WFRAME, X_WTBODY, X_WTIP, X_WPOSES, X_WPAIR, X_WATTIP,
 # which message values are which model joints (dst ← src: every model joint for a full
 # message), the joints a partial one lacks (filled from the hold if seen within
 # joint_state_hold [s], a float64) and the message index of each joint it holds (X_REC)
 X_NDST, X_DST, X_SRC, X_NFILL, X_FILL, X_RECSRC, X_HOLDLIMIT,
 TABLE_SIZE) = range(172)
SLOT_BYTES = 64
"""sizeof(rcutils_uint8_array_t): the ring's slots, each rcl_take'n into directly."""
RNEA_VELOCITY, RNEA_ACCELERATION, RNEA_WRENCH = np.uint64(1), np.uint64(2), np.uint64(4)
"""X_TERMS' bits, those of invdyn_ros.live.terms (checked at start by native_path)."""
W_NONE, W_TIP, W_FRAME = 0, 1, 2
"""X_W_MODE: no held wrench; one in tip_link until X_W_UNTIL; one in another link's frame."""
CLOCK_REALTIME, CLOCK_MONOTONIC = 0, 1
RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401
"""rcl_take's answer when no message waits (any other non-zero one counts in C_TAKE_ERRORS)."""
TAG_JOINT_STATES = 0
"""R_TAGS: a slot's topic, 0 for joint_states, k for the input subscription H_INk."""
_ZERO = np.uint64(0)
_ONE = np.uint64(1)
_F_M = np.array([3, 4, 5, 0, 1, 2], np.int64)
"""WrenchStamped's (force, torque) from invdyn_ros's (m, f): the indices into F."""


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


# ---------------------------------------------------------------- words shared unlocked
# R_PENDING is the one word both sides touch outside the mutex. Each side writes its own word
# first and reads the other's after (the waker: R_PENDING, then the mutex's lock word in
# trylock; the holder: the lock word in unlock, then R_PENDING): the store-buffering pattern.
# Neither pthread_mutex_trylock nor _unlock promises a full barrier (on aarch64 a failed
# trylock orders nothing), so a seq_cst fence sits between each side's store and its load,
# and R_PENDING itself is read and written with atomic seq_cst accesses.
@intrinsic
def _fence(typingctx):
    def codegen(context, builder, signature, args):
        builder.fence('seq_cst')
        return context.get_dummy_value()
    return types.void(), codegen


def _word_pointer(context, builder, signature, args):
    table = context.make_array(signature.args[0])(context, builder, args[0])
    return builder.gep(table.data, [args[1]])


@intrinsic
def _load_shared(typingctx, table, word):
    def codegen(context, builder, signature, args):
        return builder.load_atomic(_word_pointer(context, builder, signature, args), 'seq_cst',
                                   8)
    return types.uint64(table, word), codegen


@intrinsic
def _store_shared(typingctx, table, word, value):
    def codegen(context, builder, signature, args):
        builder.store_atomic(args[2], _word_pointer(context, builder, signature, args),
                             'seq_cst', 8)
        return context.get_dummy_value()
    return types.void(table, word, types.uint64), codegen


@njit(cache=True)
def _n(word):
    return np.int64(word)


@njit(cache=True)
def _clock_ns(T, clock) -> np.int64:
    _call2(T[F_CLOCK], np.uint64(clock), T[H_TIMESPEC])
    ts = carray(_i64(T[H_TIMESPEC]), (2,))
    return ts[0] * 1_000_000_000 + ts[1]


@njit(cache=True)
def _now(T) -> np.uint64:
    return np.uint64(_clock_ns(T, CLOCK_MONOTONIC))


@njit(cache=True)
def _values(T, src_word, offset_word, count_word, buf):
    """Copy a float64 array of the message into its aligned scratch; return the scratch."""
    count = _n(T[count_word])
    _call3(T[F_MEMCPY], T[src_word], buf + T[offset_word], np.uint64(8 * count))
    return carray(_f64(T[src_word]), (count,))


@njit(cache=True)
def _gather(T, src_word, offset_word, count_word, take, out, buf) -> None:
    values = _values(T, src_word, offset_word, count_word, buf)
    for k in range(out.shape[0]):
        out[k] = values[take[k]]


@njit(cache=True)
def _state(T, buf, now, q, v) -> bool:
    """
    Read θ, θ̇ of every model joint from the message (or the hold); False: Python's to handle.

    JointHold.record's and inputs.fill_partial's rules, on their arrays (receipt time [s]): the
    model joints outside ``joints`` it names are held; those a partial message lacks are taken
    from the hold, unless one was not seen within joint_state_hold (Python refuses it).
    """
    n = q.shape[0]
    positions = _values(T, X_INPOS, X_POS, X_NPOS, buf)
    nvel = _n(T[X_NVEL])
    velocities = _values(T, X_INVEL, X_VEL, X_NVEL, buf)
    ndst = _n(T[X_NDST])
    dst, src = carray(_i64(T[X_DST]), (ndst,)), carray(_i64(T[X_SRC]), (ndst,))
    for i in range(ndst):
        q[dst[i]] = positions[src[i]]
        v[dst[i]] = velocities[src[i]] if nvel else 0.0
    nrec, nfill = _n(T[X_NREC]), _n(T[X_NFILL])
    if nrec == 0 and nfill == 0:
        return True
    hold_q = carray(_f64(T[X_HOLDQ]), (n,))
    hold_v = carray(_f64(T[X_HOLDV]), (n,))
    hold_t = carray(_f64(T[X_HOLDT]), (n,))
    seconds = now * 1e-9
    rec, rec_src = carray(_i64(T[X_REC]), (nrec,)), carray(_i64(T[X_RECSRC]), (nrec,))
    for i in range(nrec):
        j, k = rec[i], rec_src[i]
        hold_q[j], hold_v[j], hold_t[j] = positions[k], velocities[k] if nvel else 0.0, seconds
    limit = carray(_f64(T[X_HOLDLIMIT]), (1,))[0]
    fill = carray(_i64(T[X_FILL]), (nfill,))
    for i in range(nfill):
        j = fill[i]
        if not seconds - hold_t[j] <= limit:
            return False   # Python refuses it, naming the joints not seen
        q[j], v[j] = hold_q[j], hold_v[j]
    return True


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
    q = carray(_f64(T[X_Q]), (n,))
    v = carray(_f64(T[X_V]), (n,))
    if not _state(T, buf, now, q, v):
        return False
    for k in range(n):
        if not (np.isfinite(q[k]) and np.isfinite(v[k])):
            return False   # Python refuses it, naming the joints
    observe = T[X_OBS] != _ZERO
    if observe:   # a message naming every model joint (native_context: the observer's)
        tau_m = carray(_f64(T[X_TAUM]), (n,))
        _gather(T, X_INEFF, X_EFF, X_NEFF, carray(_i64(T[X_TAKE]), (n,)), tau_m, buf)
        for k in range(n):
            if not np.isfinite(tau_m[k]):
                return False   # Python answers it and reports the effort
    # The terms left out of feedforward_terms are zeros into the RNEA (live.terms.Terms).
    terms = T[X_TERMS]
    zeros = carray(_f64(T[X_ZEROS]), (n,))
    q_used, v_used, v_friction = q, v, v
    if T[X_TRAJ] != _ZERO:   # TorquePath._sampled's rules
        a = carray(_f64(T[X_A]), (n,))
        q_d, v_d = carray(_f64(T[X_QDES]), (n,)), carray(_f64(T[X_VDES]), (n,))
        q_d[:] = q
        v_d[:] = v
        state, friction = T[X_TSTATE] != _ZERO, T[X_TFRIC] != _ZERO
        if not _sample(T, got, state or friction, a, q_d, v_d):
            a = zeros
        if state:
            q_used, v_used = q_d, v_d
        if friction:
            v_friction = v_d
    else:
        a = carray(_f64(T[X_A]), (n,)) if now <= T[X_A_UNTIL] else zeros
    if (terms & RNEA_ACCELERATION) == _ZERO:
        a_rnea = zeros
    else:
        a_rnea = a
    nb = _n(T[X_NB])
    fb = carray(_f64(T[X_FB]), (nb, _n(T[X_FBW])))
    mode = T[X_W_MODE]
    w = carray(_f64(T[X_WZERO]), (6,))
    if mode != W_NONE and now <= T[X_W_UNTIL]:
        w = carray(_f64(T[X_W]), (6,))
        if mode == W_FRAME:   # TorquePath._wrench_at_tip: at the θ the torques use
            at_tip = carray(_f64(T[X_WATTIP]), (6,))
            wrench_to_tip_one(fb, q_used, _n(T[X_WFBODY]), carray(_f64(T[X_WFRAME]), (4, 4)),
                              _n(T[X_WTBODY]), carray(_f64(T[X_WTIP]), (4, 4)), w,
                              carray(_f64(T[X_R]), (nb, 3, 3)), carray(_f64(T[X_P]), (nb, 3)),
                              carray(_f64(T[X_WPOSES]), (nb, 4, 4)),
                              carray(_f64(T[X_WPAIR]), (2, 4, 4)), at_tip)
            for k in range(6):
                if not np.isfinite(at_tip[k]):
                    return False   # Python refuses it, naming the wrench
            w = at_tip
        if (terms & RNEA_WRENCH) == _ZERO:
            w = carray(_f64(T[X_WZERO]), (6,))
    v_rnea = v_used if (terms & RNEA_VELOCITY) != _ZERO else zeros
    ctx = carray(_f64(T[X_CTX]), (_n(T[X_NCTX]),))
    tau = carray(_f64(T[X_TAU]), (n,))
    _rnea_body(fb, ctx, q_used, v_rnea, a_rnea, w, tau, carray(_f64(T[X_R]), (nb, 3, 3)),
               carray(_f64(T[X_P]), (nb, 3)), carray(_f64(T[X_VS]), (nb, 6)),
               carray(_f64(T[X_VD]), (nb, 6)), carray(_f64(T[X_F]), (nb, 6)),
               carray(_f64(T[X_PS]), (6,)))
    if T[X_JT] != _ZERO:
        # Its answer is not needed: the loop below checks all of τ, the RNEA's part included.
        add_one(carray(_f64(T[X_JT]), (n, _n(T[X_JTW]))), a_rnea, v_friction, tau)
    for k in range(n):
        if not np.isfinite(tau[k]):
            return False   # Python refuses it as an overflow
    if T[X_ELIM] != _ZERO:
        _limit_efforts(T, tau)
    nout = _n(T[X_NOUT])
    _publish_values(T, got, tau, carray(_i64(T[X_OUTIDX]), (nout,)), X_OUT, X_OUTBUF, X_OUTLEN,
                    X_OUTOFF, X_OUTMSG, H_PUB)
    if T[X_CMDMSG] != _ZERO:   # the same values, already in X_OUT
        _call3(T[F_MEMCPY], T[X_CMDBUF] + T[X_CMDOFF], T[X_OUT], np.uint64(8 * nout))
        if _call3(T[F_PUBLISH], T[H_CMD], T[X_CMDMSG], _ZERO) != 0:
            T[C_PUBLISH_FAILED] += np.uint64(1)
    T[C_ANSWERED] += np.uint64(1)
    if observe:
        _observe(T, got, q, v, tau_m)
    return True


@njit(cache=True)
def _sample(T, got, state, a, q, v) -> bool:
    """Sample the held trajectory at the state's stamp (a zero stamp: now, as ROS stamps)."""
    stamp = _stamp_ns(got)
    if stamp == 0:
        stamp = _clock_ns(T, CLOCK_REALTIME)
    m, k = _n(T[X_TM]), _n(T[X_TK])
    return sample_trajectory(
        carray(_f64(T[X_TT]), (k,)), carray(_f64(T[X_TQVA]), (k - 1, 6, 3 * m)),
        carray(_f64(T[X_TENDS]), (2, 3, m)), _n(T[X_TSTART]), _n(T[X_TSTALE]), stamp,
        carray(_i64(T[X_TDST]), (m,)), state, a, q, v)


@njit(cache=True)
def _limit_efforts(T, tau) -> None:
    """EffortLimits.apply's rules on its arrays: count each |τ_j| over limit_j; clamp it."""
    n = tau.shape[0]
    limit = carray(_f64(T[X_ELIM]), (n,))
    count = carray(_i64(T[X_ECOUNT]), (n,))
    clamp = T[X_ECLAMP] != _ZERO
    for k in range(n):
        if abs(tau[k]) > limit[k]:
            count[k] += 1
            if clamp:
                tau[k] = limit[k] if tau[k] > 0.0 else -limit[k]


@njit(cache=True)
def _stamp_ns(got) -> np.int64:
    sec = np.int64(got[4]) | (np.int64(got[5]) << 8) | (np.int64(got[6]) << 16) | (
        np.int64(got[7]) << 24)
    if sec >= np.int64(1) << 31:   # int32
        sec -= np.int64(1) << 32
    nsec = np.int64(got[8]) | (np.int64(got[9]) << 8) | (np.int64(got[10]) << 16) | (
        np.int64(got[11]) << 24)
    return sec * 1_000_000_000 + nsec


@njit(cache=True)
def _publish_values(T, got, values, index, out_word, buf_word, len_word, off_word, msg_word,
                    pub_word) -> None:
    """Publish a template with the input's stamp and values[index] (out_word: the scratch)."""
    nout = index.shape[0]
    out = carray(_f64(T[out_word]), (nout,))
    for k in range(nout):
        out[k] = values[index[k]]
    answer = carray(_u8(T[buf_word]), (_n(T[len_word]),))
    for i in range(4, 12):   # header.stamp: the input's (both little-endian)
        answer[i] = got[i]
    _call3(T[F_MEMCPY], T[buf_word] + T[off_word], T[out_word], np.uint64(8 * nout))
    if _call3(T[F_PUBLISH], T[pub_word], T[msg_word], _ZERO) != 0:
        T[C_PUBLISH_FAILED] += _ONE


@njit(cache=True)
def _observe(T, got, q, v, tau_m) -> None:
    """
    Step the momentum observer (MomentumObserver.update's rules, on its own arrays).

    Then publish r and F to whoever listens, and queue collision onsets for Python
    (CollisionMonitor.update's rules, on the monitor's arrays).
    """
    n = q.shape[0]
    clock = carray(_i64(T[X_CLOCK]), (4,))     # last stamp, has one, ready, restarts
    mem = carray(_f64(T[X_MEM]), (5, n))
    stamp = _stamp_ns(got)
    if not (clock[1] != 0 and stamp == clock[0]):
        restart = clock[1] == 0 or stamp < clock[0] or np.uint64(stamp - clock[0]) > T[X_RESET_NS]
        dt = 0.0 if restart else (stamp - clock[0]) * 1e-9
        nb = _n(T[X_NCB])
        status = observer_into(
            carray(_f64(T[X_CB]), (nb, _n(T[X_CBW]))), carray(_f64(T[X_GRAV]), (3,)),
            carray(_f64(T[X_OJT]), (_n(T[X_OJTN]), _n(T[X_OJTW]))), q, v, tau_m, dt,
            carray(_f64(T[X_GAIN]), (n,)), mem, carray(_f64(T[X_ORW]), (nb, 3, 3)),
            carray(_f64(T[X_OPW]), (nb, 3)), carray(_f64(T[X_OS]), (nb, 6)),
            carray(_f64(T[X_OV]), (nb, 6)), carray(_f64(T[X_ODS]), (nb, 6)),
            carray(_f64(T[X_OHC]), (nb, 6)), carray(_f64(T[X_OCC]), (nb, 4)))
        if status != OK:
            T[C_OBS_FAILED] += _ONE
            return
        if restart and clock[1] != 0:
            clock[3] += 1
            T[C_OBS_RESTARTS] += _ONE
        clock[0], clock[1], clock[2] = stamp, 1, 0 if restart else 1
    T[C_OBSERVED] += _ONE
    monitor = T[X_MON] != _ZERO
    active = carray(_u8(T[X_ACTIVE]), (n,))
    any_active = carray(_u8(T[X_ANY]), (1,))
    if clock[2] == 0:   # (re)initialising: nothing to publish, collisions end
        if monitor:
            active[:] = 0
            any_active[0] = 0
        return
    r = mem[2]
    index = carray(_i64(T[X_OUTIDX]), (_n(T[X_NOUT]),))
    if T[X_LISTEN_R] != _ZERO:
        _publish_values(T, got, r, index, X_ROUT, X_RBUF, X_RLEN, X_ROFF, X_RMSG, H_RPUB)
    if T[H_WPUB] != _ZERO and T[X_LISTEN_F] != _ZERO:
        par = carray(_f64(T[X_OPAR]), (2,))   # damping, singular region
        F = carray(_f64(T[X_FW]), (6,))
        nb = _n(T[X_NCB])
        if wrench_into(carray(_f64(T[X_CB]), (nb, _n(T[X_CBW]))), q, _n(T[X_TIPB]),
                       carray(_f64(T[X_TBT]), (4, 4)), r, par[0], par[1], F,
                       carray(_f64(T[X_OJ]), (6, n)), carray(_f64(T[X_ORW]), (nb, 3, 3)),
                       carray(_f64(T[X_OPW]), (nb, 3)), carray(_f64(T[X_OA]), (6, 6)),
                       carray(_f64(T[X_OU]), (6, 6))) == OK:
            _publish_values(T, got, F, _F_M, X_ROUT, X_WBUF, X_WLEN, X_WOFF, X_WMSG, H_WPUB)
    if monitor:
        _monitor(T, stamp, r, active, any_active)


@njit(cache=True)
def _monitor(T, stamp, r, active, any_active) -> None:
    n = r.shape[0]
    limit = carray(_f64(T[X_LIMIT]), (n,))
    hold = carray(_f64(T[X_HOLD]), (n,))
    onset = False
    now_any = False
    cap = T[E_CAP]
    head = T[E_HEAD]
    room = head - T[E_TAIL] < cap
    slot = np.int64(head % cap) if cap else np.int64(0)
    mask = carray(_u8(T[E_MASK]), (_n(cap), n))
    values = carray(_f64(T[E_R]), (_n(cap), n))
    for j in range(n):
        mag = abs(r[j])
        now = mag > limit[j] or (any_active[0] != 0 and active[j] != 0 and mag >= hold[j])
        began = now and active[j] == 0
        if room:
            mask[slot, j] = 1 if began else 0
            values[slot, j] = r[j]
        onset = onset or began
        now_any = now_any or now
        active[j] = 1 if now else 0
    any_active[0] = 1 if now_any else 0
    if onset:
        if room:
            carray(_i64(T[E_STAMP]), (_n(cap),))[slot] = stamp
            T[E_HEAD] = head + _ONE
        else:
            T[C_EVENTS_LOST] += _ONE


@njit(cache=True)
def _took(T, ret) -> bool:
    """Say whether rcl_take answered a message; count an answer that is neither one nor none."""
    if ret == 0:
        return True
    if ret != RCL_RET_SUBSCRIPTION_TAKE_FAILED:
        T[C_TAKE_ERRORS] += _ONE
    return False


@njit(cache=True)
def _take_all(T) -> bool:
    """
    Take every waiting message (the mutex held); answer whether Python has some to do.

    The other inputs first, each into the ring (Python applies them), then the joint states: a
    joint state queues behind anything in the ring. Each slot keeps rmw's received time, and
    Python applies the waiting messages in the order they arrived, not the order taken: a
    state and the next state's acceleration, both waiting, are taken acceleration first.
    """
    wake = False
    cap = T[R_CAP]
    tags = carray(_u8(T[R_TAGS]), (_n(cap),))
    received = carray(_i64(T[R_RECEIVED]), (_n(cap),))
    info = carray(_i64(T[H_INFO]), (2,))    # source_timestamp, received_timestamp
    for tag in range(1, 4):
        sub = T[H_IN1 + tag - 1]
        if sub == _ZERO:
            continue
        while True:
            head, tail = T[R_HEAD], T[R_TAIL]
            if head - tail >= cap:
                T[R_BLOCKED] = _ONE
                return True
            slot = T[R_SLOTS] + (head % cap) * np.uint64(SLOT_BYTES)
            if not _took(T, _call4(T[F_TAKE], sub, slot, T[H_INFO], _ZERO)):
                break
            tags[head % cap] = tag
            received[head % cap] = info[1]
            T[R_HEAD] = head + _ONE
            wake = True
    while True:
        head, tail = T[R_HEAD], T[R_TAIL]
        if head - tail >= cap:
            T[R_BLOCKED] = np.uint64(1)   # left in rcl's queue until Python catches up
            break
        slot = T[R_SLOTS] + (head % cap) * np.uint64(SLOT_BYTES)
        if not _took(T, _call4(T[F_TAKE], T[H_SUB], slot, T[H_INFO], _ZERO)):
            break
        received[head % cap] = info[1]
        now = _now(T)
        T[C_TAKEN] += np.uint64(1)
        T[C_LAST_NS] = now
        events = T[E_HEAD]
        if T[X_ON] == _ZERO or head != tail or not _answer(T, slot, now):
            tags[head % cap] = TAG_JOINT_STATES
            T[R_HEAD] = head + np.uint64(1)
            T[C_QUEUED] += _ONE
            wake = True
        elif T[E_HEAD] != events:   # a collision onset: Python publishes the event
            wake = True
    return wake


@njit(cache=True)
def answer_waiting(T) -> np.int64:
    """
    Answer the joint state at the ring's tail on the fast context (the caller holds the mutex).

    Python calls it before it handles the ring's next message: a state that queued behind one
    Python answered (or refused) is the callback's again once the context covers it. Return 0:
    not answered, Python's to handle; 1: answered and taken off the ring; 2: that, and a
    collision onset waits to be published.
    """
    head, tail, cap = T[R_HEAD], T[R_TAIL], T[R_CAP]
    if head == tail or T[X_ON] == _ZERO:
        return 0
    if carray(_u8(T[R_TAGS]), (_n(cap),))[tail % cap] != TAG_JOINT_STATES:
        return 0
    events = T[E_HEAD]
    if not _answer(T, T[R_SLOTS] + (tail % cap) * np.uint64(SLOT_BYTES), _now(T)):
        return 0
    T[R_TAIL] = tail + _ONE
    T[C_QUEUED] -= _ONE   # counted as the callback's, not handed to Python
    return 2 if T[E_HEAD] != events else 1


@njit(cache=True)
def pump(T) -> None:
    """
    Take and answer what waits, or leave it to whoever holds the mutex now.

    Never blocks: the caller may be a thread that holds the GIL (a publisher in this process
    delivers to this subscription in its own publish call) while a Python thread holding the
    mutex waits for the GIL. R_PENDING, set before each try, makes the holder (this callback
    on another thread, or Python: ``native_path._Mutex``) take again after it unlocks.
    """
    _store_shared(T, R_PENDING, _ONE)
    _fence()
    wake = False
    while _call1(T[F_TRYLOCK], T[H_MUTEX]) == 0:
        _store_shared(T, R_PENDING, _ZERO)
        wake = _take_all(T) or wake
        _call1(T[F_UNLOCK], T[H_MUTEX])
        _fence()
        if _load_shared(T, R_PENDING) == _ZERO:
            break
    if wake:
        _call2(T[F_NOTIFY], T[H_EVENTFD], np.uint64(1))


@njit(cache=True)
def release(T, take: bool) -> None:
    """
    Unlock the mutex Python holds, then take what waits if ``take`` or a callback asked.

    A callback that found the mutex taken left its messages to the holder (R_PENDING): the
    holder's side of :func:`pump`'s hand-shake, with the same fence.
    """
    _call1(T[F_UNLOCK], T[H_MUTEX])
    _fence()
    if take or _load_shared(T, R_PENDING) != _ZERO:
        pump(T)


@cfunc(types.void(types.voidptr, types.uintp), cache=True)
def on_joint_states(user_data, count):
    """rcl_event_callback_t: ``user_data`` is the table's address."""
    pump(carray(_u64(user_data), (TABLE_SIZE,)))


@cfunc(types.void(types.voidptr, types.uintp), cache=True)
def unlock_for_python(user_data, take):
    """Python's unlock (ctypes, the GIL released): :func:`release` of the table at user_data."""
    release(carray(_u64(user_data), (TABLE_SIZE,)), take != 0)


@cfunc(types.int64(types.voidptr), cache=True)
def answer_for_python(user_data):
    """Python's :func:`answer_waiting` (ctypes, the mutex held) of the table at user_data."""
    return answer_waiting(carray(_u64(user_data), (TABLE_SIZE,)))
