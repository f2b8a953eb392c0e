"""An arm URDF mounted on a spacecraft body (``sr.mount``, ``[robot.spacecraft]``) against
Pinocchio's model of the composite URDF written by hand: a ``spacecraft`` link, a fixed joint
to the arm's root link, then the arm as shipped.

Pinocchio (``buildModelFromUrdf(path, JointModelFreeFlyer())``, no gravity) merges the
spacecraft, the fixed joint and the arm's root body by its own parser, and its CRBA, ABA and
frame Jacobians share no code with ours: agreement at 50 random states to 1e-9 (relative to
the largest entry, floored at 1) is the acceptance test of the mounting. The generalized
Jacobian J* = J_m - J_b M_b^-1 M_bm is formed from Pinocchio's CRBA and frame Jacobian.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.config import load_scenario, load_scenario_file

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).resolve().parents[2]
UR5 = ROOT / "examples" / "urdf" / "ur5_robot.urdf"
EXAMPLE = ROOT / "examples" / "ur5_on_spacecraft.toml"
ARM = Path(__file__).parent / "urdfs" / "arm_on_world.urdf"
TOL = 1e-9
N_STATES = 50


def _spacecraft_xml(mass: float, inertia: np.ndarray) -> str:
    I = [[repr(float(v)) for v in row] for row in inertia]
    return (
        f'<link name="spacecraft"><inertial><origin xyz="0 0 0" rpy="0 0 0"/>'
        f'<mass value="{float(mass)!r}"/><inertia ixx="{I[0][0]}" ixy="{I[0][1]}" '
        f'ixz="{I[0][2]}" iyy="{I[1][1]}" iyz="{I[1][2]}" izz="{I[2][2]}"/>'
        "</inertial></link>\n"
    )


def _fixed_xml(name: str, child: str, xyz: Any, rpy: Any) -> str:
    return (
        f'<joint name="{name}" type="fixed"><parent link="spacecraft"/><child link="{child}"/>'
        f'<origin xyz="{" ".join(repr(float(v)) for v in xyz)}" '
        f'rpy="{" ".join(repr(float(v)) for v in rpy)}"/></joint>\n'
    )


def _composite(tmp_path: Path, extra: str, arms: list[tuple[Path, str]]) -> Path:
    """A URDF: the spacecraft link and fixed joints (``extra``), then every arm's links and
    joints as shipped, each name given the arm's prefix."""
    import re

    parts = []
    for path, prefix in arms:
        text = path.read_text(encoding="utf-8")
        body = text[text.index("<robot") :]
        body = body[body.index(">") + 1 : body.rindex("</robot>")]
        body = re.sub(r'(<(?:link|joint|parent|child)\s+(?:name|link)=")', rf"\g<1>{prefix}", body)
        parts.append(body)
    out = tmp_path / "composite.urdf"
    out.write_text(
        '<?xml version="1.0"?>\n<robot name="composite">\n'
        + extra
        + "\n".join(parts)
        + "</robot>\n",
        encoding="utf-8",
    )
    return out


def _pin(path: Path) -> Any:
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    model.gravity = pin.Motion.Zero()
    return model


def _compare(robot: sr.SpatialRobot, model: Any, frames: list[str], seed: int) -> float:
    """The largest relative error of H, ABA and J* (of each frame) over N_STATES states."""
    data = model.createData()
    ids = [model.getJointId(name) for name in robot.joint_names]
    perm = np.concatenate([np.arange(6), [model.idx_vs[j] for j in ids]]).astype(int)
    assert all(model.nqs[j] == 1 for j in ids)  # revolute joints: q layouts match up to perm
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(N_STATES):
        quat = rng.standard_normal(4)
        q = np.concatenate([rng.uniform(-2, 2, 3), quat / np.linalg.norm(quat),
                            rng.uniform(-np.pi, np.pi, robot.n_joints)])  # fmt: skip
        v, tau = rng.uniform(-1, 1, robot.nv), rng.uniform(-5, 5, robot.n_joints)
        qp = q.copy()
        qp[7 + (perm[6:] - 6)] = q[7:]
        vp = np.zeros(model.nv)
        vp[perm] = v
        M = pin.crba(model, data, qp).copy()
        M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(perm, perm)]
        a = pin.aba(model, data, qp, vp, np.concatenate([np.zeros(6), tau[np.argsort(perm[6:])]]))
        checks = [(sr.mass_matrix(robot, q), M), (sr.forward_dynamics(robot, q, v, tau), a[perm])]
        X = np.linalg.solve(M[:6, :6], M[:6, 6:])
        for frame in frames:
            J = pin.computeFrameJacobian(
                model, data, qp, model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED
            )[:, perm]
            checks.append((sr.generalized_jacobian(robot, q, frame=frame), J[:, 6:] - J[:, :6] @ X))
        for ours, theirs in checks:
            worst = max(worst, float(np.abs(ours - theirs).max()) / max(1.0, np.abs(theirs).max()))
    return worst


def test_the_example_file_equals_pinocchio_on_the_hand_written_composite(tmp_path) -> None:
    """[robot.spacecraft] of examples/ur5_on_spacecraft.toml: H, ABA and J* of the tool equal
    Pinocchio's composite URDF, 50 random states, to 1e-9."""
    scenario, spec = load_scenario(EXAMPLE), load_scenario_file(EXAMPLE)
    sc = spec.robot.spacecraft
    assert sc is not None and sc.mount_xyz is not None
    extra = _spacecraft_xml(sc.mass, np.diag(sc.inertia))
    extra += _fixed_xml("spacecraft_mount", "world", sc.mount_xyz, sc.mount_rpy)
    model = _pin(_composite(tmp_path, extra, [(UR5, "")]))
    robot = scenario.robot
    assert robot.body_names[0] == "spacecraft" and robot.nv == model.nv == 12
    assert pin.computeTotalMass(model) == pytest.approx(robot.total_mass, rel=1e-14)
    assert robot.total_mass == pytest.approx(500.0 + 4.0 + 3.7 + 8.393 + 2.275 + 2 * 1.219 + 0.1879)
    assert _compare(robot, model, ["tool0", "ee_link"], seed=0) <= TOL


def test_a_full_inertia_and_a_turned_mount_equal_pinocchio(tmp_path) -> None:
    """The Python API with 9 inertia numbers (off-diagonal terms) and a mount turned about
    all three axes, mounted by a link fixed to the root (``base_link``)."""
    I = np.array([[80.0, 2.5, -1.2], [2.5, 70.0, 3.1], [-1.2, 3.1, 60.0]])
    xyz, rpy = (0.31, -0.22, 0.7), (0.3, -0.4, 1.1)
    craft = sr.Spacecraft(420.0, I.ravel(), size=(1.2, 1.0, 1.4), mount_xyz=xyz, mount_rpy=rpy,
                          mount_link="base_link")  # fmt: skip
    robot = sr.mount(UR5, craft)
    extra = _spacecraft_xml(420.0, I) + _fixed_xml("spacecraft_mount", "world", xyz, rpy)
    # world -> base_link is the identity in the UR5 file, so bolting base_link is bolting world
    model = _pin(_composite(tmp_path, extra, [(UR5, "")]))
    assert _compare(robot, model, ["tool0", "base"], seed=1) <= TOL


def test_two_arms_equal_pinocchio_with_two_fixed_joints(tmp_path) -> None:
    """A UR5 and the six-joint test arm on one spacecraft, each with its prefix and mount."""
    craft = sr.Spacecraft(600.0, (90.0, 80.0, 70.0))
    left, right = (
        sr.Mount((0.4, 0.1, 0.6), (0.0, 0.0, 0.5), prefix="l_"),
        sr.Mount((-0.5, 0.0, 0.1), (0.0, -math.pi / 2, 0.0), prefix="r_"),
    )
    robot = sr.mount([(UR5, left), (ARM, right)], craft)
    extra = _spacecraft_xml(600.0, np.diag([90.0, 80.0, 70.0]))
    extra += _fixed_xml("l_mount", "l_world", left.xyz, left.rpy)
    extra += _fixed_xml("r_mount", "r_world", right.xyz, right.rpy)
    model = _pin(_composite(tmp_path, extra, [(UR5, "l_"), (ARM, "r_")]))
    assert robot.n_joints == 12 and robot.end_effectors[0] == "l_ee_link"
    assert _compare(robot, model, ["l_tool0", "r_tool0"], seed=2) <= TOL


def test_mounting_equals_loading_the_composite_urdf(tmp_path) -> None:
    """Our own loader on the composite file builds the same robot, array for array."""
    craft = sr.Spacecraft(500.0, (80.0, 80.0, 60.0), mount_xyz=(0.1, 0.2, 0.6),
                          mount_rpy=(0.1, 0.2, 0.3))  # fmt: skip
    robot = sr.mount(UR5, craft)
    extra = _spacecraft_xml(500.0, np.diag([80.0, 80.0, 60.0]))
    extra += _fixed_xml("spacecraft_mount", "world", craft.mount_xyz, craft.mount_rpy)
    loaded = sr.load_urdf(_composite(tmp_path, extra, [(UR5, "")]))
    assert loaded.body_names == robot.body_names and loaded.joint_names == robot.joint_names
    for field in ("joint_axes", "joint_origins", "masses", "coms", "inertias"):
        np.testing.assert_allclose(
            getattr(robot, field), getattr(loaded, field), rtol=0, atol=1e-12
        )
    assert set(loaded.frame_names) == set(robot.frame_names)
    for name in robot.frame_names:
        i, j = robot.frame_names.index(name), loaded.frame_names.index(name)
        assert robot.frame_bodies[i] == loaded.frame_bodies[j]
        np.testing.assert_allclose(robot.frame_placements[i], loaded.frame_placements[j],
                                   rtol=0, atol=1e-12)  # fmt: skip


def test_the_mounted_link_sits_at_the_mount_pose() -> None:
    """Bolting the UR5's rotated ``base`` frame: at the neutral configuration that frame's
    world placement is the mount pose itself, and the robot keeps the spacecraft as data."""
    craft = sr.Spacecraft(500.0, (80.0, 80.0, 60.0), mount_xyz=(0.2, 0.0, 0.6),
                          mount_rpy=(0.0, 0.5, 0.0), mount_link="base")  # fmt: skip
    robot = sr.mount(UR5, craft)
    T = sr.end_effector_pose(robot, robot.neutral_configuration(), frame="base")
    np.testing.assert_allclose(T, craft.mount.placement, rtol=0, atol=1e-14)
    assert robot.spacecraft is craft
    assert "on spacecraft (500 kg)" in robot.load_report.summary()


def test_defaults_of_the_spacecraft() -> None:
    """Without size, the uniform box of that mass and inertia (I_xx = m (b^2 + c^2) / 12);
    without mount_xyz, the centre of its +z face."""
    m, sides = 300.0, np.array([1.0, 2.0, 3.0])
    I = m / 12 * np.array([sides[1] ** 2 + sides[2] ** 2, sides[0] ** 2 + sides[2] ** 2,
                           sides[0] ** 2 + sides[1] ** 2])  # fmt: skip
    craft = sr.Spacecraft(m, I)
    np.testing.assert_allclose(craft.size, sides, rtol=1e-12)
    assert craft.mount_xyz == pytest.approx((0.0, 0.0, 1.5), abs=1e-12)
    assert sr.Spacecraft(m, I, size=(1, 1, 1)).mount_xyz == (0.0, 0.0, 0.5)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mass": 0.0}, "mass"),
        ({"mass": True}, "mass"),
        ({"inertia": (1.0, 2.0)}, "inertia"),
        ({"inertia": (1.0, 2.0, 3.0, 4.0)}, "inertia"),
        ({"inertia": (80, 1, 0, 2, 80, 0, 0, 0, 60)}, "inertia"),  # not symmetric
        ({"inertia": (80.0, -1.0, 60.0)}, "inertia"),
        ({"inertia": (10.0, 10.0, 30.0)}, "inertia"),  # no rigid body has it
        ({"size": (1.0, 0.0, 1.0)}, "size"),
        ({"mount_xyz": (0.0, 0.0)}, "mount_xyz"),
        ({"mount_rpy": (0.0, math.nan, 0.0)}, "mount_rpy"),
        ({"name": ""}, "name"),
    ],
)  # fmt: skip
def test_a_bad_spacecraft_is_one_line_naming_the_field(kwargs, field) -> None:
    args = {"mass": 500.0, "inertia": (80.0, 80.0, 60.0), **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: ") as info:
        sr.Spacecraft(**args)
    assert "\n" not in str(info.value)


def test_mounting_by_a_link_that_is_not_the_root_is_refused() -> None:
    arm = sr.load_urdf(UR5)
    craft = sr.Spacecraft(500.0, (80.0, 80.0, 60.0), mount_link="forearm_link")
    with pytest.raises(ValueError, match=r"^mount_link: 'forearm_link' is not the arm's root: "
                       r"it moves relative to the root 'world' \(behind joint 'elbow_joint'\)"):  # fmt: skip
        sr.mount(arm, craft)
    with pytest.raises(ValueError, match=r"^mount_link: the arm has no link named 'nowhere'"):
        sr.mount(arm, sr.Spacecraft(500.0, (80.0, 80.0, 60.0), mount_link="nowhere"))
    with pytest.raises(ValueError, match=r"^arms\[1\]\.link: 'tool0' is not the arm's root"):
        sr.mount([(arm, sr.Mount((0, 0, 1), prefix="a_")),
                  (arm, sr.Mount((0, 0, -1), link="tool0", prefix="b_"))],
                 sr.Spacecraft(500.0, (80.0, 80.0, 60.0)))  # fmt: skip


def test_names_clash_or_a_spacecraft_mount_with_several_arms_are_refused() -> None:
    arm = sr.load_urdf(UR5)
    craft = sr.Spacecraft(500.0, (80.0, 80.0, 60.0))
    with pytest.raises(ValueError, match=r"^arms\[1\]\.prefix: arms 0 and 1 both have"):
        sr.mount([(arm, sr.Mount((0, 0, 1))), (arm, sr.Mount((0, 0, -1)))], craft)
    with pytest.raises(ValueError, match=r"^name: an arm has a link or joint named 'world'"):
        sr.mount(arm, sr.Spacecraft(500.0, (80.0, 80.0, 60.0), name="world"))
    placed = sr.Spacecraft(500.0, (80.0, 80.0, 60.0), mount_rpy=(0.0, 0.1, 0.0))
    with pytest.raises(ValueError, match=r"^mount_rpy: with several arms"):
        sr.mount([(arm, sr.Mount((0, 0, 1)))], placed)
    with pytest.raises(ValueError, match=r"^arms\[0\]: expected an \(arm, Mount\) pair"):
        sr.mount([arm], craft)
    with pytest.raises(ValueError, match=r"^xyz: expected 3 numbers"):
        sr.Mount((0.0, 1.0))
