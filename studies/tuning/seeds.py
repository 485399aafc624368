"""Held-out results of `t3kr tune` studies side by side: how much the sampler's seed moves them.

Each argument is the output folder of one `t3kr tune` run (its `tuning.json` and
`heldout.json`). The table gives, per folder, the preset, the training samples, the sampler
seed, the trials per controller, each tuned controller's held-out median RMSE_x with its median torque noise, and
the paired ratios of the baselines to tuned IRC (median ratio [95% bootstrap CI], win rate).

The README's folders (`--seed` 0, 1, 2 on both presets, 40 trials then `--resume` to 80):

    python studies/tuning/seeds.py studies/tuning/paper studies/tuning/seeds/paper_seed{1,2}
        studies/tuning/realistic studies/tuning/seeds/realistic_seed{1,2}   (one line)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

CONTROLLERS = ("IRC", "FF-RISE", "FF-ST-SMC")
REFERENCE = "IRC tuned"


def _paired(heldout: dict, candidate: str) -> str:
    for entry in heldout["paired"]:
        if entry["candidate"] == candidate and entry["reference"] == REFERENCE:
            return (
                f"{entry['median_ratio']:.3f} [{entry['ratio_ci_low']:.3f}, {entry['ratio_ci_high']:.3f}], "
                f"{100 * entry['win_rate']:.0f} %"
            )
    return "—"


def row(folder: Path) -> str:
    """One markdown row for the study in `folder`."""
    tuning = json.loads((folder / "tuning.json").read_text())
    heldout = json.loads((folder / "heldout.json").read_text())
    preset = (tuning.get("training") or {}).get("preset", "?")
    trials = {entry["trials"] for entry in tuning["controllers"].values()}
    samples = (tuning.get("training") or {}).get("samples", "?")
    cells = [preset, str(samples), str(tuning["settings"]["seed"]), "/".join(str(n) for n in sorted(trials))]
    for name in CONTROLLERS:
        described = heldout["describe"][f"{name} tuned"]
        at_limit = described.get("mean_time_at_limit")  # absent from a study run before the index existed
        share = "—" if at_limit is None else f"{100 * at_limit:.1f} %"
        cells.append(f"{described['median']:.4f} ({described['median_torque_noise_nm']:.1f}, {share})")
    cells += [_paired(heldout, f"{name} tuned") for name in CONTROLLERS[1:]]
    return "| " + " | ".join(cells) + " |"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="output folders of `t3kr tune`")
    args = parser.parse_args(argv)
    header = ["preset", "training samples", "sampler seed", "trials"]
    header += [f"{name} tuned: median RMSE_x [mm] (torque noise [N·m], time at limit)" for name in CONTROLLERS]
    header += [f"{name} / IRC tuned" for name in CONTROLLERS[1:]]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for folder in args.folders:
        print(row(folder))
    return 0


if __name__ == "__main__":
    sys.exit(main())
