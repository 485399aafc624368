"""Closure files of any closed-loop robot: point ("3D") and frame ("6D") closures.

The convention is example-parallel-robots' `robot.yaml`::

    name_mot: [motor_1, motor_2]        # the actuated joints
    closed_loop:                        # pairs of frames that coincide on the assembled robot
    - [tip_1, tip_2]
    type: [3D]                          # per pair: "3D"/"3d" (origins coincide) or
                                        #           "6D"/"6d" (frames coincide: a weld)

`read_closure_file` accepts both spellings and returns the `ClosureSpec` of
`t3kr.model.urdf` with the kinds normalised to "3D" and "6D". Names are checked against
the model later (`t3kr.model.mechanism.ClosedLoopRobot`), where the frames are known.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from t3kr.errors import ModelFileError
from t3kr.model.urdf import Closure, ClosureSpec

CLOSURE_TYPES = {"3D": "3D", "3d": "3D", "6D": "6D", "6d": "6D"}
"""Spellings of the supported closure types → their normal form."""
ROWS = {"3D": 3, "6D": 6}
"""Constraint rows of each closure type."""


def read_closure_file(path: Path) -> ClosureSpec:
    """Parse the closure file at `path`.

    Raises:
        ModelFileError: missing or unreadable file, or content `parse_closure_text` rejects.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ModelFileError(f"cannot read closure file {path}: {error.strerror or error}") from error
    return parse_closure_text(text, f"closure file {path}")


def parse_closure_text(text: str, source: str = "closure text") -> ClosureSpec:
    """Parse the YAML text of a closure file with 3D and 6D closures.

    Args:
        text: the YAML document.
        source: how messages name it.

    Raises:
        ModelFileError: invalid YAML, a missing key, entries of the wrong shape, or a type
            other than 3D/3d/6D/6d (the message names what was found).
    """
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ModelFileError(f"{source} is not valid YAML: {error}") from error
    if not isinstance(document, dict):
        raise ModelFileError(f"{source} must hold a mapping, got {type(document).__name__}")
    missing = [key for key in ("closed_loop", "type", "name_mot") if key not in document]
    if missing:
        raise ModelFileError(f"{source} lacks the key(s) {', '.join(repr(k) for k in missing)}")
    pairs, kinds, motors = document["closed_loop"], document["type"], document["name_mot"]
    if not isinstance(pairs, list) or not all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(n, str) for n in p) for p in pairs
    ):
        raise ModelFileError(f"{source}: 'closed_loop' must be a list of [frame, frame] pairs, got {pairs!r}")
    if not isinstance(kinds, list) or len(kinds) != len(pairs):
        raise ModelFileError(
            f"{source}: 'type' must list one constraint type per closure ({len(pairs)}), got {kinds!r}"
        )
    unsupported = [k for k in kinds if str(k) not in CLOSURE_TYPES]
    if unsupported:
        raise ModelFileError(
            f"{source}: unsupported closure type(s) {unsupported}; supported: {', '.join(CLOSURE_TYPES)}"
        )
    if not isinstance(motors, list) or not motors or not all(isinstance(m, str) for m in motors):
        raise ModelFileError(f"{source}: 'name_mot' must be a non-empty list of joint names, got {motors!r}")
    if len(set(motors)) != len(motors):
        raise ModelFileError(f"{source}: 'name_mot' names a joint twice: {motors}")
    return ClosureSpec(
        closures=tuple(Closure(a, b, CLOSURE_TYPES[str(k)]) for (a, b), k in zip(pairs, kinds, strict=True)),
        actuated_joints=tuple(motors),
    )
