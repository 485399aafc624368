"""examples/campaign.toml validates and runs on a shortened setting (in process, no cluster)."""

import dataclasses
from pathlib import Path

import pytest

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


def test_the_realistic_example_reads_the_realistic_preset():
    spec = load_spec(EXAMPLE.with_name("campaign_realistic.toml"))
    assert spec.preset == "realistic" and spec.base_conditions().delay_periods == 1
    assert spec.base_conditions().inertia_error == 1.0 and set(spec.vary) > set(load_spec(EXAMPLE).vary)
    # Around the preset's drives: friction and current loop ±30% of its values.
    for name in ("friction_coulomb", "friction_viscous", "current_bandwidth_hz"):
        low, high = spec.vary[name].parameters
        assert low == pytest.approx(0.7 * getattr(spec.base_conditions(), name)), name
        assert high == pytest.approx(1.3 * getattr(spec.base_conditions(), name)), name


def test_the_example_campaigns_vary_the_true_plant_and_the_model():
    for name in ("campaign.toml", "campaign_realistic.toml", "tune.toml", "tune_realistic.toml"):
        spec = load_spec(EXAMPLE.with_name(name))
        roles = {key: spec.roles()[key] for key in spec.vary}
        assert {"plant", "model"} <= set(roles.values()), name
        assert roles["plant_plate_mass_error"] == "plant" and roles["plate_inertia_error"] == "model"
