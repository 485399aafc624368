"""The tuning objective: one gain set run on every training sample, its scores aggregated.

`evaluate(controller, gains, samples)` is a pure function of its arguments (picklable, so
Dask workers run it); the tasks it needs are built once per process and cached (`Sample.task`).
`evaluate_generation(controller, gain_sets, samples)` scores a generation of gain sets at once:
its runs (gain sets × samples) advance together in lockstep lanes, and each gain set's
`Evaluation` is what `evaluate` gives it, to integration round-off.
A run that diverges ends the evaluation: the trial is then told to Optuna as failed
(`TrialState.FAIL`), never scored with a made-up large number.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.lockstep import run_lanes
from t3kr.experiments.run import Run
from t3kr.experiments.tuning.training import Sample


@dataclass(frozen=True)
class Evaluation:
    """The scores of one gain set on the training samples.

    Attributes:
        rmse_x_mm: RMSE_x of each sample's run [mm] (those run before a divergence).
        torque_noise_nm: the torque's high-frequency RMS of each run, over the joints [N·m].
        diverged: None, or the divergence message (with the sample index).
        seconds: wall time of the evaluation [s].
        time_at_limit: each run's share of samples at the torque limit, in [0, 1]
            (`t3kr.experiments.run.Indices.time_at_limit`; NaN where the limit is not known).
    """

    rmse_x_mm: tuple[float, ...]
    torque_noise_nm: tuple[float, ...]
    diverged: str | None
    seconds: float
    time_at_limit: tuple[float, ...] = ()

    def aggregate(self, quantile: float | None = None) -> tuple[float, float]:
        """(RMSE_x, torque noise) over the samples: the mean, or the given quantile in (0, 1]."""
        if self.diverged is not None:
            raise ParameterError("a diverged evaluation has no score")
        reduce = np.mean if quantile is None else (lambda values: np.quantile(values, quantile))
        return float(reduce(self.rmse_x_mm)), float(reduce(self.torque_noise_nm))


def evaluate(controller: str, gains: dict[str, float], samples: Sequence[Sample]) -> Evaluation:
    """Run `controller` with `gains` on every sample.

    Args:
        controller: a label ("IRC", "FF-RISE", ...) or a plug-in's "package.module:Class".
        gains: {gain field: value}, e.g. from `space.suggest`.
        samples: the training samples.

    Returns:
        The per-sample scores; `diverged` set (and the remaining samples skipped) at the
        first divergence.
    """
    started = time.perf_counter()

    def outcomes():  # run lazily: the samples after a divergence are never run
        for sample in samples:
            try:
                yield sample.task().run(controller, seed=sample.noise_seed, **dict(gains))
            except DivergenceError as error:
                yield error

    return _evaluation(_scored(samples, outcomes()), time.perf_counter() - started)


def evaluate_generation(
    controller: str, gain_sets: Sequence[dict[str, float]], samples: Sequence[Sample]
) -> list[Evaluation]:
    """Run `controller` with each of `gain_sets` on every sample, all the runs in lanes together.

    Returns:
        One `Evaluation` per gain set, as `evaluate` gives it: the samples in order up to the
        first divergence (the runs past it are run but not scored); `seconds` is the
        generation's wall time shared equally.
    """
    started = time.perf_counter()
    outcomes = run_lanes([_prepared(controller, gains, sample) for gains in gain_sets for sample in samples])
    share = (time.perf_counter() - started) / max(1, len(gain_sets))
    size = len(samples)
    return [_evaluation(_scored(samples, outcomes[p * size : (p + 1) * size]), share) for p in range(len(gain_sets))]


def evaluate_per_sample(controller: str, gains: dict[str, float], samples: Sequence[Sample]) -> list[Evaluation]:
    """One gain set on every sample, in lanes together: one `Evaluation` per sample (held-out rows)."""
    started = time.perf_counter()
    outcomes = run_lanes([_prepared(controller, gains, sample) for sample in samples])
    share = (time.perf_counter() - started) / max(1, len(samples))
    return [_evaluation(_scored([sample], [outcome]), share) for sample, outcome in zip(samples, outcomes, strict=True)]


def _prepared(controller: str, gains: dict[str, float], sample: Sample):
    return sample.task().prepare(controller, seed=sample.noise_seed, **dict(gains))


def _evaluation(scored: tuple[list[float], list[float], list[float], str | None], seconds: float) -> Evaluation:
    rmse, noise, at_limit, diverged = scored
    return Evaluation(tuple(rmse), tuple(noise), diverged, seconds, time_at_limit=tuple(at_limit))


def _scored(
    samples: Sequence[Sample], outcomes: Iterable[Run | DivergenceError]
) -> tuple[list[float], list[float], list[float], str | None]:
    """(RMSE_x, torque noise, time at limit, divergence) of a gain set's runs on `samples`, to the first divergence."""
    rmse: list[float] = []
    noise: list[float] = []
    at_limit: list[float] = []
    for sample, outcome in zip(samples, outcomes, strict=False):
        if not isinstance(outcome, Run):
            return rmse, noise, at_limit, f"sample {sample.index}: {outcome.headline}"
        indices = outcome.indices()
        rmse.append(indices.rmse_x_mm)
        noise.append(math.sqrt(float(np.mean(np.square(indices.torque_noise_nm)))))
        at_limit.append(indices.time_at_limit)
        if not math.isfinite(rmse[-1]):
            return rmse, noise, at_limit, f"sample {sample.index}: non-finite RMSE"
    return rmse, noise, at_limit, None
