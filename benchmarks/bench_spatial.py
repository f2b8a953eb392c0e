"""Spatial forward-dynamics throughput: spacerobot's compiled ABA against Pinocchio's ABA.

Run ``python benchmarks/bench_spatial.py`` (options: ``--help``). Loads the shipped
``satellite_7dof`` URDF twice, with :func:`spacerobot.spatial.load_urdf` and with
``pinocchio.buildModelFromUrdf(path, JointModelFreeFlyer())`` (zero gravity; the two share the
q and v layout for this chain), checks once that both give the same accelerations to 1e-10
(relative), then reports evaluations per second (median over interleaved repeats, after a
warm-up that includes numba compilation) for

* spacerobot, one state per call of the public ``forward_dynamics`` from a Python loop;
* spacerobot, one call of ``forward_dynamics`` on N states, q of shape (N, 14), one thread;
* ``pinocchio.aba``, one state per call from a Python loop (the same states);
* ``pinocchio.abaInParallel`` on the same N states with one thread (Pinocchio's own batched
  C++ loop, the like-for-like comparison for the batched path);
* for context, a whole 10-s ``simulate_plant`` run under constant torque (compiled RK4,
  4 evaluations per step, invariants included), per evaluation;
* the closed loop with an actuated base against the same run free-floating (issue 18: three
  reaction wheels cost at most 1.3x): satellite_7dof's circle with CNN-L2 for ``--loop``
  seconds, free-floating, with three wheels and an attitude hold (the hold's coordinated law
  adds a mass matrix, a bias and a solve per stage), and with three idle wheels (the wheel
  states and their torque on the base only).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import spacerobot as sp
from _common import machine, median_rates

Array = np.ndarray


def models(name: str) -> tuple[sp.SpatialRobot, pin.Model, pin.Data]:
    """Our robot and Pinocchio's model of the same URDF; the layouts must coincide."""
    path = sp.model_path(name)
    robot = sp.load_urdf(path)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    model.gravity = pin.Motion.Zero()
    if (model.nq, model.nv) != (robot.nq, robot.nv) or list(model.names)[2:] != list(
        robot.joint_names
    ):
        raise RuntimeError(f"{name}: Pinocchio's q/v layout differs; this script needs a chain")
    return robot, model, model.createData()


def random_states(robot: sp.SpatialRobot, count: int, seed: int) -> tuple[Array, Array, Array]:
    """Seeded states: q (count, 7+n) with unit quaternions, v (count, 6+n), tau (count, n)."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=(count, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    joints = rng.uniform(-np.pi, np.pi, size=(count, robot.n_joints))
    q = np.hstack([rng.normal(size=(count, 3)), quat, joints])
    return q, rng.normal(size=(count, robot.nv)), rng.normal(size=(count, robot.n_joints))


def full_torque(tau: Array) -> Array:
    """Generalized forces [0 (6), tau] for Pinocchio."""
    return np.hstack([np.zeros((tau.shape[0], 6)), tau])


def check_against_pinocchio(robot: sp.SpatialRobot, model: pin.Model, data: pin.Data) -> float:
    """Max relative |a_ours - a_aba| over 1000 random states; raises if above 1e-10."""
    q, v, tau = random_states(robot, 1000, seed=1)
    ours = sp.forward_dynamics(robot, q, v, tau)
    theirs = np.array([pin.aba(model, data, *s) for s in zip(q, v, full_torque(tau), strict=True)])
    scale = np.maximum(1.0, np.abs(theirs).max(axis=1, keepdims=True))
    err = float((np.abs(ours - theirs) / scale).max())
    if not err <= 1e-10:
        raise RuntimeError(f"Pinocchio's ABA differs from forward_dynamics by {err:.3g}")
    return err


def single_run(robot: sp.SpatialRobot, count: int) -> Callable[[], None]:
    """count calls of ``forward_dynamics``, one state each, from a Python loop."""
    states = list(zip(*random_states(robot, count, seed=2), strict=True))
    fd = sp.forward_dynamics

    def run() -> None:
        for q, v, tau in states:
            fd(robot, q, v, tau)

    return run


def batch_run(robot: sp.SpatialRobot, count: int) -> Callable[[], object]:
    """One call of ``forward_dynamics`` on count states."""
    q, v, tau = random_states(robot, count, seed=3)
    return lambda: sp.forward_dynamics(robot, q, v, tau)


def pinocchio_run(
    robot: sp.SpatialRobot, model: pin.Model, data: pin.Data, count: int
) -> Callable[[], None]:
    """count calls of ``pinocchio.aba`` (the same states as single_run) from a Python loop."""
    q, v, tau = random_states(robot, count, seed=2)
    states = list(zip(q, v, full_torque(tau), strict=True))
    aba = pin.aba

    def run() -> None:
        for qi, vi, ti in states:
            aba(model, data, qi, vi, ti)

    return run


def pinocchio_batch_run(
    robot: sp.SpatialRobot, model: pin.Model, count: int, threads: int
) -> Callable[[], None]:
    """One ``pinocchio.abaInParallel`` call on the batched states (columns), ``threads``."""
    q, v, tau = random_states(robot, count, seed=3)
    Q, V, T = (np.asfortranarray(x.T) for x in (q, v, full_torque(tau)))
    A = np.asfortranarray(np.zeros_like(V))
    pool = pin.ModelPool(model, threads)
    return lambda: pin.abaInParallel(threads, pool, Q, V, T, A)


def simulation_run(robot: sp.SpatialRobot) -> Callable[[], object]:
    """A 10-s simulate_plant run under constant torque: 10,000 RK4 steps, 40,000 ABA calls."""
    q0 = robot.neutral_configuration()
    q0[7:] = np.linspace(-0.5, 0.5, robot.n_joints)
    tau = np.full(robot.n_joints, 0.1)
    return lambda: sp.simulate_plant(
        robot, tau, q0=q0, qd_m0=np.full(robot.n_joints, 0.2), t_final=10.0
    )


def loop_runs(seconds: float) -> dict[str, Callable[[], object]]:
    """satellite_7dof's circle for ``seconds``: free-floating, wheels holding the attitude,
    idle wheels (one run each per call)."""
    import dataclasses

    s = dataclasses.replace(sp.circle_scenario("satellite_7dof"), t_final=seconds)
    wheels = sp.ReactionWheels(
        axes=[[1, 0, 0], [0, 1, 0], [0, 0, 1]], inertia=0.5, max_torque=60.0, max_speed=300.0
    )
    held = dataclasses.replace(s, base_actuation=wheels, base_controller=sp.AttitudeHold())
    idle = dataclasses.replace(s, base_actuation=wheels)
    return {
        "loop_free": lambda: sp.simulate(s),
        "loop_wheels": lambda: sp.simulate(held),
        "loop_idle": lambda: sp.simulate(idle),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--single", type=int, default=10_000, help="states per single loop")
    parser.add_argument("--batch", type=int, default=10_000, help="states per batched call")
    parser.add_argument("--repeats", type=int, default=9, help="timed repeats (median)")
    parser.add_argument("--loop", type=float, default=2.0, help="closed-loop run length, s")
    args = parser.parse_args()
    robot, model, data = models("satellite_7dof")
    print("machine:", machine(("pinocchio", pin.__version__), load=True))
    err = check_against_pinocchio(robot, model, data)
    print(f"check: max relative |a - pinocchio.aba| over 1000 random states = {err:.2e} (<= 1e-10)")
    steps = round(args.loop / 1e-3)
    rates = median_rates(
        {
            **{key: (fn, steps) for key, fn in loop_runs(args.loop).items()},
            "single": (single_run(robot, args.single), args.single),
            "batch": (batch_run(robot, args.batch), args.batch),
            "pinocchio": (pinocchio_run(robot, model, data, args.single), args.single),
            "pinocchio_batch": (pinocchio_batch_run(robot, model, args.batch, 1), args.batch),
            "simulation": (simulation_run(robot), 40_000),
        },
        args.repeats,
    )
    pinoc = rates["pinocchio"]
    rows = [
        ("spacerobot forward_dynamics, single-state (Python loop)", "single"),
        (f"spacerobot forward_dynamics, batched N = {args.batch}", "batch"),
        ("pinocchio.aba, single-state (Python loop)", "pinocchio"),
        (f"pinocchio.abaInParallel, 1 thread, N = {args.batch}", "pinocchio_batch"),
        ("simulate_plant, 10 s RK4 + invariants (per evaluation)", "simulation"),
    ]
    print(f"median of {args.repeats} interleaved repeats (satellite_7dof, n = 7, nv = 13)")
    print(f"  {'path':58s} {'evals/s':>12s} {'per state':>11s} {'vs pin.aba':>10s}")
    for label, key in rows:
        rate = rates[key]
        print(f"  {label:58s} {rate:12,.0f} {1e6 / rate:8.3f} us {rate / pinoc:10.2f}")
    free = rates["loop_free"]
    print(f"closed loop, satellite_7dof circle with CNN-L2, {args.loop:g} s at dt = 1 ms "
          f"(median of {args.repeats})")  # fmt: skip
    print(f"  {'base':58s} {'steps/s':>12s} {'per step':>11s} {'cost':>10s}")
    for label, key in (
        ("free-floating", "loop_free"),
        ("3 reaction wheels + attitude hold", "loop_wheels"),
        ("3 idle reaction wheels (no controller)", "loop_idle"),
    ):
        rate = rates[key]
        print(f"  {label:58s} {rate:12,.0f} {1e6 / rate:8.1f} us {free / rate:9.2f}x")


if __name__ == "__main__":
    main()
