"""The results folder's tables are written without pandas (a lighter output path, issue 19),
and read back as pandas would have written them: the CSV byte for byte, the Parquet file as
the same table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from spacerobot import outputs


def _columns() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(5)
    odd = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1e-300, 5e-324, 1.7976931348623157e308,
                    0.1, 1 / 3, -2.5e-8, 123456789.123])  # fmt: skip
    return {
        "t": np.arange(odd.size) * 0.01,
        "q_0": odd,
        "q_1": rng.normal(size=odd.size),
        "tau_applied_0": rng.normal(size=odd.size) * 1e5,
    }


def test_the_csv_is_what_pandas_writes(tmp_path) -> None:
    cols = _columns()
    outputs.write_csv(tmp_path / "ours.csv", cols)
    pd.DataFrame(cols).to_csv(tmp_path / "pandas.csv", index=False)
    assert (tmp_path / "ours.csv").read_bytes() == (tmp_path / "pandas.csv").read_bytes()


def test_the_parquet_file_is_the_same_table(tmp_path) -> None:
    cols = _columns()
    outputs.write_parquet(tmp_path / "ours.parquet", cols)
    back = pd.read_parquet(tmp_path / "ours.parquet")
    pd.testing.assert_frame_equal(back, pd.DataFrame(cols), check_exact=True)
