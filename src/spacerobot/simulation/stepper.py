"""One control period at a time: :class:`Stepper`, the loop of controllers written in Python.

A sampled run is a loop over the controller's updates: measure, compute a command, let the
plant run until the next update under the held torque. The built-in controllers run that loop
compiled (each engine's sampled kernel); :class:`Stepper` runs the same loop with the
controller cut out, for a :class:`~spacerobot.control.user.PythonController` and for the
Gymnasium environments: :meth:`Stepper.reset` gives the first measurement,
:meth:`Stepper.step` takes a command and returns the next measurement, and
:meth:`Stepper.result` the run's :class:`~spacerobot.simulation.result.SimulationResult`.
The plant between two updates stays compiled (the engine's ``stepping``).

The schedule is :mod:`spacerobot.simulation.sampling`'s: updates at ``t_k = k T``; the command
of update k applied from ``t_k + delay`` (held, none before the first); the measurement the
truth plus seeded noise, quantised. A command of the wrong shape or not finite ends the run
with status ``"controller_error"``, as a singular nominal model at an update ends it with
``"singularity"`` (the row of that update logged first, as in the compiled loops).

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import collections

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._validate import shown
from spacerobot.engines import engine_for
from spacerobot.simulation._shared import ST_CONTROLLER, ST_SING, STATUS
from spacerobot.simulation.result import SimulationResult
from spacerobot.simulation.sampling import PYTHON_PERIOD, Measurement
from spacerobot.simulation.scenario import Scenario

__all__ = ["Stepper"]

Array = NDArray[np.float64]


class Stepper:
    """A scenario's closed loop, advanced one control period at a time from Python.

    Parameters
    ----------
    scenario : Scenario
        Any scenario; its ``sampling`` sets the period, delay, noise and quantisation (10 ms,
        no delay, exact measurement when it is None). Its controller is not called: the
        commands come from :meth:`step`.

    Examples
    --------
    >>> stepper = Stepper(scenario)
    >>> m = stepper.reset()
    >>> while m is not None:
    ...     m = stepper.step(my_law(m))
    >>> result = stepper.result()
    """

    def __init__(self, scenario: Scenario) -> None:
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario: expected a Scenario, got {shown(scenario)}")
        self.scenario = scenario
        self._plant = engine_for(scenario).stepping(scenario, PYTHON_PERIOD)
        self.period, self.delay = self._plant.period, self._plant.delay
        self.n_joints: int = scenario.robot.n_joints
        self._shape = (self.n_joints,)
        self.default_period = scenario.sampling is None
        self._reset_state()

    def _reset_state(self) -> None:
        self.k = 0
        self.code = -1
        self.why = ""
        self._pending: collections.deque[tuple[int, Array]] = collections.deque()
        self._applied = np.zeros(self.n_joints)
        self._command = np.zeros(self.n_joints)
        self._measurement: Measurement | None = None

    @property
    def t(self) -> float:
        """The time of the current update, s."""
        return self.k * self.scenario.dt

    @property
    def done(self) -> bool:
        """Whether the run has ended (finished or stopped)."""
        return self.code >= 0

    @property
    def status(self) -> str | None:
        """The run's status once it has ended, else None."""
        return STATUS[self.code] if self.code >= 0 else None

    def reset(self) -> Measurement | None:
        """Start the run over: the measurement of the first update (at t = 0), or None if
        the run cannot start (a singular nominal model)."""
        if self.k != 0 or self.code >= 0 or self._measurement is not None:
            self._plant = engine_for(self.scenario).stepping(self.scenario, PYTHON_PERIOD)
            self._reset_state()
        return self._observe()

    def _observe(self) -> Measurement | None:
        """The measurement of the update at step k; a singular nominal model there ends the
        run (its row logged)."""
        q, qd, x, xd, manip = self._plant.observe(self.k)
        if not manip >= self.scenario.singularity_threshold:
            self._finish(ST_SING)
            return None
        x_d, xd_d, xdd_d = self._plant.reference(self.k)
        self._measurement = Measurement(
            t=self.t, q=q, qd=qd, x=x, xd=xd, x_d=x_d, xd_d=xd_d, xdd_d=xdd_d,
            robot=self.scenario.robot,
        )  # fmt: skip
        return self._measurement

    def _finish(self, code: int, why: str = "") -> None:
        """End the run at step k with ``code``, the row of step k logged."""
        self._plant.advance(self.k, self.k + 1, self._applied, self._command, self.k)
        self.code, self.why = code, why

    def step(self, tau: ArrayLike) -> Measurement | None:
        """Apply the command of the current update and run the plant to the next update.

        Parameters
        ----------
        tau : array_like, shape (n,)
            The joint torques computed from the last measurement (N m); held from
            ``t_k + delay`` until the next command takes over.

        Returns
        -------
        Measurement or None
            The next update's measurement; None once the run has ended (see :attr:`status`
            and :meth:`result`).
        """
        if self.code >= 0:
            raise ValueError("step: the run has ended; call reset() to start it over")
        command = self.command(tau)
        if command is None:
            return None
        self._command = command
        self._pending.append((self.k + self.delay, command))
        last = self.scenario.n_steps
        end = min(self.k + self.period, last + 1)
        k = self.k
        while k < end:
            while self._pending and self._pending[0][0] <= k:
                self._applied = self._pending.popleft()[1]
            stop = min(end, self._pending[0][0]) if self._pending else end
            code, k = self._plant.advance(k, stop, self._applied, self._command, last)
            if code >= 0:
                self.code, self.k = code, k
                return None
        self.k = end
        return self._observe()

    def builtin_command(self) -> Array | None:
        """The command of the scenario's own built-in controller at the current update, as
        the compiled sampled loop computes it (its network weights and filter advanced over
        the period; the log rows show its values): the base of a residual policy. None when
        it ends the run (a singular model, an aborting torque limit).

        Raises
        ------
        ValueError
            For a controller that is not built in (a Python or compiled one).
        """
        from spacerobot.control.user import CompiledController, PythonController

        if isinstance(self.scenario.controller, PythonController | CompiledController):
            raise ValueError("builtin_command: the scenario's controller is not a built-in one")
        if self.code >= 0:
            raise ValueError("builtin_command: the run has ended; call reset() to start it over")
        cmd, code = self._plant.builtin(self.k)
        if code >= 0:
            self._finish(code)
            return None
        result: Array = cmd
        return result

    def command(self, tau: ArrayLike) -> Array | None:
        """``tau`` as a finite float64 (n,) array, saturated at the torque limit; else the run
        ends with "controller_error" (or "torque_limit" for an aborting limit) and None."""
        try:
            arr = np.array(tau, dtype=np.float64)
        except (TypeError, ValueError):
            self._finish(ST_CONTROLLER, f"the torque is not numbers: {shown(tau)}")
            return None
        if arr.shape != self._shape:
            self._finish(
                ST_CONTROLLER,
                f"the torque has shape {arr.shape}, expected ({self.n_joints},) (one per joint)",
            )
            return None
        if not np.isfinite(arr).all():
            self._finish(ST_CONTROLLER, f"the torque is not finite: {arr.tolist()}")
            return None
        limit = self.scenario.torque_limit
        if limit is not None and (np.abs(arr) > limit).any():
            if self.scenario.torque_limit_mode == "abort":
                self._command = arr
                self._finish(STATUS.index("torque_limit"))
                return None
            arr = np.clip(arr, -limit, limit)
        return arr

    def fail(self, why: str) -> None:
        """End the run now with status "controller_error" and the reason ``why``."""
        if self.code < 0:
            self._finish(ST_CONTROLLER, why)

    def result(self) -> SimulationResult:
        """The ended run as a :class:`SimulationResult`.

        Raises
        ------
        ValueError
            While the run goes on (step it to ``t_final``, or :meth:`fail` it).
        """
        if self.code < 0:
            raise ValueError("result: the run has not ended; step it to t_final first")
        code = self.code
        note = ""
        if self.default_period:
            note = f" (a Python controller at the default period {PYTHON_PERIOD * 1000:g} ms)"
        result: SimulationResult = self._plant.result(code, self.k, self.why, note)
        return result
