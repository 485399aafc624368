"""The commands of `t3kr` and their parser (the error boundary is `t3kr.cli.main`)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from t3kr.cli import options as types
from t3kr.cli.conditions import _add_conditions, _add_noise, _conditions
from t3kr.cli.leaderboard import add_leaderboard_command
from t3kr.cli.options import progress_bar as _progress
from t3kr.cli.tune import add_tune_command
from t3kr.errors import OutputExistsError, ParameterError


def _info(args: argparse.Namespace) -> int:
    import t3kr
    from t3kr.model.codourey import CodoureyModel

    robot = t3kr.T3KR()
    model = robot.closed_loop.model
    print(f"T3KR model from {robot.closed_loop.source}")
    print(f"  tree: {model.nq} joints, {len(robot.closed_loop.constraints.pairs)} point closures, 4 actuated")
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
    from t3kr.cli.run_spec import run_and_save, run_spec
    from t3kr.experiments.controllers import resolve_controller
    from t3kr.experiments.records import check_writable
    from t3kr.experiments.scenarios import Scenario
    from t3kr.jobs.reproduce import load_gains

    if args.spec is not None:
        return run_spec(args)
    if args.sample != 0:
        raise ParameterError(f"--sample {args.sample}: only with --spec (a campaign spec's sample)")
    args.controller = args.controller or "irc"
    label = resolve_controller(args.controller).label
    out = Path(args.out)
    path = out / f"s{args.scenario}_{label.lower()}_seed{args.seed}.npz"
    if path.exists() and not args.overwrite:
        raise OutputExistsError(f"{path} exists; pass --overwrite to replace it")
    check_writable(path)
    types.check_budget(_conditions(args, ff_model="pinocchio").control_rate, runs=1)  # the preset's rate unless given
    overrides = load_gains(args.gains).get(label, {}) if args.gains else {}
    theta, friction = _identified_model(args, out) if args.ff_model == "identified" else (None, None)
    conditions = _conditions(args, identified_theta=theta)
    if friction is not None:
        conditions = dataclasses.replace(conditions, identified_friction=tuple(friction))
    scenario = Scenario(args.scenario, conditions)
    run, path = run_and_save(lambda: _simulate(args, scenario, overrides), path, args.overwrite)
    indices = run.indices()
    print(f"wrote {path}")
    print(f"  RMSE_x = {indices.rmse_x_mm:.4f} mm, RMSE_J = {indices.rmse_j_deg:.5f} deg")
    print(
        f"  peak |τ| = {np.round(indices.peak_torque_nm, 1)} N·m (limit {scenario.torque_limit:g} N·m, "
        f"saturation {'on' if scenario.conditions.saturation else 'off'})"
    )
    print(f"  landing errors = {np.round(indices.landing_error_mm, 2)} mm")
    return 0


def _simulate(args: argparse.Namespace, scenario, overrides: dict):
    if args.live:
        from t3kr.viewer.live import LiveViewer, watch

        with LiveViewer(reference=scenario.reference.pose, target=scenario.plan.task.target) as viewer:
            print(f"live view: {viewer.url}", flush=True)
            if sys.stdin.isatty():
                input("open it in a browser, then press Enter to start the run (Ctrl-C cancels) ")
            controller = watch(scenario.controller(args.controller, **overrides), viewer)
            run = scenario.run(args.controller, seed=args.seed, controller=controller)
        print("live view stopped")
        return run
    return scenario.run(args.controller, seed=args.seed, **overrides)


def _reproduce(args: argparse.Namespace) -> int:
    from t3kr.experiments.controllers import resolve_controller
    from t3kr.experiments.records import staging_path
    from t3kr.identification import load_friction, load_theta
    from t3kr.jobs.reproduce import load_gains, reproduce

    controllers = [resolve_controller(name).source for name in args.controllers]
    rows = len(controllers) + (2 if args.ff_model == "identified" else 0)
    conditions = _conditions(args, ff_model="pinocchio" if args.ff_model == "identified" else None)
    types.check_budget(conditions.control_rate, runs=2 * rows * args.seeds)
    identified_theta = load_theta(Path(args.identified)) if args.ff_model == "identified" and args.identified else None
    args.interrupted_note = (
        f": the finished runs are kept in {staging_path(Path(args.out))}, marked incomplete; "
        "the same command with --resume finishes it"
    )
    identified_friction = load_friction(Path(args.identified)) if identified_theta is not None else None
    results = reproduce(
        Path(args.out),
        seeds=args.seeds,
        conditions=conditions,
        identified_theta=identified_theta,
        identify_model=args.ff_model == "identified" and identified_theta is None,
        identified_friction=identified_friction,
        controllers=controllers,
        overwrite=args.overwrite,
        resume=args.resume,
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


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block): `t3kr run: error: argument --seed: ...`."""

    def error(self, message: str):
        """Print the message as one line on stderr and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} --help)\n")


def _campaign(args: argparse.Namespace) -> int:
    from t3kr.experiments.campaign import require_campaign_extra

    require_campaign_extra()
    from t3kr.experiments.campaign import load_spec, run_campaign

    result = run_campaign(
        load_spec(Path(args.spec)),
        Path(args.out),
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=_progress,
        on_start=lambda link: print(f"Dask dashboard: {link or '(none: install bokeh)'}", flush=True),
        verbose=args.verbose,
        engine=args.engine,
    )
    print((Path(args.out) / "report.md").read_text())
    print(f"campaign in {args.out}: {result.table.num_rows} runs, {result.computed} new ({result.elapsed_s:.1f} s)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the `t3kr` command."""
    from t3kr import __version__

    parser = _Parser(prog="t3kr", description="T3KR control research toolkit")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    info = commands.add_parser("info", help="print the model summary and a kinematics/dynamics check")
    info.set_defaults(handler=_info)

    run = commands.add_parser("run", help="simulate one controller on one scenario (or a spec's task) and save the run")
    task = run.add_mutually_exclusive_group(required=True)
    task.add_argument("--scenario", type=int, choices=(1, 2), help="1: 4.2 G, 2: 9 G")
    task.add_argument(
        "--spec",
        help="a campaign spec (TOML): its task, controllers and conditions, at sample --sample; the condition "
        "options below do not apply",
    )
    run.add_argument("--sample", type=types.SEED, default=0, help="with --spec: the campaign's sample (default 0)")
    run.add_argument(
        "--controller",
        help="irc, ff-rise, ff-st-smc, ipid, computed-torque, pd, or a plug-in's package.module:Class "
        "(default irc; with --spec, the spec's controllers)",
    )
    run.add_argument("--seed", type=types.SEED, default=0, help="noise seed (default 0)")
    run.add_argument("--out", default="results", help="output folder (default results)")
    run.add_argument("--gains", help="JSON file of gains per controller (e.g. the gains.json of `t3kr tune`)")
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
    replay.add_argument("--fps", type=types.FPS, default=30.0, help="display rate of the animation (default 30)")
    replay.add_argument("--overwrite", action="store_true", help="replace the HTML file if it exists")
    replay.set_defaults(handler=_replay)

    identify = commands.add_parser("identify", help="identify the robot's dynamic parameters (IDIM-LS) on the plant")
    identify.add_argument("--out", default="identification", help="output folder (default identification)")
    identify.add_argument("--seed", type=types.SEED, default=0, help="noise seed (default 0)")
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
    reproduce.add_argument(
        "--seeds", type=types.SEEDS, default=3, help="noise seeds per scenario and controller (default 3)"
    )
    reproduce.add_argument("--json", action="store_true", help="print the results as JSON on stdout")
    reproduce.add_argument(
        "--controllers",
        nargs="+",
        default=["IRC", "FF-RISE", "FF-ST-SMC"],
        help="controllers (default: the paper's three; also IRC-alg, iPID, CT, PD, or package.module:Class)",
    )
    reproduce.add_argument("--gains", help="JSON file of gains per controller (e.g. the gains.json of `t3kr tune`)")
    reproduce.add_argument(
        "--resume",
        action="store_true",
        help="finish an interrupted reproduce (OUT.partial) with the same options, without redoing finished runs",
    )
    _add_conditions(reproduce)
    reproduce.set_defaults(handler=_reproduce)

    campaign = commands.add_parser("campaign", help="compare controllers over sampled conditions (needs [campaign])")
    campaign.add_argument("spec", help="campaign file (TOML), e.g. examples/campaign.toml")
    campaign.add_argument("--out", required=True, help="campaign folder (new or empty, unless --resume)")
    campaign.add_argument("--workers", type=int, help="local worker processes (default: the machine's cores)")
    campaign.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    campaign.add_argument("--resume", action="store_true", help="continue the campaign in --out (same spec)")
    campaign.add_argument("--verbose", action="store_true", help="show Dask's own log records (default: critical only)")
    types.add_engine_option(campaign, "each task's runs")
    campaign.set_defaults(handler=_campaign)
    add_tune_command(commands)
    add_leaderboard_command(commands)
    return parser
