//! `modevo view` and the pages' data: the drawn centre-of-mass path is `modevo eval
//! --trajectory`'s at the same instants (to the page's quantum), the page is
//! self-contained, export folders are read, and bad input gets one clear message.

use modevo::report::view::{COM_QUANTUM, POSITION_QUANTUM};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod common;

use common::cli::{assert_clean_failure, modevo, ok};

fn walker() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/walker_genome.json")
}

/// 2 s runs on the paper's physics.
const SHORT: &str = "[evaluation]\nsettle_time = 0.5\nduration = 2.0\n";

/// 2 s runs on the recommended physics, worst of 3 replicates (the page and
/// `--trajectory` both show the nominal runs).
const ROBUST: &str = "[physics]\nfriction_model = \"stick\"\ncontacts = \"stiff\"\n\
                      [evaluation]\nsettle_time = 0.5\nduration = 2.0\nmax_com_drop = 0.05\nreplicates = 3\n";

/// The JSON data inlined in a page.
fn page_data(page: &Path) -> Value {
    let html = std::fs::read_to_string(page).unwrap();
    let open = "<script type=\"application/json\" id=\"modevo-data\">";
    let start = html.find(open).expect("the page has its data") + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

/// Cumulative sums of delta-coded integers in groups of `width`, times `scale`.
fn decode(v: &Value, width: usize, scale: f64) -> Vec<f64> {
    let mut acc = vec![0i64; width];
    v.as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(i, x)| {
            acc[i % width] += x.as_i64().unwrap();
            acc[i % width] as f64 * scale
        })
        .collect()
}

/// `--trajectory` rows by run label (`intact`, `passive 2`): (t, x, y, z).
fn trajectories(csv: &Path) -> BTreeMap<String, Vec<[f64; 4]>> {
    let mut out: BTreeMap<String, Vec<[f64; 4]>> = BTreeMap::new();
    for line in std::fs::read_to_string(csv).unwrap().lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let label = if f[1].is_empty() {
            f[0].to_string()
        } else {
            format!("{} {}", f[0], f[1])
        };
        let n = |k: usize| f[k].parse::<f64>().unwrap();
        out.entry(label).or_default().push([n(2), n(3), n(4), n(5)]);
    }
    out
}

#[test]
fn the_drawn_path_is_eval_trajectorys_at_the_same_instants() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, toml) in [("short", SHORT), ("robust", ROBUST)] {
        let cfg = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&cfg, toml).unwrap();
        let page = tmp.path().join(format!("{name}.html"));
        let csv = tmp.path().join(format!("{name}.csv"));
        let (g, c) = (walker(), cfg.to_str().unwrap().to_string());
        ok(&modevo(&[
            "view",
            g.to_str().unwrap(),
            "--config",
            &c,
            "--out",
            page.to_str().unwrap(),
        ]));
        ok(&modevo(&[
            "eval",
            g.to_str().unwrap(),
            "--config",
            &c,
            "--trajectory",
            csv.to_str().unwrap(),
        ]));
        let data = page_data(&page);
        let want = trajectories(&csv);
        let robot = &data["robots"][0]["playback"];
        let runs = robot["runs"].as_array().unwrap();
        // The intact run and one run per joint (the walker has 6), as eval has them.
        assert_eq!(runs.len(), 7, "{name}");
        assert_eq!(runs.len(), want.len(), "{name}");
        // 100 Hz control, 20 Hz samples: every 5th row of --trajectory.
        assert_eq!(robot["hz"].as_f64(), Some(20.0));
        let stride = 5;
        let modules = robot["modules"].as_array().unwrap().len();
        for run in runs {
            let label = run["label"].as_str().unwrap();
            let rows = &want[label];
            let t: Vec<f64> = run["t"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let com = decode(&run["com"], 3, COM_QUANTUM);
            assert_eq!(t.len(), (rows.len() - 1) / stride + 1, "{name} {label}");
            assert_eq!(com.len(), 3 * t.len());
            for (j, tj) in t.iter().enumerate() {
                let row = rows[j * stride];
                assert!(
                    (row[0] - tj).abs() < 1e-6,
                    "{name} {label} t {} vs {tj}",
                    row[0]
                );
                for k in 0..3 {
                    let d = (com[3 * j + k] - row[1 + k]).abs();
                    assert!(
                        d <= 0.5 * COM_QUANTUM + 1e-12,
                        "{name} {label} sample {j} axis {k}: {} vs {} (off by {d})",
                        com[3 * j + k],
                        row[1 + k]
                    );
                }
            }
            // The path moves (a constant would pass the comparison at t = 0 only).
            let last = rows.last().unwrap();
            let moved = ((last[1] - rows[0][1]).powi(2) + (last[2] - rows[0][2]).powi(2)).sqrt();
            assert!(
                moved > 1e-3 || label != "intact",
                "{name}: intact moved {moved} m"
            );
            // Poses: 7 numbers a module a sample; the root module lies near the path.
            let pose = decode(&run["pose"], 7 * modules, 1.0);
            assert_eq!(pose.len(), 7 * modules * t.len());
            let root_x = pose[7 * modules * (t.len() - 1)] * POSITION_QUANTUM;
            assert!(
                (root_x - com[3 * (t.len() - 1)]).abs() < 0.5,
                "{name} {label}"
            );
        }
    }
}

#[test]
fn the_page_is_self_contained_and_export_folders_are_read() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("short.toml");
    std::fs::write(&cfg, SHORT).unwrap();
    let dir = tmp.path().join("export");
    ok(&modevo(&[
        "export",
        walker().to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
    ]));
    let page = tmp.path().join("robot.html");
    let out = ok(&modevo(&[
        "view",
        dir.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]));
    assert!(out.contains("7 runs of a 7-module robot"), "{out}");
    let html = std::fs::read_to_string(&page).unwrap();
    for bad in [
        "<script src",
        "<link",
        "src=\"http",
        "href=\"http",
        "import(",
    ] {
        assert!(!html.contains(bad), "the page fetches something: {bad}");
    }
    assert!(html.contains("Three.js Authors") && html.contains("window.modevoView"));
    let data = page_data(&page);
    assert_eq!(data["robots"][0]["name"], "export");
    assert_eq!(data["front"].as_array().unwrap().len(), 0);
}

#[test]
fn bad_input_gets_one_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let p = |name: &str| tmp.path().join(name).to_str().unwrap().to_string();
    let out = p("out.html");
    let view = |args: &[&str]| {
        let mut a = vec!["view"];
        a.extend_from_slice(args);
        modevo(&a)
    };
    assert_clean_failure(
        &view(&[&p("missing.json"), "--out", &out]),
        "missing.json does not exist",
    );
    std::fs::create_dir(tmp.path().join("empty")).unwrap();
    assert_clean_failure(&view(&[&p("empty"), "--out", &out]), "holds no genome.json");
    std::fs::write(tmp.path().join("bad.json"), "{\"nodes\": 3").unwrap();
    assert_clean_failure(&view(&[&p("bad.json"), "--out", &out]), "bad.json");
    std::fs::write(tmp.path().join("bad.toml"), "[evaluation]\nduration = -1\n").unwrap();
    let g = walker();
    assert_clean_failure(
        &view(&[
            g.to_str().unwrap(),
            "--config",
            &p("bad.toml"),
            "--out",
            &out,
        ]),
        "bad.toml",
    );
    std::fs::write(tmp.path().join("short.toml"), SHORT).unwrap();
    assert_clean_failure(
        &view(&[
            g.to_str().unwrap(),
            "--config",
            &p("short.toml"),
            "--out",
            &p("no/such/folder/x.html"),
        ]),
        "cannot write",
    );
    assert_clean_failure(
        &view(&[g.to_str().unwrap(), "--hz", "0", "--out", &out]),
        "--hz must be between 1 and 100",
    );
    assert!(!Path::new(&out).exists());
}
