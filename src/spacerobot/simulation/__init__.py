"""Simulators: the open-loop plant (full free-floating model) under joint torques."""

from spacerobot.simulation.plant import PlantResult, TorqueFunction, simulate_plant

__all__ = ["PlantResult", "TorqueFunction", "simulate_plant"]
