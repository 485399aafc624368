"""Campaign throughput: the issue's 1,000-run campaign, and 1 against 2 workers.

Usage: python benchmarks/bench_campaign.py [--samples 333] [--speedup-samples 40] [--out DIR]

1. The 1,000-run campaign of issue 13: Scenario 1, the paper's three controllers, 333
   samples, the four per-group inertia errors uniform in ±25% and the noise log-uniform in
   1e-7–1e-5 rad, on a LocalCluster of 2 workers (127.0.0.1). Wall time from the call to the
   written report, the cluster's start included.
2. Speed-up: the same spec with fewer samples on 1 and on 2 workers, each on a cluster
   started (and warmed by one sample) before the clock starts, so the ratio is that of the
   runs, not of the start-up.

Wall times on a shared machine: other jobs move them; the script prints the load average.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

from t3kr.experiments.campaign import CampaignSpec, run_campaign
from t3kr.experiments.campaign.runner import dask_client

SPEC = {
    "scenario": 1,
    "controllers": ["IRC", "FF-RISE", "FF-ST-SMC"],
    "samples": 333,
    "seed": 0,
    "vary": {
        "actuator_inertia_error": {"uniform": [-0.25, 0.25]},
        "rear_arm_inertia_error": {"uniform": [-0.25, 0.25]},
        "forearm_inertia_error": {"uniform": [-0.25, 0.25]},
        "plate_inertia_error": {"uniform": [-0.25, 0.25]},
        "noise_std": {"loguniform": [1e-7, 1e-5]},
    },
    "fixed": {"inertia_error": 1.0},
}


def timed_campaign(spec: CampaignSpec, out: Path, workers: int) -> tuple[float, int]:
    start = time.perf_counter()
    result = run_campaign(spec, out, workers=workers)
    return time.perf_counter() - start, result.table.num_rows


def runs_per_second(spec: CampaignSpec, out: Path, workers: int) -> float:
    """Runs per second on a started, warmed cluster of `workers` processes."""
    with dask_client(workers=workers) as client:
        warm = dataclasses.replace(spec, samples=workers, seed=spec.seed + 1)
        run_campaign(warm, out / "warm", client=client, write_report=False)
        start = time.perf_counter()
        result = run_campaign(spec, out / "timed", client=client, write_report=False)
        return result.table.num_rows / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=333, help="samples of the full campaign (default 333)")
    parser.add_argument("--speedup-samples", type=int, default=40, help="samples of the 1-vs-2 runs (default 40)")
    parser.add_argument("--out", help="folder for the campaigns (default: a temporary one)")
    parser.add_argument("--skip-full", action="store_true", help="only the 1-vs-2-worker measurement")
    args = parser.parse_args(argv)
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_campaign_"))
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.1f}; folders in {out}")
    if not args.skip_full:
        spec = CampaignSpec.from_dict({**SPEC, "samples": args.samples})
        elapsed, rows = timed_campaign(spec, out / "full", workers=2)
        print(
            f"full campaign: {rows} runs on 2 workers in {elapsed:.1f} s ({rows / elapsed:.2f} runs/s), "
            f"report in {out / 'full' / 'report.md'}; load average {os.getloadavg()[0]:.1f}"
        )
    spec = CampaignSpec.from_dict({**SPEC, "samples": args.speedup_samples})
    rates = {workers: runs_per_second(spec, out / f"w{workers}", workers) for workers in (1, 2)}
    print(
        f"{spec.runs} runs: 1 worker {rates[1]:.2f} runs/s, 2 workers {rates[2]:.2f} runs/s, "
        f"speed-up {rates[2] / rates[1]:.2f}x; load average {os.getloadavg()[0]:.1f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
