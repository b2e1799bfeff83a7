"""The report's statistics against published values and answers known by construction."""

import math

import numpy as np
import pytest

from arena_planners.arena.compare import stats


@pytest.mark.parametrize(
    ("k", "n", "wilson", "exact"),
    [
        # 0/n and n/n in closed form: Wilson's end z^2 / (n + z^2), Clopper-Pearson's
        # 1 - (alpha / 2)^(1 / n)
        (0, 10, (0.0, 0.2775), (0.0, 0.3085)),
        (10, 10, (0.7225, 1.0), (0.6915, 1.0)),
        # 7/20 as R gives it: prop.test(7, 20, correct = FALSE), binom.test(7, 20)
        (7, 20, (0.1812, 0.5671), (0.1539, 0.5922)),
    ],
)
def test_rate_intervals_match_published_figures(k, n, wilson, exact):
    assert stats.rate_interval(k, n) == pytest.approx(wilson, abs=5e-5)
    assert stats.rate_interval(k, n, "exact") == pytest.approx(exact, abs=5e-5)
    assert all(math.isnan(x) for x in stats.rate_interval(0, 0))


@pytest.mark.parametrize(("n", "ranks"), [(10, (2, 9)), (20, (6, 15)), (30, (10, 21))])
def test_the_median_interval_is_the_tabled_order_statistics(n, ranks):
    # the ranks of the order statistics that hold the median with 95 %, as tabled
    # (Campbell and Gardner 1988; Conover)
    values = np.random.default_rng(n).permutation(np.arange(1.0, n + 1) * 10)
    assert stats.median_interval(values) == (ranks[0] * 10.0, ranks[1] * 10.0)
    median, lo, hi = stats.median_and_interval(values)
    assert lo <= median <= hi and median == np.median(values)


def test_holm_rejects_as_the_worked_example_does():
    # four hypotheses at 5 %: p = .01, .04, .03, .005 -> the first and the last rejected
    adjusted = stats.holm([0.01, 0.04, 0.03, 0.005])
    assert [a <= 0.05 for a in adjusted] == [True, False, False, True]
    assert adjusted == pytest.approx([0.03, 0.06, 0.06, 0.02])


def test_the_sign_test_is_exact():
    # 8 wins, 0 losses: 2 / 2^8 two-sided
    assert stats.sign_test(8, 0) == pytest.approx(2 / 256)
    assert stats.sign_test(3, 3) == 1.0 and stats.sign_test(0, 0) == 1.0


def test_the_signed_rank_test_separates_a_constant_shift_and_not_noise():
    rng = np.random.default_rng(0)
    x = rng.normal(size=30)
    assert stats.signed_rank(x + 1.0, x) < 1e-6  # every pair one apart
    assert stats.signed_rank(x, x) == 1.0
    assert stats.signed_rank(x, rng.permutation(x)) > 0.05


def test_friedman_with_perfect_agreement_is_n_times_k_minus_1():
    # every problem ranks the three methods alike: chi-square = n (k - 1)
    scores = np.tile([1.0, 2.0, 3.0], (12, 1)) + np.arange(12)[:, None]
    f = stats.friedman(scores)
    assert f.ranks == (1.0, 2.0, 3.0)
    assert f.statistic == pytest.approx(12 * 2)
    assert f.pvalue < 1e-4


def test_nemenyi_critical_differences_match_demsar():
    # Demsar (2006), table 5a: q_0.05 = 1.960, 2.343, 2.569, 3.164 for k = 2, 3, 4, 10;
    # his example, 4 classifiers on 14 data sets: CD = 2.569 sqrt(4 * 5 / (6 * 14)) = 1.25
    for k, q in ((2, 1.960), (3, 2.343), (4, 2.569), (10, 3.164)):
        n = 10
        assert stats.nemenyi_cd(k, n) / math.sqrt(k * (k + 1) / (6 * n)) == pytest.approx(
            q, abs=1e-3
        )
    assert stats.nemenyi_cd(4, 14) == pytest.approx(1.25, abs=5e-3)


def test_probability_of_improvement():
    a = np.array([1.0, 1.0, 1.0, np.inf])
    b = np.array([2.0, 2.0, 0.5, np.inf])
    p, lo, hi = stats.probability_of_improvement(a, b, seed=1)
    assert p == pytest.approx((1 + 1 + 0 + 0.5) / 4)
    assert 0.0 <= lo <= p <= hi <= 1.0
    assert stats.probability_of_improvement(a, a) == (0.5, 0.5, 0.5)
    again = stats.probability_of_improvement(a, b, seed=1)
    assert again == (p, lo, hi)  # seeded


# Freireich et al. (1963), as in Gehan (1965) and every survival textbook: weeks in
# remission, 6-MP against placebo; negative: censored
SIX_MP = [6, 6, 6, -6, 7, -9, 10, -10, -11, 13, 16, -17, -19, -20, 22, 23, -25, -32, -32,
          -34, -35]  # fmt: skip
PLACEBO = [1, 1, 2, 2, 3, 4, 4, 5, 5, 8, 8, 8, 8, 11, 11, 12, 12, 15, 17, 22, 23]


def _split(data):
    return [abs(x) for x in data], [x > 0 for x in data]


def test_kaplan_meier_on_the_leukaemia_data():
    s = stats.survival(*_split(SIX_MP))
    at = dict(zip(s.times, s.survival, strict=True))
    # the published estimates: S(6) = .857, S(7) = .807, S(10) = .753, S(13) = .690,
    # S(16) = .627, S(22) = .538, S(23) = .448; median 23 weeks (placebo: 8)
    for t, expected in ((6, 0.857), (7, 0.807), (10, 0.753), (13, 0.690), (16, 0.627),
                        (22, 0.538), (23, 0.448)):  # fmt: skip
        assert at[t] == pytest.approx(expected, abs=5e-4)
    assert s.median == 23 and s.events == 9 and s.censored == 12
    assert s.median_low <= s.median <= s.median_high
    assert all(lo <= p <= hi for lo, p, hi in zip(s.low, s.survival, s.high, strict=True))
    assert stats.survival(*_split(PLACEBO)).median == 8


def test_log_rank_on_the_leukaemia_data():
    # published: chi-square 16.79 on 1 degree of freedom, p = 4.17e-5
    chi2, p = stats.logrank(*_split(SIX_MP), *_split(PLACEBO))
    assert chi2 == pytest.approx(16.79, abs=5e-3)
    assert p == pytest.approx(4.17e-5, rel=1e-2)


def test_survival_with_no_event_never_falls():
    s = stats.survival([30.0, 30.0], [False, False])
    assert s.median == math.inf and s.censored == 2
    assert stats.logrank([30.0], [False], [30.0], [False]) == (
        pytest.approx(math.nan, nan_ok=True),
        1.0,
    )
