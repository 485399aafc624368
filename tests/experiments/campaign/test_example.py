"""examples/campaign.toml validates and runs on a shortened setting (in process, no cluster)."""

import dataclasses
from pathlib import Path

from t3kr.experiments.campaign import load_spec
from t3kr.experiments.campaign.runner import plan_batches, run_batch

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "campaign.toml"


def test_the_example_campaign_validates_and_its_first_sample_runs():
    spec = load_spec(EXAMPLE)
    assert spec.controllers == ("IRC", "FF-RISE", "FF-ST-SMC") and spec.reference == "FF-RISE"
    assert spec.base_conditions().inertia_error == 1.0
    short = dataclasses.replace(spec, samples=1, fixed={**spec.fixed, "duration": 0.05})
    (batch,) = plan_batches(short, done=set())
    rows = run_batch(short, batch)
    assert [row["controller"] for row in rows] == list(spec.controllers)
    assert all(row["status"] == "ok" and row["rmse_x_mm"] > 0 for row in rows)
