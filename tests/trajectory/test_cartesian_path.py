"""Linear segments and back-to-back Cartesian paths."""

from __future__ import annotations

import numpy as np
import pytest

from t3kr.errors import ParameterError
from t3kr.trajectory import (
    CartesianPath,
    Dwell,
    LinearSegment,
    MotionLimits,
    PathEvent,
    min_distance,
    release_for_target,
)

LIMITS = MotionLimits(jerk=5000.0, acceleration=4.2 * 9.81, velocity=4.0)
HOME = np.array([0.0, 0.0, -0.85])
PICKS = [np.array([0.15, -0.1, -1.0]), np.array([-0.1, 0.15, -1.0]), np.array([0.0, -0.2, -1.0])]
TARGET = np.array([1.6, 0.0, -1.0])
TOL = 1e-12  # round-off tolerance [m], [m/s]


def pick_and_throw_path(limits: MotionLimits = LIMITS) -> CartesianPath:
    """Home -> (pick k, dwell, throw, brake) x 3 -> home, with pick/release events."""
    segments, events = [], []
    here = HOME
    for k, pick in enumerate(PICKS, start=1):
        throw = release_for_target(pick, TARGET, distance=0.25, elevation=np.radians(40.0), limits=limits)
        segments.append(LinearSegment(here, pick, limits))
        segments.append(Dwell(pick, 0.05))
        events.append(PathEvent(f"pick {k}", len(segments) - 1, "start"))
        segments.append(throw.segment(limits))
        events.append(PathEvent(f"release {k}", len(segments) - 1, "end"))
        brake = LinearSegment.stopping(throw.release_point, throw.release_velocity, limits)
        segments.append(brake)
        here = brake.end
    segments.append(LinearSegment(here, HOME, limits))
    return CartesianPath(segments, events)


def test_linear_segment_moves_along_the_line():
    seg = LinearSegment(HOME, PICKS[0], LIMITS, v_start=0.0, v_end=1.5)
    t = np.linspace(-0.1, seg.duration + 0.1, 2001)
    p, v, a = seg.sample(t)
    assert p.shape == v.shape == a.shape == (t.size, 3)
    u = seg.direction
    np.testing.assert_allclose(np.linalg.norm(u), 1.0, rtol=TOL)
    rel = p - HOME
    np.testing.assert_allclose(np.cross(rel, u), 0.0, atol=TOL)
    np.testing.assert_allclose(np.cross(v, u), 0.0, atol=TOL)
    np.testing.assert_allclose(np.cross(a, u), 0.0, atol=1e-9)
    np.testing.assert_array_equal(p[0], HOME)
    np.testing.assert_array_equal(p[-1], PICKS[0])
    np.testing.assert_allclose(v[-1], 1.5 * u, atol=TOL)
    np.testing.assert_allclose(seg.end_velocity, 1.5 * u, atol=TOL)


def test_linear_segment_rejects_bad_points():
    with pytest.raises(ParameterError, match="shape"):
        LinearSegment(np.zeros(2), np.ones(3), LIMITS)
    with pytest.raises(ParameterError, match="distinct points"):
        LinearSegment(HOME, HOME.copy(), LIMITS)
    with pytest.raises(ParameterError, match="finite"):
        LinearSegment(HOME, [0.0, np.nan, -1.0], LIMITS)


def test_stopping_segment_brakes_in_minimum_distance():
    vel = np.array([2.0, 1.0, 1.0])
    seg = LinearSegment.stopping(PICKS[0], vel, LIMITS, margin=0.01)
    np.testing.assert_allclose(seg.start_velocity, vel, atol=TOL)
    np.testing.assert_allclose(seg.length, min_distance(np.linalg.norm(vel), 0.0, LIMITS) + 0.01)
    assert seg.v_end == 0.0
    with pytest.raises(ParameterError, match="non-zero velocity"):
        LinearSegment.stopping(PICKS[0], np.zeros(3), LIMITS)


def test_event_times_are_segment_boundaries():
    path = pick_and_throw_path()
    bounds = np.concatenate([[0.0], np.cumsum([s.duration for s in path.segments])])
    times = path.event_times
    assert list(times) == ["pick 1", "release 1", "pick 2", "release 2", "pick 3", "release 3"]
    for ev in path.events:
        k = ev.segment
        assert times[ev.name] == pytest.approx(bounds[k] if ev.at == "start" else bounds[k + 1])
    assert np.all(np.diff(list(times.values())) > 0)
    np.testing.assert_allclose(path.duration, bounds[-1])


def test_sample_grid_is_uniform_and_covers_the_end():
    path = pick_and_throw_path()
    dt = 1e-3
    t, p, v, a, j = path.sample(dt)
    assert t[0] == 0.0
    np.testing.assert_allclose(np.diff(t), dt, rtol=1e-9)
    assert t[-1] >= path.duration - 1e-12 > t[-2]
    for arr in (p, v, a, j):
        assert arr.shape == (t.size, 3)
    np.testing.assert_array_equal(p[0], HOME)
    np.testing.assert_array_equal(p[-1], HOME)
    np.testing.assert_array_equal(v[-1], 0.0)


@pytest.mark.parametrize("accel_g", [4.2, 9.0])
def test_pick_and_throw_path_is_continuous_and_within_limits(accel_g):
    lim = MotionLimits(jerk=10000.0, acceleration=accel_g * 9.81, velocity=6.0)
    path = pick_and_throw_path(lim)
    dt = 2e-5
    t, p, v, a, j = path.sample(dt)
    speed = np.linalg.norm(v, axis=1)
    assert speed.max() <= lim.velocity * (1 + 1e-9)
    assert np.linalg.norm(a, axis=1).max() <= lim.acceleration * (1 + 1e-9)
    assert np.linalg.norm(j, axis=1).max() <= lim.jerk * (1 + 1e-9)
    # Continuity across segment boundaries: jumps are O(dt).
    slack = 1 + 1e-6
    assert np.linalg.norm(np.diff(p, axis=0), axis=1).max() <= lim.velocity * dt * slack
    assert np.linalg.norm(np.diff(v, axis=0), axis=1).max() <= lim.acceleration * dt * slack
    assert np.linalg.norm(np.diff(a, axis=0), axis=1).max() <= lim.jerk * dt * slack + 1e-6
    # The acceleration limit is reached by the throws.
    np.testing.assert_allclose(np.linalg.norm(a, axis=1).max(), lim.acceleration, rtol=0.01)


def test_states_at_events():
    path = pick_and_throw_path()
    times = path.event_times
    for k, pick in enumerate(PICKS, start=1):
        p, v, _, _ = path.states(np.array([times[f"pick {k}"]]))
        np.testing.assert_allclose(p[0], pick, atol=TOL)
        np.testing.assert_allclose(v[0], 0.0, atol=TOL)
        p, v, _, _ = path.states(np.array([times[f"release {k}"]]))
        assert np.linalg.norm(v[0]) > 1.0  # thrown at speed


def test_position_gap_raises():
    a = LinearSegment(HOME, PICKS[0], LIMITS)
    b = LinearSegment(PICKS[0] + [0.0, 0.0, 1e-3], PICKS[1], LIMITS)
    with pytest.raises(ParameterError, match=r"segments\[1\] starts at .* but segments\[0\] ends"):
        CartesianPath([a, b])


def test_velocity_jump_raises():
    throw = LinearSegment(HOME, PICKS[0], LIMITS, v_end=2.0)
    with pytest.raises(ParameterError, match=r"velocity jump of 2 m/s"):
        CartesianPath([throw, LinearSegment(PICKS[0], PICKS[1], LIMITS)])
    sideways = PICKS[0] + np.cross(throw.direction, [0.0, 0.0, 1.0]) * 0.3
    with pytest.raises(ParameterError, match=r"velocity jump"):
        CartesianPath([throw, LinearSegment(PICKS[0], sideways, LIMITS, v_start=2.0)])
    with pytest.raises(ParameterError, match=r"velocity jump"):
        CartesianPath([throw, Dwell(PICKS[0], 0.1)])


def test_bad_events_raise():
    seg = LinearSegment(HOME, PICKS[0], LIMITS)
    with pytest.raises(ParameterError, match="used more than once"):
        CartesianPath([seg], [PathEvent("pick 1", 0), PathEvent("pick 1", 0, "end")])
    with pytest.raises(ParameterError, match="refers to segment 3, but the path has 1"):
        CartesianPath([seg], [PathEvent("release 1", 3, "end")])
    with pytest.raises(ParameterError, match="'middle'"):
        PathEvent("x", 0, "middle")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="empty"):
        CartesianPath([])


def test_negative_event_index_counts_from_the_end():
    a = LinearSegment(HOME, PICKS[0], LIMITS)
    b = LinearSegment(PICKS[0], HOME, LIMITS)
    path = CartesianPath([a, b], [PathEvent("back home", -1, "end")])
    assert path.event_times["back home"] == pytest.approx(a.duration + b.duration)


@pytest.mark.parametrize("dt", [0.0, -1e-3, float("nan")])
def test_bad_dt_raises(dt):
    path = CartesianPath([LinearSegment(HOME, PICKS[0], LIMITS)])
    with pytest.raises(ParameterError, match="dt = "):
        path.sample(dt)


def test_dwell_holds_still():
    d = Dwell(PICKS[0], 0.1)
    p, v, a = d.sample(np.linspace(0.0, 0.2, 5))
    np.testing.assert_array_equal(p, np.tile(PICKS[0], (5, 1)))
    np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_array_equal(a, 0.0)
    with pytest.raises(ParameterError, match="duration = 0.0 s"):
        Dwell(PICKS[0], 0.0)
