"""Physical parameters of the T3KR: Table 1 of the paper and the geometry we adopt.

Every length is in m, mass in kg, inertia in kg·m², angle in rad, torque in N·m.
Perturbed copies (inertia uncertainty, payload) are made with `dataclasses.replace`
through the helpers at the bottom of this file.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from t3kr import checks
from t3kr.errors import ParameterError

GRAVITY = 9.81
"""Standard gravity used everywhere in the toolkit [m/s²], pointing along −z."""

STANDARD_GRAVITY_G = 9.81
"""One G for motion limits [m/s²]."""


@dataclass(frozen=True)
class Geometry:
    """Kinematic geometry of the Quattro-type layout (docs/design.md#geometry) [ours, lengths from Table 1].

    Attributes:
        base_radius: radius of the circle of actuator axes in the base plane z = 0 [m].
        arm_length: rear arm length L_a, actuator axis to elbow [m] (Table 1).
        forearm_length: forearm length L_f, elbow to plate [m] (Table 1).
        plate_offset: distance from the TCP to each forearm's lower end at ψ = 0 [m].
        subplate_distance: distance d between the two sub-plate centres [m].
        forearm_width: spacing of the two parallel bars of a forearm [m] (inertia and drawing).
        first_actuator_angle: angle α_1 of actuator 1 about z [rad]; the others follow by 90°.
    """

    base_radius: float = 0.275
    arm_length: float = 0.400
    forearm_length: float = 0.900
    plate_offset: float = 0.100
    subplate_distance: float = 0.100
    forearm_width: float = 0.100
    first_actuator_angle: float = math.pi / 4

    def __post_init__(self) -> None:
        for name in (
            "base_radius",
            "arm_length",
            "forearm_length",
            "plate_offset",
            "subplate_distance",
            "forearm_width",
        ):
            checks.positive(f"{type(self).__name__}.{name}", getattr(self, name))
        checks.real("Geometry.first_actuator_angle", self.first_actuator_angle, unit="rad")
        if self.plate_offset >= self.base_radius:
            raise ParameterError(
                f"Geometry.plate_offset ({self.plate_offset} m) must be smaller than "
                f"base_radius ({self.base_radius} m) for a Delta-like layout"
            )

    @property
    def actuator_angles(self) -> tuple[float, float, float, float]:
        """Angles α_i of the four actuators about z [rad]."""
        return tuple(self.first_actuator_angle + 0.5 * math.pi * i for i in range(4))  # type: ignore[return-value]

    @property
    def subplate_signs(self) -> tuple[int, int, int, int]:
        """s_i: +1 for chains on the + sub-plate (1 and 4), −1 for chains 2 and 3."""
        return (1, -1, -1, 1)


INERTIA_ERROR_FIELDS = {
    "actuators": "actuator_inertia_error",
    "rear_arms": "rear_arm_inertia_error",
    "forearms": "forearm_inertia_error",
    "plate": "plate_inertia_error",
}
"""Body group → the `Inertias` field of its relative model error."""


@dataclass(frozen=True)
class Inertias:
    """Masses and inertias of the moving bodies (Table 1, plus our split of the plate).

    Attributes:
        arm_mass: rear arm mass [kg] (Table 1).
        arm_inertia: rear arm inertia about the actuator axis [kg·m²] (Table 1).
        forearm_mass: forearm mass of one chain, both bars [kg] (Table 1).
        plate_mass: traveling plate mass, sub-plates and TCP body together [kg] (Table 1).
        actuator_inertia: rotor inertia on the motor side [kg·m²] (Table 1).
        subplate_mass: mass of each of the two translating sub-plates [kg] [ours];
            the TCP body carries the rest of `plate_mass`.
        tcp_inertia_z: inertia of the TCP body about the z axis through the TCP [kg·m²] [ours].
        forearm_inertia_share: r, the share of the forearm mass lumped at the elbow in the
            Codourey inertia terms (2/3 in Codourey 1998).
        forearm_gravity_share: share of the forearm weight taken at the elbow in the
            Codourey gravity term; exactly 1/2 for a uniform bar.
        lumped_forearms: if True, the Pinocchio forearm is two point masses at its ends
            (`forearm_inertia_share` at the elbow), which the Codourey model matches exactly;
            if False, it is a uniform bar pair (the ground truth).
        payload_mass: mass carried at the TCP [kg].
        inertia_scale: factor on the inertial (not gravitational) contribution of the
            actuators, rear arms and forearms; 1 for the robot itself, 1.25 for a model
            with the paper's 25% inertia error. Weight terms always use the true masses.
        actuator_inertia_error: relative signed error e on the rotor inertia of a model,
            on top of `inertia_scale`: the factor is inertia_scale·(1 + e), e > −1
            (−0.25 = 25% too light). 0 for the robot itself.
        rear_arm_inertia_error: the same for the rear arms' inertial contribution.
        forearm_inertia_error: the same for the forearms' inertial contribution.
        plate_inertia_error: relative error on the inertial contribution of the traveling
            plate (sub-plates and TCP body; `inertia_scale` does not apply to it).
    """

    arm_mass: float = 3.28
    arm_inertia: float = 0.173723
    forearm_mass: float = 0.8
    plate_mass: float = 5.68
    actuator_inertia: float = 0.000969
    subplate_mass: float = 1.5
    tcp_inertia_z: float = 0.01
    forearm_inertia_share: float = 2.0 / 3.0
    forearm_gravity_share: float = 0.5
    lumped_forearms: bool = False
    payload_mass: float = 0.0
    inertia_scale: float = 1.0
    actuator_inertia_error: float = 0.0
    rear_arm_inertia_error: float = 0.0
    forearm_inertia_error: float = 0.0
    plate_inertia_error: float = 0.0

    def __post_init__(self) -> None:
        for name in INERTIA_ERROR_FIELDS.values():
            value = getattr(self, name)
            checks.real(f"Inertias.{name}", value, low=-1.0, low_open=True)
        for name in (
            "inertia_scale",
            "arm_mass",
            "arm_inertia",
            "forearm_mass",
            "plate_mass",
            "subplate_mass",
            "tcp_inertia_z",
        ):
            checks.positive(f"{type(self).__name__}.{name}", getattr(self, name))
        for name in ("actuator_inertia", "payload_mass"):
            checks.nonnegative(f"{type(self).__name__}.{name}", getattr(self, name))
        for name in ("forearm_inertia_share", "forearm_gravity_share"):
            checks.real(f"Inertias.{name}", getattr(self, name), low=0.0, high=1.0)
        if 2.0 * self.subplate_mass >= self.plate_mass:
            raise ParameterError(
                f"Inertias.subplate_mass ({self.subplate_mass} kg) leaves no mass for the TCP "
                f"body: two sub-plates must weigh less than plate_mass ({self.plate_mass} kg)"
            )

    def inertia_factor(self, group: str) -> float:
        """Factor on the inertial contribution of a body group.

        Args:
            group: "actuators", "rear_arms", "forearms" or "plate".

        Returns:
            inertia_scale·(1 + error) for the first three, 1 + error for the plate.
        """
        if group not in INERTIA_ERROR_FIELDS:
            raise ParameterError(f"unknown inertia group {group!r}; valid: {', '.join(INERTIA_ERROR_FIELDS)}")
        scale = 1.0 if group == "plate" else self.inertia_scale
        return scale * (1.0 + getattr(self, INERTIA_ERROR_FIELDS[group]))

    @property
    def is_exact(self) -> bool:
        """True when no inertia carries a model error (the robot itself)."""
        return self.inertia_scale == 1.0 and all(getattr(self, name) == 0.0 for name in INERTIA_ERROR_FIELDS.values())

    def exact(self) -> Inertias:
        """A copy without model errors: inertia_scale 1 and every group error 0."""
        zeros: dict[str, Any] = {name: 0.0 for name in INERTIA_ERROR_FIELDS.values()}
        return dataclasses.replace(self, inertia_scale=1.0, **zeros)

    @property
    def tcp_mass(self) -> float:
        """Mass of the TCP body, without payload [kg]."""
        return self.plate_mass - 2.0 * self.subplate_mass


@dataclass(frozen=True)
class Drive:
    """Actuator drive train.

    Attributes:
        gear_ratio: N, joint angle = motor angle / N; the joint sees N·τ_motor and the
            rotor inertia reflected as N²·I_act. 1 reads Table 1 literally (docs/design.md#gear-ratio).
        motor_torque_limit: peak motor torque [N·m] (Table 1: 28.9).
    """

    gear_ratio: float = 1.0
    motor_torque_limit: float = 28.9

    def __post_init__(self) -> None:
        checks.positive(f"{type(self).__name__}.gear_ratio", self.gear_ratio)
        checks.positive(f"{type(self).__name__}.motor_torque_limit", self.motor_torque_limit)

    @property
    def joint_torque_limit(self) -> float:
        """Peak torque at the joint [N·m]: N times the motor limit."""
        return self.gear_ratio * self.motor_torque_limit


@dataclass(frozen=True)
class RobotParameters:
    """Everything that defines one T3KR: geometry, inertias, drive and gravity.

    Attributes:
        geometry: kinematic dimensions.
        inertias: masses and inertias.
        drive: gear ratio and torque limit.
        gravity: magnitude of gravity along −z [m/s²]; 0 switches it off.
    """

    geometry: Geometry = dataclasses.field(default_factory=Geometry)
    inertias: Inertias = dataclasses.field(default_factory=Inertias)
    drive: Drive = dataclasses.field(default_factory=Drive)
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        checks.nonnegative(f"{type(self).__name__}.gravity", self.gravity)

    @property
    def reflected_actuator_inertia(self) -> float:
        """Rotor inertia seen at the joint, N²·I_act [kg·m²]."""
        return self.drive.gear_ratio**2 * self.inertias.actuator_inertia

    def with_payload(self, mass: float) -> RobotParameters:
        """A copy carrying `mass` [kg] at the TCP (replacing any previous payload)."""
        mass = checks.nonnegative("payload mass", mass, "kg")
        return dataclasses.replace(self, inertias=dataclasses.replace(self.inertias, payload_mass=mass))

    def with_inertia_error(self, scale: float) -> RobotParameters:
        """A copy whose inertias (actuators, rear arms, forearms' inertial part) are scaled.

        This is the paper's uncertainty (§5.5): `scale = 1.25` is a 25% error on the
        inertia of the actuators, of the rear arms and on the inertial contribution of
        the forearms. Masses that act through gravity are kept, so the model's weight
        terms stay those of the robot, as in the paper.

        Args:
            scale: factor on the inertias, > 0.
        """
        scale = checks.positive("inertia scale", scale)
        return dataclasses.replace(self, inertias=dataclasses.replace(self.inertias, inertia_scale=scale))

    def with_group_inertia_errors(
        self, actuators: float = 0.0, rear_arms: float = 0.0, forearms: float = 0.0, plate: float = 0.0
    ) -> RobotParameters:
        """A copy whose model inertias carry a relative signed error per body group.

        The errors multiply on top of `inertia_scale` (which keeps its meaning): the
        actuators' factor is inertia_scale·(1 + actuators), and so on; the plate's is
        1 + plate. As with `with_inertia_error`, weight terms keep the true masses.

        Args:
            actuators: relative error on the rotor inertia, > −1 (e.g. in [−0.25, 0.25]).
            rear_arms: relative error on the rear arms' inertia and mass (inertial part), > −1.
            forearms: relative error on the forearms' inertial contribution, > −1.
            plate: relative error on the traveling plate's inertial contribution, > −1.
        """
        errors = {"actuators": actuators, "rear_arms": rear_arms, "forearms": forearms, "plate": plate}
        values: dict[str, Any] = {INERTIA_ERROR_FIELDS[group]: error for group, error in errors.items()}
        return dataclasses.replace(self, inertias=dataclasses.replace(self.inertias, **values))

    def with_body_mass_scales(
        self, actuators: float = 1.0, rear_arms: float = 1.0, forearms: float = 1.0, plate: float = 1.0
    ) -> RobotParameters:
        """A copy of another robot: each body group's masses and inertias multiplied by a factor.

        Unlike the model errors (`with_inertia_error`, `with_group_inertia_errors`), this
        changes the robot itself, weights included, so the copy can be a plant's: "actuators"
        scales the rotor inertia, "rear_arms" the rear arms' mass and inertia, "forearms" the
        forearms' mass, "plate" the plate's mass, its sub-plates' and the TCP body's inertia.

        Args:
            actuators: factor on the rotor inertia, > 0.
            rear_arms: factor on the rear arms, > 0.
            forearms: factor on the forearms, > 0.
            plate: factor on the traveling plate, > 0.
        """
        scales = {"actuators": actuators, "rear_arms": rear_arms, "forearms": forearms, "plate": plate}
        for group, scale in scales.items():
            checks.positive(f"mass scale of {group}", scale)
        i = self.inertias
        return dataclasses.replace(
            self,
            inertias=dataclasses.replace(
                i,
                actuator_inertia=i.actuator_inertia * actuators,
                arm_mass=i.arm_mass * rear_arms,
                arm_inertia=i.arm_inertia * rear_arms,
                forearm_mass=i.forearm_mass * forearms,
                plate_mass=i.plate_mass * plate,
                subplate_mass=i.subplate_mass * plate,
                tcp_inertia_z=i.tcp_inertia_z * plate,
            ),
        )

    def without_gravity(self) -> RobotParameters:
        """A copy with gravity switched off."""
        return dataclasses.replace(self, gravity=0.0)

    def with_lumped_forearms(self) -> RobotParameters:
        """A copy whose forearms are point masses at their ends (the Codourey assumption).

        The gravity share is set equal to the inertia share, which is what two point
        masses give.
        """
        inertias = self.inertias
        return dataclasses.replace(
            self,
            inertias=dataclasses.replace(
                inertias,
                lumped_forearms=True,
                forearm_gravity_share=inertias.forearm_inertia_share,
            ),
        )
