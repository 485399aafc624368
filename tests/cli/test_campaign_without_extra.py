"""The toolkit imports without the campaign extra, and `t3kr campaign` then says which extra to install."""

import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "campaign.toml"

SCRIPT = """
import sys
for name in ("dask", "distributed", "pyarrow", "scipy"):
    sys.modules[name] = None  # import of any of them now fails, as if not installed
import t3kr, t3kr.cli, t3kr.experiments, t3kr.experiments.campaign
raise SystemExit(t3kr.cli.main(["campaign", sys.argv[1], "--out", sys.argv[2]]))
"""


def test_campaign_without_the_extra_is_a_one_line_error(tmp_path):
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(EXAMPLE), str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2, result.stderr
    error = result.stderr.strip()
    assert "\n" not in error and "t3kr[campaign]" in error and "dask" in error
    assert not (tmp_path / "out").exists()
