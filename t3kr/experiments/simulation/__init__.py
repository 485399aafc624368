"""Closed-loop simulation: a controller, a sensor and the ground-truth plant.

Per control period k (period dt): the sensor reads the plant's joint angles with white
noise (and quantises them if it has a resolution), the measured velocity is the backward
difference of the measured angles (the same for every controller), the controller computes
a torque, optional saturation clips it, the drive (`Actuator`: delay, current-loop lag)
turns it into the torque the plant receives, and the plant integrates. The controller is
told the torque the plant received over the period (its mean), if it asks for it
(`observe_applied`): the ultra-local estimator then subtracts the input actually applied,
after saturation, delay and lag. External disturbances set a wrench on the plate over
their windows. Payload changes (grasp, release) happen at their exact times inside a
period: the plant's integration is split there. A run that leaves the valid state stops
with a `DivergenceError` carrying the time, the state and the run up to then.

One stage per module, each run by `simulate` (`loop`) once per period: `schedule` (the
event schedule: payload changes, releases, disturbance edges and the split points they
make), `sensor` (noise, quantisation, backward-difference rate), `control_stage` (the
command, its checks, saturation, the divergence check), `drive` (delay, lag, sub-steps),
`plant_stage` (the plant advanced between split instants) and `recorder` (the arrays and
the `Run`).
"""

from t3kr.experiments.simulation.control_stage import MAX_TRACKING_ERROR, Saturation
from t3kr.experiments.simulation.loop import simulate
from t3kr.experiments.simulation.sensor import DEFAULT_NOISE_STD, Sensor

__all__ = ["DEFAULT_NOISE_STD", "MAX_TRACKING_ERROR", "Saturation", "Sensor", "simulate"]
