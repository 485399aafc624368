"""The `t3kr` command line: `info`, `run`, `reproduce` (and more as the toolkit grows)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from t3kr.errors import T3KRError


def _info(args: argparse.Namespace) -> int:
    import t3kr
    from t3kr.model.codourey import CodoureyModel

    robot = t3kr.T3KR()
    model = robot.closed_loop.model
    print(f"T3KR model from {robot.closed_loop.source}")
    print(f"  tree: {model.nq} joints, {len(robot.closed_loop.frame_pairs)} point closures, 4 actuated")
    pose = np.array([0.0, 0.0, -0.9, 0.0])
    q = robot.inverse_kinematics(pose)
    print(f"  IK of X = {pose} -> q = {np.round(q, 6)} rad")
    print(f"  FK(IK(X)) - X = {np.abs(robot.forward_kinematics(q) - pose).max():.1e}")
    mass, _, gravity = robot.dynamics(q, np.zeros(4))
    print(f"  M eigenvalues: {np.round(np.linalg.eigvalsh(mass), 4)} kg·m²; G = {np.round(gravity, 3)} N·m")
    codourey = CodoureyModel()
    error = np.abs(codourey.M(q) - mass).max() / np.abs(mass).max()
    print(f"  Codourey vs Pinocchio at X: max |ΔM|/max|M| = {error:.2e}")
    return 0


def _add_noise(parser: argparse.ArgumentParser) -> None:
    from t3kr.experiments.simulation import DEFAULT_NOISE_STD

    parser.add_argument(
        "--noise",
        type=float,
        default=None,
        help=f"joint-angle noise std [rad] (default: the preset's, {DEFAULT_NOISE_STD:g} in the paper preset)",
    )


def _progress(**kwargs):
    """A tqdm progress bar on stderr (silent when stderr is not a terminal)."""
    from tqdm import tqdm

    return tqdm(file=sys.stderr, disable=None, **kwargs)


def _add_conditions(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--preset",
        choices=("paper", "realistic"),
        default="paper",
        help="plant and drive conditions: 'paper' (default: Table 1's direct drive, no friction, ideal drives) or "
        "'realistic' (friction, a 12:1 reducer with the limit enforced, 20-bit encoders, 1-period delay, 1 kHz "
        "current loop); the options below override single values of the preset",
    )
    parser.add_argument("--control-rate", type=float, default=None, help="controller rate [Hz] (paper: 1000)")
    _add_noise(parser)
    parser.add_argument(
        "--inertia-error",
        type=float,
        default=None,
        help="factor on the controllers' model inertias (paper: 1.25, the paper's 25%%)",
    )
    parser.add_argument(
        "--saturation",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="clip torques at 28.9 N·m × gear ratio (paper: off; realistic: on; reported in every table)",
    )
    parser.add_argument("--gear-ratio", type=float, default=None, help="reducer ratio N (paper: 1, Table 1 as written)")
    effects = parser.add_argument_group("plant effects (all off in the paper preset)")
    for flag, kind, text in (
        ("--friction-coulomb", float, "Coulomb friction at each actuated joint [N·m]"),
        ("--friction-viscous", float, "viscous friction at each actuated joint [N·m·s/rad]"),
        ("--friction-stribeck", float, "Stribeck excess of static over Coulomb friction [N·m]"),
        ("--friction-smoothing", float, "v_ε of the smoothed sign tanh(q̇/v_ε) [rad/s] (default 0.01)"),
        ("--passive-viscous", float, "viscous friction at each passive elbow joint [N·m·s/rad]"),
        ("--gear-efficiency", float, "reducer efficiency η in (0, 1]: mesh loss (1 − η)|τ|"),
        ("--encoder-bits", int, "motor encoder resolution [bits per motor turn] (quantisation)"),
        ("--delay-periods", int, "computation delay [whole control periods]"),
        ("--current-bandwidth", float, "current-loop bandwidth [Hz] (first-order torque lag)"),
        ("--disturbance-start", float, "start of the plate disturbance [s] (default 0.3)"),
        ("--disturbance-duration", float, "duration of the plate disturbance [s] (default 0.2)"),
    ):
        effects.add_argument(flag, type=kind, default=None, help=text)
    effects.add_argument(
        "--disturbance-force",
        type=float,
        nargs=3,
        default=None,
        metavar=("FX", "FY", "FZ"),
        help="force on the plate [N] over the disturbance window",
    )
    effects.add_argument(
        "--payloads",
        type=float,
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
        type=float,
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


def _identified_model(args: argparse.Namespace, out: Path):
    """(θ, friction or None) of the identified model: from --identified DIR, or identified now.

    Identified now into out/identification, on the plant of the conditions (preset and options).
    """
    from t3kr.identification import load_friction, load_theta
    from t3kr.jobs.reproduce import identify_on

    if args.identified:
        return load_theta(Path(args.identified)), load_friction(Path(args.identified))
    print(f"identifying the robot's parameters into {out / 'identification'} ...", file=sys.stderr)
    result = identify_on(_conditions(args, ff_model="pinocchio"), out / "identification", overwrite=args.overwrite)
    friction = result.conditions["friction"]
    return result.theta, (np.asarray(friction["estimate"]) if isinstance(friction, dict) else None)


def _run(args: argparse.Namespace) -> int:
    from t3kr.experiments.scenarios import Scenario

    theta, friction = _identified_model(args, Path(args.out)) if args.ff_model == "identified" else (None, None)
    conditions = _conditions(args, identified_theta=theta)
    if friction is not None:
        conditions = dataclasses.replace(conditions, identified_friction=tuple(friction))
    scenario = Scenario(args.scenario, conditions)
    from t3kr.experiments.scenarios import display_name
    from t3kr.jobs.reproduce import load_gains

    overrides = load_gains(args.gains).get(display_name(args.controller), {}) if args.gains else {}
    if args.live:
        from t3kr.viewer.live import LiveViewer, watch

        with LiveViewer(reference=scenario.reference.pose, target=scenario.plan.task.target) as viewer:
            print(f"live view: {viewer.url}", flush=True)
            if sys.stdin.isatty():
                input("open it in a browser, then press Enter to start the run (Ctrl-C cancels) ")
            controller = watch(scenario.controller(args.controller, **overrides), viewer)
            run = scenario.run(args.controller, seed=args.seed, controller=controller)
        print("live view stopped")
    else:
        run = scenario.run(args.controller, seed=args.seed, **overrides)
    out = Path(args.out)
    path = run.save(
        out / f"s{args.scenario}_{run.metadata['controller'].lower()}_seed{args.seed}.npz", overwrite=args.overwrite
    )
    indices = run.indices()
    print(f"wrote {path}")
    print(f"  RMSE_x = {indices.rmse_x_mm:.4f} mm, RMSE_J = {indices.rmse_j_deg:.5f} deg")
    print(
        f"  peak |τ| = {np.round(indices.peak_torque_nm, 1)} N·m (limit {scenario.torque_limit:g} N·m, "
        f"saturation {'on' if scenario.conditions.saturation else 'off'})"
    )
    print(f"  landing errors = {np.round(indices.landing_error_mm, 2)} mm")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from t3kr.experiments.scenarios import display_name
    from t3kr.identification import load_friction, load_theta
    from t3kr.jobs.reproduce import load_gains, reproduce

    identified_theta = load_theta(Path(args.identified)) if args.ff_model == "identified" and args.identified else None
    identified_friction = load_friction(Path(args.identified)) if identified_theta is not None else None
    results = reproduce(
        Path(args.out),
        seeds=args.seeds,
        conditions=_conditions(args, ff_model="pinocchio" if args.ff_model == "identified" else None),
        identified_theta=identified_theta,
        identify_model=args.ff_model == "identified" and identified_theta is None,
        identified_friction=identified_friction,
        controllers=[display_name(name) for name in args.controllers],
        overwrite=args.overwrite,
        progress=_progress,
        gains=load_gains(args.gains) if args.gains else None,
    )
    if args.json:
        print(json.dumps(results))
    else:
        print((Path(args.out) / "table.md").read_text())
        print(f"results in {args.out} ({results['timing_s']:.1f} s)")
    return 0


def _identify(args: argparse.Namespace) -> int:
    from t3kr.experiments.presets import preset_conditions
    from t3kr.jobs.reproduce import identify_on

    conditions = preset_conditions(args.preset, **({} if args.noise is None else {"noise_std": args.noise}))
    result = identify_on(conditions, Path(args.out), seed=args.seed, overwrite=args.overwrite, progress=_progress)
    print((Path(args.out) / "report.md").read_text())
    print(f"identified parameters in {Path(args.out) / 'parameters.json'} ({result.timing_s:.1f} s)")
    return 0


def _replay(args: argparse.Namespace) -> int:
    from t3kr.viewer.replay import write_replay

    path = write_replay([Path(p) for p in args.runs], Path(args.output), overwrite=args.overwrite, fps=args.fps)
    kind = "comparison" if len(args.runs) > 1 else "replay"
    print(f"wrote {kind} {path} ({path.stat().st_size / 1e6:.1f} MB): open it in a browser, no network needed")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the `t3kr` command."""
    from t3kr import __version__

    parser = argparse.ArgumentParser(prog="t3kr", description="T3KR control research toolkit")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    info = commands.add_parser("info", help="print the model summary and a kinematics/dynamics check")
    info.set_defaults(handler=_info)

    run = commands.add_parser("run", help="simulate one controller on one scenario and save the run")
    run.add_argument("--scenario", type=int, choices=(1, 2), required=True, help="1: 4.2 G, 2: 9 G")
    run.add_argument(
        "--controller", default="irc", help="irc, ff-rise, ff-st-smc, ipid, computed-torque or pd (default irc)"
    )
    run.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    run.add_argument("--out", default="results", help="output folder (default results)")
    run.add_argument("--gains", help="JSON file of gains per controller (e.g. studies/tuned_gains.json)")
    run.add_argument(
        "--live",
        action="store_true",
        help="stream the run to a meshcat viewer on 127.0.0.1 (URL printed), stopped at the end",
    )
    _add_conditions(run)
    run.set_defaults(handler=_run)

    replay = commands.add_parser("replay", help="write a self-contained HTML replay (or a comparison) of run files")
    replay.add_argument("runs", nargs="+", help="run files (.npz); several give a comparison")
    replay.add_argument("-o", "--output", default="replay.html", help="HTML file to write (default replay.html)")
    replay.add_argument("--fps", type=float, default=30.0, help="display rate of the animation (default 30)")
    replay.add_argument("--overwrite", action="store_true", help="replace the HTML file if it exists")
    replay.set_defaults(handler=_replay)

    identify = commands.add_parser("identify", help="identify the robot's dynamic parameters (IDIM-LS) on the plant")
    identify.add_argument("--out", default="identification", help="output folder (default identification)")
    identify.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    _add_noise(identify)
    identify.add_argument(
        "--preset",
        choices=("paper", "realistic"),
        default="paper",
        help="the plant to identify: 'paper' (no friction, N = 1) or 'realistic' (its reducer, friction and "
        "encoders; Coulomb and viscous friction are then identified per actuator)",
    )
    identify.add_argument("--overwrite", action="store_true", help="replace existing results in the output folder")
    identify.set_defaults(handler=_identify)

    reproduce = commands.add_parser("reproduce", help="both scenarios, the paper's three controllers, several seeds")
    reproduce.add_argument("--out", default="results", help="output folder (default results)")
    reproduce.add_argument("--seeds", type=int, default=3, help="noise seeds per scenario and controller (default 3)")
    reproduce.add_argument("--json", action="store_true", help="print the results as JSON on stdout")
    reproduce.add_argument(
        "--controllers",
        nargs="+",
        default=["IRC", "FF-RISE", "FF-ST-SMC"],
        help="controllers (default: the paper's three; also IRC-alg, iPID, CT, PD)",
    )
    reproduce.add_argument("--gains", help="JSON file of gains per controller (e.g. studies/tuned_gains.json)")
    _add_conditions(reproduce)
    reproduce.set_defaults(handler=_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `t3kr` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (T3KRError, FileExistsError) as error:
        print(f"t3kr {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
