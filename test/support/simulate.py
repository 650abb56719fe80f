# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
A simulated torque-controlled robot with known external torques, for the observer's tests.

The robot obeys M a + c + g + τ_f = τ_cmd + τ_ext (the forward dynamics is the core's or
Pinocchio's ABA, passed in), under a continuous-time controller τ_cmd = g(q) + K_p (q_d − q)
+ K_d (q̇_d − v) tracking a sine q_d(t), so that it moves and Coriolis terms matter. τ_ext is a
joint-torque step and/or a constant contact wrench F_ext at the tip (τ_ext = J_b(q)ᵀ F_ext);
each switches on at a sample instant and stays on. The state is integrated by RK4 over the
sample stamps (even or not), together with the ideal observer output r* of ṙ* = K (τ_ext − r*):
the oracle "K/(s + K) of the true external torque" the estimate must follow. The measured torque
is τ_cmd at each sample, plus optional white noise (the noise is measured, not applied).
"""
from dataclasses import dataclass, fields
from typing import Callable, Optional

import numpy as np

NS = 1_000_000_000
ForwardDynamics = Callable[[np.ndarray, np.ndarray, np.ndarray, Optional[np.ndarray]],
                           np.ndarray]


@dataclass
class Run:
    """Samples of one simulation: stamps [ns] (N,), and (N, n) joint arrays; wrench (N, 6)."""

    stamps_ns: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray          # measured: τ_cmd (+ noise)
    tau_ext: np.ndarray      # true external joint torque at each sample
    r_ideal: np.ndarray      # K/(s + K) τ_ext, integrated with the state
    wrench: np.ndarray       # true F_ext on the tip (tip frame), zeros when none

    def select(self, index) -> 'Run':
        """Return the samples at ``index`` (a mask or indices; copies)."""
        return Run(*(np.array(getattr(self, f.name)[index]) for f in fields(self)))

    @property
    def t(self) -> np.ndarray:
        """Return the stamps in seconds since the first."""
        return (self.stamps_ns - self.stamps_ns[0]) * 1e-9


def even_stamps(duration: float, rate: float = 1000.0, start_ns: int = 5 * NS) -> np.ndarray:
    """Return stamps [ns] every 1/rate s over duration [s]."""
    step = int(round(NS / rate))
    return start_ns + step * np.arange(int(round(duration * rate)) + 1, dtype=np.int64)


def uneven_stamps(duration: float, low: float, high: float, seed: int,
                  start_ns: int = 5 * NS) -> np.ndarray:
    """Return stamps [ns] with steps drawn uniformly in [low, high] s over duration [s]."""
    rng = np.random.default_rng(seed)
    steps = np.round(rng.uniform(low, high, int(duration / low) + 2) * NS).astype(np.int64)
    stamps = start_ns + np.concatenate(([0], np.cumsum(steps)))
    return stamps[stamps <= start_ns + duration * NS]


def simulate(model, stamps_ns: np.ndarray, gain, *, fd: Optional[ForwardDynamics] = None,
             joint_step=None, contact=None, on_after: float = 0.2, noise: float = 0.0,
             seed: int = 0, amplitude: float = 0.3, frequency: float = 0.7) -> Run:
    """
    Simulate ``model`` over the stamps; external terms switch on ``on_after`` [s] after start.

    ``fd(q, v, tau, tip_wrench)`` defaults to ``model.forward_dynamics``; ``joint_step`` (n,)
    [N m | N]; ``contact`` = F_ext (6,) (m, f) on the tip, tip frame; ``gain`` K [1/s] of the
    ideal response; ``noise`` the std [N m] of the measurement noise on τ.
    """
    fd = fd or (lambda q, v, tau, w: model.forward_dynamics(q, v, tau, tip_wrench=w))
    n = model.nq
    K = np.broadcast_to(np.asarray(gain, dtype=float), (n,))
    step = np.zeros(n) if joint_step is None else np.asarray(joint_step, dtype=float)
    F = None if contact is None else np.asarray(contact, dtype=float)
    q0 = np.linspace(-0.4, 0.5, n)
    scale = np.diag(model.mass_matrix(q0))
    kp, kd = 400.0 * scale, 40.0 * scale   # ω_n = 20 rad/s, critically damped
    w = 2 * np.pi * frequency
    phase = np.arange(n)

    def command(t, q, v):
        qd = q0 + amplitude * np.sin(w * t + phase)
        vd = amplitude * w * np.cos(w * t + phase)
        return model.gravity_torques(q) + kp * (qd - q) + kd * (vd - v)

    def external(on, q):
        if not on:
            return np.zeros(n)
        tau = step.copy()
        if F is not None:
            tau += model.tip_jacobian(q).T @ F
        return tau

    def rate(t, x, on):
        q, v, r = x[:n], x[n:2 * n], x[2 * n:]
        tau = command(t, q, v) + (step if on else 0.0)
        a = fd(q, v, tau, -F if (on and F is not None) else None)  # the tip exerts −F_ext
        return np.concatenate((v, a, K * (external(on, q) - r)))

    stamps = np.asarray(stamps_ns, dtype=np.int64)
    t = (stamps - stamps[0]) * 1e-9
    N = len(stamps)
    # Start on the trajectory: no start-up transient (its jerk is no test of the observer).
    x = np.concatenate((q0 + amplitude * np.sin(phase), amplitude * w * np.cos(phase),
                        np.zeros(n)))
    X = np.empty((N, 3 * n))
    X[0] = x
    for k in range(N - 1):
        h, tk = t[k + 1] - t[k], t[k]
        on = tk >= on_after - 1e-12   # decided per step: the switch is at a sample instant
        k1 = rate(tk, x, on)
        k2 = rate(tk + h / 2, x + h / 2 * k1, on)
        k3 = rate(tk + h / 2, x + h / 2 * k2, on)
        k4 = rate(tk + h, x + h * k3, on)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        X[k + 1] = x
    q, v, r = X[:, :n], X[:, n:2 * n], X[:, 2 * n:]
    on = t >= on_after - 1e-12
    tau = np.array([command(t[k], q[k], v[k]) for k in range(N)])
    tau_ext = np.array([external(on[k], q[k]) for k in range(N)])
    if noise:
        tau = tau + np.random.default_rng(seed).normal(0.0, noise, tau.shape)
    wrench = np.zeros((N, 6)) if F is None else np.where(on[:, None], F, 0.0)
    return Run(stamps, q, v, tau, tau_ext, r, wrench)
