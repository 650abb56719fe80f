# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Regularised, physically consistent least squares for dynamic parameters (numpy only).

The model is linear in its unknowns x: b ≈ A x, rows weighted by 1/σ_j of their joint, kept as
normal equations (H = AᵀA, g = Aᵀb, d = bᵀb). :func:`solve` minimises ::

    ½ ‖A x − b‖² + γ Σ_k d(J_k(x) ‖ Q_k) − μ Σ_b log x_b + ½ Σ_i r_i (x_i − x_ref,i)²

* d(J ‖ Q) = −log det(Q⁻¹J) + tr(Q⁻¹J) − 4 is the log-det (Bregman) divergence between a link's
  pseudo-inertia J_k and that of its prior Q_k (Lee, Wensing & Park, IEEE T-RO 2020). It is
  infinite outside J ≻ 0, so every iterate is physically consistent (Wensing, Kim & Slotine,
  IEEE RA-L 2018), and it pulls the directions the data cannot see back to the prior.
* −μ log x_b keeps bounded unknowns (Coulomb, viscous, armature) positive; μ is driven to ~0
  (a barrier method, Boyd & Vandenberghe ch. 11), so it does not bias them.
* r is a tiny ridge on the unknowns without a prior, against round-off only.

The objective is convex and smooth inside its domain; damped Newton with a backtracking line
search that never leaves the domain solves it without an SDP solver. γ is chosen by K-fold
cross-validation on contiguous blocks of samples with the one-standard-error rule (the largest γ,
i.e. the model closest to the prior, whose held-out error is within one standard error of the
best; Hastie, Tibshirani & Friedman, "The Elements of Statistical Learning", §7.10).
"""
import contextlib
from dataclasses import dataclass, field
from typing import Any, ContextManager, List, Optional, Sequence, Tuple

from invdyn_ros.core.inertial_params import PSEUDO_BASIS
import numpy as np
from numpy.typing import ArrayLike

GAMMAS = tuple(10.0 ** k for k in range(-2, 7))
"""The γ grid of the cross-validation (the data term counts ½ per σ-normalised sample²)."""
_B = PSEUDO_BASIS


def one_blas_thread() -> ContextManager[Any]:
    """
    Return a context that limits BLAS to one thread (when threadpoolctl is installed).

    The matrices here are thin (≤ a few hundred columns): a threaded BLAS gains little on them,
    and on a machine whose cores are busy (a ROS graph) its spinning threads made each product
    up to 100× slower in our measurements.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    limits: ContextManager[Any] = threadpool_limits(1, user_api='blas')
    return limits


@dataclass
class Normal:
    """Normal equations of weighted rows: H = AᵀA (P, P), g = Aᵀb (P,), d = bᵀb, count rows."""

    H: np.ndarray
    g: np.ndarray
    d: float
    count: int

    @classmethod
    def of(cls, A: np.ndarray, b: np.ndarray) -> 'Normal':
        """Return the normal equations of rows A (M, P) and targets b (M,)."""
        return cls(A.T @ A, A.T @ b, float(b @ b), int(b.shape[0]))

    def __add__(self, other: 'Normal') -> 'Normal':
        """Return the equations of both row sets."""
        return Normal(self.H + other.H, self.g + other.g, self.d + other.d,
                      self.count + other.count)

    def __sub__(self, other: 'Normal') -> 'Normal':
        """Return these equations without the rows of ``other``."""
        return Normal(self.H - other.H, self.g - other.g, self.d - other.d,
                      self.count - other.count)

    def sse(self, x: np.ndarray) -> float:
        """Return ‖A x − b‖², the weighted sum of squared residuals."""
        return float(max(x @ self.H @ x - 2.0 * self.g @ x + self.d, 0.0))


@dataclass
class Problem:
    """
    The structure of the unknowns x (P,).

    ``blocks`` (K, 10) index the inertial parameters π of K links (each with prior pseudo-inertia
    ``Q`` (K, 4, 4) ≻ 0); ``bounded`` indexes unknowns that must stay > 0; ``ridge`` (P,) and
    ``x_ref`` (P,) are the round-off ridge; ``x0`` (P,) is a strictly feasible start.
    """

    blocks: np.ndarray
    Q: np.ndarray
    bounded: np.ndarray
    ridge: np.ndarray
    x_ref: np.ndarray
    x0: np.ndarray
    Q_inv: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        """Derive Q⁻¹ and check that x0 is strictly feasible."""
        self.blocks = np.asarray(self.blocks, dtype=np.intp).reshape(-1, 10)
        self.Q = np.asarray(self.Q, dtype=float).reshape(-1, 4, 4)
        self.bounded = np.asarray(self.bounded, dtype=np.intp).reshape(-1)
        self.Q_inv = np.linalg.inv(self.Q) if len(self.Q) else self.Q
        if not np.isfinite(_barrier_value(self, self.x0, 1.0, 1.0)):
            raise ValueError('the start point is not strictly feasible')

    @property
    def size(self) -> int:
        """Return the number of unknowns P."""
        return int(self.x0.shape[0])


def _barrier_value(prob: Problem, x: np.ndarray, gamma: float, mu: float) -> float:
    """Return the prior and barrier part of the objective, or inf outside the domain."""
    value = 0.0
    if len(prob.blocks):
        J = np.tensordot(x[prob.blocks], _B, axes=(1, 0))
        try:
            L = np.linalg.cholesky(J)
        except np.linalg.LinAlgError:
            return float('inf')
        logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum()
        value += gamma * (np.einsum('kab,kba->', prob.Q_inv, J) - logdet)
    if prob.bounded.size:
        xb = x[prob.bounded]
        if np.any(xb <= 0.0):
            return float('inf')
        value -= mu * np.log(xb).sum()
    return float(value)


def _objective(normal: Normal, prob: Problem, x: np.ndarray, gamma: float, mu: float) -> float:
    dx = x - prob.x_ref
    data = 0.5 * x @ normal.H @ x - normal.g @ x + 0.5 * prob.ridge @ (dx * dx)
    return float(data) + _barrier_value(prob, x, gamma, mu)


def _derivatives(normal: Normal, prob: Problem, x: np.ndarray, gamma: float,
                 mu: float) -> Tuple[np.ndarray, np.ndarray]:
    grad = normal.H @ x - normal.g + prob.ridge * (x - prob.x_ref)
    hess = normal.H + np.diag(prob.ridge)
    if len(prob.blocks):
        J = np.tensordot(x[prob.blocks], _B, axes=(1, 0))
        M = np.einsum('kab,ibc->kiac', np.linalg.inv(J), _B)          # J⁻¹ B_i
        g_blk = gamma * (np.einsum('kab,iba->ki', prob.Q_inv, _B) - np.einsum('kiaa->ki', M))
        h_blk = gamma * np.einsum('kiab,kjba->kij', M, M)            # tr(J⁻¹B_i J⁻¹B_j)
        for k, idx in enumerate(prob.blocks):
            grad[idx] += g_blk[k]
            hess[np.ix_(idx, idx)] += h_blk[k]
    if prob.bounded.size:
        xb = x[prob.bounded]
        grad[prob.bounded] -= mu / xb
        hess[prob.bounded, prob.bounded] += mu / (xb * xb)
    return grad, hess


def _newton_step(hess: np.ndarray, grad: np.ndarray) -> np.ndarray:
    """Solve hess Δ = −grad with Jacobi scaling (the unknowns' units differ by orders)."""
    scale = 1.0 / np.sqrt(np.maximum(np.diag(hess), 1e-300))
    S = hess * scale[:, None] * scale[None, :]
    try:
        scaled = np.linalg.solve(S, -grad * scale)
    except np.linalg.LinAlgError:
        scaled = -np.linalg.lstsq(S, grad * scale, rcond=None)[0]
    step: np.ndarray = scaled * scale
    return step


def solve(normal: Normal, prob: Problem, gamma: float, x0: Optional[np.ndarray] = None,
          mu_start: float = 1.0, mu_final: float = 1e-7, gamma_start: float = 1e4,
          tol: float = 1e-8, max_newton: int = 100) -> np.ndarray:
    """
    Return the minimiser x (P,) of the objective in the module docstring.

    ``gamma`` > 0 weighs the log-det prior (ignored without blocks). The solve follows a path:
    stage s uses γ_s = max(γ, gamma_start·10⁻ˢ) and μ_s = max(mu_final, mu_start·10⁻ˢ), each
    started from the last, since Newton from far away is slow where a small γ or μ lets the
    iterates near the boundary J ⪰ 0 or x_b = 0 (Boyd & Vandenberghe §11.3). ``x0`` (strictly
    feasible, default prob.x0) may be an earlier solution, with its γ and μ as the starts.
    Every iterate is feasible.
    """
    x = np.array(prob.x0 if x0 is None else x0, dtype=float)
    blocks = len(prob.blocks) > 0
    g_path = [gamma]
    if blocks and gamma_start > gamma:
        g_path = list(gamma_start * 10.0 ** -np.arange(0, np.log10(gamma_start / gamma)))
    m_path = [0.0]
    if prob.bounded.size:
        m_path = list(mu_start * 10.0 ** -np.arange(0, np.log10(mu_start / mu_final) + 0.5))
    stages = max(len(g_path), len(m_path))
    for s in range(stages):
        g_s = max(gamma, g_path[min(s, len(g_path) - 1)])
        mu = max(mu_final, m_path[min(s, len(m_path) - 1)]) if prob.bounded.size else 0.0
        x = _newton(normal, prob, x, g_s, mu, tol if s == stages - 1 else 1e3 * tol,
                    max_newton)
    return x


def _newton(normal: Normal, prob: Problem, x: np.ndarray, gamma: float, mu: float, tol: float,
            max_newton: int) -> np.ndarray:
    """Damped Newton on the objective at fixed γ and μ, from a strictly feasible x."""
    f = _objective(normal, prob, x, gamma, mu)
    for _ in range(max_newton):
        grad, hess = _derivatives(normal, prob, x, gamma, mu)
        step = _newton_step(hess, grad)
        decrement = -float(grad @ step)
        # ½ decrement is Newton's predicted gain, in units of σ-normalised squared residual
        if decrement <= 2.0 * tol or not np.isfinite(decrement):
            break
        t = 1.0
        while t > 1e-12:
            trial = x + t * step
            f_trial = _objective(normal, prob, trial, gamma, mu)
            if f_trial <= f - 0.25 * t * decrement:
                break
            t *= 0.5
        else:
            break
        x, f = trial, f_trial
    return x


def quadratic_prior(prob: Problem, gamma: float) -> np.ndarray:
    """Return the Hessian (P, P) of the log-det prior at J = Q: its quadratic approximation."""
    K = np.diag(prob.ridge).astype(float)
    if len(prob.blocks):
        M = np.einsum('kab,ibc->kiac', prob.Q_inv, _B)
        h_blk = gamma * np.einsum('kiab,kjba->kij', M, M)
        for k, idx in enumerate(prob.blocks):
            K[np.ix_(idx, idx)] += h_blk[k]
    return K


def solve_quadratic(normal: Normal, K: np.ndarray, center: np.ndarray) -> np.ndarray:
    """Return argmin ½ xᵀHx − gᵀx + ½ (x − center)ᵀ K (x − center): no bounds, no barrier."""
    x: np.ndarray = _newton_step(normal.H + K, normal.H @ center - normal.g) + center
    return x


@dataclass(frozen=True)
class CrossValidation:
    """The γ grid, the held-out mean squared weighted residual per γ, its standard error."""

    gammas: Tuple[float, ...]
    mean: Tuple[float, ...]
    se: Tuple[float, ...]
    chosen: float


def choose_gamma(folds: Sequence[Normal], prob: Problem,
                 gammas: Sequence[float] = GAMMAS) -> CrossValidation:
    """
    Pick γ by leaving out each fold in turn (K ≥ 2), with the one-standard-error rule.

    Held-out error: the fold's weighted SSE per row, so folds of different size weigh alike.
    """
    total = folds[0]
    for fold in folds[1:]:
        total = total + fold
    errors = np.empty((len(gammas), len(folds)))
    order = np.argsort(gammas)[::-1]
    mu = 1e-5
    for fi, fold in enumerate(folds):
        train = total - fold
        # From the largest γ (the prior's solution) down, each solve starting at the last one.
        x = solve(train, prob, gammas[order[0]], mu_final=mu, tol=1e-6)
        errors[order[0], fi] = fold.sse(x) / max(fold.count, 1)
        for gi in order[1:]:
            x = solve(train, prob, gammas[gi], x0=x, mu_start=mu, mu_final=mu,
                      gamma_start=gammas[gi] * 10.0, tol=1e-6)
            errors[gi, fi] = fold.sse(x) / max(fold.count, 1)
    mean = errors.mean(axis=1)
    se = errors.std(axis=1, ddof=1) / np.sqrt(len(folds))
    best = int(np.argmin(mean))
    ok = [gi for gi in range(len(gammas)) if mean[gi] <= mean[best] + se[best]]
    chosen = max(gammas[gi] for gi in ok)
    return CrossValidation(tuple(gammas), tuple(mean.tolist()), tuple(se.tolist()), chosen)


def data_share(normal: Normal, prob: Problem, x: np.ndarray, gamma: float) -> np.ndarray:
    """
    Return diag((∇²F)⁻¹ H) (P,) at x: how much of each estimate the data determine (0 … 1).

    1 means the data alone fix it, 0 that it sits at its prior (the diagonal of the resolution
    matrix of regularised least squares).
    """
    _, hess = _derivatives(normal, prob, x, gamma, 0.0)
    scale = 1.0 / np.sqrt(np.maximum(np.diag(hess), 1e-300))
    S = hess * scale[:, None] * scale[None, :]
    R = np.linalg.solve(S, normal.H * scale[:, None] * scale[None, :])
    share: np.ndarray = np.clip(np.diag(R), 0.0, 1.0)
    return share


def independent_columns(A: np.ndarray, rtol: float = 1e-6) -> List[int]:
    """
    Return the first maximal set of linearly independent columns of A (M, P), in column order.

    Column k is kept when, scaled to unit norm, it has more than ``rtol`` left after projecting
    out the columns kept before it (twice, against round-off): the classic base parameters
    (Gautier & Khalil 1990) when A is a regressor of random states. Taking columns in order, not
    by pivoting, makes the choice the same for any generic set of states.
    """
    norms = np.linalg.norm(A, axis=0)
    basis = np.zeros((A.shape[0], 0))
    chosen: List[int] = []
    for k in range(A.shape[1]):
        if norms[k] == 0.0:
            continue
        r = A[:, k] / norms[k]
        for _ in range(2):
            r = r - basis @ (basis.T @ r)
        left = float(np.linalg.norm(r))
        if left > rtol:
            chosen.append(k)
            basis = np.column_stack([basis, r / left])
    return chosen


def condition_number(H: np.ndarray) -> float:
    """Return cond(A D⁻¹) = √(λmax/λmin) of the column-normalised rows behind the Gram H."""
    diag = np.diag(H)
    if np.any(diag <= 0):
        return float('inf')
    scale = 1.0 / np.sqrt(diag)
    eig = np.linalg.eigvalsh(H * scale[:, None] * scale[None, :])
    return float(np.sqrt(eig[-1] / eig[0])) if eig[0] > 0 else float('inf')


def weak_directions(H: np.ndarray, limit: float) -> List[np.ndarray]:
    """Return unit vectors (column-normalised) whose singular value is below σ_max / limit."""
    scale = 1.0 / np.sqrt(np.maximum(np.diag(H), 1e-300))
    eig, vec = np.linalg.eigh(H * scale[:, None] * scale[None, :])
    return [vec[:, i] for i in range(len(eig)) if eig[i] * limit ** 2 < eig[-1]]


def friction_features(v: ArrayLike, velocity_scale: ArrayLike) -> np.ndarray:
    """Return (…, n, 3): tanh(v / s), v, 1, the columns of Coulomb, viscous and offset."""
    vel = np.asarray(v, dtype=float)
    s = np.asarray(velocity_scale, dtype=float)
    return np.stack([np.tanh(vel / s), vel, np.ones_like(vel)], axis=-1)
