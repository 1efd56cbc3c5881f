//! Structure-aware mutations: JSON values (genomes), TOML tables (configs), an MJCF
//! element tree, raw bytes. Every mutation returns a short description of what it did, so a
//! finding can be read without a debugger.

use rand::seq::IndexedRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The harness's random source: seeded per case.
pub type Rng8 = ChaCha8Rng;

/// Marker around a literal that is spliced raw into serialised JSON or TOML: numbers that
/// neither library writes (1e999, 18446744073709551616, nan in JSON…).
const RAW: &str = "@@RAW@@";

/// A string value that [`splice_raw`] turns into the bare literal `s`.
pub fn raw(s: &str) -> String {
    format!("{RAW}{s}{RAW}")
}

/// The literal inside a [`raw`] value, if it is one.
pub fn raw_literal(s: &str) -> Option<&str> {
    s.strip_prefix(RAW)?.strip_suffix(RAW)
}

/// Replaces every quoted raw marker (`"@@RAW@@x@@RAW@@"`) by its literal `x`.
pub fn splice_raw(text: &str) -> String {
    let open = format!("\"{RAW}");
    let close = format!("{RAW}\"");
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(&open) {
        out.push_str(&rest[..i]);
        let after = &rest[i + open.len()..];
        match after.find(&close) {
            Some(j) => {
                out.push_str(&after[..j]);
                rest = &after[j + close.len()..];
            }
            None => {
                out.push_str(&rest[i..]);
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}

/// Integers at the edges of every width a parser or an allocator may use.
pub const INTS: &[&str] = &[
    "0",
    "1",
    "-1",
    "2",
    "3",
    "7",
    "64",
    "255",
    "256",
    "4096",
    "65535",
    "65536",
    "100000",
    "1000000",
    "2147483647",
    "2147483648",
    "-2147483648",
    "4294967295",
    "4294967296",
    "99999999999",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
];

/// Floats at the edges: signed zeros, subnormals, huge, non-finite spellings.
pub const FLOATS: &[&str] = &[
    "0",
    "-0",
    "0.0",
    "-0.0",
    "5e-324",
    "1e-300",
    "-1e-300",
    "1e-9",
    "1e-6",
    "0.5",
    "-0.5",
    "1",
    "-1",
    "1e5",
    "1e9",
    "1e18",
    "1e300",
    "1.7976931348623157e308",
    "-1e308",
    "1e309",
    "inf",
    "-inf",
    "nan",
];

/// Text that is not a number at all.
pub const JUNK: &[&str] = &["", " ", "abc", "1.5.5", "0x10", "+5", "--", "1e", "١٢"];

/// One of `xs`.
pub fn pick<'a, T>(rng: &mut Rng8, xs: &'a [T]) -> &'a T {
    xs.choose(rng).expect("non-empty choice")
}

/// A numeric literal: an edge integer or float, or one derived from `current` (×10, ×1000,
/// ×10⁶, negated, ±1, ÷1000).
pub fn number_literal(rng: &mut Rng8, current: Option<f64>) -> String {
    match (rng.random_range(0..10), current) {
        (0..=3, _) => pick(rng, INTS).to_string(),
        (4..=6, _) | (_, None) => pick(rng, FLOATS).to_string(),
        (_, Some(x)) => {
            let y = match rng.random_range(0..7) {
                0 => x * 10.0,
                1 => x * 1000.0,
                2 => x * 1e6,
                3 => -x,
                4 => x + 1.0,
                5 => x - 1.0,
                _ => x / 1000.0,
            };
            if y.fract() == 0.0 && y.abs() < 1e15 {
                format!("{}", y as i64)
            } else {
                format!("{y:e}")
            }
        }
    }
}

/// Byte-level damage to a text: truncate, cut a range, garble a byte, duplicate a range.
pub fn damage_text(rng: &mut Rng8, text: &str) -> (String, String) {
    let b = text.as_bytes();
    if b.is_empty() {
        return ("x".into(), "empty text → \"x\"".into());
    }
    let i = rng.random_range(0..b.len());
    let j = (i + rng.random_range(1..64)).min(b.len());
    let mut v = b.to_vec();
    let what = match rng.random_range(0..5) {
        0 => {
            v.truncate(i);
            format!("truncated at byte {i} of {}", b.len())
        }
        1 => {
            v.drain(i..j);
            format!("cut bytes {i}..{j}")
        }
        2 => {
            let c = *pick(rng, b"\0\xff{}[]<>\"'=,\n#&;");
            v[i] = c;
            format!("byte {i} → {c:#04x}")
        }
        3 => {
            let dup = v[i..j].to_vec();
            v.splice(j..j, dup);
            format!("duplicated bytes {i}..{j}")
        }
        _ => {
            v.insert(i, 0xc3); // a lone UTF-8 lead byte
            format!("invalid UTF-8 at byte {i}")
        }
    };
    (String::from_utf8_lossy(&v).into_owned(), what)
}

// ---------------------------------------------------------------- JSON

#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Idx(usize),
}

fn json_paths(v: &serde_json::Value, here: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    out.push(here.clone());
    match v {
        serde_json::Value::Object(m) => {
            for (k, c) in m {
                here.push(Seg::Key(k.clone()));
                json_paths(c, here, out);
                here.pop();
            }
        }
        serde_json::Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                here.push(Seg::Idx(i));
                json_paths(c, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn json_at<'a>(v: &'a mut serde_json::Value, path: &[Seg]) -> &'a mut serde_json::Value {
    path.iter().fold(v, |v, s| match s {
        Seg::Key(k) => &mut v[k.as_str()],
        Seg::Idx(i) => &mut v[*i],
    })
}

fn json_get<'a>(v: &'a serde_json::Value, path: &[Seg]) -> &'a serde_json::Value {
    path.iter().fold(v, |v, s| match s {
        Seg::Key(k) => &v[k.as_str()],
        Seg::Idx(i) => &v[*i],
    })
}

fn path_text(path: &[Seg]) -> String {
    let mut s = String::new();
    for p in path {
        match p {
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Idx(i) => s.push_str(&format!("[{i}]")),
        }
    }
    if s.is_empty() {
        "(root)".into()
    } else {
        s
    }
}

/// One structure-aware mutation of a JSON document; returns what it did.
pub fn mutate_json(rng: &mut Rng8, doc: &mut serde_json::Value) -> String {
    use serde_json::Value;
    let mut paths = Vec::new();
    json_paths(doc, &mut Vec::new(), &mut paths);
    let numbers: Vec<&Vec<Seg>> = paths
        .iter()
        .filter(|p| json_get(doc, p).is_number())
        .collect();
    // Mostly numbers (they keep the document valid and reach the evaluation), the rest
    // structural.
    let op = match rng.random_range(0..20) {
        0..=11 => 0,
        12 => 4,
        13 => 5,
        14 => 6,
        15 => 7,
        16 => 8,
        17 => 9,
        _ => 1,
    };
    if op <= 1 && !numbers.is_empty() {
        let p = (*pick(rng, &numbers)).clone();
        let node = json_at(doc, &p);
        let x = node.as_f64();
        let lit = if op == 1 {
            // a plausible value: the number scaled by up to ±50 %, kept an integer if it was
            let y = x.unwrap_or(0.0) * rng.random_range(0.5..1.5);
            if node.is_u64() || node.is_i64() {
                format!("{}", y.round() as i64)
            } else {
                format!("{y}")
            }
        } else if (node.is_u64() || node.is_i64()) && rng.random_bool(0.7) {
            pick(rng, INTS).to_string()
        } else {
            number_literal(rng, x)
        };
        *node = Value::String(raw(&lit));
        return format!("{} = {lit}", path_text(&p));
    }
    let p = pick(rng, &paths).clone();
    let node = json_at(doc, &p);
    match op {
        4 => {
            let repl = match rng.random_range(0..7) {
                0 => Value::Null,
                1 => Value::Bool(true),
                2 => Value::String("x".into()),
                3 => Value::Array(vec![]),
                4 => Value::Object(Default::default()),
                5 => Value::String("y".repeat(100_000)),
                _ => Value::from(-1),
            };
            let t = short(&repl);
            *node = repl;
            format!("{} → {t}", path_text(&p))
        }
        5 => match node {
            Value::Object(m) if !m.is_empty() => {
                let k = pick(rng, &m.keys().cloned().collect::<Vec<_>>()).clone();
                m.remove(&k);
                format!("deleted {}.{k}", path_text(&p))
            }
            Value::Array(a) if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                a.remove(i);
                format!("deleted {}[{i}]", path_text(&p))
            }
            _ => "no-op delete".into(),
        },
        6 => match node {
            Value::Array(a) if !a.is_empty() => {
                let n = *pick(rng, &[1usize, 2, 10, 1000]);
                let i = rng.random_range(0..a.len());
                let x = a[i].clone();
                for _ in 0..n {
                    a.push(x.clone());
                }
                format!("{}[{i}] appended {n} more times", path_text(&p))
            }
            Value::Array(a) => {
                a.push(Value::from(0));
                format!("{} got an element", path_text(&p))
            }
            _ => "no-op duplicate".into(),
        },
        7 => match node {
            Value::Object(m) => {
                m.insert("fuzz_unknown".into(), Value::from(1));
                format!("{} got an unknown key", path_text(&p))
            }
            Value::Array(a) => {
                a.clear();
                format!("{} emptied", path_text(&p))
            }
            _ => "no-op add".into(),
        },
        8 => {
            let other = pick(rng, &paths).clone();
            let copy = json_get(doc, &other).clone();
            *json_at(doc, &p) = copy;
            format!("{} ← copy of {}", path_text(&p), path_text(&other))
        }
        _ => {
            let depth = *pick(rng, &[10usize, 200, 5000]);
            let mut v = node.take();
            for _ in 0..depth {
                v = Value::Array(vec![v]);
            }
            *node = v;
            format!("{} nested {depth} arrays deep", path_text(&p))
        }
    }
}

fn short(v: &serde_json::Value) -> String {
    let s = v.to_string();
    if s.len() > 20 {
        format!("{}… ({} chars)", &s[..12], s.len())
    } else {
        s
    }
}

// ---------------------------------------------------------------- TOML

/// One mutation of a config table. `vocab` lists every `(section, key, default)` of the
/// resolved default config, so keys the file leaves out can be set too.
pub fn mutate_toml(
    rng: &mut Rng8,
    table: &mut toml::Table,
    vocab: &[(String, String, toml::Value)],
) -> String {
    use toml::Value;
    let (section, key, default) = pick(rng, vocab).clone();
    let sec = table
        .entry(section.clone())
        .or_insert_with(|| Value::Table(Default::default()));
    let Value::Table(sec) = sec else {
        *sec = Value::Table(Default::default());
        return format!("[{section}] reset to a table");
    };
    let current = sec.get(&key).cloned().unwrap_or(default);
    let name = format!("{section}.{key}");
    match rng.random_range(0..10) {
        0 => {
            sec.remove(&key);
            format!("deleted {name}")
        }
        1 => {
            sec.insert("fuzz_unknown".into(), Value::Integer(1));
            format!("[{section}] got an unknown key")
        }
        2 => {
            let v = match rng.random_range(0..5) {
                0 => Value::String("bogus".into()),
                1 => Value::Boolean(true),
                2 => Value::Array(vec![]),
                3 => Value::Table(Default::default()),
                _ => Value::Float(0.5),
            };
            let t = v.to_string();
            sec.insert(key, v);
            format!("{name} = {t} (type changed)")
        }
        3 => {
            table.insert("fuzz_section".into(), Value::Table(Default::default()));
            "unknown section [fuzz_section]".into()
        }
        _ => {
            let (v, t) = toml_value_like(rng, &current);
            sec.insert(key, v);
            format!("{name} = {t}")
        }
    }
}

/// An edge value of the same kind as `current`, and how it reads.
fn toml_value_like(rng: &mut Rng8, current: &toml::Value) -> (toml::Value, String) {
    use toml::Value;
    match current {
        Value::Integer(i) => {
            let lit = number_literal(rng, Some(*i as f64));
            (Value::String(raw(&lit)), lit)
        }
        Value::Float(x) => {
            let mut lit = number_literal(rng, Some(*x));
            if lit == "-inf" || lit == "inf" || lit == "nan" {
                // TOML spells them so; keep.
            } else if !lit.contains(['.', 'e', 'E']) && rng.random_bool(0.5) {
                lit.push_str(".0");
            }
            (Value::String(raw(&lit)), lit)
        }
        Value::Boolean(b) => (Value::Boolean(!b), format!("{}", !b)),
        Value::String(_) => {
            let s = pick(
                rng,
                &["", "bogus", "Euler", "RK4", "passive", "stick", "stiff"],
            );
            (Value::String(s.to_string()), format!("{s:?}"))
        }
        Value::Array(a) => {
            let n = *pick(rng, &[0usize, 1, 3, 1000]);
            let x = a.first().cloned().unwrap_or(Value::Integer(1));
            let (e, t) = toml_value_like(rng, &x);
            (Value::Array(vec![e; n]), format!("[{t}; {n}]"))
        }
        other => (other.clone(), "(unchanged)".into()),
    }
}

// ---------------------------------------------------------------- XML

/// A minimal MJCF element tree (attributes in order, text kept, comments dropped).
#[derive(Clone, Debug, Default)]
pub struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Node>,
}

/// A child of an element.
#[derive(Clone, Debug)]
pub enum Node {
    El(Element),
    Text(String),
}

impl Element {
    pub fn new(name: &str, attrs: &[(&str, String)]) -> Element {
        Element {
            name: name.into(),
            attrs: attrs
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
            children: vec![],
        }
    }

    pub fn with(mut self, child: Element) -> Element {
        self.children.push(Node::El(child));
        self
    }

    pub fn set(&mut self, key: &str, value: String) {
        match self.attrs.iter_mut().find(|(k, _)| k == key) {
            Some(a) => a.1 = value,
            None => self.attrs.push((key.into(), value)),
        }
    }

    /// The first child element named `name`, made (at the end) if there is none.
    pub fn child_mut(&mut self, name: &str) -> &mut Element {
        let i = self
            .children
            .iter()
            .position(|c| matches!(c, Node::El(e) if e.name == name));
        let i = i.unwrap_or_else(|| {
            self.children.push(Node::El(Element::new(name, &[])));
            self.children.len() - 1
        });
        match &mut self.children[i] {
            Node::El(e) => e,
            Node::Text(_) => unreachable!("position found an element"),
        }
    }

    /// Paths (child indices) of every element, this one first.
    pub fn paths(&self) -> Vec<Vec<usize>> {
        let mut out = vec![vec![]];
        for (i, c) in self.children.iter().enumerate() {
            if let Node::El(e) = c {
                for mut p in e.paths() {
                    p.insert(0, i);
                    out.push(p);
                }
            }
        }
        out
    }

    pub fn at_mut(&mut self, path: &[usize]) -> &mut Element {
        let mut e = self;
        for &i in path {
            e = match &mut e.children[i] {
                Node::El(c) => c,
                Node::Text(_) => unreachable!("paths name elements"),
            };
        }
        e
    }
}

/// Parses MJCF text into its root element (None if it is not well-formed).
pub fn parse_xml(text: &str) -> Option<Element> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Element> = vec![Element::default()];
    loop {
        match reader.read_event().ok()? {
            Event::Eof => break,
            Event::Start(e) => stack.push(element_of(&e)),
            Event::Empty(e) => {
                let el = element_of(&e);
                stack.last_mut()?.children.push(Node::El(el));
            }
            Event::End(_) => {
                let el = stack.pop()?;
                stack.last_mut()?.children.push(Node::El(el));
            }
            Event::Text(t) => {
                let s = t.unescape().ok()?.into_owned();
                if !s.trim().is_empty() {
                    stack.last_mut()?.children.push(Node::Text(s));
                }
            }
            _ => {}
        }
    }
    let doc = stack.pop()?;
    doc.children.into_iter().find_map(|c| match c {
        Node::El(e) => Some(e),
        Node::Text(_) => None,
    })
}

fn element_of(e: &quick_xml::events::BytesStart) -> Element {
    Element {
        name: String::from_utf8_lossy(e.name().as_ref()).into_owned(),
        attrs: e
            .attributes()
            .flatten()
            .map(|a| {
                (
                    String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                    a.unescape_value()
                        .map(|v| v.into_owned())
                        .unwrap_or_default(),
                )
            })
            .collect(),
        children: vec![],
    }
}

/// Writes the tree as XML text.
pub fn write_xml(e: &Element) -> String {
    let mut s = String::new();
    write_el(e, 0, &mut s);
    s
}

fn escape(v: &str) -> String {
    v.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('"', "&quot;")
}

fn write_el(e: &Element, depth: usize, s: &mut String) {
    let pad = " ".repeat(depth.min(40));
    s.push_str(&pad);
    s.push('<');
    s.push_str(&e.name);
    for (k, v) in &e.attrs {
        s.push_str(&format!(" {k}=\"{}\"", escape(v)));
    }
    if e.children.is_empty() {
        s.push_str("/>\n");
        return;
    }
    s.push_str(">\n");
    for c in &e.children {
        match c {
            Node::El(c) => write_el(c, depth + 1, s),
            Node::Text(t) => {
                s.push_str(&escape(t));
                s.push('\n');
            }
        }
    }
    s.push_str(&pad);
    s.push_str(&format!("</{}>\n", e.name));
}

/// An attribute value for `key` at an edge: one number (or every number of a list)
/// replaced, a long list, or junk.
pub fn attr_value(rng: &mut Rng8, current: Option<&str>) -> String {
    let nums: Vec<&str> = current
        .map(|c| c.split_ascii_whitespace().collect())
        .unwrap_or_default();
    match rng.random_range(0..10) {
        0 => pick(rng, JUNK).to_string(),
        1 => vec![pick(rng, FLOATS).to_string(); *pick(rng, &[2usize, 7, 1000])].join(" "),
        2..=4 if nums.len() > 1 => {
            let i = rng.random_range(0..nums.len());
            let mut v: Vec<String> = nums.iter().map(|s| s.to_string()).collect();
            v[i] = number_literal(rng, nums[i].parse().ok());
            v.join(" ")
        }
        5 if nums.len() > 1 => {
            let x = number_literal(rng, None);
            vec![x; nums.len()].join(" ")
        }
        _ => number_literal(rng, nums.first().and_then(|s| s.parse().ok())),
    }
}
