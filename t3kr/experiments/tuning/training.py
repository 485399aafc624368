"""Training and held-out conditions: samples drawn from a campaign spec.

The tuner sees conditions only through `draw_samples(spec, seed)`: a list of `Sample`
(scenario, `Conditions`, noise seed). Sample i is drawn from
`numpy.random.default_rng([seed, i])` (DESIGN §6.2), so a sample depends only on the seed
and its index; the held-out set is the same spec drawn with another seed.

A spec (TOML, the format of `t3kr campaign`)::

    scenario = 1
    samples = 4            # training conditions per trial
    seed = 0
    [vary]                 # Conditions fields and their distributions
    inertia_error = {uniform = [0.75, 1.25]}
    noise_std = {loguniform = [1e-7, 1e-5]}
    [fixed]
    control_rate = 1000.0

Distributions: `{uniform = [a, b]}`, `{loguniform = [a, b]}`, `{normal = [mean, std]}`,
`{choice = [...]}`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

from t3kr.errors import ParameterError
from t3kr.experiments.scenarios import Conditions

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")
SPEC_KEYS = ("scenario", "samples", "seed", "vary", "fixed", "controllers", "preset")


@dataclass(frozen=True)
class Sample:
    """One sampled set of conditions.

    Attributes:
        index: the sample's index i (drawn from `default_rng([seed, i])`).
        scenario: scenario number (1: 4.2 G, 2: 9 G).
        conditions: the run conditions.
        noise_seed: seed of the measurement noise of this sample's runs.
        varied: the varied fields and their drawn values.
    """

    index: int
    scenario: int
    conditions: Conditions
    noise_seed: int
    varied: dict


@dataclass(frozen=True)
class Spec:
    """A parsed campaign spec (see the module docstring).

    Attributes:
        scenario: scenario number.
        samples: number of sampled conditions.
        seed: base seed of the draws.
        vary: {Conditions field: {distribution: parameters}}.
        fixed: {Conditions field: value}.
        source: where the spec was read from (for reports).
    """

    scenario: int = 1
    samples: int = 4
    seed: int = 0
    vary: dict = dataclasses.field(default_factory=dict)
    fixed: dict = dataclasses.field(default_factory=dict)
    source: str = "<defaults>"

    def __post_init__(self) -> None:
        fields = {field.name for field in dataclasses.fields(Conditions)}
        if self.scenario not in (1, 2):
            raise ParameterError(f"spec {self.source}: scenario must be 1 or 2, got {self.scenario!r}")
        if not (isinstance(self.samples, int) and self.samples >= 1):
            raise ParameterError(f"spec {self.source}: samples must be an integer >= 1, got {self.samples!r}")
        for key in [*self.vary, *self.fixed]:
            if key not in fields:
                raise ParameterError(
                    f"spec {self.source}: unknown condition {key!r}; valid: {', '.join(sorted(fields))}"
                )
        for key, law in self.vary.items():
            if not (isinstance(law, dict) and len(law) == 1 and next(iter(law)) in DISTRIBUTIONS):
                raise ParameterError(
                    f"spec {self.source}: [vary] {key} must be {{<distribution> = [...]}} with a distribution "
                    f"among {', '.join(DISTRIBUTIONS)}, got {law!r}"
                )
            kind, values = next(iter(law.items()))
            if not isinstance(values, list) or (kind != "choice" and len(values) != 2) or not values:
                raise ParameterError(
                    f"spec {self.source}: [vary] {key} = {{{kind} = ...}} needs a list, got {values!r}"
                )
            if kind == "loguniform" and not 0 < values[0] < values[1]:
                raise ParameterError(f"spec {self.source}: [vary] {key} loguniform needs 0 < a < b, got {values!r}")
        self.draw(1)  # impossible values (e.g. a negative noise) fail here, naming the field

    def draw(self, seed: int | None = None, samples: int | None = None) -> list[Sample]:
        """The samples 0 … n − 1 drawn with `seed` (the spec's if None)."""
        seed = self.seed if seed is None else seed
        return [self._sample(seed, i) for i in range(self.samples if samples is None else samples)]

    def _sample(self, seed: int, index: int) -> Sample:
        rng = np.random.default_rng([seed, index])
        varied = {key: _draw(rng, law) for key, law in sorted(self.vary.items())}
        try:
            conditions = Conditions(**{**self.fixed, **varied})
        except (ParameterError, TypeError) as error:
            raise ParameterError(f"spec {self.source}: sample {index}: {error}") from error
        return Sample(index, self.scenario, conditions, int(rng.integers(2**31)), varied)

    def as_dict(self) -> dict:
        """JSON-ready description."""
        return dataclasses.asdict(self)


def _draw(rng: np.random.Generator, law: dict) -> Any:
    kind, values = next(iter(law.items()))
    if kind == "uniform":
        return float(rng.uniform(*values))
    if kind == "loguniform":
        return float(math.exp(rng.uniform(math.log(values[0]), math.log(values[1]))))
    if kind == "normal":
        return float(rng.normal(*values))
    choice = values[int(rng.integers(len(values)))]
    return choice.item() if isinstance(choice, np.generic) else choice


def load_spec(path: Path) -> Spec:
    """Read a campaign spec from a TOML file.

    Raises:
        ParameterError: unreadable file, unknown key, bad distribution or impossible value.
    """
    path = Path(path)
    try:
        document = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ParameterError(f"cannot read the spec {path}: {error}") from error
    unknown = sorted(set(document) - set(SPEC_KEYS))
    if unknown:
        raise ParameterError(f"spec {path}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(SPEC_KEYS)}")
    if document.get("preset", "paper") != "paper":
        raise ParameterError(f"spec {path}: preset {document['preset']!r} is not available (only 'paper')")
    keys = ("scenario", "samples", "seed", "vary", "fixed")
    return Spec(**{key: document[key] for key in keys if key in document}, source=str(path))
