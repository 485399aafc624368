"""Fair tuning with Optuna: the same sampler and the same budget for every controller.

One concept per module: `space` (each gain's log-scale bounds, from its controller class's
`GAIN_SPACE`; the defaults as the start),
`training` (training and held-out conditions: samples of a campaign spec), `objective`
(a gain set run on the training samples), `study` (storage, sampler, the exact budget),
`parallel` (trials in this process or on Dask), `runner` (`tune`, ask-and-tell),
`heldout` (the tuned gains against Table 2's on conditions drawn with another seed) and
`figures` (the Pareto fronts).

Optuna is the optional extra `tune` (`pip install 't3kr[tune]'`); nothing here imports it
at import time.
"""

from t3kr.experiments.tuning.objective import Evaluation, evaluate
from t3kr.experiments.tuning.runner import TuneSettings, tune
from t3kr.experiments.tuning.space import Bounds, check_within, search_space, start_gains
from t3kr.experiments.tuning.training import Sample, draw_samples, load_spec, make_spec

__all__ = [
    "Bounds",
    "Evaluation",
    "Sample",
    "TuneSettings",
    "check_within",
    "draw_samples",
    "evaluate",
    "load_spec",
    "make_spec",
    "search_space",
    "start_gains",
    "tune",
]
