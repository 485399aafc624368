"""MuJoCo as a second engine: the T3KR in MJCF and a plant with the `T3KRPlant` interface.

Optional: needs the `mujoco` extra (`pip install -e ".[mujoco]"`). Nothing else in the
toolkit imports this package at module level.
"""

from t3kr.mujoco.mjcf import DEFAULT_INTEGRATOR, DEFAULT_SOLIMP, DEFAULT_SOLREF, DEFAULT_TIMESTEP, mjcf
from t3kr.mujoco.plant import MujocoPlant, constraint_jacobian, full_inertia

__all__ = [
    "DEFAULT_INTEGRATOR",
    "DEFAULT_SOLIMP",
    "DEFAULT_SOLREF",
    "DEFAULT_TIMESTEP",
    "MujocoPlant",
    "constraint_jacobian",
    "full_inertia",
    "mjcf",
]
