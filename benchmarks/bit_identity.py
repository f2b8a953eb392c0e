"""Bit-identity reference of the closed loops and the dynamics functions.

Runs a fixed list of closed-loop scenarios (planar and spatial; every controller, the command
filter, both input maps, torque limits, faults, uncertain plants, decimated logs, n = 2..4) and
the public dynamics functions on random states, and either saves every resulting array
(``--save FILE``) or compares them, bit for bit, with a saved file (``--check FILE``).

Use it around a refactor that must not change a number: save before, check after, on the same
machine. Prints the number of arrays and the largest deviation; exits 1 on any difference.

    python benchmarks/bit_identity.py --save /tmp/ref.npz
    python benchmarks/bit_identity.py --check /tmp/ref.npz
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

import spacerobot as sr

replace = dataclasses.replace
Arrays = dict[str, np.ndarray]


def _planar_scenarios() -> Iterator[tuple[str, Any]]:
    c1 = sr.paper_scenario("C1")
    short = sr.paper_scenario("C1", t_final=5.0)
    yield "C1", c1
    yield "C2_rest", sr.paper_scenario("C2", initial_condition="rest", t_final=5.0)
    yield "C1_pd", replace(short, controller=sr.TaskSpacePD())
    yield "C1_ct", replace(short, controller=sr.ComputedTorque())
    yield "C1_filter", replace(short, controller=sr.CNNL2Controller(derivative="filter"))
    yield (
        "C1_velocity_map",
        replace(
            short,
            controller=sr.CNNL2Controller(
                input_map=sr.InputMap(kind="velocity"), derivative="filter"
            ),
        ),
    )
    yield "C1_backstepping", sr.paper_scenario("C1", networks=False, t_final=5.0)
    yield "C1_saturate", replace(short, torque_limit=10.0)
    yield "C1_abort", replace(short, torque_limit=5.0, torque_limit_mode="abort")
    yield (
        "C1_fault",
        replace(short, faults=(sr.ActuatorFault(joint=0, start=2.0, effectiveness=0.5, bias=0.1),)),
    )
    yield "C4_pert30", sr.paper_scenario("C4", uncertainty="pert30", t_final=5.0)
    yield "C1_no_theta", replace(short, log_theta=False, log_every=7)
    for n in (3, 4):
        robot = sr.planar_robot(
            40.0, 6.667, 0.5, [3.0] + [4.0 / (n - 1)] * (n - 1),
            [0.25] + [0.333 / (n - 1)] * (n - 1), [0.5] + [0.5 / (n - 1)] * (n - 1),
            [0.5] + [0.5 / (n - 1)] * (n - 1),
        )  # fmt: skip
        q0 = (0.0, 0.0, 0.0, np.pi / 4, 2 * np.pi / 3) + (0.3,) * (n - 2)
        base = sr.Scenario(
            robot=robot,
            true_robot=sr.true_robot(robot, "paper"),
            controller=sr.CNNL2Controller(),
            reference=sr.Circle.paper(robot, q0),
            disturbance=sr.PaperDisturbance(components=(0, 1) + (-1,) * (n - 2)),
            initial_condition=sr.InitialCondition(q0=q0),
            t_final=3.0,
            name=f"n{n}",
        )
        yield f"n{n}_cnn", base
        yield f"n{n}_ct", replace(base, controller=sr.ComputedTorque())
        yield f"n{n}_filter", replace(base, controller=sr.CNNL2Controller(derivative="filter"))


def _spatial_scenarios() -> Iterator[tuple[str, Any]]:
    yield "sat7_cnn", sr.circle_scenario("satellite_7dof", t_final=2.0)
    yield "sat7_pd", sr.circle_scenario("satellite_7dof", sr.TaskSpacePD(), t_final=2.0)
    yield "sat7_ct", sr.circle_scenario("satellite_7dof", sr.ComputedTorque(), t_final=2.0)
    yield (
        "sat7_filter_pose",
        sr.circle_scenario(
            "satellite_7dof", sr.CNNL2Controller(derivative="filter"), task="pose", t_final=1.0
        ),
    )
    yield (
        "sat7_pert30_limit",
        sr.circle_scenario("satellite_7dof", uncertainty="pert30", torque_limit=20.0, t_final=1.0),
    )
    yield "two_arms", sr.circle_scenario("satellite_two_arms", t_final=1.0)


def _closed_loops(out: Arrays) -> None:
    for label, scenario in (*_planar_scenarios(), *_spatial_scenarios()):
        r = sr.simulate(scenario)
        for key, value in r.data.items():
            out[f"{label}/data/{key}"] = np.asarray(value)
        out[f"{label}/final_state"] = np.asarray(r.final_state)
        out[f"{label}/status"] = np.array(r.status)
        for key, value in sorted(r.metrics.items()):
            if isinstance(value, int | float) and not isinstance(value, bool):
                out[f"{label}/metrics/{key}"] = np.array(float(value))


def _dynamics_calls(robot: Any) -> dict[str, Callable[..., Any]]:
    """The public planar dynamics functions of robot, each as f(q, qd, tau)."""
    return {
        "end_effector": lambda q, qd, tau: sr.end_effector(robot, q),
        "end_effector_jacobian": lambda q, qd, tau: sr.end_effector_jacobian(robot, q),
        "mass_matrix": lambda q, qd, tau: sr.mass_matrix(robot, q),
        "nonlinear_terms": lambda q, qd, tau: sr.nonlinear_terms(robot, q, qd),
        "forward_dynamics": lambda q, qd, tau: sr.forward_dynamics(robot, q, qd, tau),
        "generalized_jacobian": lambda q, qd, tau: sr.generalized_jacobian(robot, q),
        "reduced_inertia": lambda q, qd, tau: sr.reduced_inertia(robot, q),
        "reduced_nonlinear_terms": lambda q, qd, tau: sr.reduced_nonlinear_terms(
            robot, q, qd[..., 3:]
        ),
        "zero_momentum_base_velocity": lambda q, qd, tau: sr.zero_momentum_base_velocity(
            robot, q, qd[..., 3:]
        ),
        "momentum": lambda q, qd, tau: _stacked(sr.momentum(robot, q, qd)),
        "center_of_mass": lambda q, qd, tau: sr.center_of_mass(robot, q),
        "kinetic_energy": lambda q, qd, tau: sr.kinetic_energy(robot, q, qd),
    }


def _planar_dynamics(out: Arrays) -> None:
    rng = np.random.default_rng(7)
    for n in range(1, 7):
        robot = sr.planar_robot(
            40.0, 6.0, 0.5, rng.uniform(1, 4, n), rng.uniform(0.1, 0.5, n),
            rng.uniform(0.2, 0.6, n), rng.uniform(0.2, 0.6, n), mount_angle=0.1,
        )  # fmt: skip
        Q = rng.normal(size=(50, 3 + n))
        QD = rng.normal(size=(50, 3 + n))
        TAU = rng.normal(size=(50, n))
        calls = _dynamics_calls(robot)
        for name, f in calls.items():
            out[f"planar/n{n}/{name}/batch"] = np.asarray(f(Q, QD, TAU))
            out[f"planar/n{n}/{name}/single"] = np.stack(
                [np.asarray(f(Q[k], QD[k], TAU[k])) for k in range(5)]
            )


def _stacked(momentum: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """(P, L) as one array [Px, Py, L] per state."""
    P, L = momentum
    return np.concatenate([P, np.asarray(L)[..., None]], axis=-1)


# The frames of the end-effector functions: the loader's first end-effector when the reference
# was saved (now the two-arm robot's first is left_tool, the leaf behind the most joints).
_FRAMES = {"sat7": "tool", "two_arms": "boom_tip"}


def _spatial_dynamics(out: Arrays) -> None:
    rng = np.random.default_rng(11)
    for label, robot in (("sat7", sr.load_urdf(sr.model_path("satellite_7dof"))),
                         ("two_arms", sr.load_urdf(sr.model_path("satellite_two_arms")))):  # fmt: skip
        n, frame = robot.n_joints, _FRAMES[label]
        Q = np.tile(robot.neutral_configuration(), (20, 1))
        Q[:, :3] = rng.normal(size=(20, 3))
        quat = rng.normal(size=(20, 4))
        Q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        Q[:, 7:] = rng.uniform(-1.5, 1.5, size=(20, n))
        V = rng.normal(size=(20, 6 + n))
        TAU = rng.normal(size=(20, n))
        values = {
            "mass_matrix": sr.mass_matrix(robot, Q),
            "nonlinear_terms": sr.nonlinear_terms(robot, Q, V),
            "forward_dynamics": sr.forward_dynamics(robot, Q, V, TAU),
            "end_effector_pose": sr.end_effector_pose(robot, Q, frame=frame),
            "end_effector": sr.end_effector(robot, Q, frame=frame),
            "end_effector_jacobian": sr.end_effector_jacobian(robot, Q, frame=frame),
            "generalized_jacobian": sr.generalized_jacobian(robot, Q, frame=frame),
            "reduced_inertia": sr.reduced_inertia(robot, Q),
            "reduced_nonlinear_terms": sr.reduced_nonlinear_terms(robot, Q, V[:, 6:]),
            "zero_momentum_base_velocity": sr.zero_momentum_base_velocity(robot, Q, V[:, 6:]),
            "momentum": np.concatenate(sr.momentum(robot, Q, V), axis=-1),
            "center_of_mass": sr.center_of_mass(robot, Q),
            "kinetic_energy": sr.kinetic_energy(robot, Q, V),
            "configuration_derivative": sr.configuration_derivative(robot, Q, V),
        }
        for name, value in values.items():
            out[f"spatial/{label}/{name}"] = np.asarray(value)


def _plants(out: Arrays) -> None:
    planar = sr.simulate_plant(
        sr.paper2015(), lambda t, q, qd: np.array([np.sin(t), np.cos(2 * t)]),
        q0=np.array([0.0, 0.0, 0.0, 0.7, 2.0]), qd_m0=np.array([0.1, -0.2]), t_final=2.0,
    )  # fmt: skip
    for f in dataclasses.fields(planar):
        value = getattr(planar, f.name)
        if isinstance(value, np.ndarray):
            out[f"plant/planar/{f.name}"] = value
    robot = sr.load_urdf(sr.model_path("satellite_7dof"))
    spatial = sr.simulate_plant(robot, np.full(robot.n_joints, 0.1),
                                q0=robot.neutral_configuration(), t_final=1.0)  # fmt: skip
    for f in dataclasses.fields(spatial):
        value = getattr(spatial, f.name)
        if isinstance(value, np.ndarray):
            out[f"plant/spatial/{f.name}"] = value
    out["plant/spatial/center_of_mass_velocity"] = np.asarray(spatial.center_of_mass_velocity)


def collect() -> Arrays:
    """Every reference array, by name."""
    out: Arrays = {}
    with np.errstate(all="ignore"):
        _closed_loops(out)
        _planar_dynamics(out)
        _spatial_dynamics(out)
        _plants(out)
    return out


#: Series renamed since a reference may have been saved: old name -> new name.
RENAMED = {"/data/x_d": "/data/xd", "plant/spatial/v": "plant/spatial/qd"}


def _renamed(key: str) -> str:
    for old, new in RENAMED.items():
        if key.endswith(old):
            return key[: -len(old)] + new
    return key


def compare(saved: Arrays, now: Arrays) -> tuple[list[str], float, list[str]]:
    """Names that differ (missing, shape, or any bit), the largest absolute deviation, and the
    names that are new (not in the saved reference: reported, not a difference)."""
    saved = {_renamed(k): v for k, v in saved.items()}
    bad: list[str] = []
    worst = 0.0
    new = sorted(set(now) - set(saved))
    for key in sorted(saved):
        if key not in now:
            bad.append(f"{key}: missing")
            continue
        a, b = saved[key], now[key]
        if a.shape != b.shape or a.dtype != b.dtype:
            bad.append(f"{key}: shape/dtype {a.shape} {a.dtype} vs {b.shape} {b.dtype}")
            continue
        if a.dtype.kind in "fc":
            same = np.array_equal(
                np.ascontiguousarray(a).reshape(-1).view(np.uint8),
                np.ascontiguousarray(b).reshape(-1).view(np.uint8),
            )
            if not same:
                worst = max(worst, float(np.nanmax(np.abs(a - b))))
        else:
            same = bool(np.array_equal(a, b))
        if not same:
            bad.append(key)
    return bad, worst, new


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", help="write the reference arrays to this .npz file")
    group.add_argument("--check", help="compare with this saved .npz file")
    args = parser.parse_args()
    now = collect()
    if args.save:
        np.savez_compressed(args.save, **now)
        print(f"saved {len(now)} arrays to {args.save}")
        return 0
    with np.load(args.check) as f:
        saved = {k: f[k] for k in f.files}
    bad, worst, new = compare(saved, now)
    print(f"{len(now)} arrays, {len(saved)} saved: {len(bad)} differ; largest deviation {worst:g}")
    for line in bad[:40]:
        print(f"  {line}")
    if new:
        print(f"{len(new)} new arrays (not in the reference): {', '.join(new[:12])} ...")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
