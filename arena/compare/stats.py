"""The statistics the report rests on, from ``scipy.stats``: intervals for rates and
medians, paired tests, Holm's correction, the Friedman test with Nemenyi's critical
difference, the probability of improvement, Kaplan-Meier survival and the log-rank test.

Each function takes plain numbers and returns plain numbers, so that the tests can hold
them to published values; none draws or writes. Every interval is 95 % unless told, and
every random draw (the bootstrap) takes an explicit seed.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: the significance level of every test in the report
ALPHA = 0.05
#: the confidence level of every interval in the report
LEVEL = 0.95


def rate_interval(k: int, n: int, method: str = "wilson", level: float = LEVEL):
    """The interval of a rate ``k / n``: Wilson's score interval, or ``"exact"``
    (Clopper-Pearson). ``(nan, nan)`` when ``n`` is 0."""
    if n == 0:
        return math.nan, math.nan
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method=method)
    return float(ci.low), float(ci.high)


def _finite(values) -> np.ndarray:
    return np.asarray([x for x in values if x is not None and math.isfinite(x)], float)


def median_interval(values, level: float = LEVEL) -> tuple[float, float]:
    """A distribution-free interval for the median: the order statistics that hold it with
    at least ``level`` probability, whatever the distribution (the binomial count of
    values below it). An end with too few values for a bound is nan."""
    v = _finite(values)
    if len(v) == 0:
        return math.nan, math.nan
    ci = stats.quantile_test(v, q=float(np.median(v)), p=0.5).confidence_interval(level)
    return float(ci.low), float(ci.high)


def median_and_interval(values, level: float = LEVEL) -> tuple[float, float, float]:
    """The median of the finite values and its :func:`median_interval`."""
    v = _finite(values)
    if len(v) == 0:
        return math.nan, math.nan, math.nan
    return (float(np.median(v)), *median_interval(v, level))


def sign_test(wins: int, losses: int) -> float:
    """The two-sided exact p of ``wins`` against ``losses`` (ties left out): the sign test,
    and on paired successes McNemar's exact test (the discordant pairs)."""
    n = int(wins) + int(losses)
    return 1.0 if n == 0 else float(stats.binomtest(int(wins), n, 0.5).pvalue)


def signed_rank(x: Sequence[float], y: Sequence[float]) -> float:
    """The two-sided p of Wilcoxon's signed-rank test of paired ``x`` against ``y`` (pairs
    with equal values left out); 1 when every pair is equal or there is none."""
    d = np.asarray(x, float) - np.asarray(y, float)
    d = d[np.isfinite(d) & (d != 0)]
    if len(d) == 0:
        return 1.0
    return float(stats.wilcoxon(d, zero_method="wilcox").pvalue)


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values: reject those at or below the level, and the
    family-wise error stays within it over all of them."""
    p = np.asarray(pvalues, float)
    m = len(p)
    order = np.argsort(p, kind="stable")
    adjusted = np.empty(m)
    running = 0.0
    for i, j in enumerate(order):
        running = max(running, min(1.0, (m - i) * p[j]))
        adjusted[j] = running
    return adjusted.tolist()


@dataclass(frozen=True)
class Friedman:
    """The Friedman test over methods ranked on each problem (Demsar 2006)."""

    #: the methods' average ranks, 1 the best
    ranks: tuple[float, ...]
    statistic: float
    pvalue: float
    #: how far apart two average ranks must be for Nemenyi's test to part them
    critical_difference: float
    problems: int


def friedman(scores: np.ndarray, alpha: float = ALPHA) -> Friedman:
    """Methods (columns) on problems (rows), lower scores better (``inf`` for a failure):
    average ranks, Friedman's chi-square and its p, and Nemenyi's critical difference."""
    scores = np.asarray(scores, float)
    n, k = scores.shape
    ranks = stats.rankdata(scores, axis=1)  # ties share the average rank
    if k >= 3 and n >= 2:
        statistic, p = stats.friedmanchisquare(*ranks.T)
    else:
        statistic, p = math.nan, math.nan
    if not np.isfinite(statistic):  # every problem ranked every method alike
        statistic, p = math.nan, math.nan
    return Friedman(
        ranks=tuple(float(r) for r in ranks.mean(axis=0)),
        statistic=float(statistic),
        pvalue=float(p),
        critical_difference=nemenyi_cd(k, n, alpha) if k >= 2 and n >= 1 else math.nan,
        problems=n,
    )


def nemenyi_cd(k: int, n: int, alpha: float = ALPHA) -> float:
    """Nemenyi's critical difference for ``k`` methods on ``n`` problems: ``q_alpha
    sqrt(k (k + 1) / (6 n))``, ``q_alpha`` the studentized range's quantile over sqrt 2."""
    q = stats.studentized_range.ppf(1 - alpha, k, np.inf) / math.sqrt(2)
    return float(q * math.sqrt(k * (k + 1) / (6 * n)))


def wins(a: Sequence[float], b: Sequence[float]) -> np.ndarray:
    """Per paired problem, 1 where ``a`` scores lower (better) than ``b``, 0.5 for a tie
    (``inf`` against ``inf`` too), 0 where it scores higher."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.where(a < b, 1.0, np.where(a == b, 0.5, 0.0))


def probability_of_improvement(
    a: Sequence[float], b: Sequence[float], seed: int = 0, level: float = LEVEL
) -> tuple[float, float, float]:
    """The chance that ``a`` beats ``b`` on a problem drawn at random from these (lower
    scores better, a tie half a win), as rliable reports it, with a seeded bootstrap
    interval over the problems: ``(p, lo, hi)``."""
    score = wins(a, b)
    if len(score) == 0:
        return math.nan, math.nan, math.nan
    p = float(score.mean())
    if len(score) < 2 or np.all(score == score[0]):  # no spread to resample
        return p, p, p
    ci = stats.bootstrap(
        (score,), np.mean, confidence_level=level, rng=np.random.default_rng(seed),
        method="percentile", n_resamples=2000,
    ).confidence_interval  # fmt: skip
    return p, float(ci.low), float(ci.high)


@dataclass(frozen=True)
class Survival:
    """Kaplan-Meier's estimate of surviving past each time, with its band."""

    times: tuple[float, ...]
    survival: tuple[float, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    #: the median survival time, and its interval (inf: not reached within the data)
    median: float
    median_low: float
    median_high: float
    events: int
    censored: int


def _censored(durations, events) -> stats.CensoredData:
    d = np.asarray(durations, float)
    e = np.asarray(events, bool)
    return stats.CensoredData(uncensored=d[e], right=d[~e])


def survival(durations: Sequence[float], events: Sequence[bool], level: float = LEVEL):
    """Kaplan-Meier from ``durations``, each an event (``True``: a hit at that time) or
    censored there (the match ended without one). The band is log-log; the median's
    interval is where the band crosses one half (Brookmeyer and Crowley)."""
    d = np.asarray(durations, float)
    e = np.asarray(events, bool)
    if len(d) == 0:
        nan = math.nan
        return Survival((), (), (), (), nan, nan, nan, 0, 0)
    if not e.any():  # nothing happened: survival stays 1
        return Survival((), (), (), (), math.inf, math.inf, math.inf, 0, len(d))
    sf = stats.ecdf(_censored(d, e)).sf
    with warnings.catch_warnings():  # the band is undefined where survival reaches 0 or 1
        warnings.simplefilter("ignore", RuntimeWarning)
        band = sf.confidence_interval(level, method="log-log")
    times = sf.quantiles

    def first_below(values) -> float:
        values = np.nan_to_num(np.asarray(values, float), nan=1.0)
        hit = np.nonzero(values <= 0.5)[0]
        return float(times[hit[0]]) if len(hit) else math.inf

    return Survival(
        times=tuple(map(float, times)),
        survival=tuple(map(float, sf.probabilities)),
        low=tuple(map(float, np.nan_to_num(band.low.probabilities, nan=0.0))),
        high=tuple(map(float, np.nan_to_num(band.high.probabilities, nan=1.0))),
        median=first_below(sf.probabilities),
        median_low=first_below(band.low.probabilities),
        median_high=first_below(band.high.probabilities),
        events=int(e.sum()),
        censored=int((~e).sum()),
    )


def logrank(durations_a, events_a, durations_b, events_b) -> tuple[float, float]:
    """The log-rank test of two survival samples: its chi-square (one degree of freedom)
    and two-sided p; ``(nan, 1)`` when neither has an event."""
    ea, eb = np.asarray(events_a, bool), np.asarray(events_b, bool)
    if len(ea) == 0 or len(eb) == 0 or not (ea.any() or eb.any()):
        return math.nan, 1.0
    r = stats.logrank(_censored(durations_a, ea), _censored(durations_b, eb))
    return float(r.statistic) ** 2, float(r.pvalue)
