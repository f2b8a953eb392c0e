"""The ``spacerobot`` command line.

Exit codes: 0 success, 1 a run finished with a non-success status, 2 bad input, 130 Ctrl-C.
Bad input gets one line on stderr naming the file and field, never a traceback, and nothing is
written. Results folders never replace files spacerobot did not write there (``--force`` does;
see :mod:`spacerobot.folders`). Everything printed goes through
:func:`spacerobot._terminal.echo`, so control characters from names, paths and files are
escaped. This module imports nothing heavy: each command imports what it needs.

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
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from spacerobot import __version__
from spacerobot._terminal import echo, printable

__all__ = ["main"]

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
#: The commands that compute (numpy's floating-point warnings are silenced for them).
_NUMERIC = frozenset({"reproduce", "simulate", "validate", "check-gains", "study", "tune"})
_FORCE_HELP = "replace --out even if it holds files spacerobot did not write there"


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line with exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, printable(f"{self.prog}: error: {message} (see --help)") + "\n")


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
    sub.choices["reproduce"].add_argument("--force", action="store_true", help=_FORCE_HELP)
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
    s.add_argument("--force", action="store_true", help=_FORCE_HELP)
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
    st.add_argument("--force", action="store_true", help=_FORCE_HELP + " (starts afresh)")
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
    tu.add_argument("--force", action="store_true", help=_FORCE_HELP + " (starts afresh)")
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
    """Entry point of the ``spacerobot`` console script; returns the exit code.

    Bad input is one line on stderr and exit code 2. Ctrl-C at any moment (the heavy modules are
    imported lazily, inside this function) is the line ``spacerobot: interrupted`` and exit
    code 130. Called as the console script (``argv`` None), a Ctrl-C after the command has
    finished is ignored, so the interpreter's shutdown prints no traceback.
    """
    restore = None
    try:
        try:
            restore = _note_interrupts()
            code = _main(argv)
            return _interrupted() if _INTERRUPT_SEEN else code  # a Ctrl-C lost in C code
        except KeyboardInterrupt:
            return _interrupted()
        except Exception as exc:
            if not (_INTERRUPT_SEEN or _caused_by_interrupt(exc)):
                raise
            return _interrupted()
        finally:
            if argv is None:  # this process is the command: nothing is left to interrupt
                _ignore_interrupts()
            elif restore is not None:  # called from Python: the caller's handlers back
                restore()
    except KeyboardInterrupt:  # a second Ctrl-C while the first was being reported
        return EXIT_INTERRUPTED


def _interrupted() -> int:
    _cancel_resend()  # the interrupt is being reported: it needs no second sending
    sys.stderr.write("spacerobot: interrupted\n")
    sys.stderr.flush()
    return EXIT_INTERRUPTED


_INTERRUPT_SEEN = False
_RESEND: list[Any] = []  # timers re-sending a Ctrl-C that was lost inside a C callback


def _cancel_resend() -> None:
    while _RESEND:
        timer = _RESEND.pop()
        timer.cancel()
        timer.join()


def _note_interrupts() -> Callable[[], None] | None:
    """Make Ctrl-C raise KeyboardInterrupt as usual, remember that it came, and never lose it.

    Compiled code may swallow the KeyboardInterrupt and raise an unrelated error in its place:
    numpy, interrupted while its C extension imports ``datetime``, raises ``ImportError:
    PyCapsule_Import could not import module "datetime"`` with no trace of the interrupt. An
    error after a Ctrl-C is reported as the interruption it is. An interrupt raised inside a C
    callback (llvmlite's object-cache hook, while numba loads a kernel) cannot propagate, and
    Python would print it as "Exception ignored" with a traceback: the signal is sent again
    10 ms later, once the callback has returned. Returns a function that puts the previous
    handlers back (None where nothing was changed: not the main thread, or Ctrl-C handled
    otherwise).
    """
    import signal
    import threading

    global _INTERRUPT_SEEN

    def on_interrupt(signum: int, frame: Any) -> None:
        global _INTERRUPT_SEEN
        _INTERRUPT_SEEN = True
        raise KeyboardInterrupt

    if threading.current_thread() is not threading.main_thread():
        return None
    _INTERRUPT_SEEN = False  # this call's own (a call on another thread leaves it alone)
    previous = signal.getsignal(signal.SIGINT)
    if previous is not signal.default_int_handler:
        return None
    previous_hook = sys.unraisablehook

    main_id = threading.main_thread().ident
    assert main_id is not None

    def again() -> None:
        signal.pthread_kill(main_id, signal.SIGINT)

    def on_unraisable(unraisable: Any) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt):  # again once out of C
            timer = threading.Timer(0.01, again)
            timer.daemon = True
            _RESEND.append(timer)
            timer.start()
            return
        previous_hook(unraisable)

    def restore() -> None:
        _cancel_resend()  # no interrupt reaches the caller after main() has returned
        signal.signal(signal.SIGINT, previous)
        sys.unraisablehook = previous_hook

    signal.signal(signal.SIGINT, on_interrupt)
    sys.unraisablehook = on_unraisable
    return restore


def _caused_by_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` stands for a Ctrl-C: a KeyboardInterrupt in its chain of causes.

    Compiled code can turn the interrupt into another error: numba's dispatcher, interrupted
    while it looks up or loads a kernel, raises ``SystemError: ... returned a result with an
    exception set`` with the KeyboardInterrupt as its context.
    """
    seen: set[int] = set()
    node: BaseException | None = exc
    while node is not None and id(node) not in seen:
        if isinstance(node, KeyboardInterrupt):
            return True
        seen.add(id(node))
        node = node.__cause__ or node.__context__
    return False


def _ignore_interrupts() -> None:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _main(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    commands: dict[str, Callable[[argparse.Namespace], int]] = {
        "reproduce": _reproduce, "simulate": _simulate, "validate": _validate,
        "check-gains": _check_gains, "list": _list, "schema": _schema, "study": _study, "tune": _tune,
    }  # fmt: skip
    if args.command is None:
        _parser().print_help()
        return EXIT_OK
    from spacerobot._errors import InputError

    try:
        with _numerics(args.command in _NUMERIC):
            return commands[args.command](args)
    except InputError as exc:
        echo(f"spacerobot {args.command}: {exc}", err=True)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # output piped into e.g. head: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


@contextmanager
def _numerics(numeric: bool) -> Iterator[None]:
    """Overflow in a pathological input is reported by the checks, not as numpy warnings."""
    if not numeric:
        yield
        return
    import warnings

    import numpy as np

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def _lines(text: str) -> None:
    """Print a program-made text of several lines, each through :func:`echo`."""
    for line in text.splitlines():
        echo(line)


def _validate(args: argparse.Namespace) -> int:
    import dataclasses

    from spacerobot.config import load_scenario_file, resolve

    spec = load_scenario_file(args.scenario)
    scenario = resolve(spec, source=args.scenario)
    echo(f"{args.scenario}: valid ({scenario.name}: {scenario.kind} {scenario.robot.name}, "
         f"{scenario.controller.name}, {scenario.reference.name}, {scenario.t_final:g} s at "
         f"dt = {scenario.dt:g} s)")  # fmt: skip
    report = getattr(scenario.robot, "load_report", None)
    if report is not None:  # a URDF robot: what the loader merged, locked or ignored
        echo(report.summary())
    if spec.initial_condition.q0 is None and scenario.home is None:
        # the file leaves the start to the engine: say where it chose to start, if it says
        ic = dataclasses.replace(scenario.initial_condition, q0=None)
        note = dataclasses.replace(scenario, initial_condition=ic).start_note
        if note is not None:  # the start is the searched posture, not the zero configuration
            echo(note)
    return EXIT_OK


def _simulate(args: argparse.Namespace) -> int:
    from spacerobot import folders
    from spacerobot.config import load_scenario_file, resolve

    spec = load_scenario_file(args.scenario)
    scenario = resolve(spec, source=args.scenario)
    out = args.out if args.out else os.path.join("results", _safe_name(scenario.name))
    folders.check_target(out, command="simulate", force=args.force)  # before the run
    from spacerobot.engines import engine_for
    from spacerobot.outputs import write_run
    from spacerobot.simulation.runner import simulate

    if sys.stderr.isatty():  # a first run on this machine: say why it takes a while
        notice = engine_for(scenario).compile_notice(scenario)
        if notice is not None:
            echo(f"spacerobot simulate: {notice}", err=True)
    result = simulate(scenario)
    plot = args.plot or spec.outputs.plot
    replaced = folders.replaced_by_writing(out)
    folders.write_results(
        out,
        lambda folder: write_run(folder, result, spec, plot=plot),
        command="simulate",
        run=scenario.name,
        force=args.force,
    )
    _say_replaced("simulate", replaced, out)
    m = result.metrics
    rms, tau = m.get("rms_z1_5_10"), m.get("max_abs_tau")
    rms_text = "n/a" if rms is None else f"{1e3 * rms:.3f} mm"
    tau_text = "n/a" if tau is None else f"{tau:.3g} N m"
    echo(f"{scenario.name}: {result.status}: {result.message}; rms|z1| 5-10 s = {rms_text}; "
         f"max|tau| = {tau_text} -> {out}")  # fmt: skip
    return EXIT_OK if result.ok else EXIT_RUN_FAILED


def _say_replaced(command: str, replaced: str | None, out: str) -> None:
    """One line on stderr naming what a run replaced in its --out (nothing: no line)."""
    if replaced is not None:
        echo(f"spacerobot {command}: replaced {replaced} in {out}", err=True)


def _replaced_afresh(args: argparse.Namespace, out: str) -> str | None:
    """What ``study``/``tune --force`` (without --resume) replaces in --out."""
    if not args.force or args.resume:
        return None
    from spacerobot import folders

    return folders.replaced_by_writing(out)


def _reproduce(args: argparse.Namespace) -> int:
    from spacerobot import folders

    folders.check_target(args.out, command="reproduce", force=args.force)  # before the runs
    replaced = folders.replaced_by_writing(args.out)
    from spacerobot.reproduce import run

    run(args.out, quick=args.quick, progress=not args.no_progress, force=args.force)
    _say_replaced("reproduce", replaced, args.out)
    echo(f"spacerobot reproduce: wrote {args.out}/report.html and {args.out}/summary.json")
    return EXIT_OK


def _check_gains(args: argparse.Namespace) -> int:
    import json
    import math

    from spacerobot import paper2015
    from spacerobot._errors import InputError
    from spacerobot.analysis import check_gains, model_bounds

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
        data = {"bounds": bounds.to_dict(), "theorem4": report.to_dict()}
        _lines(json.dumps(data, indent=2, default=str))
    else:
        echo(f"bounds over q2 in [{lo:g}, {hi:g}] deg: Delta_JG0 = {bounds.delta_J:.4f}, "
             f"sigma_J = {bounds.sigma_J:.4f}, Delta_M0inv = {bounds.delta_Minv:.4f}")  # fmt: skip
        _lines(report.format_table())
    return EXIT_OK


def _study(args: argparse.Namespace) -> int:
    from spacerobot.studies import load_study, run_study

    _check_workers(args.workers)
    spec, _ = load_study(args.study)
    out = args.out if args.out else os.path.join("results", _safe_name(spec.name))
    replaced = _replaced_afresh(args, out)
    frame = run_study(args.study, out, workers=args.workers, scheduler=args.scheduler,
                      resume=args.resume, progress=not args.no_progress, force=args.force)  # fmt: skip
    _say_replaced("study", replaced, out)
    failed = int((frame["status"] != "success").sum()) if len(frame) else 0
    echo(f"{spec.name}: {len(frame)} runs, {failed} not successful -> {out}/results.parquet")
    return EXIT_OK


def _tune(args: argparse.Namespace) -> int:
    from spacerobot.studies.tune import load_tune, run_tune

    _check_workers(args.workers)
    spec, _ = load_tune(args.tune)
    out = args.out if args.out else os.path.join("results", _safe_name(spec.name))
    replaced = _replaced_afresh(args, out)
    best = run_tune(args.tune, out, workers=args.workers, scheduler=args.scheduler,
                    resume=args.resume, progress=not args.no_progress, force=args.force)  # fmt: skip
    _say_replaced("tune", replaced, out)
    if not best["feasible"]:
        echo(f"{spec.name}: no feasible gains found -> {out}/best.json")
        return EXIT_RUN_FAILED
    echo(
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
        echo(f"{key + ':':24s}{', '.join(names)}")
    return EXIT_OK


def _schema(args: argparse.Namespace) -> int:
    from spacerobot.outputs import schema_text

    _lines(schema_text())
    return EXIT_OK


def _safe_name(name: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip("._")
    return keep or "scenario"


def _check_workers(workers: int | None) -> None:
    from spacerobot._errors import InputError

    if workers is not None and workers < 1:
        raise InputError(f"--workers: must be at least 1, got {workers}")


if __name__ == "__main__":
    sys.exit(main())
