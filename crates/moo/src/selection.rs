//! Parent selection (crowded binary tournament) and elitist survival (Deb et al. 2002).

use std::cmp::Ordering;

use rand::Rng;

use super::{crowding_distance, fast_non_dominated_sort, ranks_from_fronts, Sense};

/// Front rank and crowding distance of every member of a population: what the crowded
/// comparison operator of NSGA-II needs.
#[derive(Clone, Debug, PartialEq)]
pub struct RankCrowding {
    /// Front number, 0 for the non-dominated points.
    pub rank: Vec<usize>,
    /// Crowding distance within the point's own front.
    pub crowding: Vec<f64>,
}

impl RankCrowding {
    /// Sorts the population into fronts and computes crowding distances per front.
    pub fn new(points: &[impl AsRef<[f64]>], senses: &[Sense]) -> Self {
        let fronts = fast_non_dominated_sort(points, senses);
        Self::from_fronts(points, &fronts, senses)
    }

    /// Same as [`RankCrowding::new`] when the fronts are already known.
    pub fn from_fronts(
        points: &[impl AsRef<[f64]>],
        fronts: &[Vec<usize>],
        senses: &[Sense],
    ) -> Self {
        let n = points.len();
        let mut crowding = vec![0.0; n];
        for front in fronts {
            for (&i, d) in front.iter().zip(crowding_distance(points, front, senses)) {
                crowding[i] = d;
            }
        }
        Self {
            rank: ranks_from_fronts(fronts, n),
            crowding,
        }
    }

    /// Population size.
    pub fn len(&self) -> usize {
        self.rank.len()
    }

    /// Whether the population is empty.
    pub fn is_empty(&self) -> bool {
        self.rank.is_empty()
    }
}

/// Deb's crowded comparison: `Less` when `i` is better than `j` (lower rank, then larger
/// crowding distance), `Equal` when neither is.
pub fn crowded_compare(rc: &RankCrowding, i: usize, j: usize) -> Ordering {
    rc.rank[i]
        .cmp(&rc.rank[j])
        .then_with(|| rc.crowding[j].total_cmp(&rc.crowding[i]))
}

/// Binary tournament with the crowded comparison: draws two distinct members (the same one
/// twice only if the population has one member) and returns the better one's index; a tie
/// is settled by a fair coin from `rng`. Panics on an empty population.
pub fn crowded_tournament(rc: &RankCrowding, rng: &mut impl Rng) -> usize {
    let n = rc.len();
    assert!(n > 0, "tournament on an empty population");
    if n == 1 {
        return 0;
    }
    let i = rng.random_range(0..n);
    let j = (i + rng.random_range(1..n)) % n;
    match crowded_compare(rc, i, j) {
        Ordering::Less => i,
        Ordering::Greater => j,
        Ordering::Equal => {
            if rng.random_bool(0.5) {
                i
            } else {
                j
            }
        }
    }
}

/// Elitist (μ+λ) survival: indices of the `mu` points kept from `points` (parents and
/// offspring together). Whole fronts are taken in rank order while they fit; the front that
/// does not fit is cut by descending crowding distance, ties to the lower index. The result
/// is in ascending index order; if `mu` ≥ the population size, everyone survives.
pub fn survive(points: &[impl AsRef<[f64]>], senses: &[Sense], mu: usize) -> Vec<usize> {
    let mut kept = Vec::with_capacity(mu.min(points.len()));
    for front in fast_non_dominated_sort(points, senses) {
        let room = mu - kept.len();
        if room == 0 {
            break;
        }
        if front.len() <= room {
            kept.extend_from_slice(&front);
        } else {
            let d = crowding_distance(points, &front, senses);
            let mut order: Vec<usize> = (0..front.len()).collect();
            // `front` is ascending, so ties in distance fall back to the lower index.
            order.sort_by(|&a, &b| d[b].total_cmp(&d[a]).then(a.cmp(&b)));
            kept.extend(order[..room].iter().map(|&pos| front[pos]));
            break;
        }
    }
    kept.sort_unstable();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use Sense::{Maximize as Max, Minimize as Min};

    const INF: f64 = f64::INFINITY;

    #[test]
    fn rank_crowding_by_hand() {
        // Front 0: 0 (0,4) 1 (1,2) 2 (4,0). 3 (2,3) is dominated by 1 only: front 1.
        // 4 (3,3) is dominated by 1 and 3: front 2.
        // Crowding of 1 in front 0: (4-0)/4 + (4-0)/4 = 2.
        let pts = [[0.0, 4.0], [1.0, 2.0], [4.0, 0.0], [2.0, 3.0], [3.0, 3.0]];
        let rc = RankCrowding::new(&pts, &[Min, Min]);
        assert_eq!(rc.rank, vec![0, 0, 0, 1, 2]);
        assert_eq!(rc.crowding, vec![INF, 2.0, INF, INF, INF]);
        assert_eq!(rc.len(), 5);
        assert_eq!(crowded_compare(&rc, 1, 3), Ordering::Less);
        assert_eq!(crowded_compare(&rc, 0, 1), Ordering::Less);
        assert_eq!(crowded_compare(&rc, 0, 2), Ordering::Equal);
        assert_eq!(crowded_compare(&rc, 4, 3), Ordering::Greater);
    }

    #[test]
    fn tournament_prefers_lower_rank() {
        // Two members: 0 non-dominated, 1 dominated. Every tournament compares both.
        let rc = RankCrowding::new(&[[0.0, 0.0], [1.0, 1.0]], &[Min, Min]);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            assert_eq!(crowded_tournament(&rc, &mut rng), 0);
        }
    }

    #[test]
    fn tournament_prefers_larger_crowding_within_a_front() {
        let rc = RankCrowding {
            rank: vec![0, 0],
            crowding: vec![0.5, 1.5],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..100 {
            assert_eq!(crowded_tournament(&rc, &mut rng), 1);
        }
    }

    #[test]
    fn tournament_ties_use_the_rng_deterministically() {
        let rc = RankCrowding {
            rank: vec![0; 4],
            crowding: vec![1.0; 4],
        };
        let draw = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..200)
                .map(|_| crowded_tournament(&rc, &mut rng))
                .collect::<Vec<_>>()
        };
        let a = draw(3);
        assert_eq!(a, draw(3));
        // All members win sometimes.
        for k in 0..4 {
            assert!(a.contains(&k));
        }
        let one = RankCrowding {
            rank: vec![0],
            crowding: vec![INF],
        };
        assert_eq!(
            crowded_tournament(&one, &mut ChaCha8Rng::seed_from_u64(0)),
            0
        );
    }

    #[test]
    fn survival_takes_whole_fronts_then_most_crowded() {
        // Front 0: 7 (1,1) alone. Front 1: 0 (1,11) 1 (2,9) 2 (4,4) 3 (7,3) 4 (11,1), the
        // crowding test's staircase shifted by 1: distances INF, 1.0, 1.1, 1.0, INF.
        // Front 2: 5 (12,12). Front 3: 6 (13,13).
        let pts = [
            [1.0, 11.0],
            [2.0, 9.0],
            [4.0, 4.0],
            [7.0, 3.0],
            [11.0, 1.0],
            [12.0, 12.0],
            [13.0, 13.0],
            [1.0, 1.0],
        ];
        let s = [Min, Min];
        assert_eq!(survive(&pts, &s, 1), vec![7]);
        // Room for 3 of front 1: the two extremes, then the largest inner distance (2).
        assert_eq!(survive(&pts, &s, 4), vec![0, 2, 4, 7]);
        // Room for 4: 1 and 3 tie at 1.0, the lower index wins.
        assert_eq!(survive(&pts, &s, 5), vec![0, 1, 2, 4, 7]);
        assert_eq!(survive(&pts, &s, 6), vec![0, 1, 2, 3, 4, 7]);
        assert_eq!(survive(&pts, &s, 7), vec![0, 1, 2, 3, 4, 5, 7]);
        assert_eq!(survive(&pts, &s, 8), (0..8).collect::<Vec<_>>());
        assert_eq!(survive(&pts, &s, 100), (0..8).collect::<Vec<_>>());
        assert!(survive(&pts, &s, 0).is_empty());
    }

    #[test]
    fn survival_respects_senses() {
        // Maximising both: (3,3) is best, (0,0) worst.
        let pts = vec![
            vec![0.0, 0.0],
            vec![3.0, 3.0],
            vec![1.0, 2.0],
            vec![2.0, 1.0],
        ];
        assert_eq!(survive(&pts, &[Max, Max], 1), vec![1]);
        assert_eq!(survive(&pts, &[Max, Max], 3), vec![1, 2, 3]);
        assert_eq!(survive(&pts, &[Min, Min], 1), vec![0]);
    }
}
