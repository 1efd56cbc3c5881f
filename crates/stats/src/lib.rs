//! Statistics for comparing conditions of a study (docs/statistics.md): the two-sided
//! Mann–Whitney U test, the Vargha–Delaney A12 effect size and its magnitude, Holm's
//! step-down correction of a family of p-values, and percentile-bootstrap confidence
//! intervals of the median.
//!
//! The Mann–Whitney test reproduces `scipy.stats.mannwhitneyu(x, y,
//! alternative="two-sided", method="auto", use_continuity=True)` (SciPy 1.17): same
//! statistic, same choice between the exact and the asymptotic p-value, same tie and
//! continuity corrections; python/tests/test_stats.py checks U and p against SciPy within
//! 1e-9 on seeded random samples. Everything here is pure Rust and deterministic (the
//! bootstrap draws from a seeded ChaCha8 generator).

pub mod bands;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cmp::Ordering;

/// How the p-value of a Mann–Whitney test was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// From the exact null distribution of U (no ties, a sample of at most
    /// [`EXACT_MAX_SMALLER`] values).
    Exact,
    /// From the normal approximation, with the tie correction of the variance and the
    /// continuity correction.
    Asymptotic,
}

impl Method {
    /// `"exact"` or `"asymptotic"`, SciPy's names.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::Asymptotic => "asymptotic",
        }
    }
}

/// The result of [`mann_whitney_u`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MannWhitney {
    /// U of the first sample `x`: the number of pairs (xᵢ, yⱼ) with xᵢ > yⱼ, ties counting
    /// ½ (SciPy's `statistic`). U of `y` is `x.len() * y.len() - u`.
    pub u: f64,
    /// The two-sided p-value, in [0, 1].
    pub p: f64,
    /// How `p` was computed.
    pub method: Method,
}

/// The exact p-value is used when the smaller sample has at most this many values (and
/// there are no ties): SciPy's `_mwu_choose_method` answers "asymptotic" only when both
/// samples have more than 8 values or when there are ties.
pub const EXACT_MAX_SMALLER: usize = 8;

/// The two-sided Mann–Whitney U test of `x` against `y`, as
/// `scipy.stats.mannwhitneyu(x, y)` with its defaults (`alternative="two-sided"`,
/// `method="auto"`, `use_continuity=True`).
///
/// * U is that of `x`: R₁ − n₁(n₁+1)/2 with R₁ the sum of the ranks of `x` in the pooled
///   sample (ties get their average rank).
/// * The test uses U = max(U₁, n₁n₂ − U₁) and p = 2·P(U′ ≥ U) under the null, capped at 1.
/// * Rule ("auto"): **exact** when min(n₁, n₂) ≤ 8 ([`EXACT_MAX_SMALLER`]) and no value
///   occurs twice in the pooled sample; **asymptotic** otherwise (both samples larger
///   than 8, or any tie).
/// * Exact: P(U′ ≤ n₁n₂ − U) from the exact null distribution of U, whose frequencies are
///   the coefficients of the Gaussian binomial ∏ᵢ₌₁ᵐ (1 − q^(n+i)) / (1 − q^i)
///   (m = the smaller size), counted in exact integers (in `f64` only beyond 2¹²⁷
///   arrangements, as SciPy falls back to floats beyond 2⁶⁴).
/// * Asymptotic: z = (U − n₁n₂/2 − ½) / σ with the tie-corrected
///   σ² = n₁n₂/12 · ((n + 1) − Σ(t³ − t) / (n(n − 1))), t the sizes of the groups of
///   equal values, n = n₁ + n₂; p = 2·Φ(−z) = erfc(z/√2). When every value is equal
///   σ = 0, z = −∞ and p = 1, as SciPy gives.
///
/// Empty samples or a NaN in either sample give `u` and `p` NaN (SciPy raises; the Python
/// binding `modevo.stats_mannwhitneyu` raises `ValueError`), with `method` Asymptotic.
/// Infinite values are ranked like any other.
pub fn mann_whitney_u(x: &[f64], y: &[f64]) -> MannWhitney {
    let (n1, n2) = (x.len(), y.len());
    if n1 == 0 || n2 == 0 || x.iter().chain(y).any(|v| v.is_nan()) {
        return MannWhitney {
            u: f64::NAN,
            p: f64::NAN,
            method: Method::Asymptotic,
        };
    }
    let (rank_sum_x, ties) = rank_sum(x, y);
    let u1 = rank_sum_x - (n1 * (n1 + 1)) as f64 / 2.0;
    let mn = (n1 * n2) as f64;
    let u = u1.max(mn - u1);
    let exact = n1.min(n2) <= EXACT_MAX_SMALLER && ties.is_empty();
    let (p, method) = if exact {
        // Without ties U is an integer (ranks 1..n, R₁ an integer sum).
        let k = n1 * n2 - u as usize;
        (2.0 * exact_cdf(n1, n2, k), Method::Exact)
    } else {
        let n = (n1 + n2) as f64;
        let tie_term: f64 = ties.iter().map(|&t| (t * t * t - t) as f64).sum();
        let sigma = (mn / 12.0 * ((n + 1.0) - tie_term / (n * (n - 1.0)))).sqrt();
        let z = (u - mn / 2.0 - 0.5) / sigma;
        (erfc(z / std::f64::consts::SQRT_2), Method::Asymptotic)
    };
    MannWhitney {
        u: u1,
        p: p.clamp(0.0, 1.0),
        method,
    }
}

/// The sum of the ranks of `x` in the pooled sample `x ∪ y` (average ranks for ties) and
/// the sizes (> 1) of the groups of equal values. No NaN.
fn rank_sum(x: &[f64], y: &[f64]) -> (f64, Vec<usize>) {
    let mut pooled: Vec<(f64, bool)> = x
        .iter()
        .map(|&v| (v, true))
        .chain(y.iter().map(|&v| (v, false)))
        .collect();
    // partial_cmp, not total_cmp: −0.0 and 0.0 are one value.
    pooled.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(Ordering::Equal));
    let mut sum = 0.0;
    let mut ties = Vec::new();
    let mut i = 0;
    while i < pooled.len() {
        let mut j = i + 1;
        while j < pooled.len() && pooled[j].0 == pooled[i].0 {
            j += 1;
        }
        // Ranks i+1 ..= j: their average (i + 1 + j) / 2, a multiple of ½ (exact).
        let rank = (i + 1 + j) as f64 / 2.0;
        let in_x = pooled[i..j].iter().filter(|e| e.1).count();
        sum += rank * in_x as f64;
        if j - i > 1 {
            ties.push(j - i);
        }
        i = j;
    }
    (sum, ties)
}

/// P(U ≤ k) under the null hypothesis for samples of sizes `n1` and `n2` without ties.
fn exact_cdf(n1: usize, n2: usize, k: usize) -> f64 {
    let (m, n) = (n1.min(n2), n1.max(n2));
    match binomial_i128(m + n, m) {
        Some(total) => {
            let counts = u_frequencies_i128(m, n, k);
            counts.iter().sum::<i128>() as f64 / total as f64
        }
        None => {
            let counts = u_frequencies_f64(m, n, k);
            let total = (1..=m).fold(1.0, |acc, i| acc * (n + i) as f64 / i as f64);
            counts.iter().sum::<f64>() / total
        }
    }
}

/// C(n, k) if it fits in an i128.
fn binomial_i128(n: usize, k: usize) -> Option<i128> {
    let mut c: i128 = 1;
    for i in 1..=k as i128 {
        // c · (n − k + i) / i is C(n − k + i, i), an integer at each step.
        c = c.checked_mul(n as i128 - k as i128 + i)? / i;
    }
    Some(c)
}

/// The number of arrangements of `m` x-values among `m + n` with U = u, for u = 0..=k:
/// the coefficients of [m+n choose m]_q = ∏ᵢ₌₁ᵐ (1 − q^(n+i)) / (1 − q^i), truncated at
/// degree k (a truncated power series only needs the terms up to k). After step i the
/// array holds [n+i choose i]_q, so every intermediate value is bounded by C(n+m, m):
/// the caller checks that fits.
fn u_frequencies_i128(m: usize, n: usize, k: usize) -> Vec<i128> {
    let mut c = vec![0i128; k + 1];
    c[0] = 1;
    for i in 1..=m {
        let up = n + i;
        for d in (up..=k).rev() {
            c[d] -= c[d - up];
        }
        for d in i..=k {
            c[d] += c[d - i];
        }
    }
    c
}

/// [`u_frequencies_i128`] in floating point, for more than 2¹²⁷ arrangements.
fn u_frequencies_f64(m: usize, n: usize, k: usize) -> Vec<f64> {
    let mut c = vec![0f64; k + 1];
    c[0] = 1.0;
    for i in 1..=m {
        let up = n + i;
        for d in (up..=k).rev() {
            c[d] -= c[d - up];
        }
        for d in i..=k {
            c[d] += c[d - i];
        }
    }
    c
}

/// The Vargha–Delaney A12 effect size of `x` over `y`: P(X > Y) + ½ P(X = Y), X drawn from
/// `x` and Y from `y` (equal to U₁ / (n₁n₂) of [`mann_whitney_u`]). 0.5 means no effect,
/// 1 that every x exceeds every y. Counted exactly (sorted `y`, binary searches). Empty
/// samples or a NaN give NaN.
pub fn a12(x: &[f64], y: &[f64]) -> f64 {
    if x.is_empty() || y.is_empty() || x.iter().chain(y).any(|v| v.is_nan()) {
        return f64::NAN;
    }
    let mut ys = y.to_vec();
    ys.sort_by(|a, b| a.partial_cmp(b).unwrap_or(Ordering::Equal));
    // Twice the score: 2 per y below, 1 per y equal.
    let twice: u128 = x
        .iter()
        .map(|&v| {
            let below = ys.partition_point(|&w| w < v);
            let not_above = ys.partition_point(|&w| w <= v);
            (below + not_above) as u128
        })
        .sum();
    twice as f64 / (2.0 * x.len() as f64 * y.len() as f64)
}

/// The magnitude of an A12 effect size, with Vargha & Delaney's thresholds (A. Vargha and
/// H. D. Delaney, "A critique and improvement of the CL common language effect size
/// statistics of McGraw and Wong", J. Educ. Behav. Stat. 25(2), 2000, p. 106): "small"
/// from A = 0.56, "medium" from 0.64, "large" from 0.71, symmetrically below 0.5 (0.44,
/// 0.36, 0.29), i.e. |A − 0.5| ≥ 0.06, 0.14, 0.21; "negligible" below. NaN gives "nan".
pub fn a12_magnitude(a: f64) -> &'static str {
    // The thresholds as literals on both sides (0.5 ± d is not exact in binary).
    if a.is_nan() {
        "nan"
    } else if a >= 0.71 || a <= 0.29 {
        "large"
    } else if a >= 0.64 || a <= 0.36 {
        "medium"
    } else if a >= 0.56 || a <= 0.44 {
        "small"
    } else {
        "negligible"
    }
}

/// Holm–Bonferroni adjusted p-values, in the input order: with p₍₁₎ ≤ … ≤ p₍ₘ₎ sorted,
/// p̃₍ᵢ₎ = maxⱼ≤ᵢ min(1, (m − j + 1)·p₍ⱼ₎) (monotone in p, capped at 1). Rejecting
/// p̃ ≤ α controls the family-wise error rate at α (S. Holm, "A simple sequentially
/// rejective multiple test procedure", Scand. J. Stat. 6, 1979). Equal p-values get equal
/// adjusted values. NaN entries stay NaN and are left out of the family (m counts the
/// others).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&a, &b| p[a].partial_cmp(&p[b]).unwrap_or(Ordering::Equal));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (j, &i) in order.iter().enumerate() {
        running = running.max(((m - j) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The median: the middle value of the sorted sample, or the mean of the two middle
/// values for an even size. Empty gives NaN; NaNs are not expected (they sort last).
pub fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    median_sorted(&v)
}

/// The relative spread of a sample, (max − min) / |median|, exactly as written: ∞ when
/// the values differ around a median of 0, NaN when they are all 0 (0 / 0) and for an
/// empty sample. The one spread of modevo: the replicates' of `eval --json` (which the
/// reference driver, python/modevo_drive.py, computes the same way: docs/export.md) and
/// `eval --replicates`, and the report's luck check.
pub fn spread(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (hi - lo) / median(x).abs()
}

fn median_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// A percentile-bootstrap confidence interval of the median of `x` at `level` (e.g. 0.95):
/// `resamples` samples of `x.len()` values drawn from `x` with replacement by a ChaCha8
/// generator seeded with `seed` (the same arguments give the same interval on every
/// machine), the median of each, and the (1 − level)/2 and (1 + level)/2 quantiles of
/// those medians (linear interpolation between order statistics, NumPy's default
/// `np.quantile`). Gives (NaN, NaN) for an empty `x`, `resamples == 0` or a `level`
/// outside (0, 1).
pub fn bootstrap_median_ci(x: &[f64], level: f64, resamples: usize, seed: u64) -> (f64, f64) {
    if x.is_empty() || resamples == 0 || !(level > 0.0 && level < 1.0) {
        return (f64::NAN, f64::NAN);
    }
    let n = x.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sample = vec![0.0; n];
    let mut medians: Vec<f64> = (0..resamples)
        .map(|_| {
            for s in sample.iter_mut() {
                *s = x[rng.random_range(0..n)];
            }
            sample.sort_by(f64::total_cmp);
            median_sorted(&sample)
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    (
        quantile_sorted(&medians, tail),
        quantile_sorted(&medians, 1.0 - tail),
    )
}

/// The q-quantile of sorted values by linear interpolation (Hyndman & Fan type 7).
fn quantile_sorted(v: &[f64], q: f64) -> f64 {
    let h = (v.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

// The complementary error function, from the `libm` crate (FreeBSD msun's s_erf.c, within
// an ulp or so): std has no stable erfc.
use libm::erfc;

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-300) || (a - b).abs() <= 1e-15
    }

    #[test]
    fn scipy_documentation_example() {
        // scipy.stats.mannwhitneyu's docstring: males vs females, exact.
        let males = [19.0, 22.0, 16.0, 29.0, 24.0];
        let females = [20.0, 11.0, 17.0, 12.0];
        let r = mann_whitney_u(&males, &females);
        assert_eq!(r.u, 17.0);
        assert_eq!(r.method, Method::Exact);
        // U = 17 of 20: P(U ≤ 3) = 7/126 (arrangements with U ∈ {0,1,2,3}: 1+1+2+3).
        assert!(close(r.p, 2.0 * 7.0 / 126.0, 1e-14), "{}", r.p);
        assert!(close(r.p, 0.1111111111111111, 1e-14));
        assert_eq!(mann_whitney_u(&females, &males).u, 3.0);
    }

    #[test]
    fn exact_frequencies_are_the_gaussian_binomial() {
        // [4 choose 2]_q = 1 + q + 2q² + q³ + q⁴.
        assert_eq!(u_frequencies_i128(2, 2, 4), vec![1, 1, 2, 1, 1]);
        // [5 choose 2]_q = 1 + q + 2q² + 2q³ + 2q⁴ + q⁵ + q⁶.
        assert_eq!(u_frequencies_i128(2, 3, 6), vec![1, 1, 2, 2, 2, 1, 1]);
        // Sum over all u is C(m+n, m).
        let all: i128 = u_frequencies_i128(4, 7, 28).iter().sum();
        assert_eq!(all, 330);
        let f: Vec<f64> = u_frequencies_f64(4, 7, 28);
        assert_eq!(f.iter().sum::<f64>(), 330.0);
        assert_eq!(binomial_i128(10, 3), Some(120));
    }

    #[test]
    fn complete_separation_small() {
        // 3 vs 3, every x above every y: U = 9, p = 2 / C(6,3) = 0.1.
        let r = mann_whitney_u(&[4.0, 5.0, 6.0], &[1.0, 2.0, 3.0]);
        assert_eq!((r.u, r.method), (9.0, Method::Exact));
        assert!(close(r.p, 0.1, 1e-14));
        // One value each: U = 1 or 0, p = 1 (2 × P(U ≤ 0) = 2 × ½).
        let r = mann_whitney_u(&[2.0], &[1.0]);
        assert_eq!((r.u, r.p), (1.0, 1.0));
    }

    #[test]
    fn ties_use_the_asymptotic_path() {
        // Pooled ranks: 1, 2.5, 2.5, 4 — x = {1, 2}: ranks 1 + 2.5, U₁ = 3.5 − 3 = 0.5.
        let r = mann_whitney_u(&[1.0, 2.0], &[2.0, 3.0]);
        assert_eq!(r.method, Method::Asymptotic);
        assert_eq!(r.u, 0.5);
        // σ² = 4/12 · (5 − 6/12) = 1.5; z = (3.5 − 2 − 0.5)/√1.5; p = erfc(z/√2).
        let z = 1.0 / 1.5f64.sqrt();
        assert!(close(r.p, erfc(z / std::f64::consts::SQRT_2), 1e-15));
        assert!(close(r.p, 0.4142161782425252, 1e-14)); // SciPy's
                                                        // −0.0 and 0.0 are a tie.
        assert_eq!(mann_whitney_u(&[-0.0], &[0.0]).method, Method::Asymptotic);
    }

    #[test]
    fn all_equal_gives_p_one() {
        let r = mann_whitney_u(&[3.0; 5], &[3.0; 7]);
        assert_eq!(r.method, Method::Asymptotic);
        assert_eq!((r.u, r.p), (17.5, 1.0));
    }

    #[test]
    fn large_samples_are_asymptotic() {
        let x: Vec<f64> = (0..9).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..9).map(|i| i as f64 + 0.5).collect();
        let r = mann_whitney_u(&x, &y);
        assert_eq!(r.method, Method::Asymptotic);
        // x ranks 1, 3, …, 17: R₁ = 81, U₁ = 81 − 45 = 36; U = 45, σ² = 81·19/12.
        assert_eq!(r.u, 36.0);
        let z = (45.0 - 40.5 - 0.5) / (81.0 * 19.0 / 12.0f64).sqrt();
        assert!(close(r.p, erfc(z / std::f64::consts::SQRT_2), 1e-15));
        assert!(close(r.p, 0.7239320396139757, 1e-14)); // SciPy's
                                                        // With 8 values in one sample it stays exact.
        assert_eq!(mann_whitney_u(&x[..8], &y).method, Method::Exact);
    }

    #[test]
    fn empty_or_nan_give_nan() {
        assert!(mann_whitney_u(&[], &[1.0]).p.is_nan());
        assert!(mann_whitney_u(&[1.0], &[]).u.is_nan());
        assert!(mann_whitney_u(&[f64::NAN], &[1.0]).p.is_nan());
        assert!(a12(&[], &[1.0]).is_nan());
    }

    #[test]
    fn erfc_known_values() {
        // scipy.special.erfc's values.
        let known = [
            (0.0, 1.0),
            (0.5, 0.4795001221869535),
            (1.0, 0.15729920705028516),
            (2.0, 0.004677734981047266),
            (5.0, 1.5374597944280347e-12),
            (10.0, 2.0884875837625446e-45),
            (-1.0, 1.8427007929497148),
        ];
        for (x, e) in known {
            assert!(close(erfc(x), e, 1e-14), "erfc({x}) = {} not {e}", erfc(x));
        }
        assert_eq!(erfc(f64::INFINITY), 0.0);
        assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
    }

    #[test]
    fn a12_counts_ties_half() {
        assert_eq!(a12(&[4.0, 5.0], &[1.0, 2.0]), 1.0);
        assert_eq!(a12(&[1.0, 2.0], &[4.0, 5.0]), 0.0);
        assert_eq!(a12(&[1.0, 2.0], &[2.0, 3.0]), 0.125);
        assert_eq!(a12(&[3.0; 4], &[3.0; 3]), 0.5);
        // x = {1, 3}, y = {2}: one win, one loss.
        assert_eq!(a12(&[1.0, 3.0], &[2.0]), 0.5);
        // A12 = U₁ / (n₁n₂).
        let x = [0.3, 1.2, 5.0, 2.2, 2.2];
        let y = [1.2, 0.1, 4.0, 2.2];
        assert_eq!(a12(&x, &y), mann_whitney_u(&x, &y).u / 20.0);
    }

    #[test]
    fn a12_magnitudes() {
        assert_eq!(a12_magnitude(0.5), "negligible");
        assert_eq!(a12_magnitude(0.559), "negligible");
        assert_eq!(a12_magnitude(0.441), "negligible");
        assert_eq!(a12_magnitude(0.56), "small");
        assert_eq!(a12_magnitude(14.0 / 25.0), "small");
        assert_eq!(a12_magnitude(0.44), "small");
        assert_eq!(a12_magnitude(11.0 / 25.0), "small");
        assert_eq!(a12_magnitude(0.64), "medium");
        assert_eq!(a12_magnitude(0.36), "medium");
        assert_eq!(a12_magnitude(0.71), "large");
        assert_eq!(a12_magnitude(0.29), "large");
        assert_eq!(a12_magnitude(1.0), "large");
        assert_eq!(a12_magnitude(0.0), "large");
        assert_eq!(a12_magnitude(f64::NAN), "nan");
    }

    #[test]
    fn holm_by_hand() {
        // Sorted 0.01, 0.02, 0.03, 0.04 → ×4, ×3, ×2, ×1 = 0.04, 0.06, 0.06, 0.04 → running
        // max 0.04, 0.06, 0.06, 0.06.
        let adj = holm(&[0.03, 0.01, 0.04, 0.02]);
        let want = [0.06, 0.04, 0.06, 0.06];
        for (a, w) in adj.iter().zip(want) {
            assert!(close(*a, w, 1e-15), "{adj:?}");
        }
        // Capped at 1; equal p-values get equal adjusted values.
        assert_eq!(holm(&[0.5, 0.5, 0.9]), vec![1.0, 1.0, 1.0]);
        assert_eq!(holm(&[0.1, 0.1]), vec![0.2, 0.2]);
        assert_eq!(holm(&[0.2]), vec![0.2]);
        assert!(holm(&[]).is_empty());
        // NaN left out of the family.
        let adj = holm(&[0.01, f64::NAN, 0.02]);
        assert!(adj[1].is_nan());
        assert_eq!((adj[0], adj[2]), (0.02, 0.02));
    }

    #[test]
    fn spread_values() {
        assert_eq!(spread(&[0.2, 0.2]), 0.0);
        assert!(spread(&[0.0, 0.0]).is_nan());
        assert!((spread(&[0.1, 0.2, 0.3]) - 1.0).abs() < 1e-12);
        assert!((spread(&[-0.1, -0.2, -0.3]) - 1.0).abs() < 1e-12);
        assert_eq!(spread(&[-0.1, 0.0, 0.1]), f64::INFINITY);
        assert!(spread(&[]).is_nan());
    }

    #[test]
    fn median_values() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn bootstrap_is_reproducible_and_sensible() {
        let x: Vec<f64> = (0..25).map(|i| ((i * 7919) % 101) as f64 / 10.0).collect();
        let a = bootstrap_median_ci(&x, 0.95, 2000, 42);
        assert_eq!(a, bootstrap_median_ci(&x, 0.95, 2000, 42));
        assert_ne!(a, bootstrap_median_ci(&x, 0.95, 2000, 43));
        let m = median(&x);
        assert!(a.0 <= m && m <= a.1, "{a:?} around {m}");
        let narrow = bootstrap_median_ci(&x, 0.5, 2000, 42);
        assert!(a.0 <= narrow.0 && narrow.1 <= a.1);
        // A constant sample: a point.
        assert_eq!(bootstrap_median_ci(&[2.0; 5], 0.95, 100, 1), (2.0, 2.0));
        assert!(bootstrap_median_ci(&[], 0.95, 100, 1).0.is_nan());
        assert!(bootstrap_median_ci(&x, 1.0, 100, 1).0.is_nan());
        assert!(bootstrap_median_ci(&x, 0.95, 0, 1).0.is_nan());
    }

    #[test]
    fn quantile_interpolates() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&v, 0.0), 1.0);
        assert_eq!(quantile_sorted(&v, 1.0), 4.0);
        assert_eq!(quantile_sorted(&v, 0.5), 2.5);
        assert_eq!(quantile_sorted(&[7.0], 0.3), 7.0);
    }
}
