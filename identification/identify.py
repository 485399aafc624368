"""`identify`: the whole identification of the simulated T3KR, written to a folder.

1. Design an exciting Fourier trajectory inside the workspace box and the rate limits
   (`design_excitation`), with the nominal model (25% inertia error).
2. Run the plant along a few periods of it under computed torque on the nominal model,
   with encoder noise; hold it at nine static postures.
3. Process the data (`process`: zero-phase filtering, central differences, parallel
   filtering and decimation) and identify θ in two steps: gravity from the postures,
   inertia from the motion (`sequential_least_squares`), with standard deviations.
4. Validate on the pick-and-throw path of Scenario 1 without objects: torque prediction
   error per joint of the identified model, of the nominal models (Codourey and
   Pinocchio, 25% off), of Codourey with the physical θ, and of the plant's own model.
5. Estimate the plate's payload by RLS along the pick-and-throw task with its objects,
   from the identified model alone, and with the empty-plate residual of step 4's run
   subtracted (the task repeats, so does the model's error).

Written to the output folder: `parameters.json`, `validation.png`, `payload.png`,
`report.md`.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from t3kr import checks
from t3kr.engine.friction import JointFriction
from t3kr.experiments.simulation import DEFAULT_NOISE_STD
from t3kr.model.codourey import THETA_NAMES, CodoureyModel, codourey_theta
from t3kr.model.parameters import RobotParameters
from t3kr.model.robot import T3KR
from t3kr.trajectory.pick_and_throw import plan_pick_and_throw, sample_reference, scenario_task

from .conditioning import condition_number
from .excitation import ExcitationLimits, design_excitation
from .experiment import NOMINAL_INERTIA_ERROR, excitation_reference, nominal_model, run_experiment
from .figures import plot_payload, plot_validation
from .least_squares import LeastSquaresEstimate
from .payload import PAYLOAD_PROCESSING, estimate_payload
from .processing import ProcessingSettings, process
from .report import write_report
from .result import PARAMETERS_FILE, IdentificationResult
from .sequential import sequential_least_squares
from .static import posture_grid, static_experiment
from .validation import validate

STATIC_PARAMETERS = ("k_arm", "m_g")
"""The parameters that act at rest, identified from the static postures."""

FRICTION_NAMES = tuple(f"F_c{j}" for j in range(1, 5)) + tuple(f"b_{j}" for j in range(1, 5))
"""Friction columns of the regressor: Coulomb [N·m] then viscous [N·m·s/rad], per actuator."""


@dataclass(frozen=True)
class IdentificationSettings:
    """How `identify` runs (the defaults fit the 60 s budget of a 2-core machine).

    Attributes:
        period: period of the excitation [s].
        harmonics: harmonics of the excitation.
        periods: periods of the excitation recorded.
        design_starts: random candidates of the excitation design.
        design_iterations: local-search steps of the excitation design.
        design_seed: seed of the design's search (fixed, so that noise seeds share it).
        limits: workspace box and rate limits of the excitation.
        control_rate: controller rate [Hz].
        plant_step: largest RK4 step of the plant [s].
        torque_noise_std: torque sensor noise [N·m] (the simulated drives are exact).
        static_hold: time at each static posture [s].
        processing: data chain of the identification and validation data.
        payload_processing: data chain of the payload estimate (short, for online use).
        payload_memory: memory of the payload RLS on the identified model alone [s]: long
            enough to average the model's error over the motion.
        payload_memory_repeated: memory of the RLS once the empty-run residual is removed [s]:
            short, since only noise is left to average.
        payload_model_error: ε of `estimate_payload` (model error / inertial torque).
        scenario: pick-and-throw scenario of the validation and payload runs (1 or 2).
        pinocchio_models: also validate the Pinocchio models (nominal and exact); they
            take a few seconds (one reduced-dynamics evaluation per sample).
    """

    period: float = 1.0
    harmonics: int = 5
    periods: int = 5
    design_starts: int = 24
    design_iterations: int = 250
    design_seed: int = 0
    limits: ExcitationLimits = field(default_factory=ExcitationLimits)
    control_rate: float = 1000.0
    plant_step: float = 5e-4
    torque_noise_std: float = 0.0
    static_hold: float = 0.2
    processing: ProcessingSettings = field(default_factory=ProcessingSettings)
    payload_processing: ProcessingSettings = field(default_factory=lambda: PAYLOAD_PROCESSING)
    payload_memory: float = 0.05
    payload_memory_repeated: float = 0.02
    payload_model_error: float = 0.005
    scenario: int = 1
    pinocchio_models: bool = True

    def __post_init__(self) -> None:
        checks.integer("IdentificationSettings.periods", self.periods, low=1)
        checks.positive("IdentificationSettings.control_rate", self.control_rate, "Hz")
        checks.choice("IdentificationSettings.scenario", self.scenario, (1, 2))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready description."""
        out = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            out[name] = value.__dict__.copy() if hasattr(value, "__dataclass_fields__") else value
        return out


def run_identification(
    *,
    seed: int = 0,
    noise_std: float = DEFAULT_NOISE_STD,
    params: RobotParameters | None = None,
    settings: IdentificationSettings | None = None,
    progress: Callable[..., Any] | None = None,
    friction: JointFriction | None = None,
    quantum: float = 0.0,
) -> IdentificationResult:
    """Steps 1–5 of the module docstring, without writing anything.

    With a plant that has friction, the motion step's regressor gains a Coulomb and a
    viscous column per actuator (`FRICTION_NAMES`, same smoothing as the plant's); the
    estimates and the plant's true values are in `result.conditions["friction"]`. The
    gearbox's load-dependent loss and the Stribeck term are not in the regressor: the
    Coulomb estimate absorbs their mean.

    Args:
        seed: seed of the measurement noise (the excitation design has its own).
        noise_std: encoder noise [rad].
        params: the robot (the default T3KR if None).
        settings: how to run (defaults if None).
        progress: a tqdm-like factory `progress(total=..., desc=...)`, or None.
        friction: the plant's joint friction (frictionless if None).
        quantum: encoder resolution at the joint [rad] (0: none).
    """
    started = time.perf_counter()
    friction = None if friction is None or friction.is_zero else friction
    effects: dict[str, Any] = dict(friction=friction, quantum=quantum)
    params = params or RobotParameters()
    settings = settings or IdentificationSettings()
    dt = 1.0 / settings.control_rate
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4)]
    bar = progress(total=6, desc="identify") if progress else None

    def step() -> None:
        if bar is not None:
            bar.update(1)

    nominal = nominal_model(params, NOMINAL_INERTIA_ERROR)
    design = design_excitation(
        nominal,
        settings.limits,
        period=settings.period,
        harmonics=settings.harmonics,
        starts=settings.design_starts,
        iterations=settings.design_iterations,
        rng=np.random.default_rng(settings.design_seed),
    )
    step()
    reference, pose = excitation_reference(design.trajectory, nominal, dt, settings.periods)
    experiment: dict[str, Any] = dict(
        noise_std=noise_std, torque_noise_std=settings.torque_noise_std, plant_step=settings.plant_step, **effects
    )
    _, measured = run_experiment(params, reference, cartesian_reference=pose, rng=streams[0], **experiment)
    step()
    static = static_experiment(
        params,
        nominal,
        posture_grid(settings.limits),
        hold=settings.static_hold,
        dt=dt,
        noise_std=noise_std,
        torque_noise_std=settings.torque_noise_std,
        rng=streams[1],
        **effects,
    )
    smoothing = None if friction is None else friction.smoothing_velocity
    data = process(measured, nominal, settings.processing, friction_smoothing=smoothing)
    static_rows = static.observation
    names: tuple[str, ...] = THETA_NAMES
    scale = nominal.theta
    if friction is not None:  # friction does not act at rest: zero columns in the static block
        static_rows = np.hstack([static_rows, np.zeros((static_rows.shape[0], len(FRICTION_NAMES)))])
        names, scale = THETA_NAMES + FRICTION_NAMES, np.concatenate([nominal.theta, np.ones(len(FRICTION_NAMES))])
    estimate = sequential_least_squares(
        (static_rows, static.torque_vector),
        (data.observation, data.torque_vector),
        names,
        STATIC_PARAMETERS,
        scale=scale,
    )
    theta, theta_std = estimate.theta[:5], estimate.std[:5]
    step()

    robot = T3KR(params)
    plan = plan_pick_and_throw(scenario_task(settings.scenario))
    task = sample_reference(robot, plan, dt)
    _, empty = run_experiment(params, task.joints, cartesian_reference=task.pose, rng=streams[2], **experiment)
    models: dict[str, Any] = {
        "identified": CodoureyModel(params, theta=theta),
        "nominal Codourey (25% off)": nominal,
    }
    if settings.pinocchio_models:
        models["nominal Pinocchio (25% off)"] = T3KR(params.with_inertia_error(NOMINAL_INERTIA_ERROR))
    models["Codourey, physical θ"] = CodoureyModel(params)
    if settings.pinocchio_models:
        models["plant's own model"] = robot
    validation = validate(empty, models, settings.processing)
    step()

    _, carrying = run_experiment(
        params,
        task.joints,
        cartesian_reference=task.pose,
        rng=streams[3],
        payload_schedule=plan.payload_schedule(),
        **experiment,
    )
    payload_data = process(carrying, nominal, settings.payload_processing)
    payload = estimate_payload(
        payload_data, theta, memory=settings.payload_memory, model_error=settings.payload_model_error
    )
    payload_repeated = estimate_payload(
        payload_data,
        theta,
        memory=settings.payload_memory_repeated,
        model_error=settings.payload_model_error,
        baseline=process(empty, nominal, settings.payload_processing),
    )
    step()
    condition = {
        "design_relative": design.condition,
        "design_equilibrated": design.condition_equilibrated,
        "data_relative": condition_number(data.observation, scale),
        "data_equilibrated": condition_number(data.observation),
    }
    result = IdentificationResult(
        theta=theta.copy(),
        std=theta_std.copy(),
        true_theta=codourey_theta(params),
        nominal_theta=nominal.theta.copy(),
        estimate=estimate,
        design=design,
        condition=condition,
        validation=validation,
        payload=payload,
        payload_repeated=payload_repeated,
        params=params,
        conditions={
            "seed": int(seed),
            "noise_std_rad": float(noise_std),
            "nominal_inertia_error": NOMINAL_INERTIA_ERROR,
            "controller": "computed-torque on the nominal Codourey model",
            "excitation_duration_s": float(reference.t[-1]),
            "static_postures": int(static.poses.shape[0]),
            "identification_samples": int(data.t.shape[0]),
            "validation": f"pick-and-throw path of Scenario {settings.scenario}, no objects",
            "payload_task": f"pick-and-throw of Scenario {settings.scenario}, objects {list(plan.task.masses)} kg",
            "payload_events": [[float(t), float(m)] for t, m in plan.payload_schedule()],
            "settings": settings.as_dict(),
            "friction": _friction_summary(friction, estimate),
            "gear_ratio": float(params.drive.gear_ratio),
            "encoder_quantum_rad": float(quantum),
        },
        timing_s=time.perf_counter() - started,
    )
    if bar is not None:
        bar.update(1)
        bar.close()
    return result


def _friction_summary(friction: JointFriction | None, estimate: LeastSquaresEstimate) -> dict[str, Any] | str:
    """Identified Coulomb and viscous friction per joint against the plant's."""
    if friction is None:
        return "none: the plant has no friction, so no friction parameters are identified"
    values, std = estimate.theta[5:], estimate.std[5:]
    return {
        "names": list(FRICTION_NAMES),
        "estimate": values.tolist(),
        "std": std.tolist(),
        "true": [friction.coulomb] * 4 + [friction.viscous] * 4,
        "smoothing_velocity": friction.smoothing_velocity,
        "not_in_regressor": {
            "stribeck_nm": friction.stribeck,
            "gear_efficiency": friction.efficiency,
            "passive_viscous": friction.passive_viscous,
        },
    }


def identify(
    out: Path,
    *,
    seed: int = 0,
    noise_std: float = DEFAULT_NOISE_STD,
    overwrite: bool = False,
    progress: Callable[..., Any] | None = None,
    params: RobotParameters | None = None,
    settings: IdentificationSettings | None = None,
    friction: JointFriction | None = None,
    quantum: float = 0.0,
) -> IdentificationResult:
    """Identify the simulated T3KR and write `parameters.json`, the figures and `report.md`.

    Args:
        out: output folder (created; must be empty unless `overwrite`).
        seed: seed of the measurement noise.
        noise_std: encoder noise [rad].
        overwrite: allow writing into a non-empty folder.
        progress: a tqdm-like factory `progress(total=..., desc=...)`, or None.
        params: the robot (the default T3KR if None).
        settings: how to run (defaults if None).
        friction: the plant's joint friction (frictionless if None); identified if given.
        quantum: encoder resolution at the joint [rad] (0: none).

    Returns:
        The result; `CodoureyModel(params, theta=result.theta)` is the identified model.

    Raises:
        OutputExistsError: `out` is a non-empty folder and `overwrite` is False (see
            `t3kr.experiments.records.ResultFolder`: written aside, moved into place whole).
        IllConditionedError: the excitation or the data do not determine θ.
    """
    from t3kr.experiments.records import ResultFolder

    started = time.perf_counter()
    settings = settings or IdentificationSettings()
    folder = ResultFolder(
        out,
        tool="t3kr identify",
        config={
            "seed": int(seed),
            "noise_std": float(noise_std),
            "settings": settings.as_dict(),
            "params": repr(params),
            "friction": repr(friction),
            "quantum": repr(quantum),
        },
        overwrite=overwrite,
    )
    final = folder.out
    out = folder.staging
    result = run_identification(
        seed=seed,
        noise_std=noise_std,
        params=params,
        settings=settings,
        progress=progress,
        friction=friction,
        quantum=quantum,
    )
    files = {
        "validation": plot_validation(
            result.validation,
            out / "validation.png",
            f"Torque prediction on {result.conditions['validation']}",
        ),
        "payload": plot_payload(
            {"identified model": result.payload, "identified model + empty-run residual": result.payload_repeated},
            out / "payload.png",
            f"Payload estimate (RLS) along the {result.conditions['payload_task']}",
            events=[
                (t, f"pick {1e3 * m:.0f} g" if m > 0 else "release") for t, m in result.conditions["payload_events"]
            ],
        ),
    }
    files["parameters"] = out / PARAMETERS_FILE
    files["report"] = out / "report.md"
    result = dataclasses.replace(result, files=files, timing_s=time.perf_counter() - started)
    files["parameters"].write_text(json.dumps(result.parameters_dict(), indent=2, default=str))
    write_report(result, files["report"])
    folder.commit()
    files = {key: final / path.relative_to(out) for key, path in files.items()}
    return dataclasses.replace(result, files=files)
