"""What depends on the geometry only is built once per process and shared, by value, never stale."""

import dataclasses

import numpy as np
import pytest

from t3kr import T3KR, CodoureyModel, RobotParameters
from t3kr.model.parameters import Geometry
from t3kr.model.shared_builds import SharedBuilds, array_digest, clear_shared_builds, shared_build_counts

RTOL = 1e-10
"""Agreement asked of the fast paths with the engine's general path, on each term's largest entry."""

POSES = np.array([[0.0, 0.0, -0.9, 0.0], [0.15, -0.1, -1.0, 0.2], [-0.2, 0.15, -0.8, -0.25]])
RATES = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, -2.0, 0.5, 1.5], [-0.7, 0.3, 2.0, -1.2]])
SAMPLE_PARAMS = (
    RobotParameters().with_inertia_error(1.25),
    RobotParameters().with_inertia_error(1.25).with_group_inertia_errors(0.2, -0.25, 0.1, -0.15),
    RobotParameters().with_payload(0.15),
)


def _close(actual, desired):
    np.testing.assert_allclose(actual, desired, rtol=0, atol=RTOL * max(np.abs(desired).max(), 1e-300))


def _motion(robot, seed=0):
    """A short motion through the poses: q, q̇, q̈ of shape (12, 4)."""
    rng = np.random.default_rng(seed)
    q = np.repeat([robot.inverse_kinematics(pose) for pose in POSES], 4, axis=0) + rng.normal(0, 0.01, (12, 4))
    return q, rng.normal(0.0, 2.0, q.shape), rng.normal(0.0, 40.0, q.shape)


def _results(params):
    """Everything a controllers' model computes from the shared builds, for `params`."""
    robot, codourey = T3KR(params), CodoureyModel(params)
    q, qd, qdd = _motion(robot)
    single = [term for qk, qdk in zip(q[::4], RATES, strict=True) for term in robot.dynamics(qk, qdk)]
    codourey_terms = [codourey.M(q[1]), codourey.C(q[1], qd[1]), codourey.G(q[1])]
    return [*single, robot.inverse_dynamics_along(q, qd, qdd), *codourey_terms,
            codourey.inverse_dynamics_along(q, qd, qdd)]  # fmt: skip


def test_results_are_the_same_bits_with_a_cold_or_a_warm_cache():
    cold = {}
    for params in SAMPLE_PARAMS:
        clear_shared_builds()
        cold[params] = _results(params)
    clear_shared_builds()
    for params in (*SAMPLE_PARAMS, *SAMPLE_PARAMS[::-1]):  # warmed by the other models, then by itself
        for warm, reference in zip(_results(params), cold[params], strict=True):
            assert warm.tobytes() == reference.tobytes()
    counts = shared_build_counts()
    assert counts["single-state mechanism"] == 1 and counts["Codourey functions"] == 1
    assert counts["feedforward regressor"] == 1  # one tree, one reference: every model shares it


def test_two_models_sharing_the_functions_keep_their_own_state():
    first, second = T3KR(SAMPLE_PARAMS[0]), T3KR(SAMPLE_PARAMS[1])
    q = [first.inverse_kinematics(pose) for pose in POSES]
    alone = [T3KR(SAMPLE_PARAMS[1]).dynamics(qk, qdk) for qk, qdk in zip(q, RATES, strict=True)]
    for k, (qk, qdk) in enumerate(zip(q, RATES, strict=True)):  # interleaved calls on one shared Function
        first.dynamics(qk, -qdk)
        for actual, desired in zip(second.dynamics(qk, qdk), alone[k], strict=True):
            assert actual.tobytes() == desired.tobytes()


def test_equal_geometries_share_an_entry_by_value_not_by_identity():
    clear_shared_builds()
    for _ in range(2):
        params = RobotParameters(geometry=Geometry(arm_length=0.400))  # a new, equal Geometry each time
        robot = T3KR(params)
        robot.dynamics(robot.inverse_kinematics(POSES[1]), RATES[1])
        CodoureyModel(params)
    counts = shared_build_counts()
    assert counts["single-state mechanism"] == 1 and counts["Codourey functions"] == 1


@pytest.mark.parametrize(
    "params",
    [
        RobotParameters(geometry=Geometry(arm_length=0.42, base_radius=0.28)),
        RobotParameters(geometry=Geometry(subplate_distance=0.12)).with_inertia_error(1.25),
        RobotParameters(gravity=0.0).with_inertia_error(1.25),
    ],
    ids=["arm and base", "sub-plates", "no gravity"],
)
def test_another_geometry_or_gravity_never_reuses_a_stale_entry(params):
    default = T3KR(RobotParameters().with_inertia_error(1.25))
    q, qd, qdd = _motion(default)  # the same samples for both robots: only the tree differs
    default.inverse_dynamics_along(q, qd, qdd)
    default.dynamics(q[0], qd[0])
    CodoureyModel(default.params)
    before = shared_build_counts()

    robot, codourey = T3KR(params), CodoureyModel(params)
    for qk, qdk in zip(q[::4], RATES, strict=True):
        reference = robot.reduced_dynamics(qk, qdk)
        for actual, desired in zip(robot.dynamics(qk, qdk), (reference.M, reference.C, reference.G), strict=True):
            _close(actual, desired)
    along = robot._along
    _close(robot.inverse_dynamics_along(q, qd, qdd), along.inverse_dynamics(along.state(q, qd), qdd))
    np.testing.assert_allclose(
        np.asarray(codourey.forward_kinematics_fn(q[5])).ravel(), robot.forward_kinematics(q[5]), atol=1e-12
    )
    after = shared_build_counts()
    assert after["feedforward regressor"] == before["feedforward regressor"] + 1
    assert after["Codourey functions"] == before["Codourey functions"] + 1
    geometry_changed = params.geometry != default.params.geometry
    assert after["single-state mechanism"] == before["single-state mechanism"] + geometry_changed


def test_the_cache_keeps_at_most_its_bound_and_drops_the_oldest():
    cache: SharedBuilds[int] = SharedBuilds("test entries", max_entries=2)
    built = []
    for key in ("a", "b", "a", "c", "b"):  # "a" is used again, so "b" is the oldest when "c" comes
        cache.get(key, lambda key=key: built.append(key) or len(built))
    assert built == ["a", "b", "c", "b"] and len(cache) == 2 and cache.builds == 4
    cache.clear()
    assert len(cache) == 0 and cache.builds == 0
    with pytest.raises(ValueError, match="max_entries"):
        SharedBuilds("bad", max_entries=0)


def test_digests_tell_apart_values_shapes_and_dtypes():
    values = np.arange(8.0)
    assert array_digest(values) == array_digest(values.copy())
    different = [values.reshape(2, 4), values.astype(np.float32), values + 1e-15 * values, values[::-1]]
    assert len({array_digest(values), *(array_digest(v) for v in different)}) == 1 + len(different)
    assert array_digest(values[:4], values[4:]) != array_digest(values[:5], values[5:])
    assert dataclasses.replace(Geometry(), arm_length=0.42) != Geometry()


def test_codourey_functions_with_theta_bound_equal_those_taking_it():
    model = CodoureyModel(SAMPLE_PARAMS[1])
    q, qd, qdd = _motion(T3KR(), seed=3)
    for k in (0, 5, 11):
        np.testing.assert_allclose(np.asarray(model.mass_fn(q[k])), model.M(q[k]), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.asarray(model.coriolis_fn(q[k], qd[k])), model.C(q[k], qd[k]), rtol=1e-13,
                                   atol=1e-13)  # fmt: skip
        np.testing.assert_allclose(np.asarray(model.gravity_fn(q[k])).ravel(), model.G(q[k]), rtol=1e-12)
        tau = np.asarray(model.inverse_dynamics_fn(q[k], qd[k], qdd[k])).ravel()
        np.testing.assert_allclose(tau, model.inverse_dynamics(q[k], qd[k], qdd[k]), rtol=1e-13)
    assert model.mass_fn.name() == "t3kr_codourey_M" and model.inverse_dynamics_fn.name() == "t3kr_codourey_tau"
