//! Limits on MJCF input, checked before either MuJoCo version sees a model (both FFI
//! crates call [`check_file`] and [`check_str`] before they compile one).
//!
//! MuJoCo 2.2 multiplies sizes from the MJCF in 32-bit `int`s and trusts the product: a
//! builtin texture of 65536 × 65536 texels, a height field of 65536 × 65536 points (in the
//! XML or in the 8-byte header of its binary file) or a mesh face that names vertex
//! 2147483647 overflow into a small buffer and crash the process (SIGSEGV, no message).
//! Other counts make it run until killed: its compiler is quadratic in the number of
//! elements of one kind (20 000 bodies take 4 s, 40 000 geoms 11 s), in `<size nkey>` (10⁵
//! keys take minutes), and a composite of 30 × 30 × 30 particles does not finish. So every
//! model that comes from a user's file or text is scanned here first (quick-xml, following
//! `<include>`s) and refused, with the file, the element, the attribute and the reason,
//! where it asks for more than modevo's limits below. The limits are far above anything a
//! modevo robot or scene uses (a 20-module robot has 21 bodies, a 256 × 256 floor texture)
//! and above the sizes MuJoCo's own sample models use; docs/fuzz.md lists how each was
//! found.
//!
//! The current MuJoCo (4.x, crates/mujoco4) was measured against the same inputs
//! (docs/fuzz.md, "The screen on the current MuJoCo"): it refuses 2.2's crashes with
//! messages of its own, but stays quadratic in keyframes, hangs on huge iteration counts,
//! and has crashes and hangs of its own that 2.2 had no element for — `ccd_iterations`
//! (a 32-bit size that wraps: SIGSEGV in `mj_step`), builtin meshes (`<mesh builtin
//! params>`: an uncaught C++ exception aborts the process, or minutes of meshing),
//! `<replicate>` and `<flexcomp>` counts, `<size memory>`, and sub-models (`<model file>`)
//! that this scan must read too. The limits below cover both versions.

use crate::num;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Why a model did not pass the screen. Each MuJoCo binding turns it into its own error
/// (the same words: `MuJoCo could not load …`, `FILE: …`, `cannot read MJCF file …`).
#[derive(Debug)]
pub enum ScreenError {
    /// Not well-formed XML; `message` names the line.
    Load { model: String, message: String },
    /// The MJCF asks for more than modevo's limits; `message` names the element, its line,
    /// the attribute and the limit.
    Refused { model: String, message: String },
    /// An MJCF file (the model's or an included one) could not be read.
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl std::fmt::Display for ScreenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScreenError::Load { model, message } => {
                write!(f, "MuJoCo could not load {model}: {message}")
            }
            ScreenError::Refused { model, message } => write!(f, "{model}: {message}"),
            ScreenError::Read { path, .. } => write!(f, "cannot read MJCF file {}", path.display()),
        }
    }
}

impl std::error::Error for ScreenError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ScreenError::Read { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Texels of one texture (width × height; 6 × width² for a builtin cube or skybox, whose
/// height MuJoCo ignores): 2²⁴, e.g. 4096 × 4096 (48 MiB of RGB) or a cube of 1672².
pub const MAX_TEXELS: u64 = 1 << 24;
/// Texels of all textures of a model together: 2²⁶ (192 MiB of RGB); MuJoCo 2.2 keeps
/// them in one buffer whose byte count (`ntexdata`) is an `int`.
pub const MAX_TOTAL_TEXELS: u64 = 1 << 26;
/// Points of one height field (nrow × ncol): 2²⁴, e.g. 4096 × 4096.
pub const MAX_HFIELD_POINTS: u64 = 1 << 24;
/// Points of all height fields together: 2²⁶ (`nhfielddata` is an `int` too).
pub const MAX_TOTAL_HFIELD_POINTS: u64 = 1 << 26;
/// Elements of one kind (bodies, geoms, sites, keys…) in a model, includes counted: the
/// compiler's time grows with the square of it (10 000 bodies ≈ 1 s).
pub const MAX_ELEMENTS_PER_KIND: usize = 10_000;
/// Elements of all kinds in a model.
pub const MAX_ELEMENTS: usize = 100_000;
/// Nesting depth of elements, includes counted (tinyxml2, MuJoCo's parser, stops at 100
/// within one file).
pub const MAX_DEPTH: usize = 100;
/// Size of one MJCF file (bytes).
pub const MAX_FILE_BYTES: u64 = 64 << 20;
/// Files a model may include (its own file not counted).
pub const MAX_INCLUDES: usize = 100;
/// Bodies (product of `count`) one `<composite>` (MuJoCo 2.2) or `<flexcomp>` (4.x) may
/// make: 30 × 30 particles take 0.3 s and 120 MiB in 2.2, 60 × 60 take 7 s and 1.1 GiB,
/// 30 × 30 × 30 do not finish; a flexcomp of 30³ takes 4 s in 4.2 and then runs out of
/// memory.
pub const MAX_COMPOSITE_BODIES: u64 = 1_000;
/// Smallest `<option timestep>` (s): the configs' bound, [`crate::limits::MIN_TIMESTEP`].
pub use crate::limits::MIN_TIMESTEP;
/// Largest absolute inline mesh vertex coordinate: 10⁶ (a thousand kilometres, or a
/// kilometre in millimetres); qhull loses its precision on wider spreads.
pub const MAX_COORDINATE: f64 = 1e6;
/// Largest `<option iterations/noslip_iterations/mpr_iterations/ccd_iterations/
/// ls_iterations>`: each step may run that many solver iterations (MuJoCo's defaults: 100,
/// 0, 50 in 2.2; 4.x's `ccd_iterations` default is 35, and 9 099 507 of them wrap its
/// 32-bit buffer size and crash `mj_step`).
pub const MAX_ITERATIONS: i64 = 10_000;
/// Largest number in a builtin mesh's `params` (`<mesh builtin="supersphere" params="res
/// e n">`, MuJoCo 4.x): resolutions, whose meshes grow with their square (a supersphere of
/// 1000 takes 29 s; 65536 aborts the process with an uncaught C++ exception).
pub const MAX_BUILTIN_MESH_PARAM: f64 = 256.0;
/// Copies that nested `<replicate count>`s (MuJoCo 4.x) may make of what they hold,
/// together: 10 000 copies of one geom take 8 s to compile, 30 000 over a minute.
pub const MAX_REPLICATES: u64 = 1_000;
/// Largest `<size memory>` (MuJoCo 4.x's arena for stack and constraints): 1 GiB, what
/// [`SIZE_LIMITS`]' `nstack` allows 2.2.
pub const MAX_MEMORY_BYTES: u64 = 1 << 30;

/// Limits of `<size>` attributes: MuJoCo allocates each as a count of numbers or rows
/// (some once per object), so a large one exhausts memory or time.
const SIZE_LIMITS: &[(&str, i64, &str)] = &[
    ("nstack", 1 << 27, "mjtNums of stack (1 GiB)"),
    ("njmax", 1_000_000, "constraint rows"),
    ("nconmax", 1_000_000, "contacts"),
    ("nuserdata", 10_000_000, "numbers of user data"),
    (
        "nkey",
        10_000,
        "keyframes (the compiler is quadratic in them)",
    ),
    ("nuser_body", 1_000, "user numbers per body"),
    ("nuser_jnt", 1_000, "user numbers per joint"),
    ("nuser_geom", 1_000, "user numbers per geom"),
    ("nuser_site", 1_000, "user numbers per site"),
    ("nuser_cam", 1_000, "user numbers per camera"),
    ("nuser_tendon", 1_000, "user numbers per tendon"),
    ("nuser_actuator", 1_000, "user numbers per actuator"),
    ("nuser_sensor", 1_000, "user numbers per sensor"),
];

/// Limits of `<visual><quality>` and `<visual><global>` (renderers only): an OpenGL
/// buffer of shadowsize² or offwidth × offheight pixels, so many samples per pixel.
const VISUAL_LIMITS: &[(&str, &str, i64)] = &[
    ("quality", "shadowsize", 16_384),
    ("quality", "offsamples", 64),
    ("quality", "numslices", 1_000),
    ("quality", "numstacks", 1_000),
    ("quality", "numquads", 1_000),
    ("global", "offwidth", 16_384),
    ("global", "offheight", 16_384),
];

/// Scans the MJCF file `path` and the files it includes.
pub fn check_file(path: &Path) -> Result<(), ScreenError> {
    let label = path.display().to_string();
    let dir = path.parent().map(Path::to_owned).unwrap_or_default();
    let mut scan = Scan::new(&label, dir);
    if let Ok(c) = std::fs::canonicalize(path) {
        scan.seen.insert(c);
    }
    let text = read_limited(path)?;
    scan.document(&text, &label, 1, false)
}

/// Scans MJCF text; `<include>`s and asset files resolve against the working folder, as
/// MuJoCo resolves them for text loaded through its virtual file system.
pub fn check_str(xml: &str, label: &str) -> Result<(), ScreenError> {
    if xml.len() as u64 > MAX_FILE_BYTES {
        return Err(refused(
            label,
            format!(
                "{} bytes of MJCF exceed modevo's limit of {MAX_FILE_BYTES} bytes",
                xml.len()
            ),
        ));
    }
    Scan::new(label, PathBuf::new()).document(xml, label, 1, false)
}

fn refused(label: &str, message: String) -> ScreenError {
    ScreenError::Refused {
        model: label.to_owned(),
        message,
    }
}

/// An MJCF file (the model's or an included one) through the shared bounded read
/// ([`crate::read_user_file`]): a folder, a device (`<include file="/dev/zero"/>`
/// read without end), a FIFO or a file above [`MAX_FILE_BYTES`] is refused unread.
fn read_limited(path: &Path) -> Result<String, ScreenError> {
    let bytes = crate::read_user_file(path, MAX_FILE_BYTES, "an MJCF file").map_err(|source| {
        ScreenError::Read {
            path: path.to_owned(),
            source,
        }
    })?;
    // MuJoCo reads bytes; invalid UTF-8 is its parser's business, the scan needs none of it.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// State of one model's scan across its files.
struct Scan {
    /// The model's label (its main file), which every message starts with.
    model: String,
    /// Folder relative file names resolve against (the main file's, as in MuJoCo 2.2).
    dir: PathBuf,
    /// `<compiler texturedir/meshdir/assetdir>`, as far as seen.
    texturedir: Option<String>,
    /// `<compiler convexhull>` (MuJoCo's default: true), as far as seen.
    convexhull: bool,
    counts: HashMap<String, usize>,
    elements: usize,
    texels: u64,
    hfield_points: u64,
    seen: HashSet<PathBuf>,
    includes: usize,
    /// Open `<replicate>`s: (depth, copies they and their enclosing ones make).
    replicates: Vec<(usize, u64)>,
}

/// One element being checked: where it is, for the messages.
struct El<'a> {
    /// The model (its main file or label).
    model: &'a str,
    /// The file the element is in (the model's, or an included one).
    label: &'a str,
    line: usize,
    tag: String,
    name: Option<String>,
    attrs: Vec<(String, String)>,
}

impl El<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// `<texture name="grid">` (line 3)
    fn what(&self) -> String {
        match &self.name {
            Some(n) => format!("<{} name={n:?}> (line {})", self.tag, self.line),
            None => format!("<{}> (line {})", self.tag, self.line),
        }
    }

    fn refuse(&self, message: String) -> ScreenError {
        if self.label == self.model {
            refused(self.model, format!("{}: {message}", self.what()))
        } else {
            refused(
                self.model,
                format!("in included {}: {}: {message}", self.label, self.what()),
            )
        }
    }

    /// A numeric attribute read generously, so that nothing MuJoCo might read as a large
    /// number slips through: the longest prefix of its first word that is a number
    /// (`"65536 1"` and `"65536abc"` are 65536). None if absent or no number at all.
    fn int(&self, key: &str) -> Option<f64> {
        let word = self.get(key)?.split_ascii_whitespace().next()?;
        (1..=word.len())
            .rev()
            .filter(|&n| word.is_char_boundary(n))
            .find_map(|n| word[..n].parse::<f64>().ok())
            .filter(|x| !x.is_nan())
    }

    /// The whitespace-separated numbers of a list attribute (unparsable ones skipped).
    fn numbers(&self, key: &str) -> Vec<f64> {
        self.get(key)
            .map(|v| {
                v.split_ascii_whitespace()
                    .filter_map(|t| t.parse::<f64>().ok())
                    .collect()
            })
            .unwrap_or_default()
    }
}

impl Scan {
    fn new(model: &str, dir: PathBuf) -> Scan {
        Scan {
            model: model.to_owned(),
            dir,
            texturedir: None,
            convexhull: true,
            counts: HashMap::new(),
            elements: 0,
            texels: 0,
            hfield_points: 0,
            seen: HashSet::new(),
            includes: 0,
            replicates: Vec::new(),
        }
    }

    /// Scans one document whose root element sits at depth `root_depth` (1 for a model's
    /// own file). An included file's root `<mujoco>` is not checked: its children take the
    /// place of the `<include>`.
    fn document(
        &mut self,
        xml: &str,
        label: &str,
        root_depth: usize,
        included: bool,
    ) -> Result<(), ScreenError> {
        let model = self.model.clone();
        let mut reader = Reader::from_str(xml);
        let cfg = reader.config_mut();
        cfg.check_end_names = false;
        cfg.allow_unmatched_ends = true;
        let floor = root_depth - 1;
        let mut depth = floor;
        let mut first = true;
        // Lines counted as the reader goes (once over the text, not once per element).
        let (mut line, mut counted) = (1usize, 0usize);
        loop {
            let pos = reader.buffer_position() as usize;
            line += xml.as_bytes()[counted..pos.min(xml.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            counted = pos.min(xml.len());
            let event = match reader.read_event() {
                Ok(e) => e,
                Err(e) => {
                    let line = line_of(xml, reader.error_position() as usize);
                    return Err(ScreenError::Load {
                        model: label.to_owned(),
                        message: format!("not well-formed XML (line {line}): {e}"),
                    });
                }
            };
            match event {
                Event::Eof => return Ok(()),
                Event::Start(ref e) | Event::Empty(ref e) => {
                    depth += 1;
                    let el = element(e, &model, label, line);
                    if depth > MAX_DEPTH {
                        return Err(el.refuse(format!(
                            "elements nest {depth} deep, more than modevo's limit of {MAX_DEPTH} (MuJoCo's parser stops at 100 per file)"
                        )));
                    }
                    if !(included && first) {
                        self.element(&el, depth)?;
                    }
                    first = false;
                    if matches!(event, Event::Empty(_)) {
                        depth -= 1;
                    }
                }
                Event::End(_) => depth = depth.saturating_sub(1).max(floor),
                _ => {}
            }
        }
    }

    fn element(&mut self, el: &El, depth: usize) -> Result<(), ScreenError> {
        self.elements += 1;
        if self.elements > MAX_ELEMENTS {
            return Err(el.refuse(format!(
                "the model has more than modevo's limit of {MAX_ELEMENTS} elements"
            )));
        }
        let n = match self.counts.get_mut(&el.tag) {
            Some(n) => n,
            None => self.counts.entry(el.tag.clone()).or_insert(0),
        };
        *n += 1;
        if *n > MAX_ELEMENTS_PER_KIND {
            return Err(el.refuse(format!(
                "the model has more than modevo's limit of {MAX_ELEMENTS_PER_KIND} <{}> elements (MuJoCo 2.2's compiler takes time quadratic in them)",
                el.tag
            )));
        }
        // A replicate closes where an element at its depth or above starts.
        self.replicates.retain(|&(d, _)| d < depth);
        match el.tag.as_str() {
            "include" => self.include(el, depth),
            "model" => self.sub_model(el, depth),
            "replicate" => self.replicate(el, depth),
            "compiler" => {
                if let Some(d) = el.get("texturedir").or(el.get("assetdir")) {
                    self.texturedir = Some(d.to_owned());
                }
                if let Some(c) = el.get("convexhull") {
                    self.convexhull = c.trim() != "false";
                }
                Ok(())
            }
            "texture" => self.texture(el),
            "hfield" => self.hfield(el),
            "mesh" => mesh(el, self.convexhull),
            "size" => size(el),
            "option" => option(el),
            "composite" | "flexcomp" => composite(el),
            "quality" | "global" => visual(el),
            _ => Ok(()),
        }
    }

    fn include(&mut self, el: &El, depth: usize) -> Result<(), ScreenError> {
        let Some(file) = el.get("file") else {
            return Ok(()); // MuJoCo reports the missing attribute
        };
        let path = self.dir.join(file);
        let Ok(canon) = std::fs::canonicalize(&path) else {
            return Ok(()); // MuJoCo reports the missing file (or finds it in its VFS)
        };
        if !self.seen.insert(canon) {
            return Ok(()); // MuJoCo refuses a file included twice
        }
        self.includes += 1;
        if self.includes > MAX_INCLUDES {
            return Err(el.refuse(format!(
                "the model includes more than modevo's limit of {MAX_INCLUDES} files"
            )));
        }
        let label = path.display().to_string();
        let text = read_limited(&path)?;
        // The included root replaces the <include>'s parent level: its children sit where
        // the <include> was.
        self.document(&text, &label, depth - 1, true)
    }

    /// `<asset><model file>` (MuJoCo 4.x): a whole model that `<attach>` grafts into this
    /// one, scanned as if it were included (MuJoCo reads it; nothing else would look).
    fn sub_model(&mut self, el: &El, depth: usize) -> Result<(), ScreenError> {
        if el.get("file").is_none() {
            return Ok(());
        }
        self.include(el, depth + 1)
    }

    fn replicate(&mut self, el: &El, depth: usize) -> Result<(), ScreenError> {
        let count = el.int("count").unwrap_or(1.0).max(1.0);
        let outer = self.replicates.last().map_or(1, |&(_, n)| n);
        let copies = (outer as f64) * count;
        if copies > MAX_REPLICATES as f64 {
            return Err(el.refuse(format!(
                "count = {} makes {} copies (with the enclosing <replicate>s), more than modevo's limit of {MAX_REPLICATES}: MuJoCo compiles 10000 copies of one geom in 8 s",
                num(count),
                num(copies)
            )));
        }
        self.replicates.push((depth, copies as u64));
        Ok(())
    }

    fn texture(&mut self, el: &El) -> Result<(), ScreenError> {
        let cube = matches!(el.get("type"), Some("cube") | Some("skybox"));
        let builtin = el.get("builtin").is_some_and(|b| b != "none");
        let mut texels = 0u64;
        if builtin {
            let w = el.int("width").unwrap_or(0.0);
            let h = el.int("height").unwrap_or(0.0);
            // A builtin cube or skybox has six width × width faces; its height is ignored.
            let (t, shape) = if cube {
                (6.0 * w * w, format!("6 faces × width² = 6×{}²", num(w)))
            } else {
                (w * h, format!("width×height = {}×{}", num(w), num(h)))
            };
            if w > 0.0 && (cube || h > 0.0) {
                if t > MAX_TEXELS as f64 {
                    return Err(el.refuse(format!(
                        "{shape} exceeds modevo's limit of {MAX_TEXELS} texels (4096×4096): MuJoCo 2.2 overflows its texture buffer"
                    )));
                }
                texels = t as u64;
            }
        } else {
            for key in [
                "file",
                "fileright",
                "fileleft",
                "fileup",
                "filedown",
                "filefront",
                "fileback",
            ] {
                let Some(file) = el.get(key) else { continue };
                let path = self.asset_path(file);
                if let Some((w, h)) = image_size(&path) {
                    let t = w * h;
                    if t > MAX_TEXELS {
                        return Err(el.refuse(format!(
                            "{key} {file:?} is {w}×{h} texels, more than modevo's limit of {MAX_TEXELS} (4096×4096): MuJoCo 2.2 overflows its texture buffer"
                        )));
                    }
                    texels += t;
                }
            }
        }
        self.texels += texels;
        if self.texels > MAX_TOTAL_TEXELS {
            return Err(el.refuse(format!(
                "the model's textures hold more than modevo's limit of {MAX_TOTAL_TEXELS} texels together"
            )));
        }
        Ok(())
    }

    fn hfield(&mut self, el: &El) -> Result<(), ScreenError> {
        let r = el.int("nrow").unwrap_or(0.0);
        let c = el.int("ncol").unwrap_or(0.0);
        let mut points = 0.0;
        if r > 0.0 && c > 0.0 {
            if r * c > MAX_HFIELD_POINTS as f64 {
                return Err(el.refuse(format!(
                    "nrow×ncol = {}×{} exceeds modevo's limit of {MAX_HFIELD_POINTS} points (4096×4096): MuJoCo 2.2 overflows its height-field buffer",
                    num(r),
                    num(c)
                )));
            }
            points = r * c;
        }
        if let Some(file) = el.get("file") {
            if let Some((w, h)) = image_size(&self.asset_path(file)) {
                if w * h > MAX_HFIELD_POINTS {
                    return Err(el.refuse(format!(
                        "file {file:?} holds {w}×{h} points, more than modevo's limit of {MAX_HFIELD_POINTS} (4096×4096): MuJoCo 2.2 overflows its height-field buffer"
                    )));
                }
                points = f64::max(points, (w * h) as f64);
            }
        }
        self.hfield_points += points as u64;
        if self.hfield_points > MAX_TOTAL_HFIELD_POINTS {
            return Err(el.refuse(format!(
                "the model's height fields hold more than modevo's limit of {MAX_TOTAL_HFIELD_POINTS} points together"
            )));
        }
        Ok(())
    }

    /// Where MuJoCo 2.2 looks for a texture or height-field file.
    fn asset_path(&self, file: &str) -> PathBuf {
        let f = Path::new(file);
        if f.is_absolute() {
            return f.to_owned();
        }
        match &self.texturedir {
            Some(d) if Path::new(d).is_absolute() => Path::new(d).join(f),
            Some(d) => self.dir.join(d).join(f),
            None => self.dir.join(f),
        }
    }
}

/// Inline meshes: every face must name one of the vertices (MuJoCo 2.2 checks only
/// negative indices and the one just past the end, and crashes on larger ones); unless
/// `<compiler convexhull="false">`, the vertices must span a volume, with finite
/// coordinates of at most [`MAX_COORDINATE`] (qhull, which builds the convex hull, writes
/// pages of diagnostics to stderr for flat or degenerate point sets before MuJoCo fails).
fn mesh(el: &El, convexhull: bool) -> Result<(), ScreenError> {
    if el.get("builtin").is_some() {
        if let Some(x) = el
            .numbers("params")
            .into_iter()
            .find(|x| x.is_nan() || x.abs() > MAX_BUILTIN_MESH_PARAM)
        {
            return Err(el.refuse(format!(
                "params value {} exceeds modevo's limit of {} for a builtin mesh (a resolution: MuJoCo meshes a supersphere of 1000 for 29 s and aborts above 65535)",
                num(x),
                num(MAX_BUILTIN_MESH_PARAM)
            )));
        }
    }
    if el.get("vertex").is_none() {
        return Ok(());
    }
    let vertex = el.numbers("vertex");
    let nvert = vertex.len() / 3;
    if convexhull && vertex.len().is_multiple_of(3) {
        if let Some(x) = vertex
            .iter()
            .find(|x| !(x.is_finite() && x.abs() <= MAX_COORDINATE))
        {
            return Err(el.refuse(format!(
                "vertex coordinate {} is not a finite number of at most {} in size",
                num(*x),
                num(MAX_COORDINATE)
            )));
        }
        let points: Vec<[f64; 3]> = vertex.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        if !spans_volume(&points) {
            return Err(el.refuse(format!(
                "the {nvert} vertices do not span a volume (fewer than 4, or all on one plane): MuJoCo 2.2 cannot build their convex hull"
            )));
        }
    }
    let faces = el.numbers("face");
    if faces.is_empty() {
        return Ok(());
    }
    if let Some(i) = faces.iter().find(|&&i| !(i >= 0.0 && i < nvert as f64)) {
        return Err(el.refuse(format!(
            "face names vertex {}, but the mesh has {nvert} vertices (0..{nvert}): MuJoCo 2.2 reads past its vertex array",
            num(*i)
        )));
    }
    Ok(())
}

/// Whether the points are not all on one plane (relative tolerance 10⁻⁶ of their extent:
/// qhull still warns on stderr about a mesh 10⁻⁸ thick, in both versions).
fn spans_volume(p: &[[f64; 3]]) -> bool {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    if p.len() < 4 {
        return false;
    }
    let extent = p
        .iter()
        .flat_map(|q| q.iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    if extent == 0.0 {
        return false;
    }
    let tol = 1e-6 * extent;
    let a = p[0];
    let Some(b) = p
        .iter()
        .copied()
        .find(|q| dot(sub(*q, a), sub(*q, a)).sqrt() > tol)
    else {
        return false;
    };
    let ab = sub(b, a);
    let Some(n) = p
        .iter()
        .map(|q| cross(ab, sub(*q, a)))
        .find(|n| dot(*n, *n).sqrt() > tol * dot(ab, ab).sqrt())
    else {
        return false;
    };
    let len = dot(n, n).sqrt();
    p.iter().any(|q| (dot(n, sub(*q, a)) / len).abs() > tol)
}

fn size(el: &El) -> Result<(), ScreenError> {
    if let Some(m) = el.get("memory") {
        if let Some(bytes) = memory_bytes(m) {
            if bytes > MAX_MEMORY_BYTES as f64 {
                return Err(el.refuse(format!(
                    "memory = {} exceeds modevo's limit of {MAX_MEMORY_BYTES} bytes (1 GiB)",
                    m.trim()
                )));
            }
        }
    }
    for &(key, max, what) in SIZE_LIMITS {
        if let Some(v) = el.int(key) {
            if v > max as f64 {
                return Err(el.refuse(format!(
                    "{key} = {} exceeds modevo's limit of {max} {what}",
                    num(v)
                )));
            }
        }
    }
    Ok(())
}

/// `<size memory>` in bytes: a number with an optional K, M, G, T, P or E suffix (powers of
/// 1024), as MuJoCo 4.x reads it; None for what it would refuse itself.
fn memory_bytes(text: &str) -> Option<f64> {
    let t = text.trim();
    let (digits, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
        _ => (t, ' '),
    };
    let power = match unit {
        ' ' => 0,
        'K' => 1,
        'M' => 2,
        'G' => 3,
        'T' => 4,
        'P' => 5,
        'E' => 6,
        _ => return None,
    };
    let n: f64 = digits.trim().parse().ok()?;
    Some(n * 1024f64.powi(power))
}

fn option(el: &El) -> Result<(), ScreenError> {
    if let Some(dt) = el.int("timestep") {
        // Zero, negative and NaN steps are refused after compiling, with the physical
        // checks (Model::unphysical); here only the tiny positive ones.
        if dt > 0.0 && dt < MIN_TIMESTEP {
            return Err(el.refuse(format!(
                "timestep = {} s is below modevo's limit of {} s: a simulated second would take more than 100000 steps",
                num(dt),
                num(MIN_TIMESTEP)
            )));
        }
    }
    for key in [
        "iterations",
        "noslip_iterations",
        "mpr_iterations",
        "ccd_iterations",
        "ls_iterations",
    ] {
        if let Some(v) = el.int(key) {
            if v > MAX_ITERATIONS as f64 {
                return Err(el.refuse(format!(
                    "{key} = {} exceeds modevo's limit of {MAX_ITERATIONS} iterations per step",
                    num(v)
                )));
            }
        }
    }
    Ok(())
}

fn composite(el: &El) -> Result<(), ScreenError> {
    let count = el.numbers("count");
    let bodies: f64 = count.iter().map(|c| c.max(1.0)).product();
    if !count.is_empty() && bodies > MAX_COMPOSITE_BODIES as f64 {
        return Err(el.refuse(format!(
            "count = {} makes {} bodies, more than modevo's limit of {MAX_COMPOSITE_BODIES} (MuJoCo takes minutes and gigabytes for tens of thousands)",
            el.get("count").unwrap_or_default().trim(),
            num(bodies)
        )));
    }
    Ok(())
}

fn visual(el: &El) -> Result<(), ScreenError> {
    for &(tag, key, max) in VISUAL_LIMITS {
        if el.tag != tag {
            continue;
        }
        if let Some(v) = el.int(key) {
            if v > max as f64 {
                return Err(el.refuse(format!(
                    "{key} = {} exceeds modevo's limit of {max} (an OpenGL buffer that large cannot be made)",
                    num(v)
                )));
            }
        }
    }
    Ok(())
}

/// Elements whose attributes are checked; the others are only counted.
const CHECKED: &[&str] = &[
    "include",
    "compiler",
    "texture",
    "hfield",
    "mesh",
    "size",
    "option",
    "composite",
    "flexcomp",
    "model",
    "replicate",
    "quality",
    "global",
];

fn element<'a>(e: &BytesStart, model: &'a str, label: &'a str, line: usize) -> El<'a> {
    let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    if !CHECKED.contains(&tag.as_str()) {
        return El {
            model,
            label,
            line,
            tag,
            name: None,
            attrs: vec![],
        };
    }
    let attrs: Vec<(String, String)> = e
        .attributes()
        .with_checks(false)
        .flatten()
        .map(|a| {
            let v = a
                .unescape_value()
                .map(|v| v.into_owned())
                .unwrap_or_else(|_| String::from_utf8_lossy(&a.value).into_owned());
            (String::from_utf8_lossy(a.key.as_ref()).into_owned(), v)
        })
        .collect();
    let name = attrs
        .iter()
        .find(|(k, _)| k == "name")
        .map(|(_, v)| v.clone());
    El {
        model,
        label,
        line,
        tag,
        name,
        attrs,
    }
}

/// 1-based line of byte offset `pos`.
fn line_of(text: &str, pos: usize) -> usize {
    let end = pos.min(text.len());
    1 + text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// Width × height that an image or height-field file declares in its header: a PNG's IHDR
/// (big-endian), else MuJoCo's custom format (two little-endian int32 first). None if the
/// file cannot be read (MuJoCo reports that itself).
fn image_size(path: &Path) -> Option<(u64, u64)> {
    use std::io::Read;
    let mut head = [0u8; 24];
    let mut f = std::fs::File::open(path).ok()?;
    let n = f.read(&mut head).ok()?;
    if n >= 24 && head.starts_with(b"\x89PNG\r\n\x1a\n") {
        let w = u32::from_be_bytes(head[16..20].try_into().ok()?);
        let h = u32::from_be_bytes(head[20..24].try_into().ok()?);
        return Some((w as u64, h as u64));
    }
    if n >= 8 {
        let w = i32::from_le_bytes(head[0..4].try_into().ok()?);
        let h = i32::from_le_bytes(head[4..8].try_into().ok()?);
        if w > 0 && h > 0 {
            return Some((w as u64, h as u64));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused_text(xml: &str) -> String {
        match check_str(xml, "t.xml") {
            Err(e @ ScreenError::Refused { .. }) => e.to_string(),
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn the_scene_template_passes() {
        check_str(include_str!("../../../mjcf_templates/scene.xml"), "scene").unwrap();
    }

    #[test]
    fn texture_names_element_attribute_and_limit() {
        let e = refused_text(
            "<mujoco>\n<asset><texture name=\"grid\" type=\"2d\" builtin=\"checker\" width=\"65536\" height=\"65536\"/></asset></mujoco>",
        );
        assert!(
            e.starts_with("t.xml: <texture name=\"grid\"> (line 2): width×height = 65536×65536"),
            "{e}"
        );
        assert!(e.contains("16777216"), "{e}");
    }

    #[test]
    fn depth_counts_levels() {
        let deep = format!(
            "<mujoco>{}{}</mujoco>",
            "<a>".repeat(120),
            "</a>".repeat(120)
        );
        assert!(refused_text(&deep).contains("nest"));
        let ok = format!(
            "<mujoco>{}{}</mujoco>",
            "<a/>".repeat(500),
            "<b></b>".repeat(500)
        );
        check_str(&ok, "flat").unwrap();
    }

    #[test]
    fn mesh_faces_must_name_vertices() {
        let e = refused_text(
            "<mujoco><asset><mesh name=\"m\" vertex=\"0 0 0 1 0 0 0 1 0 0 0 1\" face=\"0 1 2147483647\"/></asset></mujoco>",
        );
        assert!(
            e.contains("face names vertex 2147483647") && e.contains("4 vertices"),
            "{e}"
        );
        check_str(
            "<mujoco><asset><mesh name=\"m\" vertex=\"0 0 0 1 0 0 0 1 0 0 0 1\" face=\"0 1 3\"/></asset></mujoco>",
            "ok",
        )
        .unwrap();
    }

    #[test]
    fn included_files_are_checked_too() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(
            d.join("a.xml"),
            "<mujoco><include file=\"b.xml\"/></mujoco>",
        )
        .unwrap();
        std::fs::write(
            d.join("b.xml"),
            "<mujoco><asset><texture name=\"t\" type=\"2d\" builtin=\"flat\" width=\"65536\" height=\"65536\"/></asset></mujoco>",
        )
        .unwrap();
        std::fs::write(
            d.join("main.xml"),
            "<mujoco><include file=\"a.xml\"/></mujoco>",
        )
        .unwrap();
        let e = check_file(&d.join("main.xml")).unwrap_err().to_string();
        assert!(
            e.contains("main.xml: in included ") && e.contains("b.xml: <texture name=\"t\">"),
            "{e}"
        );
    }

    #[test]
    fn numbers_are_read_generously() {
        for width in ["65536 1", "65536abc", " 65536", "6.5536e4"] {
            let xml = format!(
                "<mujoco><asset><texture name=\"t\" type=\"2d\" builtin=\"flat\" width=\"{width}\" height=\"65536\"/></asset></mujoco>"
            );
            assert!(refused_text(&xml).contains("65536×65536"), "{width}");
        }
    }

    #[test]
    fn height_fields_are_bounded_together() {
        let one = "<hfield nrow=\"4096\" ncol=\"4096\" size=\"1 1 1 1\"/>";
        let e = refused_text(&format!(
            "<mujoco><asset>{}</asset></mujoco>",
            one.repeat(5)
        ));
        assert!(e.contains("height fields hold more than"), "{e}");
        check_str(
            &format!("<mujoco><asset>{}</asset></mujoco>", one.repeat(4)),
            "ok",
        )
        .unwrap();
    }

    #[test]
    fn the_current_mujocos_own_crashes_and_hangs_are_refused() {
        let m = |body: &str| format!("<mujoco>\n{body}\n</mujoco>");
        for (xml, needle) in [
            (
                m("<option ccd_iterations=\"9099507\"/>"),
                "ccd_iterations = 9099507 exceeds",
            ),
            (
                m("<option ls_iterations=\"1000000000\"/>"),
                "ls_iterations = 1000000000 exceeds",
            ),
            (
                m("<asset><mesh name=\"s\" builtin=\"supersphere\" params=\"65536 1 1\"/></asset>"),
                "params value 65536 exceeds",
            ),
            (
                m("<worldbody><replicate count=\"100\" offset=\"1 0 0\"><replicate count=\"100\" offset=\"0 1 0\"><geom size=\".1\"/></replicate></replicate></worldbody>"),
                "makes 10000 copies",
            ),
            (
                m("<worldbody><flexcomp name=\"f\" type=\"grid\" count=\"30 30 30\" dim=\"3\"/></worldbody>"),
                "makes 27000 bodies",
            ),
            (m("<size memory=\"2G\"/>"), "memory = 2G exceeds"),
        ] {
            let e = refused_text(&xml);
            assert!(e.contains(needle), "{e}");
        }
        // Their neighbours within the limits pass: sibling replicates do not multiply.
        for ok in [
            m("<option ccd_iterations=\"35\" ls_iterations=\"50\"/>"),
            m("<asset><mesh name=\"s\" builtin=\"supersphere\" params=\"32 1 1\"/></asset>"),
            m("<worldbody><replicate count=\"30\" offset=\"1 0 0\"><geom size=\".1\"/></replicate><replicate count=\"30\" offset=\"0 1 0\"><geom size=\".1\"/></replicate></worldbody>"),
            m("<size memory=\"100M\"/>"),
        ] {
            check_str(&ok, "t.xml").unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
        assert_eq!(memory_bytes("1G"), Some(1073741824.0));
        assert_eq!(memory_bytes(" 512 k"), Some(524288.0));
        assert_eq!(memory_bytes("12"), Some(12.0));
        assert_eq!(memory_bytes("lots"), None);
    }

    #[test]
    fn a_sub_model_is_scanned_like_an_include() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("sub.xml"),
            "<mujoco>\n<asset><texture name=\"t\" type=\"2d\" builtin=\"checker\" width=\"65536\" height=\"65536\"/></asset>\n</mujoco>",
        )
        .unwrap();
        let main = dir.path().join("main.xml");
        std::fs::write(
            &main,
            "<mujoco><asset><model name=\"sub\" file=\"sub.xml\"/></asset><worldbody><attach model=\"sub\" prefix=\"a_\"/></worldbody></mujoco>",
        )
        .unwrap();
        let e = check_file(&main).unwrap_err().to_string();
        assert!(e.contains("sub.xml: <texture name=\"t\"> (line 2)"), "{e}");
    }

    #[test]
    fn a_nearly_flat_mesh_is_refused_before_qhull_warns() {
        // 10⁻⁸ thick: qhull printed a warning on stderr in both versions.
        let e = refused_text(
            "<mujoco><asset><mesh name=\"m\" vertex=\"0 0 0  1 0 0  0 1 0  0 0 0.00000001\"/></asset></mujoco>",
        );
        assert!(e.contains("do not span a volume"), "{e}");
    }

    #[test]
    fn malformed_xml_is_a_load_error() {
        assert!(matches!(
            check_str("<mujoco><a", "x"),
            Err(ScreenError::Load { .. })
        ));
    }
}
