"""The README's and the docs' result tables are what their committed records give, on today's code.

Every results table sits between `<!-- table VIEW RECORD ... -->` and `<!-- end table -->`
(`t3kr.jobs.published`). This test fails when a table was edited by hand, when a record was
regenerated without rendering the tables again (`python -m t3kr.jobs.published`), or when the
code a record's study runs has changed since it was made: regenerate the record with the
command in its provenance, then render.
"""

from pathlib import Path

import pytest

from t3kr.jobs.published import START, stale

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PUBLISHED = [path for path in PAGES if any(START.match(line.strip()) for line in path.read_text().splitlines())]


def test_the_results_are_published_from_records():
    names = {path.relative_to(ROOT).as_posix() for path in PUBLISHED}
    assert {"README.md", "docs/results.md", "docs/campaigns.md", "docs/plant_effects.md"} <= names


@pytest.mark.parametrize("path", PUBLISHED, ids=[path.relative_to(ROOT).as_posix() for path in PUBLISHED])
def test_a_published_table_is_its_records(path):
    assert stale(path) == []
