"""The code points to the project's own docs: no reference to an outside brief, no dead anchor.

A docstring or comment that says "docs/design.md#indices" is plain text to Sphinx, so the
build (even with -W) does not check it: this test does. Anchors are computed as MyST computes
them (`myst_heading_anchors = 3` in docs/conf.py: headings of levels 1 to 3, GitHub-style slugs,
a repeated slug suffixed -1, -2, ...).
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SKIPPED_DIRS = {".git", ".venv", "_build", "gallery", "__pycache__", "node_modules", ".mypy_cache", ".ruff_cache"}
ANCHOR_LEVELS = 3
"""`myst_heading_anchors` in docs/conf.py: headings down to this level get an anchor."""

OUTSIDE_BRIEF = "DESIGN " + "\u00a7"
"""How code used to cite the brief that users never see (spelt here so this file does not match)."""

POINTER = re.compile(r"docs/(?P<page>[\w./-]+?\.md)#(?P<anchor>[\w-]+)")
HEADING = re.compile(r"^(?P<level>#{1,6})[ \t]+(?P<title>.*?)(?:[ \t]+#+)?[ \t]*$")
FENCE = re.compile(r"^[ \t]*(?P<fence>`{3,}|~{3,}|:{3,})(?P<info>.*)$")
INCLUDE = re.compile(r"^\{include\}\s+(?P<path>\S+)\s*$")
OPTION = re.compile(r'^:(?P<name>start-after|end-before):\s*"?(?P<value>.*?)"?\s*$')
_GITHUB_CLEAN = re.compile(r"[^\w\u4e00-\u9fff\- ]")


def github_slug(title: str) -> str:
    """MyST's default slug (`myst_parser.slugs.github_slugify`): lower case, spaces to '-', punctuation out."""
    return _GITHUB_CLEAN.sub("", title.lower().replace(" ", "-"))


def heading_text(markdown: str) -> str:
    """The text MyST slugifies: its text and inline code, without math, link targets or emphasis marks."""
    text = re.sub(r"\$[^$]*\$", "", markdown)  # inline math is not text
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)  # a link's text, not its target
    text = re.sub(r"\{[\w:-]+\}`([^`]*)`", r"\1", text)  # a role's content
    return text.replace("`", "").replace("*", "")


def text_files() -> list[Path]:
    """The repository's tracked text files (a walk of the tree when git is not available)."""
    try:
        listed = subprocess.run(
            ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, timeout=30
        ).stdout.decode()
        candidates = [ROOT / name for name in listed.split("\0") if name]
    except (OSError, subprocess.SubprocessError):
        candidates = [
            path
            for path in ROOT.rglob("*")
            if path.is_file() and not SKIPPED_DIRS.intersection(path.relative_to(ROOT).parts)
        ]
    files = []
    for path in candidates:
        if not path.is_file():  # deleted in the work tree, not yet in the index
            continue
        try:
            path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue  # binary: images, archives
        files.append(path)
    return files


def _headings(lines: list[str]) -> list[tuple[int, str]]:
    """(level, title) of the Markdown headings outside fenced blocks; an include's headings in place."""
    out: list[tuple[int, str]] = []
    fence: str | None = None
    block: list[str] = []
    for line in lines:
        match = FENCE.match(line)
        if fence is None:
            if match:
                fence, block = match["fence"], [match["info"].strip()]
                continue
            heading = HEADING.match(line)
            if heading:
                out.append((len(heading["level"]), heading["title"]))
            continue
        if match and match["fence"][0] == fence[0] and len(match["fence"]) >= len(fence) and not match["info"].strip():
            out += _included_headings(block)
            fence = None
        else:
            block.append(line.strip())
    return out


def _included_headings(block: list[str]) -> list[tuple[int, str]]:
    """Headings of the part of a file that an ``{include}`` directive brings in, else none."""
    directive = INCLUDE.match(block[0]) if block else None
    if directive is None:
        return []
    options = {m["name"]: m["value"] for m in map(OPTION.match, block[1:]) if m}
    text = (DOCS / directive["path"]).read_text(encoding="utf-8")
    if "start-after" in options:
        text = text.split(options["start-after"], 1)[1]
    if "end-before" in options:
        text = text.split(options["end-before"], 1)[0]
    return _headings(text.splitlines())


def page_anchors(page: Path) -> set[str]:
    """The anchors MyST gives a page's headings (levels 1 to `ANCHOR_LEVELS`)."""
    anchors: set[str] = set()
    for level, title in _headings(page.read_text(encoding="utf-8").splitlines()):
        if level > ANCHOR_LEVELS:
            continue
        slug = github_slug(heading_text(title))
        if not slug:
            continue
        unique, suffix = slug, 0
        while unique in anchors:
            suffix += 1
            unique = f"{slug}-{suffix}"
        anchors.add(unique)
    return anchors


def pointers() -> list[tuple[str, int, str, str]]:
    """(file, line, page, anchor) of every "docs/<page>.md#<anchor>" in the tracked text files."""
    found = []
    for path in text_files():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            for match in POINTER.finditer(line):
                found.append((str(path.relative_to(ROOT)), number, match["page"], match["anchor"]))
    return found


def test_no_reference_to_the_outside_brief() -> None:
    offenders = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in text_files()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if OUTSIDE_BRIEF in line
    ]
    assert offenders == [], f"cite a page of docs/ instead of the brief: {offenders}"


def test_every_docs_pointer_names_a_page_and_a_heading() -> None:
    found = pointers()
    assert len(found) >= 20, f"expected the code's pointers to docs/design.md and docs/theory.md, found {found}"
    anchors: dict[str, set[str]] = {}
    dead = []
    for where, number, page, anchor in found:
        path = DOCS / page
        if not path.is_file():
            dead.append(f"{where}:{number}: no page docs/{page}")
            continue
        if page not in anchors:
            anchors[page] = page_anchors(path)
        if anchor not in anchors[page]:
            dead.append(f"{where}:{number}: docs/{page} has no heading with anchor #{anchor}")
    assert dead == [], "\n".join(dead)


@pytest.mark.parametrize(
    ("heading", "anchor"),
    [
        ("Indices", "indices"),
        ("Estimators of F", "estimators-of-f"),
        ("FF-RISE and FF-ST-SMC", "ff-rise-and-ff-st-smc"),
        ("Table 2 gains", "table-2-gains"),
        ("Fair tuning: `t3kr tune`, step by step", "fair-tuning-t3kr-tune-step-by-step"),
        ("Speed (1 kHz, α = 1.6)", "speed-1-khz-α--16"),
    ],
)
def test_anchors_are_computed_as_myst_does(heading: str, anchor: str) -> None:
    assert github_slug(heading_text(heading)) == anchor


def test_slugs_agree_with_myst_on_every_heading() -> None:
    slugs = pytest.importorskip("myst_parser.slugs", reason="needs the docs extra (myst-parser)")
    pages = sorted(DOCS.glob("*.md"))
    titles = [heading_text(title) for page in pages for _, title in _headings(page.read_text().splitlines())]
    assert len(titles) > 30
    for title in titles:
        assert github_slug(title) == slugs.github_slugify(title), title


def test_a_dead_anchor_is_found(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text("# Page\n\n```text\n# not a heading\n```\n\n## Same\n\n## Same\n\n#### Too deep\n")
    assert page_anchors(page) == {"page", "same", "same-1"}


def _include_targets(page: Path) -> list[str]:
    """The files a page's ``{include}`` directives bring in, outside and inside fenced blocks."""
    targets = []
    for line in page.read_text(encoding="utf-8").splitlines():
        match = FENCE.match(line)
        info = match["info"].strip() if match else ""
        directive = INCLUDE.match(info)
        if directive:
            targets.append(directive["path"])
    return targets


def test_no_page_includes_the_readme() -> None:
    """The guide pages own their text: the README is the front door, never a source of a page."""
    offenders = [
        f"{page.relative_to(ROOT)}: {target}"
        for page in sorted(DOCS.rglob("*.md"))
        if "_build" not in page.parts and "gallery" not in page.parts
        for target in _include_targets(page)
        if Path(target).name.lower() == "readme.md"
    ]
    assert offenders == [], f"a page includes the README; write the text in the page: {offenders}"


def test_an_include_of_the_readme_is_found(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text('# Page\n\n```{include} ../README.md\n:start-after: "## Results"\n```\n')
    assert _include_targets(page) == ["../README.md"]
