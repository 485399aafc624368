"""Closure files of any closed-loop robot: point ("3D") and frame ("6D") closures.

The convention is example-parallel-robots' `robot.yaml`::

    name_mot: [motor_1, motor_2]        # the actuated joints
    closed_loop:                        # pairs of frames that coincide on the assembled robot
    - [tip_1, tip_2]
    type: [3D]                          # per pair: "3D"/"3d" (origins coincide) or
                                        #           "6D"/"6d" (frames coincide: a weld)

`read_closures` and `parse_closures` return a `ClosureSpec` with the kinds normalised to
"3D" and "6D"; the accepted spellings are a parameter (a robot whose files hold point
closures only passes its own). Names are checked against the model later
(`t3kr.engine.robot.ClosedLoopRobot`), where the frames are known.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import yaml

from t3kr.errors import ModelFileError

CLOSURE_TYPES = {"3D": "3D", "3d": "3D", "6D": "6D", "6d": "6D"}
"""Spellings of the supported closure types → their normal form."""
ROWS = {"3D": 3, "6D": 6}
"""Constraint rows of each closure type."""


@dataclass(frozen=True)
class Closure:
    """One loop closure: the origins ("3D") or the whole frames ("6D") of two frames coincide."""

    frame_a: str
    frame_b: str
    kind: str = "3D"


@dataclass(frozen=True)
class ClosureSpec:
    """Contents of a closure file: the closures and the actuated joints."""

    closures: tuple[Closure, ...]
    actuated_joints: tuple[str, ...]


def read_closures(path: Path, types: Mapping[str, str] = CLOSURE_TYPES) -> ClosureSpec:
    """Parse a closure file whose closures are of `types` (spelling → normal form).

    Raises:
        ModelFileError: missing or unreadable file, or content `parse_closures` rejects;
            the message names the file and the problem.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ModelFileError(f"cannot read closure file {path}: {error.strerror or error}") from error
    return parse_closures(text, f"closure file {path}", types)


def parse_closures(text: str, source: str = "closure text", types: Mapping[str, str] = CLOSURE_TYPES) -> ClosureSpec:
    """Parse the YAML text of a closure file; `source` names it in error messages.

    Args:
        text: the YAML document.
        source: how messages name it.
        types: the accepted closure types, spelling → normal form (default: 3D and 6D).

    Raises:
        ModelFileError: invalid YAML, a missing key, entries of the wrong shape, or a
            closure type not in `types` (the message names what was found).
    """
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ModelFileError(f"{source} is not valid YAML: {error}") from error
    if not isinstance(document, dict):
        raise ModelFileError(f"{source} must hold a mapping, got {type(document).__name__}")
    missing = [repr(key) for key in ("closed_loop", "type", "name_mot") if key not in document]
    if missing:
        raise ModelFileError(f"{source} lacks the key{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
    pairs, kinds, motors = document["closed_loop"], document["type"], document["name_mot"]
    if not isinstance(pairs, list) or not all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(n, str) for n in p) for p in pairs
    ):
        raise ModelFileError(f"{source}: 'closed_loop' must be a list of [frame, frame] pairs, got {pairs!r}")
    if not isinstance(kinds, list) or len(kinds) != len(pairs):
        raise ModelFileError(
            f"{source}: 'type' must list one constraint type per closure ({len(pairs)}), got {kinds!r}"
        )
    unsupported = [k for k in kinds if str(k) not in types]
    if unsupported:
        raise ModelFileError(f"{source}: unsupported closure type(s) {unsupported}; supported: {', '.join(types)}")
    if not isinstance(motors, list) or not motors or not all(isinstance(m, str) for m in motors):
        raise ModelFileError(f"{source}: 'name_mot' must be a non-empty list of joint names, got {motors!r}")
    if len(set(motors)) != len(motors):
        raise ModelFileError(f"{source}: 'name_mot' names a joint twice: {motors}")
    return ClosureSpec(
        closures=tuple(Closure(a, b, types[str(k)]) for (a, b), k in zip(pairs, kinds, strict=True)),
        actuated_joints=tuple(motors),
    )
