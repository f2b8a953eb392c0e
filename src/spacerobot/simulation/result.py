"""The outcome of a closed-loop run, for any robot: :class:`SimulationResult` and its metrics.

The engines log the run, add the invariants of the true plant (momentum, centre of mass) and
hand the series to :func:`run_metrics`, which computes every metric once, before the frozen,
read-only result is built. Studies, the reproduction and the CLI read the same names
(``rms_z1_5_10``, ``settling_time_5mm``, ``iae_z1``, ``gamma_star_ls``, ...).

References
----------
Design specification, sections 5.4 and 6 (metrics), 3 (gamma*).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from spacerobot.analysis.metrics import METRIC_KEYS, tracking_metrics
from spacerobot.simulation.scenario import Scenario

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = ["GAMMA_KEYS", "SPATIAL_KEYS", "SimulationResult", "metric_names", "run_metrics"]

Array = NDArray[np.float64]

#: The L2-gain keys of planar runs (lambda = 1, mu = 1e-3, over the whole run; the ``ls_z1``
#: variant has the output y = z1 alone).
GAMMA_KEYS = ("gamma_star_ls", "gamma_star_resid", "gamma_star_taud", "gamma_star_ls_z1")
#: Extra keys of spatial runs.
SPATIAL_KEYS = (
    "rms_z1_second_half",
    "max_base_attitude_deg",
    "final_base_attitude_deg",
    "max_tool_attitude_error_deg",
    "min_sigma_min",
    "quaternion_norm_drift",
)


def metric_names(kind: str) -> tuple[str, ...]:
    """Every metric key of a run of a ``"planar"`` or ``"spatial"`` robot."""
    extra = (
        (*GAMMA_KEYS, "gamma_mu", "W1_ls_fro2", "W2_ls_fro2") if kind == "planar" else SPATIAL_KEYS
    )
    return (*METRIC_KEYS, *extra, "final_time", "status")


@dataclasses.dataclass(frozen=True, eq=False)
class SimulationResult:
    """Outcome of :func:`spacerobot.simulate`: the decimated series, the metrics, a status.

    Attributes
    ----------
    scenario : Scenario
    status : str
        "success", "singularity", "nan", "diverged" or "torque_limit".
    message : str
        One line for people.
    data : dict of str to ndarray
        The logged series, read-only, each (T, width) or (T,) for scalars. Both kinds: t, q,
        x, xdot, xd, xd_dot, z1, z2, tau (command after any saturation), tau_m (actuator
        output), tau_d, qbar, qbar_dot, s_hat, f1, f1_hat, f2_hat, W1_fro, W2_fro and the true
        plant's linear_momentum, angular_momentum, center_of_mass. Planar robots add qd, f2,
        manipulability (|det J_G0|), qdd and, when logged, theta, W1 (T, L, 2), W2 (T, L, n);
        spatial robots add v, sigma_min, attitude_error (the tool's e_R), base_quaternion,
        base_attitude_angle and quaternion_norm.
    metrics : dict
        :func:`run_metrics`.
    final_state : ndarray
        The augmented state when the run ended.
    """

    scenario: Scenario
    status: str
    message: str
    data: dict[str, Array]
    metrics: dict[str, Any]
    final_state: Array

    def __post_init__(self) -> None:
        for value in self.data.values():
            value.setflags(write=False)
        self.final_state.setflags(write=False)

    @property
    def t(self) -> Array:
        """Time, s, shape (T,)."""
        return self.data["t"]

    @property
    def z1(self) -> Array:
        """Task error x - x_d, shape (T, m): position in m (then, for a pose task, e_R)."""
        return self.data["z1"]

    @property
    def z2(self) -> Array:
        """Joint-rate error qdot_m - q_bar, rad/s, shape (T, n)."""
        return self.data["z2"]

    @property
    def tau(self) -> Array:
        """Commanded joint torque, N m, shape (T, n)."""
        return self.data["tau"]

    @property
    def q(self) -> Array:
        """Generalized coordinates: (T, 3 + n) planar, (T, 7 + n) spatial."""
        return self.data["q"]

    @property
    def qd(self) -> Array:
        """Generalized velocities: planar qdot (T, 3 + n); spatial v (T, 6 + n), base twist in
        the base frame (the same array as :attr:`v`)."""
        return self.data["qd"] if "qd" in self.data else self.data["v"]

    @property
    def v(self) -> Array:
        """Generalized velocities, the same array as :attr:`qd`."""
        return self.qd

    @property
    def ok(self) -> bool:
        """Whether the run finished with status "success"."""
        return self.status == "success"

    def to_dataframe(self) -> pd.DataFrame:
        """The logged series as a table, the columns of ``timeseries.parquet``.

        Returns
        -------
        pandas.DataFrame
            One row per logged time, one column per signal component (``t``, ``q_0``,
            ``z1_0``, ``tau_1``, ...); the basis Theta and the weight matrices are left out.
        """
        from spacerobot.outputs import timeseries_frame  # pandas, on first use

        return timeseries_frame(self)

    def plot(self) -> Figure:
        """The overview figure of the run, as ``overview.png`` (``simulate --plot``) shows it.

        Returns
        -------
        matplotlib.figure.Figure
            Four panels: the trajectory, |z1|, the joint torques (named in a legend) and the
            weights' norms (planar) or the base's attitude change (spatial). Made with pyplot;
            close it (``matplotlib.pyplot.close(fig)``) when done.
        """
        from spacerobot.outputs import overview_figure  # matplotlib, on first use

        return overview_figure(self)


def run_metrics(scenario: Scenario, data: Mapping[str, Array], status: str) -> dict[str, Any]:
    """All metrics of a run (None where undefined, e.g. a window the run never reached).

    Parameters
    ----------
    scenario : Scenario
    data : mapping
        The series of :class:`SimulationResult`.
    status : str

    Returns
    -------
    dict
        :func:`~spacerobot.analysis.metrics.tracking_metrics` of the position error, plus, for
        planar runs, ``gamma_star_ls``, ``gamma_star_resid``, ``gamma_star_taud``,
        ``gamma_star_ls_z1`` (the ls variant with y = z1 alone) and the ridge fit's
        ``gamma_mu``, ``W1_ls_fro2``, ``W2_ls_fro2``; for spatial runs
        :data:`SPATIAL_KEYS`; and ``final_time`` and ``status``.
    """
    t = data["t"]
    if t.size < 2:
        out: dict[str, Any] = dict.fromkeys(metric_names(scenario.kind))
        out["final_time"] = float(t[-1]) if t.size else 0.0
        out["status"] = status
        return out
    pos = 2 if scenario.kind == "planar" else 3
    out = dict(
        tracking_metrics(
            t, data["z1"][:, :pos], data["tau"], W1_fro=data["W1_fro"], W2_fro=data["W2_fro"],
            linear_momentum=data["linear_momentum"], angular_momentum=data["angular_momentum"],
            com=data["center_of_mass"],
        )
    )  # fmt: skip
    out.update(_gamma(data) if scenario.kind == "planar" else _spatial(scenario, data))
    out["final_time"] = float(t[-1])
    out["status"] = status
    return out


def _gamma(d: Mapping[str, Array]) -> dict[str, Any]:
    from spacerobot.analysis.gamma import gamma_star

    if "theta" not in d or not np.all(np.isfinite(d["theta"])):
        return dict.fromkeys(GAMMA_KEYS)
    rep = gamma_star(
        d["t"], d["z1"], d["z2"], d["tau_d"], d["theta"], d["f1"], d["f2"],
        d["f1_hat"], d["f2_hat"],
    )  # fmt: skip
    return {
        "gamma_star_ls": rep.ls,
        "gamma_star_resid": rep.resid,
        "gamma_star_taud": rep.taud,
        "gamma_star_ls_z1": rep.ls_z1,
        "gamma_mu": rep.mu,
        "W1_ls_fro2": rep.W1_ls_fro2,
        "W2_ls_fro2": rep.W2_ls_fro2,
    }


def _spatial(s: Scenario, d: Mapping[str, Array]) -> dict[str, Any]:
    t = d["t"]
    half = t >= 0.5 * s.t_final
    e = np.linalg.norm(d["z1"][:, :3], axis=1)
    att = np.clip(np.linalg.norm(d["attitude_error"], axis=1), 0.0, 1.0)
    return {
        "rms_z1_second_half": float(np.sqrt(np.mean(e[half] ** 2))) if half.any() else None,
        "max_base_attitude_deg": float(np.degrees(d["base_attitude_angle"].max())),
        "final_base_attitude_deg": float(np.degrees(d["base_attitude_angle"][-1])),
        "max_tool_attitude_error_deg": float(np.degrees(np.arcsin(att).max())),
        "min_sigma_min": float(d["sigma_min"].min()),
        "quaternion_norm_drift": float(np.abs(d["quaternion_norm"] - 1.0).max()),
    }
