from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from t3kr import ModelFileError, RobotParameters
from t3kr.engine.closures import read_closures
from t3kr.model.build import build_closed_loop_model
from t3kr.model.file_numbers import format_numbers
from t3kr.model.urdf import (
    DEFAULT_CLOSURES,
    DEFAULT_URDF,
    T3KR_CLOSURE_TYPES,
    generate_closures,
    generate_urdf,
)


def test_committed_urdf_is_the_generated_one(same_model_file):
    same_model_file(DEFAULT_URDF.read_text(), generate_urdf(RobotParameters()), "t3kr.urdf")


def test_committed_closure_file_is_the_generated_one(same_model_file):
    same_model_file(DEFAULT_CLOSURES.read_text(), generate_closures(RobotParameters()), "t3kr_closures.yaml")


def test_model_file_numbers_do_not_carry_the_last_bit():
    # 1 ulp apart, the same text: a file does not depend on the CPU that computed it.
    value = -3.141592653589793
    assert format_numbers(value) == format_numbers(np.nextafter(value, 0.0)) == "-3.1415926535898"
    assert format_numbers(-0.0, 1e-7) == "0 1e-07"


def test_a_committed_file_edited_by_hand_is_caught(same_model_file):
    text = generate_urdf(RobotParameters())
    edited = text.replace('value="3.28"', 'value="3.29"', 1)
    assert edited != text
    with pytest.raises(AssertionError):
        same_model_file(edited, text, "t3kr.urdf")


def test_tree_has_four_degrees_of_mobility_once_closed():
    closed = build_closed_loop_model(RobotParameters())
    assert closed.model.nv - closed.constraints.n_rows == closed.mobility == 4
    assert closed.rank == closed.constraints.n_rows  # independent rows: the plain KKT solve
    assert closed.constraints.independent and closed.n_actuated == 4


def test_every_moving_body_has_visual_geometry_meshcat_can_draw():
    model = pin.buildModelFromXML(generate_urdf())
    visual = pin.buildGeomFromUrdfString(model, generate_urdf(), pin.GeometryType.VISUAL)
    names = {obj.name.rsplit("_", 1)[0] for obj in visual.geometryObjects}
    for body in ("base_link", "arm_1", "forearm_4", "tcp", "subplate_plus", "subplate_minus"):
        assert body in names


def test_missing_urdf_is_a_clear_error(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(ModelFileError, match="nope.urdf"):
        build_closed_loop_model(RobotParameters(), missing, DEFAULT_CLOSURES)


def test_malformed_urdf_is_a_clear_error(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text(generate_urdf()[:500])
    with pytest.raises(ModelFileError, match="broken.urdf.*not well-formed"):
        build_closed_loop_model(RobotParameters(), broken, DEFAULT_CLOSURES)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("closed_loop: [[a, b]\n", "not valid YAML"),
        ("closed_loop: []\ntype: []\n", "lacks the key 'name_mot'"),
        ("closed_loop: [[a]]\ntype: [3D]\nname_mot: [m]\n", "pairs"),
        ("closed_loop: [[a, b]]\ntype: [6D]\nname_mot: [m]\n", "unsupported"),
    ],
)
def test_malformed_closure_file_names_the_file_and_the_problem(tmp_path, text, message):
    path = tmp_path / "closures.yaml"
    path.write_text(text)
    with pytest.raises(ModelFileError, match=message) as info:
        read_closures(path, T3KR_CLOSURE_TYPES)
    assert "closures.yaml" in str(info.value)


def test_closure_naming_an_unknown_frame_is_a_clear_error(tmp_path):
    text = DEFAULT_CLOSURES.read_text().replace("forearm_1_end", "forearm_9_end")
    path = tmp_path / "closures.yaml"
    path.write_text(text)
    with pytest.raises(ModelFileError, match="forearm_9_end"):
        build_closed_loop_model(RobotParameters(), DEFAULT_URDF, path)


def test_missing_closure_file_is_a_clear_error(tmp_path):
    with pytest.raises(ModelFileError, match="missing.yaml"):
        read_closures(Path(tmp_path) / "missing.yaml", T3KR_CLOSURE_TYPES)
