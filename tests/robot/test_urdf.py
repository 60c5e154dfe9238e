"""URDF arms (momaslope.robot.urdf): the builtin Jaco2 and the UR5 from example-robot-data, mounted on the
Pioneer platform. Checked against independent derivations: the tip_link pose from the URDF read by a few lines
of XML + NumPy here, M and Vζ̇ + G from MuJoCo's own URDF import, the compiled kernels against Pinocchio,
masses and effort limits read from the XML; and bad input, one line naming the file and the element.
"""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET
from importlib import resources

import numpy as np
import pytest

from momaslope import RobotFileError, SlopeModel, load_robot
from momaslope.model.compiled import CompiledModel
from momaslope.mujoco.urdf_check import urdf_differences
from momaslope.robot import UrdfMeshWarning, robot_from_dict
from momaslope.robot.urdf import example_robot_data_dir

ROBOTS = example_robot_data_dir() / "example-robot-data" / "robots"
KINOVA = ROBOTS / "kinova_description/robots/kinova.urdf"
UR5 = ROBOTS / "ur_description/urdf/ur5_robot.urdf"


def _base_document() -> dict:
    text = (resources.files("momaslope.robot.data") / "pioneer3dx-kinova.toml").read_text()
    return tomllib.loads(text)


def _ur5_document(**arm) -> dict:
    document = _base_document()
    document["arm"] = {"urdf": str(UR5), "base_link": "base_link", "tip_link": "tool0",
                       "mount_rpy_deg": [5.0, -10.0, 30.0], **arm}
    return document


# ----------------------------------------------------------------------- a second URDF reader (XML + NumPy)
def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _xml_tip(urdf, base_link, tip_link, angles: dict) -> np.ndarray:
    """tip_link in base_link by composing <origin> xyz/rpy and Rot(<axis>, q) along the joints."""
    joints = {j.find("child").get("link"): j for j in ET.parse(urdf).getroot().findall("joint")}
    chain, link = [], tip_link
    while link != base_link:
        chain.append(joints[link])
        link = joints[link].find("parent").get("link")
    transform = np.eye(4)
    for joint in reversed(chain):
        origin = joint.find("origin")
        step = np.eye(4)
        if origin is not None:
            step[:3, :3] = _rpy(*map(float, origin.get("rpy", "0 0 0").split()))
            step[:3, 3] = list(map(float, origin.get("xyz", "0 0 0").split()))
        if joint.get("type") in ("revolute", "continuous"):
            axis = joint.find("axis")
            rotation = np.eye(4)
            rotation[:3, :3] = _axis_angle(list(map(float, (axis.get("xyz") if axis is not None else "1 0 0")
                                                    .split())), angles.get(joint.get("name"), 0.0))
            step = step @ rotation
        transform = transform @ step
    return transform


@pytest.mark.parametrize("case", ["kinova", "kinova4", "ur5"])
def test_tip_pose_matches_an_xml_reading_of_the_urdf(case):
    robot = load_robot(f"pioneer3dx-{case}") if case.startswith("kinova") else robot_from_dict(_ur5_document())
    model = SlopeModel(robot, 20.0)
    arm, platform = robot.arm, robot.platform
    rng = np.random.default_rng(3)
    for _ in range(4):
        zeta = rng.uniform(-math.pi, math.pi, model.n_zeta)
        angles = dict(arm.locked) | {link.name: zeta[5 + k] for k, link in enumerate(arm.links)}
        mount = np.eye(4)
        c, s = math.cos(zeta[2]), math.sin(zeta[2])
        mount[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ arm.mount_rotation
        mount[:3, 3] = [zeta[0] + platform.mount_forward * c, zeta[1] + platform.mount_forward * s,
                        platform.wheel_radius + platform.mount_height]
        expected = mount @ _xml_tip(arm.urdf, arm.base_link, arm.tip_link, angles)
        placement = model._frame_placement_slope(zeta)
        assert np.abs(placement.rotation - expected[:3, :3]).max() < 1e-12
        assert np.abs(placement.translation - expected[:3, 3]).max() < 1e-12


@pytest.mark.parametrize("name, kept", [("pioneer3dx-kinova", (1, 2, 3, 4, 5, 6)),
                                        ("pioneer3dx-kinova4", (1, 2, 3, 6))])
def test_masses_and_effort_limits_come_from_the_urdf(name, kept):
    robot = load_robot(name)
    root = ET.parse(KINOVA).getroot()
    urdf_mass = sum(float(m.get("value")) for m in root.iter("mass"))
    assert robot.total_mass == pytest.approx(9.0 + 2 * 0.5 + urdf_mass, abs=1e-12)
    efforts = {j.get("name"): float(j.find("limit").get("effort")) for j in root.findall("joint")
               if j.find("limit") is not None}
    names = [f"j2s6s200_joint_{k}" for k in kept]
    assert robot.n_joints == len(kept)
    assert [link.name for link in robot.arm.links] == names
    np.testing.assert_array_equal(robot.torque_limits, [20.0, 20.0] + [efforts[n] for n in names])
    override = robot_from_dict(_ur5_document(torque_limits_nm={"elbow_joint": 7.5}))
    assert override.torque_limits[2 + 2] == 7.5 and override.n_joints == 6


@pytest.mark.parametrize("case", ["kinova", "kinova4", "ur5", "ur5-locked"])
def test_mujoco_urdf_import_agrees(case):
    if case.startswith("kinova"):
        robot = load_robot(f"pioneer3dx-{case}")
    elif case == "ur5":
        robot = robot_from_dict(_ur5_document())
    else:
        robot = robot_from_dict(_ur5_document(joints=["shoulder_pan_joint", "elbow_joint", "wrist_3_joint"],
                                              locked_deg={"shoulder_lift_joint": -60.0, "wrist_1_joint": 40.0}))
    mass, bias, pose = urdf_differences(SlopeModel(robot, 25.0), np.random.default_rng(0), samples=4)
    assert mass < 1e-9 and bias < 1e-9 and pose < 1e-10


@pytest.mark.parametrize("case", ["kinova", "kinova4", "ur5"])
def test_compiled_kernels_match_pinocchio(case):
    robot = load_robot(f"pioneer3dx-{case}") if case.startswith("kinova") else robot_from_dict(_ur5_document())
    model = SlopeModel(robot, 30.0)
    compiled = CompiledModel.from_model(model)
    rng = np.random.default_rng(1)
    for _ in range(3):
        zeta = rng.uniform(-math.pi, math.pi, model.n_zeta)
        qdot, tau = rng.normal(size=model.n_q), rng.normal(size=model.n_q)
        expected = model.mass_matrix(zeta)
        assert np.abs(compiled.mass_matrix(zeta) - expected).max() <= 1e-10 * np.abs(expected).max()
        expected = model.forward_dynamics(zeta, qdot, tau)
        assert np.abs(compiled.forward_dynamics(zeta, qdot, tau) - expected).max() <= 1e-10 * np.abs(expected).max()


# ----------------------------------------------------------------------------------------------- bad input
_LINK = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="{1}" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
_JOINT = ('<joint name="{0}" type="{3}"><parent link="{1}"/><child link="{2}"/><axis xyz="0 1 0"/>'
          '<origin xyz="0 0 0.1"/><limit effort="5" lower="-1" upper="1" velocity="1"/></joint>')


def _write(tmp_path, links, joints, extra=""):
    path = tmp_path / "arm.urdf"
    path.write_text('<robot name="t">' + "".join(_LINK.format(*l) for l in links)
                    + "".join(_JOINT.format(*j) for j in joints) + extra + "</robot>")
    return path


def _load(tmp_path, **arm):
    document = _base_document()
    document["arm"] = {"urdf": "arm.urdf", "base_link": "a", "tip_link": "c", **arm}
    robot_file = tmp_path / "robot.toml"
    return robot_from_dict(document, source=str(robot_file), folder=tmp_path)


def _two_links(tmp_path, kind="revolute", ixx="0.01", extra=""):
    return _write(tmp_path, [("a", "0.01"), ("b", "0.01"), ("c", ixx)],
                  [("j1", "a", "b", kind), ("j2", "b", "c", "revolute")], extra)


def test_a_small_urdf_loads_relative_to_the_robot_file(tmp_path):
    _two_links(tmp_path)
    robot = _load(tmp_path)
    assert robot.n_joints == 2 and robot.arm.links[0].body.mass == 1.0


@pytest.mark.parametrize("setup, arm, words", [
    ("none", {}, ["arm.urdf", "'arm.urdf' not found"]),
    ("tree", {"tip_link": "a", "base_link": "c"}, ["tip_link", "not a descendant of base_link"]),
    ("tree", {"tip_link": "nowhere"}, ["arm.tip_link", "'nowhere' is not a link"]),
    ("floating", {}, ["joint 'j1'", "floating"]),
    ("closed", {}, ["closed chain", "link 'c'"]),
    ("inertia", {}, ["link 'c'", "<inertia>", "triangle inequality"]),
    ("tree", {"joints": ["j1", "bogus"]}, ["arm.joints", "'bogus'"]),
])
def test_bad_urdf_input_is_one_line_naming_the_element(tmp_path, setup, arm, words):
    if setup == "tree":
        _two_links(tmp_path)
    elif setup == "floating":
        _two_links(tmp_path, kind="floating")
    elif setup == "closed":
        _two_links(tmp_path, extra=_JOINT.format("j3", "a", "c", "revolute"))
    elif setup == "inertia":
        _two_links(tmp_path, ixx="0.5")
    with pytest.raises(RobotFileError) as error:
        _load(tmp_path, **arm)
    message = str(error.value)
    assert "\n" not in message
    for word in words:
        assert word in message
    if setup != "none" and "arm." not in words[0]:
        assert "arm.urdf" in message


def test_missing_mesh_warns_and_keeps_the_inertias(tmp_path):
    _two_links(tmp_path, extra="")
    path = tmp_path / "arm.urdf"
    path.write_text(path.read_text().replace(
        '<link name="b">', '<link name="b"><visual><geometry><mesh filename="meshes/gone.stl"/></geometry></visual>'))
    with pytest.warns(UrdfMeshWarning, match=r"link 'b' <visual><mesh> 'meshes/gone.stl' not found"):
        robot = _load(tmp_path)
    assert robot.arm.links[0].body.mass == 1.0


def test_payload_and_mass_scaling_on_a_urdf_arm():
    from momaslope.model.pinocchio_model import slope_gravity
    from momaslope.robot import scaled_robot, with_payload
    robot = load_robot("pioneer3dx-kinova")
    model = SlopeModel(robot, 20.0)
    zeta = np.random.default_rng(5).uniform(-math.pi, math.pi, model.n_zeta)
    loaded = SlopeModel(with_payload(robot, 0.7, (0.01, -0.02, 0.05)), 20.0)
    # potential energy gained = −m g·p, p the payload point (tip frame origin + R·c) in S
    placement = model._frame_placement_slope(zeta)
    point = placement.translation + placement.rotation @ np.array([0.01, -0.02, 0.05])
    gained = loaded.energy(zeta, np.zeros(model.n_zeta))[1] - model.energy(zeta, np.zeros(model.n_zeta))[1]
    assert gained == pytest.approx(-0.7 * slope_gravity(model.slope) @ point, abs=1e-12)
    doubled = scaled_robot(robot, 2.0)
    assert doubled.total_mass == pytest.approx(2.0 * robot.total_mass, abs=1e-12)
