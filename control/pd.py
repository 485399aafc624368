"""PD joint control, optionally with gravity compensation along the reference (a baseline)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from ._lane_state import stack_tables, take_table
from ._validation import Gains, GainSpace, GainValue
from .base import _TrackingBase
from .model import DynamicsModel, gravity_torque
from .reference import JointReference


@dataclass(frozen=True, eq=False)
class PdGains(Gains):
    """Gains of the joint PD, in torque units.

    Each field is a float or a per-joint vector of shape (n,). The defaults are
    critically damped at 50 rad/s for a joint inertia of 1 kg·m² (the T3KR's
    joint-space inertia is roughly 0.6–2.7 kg·m²): Kp = 50², Kd = 2·50.

    Attributes:
        Kp: proportional gain [N·m/rad], > 0.
        Kd: derivative gain [N·m·s/rad], > 0.
    """

    Kp: GainValue = 2500.0
    Kd: GainValue = 100.0

    _positive: ClassVar[tuple[str, ...]] = ("Kp", "Kd")


def pd_torque(gains: PdGains, e1: np.ndarray, e1_dot: np.ndarray) -> np.ndarray:
    """τ = Kp e1 + Kd ė1 [N·m], shape (n,), for errors e1 [rad] and ė1 [rad/s] of shape (n,)."""
    return gains.Kp * e1 + gains.Kd * e1_dot


class PdController(_TrackingBase[PdGains]):
    """τ = Kp e1 + Kd ė1 (+ G(q_d) if a model is given).

    Args:
        gains: PD gains.
        model: if given, the gravity torque G(q_d[k]) along the reference is
            precomputed at reset and added (PD with gravity compensation);
            if None, a plain PD.

    Gain space (``GAIN_SPACE``, log-uniform, one value for every joint): a joint of
    inertia m critically damped at ω has Kp = mω², Kd = 2mω; the bounds hold ω from 5 to
    500 rad/s (half the rate of a 1 kHz loop) for m over the T3KR's 0.6–2.7 kg·m²:

    - Kp: [10, 1e6] N·m/rad: mω² from 15 to 6.8e5.
    - Kd: [1, 3000] N·m·s/rad: 2mω from 6 to 2700.
    """

    name = "pd"
    GAIN_SPACE: ClassVar[GainSpace] = MappingProxyType({"Kp": (10.0, 1e6), "Kd": (1.0, 3000.0)})

    def __init__(self, gains: PdGains | None = None, model: DynamicsModel | None = None) -> None:
        super().__init__()
        self.gains = PdGains() if gains is None else gains
        self.model = model

    def _on_reset(self, reference: JointReference) -> None:
        self._gravity = None if self.model is None else gravity_torque(self.model, reference)

    def _on_reset_lanes(self, reference: JointReference, lanes: Sequence[Any]) -> None:
        tables = [lane._gravity for lane in lanes]
        if all(table is None for table in tables):
            self._gravity = None
        else:  # a lane without a model adds zeros (x + 0.0 == x)
            zeros = np.zeros(reference.q.shape)
            self._gravity = stack_tables([zeros if table is None else table for table in tables])

    def _on_keep_lanes(self, index: np.ndarray) -> None:
        self._gravity = None if self._gravity is None else take_table(self._gravity, index)

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torque for sample k (see :class:`~t3kr.control.Controller`)."""
        e1, e1_dot = self._errors(k, q, qd)
        tau = pd_torque(self.gains, e1, e1_dot)
        if self._gravity is not None:
            tau += self._gravity[k]
        return tau
