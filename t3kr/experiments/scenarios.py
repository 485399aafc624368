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
from collections.abc import Mapping
from typing import Any

import numpy as np

from t3kr import checks
from t3kr.control import Controller
from t3kr.engine.friction import FrictionCompensated
from t3kr.errors import ParameterError
from t3kr.experiments.conditions import FF_MODELS as FF_MODELS
from t3kr.experiments.conditions import PLANTS as PLANTS
from t3kr.experiments.conditions import Conditions as Conditions
from t3kr.experiments.controllers import PAPER_CONTROLLERS as PAPER_CONTROLLERS
from t3kr.experiments.controllers import label_of, resolve_controller
from t3kr.experiments.gain_sets import recorded_gains
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import Saturation
from t3kr.experiments.task import INDEX_NAMES, PreparedRun, Task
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

BODY_GROUPS = ("actuators", "rear_arms", "forearms", "plate")
"""Body groups of the T3KR whose true masses a task may scale (`Scenario.task`)."""


class Scenario:
    """One scenario (1: 4.2 G, 2: 9 G) under given conditions.

    Builds once what every run shares: the robot, the plan, the joint reference at the
    control rate and the controllers' (uncertain) model.

    Args:
        number: 1 or 2.
        conditions: run conditions (defaults if None).
        params: robot parameters (defaults with the conditions' gear ratio if None).
        acceleration_g: the task's Cartesian acceleration limit [G] instead of the scenario's
            (4.2 or 9), or None.
    """

    def __init__(
        self,
        number: int,
        conditions: Conditions | None = None,
        params: RobotParameters | None = None,
        acceleration_g: float | None = None,
    ) -> None:
        self.number = number
        self.conditions = conditions or Conditions()
        base = params or RobotParameters()
        self.params = dataclasses.replace(
            base, drive=dataclasses.replace(base.drive, gear_ratio=self.conditions.gear_ratio)
        )
        self.robot = T3KR(self.params)
        task = scenario_task(number)
        if acceleration_g is not None:
            task = dataclasses.replace(task, acceleration_g=float(acceleration_g))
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
        """A controller by name ("IRC", "irc", …, or "package.module:Class") on the scenario's model.

        Args:
            name: a built-in label or short name, or a plug-in's import path.
            **options: gains and options of the controller (`t3kr.control.make_controller`).
        """
        choice = resolve_controller(name)
        return choice.build(self.model, **{**choice.condition_options(self.conditions), **options})

    def plant_params(self, mass_scales: Mapping[str, float] | None = None) -> RobotParameters:
        """The true robot's parameters: the nominal ones with the conditions' plant errors.

        Each body group's factor is 1 + e of its `Conditions` field (`plant_rear_arm_mass_error`,
        …) times its `mass_scales` factor, if given (`RobotParameters.with_body_mass_scales`).
        The controllers' model does not see them: it is built from `self.params`.

        Args:
            mass_scales: {group: factor > 0} for the groups of `BODY_GROUPS`, or None.

        Raises:
            ParameterError: an unknown group (names the valid ones) or a factor <= 0.
        """
        scales = dict(mass_scales or {})
        unknown = [group for group in scales if group not in BODY_GROUPS]
        if unknown:
            raise ParameterError(f"unknown body group {unknown[0]!r}; valid: {', '.join(BODY_GROUPS)}")
        for group, scale in scales.items():
            checks.positive(f"mass scale of {group}", scale)
        errors = self.conditions.plant_mass_scales
        factors = {group: factor * scales.get(group, 1.0) for group, factor in errors.items()}
        if all(factor == 1.0 for factor in factors.values()):
            return self.params
        return self.params.with_body_mass_scales(**factors)

    @property
    def true_payload_schedule(self) -> tuple[tuple[float, float], ...]:
        """(time [s], mass [kg]) of the payload the true robot carries: the plan's masses × (1 + payload_mass_error)."""
        factor = self.conditions.payload_factor
        return tuple((float(t), float(m) * factor) for t, m in self.payload_schedule)

    def make_plant(self, params: RobotParameters | None = None) -> Any:
        """A fresh plant of the conditions' engine for this scenario's true robot (or for `params`).

        The true robot is `plant_params()`: the nominal one with the conditions' plant errors.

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
            return MujocoPlant(params or self.plant_params())
        return T3KRPlant(params or self.plant_params(), step=conditions.plant_step, friction=conditions.friction())

    def task(self, mass_scales: Mapping[str, float] | None = None) -> Task:
        """This scenario as a `Task`, its true plant's body groups scaled by `mass_scales`.

        The true plant is `plant_params(mass_scales)` (the conditions' plant errors and these
        factors) and carries `true_payload_schedule`; the controllers' model keeps the nominal
        masses.

        Args:
            mass_scales: {group: factor > 0} for "actuators", "rear_arms", "forearms", "plate"
                (`RobotParameters.with_body_mass_scales`), on top of the conditions' plant
                errors. None: those errors alone.

        Raises:
            ParameterError: an unknown group (names the valid ones) or a factor <= 0.
        """
        scales = dict(mass_scales or {})
        plant_params = self.plant_params(scales)
        parameters: dict[str, Any] = {"acceleration_g": self.plan.task.acceleration_g}
        parameters.update({f"mass_scale.{group}": value for group, value in scales.items()})
        return Task(
            name=f"scenario {self.number}",
            plant=lambda: self.make_plant(plant_params),
            controller_factory=self.controller,
            reference=self.reference.joints,
            model=self.model,
            cartesian_reference=self.reference.pose,
            end_frame="tcp",
            payload_schedule=self.true_payload_schedule,
            release_times=tuple(float(t) for t in self.release_times),
            indices=INDEX_NAMES,
            parameters=parameters,
            parameter_roles={"acceleration_g": "task", **{f"mass_scale.{group}": "plant" for group in BODY_GROUPS}},
            conditions=self.conditions,
            torque_limit=self.torque_limit,
            metadata={
                "scenario": self.number,
                "target": list(self.plan.task.target),
                "masses": list(self.plan.task.masses),
                "acceleration_g": self.plan.task.acceleration_g,
            },
        )

    def run(
        self,
        name: str | None = None,
        seed: int = 0,
        controller: Controller | None = None,
        plant: T3KRPlant | None = None,
        engine: str = "single",
        **options: Any,
    ) -> Run:
        """Simulate one controller on this scenario with noise seed `seed`.

        Args:
            name: the controller to build (`controller`), or None with `controller`.
            seed: noise seed.
            controller: a controller object to run instead; the run is labelled by its
                ``name`` (the built-in label for a built-in short name), or by `name`'s
                label when `name` names a controller of that same ``name`` (an "IRC-alg").
            plant: replaces the scenario's plant (`make_plant()`: the conditions' engine).
            engine: "single" (`simulate`, the reference) or "lockstep" (a lane of one).
            **options: gains and options of the controller built from `name`.

        Raises:
            ParameterError: neither `name` nor `controller`, or a controller without a
                string ``name``, or a `seed` that is not an integer >= 0.
        """
        seed = checks.seed("seed", seed)
        if controller is None:
            if name is None:
                raise ParameterError("Scenario.run needs a controller name or a controller object")
            label = resolve_controller(name).label
            controller = self.controller(name, **options)
        else:
            label = label_of(controller)
            if name is not None:
                choice = resolve_controller(name)
                label = choice.label if choice.cls.name == controller.name else label
        conditions = self.conditions
        plant = plant or self.make_plant()
        metadata = {
            "scenario": self.number,
            "controller": label,
            "seed": int(seed),
            "conditions": conditions.as_dict()
            | ({"plant_settings": plant.settings} if hasattr(plant, "settings") else {}),
            "gains": recorded_gains(getattr(controller, "gains", None)),
            "target": list(self.plan.task.target),
            "masses": list(self.plan.task.masses),
            "acceleration_g": self.plan.task.acceleration_g,
            "torque_limit_nm": [self.torque_limit] * self.reference.joints.q.shape[1],
        }
        prepared = PreparedRun(
            task=self.task(),
            plant=plant,
            controller=controller,
            sensor=conditions.sensor(),
            rng=np.random.default_rng(seed),
            saturation=Saturation(self.torque_limit) if conditions.saturation else None,
            actuator=conditions.actuator(),
            disturbances=conditions.disturbances(),
            metadata=metadata,
        )
        return prepared.run(engine)
