//! Genome invariants under random generation and variation; JSON files and their errors.

use modevo::genome::{crossover, graft, mutate, Genome, GenomeError, GenomeParams, Layer};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Valid, exact JSON round trip, and every node reachable from the root.
fn check_invariants(g: &Genome) {
    g.validate()
        .unwrap_or_else(|e| panic!("{e}\n{}", g.to_json_pretty()));
    let back = Genome::from_json_str(&g.to_json_pretty()).unwrap();
    assert_eq!(&back, g, "JSON round trip");
    assert!(
        g.reachable().iter().all(|&r| r),
        "gc left an unreachable node"
    );
    let mut again = g.clone();
    assert_eq!(again.gc(), 0);
    assert_eq!(&again, g);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_genomes_are_valid_and_round_trip(seed in any::<u64>()) {
        let params = GenomeParams::default();
        let g = Genome::random(&mut rng(seed), &params);
        prop_assert!((1..=5).contains(&g.nodes.len()));
        check_invariants(&g);
    }
}

proptest! {
    // Each case is 30 variation steps, each checked with a JSON round trip.
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A lineage of 30 variation steps, each a mutation, a crossover or a graft of the
    /// current genome with a fresh random one, keeps every invariant.
    #[test]
    fn variation_keeps_invariants(seed in any::<u64>()) {
        let params = GenomeParams::default();
        let mut r = rng(seed);
        let mut g = Genome::random(&mut r, &params);
        for _ in 0..30 {
            let other = Genome::random(&mut r, &params);
            g = match r.random_range(0..4) {
                0 | 1 => g.mutated(&mut r, &params),
                2 => {
                    let (c1, c2) = crossover(&g, &other, &mut r);
                    check_invariants(&c2);
                    prop_assert!(c1.nodes.len() <= g.nodes.len().max(other.nodes.len()));
                    c1
                }
                _ => graft(&g, &other, &mut r, &params),
            };
            check_invariants(&g);
            prop_assert!(g.nodes.len() <= params.max_nodes);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// serde_json (with `float_roundtrip`) reads back every finite f64 bit for bit: any bit
    /// pattern, and ordinary weights.
    #[test]
    fn f64_values_round_trip_exactly(
        x in prop_oneof![any::<u64>().prop_map(f64::from_bits), -10.0f64..10.0],
    ) {
        prop_assume!(x.is_finite());
        let mut g = modevo::genome::examples::snake_genome();
        g.global.layers[0].weights[0] = x;
        let back = Genome::from_json_str(&g.to_json_pretty()).unwrap();
        prop_assert_eq!(back.global.layers[0].weights[0].to_bits(), x.to_bits());
    }
}

#[test]
fn mutation_changes_most_genomes() {
    let params = GenomeParams::default();
    let mut r = rng(7);
    let mut changed = 0;
    for _ in 0..500 {
        let g = Genome::random(&mut r, &params);
        let mut m = g.clone();
        mutate(&mut m, &mut r, &params);
        changed += usize::from(m != g);
    }
    // Expected 1.5 parameter changes plus structural ones: P(no change) ≈ e^-1.5·0.7 ≈ 0.16.
    assert!(
        changed > 350,
        "only {changed}/500 mutations changed the genome"
    );
}

#[test]
fn crossover_mixes_parents_and_graft_imports_nodes() {
    let params = GenomeParams {
        nodes: [4, 5],
        ..Default::default()
    };
    let mut r = rng(11);
    let (mut mixed, mut grafted) = (0, 0);
    for _ in 0..200 {
        let a = Genome::random(&mut r, &params);
        let b = Genome::random(&mut r, &params);
        let (c1, _) = crossover(&a, &b, &mut r);
        let from_a = c1.nodes.iter().any(|n| a.nodes.contains(n));
        let from_b = c1.nodes.iter().any(|n| b.nodes.contains(n));
        mixed += usize::from(from_a && from_b);
        let g = graft(&a, &b, &mut r, &params);
        grafted += usize::from(g.nodes.iter().any(|n| b.nodes.contains(n)));
    }
    assert!(mixed > 150, "crossover mixed only {mixed}/200");
    assert!(
        grafted > 190,
        "graft imported nodes of b in only {grafted}/200"
    );
}

/// The snake's JSON with one edit applied by `f`.
fn corrupted(f: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value =
        serde_json::from_str(&modevo::genome::examples::snake_genome().to_json_pretty()).unwrap();
    f(&mut v);
    serde_json::to_string_pretty(&v).unwrap()
}

fn error_of(text: &str) -> (GenomeError, String) {
    let e = Genome::from_json_str(text).expect_err("corrupt genome accepted");
    let msg = e.to_string();
    (e, msg)
}

#[test]
fn syntax_error_reports_line_and_column() {
    let text = modevo::genome::examples::snake_genome()
        .to_json_pretty()
        .replacen("\"nodes\":", "\"nodes\"", 1);
    let (e, msg) = error_of(&text);
    match e {
        GenomeError::Json { line, column, .. } => assert!(line > 1 && column > 0, "{msg}"),
        other => panic!("expected a JSON error, got {other:?}"),
    }
    assert!(msg.contains("line ") && msg.contains("column"), "{msg}");
}

#[test]
fn size_out_of_range_names_field_and_reason() {
    let (e, msg) = error_of(&corrupted(|v| v["nodes"][1]["size"][2] = 0.2.into()));
    assert_eq!(e.field(), Some("nodes[1].size[2]"), "{msg}");
    assert!(msg.contains("0.2") && msg.contains("[0.05, 0.1]"), "{msg}");
}

#[test]
fn edge_to_missing_node_names_field() {
    let (e, msg) = error_of(&corrupted(|v| v["edges"][1]["to"] = 7.into()));
    assert_eq!(e.field(), Some("edges[1].to"), "{msg}");
    assert!(msg.contains("no such node"), "{msg}");
}

#[test]
fn wrong_mlp_shape_names_field() {
    let (e, msg) = error_of(&corrupted(|v| {
        v["nodes"][0]["controller"]["layers"][0] =
            serde_json::to_value(Layer::zeros(9, 3)).unwrap();
    }));
    assert_eq!(
        e.field(),
        Some("nodes[0].controller.layers[0].inputs"),
        "{msg}"
    );
    assert!(msg.contains("10 inputs"), "{msg}");

    let (e, msg) = error_of(&corrupted(|v| {
        v["global"]["layers"][0]["weights"]
            .as_array_mut()
            .unwrap()
            .pop();
    }));
    assert_eq!(e.field(), Some("global.layers[0].weights"), "{msg}");
    assert!(msg.contains("29 values"), "{msg}");

    // A hidden layer of 2 neurons.
    let (e, msg) = error_of(&corrupted(|v| {
        v["nodes"][1]["controller"]["layers"] =
            serde_json::to_value(vec![Layer::zeros(10, 2), Layer::zeros(2, 3)]).unwrap();
    }));
    assert_eq!(
        e.field(),
        Some("nodes[1].controller.layers[0].outputs"),
        "{msg}"
    );
}

#[test]
fn wrong_format_version_is_reported_first() {
    let (e, msg) = error_of(&corrupted(|v| {
        v["format_version"] = 2.into();
        v["nodes"][0]["new_field"] = 1.into();
    }));
    assert_eq!(e.field(), Some("format_version"), "{msg}");
    assert!(msg.contains("is 2"), "{msg}");
}

#[test]
fn unknown_field_and_bad_enum_are_json_errors() {
    let (_, msg) = error_of(&corrupted(|v| v["edges"][0]["colour"] = "red".into()));
    assert!(
        msg.contains("unknown field `colour`") && msg.contains("line"),
        "{msg}"
    );
    let (_, msg) = error_of(&corrupted(|v| v["edges"][0]["face"] = "pos_w".into()));
    assert!(msg.contains("unknown variant `pos_w`"), "{msg}");
}

#[test]
fn other_invariants_are_checked() {
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        (Box::new(|v| v["nodes"] = serde_json::json!([])), "nodes"),
        (
            Box::new(|v| v["nodes"][1]["recursion_limit"] = 5.into()),
            "nodes[1].recursion_limit",
        ),
        (
            Box::new(|v| v["nodes"][0]["joint"]["range"] = 0.0.into()),
            "nodes[0].joint.range",
        ),
        (
            Box::new(|v| v["nodes"][0]["joint"]["range"] = 1.6.into()),
            "nodes[0].joint.range",
        ),
        (Box::new(|v| v["edges"][0]["u"] = 1.5.into()), "edges[0].u"),
        (
            Box::new(|v| v["edges"][0]["from"] = 2.into()),
            "edges[0].from",
        ),
        (
            Box::new(|v| v["edges"][1]["rotation"] = 4.into()),
            "edges[1].rotation",
        ),
        (
            Box::new(|v| v["freq_range"] = serde_json::json!([2.0, 1.0])),
            "freq_range",
        ),
        (
            Box::new(|v| v["freq_range"] = serde_json::json!([0.0, 1.0])),
            "freq_range",
        ),
    ];
    for (edit, field) in cases {
        let (e, msg) = error_of(&corrupted(edit));
        assert_eq!(e.field(), Some(field), "{msg}");
    }
    let mut g = modevo::genome::examples::snake_genome();
    g.nodes[0].controller.layers[0].biases[1] = f64::NAN;
    let e = g.validate().unwrap_err();
    assert_eq!(e.field(), Some("nodes[0].controller.layers[0].biases[1]"));
    g.nodes[0].controller.layers[0].biases[1] = 0.0;
    g.nodes[0].size[0] = f64::INFINITY;
    assert_eq!(g.validate().unwrap_err().field(), Some("nodes[0].size[0]"));
}

#[test]
fn files_round_trip_and_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.json");
    let g = Genome::random(&mut rng(5), &GenomeParams::default());
    g.save(&path).unwrap();
    assert_eq!(Genome::load(&path).unwrap(), g);

    std::fs::write(&path, corrupted(|v| v["nodes"][0]["size"][0] = 0.01.into())).unwrap();
    let msg = Genome::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("robot.json") && msg.contains("nodes[0].size[0]"),
        "{msg}"
    );

    std::fs::write(&path, "{\n  \"format_version\": 1,\n  \"nodes\": [,]\n}").unwrap();
    let msg = Genome::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("robot.json") && msg.contains("line 3"),
        "{msg}"
    );

    let msg = Genome::load(dir.path().join("missing.json"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("missing.json"), "{msg}");
}

#[test]
fn genome_lists_load_and_errors_name_the_item() {
    use modevo::genome::GenomeFile;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("front.json");
    let (a, b) = (
        Genome::random(&mut rng(6), &GenomeParams::default()),
        Genome::random(&mut rng(7), &GenomeParams::default()),
    );
    let value =
        |g: &Genome| serde_json::from_str::<serde_json::Value>(&g.to_json_pretty()).unwrap();
    // A front's items are objects with a `genome`; bare genomes are accepted too.
    let list = serde_json::json!([{"genome": value(&a), "evaluation": {"dis": 0.1}}, value(&b)]);
    std::fs::write(&path, list.to_string()).unwrap();
    assert_eq!(
        Genome::load_file(&path).unwrap(),
        GenomeFile::List(vec![a.clone(), b.clone()])
    );
    a.save(&path).unwrap();
    assert_eq!(
        Genome::load_file(&path).unwrap(),
        GenomeFile::One(a.clone())
    );
    assert_eq!(Genome::load_list(&path).unwrap(), vec![a.clone()]);

    let mut bad = value(&b);
    bad["nodes"][0]["size"][0] = 0.01.into();
    std::fs::write(
        &path,
        serde_json::json!([value(&a), {"genome": bad}]).to_string(),
    )
    .unwrap();
    let e = Genome::load_list(&path).unwrap_err();
    assert_eq!(e.field(), Some("[1].nodes[0].size[0]"), "{e}");
    assert!(e.to_string().contains("front.json"), "{e}");

    std::fs::write(
        &path,
        serde_json::json!([value(&a), {"genome": 3}]).to_string(),
    )
    .unwrap();
    let e = Genome::load_list(&path).unwrap_err();
    assert_eq!(e.field(), Some("[1]"), "{e}");
    assert!(e.to_string().contains("is not a genome"), "{e}");

    std::fs::write(&path, "[\n{\"genome\": }\n]").unwrap();
    let msg = Genome::load_list(&path).unwrap_err().to_string();
    assert!(
        msg.contains("front.json") && msg.contains("line 2"),
        "{msg}"
    );
}
