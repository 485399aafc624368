"""Time one batched controller step per lane against one single-instance step (µs), n = 4, 1 kHz.

Usage: python benchmarks/bench_lane_controllers.py [--steps N] [--repeats R] [--lanes 1,10,100,1000]

For every built-in controller: the floor is one step of a lone controller, measured in
this process beside each batch size (the least is kept); then `stack_controllers` of B
controllers steps all B lanes per call, each lane on its own toy model, its gains
differing lane by lane (or all equal: "same gains"). The table gives the batch's µs per
lane and per step, and that cost as a fraction of the floor. No plant is in the loop:
the measured states are fixed arrays, so only the controllers' own cost is timed.
Computed torque calls each lane's toy model in a loop (the toy model has no batched
interface, `LaneDynamicsModel`): its figure is the model's.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable

import numpy as np
from bench_controllers import DT, N_JOINTS, ToyModel, sine_reference
from t3kr.control import Algebraic, Controller, JointReference, make_controller, stack_controllers


def lane_controller(name: str, options: dict[str, object], lane: int, vary_gains: bool = True) -> Controller:
    """Lane `lane`'s controller on its own model; its default gains scaled by 1 + 0.01·lane if `vary_gains`."""
    scale = 1.0 + 0.01 * lane
    probe = make_controller(name, model=ToyModel(N_JOINTS), **options)
    gains = probe.gains  # type: ignore[attr-defined]
    scaled = {f.name: getattr(gains, f.name) * scale for f in dataclasses.fields(gains)} if vary_gains else {}
    return make_controller(name, model=ToyModel(N_JOINTS, scale), **{**options, **scaled})


def best_time(prepare: Callable[[], None], run: Callable[[], None], steps: int, repeats: int) -> float:
    """Best over repeats of the mean µs per step of `run`, each after an untimed `prepare`."""
    best = np.inf
    for _ in range(repeats):
        prepare()
        start = time.perf_counter()
        run()
        best = min(best, (time.perf_counter() - start) / steps * 1e6)
    return best


def time_single(name: str, options: dict[str, object], reference: JointReference, repeats: int) -> float:
    """µs per step of a lone controller (lane 0's) along the reference."""
    controller = lane_controller(name, options, 0)
    rng = np.random.default_rng(0)
    q = reference.q + 1e-3 * rng.standard_normal(reference.q.shape)
    qd = reference.qd + 1e-2 * rng.standard_normal(reference.qd.shape)
    steps = reference.t.shape[0]

    def run() -> None:
        step = controller.step
        for k in range(steps):
            step(k, q[k], qd[k])

    return best_time(lambda: controller.reset(reference), run, steps, repeats)


def time_batch(
    name: str, options: dict[str, object], reference: JointReference, lanes: int, repeats: int, vary_gains: bool
) -> float:
    """µs per step of a batch of `lanes` lanes (with ``observe_applied`` if it observes)."""
    batch = stack_controllers([lane_controller(name, options, j, vary_gains) for j in range(lanes)])
    rng = np.random.default_rng(0)
    shape = (reference.t.shape[0], lanes, reference.n)
    q = reference.q[:, None, :] + 1e-3 * rng.standard_normal(shape)
    qd = reference.qd[:, None, :] + 1e-2 * rng.standard_normal(shape)
    steps = reference.t.shape[0]

    def run() -> None:
        step = batch.step
        for k in range(steps):
            step(k, q[k], qd[k])

    def run_observing() -> None:
        step, observe = batch.step, batch.observe_applied
        for k in range(steps):
            observe(step(k, q[k], qd[k]))

    return best_time(lambda: batch.reset(reference), run_observing if batch.observes_applied else run, steps, repeats)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="steps per timed run")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs (best is kept)")
    parser.add_argument("--lanes", default="1,10,100,1000", help="comma-separated batch sizes B")
    args = parser.parse_args(argv)
    sizes = [int(b) for b in args.lanes.split(",")]
    reference = sine_reference(args.steps, N_JOINTS, DT)
    cases: list[tuple[str, str, dict[str, object], bool]] = [
        ("irc", "irc (finite differences)", {}, True),
        ("irc", "irc (fd, same gains all lanes)", {}, False),
        ("irc", "irc (algebraic, window 11)", {"estimator": Algebraic(window=11)}, True),
        ("ipid", "ipid (finite differences)", {}, True),
        ("ff-rise", "ff-rise", {}, True),
        ("ff-rise", "ff-rise (same gains all lanes)", {}, False),
        ("ff-st-smc", "ff-st-smc", {}, True),
        ("pd", "pd + gravity", {}, True),
        ("computed-torque", "computed-torque (toy model)", {}, True),
    ]
    print(f"n = {N_JOINTS}, dt = {DT} s, {args.steps} steps, best of {args.repeats}")
    print("gains differ lane by lane unless 'same gains'; each lane has its own model")
    print("per lane: µs per lane per step of the batch (ratio: that / one lone step); reset not timed")
    header = f"{'controller':30s} {'alone µs':>8s}" + "".join(f" {'B=' + str(b):>16s}" for b in sizes)
    print(header)
    for name, label, options, vary_gains in cases:
        floors, per_lane = [], []
        for lanes in sizes:  # the floor again beside each batch: the machine's load drifts
            floors.append(time_single(name, options, reference, args.repeats))
            per_lane.append(time_batch(name, options, reference, lanes, args.repeats, vary_gains) / lanes)
        floor = min(floors)
        cells = "".join(f" {cost:7.3f} ({cost / floor:5.3f})" for cost in per_lane)
        print(f"{label:30s} {floor:8.2f}{cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
