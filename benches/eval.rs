//! One full evaluation (settle + intact + every failure run) of the 5-module snake genome
//! with random controllers, on one thread.

use criterion::{criterion_group, criterion_main, Criterion};
use modevo::eval::{evaluate, Protocol, Robot};
use modevo::genome::examples::snake_genome;
use modevo::phenotype::{develop, DevelopConfig};
use modevo::sim::mujoco::MujocoBackend;

fn bench(c: &mut Criterion) {
    let genome = snake_genome();
    let body = develop(&genome, &DevelopConfig::default());
    let robots = [Robot { genome, body }];
    let p = Protocol::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("evaluation");
    g.sample_size(10);
    g.bench_function("snake5_full_protocol", |b| {
        b.iter(|| pool.install(|| evaluate(&MujocoBackend, &robots, &p)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
