"""A 3-DOF Delta robot with parallelogram forearms, built from its URDF and closure file.
======================================================================================


The Delta of `urdf/examples/` (three arms driven by `motor_1..3` at 0°, 120°, 240°, each
carrying a parallelogram of two bars hung by universal joints and closed on the plate by
points) is loaded with `t3kr.load_closed_loop`: 18 joints, 6 point closures (18 rows) of
rank 15, one redundant row per parallelogram, mobility 3. The plate sits on three
virtual prismatic joints (massless links), which keep its orientation as the
parallelograms do. The script prints

- the passive check: 1 s with zero torques from a moving start, the energy drift
  max abs(ΔE) / T(0) and the largest closure residual of `t3kr.ClosedLoopPlant`;
- each controller on rest-to-rest quintic moves through three waypoints of the arms (control at
  1 kHz, encoder noise σ = 1e-6 rad, the paper's gains carried over by joint inertia,
  the feedforward controllers on the exact reduced model): RMSE_J, RMSE_x of the plate,
  peak torque, and the closure residual at the end;

and writes a replay of every run (`--replay`, an HTML file; `t3kr replay RUN.npz` draws
saved runs the same way).

Run: python examples/delta3.py [--controllers IRC FF-RISE] [--replay delta3.html]
"""

# sphinx_gallery_thumbnail_path = "_static/thumbnails/delta3.png"

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import t3kr
from t3kr.experiments.closed_loop_task import TABLE_HEADER, compare_controllers, passive_check, robot_summary
from t3kr.model.example_robots import example_path
from t3kr.trajectory import rest_to_rest_moves
from t3kr.viewer.replay import write_replay

WAYPOINTS = np.array([[0.0, 0.0, 0.0], [0.3, 0.3, 0.3], [0.35, -0.1, 0.1], [0.0, 0.0, 0.0]])
"""Arm angles from the neutral configuration [rad] [ours]: home, plate 0.1 m lower, off-axis, home."""
PLANT_STEP = 1e-3
"""RK4 step [s]: one per control period (energy drift ~1e-8 of T(0), see the passive check)."""


def main(argv: list[str] | None = None) -> int:
    """Run the example; returns the exit status."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument(
        "--controllers", nargs="+", default=["IRC", "FF-RISE", "FF-ST-SMC", "iPID"],
        choices=["IRC", "FF-RISE", "FF-ST-SMC", "iPID", "CT", "PD"], help="controllers (labels)",
    )  # fmt: skip
    parser.add_argument("--move-time", type=float, default=0.6, help="duration of each move [s] (default 0.6)")
    parser.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    parser.add_argument("--replay", type=Path, default=Path("delta3.html"), help="HTML replay to write")
    parser.add_argument("--save", type=Path, default=None, metavar="DIR", help="also write each run (.npz) here")
    args = parser.parse_args(argv)

    robot = t3kr.load_closed_loop(example_path("delta.urdf"), example_path("delta.yaml"), end_frame="plate")
    print(robot_summary(robot))
    print(passive_check(robot, step=PLANT_STEP).summary())
    reference = rest_to_rest_moves(WAYPOINTS, args.move_time, 1.0 / args.rate, dwell=0.1)
    runs = []
    print(TABLE_HEADER)
    rows = compare_controllers(robot, args.controllers, reference, PLANT_STEP, {"scenario": "waypoints"})
    for name, run, row in rows:
        print(row)
        if run is not None:
            runs.append(run)
            if args.save is not None:
                run.save(args.save / f"delta3_{name}.npz", overwrite=True)
    if not runs:
        return 1
    path = write_replay(runs, args.replay, overwrite=True)
    print(f"replay: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
