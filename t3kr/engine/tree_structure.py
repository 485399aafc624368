"""Structure of the Pinocchio tree's M, C and g that the single-state path exploits.

`tree_support`: which entries can be non-zero at all (joints on one branch);
`constant_structure`: which entries do not depend on the state (found by sampling);
`constant_branches`: the branches whose terms are all constant, which Pinocchio can skip.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def tree_support(model: pin.Model) -> np.ndarray:
    """(nv, nv) booleans: whether joints i and j are on one branch (one supports the other).

    Outside this pattern M and Pinocchio's C are zero by structure (one-dimensional joints).
    """
    ancestors = []
    for joint in range(1, model.njoints):
        chain, parent = {joint}, model.parents[joint]
        while parent != 0:
            chain.add(parent)
            parent = model.parents[parent]
        ancestors.append(chain)
    index = [model.joints[joint].idx_v for joint in range(1, model.njoints)]
    support = np.zeros((model.nv, model.nv), dtype=bool)
    for a, chain in enumerate(ancestors):
        for b in range(len(ancestors)):
            if b + 1 in chain or a + 1 in ancestors[b]:
                support[index[a], index[b]] = True
    return support


STRUCTURE_SAMPLES = 8
"""Random tree states (fixed seed) at which `constant_structure` compares M, C and g."""

STRUCTURE_TOLERANCE = 1e-12
"""Variation of an entry of M or g (or size of an entry of C), relative to the largest entry,
below which it counts as constant (zero for C, which is linear in v)."""


def constant_structure(model: pin.Model, gravity_model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Entries of the tree's M, C and g that do not depend on the state.

    M, C and g at `STRUCTURE_SAMPLES` random configurations and velocities of the tree
    (not assembled; a fixed seed, so every object gets the same answer): M's entries that
    vary by less than `STRUCTURE_TOLERANCE` are constants (a prismatic joint's mass, a
    joint about a principal axis), C's entries that stay that small are zeros, g's that
    vary that little are constants.

    Returns:
        M (nv, nv) with NaN where it varies, whether each entry of C is zero (nv, nv), and
        g (nv,) with NaN where it varies.
    """
    rng = np.random.default_rng(0)
    data, g_data = model.createData(), gravity_model.createData()
    mass_samples, coriolis_samples, gravity_samples = [], [], []
    for _ in range(STRUCTURE_SAMPLES):
        q, v = rng.uniform(-np.pi, np.pi, model.nq), rng.normal(size=model.nv)
        mass = pin.crba(model, data, q)
        mass_samples.append(np.triu(mass) + np.triu(mass, 1).T)
        coriolis_samples.append(pin.computeCoriolisMatrix(model, data, q, v).copy())
        gravity_samples.append(pin.computeGeneralizedGravity(gravity_model, g_data, q).copy())
    masses, coriolis, gravity = np.array(mass_samples), np.array(coriolis_samples), np.array(gravity_samples)
    mass = np.where(np.ptp(masses, axis=0) <= STRUCTURE_TOLERANCE * np.abs(masses).max(), masses[0], np.nan)
    coriolis_zero = np.abs(coriolis).max(axis=0) <= STRUCTURE_TOLERANCE * np.abs(coriolis).max()
    g = np.where(np.ptp(gravity, axis=0) <= STRUCTURE_TOLERANCE * max(np.abs(gravity).max(), 1.0), gravity[0], np.nan)
    return mass, coriolis_zero, g


def constant_branches(model: pin.Model, mass: np.ndarray, coriolis_zero: np.ndarray, gravity: np.ndarray) -> list[int]:
    """Joints of the branches (subtrees of the fixed base) whose M, C and g are all constant.

    A branch has no coupling with the others (M and C are zero between branches), so
    Pinocchio can run on the tree without these branches (here the subplates' x, y, z and
    the TCP's x, y, z, ψ): their terms are the constants of `constant_structure`.
    """
    children: dict[int, list[int]] = {}
    for joint in range(1, model.njoints):
        children.setdefault(model.parents[joint], []).append(joint)
    locked: list[int] = []
    for root in children.get(0, []):
        subtree, stack = [], [root]
        while stack:
            joint = stack.pop()
            subtree.append(joint)
            stack.extend(children.get(joint, []))
        index = np.array([model.joints[joint].idx_v for joint in subtree])
        block = np.ix_(index, index)
        if np.isfinite(mass[block]).all() and coriolis_zero[block].all() and np.isfinite(gravity[index]).all():
            locked.extend(subtree)
    return sorted(locked)
