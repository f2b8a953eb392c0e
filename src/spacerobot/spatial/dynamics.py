"""Public spatial free-floating dynamics: kinematics, inertia, bias terms, reduced model.

Every function takes a :class:`~spacerobot.spatial.SpatialRobot` and states of one robot
(``q`` of shape ``(7+n,)``) or of a batch (``q`` of shape ``(N, 7+n)``, other arguments
broadcast to it); outputs gain the same leading dimension. Names and batching follow the
planar functions of :mod:`spacerobot.planar.dynamics`; the work is done by the compiled kernels of
:mod:`spacerobot.spatial._kernels`.

Conventions (Pinocchio's free-flyer, see :mod:`spacerobot.spatial.model`): ``q = [p0, quat0
(x, y, z, w), q_m]`` (the quaternion is renormalised wherever it is used), ``v = [v0, w0,
qd_m]`` with the base velocity in the BASE frame. Generalized forces are conjugate to ``v``:
the base rows of H and c are the base-frame wrench about the base origin. For a robot with
followers (mimic joints), q_m and qd_m are its joint coordinates and everything is projected
on them (see :mod:`spacerobot.spatial.model`).

Arguments: real numbers of any integer or floating dtype and byte order, converted to native
float64. Booleans, complex numbers, None and other objects, NaN and infinities are refused with
a ValueError naming the argument; so is a base quaternion of zero norm (below 1e-12).

Glossary
--------
H    : (6+n, 6+n) generalized inertia, blocks H_b (6x6), H_bm (6xn), H_m (nxn).
c    : Coriolis, centrifugal and gyroscopic terms (no gravity in orbit).
J    : frame Jacobian ``[J_b | J_m]`` (6, 6+n), rows ``[linear; angular]`` velocity.
J*   : generalized Jacobian ``J_m - J_b H_b^-1 H_bm`` (6, n);  H*, c*: reduced model.
P, L : linear momentum and angular momentum about the world origin, world frame.

References
----------
Featherstone (2008), chs. 5 to 7; Umetani & Yoshida (1989) for J*; design notes (``docs/design.md``)
sections 1.2 to 1.8 (planar special case).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._arrays import as_states
from spacerobot._arrays import out as _out
from spacerobot._errors import shown
from spacerobot.spatial import _kernels as _k
from spacerobot.spatial.model import SpatialRobot, full_coupling, tree_states

__all__ = [
    "base_actuated_dynamics",
    "center_of_mass",
    "configuration_derivative",
    "end_effector",
    "end_effector_jacobian",
    "end_effector_pose",
    "forward_dynamics",
    "generalized_jacobian",
    "kinetic_energy",
    "mass_matrix",
    "momentum",
    "nonlinear_terms",
    "null_space_projector",
    "orientation_error",
    "reduced_inertia",
    "reduced_nonlinear_terms",
    "zero_momentum_base_velocity",
]

Array = NDArray[np.float64]
_ND = np.ndarray
_F8 = np.dtype(np.float64)
Reference = Literal["local_world_aligned", "local", "world"]
_REFERENCES = {
    "local_world_aligned": _k.LOCAL_WORLD_ALIGNED,
    "local": _k.LOCAL,
    "world": _k.WORLD,
}


def _real(name: str, x: ArrayLike, finite: bool = True) -> Array:
    """x as a native float64 array (checked finite), or a ValueError naming the argument."""
    if x is None:
        raise ValueError(f"{name}: expected real numbers, got None")
    arr = x if isinstance(x, np.ndarray) else np.asarray(x)
    if arr.dtype.kind not in "iuf":
        what = {"b": "booleans", "c": "complex numbers", "O": "objects (None?)"}.get(
            arr.dtype.kind, f"dtype {arr.dtype}"
        )
        raise ValueError(f"{name}: expected real numbers, got {what}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if finite and not _k.all_finite(arr.reshape(-1)):
        raise ValueError(f"{name}: must be finite (no NaN or infinity)")
    return arr


def _given(name: str, x: ArrayLike | None) -> ArrayLike:
    """x itself; None (read as zeros elsewhere) is an error naming the argument."""
    if x is None:
        raise ValueError(f"{name}: expected real numbers, got None")
    return x


def _states(robot: SpatialRobot, q: ArrayLike) -> tuple[Array, bool]:
    """q as a C-contiguous (N, 7+n) array, and whether the caller gave a single state."""
    Q, single = as_states(_real("q", q, finite=False), robot.nq)
    problem = _k.configuration_problem(Q)
    if problem == 1:
        raise ValueError("q: must be finite (no NaN or infinity)")
    if problem == 2:
        raise ValueError(
            "q: the base quaternion q[3:7] (x, y, z, w) is zero; give a unit quaternion, "
            "e.g. [0, 0, 0, 1] for the identity attitude"
        )
    return Q, single


def _rows(name: str, x: ArrayLike, n_rows: int, width: int) -> Array:
    """x broadcast to a C-contiguous (n_rows, width) array (from (width,), (1, width), or a
    scalar when width is 1)."""
    arr = _real(name, x)
    if arr.shape == (n_rows, width):
        return arr
    if arr.shape in ((width,), (1, width)) or (arr.ndim == 0 and width == 1):
        return np.ascontiguousarray(np.broadcast_to(arr.reshape(-1), (n_rows, width)))
    raise ValueError(f"{name}: expected shape ({width},) or ({n_rows}, {width}), got {arr.shape}")


def _tree_q(robot: SpatialRobot, Q: Array) -> Array:
    """Tree configurations of coordinate states (Q itself without followers)."""
    return np.ascontiguousarray(tree_states(robot, Q, Q[:, :0])[0]) if robot.mimic else Q


def _tree(robot: SpatialRobot, Q: Array, V: Array) -> tuple[Array, Array]:
    """Tree configurations and velocities (Q and V themselves without followers)."""
    if not robot.mimic:
        return Q, V
    QT, VT = tree_states(robot, Q, V)
    return np.ascontiguousarray(QT), np.ascontiguousarray(VT)


def mass_matrix(robot: SpatialRobot, q: ArrayLike) -> Array:
    """Generalized inertia H(q) (composite-rigid-body algorithm), symmetric positive definite.

    Parameters
    ----------
    robot : SpatialRobot
    q : array_like, shape (7+n,) or (N, 7+n)

    Returns
    -------
    ndarray, shape (6+n, 6+n) or (N, 6+n, 6+n)

    References
    ----------
    Featherstone (2008), table 6.2.
    """
    Q, single = _states(robot, q)
    tree, geom, _ = robot.packed
    QT = _tree_q(robot, Q)
    H = np.empty((Q.shape[0], QT.shape[1] - 1, QT.shape[1] - 1))
    _k.batch_crba(tree, geom, QT, H)
    if robot.coupled:
        G = full_coupling(robot)
        H = np.ascontiguousarray(G.T @ H @ G)
    return _out(H, single)


def nonlinear_terms(robot: SpatialRobot, q: ArrayLike, qd: ArrayLike) -> Array:
    """Coriolis, centrifugal and gyroscopic terms c(q, v) (RNEA at zero acceleration).

    Parameters
    ----------
    qd : array_like, shape (6+n,) or (N, 6+n)

    Returns
    -------
    ndarray, shape (6+n,) or (N, 6+n)

    References
    ----------
    Featherstone (2008), table 5.1.
    """
    Q, single = _states(robot, q)
    tree, geom, _ = robot.packed
    QT, VT = _tree(robot, Q, _rows("qd", qd, Q.shape[0], robot.nv))
    C = np.empty(VT.shape)
    _k.batch_bias(tree, geom, QT, VT, C)
    if robot.coupled:
        C = np.ascontiguousarray(C @ full_coupling(robot))
    return _out(C, single)


_ABA_ONE_READY = False


def _aba_one_compiled() -> None:
    """The single-state kernel has its one version: it compiles no other from now on."""
    global _ABA_ONE_READY
    if len(_k.aba_one.signatures) == 1:
        _k.aba_one.disable_compile()
        _ABA_ONE_READY = True


def forward_dynamics(
    robot: SpatialRobot,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    *,
    base_wrench: ArrayLike | None = None,
) -> Array:
    """Accelerations dv/dt of the robot under joint forces, and a base wrench if given.

    Solves ``H(q) dv/dt + c(q, v) = [w_b (6), tau]`` with the articulated-body algorithm, O(n);
    for a robot with followers, by a dense solve of the projected equations. Without
    ``base_wrench`` the base is free-floating (w_b = 0).

    Parameters
    ----------
    q : array_like, shape (7+n,) or (N, 7+n)
    qd : array_like, shape (6+n,) or (N, 6+n)
    tau : array_like, shape (n,) or (N, n)
        Joint torques (N m) or forces (N, prismatic joints).
    base_wrench : array_like, shape (6,) or (N, 6), optional
        ``[F (3), T (3)]`` on the base body, in base axes, the torque about the base frame's
        origin (N, N m): Pinocchio's external force on the free flyer's body, in its frame.

    Returns
    -------
    ndarray, shape (6+n,) or (N, 6+n)
        ``[dv0/dt, dw0/dt (base frame), qdd_m]``.

    References
    ----------
    Featherstone (2008), table 7.1; Zhang et al. (2015), eq. (1) in 3-D.
    """
    # Single-state fast path: one compiled call. Once its one version (native float64, C
    # contiguous, writable vectors) exists, the kernel compiles no other, so its dispatcher
    # refuses any other input with a TypeError (cheaper than testing types, dtypes and ndim
    # here); the kernel checks lengths and values. Anything refused takes the general path,
    # which converts or says what is wrong.
    fast = robot._aba_tree  # type: ignore[attr-defined]
    if fast is not None and base_wrench is None:
        if _ABA_ONE_READY:
            out = np.empty(fast[2])
            try:
                if _k.aba_one(fast[0], fast[1], q, qd, tau, out):
                    return out
            except TypeError:
                pass
        elif (
            type(q) is _ND and type(qd) is _ND and type(tau) is _ND
            and q.dtype is _F8 and qd.dtype is _F8 and tau.dtype is _F8
            and q.ndim == qd.ndim == tau.ndim == 1 and q.flags.c_contiguous
            and qd.flags.c_contiguous and tau.flags.c_contiguous
            and q.flags.writeable and qd.flags.writeable and tau.flags.writeable
        ):  # fmt: skip
            out = np.empty(qd.shape[0])
            ok = _k.aba_one(fast[0], fast[1], q, qd, tau, out)
            _aba_one_compiled()
            if ok:
                return out
    tree, geom, _ = robot.packed
    Q, single = _states(robot, q)
    V = _rows("qd", qd, Q.shape[0], robot.nv)
    TAU = _rows("tau", tau, Q.shape[0], robot.n_joints)
    WB = (
        np.zeros((Q.shape[0], 0))
        if base_wrench is None
        else _rows("base_wrench", base_wrench, Q.shape[0], 6)
    )
    OUT = np.empty((Q.shape[0], robot.nv))
    if robot.coupled:
        _k.batch_coupled_aba(tree, geom, robot.coupling, Q, V, TAU, WB, OUT)
    else:
        _k.batch_aba(tree, geom, Q, V, TAU, WB, OUT)
    return _out(OUT, single)


def end_effector_pose(robot: SpatialRobot, q: ArrayLike, *, frame: str | None = None) -> Array:
    """World placement of a frame as a homogeneous transform.

    Parameters
    ----------
    frame : str, optional
        A body or frame name; default the first end-effector.

    Returns
    -------
    ndarray, shape (4, 4) or (N, 4, 4)
    """
    Q, single = _states(robot, q)
    tree, geom, frames = robot.packed
    T = np.empty((Q.shape[0], 4, 4))
    f = robot.frame_id(frame)
    _k.batch_frame(tree, geom, frames, f, 0, _tree_q(robot, Q), T, np.empty((1, 6, 1)), False)
    return _out(T, single)


def end_effector(robot: SpatialRobot, q: ArrayLike, *, frame: str | None = None) -> Array:
    """End-effector position r_e in the world frame.

    Returns
    -------
    ndarray, shape (3,) or (N, 3)
    """
    return end_effector_pose(robot, q, frame=frame)[..., :3, 3].copy()


def end_effector_jacobian(
    robot: SpatialRobot,
    q: ArrayLike,
    *,
    frame: str | None = None,
    reference: Reference = "local_world_aligned",
) -> Array:
    """Frame Jacobian ``[J_b | J_m]`` with respect to v: ``[v_e; w_e] = J v``.

    Parameters
    ----------
    frame : str, optional
        A body or frame name; default the first end-effector.
    reference : {"local_world_aligned", "local", "world"}, optional
        Pinocchio's reference frames: the velocity of the frame origin and the angular
        velocity in world axes (default); the same in the frame's axes; or the spatial
        velocity at the world origin.

    Returns
    -------
    ndarray, shape (6, 6+n) or (N, 6, 6+n)
        Rows ``[linear (3); angular (3)]``.
    """
    if reference not in _REFERENCES:
        raise ValueError(f"reference: expected one of {tuple(_REFERENCES)}, got {shown(reference)}")
    Q, single = _states(robot, q)
    tree, geom, frames = robot.packed
    QT = _tree_q(robot, Q)
    J = np.empty((Q.shape[0], 6, QT.shape[1] - 1))
    T = np.empty((Q.shape[0], 4, 4))
    f = robot.frame_id(frame)
    _k.batch_frame(tree, geom, frames, f, _REFERENCES[reference], QT, T, J, True)
    if robot.coupled:
        J = np.ascontiguousarray(J @ full_coupling(robot))
    return _out(J, single)


def _reduced(
    robot: SpatialRobot, q: ArrayLike, v_m: ArrayLike | None, frame: str | None, want_c: bool
) -> tuple[Array, ...]:
    """(J*, H*, c*, v_b); v_m None means zero joint rates (for the functions without v_m)."""
    Q, single = _states(robot, q)
    tree, geom, frames = robot.packed
    n, N, nt = robot.n_joints, Q.shape[0], robot.n_tree_joints
    VM = np.zeros((N, n)) if v_m is None else _rows("qd_m", v_m, N, n)
    QT, VMT = Q, VM
    if robot.coupled:
        Gm = robot.coupling_matrix
        QT, VMT = _tree_q(robot, Q), np.ascontiguousarray(VM @ Gm.T)
    JS, HS, CS, VB = (
        np.empty((N, 6, nt)),
        np.empty((N, nt, nt)),
        np.empty((N, nt)),
        np.empty((N, 6)),
    )
    _k.batch_reduced(tree, geom, frames, robot.frame_id(frame), QT, VMT, JS, HS, CS, VB, want_c)
    if robot.coupled:
        JS, HS, CS = JS @ Gm, Gm.T @ HS @ Gm, CS @ Gm
    return tuple(_out(np.ascontiguousarray(a), single) for a in (JS, HS, CS, VB))


def generalized_jacobian(
    robot: SpatialRobot, q: ArrayLike, *, frame: str | None = None, position_only: bool = False
) -> Array:
    """Generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm``: at zero momentum ``[v_e; w_e] =
    J* qd_m``.

    J* (like H*) does not depend on the coordinates chosen for the base velocity, so it equals
    the planar one for a planar robot. Rows as :func:`end_effector_jacobian` with
    ``reference="local_world_aligned"``.

    Parameters
    ----------
    frame : str, optional
        A body or frame name; default the first end-effector.
    position_only : bool, optional
        Return the 3 linear rows only.

    Returns
    -------
    ndarray, shape (6, n) or (N, 6, n); (3, n) or (N, 3, n) with ``position_only``

    References
    ----------
    Umetani & Yoshida (1989); design notes section 1.7; the paper's J_G, eq. (3).
    """
    J = _reduced(robot, q, None, frame, False)[0]
    return J[..., :3, :].copy() if position_only else J


def reduced_inertia(robot: SpatialRobot, q: ArrayLike) -> Array:
    """Reduced (zero-momentum) inertia ``H* = H_m - H_bm^T H_b^-1 H_bm``.

    Returns
    -------
    ndarray, shape (n, n) or (N, n, n)

    References
    ----------
    Design notes section 1.8; the paper's M, eq. (4).
    """
    return _reduced(robot, q, None, None, False)[1]


def reduced_nonlinear_terms(robot: SpatialRobot, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Reduced bias ``c* = c_m - H_bm^T H_b^-1 c_b``, c at the zero-momentum base velocity.

    Parameters
    ----------
    qd_m : array_like, shape (n,) or (N, n)
        Joint rates.

    Returns
    -------
    ndarray, shape (n,) or (N, n)

    References
    ----------
    Design notes section 1.8; the paper's C q_m-dot, eq. (4).
    """
    return _reduced(robot, q, _given("qd_m", qd_m), None, True)[2]


def zero_momentum_base_velocity(robot: SpatialRobot, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Base velocity ``v_b = -H_b^-1 H_bm v_m`` that makes the total momentum zero.

    Returns
    -------
    ndarray, shape (6,) or (N, 6)
        ``[v0, w0]`` in the base frame.

    References
    ----------
    Design notes section 1.6.
    """
    return _reduced(robot, q, _given("qd_m", qd_m), None, False)[3]


def _invariants(robot: SpatialRobot, q: ArrayLike, v: ArrayLike | None) -> tuple[Array, bool]:
    Q, single = _states(robot, q)
    tree, geom, _ = robot.packed
    V = np.zeros((Q.shape[0], robot.nv)) if v is None else _rows("qd", v, Q.shape[0], robot.nv)
    QT, VT = _tree(robot, Q, V)
    OUT = np.empty((Q.shape[0], 10))
    _k.batch_invariants(tree, geom, QT, VT, OUT)
    return OUT, single


def momentum(
    robot: SpatialRobot,
    q: ArrayLike,
    qd: ArrayLike,
    *,
    wheels: Any = None,
    wheel_speeds: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Linear momentum and angular momentum about the world origin, world frame.

    Parameters
    ----------
    wheels : ReactionWheels, optional
        Reaction wheels on the base: their spin momentum ``R0 sum_j a_j I_j (a_j . w0 +
        Omega_j)`` joins the angular momentum.
    wheel_speeds : array_like, shape (k,) or (N, k)
        Omega_j, each wheel's speed relative to the base (rad/s); needed with ``wheels``.

    Returns
    -------
    linear : ndarray, shape (3,) or (N, 3)
        P in kg m/s.
    angular : ndarray, shape (3,) or (N, 3)
        L_O = L_G + r_G x P in kg m^2/s (plus the wheels' spin momentum).

    References
    ----------
    Design notes section 1.6 (planar form); :mod:`spacerobot.spatial._base` (the wheels).
    """
    V = _given("qd", qd)
    OUT, single = _invariants(robot, q, V)
    if wheels is not None:
        Q, _ = _states(robot, q)
        VV = _rows("qd", V, Q.shape[0], robot.nv)
        if wheel_speeds is None:
            raise ValueError("wheel_speeds: give the wheels' speeds with wheels")
        S = _rows("wheel_speeds", wheel_speeds, Q.shape[0], wheels.count)
        A = wheels.axis_matrix  # (3, k)
        h = (S + VV[:, 3:6] @ A) * np.asarray(wheels.inertia)  # (N, k) spin momenta
        hb = h @ A.T  # (N, 3), base axes
        R = np.stack([quaternion_matrix(Q[i, 3:7]) for i in range(Q.shape[0])])
        OUT[:, 3:6] += np.einsum("nij,nj->ni", R, hb)
    res = _out(OUT, single)
    return res[..., 0:3].copy(), res[..., 3:6].copy()


def quaternion_matrix(quat: ArrayLike) -> Array:
    """The rotation matrix (3, 3) of a quaternion (x, y, z, w), normalised first (the kernels'
    ``base_rotation``)."""
    from spacerobot.spatial.closed_form import _base_rotation

    x, y, z, w = (float(c) for c in np.asarray(quat, dtype=np.float64))
    return np.array(_base_rotation((0.0, 0.0, 0.0, x, y, z, w))).reshape(3, 3)


def base_actuated_dynamics(
    robot: SpatialRobot,
    actuation: Any,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    command: ArrayLike,
    *,
    wheel_speeds: ArrayLike | None = None,
) -> tuple[Array, Array, Array]:
    """Accelerations under joint torques and a base actuator's command, the simulator's own
    kernel (:func:`spacerobot.spatial._base.actuated_rate`), limits applied.

    Parameters
    ----------
    actuation : BaseWrench, ReactionWheels or Thrusters
    q, qd, tau : as in :func:`forward_dynamics`
    command : array_like, shape (6,) or (k,) (or (N, ...))
        A wrench's ``[F, T]`` (base axes), the wheels' motor torques (N m) or the thrusters'
        forces (N).
    wheel_speeds : array_like, shape (k,) or (N, k)
        With wheels: their speeds relative to the base, rad/s.

    Returns
    -------
    dv : ndarray, shape (6+n,) or (N, 6+n)
    wheel_accelerations : ndarray, shape (k,) or (N, k)
        dOmega_j/dt (empty but for wheels).
    base_wrench : ndarray, shape (6,) or (N, 6)
        The wrench the actuators put on the base (base axes, about the base origin).
    """
    from spacerobot.control.base import pack_base
    from spacerobot.spatial import _base

    if actuation.name == "free_floating":
        raise ValueError("actuation: free-floating has no command; use forward_dynamics")
    Q, single = _states(robot, q)
    N = Q.shape[0]
    V = _rows("qd", qd, N, robot.nv)
    TAU = _rows("tau", tau, N, robot.n_joints)
    k = actuation.count if actuation.name != "wrench" else 6
    CMD = _rows("command", command, N, k).copy()
    wheels = actuation.name == "reaction_wheels"
    if wheels and wheel_speeds is None:
        raise ValueError("wheel_speeds: give the wheels' speeds with reaction wheels")
    XB = np.zeros((N, (actuation.count if wheels else 0) + 2))
    if wheels and wheel_speeds is not None:
        XB[:, : actuation.count] = _rows("wheel_speeds", wheel_speeds, N, actuation.count)
    ba = pack_base(actuation, None, "spatial", np.zeros(12))
    DV, DXB, W = np.empty((N, robot.nv)), np.zeros_like(XB), np.empty((N, 6))
    pt = (*robot.packed, robot.coupling)
    _base.batch_actuated(pt, ba, Q, V, TAU, CMD, XB, DV, DXB, W)
    wa = DXB[:, : actuation.count] if wheels else DXB[:, :0]
    return _out(DV, single), _out(np.ascontiguousarray(wa), single), _out(W, single)


def center_of_mass(robot: SpatialRobot, q: ArrayLike) -> Array:
    """System centre of mass r_G in the world frame.

    Returns
    -------
    ndarray, shape (3,) or (N, 3)
    """
    OUT, single = _invariants(robot, q, None)
    return _out(OUT, single)[..., 6:9].copy()


def kinetic_energy(robot: SpatialRobot, q: ArrayLike, qd: ArrayLike) -> Array:
    """Kinetic energy ``T = 1/2 v^T H v`` in J.

    Returns
    -------
    float ndarray, shape () or (N,)
    """
    OUT, single = _invariants(robot, q, _given("qd", qd))
    return _out(OUT, single)[..., 9].copy()


def configuration_derivative(robot: SpatialRobot, q: ArrayLike, qd: ArrayLike) -> Array:
    """dq/dt for the velocity v: ``p0' = R0 v0``, ``quat0' = quat0 (x) [w0, 0] / 2``,
    ``q_m' = qd_m``.

    The quaternion rate uses ``q`` as given, so ``|quat0|`` is constant along exact
    solutions (``R0`` uses the renormalised quaternion).

    Returns
    -------
    ndarray, shape (7+n,) or (N, 7+n)
    """
    Q, single = _states(robot, q)
    V = _rows("qd", qd, Q.shape[0], robot.nv)
    OUT = np.empty_like(Q)
    _k.batch_configuration_rate(Q, V, OUT)
    return _out(OUT, single)


def orientation_error(R: ArrayLike, R_d: ArrayLike) -> Array:
    """The attitude error ``e_R = vee(R_d^T R - R^T R_d) / 2``.

    Parameters
    ----------
    R, R_d : array_like, shape (3, 3)
        Actual and desired attitude (rotation matrices, world axes).

    Returns
    -------
    ndarray, shape (3,)
        ``sin(angle) * axis`` of ``R_d^T R`` (axis in the R_d frame); zero iff R = R_d for
        errors below 90 degrees.

    References
    ----------
    Lee, Leok & McClamroch (2010), eq. (8).
    """
    from spacerobot.spatial import _loop

    R_arr = np.ascontiguousarray(R, dtype=np.float64)
    Rd = np.ascontiguousarray(R_d, dtype=np.float64).reshape(9)
    e, _ = _loop.attitude_map(R_arr, Rd)
    out: Array = e
    return out


def null_space_projector(J: ArrayLike) -> Array:
    """``N = I - J^+ J`` with ``J^+ = J^T (J J^T)^-1``, the orthogonal projector onto ker J.

    Parameters
    ----------
    J : array_like, shape (m, n)
        A full-row-rank task Jacobian (m <= n).

    Returns
    -------
    ndarray, shape (n, n)
        Symmetric, idempotent, with ``J N = 0``.
    """
    A = np.asarray(J, dtype=np.float64)
    P: Array = np.eye(A.shape[1]) - A.T @ np.linalg.solve(A @ A.T, A)
    return P
