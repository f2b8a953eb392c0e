"""Base control, compiled: the coordinated hold law and the base actuators, for both engines.

A scenario's base actuation and base controller (:mod:`spacerobot.actuation`) reach the
compiled loops as one float vector, the *base block* ``ba`` (slots ``BA_*``, built by
:func:`pack_base`), appended to the run options ``so`` after their ``SO_SIZE`` slots; a
free-floating scenario has no block, so its runs are those of version 0.2, bit for bit. The
engines keep what differs between them (the base coordinates, the frames, the wheels'
gyroscopic term, the forward dynamics); this module holds what is the same.

The held base and the arm's model
---------------------------------
Write the generalized velocity as ``[v_b (nb), qd_m (n)]`` (nb = 3 in the plane, 6 in space),
H its inertia, c the Coriolis and centrifugal terms, and split the base coordinates into the
*held* ones h (those the base controller holds: the attitude for :class:`AttitudeHold`,
everything for :class:`PoseHold`) and the *free* ones f. The equations of motion are

    H [a_b; qdd_m] + c = [Q_b; tau],     Q_b = 0 on f                                  (1)

with Q_b the generalized base force of the actuators. An ideal hold keeps ``v_h = 0``; the free
coordinates keep their momentum, zero from a zero-momentum start, so

    v_f = -X_f qd_m,   X_f = H_ff^-1 H_fm,                                              (2)
    J_act = J_m - J_f X_f,   H_act = H_mm - H_mf X_f,   c_act = c_m - X_f^T c_f         (3)

(c at ``[v_f, v_h = 0, qd_m]``) are the task Jacobian and the reduced dynamics of the arm on the
held base, ``H_act qdd_m + c_act = tau``. With nothing held (f = every base coordinate) they are
the free-floating J*, H*, c* of the design notes (section 1.9); with everything held (f empty)
they are the fixed-base arm's J_m, H_mm, c_m. The arm's controllers (the CNN-L2 law, the
baselines, a user's controller) get (3) in place of J*, H*, c*: the engines build them by the
same base elimination with the held rows of X set to zero (``X_h = 0``), which is what (2)
and (3) say.

The hold law
------------
The base controller commands the held coordinates' accelerations

    a_h = -kp e_h - kd v_h                                                               (4)

(e_h: the attitude error, and the position error for a pose hold, in the base coordinates of
the engine) and the generalized base force that gives them on the nominal model, with the arm's
commanded torques tau: solve the free and arm rows of (1) for ``y = [a_f, qdd_m]``,

    H_uu y = [0; tau] - c_u - H_uh a_h,      u = f + m,                                  (5)

then read the held rows,

    Q_h = H_hh a_h + H_hu y + c_h.                                                       (6)

This is the coordinated law: the base force anticipates the arm's reaction instead of waiting
for the attitude to drift. The actuators then realise Q_h as well as their limits allow: an
ideal wrench clipped in magnitude, reaction-wheel torques within their torque and speed limits,
thruster forces in [0, f_max] by bounded least squares (:mod:`spacerobot.control.allocation`).

Glossary
--------
nb      : base coordinates (3 planar, 6 spatial); k: wheels or thrusters.
ba      : the base block, slots ``BA_*``; per item ``BA_ITEM`` numbers from ``BA_ITEMS``:
          a wheel's unit axis (3), spin inertia, torque limit and speed limit; a thruster's
          wrench column ``B[:, i]`` (6, planar 3 and zeros) and force limit.
base states : appended to the augmented state after everything else: the k wheel speeds
          (wheels only), then the impulse ``int sum |F| dt`` (thrusters: the propellant's
          impulse; a wrench: of its force) and the time spent saturated.

This module is the layout and the packing (pure Python, as the engines' ``layout`` modules);
the compiled parts are in :mod:`spacerobot.control._base_kernels`.

References
----------
Wie (2008), *Space Vehicle Dynamics and Control*, ch. 7; Nenchev, Yoshida & Umetani (1999),
"Reaction null-space control of flexible structure mounted manipulator systems"; Dubowsky &
Papadopoulos (1993), "The kinematics, dynamics, and control of free-flying and free-floating
space robotic systems", IEEE T-RA 9(5) (the held-base Jacobian as the limit of eq. (3)).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BA_ITEM",
    "BA_ITEMS",
    "HOLD_ATTITUDE",
    "HOLD_NONE",
    "HOLD_POSE",
    "TYPE_FREE",
    "TYPE_THRUSTERS",
    "TYPE_WHEELS",
    "TYPE_WRENCH",
    "base_log_widths",
    "free_coordinates",
    "n_base_states",
    "pack_base",
]

Array = NDArray[np.float64]

# the base block ``ba``
(BA_TYPE, BA_HOLD, BA_KP, BA_KD, BA_NB, BA_K, BA_FMAX, BA_TMAX) = range(8)
BA_FREE = 8  # 6 slots: 1.0 where the base coordinate is free (nb used)
BA_REF = 14  # 12 slots: the held pose (spatial p (3), R row-major (9); planar x, y, theta)
BA_ITEMS = 26  # then BA_ITEM numbers per wheel or thruster
BA_ITEM = 7
# offsets within an item
IT_AXIS, IT_INERTIA, IT_TORQUE, IT_SPEED = 0, 3, 4, 5  # wheels
IT_COLUMN, IT_FORCE = 0, 6  # thrusters
TYPE_FREE, TYPE_WRENCH, TYPE_WHEELS, TYPE_THRUSTERS = 0.0, 1.0, 2.0, 3.0
HOLD_NONE, HOLD_ATTITUDE, HOLD_POSE = 0.0, 1.0, 2.0
_TYPES = {"free_floating": 0.0, "wrench": 1.0, "reaction_wheels": 2.0, "thrusters": 3.0}


def free_coordinates(controller: Any, kind: str) -> Array:
    """1.0 for each base coordinate the controller leaves free, 0.0 for each it holds.

    Spatial coordinates are ``[v (3), omega (3)]`` of the base twist (base frame); planar ones
    ``[x0, y0, theta0]``.
    """
    from spacerobot.actuation import held_components

    nb = 6 if kind == "spatial" else 3
    free = np.ones(nb)
    free[list(held_components(controller, kind))] = 0.0
    return free


def n_base_states(actuation: Any) -> int:
    """The base states a run integrates: none free-floating; else the wheel speeds (wheels)
    and two totals (impulse, time saturated)."""
    if actuation is None or actuation.name == "free_floating":
        return 0
    return (actuation.count if actuation.name == "reaction_wheels" else 0) + 2


def base_log_widths(actuation: Any, nb: int) -> dict[str, int]:
    """Columns of the base groups of a log row: ``base_wrench`` (nb), ``base_command`` (the
    wrench's nb, or one per wheel or thruster), ``wheel_speed`` (one per wheel) and
    ``base_totals`` (impulse, time saturated); all empty free-floating."""
    if actuation is None or actuation.name == "free_floating":
        return {"base_wrench": 0, "base_command": 0, "wheel_speed": 0, "base_totals": 0}
    k = actuation.count if actuation.name in ("reaction_wheels", "thrusters") else nb
    wheels = actuation.count if actuation.name == "reaction_wheels" else 0
    return {"base_wrench": nb, "base_command": k, "wheel_speed": wheels, "base_totals": 2}


def pack_base(
    actuation: Any,
    controller: Any,
    kind: str,
    reference: ArrayLike,
    model: ArrayLike | None = None,
) -> Array:
    """The base block ``ba`` of a base actuation and controller (empty when free-floating).

    Parameters
    ----------
    actuation, controller
        :mod:`spacerobot.actuation` instances, already checked together (``check_base``).
    kind : {"planar", "spatial"}
    reference : array_like
        The held pose: spatial ``[p (3), R (9, row-major)]``, planar ``[x0, y0, theta0]``.
    model : array_like, optional
        Appended after the items: the planar engine's nominal robot (its packed parameters),
        the base controller's model.
    """
    if actuation is None or actuation.name == "free_floating":
        return np.zeros(0)
    nb = 6 if kind == "spatial" else 3
    k = actuation.count if actuation.name in ("reaction_wheels", "thrusters") else 0
    extra = np.zeros(0) if model is None else np.asarray(model, dtype=np.float64).ravel()
    ba = np.zeros(BA_ITEMS + BA_ITEM * k + extra.size)
    ba[BA_ITEMS + BA_ITEM * k :] = extra
    ba[BA_TYPE] = _TYPES[actuation.name]
    ba[BA_NB], ba[BA_K] = nb, k
    ba[BA_FREE : BA_FREE + 6] = 1.0
    if controller is not None:
        ba[BA_HOLD] = HOLD_ATTITUDE if controller.name == "attitude_hold" else HOLD_POSE
        ba[BA_KP], ba[BA_KD] = controller.kp, controller.kd
        ba[BA_FREE : BA_FREE + nb] = free_coordinates(controller, kind)
    ref = np.asarray(reference, dtype=np.float64).ravel()
    ba[BA_REF : BA_REF + ref.size] = ref
    if actuation.name == "wrench":
        ba[BA_FMAX], ba[BA_TMAX] = actuation.max_force, actuation.max_torque
    elif actuation.name == "reaction_wheels":
        for i in range(k):
            o = BA_ITEMS + BA_ITEM * i
            ba[o + IT_AXIS : o + IT_AXIS + 3] = actuation.axes[i]
            ba[o + IT_INERTIA] = actuation.inertia[i]
            ba[o + IT_TORQUE] = actuation.max_torque[i]
            ba[o + IT_SPEED] = actuation.max_speed[i]
    elif actuation.name == "thrusters":
        B = actuation.matrix()
        for i in range(k):
            o = BA_ITEMS + BA_ITEM * i
            ba[o + IT_COLUMN : o + IT_COLUMN + B.shape[0]] = B[:, i]
            ba[o + IT_FORCE] = actuation.max_force[i]
    return ba
