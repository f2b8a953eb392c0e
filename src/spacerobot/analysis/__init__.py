"""Post-hoc analysis of runs: metrics, the L2-gain index, Theorem 4's conditions, bootstrap CIs.

Analysis reads arrays and results; it never imports the simulator.

References
----------
Zhang et al. (2015), eqs. (19), (20), (31), (32); design specification sections 1.11, 3, 4, 6.
"""

from spacerobot.analysis.bootstrap import Estimate, bootstrap_estimate, paired_quantity
from spacerobot.analysis.gamma import GammaReport, gamma_star, ridge_weights
from spacerobot.analysis.metrics import (
    count_overshoots,
    first_crossing,
    settling_time,
    tracking_metrics,
)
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
    "Estimate",
    "GammaReport",
    "Theorem4Report",
    "bootstrap_estimate",
    "bounds_along",
    "check_gains",
    "count_overshoots",
    "first_crossing",
    "format_gain_table",
    "gamma_star",
    "model_bounds",
    "paired_quantity",
    "ridge_weights",
    "settling_time",
    "tracking_metrics",
]
