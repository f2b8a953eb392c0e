"""The spatial plant one control period at a time, for the loops driven from Python.

The spatial twin of :mod:`spacerobot.planar.stepwise`: :class:`Plant` packs a scenario as
:func:`spacerobot.spatial.engine.prepare` does and keeps the true state and the log between
calls; :meth:`Plant.observe` measures at an update (:func:`spacerobot.spatial._sampled.observe`)
and :meth:`Plant.advance` integrates the plant under a held torque
(:func:`spacerobot.spatial._sampled.advance`), both compiled; the base quaternion is
renormalised after every step.

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot.spatial import _sampled, engine

__all__ = ["Plant"]

Array = NDArray[np.float64]


class Plant:
    """A spatial scenario's plant, stepped from Python (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Of a spatial robot; its ``sampling`` (or the default period) sets the updates.
    period : float
        The update period, s, where the scenario has no sampling.
    """

    def __init__(self, scenario: Any, period: float) -> None:
        from spacerobot.simulation.sampling import Sampling

        s = scenario
        self.scenario = s
        p = engine.prepare(s, sampling=s.sampling or Sampling(period=period))
        assert p.smp is not None and p.nz is not None and p.res is not None
        self._p = p
        self._nz = p.nz
        self.period, self.delay = int(p.smp[_sampled.SMP_P]), int(p.smp[_sampled.SMP_D])
        n, m, N = s.robot.n_joints, s.task_dim, p.x0.shape[0]
        self.n_joints = n
        self.x = p.x0.copy()
        self.log = np.zeros((s.n_steps // s.log_every + 1, p.width))
        self.n_log = 0
        self.xm = np.zeros(N)
        self._KS, self._xs = np.zeros((4, N)), np.zeros(N)
        self._rec = (np.zeros((_sampled.RC_ROWS, max(n, m))), np.zeros(1))
        self._Jr = np.zeros((m, n))
        self._log_every = s.log_every
        self._ref = p.ref.view()  # read-only rows for the measurements
        self._ref.flags.writeable = False
        self._nq = 7 + n
        self._KC = np.zeros((4, N))
        self._commit = False

    def reference(self, k: int) -> tuple[Array, Array, Array]:
        """``(x_d, xd_d, xdd_d)`` of the tool position at step k (read-only views)."""
        row = self._ref[2 * k]
        return row[0], row[1], row[2]

    def observe(self, k: int) -> tuple[Array, Array, Array, Array, float]:
        """The measurement of the update at step k: ``(q, v, x, xd, sigma_min(J0))``."""
        p = self._p
        x, xd, sig = _sampled.observe(
            p.pt, p.pn, p.tk, self.x, self._nz[k // self.period], p.res, self.xm, self._rec,
            self._Jr,
        )  # fmt: skip
        nq = self._nq
        return self.xm[:nq].copy(), self.xm[nq : nq + self.n_joints + 6].copy(), x, xd, float(sig)

    def true_state(self) -> tuple[Array, Array]:
        """The true ``(q, v)`` of the plant now, copies of the state's plant part."""
        nq = self._nq
        return self.x[:nq].copy(), self.x[nq : nq + self.n_joints + 6].copy()

    def builtin(self, k: int) -> tuple[Array, int]:
        """The scenario's built-in controller at the update of step k (after
        :meth:`observe`): its command (saturated) and status code (-1: go on), its states
        advanced over the period; the log rows of the period show its values."""
        p = self._p
        cmd, code = _sampled.builtin_update(
            p.pt, p.pn, p.tk, p.cp, p.ip, p.so, p.ba, p.ref[2 * k], self.xm, self._KC, self._xs,
            self._rec, self._Jr, p.L, self.period * self.scenario.dt,
        )  # fmt: skip
        self._commit = True  # its new states enter x after the next step's first stage
        return cmd, int(code)

    def advance(
        self, k0: int, k1: int, applied: Array, command: Array, last: int
    ) -> tuple[int, int]:
        """Integrate steps k0 .. k1 - 1 under the held torque ``applied`` (``command``: the
        last computed, for the log; ``last``: the step that ends the run). Returns ``(status
        code, steps done)``, the code -1 while the run goes on."""
        p = self._p
        code, self.n_log, k = _sampled.advance(
            p.pt, p.pn, p.tk, p.so, p.ba, p.ref, p.taud, p.eff, p.bias, self.x, k0, k1, last,
            applied,
            command, self.xm, self._rec, self._Jr, p.offsets, p.smp, self.log, self.n_log,
            self._log_every, self._KS, self._xs, p.L, self._commit,
        )  # fmt: skip
        self._commit = False
        return int(code), int(k)

    def result(self, code: int, k: int, why: str = "", note: str = "") -> Any:
        """The run's :class:`~spacerobot.simulation.result.SimulationResult`."""
        return engine.finish(
            self.scenario, self._p, code, self.n_log, k, self.x.copy(), self.log, why, note
        )
