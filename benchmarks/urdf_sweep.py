"""Load URDFs as shipped with spacerobot and with Pinocchio, and compare the dynamics.

For every ``.urdf`` file under the given paths: ``spacerobot.spatial.load_urdf(path)`` next to
``pinocchio.buildModelFromUrdf(path, JointModelFreeFlyer())`` (no gravity), and, for files
with mimic joints, ``load_urdf(path, mimic="follow")`` next to Pinocchio's mimic model
(``mimic=True``; its forward dynamics by a dense solve, as its ABA has no mimic joints). At
seeded random states: the mass matrix, bias, forward dynamics, every frame's world placement
and local-world-aligned Jacobian, momentum and CoM. Prints one line per file: the number of
joint coordinates, the largest error relative to the largest entry (floored at 1), or why
either loader refused the file; exits 1 if any comparison exceeds 1e-9.

    python benchmarks/urdf_sweep.py DIR_OR_FILE [...]

Files that Pinocchio refuses are listed and skipped (urdfdom's own rules, e.g. revolute joints
without limits).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

import spacerobot as sp

TOL = 1e-9


def _layout(robot: sp.SpatialRobot, model: Any) -> tuple[np.ndarray, list[int]]:
    ids = [int(model.getJointId(name)) for name in robot.coordinate_names]
    perm = np.concatenate([np.arange(6), [model.idx_vs[j] for j in ids]]).astype(int)
    return perm, ids


def _pin_q(pin: Any, model: Any, ids: list[int], q: np.ndarray) -> np.ndarray:
    qp = pin.neutral(model)
    qp[:7] = q[:7]
    for k, j in enumerate(ids):
        iq = model.idx_qs[j]
        if model.nqs[j] == 2:
            qp[iq : iq + 2] = np.cos(q[7 + k]), np.sin(q[7 + k])
        else:
            qp[iq] = q[7 + k]
    return qp


def _error(actual: Any, expected: Any) -> float:
    expected = np.asarray(expected)
    scale = max(1.0, float(np.abs(expected).max(initial=0.0)))
    return float(np.abs(np.asarray(actual) - expected).max(initial=0.0)) / scale


def compare(robot: sp.SpatialRobot, model: Any, mimic: bool, seed: int = 0) -> float:
    """The largest relative error over two random states."""
    import pinocchio as pin

    perm, ids = _layout(robot, model)
    data = model.createData()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(2):
        quat = rng.standard_normal(4)
        q = np.concatenate(
            [rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(-1, 1, robot.n_joints)]
        )
        v, tau = rng.uniform(-1, 1, robot.nv), rng.uniform(-1, 1, robot.n_joints)
        qp = _pin_q(pin, model, ids, q)
        vp = np.zeros(model.nv)
        vp[perm] = v
        M = pin.crba(model, data, qp).copy()
        M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(perm, perm)]
        c = pin.rnea(model, data, qp, vp, np.zeros(model.nv))[perm]
        gen = np.concatenate([np.zeros(6), tau])
        if mimic:
            a = np.linalg.solve(M, gen - c)
        else:
            tp = np.zeros(model.nv)
            tp[perm] = gen
            a = pin.aba(model, data, qp, vp, tp)[perm]
        errs = [
            _error(sp.mass_matrix(robot, q), M),
            _error(sp.nonlinear_terms(robot, q, v), c),
            _error(sp.forward_dynamics(robot, q, v, tau), a),
        ]
        pin.framesForwardKinematics(model, data, qp)
        for name in robot.all_frames:
            fid = model.getFrameId(name, pin.BODY)
            errs.append(
                _error(sp.end_effector_pose(robot, q, frame=name), data.oMf[fid].homogeneous)
            )
            J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, perm]
            errs.append(_error(sp.end_effector_jacobian(robot, q, frame=name), J))
        h = pin.computeCentroidalMomentum(model, data, qp, vp)
        r_G = pin.centerOfMass(model, data, qp)
        P, L = sp.momentum(robot, q, v)
        errs += [_error(P, h.linear), _error(L, h.angular + np.cross(r_G, h.linear))]
        errs.append(_error(sp.center_of_mass(robot, q), r_G))
        worst = max(worst, *errs)
    return worst


@contextlib.contextmanager
def _quiet() -> Any:
    """Silence urdfdom's messages on the C-level stderr."""
    saved = os.dup(2)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def sweep_one(path: Path) -> tuple[str, bool]:
    """One report line, and whether it is a failed comparison."""
    import pinocchio as pin

    try:
        with _quiet():
            model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    except (ValueError, RuntimeError) as exc:
        return f"{path}: skipped, Pinocchio refuses it ({str(exc).splitlines()[0]})", False
    model.gravity = pin.Motion.Zero()
    try:
        robot = sp.load_urdf(path)
    except ValueError as exc:
        return f"{path}: refused: {exc}", False
    err = compare(robot, model, False)
    line, bad = f"{path}: n = {robot.n_joints}, max error {err:.1e}", err > TOL
    report = robot.load_report
    if report is not None and report.mimic:
        try:
            follow = sp.load_urdf(path, mimic="follow")
        except ValueError as exc:
            return f"{line}; mimic follow refused: {exc}", bad
        try:
            with _quiet():
                mimic_model = pin.buildModelFromUrdf(
                    str(path), pin.JointModelFreeFlyer(), mimic=True
                )
        except (ValueError, RuntimeError) as exc:
            return f"{line}; mimic follow: Pinocchio refuses it ({exc})", bad
        mimic_model.gravity = pin.Motion.Zero()
        err_f = compare(follow, mimic_model, True)
        line += f"; mimic follow: n = {follow.n_joints}, max error {err_f:.1e}"
        bad = bad or err_f > TOL
    return line, bad


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", help="URDF files or folders searched for *.urdf")
    args = parser.parse_args()
    files = sorted(
        f for p in map(Path, args.paths) for f in ([p] if p.is_file() else p.rglob("*.urdf"))
    )
    failed = 0
    for f in files:
        line, bad = sweep_one(f)
        failed += bad
        print(line, flush=True)
    print(f"{len(files)} files, {failed} comparisons above {TOL:g}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
