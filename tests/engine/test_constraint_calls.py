"""Pinocchio's constraint API is called from one module only: `t3kr.engine.constraints`."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = (ROOT / "t3kr", ROOT / "control", ROOT / "identification")
ALLOWED = ROOT / "t3kr" / "engine" / "constraints.py"
CONSTRAINT_API = {
    "RigidConstraintModel",
    "RigidConstraintData",
    "StdVec_RigidConstraintModel",
    "StdVec_RigidConstraintData",
    "ContactType",
    "ProximalSettings",
    "initConstraintDynamics",
    "constraintDynamics",
    "computeConstraintDynamicsDerivatives",
    "getConstraintsJacobian",
    "getConstraintJacobian",
    "contactInverseDynamics",
    "impulseDynamics",
    "getKKTContactDynamicMatrixInverse",
    "computeKKTContactDynamicMatrixInverse",
    "BaumgarteCorrectorParameters",
}
"""Names of `pinocchio`'s closed-chain and contact dynamics (pin 4.1)."""


def constraint_calls(path: Path) -> list[str]:
    """`pin.<name>` / `pinocchio.<name>` uses and `from pinocchio import <name>` of the API in a file."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Attribute) and node.attr in CONSTRAINT_API:
            if isinstance(node.value, ast.Name) and node.value.id in ("pin", "pinocchio"):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.value.id}.{node.attr}")
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pinocchio"):
            found += [
                f"{path.relative_to(ROOT)}:{node.lineno} {a.name}" for a in node.names if a.name in CONSTRAINT_API
            ]
    return found


def test_only_the_engine_constraints_module_calls_the_constraint_api():
    sources = [path for folder in FOLDERS for path in sorted(folder.rglob("*.py")) if path != ALLOWED]
    offenders = [call for path in sources for call in constraint_calls(path)]
    assert offenders == [], f"Pinocchio constraint calls outside t3kr/engine/constraints.py: {offenders}"


def test_the_search_sees_the_calls_of_the_constraints_module():
    calls = " ".join(constraint_calls(ALLOWED))
    for name in ("RigidConstraintModel", "initConstraintDynamics", "constraintDynamics", "ProximalSettings"):
        assert f"pin.{name}" in calls
