"""``spacerobot reproduce``: simulate the paper's cases and write figures, data and a report.

The job runs in stages, each a small function: simulate the cases, evaluate them (metrics,
gamma*, Theorem 4, claims), write the tables, draw the figures and the animation, write
``summary.json`` and the report. Everything is written into a temporary folder and swapped in
for the target only when complete (:func:`spacerobot.folders.write_results`), so an interrupted
run never leaves a half-written folder under the target name, and a folder holding files
spacerobot did not write is never replaced without ``force``. While the cases run, a child
process compiles (or, from a warm cache, loads) the verdict stage's lockstep kernels on the
other core (:mod:`spacerobot.simulation.background`).

Output layout::

    OUT/summary.json  OUT/report.md  OUT/report.html
    OUT/figures/figNN_<case>_<what>.png and .pdf, OUT/figures/anim_C1.gif
    OUT/data/<case>.parquet and .csv, OUT/data/montecarlo.parquet and .csv
    OUT/figures/claim_<claim>.png (the claim panels, PNG only)
    OUT/tuning/<controller>.csv and .json (every controller's tuning on the training plants),
    OUT/studies/gamma_grid/ (spacerobot study)

References
----------
Design notes (``docs/design.md``), sections 5.4 (cases and figures) and 6 (claims).
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import json
import math
import platform
import time
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot import __version__, dynamics, folders
from spacerobot._terminal import printable
from spacerobot.analysis.theorem4 import Bounds
from spacerobot.reproduce import evaluation, verdicts
from spacerobot.reproduce.cases import PAPER_CASE_IDS, CaseSpec, case_specs, gains_of
from spacerobot.reproduce.figures import FigureJob
from spacerobot.reproduce.parameters import parameter_rows
from spacerobot.reproduce.progress import Progress
from spacerobot.simulation import background
from spacerobot.simulation.result import SimulationResult
from spacerobot.simulation.runner import simulate

__all__ = ["FULL", "QUICK", "SIM_THREADS", "Settings", "run"]

Array = NDArray[np.float64]

#: Worker threads for the runs after the first (the machine this was sized for has 2 cores).
SIM_THREADS = 2
#: How long the verdict stage waits for the background compile (it takes about a minute).
PRECOMPILE_WAIT_S = 600.0
#: The planar kernel families the verdict stage uses, all compiled by one child (see
#: :mod:`spacerobot.planar.precompile`: a second child would compile the shared parts again).
_KERNEL_GROUPS = (("exact", "filter", "baseline"),)


@dataclasses.dataclass(frozen=True)
class Settings:
    """How much the job computes and draws.

    Attributes
    ----------
    mode : str
        "full" or "quick".
    t_final : float
        Length of the paper cases and short variants, s.
    t_long : float
        Length of C6_long and C6_ideal, s.
    dpi : int
        PNG resolution.
    pdf : bool
        Also write the PDF of each figure.
    gif_frames, gif_size : int
        Animation frames and pixel size.
    plan : verdicts.Plan
        The verdict stage: Monte Carlo population, baseline tuning, bootstrap resamples.
    """

    mode: str
    t_final: float
    t_long: float
    dpi: int
    pdf: bool
    gif_frames: int
    gif_size: int
    plan: verdicts.Plan = verdicts.FULL_PLAN


FULL = Settings("full", 20.0, 60.0, 150, True, 100, 320, verdicts.FULL_PLAN)
QUICK = Settings("quick", 10.0, 60.0, 100, True, 24, 200, verdicts.QUICK_PLAN)


@dataclasses.dataclass(frozen=True)
class _Run:
    spec: CaseSpec
    result: SimulationResult
    seconds: float


def _timed(spec: CaseSpec) -> _Run:
    t0 = time.perf_counter()
    result = simulate(spec.scenario)
    return _Run(spec, result, time.perf_counter() - t0)


@dataclasses.dataclass(frozen=True)
class _Task:
    """Work for the main thread once the runs it needs are in: a table, a figure, the GIF."""

    label: str
    needs: tuple[str, ...]
    action: Callable[[], object]


def _sim_order(specs: list[CaseSpec]) -> list[CaseSpec]:
    """C1 first (it compiles), then the longest runs, so the two workers finish together."""
    return [specs[0], *sorted(specs[1:], key=lambda s: -s.scenario.t_final)]


def _execute(
    specs: list[CaseSpec], tasks: list[_Task], runs: dict[str, _Run], bar: Progress
) -> None:
    """Simulate every case into ``runs`` and run each task once the runs it needs are in.

    The first case runs alone (its first call compiles the kernels); the others run on
    ``SIM_THREADS`` worker threads (the compiled loop releases the GIL) while the main thread
    writes tables and draws figures of the finished ones.
    """
    order = _sim_order(specs)
    bar.step(
        f"simulating {order[0].id} ({order[0].scenario.t_final:g} s) - the first run "
        "compiles the kernels"
    )
    runs[order[0].id] = _timed(order[0])
    todo = list(tasks)
    with ThreadPoolExecutor(max_workers=SIM_THREADS) as pool:
        pending = {pool.submit(_timed, s): s for s in order[1:]}
        while todo or pending:
            ready = next((t for t in todo if all(n in runs for n in t.needs)), None)
            if ready is not None:
                todo.remove(ready)
                bar.step(ready.label)
                ready.action()
                continue
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                spec = pending.pop(fut)
                runs[spec.id] = fut.result()
                bar.step(
                    f"simulated {spec.id} ({spec.scenario.t_final:g} s) in "
                    f"{runs[spec.id].seconds:.1f} s"
                )


def _jsonable(x: Any) -> Any:
    """Plain JSON values: numpy scalars to Python, non-finite floats to None."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    return x


def _case_entry(r: _Run, metrics: Mapping[str, float | None]) -> dict[str, Any]:
    s = r.spec.scenario
    return {
        "description": r.spec.description,
        "gains": gains_of(s),
        "disturbance": s.disturbance is not None,
        "disturbance_params": None if s.disturbance is None else s.disturbance.to_dict(),
        "initial_condition": s.initial_condition.kind,
        "uncertainty": r.spec.uncertainty,
        "networks": bool(getattr(s.controller, "networks", False)),
        "t_final": s.t_final,
        "status": r.result.status,
        "message": r.result.message,
        "sim_time_s": r.seconds,
        "metrics": dict(metrics),
    }


def _evaluate(
    runs: Mapping[str, _Run],
    metrics: Mapping[str, Mapping[str, float | None]],
    settings: Settings,
    bounds: list[tuple[str, Bounds]],
) -> dict[str, Any]:
    """gamma* and Theorem 4 from the case metrics: the summary without run info and verdicts."""
    c1 = runs["C1"].spec.scenario
    gains = {cid: gains_of(runs[cid].spec.scenario) for cid in PAPER_CASE_IDS}
    return {
        "parameters": parameter_rows(c1, settings.t_final),
        "cases": {cid: _case_entry(r, metrics[cid]) for cid, r in runs.items()},
        "gamma_star": evaluation.gamma_rows(metrics),
        "bounds": [{"name": n} | dataclasses.asdict(b) for n, b in bounds],
        "theorem4": evaluation.theorem4_rows(gains, metrics, bounds),
    }


def _verdicts(
    runs: Mapping[str, _Run],
    bounds: list[tuple[str, Bounds]],
    settings: Settings,
    outputs: _Outputs,
    bar: Progress,
) -> dict[str, Any]:
    """The verdict stage (baselines, Monte Carlo, grid, claims) and its figures: the claim
    panels (each claim's entry names its file under ``figure``) and the verdict figures."""
    from spacerobot.reproduce.figures import claim_jobs, verdict_jobs

    t0 = time.perf_counter()
    scenarios = {cid: r.spec.scenario for cid, r in runs.items()}
    data = {cid: r.result.data for cid, r in runs.items()}
    statuses = {cid: r.result.status for cid, r in runs.items()}
    result = verdicts.run_verdicts(
        scenarios, data, statuses, bounds[0][1], settings.plan, outputs.tmp, bar.step
    )
    t1 = time.perf_counter()
    panels = {}
    for job in claim_jobs(result.summary, result.distributions):
        bar.step(f"drawing {job.stem}")
        panels[job.stem] = outputs._figure(job, pdf=False)  # report figures: PNG only
    for c in result.summary["claims"]:
        c["figure"] = panels.get(f"claim_{c['id']}")
    for job in verdict_jobs(result.summary):
        bar.step(f"drawing {job.stem}")
        outputs._figure(job)
    return result.summary | {
        "verdict_time_s": time.perf_counter() - t0,
        "verdict_figures_time_s": time.perf_counter() - t1,
    }


def _invariants(run: _Run) -> tuple[Array, Array, Array]:
    s, d = run.spec.scenario, run.result.data
    P, L = dynamics.momentum(s.true_robot, d["q"], d["qd"])
    return P, L, dynamics.center_of_mass(s.true_robot, d["q"])


class _Outputs:
    """The files of one job, written into the temporary folder; ``tasks`` lists the work."""

    def __init__(self, tmp: Path, settings: Settings, specs: list[CaseSpec]) -> None:
        self.tmp, self.settings, self.specs = tmp, settings, specs
        self.runs: dict[str, _Run] = {}
        self.figures: list[dict[str, str]] = []
        self.metrics: dict[str, dict[str, float | None]] = {}
        (tmp / "data").mkdir()
        (tmp / "figures").mkdir()

    def _data(self) -> Mapping[str, Mapping[str, Array]]:
        return _LazyData(self.runs)

    def tasks(self, runs: dict[str, _Run]) -> list[_Task]:
        """Metrics and tables per case, the figures (in report order) and the animation."""
        from spacerobot.reproduce.figures import figure_jobs

        self.runs = runs
        out = [
            _Task(f"evaluating {s.id}", (s.id,), functools.partial(self._metrics, s.id))
            for s in self.specs
        ]
        out += [
            _Task(
                f"writing the tables of {s.id} (Parquet, CSV)",
                (s.id,),
                functools.partial(self._table, s.id),
            )
            for s in self.specs
        ]
        for job in figure_jobs(self._data(), lambda: _invariants(runs["C1"])):
            out.append(
                _Task(f"drawing {job.stem}", job.needs, functools.partial(self._figure, job))
            )
        out.append(_Task("writing the animation anim_C1.gif", ("C1",), self._animate))
        return out

    def _metrics(self, cid: str) -> None:
        self.metrics[cid] = evaluation.case_metrics(self.runs[cid].result)

    def _table(self, cid: str) -> None:
        from spacerobot.reproduce.tables import write_tables

        write_tables(self.tmp / "data", cid, self.runs[cid].result.data)

    def _figure(self, job: FigureJob, *, pdf: bool | None = None) -> str:
        import matplotlib as mpl

        from spacerobot.reproduce import figures

        with mpl.rc_context(figures.STYLE):
            paths = figures.save(
                job.build(),
                self.tmp / "figures",
                job.stem,
                dpi=self.settings.dpi,
                pdf=self.settings.pdf if pdf is None else pdf,
            )
        png = f"figures/{paths[0].name}"
        self.figures.append({"stem": job.stem, "title": job.title, "png": png})
        return png

    def _animate(self) -> None:
        from spacerobot.animation import write_gif

        run = self.runs["C1"]
        path = write_gif(
            self.tmp / "figures" / "anim_C1.gif",
            run.spec.scenario.true_robot,
            run.result.data,
            frames=self.settings.gif_frames,
            size=self.settings.gif_size,
        )
        self.figures.append(
            {
                "stem": "anim_C1",
                "title": "Animation: C1 tracking the circle",
                "png": f"figures/{path.name}",
            }
        )

    def file_lists(self) -> dict[str, list[str]]:
        """The files written so far, by folder (tuning and studies: paths below the folder)."""
        out = {
            "figures": sorted(p.name for p in (self.tmp / "figures").iterdir()),
            "data": sorted(p.name for p in (self.tmp / "data").iterdir()),
            "report": ["report.html", "report.md", "summary.json"],
        }
        for folder in ("tuning", "studies"):
            root = self.tmp / folder
            files = root.rglob("*") if root.is_dir() else iter(())
            out[folder] = sorted(str(p.relative_to(root)) for p in files if p.is_file())
        return out


class _LazyData(Mapping[str, Mapping[str, Array]]):
    """Case id -> logged data, looked up in the runs dict when asked (runs arrive over time)."""

    def __init__(self, runs: Mapping[str, _Run]) -> None:
        self._runs = runs

    def __getitem__(self, key: str) -> Mapping[str, Array]:
        return self._runs[key].result.data

    def __iter__(self) -> Iterator[str]:
        return iter(self._runs)

    def __len__(self) -> int:
        return len(self._runs)


def _n_steps(n_cases: int, plan: verdicts.Plan) -> int:
    """Steps of the progress display: runs, metrics, tables, figures, GIF, gamma* and
    Theorem 4, the verdict stage and its figures, the report."""
    from spacerobot.reproduce.claims import RULES
    from spacerobot.reproduce.figures import VERDICT_FIGURES, figure_jobs

    n_figures = len(figure_jobs({}, lambda: (np.zeros(0), np.zeros(0), np.zeros(0))))
    n_verdict_figures = len(VERDICT_FIGURES) + len(RULES)
    return 3 * n_cases + n_figures + 1 + 1 + verdicts.n_steps(plan) + n_verdict_figures + 1


def _run_info(settings: Settings, runs: Mapping[str, _Run], progress: Progress) -> dict[str, Any]:
    import numba

    return {
        "mode": settings.mode,
        "t_final": settings.t_final,
        "t_long": settings.t_long,
        "version": __version__,
        "python": platform.python_version(),
        "numba": numba.__version__,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "simulation_time_s": sum(r.seconds for r in runs.values()),
        "wall_time_s": progress.elapsed,
        "n_resamples": settings.plan.n_resamples,
        "n_bootstrap_seeds": settings.plan.n_seeds,
    }


def _write_outputs(
    tmp: Path, summary: dict[str, Any], figs: list[dict[str, str]], progress: Progress
) -> None:
    from spacerobot.reproduce.report import build_blocks, render_html, render_markdown

    progress.step("writing summary.json, report.md and report.html")
    summary["run"]["wall_time_s"] = progress.elapsed
    summary = _jsonable(summary)
    (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    blocks = build_blocks(summary, figs)
    (tmp / "report.md").write_text(render_markdown(blocks))
    (tmp / "report.html").write_text(render_html(blocks, tmp))


def run(
    out: str | Path = "reproduce-paper2015",
    *,
    quick: bool = False,
    progress: bool = True,
    force: bool = False,
    plan: verdicts.Plan | None = None,
) -> dict[str, Any]:
    """Reproduce the paper: simulate its cases and write figures, data, summary and report.

    Parameters
    ----------
    out : str or Path
        Target folder, default ``./reproduce-paper2015``. It may be new, empty or an earlier
        reproduction (replaced atomically, see :mod:`spacerobot.folders`); a folder holding
        anything else is refused before any work, unless ``force``. A symlink writes into its
        target.
    quick : bool
        Shorter runs (10 s paper cases), lower-resolution figures and a small animation.
    progress : bool
        Print a progress line (step i/N and the current task) on stderr.
    force : bool
        Replace ``out`` even if it holds files spacerobot did not write there.
    plan : verdicts.Plan, optional
        Replaces the mode's verdict plan (Monte Carlo population, baseline tuning, bootstrap
        resamples), e.g. a small one for tests; the report then names the population it used.

    Returns
    -------
    dict
        The content of ``summary.json``: ``run``, ``parameters``, ``cases`` (id -> gains,
        disturbance, initial_condition, metrics, ...), ``gamma_star``, ``bounds``,
        ``theorem4``, ``population``, ``claims`` (each with ``id``, ``text``, ``rule``,
        ``metric``, ``threshold``, ``verdict``, ``estimate``, ``ci95``, ``n``, ``parts`` (each
        with ``flip_threshold``, ``flips``, ``stable`` and ``seed_outcomes``),
        ``verdict_at_flip``, ``figure``, ``decided`` and, for three claims,
        ``alternative_readings``), ``baselines`` (training and held-out seeds, per controller
        its tuning, 95th percentiles and ``budget_held``), ``gamma_mu_sensitivity``,
        ``gamma_grid``, ``empirical_l2_gain``, ``bootstrap`` and ``files``; ``run`` records
        ``n_resamples``, ``n_bootstrap_seeds`` and the verdict stage's parts' times.

    Raises
    ------
    InputError
        For an ``out`` that may not be replaced, or a file-system failure (full disk, no
        permission); an earlier reproduction there is then intact.

    References
    ----------
    Zhang et al. (2015), section 4; design notes (``docs/design.md``) sections 5.4 and 6.
    """
    settings = QUICK if quick else FULL
    if plan is not None:
        settings = dataclasses.replace(settings, plan=plan)
    folders.check_target(out, command="reproduce", force=force)  # before any work
    specs = case_specs(settings.t_final, settings.t_long)
    bar = Progress(_n_steps(len(specs), settings.plan), enabled=progress)

    def fill(tmp: Path) -> None:
        with background.in_background(
            "planar", _KERNEL_GROUPS
        ) as kernels:  # the verdict stage's, on the other core
            outputs = _Outputs(tmp, settings, specs)
            finished: dict[str, _Run] = {}
            _execute(specs, outputs.tasks(finished), finished, bar)
            runs = {s.id: finished[s.id] for s in specs}
            bar.step("evaluating gamma* and Theorem 4")
            metrics = {cid: outputs.metrics[cid] for cid in runs}
            c1 = runs["C1"]
            bounds = evaluation.run_bounds(c1.spec.scenario.robot, c1.result.data["q"])
            summary = {"run": _run_info(settings, runs, bar)}
            summary |= _evaluate(runs, metrics, settings, bounds)
            kernels.wait(PRECOMPILE_WAIT_S)  # else they compile on first use, as always
        found = _verdicts(runs, bounds, settings, outputs, bar)
        summary["run"]["verdict_time_s"] = found.pop("verdict_time_s")
        summary["run"]["verdict_figures_time_s"] = found.pop("verdict_figures_time_s")
        summary["run"]["verdict_stage_times_s"] = found.pop("stage_times_s")
        summary |= found
        summary["files"] = outputs.file_lists()
        figs = sorted(outputs.figures, key=lambda f: f["stem"])
        _write_outputs(tmp, summary, figs, bar)

    target = folders.write_results(out, fill, command="reproduce", run="paper2015", force=force)
    bar.finish(f"wrote {printable(target)}")
    result: dict[str, Any] = json.loads((target / "summary.json").read_text())
    return result
