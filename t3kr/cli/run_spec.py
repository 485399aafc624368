"""`t3kr run --spec FILE`: one sample of a campaign spec, each controller run as the campaign runs it.

The spec names the task (a T3KR scenario, a `task = "package.module:callable"`, or a `[robot]`
with a `[task]`), the controllers (built-in labels or plug-in paths) and the conditions; sample
`--sample I` is the campaign's sample I (the same draw, the same noise seed), so a row of a
campaign's table can be run again, saved and replayed on its own.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from t3kr.errors import DivergenceError, OutputExistsError, ParameterError


def run_spec(args: argparse.Namespace) -> int:
    """Run sample `args.sample` of the spec `args.spec` for its controllers (or `args.controller`)."""
    from t3kr.experiments.campaign.sampling import sample_conditions
    from t3kr.experiments.campaign.spec import load_spec
    from t3kr.experiments.controllers import resolve_controller
    from t3kr.experiments.records import check_writable

    ignored = [option for option, given in _scenario_options(args).items() if given]
    if ignored:
        raise ParameterError(
            f"{', '.join(ignored)}: not with --spec (the spec gives the task, the conditions and the gains)"
        )
    spec_path = Path(args.spec)
    spec = load_spec(spec_path)
    sample = sample_conditions(spec, args.sample)
    if sample.conditions is None:
        raise ParameterError(f"{spec_path}: sample {args.sample} has no valid conditions: {sample.error}")
    conditions = sample.conditions
    if args.duration is not None:
        conditions = dataclasses.replace(conditions, duration=args.duration)
    task = spec.task.build(conditions, sample.parameters)
    names = (args.controller,) if args.controller is not None else spec.controllers
    out = Path(args.out)
    planned = []
    for name in names:  # every output checked before any run: no half-written result
        source = spec.plugins.get(name, name)
        label = resolve_controller(source, spec.plugins).label
        path = out / f"{spec_path.stem}_sample{args.sample}_{label.lower()}.npz"  # the sample fixes the seed
        if path.exists() and not args.overwrite:
            raise OutputExistsError(f"{path} exists; pass --overwrite to replace it")
        check_writable(path)
        planned.append((source, label, path))
    for source, label, path in planned:
        gains: dict[str, Any] = dict(spec.gains.get(label, {}))
        run, path = run_and_save(partial(task.run, source, seed=sample.noise_seed, **gains), path, args.overwrite)
        indices = run.indices()
        print(f"wrote {path}")
        print(
            f"  {label}: RMSE_x = {indices.rmse_x_mm:.4f} mm, RMSE_J = {indices.rmse_j_deg:.5f} deg, "
            f"torque noise = {float(np.mean(indices.torque_noise_nm)):.3g} N·m"
        )
    return 0


def run_and_save(simulate: Callable[[], Any], path: Path, overwrite: bool) -> tuple[Any, Path]:
    """Run `simulate()` and save its `Run` at `path`: (run, saved path).

    Raises:
        DivergenceError: the run diverged; the run up to then is saved at `path`, and the
            error's note says so.
    """
    try:
        run = simulate()
    except DivergenceError as error:
        if error.run is None:
            raise
        error.run.save(path, overwrite=overwrite)
        raise error.with_note(f"the run up to then is saved in {path}: `t3kr replay` shows it") from None
    return run, run.save(path, overwrite=overwrite)


def _scenario_options(args: argparse.Namespace) -> dict[str, bool]:
    """The options of `t3kr run --scenario` that a spec replaces: option → given."""
    from t3kr.cli.conditions import _CONDITION_OPTIONS

    given = {f"--{dest.replace('_', '-')}": getattr(args, dest, None) is not None for dest in _CONDITION_OPTIONS}
    given.pop("--duration")  # a spec's run may be cut short too
    return given | {
        "--seed": args.seed != 0,
        "--gains": args.gains is not None,
        "--live": bool(args.live),
        "--preset": args.preset != "paper",
        "--ff-model": args.ff_model != "pinocchio",
        "--plant": args.plant != "pinocchio",
    }
