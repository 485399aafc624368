"""The paper's controllers on a UR5 from example-robot-data, under the T3KR's conditions.
======================================================================================

The controllers of `t3kr.control` and the simulator run unchanged on an open-chain arm
(`t3kr.serial`): a pick-and-place of three rest-to-rest quintic moves, home → A → B →
home (`--move-time` each, then `--dwell` at rest), grasping a `--payload` at A and
releasing it at B. As on the T3KR: control at 1 kHz on joint encoders with white noise
(σ = 1e-6 rad, velocity from backward differences), the controllers' model has a 25%
error on the inertial terms (weights exact) and does not know the payload; the plant is
Pinocchio's `aba` integrated by RK4 at twice the control rate.

Gain sets (`--gains`): "paper" is Table 2, as tuned for the T3KR's joints
(≈ 1.4 kg·m²); "transferred" carries it over joint by joint by the ratio of joint
inertias (`t3kr.serial.gains`: torque gains × m_i/m_T3KR, α × m_T3KR/m_i); the UR5's
m_i go from 1.9 kg·m² (shoulder) down to 0.02 kg·m² (last wrist joint). `--tune N`
adds "tuned": an Optuna CMA-ES study per controller (needs `t3kr[tune]`; the same budget of
N runs for every controller, RMSE_x on noise seed 100, every gain field scaled by a factor
searched in log scale within [1/100, 100]), started from the better of the two sets;
evaluation seeds are 0, 1, ….
IRC's improvement is given against the best gain set of each of the paper's baselines.

Run: python examples/control_ur5.py [--seeds 3] [--gains paper transferred] [--tune 30] [--save runs/]
"""

# sphinx_gallery_thumbnail_path = "_static/thumbnails/control_ur5.png"

from __future__ import annotations

import argparse
import dataclasses
import functools
import math
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
from t3kr.control import JointReference, make_controller

from t3kr.errors import DivergenceError
from t3kr.experiments.controllers import BUILTIN_CONTROLLERS, PAPER_CONTROLLERS, resolve_controller
from t3kr.experiments.run import Run, improvement
from t3kr.experiments.simulation import DEFAULT_NOISE_STD, Sensor, simulate
from t3kr.serial import (
    SerialDynamics,
    SerialPlant,
    SerialRobot,
    arrival_times,
    joint_inertias,
    load_robot,
    point_to_point_reference,
    scale_gains,
)
from t3kr.serial.gains import GAIN_CLASSES, PAPER_JOINT_INERTIA

UR_ARMS = ("ur3", "ur3_limited", "ur5", "ur5_limited", "ur10", "ur10_limited")
"""Arms with the UR5's joint layout, on which the waypoints below make sense."""

WAYPOINT_OFFSETS = np.array(
    [
        [0.6, 0.3, -0.5, 0.4, 0.5, 0.8],  # A, where the payload is grasped
        [-0.5, -0.25, 0.45, -0.35, -0.45, -0.7],  # B, where it is released
    ]
)
"""Joint offsets of A and B from the home configuration [rad] [ours]; with 1 s moves the
largest rate is 2.8 rad/s (joint 6, A → B), inside the UR5's 3.2 rad/s."""

TUNING_SEED = 100
"""Noise seed of the tuning runs (evaluation seeds are 0, 1, ...)."""


class Task(NamedTuple):
    """The pick-and-place on one arm, and the controllers' model of the arm.

    Attributes:
        robot: the arm.
        reference: joint reference at the control period.
        pose_reference: end-effector pose along it, shape (N, 4) [m, rad].
        payload_schedule: (time [s], mass [kg]) of the grasp and of the release.
        model: the controllers' model (inertia error, payload unknown).
        joint_inertia: m_i of the controllers' model along the reference [kg·m²], shape (n,).
        noise_std: encoder noise [rad].
        plant_step: RK4 step of the plant [s].
        conditions: JSON-ready description, stored with each run.
    """

    robot: SerialRobot
    reference: JointReference
    pose_reference: np.ndarray
    payload_schedule: tuple[tuple[float, float], ...]
    model: SerialDynamics
    joint_inertia: np.ndarray
    noise_std: float
    plant_step: float
    conditions: dict


def build_task(args: argparse.Namespace) -> Task:
    """The task of the command-line options."""
    robot = load_robot(args.robot)
    dt = 1.0 / args.rate
    waypoints = np.array([robot.home, *(robot.home + WAYPOINT_OFFSETS), robot.home])
    reference = point_to_point_reference(robot, waypoints, args.move_time, dt, args.dwell)
    grasp, release, _ = arrival_times(3, args.move_time, args.dwell)
    model = robot.dynamics_model(inertia_scale=args.inertia_error)
    conditions = {
        "control_rate": args.rate,
        "noise_std": args.noise,
        "inertia_error": args.inertia_error,
        "payload_kg": args.payload,
        "move_time_s": args.move_time,
        "dwell_s": args.dwell,
        "plant_steps_per_period": 2,
        "reference_inertia": args.reference_inertia,
    }
    return Task(
        robot=robot,
        reference=reference,
        pose_reference=robot.poses(reference.q),
        payload_schedule=((float(grasp), args.payload), (float(release), 0.0)),
        model=model,
        joint_inertia=joint_inertias(model, reference.q[::20]),
        noise_std=args.noise,
        plant_step=dt / 2,
        conditions=conditions,
    )


def gain_dict(gains) -> dict:
    """The fields of a gain set as floats or per-joint lists (JSON-ready)."""
    return {f.name: np.asarray(getattr(gains, f.name)).tolist() for f in dataclasses.fields(gains)}


def run_once(task: Task, key: str, gains, seed: int) -> Run:
    """One closed-loop run of controller `key` with `gains`; raises DivergenceError."""
    controller = make_controller(key, model=task.model, gains=gains)
    metadata = {
        **task.robot.metadata(),
        "controller": resolve_controller(key).label,
        "seed": int(seed),
        "conditions": task.conditions,
        "gains": gain_dict(gains),
        "payload_schedule": [list(change) for change in task.payload_schedule],
    }
    return simulate(
        SerialPlant(task.robot, step=task.plant_step),
        controller,
        task.reference,
        sensor=Sensor(task.noise_std),
        rng=np.random.default_rng(seed),
        payload_schedule=task.payload_schedule,
        cartesian_reference=task.pose_reference,
        metadata=metadata,
    )


def score(task: Task, key: str, gains, seed: int = TUNING_SEED) -> float:
    """RMSE_x [mm] of one run, +inf if it diverges (the objective of the tuning)."""
    try:
        return run_once(task, key, gains, seed).indices().rmse_x_mm
    except DivergenceError:
        return math.inf


def evaluate(task: Task, key: str, gains, seeds: int, save: Path | None, label: str, overwrite: bool = False) -> dict:
    """Indices over the seeds (mean and std), or the first divergence."""
    rows = []
    for seed in range(seeds):
        try:
            run = run_once(task, key, gains, seed)
        except DivergenceError as error:
            return {"diverged": error.headline}
        if save is not None:
            run.save(save / f"{task.robot.name}_{key}_{label}_seed{seed}.npz", overwrite=overwrite)
        rows.append(run.indices())
    result = {}
    for name in ("rmse_j_deg", "rmse_x_mm", "peak_torque_nm", "torque_noise_nm"):
        values = np.array([getattr(row, name) for row in rows], dtype=float)
        result[name], result[f"{name}_std"] = values.mean(axis=0), values.std(axis=0)
    return result


def _joints(values: np.ndarray, digits: int) -> str:
    return ", ".join(f"{value:.{digits}f}" for value in values)


def print_table(task: Task, results: dict, seeds: int) -> None:
    """The markdown table of indices, IRC's improvements and the conditions."""
    n = task.robot.n
    print(
        f"| controller | gains | RMSE_J [deg] | RMSE_x [mm] | peak abs τ [N·m] (joints 1–{n}) "
        f"| torque noise [N·m] (RMS > 50 Hz, joints 1–{n}) |"
    )
    print("|---|---|---|---|---|---|")
    for name, sets in results.items():
        for label, row in sets.items():
            if "diverged" in row:
                print(f"| {name} | {label} | {row['diverged']} | | | |")
                continue
            print(
                f"| {name} | {label} | {row['rmse_j_deg']:.5f} ± {row['rmse_j_deg_std']:.5f} "
                f"| {row['rmse_x_mm']:.4f} ± {row['rmse_x_mm_std']:.4f} | {_joints(row['peak_torque_nm'], 1)} "
                f"| {_joints(row['torque_noise_nm'], 3)} |"
            )
    best = {name: _best(sets) for name, sets in results.items()}
    if "IRC" in best and best["IRC"] is not None:
        irc_label, irc = best["IRC"]
        for name, entry in best.items():
            if name == "IRC" or name not in PAPER_CONTROLLERS or entry is None:
                continue
            label, row = entry
            print(
                f"| IMP of IRC ({irc_label}) w.r.t. {name} ({label}) | | "
                f"{improvement(row['rmse_j_deg'], irc['rmse_j_deg']):.1f} % "
                f"| {improvement(row['rmse_x_mm'], irc['rmse_x_mm']):.1f} % | | |"
            )
    c = task.conditions
    limits = _joints(task.robot.effort_limit, 0)
    print(
        f"\n{task.robot.name} (example-robot-data), moves of {c['move_time_s']:g} s with {c['dwell_s']:g} s dwells, "
        f"{c['payload_kg']:g} kg grasped at t = {task.payload_schedule[0][0]:g} s and released at "
        f"t = {task.payload_schedule[1][0]:g} s. Control rate {c['control_rate']:g} Hz, joint noise "
        f"σ = {c['noise_std']:g} rad, controllers' inertia error ×{c['inertia_error']:g} (weights exact), payload "
        f"unknown to the models, no torque saturation (the URDF's limits: {limits} N·m). Mean ± std over {seeds} "
        f"noise seed(s). Joint inertias m_i = {_joints(task.joint_inertia, 4)} kg·m² (reference "
        f"{c['reference_inertia']:g} kg·m²)."
    )


def _best(sets: dict):
    finite = [(label, row) for label, row in sets.items() if "diverged" not in row]
    return min(finite, key=lambda entry: entry[1]["rmse_j_deg"]) if finite else None


def print_gains(gain_sets: dict) -> None:
    """Every gain set used, per controller (per-joint vectors in joint order)."""
    print("\nGains:")
    for name, sets in gain_sets.items():
        for label, gains in sets.items():
            text = "; ".join(
                f"{field}={_joints(np.atleast_1d(value), 4) if np.ndim(value) else format(value, '.4g')}"
                for field, value in gain_dict(gains).items()
            )
            print(f"- {name} ({label}): {text}")


def tune_factors(objective, start, trials: int):
    """The best of `trials` gain sets: `start` and `start` with each field scaled by a log-uniform factor.

    One Optuna CMA-ES study (the start enqueued first); a diverged run (objective = +∞) is a failed trial.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    fields = [field.name for field in dataclasses.fields(start)]
    study = optuna.create_study(sampler=optuna.samplers.CmaEsSampler(seed=0, warn_independent_sampling=False))
    study.enqueue_trial({name: 1.0 for name in fields})

    def scaled(factors):
        return dataclasses.replace(start, **{name: np.asarray(getattr(start, name)) * factors[name] for name in fields})

    for _ in range(trials):
        trial = study.ask()
        value = objective(scaled({name: trial.suggest_float(name, 1e-2, 1e2, log=True) for name in fields}))
        study.tell(trial, value if math.isfinite(value) else None,
                   state=None if math.isfinite(value) else optuna.trial.TrialState.FAIL)  # fmt: skip
    complete = [trial for trial in study.trials if trial.state == optuna.trial.TrialState.COMPLETE]
    return scaled(study.best_params) if complete else start


def main(argv: list[str] | None = None) -> int:
    """Run the example; returns the exit status."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--robot", choices=UR_ARMS, default="ur5", help="arm of example-robot-data (default ur5)")
    parser.add_argument(
        "--controllers",
        nargs="+",
        default=["IRC", "FF-RISE", "FF-ST-SMC", "iPID"],
        choices=list(BUILTIN_CONTROLLERS),
        help="labels (default: IRC FF-RISE FF-ST-SMC iPID)",
    )
    parser.add_argument("--gains", nargs="+", default=["paper", "transferred"], choices=["paper", "transferred"])
    parser.add_argument("--tune", type=int, default=0, metavar="N", help="tune each controller with N runs (0: off)")
    parser.add_argument("--seeds", type=int, default=3, help="noise seeds 0 … seeds − 1 (default 3)")
    parser.add_argument("--move-time", type=float, default=1.0, help="duration of each move [s] (default 1)")
    parser.add_argument("--dwell", type=float, default=0.25, help="rest after each move [s] (default 0.25)")
    parser.add_argument("--payload", type=float, default=2.0, help="mass grasped at A [kg] (default 2)")
    parser.add_argument("--inertia-error", type=float, default=1.25, help="factor on the model's inertia (1.25)")
    parser.add_argument("--noise", type=float, default=DEFAULT_NOISE_STD, help="encoder noise σ [rad] (1e-6)")
    parser.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    parser.add_argument(
        "--reference-inertia",
        type=float,
        default=PAPER_JOINT_INERTIA,
        help=f"joint inertia the paper's gains are tuned for [kg·m²] (default {PAPER_JOINT_INERTIA})",
    )
    parser.add_argument("--save", type=Path, default=None, metavar="DIR", help="write every run (.npz) here")
    parser.add_argument("--overwrite", action="store_true", help="replace run files that exist in --save DIR")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.tune < 0:
        parser.error("--seeds must be >= 1 and --tune >= 0")

    task = build_task(args)
    if args.save is not None:
        args.save.mkdir(parents=True, exist_ok=True)
    results: dict = {}
    gain_sets: dict = {}
    for display in args.controllers:
        key = BUILTIN_CONTROLLERS[display]
        candidates = {}
        if "paper" in args.gains:
            candidates["paper"] = GAIN_CLASSES[key]()
        if "transferred" in args.gains:
            candidates["transferred"] = scale_gains(key, task.joint_inertia, args.reference_inertia)
        if args.tune:
            objective = functools.partial(score, task, key)
            candidates["tuned"] = tune_factors(objective, min(candidates.values(), key=objective), args.tune)
        gain_sets[display] = candidates
        try:
            results[display] = {
                label: evaluate(task, key, gains, args.seeds, args.save, label, args.overwrite)
                for label, gains in candidates.items()
            }
        except FileExistsError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
    print_table(task, results, args.seeds)
    print_gains(gain_sets)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
