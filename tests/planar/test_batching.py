"""Batching contract of the public dynamics functions.

Every function accepts one state (``q`` of shape ``(3+n,)``) or a batch (``(N, 3+n)``), with
the other arguments broadcast to the batch. A batch runs the same compiled code per state as
a single call, so batched results must equal the per-state results **exactly** (bitwise).
Shape errors are ``ValueError``s whose message starts with the offending argument's name.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pytest

import spacerobot as sr

N_BATCH = 7
N_JOINTS = (1, 3, 6)


class Spec(NamedTuple):
    """A public function and the names of its arguments after (robot, q)."""

    fn: Callable[..., object]
    args: tuple[str, ...]


SPECS = {
    "end_effector": Spec(sr.end_effector, ()),
    "end_effector_jacobian": Spec(sr.end_effector_jacobian, ()),
    "mass_matrix": Spec(sr.mass_matrix, ()),
    "center_of_mass": Spec(sr.center_of_mass, ()),
    "generalized_jacobian": Spec(sr.generalized_jacobian, ()),
    "reduced_inertia": Spec(sr.reduced_inertia, ()),
    "nonlinear_terms": Spec(sr.nonlinear_terms, ("qd",)),
    "kinetic_energy": Spec(sr.kinetic_energy, ("qd",)),
    "momentum": Spec(sr.momentum, ("qd",)),
    "forward_dynamics": Spec(sr.forward_dynamics, ("qd", "tau")),
    "reduced_nonlinear_terms": Spec(sr.reduced_nonlinear_terms, ("qd_m",)),
    "zero_momentum_base_velocity": Spec(sr.zero_momentum_base_velocity, ("qd_m",)),
}
WITH_RATES = [name for name, spec in SPECS.items() if spec.args]


def width(robot: sr.PlanarRobot, arg: str) -> int:
    """The last-axis length of argument ``arg``."""
    return {"q": robot.n_coordinates, "qd": robot.n_coordinates}.get(arg, robot.n_joints)


def outputs(result: object) -> tuple[np.ndarray, ...]:
    """A function's result as a tuple of arrays (``momentum`` returns two)."""
    return tuple(result) if isinstance(result, tuple) else (result,)


def batch_inputs(rng: np.random.Generator, robot: sr.PlanarRobot) -> dict[str, np.ndarray]:
    """N_BATCH random states: q in [-pi, pi), rates in [-1, 1], torques in [-5, 5]."""
    return {
        "q": rng.uniform(-np.pi, np.pi, (N_BATCH, robot.n_coordinates)),
        "qd": rng.uniform(-1.0, 1.0, (N_BATCH, robot.n_coordinates)),
        "qd_m": rng.uniform(-1.0, 1.0, (N_BATCH, robot.n_joints)),
        "tau": rng.uniform(-5.0, 5.0, (N_BATCH, robot.n_joints)),
    }


@pytest.fixture(params=N_JOINTS, ids=[f"n{n}" for n in N_JOINTS])
def robot(request: pytest.FixtureRequest, random_robot) -> sr.PlanarRobot:
    """A random robot with n joints (seed 100 + n)."""
    return random_robot(np.random.default_rng(100 + request.param), request.param)


@pytest.fixture
def inputs(robot: sr.PlanarRobot) -> dict[str, np.ndarray]:
    """A batch of N_BATCH random inputs (seed 7)."""
    return batch_inputs(np.random.default_rng(7), robot)


@pytest.mark.parametrize("name", SPECS)
def test_batch_equals_per_state_results(name: str, robot, inputs) -> None:
    """fn(Q, ...)[k] == fn(Q[k], ...[k]) exactly, and the batch shape is (N,) + single shape."""
    fn, args = SPECS[name]
    batched = outputs(fn(robot, inputs["q"], *(inputs[a] for a in args)))
    for k in range(N_BATCH):
        single = outputs(fn(robot, inputs["q"][k], *(inputs[a][k] for a in args)))
        for b, s in zip(batched, single, strict=True):
            assert b.shape == (N_BATCH, *np.shape(s))
            np.testing.assert_array_equal(b[k], s)


@pytest.mark.parametrize("name", WITH_RATES)
@pytest.mark.parametrize("form", ["flat", "row"])
def test_single_rates_broadcast_against_a_batch(name: str, form: str, robot, inputs) -> None:
    """One set of rates/torques, shape (w,) ("flat") or (1, w) ("row"), against a batch of q
    gives exactly the per-state results with those rates."""
    fn, args = SPECS[name]
    one = {a: inputs[a][0] for a in args}
    given = {a: (v if form == "flat" else v[None, :]) for a, v in one.items()}
    batched = outputs(fn(robot, inputs["q"], *(given[a] for a in args)))
    for k in range(N_BATCH):
        single = outputs(fn(robot, inputs["q"][k], *(one[a] for a in args)))
        for b, s in zip(batched, single, strict=True):
            np.testing.assert_array_equal(b[k], s)


@pytest.mark.parametrize("name", SPECS)
def test_array_like_inputs(name: str, robot, inputs) -> None:
    """Nested lists are accepted and give exactly the ndarray results."""
    fn, args = SPECS[name]
    as_arrays = outputs(fn(robot, inputs["q"], *(inputs[a] for a in args)))
    as_lists = outputs(fn(robot, inputs["q"].tolist(), *(inputs[a].tolist() for a in args)))
    for x, y in zip(as_arrays, as_lists, strict=True):
        np.testing.assert_array_equal(x, y)


def test_batch_does_not_modify_inputs(robot, inputs) -> None:
    """No function writes into its inputs."""
    copies = {k: v.copy() for k, v in inputs.items()}
    for fn, args in SPECS.values():
        fn(robot, inputs["q"], *(inputs[a] for a in args))
        fn(robot, inputs["q"][0], *(inputs[a][0] for a in args))
    for k, v in inputs.items():
        np.testing.assert_array_equal(v, copies[k])


def bad_shapes(w: int) -> list[tuple[int, ...]]:
    """Shapes that are wrong for an argument of last-axis length w (a scalar is a valid
    width-1 argument: it broadcasts, as in numpy)."""
    return [*([()] if w != 1 else []), (w - 1,), (w + 1,), (N_BATCH, w + 1), (1, N_BATCH, w)]


@pytest.mark.parametrize("name", SPECS)
@pytest.mark.parametrize("batched", [False, True], ids=["single", "batch"])
def test_bad_shapes_raise_value_error_naming_the_argument(
    name: str, batched: bool, robot, inputs
) -> None:
    """A wrong shape of q, qd, tau or qd_m raises ValueError starting with "<name>:", for a
    single state and for a batch (forward_dynamics has a separate single-state path)."""
    fn, args = SPECS[name]
    good = {a: (inputs[a] if batched else inputs[a][0]) for a in ("q", *args)}
    for arg in ("q", *args):
        for shape in bad_shapes(width(robot, arg)):
            given = {**good, arg: np.zeros(shape)}
            with pytest.raises(ValueError, match=rf"^{arg}:"):
                fn(robot, given["q"], *(given[a] for a in args))


@pytest.mark.parametrize("name", WITH_RATES)
def test_mismatched_batch_sizes_name_the_argument(name: str, robot, inputs) -> None:
    """Rates with N' != N, 1 rows against a batch of N states raise ValueError starting with
    the argument's name (the same contract as any other bad shape)."""
    fn, args = SPECS[name]
    for arg in args:
        given = {**inputs, arg: inputs[arg][:3]}
        with pytest.raises(ValueError) as info:
            fn(robot, inputs["q"], *(given[a] for a in args))
        assert str(info.value).startswith(f"{arg}:"), str(info.value)


@pytest.mark.parametrize("arg", ["qd", "tau"])
def test_forward_dynamics_single_state_accepts_row_rates(arg: str, robot, inputs) -> None:
    """Like every other function, forward_dynamics with one state accepts rates or torques of
    shape (1, w) and returns the single-state result."""
    one = {a: inputs[a][0] for a in ("q", "qd", "tau")}
    expected = sr.forward_dynamics(robot, one["q"], one["qd"], one["tau"])
    given = {**one, arg: one[arg][None, :]}
    np.testing.assert_array_equal(sr.forward_dynamics(robot, *given.values()), expected)


def test_forward_dynamics_single_state_accepts_scalar_torque_for_one_joint(random_robot) -> None:
    """For n = 1 a scalar torque broadcasts to (1,) (as in every other function and in the
    batched path); robot and state from seed 101."""
    rng = np.random.default_rng(101)
    robot = random_robot(rng, 1)
    inputs = batch_inputs(rng, robot)
    q, qd, tau = inputs["q"][0], inputs["qd"][0], inputs["tau"][0]
    expected = sr.forward_dynamics(robot, q, qd, tau)
    np.testing.assert_array_equal(sr.forward_dynamics(robot, q, qd, tau[0]), expected)
