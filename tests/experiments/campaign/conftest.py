import math
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")
pytest.importorskip("scipy")

TINY = textwrap.dedent(
    """
    scenario = 1
    controllers = ["IRC", "FF-RISE"]
    samples = 6
    seed = 11
    bootstrap_resamples = 200

    [vary]
    rear_arm_inertia_error = {uniform = [-0.25, 0.25]}
    actuator_inertia_error = {uniform = [-0.25, 0.25]}
    noise_std = {loguniform = [1e-7, 1e-5]}

    [fixed]
    duration = 0.08
    """
)
"""A campaign of 12 runs of 80 ms each: a few seconds on one worker."""


@pytest.fixture
def tiny_spec_file(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="session")
def tiny_text() -> str:
    return TINY


def _comparable(table) -> list[dict]:
    """Rows with NaN replaced by a marker, so two tables compare with ==."""
    rows = table.to_pylist()
    for row in rows:
        for key, value in row.items():
            if isinstance(value, float) and math.isnan(value):
                row[key] = "nan"
    return rows


@pytest.fixture(scope="session")
def comparable():
    return _comparable
