"""The numpy driver of `t3kr.model.lanes`: the closed-form dynamics vectorised over lanes.

Each formula of `t3kr.model.lane_formulas` is evaluated once on arrays: per-chain values
have shape (B, 4) (the 4 chains in columns), per-lane values (B, 1) or (B,). Python's cost
is per array operation (~1 µs, whatever B), so this driver pays off for many lanes; the
numba driver (`t3kr.model.lanes_numba`) runs the same formulas compiled, lane by lane.
"""

from __future__ import annotations

import numpy as np

from t3kr.model import lane_formulas as lf_
from t3kr.model.assembly import MIN_REGULARITY
from t3kr.model.kinematics import SERIAL_MARGIN
from t3kr.model.lane_tables import (
    ARM_AXIS,
    ARM_MX,
    ARM_MZ,
    COULOMB,
    EFFICIENCY,
    EXX,
    EYZ,
    FCX,
    FCY,
    FCZ,
    FOREARM_MASS,
    GRAVITY,
    IXX,
    IYZ,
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
    ChainGeometry,
)  # fmt: skip

NEWTON_TOLERANCE = 1e-14
"""Newton stops when every |½(|f_i|² − L_f²)| / L_f is below this [m] (as the plant's projection)."""
NEWTON_ITERATIONS = 20
"""Newton iterations before a lane's closures count as not met."""


def _closure(geo: ChainGeometry, pose: np.ndarray, cq: np.ndarray, sq: np.ndarray):
    cpsi, spsi = np.cos(pose[:, 3:4]), np.sin(pose[:, 3:4])
    parts = lf_.chain_closure(pose[:, 0:1], pose[:, 1:2], pose[:, 2:3], cpsi, spsi, cq, sq, geo.ca, geo.sa,
                              geo.signs, geo.kx, geo.ky, geo.kz, geo.la, geo.lf, geo.half)  # fmt: skip
    return (*parts, cpsi, spsi)


def _inverse(fx, fy, fz, a_psi):
    """A⁻¹ entries (row-major, each (B,)) and det A; row i of A = (f_x, f_y, f_z, a_ψ) of chain i."""
    entries = []
    for i in range(4):
        entries += [fx[:, i], fy[:, i], fz[:, i], a_psi[:, i]]
    return lf_.inverse4(*entries)


def _apply(inverse, vector: np.ndarray) -> np.ndarray:
    """A⁻¹ v, shape (B, 4), for A⁻¹ entries from `_inverse` and v of shape (B, 4)."""
    v0, v1, v2, v3 = vector[:, 0], vector[:, 1], vector[:, 2], vector[:, 3]
    rows = [inverse[4 * k] * v0 + inverse[4 * k + 1] * v1 + inverse[4 * k + 2] * v2 + inverse[4 * k + 3] * v3
            for k in range(4)]  # fmt: skip
    return np.stack(rows, axis=1)


def assemble(geo: ChainGeometry, q: np.ndarray, guess: np.ndarray, fallback: np.ndarray | None = None):
    """Newton on the closures from `guess`, all lanes together, then from `fallback` where it failed.

    Returns:
        (pose (B, 4), closure parts at it, cos q, sin q, converged (B,) bool).
    """
    pose, parts, cq, sq, converged = _newton(geo, q, guess)
    if fallback is None or converged.all():
        return pose, parts, cq, sq, converged
    again = _newton(geo, q, fallback)
    use = ~converged & again[4]
    pose = np.where(use[:, None], again[0], pose)
    parts = tuple(np.where(use[:, None], new, old) for new, old in zip(again[1], parts, strict=True))
    return pose, parts, cq, sq, converged | use


def _newton(geo: ChainGeometry, q: np.ndarray, guess: np.ndarray):
    cq, sq = np.cos(q), np.sin(q)
    pose = guess.copy()
    tolerance = NEWTON_TOLERANCE * geo.lf
    for iteration in range(NEWTON_ITERATIONS + 1):
        parts = _closure(geo, pose, cq, sq)
        fx, fy, fz, _, _, residual, a_psi, _, _ = parts
        converged = np.abs(residual).max(axis=1) < tolerance  # NaN: not converged
        if iteration == NEWTON_ITERATIONS or converged.all():
            break
        step = _apply(_inverse(fx, fy, fz, a_psi), residual)
        pose = np.where(converged[:, None], pose, pose - step)
    return pose, parts, cq, sq, converged


def evaluate(geo, chain, lane, payload, q, qd, tau, wrench, guess, *, dynamics: bool = True, fallback=None):
    """The closed mechanism and q̈ at B states.

    Args:
        geo: the shared geometry.
        chain: per-chain table, shape (CHAIN_FIELDS, B, 4).
        lane: per-lane table, shape (LANE_FIELDS, B).
        payload: payload masses [kg], shape (B,).
        q: actuated angles [rad], shape (B, 4).
        qd: actuated rates [rad/s], shape (B, 4).
        tau: drive torques [N·m], shape (B, 4).
        wrench: plate wrench (F_x, F_y, F_z [N], M_z [N·m]), shape (B, 4).
        guess: poses to start Newton from, shape (B, 4).
        dynamics: False to stop after the kinematics (q̈ is then None).
        fallback: poses to start Newton again from where it fails from `guess`, or None.

    Returns:
        (q̈ (B, 4) or None, X (B, 4), Ẋ (B, 4), status (B,) int: OK, NO_ASSEMBLY, PARALLEL,
        SERIAL or NON_FINITE, (Ẍ at q̈ = 0, Ẍ) (each (B, 4)) or None without `dynamics`).
    """
    with np.errstate(all="ignore"):  # a failed lane's NaN is reported by its status
        return _evaluate(geo, chain, lane, payload, q, qd, tau, wrench, guess, dynamics, fallback)


def _evaluate(geo, chain, lane, payload, q, qd, tau, wrench, guess, dynamics, fallback):
    la, lf, half, ca, sa, s = geo.la, geo.lf, geo.half, geo.ca, geo.sa, geo.signs
    pose, parts, cq, sq, converged = assemble(geo, q, guess, fallback)
    fx, fy, fz, fr, ft, _, a_psi, cpsi, spsi = parts
    inverse = _inverse(fx, fy, fz, a_psi)
    det = inverse[16]
    bd = -la * (sq * fr + cq * fz)
    norms = (fx * fx).sum(axis=1) * (fy * fy).sum(axis=1) * (fz * fz).sum(axis=1) * (a_psi * a_psi).sum(axis=1)
    regularity = np.abs(det) / np.sqrt(norms)
    serial = (np.abs(bd) / (la * lf)).min(axis=1)
    status = np.where(regularity > MIN_REGULARITY, OK, PARALLEL)
    status = np.where(serial < SERIAL_MARGIN, SERIAL, status)
    status = np.where(converged, status, NO_ASSEMBLY)
    pose_rate = _apply(inverse, bd * qd)
    status = np.where((status == OK) & ~np.isfinite(pose_rate).all(axis=1), NON_FINITE, status)
    if not dynamics:
        return None, pose, pose_rate, status, None
    xd, yd, zd, psid = (pose_rate[:, k : k + 1] for k in range(4))
    fr_d, ft_d, fz_d, theta_d, b_d, rho2, root_b = lf_.chain_rates(
        xd, yd, zd, psid, qd, cpsi, spsi, cq, sq, fr, ft, fz, ca, sa, s, la, lf, half
    )
    rhs, fr_q, ft_q, fz_q = lf_.chain_drift_rhs(psid, qd, cpsi, spsi, cq, sq, fr, ft, fz, fr_d, ft_d, fz_d,
                                                ca, sa, s, la, half)  # fmt: skip
    drift = _apply(inverse, rhs)
    xdd, ydd, zdd, psidd = (drift[:, k : k + 1] for k in range(4))
    theta_dd, b_dd = lf_.chain_drift(xdd, ydd, zdd, psidd, cpsi, spsi, fr, ft, fz, fr_d, ft_d, fz_d,
                                     fr_q, ft_q, fz_q, theta_d, rho2, root_b, ca, sa, s, half)  # fmt: skip
    cb, sb, ct, st, c_a, s_a = lf_.forearm_orientation(cq, sq, fr, ft, fz, rho2, root_b, lf)
    g_lane = lane[GRAVITY][:, None]
    mass, cx, cy, cz = chain[FOREARM_MASS], chain[FCX], chain[FCY], chain[FCZ]
    t_q, t_t, t_b = lf_.forearm_wrench(qd, 0.0, theta_d, b_d, theta_dd, b_dd, cb, sb, ct, st, c_a, s_a, la,
                                       g_lane, mass, cx, cy, cz, *chain[IXX : IYZ + 1])  # fmt: skip
    # Elbow friction: −b_p ȧ on elbow_a (ȧ = θ̇ − q̇, so +b_p ȧ on q), −b_p ḃ on elbow_b.
    b_p = lane[PASSIVE_VISCOUS][:, None]
    a_d = theta_d - qd
    t_q = t_q - b_p * a_d + g_lane * (-cq * chain[ARM_MX] - sq * chain[ARM_MZ])
    t_t = t_t + b_p * a_d
    t_b = t_b + b_p * b_d
    m_qq, m_qt, m_qb, m_tt, m_tb, m_bb = lf_.forearm_inertia(cb, sb, c_a, s_a, la, mass, cx, cy, cz,
                                                             *chain[EXX : EYZ + 1])  # fmt: skip
    m_qq = m_qq + chain[ARM_AXIS]
    p, ptx, pty, ptz, ptpsi, pbx, pby, pbpsi = lf_.chain_coefficients(cpsi, spsi, cq, sq, fr, fz, rho2, root_b,
                                                                      ca, sa, s, la, half)  # fmt: skip
    p_theta = np.stack([ptx, pty, ptz, ptpsi], axis=2)  # (B, 4 chains, 4 pose)
    p_b = np.stack([pbx, pby, np.zeros_like(pbx), pbpsi], axis=2)
    delta = m_qq + 2.0 * p * m_qt + p * p * m_tt
    k_rows = (m_qt + p * m_tt)[:, :, None] * p_theta + (m_qb + p * m_tb)[:, :, None] * p_b
    # Pose-space inertia: the plate's, then each forearm's through (P_θ, P_b).
    m_pose = np.einsum("bi,bij,bik->bjk", m_tt, p_theta, p_theta) + np.einsum("bi,bij,bik->bjk", m_bb, p_b, p_b)
    cross = np.einsum("bi,bij,bik->bjk", m_tb, p_theta, p_b)
    m_pose += cross + cross.transpose(0, 2, 1)
    plate_mass = lane[PLATE_MASS] + payload
    hx_body = lane[PLATE_HX] + payload * lane[PAYLOAD_X]
    hy_body = lane[PLATE_HY] + payload * lane[PAYLOAD_Y]
    izz = lane[PLATE_IZZ] + payload * (lane[PAYLOAD_X] ** 2 + lane[PAYLOAD_Y] ** 2)
    c0, s0 = cpsi[:, 0], spsi[:, 0]
    hx, hy = c0 * hx_body - s0 * hy_body, s0 * hx_body + c0 * hy_body
    for k in range(3):
        m_pose[:, k, k] += plate_mass
    m_pose[:, 0, 3] -= hy
    m_pose[:, 3, 0] -= hy
    m_pose[:, 1, 3] += hx
    m_pose[:, 3, 1] += hx
    m_pose[:, 3, 3] += izz
    psid0, psidd0 = psid[:, 0], psidd[:, 0]
    force = np.stack(
        [
            plate_mass * xdd[:, 0] - hy * psidd0 - psid0 * psid0 * hx,
            plate_mass * ydd[:, 0] + hx * psidd0 - psid0 * psid0 * hy,
            plate_mass * (zdd[:, 0] + lane[GRAVITY]),
            -hy * xdd[:, 0] + hx * ydd[:, 0] + izz * psidd0,
        ],
        axis=1,
    )
    force += (t_t[:, :, None] * p_theta + t_b[:, :, None] * p_b).sum(axis=1) - wrench
    inverse_matrix = np.stack(inverse[:16], axis=1).reshape(-1, 4, 4)
    jac = inverse_matrix * bd[:, None, :]
    k_j = k_rows @ jac
    mass_matrix = jac.transpose(0, 2, 1) @ (m_pose @ jac) + k_j + k_j.transpose(0, 2, 1)
    diagonal = np.arange(4)
    mass_matrix[:, diagonal, diagonal] += delta
    bias = t_q + p * t_t + bd * np.einsum("bkj,bk->bj", inverse_matrix, force)
    friction = lf_.friction_torque(qd, tau, *(lane[k][:, None] for k in range(COULOMB, EFFICIENCY + 1)))
    rhs_q = tau - friction - bias
    m = mass_matrix
    qdd = lf_.cholesky_solve4(m[:, 0, 0], m[:, 0, 1], m[:, 0, 2], m[:, 0, 3], m[:, 1, 1], m[:, 1, 2], m[:, 1, 3],
                              m[:, 2, 2], m[:, 2, 3], m[:, 3, 3], *(rhs_q[:, k] for k in range(4)))  # fmt: skip
    qdd = np.stack(qdd, axis=1)
    status = np.where((status == OK) & ~np.isfinite(qdd).all(axis=1), NON_FINITE, status)
    return qdd, pose, pose_rate, status, (drift, _apply(inverse, bd * qdd) + drift)


def rk4_step(geo, chain, lane, payload, q, qd, pose, tau, wrench, h: float):
    """One RK4 step of length h [s] of every lane, τ held (the scheme of `t3kr.engine.integration.rk4_step`).

    Newton starts each stage from the pose along the stage's offset δ of q to second order,
    X₁ + J δ + ½ D(δ, δ) from the first stage's Ẋ and Ẍ (again from the step's start pose
    where that fails), and the step ends with the assembly at the new angles.

    Returns:
        (q, q̇, X) after the step, shapes (B, 4), and the status (B,): the first failure of
        a lane's stages or of its final assembly (OK if none).
    """
    half_h, eighth_h2 = 0.5 * h, h * h / 8.0
    args = (geo, chain, lane, payload)
    a1, pose1, rate1, status, (drift1, accel1) = evaluate(*args, q, qd, tau, wrench, pose)
    v2 = qd + half_h * a1
    guess = pose1 + half_h * rate1 + eighth_h2 * drift1
    a2, _, _, status2, _ = evaluate(*args, q + half_h * qd, v2, tau, wrench, guess, fallback=pose)
    v3 = qd + half_h * a2
    guess = pose1 + half_h * rate1 + eighth_h2 * (2.0 * accel1 - drift1)
    a3, _, _, status3, _ = evaluate(*args, q + half_h * v2, v3, tau, wrench, guess, fallback=pose)
    v4 = qd + h * a3
    guess = pose1 + h * rate1 + 4.0 * eighth_h2 * accel1
    a4, pose4, _, status4, _ = evaluate(*args, q + h * v3, v4, tau, wrench, guess, fallback=pose)
    sixth = h / 6.0
    with np.errstate(all="ignore"):
        q_next = q + sixth * (qd + 2.0 * (v2 + v3) + v4)
        qd_next = qd + sixth * (a1 + 2.0 * (a2 + a3) + a4)
    finite = np.isfinite(q_next).all(axis=1) & np.isfinite(qd_next).all(axis=1)
    _, pose_next, _, status5, _ = evaluate(*args, q_next, qd_next, tau, wrench, pose4, dynamics=False, fallback=pose)
    for later in (status2, status3, status4, np.where(finite, status5, NON_FINITE)):
        status = np.where(status == OK, later, status)
    return q_next, qd_next, pose_next, status
