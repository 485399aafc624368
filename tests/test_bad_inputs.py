"""Bad inputs to the API: each raises the named error of `t3kr.errors` (or the identification's).

One table, one row per case: (what is called, the error class, a fragment of the message
that names the value or the argument).
"""

import json

import numpy as np
import pytest
from t3kr.control import JointReference, make_controller
from t3kr.identification import IdentificationError, load_theta

import t3kr
from t3kr.errors import OutputError, OutputExistsError, ParameterError, RunFileError, T3KRError, WorkspaceError
from t3kr.experiments.records import ResultFolder
from t3kr.experiments.run import Run
from t3kr.experiments.scenarios import Conditions
from t3kr.experiments.simulation import Saturation, Sensor, simulate
from t3kr.jobs.reproduce import load_gains
from t3kr.model.codourey import CodoureyModel, codourey_theta
from t3kr.model.parameters import RobotParameters

HOME = np.array([0.0, 0.0, -0.9, 0.0])


@pytest.fixture(scope="module")
def api():
    robot = t3kr.T3KR()
    q0 = robot.inverse_kinematics(HOME)
    n = 20
    reference = JointReference(t=np.arange(n) * 1e-3, q=np.tile(q0, (n, 1)), qd=np.zeros((n, 4)), qdd=np.zeros((n, 4)))
    return {"robot": robot, "q0": q0, "reference": reference, "codourey": CodoureyModel(), "n": n}


class _Returns:
    name = "odd"

    def __init__(self, value):
        self.value = value

    def reset(self, reference):
        pass

    def step(self, k, q, qd):
        return self.value


def _plant(api):
    plant = t3kr.T3KRPlant()
    plant.reset(api["q0"])
    return plant


def _simulate(api, **kwargs):
    controller = kwargs.pop("controller", None) or make_controller("pd")
    return simulate(t3kr.T3KRPlant(), controller, api["reference"], **kwargs)


def _run_file(tmp_path, change):
    """A valid short run, changed by `change(arrays, metadata)`, saved with numpy directly."""
    n = 10
    arrays = {key: np.zeros((n, 4)) for key in ("q_d", "qd_d", "qdd_d", "q", "qd", "q_meas", "tau", "X_d", "X", "Xd")}
    arrays.update(
        t=np.arange(n) * 1e-3, payload=np.zeros(n), release_times=np.zeros(0), release_states=np.zeros((0, 8))
    )
    metadata = {"scenario": 1, "controller": "PD"}
    change(arrays, metadata)
    path = tmp_path / "run.npz"
    np.savez(path, metadata=json.dumps(metadata) if not isinstance(metadata, str) else metadata, **arrays)
    return path


def _gains(tmp_path, content):
    path = tmp_path / "gains.json"
    path.write_text(json.dumps(content))
    return load_gains(path)


def _theta_file(tmp_path, content):
    (tmp_path / "parameters.json").write_text(json.dumps(content))
    return load_theta(tmp_path)


def _folder(tmp_path, setup, **kwargs):
    setup(tmp_path / "out")
    return ResultFolder(tmp_path / "out", tool="t3kr test", config={"a": 1}, **kwargs)


def _user_folder(out):
    out.mkdir()
    (out / "notes.txt").write_text("mine")


def _interrupted(out):
    ResultFolder(out, tool="t3kr test", config={"a": 2})


def _set(arrays, key, value):
    arrays[key] = value


CASES = {
    # kinematics
    "IK pose above the base": (
        lambda a, p: a["robot"].inverse_kinematics([0, 0, 0.3, 0]),
        WorkspaceError,
        "below the base",
    ),
    "IK pose out of reach": (
        lambda a, p: a["robot"].inverse_kinematics([0.9, 0.9, -0.9, 0]),
        WorkspaceError,
        "chain 1",
    ),
    "IK pose in the other ψ mode": (lambda a, p: a["robot"].inverse_kinematics([0, 0, -0.9, 2.0]), WorkspaceError, "ψ"),
    "IK pose of 3 values": (lambda a, p: a["robot"].inverse_kinematics([0, 0, -0.9]), ParameterError, "shape"),
    "IK pose with NaN": (lambda a, p: a["robot"].inverse_kinematics([0, np.nan, -0.9, 0]), ParameterError, "finite"),
    "FK of q that does not assemble": (
        lambda a, p: a["robot"].forward_kinematics([-1.5, 1.5, -1.5, 1.5]),
        WorkspaceError,
        "q =",
    ),
    "FK with a guess of 2 values": (
        lambda a, p: a["robot"].forward_kinematics(a["q0"], guess=[0, 0]),
        ParameterError,
        "guess",
    ),
    # dynamics and payloads
    "dynamics of q with 3 joints": (lambda a, p: a["robot"].dynamics([0, 0, 0], np.zeros(4)), ParameterError, "q"),
    "dynamics with infinite rates": (
        lambda a, p: a["robot"].dynamics(a["q0"], [np.inf, 0, 0, 0]),
        ParameterError,
        "qd",
    ),
    "forward dynamics with a string torque": (
        lambda a, p: a["robot"].forward_dynamics(a["q0"], np.zeros(4), "1234"),
        ParameterError,
        "tau",
    ),
    "payload negative": (lambda a, p: a["robot"].with_payload(-0.1), ParameterError, "payload"),
    "payload boolean": (lambda a, p: a["robot"].with_payload(True), ParameterError, "payload"),
    "payload string in parameters": (lambda a, p: RobotParameters().with_payload("1"), ParameterError, "payload"),
    "inertia error boolean": (lambda a, p: RobotParameters().with_inertia_error(True), ParameterError, "inertia"),
    # sensor, saturation, conditions
    "sensor noise negative": (lambda a, p: Sensor(-1e-6), ParameterError, "noise_std"),
    "sensor noise boolean": (lambda a, p: Sensor(True), ParameterError, "noise_std"),
    "sensor noise string": (lambda a, p: Sensor("1e-6"), ParameterError, "noise_std"),
    "saturation zero": (lambda a, p: Saturation(0.0), ParameterError, "limit"),
    "saturation infinite": (lambda a, p: Saturation(np.inf), ParameterError, "limit"),
    "conditions rate zero": (lambda a, p: Conditions(control_rate=0.0), ParameterError, "control_rate"),
    # plant
    "plant advance zero duration": (lambda a, p: _plant(a).advance(np.zeros(4), 0.0), ParameterError, "duration"),
    "plant advance negative duration": (lambda a, p: _plant(a).advance(np.zeros(4), -1e-3), ParameterError, "duration"),
    "plant advance NaN duration": (lambda a, p: _plant(a).advance(np.zeros(4), np.nan), ParameterError, "duration"),
    "plant advance before reset": (lambda a, p: t3kr.T3KRPlant().advance(np.zeros(4), 1e-3), T3KRError, "reset"),
    "plant payload NaN": (lambda a, p: _plant(a).set_payload(np.nan), ParameterError, "payload"),
    "plant step zero": (lambda a, p: t3kr.T3KRPlant(step=0.0), ParameterError, "step"),
    # Codourey model
    "Codourey negative inertia": (
        lambda a, p: CodoureyModel(theta=codourey_theta(RobotParameters()) * [-1, 1, 1, 1, 1]),
        ParameterError,
        "I_b",
    ),
    "Codourey θ of 4 values": (lambda a, p: CodoureyModel(theta=[1, 1, 1, 1]), ParameterError, "theta"),
    "Codourey θ with NaN": (lambda a, p: CodoureyModel(theta=[1, np.nan, 1, 1, 1]), ParameterError, "finite"),
    "Codourey M of NaN q": (lambda a, p: a["codourey"].M([np.nan, 0, 0, 0]), ParameterError, "q"),
    "Codourey G outside the workspace": (lambda a, p: a["codourey"].G([-1.5, 1.5, -1.5, 1.5]), WorkspaceError, "q ="),
    "Codourey C with rates of 3": (lambda a, p: a["codourey"].C(a["q0"], [0, 0, 0]), ParameterError, "qd"),
    # simulate
    "cartesian reference too short": (
        lambda a, p: _simulate(a, cartesian_reference=np.zeros((a["n"] - 1, 4))),
        ParameterError,
        "cartesian_reference",
    ),
    "cartesian reference of 3 columns": (
        lambda a, p: _simulate(a, cartesian_reference=np.zeros((a["n"], 3))),
        ParameterError,
        "cartesian_reference",
    ),
    "cartesian reference with NaN": (
        lambda a, p: _simulate(a, cartesian_reference=np.full((a["n"], 4), np.nan)),
        ParameterError,
        "finite",
    ),
    "payload event after the end": (
        lambda a, p: _simulate(a, payload_schedule=[(5.0, 0.1)]),
        ParameterError,
        "payload_schedule",
    ),
    "payload event of negative mass": (
        lambda a, p: _simulate(a, payload_schedule=[(0.005, -1.0)]),
        ParameterError,
        "mass",
    ),
    "release time NaN": (lambda a, p: _simulate(a, release_times=[np.nan]), ParameterError, "release_times"),
    "sensor of the wrong type": (lambda a, p: _simulate(a, sensor=1e-6), ParameterError, "sensor"),
    "controller returns 3 torques": (
        lambda a, p: _simulate(a, controller=_Returns(np.zeros(3))),
        ParameterError,
        "controller odd",
    ),
    "controller returns a string": (
        lambda a, p: _simulate(a, controller=_Returns("tau")),
        ParameterError,
        "controller odd",
    ),
    # gains
    "gain boolean": (lambda a, p: make_controller("irc", lam=True), ParameterError, "lam"),
    "gain string": (lambda a, p: make_controller("irc", lam="150"), ParameterError, "lam"),
    "gain None": (lambda a, p: make_controller("irc", lam=None), ParameterError, "lam"),
    "gains file boolean": (lambda a, p: _gains(p, {"IRC": {"lam": True}}), ParameterError, "IRC.lam = true"),
    "gains file null": (lambda a, p: _gains(p, {"IRC": {"Ks": None}}), ParameterError, "IRC.Ks = null"),
    "gains file string in a list": (lambda a, p: _gains(p, {"IRC": {"Ks": [1, "2"]}}), ParameterError, "IRC.Ks"),
    "identified θ file is a list": (lambda a, p: _theta_file(p, [1, 2]), IdentificationError, "JSON object"),
    "identified θ of strings": (
        lambda a, p: _theta_file(p, {"names": ["I_b", "m_t", "I_psi", "k_arm", "m_g"], "theta": ["1"] * 5}),
        IdentificationError,
        "theta",
    ),
    # run files
    "run file empty": (lambda a, p: Run.load((p / "e.npz", (p / "e.npz").write_bytes(b""))[0]), RunFileError, "e.npz"),
    "run file random bytes": (
        lambda a, p: Run.load((p / "r.npz", (p / "r.npz").write_bytes(bytes(range(256)) * 4))[0]),
        RunFileError,
        "r.npz",
    ),
    "run file a folder": (lambda a, p: Run.load(p), RunFileError, "not a file"),
    "run file with NaN q": (
        lambda a, p: Run.load(_run_file(p, lambda arr, m: arr["q"].__setitem__((3, 1), np.nan))),
        RunFileError,
        "q has non-finite",
    ),
    "run file with a short tau": (
        lambda a, p: Run.load(_run_file(p, lambda arr, m: _set(arr, "tau", np.zeros((9, 4))))),
        RunFileError,
        "tau has shape",
    ),
    "run file with time going back": (
        lambda a, p: Run.load(_run_file(p, lambda arr, m: _set(arr, "t", arr["t"][::-1].copy()))),
        RunFileError,
        "increasing",
    ),
    "run file with text in q": (
        lambda a, p: Run.load(_run_file(p, lambda arr, m: _set(arr, "q", np.full((10, 4), "x")))),
        RunFileError,
        "dtype",
    ),
    "run file metadata a list": (
        lambda a, p: Run.load(_run_file(p, lambda arr, m: m.clear() or m.update(target=[1, "a", 3]))),
        RunFileError,
        "target",
    ),
    # result folders
    "overwrite a folder of the user's": (
        lambda a, p: _folder(p, _user_folder, overwrite=True),
        OutputExistsError,
        "without a manifest.json",
    ),
    "resume with other options": (lambda a, p: _folder(p, _interrupted, resume=True), OutputError, "other options"),
    "an interrupted set in the way": (lambda a, p: _folder(p, _interrupted), OutputExistsError, "--resume"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_api_input_raises_the_named_error(case, api, tmp_path):
    call, error, fragment = CASES[case]
    with pytest.raises(error) as info:
        call(api, tmp_path)
    assert fragment in str(info.value)


def test_per_joint_gains_from_a_file_are_accepted(tmp_path):
    gains = _gains(tmp_path, {"IRC": {"Ks": [20, 22, 22, 20], "lam": 150}})
    controller = make_controller("irc", **gains["IRC"])
    np.testing.assert_array_equal(controller.gains.Ks, [20, 22, 22, 20])
