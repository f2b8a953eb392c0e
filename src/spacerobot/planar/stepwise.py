"""The planar plant one control period at a time, for the loops driven from Python.

:class:`Plant` packs a scenario as :func:`spacerobot.planar.engine.prepare` does and keeps the
true state, the log and the compiled loop's buffers between calls; :meth:`Plant.observe`
measures at an update (:func:`spacerobot.planar._sampled.observe`) and :meth:`Plant.advance`
integrates the plant under a held torque (:func:`spacerobot.planar._sampled.advance`), both
compiled. :class:`spacerobot.simulation.stepper.Stepper` drives it: the schedule of updates,
the delay, the user's controller.

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot.planar import _sampled, engine

__all__ = ["Plant"]

Array = NDArray[np.float64]


class Plant:
    """A planar scenario's plant, stepped from Python (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Of a planar robot; its ``sampling`` (or the default period) sets the updates.
    period : float
        The update period, s, where the scenario has no sampling.
    """

    def __init__(self, scenario: Any, period: float) -> None:
        from spacerobot.simulation.sampling import Sampling

        s = scenario
        self.scenario = s
        sampling = s.sampling or Sampling(period=period)
        p = engine.prepare(s, sampling=sampling)
        assert p.smp is not None and p.nz is not None and p.res is not None
        self._p = p
        self._nz = p.nz
        self.period, self.delay = int(p.smp[_sampled.SMP_P]), int(p.smp[_sampled.SMP_D])
        self.n_steps = s.n_steps
        n, N = s.robot.n_joints, p.x0.shape[0]
        self.n_joints = n
        self.x = p.x0.copy()
        self.log = np.zeros((p.n_rows, p.width))
        self.n_log = 0
        (self._wl, self._wp, self._KS, self._KC, self.xm, self._xs, self._rec, self._Vl, _, _,
         _, _) = _sampled.buffers(n, p.L, p.p_inputs, N, 2, p.width)  # fmt: skip
        self._cmd = np.zeros(n)
        self._log_every = s.log_every
        self._commit = False
        self._law = False  # the record holds the built-in law's values
        self._cnn = bool(p.cp[0] == 0.0)  # CP_KIND: the CNN law (its values in the log)
        self._ref = p.ref.view()  # read-only rows for the measurements
        self._ref.flags.writeable = False

    def reference(self, k: int) -> tuple[Array, Array, Array]:
        """``(x_d, xd_d, xdd_d)`` at step k (read-only views)."""
        row = self._ref[2 * k]
        return row[0], row[1], row[2]

    def observe(self, k: int) -> tuple[Array, Array, Array, Array, float]:
        """The measurement of the update at step k (a multiple of the period): ``(q, qd, x,
        xd, |det J_G0|)``, the nominal model there kept for the log rows."""
        p = self._p
        x, xd, manip = _sampled.observe(
            p.pt,
            p.pn,
            p.cp,
            self.x,
            self._nz[k // self.period],
            p.res,
            self.xm,
            self._wl,
            self._rec,
        )
        d = 3 + self.n_joints
        self._law = False
        return self.xm[:d].copy(), self.xm[d : 2 * d].copy(), x, xd, float(manip)

    def true_state(self) -> tuple[Array, Array]:
        """The true ``(q, qd)`` of the plant now, copies of the state's plant part."""
        d = 3 + self.n_joints
        return self.x[:d].copy(), self.x[d : 2 * d].copy()

    def builtin(self, k: int) -> tuple[Array, int]:
        """The scenario's built-in controller at the update of step k (after
        :meth:`observe`): its command (saturated) and status code (-1: go on), its states
        advanced over the period; the log rows of the period show its values."""
        p = self._p
        cmd, code = _sampled.builtin_update(
            p.pt, p.pn, p.cp, p.ip, p.so, p.ba, p.ref[2 * k], self.xm, self._wl, self._KC, self._xs,
            self._rec, p.L, self.period * self.scenario.dt,
        )  # fmt: skip
        self._commit = self._law = True  # its new states enter x after the next first stage
        return cmd, int(code)

    def advance(
        self, k0: int, k1: int, applied: Array, command: Array, last: int
    ) -> tuple[int, int]:
        """Integrate steps k0 .. k1 - 1 under the held torque ``applied`` (``command``: the
        last computed, for the log; ``last``: the step that ends the run). Returns ``(status
        code, steps done)``, the code -1 while the run goes on."""
        p = self._p
        self._cmd[:] = command
        code, self.n_log, k = _sampled.advance(
            p.pt, p.so, p.ba, p.ref, p.taud, p.eff, p.bias, self.x, k0, k1, last, applied,
            self._cmd,
            self.xm, self._rec, p.offsets, p.smp, self.log, self.n_log, self._log_every,
            self._wp, self._KS, self._xs, self._Vl, p.L, self._commit, self._law and self._cnn,
        )  # fmt: skip
        self._commit = False
        return int(code), int(k)

    def result(self, code: int, k: int, why: str = "", note: str = "") -> Any:
        """The run's :class:`~spacerobot.simulation.result.SimulationResult` (``why``: what a
        failed controller said; ``note``: appended to the message)."""
        return engine.finish(
            self.scenario, self._p, code, self.n_log, k, self.x.copy(), self.log, why, note
        )
