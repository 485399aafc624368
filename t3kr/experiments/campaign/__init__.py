"""Monte-Carlo campaigns: controllers compared over distributions of conditions (issue 13).

One concept per module: `spec` (the TOML spec, validated), `task_source` (the spec's task:
the T3KR's scenarios, a task callable, or joint moves on a robot of files via `robot_table`,
and the names `[vary]` takes with their roles), `sampling` (distributions and the
paired draw of sample i from (seed, i)), `runner` (`run_campaign` on a Dask cluster, local or
remote), `results` (the campaign folder and its Parquet table), `statistics` (per controller
and paired), `report` (summary.json, report.md) and `figures` (ECDF, RMSE vs factors).

Needs the optional `campaign` extra (dask, distributed, pyarrow, scipy):
`pip install "t3kr[campaign]"`. `require_campaign_extra()` says so in one line.

    >>> spec = load_spec("examples/campaign.toml")
    >>> result = run_campaign(spec, "out", workers=2)
    >>> result.summary["paired"]["rmse_x_mm"]["IRC"]["win_rate"]
"""

from __future__ import annotations

import importlib.util

from t3kr.errors import T3KRError

EXTRA_MODULES = ("dask", "distributed", "pyarrow", "scipy")


class MissingExtraError(T3KRError, ImportError):
    """An optional dependency of campaigns is not installed (names it and the extra)."""


class CampaignError(T3KRError, RuntimeError):
    """A campaign stopped before its end (a lost worker, an unreachable scheduler).

    The rows already written are kept, and `--resume` continues from them.
    """


def require_campaign_extra() -> None:
    """Check the `campaign` extra is installed.

    Raises:
        MissingExtraError: a module of the extra is missing (names it).
    """
    missing = [name for name in EXTRA_MODULES if importlib.util.find_spec(name) is None]
    if missing:
        raise MissingExtraError(
            f'campaigns need {", ".join(missing)}: pip install "t3kr[campaign]" (or -e ".[campaign]")'
        )


def __getattr__(name: str):
    """Lazy public names, so `import t3kr.experiments.campaign` works without the extra."""
    lazy = {
        "CampaignSpec": "spec",
        "load_spec": "spec",
        "condition_fields": "spec",
        "TaskSource": "task_source",
        "Sample": "sampling",
        "sample_conditions": "sampling",
        "run_campaign": "runner",
        "run_batch": "runner",
        "CampaignResult": "runner",
        "read_table": "results",
        "controller_statistics": "statistics",
        "paired_statistics": "statistics",
        "summarize": "statistics",
    }
    if name not in lazy:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = importlib.import_module(f"{__name__}.{lazy[name]}")
    return getattr(module, name)


__all__ = [
    "CampaignError",
    "CampaignResult",
    "CampaignSpec",
    "MissingExtraError",
    "Sample",
    "TaskSource",
    "condition_fields",
    "controller_statistics",
    "load_spec",
    "paired_statistics",
    "read_table",
    "require_campaign_extra",
    "run_batch",
    "run_campaign",
    "sample_conditions",
    "summarize",
]
