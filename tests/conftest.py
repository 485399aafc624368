import numpy as np
import pytest

import t3kr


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
