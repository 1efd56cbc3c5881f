//! Crowding distance (Deb et al. 2002, §III-B): how much room a point has in its front.

use super::Sense;

/// Crowding distance of each point of `front` (indices into `points`), in `front`'s order.
///
/// Per objective, the front is sorted by value (ties by index); the two extremes get
/// `f64::INFINITY` and every inner point adds the gap between its neighbours divided by the
/// objective's range over the front. An objective whose range is 0 (or not finite)
/// contributes nothing, extremes included. A front of at most 2 points is all infinite.
/// The distance does not depend on the senses; they only give the objective count.
pub fn crowding_distance(
    points: &[impl AsRef<[f64]>],
    front: &[usize],
    senses: &[Sense],
) -> Vec<f64> {
    let n = front.len();
    if n <= 2 {
        return vec![f64::INFINITY; n];
    }
    let mut distance = vec![0.0; n];
    // Positions into `front`, re-sorted per objective.
    let mut order: Vec<usize> = (0..n).collect();
    for m in 0..senses.len() {
        let value = |pos: usize| points[front[pos]].as_ref()[m];
        order.sort_by(|&a, &b| value(a).total_cmp(&value(b)).then(front[a].cmp(&front[b])));
        let (lo, hi) = (value(order[0]), value(order[n - 1]));
        let range = hi - lo;
        if !(range > 0.0 && range.is_finite()) {
            continue;
        }
        distance[order[0]] = f64::INFINITY;
        distance[order[n - 1]] = f64::INFINITY;
        for w in order.windows(3) {
            distance[w[1]] += (value(w[2]) - value(w[0])) / range;
        }
    }
    distance
}

#[cfg(test)]
mod tests {
    use super::*;
    use Sense::{Maximize as Max, Minimize as Min};

    const INF: f64 = f64::INFINITY;

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!(x == y || (x - y).abs() < 1e-12, "{a:?} != {b:?}");
        }
    }

    #[test]
    fn small_fronts_are_infinite() {
        let pts = [[0.0, 1.0], [1.0, 0.0]];
        assert!(crowding_distance(&pts, &[], &[Min, Min]).is_empty());
        assert_eq!(crowding_distance(&pts, &[1], &[Min, Min]), vec![INF]);
        assert_eq!(
            crowding_distance(&pts, &[0, 1], &[Min, Min]),
            vec![INF, INF]
        );
    }

    #[test]
    fn five_point_front_by_hand() {
        // Staircase x = 0, 1, 3, 6, 10 (range 10), y = 10, 8, 3, 2, 0 (range 10).
        // 1: (3-0)/10 + (10-3)/10 = 0.3 + 0.7 = 1.0
        // 2: (6-1)/10 + (8-2)/10  = 0.5 + 0.6 = 1.1
        // 3: (10-3)/10 + (3-0)/10 = 0.7 + 0.3 = 1.0
        let pts = [[0.0, 10.0], [1.0, 8.0], [3.0, 3.0], [6.0, 2.0], [10.0, 0.0]];
        let d = crowding_distance(&pts, &[0, 1, 2, 3, 4], &[Min, Min]);
        close(&d, &[INF, 1.0, 1.1, 1.0, INF]);
        // A sub-front is normalised by its own ranges, output in `front`'s order:
        // {3 (6,2), 0 (0,10), 2 (3,3)}: 2 gets (6-0)/6 + (10-2)/8 = 2.
        let d = crowding_distance(&pts, &[3, 0, 2], &[Min, Min]);
        close(&d, &[INF, INF, 2.0]);
    }

    #[test]
    fn unequal_ranges_are_normalised() {
        // x range 4, y range 2 (a max/min mix: senses do not change distances).
        // Points in x order: 0 (0,0) 2 (1,1) 1 (2,1.5) 3 (4,2); y is sorted the same way.
        // 2: (2-0)/4 + (1.5-0)/2 = 0.5 + 0.75 = 1.25
        // 1: (4-1)/4 + (2-1)/2   = 0.75 + 0.5 = 1.25
        let pts = vec![
            vec![0.0, 0.0],
            vec![2.0, 1.5],
            vec![1.0, 1.0],
            vec![4.0, 2.0],
        ];
        let d = crowding_distance(&pts, &[0, 1, 2, 3], &[Max, Min]);
        close(&d, &[INF, 1.25, 1.25, INF]);
    }

    #[test]
    fn zero_range_objective_contributes_nothing() {
        // y is constant; only x counts: x = 0, 1, 4 -> middle gets (4-0)/4 = 1.
        let pts = [[0.0, 7.0], [1.0, 7.0], [4.0, 7.0]];
        close(
            &crowding_distance(&pts, &[0, 1, 2], &[Min, Min]),
            &[INF, 1.0, INF],
        );
        // All points equal: every objective has zero range, all distances 0.
        let same = [[1.0, 1.0]; 4];
        close(
            &crowding_distance(&same, &[0, 1, 2, 3], &[Min, Min]),
            &[0.0; 4],
        );
    }

    #[test]
    fn ties_at_the_extreme_go_to_the_lowest_index() {
        // Points 0 and 1 share the smallest x; index 0 is the extreme, 1 is inner.
        // Single objective: 1 gets (5-0)/5 = 1.
        let pts = [[0.0], [0.0], [5.0]];
        close(
            &crowding_distance(&pts, &[0, 1, 2], &[Min]),
            &[INF, 1.0, INF],
        );
    }
}
