"""Properties of the jerk-limited S-curve profile."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from t3kr.errors import ParameterError
from t3kr.trajectory import MotionLimits, SCurve, min_distance

G = 9.81
SCENARIO_LIMITS = {
    "4.2 G": MotionLimits(jerk=5000.0, acceleration=4.2 * G, velocity=4.0),
    "9 G": MotionLimits(jerk=10000.0, acceleration=9.0 * G, velocity=6.0),
}

N_SAMPLES = 20001
BOUND_RTOL = 1e-9  # relative slack on |j| <= J, |a| <= A, |v| <= V (round-off only)
ABS_TOL = 1e-12  # absolute slack for quantities that are exactly zero in exact arithmetic

limits_st = st.builds(
    MotionLimits,
    jerk=st.floats(2000.0, 10000.0),
    acceleration=st.floats(20.0, 100.0),
    velocity=st.floats(0.5, 6.0),
)
fraction_st = st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0))


def fine_samples(curve: SCurve):
    t = np.linspace(0.0, curve.duration, N_SAMPLES)
    return (t, *curve.sample(t))


def check_profile(curve: SCurve) -> None:
    """Every property a valid profile must have, on a fine grid."""
    lim = curve.limits
    t, s, v, a, j = fine_samples(curve)
    dt = t[1] - t[0]

    # Limits.
    assert np.max(np.abs(j)) <= lim.jerk * (1 + BOUND_RTOL)
    assert np.max(np.abs(a)) <= lim.acceleration * (1 + BOUND_RTOL)
    assert np.max(v) <= lim.velocity * (1 + BOUND_RTOL)
    assert np.min(v) >= -ABS_TOL

    # Boundary conditions, including the value just before the end (no extrapolation).
    assert s[0] == 0.0 and v[0] == curve.v_start and a[0] == 0.0
    assert s[-1] == curve.length and v[-1] == curve.v_end and a[-1] == 0.0
    t_end = np.nextafter(curve.duration, 0.0)
    s_end, v_end, a_end, _ = curve.sample(np.array([t_end]))
    np.testing.assert_allclose(s_end, curve.length, rtol=1e-12, atol=ABS_TOL)
    np.testing.assert_allclose(v_end, curve.v_end, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(a_end, 0.0, atol=1e-6)

    # Monotone position.
    assert np.all(np.diff(s) >= -ABS_TOL)

    # Continuity: jumps bounded by the next derivative's bound times dt.
    slack = 1 + 1e-6
    assert np.max(np.abs(np.diff(s))) <= lim.velocity * dt * slack + ABS_TOL
    assert np.max(np.abs(np.diff(v))) <= lim.acceleration * dt * slack + 1e-9
    assert np.max(np.abs(np.diff(a))) <= lim.jerk * dt * slack + 1e-6

    # Consistency of the derivatives (trapezoid rule on piecewise polynomials).
    ds_err = np.abs(np.diff(s) - dt * (v[1:] + v[:-1]) / 2)
    assert np.max(ds_err) <= lim.jerk * dt**3 + 1e-12
    dv_err = np.abs(np.diff(v) - dt * (a[1:] + a[:-1]) / 2)
    assert np.max(dv_err) <= lim.jerk * dt**2 + 1e-9


@settings(max_examples=60, deadline=None)
@given(
    limits=limits_st,
    f0=fraction_st,
    f1=fraction_st,
    extra=st.one_of(st.floats(1e-4, 0.6), st.floats(1e-6, 1e-3)),
)
def test_profile_properties(limits, f0, f1, extra):
    v0, v1 = f0 * limits.velocity, f1 * limits.velocity
    length = min_distance(v0, v1, limits) + extra
    curve = SCurve(length, limits, v_start=v0, v_end=v1)
    check_profile(curve)
    assert max(v0, v1) <= curve.peak_velocity <= limits.velocity


@settings(max_examples=40, deadline=None)
@given(limits=limits_st, f0=fraction_st, f1=fraction_st, extra=st.floats(0.0, 0.3))
def test_peak_acceleration_reaches_limit_on_long_segments(limits, f0, f1, extra):
    v0, v1 = f0 * limits.velocity, f1 * limits.velocity
    # Long enough to reach the velocity limit (a cruise phase, possibly empty).
    length = (
        max(
            min_distance(v0, limits.velocity, limits) + min_distance(limits.velocity, v1, limits),
            1e-6,
        )
        + extra
    )
    curve = SCurve(length, limits, v_start=v0, v_end=v1)
    assert curve.peak_velocity == limits.velocity
    largest_change = limits.velocity - min(v0, v1)
    # A change of a few ulps of v (v1 = 0.9999999999999999 V) is round-off, not a profile to check.
    assume(largest_change == 0.0 or largest_change >= 1e-9 * limits.velocity)
    _, _, a, _ = curve.sample(np.linspace(0.0, curve.duration, N_SAMPLES))
    if largest_change >= limits.acceleration**2 / limits.jerk:
        np.testing.assert_allclose(np.max(np.abs(a)), limits.acceleration, rtol=0.01)
    else:
        # The limit is unreachable: a pure jerk-up/jerk-down change of size dv peaks at sqrt(J dv).
        expected = np.sqrt(limits.jerk * largest_change)
        np.testing.assert_allclose(np.max(np.abs(a)), expected, rtol=0.01)


@pytest.mark.parametrize("name", sorted(SCENARIO_LIMITS))
def test_rest_to_rest_long_segment_has_closed_form_duration(name):
    lim = SCENARIO_LIMITS[name]
    length = 0.6
    curve = SCurve(length, lim)
    expected = length / lim.velocity + lim.velocity / lim.acceleration + lim.acceleration / lim.jerk
    np.testing.assert_allclose(curve.duration, expected, rtol=1e-12)
    check_profile(curve)


def test_rest_to_rest_short_segment_is_pure_jerk_profile():
    lim = SCENARIO_LIMITS["9 G"]
    length = 1e-3  # peak speed J*Tj^2 ~ 0.46 m/s < A^2/J: neither A nor V is reached
    curve = SCurve(length, lim)
    expected = 4.0 * (length / (2.0 * lim.jerk)) ** (1.0 / 3.0)
    np.testing.assert_allclose(curve.duration, expected, rtol=1e-9)
    assert curve.peak_acceleration < lim.acceleration
    assert curve.peak_velocity < lim.velocity
    check_profile(curve)


@pytest.mark.parametrize("name", sorted(SCENARIO_LIMITS))
def test_throw_segment_ends_at_release_speed(name):
    lim = SCENARIO_LIMITS[name]
    v_release = 0.9 * lim.velocity
    length = min_distance(0.0, v_release, lim)
    curve = SCurve(length, lim, v_start=0.0, v_end=v_release)
    # Minimum distance: a single acceleration-limited velocity change, no cruise.
    expected = v_release / lim.acceleration + lim.acceleration / lim.jerk
    np.testing.assert_allclose(curve.duration, expected, rtol=1e-9)
    _, v, a, _ = curve.sample(np.array([curve.duration, curve.duration + 1.0]))
    np.testing.assert_array_equal(v, v_release)
    np.testing.assert_array_equal(a, 0.0)
    check_profile(curve)


@pytest.mark.parametrize("name", sorted(SCENARIO_LIMITS))
def test_braking_segment_starts_fast_and_stops(name):
    lim = SCENARIO_LIMITS[name]
    v_release = 3.5
    curve = SCurve(min_distance(v_release, 0.0, lim) + 0.02, lim, v_start=v_release)
    assert curve.peak_velocity > v_release  # the extra 2 cm are used to go faster first
    check_profile(curve)
    _, v, _, _ = curve.sample(np.array([-1.0, 0.0, curve.duration, curve.duration + 1.0]))
    np.testing.assert_array_equal(v, [v_release, v_release, 0.0, 0.0])


def test_constant_extrapolation_and_shape():
    curve = SCurve(0.2, SCENARIO_LIMITS["4.2 G"], v_start=1.0, v_end=2.0)
    t = np.array([[-2.0, -1e-9], [curve.duration, curve.duration + 5.0]])
    s, v, a, j = curve.sample(t)
    assert s.shape == v.shape == a.shape == j.shape == (2, 2)
    np.testing.assert_array_equal(s, [[0.0, 0.0], [0.2, 0.2]])
    np.testing.assert_array_equal(v, [[1.0, 1.0], [2.0, 2.0]])
    np.testing.assert_array_equal(a, 0.0)
    np.testing.assert_array_equal(j, 0.0)


def test_cruise_at_limit_from_both_ends():
    lim = SCENARIO_LIMITS["4.2 G"]
    curve = SCurve(0.1, lim, v_start=lim.velocity, v_end=lim.velocity)
    np.testing.assert_allclose(curve.duration, 0.1 / lim.velocity, rtol=1e-12)
    check_profile(curve)


def test_exact_minimum_distance_is_feasible_and_shorter_is_not():
    lim = SCENARIO_LIMITS["9 G"]
    d = min_distance(0.0, 5.0, lim)
    SCurve(d, lim, v_end=5.0)
    message = r"too short to go from v_start = 0.0 m/s to v_end = 5.0 m/s"
    with pytest.raises(ParameterError, match=message):
        SCurve(0.99 * d, lim, v_end=5.0)
    with pytest.raises(ParameterError, match="too short"):
        SCurve(0.5 * min_distance(5.0, 0.0, lim), lim, v_start=5.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"v_start": 6.5}, r"v_start = 6.5 m/s exceeds the velocity limit 6.0"),
        ({"v_end": 7.0}, r"v_end = 7.0 m/s exceeds the velocity limit"),
        ({"v_start": -0.1}, r"v_start = -0.1 m/s: expected a finite speed >= 0"),
        ({"v_end": float("nan")}, r"v_end = nan"),
    ],
)
def test_bad_boundary_speeds_raise(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        SCurve(0.5, SCENARIO_LIMITS["9 G"], **kwargs)


@pytest.mark.parametrize("length", [0.0, -0.1, float("inf")])
def test_bad_length_raises(length):
    with pytest.raises(ParameterError, match="length must be"):
        SCurve(length, SCENARIO_LIMITS["9 G"])


@pytest.mark.parametrize("field", ["jerk", "acceleration", "velocity"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("inf"), float("nan")])
def test_bad_limits_raise(field, value):
    good = {"jerk": 5000.0, "acceleration": 41.2, "velocity": 4.0}
    with pytest.raises(ParameterError, match=f"{field} must be "):
        MotionLimits(**{**good, field: value})


def test_parameter_error_is_value_error_and_limits_replace():
    lim = SCENARIO_LIMITS["4.2 G"]
    with pytest.raises(ValueError):
        dataclasses.replace(lim, acceleration=-1.0)
    assert dataclasses.replace(lim, velocity=5.0).velocity == 5.0


def test_profile_is_read_only():
    curve = SCurve(0.3, SCENARIO_LIMITS["4.2 G"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        curve.length = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        curve.phase_durations[0] = 1.0


def test_non_finite_times_raise():
    curve = SCurve(0.3, SCENARIO_LIMITS["4.2 G"])
    with pytest.raises(ParameterError, match="non-finite"):
        curve.sample(np.array([0.0, np.nan]))
