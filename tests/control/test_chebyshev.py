"""Tests of the Chebyshev basis of eqs. (5) and (6) (spec section 2.2) and its size L = 55.

Provenance: the spec's test vector (section 2.2), the spec's L = 1 + 3 * 18 = 55 reading of
Table 1's ``W(0) = 0_{55x6}`` (section 2.3), and the defining identities of the first-kind
polynomials, ``T_k(cos t) = cos(k t)`` and ``T_k'(cos t) = k sin(k t) / sin(t)``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spacerobot.control.chebyshev import ChebyshevNetwork, basis_length
from spacerobot.control.controllers import CNNL2Controller
from spacerobot.control.inputs import InputMap
from spacerobot.planar import layout

ANGLES = st.floats(min_value=0.0, max_value=np.pi, allow_nan=False)


def test_spec_test_vector():
    """Theta([0.5, -0.3]) = [1, 0.5, -0.5, -1, -0.3, -0.82, 0.792] (spec 2.2), to 1e-15.

    The entries are exact small-integer polynomials of exactly representable numbers, so
    only the last bit may differ.
    """
    theta = ChebyshevNetwork(n_inputs=2, order=3).basis([0.5, -0.3])
    expected = [1.0, 0.5, -0.5, -1.0, -0.3, -0.82, 0.792]
    np.testing.assert_allclose(theta, expected, rtol=0, atol=1e-15)


def test_default_network_size_is_55():
    """L = 55 for the default map: 18 channels, order 3, 1 + 3 * 18 (spec 2.3, Table 1).

    The velocity-including map also has 18 channels for n = 2 (it swaps 6 channels for 6).
    The controller's state is [W1_hat (L x 2), W2_hat (L x 2)] = 220 numbers, plus the 2
    filter states of option B. Exact integers.
    """
    ctrl = CNNL2Controller()
    assert layout.n_inputs(ctrl.input_map, 2) == 18
    assert layout.n_inputs(InputMap(kind="velocity"), 2) == 18
    assert basis_length(3, 18) == 55
    assert ChebyshevNetwork(n_inputs=18).size == 55
    assert layout.network_size(ctrl, 2) == 55
    assert layout.n_states(ctrl, 2) == 55 * 4
    assert layout.n_states(CNNL2Controller(derivative="filter"), 2) == 55 * 4 + 2


@settings(max_examples=50, deadline=None)
@given(t=st.lists(ANGLES, min_size=1, max_size=4), order=st.integers(min_value=1, max_value=6))
def test_chebyshev_identity_cos(t, order):
    """T_k(cos t) = cos(k t) for k = 1..N, N <= 6, on every input channel, to 1e-13.

    Layout check at the same time: entry ``1 + j N + (k - 1)`` is T_k of input j and entry 0
    is the constant 1 (spec 2.2: by input, then by degree). The recurrence loses at most a few
    ulps per degree; 1e-13 is about 500 ulps.
    """
    t = np.asarray(t)
    net = ChebyshevNetwork(n_inputs=t.size, order=order)
    theta = net.basis(np.cos(t))
    assert theta.shape == (1 + order * t.size,)
    assert theta[0] == 1.0
    k = np.arange(1, order + 1)
    expected = np.cos(np.outer(t, k)).ravel()
    np.testing.assert_allclose(theta[1:], expected, rtol=0, atol=1e-13)


@settings(max_examples=50, deadline=None)
@given(
    t=st.lists(st.floats(min_value=0.05, max_value=np.pi - 0.05), min_size=1, max_size=4),
    order=st.integers(min_value=1, max_value=6),
)
def test_basis_rate_matches_chebyshev_derivative(t, order):
    """Thetad = T_k'(x) xd with T_k'(cos t) = k sin(k t) / sin(t), xd = 1, to 1e-11.

    Away from t = 0, pi (|sin t| >= 0.05) the closed form is well conditioned; |T_6'| <= 36,
    so 1e-11 is a relative 3e-13. Also: the Theta returned with the rate equals ``basis``.
    """
    t = np.asarray(t)
    net = ChebyshevNetwork(n_inputs=t.size, order=order)
    X = np.cos(t)
    theta, thetad = net.basis_rate(X, np.ones_like(X))
    np.testing.assert_array_equal(theta, net.basis(X))
    k = np.arange(1, order + 1)
    expected = (k * np.sin(np.outer(t, k)) / np.sin(t)[:, None]).ravel()
    assert thetad[0] == 0.0
    np.testing.assert_allclose(thetad[1:], expected, rtol=0, atol=1e-11)


@pytest.mark.parametrize("seed", range(5))
def test_basis_rate_is_derivative_along_input_motion(seed):
    """d/dh Theta(X + h Xd) at h = 0 equals ``basis_rate(X, Xd)[1]``.

    X uniform in [-1.1, 1.1]^18 (inputs may leave [-1, 1] slightly, spec 2.3), Xd uniform in
    [-2, 2]^18, order 3. Theta(X + h Xd) is a cubic in h, so the five-point stencil
    (h = 1e-3) is exact but for rounding: tolerance 1e-10, measured 1.6e-12. (The plain
    central difference would carry its own error h^2 T3''' xd^3 / 6 = 4 h^2 xd^3.)
    """
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.1, 1.1, 18)
    Xd = rng.uniform(-2.0, 2.0, 18)
    net = ChebyshevNetwork(n_inputs=18, order=3)
    h = 1e-3

    def at(k: int) -> np.ndarray:
        return net.basis(X + k * h * Xd)

    fd = (-at(2) + 8 * at(1) - 8 * at(-1) + at(-2)) / (12 * h)
    _, thetad = net.basis_rate(X, Xd)
    np.testing.assert_allclose(thetad, fd, rtol=0, atol=1e-10)


def test_network_output_is_weights_times_basis():
    """``net(W, X) = W^T Theta(X)`` for W of shape (L, m) (eq. 7), to 1e-15 relative."""
    rng = np.random.default_rng(3)
    net = ChebyshevNetwork(n_inputs=4, order=3)
    W = rng.normal(size=(net.size, 2))
    X = rng.uniform(-1, 1, 4)
    np.testing.assert_allclose(net(W, X), W.T @ net.basis(X), rtol=1e-15, atol=0)


@pytest.mark.parametrize("order", [0, -1])
def test_order_below_one_rejected(order):
    """Order 0 (or less) is rejected by the network and the controller, naming 'order'."""
    with pytest.raises(ValueError, match="order"):
        ChebyshevNetwork(n_inputs=2, order=order)
    with pytest.raises(ValueError, match=r"controller\.order"):
        CNNL2Controller(order=order)


def test_input_shapes_checked():
    """A wrong input shape names X; a rate of another shape names Xd."""
    net = ChebyshevNetwork(n_inputs=3)
    with pytest.raises(ValueError, match="X: expected shape"):
        net.basis([0.1, 0.2])
    with pytest.raises(ValueError, match="Xd: expected shape"):
        net.basis_rate([0.1, 0.2, 0.3], [1.0, 2.0])
    with pytest.raises(ValueError, match="n_inputs"):
        ChebyshevNetwork(n_inputs=0)
