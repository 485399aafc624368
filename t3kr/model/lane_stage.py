"""One lane's evaluation at one RK4 stage, compiled with numba (inlined into `lanes_numba`'s kernel).

At the stage's angles and rates: Newton on the four closures for the pose (from a guess),
the checks (closures met, parallel and serial singularity), the passive rates and drift, and,
with `dynamics`, every body's terms of the reduced dynamics and the accelerations they give
under the held torque. The formulas are `t3kr.model.lane_formulas`'; the scratch table `w`
and the matrix stack's rows are laid out here.
"""

from __future__ import annotations

import math

from t3kr.model import lane_formulas as formulas
from t3kr.model.assembly import MIN_REGULARITY
from t3kr.model.kinematics import SERIAL_MARGIN
from t3kr.model.lane_jit import inline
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
)
from t3kr.model.lanes_numpy import NEWTON_ITERATIONS, NEWTON_TOLERANCE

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

# Rows of a lane's scratch table w, shape (W_ROWS, 4): per-chain values (one column per chain),
# then 4-vectors; allocated once per call, not per lane. Rows _FX … _TRIG are the kinematics
# at q alone (_TRIG: cos ψ, sin ψ, unused, unused), the part a lane's cache keeps.
(_FX, _FY, _FZ, _FR, _FT, _RES, _APSI, _CQ, _SQ, _BD, _TRIG, _FR_D, _FT_D, _FZ_D, _THETA_D, _B_D, _RHO2, _ROOT_B,
 _FR_Q, _FT_Q, _FZ_Q, _RHS, DRIFT, XDD, _FORCE, _DELTA, _BIAS, _P_T, _P_B, _RHS_Q, _STEP,
 W_ROWS) = range(32)  # fmt: skip
# A lane's kinematics cache, shape (KINEMATICS_SIZE,): w's rows _FX … _TRIG, then A⁻¹'s 16 entries and det A.
_INV = 4 * (_TRIG + 1)
KINEMATICS_SIZE = _INV + 17
"""Length of a lane's row in the kinematics cache (`advance`'s `kinematics`)."""
# Matrices of the scratch stack, shape (MATRICES, 4, 4).
_M_POSE, _K_ROWS, JAC, _MASS, _M_J, MATRICES = range(6)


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
def evaluate_stage(
    geo, chain, lane, b, payload, q, qd, tau, wrench, guess, qdd, pose, rate, w, mats, dynamics, cache, cached
):
    """Lane b's pose, Ẋ and (if `dynamics`) q̈ at (q, q̇) under τ; returns its status (see `lanes_numpy`).

    w, mats: scratch arrays of shapes (W_ROWS, 4) and (MATRICES, 4, 4); with `dynamics`, w[DRIFT]
    and w[XDD] hold Ẍ at q̈ = 0 and Ẍ on return.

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
    drift = w[DRIFT]
    _apply(inv, w[_RHS, 0], w[_RHS, 1], w[_RHS, 2], w[_RHS, 3], drift)
    xdd, ydd, zdd, psidd = drift[0], drift[1], drift[2], drift[3]
    gravity, b_p = lane[GRAVITY, b], lane[PASSIVE_VISCOUS, b]
    m_pose, k_rows, jac, mass_matrix, m_j = mats[_M_POSE], mats[_K_ROWS], mats[JAC], mats[_MASS], mats[_M_J]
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
    _apply(inv, w[_BD, 0] * x[0], w[_BD, 1] * x[1], w[_BD, 2] * x[2], w[_BD, 3] * x[3], w[XDD])
    for k in range(4):
        w[XDD, k] += drift[k]
    return status
