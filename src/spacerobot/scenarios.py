"""The paper's numerical example as scenarios: cases C1 to C6 of spec section 5.4.

| case | gains          | tau_d | figures (caption numbering) |
|------|----------------|-------|-----------------------------|
| C1   | k1=10, k2=5    | on    | 1 to 4                      |
| C2   | k1=1,  k2=5    | on    | 5                           |
| C3   | k1=15, k2=5    | on    | 6                           |
| C4   | k1=10, k2=50   | on    | 7                           |
| C5   | k1=3,  k2=5    | on    | 8                           |
| C6   | k1=10, k2=5    | off   | 9 to 12                     |

References
----------
Zhang et al. (2015), section 4 and Table 1; design specification sections 5.1 to 5.4.
"""

from __future__ import annotations

from spacerobot.control.controllers import CNNL2Controller
from spacerobot.disturbances import PaperDisturbance
from spacerobot.references import Circle
from spacerobot.robot import PlanarRobot, paper2015
from spacerobot.simulation.closed_loop import InitialCondition, Scenario
from spacerobot.uncertainty import true_robot

__all__ = ["PAPER_CASES", "paper_scenario"]

PAPER_CASES: dict[str, dict[str, float | bool]] = {
    "C1": {"k1": 10.0, "k2": 5.0, "disturbance": True},
    "C2": {"k1": 1.0, "k2": 5.0, "disturbance": True},
    "C3": {"k1": 15.0, "k2": 5.0, "disturbance": True},
    "C4": {"k1": 10.0, "k2": 50.0, "disturbance": True},
    "C5": {"k1": 3.0, "k2": 5.0, "disturbance": True},
    "C6": {"k1": 10.0, "k2": 5.0, "disturbance": False},
}


def paper_scenario(
    case: str,
    *,
    uncertainty: str | PlanarRobot = "paper",
    disturbance: bool = True,
    networks: bool = True,
    initial_condition: str = "matched",
    t_final: float = 20.0,
) -> Scenario:
    """The scenario of one case of the paper's numerical example (spec section 5.4).

    Parameters
    ----------
    case : {"C1", "C2", "C3", "C4", "C5", "C6"}
    uncertainty : str or PlanarRobot
        An uncertainty preset ("paper", "pert30", "random", "ideal", "com_offset") or the
        true robot itself.
    disturbance : bool
        False switches the paper's tau_d off (C6 has it off regardless).
    networks : bool
        False holds W_hat = 0 (plain backstepping).
    initial_condition : {"matched", "rest"}
    t_final : float
        Duration, s.

    Returns
    -------
    Scenario
    """
    if case not in PAPER_CASES:
        raise ValueError(f"case: unknown {case!r}; choose one of {', '.join(PAPER_CASES)}")
    spec = PAPER_CASES[case]
    nominal = paper2015()
    plant = (
        uncertainty if isinstance(uncertainty, PlanarRobot) else true_robot(nominal, uncertainty)
    )
    controller = CNNL2Controller(k1=float(spec["k1"]), k2=float(spec["k2"]), networks=networks)
    tau_d = PaperDisturbance() if (disturbance and spec["disturbance"]) else None
    return Scenario(
        robot=nominal,
        true_robot=plant,
        controller=controller,
        reference=Circle.paper(nominal),
        disturbance=tau_d,
        initial_condition=InitialCondition(kind=initial_condition),
        t_final=t_final,
        name=case,
    )
