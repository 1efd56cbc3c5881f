"""modevo's statistics (crates/stats/src/lib.rs, docs/statistics.md) against SciPy and direct NumPy
computations: the Mann–Whitney U test against scipy.stats.mannwhitneyu (U and p within
1e-9, on the exact and the asymptotic paths, with and without ties), A12, Holm and the
bootstrap of the median."""

import math

import numpy as np
import pytest

import scipy.stats as scipy_stats  # installed by scripts/python-env.sh: the test needs it

import modevo

TOL = 1e-9


def scipy_mwu(x, y, method="auto"):
    r = scipy_stats.mannwhitneyu(x, y, alternative="two-sided", method=method)
    return float(r.statistic), float(r.pvalue)


def scipy_rule(x, y):
    """SciPy's "auto" choice (scipy/stats/_mannwhitneyu.py, _mwu_choose_method)."""
    pooled = np.concatenate([x, y])
    ties = len(np.unique(pooled)) < len(pooled)
    if (len(x) > 8 and len(y) > 8) or ties:
        return "asymptotic"
    return "exact"


def check_against_scipy(x, y, expect=None):
    u, p, method = modevo.stats_mannwhitneyu(x, y)
    su, sp = scipy_mwu(x, y)
    assert method == scipy_rule(x, y)
    if expect is not None:
        assert method == expect
    assert abs(u - su) <= TOL, (u, su)
    assert abs(p - sp) <= TOL, (p, sp, method)
    # Small p-values agree relatively too, not just both below 1e-9.
    assert abs(p - sp) <= TOL * sp + 1e-300, (p, sp, method)
    # And the p-value of the method SciPy's "auto" picked, named explicitly.
    _, sp_named = scipy_mwu(x, y, method=method)
    assert sp_named == sp
    return method


SMALL_SIZES = [(1, 1), (1, 2), (2, 2), (3, 3), (2, 7), (5, 4), (8, 8), (4, 12), (8, 9), (1, 30), (3, 120), (8, 60)]


@pytest.mark.parametrize("n1,n2", SMALL_SIZES + [(b, a) for a, b in SMALL_SIZES if a != b])
def test_exact_path_without_ties(n1, n2):
    rng = np.random.default_rng(1000 * n1 + n2)
    for shift in (0.0, 0.7, 2.0, 6.0):
        for _ in range(8):
            x = rng.normal(shift, 1.0, n1)
            y = rng.normal(0.0, 1.0, n2)
            check_against_scipy(x, y, expect="exact")


@pytest.mark.parametrize("n1,n2", [(9, 9), (10, 15), (30, 30), (25, 90), (200, 150), (9, 400)])
def test_asymptotic_path_without_ties(n1, n2):
    rng = np.random.default_rng(7 * n1 + n2)
    for shift in (0.0, 0.3, 1.0, 3.0):
        for _ in range(8):
            x = rng.normal(shift, 1.0, n1)
            y = rng.standard_cauchy(n2)
            check_against_scipy(x, y, expect="asymptotic")


@pytest.mark.parametrize("n1,n2", [(2, 2), (3, 5), (8, 8), (5, 40), (12, 12), (30, 45), (100, 100), (17, 300)])
@pytest.mark.parametrize("levels", [2, 3, 6, 20])
def test_ties_use_the_tie_corrected_normal_approximation(n1, n2, levels):
    rng = np.random.default_rng(100 * n1 + 10 * n2 + levels)
    checked = 0
    for shift in (0, 1, 3):
        for _ in range(8):
            x = rng.integers(0, levels, n1) + shift
            y = rng.integers(0, levels, n2)
            method = check_against_scipy(x.astype(float), y.astype(float))
            checked += method == "asymptotic"
    assert checked > 0


def test_separated_samples_have_tiny_p_values():
    rng = np.random.default_rng(5)
    x = rng.normal(10.0, 1.0, 300)
    y = rng.normal(0.0, 1.0, 250)
    _, p, method = modevo.stats_mannwhitneyu(x, y)
    assert method == "asymptotic" and p < 1e-80
    check_against_scipy(x, y)
    check_against_scipy(x[:6], y)  # exact: 2 / C(256, 6)


def test_all_equal_and_single_values():
    for x, y in [([3.0] * 5, [3.0] * 7), ([1.0], [1.0]), ([2.0] * 20, [2.0] * 20)]:
        u, p, method = modevo.stats_mannwhitneyu(x, y)
        assert p == 1.0 and method == "asymptotic"
        check_against_scipy(np.array(x), np.array(y))
    check_against_scipy(np.array([2.0]), np.array([1.0]))
    check_against_scipy(np.array([-0.0, 1.0]), np.array([0.0, 2.0]))  # −0.0 ties 0.0
    check_against_scipy(np.array([-np.inf, 1.0, np.inf]), np.array([0.0, 2.0]))


def test_scipy_documentation_example():
    males, females = [19, 22, 16, 29, 24], [20, 11, 17, 12]
    u, p, method = modevo.stats_mannwhitneyu(males, females)
    assert (u, method) == (17.0, "exact")
    assert p == pytest.approx(1 / 9, abs=1e-15)


def test_refuses_empty_and_nan():
    for x, y in [([], [1.0]), ([1.0], []), ([np.nan], [1.0]), ([1.0], [2.0, np.nan])]:
        with pytest.raises(ValueError):
            modevo.stats_mannwhitneyu(x, y)
        with pytest.raises(ValueError):
            modevo.stats_a12(x, y)


def a12_reference(x, y):
    x, y = np.asarray(x)[:, None], np.asarray(y)[None, :]
    return float(np.mean(x > y) + 0.5 * np.mean(x == y))


def test_a12_against_numpy():
    rng = np.random.default_rng(12)
    for n1, n2 in [(1, 1), (3, 7), (20, 20), (50, 13)]:
        for _ in range(10):
            for x, y in [
                (rng.normal(0.3, 1, n1), rng.normal(0, 1, n2)),
                (rng.integers(0, 4, n1).astype(float), rng.integers(0, 4, n2).astype(float)),
            ]:
                a = modevo.stats_a12(x, y)
                assert a == pytest.approx(a12_reference(x, y), abs=1e-12)
                # A12 = U₁ / (n₁ n₂).
                assert a == pytest.approx(scipy_mwu(x, y)[0] / (n1 * n2), abs=1e-12)
                assert modevo.stats_a12(y, x) == pytest.approx(1 - a, abs=1e-12)
    assert modevo.stats_a12([3, 3], [3]) == 0.5
    assert modevo.stats_a12([5, 6], [1, 2]) == 1.0


@pytest.mark.parametrize(
    "a,magnitude",
    [
        (0.5, "negligible"),
        (0.55, "negligible"),
        (0.45, "negligible"),
        (0.56, "small"),
        (0.44, "small"),
        (0.6399, "small"),
        (0.64, "medium"),
        (0.36, "medium"),
        (0.7, "medium"),
        (0.71, "large"),
        (0.29, "large"),
        (1.0, "large"),
        (0.0, "large"),
    ],
)
def test_a12_magnitude(a, magnitude):
    assert modevo.stats_a12_magnitude(a) == magnitude


def holm_reference(p):
    """Holm's step-down procedure, written out: the i-th smallest p (0-based) times
    (m − i), made monotone, capped at 1."""
    m = len(p)
    order = sorted(range(m), key=lambda i: p[i])
    adjusted = [0.0] * m
    best = 0.0
    for rank, i in enumerate(order):
        best = max(best, min(1.0, (m - rank) * p[i]))
        adjusted[i] = best
    return adjusted


def test_holm_against_reference():
    rng = np.random.default_rng(3)
    for m in [1, 2, 3, 5, 10, 45]:
        for _ in range(20):
            p = list(rng.uniform(0, 1, m) ** 3)
            if m > 2:
                p[1] = p[0]  # equal p-values
            got = modevo.stats_holm(p)
            want = holm_reference(p)
            assert got == pytest.approx(want, abs=1e-15)
            assert all(0 <= g <= 1 for g in got)
            assert all(g >= q for g, q in zip(got, p))
            # Monotone: a smaller p never gets a larger adjusted value.
            for i in range(m):
                for j in range(m):
                    if p[i] < p[j]:
                        assert got[i] <= got[j]
    assert modevo.stats_holm([0.03, 0.01, 0.04, 0.02]) == pytest.approx([0.06, 0.04, 0.06, 0.06], abs=1e-15)
    assert modevo.stats_holm([]) == []
    adjusted = modevo.stats_holm([0.01, float("nan"), 0.02])
    assert math.isnan(adjusted[1]) and adjusted[0] == adjusted[2] == 0.02


def test_median():
    rng = np.random.default_rng(4)
    for n in [1, 2, 3, 10, 11]:
        x = rng.normal(size=n)
        assert modevo.stats_median(x) == np.median(x)
    assert math.isnan(modevo.stats_median([]))


def test_bootstrap_median_ci():
    rng = np.random.default_rng(8)
    x = rng.normal(2.0, 1.0, 40)
    a = modevo.stats_bootstrap_median_ci(x, 0.95, 4000, 11)
    assert a == modevo.stats_bootstrap_median_ci(list(x), 0.95, 4000, 11)  # reproducible
    assert a != modevo.stats_bootstrap_median_ci(x, 0.95, 4000, 12)
    assert modevo.stats_bootstrap_median_ci(x) == modevo.stats_bootstrap_median_ci(x, 0.95, 10000, 0)
    lo, hi = a
    assert lo <= np.median(x) <= hi
    # Each end is a quantile of medians of resamples: between order statistics of x.
    assert x.min() <= lo and hi <= x.max()
    narrow = modevo.stats_bootstrap_median_ci(x, 0.5, 4000, 11)
    assert lo <= narrow[0] <= narrow[1] <= hi
    # Close to the same percentile bootstrap done with NumPy (another generator, so not
    # equal: within a tenth of the interval's width at each end).
    medians = np.median(x[rng.integers(0, len(x), (20000, len(x)))], axis=1)
    ref = np.quantile(medians, [0.025, 0.975])
    assert abs(lo - ref[0]) <= 0.1 * (hi - lo) and abs(hi - ref[1]) <= 0.1 * (hi - lo)
    assert modevo.stats_bootstrap_median_ci([2.0] * 5, 0.9, 100, 1) == (2.0, 2.0)
    for bad in [dict(level=0.0), dict(level=1.0), dict(resamples=0)]:
        with pytest.raises(ValueError):
            modevo.stats_bootstrap_median_ci(x, **bad)
    with pytest.raises(ValueError):
        modevo.stats_bootstrap_median_ci([])
