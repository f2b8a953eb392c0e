"""The line said before a first run compiles (issue 19: the first spatial run was silent for
87 s): each engine names the kernel a scenario needs, once numba's cache lacks it, and the CLI
prints it on stderr when that is a terminal (a log or a pipe gets no extra line); nothing is
said when the cache holds the kernel."""

from __future__ import annotations

import importlib
import sys

import pytest

import spacerobot as sr
from spacerobot.cli import main
from spacerobot.engines import engine_for
from spacerobot.simulation import _shared


def test_cached_tells_a_compiled_kernel_from_a_new_one(tmp_path, monkeypatch) -> None:
    (tmp_path / "kernel_for_the_notice.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("kernel_for_the_notice")
    try:
        assert not _shared.cached(module.twice)
        assert module.twice(2.0) == 4.0
        assert _shared.cached(module.twice)
    finally:
        sys.modules.pop("kernel_for_the_notice", None)


@pytest.mark.parametrize(
    "scenario, words",
    [
        (lambda: sr.paper_scenario("C1", t_final=0.1), "the planar engine's closed loop"),
        (
            lambda: sr.circle_scenario("satellite_7dof", t_final=0.1),
            "the spatial engine's closed loop",
        ),
        (
            lambda: __import__("dataclasses").replace(
                sr.paper_scenario("C1", t_final=0.1), sampling=sr.Sampling(period=0.01)
            ),
            "the planar engine's sampled-data loop",
        ),
        (
            lambda: __import__("dataclasses").replace(
                sr.paper_scenario("C1", t_final=0.1),
                controller=sr.PythonController(lambda m: [0.0, 0.0]),
            ),
            "the planar engine's plant for Python controllers",
        ),
    ],
    ids=["planar", "spatial", "sampled", "python"],
)
def test_the_notice_names_the_kernel_where_the_cache_lacks_it(scenario, words, monkeypatch):
    s = scenario()
    engine = engine_for(s)
    monkeypatch.setattr(_shared, "cached", lambda kernel: False)
    notice = engine.compile_notice(s)
    assert notice is not None and notice.startswith(f"compiling {words} (once for this machine")
    assert "about" in notice and "numba's cache" in notice
    monkeypatch.undo()
    sr.simulate(s)  # now it is compiled: nothing to say
    assert engine.compile_notice(s) is None


@pytest.mark.parametrize("terminal", [True, False])
def test_the_cli_says_it_before_a_cold_run_at_a_terminal(tmp_path, capsys, monkeypatch, terminal):
    monkeypatch.setattr(_shared, "cached", lambda kernel: False)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: terminal)
    scenario = tmp_path / "c1.toml"
    scenario.write_text('name = "C1"\nt_final = 0.1\n')
    assert main(["simulate", str(scenario), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    if terminal:
        assert err.startswith("spacerobot simulate: compiling the planar engine's closed loop")
        assert len(err.splitlines()) == 1
    else:
        assert err == ""
