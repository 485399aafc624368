"""Which MuJoCo settings make the MuJoCo plant the same robot as the Pinocchio one?

For each integrator, step and closure stiffness (`solref`), three measures:
- replay: the largest joint difference [rad] from the Pinocchio plant (RK4, 0.1 ms steps,
  projected) over 0.2 s of an open-loop torque history (gravity hold plus 5 and 3 Hz
  swings of 5–20 N·m: the robot moves by about 0.1 rad);
- closure: the largest closure gap [m] during that replay;
- energy: the drift |ΔE| of the passive robot without gravity over 1 s, started at
  q̇ = (1, −0.6, 0.4, 0.2) rad/s, relative to its kinetic energy;
plus the wall time of the replay per simulated second (1/real-time factor). MuJoCo's
default softness (solref 0.02 s, solimp 0.9–0.95) is in the table for comparison.

Run: python studies/mujoco_settings.py
"""

from __future__ import annotations

import time

import numpy as np

import t3kr
from t3kr.errors import DivergenceError
from t3kr.mujoco import MujocoPlant

MUJOCO_DEFAULT_SOFTNESS = {"solref": (0.02, 1.0), "solimp": (0.9, 0.95, 0.001, 0.5, 2.0)}
STIFF = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def direct(stiffness: float) -> tuple[float, float]:
    """Critically damped direct solref (−k, −2√k)."""
    return (-stiffness, -2.0 * np.sqrt(stiffness))


def torque_history(robot: t3kr.T3KR) -> tuple[np.ndarray, np.ndarray]:
    q0 = robot.inverse_kinematics([0.05, -0.03, -0.9, 0.1])
    t = np.arange(200) * 1e-3
    swings = np.outer(np.sin(2 * np.pi * 5 * t), [20.0, -15.0, 10.0, -5.0])
    swings += np.outer(np.cos(2 * np.pi * 3 * t), [5.0, 8.0, -6.0, 4.0])
    return q0, robot.G(q0) + swings


def replay(plant, q0: np.ndarray, torques: np.ndarray) -> tuple[np.ndarray, float, float]:
    plant.reset(q0)
    trajectory, worst = [plant.q], 0.0
    start = time.perf_counter()
    for tau in torques:
        plant.advance(tau, 1e-3)
        trajectory.append(plant.q)
        worst = max(worst, plant.closure_residual()) if hasattr(plant, "model") else 0.0
    return np.array(trajectory), worst, time.perf_counter() - start


def energy_drift(options: dict, q0: np.ndarray) -> float:
    plant = MujocoPlant(t3kr.RobotParameters().without_gravity(), **options)
    plant.reset(q0, np.array([1.0, -0.6, 0.4, 0.2]))
    kinetic0 = plant.energy()[0]
    for _ in range(1000):
        plant.advance(np.zeros(4), 1e-3)
    return abs(sum(plant.energy()) - kinetic0) / kinetic0


def main() -> int:
    robot = t3kr.T3KR()
    q0, torques = torque_history(robot)
    reference, _, _ = replay(t3kr.T3KRPlant(step=1e-4), q0, torques)
    settings = []
    for integrator in ("RK4", "implicitfast"):
        for step in (1e-3, 5e-4, 2e-4, 1e-4, 5e-5):
            settings.append((integrator, step, "MuJoCo default (0.02 s)", MUJOCO_DEFAULT_SOFTNESS))
            settings.append((integrator, step, "timeconst 2·step", {"solref": (2 * step, 1.0), "solimp": STIFF}))
            for stiffness in (1e6, 1e8):
                stiff = {"solref": direct(stiffness), "solimp": STIFF}
                settings.append((integrator, step, f"direct k = {stiffness:.0e}", stiff))
    print("| integrator | step [s] | closure softness | replay max |Δq| [rad] | closure [m] | energy drift ", end="")
    print("| wall s / sim s |")
    print("|---|---|---|---|---|---|---|---|")
    for integrator, step, label, softness in settings:
        options = {"integrator": integrator, "step": step, **softness}
        try:
            trajectory, closure, wall = replay(MujocoPlant(**options), q0, torques)
            drift = energy_drift(options, q0)
        except DivergenceError:
            print(f"| {integrator} | {step:g} | {label} | diverged | | | |")
            continue
        difference = np.abs(trajectory - reference).max()
        print(
            f"| {integrator} | {step:g} | {label} | {difference:.1e} | {closure:.1e} | {drift:.1e} | {wall / 0.2:.2f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
