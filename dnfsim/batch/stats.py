"""Statistics of a batch report: rates with Wilson intervals, McNemar's test for paired
designs (``scipy.stats``), quantiles, paired differences and rate differences with
bootstrap intervals.

Every interval is two-sided at 95 %. Bootstrap intervals are percentile intervals of
:data:`RESAMPLES` resamples drawn from a generator seeded by the batch seed and the
quantity's label (:func:`rng_for`), so a report is the same every time it is built,
whatever order its tables are built in. They resample *clusters* (the cases of one
scenario), not cases: a scenario flown at several sweep points gives dependent cases, and
resampling them one by one would give intervals that are too narrow. (``scipy.stats.bootstrap``
has no cluster resampling; with one case per scenario this is the ordinary bootstrap.)
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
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
    """A statistic with its 95 % interval (``nan`` bounds when there are too few values);
    ``n`` values from ``clusters`` independent units."""

    value: float
    low: float
    high: float
    n: int
    clusters: int


def quantile(values, q: float) -> float:
    """The ``q`` quantile (linear interpolation) of the finite values; ``nan`` if none."""
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(np.quantile(arr, q)) if arr.size else math.nan


Statistic = Callable[[np.ndarray, int], np.ndarray]
"""``statistic(data, axis)``: reduces ``data`` along ``axis`` (the cases)."""


def bootstrap(
    data: np.ndarray, clusters: np.ndarray, statistic: Statistic, seed: int | None, label: str
) -> Estimate:
    """``statistic(data)`` with a percentile bootstrap interval that resamples whole
    clusters with replacement (rows of ``data`` with the same ``clusters`` label stay
    together: the cases of one scenario at different sweep points are not independent).
    With one row per cluster it is the ordinary bootstrap."""
    data = np.asarray(data, dtype=float)
    labels = np.asarray(clusters)
    if len(data) == 0:
        return Estimate(math.nan, math.nan, math.nan, 0, 0)
    value = float(statistic(data, 0))
    groups = [np.flatnonzero(labels == g) for g in dict.fromkeys(labels.tolist())]
    if len(groups) < 3:
        return Estimate(value, math.nan, math.nan, len(data), len(groups))
    draws = rng_for(seed, label).integers(0, len(groups), size=(RESAMPLES, len(groups)))
    if len(groups) == len(data):  # one case per cluster: all resamples at once
        values = statistic(data[np.array([g[0] for g in groups])[draws]], 1)
    else:
        values = np.array(
            [statistic(data[np.concatenate([groups[g] for g in draw])], 0) for draw in draws]
        )
    alpha = (1 - CONFIDENCE) / 2
    low, high = np.quantile(values, [alpha, 1 - alpha])
    return Estimate(value, float(low), float(high), len(data), len(groups))


def _keep(columns: list, clusters) -> tuple[np.ndarray, np.ndarray]:
    """Rows whose values are all finite numbers: ``(values (n, k), clusters (n,))``."""
    rows = [
        (vals, c)
        for *vals, c in zip(*columns, clusters, strict=True)
        if all(v is not None and math.isfinite(v) for v in vals)
    ]
    data = np.array([vals for vals, _ in rows], dtype=float).reshape(-1, len(columns))
    return data, np.array([c for _, c in rows])


def quantile_ci(values, clusters, q: float, seed: int | None, label: str) -> Estimate:
    """The ``q`` quantile of ``values`` (``None`` and non-finite left out) with a cluster
    bootstrap interval (:func:`bootstrap`)."""
    data, groups = _keep([values], clusters)
    return bootstrap(data[:, 0], groups, lambda x, axis: np.quantile(x, q, axis=axis), seed,
                     label)  # fmt: skip


def paired_difference(a, b, clusters, seed: int | None, label: str, q: float = 0.5) -> Estimate:
    """The ``q`` quantile (median) of the paired differences ``b - a`` with a cluster
    bootstrap interval (pairs with a missing value left out)."""
    data, groups = _keep([a, b], clusters)
    return bootstrap(data[:, 1] - data[:, 0], groups,
                     lambda d, axis: np.quantile(d, q, axis=axis), seed, label)  # fmt: skip


def rate_difference(a, b, clusters, seed: int | None, label: str) -> Estimate:
    """The difference of two paired success rates, ``mean(b) - mean(a)`` (booleans), with a
    cluster bootstrap interval."""
    data, groups = _keep([a, b], clusters)
    return bootstrap(data[:, 1] - data[:, 0], groups,
                     lambda d, axis: np.mean(d, axis=axis), seed, label)  # fmt: skip
