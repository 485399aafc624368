import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

mujoco = pytest.importorskip("mujoco")

from t3kr import ParameterError, RobotParameters  # noqa: E402
from t3kr.model.urdf import generate_urdf  # noqa: E402
from t3kr.mujoco import MujocoPlant, full_inertia, mjcf  # noqa: E402


def test_bodies_carry_the_urdf_masses_and_inertias():
    model = mujoco.MjModel.from_xml_string(mjcf())
    for link in ET.fromstring(generate_urdf()).findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        body = model.body(link.get("name"))
        inertia = inertial.find("inertia")
        assert body.mass[0] == float(inertial.find("mass").get("value"))
        np.testing.assert_array_equal(body.ipos, [float(v) for v in inertial.find("origin").get("xyz").split()])
        np.testing.assert_array_equal(body.inertia, [float(inertia.get(k)) for k in ("ixx", "iyy", "izz")])
    assert model.nv == 22 and model.neq == 6 and model.nu == 4


def test_rotor_inertia_is_the_armature_of_the_actuated_joints():
    params = RobotParameters()
    model = mujoco.MjModel.from_xml_string(mjcf(params))
    armature = {model.joint(j).name: model.dof_armature[model.joint(j).dofadr[0]] for j in range(model.njnt)}
    assert {name for name, value in armature.items() if value > 0} == {f"actuator_{i}" for i in range(1, 5)}
    assert armature["actuator_1"] == pytest.approx(params.reflected_actuator_inertia, rel=1e-15)


def test_tree_inertia_and_bias_equal_pinocchio_at_assembled_states(robot, workspace_poses):
    plant = MujocoPlant()
    pinocchio_model, pinocchio_data = robot.closed_loop.model, robot.closed_loop.data
    order = plant.from_pinocchio
    rng = np.random.default_rng(1)
    for pose in workspace_poses[:10]:
        state = robot.assemble(robot.inverse_kinematics(pose), rng.normal(0.0, 1.0, 4))
        plant.data.qpos[:], plant.data.qvel[:] = state.configuration[order], state.velocity[order]
        mujoco.mj_forward(plant.model, plant.data)
        mass = pin.crba(pinocchio_model, pinocchio_data, state.configuration)
        mass = (np.triu(mass) + np.triu(mass, 1).T)[np.ix_(order, order)]
        bias = pin.rnea(pinocchio_model, pinocchio_data, state.configuration, state.velocity, np.zeros(22))[order]
        np.testing.assert_allclose(full_inertia(plant.model, plant.data), mass, rtol=0, atol=1e-12)
        np.testing.assert_allclose(plant.data.qfrc_bias, bias, rtol=0, atol=1e-10)
        # The assembly closes MuJoCo's connects too, to the model file's 14 significant digits.
        assert np.abs(plant.data.efc_pos).max() < 1e-13


@pytest.mark.parametrize(
    ("option", "value", "match"),
    [
        ("integrator", "Verlet", "integrator"),
        ("timestep", 0.0, "timestep"),
        ("solref", (-1e8, 2e4), "solref"),
        ("solimp", (0.9, 1.0, 0.001, 0.5, 2.0), "solimp"),
    ],
)
def test_bad_options_raise(option, value, match):
    with pytest.raises(ParameterError, match=match):
        mjcf(**{option: value})


def test_an_inertia_scale_is_refused():
    with pytest.raises(ParameterError, match="inertia_scale"):
        mjcf(RobotParameters().with_inertia_error(1.25))
