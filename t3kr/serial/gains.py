"""Carry the paper's gains from the T3KR over to another robot, joint by joint.

The paper's gains (Table 2) were tuned on the T3KR, whose joints see an inertia of about
`PAPER_JOINT_INERTIA`. On a joint of inertia m, a feedback torque K e2 gives the same
closed-loop dynamics (poles in 1/s) as on the T3KR when K is multiplied by
r = m / `PAPER_JOINT_INERTIA`; a model-free controller keeps its ratio of true to
assumed input gain when α is divided by r. `scale_gains` applies that one rule to every
controller:

| controller | × r | ÷ r | unchanged (1/s, rad/s² units) |
|---|---|---|---|
| ff-rise | Ks + 1, β | | λ, Λ |
| ff-st-smc | K1, K2, K3 | | λ |
| pd | Kp, Kd | | |
| irc | | α | λ, Λ, Ks, β (RISE in rad/s²) |
| ipid | | α | Kp, Ki, Kd |
| computed-torque | | | Kp, Kd |

The joint inertia is m_i = 1 / (M⁻¹)_ii, the inertia felt at joint i when the other
joints are free: (M⁻¹)_ii is the acceleration of joint i per unit of its own torque, the
α of the ultra-local model. `joint_inertias` takes it from the controllers' own model.

One exception: RISE's linear gain is Ks + 1 with Ks > 0, so it cannot be scaled below
1 + `KS_FLOOR`; where r (Ks + 1) − 1 < `KS_FLOOR`, Ks = `KS_FLOOR` (that joint's
feedback is then stiffer than the transfer asks, never softer).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from t3kr import checks
from t3kr.control import (
    ComputedTorqueGains,
    DynamicsModel,
    IpidGains,
    IrcGains,
    PdGains,
    RiseGains,
    StSmcGains,
)
from t3kr.errors import ParameterError

PAPER_JOINT_INERTIA = 1.377
"""Joint inertia the paper's gains were tuned for [kg·m²]: 1/(M⁻¹)_ii of the T3KR's
controller model (25% inertia error) at q = 0, the same on the four joints (checked
against the model in the tests)."""

KS_FLOOR = 0.1
"""Smallest Ks that `scale_gains` gives FF-RISE [N·m·s/rad]."""

Gains = IrcGains | RiseGains | StSmcGains | IpidGains | PdGains | ComputedTorqueGains
"""A gain set of one of the controllers of `GAIN_CLASSES`."""

GAIN_CLASSES: dict[str, type[Gains]] = {
    "irc": IrcGains,
    "ff-rise": RiseGains,
    "ff-st-smc": StSmcGains,
    "ipid": IpidGains,
    "pd": PdGains,
    "computed-torque": ComputedTorqueGains,
}
"""Gain set of each controller name of `t3kr.control.make_controller`."""

_TORQUE_FIELDS = {"ff-rise": ("beta",), "ff-st-smc": ("K1", "K2", "K3"), "pd": ("Kp", "Kd")}
_INVERSE_FIELDS = {"irc": ("alpha",), "ipid": ("alpha",)}


def joint_inertias(model: DynamicsModel, q: np.ndarray) -> np.ndarray:
    """Inertia felt at each joint, m_i = 1/(M(q)⁻¹)_ii [kg·m²], averaged over configurations.

    Args:
        model: joint-space model (the controllers' own).
        q: one configuration [rad], shape (n,), or several, shape (N, n).

    Returns:
        m, shape (n,).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return np.mean([1.0 / np.diag(np.linalg.inv(model.M(row))) for row in q], axis=0)


def scale_gains(
    name: str, joint_inertia: np.ndarray, reference_inertia: float = PAPER_JOINT_INERTIA, gains: Gains | None = None
) -> Gains:
    """The gains of controller `name` carried over to joints of inertia `joint_inertia`.

    Args:
        name: a controller name of `make_controller` ("irc", "ff-rise", ...).
        joint_inertia: m_i [kg·m²], shape (n,), > 0 (e.g. from `joint_inertias`).
        reference_inertia: the inertia the given gains were tuned for [kg·m²], > 0.
        gains: the gains to carry over (the paper's defaults if None).

    Returns:
        A gain set of the controller's class with per-joint vectors, shape (n,), for
        `make_controller(name, gains=...)`.

    Raises:
        ParameterError: unknown name, wrong gain class, or an inertia that is not > 0.
    """
    if name not in GAIN_CLASSES:
        raise ParameterError(f"unknown controller {name!r}; valid names: {', '.join(GAIN_CLASSES)}")
    cls = GAIN_CLASSES[name]
    gains = cls() if gains is None else gains
    if type(gains) is not cls:
        raise ParameterError(f"{name}: gains must be a {cls.__name__}, got {type(gains).__name__}")
    inertia = np.asarray(joint_inertia, dtype=float)
    if inertia.ndim != 1 or not np.all(np.isfinite(inertia) & (inertia > 0)):
        raise ParameterError(f"joint_inertia must be a vector of inertias > 0 kg·m², got {joint_inertia!r}")
    reference_inertia = checks.positive("reference_inertia", reference_inertia, "kg·m²")
    ratio = inertia / reference_inertia
    changes: dict[str, Any] = {}  # per-joint vectors; Any: `replace` of a union of gain classes
    for field in _TORQUE_FIELDS.get(name, ()):
        changes[field] = ratio * getattr(gains, field)
    for field in _INVERSE_FIELDS.get(name, ()):
        changes[field] = getattr(gains, field) / ratio
    if type(gains) is RiseGains:  # name == "ff-rise" (its exact class, checked above; IrcGains is a subclass)
        changes["Ks"] = np.maximum(ratio * (gains.Ks + 1.0) - 1.0, KS_FLOOR)
    return dataclasses.replace(gains, **changes)
