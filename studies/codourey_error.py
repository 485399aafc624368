"""How far is the Codourey model from the Pinocchio plant with real (bar) forearms?

Over a grid of the workspace, the largest relative error of M and of G, for several
forearm inertia shares r (Codourey's 2/3 among them; the gravity share stays 1/2, which
is exact for a bar). Relative error of a matrix: max |ΔM_ij| / max |M_ij|.

Run: python studies/codourey_error.py
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import t3kr


def workspace_grid(points: int) -> np.ndarray:
    """Poses X over the useful workspace (ψ in ±0.3 rad), shape (N, 4)."""
    xy = np.linspace(-0.2, 0.2, points)
    zs = np.linspace(-0.75, -1.1, points)
    return np.array([[x, y, z, psi] for x in xy for y in xy for z in zs for psi in (-0.3, 0.0, 0.3)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=5, help="grid points per axis (default 5)")
    args = parser.parse_args(argv)

    robot = t3kr.T3KR()
    poses = workspace_grid(args.points)
    truth = []
    for pose in poses:
        q = robot.inverse_kinematics(pose)
        mass, _, gravity = robot.dynamics(q, np.zeros(4))
        truth.append((q, mass, gravity))

    print(f"{len(poses)} poses, x, y in [-0.2, 0.2] m, z in [-1.1, -0.75] m, psi in {{-0.3, 0, 0.3}} rad\n")
    print("| inertia share r | max rel. error of M | mean rel. error of M | max rel. error of G |")
    print("|---|---|---|---|")
    for share in (0.5, 2.0 / 3.0, 0.75):
        params = dataclasses.replace(
            t3kr.RobotParameters(),
            inertias=dataclasses.replace(t3kr.Inertias(), forearm_inertia_share=share),
        )
        model = t3kr.CodoureyModel(params)
        mass_errors, gravity_errors = [], []
        for q, mass, gravity in truth:
            mass_errors.append(np.abs(model.M(q) - mass).max() / np.abs(mass).max())
            gravity_errors.append(np.abs(model.G(q) - gravity).max() / np.abs(gravity).max())
        print(f"| {share:.3f} | {max(mass_errors):.2e} | {np.mean(mass_errors):.2e} | {max(gravity_errors):.2e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
