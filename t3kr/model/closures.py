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

from t3kr.model.urdf import ClosureSpec, parse_closures, read_closures

CLOSURE_TYPES = {"3D": "3D", "3d": "3D", "6D": "6D", "6d": "6D"}
"""Spellings of the supported closure types → their normal form."""
ROWS = {"3D": 3, "6D": 6}
"""Constraint rows of each closure type."""


def read_closure_file(path: Path) -> ClosureSpec:
    """Parse the closure file at `path` (3D and 6D closures, either spelling).

    Raises:
        ModelFileError: missing or unreadable file, or content `parse_closure_text` rejects.
    """
    return read_closures(path, CLOSURE_TYPES)


def parse_closure_text(text: str, source: str = "closure text") -> ClosureSpec:
    """Parse the YAML text of a closure file with 3D and 6D closures (`urdf.parse_closures`).

    Args:
        text: the YAML document.
        source: how messages name it.

    Raises:
        ModelFileError: invalid YAML, a missing key, entries of the wrong shape, or a type
            other than 3D/3d/6D/6d (the message names what was found).
    """
    return parse_closures(text, source, CLOSURE_TYPES)
