"""Post-hoc analysis of runs: metrics, the L2-gain index, Theorem 4's conditions, bootstrap CIs.

Analysis reads arrays and results; it never imports the simulator. Names are imported on first
use, so reading :mod:`spacerobot.analysis.metrics` compiles nothing.

References
----------
Zhang et al. (2015), eqs. (19), (20), (31), (32); design notes (``docs/design.md``) sections 1.11, 3, 4, 6.
"""

from __future__ import annotations

from spacerobot._lazy import lazy

_EXPORTS = {
    "Estimate": "bootstrap", "bootstrap_estimate": "bootstrap", "paired_quantity": "bootstrap",
    "GammaReport": "gamma", "gamma_star": "gamma", "ridge_weights": "gamma",
    "count_overshoots": "metrics", "first_crossing": "metrics", "settling_time": "metrics",
    "tracking_metrics": "metrics",
    "Bounds": "theorem4", "Theorem4Report": "theorem4", "bounds_along": "theorem4",
    "check_gains": "theorem4", "format_gain_table": "theorem4", "model_bounds": "theorem4",
}  # fmt: skip

__all__ = sorted(_EXPORTS)


__getattr__ = lazy(__name__, {k: f"spacerobot.analysis.{v}" for k, v in _EXPORTS.items()})
