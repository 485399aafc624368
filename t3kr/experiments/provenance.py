"""Provenance of a record: the command that made it, the commit, and a digest of the code it ran.

A record (a study's results, a campaign, a tuning or leaderboard folder) stores
`provenance(entry)`: the command line, the git commit when there is one, and `code_digest`
of the code its entry point runs: the entry (a module such as "t3kr.jobs.leaderboard", or a
script such as "studies/realism.py") and every module of the toolkit it imports, directly or
not, found statically, plus the robot description files. Docstrings, full-line comments and
blank lines are left out of the digest, so a record goes stale when the code changes, not
when its documentation does: `is_current(record)` compares the stored digest with today's.
"""

from __future__ import annotations

import ast
import datetime
import hashlib
import importlib.util
import platform
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path

from t3kr.errors import ParameterError

PACKAGE = "t3kr"
DESCRIPTION = "t3kr.description"
"""The package of the robot descriptions (URDF, closures): data every record depends on."""


def _module_path(name: str) -> Path | None:
    """The source file of module `name` of the toolkit, or None if it is not one."""
    if name != PACKAGE and not name.startswith(PACKAGE + "."):
        return None
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):  # a name below a module, e.g. t3kr.model.robot.T3KR
        return None
    if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
        return None
    return Path(spec.origin)


def _resolve(name: str) -> tuple[str, Path] | None:
    """The toolkit module that `import name` loads last, with its file."""
    while name:
        path = _module_path(name)
        if path is not None:
            return name, path
        name = name.rpartition(".")[0]
    return None


def _imports(tree: ast.AST, module: str, is_package: bool) -> set[str]:
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".")
                anchor = anchor[: len(anchor) - node.level + (1 if is_package else 0)]
                base = ".".join(anchor + ([base] if base else []))
            found.update(f"{base}.{alias.name}" for alias in node.names)
            found.add(base)
    return found


def _code_text(source: str, tree: ast.AST) -> str:
    """`source` without its docstrings, full-line comments and blank lines, lines right-stripped."""
    skipped: set[int] = set()
    in_strings: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                skipped.update(range(first.lineno, (first.end_lineno or first.lineno) + 1))
        if isinstance(node, ast.Constant | ast.JoinedStr) and node.end_lineno and node.end_lineno > node.lineno:
            in_strings.update(range(node.lineno + 1, node.end_lineno + 1))
    kept = []
    for number, line in enumerate(source.splitlines(), start=1):
        text = line.rstrip()
        if number in skipped or not text:
            continue
        if text.lstrip().startswith("#") and number not in in_strings:
            continue
        kept.append(text)
    return "\n".join(kept)


def _closure(entries: Iterable[str]) -> dict[str, Path]:
    """Every toolkit module the entries import, directly or not: {name: file}."""
    pending: list[tuple[str, Path]] = []
    for entry in entries:
        if entry.endswith(".py"):
            path = Path(entry)
            if not path.is_file():
                raise ParameterError(f"provenance entry {entry!r}: no such script")
            pending.append((f"script:{path.as_posix()}", path))
        else:
            found = _resolve(entry)
            if found is None:
                raise ParameterError(f"provenance entry {entry!r} is not a module of the toolkit")
            pending.append(found)
    seen: dict[str, Path] = {}
    while pending:
        name, path = pending.pop()
        if name in seen:
            continue
        seen[name] = path
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for imported in _imports(tree, name, path.name == "__init__.py"):
            found = _resolve(imported)
            if found is not None and found[0] not in seen:
                pending.append(found)
    return seen


def code_digest(entries: Iterable[str]) -> str:
    """SHA-256 of the code the entries run (module docstring), the robot descriptions included.

    Args:
        entries: module names ("t3kr.jobs.leaderboard") or script paths ("studies/realism.py",
            relative to the working directory or absolute; its name is part of the digest as given).

    Raises:
        ParameterError: an entry is neither a module of the toolkit nor a script.
    """
    digest = hashlib.sha256()
    for name, path in sorted(_closure(entries).items()):
        source = path.read_text(encoding="utf-8")
        digest.update(f"{name}\n{_code_text(source, ast.parse(source))}\n".encode())
    description = _module_path(DESCRIPTION)
    if description is not None:
        for path in sorted(description.parent.rglob("*")):
            if path.suffix in (".urdf", ".yaml"):
                digest.update(path.relative_to(description.parent).as_posix().encode() + b"\n" + path.read_bytes())
    return digest.hexdigest()


def _git(*arguments: str) -> str | None:
    root = Path(__file__).resolve().parents[2]
    try:
        return subprocess.run(
            ["git", "-C", str(root), *arguments], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None


def provenance(entries: Iterable[str], command: str | None = None) -> dict:
    """What made a record: its command, the commit (None outside a git checkout), the code digest.

    Args:
        entries: the entry points whose code the record depends on (see `code_digest`).
        command: the command line; this process's own if None.
    """
    entries = list(entries)
    if command is None:
        program = Path(sys.argv[0]).name
        command = " ".join(["t3kr" if program == "t3kr" else sys.argv[0], *sys.argv[1:]])
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "command": command,
        "commit": _git("rev-parse", "HEAD"),
        "uncommitted_changes": None if status is None else bool(status),
        "entries": entries,
        "code_digest": code_digest(entries),
        "python": platform.python_version(),
        "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def is_current(record: dict) -> bool:
    """Whether a record's `provenance` digest is that of today's code.

    Raises:
        ParameterError: the record has no provenance (made before records carried one).
    """
    stored = record.get("provenance") if isinstance(record, dict) else None
    if not isinstance(stored, dict) or "code_digest" not in stored or "entries" not in stored:
        raise ParameterError("the record has no provenance (code_digest and entries): regenerate it")
    return code_digest(stored["entries"]) == stored["code_digest"]
