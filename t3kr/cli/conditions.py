"""The run-condition options of `run` and `reproduce` (preset, plant effects, fairness) and their `Conditions`."""

from __future__ import annotations

import argparse

from t3kr.cli import options as types


def _add_noise(parser: argparse.ArgumentParser) -> None:
    from t3kr.experiments.simulation import DEFAULT_NOISE_STD

    parser.add_argument(
        "--noise",
        type=types.NOISE,
        default=None,
        help=f"joint-angle noise std [rad] (default: the preset's, {DEFAULT_NOISE_STD:g} in the paper preset)",
    )


def _add_conditions(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--preset",
        choices=("paper", "realistic"),
        default="paper",
        help="plant and drive conditions: 'paper' (default: Table 1's direct drive, no friction, ideal drives) or "
        "'realistic' (friction, a 12:1 reducer with the limit enforced, 20-bit encoders, 1-period delay, 1 kHz "
        "current loop); the options below override single values of the preset",
    )
    parser.add_argument(
        "--control-rate",
        type=types.CONTROL_RATE,
        default=None,
        help="controller rate [Hz] (paper: 1000; a run needing more than "
        f"{types.MEMORY_BUDGET_BYTES / 1e9:.1f} GB is refused)",
    )
    _add_noise(parser)
    parser.add_argument(
        "--inertia-error",
        type=types.INERTIA_ERROR,
        default=None,
        help="factor on the controllers' model inertias (paper: 1.25, the paper's 25%%)",
    )
    parser.add_argument(
        "--saturation",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="clip torques at 28.9 N·m × gear ratio (paper: off; realistic: on; reported in every table)",
    )
    parser.add_argument(
        "--gear-ratio", type=types.GEAR_RATIO, default=None, help="reducer ratio N (paper: 1, Table 1 as written)"
    )
    effects = parser.add_argument_group("plant effects (all off in the paper preset)")
    for flag, kind, text in (
        ("--friction-coulomb", types.TORQUE, "Coulomb friction at each actuated joint [N·m]"),
        ("--friction-viscous", types.DAMPING, "viscous friction at each actuated joint [N·m·s/rad]"),
        ("--friction-stribeck", types.TORQUE, "Stribeck excess of static over Coulomb friction [N·m]"),
        ("--friction-smoothing", types.SMOOTHING, "v_ε of the smoothed sign tanh(q̇/v_ε) [rad/s] (default 0.01)"),
        ("--passive-viscous", types.DAMPING, "viscous friction at each passive elbow joint [N·m·s/rad]"),
        ("--gear-efficiency", types.EFFICIENCY, "reducer efficiency η in (0, 1]: mesh loss (1 − η)|τ|"),
        ("--encoder-bits", types.ENCODER_BITS, "motor encoder resolution [bits per motor turn] (quantisation)"),
        ("--delay-periods", types.DELAY_PERIODS, "computation delay [whole control periods]"),
        ("--current-bandwidth", types.BANDWIDTH, "current-loop bandwidth [Hz] (first-order torque lag)"),
        ("--disturbance-start", types.TIME, "start of the plate disturbance [s] (default 0.3)"),
        ("--disturbance-duration", types.TIME, "duration of the plate disturbance [s] (default 0.2)"),
    ):
        effects.add_argument(flag, type=kind, default=None, help=text)
    effects.add_argument(
        "--disturbance-force",
        type=types.FORCE,
        nargs=3,
        default=None,
        metavar=("FX", "FY", "FZ"),
        help="force on the plate [N] over the disturbance window",
    )
    effects.add_argument(
        "--payloads",
        type=types.MASS,
        nargs="+",
        default=None,
        metavar="KG",
        help="mass of each of the three objects [kg] (default 0.05 0.1 0.15; heavy: 0.5 1 2)",
    )
    fairness = parser.add_argument_group("discretisation and fairness")
    fairness.add_argument(
        "--estimator-term",
        choices=("previous", "held"),
        default=None,
        help="IRC's F estimator input term: 'previous' (αU(k−1), eq. 2 as written, default) or 'held' (exact "
        "under the zero-order hold)",
    )
    fairness.add_argument(
        "--estimator-input",
        choices=("applied", "commanded"),
        default=None,
        help="torque the F estimator subtracts: 'applied' (after saturation, delay and lag; default) or "
        "'commanded' (the uncorrected form)",
    )
    fairness.add_argument(
        "--feedforward-offset",
        type=types.FRACTION,
        default=None,
        help="where in the period the baselines evaluate their feedforward, fraction of dt (0 default; 0.5 mid-period)",
    )
    parser.add_argument(
        "--ff-model",
        choices=("pinocchio", "codourey", "identified"),
        default="pinocchio",
        help="feedforward model of FF-RISE and FF-ST-SMC (default pinocchio); 'identified' uses the parameters "
        "of `t3kr identify` (--identified DIR, else identified first), and for reproduce adds rows with it beside "
        "the default ones",
    )
    parser.add_argument("--identified", help="folder written by `t3kr identify` (for --ff-model identified)")
    parser.add_argument(
        "--plant",
        choices=("pinocchio", "mujoco"),
        default="pinocchio",
        help="engine of the simulated robot (default pinocchio); mujoco needs the extra: pip install -e '.[mujoco]'",
    )
    parser.add_argument(
        "--duration",
        type=types.DURATION,
        default=None,
        help="run only the first DURATION seconds of the task [s] (default: all of it; a quick smoke run)",
    )
    parser.add_argument("--overwrite", action="store_true", help="replace existing results in the output folder")


_CONDITION_OPTIONS = {
    "control_rate": "control_rate",
    "noise": "noise_std",
    "inertia_error": "inertia_error",
    "saturation": "saturation",
    "gear_ratio": "gear_ratio",
    "friction_coulomb": "friction_coulomb",
    "friction_viscous": "friction_viscous",
    "friction_stribeck": "friction_stribeck",
    "friction_smoothing": "friction_smoothing",
    "passive_viscous": "passive_viscous",
    "gear_efficiency": "gear_efficiency",
    "encoder_bits": "encoder_bits",
    "delay_periods": "delay_periods",
    "current_bandwidth": "current_bandwidth_hz",
    "disturbance_force": "disturbance_force",
    "disturbance_start": "disturbance_start",
    "disturbance_duration": "disturbance_duration",
    "payloads": "payload_masses",
    "estimator_term": "estimator_input_term",
    "estimator_input": "estimator_input",
    "feedforward_offset": "feedforward_offset",
    "duration": "duration",
}
"""CLI option (argparse dest) → Conditions field; an option left out keeps the preset's value."""


def _conditions(args: argparse.Namespace, ff_model: str | None = None, identified_theta=None):
    from t3kr.experiments.presets import preset_conditions

    overrides = {
        field: tuple(value) if isinstance(value, list) else value
        for dest, field in _CONDITION_OPTIONS.items()
        if (value := getattr(args, dest, None)) is not None
    }
    return preset_conditions(
        args.preset,
        ff_model=ff_model or args.ff_model,
        identified_theta=None if identified_theta is None else tuple(identified_theta),
        plant=args.plant,
        **overrides,
    )
