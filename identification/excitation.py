"""Design of an exciting trajectory: a Fourier motion that makes the regressor well conditioned.

The design variables are the free Fourier coefficients of `FourierTrajectory` (harmonics
2..H of each plate coordinate). Every candidate is first made feasible, then scored:

1. each coordinate's coefficients are scaled so that its excursion about the box centre
   fills the box exactly (the workspace is a box in X, `ExcitationLimits`);
2. all four are then scaled down by one common factor if the plate's speed or
   acceleration, or ψ's rate or acceleration, exceed their limits;
3. the score is log cond(W diag|θ₀|) along one period, the relative condition number
   of `conditioning` with the nominal model's θ₀ (it keeps every parameter's torque
   contribution, I_ψ's too, large against the others), plus a penalty if the nominal model's peak joint torque exceeds
   the torque limit; a candidate that leaves a chain's reach scores +inf.

The search is a seeded random multistart followed by a (1+1) evolution strategy with
the 1/5 success rule (Rechenberg): derivative-free, since cond(W) is not smooth, and a
few thousand regressor evaluations, which `CartesianToJoint` makes cheap.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError, T3KRError
from t3kr.model.codourey import THETA_NAMES, CodoureyModel
from t3kr.model.parameters import STANDARD_GRAVITY_G

from .conditioning import DEFAULT_MAX_CONDITION, check_conditioning, condition_number
from .fourier import FourierTrajectory, complete_coefficients
from .joint_motion import CartesianToJoint, JointMotion


@dataclass(frozen=True)
class ExcitationLimits:
    """Where and how fast the excitation may move the plate [ours].

    The box is the workspace region used throughout the toolkit's studies; the speed
    and acceleration limits are those of the Scenario 1 task (3 m/s, 4.2 G) with some
    margin; the torque limit is the peak torque that task already asks of the drives
    at gear ratio 1 (the 28.9 N·m motor limit is far below it, docs/design.md#gear-ratio).

    Attributes:
        centre: centre of the box and mean pose of the motion [m, m, m, rad], shape (4,).
        half_range: half-widths of the box [m, m, m, rad], shape (4,): |x|, |y| ≤ 0.2 m,
            z in [−1.1, −0.75] m, |ψ| ≤ 0.3 rad by default.
        max_speed: largest TCP speed |ṗ| [m/s].
        max_acceleration: largest TCP acceleration |p̈| [m/s²].
        max_psi_rate: largest |ψ̇| [rad/s].
        max_psi_acceleration: largest |ψ̈| [rad/s²].
        max_torque: largest joint torque of the nominal model along the motion [N·m].
    """

    centre: tuple[float, float, float, float] = (0.0, 0.0, -0.925, 0.0)
    half_range: tuple[float, float, float, float] = (0.2, 0.2, 0.175, 0.3)
    max_speed: float = 2.5
    max_acceleration: float = 4.0 * STANDARD_GRAVITY_G
    max_psi_rate: float = 6.0
    max_psi_acceleration: float = 150.0
    max_torque: float = 150.0

    def __post_init__(self) -> None:
        if len(self.centre) != 4 or not all(math.isfinite(v) for v in self.centre):
            raise ParameterError(f"ExcitationLimits.centre must be 4 finite values, got {self.centre!r}")
        if len(self.half_range) != 4 or not all(math.isfinite(v) and v >= 0 for v in self.half_range):
            raise ParameterError(f"ExcitationLimits.half_range must be 4 values >= 0, got {self.half_range!r}")
        for name in ("max_speed", "max_acceleration", "max_psi_rate", "max_psi_acceleration", "max_torque"):
            checks.positive(f"ExcitationLimits.{name}", getattr(self, name))


@dataclass(frozen=True, eq=False)
class MotionCheck:
    """Peaks of a candidate motion against the limits.

    Attributes:
        excursion: largest |X_c − centre_c| per coordinate [m, m, m, rad], shape (4,).
        speed: largest TCP speed [m/s].
        acceleration: largest TCP acceleration [m/s²].
        psi_rate: largest |ψ̇| [rad/s].
        psi_acceleration: largest |ψ̈| [rad/s²].
        torque: largest |τ_i| of the nominal model [N·m].
    """

    excursion: np.ndarray
    speed: float
    acceleration: float
    psi_rate: float
    psi_acceleration: float
    torque: float

    def violations(self, limits: ExcitationLimits, rtol: float = 1e-6) -> list[str]:
        """The limits exceeded (by more than `rtol` relative), as readable strings."""
        found = []
        for c, name in enumerate("xyzψ"):
            if self.excursion[c] > limits.half_range[c] * (1 + rtol) + 1e-12:
                found.append(f"|{name} − {limits.centre[c]}| = {self.excursion[c]:.4g} > {limits.half_range[c]}")
        for value, bound, name in (
            (self.speed, limits.max_speed, "speed [m/s]"),
            (self.acceleration, limits.max_acceleration, "acceleration [m/s²]"),
            (self.psi_rate, limits.max_psi_rate, "|ψ̇| [rad/s]"),
            (self.psi_acceleration, limits.max_psi_acceleration, "|ψ̈| [rad/s²]"),
            (self.torque, limits.max_torque, "torque [N·m]"),
        ):
            if value > bound * (1 + rtol):
                found.append(f"{name} {value:.4g} > {bound:.4g}")
        return found


@dataclass(frozen=True, eq=False)
class ExcitationDesign:
    """A designed excitation and how good it is.

    Attributes:
        trajectory: the plate motion (one period; repeat it for more data).
        condition: condition number of the observation matrix along one period,
            sampled every `sample_period`, columns scaled by the nominal θ (relative,
            the design criterion).
        condition_equilibrated: the same with unit-norm columns (the check's number).
        check: its peaks against the limits (all within them).
        limits: the limits it was designed for.
        sample_period: sampling of the period used for the condition number [s].
        evaluations: candidate trajectories scored.
        history: best log10 condition number after each evaluation, shape (evaluations,).
    """

    trajectory: FourierTrajectory
    condition: float
    condition_equilibrated: float
    check: MotionCheck
    limits: ExcitationLimits
    sample_period: float
    evaluations: int
    history: np.ndarray = field(repr=False)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "trajectory": self.trajectory.as_dict(),
            "condition_number": self.condition,
            "condition_number_equilibrated": self.condition_equilibrated,
            "peak_excursion": self.check.excursion.tolist(),
            "peak_speed_m_s": self.check.speed,
            "peak_acceleration_m_s2": self.check.acceleration,
            "peak_psi_rate_rad_s": self.check.psi_rate,
            "peak_psi_acceleration_rad_s2": self.check.psi_acceleration,
            "peak_torque_nm": self.check.torque,
            "evaluations": self.evaluations,
        }


def check_motion(
    trajectory: FourierTrajectory,
    mapper: CartesianToJoint,
    limits: ExcitationLimits,
    sample_period: float,
) -> tuple[MotionCheck, JointMotion]:
    """Peaks of `trajectory` over one period against `limits`, and its joint motion.

    Raises:
        WorkspaceError: a sample is out of reach of a chain.
    """
    _, pose, rate, acceleration = trajectory.sample(sample_period)
    motion = mapper(pose, rate, acceleration)
    torque = np.einsum("nij,j->ni", motion.regressor, mapper.model.theta)
    check = MotionCheck(
        excursion=np.abs(pose - np.asarray(limits.centre)).max(axis=0),
        speed=float(np.linalg.norm(rate[:, :3], axis=1).max()),
        acceleration=float(np.linalg.norm(acceleration[:, :3], axis=1).max()),
        psi_rate=float(np.abs(rate[:, 3]).max()),
        psi_acceleration=float(np.abs(acceleration[:, 3]).max()),
        torque=float(np.abs(torque).max()),
    )
    return check, motion


def excitation_condition(
    trajectory: FourierTrajectory, mapper: CartesianToJoint, sample_period: float, relative: bool = True
) -> float:
    """Condition number of the observation matrix along one period of `trajectory`.

    Args:
        trajectory: the motion.
        mapper: maps it to the regressor (its model's θ is the nominal θ₀).
        sample_period: sampling of the period [s].
        relative: scale the columns by |θ₀| (True) or to unit norm (False).
    """
    _, pose, rate, acceleration = trajectory.sample(sample_period)
    scale = mapper.model.theta if relative else None
    return condition_number(mapper(pose, rate, acceleration).observation_matrix(), scale)


def _feasible(free: np.ndarray, limits: ExcitationLimits, period: float, probe: np.ndarray) -> FourierTrajectory:
    """Scale a candidate so that it fills the box and keeps to the rate limits."""
    trajectory = FourierTrajectory(np.asarray(limits.centre), complete_coefficients(free), period)
    pose, rate, acceleration = trajectory.evaluate(probe)
    excursion = np.abs(pose - trajectory.mean).max(axis=0)
    half_range = np.asarray(limits.half_range)
    factors = np.where(excursion > 1e-12, half_range / np.maximum(excursion, 1e-12), 0.0)
    rate, acceleration = rate * factors, acceleration * factors
    common = min(
        1.0,
        limits.max_speed / max(np.linalg.norm(rate[:, :3], axis=1).max(), 1e-12),
        limits.max_acceleration / max(np.linalg.norm(acceleration[:, :3], axis=1).max(), 1e-12),
        limits.max_psi_rate / max(np.abs(rate[:, 3]).max(), 1e-12),
        limits.max_psi_acceleration / max(np.abs(acceleration[:, 3]).max(), 1e-12),
    )
    # A hair inside the limits, so that the check on the finer grid passes.
    return trajectory.scaled(factors * common * (1.0 - 1e-6))


def design_excitation(
    model: CodoureyModel,
    limits: ExcitationLimits | None = None,
    *,
    period: float = 1.0,
    harmonics: int = 5,
    sample_period: float = 0.01,
    starts: int = 24,
    iterations: int = 250,
    rng: np.random.Generator | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
    progress: Callable[[int, float], None] | None = None,
) -> ExcitationDesign:
    """Find Fourier coefficients that minimise cond(W) within the limits (module docstring).

    Args:
        model: the nominal Codourey model (its geometry, regressor, and θ for the torques).
        limits: workspace box and rate limits (defaults if None).
        period: period T of the motion [s]; the fundamental is 1/T Hz.
        harmonics: H >= 2 harmonics; the highest frequency is H/T Hz.
        sample_period: sampling of the period for the condition number and the checks [s]
            (must divide the period).
        starts: random candidates scored before the local search.
        iterations: (1+1)-ES steps of the local search.
        rng: random generator (seeded by the caller); `default_rng(0)` if None.
        max_condition: the design fails if its (relative) condition number stays above this.
        progress: called as progress(evaluation, best_condition) after each evaluation.

    Raises:
        IllConditionedError: the best motion found is rank deficient or worse than
            `max_condition` (e.g. a box with zero range in ψ leaves I_ψ undetermined).
        ParameterError: bad settings.
    """
    limits = limits or ExcitationLimits()
    if not (isinstance(harmonics, int) and harmonics >= 2):
        raise ParameterError(f"harmonics must be an integer >= 2, got {harmonics!r}")
    if not (isinstance(starts, int) and starts >= 1 and isinstance(iterations, int) and iterations >= 0):
        raise ParameterError(f"starts must be >= 1 and iterations >= 0, got {starts!r}, {iterations!r}")
    rng = np.random.default_rng(0) if rng is None else rng
    mapper = CartesianToJoint(model)
    probe, *_ = FourierTrajectory(
        np.asarray(limits.centre), complete_coefficients(np.zeros((4, 2, harmonics - 1))), period
    ).sample(sample_period)
    decay = 1.0 / np.arange(2, harmonics + 1)
    history: list[float] = []
    best: tuple[float, np.ndarray] = (math.inf, np.zeros((4, 2, harmonics - 1)))

    def score(free: np.ndarray) -> float:
        trajectory = _feasible(free, limits, period, probe)
        try:
            check, motion = check_motion(trajectory, mapper, limits, sample_period)
        except T3KRError:
            return math.inf
        value = math.log10(max(condition_number(motion.observation_matrix(), model.theta), 1.0))
        if not math.isfinite(value):
            value = 1e6
        return value + 10.0 * max(0.0, check.torque / limits.max_torque - 1.0)

    def record(value: float, free: np.ndarray) -> None:
        nonlocal best
        if value < best[0]:
            best = (value, free)
        history.append(best[0])
        if progress is not None:
            progress(len(history), 10.0 ** best[0])

    for _ in range(starts):
        free = rng.normal(size=(4, 2, harmonics - 1)) * decay
        record(score(free), free)
    step, current, current_value = 0.3, best[1], best[0]
    for _ in range(iterations):
        candidate = current + step * rng.normal(size=current.shape) * decay * np.abs(current).max()
        value = score(candidate)
        record(value, candidate)
        if value < current_value:
            current, current_value = candidate, value
            step *= 1.5
        else:
            step *= 1.5 ** (-0.25)
    trajectory = _feasible(best[1], limits, period, probe)
    check, motion = check_motion(trajectory, mapper, limits, sample_period)
    observation = motion.observation_matrix()
    result = check_conditioning(observation, THETA_NAMES, max_condition, context="excitation design", scale=model.theta)
    violations = check.violations(limits)
    if violations:
        raise ParameterError(
            "no excitation within the limits was found (best candidate: " + "; ".join(violations) + ")"
        )
    return ExcitationDesign(
        trajectory=trajectory,
        condition=result.condition,
        condition_equilibrated=condition_number(observation),
        check=check,
        limits=limits,
        sample_period=sample_period,
        evaluations=len(history),
        history=np.asarray(history),
    )
