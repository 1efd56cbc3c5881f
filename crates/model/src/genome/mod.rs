//! The Sims-style directed-graph genome (paper §2, Sims 1994; docs/genome.md §1).
//!
//! A node is one module type (size, recursion limit, the joint to its parent, sensor
//! selection, local MLP); an edge says "grow a child of node `to` on face `face` of node
//! `from`". Cycles and self-loops give repetition, bounded by recursion limits. The genome
//! also holds the global controller (run in the root) and the oscillation frequency range.

pub mod crossover;
pub mod examples;
pub mod fixed_body;
mod gc;
mod io;
pub mod mlp;
pub mod mutate;
mod params;
mod random;
mod validate;

pub use crossover::{crossover, graft};
pub use fixed_body::{crossover_controllers, mutate_controllers};
pub use io::GenomeFile;
pub use mlp::{Layer, Mlp};
pub use mutate::mutate;
pub use params::{GenomeParams, MutationParams, FIXED_BODY_FILE};
pub use validate::GenomeError;

use serde::{Deserialize, Serialize};

/// Format version written in every genome file; bumped on incompatible changes.
pub const GENOME_FORMAT_VERSION: u32 = 1;

/// Number of sensor slots of a local controller; plus 3 communication inputs = 10
/// (docs/export.md, "The controller").
pub const SENSOR_SLOTS: usize = 7;
/// MLP input width (paper §2).
pub const MLP_INPUTS: usize = 10;
/// MLP output width (paper §2): communication, amplitude, phase (local) or broadcast, gain,
/// frequency (global).
pub const MLP_OUTPUTS: usize = 3;
/// Module edge bounds in metres (paper §2.2).
pub const MIN_SIZE: f64 = 0.05;
pub const MAX_SIZE: f64 = 0.10;
/// Recursion limit bounds.
pub const MIN_RECURSION: u8 = 1;
pub const MAX_RECURSION: u8 = 4;
/// Largest symmetric joint half-range, radians.
pub const MAX_JOINT_RANGE: f64 = std::f64::consts::FRAC_PI_2;
/// Hidden layers: 0..=3 layers of 3..=10 neurons (paper §2).
pub const MAX_HIDDEN_LAYERS: usize = 3;
pub const MIN_HIDDEN_NEURONS: usize = 3;
pub const MAX_HIDDEN_NEURONS: usize = 10;

/// One face of a cuboid, in the module's own frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Face {
    PosX,
    NegX,
    PosY,
    NegY,
    PosZ,
    NegZ,
}

/// Hinge axis of the joint that attaches a module to its parent, relative to the parent face
/// it grows on: one of the two face-tangent directions or the face normal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointAxis {
    TangentU,
    TangentV,
    Normal,
}

/// One channel a sensor slot can read (docs/export.md, "Sensors"). Values are normalised to
/// about [-1, 1].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorChannel {
    None,
    JointAngle,
    JointSpeed,
    JointTorque,
    GravityX,
    GravityY,
    GravityZ,
    LinVelX,
    LinVelY,
    LinVelZ,
    AngVelX,
    AngVelY,
    AngVelZ,
    Touch,
}

/// The joint gene of a node: how an instance of this node hinges on its parent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointGene {
    pub axis: JointAxis,
    /// Symmetric range ±`range` radians, in (0, π/2].
    pub range: f64,
}

/// A module type.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Node {
    /// Full edge lengths (x, y, z) in metres, each in [0.05, 0.10].
    pub size: [f64; 3],
    /// How many times this node may repeat along one path of the developed tree (1..=4).
    pub recursion_limit: u8,
    pub joint: JointGene,
    pub sensors: [SensorChannel; SENSOR_SLOTS],
    /// Local controller: 10 inputs (7 sensor slots + parent comm, children comm mean,
    /// global broadcast), 3 outputs (comm out, amplitude, phase).
    pub controller: Mlp,
}

/// A connection: grow an instance of node `to` on face `face` of an instance of node `from`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    pub face: Face,
    /// Attachment point on the face, each in [-1, 1], scaled so the child's face stays on
    /// the parent's.
    pub u: f64,
    pub v: f64,
    /// Rotation of the child about the face normal, in quarter turns (0..=3).
    pub rotation: u8,
    /// Also grow the mirror image on the opposite face.
    pub reflect: bool,
    /// Grow only where the source node's recursion limit is reached.
    pub terminal_only: bool,
}

/// The whole genome. Node 0 is the root.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Genome {
    pub format_version: u32,
    pub nodes: Vec<Node>,
    pub edges: Vec<Edge>,
    /// Global controller run in the root: inputs root orientation (3), linear velocity (3),
    /// angular velocity (3), mean communication (1); outputs broadcast, gain, frequency.
    pub global: Mlp,
    /// Oscillation frequency range in Hz (default 0.25–2).
    pub freq_range: [f64; 2],
}

impl Face {
    /// All six faces, in declaration order.
    pub const ALL: [Face; 6] = [
        Face::PosX,
        Face::NegX,
        Face::PosY,
        Face::NegY,
        Face::PosZ,
        Face::NegZ,
    ];

    /// Index of the axis the face's outward normal lies on (x = 0, y = 1, z = 2).
    pub fn axis(self) -> usize {
        match self {
            Face::PosX | Face::NegX => 0,
            Face::PosY | Face::NegY => 1,
            Face::PosZ | Face::NegZ => 2,
        }
    }

    /// Sign of the outward normal along [`Face::axis`]: +1 or -1.
    pub fn sign(self) -> f64 {
        match self {
            Face::PosX | Face::PosY | Face::PosZ => 1.0,
            Face::NegX | Face::NegY | Face::NegZ => -1.0,
        }
    }

    /// The face on the other side of the module (where a `reflect` edge grows the mirror).
    pub fn opposite(self) -> Face {
        match self {
            Face::PosX => Face::NegX,
            Face::NegX => Face::PosX,
            Face::PosY => Face::NegY,
            Face::NegY => Face::PosY,
            Face::PosZ => Face::NegZ,
            Face::NegZ => Face::PosZ,
        }
    }

    /// Right-handed face frame `(u, v, n)` in the module frame, with `u × v = n`, `n` the
    /// outward normal: for the face with normal `s·e_k`, `u = e_(k+1)`, `v = s·e_(k+2)`
    /// (indices mod 3). So +x: (y, z, x); -x: (y, -z, -x); +y: (z, x, y); -y: (z, -x, -y);
    /// +z: (x, y, z); -z: (x, -y, -z). Edge genes `u`, `v` and [`JointAxis`] refer to it.
    pub fn frame(self) -> [[f64; 3]; 3] {
        let k = self.axis();
        let s = self.sign();
        let mut u = [0.0; 3];
        let mut v = [0.0; 3];
        let mut n = [0.0; 3];
        u[(k + 1) % 3] = 1.0;
        v[(k + 2) % 3] = s;
        n[k] = s;
        [u, v, n]
    }
}

impl JointAxis {
    pub const ALL: [JointAxis; 3] = [JointAxis::TangentU, JointAxis::TangentV, JointAxis::Normal];
}

impl SensorChannel {
    /// All channels, `None` first.
    pub const ALL: [SensorChannel; 14] = [
        SensorChannel::None,
        SensorChannel::JointAngle,
        SensorChannel::JointSpeed,
        SensorChannel::JointTorque,
        SensorChannel::GravityX,
        SensorChannel::GravityY,
        SensorChannel::GravityZ,
        SensorChannel::LinVelX,
        SensorChannel::LinVelY,
        SensorChannel::LinVelZ,
        SensorChannel::AngVelX,
        SensorChannel::AngVelY,
        SensorChannel::AngVelZ,
        SensorChannel::Touch,
    ];
}

impl Node {
    /// A node with all-zero local controller (10 → 3, no hidden layer), no sensors and a
    /// ±π/4 joint: a starting point for hand-made genomes.
    pub fn simple(size: [f64; 3], recursion_limit: u8, axis: JointAxis) -> Node {
        Node {
            size,
            recursion_limit,
            joint: JointGene {
                axis,
                range: std::f64::consts::FRAC_PI_4,
            },
            sensors: [SensorChannel::None; SENSOR_SLOTS],
            controller: Mlp::zeros(&[MLP_INPUTS, MLP_OUTPUTS]),
        }
    }
}

impl Edge {
    /// An edge at the face centre, no rotation, no reflection, not terminal-only.
    pub fn new(from: usize, to: usize, face: Face) -> Edge {
        Edge {
            from,
            to,
            face,
            u: 0.0,
            v: 0.0,
            rotation: 0,
            reflect: false,
            terminal_only: false,
        }
    }
}

impl Genome {
    /// A genome from nodes and edges with an all-zero global controller and the default
    /// frequency range (0.25–2 Hz). Not validated.
    pub fn from_parts(nodes: Vec<Node>, edges: Vec<Edge>) -> Genome {
        Genome {
            format_version: GENOME_FORMAT_VERSION,
            nodes,
            edges,
            global: Mlp::zeros(&[MLP_INPUTS, MLP_OUTPUTS]),
            freq_range: [0.25, 2.0],
        }
    }

    /// Indices into `edges` of the out-edges of `node`, in genome order (the order
    /// development follows them).
    pub fn out_edges(&self, node: usize) -> impl Iterator<Item = usize> + '_ {
        self.edges
            .iter()
            .enumerate()
            .filter(move |(_, e)| e.from == node)
            .map(|(i, _)| i)
    }
}
