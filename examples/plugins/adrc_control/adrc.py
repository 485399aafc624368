"""Linear active disturbance rejection control (ADRC): one extended-state observer per joint.

Each joint is seen as q̈ = f + b₀u, where the total disturbance f lumps everything but the
nominal input gain b₀ (inertia error, coupling, gravity, friction, payload). A third-order
extended-state observer (ESO) estimates (q, q̇, f) from the measured position alone, and the
control law cancels f̂ and closes a PD loop on the estimates (Gao's bandwidth
parameterisation: every gain follows from an observer bandwidth ω_o and a controller
bandwidth ω_c).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from t3kr.control import JointReference

from t3kr.errors import ParameterError, T3KRError

GainValue = float | np.ndarray
"""One float for every joint, or a per-joint read-only vector of shape (n,)."""


def _coerce(name: str, value: Any) -> GainValue:
    """Check one gain: a real, finite, strictly positive number or per-joint vector."""
    kind = getattr(np.asarray(value), "dtype", np.dtype(object)).kind
    if kind not in "fiu":  # bools, strings, None, objects: refused rather than read as 1.0 or NaN
        raise ParameterError(f"ADRC.{name} must be a real number or a per-joint vector, got {value!r}")
    arr = np.array(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size == 0):
        raise ParameterError(
            f"ADRC.{name} must be a scalar or a per-joint vector of shape (n,), got {value!r} of shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"ADRC.{name} must be finite, got {value!r}")
    if not np.all(arr > 0.0):
        raise ParameterError(f"ADRC.{name} must be > 0, got {value!r}")
    if arr.ndim == 0:
        return float(arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class AdrcGains:
    """Gains of linear ADRC; each a float or a per-joint vector of shape (n,).

    The defaults were picked by hand on a small grid (ω_o 150–2000, ω_c 40–250, b₀ 0.4–1.6)
    on the T3KR's Scenario 1 under the paper's conditions, for the tracking error at a torque
    noise about IRC's with Table 2's gains; ω_o/ω_c ≈ 7 keeps the observer well ahead of the loop.

    Attributes:
        omega_o: observer bandwidth ω_o [rad/s], > 0: the ESO's triple pole at −ω_o.
        omega_c: controller bandwidth ω_c [rad/s], > 0: k_p = ω_c² [1/s²], k_d = 2ω_c [1/s],
            the tracking error's double pole at −ω_c.
        b0: nominal input gain b₀ of q̈ = f + b₀u [rad/s² per N·m = 1/(kg·m²)], > 0;
            1/b₀ plays the part of the joint inertia.

    Raises:
        ParameterError: a gain is not real, not finite, not > 0, or the per-joint
            vectors differ in length; the message names the gain and the value.
    """

    omega_o: GainValue = 1000.0
    omega_c: GainValue = 150.0
    b0: GainValue = 0.8

    def __post_init__(self) -> None:
        sizes = {}
        for name in ("omega_o", "omega_c", "b0"):
            value = _coerce(name, getattr(self, name))
            object.__setattr__(self, name, value)
            if isinstance(value, np.ndarray):
                sizes[name] = value.shape[0]
        if len(set(sizes.values())) > 1:
            raise ParameterError(f"ADRC: per-joint gains have different lengths {sizes}")

    def check_joints(self, n: int) -> None:
        """Raise `ParameterError` if a per-joint gain does not have n entries."""
        for name in ("omega_o", "omega_c", "b0"):
            value = getattr(self, name)
            if isinstance(value, np.ndarray) and value.shape != (n,):
                raise ParameterError(f"ADRC.{name} has {value.shape[0]} entries for {n} joints")


def discrete_eso_gains(omega_o: GainValue, dt: float) -> tuple[GainValue, GainValue, GainValue]:
    """Correction gains (l₁, l₂, l₃) of the discrete ESO whose triple pole is β = e^(−ω_o·dt).

    For the current-estimator form of :func:`eso_matrices` the error dynamics
    (I − LC)Φ then have the characteristic polynomial (z − β)³: the exact image of the
    continuous observer's (s + ω_o)³. For ω_o·dt → 0, L → dt·(3ω_o, 3ω_o², ω_o³), i.e.
    the continuous gains of Gao's parameterisation applied over one period.

    Args:
        omega_o: observer bandwidth ω_o [rad/s], scalar or shape (n,).
        dt: control period [s].

    Returns:
        l₁ [-], l₂ [1/s], l₃ [1/s²], each shaped like omega_o.
    """
    beta = np.exp(-np.asarray(omega_o, dtype=float) * dt)
    return 1.0 - beta**3, 1.5 * (1.0 - beta) ** 2 * (1.0 + beta) / dt, (1.0 - beta) ** 3 / dt**2


def eso_matrices(gains: AdrcGains, dt: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-joint matrices of the discrete ESO ẑ(k) = A ẑ(k−1) + B u(k−1) + L y(k).

    The plant model q̈ = f + b₀u is discretised exactly under zero-order hold (u held and f
    constant over a period): Φ = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]], Γ = b₀(dt²/2, dt, 0).
    Each sample predicts z̄ = Φ ẑ(k−1) + Γ u(k−1), then corrects with the new measurement,
    ẑ(k) = z̄ + L (y(k) − z̄₁), so A = (I − LC)Φ, B = (I − LC)Γ.

    Args:
        gains: ADRC gains (ω_o and b₀ are used).
        dt: control period [s].
        n: number of joints.

    Returns:
        A, shape (3, 3, n); B [per N·m], shape (3, n); L, shape (3, n): joint j's matrices are
        A[:, :, j], B[:, j], L[:, j], for the state (q̂ [rad], q̂̇ [rad/s], f̂ [rad/s²]).
    """
    ones = np.ones(n)
    l1, l2, l3 = (ones * value for value in discrete_eso_gains(gains.omega_o, dt))
    b0 = ones * gains.b0
    phi = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    gamma = np.array([dt * dt / 2.0, dt, 0.0])[:, None] * b0
    correct = np.zeros((3, 3, n))  # I − L C per joint
    correct[0, 0], correct[1, 1], correct[2, 2] = 1.0 - l1, 1.0, 1.0
    correct[1, 0], correct[2, 0] = -l2, -l3
    a = np.einsum("ikj,kl->ilj", correct, phi)
    b = np.einsum("ikj,kj->ij", correct, gamma)
    return a, b, np.stack([l1, l2, l3])


class ADRC:
    """Linear ADRC per joint: u = (k_p(q_d − q̂) + k_d(q̇_d − q̂̇) + q̈_d − f̂)/b₀.

    The extended-state observer (order 3 per joint) estimates q̂, q̂̇ and the total
    disturbance f̂ in q̈ = f + b₀u from the measured position q only: the measured rate is a
    difference of noisy positions and is not used. Gains follow Gao's bandwidth
    parameterisation: continuous observer gains (3ω_o, 3ω_o², ω_o³), k_p = ω_c², k_d = 2ω_c.

    Discretisation: the plant model is discretised exactly under zero-order hold (the torque
    is held over each period by the drive, f is taken constant over it), and the observer is
    the current-estimator form on that model with its triple pole placed at e^(−ω_o·dt), the
    exact image of −ω_o (see :func:`discrete_eso_gains`). Why: the estimate error then decays
    like the continuous ESO's sampled at dt for every ω_o·dt > 0 (no stability condition on
    ω_o, unlike an explicit Euler step of the continuous ESO, which needs roughly ω_o·dt < 1),
    and u(k) uses y(k) itself, with no one-sample lag of the estimate.

    The input term of the observer is the torque the plant received (``observe_applied``,
    after saturation, delay or drive lag) when the simulator reports it, else the computed u.

    Search bounds (``GAIN_SPACE``, log-uniform) and why, set against IRC's so that no
    controller gets a wider search in torque units: ADRC's feedback is a PD on the estimates
    with stiffness ω_c²/b₀ [N·m/rad] and damping 2ω_c/b₀ [N·m·s/rad]; IRC's is about
    (K_s + 1)λ/α and (K_s + 1)/α, which the tuner searches in FF-RISE's torque-equivalent bounds
    (IRC's ``SEARCH_COORDINATES``).

    | gain | unit | low | high | why |
    |---|---|---|---|---|
    | ω_o (omega_o) | rad/s | 10 | 3000 | as λ's bounds; 3000 rad/s ≈ π/dt at 1 kHz (Nyquist) |
    | ω_c (omega_c) | rad/s | 1 | 1000 | ω_c ≤ ω_o by a factor 3–10 in use; 1000 rad/s = 1/dt |
    | b₀ (b0) | 1/(kg·m²) | 0.1 | 10 | α's bounds (b₀ plays α's part): 1/b₀ spans M ×/÷ 4 |

    So the stiffness ω_c²/b₀ spans 0.1–1e7 N·m/rad and the damping 2ω_c/b₀ 0.2–2e4 N·m·s/rad,
    against IRC's and FF-RISE's 20–3e6 and 2–1e3: a decade wider at each end, since ADRC's b₀
    and ω_c are searched independently.

    Args:
        model: the task's dynamics model, or None: ignored (ADRC is model-free); accepted so
            that every controller is built the same way.
        omega_o: observer bandwidth ω_o [rad/s], > 0, scalar or shape (n,).
        omega_c: controller bandwidth ω_c [rad/s], > 0, scalar or shape (n,).
        b0: nominal input gain b₀ [1/(kg·m²)], > 0, scalar or shape (n,).

    Raises:
        ParameterError: a gain is not real, not finite or not > 0 (names the gain and value).
    """

    name: ClassVar[str] = "ADRC"
    GAIN_SPACE: ClassVar[dict[str, tuple[float, float]]] = {
        "omega_o": (10.0, 3000.0),
        "omega_c": (1.0, 1000.0),
        "b0": (0.1, 10.0),
    }

    def __init__(
        self,
        model: Any = None,
        *,
        omega_o: GainValue = AdrcGains.omega_o,
        omega_c: GainValue = AdrcGains.omega_c,
        b0: GainValue = AdrcGains.b0,
    ) -> None:
        self.model = model
        self.gains = AdrcGains(omega_o=omega_o, omega_c=omega_c, b0=b0)
        self._n_samples = 0
        self._next_k = -1
        self._shape: tuple[int, ...] = ()

    def reset(self, reference: JointReference) -> None:
        """Clear the observer and precompute the step's matrices for this reference.

        Args:
            reference: desired motion; its period dt is the control period.

        Raises:
            ParameterError: reference is not a JointReference, or a per-joint gain
                does not have n entries.
        """
        if not isinstance(reference, JointReference):
            raise ParameterError(f"reset() needs a JointReference, got {type(reference).__name__}")
        n, dt = reference.n, reference.dt
        self.gains.check_joints(n)
        ones = np.ones(n)
        omega_c, b0 = ones * self.gains.omega_c, ones * self.gains.b0
        kp, kd = omega_c**2, 2.0 * omega_c
        a, b, ell = eso_matrices(self.gains, dt, n)
        # The control's dependence on the estimate: u = c(k) − K ẑ(k), K = (k_p, k_d, 1)/b₀ per
        # joint; c(k) = (k_p q_d + k_d q̇_d + q̈_d)/b₀ depends on the reference only.
        gain = np.stack([kp, kd, ones]) / b0
        self._c = (kp * reference.q + kd * reference.qd + reference.qdd) / b0
        self._k0 = gain[:2].copy()
        # One product per step: the buffer (ẑ₁, ẑ₂, ẑ₃, u, y) of 5n entries, component-major, maps
        # to (ẑ(k), −Kẑ(k)); every block is diagonal over the joints (dense: n is small).
        coef = np.zeros((4, 5, n))
        coef[:3, :3], coef[:3, 3], coef[:3, 4] = a, b, ell
        coef[3] = -np.einsum("ij,ilj->lj", gain, coef[:3])
        self._step_matrix = np.einsum("ilj,jm->ijlm", coef, np.eye(n)).reshape(4 * n, 5 * n)
        self._buffer = np.zeros(5 * n)
        self._work = np.empty(4 * n)
        self._qd_d = reference.qd
        self._n, self._n_samples, self._shape = n, reference.t.shape[0], (n,)
        self._next_k = -1  # the first step may be any sample k0

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torque for sample k.

        Args:
            k: sample index into the reference rows (consecutive after ``reset``).
            q: measured joint positions [rad], shape (n,).
            qd: measured joint velocities [rad/s], shape (n,): not used (see the class).

        Returns:
            Joint torque u(k) [N·m], shape (n,), a new array.

        Raises:
            T3KRError: step before reset.
            ParameterError: k not the next sample, or q of the wrong shape.
        """
        if k != self._next_k or k >= self._n_samples:
            self._check_index(k)
        if q.shape != self._shape:
            raise ParameterError(f"ADRC: q must have shape {self._shape}, got {q.shape}")
        n, buffer = self._n, self._buffer
        if self._next_k < 0:
            # Start at the measured position, the reference's rate (the run starts on it) and f̂ = 0.
            rate = self._qd_d[k]
            buffer[:n], buffer[n : 2 * n], buffer[2 * n : 3 * n] = q, rate, 0.0
            u = self._c[k] - self._k0[0] * q - self._k0[1] * rate
        else:
            buffer[4 * n :] = q
            np.matmul(self._step_matrix, buffer, out=self._work)
            buffer[: 3 * n] = self._work[: 3 * n]
            u = self._work[3 * n :] + self._c[k]
        self._next_k = k + 1
        buffer[3 * n : 4 * n] = u
        return u

    def observe_applied(self, tau: np.ndarray) -> None:
        """Learn the torque the plant actually received over the last period [N·m], shape (n,).

        The next prediction of the observer uses it instead of the computed u (they differ
        under saturation, delay or drive lag).
        """
        self._buffer[3 * self._n : 4 * self._n] = tau

    @property
    def estimate(self) -> np.ndarray:
        """The latest estimate, shape (3, n): rows q̂ [rad], q̂̇ [rad/s], f̂ [rad/s²] (a copy)."""
        if self._next_k < 0:
            raise T3KRError("ADRC: no estimate before the first step()")
        return self._buffer[: 3 * self._n].reshape(3, self._n).copy()

    def _check_index(self, k: int) -> None:
        if self._n_samples == 0:
            raise T3KRError("ADRC: call reset(reference) before step()")
        if not 0 <= k < self._n_samples:
            raise ParameterError(f"ADRC: sample index k = {k} is outside the reference (0 <= k < {self._n_samples})")
        if self._next_k != -1:
            raise ParameterError(
                f"ADRC: step(k={k}) after step(k={self._next_k - 1}); steps must be consecutive "
                "(call reset() to start again)"
            )
