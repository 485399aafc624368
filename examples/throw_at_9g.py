"""Scenario 2 (9 G): robustness to speed, with the lower-level API.
================================================================

Builds the task, the plant, the uncertain model and the controllers by hand, runs them,
and compares the peak torques with the actuator limit (28.9 N·m): the gear ratio N that
would bring each controller's peak motor torque under the limit is printed too.

Run: python examples/throw_at_9g.py [--controllers irc ff-rise ff-st-smc] [--seed 0]
"""

# sphinx_gallery_thumbnail_path = "_static/thumbnails/throw_at_9g.png"

from __future__ import annotations

import argparse

import numpy as np
from t3kr.control import make_controller

import t3kr
from t3kr.experiments.simulation import Sensor, simulate
from t3kr.trajectory.pick_and_throw import plan_pick_and_throw, sample_reference, scenario_task


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--controllers", nargs="+", default=["irc", "ff-rise", "ff-st-smc"])
    parser.add_argument("--seed", type=int, default=0, help="measurement-noise seed")
    args = parser.parse_args(argv)

    robot = t3kr.T3KR()
    plan = plan_pick_and_throw(scenario_task(2))
    reference = sample_reference(robot, plan, dt=1e-3)
    model = robot.with_inertia_error(1.25)  # the controllers' model: 25% inertia error, no payload
    limit = robot.params.drive.motor_torque_limit
    print(
        f"Scenario 2: {plan.task.acceleration_g:g} G, {plan.path.duration:.2f} s, 1 kHz control, "
        f"saturation off, actuator limit {limit:g} N·m\n"
    )
    print("| controller | RMSE_x [mm] | peak torque per joint [N·m] | gear ratio for the limit* |")
    print("|---|---|---|---|")
    for name in args.controllers:
        run = simulate(
            t3kr.T3KRPlant(step=5e-4),
            make_controller(name, model=model),
            reference.joints,
            sensor=Sensor(),
            rng=np.random.default_rng(args.seed),
            payload_schedule=plan.payload_schedule(),
            cartesian_reference=reference.pose,
            release_times=plan.release_times,
            metadata={"target": list(plan.task.target)},
        )
        indices = run.indices()
        peak = max(indices.peak_torque_nm)
        print(
            f"| {name} | {indices.rmse_x_mm:.4f} | {', '.join(f'{v:.0f}' for v in indices.peak_torque_nm)} "
            f"| {peak / limit:.1f} |"
        )
    print(
        "\n* peak joint torque / motor limit, ignoring the reflected rotor inertia N²·I_act, which adds "
        "to the torque: see studies/gear_ratio.py for the exact figure."
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
