"""Model uncertainty: the true plant parameters a scenario simulates against.

The controller always uses the nominal model; the plant uses ``p_true``. Lengths (and so the
kinematics) stay exact unless a preset says otherwise.

References
----------
Design specification, section 2.7 (decision).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from spacerobot.robot import PlanarRobot

__all__ = ["UNCERTAINTY_PRESETS", "true_robot"]

UNCERTAINTY_PRESETS = ("paper", "pert30", "random", "ideal", "com_offset")


def true_robot(
    nominal: PlanarRobot, preset: str = "paper", *, delta: float = 0.3, seed: int = 0
) -> PlanarRobot:
    """The true plant for an uncertainty preset.

    Parameters
    ----------
    nominal : PlanarRobot
        The controller's model (Table 1 for the paper).
    preset : {"paper", "pert30", "random", "ideal", "com_offset"}
        "paper": m0, I0 x 0.9; link 1 x 1.1; link 2 (and any further links) x 1.3.
        "pert30": m0, I0 x 0.7; every link x 1.3.
        "random": every mass and inertia x U(1 - delta, 1 + delta), seeded.
        "ideal": p_true = p_nom.
        "com_offset": CoM offsets a_i x U(1 - delta, 1 + delta) with L_i kept (dynamics only).
    delta : float
        Relative half-width for "random" and "com_offset", in [0, 1).
    seed : int
        Seed of ``numpy.random.SeedSequence`` for the random presets.

    Returns
    -------
    PlanarRobot
    """
    n = nominal.n_joints
    if preset == "ideal":
        return nominal
    if preset == "paper":
        f = [0.9, 1.1] + [1.3] * (n - 1)
        return nominal.scaled(f[: n + 1], f[: n + 1])
    if preset == "pert30":
        f = [0.7] + [1.3] * n
        return nominal.scaled(f, f)
    if not 0.0 <= delta < 1.0:
        raise ValueError(f"delta: must lie in [0, 1), got {delta}")
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    if preset == "random":
        fm = rng.uniform(1 - delta, 1 + delta, n + 1)
        fi = rng.uniform(1 - delta, 1 + delta, n + 1)
        return nominal.scaled(list(fm), list(fi))
    if preset == "com_offset":
        lengths = nominal.link_lengths
        a = tuple(
            min(ai * f, li)
            for ai, f, li in zip(
                nominal.a, rng.uniform(1 - delta, 1 + delta, n), lengths, strict=True
            )
        )
        b = tuple(li - ai for ai, li in zip(a, lengths, strict=True))
        return dataclasses.replace(nominal, a=a, b=b)
    raise ValueError(
        f"uncertainty: unknown preset {preset!r}; choose one of {', '.join(UNCERTAINTY_PRESETS)}"
    )
