//! Two kinds on input values:
//!
//! * device: a device file or an unbounded file — /dev/zero, /dev/urandom, /dev/null, a
//!   FIFO nobody writes to (a reader blocks), a 300 MB sparse file — as the config, a
//!   genome, an MJCF model, a study file or the height map of `[environment] terrain =
//!   "file"`. It must be refused at once; the case runs under the harness's memory limit
//!   (harness.rs), so an unbounded read ends instead of taking the machine's memory.
//! * non-finite: nan, inf, -inf and -1 in every float key of the config and every float
//!   flag of every subcommand, both listed from modevo itself: the keys from the resolved
//!   default config, the `[environment]` terrain kinds (from the library's `Terrain`) and
//!   `task.heading`; the flags from the binary's `--help`, kept where clap parses the flag
//!   as a float (it takes `1.5` and refuses `x`), so a new flag is covered unchanged.

use crate::inputs::{args, commands, copy_dir, s, Case, Check, Local, Shared, REPERTOIRE, TINY};
use crate::mutate::{pick, raw, splice_raw, Rng8};
use rand::Rng;
use std::path::Path;
use std::process::{Command, Stdio};

// ---------------------------------------------------------------- device files

/// The device files and unbounded files a case gives as an input.
const DEVICES: &[&str] = &["zero", "urandom", "null", "fifo", "sparse"];

/// Size of the sparse file: more than any input modevo reads, nothing on disk.
const SPARSE: u64 = 300 << 20;

/// A path to device `dev` for an input of extension `ext` (made in `dir`), and how it
/// reads: the device itself or a link to it named `*.ext` (modevo tells inputs apart by
/// their extension), a FIFO or the sparse file named so.
fn device_path(rng: &mut Rng8, dev: &str, ext: &str, dir: &Path) -> (String, String) {
    let named = !ext.is_empty() && rng.random_bool(0.8);
    let name = if named {
        format!("{dev}.{ext}")
    } else {
        dev.to_string()
    };
    let p = dir.join(&name);
    match dev {
        "fifo" => {
            // Nothing opens it for writing: a reader blocks in open(2).
            let ok = Command::new("mkfifo")
                .arg(&p)
                .status()
                .is_ok_and(|s| s.success());
            assert!(ok, "mkfifo {}", p.display());
            (s(&p), format!("a FIFO nobody writes ({name})"))
        }
        "sparse" => {
            let f = std::fs::File::create(&p).expect("create sparse file");
            f.set_len(SPARSE).expect("size sparse file");
            (s(&p), format!("a {} MB sparse file ({name})", SPARSE >> 20))
        }
        _ if named => {
            std::os::unix::fs::symlink(format!("/dev/{dev}"), &p).expect("link a device");
            (s(&p), format!("/dev/{dev} (linked as {name})"))
        }
        _ => (format!("/dev/{dev}"), format!("/dev/{dev}")),
    }
}

pub fn device(rng: &mut Rng8, l: &Local, dir: &Path) -> Case {
    let dev = *pick(rng, DEVICES);
    let (g, t) = (s(&l.genome), s(&l.tiny));
    let o = s(&dir.join("out"));
    let png = format!("{o}.png");
    let small_rep = |genome: &str, config: &str| {
        let mut a = args(&["repertoire", genome, "--out", &o, "--config", config]);
        a.extend(args(REPERTOIRE));
        a
    };
    let (role, shown, a) = match rng.random_range(0..20) {
        0..=4 => {
            let (x, shown) = device_path(rng, dev, "toml", dir);
            // No `run`: an empty config (/dev/null) is the paper's, a long experiment.
            let a = match rng.random_range(0..6) {
                0 => args(&["eval", &g, "--config", &x, "--json", "--threads", "1"]),
                1 => args(&["export", &g, "--out", &o, "--config", &x]),
                2 => args(&["random", "--out", &o, "--config", &x, "--count", "1"]),
                3 => args(&[
                    "render", &g, "--out", &png, "--width", "64", "--height", "48", "--config", &x,
                ]),
                4 => args(&[
                    "damage",
                    &g,
                    "--config",
                    &x,
                    "--modes",
                    "passive",
                    "--threads",
                    "1",
                ]),
                _ => small_rep(&g, &x),
            };
            ("config", shown, a)
        }
        5..=9 => {
            let (x, shown) = device_path(rng, dev, "json", dir);
            let a = match rng.random_range(0..8) {
                0 => args(&["eval", &x, "--config", &t, "--json", "--threads", "1"]),
                1 => args(&["export", &x, "--out", &o, "--config", &t]),
                2 => args(&[
                    "render", &x, "--out", &png, "--width", "64", "--height", "48", "--config", &t,
                ]),
                3 => args(&[
                    "damage",
                    &x,
                    "--config",
                    &t,
                    "--modes",
                    "passive",
                    "--threads",
                    "1",
                ]),
                4 => args(&["replay", &x, "--out", &o, "--config", &t, "--threads", "1"]),
                5 => args(&["view", &x, "--out", &format!("{o}.html"), "--config", &t]),
                6 => args(&[
                    "crossval",
                    &x,
                    "--out",
                    &o,
                    "--config",
                    &t,
                    "--threads",
                    "1",
                ]),
                _ => small_rep(&x, &t),
            };
            ("genome", shown, a)
        }
        10..=13 => {
            let (x, shown) = device_path(rng, dev, "xml", dir);
            let a = match rng.random_range(0..3) {
                0 => args(&["sim", &x, "--seconds", "0.1"]),
                1 => args(&[
                    "render",
                    &x,
                    "--out",
                    &png,
                    "--no-video",
                    "--width",
                    "64",
                    "--height",
                    "48",
                ]),
                _ => args(&[
                    "bench",
                    "--model",
                    &x,
                    "--stepping-only",
                    "--no-rapier",
                    "--no-stick",
                    "--steps",
                    "50",
                    "--repeats",
                    "1",
                ]),
            };
            ("MJCF model", shown, a)
        }
        14..=17 => {
            let ext = *pick(rng, &["csv", "csv", "png", ""]);
            let (x, shown) = device_path(rng, dev, ext, dir);
            let c = dir.join("terrain.toml");
            std::fs::write(
                &c,
                format!(
                    "{TINY}\n[environment]\nterrain = \"file\"\npath = {}\nsize = [2.0, 2.0]\n",
                    toml::Value::String(x.clone())
                ),
            )
            .expect("write terrain config");
            let c = s(&c);
            let a = match rng.random_range(0..4) {
                0 => args(&["eval", &g, "--config", &c, "--json", "--threads", "1"]),
                1 => args(&["export", &g, "--out", &o, "--config", &c]),
                2 => args(&[
                    "run",
                    "--config",
                    &c,
                    "--out",
                    &o,
                    "-q",
                    "--generations",
                    "0",
                ]),
                _ => args(&[
                    "render", &g, "--out", &png, "--width", "64", "--height", "48", "--config", &c,
                ]),
            };
            ("terrain height map", shown, a)
        }
        _ => {
            let (x, shown) = device_path(rng, dev, "toml", dir);
            ("study file", shown, args(&["study", &x, "--out", &o, "-q"]))
        }
    };
    let mut c = Case::plain(format!("{shown} as the {role}"), a);
    c.bounded = true;
    c
}

// ---------------------------------------------------------------- non-finite values

/// A float key of the config: `path` is its section (`["genome", "mutation"]`), `default`
/// its value in the resolved default (a float, or an array of floats of which one element
/// is set), `with` the keys its section needs beside it (a terrain's kind and, for a file
/// terrain, its path and size; a heading task's kind).
#[derive(Clone, Debug)]
pub struct FloatKey {
    pub path: Vec<String>,
    pub key: String,
    pub default: toml::Value,
    pub with: Vec<(String, toml::Value)>,
}

impl FloatKey {
    pub fn name(&self) -> String {
        let mut n = format!("{}.{}", self.path.join("."), self.key);
        if let Some((k, v)) = self.with.first() {
            n.push_str(&format!(" ({k} = {v})"));
        }
        n
    }
}

fn is_float_value(v: &toml::Value) -> bool {
    match v {
        toml::Value::Float(_) => true,
        toml::Value::Array(a) => !a.is_empty() && a.iter().all(|x| x.is_float()),
        _ => false,
    }
}

/// The float keys of the config, from modevo's own definitions: the resolved default
/// config (`vocab`, which also holds `evaluation.max_com_drop`), every `[environment]`
/// terrain kind's keys (the kinds from the library's `TERRAIN_KEYS`; their keys from each
/// kind's defaults, serialised) and `task.heading`.
pub fn float_keys(vocab: &[(String, String, toml::Value)]) -> Result<Vec<FloatKey>, String> {
    use modevo::terrain::Terrain;
    let mut out: Vec<FloatKey> = vocab
        .iter()
        .filter(|(_, _, v)| is_float_value(v))
        .map(|(sec, k, v)| FloatKey {
            path: sec.split('.').map(str::to_string).collect(),
            key: k.clone(),
            default: v.clone(),
            with: vec![],
        })
        .collect();
    let kinds: Vec<String> = modevo::terrain::TERRAIN_KEYS
        .iter()
        .map(|(kind, _)| kind.to_string())
        .collect();
    if kinds.is_empty() {
        return Err("no terrain kinds in modevo::terrain::TERRAIN_KEYS".into());
    }
    // A file terrain's required keys (crates/model/src/terrain/mod.rs): a small map beside the config.
    let file_keys = "path = \"terrain.csv\"\nsize = [2.0, 2.0]\n";
    for kind in kinds {
        let alone = format!("terrain = \"{kind}\"\n");
        let (terrain, extra) = match toml::from_str::<Terrain>(&alone) {
            Ok(t) => (t, ""),
            Err(_) => match toml::from_str::<Terrain>(&format!("{alone}{file_keys}")) {
                Ok(t) => (t, file_keys),
                Err(e) => return Err(format!("terrain {kind:?}: {e}")),
            },
        };
        let table = toml::Table::try_from(&terrain).map_err(|e| e.to_string())?;
        let mut with = vec![("terrain".to_string(), toml::Value::String(kind.clone()))];
        let extra: toml::Table = extra.parse().map_err(|e| format!("{e}"))?;
        with.extend(extra);
        for (k, v) in table {
            if k != "terrain" && is_float_value(&v) {
                out.push(FloatKey {
                    path: vec!["environment".into()],
                    key: k,
                    default: v,
                    with: with.clone(),
                });
            }
        }
    }
    out.push(FloatKey {
        path: vec!["task".into()],
        key: "heading".into(),
        default: toml::Value::Float(0.0),
        with: vec![("kind".into(), toml::Value::String("heading".into()))],
    });
    Ok(out)
}

/// A flag as `--help` lists it: subcommand, flag, its help line.
pub type FloatFlag = (String, String, String);

/// Every flag of every subcommand that the binary parses as a float: listed from
/// `modevo --help` and `modevo SUB --help` (options with a value placeholder), kept where
/// `modevo SUB --flag=x --help` is refused and `--flag=1.5` (or `0.5`) is not — clap parses
/// a value as it reads it and prints the help before it checks required arguments.
pub fn float_flags(bin: &Path) -> Vec<FloatFlag> {
    let help = |a: &[&str]| {
        Command::new(bin)
            .args(a)
            .stdin(Stdio::null())
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default()
    };
    let top = help(&["--help"]);
    let subs: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|w| *w != "help")
        .map(str::to_string)
        .collect();
    let mut flags: Vec<FloatFlag> = Vec::new();
    for sub in &subs {
        for line in help(&[sub, "--help"]).lines() {
            let w: Vec<&str> = line.split_whitespace().collect();
            for (i, x) in w.iter().enumerate() {
                let x = x.trim_end_matches(',');
                if x.starts_with("--") && w.get(i + 1).is_some_and(|v| v.starts_with('<')) {
                    flags.push((sub.clone(), x.to_string(), line.trim().to_string()));
                }
            }
        }
    }
    let takes = |sub: &str, flag: &str, v: &str| {
        Command::new(bin)
            .args([sub, &format!("{flag}={v}"), "--help"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    let keep: Vec<bool> = std::thread::scope(|scope| {
        let chunks: Vec<_> = flags
            .chunks(flags.len().div_ceil(8).max(1))
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|(sub, f, _)| {
                            !takes(sub, f, "x") && (takes(sub, f, "1.5") || takes(sub, f, "0.5"))
                        })
                        .collect::<Vec<bool>>()
                })
            })
            .collect();
        chunks
            .into_iter()
            .flat_map(|h| h.join().expect("probe thread"))
            .collect()
    });
    flags
        .into_iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(f, _)| f)
        .collect()
}

/// The values set: non-finite ones must be refused; −1 is checked for crash, panic and
/// hang only (some keys and flags may mean it, e.g. an angle).
const VALUES: [&str; 4] = ["nan", "inf", "-inf", "-1"];

/// Case `slot` of the kind: item i = `slot mod n` of the float keys then flags, with
/// value `(i + slot / n) mod 4`, so the first n cases set every key and flag once and
/// four rounds give each every value.
pub fn non_finite(rng: &mut Rng8, sh: &Shared, l: &Local, dir: &Path, slot: usize) -> Case {
    let (nk, nf) = (sh.float_keys.len(), sh.float_flags.len());
    let n = nk + nf;
    if n == 0 {
        return Case::plain("no float key or flag".into(), args(&["--version"]));
    }
    let i = slot % n;
    let v = VALUES[(i + slot / n) % VALUES.len()];
    let finite = v == "-1";
    let mut c = if i < nk {
        config_value(rng, &sh.float_keys[i], v, l, dir)
    } else {
        flag_value(rng, &sh.float_flags[i - nk], v, sh, l, dir)
    };
    if !finite {
        c.check = Check::Refuse(format!("{} was accepted", c.what));
    }
    c
}

fn config_value(rng: &mut Rng8, k: &FloatKey, v: &str, l: &Local, dir: &Path) -> Case {
    let mut table: toml::Table = TINY.parse().expect("TINY parses");
    let mut sec = &mut table;
    for p in &k.path {
        let e = sec
            .entry(p.clone())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        if !e.is_table() {
            *e = toml::Value::Table(Default::default());
        }
        sec = e.as_table_mut().expect("a table");
    }
    for (w, x) in &k.with {
        sec.insert(w.clone(), x.clone());
    }
    let lit = if v == "-1" { "-1.0" } else { v };
    let (value, shown) = match &k.default {
        toml::Value::Array(a) => {
            let j = rng.random_range(0..a.len());
            let mut a = a.clone();
            a[j] = toml::Value::String(raw(lit));
            (toml::Value::Array(a), format!("[{j}] = {lit}"))
        }
        _ => (toml::Value::String(raw(lit)), format!(" = {lit}")),
    };
    sec.insert(k.key.clone(), value);
    if k.with.iter().any(|(w, _)| w == "path") {
        std::fs::write(dir.join("terrain.csv"), "0,0,0\n0,0.01,0\n0,0,0\n").expect("map");
    }
    let c = dir.join("config.toml");
    let text = splice_raw(&toml::to_string(&table).expect("TOML serialises"));
    std::fs::write(&c, text).expect("write config");
    let (c, g, o) = (s(&c), s(&l.genome), s(&dir.join("out")));
    let a = match rng.random_range(0..10) {
        0..=4 => args(&[
            "run",
            "--config",
            &c,
            "--out",
            &o,
            "-q",
            "--generations",
            "0",
        ]),
        5..=7 => args(&["eval", &g, "--config", &c, "--json", "--threads", "1"]),
        8 => args(&["export", &g, "--out", &o, "--config", &c]),
        _ => args(&["random", "--out", &o, "--config", &c, "--count", "1"]),
    };
    let mut name = k.name();
    if let Some(i) = name.find(" (") {
        name.insert_str(i, &shown);
    } else {
        name.push_str(&shown);
    }
    Case::plain(format!("config {name}"), a)
}

/// A runnable command line of subcommand `sub` for flag `flag` to vary: the cli kind's
/// forms (inputs.rs), a few more, else the subcommand alone (its usage error is then all
/// a case can check).
fn flag_base(
    rng: &mut Rng8,
    sub: &str,
    flag: &str,
    help: &str,
    l: &Local,
    dir: &Path,
) -> Vec<String> {
    let (g, t) = (s(&l.genome), s(&l.tiny));
    let o = s(&dir.join("out"));
    // A flag that only counts with another one says so ("With `--terrains`: …").
    if sub == "bench" && help.contains("With `--terrains`") {
        return args(&[
            "bench",
            "--terrains",
            "--no-rapier",
            "--genome",
            &g,
            "--config",
            &t,
            "--seconds",
            "0.1",
        ]);
    }
    let forms: Vec<Vec<String>> = commands(l, dir)
        .into_iter()
        .filter(|(base, flags)| base[0] == sub && flags.iter().any(|(f, _)| *f == flag))
        .map(|(base, _)| base)
        .collect();
    if !forms.is_empty() {
        return pick(rng, &forms).clone();
    }
    match sub {
        "view" => args(&["view", &g, "--out", &format!("{o}.html"), "--config", &t]),
        "compare" => args(&[
            "compare",
            &s(&dir.join("study")),
            "--out",
            &o,
            "--no-held-out",
            "--no-rapier",
        ]),
        "study" => args(&[
            "study",
            &s(&dir.join("study_src").join("study.toml")),
            "--out",
            &o,
            "-q",
        ]),
        _ => commands(l, dir)
            .into_iter()
            .find(|(base, _)| base[0] == sub)
            .map(|(base, _)| base)
            .unwrap_or_else(|| vec![sub.to_string()]),
    }
}

fn flag_value(
    rng: &mut Rng8,
    (sub, flag, help): &FloatFlag,
    v: &str,
    sh: &Shared,
    l: &Local,
    dir: &Path,
) -> Case {
    // The inputs the forms name (as the cli kind copies them).
    copy_dir(&sh.run, &dir.join("run"));
    if let Some(r) = &sh.repertoire {
        copy_dir(r, &dir.join("rep"));
    }
    if let Some(st) = &sh.study {
        copy_dir(st, &dir.join("study"));
    }
    copy_dir(
        sh.study_file.parent().expect("study_src"),
        &dir.join("study_src"),
    );
    let mut a = flag_base(rng, sub, flag, help, l, dir);
    // The flag's value in the form, if any, is replaced.
    if let Some(i) = a.iter().position(|x| x == flag) {
        a.drain(i..(i + 2).min(a.len()));
    }
    let spelled = match v {
        "nan" => *pick(rng, &["nan", "nan", "NaN"]),
        "inf" => *pick(rng, &["inf", "inf", "infinity"]),
        "-inf" => *pick(rng, &["-inf", "-inf", "-infinity"]),
        x => x,
    };
    a.push(format!("{flag}={spelled}"));
    Case::plain(format!("{sub} {flag}={spelled}"), a)
}
