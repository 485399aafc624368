"""Campaign throughput on the single engine: 1 against 2 workers, and the 1,000-run campaign.

(The lockstep engine's campaign, against this one, is `bench_lanes.py`'s.)

Usage: python benchmarks/bench_campaign.py [--samples 333] [--speedup-samples 40] [--out DIR]
       [--skip-full] [--skip-speedup] [--floor-samples 6]
       python benchmarks/bench_campaign.py --config-ab ROUNDS

The spec of issue 13: Scenario 1, the paper's three controllers, the four per-group inertia
errors uniform in ±25% and the noise log-uniform in 1e-7–1e-5 rad, on LocalClusters bound to
127.0.0.1.

1. Speed-up: `--speedup-samples` samples on 1 and on 2 workers, each on a cluster started and
   warmed (every worker has run samples) before the clock starts, so the ratio is that of the
   runs, not of the start-up.
2. The 1,000-run campaign (333 samples × 3) on 2 workers, wall time from the cluster's start
   to the written report.

Each line also gives the workers' CPU time (summed `process_time` of the worker processes):
on a machine shared with other jobs the wall time moves with their load, the CPU time per run
much less; the script prints the load average. The floor is the CPU time per run of the same
spec's first `--floor-samples` samples in this process, without Dask (after a warm one);
measured in two processes at once, it shows what two busy cores cost each other without Dask.
The workers' CPU time per run over the floor is that sharing plus Dask's overhead.

3. `--config-ab ROUNDS` alone: the workers' CPU per run with Dask's defaults and with the
   campaign's `LOCAL_CLUSTER_CONFIG`, on two 1-worker clusters fed the same samples in turn.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

from t3kr.experiments.campaign import CampaignSpec, run_campaign, runner
from t3kr.experiments.campaign.runner import dask_client, run_batch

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


def _worker_cpu(client) -> float:
    """CPU time [s] used so far by the cluster's worker processes, summed."""
    return sum(client.run(time.process_time).values())


def floor_cpu_per_run(spec: CampaignSpec, samples: int) -> float:
    """CPU time [s] per run of `samples` samples run in this process, after one warm sample."""
    run_batch(spec, [(spec.samples - 1, spec.controllers)], "single")
    start = time.process_time()
    rows = run_batch(spec, [(index, spec.controllers) for index in range(samples)], "single")
    return (time.process_time() - start) / len(rows)


def _floor_of_spec(document: dict, samples: int) -> float:
    return floor_cpu_per_run(CampaignSpec.from_dict(document), samples)


def paired_floor(samples: int) -> list[float]:
    """The floor measured in two processes side by side: what sharing the two cores costs alone."""
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        return list(pool.map(_floor_of_spec, [SPEC, SPEC], [samples, samples]))


def measured_campaign(spec: CampaignSpec, out: Path, workers: int, warm: bool) -> dict:
    """Wall time and worker CPU time of `spec` on a LocalCluster of `workers` processes.

    With `warm`, the clock starts after the cluster is up and every worker has run one sample
    (imports and scenario built); without, it includes the cluster's start.
    """
    start = time.perf_counter()
    with dask_client(workers=workers) as client:
        if warm:
            warmup = dataclasses.replace(spec, samples=2 * workers, seed=spec.seed + 1)
            run_campaign(warmup, out / "warm", client=client, write_report=False, engine="single")
            start = time.perf_counter()
        cpu = _worker_cpu(client)
        result = run_campaign(spec, out / "timed", client=client, engine="single")
        wall = time.perf_counter() - start
        cpu = _worker_cpu(client) - cpu
    runs = result.table.num_rows
    return {"runs": runs, "wall_s": wall, "runs_per_s": runs / wall, "cpu_s": cpu, "cpu_s_per_run": cpu / runs}


def config_ab(spec: CampaignSpec, rounds: int, samples: int) -> dict:
    """Worker CPU time [s] per run with Dask's defaults and with `LOCAL_CLUSTER_CONFIG`.

    Two 1-worker clusters are up at once and get the same `samples` samples each round, one
    after the other and first in turn, so the machine's drifting load falls on both alike.
    """
    settings = {"Dask's defaults": {}, "LOCAL_CLUSTER_CONFIG": runner.LOCAL_CLUSTER_CONFIG}
    with contextlib.ExitStack() as stack:
        clients = {}
        for name, config in settings.items():
            clients[name] = stack.enter_context(dask_client(workers=1, config=config))
            clients[name].submit(run_batch, spec, [(spec.samples - 1, spec.controllers)]).result()
        cpu = dict.fromkeys(settings, 0.0)
        runs = dict.fromkeys(settings, 0)
        for round_ in range(rounds):
            batch = [(round_ * samples + i, spec.controllers) for i in range(samples)]
            for name in list(settings)[:: 1 if round_ % 2 == 0 else -1]:
                start = _worker_cpu(clients[name])
                rows = clients[name].submit(run_batch, spec, batch, pure=False).result()
                cpu[name] += _worker_cpu(clients[name]) - start
                runs[name] += len(rows)
    return {name: cpu[name] / runs[name] for name in settings}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=333, help="samples of the full campaign (default 333)")
    parser.add_argument("--speedup-samples", type=int, default=40, help="samples of the 1-vs-2 runs (default 40)")
    parser.add_argument("--floor-samples", type=int, default=6, help="samples of the in-process floor (default 6)")
    parser.add_argument(
        "--config-ab",
        type=int,
        metavar="ROUNDS",
        help="only compare Dask's defaults with LOCAL_CLUSTER_CONFIG over ROUNDS rounds of 4 samples",
    )
    parser.add_argument("--out", help="folder for the campaigns (default: a temporary one)")
    parser.add_argument("--skip-full", action="store_true", help="only the 1-vs-2-worker measurement")
    parser.add_argument("--skip-speedup", action="store_true", help="only the full campaign")
    args = parser.parse_args(argv)
    if args.config_ab is not None:
        if args.config_ab < 1:
            parser.error(f"--config-ab must be >= 1 round, got {args.config_ab}")
        spec = CampaignSpec.from_dict({**SPEC, "samples": 4 * args.config_ab + 1})
        per_run = config_ab(spec, args.config_ab, samples=4)
        print(", ".join(f"{name}: {value:.3f} s CPU per run" for name, value in per_run.items()))
        ratio = per_run["Dask's defaults"] / per_run["LOCAL_CLUSTER_CONFIG"]
        print(f"defaults over ours: {ratio:.2f}x; load average {os.getloadavg()[0]:.1f}")
        return 0
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_campaign_"))
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.1f}; folders in {out}")
    floor = floor_cpu_per_run(CampaignSpec.from_dict(SPEC), args.floor_samples)
    print(f"floor, in this process without Dask: {floor:.3f} s CPU per run")
    pair = paired_floor(args.floor_samples)
    print(f"floor, two processes side by side: {pair[0]:.3f} and {pair[1]:.3f} s CPU per run")
    if not args.skip_speedup:
        spec = CampaignSpec.from_dict({**SPEC, "samples": args.speedup_samples})
        rates = {}
        for workers in (1, 2):
            rates[workers] = measured_campaign(spec, out / f"w{workers}", workers, warm=True)
            r = rates[workers]
            print(
                f"{r['runs']} runs, {workers} worker(s), warm: {r['wall_s']:.1f} s, {r['runs_per_s']:.2f} runs/s, "
                f"worker CPU {r['cpu_s_per_run']:.3f} s per run ({r['cpu_s_per_run'] / floor:.2f}x the floor); "
                f"load average {os.getloadavg()[0]:.1f}"
            )
        print(f"speed-up 2 vs 1 workers: {rates[2]['runs_per_s'] / rates[1]['runs_per_s']:.2f}x (wall)")
    if not args.skip_full:
        spec = CampaignSpec.from_dict({**SPEC, "samples": args.samples})
        r = measured_campaign(spec, out / "full", workers=2, warm=False)
        print(
            f"full campaign: {r['runs']} runs on 2 workers in {r['wall_s']:.1f} s from the cluster's start to the "
            f"report ({r['runs_per_s']:.2f} runs/s), worker CPU {r['cpu_s']:.0f} s ({r['cpu_s_per_run']:.3f} s per "
            f"run, {r['cpu_s_per_run'] / floor:.2f}x the floor, {r['cpu_s'] / r['wall_s']:.2f} cores used on average); "
            f"load average {os.getloadavg()[0]:.1f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
