"""The spatial engine: a :class:`~spacerobot.simulation.scenario.Scenario` of a spatial robot,
packed, run in the compiled loop of :mod:`spacerobot.spatial._loop`, and unpacked into a
:class:`~spacerobot.simulation.result.SimulationResult`.

The stages of a run: tabulate the reference, the disturbance and the actuator-fault tables on
the RK4 stage grid, pack the robots, the task, the controller, the input map and the stop
options (:mod:`spacerobot.spatial.layout`), compute the initial state at zero momentum with the
TRUE model, run (the base quaternion renormalised after every step), and cut the log into series
with the true plant's invariants and the base attitude. Singularities (sigma_min(J0) below the
threshold), NaNs, divergence and an aborting torque limit come back as a status.

Glossary
--------
q, v        : ``[p0, quat0 (x, y, z, w), q_m]`` and ``[v0, w0 (base frame), qd_m]``.
x, x_d      : tool position and the reference (m);  z1 = x - x_d (m,) (attitude rows e_R).
phi_0(t)    : base attitude change ``2 acos(|quat0(0) . quat0(t)|)`` (rad).

References
----------
Design notes (``docs/design.md``), sections 2.4 to 2.8 and 5.3 (initial conditions).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.actuation import ReactionWheels
from spacerobot.control.base import free_coordinates, n_base_states, pack_base
from spacerobot.control.controllers import CNNL2Controller
from spacerobot.control.user import CompiledController
from spacerobot.disturbances import fault_tables
from spacerobot.simulation._shared import (
    STATUS,
    quiet_first_class_functions,
    sampled_layout,
    stage_tables,
    stop_message,
    stop_messages,
    stop_options,
    unpack_log,
)
from spacerobot.simulation._shared import compile_notice as _compile_notice
from spacerobot.simulation.result import (
    SimulationResult,
    base_series,
    base_structure,
    run_metrics,
)
from spacerobot.simulation.sampling import Sampling, coordinate_tables, noise_table, samples
from spacerobot.simulation.scenario import Scenario
from spacerobot.spatial import _loop as _cl
from spacerobot.spatial import layout
from spacerobot.spatial.dynamics import (
    center_of_mass,
    end_effector_pose,
    mass_matrix,
    momentum,
    quaternion_matrix,
    zero_momentum_base_velocity,
)

__all__ = [
    "METRIC_KEYS",
    "MIN_LANES",
    "base_attitude_angle",
    "compile_notice",
    "control_signals",
    "initial_state",
    "lanes",
    "metrics",
    "network_size",
    "simulate",
    "simulate_many",
    "task_jacobian",
]

Array = NDArray[np.float64]

_MESSAGES = stop_messages(
    singularity="stopped at t = {t:.3f} s: sigma_min(J0) fell below {thr:g} (singularity)",
    diverged="stopped at t = {t:.3f} s: |x - x_d| exceeded {div:g} m or the state blew up",
)


def _packed(robot: Any) -> tuple[Any, Any, Any, Any]:
    """The loop's robot input ``(tree, geom, frames, coupling)`` (coupling: the mimic
    followers' table, empty for a robot without them)."""
    return (*robot.packed, robot.coupling)


def _task_vector(s: Scenario, q0: Array) -> Array:
    """tk = [frame row, m, R_d (9), mask (n), q_home (n)]."""
    n = s.robot.n_joints
    tk = np.zeros(layout.TK_MASK + 2 * n)
    tk[layout.TK_FRAME] = s.robot.frame_id(s.frame)
    tk[layout.TK_DIM] = s.task_dim
    if s.desired_attitude is not None:
        Rd = np.array(s.desired_attitude)
    else:
        Rd = end_effector_pose(s.robot, q0, frame=s.frame)[:3, :3].ravel()
    tk[layout.TK_RD : layout.TK_RD + 9] = Rd
    mask = np.ones(n) if s.task_joints is None else np.isin(np.arange(n), s.task_joints) * 1.0
    tk[layout.TK_MASK : layout.TK_MASK + n] = mask
    tk[layout.TK_MASK + n :] = q0[7:] if s.home is None else s.home
    if s.base_controller is not None:  # the arm on the held base (spacerobot.control.base)
        tk = np.concatenate([tk, free_coordinates(s.base_controller, "spatial")])
    return tk


def base_block(s: Scenario, q0: Array) -> Array | None:
    """The kernels' base block ``ba`` where the base is actuated (the held pose: the base's
    start), None free-floating: the kernels compiled for None have no base code at all (numba
    prunes ``ba is not None``)."""
    if s.base_actuation.name == "free_floating":
        return None
    R0 = quaternion_matrix(q0[3:7])
    return pack_base(s.base_actuation, s.base_controller, "spatial", np.r_[q0[:3], R0.ravel()])


def _start_base_velocity(s: Scenario, q0: Array, v_m: Array) -> Array:
    """The base twist at the start: zero momentum free-floating; with a hold, zero in the held
    coordinates and zero momentum in the free ones (eq. 2 of :mod:`spacerobot.control.base`)."""
    if s.base_controller is None:
        return zero_momentum_base_velocity(s.true_robot, q0, v_m)
    free = free_coordinates(s.base_controller, "spatial") > 0
    H = mass_matrix(s.true_robot, q0)
    vb = np.zeros(6)
    if free.any():
        f = np.flatnonzero(free)
        vb[f] = -np.linalg.solve(H[np.ix_(f, f)], H[f, 6:] @ v_m)
    return vb


def task_jacobian(scenario: Scenario, q: ArrayLike) -> tuple[Array, Array]:
    """The task value and the controller's (nominal, masked) task Jacobian J0 at q.

    Parameters
    ----------
    scenario : Scenario
        Of a spatial robot.
    q : array_like, shape (7+n,)

    Returns
    -------
    x : ndarray, shape (m,)
        Tool position (and e_R for a pose task).
    J0 : ndarray, shape (m, n)
        At zero momentum ``dx/dt = J0 qdot_m`` when only task joints move.
    """
    tk = _task_vector(scenario, np.array(scenario.initial_condition.q0))
    x, J, _, _, _ = _cl.task_jacobian(_packed(scenario.robot), tk, np.array(q, dtype=np.float64))
    return x, J


def task_model(scenario: Scenario, q: ArrayLike, v: ArrayLike) -> tuple[Array, Array, Array]:
    """The controller's nominal model at ``(q, v)``: ``(J0 (m, n), M0 (n, n), c0 (n,))`` at
    the zero-momentum base velocity of the joint rates, of the arm on the held base where the
    scenario holds it (:mod:`spacerobot.control.base`, eq. 3)."""
    tk = _task_vector(scenario, np.array(scenario.initial_condition.q0))
    J, M, c = _cl.nominal_model(
        _packed(scenario.robot), tk, np.array(q, dtype=np.float64), np.array(v, dtype=np.float64)
    )
    return J, M, c


def _matched_rates(s: Scenario, q0: Array, tk: Array, ref0: Array) -> Array:
    """q_bar(0) with W = 0: J0^+ (-k1 z1 + xdot_d) + N q_null(0)."""
    x, J, _, _, _ = _cl.task_jacobian(_packed(s.robot), tk, q0)
    m = s.task_dim
    xd0, xd1 = np.zeros(m), np.zeros(m)
    xd0[:3], xd1[:3] = ref0[0], ref0[1]
    v = -s.controller.matched_k1() * (x - xd0) + xd1
    k_null = (
        layout.spatial_field(s.controller, "k_null")
        if isinstance(s.controller, CNNL2Controller)
        else 0.0
    )
    qn = -k_null * (
        q0[7:] - tk[layout.TK_MASK + s.robot.n_joints : layout.TK_MASK + 2 * s.robot.n_joints]
    )
    out: Array = np.linalg.lstsq(J, v - J @ qn, rcond=None)[0] + qn  # J^+ b, also if singular
    return out


def initial_state(scenario: Scenario) -> Array:
    """The augmented initial state ``[q0, v0, W1 = 0, W2 = 0, alpha = q_bar(0)]``.

    Returns
    -------
    ndarray, shape (13 + 2n + controller states,)
        The base velocity gives zero total momentum with the true model.
    """
    s = scenario
    n, m = s.robot.n_joints, s.task_dim
    q0 = np.array(s.initial_condition.q0)
    tk = _task_vector(s, q0)
    ref0 = s.reference.evaluate(np.zeros(1))[0]
    ic = s.initial_condition
    if ic.kind == "rest":
        v_m = np.zeros(n)
    elif ic.kind == "explicit":
        v_m = np.array(ic.qd_m0, dtype=np.float64)
    else:
        v_m = _matched_rates(s, q0, tk, ref0)
    nc = layout.n_states(s.controller, n, m)
    nbs = n_base_states(s.base_actuation)
    x0 = np.zeros(s.robot.nq + s.robot.nv + nc + nbs)
    x0[: s.robot.nq] = q0
    x0[s.robot.nq : s.robot.nq + 6] = _start_base_velocity(s, q0, v_m)
    x0[s.robot.nq + 6 : s.robot.nq + s.robot.nv] = v_m
    c = s.controller
    if isinstance(c, CNNL2Controller) and c.derivative == "filter":
        end = x0.shape[0] - nbs
        x0[end - n : end] = _matched_rates(s, q0, tk, ref0)  # alpha(0) = q_bar(0), W = 0
    if isinstance(s.base_actuation, ReactionWheels):  # wheels at rest in the world: h = 0
        A = s.base_actuation.axis_matrix
        end = x0.shape[0] - nbs
        x0[end : end + A.shape[1]] = -(A.T @ x0[s.robot.nq + 3 : s.robot.nq + 6])
    return x0


@dataclasses.dataclass(frozen=True)
class Prepared:
    """A scenario packed into the arrays the compiled loop reads."""

    pt: tuple[Any, Any, Any, Any]
    pn: tuple[Any, Any, Any, Any]
    tk: Array
    cp: Array
    ip: Array
    so: Array
    ref: Array
    taud: Array
    eff: Array
    bias: Array
    x0: Array
    L: int
    offsets: NDArray[np.int64]
    spans: dict[str, tuple[int, int]]
    width: int
    ba: Array | None = None
    smp: NDArray[np.int64] | None = None
    nz: Array | None = None
    res: Array | None = None


def measured_sizes(n: int) -> dict[str, int]:
    """Coordinates of each measured channel of an n-joint spatial robot (the base pose: its
    position and a rotation vector)."""
    return {"base_pose": 6, "q": n, "base_twist": 6, "qd": n}


def _sampling_tables(
    s: Scenario, spans: dict[str, tuple[int, int]], width: int, sampling: Sampling
) -> tuple[NDArray[np.int64], Array, Array, dict[str, tuple[int, int]], int]:
    """A sampled run's ``smp``, noise table and resolutions (the base attitude is not
    quantised: its three resolutions are 0), and the log's spans and width with the sampled
    groups."""
    n = s.robot.n_joints
    P, D = sampling.steps(s.dt)
    offsets, spans, width = sampled_layout(spans, width, n, 7 + n, 6 + n)
    sizes = measured_sizes(n)
    nz = noise_table(sampling, sizes, samples(P, s.n_steps))
    res = coordinate_tables(sampling, sizes)[1]
    position = (
        sampling.resolution("base_pose", 3)
        if "base_pose" in dict(sampling.quantization)
        else np.zeros(3)
    )
    res[:6] = (*position, 0.0, 0.0, 0.0)
    return np.array([P, D, *offsets], dtype=np.int64), nz, res, spans, width


def user_function(controller: Any, sampled: bool) -> tuple[Any, Array, Array, int]:
    """The sampled kernel's ``(ufn, params, state0, mode)`` of a controller (see
    :func:`spacerobot.planar.engine.user_function`)."""
    from spacerobot.control.user import CompiledController
    from spacerobot.spatial import _sampled

    if isinstance(controller, CompiledController):
        params, state0 = controller.arrays
        mode = _sampled.MODE_USER if sampled else _sampled.MODE_USER_CONTINUOUS
        return controller.function, params, state0, mode
    return _sampled.NO_USER_FUNCTION, np.zeros(0), np.zeros(0), _sampled.MODE_BUILTIN


def prepare(s: Scenario, *, tables: bool = True, sampling: Sampling | None = None) -> Prepared:
    """Tabulate and pack a scenario for the compiled loop (``tables=False``: one row, t = 0);
    ``sampling``: the updates of a loop driven from Python where the scenario has none."""
    n, m = s.robot.n_joints, s.task_dim
    ref, taud, eff, bias = stage_tables(s, None if tables else 1)
    c = s.controller
    input_map = c.input_map if isinstance(c, CNNL2Controller) else CNNL2Controller().input_map
    offsets, spans, width = layout.log_layout(n, m, s.base_actuation)
    q0 = np.array(s.initial_condition.q0)
    smp = nz = res = None
    compiled = isinstance(c, CompiledController)
    sampling = s.sampling or sampling or (Sampling(period=s.dt) if compiled else None)
    if sampling is not None and tables:
        smp, nz, res, spans, width = _sampling_tables(s, spans, width, sampling)
    return Prepared(
        pt=_packed(s.true_robot), pn=_packed(s.robot), tk=_task_vector(s, q0),
        cp=layout.pack_controller(c), ip=layout.pack_inputs(input_map, s.reference.scale),
        so=stop_options(s), ba=base_block(s, q0), ref=ref, taud=taud, eff=eff, bias=bias, x0=initial_state(s),
        L=layout.network_size(c, n, m), offsets=offsets, spans=spans, width=width, smp=smp,
        nz=nz, res=res,
    )  # fmt: skip


def base_attitude_angle(quaternions: ArrayLike) -> Array:
    """Angle of the base rotation since the first sample, ``2 acos(|quat(0) . quat(t)|)``.

    Parameters
    ----------
    quaternions : array_like, shape (T, 4)
        Unit base quaternions (x, y, z, w).

    Returns
    -------
    ndarray, shape (T,)
        In rad, in [0, pi].
    """
    Q = np.asarray(quaternions, dtype=np.float64)
    Q = Q / np.linalg.norm(Q, axis=1, keepdims=True)
    dots = np.clip(np.abs(Q @ Q[0]), 0.0, 1.0)
    out: Array = 2.0 * np.arccos(dots)
    return out


def _series(s: Scenario, log: Array, spans: dict[str, tuple[int, int]]) -> dict[str, Array]:
    data = unpack_log(log, spans, layout.SCALAR_GROUPS)
    if "tau_applied" not in data:  # continuous: the command is applied as computed
        data["tau_applied"] = data["tau"]
    q, v = np.ascontiguousarray(data["q"]), np.ascontiguousarray(data["v"])
    data["base_quaternion"] = q[:, 3:7].copy()
    data["quaternion_norm"] = np.linalg.norm(q[:, 3:7], axis=1)
    data["base_attitude_angle"] = base_attitude_angle(q[:, 3:7]) if len(q) else np.zeros(0)
    base_series(data)
    if len(q):
        wheels = s.base_actuation if s.base_actuation.name == "reaction_wheels" else None
        P, Lm = momentum(s.true_robot, q, v, wheels=wheels, wheel_speeds=data.get("wheel_speed"))
        data["linear_momentum"], data["angular_momentum"] = P, Lm
        data["center_of_mass"] = center_of_mass(s.true_robot, q)
    return data


#: The metric keys this engine adds to the common ones.
METRIC_KEYS = (
    "rms_z1_second_half",
    "max_base_attitude_deg",
    "final_base_attitude_deg",
    "max_tool_attitude_error_deg",
    "min_sigma_min",
    "quaternion_norm_drift",
)


def metrics(scenario: Scenario, data: Mapping[str, Array]) -> dict[str, Any]:
    """The spatial run's own metrics (:data:`METRIC_KEYS`): the rms position error over the
    second half, the base attitude change (largest and final), the tool's largest attitude
    error, the smallest sigma_min(J0) and the quaternion norm's drift."""
    s, d = scenario, data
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


def simulate(scenario: Scenario) -> SimulationResult:
    """Run one spatial scenario with fixed-step RK4 (compiled)."""
    s = scenario
    p = prepare(s)
    log = np.zeros((s.n_steps // s.log_every + 1, p.width))
    if p.smp is None:
        code, n_log, k, x = _cl.run(
            p.pt, p.pn, p.tk, p.cp, p.ip, p.so, p.ba, p.ref, p.taud, p.eff, p.bias, p.x0, s.n_steps,
            s.log_every, p.L, p.offsets, log,
        )  # fmt: skip
    else:
        from spacerobot.spatial import _sampled

        with quiet_first_class_functions():
            code, n_log, k, x = _sampled.run(
                p.pt, p.pn, p.tk, p.cp, p.ip, p.so, p.ba, p.ref, p.taud, p.eff, p.bias, p.x0,
                s.n_steps, s.log_every, p.L, p.offsets, log, p.smp, p.nz, p.res,
                *user_function(s.controller, s.sampling is not None),
            )  # fmt: skip
    return finish(s, p, int(code), int(n_log), int(k), x, log)


def finish(
    s: Scenario, p: Prepared, code: int, n_log: int, k: int, x: Array, log: Array,
    why: str = "", note: str = "",
) -> SimulationResult:  # fmt: skip
    """The result of a finished run: the log cut into series, the invariants, the metrics
    (``why``: what a failed controller said; ``note``: appended to the message)."""
    status = STATUS[code]
    data = _series(s, log[:n_log], p.spans)
    message = stop_message(_MESSAGES, status, s, k, why) + note
    return SimulationResult(s, status, message, data, run_metrics(s, data, status), x)


def structure(scenario: Scenario) -> tuple[Any, ...]:
    """What scenarios must share to run in one compiled batch."""
    s = scenario
    n, m = s.robot.n_joints, s.task_dim
    sampled = s.sampling is not None
    return (n, m, layout.n_states(s.controller, n, m), s.n_steps, s.log_every, sampled,
            base_structure(s))  # fmt: skip


#: The fewest runs of one structure in a batch: 1 (no lockstep kernel, see :func:`lanes`).
MIN_LANES = 1


def network_size(scenario: Scenario) -> tuple[int, int]:
    """``(p, L)`` of the scenario's controller: the network input's channels and the basis
    length ((0, 0) without networks)."""
    c, n, m = scenario.controller, scenario.robot.n_joints, scenario.task_dim
    if not isinstance(c, CNNL2Controller):
        return 0, 0
    return layout.n_inputs(c.input_map, n, m), layout.network_size(c, n, m)


#: About how long the first run of each kernel takes to compile on a 2-core machine, s
#: (measured by ``benchmarks/bench_startup.py``; see ``benchmarks/RESULTS.md``).
COMPILE_SECONDS = {"continuous": 60, "sampled": 90, "python": 65}


def compile_notice(scenario: Scenario) -> str | None:
    """One line saying which spatial kernel a run of the scenario compiles first and about how
    long it takes, where numba's cache does not hold it yet; else None."""
    from spacerobot.spatial import _sampled

    kernels = {"continuous": _cl.run, "sampled": _sampled.run, "python": _sampled.advance}
    return _compile_notice(scenario, "spatial", kernels, COMPILE_SECONDS)


def lanes() -> int:
    """Runs per batch: 1 (the spatial engine has no lockstep kernel; a batch of one lets the
    threads of ``simulate_batch`` share the runs evenly)."""
    return 1


def simulate_many(scenarios: Sequence[Scenario]) -> list[SimulationResult]:
    """Run scenarios of one :func:`structure`, in order (one after the other)."""
    return [simulate(s) for s in scenarios]


def control_signals(
    scenario: Scenario, state: ArrayLike | None = None, t: float = 0.0
) -> dict[str, Array]:
    """One evaluation of the closed-loop right-hand side (the simulator's own code).

    Parameters
    ----------
    scenario : Scenario
        Of a spatial robot.
    state : array_like, optional
        An augmented state; default :func:`initial_state`.
    t : float
        Time (s) of the reference, the disturbance and the faults.

    Returns
    -------
    dict of str to ndarray
        The logged groups of the result's ``data`` at this state (without the momentum series)
        and ``"rate"``, the augmented-state derivative.
    """
    s = scenario
    p = prepare(s, tables=False)
    x = p.x0 if state is None else np.array(state, dtype=np.float64)
    times = np.array([float(t)])
    ref = np.ascontiguousarray(s.reference.evaluate(times))[0]
    n = s.robot.n_joints
    taud = np.zeros(n) if s.disturbance is None else np.asarray(s.disturbance.evaluate(times, n))[0]
    eff, bias = fault_tables(s.faults, times, n)
    dx = np.zeros_like(x)
    row = np.zeros(p.width)
    _cl.rhs(p.pt, p.pn, p.tk, p.cp, p.ip, p.so, p.ba, ref,
            np.ascontiguousarray(taud, dtype=np.float64),
            np.ascontiguousarray(eff[0]), np.ascontiguousarray(bias[0]), float(t), x, dx, p.L,
            p.offsets, row, True)  # fmt: skip
    out = {name: row[o : o + w].copy() for name, (o, w) in p.spans.items()}
    out["rate"] = dx
    return out
