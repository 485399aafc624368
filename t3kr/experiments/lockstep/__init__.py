"""The lockstep engine: many closed-loop runs advanced together, one lane per run.

`simulate_lanes` is `t3kr.experiments.simulation.simulate` over B lanes (arrays with a
leading lane axis, one call per stage for all lanes); `drive` is the lanes' drive stage.
"""

from t3kr.experiments.lockstep.simulate import Outcome, simulate_lanes

__all__ = ["Outcome", "simulate_lanes"]
