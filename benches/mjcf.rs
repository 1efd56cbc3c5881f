//! Emission + MuJoCo compile of a 20-module robot (issue target: ≤ 2 ms together).

use criterion::{criterion_group, criterion_main, Criterion};
use modevo::genome::{Genome, GenomeParams};
use modevo::mjcf::to_mjcf;
use modevo::mujoco::Model;
use modevo::phenotype::{develop, DevelopConfig};
use modevo::physics::PhysicsConfig;
use rand::SeedableRng;
use std::hint::black_box;

fn twenty_module_robot() -> (Genome, modevo::Phenotype) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    loop {
        let g = Genome::random(&mut rng, &GenomeParams::default());
        let b = develop(&g, &DevelopConfig::default());
        if b.modules.len() == 20 {
            return (g, b);
        }
    }
}

fn bench(c: &mut Criterion) {
    let (genome, body) = twenty_module_robot();
    let physics = PhysicsConfig::default();
    let dev = DevelopConfig::default();
    c.bench_function("develop_20_modules", |b| {
        b.iter(|| develop(black_box(&genome), &dev))
    });
    c.bench_function("emit_mjcf_20_modules", |b| {
        b.iter(|| to_mjcf(black_box(&body), &physics, "bench").unwrap())
    });
    let xml = to_mjcf(&body, &physics, "bench").unwrap();
    let scene = modevo::mjcf::SCENE_TEMPLATE;
    c.bench_function("compile_empty_scene", |b| {
        b.iter(|| Model::from_xml_str(black_box(scene), "scene").unwrap())
    });
    c.bench_function("emit_and_compile_20_modules", |b| {
        b.iter(|| {
            Model::from_xml_str(
                &to_mjcf(black_box(&body), &physics, "bench").unwrap(),
                "bench",
            )
            .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
