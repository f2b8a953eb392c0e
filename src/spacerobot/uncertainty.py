"""Model uncertainty: the true plant parameters a scenario simulates against.

The controller always uses the nominal model; the plant uses the true one,
``true_robot(robot, preset)``. Masses and inertias are scaled per body; lengths, joint
placements and CoMs (and so the kinematics) stay exact unless a preset says otherwise. The
same presets serve planar and spatial robots (a spatial tree carries the planar presets to its
bodies in index order).

References
----------
Design notes (``docs/design.md``), section 2.7 (decision).
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

import numpy as np

from spacerobot._validate import index, number, shown
from spacerobot.engines import engine_for

__all__ = ["UNCERTAINTY_PRESETS", "true_robot"]

UNCERTAINTY_PRESETS = ("paper", "pert30", "random", "ideal", "com_offset")
"""Preset names; ``com_offset`` applies to planar robots only."""

RobotT = TypeVar("RobotT")


def _factors(preset: str, n_bodies: int, delta: float, seed: int) -> tuple[list[float], ...]:
    """Mass and inertia factors for bodies 0..n of a scaling preset."""
    if preset == "paper":
        f = ([0.9, 1.1] + [1.3] * (n_bodies - 2))[:n_bodies]
        return f, f
    if preset == "pert30":
        f = [0.7] + [1.3] * (n_bodies - 1)
        return f, f
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    fm = rng.uniform(1 - delta, 1 + delta, n_bodies)
    fi = rng.uniform(1 - delta, 1 + delta, n_bodies)
    return list(fm), list(fi)


def true_robot(
    robot: RobotT, preset: str = "paper", *, delta: float = 0.3, seed: int = 0
) -> RobotT:
    """The true plant for an uncertainty preset.

    Parameters
    ----------
    robot : PlanarRobot or SpatialRobot
        The controller's model (Table 1 for the paper).
    preset : {"paper", "pert30", "random", "ideal", "com_offset"}
        "paper": base mass and inertia x 0.9; body 1 x 1.1; every further body x 1.3.
        "pert30": base x 0.7; every other body x 1.3.
        "random": every mass and every inertia x U(1 - delta, 1 + delta), independently,
        seeded. "ideal": the nominal model itself.
        "com_offset" (planar robots): CoM offsets a_i x U(1 - delta, 1 + delta) with the link
        lengths kept (dynamics only).
    delta : float
        Relative half-width for "random" and "com_offset", in [0, 1).
    seed : int
        Seed of ``numpy.random.SeedSequence`` for the random presets.

    Returns
    -------
    PlanarRobot or SpatialRobot
        Of the type of ``robot``.
    """
    if preset not in UNCERTAINTY_PRESETS:
        raise ValueError(
            f"uncertainty: unknown preset {shown(preset)}; choose one of {', '.join(UNCERTAINTY_PRESETS)}"
        )
    if preset == "ideal":
        return robot
    delta, seed = number("delta", delta, refuse_nan=True), index("seed", seed)
    if preset in ("random", "com_offset") and not 0.0 <= delta < 1.0:
        raise ValueError(f"delta: must lie in [0, 1), got {delta}")
    kind = engine_for(robot).KIND
    if preset == "com_offset":
        if kind != "planar":
            raise ValueError(
                "uncertainty: 'com_offset' applies to planar robots; choose paper, pert30, "
                "random or ideal for a spatial robot"
            )
        out: RobotT = _com_offset(robot, delta, seed)
        return out
    fm, fi = _factors(preset, robot.n_bodies, delta, seed)  # type: ignore[attr-defined]
    if kind == "planar":
        out = robot.scaled(fm, fi)  # type: ignore[attr-defined]
    else:  # a spatial robot carries its preset in its name
        out = robot.scaled(fm, fi, name=f"{robot.name}-{preset}")  # type: ignore[attr-defined]
    return out


def _com_offset(nominal: Any, delta: float, seed: int) -> Any:
    """A planar robot with each CoM offset a_i scaled by U(1 - delta, 1 + delta), the link
    lengths kept (dynamics only)."""
    n = nominal.n_joints
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    lengths = nominal.link_lengths
    f = rng.uniform(1 - delta, 1 + delta, n)
    a = tuple(min(ai * fa, li) for ai, fa, li in zip(nominal.a, f, lengths, strict=True))
    b = tuple(li - ai for ai, li in zip(a, lengths, strict=True))
    return dataclasses.replace(nominal, a=a, b=b)
