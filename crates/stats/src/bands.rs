//! Band statistics across runs (paper §4, Fig. 3): per generation, the median, the
//! interquartile range (the dark band) and the min–max range (the light band).

use serde::Serialize;

/// Five-number summary of one generation's values across runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Band {
    /// How many values (runs) it summarises.
    pub n: usize,
    pub min: f64,
    /// First quartile (25 %).
    pub q1: f64,
    pub median: f64,
    /// Third quartile (75 %).
    pub q3: f64,
    pub max: f64,
}

/// The `p`-quantile (0 ≤ p ≤ 1) of ascending `sorted` values by linear interpolation
/// between closest ranks — numpy's default (`method="linear"`), Hyndman & Fan type 7:
/// h = (n − 1)·p, q = x[⌊h⌋] + (h − ⌊h⌋)·(x[⌊h⌋ + 1] − x[⌊h⌋]). None when empty.
pub fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The band of `values` (any order; NaN and infinite values are left out, as a run that
/// produced one has no meaningful value). Quartiles as in [`quantile`]. None when no
/// finite value is left.
pub fn band(values: &[f64]) -> Option<Band> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p| quantile(&v, p).expect("not empty");
    Some(Band {
        n: v.len(),
        min: v[0],
        q1: q(0.25),
        median: q(0.5),
        q3: q(0.75),
        max: v[v.len() - 1],
    })
}

/// Bands per generation of several runs' series: `runs[r]` holds run r's
/// (generation, value) pairs. Runs may have different lengths (runs still in progress);
/// each generation is summarised over the runs that have it. Ascending generations.
pub fn bands_per_generation(runs: &[Vec<(usize, f64)>]) -> Vec<(usize, Band)> {
    let mut by_gen: std::collections::BTreeMap<usize, Vec<f64>> = Default::default();
    for run in runs {
        for &(g, x) in run {
            by_gen.entry(g).or_default().push(x);
        }
    }
    by_gen
        .into_iter()
        .filter_map(|(g, v)| band(&v).map(|b| (g, b)))
        .collect()
}

/// Median of `values` (finite ones; same method as [`band`]); None when none is finite.
pub fn median(values: &[f64]) -> Option<f64> {
    band(values).map(|b| b.median)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn quartiles_match_numpy_linear() {
        // numpy.percentile([1, 2, 3, 4], [25, 50, 75]) == [1.75, 2.5, 3.25]
        let b = band(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!((b.n, b.min, b.max), (4, 1.0, 4.0));
        assert!(
            close(b.q1, 1.75) && close(b.median, 2.5) && close(b.q3, 3.25),
            "{b:?}"
        );
        // numpy.percentile([0, 10, 20, 30, 100], [25, 50, 75]) == [10, 20, 30]
        let b = band(&[100.0, 0.0, 20.0, 10.0, 30.0]).unwrap();
        assert!(close(b.q1, 10.0) && close(b.median, 20.0) && close(b.q3, 30.0));
        // numpy.percentile([-1, 0.5, 2], 25) == -0.25
        assert!(close(band(&[2.0, -1.0, 0.5]).unwrap().q1, -0.25));
    }

    #[test]
    fn one_value_is_every_statistic_and_nothing_is_none() {
        let b = band(&[0.3]).unwrap();
        assert_eq!(
            (b.min, b.q1, b.median, b.q3, b.max),
            (0.3, 0.3, 0.3, 0.3, 0.3)
        );
        assert_eq!(band(&[]), None);
        assert_eq!(band(&[f64::NAN, f64::INFINITY]), None);
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn non_finite_values_are_left_out() {
        let b = band(&[1.0, f64::NAN, 3.0]).unwrap();
        assert_eq!((b.n, b.median), (2, 2.0));
    }

    #[test]
    fn ragged_runs_are_summarised_per_generation() {
        let runs = vec![
            vec![(0, 1.0), (1, 2.0), (2, 3.0)],
            vec![(0, 3.0), (1, 4.0)],
            vec![(0, 2.0)],
        ];
        let b = bands_per_generation(&runs);
        assert_eq!(b.len(), 3);
        assert_eq!(b[0].0, 0);
        assert_eq!(
            (b[0].1.n, b[0].1.median, b[0].1.min, b[0].1.max),
            (3, 2.0, 1.0, 3.0)
        );
        assert_eq!((b[1].1.n, b[1].1.median), (2, 3.0));
        assert_eq!((b[2].0, b[2].1.n, b[2].1.q1, b[2].1.q3), (2, 1, 3.0, 3.0));
    }
}
