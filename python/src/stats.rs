//! The statistics of modevo_stats (docs/statistics.md): tests, effect sizes, medians and
//! their intervals, with SciPy's refusals.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Refuses what SciPy refuses: an empty sample or a NaN.
fn stats_sample(name: &str, x: &[f64]) -> PyResult<()> {
    if x.is_empty() {
        return Err(PyValueError::new_err(format!("`{name}` must not be empty")));
    }
    if x.iter().any(|v| v.is_nan()) {
        return Err(PyValueError::new_err(format!(
            "`{name}` must not contain NaNs"
        )));
    }
    Ok(())
}

/// The two-sided Mann–Whitney U test (modevo_stats, docs/statistics.md): `(u, p, method)`
/// with `u` the statistic of `x` and `method` "exact" or "asymptotic", as
/// `scipy.stats.mannwhitneyu(x, y)` with its defaults. ValueError for an empty sample or a
/// NaN.
#[pyfunction]
pub(crate) fn stats_mannwhitneyu(x: Vec<f64>, y: Vec<f64>) -> PyResult<(f64, f64, &'static str)> {
    stats_sample("x", &x)?;
    stats_sample("y", &y)?;
    let r = modevo_stats::mann_whitney_u(&x, &y);
    Ok((r.u, r.p, r.method.as_str()))
}

/// The Vargha–Delaney A12 effect size of `x` over `y`: P(X > Y) + ½ P(X = Y).
#[pyfunction]
pub(crate) fn stats_a12(x: Vec<f64>, y: Vec<f64>) -> PyResult<f64> {
    stats_sample("x", &x)?;
    stats_sample("y", &y)?;
    Ok(modevo_stats::a12(&x, &y))
}

/// "negligible", "small", "medium" or "large": Vargha & Delaney's magnitude of an A12
/// (|A − 0.5| from 0.06, 0.14, 0.21).
#[pyfunction]
pub(crate) fn stats_a12_magnitude(a: f64) -> &'static str {
    modevo_stats::a12_magnitude(a)
}

/// Holm–Bonferroni adjusted p-values, in the input order (NaN stays NaN, out of the
/// family).
#[pyfunction]
pub(crate) fn stats_holm(p: Vec<f64>) -> Vec<f64> {
    modevo_stats::holm(&p)
}

/// The median (mean of the two middle values for an even size; NaN if empty).
#[pyfunction]
pub(crate) fn stats_median(x: Vec<f64>) -> f64 {
    modevo_stats::median(&x)
}

/// A seeded percentile-bootstrap confidence interval `(low, high)` of the median of `x`.
#[pyfunction]
#[pyo3(signature = (x, level = 0.95, resamples = 10000, seed = 0))]
pub(crate) fn stats_bootstrap_median_ci(
    x: Vec<f64>,
    level: f64,
    resamples: usize,
    seed: u64,
) -> PyResult<(f64, f64)> {
    stats_sample("x", &x)?;
    if !(level > 0.0 && level < 1.0) {
        return Err(PyValueError::new_err("`level` must be in (0, 1)"));
    }
    if resamples == 0 {
        return Err(PyValueError::new_err("`resamples` must be positive"));
    }
    Ok(modevo_stats::bootstrap_median_ci(
        &x, level, resamples, seed,
    ))
}
