"""The T3KR's exact reduced dynamics in closed form, as arithmetic on scalars or arrays.

Every function here is plain arithmetic (+, −, ×, ÷ and `math`-like `sqrt`), with no
indexing and no branch, so the same source serves two drivers of `t3kr.model.lanes`:
numpy, where each argument is an array over lanes (and chains, the 4 chains in the last
axis), and numba, where the functions are compiled and called on floats, one lane and one
chain at a time.

Coordinates (see `t3kr.model.kinematics`): pose X = [x, y, z, ψ]; per chain i the angle
α_i, its sub-plate sign s_i, the arm angle q_i, and the forearm vector f_i = B_i − E_i
(elbow to plate) in the chain's axes (e_r, e_t, e_z): (f_r, f_t, f_z). The chain's
tree joints are q_i, elbow_i_a and elbow_i_b (a universal joint at the elbow E_i). Here
the forearm's pitch θ = q + a (the angle of f in the (e_r, e_z) plane) replaces a; the
forearm's frame is R_z(α) R_y(θ) R_x(b) at E_i, its far end at (0, 0, −L_f).

Reduced dynamics. The closures make the passive rates linear in q̇ and Ẋ, with Ẋ = J q̇:
θ̇_i = p_i q̇_i + P_θ,i · Ẋ and ḃ_i = P_b,i · Ẋ (P in pose space: the point B_i moves with
[I₃, s_i V′(ψ)] Ẋ). So v = S q̇ and, with M_i the 3×3 inertia of chain i in (q, θ, b),
Sᵀ M S = diag(δ) + K J + (K J)ᵀ + Jᵀ M̃ J, where δ_i and the row K_i come from chain i and
M̃ is the plate's pose-space inertia plus each forearm's through (P_θ, P_b). The bias
(Coriolis, gravity, friction, wrench) is Sᵀ of the tree's inverse dynamics at q̈ = 0:
Newton–Euler of each forearm with its passive accelerations at q̈ = 0, the arms' weight,
and the plate's pose-space force, folded onto q by the same S. J = A⁻¹ diag(B) (A, B of
the velocity relation A Ẋ = B q̇), so Jᵀ y = B ∘ (A⁻ᵀ y).
"""

from __future__ import annotations

from numpy import exp, sqrt, tanh


def chain_closure(x, y, z, cpsi, spsi, cq, sq, ca, sa, s, kx, ky, kz, la, lf, half):
    """Forearm vector and closure row of a chain.

    Inputs, grouped by meaning:

    - x, y, z: TCP position [m].
    - cpsi, spsi: cos ψ, sin ψ.
    - cq, sq: cos q_i, sin q_i.
    - ca, sa: cos α_i, sin α_i.
    - s: sub-plate sign s_i (±1).
    - kx, ky, kz: constant part of B_i − A_i [m] (world axes).
    - la, lf: arm and forearm lengths [m].
    - half: half the sub-plate distance d/2 [m].

    Returns:
        (f_x, f_y, f_z, f_r, f_t, r, a_ψ): f_i in world and chain axes [m], the closure
        residual r = ½(|f_i|² − L_f²) [m²] and the ψ entry of row i of A [m²].
    """
    wx = x + s * (half * cpsi) + kx
    wy = y + s * (half * spsi) + ky
    fz = z + kz + la * sq
    fr = ca * wx + sa * wy - la * cq
    ft = ca * wy - sa * wx
    fx = ca * fr - sa * ft
    fy = sa * fr + ca * ft
    residual = 0.5 * (fx * fx + fy * fy + fz * fz - lf * lf)
    a_psi = s * (half * (cpsi * fy - spsi * fx))
    return fx, fy, fz, fr, ft, residual, a_psi


def inverse4(m00, m01, m02, m03, m10, m11, m12, m13, m20, m21, m22, m23, m30, m31, m32, m33):
    """Inverse of a 4×4 matrix by its 2×2 minors (Laplace expansion), and its determinant.

    Branch-free, so it vectorises; accurate for the well-conditioned matrices it is used on
    (the callers refuse a Hadamard ratio below `MIN_REGULARITY`).

    Returns:
        (b00, b01, …, b33, det): the 16 entries of the inverse, row-major, then det.
    """
    s0 = m00 * m11 - m10 * m01
    s1 = m00 * m12 - m10 * m02
    s2 = m00 * m13 - m10 * m03
    s3 = m01 * m12 - m11 * m02
    s4 = m01 * m13 - m11 * m03
    s5 = m02 * m13 - m12 * m03
    c5 = m22 * m33 - m32 * m23
    c4 = m21 * m33 - m31 * m23
    c3 = m21 * m32 - m31 * m22
    c2 = m20 * m33 - m30 * m23
    c1 = m20 * m32 - m30 * m22
    c0 = m20 * m31 - m30 * m21
    det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0
    r = 1.0 / det
    return (
        (m11 * c5 - m12 * c4 + m13 * c3) * r,
        (-m01 * c5 + m02 * c4 - m03 * c3) * r,
        (m31 * s5 - m32 * s4 + m33 * s3) * r,
        (-m21 * s5 + m22 * s4 - m23 * s3) * r,
        (-m10 * c5 + m12 * c2 - m13 * c1) * r,
        (m00 * c5 - m02 * c2 + m03 * c1) * r,
        (-m30 * s5 + m32 * s2 - m33 * s1) * r,
        (m20 * s5 - m22 * s2 + m23 * s1) * r,
        (m10 * c4 - m11 * c2 + m13 * c0) * r,
        (-m00 * c4 + m01 * c2 - m03 * c0) * r,
        (m30 * s4 - m31 * s2 + m33 * s0) * r,
        (-m20 * s4 + m21 * s2 - m23 * s0) * r,
        (-m10 * c3 + m11 * c1 - m12 * c0) * r,
        (m00 * c3 - m01 * c1 + m02 * c0) * r,
        (-m30 * s3 + m31 * s1 - m32 * s0) * r,
        (m20 * s3 - m21 * s1 + m22 * s0) * r,
        det,
    )


def chain_rates(xd, yd, zd, psid, u, cpsi, spsi, cq, sq, fr, ft, fz, ca, sa, s, la, lf, half):
    """First-order terms of a chain at pose rate Ẋ and arm rate u = q̇_i.

    Returns:
        (ḟ_r, ḟ_t, ḟ_z, θ̇, ḃ, ρ², r_b): the forearm's rate in chain axes [m/s], the pitch
        and elbow_b rates [rad/s], ρ² = f_r² + f_z² [m²] and r_b = √(L_f² − f_t²) [m].
    """
    bx = xd - s * (half * spsi) * psid
    by = yd + s * (half * cpsi) * psid
    fr_d = ca * bx + sa * by + la * sq * u
    ft_d = ca * by - sa * bx
    fz_d = zd + la * cq * u
    rho2 = fr * fr + fz * fz
    root_b = sqrt(lf * lf - ft * ft)
    return fr_d, ft_d, fz_d, (fz * fr_d - fr * fz_d) / rho2, ft_d / root_b, rho2, root_b


def chain_drift_rhs(psid, u, cpsi, spsi, cq, sq, fr, ft, fz, fr_d, ft_d, fz_d, ca, sa, s, la, half):
    """Row i of the right side of A Ẍ₀ = rhs, Ẍ₀ the pose acceleration at q̈ = 0 [m²/s²].

    From d²/dt² ½|f_i|² = 0: rhs_i = −(|ḟ_i|² + f_i · f̈_i,q), f̈_q the part of f̈_i that
    holds without Ẍ and q̈ (the sub-plate's and the elbow's centripetal terms).

    Returns:
        (rhs_i, f̈_r,q, f̈_t,q, f̈_z,q).
    """
    psid2, u2 = psid * psid, u * u
    wx_q = -s * (half * cpsi) * psid2
    wy_q = -s * (half * spsi) * psid2
    fr_q = ca * wx_q + sa * wy_q + la * cq * u2
    ft_q = ca * wy_q - sa * wx_q
    fz_q = -la * sq * u2
    rhs = -(fr_d * fr_d + ft_d * ft_d + fz_d * fz_d + fr * fr_q + ft * ft_q + fz * fz_q)
    return rhs, fr_q, ft_q, fz_q


def chain_drift(xdd, ydd, zdd, psidd, cpsi, spsi, fr, ft, fz, fr_d, ft_d, fz_d, fr_q, ft_q, fz_q,
                theta_d, rho2, root_b, ca, sa, s, half):  # fmt: skip
    """Pitch and elbow_b accelerations θ̈₀, b̈₀ [rad/s²] at q̈ = 0, given Ẍ₀."""
    bx = xdd - s * (half * spsi) * psidd
    by = ydd + s * (half * cpsi) * psidd
    fr_dd = ca * bx + sa * by + fr_q
    ft_dd = ca * by - sa * bx + ft_q
    fz_dd = zdd + fz_q
    theta_dd = (fz * fr_dd - fr * fz_dd) / rho2 - 2.0 * theta_d * (fr * fr_d + fz * fz_d) / rho2
    b_dd = ft_dd / root_b + ft_d * ft_d * ft / (root_b * root_b * root_b)
    return theta_dd, b_dd


def forearm_orientation(cq, sq, fr, ft, fz, rho2, root_b, lf):
    """(c_b, s_b, c_θ, s_θ, c_a, s_a): cosines and sines of elbow_b, the pitch θ and elbow_a = θ − q."""
    rho = sqrt(rho2)
    cb, sb = root_b / lf, ft / lf
    ct, st = -fz / rho, -fr / rho
    return cb, sb, ct, st, ct * cq + st * sq, st * cq - ct * sq


def forearm_wrench(u, qdd, theta_d, b_d, theta_dd, b_dd, cb, sb, ct, st, c_a, s_a, la, gravity,
                   mass, cx, cy, cz, ixx, iyy, izz, ixy, ixz, iyz):  # fmt: skip
    """Newton–Euler of a forearm: the efforts its motion needs on (q, θ, b).

    The forearm moves with the arm rate u = q̇_i (its origin, the elbow, on the arm's
    circle), the pitch θ and elbow_b; everything is in the forearm's frame.

    Inputs, grouped by meaning:

    - u, qdd: arm rate [rad/s] and acceleration [rad/s²].
    - theta_d, b_d: pitch and elbow_b rates [rad/s].
    - theta_dd, b_dd: their accelerations [rad/s²].
    - cb, sb, ct, st, c_a, s_a: see `forearm_orientation`.
    - la: arm length [m].
    - gravity: g [m/s²] along −z.
    - mass: forearm mass [kg].
    - cx, cy, cz: its centre of mass in its frame [m].
    - ixx, iyy, izz, ixy, ixz, iyz: its inertia about the centre of mass, its frame [kg·m²].

    Returns:
        (τ_q, τ_θ, τ_b) [N·m]: τ_q the part of the arm joint's effort beyond τ_θ (the
        force at the elbow times L_a); the actuated joint carries τ_q + τ_θ, elbow_a τ_θ.
    """
    # Unit vectors in the forearm frame: arm y (the pitch axis), arm z, arm x, world z.
    zx, zy, zz = -s_a, c_a * sb, c_a * cb
    rx, ry, rz = c_a, s_a * sb, s_a * cb
    wx, wy, wz = -st, ct * sb, ct * cb
    ox, oy, oz = b_d, theta_d * cb, -theta_d * sb
    ax = b_dd
    ay = theta_dd * cb - theta_d * b_d * sb
    az = -theta_dd * sb - theta_d * b_d * cb
    u2 = u * u
    # Acceleration of the centre of mass: elbow + α × c + ω × (ω × c).
    vx, vy, vz = oy * cz - oz * cy, oz * cx - ox * cz, ox * cy - oy * cx
    acx = -la * (u2 * rx + qdd * zx) + (ay * cz - az * cy) + (oy * vz - oz * vy)
    acy = -la * (u2 * ry + qdd * zy) + (az * cx - ax * cz) + (oz * vx - ox * vz)
    acz = -la * (u2 * rz + qdd * zz) + (ax * cy - ay * cx) + (ox * vy - oy * vx)
    fx = mass * (acx + gravity * wx)
    fy = mass * (acy + gravity * wy)
    fz = mass * (acz + gravity * wz)
    # Moment about the elbow: I α + ω × I ω + c × f.
    lx = ixx * ox + ixy * oy + ixz * oz
    ly = ixy * ox + iyy * oy + iyz * oz
    lz = ixz * ox + iyz * oy + izz * oz
    nx = ixx * ax + ixy * ay + ixz * az + (oy * lz - oz * ly) + (cy * fz - cz * fy)
    ny = ixy * ax + iyy * ay + iyz * az + (oz * lx - ox * lz) + (cz * fx - cx * fz)
    nz = ixz * ax + iyz * ay + izz * az + (ox * ly - oy * lx) + (cx * fy - cy * fx)
    return -la * (fx * zx + fy * zy + fz * zz), cb * ny - sb * nz, nx


def forearm_inertia(cb, sb, c_a, s_a, la, mass, cx, cy, cz, exx, eyy, ezz, exy, exz, eyz):
    """Entries of a forearm's 3×3 inertia in (q, θ, b) [kg·m²].

    Inputs, grouped by meaning:

    - cb, sb, c_a, s_a: see `forearm_orientation`.
    - la: arm length [m].
    - mass: forearm mass [kg].
    - cx, cy, cz: its centre of mass in its frame [m].
    - exx, eyy, ezz, exy, exz, eyz: its inertia about the elbow (its frame's origin) [kg·m²].

    Returns:
        (M_qq, M_qθ, M_qb, M_θθ, M_θb, M_bb); M_qq is the forearm's share only (m L_a²).
    """
    # The arm joint moves the elbow by v = −L_a ẑ (ẑ the arm's z axis); θ and b only rotate.
    zx, zy, zz = -s_a, c_a * sb, c_a * cb
    m_qt = -mass * la * (zx * (cb * cz + sb * cy) - zy * sb * cx - zz * cb * cx)
    m_qb = -mass * la * (-zy * cz + zz * cy)
    m_tt = cb * cb * eyy - 2.0 * cb * sb * eyz + sb * sb * ezz
    m_tb = cb * exy - sb * exz
    return mass * la * la, m_qt, m_qb, m_tt, m_tb, exx


def chain_coefficients(cpsi, spsi, cq, sq, fr, fz, rho2, root_b, ca, sa, s, la, half):
    """The passive rates' coefficients: θ̇ = p q̇_i + P_θ · Ẋ, ḃ = P_b · Ẋ.

    Returns:
        (p, P_θx, P_θy, P_θz, P_θψ, P_bx, P_by, P_bψ) (P_bz = 0).
    """
    p = la * (fz * sq - fr * cq) / rho2
    g = fz / rho2
    theta_psi = s * half * g * (cpsi * sa - spsi * ca)
    b_psi = s * half * (spsi * sa + cpsi * ca) / root_b
    return p, g * ca, g * sa, -fr / rho2, theta_psi, -sa / root_b, ca / root_b, b_psi


def friction_torque(qd, tau, coulomb, viscous, stribeck, stribeck_velocity, smoothing_velocity, efficiency):
    """Actuated joint friction [N·m], as `t3kr.engine.friction.JointFriction.actuated_torque`.

    Inputs, grouped by meaning:

    - qd: joint rate [rad/s].
    - tau: drive torque [N·m] (the gear's mesh loss).
    - coulomb, viscous, stribeck, stribeck_velocity, smoothing_velocity, efficiency: the
      `JointFriction` fields (all zero but the velocities and η = 1: no friction).
    """
    ratio = qd / stribeck_velocity
    level = coulomb + (1.0 - efficiency) * abs(tau) + stribeck * exp(-(ratio * ratio))
    return level * tanh(qd / smoothing_velocity) + viscous * qd


def cholesky_solve4(m00, m01, m02, m03, m11, m12, m13, m22, m23, m33, b0, b1, b2, b3):
    """X with M x = b for a symmetric positive definite 4×4 M (upper triangle given), by Cholesky."""
    l00 = sqrt(m00)
    l10 = m01 / l00
    l20 = m02 / l00
    l30 = m03 / l00
    l11 = sqrt(m11 - l10 * l10)
    l21 = (m12 - l20 * l10) / l11
    l31 = (m13 - l30 * l10) / l11
    l22 = sqrt(m22 - l20 * l20 - l21 * l21)
    l32 = (m23 - l30 * l20 - l31 * l21) / l22
    l33 = sqrt(m33 - l30 * l30 - l31 * l31 - l32 * l32)
    y0 = b0 / l00
    y1 = (b1 - l10 * y0) / l11
    y2 = (b2 - l20 * y0 - l21 * y1) / l22
    y3 = (b3 - l30 * y0 - l31 * y1 - l32 * y2) / l33
    x3 = y3 / l33
    x2 = (y2 - l32 * x3) / l22
    x1 = (y1 - l21 * x2 - l31 * x3) / l11
    x0 = (y0 - l10 * x1 - l20 * x2 - l30 * x3) / l00
    return x0, x1, x2, x3
