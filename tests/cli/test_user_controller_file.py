"""A user's controller file that fails in the middle of a run, through the command line.

Issue 16: a controller file that raises on its 100th call gives exit 1, ``summary.json`` with
status ``controller_error`` and the user's line, and no traceback from spacerobot. The run is
a child process, so stderr is the real interpreter's.
"""

from __future__ import annotations

import json
import textwrap

CONTROLLER = textwrap.dedent(
    """\
    import numpy as np


    class Buggy:
        def __init__(self):
            self.calls = 0

        def reset(self, scenario):
            self.calls = 0

        def step(self, m):
            self.calls += 1
            if self.calls == 100:
                raise ValueError("gain table ran out")
            return np.zeros(2)
    """
)


def test_a_controller_raising_on_its_100th_call_exits_1_with_its_line(
    tmp_path, scenario_file, cli_subprocess
):
    (tmp_path / "buggy.py").write_text(CONTROLLER, encoding="utf-8")
    path = scenario_file(
        """\
        t_final = 2.0
        [controller]
        type = "python"
        file = "buggy.py"
        object = "Buggy"
        [sampling]
        period = 0.01
        """
    )
    out = tmp_path / "out"
    run = cli_subprocess("simulate", path, "--out", out)
    assert run.rc == 1, (run.out, run.err)
    assert "Traceback" not in run.out + run.err
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["status"] == "controller_error"
    # the user's line: the error, the file and the line number of the raise
    line = 1 + CONTROLLER.splitlines().index('            raise ValueError("gain table ran out")')
    assert "ValueError: gain table ran out" in summary["message"]
    assert f"buggy.py, line {line}, in step" in summary["message"]
    assert "t = 0.990 s" in summary["message"]  # the 100th update of a 10-ms loop
    assert ": controller_error: " in run.out and f"buggy.py, line {line}" in run.out
