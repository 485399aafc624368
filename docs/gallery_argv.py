"""Command-line arguments of the examples when the gallery runs them (sphinx-gallery's ``reset_argv``).

The gallery runs each example in its own folder with no arguments. Two of them write an HTML
replay by default (``--replay five_bar.html``); during the build it goes to a temporary folder,
so that building the docs leaves no file in ``examples/``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

REPLAY_WRITERS = ("five_bar", "delta3")
"""Examples with a ``--replay PATH`` option whose default writes into the working folder."""


class ResetArgv:
    """The arguments of one example: ``--replay`` into a temporary folder, else none."""

    def __repr__(self) -> str:
        return "gallery_argv.ResetArgv"

    def __call__(self, gallery_conf: dict[str, Any], script_vars: dict[str, Any]) -> list[str]:
        """Return sys.argv[1:] for the example named in ``script_vars["src_file"]``."""
        name = Path(script_vars["src_file"]).stem
        if name in REPLAY_WRITERS:
            folder = Path(tempfile.gettempdir()) / "t3kr-docs-gallery"
            folder.mkdir(exist_ok=True)
            return ["--replay", str(folder / f"{name}.html")]
        return []


reset_argv = ResetArgv()
