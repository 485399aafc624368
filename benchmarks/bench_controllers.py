"""Time one controller step (µs) for every controller, n = 4, at a 1 kHz control period.

Usage: python benchmarks/bench_controllers.py [--steps N] [--repeats R]

The torque is computed on a fixed measured state (no plant in the loop), so only
the controller's own cost is timed. The model-based controllers use a cheap
constant-inertia toy model; for computed torque, most of the cost is the three
model calls, so its figure depends on the model.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from t3kr.control import Algebraic, IrcGains, JointReference, make_controller

N_JOINTS = 4
DT = 1e-3


class ToyModel:
    """M constant diagonal, C = 0, G constant, with the vectorised inverse dynamics along a reference."""

    def __init__(self, n: int, scale: float = 1.0) -> None:
        self._inertia = scale * np.linspace(0.6, 2.7, n)
        self._M = np.diag(self._inertia)
        self._C = np.zeros((n, n))
        self._G = np.full(n, 5.0 * scale)

    def M(self, q: np.ndarray) -> np.ndarray:
        return self._M

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return self._C

    def G(self, q: np.ndarray) -> np.ndarray:
        return self._G

    def inverse_dynamics_along(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return qdd * self._inertia + self._G


def sine_reference(steps: int, n: int, dt: float) -> JointReference:
    t = np.arange(steps) * dt
    w = 2.0 * np.pi * np.linspace(0.5, 1.5, n)
    q = 0.1 * np.sin(np.outer(t, w))
    qd = 0.1 * w * np.cos(np.outer(t, w))
    qdd = -0.1 * w**2 * np.sin(np.outer(t, w))
    return JointReference(t, q, qd, qdd)


def time_controller(name: str, reference: JointReference, repeats: int, **options: object) -> float:
    """Best over repeats of the mean µs per step over the whole reference."""
    controller = make_controller(name, model=ToyModel(reference.n), **options)
    rng = np.random.default_rng(0)
    q = reference.q + 1e-3 * rng.standard_normal(reference.q.shape)
    qd = reference.qd + 1e-2 * rng.standard_normal(reference.qd.shape)
    steps = reference.t.shape[0]
    best = np.inf
    for _ in range(repeats):
        controller.reset(reference)
        step = controller.step
        start = time.perf_counter()
        for k in range(steps):
            step(k, q[k], qd[k])
        best = min(best, (time.perf_counter() - start) / steps * 1e6)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="steps per timed run")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs (best is kept)")
    args = parser.parse_args(argv)
    reference = sine_reference(args.steps, N_JOINTS, DT)
    cases: list[tuple[str, str, dict[str, object]]] = [
        ("irc", "irc (finite differences)", {}),
        ("irc", "irc (algebraic, window 11)", {"estimator": Algebraic(window=11)}),
        ("irc", "irc (algebraic, window 41)", {"estimator": Algebraic(window=41)}),
        (
            "irc",
            "irc (per-joint gains)",
            {"gains": IrcGains(lam=[150.0] * 4, Lambda=[0.3] * 4, Ks=[22.0] * 4, beta=[2.5] * 4, alpha=[1.6] * 4)},
        ),
        ("ipid", "ipid (finite differences)", {}),
        ("ff-rise", "ff-rise", {}),
        ("ff-st-smc", "ff-st-smc", {}),
        ("pd", "pd + gravity", {}),
        ("computed-torque", "computed-torque (toy model)", {}),
    ]
    print(f"n = {N_JOINTS}, dt = {DT} s, {args.steps} steps, best of {args.repeats}")
    for name, label, options in cases:
        us = time_controller(name, reference, args.repeats, **options)
        print(f"{label:32s} {us:6.2f} µs/step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
