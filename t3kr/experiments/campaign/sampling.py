"""Distributions of condition values and the paired draw of a campaign's samples.

A sample's draw depends only on (seed, sample index, field name): each varied field has its
own `numpy.random.SeedSequence([seed, index, crc32(name)])`, and the noise seed of its runs
comes from `SeedSequence([seed, index])`. So a campaign's table does not depend on the number
of workers, the order of completion, or which other fields vary (docs/design.md#paired-design), and every
controller of a sample runs on the same conditions and the same noise sequence.
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")
"""Names of the distributions a `[vary]` entry may use: {uniform = [a, b]}, …"""


@dataclass(frozen=True)
class Distribution:
    """One varied field's distribution.

    Attributes:
        kind: "uniform" (a ≤ x < b), "loguniform" (log x uniform, 0 < a < b), "normal"
            (mean, std > 0) or "choice" (each value equally likely).
        parameters: (a, b), (a, b), (mean, std), or the values to choose from.
    """

    kind: str
    parameters: tuple

    def draw(self, rng: np.random.Generator) -> Any:
        """One value drawn with `rng` (a Python float, or one of the choices)."""
        if self.kind == "uniform":
            return float(rng.uniform(*self.parameters))
        if self.kind == "loguniform":
            low, high = self.parameters
            return float(math.exp(rng.uniform(math.log(low), math.log(high))))
        if self.kind == "normal":
            return float(rng.normal(*self.parameters))
        return self.parameters[int(rng.integers(len(self.parameters)))]

    def extremes(self) -> tuple:
        """Values that must all be valid for the distribution to be: bounds, mean or choices."""
        if self.kind == "normal":
            return (self.parameters[0],)
        return tuple(self.parameters)

    def as_dict(self) -> dict:
        """The TOML/JSON form, {kind: [parameters]}."""
        return {self.kind: list(self.parameters)}


def _numbers(key: str, kind: str, value: Any) -> tuple[float, float]:
    if not (isinstance(value, (list, tuple)) and len(value) == 2):
        raise ParameterError(f"vary.{key}: {kind} expects a list of two numbers [a, b], got {value!r}")
    low, high = (checks.real(f"vary.{key}: {kind} bound", item) for item in value)
    return low, high


def parse_distribution(key: str, value: Any, numeric: bool) -> Distribution:
    """The distribution of `[vary]` entry `key` from its TOML value.

    Args:
        key: the condition field it varies (named in every error).
        value: a one-key table: {uniform = [a, b]}, {loguniform = [a, b]}, {normal = [mean, std]}
            or {choice = [v1, v2, ...]}.
        numeric: whether the field takes a number (only "choice" fits other fields).

    Raises:
        ParameterError: not a one-key table of a known distribution, or bad parameters
            (a ≥ b, a ≤ 0 for loguniform, std ≤ 0, an empty choice); the message names `key`.
    """
    if not (isinstance(value, Mapping) and len(value) == 1):
        raise ParameterError(
            f"vary.{key}: expected one of {{uniform = [a, b]}}, {{loguniform = [a, b]}}, {{normal = [mean, std]}}, "
            f"{{choice = [...]}}, got {value!r}"
        )
    ((kind, parameters),) = value.items()
    if kind not in DISTRIBUTIONS:
        raise ParameterError(f"vary.{key}: unknown distribution {kind!r}; valid: {', '.join(DISTRIBUTIONS)}")
    if kind == "choice":
        if not (isinstance(parameters, (list, tuple)) and len(parameters) > 0):
            raise ParameterError(f"vary.{key}: choice expects a non-empty list of values, got {parameters!r}")
        return Distribution(kind, tuple(parameters))
    if not numeric:
        raise ParameterError(f"vary.{key}: {kind} needs a real-valued (float) field; use {{choice = [...]}} for it")
    first, second = _numbers(key, kind, parameters)
    if kind == "normal" and not second > 0:
        raise ParameterError(f"vary.{key}: normal expects [mean, std] with std > 0, got {list(parameters)!r}")
    if kind in ("uniform", "loguniform") and not first < second:
        raise ParameterError(f"vary.{key}: {kind} expects [a, b] with a < b, got {list(parameters)!r}")
    if kind == "loguniform" and not first > 0:
        raise ParameterError(f"vary.{key}: loguniform expects [a, b] with 0 < a, got {list(parameters)!r}")
    return Distribution(kind, (first, second))


def field_rng(seed: int, index: int, key: str) -> np.random.Generator:
    """The generator of field `key` in sample `index` of a campaign seeded `seed`."""
    return np.random.default_rng(np.random.SeedSequence([seed, index, zlib.crc32(key.encode())]))


def noise_seed(seed: int, index: int) -> int:
    """The measurement-noise seed of every run of sample `index` (same for all controllers)."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def draw_values(seed: int, index: int, vary: Mapping[str, Distribution]) -> dict[str, Any]:
    """The varied fields' values of sample `index`: {field: value}, in the order of `vary`."""
    return {key: distribution.draw(field_rng(seed, index, key)) for key, distribution in vary.items()}


@dataclass(frozen=True)
class Sample:
    """One sampled point of a campaign: what every controller of the sample runs on.

    Attributes:
        index: sample index, 0 ≤ index < spec.samples.
        conditions: the run conditions (fixed values, preset, and this sample's draws);
            None when the draw is impossible (then `error` says why).
        values: the varied fields' drawn values, {field: value}.
        noise_seed: seed of the measurement noise, the same for every controller.
        error: why the drawn values make no valid `Conditions` or task (e.g. a normal draw
            past a bound), or "" when they do.
        parameters: the task's own parameters (fixed and drawn), {name: value}: what the
            task is built with beside the conditions.
    """

    index: int
    conditions: Any
    values: dict
    noise_seed: int
    error: str = ""
    parameters: dict = dataclasses.field(default_factory=dict)


def sample_conditions(spec, index: int) -> Sample:
    """Sample `index` of a campaign: its conditions, task parameters, drawn values and noise seed.

    Depends only on (spec.seed, index) and the spec's distributions, never on a shared stream.

    Args:
        spec: a `CampaignSpec`.
        index: 0 ≤ index < spec.samples.

    Raises:
        ParameterError: `index` is out of range.
    """
    if not (isinstance(index, int) and 0 <= index < spec.samples):
        raise ParameterError(f"sample index must be in [0, {spec.samples}), got {index!r}")
    values = draw_values(spec.seed, index, spec.vary)
    source = spec.task
    parameters = spec.fixed_parameters()
    drawn = {key: value for key, value in values.items() if source.parameter(key) is None}
    try:
        for key, value in values.items():
            parameter = source.parameter(key)
            if parameter is not None:
                parameters[key] = parameter.check(key, value)
        conditions = dataclasses.replace(spec.base_conditions(), **drawn)
        error = ""
    except ParameterError as failure:
        conditions, error = None, f"sample {index} draws {values}: {failure}"
    return Sample(index, conditions, values, noise_seed(spec.seed, index), error, parameters)
