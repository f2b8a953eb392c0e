"""Controllers for spatial free-floating robots: the CNN-L2 law and two baselines, one interface.

The task is the end-effector position ``x in R^3`` (``task = "position"``) or, optionally, the
position and the tool attitude (``task = "pose"``, m = 6) with the attitude error

``e_R = vee(R_d^T R - R^T R_d) / 2``   (R the tool attitude, R_d the desired one, world axes),

which is ``sin(angle) * axis`` of the error rotation ``R_d^T R`` (zero when R = R_d, first-order
equal to the rotation vector). Its rate is ``de_R/dt = E R^T omega`` with
``E = (tr(R^T R_d) I - R^T R_d) / 2`` and omega the tool's angular velocity in world axes, so the
attitude rows of the task Jacobian are ``E R^T J*_angular``; E is invertible for errors below 90
degrees. R_d is constant (by default the initial tool attitude, so that in a position task
``e_R`` measures how far the tool's attitude has drifted).

Every controller uses the NOMINAL model: ``J0`` the generalized Jacobian J* of the tool (3 x n,
or 6 x n for a pose task) with the columns of the joints outside the task set to zero, and
``M0 = H*``, ``c0 = c*`` the reduced (zero-momentum) inertia and bias. Redundancy (n > m) is
resolved in the null space of J0: ``N = I - J0^+ J0`` with ``J0^+ = J0^T (J0 J0^T)^-1``, so the
secondary motion cannot move the task (``J0 N = 0``). Joints outside the task set have zero
columns in J0, so N is the identity on them: the null-space term alone drives them, and they
are held at ``q_home`` (a second arm of a tree, for example).

**CNN-L2** (:class:`SpatialCNNL2Controller`), eqs. (8) to (18) generalised to 3-D::

    z1     = x - x_d                                   (m,)        (8)
    f1_hat = W1^T Theta,   f2_hat = W2^T Theta         W1 (L, m), W2 (L, n)
    v      = -k1 z1 + xdot_d - f1_hat
    q_bar  = J0^+ v + N q_null,   q_null = -k_null (q_m - q_home)  (11) + joint centering
    z2     = qdot_m - q_bar                                        (12)
    s_hat  = J0 qdot_m + f1_hat - xdot_d + k1 z1       (= J0 z2)   (15)
    tau    = c0 + M0 (-k2 z2 - J0^T z1 - rho1 J0^T s_hat - f2_hat + dq_bar/dt)   (16)
    dW1/dt = (Theta z1^T - eta1 |z1|^2 W1) / xi1                   (17)
    dW2/dt = (Theta z2^T - eta2 |z2|^2 W2) / xi2                   (18)

``dq_bar/dt`` is exact by default (spec 2.5, option A): with ``A = J0 J0^T`` and
``y = A^-1 (v - J0 q_null)``, ``q_bar = J0^T y + q_null`` and
``dq_bar/dt = dJ0^T y + J0^T A^-1 (dv - dJ0 q_null - J0 dq_null - dA y) + dq_null``, where
``dJ0/dt`` is the central difference of J0 along the measured motion (step ``fd_step``) and
``dv`` uses the exact rate of the velocity-free network input. Option B is the first-order
command filter ``dalpha/dt = (q_bar - alpha) / tau_f``, ``dq_bar/dt ~ (q_bar - alpha) / tau_f``
(tau_f = 0.01 s), which lags slightly.

Network input X (:class:`SpatialInputMap`), 2n + m + 9 channels, each about in [-1, 1]:
``cos q_j, sin q_j`` (all n joints, interleaved), ``tanh(z1 / 0.1 m)`` (m), ``(x - c)/R``,
``(x_d - c)/R`` and ``xdot_d / (R omega)`` (3 each, positions only), with c, R and R omega the
reference's centre, size and speed. Its rate is exact from measured positions and rates.

**Baselines**: :class:`SpatialTaskSpacePD`, ``tau = J0^T (-kp z1 - kd z1dot) + N (-d_n qdot_m -
k_n (q_m - q_home))`` (joint damping in the null space); :class:`SpatialComputedTorque`,
``qdd = J0^+ (xddot_d - kd z1dot - kp z1 - dJ0 qdot_m) + N (-d_n qdot_m - k_n (q_m - q_home))``,
``tau = M0 qdd + c0``. ``backstepping`` is the CNN-L2 law with the networks off.

Glossary
--------
k1, k2       : backstepping gains (1/s), eqs. (11), (16).
eta1, eta2   : leakage gains of eqs. (17), (18).
xi1, xi2     : adaptation gains (inverse rates) of eqs. (17), (18).
rho1         : the paper's varrho_1, damping through J0^T s_hat.
k_null       : joint-centering rate gain of q_null (1/s).
kp, kd       : task-space stiffness and damping of the baselines.
L            : basis length ``1 + N p`` (N the Chebyshev order, p the channels).

References
----------
Zhang et al. (2015), eqs. (8) to (18); design specification sections 2.2 to 2.5; Lee, Leok &
McClamroch (2010), "Geometric tracking control of a quadrotor UAV on SE(3)" (e_R and E);
Nakamura (1991), *Advanced Robotics: Redundancy and Optimization* (null-space projection).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.control.chebyshev import basis_length
from spacerobot.spatial import _closed_loop as _cl

__all__ = [
    "SPATIAL_CONTROLLERS",
    "TASKS",
    "SpatialCNNL2Controller",
    "SpatialComputedTorque",
    "SpatialController",
    "SpatialInputMap",
    "SpatialTaskSpacePD",
    "null_space_projector",
    "orientation_error",
]

Array = NDArray[np.float64]

TASKS = {"position": 3, "pose": 6}
"""Task names and their dimension m."""


def _check(owner: object, positive: tuple[str, ...], non_negative: tuple[str, ...] = ()) -> None:
    for field in positive + non_negative:
        v = getattr(owner, field)
        ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        if not ok or (v <= 0 if field in positive else v < 0):
            kind = "positive" if field in positive else "non-negative"
            raise ValueError(f"controller.{field}: must be a {kind} number, got {v!r}")


@dataclasses.dataclass(frozen=True)
class SpatialInputMap:
    """Scaling of the network input X (see the module docstring), 2n + m + 9 channels.

    Parameters
    ----------
    z1_scale : float
        s of the ``tanh(z1 / s)`` channels, m (spec 2.3: 0.1).
    centre : tuple of 3 floats, optional
        c, m; default the reference's centre.
    radius : float, optional
        R, m; default the reference's size.
    speed : float, optional
        R omega, m/s; default the reference's speed.
    """

    z1_scale: float = 0.1
    centre: tuple[float, float, float] | None = None
    radius: float | None = None
    speed: float | None = None

    def __post_init__(self) -> None:
        for field in ("z1_scale", "radius", "speed"):
            v = getattr(self, field)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"input_map.{field}: must be a positive number, got {v!r}")
        if self.centre is not None:
            c = tuple(float(x) for x in self.centre)
            if len(c) != 3 or not all(math.isfinite(x) for x in c):
                raise ValueError(f"input_map.centre: expected 3 finite numbers, got {self.centre}")
            object.__setattr__(self, "centre", c)

    def n_inputs(self, n_joints: int, task_dim: int = 3) -> int:
        """p = 2n + m + 9, the number of channels."""
        return 2 * n_joints + task_dim + 9

    def pack(self, scale: tuple[ArrayLike, float, float]) -> Array:
        """The kernel's vector ``ip`` given a reference's ``(c (3,), R, R omega)``."""
        ip = np.zeros(_cl.IP_SIZE)
        ip[_cl.IP_Z1] = self.z1_scale
        ip[_cl.IP_C : _cl.IP_C + 3] = self.centre if self.centre is not None else scale[0]
        ip[_cl.IP_R] = self.radius if self.radius is not None else scale[1]
        ip[_cl.IP_V] = self.speed if self.speed is not None else scale[2]
        return ip


@dataclasses.dataclass(frozen=True)
class SpatialController:
    """Base of the spatial controllers: a name, packed gains and the controller state size."""

    name: ClassVar[str] = "controller"

    def pack(self) -> Array:
        """Gains as the kernel's float vector (layout ``CP_*`` of the private kernel)."""
        raise NotImplementedError

    def network_size(self, n_joints: int, task_dim: int = 3) -> int:
        """L, the basis length (0 without networks)."""
        return 0

    def n_states(self, n_joints: int, task_dim: int = 3) -> int:
        """Number of controller states integrated with the plant."""
        return 0

    def matched_k1(self) -> float:
        """k1 of the "matched" initial joint rates ``q_bar(0)`` (spec 5.3)."""
        return 10.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-number description with a 'type' key."""
        d = dataclasses.asdict(self)
        d["type"] = self.name
        return d


@dataclasses.dataclass(frozen=True)
class SpatialCNNL2Controller(SpatialController):
    """Adaptive backstepping with Chebyshev networks and L2-gain attenuation, in 3-D.

    Parameters
    ----------
    k1, k2, eta1, eta2, xi1, xi2, rho1 : float
        Table 1 of the paper: 10, 5, 0.5, 0.7, 0.3, 0.5, 2.2.
    order : int
        Chebyshev order N (paper: 3); L = 1 + N (2n + m + 9), 79 for 7 joints and m = 3.
    input_map : SpatialInputMap
    networks : bool
        False holds W1 = W2 = 0: the plain backstepping baseline.
    derivative : {"analytic", "filter"}
        dq_bar/dt exactly (option A, default) or by the command filter (option B).
    filter_time : float
        tau_f of option B, s (spec: 0.01).
    k_null : float
        Joint-centering gain of the null-space term ``q_null = -k_null (q_m - q_home)``, 1/s;
        0 turns the null-space term off (minimum-norm rates).
    fd_step : float
        Time step h of the central difference for dJ0/dt, s.

    References
    ----------
    Zhang et al. (2015), eqs. (8) to (18); spec sections 2.4 and 2.5.
    """

    name: ClassVar[str] = "cnn_l2"
    k1: float = 10.0
    k2: float = 5.0
    eta1: float = 0.5
    eta2: float = 0.7
    xi1: float = 0.3
    xi2: float = 0.5
    rho1: float = 2.2
    order: int = 3
    input_map: SpatialInputMap = dataclasses.field(default_factory=SpatialInputMap)
    networks: bool = True
    derivative: str = "analytic"
    filter_time: float = 0.01
    k_null: float = 1.0
    fd_step: float = 1e-6

    def __post_init__(self) -> None:
        _check(self, ("k1", "k2", "xi1", "xi2", "filter_time", "fd_step"),
               ("eta1", "eta2", "rho1", "k_null"))  # fmt: skip
        if not isinstance(self.order, int) or isinstance(self.order, bool) or self.order < 1:
            raise ValueError(f"controller.order: must be an integer >= 1, got {self.order!r}")
        if self.derivative not in ("analytic", "filter"):
            raise ValueError(
                f"controller.derivative: unknown {self.derivative!r}; choose 'analytic' or 'filter'"
            )

    def pack(self) -> Array:
        cp = np.zeros(_cl.CP_SIZE)
        cp[_cl.CP_KIND] = _cl.KIND_CNN
        cp[_cl.CP_K1], cp[_cl.CP_K2], cp[_cl.CP_RHO1] = self.k1, self.k2, self.rho1
        cp[_cl.CP_ETA1], cp[_cl.CP_ETA2] = self.eta1, self.eta2
        cp[_cl.CP_XI1], cp[_cl.CP_XI2] = self.xi1, self.xi2
        cp[_cl.CP_NETWORKS] = 1.0 if self.networks else 0.0
        cp[_cl.CP_FILTER] = 1.0 if self.derivative == "filter" else 0.0
        cp[_cl.CP_TAU_F], cp[_cl.CP_ORDER] = self.filter_time, self.order
        cp[_cl.CP_K_NULL], cp[_cl.CP_FD_STEP] = self.k_null, self.fd_step
        return cp

    def network_size(self, n_joints: int, task_dim: int = 3) -> int:
        return basis_length(self.order, self.input_map.n_inputs(n_joints, task_dim))

    def n_states(self, n_joints: int, task_dim: int = 3) -> int:
        L = self.network_size(n_joints, task_dim)
        return L * (task_dim + n_joints) + (n_joints if self.derivative == "filter" else 0)

    def matched_k1(self) -> float:
        return self.k1

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d["input_map"] = {
            k: v for k, v in dataclasses.asdict(self.input_map).items() if v is not None
        }
        return d


@dataclasses.dataclass(frozen=True)
class SpatialTaskSpacePD(SpatialController):
    """Task-space PD through J0^T with joint damping in the null space.

    ``tau = J0^T (-kp z1 - kd z1dot) + N (-null_damping qdot_m - null_stiffness (q_m - q_home))``.

    Parameters
    ----------
    kp : float
        Stiffness, N/m (N m/rad on attitude rows).
    kd : float
        Damping, N s/m.
    null_damping : float
        Joint damping in the null space, N m s/rad (default 1: larger values make the light
        wrist joints stiff for RK4 at dt = 1 ms).
    null_stiffness : float
        Joint stiffness towards q_home in the null space, N m/rad.
    fd_step : float
        Unused (the PD law needs no dJ0/dt); kept for one packed layout.
    """

    name: ClassVar[str] = "pd"
    kp: float = 200.0
    kd: float = 40.0
    null_damping: float = 1.0
    null_stiffness: float = 0.0
    fd_step: float = 1e-6

    def __post_init__(self) -> None:
        _check(self, ("kp", "kd", "fd_step"), ("null_damping", "null_stiffness"))

    def pack(self) -> Array:
        cp = np.zeros(_cl.CP_SIZE)
        cp[_cl.CP_KIND], cp[_cl.CP_KP], cp[_cl.CP_KD] = _cl.KIND_PD, self.kp, self.kd
        cp[_cl.CP_NULL_KD], cp[_cl.CP_NULL_KP] = self.null_damping, self.null_stiffness
        cp[_cl.CP_FD_STEP] = self.fd_step
        return cp


@dataclasses.dataclass(frozen=True)
class SpatialComputedTorque(SpatialController):
    """Nominal computed torque through J0^+ and M0 with a null-space joint servo.

    ``qdd = J0^+ (xddot_d - kd z1dot - kp z1 - dJ0 qdot_m) + N (-null_damping qdot_m -
    null_stiffness (q_m - q_home))``, ``tau = M0 qdd + c0``.

    Parameters
    ----------
    kp : float
        1/s^2 (default 100: 10 rad/s).
    kd : float
        1/s (default 20: critical damping).
    null_damping : float
        1/s.
    null_stiffness : float
        1/s^2.
    fd_step : float
        Time step of the central difference for dJ0/dt, s.
    """

    name: ClassVar[str] = "computed_torque"
    kp: float = 100.0
    kd: float = 20.0
    null_damping: float = 2.0
    null_stiffness: float = 1.0
    fd_step: float = 1e-6

    def __post_init__(self) -> None:
        _check(self, ("kp", "kd", "fd_step"), ("null_damping", "null_stiffness"))

    def pack(self) -> Array:
        cp = np.zeros(_cl.CP_SIZE)
        cp[_cl.CP_KIND], cp[_cl.CP_KP], cp[_cl.CP_KD] = _cl.KIND_CT, self.kp, self.kd
        cp[_cl.CP_NULL_KD], cp[_cl.CP_NULL_KP] = self.null_damping, self.null_stiffness
        cp[_cl.CP_FD_STEP] = self.fd_step
        return cp


def _backstepping(**kwargs: Any) -> SpatialCNNL2Controller:
    return SpatialCNNL2Controller(networks=False, **kwargs)


SPATIAL_CONTROLLERS: dict[str, Any] = {
    "cnn_l2": SpatialCNNL2Controller,
    "backstepping": _backstepping,
    "pd": SpatialTaskSpacePD,
    "computed_torque": SpatialComputedTorque,
}
"""Registry: controller type name -> factory taking the gains as keywords."""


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
    R_arr = np.asarray(R, dtype=np.float64)
    Rd = np.ascontiguousarray(R_d, dtype=np.float64).reshape(9)
    e, _ = _cl.attitude_map(np.ascontiguousarray(R_arr), Rd)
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
