"""The `t3kr` command line."""

from __future__ import annotations

import argparse
import sys

import numpy as np


def _info(args: argparse.Namespace) -> int:
    import t3kr
    from t3kr.codourey import CodoureyModel

    robot = t3kr.T3KR()
    model = robot.closed_loop.model
    print(f"T3KR model from {robot.closed_loop.source}")
    print(f"  tree: {model.nq} joints, {len(robot.closed_loop.frame_pairs)} point closures, 4 actuated")
    pose = np.array([0.0, 0.0, -0.9, 0.0])
    q = robot.inverse_kinematics(pose)
    print(f"  IK of X = {pose} -> q = {np.round(q, 6)} rad")
    print(f"  FK(IK(X)) - X = {np.abs(robot.forward_kinematics(q) - pose).max():.1e}")
    mass, _, gravity = robot.dynamics(q, np.zeros(4))
    print(f"  M eigenvalues: {np.round(np.linalg.eigvalsh(mass), 4)} kg·m²; G = {np.round(gravity, 3)} N·m")
    codourey = CodoureyModel()
    print(f"  Codourey vs Pinocchio at X: max |ΔM|/max|M| = {np.abs(codourey.M(q) - mass).max() / np.abs(mass).max():.2e}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the `t3kr` command."""
    parser = argparse.ArgumentParser(prog="t3kr", description="T3KR control research toolkit")
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="print the model summary and a kinematics/dynamics check")
    info.set_defaults(handler=_info)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `t3kr` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except Exception as error:  # noqa: BLE001  (our errors become one clear line)
        from t3kr.errors import T3KRError

        if isinstance(error, T3KRError | FileExistsError | FileNotFoundError):
            print(f"t3kr {args.command}: error: {error}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    raise SystemExit(main())
