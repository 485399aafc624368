"""The paper's two pick-and-throw scenarios, ready to run with any controller.

    >>> scenario = Scenario(1)                    # 4.2 G, default conditions
    >>> run = scenario.run("irc", seed=0)
    >>> run.indices().rmse_x_mm

Conditions (all reported with every result): control rate, measurement noise, the
controllers' 25% inertia error, torque saturation (off by default), gear ratio, which
model the feedforward controllers get, the plant effects the models do not know (joint
friction, gearbox losses, encoder resolution, drive delay and lag, a disturbance on the
plate, heavy payloads; all off in the paper preset) and the discretisation choices that
change the comparison (the estimator's input term, where the feedforward is evaluated,
whether the estimator is told the applied torque). Presets: `t3kr.experiments.presets`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any, cast

import numpy as np

from t3kr.control import Algebraic, Controller, FiniteDifference, make_controller
from t3kr.engine.friction import FrictionCompensated
from t3kr.errors import ParameterError
from t3kr.experiments.conditions import FF_MODELS as FF_MODELS
from t3kr.experiments.conditions import PLANTS as PLANTS
from t3kr.experiments.conditions import Conditions as Conditions
from t3kr.experiments.conditions import EstimatorTerm
from t3kr.experiments.gain_sets import gains_dict
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import Saturation, simulate
from t3kr.model.codourey import CodoureyModel
from t3kr.model.parameters import RobotParameters
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR
from t3kr.trajectory.pick_and_throw import (
    PickAndThrowPlan,
    SampledReference,
    plan_pick_and_throw,
    sample_reference,
    scenario_task,
)

PAPER_CONTROLLERS = ("IRC", "FF-RISE", "FF-ST-SMC")
"""The three controllers of the paper's Table 3, by their display names."""

CONTROLLER_KEYS = {
    "IRC": "irc",
    "IRC-alg": "irc",
    "FF-RISE": "ff-rise",
    "FF-ST-SMC": "ff-st-smc",
    "iPID": "ipid",
    "CT": "computed-torque",
    "PD": "pd",
}
"""Display name → `make_controller` name."""

ALGEBRAIC_WINDOW = 5
"""Samples of the algebraic F estimator of "IRC-alg" (T = 4 ms at 1 kHz)."""

ALGEBRAIC_ALPHA = 0.6
"""α of "IRC-alg": Table 2's 1.6 is too large for this estimator's delay; 0.6 is the smallest
stable value of the scan in `studies/alpha_scan.py` (paper §5.4 step ii), with Table 2's
other gains."""

CONTROLLER_OPTIONS = {"IRC-alg": {"estimator": Algebraic(window=ALGEBRAIC_WINDOW), "alpha": ALGEBRAIC_ALPHA}}
"""Options that distinguish a display name from the plain `make_controller` one."""


def display_name(name: str) -> str:
    """The display name of a controller given by either name ("irc" → "IRC")."""
    for display, key in CONTROLLER_KEYS.items():
        if name in (display, key):
            return display
    raise ParameterError(f"unknown controller {name!r}; valid: {', '.join(CONTROLLER_KEYS)}")


class Scenario:
    """One scenario (1: 4.2 G, 2: 9 G) under given conditions.

    Builds once what every run shares: the robot, the plan, the joint reference at the
    control rate and the controllers' (uncertain) model.

    Args:
        number: 1 or 2.
        conditions: run conditions (defaults if None).
        params: robot parameters (defaults with the conditions' gear ratio if None).
    """

    def __init__(
        self, number: int, conditions: Conditions | None = None, params: RobotParameters | None = None
    ) -> None:
        self.number = number
        self.conditions = conditions or Conditions()
        base = params or RobotParameters()
        self.params = dataclasses.replace(
            base, drive=dataclasses.replace(base.drive, gear_ratio=self.conditions.gear_ratio)
        )
        self.robot = T3KR(self.params)
        task = scenario_task(number)
        if self.conditions.payload_masses is not None:
            task = dataclasses.replace(task, masses=tuple(float(m) for m in self.conditions.payload_masses))
        self.plan: PickAndThrowPlan = plan_pick_and_throw(task)
        self.reference: SampledReference = sample_reference(self.robot, self.plan, self.conditions.control_period)
        self.release_times = self.plan.release_times
        self.payload_schedule = self.plan.payload_schedule()
        if self.conditions.duration is not None:
            self._truncate(self.conditions.duration)
        self.model = self._feedforward_model()

    def _truncate(self, duration: float) -> None:
        """Keep the reference up to `duration` [s], and the releases and payload changes before it."""
        self.reference = self.reference.head(int(math.floor(duration / self.conditions.control_period + 1e-9)) + 1)
        end = float(self.reference.t[-1])
        self.release_times = self.release_times[self.release_times < end]
        self.payload_schedule = [(t, m) for t, m in self.payload_schedule if t < end]

    def with_model_conditions(self, conditions: Conditions) -> Scenario:
        """A copy under `conditions` sharing the robot, plan and reference (which `conditions` must not change)."""
        derived = copy.copy(self)
        derived.conditions = conditions
        derived.model = derived._feedforward_model()
        return derived

    def _feedforward_model(self) -> T3KR | CodoureyModel | FrictionCompensated:
        errors = self.conditions.group_inertia_errors
        uncertain = self.params.with_inertia_error(self.conditions.inertia_error).with_group_inertia_errors(**errors)
        if self.conditions.ff_model == "pinocchio":
            return T3KR(uncertain)
        if self.conditions.ff_model == "codourey":
            return CodoureyModel(uncertain)
        model = CodoureyModel(self.params, theta=np.asarray(self.conditions.identified_theta))
        if self.conditions.identified_friction is None:
            return model
        friction = np.asarray(self.conditions.identified_friction, dtype=float)
        return FrictionCompensated(model, friction[:4], friction[4:], self.conditions.friction_smoothing)

    @property
    def torque_limit(self) -> float:
        """Joint torque limit [N·m]."""
        return self.params.drive.joint_torque_limit

    def controller(self, name: str, **options: Any) -> Controller:
        """A controller by name ("irc" or "IRC", …) with the scenario's model and `options`."""
        display = display_name(name)
        defaults = dict(CONTROLLER_OPTIONS.get(display, {}))
        if "gains" in options:  # a full gain set replaces the display name's default gains
            defaults = {key: value for key, value in defaults.items() if key == "estimator"}
        key = CONTROLLER_KEYS[display]
        if (
            key in ("irc", "ipid")
            and "estimator" not in defaults
            and self.conditions.estimator_input_term != "previous"
        ):
            defaults["estimator"] = FiniteDifference(cast(EstimatorTerm, self.conditions.estimator_input_term))
        if key in ("ff-rise", "ff-st-smc") and self.conditions.feedforward_offset:
            defaults["feedforward_offset"] = self.conditions.feedforward_offset
        return make_controller(CONTROLLER_KEYS[display], model=self.model, **{**defaults, **options})

    def make_plant(self) -> Any:
        """A fresh plant of the conditions' engine for this scenario's robot.

        Raises:
            ParameterError: plant "mujoco" without the `mujoco` package installed, or with a
                plant effect that only the Pinocchio plant models (joint friction, a
                disturbance on the plate).
        """
        conditions = self.conditions
        if conditions.plant == "mujoco":
            unmodelled = [
                name
                for name, on in (
                    ("joint friction", not conditions.friction().is_zero),
                    ("a plate disturbance", bool(conditions.disturbances())),
                )
                if on
            ]
            if unmodelled:
                raise ParameterError(f"plant 'mujoco' does not model {' or '.join(unmodelled)}: use plant 'pinocchio'")
            try:
                from t3kr.mujoco import MujocoPlant
            except ImportError as error:
                raise ParameterError(
                    f"plant 'mujoco' needs the MuJoCo extra: pip install -e \".[mujoco]\" ({error})"
                ) from error
            return MujocoPlant(self.params)
        return T3KRPlant(self.params, step=conditions.plant_step, friction=conditions.friction())

    def run(
        self,
        name: str,
        seed: int = 0,
        controller: Controller | None = None,
        plant: T3KRPlant | None = None,
        **options: Any,
    ) -> Run:
        """Simulate one controller on this scenario with noise seed `seed`.

        `plant` replaces the scenario's plant (`make_plant()`: the conditions' engine).
        """
        controller = controller or self.controller(name, **options)
        conditions = self.conditions
        plant = plant or self.make_plant()
        metadata = {
            "scenario": self.number,
            "controller": display_name(name),
            "seed": int(seed),
            "conditions": conditions.as_dict()
            | ({"plant_settings": plant.settings} if hasattr(plant, "settings") else {}),
            "gains": gains_dict(gains) if dataclasses.is_dataclass(gains := getattr(controller, "gains", None)) else {},
            "target": list(self.plan.task.target),
            "masses": list(self.plan.task.masses),
            "acceleration_g": self.plan.task.acceleration_g,
        }
        return simulate(
            plant,
            controller,
            self.reference.joints,
            sensor=conditions.sensor(),
            rng=np.random.default_rng(seed),
            payload_schedule=self.payload_schedule,
            saturation=Saturation(self.torque_limit) if conditions.saturation else None,
            cartesian_reference=self.reference.pose,
            release_times=self.release_times,
            metadata=metadata,
            actuator=conditions.actuator(),
            disturbances=conditions.disturbances(),
            estimator_input=conditions.estimator_input,
        )
