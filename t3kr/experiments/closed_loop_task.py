"""Controllers and checks on any closed-loop robot (`t3kr.engine.robot.ClosedLoopRobot`).

- `passive_check`: the plant left to itself under gravity (zero efforts) from a moving
  start; its energy drift and closure residual are the integrator's figures of merit;
- `run_controller`: one controller of `t3kr.control` on the robot's `ClosedLoopPlant`
  along a joint-space reference, with encoder noise as in the T3KR scenarios;
  `compare_controllers` runs several and gives each one's row of `TABLE_HEADER`. The
  feedforward controllers use the robot's own reduced dynamics (an exact model) unless
  another model is given; the gains are the paper's, carried over joint by joint by the
  ratio of joint inertias (`t3kr.serial.gains.scale_gains`), since the paper's were
  tuned for the T3KR's ≈ 1.4 kg·m² joints.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from t3kr.control import DynamicsModel, JointReference
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import DivergenceError
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import DEFAULT_NOISE_STD, Sensor, simulate
from t3kr.serial.gains import joint_inertias, scale_gains


@dataclass(frozen=True)
class PassiveFigures:
    """Energy and closure figures of a passive motion.

    Attributes:
        kinetic_energy: T at the start [J].
        energy_drift: max |E(t) − E(0)| / T(0) over the motion (E = T + V), dimensionless.
        closure_residual: largest closure gap over the motion [m or rad].
        duration: length of the motion [s].
        step: the plant's RK4 step [s].
        max_condition: largest cond(J̃_p) over the motion (how near it came to a singularity).
    """

    kinetic_energy: float
    energy_drift: float
    closure_residual: float
    duration: float
    step: float
    max_condition: float

    def summary(self) -> str:
        """One line of these figures, for a report."""
        return (
            f"passive {self.duration:g} s (RK4 step {self.step:g} s): T(0) = {self.kinetic_energy:.4g} J, "
            f"energy drift max|ΔE|/T(0) = {self.energy_drift:.2e}, closure residual ≤ {self.closure_residual:.2e} m"
        )


def robot_summary(robot: ClosedLoopRobot) -> str:
    """One line on the robot's tree, closures and mobility."""
    return (
        f"{robot.name}: nv = {robot.model.nv}, {robot.constraints.n_rows} closure rows of rank {robot.rank}, "
        f"mobility {robot.mobility}, actuated {list(robot.joint_names)}"
    )


TABLE_HEADER = (
    "| controller | RMSE_J [deg] | RMSE_x [mm] | peak abs τ [N·m] | torque noise [N·m] | time at limit "
    "| closure residual at end [m] |\n"
    "|---|---|---|---|---|---|---|"
)
"""The header of `compare_controllers`'s rows (markdown)."""


def passive_check(
    robot: ClosedLoopRobot, step: float, duration: float = 1.0, offset: float = 0.2, rate: float = 1.0
) -> PassiveFigures:
    """Let the plant move with zero efforts from q_a = neutral + offset, q̇_a = rate (every joint).

    Args:
        robot: the robot.
        step: RK4 step [s].
        duration: length of the motion [s].
        offset: start offset of every actuated joint from the neutral configuration [rad or m].
        rate: start rate of every actuated joint [rad/s or m/s].
    """
    plant = ClosedLoopPlant(robot, step=step)
    plant.reset(robot.neutral[robot.actuated] + offset, np.full(robot.n_actuated, rate))
    kinetic, potential = plant.energy()
    drift = residual = condition = 0.0
    samples = max(1, int(round(duration / 0.01)))
    for _ in range(samples):
        plant.advance(np.zeros(robot.n_actuated), duration / samples)
        T, V = plant.energy()
        drift = max(drift, abs(T + V - kinetic - potential))
        residual = max(residual, plant.closure_residual())
        condition = max(condition, robot.passive_condition(plant.configuration))
    return PassiveFigures(kinetic, drift / kinetic, residual, duration, step, condition)


def transferred_gains(robot: ClosedLoopRobot, key: str, reference: JointReference):
    """The paper's gains of controller `key` carried over to the robot's joint inertias along `reference`."""
    every = max(1, reference.q.shape[0] // 20)
    return scale_gains(key, joint_inertias(robot, reference.q[::every]))


def run_controller(
    robot: ClosedLoopRobot,
    name: str,
    reference: JointReference,
    plant_step: float,
    seed: int = 0,
    noise_std: float = DEFAULT_NOISE_STD,
    model: DynamicsModel | None = None,
    gains=None,
    metadata: dict | None = None,
) -> tuple[Run, float]:
    """One closed-loop run; returns it and the plant's closure residual at the end [m or rad].

    Args:
        robot: the robot (its plant is made here).
        name: a controller name ("irc", "FF-RISE", ...) or a plug-in's "package.module:Class".
        reference: the joint reference at the control period.
        plant_step: the plant's RK4 step [s].
        seed: noise seed.
        noise_std: encoder noise [rad or m].
        model: the controllers' dynamics model (the robot itself if None).
        gains: the controller's gains (`transferred_gains` if None); for a plug-in, a
            mapping of its gain keywords (its defaults if None).
        metadata: more metadata for the run (the robot's and the controller's are added).

    Raises:
        DivergenceError: the run diverged.
    """
    choice = resolve_controller(name)
    if choice.is_plugin:
        controller = choice.build(model or robot, **dict(gains or {}))
    else:
        gains = transferred_gains(robot, choice.key, reference) if gains is None else gains
        controller = choice.build(model or robot, gains=gains)
    plant = ClosedLoopPlant(robot, step=plant_step)
    run = simulate(
        plant,
        controller,
        reference,
        sensor=Sensor(noise_std),
        rng=np.random.default_rng(seed),
        cartesian_reference=robot.poses(reference.q),
        metadata={**robot.metadata(), "controller": choice.label, "seed": int(seed), **(metadata or {})},
    )
    return run, plant.closure_residual()


def compare_controllers(
    robot: ClosedLoopRobot,
    names: Sequence[str],
    reference: JointReference,
    plant_step: float,
    metadata: dict | None = None,
) -> Iterator[tuple[str, Run | None, str]]:
    """(name, run or None if it diverged, its row of `TABLE_HEADER`) per controller of `names`.

    Each is `run_controller(robot, name, reference, plant_step, metadata=metadata)`.
    """
    for name in names:
        try:
            run, residual = run_controller(robot, name, reference, plant_step, metadata=metadata)
        except DivergenceError as error:
            yield name, None, f"| {name} | {error.headline} | | | | | |"
            continue
        indices = run.indices()
        peak = ", ".join(f"{v:.2f}" for v in indices.peak_torque_nm)
        noise = float(np.mean(indices.torque_noise_nm))
        limit = "—" if np.isnan(indices.time_at_limit) else f"{100 * indices.time_at_limit:.1f} %"
        row = f"| {name} | {indices.rmse_j_deg:.5f} | {indices.rmse_x_mm:.4f} | {peak} | {noise:.3g} | {limit} "
        yield name, run, row + f"| {residual:.1e} |"
