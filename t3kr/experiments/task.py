"""A task is a value: what a controller is run on, for any robot.

A `Task` holds everything besides the controller that a closed-loop run needs: a factory
of fresh plants (the true robot), a factory of controllers on the controllers' model, the
joint reference at the control period, the optional Cartesian reference of the end frame,
the events (payload changes, release times), the run conditions (sensor, drive, saturation)
and the named parameters it was built with. `Task.run(controller, seed)` simulates one
controller on it with `t3kr.experiments.simulation.simulate`.

    >>> task = Scenario(1).task()                 # the T3KR's Scenario 1 as a Task
    >>> run = task.run("IRC", seed=0)
    >>> task = rest_to_rest_task(robot, waypoints, move_time=0.5)   # any closed-loop robot

The builders live beside the robots they know: `Scenario.task()` for the T3KR's two
pick-and-throw tasks, `t3kr.experiments.joint_task.rest_to_rest_task` for quintic joint
moves through waypoints on any robot loaded with `t3kr.load_closed_loop`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from t3kr import checks
from t3kr.control import Controller, DynamicsModel, JointReference
from t3kr.engine.protocol import Plant
from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.conditions import Conditions
from t3kr.experiments.controllers import label_of, resolve_controller
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.gain_sets import recorded_gains
from t3kr.experiments.lockstep import run_lanes
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import Saturation, Sensor, simulate

INDEX_NAMES = (
    "rmse_x_mm",
    "rmse_j_deg",
    "peak_torque_nm",
    "rms_torque_nm",
    "torque_noise_nm",
    "time_at_limit",
    "landing_error_mm",
)
"""Indices a task may report (fields of `t3kr.experiments.run.Indices`)."""

ROLES = ("task", "plant", "model")
"""What a task parameter shapes: the task itself (reference, events), the true plant, or the
controllers' model."""


@dataclass(frozen=True, eq=False)
class Task:
    """One task: a plant, a reference, the events and the conditions a controller runs under.

    Attributes:
        name: a short name, stored with every run ("scenario 1", "rest_to_rest five_bar").
        plant: a callable returning a fresh plant (`t3kr.engine.Plant`) at each call; the true
            robot, with every plant parameter of the task applied.
        controller_factory: `controller_factory(name, **options)` → a fresh controller on the
            controllers' model (`name` a display name such as "PD", options its gains).
        reference: the joint reference at the control period, n joints.
        model: the controllers' dynamics model (`M`, `C`, `G`), or None if there is none.
        cartesian_reference: X_d, the end frame's desired pose [x, y, z, ψ] [m, rad], shape
            (N, 4), or None (no Cartesian index).
        end_frame: name of the frame the Cartesian reference and a payload refer to, or None.
        payload_schedule: (time [s], payload mass [kg]) changes, in time order.
        release_times: times [s] at which the end frame's state is recorded (throws).
        indices: the indices a report of this task gives, names of `INDEX_NAMES`.
        parameters: the task's own named parameters and the values it was built with.
        parameter_roles: {parameter: "task" | "plant" | "model"}; a parameter not listed is "task".
        conditions: the run conditions: sensor, drive, saturation, disturbances, estimator input.
        torque_limit: largest |τ| per joint [N·m] (the saturation when `conditions.saturation`
            is on; every run records it as `torque_limit_nm`, for `Indices.time_at_limit`), or None.
        metadata: more JSON-ready metadata stored with every run (e.g. the throw target, a
            robot's `torque_limit_nm` from its URDF).

    Raises:
        ParameterError: a factory that is not callable, a Cartesian reference or an event that
            does not fit the reference, an unknown index or role, or saturation without a limit.
    """

    name: str
    plant: Callable[[], Plant]
    controller_factory: Callable[..., Controller]
    reference: JointReference
    model: DynamicsModel | None = None
    cartesian_reference: np.ndarray | None = None
    end_frame: str | None = None
    payload_schedule: tuple[tuple[float, float], ...] = ()
    release_times: tuple[float, ...] = ()
    indices: tuple[str, ...] = INDEX_NAMES[:6]
    parameters: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    parameter_roles: Mapping[str, str] = dataclasses.field(default_factory=dict)
    conditions: Conditions = dataclasses.field(default_factory=Conditions)
    torque_limit: float | None = None
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        for label in ("plant", "controller_factory"):
            if not callable(getattr(self, label)):
                raise ParameterError(f"Task.{label} must be callable, got {getattr(self, label)!r}")
        if not isinstance(self.reference, JointReference):
            raise ParameterError(f"Task.reference must be a JointReference, got {type(self.reference).__name__}")
        samples = self.reference.q.shape[0]
        if self.cartesian_reference is not None:
            pose = np.array(self.cartesian_reference, dtype=float)
            if pose.shape != (samples, 4):
                raise ParameterError(f"Task.cartesian_reference has shape {pose.shape}, expected ({samples}, 4)")
            pose.setflags(write=False)
            object.__setattr__(self, "cartesian_reference", pose)
        end = float(self.reference.t[-1])
        schedule = tuple((float(t), float(m)) for t, m in self.payload_schedule)
        for instant, mass in schedule:
            if not (0.0 <= instant <= end and math.isfinite(mass) and mass >= 0):
                raise ParameterError(
                    f"Task.payload_schedule entry {(instant, mass)!r}: expected t in [0, {end:g}] s and m >= 0 kg"
                )
        object.__setattr__(self, "payload_schedule", schedule)
        releases = tuple(float(t) for t in self.release_times)
        if any(not 0.0 <= t <= end for t in releases):
            raise ParameterError(f"Task.release_times {releases!r}: expected times in [0, {end:g}] s")
        object.__setattr__(self, "release_times", releases)
        unknown = [name for name in self.indices if name not in INDEX_NAMES]
        if unknown:
            raise ParameterError(f"Task.indices: unknown index {unknown[0]!r}; valid: {', '.join(INDEX_NAMES)}")
        object.__setattr__(self, "indices", tuple(self.indices))
        roles = {key: role for key, role in self.parameter_roles.items() if role not in ROLES}
        if roles:
            raise ParameterError(f"Task.parameter_roles: {roles!r}; each role is one of {', '.join(ROLES)}")
        if self.conditions.saturation and self.torque_limit is None:
            raise ParameterError(f"task {self.name!r}: conditions.saturation is on but the task has no torque_limit")

    @property
    def n_joints(self) -> int:
        """n, the number of actuated joints of the reference."""
        return int(self.reference.q.shape[1])

    def role(self, parameter: str) -> str:
        """What `parameter` shapes: "task", "plant" or "model"."""
        return self.parameter_roles.get(parameter, "task")

    def controller(self, name: str, **options: Any) -> Controller:
        """A fresh controller `name` on the controllers' model, with `options` (gains, gain fields)."""
        return self.controller_factory(name, **options)

    def run(
        self,
        controller: str | Controller,
        seed: int = 0,
        *,
        plant: Plant | None = None,
        engine: str = "single",
        **options: Any,
    ) -> Run:
        """Simulate one controller on this task with measurement-noise seed `seed`.

        Args:
            controller: a controller name (built by `controller_factory` with `options`) or
                a controller instance (then `options` must be empty).
            seed: seed of the measurement noise (`numpy.random.default_rng(seed)`).
            plant: a plant to use instead of a fresh one from `self.plant()`.
            engine: "single" (`simulate`, the reference) or "lockstep" (a lane of one).
            **options: the controller's gains or gain fields, when `controller` is a name.

        Raises:
            DivergenceError: the run diverged.
            ParameterError: options given with a controller instance, bad options, a `seed`
                that is not an integer >= 0, or an unknown engine.
        """
        return self.prepare(controller, seed, plant=plant, **options).run(engine)

    def prepare(
        self,
        controller: str | Controller,
        seed: int = 0,
        *,
        plant: Plant | None = None,
        **options: Any,
    ) -> PreparedRun:
        """Everything `run` simulates, built but not run: a fresh plant and controller, the conditions.

        `prepare(...).simulate()` is `run(...)`; the lockstep engine
        (`t3kr.experiments.lockstep.run_lanes`) runs many prepared runs together.

        Raises:
            ParameterError: as `run`.
        """
        seed = checks.seed("seed", seed)
        if isinstance(controller, str):
            display, instance = _label(controller), self.controller(controller, **options)
        else:
            if options:
                raise ParameterError(f"Task.run: options {sorted(options)} need a controller name, not an instance")
            display, instance = label_of(controller), controller
        plant = plant if plant is not None else self.plant()
        conditions = self.conditions
        gains = getattr(instance, "gains", None)
        metadata = {
            "task": self.name,
            **dict(self.metadata),
            **({"torque_limit_nm": [float(self.torque_limit)] * self.n_joints} if self.torque_limit else {}),
            "controller": display,
            "seed": int(seed),
            "conditions": conditions.as_dict()
            | ({"plant_settings": plant.settings} if hasattr(plant, "settings") else {}),
            "gains": recorded_gains(gains),
            "task_parameters": {key: _json_ready(value) for key, value in self.parameters.items()},
        }
        return PreparedRun(
            task=self,
            plant=plant,
            controller=instance,
            sensor=conditions.sensor(),
            rng=np.random.default_rng(seed),
            saturation=Saturation(self.torque_limit) if conditions.saturation and self.torque_limit else None,
            actuator=conditions.actuator(),
            disturbances=conditions.disturbances(),
            metadata=metadata,
        )


@dataclass(frozen=True, eq=False)
class PreparedRun:
    """One run of a task, built and ready: `simulate()` runs it (`Task.prepare` makes it).

    Attributes:
        task: the task (its reference, events, Cartesian reference and estimator input).
        plant: a fresh plant.
        controller: a fresh controller.
        sensor: the encoders.
        rng: the measurement noise's generator, seeded.
        saturation: the torque limit, or None.
        actuator: the drive.
        disturbances: the wrenches on the end frame.
        metadata: stored with the run.
    """

    task: Task
    plant: Plant
    controller: Controller
    sensor: Sensor
    rng: np.random.Generator
    saturation: Saturation | None
    actuator: Actuator
    disturbances: tuple[Disturbance, ...]
    metadata: dict[str, Any]

    def run(self, engine: str = "single") -> Run:
        """Run it on an engine: "single" (`simulate`) or "lockstep" (a lane of one, `run_lanes`).

        The two agree to integration round-off (1e-9 rad where the plant's step resolves
        its dynamics).

        Raises:
            DivergenceError: the run diverged.
            ParameterError: an unknown engine.
        """
        if engine == "single":
            return self.simulate()
        if engine != "lockstep":
            raise ParameterError(name="engine", value=engine, expected="'single' or 'lockstep'")
        outcome = run_lanes([self])[0]
        if isinstance(outcome, DivergenceError):
            raise outcome
        return outcome

    def simulate(self) -> Run:
        """Run it (`t3kr.experiments.simulation.simulate`).

        Raises:
            DivergenceError: the run diverged.
        """
        task = self.task
        return simulate(
            self.plant,
            self.controller,
            task.reference,
            sensor=self.sensor,
            rng=self.rng,
            payload_schedule=task.payload_schedule,
            saturation=self.saturation,
            cartesian_reference=task.cartesian_reference,
            release_times=task.release_times,
            metadata=self.metadata,
            actuator=self.actuator,
            disturbances=self.disturbances,
            estimator_input=task.conditions.estimator_input,
        )


def _label(name: str) -> str:
    """The label of a controller name: a built-in's or a plug-in's, else the task's own name."""
    try:
        return resolve_controller(name).label
    except ParameterError:  # a name only this task's controller_factory knows
        return name


def _json_ready(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return [_json_ready(item) for item in value]
    return value
