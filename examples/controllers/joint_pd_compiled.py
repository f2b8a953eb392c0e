"""A compiled user controller: a joint-space PD toward a home configuration, run inside the
compiled loop (no Python per step).

The function has the signature of :func:`spacerobot.compiled_controller` (the same for planar
and spatial robots):

``fn(t, q, qd, x, xd, ref, J, M, c, params, state, tau) -> None``

and writes the joint torques into ``tau``. Here ``params = [kp, kd, q_home_1, ..., q_home_n]``.
It uses numba's subset of Python: plain loops and arithmetic on the float64 arrays.

    python examples/controllers/joint_pd_compiled.py
"""

from __future__ import annotations

import dataclasses

import spacerobot as sr


def joint_pd(t, q, qd, x, xd, ref, J, M, c, params, state, tau):  # type: ignore[no-untyped-def]
    """tau_i = -kp (q_i - q_home_i) - kd qd_i, for the joints (the base is not actuated)."""
    kp, kd = params[0], params[1]
    n = tau.shape[0]
    nb = q.shape[0] - n  # base coordinates: 3 planar, 7 spatial
    nv = qd.shape[0] - n  # base velocities: 3 planar, 6 spatial
    for i in range(n):
        tau[i] = -kp * (q[nb + i] - params[2 + i]) - kd * qd[nv + i]


def main() -> None:
    """Hold the paper robot's joints at (0.8, 2.0) rad from the paper's start, at 100 Hz."""
    controller = sr.compiled_controller(joint_pd, params=[50.0, 10.0, 0.8, 2.0])
    scenario = dataclasses.replace(
        sr.paper_scenario("C1", t_final=5.0),
        controller=controller,
        sampling=sr.Sampling(period=0.01),
    )
    result = sr.simulate(scenario)
    q = result.q[-1, 3:]
    print(f"{result.status}: joints at t = {result.t[-1]:g} s: {q[0]:.4f}, {q[1]:.4f} rad")


if __name__ == "__main__":
    main()
