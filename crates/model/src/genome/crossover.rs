//! Sims crossover and grafting (Sims 1994 §6; docs/genome.md §4.2–4.3). Rates (paper
//! §3.3: 35% of offspring pairs) are the caller's business.

use rand::Rng;

use super::random::random_edge;
use super::{Genome, GenomeParams, GENOME_FORMAT_VERSION};

/// Sims crossover: the parents' node lists are lined up by index and 1 or 2 crossover
/// points are drawn in `1..max(len a, len b)`. Child 1 copies node `i` from `a` before the
/// first point, from `b` between the points, from `a` after the second (child 2 the other
/// way round). A child is as long as the parent it copies after the last point (its
/// "tail" parent); where the parent of a segment has no node `i`, the tail parent's is
/// taken. Each node brings its own out-edges; an edge whose target is beyond the child's
/// last node is redirected to a uniform node (Sims: "randomly redirected"). The global
/// controller comes with node 0. Both children are garbage-collected.
pub fn crossover(a: &Genome, b: &Genome, rng: &mut impl Rng) -> (Genome, Genome) {
    let longest = a.nodes.len().max(b.nodes.len());
    let mut points = Vec::new();
    if longest >= 2 {
        let k = if longest >= 3 {
            rng.random_range(1..=2)
        } else {
            1
        };
        while points.len() < k {
            let c = rng.random_range(1..longest);
            if !points.contains(&c) {
                points.push(c);
            }
        }
        points.sort_unstable();
    }
    (child_of(a, b, &points, rng), child_of(b, a, &points, rng))
}

/// The crossover child that starts with `first` and switches parent at every point.
fn child_of(first: &Genome, second: &Genome, points: &[usize], rng: &mut impl Rng) -> Genome {
    let source = |i: usize| {
        if points.iter().filter(|&&c| c <= i).count() % 2 == 0 {
            first
        } else {
            second
        }
    };
    let tail = if points.len().is_multiple_of(2) {
        first
    } else {
        second
    };
    let len = tail.nodes.len();
    let mut nodes = Vec::with_capacity(len);
    let mut edges = Vec::new();
    for i in 0..len {
        let src = source(i);
        let src = if i < src.nodes.len() { src } else { tail };
        nodes.push(src.nodes[i].clone());
        edges.extend(src.edges.iter().filter(|e| e.from == i).cloned());
    }
    for e in &mut edges {
        if e.to >= len {
            e.to = rng.random_range(0..len);
        }
    }
    let mut child = Genome {
        format_version: GENOME_FORMAT_VERSION,
        nodes,
        edges,
        global: first.global.clone(),
        freq_range: first.freq_range,
    };
    child.gc();
    child
}

/// Sims grafting: one random edge of `a` (a new random edge from a random node if `a` has
/// none) is redirected to a copy of a random node `r` of `b` and of the subgraph of `b`
/// reachable from `r` (copied breadth-first, at most as many nodes as keep the result
/// within `params.max_nodes`; edges into nodes left out are dropped). Nodes of `a` that
/// are no longer reachable are garbage-collected. The global controller is `a`'s.
pub fn graft(a: &Genome, b: &Genome, rng: &mut impl Rng, params: &GenomeParams) -> Genome {
    let mut child = a.clone();
    let edge = if child.edges.is_empty() {
        let from = rng.random_range(0..child.nodes.len());
        child.edges.push(random_edge(rng, params, from, 0));
        child.edges.len() - 1
    } else {
        rng.random_range(0..child.edges.len())
    };
    // How many of a's nodes survive the redirection decides the room left for b's.
    let mut probe = child.clone();
    probe.edges.remove(edge);
    let kept = probe.reachable().iter().filter(|&&k| k).count();
    let room = params.max_nodes.saturating_sub(kept);
    if room == 0 || b.nodes.is_empty() {
        let mut g = a.clone();
        g.gc();
        return g;
    }

    let r = rng.random_range(0..b.nodes.len());
    let mut order = vec![r];
    let mut map = vec![usize::MAX; b.nodes.len()];
    map[r] = 0;
    let mut head = 0;
    while head < order.len() && order.len() < room {
        let i = order[head];
        head += 1;
        for e in b.edges.iter().filter(|e| e.from == i) {
            if order.len() < room && e.to < b.nodes.len() && map[e.to] == usize::MAX {
                map[e.to] = order.len();
                order.push(e.to);
            }
        }
    }
    let offset = child.nodes.len();
    for &i in &order {
        child.nodes.push(b.nodes[i].clone());
    }
    for &i in &order {
        for e in b.edges.iter().filter(|e| e.from == i) {
            if e.to < b.nodes.len() && map[e.to] != usize::MAX {
                let mut e = e.clone();
                e.from = offset + map[e.from];
                e.to = offset + map[e.to];
                child.edges.push(e);
            }
        }
    }
    child.edges[edge].to = offset;
    child.format_version = GENOME_FORMAT_VERSION;
    child.gc();
    child
}
