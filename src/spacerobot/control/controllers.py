"""The controller family: the paper's CNN L2-gain backstepping law and three baselines.

Each controller is a frozen dataclass of gains, the same for planar and spatial robots. It is
pure data: the engine that runs it (:mod:`spacerobot.planar.layout`,
:mod:`spacerobot.spatial.layout`) packs it into the float vector its compiled loop reads, and
knows how many controller states (network weights, command filter) it integrates with the plant.
Controller state is integrated with the plant by the simulator, never hidden here.

Fields marked *spatial* act on redundant spatial robots only (the null-space term and the
numerical rate of J0): left at None they take the spatial engine's defaults, and the planar
engine refuses a value for them.

Glossary
--------
k1, k2          : backstepping gains of eqs. (11) and (16).
eta1, eta2      : leakage (sigma-modification) gains of eqs. (17), (18).
xi1, xi2        : adaptation gains (inverse rates) of eqs. (17), (18).
rho1            : the paper's varrho_1 (Table 1 "rho1"), damping through J0^T s_hat.
kp, kd          : task-space stiffness (N/m or 1/s^2) and damping of the baselines.
k_null          : joint-centering gain of the spatial null-space term, 1/s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

from spacerobot import _validate as check
from spacerobot.control.inputs import InputMap

__all__ = [
    "CONTROLLERS",
    "Backstepping",
    "CNNL2Controller",
    "ComputedTorque",
    "Controller",
    "TaskSpacePD",
]

#: k1 of the "matched" initial joint rates for controllers without a k1 (design notes section 5.3).
BASELINE_MATCHED_K1 = 10.0
DERIVATIVES = ("analytic", "filter")


def _gains(owner: object, positive: tuple[str, ...], non_negative: tuple[str, ...] = ()) -> None:
    """Check the gain fields: finite numbers, positive or non-negative (a boolean is not a
    gain; None is allowed for the optional *spatial* fields). Stores them as floats."""
    for field in positive + non_negative:
        v = getattr(owner, field)
        if v is None and field in _OPTIONAL:
            continue
        kind = "positive" if field in positive else "non-negative"
        if not check.is_real(v):
            raise ValueError(f"controller.{field}: must be a {kind} number, got {check.shown(v)}")
        x = check.number(f"controller.{field}", v)
        if not math.isfinite(x) or (x <= 0 if field in positive else x < 0):
            raise ValueError(f"controller.{field}: must be a {kind} number, got {check.shown(v)}")
        check.set_field(owner, field, x)


_OPTIONAL = ("k_null", "fd_step", "null_damping", "null_stiffness")


@dataclasses.dataclass(frozen=True)
class Controller:
    """Base of all controllers: a registry name and the k1 of the "matched" start."""

    name: ClassVar[str] = "controller"

    def matched_k1(self) -> float:
        """The k1 of the "matched" initial joint rates (design notes section 5.3)."""
        return BASELINE_MATCHED_K1

    def to_dict(self) -> dict[str, Any]:
        """Plain-number description with a 'type' key (None fields left out)."""
        d: dict[str, Any] = {"type": self.name}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, InputMap):
                value = {k: v for k, v in dataclasses.asdict(value).items() if v is not None}
                value = {k: list(v) if isinstance(v, tuple) else v for k, v in value.items()}
            if value is not None:
                d[f.name] = value
        return d


@dataclasses.dataclass(frozen=True)
class CNNL2Controller(Controller):
    """Adaptive backstepping with Chebyshev networks and L2-gain attenuation.

    Parameters
    ----------
    k1, k2, eta1, eta2, xi1, xi2, rho1 : float
        Table 1: 10, 5, 0.5, 0.7, 0.3, 0.5, 2.2.
    order : int
        Chebyshev order N (Table 1: 3, giving L = 55 with the paper robot's default input map).
    input_map : InputMap
        How X is formed (design notes section 2.3).
    networks : bool
        False holds W1_hat = W2_hat = 0: the plain backstepping law (see :class:`Backstepping`).
    derivative : {"analytic", "filter"}
        Option A (exact, default) or B (first-order command filter, time constant
        ``filter_time``) for dq_bar/dt (design notes section 2.5).
    filter_time : float
        tau_f of option B, s (design notes: 0.01).
    k_null : float, optional
        *Spatial*: joint-centering gain of the null-space term ``q_null = -k_null (q_m -
        q_home)``, 1/s (default 1; 0 turns it off).
    fd_step : float, optional
        *Spatial*: time step of the central difference for dJ0/dt, s (default 1e-6).

    References
    ----------
    Zhang et al. (2015), eqs. (8) to (18); design notes section 2.4.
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
    k_null: float | None = None
    fd_step: float | None = None

    def __post_init__(self) -> None:
        _gains(self, ("k1", "k2", "xi1", "xi2", "filter_time", "fd_step"),
               ("eta1", "eta2", "rho1", "k_null"))  # fmt: skip
        try:
            order = check.integer("controller.order", self.order, minimum=1)
        except ValueError:
            raise ValueError(
                "controller.order: the Chebyshev order must be an integer >= 1, got "
                f"{check.shown(self.order)}"
            ) from None
        check.set_field(self, "order", order)
        if not isinstance(self.networks, bool):
            raise ValueError(
                f"controller.networks: expected true or false, got {check.shown(self.networks)}"
            )
        if not isinstance(self.input_map, InputMap):
            raise ValueError(
                f"controller.input_map: expected an InputMap, got {check.shown(self.input_map)}"
            )
        if self.derivative not in DERIVATIVES:
            raise ValueError(
                f"controller.derivative: unknown {check.shown(self.derivative)}; choose 'analytic' or 'filter'"
            )
        if self.input_map.kind == "velocity" and self.derivative == "analytic":
            raise ValueError(
                "controller.input_map.kind: the 'velocity' map needs derivative = 'filter' "
                "(its exact rate would need accelerations)"
            )

    def matched_k1(self) -> float:
        return self.k1


@dataclasses.dataclass(frozen=True)
class Backstepping(CNNL2Controller):
    """The CNN L2 law with the networks off (W1_hat = W2_hat = 0): plain backstepping.

    Takes the gains of :class:`CNNL2Controller` (the adaptation gains are unused).
    """

    name: ClassVar[str] = "backstepping"
    networks: bool = False

    def __post_init__(self) -> None:
        if self.networks is not False:
            raise ValueError("controller.networks: backstepping has no networks; leave it out")
        super().__post_init__()

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d.pop("networks", None)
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
    null_damping, null_stiffness : float, optional
        *Spatial*: joint damping (N m s/rad, default 1) and stiffness towards q_home (N m/rad,
        default 0) in the null space of J0.
    fd_step : float, optional
        *Spatial*: unused by this law; kept for one packed layout (default 1e-6).
    """

    name: ClassVar[str] = "pd"
    kp: float = 200.0
    kd: float = 40.0
    null_damping: float | None = None
    null_stiffness: float | None = None
    fd_step: float | None = None

    def __post_init__(self) -> None:
        _gains(self, ("kp", "kd", "fd_step"), ("null_damping", "null_stiffness"))


@dataclasses.dataclass(frozen=True)
class ComputedTorque(Controller):
    """Nominal-model computed torque (feedback linearisation through J0 and M0).

    ``qdd_cmd = J0^+ (xddot_d - kd z1dot - kp z1 - J0dot qdot_m)``, ``tau = M0 qdd_cmd + c0``;
    on a redundant spatial robot plus ``N (-null_damping qdot_m - null_stiffness (q_m -
    q_home))`` in the null space.

    Parameters
    ----------
    kp : float
        1/s^2 (default 100: natural frequency 10 rad/s).
    kd : float
        1/s (default 20: critical damping).
    null_damping, null_stiffness : float, optional
        *Spatial*: 1/s (default 2) and 1/s^2 (default 1).
    fd_step : float, optional
        *Spatial*: time step of the central difference for dJ0/dt, s (default 1e-6).
    """

    name: ClassVar[str] = "computed_torque"
    kp: float = 100.0
    kd: float = 20.0
    null_damping: float | None = None
    null_stiffness: float | None = None
    fd_step: float | None = None

    def __post_init__(self) -> None:
        _gains(self, ("kp", "kd", "fd_step"), ("null_damping", "null_stiffness"))


CONTROLLERS: dict[str, type[Controller]] = {
    "cnn_l2": CNNL2Controller,
    "backstepping": Backstepping,
    "pd": TaskSpacePD,
    "computed_torque": ComputedTorque,
}
"""Registry: controller type name -> class taking the gains as keywords."""


def spatial_only_fields(controller: Controller) -> tuple[str, ...]:
    """The *spatial* fields a controller sets (not None): the planar engine refuses them."""
    return tuple(f for f in _OPTIONAL if getattr(controller, f, None) is not None)
