"""What makes a tuning comparison (`TuneSettings`), and its torque budget.

The torque budget is one number for every controller of a comparison: `TuneSettings.torque_budget`
(default `TORQUE_BUDGET` = 3) times the torque noise of `BUDGET_REFERENCE` (FF-RISE) at its
Table 2 gains on the training samples, aggregated as the objective is (mean or quantile). The
reference is fixed, so the budget does not depend on which controllers are compared, and the
factor leaves every Table 2 start of the paper's controllers feasible (the noisiest, IRC-alg's,
is about 2.1 × FF-RISE's on both presets). `max_torque_noise` gives it in N·m instead.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.tuning.objective import Evaluation, evaluate
from t3kr.experiments.tuning.space import check_within, start_gains
from t3kr.experiments.tuning.study import OBJECTIVES, SAMPLERS
from t3kr.experiments.tuning.training import Sample

ENGINES = ("lockstep", "single")
"""How trials are run: a generation's runs in lockstep lanes, or one run at a time."""

TORQUE_BUDGET = 3.0
"""Default torque budget: this factor × the reference's Table 2 torque noise on the training samples."""

BUDGET_REFERENCE = "FF-RISE"
"""The controller whose Table 2 torque noise, times `TuneSettings.torque_budget`, is the budget."""

GENERATION = 8
"""Trials a study evaluates at once with the lockstep engine by default: CMA-ES's own population
for 4–5 gains (4 + ⌊3 ln d⌋), and 8 × the training samples lanes per generation."""


@dataclass(frozen=True)
class TuneSettings:
    """What makes a tuning comparison: the same for every controller.

    Attributes:
        controllers: labels, one study each (given as labels, short names or
            "package.module:Class"; each must declare a ``GAIN_SPACE`` that holds its defaults).
        trials: completed (scored, finite) trials per controller, Table 2's start included, >= 1;
            diverged trials are recorded but do not count.
        max_failed: a study stops after this many diverged trials, short of `trials` completed
            ones (the results say so); None: `trials`.
        sampler: "tpe", "cmaes", "random" or "nsga2".
        objective: "rmse" (RMSE_x) or "pareto" (RMSE_x and the torque's high-frequency RMS).
        quantile: aggregate the training samples by this quantile in (0, 1]; None: the mean.
        torque_budget: the torque budget as a factor of the reference's (FF-RISE's) Table 2 torque
            noise on the training samples (`TORQUE_BUDGET` by default; see the module docstring);
            None (with `max_torque_noise` None): no budget.
        max_torque_noise: the torque budget in N·m, for every controller (then `torque_budget` is
            set to None); a trial whose torque noise exceeds it is infeasible.
        seed: the samplers' seed.
        plugins: {label: "package.module:Class"} of the controllers named by import path.
        engine: "lockstep" (a study's generation of trials × the training samples run as
            lanes together) or "single" (one run at a time); the scores agree to round-off.
        generation: trials a study asks and evaluates at once (its sampler sees the results
            generation by generation); None: `GENERATION` with the lockstep engine, else
            enough to keep the workers busy (`batch_size`). Stored with a study: a resumed
            study keeps its own.
    """

    controllers: tuple[str, ...]
    trials: int
    sampler: str = "tpe"
    objective: str = "rmse"
    quantile: float | None = None
    max_torque_noise: float | None = None
    torque_budget: float | None = TORQUE_BUDGET
    max_failed: int | None = None
    seed: int = 0
    plugins: dict[str, str] = field(default_factory=dict)
    engine: str = "lockstep"
    generation: int | None = None

    def __post_init__(self) -> None:
        choices = [resolve_controller(name, self.plugins) for name in self.controllers]
        object.__setattr__(self, "controllers", tuple(choice.label for choice in choices))
        object.__setattr__(self, "plugins", {c.label: c.source for c in choices if c.is_plugin})
        for choice in choices:  # tunable, and its start inside its space: before any trial
            check_within(choice.source, start_gains(choice.source))
        if not self.controllers or len(set(self.controllers)) != len(self.controllers):
            raise ParameterError(f"--controllers must name distinct controllers, got {list(self.controllers)}")
        checks.integer("--trials", self.trials, low=1)
        if self.sampler not in SAMPLERS:
            raise ParameterError(f"unknown sampler {self.sampler!r}; valid: {', '.join(SAMPLERS)}")
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"unknown objective {self.objective!r}; valid: {', '.join(OBJECTIVES)}")
        if self.quantile is not None:
            checks.real("--quantile", self.quantile, low=0.0, high=1.0, low_open=True)
        if self.max_torque_noise is not None:
            checks.positive("--max-torque-noise", self.max_torque_noise, "N·m")
            object.__setattr__(self, "torque_budget", None)  # the absolute budget replaces the relative one
        if self.torque_budget is not None:
            checks.positive("--torque-budget", self.torque_budget)
        if self.max_failed is not None:
            checks.integer("--max-failed", self.max_failed, low=1)
        if self.engine not in ENGINES:
            raise ParameterError(name="--engine", value=self.engine, expected=" or ".join(ENGINES))
        if self.generation is not None:
            checks.integer("--generation", self.generation, low=1)

    def source(self, label: str) -> str:
        """What builds the controller of `label`: the label itself, or a plug-in's path."""
        return self.plugins.get(label, label)

    @property
    def constrained(self) -> bool:
        """Whether the trials have a torque budget (absolute or relative)."""
        return self.max_torque_noise is not None or self.torque_budget is not None

    @property
    def failures_allowed(self) -> int:
        """`max_failed`, or `trials` if None."""
        return self.trials if self.max_failed is None else self.max_failed


def torque_budget(
    settings: TuneSettings, samples: Sequence[Sample], evaluate_fn: Callable[..., Evaluation] = evaluate
) -> dict:
    """The torque budget of a comparison, from the training samples (see the module docstring).

    Returns:
        {"max_torque_noise_nm": the budget [N·m] or None, "definition": how it was set,
        "factor", "reference", "reference_torque_noise_nm" (None for an absolute budget)}.

    Raises:
        ParameterError: the reference diverges at its Table 2 gains on the training samples.
    """
    if settings.max_torque_noise is not None or settings.torque_budget is None:
        definition = "none" if settings.max_torque_noise is None else "absolute (--max-torque-noise)"
        return {"max_torque_noise_nm": settings.max_torque_noise, "definition": definition, "factor": None,
                "reference": None, "reference_torque_noise_nm": None}  # fmt: skip
    evaluation = evaluate_fn(BUDGET_REFERENCE, start_gains(BUDGET_REFERENCE), list(samples))
    if evaluation.diverged is not None:
        raise ParameterError(
            f"the torque budget's reference {BUDGET_REFERENCE} (Table 2) diverged on the training samples "
            f"({evaluation.diverged}): give --max-torque-noise N·m or --no-torque-budget"
        )
    _, noise = evaluation.aggregate(settings.quantile)
    return {
        "max_torque_noise_nm": settings.torque_budget * noise,
        "definition": f"{settings.torque_budget:g} × {BUDGET_REFERENCE}'s Table 2 torque noise on the training samples",
        "factor": settings.torque_budget,
        "reference": BUDGET_REFERENCE,
        "reference_torque_noise_nm": noise,
    }
