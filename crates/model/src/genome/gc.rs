//! Garbage collection: drop nodes unreachable from the root (Sims 1994 §6, step 5).

use super::Genome;

impl Genome {
    /// Indices of the nodes reachable from node 0 along edges (any edge, whatever its flags
    /// or the recursion limits), as a mask over `nodes`.
    pub fn reachable(&self) -> Vec<bool> {
        let n = self.nodes.len();
        let mut seen = vec![false; n];
        if n == 0 {
            return seen;
        }
        seen[0] = true;
        let mut stack = vec![0];
        while let Some(i) = stack.pop() {
            for e in self.edges.iter().filter(|e| e.from == i) {
                if e.to < n && !seen[e.to] {
                    seen[e.to] = true;
                    stack.push(e.to);
                }
            }
        }
        seen
    }

    /// Removes the nodes unreachable from the root and their edges, keeping the survivors'
    /// relative order and remapping edge indices. Returns how many nodes were removed.
    pub fn gc(&mut self) -> usize {
        let keep = self.reachable();
        let mut map = vec![usize::MAX; self.nodes.len()];
        let mut next = 0;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                map[i] = next;
                next += 1;
            }
        }
        let removed = self.nodes.len() - next;
        if removed == 0 {
            return 0;
        }
        let mut i = 0;
        self.nodes.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        // An edge from a reachable node always points at a reachable node.
        self.edges.retain(|e| e.from < keep.len() && keep[e.from]);
        for e in &mut self.edges {
            e.from = map[e.from];
            e.to = map[e.to];
        }
        removed
    }
}

#[cfg(test)]
mod tests {
    use crate::genome::{Edge, Face, Genome, JointAxis, Node};

    #[test]
    fn gc_removes_unreachable_and_remaps() {
        let n = || Node::simple([0.05; 3], 1, JointAxis::TangentU);
        let mut g = Genome::from_parts(
            vec![n(), n(), n(), n()],
            vec![
                Edge::new(0, 2, Face::PosX),
                Edge::new(1, 3, Face::PosY),
                Edge::new(2, 3, Face::PosZ),
            ],
        );
        assert_eq!(g.gc(), 1);
        assert_eq!(g.nodes.len(), 3);
        assert_eq!(g.edges.len(), 2);
        assert_eq!((g.edges[0].from, g.edges[0].to), (0, 1));
        assert_eq!((g.edges[1].from, g.edges[1].to), (1, 2));
        assert_eq!(g.edges[1].face, Face::PosZ);
    }
}
