"""Identified friction against the plant's, on a plant whose friction the regressor can represent.

`t3kr identify --preset realistic` identifies a plant whose friction also has a Stribeck term and a
load-dependent gearbox loss, which the regressor's Coulomb and viscous columns cannot separate.
This study identifies the realistic preset's reducer (N = 12) and encoders with Coulomb 4 N·m and
viscous 1 N·m·s/rad only, so the estimates can be checked against the plant's values.

Run: python studies/identify_friction.py [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

from t3kr.identification import identify

from t3kr.engine.friction import JointFriction
from t3kr.experiments.presets import preset_conditions
from t3kr.model.parameters import Drive, RobotParameters


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="output folder (a temporary one if not given)")
    args = parser.parse_args(argv)
    conditions = preset_conditions("realistic")
    friction = JointFriction(coulomb=4.0, viscous=1.0)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="identify_friction_"))
    result = identify(
        out,
        overwrite=True,
        params=RobotParameters(drive=Drive(gear_ratio=conditions.gear_ratio)),
        friction=friction,
        noise_std=conditions.noise_std,
        quantum=2 * math.pi / (2**conditions.encoder_bits * conditions.gear_ratio),
    )
    summary = result.conditions["friction"]
    print("| parameter | " + " | ".join(summary["names"]) + " |")
    print("|---|" + "---|" * len(summary["names"]))
    cells = [f"{v:.2f} ± {s:.2f}" for v, s in zip(summary["estimate"], summary["std"], strict=True)]
    print("| estimate | " + " | ".join(cells) + " |")
    print("| plant | " + " | ".join(f"{v:g}" for v in summary["true"]) + " |")
    errors = [100 * (v - t) / t for v, t in zip(summary["estimate"], summary["true"], strict=True)]
    print("| error [%] | " + " | ".join(f"{e:+.1f}" for e in errors) + " |")
    print(f"\nI_b {result.theta[0]:.4f} against {result.true_theta[0]:.4f} kg·m²; report in {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
