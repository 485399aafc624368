"""The numba driver of `t3kr.model.lanes`: the closed-form dynamics compiled, one lane at a time.

The formulas are `t3kr.model.lane_formulas`' (compiled here on floats), the order of the
operations that of the numpy driver (`t3kr.model.lanes_numpy`; fused multiply-adds aside,
see `lane_jit.FAST_MATH`), so the two agree to round-off. A whole `advance` (every lane,
every RK4 step) is one compiled call: Python's cost is paid once per call, not per lane or
per operation. A step's end solves the assembly at the new angles; what of it depends on q
alone (the closures' rows, A⁻¹, B) is kept per lane (`kinematics_cache`), so the next
step's first stage, in this call or the next, does not solve it again. The functions
compile on first use (~10 s, then cached on disk next to this file when it can be written,
else in numba's user-wide cache; an edit of any file the kernel is made of invalidates it).
Without numba the module still imports, its functions plain Python (`COMPILED` is False):
far too slow to run lanes on, `T3KRLanes` then takes the numpy driver.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from t3kr.model import assembly, kinematics, lane_jit, lane_tables, lanes_numpy
from t3kr.model import lane_formulas as formulas
from t3kr.model.assembly import MIN_REGULARITY
from t3kr.model.kinematics import SERIAL_MARGIN
from t3kr.model.lane_jit import inline, kernel
from t3kr.model.lane_tables import (
    ARM_AXIS,
    ARM_MX,
    ARM_MZ,
    COULOMB,
    EFFICIENCY,
    EXX,
    EXY,
    EXZ,
    EYY,
    EYZ,
    EZZ,
    FCX,
    FCY,
    FCZ,
    FOREARM_MASS,
    GRAVITY,
    IXX,
    IXY,
    IXZ,
    IYY,
    IYZ,
    IZZ,
    NO_ASSEMBLY,
    NON_FINITE,
    NON_FINITE_TORQUE,
    OK,
    PARALLEL,
    PASSIVE_VISCOUS,
    PAYLOAD_X,
    PAYLOAD_Y,
    PLATE_HX,
    PLATE_HY,
    PLATE_IZZ,
    PLATE_MASS,
    SERIAL,
    SMOOTHING_VELOCITY,
    STRIBECK,
    STRIBECK_VELOCITY,
    VISCOUS,
    ChainGeometry,
)
from t3kr.model.lanes_numpy import NEWTON_ITERATIONS, NEWTON_TOLERANCE

COMPILED = lane_jit.COMPILED
"""Whether this driver is compiled (numba is installed)."""

# Everything is inlined into the one kernel `_run` (~25% faster than calls); `_run` calls the
# lane's evaluation from one place, since each inlined call site is one more copy to compile
# (five call sites took 86 s to compile against 10 s for one).
chain_closure = inline(formulas.chain_closure)
inverse4 = inline(formulas.inverse4)
chain_rates = inline(formulas.chain_rates)
chain_drift_rhs = inline(formulas.chain_drift_rhs)
chain_drift = inline(formulas.chain_drift)
forearm_orientation = inline(formulas.forearm_orientation)
forearm_wrench = inline(formulas.forearm_wrench)
forearm_inertia = inline(formulas.forearm_inertia)
chain_coefficients = inline(formulas.chain_coefficients)
cholesky_solve4 = inline(formulas.cholesky_solve4)

# Rows of a lane's scratch table w, shape (_W, 4): per-chain values (one column per chain),
# then 4-vectors; allocated once per call, not per lane. Rows _FX … _TRIG are the kinematics
# at q alone (_TRIG: cos ψ, sin ψ, unused, unused), the part a lane's cache keeps.
(_FX, _FY, _FZ, _FR, _FT, _RES, _APSI, _CQ, _SQ, _BD, _TRIG, _FR_D, _FT_D, _FZ_D, _THETA_D, _B_D, _RHO2, _ROOT_B,
 _FR_Q, _FT_Q, _FZ_Q, _RHS, _DRIFT, _XDD, _FORCE, _DELTA, _BIAS, _P_T, _P_B, _RHS_Q, _STEP, _W) = range(32)  # fmt: skip
# A lane's kinematics cache, shape (KINEMATICS_SIZE,): w's rows _FX … _TRIG, then A⁻¹'s 16 entries and det A.
_INV = 4 * (_TRIG + 1)
KINEMATICS_SIZE = _INV + 17
"""Length of a lane's row in the kinematics cache (`advance`'s `kinematics`)."""
# Matrices of the scratch stack, shape (_MATS, 4, 4).
_M_POSE, _K_ROWS, _JAC, _MASS, _M_J, _MATS = range(6)


@inline
def _apply(inv, v0, v1, v2, v3, out):
    """Out = A⁻¹ v for A⁻¹ entries `inv` (a 17-tuple from `inverse4`)."""
    for k in range(4):
        out[k] = inv[4 * k] * v0 + inv[4 * k + 1] * v1 + inv[4 * k + 2] * v2 + inv[4 * k + 3] * v3


@inline
def _newton(geo, q, guess, pose, w):
    """Newton on lane's closures from `guess`; the converged pose in `pose`, its parts in w; True if met."""
    ca, sa, sg, kx, ky, kz, la, lf, half = geo
    for i in range(4):
        w[_CQ, i] = math.cos(q[i])
        w[_SQ, i] = math.sin(q[i])
    x, y, z, psi = guess[0], guess[1], guess[2], guess[3]
    tolerance = NEWTON_TOLERANCE * lf
    met = False
    step = w[_STEP]
    for iteration in range(NEWTON_ITERATIONS + 1):
        cpsi, spsi = math.cos(psi), math.sin(psi)
        w[_TRIG, 0], w[_TRIG, 1] = cpsi, spsi
        met = True
        for i in range(4):
            parts = chain_closure(x, y, z, cpsi, spsi, w[_CQ, i], w[_SQ, i], ca[i], sa[i], sg[i], kx[i], ky[i], kz[i],
                                  la, lf, half)  # fmt: skip
            w[_FX, i], w[_FY, i], w[_FZ, i], w[_FR, i], w[_FT, i], w[_RES, i], w[_APSI, i] = parts
            if not abs(parts[5]) < tolerance:
                met = False
        if met or iteration == NEWTON_ITERATIONS:
            break
        inv = _inverse(w)
        _apply(inv, w[_RES, 0], w[_RES, 1], w[_RES, 2], w[_RES, 3], step)
        x, y, z, psi = x - step[0], y - step[1], z - step[2], psi - step[3]
    pose[0], pose[1], pose[2], pose[3] = x, y, z, psi
    return met


@inline
def _friction(qd, tau, coulomb, viscous, stribeck, stribeck_velocity, smoothing_velocity, efficiency):
    """`lane_formulas.friction_torque`, the same operations, without exp or tanh where their term is 0."""
    level = coulomb + (1.0 - efficiency) * abs(tau)
    if stribeck != 0.0:
        ratio = qd / stribeck_velocity
        level = level + stribeck * math.exp(-(ratio * ratio))
    friction = viscous * qd
    if level != 0.0:  # 0 · tanh adds nothing (but a zero's sign)
        friction = level * math.tanh(qd / smoothing_velocity) + friction
    return friction


@inline
def _inverse(w):
    return inverse4(
        w[_FX, 0], w[_FY, 0], w[_FZ, 0], w[_APSI, 0], w[_FX, 1], w[_FY, 1], w[_FZ, 1], w[_APSI, 1],
        w[_FX, 2], w[_FY, 2], w[_FZ, 2], w[_APSI, 2], w[_FX, 3], w[_FY, 3], w[_FZ, 3], w[_APSI, 3],
    )  # fmt: skip


@inline
def _lane(geo, chain, lane, b, payload, q, qd, tau, wrench, guess, qdd, pose, rate, w, mats, dynamics, cache, cached):
    """Lane b's pose, Ẋ and (if `dynamics`) q̈ at (q, q̇) under τ; returns its status (see `lanes_numpy`).

    w, mats: scratch arrays of shapes (_W, 4) and (_MATS, 4, 4); with `dynamics`, w[_DRIFT]
    and w[_XDD] hold Ẍ at q̈ = 0 and Ẍ on return.

    cache: shape (KINEMATICS_SIZE,). If `cached`, it holds the kinematics at this q (an OK
    assembly at the pose `guess`), taken instead of Newton's; without `dynamics`, the
    kinematics are written to it (the caller keeps them if the status is OK).
    """
    ca, sa, sg, kx, ky, kz, la, lf, half = geo
    status = OK
    if cached:  # the same numbers Newton would find again from the converged pose
        for row in range(_TRIG + 1):
            for i in range(4):
                w[row, i] = cache[4 * row + i]
        for k in range(4):
            pose[k] = guess[k]
        c = cache[_INV:]
        inv = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14],
               c[15], c[16])  # fmt: skip
    else:
        if not _newton(geo, q, guess, pose, w):
            return NO_ASSEMBLY
        inv = _inverse(w)
        norms = 1.0
        for row in (_FX, _FY, _FZ, _APSI):
            total = 0.0
            for i in range(4):
                total += w[row, i] * w[row, i]
            norms *= total
        if not abs(inv[16]) / math.sqrt(norms) > MIN_REGULARITY:
            status = PARALLEL
        for i in range(4):
            w[_BD, i] = -la * (w[_SQ, i] * w[_FR, i] + w[_CQ, i] * w[_FZ, i])
            if abs(w[_BD, i]) / (la * lf) < SERIAL_MARGIN:
                status = SERIAL
        if not dynamics:
            for row in range(_TRIG + 1):
                for i in range(4):
                    cache[4 * row + i] = w[row, i]
            for k in range(17):
                cache[_INV + k] = inv[k]
    _apply(inv, w[_BD, 0] * qd[0], w[_BD, 1] * qd[1], w[_BD, 2] * qd[2], w[_BD, 3] * qd[3], rate)
    for k in range(4):
        if not math.isfinite(rate[k]):
            status = NON_FINITE if status == OK else status
    if status != OK or not dynamics:
        return status
    xd, yd, zd, psid = rate[0], rate[1], rate[2], rate[3]
    cpsi, spsi = w[_TRIG, 0], w[_TRIG, 1]  # Newton's last evaluation was at ψ = pose[3]
    for i in range(4):
        fr_d, ft_d, fz_d, theta_d, b_d, rho2, root_b = chain_rates(
            xd, yd, zd, psid, qd[i], cpsi, spsi, w[_CQ, i], w[_SQ, i], w[_FR, i], w[_FT, i], w[_FZ, i],
            ca[i], sa[i], sg[i], la, lf, half,
        )  # fmt: skip
        w[_FR_D, i], w[_FT_D, i], w[_FZ_D, i] = fr_d, ft_d, fz_d
        w[_THETA_D, i], w[_B_D, i], w[_RHO2, i], w[_ROOT_B, i] = theta_d, b_d, rho2, root_b
        rhs, fr_q, ft_q, fz_q = chain_drift_rhs(psid, qd[i], cpsi, spsi, w[_CQ, i], w[_SQ, i], w[_FR, i], w[_FT, i],
                                                w[_FZ, i], fr_d, ft_d, fz_d, ca[i], sa[i], sg[i], la, half)  # fmt: skip
        w[_RHS, i], w[_FR_Q, i], w[_FT_Q, i], w[_FZ_Q, i] = rhs, fr_q, ft_q, fz_q
    drift = w[_DRIFT]
    _apply(inv, w[_RHS, 0], w[_RHS, 1], w[_RHS, 2], w[_RHS, 3], drift)
    xdd, ydd, zdd, psidd = drift[0], drift[1], drift[2], drift[3]
    gravity, b_p = lane[GRAVITY, b], lane[PASSIVE_VISCOUS, b]
    m_pose, k_rows, jac, mass_matrix, m_j = mats[_M_POSE], mats[_K_ROWS], mats[_JAC], mats[_MASS], mats[_M_J]
    force, delta, bias, p_t, p_b = w[_FORCE], w[_DELTA], w[_BIAS], w[_P_T], w[_P_B]
    m_pose[:] = 0.0
    force[:] = 0.0
    for i in range(4):
        fr, ft, fz, cq, sq = w[_FR, i], w[_FT, i], w[_FZ, i], w[_CQ, i], w[_SQ, i]
        theta_d, b_d, rho2, root_b = w[_THETA_D, i], w[_B_D, i], w[_RHO2, i], w[_ROOT_B, i]
        theta_dd, b_dd = chain_drift(xdd, ydd, zdd, psidd, cpsi, spsi, fr, ft, fz, w[_FR_D, i], w[_FT_D, i],
                                     w[_FZ_D, i], w[_FR_Q, i], w[_FT_Q, i], w[_FZ_Q, i], theta_d, rho2, root_b,
                                     ca[i], sa[i], sg[i], half)  # fmt: skip
        cb, sb, ct, st, c_a, s_a = forearm_orientation(cq, sq, fr, ft, fz, rho2, root_b, lf)
        mass, cx, cy, cz = chain[FOREARM_MASS, b, i], chain[FCX, b, i], chain[FCY, b, i], chain[FCZ, b, i]
        t_q, t_t, t_b = forearm_wrench(
            qd[i], 0.0, theta_d, b_d, theta_dd, b_dd, cb, sb, ct, st, c_a, s_a, la, gravity, mass, cx, cy, cz,
            chain[IXX, b, i], chain[IYY, b, i], chain[IZZ, b, i], chain[IXY, b, i], chain[IXZ, b, i], chain[IYZ, b, i],
        )  # fmt: skip
        a_d = theta_d - qd[i]
        t_q = t_q - b_p * a_d + gravity * (-cq * chain[ARM_MX, b, i] - sq * chain[ARM_MZ, b, i])
        t_t = t_t + b_p * a_d
        t_b = t_b + b_p * b_d
        m_qq, m_qt, m_qb, m_tt, m_tb, m_bb = forearm_inertia(
            cb, sb, c_a, s_a, la, mass, cx, cy, cz,
            chain[EXX, b, i], chain[EYY, b, i], chain[EZZ, b, i], chain[EXY, b, i], chain[EXZ, b, i], chain[EYZ, b, i],
        )  # fmt: skip
        m_qq = m_qq + chain[ARM_AXIS, b, i]
        p, ptx, pty, ptz, ptpsi, pbx, pby, pbpsi = chain_coefficients(cpsi, spsi, cq, sq, fr, fz, rho2, root_b,
                                                                      ca[i], sa[i], sg[i], la, half)  # fmt: skip
        p_t[0], p_t[1], p_t[2], p_t[3] = ptx, pty, ptz, ptpsi
        p_b[0], p_b[1], p_b[2], p_b[3] = pbx, pby, 0.0, pbpsi
        delta[i] = m_qq + 2.0 * p * m_qt + p * p * m_tt
        k_t, k_b = m_qt + p * m_tt, m_qb + p * m_tb
        for j in range(4):
            k_rows[i, j] = k_t * p_t[j] + k_b * p_b[j]
            force[j] += t_t * p_t[j] + t_b * p_b[j]
            # M̃ += [P_θ P_b] [[M_θθ, M_θb], [M_θb, M_bb]] [P_θ P_b]ᵀ, upper triangle (mirrored below).
            u_j, v_j = m_tt * p_t[j] + m_tb * p_b[j], m_tb * p_t[j] + m_bb * p_b[j]
            for k in range(j, 4):
                m_pose[j, k] += u_j * p_t[k] + v_j * p_b[k]
        bias[i] = t_q + p * t_t
    plate_mass = lane[PLATE_MASS, b] + payload
    hx_body = lane[PLATE_HX, b] + payload * lane[PAYLOAD_X, b]
    hy_body = lane[PLATE_HY, b] + payload * lane[PAYLOAD_Y, b]
    izz = lane[PLATE_IZZ, b] + payload * (lane[PAYLOAD_X, b] ** 2 + lane[PAYLOAD_Y, b] ** 2)
    hx, hy = cpsi * hx_body - spsi * hy_body, spsi * hx_body + cpsi * hy_body
    for k in range(3):
        m_pose[k, k] += plate_mass
    m_pose[0, 3] -= hy
    m_pose[1, 3] += hx
    m_pose[3, 3] += izz
    for j in range(1, 4):
        for k in range(j):
            m_pose[j, k] = m_pose[k, j]
    force[0] += plate_mass * xdd - hy * psidd - psid * psid * hx - wrench[0]
    force[1] += plate_mass * ydd + hx * psidd - psid * psid * hy - wrench[1]
    force[2] += plate_mass * (zdd + gravity) - wrench[2]
    force[3] += -hy * xdd + hx * ydd + izz * psidd - wrench[3]
    # J = A⁻¹ diag(B); M_a = diag(δ) + K J + (K J)ᵀ + Jᵀ M̃ J; bias + Jᵀ F, Jᵀ F = B ∘ (A⁻ᵀ F).
    for k in range(4):
        for j in range(4):
            jac[k, j] = inv[4 * k + j] * w[_BD, j]
    for k in range(4):
        for j in range(4):
            total = 0.0
            for n in range(4):
                total += m_pose[k, n] * jac[n, j]
            m_j[k, j] = total
    rhs_q = w[_RHS_Q]
    for i in range(4):
        for j in range(i, 4):
            total = 0.0
            for n in range(4):
                total += jac[n, i] * m_j[n, j] + k_rows[i, n] * jac[n, j] + k_rows[j, n] * jac[n, i]
            mass_matrix[i, j] = total
        mass_matrix[i, i] += delta[i]
        projected = inv[i] * force[0] + inv[4 + i] * force[1] + inv[8 + i] * force[2] + inv[12 + i] * force[3]
        friction = _friction(
            qd[i], tau[i], lane[COULOMB, b], lane[VISCOUS, b], lane[STRIBECK, b], lane[STRIBECK_VELOCITY, b],
            lane[SMOOTHING_VELOCITY, b], lane[EFFICIENCY, b],
        )  # fmt: skip
        rhs_q[i] = tau[i] - friction - (bias[i] + w[_BD, i] * projected)
    m = mass_matrix
    x = cholesky_solve4(m[0, 0], m[0, 1], m[0, 2], m[0, 3], m[1, 1], m[1, 2], m[1, 3], m[2, 2], m[2, 3], m[3, 3],
                        rhs_q[0], rhs_q[1], rhs_q[2], rhs_q[3])  # fmt: skip
    for k in range(4):
        qdd[k] = x[k]
        if not math.isfinite(x[k]):
            status = NON_FINITE
    # Ẍ = J q̈ + Ẍ₀, for the next stages' Newton guesses.
    _apply(inv, w[_BD, 0] * x[0], w[_BD, 1] * x[1], w[_BD, 2] * x[2], w[_BD, 3] * x[3], w[_XDD])
    for k in range(4):
        w[_XDD, k] += drift[k]
    return status


@kernel([sys.modules[__name__], formulas, lane_tables, lanes_numpy, lane_jit, assembly, kinematics])
def _run(geo, chain, lane, payload, q, qd, pose, rate, tau, wrench, h, steps, status, out, kinematics, fresh):
    """RK4 of every lane whose status is OK, `steps` steps of h [s], in place; a failure stops its lane.

    `rate` gets Ẋ = J q̇ at each lane's new state (the step's end computes it anyway).

    kinematics (B, KINEMATICS_SIZE), fresh (B,): lane b's kinematics at q[b] and whether they
    are valid (1) or not (0). The step's end computes them at the new angles, so the next
    step's first stage reads them instead of computing them again; a failed step leaves its
    lane's invalid. They do not depend on masses, payload, wrench or τ.

    A lane whose τ is not finite gets the status NON_FINITE_TORQUE and does not move.

    With steps = 0, only q̈ at the current states, into `out` (B, 4). One call site of `_lane`
    (the stages are a loop), so that inlining it costs one copy.
    """
    w, mats = np.empty((_W, 4)), np.empty((_MATS, 4, 4))
    accelerations = np.empty((4, 4))  # a₁ … a₄
    rates = np.empty((4, 4))  # q̇ at the four stages: v, v₂, v₃, v₄
    q_s, guess, pose_s, rate_s = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    pose1, rate1, drift1, accel1 = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    q_next, qd_next = np.empty(4), np.empty(4)
    half_h, sixth, eighth_h2 = 0.5 * h, h / 6.0, h * h / 8.0
    stages = 1 if steps == 0 else 5
    for b in range(q.shape[0]):
        for k in range(4):
            if not math.isfinite(tau[b, k]):
                status[b] = NON_FINITE_TORQUE
        if status[b] != OK:
            continue
        for _ in range(max(steps, 1)):
            q0, v0, x0 = q[b], qd[b], pose[b]
            s = OK
            for stage in range(stages):
                # Newton's guesses: X along the stage's offset δ to second order, X₁ + J δ + ½ D(δ, δ).
                for k in range(4):
                    if stage == 0:
                        q_s[k], rates[0, k], guess[k] = q0[k], v0[k], x0[k]
                    elif stage == 1:
                        q_s[k] = q0[k] + half_h * v0[k]
                        rates[1, k] = v0[k] + half_h * accelerations[0, k]
                        guess[k] = pose1[k] + half_h * rate1[k] + eighth_h2 * drift1[k]
                    elif stage == 2:
                        q_s[k] = q0[k] + half_h * rates[1, k]
                        rates[2, k] = v0[k] + half_h * accelerations[1, k]
                        guess[k] = pose1[k] + half_h * rate1[k] + eighth_h2 * (2.0 * accel1[k] - drift1[k])
                    elif stage == 3:
                        q_s[k] = q0[k] + h * rates[2, k]
                        rates[3, k] = v0[k] + h * accelerations[2, k]
                        guess[k] = pose1[k] + h * rate1[k] + 4.0 * eighth_h2 * accel1[k]
                    else:  # the step's end: the assembly at the new angles
                        q_next[k] = q0[k] + sixth * (v0[k] + 2.0 * (rates[1, k] + rates[2, k]) + rates[3, k])
                        qd_next[k] = v0[k] + sixth * (
                            accelerations[0, k]
                            + 2.0 * (accelerations[1, k] + accelerations[2, k])
                            + accelerations[3, k]
                        )
                        if not (math.isfinite(q_next[k]) and math.isfinite(qd_next[k])):
                            s = NON_FINITE
                if s != OK:
                    break
                if stage == 4:
                    # From stage 3's pose along its J (in mats): the angles differ by O(h³), so the
                    # guess is off by O(h⁶) and Newton has usually nothing left to do.
                    jac = mats[_JAC]
                    for k in range(4):
                        guess[k] = pose_s[k] + (
                            jac[k, 0] * (q_next[0] - q_s[0])
                            + jac[k, 1] * (q_next[1] - q_s[1])
                            + jac[k, 2] * (q_next[2] - q_s[2])
                            + jac[k, 3] * (q_next[3] - q_s[3])
                        )
                    for k in range(4):
                        q_s[k] = q_next[k]
                velocity = qd_next if stage == 4 else rates[min(stage, 3)]
                for attempt in range(1 if stage == 0 else 2):
                    if attempt == 1:  # Newton lost from the guess (a violent stage): from the step's start
                        for k in range(4):
                            guess[k] = x0[k]
                    s = _lane(geo, chain, lane, b, payload[b], q_s, velocity, tau[b], wrench[b], guess,
                              accelerations[min(stage, 3)], pose_s, rate_s, w, mats, stage < 4, kinematics[b],
                              stage == 0 and fresh[b] == 1)  # fmt: skip
                    if s != NO_ASSEMBLY:
                        break
                if s != OK:
                    break
                if stage == 0:
                    for k in range(4):
                        pose1[k], rate1[k], drift1[k], accel1[k] = pose_s[k], rate_s[k], w[_DRIFT, k], w[_XDD, k]
            if steps == 0:
                for k in range(4):
                    out[b, k] = accelerations[0, k] if s == OK else math.nan
                break
            if s != OK:
                status[b] = s
                fresh[b] = 0
                break
            for k in range(4):
                q[b, k], qd[b, k], pose[b, k], rate[b, k] = q_next[k], qd_next[k], pose_s[k], rate_s[k]
            fresh[b] = 1


def _geometry(geo: ChainGeometry) -> tuple:
    """The geometry as the kernel's tuple (its arrays and three floats)."""
    return (geo.ca, geo.sa, geo.signs, geo.kx, geo.ky, geo.kz, float(geo.la), float(geo.lf), float(geo.half))


def kinematics_cache(n_lanes: int) -> tuple[np.ndarray, np.ndarray]:
    """An empty cache of `n_lanes` lanes' kinematics for `advance`: (rows, validity), every lane invalid."""
    return np.empty((n_lanes, KINEMATICS_SIZE)), np.zeros(n_lanes, dtype=np.int64)


def acceleration(geo, chain, lane, payload, q, qd, tau, wrench, pose, kinematics, fresh) -> np.ndarray:
    """Q̈ [rad/s²] of every lane, shape (B, 4) (arguments as `advance`'s); NaN where it fails.

    The kinematics cache is read, not written.
    """
    out = np.full_like(q, np.nan)
    status = np.zeros(q.shape[0], dtype=np.int64)
    scratch = np.empty_like(q)
    _run(_geometry(geo), chain, lane, payload, q.copy(), qd.copy(), pose.copy(), scratch, tau, wrench, 0.0, 0, status,
         out, kinematics, fresh)  # fmt: skip
    return out


_NO_OUTPUT = np.empty((0, 4))


def advance(
    geo, chain, lane, payload, q, qd, pose, rate, tau, wrench, h: float, steps: int, status: np.ndarray,
    kinematics: np.ndarray, fresh: np.ndarray,
) -> None:  # fmt: skip
    """`steps` RK4 steps of h [s] for the lanes whose status is OK, in place.

    q, q̇, X, Ẋ (shapes (B, 4)) and status (B,), int64, are updated; a failed lane keeps
    the state before its failing step and gets its status. kinematics, fresh: the lanes'
    kinematics cache (`kinematics_cache`), valid for the current states or marked invalid;
    updated with the new states.
    """
    _run(_geometry(geo), chain, lane, payload, q, qd, pose, rate, tau, wrench, h, steps, status, _NO_OUTPUT,
         kinematics, fresh)  # fmt: skip
