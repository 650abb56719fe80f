# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The words of the native path's table that describe what to answer: its *fast context*.

:func:`build` turns the torque path's state (the configuration, the last plain layout, the held
inputs, the observer) into table words (addresses and sizes, indices of
:mod:`invdyn_ros.node.native_kernel`) and the arrays they point at, which the caller keeps alive
for as long as the words are in the table; None where the compiled callback must not answer
(a layout it cannot read, an observer not started). No rclpy here: ``native``
is the :class:`invdyn_ros.node.native_path.NativeJointStates` the words are for.
"""
from __future__ import annotations

import ctypes
import math
from typing import Any, Dict, Optional, Tuple

from invdyn_ros.live import inputs, observer as obs_mod
from invdyn_ros.node import rcl_ffi
import numpy as np

EVENTS = 64
"""Collision onsets the compiled path may queue before Python publishes them."""
_NS = 1_000_000_000


def _address(array: np.ndarray) -> int:
    return int(array.ctypes.data)


def _deadline(received: float, timeout: float) -> int:
    return max(0, int((received + timeout) * _NS))


def _borrowed(native: Any, keep: Dict[str, Any], name: str, template) -> Tuple[int, int, int]:
    """
    Copy a message template into ``keep`` as rcl's serialized message over it.

    Return (buffer address, its size [bytes], message address): the callback writes the stamp
    and values into the buffer and publishes the message.
    """
    data = np.frombuffer(bytes(template.buf), np.uint8).copy()
    message = rcl_ffi.SerializedMessage()
    native._rcl.borrowed(message, _address(data), data.size)
    keep[name + 'buf'], keep[name + 'msg'] = data, message
    return _address(data), data.size, ctypes.addressof(message)


def build(native: Any, cfg, answered) -> Tuple[Optional[Dict[int, int]], Dict[str, Any]]:
    """
    Return (words, arrays) answering ``answered``'s layout on ``cfg``, or (None, {}).

    ``answered`` is TorquePath.answered: (configuration, JointStateEntry, the message's bytes).
    """
    path, k = native._path, native._k
    if (cfg is None or answered is None or answered[0] is not cfg
            or cfg.terms is None):
        return None, {}
    entry = answered[1]
    layout = entry.layout
    if layout.order != '<' or not entry.answer:
        return None, {}
    fb, ctx, jt = cfg.terms.kernel_arrays
    n, nb = cfg.q.size, fb.shape[0]
    keep: Dict[str, Any] = {
        'expect': np.frombuffer(bytes(answered[2]), np.uint8).copy(),
        'spans': np.array([(a, b) for a, b, _ in layout.spans], np.int64).reshape(-1, 2),
        'take': np.ascontiguousarray(np.arange(n) if entry.take is None else entry.take,
                                     np.int64),
        'inpos': np.zeros(max(entry.position.count, 1)),
        'invel': np.zeros(max(entry.velocity.count, 1)),
        'q': np.zeros(n), 'v': np.zeros(n), 'tau': np.zeros(n), 'zeros': np.zeros(n),
        'wzero': np.zeros(6), 'a': np.zeros(n), 'w': np.zeros(6),
        'R': np.zeros((nb, 3, 3)), 'p': np.zeros((nb, 3)), 'Vs': np.zeros((nb, 6)),
        'Vd': np.zeros((nb, 6)), 'F': np.zeros((nb, 6)), 'Ps': np.zeros(6),
        'qd': np.zeros(n), 'vd': np.zeros(n), 'wposes': np.zeros((nb, 4, 4)),
        'wpair': np.zeros((2, 4, 4)), 'wattip': np.zeros(6),
        'fb': fb, 'ctx': ctx, 'jt': jt,
        'outidx': np.ascontiguousarray(cfg.out_index, np.int64),
        'out': np.zeros(len(cfg.joints)),
    }
    words = {
        k.X_SIZE: layout.size, k.X_EXPECT: _address(keep['expect']),
        k.X_SPANS: _address(keep['spans']), k.X_NSPANS: keep['spans'].shape[0],
        k.X_POS: entry.position.offset, k.X_NPOS: entry.position.count,
        k.X_VEL: entry.velocity.offset, k.X_NVEL: entry.velocity.count,
        k.X_TAKE: _address(keep['take']), k.X_N: n,
        k.X_FB: _address(fb), k.X_NB: nb, k.X_FBW: fb.shape[1], k.X_CTX: _address(ctx),
        k.X_NCTX: ctx.size, k.X_JT: 0 if jt is None else _address(jt),
        k.X_JTW: 0 if jt is None else jt.shape[1],
        k.X_OUTIDX: _address(keep['outidx']), k.X_NOUT: len(cfg.joints),
        k.X_OUT: _address(keep['out']),
        k.X_A_UNTIL: 0, k.X_W_MODE: k.W_NONE, k.X_W_UNTIL: 0,
        k.X_TERMS: cfg.terms.rnea_inputs,
        k.X_ELIM: 0 if cfg.limits is None else _address(cfg.limits.limit),
        k.X_ECLAMP: int(cfg.limits is not None and cfg.limits.clamp),
        k.X_ECOUNT: 0 if cfg.limits is None else _address(cfg.limits.exceeded),
    }
    for name, word in (('inpos', k.X_INPOS), ('invel', k.X_INVEL), ('q', k.X_Q),
                       ('v', k.X_V), ('tau', k.X_TAU), ('zeros', k.X_ZEROS),
                       ('wzero', k.X_WZERO), ('a', k.X_A), ('w', k.X_W), ('R', k.X_R),
                       ('p', k.X_P), ('Vs', k.X_VS), ('Vd', k.X_VD), ('F', k.X_F),
                       ('Ps', k.X_PS), ('qd', k.X_QDES), ('vd', k.X_VDES),
                       ('wposes', k.X_WPOSES), ('wpair', k.X_WPAIR), ('wattip', k.X_WATTIP)):
        words[word] = _address(keep[name])
    keep['cfg'] = cfg
    # Which values are which model joints: a full message names all (take), a partial one
    # some (dst ← src) and the others come from the hold (fill).
    if entry.take is None:
        dst, src, record_src = entry.dst, entry.src, entry.record_src
    else:
        dst, src, record_src = np.arange(n), entry.take, entry.take[entry.record]
    for name, values in (('dst', dst), ('src', src), ('fill', entry.fill),
                         ('rec', entry.record), ('recsrc', record_src)):
        keep[name] = np.ascontiguousarray(values, np.int64)
    keep['holdlimit'] = np.array([cfg.settings.joint_state_hold])
    words.update({k.X_NDST: dst.size, k.X_DST: _address(keep['dst']),
                  k.X_SRC: _address(keep['src']), k.X_NFILL: entry.fill.size,
                  k.X_FILL: _address(keep['fill']), k.X_NREC: entry.record.size,
                  k.X_REC: _address(keep['rec']), k.X_RECSRC: _address(keep['recsrc']),
                  k.X_HOLDLIMIT: _address(keep['holdlimit'])})
    if entry.record.size or entry.fill.size:
        hold = path._held(cfg)   # the torque path's JointHold, written by either path
        keep['hold'] = hold
        words.update({k.X_HOLDQ: _address(hold.q), k.X_HOLDV: _address(hold.v),
                      k.X_HOLDT: _address(hold.t)})
    words.update(held_inputs(native, keep))
    for name, template, buf_word, off_word, msg_word in (
            ('out', cfg.torques, k.X_OUTBUF, k.X_OUTOFF, k.X_OUTMSG),
            ('cmd', cfg.command, k.X_CMDBUF, k.X_CMDOFF, k.X_CMDMSG)):
        if template is None:
            words[msg_word] = 0
            continue
        words[buf_word], size, words[msg_word] = _borrowed(native, keep, name, template)
        words[off_word] = template.offset
        if name == 'out':
            words[k.X_OUTLEN] = size
    words[k.H_PUB] = native._node.publisher_pointer('torques')
    words[k.H_CMD] = native._node.publisher_pointer('command')
    words[k.X_OBS] = 0
    if path.observer is not None and not _observer_context(native, cfg, entry, keep, words):
        return None, {}
    return words, keep


def _observer_context(native: Any, cfg, entry, keep: Dict[str, Any],
                      words: Dict[int, int]) -> bool:
    """Add the observer's words (its own arrays: one observer, whichever path steps it)."""
    k, observer = native._k, native._path.observer
    state = observer.state
    if (state is None or state.cfg is not cfg or entry.take is None
            or entry.effort.count != len(entry.names)):
        return False   # the Python path says why (no effort) or starts the observer
    n = cfg.q.size
    cb, grav, T_bt, jt, tip = cfg.model.velocity_arrays()
    obs = state.observer
    reset = obs.reset_after * 1e9
    keep.update(ineff=np.zeros(entry.effort.count), taum=np.zeros(n), obs=obs,
                rout=np.zeros(max(len(cfg.joints), 6)), fw=np.zeros(6),
                opar=np.array([obs_mod.DAMPING, obs_mod.SINGULAR_REGION]),
                tbt=np.ascontiguousarray(T_bt), cb=cb, grav=grav, ojt=jt, state=state,
                estamp=np.zeros(EVENTS, np.int64), emask=np.zeros((EVENTS, n), np.uint8),
                er=np.zeros((EVENTS, n)))
    words.update({
        k.X_OBS: 1, k.X_EFF: entry.effort.offset, k.X_NEFF: entry.effort.count,
        k.X_INEFF: _address(keep['ineff']), k.X_TAUM: _address(keep['taum']),
        k.X_CB: _address(cb), k.X_NCB: cb.shape[0], k.X_CBW: cb.shape[1],
        k.X_GRAV: _address(grav), k.X_OJT: _address(jt), k.X_OJTN: jt.shape[0],
        k.X_OJTW: jt.shape[1], k.X_GAIN: _address(state.gain), k.X_MEM: _address(obs._memory),
        k.X_CLOCK: _address(obs.clock),
        k.X_RESET_NS: 2 ** 64 - 1 if math.isinf(reset) else math.floor(reset),
        k.X_LISTEN_R: int(observer.listening['external_torques']),
        k.X_LISTEN_F: int(observer.listening['external_wrench']),
        k.H_RPUB: native._node.publisher_pointer('external_torques'),
        k.H_WPUB: (native._node.publisher_pointer('external_wrench')
                   if state.wrench is not None else 0),
        k.X_ROUT: _address(keep['rout']), k.X_TIPB: max(tip, 0),
        k.X_TBT: _address(keep['tbt']), k.X_FW: _address(keep['fw']),
        k.X_OPAR: _address(keep['opar']), k.X_MON: int(state.monitor is not None),
        k.E_STAMP: _address(keep['estamp']), k.E_MASK: _address(keep['emask']),
        k.E_R: _address(keep['er']), k.E_CAP: EVENTS, k.E_HEAD: 0, k.E_TAIL: 0,
    })
    for name, template, buf_word, len_word, off_word, msg_word in (
            ('r', state.torques, k.X_RBUF, k.X_RLEN, k.X_ROFF, k.X_RMSG),
            ('f', state.wrench, k.X_WBUF, k.X_WLEN, k.X_WOFF, k.X_WMSG)):
        if template is None:
            continue
        words[buf_word], words[len_word], words[msg_word] = _borrowed(native, keep, name,
                                                                      template)
        words[off_word] = template.offset
    nb = cb.shape[0]
    for name, word, shape in (('orw', k.X_ORW, (nb, 3, 3)), ('opw', k.X_OPW, (nb, 3)),
                              ('os', k.X_OS, (nb, 6)), ('ov', k.X_OV, (nb, 6)),
                              ('ods', k.X_ODS, (nb, 6)), ('ohc', k.X_OHC, (nb, 6)),
                              ('occ', k.X_OCC, (nb, 4)), ('oj', k.X_OJ, (6, n)),
                              ('oa', k.X_OA, (6, 6)), ('ou', k.X_OU, (6, 6))):
        keep[name] = np.zeros(shape)   # the observer's and the wrench's scratch
        words[word] = _address(keep[name])
    monitor = state.monitor
    if monitor is not None:
        keep.update(limit=np.ascontiguousarray(monitor._limit),
                    hold=np.ascontiguousarray(monitor._hold))
        words.update({k.X_LIMIT: _address(keep['limit']), k.X_HOLD: _address(keep['hold']),
                      k.X_ACTIVE: _address(monitor.active), k.X_ANY: _address(monitor._any)})
    return True


def held_inputs(native: Any, keep: Dict[str, Any]) -> Dict[int, int]:
    """
    Copy the held θ̈_d and tip wrench into ``keep``'s arrays; return their words.

    And the held trajectory's: its own arrays (kept in ``keep``), read as they are. The caller
    holds the mutex once the callback can see those arrays.
    """
    path, k, cfg = native._path, native._k, keep['cfg']
    words = {k.X_A_UNTIL: 0, k.X_W_MODE: k.W_NONE, k.X_W_UNTIL: 0, k.X_TRAJ: 0}
    settings = cfg.settings
    acc = path._acc
    if acc is not None and acc[1] is cfg.base_model:
        np.copyto(keep['a'], acc[2])
        words[k.X_A_UNTIL] = _deadline(acc[0], settings.acceleration_timeout)
    traj = path._traj
    keep['traj'] = traj
    if traj is not None and traj.base_model is cfg.base_model:
        state, friction = inputs.desired_use(settings, traj)
        words.update({
            k.X_TRAJ: 1, k.X_TT: _address(traj.traj.t), k.X_TK: traj.traj.t.size,
            k.X_TQVA: _address(traj.qva), k.X_TENDS: _address(traj.ends),
            k.X_TDST: _address(traj.dst), k.X_TM: traj.dst.size,
            k.X_TSTART: _word(traj.traj.start_ns),
            k.X_TSTALE: _word(traj.stale_ns(settings.acceleration_timeout)),
            k.X_TSTATE: int(state), k.X_TFRIC: int(friction)})
    wrench = path._wrench
    if wrench is not None and wrench[1] is cfg.base_model:
        words[k.X_W_UNTIL] = _deadline(wrench[0], settings.wrench_timeout)
        np.copyto(keep['w'], wrench[3])
        words[k.X_W_MODE] = k.W_TIP
        if wrench[2] is not None:   # re-expressed at each state's θ, as wrench_to_tip does
            model = cfg.model
            (frame_body, frame), (tip_body, tip) = (model.link_frame(wrench[2]),
                                                    model.link_frame(model.tip_link))
            keep['wframe'], keep['wtip'] = (np.ascontiguousarray(frame, float),
                                            np.ascontiguousarray(tip, float))
            words.update({k.X_W_MODE: k.W_FRAME, k.X_WFBODY: _word(frame_body),
                          k.X_WFRAME: _address(keep['wframe']), k.X_WTBODY: _word(tip_body),
                          k.X_WTIP: _address(keep['wtip'])})
    return words


def _word(value: int) -> int:
    """Return an int64 [ns] as the table's uint64 word (two's complement: the callback's int64)."""
    return value & (2 ** 64 - 1)
