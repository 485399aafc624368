"""Cost per lane of the lanes' exact dynamics (`t3kr.model.lanes.T3KRLanes`), numpy against numba.

For B = 1, 10, 100, 1000 lanes (random parameters, states spread over the workspace), the
CPU time per lane of one `acceleration` and of one `advance(tau, 1e-3)` (one RK4 step), as
a ratio to the floor measured in this process: one `pin.constraintDynamics` call on the
22-joint tree (a plant's RK4 step costs 4 of them). Times are the best of 5 batches in
CPU time (the machine is shared). The numba rows appear when numba imports; `--compile`
adds numba's compile time (cold, in a fresh process with an empty cache) and the time to
load the cached machine code.

Run: python benchmarks/bench_lane_dynamics.py [--compile] [--lanes 1 10 100 1000]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

from t3kr.model import lanes as lanes_module
from t3kr.model.lanes import T3KRLanes
from t3kr.model.parameters import RobotParameters
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR

BATCHES = 5


def per_call_s(function, repeat: int, setup=None) -> float:
    """Best CPU time of one call over `BATCHES` batches of `repeat` calls [s] (`setup()` before each, untimed)."""
    function()
    best = float("inf")
    for _ in range(BATCHES):
        if setup is not None:
            setup()
        start = time.process_time()
        for _ in range(repeat):
            function()
        best = min(best, time.process_time() - start)
    return best / repeat


def floor_s() -> float:
    """One `pin.constraintDynamics` call of the plant's tree [s] (exact KKT, the plant's settings)."""
    plant = T3KRPlant()
    q = plant.kinematics.inverse(np.array([0.1, -0.05, -0.9, 0.05]))
    plant.reset(q, np.array([1.0, -0.5, 0.3, 0.2]))
    constraints = plant.robot.constraints
    configuration, velocity = plant.configuration, plant.velocity
    tau = plant.robot.actuated_torque(np.array([30.0, -10.0, 5.0, 12.0]))
    return per_call_s(lambda: constraints.acceleration(configuration, velocity, tau), 3000)


def lanes_setup(n_lanes: int, seed: int = 0):
    """Lanes with random mass scales and payloads, states in the workspace, and τ = G(q) (they hover)."""
    rng = np.random.default_rng(seed)
    distinct = [
        RobotParameters().with_body_mass_scales(*rng.uniform(0.8, 1.2, 4)).with_payload(rng.uniform(0.0, 0.15))
        for _ in range(min(n_lanes, 8))
    ]
    params = [distinct[k % len(distinct)] for k in range(n_lanes)]
    robot = T3KR()
    poses = np.column_stack(
        [
            rng.uniform(-0.2, 0.2, n_lanes),
            rng.uniform(-0.2, 0.2, n_lanes),
            rng.uniform(-1.05, -0.75, n_lanes),
            rng.uniform(-0.4, 0.4, n_lanes),
        ]
    )
    q = np.array([robot.inverse_kinematics(pose) for pose in poses])
    qd = rng.uniform(-0.5, 0.5, (n_lanes, 4))
    models = {p: T3KR(p) for p in distinct}
    tau = np.array([models[p].G(row) for p, row in zip(params, q, strict=True)])
    return params, q, qd, tau


def measure(backend: str, n_lanes: int) -> tuple[float, float]:
    """(acceleration, one RK4 step) per lane [s] for `n_lanes` lanes on `backend`."""
    params, q, qd, tau = lanes_setup(n_lanes)
    lanes = T3KRLanes(params, backend=backend)
    lanes.reset(q, qd)
    repeat = max(3, 2000 // n_lanes)
    acceleration = per_call_s(lambda: lanes.acceleration(tau), repeat)

    def step() -> None:
        if lanes.advance(tau, 1e-3):
            raise RuntimeError("a lane failed during the benchmark")

    # At most 0.2 s of motion per batch from the same start, so every lane stays in the workspace.
    advance = per_call_s(step, min(repeat, 200), setup=lambda: lanes.reset(q, qd))
    return acceleration / n_lanes, advance / n_lanes


COMPILE_SCRIPT = """
import time
start = time.perf_counter()
import numpy as np
from t3kr.model import lanes_numba
from t3kr.model.lanes import T3KRLanes
from t3kr.model.parameters import RobotParameters
imported = time.perf_counter()
lanes = T3KRLanes([RobotParameters()], backend="numba")
q = lanes.kinematics.inverse(np.array([0.0, 0.0, -0.9, 0.0]))[None]
lanes.reset(q)
built = time.perf_counter()
lanes.acceleration(np.zeros((1, 4)))
lanes.advance(np.zeros((1, 4)), 1e-3)
done = time.perf_counter()
print(f"{imported - start:.2f} {done - built:.2f}")
"""


def compile_times() -> tuple[tuple[float, float], tuple[float, float]]:
    """((import, first calls) cold, (import, first calls) cached) [s], each in a fresh process."""
    results = []
    with tempfile.TemporaryDirectory() as cache:
        environment = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):  # the first process compiles into the empty cache, the second loads it
            output = subprocess.run(
                [sys.executable, "-c", COMPILE_SCRIPT], env=environment, capture_output=True, text=True, check=True
            ).stdout.split()
            results.append((float(output[0]), float(output[1])))
    return results[0], results[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lanes", type=int, nargs="+", default=[1, 10, 100, 1000], help="lane counts B")
    parser.add_argument("--compile", action="store_true", help="also time numba's compilation (fresh processes)")
    args = parser.parse_args(argv)
    backends = ["numpy"] + (["numba"] if lanes_module.lanes_numba.COMPILED else [])
    floor = floor_s()
    print(f"floor: one pin.constraintDynamics call = {floor * 1e6:.2f} µs (a plant's RK4 step: 4 calls)")
    print("per lane: acceleration [µs] (× floor) | one RK4 step, advance(tau, 1e-3) [µs] (× 4 floors)")
    print(f"{'backend':<8}{'B':>6}{'accel µs':>11}{'× floor':>9}{'step µs':>11}{'× 4 floors':>12}")
    for backend in backends:
        for n_lanes in args.lanes:
            acceleration, step = measure(backend, n_lanes)
            print(
                f"{backend:<8}{n_lanes:>6}{acceleration * 1e6:>11.3f}{acceleration / floor:>9.4f}"
                f"{step * 1e6:>11.3f}{step / (4 * floor):>12.4f}"
            )
    if args.compile and "numba" in backends:
        (cold_import, cold_first), (cached_import, cached_first) = compile_times()
        print(f"numba, empty cache: import {cold_import:.2f} s, first acceleration + advance {cold_first:.2f} s")
        print(f"numba, cached:      import {cached_import:.2f} s, first acceleration + advance {cached_first:.2f} s")
    print(f"pin {pin.__version__}, numpy {np.__version__}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
