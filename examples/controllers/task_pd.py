"""A task-space PD controller written by hand through spacerobot's public API.

``tau = J0^T (-kp z1 - kd (xd - xd_d))``, with J0 the nominal generalized Jacobian at the
measured configuration: the law of the built-in :class:`spacerobot.TaskSpacePD`, as a user
would write it. Run it on the paper's case C1 at 100 Hz:

    spacerobot simulate examples/user_controller.toml --out results/task_pd

or from Python:

    import spacerobot as sr
    from task_pd import TaskPD
    scenario = dataclasses.replace(sr.paper_scenario("C1"), controller=sr.PythonController(TaskPD()),
                                   sampling=sr.Sampling(period=0.01))
    result = sr.simulate(scenario)
"""

from __future__ import annotations

import numpy as np

import spacerobot as sr


class TaskPD:
    """Task-space PD through the nominal generalized Jacobian.

    Parameters
    ----------
    kp : float
        Stiffness, N/m.
    kd : float
        Damping, N s/m.

    On a spatial robot it tracks the scenario's tool frame with the position rows of J*
    (the built-in law adds a null-space joint damping there; this one has none).
    """

    def __init__(self, kp: float = 200.0, kd: float = 40.0) -> None:
        self.kp = float(kp)
        self.kd = float(kd)
        self.options: dict[str, object] = {}

    def reset(self, scenario: sr.Scenario) -> None:
        """Called once before each run: a spatial robot's tracked frame."""
        spatial = scenario.kind == "spatial"
        self.options = {"frame": scenario.frame, "position_only": True} if spatial else {}

    def step(self, m: sr.Measurement) -> np.ndarray:
        """The joint torques of one update."""
        J0 = sr.generalized_jacobian(m.robot, m.q, **self.options)  # type: ignore[arg-type]
        force = -self.kp * (m.x - m.x_d) - self.kd * (m.xd - m.xd_d)
        return J0.T @ force
