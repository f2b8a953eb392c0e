"""Reproduction of the paper's numerical example: ``spacerobot reproduce [--out DIR] [--quick]``.

:func:`run` simulates the cases of design notes section 5.4 (C1 to C6) and the variants the claims need,
and writes into one folder:

* ``figures/``: Figs 1 to 12 of the paper by case (``fig01_C1_trajectory.png`` ...), the k1 and
  k2 overlays, theta0(t), the invariants, the torques, comparison plots (PNG and PDF) and an
  animation ``anim_C1.gif``;
* ``data/``: one time-series table per case (Parquet and CSV);
* ``summary.json``: gains, initial conditions, metrics, gamma*, Theorem 4, the Monte Carlo
  population, the claims with their rules, bootstrap intervals, margins, stability and
  verdicts (and three claims' alternative readings), the controllers tuned on training
  plants, the gamma* grid and its sensitivity to mu, the empirical L2 gain, all computed from
  the simulated data;
* ``data/montecarlo.parquet``, ``tuning/`` (every controller's tuning) and
  ``studies/gamma_grid/`` (``spacerobot study`` of the k1 x k2 grid);
* ``report.md`` and a self-contained ``report.html``, opening with one panel per claim.

The modules: :mod:`~spacerobot.reproduce.cases` (what is simulated),
:mod:`~spacerobot.reproduce.evaluation` (metrics, gamma* and Theorem 4 tables),
:mod:`~spacerobot.reproduce.rules` and :mod:`~spacerobot.reproduce.claims` (the rules, fixed
before the data, and the verdicts), :mod:`~spacerobot.reproduce.montecarlo` (the population),
:mod:`~spacerobot.reproduce.baselines`, :mod:`~spacerobot.reproduce.gamma_grid`,
:mod:`~spacerobot.reproduce.empirical_gain`, :mod:`~spacerobot.reproduce.readings`,
:mod:`~spacerobot.reproduce.verdicts` (the stage that runs them),
:mod:`~spacerobot.reproduce.figures`,
:mod:`~spacerobot.animation`, :mod:`~spacerobot.reproduce.tables`,
:mod:`~spacerobot.reproduce.report`, :mod:`~spacerobot.reproduce.parameters` and the
orchestration in :mod:`spacerobot.reproduce.run`.

References
----------
Zhang, Wang, Wei & Xiao (2015), section 4; design notes (``docs/design.md``) sections 5.4 and 6.
"""

from spacerobot.reproduce.run import run

__all__ = ["run"]
