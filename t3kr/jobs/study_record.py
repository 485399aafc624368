"""A study's record: its tables and the provenance of the code that made them.

Study scripts (`studies/*.py`) write their tables with `write_study_record`; the docs' `study`
tables are rendered from them (`t3kr.jobs.published`). This module is kept apart from the
renderer so that a change to how tables are rendered does not age the studies' records.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from t3kr.experiments.provenance import provenance


def repository_root(path: Path) -> Path:
    """The folder holding `.git` above `path`, or the current folder."""
    for folder in [Path(path).resolve().parent, *Path(path).resolve().parents]:
        if (folder / ".git").exists():
            return folder
    return Path.cwd()


def write_study_record(path: Path, script: str, tables: dict[str, tuple[list[str], list[list]]]) -> Path:
    """Write a study's tables as a record for `study` views: {name: (columns, rows of cells)}.

    Args:
        path: the record (JSON), e.g. studies/realism/effects.json; its folder is created.
        script: the study script (its path; stored relative to the repository root, which
            its provenance digest starts from).
        tables: the tables, each its column names and rows (cells as text or numbers).
    """
    path = Path(path)
    root = repository_root(Path(script))
    entry = Path(script).resolve().relative_to(root).as_posix()
    record = {
        "provenance": provenance([entry], command=f"python {entry} " + " ".join(sys.argv[1:]), root=root),
        "tables": {name: {"columns": list(columns), "rows": [list(row) for row in rows]}
                   for name, (columns, rows) in tables.items()},
    }  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=2, default=str) + "\n", encoding="utf-8")
    return path
