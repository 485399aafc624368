"""No call changes what a later call returns, on every object that keeps something between calls.

Robots (the generic closed-loop robot, the serial arm): a pool of calls (good ones, failing
ones, guesses in another assembly mode) is drawn in random order on one object kept across
all examples, and every result is compared with what a fresh object returns.

Plants: after a `reset` nothing of the past is left, so every call of a random sequence of
resets, advances, payload and wrench changes and readings gives on one long-lived plant what
it gives on a fresh plant that was handed the same calls from the last reset on.
"""

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from t3kr.engine.loading import load_closed_loop
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.errors import T3KRError
from t3kr.model.example_robots import example_path
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR
from t3kr.serial import SerialPlant, load_robot

RTOL, ATOL = 1e-9, 1e-12
FILES = {"five-bar": ("five_bar.urdf", "five_bar_3d.yaml"), "delta": ("delta.urdf", "delta.yaml")}
SHARED = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def closed_loop(name):
    return load_closed_loop(*(example_path(f) for f in FILES[name]))


def _outcome(call, obj):
    """The arrays a call returns (an SE3 as its 4×4 matrix), or the class of the T3KRError it raises."""
    try:
        value = call(obj)
    except T3KRError as error:
        return type(error)
    values = () if value is None else value if isinstance(value, tuple) else (value,)
    return [np.array(v.homogeneous if isinstance(v, pin.SE3) else v, dtype=float) for v in values]


def _same(actual, expected, name):
    if isinstance(expected, type):
        assert actual is expected, (name, actual)
        return
    assert not isinstance(actual, type), (name, actual)
    for a, e in zip(actual, expected, strict=True):
        np.testing.assert_allclose(a, e, rtol=RTOL, atol=ATOL, err_msg=name)


# --- the closed-loop robot -----------------------------------------------------------


def _other_mode(robot):
    """A guess in another assembly mode: the five-bar's distal links reflected about the elbows' line;
    for any robot, the passive joints of `neutral` moved far (Newton then finds some mode, or none)."""
    guess = robot.neutral.copy()
    if robot.model.existFrame("distal_1"):
        pin.framesForwardKinematics(robot.model, robot.data, robot.neutral)
        tip = robot.data.oMf[robot.model.getFrameId("tip_1")].translation
        for n in (1, 2):
            elbow = robot.data.oMf[robot.model.getFrameId(f"distal_{n}")].translation
            pitch = np.arctan2(-(tip - elbow)[2], (tip - elbow)[0])
            guess[robot.model.joints[robot.model.getJointId(f"elbow_{n}")].idx_q] = -2.0 * pitch
    else:
        guess[robot.passive] += 0.9
    return guess


def _robot_calls(robot) -> dict[str, Callable]:
    n, home = robot.n_actuated, robot.neutral[robot.actuated]
    q1, q2, q3 = (home + offset * np.cos(np.arange(n) + k) for k, offset in enumerate((0.12, -0.08, 0.15)))
    rate, tau = 0.4 * np.sin(np.arange(n) + 1.0), np.linspace(0.2, -0.3, n)
    flipped, far = _other_mode(robot), home + 1.05
    path = home + 0.1 * np.sin(np.linspace(0.0, 3.0, 12)[:, None] + np.arange(n))
    return {
        "assemble": lambda r: r.assemble(q1, rate),
        "assemble at rest": lambda r: r.assemble(q2),
        "assemble other-mode guess": lambda r: r.assemble(q3, rate, guess=flipped),
        "assemble far guess": lambda r: r.assemble(q1, guess=robot.neutral + 1.5),
        "assemble no assembly": lambda r: r.assemble(far),
        "assemble NaN": lambda r: r.assemble(np.full(n, np.nan)),
        "assemble NaN rate": lambda r: r.assemble(q1, np.full(n, np.nan)),
        "dynamics": lambda r: r.dynamics(q1, rate),
        "dynamics at rest": lambda r: r.dynamics(q2, np.zeros(n)),
        "dynamics no assembly": lambda r: r.dynamics(far, rate),
        "dynamics NaN": lambda r: r.dynamics(q1, np.full(n, np.nan)),
        "M": lambda r: r.M(q3),
        "M of q1": lambda r: r.M(q1),
        "C": lambda r: r.C(q3, rate),
        "G": lambda r: r.G(q1),
        "G no assembly": lambda r: r.G(far),
        "forward dynamics": lambda r: r.forward_dynamics(q2, rate, tau),
        "poses": lambda r: r.poses(path),
        "poses through no assembly": lambda r: r.poses(np.vstack([path[:3], far, path[3:]])),
        "frame jacobian": lambda r: r.frame_jacobian(q1),
        "frame jacobian other-mode guess": lambda r: r.frame_jacobian(q2, guess=flipped),
        "frame placement": lambda r: r.frame_placement(q3),
        "frame placement no assembly": lambda r: r.frame_placement(far),
        "nullspace": lambda r: r.nullspace(r.assemble(q2)[0]),
        "energy": lambda r: r.energy(*r.assemble(q3, rate)),
    }


@pytest.fixture(scope="module", params=list(FILES))
def robot_pool(request):
    calls = _robot_calls(closed_loop(request.param))
    fresh = {name: _outcome(call, closed_loop(request.param)) for name, call in calls.items()}
    assert not any(isinstance(fresh[name], type) for name in ("assemble", "dynamics", "poses", "frame jacobian"))
    return closed_loop(request.param), calls, fresh  # one robot across every example: its history only grows


@SHARED
@given(data=st.data())
def test_closed_loop_robot_calls_in_any_order_match_a_fresh_robot(robot_pool, data):
    robot, calls, fresh = robot_pool
    for name in data.draw(st.lists(st.sampled_from(sorted(calls)), min_size=1, max_size=25)):
        _same(_outcome(calls[name], robot), fresh[name], name)


def test_no_guess_is_the_reference_mode_even_after_a_call_in_the_other_mode():
    robot = closed_loop("five-bar")
    q_a = robot.neutral[robot.actuated] + np.array([0.1, -0.05])
    low, _ = robot.assemble(q_a)
    high, _ = robot.assemble(q_a, guess=_other_mode(robot))
    assert np.abs(high - low).max() > 0.1  # the other mode
    np.testing.assert_array_equal(robot.assemble(q_a)[0], low)
    np.testing.assert_array_equal(robot.assemble(q_a)[0], ClosedLoopPlant(robot).robot.assemble(q_a)[0])


def test_dynamics_see_a_payload_set_on_the_model_in_place():
    plant = ClosedLoopPlant(closed_loop("delta"))
    q_a = plant.robot.neutral[plant.robot.actuated] + 0.05
    bare = plant.robot.G(q_a)
    plant.reset(q_a)
    plant.set_payload(0.4)
    loaded = ClosedLoopPlant(closed_loop("delta"))
    loaded.reset(q_a)
    loaded.set_payload(0.4)
    assert np.abs(plant.robot.G(q_a) - bare).max() > 0.1
    np.testing.assert_array_equal(plant.robot.G(q_a), loaded.robot.G(q_a))
    np.testing.assert_array_equal(plant.robot.M(q_a), loaded.robot.M(q_a))


# --- the serial robot ------------------------------------------------------------------

UR5_Q = np.array([[0.1, -1.2, 1.0, -0.4, 0.3, 0.2], [-0.5, -0.8, 1.4, 0.1, -0.2, 0.6]])
SERIAL_CALLS = {
    "pose": lambda r: r.pose(UR5_Q[0]),
    "poses": lambda r: r.poses(UR5_Q),
    "pose bad shape": lambda r: r.pose(UR5_Q[0, :4]),
    "poses bad shape": lambda r: r.poses(UR5_Q[0]),
    "limits": lambda r: (r.lower_limit, r.upper_limit, r.velocity_limit, r.effort_limit),
    "M": lambda r: r.dynamics_model().M(UR5_Q[1]),
    "C scaled with payload": lambda r: r.dynamics_model(1.25, 0.5).C(UR5_Q[0], UR5_Q[1]),
    "G with payload": lambda r: r.dynamics_model(payload_mass=0.5).G(UR5_Q[1]),
    "bad model": lambda r: r.dynamics_model(inertia_scale=-1.0),
}


@pytest.fixture(scope="module")
def serial_pool():
    fresh = {name: _outcome(call, load_robot("ur5")) for name, call in SERIAL_CALLS.items()}
    return load_robot("ur5"), fresh


@SHARED
@given(order=st.lists(st.sampled_from(sorted(SERIAL_CALLS)), min_size=1, max_size=20))
def test_serial_robot_calls_in_any_order_match_a_fresh_robot(serial_pool, order):
    robot, fresh = serial_pool
    for name in order:
        _same(_outcome(SERIAL_CALLS[name], robot), fresh[name], name)


def test_one_serial_dynamics_model_in_any_order_matches_fresh_ones():
    robot = load_robot("ur5")
    model = robot.dynamics_model(1.25, 0.3)
    calls = [lambda m, q=q: m.M(q) for q in UR5_Q] + [lambda m, q=q: m.G(q) for q in UR5_Q]
    calls += [lambda m: m.C(UR5_Q[0], UR5_Q[1]), lambda m: m.C(UR5_Q[1], -UR5_Q[0])]
    fresh = [_outcome(call, robot.dynamics_model(1.25, 0.3)) for call in calls]
    for index in np.random.default_rng(3).integers(0, len(calls), 40):
        _same(_outcome(calls[index], model), fresh[index], f"call {index}")


# --- plants ----------------------------------------------------------------------------


def _mujoco_plant():
    return pytest.importorskip("t3kr.mujoco").MujocoPlant()


def _plant_case(name):
    """(plant factory, reset calls {name: (args, succeeds)}, a holding torque, advance duration [s])."""
    if name in FILES:
        robot = closed_loop(name)
        home = robot.neutral[robot.actuated]
        n, factory = robot.n_actuated, (lambda: ClosedLoopPlant(robot))
        hold, other, duration = robot.G(home + 0.05), _other_mode(robot), 4e-3
        resets = {"other-mode guess": ((home + 0.05, None, other), True)}
    elif name == "UR5":
        arm = load_robot("ur5")
        home, n, factory, duration = arm.home, arm.n, (lambda: SerialPlant(arm)), 4e-3
        hold, resets = arm.dynamics_model().G(arm.home), {}
    else:
        t3kr_robot = T3KR()
        home = t3kr_robot.inverse_kinematics([0.02, -0.01, -0.88, 0.0])
        n, hold, resets, duration = 4, t3kr_robot.G(home), {}, 2e-3
        factory = T3KRPlant if name == "T3KR" else _mujoco_plant
    swing = 0.3 * np.cos(np.arange(n))
    resets |= {
        "home": ((home,), True),
        "moving": ((home + 0.05, swing), True),
        "NaN": ((np.full(n, np.nan),), False),
        "wrong size": ((np.zeros(n + 1),), False),
    }
    if name in FILES or name == "T3KR":
        resets["no assembly"] = ((home + 1.5,), False)
    return factory, resets, hold + 0.5 * swing, duration


def _plant_calls(factory, resets, tau, duration) -> dict[str, Callable]:
    calls: dict[str, Callable] = {f"reset {key}": (lambda p, a=args: p.reset(*a)) for key, (args, _) in resets.items()}
    calls |= {
        "advance": lambda p: p.advance(tau, duration),
        "advance odd duration": lambda p: p.advance(-tau, 0.7 * duration),
        "advance NaN torque": lambda p: p.advance(np.full(tau.shape, np.nan), duration),
        "set payload": lambda p: p.set_payload(0.3),
        "release payload": lambda p: p.set_payload(0.0),
        "set bad payload": lambda p: p.set_payload(-1.0),
        "read state": lambda p: (p.q, p.qd, p.pose, p.pose_rate, p.payload_mass),
        "acceleration": lambda p: p.acceleration(tau),
        "energy": lambda p: p.energy(),
    }
    plant = factory()
    if hasattr(plant, "closure_residual"):
        calls["closure residual"] = lambda p: p.closure_residual()
    if hasattr(plant, "set_plate_wrench"):
        calls |= {
            "set wrench": lambda p: p.set_plate_wrench(np.array([3.0, -2.0, 5.0, 0.2])),
            "clear wrench": lambda p: p.set_plate_wrench(np.zeros(4)),
            "set bad wrench": lambda p: p.set_plate_wrench(np.zeros(3)),
            "read wrench": lambda p: (p.plate_wrench, p.friction_power(), p.configuration, p.velocity),
        }
    if isinstance(plant, ClosedLoopPlant):
        calls["robot dynamics"] = lambda p: p.robot.dynamics(p.q, p.qd)
    return calls


PLANTS = ["five-bar", "delta", "T3KR", "UR5", "MuJoCo T3KR"]


@pytest.fixture(scope="module", params=PLANTS)
def plant_pool(request):
    factory, resets, tau, duration = _plant_case(request.param)
    calls = _plant_calls(factory, resets, tau, duration)
    starts = [f"reset {key}" for key, (_, ok) in resets.items() if ok]
    return factory(), factory, calls, starts  # one plant across every example


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_plant_calls_after_a_reset_match_a_fresh_plant_given_the_same_calls(plant_pool, data):
    plant, factory, calls, starts = plant_pool
    names = [data.draw(st.sampled_from(starts))]
    names += data.draw(st.lists(st.sampled_from(sorted(calls)), max_size=15))
    outcomes = [_outcome(calls[name], plant) for name in names]
    segments = [k for k, name in enumerate(names) if name in starts] + [len(names)]
    for start, end in zip(segments, segments[1:], strict=False):  # a fresh plant from each good reset on
        fresh = factory()
        for k in range(start, end):
            _same(outcomes[k], _outcome(calls[names[k]], fresh), f"{names[k]} (call {k} of {names})")
