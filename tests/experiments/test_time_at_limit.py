"""`Indices.time_at_limit`: the share of control samples at which some joint is at its torque limit."""

import csv
import dataclasses
import math

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.presets import preset_conditions
from t3kr.experiments.run import Run
from t3kr.experiments.scenarios import Conditions, Scenario


def synthetic_run(tau: np.ndarray, metadata: dict) -> Run:
    n_samples, n = tau.shape
    joints = np.zeros((n_samples, n))
    poses = np.zeros((n_samples, 4))
    return Run(
        t=np.arange(n_samples) * 1e-3, q_d=joints, qd_d=joints, qdd_d=joints, q=joints, qd=joints,
        q_meas=joints, tau=tau, X_d=poses, X=poses, Xd=poses, payload=np.zeros(n_samples),
        release_times=np.zeros(0), release_states=np.zeros((0, 8)), metadata=metadata,
    )  # fmt: skip


def ten_samples() -> np.ndarray:
    tau = np.full((10, 2), 1.0)
    tau[2, 0] = 10.0  # exactly at joint 1's limit
    tau[6, 1] = -7.5  # beyond joint 2's limit, negative
    tau[8, 0] = 9.99  # below the limit: not counted
    return tau


def test_two_of_ten_samples_at_or_beyond_the_limit_give_one_fifth():
    run = synthetic_run(ten_samples(), {"torque_limit_nm": [10.0, 5.0]})
    assert run.indices().time_at_limit == pytest.approx(0.2)


def test_a_clipped_sample_within_the_relative_tolerance_counts_and_one_number_is_every_joint_limit():
    tau = ten_samples()
    tau[4, 1] = 10.0 * (1.0 - 1e-12)  # a limit's round-off
    assert synthetic_run(tau, {"torque_limit_nm": 10.0}).indices().time_at_limit == pytest.approx(0.2)


def test_a_joint_without_a_limit_never_counts_and_no_limit_at_all_is_nan():
    assert synthetic_run(ten_samples(), {"torque_limit_nm": [None, 5.0]}).indices().time_at_limit == pytest.approx(0.1)
    assert math.isnan(synthetic_run(ten_samples(), {}).indices().time_at_limit)
    assert math.isnan(synthetic_run(ten_samples(), {"torque_limit_nm": [None, None]}).indices().time_at_limit)


def test_an_old_scenario_run_falls_back_on_its_conditions_limit():
    metadata = {"scenario": 1, "conditions": {"torque_limit_nm": 5.0}}
    assert synthetic_run(ten_samples(), metadata).indices().time_at_limit == pytest.approx(0.3)
    assert math.isnan(synthetic_run(ten_samples(), {"conditions": {"torque_limit_nm": 5.0}}).indices().time_at_limit)


@pytest.mark.parametrize("limit", [[10.0], [10.0, -1.0], [10.0, math.inf], "ten"])
def test_a_malformed_limit_is_a_parameter_error(limit):
    with pytest.raises(ParameterError, match="torque_limit_nm"):
        synthetic_run(ten_samples(), {"torque_limit_nm": limit}).indices()


def test_single_and_lockstep_engines_agree_with_saturation_on():
    task = dataclasses.replace(Scenario(1, preset_conditions("realistic", duration=0.2)).task(), torque_limit=60.0)
    single, lockstep = (task.run("PD", seed=0, engine=engine) for engine in ("single", "lockstep"))
    assert single.metadata["torque_limit_nm"] == [60.0] * 4 == lockstep.metadata["torque_limit_nm"]
    assert 0.1 < single.indices().time_at_limit < 1.0
    assert single.indices().time_at_limit == lockstep.indices().time_at_limit


def test_a_scenario_run_and_a_closed_loop_robot_record_their_limits():
    from t3kr.engine.loading import load_closed_loop
    from t3kr.experiments.joint_task import rest_to_rest_task
    from t3kr.model.example_robots import example_path

    scenario = Scenario(1, Conditions(duration=0.05))
    assert scenario.run("PD").metadata["torque_limit_nm"] == [scenario.torque_limit] * 4
    five_bar = load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))
    task = rest_to_rest_task(five_bar, [[0.0, 0.0], [0.2, -0.1]], 0.05)
    run = task.run("PD")
    assert run.metadata["torque_limit_nm"] == [50.0, 50.0]  # the URDF's effort limits
    assert run.indices().time_at_limit == 0.0 and "time_at_limit" in task.indices


def test_reproduce_tables_give_torque_noise_and_time_at_limit(tmp_path):
    from t3kr.jobs.reproduce import reproduce

    out = tmp_path / "out"
    results = reproduce(
        out, seeds=1, conditions=Conditions(duration=0.1), scenarios=(1,), controllers=("PD",),
        figures=False, replays=False,
    )  # fmt: skip
    at_limit = results["scenarios"]["1"]["PD"]["time_at_limit"]
    assert 0.0 < at_limit < 1.0  # saturation off: PD's demand exceeds the 28.9 N·m of no reducer
    table = (out / "table.md").read_text()
    assert "| torque noise [N·m] | time at limit |" in table and f"| {100 * at_limit:.1f} % |" in table
    with (out / "table.csv").open() as handle:
        row = next(csv.DictReader(handle))
    assert float(row["time_at_limit"]) == pytest.approx(at_limit) and float(row["torque_noise_nm"]) > 0.0


def test_a_campaign_row_has_time_at_limit_and_an_older_folder_reads_it_as_null(tmp_path):
    pytest.importorskip("scipy")
    from t3kr.experiments.campaign.results import RUNS, prepare_folder, read_table, schema
    from t3kr.experiments.campaign.runner import run_sample
    from t3kr.experiments.campaign.sampling import sample_conditions
    from t3kr.experiments.campaign.spec import CampaignSpec
    from t3kr.experiments.campaign.statistics import summarize

    spec = CampaignSpec.from_dict(
        {"scenario": 1, "controllers": ["PD"], "samples": 1, "seed": 0, "fixed": {"duration": 0.05}}
    )
    (row,) = run_sample(spec, sample_conditions(spec, 0), ("PD",))
    assert row["status"] == "ok" and 0.0 <= row["time_at_limit"] <= 1.0
    summary = summarize(pa.Table.from_pylist([row], schema=schema(spec)), "PD")
    assert summary["per_controller"]["time_at_limit"]["PD"]["mean"] == pytest.approx(row["time_at_limit"])
    assert summary["per_controller"]["torque_noise_nm"]["PD"]["median"] == pytest.approx(row["torque_noise_nm"])
    # A folder written before the column existed: it resumes, and its rows read the column as null.
    prepare_folder(tmp_path / "old", spec, resume=False)
    old = {key: value for key, value in row.items() if key != "time_at_limit"}
    old_schema = pa.schema([field for field in schema(spec) if field.name != "time_at_limit"])
    pq.write_table(pa.Table.from_pylist([old], schema=old_schema), tmp_path / "old" / RUNS / "part-old.parquet")
    prepare_folder(tmp_path / "old", spec, resume=True)
    table = read_table(tmp_path / "old", schema(spec))
    assert table.column("time_at_limit").to_pylist() == [None]
    assert summarize(table, "PD")["per_controller"]["time_at_limit"]["PD"]["valued"] == 0


def test_heldout_rows_and_the_report_give_time_at_limit():
    pytest.importorskip("optuna")
    from t3kr.experiments.tuning.heldout import describe, heldout_rows
    from t3kr.experiments.tuning.parallel import InProcess
    from t3kr.experiments.tuning.training import draw_samples, make_spec

    samples = draw_samples(make_spec({"scenario": 1, "samples": 2, "fixed": {"duration": 0.05}}))
    for engine in ("lockstep", "single"):
        rows = heldout_rows(InProcess(), {"PD": ("PD", {})}, samples, engine)
        shares = [row["time_at_limit"] for row in rows]
        assert len(shares) == 2 and all(0.0 <= share <= 1.0 for share in shares)
    assert describe(rows, "PD")["mean_time_at_limit"] == pytest.approx(np.mean(shares))
