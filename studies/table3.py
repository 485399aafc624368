"""Table 3, reproduced on the paper preset and on the realistic one: the records of the docs' tables.

Runs `t3kr reproduce` (the paper's three controllers, both scenarios, three noise seeds, Table 2's
gains) on each preset without replays or figures, and keeps its `results.json` (with the
provenance of the code that made it) as `studies/table3/PRESET/results.json`.

Run: python studies/table3.py [--presets paper realistic]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from t3kr.experiments.presets import preset_conditions
from t3kr.jobs.reproduce import reproduce

HERE = Path(__file__).resolve().parent / "table3"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--presets", nargs="+", default=["paper", "realistic"], choices=["paper", "realistic"])
    args = parser.parse_args(argv)
    for preset in args.presets:
        with tempfile.TemporaryDirectory() as folder:
            out = Path(folder) / preset
            reproduce(out, seeds=3, conditions=preset_conditions(preset), replays=False, figures=False)
            target = HERE / preset
            target.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(out / "results.json", target / "results.json")
            shutil.copyfile(out / "table.md", target / "table.md")
        print(f"{preset}: {target / 'results.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
