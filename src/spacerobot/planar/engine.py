"""The planar engine: a :class:`~spacerobot.simulation.scenario.Scenario` of a planar robot,
packed, run in the compiled loop of :mod:`spacerobot.planar._loop`, and unpacked into a
:class:`~spacerobot.simulation.result.SimulationResult`.

The stages of a run: tabulate the time-only signals on the RK4 stage grid ``t_j = j dt / 2``
(reference, disturbance, fault tables), pack the robots, controller, input map and stop options
(:mod:`spacerobot.planar.layout`), compute the initial state, run, and cut the log into series
with the true plant's invariants. A run that meets a singularity, a NaN or divergence returns
its status and the data up to that point; it never raises.

References
----------
Design notes (``docs/design.md``), sections 2.8 (integration) and 5.3 (initial conditions).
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
from spacerobot.planar import _loop as _cl
from spacerobot.planar import dynamics, layout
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

__all__ = [
    "GAMMA_KEYS",
    "METRIC_KEYS",
    "MIN_LANES",
    "compile_notice",
    "initial_state",
    "lanes",
    "metrics",
    "network_size",
    "prepare",
    "simulate",
    "simulate_many",
    "structure",
]

Array = NDArray[np.float64]

_MESSAGES = stop_messages(
    singularity="stopped at t = {t:.3f} s: |det J_G0| fell below {thr:g} (dynamic singularity)",
    diverged="stopped at t = {t:.3f} s: |z1| exceeded {div:g} m or the state blew up",
)


def _matched_rates(s: Scenario, q0: Array, ref0: Array, k1: float) -> Array:
    """q_bar(0) with W_hat = 0: J0^+ (-k1 z1(0) + xdot_d(0)) (design notes section 5.3)."""
    J0 = dynamics.generalized_jacobian(s.robot, q0)
    z1 = dynamics.end_effector(s.robot, q0) - ref0[0]
    v = -k1 * z1 + ref0[1]
    out: Array = np.linalg.lstsq(J0, v, rcond=None)[0]
    return out


def initial_state(s: Scenario, ref0: Array) -> Array:
    """Augmented initial state: q0, zero-momentum rates (true model), zero weights (and the
    command filter at q_bar(0))."""
    n = s.robot.n_joints
    q0 = np.array(s.initial_condition.q0)
    ic = s.initial_condition
    if ic.kind == "rest":
        qd_m = np.zeros(n)
    elif ic.kind == "explicit":
        qd_m = np.array(ic.qd_m0, dtype=np.float64)
    else:
        qd_m = _matched_rates(s, q0, ref0, s.controller.matched_k1())
    qd_b = _start_base_velocity(s, q0, qd_m)
    nbs = n_base_states(s.base_actuation)
    x0 = np.zeros(2 * (3 + n) + layout.n_states(s.controller, n) + nbs)
    x0[: 3 + n] = q0
    x0[3 + n : 6 + n] = qd_b
    x0[6 + n : 6 + 2 * n] = qd_m
    end = x0.shape[0] - nbs
    if isinstance(s.controller, CNNL2Controller) and s.controller.derivative == "filter":
        x0[end - n : end] = _matched_rates(
            s, q0, ref0, s.controller.k1
        )  # alpha(0), design notes section 2.5
    if isinstance(s.base_actuation, ReactionWheels):  # the wheel at rest in the world: h = 0
        x0[end] = -s.base_actuation.axes[0][2] * qd_b[2]
    return x0


def _start_base_velocity(s: Scenario, q0: Array, qd_m: Array) -> Array:
    """The base rates at the start: zero momentum free-floating; with a hold, zero in the held
    coordinates and zero momentum in the free ones (eq. 2 of :mod:`spacerobot.control.base`)."""
    if s.base_controller is None:
        return dynamics.zero_momentum_base_velocity(s.true_robot, q0, qd_m)
    free = free_coordinates(s.base_controller, "planar") > 0
    H = dynamics.mass_matrix(s.true_robot, q0)
    qd_b = np.zeros(3)
    if free.any():
        f = np.flatnonzero(free)
        qd_b[f] = -np.linalg.solve(H[np.ix_(f, f)], H[f, 3:] @ qd_m)
    return qd_b


def task_model(scenario: Scenario, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array, Array]:
    """The controller's nominal model at ``(q, qd)``: ``(J0 (2, n), M0 (n, n), c0 (n,))`` at
    the zero-momentum base rates of qd_m, of the arm on the held base where the scenario
    holds it (:mod:`spacerobot.control.base`, eq. 3)."""
    s = scenario
    x = np.concatenate([np.asarray(q, dtype=np.float64), np.asarray(qd, dtype=np.float64)])
    J, M, c = _cl.nominal_at(s.true_robot.packed, s.robot.packed, _controller_vector(s), x, 1)
    return J, M, c


def base_block(s: Scenario) -> Array | None:
    """The kernels' base block ``ba`` where the base is actuated (the held pose: the base's
    start; the base controller's model: the nominal robot), None free-floating: the kernels
    compiled for None have no base code at all (numba prunes ``ba is not None``)."""
    if s.base_actuation.name == "free_floating":
        return None
    q0 = np.asarray(s.initial_condition.q0, dtype=np.float64)
    return pack_base(s.base_actuation, s.base_controller, "planar", q0[:3], s.robot.packed)


def _controller_vector(s: Scenario) -> Array:
    """``cp``, with the free base coordinates appended where the base is held (the arm's
    model is then that of the arm on the held base)."""
    cp = layout.pack_controller(s.controller)
    if s.base_controller is None:
        return cp
    return np.concatenate([cp, free_coordinates(s.base_controller, "planar")])


@dataclasses.dataclass(frozen=True)
class Prepared:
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
    ba: Array | None = None
    smp: NDArray[np.int64] | None = None
    nz: Array | None = None
    res: Array | None = None


def user_function(controller: Any) -> tuple[Any, Array, Array, int]:
    """The sampled kernel's ``(ufn, params, state0, mode)`` for a controller: a compiled
    user controller's function, parameters and initial state, or nothing for a built-in."""
    from spacerobot.control.user import CompiledController
    from spacerobot.planar import _sampled

    if isinstance(controller, CompiledController):
        params, state0 = controller.arrays
        return controller.function, params, state0, _sampled.MODE_USER
    return _sampled.NO_USER_FUNCTION, np.zeros(0), np.zeros(0), _sampled.MODE_BUILTIN


def _user_arguments(s: Scenario) -> tuple[Any, Array, Array, int]:
    """:func:`user_function` of the scenario's controller, continuous where it has no
    sampling."""
    from spacerobot.planar import _sampled

    ufn, params, state0, mode = user_function(s.controller)
    if mode == _sampled.MODE_USER and s.sampling is None:
        mode = _sampled.MODE_USER_CONTINUOUS
    return ufn, params, state0, mode


def measured_sizes(n: int) -> dict[str, int]:
    """Coordinates of each measured channel of an n-joint planar robot."""
    return {"base_pose": 3, "q": n, "base_twist": 3, "qd": n}


def _sampling_tables(
    s: Scenario, spans: dict[str, tuple[int, int]], width: int, sampling: Sampling
) -> tuple[NDArray[np.int64], Array, Array, dict[str, tuple[int, int]], int]:
    """A sampled run's ``smp`` (period and delay in steps, offsets of the sampled log
    groups), noise table and resolutions, and the log's spans and width with those groups."""
    n = s.robot.n_joints
    P, D = sampling.steps(s.dt)
    offsets, spans, width = sampled_layout(spans, width, n, 3 + n, 3 + n)
    sizes = measured_sizes(n)
    nz = noise_table(sampling, sizes, samples(P, s.n_steps))
    res = coordinate_tables(sampling, sizes)[1]
    return np.array([P, D, *offsets], dtype=np.int64), nz, res, spans, width


def _compiled(controller: Any) -> bool:
    from spacerobot.control.user import CompiledController

    return isinstance(controller, CompiledController)


def prepare(
    s: Scenario, tables: dict[Any, Any] | None = None, *, sampling: Sampling | None = None
) -> Prepared:
    """Tabulate and pack a scenario for the compiled loop (stage grid t_j = j dt / 2).

    ``tables``, optional: a cache of the time tables shared by the scenarios of a batch (see
    :func:`~spacerobot.simulation._shared.stage_tables`). ``sampling``, optional: the updates
    of a loop driven from Python where the scenario has none. A compiled user controller
    without sampling is updated at every step (and every stage: see ``_sampled.run``).
    """
    n = s.robot.n_joints
    steps = s.n_steps
    ref, taud, eff, bias = stage_tables(s, cache=tables)
    ctrl = s.controller
    L = layout.network_size(ctrl, n)
    p_inputs, ip = 0, np.zeros(layout.IP_SIZE)
    if isinstance(ctrl, CNNL2Controller):
        p_inputs = layout.n_inputs(ctrl.input_map, n)
        ip = layout.pack_inputs(ctrl.input_map, s.reference.scale)
    offsets, spans, width = layout.log_layout(
        n, L, s.log_theta and L > 0, s.log_weights and L > 0, s.base_actuation
    )
    smp = nz = res = None
    sampling = s.sampling or sampling or (Sampling(period=s.dt) if _compiled(ctrl) else None)
    if sampling is not None:
        smp, nz, res, spans, width = _sampling_tables(s, spans, width, sampling)
    return Prepared(
        pt=s.true_robot.packed.copy(), pn=s.robot.packed.copy(), cp=_controller_vector(s),
        ip=ip, so=stop_options(s), ba=base_block(s), ref=ref, taud=taud, eff=eff, bias=bias,
        x0=initial_state(s, ref[0]), L=L, p_inputs=p_inputs,
        offsets=offsets, spans=spans, width=width, n_rows=steps // s.log_every + 1,
        smp=smp, nz=nz, res=res,
    )  # fmt: skip


def finish(
    s: Scenario, prep: Prepared, code: int, n_log: int, k: int, x: Array, log: Array,
    why: str = "", note: str = "",
) -> SimulationResult:  # fmt: skip
    """The result of a finished run: the log cut into series, the invariants, the metrics
    (``why``: what a failed controller said; ``note``: appended to the message)."""
    status = STATUS[code]
    n = s.robot.n_joints
    data = unpack_log(
        log[:n_log], prep.spans, layout.SCALAR_GROUPS, {"W1": (prep.L, 2), "W2": (prep.L, n)}
    )
    if "tau_applied" not in data:  # continuous: the command is applied as computed
        data["tau_applied"] = data["tau"]
    base_series(data)
    if data["t"].size:
        wheels = s.base_actuation if s.base_actuation.name == "reaction_wheels" else None
        P, Lm = dynamics.momentum(
            s.true_robot, data["q"], data["qd"], wheels=wheels, wheel_speeds=data.get("wheel_speed")
        )
        data["linear_momentum"], data["angular_momentum"] = P, Lm
        data["center_of_mass"] = dynamics.center_of_mass(s.true_robot, data["q"])
    message = stop_message(_MESSAGES, status, s, k, why) + note
    return SimulationResult(s, status, message, data, run_metrics(s, data, status), x)


#: The L2-gain keys of planar runs (lambda = 1, mu = 1e-3, over the whole run; the ``ls_z1``
#: variant has the output y = z1 alone).
GAMMA_KEYS = ("gamma_star_ls", "gamma_star_resid", "gamma_star_taud", "gamma_star_ls_z1")
#: The metric keys this engine adds to the common ones: gamma* and its ridge fit.
METRIC_KEYS = (*GAMMA_KEYS, "gamma_mu", "W1_ls_fro2", "W2_ls_fro2")


def metrics(scenario: Scenario, data: Mapping[str, Array]) -> dict[str, Any]:
    """The L2-gain index gamma* of a run (:data:`METRIC_KEYS`; None where the basis Theta
    was not logged or is not finite).

    References
    ----------
    Design notes (``docs/design.md``), section 3 (gamma*).
    """
    d = data
    from spacerobot.analysis.gamma import gamma_star

    if "theta" not in d or not np.all(np.isfinite(d["theta"])):
        return dict.fromkeys(METRIC_KEYS)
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


def simulate(scenario: Scenario) -> SimulationResult:
    """Run one planar scenario with fixed-step RK4 (compiled)."""
    s = scenario
    p = prepare(s)
    log = np.zeros((p.n_rows, p.width))
    if p.smp is None:
        code, n_log, k, x = _cl.run(
            p.pt, p.pn, p.cp, p.ip, p.so, p.ba, p.ref, p.taud, p.eff, p.bias, p.x0,
            s.n_steps, s.log_every, p.L, p.p_inputs, p.offsets, log,
        )  # fmt: skip
    else:
        from spacerobot.planar import _sampled

        with quiet_first_class_functions():
            code, n_log, k, x = _sampled.run(
            p.pt, p.pn, p.cp, p.ip, p.so, p.ba, p.ref, p.taud, p.eff, p.bias, p.x0,
                s.n_steps, s.log_every, p.L, p.p_inputs, p.offsets, log, p.smp, p.nz, p.res,
                *_user_arguments(s),
            )  # fmt: skip
    return finish(s, p, int(code), int(n_log), int(k), x, log)


#: The fewest runs of one structure that go through the lockstep kernel together (fewer lanes
#: do not pay for its per-loop overhead: they run one by one).
MIN_LANES = 4


def network_size(scenario: Scenario) -> tuple[int, int]:
    """``(p, L)`` of the scenario's controller: the network input's channels and the basis
    length ((0, 0) without networks)."""
    c, n = scenario.controller, scenario.robot.n_joints
    if not isinstance(c, CNNL2Controller):
        return 0, 0
    return layout.n_inputs(c.input_map, n), layout.network_size(c, n)


#: About how long the first run of each kernel takes to compile on a 2-core machine, s
#: (measured by ``benchmarks/bench_startup.py``; see ``benchmarks/RESULTS.md``).
COMPILE_SECONDS = {"continuous": 25, "sampled": 40, "python": 25}


def compile_notice(scenario: Scenario) -> str | None:
    """One line saying which planar kernel a run of the scenario compiles first and about how
    long it takes, where numba's cache does not hold it yet; else None."""
    from spacerobot.planar import _sampled

    kernels = {"continuous": _cl.run, "sampled": _sampled.run, "python": _sampled.advance}
    return _compile_notice(scenario, "planar", kernels, COMPILE_SECONDS)


def lanes() -> int:
    """Runs per lockstep batch on this machine (:func:`spacerobot.planar._lockstep.lanes_for_machine`)."""
    from spacerobot.planar import _lockstep

    return int(_lockstep.lanes_for_machine())


def structure(scenario: Scenario) -> tuple[Any, ...]:
    """What the runs of one lockstep batch share: n, the controller's type and the options its
    kernel branches on (networks, derivative, order, input map), the network size, the number
    of steps and the log layout. Everything else may differ run by run."""
    s = scenario
    n = s.robot.n_joints
    ctrl = s.controller
    L = layout.network_size(ctrl, n)
    family: tuple[Any, ...] = (type(ctrl).__qualname__,)
    if isinstance(ctrl, CNNL2Controller):
        family += (ctrl.networks, ctrl.derivative, ctrl.order, ctrl.input_map.kind)
    log = (s.log_theta and L > 0, s.log_weights and L > 0)
    sampled = s.sampling is not None
    return (n, family, L, layout.n_states(ctrl, n), s.n_steps, s.log_every, *log, sampled,
            base_structure(s))  # fmt: skip


def _lanes_sampling(preps: Sequence[Prepared]) -> tuple[NDArray[np.int64], Array, Array, Any]:
    """The sampled lockstep kernel's ``PD`` (period and delay of each lane), ``NZ`` (each
    lane's noise, padded to the most updates), ``RES`` and the log offsets ``smp``."""
    smps = [p.smp for p in preps if p.smp is not None]
    nzs = [p.nz for p in preps if p.nz is not None]
    ress = [p.res for p in preps if p.res is not None]
    assert len(smps) == len(nzs) == len(ress) == len(preps)
    PD = np.ascontiguousarray(np.stack([smp[:2] for smp in smps], axis=-1))
    NZ = np.zeros((max(nz.shape[0] for nz in nzs), nzs[0].shape[1], len(preps)))
    for b, nz in enumerate(nzs):
        NZ[: nz.shape[0], :, b] = nz
    return PD, NZ, np.ascontiguousarray(np.stack(ress, axis=-1)), smps[0]


def simulate_many(scenarios: Sequence[Scenario]) -> list[SimulationResult]:
    """Run scenarios of one :func:`structure`; the same results as :func:`simulate` of each,
    bit for bit, in order. From :data:`MIN_LANES` scenarios on they advance together as the
    lanes of one call of the lockstep kernel (:mod:`spacerobot.planar._lockstep`), else one
    by one."""
    items = scenarios
    if (
        len(items) < MIN_LANES
        or _compiled(items[0].controller)  # user functions: one by one
        or items[0].base_actuation.name != "free_floating"  # the lanes' base is free-floating
    ):
        return [simulate(s) for s in items]
    if len({structure(s) for s in items}) != 1:
        raise ValueError("simulate_many: the scenarios differ in structure (see structure())")
    from spacerobot.planar import _lockstep, _lockstep_sampled

    tables: dict[Any, Any] = {}
    preps = [prepare(s, tables) for s in items]
    p0 = preps[0]
    B = len(items)

    def stack(name: str) -> Array:
        return np.ascontiguousarray(np.stack([getattr(p, name) for p in preps], axis=-1))

    TI = np.zeros((3, B), dtype=np.int64)  # lane -> its column of REF, TAUD and EFF/BIAS

    def columns(name: str, row: int) -> Array:
        """Each distinct table once (the cache shares equal ones); lane b's in TI[row, b]."""
        seen: dict[int, int] = {}
        distinct: list[Array] = []
        for b, p in enumerate(preps):
            table = getattr(p, name)
            if id(table) not in seen:
                seen[id(table)] = len(distinct)
                distinct.append(table)
            TI[row, b] = seen[id(table)]
        return np.ascontiguousarray(np.stack(distinct, axis=-1))

    REF, TAUD, EFF, BIAS = (
        columns("ref", 0), columns("taud", 1), columns("eff", 2), columns("bias", 2)
    )  # fmt: skip
    LOG = np.zeros((p0.n_rows, p0.width, B))
    OUT = np.zeros((3, B), dtype=np.int64)
    XF = np.zeros((p0.x0.size, B))
    args = (
        stack("pt"), stack("pn"), stack("cp"), stack("ip"), stack("so"), REF, TAUD, EFF, BIAS,
        stack("x0"), items[0].n_steps, items[0].log_every, p0.L, p0.p_inputs, p0.offsets, LOG,
        OUT, XF, TI,
    )  # fmt: skip
    if p0.smp is None:
        _lockstep.run(*args)
    else:
        _lockstep_sampled.run(*args, *_lanes_sampling(preps))
    logs = np.ascontiguousarray(LOG.transpose(2, 0, 1))  # lane-major: contiguous rows below
    del LOG
    return [
        finish(s, p, int(OUT[0, b]), int(OUT[1, b]), int(OUT[2, b]), XF[:, b].copy(), logs[b])
        for b, (s, p) in enumerate(zip(items, preps, strict=True))
    ]
