import numpy as np
import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.campaign.runner import run_sample
from t3kr.experiments.campaign.sampling import sample_conditions
from t3kr.experiments.campaign.spec import CampaignSpec

BASE = {
    "scenario": 1,
    "controllers": ["FF-RISE", "FF-ST-SMC"],
    "samples": 50,
    "seed": 7,
    "vary": {"plate_inertia_error": {"uniform": [-0.25, 0.25]}, "noise_std": {"loguniform": [1e-7, 1e-5]}},
    "fixed": {"duration": 0.05},
}


def test_a_sample_depends_only_on_seed_and_index():
    spec = CampaignSpec.from_dict(BASE)
    again = CampaignSpec.from_dict({**BASE, "samples": 80, "controllers": ["IRC"]})
    for index in (0, 13, 49):
        first, second = sample_conditions(spec, index), sample_conditions(again, index)
        assert first.values == second.values and first.noise_seed == second.noise_seed
        assert first.conditions == second.conditions
    assert sample_conditions(spec, 1).values != sample_conditions(spec, 2).values
    assert sample_conditions(CampaignSpec.from_dict({**BASE, "seed": 8}), 0).values != sample_conditions(spec, 0).values


def test_adding_a_varied_field_does_not_change_the_others_draws():
    more = {**BASE, "vary": {**BASE["vary"], "forearm_inertia_error": {"normal": [0.0, 0.1]}}}
    one, two = CampaignSpec.from_dict(BASE), CampaignSpec.from_dict(more)
    for index in range(5):
        first, second = sample_conditions(one, index), sample_conditions(two, index)
        assert second.values["plate_inertia_error"] == first.values["plate_inertia_error"]
        assert second.noise_seed == first.noise_seed


def test_draws_follow_their_distributions():
    spec = CampaignSpec.from_dict({**BASE, "samples": 400})
    values = np.array([[sample_conditions(spec, i).values[key] for key in spec.vary] for i in range(400)])
    assert values[:, 0].min() >= -0.25 and values[:, 0].max() < 0.25
    assert abs(values[:, 0].mean()) < 0.03  # uniform on ±0.25: std of the mean 0.007
    logs = np.log10(values[:, 1])
    assert logs.min() >= -7 and logs.max() <= -5 and abs(logs.mean() + 6) < 0.1


def test_every_controller_of_a_sample_runs_on_the_same_conditions_and_noise():
    spec = CampaignSpec.from_dict(BASE)
    sample = sample_conditions(spec, 3)
    rows = run_sample(spec, sample, spec.controllers)
    assert [row["noise_seed"] for row in rows] == [sample.noise_seed] * 2
    assert all(row["plate_inertia_error"] == sample.values["plate_inertia_error"] for row in rows)
    assert all(row["status"] == "ok" for row in rows)
    # rerunning a sample reproduces it exactly; another sample differs
    assert run_sample(spec, sample, ("FF-RISE",))[0]["rmse_x_mm"] == rows[0]["rmse_x_mm"]
    assert run_sample(spec, sample_conditions(spec, 4), ("FF-RISE",))[0]["rmse_x_mm"] != rows[0]["rmse_x_mm"]


def test_an_impossible_draw_is_a_failed_row_naming_the_sample():
    spec = CampaignSpec.from_dict({**BASE, "vary": {"forearm_inertia_error": {"normal": [-0.9, 0.5]}}})
    bad = next(sample_conditions(spec, i) for i in range(50) if sample_conditions(spec, i).conditions is None)
    row = run_sample(spec, bad, ("FF-RISE",))[0]
    assert row["status"] == "failed" and f"sample {bad.index}" in row["error"]
    with pytest.raises(ParameterError, match="sample index"):
        sample_conditions(spec, 50)
