//! Hand-built robots shared by the integration tests.
#![allow(dead_code)]

pub mod cli;
pub mod run_folder;
pub mod synthetic;
pub mod tools;

use modevo::genome::{
    Face, Genome, JointAxis, JointGene, Mlp, Node, SensorChannel, GENOME_FORMAT_VERSION,
};
use modevo::phenotype::{Joint, Module, Phenotype};
use nalgebra::{UnitQuaternion, Vector3};

/// An MLP with no hidden layer whose outputs are the constants tanh(bias).
pub fn constant_mlp(biases: [f64; 3]) -> Mlp {
    let mut m = Mlp::zeros(&[10, 3]);
    m.layers[0].biases = biases.to_vec();
    m
}

/// A straight chain of `n` 8 cm cubes along +x with 1 cm gaps; hinge axes from `axes`.
/// Module i is an instance of node i; node i's controller outputs amplitude `amp` and phase
/// `phases[i]` (before tanh). The global controller outputs gain `gain` and frequency `freq`
/// (pre-tanh biases).
pub fn snake(
    n: usize,
    axis: Vector3<f64>,
    amp: f64,
    phases: &[f64],
    gain: f64,
    freq: f64,
) -> (Genome, Phenotype) {
    let h = 0.04;
    let mut modules = Vec::new();
    let mut joints = Vec::new();
    for i in 0..n {
        modules.push(Module {
            node: i,
            parent: if i == 0 { None } else { Some(i - 1) },
            children: if i + 1 < n { vec![i + 1] } else { vec![] },
            position: Vector3::new(i as f64 * (2.0 * h + 0.01), 0.0, 0.0),
            rotation: UnitQuaternion::identity(),
            half_size: Vector3::new(h, h, h),
            mass: 1000.0 * (2.0 * h).powi(3),
            joint: if i == 0 { None } else { Some(i - 1) },
            depth: i,
            reflected: false,
        });
        if i > 0 {
            joints.push(Joint {
                parent: i - 1,
                child: i,
                anchor: Vector3::new(i as f64 * (2.0 * h + 0.01) - h - 0.005, 0.0, 0.0),
                axis,
                range: std::f64::consts::FRAC_PI_2,
            });
        }
    }
    let nodes = (0..n)
        .map(|i| Node {
            size: [2.0 * h; 3],
            recursion_limit: 1,
            joint: JointGene {
                axis: JointAxis::TangentU,
                range: std::f64::consts::FRAC_PI_2,
            },
            sensors: [SensorChannel::None; 7],
            controller: constant_mlp([0.0, amp, phases.get(i).copied().unwrap_or(0.0)]),
        })
        .collect();
    let edges = (1..n)
        .map(|i| modevo::genome::Edge {
            from: i - 1,
            to: i,
            face: Face::PosX,
            u: 0.0,
            v: 0.0,
            rotation: 0,
            reflect: false,
            terminal_only: false,
        })
        .collect();
    let genome = Genome {
        format_version: GENOME_FORMAT_VERSION,
        nodes,
        edges,
        global: constant_mlp([0.0, gain, freq]),
        freq_range: [0.25, 2.0],
    };
    let body = Phenotype {
        modules,
        joints,
        pruned_overlap: 0,
        pruned_max_modules: 0,
    };
    (genome, body)
}

/// The hand-set travelling-wave snake of the evaluation tests: 5 modules, hinges about y
/// (vertical undulation), full gain, phase lag between neighbours.
pub fn wave_snake() -> (Genome, Phenotype) {
    let phases = [0.0, 0.0, -0.5, -1.0, -1.5];
    snake(5, Vector3::y(), 3.0, &phases, 3.0, 0.0)
}

/// Runs `f` on a fresh rayon pool of `threads` workers.
pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
