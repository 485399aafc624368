"""Reading a run file (.npz) as untrusted input: every failure is a `RunFileError`.

`numpy.load` trusts the archive: a header can claim any shape (and so any allocation), a
corrupt member escapes as `BadZipFile`, `zlib.error` or `EOFError`. Here each member's
header is read first and its declared size checked against the archive's directory and a
budget before anything is allocated; the checksum is verified by reading to the end.
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from pathlib import Path

import numpy as np

from t3kr import checks
from t3kr.errors import RunFileError

MAX_RUN_BYTES = 2 * 1024**3
"""Largest total uncompressed size of the arrays of one run file [bytes]."""

_NUMERIC_KINDS = "fiu"


def read_arrays(path: Path, required: tuple[str, ...], keys: tuple[str, ...]) -> tuple[dict, dict]:
    """The arrays `keys` (float, empty if absent) and the metadata of the run file `path`.

    Raises:
        RunFileError: missing file, not a zip of .npy members, a key of `required`
            missing, a member of the wrong type or size, metadata that is not a JSON object.
    """
    path = Path(path)
    if not path.exists():
        raise RunFileError(f"run file {path} does not exist")
    if not path.is_file():
        raise RunFileError(f"run file {path} is not a file")
    try:
        with zipfile.ZipFile(path) as archive:
            members = {info.filename[:-4]: info for info in archive.infolist() if info.filename.endswith(".npy")}
            missing = [key for key in required if key not in members]
            if missing:
                raise RunFileError(f"run file {path} lacks the key(s) {', '.join(missing)}")
            wanted = [key for key in (*keys, "metadata") if key in members]
            total = sum(members[key].file_size for key in wanted)
            if total > MAX_RUN_BYTES:
                raise RunFileError(
                    f"run file {path} holds {total / 1e9:.1f} GB of arrays, over the {MAX_RUN_BYTES / 1e9:g} GB budget"
                )
            values = {
                key: _member(archive, members[key], path, key).astype(float) if key in members else np.zeros((0,))
                for key in keys
            }
            text = _member(archive, members["metadata"], path, "metadata")
    except RunFileError:
        raise
    except (
        OSError,
        EOFError,
        ValueError,
        KeyError,
        RuntimeError,
        NotImplementedError,
        zipfile.BadZipFile,
        zlib.error,
    ) as error:
        raise RunFileError(
            f"run file {path} is not a readable run archive (.npz): {type(error).__name__}: {error}"
        ) from error
    try:
        metadata = json.loads(str(text))
    except ValueError as error:
        raise RunFileError(f"run file {path}: metadata is not valid JSON ({error})") from error
    if not isinstance(metadata, dict):
        raise RunFileError(f"run file {path}: metadata is {type(metadata).__name__}, expected a JSON object")
    _check_metadata(metadata, path)
    return values, metadata


def _member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path, key: str) -> np.ndarray:
    with archive.open(info) as handle:
        version = np.lib.format.read_magic(handle)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(handle)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(handle)
        else:
            raise RunFileError(f"run file {path}: {key} has .npy format version {version}")
        if key == "metadata":
            if dtype.kind != "U" or shape != ():
                raise RunFileError(f"run file {path}: metadata is {dtype} of shape {shape}, expected JSON text")
        elif dtype.kind not in _NUMERIC_KINDS or dtype.hasobject:
            raise RunFileError(f"run file {path}: {key} has dtype {dtype}, expected numbers")
        size = math.prod(shape) * dtype.itemsize
        header = handle.tell()
        if info.file_size != header + size:
            raise RunFileError(
                f"run file {path}: {key} declares shape {shape} ({size} bytes) but holds {info.file_size - header}"
            )
        data = handle.read(size)
        handle.read()  # to the end: the zip checksum is verified there
    if len(data) != size:
        raise RunFileError(f"run file {path}: {key} is truncated")
    array = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    return array.copy()


def _check_metadata(metadata: dict, path: Path) -> None:
    target = metadata.get("target")
    if target is not None and not (
        isinstance(target, list) and len(target) == 3 and all(checks.is_real(v) and math.isfinite(v) for v in target)
    ):
        raise RunFileError(f"run file {path}: metadata target = {target!r}: expected 3 finite coordinates [m]")
    diverged = metadata.get("diverged")
    if diverged is not None and not (isinstance(diverged, dict) and isinstance(diverged.get("message"), str)):
        raise RunFileError(f"run file {path}: metadata diverged = {diverged!r}: expected {{time_s, message}}")
