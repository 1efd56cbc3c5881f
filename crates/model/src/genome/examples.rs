//! Hand-made genomes with known phenotypes, shared by tests of development, MJCF output
//! and controllers. Their controllers are all zero (every MLP 10 → 3 without hidden
//! layers), so they are deterministic but do not walk; set weights where a test needs it.

use super::{Edge, Face, Genome, JointAxis, Node};

/// A 5-module snake along +x: a root (node 0) and a segment (node 1, recursion limit 4)
/// with a self-loop on its +x face; all modules 0.10 × 0.05 × 0.05 m. The root grows one
/// segment, which repeats until 4 segments are on the path: 5 modules, 4 joints, all
/// hinging about the +x face's `u` tangent, world y (pitch: the body bends up and down).
/// With the default 0.01 m gap module `m` is centred at x = 0.11·m.
pub fn snake_genome() -> Genome {
    let size = [0.10, 0.05, 0.05];
    Genome::from_parts(
        vec![
            Node::simple(size, 1, JointAxis::TangentU),
            Node::simple(size, 4, JointAxis::TangentU),
        ],
        vec![Edge::new(0, 1, Face::PosX), Edge::new(1, 1, Face::PosX)],
    )
}

/// A mirror-symmetric quadruped (about the xz plane): a front body (root, node 0) and a
/// rear body (node 2, on the root's −x face), each growing a pair of legs through one
/// `reflect` edge on its +y face. A leg is a thigh (node 1, sticking out sideways, hinged
/// about z to swing back and forth) and a shin (node 3, on the thigh's −z face, hanging
/// down, hinged about y). 10 modules, 9 joints; the shins reach below the bodies.
pub fn quadruped_genome() -> Genome {
    let body = Node::simple([0.10, 0.08, 0.05], 1, JointAxis::TangentU);
    let thigh = Node::simple([0.05, 0.06, 0.05], 1, JointAxis::TangentU);
    let rear = Node::simple([0.10, 0.08, 0.05], 1, JointAxis::TangentU);
    let shin = Node::simple([0.05, 0.05, 0.08], 1, JointAxis::TangentV);
    let leg = |from| Edge {
        reflect: true,
        ..Edge::new(from, 1, Face::PosY)
    };
    Genome::from_parts(
        vec![body, thigh, rear, shin],
        vec![
            leg(0),
            Edge::new(0, 2, Face::NegX),
            Edge::new(1, 3, Face::NegZ),
            leg(2),
        ],
    )
}
