"""Result folders that cannot lie: written aside, checked in, moved into place whole.

A command that writes a result set (`t3kr run`, `reproduce`, `identify`, and later
campaigns and tuning) opens a `ResultFolder` on its output folder `out`:

- everything is written into the sibling `out.partial/` (each file atomically: a temporary
  name, then `os.replace`), which holds a `manifest.json` with `"complete": false` and an
  `INCOMPLETE.txt` saying how to finish or discard it;
- `commit()` writes `manifest.json` last, listing every file with its SHA-256 and
  `"complete": true`, then moves the set into `out`. A previous set in `out` is replaced as
  a whole: the files its manifest lists go, the user's other files stay;
- an interrupted command (Ctrl-C, SIGTERM, kill, a crash) leaves `out` as it was and
  `out.partial/` marked incomplete; `resume=True` reopens it, and `done(name)` tells the
  job which files are already finished.

`check_writable` and `atomic_path` serve single output files (a run, a replay).
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from t3kr.errors import OutputError, OutputExistsError

MANIFEST = "manifest.json"
"""Name of the manifest inside a result folder."""

INCOMPLETE = "INCOMPLETE.txt"
"""Marker file of a folder that is still being written (or was interrupted)."""

PARTIAL_SUFFIX = ".partial"
"""Suffix of the sibling folder where a result set is written before it is moved into place."""

_TEMPORARY = ".tmp-"


def staging_path(out: Path) -> Path:
    """The sibling folder `out.partial` where the result set of `out` is written."""
    out = Path(out)
    return out.with_name(out.name + PARTIAL_SUFFIX)


def check_writable(path: Path) -> None:
    """Check, before any work, that a file or folder can be created at `path`.

    Raises:
        OutputError: an ancestor of `path` is a file, or the nearest existing folder does
            not accept a new file (permission, read-only file system, no space).
    """
    path = Path(path).absolute()
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"cannot write {path}: {ancestor} is a file, not a folder")
    try:
        handle, probe = _mkstemp(ancestor)
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        raise OutputError(f"cannot write in {ancestor} (for {path}): {error.strerror or error}") from error


def _mkstemp(folder: Path) -> tuple[int, str]:
    import tempfile

    return tempfile.mkstemp(prefix=".t3kr" + _TEMPORARY, dir=folder)


@contextlib.contextmanager
def atomic_path(path: Path, overwrite: bool = False) -> Iterator[Path]:
    """A temporary sibling of `path` to write; it replaces `path` only if the block completes.

    Raises:
        OutputExistsError: `path` exists and `overwrite` is False (checked first).
        OutputError: `path` is a folder, or its folder cannot be written.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputExistsError(f"{path} is a folder; expected a file name")
    if path.exists() and not overwrite:
        raise OutputExistsError(f"{path} exists; pass overwrite=True (or --overwrite) to replace it")
    check_writable(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}{_TEMPORARY}{os.getpid()}{path.suffix}")
    try:
        yield temporary
        os.replace(temporary, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def sha256_of(path: Path) -> str:
    """SHA-256 of a file's bytes, as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read_manifest(folder: Path) -> dict | None:
    """The manifest of `folder`, or None if it has none or an unreadable one."""
    try:
        manifest = json.loads((Path(folder) / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("files", {}), dict):
        return None
    return manifest


def verify(folder: Path) -> list[str]:
    """What is wrong with a result folder: [] for a complete set whose files match their checksums."""
    manifest = read_manifest(folder)
    if manifest is None:
        return [f"{folder} has no readable {MANIFEST}"]
    problems = [] if manifest.get("complete") is True else [f"{folder} is marked incomplete"]
    for name, digest in manifest.get("files", {}).items():
        file = Path(folder) / name
        if not file.is_file():
            problems.append(f"{name} is missing")
        elif sha256_of(file) != digest:
            problems.append(f"{name} does not match its checksum")
    return problems


def _files_of(folder: Path) -> list[str]:
    """Relative paths of the files under `folder` (POSIX separators), sorted."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file() or p.is_symlink())


def _write_json(path: Path, content: dict) -> None:
    temporary = path.with_name(f".{path.name}{_TEMPORARY}{os.getpid()}")
    temporary.write_text(json.dumps(content, indent=2) + "\n")
    os.replace(temporary, path)


class ResultFolder:
    """The result set of one command, written into `out.partial/` and moved into `out` whole.

    Args:
        out: the output folder.
        tool: what writes it ("t3kr reproduce"), recorded in the manifest.
        config: the options that determine the results (JSON-ready); `resume` requires the
            same ones.
        overwrite: replace a previous result set in `out` (only the files its manifest
            lists) and discard an interrupted one.
        resume: finish the interrupted set in `out.partial/` instead of starting anew.

    Raises:
        OutputExistsError: `out` holds results (or other files) and neither `overwrite`
            nor `resume` was given; `out` holds files without a manifest (not written by
            this toolkit), which `overwrite` never deletes; an interrupted set is in the way.
        OutputError: nothing to resume, the interrupted set was started with other
            options, or the folder cannot be written.
    """

    def __init__(self, out: Path, *, tool: str, config: dict, overwrite: bool = False, resume: bool = False) -> None:
        self.out = Path(out)
        self.staging = staging_path(self.out)
        self.tool = tool
        self.config = json.loads(json.dumps(config))  # as it reads back from the manifest
        self.previous: dict | None = None
        self._check_out(overwrite, resume)
        check_writable(self.staging / MANIFEST)
        if self.staging.exists():
            self._reopen(overwrite, resume)
        elif resume:
            state = "is complete" if self.previous and self.previous.get("complete") else "was not started"
            raise OutputError(f"nothing to resume: {self.staging} does not exist ({self.out} {state})")
        if not self.staging.exists():
            self.staging.mkdir(parents=True)
            _write_json(self.staging / MANIFEST, self._manifest(complete=False))
            (self.staging / INCOMPLETE).write_text(
                f"{tool} was interrupted before it finished this result set.\n"
                f"Finish it with the same options and --resume, or start again with --overwrite.\n"
                f"Once complete it is moved to {self.out.name}/ with manifest.json saying complete: true.\n"
            )

    def _check_out(self, overwrite: bool, resume: bool) -> None:
        out = self.out
        if out.exists() and not out.is_dir():
            raise OutputExistsError(f"output folder {out} exists and is not a folder")
        if not out.is_dir() or not any(out.iterdir()):
            return
        self.previous = read_manifest(out)
        if not (overwrite or resume):
            raise OutputExistsError(f"output folder {out} is not empty; pass --overwrite to replace its results")
        if self.previous is None:
            raise OutputExistsError(
                f"output folder {out} holds files without a {MANIFEST} (not written by t3kr, or by an older "
                "version); --overwrite replaces only a result set that t3kr recorded: empty it or choose another"
            )

    def _reopen(self, overwrite: bool, resume: bool) -> None:
        manifest = read_manifest(self.staging)
        if manifest is None or manifest.get("tool") != self.tool:
            raise OutputExistsError(
                f"{self.staging} is in the way and is not an interrupted {self.tool} result set: remove it"
            )
        if resume:
            if manifest.get("config") != self.config:
                old = manifest.get("config") or {}
                keys = sorted(k for k in {*old, *self.config} if old.get(k) != self.config.get(k))
                raise OutputError(
                    f"cannot resume {self.staging}: it was started with other options ("
                    + ", ".join(f"{k}: {old.get(k)!r} then, {self.config.get(k)!r} now" for k in keys)
                    + ")"
                )
            for leftover in self.staging.rglob(f"*{_TEMPORARY}*"):
                leftover.unlink()  # a write cut short: redone
        elif overwrite:
            shutil.rmtree(self.staging)
        else:
            raise OutputExistsError(
                f"an interrupted result set is in {self.staging}: pass --resume to finish it or --overwrite to restart"
            )

    def _manifest(self, complete: bool, files: dict | None = None) -> dict:
        return {
            "tool": self.tool,
            "complete": complete,
            "config": self.config,
            "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "files": files or {},
        }

    # --- writing -------------------------------------------------------------------

    def path(self, name: str) -> Path:
        """Where to write the file `name` (relative, e.g. "runs/s1_irc_seed0.npz"); its folder exists."""
        path = self.staging / name
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def done(self, name: str) -> bool:
        """Whether the file `name` is already written (by this call, or before an interruption)."""
        return (self.staging / name).is_file()

    @contextlib.contextmanager
    def atomic(self, name: str) -> Iterator[Path]:
        """A temporary path to write `name` to; it gets its name only when the block completes."""
        with atomic_path(self.path(name), overwrite=True) as temporary:
            yield temporary

    def write_text(self, name: str, text: str) -> Path:
        """Write the text file `name` atomically; return its final path."""
        with self.atomic(name) as temporary:
            temporary.write_text(text)
        return self.staging / name

    def commit(self) -> Path:
        """Check the set in (manifest last, with checksums) and move it into `out`; return `out`.

        Raises:
            OutputError: a new file would replace a file of the user's in `out`.
        """
        (self.staging / INCOMPLETE).unlink(missing_ok=True)
        names = [name for name in _files_of(self.staging) if name != MANIFEST]
        files = {name: sha256_of(self.staging / name) for name in names}
        _write_json(self.staging / MANIFEST, self._manifest(complete=True, files=files))
        out = self.out
        if not out.exists() or (out.is_dir() and not any(out.iterdir())):
            if out.exists():
                out.rmdir()
            os.rename(self.staging, out)
            return out
        old = set((self.previous or {}).get("files", {})) | {MANIFEST}
        users = [name for name in _files_of(out) if name not in old]
        clashes = [name for name in names if name in users]
        if clashes:
            raise OutputError(
                f"cannot move the results into {out}: {', '.join(clashes)} there are not t3kr's; the complete "
                f"results stay in {self.staging}"
            )
        if not users:  # only our files: swap the folders
            trash = out.with_name(f".{out.name}.old{_TEMPORARY}{os.getpid()}")
            os.rename(out, trash)
            os.rename(self.staging, out)
            shutil.rmtree(trash)
            return out
        # The user's files stay: the old manifest goes first, so `out` never claims a mixed set.
        (out / MANIFEST).unlink(missing_ok=True)
        for name in sorted(old - {MANIFEST}):
            (out / name).unlink(missing_ok=True)
        for folder in sorted({p for name in old for p in Path(name).parents if p != Path(".")}, reverse=True):
            with contextlib.suppress(OSError):
                (out / folder).rmdir()  # only if the user left nothing in it
        for name in names:
            (out / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(self.staging / name, out / name)
        os.replace(self.staging / MANIFEST, out / MANIFEST)
        shutil.rmtree(self.staging)
        return out
