"""The paper's two pick-and-throw scenarios, ready to run with any controller.

    >>> scenario = Scenario(1)                    # 4.2 G, default conditions
    >>> run = scenario.run("irc", seed=0)
    >>> run.indices().rmse_x_mm

Conditions (all reported with every result): control rate, measurement noise, the
controllers' 25% inertia error, torque saturation (off by default), gear ratio, and which
model the feedforward controllers get.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from t3kr.control import Algebraic, Controller, make_controller
from t3kr.errors import ParameterError
from t3kr.experiments.gain_search import gains_dict
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import DEFAULT_NOISE_STD, Saturation, Sensor, simulate
from t3kr.model.codourey import CodoureyModel
from t3kr.model.parameters import Drive, RobotParameters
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

FF_MODELS = ("pinocchio", "codourey", "identified")
PLANTS = ("pinocchio", "mujoco")
"""Engines of the simulated robot: `T3KRPlant` (Pinocchio) or `t3kr.mujoco.MujocoPlant`."""

MODEL_AND_RUN_FIELDS = frozenset(
    {
        "noise_std",
        "inertia_error",
        "saturation",
        "ff_model",
        "plant_step",
        "plant",
        "identified_theta",
        "actuator_inertia_error",
        "rear_arm_inertia_error",
        "forearm_inertia_error",
        "plate_inertia_error",
    }
)
"""Condition fields that shape neither the robot, nor the plan, nor the reference: a
scenario's `with_conditions` shares those when only these fields change."""


def display_name(name: str) -> str:
    """The display name of a controller given by either name ("irc" → "IRC")."""
    for display, key in CONTROLLER_KEYS.items():
        if name in (display, key):
            return display
    raise ParameterError(f"unknown controller {name!r}; valid: {', '.join(CONTROLLER_KEYS)}")


@dataclass(frozen=True)
class Conditions:
    """Everything besides the controller that shapes a result.

    Attributes:
        control_rate: controller rate [Hz]; torques are held between samples.
        noise_std: white noise on the measured joint angles [rad].
        inertia_error: factor on the inertias of the controllers' model (1.25 = the
            paper's 25%); the payload is unknown to the model.
        saturation: clip torques at the actuator limit (28.9 N·m × gear ratio).
        gear_ratio: reducer ratio N (1 = Table 1 read literally, DESIGN §2).
        ff_model: the feedforward model: "pinocchio" (the closed-loop model with the
            inertia error), "codourey" (the CasADi model with the same error) or
            "identified" (parameters from `t3kr.identification`, given as `identified_theta`).
        plant_step: largest RK4 step of the plant [s]; a control period is split into
            as many equal steps as this needs. 1 ms (one step per period at 1 kHz): the
            largest step whose trajectory is within 1e-10 rad of a 4× finer one in both
            scenarios (`studies/plant_step.py`).
        identified_theta: Codourey θ for ff_model = "identified".
        plant: the engine of the simulated robot, "pinocchio" (`T3KRPlant`, RK4 of
            `plant_step`) or "mujoco" (`t3kr.mujoco.MujocoPlant` at its default settings,
            recorded in each run's conditions as "plant_settings"; needs the `mujoco` extra).
        actuator_inertia_error: relative signed error of the controllers' model on the rotor
            inertia, on top of `inertia_error` (factor inertia_error·(1 + e), e > −1).
        rear_arm_inertia_error: the same for the rear arms.
        forearm_inertia_error: the same for the forearms' inertial contribution.
        plate_inertia_error: relative error on the traveling plate's inertia (factor 1 + e).
        duration: run only the first `duration` seconds of the task [s] (None: all of it);
            releases after it are not made. For quick tests and campaigns.
    """

    control_rate: float = 1000.0
    noise_std: float = DEFAULT_NOISE_STD
    inertia_error: float = 1.25
    saturation: bool = False
    gear_ratio: float = 1.0
    ff_model: str = "pinocchio"
    plant_step: float = 1e-3
    identified_theta: tuple[float, ...] | None = None
    plant: str = "pinocchio"
    actuator_inertia_error: float = 0.0
    rear_arm_inertia_error: float = 0.0
    forearm_inertia_error: float = 0.0
    plate_inertia_error: float = 0.0
    duration: float | None = None

    def __post_init__(self) -> None:
        if self.duration is not None and not (math.isfinite(self.duration) and self.duration > 0):
            raise ParameterError(f"duration must be > 0 s or None, got {self.duration!r}")
        RobotParameters().with_inertia_error(self.inertia_error).with_group_inertia_errors(**self.group_inertia_errors)
        if not (math.isfinite(self.control_rate) and self.control_rate > 0):
            raise ParameterError(f"control_rate must be > 0 Hz, got {self.control_rate!r}")
        if self.ff_model not in FF_MODELS:
            raise ParameterError(f"ff_model must be one of {', '.join(FF_MODELS)}, got {self.ff_model!r}")
        if self.ff_model == "identified" and self.identified_theta is None:
            raise ParameterError("ff_model 'identified' needs identified_theta (run `t3kr identify`)")
        if not (math.isfinite(self.plant_step) and self.plant_step > 0):
            raise ParameterError(f"plant_step must be > 0 s, got {self.plant_step!r}")
        if self.plant not in PLANTS:
            raise ParameterError(f"plant must be one of {', '.join(PLANTS)}, got {self.plant!r}")
        Sensor(self.noise_std)
        Drive(gear_ratio=self.gear_ratio)

    @property
    def group_inertia_errors(self) -> dict[str, float]:
        """The per-group model errors, keyed as `RobotParameters.with_group_inertia_errors` takes them."""
        return {
            "actuators": self.actuator_inertia_error,
            "rear_arms": self.rear_arm_inertia_error,
            "forearms": self.forearm_inertia_error,
            "plate": self.plate_inertia_error,
        }

    @property
    def control_period(self) -> float:
        """Control period [s]."""
        return 1.0 / self.control_rate

    def as_dict(self) -> dict:
        """JSON-ready description, with derived values spelled out."""
        values = dataclasses.asdict(self)
        values["control_period_s"] = self.control_period
        values["torque_limit_nm"] = Drive(gear_ratio=self.gear_ratio).joint_torque_limit
        values["saturation"] = bool(self.saturation)
        return values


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
        self.plan: PickAndThrowPlan = plan_pick_and_throw(scenario_task(number))
        self.reference: SampledReference = sample_reference(self.robot, self.plan, self.conditions.control_period)
        self.release_times = self.plan.release_times
        self.payload_schedule = self.plan.payload_schedule()
        if self.conditions.duration is not None:
            self._truncate(self.conditions.duration)
        self.model = self._feedforward_model()

    def _truncate(self, duration: float) -> None:
        """Keep the reference up to `duration` [s], and the releases and payload changes before it."""
        reference = self.reference
        n = min(len(reference.t), max(2, int(math.floor(duration / self.conditions.control_period + 1e-9)) + 1))
        joints = reference.joints
        self.reference = dataclasses.replace(
            reference,
            joints=type(joints)(joints.t[:n], joints.q[:n], joints.qd[:n], joints.qdd[:n]),
            pose=reference.pose[:n],
            pose_rate=reference.pose_rate[:n],
            pose_acceleration=reference.pose_acceleration[:n],
        )
        end = float(reference.t[n - 1])
        self.release_times = self.release_times[self.release_times < end]
        self.payload_schedule = [(t, m) for t, m in self.payload_schedule if t < end]

    def with_conditions(self, conditions: Conditions) -> Scenario:
        """This scenario under other conditions, sharing what they do not change.

        When `conditions` differ from this scenario's only in `MODEL_AND_RUN_FIELDS` (the
        controllers' model and per-run settings), the robot, plan and reference are shared
        and only the feedforward model is rebuilt (milliseconds instead of ~0.5 s); any
        other difference builds a new scenario.
        """
        changed = {
            field.name
            for field in dataclasses.fields(Conditions)
            if getattr(conditions, field.name) != getattr(self.conditions, field.name)
        }
        if not changed <= MODEL_AND_RUN_FIELDS:
            return Scenario(self.number, conditions, self.params)
        derived = copy.copy(self)
        derived.conditions = conditions
        derived.model = derived._feedforward_model()
        return derived

    def _feedforward_model(self):
        uncertain = self.params.with_inertia_error(self.conditions.inertia_error).with_group_inertia_errors(
            **self.conditions.group_inertia_errors
        )
        if self.conditions.ff_model == "pinocchio":
            return T3KR(uncertain)
        if self.conditions.ff_model == "codourey":
            return CodoureyModel(uncertain)
        return CodoureyModel(self.params, theta=np.asarray(self.conditions.identified_theta))

    @property
    def torque_limit(self) -> float:
        """Joint torque limit [N·m]."""
        return self.params.drive.joint_torque_limit

    def controller(self, name: str, **options) -> Controller:
        """A controller by name ("irc" or "IRC", …) with the scenario's model and `options`."""
        display = display_name(name)
        defaults = dict(CONTROLLER_OPTIONS.get(display, {}))
        if "gains" in options:  # a full gain set replaces the display name's default gains
            defaults = {key: value for key, value in defaults.items() if key == "estimator"}
        return make_controller(CONTROLLER_KEYS[display], model=self.model, **{**defaults, **options})

    def make_plant(self):
        """A fresh plant of the conditions' engine for this scenario's robot.

        Raises:
            ParameterError: plant "mujoco" without the `mujoco` package installed.
        """
        if self.conditions.plant == "mujoco":
            try:
                from t3kr.mujoco import MujocoPlant
            except ImportError as error:
                raise ParameterError(
                    f"plant 'mujoco' needs the MuJoCo extra: pip install -e \".[mujoco]\" ({error})"
                ) from error
            return MujocoPlant(self.params)
        return T3KRPlant(self.params, step=self.conditions.plant_step)

    def run(
        self, name: str, seed: int = 0, controller: Controller | None = None, plant: T3KRPlant | None = None, **options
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
            "gains": gains_dict(controller.gains)
            if dataclasses.is_dataclass(getattr(controller, "gains", None))
            else {},
            "target": list(self.plan.task.target),
            "masses": list(self.plan.task.masses),
            "acceleration_g": self.plan.task.acceleration_g,
        }
        return simulate(
            plant,
            controller,
            self.reference.joints,
            sensor=Sensor(conditions.noise_std),
            rng=np.random.default_rng(seed),
            payload_schedule=self.payload_schedule,
            saturation=Saturation(self.torque_limit) if conditions.saturation else None,
            cartesian_reference=self.reference.pose,
            release_times=self.release_times,
            metadata=metadata,
        )
