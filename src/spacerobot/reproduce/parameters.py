"""The parameters of the reproduction, each with its value (read from the objects used) and source.

A source is either the paper (Table 1, section 4) or the decision of the design notes (``docs/design.md``)
that fills a gap the paper leaves (design notes sections 1.1, 2.3, 2.5, 2.7, 2.8, 3, 5.2, 5.3, 7).
"""

from __future__ import annotations

from typing import Any

from spacerobot.control.controllers import CNNL2Controller
from spacerobot.disturbances import PaperDisturbance
from spacerobot.engines import engine_for
from spacerobot.references import Circle
from spacerobot.simulation.scenario import Scenario

__all__ = ["parameter_rows"]

PAPER = "paper, Table 1"


def _row(symbol: str, value: Any, unit: str, source: str, meaning: str) -> dict[str, Any]:
    return {"symbol": symbol, "value": value, "unit": unit, "source": source, "meaning": meaning}


def _plant_rows(s: Scenario) -> list[dict[str, Any]]:
    r, rt = s.robot, s.true_robot
    rows = [
        _row("m0", r.base_mass, "kg", PAPER, "base mass"),
        _row("I0", r.base_inertia, "kg m^2", PAPER, "base inertia about its CoM"),
    ]
    for i, (m, inertia, a, b) in enumerate(
        zip(r.link_masses, r.link_inertias, r.a, r.b, strict=True), 1
    ):
        rows += [
            _row(f"m{i}", m, "kg", PAPER, f"link {i} mass"),
            _row(f"I{i}", inertia, "kg m^2", PAPER, f"link {i} inertia"),
            _row(f"a{i}", a, "m", PAPER, f"joint {i} to CoM of link {i}"),
            _row(f"b{i}", b, "m", PAPER, f"CoM of link {i} to the next joint / end-effector"),
        ]
    factors = [round(rt.base_mass / r.base_mass, 6)] + [
        round(mt / m, 6) for mt, m in zip(rt.link_masses, r.link_masses, strict=True)
    ]
    rows += [
        _row(
            "b0", r.b0, "m", "spec decision, section 1.1 (1 m square base)", "base CoM to joint 1"
        ),
        _row(
            "p_true",
            "masses and inertias x " + ", ".join(f"{f:g}" for f in factors),
            "-",
            "spec decision, section 2.7",
            "true plant (base, link 1, link 2)",
        ),
    ]
    return rows


def _controller_rows(scenario: Scenario) -> list[dict[str, Any]]:
    c = scenario.controller
    assert isinstance(c, CNNL2Controller)
    channels, basis = engine_for(scenario).network_size(scenario)
    return [
        _row(
            "k1, k2",
            f"{c.k1:g}, {c.k2:g} (C1; other cases per design notes section 5.4)",
            "-",
            PAPER,
            "gains",
        ),
        _row("eta1, eta2", f"{c.eta1:g}, {c.eta2:g}", "-", PAPER, "leakage gains, eqs. (17)-(18)"),
        _row("xi1, xi2", f"{c.xi1:g}, {c.xi2:g}", "-", PAPER, "adaptation gains, eqs. (17)-(18)"),
        _row(
            "rho1",
            c.rho1,
            "-",
            PAPER + " (as rho1; varrho1 in the text, design notes section 7 item 18)",
            "eq. (16)",
        ),
        _row("N", c.order, "-", "paper, section 3 / Table 1", "Chebyshev order"),
        _row(
            "W_hat(0)",
            "0",
            "-",
            PAPER + " (the estimate, design notes section 7 item 14)",
            "initial weights",
        ),
        _row(
            "X",
            f"{c.input_map.kind}, {channels} channels, L = {basis}",
            "-",
            "spec decision, section 2.3 (55 = 1 + 3 x 18 from Table 1)",
            "network input",
        ),
        _row(
            "dq_bar/dt",
            c.derivative + " (option A)",
            "-",
            "spec decision, section 2.5",
            "virtual-command derivative",
        ),
        _row(
            "lambda1, lambda2",
            "1, 1",
            "-",
            "spec decision, section 3 and 7 item 18",
            "output weights of gamma*",
        ),
        _row("mu", 1e-3, "-", "spec decision, section 3", "ridge weight of W*_LS"),
    ]


def _task_rows(s: Scenario, t_final: float) -> list[dict[str, Any]]:
    ref = s.reference
    rows: list[dict[str, Any]] = []
    if isinstance(ref, Circle):
        rows += [
            _row("R", ref.radius, "m", "paper, section 4", "circle radius"),
            _row(
                "c",
                f"({ref.centre[0]:.7f}, {ref.centre[1]:.7f})",
                "m",
                "spec decision, section 5.3 (nominal system CoM)",
                "circle centre",
            ),
            _row(
                "omega",
                round(ref.omega, 7),
                "rad/s",
                "spec decision, section 5.3 (T_lap = 10 s)",
                "angular rate",
            ),
            _row("phi0", round(ref.phase, 7), "rad", "spec decision, section 5.3", "start phase"),
        ]
    q0 = s.initial_condition.q0 or ()
    rows += [
        _row(
            "q(0)",
            "[" + ", ".join(f"{v:.4f}" for v in q0) + "]",
            "m, rad",
            "spec decision, section 5.3 ([0, 0, 0, pi/4, 2 pi/3])",
            "initial configuration",
        ),
        _row(
            "IC",
            "matched (rest for the *_rest variants)",
            "-",
            "spec decision, section 5.3",
            "initial joint rates",
        ),
        _row(
            "dt, T",
            f"{s.dt:g} s RK4, T = {t_final:g} s, log every {s.log_every}",
            "s",
            "spec decision, sections 2.8 and 5.3",
            "integration",
        ),
    ]
    d = s.disturbance
    if isinstance(d, PaperDisturbance):
        v = PaperDisturbance.visible()
        rows += [
            _row(
                "a, n_c",
                f"{d.amplitude:g} N m, {d.frequency:g} rad/s",
                "-",
                PAPER,
                "tau_d = a [2 sin(n_c t), cos(2 n_c t), -4 sin(n_c t)]",
            ),
            _row(
                "tau_d map",
                str(tuple(d.components)),
                "-",
                "spec decision, section 5.2",
                "components applied to joints 1, 2",
            ),
            _row(
                "visible tau_d",
                f"{v.amplitude:g} N m, {v.frequency:g} rad/s",
                "-",
                "spec decision, section 5.2 (not in the paper)",
                "C1_visible",
            ),
        ]
    return rows


def parameter_rows(scenario: Scenario, t_final: float) -> list[dict[str, Any]]:
    """The parameter table of the report: symbol, value, unit, source and meaning.

    Parameters
    ----------
    scenario : Scenario
        The C1 scenario (its robot, plant, controller, reference and disturbance).
    t_final : float
        The length of the paper cases, s.

    Returns
    -------
    list of dict
    """
    c = scenario.controller
    if not isinstance(c, CNNL2Controller):
        raise TypeError("parameter_rows: expected the CNN L2 controller")
    return _plant_rows(scenario) + _controller_rows(scenario) + _task_rows(scenario, t_final)
