"""URDFs as robots ship them (tests/spatial/urdfs/), loaded by load_urdf and by Pinocchio.

The three test files follow real-world patterns (see their header comments):

* ``arm_on_world.urdf``: a massless ``world`` root fixed to ``base_link``, a rotated ``base``
  frame without inertial, a massless link between two wrist joints, zero-mass ``<inertial>``
  camera and tool frames on fixed joints, visuals, collisions, a transmission, gazebo tags;
* ``mobile_manipulator.urdf``: a massless ``base_footprint`` root, zero-mass IMU and laser
  frames, continuous wheels and head, a prismatic lift, an unaligned joint axis, a tool point;
* ``gripper_mimic.urdf``: a revolute gripper linkage (a master, a follower with multiplier -1
  beside it and one with an offset on the master's own link) and a prismatic jaw pair
  (multiplier 0.5, offset 5 mm), a zero-mass TCP frame.

Every comparison is with Pinocchio 4 (``buildModelFromUrdf(path, JointModelFreeFlyer())``, no
gravity) at seeded random states, to 1e-9 relative to the largest entry (floored at 1): mass
matrix, bias, forward dynamics, the world placement of every frame, frame Jacobians,
momentum and CoM. Mimic joints: ``mimic="independent"`` against Pinocchio's default parser,
``"follow"`` against its mimic support (``mimic=True``: CRBA, RNEA, frames, Jacobians,
momentum; its ABA does not support mimic joints, so forward dynamics is the dense solve of
Pinocchio's own H and c) and against the projection ``G^T (.) G`` of the independent model
with G written out from the file, ``"lock"`` against ``pinocchio.buildReducedModel``.
``lock_joints`` is compared with ``buildReducedModel`` too, and ``base_link`` with Pinocchio
through the constant change of base frame.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest

import spacerobot as sp
import spacerobot as sr
from spacerobot.control.controllers import Controller
from spacerobot.spatial import engine

pin = pytest.importorskip("pinocchio")

URDFS = Path(__file__).parent / "urdfs"
TOL = 1e-9
N_STATES = 3
ARM = str(URDFS / "arm_on_world.urdf")
MOBILE = str(URDFS / "mobile_manipulator.urdf")
GRIPPER = str(URDFS / "gripper_mimic.urdf")
QUADRUPED = str(URDFS / "quadruped_version_0_0.urdf")
GRIPPER_MIMIC = {  # as written in gripper_mimic.urdf: follower -> (master, multiplier, offset)
    "left_inner_finger_joint": ("finger_joint", -1.0, 0.1),
    "right_outer_knuckle_joint": ("finger_joint", -1.0, 0.0),
    "jaw_finger_joint2": ("jaw_finger_joint1", 0.5, 0.005),
}
REFERENCES = {
    "local_world_aligned": pin.LOCAL_WORLD_ALIGNED,
    "local": pin.LOCAL,
    "world": pin.WORLD,
}


# --------------------------------------------------------------------------- helpers


def pin_model(path: str, *, mimic: bool = False) -> Any:
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer(), mimic=mimic)
    model.gravity = pin.Motion.Zero()
    return model


def coordinate_types(robot: sp.SpatialRobot) -> list[str]:
    return [robot.joint_types[robot.joint_names.index(n)] for n in robot.coordinate_names]


class State(NamedTuple):
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray


def random_state(rng: np.random.Generator, robot: sp.SpatialRobot) -> State:
    """Base in [-2, 2] m, a random attitude, joints in [-pi, pi) (prismatic [-0.5, 0.5] m),
    velocities in [-1, 1], torques in [-5, 5]."""
    n = robot.n_joints
    quat = rng.standard_normal(4)
    joints = rng.uniform(-np.pi, np.pi, n)
    prismatic = np.array([t == "prismatic" for t in coordinate_types(robot)])
    joints[prismatic] = rng.uniform(-0.5, 0.5, int(prismatic.sum()))
    q = np.concatenate([rng.uniform(-2, 2, 3), quat / np.linalg.norm(quat), joints])
    return State(q, rng.uniform(-1, 1, 6 + n), rng.uniform(-5, 5, n))


class Layout(NamedTuple):
    """Maps our coordinates to a Pinocchio model: x_ours = x_pin[perm] for v-like vectors."""

    model: Any
    perm: np.ndarray
    ids: list[int]

    def q(self, q: np.ndarray) -> np.ndarray:
        qp = pin.neutral(self.model)
        qp[:7] = q[:7]
        for k, j in enumerate(self.ids):
            iq = self.model.idx_qs[j]
            if self.model.nqs[j] == 2:  # continuous: (cos, sin)
                qp[iq : iq + 2] = np.cos(q[7 + k]), np.sin(q[7 + k])
            else:
                qp[iq] = q[7 + k]
        return qp

    def v(self, v: np.ndarray) -> np.ndarray:
        vp = np.zeros(self.model.nv)
        vp[self.perm] = v
        return vp


def layout(robot: sp.SpatialRobot, model: Any) -> Layout:
    ids = [int(model.getJointId(name)) for name in robot.coordinate_names]
    perm = np.concatenate([np.arange(6), [model.idx_vs[j] for j in ids]]).astype(int)
    assert sorted(perm) == list(range(model.nv)), "the same coordinates"
    return Layout(model, perm, ids)


def pin_mass_matrix(model: Any, data: Any, q: np.ndarray) -> np.ndarray:
    M = pin.crba(model, data, q).copy()
    return np.triu(M) + np.triu(M, 1).T


def close(actual: Any, expected: Any, tol: float = TOL) -> None:
    """max |actual - expected| <= tol * max(1, |expected|_max)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, (actual.shape, expected.shape)
    scale = max(1.0, float(np.abs(expected).max(initial=0.0)))
    err = float(np.abs(actual - expected).max(initial=0.0))
    assert err <= tol * scale, f"max error {err:.3e} > {tol:.0e} * {scale:.3e}"


def compare_with_pinocchio(
    robot: sp.SpatialRobot, model: Any, *, seed: int = 0, aba: bool = True
) -> None:
    """H, c, forward dynamics, every frame's placement, the Jacobians of the end-effectors
    (three references) and of every frame (local-world-aligned), J*, momentum and CoM."""
    lay = layout(robot, model)
    data = model.createData()
    assert pin.computeTotalMass(model) == pytest.approx(robot.total_mass, rel=1e-14)
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        s = random_state(rng, robot)
        qp, vp = lay.q(s.q), lay.v(s.v)
        tau = np.concatenate([np.zeros(6), s.tau])
        M = pin_mass_matrix(model, data, qp)[np.ix_(lay.perm, lay.perm)]
        c = pin.rnea(model, data, qp, vp, np.zeros(model.nv))[lay.perm]
        close(sp.mass_matrix(robot, s.q), M)
        close(sp.nonlinear_terms(robot, s.q, s.v), c)
        if aba:
            a = pin.aba(model, data, qp, vp, lay.v(tau))[lay.perm]
        else:  # Pinocchio's ABA has no mimic joints: its own H and c, solved densely
            a = np.linalg.solve(M, tau - c)
        close(sp.forward_dynamics(robot, s.q, s.v, s.tau), a)
        pin.framesForwardKinematics(model, data, qp)
        for name in robot.all_frames:
            fid = model.getFrameId(name, pin.BODY)
            close(sp.end_effector_pose(robot, s.q, frame=name), data.oMf[fid].homogeneous)
            J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
            close(sp.end_effector_jacobian(robot, s.q, frame=name), J[:, lay.perm])
        X = np.linalg.solve(M[:6, :6], M[:6, 6:])
        for name in robot.end_effectors:
            fid = model.getFrameId(name, pin.BODY)
            for ref, pref in REFERENCES.items():
                J = pin.computeFrameJacobian(model, data, qp, fid, pref)[:, lay.perm]
                close(sp.end_effector_jacobian(robot, s.q, frame=name, reference=ref), J)
            J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, lay.perm]
            close(sp.generalized_jacobian(robot, s.q, frame=name), J[:, 6:] - J[:, :6] @ X)
        close(sp.reduced_inertia(robot, s.q), M[6:, 6:] - M[:6, 6:].T @ X)
        h = pin.computeCentroidalMomentum(model, data, qp, vp)
        r_G = pin.centerOfMass(model, data, qp)
        P, L = sp.momentum(robot, s.q, s.v)
        close(P, h.linear)
        close(L, h.angular + np.cross(r_G, h.linear))
        close(sp.center_of_mass(robot, s.q), r_G)
        close(sp.kinetic_energy(robot, s.q, s.v), 0.5 * s.v @ M @ s.v)


# --------------------------------------------------------------------------- as shipped


def test_world_root_arm_loads_and_matches_pinocchio() -> None:
    """The massless world root is the base frame (as in Pinocchio) and its body has base_link's
    mass; zero-mass camera and tool inertials are ignored, the massless wrist link carries the
    last link; every link is a frame."""
    robot = sp.load_urdf(ARM)
    assert robot.body_names[0] == "world" and robot.n_joints == 6
    assert robot.masses[0] == pytest.approx(4.0)
    assert robot.masses[robot.body_names.index("wrist_2_link")] == 0.0
    assert set(robot.frame_names) == {
        "base_link", "base", "camera_link", "camera_optical_frame", "flange", "tool0",
    }  # fmt: skip
    report = robot.load_report
    assert report is not None
    assert ("base_link", "world") in report.merged and ("tool0", "wrist_3_link") in report.merged
    text = report.summary()
    for phrase in ("zero-mass <inertial> of camera_link, tool0", "wrist_2_link", "1 <visual>"):
        assert phrase in text, text
    compare_with_pinocchio(robot, pin_model(ARM), seed=1)


def test_tool_frame_on_a_fixed_joint_is_the_default_end_effector() -> None:
    """tool="tool0" puts the zero-mass tool frame first: the default frame of the kinematics
    is its Pinocchio placement and Jacobian; end_effectors keeps working beside it."""
    robot = sp.load_urdf(ARM, tool="tool0")
    assert robot.end_effectors == ("tool0", "camera_optical_frame", "base")
    both = sp.load_urdf(ARM, tool="tool0", end_effectors=["camera_link", "tool0"])
    assert both.end_effectors == ("tool0", "camera_link")
    model = pin_model(ARM)
    data, lay = model.createData(), layout(robot, model)
    s = random_state(np.random.default_rng(2), robot)
    pin.framesForwardKinematics(model, data, lay.q(s.q))
    fid = model.getFrameId("tool0", pin.BODY)
    close(sp.end_effector_pose(robot, s.q), data.oMf[fid].homogeneous)
    J = pin.computeFrameJacobian(model, data, lay.q(s.q), fid, pin.LOCAL_WORLD_ALIGNED)
    close(sp.end_effector_jacobian(robot, s.q), J[:, lay.perm])


def test_base_footprint_mobile_manipulator_matches_pinocchio() -> None:
    """base_footprint root, zero-mass IMU and laser frames, continuous and prismatic joints."""
    robot = sp.load_urdf(MOBILE)
    assert robot.body_names[0] == "base_footprint"
    assert {"continuous", "prismatic", "revolute"} == set(robot.joint_types)
    assert robot.load_report is not None and "imu_link, laser" in robot.load_report.summary()
    compare_with_pinocchio(robot, pin_model(MOBILE), seed=3)


def test_an_xml_declaration_of_version_0_0_loads_as_pinocchio_reads_it() -> None:
    """minitaur's ``<?xml version="0.0" ?>`` (issue 19): libxml2 refuses the version, Pinocchio
    reads the file; the loader reads it as XML 1.0 and says so in its report."""
    robot = sp.load_urdf(QUADRUPED)
    assert robot.n_joints == 8 and robot.body_names[0] == "base_chassis_link"
    report = robot.load_report
    assert report is not None
    assert "read the XML declaration's version '0.0' as 1.0" in report.summary()
    compare_with_pinocchio(robot, pin_model(QUADRUPED), seed=4)


def test_an_inertia_projected_by_inertia_fix_is_the_one_pinocchio_reads_written_in(
    tmp_path: Path,
) -> None:
    """The mobile manipulator with one link's inertia made indefinite, loaded with
    inertia_fix="nearest_psd", is Pinocchio's model of the file with the projected inertia
    written in its place (so the projection acts in the link's <inertial> frame)."""
    text = Path(MOBILE).read_text()
    start = text.index("<inertia ", text.index('<link name="upperarm_link"'))
    end = text.index("/>", start) + 2
    bad = '<inertia ixx="0.02" ixy="0.05" ixz="0.0" iyy="0.03" iyz="0.0" izz="0.01"/>'
    B = np.array([[0.02, 0.05, 0.0], [0.05, 0.03, 0.0], [0.0, 0.0, 0.01]])
    w, V = np.linalg.eigh(B)
    assert w.min() < 0
    P = V @ np.diag(np.maximum(w, 0.0)) @ V.T
    names = {
        "ixx": (0, 0),
        "ixy": (0, 1),
        "ixz": (0, 2),
        "iyy": (1, 1),
        "iyz": (1, 2),
        "izz": (2, 2),
    }
    fixed = (
        "<inertia " + " ".join(f'{k}="{float(P[i, j])!r}"' for k, (i, j) in names.items()) + "/>"
    )
    (tmp_path / "bad.urdf").write_text(text[:start] + bad + text[end:])
    (tmp_path / "fixed.urdf").write_text(text[:start] + fixed + text[end:])
    robot = sp.load_urdf(tmp_path / "bad.urdf", inertia_fix="nearest_psd")
    assert "projected the inertia of link 'upperarm_link'" in robot.load_report.summary()  # type: ignore[union-attr]
    compare_with_pinocchio(robot, pin_model(str(tmp_path / "fixed.urdf")), seed=5)


def test_base_link_option_moves_the_base_frame() -> None:
    """base_link="base_link" makes that link the base frame: q[0:7] is its pose. With P the
    root-to-base_link placement (R, p), Pinocchio's velocity is v_pin = A v (A = [[R, [p] R],
    [0, R]] on the base, identity on the joints, constant), so H = A^T H_pin A,
    c = A^T c_pin, dv_pin/dt = A dv/dt, J = J_pin A, and every frame has the same world
    placement."""
    robot = sp.load_urdf(ARM, base_link="base_link")
    assert robot.body_names[0] == "base_link" and "world" in robot.frame_names
    model = pin_model(ARM)
    data, lay = model.createData(), layout(robot, model)
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    P = pin.SE3(data.oMf[model.getFrameId("base_link", pin.BODY)])  # a copy
    R, p = P.rotation, P.translation
    A = np.eye(robot.nv)
    A[:3, :3], A[:3, 3:6], A[3:6, 3:6] = R, pin.skew(p) @ R, R
    rng = np.random.default_rng(4)
    for _ in range(N_STATES):
        s = random_state(rng, robot)
        T_base = pin.XYZQUATToSE3(s.q[:7])
        qp = lay.q(s.q)
        qp[:7] = pin.SE3ToXYZQUAT(T_base * P.inverse())
        vp = lay.v(A @ s.v)
        M = pin_mass_matrix(model, data, qp)[np.ix_(lay.perm, lay.perm)]
        c = pin.rnea(model, data, qp, vp, np.zeros(model.nv))[lay.perm]
        close(sp.mass_matrix(robot, s.q), A.T @ M @ A)
        close(sp.nonlinear_terms(robot, s.q, s.v), A.T @ c)
        a = pin.aba(model, data, qp, vp, lay.v(np.concatenate([np.zeros(6), s.tau])))[lay.perm]
        close(A @ sp.forward_dynamics(robot, s.q, s.v, s.tau), a)
        pin.framesForwardKinematics(model, data, qp)
        for name in robot.all_frames:
            fid = model.getFrameId(name, pin.BODY)
            close(sp.end_effector_pose(robot, s.q, frame=name), data.oMf[fid].homogeneous)
        fid = model.getFrameId("tool0", pin.BODY)
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, lay.perm]
        close(sp.end_effector_jacobian(robot, s.q, frame="tool0"), J @ A)


# --------------------------------------------------------------------------- mimic joints


def test_mimic_independent_is_pinocchios_default() -> None:
    """By default mimic joints are ordinary joints, as in Pinocchio's default parser."""
    robot = sp.load_urdf(GRIPPER)
    assert robot.n_joints == 8 and not robot.coupled
    report = robot.load_report
    assert report is not None
    assert {(j, m, mul, off) for j, m, mul, off, _ in report.mimic} == {
        (j, *spec) for j, spec in GRIPPER_MIMIC.items()
    }
    assert {how for *_, how in report.mimic} == {"independent"}
    compare_with_pinocchio(robot, pin_model(GRIPPER), seed=5)


def test_mimic_follow_matches_pinocchio_mimic_model() -> None:
    """mimic="follow": 5 joint coordinates (3 followers), everything as Pinocchio's mimic
    model (forward dynamics: the dense solve of Pinocchio's H and c)."""
    robot = sp.load_urdf(GRIPPER, mimic="follow")
    assert robot.coupled and robot.n_joints == 5 and robot.n_tree_joints == 8
    assert robot.coordinate_names == (
        "arm_joint_1", "arm_joint_2", "arm_joint_3", "finger_joint", "jaw_finger_joint1",
    )  # fmt: skip
    assert {m[0]: m[1:] for m in robot.mimic} == GRIPPER_MIMIC
    compare_with_pinocchio(robot, pin_model(GRIPPER, mimic=True), seed=6, aba=False)


def _gripper_coupling(robot: sp.SpatialRobot, full: sp.SpatialRobot) -> tuple[np.ndarray, ...]:
    """G (6+8, 6+5) and the offsets (8,) from GRIPPER_MIMIC, in full's joint order."""
    G = np.zeros((full.nv, robot.nv))
    G[:6, :6] = np.eye(6)
    offset = np.zeros(full.n_joints)
    for j, name in enumerate(full.joint_names):
        master, mul, off = GRIPPER_MIMIC.get(name, (name, 1.0, 0.0))
        G[6 + j, 6 + robot.coordinate_names.index(master)] = mul
        offset[j] = off
    return G, offset


def test_mimic_follow_is_the_projection_of_the_independent_model() -> None:
    """With q_full = G q + offset (G written out from the file): H = G^T H_full G,
    c = G^T c_full(G v), dv/dt solves (G^T H_full G) a = [0, tau] - G^T c_full, frames and
    J = J_full G, J*, H*, c* and the zero-momentum base velocity, momentum, CoM, energy; to
    1e-12 (the same kernels underneath). Batches equal single states bit for bit."""
    robot = sp.load_urdf(GRIPPER, mimic="follow")
    full = sp.load_urdf(GRIPPER)
    G, offset = _gripper_coupling(robot, full)
    np.testing.assert_array_equal(robot.coupling_matrix, G[6:, 6:])
    np.testing.assert_array_equal(robot.coupling_offset, offset)
    rng = np.random.default_rng(7)
    states = [random_state(rng, robot) for _ in range(N_STATES)]
    for s in states:
        qf = np.concatenate([s.q[:7], G[6:, 6:] @ s.q[7:] + offset])
        vf = G @ s.v
        H, c = sp.mass_matrix(full, qf), sp.nonlinear_terms(full, qf, vf)
        close(sp.mass_matrix(robot, s.q), G.T @ H @ G, 1e-12)
        close(sp.nonlinear_terms(robot, s.q, s.v), G.T @ c, 1e-12)
        a = np.linalg.solve(G.T @ H @ G, np.concatenate([np.zeros(6), s.tau]) - G.T @ c)
        close(sp.forward_dynamics(robot, s.q, s.v, s.tau), a, 1e-12)
        for name in ("left_inner_finger", "jaw_right_finger", "tcp"):
            close(
                sp.end_effector_pose(robot, s.q, frame=name),
                sp.end_effector_pose(full, qf, frame=name),
                1e-12,
            )
            J = sp.end_effector_jacobian(full, qf, frame=name) @ G
            close(sp.end_effector_jacobian(robot, s.q, frame=name), J, 1e-12)
        Hc = G.T @ H @ G
        X = np.linalg.solve(Hc[:6, :6], Hc[:6, 6:])
        v_b = -X @ s.v[6:]
        close(sp.zero_momentum_base_velocity(robot, s.q, s.v[6:]), v_b, 1e-12)
        J = sp.end_effector_jacobian(robot, s.q, frame="left_inner_finger")
        close(
            sp.generalized_jacobian(robot, s.q, frame="left_inner_finger"),
            J[:, 6:] - J[:, :6] @ X,
            1e-12,
        )
        close(sp.reduced_inertia(robot, s.q), Hc[6:, 6:] - Hc[:6, 6:].T @ X, 1e-12)
        c0 = G.T @ sp.nonlinear_terms(full, qf, G @ np.concatenate([v_b, s.v[6:]]))
        close(sp.reduced_nonlinear_terms(robot, s.q, s.v[6:]), c0[6:] - X.T @ c0[:6], 1e-12)
        for got, want in zip(sp.momentum(robot, s.q, s.v), sp.momentum(full, qf, vf), strict=True):
            close(got, want, 1e-12)
        close(sp.center_of_mass(robot, s.q), sp.center_of_mass(full, qf), 1e-12)
        close(sp.kinetic_energy(robot, s.q, s.v), 0.5 * s.v @ Hc @ s.v, 1e-12)
    Q, V, TAU = (np.array([getattr(s, f) for s in states]) for f in ("q", "v", "tau"))
    batch = sp.forward_dynamics(robot, Q, V, TAU)
    np.testing.assert_array_equal(batch, [sp.forward_dynamics(robot, *s) for s in states])


def _reduced_model(path: str, locked: dict[str, float]) -> Any:
    """Pinocchio's model with the named joints locked at the given positions."""
    model = pin_model(path)
    q_ref = pin.neutral(model)
    for name, value in locked.items():
        j = model.getJointId(name)
        iq = model.idx_qs[j]
        if model.nqs[j] == 2:
            q_ref[iq : iq + 2] = np.cos(value), np.sin(value)
        else:
            q_ref[iq] = value
    reduced = pin.buildReducedModel(model, [model.getJointId(n) for n in locked], q_ref)
    reduced.gravity = pin.Motion.Zero()
    return reduced


def test_mimic_lock_matches_pinocchio_reduced_model() -> None:
    """mimic="lock": each follower fixed where the master's zero puts it (its offset) and
    merged; as pinocchio.buildReducedModel with those joints locked there."""
    robot = sp.load_urdf(GRIPPER, mimic="lock")
    locked = {j: off for j, (_, _, off) in GRIPPER_MIMIC.items()}
    assert robot.n_joints == 5 and not robot.coupled
    assert robot.load_report is not None and dict(robot.load_report.locked) == locked
    compare_with_pinocchio(robot, _reduced_model(GRIPPER, locked), seed=8)


@pytest.mark.parametrize(
    "path, locks",
    [
        (ARM, {"elbow_joint": 0.7, "wrist_2_joint": -0.4}),
        (MOBILE, {"torso_lift_joint": 0.2, "head_pan_joint": 1.1, "left_wheel_joint": -2.0}),
    ],
    ids=["arm-revolute", "mobile-prismatic-continuous"],
)
def test_locked_joints_match_pinocchio_reduced_model(path: str, locks: dict[str, float]) -> None:
    """lock_joints fixes revolute, prismatic and continuous joints at the given positions and
    merges what they carry, as pinocchio.buildReducedModel."""
    robot = sp.load_urdf(path, lock_joints=locks)
    assert not set(locks) & set(robot.joint_names)
    assert robot.load_report is not None and dict(robot.load_report.locked) == locks
    compare_with_pinocchio(robot, _reduced_model(path, locks), seed=9)


def test_follow_with_a_locked_master_locks_its_followers() -> None:
    """Locking a master with mimic="follow" locks its followers at multiplier * value +
    offset (the model is Pinocchio's with all three locked there)."""
    robot = sp.load_urdf(GRIPPER, mimic="follow", lock_joints={"finger_joint": 0.3})
    assert [m[0] for m in robot.mimic] == ["jaw_finger_joint2"]
    locked = {
        "finger_joint": 0.3,
        "left_inner_finger_joint": -0.3 + 0.1,
        "right_outer_knuckle_joint": -0.3,
    }
    assert robot.load_report is not None
    assert dict(robot.load_report.locked) == pytest.approx(locked, abs=1e-15)
    independent = sp.load_urdf(GRIPPER, lock_joints=locked)
    close(sp.mass_matrix(robot, robot.neutral_configuration()),
          _gripper_jaw_projection(robot, independent), 1e-12)  # fmt: skip


def _gripper_jaw_projection(robot: sp.SpatialRobot, full: sp.SpatialRobot) -> np.ndarray:
    """G^T H G at the neutral coordinates for the one jaw follower."""
    G = np.zeros((full.nv, robot.nv))
    G[:6, :6] = np.eye(6)
    q = full.neutral_configuration()
    for j, name in enumerate(full.joint_names):
        master, mul, off = (
            GRIPPER_MIMIC.get(name, (name, 1.0, 0.0))
            if name == "jaw_finger_joint2"
            else (name, 1.0, 0.0)
        )
        G[6 + j, 6 + robot.coordinate_names.index(master)] = mul
        q[7 + j] = off
    return G.T @ sp.mass_matrix(full, q) @ G


# --------------------------------------------------------------------------- simulation


def test_follow_robot_open_loop_conserves_momentum_and_energy() -> None:
    """simulate_spatial on the follow gripper (RK4, dt = 1 ms, 1 s), through the compiled loop
    (no torque, a constant torque) and the Python loop (a torque function): tumbling freely,
    momentum within 1e-12 (measured 1.5e-13) and energy within 1e-12 J (1.8e-14; the
    coupling forces do no work); under joint torques of up to 5 mN m, momentum within 1e-12
    (measured 1.9e-15 and 1.6e-14) and the CoM within 1e-12 m."""
    robot = sp.load_urdf(GRIPPER, mimic="follow")
    s = random_state(np.random.default_rng(10), robot)
    free = sp.simulate_plant(robot, None, q0=s.q, qd0=0.3 * s.v, t_final=1.0)
    assert free.success, free.message
    assert free.momentum_drift < 1e-12 and free.energy_drift < 1e-12
    tau = 1e-3 * s.tau
    for torque in (tau, lambda t, q, v: np.sin(t) * tau):
        run = sp.simulate_plant(robot, torque, q0=s.q, qd_m0=0.3 * s.v[6:], t_final=1.0)
        assert run.success, run.message
        assert run.momentum_drift < 1e-12 and run.com_drift < 1e-12


def _gripper_scenario(controller: Controller, t_final: float) -> sr.Scenario:
    robot = sp.load_urdf(GRIPPER, mimic="follow", tool="left_inner_finger")
    q0 = robot.neutral_configuration()
    q0[7:] = (0.3, 0.6, -0.9, 0.4, 0.02)
    probe = sr.Circle3D(centre=(0.0, 0.0, 0.0), radius=0.05, normal=(1.0, 0.5, 0.5))
    x0 = sp.end_effector(robot, q0)
    centre = x0 - (0.05 - 0.01) * probe.in_plane_axes[0]
    return sr.Scenario(
        robot=robot,
        true_robot=sr.true_robot(robot, "ideal"),
        controller=controller,
        reference=sr.Circle3D(centre=tuple(centre), radius=0.05, normal=(1.0, 0.5, 0.5)),
        initial_condition=sr.InitialCondition(q0=tuple(q0)),
        t_final=t_final,
    )


def test_follow_robot_runs_in_the_closed_loop() -> None:
    """A follow robot in the closed loop, tracking the finger (moved by a master and its
    follower): the loop's nominal J0 is the public J* (to 1e-12); with the ideal model and
    computed torque the tracking error decays to round-off (< 1e-9 m after 3 s, from 1 cm),
    and momentum stays below 1e-9."""
    s = _gripper_scenario(sr.ComputedTorque(), 4.0)
    q = np.array(s.initial_condition.q0)
    J0 = engine.task_jacobian(s, q)[1]
    close(J0, sp.generalized_jacobian(s.robot, q, position_only=True), 1e-12)
    r = sr.simulate(s)
    assert r.ok, r.message
    e = np.linalg.norm(r.z1, axis=1)
    assert e[0] == pytest.approx(0.01, rel=1e-9)
    assert e[r.t >= 3.0].max() < 1e-9
    assert r.metrics["momentum_drift"] < 1e-9
