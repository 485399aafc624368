"""Provenance: the code digest follows the code, not its documentation."""

import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.provenance import _closure, code_digest, is_current, provenance

SCRIPT = '''"""A study."""

# why: a comment
from t3kr import checks


def main():
    """Its docstring."""
    text = """a string
# that looks like a comment
"""
    return checks.positive("x", 1.0), text
'''


def digest_of(tmp_path, text):
    path = tmp_path / "study.py"
    path.write_text(text)
    return code_digest([str(path)])


def test_documentation_does_not_change_the_digest_and_code_does(tmp_path):
    base = digest_of(tmp_path, SCRIPT)
    assert digest_of(tmp_path, SCRIPT.replace("Its docstring.", "Another docstring,\n    on two lines.")) == base
    assert digest_of(tmp_path, SCRIPT.replace("# why: a comment", "# another comment\n\n")) == base
    # Edits change the size: the digest reads a file once per version (mtime, size), and two writes
    # within the file system's clock tick share an mtime.
    assert digest_of(tmp_path, SCRIPT.replace("1.0", "12.5")) != base
    # A line inside a string is code, even when it starts with '#'.
    assert digest_of(tmp_path, SCRIPT.replace("# that looks", "# which looks")) != base


def test_the_closure_follows_the_imports(tmp_path):
    path = tmp_path / "study.py"
    path.write_text(SCRIPT)
    modules = _closure([str(path)])
    assert {"t3kr.checks", "t3kr.errors", "t3kr"} <= set(modules)  # the package's __init__ runs first
    assert "t3kr.cli.commands" not in modules
    assert {"t3kr.experiments.tuning.runner", "t3kr.control.irc"} <= set(_closure(["t3kr.jobs.leaderboard"]))


def test_a_record_is_current_until_its_code_changes(tmp_path):
    path = tmp_path / "study.py"
    path.write_text(SCRIPT)
    record = {"provenance": provenance([str(path)], command="python study.py")}
    assert record["provenance"]["command"] == "python study.py"
    assert is_current(record)
    path.write_text(SCRIPT.replace("1.0", "30.0"))  # another size: see the first test
    assert not is_current(record)
    with pytest.raises(ParameterError, match="no provenance"):
        is_current({"results": []})


def test_unknown_entries_are_named(tmp_path):
    with pytest.raises(ParameterError, match="not a module of the toolkit"):
        code_digest(["numpy"])
    with pytest.raises(ParameterError, match="no such script"):
        code_digest([str(tmp_path / "missing.py")])
