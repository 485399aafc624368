"""`T3KRLanes` held to the plant: q̈ to `pin.constraintDynamics`, runs to `T3KRPlant.advance`."""

import dataclasses

import numpy as np
import pytest

from t3kr import ParameterError, RobotParameters, T3KRPlant
from t3kr.engine.friction import JointFriction
from t3kr.errors import WorkspaceError
from t3kr.model import lanes as lanes_module
from t3kr.model.lanes import T3KRLanes, default_backend
from t3kr.model.parameters import Drive
from t3kr.model.robot import T3KR

BACKENDS = ["numpy"] + (["numba"] if lanes_module.lanes_numba.COMPILED else [])
backends = pytest.mark.parametrize("backend", BACKENDS)

ACCELERATION_RTOL = 1e-10
"""Relative error of q̈ against constraintDynamics (round-off of two exact formulations)."""
RUN_ATOL = 1e-9
"""Largest gap of q [rad] against the plant over a 0.2 s run (two RK4 schemes of the same dynamics)."""


def _random_lanes(rng: np.random.Generator, count: int):
    """Parameters, frictions and regular states of `count` lanes, all different."""
    params, frictions, q = [], [], []
    kinematics = T3KR().kinematics
    for k in range(count):
        scales = rng.uniform(0.7, 1.3, 4)
        lane = RobotParameters().with_body_mass_scales(*scales).with_payload(rng.uniform(0.0, 0.3))
        if k % 4 == 1:  # a reducer: the rotor's inertia reflected on the joint
            lane = dataclasses.replace(lane, drive=Drive(gear_ratio=rng.uniform(2.0, 10.0)))
        elif k % 4 == 2:  # forearms as two point masses: another centre of mass and inertia
            lane = lane.with_lumped_forearms()
        elif k % 4 == 3:
            lane = dataclasses.replace(lane, gravity=rng.uniform(0.0, 12.0))
        params.append(lane)
        frictions.append(
            None
            if k % 3 == 0
            else JointFriction(
                coulomb=rng.uniform(0.0, 3.0),
                viscous=rng.uniform(0.0, 2.0),
                stribeck=rng.uniform(0.0, 1.0),
                efficiency=rng.uniform(0.8, 1.0),
                passive_viscous=rng.uniform(0.0, 0.5),
            )
        )
        pose = [rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-1.1, -0.7), rng.uniform(-0.5, 0.5)]
        q.append(kinematics.inverse(np.array(pose)))
    return params, frictions, np.array(q)


@pytest.fixture(scope="module")
def random_lanes():
    rng = np.random.default_rng(7)
    params, frictions, q = _random_lanes(rng, 5)
    plants = [T3KRPlant(p, friction=f) for p, f in zip(params, frictions, strict=True)]
    return rng, params, frictions, q, plants


@backends
def test_acceleration_matches_constraint_dynamics(random_lanes, backend):
    rng, params, frictions, q, plants = random_lanes
    count = len(params)
    qd = rng.uniform(-3.0, 3.0, (count, 4))
    tau = rng.uniform(-60.0, 60.0, (count, 4))
    wrench = rng.uniform(-30.0, 30.0, (count, 4))
    payload = rng.uniform(0.0, 0.4, count)
    lanes = T3KRLanes(params, friction=frictions, backend=backend)
    lanes.reset(q, qd)
    lanes.set_payload(payload)
    lanes.set_plate_wrench(wrench)
    acceleration = lanes.acceleration(tau)
    for k, plant in enumerate(plants):
        plant.reset(q[k], qd[k])
        plant.set_payload(payload[k])
        plant.set_plate_wrench(wrench[k])
        expected = plant.acceleration(tau[k])
        np.testing.assert_allclose(acceleration[k], expected, rtol=0, atol=ACCELERATION_RTOL * np.abs(expected).max())
        np.testing.assert_allclose(lanes.pose[k], plant.pose, rtol=0, atol=1e-12)
        np.testing.assert_allclose(lanes.pose_rate[k], plant.pose_rate, rtol=0, atol=1e-12)


def _hover_torques(params, q):
    """τ = G(q) of each lane: it hovers, and a sine on top moves it."""
    return np.array([T3KR(p).G(row) for p, row in zip(params, q, strict=True)])


@backends
def test_a_run_matches_the_plant_through_a_payload_change(random_lanes, backend):
    _, params, frictions, q, plants = random_lanes
    hold = _hover_torques(params, q)
    lanes = T3KRLanes.from_plants(plants, backend=backend)
    lanes.reset(q)
    for plant, row in zip(plants, q, strict=True):
        plant.reset(row)
    grasp = np.linspace(0.05, 0.25, len(plants))
    for n in range(200):
        tau = hold + 15.0 * np.sin(2 * np.pi * 4.0 * n * 1e-3 + np.arange(4))
        if n == 100:
            lanes.set_payload(grasp)
            for plant, mass in zip(plants, grasp, strict=True):
                plant.set_payload(mass)
        assert lanes.advance(tau, 1e-3) == {}
        for plant, row in zip(plants, tau, strict=True):
            plant.advance(row, 1e-3)
    moved = np.abs(lanes.q - q).max()
    assert moved > 0.01  # the run goes somewhere
    np.testing.assert_allclose(lanes.q, [p.q for p in plants], rtol=0, atol=RUN_ATOL)
    np.testing.assert_allclose(lanes.qd, [p.qd for p in plants], rtol=0, atol=1e3 * RUN_ATOL)
    np.testing.assert_allclose(lanes.pose, [p.pose for p in plants], rtol=0, atol=RUN_ATOL)
    np.testing.assert_allclose(lanes.payload_mass, grasp)


@backends
def test_a_diverging_lane_is_reported_and_the_others_go_on(random_lanes, backend):
    _, params, _, q, _ = random_lanes
    params, q = params[:3], q[:3]
    plants = [T3KRPlant(p) for p in params]
    hold = _hover_torques(params, q)
    lanes = T3KRLanes(params, backend=backend)
    lanes.reset(q)
    for plant, row in zip(plants, q, strict=True):
        plant.reset(row)
    push = hold.copy()
    push[1] += 4000.0 * np.array([1.0, -1.0, 1.0, -1.0])  # twists the plate until the mechanism breaks
    failed: dict[int, str] = {}
    for _ in range(300):
        before = lanes.q[1], lanes.qd[1]
        failed = lanes.advance(push, 1e-3)
        for k in (0, 2):
            plants[k].advance(push[k], 1e-3)
        if failed:
            break
    assert list(failed) == [1]
    assert failed[1]  # a reason in words
    np.testing.assert_array_equal(lanes.q[1], before[0])  # left at the state before its failing step
    np.testing.assert_array_equal(lanes.qd[1], before[1])
    for k in (0, 2):
        np.testing.assert_allclose(lanes.q[k], plants[k].q, rtol=0, atol=RUN_ATOL)


@backends
def test_a_non_finite_torque_stops_its_lane_only(backend):
    params = [RobotParameters(), RobotParameters().with_payload(0.1)]
    q = np.tile(T3KR().inverse_kinematics([0.0, 0.0, -0.9, 0.0]), (2, 1))
    lanes = T3KRLanes(params, backend=backend)
    lanes.reset(q)
    tau = _hover_torques(params, q) + 5.0
    tau[0, 2] = np.nan
    failed = lanes.advance(tau, 2e-3)
    assert list(failed) == [0] and "torque" in failed[0]
    np.testing.assert_array_equal(lanes.q[0], q[0])
    assert np.abs(lanes.q[1] - q[1]).max() > 0.0


@backends
def test_kinetic_energy_is_conserved_without_gravity(backend):
    params = [RobotParameters().without_gravity(), RobotParameters().without_gravity().with_body_mass_scales(1.2)]
    kinematics = T3KR().kinematics
    q = np.array(
        [kinematics.inverse(np.array([0.05, -0.02, -0.9, 0.1])), kinematics.inverse(np.array([0.0, 0.1, -0.8, 0.0]))]
    )
    qd = np.array([[0.4, -0.3, 0.2, 0.1], [-0.2, 0.3, 0.1, -0.4]])
    lanes = T3KRLanes(params, backend=backend)
    lanes.reset(q, qd)

    def kinetic() -> np.ndarray:
        energies = []
        for k, p in enumerate(params):
            plant = T3KRPlant(p)
            plant.reset(lanes.q[k], lanes.qd[k])
            energies.append(plant.energy()[0])
        return np.array(energies)

    start = kinetic()
    for _ in range(200):
        assert lanes.advance(np.zeros((2, 4)), 1e-3) == {}
    assert np.abs(lanes.q - q).max() > 0.01
    np.testing.assert_allclose(kinetic(), start, rtol=1e-9)


@backends
def test_keep_drops_lanes_and_keeps_the_others_state(backend):
    rng = np.random.default_rng(3)
    params, frictions, q = _random_lanes(rng, 4)
    qd = rng.uniform(-1.0, 1.0, (4, 4))
    tau = _hover_torques(params, q)
    lanes = T3KRLanes(params, friction=frictions, backend=backend)
    lanes.reset(q, qd)
    lanes.set_payload(np.array([0.0, 0.1, 0.2, 0.3]))
    lanes.keep(np.array([3, 1]))
    assert lanes.n_lanes == 2
    np.testing.assert_array_equal(lanes.q, q[[3, 1]])
    np.testing.assert_array_equal(lanes.payload_mass, [0.3, 0.1])
    alone = T3KRLanes([params[3], params[1]], friction=[frictions[3], frictions[1]], backend=backend)
    alone.reset(q[[3, 1]], qd[[3, 1]])
    alone.set_payload(np.array([0.3, 0.1]))
    for lanes_object in (lanes, alone):
        assert lanes_object.advance(tau[[3, 1]], 5e-3) == {}
    np.testing.assert_allclose(lanes.q, alone.q, rtol=0, atol=1e-15)
    lanes.reset(q[[3, 1]])  # a reset puts the kept lanes' own payloads back
    np.testing.assert_array_equal(
        lanes.payload_mass, [params[3].inertias.payload_mass, params[1].inertias.payload_mass]
    )


CACHE_ATOL = 1e-12
"""Gap of q [rad] between lanes that reuse their step-end kinematics and fresh ones (round-off)."""


def test_the_kept_kinematics_follow_each_lane_through_keep_and_reset():
    if "numba" not in BACKENDS:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(11)
    params, frictions, q = _random_lanes(rng, 3)
    qd = rng.uniform(-1.0, 1.0, (3, 4))
    tau = _hover_torques(params, q)

    def fresh(order, q_start, qd_start):
        lanes = T3KRLanes([params[k] for k in order], friction=[frictions[k] for k in order], backend="numba")
        lanes.reset(q_start, qd_start)
        return lanes

    lanes = fresh([0, 1, 2], q, qd)
    for _ in range(3):  # one step per call: each call's first stage reads the previous step's end
        assert lanes.advance(tau, 1e-3) == {}
    whole = fresh([0, 1, 2], q, qd)
    assert whole.advance(tau, 3e-3) == {}
    np.testing.assert_allclose(lanes.q, whole.q, rtol=0, atol=CACHE_ATOL)
    lanes.keep(np.array([2, 0]))  # the lanes' kinematics move with them
    alone = fresh([2, 0], lanes.q, lanes.qd)
    for lanes_object in (lanes, alone):
        assert lanes_object.advance(tau[[2, 0]], 2e-3) == {}
    np.testing.assert_allclose(lanes.q, alone.q, rtol=0, atol=CACHE_ATOL)
    lanes.reset(q[[0, 1]], qd[[0, 1]])  # another state: the kept kinematics are dropped
    again = fresh([2, 0], q[[0, 1]], qd[[0, 1]])
    for lanes_object in (lanes, again):
        assert lanes_object.advance(tau[[0, 1]], 2e-3) == {}
    np.testing.assert_allclose(lanes.q, again.q, rtol=0, atol=CACHE_ATOL)


def test_the_two_drivers_agree():
    if "numba" not in BACKENDS:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(5)
    params, frictions, q = _random_lanes(rng, 3)
    qd = rng.uniform(-2.0, 2.0, (3, 4))
    tau = _hover_torques(params, q) + rng.uniform(-20.0, 20.0, (3, 4))
    results = []
    for backend in BACKENDS:
        lanes = T3KRLanes(params, friction=frictions, backend=backend)
        lanes.reset(q, qd)
        assert lanes.advance(tau, 3e-3) == {}
        results.append((lanes.q, lanes.qd, lanes.acceleration(tau)))
    for numpy_value, numba_value in zip(*results, strict=True):
        np.testing.assert_allclose(numba_value, numpy_value, rtol=1e-12, atol=1e-12)


def test_default_backend_is_numba_when_it_imports():
    assert default_backend() == ("numba" if lanes_module.lanes_numba.COMPILED else "numpy")
    assert T3KRLanes([RobotParameters()], backend="numpy").backend == "numpy"


# --- bad inputs -------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_lanes():
    lanes = T3KRLanes([RobotParameters(), RobotParameters()], backend="numpy")
    lanes.reset(np.tile(T3KR().inverse_kinematics([0.0, 0.0, -0.9, 0.0]), (2, 1)))
    return lanes


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda lanes: lanes.reset(np.zeros((3, 4))), "q must have shape"),
        (lambda lanes: lanes.reset(np.full((2, 4), np.nan)), "q must be finite"),
        (lambda lanes: lanes.reset(np.zeros((2, 4)), np.zeros(4)), "qd must have shape"),
        (lambda lanes: lanes.acceleration(np.zeros(4)), "tau must have shape"),
        (lambda lanes: lanes.acceleration(np.full((2, 4), np.inf)), "tau must be finite"),
        (lambda lanes: lanes.advance(np.zeros((2, 3)), 1e-3), "tau must have shape"),
        (lambda lanes: lanes.advance(np.zeros((2, 4)), -1e-3), "duration"),
        (lambda lanes: lanes.set_plate_wrench(np.zeros((1, 4))), "plate wrench must have shape"),
        (lambda lanes: lanes.set_plate_wrench([[0, 0, np.nan, 0]] * 2), "plate wrench must be finite"),
        (lambda lanes: lanes.set_payload(np.array([0.1, -0.1])), "payload mass"),
        (lambda lanes: lanes.set_payload(np.zeros(3)), "payload mass"),
        (lambda lanes: lanes.keep(np.array([0, 0])), "keep"),
        (lambda lanes: lanes.keep(np.array([2])), "keep"),
        (lambda lanes: lanes.keep(np.array([0.5])), "keep"),
    ],
)
def test_bad_inputs_are_named(two_lanes, call, match):
    with pytest.raises(ParameterError, match=match):
        call(two_lanes)


def test_bad_construction_is_named():
    other = dataclasses.replace(RobotParameters().geometry, arm_length=0.41)
    with pytest.raises(ParameterError, match="lane 1: geometry"):
        T3KRLanes([RobotParameters(), RobotParameters(geometry=other)])
    with pytest.raises(ParameterError, match="lane 0: a plant's inertia_scale"):
        T3KRLanes([RobotParameters().with_inertia_error(1.25)])
    with pytest.raises(ParameterError, match="one per lane"):
        T3KRLanes([RobotParameters()], friction=[None, None])
    with pytest.raises(ParameterError, match="at least one"):
        T3KRLanes([])
    with pytest.raises(ParameterError, match="backend"):
        T3KRLanes([RobotParameters()], backend="jax")
    with pytest.raises(ParameterError, match="steps differ"):
        T3KRLanes.from_plants([T3KRPlant(step=1e-3), T3KRPlant(step=5e-4)])


def test_an_unreachable_reset_names_the_lane():
    lanes = T3KRLanes([RobotParameters(), RobotParameters()], backend="numpy")
    q = np.tile(T3KR().inverse_kinematics([0.0, 0.0, -0.9, 0.0]), (2, 1))
    q[1] = [1.5, -1.5, 1.5, -1.5]  # no assembly
    with pytest.raises(WorkspaceError, match="lane 1") as raised:
        lanes.reset(q)
    np.testing.assert_array_equal(raised.value.q, q[1])


def test_lanes_from_plants_read_the_plants_models_whatever_payload_they_carry():
    params = [RobotParameters().with_body_mass_scales(1.1, 0.9, 1.2, 0.8).with_payload(0.05), RobotParameters()]
    plants = [T3KRPlant(p, friction=JointFriction(viscous=0.5) if k else None) for k, p in enumerate(params)]
    q = np.tile(T3KR().inverse_kinematics([0.03, -0.02, -0.95, 0.1]), (2, 1))
    for plant, row in zip(plants, q, strict=True):
        plant.reset(row)
        plant.set_payload(0.3)  # on the plant's model now; the lanes take it off
    from_plants = T3KRLanes.from_plants(plants, backend="numpy")
    built = T3KRLanes(params, friction=[None, JointFriction(viscous=0.5)], backend="numpy")
    qd = np.array([[0.5, -0.2, 0.1, 0.3], [0.0, 0.4, -0.3, 0.2]])
    tau = _hover_torques(params, q) + 3.0
    for lanes in (from_plants, built):
        lanes.reset(q, qd)
    np.testing.assert_array_equal(from_plants.payload_mass, [0.05, 0.0])
    np.testing.assert_allclose(from_plants.acceleration(tau), built.acceleration(tau), rtol=1e-13, atol=1e-12)
