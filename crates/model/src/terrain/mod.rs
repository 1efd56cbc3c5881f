//! The ground a robot walks on (config `[environment]`, docs/config.md): flat (the paper's
//! infinite plane), a slope, a seeded rugged height field, a staircase, or a height map read
//! from a file.
//!
//! One engine-neutral description, [`Ground`], is built once per config and given to both
//! engines, so MuJoCo (crates/model/src/mjcf) and Rapier (crates/sim/src/rapier.rs) see the same surface:
//! * flat: the scene template's plane, untouched (bit-identical to before terrain existed);
//! * slope: the plane tilted (exact in both engines: a MuJoCo plane with `zaxis`, a Rapier
//!   half-space with that normal);
//! * steps: the flat plane plus one box per step (exact in both: boxes and cuboids);
//! * rugged and file: a height field ([`HeightGrid`]) — MuJoCo's `hfield` read from a
//!   binary file (`terrain.bin`, beside `robot.xml` in an export) and Rapier's
//!   `HeightField`, triangulated along the same diagonals — with the flat plane
//!   [`FIELD_SKIRT`] below the field's lowest point beyond its edges.
//!
//! Heights are world z (m). Objectives do not change: dis and the target count horizontal
//! progress of the centre of mass along the heading, so a robot that climbs a slope is scored
//! on how far it got across the map, not along the incline.

use crate::phenotype::Phenotype;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// How far below a height field's lowest point the plane beyond its edges lies (m).
pub const FIELD_SKIRT: f64 = 0.05;
/// Depth of a MuJoCo height field's solid base below its lowest point (m).
pub const FIELD_BASE: f64 = 0.1;
/// Most points a height field may have (2²², e.g. 2048 × 2048), far below MuJoCo 2.2's
/// buffer limit (crates/base/src/screen.rs).
pub const MAX_FIELD_POINTS: usize = 1 << 22;
/// Largest height-map file (`terrain = "file"`) modevo reads (bytes): 256 MiB, room for
/// [`MAX_FIELD_POINTS`] values of a CSV at 64 characters each, and 8× a 16-bit RGBA PNG of
/// 2048 × 2048 stored without compression.
pub const MAX_MAP_BYTES: u64 = 256 << 20;
/// The file name of a height field's data in an export and in MuJoCo's virtual file system.
pub const FIELD_FILE: &str = "terrain.bin";
/// Half-width of each step across the staircase (m).
pub const STEP_HALF_WIDTH: f64 = 5.0;
/// Length of the landing beyond the last step (m).
pub const STEP_LANDING: f64 = 5.0;

/// The `[environment]` section: which terrain, and its shape. Written as an internally
/// tagged table (`terrain = "slope"` and the kind's keys); read through
/// [`EnvironmentKeys`], so that every error names its key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(
    tag = "terrain",
    rename_all = "lowercase",
    try_from = "EnvironmentKeys"
)]
pub enum Terrain {
    /// The paper's infinite flat floor at z = 0.
    #[default]
    Flat,
    /// A plane through the origin rising at `angle` degrees towards `direction`.
    Slope {
        /// Inclination (degrees, −60…60): positive rises towards `direction`.
        angle: f64,
        /// Compass direction of the rise (degrees counter-clockwise from +x).
        direction: f64,
    },
    /// A seeded random height field: a sum of plane waves around `wavelength`, rescaled so
    /// that its lowest point is at z = 0 and its highest at `amplitude`.
    Rugged {
        /// Peak-to-valley height of the whole field (m).
        amplitude: f64,
        /// Typical distance between bumps (m); the waves' wavelengths span ½…2× it.
        wavelength: f64,
        /// Side of the square field, centred on the start (m).
        size: f64,
        /// Grid spacing (m). MuJoCo's cost grows with the cells a module covers: 0.05 m
        /// (the default) took 1.5× the wall time of flat ground for a 7-module walker, 0.02 m 2.4×.
        resolution: f64,
        /// Seed of the field (the same seed is the same ground, whatever the run's seed).
        seed: u64,
    },
    /// A staircase rising towards `direction`: `count` steps of `height` and `depth`, the
    /// first edge `start` metres ahead of the start, then a landing.
    Steps {
        height: f64,
        depth: f64,
        start: f64,
        count: usize,
        /// Compass direction of the climb (degrees counter-clockwise from +x).
        direction: f64,
    },
    /// A height map from a file: a PNG (grey or colour, 8 or 16 bit; its luminance × `height`
    /// metres) or a CSV of numbers (× `height`, so metres with the default 1). The first row
    /// is the far (+y) edge, as a map is read; the first column the −x edge. The map spans
    /// `size` = [x, y] metres centred on the start.
    File {
        /// The file, relative to the config file's folder.
        path: PathBuf,
        /// Extent [x, y] of the map (m).
        size: [f64; 2],
        /// Metres per unit of the file's values (PNG: per full white).
        height: f64,
        /// The map as read (filled by [`Terrain::load_file`]).
        #[serde(skip)]
        grid: Option<Arc<HeightGrid>>,
    },
}

fn default_slope_angle() -> f64 {
    10.0
}
fn default_amplitude() -> f64 {
    0.03
}
fn default_wavelength() -> f64 {
    0.3
}
fn default_field_size() -> f64 {
    4.0
}
fn default_resolution() -> f64 {
    0.05
}
fn default_step_height() -> f64 {
    0.02
}
fn default_step_depth() -> f64 {
    0.25
}
fn default_step_start() -> f64 {
    0.3
}
fn default_step_count() -> usize {
    8
}
fn default_file_height() -> f64 {
    1.0
}

/// The keys each `terrain` kind takes besides `terrain` itself (docs/config.md's table).
pub const TERRAIN_KEYS: [(&str, &[&str]); 5] = [
    ("flat", &[]),
    ("slope", &["angle", "direction"]),
    (
        "rugged",
        &["amplitude", "wavelength", "size", "resolution", "seed"],
    ),
    ("steps", &["height", "depth", "start", "count", "direction"]),
    ("file", &["path", "size", "height"]),
];

/// `[environment]` as written: every key of every kind, each optional. serde reads it as a
/// plain table, so a value of the wrong type is reported at its key (`environment.angle`,
/// its line), and [`Terrain::from_keys`] then tells a key that belongs to another kind
/// (`angle` on flat ground) from an unknown one, naming it.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentKeys {
    pub terrain: Option<String>,
    pub angle: Option<f64>,
    pub direction: Option<f64>,
    pub amplitude: Option<f64>,
    pub wavelength: Option<f64>,
    pub size: Option<SizeKey>,
    pub resolution: Option<f64>,
    pub seed: Option<u64>,
    pub height: Option<f64>,
    pub depth: Option<f64>,
    pub start: Option<f64>,
    pub count: Option<usize>,
    pub path: Option<PathBuf>,
}

/// `environment.size`: one number (a rugged field's side) or two (a file map's [x, y]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SizeKey {
    Side(f64),
    Extent([f64; 2]),
}

impl<'de> Deserialize<'de> for SizeKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, IgnoredAny, SeqAccess, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SizeKey;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a number of metres (terrain = \"rugged\") or [x, y] in metres (terrain = \"file\")",
                )
            }
            fn visit_f64<E: Error>(self, v: f64) -> Result<SizeKey, E> {
                Ok(SizeKey::Side(v))
            }
            fn visit_i64<E: Error>(self, v: i64) -> Result<SizeKey, E> {
                Ok(SizeKey::Side(v as f64))
            }
            fn visit_u64<E: Error>(self, v: u64) -> Result<SizeKey, E> {
                Ok(SizeKey::Side(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<SizeKey, A::Error> {
                let x = a
                    .next_element::<f64>()?
                    .ok_or_else(|| A::Error::invalid_length(0, &self))?;
                let y = a
                    .next_element::<f64>()?
                    .ok_or_else(|| A::Error::invalid_length(1, &self))?;
                let mut n = 2;
                while a.next_element::<IgnoredAny>()?.is_some() {
                    n += 1;
                }
                if n > 2 {
                    return Err(A::Error::invalid_length(n, &self));
                }
                Ok(SizeKey::Extent([x, y]))
            }
        }
        d.deserialize_any(V)
    }
}

impl TryFrom<EnvironmentKeys> for Terrain {
    type Error = String;
    fn try_from(k: EnvironmentKeys) -> Result<Terrain, String> {
        Terrain::from_keys(k).map_err(|(field, reason)| format!("`{field}` {reason}"))
    }
}

impl Terrain {
    /// The terrain an `[environment]` table describes, its keys' defaults filled in; the
    /// error names the key (`environment.<key>`) and the reason: a missing or unknown
    /// `terrain`, a key of another kind (`angle` with `terrain = "flat"`), a `size` of the
    /// wrong shape, a missing `path` or `size` of a file map. Ranges are
    /// [`Terrain::validate`]'s.
    pub fn from_keys(k: EnvironmentKeys) -> Result<Terrain, (String, String)> {
        let bad = |key: &str, why: String| Err((format!("environment.{key}"), why));
        let kinds = || {
            TERRAIN_KEYS
                .iter()
                .map(|(kind, _)| format!("\"{kind}\""))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let Some(kind) = k.terrain.as_deref() else {
            return bad(
                "terrain",
                format!("is missing: the section needs terrain = one of {}", kinds()),
            );
        };
        let Some(&(_, allowed)) = TERRAIN_KEYS.iter().find(|(name, _)| *name == kind) else {
            return bad(
                "terrain",
                format!("must be one of {}, got {kind:?}", kinds()),
            );
        };
        let given = [
            ("angle", k.angle.is_some()),
            ("direction", k.direction.is_some()),
            ("amplitude", k.amplitude.is_some()),
            ("wavelength", k.wavelength.is_some()),
            ("size", k.size.is_some()),
            ("resolution", k.resolution.is_some()),
            ("seed", k.seed.is_some()),
            ("height", k.height.is_some()),
            ("depth", k.depth.is_some()),
            ("start", k.start.is_some()),
            ("count", k.count.is_some()),
            ("path", k.path.is_some()),
        ];
        for (key, set) in given {
            if set && !allowed.contains(&key) {
                let owners: Vec<String> = TERRAIN_KEYS
                    .iter()
                    .filter(|(_, keys)| keys.contains(&key))
                    .map(|(name, _)| format!("\"{name}\""))
                    .collect();
                return bad(
                    key,
                    format!(
                        "applies to terrain = {}, not \"{kind}\"",
                        owners.join(" or ")
                    ),
                );
            }
        }
        Ok(match kind {
            "flat" => Terrain::Flat,
            "slope" => Terrain::Slope {
                angle: k.angle.unwrap_or_else(default_slope_angle),
                direction: k.direction.unwrap_or(0.0),
            },
            "rugged" => Terrain::Rugged {
                amplitude: k.amplitude.unwrap_or_else(default_amplitude),
                wavelength: k.wavelength.unwrap_or_else(default_wavelength),
                size: match k.size {
                    None => default_field_size(),
                    Some(SizeKey::Side(s)) => s,
                    Some(SizeKey::Extent([x, y])) => {
                        return bad(
                            "size",
                            format!(
                                "is one number for terrain = \"rugged\" (the side of the square field, m), got [{x}, {y}]"
                            ),
                        )
                    }
                },
                resolution: k.resolution.unwrap_or_else(default_resolution),
                seed: k.seed.unwrap_or(0),
            },
            "steps" => Terrain::Steps {
                height: k.height.unwrap_or_else(default_step_height),
                depth: k.depth.unwrap_or_else(default_step_depth),
                start: k.start.unwrap_or_else(default_step_start),
                count: k.count.unwrap_or_else(default_step_count),
                direction: k.direction.unwrap_or(0.0),
            },
            _ => Terrain::File {
                path: match k.path {
                    Some(p) => p,
                    None => {
                        return bad(
                            "path",
                            "is required for terrain = \"file\": the PNG or CSV height map, relative to the config's folder".into(),
                        )
                    }
                },
                size: match k.size {
                    Some(SizeKey::Extent(e)) => e,
                    Some(SizeKey::Side(s)) => {
                        return bad(
                            "size",
                            format!(
                                "is [x, y] for terrain = \"file\" (the map's extent, m), got {s}"
                            ),
                        )
                    }
                    None => {
                        return bad(
                            "size",
                            "is required for terrain = \"file\": the map's extent [x, y] in metres".into(),
                        )
                    }
                },
                height: k.height.unwrap_or_else(default_file_height),
                grid: None,
            },
        })
    }
}

/// A height field on a regular grid, stored as MuJoCo stores it: `data[r * ncol + c]` is the
/// point at x = −half[0] + c·2·half[0]/(ncol − 1), y = −half[1] + r·2·half[1]/(nrow − 1),
/// normalised to [0, 1] (its minimum exactly 0 and its maximum exactly 1, so MuJoCo's own
/// normalisation leaves every value unchanged), at height z_min + elevation·data.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightGrid {
    pub nrow: usize,
    pub ncol: usize,
    /// Half extents (x, y) of the field (m).
    pub half: [f64; 2],
    /// Height of the field's lowest point (m).
    pub z_min: f64,
    /// Height of its highest point above its lowest (m, > 0).
    pub elevation: f64,
    pub data: Vec<f32>,
}

impl HeightGrid {
    /// From heights in metres, row-major with row 0 at −y; the heights must not all be
    /// equal.
    pub fn from_heights(
        nrow: usize,
        ncol: usize,
        half: [f64; 2],
        heights: &[f64],
    ) -> Result<Self, String> {
        if nrow < 2 || ncol < 2 {
            return Err(format!(
                "a height map needs at least 2 × 2 points, got {nrow} × {ncol}"
            ));
        }
        if nrow * ncol > MAX_FIELD_POINTS {
            return Err(format!(
                "{nrow} × {ncol} points exceed modevo's limit of {MAX_FIELD_POINTS}"
            ));
        }
        debug_assert_eq!(heights.len(), nrow * ncol);
        if let Some(bad) = heights.iter().find(|h| !h.is_finite()) {
            return Err(format!("a height is not a finite number: {bad}"));
        }
        let lo = heights.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi - lo < 1e-9 {
            return Err("the height map is flat (use terrain = \"flat\")".into());
        }
        let data = heights
            .iter()
            .map(|&h| ((h - lo) / (hi - lo)) as f32)
            .collect();
        Ok(HeightGrid {
            nrow,
            ncol,
            half,
            z_min: lo,
            elevation: hi - lo,
            data,
        })
    }

    /// Height (m) of grid point (row r, column c).
    #[inline]
    pub fn point(&self, r: usize, c: usize) -> f64 {
        self.z_min + self.elevation * self.data[r * self.ncol + c] as f64
    }

    fn spacing(&self) -> [f64; 2] {
        [
            2.0 * self.half[0] / (self.ncol - 1) as f64,
            2.0 * self.half[1] / (self.nrow - 1) as f64,
        ]
    }

    /// Height (m) of the surface at (x, y), triangulated as both engines do: each cell is
    /// split along the diagonal from its (−x, −y) corner to its (+x, +y) corner. Outside the
    /// field, None.
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let [dx, dy] = self.spacing();
        let u = (x + self.half[0]) / dx;
        let v = (y + self.half[1]) / dy;
        if !(0.0..=(self.ncol - 1) as f64).contains(&u)
            || !(0.0..=(self.nrow - 1) as f64).contains(&v)
        {
            return None;
        }
        let c = (u.floor() as usize).min(self.ncol - 2);
        let r = (v.floor() as usize).min(self.nrow - 2);
        let (u, v) = (u - c as f64, v - r as f64);
        let h00 = self.point(r, c);
        let h10 = self.point(r, c + 1);
        let h01 = self.point(r + 1, c);
        let h11 = self.point(r + 1, c + 1);
        Some(if v >= u {
            h00 + v * (h01 - h00) + u * (h11 - h01)
        } else {
            h00 + u * (h10 - h00) + v * (h11 - h10)
        })
    }

    /// The highest grid point of every cell that meets the rectangle [x0, x1] × [y0, y1]
    /// (an upper bound of the surface over it); None if the rectangle misses the field.
    pub fn max_over(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Option<f64> {
        let [dx, dy] = self.spacing();
        let col = |x: f64| (x + self.half[0]) / dx;
        let row = |y: f64| (y + self.half[1]) / dy;
        let c0 = col(x0).floor().max(0.0);
        let c1 = col(x1).ceil().min((self.ncol - 1) as f64);
        let r0 = row(y0).floor().max(0.0);
        let r1 = row(y1).ceil().min((self.nrow - 1) as f64);
        if c0 > c1 || r0 > r1 {
            return None;
        }
        let mut best = f64::NEG_INFINITY;
        for r in r0 as usize..=r1 as usize {
            for c in c0 as usize..=c1 as usize {
                best = best.max(self.point(r, c));
            }
        }
        Some(best)
    }

    /// The field as MuJoCo's custom binary height-field file: nrow, ncol (int32) and the
    /// normalised data (float32), little-endian.
    pub fn to_mujoco_bin(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(8 + 4 * self.data.len());
        out.extend_from_slice(&(self.nrow as i32).to_le_bytes());
        out.extend_from_slice(&(self.ncol as i32).to_le_bytes());
        for &d in &self.data {
            out.extend_from_slice(&d.to_le_bytes());
        }
        out
    }
}

/// A box of a staircase (world frame).
#[derive(Clone, Debug, PartialEq)]
pub struct StepBox {
    pub centre: [f64; 3],
    pub half: [f64; 3],
    /// Rotation about z (rad).
    pub yaw: f64,
}

/// The ground both engines build, from [`Terrain::ground`].
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Ground {
    /// The plane z = 0 (the scene template's floor as it is).
    #[default]
    Flat,
    /// The plane through the origin with this upward unit normal.
    Plane { normal: [f64; 3] },
    /// The plane z = 0 and boxes on it.
    Steps(Vec<StepBox>),
    /// A height field (the plane [`FIELD_SKIRT`] below its lowest point beyond it).
    Field(Arc<HeightGrid>),
}

impl Ground {
    pub fn is_flat(&self) -> bool {
        matches!(self, Ground::Flat)
    }

    /// Height (m) of the floor plane (flat, steps: 0; a field's skirt: below its lowest
    /// point).
    pub fn floor_z(&self) -> f64 {
        match self {
            Ground::Field(g) => g.z_min - FIELD_SKIRT,
            _ => 0.0,
        }
    }

    /// Height (m) of the ground's top surface at (x, y).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        match self {
            Ground::Flat => 0.0,
            Ground::Plane { normal: n } => -(n[0] * x + n[1] * y) / n[2],
            Ground::Steps(boxes) => boxes
                .iter()
                .filter(|b| {
                    let (s, c) = b.yaw.sin_cos();
                    let (px, py) = (x - b.centre[0], y - b.centre[1]);
                    let (lx, ly) = (c * px + s * py, -s * px + c * py);
                    lx.abs() <= b.half[0] && ly.abs() <= b.half[1]
                })
                .map(|b| b.centre[2] + b.half[2])
                .fold(0.0, f64::max),
            Ground::Field(g) => g.height_at(x, y).unwrap_or(self.floor_z()),
        }
    }

    /// How high to lift the robot's design posture so that its lowest point clears the
    /// ground under it by `clearance` (m). Flat ground gives exactly
    /// [`crate::phenotype::lift_height`]; a slope is exact corner by corner; steps and fields
    /// take the highest ground under each module's footprint (its bounding rectangle).
    pub fn lift(&self, p: &Phenotype, clearance: f64) -> f64 {
        if self.is_flat() {
            return crate::phenotype::lift_height(p, clearance);
        }
        let mut lift = f64::NEG_INFINITY;
        for m in &p.modules {
            let r = m.rotation.to_rotation_matrix();
            let corners: Vec<Vector3<f64>> = (0..8)
                .map(|corner| {
                    let sign = |b: usize| if corner & (1 << b) != 0 { 1.0 } else { -1.0 };
                    m.position
                        + r * Vector3::new(
                            sign(0) * m.half_size.x,
                            sign(1) * m.half_size.y,
                            sign(2) * m.half_size.z,
                        )
                })
                .collect();
            match self {
                Ground::Plane { .. } => {
                    for c in &corners {
                        lift = lift.max(clearance + self.height_at(c.x, c.y) - c.z);
                    }
                }
                _ => {
                    let (mut x0, mut x1, mut y0, mut y1, mut z0) = (
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                    );
                    for c in &corners {
                        x0 = x0.min(c.x);
                        x1 = x1.max(c.x);
                        y0 = y0.min(c.y);
                        y1 = y1.max(c.y);
                        z0 = z0.min(c.z);
                    }
                    lift = lift.max(clearance + self.max_over(x0, x1, y0, y1) - z0);
                }
            }
        }
        if lift.is_finite() {
            lift
        } else {
            clearance
        }
    }

    /// An upper bound of the ground's height over the rectangle [x0, x1] × [y0, y1].
    fn max_over(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        match self {
            Ground::Flat => 0.0,
            Ground::Plane { .. } => [(x0, y0), (x0, y1), (x1, y0), (x1, y1)]
                .iter()
                .map(|&(x, y)| self.height_at(x, y))
                .fold(f64::NEG_INFINITY, f64::max),
            Ground::Steps(boxes) => boxes
                .iter()
                .filter(|b| {
                    // The step's bounding rectangle against the module's.
                    let (s, c) = b.yaw.sin_cos();
                    let ex = c.abs() * b.half[0] + s.abs() * b.half[1];
                    let ey = s.abs() * b.half[0] + c.abs() * b.half[1];
                    b.centre[0] - ex <= x1
                        && b.centre[0] + ex >= x0
                        && b.centre[1] - ey <= y1
                        && b.centre[1] + ey >= y0
                })
                .map(|b| b.centre[2] + b.half[2])
                .fold(0.0, f64::max),
            Ground::Field(g) => g
                .max_over(x0, x1, y0, y1)
                .unwrap_or(self.floor_z())
                .max(self.floor_z()),
        }
    }
}

/// The unit vector of a compass direction (degrees counter-clockwise from +x).
fn heading(direction_deg: f64) -> [f64; 2] {
    let (s, c) = direction_deg.to_radians().sin_cos();
    [c, s]
}

impl Terrain {
    pub fn is_flat(&self) -> bool {
        *self == Terrain::Flat
    }

    /// The terrain's name as in the config ("flat", "slope", …).
    pub fn kind(&self) -> &'static str {
        match self {
            Terrain::Flat => "flat",
            Terrain::Slope { .. } => "slope",
            Terrain::Rugged { .. } => "rugged",
            Terrain::Steps { .. } => "steps",
            Terrain::File { .. } => "file",
        }
    }

    /// One line for reports: "terrain rugged (amplitude 0.03 m, …)".
    pub fn describe(&self) -> String {
        let n = modevo_base::num;
        match self {
            Terrain::Flat => "terrain flat".into(),
            Terrain::Slope { angle, direction } => {
                format!("terrain slope ({}° rising towards {}°)", n(*angle), n(*direction))
            }
            Terrain::Rugged {
                amplitude,
                wavelength,
                size,
                resolution,
                seed,
            } => format!(
                "terrain rugged (amplitude {} m, wavelength {} m, {} m field, {} m grid, seed {seed})",
                n(*amplitude),
                n(*wavelength),
                n(*size),
                n(*resolution)
            ),
            Terrain::Steps {
                height,
                depth,
                start,
                count,
                direction,
            } => format!(
                "terrain steps ({count} of {} m × {} m from {} m, towards {}°)",
                n(*height),
                n(*depth),
                n(*start),
                n(*direction)
            ),
            Terrain::File {
                path, size, height, ..
            } => format!(
                "terrain file ({}, {} × {} m, × {} m)",
                path.display(),
                n(size[0]),
                n(size[1]),
                n(*height)
            ),
        }
    }

    /// Checks ranges; the error names the key (`environment.<key>`) and the reason.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: String| Err((format!("environment.{k}"), r));
        let positive = |k: &str, v: f64, max: f64| {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                bad(k, format!("must be a number in (0, {max}], got {v}"))
            } else {
                Ok(())
            }
        };
        let finite = |k: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                bad(k, format!("must be a finite number, got {v}"))
            }
        };
        match self {
            Terrain::Flat => Ok(()),
            Terrain::Slope { angle, direction } => {
                finite("direction", *direction)?;
                if !(angle.is_finite() && angle.abs() <= 60.0) {
                    return bad(
                        "angle",
                        format!("must be between −60 and 60 degrees, got {angle}"),
                    );
                }
                Ok(())
            }
            Terrain::Rugged {
                amplitude,
                wavelength,
                size,
                resolution,
                ..
            } => {
                positive("amplitude", *amplitude, 1.0)?;
                positive("size", *size, 100.0)?;
                positive("wavelength", *wavelength, 100.0)?;
                positive("resolution", *resolution, 100.0)?;
                // A bound between two keys blames the one the user moved from its default
                // (the other is shown with its value): `size = 1e-9` is about the size, not
                // about the default wavelength it is smaller than.
                let n = modevo_base::num;
                let shown = |v: f64, default: f64| {
                    if v == default {
                        format!("{} m, the default", n(v))
                    } else {
                        format!("{} m", n(v))
                    }
                };
                let (w0, s0, r0) = (
                    default_wavelength(),
                    default_field_size(),
                    default_resolution(),
                );
                if wavelength > size {
                    return if *size != s0 || *wavelength == w0 {
                        bad(
                            "size",
                            format!(
                                "= {} m is smaller than the wavelength ({}): the field must span at least one wavelength",
                                n(*size),
                                shown(*wavelength, w0)
                            ),
                        )
                    } else {
                        bad(
                            "wavelength",
                            format!(
                                "= {} m is larger than the field (size = {}): the field must span at least one wavelength",
                                n(*wavelength),
                                shown(*size, s0)
                            ),
                        )
                    };
                }
                if *resolution > wavelength / 2.0 {
                    return if *resolution != r0 || *wavelength == w0 {
                        bad(
                            "resolution",
                            format!(
                                "= {} m is coarser than half the wavelength ({}): a wave needs at least two grid cells",
                                n(*resolution),
                                shown(*wavelength, w0)
                            ),
                        )
                    } else {
                        bad(
                            "wavelength",
                            format!(
                                "= {} m is less than twice the grid resolution ({}): a wave needs at least two grid cells",
                                n(*wavelength),
                                shown(*resolution, r0)
                            ),
                        )
                    };
                }
                let points = (size / resolution).round() + 1.0;
                if points * points > MAX_FIELD_POINTS as f64 {
                    let why = format!(
                        "{} m over {} m makes {points} × {points} points, more than modevo's limit of {MAX_FIELD_POINTS}",
                        n(*resolution),
                        n(*size)
                    );
                    return if *resolution != r0 || *size == s0 {
                        bad("resolution", why)
                    } else {
                        bad("size", why)
                    };
                }
                Ok(())
            }
            Terrain::Steps {
                height,
                depth,
                start,
                count,
                direction,
            } => {
                positive("height", *height, 1.0)?;
                positive("depth", *depth, 10.0)?;
                finite("direction", *direction)?;
                if !(start.is_finite() && (0.0..=10.0).contains(start)) {
                    return bad("start", format!("must be in [0, 10] m, got {start}"));
                }
                if !(1..=100).contains(count) {
                    return bad("count", format!("must be 1…100, got {count}"));
                }
                Ok(())
            }
            Terrain::File {
                path, size, height, ..
            } => {
                if path.as_os_str().is_empty() {
                    return bad("path", "is empty: it must name a PNG or CSV file".into());
                }
                positive("size[0]", size[0], 1000.0)?;
                positive("size[1]", size[1], 1000.0)?;
                positive("height", *height, 100.0)?;
                Ok(())
            }
        }
    }

    /// Reads a `file` terrain's map, `path` taken relative to `base` (the config file's
    /// folder; None: the current directory), and anchors `path` there so that a written
    /// config finds it again. Other terrains are left as they are.
    pub fn load_file(&mut self, base: Option<&Path>) -> Result<(), (String, String)> {
        let Terrain::File {
            path,
            size,
            height,
            grid,
        } = self
        else {
            return Ok(());
        };
        if path.as_os_str().is_empty() {
            return Err((
                "environment.path".into(),
                "is empty: it must name a PNG or CSV file".into(),
            ));
        }
        let full = match base {
            Some(b) if path.is_relative() => b.join(&*path),
            _ => path.clone(),
        };
        let shown = format!("is {:?}", path.display().to_string());
        let map = read_map(&full).map_err(|r| {
            (
                "environment.path".to_owned(),
                format!("{shown}: {}: {r}", full.display()),
            )
        })?;
        let heights: Vec<f64> = map.values.iter().map(|v| v * *height).collect();
        let g =
            HeightGrid::from_heights(map.rows, map.cols, [size[0] / 2.0, size[1] / 2.0], &heights)
                .map_err(|r| {
                    (
                        "environment.path".to_owned(),
                        format!("{shown}: {}: {r}", full.display()),
                    )
                })?;
        *grid = Some(Arc::new(g));
        *path = std::path::absolute(&full).unwrap_or(full);
        Ok(())
    }

    /// The ground this terrain builds. A `file` terrain must have been loaded.
    pub fn ground(&self) -> Result<Ground, String> {
        Ok(match self {
            Terrain::Flat => Ground::Flat,
            &Terrain::Slope { angle, direction } => {
                let [dx, dy] = heading(direction);
                let (s, c) = angle.to_radians().sin_cos();
                Ground::Plane {
                    normal: [-s * dx, -s * dy, c],
                }
            }
            &Terrain::Rugged {
                amplitude,
                wavelength,
                size,
                resolution,
                seed,
            } => Ground::Field(Arc::new(rugged_field(
                amplitude, wavelength, size, resolution, seed,
            )?)),
            &Terrain::Steps {
                height,
                depth,
                start,
                count,
                direction,
            } => {
                let [dx, dy] = heading(direction);
                let yaw = direction.to_radians();
                let boxes = (1..=count)
                    .map(|k| {
                        let near = start + (k - 1) as f64 * depth;
                        let far = if k == count {
                            near + depth + STEP_LANDING
                        } else {
                            near + depth
                        };
                        let along = 0.5 * (near + far);
                        let top = k as f64 * height;
                        StepBox {
                            centre: [along * dx, along * dy, 0.5 * top],
                            half: [0.5 * (far - near), STEP_HALF_WIDTH, 0.5 * top],
                            yaw,
                        }
                    })
                    .collect();
                Ground::Steps(boxes)
            }
            Terrain::File { grid, path, .. } => match grid {
                Some(g) => Ground::Field(g.clone()),
                None => {
                    return Err(format!(
                        "environment.path: the height map {} was not loaded (Terrain::load_file; Config::load does it)",
                        path.display()
                    ))
                }
            },
        })
    }
}

/// A seeded rugged field: 32 plane waves with random directions and phases, wavelengths
/// log-uniform in ½…2× `wavelength`, amplitudes proportional to their wavelengths,
/// rescaled to [0, `amplitude`].
pub fn rugged_field(
    amplitude: f64,
    wavelength: f64,
    size: f64,
    resolution: f64,
    seed: u64,
) -> Result<HeightGrid, String> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7e44_a1f0_5eed_0001);
    let waves: Vec<[f64; 4]> = (0..32)
        .map(|_| {
            let lambda = wavelength * 2f64.powf(rng.random_range(-1.0..1.0));
            let theta = rng.random_range(0.0..std::f64::consts::TAU);
            let phase = rng.random_range(0.0..std::f64::consts::TAU);
            let k = std::f64::consts::TAU / lambda;
            [k * theta.cos(), k * theta.sin(), phase, lambda]
        })
        .collect();
    let n = ((size / resolution).round() as usize + 1).max(2);
    let half = size / 2.0;
    let step = size / (n - 1) as f64;
    let mut heights = Vec::with_capacity(n * n);
    for r in 0..n {
        let y = -half + r as f64 * step;
        for c in 0..n {
            let x = -half + c as f64 * step;
            heights.push(
                waves
                    .iter()
                    .map(|w| w[3] * (w[0] * x + w[1] * y + w[2]).cos())
                    .sum::<f64>(),
            );
        }
    }
    let g = HeightGrid::from_heights(n, n, [half, half], &heights)?;
    // Rescale to [0, amplitude] (the normalised data stays as it is).
    Ok(HeightGrid {
        z_min: 0.0,
        elevation: amplitude,
        ..g
    })
}

/// Values of a height-map file, row-major with row 0 at −y.
struct Map {
    rows: usize,
    cols: usize,
    values: Vec<f64>,
}

/// A height map as decoded: rows, columns, values row-major with the far (+y) row first.
type Decoded = (usize, usize, Vec<f64>);

fn read_map(path: &Path) -> Result<Map, String> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let read: fn(&[u8]) -> Result<Decoded, String> = match ext.as_str() {
        "png" => read_png,
        "csv" | "txt" => read_csv,
        other => {
            return Err(format!(
                "unknown height-map format {other:?}: use a .png or a .csv file"
            ))
        }
    };
    let bytes = modevo_base::read_user_file(path, MAX_MAP_BYTES, "a height map")
        .map_err(|e| e.to_string())?;
    let (rows, cols, mut values) = read(&bytes)?;
    // Files list the far (+y) row first; the grid starts at −y.
    let mut flipped = Vec::with_capacity(values.len());
    for r in (0..rows).rev() {
        flipped.extend_from_slice(&values[r * cols..(r + 1) * cols]);
    }
    values = flipped;
    Ok(Map { rows, cols, values })
}

fn read_csv(bytes: &[u8]) -> Result<Decoded, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "the CSV is not UTF-8 text".to_string())?;
    let mut values = Vec::new();
    let mut cols = None;
    let mut rows = 0;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let row: Result<Vec<f64>, String> = line
            .split([',', ';', ' ', '\t'])
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| format!("line {}: {s:?} is not a finite number", i + 1))
            })
            .collect();
        let row = row?;
        match cols {
            None => cols = Some(row.len()),
            Some(n) if n != row.len() => {
                return Err(format!(
                    "line {}: {} values, the first row has {n}",
                    i + 1,
                    row.len()
                ))
            }
            _ => {}
        }
        values.extend(row);
        rows += 1;
        if values.len() > MAX_FIELD_POINTS {
            return Err(format!("more than {MAX_FIELD_POINTS} values"));
        }
    }
    let cols = cols.ok_or("the CSV holds no numbers")?;
    Ok((rows, cols, values))
}

fn read_png(bytes: &[u8]) -> Result<Decoded, String> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("not a readable PNG: {e}"))?;
    let (w, h) = {
        let info = reader.info();
        (info.width as usize, info.height as usize)
    };
    if w.saturating_mul(h) > MAX_FIELD_POINTS {
        return Err(format!(
            "{w} × {h} pixels exceed modevo's limit of {MAX_FIELD_POINTS} points"
        ));
    }
    let mut buf = vec![0; reader.output_buffer_size().ok_or("the PNG is too large")?];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("not a readable PNG: {e}"))?;
    let channels = frame.color_type.samples();
    let wide = frame.bit_depth == png::BitDepth::Sixteen;
    let max = if wide { 65535.0 } else { 255.0 };
    let sample = |i: usize| -> f64 {
        if wide {
            u16::from_be_bytes([buf[2 * i], buf[2 * i + 1]]) as f64 / max
        } else {
            buf[i] as f64 / max
        }
    };
    let mut values = Vec::with_capacity(w * h);
    for p in 0..w * h {
        let base = p * channels;
        let v = match frame.color_type {
            png::ColorType::Grayscale | png::ColorType::GrayscaleAlpha => sample(base),
            _ => 0.2126 * sample(base) + 0.7152 * sample(base + 1) + 0.0722 * sample(base + 2),
        };
        values.push(v);
    }
    Ok((h, w, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field() -> HeightGrid {
        // 3 × 3 points over 2 × 2 m; the centre raised.
        let mut h = vec![0.0; 9];
        h[4] = 1.0;
        h[8] = 0.5;
        HeightGrid::from_heights(3, 3, [1.0, 1.0], &h).unwrap()
    }

    #[test]
    fn heights_interpolate_along_the_cells_diagonals() {
        let g = field();
        assert_eq!(g.height_at(0.0, 0.0), Some(1.0));
        assert_eq!(g.height_at(-1.0, -1.0), Some(0.0));
        // On the diagonal from (−1, −1) to (0, 0): half way up.
        assert!((g.height_at(-0.5, -0.5).unwrap() - 0.5).abs() < 1e-12);
        // (−0.75, −0.25) lies on the cell's other diagonal, (−1, 0)–(0, −1), whose ends are
        // both at 0: split along that one the surface would be 0 there; split as the
        // engines split it, the point is in the triangle that holds (0, 0) and sits at 0.25.
        assert!((g.height_at(-0.75, -0.25).unwrap() - 0.25).abs() < 1e-12);
        assert_eq!(g.height_at(1.0, 1.0), Some(0.5));
        assert_eq!(g.height_at(1.5, 0.0), None);
        assert_eq!(g.max_over(-0.2, 0.2, -0.2, 0.2), Some(1.0));
    }

    #[test]
    fn normalised_data_is_exact_at_both_ends() {
        let g = rugged_field(0.03, 0.3, 2.0, 0.05, 7).unwrap();
        let lo = g.data.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = g.data.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        assert_eq!((lo, hi), (0.0, 1.0));
        assert_eq!(g.nrow, 41);
        let bin = g.to_mujoco_bin();
        assert_eq!(bin.len(), 8 + 4 * 41 * 41);
        // Same seed, same field; another seed, another.
        assert_eq!(g, rugged_field(0.03, 0.3, 2.0, 0.05, 7).unwrap());
        assert_ne!(g, rugged_field(0.03, 0.3, 2.0, 0.05, 8).unwrap());
    }

    #[test]
    fn steps_rise_towards_their_direction() {
        let t = Terrain::Steps {
            height: 0.02,
            depth: 0.25,
            start: 0.3,
            count: 3,
            direction: 90.0,
        };
        let g = t.ground().unwrap();
        assert_eq!(g.height_at(0.0, 0.0), 0.0);
        assert!((g.height_at(0.0, 0.4) - 0.02).abs() < 1e-12);
        assert!((g.height_at(0.1, 0.9) - 0.06).abs() < 1e-12);
        assert!((g.height_at(0.0, 4.0) - 0.06).abs() < 1e-12);
        assert_eq!(g.height_at(0.4, 0.0), 0.0);
    }

    #[test]
    fn a_slope_rises_at_its_angle() {
        let g = Terrain::Slope {
            angle: 10.0,
            direction: 0.0,
        }
        .ground()
        .unwrap();
        let h = g.height_at(1.0, 5.0);
        assert!((h - 10f64.to_radians().tan()).abs() < 1e-12, "{h}");
    }

    #[test]
    fn maps_read_with_the_far_row_first() {
        let (r, c, v) = read_csv(b"1,2,3\n4,5,6\n").unwrap();
        assert_eq!((r, c), (2, 3));
        assert_eq!(v, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!(read_csv(b"1,2\n3\n").unwrap_err().contains("line 2"));
        assert!(read_csv(b"1,x\n").unwrap_err().contains("\"x\""));
    }
}
