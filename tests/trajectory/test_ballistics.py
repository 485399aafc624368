"""Drag-free ballistics and throw design."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from t3kr.errors import ParameterError
from t3kr.trajectory import (
    GRAVITY,
    CartesianPath,
    LinearSegment,
    MotionLimits,
    ballistic_position,
    ballistic_velocity,
    landing_error,
    landing_point,
    release_for_target,
)

LANDING_TOL = 1e-3  # [m], the task requirement; the design is exact up to round-off
EXACT_TOL = 1e-9  # [m]
LIMITS_42G = MotionLimits(jerk=5000.0, acceleration=4.2 * GRAVITY, velocity=5.0)
PICK = np.array([0.1, -0.05, -1.0])
TARGET = np.array([1.5, 0.4, -1.05])


def test_ballistic_position_and_velocity():
    p0, v0 = np.array([0.0, 0.0, 1.0]), np.array([1.0, 2.0, 3.0])
    t = np.array([0.0, 0.5, 1.0])
    p = ballistic_position(p0, v0, t)
    assert p.shape == (3, 3)
    expected_z = 1.0 + 3.0 * t - 0.5 * GRAVITY * t**2
    np.testing.assert_allclose(p[:, 2], expected_z, rtol=1e-15)
    np.testing.assert_allclose(p[:, 0], t, rtol=1e-15)
    assert ballistic_position(p0, v0, 0.25).shape == (3,)
    v = ballistic_velocity(v0, t)
    np.testing.assert_allclose(v[:, 2], 3.0 - GRAVITY * t, rtol=1e-15)


def test_landing_point_of_a_horizontal_launch():
    h, vx = 0.8, 2.0
    t, p = landing_point([0.0, 0.0, h], [vx, 0.0, 0.0], 0.0)
    expected_t = np.sqrt(2 * h / GRAVITY)
    np.testing.assert_allclose(t, expected_t, rtol=1e-14)
    np.testing.assert_allclose(p, [vx * expected_t, 0.0, 0.0], atol=EXACT_TOL)


def test_landing_point_takes_the_way_down():
    # Thrown up through z = 0.5: the crossing on the way down is the later one.
    t, p = landing_point([0.0, 0.0, 0.0], [1.0, 0.0, 5.0], 0.5)
    assert ballistic_velocity([1.0, 0.0, 5.0], t)[2] < 0.0
    np.testing.assert_allclose(p[2], 0.5, atol=EXACT_TOL)


def test_landing_point_above_apex_raises():
    with pytest.raises(ParameterError, match=r"target_z = 2.0 m is above the apex"):
        landing_point([0.0, 0.0, 0.0], [1.0, 0.0, 1.0], 2.0)
    with pytest.raises(ParameterError, match="never reaches"):
        landing_point([0.0, 0.0, 0.0], [1.0, 0.0, -1.0], 0.1)


@settings(max_examples=80, deadline=None)
@given(
    pick=st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-1.1, -0.9)),
    target=st.tuples(st.floats(1.0, 2.5), st.floats(-1.0, 1.0), st.floats(-1.4, -0.6)),
    distance=st.floats(0.05, 0.35),
    elevation_deg=st.floats(10.0, 75.0),
)
def test_designed_flight_passes_through_target(pick, target, distance, elevation_deg):
    try:
        throw = release_for_target(pick, target, distance=distance, elevation=np.radians(elevation_deg))
    except ParameterError:
        assume(False)
        return
    pick, target = np.array(pick), np.array(target)
    # Release point on the line of the given elevation, at the given distance, in the
    # vertical plane through pick and target; velocity along that line.
    offset = throw.release_point - pick
    np.testing.assert_allclose(np.linalg.norm(offset), distance, rtol=1e-12)
    np.testing.assert_allclose(np.arcsin(offset[2] / distance), np.radians(elevation_deg))
    normal = np.cross(target - pick, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(np.dot(offset, normal), 0.0, atol=EXACT_TOL)
    np.testing.assert_allclose(np.cross(throw.release_velocity, offset), 0.0, atol=EXACT_TOL)
    # The flight hits the target, on its way down.
    p = ballistic_position(throw.release_point, throw.release_velocity, throw.flight_time)
    np.testing.assert_allclose(p, target, atol=EXACT_TOL)
    assert ballistic_velocity(throw.release_velocity, throw.flight_time)[2] < 0.0
    t, landing = landing_point(throw.release_point, throw.release_velocity, target[2])
    np.testing.assert_allclose(t, throw.flight_time, rtol=1e-9)
    assert landing_error(throw.release_point, throw.release_velocity, target) < EXACT_TOL


@pytest.mark.parametrize("accel_g", [4.2, 9.0])
def test_robot_release_state_lands_on_target(accel_g):
    """End to end: the sampled robot state at release throws the object into the target."""
    limits = MotionLimits(jerk=10000.0, acceleration=accel_g * GRAVITY, velocity=6.0)
    throw = release_for_target(PICK, TARGET, distance=0.25, elevation=np.radians(45.0), limits=limits)
    seg = throw.segment(limits)
    brake = LinearSegment.stopping(throw.release_point, throw.release_velocity, limits)
    path = CartesianPath([seg, brake])
    p, v, _, _ = path.states(np.array([seg.duration]))
    np.testing.assert_allclose(v[0], throw.release_velocity, atol=EXACT_TOL)
    assert landing_error(p[0], v[0], TARGET) < LANDING_TOL
    # The index sees a 1% error on the release speed (centimetres at the target).
    assert landing_error(p[0], 0.99 * v[0], TARGET) > 10 * LANDING_TOL


def test_higher_target_needs_more_elevation():
    high = np.array([1.2, 0.0, -0.5])
    with pytest.raises(ParameterError, match="not upward enough"):
        release_for_target(PICK, high, distance=0.1, elevation=np.radians(15.0))
    with pytest.raises(ParameterError, match="on the way up"):
        release_for_target(PICK, high, distance=0.1, elevation=np.radians(30.0))
    throw = release_for_target(PICK, high, distance=0.1, elevation=np.radians(30.0), descending=False)
    p = ballistic_position(throw.release_point, throw.release_velocity, throw.flight_time)
    np.testing.assert_allclose(p, high, atol=EXACT_TOL)
    assert ballistic_velocity(throw.release_velocity, throw.flight_time)[2] > 0.0


@pytest.mark.parametrize(
    ("target", "kwargs", "match"),
    [
        ([0.3, 0.0, -1.0], {"distance": 0.3}, "behind the release point"),
        ([0.1, -0.05, -2.0], {}, "vertically above or below pick"),
        (TARGET, {"max_speed": 1.0}, r"exceeds max_speed = 1.0 m/s"),
        (TARGET, {"elevation": 0.0}, r"elevation = 0.0 rad: expected an upward angle"),
        (TARGET, {"elevation": -0.2}, "expected an upward angle"),
        (TARGET, {"elevation": np.pi / 2}, "expected an upward angle"),
        (TARGET, {"distance": 0.0}, r"distance must be > 0 m, got 0.0"),
        (TARGET, {"distance": 0.02, "limits": LIMITS_42G}, "too short to reach the release speed"),
        (
            [6.0, 0.0, -1.0],
            {"limits": LIMITS_42G},
            r"exceeds the velocity limit 5.0 m/s",
        ),
    ],
)
def test_impossible_throws_raise(target, kwargs, match):
    args = {"distance": 0.2, "elevation": np.radians(45.0), **kwargs}
    with pytest.raises(ParameterError, match=match):
        release_for_target(PICK, target, **args)


def test_throw_segment_is_infeasible_when_limits_too_low():
    throw = release_for_target(PICK, TARGET, distance=0.05, elevation=np.radians(45.0))
    with pytest.raises(ParameterError, match="too short"):
        throw.segment(LIMITS_42G)
