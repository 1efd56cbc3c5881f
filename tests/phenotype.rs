//! Development: invariants of every phenotype and known phenotypes of hand-made genomes.

use modevo::genome::examples::{quadruped_genome, snake_genome};
use modevo::genome::{Edge, Face, Genome, GenomeParams, JointAxis, Node};
use modevo::phenotype::{develop, modules_overlap, DevelopConfig, Module, Phenotype};
use nalgebra::Vector3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const EPS: f64 = 1e-12;

/// Distance from point `p` to the box of module `m`.
fn distance_to_box(m: &Module, p: &Vector3<f64>) -> f64 {
    let q = m.rotation.inverse() * (p - m.position);
    q.abs()
        .zip_map(&m.half_size, |a, h| (a - h).max(0.0))
        .norm()
}

/// World-frame half extents of an axis-aligned module (all rotations are quarter turns).
fn extents(m: &Module) -> Vector3<f64> {
    m.rotation.to_rotation_matrix().matrix().abs() * m.half_size
}

fn check_phenotype(g: &Genome, cfg: &DevelopConfig, ph: &Phenotype) {
    let n = ph.modules.len();
    assert!(n >= 1 && n <= cfg.max_modules.max(1));
    assert_eq!(ph.joints.len(), n - 1);
    let root = &ph.modules[0];
    assert_eq!(
        (root.node, root.parent, root.joint, root.depth),
        (0, None, None, 0)
    );
    assert!(root.position.norm() == 0.0 && root.rotation.angle() == 0.0);
    let mut volume = 0.0;
    for (i, m) in ph.modules.iter().enumerate() {
        for k in 0..3 {
            assert!(
                (0.025..=0.05).contains(&m.half_size[k]),
                "half size {}",
                m.half_size
            );
            assert_eq!(m.half_size[k], 0.5 * g.nodes[m.node].size[k]);
        }
        let v = 8.0 * m.half_size.product();
        assert!((m.mass - cfg.density * v).abs() <= 1e-12 * m.mass);
        volume += v;
        for &c in &m.children {
            assert_eq!(ph.modules[c].parent, Some(i));
            assert!(c > i, "breadth-first order");
        }
        if i > 0 {
            let j = m.joint.expect("non-root module has a joint");
            assert_eq!(j, i - 1);
            let joint = &ph.joints[j];
            let p = m.parent.unwrap();
            assert_eq!((joint.child, joint.parent), (i, p));
            assert!(ph.modules[p].children.contains(&i));
            assert_eq!(m.depth, ph.modules[p].depth + 1);
            assert!((joint.axis.norm() - 1.0).abs() < EPS);
            assert!(joint.range > 0.0 && joint.range <= std::f64::consts::FRAC_PI_2);
            assert_eq!(joint.range, g.nodes[m.node].joint.range);
            // The hinge sits in the middle of the gap, half a gap from either box.
            for side in [&ph.modules[p], m] {
                assert!((distance_to_box(side, &joint.anchor) - 0.5 * cfg.joint_gap).abs() < 1e-9);
            }
            // Parent and child face each other across exactly one gap.
            let d =
                (m.position - ph.modules[p].position).abs() - extents(m) - extents(&ph.modules[p]);
            let gaps: Vec<f64> = d.iter().copied().filter(|&x| x > -1e-9).collect();
            assert_eq!(gaps.len(), 1, "separations {d}");
            assert!((gaps[0] - cfg.joint_gap).abs() < 1e-9);
        }
        for other in &ph.modules[..i] {
            assert!(!modules_overlap(m, other), "modules overlap at birth");
        }
    }
    assert!((ph.total_mass() - cfg.density * volume).abs() < 1e-9 * ph.total_mass());
    assert_eq!(&develop(g, cfg), ph, "development is deterministic");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_phenotypes_are_sound(
        seed in any::<u64>(),
        mutations in 0usize..20,
        max_modules in 1usize..=30,
        gap in prop_oneof![Just(0.01), 0.0..0.03],
    ) {
        let params = GenomeParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut g = Genome::random(&mut rng, &params);
        for _ in 0..mutations {
            g = g.mutated(&mut rng, &params);
        }
        let cfg = DevelopConfig { max_modules, joint_gap: gap, ..Default::default() };
        let ph = develop(&g, &cfg);
        check_phenotype(&g, &cfg, &ph);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// Any genome hung on both sides of a new root by one `reflect` edge develops into a
    /// mirror-symmetric body whenever nothing is pruned, nested reflections included.
    #[test]
    fn reflection_mirrors_whole_subtrees(seed in any::<u64>(), face in 0usize..6) {
        let params = GenomeParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sub = Genome::random(&mut rng, &params);
        let face = Face::ALL[face];
        let mut nodes = vec![Node::simple([0.1, 0.1, 0.1], 1, JointAxis::TangentU)];
        nodes.extend(sub.nodes.iter().cloned());
        let mut edges = vec![Edge { reflect: true, u: 0.3, v: -0.6, ..Edge::new(0, 1, face) }];
        edges.extend(sub.edges.iter().map(|e| Edge { from: e.from + 1, to: e.to + 1, ..e.clone() }));
        let g = Genome::from_parts(nodes, edges);
        let cfg = DevelopConfig { max_modules: 1000, ..Default::default() };
        let ph = develop(&g, &cfg);
        prop_assume!(ph.pruned_overlap == 0);
        check_phenotype(&g, &cfg, &ph);
        let k = face.axis();
        let flip = |p: &Vector3<f64>| { let mut q = *p; q[k] = -q[k]; q };
        for (i, m) in ph.modules.iter().enumerate().skip(1) {
            let partner = ph.modules.iter().position(|o| (o.position - flip(&m.position)).norm() < 1e-9);
            let partner = partner.unwrap_or_else(|| panic!("module {i} has no mirror image"));
            let o = &ph.modules[partner];
            prop_assert_eq!(o.node, m.node);
            prop_assert_ne!(o.reflected, m.reflected);
            prop_assert!((extents(o) - extents(m)).norm() < 1e-12);
            let (a, b) = (&ph.joints[i - 1], &ph.joints[partner - 1]);
            prop_assert!((b.anchor - flip(&a.anchor)).norm() < 1e-9);
            prop_assert!((b.axis + flip(&a.axis)).norm() < 1e-12);
            // Mirror images of siblings are siblings of the mirror image of the parent.
            let (pa, pb) = (m.parent.unwrap(), o.parent.unwrap());
            prop_assert!(pa == pb && pa == 0 || (ph.modules[pb].position - flip(&ph.modules[pa].position)).norm() < 1e-9);
        }
    }
}

/// The spread of body sizes in a random initial population (reported in docs/genome.md).
#[test]
fn random_population_spans_body_sizes() {
    let params = GenomeParams::default();
    let cfg = DevelopConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut hist = [0usize; 21];
    for _ in 0..200 {
        let g = Genome::random(&mut rng, &params);
        hist[develop(&g, &cfg).modules.len()] += 1;
    }
    println!("modules: count of 200 random genomes (seed 1)");
    for (m, c) in hist.iter().enumerate().skip(1) {
        println!("{m:3} {c:3} {}", "#".repeat(*c));
    }
    assert!(hist.iter().filter(|&&c| c > 0).count() >= 15, "{hist:?}");
    assert!(hist[1] < 40 && hist[20] < 60, "{hist:?}");
}

#[test]
fn snake_is_five_modules_in_a_line() {
    let g = snake_genome();
    g.validate().unwrap();
    let cfg = DevelopConfig::default();
    let ph = develop(&g, &cfg);
    check_phenotype(&g, &cfg, &ph);
    assert_eq!(ph.modules.len(), 5);
    assert_eq!((ph.pruned_overlap, ph.pruned_max_modules), (0, 0));
    for (i, m) in ph.modules.iter().enumerate() {
        assert!((m.position - Vector3::new(0.11 * i as f64, 0.0, 0.0)).norm() < EPS);
        assert_eq!(m.rotation.angle(), 0.0);
        assert_eq!(m.node, usize::from(i > 0));
        assert_eq!(m.parent, i.checked_sub(1));
        assert!((m.mass - 0.25).abs() < EPS);
    }
    for (j, joint) in ph.joints.iter().enumerate() {
        assert!((joint.anchor - Vector3::new(0.11 * j as f64 + 0.055, 0.0, 0.0)).norm() < EPS);
        assert_eq!(joint.axis, Vector3::y());
    }
}

#[test]
fn max_modules_stops_growth_and_counts() {
    let g = snake_genome();
    let cfg = DevelopConfig {
        max_modules: 3,
        ..Default::default()
    };
    let ph = develop(&g, &cfg);
    check_phenotype(&g, &cfg, &ph);
    assert_eq!(ph.modules.len(), 3);
    assert_eq!(ph.pruned_max_modules, 1);
}

/// Mirror image across the xz plane.
fn mirror(p: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(p.x, -p.y, p.z)
}

#[test]
fn quadruped_is_mirror_symmetric() {
    let g = quadruped_genome();
    g.validate().unwrap();
    let cfg = DevelopConfig::default();
    let ph = develop(&g, &cfg);
    check_phenotype(&g, &cfg, &ph);
    assert_eq!(ph.modules.len(), 10);
    assert_eq!(ph.pruned_overlap, 0);
    let on_side = |y: f64| {
        ph.modules
            .iter()
            .filter(|m| m.position.y * y > 0.01)
            .count()
    };
    assert_eq!((on_side(1.0), on_side(-1.0)), (4, 4));
    for (i, m) in ph.modules.iter().enumerate() {
        let partner = ph
            .modules
            .iter()
            .position(|o| (o.position - mirror(&m.position)).norm() < EPS)
            .unwrap_or_else(|| panic!("module {i} has no mirror image"));
        let o = &ph.modules[partner];
        assert_eq!((o.node, o.half_size), (m.node, m.half_size));
        assert_eq!(m.reflected, m.position.y < -0.01, "module {i}");
        if i > 0 {
            let (a, b) = (&ph.joints[i - 1], &ph.joints[partner - 1]);
            assert!((b.anchor - mirror(&a.anchor)).norm() < EPS);
            // Axial vector: the mirror of axis a is -M a.
            assert!(
                (b.axis + mirror(&a.axis)).norm() < EPS,
                "{} vs {}",
                a.axis,
                b.axis
            );
        }
    }
    // The shins hang below the bodies.
    let lowest = |node| {
        ph.modules
            .iter()
            .filter(|m| m.node == node)
            .map(|m| m.position.z - m.half_size.z)
            .fold(f64::MAX, f64::min)
    };
    assert!(lowest(3) < lowest(0) - 0.05);
    // Thighs swing about ±z, shins about y.
    for (j, joint) in ph.joints.iter().enumerate() {
        let expect = match ph.modules[j + 1].node {
            1 => Vector3::z(),
            2 | 3 => Vector3::y(),
            _ => unreachable!(),
        };
        assert!(
            (joint.axis.abs() - expect).norm() < EPS,
            "joint {j}: {}",
            joint.axis
        );
    }
}

fn cube_node(limit: u8) -> Node {
    Node::simple([0.06, 0.06, 0.06], limit, JointAxis::TangentU)
}

#[test]
fn self_loop_repeats_up_to_the_recursion_limit() {
    for limit in 1..=4 {
        let g = Genome::from_parts(vec![cube_node(limit)], vec![Edge::new(0, 0, Face::PosX)]);
        assert_eq!(
            develop(&g, &DevelopConfig::default()).modules.len(),
            limit as usize
        );
    }
}

#[test]
fn terminal_only_edge_grows_a_hand_on_the_last_segment_only() {
    // The terminal edge comes first in the genome; the rule, not the order, decides.
    let hand = Edge {
        terminal_only: true,
        ..Edge::new(0, 1, Face::PosZ)
    };
    let g = Genome::from_parts(
        vec![cube_node(3), cube_node(1)],
        vec![hand, Edge::new(0, 0, Face::PosX)],
    );
    let cfg = DevelopConfig::default();
    let ph = develop(&g, &cfg);
    check_phenotype(&g, &cfg, &ph);
    let nodes: Vec<usize> = ph.modules.iter().map(|m| m.node).collect();
    assert_eq!(nodes, vec![0, 0, 0, 1]);
    assert_eq!(ph.modules[3].parent, Some(2));

    // A normal edge grows a leg on every segment.
    let leg = Edge::new(0, 1, Face::NegZ);
    let g = Genome::from_parts(
        vec![cube_node(3), cube_node(1)],
        vec![Edge::new(0, 0, Face::PosX), leg],
    );
    let ph = develop(&g, &cfg);
    let legs: Vec<Option<usize>> = ph
        .modules
        .iter()
        .filter(|m| m.node == 1)
        .map(|m| m.parent)
        .collect();
    // Breadth-first: module 1 is segment 2, module 2 the root's leg, module 3 segment 3.
    assert_eq!(legs, vec![Some(0), Some(1), Some(3)]);

    // A terminal-only edge of a node with limit 1 always applies.
    let tip = Edge {
        terminal_only: true,
        ..Edge::new(0, 1, Face::PosY)
    };
    let g = Genome::from_parts(vec![cube_node(1), cube_node(1)], vec![tip]);
    assert_eq!(develop(&g, &cfg).modules.len(), 2);
}

#[test]
fn recursion_counts_along_the_path() {
    let cfg = DevelopConfig::default();
    // A two-node cycle A → B → A with limits 2 and 2: A B A B.
    let g = Genome::from_parts(
        vec![cube_node(2), cube_node(2)],
        vec![Edge::new(0, 1, Face::PosX), Edge::new(1, 0, Face::PosX)],
    );
    let nodes: Vec<usize> = develop(&g, &cfg).modules.iter().map(|m| m.node).collect();
    assert_eq!(nodes, vec![0, 1, 0, 1]);
    // Limit 1 holds per path, not per body: two siblings of the same node.
    let g = Genome::from_parts(
        vec![cube_node(1), cube_node(1)],
        vec![Edge::new(0, 1, Face::PosX), Edge::new(0, 1, Face::NegY)],
    );
    assert_eq!(develop(&g, &cfg).modules.len(), 3);
}

#[test]
fn overlapping_children_are_pruned_with_their_subtrees() {
    let cfg = DevelopConfig::default();
    // Two children on the same spot; the second (and its would-be child) is not grown.
    let g = Genome::from_parts(
        vec![cube_node(1), cube_node(1), cube_node(1)],
        vec![
            Edge::new(0, 1, Face::PosX),
            Edge::new(0, 2, Face::PosX),
            Edge::new(2, 1, Face::PosZ),
        ],
    );
    let ph = develop(&g, &cfg);
    check_phenotype(&g, &cfg, &ph);
    assert_eq!(ph.modules.len(), 2);
    assert_eq!(ph.pruned_overlap, 1);
    // A reflected child collides with an explicit child on the opposite face.
    let g = Genome::from_parts(
        vec![cube_node(1), cube_node(1)],
        vec![
            Edge {
                reflect: true,
                ..Edge::new(0, 1, Face::PosY)
            },
            Edge::new(0, 1, Face::NegY),
        ],
    );
    let ph = develop(&g, &cfg);
    assert_eq!((ph.modules.len(), ph.pruned_overlap), (3, 1));
    assert!(ph.modules[2].reflected);
}

#[test]
fn attachment_point_rotation_and_axes() {
    let cfg = DevelopConfig::default();
    let root = Node::simple([0.10, 0.10, 0.10], 1, JointAxis::Normal);
    let small = Node::simple([0.05, 0.05, 0.05], 1, JointAxis::Normal);
    let long = Node::simple([0.10, 0.05, 0.06], 1, JointAxis::TangentV);
    // +z face: u = x, v = y. The small cube may move ±0.025 in x and y.
    let e = Edge {
        u: 1.0,
        v: -1.0,
        ..Edge::new(0, 1, Face::PosZ)
    };
    let ph = develop(
        &Genome::from_parts(vec![root.clone(), small], vec![e]),
        &cfg,
    );
    assert!((ph.modules[1].position - Vector3::new(0.025, -0.025, 0.085)).norm() < EPS);
    assert!((ph.joints[0].anchor - Vector3::new(0.025, -0.025, 0.055)).norm() < EPS);
    assert_eq!(ph.joints[0].axis, Vector3::z());

    // One quarter turn about +z: the long child lies along y, which is as long as the
    // face, so it is centred in y; in x it can move by 0.05 − 0.025.
    let e = Edge {
        u: 0.5,
        v: 0.7,
        rotation: 1,
        ..Edge::new(0, 1, Face::PosZ)
    };
    let ph = develop(
        &Genome::from_parts(vec![root.clone(), long.clone()], vec![e]),
        &cfg,
    );
    let m = &ph.modules[1];
    assert!((m.position - Vector3::new(0.0125, 0.0, 0.05 + 0.01 + 0.03)).norm() < EPS);
    assert!((extents(m) - Vector3::new(0.025, 0.05, 0.03)).norm() < EPS);
    assert_eq!(ph.joints[0].axis, Vector3::y());

    // −x face: u = y, v = −z, n = −x; the child's +x face touches the parent.
    let e = Edge {
        v: 1.0,
        ..Edge::new(0, 1, Face::NegX)
    };
    let ph = develop(&Genome::from_parts(vec![root, long], vec![e]), &cfg);
    let m = &ph.modules[1];
    assert!(
        (m.position - Vector3::new(-0.11, 0.0, -0.02)).norm() < EPS,
        "{}",
        m.position
    );
    assert_eq!(ph.joints[0].axis, -Vector3::z());
}
