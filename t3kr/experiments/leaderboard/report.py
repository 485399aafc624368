"""A leaderboard's records: per board its rows, statistics, figures and section of the report.

- `OUT/leaderboard.json`: the spec, every board's statistics, the provenance, the time;
- `OUT/report.md`: every board's ranked table and tuning summary;
- `OUT/BOARD/board.json`: the board's statistics, tuning summary and win matrix;
- `OUT/BOARD/heldout.csv`: every held-out run (entry, gains, seed, sample, status, indices);
- `OUT/BOARD/ecdf.png`, `best_so_far.png`, `wins.png`;
- `OUT/BOARD/tuning/GROUP/seed_S/results/`: each seed's `t3kr tune` folder (study.db, trials.csv, ...).
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np

from t3kr.experiments.records import ResultFolder


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _number(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return f"{value:.{digits}g}"


def _json_ready(value):
    """`value` with ±inf as strings and NaN as None (strict JSON has neither)."""
    if isinstance(value, float):
        if math.isnan(value):
            return None
        return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, dict):
        return {str(key): _json_ready(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(item) for item in value]
    return value


def ranked_table(board: dict) -> list[str]:
    """The board's ranked table, markdown lines."""
    reference = board["reference"]
    lines = [
        f"| rank | entry | median RMSE_x [mm] (95% CI) | ratio to {reference} (95% CI) | win rate vs it | "
        "median torque noise [N·m] | time at limit | diverged |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, row in board["entries"].items():
        ratio = "1 (reference)" if name == reference else (
            f"{_number(row['ratio_to_reference'], 3)} [{_number(row['ratio_ci_low'], 3)}, "
            f"{_number(row['ratio_ci_high'], 3)}]"
        )  # fmt: skip
        limit = row["mean_time_at_limit"]
        wins = "—" if name == reference else f"{100 * row['win_rate_vs_reference']:.0f} %"
        limit_text = "—" if limit is None else f"{100 * limit:.1f} %"
        lines.append(
            f"| {row['rank']} | {name} ({row['seeds']} seed{'s' if row['seeds'] > 1 else ''}) | "
            f"{_number(row['median_rmse_x_mm'])} [{_number(row['rmse_ci_low'])}, {_number(row['rmse_ci_high'])}] | "
            f"{ratio} | {wins} | {_number(row['median_torque_noise_nm'], 3)} | {limit_text} | "
            f"{100 * row['divergence_rate']:.0f} % |"
        )
    return lines


def tuning_lines(board: dict) -> list[str]:
    """One line per entry: completed and failed trials per seed, and whether the best still moved."""
    lines = ["| entry | completed trials per seed | failed per seed | seeds short of the budget "
             "| best still moving over the last third |", "|---|---|---|---|---|"]  # fmt: skip
    for label, seeds in board["tuning"].items():
        moving = [seed for seed, row in seeds.items() if row["still_improving"]]
        unknown = all(row["still_improving"] is None for row in seeds.values())
        short = [str(seed) for seed, row in seeds.items() if row.get("reached_trials") is False]
        lines.append(
            f"| {label} | {', '.join(str(row['completed']) for row in seeds.values())} | "
            f"{', '.join(str(row['failed']) for row in seeds.values())} | {', '.join(short) or 'none'} | "
            + ("not recorded" if unknown else (f"seeds {', '.join(map(str, moving))}" if moving else "no seed"))
            + " |"
        )
    return lines


def board_section(name: str, board: dict) -> list[str]:
    """The board's section of the report."""
    training = board["training"]
    lines = [
        f"## {name}",
        "",
        f"Training: {training.get('samples')} samples (seed {training.get('seed')}), scenario "
        f"{training.get('scenario', 'of its task')}, preset {training.get('preset')}; held-out: "
        f"{board['heldout_samples']} samples drawn with seed {board['heldout_seed']}. Intervals: hierarchical "
        "bootstrap (the tuning seeds, then the conditions). A run that did not finish counts as worse than any "
        f"that did. Torque budget {_number(board['torque_budget']['max_torque_noise_nm'], 3)} N·m "
        f"({board['torque_budget']['definition']}), the same for every entry and seed. "
        f"Board time {board['seconds']:.0f} s.",
        "",
        *ranked_table(board),
        "",
        "Tuning (every seed's study):",
        "",
        *tuning_lines(board),
        "",
        f"Figures: [`{name}/ecdf.png`]({name}/ecdf.png), [`{name}/best_so_far.png`]({name}/best_so_far.png), "
        f"[`{name}/wins.png`]({name}/wins.png).",
        "",
    ]
    return lines


def _ecdf(path, values: dict) -> None:
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7.0, 4.5))
    for name, metrics in values.items():
        flat = metrics["rmse_x_mm"].ravel()
        finished = np.sort(flat[np.isfinite(flat)])
        axes.step(finished, np.arange(1, finished.size + 1) / flat.size, where="post", label=name)
    axes.set_xscale("log")
    axes.set_xlabel("RMSE_x [mm] (held-out conditions × tuning seeds)")
    axes.set_ylabel("fraction of runs")
    axes.set_ylim(0.0, 1.02)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(path, dpi=110, format="png")
    plt.close(figure)


def _wins(path, wins: dict) -> None:
    plt = _pyplot()
    names = list(wins)
    grid = np.array([[wins[a].get(b, np.nan) if a != b else np.nan for b in names] for a in names])
    figure, axes = plt.subplots(figsize=(1.0 + 0.55 * len(names), 1.0 + 0.5 * len(names)))
    image = axes.imshow(grid, cmap="RdBu", vmin=0.0, vmax=1.0)
    axes.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
    axes.set_yticks(range(len(names)), names, fontsize=7)
    for i in range(len(names)):
        for j in range(len(names)):
            if i != j:
                axes.text(j, i, f"{grid[i, j]:.2f}", ha="center", va="center", fontsize=6)
    figure.colorbar(image, label="win rate of the row over the column")
    figure.tight_layout()
    figure.savefig(path, dpi=110, format="png")
    plt.close(figure)


def _best_so_far(path, tuning: dict) -> None:
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7.0, 4.5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, seeds) in enumerate(tuning.items()):
        for i, row in enumerate(seeds.values()):
            curve = [value for value in row["best_so_far"] if value is not None]
            axes.plot(range(1, len(curve) + 1), curve, color=colors[k % len(colors)], lw=1.0, alpha=0.8,
                      label=label if i == 0 else None)  # fmt: skip
    axes.set_yscale("log")
    axes.set_xlabel("completed trial")
    axes.set_ylabel("best training RMSE_x so far [mm]")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(path, dpi=110, format="png")
    plt.close(figure)


def write_board(folder: ResultFolder, name: str, board: dict, rows: list[dict], values: dict) -> None:
    """Write the board's rows, statistics and figures into `folder`."""
    folder.write_text(f"{name}/board.json", json.dumps(_json_ready(board), indent=2))
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    folder.write_text(f"{name}/heldout.csv", text.getvalue())
    for figure, draw, argument in (
        ("ecdf.png", _ecdf, values),
        ("wins.png", _wins, board["wins"]),
        ("best_so_far.png", _best_so_far, board["tuning"]),
    ):
        with folder.atomic(f"{name}/{figure}") as temporary:
            draw(temporary, argument)


def markdown(record: dict) -> str:
    """The whole report: every board's section."""
    spec = record["spec"]
    provenance = record["provenance"]
    lines = [
        "# Leaderboard",
        "",
        spec["description"] or "",
        "",
        f"Entries: {', '.join(entry['label'] for entry in spec['entries'])}; reference {spec['reference']}. "
        f"Each tuned with {spec['seeds']} sampler seeds × {spec['trials']} completed trials on every board "
        f"(tuning options {spec['tuning'] or 'the defaults'}); defaults are each class's gains (Table 2 for IRC, "
        "FF-RISE and FF-ST-SMC).",
        "",
        f"Made by `{provenance['command']}` at commit {provenance['commit']}"
        + (" (with uncommitted changes)" if provenance.get("uncommitted_changes") else "")
        + f"; {record['wall_seconds_this_session']:.0f} s this session on {record['workers']} worker(s).",
        "",
    ]
    for name, board in record["boards"].items():
        lines += board_section(name, board)
    return "\n".join(lines) + "\n"


def write_summary(folder: ResultFolder, record: dict) -> None:
    """Write `leaderboard.json` and `report.md`."""
    folder.write_text("leaderboard.json", json.dumps(_json_ready(record), indent=2))
    folder.write_text("report.md", markdown(record))
