"""Lane controllers: a batch steps lane j exactly as lane j's own controller would, alone.

The measurements are a real run's (Scenario 1, IRC, paper preset), offset and perturbed
lane by lane; the controllers run open loop on them, so every lane sees its own sequence.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from t3kr.control import (
    Algebraic,
    ComputedTorqueController,
    FfRiseController,
    FfStSmcController,
    FiniteDifference,
    IpidController,
    IpidGains,
    IrcController,
    IrcGains,
    JointReference,
    LaneBatch,
    LaneController,
    PdController,
    PdGains,
    PerLane,
    RiseGains,
    StSmcGains,
    make_controller,
    stack_controllers,
)

from t3kr.errors import ParameterError, T3KRError
from t3kr.experiments.scenarios import Scenario

FIR_RTOL = 1e-12
"""Lanes of the model-free controllers against lone ones: the F estimator's FIR product is one
matrix product for all lanes, whose summation order BLAS may choose otherwise."""

APPLIED_LIMIT = 60.0
"""|τ| the "plant" receives [N·m] in the observe_applied tests: below the run's peaks, so the
applied torque differs from the computed one where it matters."""

B = 4


@pytest.fixture(scope="module")
def recorded(kit):
    """A real run's measured q [rad] and true q̇ [rad/s], (N, n), its reference and the task's model."""
    scenario = Scenario(1)
    run = scenario.run("IRC")
    rng = np.random.default_rng(3)
    shape = (run.q.shape[0], B, run.q.shape[1])
    offsets = 1e-4 * np.arange(B)[None, :, None]
    return SimpleNamespace(
        reference=scenario.reference.joints,
        model=scenario.model,
        q=run.q_meas[:, None, :] + offsets + 1e-6 * rng.standard_normal(shape),
        qd=run.qd[:, None, :] + 10 * offsets + 1e-3 * rng.standard_normal(shape),
        kit=kit,
    )


def toy_model(kit, j):
    return kit.DiagonalModel(np.linspace(0.6, 2.7, 4) * (1.0 + 0.1 * j), np.full(4, 20.0 + j))


class SubclassedIrc(IrcController):
    """A user's subclass: not a built-in class, so it runs per lane."""

    name = "irc-subclass"


# Lane j's controller, built twice (once for the batch, once to run alone); gains differ by lane,
# some lanes per-joint and some scalar, models differ by lane.
CASES = {
    "irc": (
        LaneBatch,
        lambda r, j: IrcController(IrcGains(Ks=22.0 + 5 * j, alpha=1.6 if j % 2 else [1.5, 1.6, 1.7, 1.8])),
    ),
    "irc-held": (LaneBatch, lambda r, j: IrcController(IrcGains(lam=150.0 + 10 * j), FiniteDifference("held"))),
    "irc-algebraic": (LaneBatch, lambda r, j: IrcController(IrcGains(alpha=0.8 + 0.1 * j), Algebraic(window=11))),
    "ipid": (LaneBatch, lambda r, j: IpidController(IpidGains(Kp=2700.0 * (1 + j), Kd=[90.0, 80.0, 70.0, 60.0 + j]))),
    "ff-rise": (
        LaneBatch,
        lambda r, j: FfRiseController(
            r.model if j == 0 else toy_model(r.kit, j), RiseGains(Ks=22.0 + j), feedforward_offset=0.5 * (j % 2)
        ),
    ),
    "ff-st-smc": (LaneBatch, lambda r, j: FfStSmcController(toy_model(r.kit, j), StSmcGains(K1=18.2 + j, K2=0.1 * j))),
    "pd": (LaneBatch, lambda r, j: PdController(PdGains(Kp=2500.0 + j), model=toy_model(r.kit, j) if j % 2 else None)),
    "computed-torque": (LaneBatch, lambda r, j: ComputedTorqueController(toy_model(r.kit, j))),
    "estimators-differ": (
        PerLane,
        lambda r, j: IrcController(IrcGains(alpha=1.0), Algebraic(window=5) if j % 2 else FiniteDifference()),
    ),
    "mixed": (
        PerLane,
        lambda r, j: [
            IrcController(),
            FfRiseController(toy_model(r.kit, j)),
            SubclassedIrc(IrcGains(Ks=30.0)),
            PdController(),
        ][j],
    ),
}
VECTORISED_EXACT = {"ff-rise", "ff-st-smc", "pd", "computed-torque"}
"""Cases with no matrix product over lanes: bit for bit."""


def drive(batch, alone, recorded, observe, keep_at=None, keep=()):
    """Step `batch` and the lone `alone` controllers along the recording; return both torques.

    `keep` (lane numbers of the batch) is applied at step `keep_at`; the lone controllers of
    the dropped lanes stop there. Returns the (batch, lone) torques, each (N, B', n) with B'
    the lanes kept (rows of the first ones only, before `keep_at`).
    """
    reference = recorded.reference
    batch.reset(reference)
    for controller in alone:
        controller.reset(reference)
    steps = reference.t.shape[0]
    lanes = np.arange(len(alone))
    batch_tau, alone_tau = np.empty((steps, B, 4)), np.empty((steps, B, 4))
    for k in range(steps):
        if k == keep_at:
            lanes = np.asarray(keep)
            batch.keep(lanes)
        tau = batch.step(k, recorded.q[k, lanes], recorded.qd[k, lanes])
        mine = np.array([alone[j].step(k, recorded.q[k, j], recorded.qd[k, j]) for j in lanes])
        batch_tau[k, : len(lanes)], alone_tau[k, : len(lanes)] = tau, mine
        if observe:
            batch.observe_applied(np.clip(tau, -APPLIED_LIMIT, APPLIED_LIMIT))
            for row, j in enumerate(lanes):
                if hasattr(alone[j], "observe_applied"):
                    alone[j].observe_applied(np.clip(mine[row], -APPLIED_LIMIT, APPLIED_LIMIT))
    width = len(lanes)
    return batch_tau[:, :width], alone_tau[:, :width]


def assert_same_torques(case, batch_tau, alone_tau):
    assert np.all(np.isfinite(alone_tau)) and np.abs(alone_tau).max() > 1.0  # a sequence worth comparing
    if case in VECTORISED_EXACT or CASES[case][0] is PerLane:
        np.testing.assert_array_equal(batch_tau, alone_tau)
    else:
        scale = np.abs(alone_tau).max()
        np.testing.assert_allclose(batch_tau, alone_tau, rtol=FIR_RTOL, atol=FIR_RTOL * scale)


def build(case, recorded):
    make = CASES[case][1]
    return [make(recorded, j) for j in range(B)], [make(recorded, j) for j in range(B)]


@pytest.mark.parametrize("case", CASES)
def test_each_lane_of_a_batch_is_its_own_controller_through_observe_and_keep(recorded, case):
    lanes, alone = build(case, recorded)
    batch = stack_controllers(lanes)
    assert type(batch) is CASES[case][0]
    assert isinstance(batch, LaneController) and batch.n_lanes == B
    assert batch.observes_applied == any(hasattr(c, "observe_applied") for c in alone)
    steps = recorded.reference.t.shape[0]
    batch_tau, alone_tau = drive(batch, alone, recorded, batch.observes_applied, keep_at=steps // 2, keep=[3, 0, 2])
    assert batch.n_lanes == 3 and batch.controllers == (lanes[3], lanes[0], lanes[2])
    assert_same_torques(case, batch_tau, alone_tau)


@pytest.mark.parametrize("case", ["irc", "irc-algebraic", "ipid", "estimators-differ"])
def test_model_free_lanes_without_observe_applied_use_their_computed_inputs(recorded, case):
    lanes, alone = build(case, recorded)
    batch_tau, alone_tau = drive(stack_controllers(lanes), alone, recorded, observe=False)
    assert_same_torques(case, batch_tau, alone_tau)


def test_observing_changes_the_model_free_torques(recorded):
    """The observe test above is not vacuous: the clipped torque changes what the lanes compute."""
    torques = []
    for observe in (True, False):
        lanes, alone = build("irc", recorded)
        torques.append(drive(stack_controllers(lanes), alone, recorded, observe)[0])
    assert np.abs(torques[0] - torques[1]).max() > 1.0


def test_a_reset_after_keep_starts_the_kept_lanes_again(recorded):
    lanes, alone = build("irc", recorded)
    batch = stack_controllers(lanes)
    drive(batch, [IrcController() for _ in range(B)], recorded, observe=False, keep_at=10, keep=[1, 3])
    assert batch.n_lanes == 2
    batch.reset(recorded.reference)
    for controller in alone:
        controller.reset(recorded.reference)
    for k in range(50):
        tau = batch.step(k, recorded.q[k, [1, 3]], recorded.qd[k, [1, 3]])
        mine = [alone[j].step(k, recorded.q[k, j], recorded.qd[k, j]) for j in (1, 3)]
        np.testing.assert_allclose(tau, mine, rtol=FIR_RTOL, atol=FIR_RTOL * np.abs(mine).max())


@pytest.mark.parametrize("case", ["irc", "ff-st-smc", "mixed"])
def test_a_batch_kept_down_to_no_lane_steps_to_no_torque(recorded, case):
    batch = stack_controllers(build(case, recorded)[0])
    batch.reset(recorded.reference)
    batch.step(0, recorded.q[0], recorded.qd[0])
    batch.keep(np.array([], dtype=int))
    assert batch.n_lanes == 0
    assert batch.step(1, np.empty((0, 4)), np.empty((0, 4))).shape == (0, 4)


def test_one_lane_is_a_batch_too(recorded):
    lone, batch = (
        make_controller("ff-rise", model=recorded.model),
        stack_controllers([FfRiseController(recorded.model)]),
    )
    lone.reset(recorded.reference)
    batch.reset(recorded.reference)
    for k in range(20):
        np.testing.assert_array_equal(
            batch.step(k, recorded.q[k, :1], recorded.qd[k, :1])[0], lone.step(k, recorded.q[k, 0], recorded.qd[k, 0])
        )


def test_a_plugin_runs_per_lane_bit_for_bit(recorded, foreign_controllers):
    def make(j):
        return make_controller(f"{foreign_controllers}:TestsPd", model=toy_model(recorded.kit, j), kp=1000.0 + j)

    batch, alone = stack_controllers([make(j) for j in range(B)]), [make(j) for j in range(B)]
    assert type(batch) is PerLane and not batch.observes_applied and batch.name == "tests-pd"
    batch_tau, alone_tau = drive(batch, alone, recorded, observe=False, keep_at=100, keep=[2, 1])
    np.testing.assert_array_equal(batch_tau, alone_tau)


# Errors.


@pytest.fixture(params=["irc", "mixed"])
def started(request, recorded):
    batch = stack_controllers(build(request.param, recorded)[0])
    batch.reset(recorded.reference)
    return batch


@pytest.mark.parametrize("shape", [(B, 5), (B - 1, 4), (4,), (B, 4, 1)])
def test_a_measurement_of_the_wrong_shape_is_refused_naming_it(started, recorded, shape):
    with pytest.raises(ParameterError, match=rf"shape.*{B}, 4.*got.*{shape[0]}"):
        started.step(0, np.zeros(shape), recorded.qd[0])
    with pytest.raises(ParameterError, match=rf"shape.*{B}, 4"):
        started.step(0, recorded.q[0], np.zeros(shape))


def test_an_applied_torque_of_the_wrong_shape_is_refused_naming_it(started, recorded):
    started.step(0, recorded.q[0], recorded.qd[0])
    with pytest.raises(ParameterError, match=rf"tau must have shape.*\({B}, 4\), got \(4,\)"):
        started.observe_applied(np.zeros(4))


@pytest.mark.parametrize("bad", [[B], [-1], [0, 0], [[0, 1]], [0.0, 1.0], ["a"]])
def test_keep_refuses_what_is_not_distinct_lane_numbers(started, bad):
    with pytest.raises(ParameterError, match="lane|keep"):
        started.keep(np.array(bad))
    assert started.n_lanes == B


def test_steps_must_follow_one_another(recorded):
    batch = stack_controllers(build("irc", recorded)[0])
    batch.reset(recorded.reference)
    batch.step(0, recorded.q[0], recorded.qd[0])
    with pytest.raises(ParameterError, match="consecutive"):
        batch.step(2, recorded.q[2], recorded.qd[2])


@pytest.mark.parametrize("case", ["irc", "mixed"])
def test_before_reset_a_batch_says_to_reset(recorded, case):
    batch = stack_controllers(build(case, recorded)[0])
    with pytest.raises(T3KRError, match="reset"):
        batch.step(0, recorded.q[0], recorded.qd[0])
    with pytest.raises(T3KRError, match="reset"):
        batch.observe_applied(np.zeros((B, 4)))


def test_lanes_that_do_not_observe_refuse_observe_applied(recorded):
    batch = stack_controllers(build("ff-rise", recorded)[0])
    assert not batch.observes_applied
    batch.reset(recorded.reference)
    with pytest.raises(T3KRError, match="observes_applied is False"):
        batch.observe_applied(np.zeros((B, 4)))


def test_stack_controllers_refuses_no_lane_a_non_controller_and_a_shared_object():
    with pytest.raises(ParameterError, match="at least one"):
        stack_controllers([])
    with pytest.raises(ParameterError, match="lane 1: object is not a controller"):
        stack_controllers([IrcController(), object()])
    shared = IrcController()
    with pytest.raises(ParameterError, match="lane 2 is the same object as lane 0"):
        stack_controllers([shared, IrcController(), shared])


class WrongTorque:
    name = "wrong-torque"

    def reset(self, reference: JointReference) -> None:
        self.n = reference.n

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return np.zeros(self.n + 1)


def test_a_lane_returning_torques_of_the_wrong_shape_is_named(recorded):
    batch = stack_controllers([PdController(), WrongTorque()])
    batch.reset(recorded.reference)
    with pytest.raises(ParameterError, match=r"lane 1 \(wrong-torque\) returned torques of shape \(5,\)"):
        batch.step(0, recorded.q[0, :2], recorded.qd[0, :2])


def test_a_reset_that_a_lane_refuses_leaves_the_batch_unstarted(recorded):
    batch = stack_controllers([PdController(), PdController(PdGains(Kp=[1.0, 2.0, 3.0]))])
    with pytest.raises(ParameterError, match=r"PdGains.Kp has shape \(3,\)"):
        batch.reset(recorded.reference)
    with pytest.raises(T3KRError, match="reset"):
        batch.step(0, recorded.q[0, :2], recorded.qd[0, :2])
