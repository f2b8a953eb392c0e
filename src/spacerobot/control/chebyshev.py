"""Chebyshev neural network basis, eqs. (5) to (7) of Zhang et al. (2015).

``Theta(X) = [1, T1(x1), .., TN(x1), T1(x2), .., TN(xp)]``: the constant once, then by input,
then by degree (design notes section 2.2), so ``L = 1 + N p``. First-kind polynomials with T1 = x.

Glossary
--------
N      : order of the expansion (the paper's "n"; default 3).
X, Xd  : the network input (p,) and its time derivative.
Theta  : the basis (L,);  Thetad: its time derivative.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from spacerobot.control.inputs import basis_length

__all__ = ["ChebyshevNetwork", "basis_length"]

# numba's type stubs know neither no_cpython_wrapper nor no_cfunc_wrapper, nor what an
# intrinsic returns: decorate through Any
_jit: Callable[..., Any] = njit
_OPTS = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}


@_jit(**_OPTS)
def basis_into(X, order, theta):  # type: ignore[no-untyped-def]
    """Theta(X) into ``theta`` (length 1 + order * len(X))."""
    theta[0] = 1.0
    for j in range(X.shape[0]):
        x = X[j]
        base = 1 + j * order
        tkm1 = 1.0
        tk = x
        theta[base] = tk
        for k in range(1, order):
            tkp1 = 2.0 * x * tk - tkm1
            tkm1 = tk
            tk = tkp1
            theta[base + k] = tk


@_jit(**_OPTS)
def basis_rate_into(X, Xd, order, theta, thetad):  # type: ignore[no-untyped-def]
    """Theta(X) and its time derivative for input rate Xd: T'_{k+1} = 2 T_k + 2 x T'_k - T'_{k-1}."""
    theta[0] = 1.0
    thetad[0] = 0.0
    for j in range(X.shape[0]):
        x = X[j]
        xd = Xd[j]
        base = 1 + j * order
        tkm1, tk = 1.0, x
        dkm1, dk = 0.0, 1.0
        theta[base] = tk
        thetad[base] = dk * xd
        for k in range(1, order):
            tkp1 = 2.0 * x * tk - tkm1
            dkp1 = 2.0 * tk + 2.0 * x * dk - dkm1
            tkm1, tk = tk, tkp1
            dkm1, dk = dk, dkp1
            theta[base + k] = tk
            thetad[base + k] = dk * xd


@dataclasses.dataclass(frozen=True)
class ChebyshevNetwork:
    """A Chebyshev functional-link network ``f_hat = W^T Theta(X)``.

    Parameters
    ----------
    n_inputs : int
        p, the number of input channels (18 for the paper's L = 55).
    order : int
        N, the order of the expansion (paper: 3).

    References
    ----------
    Zhang et al. (2015), eqs. (5) to (7); design notes section 2.2.
    """

    n_inputs: int
    order: int = 3

    def __post_init__(self) -> None:
        if self.order < 1:
            raise ValueError(f"order: the Chebyshev order must be at least 1, got {self.order}")
        if self.n_inputs < 1:
            raise ValueError(f"n_inputs: must be at least 1, got {self.n_inputs}")

    @property
    def size(self) -> int:
        """L, the length of the basis."""
        return basis_length(self.order, self.n_inputs)

    def basis(self, X: ArrayLike) -> NDArray[np.float64]:
        """Theta(X), shape (L,), for an input of shape (p,)."""
        x = self._input(X)
        theta = np.empty(self.size)
        basis_into(x, self.order, theta)
        return theta

    def basis_rate(
        self, X: ArrayLike, Xd: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(Theta, dTheta/dt), each of shape (L,), for input X and its rate Xd."""
        x = self._input(X)
        xd = np.ascontiguousarray(Xd, dtype=np.float64)
        if xd.shape != x.shape:
            raise ValueError(f"Xd: expected shape {x.shape}, got {xd.shape}")
        theta = np.empty(self.size)
        thetad = np.empty(self.size)
        basis_rate_into(x, xd, self.order, theta, thetad)
        return theta, thetad

    def __call__(self, W: ArrayLike, X: ArrayLike) -> NDArray[np.float64]:
        """The network output W^T Theta(X) for weights W of shape (L, m)."""
        out: NDArray[np.float64] = np.asarray(W, dtype=np.float64).T @ self.basis(X)
        return out

    def _input(self, X: ArrayLike) -> NDArray[np.float64]:
        x = np.ascontiguousarray(X, dtype=np.float64)
        if x.shape != (self.n_inputs,):
            raise ValueError(f"X: expected shape ({self.n_inputs},), got {x.shape}")
        return x
