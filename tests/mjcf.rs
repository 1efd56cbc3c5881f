//! MJCF emission: golden files, and every developed robot loads in MuJoCo with the
//! expected bodies, joints, actuators and mass.

use modevo::genome::examples::{quadruped_genome, snake_genome};
use modevo::genome::{mutate, Genome, GenomeParams};
use modevo::mjcf::to_mjcf;
use modevo::mujoco::Model;
use modevo::phenotype::{develop, DevelopConfig, Phenotype};
use modevo::physics::PhysicsConfig;
use proptest::prelude::*;
use rand::SeedableRng;
use std::path::Path;

mod common;

use common::tools;

fn emit(g: &Genome, name: &str) -> (Phenotype, String) {
    let body = develop(g, &DevelopConfig::default());
    let xml = to_mjcf(&body, &PhysicsConfig::default(), name).unwrap();
    (body, xml)
}

/// Compares with tests/golden/NAME.xml; `MODEVO_BLESS=1` rewrites the file (refused under
/// CI).
fn golden(name: &str, xml: &str) {
    let path = Path::new("tests/golden").join(format!("{name}.xml"));
    if tools::bless() {
        std::fs::write(&path, xml).unwrap();
    }
    let want =
        std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("missing {}", path.display()));
    assert_eq!(
        xml,
        want,
        "{name}: MJCF differs from {} (MODEVO_BLESS=1 to accept)",
        path.display()
    );
}

fn check_loads(body: &Phenotype, xml: &str) {
    let m = Model::from_xml_str(xml, "robot").unwrap_or_else(|e| panic!("{e}\n{xml}"));
    let n = body.modules.len();
    assert_eq!(m.nbody(), n + 1, "world + one body per module");
    assert_eq!(m.njnt(), n, "free root + one hinge per non-root module");
    assert_eq!(m.nu(), n - 1, "one motor per hinge");
    assert_eq!(m.nsensor(), 4 * n + 3 * (n - 1));
    let volume: f64 = body
        .modules
        .iter()
        .map(|m| 8.0 * m.half_size.product())
        .sum();
    let mass = m.total_mass();
    assert!(
        (mass - 1000.0 * volume).abs() <= 1e-6 * mass,
        "mass {mass} vs 1000 × {volume}"
    );
    assert!((mass - body.total_mass()).abs() <= 1e-6 * mass);
}

#[test]
fn golden_snake() {
    let (body, xml) = emit(&snake_genome(), "snake5");
    assert_eq!(body.modules.len(), 5);
    check_loads(&body, &xml);
    golden("snake5", &xml);
}

#[test]
fn golden_quadruped() {
    let (body, xml) = emit(&quadruped_genome(), "quadruped");
    assert_eq!(body.modules.len(), 10);
    check_loads(&body, &xml);
    golden("quadruped", &xml);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_and_mutated_robots_load_with_the_expected_counts(seed in any::<u64>(), mutations in 0usize..6) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let params = GenomeParams::default();
        let mut g = Genome::random(&mut rng, &params);
        for _ in 0..mutations {
            mutate(&mut g, &mut rng, &params);
        }
        let (body, xml) = emit(&g, "random");
        check_loads(&body, &xml);
    }
}

/// The exported MJCF also loads in current MuJoCo (Python package `mujoco`, installed by
/// scripts/install-deps.sh) and steps there.
#[test]
fn loads_in_current_mujoco() {
    let dir = tempfile::tempdir().unwrap();
    for (name, g) in [("snake", snake_genome()), ("quadruped", quadruped_genome())] {
        let (_, xml) = emit(&g, name);
        std::fs::write(dir.path().join(format!("{name}.xml")), xml).unwrap();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for k in 0..10 {
        let (_, xml) = emit(
            &Genome::random(&mut rng, &GenomeParams::default()),
            "random",
        );
        std::fs::write(dir.path().join(format!("random_{k}.xml")), xml).unwrap();
    }
    let out = std::process::Command::new(tools::python_with_mujoco())
        .arg("scripts/check-current-mujoco.py")
        .arg(dir.path())
        .output()
        .expect("python3 runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "current MuJoCo rejected an exported robot:\n{text}"
    );
    assert!(text.contains("12 models loaded"), "{text}");
}
