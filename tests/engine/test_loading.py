"""Loading from files: a weld of two massless revolute half-joints is the revolute closure it means."""

import numpy as np
import pytest

from t3kr.engine.loading import load_closed_loop, massless_spins
from t3kr.errors import ModelFileError
from t3kr.model.example_robots import example_path, five_bar_closures, five_bar_urdf

DYNAMICS_ATOL = 1e-12
"""Agreement of M, C q̇ and G of two models of one mechanism [SI]: round-off."""


def half_joint_five_bar(tmp_path, tip_inertial: str = ""):
    """The weld five-bar with the loop cut example-parallel-robots' way: both tips on revolute half-joints.

    Chain 1's fixed tip becomes a revolute joint coaxial with chain 2's tip joint; the tip
    links carry `tip_inertial` (none: massless, as the convention's closure frames).
    """
    text = five_bar_urdf(weld=True)
    start = text.index('<joint name="tip_1_fixed" type="fixed">')
    end = text.index("</joint>", start)
    half = text[start:end].replace('type="fixed"', 'type="revolute"').replace("tip_1_fixed", "tip_1_half")
    half = half.replace(
        'rpy="0 0 0" />',
        'rpy="0 0 0" />\n    <axis xyz="0 1 0" />\n    <limit lower="-6.3" upper="6.3" effort="50" velocity="50" />',
    )
    text = text[:start] + half + text[end:]
    start = text.index('<link name="tip_2">')
    text = text[:start] + f'<link name="tip_2">{tip_inertial}' + text[text.index("</link>", start) :]
    (tmp_path / "half.urdf").write_text(text)
    (tmp_path / "half.yaml").write_text(five_bar_closures(weld=True))
    return tmp_path / "half.urdf", tmp_path / "half.yaml"


def test_a_massless_half_joint_weld_loads_as_a_revolute_closure(tmp_path):
    robot = load_closed_loop(*half_joint_five_bar(tmp_path))
    assert robot.locked_joints == ("tip_joint",)
    assert (robot.model.nv, robot.rank, robot.mobility) == (5, 3, 2)
    point = load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))  # the same mechanism
    rng = np.random.default_rng(0)
    for _ in range(4):
        q, qd = rng.uniform(-0.2, 0.2, 2), rng.normal(size=2)
        for actual, expected in zip(robot.dynamics(q, qd), point.dynamics(q, qd), strict=True):
            np.testing.assert_allclose(actual, expected, atol=DYNAMICS_ATOL)


def test_the_spin_of_the_half_joints_is_found_and_is_massless(tmp_path):
    import pinocchio as pin

    from t3kr.engine.closures import read_closures

    urdf, closures = half_joint_five_bar(tmp_path)
    model = pin.buildModelFromUrdf(str(urdf))
    locked, assembled = massless_spins(model, read_closures(closures))
    assert locked == ["tip_joint"] and assembled.shape == (model.nq,)


def test_a_spin_with_inertia_is_a_real_freedom_and_is_refused(tmp_path):
    rotor = '<inertial><origin xyz="0 0 0" rpy="0 0 0" /><mass value="0.02" /><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6" /></inertial>'  # noqa: E501
    with pytest.raises(ModelFileError, match=r"leave 3 degree\(s\) of freedom"):
        load_closed_loop(*half_joint_five_bar(tmp_path, rotor))


def test_the_projects_own_examples_lock_nothing():
    for urdf, closures in (("five_bar.urdf", "five_bar_3d.yaml"), ("five_bar_6d.urdf", "five_bar_6d.yaml")):
        assert load_closed_loop(example_path(urdf), example_path(closures)).locked_joints == ()
