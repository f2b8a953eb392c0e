"""Arguments of the spatial dynamics functions: any real dtype and byte order works, and
complex numbers, booleans, None, objects, NaN, infinities and a zero base quaternion are
refused with one line naming the argument (never a numba typing error, never NaN out)."""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np
import pytest

import spacerobot as sp


@pytest.fixture(scope="module")
def robot() -> sp.SpatialRobot:
    return sp.random_spatial_robot(np.random.default_rng(0), 4, parents=[0, 1, 1, 3])


@pytest.fixture(scope="module")
def state(robot) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(1)
    quat = rng.standard_normal(4)
    q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(-2, 2, 4)])
    return {
        "q": q,
        "qd": rng.uniform(-1, 1, 10),
        "qd_m": rng.uniform(-1, 1, 4),
        "tau": rng.uniform(-2, 2, 4),
    }


Call = Callable[..., object]
FUNCTIONS: dict[str, tuple[Call, tuple[str, ...]]] = {
    "mass_matrix": (lambda r, a: sp.mass_matrix(r, a["q"]), ("q",)),
    "nonlinear_terms": (lambda r, a: sp.nonlinear_terms(r, a["q"], a["qd"]), ("q", "qd")),
    "forward_dynamics": (
        lambda r, a: sp.forward_dynamics(r, a["q"], a["qd"], a["tau"]),
        ("q", "qd", "tau"),
    ),
    "end_effector_pose": (lambda r, a: sp.end_effector_pose(r, a["q"]), ("q",)),
    "end_effector_jacobian": (lambda r, a: sp.end_effector_jacobian(r, a["q"]), ("q",)),
    "generalized_jacobian": (lambda r, a: sp.generalized_jacobian(r, a["q"]), ("q",)),
    "reduced_inertia": (lambda r, a: sp.reduced_inertia(r, a["q"]), ("q",)),
    "reduced_nonlinear_terms": (
        lambda r, a: sp.reduced_nonlinear_terms(r, a["q"], a["qd_m"]),
        ("q", "qd_m"),
    ),
    "zero_momentum_base_velocity": (
        lambda r, a: sp.zero_momentum_base_velocity(r, a["q"], a["qd_m"]),
        ("q", "qd_m"),
    ),
    "momentum": (lambda r, a: np.concatenate(sp.momentum(r, a["q"], a["qd"])), ("q", "qd")),
    "center_of_mass": (lambda r, a: sp.center_of_mass(r, a["q"]), ("q",)),
    "kinetic_energy": (lambda r, a: sp.kinetic_energy(r, a["q"], a["qd"]), ("q", "qd")),
    "configuration_derivative": (
        lambda r, a: sp.configuration_derivative(r, a["q"], a["qd"]),
        ("q", "qd"),
    ),
}
CASES = [(name, arg) for name, (_, args) in FUNCTIONS.items() for arg in args]


@pytest.mark.parametrize("dtype", [">f8", "<f4", ">f4", "f2", ">i4", "i8", "u2"])
@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_any_real_dtype_and_byte_order(robot, state, name, dtype) -> None:
    """Big-endian, single and half precision and integer arrays give, bit for bit, the result
    of the same values in native float64 (on the single-state fast path too)."""
    fn = FUNCTIONS[name][0]
    kind = np.dtype(dtype).kind
    given = {k: (np.round(4 * x) if kind in "iu" else x).astype(dtype) for k, x in state.items()}
    if kind == "u":
        given = {k: np.abs(x) for k, x in given.items()}
    given["q"][3:7] = state["q"][3:7].astype(dtype) if kind == "f" else [0, 0, 0, 1]
    native = {k: x.astype(np.float64) for k, x in given.items()}
    np.testing.assert_array_equal(fn(robot, given), fn(robot, native))


BAD = {
    "complex": (lambda x: x.astype(complex), "expected real numbers, got complex numbers"),
    "boolean": (lambda x: x > 0, "expected real numbers, got booleans"),
    "None": (lambda x: None, "expected real numbers, got None"),
    "None inside": (lambda x: [None, *x[1:]], "expected real numbers, got objects (None?)"),
    "string": (lambda x: x.astype(str), "expected real numbers, got dtype <U"),
    "NaN": (lambda x: np.where(np.arange(x.size) == 1, np.nan, x), "must be finite"),
    "infinity": (lambda x: np.where(np.arange(x.size) == 0, np.inf, x), "must be finite"),
}


def _bad_value(x: np.ndarray, bad: str, batch: bool) -> object:
    """The bad version of argument value x, for one state or a batch of two."""
    make = BAD[bad][0]
    if not batch:
        return make(x)
    if bad == "None":
        return None
    if bad == "None inside":
        return [make(x), list(x)]
    return np.stack([make(x), make(x)])


@pytest.mark.parametrize("bad", list(BAD))
@pytest.mark.parametrize("name, arg", CASES, ids=[f"{n}-{a}" for n, a in CASES])
def test_bad_values_name_the_argument(robot, state, name, arg, bad) -> None:
    """One ValueError line that names the argument, for one state and for a batch."""
    fn, _ = FUNCTIONS[name]
    message = BAD[bad][1]
    for batch in (False, True):
        given = {k: (np.stack([x, x]) if batch else x) for k, x in state.items()}
        given[arg] = _bad_value(state[arg], bad, batch)
        with pytest.raises(ValueError, match=f"^{arg}: " + re.escape(message)) as info:
            fn(robot, given)
        assert "\n" not in str(info.value)


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_zero_quaternion_is_refused(robot, state, name) -> None:
    """An all-zero base quaternion (one state, or one row of a batch) is an error naming q and
    the fix; a non-unit one is renormalised (as documented)."""
    fn, _ = FUNCTIONS[name]
    single = dict(state, q=state["q"].copy())
    single["q"][3:7] = 0.0
    batch = {k: np.stack([x, x]) for k, x in state.items()}
    batch["q"][1, 3:7] = 0.0
    for given in (single, batch):
        with pytest.raises(
            ValueError,
            match=re.escape(
                "q: the base quaternion q[3:7] (x, y, z, w) is zero; give a unit quaternion"
            ),
        ):
            fn(robot, given)


def test_the_fast_path_refuses_what_it_does_not_use(robot, state) -> None:
    """The single-state forward dynamics refuses NaN even where the result does not depend on
    it (the base position), and a tiny quaternion below 1e-12, like the batched path."""
    q = state["q"].copy()
    q[0] = np.nan
    with pytest.raises(ValueError, match=r"^q: must be finite"):
        sp.forward_dynamics(robot, q, state["qd"], state["tau"])
    q = state["q"].copy()
    q[3:7] *= 1e-13
    for Q in (q, q[None]):
        with pytest.raises(ValueError, match=r"^q: the base quaternion"):
            sp.forward_dynamics(robot, Q, state["qd"], state["tau"])
