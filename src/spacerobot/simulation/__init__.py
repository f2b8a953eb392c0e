"""Closed-loop simulation of any robot: the scenario, the result and the runner.

:mod:`~spacerobot.simulation.scenario` defines :class:`Scenario` and :class:`InitialCondition`,
:mod:`~spacerobot.simulation.result` the :class:`SimulationResult` and its metrics, and
:mod:`~spacerobot.simulation.runner` the verbs :func:`simulate` and :func:`simulate_batch`,
which pick the engine (:mod:`spacerobot.planar`, :mod:`spacerobot.spatial`) by robot type. The
top-level package re-exports them: ``spacerobot.simulate(scenario)``.
"""
