"""Input maps of the Chebyshev networks: measured and desired signals scaled into [-1, 1].

The paper never defines the network input X (design notes section 7, item 16). The default is the
spec's velocity-free map (section 2.3), whose time derivative is exact from measured positions
and rates, so the analytic derivative of the virtual command needs no accelerations.

An :class:`InputMap` is pure data, the same for planar and spatial robots; each engine knows how
many channels it makes of it and packs it for its compiled loop
(:mod:`spacerobot.planar.layout`, :mod:`spacerobot.spatial.layout`).

Glossary
--------
c, R        : centre and size of the reference (m);  R omega: its speed scale (m/s).
z1          : x - x_d, the end-effector position error (m), scaled by tanh(z1 / z1_scale).
N, p, L     : Chebyshev order, number of channels, basis length ``L = 1 + N p``.
"""

from __future__ import annotations

import dataclasses
import math

from spacerobot import _validate as check

__all__ = ["INPUT_MAPS", "InputMap", "basis_length"]

INPUT_MAPS = ("velocity_free", "velocity")


def basis_length(order: int, n_inputs: int) -> int:
    """L = 1 + N p, the length of the Chebyshev basis of order N over p channels (eq. (6))."""
    return 1 + order * n_inputs


@dataclasses.dataclass(frozen=True)
class InputMap:
    """How the network input X is built (design notes section 2.3, decision).

    Parameters
    ----------
    kind : {"velocity_free", "velocity"}
        "velocity_free" (default): cos/sin of the base attitude, the joint angles (and, in the
        plane, the absolute link angles), tanh(z1/z1_scale), (x - c)/R, (x_d - c)/R and
        xdot_d/(R omega): 18 channels for the paper's robot, 2n + m + 9 for a spatial robot.
        "velocity" (planar robots only): cos/sin of theta0 and q_i, tanh(qdot_m/qd_scale),
        tanh(z1/z1_scale), tanh(z1dot/z1d_scale), (x_d - c)/R, xdot_d/(R omega),
        xddot_d/(R omega^2); it needs the command-filter derivative (its rate would need
        accelerations).
    z1_scale : float
        Scale of the position error channel, m (design notes: 0.1).
    qd_scale : float
        Joint-rate scale of the "velocity" map, rad/s (design notes: 1).
    z1d_scale : float
        Velocity-error scale of the "velocity" map, m/s (design notes: 0.5).
    centre : tuple of float, optional
        c, m: 2 values for a planar robot, 3 for a spatial one; default the reference's.
    radius, speed : float, optional
        R (m) and R omega (m/s); default the reference's size and speed.
    """

    kind: str = "velocity_free"
    z1_scale: float = 0.1
    qd_scale: float = 1.0
    z1d_scale: float = 0.5
    centre: tuple[float, ...] | None = None
    radius: float | None = None
    speed: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in INPUT_MAPS:
            raise ValueError(
                f"input_map.kind: unknown {check.shown(self.kind)}; choose one of {INPUT_MAPS}"
            )
        for field in ("z1_scale", "qd_scale", "z1d_scale", "radius", "speed"):
            v = getattr(self, field)
            if v is not None:
                check.set_field(self, field, check.positive(f"input_map.{field}", v))
        if self.centre is not None:
            try:
                c = tuple(check.finite("input_map.centre", x) for x in self.centre)
            except TypeError:
                raise ValueError(
                    f"input_map.centre: expected 2 or 3 numbers, got {check.shown(self.centre)}"
                ) from None
            if len(c) not in (2, 3) or not all(math.isfinite(x) for x in c):
                raise ValueError(
                    f"input_map.centre: expected 2 or 3 numbers, got {check.shown(self.centre)}"
                )
            check.set_field(self, "centre", c)
