"""The `t3kr` command line: `info`, `run`, `reproduce` (and more as the toolkit grows)."""

from __future__ import annotations

import argparse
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
        default=DEFAULT_NOISE_STD,
        help=f"joint-angle noise std [rad] (default {DEFAULT_NOISE_STD:g})",
    )


def _progress(**kwargs):
    """A tqdm progress bar on stderr (silent when stderr is not a terminal)."""
    from tqdm import tqdm

    return tqdm(file=sys.stderr, disable=None, **kwargs)


def _add_conditions(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--control-rate", type=float, default=1000.0, help="controller rate [Hz] (default 1000)")
    _add_noise(parser)
    parser.add_argument(
        "--inertia-error",
        type=float,
        default=1.25,
        help="factor on the controllers' model inertias (default 1.25, the paper's 25%%)",
    )
    parser.add_argument(
        "--saturation",
        action="store_true",
        help="clip torques at 28.9 N·m × gear ratio (default: off, reported in every table)",
    )
    parser.add_argument("--gear-ratio", type=float, default=1.0, help="reducer ratio N (default 1: Table 1 as written)")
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


def _conditions(args: argparse.Namespace, ff_model: str | None = None, identified_theta=None):
    from t3kr.experiments.scenarios import Conditions

    return Conditions(
        control_rate=args.control_rate,
        noise_std=args.noise,
        inertia_error=args.inertia_error,
        saturation=args.saturation,
        gear_ratio=args.gear_ratio,
        ff_model=ff_model or args.ff_model,
        identified_theta=None if identified_theta is None else tuple(identified_theta),
        plant=args.plant,
    )


def _identified_theta(args: argparse.Namespace, out: Path):
    """θ of the identified model: read from --identified DIR, or identified now into out/identification."""
    from t3kr.identification import identify, load_theta

    if args.identified:
        return load_theta(Path(args.identified))
    print(f"identifying the robot's parameters into {out / 'identification'} ...", file=sys.stderr)
    return identify(out / "identification", seed=0, noise_std=args.noise, overwrite=args.overwrite).theta


def _run(args: argparse.Namespace) -> int:
    from t3kr.experiments.scenarios import Scenario

    theta = _identified_theta(args, Path(args.out)) if args.ff_model == "identified" else None
    scenario = Scenario(args.scenario, _conditions(args, identified_theta=theta))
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
        f"saturation {'on' if args.saturation else 'off'})"
    )
    print(f"  landing errors = {np.round(indices.landing_error_mm, 2)} mm")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from t3kr.experiments.scenarios import display_name
    from t3kr.identification import load_theta
    from t3kr.jobs.reproduce import load_gains, reproduce

    identified_theta = load_theta(Path(args.identified)) if args.ff_model == "identified" and args.identified else None
    results = reproduce(
        Path(args.out),
        seeds=args.seeds,
        conditions=_conditions(args, ff_model="pinocchio" if args.ff_model == "identified" else None),
        identified_theta=identified_theta,
        identify_model=args.ff_model == "identified" and identified_theta is None,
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
    from t3kr.identification import identify

    result = identify(
        Path(args.out), seed=args.seed, noise_std=args.noise, overwrite=args.overwrite, progress=_progress
    )
    print((Path(args.out) / "report.md").read_text())
    print(f"identified parameters in {Path(args.out) / 'parameters.json'} ({result.timing_s:.1f} s)")
    return 0


def _replay(args: argparse.Namespace) -> int:
    from t3kr.viewer.replay import write_replay

    path = write_replay([Path(p) for p in args.runs], Path(args.output), overwrite=args.overwrite, fps=args.fps)
    kind = "comparison" if len(args.runs) > 1 else "replay"
    print(f"wrote {kind} {path} ({path.stat().st_size / 1e6:.1f} MB): open it in a browser, no network needed")
    return 0


def _tune(args: argparse.Namespace) -> int:
    from t3kr.experiments.tuning.runner import TuneSettings
    from t3kr.jobs.tune import run_tuning

    settings = TuneSettings(
        controllers=tuple(args.controllers),
        trials=args.trials,
        sampler=args.sampler or ("tpe" if args.objective == "pareto" else "cmaes"),
        objective=args.objective,
        quantile=args.quantile,
        max_torque_noise=args.max_torque_noise,
        seed=args.seed,
    )
    result = run_tuning(
        Path(args.out),
        Path(args.train),
        settings,
        storage=args.storage,
        resume=args.resume,
        workers=args.workers,
        scheduler=args.scheduler,
        heldout_samples=args.heldout_samples,
        heldout_seed=args.heldout_seed,
        progress=_progress,
    )
    print(result["report"])
    print(f"tuned gains in {Path(args.out) / 'gains.json'} (use with `t3kr reproduce --gains`)")
    return 0


def _add_tune(commands) -> None:
    tune = commands.add_parser("tune", help="tune every controller alike (Optuna), evaluate on held-out conditions")
    tune.add_argument("--controllers", nargs="+", default=["IRC", "FF-RISE", "FF-ST-SMC"], help="one study each")
    tune.add_argument("--trials", type=int, default=50, help="trials per controller, Table 2 first (default 50)")
    tune.add_argument("--train", required=True, help="campaign spec (TOML) of the training conditions")
    tune.add_argument("--out", default="tuning", help="output folder (default tuning)")
    tune.add_argument(
        "--sampler",
        choices=("tpe", "cmaes", "random", "nsga2"),
        help="(default cmaes for --objective rmse, tpe for pareto: see the README's comparison)",
    )
    tune.add_argument("--objective", choices=("rmse", "pareto"), default="rmse", help="(default rmse)")
    tune.add_argument("--quantile", type=float, help="score a trial by this quantile of RMSE_x (default: the mean)")
    tune.add_argument("--max-torque-noise", type=float, help="constraint on the torque's high-frequency RMS [N·m]")
    tune.add_argument("--storage", help="Optuna storage URL or journal file (default sqlite:///OUT/study.db)")
    tune.add_argument("--resume", action="store_true", help="continue the studies to exactly --trials each")
    tune.add_argument("--workers", type=int, default=1, help="local Dask worker processes (default 1: in-process)")
    tune.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://host:port)")
    tune.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    tune.add_argument("--heldout-samples", type=int, default=20, help="held-out conditions (default 20; 0: none)")
    tune.add_argument("--heldout-seed", type=int, help="their seed (default: the training seed + 1000)")
    tune.set_defaults(handler=_tune)


def _campaign(args: argparse.Namespace) -> int:
    from t3kr.experiments.campaign import require_campaign_extra

    require_campaign_extra()
    from t3kr.experiments.campaign import load_spec, run_campaign

    spec = load_spec(Path(args.spec))
    try:
        result = run_campaign(
            spec,
            Path(args.out),
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=_progress,
            on_start=lambda link: print(f"Dask dashboard: {link or '(none: install bokeh)'}", flush=True),
        )
    except KeyboardInterrupt:
        print(f"t3kr campaign: interrupted; the finished runs are in {args.out}: --resume continues", file=sys.stderr)
        return 130
    print((Path(args.out) / "report.md").read_text())
    table, elapsed = result.table, result.elapsed_s
    print(f"campaign in {args.out}: {table.num_rows} runs, {result.computed} computed in this call ({elapsed:.1f} s)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the `t3kr` command."""
    parser = argparse.ArgumentParser(prog="t3kr", description="T3KR control research toolkit")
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
    replay.add_argument("--fps", type=float, default=30.0, help="display rate of the animation (default 30)")
    replay.add_argument("--overwrite", action="store_true", help="replace the HTML file if it exists")
    replay.set_defaults(handler=_replay)

    identify = commands.add_parser("identify", help="identify the robot's dynamic parameters (IDIM-LS) on the plant")
    identify.add_argument("--out", default="identification", help="output folder (default identification)")
    identify.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    _add_noise(identify)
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
    reproduce.add_argument("--gains", help="JSON file of gains per controller (e.g. the gains.json of `t3kr tune`)")
    _add_conditions(reproduce)
    reproduce.set_defaults(handler=_reproduce)

    campaign = commands.add_parser("campaign", help="compare controllers over sampled conditions (needs [campaign])")
    campaign.add_argument("spec", help="campaign file (TOML), e.g. examples/campaign.toml")
    campaign.add_argument("--out", required=True, help="campaign folder (new or empty, unless --resume)")
    campaign.add_argument("--workers", type=int, help="local worker processes (default: the machine's cores)")
    campaign.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    campaign.add_argument("--resume", action="store_true", help="continue the campaign in --out (same spec)")
    campaign.set_defaults(handler=_campaign)
    _add_tune(commands)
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
