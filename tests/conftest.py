import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import settings

import t3kr
from t3kr.experiments.run import Run

# Time is not a property under test: on a shared 2-core machine one example can take 100x its
# usual time, and Hypothesis's 200 ms deadline then fails the test as flaky.
settings.register_profile("t3kr", deadline=None)
settings.load_profile("t3kr")

TARGET = [0.0, -1.1, -1.15]

MODEL_FILE_RTOL = 1e-9
"""Relative tolerance on the numbers of a generated model file against its committed text:
the last digits of a printed float depend on the CPU and the math library."""


def _numbers(text: str) -> list[float] | None:
    """The numbers of an attribute such as "0.1 -0.2 3", or None if it is not all numbers."""
    try:
        return [float(word) for word in text.split()] or None
    except ValueError:
        return None


def _assert_same_xml(committed: ET.Element, generated: ET.Element, where: str) -> None:
    assert committed.tag == generated.tag, f"{where}: <{committed.tag}> against <{generated.tag}>"
    here = f"{where}/{committed.tag}[{committed.get('name', '')}]"
    assert committed.keys() == generated.keys(), here
    for key, text in committed.items():
        numbers = _numbers(text)
        if numbers is None:
            assert text == generated.get(key), f"{here} {key}"
        else:
            desired = _numbers(generated.get(key, ""))
            assert desired is not None and len(desired) == len(numbers), f"{here} {key}"
            np.testing.assert_allclose(numbers, desired, rtol=MODEL_FILE_RTOL, atol=1e-12, err_msg=f"{here} {key}")
    assert len(committed) == len(generated), here
    for a, b in zip(committed, generated, strict=True):
        _assert_same_xml(a, b, here)


def _comments(text: str, marker: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip().startswith(marker)]


def assert_same_model_file(committed: str, generated: str, name: str) -> None:
    """A committed URDF, MJCF or closure file says what the generator writes today.

    Compared by parsed values (numbers within `MODEL_FILE_RTOL`), never as float text.
    """
    if name.endswith((".yaml", ".yml")):
        assert _comments(committed, "#") == _comments(generated, "#"), name
        assert yaml.safe_load(committed) == yaml.safe_load(generated), name
    else:
        assert _comments(committed, "<!--") == _comments(generated, "<!--"), name
        _assert_same_xml(ET.fromstring(committed), ET.fromstring(generated), name)


@pytest.fixture(scope="session")
def same_model_file():
    """`assert_same_model_file(committed, generated, name)`, for tests of generated files."""
    return assert_same_model_file


@pytest.fixture(scope="session")
def robot() -> t3kr.T3KR:
    return t3kr.T3KR()


@pytest.fixture(scope="session")
def workspace_grid() -> np.ndarray:
    """Poses X = [x, y, z, ψ] over the useful workspace, shape (N, 4)."""
    xs = np.linspace(-0.2, 0.2, 4)
    zs = np.linspace(-0.75, -1.1, 4)
    psis = (-0.3, 0.0, 0.3)
    return np.array([[x, y, z, psi] for x in xs for y in xs for z in zs for psi in psis])


def _synthetic_replay_run(
    robot: t3kr.T3KR,
    duration: float = 1.0,
    rate: float = 300.0,
    controller: str = "IRC",
    scenario: int = 1,
    seed: int = 0,
    offset: float = 1e-3,
) -> Run:
    """A move across the workspace with a throw at 0.6·duration; X_d = X + offset along x."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    s = 0.5 * (1.0 - np.cos(np.pi * t / duration))
    start, end = np.array([-0.15, 0.15, -0.85, 0.0]), np.array([0.15, -0.15, -1.0, 0.1])
    X = start + s[:, None] * (end - start)
    q = np.array([robot.inverse_kinematics(pose) for pose in X])
    zeros = np.zeros_like(q)
    k = int(np.searchsorted(t, 0.6 * duration))
    return Run(
        t=t, q_d=q, qd_d=zeros, qdd_d=zeros, q=q, qd=zeros, q_meas=q, tau=zeros,
        X_d=X + np.array([offset, 0.0, 0.0, 0.0]), X=X, Xd=zeros,
        payload=np.where((t >= 0.2 * duration) & (t < t[k]), 0.1, 0.0),
        release_times=t[k : k + 1], release_states=np.array([[*X[k], 0.0, -2.3, 1.6, 0.0]]),
        metadata={"controller": controller, "scenario": scenario, "seed": seed, "target": TARGET, "masses": [0.1]},
    )  # fmt: skip


@pytest.fixture(scope="session")
def synthetic_t3kr_run():
    """Factory of short synthetic T3KR runs for replay tests: `synthetic_t3kr_run(robot, duration=...)`."""
    return _synthetic_replay_run


PLUGINS = Path(__file__).resolve().parent / "plugins"
"""Folder of `foreign_controllers.py`: controllers imported by path, as a user's would be."""

BROKEN_MODULES = {
    "broken_syntax": 'class Broken:\n    name = "broken"\n    def step(self, k, q, qd)\n        return q\n',
    "failing_import": "import a_module_that_does_not_exist  # noqa: F401\n",
}
"""Plug-in modules written at test time (a syntax error cannot sit in the tree: ruff parses it)."""


@pytest.fixture(scope="session")
def plugin_folders(tmp_path_factory) -> list[str]:
    """The folders to put on sys.path for the plug-in tests: `tests/plugins` and one of broken modules."""
    broken = tmp_path_factory.mktemp("broken_plugins")
    for name, text in BROKEN_MODULES.items():
        (broken / f"{name}.py").write_text(text)
    return [str(PLUGINS), str(broken)]


@pytest.fixture
def foreign_controllers(monkeypatch, plugin_folders) -> str:
    """Put `tests/plugins` (and a folder of broken modules) on sys.path and PYTHONPATH.

    PYTHONPATH is set in this process's environment, so that processes started later (a
    Dask worker, the CLI in a subprocess) import the module by its path too.

    Returns:
        The module name to write paths with: "foreign_controllers".
    """
    for folder in reversed(plugin_folders):
        monkeypatch.syspath_prepend(folder)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([*plugin_folders, *filter(None, [os.environ.get("PYTHONPATH")])]))
    return "foreign_controllers"
