# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Time the invdyn_ros core on arm7 (7 DoF) against Pinocchio, the speed anchor.

Prints one line per figure: our time, Pinocchio's on the same states and the ratio. Times are
medians over several rounds (time.perf_counter_ns), after a warm-up that compiles the numba
kernels. Nothing is asserted: this is a report (``make bench``), not a test.
"""
from pathlib import Path
import statistics
import sys
import time
from typing import Callable, Sequence

from invdyn_ros import ModelParameters, RobotModel
from invdyn_ros.core.kernels import quiet_idle_threads
from invdyn_ros.live.observer import MomentumObserver
import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / 'urdf' / 'arm7.urdf'
N_STATES = 256       # distinct states cycled through by the single-call timings
CALLS = 4000         # single calls per round
ROUNDS = 7
N_BATCH = 20000
BATCH_ROUNDS = 5
LOOP_ROUNDS = 3


def per_call_us(fn: Callable[[int], object], calls: int, rounds: int) -> float:
    """Return the median over ``rounds`` of the mean time [us] of ``calls`` calls fn(i)."""
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        for i in range(calls):
            fn(i)
        times.append((time.perf_counter_ns() - t0) / calls / 1e3)
    return statistics.median(times)


def line(label: str, ours: float, unit: str, anchor_label: str, anchor: float,
         goal: str = '') -> None:
    """Print one comparison line: ours, the anchor's figure and their ratio."""
    print(f'{label:<25}: {ours:8.3f} {unit}   {anchor_label} {anchor:8.3f} {unit}   '
          f'ratio {ours / anchor:5.2f}x{goal}', flush=True)


def pin_order(model: RobotModel, pmodel: pin.Model) -> Sequence[int]:
    """Return, for each Pinocchio velocity index, the column of our joint with that name."""
    names = list(model.joint_names)
    order = [names.index(pmodel.names[j]) for j in range(1, pmodel.njoints)]
    assert pmodel.nq == pmodel.nv == len(names), 'arm7 must have only 1-DoF joints'
    return order


def main() -> int:
    xml = URDF.read_text()
    model = RobotModel.from_urdf_string(xml)
    pmodel = pin.buildModelFromXML(xml, False)
    pmodel.gravity = pin.Motion(np.asarray(model.gravity), np.zeros(3))
    pdata = pmodel.createData()
    order = pin_order(model, pmodel)
    n = model.nq

    rng = np.random.default_rng(2026)
    Q = rng.uniform(-2.5, 2.5, (N_BATCH, n))
    V = rng.normal(0.0, 1.0, (N_BATCH, n))
    A = rng.normal(0.0, 2.0, (N_BATCH, n))
    q1, v1, a1 = ([np.ascontiguousarray(X[i]) for i in range(N_STATES)] for X in (Q, V, A))
    Qp, Vp, Ap = (np.ascontiguousarray(X[:, order]) for X in (Q, V, A))
    qp1, vp1, ap1 = ([np.ascontiguousarray(X[i]) for i in range(N_STATES)] for X in (Qp, Vp, Ap))

    # Same answers first (else the timings compare different work); also compiles numba.
    tau = model.inverse_dynamics(Q[:100], V[:100], A[:100])
    ref = np.array([pin.rnea(pmodel, pdata, Qp[i], Vp[i], Ap[i]) for i in range(100)])
    err = np.abs(tau[:, order] - ref).max()
    print(f'arm7 ({n} DoF), {model.summary()}; max |tau - pin.rnea| = {err:.2e} N m')
    for i in range(3):
        model.inverse_dynamics(q1[i], v1[i], a1[i])
        model.gravity_torques(q1[i])
        model.mass_matrix(q1[i])
    model.inverse_dynamics(Q, V, A)
    k = N_STATES - 1

    ours = per_call_us(lambda i: model.inverse_dynamics(q1[i & k], v1[i & k], a1[i & k]),
                       CALLS, ROUNDS)
    anchor = per_call_us(lambda i: pin.rnea(pmodel, pdata, qp1[i & k], vp1[i & k], ap1[i & k]),
                         CALLS, ROUNDS)
    line('inverse_dynamics single', ours, 'us/call', 'pin.rnea', anchor,
         ' (goal <= 1.0x, must <= 3x)')

    ours = per_call_us(lambda _: model.inverse_dynamics(Q, V, A), 1, BATCH_ROUNDS) / N_BATCH
    anchor = per_call_us(lambda i: pin.rnea(pmodel, pdata, Qp[i], Vp[i], Ap[i]), N_BATCH,
                         LOOP_ROUNDS)
    line(f'inverse_dynamics batch {N_BATCH // 1000}k', ours, 'us/state', 'pin.rnea loop',
         anchor)

    # With friction and armature on every joint, against pin.rnea with model.armature (Pinocchio
    # has no friction: ours does a little more work than the anchor here).
    terms = model.with_parameters(ModelParameters.from_dict({
        'invdyn_model_parameters': 1, 'robot': model.robot_name,
        'joints': {name: {'friction': {'coulomb': 0.2, 'viscous': 0.05, 'offset': 0.01,
                                       'velocity_scale': 0.02}, 'armature': 0.1 + 0.01 * j}
                   for j, name in enumerate(model.joint_names)}}, 'bench'))
    parm = pin.buildModelFromXML(xml, False)
    parm.gravity = pmodel.gravity
    parm.armature = terms.armature[order]
    padata = parm.createData()
    terms.inverse_dynamics(q1[0], v1[0], a1[0])
    terms.inverse_dynamics(Q, V, A)
    ours = per_call_us(lambda i: terms.inverse_dynamics(q1[i & k], v1[i & k], a1[i & k]),
                       CALLS, ROUNDS)
    anchor = per_call_us(lambda i: pin.rnea(parm, padata, qp1[i & k], vp1[i & k], ap1[i & k]),
                         CALLS, ROUNDS)
    line('  + friction, armature', ours, 'us/call', 'pin.rnea (armature)', anchor)
    ours = per_call_us(lambda _: terms.inverse_dynamics(Q, V, A), 1, BATCH_ROUNDS) / N_BATCH
    anchor = per_call_us(lambda i: pin.rnea(parm, padata, Qp[i], Vp[i], Ap[i]), N_BATCH,
                         LOOP_ROUNDS)
    line('  + friction, armature', ours, 'us/state', 'pin.rnea loop (armature)', anchor)

    ours = per_call_us(lambda i: model.gravity_torques(q1[i & k]), CALLS, ROUNDS)
    anchor = per_call_us(lambda i: pin.computeGeneralizedGravity(pmodel, pdata, qp1[i & k]),
                         CALLS, ROUNDS)
    line('gravity_torques single', ours, 'us/call', 'pin.computeGeneralizedGravity', anchor)

    ours = per_call_us(lambda i: model.mass_matrix(q1[i & k]), CALLS, ROUNDS)
    anchor = per_call_us(lambda i: pin.crba(pmodel, pdata, qp1[i & k]), CALLS, ROUNDS)
    line('mass_matrix single', ours, 'us/call', 'pin.crba', anchor)

    model.coriolis_matrix(q1[0], v1[0])
    ours = per_call_us(lambda i: model.coriolis_matrix(q1[i & k], v1[i & k]), CALLS, ROUNDS)
    anchor = per_call_us(lambda i: pin.computeCoriolisMatrix(pmodel, pdata, qp1[i & k],
                                                             vp1[i & k]), CALLS, ROUNDS)
    line('coriolis_matrix single', ours, 'us/call', 'pin.computeCoriolisMatrix', anchor)

    # The observer's terms p = M v and g − Cᵀv; Pinocchio has no call for Cᵀv, so the anchor is
    # the three calls that give them (crba, computeCoriolisMatrix, computeGeneralizedGravity).
    def pin_momentum(i: int) -> object:
        qp, vp = qp1[i & k], vp1[i & k]
        M = pin.crba(pmodel, pdata, qp)
        C = pin.computeCoriolisMatrix(pmodel, pdata, qp, vp)
        return M @ vp, pin.computeGeneralizedGravity(pmodel, pdata, qp) - C.T @ vp

    model.momentum_terms(q1[0], v1[0])
    ours = per_call_us(lambda i: model.momentum_terms(q1[i & k], v1[i & k]), CALLS, ROUNDS)
    anchor = per_call_us(pin_momentum, CALLS, ROUNDS)
    line('momentum_terms single', ours, 'us/call', 'pin crba+C+g', anchor)

    tipped = RobotModel.from_urdf_string(xml, tip_link='tool0')
    tipped.tip_jacobian(q1[0])
    fid = pmodel.getFrameId('tool0', pin.BODY)
    ours = per_call_us(lambda i: tipped.tip_jacobian(q1[i & k]), CALLS, ROUNDS)
    anchor = per_call_us(lambda i: pin.computeFrameJacobian(pmodel, pdata, qp1[i & k], fid,
                                                            pin.LOCAL), CALLS, ROUNDS)
    line('tip_jacobian single', ours, 'us/call', 'pin.computeFrameJacobian', anchor)

    # The observer's cost per joint state, against the torque the node computes for it anyway.
    observer = MomentumObserver(model, 50.0)
    clock = [0]

    def observe_one(i: int) -> object:
        clock[0] += 1_000_000   # 1 kHz stamps, always increasing
        return observer.update(clock[0], q1[i & k], v1[i & k], a1[i & k])

    observe_one(0)
    ours = per_call_us(observe_one, CALLS, ROUNDS)
    anchor = per_call_us(lambda i: model.inverse_dynamics(q1[i & k], v1[i & k], a1[i & k]),
                         CALLS, ROUNDS)
    line('MomentumObserver.update', ours, 'us/call', 'our inverse_dynamics', anchor)
    return 0


if __name__ == '__main__':
    quiet_idle_threads()   # as the executables do
    sys.exit(main())
