"""Leaderboards: every controller tuned alike with several seeds, ranked on held-out conditions.

`t3kr.jobs.leaderboard.run_leaderboard(spec, out)` (the `t3kr leaderboard` command) tunes
each entry of a spec (`load_leaderboard`) on each board's training conditions with every
sampler seed, runs the default and the tuned gains on held-out conditions, and ranks the
entries by their median RMSE_x with intervals that resample the seeds, then the conditions
(`statistics`); `report` writes the records.
"""

from t3kr.experiments.leaderboard.spec import Entry, LeaderboardSpec, load_leaderboard
from t3kr.experiments.leaderboard.statistics import HierarchicalBootstrap, entry_statistics, win_matrix

__all__ = [
    "Entry",
    "HierarchicalBootstrap",
    "LeaderboardSpec",
    "entry_statistics",
    "load_leaderboard",
    "win_matrix",
]
