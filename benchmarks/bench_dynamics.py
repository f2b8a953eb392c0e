"""Forward-dynamics throughput: spacerobot's compiled kernels against Pinocchio's ABA.

Run ``python benchmarks/bench_dynamics.py`` (options: ``--help``). Prints the machine, checks
once that Pinocchio's model gives our accelerations to 1e-10, then reports evaluations per
second (median over repeats, after a warm-up that includes numba compilation) for

* spacerobot, one state per call of the public ``forward_dynamics`` from a Python loop;
* spacerobot, one call of ``forward_dynamics`` on a batch of N states, q of shape (N, 5);
* Pinocchio ``aba`` on an equivalent model (PX, PY, RZ root joints + 2 RZ joints), one state
  per call from a Python loop;
* for context, a whole 10-s ``simulate_plant`` run under constant torque (the compiled RK4
  loop, 4 evaluations per step, plus the invariants afterwards), per evaluation.

Targets (design): single-state >= Pinocchio's rate; batched >= 10x Pinocchio's per-state rate.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import spacerobot as sr
from _common import machine, median_rates
from spacerobot.planar.model import PlanarRobot

Array = np.ndarray


def pinocchio_model(robot: PlanarRobot) -> tuple[pin.Model, pin.Data]:
    """The planar robot as a Pinocchio model: PX, PY, RZ base joints and n RZ joints.

    The base CoM is the RZ joint's origin; joint 1 sits at ``(b0, 0)`` in the base frame,
    joint i+1 at ``(L_i, 0)`` in link i's frame, link i's CoM at ``(a_i, 0)``. The planar
    motion sees only the masses, the levers and the z inertias; x and y inertias are set
    equal to z to make each 3-D inertia valid. No gravity.
    """
    if robot.mount_angle != 0.0:
        raise ValueError("mount_angle: the Pinocchio model assumes 0")
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    identity = pin.SE3.Identity()
    jx = model.addJoint(0, pin.JointModelPX(), identity, "base_x")
    jy = model.addJoint(jx, pin.JointModelPY(), identity, "base_y")
    parent = model.addJoint(jy, pin.JointModelRZ(), identity, "base_theta")
    model.appendBodyToJoint(parent, _inertia(robot.base_mass, 0.0, robot.base_inertia), identity)
    offset = robot.b0
    bodies = zip(robot.link_masses, robot.link_inertias, robot.a, robot.link_lengths, strict=True)
    for i, (m, inertia, a, length) in enumerate(bodies, start=1):
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"q{i}")
        model.appendBodyToJoint(parent, _inertia(m, a, inertia), identity)
        offset = length
    return model, model.createData()


def _inertia(mass: float, lever_x: float, izz: float) -> pin.Inertia:
    return pin.Inertia(mass, np.array([lever_x, 0.0, 0.0]), np.diag([izz, izz, izz]))


def random_states(robot: PlanarRobot, count: int, seed: int) -> tuple[Array, Array, Array]:
    """Seeded states: q (count, 3+n), qd (count, 3+n), tau (count, n)."""
    rng = np.random.default_rng(seed)
    d, n = robot.n_coordinates, robot.n_joints
    q = np.hstack([rng.normal(size=(count, 2)), rng.uniform(-np.pi, np.pi, size=(count, d - 2))])
    return q, rng.normal(size=(count, d)), rng.normal(size=(count, n))


def check_against_pinocchio(robot: PlanarRobot, model: pin.Model, data: pin.Data) -> float:
    """Max |qdd_ours - qdd_aba| over 1000 random states; raises if above 1e-10."""
    q, qd, tau = random_states(robot, 1000, seed=1)
    ours = sr.forward_dynamics(robot, q, qd, tau)
    full = np.hstack([np.zeros((len(q), 3)), tau])
    theirs = np.array([pin.aba(model, data, *args) for args in zip(q, qd, full, strict=True)])
    err = float(np.abs(ours - theirs).max())
    if not err <= 1e-10:
        raise RuntimeError(f"Pinocchio's ABA differs from forward_dynamics by {err:.3g}")
    return err


def single_run(robot: PlanarRobot, count: int) -> Callable[[], None]:
    """count calls of ``forward_dynamics``, one state each, from a Python loop."""
    states = list(zip(*random_states(robot, count, seed=2), strict=True))
    fd = sr.forward_dynamics

    def run() -> None:
        for q, qd, tau in states:
            fd(robot, q, qd, tau)

    return run


def batch_run(robot: PlanarRobot, count: int) -> Callable[[], object]:
    """One call of ``forward_dynamics`` on count states."""
    q, qd, tau = random_states(robot, count, seed=3)
    return lambda: sr.forward_dynamics(robot, q, qd, tau)


def pinocchio_run(
    robot: PlanarRobot, model: pin.Model, data: pin.Data, count: int
) -> Callable[[], None]:
    """count calls of ``pinocchio.aba`` (the same states as single_run) from a Python loop."""
    q, qd, tau = random_states(robot, count, seed=2)
    full = np.hstack([np.zeros((count, 3)), tau])
    states = list(zip(q, qd, full, strict=True))
    aba = pin.aba

    def run() -> None:
        for qi, vi, ti in states:
            aba(model, data, qi, vi, ti)

    return run


def plant_run(robot: PlanarRobot) -> Callable[[], object]:
    """A 10-s simulate_plant run under constant torque: 10,000 RK4 steps, 40,000 evaluations."""
    q0 = np.array([0.0, 0.0, 0.0, np.pi / 4, 2 * np.pi / 3])
    tau = np.array([0.3, -0.2])
    return lambda: sr.simulate_plant(robot, tau, q0=q0, qd_m0=[0.4, -0.6], t_final=10.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--single", type=int, default=20_000, help="states per single loop")
    parser.add_argument("--batch", type=int, default=10_000, help="states per batched call")
    parser.add_argument("--repeats", type=int, default=9, help="timed repeats (median)")
    args = parser.parse_args()
    robot = sr.paper2015()
    model, data = pinocchio_model(robot)
    print("machine:", machine(("pinocchio", pin.__version__)))
    err = check_against_pinocchio(robot, model, data)
    print(f"check: max |qdd - pinocchio.aba| over 1000 random states = {err:.2e} (<= 1e-10)")
    rates = median_rates(
        {
            "single": (single_run(robot, args.single), args.single),
            "batch": (batch_run(robot, args.batch), args.batch),
            "pinocchio": (pinocchio_run(robot, model, data, args.single), args.single),
            "plant": (plant_run(robot), 40_000),
        },
        args.repeats,
    )
    single, batch, pinoc, plant = (rates[k] for k in ("single", "batch", "pinocchio", "plant"))
    print(
        f"median of {args.repeats} interleaved repeats, evaluations per second (paper2015, n = 2)"
    )
    print(f"  spacerobot single-state (Python loop) : {single:12,.0f}  ({1e6 / single:.2f} us)")
    print(
        f"  spacerobot batched, N = {args.batch:<6}      : {batch:12,.0f}  ({1e9 / batch:.0f} ns)"
    )
    print(f"  pinocchio.aba (Python loop)           : {pinoc:12,.0f}  ({1e6 / pinoc:.2f} us)")
    print(f"  simulate_plant, RK4 + invariants      : {plant:12,.0f}  ({1e9 / plant:.0f} ns)")
    print(f"ratio single / pinocchio  : {single / pinoc:6.2f}  (target >= 1)")
    print(f"ratio batched / pinocchio : {batch / pinoc:6.2f}  (target >= 10)")


if __name__ == "__main__":
    main()
