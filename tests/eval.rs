//! The evaluation protocol on hand-made robots in MuJoCo.

mod common;

use modevo::eval::{evaluate, evaluate_with, Protocol, Robot};
use modevo::sim::mujoco::MujocoBackend;

fn robot((genome, body): (modevo::Genome, modevo::Phenotype)) -> Robot {
    Robot { genome, body }
}

#[test]
fn explore_snake() {
    let p = Protocol::default();
    let r = robot(common::wave_snake());
    let e = evaluate(&MujocoBackend, &[r], &p);
    println!("{:#?}", e[0]);
}
