"""Prototype: the lanes' dynamics in JAX (`jax.vmap` over lanes, `jax.jit`), measured against numba.

Not part of the toolkit: this is the third compute path tried for `t3kr.model.lanes`
(numpy and numba ship there). The formulas are `t3kr.model.lane_formulas`' own source,
executed again with JAX's `exp`, `sqrt`, `tanh` (they are plain arithmetic); the driver
mirrors `t3kr.model.lanes_numpy` for one lane, with Newton as a `lax.while_loop`, and
`jax.vmap` maps it over the lanes. `main` checks it against `T3KRLanes` (numpy) and prints
its cost per lane next to the floor, as `benchmarks/bench_lane_dynamics.py` does.

Needs jax (CPU): pip install "jax[cpu]". Run: python benchmarks/prototypes/lanes_jax.py
"""

from __future__ import annotations

import inspect
import sys
import time
import types
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench_lane_dynamics import floor_s, lanes_setup, per_call_s  # noqa: E402

from t3kr.model import lane_formulas  # noqa: E402
from t3kr.model.assembly import MIN_REGULARITY  # noqa: E402
from t3kr.model.kinematics import SERIAL_MARGIN  # noqa: E402
from t3kr.model.lane_tables import (  # noqa: E402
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
)
from t3kr.model.lanes import T3KRLanes  # noqa: E402
from t3kr.model.lanes_numpy import NEWTON_ITERATIONS, NEWTON_TOLERANCE  # noqa: E402


def _jax_formulas() -> types.ModuleType:
    """`lane_formulas` executed again with JAX's elementary functions."""
    source = inspect.getsource(lane_formulas).replace(
        "from numpy import exp, sqrt, tanh", "from jax.numpy import exp, sqrt, tanh"
    )
    module = types.ModuleType("lane_formulas_jax")
    exec(compile(source, "lane_formulas_jax", "exec"), module.__dict__)  # noqa: S102 - our own source
    return module


F = _jax_formulas()


def _apply(inv, v):
    return jnp.stack([inv[4 * k] * v[0] + inv[4 * k + 1] * v[1] + inv[4 * k + 2] * v[2] + inv[4 * k + 3] * v[3]
                      for k in range(4)])  # fmt: skip


def _inverse(fx, fy, fz, a_psi):
    entries = []
    for i in range(4):
        entries += [fx[i], fy[i], fz[i], a_psi[i]]
    return F.inverse4(*entries)


def make_lane_functions(geo):
    """(kinematics, dynamics) of one lane, closures over the shared geometry."""
    ca, sa, s, kx, ky, kz = (jnp.asarray(a) for a in (geo.ca, geo.sa, geo.signs, geo.kx, geo.ky, geo.kz))
    la, lf, half = geo.la, geo.lf, geo.half
    tolerance = NEWTON_TOLERANCE * lf

    def closure(pose, cq, sq):
        cpsi, spsi = jnp.cos(pose[3]), jnp.sin(pose[3])
        parts = F.chain_closure(pose[0], pose[1], pose[2], cpsi, spsi, cq, sq, ca, sa, s, kx, ky, kz, la, lf, half)
        return (*parts, cpsi, spsi)

    def kinematics(q, qd, guess):
        cq, sq = jnp.cos(q), jnp.sin(q)

        def unmet(state):
            pose, iteration = state
            residual = closure(pose, cq, sq)[5]
            return ~(jnp.max(jnp.abs(residual)) < tolerance) & (iteration < NEWTON_ITERATIONS)

        def newton_step(state):
            pose, iteration = state
            fx, fy, fz, _, _, residual, a_psi, _, _ = closure(pose, cq, sq)
            return pose - _apply(_inverse(fx, fy, fz, a_psi), residual), iteration + 1

        pose, _ = jax.lax.while_loop(unmet, newton_step, (guess, 0))
        parts = closure(pose, cq, sq)
        fx, fy, fz, fr, ft, residual, a_psi, cpsi, spsi = parts
        inverse = _inverse(fx, fy, fz, a_psi)
        bd = -la * (sq * fr + cq * fz)
        norms = jnp.sum(fx * fx) * jnp.sum(fy * fy) * jnp.sum(fz * fz) * jnp.sum(a_psi * a_psi)
        rate = _apply(inverse, bd * qd)
        status = jnp.where(jnp.abs(inverse[16]) / jnp.sqrt(norms) > MIN_REGULARITY, OK, PARALLEL)
        status = jnp.where(jnp.min(jnp.abs(bd)) / (la * lf) < SERIAL_MARGIN, SERIAL, status)
        status = jnp.where(jnp.max(jnp.abs(residual)) < tolerance, status, NO_ASSEMBLY)
        status = jnp.where((status == OK) & ~jnp.all(jnp.isfinite(rate)), NON_FINITE, status)
        return pose, rate, status, (cq, sq, parts, inverse, bd)

    def dynamics(chain, lane, payload, q, qd, tau, wrench, guess):
        pose, rate, status, (cq, sq, parts, inverse, bd) = kinematics(q, qd, guess)
        fx, fy, fz, fr, ft, _, a_psi, cpsi, spsi = parts
        xd, yd, zd, psid = rate[0], rate[1], rate[2], rate[3]
        fr_d, ft_d, fz_d, theta_d, b_d, rho2, root_b = F.chain_rates(
            xd, yd, zd, psid, qd, cpsi, spsi, cq, sq, fr, ft, fz, ca, sa, s, la, lf, half
        )
        rhs, fr_q, ft_q, fz_q = F.chain_drift_rhs(
            psid, qd, cpsi, spsi, cq, sq, fr, ft, fz, fr_d, ft_d, fz_d, ca, sa, s, la, half
        )
        drift = _apply(inverse, rhs)
        xdd, ydd, zdd, psidd = drift[0], drift[1], drift[2], drift[3]
        theta_dd, b_dd = F.chain_drift(xdd, ydd, zdd, psidd, cpsi, spsi, fr, ft, fz, fr_d, ft_d, fz_d,
                                       fr_q, ft_q, fz_q, theta_d, rho2, root_b, ca, sa, s, half)  # fmt: skip
        cb, sb, ct, st, c_a, s_a = F.forearm_orientation(cq, sq, fr, ft, fz, rho2, root_b, lf)
        g = lane[GRAVITY]
        mass, cx, cy, cz = chain[FOREARM_MASS], chain[FCX], chain[FCY], chain[FCZ]
        t_q, t_t, t_b = F.forearm_wrench(qd, 0.0, theta_d, b_d, theta_dd, b_dd, cb, sb, ct, st, c_a, s_a, la, g,
                                         mass, cx, cy, cz, *chain[IXX : IYZ + 1])  # fmt: skip
        b_p = lane[PASSIVE_VISCOUS]
        a_d = theta_d - qd
        t_q = t_q - b_p * a_d + g * (-cq * chain[ARM_MX] - sq * chain[ARM_MZ])
        t_t = t_t + b_p * a_d
        t_b = t_b + b_p * b_d
        m_qq, m_qt, m_qb, m_tt, m_tb, m_bb = F.forearm_inertia(cb, sb, c_a, s_a, la, mass, cx, cy, cz,
                                                               *chain[EXX : EYZ + 1])  # fmt: skip
        m_qq = m_qq + chain[ARM_AXIS]
        p, ptx, pty, ptz, ptpsi, pbx, pby, pbpsi = F.chain_coefficients(cpsi, spsi, cq, sq, fr, fz, rho2, root_b,
                                                                        ca, sa, s, la, half)  # fmt: skip
        p_theta = jnp.stack([ptx, pty, ptz, ptpsi], axis=1)  # (chains, pose)
        p_b = jnp.stack([pbx, pby, jnp.zeros_like(pbx), pbpsi], axis=1)
        delta = m_qq + 2.0 * p * m_qt + p * p * m_tt
        k_rows = (m_qt + p * m_tt)[:, None] * p_theta + (m_qb + p * m_tb)[:, None] * p_b
        cross = jnp.einsum("i,ij,ik->jk", m_tb, p_theta, p_b)
        m_pose = jnp.einsum("i,ij,ik->jk", m_tt, p_theta, p_theta) + jnp.einsum("i,ij,ik->jk", m_bb, p_b, p_b)
        m_pose = m_pose + cross + cross.T
        plate_mass = lane[PLATE_MASS] + payload
        hx_body = lane[PLATE_HX] + payload * lane[PAYLOAD_X]
        hy_body = lane[PLATE_HY] + payload * lane[PAYLOAD_Y]
        izz = lane[PLATE_IZZ] + payload * (lane[PAYLOAD_X] ** 2 + lane[PAYLOAD_Y] ** 2)
        hx, hy = cpsi * hx_body - spsi * hy_body, spsi * hx_body + cpsi * hy_body
        zero = jnp.zeros_like(hx)
        plate = jnp.array(
            [
                [plate_mass, zero, zero, -hy],
                [zero, plate_mass, zero, hx],
                [zero, zero, plate_mass, zero],
                [-hy, hx, zero, izz],
            ]
        )
        m_pose = m_pose + plate
        force = plate @ drift + jnp.stack([-psid * psid * hx, -psid * psid * hy, plate_mass * g, zero])
        force = force + (t_t[:, None] * p_theta + t_b[:, None] * p_b).sum(axis=0) - wrench
        inverse_matrix = jnp.stack(inverse[:16]).reshape(4, 4)
        jac = inverse_matrix * bd[None, :]
        k_j = k_rows @ jac
        mass_matrix = jac.T @ m_pose @ jac + k_j + k_j.T + jnp.diag(delta)
        bias = t_q + p * t_t + bd * (inverse_matrix.T @ force)
        friction = F.friction_torque(qd, tau, *(lane[k] for k in range(COULOMB, EFFICIENCY + 1)))
        m, b = mass_matrix, tau - friction - bias
        qdd = jnp.stack(F.cholesky_solve4(m[0, 0], m[0, 1], m[0, 2], m[0, 3], m[1, 1], m[1, 2], m[1, 3], m[2, 2],
                                          m[2, 3], m[3, 3], b[0], b[1], b[2], b[3]))  # fmt: skip
        status = jnp.where((status == OK) & ~jnp.all(jnp.isfinite(qdd)), NON_FINITE, status)
        return qdd, pose, rate, status, drift, _apply(inverse, bd * qdd) + drift

    return kinematics, dynamics


def make_step(geo, h: float):
    """(acceleration, rk4_step) over all lanes, jitted; the tables' lane axes are mapped by vmap."""
    kinematics, dynamics = make_lane_functions(geo)
    half_h, eighth_h2, sixth = 0.5 * h, h * h / 8.0, h / 6.0

    def rk4_lane(chain, lane, payload, q, qd, pose, tau, wrench):
        a1, pose1, rate1, status, drift1, accel1 = dynamics(chain, lane, payload, q, qd, tau, wrench, pose)
        v2 = qd + half_h * a1
        a2, *_, s2, _, _ = dynamics(chain, lane, payload, q + half_h * qd, v2, tau, wrench,
                                    pose1 + half_h * rate1 + eighth_h2 * drift1)  # fmt: skip
        v3 = qd + half_h * a2
        a3, *_, s3, _, _ = dynamics(chain, lane, payload, q + half_h * v2, v3, tau, wrench,
                                    pose1 + half_h * rate1 + eighth_h2 * (2.0 * accel1 - drift1))  # fmt: skip
        v4 = qd + h * a3
        a4, pose4, _, s4, _, _ = dynamics(chain, lane, payload, q + h * v3, v4, tau, wrench,
                                          pose1 + h * rate1 + 4.0 * eighth_h2 * accel1)  # fmt: skip
        q_next = q + sixth * (qd + 2.0 * (v2 + v3) + v4)
        qd_next = qd + sixth * (a1 + 2.0 * (a2 + a3) + a4)
        pose_next, _, s5, _ = kinematics(q_next, qd_next, pose4)
        for later in (s2, s3, s4, s5):
            status = jnp.where(status == OK, later, status)
        moved = status == OK
        return (jnp.where(moved, q_next, q), jnp.where(moved, qd_next, qd), jnp.where(moved, pose_next, pose), status)

    def acceleration_lane(chain, lane, payload, q, qd, pose, tau, wrench):
        return dynamics(chain, lane, payload, q, qd, tau, wrench, pose)[0]

    axes = (1, 1, 0, 0, 0, 0, 0, 0)
    return jax.jit(jax.vmap(acceleration_lane, in_axes=axes)), jax.jit(jax.vmap(rk4_lane, in_axes=axes))


def measure(n_lanes: int) -> tuple[float, float, float, float]:
    """(acceleration, one RK4 step) per lane [s], the compile time [s] and |Δq| against numpy after one step."""
    params, q, qd, tau = lanes_setup(n_lanes)
    reference = T3KRLanes(params, backend="numpy")
    reference.reset(q, qd)
    start = time.perf_counter()
    acceleration, step = make_step(reference._geometry, 1e-3)
    args = (reference._chain, reference._lane, reference._payload, q, qd, reference.pose, tau, reference.plate_wrench)
    jax.block_until_ready(acceleration(*args))
    jax.block_until_ready(step(*args))
    compiled = time.perf_counter() - start
    if not np.allclose(np.asarray(acceleration(*args)), reference.acceleration(tau), rtol=1e-10, atol=1e-9):
        raise AssertionError("the JAX lanes' q̈ differs from T3KRLanes'")
    reference.advance(tau, 1e-3)
    gap = float(np.abs(np.asarray(step(*args)[0]) - reference.q).max())
    repeat = max(3, 2000 // n_lanes)
    accel_time = per_call_s(lambda: jax.block_until_ready(acceleration(*args)), repeat) / n_lanes
    step_time = per_call_s(lambda: jax.block_until_ready(step(*args)), min(repeat, 200)) / n_lanes
    return accel_time, step_time, compiled, gap


def main() -> int:
    floor = floor_s()
    print(f"floor: one pin.constraintDynamics call = {floor * 1e6:.2f} µs")
    print(f"{'B':>6}{'accel µs':>11}{'× floor':>9}{'step µs':>11}{'× 4 floors':>12}{'compile s':>11}{'max |Δq|':>11}")
    for n_lanes in (1, 10, 100, 1000):
        accel_time, step_time, compiled, gap = measure(n_lanes)
        print(
            f"{n_lanes:>6}{accel_time * 1e6:>11.3f}{accel_time / floor:>9.4f}{step_time * 1e6:>11.3f}"
            f"{step_time / (4 * floor):>12.4f}{compiled:>11.2f}{gap:>11.1e}"
        )
    print(f"jax {jax.__version__} on {jax.devices()[0].platform}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
