//! Exact two-objective hypervolume.

use super::Sense;

/// Area dominated by `points` and bounded by `reference`, for two objectives with any senses
/// (maximised objectives are negated). Only points strictly better than the reference in
/// both objectives count; dominated and duplicate points add nothing, NaN points are ignored.
///
/// O(N log N): sort by the first objective and sweep the staircase.
/// Panics unless `senses` has length 2 and every point has 2 objectives.
pub fn hypervolume_2d(points: &[impl AsRef<[f64]>], senses: &[Sense], reference: [f64; 2]) -> f64 {
    assert_eq!(senses.len(), 2, "hypervolume_2d needs exactly two senses");
    let r = [
        senses[0].to_min(reference[0]),
        senses[1].to_min(reference[1]),
    ];
    let mut q: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let p = p.as_ref();
            assert_eq!(p.len(), 2, "hypervolume_2d needs two objectives per point");
            [senses[0].to_min(p[0]), senses[1].to_min(p[1])]
        })
        .filter(|p| p[0] < r[0] && p[1] < r[1])
        .collect();
    q.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut area = 0.0;
    let mut ceiling = r[1];
    for p in q {
        if p[1] < ceiling {
            area += (r[0] - p[0]) * (ceiling - p[1]);
            ceiling = p[1];
        }
    }
    area
}

#[cfg(test)]
mod tests {
    use super::*;
    use Sense::{Maximize as Max, Minimize as Min};

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    #[test]
    fn staircase_by_hand() {
        // Slabs left to right: (1-0.2)*(1-0.8) + (1-0.5)*(0.8-0.5) + (1-0.8)*(0.5-0.2)
        //                    = 0.16 + 0.15 + 0.06 = 0.37
        let pts = [[0.2, 0.8], [0.5, 0.5], [0.8, 0.2]];
        close(hypervolume_2d(&pts, &[Min, Min], [1.0, 1.0]), 0.37);
    }

    #[test]
    fn dominated_duplicate_and_outside_points_add_nothing() {
        let pts = vec![
            vec![0.2, 0.8],
            vec![0.5, 0.5],
            vec![0.8, 0.2],
            vec![0.6, 0.6], // dominated by (0.5, 0.5)
            vec![0.5, 0.5], // duplicate
            vec![1.0, 0.1], // on the reference in x: not strictly better
            vec![0.1, 1.5], // beyond the reference in y
            vec![f64::NAN, 0.1],
        ];
        close(hypervolume_2d(&pts, &[Min, Min], [1.0, 1.0]), 0.37);
    }

    #[test]
    fn single_point_and_empty() {
        close(hypervolume_2d(&[[0.0, 0.0]], &[Min, Min], [2.0, 3.0]), 6.0);
        let none: [[f64; 2]; 0] = [];
        assert_eq!(hypervolume_2d(&none, &[Min, Min], [1.0, 1.0]), 0.0);
    }

    #[test]
    fn max_min_mix_by_hand() {
        // Maximise speed x, minimise cost y; reference (0 speed, 10 cost).
        // Points (speed, cost): (2,1) (5,4) (8,8) form a staircase; (4,6) is dominated by
        // (5,4); (-1,0) is slower than the reference.
        // Negated x: (-2,1) (-5,4) (-8,8), reference (0,10). Sweep in -x order:
        //   (-8,8): (0+8)*(10-8) = 16
        //   (-5,4): (0+5)*(8-4)  = 20
        //   (-2,1): (0+2)*(4-1)  = 6          total 42
        let pts = [[2.0, 1.0], [5.0, 4.0], [8.0, 8.0], [4.0, 6.0], [-1.0, 0.0]];
        close(hypervolume_2d(&pts, &[Max, Min], [0.0, 10.0]), 42.0);
        // Same in max/max form: cost becomes -cost with reference -10.
        let flipped: Vec<[f64; 2]> = pts.iter().map(|p| [p[0], -p[1]]).collect();
        close(hypervolume_2d(&flipped, &[Max, Max], [0.0, -10.0]), 42.0);
    }
}
