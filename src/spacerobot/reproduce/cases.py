"""The simulated cases of the reproduction: the paper's C1 to C6 and the variants the claims need.

| id              | what                                                            | length |
|-----------------|-----------------------------------------------------------------|--------|
| C1 ... C6       | design notes section 5.4 (gains, tau_d on/off), matched start           | T      |
| C1_visible      | C1 with the "visible" disturbance a = 5 N m, n_c = 2 rad/s      | T      |
| C1_rest, C4_rest| C1 and C4 started from rest (k2 study, design notes section 5.3)                | T      |
| C1_nocnn_rest   | C1 from rest with W_hat = 0 (plain backstepping, design notes section 6.1)      | T      |
| C6_long         | C6 over the long horizon (asymptotic-tracking claim)            | T_long |
| C6_ideal        | p_true = p_nom and no tau_d, long horizon (design notes section 6.5)            | T_long |

References
----------
Design notes (``docs/design.md``), sections 5.2 to 5.4 and 6.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from spacerobot._errors import shown
from spacerobot.control.controllers import CNNL2Controller
from spacerobot.disturbances import PaperDisturbance
from spacerobot.scenarios import paper_scenario
from spacerobot.simulation.scenario import Scenario

if TYPE_CHECKING:
    from spacerobot import PlanarRobot

__all__ = ["CASE_IDS", "PAPER_CASE_IDS", "CaseSpec", "case_scenario", "case_specs", "gains_of"]

PAPER_CASE_IDS = ("C1", "C2", "C3", "C4", "C5", "C6")
CASE_IDS = (
    *PAPER_CASE_IDS,
    "C1_visible",
    "C1_rest",
    "C4_rest",
    "C1_nocnn_rest",
    "C6_long",
    "C6_ideal",
)


@dataclasses.dataclass(frozen=True)
class CaseSpec:
    """One simulated case: an id, a sentence for the report and its scenario.

    Attributes
    ----------
    id : str
        Case id used in file names and in ``summary.json``.
    description : str
        One line for the report.
    scenario : Scenario
    uncertainty : str
        The plant's uncertainty preset (design notes section 2.7).
    """

    id: str
    description: str
    scenario: Scenario
    uncertainty: str = "paper"


@dataclasses.dataclass(frozen=True)
class _Row:
    """How to build one case from :func:`paper_scenario`."""

    id: str
    case: str
    description: str
    initial_condition: str = "matched"
    networks: bool = True
    uncertainty: str = "paper"
    long: bool = False
    visible: bool = False


_ROWS = (
    _Row("C1", "C1", "k1 = 10, k2 = 5, tau_d on (Figs 1-4)"),
    _Row("C2", "C2", "k1 = 1, k2 = 5, tau_d on (Fig 5)"),
    _Row("C3", "C3", "k1 = 15, k2 = 5, tau_d on (Fig 6)"),
    _Row("C4", "C4", "k1 = 10, k2 = 50, tau_d on (Fig 7)"),
    _Row("C5", "C5", "k1 = 3, k2 = 5, tau_d on (Fig 8)"),
    _Row("C6", "C6", "k1 = 10, k2 = 5, tau_d off (Figs 9-12)"),
    _Row(
        "C1_visible",
        "C1",
        "C1 with the visible disturbance a = 5 N m, n_c = 2 rad/s (design notes section 5.2; not in the paper)",
        visible=True,
    ),
    _Row(
        "C1_rest", "C1", "C1 started from rest (design notes section 5.3)", initial_condition="rest"
    ),
    _Row(
        "C4_rest", "C4", "C4 started from rest (design notes section 5.3)", initial_condition="rest"
    ),
    _Row(
        "C1_nocnn_rest",
        "C1",
        "C1 from rest without the networks, W_hat = 0 (design notes section 6.1)",
        initial_condition="rest",
        networks=False,
    ),
    _Row("C6_long", "C6", "C6 over the long horizon (asymptotic tracking)", long=True),
    _Row(
        "C6_ideal",
        "C6",
        "C6 with p_true = p_nom over the long horizon (design notes section 6.5)",
        uncertainty="ideal",
        long=True,
    ),
)


def _scenario(
    row: _Row, t_final: float, t_long: float, plant: PlanarRobot | None = None
) -> Scenario:
    s = paper_scenario(
        row.case,
        uncertainty=row.uncertainty if plant is None else plant,
        networks=row.networks,
        initial_condition=row.initial_condition,
        t_final=t_long if row.long else t_final,
    )
    if row.visible:
        s = dataclasses.replace(s, disturbance=PaperDisturbance.visible())
    return dataclasses.replace(s, name=row.id, log_weights=row.id in ("C1", "C6"))


def case_specs(t_final: float = 20.0, t_long: float = 60.0) -> list[CaseSpec]:
    """The cases of the reproduction, in simulation order.

    Parameters
    ----------
    t_final : float
        Length of the paper cases and the short variants, s (design notes: 20).
    t_long : float
        Length of the two asymptotic-tracking runs (C6_long, C6_ideal), s.

    Returns
    -------
    list of CaseSpec
        C1 and C6 log every weight entry (Figs 4 and 12).
    """
    return [
        CaseSpec(r.id, r.description, _scenario(r, t_final, t_long), r.uncertainty) for r in _ROWS
    ]


def case_scenario(
    case_id: str,
    *,
    plant: PlanarRobot | None = None,
    t_final: float = 20.0,
    t_long: float = 60.0,
    log_theta: bool = True,
) -> Scenario:
    """The scenario of one case, optionally on another plant (a Monte Carlo draw).

    Parameters
    ----------
    case_id : str
        One of ``CASE_IDS``.
    plant : PlanarRobot, optional
        The true robot; the case's uncertainty preset when None.
    t_final, t_long : float
        Length of the short and of the long cases, s.
    log_theta : bool
        Log the basis Theta (needed by gamma*).

    Returns
    -------
    Scenario
        Named ``case_id``; no weight entries logged.
    """
    row = next((r for r in _ROWS if r.id == case_id), None)
    if row is None:
        raise ValueError(f"case: unknown {shown(case_id)}; choose one of {', '.join(CASE_IDS)}")
    s = _scenario(row, t_final, t_long, plant)
    return dataclasses.replace(s, log_weights=False, log_theta=log_theta)


def gains_of(s: Scenario) -> dict[str, float]:
    """The controller gains k1, k2, eta1, eta2, xi1, xi2, rho1 of a scenario (Table 1 names)."""
    c = s.controller
    if not isinstance(c, CNNL2Controller):
        raise TypeError(f"case {s.name}: expected the CNN L2 controller, got {type(c).__name__}")
    return {k: float(getattr(c, k)) for k in ("k1", "k2", "eta1", "eta2", "xi1", "xi2", "rho1")}
