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

from t3kr.model import assembly, kinematics, lane_jit, lane_stage, lane_tables, lanes_numpy
from t3kr.model import lane_formulas as formulas
from t3kr.model.lane_jit import kernel
from t3kr.model.lane_stage import DRIFT, JAC, KINEMATICS_SIZE, MATRICES, W_ROWS, XDD, evaluate_stage
from t3kr.model.lane_tables import NO_ASSEMBLY, NON_FINITE, NON_FINITE_TORQUE, OK, ChainGeometry

COMPILED = lane_jit.COMPILED
"""Whether this driver is compiled (numba is installed)."""


@kernel([sys.modules[__name__], lane_stage, formulas, lane_tables, lanes_numpy, lane_jit, assembly, kinematics])
def _run(geo, chain, lane, payload, q, qd, pose, rate, tau, wrench, h, steps, status, out, kinematics, fresh):
    """RK4 of every lane whose status is OK, `steps` steps of h [s], in place; a failure stops its lane.

    `rate` gets Ẋ = J q̇ at each lane's new state (the step's end computes it anyway).

    kinematics (B, KINEMATICS_SIZE), fresh (B,): lane b's kinematics at q[b] and whether they
    are valid (1) or not (0). The step's end computes them at the new angles, so the next
    step's first stage reads them instead of computing them again; a failed step leaves its
    lane's invalid. They do not depend on masses, payload, wrench or τ.

    A lane whose τ is not finite gets the status NON_FINITE_TORQUE and does not move.

    With steps = 0, only q̈ at the current states, into `out` (B, 4). One call site of `evaluate_stage`
    (the stages are a loop), so that inlining it costs one copy.
    """
    w, mats = np.empty((W_ROWS, 4)), np.empty((MATRICES, 4, 4))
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
                    jac = mats[JAC]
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
                    s = evaluate_stage(geo, chain, lane, b, payload[b], q_s, velocity, tau[b], wrench[b], guess,
                              accelerations[min(stage, 3)], pose_s, rate_s, w, mats, stage < 4, kinematics[b],
                              stage == 0 and fresh[b] == 1)  # fmt: skip
                    if s != NO_ASSEMBLY:
                        break
                if s != OK:
                    break
                if stage == 0:
                    for k in range(4):
                        pose1[k], rate1[k], drift1[k], accel1[k] = pose_s[k], rate_s[k], w[DRIFT, k], w[XDD, k]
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
