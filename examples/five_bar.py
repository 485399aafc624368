"""A planar five-bar linkage, a closed-loop robot built from its URDF and closure file.
====================================================================================


The five-bar of `urdf/examples/` (two cranks driven by `motor_1`, `motor_2`, two distal
links joined at the tip, in a vertical plane) is loaded with `t3kr.load_closed_loop`,
closed either by a point (`--closure 3d`: 3 rows, rank 2) or by a frame weld with the tip
joint kept in the tree (`--closure 6d`: 6 rows, rank 3). The script prints

- the passive check: 1 s with zero torques from a moving start, the energy drift
  max abs(ΔE) / T(0) and the largest closure residual of `t3kr.ClosedLoopPlant`;
- each controller on rest-to-rest quintic moves through three waypoints (control at
  1 kHz, encoder noise σ = 1e-6 rad, the paper's gains carried over by joint inertia,
  the feedforward controllers on the exact reduced model): RMSE_J, RMSE_x of the tip,
  peak torque, and the closure residual at the end;

and writes a replay of every run (`--replay`, an HTML file; `t3kr replay RUN.npz` draws
saved runs the same way).

Run: python examples/five_bar.py [--closure 3d|6d] [--controllers IRC FF-RISE] [--replay five_bar.html]
"""

# sphinx_gallery_thumbnail_path = "_static/thumbnails/five_bar.png"

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import t3kr
from t3kr.experiments.closed_loop_task import TABLE_HEADER, compare_controllers, passive_check, robot_summary
from t3kr.model.example_robots import example_path
from t3kr.trajectory import rest_to_rest_moves
from t3kr.viewer.replay import write_replay

FILES = {"3d": ("five_bar.urdf", "five_bar_3d.yaml"), "6d": ("five_bar_6d.urdf", "five_bar_6d.yaml")}
WAYPOINTS = np.array([[0.0, 0.0], [0.35, -0.15], [-0.2, 0.3], [0.0, 0.0]])
"""Crank angles from the neutral configuration [rad] [ours]: home, two poses, home."""
PLANT_STEP = 2.5e-4
"""RK4 step [s]: the light five-bar swings fast; 1 ms gives an energy drift of ~1e-5 of T(0)."""


def main(argv: list[str] | None = None) -> int:
    """Run the example; returns the exit status."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--closure", choices=list(FILES), default="3d", help="point (3d) or weld (6d) closure")
    parser.add_argument(
        "--controllers", nargs="+", default=["IRC", "FF-RISE", "FF-ST-SMC", "iPID"],
        choices=["IRC", "FF-RISE", "FF-ST-SMC", "iPID", "CT", "PD"], help="controllers (labels)",
    )  # fmt: skip
    parser.add_argument("--move-time", type=float, default=0.6, help="duration of each move [s] (default 0.6)")
    parser.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    parser.add_argument("--replay", type=Path, default=Path("five_bar.html"), help="HTML replay to write")
    parser.add_argument("--save", type=Path, default=None, metavar="DIR", help="also write each run (.npz) here")
    args = parser.parse_args(argv)

    urdf, closures = (example_path(name) for name in FILES[args.closure])
    robot = t3kr.load_closed_loop(urdf, closures, end_frame="tip_1")
    print(robot_summary(robot))
    print(passive_check(robot, step=PLANT_STEP).summary())
    reference = rest_to_rest_moves(WAYPOINTS, args.move_time, 1.0 / args.rate, dwell=0.1)
    runs = []
    print(TABLE_HEADER)
    rows = compare_controllers(robot, args.controllers, reference, PLANT_STEP, {"scenario": args.closure})
    for name, run, row in rows:
        print(row)
        if run is not None:
            runs.append(run)
            if args.save is not None:
                run.save(args.save / f"five_bar_{args.closure}_{name}.npz", overwrite=True)
    if not runs:
        return 1
    path = write_replay(runs, args.replay, overwrite=True)
    print(f"replay: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
