"""URDF import: the shipped models, fixed-joint merging, options, and clear errors for bad files."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sp


def inertial(mass: float | str = 2.0, xyz: str = "0 0 0.1", inertia: str | None = None) -> str:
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


ZERO_INERTIA = 'ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"'
UNIT_INERTIA = 'ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"'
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
    assert robot.end_effectors == ("left_tool", "right_tool", "boom_tip")  # the most joints first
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
    "moving link without inertial": (
        (link("base", inertial(100.0)), '<link name="a"/>', joint("j", "base", "a")),
        "urdf: the mass matrix is singular: at the neutral configuration, joint 'j' (moving body 'a') moves no mass or "
        "inertia; give those links an <inertial>, or fix or lock the joint",
    ),
    "moving link with zero inertia": (
        (
            link("base", inertial(100.0)),
            link("a", inertial(0.0, inertia=ZERO_INERTIA)),
            link("b"),
            joint("j1", "base", "b"),
            joint("j2", "b", "a"),
        ),
        "urdf: the mass matrix is singular: at the neutral configuration, joint 'j2' (moving body 'a') moves no mass or inertia",
    ),
    "point mass on its own axis": (
        (
            link("base", inertial(100.0)),
            link("a", inertial(1.0, "0 0 0", ZERO_INERTIA)),
            joint("j", "base", "a"),
        ),
        "urdf: the mass matrix is singular: at the neutral configuration, joint 'j' (moving body 'a') moves no mass or inertia",
    ),
    "massless base carrying one body": (
        ('<link name="base"/>', link("a"), joint("j", "base", "a")),
        "urdf: the mass matrix is singular: at the neutral configuration, the base (with the links fixed to it) and joint 'j' "
        "(moving body 'a') move together without inertia",
    ),
    "negative mass": (
        (link("base", inertial(100.0)), link("a", inertial(-1.0)), joint("j", "base", "a")),
        "urdf: line 1: link 'a' has mass -1.0; masses must be >= 0",
    ),
    "no mass element": (
        (
            link("base", inertial(100.0)),
            link("a", f"<inertial><inertia {UNIT_INERTIA}/></inertial>"),
            joint("j", "base", "a"),
        ),
        "urdf: line 1: link 'a' has an <inertial> without <mass>",
    ),
    "no inertia element": (
        (
            link("base", inertial(100.0)),
            link("a", '<inertial><mass value="1"/></inertial>'),
            joint("j", "base", "a"),
        ),
        "urdf: line 1: link 'a' has an <inertial> without <inertia>",
    ),
    "missing inertia attributes": (
        (
            link("base", inertial(100.0)),
            link("a", '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial>'),
            joint("j", "base", "a"),
        ),
        "urdf: line 1: link 'a' <inertia> lacks ixy, ixz, iyz (give all of",
    ),
    "indefinite inertia": (
        (
            link("base", inertial(100.0)),
            link("a", inertial(1.0, inertia='ixx="1" iyy="1" izz="-1" ixy="0" ixz="0" iyz="0"')),
            joint("j", "base", "a"),
        ),
        "urdf: line 1: link 'a' has an inertia that is not positive semi-definite (an eigenvalue of -1 kg m^2)",
    ),
    "indefinite off-diagonal inertia": (
        (
            link("base", inertial(100.0)),
            link("a", inertial(1.0, inertia='ixx="1" iyy="1" izz="1" ixy="2" ixz="0" iyz="0"')),
            joint("j", "base", "a"),
        ),
        "urdf: line 1: link 'a' has an inertia that is not positive semi-definite (an eigenvalue of -1 kg m^2)",
    ),
    "not a number": (
        (link("base", inertial(100.0)), link("a", inertial("2kg")), joint("j", "base", "a")),
        'urdf: line 1: <mass value="2kg"> needs 1 plain number(s)',
    ),
    "underscore digits": (
        (link("base", inertial(100.0)), link("a", inertial("1_0")), joint("j", "base", "a")),
        'urdf: line 1: <mass value="1_0"> needs 1 plain number(s)',
    ),
    "nan": (
        (link("base", inertial(100.0)), link("a", inertial("nan")), joint("j", "base", "a")),
        'urdf: line 1: <mass value="nan"> needs 1 plain number(s)',
    ),
    "overflow": (
        (link("base", inertial(100.0)), link("a", inertial("1e400")), joint("j", "base", "a")),
        'urdf: line 1: <mass value="1e400"> is not finite',
    ),
    "short origin": (
        (
            link("base", inertial(100.0)),
            link("a"),
            joint("j", "base", "a").replace('"0 0 0.2"', '"0 0"'),
        ),
        'urdf: line 1: <origin xyz="0 0"> needs 3 plain number(s)',
    ),
    "two origins": (
        (
            link("base", inertial(100.0)),
            link("a"),
            joint("j", "base", "a", extra='<origin xyz="1 0 0"/>'),
        ),
        "urdf: line 1: joint 'j' has 2 <origin> elements; give one",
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
        "urdf: no revolute, continuous or prismatic joint (after locking): nothing moves",
    ),
    "no parent element": (
        (*GOOD, link("c"), '<joint name="j3" type="revolute"><child link="c"/></joint>'),
        "urdf: line 1: joint 'j3' needs <parent link=\"...\"/>",
    ),
    "joint without a name": (
        (*GOOD, link("c"), '<joint type="fixed"><parent link="b"/><child link="c"/></joint>'),
        "urdf: line 1: a <joint> without a name",
    ),
    "xacro": (
        (*GOOD, '<xacro:include xmlns:xacro="http://www.ros.org/wiki/xacro" filename="x"/>'),
        "urdf: line 1: xacro elements; expand the file first",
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
    with pytest.raises(ValueError, match="base_link: 'a' is not part of the base body"):
        sp.load_urdf(write(tmp_path, *GOOD), base_link="a")
    with pytest.raises(ValueError, match="name: no shipped model 'nope'"):
        sp.model_path("nope")


# --------------------------------------------------------------------------- as shipped


def test_zero_mass_inertial_is_the_same_as_none(tmp_path) -> None:
    """A sensor link on a fixed joint with a zero-mass, zero-inertia <inertial> loads exactly
    as the same link without <inertial> (bit for bit), and the report says it was ignored."""
    zero = link("cam", inertial(0.0, inertia=ZERO_INERTIA)) + joint("camj", "b", "cam", "fixed")
    none = '<link name="cam"/>' + joint("camj", "b", "cam", "fixed")
    a = sp.load_urdf(write(tmp_path, *GOOD, zero, name="zero"))
    b = sp.load_urdf(write(tmp_path, *GOOD, none, name="none"))
    for field in ("masses", "coms", "inertias", "joint_origins", "frame_placements"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.load_report is not None and "zero-mass <inertial> of cam" in a.load_report.summary()
    assert a.load_report.merged == (("cam", "b"),)


def test_massless_root_and_massless_moving_links_are_accepted(tmp_path) -> None:
    """A world root without <inertial> fixed to a massive body, a massless link between two
    joints (z, then x) that carries a massive one, and a zero-mass link with an inertia: the
    mass matrix is regular, so they load (as in Pinocchio). With both axes along z the two
    joints would move the same body the same way: refused."""
    world = '<link name="world"/>' + joint("fix", "world", "base", "fixed")
    j3 = joint("j3", "mid", "c").replace('"0 0 1"', '"1 0 0"')
    mid = '<link name="mid"/>' + link("c") + joint("j2", "a", "mid") + j3
    robot = sp.load_urdf(write(tmp_path, world, link("base", inertial(100.0)), link("a"), mid,
                               joint("j1", "base", "a")))  # fmt: skip
    assert robot.body_names == ("world", "a", "mid", "c")
    assert robot.masses[0] == 100.0 and robot.masses[2] == 0.0
    H = sp.mass_matrix(robot, robot.neutral_configuration())
    assert np.linalg.eigvalsh(H).min() > 0
    spinner = sp.load_urdf(write(tmp_path, link("base", inertial(100.0)), link("a", inertial(0.0)),
                                 joint("j", "base", "a"), name="spinner"))  # fmt: skip
    assert spinner.masses[1] == 0.0  # no mass, but an inertia about its axis: regular
    assert np.linalg.eigvalsh(sp.mass_matrix(spinner, spinner.neutral_configuration())).min() > 0
    mid = mid.replace(j3, joint("j3", "mid", "c"))
    with pytest.raises(ValueError, match=re.escape(
        "urdf: the mass matrix is singular: at the neutral configuration, joint 'j2' (moving body 'mid') and joint 'j3' "
        "(moving body 'c') move together without inertia"
    )):  # fmt: skip
        sp.load_urdf(write(tmp_path, world, link("base", inertial(100.0)), link("a"), mid,
                           joint("j1", "base", "a")))  # fmt: skip


def test_report_summary_is_one_line(tmp_path) -> None:
    robot = sp.load_urdf(sp.model_path("satellite_two_arms"))
    report = robot.load_report
    assert report is not None and report.source == sp.model_path("satellite_two_arms")
    line = report.summary()
    assert "\n" not in line and line.startswith(report.source + ": merged ")
    assert {m for m, _ in report.merged} == set(robot.frame_names)


def test_truncated_file_is_an_error_naming_the_line(tmp_path) -> None:
    """A URDF of 7 joints cut at 60 % is not well-formed: an error naming the last line, not
    a smaller robot (lxml's recovery mode is off)."""
    text = Path(sp.model_path("satellite_7dof")).read_text()
    cut = text[: int(0.6 * len(text))]
    path = tmp_path / "cut.urdf"
    path.write_text(cut)
    with pytest.raises(ValueError, match=r"is not well-formed XML: line (\d+), column \d+") as info:
        sp.load_urdf(path)
    line = int(re.search(r"line (\d+)", str(info.value)).group(1))  # type: ignore[union-attr]
    assert line == cut.count("\n") + 1
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "doctype",
    [
        '<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">'
        '<!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;"><!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;">]>',
        '<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>',
        '<!DOCTYPE robot SYSTEM "http://127.0.0.1:9/robot.dtd">',
    ],
    ids=["billion-laughs", "xxe-file", "external-dtd"],
)
def test_entities_and_dtds_are_refused(tmp_path, doctype) -> None:
    """Entity expansion, external entities and DTDs are never resolved; a DOCTYPE is refused
    (entity references in names are not expanded either)."""
    path = tmp_path / "evil.urdf"
    path.write_text(f'<?xml version="1.0"?>{doctype}<robot name="&d;">{"".join(GOOD)}</robot>'
                    if "ENTITY a" in doctype else
                    f'<?xml version="1.0"?>{doctype}<robot name="r">{"".join(GOOD)}</robot>')  # fmt: skip
    with pytest.raises(ValueError, match=r"^urdf: .*(DOCTYPE|not well-formed)"):
        sp.load_urdf(path)


def _chain(n: int) -> str:
    parts = [link("l0", inertial(100.0))]
    for i in range(1, n + 1):
        parts.append(link(f"l{i}"))
        parts.append(joint(f"j{i}", f"l{i - 1}", f"l{i}", "revolute" if i % 2 else "continuous"))
    return "".join(parts)


def test_a_3000_link_chain_loads(tmp_path) -> None:
    """The loader walks the tree with an explicit stack: a 3,000-link chain (no recursion
    limit) loads with 3,000 bodies numbered along the chain, and its dynamics are finite."""
    path = tmp_path / "chain.urdf"
    path.write_text(f'<robot name="chain">{_chain(3000)}</robot>')
    robot = sp.load_urdf(path)
    assert robot.n_joints == 3000 and robot.parents == tuple(range(3000))
    q = robot.neutral_configuration()
    a = sp.forward_dynamics(robot, q, np.zeros(robot.nv), np.ones(robot.n_joints))
    assert np.isfinite(a).all()


def test_too_many_links_are_refused_before_building(tmp_path, monkeypatch) -> None:
    from spacerobot.spatial import _urdf_xml

    monkeypatch.setattr(_urdf_xml, "MAX_LINKS", 50)
    path = tmp_path / "chain.urdf"
    path.write_text(f'<robot name="chain">{_chain(60)}</robot>')
    with pytest.raises(ValueError, match="urdf: more than 50 links; not supported"):
        sp.load_urdf(path)
    monkeypatch.setattr(_urdf_xml, "MAX_BYTES", 100)
    with pytest.raises(ValueError, match=r"urdf: .* at most 0 MB is read"):
        sp.load_urdf(path)


# --------------------------------------------------------------------------- options

GRIPPER = (
    link("base", inertial(100.0)),
    link("a"),
    link("f1"),
    link("f2"),
    link("f3"),
    joint("j", "base", "a"),
    joint("m", "a", "f1"),
    joint("s", "a", "f2", extra='<mimic joint="m" multiplier="2" offset="0.1"/>'),
    joint("t", "f2", "f3", extra='<mimic joint="s" multiplier="-1" offset="0.3"/>'),
)


def test_mimic_chain_composes(tmp_path) -> None:
    """A mimic of a mimic follows the first master: q_t = -(2 q_m + 0.1) + 0.3."""
    robot = sp.load_urdf(write(tmp_path, *GRIPPER), mimic="follow")
    assert robot.coordinate_names == ("j", "m")
    assert [m[:2] for m in robot.mimic] == [("s", "m"), ("t", "m")]
    assert [m[2:] for m in robot.mimic] == [(2.0, 0.1), pytest.approx((-2.0, 0.2), abs=1e-15)]
    lock = sp.load_urdf(write(tmp_path, *GRIPPER), mimic="lock")
    assert lock.load_report is not None
    assert dict(lock.load_report.locked) == pytest.approx({"s": 0.1, "t": 0.2})


@pytest.mark.parametrize(
    "parts, options, message",
    [
        (
            GRIPPER,
            {"mimic": "copy"},
            "mimic: expected one of independent, follow, lock, got 'copy'",
        ),
        (GRIPPER, {"lock_joints": {"x": 1.0, "y": 2.0}}, "lock_joints: no joint named 'x', 'y'"),
        (GRIPPER, {"lock_joints": [("j", 1.0)]}, "lock_joints: expected a mapping"),
        (
            GRIPPER,
            {"lock_joints": {"j": True}},
            "lock_joints: 'j' needs a number (rad or m), got True",
        ),
        (GRIPPER, {"lock_joints": {"j": float("nan")}}, "lock_joints: 'j' needs a finite position"),
        (
            (*GOOD, '<link name="tip"/>', joint("tipj", "b", "tip", "fixed")),
            {"lock_joints": {"tipj": 0.0}},
            "lock_joints: joint 'tipj' is fixed; only revolute, continuous and prismatic",
        ),
        (
            GRIPPER,
            {"mimic": "follow", "lock_joints": {"s": 0.0}},
            "lock_joints: 's' mimics 'm'; with mimic='follow' lock its master instead",
        ),
        (
            (*GRIPPER[:-1], joint("t", "f2", "f3", extra='<mimic joint="ghost"/>')),
            {"mimic": "follow"},
            "urdf: joint 't' mimics 'ghost', which does not exist",
        ),
        (
            (
                link("base", inertial(100.0)),
                link("a"),
                link("b"),
                joint("p", "base", "a", extra='<mimic joint="q"/>'),
                joint("q", "a", "b", extra='<mimic joint="p"/>'),
            ),
            {"mimic": "lock"},
            "urdf: mimic joints 'p', 'q' mimic each other in a cycle",
        ),
        (
            GOOD,
            {"lock_joints": {"j1": 0.1, "j2": 0.2}},
            "urdf: no revolute, continuous or prismatic joint (after locking)",
        ),
        (GOOD, {"tool": "nope"}, "tool: no link named 'nope'"),
        (GOOD, {"end_effectors": "b"}, "end_effectors: expected a sequence of link names"),
    ],
)
def test_bad_options_are_one_line_errors(tmp_path, parts, options, message) -> None:
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        sp.load_urdf(write(tmp_path, *parts), **options)
    assert "\n" not in str(info.value)


def test_lock_joints_merge_the_subtree(tmp_path) -> None:
    """Locking j2 at 0.5 rad merges b into a: a's mass doubles, b stays a frame at the joint
    rotated by 0.5 rad."""
    robot = sp.load_urdf(write(tmp_path, *GOOD), lock_joints={"j2": 0.5})
    assert robot.body_names == ("base", "a") and robot.frame_names == ("b",)
    assert robot.masses[1] == pytest.approx(4.0)
    T = sp.end_effector_pose(robot, robot.neutral_configuration(), frame="b")
    c, s = np.cos(0.5), np.sin(0.5)
    assert np.allclose(T[:3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert np.allclose(T[:3, 3], [0, 0, 0.4])


@pytest.mark.parametrize(
    ("declaration", "note"),
    [
        ('<?xml version="0.0"?>', "version '0.0' as 1.0"),
        ("<?xml version='2.0' encoding='UTF-8' ?>", "version '2.0' as 1.0"),
        ('\ufeff<?xml version = "0.9"?>', "version '0.9' as 1.0"),
        ('<?xml version="1.0"?>', None),
        ('<?xml version="1.1"?>', None),
        ("", None),
    ],
    ids=["0.0", "2.0", "bom-spaces", "1.0", "1.1", "none"],
)
def test_an_xml_version_libxml2_does_not_know_is_read_as_1_0(tmp_path, declaration, note) -> None:
    """Any version of digits (minitaur's "0.0") is read as XML 1.0, with a note in the report;
    1.0, 1.1 and no declaration are read as they are, with no note."""
    path = tmp_path / "v.urdf"
    path.write_text(f'{declaration}\n<robot name="v">{"".join(GOOD)}</robot>', encoding="utf-8")
    robot = sp.load_urdf(path)
    summary = robot.load_report.summary()  # type: ignore[union-attr]
    if note is None:
        assert "XML declaration" not in summary, summary
    else:
        assert f"read the XML declaration's {note}" in summary, summary
    assert robot.n_joints == 2


@pytest.mark.parametrize(
    "text",
    [
        '<?xml version="one"?><robot name="v"/>',
        '<!-- a comment first --><?xml version="0.0"?><robot name="v"/>',
        '<?xml version="0.0"?><robot name="v">',
    ],
    ids=["not-digits", "not-at-the-start", "truncated"],
)
def test_other_declarations_and_broken_files_stay_errors(tmp_path, text) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError, match=r"^urdf: .* is not well-formed XML: line 1"):
        sp.load_urdf(path)


# ------------------------------------------------------- inertia_fix = "nearest_psd" (issue 19)

INDEFINITE = 'ixx="1" iyy="0.45" izz="0.45" ixy="0" ixz="0" iyz="0.55"'  # eigenvalues -0.1, 1, 1
LOPSIDED = 'ixx="0.3" iyy="0.1" izz="-0.02" ixy="0" ixz="0.01" iyz="0"'  # clipped: 0.3 > 0.1 + 0


def _nearest_psd_by_polar(B: np.ndarray) -> np.ndarray:
    """Higham (1988): the nearest PSD matrix to a symmetric B in the Frobenius norm is
    (B + H) / 2, H = (B^T B)^(1/2) the symmetric polar factor (no eigenvalues clipped)."""
    from scipy.linalg import sqrtm

    return np.real((B + sqrtm(B.T @ B)) / 2)


def _inertia_matrix(attrs: str) -> np.ndarray:
    v = dict(re.findall(r'(\w+)="([^"]+)"', attrs))
    f = {k: float(x) for k, x in v.items()}
    return np.array([[f["ixx"], f["ixy"], f["ixz"]], [f["ixy"], f["iyy"], f["iyz"]],
                     [f["ixz"], f["iyz"], f["izz"]]])  # fmt: skip


@pytest.mark.parametrize("attrs", [INDEFINITE, LOPSIDED], ids=["indefinite", "lopsided"])
def test_nearest_psd_projects_a_non_psd_inertia(tmp_path, attrs) -> None:
    """The inertia refused by default is, with inertia_fix="nearest_psd", the nearest positive
    semi-definite matrix (Frobenius), checked against Higham's polar formula to 1e-12, and the
    report says which link was projected and by how much."""
    parts = (link("base", inertial(100.0)), link("a", inertial(1.0, "0 0 0", attrs)),
             link("b"), joint("j1", "base", "a"), joint("j2", "a", "b"))  # fmt: skip
    path = write(tmp_path, *parts)
    with pytest.raises(ValueError, match=r'not positive semi-definite .*inertia_fix="nearest_psd"'):
        sp.load_urdf(path)
    robot = sp.load_urdf(path, inertia_fix="nearest_psd")
    expected = _nearest_psd_by_polar(_inertia_matrix(attrs))
    got = robot.inertias[robot.body_names.index("a")]
    assert np.abs(got - expected).max() <= 1e-12
    assert np.linalg.eigvalsh(got).min() >= -1e-15
    summary = robot.load_report.summary()  # type: ignore[union-attr]
    least = np.linalg.eigvalsh(_inertia_matrix(attrs)).min()
    assert (
        f"projected the inertia of link 'a' to the nearest positive semi-definite one (eigenvalue {least:.3g} kg m^2 clipped to 0"
        in summary
    )
    triangle = "its principal moments break the triangle inequality"
    assert (triangle in summary) == (attrs == LOPSIDED), summary


def test_nearest_psd_leaves_psd_inertias_and_says_nothing(tmp_path) -> None:
    path = write(tmp_path, *GOOD)
    plain, fixed = sp.load_urdf(path), sp.load_urdf(path, inertia_fix="nearest_psd")
    assert np.array_equal(plain.inertias, fixed.inertias)
    assert fixed.load_report.summary() == plain.load_report.summary()  # type: ignore[union-attr]


def test_inertia_fix_takes_nearest_psd_only(tmp_path) -> None:
    with pytest.raises(ValueError, match="inertia_fix: expected None or 'nearest_psd', got 'clip'"):
        sp.load_urdf(write(tmp_path, *GOOD), inertia_fix="clip")  # type: ignore[arg-type]
