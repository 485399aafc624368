"""The lockstep engine: many closed-loop runs advanced together, one lane per run.

`simulate_lanes` is `t3kr.experiments.simulation.simulate` over B lanes (arrays with a
leading lane axis, one call per stage for all lanes); `run_lanes` takes prepared runs of any
tasks (`Task.prepare`), groups them into the batches that can share lanes, and gives every
run's outcome in order; `drive` is the lanes' drive stage.
"""

from t3kr.experiments.lockstep.batches import MAX_LANES, plant_lanes, run_lanes
from t3kr.experiments.lockstep.simulate import Outcome, simulate_lanes

__all__ = ["MAX_LANES", "Outcome", "plant_lanes", "run_lanes", "simulate_lanes"]
