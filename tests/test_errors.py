"""`DivergenceError` carries its data and makes its message from them."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from t3kr.errors import DivergenceError, T3KRError
from t3kr.jobs.reproduce import _divergence_headline


def test_a_message_only_divergence_error_still_works():
    error = DivergenceError("the plant diverged (non-finite state)")
    assert str(error) == error.reason == error.headline == "the plant diverged (non-finite state)"
    assert error.time is None and error.q is None and error.run is None and error.detail is None
    assert isinstance(error, T3KRError) and isinstance(error, RuntimeError)
    with pytest.raises(DivergenceError, match="non-finite"):
        raise error


def test_the_message_is_made_from_the_fields():
    error = DivergenceError(
        "irc diverged",
        time=0.351,
        q=[1.0, 2.0],
        qd=np.array([0.5, -0.25]),
        tau=np.array([28.9, np.inf]),
        detail="joint error 0.501 rad > 0.5 rad",
    )
    assert str(error) == (
        "irc diverged at t = 0.3510 s: q = [1. 2.] rad, q̇ = [ 0.5  -0.25] rad/s, τ = [28.9  inf] N·m "
        "(joint error 0.501 rad > 0.5 rad)"
    )
    assert error.headline == "irc diverged at t = 0.3510 s"
    assert error.time == 0.351 and error.q.dtype == float and np.array_equal(error.qd, [0.5, -0.25])
    assert str(DivergenceError("x", pose=np.zeros(4))) == "x: X = [0. 0. 0. 0.]"


def test_the_fields_are_copies():
    q = np.array([1.0, 2.0])
    error = DivergenceError("x", q=q)
    q[0] = 5.0
    assert error.q[0] == 1.0


def test_the_fields_survive_pickling_and_a_note():
    error = DivergenceError("ff-rise diverged", time=0.2, tau=np.ones(4), run={"a run": 1}, detail="why")
    copy = pickle.loads(pickle.dumps(error))
    assert str(copy) == str(error) and copy.time == 0.2 and np.array_equal(copy.tau, np.ones(4))
    assert copy.run == {"a run": 1} and copy.detail == "why"
    noted = error.with_note("saved in run.npz")
    assert noted.detail == "why; saved in run.npz" and noted.run is error.run and noted.headline == error.headline
    assert str(noted).endswith("(why; saved in run.npz)")
    assert DivergenceError("x").with_note("n").detail == "n"


def test_reproduce_lists_a_divergence_by_its_recorded_fields():
    new = {"time_s": 0.351, "reason": "irc diverged", "message": "irc diverged at t = 0.3510 s: q = [...] (...)"}
    assert _divergence_headline("IRC", new) == "irc diverged at t = 0.3510 s"
    old = {"time_s": 0.351, "message": "irc diverged at t = 0.3510 s: q = [1. 2.] rad"}  # saved by an older version
    assert _divergence_headline("IRC", old) == old["message"]
    assert _divergence_headline("IRC", None) == "IRC diverged at t = 0"


def test_the_tuning_objective_reports_a_divergence_by_its_fields(monkeypatch):
    pytest.importorskip("t3kr.experiments.campaign.runner")  # the campaign extra
    from t3kr.experiments.scenarios import Conditions
    from t3kr.experiments.tuning.objective import evaluate
    from t3kr.experiments.tuning.training import Sample

    class Diverging:
        def run(self, controller, seed, **gains):
            raise DivergenceError("irc diverged", time=0.25, q=np.ones(4), detail="joint error 0.6 rad > 0.5 rad")

    monkeypatch.setattr(Sample, "task", lambda self: Diverging())
    evaluation = evaluate("IRC", {}, [Sample(3, 1, Conditions(), 0, {})])
    assert evaluation.diverged == "sample 3: irc diverged at t = 0.2500 s"
