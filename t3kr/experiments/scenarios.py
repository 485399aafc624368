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
from dataclasses import dataclass
from typing import Any

import numpy as np

from t3kr.control import Algebraic, Controller, FiniteDifference, make_controller
from t3kr.errors import ParameterError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.gain_sets import gains_dict
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import DEFAULT_NOISE_STD, Saturation, Sensor, simulate
from t3kr.model.codourey import CodoureyModel
from t3kr.model.friction import FrictionCompensated, JointFriction
from t3kr.model.parameters import INERTIA_ERROR_FIELDS, Drive, RobotParameters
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
        preset: name of the preset these conditions came from ("paper", "realistic" or
            "custom"), reported with the results.
        friction_coulomb: F_c, Coulomb friction at each actuated joint [N·m] (`JointFriction`).
        friction_viscous: b, viscous friction at each actuated joint [N·m·s/rad].
        friction_stribeck: F_s, static-over-Coulomb excess [N·m] (decay velocity 0.1 rad/s).
        friction_smoothing: v_ε of the smoothed sign tanh(q̇/v_ε) [rad/s].
        passive_viscous: viscous friction at each passive elbow joint [N·m·s/rad].
        gear_efficiency: η of the reducer, mesh loss (1 − η)|τ| [-], in (0, 1].
        encoder_bits: resolution b of the motor encoders [bits per motor turn], or None for
            no quantisation; the joint reading is quantised to 2π/(2^b N).
        delay_periods: computation delay, whole control periods (`Actuator`).
        current_bandwidth_hz: current-loop bandwidth f_c [Hz] (first-order lag), None: none.
        disturbance_force: (F_x, F_y, F_z) on the plate [N] (`Disturbance`); all zero: none.
        disturbance_start: start of the disturbance [s].
        disturbance_duration: its duration [s].
        payload_masses: mass of each thrown object [kg], or None for the task's (50, 100, 150 g).
        estimator_input: "applied" (the F estimator subtracts the torque the plant received:
            after saturation, delay and lag) or "commanded" (its own computed U, the
            uncorrected form, for comparison).
        estimator_input_term: IRC's finite-difference estimator: "previous" (αU(k−1), eq. 2
            as written) or "held" (exact under the zero-order hold).
        feedforward_offset: where in the period FF-RISE and FF-ST-SMC evaluate their
            feedforward, fraction of the period (0: at t_k, the paper's; 0.5: mid-period).
        identified_friction: for ff_model = "identified", the identified Coulomb [N·m] and
            viscous [N·m·s/rad] friction of joints 1–4 (8 values, `t3kr identify` on a plant with
            friction), compensated in the feedforward; None: the model knows no friction.
        actuator_inertia_error, rear_arm_inertia_error, forearm_inertia_error: relative signed
            errors e > −1 of the model's rotors, rear arms and forearms, factor inertia_error·(1 + e).
        plate_inertia_error: relative error of the model's plate inertia (factor 1 + e).
        duration: run only the first `duration` seconds of the task [s] (None: all of it).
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
    preset: str = "paper"
    friction_coulomb: float = 0.0
    friction_viscous: float = 0.0
    friction_stribeck: float = 0.0
    friction_smoothing: float = 0.01
    passive_viscous: float = 0.0
    gear_efficiency: float = 1.0
    encoder_bits: int | None = None
    delay_periods: int = 0
    current_bandwidth_hz: float | None = None
    disturbance_force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    disturbance_start: float = 0.3
    disturbance_duration: float = 0.2
    payload_masses: tuple[float, ...] | None = None
    estimator_input: str = "applied"
    estimator_input_term: str = "previous"
    feedforward_offset: float = 0.0
    identified_friction: tuple[float, ...] | None = None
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
        if self.encoder_bits is not None and (
            isinstance(self.encoder_bits, bool)
            or not isinstance(self.encoder_bits, int)
            or not 1 <= self.encoder_bits <= 40
        ):
            raise ParameterError(f"encoder_bits must be an integer in 1..40 or None, got {self.encoder_bits!r}")
        if self.estimator_input not in ("applied", "commanded"):
            raise ParameterError(f"estimator_input must be 'applied' or 'commanded', got {self.estimator_input!r}")
        FiniteDifference(self.estimator_input_term)
        if self.payload_masses is not None and any(not (math.isfinite(m) and m >= 0) for m in self.payload_masses):
            raise ParameterError(f"payload_masses must be >= 0 kg, got {self.payload_masses!r}")
        if not (isinstance(self.feedforward_offset, (int, float)) and 0 <= self.feedforward_offset <= 1):
            raise ParameterError(f"feedforward_offset must be in [0, 1] periods, got {self.feedforward_offset!r}")
        self.sensor()
        self.friction()
        self.actuator()
        self.disturbances()
        Drive(gear_ratio=self.gear_ratio)

    def sensor(self) -> Sensor:
        """The encoders: white noise, and the quantum 2π/(2^b N) at the joint if b is given."""
        quantum = 0.0 if self.encoder_bits is None else 2 * math.pi / (2**self.encoder_bits * self.gear_ratio)
        return Sensor(self.noise_std, quantum)

    def friction(self) -> JointFriction:
        """The plant's joint friction (all zero in the paper preset)."""
        return JointFriction(
            coulomb=self.friction_coulomb,
            viscous=self.friction_viscous,
            stribeck=self.friction_stribeck,
            smoothing_velocity=self.friction_smoothing,
            efficiency=self.gear_efficiency,
            passive_viscous=self.passive_viscous,
        )

    def actuator(self) -> Actuator:
        """The drive: computation delay and current-loop lag."""
        return Actuator(delay_periods=self.delay_periods, bandwidth_hz=self.current_bandwidth_hz)

    def disturbances(self) -> tuple[Disturbance, ...]:
        """The disturbance on the plate, if its force is not zero."""
        if not any(self.disturbance_force):
            return ()
        return (Disturbance(self.disturbance_start, self.disturbance_duration, tuple(self.disturbance_force)),)

    @property
    def group_inertia_errors(self) -> dict[str, float]:
        """The per-group model errors, keyed as `RobotParameters.with_group_inertia_errors` takes them."""
        return {group: getattr(self, name) for group, name in INERTIA_ERROR_FIELDS.items()}

    @property
    def control_period(self) -> float:
        """Control period [s]."""
        return 1.0 / self.control_rate

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready description, with derived values spelled out."""
        values = dataclasses.asdict(self)
        values["control_period_s"] = self.control_period
        values["torque_limit_nm"] = Drive(gear_ratio=self.gear_ratio).joint_torque_limit
        values["saturation"] = bool(self.saturation)
        values["encoder_quantum_rad"] = self.sensor().quantum
        values["current_time_constant_s"] = self.actuator().time_constant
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

    def _feedforward_model(self) -> T3KR | CodoureyModel:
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
            defaults["estimator"] = FiniteDifference(self.conditions.estimator_input_term)
        if key in ("ff-rise", "ff-st-smc") and self.conditions.feedforward_offset:
            defaults["feedforward_offset"] = self.conditions.feedforward_offset
        return make_controller(CONTROLLER_KEYS[display], model=self.model, **{**defaults, **options})

    def make_plant(self):
        """A fresh plant of the conditions' engine for this scenario's robot.

        Raises:
            ParameterError: plant "mujoco" without the `mujoco` package installed, or with a
                plant effect that only the Pinocchio plant models (joint friction, a
                disturbance on the plate).
        """
        conditions = self.conditions
        if conditions.plant == "mujoco":
            unmodelled = [name for name, on in (("joint friction", not conditions.friction().is_zero),
                                                ("a plate disturbance", bool(conditions.disturbances()))) if on]
            if unmodelled:
                raise ParameterError(
                    f"plant 'mujoco' does not model {' or '.join(unmodelled)}: use plant 'pinocchio'"
                )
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
