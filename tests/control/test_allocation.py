"""Thruster allocation by bounded least squares (``spacerobot.control.allocation``) against
``scipy.optimize.lsq_linear`` (an independent solver), on random problems: feasible ones
(w = B f for some f in the box), infeasible ones (w far outside what the thrusters reach),
redundant ones (more thrusters than wrench rows, duplicate and zero columns) and idle
thrusters (limit 0).

Stated tolerances (relative to max(1, |w|^2) for the objective, max(1, |w|) for wrenches):
the objective |B f - w|^2 is within 1e-10 of lsq_linear's (and never worse by more), the
achieved wrench B f, unique for least squares, within 1e-6 of lsq_linear's, and every force
in [0, f_max] exactly, with no tolerance at all.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from spacerobot.control.allocation import DEFAULT_RIDGE, allocate, allocate_forces

OBJECTIVE_TOL = 1e-10
WRENCH_TOL = 1e-6


def _reference(B: np.ndarray, w: np.ndarray, u: np.ndarray) -> np.ndarray:
    """lsq_linear's forces; idle thrusters (u = 0) are left out of its problem (its bounds
    must satisfy lb < ub), their force is 0."""
    on = u > 0
    f = np.zeros(B.shape[1])
    if on.any():
        res = lsq_linear(B[:, on], w, bounds=(np.zeros(on.sum()), u[on]), method="bvls",
                         tol=1e-14, max_iter=10_000)  # fmt: skip
        f[on] = np.clip(res.x, 0.0, u[on])
    return f


def _problem(rng: np.random.Generator, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    m = int(rng.choice([3, 6]))
    k = int(rng.integers(1, 25))
    B = rng.normal(size=(m, k)) * rng.uniform(0.05, 3.0)
    u = rng.uniform(0.1, 20.0, k)
    if kind == "redundant" and k > 2:
        B[:, 1] = B[:, 0]
        B[:, 2] = 0.0
    if kind == "idle":
        u[rng.integers(0, k, size=max(1, k // 3))] = 0.0
    if kind == "feasible":
        w = B @ rng.uniform(0.0, u)
    else:
        w = rng.normal(size=m) * float(rng.choice([0.01, 1.0, 100.0, 1e4]))
    return B, w, u


@pytest.mark.parametrize("kind", ["feasible", "infeasible", "redundant", "idle"])
def test_equals_lsq_linear_on_random_problems(kind) -> None:
    rng = np.random.default_rng({"feasible": 0, "infeasible": 1, "redundant": 2, "idle": 3}[kind])
    for _ in range(300):
        B, w, u = _problem(rng, kind)
        f = allocate_forces(B, w, u)
        ref = _reference(B, w, u)
        assert np.all(f >= 0.0) and np.all(f <= u)
        scale = max(1.0, float(w @ w))
        ours, theirs = np.sum((B @ f - w) ** 2), np.sum((B @ ref - w) ** 2)
        assert ours <= theirs + OBJECTIVE_TOL * scale, (ours, theirs)
        assert abs(ours - theirs) <= OBJECTIVE_TOL * scale + 1e-9 * theirs
        assert np.abs(B @ f - B @ ref).max() <= WRENCH_TOL * max(1.0, np.abs(w).max())
        if kind == "feasible":
            assert np.abs(B @ f - w).max() <= 1e-7 * max(1.0, np.abs(w).max())


def test_the_kkt_conditions_of_the_least_squares_problem_hold() -> None:
    """At the forces returned the gradient r = B^T (B f - w) vanishes on the free forces and
    points out of the box at the bound ones (to the ridge's order)."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        B, w, u = _problem(rng, "infeasible")
        f = allocate_forces(B, w, u)
        r = B.T @ (B @ f - w)
        tol = 1e-8 * (np.abs(B.T @ w).max() + np.abs(B.T @ B).max() * u.max()) + 1e-12
        lower, upper = f <= 0.0, f >= u
        free = ~lower & ~upper
        assert np.all(np.abs(r[free]) <= tol)
        assert np.all(r[lower & ~upper] >= -tol)
        assert np.all(r[upper & ~lower] <= tol)


def test_never_a_negative_or_over_limit_force() -> None:
    """Adversarial inputs (huge and tiny wrenches, nearly parallel columns, tiny limits, idle
    thrusters, warm starts outside the box): every force within [0, f_max], exactly."""
    rng = np.random.default_rng(6)
    for trial in range(3000):
        m, k = int(rng.choice([3, 6])), int(rng.integers(1, 30))
        B = rng.normal(size=(m, k))
        if trial % 3 == 0:
            B[:, : k // 2] = B[:, :1] + 1e-9 * rng.normal(size=(m, k // 2))
        u = rng.uniform(0.0, 1.0, k) * float(rng.choice([1e-6, 1.0, 1e6]))
        u[rng.uniform(size=k) < 0.1] = 0.0
        w = rng.normal(size=m) * float(rng.choice([1e-9, 1.0, 1e9]))
        f0 = rng.normal(size=k) * 10.0
        f = allocate_forces(B, w, u, f0=f0)
        assert np.all(f >= 0.0) and np.all(f <= u), (f, u)


def test_closed_forms_and_the_ridge_tie_rule() -> None:
    """One thruster: f = clip(b w / (b^2 + eps), 0, u). Two identical thrusters: the least-norm split,
    equal halves (the ridge's choice). The warm start changes nothing but the path."""
    eps = DEFAULT_RIDGE * 4.0  # ridge * tr(B^T B) / k: f = b w / (b^2 + eps)
    assert allocate_forces([[2.0]], [3.0], 5.0)[0] == pytest.approx(6.0 / (4.0 + eps), rel=1e-15)
    assert allocate_forces([[2.0]], [30.0], 5.0)[0] == 5.0
    assert allocate_forces([[2.0]], [-3.0], 5.0)[0] == 0.0
    B = np.array([[1.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(allocate_forces(B, [1.0, 0.0, 0.0], 10.0), [0.5, 0.5], atol=1e-9)
    rng = np.random.default_rng(7)
    B, w, u = _problem(rng, "infeasible")
    cold = allocate_forces(B, w, u)
    np.testing.assert_allclose(allocate_forces(B, w, u, f0=u / 2), cold, atol=1e-8 * u.max())
    again = allocate_forces(B, w, u)
    assert np.array_equal(cold, again)  # deterministic


def test_the_compiled_kernel_reports_convergence() -> None:
    B = np.random.default_rng(8).normal(size=(6, 12))
    f, converged = allocate(B, np.ones(6), np.full(12, 2.0), DEFAULT_RIDGE, np.zeros(12), 220)
    assert converged and f.shape == (12,)
    _, stopped = allocate(B, np.ones(6), np.full(12, 2.0), DEFAULT_RIDGE, np.zeros(12), 1)
    assert not stopped  # one pass is not enough here


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (([1.0, 2.0], [1.0], 1.0), r"^B: expected shape \(m, k\)"),
        (([[1.0, 2.0]], [1.0, 2.0], 1.0), r"^w: expected 1 numbers"),
        (([[1.0, 2.0]], [1.0], [1.0, -1.0]), r"^f_max: the force limits must be non-negative"),
        (([[1.0, np.nan]], [1.0], 1.0), r"^B: must be finite"),
    ],
)
def test_bad_arguments_name_the_argument(args, message) -> None:
    with pytest.raises(ValueError, match=message):
        allocate_forces(*args)
    with pytest.raises(ValueError, match=r"^ridge: must be positive"):
        allocate_forces([[1.0]], [1.0], 1.0, ridge=0.0)
