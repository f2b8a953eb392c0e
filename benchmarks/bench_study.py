"""Study throughput: a Monte Carlo of the paper's case C1 on the local process pool.

Run ``python benchmarks/bench_study.py`` (options: ``--help``; ``--runs 64 --mujoco-runs 0``
for a quick look). Prints the machine and the lockstep kernel's lanes, then, in this one
process:

* the single-run rate: the median of 5 warm ``simulate(paper_scenario("C1"))`` runs of 20 s
  (the controller benchmark's run: compiled RK4 at dt = 1e-3 plus every metric and gamma*),
  with one BLAS thread, as in the study's workers;
* a ``--runs``-run Monte Carlo of C1 (20 s each, ``true_robot.uncertainty = "random"`` with
  delta = 0.3, ``replicates = --runs``; metrics only, no time series kept) through
  ``spacerobot.studies.run_study(..., workers=--workers)`` into a temporary folder: its wall
  time, runs per second and their ratio to the single-run rate, and the peak memory of this
  process and its workers;
* where the time goes: the stages of ``run_study`` (timed by wrapping its helpers, nothing in
  ``src`` changed) and the mean in-worker time of one run (the table's ``elapsed_s``; a
  batched run's share of its lockstep batch);
* the peer line: MuJoCo's ``mujoco.rollout`` of the bare planar plant (free-floating base on
  slide x, slide y, hinge z; two hinge links with the masses, inertias and lengths of Table 1,
  b0 = 0.5 m; no gravity; RK4 at dt = 1 ms; constant joint torques, no controller) for
  ``--mujoco-runs`` x ``--mujoco-steps`` steps (default 1,000 x 20,000) on
  ``--mujoco-threads`` threads (default 2), after checking that its mass matrix at q0 equals
  spacerobot's. MuJoCo is in the ``bench`` extra: ``pip install spacerobot[bench]``.

Targets (issue 13): 1,000 runs in at most 30 s, peak memory under 1 GiB, and runs per second
at least 5 times the single-run rate (two cores).

BLAS threads: numpy's OpenBLAS uses every core by default, in the parent and in each forked
worker; ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_study.py`` shows what the gamma*
ridge fit (the one BLAS-heavy step of a run) costs without that oversubscription.

Memory: ``ru_maxrss`` of RUSAGE_CHILDREN is the largest single child, not a sum, so both
rusage numbers are printed, together with the peak of the summed RSS of the whole process tree
sampled every 50 ms (psutil when installed, else ``/proc``).
"""

from __future__ import annotations

import argparse
import functools
import os
import resource
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

import _common as common
import spacerobot
from spacerobot.scenarios import paper_scenario
from spacerobot.simulation.runner import simulate
from spacerobot.studies import engine, report, run_study

MiB = 1024 * 1024
TARGET_SECONDS, TARGET_MEMORY, TARGET_RATIO = 30.0, 1024 * MiB, 5.0


def lanes() -> str:
    """The lockstep kernel's lanes on this machine and the vector width they come from."""
    from spacerobot.planar import _lockstep

    width = _lockstep._host_doubles_per_vector()
    return (
        f"lockstep lanes B = {_lockstep.lanes_for_machine()} ({width} float64 per SIMD "
        f"register as llvmlite reports the host CPU; noalias helpers: "
        f"{'yes' if _lockstep._noalias_option() else 'no'})"
    )


def machine() -> str:
    """One line naming the machine and the software versions."""
    try:
        import distributed

        dask = [("distributed", distributed.__version__)]
    except ImportError:
        dask = []
    versions = common.machine(
        ("pandas", pd.__version__), *dask, ("spacerobot", spacerobot.__version__)
    )
    return f"{versions}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}"


def load_average() -> str:
    """The 1-minute load average (the machine is shared), or 'n/a'."""
    try:
        return f"{os.getloadavg()[0]:.2f}"
    except OSError:
        return "n/a"


def warm_lockstep() -> float:
    """Seconds to load (or compile) the lockstep kernel, so that the study's start-up does not
    hide a cold compile (the study's parent warms it again, from the cache then)."""
    import dataclasses

    from spacerobot.planar.engine import MIN_LANES
    from spacerobot.simulation.runner import simulate_batch

    t0 = time.perf_counter()
    simulate_batch([dataclasses.replace(paper_scenario("C1"), t_final=0.01)] * MIN_LANES)
    return time.perf_counter() - t0


def single_run_rate(repeats: int = 5) -> tuple[float, list[float]]:
    """Runs per second of one warm 20-s C1 run (median of ``repeats``), and the times.

    One BLAS thread, as in the study's workers: after each call OpenBLAS' idle threads spin
    for a while and take the second core from the next run (RESULTS.md, closed loop).
    """
    from threadpoolctl import threadpool_limits

    scenario = paper_scenario("C1")
    times = []
    with threadpool_limits(limits=1, user_api="blas"):
        simulate(scenario)  # warm-up: loads or compiles the kernels
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = simulate(scenario)
            times.append(time.perf_counter() - t0)
            assert result.status == "success", result.message
    return 1.0 / statistics.median(times), times


MUJOCO_PLANT = """
<mujoco model="planar_free_floating_2link">
  <option timestep="{dt}" integrator="RK4" gravity="0 0 0"/>
  <worldbody>
    <body name="base">
      <joint name="x0" type="slide" axis="1 0 0"/>
      <joint name="y0" type="slide" axis="0 1 0"/>
      <joint name="theta0" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{m0}" diaginertia="{I0} {I0} {I0}"/>
      <body name="link1" pos="{b0} 0 0">
        <joint name="q1" type="hinge" axis="0 0 1"/>
        <inertial pos="{a1} 0 0" mass="{m1}" diaginertia="{I1} {I1} {I1}"/>
        <body name="link2" pos="{l1} 0 0">
          <joint name="q2" type="hinge" axis="0 0 1"/>
          <inertial pos="{a2} 0 0" mass="{m2}" diaginertia="{I2} {I2} {I2}"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="q1"/><motor joint="q2"/></actuator>
</mujoco>
"""


def mujoco_rollout(runs: int, steps: int, threads: int, chunk: int = 50) -> dict[str, Any] | None:
    """Seconds of ``mujoco.rollout`` of the bare plant for ``runs`` x ``steps`` RK4 steps on
    ``threads`` threads, from the paper's q0 at rest under 0.1 N m joint torques; None
    without MuJoCo. Runs go ``chunk`` at a time (the states it returns take 88 bytes a step)."""
    try:
        import mujoco
        from mujoco import rollout
    except ImportError:
        return None
    import numpy as np

    from spacerobot import PAPER_Q0, dynamics
    from spacerobot.planar.model import paper2015

    r = paper2015()
    (m1, m2), (I1, I2), (a1, a2), (b1, _) = r.link_masses, r.link_inertias, r.a, r.b
    xml = MUJOCO_PLANT.format(dt=1e-3, m0=r.base_mass, I0=r.base_inertia, b0=r.b0, m1=m1,
                              I1=I1, a1=a1, l1=a1 + b1, m2=m2, I2=I2, a2=a2)  # fmt: skip
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[:] = PAPER_Q0
    mujoco.mj_forward(model, data)
    H = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, H)  # MuJoCo 4
    except TypeError:
        mujoco.mj_fullM(model, H, data.qM)  # MuJoCo 3
    dev = float(np.abs(H - dynamics.mass_matrix(r, np.array(PAPER_Q0))).max())
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    datas = [mujoco.MjData(model) for _ in range(threads)]
    size = min(chunk, runs)
    x0 = np.tile(state, (size, 1))
    control = np.full((size, steps, model.nu), 0.1)
    out = np.empty((size, steps, state.size))
    rollout.rollout(model, datas, x0[:1], control[:1, :10], state=out[:1, :10])  # warm-up
    t0 = time.perf_counter()
    for start in range(0, runs, size):
        n = min(size, runs - start)
        rollout.rollout(model, datas, x0[:n], control[:n], state=out[:n])
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "runs": runs, "steps": steps, "threads": threads,
            "mass_matrix_dev": dev, "version": mujoco.__version__}  # fmt: skip


def study_text(runs: int, seed: int) -> str:
    """The Monte Carlo study file: C1, 20 s, random plant uncertainty delta = 0.3."""
    return (
        f'name = "bench_c1_monte_carlo"\nbase = "C1"\nseed = {seed}\nreplicates = {runs}\n\n'
        '[overrides]\nt_final = 20.0\n"true_robot.uncertainty" = "random"\n"true_robot.delta" = 0.3\n'
    )


def _tree_memory_psutil() -> Callable[[], tuple[int, int]]:
    import psutil

    me = psutil.Process()

    def sample() -> tuple[int, int]:
        rss = pss = 0
        for proc in [me, *me.children(recursive=True)]:
            try:
                info = proc.memory_full_info()
            except psutil.Error:
                continue
            rss += info.rss
            pss += getattr(info, "pss", info.rss)
        return rss, pss

    return sample


def _tree_memory_proc() -> tuple[int, int]:
    """Summed VmRSS and PSS of this process and its descendants, from /proc."""
    rss = pss = 0
    todo = [os.getpid()]
    while todo:
        pid = todo.pop()
        try:
            rss += _kib(Path(f"/proc/{pid}/status"), "VmRSS:")
            pss += _kib(Path(f"/proc/{pid}/smaps_rollup"), "Pss:")
            for task in Path(f"/proc/{pid}/task").iterdir():
                todo += [int(c) for c in (task / "children").read_text(encoding="utf-8").split()]
        except (OSError, StopIteration, ValueError):
            continue
    return rss, pss


def _kib(path: Path, key: str) -> int:
    line = next(l for l in path.read_text(encoding="utf-8").splitlines() if l.startswith(key))
    return 1024 * int(line.split()[1])


class TreeMemory(threading.Thread):
    """Samples the summed RSS and PSS of this process tree every ``interval`` s (bytes).

    RSS counts the pages the forked workers share with the parent once per process; PSS
    (proportional set size) splits each shared page between its processes, so the summed PSS
    is the tree's real footprint and the summed RSS an upper bound.
    """

    def __init__(self, interval: float = 0.05) -> None:
        super().__init__(daemon=True)
        try:
            self.sample, self.source = _tree_memory_psutil(), "psutil"
        except ImportError:
            self.sample, self.source = _tree_memory_proc, "/proc"
        self.interval, self.peak_rss, self.peak_pss, self.samples = interval, 0, 0, 0
        self._stop_event = threading.Event()

    def run(self) -> None:
        while not self._stop_event.is_set():
            rss, pss = self.sample()
            self.peak_rss, self.peak_pss = max(self.peak_rss, rss), max(self.peak_pss, pss)
            self.samples += 1
            self._stop_event.wait(self.interval)

    def stop(self) -> None:
        self._stop_event.set()
        self.join()


class Stages:
    """Wall time of run_study's stages, by wrapping the helpers it calls (src unchanged)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._saved: list[tuple[Any, str, Any]] = []

    def wrap(self, module: Any, name: str, label: str) -> None:
        original = getattr(module, name)

        @functools.wraps(original)
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.seconds[label] = self.seconds.get(label, 0.0) + time.perf_counter() - t0

        self._saved.append((module, name, original))
        setattr(module, name, timed)

    def restore(self) -> None:
        for module, name, original in reversed(self._saved):
            setattr(module, name, original)


def run_monte_carlo(runs: int, workers: int, seed: int) -> dict[str, Any]:
    """Run the study once in a temporary folder; returns timings, memory and the table."""
    stages = Stages()
    for module, name, label in ((engine, "load_study", "load and check the study"),
                                (engine, "_warm_up", "warm-up in the parent"),
                                (engine, "_execute", "execute (pool start, runs, commits)"),
                                (engine, "results_frame", "results table from the store"),
                                (engine, "_write_tables", "results.parquet and .csv"),
                                (report, "write_study_outputs", "figures and report.html")):  # fmt: skip
        stages.wrap(module, name, label)
    memory = TreeMemory()
    cpu0 = _cpu_seconds()
    with tempfile.TemporaryDirectory(prefix="bench_study_") as tmp:
        path = Path(tmp) / "study.toml"
        path.write_text(study_text(runs, seed), encoding="utf-8")
        memory.start()
        t0 = time.perf_counter()
        try:
            frame = run_study(path, Path(tmp) / "out", workers=workers, progress=False)
        finally:
            wall = time.perf_counter() - t0
            memory.stop()
            stages.restore()
    cpu = _cpu_seconds() - cpu0
    return {"frame": frame, "wall": wall, "cpu": cpu, "stages": stages.seconds, "memory": memory}


def _cpu_seconds() -> float:
    """User + system CPU time of this process and its waited-for children, s."""
    return sum(
        u.ru_utime + u.ru_stime
        for u in (
            resource.getrusage(resource.RUSAGE_SELF),
            resource.getrusage(resource.RUSAGE_CHILDREN),
        )
    )


def single_run_stages() -> dict[str, float]:
    """One more warm 20-s C1 run, split into tabulating, the compiled loop and the metrics."""
    from spacerobot.planar import engine as planar_engine
    from spacerobot.simulation import result

    stages = Stages()
    stages.wrap(planar_engine, "prepare", "tabulate the scenario (prepare)")
    stages.wrap(planar_engine, "finish", "metrics, all (_finish)")
    stages.wrap(result, "_gamma", "  of which gamma* (ridge fit)")
    t0 = time.perf_counter()
    try:
        planar_engine.simulate(paper_scenario("C1"))
    finally:
        total = time.perf_counter() - t0
        stages.restore()
    sec = stages.seconds
    prep, finish = sec["tabulate the scenario (prepare)"], sec["metrics, all (_finish)"]
    return {
        "scenario build + simulate": total,
        "tabulate the scenario (prepare)": prep,
        "compiled RK4 loop (the rest)": total - prep - finish,
        "metrics, all (_finish)": finish,
        "  of which gamma* (ridge fit)": sec["  of which gamma* (ridge fit)"],
    }


def _mark(ok: bool) -> str:
    return "met" if ok else "**missed**"


def _print_targets(n: int, wall: float, rate1: float, workers: int, mem: TreeMemory) -> None:
    rate = n / wall
    ratio = rate / rate1
    self_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    child_rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    total = (
        f"target <= {TARGET_SECONDS:.0f} s: {_mark(wall <= TARGET_SECONDS)}"
        if n == 1000
        else "(the target is for 1000 runs)"
    )
    print(f"  runs/s          {rate:9.3f}      next to the single-run rate {rate1:.3f} runs/s")
    print(
        f"  ratio           {ratio:9.2f}      target >= {TARGET_RATIO}: {_mark(ratio >= TARGET_RATIO)}"
    )
    print(f"  total time      {wall:9.1f} s    {total}")
    print(
        f"  peak tree RSS   {mem.peak_rss / MiB:9.0f} MiB  target < 1024 MiB: {_mark(mem.peak_rss < TARGET_MEMORY)} "
        f"(summed RSS, {mem.samples} samples via {mem.source})"
    )
    print(
        f"  peak tree PSS   {mem.peak_pss / MiB:9.0f} MiB  (shared pages split between processes)"
    )
    print(f"  ru_maxrss       self {self_rss / MiB:.0f} MiB, largest child {child_rss / MiB:.0f} MiB; "
          f"self + {workers} x largest child = {(self_rss + workers * child_rss) / MiB:.0f} MiB")  # fmt: skip


def _print_where(
    frame: pd.DataFrame,
    wall: float,
    rate1: float,
    workers: int,
    stages: dict[str, float],
    cpu: float,
) -> None:
    per_run = frame["elapsed_s"]
    busy = per_run.sum() / workers
    print("where the time goes:")
    print(f"  one run in a worker: mean {1e3 * per_run.mean():.0f} ms, median {1e3 * per_run.median():.0f} ms "
          f"= {per_run.mean() * rate1:.2f} x the single run; sum / {workers} workers = {busy:.1f} s "
          f"= {100 * busy / wall:.0f} % of the wall time")  # fmt: skip
    print(f"  CPU time of the study (parent + workers): {cpu:.1f} s = {1e3 * cpu / len(frame):.0f} ms a run; "
          f"it used {cpu / wall:.2f} of the {os.cpu_count()} cores on average (the rest went to other jobs or idled)")  # fmt: skip
    for label, seconds in stages.items():
        print(f"  run_study: {label:38s} {seconds:9.3f} s")
    for label, seconds in single_run_stages().items():
        print(f"  single run: {label:37s} {seconds:9.3f} s")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--runs", type=int, default=1000, help="runs of the Monte Carlo (default: %(default)s)"
    )
    parser.add_argument(
        "--workers", type=int, default=2, help="local worker processes (default: %(default)s)"
    )
    parser.add_argument(
        "--seed", type=int, default=2015, help="root seed of the study (default: %(default)s)"
    )
    parser.add_argument("--mujoco-runs", type=int, default=1000,
                        help="runs of the MuJoCo peer line, 0 to skip (default: %(default)s)")  # fmt: skip
    parser.add_argument("--mujoco-steps", type=int, default=20000,
                        help="RK4 steps of each MuJoCo run (default: %(default)s)")  # fmt: skip
    parser.add_argument("--mujoco-threads", type=int, default=2,
                        help="threads of mujoco.rollout (default: %(default)s)")  # fmt: skip
    args = parser.parse_args(argv)

    print(f"machine: {machine()}")
    print(lanes())
    print(
        f"lockstep kernel ready (loaded from numba's disk cache, or compiled): {warm_lockstep():.1f} s"
    )
    print(f"load average before: {load_average()}")
    rate1, times = single_run_rate()
    print(f"single run (simulate(paper_scenario('C1')), 20 s): median {1e3 / rate1:.0f} ms "
          f"of {', '.join(f'{1e3 * t:.0f}' for t in times)} ms -> {rate1:.3f} runs/s")  # fmt: skip
    res = run_monte_carlo(args.runs, args.workers, args.seed)
    frame, wall = res["frame"], res["wall"]
    statuses = ", ".join(f"{k} {v}" for k, v in frame["status"].value_counts().items())
    print(f"load average after: {load_average()}")
    print(f"study: {len(frame)} runs of 20 s on {args.workers} workers ({statuses})")
    _print_targets(len(frame), wall, rate1, args.workers, res["memory"])
    _print_where(frame, wall, rate1, args.workers, res["stages"], res["cpu"])
    if args.mujoco_runs > 0:
        _print_mujoco(args, len(frame), wall)
    print(f"load average at the end: {load_average()}")
    return 0


def _print_mujoco(args: argparse.Namespace, n_runs: int, wall: float) -> None:
    peer = mujoco_rollout(args.mujoco_runs, args.mujoco_steps, args.mujoco_threads)
    if peer is None:
        print("peer: MuJoCo is not installed (pip install spacerobot[bench])")
        return
    steps = peer["runs"] * peer["steps"]
    print(f"peer: MuJoCo {peer['version']} mujoco.rollout of the bare plant (no controller), "
          f"{peer['runs']} x {peer['steps']} RK4 steps on {peer['threads']} threads: "
          f"{peer['seconds']:.1f} s = {1e9 * peer['seconds'] / steps:.0f} ns a step "
          f"(mass matrix at q0 equals spacerobot's to {peer['mass_matrix_dev']:.1e})")  # fmt: skip
    ours = n_runs * 20_000
    print(f"  spacerobot's study above: {wall:.1f} s for {n_runs} x 20000 closed-loop steps "
          f"(plant, nominal model, CNN law, metrics) = {1e9 * wall / ours:.0f} ns a step; "
          f"{(peer['seconds'] / steps) / (wall / ours):.1f} x MuJoCo's rate")  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
