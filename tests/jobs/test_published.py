"""Published tables: rendered from their records, and a hand edit or an old record is caught."""

import json
from pathlib import Path

import pytest

from t3kr.errors import ParameterError
from t3kr.jobs.published import main, render, stale
from t3kr.jobs.study_record import write_study_record

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = '''"""A study."""
from t3kr import checks

print(checks.positive("x", 1.0))
'''


def study_page(tmp_path):
    (tmp_path / ".git").mkdir()  # the repository root of the page and the record
    script = tmp_path / "studies" / "toy.py"
    script.parent.mkdir()
    script.write_text(SCRIPT)
    write_study_record(tmp_path / "studies" / "toy" / "record.json", str(script),
                       {"main": (["case", "RMSE_x [mm]"], [["a", 0.5], ["b", 1.25]])})  # fmt: skip
    page = tmp_path / "page.md"
    page.write_text("# Results\n\n<!-- table study studies/toy/record.json main -->\n<!-- end table -->\n\nAfter.\n")
    return page, script


def test_a_table_is_rendered_from_its_record(tmp_path):
    page, _ = study_page(tmp_path)
    assert stale(page) == [f"{page}: a table differs from its record (render it)"]
    assert render(page) == []
    text = page.read_text()
    assert "| case | RMSE_x [mm] |\n|---|---|\n| a | 0.5 |\n| b | 1.25 |\n<!-- end table -->\n\nAfter." in text
    assert stale(page) == []
    record = json.loads((tmp_path / "studies" / "toy" / "record.json").read_text())
    assert record["provenance"]["entries"] == ["studies/toy.py"]


def test_a_hand_edited_table_is_caught(tmp_path):
    page, _ = study_page(tmp_path)
    render(page)
    page.write_text(page.read_text().replace("| b | 1.25 |", "| b | 1.20 |"))
    assert stale(page) == [f"{page}: a table differs from its record (render it)"]
    assert main(["--check", str(page)]) == 1


def test_a_record_older_than_its_code_is_caught(tmp_path):
    page, script = study_page(tmp_path)
    render(page)
    script.write_text(SCRIPT.replace('"""A study."""', '"""The same study, documented anew."""'))
    assert stale(page) == []  # documentation is not code
    script.write_text(SCRIPT.replace("1.0", "20.0"))  # another size: a file version is (mtime, size)
    problems = stale(page)
    assert len(problems) == 1 and "made by older code" in problems[0]


def test_bad_markers_are_named(tmp_path):
    page, _ = study_page(tmp_path)
    page.write_text("<!-- table study studies/toy/record.json main -->\n")
    with pytest.raises(ParameterError, match="has no '<!-- end table -->'"):
        render(page)
    page.write_text("<!-- table nosuch x -->\n<!-- end table -->\n")
    with pytest.raises(ParameterError, match="unknown table view 'nosuch'"):
        render(page)
    page.write_text("<!-- table study studies/toy/record.json other -->\n<!-- end table -->\n")
    with pytest.raises(ParameterError, match="has no table 'other'"):
        render(page)


def test_leaderboard_views(tmp_path):
    import numpy as np

    from t3kr.experiments.leaderboard import report
    from t3kr.experiments.leaderboard.statistics import entry_statistics, win_matrix
    from t3kr.experiments.provenance import provenance

    page, script = study_page(tmp_path)
    rng = np.random.default_rng(0)
    base = rng.uniform(1.0, 2.0, size=(2, 10))
    values = {"IRC · tuned": base, "FF-RISE · tuned": 2 * base, "FF-RISE · defaults": 3 * base[:1]}
    matrices = {name: {"rmse_x_mm": v, "torque_noise_nm": v, "time_at_limit": 0 * v} for name, v in values.items()}
    board = {
        "reference": "FF-RISE · tuned",
        "entries": entry_statistics(matrices, "FF-RISE · tuned", resamples=50),
        "wins": win_matrix(values),
    }
    record = {"boards": {"b1": board}, "provenance": provenance(["studies/toy.py"], command="x", root=tmp_path)}
    (tmp_path / "lb").mkdir()
    (tmp_path / "lb" / "leaderboard.json").write_text(json.dumps(record))
    page.write_text(
        "<!-- table headline lb -->\n<!-- end table -->\n<!-- table wins lb b1 -->\n<!-- end table -->\n"
        "<!-- table leaderboard lb b1 2 -->\n<!-- end table -->\n"
    )
    assert render(page) == []
    text = page.read_text()
    assert "| b1 | IRC · tuned " in text and "| #1, " in text  # IRC is first on this board
    assert "| row beats column | IRC | FF-RISE |\n|---|---|---|\n| IRC | — | 100 % |\n| FF-RISE | 0 % | — |" in text
    ranked = text.split("<!-- table leaderboard lb b1 2 -->\n")[1].split("<!-- end table -->")[0].splitlines()
    assert len(ranked) == 4 and ranked[2].startswith("| 1 | IRC · tuned")  # header, rule, the first two
    # An entry that did not finish half its runs: +inf, written "inf" in the record.
    board["entries"]["FF-RISE · defaults"]["rmse_ci_high"] = float("inf")
    (tmp_path / "lb" / "leaderboard.json").write_text(json.dumps(report._json_ready(record)))
    page.write_text("<!-- table leaderboard lb b1 -->\n<!-- end table -->\n")
    assert render(page) == []
    assert ", inf] |" in page.read_text()
    page.write_text("<!-- table leaderboard lb -->\n<!-- end table -->\n")
    with pytest.raises(ParameterError, match="cannot render"):
        render(page)
    with pytest.raises(ParameterError, match="no board 'b2'"):
        page.write_text("<!-- table wins lb b2 -->\n<!-- end table -->\n")
        render(page)
