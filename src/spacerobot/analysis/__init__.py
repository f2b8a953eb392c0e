"""Post-hoc analysis of runs: tracking metrics, the L2-gain index and Theorem 4's conditions.

Analysis reads arrays and results; it never imports the simulator.

References
----------
Zhang et al. (2015), eqs. (19), (20), (31), (32); design specification sections 1.11, 3, 4, 6.
"""

from spacerobot.analysis.gamma import GammaReport, gamma_star, ridge_weights
from spacerobot.analysis.metrics import first_crossing, settling_time, tracking_metrics
from spacerobot.analysis.theorem4 import (
    Bounds,
    Theorem4Report,
    bounds_along,
    check_gains,
    format_gain_table,
    model_bounds,
)

__all__ = [
    "Bounds",
    "GammaReport",
    "Theorem4Report",
    "bounds_along",
    "check_gains",
    "first_crossing",
    "format_gain_table",
    "gamma_star",
    "model_bounds",
    "ridge_weights",
    "settling_time",
    "tracking_metrics",
]
