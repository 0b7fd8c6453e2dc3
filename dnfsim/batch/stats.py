"""Statistics of a batch report: rates with Wilson intervals, McNemar's test for paired
designs, quantiles with bootstrap intervals, paired bootstrap differences.

Every interval is two-sided at 95 %. Bootstrap intervals are percentile intervals of
:data:`RESAMPLES` resamples (``scipy.stats.bootstrap``) drawn from a generator seeded by
the batch seed and the quantity's label (:func:`rng_for`), so a report is the same every
time it is built, whatever order its tables are built in.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 2000
EXACT_BELOW = 25
"""McNemar's test is exact (binomial) when fewer pairs than this are discordant."""


def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a rate ``k / n`` (``nan`` bounds when ``n == 0``)::

    (p + z^2 / 2n -+ z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)
    """
    if n == 0:
        return math.nan, math.nan
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


@dataclass(frozen=True)
class McNemar:
    """McNemar's test of paired successes: ``b`` pairs where only the first model
    succeeded, ``c`` where only the second did; ``method`` ``exact`` (two-sided binomial
    test of ``b`` in ``b + c`` at 1/2) or ``chi2`` (with continuity correction, 1 dof)."""

    b: int
    c: int
    method: str
    statistic: float
    p_value: float


def mcnemar(b: int, c: int) -> McNemar:
    """McNemar's test on the discordant pair counts (exact below :data:`EXACT_BELOW`)."""
    n = b + c
    if n == 0:
        return McNemar(b, c, "exact", 0.0, 1.0)
    if n < EXACT_BELOW:
        return McNemar(b, c, "exact", float(b), float(stats.binomtest(b, n, 0.5).pvalue))
    statistic = (abs(b - c) - 1.0) ** 2 / n
    return McNemar(b, c, "chi2", statistic, float(stats.chi2.sf(statistic, 1)))


def rng_for(seed: int | None, label: str) -> np.random.Generator:
    """The generator of one bootstrap: from the batch seed and the quantity's label."""
    return np.random.default_rng([seed or 0, zlib.crc32(label.encode())])


@dataclass(frozen=True)
class Estimate:
    """A statistic with its 95 % interval (``nan`` bounds when there are too few values)."""

    value: float
    low: float
    high: float
    n: int


def _finite(values) -> np.ndarray:
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    return arr[np.isfinite(arr)]


def quantile(values, q: float) -> float:
    """The ``q`` quantile (linear interpolation) of the finite values; ``nan`` if none."""
    arr = _finite(values)
    return float(np.quantile(arr, q)) if arr.size else math.nan


def quantile_ci(values, q: float, seed: int | None, label: str) -> Estimate:
    """The ``q`` quantile of the finite values with a percentile bootstrap interval."""
    arr = _finite(values)
    if arr.size == 0:
        return Estimate(math.nan, math.nan, math.nan, 0)
    value = float(np.quantile(arr, q))
    if arr.size < 3:
        return Estimate(value, math.nan, math.nan, int(arr.size))
    result = stats.bootstrap(
        (arr,),
        lambda x, axis: np.quantile(x, q, axis=axis),
        vectorized=True,
        n_resamples=RESAMPLES,
        confidence_level=CONFIDENCE,
        method="percentile",
        random_state=rng_for(seed, label),
    )
    ci = result.confidence_interval
    return Estimate(value, float(ci.low), float(ci.high), int(arr.size))


def paired_difference(a, b, seed: int | None, label: str, q: float = 0.5) -> Estimate:
    """The ``q`` quantile (median) of the paired differences ``b - a``, with a paired
    bootstrap interval (cases resampled; pairs with a missing value left out)."""
    pairs = np.array([(x, y) for x, y in zip(a, b, strict=True)
                      if x is not None and y is not None], dtype=float).reshape(-1, 2)  # fmt: skip
    pairs = pairs[np.isfinite(pairs).all(axis=1)]
    if len(pairs) == 0:
        return Estimate(math.nan, math.nan, math.nan, 0)
    value = float(np.quantile(pairs[:, 1] - pairs[:, 0], q))
    if len(pairs) < 3:
        return Estimate(value, math.nan, math.nan, len(pairs))
    result = stats.bootstrap(
        (pairs[:, 0], pairs[:, 1]),
        lambda x, y, axis: np.quantile(y - x, q, axis=axis),
        paired=True,
        vectorized=True,
        n_resamples=RESAMPLES,
        confidence_level=CONFIDENCE,
        method="percentile",
        random_state=rng_for(seed, label),
    )
    ci = result.confidence_interval
    return Estimate(value, float(ci.low), float(ci.high), len(pairs))
