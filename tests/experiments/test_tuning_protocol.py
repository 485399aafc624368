"""The tuning protocol: one torque budget for every controller, completed trials as the budget,
torque-equivalent search coordinates, convergence reported."""

import json
import math

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from t3kr.control import IrcGains, search_coordinates  # noqa: E402

from t3kr.errors import ParameterError  # noqa: E402
from t3kr.experiments.tuning import Evaluation, TuneSettings, search_space, start_gains, tune  # noqa: E402
from t3kr.experiments.tuning.figures import plot_best_so_far  # noqa: E402
from t3kr.experiments.tuning.runner import BUDGET_REFERENCE, TORQUE_BUDGET  # noqa: E402
from t3kr.experiments.tuning.space import check_within, from_search, to_search  # noqa: E402
from t3kr.experiments.tuning.study import BUDGET, EVALUATED, open_storage, still_improving  # noqa: E402
from t3kr.experiments.tuning.training import draw_samples, make_spec  # noqa: E402

SAMPLES = draw_samples(make_spec({"scenario": 1, "samples": 2, "vary": {"noise_std": {"loguniform": [1e-7, 1e-5]}}}))


def toy(controller, gains, samples):
    """A bowl in the log search coordinates, minimum at 2× the start's; torque noise 1 + 0.1 ln λ."""
    start, point = to_search(controller, start_gains(controller)), to_search(controller, gains)
    distance = sum(math.log(value / (2.0 * start[name])) ** 2 for name, value in point.items())
    lam = gains.get("lam", 150.0)
    return Evaluation(tuple(0.01 + distance for _ in samples), tuple(1.0 + 0.1 * math.log(lam) for _ in samples),
                      None, 0.0)  # fmt: skip


def run(out, settings, evaluate_fn=toy, **options):
    return tune(out, settings, SAMPLES, evaluate_fn=evaluate_fn, storage=str(out / "study.log"), **options)


def load(out, name):
    return optuna.load_study(study_name=name, storage=open_storage(str(out / "study.log")))


# --- the torque budget -------------------------------------------------------------------


def test_the_default_budget_is_a_factor_of_ff_rises_table2_noise_and_is_recorded(tmp_path):
    result = run(tmp_path, TuneSettings(("IRC",), 3, sampler="random"))
    reference = toy(BUDGET_REFERENCE, start_gains(BUDGET_REFERENCE), SAMPLES).aggregate()[1]
    budget = result["torque_budget"]
    assert budget["max_torque_noise_nm"] == pytest.approx(TORQUE_BUDGET * reference)
    assert budget["reference"] == "FF-RISE" and budget["reference_torque_noise_nm"] == pytest.approx(reference)
    assert json.loads((tmp_path / "tuning.json").read_text())["torque_budget"] == budget
    assert load(tmp_path, "IRC").user_attrs[BUDGET] == budget  # kept with the study
    assert result["controllers"]["IRC"]["table2_feasible"]


def test_an_absolute_budget_replaces_the_factor_and_none_switches_it_off(tmp_path):
    settings = TuneSettings(("IRC",), 2, sampler="random", max_torque_noise=2.0)
    assert settings.torque_budget is None
    assert run(tmp_path / "a", settings)["torque_budget"]["max_torque_noise_nm"] == 2.0
    off = run(tmp_path / "b", TuneSettings(("IRC",), 2, sampler="cmaes", torque_budget=None))
    assert off["torque_budget"]["max_torque_noise_nm"] is None
    assert all(not trial.constraints for trial in load(tmp_path / "b", "IRC").trials)
    with pytest.raises(ParameterError, match="torque-budget"):
        TuneSettings(("IRC",), 2, torque_budget=-1.0)


def test_a_trial_over_the_budget_is_never_chosen_and_tpe_sees_it_infeasible(tmp_path, monkeypatch):
    from optuna.samplers._tpe import sampler as tpe

    seen: dict[int, bool] = {}  # trial number -> infeasible, as TPE classifies it
    split = tpe._split_trials

    def spying(study, trials, n_below):
        seen.update({trial.number: tpe._get_infeasible_trial_score(trial) > 0 for trial in trials})
        return split(study, trials, n_below)

    monkeypatch.setattr(tpe, "_split_trials", spying)
    # Factor 1: λ <= 150 (Table 2's) is feasible; the bowl's minimum (λ = 300) is not.
    result = run(tmp_path, TuneSettings(("FF-RISE",), 16, sampler="tpe", torque_budget=1.0))
    limit = result["torque_budget"]["max_torque_noise_nm"]
    entry = result["controllers"]["FF-RISE"]
    assert entry["train_torque_noise_nm"] <= limit and entry["tuned"]["lam"] <= 150.0 * (1 + 1e-12)
    over = {t.number for t in load(tmp_path, "FF-RISE").trials if t.user_attrs[EVALUATED]["torque_noise_nm"] > limit}
    assert over and entry["infeasible"] == len(over)
    assert {number for number, infeasible in seen.items() if infeasible} == over & set(seen)
    assert over & set(seen)  # TPE was given infeasible trials after its start-up
    for trial in load(tmp_path, "FF-RISE").trials:
        assert (trial.constraints["torque_noise_nm"] > 0) == (trial.number in over)


def test_cmaes_with_the_default_budget_is_refused():
    with pytest.raises(ParameterError, match="no-torque-budget"):
        from t3kr.experiments.tuning.study import make_sampler

        make_sampler("cmaes", "rmse", 0, {}, constrained=TuneSettings(("IRC",), 1).constrained)


# --- completed trials -------------------------------------------------------------------


def diverging_unless(keep):
    def evaluate(controller, gains, samples):
        if controller == BUDGET_REFERENCE or keep(gains):
            return toy(controller, gains, samples)
        return Evaluation((), (), "sample 0: toy divergence", 0.0)

    return evaluate


def test_diverged_trials_do_not_count_and_are_capped(tmp_path):
    evaluate = diverging_unless(lambda gains: gains["lam"] < 100.0)
    result = run(tmp_path, TuneSettings(("IRC",), 40, sampler="random", max_failed=5), evaluate_fn=evaluate)
    entry = result["controllers"]["IRC"]
    assert entry["failed"] == 5 and not entry["reached_trials"] and entry["trials"] < 40  # capped exactly
    assert entry["evaluated"] == entry["trials"] + 5 and "did not" not in entry["stopped"]
    assert "5 diverged" in entry["stopped"] and "of 40 completed" in entry["stopped"]
    failed = [t for t in load(tmp_path, "IRC").trials if t.state == optuna.trial.TrialState.FAIL]
    assert all("toy divergence" in t.user_attrs[EVALUATED]["diverged"] for t in failed)
    assert len(entry["best_so_far"]) == entry["trials"]


def test_resume_is_exact_in_completed_trials_and_keeps_the_budget(tmp_path):
    calls = []

    def counting(controller, gains, samples):
        calls.append(controller)
        return diverging_unless(lambda g: g["lam"] < 400.0)(controller, gains, samples)

    first = run(tmp_path, TuneSettings(("IRC", "FF-RISE"), 4, sampler="random", max_failed=50), evaluate_fn=counting)
    assert {entry["trials"] for entry in first["controllers"].values()} == {4}
    before = {name: [t.params for t in load(tmp_path, name).trials] for name in ("IRC", "FF-RISE")}
    calls.clear()
    again = run(tmp_path, TuneSettings(("IRC", "FF-RISE"), 9, sampler="random", max_failed=50), evaluate_fn=counting,
                resume=True)  # fmt: skip
    assert {entry["trials"] for entry in again["controllers"].values()} == {9}
    assert again["torque_budget"] == first["torque_budget"]
    assert len(calls) == sum(entry["evaluated"] for entry in again["controllers"].values()) - sum(
        entry["evaluated"] for entry in first["controllers"].values()
    )  # the trials only: the budget was not measured again
    for name, params in before.items():
        assert [t.params for t in load(tmp_path, name).trials][: len(params)] == params


# --- torque-equivalent coordinates -------------------------------------------------------


def test_irc_and_ff_rise_have_equal_torque_equivalent_ranges():
    irc, rise = search_space("IRC"), search_space("FF-RISE")
    assert irc["(Ks+1)/alpha"] == rise["Ks+1"] and (rise["Ks+1"].low, rise["Ks+1"].high) == (2.0, 1001.0)
    assert irc["beta/alpha"] == rise["beta"]
    assert irc["lam"] == rise["lam"] and irc["Lambda"] == rise["Lambda"]
    assert search_space("IRC-alg") == irc
    ipid, pd = search_space("iPID"), search_space("PD")
    assert ipid["Kp/alpha"] == pd["Kp"] and ipid["Kd/alpha"] == pd["Kd"]
    assert search_space("FF-ST-SMC")["K1"] == rise["Ks+1"] and search_space("FF-ST-SMC")["K3"] == rise["beta"]


@pytest.mark.parametrize("name", ["IRC", "IRC-alg", "FF-RISE", "iPID", "FF-ST-SMC", "PD", "CT"])
def test_the_coordinates_round_trip_and_hold_the_start(name):
    start = start_gains(name)
    assert from_search(name, to_search(name, start)) == pytest.approx(start, rel=1e-14)
    check_within(name, start)
    rng = np.random.default_rng(0)
    space = search_space(name)
    for _ in range(50):  # anywhere in the box, the corners included: the gains are valid
        point = {key: float(np.exp(rng.uniform(math.log(b.low), math.log(b.high)))) for key, b in space.items()}
        for key in rng.choice(list(space), size=2):
            point[key] = space[key].low if rng.random() < 0.5 else space[key].high
        gains = from_search(name, point)
        assert to_search(name, gains) == pytest.approx(point, rel=1e-12)
        if name.startswith("IRC"):
            IrcGains(**gains)


def test_irc_gains_accept_ks_above_minus_one():
    assert IrcGains(Ks=-0.8).Ks == -0.8  # (Ks + 1)/α = 2 at α = 0.1
    with pytest.raises(ParameterError, match="Ks must be > -1"):
        IrcGains(Ks=-1.0)


def test_a_plugin_declares_coordinates_the_same_way():
    class Scaled:
        name = "scaled"
        GAIN_SPACE = {"kp": (10.0, 1e6), "b0": (0.1, 10.0)}
        SEARCH_COORDINATES = {"kp": ("b0", 0.0)}

        def __init__(self, model=None, kp=100.0, b0=1.0): ...
        def reset(self, reference): ...
        def step(self, k, q, qd): ...

    assert search_coordinates(Scaled) == {"kp": ("b0", 0.0)}

    class Bad(Scaled):
        SEARCH_COORDINATES = {"kp": ("kd", 0.0)}

    with pytest.raises(ParameterError, match="divides by 'kd'"):
        search_coordinates(Bad)


# --- convergence ---------------------------------------------------------------------------


def test_still_improving_on_hand_made_curves():
    assert not still_improving([])
    assert not still_improving([None, None, None])
    assert still_improving([None, None, 3.0])  # the first feasible trial came in the last third
    assert still_improving([5.0, 4.0, 3.0, 2.0, 1.9, 1.8])  # 2.0 -> 1.8 over the last 2
    assert not still_improving([5.0, 4.0, 3.0, 2.0, 2.0, 1.995])  # 0.25 %: flat
    assert not still_improving([4.0] * 9)
    assert still_improving([4.0] * 6 + [3.9, 3.9, 3.9])  # 2.5 % over the last 3 of 9


def test_the_results_hold_the_best_so_far_curve(tmp_path):
    result = run(tmp_path, TuneSettings(("IRC",), 6, sampler="random", torque_budget=None, max_torque_noise=1.4))
    entry = result["controllers"]["IRC"]
    curve = entry["best_so_far"]
    assert len(curve) == entry["trials"] == 6
    finite = [value for value in curve if value is not None]
    assert finite == sorted(finite, reverse=True) and finite[-1] == pytest.approx(entry["train_rmse_x_mm"])
    assert entry["still_improving"] == still_improving(curve)


def test_plot_best_so_far_draws_several_seeds(tmp_path):
    path = plot_best_so_far(
        {"IRC": {0: [None, 3.0, 2.0], 1: [4.0, 4.0, 1.0]}, "FF-RISE": {0: [2.0, 2.0, 1.5]}}, tmp_path / "b.png"
    )
    assert path.is_file() and path.stat().st_size > 1000
