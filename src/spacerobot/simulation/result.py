"""The outcome of a closed-loop run, for any robot: :class:`SimulationResult` and its metrics.

The engines log the run, add the invariants of the true plant (momentum, centre of mass) and
hand the series to :func:`run_metrics`, which computes every metric once, before the frozen,
read-only result is built. Studies, the reproduction and the CLI read the same names
(``rms_z1_5_10``, ``settling_time_5mm``, ``iae_z1``, ``gamma_star_ls``, ...).

References
----------
Design notes (``docs/design.md``), sections 5.4 and 6 (metrics), 3 (gamma*).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from spacerobot.analysis.metrics import METRIC_KEYS, tracking_metrics
from spacerobot.engines import engine, engine_for
from spacerobot.simulation.scenario import Scenario

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = [
    "BASE_METRIC_KEYS",
    "PlantResult",
    "SimulationResult",
    "base_metrics",
    "metric_names",
    "run_metrics",
]

Array = NDArray[np.float64]


#: The metrics a run with an actuated base adds: the largest wheel speed relative to the base
#: (rad/s; None without wheels), the time any base actuator spent at a limit (s), the
#: impulse of the thrusters' forces, ``sum_i int |f_i| dt`` (N s: the propellant's measure;
#: of an ideal wrench, its force's), and the largest distance of the base from its start (m).
BASE_METRIC_KEYS = ("peak_wheel_speed", "time_saturated", "propellant", "max_base_drift")


def metric_names(kind: str, based: bool = False) -> tuple[str, ...]:
    """Every metric key of a run of a ``"planar"`` or ``"spatial"`` robot: the common ones,
    the engine's own (:attr:`spacerobot.engines.Engine.METRIC_KEYS`), with ``based`` the base
    actuation's (:data:`BASE_METRIC_KEYS`), ``final_time`` and ``status``."""
    base = BASE_METRIC_KEYS if based else ()
    return (*METRIC_KEYS, *engine(kind).METRIC_KEYS, *base, "final_time", "status")


def base_series(data: dict[str, Array]) -> None:
    """Split the logged base totals into the scalar series ``base_impulse`` (N s) and
    ``time_saturated`` (s), in place (nothing for a free-floating run)."""
    totals = data.pop("base_totals", None)
    if totals is not None:
        data["base_impulse"] = np.ascontiguousarray(totals[:, 0])
        data["time_saturated"] = np.ascontiguousarray(totals[:, 1])


def base_structure(s: Scenario) -> tuple[Any, ...]:
    """What runs with a base must share to run in one batch: the actuation, its item count and
    the base controller (empty free-floating)."""
    a = s.base_actuation
    if a.name == "free_floating":
        return ()
    count = getattr(a, "count", 0)
    return (a.name, count, None if s.base_controller is None else s.base_controller.name)


def base_metrics(s: Scenario, data: Mapping[str, Array]) -> dict[str, Any]:
    """:data:`BASE_METRIC_KEYS` of a run with an actuated base."""
    pos = 2 if s.kind == "planar" else 3
    p = data["q"][:, :pos]
    speeds = data.get("wheel_speed")
    return {
        "peak_wheel_speed": None if speeds is None else float(np.abs(speeds).max()),
        "time_saturated": float(data["time_saturated"][-1]),
        "propellant": float(data["base_impulse"][-1]),
        "max_base_drift": float(np.linalg.norm(p - p[0], axis=1).max()),
    }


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
        :func:`~spacerobot.analysis.metrics.tracking_metrics` of the position error, plus the
        engine's metrics (:meth:`spacerobot.engines.Engine.metrics`: for planar runs the
        L2-gain index gamma* in its variants, for spatial runs the base attitude and the
        singular-value margin), and ``final_time`` and ``status``.
    """
    t = data["t"]
    based = scenario.base_actuation.name != "free_floating"
    if t.size < 2:
        out: dict[str, Any] = dict.fromkeys(metric_names(scenario.kind, based))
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
    out.update(engine_for(scenario).metrics(scenario, data))
    if based:
        out.update(base_metrics(scenario, data))
    out["final_time"] = float(t[-1])
    out["status"] = status
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class PlantResult:
    """Time series and invariants of one plant run (read-only arrays, T samples).

    Parameters
    ----------
    t : ndarray, shape (T,)
        Sample times in s: ``k dt`` at every ``log_every``-th step and at the final step.
    q, qd : ndarray, shape (T, nq) and (T, nv)
        Generalized coordinates and velocities (spatial: unit base quaternion; ``qd`` is v).
    tau : ndarray, shape (T, n)
        Joint torques applied at the samples (N m).
    linear_momentum : ndarray, shape (T, 2) or (T, 3)
        P (kg m/s), world frame.
    angular_momentum : ndarray, shape (T,) or (T, 3)
        L_O about the world origin (kg m^2/s).
    center_of_mass : ndarray, shape (T, 2) or (T, 3)
        r_G (m).
    kinetic_energy : ndarray, shape (T,)
        T (J).
    total_mass : float
        M, the robot's mass in kg.
    status : int
        0: reached ``t_final``; -1: stopped early (non-finite state or integrator failure),
        the arrays then end at the last good sample.
    message : str
        What happened, in words.
    nfev : int
        Number of evaluations of the dynamics (right-hand side).
    method : {"rk4", "adaptive"}
        The integrator used.
    quaternion_norm : ndarray, shape (T,), optional
        Spatial robots: ``|quat0|`` of the stored configurations.
    wheel_speeds : ndarray, shape (T, k), optional
        With reaction wheels: their speeds relative to the base (rad/s); the angular momentum
        then includes their spin momentum.
    base_wrench : ndarray, shape (T, 6) or (T, 3), optional
        With a base actuation: the wrench its actuators put on the base (base axes).

    References
    ----------
    Design notes sections 1.6 (invariants) and 1.10 (what to monitor).
    """

    t: Array
    q: Array
    qd: Array
    tau: Array
    linear_momentum: Array
    angular_momentum: Array
    center_of_mass: Array
    kinetic_energy: Array
    total_mass: float
    status: int
    message: str
    nfev: int
    method: str = "rk4"
    quaternion_norm: Array | None = None
    wheel_speeds: Array | None = None
    base_wrench: Array | None = None

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    @property
    def v(self) -> Array:
        """The generalized velocities, the same array as ``qd``."""
        return self.qd

    @property
    def success(self) -> bool:
        """Whether the run reached ``t_final``."""
        return self.status == 0

    @property
    def center_of_mass_velocity(self) -> Array:
        """``P(0) / M``, the constant CoM velocity of the exact motion (m/s)."""
        out: Array = self.linear_momentum[0] / self.total_mass
        return out

    @property
    def linear_momentum_drift(self) -> float:
        """``max_t |P(t) - P(0)|`` in kg m/s."""
        return float(np.linalg.norm(self.linear_momentum - self.linear_momentum[0], axis=1).max())

    @property
    def angular_momentum_drift(self) -> float:
        """``max_t |L_O(t) - L_O(0)|`` in kg m^2/s."""
        dl = self.angular_momentum - self.angular_momentum[0]
        return float((np.abs(dl) if dl.ndim == 1 else np.linalg.norm(dl, axis=1)).max())

    @property
    def momentum_drift(self) -> float:
        """The larger of :attr:`linear_momentum_drift` (kg m/s) and
        :attr:`angular_momentum_drift` (kg m^2/s): a single pass/fail figure in mixed units."""
        return max(self.linear_momentum_drift, self.angular_momentum_drift)

    @property
    def com_drift(self) -> float:
        """``max_t |r_G(t) - r_G(0) - P(0) t / M|`` in m (zero for the exact dynamics)."""
        line = self.center_of_mass[0] + np.outer(self.t - self.t[0], self.center_of_mass_velocity)
        return float(np.linalg.norm(self.center_of_mass - line, axis=1).max())

    @property
    def energy_drift(self) -> float:
        """``max_t |T(t) - T(0)|`` in J (conserved only when no torque acts)."""
        return float(np.abs(self.kinetic_energy - self.kinetic_energy[0]).max())

    @property
    def quaternion_drift(self) -> float:
        """Spatial robots: ``max_t | |quat0(t)| - 1 |``."""
        if self.quaternion_norm is None:
            raise ValueError("quaternion_drift: a planar robot has no base quaternion")
        return float(np.abs(self.quaternion_norm - 1.0).max())
