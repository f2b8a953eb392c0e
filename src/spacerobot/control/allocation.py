"""Thruster allocation: bounded least squares, compiled (numba, ``cache=True``, ``nogil``).

Given the allocation matrix B (6, k) (planar (3, k); column i is the base wrench of a unit
force of thruster i, :meth:`spacerobot.Thrusters.matrix`), a desired base wrench w and the
limits ``0 <= f_i <= u_i``, :func:`allocate` returns the forces

    f = argmin_{0 <= f <= u}  |B f - w|^2 + eps |f|^2,       eps = ridge * tr(B^T B) / k    (1)

The ridge term (default ``ridge = 1e-10``) makes the minimiser unique where several force sets
give the same wrench (more thrusters than wrench components, as usual): of the least-squares
solutions it picks, to within eps, the one of least |f|. It changes the achieved wrench B f
by a relative amount of order eps, far below the thrusters' own accuracy.

Method: a primal active-set method on the normal equations of (1), the bounded-variable least
squares (BVLS) scheme of Stark & Parker (1995). With H = B^T B + eps I (positive definite) and
g = B^T w, the KKT conditions of min 1/2 f^T H f - g^T f on the box are: the gradient
r = H f - g vanishes on the free forces, r_i >= 0 at f_i = 0 and r_i <= 0 at f_i = u_i.

1. Start from ``f0`` clipped to the box (a warm start; default zero, every force at its lower
   bound); a force strictly inside is free.
2. Minimise over the free forces with the others fixed (a Cholesky solve of H_FF). If the
   solution leaves the box, step towards it until the first free force meets its bound, fix
   every force that has met one, and solve again.
3. Free the fixed force with the largest KKT violation (ties: the lowest index) and go to 2;
   stop when no force violates its condition by more than ``tol = 1e-13 (|g| + |H| |u|)``
   (infinity norms). A force freed on round-off alone (its solve moves it out of the box at
   once) is fixed again and skipped until another force is freed; an idle thruster (u_i = 0)
   stays at zero.

Each pass of 2 to 3 lowers the objective strictly, so the method stops after finitely many
passes; ``max_iter`` (default ``10 k + 100``) bounds them, and the returned flag says whether
the KKT conditions hold. The forces returned always lie in [0, u_i]: every step is cut at the
box and fixed forces are set to their bounds exactly.

References
----------
Stark & Parker (1995), "Bounded-variable least-squares: an algorithm and applications",
Computational Statistics 10, 129-141; Lawson & Hanson (1974), *Solving Least Squares
Problems*, ch. 23 (the NNLS active set); Bodson (2002), "Evaluation of optimization methods
for control allocation", J. Guidance, Control, and Dynamics 25(4).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = ["DEFAULT_RIDGE", "allocate", "allocate_forces"]

Array = NDArray[np.float64]
DEFAULT_RIDGE = 1e-10
"""The relative ridge of eq. (1): eps = ridge * tr(B^T B) / k."""
_KKT_TOL = 1e-13
_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}
_FREE, _LOWER, _UPPER = 0, 1, 2


@njit(**_OPTS)
def _normal_equations(B, w, ridge):  # type: ignore[no-untyped-def]
    """H = B^T B + eps I (k, k) and g = B^T w (k,)."""
    m, k = B.shape
    H = np.zeros((k, k))
    g = np.zeros(k)
    for i in range(k):
        for j in range(i, k):
            s = 0.0
            for r in range(m):
                s += B[r, i] * B[r, j]
            H[i, j] = s
            H[j, i] = s
        s = 0.0
        for r in range(m):
            s += B[r, i] * w[r]
        g[i] = s
    trace = 0.0
    for i in range(k):
        trace += H[i, i]
    eps = ridge * trace / k if trace > 0.0 else ridge
    for i in range(k):
        H[i, i] += eps
    return H, g


@njit(**_OPTS)
def cholesky_solve(L, b):  # type: ignore[no-untyped-def]
    """Solve A x = b in place, A (d, d) symmetric positive definite and given in the lower
    triangle of ``L``: ``L`` becomes A's Cholesky factor and ``b`` becomes x. False, with both
    left part-way, where A is not positive definite (a pivot not above 0)."""
    d = b.shape[0]
    for a in range(d):  # Cholesky, lower triangle in place
        s = L[a, a]
        for c in range(a):
            s -= L[a, c] * L[a, c]
        if not s > 0.0:
            return False
        L[a, a] = np.sqrt(s)
        for r in range(a + 1, d):
            t = L[r, a]
            for c in range(a):
                t -= L[r, c] * L[a, c]
            L[r, a] = t / L[a, a]
    for a in range(d):  # forward, then back substitution
        s = b[a]
        for c in range(a):
            s -= L[a, c] * b[c]
        b[a] = s / L[a, a]
    for a in range(d - 1, -1, -1):
        s = b[a]
        for c in range(a + 1, d):
            s -= L[c, a] * b[c]
        b[a] = s / L[a, a]
    return True


@njit(**_OPTS)
def _solve_free(H, g, f, state, z):  # type: ignore[no-untyped-def]
    """z_F solving H_FF z_F = g_F - H_FB f_B (z_B = f_B); False if H_FF is not positive
    definite (round-off)."""
    k = f.shape[0]
    idx = np.empty(k, dtype=np.int64)
    nf = 0
    for i in range(k):
        z[i] = f[i]
        if state[i] == _FREE:
            idx[nf] = i
            nf += 1
    if nf == 0:
        return True
    L = np.zeros((nf, nf))
    b = np.empty(nf)
    for a in range(nf):
        i = idx[a]
        s = g[i]
        for j in range(k):
            if state[j] != _FREE:
                s -= H[i, j] * f[j]
        b[a] = s
        for c in range(nf):
            L[a, c] = H[i, idx[c]]
    if not cholesky_solve(L, b):
        return False
    for a in range(nf):
        z[idx[a]] = b[a]
    return True


@njit(**_OPTS)
def _subspace(H, g, upper, f, state, z):  # type: ignore[no-untyped-def]
    """Step 2: minimise over the free forces, cutting each step at the box."""
    k = f.shape[0]
    for _ in range(k + 1):
        if not _solve_free(H, g, f, state, z):
            return
        alpha, hit = 1.0, -1
        for i in range(k):
            if state[i] != _FREE:
                continue
            if z[i] < 0.0:
                a = f[i] / (f[i] - z[i])
            elif z[i] > upper[i]:
                a = (upper[i] - f[i]) / (z[i] - f[i])
            else:
                continue
            if a < alpha:
                alpha, hit = a, i
        for i in range(k):
            if state[i] == _FREE:
                f[i] += alpha * (z[i] - f[i])
        if hit < 0:
            return
        for i in range(k):  # fix the first force to meet its bound, and any that met it too
            if state[i] != _FREE:
                continue
            if z[i] < 0.0 and (i == hit or f[i] <= 1e-15 * upper[i]):
                f[i], state[i] = 0.0, _LOWER
            elif z[i] > upper[i] and (i == hit or f[i] >= upper[i] * (1.0 - 1e-15)):
                f[i], state[i] = upper[i], _UPPER
    return


@njit(**_OPTS)
def _most_violating(H, g, upper, f, state, skip, tol):  # type: ignore[no-untyped-def]
    """Step 3's choice: the fixed force (not skipped, not idle) with the largest KKT
    violation above ``tol``, the lowest index on ties; -1 if none."""
    k = f.shape[0]
    best, worst = -1, tol
    for i in range(k):
        if state[i] == _FREE or skip[i] or upper[i] <= 0.0:
            continue
        r = -g[i]
        for j in range(k):
            r += H[i, j] * f[j]
        v = -r if state[i] == _LOWER else r
        if v > worst:
            best, worst = i, v
    return best


@njit(**_OPTS)
def allocate(B, w, upper, ridge, f0, max_iter):  # type: ignore[no-untyped-def]
    """Bounded least-squares thruster forces, eq. (1) of the module docstring.

    Parameters
    ----------
    B : ndarray, shape (m, k)
        Allocation matrix (m = 6, or 3 in the plane).
    w : ndarray, shape (m,)
        Desired base wrench.
    upper : ndarray, shape (k,)
        u_i >= 0, each thruster's largest force (0: a thruster that is off).
    ridge : float
        Relative ridge (> 0), :data:`DEFAULT_RIDGE`.
    f0 : ndarray, shape (k,)
        Warm start (clipped to the box; zeros for a cold start).
    max_iter : int
        Most passes of steps 2-3.

    Returns
    -------
    f : ndarray, shape (k,)
        The forces, each in [0, u_i].
    converged : bool
        Whether the KKT conditions hold to ``tol`` at return, but for forces whose freeing
        cannot lower the objective in floating point (step 3's round-off rule).
    """
    k = upper.shape[0]
    H, g = _normal_equations(B, w, ridge)
    f = np.empty(k)
    state = np.empty(k, dtype=np.int64)
    for i in range(k):
        u = max(upper[i], 0.0)
        f[i] = min(max(f0[i], 0.0), u)
        state[i] = _LOWER if f[i] <= 0.0 else (_UPPER if f[i] >= u else _FREE)
    hmax, gmax, umax = 0.0, 0.0, 0.0
    for i in range(k):
        gmax = max(gmax, abs(g[i]))
        umax = max(umax, upper[i])
        for j in range(k):
            hmax = max(hmax, abs(H[i, j]))
    tol = _KKT_TOL * (gmax + hmax * umax) + 1e-300
    z = np.empty(k)
    skip = np.zeros(k, dtype=np.bool_)
    for _ in range(max_iter):
        _subspace(H, g, upper, f, state, z)
        j = _most_violating(H, g, upper, f, state, skip, tol)
        if j < 0:
            return f, True
        was = state[j]
        state[j] = _FREE
        if not _solve_free(H, g, f, state, z) or (
            (was == _LOWER and z[j] <= 0.0) or (was == _UPPER and z[j] >= upper[j])
        ):
            state[j] = was  # freed on round-off only: fix it again, try another
            skip[j] = True
            continue
        skip[:] = False
    return f, False


def allocate_forces(
    B: ArrayLike, w: ArrayLike, f_max: ArrayLike, *, ridge: float = DEFAULT_RIDGE,
    f0: ArrayLike | None = None,
) -> Array:  # fmt: skip
    """Thruster forces for a desired base wrench: :func:`allocate` with checked inputs.

    Parameters
    ----------
    B : array_like, shape (m, k)
        Allocation matrix, m = 6 (or 3 in the plane).
    w : array_like, shape (m,)
        Desired base wrench ``[F, T]`` (planar ``[F_x, F_y, T_z]``).
    f_max : float or array_like, shape (k,)
        Each thruster's largest force, N (>= 0).
    ridge : float, optional
        Relative ridge (> 0) of eq. (1).
    f0 : array_like, shape (k,), optional
        Warm start (default zeros).

    Returns
    -------
    ndarray, shape (k,)
        f with ``0 <= f_i <= f_max_i``.

    Raises
    ------
    ValueError
        Shapes that do not match, non-finite entries, a negative limit or ridge <= 0 (the
        message names the argument); ``allocation`` if the method did not converge.
    """
    Bm = np.ascontiguousarray(B, dtype=np.float64)
    if Bm.ndim != 2 or Bm.shape[1] < 1:
        raise ValueError(f"B: expected shape (m, k) with k >= 1, got {Bm.shape}")
    m, k = Bm.shape
    wv = np.ascontiguousarray(w, dtype=np.float64).reshape(-1)
    if wv.shape != (m,):
        raise ValueError(f"w: expected {m} numbers (one per row of B), got {wv.size}")
    u = np.ascontiguousarray(np.broadcast_to(np.asarray(f_max, dtype=np.float64), (k,)))
    start = np.zeros(k) if f0 is None else np.ascontiguousarray(f0, dtype=np.float64).reshape(-1)
    for name, arr in (("B", Bm), ("w", wv), ("f_max", u), ("f0", start)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: must be finite")
    if start.shape != (k,):
        raise ValueError(f"f0: expected {k} numbers, got {start.size}")
    if (u < 0).any():
        raise ValueError("f_max: the force limits must be non-negative")
    if not ridge > 0:
        raise ValueError(f"ridge: must be positive, got {ridge}")
    f, converged = allocate(Bm, wv, u, float(ridge), start, 10 * k + 100)
    if not converged:
        raise ValueError("allocation: the active-set method did not converge; report this case")
    return np.asarray(f)
