"""The command line never loses a user's files, never lets an escape sequence reach the terminal,
and turns Ctrl-C at any moment into one line (issue 10).

- Results folders: ``simulate``, ``reproduce``, ``study`` and ``tune`` with ``--out DIR``, where
  DIR holds other files, exit 2 with one line and leave every file untouched; ``--force``
  replaces; ``--out .`` works or is refused cleanly. (The folder logic itself is tested in
  ``tests/test_folders.py``.)
- Safe printing: control characters in scenario names, paths, arguments and messages are
  escaped on stdout and stderr, at every print site.
- Start-up: ``cli.py`` imports nothing heavy at module level; Ctrl-C while the heavy modules load
  or the run computes or writes is ``spacerobot: interrupted``, exit code 130, no traceback, no
  temporary left.
"""

from __future__ import annotations

import ast
import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import unicodedata
from pathlib import Path

import pytest
import tomli_w

from spacerobot import _terminal, cli
from spacerobot._terminal import echo, printable
from spacerobot.folders import MARKER

SCENARIO = "name = 'tiny'\nt_final = 0.05\n[outputs]\nformats = ['csv']\n"
RESULTS = [MARKER, "scenario.toml", "summary.json", "timeseries.csv"]


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Content and modification time of every file below ``folder`` (folders by name)."""
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else b"", p.lstat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
    }


def thesis(folder: Path) -> Path:
    """A folder of a user's own files, none written by spacerobot."""
    (folder / "figures").mkdir(parents=True)
    (folder / "thesis.tex").write_text("\\chapter{Results}")
    (folder / "figures" / "plot.pdf").write_bytes(b"%PDF-1.4 mine")
    (folder / ".git").mkdir()
    return folder


def names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.fixture(name="inputs")
def inputs_fixture(tmp_path: Path) -> dict[str, Path]:
    """A scenario, a one-run study and a two-evaluation tuning file, in ``tmp_path/in``."""
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "s.toml").write_text(SCENARIO)
    study = {"name": "one", "base": "s.toml", "grid": {"controller.k1": [10.0]}}
    (folder / "study.toml").write_text(tomli_w.dumps(study))
    tune = {
        "name": "tune\x1b]0;pwned\x07", "base": "s.toml", "generations": 1, "population": 2,
        "parameters": {"controller.k1": {"low": 5.0, "high": 15.0}},
    }  # fmt: skip
    (folder / "tune.toml").write_text(tomli_w.dumps(tune))
    return {"scenario": folder / "s.toml", "study": folder / "study.toml",
            "tune": folder / "tune.toml"}  # fmt: skip


def _argv(command: str, inputs: dict[str, Path], out: Path | str) -> list[object]:
    if command == "simulate":
        return ["simulate", inputs["scenario"], "--out", out]
    if command == "reproduce":
        return ["reproduce", "--quick", "--no-progress", "--out", out]
    file = inputs[command]
    return [command, file, "--out", out, "--workers", "1", "--no-progress"]


# ----------------------------------------------------------------------- results folders


@pytest.mark.parametrize("command", ["simulate", "reproduce", "study", "tune"])
def test_out_holding_other_files_is_refused_untouched(
    command, inputs, tmp_path, cli, assert_bad_input
):
    """The issue's acceptance test: exit 2, one line, every file of DIR untouched."""
    out = thesis(tmp_path / "thesis")
    before = snapshot(out)
    line = assert_bad_input(
        cli(*_argv(command, inputs, out)), file=None, field="--out", folder=tmp_path,
        keep=["in", "thesis"],
    )  # fmt: skip
    assert line.startswith(f"spacerobot {command}: --out: {out} holds files spacerobot did not")
    assert "--force" in line and "another folder" in line
    assert snapshot(out) == before
    assert names(tmp_path / "in") == ["s.toml", "study.toml", "tune.toml"]


@pytest.mark.parametrize("command", ["simulate", "study"])
def test_out_holding_other_results_is_refused(command, inputs, tmp_path, cli, assert_bad_input):
    """A study's folder is not a simulate folder and the other way round."""
    other = "study" if command == "simulate" else "simulate"
    out = tmp_path / "out"
    assert cli(*_argv(other, inputs, out)).rc == 0
    before = snapshot(out)
    line = assert_bad_input(
        cli(*_argv(command, inputs, out)), file=None, field="--out", folder=tmp_path,
        keep=["in", "out"],
    )  # fmt: skip
    assert f"holds the results of 'spacerobot {other}'" in line
    assert snapshot(out) == before


def test_simulate_force_replaces_other_files(inputs, tmp_path, cli):
    out = thesis(tmp_path / "thesis")
    run = cli(*_argv("simulate", inputs, out), "--force")
    assert run.rc == 0, run.err
    assert names(out) == RESULTS and names(tmp_path) == ["in", "thesis"]


def test_study_and_tune_start_afresh_with_force(inputs, tmp_path, cli):
    """``--force`` on a folder of other files: it becomes the run's folder (and the tune's
    progress line shows the name's escape sequence escaped)."""
    for command in ("study", "tune"):
        out = thesis(tmp_path / f"{command}-out")
        argv = [a for a in _argv(command, inputs, out) if a != "--no-progress"]
        run = cli(*argv, "--force")
        assert run.rc in (0, 1), run.err
        assert "thesis.tex" not in names(out) and MARKER in names(out)
        assert json.loads((out / MARKER).read_text())["command"] == command
        assert "\x1b" not in run.out + run.err and "\x07" not in run.out + run.err
    assert "tune\\x1b]0;pwned\\x07" in run.err and "tune\\x1b]0;pwned\\x07" in run.out


def test_out_dot(inputs, tmp_path, cli, monkeypatch, assert_bad_input):
    """``--out .`` where the scenario lives: refused; in an empty folder: written there, and
    written again (replaced in place; the current folder stays)."""
    monkeypatch.chdir(inputs["scenario"].parent)
    assert_bad_input(cli("simulate", "s.toml", "--out", "."), file=None, field="--out",
                     folder=inputs["scenario"].parent, keep=["s.toml", "study.toml", "tune.toml"])  # fmt: skip
    here = tmp_path / "run"
    here.mkdir()
    monkeypatch.chdir(here)
    for _ in range(2):
        run = cli("simulate", inputs["scenario"], "--out", ".")
        assert run.rc == 0, run.err
        assert names(here) == RESULTS and Path.cwd() == here
    assert names(tmp_path) == ["in", "run"]


def test_out_through_a_symlink(inputs, tmp_path, cli):
    real = tmp_path / "real"
    link = tmp_path / "link"
    link.symlink_to(real)
    for _ in range(2):
        assert cli(*_argv("simulate", inputs, link)).rc == 0
    assert link.is_symlink() and names(real) == RESULTS


def test_a_full_disk_is_one_line_and_keeps_the_old_results(
    inputs, tmp_path, cli, monkeypatch, assert_bad_input
):
    import errno

    import spacerobot.outputs

    out = tmp_path / "out"
    assert cli(*_argv("simulate", inputs, out)).rc == 0
    before = snapshot(out)
    real = spacerobot.outputs.write_run

    def full(folder, *args, **kwargs):
        real(folder, *args, **kwargs)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(folder / "timeseries.csv"))

    monkeypatch.setattr(spacerobot.outputs, "write_run", full)
    line = assert_bad_input(cli(*_argv("simulate", inputs, out)), file=None, field="--out",
                            folder=tmp_path, keep=["in", "out"])  # fmt: skip
    assert "No space left on device (ENOSPC)" in line
    assert snapshot(out) == before


def test_a_name_too_long_is_refused_before_the_run(inputs, tmp_path, cli, assert_bad_input):
    out = tmp_path / ("r" * 300)
    line = assert_bad_input(cli(*_argv("simulate", inputs, out)), file=None, field="--out",
                            folder=tmp_path, keep=["in"])  # fmt: skip
    assert "shorter name" in line


# --------------------------------------------------------------------------- safe printing

NASTY = "a\x1b]0;pwned\x07b\x1b[2Jc\rd\ne\u2028f\u202eg\x9bh\x00i\x7f"


@pytest.mark.parametrize(
    "text, shown",
    [("plain ascii", "plain ascii"), ("Ünïcødé ✓ 机器人", "Ünïcødé ✓ 机器人"),
     ("tab\there", "tab\\there"), ("\x1b[31mred", "\\x1b[31mred"),
     ("bell\x07", "bell\\x07"), ("line\nbreak", "line\\nbreak"), ("cr\r", "cr\\r"),
     ("c1\x9b2J", "c1\\x9b2J"), ("del\x7f", "del\\x7f"), ("nul\x00", "nul\\x00"),
     ("ls\u2028ps\u2029", "ls\\u2028ps\\u2029"), ("bidi\u202eevil", "bidi\\u202eevil"),
     ("iso\u2066x\u2069", "iso\\u2066x\\u2069"), ("surrogate\udcff", "surrogate\\udcff"),
     ("nbsp\u00a0zw\u200d", "nbsp\u00a0zw\u200d")],
)  # fmt: skip
def test_printable(text, shown):
    assert printable(text) == shown
    assert printable(shown) == shown  # idempotent on its own output


def test_printable_leaves_no_unsafe_character():
    every = "".join(chr(c) for c in range(0x3000)) + "\udc80\U0001f916"
    safe = printable(every)
    assert len(safe.splitlines()) == 1
    for ch in safe:
        assert (
            unicodedata.category(ch) not in ("Cc", "Cs", "Zl", "Zp") and ch not in _terminal._BIDI
        )


def test_echo_never_fails_on_an_encoding():
    raw = io.BytesIO()
    stream = io.TextIOWrapper(raw, encoding="ascii")
    echo("café \x1b 机器人", stream=stream)
    assert raw.getvalue() == b"caf\\xe9 \\x1b \\u673a\\u5668\\u4eba\n"


def _control_free(text: str) -> bool:
    return all(unicodedata.category(ch) != "Cc" or ch == "\n" for ch in text)


def test_a_scenario_name_is_escaped(tmp_path, scenario_file, cli):
    name = json.dumps(NASTY)  # a TOML basic string with the escapes
    path = scenario_file(f"name = {name}\nt_final = 0.05\n[outputs]\nformats = ['csv']\n")
    for argv in (["validate", path], ["simulate", path, "--out", tmp_path / "out"]):
        run = cli(*argv)
        assert run.rc == 0, run.err
        assert _control_free(run.out) and run.err == ""
        assert len(run.out.splitlines()) == 1
        assert printable(NASTY) in run.out


def test_paths_and_arguments_are_escaped(tmp_path, cli, assert_bad_input):
    path = tmp_path / "evil\x1b]0;x\x07.toml"
    run = cli("validate", path)
    line = assert_bad_input(run, file=None, field=None, folder=tmp_path, keep=[])
    assert _control_free(run.err) and printable(str(path)) in line and "no such file" in line
    run = cli("simulate", "a.toml", "--bogus\x1b[2J")
    assert _control_free(run.err) and "--bogus\\x1b[2J" in run.err and run.rc == 2
    run = cli("check-gains", "--k1", "\x1b[2J")
    assert _control_free(run.err) and run.rc == 2


def test_a_message_from_a_file_is_escaped(tmp_path, scenario_file, cli, assert_bad_input):
    """A key with control characters reaches the error message: escaped, one line."""
    path = scenario_file('"k\\u001b[2J\\nx" = 1\n')
    run = cli("validate", path)
    line = assert_bad_input(run, file=path, field=None, folder=tmp_path, keep=[path.name])
    assert "k\\x1b[2J\\nx" in line and _control_free(run.err)


def test_undecodable_bytes_of_a_file_name_are_escaped(tmp_path):
    """A real stderr (strict about lone surrogates on stdout): the name is shown escaped."""
    proc = subprocess.run(
        [sys.executable, "-m", "spacerobot.cli", "validate", os.fsencode(tmp_path) + b"/\xff.toml"],
        capture_output=True, timeout=120, check=False,
    )  # fmt: skip
    assert proc.returncode == 2 and proc.stdout == b""
    err = proc.stderr.decode("utf-8")
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert "\\udcff.toml: no such file" in err


def test_every_print_site_goes_through_echo():
    """``cli.py`` prints only through :func:`echo` (and argparse's own output, escaped in its
    error method; help and version are the program's own text)."""
    tree = ast.parse(Path(cli.__file__).read_text(encoding="utf-8"))
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    prints = [n.lineno for n in calls if isinstance(n.func, ast.Name) and n.func.id == "print"]
    writes = [
        n for n in calls
        if isinstance(n.func, ast.Attribute) and n.func.attr == "write"
        and ast.unparse(n.func.value) in ("sys.stdout", "sys.stderr")
    ]  # fmt: skip
    assert prints == []
    assert [ast.unparse(n) for n in writes] == ["sys.stderr.write('spacerobot: interrupted\\n')"]


# -------------------------------------------------------------------------------- start-up

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HEAVY = ("numpy", "numba", "pydantic", "pandas", "scipy", "matplotlib", "pyarrow")


@pytest.mark.parametrize("module", ["cli", "_terminal", "_errors"])
def test_cli_imports_nothing_heavy_at_module_level(module):
    """Module-level imports of the CLI and its helpers: the standard library and light
    spacerobot modules only (numpy, numba, pydantic, pandas are imported inside the commands)."""
    import spacerobot

    path = Path(spacerobot.__file__).parent / f"{module}.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    imported = []
    for node in tree.body:
        if isinstance(node, ast.Import):
            imported += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module != "__future__":
            imported.append(node.module or "")
    light = {"spacerobot", "spacerobot._terminal", "spacerobot._errors"}
    for name in imported:
        assert name in light or name.split(".")[0] in sys.stdlib_module_names, name


_PROBE = textwrap.dedent(
    """
    import json, sys
    heavy = {heavy!r}
    import spacerobot
    before = sorted(m for m in heavy if m in sys.modules)
    from spacerobot.cli import main
    try:
        main({argv!r})
    except SystemExit:
        pass
    after = sorted(m for m in heavy if m in sys.modules)
    sys.stderr.write(json.dumps({{"before": before, "after": after}}))
    """
)


@pytest.mark.parametrize("argv", [["--version"], ["--help"], []])
def test_version_and_help_import_nothing_heavy(argv):
    code = _PROBE.format(heavy=HEAVY, argv=argv)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)  # fmt: skip
    seen = json.loads(proc.stderr)
    assert seen["after"] == seen["before"]  # nothing heavy beyond what `import spacerobot` did
    assert seen["before"] == [] and seen["after"] == []


@pytest.mark.parametrize(
    "argv",
    [["list"], ["schema"], ["validate", str(EXAMPLES / "paper_C1.toml")],
     ["validate", str(EXAMPLES / "spatial_sat7.toml")]],
    ids=["list", "schema", "validate-planar", "validate-spatial"],
)  # fmt: skip
def test_light_commands_compile_nothing(argv):
    """Issue 10: ``list``, ``schema`` and ``validate`` (both kinds) import neither numba nor a
    compiled kernel (numpy and pydantic they need)."""
    compiled = ("numba", "spacerobot.planar._kernels", "spacerobot.spatial._kernels", "scipy")
    code = _PROBE.format(heavy=compiled, argv=argv)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)  # fmt: skip
    seen = json.loads(proc.stderr.splitlines()[-1])
    assert seen["after"] == [], seen


# --------------------------------------------------------------------------------- Ctrl-C

# The child imports the CLI, says so, then runs it as the console script does (main() reads
# sys.argv); the test interrupts it at a range of moments after that.
_CHILD = (
    "import os, sys\nfrom spacerobot.cli import main\nos.write(1, b'ready\\n')\nsys.exit(main())\n"
)
DELAYS = (0.0, 0.02, 0.1, 0.25, 0.4, 0.55, 0.7, 0.85, 1.0, 1.2, 1.5, 2.0)


@pytest.mark.slow
def test_ctrl_c_at_any_moment_is_one_line(tmp_path):
    """SIGINT after each delay, while ``simulate`` imports its modules, loads the kernels,
    simulates 3 s and writes: exit 130 with one line (or 0 if it had finished), no traceback,
    and the results folder either complete or absent, with no temporary beside it."""
    scenario = tmp_path / "s.toml"
    scenario.write_text("name = 'long'\nt_final = 3.0\n[outputs]\nformats = ['csv']\n")
    outcomes = []
    for i, delay in enumerate(DELAYS):
        out = tmp_path / f"out{i}"
        proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD, "simulate", str(scenario), "--out", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        )  # fmt: skip
        try:
            assert proc.stdout is not None and proc.stdout.readline() == b"ready\n"
            time.sleep(delay)
            proc.send_signal(signal.SIGINT)
            stdout, stderr = proc.communicate(timeout=120)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        err = stderr.decode()
        assert "Traceback" not in err and "KeyboardInterrupt" not in err, (delay, err)
        assert proc.returncode in (0, 130), (delay, proc.returncode, err)
        if proc.returncode == 130:
            assert err == "spacerobot: interrupted\n", (delay, err)
        else:
            assert err == "" and stdout.decode().startswith("long: success")
        if out.exists():
            assert names(out) == RESULTS, delay
        outcomes.append(proc.returncode)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert 130 in outcomes  # the run is long enough to be interrupted


def test_ctrl_c_in_a_command_is_exit_130(cli, monkeypatch, capsys):
    """In-process: a KeyboardInterrupt raised anywhere in a command (here, while it imports)."""
    import builtins

    real = builtins.__import__

    def interrupted(name, *args, **kwargs):
        if name == "spacerobot.config" or name.startswith("spacerobot.outputs"):
            raise KeyboardInterrupt
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", interrupted)
    for argv in (["validate", "x.toml"], ["schema"]):
        run = cli(*argv)
        assert run.rc == 130 and run.err == "spacerobot: interrupted\n" and run.out == ""


def test_an_interrupt_wrapped_by_compiled_code_is_exit_130(
    tmp_path, scenario_file, cli, monkeypatch
):
    """numba's dispatcher, interrupted while it loads a kernel, raises ``SystemError: ...
    returned a result with an exception set`` from the KeyboardInterrupt (seen with the test
    above); that is an interrupt too. Any other error stays an error."""
    import spacerobot.simulation.runner as closed_loop

    def wrapped(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("CPUDispatcher(run) returned a result with an exception set") from exc

    path = scenario_file(SCENARIO)
    monkeypatch.setattr(closed_loop, "simulate", wrapped)
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert (run.rc, run.out, run.err) == (130, "", "spacerobot: interrupted\n")
    monkeypatch.setattr(closed_loop, "simulate", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        cli("simulate", path, "--out", tmp_path / "out")
    assert names(tmp_path) == [path.name]


def test_an_interrupt_swallowed_by_compiled_code_is_exit_130(
    tmp_path, scenario_file, cli, monkeypatch
):
    """numpy, interrupted while its C extension imports ``datetime``, loses the
    KeyboardInterrupt and raises ``ImportError: PyCapsule_Import could not import module
    "datetime"`` with nothing chained (seen by CI in the subprocess test above): an error after
    a real Ctrl-C (SIGINT to this process) is the interruption. Without one, it stays an error,
    and the caller's SIGINT handler is back after each call."""
    import signal

    import spacerobot.simulation.runner as closed_loop

    def swallowed(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        except KeyboardInterrupt:
            pass
        raise ImportError('PyCapsule_Import could not import module "datetime"')

    before = signal.getsignal(signal.SIGINT)
    path = scenario_file(SCENARIO)
    monkeypatch.setattr(closed_loop, "simulate", swallowed)
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert (run.rc, run.out, run.err) == (130, "", "spacerobot: interrupted\n")
    assert signal.getsignal(signal.SIGINT) is before

    def broken(*args, **kwargs):
        raise ImportError("a real import error")

    monkeypatch.setattr(closed_loop, "simulate", broken)
    with pytest.raises(ImportError, match="a real import error"):
        cli("simulate", path, "--out", tmp_path / "out")
    assert signal.getsignal(signal.SIGINT) is before
    assert names(tmp_path) == [path.name]


def test_an_interrupt_inside_a_c_callback_is_exit_130(tmp_path, scenario_file, cli, monkeypatch):
    """Ctrl-C while a C callback runs (llvmlite's object-cache hook, as numba loads a kernel,
    seen under load): the KeyboardInterrupt cannot leave the callback, and Python would print
    "Exception ignored ..." with a traceback and carry on. It is raised again after the
    callback: exit 130, one line; the caller's unraisable hook is back after the call."""
    import ctypes
    import signal
    import sys

    import spacerobot.simulation.runner as closed_loop

    def in_callback():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)

    callback = ctypes.CFUNCTYPE(None)(in_callback)

    def interrupted_in_c(*args, **kwargs):
        callback()
        time.sleep(5)
        raise AssertionError("the interrupt was lost")

    before = sys.unraisablehook
    monkeypatch.setattr(closed_loop, "simulate", interrupted_in_c)
    run = cli("simulate", scenario_file(SCENARIO), "--out", tmp_path / "out")
    assert (run.rc, run.out, run.err) == (130, "", "spacerobot: interrupted\n")
    assert sys.unraisablehook is before


def test_an_interrupt_lost_in_a_command_that_then_returns_is_exit_130(cli, monkeypatch):
    """A Ctrl-C whose KeyboardInterrupt is lost (raised in a ``__del__``, as in a C callback)
    in a command that returns at once: exit 130, not 0, and nothing reaches the caller after
    main() has returned (the re-sending timer is cancelled)."""
    import signal

    import spacerobot.cli as cli_module

    class Dropped:
        def __del__(self):  # the handler runs here: its KeyboardInterrupt is unraisable
            signal.getsignal(signal.SIGINT)(signal.SIGINT, None)

    def listing(args):
        Dropped()
        return 0

    monkeypatch.setattr(cli_module, "_list", listing)
    run = cli("list")
    assert (run.rc, run.out, run.err) == (130, "", "spacerobot: interrupted\n")
    time.sleep(0.1)  # a stray re-sent SIGINT would raise KeyboardInterrupt here
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_the_compiling_child_imports_nothing_from_the_current_folder(tmp_path, monkeypatch):
    """``python -P``: a ``numba.py`` in the folder where the user runs the job is not imported
    by the child that compiles the lockstep kernels (it would run the user's code)."""
    from spacerobot.simulation import background

    (tmp_path / "numba.py").write_text(
        "import pathlib\npathlib.Path('imported-by-the-child').write_text('x')\n"
    )
    monkeypatch.chdir(tmp_path)
    with background.in_background("planar", [["baseline"]]) as kernels:
        assert kernels.wait(300.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["numba.py"]
