"""Bootstrap estimates against known cases: asymptotic interval widths, coverage, edge cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from spacerobot.analysis.bootstrap import bootstrap_estimate, paired_quantity, seed_of


def test_median_interval_matches_the_asymptotic_width() -> None:
    """Normal sample, n = 400: the median's 95 % half-width is 1.96 sqrt(pi/2) sigma / sqrt(n)."""
    x = np.random.default_rng(1).normal(3.0, 2.0, 400)
    e = bootstrap_estimate(x, seed=5)
    half = 1.96 * math.sqrt(math.pi / 2) * 2.0 / math.sqrt(400)  # 0.2456
    assert e.value == np.median(x) and e.n == 400 and e.n_dropped == 0
    assert e.low < e.value < e.high
    assert (e.high - e.low) / 2 == pytest.approx(half, rel=0.25)


def test_mean_interval_matches_the_t_interval() -> None:
    """For the mean of a normal sample (n = 200) the percentile interval is the t interval."""
    x = np.random.default_rng(2).normal(-1.0, 0.5, 200)
    e = bootstrap_estimate(x, statistic="mean", seed=3)
    lo, hi = stats.t.interval(0.95, 199, loc=x.mean(), scale=stats.sem(x))
    assert e.low == pytest.approx(lo, abs=0.01) and e.high == pytest.approx(hi, abs=0.01)


def test_coverage_of_the_median_interval() -> None:
    """300 exponential samples of 40: the interval covers the true median ln 2 about 95 % of
    the time (binomial sd 1.3 %; the band allows the percentile method's slight undercoverage)."""
    rng = np.random.default_rng(7)
    hits = 0
    for k in range(300):
        e = bootstrap_estimate(rng.exponential(1.0, 40), n_resamples=1999, seed=k)
        hits += e.low <= math.log(2) <= e.high
    assert 0.90 <= hits / 300 <= 0.99


def test_p90_is_an_order_statistic() -> None:
    x = np.arange(1.0, 11.0)  # 1..10
    e = bootstrap_estimate(x, statistic="p90", seed=0)
    assert e.value == 9.0 and e.low <= 9.0 <= e.high and e.high <= 10.0


def test_seeded_and_degenerate_cases() -> None:
    x = np.random.default_rng(0).normal(size=30)
    assert bootstrap_estimate(x, seed=4) == bootstrap_estimate(x, seed=4)
    mean = lambda seed: bootstrap_estimate(x, statistic="mean", seed=seed).ci95
    assert mean(4) != mean(5)  # (the median's end points are sample values: often equal)
    one = bootstrap_estimate([2.5])
    assert (one.value, one.low, one.high, one.n) == (2.5, 2.5, 2.5, 1)
    same = bootstrap_estimate([1.0, 1.0, 1.0])
    assert same.ci95 == (1.0, 1.0)
    gaps = bootstrap_estimate([1.0, np.nan, 3.0, np.inf, 2.0], seed=1)
    assert gaps.n == 3 and gaps.n_dropped == 2 and gaps.value == 2.0
    empty = bootstrap_estimate([np.nan])
    assert empty.n == 0 and math.isnan(empty.value) and math.isnan(empty.low)
    assert seed_of("a.b") == seed_of("a.b") != seed_of("a.c")


def test_paired_quantities() -> None:
    x, ref = np.array([2.0, 3.0, 1.0]), np.array([1.0, 0.0, 4.0])
    assert paired_quantity(x).tolist() == [2.0, 3.0, 1.0]
    assert paired_quantity(x, ref, "difference").tolist() == [1.0, 3.0, -3.0]
    r = paired_quantity(x, ref, "ratio")
    assert r[0] == 2.0 and math.isnan(r[1]) and r[2] == 0.25
    assert paired_quantity(x, ref, "relative_change")[2] == -0.75
    with pytest.raises(ValueError, match="quantity"):
        paired_quantity(x, ref, "log")
    with pytest.raises(ValueError, match="reference"):
        paired_quantity(x, None, "ratio")
    with pytest.raises(ValueError, match="ref"):
        paired_quantity(x, ref[:2], "ratio")
    with pytest.raises(ValueError, match="statistic"):
        bootstrap_estimate(x, statistic="mode")


@pytest.mark.parametrize("statistic", ["median", "p90", "mean"])
@pytest.mark.parametrize("n", [1, 2, 7, 30, 100])
def test_resampled_statistics_equal_the_direct_computation(statistic: str, n: int) -> None:
    """The count-based statistic of each resample is the statistic of x[idx], resample by
    resample (same generator, same indices), ties included."""
    from spacerobot.analysis.bootstrap import STATISTICS, resampled_statistics

    rng = np.random.default_rng(n)
    x = np.round(rng.normal(size=n), 1)  # rounding makes ties
    fast = resampled_statistics(x, statistic, 500, np.random.default_rng(9))
    idx = np.random.default_rng(9).integers(0, n, size=(500, n))
    direct = STATISTICS[statistic](x[idx], axis=1)
    assert np.array_equal(fast, direct) if statistic != "mean" else np.allclose(fast, direct)


def test_interval_is_the_percentile_of_the_resampled_statistics() -> None:
    from spacerobot.analysis.bootstrap import resampled_statistics

    x = np.random.default_rng(3).exponential(size=60)
    e = bootstrap_estimate(x, n_resamples=10_000, seed=11)
    stats_b = resampled_statistics(x, "median", 10_000, np.random.default_rng(11))
    assert (e.low, e.high) == tuple(np.percentile(stats_b, [2.5, 97.5]))
    # and the same interval as scipy's percentile bootstrap, to its resampling noise
    ref = stats.bootstrap((x,), np.median, n_resamples=10_000, method="percentile",
                          rng=np.random.default_rng(1)).confidence_interval  # fmt: skip
    assert e.low == pytest.approx(ref.low, abs=0.05) and e.high == pytest.approx(ref.high, abs=0.05)
