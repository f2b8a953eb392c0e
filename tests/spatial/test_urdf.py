"""URDF import: the shipped models, fixed-joint merging, options, and clear errors for bad files."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sp


def inertial(mass: float = 2.0, xyz: str = "0 0 0.1", inertia: str | None = None) -> str:
    inertia = inertia or 'ixx="0.02" iyy="0.03" izz="0.04" ixy="0" ixz="0" iyz="0"'
    return (
        f'<inertial><origin xyz="{xyz}" rpy="0 0 0"/><mass value="{mass}"/>'
        f"<inertia {inertia}/></inertial>"
    )


def link(name: str, body: str | None = None) -> str:
    return f'<link name="{name}">{inertial() if body is None else body}</link>'


def joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>{extra}</joint>'
    )


def write(tmp_path: Path, *parts: str, name: str = "test") -> Path:
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="{name}">{"".join(parts)}</robot>')
    return path


GOOD = (
    link("base", inertial(100.0)),
    link("a"),
    link("b"),
    joint("j1", "base", "a"),
    joint("j2", "a", "b"),
)


def test_satellite_7dof_structure() -> None:
    """7 revolute joints in a chain; mount flange merged into the base, massless tool frame."""
    robot = sp.satellite_7dof()
    assert robot.name == "satellite_7dof"
    assert robot.n_joints == 7 and robot.parents == tuple(range(7))
    assert robot.body_names == ("satellite", *(f"link{i}" for i in range(1, 8)))
    assert robot.end_effectors == ("tool",)
    assert set(robot.frame_names) == {"arm_mount", "tool"}
    assert robot.total_mass == pytest.approx(541.0)
    assert robot.masses[0] == pytest.approx(504.0)  # bus + mount flange
    assert 2.0 <= robot.masses[1:].min() and robot.masses[1:].max() <= 10.0
    T = sp.end_effector_pose(robot, robot.neutral_configuration(), frame="tool")
    assert np.allclose(T[:3, 3], [1.0 + 0.1 + 0.2 + 0.4 + 0.2 + 0.4 + 0.2 + 0.1 + 0.08, 0.0, 0.2])


def test_satellite_two_arms_structure() -> None:
    """13 joints: revolute, continuous and prismatic; the boom branches from left_link3, which
    also carries the rest of the left arm."""
    robot = sp.satellite_two_arms()
    assert robot.n_joints == 13
    assert {"revolute", "continuous", "prismatic"} == set(robot.joint_types)
    branch = robot.body_names.index("left_link3")
    children = [robot.body_names[i + 1] for i, p in enumerate(robot.parents) if p == branch]
    assert children == ["boom", "left_link4"]
    assert robot.end_effectors == ("boom_tip", "left_tool", "right_tool")
    assert robot.total_mass == pytest.approx(562.5)


def test_fixed_joint_is_merged_with_parallel_axis_theorem(tmp_path) -> None:
    """A link fixed to the base adds its mass, moves the CoM and adds m (|d|^2 1 - d d^T)."""
    extra = link(
        "payload", inertial(10.0, "0 0 0", 'ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"')
    )
    fixed = (
        '<joint name="fix" type="fixed"><parent link="base"/><child link="payload"/>'
        '<origin xyz="1 0 0" rpy="0 0 0.3"/></joint>'
    )
    base = link("base", inertial(30.0, "0 0 0", 'ixx="2" iyy="2" izz="2" ixy="0" ixz="0" iyz="0"'))
    robot = sp.load_urdf(write(tmp_path, base, extra, fixed, link("a"), joint("j", "payload", "a")))
    assert robot.masses[0] == pytest.approx(40.0)
    assert np.allclose(robot.coms[0], [0.25, 0.0, 0.0])
    # about the merged CoM: bodies at x = -0.25 (30 kg) and x = 0.75 (10 kg)
    arm = 30.0 * 0.25**2 + 10.0 * 0.75**2
    assert np.allclose(robot.inertias[0], np.diag([3.0, 3.0 + arm, 3.0 + arm]))
    # the joint on the payload sits at the payload frame, rotated by 0.3 rad about z
    c, s = np.cos(0.3), np.sin(0.3)
    assert np.allclose(robot.joint_origins[0][:3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert np.allclose(robot.joint_origins[0][:3, 3], [1.0, 0.0, 0.2])


def test_massless_fixed_frame_and_floating_root_are_accepted(tmp_path) -> None:
    """A fixed link without <inertial> is a frame; a massless world link with a floating joint
    to the base is dropped."""
    world = '<link name="world"/>'
    floating = (
        '<joint name="float" type="floating"><parent link="world"/><child link="base"/></joint>'
    )
    tip = '<link name="tip"/>' + joint("tipj", "b", "tip", "fixed")
    robot = sp.load_urdf(write(tmp_path, world, floating, *GOOD, tip))
    assert robot.body_names == ("base", "a", "b")
    assert robot.end_effectors == ("tip",)
    assert sp.load_urdf(write(tmp_path, *GOOD), base_link="base").n_joints == 2


def test_end_effector_option(tmp_path) -> None:
    robot = sp.load_urdf(write(tmp_path, *GOOD), end_effectors=["a", "b"])
    assert robot.end_effectors == ("a", "b")
    with pytest.raises(ValueError, match=r"end_effectors: no link named 'x'"):
        sp.load_urdf(write(tmp_path, *GOOD), end_effectors=["x"])


BAD = {
    "no inertial": (
        (link("base", inertial(100.0)), '<link name="a"/>', joint("j", "base", "a")),
        "urdf: link 'a' has no <inertial>",
    ),
    "base without inertial": (
        ('<link name="base"/>', link("a"), joint("j", "base", "a")),
        "urdf: link 'base' has no <inertial>",
    ),
    "zero mass": (
        (link("base", inertial(100.0)), link("a", inertial(0.0)), joint("j", "base", "a")),
        "urdf: link 'a' has mass 0.0; masses must be positive",
    ),
    "negative mass": (
        (link("base", inertial(100.0)), link("a", inertial(-1.0)), joint("j", "base", "a")),
        "urdf: link 'a' has mass -1.0",
    ),
    "no mass element": (
        (
            link("base", inertial(100.0)),
            link("a", '<inertial><inertia ixx="1" iyy="1" izz="1"/></inertial>'),
            joint("j", "base", "a"),
        ),
        "urdf: link 'a' has an <inertial> without <mass>",
    ),
    "no inertia element": (
        (
            link("base", inertial(100.0)),
            link("a", '<inertial><mass value="1"/></inertial>'),
            joint("j", "base", "a"),
        ),
        "urdf: link 'a' has an <inertial> without <inertia>",
    ),
    "indefinite inertia": (
        (
            link("base", inertial(100.0)),
            link("a", inertial(1.0, inertia='ixx="1" iyy="1" izz="-1"')),
            joint("j", "base", "a"),
        ),
        "urdf: link 'a' has an inertia that is not positive semi-definite",
    ),
    "cycle without root": (
        (link("a"), link("b"), joint("j1", "a", "b"), joint("j2", "b", "a")),
        "urdf: the joints form a cycle",
    ),
    "cycle off the tree": (
        (*GOOD, link("c"), link("d"), joint("j3", "c", "d"), joint("j4", "d", "c")),
        "urdf: links 'c', 'd' form a cycle",
    ),
    "two parents": (
        (*GOOD, joint("j3", "base", "b")),
        "urdf: link 'b' is the child of joints 'j2' and 'j3'",
    ),
    "unknown type": (
        (link("base", inertial(100.0)), link("a"), joint("j", "base", "a", "ball")),
        "urdf: joint 'j' has unknown or unsupported type 'ball'",
    ),
    "planar joint": (
        (link("base", inertial(100.0)), link("a"), joint("j", "base", "a", "planar")),
        "urdf: joint 'j' has unknown or unsupported type 'planar'",
    ),
    "floating inside": (
        (*GOOD, link("c"), joint("j3", "b", "c", "floating")),
        "urdf: joint 'j3' of type 'floating' is inside the tree",
    ),
    "missing parent": (
        (*GOOD, link("c"), joint("j3", "ghost", "c")),
        "urdf: joint 'j3' names parent link 'ghost', which does not exist",
    ),
    "missing child": (
        (*GOOD, joint("j3", "b", "ghost")),
        "urdf: joint 'j3' names child link 'ghost', which does not exist",
    ),
    "two roots": (
        (*GOOD, link("c")),
        "urdf: several root links ('base', 'c')",
    ),
    "mimic": (
        (*GOOD[:3], joint("j1", "base", "a"), joint("j2", "a", "b", extra='<mimic joint="j1"/>')),
        "urdf: joint 'j2' is a mimic joint",
    ),
    "zero axis": (
        (
            link("base", inertial(100.0)),
            link("a"),
            joint("j", "base", "a").replace('"0 0 1"', '"0 0 0"'),
        ),
        "urdf: joint 'j' has a zero or invalid <axis>",
    ),
    "nothing moves": (
        (link("base", inertial(100.0)), link("a"), joint("j", "base", "a", "fixed")),
        "urdf: no revolute, continuous or prismatic joint",
    ),
    "no parent element": (
        (*GOOD, link("c"), '<joint name="j3" type="revolute"><child link="c"/></joint>'),
        "urdf: cannot parse",
    ),
}


@pytest.mark.parametrize("parts, message", list(BAD.values()), ids=list(BAD))
def test_bad_urdf_raises_clear_error(tmp_path, parts, message) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        sp.load_urdf(write(tmp_path, *parts))


def test_bad_paths_and_base_links(tmp_path) -> None:
    with pytest.raises(ValueError, match="path: no URDF file"):
        sp.load_urdf(tmp_path / "missing.urdf")
    with pytest.raises(ValueError, match="base_link: no link named 'x'"):
        sp.load_urdf(write(tmp_path, *GOOD), base_link="x")
    with pytest.raises(ValueError, match="base_link: 'a' is not the floating base"):
        sp.load_urdf(write(tmp_path, *GOOD), base_link="a")
    with pytest.raises(ValueError, match="name: no shipped model 'nope'"):
        sp.model_path("nope")
