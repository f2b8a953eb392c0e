"""Time-series tables of the runs (one per case), written as Parquet and CSV.

Columns are named ``signal_component`` in SI units, e.g. ``q_theta0`` (rad), ``z1_x`` (m),
``tau_1`` (N m); ``z1_norm`` is |z1| (m). The basis ``theta`` and the individual weights are
left out (they are large); ``W1_fro`` and ``W2_fro`` are kept.

References
----------
Design notes (``docs/design.md``), section 2.8 (logging every 10 steps).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pacsv
from numpy.typing import NDArray

__all__ = ["timeseries_frame", "write_tables"]

Array = NDArray[np.float64]

_GENERALIZED = ("x0", "y0", "theta0")
_XY = ("x", "y")
_SKIP = ("theta", "W1", "W2")


def _names(key: str, width: int) -> list[str]:
    if key in ("q", "qd", "qdd"):
        labels = [*_GENERALIZED, *(f"q{i}" for i in range(1, width - 2))]
    elif key in ("x", "xdot", "xd", "xd_dot", "z1", "f1", "f1_hat", "s_hat"):
        labels = list(_XY[:width])
    else:
        labels = [str(i) for i in range(1, width + 1)]
    return [f"{key}_{lab}" for lab in labels]


def timeseries_frame(data: Mapping[str, Array]) -> pd.DataFrame:
    """One run's logged signals as a flat table, one row per logged sample.

    Parameters
    ----------
    data : mapping of str to ndarray
        ``SimulationResult.data``.

    Returns
    -------
    pandas.DataFrame
        Column ``t`` first, then every logged signal except the basis and the weight entries,
        plus ``z1_norm``.
    """
    cols: dict[str, Array] = {}
    for key, v in data.items():
        if key in _SKIP:
            continue
        if v.ndim == 1:
            cols[key] = v
        else:
            cols.update(zip(_names(key, v.shape[1]), v.T, strict=True))
    cols["z1_norm"] = np.linalg.norm(data["z1"], axis=1)
    return pd.DataFrame(cols)


def write_tables(folder: Path, case: str, data: Mapping[str, Array]) -> list[Path]:
    """Write ``case.parquet`` and ``case.csv`` into a folder.

    Parameters
    ----------
    folder : Path
    case : str
    data : mapping of str to ndarray

    Returns
    -------
    list of Path
    """
    df = timeseries_frame(data)
    pq, csv = folder / f"{case}.parquet", folder / f"{case}.csv"
    df.to_parquet(pq, index=False, engine="pyarrow")
    # pyarrow's CSV writer: the same table as DataFrame.to_csv (shortest round-trip floats),
    # about ten times faster
    table = pa.Table.from_pandas(df, preserve_index=False)
    with csv.open("wb") as fh:
        fh.write((",".join(df.columns) + "\n").encode())
        pacsv.write_csv(table, fh, pacsv.WriteOptions(include_header=False))
    return [pq, csv]
