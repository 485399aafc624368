import numpy as np
import pytest

pytest.importorskip("mujoco")


@pytest.fixture(scope="session")
def central_pose() -> np.ndarray:
    """X [m, rad] near the middle of the workspace (the pose of tests/test_plant.py)."""
    return np.array([0.02, -0.01, -0.88, 0.0])


@pytest.fixture(scope="session")
def workspace_poses() -> np.ndarray:
    """50 poses X = [x, y, z, ψ] drawn over the useful workspace, shape (50, 4)."""
    rng = np.random.default_rng(15)
    low, high = np.array([-0.2, -0.2, -1.1, -0.3]), np.array([0.2, 0.2, -0.75, 0.3])
    return low + (high - low) * rng.random((50, 4))


@pytest.fixture(scope="session")
def torque_history(robot) -> tuple[np.ndarray, np.ndarray, float]:
    """(q0 [rad], torques [N·m] of shape (200, 4) at 1 kHz, period [s]): gravity hold plus swings."""
    q0 = robot.inverse_kinematics([0.05, -0.03, -0.9, 0.1])
    t = np.arange(200) * 1e-3
    swings = np.outer(np.sin(2 * np.pi * 5 * t), [20.0, -15.0, 10.0, -5.0])
    swings += np.outer(np.cos(2 * np.pi * 3 * t), [5.0, 8.0, -6.0, 4.0])
    return q0, robot.G(q0) + swings, 1e-3
