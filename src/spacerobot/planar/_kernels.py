"""Compiled kernels of planar free-floating dynamics, one algorithm for every n.

All kernels take the packed parameter vector ``p`` of :attr:`PlanarRobot.packed` and write
into caller-owned arrays, so the batched loops and the closed-loop simulator allocate nothing
per state. Bodies are 0 (base) .. n; "pivots" are the points about which each body's rotation
coordinate turns: pivot 0 is the base CoM, pivot j the joint j, pivot n+1 the end-effector.

Workspace
---------
A state's scratch is two arrays, ``ws = (K, M)`` from :func:`workspace`:

* ``K``, shape (K_ROWS, 3+n): one row per per-body quantity, indexed by body (or pivot):
  ``K[PX, j], K[PY, j]`` pivot j; ``K[CX, i], K[CY, i]`` CoM of body i; ``K[PHI, i]`` its
  absolute angle with ``K[COS, i], K[SIN, i]``; ``K[OM, i]`` its absolute rate; ``VPX..VCY``
  the pivot and CoM velocities (for dJ*/dt); ``QDF`` a full rate vector; ``VEC`` a vector.
* ``M``, shape (M_SLOTS, 3+n, 3+n): matrices ``M[MH]`` = H, ``M[MLC]`` its Cholesky factor
  (or that of H_b alone), ``M[MX]`` = X = H_b^-1 H_bm (3, n), ``M[MHD]`` rows 0..2 of dH/dt,
  ``M[MXD]`` = dX/dt (3, n).

Calls are cheap when they pass few arrays, and free of reference counting when the arrays
are :func:`borrowed` views: numba increments and decrements an owner's count, atomically,
for every array view it makes and every array it passes (5 to 10 ns each, and LLVM rarely
removes them across loops; they were a third of the closed loop's time). The drivers and the
closed loop borrow their arrays once; the kernels take ``K`` and ``M`` (or a plain output)
and pick rows and slots themselves.

Glossary
--------
p     : packed parameters ``[b0, alpha, m0..mn, I0..In, a1..an, b1..bn]``.
q     : ``[x0, y0, theta0, q1..qn]``;  qd its time derivative.
H     : (3+n, 3+n) generalized inertia;  c: (3+n,) Coriolis and centrifugal terms.

The mass matrix is the composite sum ``H = sum_i m_i Jv_i^T Jv_i + I_i Jw_i^T Jw_i`` and the
bias vector is ``c = sum_i Jv_i^T m_i (dJv_i/dt qd)``: in the plane the angular Jacobians are
constant and no gyroscopic term exists, so these are the exact Lagrangian terms (design notes section 1.3-1.4).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

# numba's type stubs know neither no_cpython_wrapper nor no_cfunc_wrapper, nor what an
# intrinsic returns: decorate through Any
_jit: Callable[..., Any] = njit
_intrinsic: Callable[..., Any] = intrinsic
_OPTS = {
    "cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False,
    "no_cfunc_wrapper": True,
}  # fmt: skip
# helpers only called from compiled code: no Python or C entry points (they cost compile time)
_INNER = {**_OPTS, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}
# the forward-dynamics kernels: always inlined by LLVM, so that the drivers' specialisations
# on n (see _forward_dynamics_rows) reach their loops
_INLINE = {**_INNER, "forceinline": True}

# rows of the kinematic table K (see the module docstring)
PX, PY, CX, CY, PHI, COS, SIN, OM, VPX, VPY, VCX, VCY, QDF, VEC = range(14)
K_ROWS = 14
# slots of the matrix stack M
MH, MLC, MX, MHD, MXD = range(5)
M_SLOTS = 5


def _borrowed_type(ty: Any) -> Any:
    if isinstance(ty, types.Array):
        return ty.copy(readonly=False)
    if isinstance(ty, types.BaseTuple):
        return types.Tuple([_borrowed_type(t) for t in cast(Any, ty)])
    raise TypeError(f"borrowed: expected an array or a tuple of arrays, got {ty}")


def _borrowed_value(context: Any, builder: Any, ty: Any, value: Any) -> Any:
    if isinstance(ty, types.BaseTuple):
        items = [
            _borrowed_value(context, builder, t, builder.extract_value(value, i))
            for i, t in enumerate(cast(Any, ty))
        ]
        return context.make_tuple(builder, _borrowed_type(ty), items)
    src = context.make_array(ty)(context, builder, value)
    view = context.make_array(_borrowed_type(ty))(context, builder)
    context.populate_array(
        view, data=src.data, shape=src.shape, strides=src.strides, itemsize=src.itemsize,
        meminfo=None,
    )  # fmt: skip
    return view._getvalue()


@_intrinsic
def borrowed(typingctx, a):  # type: ignore[no-untyped-def]
    """A view of the array ``a`` (or views of a tuple of arrays) that numba does not
    reference-count.

    Every array view or array argument numba creates costs an atomic increment and decrement
    of its owner's count (5 to 10 ns each, and LLVM rarely removes them across loops). A
    borrowed view has no owner (a null meminfo), so its views and argument passes cost
    nothing. It is valid only while ``a`` is alive: borrow a function's own arguments (the
    caller holds them for the duration of the call), or local arrays kept alive by a later
    :func:`release`, and never return a borrowed view to Python. Views are typed writable,
    also of read-only arrays (``robot.packed``): the kernels never write into parameters.
    """
    sig = _borrowed_type(a)(a)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return _borrowed_value(context, builder, signature.args[0], args[0])

    return sig, codegen


@_intrinsic
def release(typingctx, owners):  # type: ignore[no-untyped-def]
    """Nothing: a last use of the arrays behind borrowed views, so numba keeps them until here.

    numba frees a local array after its last use; a function that borrows views of its own
    allocations calls this after the views' last use.
    """

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return context.get_dummy_value()

    return types.none(owners), codegen


@_jit(**_INLINE)
def n_of(p):  # type: ignore[no-untyped-def]
    """Number of joints encoded in a packed parameter vector."""
    return (p.shape[0] - 4) // 4


@_jit(**_INNER)
def workspace(n):  # type: ignore[no-untyped-def]
    """Scratch ``(K, M)`` for one state: shapes (K_ROWS, 3+n) and (M_SLOTS, 3+n, 3+n)."""
    d = 3 + n
    return np.empty((K_ROWS, d)), np.empty((M_SLOTS, d, d))


# --------------------------------------------------------------------------- kinematics


@_jit(**_INLINE)
def angles_into(p, q, K):  # type: ignore[no-untyped-def]
    """Absolute angles phi_0..phi_n with their cosines and sines into K (design notes section 1.2)."""
    n = n_of(p)
    phi, ca, sa = K[PHI], K[COS], K[SIN]
    phi[0] = q[2]
    ca[0] = np.cos(q[2])
    sa[0] = np.sin(q[2])
    ang = q[2] + p[1]
    for i in range(1, n + 1):
        ang += q[2 + i]
        phi[i] = ang
        ca[i] = np.cos(ang)
        sa[i] = np.sin(ang)


@_jit(**_INLINE)
def points_into(p, q, K):  # type: ignore[no-untyped-def]
    """Pivots and CoMs from the base position and the angles already in K (design notes section 1.2)."""
    n = n_of(p)
    px, py, cx, cy, ca, sa = K[PX], K[PY], K[CX], K[CY], K[COS], K[SIN]
    b0 = p[0]
    px[0] = q[0]
    py[0] = q[1]
    cx[0] = q[0]
    cy[0] = q[1]
    px[1] = q[0] + b0 * ca[0]
    py[1] = q[1] + b0 * sa[0]
    for i in range(1, n + 1):
        ai = p[2 * n + 3 + i]
        li = ai + p[3 * n + 3 + i]
        cx[i] = px[i] + ai * ca[i]
        cy[i] = py[i] + ai * sa[i]
        px[i + 1] = px[i] + li * ca[i]
        py[i + 1] = py[i] + li * sa[i]


@_jit(**_INLINE)
def kinematics(p, q, K):  # type: ignore[no-untyped-def]
    """Fill angles, pivots and CoMs of the configuration q into K (design notes section 1.2)."""
    angles_into(p, q, K)
    points_into(p, q, K)


@_jit(**_INLINE)
def angular_rates(p, qd, K):  # type: ignore[no-untyped-def]
    """Absolute angular rates Omega_0..Omega_n into ``K[OM]``."""
    n = n_of(p)
    om = K[OM]
    w = qd[2]
    om[0] = w
    for i in range(1, n + 1):
        w += qd[2 + i]
        om[i] = w


# --------------------------------------------------------------------------- inertia and bias


@_jit(**_INLINE)
def mass_matrix_from_kin(p, K, H):  # type: ignore[no-untyped-def]
    """Generalized inertia H from filled kinematics (composite-body sums)."""
    n = n_of(p)
    d = 3 + n
    px, py, cx, cy = K[PX], K[PY], K[CX], K[CY]
    for r in range(d):
        for s in range(d):
            H[r, s] = 0.0
    mtot = 0.0
    for i in range(n + 1):
        mi = p[2 + i]
        Ii = p[3 + n + i]
        mtot += mi
        for k in range(i + 1):
            dkx = cx[i] - px[k]
            dky = cy[i] - py[k]
            H[0, 2 + k] -= mi * dky
            H[1, 2 + k] += mi * dkx
            for j in range(k + 1):
                djx = cx[i] - px[j]
                djy = cy[i] - py[j]
                H[2 + j, 2 + k] += mi * (djx * dkx + djy * dky) + Ii
    H[0, 0] = mtot
    H[1, 1] = mtot
    for r in range(d):
        for s in range(r):
            H[r, s] = H[s, r]


@_jit(**_INLINE)
def bias_from_kin(p, K, c):  # type: ignore[no-untyped-def]
    """Coriolis and centrifugal vector c from filled kinematics and ``K[OM]``."""
    n = n_of(p)
    d = 3 + n
    px, py, cx, cy, om = K[PX], K[PY], K[CX], K[CY], K[OM]
    for r in range(d):
        c[r] = 0.0
    # running centripetal acceleration of the current pivot
    ax = 0.0
    ay = 0.0
    for i in range(n + 1):
        w2 = om[i] * om[i]
        mi = p[2 + i]
        fx = mi * (ax - w2 * (cx[i] - px[i]))
        fy = mi * (ay - w2 * (cy[i] - py[i]))
        c[0] += fx
        c[1] += fy
        for j in range(i + 1):
            c[2 + j] += (cx[i] - px[j]) * fy - (cy[i] - py[j]) * fx
        ax -= w2 * (px[i + 1] - px[i])
        ay -= w2 * (py[i + 1] - py[i])


@_jit(**_INNER)
def point_jacobian(p, K, x, y, J):  # type: ignore[no-untyped-def]
    """Jacobian (2, 3+n) of the point (x, y) fixed on the last body."""
    n = n_of(p)
    px, py = K[PX], K[PY]
    J[0, 0] = 1.0
    J[0, 1] = 0.0
    J[1, 0] = 0.0
    J[1, 1] = 1.0
    for k in range(n + 1):
        J[0, 2 + k] = -(y - py[k])
        J[1, 2 + k] = x - px[k]


# --------------------------------------------------------------------------- linear algebra


@_jit(**_INLINE)
def cholesky(A, L, d):  # type: ignore[no-untyped-def]
    """Lower Cholesky factor of the leading d x d block of A into L."""
    for j in range(d):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        ljj = np.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, d):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / ljj
        for i in range(j):
            L[i, j] = 0.0


@_jit(**_INLINE)
def cholesky_solve(L, b, d):  # type: ignore[no-untyped-def]
    """Solve (L L^T) x = b in place for the leading d entries of b."""
    for i in range(d):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * b[k]
        b[i] = s / L[i, i]
    for i in range(d - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, d):
            s -= L[k, i] * b[k]
        b[i] = s / L[i, i]


# --------------------------------------------------------------------------- forward dynamics


@_jit(**_INLINE)
def forward_dynamics_from_kin(p, qd, tau, out, K, M):  # type: ignore[no-untyped-def]
    """qdd from H qdd + c = [0, 0, 0, tau] (design notes section 1.5), the kinematics of q already in K."""
    n = n_of(p)
    d = 3 + n
    H, Lc = M[MH], M[MLC]
    mass_matrix_from_kin(p, K, H)
    angular_rates(p, qd, K)
    bias_from_kin(p, K, out)
    for r in range(3):
        out[r] = -out[r]
    for r in range(n):
        out[3 + r] = tau[r] - out[3 + r]
    cholesky(H, Lc, d)
    cholesky_solve(Lc, out, d)


@_jit(**_INNER)
def forward_dynamics_into(p, q, qd, tau, out, ws):  # type: ignore[no-untyped-def]
    """qdd of the free-floating robot: H qdd + c = [0, 0, 0, tau] (design notes section 1.5)."""
    K, M = ws
    kinematics(p, q, K)
    forward_dynamics_from_kin(p, qd, tau, out, K, M)


# --------------------------------------------------------------------------- reduced model


@_jit(**_INNER)
def base_elimination(p, M):  # type: ignore[no-untyped-def]
    """X = Hb^-1 Hbm (3, n) into ``M[MX]``, with ``M[MLC]`` the Cholesky factor of Hb."""
    n = n_of(p)
    H, Lc, X = M[MH], M[MLC], M[MX]
    cholesky(H, Lc, 3)
    col = Lc[3]  # row 3 of Lc is free: only the 3 x 3 block is factorised (d >= 4)
    for k in range(n):
        for r in range(3):
            col[r] = H[r, 3 + k]
        cholesky_solve(Lc, col, 3)
        for r in range(3):
            X[r, k] = col[r]


@_jit(**_INNER)
def hold_mask(H, free):  # type: ignore[no-untyped-def]
    """Remove the held base coordinates (``free[r] == 0``) from H in place: their rows and
    columns of the base block become those of the identity, their coupling rows H_bm zero, so
    that :func:`base_elimination` gives X_f (zero held rows; :mod:`spacerobot.control.base`,
    eq. 2)."""
    d = H.shape[0]
    for r in range(3):
        if free[r] == 0.0:
            for c in range(d):
                H[r, c] = 0.0
                H[c, r] = 0.0
            H[r, r] = 1.0


@_jit(**_INNER)
def reduced_from_kin(p, qd_m, K, M, Jstar, Hstar, cstar, qd_b, free):  # type: ignore[no-untyped-def]
    """J* (2, n), H* (n, n), c* (n,) and the zero-momentum base rates (3,) (design notes section 1.7-1.8),
    from the kinematics of q already in K. Leaves H, X = H_b^-1 H_bm and the factor of H_b
    in M (for :func:`generalized_jacobian_rate`).

    ``J* = J_m - J_b X`` with ``J_b = [I2 | S(x - r0)]`` and J_m's columns ``S(x - J_k)``;
    ``H* = H_m - H_bm^T X``; ``c* = c_m - X^T c_b`` with c at the zero-momentum base rates.
    ``free`` empty: the free-floating base; else (3,), 0 for each held base coordinate: then
    they are J_act, H_act, c_act of the arm on the held base (:mod:`spacerobot.control.base`,
    eq. 3), and H in M is masked (:func:`hold_mask`).
    """
    n = n_of(p)
    px, py = K[PX], K[PY]
    H, X = M[MH], M[MX]
    qd, c = K[QDF], K[VEC]
    mass_matrix_from_kin(p, K, H)
    if free.shape[0] > 0:
        hold_mask(H, free)
    base_elimination(p, M)
    xe = px[n + 1]
    ye = py[n + 1]
    for k in range(n):
        jx = -(ye - py[1 + k])
        jy = xe - px[1 + k]
        Jstar[0, k] = jx - X[0, k] + (ye - py[0]) * X[2, k]
        Jstar[1, k] = jy - X[1, k] - (xe - px[0]) * X[2, k]
    for j in range(n):
        for k in range(n):
            s = H[3 + j, 3 + k]
            for r in range(3):
                s -= H[r, 3 + j] * X[r, k]
            Hstar[j, k] = s
    for r in range(3):
        s = 0.0
        for k in range(n):
            s -= X[r, k] * qd_m[k]
        qd_b[r] = s
        qd[r] = s
    for k in range(n):
        qd[3 + k] = qd_m[k]
    angular_rates(p, qd, K)
    bias_from_kin(p, K, c)
    for k in range(n):
        s = c[3 + k]
        for r in range(3):
            s -= X[r, k] * c[r]
        cstar[k] = s


@_jit(**_INNER)
def generalized_jacobian_rate(p, qd, K, M, Jd, free):  # type: ignore[no-untyped-def]
    """dJ*/dt (2, n) along the motion qd, from the kinematics in K and H, the Cholesky factor
    of H_b and X = H_b^-1 H_bm left in M by :func:`reduced_from_kin` (``free``: as there; the
    held rows and columns of dH/dt are masked alike).

    ``dJ*/dt = dJ_m/dt - dJ_b/dt X - J_b dX/dt`` with ``dX/dt = H_b^-1 (dH_bm/dt - dH_b/dt X)``;
    the rows 0..2 of dH/dt come from the point velocities of the chain. Scratch: the velocity
    rows ``VPX..VCY`` of K and the slots ``MHD``, ``MXD`` of M.
    """
    n = n_of(p)
    d = 3 + n
    px, py, cx, cy = K[PX], K[PY], K[CX], K[CY]
    vpx, vpy, vcx, vcy = K[VPX], K[VPY], K[VCX], K[VCY]
    Lc, X, Hd, Xd = M[MLC], M[MX], M[MHD], M[MXD]
    vpx[0] = qd[0]
    vpy[0] = qd[1]
    w = 0.0
    for i in range(n + 1):
        w += qd[2 + i]
        vcx[i] = vpx[i] - w * (cy[i] - py[i])
        vcy[i] = vpy[i] + w * (cx[i] - px[i])
        vpx[i + 1] = vpx[i] - w * (py[i + 1] - py[i])
        vpy[i + 1] = vpy[i] + w * (px[i + 1] - px[i])
    for r in range(3):
        for c in range(d):
            Hd[r, c] = 0.0
    for i in range(n + 1):
        mi = p[2 + i]
        d0x = cx[i] - px[0]
        d0y = cy[i] - py[0]
        v0x = vcx[i] - vpx[0]
        v0y = vcy[i] - vpy[0]
        for k in range(i + 1):
            dvx = vcx[i] - vpx[k]
            dvy = vcy[i] - vpy[k]
            Hd[0, 2 + k] -= mi * dvy
            Hd[1, 2 + k] += mi * dvx
            dkx = cx[i] - px[k]
            dky = cy[i] - py[k]
            Hd[2, 2 + k] += mi * (v0x * dkx + v0y * dky + d0x * dvx + d0y * dvy)
    Hd[2, 0] = Hd[0, 2]
    Hd[2, 1] = Hd[1, 2]
    if free.shape[0] > 0:
        for r in range(3):
            for c in range(d):
                if free[r] == 0.0 or (c < 3 and free[c] == 0.0):
                    Hd[r, c] = 0.0
    col = Lc[3]
    for k in range(n):
        for r in range(3):
            s = Hd[r, 3 + k]
            for c in range(3):
                s -= Hd[r, c] * X[c, k]
            col[r] = s
        cholesky_solve(Lc, col, 3)
        for r in range(3):
            Xd[r, k] = col[r]
    xe = px[n + 1]
    ye = py[n + 1]
    vx = vpx[n + 1]
    vy = vpy[n + 1]
    for k in range(n):
        Jd[0, k] = -(vy - vpy[1 + k]) + (vy - vpy[0]) * X[2, k] - Xd[0, k] + (ye - py[0]) * Xd[2, k]
        Jd[1, k] = (vx - vpx[1 + k]) - (vx - vpx[0]) * X[2, k] - Xd[1, k] - (xe - px[0]) * Xd[2, k]


# --------------------------------------------------------------------------- invariants


@_jit(**_INNER)
def momentum_into(p, q, qd, out, ws):  # type: ignore[no-untyped-def]
    """[Px, Py, L_O]: linear momentum and angular momentum about the world origin."""
    K, M = ws
    n = n_of(p)
    d = 3 + n
    H = M[MH]
    kinematics(p, q, K)
    mass_matrix_from_kin(p, K, H)
    h0 = 0.0
    h1 = 0.0
    h2 = 0.0
    for s in range(d):
        h0 += H[0, s] * qd[s]
        h1 += H[1, s] * qd[s]
        h2 += H[2, s] * qd[s]
    out[0] = h0
    out[1] = h1
    out[2] = h2 + q[0] * h1 - q[1] * h0


@_jit(**_INNER)
def kinetic_energy_of(p, q, qd, ws):  # type: ignore[no-untyped-def]
    """T = 1/2 qd^T H qd."""
    K, M = ws
    n = n_of(p)
    d = 3 + n
    H = M[MH]
    kinematics(p, q, K)
    mass_matrix_from_kin(p, K, H)
    t = 0.0
    for r in range(d):
        for s in range(d):
            t += qd[r] * H[r, s] * qd[s]
    return 0.5 * t


@_jit(**_INNER)
def center_of_mass_into(p, K, out):  # type: ignore[no-untyped-def]
    """System CoM from the body CoMs filled in K."""
    n = n_of(p)
    cx, cy = K[CX], K[CY]
    mt = 0.0
    sx = 0.0
    sy = 0.0
    for i in range(n + 1):
        mi = p[2 + i]
        mt += mi
        sx += mi * cx[i]
        sy += mi * cy[i]
    out[0] = sx / mt
    out[1] = sy / mt


# ------------------------------------------------------------------ forward dynamics drivers
# The forward dynamics is the hot path of the batched API. Its drivers run the kernels in
# branches on p.shape[0] = 4 n + 4 for n = 1, 2, 3: inside a branch LLVM knows n (it
# propagates the tested equality into the inlined kernels), so their loops over bodies and
# coordinates unroll (about 370 -> 225 ns per state for n = 2). Every branch runs the same
# operations in the same order, so the results are the same, bit for bit.


@_jit(**_INLINE)
def _forward_dynamics_state(p, q, qd, tau, out, K, M):  # type: ignore[no-untyped-def]
    kinematics(p, q, K)
    forward_dynamics_from_kin(p, qd, tau, out, K, M)


@_jit(**_INLINE)
def _forward_dynamics_rows(p, Q, QD, TAU, OUT, K, M):  # type: ignore[no-untyped-def]
    for k in range(Q.shape[0]):
        _forward_dynamics_state(p, Q[k], QD[k], TAU[k], OUT[k], K, M)


@_jit(**_INNER)
def _forward_dynamics_specialised(p, Q, QD, TAU, OUT, K, M):  # type: ignore[no-untyped-def]
    """:func:`_forward_dynamics_rows` in a branch per n = 1, 2, 3 (see above)."""
    m = p.shape[0]
    if m == 8:
        _forward_dynamics_rows(p, Q, QD, TAU, OUT, K, M)
    elif m == 12:
        _forward_dynamics_rows(p, Q, QD, TAU, OUT, K, M)
    elif m == 16:
        _forward_dynamics_rows(p, Q, QD, TAU, OUT, K, M)
    else:
        _forward_dynamics_rows(p, Q, QD, TAU, OUT, K, M)


@_jit(**_OPTS)
def batch_forward_dynamics(p, Q, QD, TAU, OUT):  # type: ignore[no-untyped-def]
    p, Q, QD, TAU, OUT = borrowed((p, Q, QD, TAU, OUT))
    owner = workspace(n_of(p))
    K, M = borrowed(owner)
    _forward_dynamics_specialised(p, Q, QD, TAU, OUT, K, M)
    release(owner)


@_jit(**{**_OPTS, "nogil": False})
def forward_dynamics_one(p, q, qd, tau, out):  # type: ignore[no-untyped-def]
    """qdd for one state into ``out``; returns 0, or 1 (nothing done) if a shape is wrong.

    The single-state fast path of :func:`spacerobot.forward_dynamics`: the shapes are checked
    here, where it is free; the kernel keeps the GIL (releasing and taking it back costs
    0.1 us, a twentieth of the call) and writes into ``out`` (cheaper than returning a new
    array from numba). Branches per n as in :func:`_forward_dynamics_specialised`.
    """
    d = p.shape[0] // 4 + 2
    if q.shape[0] != d or qd.shape[0] != d or tau.shape[0] != d - 3 or out.shape[0] != d:
        return 1
    p, q, qd, tau, out = borrowed((p, q, qd, tau, out))
    owner = workspace(d - 3)
    K, M = borrowed(owner)
    if d == 4:
        _forward_dynamics_state(p, q, qd, tau, out, K, M)
    elif d == 5:
        _forward_dynamics_state(p, q, qd, tau, out, K, M)
    elif d == 6:
        _forward_dynamics_state(p, q, qd, tau, out, K, M)
    else:
        _forward_dynamics_state(p, q, qd, tau, out, K, M)
    release(owner)
    return 0


# --------------------------------------------------------------------------- batched drivers
# Each borrows its arguments (held by the caller) and its workspace (released at the end), so
# the per-state row views cost nothing and every kernel has one specialization (mutable
# arrays) shared with the closed loop, whatever the caller passes (robot.packed is read-only).


@_jit(**_OPTS)
def batch_mass_matrix(p, Q, OUT):  # type: ignore[no-untyped-def]
    p, Q, OUT = borrowed((p, Q, OUT))
    owner = workspace(n_of(p))
    K, _ = borrowed(owner)
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], K)
        mass_matrix_from_kin(p, K, OUT[k])
    release(owner)


@_jit(**_OPTS)
def batch_nonlinear_terms(p, Q, QD, OUT):  # type: ignore[no-untyped-def]
    p, Q, QD, OUT = borrowed((p, Q, QD, OUT))
    owner = workspace(n_of(p))
    K, _ = borrowed(owner)
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], K)
        angular_rates(p, QD[k], K)
        bias_from_kin(p, K, OUT[k])
    release(owner)


@_jit(**_OPTS)
def batch_points(p, Q, X, COM):  # type: ignore[no-untyped-def]
    """End-effector positions X (N, 2) and system CoMs COM (N, 2): one driver for both."""
    p, Q, X, COM = borrowed((p, Q, X, COM))
    n = n_of(p)
    owner = workspace(n)
    K, _ = borrowed(owner)
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], K)
        X[k, 0] = K[PX, n + 1]
        X[k, 1] = K[PY, n + 1]
        center_of_mass_into(p, K, COM[k])
    release(owner)


@_jit(**_OPTS)
def batch_end_effector_jacobian(p, Q, JAC):  # type: ignore[no-untyped-def]
    p, Q, JAC = borrowed((p, Q, JAC))
    n = n_of(p)
    owner = workspace(n)
    K, _ = borrowed(owner)
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], K)
        point_jacobian(p, K, K[PX, n + 1], K[PY, n + 1], JAC[k])
    release(owner)


@_jit(**_OPTS)
def batch_reduced(p, Q, QDM, JS, HS, CS, QDB):  # type: ignore[no-untyped-def]
    p, Q, QDM, JS, HS, CS, QDB = borrowed((p, Q, QDM, JS, HS, CS, QDB))
    owner = workspace(n_of(p))
    K, M = borrowed(owner)
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], K)
        reduced_from_kin(p, QDM[k], K, M, JS[k], HS[k], CS[k], QDB[k], QDM[k, :0])
    release(owner)


@_jit(**_OPTS)
def batch_momentum(p, Q, QD, OUT):  # type: ignore[no-untyped-def]
    p, Q, QD, OUT = borrowed((p, Q, QD, OUT))
    owner = workspace(n_of(p))
    ws = borrowed(owner)
    for k in range(Q.shape[0]):
        momentum_into(p, Q[k], QD[k], OUT[k], ws)
    release(owner)


@_jit(**_OPTS)
def batch_kinetic_energy(p, Q, QD, OUT):  # type: ignore[no-untyped-def]
    p, Q, QD, OUT = borrowed((p, Q, QD, OUT))
    owner = workspace(n_of(p))
    ws = borrowed(owner)
    for k in range(Q.shape[0]):
        OUT[k] = kinetic_energy_of(p, Q[k], QD[k], ws)
    release(owner)
