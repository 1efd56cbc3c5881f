//! Pareto dominance and the fast non-dominated sort of Deb et al. (2002).

use super::Sense;

/// Whether `a` Pareto-dominates `b`: no worse in every objective and strictly better in at
/// least one. Equal points do not dominate each other.
///
/// Panics if `a`, `b` and `senses` differ in length.
pub fn dominates(a: &[f64], b: &[f64], senses: &[Sense]) -> bool {
    assert_eq!(a.len(), senses.len(), "objective count differs from senses");
    assert_eq!(b.len(), senses.len(), "objective count differs from senses");
    let mut strictly_better = false;
    for ((&x, &y), &s) in a.iter().zip(b).zip(senses) {
        if s.better(y, x) {
            return false;
        }
        strictly_better |= s.better(x, y);
    }
    strictly_better
}

/// Splits the population into Pareto fronts: front 0 holds the non-dominated points, front
/// k the points dominated only by points of fronts < k. Indices are ascending within each
/// front, so the result depends only on the input. An empty population gives no fronts.
///
/// O(M N²) as in Deb 2002. Panics if a point's length differs from `senses`.
pub fn fast_non_dominated_sort(points: &[impl AsRef<[f64]>], senses: &[Sense]) -> Vec<Vec<usize>> {
    let n = points.len();
    debug_assert!(
        points
            .iter()
            .all(|p| p.as_ref().iter().all(|v| !v.is_nan())),
        "NaN objective"
    );
    // dominated_by[p]: points p dominates; count[q]: how many points dominate q.
    let mut dominated_by: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut count = vec![0usize; n];
    for p in 0..n {
        for q in (p + 1)..n {
            let (a, b) = (points[p].as_ref(), points[q].as_ref());
            if dominates(a, b, senses) {
                dominated_by[p].push(q);
                count[q] += 1;
            } else if dominates(b, a, senses) {
                dominated_by[q].push(p);
                count[p] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| count[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &p in &current {
            for &q in &dominated_by[p] {
                count[q] -= 1;
                if count[q] == 0 {
                    next.push(q);
                }
            }
        }
        next.sort_unstable();
        fronts.push(current);
        current = next;
    }
    fronts
}

/// Rank (front number) of every point, from the fronts of a population of `n` points.
pub fn ranks_from_fronts(fronts: &[Vec<usize>], n: usize) -> Vec<usize> {
    let mut rank = vec![usize::MAX; n];
    for (k, front) in fronts.iter().enumerate() {
        for &i in front {
            rank[i] = k;
        }
    }
    debug_assert!(
        rank.iter().all(|&r| r != usize::MAX),
        "fronts do not cover 0..n"
    );
    rank
}

#[cfg(test)]
mod tests {
    use super::*;
    use Sense::{Maximize as Max, Minimize as Min};

    #[test]
    fn equal_points_do_not_dominate() {
        let a = [1.0, 2.0];
        assert!(!dominates(&a, &a, &[Min, Min]));
        assert!(!dominates(&a, &a, &[Max, Min]));
    }

    #[test]
    fn dominance_needs_one_strict_improvement() {
        assert!(dominates(&[1.0, 2.0], &[1.0, 3.0], &[Min, Min]));
        assert!(!dominates(&[1.0, 3.0], &[1.0, 2.0], &[Min, Min]));
        // Trade-off: neither dominates.
        assert!(!dominates(&[1.0, 3.0], &[2.0, 2.0], &[Min, Min]));
        assert!(!dominates(&[2.0, 2.0], &[1.0, 3.0], &[Min, Min]));
        // Maximising the second objective turns the trade-off into dominance.
        assert!(dominates(&[1.0, 3.0], &[2.0, 2.0], &[Min, Max]));
        assert!(!dominates(&[2.0, 2.0], &[1.0, 3.0], &[Min, Max]));
    }

    #[test]
    #[should_panic(expected = "objective count")]
    fn dominance_checks_lengths() {
        dominates(&[1.0], &[1.0, 2.0], &[Min, Min]);
    }

    #[test]
    fn sort_minimise_minimise_by_hand() {
        // 0 (1,5) 1 (2,3) 2 (4,1): non-dominated staircase.
        // 5 (2,3): duplicate of 1, so neither dominates the other: same front.
        // 3 (3,4): dominated by 1 and 5 -> front 1.
        // 4 (5,5): dominated by 0 (1<5, 5=5), 1, 2, 5 and 3 -> front 2.
        let pts = [
            [1.0, 5.0],
            [2.0, 3.0],
            [4.0, 1.0],
            [3.0, 4.0],
            [5.0, 5.0],
            [2.0, 3.0],
        ];
        let fronts = fast_non_dominated_sort(&pts, &[Min, Min]);
        assert_eq!(fronts, vec![vec![0, 1, 2, 5], vec![3], vec![4]]);
        assert_eq!(ranks_from_fronts(&fronts, 6), vec![0, 0, 0, 1, 2, 0]);
    }

    #[test]
    fn sort_mixed_senses_by_hand() {
        // Minimise cost (x), maximise speed (y).
        // 0 (1,1) 1 (2,3) 2 (3,4): staircase, front 0.
        // 3 (2,2): dominated by 1 (same cost, faster). 4 (3,3): dominated by 1 and 2.
        // 5 (4,1): dominated by 0, 3, 4 (needs front 1 gone) -> front 2.
        let pts = vec![
            vec![1.0, 1.0],
            vec![2.0, 3.0],
            vec![3.0, 4.0],
            vec![2.0, 2.0],
            vec![3.0, 3.0],
            vec![4.0, 1.0],
        ];
        let fronts = fast_non_dominated_sort(&pts, &[Min, Max]);
        assert_eq!(fronts, vec![vec![0, 1, 2], vec![3, 4], vec![5]]);
        // Same points, both maximised. 2 (3,4) and 5 (4,1, largest x) are non-dominated.
        // 4 (3,3): dominated by 2 only -> front 1. 1 (2,3): by 2 and 4 -> front 2.
        // 3 (2,2): by 1, 2, 4 -> front 3. 0 (1,1): by everyone -> front 4.
        let fronts = fast_non_dominated_sort(&pts, &[Max, Max]);
        assert_eq!(fronts, vec![vec![2, 5], vec![4], vec![1], vec![3], vec![0]]);
    }

    #[test]
    fn sort_empty_and_single() {
        let none: [[f64; 2]; 0] = [];
        assert!(fast_non_dominated_sort(&none, &[Min, Min]).is_empty());
        assert_eq!(
            fast_non_dominated_sort(&[[0.0, 0.0]], &[Min, Min]),
            vec![vec![0]]
        );
    }
}
