"""Every controller on a short closed loop with a simple linear-mass plant (n = 3)."""

import numpy as np
import pytest
from t3kr.control import CONTROLLER_NAMES, Algebraic, Controller, IrcGains, make_controller

from t3kr.errors import ParameterError, T3KRError

INERTIA = np.array([0.8, 1.5, 2.5])  # kg·m²
GRAVITY = np.array([4.0, -3.0, 6.0])  # N·m
MODEL_INERTIA = 1.25 * INERTIA  # the controllers' model: 25 % inertia error
DT = 1e-3
CASES = [(name, {}) for name in CONTROLLER_NAMES] + [
    # per-joint α = 1/M_model keeps 1/(αM) = 0.8 inside the algebraic estimator's band
    ("irc", {"estimator": Algebraic(window=11), "gains": IrcGains(alpha=1.0 / MODEL_INERTIA)}),
    ("ipid", {"estimator": "algebraic", "alpha": 1.0 / MODEL_INERTIA}),
]
IDS = [name + ("-" + "-".join(options) if options else "") for name, options in CASES]


def _build(kit, name, options):
    return make_controller(name, model=kit.DiagonalModel(MODEL_INERTIA, GRAVITY), **options)


def _run(kit, controller, steps=600, offset=(0.01, -0.02, 0.015)):
    ref = kit.sine_reference(steps, 3, DT, amplitude=0.2, base_hz=1.0, offset=0.1)
    plant = kit.LinearMassPlant(INERTIA, GRAVITY)
    q, tau = kit.closed_loop(controller, plant, ref, ref.q[0] + np.array(offset), ref.qd[0])
    return ref, q, tau


@pytest.mark.parametrize(("name", "options"), CASES, ids=IDS)
def test_torques_are_finite_and_bounded_and_the_error_stays_small(kit, name, options):
    controller = _build(kit, name, options)
    assert isinstance(controller, Controller)
    ref, q, tau = _run(kit, controller)
    assert np.all(np.isfinite(tau))
    # the reference needs |M q̈_d + g| <~ 2.5·0.2·(2π·1.6)² + 6 ≈ 56 N·m
    assert np.abs(tau).max() < 300.0
    err = np.abs(ref.q - q)
    assert err.max() < 0.05
    assert err[-100:].max() < 0.03  # no drift away (RISE removes an initial error slowly)


@pytest.mark.parametrize(("name", "options"), CASES, ids=IDS)
def test_same_inputs_give_identical_outputs_after_reset(kit, name, options):
    controller = _build(kit, name, options)
    _, q1, tau1 = _run(kit, controller, steps=200)
    _, q2, tau2 = _run(kit, controller, steps=200)  # closed_loop calls reset()
    _, q3, tau3 = _run(kit, _build(kit, name, options), steps=200)
    assert np.array_equal(tau1, tau2) and np.array_equal(q1, q2)
    assert np.array_equal(tau1, tau3)


@pytest.mark.parametrize(("name", "options"), CASES, ids=IDS)
def test_returned_torque_belongs_to_the_caller(kit, name, options):
    ref = kit.sine_reference(50, 3, DT)
    controller = _build(kit, name, options)
    outputs = []
    for spoil in (False, True):
        controller.reset(ref)
        taus = []
        for k in range(50):
            tau = controller.step(k, ref.q[k] + 1e-3, ref.qd[k])
            taus.append(tau.copy())
            if spoil:
                tau[:] = 1e9  # must not leak into the controller's state
        outputs.append(np.array(taus))
    assert np.array_equal(outputs[0], outputs[1])


def test_computed_torque_with_an_exact_model_tracks_to_the_sampling_floor(kit):
    ref = kit.sine_reference(500, 3, DT, amplitude=0.2, base_hz=1.0)
    controller = make_controller("computed-torque", model=kit.DiagonalModel(INERTIA, GRAVITY))
    q, _ = kit.closed_loop(controller, kit.LinearMassPlant(INERTIA, GRAVITY), ref, ref.q[0], ref.qd[0])
    # Holding the torque over a period lags q̈_d by ~dt/2: a disturbance of ~jerk·dt/2,
    # which the outer loop turns into |e1| ≈ jerk·dt/(2 Kp).
    jerk = 0.2 * (2 * np.pi * 1.0 * (1 + 0.3 * 2)) ** 3  # fastest joint [rad/s³]
    floor = jerk * DT / (2 * controller.gains.Kp)
    assert np.abs(ref.q - q).max() < 1.5 * floor


def test_step_contract_is_enforced(kit):
    ref = kit.sine_reference(5, 3, DT)
    controller = make_controller("irc")
    with pytest.raises(T3KRError, match=r"call reset\(reference\) before step"):
        controller.step(0, ref.q[0], ref.qd[0])
    controller.reset(ref)
    with pytest.raises(ParameterError, match=r"k = 5 is outside the reference \(0 <= k < 5\)"):
        controller.step(5, ref.q[0], ref.qd[0])
    with pytest.raises(ParameterError, match=r"q and qd must have shape \(3,\)"):
        controller.step(0, ref.q[0][:2], ref.qd[0])
    controller.step(0, ref.q[0], ref.qd[0])
    with pytest.raises(ParameterError, match=r"step\(k=2\) after step\(k=0\)"):
        controller.step(2, ref.q[0], ref.qd[0])
    for k in range(1, 5):
        controller.step(k, ref.q[k], ref.qd[k])
    with pytest.raises(ParameterError, match="outside the reference"):
        controller.step(5, ref.q[0], ref.qd[0])
    with pytest.raises(ParameterError, match="needs a JointReference"):
        controller.reset(ref.q)  # type: ignore[arg-type]
