"""Estimates with 95 % confidence intervals: the percentile bootstrap of a sample statistic.

The studies and the reproduction compare settings on common random numbers: draw j of every
setting simulates the same plant (and the same noise), so the comparison is *paired*: the
per-draw quantity (a difference, a ratio or a relative change of one metric between two
settings) is formed first, and its statistic (the median, by default) is estimated with a
seeded percentile bootstrap (:func:`bootstrap_estimate`).

Glossary
--------
x, ref   : one metric per draw in the compared setting and in the reference setting, shape (n,).
quantity : "value" (x), "difference" (x - ref), "ratio" (x / ref), "relative_change" (x / ref - 1).
Estimate : the statistic of the paired quantity, its 95 % interval [low, high] and n.

Draws whose quantity is not finite (a failed run, a metric the run never reached, a division by
zero) are left out and counted in ``n_dropped``.

References
----------
Efron & Tibshirani (1993), An Introduction to the Bootstrap, ch. 13 (percentile intervals).
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown

__all__ = [
    "QUANTITIES",
    "STATISTICS",
    "Estimate",
    "bootstrap_estimate",
    "paired_quantity",
    "resampled_statistics",
    "seed_of",
]

Array = NDArray[np.float64]

#: The paired quantities a comparison can form.
QUANTITIES = ("value", "difference", "ratio", "relative_change")


def _median(x: Array, axis: int = -1) -> Array:
    return np.asarray(np.median(x, axis=axis))


def _p90(x: Array, axis: int = -1) -> Array:
    # an order statistic (no interpolation): the value at or below which 90 % of the draws lie
    return np.asarray(np.quantile(x, 0.9, axis=axis, method="inverted_cdf"))


def _mean(x: Array, axis: int = -1) -> Array:
    return np.asarray(np.mean(x, axis=axis))


#: Statistics by name: a function of (sample, axis).
STATISTICS: dict[str, Callable[..., Array]] = {"median": _median, "p90": _p90, "mean": _mean}


@dataclasses.dataclass(frozen=True)
class Estimate:
    """A statistic of a sample with its bootstrap confidence interval.

    Attributes
    ----------
    value : float
        The statistic of the sample (NaN when no draw is left).
    low, high : float
        The confidence interval; equal to ``value`` when n = 1 or every draw is equal.
    n : int
        Draws used.
    statistic : str
        A key of ``STATISTICS``.
    confidence : float
        Confidence level of [low, high] (0.95).
    n_dropped : int
        Draws left out because their quantity was not finite.
    """

    value: float
    low: float
    high: float
    n: int
    statistic: str = "median"
    confidence: float = 0.95
    n_dropped: int = 0

    @property
    def ci95(self) -> tuple[float, float]:
        """``(low, high)``."""
        return (self.low, self.high)

    def to_dict(self) -> dict[str, Any]:
        """``estimate``, ``ci95`` ([low, high]), ``n``, ``n_dropped``, ``statistic``."""
        return {
            "estimate": self.value,
            "ci95": [self.low, self.high],
            "n": self.n,
            "n_dropped": self.n_dropped,
            "statistic": self.statistic,
        }


def seed_of(label: str, root: int = 2015) -> int:
    """A fixed bootstrap seed for a label (CRC-32 of the label, offset by ``root``)."""
    return (root * 1_000_003 + zlib.crc32(label.encode())) % 2**32


def paired_quantity(x: ArrayLike, ref: ArrayLike | None = None, quantity: str = "value") -> Array:
    """The per-draw quantity of a paired comparison.

    Parameters
    ----------
    x : array_like, shape (n,)
        The metric per draw in the compared setting.
    ref : array_like, shape (n,), optional
        The metric per draw in the reference setting (same draws, same order); needed by every
        quantity but "value".
    quantity : {"value", "difference", "ratio", "relative_change"}

    Returns
    -------
    ndarray, shape (n,)
        NaN where the quantity is undefined (a missing value, a zero reference of a ratio).

    Raises
    ------
    ValueError
        For an unknown quantity, a missing reference or mismatched lengths.
    """
    a = np.asarray(x, dtype=np.float64).ravel()
    if quantity == "value":
        return a
    if quantity not in QUANTITIES:
        raise ValueError(
            f"quantity: unknown {shown(quantity)}; choose one of {', '.join(QUANTITIES)}"
        )
    if ref is None:
        raise ValueError(f"quantity {shown(quantity)} needs the reference values")
    b = np.asarray(ref, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"ref: expected {a.size} values (one per draw), got {b.size}")
    if quantity == "difference":
        return a - b
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(b != 0.0, a / np.where(b != 0.0, b, 1.0), np.nan)
    return r - 1.0 if quantity == "relative_change" else r


def bootstrap_estimate(
    sample: ArrayLike,
    *,
    statistic: str = "median",
    confidence: float = 0.95,
    n_resamples: int = 9999,
    seed: int = 0,
) -> Estimate:
    """The statistic of a sample and its percentile-bootstrap confidence interval.

    Parameters
    ----------
    sample : array_like, shape (n,)
        One value per draw; non-finite values are left out (``n_dropped``).
    statistic : {"median", "p90", "mean"}
        "p90" is the empirical 90 % quantile (an order statistic).
    confidence : float
        Confidence level, in (0, 1).
    n_resamples : int
        Bootstrap resamples.
    seed : int
        Seed of the resampling (``numpy.random.default_rng``): the same seed, the same interval.

    Returns
    -------
    Estimate
        With n = 1, or every draw equal, the interval is the value itself (nothing to resample);
        with no draw left, every number is NaN.

    References
    ----------
    Efron & Tibshirani (1993), ch. 13; the same interval as ``scipy.stats.bootstrap``
    (method "percentile"), from :func:`resampled_statistics`.
    """
    if statistic not in STATISTICS:
        raise ValueError(
            f"statistic: unknown {shown(statistic)}; choose one of {', '.join(STATISTICS)}"
        )
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence: must lie in (0, 1), got {confidence}")
    x = np.asarray(sample, dtype=np.float64).ravel()
    finite = x[np.isfinite(x)]
    dropped = int(x.size - finite.size)
    make = lambda v, lo, hi: Estimate(v, lo, hi, int(finite.size), statistic, confidence, dropped)
    if finite.size == 0:
        return make(math.nan, math.nan, math.nan)
    value = float(STATISTICS[statistic](finite))
    if finite.size == 1 or np.all(finite == finite[0]):
        return make(value, value, value)
    stats = resampled_statistics(finite, statistic, n_resamples, np.random.default_rng(seed))
    alpha = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(stats, [alpha, 100.0 - alpha])
    return make(value, float(low), float(high))


def _order_statistic_ranks(n: int, statistic: str) -> tuple[int, ...]:
    """The 1-based ranks whose mean is the statistic of n sorted values (median, p90)."""
    if statistic == "median":
        return ((n + 1) // 2,) if n % 2 else (n // 2, n // 2 + 1)
    return (max(1, math.ceil(0.9 * n - 1e-9)),)  # numpy's "inverted_cdf" 90 % quantile


def resampled_statistics(
    sample: ArrayLike, statistic: str, n_resamples: int, rng: np.random.Generator
) -> Array:
    """The statistic of ``n_resamples`` resamples (with replacement) of a finite sample.

    Resample b draws ``rng.integers(0, n, n)`` as its indices, in order. An order statistic
    (the median, the 90 % quantile) is read from the sorted ranks of the drawn values (small
    integers, sorted by radix), the values' own order giving it.

    Parameters
    ----------
    sample : array_like, shape (n,)
        Finite values.
    statistic : {"median", "p90", "mean"}
    n_resamples : int
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (n_resamples,)
        Equal, resample by resample, to ``STATISTICS[statistic](x[idx])``.
    """
    x = np.asarray(sample, dtype=np.float64).ravel()
    n = x.size
    idx = rng.integers(0, n, size=(n_resamples, n))
    if statistic == "mean":
        return np.asarray(np.mean(x[idx], axis=1))
    order = np.argsort(x, kind="stable")
    xs = x[order]
    rank = np.empty(n, dtype=np.uint16 if n < 2**16 else np.int64)
    rank[order] = np.arange(n)
    ranks = np.sort(rank[idx], axis=1, kind="stable")  # radix sort for 16-bit integers
    picks = [xs[ranks[:, k - 1]] for k in _order_statistic_ranks(n, statistic)]
    return np.asarray(np.mean(picks, axis=0))
