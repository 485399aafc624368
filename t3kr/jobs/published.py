"""The result tables the README and the docs publish, rendered from committed records.

A published table sits between two markers in a Markdown file, the first naming its view and
its record:

    <!-- table leaderboard studies/leaderboard/results paper_1 -->
    | rank | entry | ... |
    <!-- end table -->

`render(path)` rewrites every such table from its record; `stale(path)` lists the tables that
differ from what their records give, and the records whose code has changed since they were
made (`t3kr.experiments.provenance.is_current`). Record paths are relative to the repository
root (the folder of the Markdown file's `.git`, or the current folder). Views (`VIEWS`):

- `leaderboard DIR BOARD [TOP]`: a board's ranked table (`leaderboard.json`), its first TOP rows;
- `wins DIR BOARD [KIND]`: a board's win-rate matrix over its tuned (or "defaults") entries;
- `headline DIR`: one row per board: its three best entries and IRC's place;
- `campaign DIR`: a campaign's per-controller table (`summary.json`);
- `tuning DIR`: the held-out table of a tuning folder (`heldout.json`);
- `reproduce DIR`: Table 3 from a `t3kr reproduce` folder (`results.json`);
- `study FILE NAME`: table NAME of a study's record (`t3kr.jobs.study_record`).

Run `python -m t3kr.jobs.published [--check] [FILES]` (default: `README.md` and `docs/*.md`).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path

from t3kr.errors import ParameterError
from t3kr.experiments.provenance import is_current
from t3kr.jobs.study_record import repository_root

START = re.compile(r"^<!-- table (?P<view>[\w-]+) (?P<arguments>[^>]*?) -->$")
END = "<!-- end table -->"


def _number(value: float | None, digits: int = 4) -> str:
    """A number of a record (its infinities read back as floats by `_read`); — where there is none."""
    if value is None or math.isnan(value):
        return "—"
    return "inf" if math.isinf(value) else f"{value:.{digits}g}"


def _percent(value: float | None) -> str:
    return "—" if value is None else f"{100 * value:.1f} %"


def _read(folder: Path, name: str) -> dict:
    path = folder / name
    try:
        return _numbers(json.loads(path.read_text(encoding="utf-8")))
    except OSError as error:
        raise ParameterError(f"published table: cannot read its record {path}: {error.strerror or error}") from None
    except json.JSONDecodeError as error:
        raise ParameterError(f"published table: its record {path} is not JSON: {error}") from None


def _numbers(value):
    """A record with its infinities back as floats (strict JSON writes them as "inf" and "-inf")."""
    if isinstance(value, dict):
        return {key: _numbers(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_numbers(item) for item in value]
    return float(value) if value in ("inf", "-inf") else value


def _board(root: Path, folder: str, board: str) -> tuple[dict, dict]:
    """(the board, the whole record) of a leaderboard folder."""
    record = _read(root / folder, "leaderboard.json")
    if board not in record["boards"]:
        raise ParameterError(f"published table: {folder} has no board {board!r}; boards: {', '.join(record['boards'])}")
    return record["boards"][board], record


def _leaderboard(root: Path, folder: str, board: str, top: str = "0") -> tuple[list[str], dict]:
    from t3kr.experiments.leaderboard.report import ranked_table

    found, record = _board(root, folder, board)
    lines = ranked_table(found)
    return (lines[: 2 + int(top)] if int(top) else lines), record


def _wins(root: Path, folder: str, board: str, kind: str = "tuned") -> tuple[list[str], dict]:
    """The board's win-rate matrix over the entries of one kind of gains ("tuned" or "defaults")."""
    found, record = _board(root, folder, board)
    wins = found["wins"]
    names = [name for name in found["entries"] if name.endswith(f" · {kind}")]
    short = [name.removesuffix(f" · {kind}") for name in names]
    lines = ["| row beats column | " + " | ".join(short) + " |", "|---|" + "---|" * len(short)]
    for name, label in zip(names, short, strict=True):
        cells = ["—" if other == name else f"{100 * wins[name][other]:.0f} %" for other in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines, record


def _headline(root: Path, folder: str) -> tuple[list[str], dict]:
    record = _read(root / folder, "leaderboard.json")
    lines = ["| board | 1st | 2nd | 3rd | IRC · tuned |", "|---|---|---|---|---|"]
    for name, board in record["boards"].items():
        entries = list(board["entries"].items())
        cells = [f"{entry} {_number(row['median_rmse_x_mm'], 3)} mm" for entry, row in entries[:3]]
        irc = board["entries"].get("IRC · tuned")
        place = "—" if irc is None else f"#{irc['rank']}, {_number(irc['median_rmse_x_mm'], 3)} mm"
        lines.append(f"| {name} | " + " | ".join(cells + [""] * (3 - len(cells))) + f" | {place} |")
    return lines, record


def _campaign(root: Path, folder: str) -> tuple[list[str], dict]:
    record = _read(root / folder, "summary.json")
    reference = record["spec"]["reference"]
    rows = record["per_controller"]["rmse_x_mm"]
    noise = record["per_controller"].get("torque_noise_nm", {})
    limit = record["per_controller"].get("time_at_limit", {})
    paired = record["paired"]["rmse_x_mm"]
    lines = [
        f"| controller | median RMSE_x [mm] | IQR [mm] | p90 [mm] | diverged | median torque noise [N·m] | "
        f"mean time at limit | ratio to {reference} (95% CI) | win rate |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in rows.items():
        pair = paired.get(name)
        ratio = "—" if pair is None else (
            pair["undefined"] or f"{_number(pair['median_ratio'], 3)} [{_number(pair['ratio_ci_low'], 3)}, "
            f"{_number(pair['ratio_ci_high'], 3)}]"
        )  # fmt: skip
        wins = "—" if pair is None or pair["win_rate"] is None else f"{100 * pair['win_rate']:.0f} %"
        lines.append(
            f"| {name} | {_number(row['median'])} | {_number(row['iqr'], 3)} | {_number(row['p90'])} | "
            f"{_percent(row.get('divergence_rate'))} | {_number(noise.get(name, {}).get('median'), 3)} | "
            f"{_percent(limit.get(name, {}).get('mean'))} | {ratio} | {wins} |"
        )
    return lines, record


def _tuning(root: Path, folder: str) -> tuple[list[str], dict]:
    record = _read(root / folder, "heldout.json")
    lines = [
        "| gains | median RMSE_x [mm] | IQR [mm] | p90 [mm] | diverged | median torque noise [N·m] "
        "| mean time at limit |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, row in record["describe"].items():
        lines.append(
            f"| {label} | {_number(row['median'])} | {_number(row['iqr'], 3)} | {_number(row['p90'])} | "
            f"{_percent(row.get('divergence_rate'))} | {_number(row.get('median_torque_noise_nm'), 3)} | "
            f"{_percent(row.get('mean_time_at_limit'))} |"
        )
    return lines, record


def _reproduce(root: Path, folder: str) -> tuple[list[str], dict]:
    from t3kr.jobs.tables import table3_lines

    record = _read(root / folder, "results.json")
    return table3_lines(record)[0], record


def _study(root: Path, file: str, name: str) -> tuple[list[str], dict]:
    path = root / file
    record = _read(path.parent, path.name)
    if name not in record.get("tables", {}):
        raise ParameterError(
            f"published table: {file} has no table {name!r}; tables: {', '.join(record.get('tables', {}))}"
        )
    table = record["tables"][name]
    lines = ["| " + " | ".join(table["columns"]) + " |", "|" + "---|" * len(table["columns"])]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in table["rows"]]
    return lines, record


VIEWS: dict[str, Callable[..., tuple[list[str], dict]]] = {
    "study": _study,
    "leaderboard": _leaderboard,
    "headline": _headline,
    "wins": _wins,
    "campaign": _campaign,
    "tuning": _tuning,
    "reproduce": _reproduce,
}


def _rendered(path: Path) -> tuple[str, list[str]]:
    """The file with every table rendered, and the records found stale."""
    root = repository_root(path)
    lines = Path(path).read_text(encoding="utf-8").split("\n")
    out: list[str] = []
    stale: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        out.append(line)
        match = START.match(line.strip())
        i += 1
        if not match:
            continue
        end = next((j for j in range(i, len(lines)) if lines[j].strip() == END), None)
        if end is None:
            raise ParameterError(f"{path}:{i}: table marker {line.strip()!r} has no {END!r}")
        view, arguments = match["view"], match["arguments"].split()
        if view not in VIEWS:
            raise ParameterError(f"{path}:{i}: unknown table view {view!r}; views: {', '.join(VIEWS)}")
        try:
            table, record = VIEWS[view](root, *arguments)
        except ParameterError:
            raise
        except (TypeError, ValueError, KeyError) as error:  # the marker's arguments, or a record of another shape
            raise ParameterError(
                f"{path}:{i}: cannot render {line.strip()!r}: {type(error).__name__}: {error}"
            ) from None
        try:
            current = is_current(record, root)
        except ParameterError as error:
            raise ParameterError(f"{path}:{i}: the record of {' '.join(arguments)}: {error}") from None
        if not current:
            stale.append(f"{path}:{i}: {arguments[0]} was made by older code ({record['provenance']['command']})")
        out.extend(table)
        out.append(lines[end])
        i = end + 1
    return "\n".join(out), stale


def stale(path: Path) -> list[str]:
    """What is out of date in `path`: tables that differ from their records, records older than their code."""
    text, old = _rendered(path)
    changed = (
        []
        if text == Path(path).read_text(encoding="utf-8")
        else [f"{path}: a table differs from its record (render it)"]
    )
    return changed + old


def render(path: Path) -> list[str]:
    """Rewrite every table of `path` from its record; return the records found stale."""
    text, old = _rendered(path)
    if text != Path(path).read_text(encoding="utf-8"):
        Path(path).write_text(text, encoding="utf-8")
    return old


def main(argv: list[str] | None = None) -> int:
    """`python -m t3kr.jobs.published [--check] [FILES]`: render (or check) the published tables."""
    parser = argparse.ArgumentParser(description="render the README's and the docs' tables from their records")
    parser.add_argument("files", nargs="*", type=Path, help="Markdown files (default: README.md and docs/*.md)")
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if anything is out of date")
    args = parser.parse_args(argv)
    files = args.files or [Path("README.md"), *sorted(Path("docs").glob("*.md"))]
    problems = []
    for path in files:
        try:
            problems += stale(path) if args.check else render(path)
        except ParameterError as error:  # this file's tables stay as they are; the others go on
            problems.append(f"{path}: {error}")
    for problem in problems:
        print(problem, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
