"""The lanes' inverse dynamics, compiled: τ = M_a(q) q̈ + C_a(q, q̇) q̇ + G_a(q) of B lanes at B states.

The terms are those of the lanes' forward dynamics (`t3kr.model.lane_stage.evaluate_stage`,
the closed-form reduced dynamics of the closed chain): with zero torque, no friction and no
wrench, a stage leaves M_a (upper triangle) and −(C_a q̇ + G_a) in its scratch arrays, and
τ follows by one product. A lane whose weights come from another model (an inertia error
that the weights do not carry) has its gravity from a second lane of the tables, at rest.
Compiled on first use (~10 s, then cached on disk as `t3kr.model.lanes_numba`'s kernel);
without numba, `COMPILED` is False and the callers take another path.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from t3kr.model import assembly, kinematics, lane_jit, lane_stage, lane_tables, lanes_numpy
from t3kr.model import lane_formulas as formulas
from t3kr.model.kinematics import CENTRAL_POSE
from t3kr.model.lane_jit import kernel
from t3kr.model.lane_stage import _MASS, _RHS_Q, KINEMATICS_SIZE, MATRICES, W_ROWS, evaluate_stage
from t3kr.model.lane_tables import NO_ASSEMBLY, OK
from t3kr.model.lanes_numba import _geometry

COMPILED = lane_jit.COMPILED
"""Whether this kernel is compiled (numba is installed)."""


@kernel([sys.modules[__name__], lane_stage, formulas, lane_tables, lanes_numpy, lane_jit, assembly, kinematics])
def _run(geo, chain, lane, gravity_lane, central, q, qd, qdd, pose, out, status):
    """τ of every lane into `out` (B, 4); `pose` (B, 4) is Newton's guess, updated to the converged pose.

    Lane b is row b of the tables; if gravity_lane[b] >= 0, its gravity is that row's at
    (q[b], 0) and row b's own gravity is 0 (the caller's tables). A lane whose Newton fails
    from its guess tries again from `central`; a lane that still fails (or is singular, or
    not finite) gets its status and NaN torques.
    """
    w, mats = np.empty((W_ROWS, 4)), np.empty((MATRICES, 4, 4))
    cache = np.empty(KINEMATICS_SIZE)
    zeros, accel, guess = np.zeros(4), np.empty(4), np.empty(4)
    pose_s, rate_s, q_s, qd_s = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    for b in range(q.shape[0]):
        for k in range(4):
            guess[k], q_s[k], qd_s[k] = pose[b, k], q[b, k], qd[b, k]
        s = OK
        for attempt in range(2):
            if attempt == 1:
                for k in range(4):
                    guess[k] = central[k]
            s = evaluate_stage(geo, chain, lane, b, 0.0, q_s, qd_s, zeros, zeros, guess, accel, pose_s, rate_s, w,
                               mats, True, cache, False)  # fmt: skip
            if s != NO_ASSEMBLY:
                break
        status[b] = s
        if s != OK:
            for k in range(4):
                out[b, k] = math.nan
            continue
        mass, rhs = mats[_MASS], w[_RHS_Q]  # rhs = −(C q̇ + G): zero torque and friction
        for i in range(4):
            total = -rhs[i]
            for j in range(4):
                total += (mass[i, j] if i <= j else mass[j, i]) * qdd[b, j]
            out[b, i] = total
        for k in range(4):
            pose[b, k] = pose_s[k]
        g = gravity_lane[b]
        if g >= 0:
            s = evaluate_stage(geo, chain, lane, g, 0.0, q_s, zeros, zeros, zeros, pose_s, accel, guess, rate_s, w,
                               mats, True, cache, False)  # fmt: skip
            status[b] = s
            for i in range(4):
                out[b, i] = out[b, i] - w[_RHS_Q, i] if s == OK else math.nan


def inverse_dynamics(geometry, chain, lane, gravity_lane, q, qd, qdd, pose, out, status) -> None:
    """`_run` on the lanes' tables, the geometry a `ChainGeometry` (arguments as `_run`'s)."""
    _run(_geometry(geometry), chain, lane, gravity_lane, CENTRAL_POSE, q, qd, qdd, pose, out, status)
