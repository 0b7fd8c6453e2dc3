"""Batch report statistics: Wilson intervals, McNemar's test, seeded cluster bootstraps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dnfsim.batch import stats


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (1, 1), (37, 120), (500, 540)])
def test_wilson_interval_closed_form(k, n):
    z = 1.959963984540054  # the 97.5 % normal quantile
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    lo, hi = stats.wilson(k, n)
    assert lo == pytest.approx(centre - half, abs=1e-12)
    assert hi == pytest.approx(centre + half, abs=1e-12)


def test_wilson_of_no_runs_is_undefined():
    assert all(math.isnan(x) for x in stats.wilson(0, 0))


def test_mcnemar_exact_p_value_on_a_known_table():
    # 1 vs 6 discordant pairs: p = 2 * P(X <= 1), X ~ Bin(7, 1/2) = 2 * (1 + 7) / 128
    test = stats.mcnemar(1, 6)
    assert test.method == "exact"
    assert test.p_value == pytest.approx(16 / 128, abs=1e-12)
    assert stats.mcnemar(6, 1).p_value == pytest.approx(test.p_value, abs=1e-12)
    assert stats.mcnemar(0, 0).p_value == 1.0
    assert stats.mcnemar(3, 3).p_value == pytest.approx(1.0)


def test_mcnemar_chi_squared_for_many_discordant_pairs():
    test = stats.mcnemar(30, 10)  # (|30 - 10| - 1)^2 / 40 = 9.025, 1 dof
    assert test.method == "chi2"
    assert test.statistic == pytest.approx(9.025)
    assert test.p_value == pytest.approx(math.erfc(math.sqrt(9.025 / 2)), rel=1e-9)


def test_bootstrap_is_deterministic_and_seeded():
    rng = np.random.default_rng(0)
    x = rng.lognormal(size=40)
    clusters = np.arange(40)
    one = stats.quantile_ci(x, clusters, 0.5, 7, "miss")
    assert stats.quantile_ci(x, clusters, 0.5, 7, "miss") == one
    assert one.value == pytest.approx(float(np.median(x)))
    assert one.low < one.value < one.high
    other = stats.quantile_ci(x, clusters, 0.5, 8, "miss")
    assert (other.low, other.high) != (one.low, one.high)
    assert stats.quantile_ci(x, clusters, 0.5, 7, "time") != one


def test_cluster_bootstrap_resamples_whole_clusters():
    # ten identical copies of each value in its own cluster: the same median and interval
    # as the values once (a case bootstrap would shrink the interval by about sqrt(10))
    rng = np.random.default_rng(1)
    x = rng.normal(size=15)
    once = stats.quantile_ci(x, range(15), 0.5, 3, "q")
    copies = stats.quantile_ci(np.repeat(x, 10), np.repeat(np.arange(15), 10), 0.5, 3, "q")
    assert (copies.value, copies.low, copies.high) == pytest.approx((once.value, once.low,
                                                                      once.high))  # fmt: skip
    assert copies.n == 150 and copies.clusters == 15
    naive = stats.quantile_ci(np.repeat(x, 10), range(150), 0.5, 3, "q")
    assert naive.high - naive.low < 0.6 * (once.high - once.low)


def test_paired_difference_and_rate_difference():
    a = np.linspace(0.0, 1.0, 12)
    d = stats.paired_difference(a, a + 2.0, range(12), 1, "d")
    assert (d.value, d.low, d.high) == pytest.approx((2.0, 2.0, 2.0))
    missing = stats.paired_difference(
        [1.0, None, 3.0, 4.0], [2.0, 5.0, None, 6.0], range(4), 1, "m"
    )
    assert missing.n == 2 and missing.value == pytest.approx(1.5) and math.isnan(missing.low)
    r = stats.rate_difference([True] * 10 + [False] * 10, [True] * 20, range(20), 1, "r")
    assert r.value == pytest.approx(0.5) and 0.2 < r.low <= 0.5 <= r.high < 0.8
