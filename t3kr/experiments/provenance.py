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
import functools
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


SUBPACKAGES = ("t3kr.control", "t3kr.identification", "t3kr.description")
"""Packages of the toolkit that may live in their own folders (an editable install maps them)."""


@functools.lru_cache(maxsize=1)
def _roots() -> dict[str, Path]:
    """{package: its folder}: the toolkit, and each subpackage wherever it is installed."""
    roots = {PACKAGE: Path(__file__).resolve().parents[1]}
    for name in SUBPACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            roots[name] = Path(next(iter(spec.submodule_search_locations))).resolve()
    return roots


@functools.lru_cache(maxsize=4096)
def _module_path(name: str) -> Path | None:
    """The source file of module `name` of the toolkit, or None if it is not one (found without importing it)."""
    roots = _roots()
    package = max((root for root in roots if name == root or name.startswith(root + ".")), key=len, default=None)
    if package is None:
        return None
    folder = (
        roots[package].joinpath(*name[len(package) :].lstrip(".").split(".")) if name != package else roots[package]
    )
    for path in (folder / "__init__.py", folder.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def _resolve(name: str) -> tuple[str, Path] | None:
    """The toolkit module that `import name` loads last, with its file."""
    while name:
        path = _module_path(name)
        if path is not None:
            return name, path
        name = name.rpartition(".")[0]
    return None


def _imports(tree: ast.AST, module: str, is_package: bool) -> set[str]:
    """The names `module` imports anywhere, with the packages that hold them (Python imports those first)."""
    found: set[str] = set()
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
    return {prefix for name in found for prefix in _prefixes(name)}


def _prefixes(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


def _code_text(source: str, tree: ast.AST) -> str:
    """`source` without its docstrings, full-line comments and blank lines, lines right-stripped."""
    skipped: set[int] = set()
    in_strings: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef) and node.body:
            first = node.body[0]
            if (
                isinstance(first, ast.Expr)
                and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)
            ):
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


@functools.lru_cache(maxsize=1024)
def _parsed(name: str, path: Path, stamp: tuple[int, int]) -> tuple[frozenset[str], str]:
    """(the names a module imports, its code text), read once per file version (`stamp`: mtime, size)."""
    source = path.read_text(encoding="utf-8")
    tree = ast.parse(source, filename=str(path))
    return frozenset(_imports(tree, name, path.name == "__init__.py")), _code_text(source, tree)


def _read(name: str, path: Path) -> tuple[frozenset[str], str]:
    status = path.stat()
    return _parsed(name, path, (status.st_mtime_ns, status.st_size))


def _closure(entries: Iterable[str], root: Path | None = None) -> dict[str, Path]:
    """Every toolkit module the entries import, directly or not: {name: file}."""
    pending: list[tuple[str, Path]] = []
    for entry in entries:
        if entry.endswith(".py"):
            path = Path(root or Path.cwd()) / entry
            if not path.is_file():
                raise ParameterError(f"provenance entry {entry!r}: no such script")
            pending.append((f"script:{entry}", path))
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
        for imported in _read(name, path)[0]:
            found = _resolve(imported)
            if found is not None and found[0] not in seen:
                pending.append(found)
    return seen


def code_digest(entries: Iterable[str], root: Path | None = None) -> str:
    """SHA-256 of the code the entries run (module docstring), the robot descriptions included.

    Args:
        entries: module names ("t3kr.jobs.leaderboard") or script paths ("studies/realism.py",
            relative to `root` or absolute; its name is part of the digest as given).
        root: the folder relative script paths start from (the working directory if None).

    Raises:
        ParameterError: an entry is neither a module of the toolkit nor a script.
    """
    digest = hashlib.sha256()
    for name, path in sorted(_closure(entries, root).items()):
        digest.update(f"{name}\n{_read(name, path)[1]}\n".encode())
    description = _roots().get(DESCRIPTION)
    if description is not None:
        for path in sorted(description.rglob("*")):
            if path.suffix in (".urdf", ".yaml"):
                digest.update(path.relative_to(description).as_posix().encode() + b"\n" + path.read_bytes())
    return digest.hexdigest()


def _git(*arguments: str) -> str | None:
    root = Path(__file__).resolve().parents[2]
    try:
        return subprocess.run(
            ["git", "-C", str(root), *arguments], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None


def provenance(entries: Iterable[str], command: str | None = None, root: Path | None = None) -> dict:
    """What made a record: its command, the commit (None outside a git checkout), the code digest.

    Args:
        entries: the entry points whose code the record depends on (see `code_digest`).
        command: the command line; this process's own if None.
        root: the folder relative script entries start from (the working directory if None).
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
        "code_digest": code_digest(entries, root),
        "python": platform.python_version(),
        "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def is_current(record: dict, root: Path | None = None) -> bool:
    """Whether a record's `provenance` digest is that of today's code (scripts found from `root`).

    Raises:
        ParameterError: the record has no provenance (made before records carried one).
    """
    stored = record.get("provenance") if isinstance(record, dict) else None
    if not isinstance(stored, dict) or "code_digest" not in stored or "entries" not in stored:
        raise ParameterError("the record has no provenance (code_digest and entries): regenerate it")
    return code_digest(stored["entries"], root) == stored["code_digest"]
