"""The ``spacerobot`` command line.

Exit codes: 0 success, 1 a run finished with a non-success status, 2 bad input. Bad input gets
one line on stderr naming the file and field, never a traceback, and nothing is written.

Examples
--------
    spacerobot reproduce --quick
    spacerobot simulate examples/paper_C1.toml --out results/C1 --plot
    spacerobot validate examples/paper_C1.toml
    spacerobot check-gains --k1 10 --k2 5 --q2-range 70 146
    spacerobot list
    spacerobot schema
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from spacerobot import __version__

__all__ = ["main"]

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line with exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="spacerobot",
        description="Free-floating space robots: simulate, control, reproduce Zhang et al. (2015).",
        epilog="Run 'spacerobot COMMAND --help' for a command's options and examples.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"spacerobot {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add(sub, "reproduce", "reproduce the paper's numerical example (figures, data, report)",
         "spacerobot reproduce\nspacerobot reproduce --out paper --quick")  # fmt: skip
    sub.choices["reproduce"].add_argument(
        "--out", default="reproduce-paper2015", help="results folder (default: %(default)s)"
    )
    sub.choices["reproduce"].add_argument(
        "--quick", action="store_true", help="shorter runs, for a quick look"
    )
    sub.choices["reproduce"].add_argument(
        "--no-progress", action="store_true", help="no progress line"
    )
    s = _add(
        sub,
        "simulate",
        "run one scenario file",
        "spacerobot simulate examples/paper_C1.toml --out results/C1 --plot",
    )
    s.add_argument("scenario", help="scenario TOML file")
    s.add_argument("--out", help="results folder (default: results/NAME)")
    s.add_argument("--plot", action="store_true", help="also write figures")
    v = _add(
        sub,
        "validate",
        "check a scenario file without running it",
        "spacerobot validate examples/paper_C1.toml",
    )
    v.add_argument("scenario", help="scenario TOML file")
    g = _add(sub, "check-gains", "check Theorem 4's gain conditions (19) and (20)",
             "spacerobot check-gains --k1 10 --k2 5\nspacerobot check-gains --k1 10 --k2 50 --gamma 0.3 --q2-range 70 146")  # fmt: skip
    for name, default, text in (
        ("k1", 10.0, "k1 (Table 1: 10)"), ("k2", 5.0, "k2 (Table 1: 5)"),
        ("eta1", 0.5, "eta1"), ("eta2", 0.7, "eta2"), ("rho1", 2.2, "varrho1"),
        ("lambda1", 1.0, "lambda1"), ("lambda2", 1.0, "lambda2"),
        ("W-M1", 1.0, "bound W_M1 on tr(W1*^T W1*)"), ("W-M2", 1.0, "bound W_M2 on tr(W2*^T W2*)"),
    ):  # fmt: skip
        g.add_argument(
            f"--{name}", type=float, default=default, help=f"{text} (default: {default})"
        )
    g.add_argument(
        "--gamma",
        type=float,
        default=None,
        help="attenuation level gamma (default: report gamma_min)",
    )
    g.add_argument("--q2-range", type=float, nargs=2, metavar=("LO", "HI"), default=(70.0, 146.0),
                   help="region of q2 in degrees for the bounds (default: 70 146, the paper circle's)")  # fmt: skip
    g.add_argument("--json", action="store_true", help="print JSON")
    st = _add(sub, "study", "run a study (grid, Monte Carlo, comparison) on all cores or a Dask cluster",
              "spacerobot study examples/study_small.toml --out results/small\nspacerobot study examples/study_k1_k2_grid.toml --workers 2 --resume\nspacerobot study STUDY.toml --scheduler tcp://127.0.0.1:8786")  # fmt: skip
    st.add_argument("study", help="study TOML file")
    st.add_argument("--out", help="results folder (default: results/NAME)")
    st.add_argument("--workers", type=int, default=None,
                    help="local worker processes (default: all cores; capped at the runs to do "
                         "and at 4 x the cores)")  # fmt: skip
    st.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    st.add_argument("--resume", action="store_true", help="carry on an interrupted study in --out")
    st.add_argument("--no-progress", action="store_true", help="no progress bar")
    tu = _add(sub, "tune", "search gains that minimise a metric under constraints (differential evolution)",
              "spacerobot tune examples/tune_k1_k2.toml --out results/tune")  # fmt: skip
    tu.add_argument("tune", help="tuning TOML file")
    tu.add_argument("--out", help="results folder (default: results/NAME)")
    tu.add_argument("--workers", type=int, default=None,
                    help="local worker processes (default: all cores; capped at the candidates "
                         "of a generation and at 4 x the cores)")  # fmt: skip
    tu.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    tu.add_argument(
        "--resume", action="store_true", help="carry on an interrupted tuning run in --out"
    )
    tu.add_argument("--no-progress", action="store_true", help="no progress line")
    _add(
        sub,
        "list",
        "list robots, controllers, references, disturbances and uncertainty presets",
        "spacerobot list",
    )
    _add(
        sub,
        "schema",
        "print the scenario file format with every field's unit, default and symbol",
        "spacerobot schema",
    )
    return p


def _add(sub: Any, name: str, help_text: str, example: str) -> argparse.ArgumentParser:
    parser: argparse.ArgumentParser = sub.add_parser(
        name,
        help=help_text,
        description=help_text,
        epilog=f"example:\n  {example.replace(chr(10), chr(10) + '  ')}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``spacerobot`` console script; returns the exit code."""
    args = _parser().parse_args(argv)
    commands: dict[str, Callable[[argparse.Namespace], int]] = {
        "reproduce": _reproduce, "simulate": _simulate, "validate": _validate,
        "check-gains": _check_gains, "list": _list, "schema": _schema, "study": _study, "tune": _tune,
    }  # fmt: skip
    if args.command is None:
        _parser().print_help()
        return EXIT_OK
    import numpy as np

    from spacerobot.config import InputError

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            # overflow in a pathological input is reported by the checks, not as warnings
            warnings.simplefilter("ignore", RuntimeWarning)
            return commands[args.command](args)
    except InputError as exc:
        print(f"spacerobot {args.command}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("spacerobot: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. head: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


def _validate(args: argparse.Namespace) -> int:
    from spacerobot.config import load_scenario

    scenario, _ = load_scenario(args.scenario)
    print(f"{args.scenario}: valid ({scenario.name}: {scenario.kind} {scenario.robot.name}, "
          f"{scenario.controller.name}, {scenario.reference.name}, {scenario.t_final:g} s at "
          f"dt = {scenario.dt:g} s)")  # fmt: skip
    return EXIT_OK


def _simulate(args: argparse.Namespace) -> int:
    from spacerobot.config import load_scenario
    from spacerobot.outputs import write_run

    scenario, spec = load_scenario(args.scenario)
    out = Path(args.out) if args.out else Path("results") / _safe_name(scenario.name)
    _check_writable(out)
    from spacerobot.simulation.runner import simulate

    result = simulate(scenario)
    _atomic_dir(out, lambda tmp: write_run(tmp, result, spec, plot=args.plot or spec.outputs.plot))
    m = result.metrics
    rms, tau = m.get("rms_z1_5_10"), m.get("max_abs_tau")
    rms_text = "n/a" if rms is None else f"{1e3 * rms:.3f} mm"
    tau_text = "n/a" if tau is None else f"{tau:.3g} N m"
    print(f"{scenario.name}: {result.status}: {result.message}; rms|z1| 5-10 s = {rms_text}; "
          f"max|tau| = {tau_text} -> {out}")  # fmt: skip
    return EXIT_OK if result.ok else EXIT_RUN_FAILED


def _reproduce(args: argparse.Namespace) -> int:
    from spacerobot.reproduce import run

    _check_writable(Path(args.out))
    run(args.out, quick=args.quick, progress=not args.no_progress)
    print(f"spacerobot reproduce: wrote {args.out}/report.html and {args.out}/summary.json")
    return EXIT_OK


def _check_gains(args: argparse.Namespace) -> int:
    from spacerobot.analysis import check_gains, model_bounds
    from spacerobot.config import InputError
    from spacerobot.planar.model import paper2015

    for name in ("k1", "k2", "eta1", "eta2", "rho1", "lambda1", "lambda2", "W_M1", "W_M2", "gamma"):
        v = getattr(args, name)
        if v is not None and not (
            math.isfinite(v) and v >= 0 and (v > 0 or name not in ("k1", "k2", "gamma"))
        ):
            raise InputError(
                f"--{name.replace('_', '-')}: must be a finite {'positive' if name in ('k1', 'k2', 'gamma') else 'non-negative'} number, got {v}"
            )
    if args.gamma is not None and args.gamma < 1e-100:
        raise InputError(f"--gamma: {args.gamma} is too small to evaluate (use >= 1e-100)")
    lo, hi = args.q2_range
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"--q2-range: needs LO < HI in degrees, got {lo} {hi}")
    bounds = model_bounds(paper2015(), q2_range=(math.radians(lo), math.radians(hi)))
    report = check_gains(
        args.k1, args.k2, eta1=args.eta1, eta2=args.eta2, rho1=args.rho1, lambda1=args.lambda1,
        lambda2=args.lambda2, gamma=args.gamma, W_M1=args.W_M1, W_M2=args.W_M2, bounds=bounds,
    )  # fmt: skip
    if args.json:
        print(
            json.dumps(
                {"bounds": bounds.to_dict(), "theorem4": report.to_dict()}, indent=2, default=str
            )
        )
    else:
        print(f"bounds over q2 in [{lo:g}, {hi:g}] deg: Delta_JG0 = {bounds.delta_J:.4f}, "
              f"sigma_J = {bounds.sigma_J:.4f}, Delta_M0inv = {bounds.delta_Minv:.4f}")  # fmt: skip
        print(report.format_table())
    return EXIT_OK


def _study(args: argparse.Namespace) -> int:
    from spacerobot.studies import load_study, run_study

    _check_workers(args.workers)
    spec, _ = load_study(args.study)
    out = _study_folder(args.out, spec.name)
    frame = run_study(args.study, out, workers=args.workers, scheduler=args.scheduler,
                      resume=args.resume, progress=not args.no_progress)  # fmt: skip
    failed = int((frame["status"] != "success").sum()) if len(frame) else 0
    print(f"{spec.name}: {len(frame)} runs, {failed} not successful -> {out}/results.parquet")
    return EXIT_OK


def _tune(args: argparse.Namespace) -> int:
    from spacerobot.studies.tune import load_tune, run_tune

    _check_workers(args.workers)
    spec, _ = load_tune(args.tune)
    out = _study_folder(args.out, spec.name)
    best = run_tune(args.tune, out, workers=args.workers, scheduler=args.scheduler,
                    resume=args.resume, progress=not args.no_progress)  # fmt: skip
    if not best["feasible"]:
        print(f"{spec.name}: no feasible gains found -> {out}/best.json")
        return EXIT_RUN_FAILED
    print(
        f"{spec.name}: best {best['objective']} = {best['value']:.6g} at {best['params']} -> {out}/best.json"
    )
    return EXIT_OK


def _list(args: argparse.Namespace) -> int:
    from spacerobot.config.schema import SPATIAL_REFERENCE_TYPES
    from spacerobot.control.controllers import CONTROLLERS
    from spacerobot.disturbances import DISTURBANCES
    from spacerobot.references import REFERENCES
    from spacerobot.scenarios import PAPER_CASES, ROBOT_PRESETS
    from spacerobot.uncertainty import UNCERTAINTY_PRESETS

    rows = {
        "robots (planar)": [p.name for p in ROBOT_PRESETS.values() if p.kind == "planar"],
        "robots (spatial)": [p.name for p in ROBOT_PRESETS.values() if p.kind == "spatial"]
        + ["urdf = PATH"],
        "controllers": sorted(CONTROLLERS),
        "references (planar)": sorted(
            n for n, c in REFERENCES.items() if c.dim == 2 and n != "callable"
        ),
        "references (spatial)": sorted(SPATIAL_REFERENCE_TYPES),
        "disturbances": sorted(
            [
                "paper",
                "visible",
                *(n for n in DISTURBANCES if n not in ("callable", "sum", "zero", "paper")),
            ]
        ),
        "uncertainty presets": list(UNCERTAINTY_PRESETS),
        "paper cases": list(PAPER_CASES),
    }
    for key, names in rows.items():
        print(f"{key + ':':24s}{', '.join(names)}")
    return EXIT_OK


def _schema(args: argparse.Namespace) -> int:
    from spacerobot.outputs import schema_text

    print(schema_text())
    return EXIT_OK


def _safe_name(name: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip("._")
    return keep or "scenario"


def _check_workers(workers: int | None) -> None:
    from spacerobot.config import InputError

    if workers is not None and workers < 1:
        raise InputError(f"--workers: must be at least 1, got {workers}")


def _study_folder(out: str | None, name: str) -> Path:
    """``--out``, or ``results/<name>`` without it; checked to be a writable folder."""
    folder = Path(out) if out else Path("results") / _safe_name(name)
    _check_writable(folder)
    return folder


def _check_writable(out: Path) -> None:
    from spacerobot.config import InputError

    if out.exists() and not out.is_dir():
        raise InputError(f"--out: {out} exists and is not a folder; choose another path")
    probe = out.resolve().parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(f"--out: {probe} is a file, not a folder; choose another path")
    if not os.access(probe, os.W_OK):
        raise InputError(f"--out: cannot write under {probe}; choose a writable folder")


def _atomic_dir(out: Path, fill: Callable[[Path], None]) -> None:
    """Write into a temporary folder beside ``out`` and move it into place when complete."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        fill(tmp)
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            os.replace(out, old / out.name)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
