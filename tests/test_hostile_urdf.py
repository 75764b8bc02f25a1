"""Hostile URDFs: every number, mimic joint and mesh a file can get wrong is refused with a
one-line error that names the file, the element and the fix, in the API and on the command
line, and the model Pinocchio builds is checked against the file."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hybrid_impedance import Robot, RobotModelError, RobotTerms, UnsupportedError, URDFError
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.model.urdf_check import check_model, check_urdf

SRC = Path(__file__).resolve().parents[1] / "src"

VALID = dict(mass="1.0", ixx="0.01", izz="0.01", origin="0 0 0.1", axis="0 0 1", lower="-3",
             upper="3", effort="20", velocity="2", damping="0.1", friction="0.05", mimic="",
             visual="")

TEMPLATE = """<?xml version="1.0"?>
<robot name="hostile">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="{izz}"/></inertial>
    {visual}
  </link>
  <link name="l2">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="l3">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <link name="tool">
    <inertial><mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <link name="ee"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="{origin}"/><axis xyz="{axis}"/>
    <limit lower="{lower}" upper="{upper}" effort="{effort}" velocity="{velocity}"/>
    <dynamics damping="{damping}" friction="{friction}"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="2"/>{mimic}</joint>
  <joint name="j_tool" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.2 0 0"/></joint>
  <joint name="j_ee" type="fixed"><parent link="tool"/><child link="ee"/>
    <origin xyz="0.05 0 0"/></joint>
</robot>
"""

ASCII_STL = """solid tri
 facet normal 0 0 1
  outer loop
   vertex 0 0 0
   vertex 0.1 0 0
   vertex 0 0.1 0
  endloop
 endfacet
endsolid tri
"""
PNG = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(64)


def _urdf(tmp_path: Path, **overrides: str) -> Path:
    """The template arm with some fields replaced, written to ``tmp_path/arm.urdf``."""
    path = tmp_path / "arm.urdf"
    path.write_text(TEMPLATE.format(**{**VALID, **overrides}))
    return path


def _mesh_visual(filename: str) -> str:
    return f'<visual><geometry><mesh filename="{filename}"/></geometry></visual>'


# (case id, template fields, the fragment the message must contain)
NUMBERS = [
    ("mass inf", dict(mass="inf"), "link 'l1' <inertial/mass value='inf'> is not finite"),
    ("mass nan", dict(mass="nan"), "link 'l1' <inertial/mass value='nan'> is not finite"),
    ("mass overflows", dict(mass="1e400"), "<inertial/mass value='1e400'> is not finite"),
    ("mass urdfdom drops", dict(mass="1_0"), "'1_0' is not a plain decimal number"),
    ("mass negative", dict(mass="-1.0"), "link 'l1' has mass -1.0"),
    ("inertia inf", dict(ixx="inf"), "link 'l1' <inertial/inertia ixx='inf'> is not finite"),
    ("inertia nan", dict(ixx="nan"), "link 'l1' <inertial/inertia ixx='nan'> is not finite"),
    ("inertia not PSD", dict(ixx="-0.01"),
     r"link 'l1' has an inertia with principal moments \[-0.01, 0.01, 0.01\].* must be >= 0"),
    ("triangle inequality", dict(izz="0.05"),
     r"principal moments \[0.01, 0.01, 0.05\].*\(triangle inequality\)"),
    ("damping negative", dict(damping="-0.1"),
     "joint 'j1' <dynamics damping='-0.1'> must be >= 0"),
    ("friction negative", dict(friction="-0.05"),
     "joint 'j1' <dynamics friction='-0.05'> must be >= 0"),
    ("effort negative", dict(effort="-20"), "joint 'j1' <limit effort='-20'> must be >= 0"),
    ("velocity negative", dict(velocity="-2"), "joint 'j1' <limit velocity='-2'> must be >= 0"),
    ("limits swapped", dict(lower="1", upper="-1"),
     "joint 'j1' <limit lower=1.0 upper=-1.0> has its lower position limit above"),
    ("origin inf", dict(origin="0 0 inf"), "joint 'j1' <origin xyz='0 0 inf'> is not finite"),
    ("axis nan", dict(axis="0 nan 1"), "joint 'j1' <axis xyz='0 nan 1'> is not finite"),
    ("axis zero", dict(axis="0 0 0"), "joint 'j1' <axis xyz='0 0 0'> is zero"),
    ("axis two numbers", dict(axis="0 1"), r"<axis xyz='0 1'> has 2 number\(s\), not 3"),
    ("box size zero", dict(visual='<visual><geometry><box size="0 0.1 0.1"/></geometry>'
                                  '</visual>'),
     "link 'l1' <visual/geometry/box size='0 0.1 0.1'> must be > 0"),
    ("mimic joint", dict(mimic='<mimic joint="j2" multiplier="1"/>'),
     r"joint 'j3' has <mimic joint='j2'>.*lock it with locked_joints=\['j3'\].*or remove the "
     "<mimic>"),
]


@pytest.mark.parametrize("fields, fragment", [c[1:] for c in NUMBERS],
                         ids=[c[0] for c in NUMBERS])
def test_bad_values_are_refused_naming_the_file_and_the_element(tmp_path, fields, fragment):
    path = _urdf(tmp_path, **fields)
    with pytest.raises(URDFError, match=fragment) as caught:
        Robot.from_urdf(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ") and "\n" not in message


def test_the_template_is_valid_and_its_masses_reach_pinocchio(tmp_path):
    robot = Robot.from_urdf(_urdf(tmp_path), ee_frame="ee")
    masses = [robot.model.inertias[j].mass for j in range(robot.model.njoints)]
    assert masses == pytest.approx([0.0, 1.0, 1.0, 0.5 + 0.2], rel=1e-15)   # tool on j3's body
    np.testing.assert_allclose(robot.joint_damping, [0.1, 0.0, 0.0])


MESHES = [
    ("text file as STL", "arm.stl", "a mesh\n", r"is not a valid STL file; export the mesh"),
    ("PNG as DAE", "arm.dae", PNG, r"is not a valid DAE file"),
    ("PNG", "arm.png", PNG, r"is not a mesh file; give a \.stl, \.dae, \.obj, \.ply file"),
    ("empty STL", "arm.stl", "", r"is empty; export the mesh again"),
]


@pytest.mark.parametrize("name, content, fragment", [c[1:] for c in MESHES],
                         ids=[c[0] for c in MESHES])
def test_a_mesh_that_is_not_a_mesh_is_refused(tmp_path, name, content, fragment):
    mesh = tmp_path / name
    mesh.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(URDFError, match=rf"link 'l1' visual mesh '{name}' \(.*{name}\) "
                                        f"{fragment}"):
        check_urdf(_urdf(tmp_path, visual=_mesh_visual(name)))


def test_a_missing_mesh_is_refused(tmp_path):
    with pytest.raises(URDFError, match="link 'l1' visual mesh 'package://nowhere/arm.stl' "
                                        "not found; pass the folder"):
        Robot.from_urdf(_urdf(tmp_path, visual=_mesh_visual("package://nowhere/arm.stl")))


def test_a_real_stl_mesh_is_accepted(tmp_path):
    (tmp_path / "arm.stl").write_text(ASCII_STL)
    assert Robot.from_urdf(_urdf(tmp_path, visual=_mesh_visual("arm.stl"))).nv == 3


def test_a_locked_mimic_joint_is_accepted(tmp_path):
    path = _urdf(tmp_path, mimic='<mimic joint="j2"/>')
    robot = Robot.from_urdf(path, ee_frame="ee", locked_joints=["j3"])
    assert list(robot.model.names) == ["universe", "j1", "j2"]


def test_locking_every_joint_is_refused(tmp_path):
    with pytest.raises(RobotModelError, match=r"locked_joints=\['j1', 'j2', 'j3'\] locks every "
                                              "joint of .*arm.urdf.*lock fewer joints"):
        Robot.from_urdf(_urdf(tmp_path), locked_joints=["j1", "j2", "j3"])
    names = [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1",
                                                         "panda_finger_joint2"]
    with pytest.raises(RobotModelError, match="locks every joint of panda"):
        Robot.load("panda", locked_joints=names)


# ---------------------------------------------------------------- model against file
def test_a_mass_pinocchio_lost_is_an_error(tmp_path):
    path = _urdf(tmp_path)
    description = check_urdf(path)
    assert description.body_masses() == pytest.approx({"j1": 1.0, "j2": 1.0, "j3": 0.7})
    model = pin.buildModelFromUrdf(str(path))
    check_model(model, description)                            # as built: the same
    model.inertias[3] = pin.Inertia(0.5, np.zeros(3), 0.001 * np.eye(3))   # the tool dropped
    with pytest.raises(URDFError, match=r"body of joint 'j3' has mass 0.5 kg but the links "
                                        r"\['l3', 'tool'\] on it have 0.7 kg: the C\+\+ URDF "
                                        "parser dropped"):
        check_model(model, description)


def test_joints_pinocchio_did_not_build_are_an_error(tmp_path):
    model = pin.buildModelFromUrdf(str(_urdf(tmp_path)))
    other = tmp_path / "other"
    other.mkdir()
    fixed = _urdf(other).read_text().replace('name="j3" type="revolute"',
                                              'name="j3" type="fixed"')
    (other / "arm.urdf").write_text(fixed)
    with pytest.raises(URDFError, match=r"joints \['j3'\] that the file does not move"):
        check_model(model, check_urdf(other / "arm.urdf"))


# ---------------------------------------------------------------- one-joint arm, viewer
ONE_JOINT = """<?xml version="1.0"?>
<robot name="one">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="ee"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="j_ee" type="fixed"><parent link="l1"/><child link="ee"/>
    <origin xyz="0.2 0 0"/></joint>
</robot>
"""


def test_a_one_joint_arm_loads_and_its_jacobian_is_a_column(tmp_path):
    path = tmp_path / "one.urdf"
    path.write_text(ONE_JOINT)
    robot = Robot.from_urdf(path)
    q, v = np.array([0.3]), np.array([0.5])
    terms = robot.evaluate(q, v, RobotTerms.zeros(1))
    # x = 0.2 (cos q, 0, -sin q): ∂x/∂q = 0.2 (-sin q, 0, -cos q)
    np.testing.assert_allclose(terms.J, 0.2 * np.array([[-np.sin(0.3)], [0.0], [-np.cos(0.3)]]),
                               atol=1e-12)
    np.testing.assert_allclose(terms.xdot, terms.J @ v)
    assert robot.point_kinematics(q)[1].shape == (3, 1)


def test_a_one_joint_arm_in_a_3d_task_is_refused(tmp_path):
    path = tmp_path / "one.urdf"
    path.write_text(ONE_JOINT)
    with pytest.raises(UnsupportedError, match="has 1 joint but the end-effector task has 3"):
        scenarios.wall(str(path), duration=0.05).run()


def test_a_joint_whose_child_sits_at_its_origin_gets_no_zero_length_rod(tmp_path):
    import meshcat

    from hybrid_impedance.present.viz._offline import OfflineWindow
    from hybrid_impedance.present.viz.scene import RobotDrawing, visual_model

    text = TEMPLATE.format(**VALID).replace('<origin xyz="0 0 0.2"/>', "")   # j2 at j1's origin
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    robot = Robot.from_urdf(path, ee_frame="ee")
    rods = {g.parentJoint: g for g in visual_model(robot).geometryObjects if "rod" in g.name}
    assert sorted(rods) == [2, 3]                                 # j1 has no rod to draw
    drawing = RobotDrawing(robot, meshcat.Visualizer(window=OfflineWindow()))
    assert all(np.all(np.isfinite(pose)) for pose in drawing.poses(np.array([0.1, 0.2, 0.3])))


# ---------------------------------------------------------------- real arms
ARMS = {"panda": 7, "ur3": 6, "ur3_gripper": 6, "ur3_limited": 6, "ur5": 6, "ur5_gripper": 6,
        "ur5_limited": 6, "ur10": 6, "ur10_limited": 6, "kinova": 6, "z1": 6, "xarm7": 7,
        "bravo7_gripper": 6, "bravo7_no_ee": 6, "finger_edu": 3, "talos_arm": 6, "baxter": 15}


@pytest.mark.parametrize("name", sorted(ARMS))
def test_example_robot_data_arms_pass_every_check(name):
    assert Robot.load(name).nv == ARMS[name]


# ---------------------------------------------------------------- command line
def _cli(*args: str) -> subprocess.CompletedProcess:
    script = Path(sys.executable).with_name("hybrid-impedance")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.run([str(script), *args], capture_output=True, text=True, env=env,
                          timeout=600, check=False)


CLI_CASES = [
    ("mass inf", dict(mass="inf"), (), "<inertial/mass value='inf'> is not finite"),
    ("mimic joint", dict(mimic='<mimic joint="j2"/>'), (), "joint 'j3' has <mimic"),
    ("text file as STL", dict(visual=_mesh_visual("arm.stl")), (),
     "is not a valid STL file"),
    ("lock every joint", {}, ("--lock", "j1,j2,j3"), "locks every joint"),
]


@pytest.mark.parametrize("fields, extra, fragment", [c[1:] for c in CLI_CASES],
                         ids=[c[0] for c in CLI_CASES])
def test_the_command_line_reports_one_line_and_exits_1(tmp_path, fields, extra, fragment):
    (tmp_path / "arm.stl").write_text("a mesh\n")
    path = _urdf(tmp_path, **fields)
    done = _cli("run", "wall", "--robot", str(path), "--out", str(tmp_path / "out"),
                "--duration", "0.05", *extra)
    assert done.returncode == 1
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("hybrid-impedance run: error: ")
    assert fragment in lines[0] and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()
