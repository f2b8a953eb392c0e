"""The spatial engine's packed layouts: what its compiled loop reads, and how to pack it.

The compiled closed loop (:mod:`spacerobot.spatial._loop`) reads every scenario through a few
float vectors: the task ``tk`` (slots ``TK_*``), the controller's gains ``cp`` (``CP_*``), the
network input map ``ip`` (``IP_*``), the stop options ``so`` (``SO_*``, shared with the planar
engine), and writes one flat log row per sample (groups ``LOG_GROUPS``). This module owns those
layouts, the spatial defaults of the controllers' *spatial* fields, and the functions that fill
the vectors; it is pure Python, so scenario checks and file loading use it without compiling.

Glossary
--------
n, m  : joints, and the task dimension (3: position; 6: position and attitude).
p, L  : network channels ``2n + m + 9`` and basis length ``L = 1 + N p``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.control.controllers import (
    CNNL2Controller,
    ComputedTorque,
    Controller,
    TaskSpacePD,
)
from spacerobot.control.inputs import InputMap, basis_length

__all__ = [
    "CP_SIZE",
    "IP_SIZE",
    "LOG_GROUPS",
    "SPATIAL_DEFAULTS",
    "log_layout",
    "n_inputs",
    "n_states",
    "network_size",
    "pack_controller",
    "pack_inputs",
]

Array = NDArray[np.float64]

# task vector ``tk``: frame row, m, R_d (9), then the task-joint mask (n) and q_home (n)
TK_FRAME, TK_DIM, TK_RD, TK_MASK = 0, 1, 2, 11  # mask at 11, home at 11 + n

# controller vector ``cp``
(
    CP_KIND, CP_K1, CP_K2, CP_ETA1, CP_ETA2, CP_XI1, CP_XI2, CP_RHO1, CP_NETWORKS, CP_FILTER,
    CP_TAU_F, CP_KP, CP_KD, CP_ORDER, CP_K_NULL, CP_NULL_KP, CP_NULL_KD, CP_FD_STEP,
) = range(18)  # fmt: skip
CP_SIZE = 18
KIND_CNN, KIND_PD, KIND_CT, KIND_USER = 0.0, 1.0, 2.0, 3.0

# input-map vector ``ip``
IP_Z1, IP_C, IP_R, IP_V = 0, 1, 4, 5
IP_SIZE = 6

# log groups, in order (widths: log_layout)
LOG_GROUPS = (
    "t", "q", "v", "x", "xdot", "xd", "xd_dot", "z1", "z2", "tau", "tau_m", "tau_d", "qbar",
    "qbar_dot", "s_hat", "f1", "f1_hat", "f2_hat", "W1_fro", "W2_fro", "sigma_min",
    "attitude_error", "base_wrench", "base_command", "wheel_speed", "base_totals",
)  # fmt: skip
(
    G_T, G_Q, G_V, G_X, G_XDOT, G_XD, G_XD1, G_Z1, G_Z2, G_TAU, G_TAUM, G_TAUD, G_QBAR, G_QBARD,
    G_SHAT, G_F1, G_F1H, G_F2H, G_W1F, G_W2F, G_SIG, G_ATT, G_BW, G_BC, G_WS, G_BT,
) = range(26)  # fmt: skip
#: Logged groups that are one number per sample.
SCALAR_GROUPS = ("t", "W1_fro", "W2_fro", "sigma_min")

#: Defaults of the controllers' *spatial* fields (None in the controller dataclasses).
SPATIAL_DEFAULTS: dict[str, dict[str, float]] = {
    "cnn_l2": {"k_null": 1.0, "fd_step": 1e-6},
    "backstepping": {"k_null": 1.0, "fd_step": 1e-6},
    "pd": {"null_damping": 1.0, "null_stiffness": 0.0, "fd_step": 1e-6},
    "computed_torque": {"null_damping": 2.0, "null_stiffness": 1.0, "fd_step": 1e-6},
}


def spatial_field(controller: Controller, field: str) -> float:
    """A *spatial* field's value: the controller's, or the spatial default when None."""
    value = getattr(controller, field)
    return SPATIAL_DEFAULTS[controller.name][field] if value is None else float(value)


def n_inputs(input_map: InputMap, n: int, m: int = 3) -> int:
    """p = 2n + m + 9, the number of network channels."""
    return 2 * n + m + 9


def network_size(controller: Controller, n: int, m: int = 3) -> int:
    """L, the basis length (0 without networks)."""
    if not isinstance(controller, CNNL2Controller):
        return 0
    return basis_length(controller.order, n_inputs(controller.input_map, n, m))


def n_states(controller: Controller, n: int, m: int = 3) -> int:
    """Controller states integrated with the plant: W1 (L, m), W2 (L, n), alpha (n, filter)."""
    if not isinstance(controller, CNNL2Controller):
        return 0
    filt = n if controller.derivative == "filter" else 0
    return network_size(controller, n, m) * (m + n) + filt


def check_controller(controller: Controller) -> None:
    """The spatial engine runs the four controllers, with the velocity-free input map.

    Raises
    ------
    ValueError
        For the planar-only "velocity" input map or an unknown controller class.
    """
    from spacerobot.control.user import CompiledController, PythonController

    builtin = CNNL2Controller | TaskSpacePD | ComputedTorque
    if not isinstance(controller, builtin | CompiledController | PythonController):
        raise ValueError(f"controller: the spatial engine cannot run {type(controller).__name__}")
    if isinstance(controller, CNNL2Controller) and controller.input_map.kind != "velocity_free":
        raise ValueError(
            "controller.input_map.kind: spatial robots use the 'velocity_free' map; leave it out"
        )


def pack_controller(controller: Controller) -> Array:
    """The gains as the compiled loop's vector ``cp`` (layout ``CP_*``)."""
    check_controller(controller)
    cp = np.zeros(CP_SIZE)
    c: Any = controller
    if not isinstance(c, CNNL2Controller | TaskSpacePD | ComputedTorque):  # a user's
        cp[CP_KIND] = KIND_USER
        return cp
    cp[CP_FD_STEP] = spatial_field(c, "fd_step")
    if isinstance(c, CNNL2Controller):
        cp[CP_KIND] = KIND_CNN
        cp[CP_K1], cp[CP_K2], cp[CP_RHO1] = c.k1, c.k2, c.rho1
        cp[CP_ETA1], cp[CP_ETA2] = c.eta1, c.eta2
        cp[CP_XI1], cp[CP_XI2] = c.xi1, c.xi2
        cp[CP_NETWORKS] = 1.0 if c.networks else 0.0
        cp[CP_FILTER] = 1.0 if c.derivative == "filter" else 0.0
        cp[CP_TAU_F], cp[CP_ORDER] = c.filter_time, c.order
        cp[CP_K_NULL] = spatial_field(c, "k_null")
        return cp
    cp[CP_KIND] = KIND_PD if isinstance(c, TaskSpacePD) else KIND_CT
    cp[CP_KP], cp[CP_KD] = c.kp, c.kd
    cp[CP_NULL_KD] = spatial_field(c, "null_damping")
    cp[CP_NULL_KP] = spatial_field(c, "null_stiffness")
    return cp


def pack_inputs(input_map: InputMap, scale: tuple[ArrayLike, float, float]) -> Array:
    """The kernel's vector ``ip`` given a reference's ``(c (3,), R, R omega)``."""
    c = np.asarray(input_map.centre if input_map.centre is not None else scale[0], dtype=float)
    if c.shape != (3,):
        raise ValueError(f"input_map.centre: a spatial robot needs 3 values, got {c.tolist()}")
    ip = np.zeros(IP_SIZE)
    ip[IP_Z1] = input_map.z1_scale
    ip[IP_C : IP_C + 3] = c
    ip[IP_R] = input_map.radius if input_map.radius is not None else scale[1]
    ip[IP_V] = input_map.speed if input_map.speed is not None else scale[2]
    return ip


def log_widths(n: int, m: int, base: Any = None) -> dict[str, int]:
    """Columns of each logged group; ``base``: the scenario's base actuation (the base groups
    are empty without one)."""
    from spacerobot.control.base import base_log_widths

    return {
        "t": 1, "q": 7 + n, "v": 6 + n, "x": 3, "xdot": 3, "xd": 3, "xd_dot": 3, "z1": m,
        "z2": n, "tau": n, "tau_m": n, "tau_d": n, "qbar": n, "qbar_dot": n, "s_hat": m,
        "f1": m, "f1_hat": m, "f2_hat": n, "W1_fro": 1, "W2_fro": 1, "sigma_min": 1,
        "attitude_error": 3, **base_log_widths(base, 6),
    }  # fmt: skip


def log_width(n: int, m: int, base: Any = None) -> int:
    """Columns of a log row."""
    return sum(log_widths(n, m, base).values())


def log_layout(
    n: int, m: int, base: Any = None
) -> tuple[NDArray[np.int64], dict[str, tuple[int, int]], int]:
    """Offsets of the groups in a log row, the ``(offset, width)`` spans of those with columns,
    and the width."""
    widths = log_widths(n, m, base)
    offsets = np.zeros(len(LOG_GROUPS), dtype=np.int64)
    spans: dict[str, tuple[int, int]] = {}
    o = 0
    for g, name in enumerate(LOG_GROUPS):
        offsets[g] = o
        if widths[name]:
            spans[name] = (o, widths[name])
        o += widths[name]
    return offsets, spans, o
