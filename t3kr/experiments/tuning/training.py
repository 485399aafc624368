"""Training and held-out conditions: samples of a campaign spec (`t3kr.experiments.campaign`).

The tuner sees conditions only through `draw_samples(spec, seed)`: a list of `Sample`
(the task's source, `Conditions`, task parameters, noise seed), sample i drawn by the campaign's paired sampling (it
depends only on the seed and i, docs/design.md#paired-design). The spec is a campaign file (`t3kr campaign`'s
TOML): its `samples` are the training conditions every trial runs; the held-out set is the
same spec drawn with another seed (and, optionally, another number of samples). The spec's
task is any a campaign takes (`scenario`, `task = "package.module:callable"`, `[robot]` with
`[task]`). Its `controllers` are the default of `t3kr tune --controllers`; its `gains` are not used.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from t3kr.errors import ParameterError
from t3kr.experiments.scenarios import Conditions


@dataclass(frozen=True)
class Sample:
    """One sampled set of conditions.

    Attributes:
        index: the sample's index i in its campaign.
        scenario: scenario number (1: 4.2 G, 2: 9 G), or None for another task.
        conditions: the run conditions.
        noise_seed: seed of the measurement noise of this sample's runs.
        varied: the varied fields and their drawn values.
        parameters: the task's own parameters (fixed and drawn).
        source: the task's source (`t3kr.experiments.campaign.task_source.TaskSource`);
            None: the scenario `scenario`.
    """

    index: int
    scenario: int | None
    conditions: Conditions
    noise_seed: int
    varied: dict
    parameters: dict = dataclasses.field(default_factory=dict)
    source: Any = None

    def description(self) -> dict:
        """JSON-ready form stored with a study (the task's source and parameters unless the scenario's alone)."""
        values = {
            "index": self.index,
            "scenario": self.scenario,
            "conditions": repr(self.conditions),
            "noise_seed": self.noise_seed,
            "varied": self.varied,
        }
        if self.parameters or (self.source is not None and self.source.kind != "scenario"):
            values.update(parameters=self.parameters, task=self.source.as_dict() if self.source else None)
        return values

    def task(self):
        """The `t3kr.Task` this sample runs (built once per process and key, like a campaign's)."""
        from t3kr.experiments.campaign.task_source import build_task, scenario_source

        source = self.source if self.source is not None else scenario_source(self.scenario)
        return build_task(source, self.conditions, self.parameters)


def load_spec(path: Path):
    """Read a campaign spec (`CampaignSpec`) from a TOML file (needs the `campaign` extra).

    Raises:
        ParameterError: unreadable file, unknown key, bad distribution or impossible value.
    """
    from t3kr.experiments.campaign import require_campaign_extra
    from t3kr.experiments.campaign.spec import load_spec as load

    require_campaign_extra()
    return load(Path(path))


def make_spec(document: dict):
    """A `CampaignSpec` from a mapping (the TOML document's content), e.g. in tests."""
    from t3kr.experiments.campaign.spec import CampaignSpec

    return CampaignSpec.from_dict({"controllers": ["IRC"], "seed": 0, **document})


def draw_samples(spec, seed: int | None = None, samples: int | None = None) -> list[Sample]:
    """Samples 0 … n − 1 of `spec` drawn with `seed` (the spec's own if None).

    Raises:
        ParameterError: a drawn value makes impossible conditions (the message names it).
    """
    from t3kr.experiments.campaign.sampling import sample_conditions

    spec = dataclasses.replace(
        spec, seed=spec.seed if seed is None else seed, samples=spec.samples if samples is None else samples
    )
    drawn = []
    for index in range(spec.samples):
        sample = sample_conditions(spec, index)
        if sample.error:
            raise ParameterError(sample.error)
        drawn.append(
            Sample(
                index, spec.scenario, sample.conditions, sample.noise_seed, dict(sample.values),
                dict(sample.parameters), spec.task,
            )
        )  # fmt: skip
    return drawn
