"""Closed-loop simulator speed: compile time, start-up, the compiled run and a numpy baseline.

Run ``python benchmarks/bench_closed_loop.py`` (options: ``--help``). Prints the machine,
then, for paper case C1 (20 s, RK4 at dt = 1e-3: 20,000 steps, 80,000 right-hand sides of
the 230-state closed loop):

(a) the cold first call: a fresh subprocess with an empty, temporary numba cache
    (``NUMBA_CACHE_DIR``), import and first ``simulate`` timed separately;
(b) a fresh subprocess with that cache now warm: import + first C1 run;
(c) in this process, warm: the median of interleaved repeats of the compiled loop
    ``spacerobot.planar._loop.run`` alone and of the whole ``simulate``
    (tabulation, loop, metrics);
(d) the same run by ``_numpy_closed_loop.NumpyClosedLoop`` (numpy per right-hand side) over
    a short horizon, scaled to 20 s, after checking that its right-hand side equals the
    compiled one at the initial state to 1e-12.

(e) the sampled-data loop at 100 Hz (``Sampling(period=0.01)``), medians of interleaved
    repeats: the built-in task-space PD, the same law as a compiled user controller
    (``sr.compiled_controller``) and as a Python controller (``sr.PythonController``, the
    hand-written ``examples/controllers/task_pd.py``), with the ratios to the built-in PD.

Targets (design): (a) <= 15 s, (b) <= 1 s, (c) run <= 0.2 s, (d) >= 100x slower than (c);
(e) compiled user PD <= 1.5x and Python PD <= 3x the built-in PD (issue 16).
"""

from __future__ import annotations

import os

# One core for everything: after each call OpenBLAS' worker threads spin for a while (the
# least squares of simulate()'s metrics), which takes the second core, or the other half of
# a hyper-threaded one, from the compiled loop (0.145 s became 0.20 s). Set before numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import dataclasses
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import machine
from _numpy_closed_loop import NumpyClosedLoop
from spacerobot.planar import _loop as _cl
from spacerobot.planar.engine import prepare
from spacerobot.scenarios import paper_scenario
from spacerobot.simulation.runner import simulate

FIRST_RUN = """
import json, time
t0 = time.perf_counter()
from spacerobot.scenarios import paper_scenario
from spacerobot.simulation.runner import simulate
t1 = time.perf_counter()
simulate(paper_scenario("C1"))
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_call": t2 - t1}))
"""


def fresh_process(cache_dir: str) -> dict[str, float]:
    """Import + first C1 simulate in a new interpreter using the numba cache ``cache_dir``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run(
        [sys.executable, "-c", FIRST_RUN], env=env, capture_output=True, text=True, check=True
    )
    result: dict[str, float] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def warm_runs(repeats: int) -> tuple[float, float]:
    """Medians (s) of the compiled loop alone and of ``simulate``, interleaved, after a warm-up."""
    s = paper_scenario("C1")
    p = prepare(s)

    def loop() -> None:
        log = np.zeros((p.n_rows, p.width))
        _cl.run(
            p.pt, p.pn, p.cp, p.ip, p.so, p.ba, p.ref, p.taud, p.eff, p.bias, p.x0,
            s.n_steps, s.log_every, p.L, p.p_inputs, p.offsets, log,
        )  # fmt: skip

    runs = {"loop": loop, "simulate": lambda: simulate(s)}
    times: dict[str, list[float]] = {name: [] for name in runs}
    for run in runs.values():
        run()
    for _ in range(repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    return statistics.median(times["loop"]), statistics.median(times["simulate"])


def numpy_run(horizon: float) -> tuple[float, float]:
    """(right-hand-side deviation at x0, seconds per simulated second) of the numpy loop."""
    model = NumpyClosedLoop(paper_scenario("C1"))
    p = model.prep
    compiled, _ = _cl.rhs_at(
        p.pt, p.pn, p.cp, p.ip, p.so, p.ref[0], p.taud[0], p.eff[0], p.bias[0], 0.0, p.x0,
        p.L, p.p_inputs,
    )  # fmt: skip
    dev = float(np.abs(model.rhs(0, p.x0) - compiled).max() / np.abs(compiled).max())
    if not dev <= 1e-12:
        raise RuntimeError(f"the numpy right-hand side differs from the compiled one by {dev:.3g}")
    start = time.perf_counter()
    model.run(horizon)
    return dev, (time.perf_counter() - start) / horizon


def _task_pd_compiled(t, q, qd, x, xd, ref, J, M, c, params, state, tau):  # type: ignore[no-untyped-def]
    """tau = J^T (-kp (x - x_d) - kd (xd - xd_d)): the built-in TaskSpacePD as a compiled
    user controller (params = [kp, kd])."""
    kp, kd = params[0], params[1]
    for i in range(tau.shape[0]):
        s = 0.0
        for a in range(J.shape[0]):
            s += J[a, i] * (-kp * (x[a] - ref[0, a]) - kd * (xd[a] - ref[1, a]))
        tau[i] = s


def sampled_runs(repeats: int) -> dict[str, float]:
    """Medians (s) of C1 at 100 Hz with the built-in PD, the compiled user PD and the Python
    PD, interleaved; each checked to track as the built-in one does."""
    import spacerobot as sr

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples" / "controllers"))
    from task_pd import TaskPD

    base = dataclasses.replace(
        paper_scenario("C1"), controller=sr.TaskSpacePD(), sampling=sr.Sampling(period=0.01)
    )
    kp, kd = base.controller.kp, base.controller.kd
    scenarios = {
        "built-in PD": base,
        "compiled user PD": dataclasses.replace(
            base, controller=sr.compiled_controller(_task_pd_compiled, params=[kp, kd])
        ),
        "Python PD": dataclasses.replace(base, controller=sr.PythonController(TaskPD(kp, kd))),
    }
    reference = simulate(base)
    for name, s in scenarios.items():
        dev = float(np.abs(simulate(s).z1 - reference.z1).max())
        if not dev <= 1e-9:
            raise RuntimeError(f"{name}: z1 differs from the built-in PD's by {dev:.3g} m")
    times: dict[str, list[float]] = {name: [] for name in scenarios}
    for _ in range(repeats):
        for name, s in scenarios.items():
            start = time.perf_counter()
            simulate(s)
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(v) for name, v in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="warm repeats (median)")
    parser.add_argument("--horizon", type=float, default=0.5, help="numpy run length, s")
    args = parser.parse_args()
    print(
        "machine:", machine(("OPENBLAS_NUM_THREADS", os.environ["OPENBLAS_NUM_THREADS"]), load=True)
    )
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
        cold = fresh_process(cache)
        warm = fresh_process(cache)
    print(
        f"(a) cold first call, empty numba cache : {cold['first_call']:6.2f} s "
        f"(+ import {cold['import']:.2f} s)  (target <= 15 s)"
    )
    print(
        f"(b) new process, warm cache            : {warm['import'] + warm['first_call']:6.2f} s "
        f"(import {warm['import']:.2f} s + first C1 run {warm['first_call']:.2f} s)  "
        "(target <= 1 s)"
    )
    loop, whole = warm_runs(args.repeats)
    print(
        f"(c) warm C1 run, median of {args.repeats}          : compiled loop {loop:.3f} s "
        f"({loop / 80_000 * 1e6:.2f} us per right-hand side), simulate() {whole:.3f} s  "
        "(target: loop <= 0.2 s)"
    )
    dev, per_second = numpy_run(args.horizon)
    scaled = per_second * 20.0
    print(
        f"(d) numpy per right-hand side          : {scaled:.1f} s for 20 s "
        f"(measured over {args.horizon:g} s; rhs equals the compiled one to {dev:.1e}), "
        f"{scaled / loop:.0f}x the compiled loop  (target >= 100x)"
    )
    sampled = sampled_runs(args.repeats)
    builtin = sampled["built-in PD"]
    print(
        f"(e) C1 at 100 Hz, median of {args.repeats} (each z1 within 1e-9 m of the built-in PD's):"
    )
    for name, seconds in sampled.items():
        target = {"compiled user PD": "  (target <= 1.5x)", "Python PD": "  (target <= 3x)"}
        print(
            f"    {name:18s}: {seconds:.3f} s, {seconds / builtin:.2f}x the built-in PD"
            f"{target.get(name, '')}"
        )


if __name__ == "__main__":
    main()
