"""The conditions of a run: the paper's and the plant effects, the models' errors, the sensor and drive."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal, cast

from t3kr import checks
from t3kr.control import FiniteDifference
from t3kr.engine.friction import JointFriction
from t3kr.errors import ParameterError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.simulation import DEFAULT_NOISE_STD, Sensor
from t3kr.model.parameters import INERTIA_ERROR_FIELDS, Drive, RobotParameters

EstimatorTerm = Literal["previous", "held"]
"""The finite-difference estimator's input term (`t3kr.control.FiniteDifference`)."""

FF_MODELS = ("pinocchio", "codourey", "identified")
PLANTS = ("pinocchio", "mujoco")
"""Engines of the simulated robot: `T3KRPlant` (Pinocchio) or `t3kr.mujoco.MujocoPlant`."""

PLANT_ERROR_FIELDS = {
    "actuators": "plant_actuator_inertia_error",
    "rear_arms": "plant_rear_arm_mass_error",
    "forearms": "plant_forearm_mass_error",
    "plate": "plant_plate_mass_error",
}
"""Body group → the `Conditions` field of the true robot's relative error on it."""


@dataclass(frozen=True)
class Conditions:
    """Everything besides the controller that shapes a result.

    Attributes:
        control_rate: controller rate [Hz]; torques are held between samples.
        noise_std: white noise on the measured joint angles [rad].
        inertia_error: factor on the inertias of the controllers' model (1.25 = the
            paper's 25%); the payload is unknown to the model.
        saturation: clip torques at the actuator limit (28.9 N·m × gear ratio).
        gear_ratio: reducer ratio N (1 = Table 1 read literally, docs/design.md#gear-ratio).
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
        payload_mass_error: relative signed error e > −1 of the true robot's payloads: each
            thrown object weighs (1 + e) times its nominal mass (`payload_masses` or the task's).
            The controllers' model knows no payload anyway.
        plant_actuator_inertia_error: relative signed error e > −1 of the true robot's rotor
            inertia (factor 1 + e); the controllers' model keeps the nominal one.
        plant_rear_arm_mass_error, plant_forearm_mass_error, plant_plate_mass_error: relative
            signed errors e > −1 of the true robot's rear arms, forearms and traveling plate
            (sub-plates and TCP body): the group's mass and its rotational inertia both scaled by
            1 + e, a uniformly denser or lighter body with its centre of mass unchanged
            (`RobotParameters.with_body_mass_scales`), weights included. The controllers' model
            is built from the nominal robot with its own errors (the fields above).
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
    payload_mass_error: float = 0.0
    plant_actuator_inertia_error: float = 0.0
    plant_rear_arm_mass_error: float = 0.0
    plant_forearm_mass_error: float = 0.0
    plant_plate_mass_error: float = 0.0
    duration: float | None = None

    def __post_init__(self) -> None:
        if self.duration is not None:
            checks.positive("duration", self.duration, "s")
        RobotParameters().with_inertia_error(self.inertia_error).with_group_inertia_errors(**self.group_inertia_errors)
        for name in ("payload_mass_error", *PLANT_ERROR_FIELDS.values()):
            checks.real(name, getattr(self, name), low=-1.0, low_open=True)
        checks.positive("control_rate", self.control_rate, "Hz")
        checks.choice("ff_model", self.ff_model, FF_MODELS)
        if self.ff_model == "identified" and self.identified_theta is None:
            raise ParameterError("ff_model 'identified' needs identified_theta (run `t3kr identify`)")
        checks.positive("plant_step", self.plant_step, "s")
        checks.choice("plant", self.plant, PLANTS)
        if self.encoder_bits is not None:
            checks.integer("encoder_bits", self.encoder_bits, low=1, high=40)
        checks.choice("estimator_input", self.estimator_input, ("applied", "commanded"))
        FiniteDifference(cast(EstimatorTerm, self.estimator_input_term))
        for i, mass in enumerate(self.payload_masses or ()):
            checks.nonnegative(f"payload_masses[{i}]", mass, "kg")
        checks.real("feedforward_offset", self.feedforward_offset, low=0.0, high=1.0, unit="periods")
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
        fx, fy, fz = (float(f) for f in self.disturbance_force)
        return (Disturbance(self.disturbance_start, self.disturbance_duration, (fx, fy, fz)),)

    @property
    def group_inertia_errors(self) -> dict[str, float]:
        """The per-group model errors, keyed as `RobotParameters.with_group_inertia_errors` takes them."""
        return {group: getattr(self, name) for group, name in INERTIA_ERROR_FIELDS.items()}

    @property
    def plant_mass_scales(self) -> dict[str, float]:
        """The true robot's factor 1 + e per body group, keyed as `RobotParameters.with_body_mass_scales` takes them."""
        return {group: 1.0 + getattr(self, name) for group, name in PLANT_ERROR_FIELDS.items()}

    @property
    def payload_factor(self) -> float:
        """1 + payload_mass_error: the true payloads' factor on their nominal masses."""
        return 1.0 + self.payload_mass_error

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
