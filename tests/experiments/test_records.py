"""Result folders: written aside, moved into place whole, replaced as a whole, never a user's file."""

import json

import pytest

from t3kr.errors import OutputError, OutputExistsError
from t3kr.experiments.records import MANIFEST, ResultFolder, atomic_path, read_manifest, staging_path, verify


def _write(out, files, **kwargs):
    folder = ResultFolder(out, tool="t3kr test", config={"k": 1}, **kwargs)
    for name, text in files.items():
        folder.write_text(name, text)
    assert not out.joinpath(MANIFEST).is_file() or read_manifest(out)["complete"]
    return folder


def test_a_committed_set_has_a_manifest_with_checksums(tmp_path):
    out = tmp_path / "out"
    folder = _write(out, {"a.txt": "1", "sub/b.txt": "2"})
    assert not out.exists() and folder.staging == staging_path(out)
    assert read_manifest(folder.staging)["complete"] is False
    folder.commit()
    manifest = read_manifest(out)
    assert manifest["complete"] is True and set(manifest["files"]) == {"a.txt", "sub/b.txt"}
    assert verify(out) == [] and not folder.staging.exists()
    (out / "a.txt").write_text("changed")
    assert verify(out) == ["a.txt does not match its checksum"]


def test_overwrite_replaces_the_old_set_whole_and_keeps_the_users_files(tmp_path):
    out = tmp_path / "out"
    _write(out, {"old.txt": "old", "runs/r1.npz": "x", "runs/r2.npz": "y"}).commit()
    (out / "notes.txt").write_text("mine")
    (out / "runs" / "mine.txt").write_text("mine too")
    with pytest.raises(OutputExistsError, match="not empty"):
        _write(out, {})
    _write(out, {"new.txt": "new", "runs/r1.npz": "z"}, overwrite=True).commit()
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()) == [
        MANIFEST, "new.txt", "notes.txt", "runs/mine.txt", "runs/r1.npz"
    ]  # fmt: skip
    assert (out / "runs" / "r1.npz").read_text() == "z" and verify(out) == []


def test_overwrite_of_only_our_files_swaps_the_folders(tmp_path):
    out = tmp_path / "out"
    _write(out, {"a.txt": "1"}).commit()
    _write(out, {"b.txt": "2"}, overwrite=True).commit()
    assert sorted(p.name for p in out.iterdir()) == ["b.txt", MANIFEST]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_an_interrupted_set_needs_resume_or_overwrite(tmp_path):
    out = tmp_path / "out"
    _write(out, {"a.txt": "1"})  # never committed: as if interrupted
    (staging_path(out) / ".a.txt.tmp-123").write_text("cut short")
    with pytest.raises(OutputExistsError, match="--resume"):
        _write(out, {})
    folder = ResultFolder(out, tool="t3kr test", config={"k": 1}, resume=True)
    assert folder.done("a.txt") and not (folder.staging / ".a.txt.tmp-123").exists()
    folder.commit()
    assert json.loads((out / MANIFEST).read_text())["files"].keys() == {"a.txt"}
    with pytest.raises(OutputError, match="nothing to resume"):
        ResultFolder(out, tool="t3kr test", config={"k": 1}, resume=True)


def test_atomic_path_leaves_nothing_when_the_write_fails(tmp_path):
    target = tmp_path / "f.txt"
    with pytest.raises(RuntimeError), atomic_path(target) as temporary:
        temporary.write_text("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
