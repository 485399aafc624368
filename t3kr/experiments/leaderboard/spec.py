"""A leaderboard's specification: the TOML file, validated once at the boundary.

    description = "..."
    controllers = ["IRC", "FF-RISE", "adrc_control:ADRC"]   # built-in labels or import paths
    reference = "FF-RISE"              # the ratios and win rates are against it (default: the first)
    seeds = 5                          # sampler seeds 0 … 4 per controller (>= 1; 5 or more for a verdict)
    trials = 40                        # completed trials per controller and seed
    heldout_samples = 100              # held-out conditions per board
    heldout_seed = 1000                # optional: default each board's training seed + 1000

    [tuning]                           # optional: any other `TuneSettings` option, the same for all
    sampler = "tpe"

    [[entries]]                        # optional: a controller under other conditions, its own entry
    label = "FF-RISE (Codourey model)"
    controller = "FF-RISE"
    fixed = {ff_model = "codourey"}

    [[entries]]                        # the feedforward from a `t3kr identify` folder, per board
    label = "FF-RISE (identified)"
    controller = "FF-RISE"
    identified = {paper_1 = "identification_paper", realistic_1 = "identification_realistic"}

    [boards]                           # one board per training spec (a campaign file, relative to
    scenario_1 = "tune.toml"           # this one), or a table: `base` (a campaign file) and keys that
    scenario_2 = {base = "tune.toml", scenario = 2}   # replace its own (`vary` and `fixed` merge)

Every board tunes every entry with every seed on its training samples, then runs the default
gains (Table 2 for the paper's controllers) and each seed's tuned gains on the held-out
samples: the board's spec drawn with `heldout_seed`, never the training seed.
"""

from __future__ import annotations

import dataclasses
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the `campaign` extra installs tomli
    import tomli as tomllib

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.experiments.controllers import resolve_controller

SPEC_KEYS = (
    "description",
    "controllers",
    "reference",
    "seeds",
    "trials",
    "heldout_samples",
    "heldout_seed",
    "tuning",
    "entries",
    "boards",
)
ENTRY_KEYS = ("label", "controller", "fixed", "identified")
MERGED_KEYS = ("vary", "fixed")
"""Keys of a board table that merge into its base file's instead of replacing them."""
FIXED_BY_LEADERBOARD = ("controllers", "reference", "gains")
"""Campaign keys a board's spec ignores: the leaderboard names the controllers and their gains."""


@dataclass(frozen=True)
class Entry:
    """One row of the leaderboard: a controller, and the conditions it is run under.

    Attributes:
        label: its name in the tables ("IRC", "FF-RISE (Codourey model)").
        controller: a built-in label or "package.module:Class".
        fixed: `Conditions` fields set for this entry on top of every sample's (e.g. its
            feedforward model); {} for the plain controller.
        identified: {board: folder (or parameters.json) of `t3kr identify`}: the entry's
            feedforward uses that identified model (θ, and friction if it was identified).
    """

    label: str
    controller: str
    fixed: dict[str, Any] = dataclasses.field(default_factory=dict)
    identified: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def group(self) -> str:
        """The tuning group: the plain controllers share their studies; an entry with its own conditions has its own."""
        return "plain" if not (self.fixed or self.identified) else slug(self.label)


@dataclass(frozen=True)
class LeaderboardSpec:
    """A validated leaderboard (see the module docstring for the file).

    Attributes:
        entries: the entries, in the file's order (the controllers, then `[[entries]]`).
        reference: label of the entry the others are compared with.
        seeds: sampler seeds 0 … seeds − 1.
        trials: completed trials per entry and seed.
        heldout_samples: held-out conditions per board.
        heldout_seed: their seed, or None for each board's training seed + 1000.
        tuning: further `TuneSettings` options (sampler, objective, budget, ...).
        boards: {name: campaign spec document of the training conditions}.
        board_folders: {name: the folder the board's relative paths start from}.
        description: free text, copied into the report.
    """

    entries: tuple[Entry, ...]
    reference: str
    seeds: int
    trials: int
    heldout_samples: int
    heldout_seed: int | None
    tuning: dict[str, Any]
    boards: dict[str, dict[str, Any]]
    board_folders: dict[str, str]
    description: str = ""

    def training_spec(self, board: str):
        """The board's training spec (`CampaignSpec`), its controllers the entries'."""
        from t3kr.experiments.campaign.spec import CampaignSpec

        controllers = list(dict.fromkeys(entry.controller for entry in self.entries))
        document = {**self.boards[board], "controllers": controllers}
        return CampaignSpec.from_dict(document, base=Path(self.board_folders[board]))

    def heldout_seed_of(self, board: str) -> int:
        """The held-out samples' seed on `board`."""
        return self.training_spec(board).seed + 1000 if self.heldout_seed is None else self.heldout_seed

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (the record's, and what `--resume` checks is unchanged)."""
        values = dataclasses.asdict(self)
        values["entries"] = [dataclasses.asdict(entry) for entry in self.entries]
        return values


def slug(text: str) -> str:
    """`text` as a file name: lower case, runs of other characters as one underscore."""
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower() or "entry"


def _read(path: Path, what: str) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text())
    except OSError as error:
        raise ParameterError(f"cannot read the {what} {path}: {error.strerror or error}") from None
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"{what} {path} is not valid TOML: {error}") from None


def _board(name: str, value: Any, base: Path) -> tuple[dict[str, Any], str]:
    """A board's campaign document (a file, or a table over a `base` file) and its relative paths' folder."""
    if isinstance(value, str):
        value = {"base": value}
    if not isinstance(value, Mapping):
        raise ParameterError(f"boards.{name}: expected a campaign file (a path) or a table, got {value!r}")
    document: dict[str, Any] = {}
    folder = base
    if "base" in value:
        path = base / str(value["base"])
        document = _read(path, f"board {name!r}'s campaign file")
        folder = path.parent
    for key, item in value.items():
        if key == "base":
            continue
        if key in MERGED_KEYS:
            document[key] = {**document.get(key, {}), **dict(item)}
        else:
            document[key] = item
    for key in FIXED_BY_LEADERBOARD:
        document.pop(key, None)
    return document, str(folder)


def _identified(i: int, value: Any, boards: Mapping, base: Path) -> dict[str, str]:
    """An entry's `identified`: one folder for every board, or one per board; each must exist."""
    folders = dict.fromkeys(boards, value) if isinstance(value, str) else value
    if not isinstance(folders, Mapping) or set(folders) != set(boards):
        raise ParameterError(
            f"entries[{i}].identified: expected a `t3kr identify` folder, or one per board ({', '.join(boards)}), "
            f"got {value!r}"
        )
    resolved = {}
    for board, folder in folders.items():
        path = base / str(folder)
        if not path.exists():
            raise ParameterError(f"entries[{i}].identified.{board}: {path} does not exist (run `t3kr identify`)")
        resolved[str(board)] = str(path)
    return resolved


def _entries(document: Mapping, base: Path) -> tuple[Entry, ...]:
    controllers = document.get("controllers")
    if not isinstance(controllers, list) or not all(isinstance(name, str) for name in controllers):
        raise ParameterError(f"controllers: expected a list of controller names, got {controllers!r}")
    entries = [Entry(resolve_controller(name).label, name) for name in controllers]
    for i, table in enumerate(document.get("entries", [])):
        if not isinstance(table, Mapping) or set(table) - set(ENTRY_KEYS) or not {"label", "controller"} <= set(table):
            raise ParameterError(f"entries[{i}]: expected a table of label, controller and fixed, got {table!r}")
        resolve_controller(str(table["controller"]))
        identified = {}
        if "identified" in table:
            identified = _identified(i, table["identified"], document.get("boards") or {}, base)
        entries.append(Entry(str(table["label"]), str(table["controller"]), dict(table.get("fixed", {})), identified))
    labels = [entry.label for entry in entries]
    if not entries or len(set(labels)) != len(labels):
        raise ParameterError(f"the entries must be distinct and at least one, got {labels}")
    return tuple(entries)


def load_leaderboard(path: Path) -> LeaderboardSpec:
    """Read and validate a leaderboard TOML file.

    Raises:
        ParameterError: unreadable file, unknown key, bad value, or a board whose training
            spec is invalid (the campaign's own message, with the board's name).
    """
    path = Path(path)
    document = _read(path, "leaderboard spec")
    unknown = sorted(set(document) - set(SPEC_KEYS))
    if unknown:
        raise ParameterError(f"unknown key {unknown[0]!r} in {path}; valid: {', '.join(SPEC_KEYS)}")
    entries = _entries(document, path.parent)
    reference = str(document.get("reference", entries[0].label))
    if reference not in {entry.label for entry in entries}:
        raise ParameterError(f"reference {reference!r} is not an entry: {', '.join(e.label for e in entries)}")
    boards = document.get("boards")
    if not isinstance(boards, Mapping) or not boards:
        raise ParameterError(f"{path}: [boards] must name at least one training spec")
    heldout_seed = document.get("heldout_seed")
    read = {str(name): _board(str(name), value, path.parent) for name, value in boards.items()}
    spec = LeaderboardSpec(
        entries=entries,
        reference=reference,
        seeds=checks.integer("seeds", document.get("seeds", 5), low=1),
        trials=checks.integer("trials", document.get("trials", 40), low=1),
        heldout_samples=checks.integer("heldout_samples", document.get("heldout_samples", 100), low=1),
        heldout_seed=None if heldout_seed is None else checks.integer("heldout_seed", heldout_seed, low=0),
        tuning=dict(document.get("tuning", {})),
        boards={name: document for name, (document, _) in read.items()},
        board_folders={name: folder for name, (_, folder) in read.items()},
        description=str(document.get("description", "")),
    )
    for board in spec.boards:
        try:
            training = spec.training_spec(board)
        except ParameterError as error:
            raise ParameterError(f"boards.{board}: {error}") from None
        if spec.heldout_seed_of(board) == training.seed:
            raise ParameterError(f"boards.{board}: heldout_seed {training.seed} is the training seed")
    return spec
