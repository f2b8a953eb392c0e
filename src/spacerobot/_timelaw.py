"""The quintic rest-to-rest time law of the straight-line and point-to-point references.

``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` for tau in [0, 1] (zero velocity and acceleration at
both ends), held at 0 before and at 1 after the move, with its first three time derivatives.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

__all__ = ["blend", "quintic"]


def quintic(tau: Array, duration: float) -> Array:
    """s(tau) and its first three time derivatives, shape (T, 4); held outside [0, 1)."""
    u = np.clip(tau, 0.0, 1.0)
    moving = (tau >= 0.0) & (tau < 1.0)
    s = u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
    sd = 30.0 * u**2 * (1.0 - u) ** 2 / duration
    sdd = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / duration**2
    sddd = np.where(moving, 60.0 * (1.0 - 6.0 * u + 6.0 * u**2), 0.0) / duration**3
    return np.stack([s, sd, sdd, sddd], axis=-1)


def blend(p0: Array, p1: Array, tau: Array, duration: float) -> Array:
    """``(1 - s) p0 + s p1`` (exact at both ends) and its derivatives, shape (T, 4, 2)."""
    s = quintic(tau, duration)
    out = s[:, :, None] * (p1 - p0)[:, None, :]
    out[:, 0] = (1.0 - s[:, :1]) * p0 + s[:, :1] * p1
    return out
