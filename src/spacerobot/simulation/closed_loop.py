"""One verb to simulate a closed-loop scenario: :func:`simulate` (and :func:`simulate_batch`).

A :class:`Scenario` is immutable data: the controller's nominal robot, the true plant, the
controller, the reference, the disturbance, actuator faults, the initial condition, and the
integration settings. :func:`simulate` tabulates the time-only signals on the RK4 stage grid,
runs the compiled loop of :mod:`spacerobot.simulation._closed_loop` and returns a frozen
:class:`SimulationResult`. A run that meets a singularity, a NaN or divergence returns its
status and the data up to that point; it never raises.

References
----------
Design specification, sections 2.8 (integration) and 5.3 (initial conditions).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from spacerobot import dynamics
from spacerobot.control.controllers import CNNL2Controller, Controller
from spacerobot.disturbances import ActuatorFault, Disturbance, fault_tables
from spacerobot.references import Reference
from spacerobot.robot import PlanarRobot
from spacerobot.simulation import _closed_loop as _cl
from spacerobot.simulation._shared import stop_message, stop_messages, stop_options, unpack_log

__all__ = ["InitialCondition", "Scenario", "SimulationResult", "simulate", "simulate_batch"]

Array = NDArray[np.float64]

PAPER_Q0 = (0.0, 0.0, 0.0, math.pi / 4, 2 * math.pi / 3)
#: Most RK4 steps of one run (the stage tables take about 250 bytes a step).
MAX_STEPS = 4_000_000


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """Initial configuration and joint rates (spec section 5.3).

    Parameters
    ----------
    kind : {"matched", "rest", "explicit"}
        "matched": qdot_m(0) = q_bar(0) = J0^-1(-k1 z1(0) + xdot_d(0)) with W_hat = 0, so
        z2(0) = 0 (default); "rest": qdot(0) = 0; "explicit": ``qd_m0`` as given.
    q0 : tuple of float, length 3 + n
        ``[x0, y0, theta0, q1..qn]`` (m, rad). Default ``[0, 0, 0, pi/4, 2 pi/3]``.
    qd_m0 : tuple of float, optional
        Joint rates for "explicit", rad/s.

    The base rates always follow from zero total momentum with the TRUE parameters.
    """

    kind: str = "matched"
    q0: tuple[float, ...] = PAPER_Q0
    qd_m0: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("matched", "rest", "explicit"):
            raise ValueError(
                f"initial_condition.kind: unknown {self.kind!r}; choose matched, rest or explicit"
            )
        object.__setattr__(self, "q0", tuple(float(v) for v in self.q0))
        if self.kind == "explicit" and self.qd_m0 is None:
            raise ValueError("initial_condition.qd_m0: required when kind = 'explicit'")
        if self.qd_m0 is not None:
            object.__setattr__(self, "qd_m0", tuple(float(v) for v in self.qd_m0))
        values = self.q0 + (self.qd_m0 or ())
        if not all(math.isfinite(v) for v in values):
            raise ValueError("initial_condition: q0 and qd_m0 must be finite numbers")


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Everything one closed-loop run needs; vary it with ``dataclasses.replace``.

    Parameters
    ----------
    robot : PlanarRobot
        The nominal model the controller uses (Table 1 for the paper).
    true_robot : PlanarRobot
        The plant that is simulated (spec section 2.7).
    controller : Controller
    reference : Reference
    disturbance : Disturbance or None
        Joint-space disturbance torque tau_d(t), N m.
    faults : tuple of ActuatorFault
        Loss of effectiveness and bias per joint.
    initial_condition : InitialCondition
    t_final : float
        Duration, s (spec: 20).
    dt : float
        RK4 step, s (spec: 1e-3).
    log_every : int
        Log every this many steps (spec: 10).
    torque_limit : float or None
        |tau_i| limit in N m; None for no limit.
    torque_limit_mode : {"saturate", "abort"}
        Saturate the command, or stop the run with status "torque_limit".
    singularity_threshold : float
        Stop with status "singularity" when |det J_G0| falls below it (spec 7, item 24).
    divergence_limit : float
        Stop with status "diverged" when |z1| exceeds it, m.
    log_theta, log_weights : bool
        Also log the basis Theta (needed for gamma*_LS) and every weight entry (Fig. 4).
    name : str
    """

    robot: PlanarRobot
    true_robot: PlanarRobot
    controller: Controller
    reference: Reference
    disturbance: Disturbance | None = None
    faults: tuple[ActuatorFault, ...] = ()
    initial_condition: InitialCondition = dataclasses.field(default_factory=InitialCondition)
    t_final: float = 20.0
    dt: float = 1e-3
    log_every: int = 10
    torque_limit: float | None = None
    torque_limit_mode: str = "saturate"
    singularity_threshold: float = 1e-3
    divergence_limit: float = 10.0
    log_theta: bool = True
    log_weights: bool = False
    name: str = "scenario"

    def __post_init__(self) -> None:
        _validate_scenario(self)

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps."""
        return round(self.t_final / self.dt)


def _validate_scenario(s: Scenario) -> None:
    n = s.robot.n_joints
    if s.true_robot.n_joints != n:
        raise ValueError(f"true_robot: has {s.true_robot.n_joints} joints, robot has {n}")
    if n < 2:
        raise ValueError("robot: end-effector tracking in the plane needs at least 2 joints")
    for field in ("t_final", "dt", "singularity_threshold", "divergence_limit"):
        v = getattr(s, field)
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{field}: must be a positive finite number, got {v}")
    if s.dt > s.t_final:
        raise ValueError(f"dt: the step {s.dt} s is longer than t_final = {s.t_final} s")
    ratio = s.t_final / s.dt
    if not ratio <= MAX_STEPS:
        raise ValueError(
            f"dt: t_final / dt = {ratio:.3g} steps, more than {MAX_STEPS:,}; "
            "take a larger step or a shorter run"
        )
    steps = round(ratio)
    if abs(ratio - steps) > 1e-9 * ratio:
        raise ValueError(f"dt: t_final = {s.t_final} s is not a whole number of {s.dt} s steps")
    if not isinstance(s.log_every, int) or not 1 <= s.log_every <= max(steps, 1):
        raise ValueError(
            f"log_every: must be an integer from 1 to the number of steps ({steps}), got {s.log_every!r}"
        )
    if s.torque_limit is not None and not (s.torque_limit > 0):
        raise ValueError(f"torque_limit: must be positive (or none), got {s.torque_limit}")
    if s.torque_limit_mode not in ("saturate", "abort"):
        raise ValueError(
            f"torque_limit_mode: choose 'saturate' or 'abort', got {s.torque_limit_mode!r}"
        )
    if len(s.initial_condition.q0) != 3 + n:
        raise ValueError(
            f"initial_condition.q0: needs {3 + n} values [x0, y0, theta0, q1..q{n}], "
            f"got {len(s.initial_condition.q0)}"
        )
    qd_m0 = s.initial_condition.qd_m0
    if qd_m0 is not None and len(qd_m0) != n:
        raise ValueError(f"initial_condition.qd_m0: needs {n} joint rates, got {len(qd_m0)}")
    for i, f in enumerate(s.faults):
        if not 0 <= f.joint < n:
            raise ValueError(f"faults[{i}].joint: {f.joint} is not a joint index in 0..{n - 1}")


@dataclasses.dataclass(frozen=True)
class SimulationResult:
    """Outcome of :func:`simulate`: the decimated time series, the metrics, a status.

    Attributes
    ----------
    scenario : Scenario
    status : str
        "success", "singularity", "nan", "diverged" or "torque_limit".
    message : str
        One line for people.
    data : dict of str to ndarray
        The logged groups of ``spacerobot.simulation._closed_loop.LOG_GROUPS``, each (T, width)
        or (T,) for scalars: t, q, qd, x, xdot, xd, xd_dot, z1, z2, tau (command after any
        saturation), tau_m (actuator output), tau_d, f1, f2, f1_hat, f2_hat, W1_fro, W2_fro,
        manipulability (|det J_G0|), qbar, qbar_dot, s_hat, qdd, theta, W1 (T, L, 2), W2 (T, L, n).
    metrics : dict
        See :func:`spacerobot.analysis.metrics.tracking_metrics` and the gamma* report.
    final_state : ndarray
        The augmented state when the run ended.
    """

    scenario: Scenario
    status: str
    message: str
    data: dict[str, Array]
    metrics: dict[str, Any]
    final_state: Array

    @property
    def t(self) -> Array:
        """Time, s, shape (T,)."""
        return self.data["t"]

    @property
    def z1(self) -> Array:
        """Position error x - x_d, m, shape (T, 2)."""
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
        """Generalized coordinates, shape (T, 3 + n)."""
        return self.data["q"]

    @property
    def qd(self) -> Array:
        """Generalized velocities, shape (T, 3 + n)."""
        return self.data["qd"]

    @property
    def ok(self) -> bool:
        """Whether the run finished with status "success"."""
        return self.status == "success"


def _log_layout(
    n: int, L: int, log_theta: bool, log_weights: bool
) -> tuple[NDArray[np.int64], dict[str, tuple[int, int]], int]:
    d = 3 + n
    widths = {
        "t": 1, "q": d, "qd": d, "x": 2, "xdot": 2, "xd": 2, "xd_dot": 2, "z1": 2, "z2": n,
        "tau": n, "tau_m": n, "tau_d": n, "f1": 2, "f2": n, "f1_hat": 2, "f2_hat": n,
        "W1_fro": 1, "W2_fro": 1, "manipulability": 1, "qbar": n, "qbar_dot": n, "s_hat": 2,
        "qdd": d, "theta": L if log_theta else 0, "W1": 2 * L if log_weights else 0,
        "W2": n * L if log_weights else 0,
    }  # fmt: skip
    offsets = np.full(len(_cl.LOG_GROUPS), -1, dtype=np.int64)
    spans: dict[str, tuple[int, int]] = {}
    o = 0
    for g, name in enumerate(_cl.LOG_GROUPS):
        w = widths[name]
        if w > 0:
            offsets[g] = o
            spans[name] = (o, w)
            o += w
    return offsets, spans, o


def _initial_state(s: Scenario, ref0: Array) -> Array:
    """Augmented initial state: q0, zero-momentum rates (true model), zero weights."""
    n = s.robot.n_joints
    q0 = np.array(s.initial_condition.q0)
    ic = s.initial_condition
    if ic.kind == "rest":
        qd_m = np.zeros(n)
    elif ic.kind == "explicit":
        qd_m = np.array(ic.qd_m0, dtype=np.float64)
    else:
        J0 = dynamics.generalized_jacobian(s.robot, q0)
        z1 = dynamics.end_effector(s.robot, q0) - ref0[0]
        v = -s.controller.matched_k1() * z1 + ref0[1]
        qd_m = np.linalg.lstsq(J0, v, rcond=None)[0]
    qd_b = dynamics.zero_momentum_base_velocity(s.true_robot, q0, qd_m)
    x0 = np.zeros(2 * (3 + n) + s.controller.n_states(n))
    x0[: 3 + n] = q0
    x0[3 + n : 6 + n] = qd_b
    x0[6 + n : 6 + 2 * n] = qd_m
    if isinstance(s.controller, CNNL2Controller) and s.controller.derivative == "filter":
        # alpha(0) = q_bar(0) with W_hat = 0 (spec 2.5, option B)
        J0 = dynamics.generalized_jacobian(s.robot, q0)
        z1 = dynamics.end_effector(s.robot, q0) - ref0[0]
        v = -s.controller.k1 * z1 + ref0[1]
        x0[-n:] = np.linalg.lstsq(J0, v, rcond=None)[0]
    return x0


@dataclasses.dataclass(frozen=True)
class _Prepared:
    """A scenario packed into the arrays the compiled loop reads."""

    pt: Array
    pn: Array
    cp: Array
    ip: Array
    so: Array
    ref: Array
    taud: Array
    eff: Array
    bias: Array
    x0: Array
    L: int
    p_inputs: int
    offsets: NDArray[np.int64]
    spans: dict[str, tuple[int, int]]
    width: int
    n_rows: int


def prepare(s: Scenario) -> _Prepared:
    """Tabulate and pack a scenario for the compiled loop (stage grid t_j = j dt / 2)."""
    n = s.robot.n_joints
    steps = s.n_steps
    tj = np.arange(2 * steps + 1) * (0.5 * s.dt)
    ref = np.ascontiguousarray(s.reference.evaluate(tj), dtype=np.float64)
    if s.disturbance is None:
        taud = np.zeros((tj.size, n))
    else:
        taud = np.ascontiguousarray(s.disturbance.evaluate(tj, n), dtype=np.float64)
    eff, bias = fault_tables(s.faults, tj, n)
    ctrl = s.controller
    L = ctrl.network_size(n)
    p_inputs = ctrl.input_map.n_inputs(n) if isinstance(ctrl, CNNL2Controller) else 0
    ip = (
        ctrl.input_map.pack(s.reference.scale) if isinstance(ctrl, CNNL2Controller) else np.zeros(9)
    )
    so = stop_options(_cl, s)
    log_theta = s.log_theta and L > 0
    offsets, spans, width = _log_layout(n, L, log_theta, s.log_weights and L > 0)
    return _Prepared(
        pt=s.true_robot.packed.copy(), pn=s.robot.packed.copy(), cp=ctrl.pack(), ip=ip, so=so,
        ref=ref, taud=taud, eff=np.ascontiguousarray(eff), bias=np.ascontiguousarray(bias),
        x0=_initial_state(s, ref[0]), L=L, p_inputs=p_inputs, offsets=offsets, spans=spans,
        width=width, n_rows=steps // s.log_every + 1,
    )  # fmt: skip


_SCALARS = ("t", "W1_fro", "W2_fro", "manipulability")
_MESSAGES = stop_messages(
    singularity="stopped at t = {t:.3f} s: |det J_G0| fell below {thr:g} (dynamic singularity)",
    diverged="stopped at t = {t:.3f} s: |z1| exceeded {div:g} m or the state blew up",
)


def _finish(
    s: Scenario, prep: _Prepared, code: int, n_log: int, k: int, x: Array, log: Array
) -> SimulationResult:
    from spacerobot.simulation.metrics import scenario_metrics

    status = _cl.STATUS[code]
    n = s.robot.n_joints
    data = unpack_log(log[:n_log], prep.spans, _SCALARS, {"W1": (prep.L, 2), "W2": (prep.L, n)})
    message = stop_message(_MESSAGES, status, s, k)
    result = SimulationResult(s, status, message, data, {}, x)
    result.metrics.update(scenario_metrics(result))
    return result


def simulate(scenario: Scenario) -> SimulationResult:
    """Run one closed-loop scenario with fixed-step RK4 (compiled).

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    SimulationResult
        Never raises for runtime faults: singularities, NaNs, divergence and an aborting torque
        limit come back as a status with the data up to that point.
    """
    p = prepare(scenario)
    log = np.zeros((p.n_rows, p.width))
    code, n_log, k, x = _cl.run(
        p.pt, p.pn, p.cp, p.ip, p.so, p.ref, p.taud, p.eff, p.bias, p.x0,
        scenario.n_steps, scenario.log_every, p.L, p.p_inputs, p.offsets, log,
    )  # fmt: skip
    return _finish(scenario, p, int(code), int(n_log), int(k), x, log)


@njit(cache=True, parallel=True)
def _run_batch(  # type: ignore[no-untyped-def]
    PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF
):
    for b in prange(PT.shape[0]):
        code, n_log, k, x = _cl.run(
            PT[b], PN[b], CP[b], IP[b], SO[b], REF[b], TAUD[b], EFF[b], BIAS[b], X0[b],
            n_steps, log_every, L, p_inputs, lo, LOG[b],
        )  # fmt: skip
        OUT[b, 0] = code
        OUT[b, 1] = n_log
        OUT[b, 2] = k
        XF[b] = x


def simulate_batch(scenarios: Iterable[Scenario], *, chunk: int = 16) -> list[SimulationResult]:
    """Run many scenarios, batched into the compiled engine on all threads numba allows.

    Scenarios that share the robot size, the network size and the time grid run together in
    one compiled call (``chunk`` at a time, bounding memory); the results are identical to
    :func:`simulate` of each one, in the input order.

    Parameters
    ----------
    scenarios : iterable of Scenario
    chunk : int
        Scenarios per compiled call.

    Returns
    -------
    list of SimulationResult
    """
    items = list(scenarios)
    results: list[SimulationResult | None] = [None] * len(items)
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, s in enumerate(items):
        p_key = (
            s.robot.n_joints,
            s.controller.n_states(s.robot.n_joints),
            s.n_steps,
            s.log_every,
            s.log_theta,
            s.log_weights,
        )
        groups.setdefault(p_key, []).append(i)
    for idx in groups.values():
        for start in range(0, len(idx), chunk):
            part = idx[start : start + chunk]
            for i, r in zip(part, _batch([items[i] for i in part]), strict=True):
                results[i] = r
    return [r for r in results if r is not None]


def _batch(items: Sequence[Scenario]) -> list[SimulationResult]:
    preps = [prepare(s) for s in items]
    if len({(p.L, p.p_inputs, p.width) for p in preps}) != 1:
        return [simulate(s) for s in items]
    p0 = preps[0]

    def stack(name: str) -> Array:
        return np.ascontiguousarray(np.stack([getattr(p, name) for p in preps]))

    LOG = np.zeros((len(items), p0.n_rows, p0.width))
    OUT = np.zeros((len(items), 3), dtype=np.int64)
    XF = np.zeros((len(items), p0.x0.size))
    _run_batch(
        stack("pt"), stack("pn"), stack("cp"), stack("ip"), stack("so"), stack("ref"),
        stack("taud"), stack("eff"), stack("bias"), stack("x0"), items[0].n_steps,
        items[0].log_every, p0.L, p0.p_inputs, p0.offsets, LOG, OUT, XF,
    )  # fmt: skip
    return [
        _finish(s, p, int(o[0]), int(o[1]), int(o[2]), xf, log)
        for s, p, o, xf, log in zip(items, preps, OUT, XF, LOG, strict=True)
    ]
