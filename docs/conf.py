"""Sphinx configuration: API reference from the docstrings, the README's sections, the examples' gallery.

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (``pip install -e ".[docs]"``).
"""

from __future__ import annotations

import importlib.metadata
import os
import re
import sys

from sphinx.application import Sphinx

project = "T3KR"
author = "T3KR contributors"
copyright = "T3KR contributors"
release = importlib.metadata.version("t3kr")
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "gallery/*.ipynb", "gallery/*.py", "gallery/*.zip"]
templates_path = ["_templates"]

# MyST: the README's Markdown (tables, $math$ is not used there), headings anchored for links.
myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3

# API reference: autosummary writes one page per module under api/generated/, autodoc fills them.
autosummary_generate = True
autosummary_imported_members = False
# Each object is documented once, in the module that defines it: the packages' __all__ re-exports
# are not documented again (ignore-module-all), so references have one target.
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_class_signature = "separated"
autodoc_preserve_defaults = True

# Google-style docstrings (ruff's `D` rules, convention = "google").
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_attr_annotations = True
napoleon_use_ivar = True  # an Attributes section is a field list, not a second attribute entry

# Names in signatures that autodoc cannot resolve to a documented target (third-party types
# with no intersphinx inventory offline, and private aliases); listed, so -W stays meaningful.
nitpicky = False

html_theme = "furo"
html_title = f"T3KR {release}"

# Gallery of examples/: every example runs during the build (each takes 2-15 s, about 45 s in
# all), its printed output shown. Figures are captured from matplotlib when each script ends;
# the scripts that print tables only name a committed thumbnail (`sphinx_gallery_thumbnail_path`,
# made by docs/make_figures.py). Environment T3KR_DOCS_RUN_NONE=1 runs none (a quick build).
_run_pattern = r"^$" if os.environ.get("T3KR_DOCS_RUN_NONE") else r"/[a-z0-9_]+\.py$"
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # gallery_argv, named in the conf below
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "gallery",
    "filename_pattern": _run_pattern,
    "ignore_pattern": r"__init__\.py",
    "reset_argv": "gallery_argv.reset_argv",
    "download_all_examples": False,
    "abort_on_example_error": True,
    "min_reported_time": 1,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "remove_config_comments": True,
    "show_memory": False,
    "write_computation_times": False,
}


def _examples_may_exit() -> None:
    """Let the examples end with ``raise SystemExit(main())``, as STYLE.md asks.

    sphinx-gallery runs each example as ``__main__`` and does not catch ``SystemExit``, which
    would end the whole build with the example's status (0: a silent, truncated build). Exit 0
    ends the example; any other status fails the build as an example error.
    """
    from sphinx_gallery import gen_rst

    run = gen_rst._exec_once.__call__

    def call(self: gen_rst._exec_once) -> None:
        try:
            run(self)
        except SystemExit as stop:
            if stop.code not in (0, None):
                raise RuntimeError(f"the example exited with status {stop.code}") from stop

    gen_rst._exec_once.__call__ = call  # type: ignore[method-assign]


_examples_may_exit()

_TABLE_LINE = re.compile(r"^\s*\|.*\|\s*$")
_INLINE = re.compile(r"(?P<markup>:[\w:+-]+:`[^`]*`|``[^`]+``|`[^`]+`_)|(?<![\w`])`(?P<code>[^`]+)`(?P<after>\w?)")
"""reST roles and literals (kept as they are), or Markdown code in single backticks."""


def _plain_line(line: str) -> str:
    out, position = [], 0
    for match in _INLINE.finditer(line):
        out.append(line[position : match.start()].replace("|", "\\|"))
        if match["markup"]:
            out.append(match["markup"])
        else:
            out.append(f"``{match['code']}``" + (f"\\ {match['after']}" if match["after"] else ""))
        position = match.end()
    out.append(line[position:].replace("|", "\\|"))
    return "".join(out)


def _plain_docstring(lines: list[str]) -> list[str]:
    """Read the docstrings as they are written: plain text with Markdown touches.

    They put code in single backticks, norms and absolute values in bars (``|x|``) and tables
    in Markdown (``| a | b |``); in reStructuredText these would be references, substitutions and
    line blocks. Outside reST roles and literals, bars are escaped and single backticks become
    literals; a Markdown table becomes a preformatted block.
    """
    out: list[str] = []
    in_table = False
    for line in lines:
        if _TABLE_LINE.match(line):
            if not in_table:
                indent = line[: len(line) - len(line.lstrip())]
                out += ["", f"{indent}.. code-block:: text", ""]
                in_table = True
            out.append("    " + line)
            continue
        if in_table and line.strip():
            out.append("")
        in_table = False
        out.append(_plain_line(line))
    return out


def _process_docstring(app: Sphinx, what: str, name: str, obj: object, options: object, lines: list[str]) -> None:
    lines[:] = _plain_docstring(lines)


def setup(app: Sphinx) -> None:
    """Register the docstring reader (before napoleon's, which has priority 500)."""
    app.connect("autodoc-process-docstring", _process_docstring, priority=400)


# Short attribute names (`n`, `q`) are documented on several classes: an ambiguous cross-reference
# is rendered as the first match, which is not an error of the documentation.
suppress_warnings = ["ref.python"]
