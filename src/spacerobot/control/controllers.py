"""Controllers on one interface: the paper's CNN L2-gain backstepping law and three baselines.

Each controller is a frozen dataclass of gains that packs itself into the float vector the
compiled closed loop reads (:func:`Controller.pack`). Controller state (the network weights and
the command filter) is integrated with the plant by the simulator, never hidden here.

Glossary
--------
k1, k2          : backstepping gains of eqs. (11) and (16).
eta1, eta2      : leakage (sigma-modification) gains of eqs. (17), (18).
xi1, xi2        : adaptation gains (inverse rates) of eqs. (17), (18).
rho1            : the paper's varrho_1 (Table 1 "rho1"), damping through J0^T s_hat.
kp, kd          : task-space stiffness (N/m or 1/s^2) and damping of the baselines.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from spacerobot.control.chebyshev import basis_length
from spacerobot.control.inputs import InputMap

__all__ = [
    "CONTROLLERS",
    "CNNL2Controller",
    "ComputedTorque",
    "Controller",
    "TaskSpacePD",
]

# layout of the packed controller vector ``cp`` (shared with the compiled kernel)
(
    CP_KIND,
    CP_K1,
    CP_K2,
    CP_ETA1,
    CP_ETA2,
    CP_XI1,
    CP_XI2,
    CP_RHO1,
    CP_NETWORKS,
    CP_FILTER,
    CP_TAU_F,
    CP_KP,
    CP_KD,
    _CP_RESERVED,
    CP_ORDER,
) = range(15)
CP_SIZE = 15
KIND_CNN, KIND_PD, KIND_CT = 0.0, 1.0, 2.0


def _check_positive(owner: object, *fields: str) -> None:
    for field in fields:
        v = getattr(owner, field)
        if isinstance(v, bool) or not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"controller.{field}: must be a positive number, got {v!r}")


@dataclasses.dataclass(frozen=True)
class Controller:
    """Base of all controllers: a name, a packed gain vector and its state size."""

    name: ClassVar[str] = "controller"
    k1_matched: ClassVar[float | None] = None

    def pack(self) -> NDArray[np.float64]:
        """Gains as the compiled kernel's float vector (layout ``CP_*``)."""
        raise NotImplementedError

    def network_size(self, n_joints: int) -> int:
        """L, the basis length (0 for controllers without networks)."""
        return 0

    def n_states(self, n_joints: int) -> int:
        """Number of controller states integrated with the plant."""
        return 0

    def matched_k1(self) -> float:
        """The k1 of the "matched" initial joint rates (spec section 5.3)."""
        return 10.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-number description with a 'type' key."""
        d = dataclasses.asdict(self)
        d["type"] = self.name
        return d


@dataclasses.dataclass(frozen=True)
class CNNL2Controller(Controller):
    """Adaptive backstepping with Chebyshev networks and L2-gain attenuation.

    Parameters
    ----------
    k1, k2, eta1, eta2, xi1, xi2, rho1 : float
        Table 1: 10, 5, 0.5, 0.7, 0.3, 0.5, 2.2.
    order : int
        Chebyshev order N (Table 1: 3, giving L = 55 with the default input map).
    input_map : InputMap
        How X is formed (spec section 2.3).
    networks : bool
        False holds W1_hat = W2_hat = 0: the plain backstepping baseline.
    derivative : {"analytic", "filter"}
        Option A (exact, default) or B (first-order command filter, time constant
        ``filter_time``) for dq_bar/dt (spec section 2.5).
    filter_time : float
        tau_f of option B, s (spec: 0.01).

    References
    ----------
    Zhang et al. (2015), eqs. (8) to (18); spec section 2.4.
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
    input_map: InputMap = dataclasses.field(default_factory=InputMap)
    networks: bool = True
    derivative: str = "analytic"
    filter_time: float = 0.01

    def __post_init__(self) -> None:
        _check_positive(self, "k1", "k2", "xi1", "xi2", "filter_time")
        for field in ("eta1", "eta2", "rho1"):
            v = getattr(self, field)
            if isinstance(v, bool) or not (
                isinstance(v, int | float) and math.isfinite(v) and v >= 0
            ):
                raise ValueError(f"controller.{field}: must be a non-negative number, got {v!r}")
        if not isinstance(self.order, int) or isinstance(self.order, bool) or self.order < 1:
            raise ValueError(
                f"controller.order: the Chebyshev order must be an integer >= 1, got {self.order!r}"
            )
        if self.derivative not in ("analytic", "filter"):
            raise ValueError(
                f"controller.derivative: unknown {self.derivative!r}; choose 'analytic' or 'filter'"
            )
        if self.input_map.kind == "velocity" and self.derivative == "analytic":
            raise ValueError(
                "controller.input_map.kind: the 'velocity' map needs derivative = 'filter' "
                "(its exact rate would need accelerations)"
            )

    def pack(self) -> NDArray[np.float64]:
        cp = np.zeros(CP_SIZE)
        cp[CP_KIND] = KIND_CNN
        cp[CP_K1], cp[CP_K2] = self.k1, self.k2
        cp[CP_ETA1], cp[CP_ETA2], cp[CP_XI1], cp[CP_XI2] = self.eta1, self.eta2, self.xi1, self.xi2
        cp[CP_RHO1] = self.rho1
        cp[CP_NETWORKS] = 1.0 if self.networks else 0.0
        cp[CP_FILTER] = 1.0 if self.derivative == "filter" else 0.0
        cp[CP_TAU_F], cp[CP_ORDER] = self.filter_time, self.order
        return cp

    def network_size(self, n_joints: int) -> int:
        return basis_length(self.order, self.input_map.n_inputs(n_joints))

    def n_states(self, n_joints: int) -> int:
        L = self.network_size(n_joints)
        return L * (2 + n_joints) + (n_joints if self.derivative == "filter" else 0)

    def matched_k1(self) -> float:
        return self.k1

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d["input_map"] = {
            k: v for k, v in dataclasses.asdict(self.input_map).items() if v is not None
        }
        return d


@dataclasses.dataclass(frozen=True)
class TaskSpacePD(Controller):
    """Task-space PD through the nominal generalized Jacobian: tau = J0^T (-kp z1 - kd z1dot).

    Parameters
    ----------
    kp : float
        Stiffness, N/m.
    kd : float
        Damping, N s/m.
    """

    name: ClassVar[str] = "pd"
    kp: float = 200.0
    kd: float = 40.0

    def __post_init__(self) -> None:
        _check_positive(self, "kp", "kd")

    def pack(self) -> NDArray[np.float64]:
        cp = np.zeros(CP_SIZE)
        cp[CP_KIND], cp[CP_KP], cp[CP_KD] = KIND_PD, self.kp, self.kd
        return cp


@dataclasses.dataclass(frozen=True)
class ComputedTorque(Controller):
    """Nominal-model computed torque (feedback linearisation through J0 and M0).

    ``qdd_cmd = J0^+ (xddot_d - kd z1dot - kp z1 - J0dot qdot_m)``, ``tau = M0 qdd_cmd + c0``.

    Parameters
    ----------
    kp : float
        1/s^2 (default 100: natural frequency 10 rad/s).
    kd : float
        1/s (default 20: critical damping).
    """

    name: ClassVar[str] = "computed_torque"
    kp: float = 100.0
    kd: float = 20.0

    def __post_init__(self) -> None:
        _check_positive(self, "kp", "kd")

    def pack(self) -> NDArray[np.float64]:
        cp = np.zeros(CP_SIZE)
        cp[CP_KIND], cp[CP_KP], cp[CP_KD] = KIND_CT, self.kp, self.kd
        return cp


def _backstepping(**kwargs: Any) -> CNNL2Controller:
    return CNNL2Controller(networks=False, **kwargs)


CONTROLLERS: dict[str, Any] = {
    "cnn_l2": CNNL2Controller,
    "backstepping": _backstepping,
    "pd": TaskSpacePD,
    "computed_torque": ComputedTorque,
}
