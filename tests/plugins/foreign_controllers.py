"""Controllers written outside the toolkit, for the plug-in tests (imported by path, never installed).

`TestsPd` follows the contract of `t3kr.control.Controller` with a `GAIN_SPACE`; the
others each break one rule of it.
"""

import numpy as np


class TestsPd:
    """τ = kp e1 + kd ė1 (+ G(q_d) when a model is given), a PD written against the contract only.

    Gains: kp [N·m/rad] in [100, 1e5], kd [N·m·s/rad] in [1, 1000] (critically damped from
    about 7 to 300 rad/s on the T3KR's ~1 kg·m² joints).
    """

    __test__ = False  # not a pytest class
    name = "tests-pd"
    GAIN_SPACE = {"kp": (100.0, 1e5), "kd": (1.0, 1000.0)}

    def __init__(self, model=None, kp=2500.0, kd=100.0):
        if not kp > 0 or not kd > 0:
            raise ValueError(f"kp and kd must be > 0, got {kp!r}, {kd!r}")
        self.model, self.gains = model, {"kp": float(kp), "kd": float(kd)}

    def reset(self, reference):
        self.reference = reference
        self.gravity = (
            np.zeros_like(reference.q) if self.model is None else np.array([self.model.G(q) for q in reference.q])
        )

    def step(self, k, q, qd):
        ref = self.reference
        return self.gravity[k] + self.gains["kp"] * (ref.q[k] - q) + self.gains["kd"] * (ref.qd[k] - qd)


class Untunable(TestsPd):
    """No gain space: runs, cannot be tuned."""

    name = "untunable"
    GAIN_SPACE = None


class NoStep:
    name = "no-step"

    def __init__(self, model=None):
        self.model = model

    def reset(self, reference):
        pass


class NoName:
    def __init__(self, model=None):
        pass

    def reset(self, reference):
        pass

    def step(self, k, q, qd):
        return np.zeros_like(q)


class NumberName(NoName):
    name = 7


class BuiltinName(TestsPd):
    name = "PD"


class NoModelKeyword:
    name = "no-model"

    def __init__(self, kp=1.0):
        self.kp = kp

    def reset(self, reference):
        pass

    def step(self, k, q, qd):
        return np.zeros_like(q)


class InvertedSpace(TestsPd):
    name = "inverted"
    GAIN_SPACE = {"kp": (1e5, 100.0)}


class ZeroLow(TestsPd):
    name = "zero-low"
    GAIN_SPACE = {"kp": (0.0, 100.0)}


class InfiniteHigh(TestsPd):
    name = "infinite-high"
    GAIN_SPACE = {"kp": (1.0, float("inf"))}


class UnknownGain(TestsPd):
    name = "unknown-gain"
    GAIN_SPACE = {"ki": (1.0, 10.0)}


class DefaultOutside(TestsPd):
    """Its default kp = 2500 lies outside its space: the start of a study cannot be."""

    name = "default-outside"
    GAIN_SPACE = {"kp": (1.0, 10.0)}


not_a_class = 3
