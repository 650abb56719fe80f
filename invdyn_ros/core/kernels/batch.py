# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Batched RNEA laid out for SIMD: the τ of ``dynamics.rnea_many``, several times faster.

``rnea_many`` runs the scalar RNEA once per sample. ``rnea_batch`` cuts a batch into blocks of
``BLOCK`` samples and stores each quantity of a block structure-of-arrays: body k's scratch row
holds e.g. the 6 components of 𝒱_k as 6 runs of BLOCK samples. Bodies are the outer loops and
samples the inner ones; an inner loop has no calls, no branch on sample data and its per-body
constants in locals, so LLVM vectorises it over samples. Threads take chunks of whole blocks,
each with its own scratch (about 60 kB per body), which stays in the core's L2 cache.

What the vectoriser needs, learnt the hard way: every inner loop touches one array (a view that
starts at a body row) at compile-time constant offsets only, since two rows at a runtime
distance make LLVM give up on its dependence analysis; indices are unsigned, or numba's
negative-index wrap-around hides the address pattern; fast-math flags are set explicitly where
reassociation must not happen, since numba hands a caller's flags to callees that set none.

Per body, R_{k,p}(θ) = A₀ + cosθ A₁ + sinθ A₂ and p_{k,p}(θ) = b₀ + cosθ b₁ + sinθ b₂ + θ b₃
expand e^{−[𝒜_k]θ} M_{k,p} by Rodrigues' formula (b₃ = −a for a prismatic joint), and 𝒢_k is
used as [[I, [h]], [[h]ᵀ, m 1]]. A block's sines and cosines come from a branch-free
Cody–Waite reduction with the fdlibm polynomials (within an ulp of libm); beyond
``SIN_LIMIT`` [rad], where that reduction loses accuracy, libm's np.sin/np.cos take over.

Columns of ``fb`` and ``ctx`` are those of ``layout``, failures those of ``status``; so are the
tables of this kernel's scratch row (``layout.ROW``) and per-body constants (``layout.CONST``),
from which the offsets and columns below are derived. Without numba (or with
NUMBA_DISABLE_JIT=1) the same source runs in the interpreter, slowly.
"""
from typing import Callable, cast, Tuple

from invdyn_ros.core.kernels.dynamics import CHUNKS, FASTMATH
from invdyn_ros.core.kernels.jit import FloatArray, JIT, njit, prange
from invdyn_ros.core.kernels.jit import HAVE_NUMBA  # noqa: F401 (asked of this module too)
from invdyn_ros.core.kernels.layout import (
    AX0, CONST, CTX_DV0, CTX_PT0, CTX_RT0, CTX_TIP_BODY, H0, I0, JTYPE, MASS, MUL, OFF, P0, PARENT,
    R0, REVOLUTE, ROW, S0, SRC,
)
from invdyn_ros.core.kernels.status import (
    BadShape, BLOCK_BAD_INPUT, BLOCK_BAD_RESULT, BLOCK_DONE, NonFiniteInput, NonFiniteResult,
)
import numpy as np

BLOCK = 128                  # samples per block (64..256 measure alike; 128 leaves L2 room)
# Quantities sit PITCH apart: at a power-of-two distance the ~40 streams of a loop would share
# a few L1 cache sets. Row k of the flat scratch is at k * STRIDE.
PITCH = BLOCK + 8
STRIDE = ROW.width * PITCH
# Compiled, unsigned offsets let LLVM see the address pattern; interpreted, plain ints avoid
# numpy 1.x promoting uint64 + int to a float index.
_U = cast(Callable[[int], int], np.uint64 if JIT else int)


Float3 = Tuple[float, float, float]
Float6 = Tuple[float, float, float, float, float, float]
Float7 = Tuple[float, float, float, float, float, float, float]
Float9 = Tuple[float, float, float, float, float, float, float, float, float]


def _offsets(name: str) -> Tuple[int, ...]:
    """Return the offsets in a body row of the quantities of ROW field ``name``."""
    cols = ROW.columns(name)
    return tuple(_U(i * PITCH) for i in range(cols.start, cols.stop))


O_R, O_P, O_F, O_PV, O_PD, O_SV, O_SD, O_Y = (_offsets(name) for name in (
    'R', 'p', 'F', 'PV', 'PD', 'SV', 'SD', 'Y'))
O_SIN, O_COS, O_TH, O_VJ, O_AJ, O_TK = (_offsets(name)[0] for name in (
    'sin', 'cos', 'th', 'vj', 'aj', 'tk'))
O_TWISTS = tuple(_U(i * PITCH) for i in range(12))    # 12 quantities from O_PV or O_SV on
PV0, SV0 = int(O_PV[0]), int(O_SV[0])                # where _copy_twists' views start
O_HERE, O_NEXT = _U(0), _U(STRIDE)                  # a view's own row, the next row
# Body k writes 𝒱_k, 𝒱̇_k straight into row k + 1's parent input: a chain copies nothing.
O_NV = tuple(O_NEXT + o for o in O_PV)
O_ND = tuple(O_NEXT + o for o in O_PD)
BAD_SHAPE = 'rnea_batch: Q, Vel, Acc must share a shape (N, n), W be (N, 6) or (1, 6)'

C_A0, C_A1, C_A2, C_B0, C_B1, C_B2, C_B3 = (CONST.start(name) for name in (
    'A0', 'A1', 'A2', 'b0', 'b1', 'b2', 'b3'))
C_SCREW, C_I, C_H, C_MASS, C_MUL, C_OFF, C_PAR, C_SRC, C_KEEP, C_FIRST = (
    CONST.start(name) for name in ('screw', 'I', 'h', 'mass', 'mul', 'off', 'parent', 'src',
                                   'keep', 'first'))
N_CONST = CONST.width

# Beyond this |θ| [rad] the three-part reduction is no longer accurate to an ulp.
SIN_LIMIT = 1.0e5
# π/2 in three parts whose first two have 33 significant bits (fdlibm's pio2_1, pio2_2,
# pio2_2t): n·part is exact for the quadrant counts n below SIN_LIMIT.
TWO_OVER_PI = 6.36619772367581382433e-01
PIO2_1, PIO2_2 = 1.57079632673412561417e+00, 6.07710050630396597660e-11
PIO2_3 = 2.02226624879595063154e-21
# fdlibm __kernel_sin / __kernel_cos coefficients (|r| <= π/4).
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(cache=True)
def _constants(fb: FloatArray) -> FloatArray:
    """Return the per-body constant table (nb, N_CONST), columns C_*, from the packed bodies."""
    nb = fb.shape[0]
    cst = np.zeros((nb, N_CONST))
    for k in range(nb):
        a = fb[k, AX0:AX0 + 3]
        if fb[k, JTYPE] == REVOLUTE:
            # e^{−[a]θ} = aaᵀ + cosθ (I − aaᵀ) − sinθ [a] for a unit axis a; times M_{k,p}.
            K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            M = np.empty((3, 4))
            M[:, :3] = fb[k, R0:R0 + 9].reshape(3, 3)
            M[:, 3] = fb[k, P0:P0 + 3]
            for i in range(3):
                for j in range(4):
                    aa_m = a[i] * (a[0] * M[0, j] + a[1] * M[1, j] + a[2] * M[2, j])
                    k_m = K[i, 0] * M[0, j] + K[i, 1] * M[1, j] + K[i, 2] * M[2, j]
                    col, step = ((C_A0 + 3 * i + j, C_A1 - C_A0) if j < 3
                                 else (C_B0 + i, C_B1 - C_B0))
                    cst[k, col] = aa_m
                    cst[k, col + step] = M[i, j] - aa_m
                    cst[k, col + 2 * step] = -k_m
        else:
            cst[k, C_A0:C_A0 + 9] = fb[k, R0:R0 + 9]
            cst[k, C_B0:C_B0 + 3] = fb[k, P0:P0 + 3]
            cst[k, C_B3:C_B3 + 3] = -a
        # 𝒜_k and 𝒢_k's inertial parameters as packed (layout.pack_bodies derives them).
        cst[k, C_SCREW:C_SCREW + 6] = fb[k, S0:S0 + 6]
        cst[k, C_I:C_I + 9] = fb[k, I0:I0 + 9]
        cst[k, C_H:C_H + 3] = fb[k, H0:H0 + 3]
        cst[k, C_MASS] = fb[k, MASS]
        cst[k, C_MUL], cst[k, C_OFF] = fb[k, MUL], fb[k, OFF]
        cst[k, C_PAR], cst[k, C_SRC] = fb[k, PARENT], fb[k, SRC]
        par = int(fb[k, PARENT])
        if par >= 0 and par != k - 1:
            cst[par, C_KEEP] = 1.0
        cst[k, C_FIRST] = 1.0
        for j in range(k + 1, nb):
            if fb[j, SRC] == fb[k, SRC]:
                cst[k, C_FIRST] = 0.0
    return cst


@njit(cache=True, inline='always')
def _c3(cst: FloatArray, k: int, c: int) -> Float3:
    """Return cst[k, c:c + 3] as a tuple, for constants hoisted into locals."""
    return cst[k, c], cst[k, c + 1], cst[k, c + 2]


@njit(cache=True, inline='always')
def _c9(cst: FloatArray, k: int, c: int) -> Float9:
    """Return cst[k, c:c + 9] as a tuple, for constants hoisted into locals."""
    return _c3(cst, k, c) + _c3(cst, k, c + 3) + _c3(cst, k, c + 6)


@njit(cache=True, fastmath=FASTMATH)
def _gather(cst: FloatArray, k: int, Q: FloatArray, Vel: FloatArray, Acc: FloatArray, s0: int,
            Sk: FloatArray, m: int) -> float:
    """
    Fill body k's θ, θ̇, θ̈ for samples s0..s0+m-1 (mimic map applied); return Σ x·0.

    The sum is NaN if a q, v or a read is NaN or inf (branch-free), else zero.
    """
    mul, off, src = cst[k, C_MUL], cst[k, C_OFF], int(cst[k, C_SRC])
    row = _U(s0)
    acc = 0.0
    for b in range(_U(m)):
        q, v, a = Q[row + b, src], Vel[row + b, src], Acc[row + b, src]
        acc += q * 0.0 + v * 0.0 + a * 0.0
        Sk[O_TH + b] = mul * q + off
        Sk[O_VJ + b] = mul * v
        Sk[O_AJ + b] = mul * a
    return acc


@njit(cache=True, fastmath={'contract'})
def _sincos(Sk: FloatArray, m: int) -> int:
    """
    Fill sinθ, cosθ of a body row's angles θ (samples b < m); return how many are far.

    Fused multiply-add only: reassociation would fold the three-part reduction into one
    inexact product (errors of 1e-12 near SIN_LIMIT). Far angles (|θ| > SIN_LIMIT) are left to
    the caller.
    """
    far = 0
    for b in range(_U(m)):
        x = Sk[O_TH + b]
        n = np.floor(x * TWO_OVER_PI + 0.5)
        r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3
        z = r * r
        sr = r + z * r * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))))
        hz = 0.5 * z
        w = 1.0 - hz
        cr = w + (((1.0 - w) - hz)
                  + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))))
        quad = n - 4.0 * np.floor(0.25 * n)
        odd = quad == 1.0 or quad == 3.0
        s0 = cr if odd else sr
        c0 = sr if odd else cr
        Sk[O_SIN + b] = -s0 if quad >= 2.0 else s0
        Sk[O_COS + b] = -c0 if quad == 1.0 or quad == 2.0 else c0
        far += abs(x) > SIN_LIMIT
    return far


@njit(cache=True, fastmath=FASTMATH)
def _forward(cst: FloatArray, k: int, Sk: FloatArray, m: int) -> None:
    """
    Body k of the forward pass over a block: T_{k,p}, 𝒱_k, 𝒱̇_k and ℱ_k's inertial part.

    Sk starts at row k; the parent's 𝒱, 𝒱̇ are in its O_PV/O_PD, and 𝒱_k, 𝒱̇_k go to row k + 1's.
    """
    a00, a01, a02, a03, a04, a05, a06, a07, a08 = _c9(cst, k, C_A0)
    a10, a11, a12, a13, a14, a15, a16, a17, a18 = _c9(cst, k, C_A1)
    a20, a21, a22, a23, a24, a25, a26, a27, a28 = _c9(cst, k, C_A2)
    b00, b01, b02 = _c3(cst, k, C_B0)
    b10, b11, b12 = _c3(cst, k, C_B1)
    b20, b21, b22 = _c3(cst, k, C_B2)
    b30, b31, b32 = _c3(cst, k, C_B3)
    A0, A1, A2 = _c3(cst, k, C_SCREW)
    A3, A4, A5 = _c3(cst, k, C_SCREW + 3)
    i00, i01, i02, i10, i11, i12, i20, i21, i22 = _c9(cst, k, C_I)
    hx, hy, hz = _c3(cst, k, C_H)
    mass = cst[k, C_MASS]
    for b in range(_U(m)):
        s, c, th = Sk[O_SIN + b], Sk[O_COS + b], Sk[O_TH + b]
        r0 = a00 + c * a10 + s * a20
        r1 = a01 + c * a11 + s * a21
        r2 = a02 + c * a12 + s * a22
        r3 = a03 + c * a13 + s * a23
        r4 = a04 + c * a14 + s * a24
        r5 = a05 + c * a15 + s * a25
        r6 = a06 + c * a16 + s * a26
        r7 = a07 + c * a17 + s * a27
        r8 = a08 + c * a18 + s * a28
        p0 = b00 + c * b10 + s * b20 + th * b30
        p1 = b01 + c * b11 + s * b21 + th * b31
        p2 = b02 + c * b12 + s * b22 + th * b32
        Sk[O_R[0] + b], Sk[O_R[1] + b], Sk[O_R[2] + b] = r0, r1, r2
        Sk[O_R[3] + b], Sk[O_R[4] + b], Sk[O_R[5] + b] = r3, r4, r5
        Sk[O_R[6] + b], Sk[O_R[7] + b], Sk[O_R[8] + b] = r6, r7, r8
        Sk[O_P[0] + b], Sk[O_P[1] + b], Sk[O_P[2] + b] = p0, p1, p2
        vk, ak = Sk[O_VJ + b], Sk[O_AJ + b]
        # 𝒱_k = [Ad_T] 𝒱_p + 𝒜 θ̇, [Ad_(R,p)](ω, v) = (Rω, p × Rω + Rv).
        x0, x1, x2 = Sk[O_PV[0] + b], Sk[O_PV[1] + b], Sk[O_PV[2] + b]
        x3, x4, x5 = Sk[O_PV[3] + b], Sk[O_PV[4] + b], Sk[O_PV[5] + b]
        e0 = r0 * x0 + r1 * x1 + r2 * x2
        e1 = r3 * x0 + r4 * x1 + r5 * x2
        e2 = r6 * x0 + r7 * x1 + r8 * x2
        w0 = e0 + A0 * vk
        w1 = e1 + A1 * vk
        w2 = e2 + A2 * vk
        l0 = p1 * e2 - p2 * e1 + r0 * x3 + r1 * x4 + r2 * x5 + A3 * vk
        l1 = p2 * e0 - p0 * e2 + r3 * x3 + r4 * x4 + r5 * x5 + A4 * vk
        l2 = p0 * e1 - p1 * e0 + r6 * x3 + r7 * x4 + r8 * x5 + A5 * vk
        Sk[O_NV[0] + b], Sk[O_NV[1] + b], Sk[O_NV[2] + b] = w0, w1, w2
        Sk[O_NV[3] + b], Sk[O_NV[4] + b], Sk[O_NV[5] + b] = l0, l1, l2
        # 𝒱̇_k = [Ad_T] 𝒱̇_p + [ad_𝒱k] 𝒜 θ̇ + 𝒜 θ̈.
        x0, x1, x2 = Sk[O_PD[0] + b], Sk[O_PD[1] + b], Sk[O_PD[2] + b]
        x3, x4, x5 = Sk[O_PD[3] + b], Sk[O_PD[4] + b], Sk[O_PD[5] + b]
        e0 = r0 * x0 + r1 * x1 + r2 * x2
        e1 = r3 * x0 + r4 * x1 + r5 * x2
        e2 = r6 * x0 + r7 * x1 + r8 * x2
        d0 = e0 + (w1 * A2 - w2 * A1) * vk + A0 * ak
        d1 = e1 + (w2 * A0 - w0 * A2) * vk + A1 * ak
        d2 = e2 + (w0 * A1 - w1 * A0) * vk + A2 * ak
        d3 = (p1 * e2 - p2 * e1 + r0 * x3 + r1 * x4 + r2 * x5
              + (l1 * A2 - l2 * A1 + w1 * A5 - w2 * A4) * vk + A3 * ak)
        d4 = (p2 * e0 - p0 * e2 + r3 * x3 + r4 * x4 + r5 * x5
              + (l2 * A0 - l0 * A2 + w2 * A3 - w0 * A5) * vk + A4 * ak)
        d5 = (p0 * e1 - p1 * e0 + r6 * x3 + r7 * x4 + r8 * x5
              + (l0 * A1 - l1 * A0 + w0 * A4 - w1 * A3) * vk + A5 * ak)
        Sk[O_ND[0] + b], Sk[O_ND[1] + b], Sk[O_ND[2] + b] = d0, d1, d2
        Sk[O_ND[3] + b], Sk[O_ND[4] + b], Sk[O_ND[5] + b] = d3, d4, d5
        # ℱ_k = 𝒢 𝒱̇ − [ad_𝒱]ᵀ 𝒢 𝒱, with 𝒢 x = (I x_ω + h × x_v, m x_v − h × x_ω) and
        # −[ad_𝒱]ᵀ P = (ω × P_m + v × P_f, ω × P_f).
        q0 = i00 * w0 + i01 * w1 + i02 * w2 + hy * l2 - hz * l1
        q1 = i10 * w0 + i11 * w1 + i12 * w2 + hz * l0 - hx * l2
        q2 = i20 * w0 + i21 * w1 + i22 * w2 + hx * l1 - hy * l0
        q3 = mass * l0 - hy * w2 + hz * w1
        q4 = mass * l1 - hz * w0 + hx * w2
        q5 = mass * l2 - hx * w1 + hy * w0
        Sk[O_F[0] + b] = (i00 * d0 + i01 * d1 + i02 * d2 + hy * d5 - hz * d4
                          + w1 * q2 - w2 * q1 + l1 * q5 - l2 * q4)
        Sk[O_F[1] + b] = (i10 * d0 + i11 * d1 + i12 * d2 + hz * d3 - hx * d5
                          + w2 * q0 - w0 * q2 + l2 * q3 - l0 * q5)
        Sk[O_F[2] + b] = (i20 * d0 + i21 * d1 + i22 * d2 + hx * d4 - hy * d3
                          + w0 * q1 - w1 * q0 + l0 * q4 - l1 * q3)
        Sk[O_F[3] + b] = mass * d3 - hy * d2 + hz * d1 + w1 * q5 - w2 * q4
        Sk[O_F[4] + b] = mass * d4 - hz * d0 + hx * d2 + w2 * q3 - w0 * q5
        Sk[O_F[5] + b] = mass * d5 - hx * d1 + hy * d0 + w0 * q4 - w1 * q3


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _wrench_up(S: FloatArray, o: int, b: int, mul: float, A0: float, A1: float, A2: float,
               A3: float, A4: float, A5: float) -> Float7:
    """
    Return mul_k τ_k and [Ad_T]ᵀ ℱ_k = (Rᵀ(m − p × f), Rᵀ f), in the parent frame, of sample b.

    Body k's quantities are at offset o of the view S (O_HERE, or O_NEXT for a parent's view).
    """
    f0, f1, f2 = S[o + O_F[0] + b], S[o + O_F[1] + b], S[o + O_F[2] + b]
    f3, f4, f5 = S[o + O_F[3] + b], S[o + O_F[4] + b], S[o + O_F[5] + b]
    tk = mul * (A0 * f0 + A1 * f1 + A2 * f2 + A3 * f3 + A4 * f4 + A5 * f5)
    p0, p1, p2 = S[o + O_P[0] + b], S[o + O_P[1] + b], S[o + O_P[2] + b]
    r0, r1, r2 = S[o + O_R[0] + b], S[o + O_R[1] + b], S[o + O_R[2] + b]
    r3, r4, r5 = S[o + O_R[3] + b], S[o + O_R[4] + b], S[o + O_R[5] + b]
    r6, r7, r8 = S[o + O_R[6] + b], S[o + O_R[7] + b], S[o + O_R[8] + b]
    m0 = f0 - (p1 * f5 - p2 * f4)
    m1 = f1 - (p2 * f3 - p0 * f5)
    m2 = f2 - (p0 * f4 - p1 * f3)
    return (tk, r0 * m0 + r3 * m1 + r6 * m2, r1 * m0 + r4 * m1 + r7 * m2,
            r2 * m0 + r5 * m1 + r8 * m2, r0 * f3 + r3 * f4 + r6 * f5,
            r1 * f3 + r4 * f4 + r7 * f5, r2 * f3 + r5 * f4 + r8 * f5)


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _add_f(S: FloatArray, b: int, f0: float, f1: float, f2: float, f3: float, f4: float,
           f5: float) -> None:
    """Add a wrench (m, f) to sample b of ℱ in the row view S."""
    S[O_F[0] + b] += f0
    S[O_F[1] + b] += f1
    S[O_F[2] + b] += f2
    S[O_F[3] + b] += f3
    S[O_F[4] + b] += f4
    S[O_F[5] + b] += f5


@njit(cache=True, fastmath=FASTMATH)
def _backward(cst: FloatArray, k: int, Sk: FloatArray, m: int) -> None:
    """Body k of the backward pass: mul_k τ_k into O_TK, ℱ_k in the parent frame into O_Y."""
    mul = cst[k, C_MUL]
    A0, A1, A2 = _c3(cst, k, C_SCREW)
    A3, A4, A5 = _c3(cst, k, C_SCREW + 3)
    for b in range(_U(m)):
        tk, y0, y1, y2, y3, y4, y5 = _wrench_up(Sk, O_HERE, b, mul, A0, A1, A2, A3, A4, A5)
        Sk[O_TK + b] = tk
        Sk[O_Y[0] + b], Sk[O_Y[1] + b], Sk[O_Y[2] + b] = y0, y1, y2
        Sk[O_Y[3] + b], Sk[O_Y[4] + b], Sk[O_Y[5] + b] = y3, y4, y5


@njit(cache=True, fastmath=FASTMATH)
def _backward_chain(cst: FloatArray, k: int, Sp: FloatArray, m: int) -> None:
    """_backward for a child of body k − 1: Sp is the parent's row, whose ℱ it adds to."""
    mul = cst[k, C_MUL]
    A0, A1, A2 = _c3(cst, k, C_SCREW)
    A3, A4, A5 = _c3(cst, k, C_SCREW + 3)
    for b in range(_U(m)):
        tk, y0, y1, y2, y3, y4, y5 = _wrench_up(Sp, O_NEXT, b, mul, A0, A1, A2, A3, A4, A5)
        Sp[O_NEXT + O_TK + b] = tk
        _add_f(Sp, b, y0, y1, y2, y3, y4, y5)


@njit(cache=True, fastmath=FASTMATH)
def _add_y(Sp: FloatArray, Sk: FloatArray, m: int) -> None:
    """Add a child's wrench (its O_Y, row view Sk) to the parent's ℱ (row view Sp)."""
    for i in range(6):
        f, y = O_F[i], O_Y[i]
        for b in range(_U(m)):
            Sp[f + b] += Sk[y + b]


@njit(cache=True, fastmath=FASTMATH)
def _copy_twists(src: FloatArray, dst: FloatArray, m: int) -> None:
    """Copy 12 quantities (𝒱, 𝒱̇) of m samples from view src to view dst."""
    for i in range(12):
        o = O_TWISTS[i]
        for b in range(_U(m)):
            dst[o + b] = src[o + b]


@njit(cache=True, fastmath=FASTMATH)
def _base_twists(ctx: FloatArray, Sb: FloatArray, m: int) -> None:
    """Keep the base's 𝒱₀ = 0 and 𝒱̇₀ = (0, −g) (from ctx) in row view Sb's O_SV/O_SD."""
    for i in range(6):
        v, d, g = O_SV[i], O_SD[i], ctx[CTX_DV0 + i]
        for b in range(_U(m)):
            Sb[v + b] = 0.0
            Sb[d + b] = g


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _tip_wrench(ctx: FloatArray, w0: float, w1: float, w2: float, w3: float, w4: float,
                w5: float) -> Float6:
    """Return [Ad_T_tip_body]ᵀ w = (Rᵀ(m − p × f), Rᵀ f), T_tip_body's R, p from ctx."""
    r0, r1, r2 = ctx[CTX_RT0], ctx[CTX_RT0 + 1], ctx[CTX_RT0 + 2]
    r3, r4, r5 = ctx[CTX_RT0 + 3], ctx[CTX_RT0 + 4], ctx[CTX_RT0 + 5]
    r6, r7, r8 = ctx[CTX_RT0 + 6], ctx[CTX_RT0 + 7], ctx[CTX_RT0 + 8]
    t0, t1, t2 = ctx[CTX_PT0], ctx[CTX_PT0 + 1], ctx[CTX_PT0 + 2]
    m0 = w0 - (t1 * w5 - t2 * w4)
    m1 = w1 - (t2 * w3 - t0 * w5)
    m2 = w2 - (t0 * w4 - t1 * w3)
    return (r0 * m0 + r3 * m1 + r6 * m2, r1 * m0 + r4 * m1 + r7 * m2,
            r2 * m0 + r5 * m1 + r8 * m2, r0 * w3 + r3 * w4 + r6 * w5,
            r1 * w3 + r4 * w4 + r7 * w5, r2 * w3 + r5 * w4 + r8 * w5)


@njit(cache=True, fastmath=FASTMATH)
def _tip(ctx: FloatArray, W: FloatArray, s0: int, St: FloatArray, m: int) -> None:
    """Add each sample's tip wrench, in the tip body's frame, to ℱ_tip; W (1, 6) serves all."""
    f0, f1, f2, f3, f4, f5 = _tip_wrench(ctx, W[0, 0], W[0, 1], W[0, 2], W[0, 3], W[0, 4],
                                         W[0, 5])
    if W.shape[0] == 1:
        for b in range(_U(m)):
            _add_f(St, b, f0, f1, f2, f3, f4, f5)
        return
    row = _U(s0)
    for b in range(_U(m)):
        i = row + b
        f0, f1, f2, f3, f4, f5 = _tip_wrench(ctx, W[i, 0], W[i, 1], W[i, 2], W[i, 3], W[i, 4],
                                             W[i, 5])
        _add_f(St, b, f0, f1, f2, f3, f4, f5)


@njit(cache=True, fastmath=FASTMATH)
def _rows_finite(X: FloatArray, r0: int, r1: int) -> bool:
    """Return True if rows r0..r1-1 of X are all finite (branch-free: x·0 is NaN for NaN/inf)."""
    acc = 0.0
    for i in range(r0, r1):
        for j in range(X.shape[1]):
            acc += X[i, j] * 0.0
    return acc == 0.0


@njit(cache=True, fastmath=FASTMATH)
def _torques(cst: FloatArray, S: FloatArray, Tau: FloatArray, s0: int, m: int) -> int:
    """Sum the bodies' mul_k τ_k into Tau[s0:s0+m]; return BLOCK_DONE or BLOCK_BAD_RESULT."""
    row = _U(s0)
    acc = 0.0
    # Bodies in the scalar kernel's order (descending), so that mimic sums round alike; a
    # joint's first body stores (0 + x = x). A sum once non-finite stays so: checking every
    # partial sum checks the result.
    for k in range(cst.shape[0] - 1, -1, -1):
        src = int(cst[k, C_SRC])
        Sk = S[k * STRIDE:]
        if cst[k, C_FIRST]:
            for b in range(_U(m)):
                t = Sk[O_TK + b]
                Tau[row + b, src] = t
                acc += t * 0.0
        else:
            for b in range(_U(m)):
                t = Tau[row + b, src] + Sk[O_TK + b]
                Tau[row + b, src] = t
                acc += t * 0.0
    return BLOCK_DONE if acc == 0.0 else BLOCK_BAD_RESULT


@njit(cache=True, fastmath=FASTMATH)
def _block(cst: FloatArray, ctx: FloatArray, Q: FloatArray, Vel: FloatArray, Acc: FloatArray,
           W: FloatArray, Tau: FloatArray, s0: int, m: int, S: FloatArray) -> int:
    """
    Write Tau[s0:s0+m] for one block; return a BLOCK_* code of ``status``.

    S is the flat scratch of nb + 2 body rows; row nb + 1 keeps the base's 𝒱₀ = 0 and
    𝒱̇₀ = (0, −g) in its O_SV/O_SD, where bodies with a later, non-adjacent child keep theirs.
    """
    nb = cst.shape[0]
    bad = 0.0
    for k in range(nb):
        bad += _gather(cst, k, Q, Vel, Acc, s0, S[k * STRIDE:], m)
    if not (bad == 0.0 and (W.shape[0] == 1 or _rows_finite(W, s0, s0 + m))):
        return BLOCK_BAD_INPUT
    for k in range(nb):
        Sk = S[k * STRIDE:]
        if _sincos(Sk, m) > 0:
            for b in range(_U(m)):
                if abs(Sk[O_TH + b]) > SIN_LIMIT:
                    Sk[O_SIN + b] = np.sin(Sk[O_TH + b])
                    Sk[O_COS + b] = np.cos(Sk[O_TH + b])
    _base_twists(ctx, S[(nb + 1) * STRIDE:], m)
    for k in range(nb):
        par = int(cst[k, C_PAR])
        Sk = S[k * STRIDE:]
        if par < 0 or par != k - 1:
            # Not the previous body's child: fetch the parent's (or the base's) kept twists.
            _copy_twists(S[(nb + 1 if par < 0 else par) * STRIDE + SV0:], Sk[PV0:], m)
        _forward(cst, k, Sk, m)
        if cst[k, C_KEEP]:
            _copy_twists(Sk[STRIDE + PV0:], Sk[SV0:], m)
    tip = int(ctx[CTX_TIP_BODY])
    if tip >= 0:
        _tip(ctx, W, s0, S[tip * STRIDE:], m)
    for k in range(nb - 1, -1, -1):
        par = int(cst[k, C_PAR])
        if par >= 0 and par == k - 1:
            _backward_chain(cst, k, S[par * STRIDE:], m)
        else:
            _backward(cst, k, S[k * STRIDE:], m)
            if par >= 0:
                _add_y(S[par * STRIDE:], S[k * STRIDE:], m)
    return _torques(cst, S, Tau, s0, m)


@njit(cache=True, parallel=True)
def rnea_batch(fb: FloatArray, ctx: FloatArray, Q: FloatArray, Vel: FloatArray, Acc: FloatArray,
               W: FloatArray) -> FloatArray:
    """
    Return τ (N, n) = M a + c + g + J_tipᵀ w for a batch, the numbers of ``rnea_many``.

    Q, Vel, Acc are (N, n) C-contiguous float64 [rad | m, /s, /s²]; W is (N, 6) or (1, 6), the
    tip wrench (m, f) in the tip frame; ctx picks gravity and the tip (see pack_context). Raise
    NonFiniteInput on NaN/inf inputs, NonFiniteResult when τ is not finite, BadShape on
    mismatched shapes.
    """
    N, n = Q.shape
    nb = fb.shape[0]
    if (Vel.shape != Q.shape or Acc.shape != Q.shape or W.shape[1] != 6
            or (W.shape[0] != 1 and W.shape[0] != N)):
        raise BadShape(BAD_SHAPE)
    cst = _constants(fb)
    read = np.zeros(n, dtype=np.bool_)
    for k in range(nb):
        src = int(cst[k, C_SRC])
        if src < 0 or src >= n:
            raise BadShape(BAD_SHAPE)
        read[src] = True
    if not (_rows_finite(W, 0, min(1, W.shape[0])) and (read.all() or (
            _rows_finite(Q, 0, N) and _rows_finite(Vel, 0, N) and _rows_finite(Acc, 0, N)))):
        # The blocks check what they read: every column, as every joint has its own body.
        raise NonFiniteInput()
    Tau = np.empty(Q.shape) if read.all() else np.zeros(Q.shape)
    nblocks = (N + BLOCK - 1) // BLOCK
    chunks = min(nblocks, CHUNKS)
    status = np.zeros(nblocks, dtype=np.int64)
    for c in prange(chunks):
        S = np.empty((nb + 2) * STRIDE)
        for i in range(c * nblocks // chunks, (c + 1) * nblocks // chunks):
            s0 = i * BLOCK
            status[i] = _block(cst, ctx, Q, Vel, Acc, W, Tau, s0, min(BLOCK, N - s0), S)
    if np.any(status == BLOCK_BAD_INPUT):
        raise NonFiniteInput()
    if np.any(status == BLOCK_BAD_RESULT):
        raise NonFiniteResult()
    return Tau
