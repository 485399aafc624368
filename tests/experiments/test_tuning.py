import json
import math
from concurrent.futures import Future

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from t3kr.errors import ParameterError  # noqa: E402
from t3kr.experiments.tuning import Evaluation, TuneSettings, search_space, start_gains, tune  # noqa: E402
from t3kr.experiments.tuning.space import check_within, from_search, to_search  # noqa: E402
from t3kr.experiments.tuning.study import EVALUATED, open_storage, storage_url  # noqa: E402
from t3kr.experiments.tuning.training import draw_samples, make_spec  # noqa: E402
from t3kr.jobs.reproduce import load_gains  # noqa: E402

PAPER = ("IRC", "FF-RISE", "FF-ST-SMC")
SAMPLES = draw_samples(make_spec({"scenario": 1, "samples": 2, "vary": {"noise_std": {"loguniform": [1e-7, 1e-5]}}}))


def toy_objective(controller, gains, samples):
    """A bowl in the log search coordinates with its minimum at 2× Table 2's; α > 4 "diverges"."""
    start, point = to_search(controller, start_gains(controller)), to_search(controller, gains)
    distance = sum((math.log(value / (2.0 * start[name]))) ** 2 for name, value in point.items())
    if gains.get("alpha", 0.0) > 4.0:
        return Evaluation((), (), "sample 0: toy divergence", 0.0)
    rmse = tuple(0.01 + distance + 1e-3 * sample.index for sample in samples)
    return Evaluation(rmse, tuple(1.0 + 0.1 * math.log(gains["lam"]) for _ in samples), None, 0.0)


def journal(out):
    """A journal-file storage: SQLite's commits cost ~15 ms each on a shared disk; the default is tested below."""
    return str(out / "study.log")


def run(out, settings, samples=SAMPLES, evaluate_fn=toy_objective, storage="journal", **options):
    storage = journal(out) if storage == "journal" else storage
    return tune(out, settings, samples, evaluate_fn=evaluate_fn, storage=storage, **options)


def studies(out, storage=None):
    storage = open_storage(storage or journal(out))
    return {name: optuna.load_study(study_name=name, storage=storage) for name in optuna.get_all_study_names(storage)}


def evaluated(study):
    return [trial for trial in study.get_trials() if trial.user_attrs.get(EVALUATED)]


def completed(study):
    return [trial for trial in evaluated(study) if trial.state == optuna.trial.TrialState.COMPLETE]


@pytest.mark.parametrize("sampler", ["tpe", "random", "cmaes"])
def test_every_controller_gets_the_same_budget_and_sampler(tmp_path, sampler):
    budget = None if sampler == "cmaes" else 3.0  # CMA-ES takes no constraint
    run(tmp_path, TuneSettings(PAPER, 6, sampler=sampler, torque_budget=budget))
    found = studies(tmp_path)
    assert set(found) == set(PAPER)
    assert {len(completed(study)) for study in found.values()} == {6}  # the diverged ones do not count
    assert {study.user_attrs["settings"]["sampler"] for study in found.values()} == {sampler}
    for name, study in found.items():  # Table 2 is every study's first trial, in search coordinates
        assert study.trials[0].params == pytest.approx(to_search(name, start_gains(name)))
        assert study.trials[0].user_attrs[EVALUATED]["gains"] == start_gains(name)


def test_a_tiny_study_improves_on_its_start(tmp_path):
    result = run(tmp_path, TuneSettings(("IRC", "FF-ST-SMC"), 30))
    for entry in result["controllers"].values():
        assert entry["train_rmse_x_mm"] < entry["table2_train_rmse_x_mm"]


def test_gains_file_is_readable_by_reproduce(tmp_path):
    run(tmp_path, TuneSettings(PAPER, 3))
    gains = load_gains(tmp_path / "gains.json")
    assert set(gains) == set(PAPER)
    assert set(gains["IRC"]) == {"lam", "Lambda", "Ks", "beta", "alpha"}
    spec = make_spec({"scenario": 1, "samples": 1, "controllers": list(PAPER), "gains": str(tmp_path / "gains.json")})
    assert spec.gains == gains  # and by `t3kr campaign` (a spec's `gains`)


def test_a_diverged_trial_is_recorded_as_failed(tmp_path):
    def diverging(controller, gains, samples):
        return toy_objective(controller, {**gains, "alpha": 5.0}, samples) if gains["lam"] > 150 else \
            toy_objective(controller, gains, samples)  # fmt: skip

    result = run(tmp_path, TuneSettings(("IRC",), 8, sampler="random", max_failed=100), evaluate_fn=diverging)
    trials = evaluated(studies(tmp_path)["IRC"])
    failed = [trial for trial in trials if trial.state == optuna.trial.TrialState.FAIL]
    assert failed and all("toy divergence" in trial.user_attrs[EVALUATED]["diverged"] for trial in failed)
    assert all(trial.params["lam"] > 150 or trial.params["alpha"] > 4 for trial in failed)
    assert all(trial.values is None for trial in failed)
    entry = result["controllers"]["IRC"]
    assert entry["failed"] == len(failed) and entry["evaluated"] == len(trials)
    assert entry["trials"] == 8 and entry["reached_trials"]  # a failed trial does not count: 8 completed
    assert len(trials) == 8 + len(failed)
    assert "FAIL" in (tmp_path / "trials.csv").read_text()


def test_resume_continues_the_same_study_to_an_exact_total(tmp_path):  # with the default SQLite storage
    sqlite = storage_url(None, tmp_path)
    run(tmp_path, TuneSettings(PAPER, 3), storage=None)
    assert (tmp_path / "study.db").is_file()
    found = studies(tmp_path, sqlite)
    assert {len(completed(study)) for study in found.values()} == {3}
    first = {name: [trial.params for trial in evaluated(study)] for name, study in found.items()}
    with pytest.raises(ParameterError, match="--resume"):
        run(tmp_path, TuneSettings(PAPER, 5), storage=None)
    study = studies(tmp_path, sqlite)["IRC"]
    study.ask()  # a trial left RUNNING by a stopped client: not evaluated, not counted
    run(tmp_path, TuneSettings(PAPER, 5), storage=None, resume=True)
    for name, study in studies(tmp_path, sqlite).items():
        trials = evaluated(study)
        assert len(completed(study)) == 5  # exactly, across the resume
        assert [trial.params for trial in trials[: len(first[name])]] == first[name]
    stale = len(first["IRC"])
    assert studies(tmp_path, sqlite)["IRC"].trials[stale].state == optuna.trial.TrialState.FAIL  # the stale one
    assert EVALUATED not in studies(tmp_path, sqlite)["IRC"].trials[stale].user_attrs
    with pytest.raises(ParameterError, match="sampler"):
        run(tmp_path, TuneSettings(PAPER, 6, sampler="random"), storage=None, resume=True)


def test_a_journal_file_storage_works(tmp_path):
    path = tmp_path / "shared" / "study.journal"
    path.parent.mkdir()
    run(tmp_path / "out", TuneSettings(("IRC",), 3), storage=str(path))
    assert path.stat().st_size > 0
    assert len(completed(optuna.load_study(study_name="IRC", storage=open_storage(str(path))))) == 3


def test_bounds_are_respected_and_hold_table2():
    for name in (*PAPER, "IRC-alg", "iPID", "PD", "CT"):
        space = search_space(name)
        assert set(space) == set(to_search(name, start_gains(name)))
        check_within(name, start_gains(name))
    with pytest.raises(ParameterError, match="alpha = 20.0 is outside"):
        check_within("IRC", {"alpha": 20.0})


def test_trials_stay_within_the_bounds(tmp_path):
    run(tmp_path, TuneSettings(PAPER, 12, sampler="random"))
    for name, study in studies(tmp_path).items():
        space = search_space(name)
        for trial in evaluated(study):
            assert set(trial.params) == set(space)
            for key, value in trial.params.items():
                assert value in space[key]
                distribution = trial.distributions[key]
                assert distribution.log and distribution.low == space[key].low
            assert trial.user_attrs[EVALUATED]["gains"] == pytest.approx(from_search(name, trial.params))


def test_pareto_objective_and_constraint(tmp_path):
    result = run(tmp_path / "p", TuneSettings(("IRC",), 10, objective="pareto"))
    front = result["controllers"]["IRC"]["pareto_front"]
    assert front and all(len(studies(tmp_path / "p")["IRC"].directions) == 2 for _ in front)
    noises = [point["torque_noise_nm"] for point in front]
    assert noises == sorted(noises, reverse=True)  # ordered by RMSE: noise decreases along the front
    limit = 1.5
    settings = TuneSettings(("IRC",), 10, max_torque_noise=limit)
    result = run(tmp_path / "c", settings)
    assert result["controllers"]["IRC"]["train_torque_noise_nm"] <= limit
    with pytest.raises(ParameterError, match="cmaes"):
        run(tmp_path / "x", TuneSettings(("IRC",), 2, sampler="cmaes", objective="pareto", torque_budget=None),
            SAMPLES, evaluate_fn=toy_objective)  # fmt: skip
    with pytest.raises(ParameterError, match="no-torque-budget"):  # the default budget and CMA-ES
        run(tmp_path / "y", TuneSettings(("IRC",), 2, sampler="cmaes"), SAMPLES, evaluate_fn=toy_objective)


def test_quantile_objective(tmp_path):
    result = run(tmp_path, TuneSettings(("IRC",), 1, quantile=1.0))
    start = toy_objective("IRC", start_gains("IRC"), SAMPLES)
    assert result["controllers"]["IRC"]["train_rmse_x_mm"] == pytest.approx(max(start.rmse_x_mm))


def test_training_and_heldout_samples_come_from_the_campaign_sampling():
    spec = make_spec({"scenario": 1, "samples": 3, "vary": {"inertia_error": {"uniform": [0.75, 1.25]}}})
    assert draw_samples(spec)[:2] == draw_samples(spec, samples=2)
    heldout = draw_samples(spec, seed=1000)
    assert {s.conditions.inertia_error for s in heldout}.isdisjoint(
        {s.conditions.inertia_error for s in draw_samples(spec)}
    )
    assert len({sample.noise_seed for sample in heldout + draw_samples(spec)}) == 6


def test_heldout_statistics_are_the_campaigns():
    from t3kr.experiments.tuning.heldout import describe, paired

    def row(label, sample, value):
        status = "ok" if math.isfinite(value) else "diverged"
        return {"label": label, "sample": sample, "status": status, "rmse_x_mm": value, "torque_noise_nm": 1.0}

    rows = [row("a", i, v) for i, v in enumerate([1.0, 2.0, 4.0])] + [row("b", i, v) for i, v in
                                                                     enumerate([2.0, 1.0, math.inf])]  # fmt: skip
    stats = paired(rows, "b", "a")
    assert stats["median_ratio"] == pytest.approx(2.0)  # ratios 2, 0.5, +inf (a divergence is a loss)
    assert stats["win_rate"] == pytest.approx(1 / 3)
    assert describe(rows, "b")["divergence_rate"] == pytest.approx(1 / 3)
    np.testing.assert_allclose(describe(rows, "a")["median"], 2.0)


class FinishingInTurn:
    """An executor of `workers` that evaluates at once and hands finished futures back oldest
    first, or newest first (`reverse`): the two orders in which a cluster may finish them."""

    def __init__(self, workers: int, reverse: bool = False) -> None:
        self.workers, self.reverse, self._done = workers, reverse, []

    def submit(self, function, *args) -> Future:
        future: Future = Future()
        try:
            future.set_result(function(*args))
        except Exception as error:  # noqa: BLE001 - given back by future.result(), as a worker would
            future.set_exception(error)
        self._done.append(future)
        return future

    def next_done(self) -> Future:
        return self._done.pop() if self.reverse else self._done.pop(0)


def trial_params(out) -> dict:
    return {name: [trial.params for trial in study.trials] for name, study in studies(out).items()}


@pytest.mark.parametrize("workers", [2, 6])
def test_the_trials_do_not_depend_on_which_evaluation_finishes_first(tmp_path, workers):
    settings = TuneSettings(PAPER, 14, sampler="tpe")  # TPE leaves its 10 random start-up trials
    run(tmp_path / "oldest", settings, executor=FinishingInTurn(workers))
    run(tmp_path / "newest", settings, executor=FinishingInTurn(workers, reverse=True))
    assert trial_params(tmp_path / "oldest") == trial_params(tmp_path / "newest")
    if workers == 2:  # three studies on 2 workers ask one trial at a time, as in this process
        run(tmp_path / "here", settings)
        assert trial_params(tmp_path / "here") == trial_params(tmp_path / "oldest")
    sizes = json.loads((tmp_path / "oldest" / "tuning.json").read_text())["batch_size"]
    assert sizes == dict.fromkeys(PAPER, 1 if workers == 2 else 2)


def test_a_resumed_study_keeps_its_batch_size_with_other_workers(tmp_path):
    run(tmp_path, TuneSettings(PAPER, 4, sampler="random"), executor=FinishingInTurn(6))
    result = run(tmp_path, TuneSettings(PAPER, 8, sampler="random"), resume=True, executor=FinishingInTurn(1))
    assert result["batch_size"] == dict.fromkeys(PAPER, 2)
    assert {len(completed(study)) for study in studies(tmp_path).values()} == {8}


def test_an_evaluation_that_raises_is_failed_after_its_batch_is_told(tmp_path):
    def raising_first(controller, gains, samples):
        if controller == "IRC" and gains == start_gains(controller):  # trial 0: Table 2 (not the budget's FF-RISE)
            raise RuntimeError("worker lost")
        return toy_objective(controller, gains, samples)

    with pytest.raises(RuntimeError, match="worker lost"):
        run(tmp_path, TuneSettings(("IRC",), 6, sampler="random"), evaluate_fn=raising_first,
            executor=FinishingInTurn(2))  # fmt: skip
    states = [trial.state for trial in studies(tmp_path)["IRC"].trials]
    assert states == [optuna.trial.TrialState.FAIL, optuna.trial.TrialState.COMPLETE]  # none left RUNNING


@pytest.mark.slow
def test_dask_workers_evaluate_the_trials(tmp_path):
    distributed = pytest.importorskip("distributed")
    from t3kr.experiments.tuning.parallel import DaskExecutor

    def objective(controller, gains, samples):
        # Local, and using nothing of this test module: pickled by value, it runs on workers that
        # cannot import the tests package.
        import math

        from t3kr.experiments.tuning import Evaluation, start_gains
        from t3kr.experiments.tuning.space import to_search

        start, point = to_search(controller, start_gains(controller)), to_search(controller, gains)
        distance = sum((math.log(value / (2.0 * start[name]))) ** 2 for name, value in point.items())
        rmse = tuple(0.01 + distance for _ in samples)
        return Evaluation(rmse, tuple(1.0 for _ in samples), None, 0.0)

    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )
    with cluster, distributed.Client(cluster, timeout=60) as client:
        executor = DaskExecutor(client, no_worker_timeout=30.0)
        assert executor.workers == 2
        run(tmp_path, TuneSettings(("IRC", "FF-RISE"), 4), evaluate_fn=objective, executor=executor)
    assert {len(completed(study)) for study in studies(tmp_path).values()} == {4}


def test_the_toolkit_imports_without_the_extras():
    import subprocess
    import sys

    extras = ("optuna", "cmaes", "pyarrow", "distributed")
    blocked = f"import sys; [sys.modules.__setitem__(name, None) for name in {extras!r}]"
    code = f"{blocked}; import t3kr, t3kr.experiments.tuning, t3kr.jobs.tune, t3kr.cli"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_tune_without_optuna_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    import sys

    from t3kr.cli import main

    monkeypatch.setitem(sys.modules, "optuna", None)
    spec = tmp_path / "train.toml"
    spec.write_text("scenario = 1\nsamples = 1\n")
    assert main(["tune", "--train", str(spec), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "t3kr[tune]" in error


@pytest.mark.slow
def test_tune_command_on_the_simulator(tmp_path, capsys):
    from t3kr.cli import main

    spec = tmp_path / "train.toml"
    spec.write_text(
        'scenario = 1\ncontrollers = ["FF-RISE"]\nsamples = 1\nseed = 0\n'
        "[vary]\nnoise_std = {loguniform = [1e-7, 1e-5]}\n[fixed]\nduration = 0.5\n"
    )
    out = tmp_path / "out"
    args = ["tune", "--controllers", "FF-RISE", "--trials", "3", "--train", str(spec), "--out", str(out)]
    assert main([*args, "--heldout-samples", "2"]) == 0
    assert "FF-RISE tuned" in capsys.readouterr().out
    tuning = json.loads((out / "tuning.json").read_text())["controllers"]["FF-RISE"]
    assert tuning["trials"] == 3 and tuning["train_rmse_x_mm"] < tuning["table2_train_rmse_x_mm"]
    heldout = json.loads((out / "heldout.json").read_text())
    assert heldout["describe"]["FF-RISE tuned"]["runs"] == 2
    for name in ("gains.json", "pareto.png", "report.md", "heldout.csv", "study.db"):
        assert (out / name).is_file()
    assert main([*args]) == 2  # a non-empty folder without --resume
    assert main([*args[:4], "4", *args[5:], "--resume", "--heldout-samples", "0"]) == 0
    assert json.loads((out / "tuning.json").read_text())["controllers"]["FF-RISE"]["trials"] == 4


def test_both_engines_give_the_same_trials_for_the_same_generation(tmp_path):
    from t3kr.experiments.scenarios import Conditions

    short = [
        type(sample)(**{**sample.__dict__, "conditions": Conditions(**{**sample.conditions.__dict__, "duration": 0.2})})
        for sample in SAMPLES[:1]
    ]
    found = {}
    for engine in ("lockstep", "single"):
        settings = TuneSettings(
            controllers=("IRC",), trials=6, sampler="cmaes", torque_budget=None, engine=engine, generation=3
        )
        results = tune(tmp_path / engine, settings, short, storage=journal(tmp_path / engine))
        assert results["engine"] == engine and results["batch_size"] == {"IRC": 3}
        found[engine] = [
            (trial.params, trial.user_attrs[EVALUATED].get("rmse_x_mm"))
            for trial in evaluated(studies(tmp_path / engine)["IRC"])
        ]
    # The engines differ by integration round-off, which a badly tuned closed loop amplifies: a
    # trial that tracks to 1 mm agrees to 1e-9, one that wanders to 20 mm to about 1e-7; the
    # sampler, continuous in the scores, then proposes the same gains to within that.
    assert len(found["lockstep"]) >= 6
    for (params, rmse), (params_single, rmse_single) in zip(found["lockstep"], found["single"], strict=True):
        assert params == pytest.approx(params_single, rel=1e-6)
        assert (rmse is None) == (rmse_single is None)
        if rmse is not None:
            assert rmse == pytest.approx(rmse_single, rel=1e-9 if rmse < 1.0 else 1e-5)
