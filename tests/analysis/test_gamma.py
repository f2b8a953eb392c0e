"""The L2-gain index gamma* (eq. (32), spec section 3): ridge fit and closed-form integrals."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.polynomial.chebyshev import chebvander

from spacerobot.analysis import GammaReport, gamma_star, ridge_weights


def random_fit_problem(
    seed: int, T: int = 400, p: int = 3, m: int = 2
) -> tuple[np.random.Generator, np.ndarray, np.ndarray]:
    """A seeded CNN basis Theta (T, 1 + 3p) of eq. (6) at random inputs in [-1, 1] (well
    conditioned), and random weights W (1 + 3p, m)."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (T, p))
    Theta = np.column_stack([np.ones(T)] + [chebvander(X[:, j], 3)[:, 1:] for j in range(p)])
    return rng, Theta, rng.normal(size=(Theta.shape[1], m))


@pytest.mark.parametrize("mu", [1e-3, 1e-6, 0.3])
def test_ridge_equals_augmented_lstsq(mu: float) -> None:
    rng, Theta, W = random_fit_problem(1)
    f = Theta @ W + 0.1 * rng.normal(size=(Theta.shape[0], 2))
    T, L = Theta.shape
    A = np.vstack([Theta, math.sqrt(mu * T) * np.eye(L)])
    b = np.vstack([f, np.zeros((L, 2))])
    expected = np.linalg.lstsq(A, b, rcond=None)[0]
    np.testing.assert_allclose(ridge_weights(Theta, f, mu), expected, rtol=1e-9, atol=1e-12)


def test_ridge_mu_zero_is_least_squares() -> None:
    _, Theta, W = random_fit_problem(2)
    np.testing.assert_allclose(ridge_weights(Theta, Theta @ W, 0.0), W, rtol=1e-9, atol=1e-10)
    with pytest.raises(ValueError, match="mu"):
        ridge_weights(Theta, Theta @ W, -1.0)


def constant_case(t: np.ndarray, mu: float = 1e-3, f_hat_scale: float = 0.5) -> GammaReport:
    """Constant signals; Theta = 1 (L = 1), so W* = f/(1+mu) and eps = f mu/(1+mu) exactly."""
    T = t.size
    ones = np.ones((T, 1))
    z1, z2 = ones * [0.3, -0.4], ones * [0.1, 0.2]
    tau_d, f1, f2 = ones * [0.02, 0.01], ones * [1.0, 2.0], ones * [-3.0, 0.5]
    return gamma_star(
        t, z1, z2, tau_d, ones, f1, f2, f_hat_scale * f1, f_hat_scale * f2,
        lambda1=2.0, lambda2=0.5, mu=mu,
    )  # fmt: skip


def test_constant_signals_closed_form() -> None:
    t = np.linspace(0.0, 2.0, 201)
    mu = 1e-3
    rep = constant_case(t, mu)
    y2 = 4.0 * 0.25 + 0.25 * 0.05  # lambda1^2 |z1|^2 + lambda2^2 |z2|^2
    td2, f2sum = 0.02**2 + 0.01**2, 1.0 + 4.0 + 9.0 + 0.25
    assert rep.int_y2 == pytest.approx(2.0 * y2, rel=1e-12)
    eps2 = f2sum * (mu / (1 + mu)) ** 2
    assert rep.ls == pytest.approx(math.sqrt(y2 / (td2 + eps2)), rel=1e-10)
    assert rep.resid == pytest.approx(math.sqrt(y2 / (td2 + 0.25 * f2sum)), rel=1e-12)
    assert rep.taud == pytest.approx(math.sqrt(y2 / td2), rel=1e-12)
    np.testing.assert_allclose(rep.W1_ls, [[1.0 / (1 + mu), 2.0 / (1 + mu)]], rtol=1e-12)
    assert rep.W2_ls_fro2 == pytest.approx(9.25 / (1 + mu) ** 2, rel=1e-12)
    assert rep.W1_ls_fro2 == pytest.approx(5.0 / (1 + mu) ** 2, rel=1e-12)
    assert rep.mu == mu and rep.t_start == 0.0


def test_window_starts_at_t_start_and_fit_uses_whole_run() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    ones = np.ones((t.size, 1))
    z1 = np.where(t[:, None] < 5.0, 1.0, 0.1) * np.array([1.0, 0.0])
    zero2 = np.zeros((t.size, 2))
    f1 = np.where(t[:, None] < 5.0, 1.0, 3.0) * np.array([0.0, 1.0])
    args = (t, z1, zero2, ones * [0.5, 0.0], ones, f1, zero2, None, None)
    full, late = gamma_star(*args), gamma_star(*args, t_start=5.0)
    assert late.int_y2 == pytest.approx(0.01 * 5.0, rel=1e-12)
    assert late.int_gamma2_taud == pytest.approx(0.25 * 5.0, rel=1e-12)
    assert late.taud == pytest.approx(0.2, rel=1e-12)
    np.testing.assert_array_equal(full.W1_ls, late.W1_ls)  # fitted over the whole run
    assert full.resid is None and late.resid is None


def test_exact_fit_makes_ls_large_then_undefined() -> None:
    rng, Theta, W = random_fit_problem(3)
    T = Theta.shape[0]
    t = np.linspace(0.0, 4.0, T)
    z = 0.01 * rng.normal(size=(T, 2))
    f = Theta @ W
    reports = [gamma_star(t, z, z, None, Theta, f, f, None, None, mu=mu) for mu in (1e-3, 1e-6)]
    assert reports[0].ls is not None and reports[1].ls is not None
    assert reports[1].ls > 100 * reports[0].ls  # eps ~ mu: gamma_ls ~ 1/mu
    exact = gamma_star(t, z, z, None, Theta, f, f, None, None, mu=0.0)
    assert exact.ls is None  # int ||eps||^2 at rounding level: "n/a"
    assert exact.taud is None  # tau_d = 0
    assert exact.int_gamma2_taud == 0.0


def test_resid_not_above_ls_when_f_hat_tracks_part_of_f() -> None:
    rng, Theta, W = random_fit_problem(4)
    T = Theta.shape[0]
    t = np.linspace(0.0, 4.0, T)
    f1 = Theta @ W + 0.05 * rng.normal(size=(T, 2))
    f2 = Theta @ (2 * W) + 0.05 * rng.normal(size=(T, 2))
    z1, z2 = 0.01 * rng.normal(size=(T, 2)), 0.02 * rng.normal(size=(T, 2))
    tau_d = 0.01 * rng.normal(size=(T, 2))
    rep = gamma_star(t, z1, z2, tau_d, Theta, f1, f2, 0.5 * Theta @ W, Theta @ W)
    assert rep.resid is not None and rep.ls is not None and rep.taud is not None
    assert rep.resid <= rep.ls <= rep.taud
    assert rep.int_gamma2_resid is not None and rep.int_gamma2_resid > rep.int_gamma2_ls


def test_report_is_frozen_and_readonly() -> None:
    rep = constant_case(np.linspace(0.0, 1.0, 11))
    with pytest.raises(dataclasses.FrozenInstanceError):
        rep.ls = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        rep.W1_ls[0, 0] = 1.0
    d = rep.to_dict()
    assert "W1_ls" not in d and d["W1_ls_fro2"] == rep.W1_ls_fro2 and d["mu"] == 1e-3


def test_bad_input() -> None:
    t = np.linspace(0.0, 1.0, 11)
    ones = np.ones((t.size, 1))
    z = np.zeros((t.size, 2))
    with pytest.raises(ValueError, match="t_start"):
        gamma_star(t, z, z, None, ones, z, z, None, None, t_start=1.5)
    with pytest.raises(ValueError, match="f2"):
        gamma_star(t, z, z, None, ones, z, z[:-1], None, None)
    with pytest.raises(ValueError, match="Theta"):
        gamma_star(t, z, z, None, ones[:-1], z, z, None, None)


def test_ls_z1_leaves_z2_out_of_the_output() -> None:
    """gamma*_LS with y = z1: the same Gamma, the output integral of z1 alone (closed form)."""
    rng, Theta, W = random_fit_problem(5)
    T = Theta.shape[0]
    t = np.linspace(0.0, 2.0, T)
    f1 = Theta @ W + 0.05 * rng.normal(size=(T, 2))
    f2 = Theta @ W + 0.05 * rng.normal(size=(T, 2))
    z1, z2 = 0.01 * rng.normal(size=(T, 2)), 0.3 * rng.normal(size=(T, 2))
    rep = gamma_star(t, z1, z2, None, Theta, f1, f2, None, None, lambda1=2.0)
    z1_only = gamma_star(t, z1, z2, None, Theta, f1, f2, None, None, lambda1=2.0, lambda2=0.0)
    assert rep.ls_z1 is not None and rep.ls is not None and z1_only.ls is not None
    assert rep.ls_z1 == pytest.approx(z1_only.ls, rel=1e-14)
    expected = np.sqrt(np.trapezoid(np.sum((2.0 * z1) ** 2, axis=1), t) / rep.int_gamma2_ls)
    assert rep.ls_z1 == pytest.approx(expected, rel=1e-12)
    assert rep.ls_z1 < rep.ls  # z2 is large here
    assert rep.to_dict()["ls_z1"] == rep.ls_z1
