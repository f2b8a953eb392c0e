"""The planar engine's packed layouts: what its compiled loop reads, and how to pack it.

The compiled closed loop (:mod:`spacerobot.planar._loop`) reads every scenario through a few
float vectors: the controller's gains ``cp`` (slots ``CP_*``), the network input map ``ip``
(slots ``IP_*``), the stop options ``so`` (``SO_*``, shared with the spatial engine), and writes
one flat log row per sample (groups ``LOG_GROUPS``). This module owns those layouts and the
functions that fill them; it is pure Python, so the scenario checks and the file loader use it
without compiling anything.

Glossary
--------
n, d    : joints, and d = 3 + n generalized coordinates.
p, L    : network channels and basis length ``L = 1 + N p``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot.control.controllers import (
    CNNL2Controller,
    ComputedTorque,
    Controller,
    TaskSpacePD,
    spatial_only_fields,
)
from spacerobot.control.inputs import INPUT_MAPS, InputMap, basis_length

__all__ = [
    "CP_SIZE",
    "IP_SIZE",
    "LOG_GROUPS",
    "log_layout",
    "n_inputs",
    "n_states",
    "network_size",
    "pack_controller",
    "pack_inputs",
]

Array = NDArray[np.float64]

# the packed controller vector ``cp``
(
    CP_KIND, CP_K1, CP_K2, CP_ETA1, CP_ETA2, CP_XI1, CP_XI2, CP_RHO1, CP_NETWORKS, CP_FILTER,
    CP_TAU_F, CP_KP, CP_KD, _CP_RESERVED, CP_ORDER,
) = range(15)  # fmt: skip
CP_SIZE = 15
KIND_CNN, KIND_PD, KIND_CT, KIND_USER = 0.0, 1.0, 2.0, 3.0

# the packed input-map vector ``ip``
IP_KIND, IP_Z1, IP_CX, IP_CY, IP_R, IP_V, IP_A, IP_QD, IP_Z1D = range(9)
IP_SIZE = 9

# log groups, in order; widths from log_layout
LOG_GROUPS = (
    "t", "q", "qd", "x", "xdot", "xd", "xd_dot", "z1", "z2", "tau", "tau_m", "tau_d",
    "f1", "f2", "f1_hat", "f2_hat", "W1_fro", "W2_fro", "manipulability", "qbar", "qbar_dot",
    "s_hat", "qdd", "theta", "W1", "W2", "base_wrench", "base_command", "wheel_speed",
    "base_totals",
)  # fmt: skip
(
    G_T, G_Q, G_QD, G_X, G_XDOT, G_XD, G_XD1, G_Z1, G_Z2, G_TAU, G_TAUM, G_TAUD, G_F1, G_F2,
    G_F1H, G_F2H, G_W1F, G_W2F, G_MANIP, G_QBAR, G_QBARD, G_SHAT, G_QDD, G_THETA, G_W1, G_W2,
    G_BW, G_BC, G_WS, G_BT,
) = range(30)  # fmt: skip
#: Logged groups that are one number per sample.
SCALAR_GROUPS = ("t", "W1_fro", "W2_fro", "manipulability")


def n_inputs(input_map: InputMap, n: int) -> int:
    """p, the number of network channels for an n-joint planar arm (18 for n = 2)."""
    if input_map.kind == "velocity_free":
        return 2 * (2 * n + 1) + 8
    return 2 * (n + 1) + n + 10


def network_size(controller: Controller, n: int) -> int:
    """L, the basis length (0 for controllers without networks)."""
    if not isinstance(controller, CNNL2Controller):
        return 0
    return basis_length(controller.order, n_inputs(controller.input_map, n))


def n_states(controller: Controller, n: int) -> int:
    """Number of controller states integrated with the plant: the weights W1 (L, 2), W2 (L, n)
    and, with the command filter, alpha (n,)."""
    if not isinstance(controller, CNNL2Controller):
        return 0
    filt = n if controller.derivative == "filter" else 0
    return network_size(controller, n) * (2 + n) + filt


def check_controller(controller: Controller) -> None:
    """The planar engine runs the four controllers without their *spatial* fields.

    Raises
    ------
    ValueError
        Naming a spatial-only field that is set, or an unknown controller class.
    """
    from spacerobot.control.user import CompiledController, PythonController

    builtin = CNNL2Controller | TaskSpacePD | ComputedTorque
    if not isinstance(controller, builtin | CompiledController | PythonController):
        raise ValueError(f"controller: the planar engine cannot run {type(controller).__name__}")
    extra = spatial_only_fields(controller)
    if extra:
        raise ValueError(
            f"controller.{extra[0]}: acts on spatial robots only (the planar law has no "
            "null-space term); leave it out"
        )


def pack_controller(controller: Controller) -> Array:
    """The gains as the compiled loop's vector ``cp`` (layout ``CP_*``)."""
    cp = np.zeros(CP_SIZE)
    if isinstance(controller, CNNL2Controller):
        c = controller
        cp[CP_KIND] = KIND_CNN
        cp[CP_K1], cp[CP_K2] = c.k1, c.k2
        cp[CP_ETA1], cp[CP_ETA2], cp[CP_XI1], cp[CP_XI2] = c.eta1, c.eta2, c.xi1, c.xi2
        cp[CP_RHO1] = c.rho1
        cp[CP_NETWORKS] = 1.0 if c.networks else 0.0
        cp[CP_FILTER] = 1.0 if c.derivative == "filter" else 0.0
        cp[CP_TAU_F], cp[CP_ORDER] = c.filter_time, c.order
    elif isinstance(controller, TaskSpacePD | ComputedTorque):
        kind = KIND_PD if isinstance(controller, TaskSpacePD) else KIND_CT
        cp[CP_KIND], cp[CP_KP], cp[CP_KD] = kind, controller.kp, controller.kd
    else:  # a user's controller: no built-in gains
        check_controller(controller)
        cp[CP_KIND] = KIND_USER
    return cp


def pack_inputs(input_map: InputMap, scale: tuple[Any, float, float]) -> Array:
    """The compiled loop's vector ``ip`` given a reference's ``(c (2,), R, R omega)``."""
    c = np.asarray(input_map.centre if input_map.centre is not None else scale[0], dtype=float)
    if c.shape != (2,):
        raise ValueError(f"input_map.centre: a planar robot needs 2 values, got {c.tolist()}")
    radius = float(input_map.radius if input_map.radius is not None else scale[1])
    speed = float(input_map.speed if input_map.speed is not None else scale[2])
    ip = np.zeros(IP_SIZE)
    ip[IP_KIND] = INPUT_MAPS.index(input_map.kind)
    ip[IP_Z1], ip[IP_CX], ip[IP_CY], ip[IP_R] = input_map.z1_scale, c[0], c[1], radius
    ip[IP_V], ip[IP_A] = speed, speed * speed / radius
    ip[IP_QD], ip[IP_Z1D] = input_map.qd_scale, input_map.z1d_scale
    return ip


def log_widths(
    n: int, L: int, log_theta: bool, log_weights: bool, base: Any = None
) -> dict[str, int]:
    """Columns of each logged group (0: not logged); ``base``: the scenario's base actuation
    (the base groups are not logged without one)."""
    from spacerobot.control.base import base_log_widths

    d = 3 + n
    return {
        "t": 1, "q": d, "qd": d, "x": 2, "xdot": 2, "xd": 2, "xd_dot": 2, "z1": 2, "z2": n,
        "tau": n, "tau_m": n, "tau_d": n, "f1": 2, "f2": n, "f1_hat": 2, "f2_hat": n,
        "W1_fro": 1, "W2_fro": 1, "manipulability": 1, "qbar": n, "qbar_dot": n, "s_hat": 2,
        "qdd": d, "theta": L if log_theta else 0, "W1": 2 * L if log_weights else 0,
        "W2": n * L if log_weights else 0, **base_log_widths(base, 3),
    }  # fmt: skip


def log_layout(
    n: int, L: int, log_theta: bool, log_weights: bool, base: Any = None
) -> tuple[NDArray[np.int64], dict[str, tuple[int, int]], int]:
    """Offsets of the groups in a log row (-1: not logged), their ``(offset, width)`` spans by
    name, and the row width."""
    widths = log_widths(n, L, log_theta, log_weights, base)
    offsets = np.full(len(LOG_GROUPS), -1, dtype=np.int64)
    spans: dict[str, tuple[int, int]] = {}
    o = 0
    for g, name in enumerate(LOG_GROUPS):
        w = widths[name]
        if w > 0:
            offsets[g] = o
            spans[name] = (o, w)
            o += w
    return offsets, spans, o
