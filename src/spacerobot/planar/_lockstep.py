"""Compiled lockstep closed loop: B planar runs of one structure advance together.

The single-run loop of :mod:`spacerobot.planar._loop` uses one float64 lane of the
CPU's vector registers. Here B runs (lanes) of the same structure (robot size n, controller
type, network size L, table length, log layout) are integrated together: every per-run
quantity carries the lane index as its last, contiguous axis (structure of arrays), and every
statement of the single-run kernel becomes a loop over the lanes, innermost, which LLVM
vectorizes into packed instructions (``vmulpd``, ``vaddpd``, ... on ymm registers with AVX2).
Everything but the structure differs per lane: gains, true and nominal parameters, tables,
faults, torque limits, thresholds, steps, initial states.

Bit identity
------------
Each lane performs the floating-point operations of the single-run kernel in the same order:
the same expressions, accumulators that start from the same value and add the same terms in
the same order, the same library calls (``cos``, ``sin``, ``tanh``; left scalar by LLVM, as
numba has no vector math library unless Intel SVML is installed) and no ``fastmath`` (so no
reassociation and no contraction into FMA: the packed code has none, see
``benchmarks/RESULTS.md``). The results equal the single-run kernel's bit for bit, whatever
the batch, the lane and B; ``tests/simulation/test_lockstep.py`` checks it.

Stops
-----
A lane that stops (singularity, NaN, divergence, aborting torque limit, or the end) has its
status, rows logged, steps done and final state recorded at that moment, exactly as the
single-run kernel returns them; its log rows are complete by then. The lane then idles on its
initial state until the batch ends (its arithmetic stays finite and cheap, and what it writes
lies past its recorded rows), while the other lanes go on.

Aliasing and structure
----------------------
A vectorized lane loop is only fast when LLVM knows that what it stores does not overlap what
it loads. Numba does not say so, so LLVM either versions each loop with run-time overlap checks
or gives up (measured: 2.4x slower lane loops, and "too many memory checks" where a loop
writes several rows of one array). The stage functions (``_LANE``: the plant's kinematics, the
nominal model, the network, the command, the plant's dynamics, ...) are compiled with numba's
internal ``noalias`` flag (every pointer argument ``noalias``, as C's ``restrict``), enabled by
:func:`_noalias_option`, and take the rows of the workspace they write as separate arguments
(tuples of rows are flattened into arguments too). The contract: no two array arguments of a
stage overlap in memory that the stage writes, and only borrowed views (no reference counts to
update) are passed. Where numba lacks the flag, the stages compile without it: the same
results, slower. The small helpers (``_SEQ``) are inlined by numba into the stages, and the
stages' compositions (the right-hand side, the RK4 loop) into the kernels: each numba
function costs about 0.3 s of compilation, and numba re-optimizes every callee in each
caller's module, so the call tree is kept flat. Each controller family (the CNN L2 law with
the exact dqbar/dt, with the command filter, the baselines) is a kernel of its own, compiled
on first use.

Layouts (lane axis last, B lanes)
---------------------------------
Parameters ``PT``, ``PN`` (4 n + 4, B); ``CP`` (CP_SIZE, B); ``IP`` (IP_SIZE, B); ``SO``
(SO_SIZE, B); tables ``REF`` (J, 4, 2, U), ``TAUD``, ``EFF``, ``BIAS`` (J, n, U) on the stage grid
of the single-run kernel, with ``TI`` (3, B) giving each lane's column (tables shared by lanes
are stored once and each stage gathers the lanes' rows); states ``X0`` (N, B); log ``LOG``
(rows, width, B); outputs ``OUT`` (3, B) int64 (status, rows logged, steps done) and ``XF``
(N, B) (final states). The workspace mirrors the single-run one with a lane axis appended,
plus ``S`` (S_ROWS, B): the per-lane scalars of one right-hand side (the single-run kernel
keeps them in registers). The log row is written lane by lane by the single-run kernel's own
``_log_row`` (compiled and cached once for both) from contiguous copies.

Glossary
--------
As :mod:`spacerobot.planar._loop`; b is the lane index, B the number of lanes.

References
----------
Zhang et al. (2015), eqs. (8) to (18); design notes (``docs/design.md``) sections 2.4, 2.5 and 2.8.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from spacerobot.planar import _loop as _cl
from spacerobot.planar._kernels import (
    COS,
    CX,
    CY,
    K_ROWS,
    M_SLOTS,
    MH,
    MHD,
    MLC,
    MX,
    MXD,
    OM,
    PHI,
    PX,
    PY,
    QDF,
    SIN,
    VCX,
    VCY,
    VEC,
    VPX,
    VPY,
    borrowed,
    release,
)
from spacerobot.planar._loop import (
    R_J0,
    R_JD,
    R_M0,
    R_SLOTS,
    V_C0,
    V_F2,
    V_FLAG,
    V_NX,
    V_NXD,
    V_QBAR,
    V_QBD,
    V_QDB,
    V_QDD,
    V_ROWS,
    V_TAU,
    V_TAUA,
    V_TAUM,
    V_TH,
    V_THD,
    V_U,
    V_XDOT,
    V_XE,
    V_Z2,
)
from spacerobot.planar.layout import (
    CP_ETA1,
    CP_ETA2,
    CP_FILTER,
    CP_K1,
    CP_K2,
    CP_KD,
    CP_KIND,
    CP_KP,
    CP_NETWORKS,
    CP_ORDER,
    CP_RHO1,
    CP_TAU_F,
    CP_XI1,
    CP_XI2,
    IP_A,
    IP_CX,
    IP_CY,
    IP_KIND,
    IP_QD,
    IP_R,
    IP_V,
    IP_Z1,
    IP_Z1D,
)
from spacerobot.simulation._shared import (
    SO_DIV_STATE,
    SO_DIV_Z1,
    SO_DT,
    SO_LIMIT_ABORT,
    SO_SING,
    SO_TAU_LIMIT,
    ST_DIV,
    ST_LIMIT,
    ST_NAN,
    ST_OK,
    ST_SING,
)

__all__ = ["lanes_for_machine", "run"]


def _noalias_option() -> dict[str, bool]:
    """``{"noalias": True}`` where numba's CPU target can take its internal ``noalias`` flag.

    numba compiles with that flag internally (its parallel loops) but does not expose it as a
    ``jit`` option; this registers the option once (numba >= 0.59 keeps its target options in
    ``numba.core.cpu.CPUTargetOptions``). Elsewhere it returns ``{}``: the same code, compiled
    without the aliasing information.
    """
    try:
        from numba.core import cpu, options

        target = cpu.CPUTargetOptions
        mapping = options.TargetOptions.Mapping
    except (ImportError, AttributeError):
        return {}
    if not isinstance(getattr(target, "noalias", None), mapping):
        target.noalias = mapping("noalias")
    return {"noalias": True}


Array = NDArray[np.float64]

# numba's type stubs know neither no_cpython_wrapper nor no_cfunc_wrapper: decorate through Any
_jit: Callable[..., Any] = njit
_OPTS = {
    "cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False,
    "no_cfunc_wrapper": True,
}  # fmt: skip
# helpers called only from compiled code, on borrowed, pairwise disjoint arguments
_INNER = {**_OPTS, "no_cpython_wrapper": True}
_LANE = {**_INNER, **_noalias_option()}
# compositions of lane helpers without loops of their own: inlined by numba into :func:`run`,
# so that LLVM optimizes them once, there
_SEQ = {**_INNER, "inline": "always"}

# per-lane scalars of one right-hand side: rows of S
(
    S_I00, S_I01, S_I11, S_MANIP, S_Z10, S_Z11, S_F10, S_F11, S_W0, S_W1, S_S0, S_S1, S_VD0,
    S_VD1, S_NZ2, S_A00, S_A01, S_A11, S_AX, S_AY, S_FX, S_FY, S_W, S_A, S_T, S_BIG, S_EQ,
    S_COL,
) = range(28)  # fmt: skip
S_ROWS = S_COL + 3  # S_COL .. S_COL + 2: a 3-vector
# extra row of the vector table: dT_k/dx of the Chebyshev basis (the single-run kernel keeps it
# in registers)
V_DT = V_ROWS
V_LANE_ROWS = V_ROWS + 1


def lanes_for_machine(doubles_per_vector: int | None = None) -> int:
    """B, the lanes of one lockstep batch on this machine: 4 vectors, within 4..16.

    Parameters
    ----------
    doubles_per_vector : int, optional
        float64 values per SIMD register; by default from the host CPU's features as llvmlite
        reports them (AVX-512: 8, AVX/AVX2: 4, else 2).

    Returns
    -------
    int
        ``min(16, max(4, 4 * doubles_per_vector))``: 16 with AVX2. Measured on AVX2
        (``benchmarks/RESULTS.md``): a lane loop's entry costs about as much as four vectors
        of work, so the kernel's speed-up over the single-run kernel grows with B (4: 1.0x,
        8: 1.8x, 12: 2.2x, 16: 2.7x); 32 lanes ran the kernel alone faster (3.4x) but saved
        about 5 % of a study's CPU time for 18 % more memory, and issue 13 caps B at 16.
    """
    if doubles_per_vector is None:
        doubles_per_vector = _host_doubles_per_vector()
    return min(16, max(4, 4 * doubles_per_vector))


def _host_doubles_per_vector() -> int:
    import llvmlite.binding as llvm

    try:
        features = llvm.get_host_cpu_features()
    except RuntimeError:  # no feature list on this host: assume the baseline
        return 2
    if features.get("avx512f"):
        return 8
    if features.get("avx"):
        return 4
    return 2


# --------------------------------------------------------------------------- kinematics
# Helpers (``_SEQ``) are inlined by numba into the stage functions (``_LANE``, compiled with
# ``noalias``) that call them; the stages take the workspace rows they touch as separate
# arguments (tuples of rows are flattened into arguments too).


@_jit(**_SEQ)
def _angle_sums(p, x, phi):  # type: ignore[no-untyped-def]
    """Absolute angles phi_0..phi_n into ``phi`` (n + 1, B), as ``angles_into``."""
    n = (p.shape[0] - 4) // 4
    B = x.shape[1]
    for b in range(B):
        phi[0, b] = x[2, b]
        phi[1, b] = x[2, b] + p[1, b] + x[3, b]
    for i in range(2, n + 1):
        for b in range(B):
            phi[i, b] = phi[i - 1, b] + x[2 + i, b]


@_jit(**_SEQ)
def _points(p, x, ca, sa, px, py, cx, cy):  # type: ignore[no-untyped-def]
    """Pivots and CoMs from the base position and the angles' cosines and sines."""
    n = (p.shape[0] - 4) // 4
    B = x.shape[1]
    for b in range(B):
        px[0, b] = x[0, b]
        py[0, b] = x[1, b]
        cx[0, b] = x[0, b]
        cy[0, b] = x[1, b]
        px[1, b] = x[0, b] + p[0, b] * ca[0, b]
        py[1, b] = x[1, b] + p[0, b] * sa[0, b]
    for i in range(1, n + 1):
        for b in range(B):
            ai = p[2 * n + 3 + i, b]
            li = ai + p[3 * n + 3 + i, b]
            cx[i, b] = px[i, b] + ai * ca[i, b]
            cy[i, b] = py[i, b] + ai * sa[i, b]
            px[i + 1, b] = px[i, b] + li * ca[i, b]
            py[i + 1, b] = py[i, b] + li * sa[i, b]


@_jit(**_SEQ)
def _rates(n, qd, om):  # type: ignore[no-untyped-def]
    """Absolute angular rates into ``om`` (n + 1, B), as ``angular_rates``."""
    B = qd.shape[1]
    for b in range(B):
        om[0, b] = qd[2, b]
    for i in range(1, n + 1):
        for b in range(B):
            om[i, b] = om[i - 1, b] + qd[2 + i, b]


@_jit(**_LANE)
def _plant_kinematics(p, x, kt, xe, xdot):  # type: ignore[no-untyped-def]
    """The plant at q = x[:d]: angles, pivots, CoMs and rates into the rows ``kt`` =
    (phi, ca, sa, px, py, cx, cy, om); the measured x and xdot = J qd (2, B), as ``_measure``."""
    phi, ca, sa, px, py, cx, cy, om = kt
    n = (p.shape[0] - 4) // 4
    d = 3 + n
    B = x.shape[1]
    _angle_sums(p, x, phi)
    for i in range(n + 1):
        for b in range(B):
            ca[i, b] = np.cos(phi[i, b])
            sa[i, b] = np.sin(phi[i, b])
    _points(p, x, ca, sa, px, py, cx, cy)
    _rates(n, x[d : 2 * d], om)
    for b in range(B):
        xe[0, b] = px[n + 1, b]
        xe[1, b] = py[n + 1, b]
        xdot[0, b] = x[d, b]
        xdot[1, b] = x[d + 1, b]
    for k in range(n + 1):
        for b in range(B):
            xdot[0, b] -= x[d + 2 + k, b] * (xe[1, b] - py[k, b])
            xdot[1, b] += x[d + 2 + k, b] * (xe[0, b] - px[k, b])


@_jit(**_LANE)
def _nominal_kinematics(pt, pn, x, kt, kn, eq):  # type: ignore[no-untyped-def]
    """The nominal model's angles, pivots and CoMs into the rows ``kn`` (as ``kt``): the
    angles' cosines and sines are copied from the plant's where the mount angles agree
    (``eq`` 1.0), computed otherwise, as in ``_nominal_model``."""
    phit, cat, sat = kt[0], kt[1], kt[2]
    phi, ca, sa, px, py, cx, cy = kn[0], kn[1], kn[2], kn[3], kn[4], kn[5], kn[6]
    n = (pn.shape[0] - 4) // 4
    B = x.shape[1]
    _angle_sums(pn, x, phi)
    for b in range(B):
        eq[b] = 1.0 if pn[1, b] == pt[1, b] else 0.0
    for i in range(n + 1):
        for b in range(B):
            if eq[b] != 0.0:
                phi[i, b] = phit[i, b]
                ca[i, b] = cat[i, b]
                sa[i, b] = sat[i, b]
            else:
                ca[i, b] = np.cos(phi[i, b])
                sa[i, b] = np.sin(phi[i, b])
    _points(pn, x, ca, sa, px, py, cx, cy)


# --------------------------------------------------------------------------- inertia and bias


@_jit(**_LANE)
def _mass_matrix(p, px, py, cx, cy, H):  # type: ignore[no-untyped-def]
    """Generalized inertia H (d, d, B) from filled kinematics, as ``mass_matrix_from_kin``."""
    n = (p.shape[0] - 4) // 4
    d = 3 + n
    B = H.shape[2]
    for r in range(d):
        for s in range(d):
            for b in range(B):
                H[r, s, b] = 0.0
    for i in range(n + 1):
        for b in range(B):
            H[0, 0, b] += p[2 + i, b]  # the total mass, summed as mtot
        for k in range(i + 1):
            for b in range(B):
                mi = p[2 + i, b]
                H[0, 2 + k, b] -= mi * (cy[i, b] - py[k, b])
                H[1, 2 + k, b] += mi * (cx[i, b] - px[k, b])
            for j in range(k + 1):
                for b in range(B):
                    dkx = cx[i, b] - px[k, b]
                    dky = cy[i, b] - py[k, b]
                    djx = cx[i, b] - px[j, b]
                    djy = cy[i, b] - py[j, b]
                    H[2 + j, 2 + k, b] += p[2 + i, b] * (djx * dkx + djy * dky) + p[3 + n + i, b]
    for b in range(B):
        H[1, 1, b] = H[0, 0, b]
    for r in range(d):
        for s in range(r):
            for b in range(B):
                H[r, s, b] = H[s, r, b]


@_jit(**_LANE)
def _bias(p, px, py, cx, cy, om, c, acc):  # type: ignore[no-untyped-def]
    """Coriolis and centrifugal vector c (d, B), as ``bias_from_kin``; acc = (ax, ay, fx, fy)
    (rows (B,)): the running pivot acceleration and the body force."""
    ax, ay, fx, fy = acc
    n = (p.shape[0] - 4) // 4
    d = 3 + n
    B = c.shape[1]
    for r in range(d):
        for b in range(B):
            c[r, b] = 0.0
    for b in range(B):
        ax[b] = 0.0
        ay[b] = 0.0
    for i in range(n + 1):
        for b in range(B):
            w2 = om[i, b] * om[i, b]
            mi = p[2 + i, b]
            f0 = mi * (ax[b] - w2 * (cx[i, b] - px[i, b]))
            f1 = mi * (ay[b] - w2 * (cy[i, b] - py[i, b]))
            c[0, b] += f0
            c[1, b] += f1
            fx[b] = f0
            fy[b] = f1
            ax[b] -= w2 * (px[i + 1, b] - px[i, b])
            ay[b] -= w2 * (py[i + 1, b] - py[i, b])
        for j in range(i + 1):
            for b in range(B):
                c[2 + j, b] += (cx[i, b] - px[j, b]) * fy[b] - (cy[i, b] - py[j, b]) * fx[b]


# --------------------------------------------------------------------------- linear algebra


@_jit(**_LANE)
def _cholesky(A, L, d):  # type: ignore[no-untyped-def]
    """Lower Cholesky factor of the leading d x d block of A into L, as ``cholesky``."""
    B = A.shape[2]
    for j in range(d):
        for b in range(B):
            L[j, j, b] = A[j, j, b]
        for k in range(j):
            for b in range(B):
                L[j, j, b] -= L[j, k, b] * L[j, k, b]
        for b in range(B):
            L[j, j, b] = np.sqrt(L[j, j, b])
        for i in range(j + 1, d):
            for b in range(B):
                L[i, j, b] = A[i, j, b]
            for k in range(j):
                for b in range(B):
                    L[i, j, b] -= L[i, k, b] * L[j, k, b]
            for b in range(B):
                L[i, j, b] = L[i, j, b] / L[j, j, b]
        for i in range(j):
            for b in range(B):
                L[i, j, b] = 0.0


@_jit(**_LANE)
def _cholesky_solve(L, v, d):  # type: ignore[no-untyped-def]
    """Solve (L L^T) y = v in place for the leading d entries of v, as ``cholesky_solve``."""
    B = v.shape[1]
    for i in range(d):
        for k in range(i):
            for b in range(B):
                v[i, b] -= L[i, k, b] * v[k, b]
        for b in range(B):
            v[i, b] = v[i, b] / L[i, i, b]
    for i in range(d - 1, -1, -1):
        for k in range(i + 1, d):
            for b in range(B):
                v[i, b] -= L[k, i, b] * v[k, b]
        for b in range(B):
            v[i, b] = v[i, b] / L[i, i, b]


# --------------------------------------------------------------------------- reduced model


@_jit(**_SEQ)
def _base_elimination(n, H, Lc, X, col):  # type: ignore[no-untyped-def]
    """X = Hb^-1 Hbm (3, n, B) and the factor of Hb, as ``base_elimination`` (col: (3, B))."""
    B = H.shape[2]
    three = n - n + 3  # an int64, not a literal 3: one compiled version of the solvers
    _cholesky(H, Lc, three)
    for k in range(n):
        for r in range(3):
            for b in range(B):
                col[r, b] = H[r, 3 + k, b]
        _cholesky_solve(Lc, col, three)
        for r in range(3):
            for b in range(B):
                X[r, k, b] = col[r, b]


@_jit(**_SEQ)
def _reduced_terms(n, px, py, H, X, qd_m, Jstar, Hstar, qd_b, qd):  # type: ignore[no-untyped-def]
    """J* = J_m - J_b X (2, n, B), H* = H_m - H_bm^T X (n, n, B), the zero-momentum base
    rates -X qd_m (3, B) into qd_b and the full rate vector into qd (d, B)."""
    B = X.shape[2]
    for k in range(n):
        for b in range(B):
            xe = px[n + 1, b]
            ye = py[n + 1, b]
            jx = -(ye - py[1 + k, b])
            jy = xe - px[1 + k, b]
            Jstar[0, k, b] = jx - X[0, k, b] + (ye - py[0, b]) * X[2, k, b]
            Jstar[1, k, b] = jy - X[1, k, b] - (xe - px[0, b]) * X[2, k, b]
    for j in range(n):
        for k in range(n):
            for b in range(B):
                Hstar[j, k, b] = H[3 + j, 3 + k, b]
            for r in range(3):
                for b in range(B):
                    Hstar[j, k, b] -= H[r, 3 + j, b] * X[r, k, b]
    for r in range(3):
        for b in range(B):
            qd_b[r, b] = 0.0
        for k in range(n):
            for b in range(B):
                qd_b[r, b] -= X[r, k, b] * qd_m[k, b]
        for b in range(B):
            qd[r, b] = qd_b[r, b]
    for k in range(n):
        for b in range(B):
            qd[3 + k, b] = qd_m[k, b]


@_jit(**_SEQ)
def _inverse_gram(J, a, inv):  # type: ignore[no-untyped-def]
    """A^-1 entries and sqrt(det A) for A = J J^T, as ``_inverse_gram``: a = (a00, a01, a11)
    scratch, inv = (i00, i01, i11, manip) out (rows (B,))."""
    a00, a01, a11 = a
    i00, i01, i11, manip = inv
    B = J.shape[2]
    for b in range(B):
        a00[b] = 0.0
        a01[b] = 0.0
        a11[b] = 0.0
    for k in range(J.shape[1]):
        for b in range(B):
            a00[b] += J[0, k, b] * J[0, k, b]
            a01[b] += J[0, k, b] * J[1, k, b]
            a11[b] += J[1, k, b] * J[1, k, b]
    for b in range(B):
        det = a00[b] * a11[b] - a01[b] * a01[b]
        i00[b] = a11[b] / det
        i01[b] = -a01[b] / det
        i11[b] = a00[b] / det
        manip[b] = np.sqrt(max(det, 0.0))


@_jit(**_LANE)
def _nominal_model(p, x, kn, mn, J0, M0, c0, qd_b, col, acc, a, inv):  # type: ignore[no-untyped-def]
    """J0, M0, c0 and the zero-momentum base rates of the nominal model at x (design notes section 1.9), as
    ``_nominal_model``'s ``reduced_from_kin``, then A^-1 and |det J_G0| as ``_inverse_gram``.

    ``kn`` = (phi, ca, sa, px, py, cx, cy, om, qdf, vec) rows of the nominal table (angles to
    CoMs filled), ``mn`` = (H, Lc, X) slots; ``col`` (3, B); ``acc``, ``a``, ``inv`` as in
    :func:`_bias` and :func:`_inverse_gram`.
    """
    px, py, cx, cy, om, qdf, vec = kn[3], kn[4], kn[5], kn[6], kn[7], kn[8], kn[9]
    H, Lc, X = mn
    n = (p.shape[0] - 4) // 4
    d = 3 + n
    B = x.shape[1]
    _mass_matrix(p, px, py, cx, cy, H)
    _base_elimination(n, H, Lc, X, col)
    _reduced_terms(n, px, py, H, X, x[d + 3 : 2 * d], J0, M0, qd_b, qdf)
    _rates(n, qdf, om)
    _bias(p, px, py, cx, cy, om, vec, acc)
    for k in range(n):
        for b in range(B):
            c0[k, b] = vec[3 + k, b]
        for r in range(3):
            for b in range(B):
                c0[k, b] -= X[r, k, b] * vec[r, b]
    _inverse_gram(J0, a, inv)


@_jit(**_SEQ)
def _generalized_jacobian_rate(p, qd, kn, vel, mn, Jd, w, col):  # type: ignore[no-untyped-def]
    """dJ*/dt (2, n, B) along qd, as ``generalized_jacobian_rate``, after
    :func:`_nominal_model` (``kn`` rows, ``mn`` = (Lc, X, Hd, Xd) slots, ``vel`` = (vpx, vpy,
    vcx, vcy) rows; w (B,) and col (3, B) scratch)."""
    px, py, cx, cy = kn[3], kn[4], kn[5], kn[6]
    vpx, vpy, vcx, vcy = vel
    Lc, X, Hd, Xd = mn
    n = (p.shape[0] - 4) // 4
    d = 3 + n
    B = qd.shape[1]
    for b in range(B):
        vpx[0, b] = qd[0, b]
        vpy[0, b] = qd[1, b]
        w[b] = 0.0
    for i in range(n + 1):
        for b in range(B):
            w[b] += qd[2 + i, b]
            vcx[i, b] = vpx[i, b] - w[b] * (cy[i, b] - py[i, b])
            vcy[i, b] = vpy[i, b] + w[b] * (cx[i, b] - px[i, b])
            vpx[i + 1, b] = vpx[i, b] - w[b] * (py[i + 1, b] - py[i, b])
            vpy[i + 1, b] = vpy[i, b] + w[b] * (px[i + 1, b] - px[i, b])
    for r in range(3):
        for c in range(d):
            for b in range(B):
                Hd[r, c, b] = 0.0
    for i in range(n + 1):
        for k in range(i + 1):
            for b in range(B):
                mi = p[2 + i, b]
                d0x = cx[i, b] - px[0, b]
                d0y = cy[i, b] - py[0, b]
                v0x = vcx[i, b] - vpx[0, b]
                v0y = vcy[i, b] - vpy[0, b]
                dvx = vcx[i, b] - vpx[k, b]
                dvy = vcy[i, b] - vpy[k, b]
                Hd[0, 2 + k, b] -= mi * dvy
                Hd[1, 2 + k, b] += mi * dvx
                dkx = cx[i, b] - px[k, b]
                dky = cy[i, b] - py[k, b]
                Hd[2, 2 + k, b] += mi * (v0x * dkx + v0y * dky + d0x * dvx + d0y * dvy)
    for b in range(B):
        Hd[2, 0, b] = Hd[0, 2, b]
        Hd[2, 1, b] = Hd[1, 2, b]
    for k in range(n):
        for r in range(3):
            for b in range(B):
                col[r, b] = Hd[r, 3 + k, b]
            for c in range(3):
                for b in range(B):
                    col[r, b] -= Hd[r, c, b] * X[c, k, b]
        _cholesky_solve(Lc, col, n - n + 3)  # an int64, see _base_elimination
        for r in range(3):
            for b in range(B):
                Xd[r, k, b] = col[r, b]
    for k in range(n):
        for b in range(B):
            xe = px[n + 1, b]
            ye = py[n + 1, b]
            vx = vpx[n + 1, b]
            vy = vpy[n + 1, b]
            Jd[0, k, b] = (
                -(vy - vpy[1 + k, b]) + (vy - vpy[0, b]) * X[2, k, b] - Xd[0, k, b]
                + (ye - py[0, b]) * Xd[2, k, b]
            )  # fmt: skip
            Jd[1, k, b] = (
                (vx - vpx[1 + k, b]) - (vx - vpx[0, b]) * X[2, k, b] - Xd[1, k, b]
                - (xe - px[0, b]) * Xd[2, k, b]
            )  # fmt: skip


# --------------------------------------------------------------------------- network input


@_jit(**_SEQ)
def _angle_channels(n, x, ca, sa, om, X, Xd, velocity_free):  # type: ignore[no-untyped-def]
    """The cos/sin channels of theta0 and q_i (and, ``velocity_free``, of the absolute link
    angles) and their rates, as ``channels_from_kin``; returns the next channel index."""
    d = 3 + n
    B = x.shape[1]
    for b in range(B):
        X[0, b] = ca[0, b]
        X[1, b] = sa[0, b]
        Xd[0, b] = -sa[0, b] * x[d + 2, b]
        Xd[1, b] = ca[0, b] * x[d + 2, b]
    i = 2
    for k in range(n):
        for b in range(B):
            c = np.cos(x[3 + k, b])
            s = np.sin(x[3 + k, b])
            X[i, b] = c
            X[i + 1, b] = s
            Xd[i, b] = -s * x[d + 3 + k, b]
            Xd[i + 1, b] = c * x[d + 3 + k, b]
        i += 2
    if velocity_free:
        for k in range(1, n + 1):
            for b in range(B):
                X[i, b] = ca[k, b]
                X[i + 1, b] = sa[k, b]
                Xd[i, b] = -sa[k, b] * om[k, b]
                Xd[i + 1, b] = ca[k, b] * om[k, b]
            i += 2
    return i


@_jit(**_SEQ)
def _error_channels(ip, i, xe, xdot, ref, X, Xd):  # type: ignore[no-untyped-def]
    """The channels tanh(z1 / z1_scale) and their rates at i, i + 1."""
    for a in range(2):
        for b in range(X.shape[1]):
            s = ip[IP_Z1, b]
            th = np.tanh((xe[a, b] - ref[0, a, b]) / s)
            X[i + a, b] = th
            Xd[i + a, b] = (1.0 - th * th) * (xdot[a, b] - ref[1, a, b]) / s


@_jit(**_SEQ)
def _reference_channels(ip, i, ref, X, Xd, velocity_free):  # type: ignore[no-untyped-def]
    """(x_d - c)/R, xdot_d/(R omega) (and for the "velocity" map xddot_d/(R omega^2)) from
    channel i + 2 on, as ``_task_channels``."""
    for a in range(2):
        for b in range(X.shape[1]):
            R = ip[IP_R, b]
            V = ip[IP_V, b]
            X[i + 2 + a, b] = (ref[0, a, b] - (ip[IP_CX, b] if a == 0 else ip[IP_CY, b])) / R
            Xd[i + 2 + a, b] = ref[1, a, b] / R
            X[i + 4 + a, b] = ref[1, a, b] / V
            Xd[i + 4 + a, b] = ref[2, a, b] / V
            if not velocity_free:
                X[i + 6 + a, b] = ref[2, a, b] / ip[IP_A, b]
                Xd[i + 6 + a, b] = 0.0


@_jit(**_SEQ)
def _channels_velocity_free(ip, n, x, ca, sa, om, xe, xdot, ref, X, Xd):  # type: ignore[no-untyped-def]
    """The network input X and its rate Xd (p, B) of the "velocity_free" map, as
    ``channels_from_kin`` (the plant's angle cosines, sines and rates in ca, sa, om)."""
    i = _angle_channels(n, x, ca, sa, om, X, Xd, True)
    _error_channels(ip, i, xe, xdot, ref, X, Xd)
    i += 2
    for b in range(X.shape[1]):
        R = ip[IP_R, b]
        X[i, b] = (xe[0, b] - ip[IP_CX, b]) / R
        X[i + 1, b] = (xe[1, b] - ip[IP_CY, b]) / R
        Xd[i, b] = xdot[0, b] / R
        Xd[i + 1, b] = xdot[1, b] / R
    _reference_channels(ip, i, ref, X, Xd, True)


@_jit(**_SEQ)
def _channels(ip, n, x, ca, sa, om, xe, xdot, ref, X, Xd):  # type: ignore[no-untyped-def]
    """The network input X (and, for the "velocity_free" map, its rate Xd) of either input
    map, as ``channels_from_kin`` (the command-filter kernel)."""
    if ip[IP_KIND, 0] == 0.0:
        _channels_velocity_free(ip, n, x, ca, sa, om, xe, xdot, ref, X, Xd)
        return
    d = 3 + n
    B = x.shape[1]
    i = _angle_channels(n, x, ca, sa, om, X, Xd, False)
    for k in range(n):
        for b in range(B):
            X[i, b] = np.tanh(x[d + 3 + k, b] / ip[IP_QD, b])
            Xd[i, b] = 0.0
        i += 1
    _error_channels(ip, i, xe, xdot, ref, X, Xd)
    i += 2
    for b in range(B):
        X[i, b] = np.tanh((xdot[0, b] - ref[1, 0, b]) / ip[IP_Z1D, b])
        X[i + 1, b] = np.tanh((xdot[1, b] - ref[1, 1, b]) / ip[IP_Z1D, b])
        Xd[i, b] = 0.0
        Xd[i + 1, b] = 0.0
    _reference_channels(ip, i, ref, X, Xd, False)


@_jit(**_SEQ)
def _basis(X, order, theta, p):  # type: ignore[no-untyped-def]
    """Theta(X) (L, B) for the first p inputs, as ``basis_into``."""
    B = X.shape[1]
    for b in range(B):
        theta[0, b] = 1.0
    for j in range(p):
        base = 1 + j * order
        for b in range(B):
            theta[base, b] = X[j, b]
        for k in range(1, order):
            for b in range(B):
                tkm1 = 1.0 if k == 1 else theta[base + k - 2, b]
                theta[base + k, b] = 2.0 * X[j, b] * theta[base + k - 1, b] - tkm1


@_jit(**_SEQ)
def _basis_rate(X, Xd, order, theta, thetad, dT, p):  # type: ignore[no-untyped-def]
    """Theta(X) and its rate (L, B), as ``basis_rate_into`` (dT: the T'_k, (L, B))."""
    B = X.shape[1]
    for b in range(B):
        theta[0, b] = 1.0
        thetad[0, b] = 0.0
    for j in range(p):
        base = 1 + j * order
        for b in range(B):
            theta[base, b] = X[j, b]
            dT[base, b] = 1.0
            thetad[base, b] = 1.0 * Xd[j, b]
        for k in range(1, order):
            for b in range(B):
                x = X[j, b]
                tk = theta[base + k - 1, b]
                dk = dT[base + k - 1, b]
                tkm1 = 1.0 if k == 1 else theta[base + k - 2, b]
                dkm1 = 0.0 if k == 1 else dT[base + k - 2, b]
                tkp1 = 2.0 * x * tk - tkm1
                dkp1 = 2.0 * tk + 2.0 * x * dk - dkm1
                theta[base + k, b] = tkp1
                dT[base + k, b] = dkp1
                thetad[base + k, b] = dkp1 * Xd[j, b]


# --------------------------------------------------------------------------- CNN L2 law


@_jit(**_SEQ)
def _w1_pass(cp, L, o1, x, dx, xe, xdot, ref, theta, thetad, e, g1, l1):  # type: ignore[no-untyped-def]
    """z1, vd = -k1 z1dot + xddot_d, then (with networks) f1_hat = W1^T Theta, law (17) into
    dx and vd -= d(W1^T Theta)/dt, in one pass over W1 (``_virtual_command``, ``_cnn_law`` and
    ``_adaptation`` make the same operations in two passes). e = (z10, z11, f10, f11, vd0,
    vd1) out; g1 = 1/xi1 and l1 = eta1 |z1|^2 scratch (rows (B,))."""
    z10, z11, f10, f11, vd0, vd1 = e
    B = x.shape[1]
    for b in range(B):
        k1 = cp[CP_K1, b]
        z10[b] = xe[0, b] - ref[0, 0, b]
        z11[b] = xe[1, b] - ref[0, 1, b]
        vd0[b] = -k1 * (xdot[0, b] - ref[1, 0, b]) + ref[2, 0, b]
        vd1[b] = -k1 * (xdot[1, b] - ref[1, 1, b]) + ref[2, 1, b]
        f10[b] = 0.0
        f11[b] = 0.0
        g1[b] = 1.0 / cp[CP_XI1, b]
        l1[b] = cp[CP_ETA1, b] * (z10[b] * z10[b] + z11[b] * z11[b])
    if cp[CP_NETWORKS, 0] == 0.0:
        for i in range(2 * L):
            for b in range(B):
                dx[o1 + i, b] = 0.0
        return
    for i in range(L):
        for b in range(B):
            th = theta[i, b]
            w0 = x[o1 + 2 * i, b]
            w1 = x[o1 + 2 * i + 1, b]
            f10[b] += w0 * th
            f11[b] += w1 * th
            dw0 = g1[b] * (th * z10[b] - l1[b] * w0)
            dw1 = g1[b] * (th * z11[b] - l1[b] * w1)
            dx[o1 + 2 * i, b] = dw0
            dx[o1 + 2 * i + 1, b] = dw1
            vd0[b] -= dw0 * th + w0 * thetad[i, b]
            vd1[b] -= dw1 * th + w1 * thetad[i, b]


@_jit(**_SEQ)
def _virtual_command(cp, x, ref, J0, e, inv, qbar, z2, ws):  # type: ignore[no-untyped-def]
    """The virtual command qbar = J0^T A^-1 v and z2 = qdot_m - qbar (n, B); ws = (w0, w1,
    s0, s1) out: w = A^-1 v and s_hat = J0 qdot_m - v (eqs. (11) to (16))."""
    z10, z11, f10, f11 = e[0], e[1], e[2], e[3]
    i00, i01, i11 = inv[0], inv[1], inv[2]
    w0, w1, s0, s1 = ws
    n = J0.shape[1]
    d = 3 + n
    B = x.shape[1]
    for b in range(B):
        k1 = cp[CP_K1, b]
        v0 = -k1 * z10[b] + ref[1, 0, b] - f10[b]
        v1 = -k1 * z11[b] + ref[1, 1, b] - f11[b]
        w0[b] = i00[b] * v0 + i01[b] * v1
        w1[b] = i01[b] * v0 + i11[b] * v1
        s0[b] = -v0
        s1[b] = -v1
    for k in range(n):
        for b in range(B):
            qbar[k, b] = J0[0, k, b] * w0[b] + J0[1, k, b] * w1[b]
            z2[k, b] = x[d + 3 + k, b] - qbar[k, b]
    for k in range(n):
        for b in range(B):
            s0[b] += J0[0, k, b] * x[d + 3 + k, b]
            s1[b] += J0[1, k, b] * x[d + 3 + k, b]


@_jit(**_SEQ)
def _w2_pass(cp, n, L, o2, x, dx, theta, z2, f2, nz2, g2, l2):  # type: ignore[no-untyped-def]
    """|z2|^2, then (with networks) law (18) into dx and f2_hat = W2^T Theta into f2 (n, B),
    as ``_adaptation``. Rows (B,): nz2 out, g2 = 1/xi2 and l2 = eta2 |z2|^2 scratch."""
    B = x.shape[1]
    for b in range(B):
        nz2[b] = 0.0
    for k in range(n):
        for b in range(B):
            nz2[b] += z2[k, b] * z2[k, b]
            f2[k, b] = 0.0
    for b in range(B):
        g2[b] = 1.0 / cp[CP_XI2, b]
        l2[b] = cp[CP_ETA2, b] * nz2[b]
    if cp[CP_NETWORKS, 0] == 0.0:
        for i in range(n * L):
            for b in range(B):
                dx[o2 + i, b] = 0.0
        return
    for i in range(L):
        for k in range(n):
            for b in range(B):
                th = theta[i, b]
                w2 = x[o2 + n * i + k, b]
                dx[o2 + n * i + k, b] = g2[b] * (th * z2[k, b] - l2[b] * w2)
                f2[k, b] += w2 * th


@_jit(**_SEQ)
def _adaptive_laws(cp, n, L, x, dx, ref, J0, net, e, inv, ws, sc):  # type: ignore[no-untyped-def]
    """Adaptive laws (17), (18) and the virtual command of law (16), Theta already in
    ``net`` (see :func:`_network_exact`)."""
    xe, xdot, theta, thetad, qbar, z2, f2 = net[0], net[1], net[4], net[5], net[7], net[8], net[9]
    g1, l1, nz2, g2, l2 = sc
    o1 = 2 * (3 + n)
    _w1_pass(cp, L, o1, x, dx, xe, xdot, ref, theta, thetad, e, g1, l1)
    _virtual_command(cp, x, ref, J0, e, inv, qbar, z2, ws)
    _w2_pass(cp, n, L, o1 + 2 * L, x, dx, theta, z2, f2, nz2, g2, l2)


@_jit(**_LANE)
def _network_exact(cp, ip, L, x, dx, kt, ref, J0, net, e, inv, ws, sc):  # type: ignore[no-untyped-def]
    """Network input ("velocity_free" map), basis and its rate, adaptive laws (17), (18) and
    the virtual command of law (16), for option A (the exact dqbar/dt).

    ``kt``: the plant's rows (as :func:`_plant_kinematics`); ``net`` = (xe, xdot, X, Xd,
    theta, thetad, dT, qbar, z2, f2) rows of V; ``e``, ``inv``, ``ws`` as in :func:`_w1_pass`,
    :func:`_inverse_gram` and :func:`_virtual_command`; ``sc`` = (g1, l1, nz2, g2, l2)
    scratch rows.
    """
    xe, xdot, X, Xd, theta, thetad, dT = net[0], net[1], net[2], net[3], net[4], net[5], net[6]
    n = J0.shape[1]
    order = int(cp[CP_ORDER, 0])
    _channels_velocity_free(ip, n, x, kt[1], kt[2], kt[7], xe, xdot, ref, X, Xd)
    _basis_rate(X, Xd, order, theta, thetad, dT, (L - 1) // order)
    _adaptive_laws(cp, n, L, x, dx, ref, J0, net, e, inv, ws, sc)


@_jit(**_LANE)
def _network_filter(cp, ip, L, x, dx, kt, ref, J0, net, e, inv, ws, sc):  # type: ignore[no-untyped-def]
    """:func:`_network_exact` for option B (the command filter): either input map, no basis
    rate."""
    xe, xdot, X, Xd, theta = net[0], net[1], net[2], net[3], net[4]
    n = J0.shape[1]
    order = int(cp[CP_ORDER, 0])
    _channels(ip, n, x, kt[1], kt[2], kt[7], xe, xdot, ref, X, Xd)
    _basis(X, order, theta, (L - 1) // order)
    _adaptive_laws(cp, n, L, x, dx, ref, J0, net, e, inv, ws, sc)


@_jit(**_SEQ)
def _cnn_torque(cp, R4, V6, e, ws):  # type: ignore[no-untyped-def]
    """Control law (16): tau = c0 + M0 (-k2 z2 - J0^T z1 - rho1 J0^T s_hat - f2_hat + dqbar),
    as ``_cnn_torque`` (``R4``, ``V6`` as in :func:`_command_exact`)."""
    J0, M0 = R4[0], R4[1]
    c0, z2, qbd, f2, u, tau = V6[0], V6[1], V6[3], V6[4], V6[5], V6[6]
    z10, z11, s0, s1 = e[0], e[1], ws[2], ws[3]
    n = J0.shape[1]
    B = tau.shape[1]
    for k in range(n):
        for b in range(B):
            u[k, b] = (
                -cp[CP_K2, b] * z2[k, b]
                - (J0[0, k, b] * z10[b] + J0[1, k, b] * z11[b])
                - cp[CP_RHO1, b] * (J0[0, k, b] * s0[b] + J0[1, k, b] * s1[b])
                - f2[k, b]
                + qbd[k, b]
            )
    for j in range(n):
        for b in range(B):
            tau[j, b] = c0[j, b]
        for k in range(n):
            for b in range(B):
                tau[j, b] += M0[j, k, b] * u[k, b]


@_jit(**_LANE)
def _command_exact(cp, pn, x, kn, vel, mn, R4, V6, e, inv, ws, sc):  # type: ignore[no-untyped-def]
    """Option A: dqbar/dt = Jd^T w + J0^T A^-1 (vd - Adot w), as ``_qbar_rate_exact``, then
    control law (16).

    ``R4`` = (J0, M0, Jd) slots; ``V6`` = (c0, z2, qbar, qbd, f2, u, tau) rows of V; ``mn`` =
    (Lc, X, Hd, Xd) slots; ``sc`` = (w, col, jt0, jt1) scratch; the rest as in
    :func:`_network_exact` and :func:`_generalized_jacobian_rate`.
    """
    J0, Jd = R4[0], R4[2]
    qbd = V6[3]
    vd0, vd1 = e[4], e[5]
    i00, i01, i11 = inv[0], inv[1], inv[2]
    w0, w1 = ws[0], ws[1]
    w, col, jt0, jt1 = sc
    n = J0.shape[1]
    d = 3 + n
    B = x.shape[1]
    _generalized_jacobian_rate(pn, x[d : 2 * d], kn, vel, mn, Jd, w, col)
    for b in range(B):
        jt0[b] = 0.0
        jt1[b] = 0.0
    for k in range(n):
        for b in range(B):
            jtw = J0[0, k, b] * w0[b] + J0[1, k, b] * w1[b]
            jdtw = Jd[0, k, b] * w0[b] + Jd[1, k, b] * w1[b]
            jt0[b] += Jd[0, k, b] * jtw + J0[0, k, b] * jdtw
            jt1[b] += Jd[1, k, b] * jtw + J0[1, k, b] * jdtw
    for b in range(B):
        r0 = vd0[b] - jt0[b]
        r1 = vd1[b] - jt1[b]
        jt0[b] = i00[b] * r0 + i01[b] * r1  # now y = A^-1 (vd - Adot w)
        jt1[b] = i01[b] * r0 + i11[b] * r1
    for k in range(n):
        for b in range(B):
            qbd[k, b] = (
                Jd[0, k, b] * w0[b] + Jd[1, k, b] * w1[b] + J0[0, k, b] * jt0[b]
                + J0[1, k, b] * jt1[b]
            )  # fmt: skip
    _cnn_torque(cp, R4, V6, e, ws)


@_jit(**_LANE)
def _command_filter(cp, L, x, dx, R4, V6, e, ws):  # type: ignore[no-untyped-def]
    """Option B: the command filter tau_f dalpha/dt = qbar - alpha, dqbar/dt ~ dalpha/dt, as
    ``_qbar_rate_filter``, then control law (16) (arguments as :func:`_command_exact`)."""
    qbar, qbd = V6[2], V6[3]
    n = R4[0].shape[1]
    o = 2 * (3 + n) + (2 + n) * L
    for k in range(n):
        for b in range(x.shape[1]):
            qbd[k, b] = (qbar[k, b] - x[o + k, b]) / cp[CP_TAU_F, b]
            dx[o + k, b] = qbd[k, b]
    _cnn_torque(cp, R4, V6, e, ws)


@_jit(**_SEQ)
def _cnn_rows(ws):  # type: ignore[no-untyped-def]
    """The rows of the CNN law's stages: (kt, R4, V6, net, e, inv, ws, sc)."""
    Kt, R, V, S = ws[0], ws[4], ws[5], ws[6]
    net = (
        V[V_XE], V[V_XDOT], V[V_NX], V[V_NXD], V[V_TH], V[V_THD], V[V_DT], V[V_QBAR], V[V_Z2],
        V[V_F2],
    )  # fmt: skip
    return (
        _krows(Kt), (R[R_J0], R[R_M0], R[R_JD]),
        (V[V_C0], V[V_Z2], V[V_QBAR], V[V_QBD], V[V_F2], V[V_U], V[V_TAU]), net,
        (S[S_Z10], S[S_Z11], S[S_F10], S[S_F11], S[S_VD0], S[S_VD1]),
        (S[S_I00], S[S_I01], S[S_I11]), (S[S_W0], S[S_W1], S[S_S0], S[S_S1]),
        (S[S_A00], S[S_A11], S[S_NZ2], S[S_A01], S[S_EQ]),
    )  # fmt: skip


@_jit(**_SEQ)
def _cnn_law_exact(cp, ip, L, pn, x, ref, dx, ws):  # type: ignore[no-untyped-def]
    """The corrected control law (16) with adaptive laws (17), (18), option A, as
    ``_cnn_law``."""
    Kn, Mn, S = ws[2], ws[3], ws[6]
    kt, R4, V6, net, e, inv, wsr, sc = _cnn_rows(ws)
    _network_exact(cp, ip, L, x, dx, kt, ref, R4[0], net, e, inv, wsr, sc)
    _command_exact(
        cp, pn, x, _krows(Kn), (Kn[VPX], Kn[VPY], Kn[VCX], Kn[VCY]),
        (Mn[MLC], Mn[MX], Mn[MHD], Mn[MXD]), R4, V6, e, inv, wsr,
        (S[S_W], S[S_COL : S_COL + 3], S[S_A00], S[S_A01]),
    )  # fmt: skip


@_jit(**_SEQ)
def _cnn_law_filter(cp, ip, L, pn, x, ref, dx, ws):  # type: ignore[no-untyped-def]
    """:func:`_cnn_law_exact` with option B (the command filter)."""
    kt, R4, V6, net, e, inv, wsr, sc = _cnn_rows(ws)
    _network_filter(cp, ip, L, x, dx, kt, ref, R4[0], net, e, inv, wsr, sc)
    _command_filter(cp, L, x, dx, R4, V6, e, wsr)


# --------------------------------------------------------------------------- baselines


@_jit(**_LANE)
def _baseline_stage(cp, pn, x, ref, kn, vel, mn, R3, V4, e, inv, sc):  # type: ignore[no-untyped-def]
    """Task-space PD through J0^T, or nominal computed torque (design notes section 2.6), as
    ``_baseline_law``: tau into V4 = (c0, xe, xdot, tau, acc) rows (acc scratch); R3 = (J0,
    M0, Jd); e = (z10, z11, e0, e1, a0, a1, w0, w1) scratch rows; sc = (w, col)."""
    J0, M0, Jd = R3
    c0, xe, xdot, tau, acc = V4
    z10, z11, e0, e1, a0, a1, w0, w1 = e
    i00, i01, i11 = inv[0], inv[1], inv[2]
    n = J0.shape[1]
    d = 3 + n
    B = x.shape[1]
    for b in range(B):
        z10[b] = xe[0, b] - ref[0, 0, b]
        z11[b] = xe[1, b] - ref[0, 1, b]
        e0[b] = xdot[0, b] - ref[1, 0, b]
        e1[b] = xdot[1, b] - ref[1, 1, b]
    if cp[CP_KIND, 0] == 1.0:
        for k in range(n):
            for b in range(B):
                kp = cp[CP_KP, b]
                kd = cp[CP_KD, b]
                tau[k, b] = -J0[0, k, b] * (kp * z10[b] + kd * e0[b]) - J0[1, k, b] * (
                    kp * z11[b] + kd * e1[b]
                )
        return
    _generalized_jacobian_rate(pn, x[d : 2 * d], kn, vel, mn, Jd, sc[0], sc[1])
    for b in range(B):
        kp = cp[CP_KP, b]
        kd = cp[CP_KD, b]
        a0[b] = ref[2, 0, b] - kd * e0[b] - kp * z10[b]
        a1[b] = ref[2, 1, b] - kd * e1[b] - kp * z11[b]
    for k in range(n):
        for b in range(B):
            a0[b] -= Jd[0, k, b] * x[d + 3 + k, b]
            a1[b] -= Jd[1, k, b] * x[d + 3 + k, b]
    for b in range(B):
        w0[b] = i00[b] * a0[b] + i01[b] * a1[b]
        w1[b] = i01[b] * a0[b] + i11[b] * a1[b]
    for k in range(n):
        for b in range(B):
            acc[k, b] = J0[0, k, b] * w0[b] + J0[1, k, b] * w1[b]
    for j in range(n):
        for b in range(B):
            tau[j, b] = c0[j, b]
        for k in range(n):
            for b in range(B):
                tau[j, b] += M0[j, k, b] * acc[k, b]


@_jit(**_SEQ)
def _baseline_law(cp, ip, L, pn, x, ref, dx, ws):  # type: ignore[no-untyped-def]
    """Task-space PD or computed torque (the arguments of :func:`_cnn_law`); the log's
    f1_hat and s_hat rows are zero."""
    Kn, Mn, R, V, S = ws[2], ws[3], ws[4], ws[5], ws[6]
    _baseline_stage(
        cp, pn, x, ref, _krows(Kn), (Kn[VPX], Kn[VPY], Kn[VCX], Kn[VCY]),
        (Mn[MLC], Mn[MX], Mn[MHD], Mn[MXD]), (R[R_J0], R[R_M0], R[R_JD]),
        (V[V_C0], V[V_XE], V[V_XDOT], V[V_TAU], V[V_QBD]),
        (S[S_Z10], S[S_Z11], S[S_A00], S[S_A01], S[S_VD0], S[S_VD1], S[S_W0], S[S_W1]),
        (S[S_I00], S[S_I01], S[S_I11]), (S[S_W], S[S_COL : S_COL + 3]),
    )  # fmt: skip
    _zero_rows(S[S_F10 : S_F11 + 1])
    _zero_rows(S[S_S0 : S_S1 + 1])


@_jit(**_LANE)
def _zero_rows(A):  # type: ignore[no-untyped-def]
    """A = 0 (rows, B)."""
    for i in range(A.shape[0]):
        for b in range(A.shape[1]):
            A[i, b] = 0.0


# --------------------------------------------------------------------------- plant


@_jit(**_LANE)
def _plant_dynamics(p, so, eff, bias, taud, x, dx, kt, act, mt, qdd, acc):  # type: ignore[no-untyped-def]
    """Actuators (limit, faults, disturbance), the plant's forward dynamics and the state
    rates dx[:2d] = [qd, qdd], as ``_actuate`` and ``forward_dynamics_from_kin``.

    ``act`` = (tau, taum, taua, flag) rows of V (tau saturated in place); ``mt`` = (H, Lc)
    slots; ``kt`` the plant's rows with the kinematics and rates of x; ``acc`` as in
    :func:`_bias`.
    """
    tau, taum, taua, flag = act
    px, py, cx, cy, om = kt[3], kt[4], kt[5], kt[6], kt[7]
    H, Lc = mt
    n = (p.shape[0] - 4) // 4
    d = 3 + n
    B = x.shape[1]
    for k in range(n):
        for b in range(B):
            lim = so[SO_TAU_LIMIT, b]
            t = tau[k, b]
            over = abs(t) > lim
            flag[0, b] += (
                1.0 if over else 0.0
            )  # counts; nonzero: the limit was met (no masked store)
            t = (lim if t > 0 else -lim) if over else t
            tau[k, b] = t
            taum[k, b] = eff[k, b] * t + bias[k, b]
            taua[k, b] = taum[k, b] + taud[k, b]
    _mass_matrix(p, px, py, cx, cy, H)
    _bias(p, px, py, cx, cy, om, qdd, acc)
    for r in range(3):
        for b in range(B):
            qdd[r, b] = -qdd[r, b]
    for r in range(n):
        for b in range(B):
            qdd[3 + r, b] = taua[r, b] - qdd[3 + r, b]
    _cholesky(H, Lc, d)
    _cholesky_solve(Lc, qdd, d)
    for i in range(d):
        for b in range(B):
            dx[i, b] = x[d + i, b]
    for i in range(d):
        for b in range(B):
            dx[d + i, b] = qdd[i, b]


# --------------------------------------------------------------------------- right-hand side


@_jit(**_SEQ)
def _krows(K):  # type: ignore[no-untyped-def]
    """The rows (phi, ca, sa, px, py, cx, cy, om, qdf, vec) of a kinematic table."""
    return K[PHI], K[COS], K[SIN], K[PX], K[PY], K[CX], K[CY], K[OM], K[QDF], K[VEC]


@_jit(**_SEQ)
def rhs(law, PT, PN, CP, IP, SO, ref, taud, eff, bias, x, dx, ws, L):  # type: ignore[no-untyped-def]
    """Augmented-state derivatives (N, B) into dx under the control law ``law``
    (:func:`_cnn_law` or :func:`_baseline_law`); |det J_G0| into ``S[S_MANIP]``; as
    ``_loop.rhs`` (``ref`` (4, 2, B), ``taud``, ``eff``, ``bias`` (n, B): one row of the
    tables; ``ws`` = (Kt, Mt, Kn, Mn, R, V, S))."""
    Kt, Mt, Kn, Mn, R, V, S = ws
    kt = _krows(Kt)
    kn = _krows(Kn)
    acc = (S[S_AX], S[S_AY], S[S_FX], S[S_FY])
    _plant_kinematics(PT, x, kt[:8], V[V_XE], V[V_XDOT])
    _nominal_kinematics(PT, PN, x, kt[:3], kn[:7], S[S_EQ])
    _nominal_model(
        PN, x, kn, (Mn[MH], Mn[MLC], Mn[MX]), R[R_J0], R[R_M0], V[V_C0], V[V_QDB],
        S[S_COL : S_COL + 3], acc, (S[S_A00], S[S_A01], S[S_A11]),
        (S[S_I00], S[S_I01], S[S_I11], S[S_MANIP]),
    )  # fmt: skip
    law(CP, IP, L, PN, x, ref, dx, ws)
    _plant_dynamics(
        PT, SO, eff, bias, taud, x, dx, kt, (V[V_TAU], V[V_TAUM], V[V_TAUA], V[V_FLAG]),
        (Mt[MH], Mt[MLC]), V[V_QDD], acc,
    )  # fmt: skip


# --------------------------------------------------------------------------- log


@_jit(**_INNER)
def _log_row(n, L, x, ref, taud, R, V, S, lo, row, cnn, scratch):  # type: ignore[no-untyped-def]
    """One row (width, B) of the decimated log, lane by lane: each lane's data is copied into
    the contiguous ``scratch`` and written by the single-run kernel's ``_log_row`` (the same
    code, compiled and cached once for both; the log is written every ``log_every`` steps).
    Only what that function reads is copied: the state, J0 and M0, and the used entries of
    the vector rows."""
    xb, refb, taudb, Rb, Vb, rowb = scratch
    d = 3 + n
    for b in range(x.shape[1]):
        for i in range(x.shape[0]):
            xb[i] = x[i, b]
        for r in range(4):
            for a in range(2):
                refb[r, a] = ref[r, a, b]
        for k in range(n):
            taudb[k] = taud[k, b]
        for m in (R_J0, R_M0):
            for i in range(n):
                for j in range(n):
                    Rb[m, i, j] = R[m, i, j, b]
        for r in (V_C0, V_XE, V_XDOT, V_TAU, V_TAUM, V_QDD, V_Z2, V_QBAR, V_QBD):
            for i in range(d):
                Vb[r, i] = V[r, i, b]
        for i in range(L):
            Vb[V_TH, i] = V[V_TH, i, b]
        _cl._log_row(
            n, L, S[S_T, b], xb, refb, taudb, Rb, Vb, lo, rowb, S[S_F10, b], S[S_F11, b],
            S[S_S0, b], S[S_S1, b], S[S_MANIP, b], cnn,
        )  # fmt: skip
        for i in range(rowb.shape[0]):
            row[i, b] = rowb[i]


# --------------------------------------------------------------------------- integration


@_jit(**_LANE)
def _stage_state(so, k, stage, x, kprev, xs, a, t):  # type: ignore[no-untyped-def]
    """The time offset a of RK4 stage ``stage`` of step k and its time t = k dt + a (rows
    (B,)); for stages 1..3 the stage state xs = x + a kprev (N, B)."""
    B = x.shape[1]
    for b in range(B):
        dt = so[SO_DT, b]
        a[b] = 0.0 if stage == 0 else (dt if stage == 3 else 0.5 * dt)
        t[b] = k * dt + a[b]
    if stage > 0:
        for i in range(x.shape[0]):
            for b in range(B):
                xs[i, b] = x[i, b] + a[b] * kprev[i, b]


@_jit(**_LANE)
def _advance(x, KS, so, xe, ref, big, h, stop):  # type: ignore[no-untyped-def]
    """x += dt/6 (k1 + 2 k2 + 2 k3 + k4), then per lane ST_NAN, ST_DIV or -1 into stop, as
    ``_advance`` and the checks of ``_loop.run`` (``ref``: table row 2 k + 2; big:
    max |x_i| per lane, h: dt/6 per lane, scratch)."""
    B = x.shape[1]
    for b in range(B):
        big[b] = 0.0
        h[b] = so[SO_DT, b] / 6.0  # the single-run kernel's dt / 6.0, hoisted there by LLVM
    for i in range(x.shape[0]):
        for b in range(B):
            xi = x[i, b] + h[b] * (
                KS[0, i, b] + 2.0 * KS[1, i, b] + 2.0 * KS[2, i, b] + KS[3, i, b]
            )
            x[i, b] = xi
            a = abs(xi)
            # big = a if a > big or a != a, as in the single-run kernel. The ``+ 0.0`` (exact:
            # big >= +0 or NaN) keeps LLVM from turning the select into a masked store, which
            # AVX2 CPUs (AMD's above all) execute slowly
            big[b] = a if (a > big[b] or a != a) else big[b] + 0.0
    for b in range(B):  # branch-free (no masked loads): the same decisions
        z = 0.0
        for c in range(2):
            z += (xe[c, b] - ref[0, c, b]) ** 2
        s = ST_DIV if (big[b] > so[SO_DIV_STATE, b] or np.sqrt(z) > so[SO_DIV_Z1, b]) else -1
        stop[b] = ST_NAN if big[b] != big[b] else s


@_jit(**_LANE)
def _first_stage_stops(manip, so, flag, k, n_steps, stop):  # type: ignore[no-untyped-def]
    """After the first stage of step k: per lane a stop status, ST_OK at the end, or -1, as
    ``_first_stage_status``."""
    for b in range(manip.shape[0]):  # branch-free, lowest priority first: the same decisions
        m = manip[b]
        s = ST_OK if k == n_steps else -1
        s = ST_LIMIT if (flag[0, b] != 0.0 and so[SO_LIMIT_ABORT, b] != 0.0) else s
        stop[b] = (ST_SING if m == m else ST_NAN) if not (m >= so[SO_SING, b]) else s


@_jit(**_LANE)
def _retire(stop, n_log, k, x, x0, OUT, XF, live, flag):  # type: ignore[no-untyped-def]
    """Record the live lanes that stop now (``stop[b] >= 0``: status, rows, steps, final
    state) and idle them on x0; returns the number of lanes still live.

    Idle lanes go back to x0 (flag cleared) whenever asked to stop, so that their arithmetic
    stays finite and cheap; what they compute is never read.
    """
    count = 0
    for b in range(x.shape[1]):
        if stop[b] >= 0:
            if live[b] != 0:
                OUT[0, b] = stop[b]
                OUT[1, b] = n_log
                OUT[2, b] = k
                for i in range(x.shape[0]):
                    XF[i, b] = x[i, b]
                live[b] = 0
            for i in range(x.shape[0]):
                x[i, b] = x0[i, b]
            flag[0, b] = 0.0
        count += live[b]
    return count


@_jit(**_LANE)
def _table_rows(ref_t, taud_t, eff_t, bias_t, TI, ref, taud, eff, bias):  # type: ignore[no-untyped-def]
    """Each lane's row of the time tables: ``ref`` (4, 2, B) from column ``TI[0, b]`` of the
    reference table's row ``ref_t`` (4, 2, U), ``taud`` (n, B) from column ``TI[1, b]``,
    ``eff`` and ``bias`` (n, B) from column ``TI[2, b]`` (tables shared by lanes are stored
    once)."""
    B = ref.shape[2]
    for r in range(4):
        for a in range(2):
            for b in range(B):
                ref[r, a, b] = ref_t[r, a, TI[0, b]]
    for k in range(taud.shape[0]):
        for b in range(B):
            taud[k, b] = taud_t[k, TI[1, b]]
            eff[k, b] = eff_t[k, TI[2, b]]
            bias[k, b] = bias_t[k, TI[2, b]]


@_jit(**_SEQ)
def _integrate(law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, lo, LOG, OUT, XF, x, KS, ws, rows, live, stop, scratch):  # type: ignore[no-untyped-def]  # fmt: skip
    """The RK4 loop of :func:`run` on borrowed arrays (see there); ``rows`` = the lanes'
    table rows of the current stage (see :func:`_table_rows`)."""
    R, V, S = ws[4], ws[5], ws[6]
    ref, taud, eff, bias = rows
    n = (PT.shape[0] - 4) // 4
    xs = KS[4]  # rows 0..3 of KS: the stage derivatives k1..k4; row 4: a stage state
    cnn = CP[CP_KIND, 0] == 0.0
    n_log = 0  # passed on as np.int64: one compiled _retire (not one for a literal 0 too)
    for k in range(n_steps + 1):
        for stage in range(4):
            j = 2 * k + (0 if stage == 0 else (2 if stage == 3 else 1))  # table row
            _stage_state(SO, k, stage, x, KS[max(stage - 1, 0)], xs, S[S_A], S[S_T])
            _table_rows(REF[j], TAUD[j], EFF[j], BIAS[j], TI, ref, taud, eff, bias)
            rhs(
                law, PT, PN, CP, IP, SO, ref, taud, eff, bias, x if stage == 0 else xs,
                KS[stage], ws, L,
            )  # fmt: skip
            if stage == 0:
                if k % log_every == 0:
                    _log_row(n, L, x, ref, taud, R, V, S, lo, LOG[n_log], cnn, scratch)
                    n_log += 1
                _first_stage_stops(S[S_MANIP], SO, V[V_FLAG], k, n_steps, stop)
                if _retire(stop, np.int64(n_log), k, x, X0, OUT, XF, live, V[V_FLAG]) == 0:
                    return
        _advance(x, KS, SO, V[V_XE], ref, S[S_BIG], S[S_W], stop)  # ref: row 2 k + 2
        if _retire(stop, np.int64(n_log), k + 1, x, X0, OUT, XF, live, V[V_FLAG]) == 0:
            return


@_jit(**_SEQ)
def _run(law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` under the control law ``law``."""
    n = (PT.shape[0] - 4) // 4
    d = 3 + n
    N, B = X0.shape
    w = max(3 + n, L, p_inputs, 3)
    owners = (
        (np.zeros((K_ROWS, d, B)), np.zeros((M_SLOTS, d, d, B)), np.zeros((K_ROWS, d, B)),
         np.zeros((M_SLOTS, d, d, B)), np.zeros((R_SLOTS, n, n, B)),
         np.zeros((V_LANE_ROWS, w, B)), np.zeros((S_ROWS, B))),
        np.zeros((5, N, B)), X0.copy(), np.ones(B, dtype=np.int64), np.empty(B, dtype=np.int64),
        (np.empty(N), np.empty((4, 2)), np.empty(n), np.empty((R_SLOTS, n, n)),
         np.empty((V_ROWS, w)), np.empty(LOG.shape[1])),
        (np.zeros((4, 2, B)), np.zeros((n, B)), np.zeros((n, B)), np.zeros((n, B))),
    )  # fmt: skip
    ws, KS, x, live, stop, scratch, rows = borrowed(owners)
    PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, lo, LOG, OUT, XF = borrowed(
        (PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, lo, LOG, OUT, XF)
    )
    _integrate(
        law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, lo, LOG,
        OUT, XF, x, KS, ws, rows, live, stop, scratch,
    )  # fmt: skip
    release(owners)


@_jit(**_OPTS)
def _run_exact(PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` for the CNN L2 law (with or without networks), option A."""
    _run(
        _cnn_law_exact, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L,
        p_inputs, lo, LOG, OUT, XF,
    )  # fmt: skip


@_jit(**_OPTS)
def _run_filter(PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` for the CNN L2 law, option B (the command filter)."""
    _run(
        _cnn_law_filter, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L,
        p_inputs, lo, LOG, OUT, XF,
    )  # fmt: skip


@_jit(**_OPTS)
def _run_baseline(PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` for the baselines (task-space PD, computed torque)."""
    _run(
        _baseline_law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L,
        p_inputs, lo, LOG, OUT, XF,
    )  # fmt: skip


def run(
    PT: Array, PN: Array, CP: Array, IP: Array, SO: Array, REF: Array, TAUD: Array,
    EFF: Array, BIAS: Array, X0: Array, n_steps: int, log_every: int, L: int, p_inputs: int,
    lo: NDArray[np.int64], LOG: Array, OUT: NDArray[np.int64], XF: Array,
    TI: NDArray[np.int64] | None = None,
) -> None:  # fmt: skip
    """Integrate B closed loops in lockstep with RK4 (layouts in the module docstring).

    Lane b gets what ``_loop.run`` returns for run b: ``OUT[:, b]`` = (status, rows
    logged, steps done), ``XF[:, b]`` the final state and ``LOG[:rows, :, b]`` the log. All
    lanes share n, the controller structure (``CP[CP_KIND]``, ``CP[CP_NETWORKS]``,
    ``CP[CP_FILTER]``, ``CP[CP_ORDER]``, ``IP[IP_KIND]``), L, the table length, ``n_steps``,
    ``log_every`` and the log offsets ``lo``: the caller groups the runs so. Each family
    (CNN law with the exact dqbar/dt or the command filter, the baselines) is a kernel of its
    own, so that each compiles only its own law.

    The time tables may hold fewer columns than lanes: ``TI`` (3, B) int64 gives lane b's
    column of ``REF`` (``TI[0, b]``), ``TAUD`` (``TI[1, b]``) and ``EFF``, ``BIAS``
    (``TI[2, b]``); by default column b of each.
    """
    B = X0.shape[1]
    if TI is None:
        TI = np.ascontiguousarray(np.broadcast_to(np.arange(B), (3, B)))
    for table, row in ((REF, 0), (TAUD, 1), (EFF, 2), (BIAS, 2)):
        if TI.shape != (3, B) or not (0 <= TI[row].min() and TI[row].max() < table.shape[-1]):
            raise ValueError(f"TI: lane columns out of range of a table of {table.shape[-1]}")
    if CP[CP_KIND, 0] != 0.0:
        kernel = _run_baseline
    else:
        kernel = _run_filter if CP[CP_FILTER, 0] != 0.0 else _run_exact
    kernel(
        PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo,
        LOG, OUT, XF,
    )  # fmt: skip
