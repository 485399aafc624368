import math

import numpy as np
import pytest

from t3kr.errors import DivergenceError
from t3kr.experiments.campaign.figures import main_factors
from t3kr.experiments.campaign.results import RUNS, append_rows, compact, prepare_folder, read_table, schema
from t3kr.experiments.campaign.runner import run_sample, scenario_for
from t3kr.experiments.campaign.sampling import sample_conditions
from t3kr.experiments.campaign.spec import CampaignSpec

SPEC = CampaignSpec.from_dict(
    {
        "scenario": 1,
        "controllers": ["IRC", "FF-RISE"],
        "samples": 3,
        "seed": 0,
        "vary": {"noise_std": {"uniform": [0, 1e-6]}},
    }
)


def row(sample, controller, rmse):
    return {
        "sample": sample,
        "controller": controller,
        "status": "ok",
        "rmse_x_mm": rmse,
        "noise_std": 1e-7,
        "diverged_at_s": math.nan,
        "error": "",
        "landing_error_mm": [],
    }


def test_parts_read_as_one_table_in_spec_order_and_compaction_keeps_every_row_once(tmp_path, comparable):
    prepare_folder(tmp_path / "c", SPEC, resume=False)
    table_schema = schema(SPEC)
    append_rows(tmp_path / "c", [row(1, "FF-RISE", 2.0), row(1, "IRC", 1.0)], table_schema)
    append_rows(tmp_path / "c", [row(0, "IRC", 0.5)], table_schema)
    append_rows(tmp_path / "c", [row(0, "IRC", 0.5)], table_schema)  # as if a compaction had stopped half-way
    table = read_table(tmp_path / "c", table_schema, SPEC.controllers)
    assert list(zip(table["sample"].to_pylist(), table["controller"].to_pylist(), strict=True)) == [
        (0, "IRC"),
        (1, "IRC"),
        (1, "FF-RISE"),
    ]
    compact(tmp_path / "c", table_schema)
    assert len(list((tmp_path / "c" / RUNS).glob("part-*.parquet"))) == 1
    assert comparable(read_table(tmp_path / "c", table_schema, SPEC.controllers)) == comparable(table)


def test_a_stale_temporary_part_is_ignored_and_removed_on_resume(tmp_path):
    prepare_folder(tmp_path / "c", SPEC, resume=False)
    (tmp_path / "c" / RUNS / ".part-x.parquet.tmp").write_bytes(b"half a file")
    assert read_table(tmp_path / "c").num_rows == 0
    prepare_folder(tmp_path / "c", SPEC, resume=True)
    assert not list((tmp_path / "c" / RUNS).glob(".part-*"))
    with pytest.raises(FileExistsError, match="not empty"):
        prepare_folder(tmp_path / "c", SPEC, resume=False)


def test_main_factors_find_a_v_shaped_effect_first():
    rng = np.random.default_rng(0)
    n = 200
    signed, noise = rng.uniform(-0.25, 0.25, n), rng.uniform(0, 1, n)
    table = {
        "sample": list(range(n)),
        "controller": ["B"] * n,
        "status": ["ok"] * n,
        "rmse_x_mm": list(0.4 + 10 * np.abs(signed) + 0.01 * rng.normal(size=n) ** 2),
        "signed": list(signed),
        "noise": list(noise),
    }
    (first, eta2, controller), (second, eta2_noise, _) = main_factors(table, ["noise", "signed"])
    assert (first, controller, second) == ("signed", "B", "noise")
    assert eta2 > 0.6 and eta2_noise < 0.1


def test_a_diverged_run_is_a_row_with_the_time_the_simulator_gave():
    spec = CampaignSpec.from_dict(
        {
            "scenario": 1,
            "controllers": ["IRC"],
            "samples": 1,
            "seed": 0,
            "gains": {"IRC": {"alpha": 0.1}},  # an estimator gain far below the stable band
            "fixed": {"duration": 0.08},
        }
    )
    sample = sample_conditions(spec, 0)
    with pytest.raises(DivergenceError) as raised:
        scenario_for(spec.scenario, sample.conditions).run("IRC", seed=sample.noise_seed, alpha=0.1)
    (row,) = run_sample(spec, sample, spec.controllers)
    assert row["status"] == "diverged"
    assert raised.value.time is not None and 0.0 < raised.value.time < 0.08
    assert row["diverged_at_s"] == raised.value.time
    assert row["error"].startswith(raised.value.headline) and math.isnan(row["rmse_x_mm"])  # from its fields
