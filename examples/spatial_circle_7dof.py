"""Track a 3-D circle with the 7-joint arm on a free-floating satellite, and show how much the
base turns while it does.

The controller is the CNN-L2 law (or a baseline) on the NOMINAL model; the plant is the model
with the "paper" mass and inertia errors (base x 0.9, link 1 x 1.1, links 2-7 x 1.3). The circle
(R = 0.15 m, tilted normal (1, 0.5, 0.5), one lap in 5 s) starts 5 cm from the tool. The base is
not controlled: its attitude change ``2 acos(|quat(0) . quat(t)|)`` is the reaction to the
arm's motion (total momentum stays zero).

Usage::

    python examples/spatial_circle_7dof.py [--out FIGURE.png] [--quick] [--controller NAME]

Prints the rms position error over the second half of the run (m) and the largest base
attitude change (degrees), and writes a PNG figure: the desired and actual tool paths in 3-D,
the base attitude angle versus time, and the position error versus time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import spacerobot as sr
from spacerobot.control.controllers import CONTROLLERS


def _figure(result, path: Path) -> None:  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = result.data
    fig = plt.figure(figsize=(12, 4.2))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    ax.plot(*d["xd"].T, "k-", lw=1.2, label="desired")
    ax.plot(*d["x"].T, "C3--", lw=1.2, label="actual")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("tool path")
    ax.view_init(elev=25, azim=15)  # nearly along the circle's normal (1, 0.5, 0.5)
    ax.set_box_aspect(np.ptp(np.vstack([d["x"], d["xd"]]), axis=0) + 1e-3)
    ax.legend(loc="upper left", fontsize=8)
    ax2 = fig.add_subplot(1, 3, 2)
    ax2.plot(d["t"], np.degrees(d["base_attitude_angle"]), "C0")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("base attitude change [deg]")
    ax2.set_title("base attitude disturbance")
    ax2.grid(alpha=0.3)
    ax3 = fig.add_subplot(1, 3, 3)
    ax3.semilogy(d["t"], np.maximum(np.linalg.norm(d["z1"][:, :3], axis=1), 1e-12), "C2")
    ax3.set_xlabel("t [s]")
    ax3.set_ylabel("|x - x_d| [m]")
    ax3.set_title("position error")
    ax3.grid(alpha=0.3, which="both")
    fig.suptitle(f"satellite_7dof, {result.scenario.controller.name}: {result.message}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the example; returns the exit status (0 if the run succeeded)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("spatial_circle_7dof.png"),
                        help="PNG figure to write (default ./spatial_circle_7dof.png)")  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="run 2 s instead of 10 s")
    parser.add_argument("--controller", default="cnn_l2", choices=sorted(CONTROLLERS))
    args = parser.parse_args(argv)
    t_final = 2.0 if args.quick else 10.0
    scenario = sr.circle_scenario("satellite_7dof", CONTROLLERS[args.controller](), t_final=t_final)
    start = time.perf_counter()
    result = sr.simulate(scenario)
    elapsed = time.perf_counter() - start
    m = result.metrics
    print(f"status: {result.status} ({result.message}); {elapsed:.1f} s wall time")
    print(f"rms position error over the second half: {m['rms_z1_second_half']:.3e} m")
    print(f"max base attitude change: {m['max_base_attitude_deg']:.3f} deg")
    print(f"min sigma_min(J0): {m['min_sigma_min']:.3f}; momentum drift: {m['momentum_drift']:.1e}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    _figure(result, args.out)
    print(f"figure: {args.out}")
    return 0 if result.ok else 1


if __name__ == "__main__":
    sys.exit(main())
