"""A result leaves Python conveniently (issue 19): :meth:`SimulationResult.to_dataframe` is the
table that ``timeseries.parquet`` holds, and :meth:`SimulationResult.plot` is the figure that
``overview.png`` shows (the same code writes both); the torque panel names the joints.

Each is compared with what ``spacerobot simulate --plot`` writes, for a planar and a spatial
run: the table column by column and exactly, the figure pixel by pixel.
"""

from __future__ import annotations

import io
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import spacerobot as sr
from spacerobot.cli import main

FILES = {
    "planar": 'name = "c1"\nt_final = 0.3\n',
    "spatial": 'kind = "spatial"\nname = "sat7"\nt_final = 0.3\n',
}


@pytest.fixture(scope="module", params=list(FILES))
def written(request, tmp_path_factory):
    """(result, results folder) of one short run through the CLI with --plot."""
    folder = tmp_path_factory.mktemp(request.param)
    path = folder / "s.toml"
    path.write_text(FILES[request.param], encoding="utf-8")
    assert main(["simulate", str(path), "--out", str(folder / "out"), "--plot"]) == 0
    return sr.simulate(sr.load_scenario(path)), folder / "out"


def test_to_dataframe_is_the_timeseries_file(written):
    result, out = written
    frame = result.to_dataframe()
    assert isinstance(frame, pd.DataFrame) and len(frame) == result.t.size
    pd.testing.assert_frame_equal(frame, pd.read_parquet(out / "timeseries.parquet"),
                                  check_exact=True)  # fmt: skip
    assert "z1_0" in frame and "tau_1" in frame and "theta_0" not in frame


def test_plot_is_the_overview_figure(written):
    import matplotlib
    from matplotlib.figure import Figure
    from matplotlib.image import imread

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    result, out = written
    fig = result.plot()
    try:
        assert isinstance(fig, Figure) and len(fig.axes) == 4
        buffer = io.BytesIO()
        fig.savefig(buffer, dpi=120, format="png")
        buffer.seek(0)
        assert np.array_equal(imread(buffer), imread(out / "overview.png"))
    finally:
        plt.close(fig)


def test_the_torque_panel_names_the_joints(written):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    result, _ = written
    fig = result.plot()
    try:
        (ax,) = [a for a in fig.axes if a.get_title() == "joint torques"]
        legend = ax.get_legend()
        assert legend is not None
        labels = [t.get_text() for t in legend.get_texts()]
        robot = result.scenario.robot
        if result.scenario.kind == "planar":
            assert labels == [f"joint {j + 1}" for j in range(robot.n_joints)]
        else:
            assert labels == list(robot.coordinate_names)
    finally:
        plt.close(fig)


def test_the_result_imports_neither_pandas_nor_matplotlib():
    """The methods import them when called, not when the result class is imported."""
    code = (
        "import sys, spacerobot as sr; sr.SimulationResult; "
        "print([m for m in ('pandas', 'matplotlib') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
