//! The pages of `modevo view` and `modevo report` (index.html) in a real browser: headless
//! Chromium opens them from `file://` and a small DevTools-protocol client drives them.
//! Every test fails on a console error or an uncaught exception, on a blank canvas, on a
//! playback that does not advance, on a failure choice that does not change the drawn
//! path, and on a click on a front point that does not load its robot. Screenshots are
//! kept in `target/browser-artifacts/`.
//!
//! Without Chromium each test fails and says so (never skips); `scripts/install-deps.sh`
//! (run by `make test`) installs Debian's `chromium`.

use modevo::config::Config;
use modevo::experiment::CSV_HEADER;
use modevo::genome::examples::{quadruped_genome, snake_genome};
use modevo::genome::Genome;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

mod common;

use common::cli::{modevo, ok};
use common::synthetic::{front_line, front_robot, start_run, write_costs};
use common::tools;

/// The Chromium binary: `$MODEVO_CHROMIUM`, else `chromium` / `chromium-browser` /
/// `google-chrome` on PATH; without one the test fails saying so.
#[track_caller]
fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("MODEVO_CHROMIUM") {
        let p = PathBuf::from(p);
        if !p.is_file() {
            tools::missing(
                "chromium",
                &format!("$MODEVO_CHROMIUM is {}, not a file", p.display()),
            );
        }
        return p;
    }
    match tools::on_path(&["chromium", "chromium-browser", "google-chrome"]) {
        Some(p) => p,
        None => tools::missing(
            "chromium",
            "Debian's chromium; no chromium, chromium-browser or google-chrome on PATH, nor \
             $MODEVO_CHROMIUM",
        ),
    }
}

/// Headless Chromium with one page.
#[track_caller]
fn browser() -> Chrome {
    Chrome::start(&chromium())
}

/// Where the screenshots go.
fn artifacts() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("target dir")
        .join("browser-artifacts");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Headless Chromium with one page, driven over the DevTools protocol.
struct Chrome {
    child: Child,
    ws: WebSocket<MaybeTlsStream<TcpStream>>,
    session: String,
    next: u64,
    /// Every event received (method + params).
    events: Vec<Value>,
    _profile: tempfile::TempDir,
}

impl Chrome {
    fn start(bin: &Path) -> Chrome {
        let profile = tempfile::tempdir().unwrap();
        let mut child = Command::new(bin)
            .args([
                "--headless=new",
                "--remote-debugging-port=0",
                "--no-sandbox",
                "--no-first-run",
                "--no-default-browser-check",
                "--disable-extensions",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--window-size=1400,1000",
                "about:blank",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", bin.display()));
        // "DevTools listening on ws://..." on stderr; the rest of stderr is drained.
        let (tx, rx) = std::sync::mpsc::channel();
        let stderr = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("DevTools listening on ") {
                    let _ = tx.send(url.trim().to_string());
                }
            }
        });
        let url = rx
            .recv_timeout(Duration::from_secs(60))
            .expect("chromium printed its DevTools address");
        let (ws, _) = tungstenite::connect(url.as_str()).expect("connect to DevTools");
        let mut c = Chrome {
            child,
            ws,
            session: String::new(),
            next: 0,
            events: vec![],
            _profile: profile,
        };
        let target = c.call("Target.createTarget", json!({ "url": "about:blank" }));
        let id = target["targetId"].as_str().unwrap().to_string();
        let attached = c.call(
            "Target.attachToTarget",
            json!({ "targetId": id, "flatten": true }),
        );
        c.session = attached["sessionId"].as_str().unwrap().to_string();
        for domain in ["Runtime.enable", "Log.enable", "Page.enable"] {
            c.call(domain, json!({}));
        }
        c.call(
            "Emulation.setDeviceMetricsOverride",
            json!({ "width": 1400, "height": 1000, "deviceScaleFactor": 1, "mobile": false }),
        );
        c
    }

    /// Sends one command (to the page once attached) and returns its result.
    fn call(&mut self, method: &str, params: Value) -> Value {
        self.next += 1;
        let id = self.next;
        let mut msg = json!({ "id": id, "method": method, "params": params });
        if !self.session.is_empty() {
            msg["sessionId"] = json!(self.session);
        }
        self.ws
            .send(Message::Text(msg.to_string()))
            .expect("send to DevTools");
        loop {
            let m = self.ws.read().expect("read from DevTools");
            let Message::Text(text) = m else { continue };
            let v: Value = serde_json::from_str(&text).unwrap();
            if v["id"].as_u64() == Some(id) {
                assert!(v.get("error").is_none(), "{method}: {}", v["error"]);
                return v["result"].clone();
            }
            if v.get("method").is_some() {
                self.events.push(v);
            }
        }
    }

    /// Evaluates `expr` in the page; its value.
    fn eval(&mut self, expr: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({ "expression": expr, "returnByValue": true, "awaitPromise": true }),
        );
        assert!(
            r.get("exceptionDetails").is_none(),
            "{expr}: {}",
            r["exceptionDetails"]
        );
        r["result"]["value"].clone()
    }

    /// Opens `page` and waits until the player says it is ready; the seconds it took.
    fn open(&mut self, page: &Path) -> f64 {
        let url = format!("file://{}", page.canonicalize().unwrap().display());
        let t = Instant::now();
        self.call("Page.navigate", json!({ "url": url }));
        while self.eval("!!(window.modevoView && window.modevoView.state.ready)") != json!(true) {
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "the page never became ready; errors: {:?}",
                self.errors()
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        t.elapsed().as_secs_f64()
    }

    /// Console errors, failed asserts and uncaught exceptions seen so far.
    fn errors(&self) -> Vec<String> {
        self.events
            .iter()
            .filter_map(|e| {
                let p = &e["params"];
                match e["method"].as_str()? {
                    "Runtime.exceptionThrown" => Some(p["exceptionDetails"].to_string()),
                    "Runtime.consoleAPICalled"
                        if matches!(p["type"].as_str(), Some("error" | "assert")) =>
                    {
                        Some(p["args"].to_string())
                    }
                    "Log.entryAdded" if p["entry"]["level"] == "error" => {
                        Some(p["entry"].to_string())
                    }
                    _ => None,
                }
            })
            .collect()
    }

    fn assert_no_errors(&mut self) {
        // A round trip so that events sent before it are in.
        self.eval("1");
        let errors = self.errors();
        assert!(errors.is_empty(), "errors in the page: {errors:#?}");
    }

    /// A screenshot of the element `selector`, written to `path`; its RGB pixels.
    fn shoot(&mut self, selector: &str, path: &Path) -> Vec<[u8; 3]> {
        let r = self.eval(&format!(
            "(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect(); \
             return [r.x + window.scrollX, r.y + window.scrollY, r.width, r.height]; }})()"
        ));
        let n = |k: usize| r[k].as_f64().unwrap();
        let shot = self.call(
            "Page.captureScreenshot",
            json!({ "format": "png", "captureBeyondViewport": true,
                    "clip": { "x": n(0), "y": n(1), "width": n(2), "height": n(3), "scale": 1 } }),
        );
        let bytes = base64_decode(shot["data"].as_str().unwrap());
        std::fs::write(path, &bytes).unwrap();
        rgb_pixels(&bytes)
    }

    /// A left click at the centre of the element `selector` (mouse moved there first).
    fn click(&mut self, selector: &str) {
        let (x, y) = self.centre(selector);
        self.mouse("mouseMoved", x, y);
        self.mouse("mousePressed", x, y);
        self.mouse("mouseReleased", x, y);
    }

    fn centre(&mut self, selector: &str) -> (f64, f64) {
        self.eval(&format!(
            "document.querySelector('{selector}').scrollIntoView({{block: 'center'}})"
        ));
        let r = self.eval(&format!(
            "(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect(); \
             return [r.x + r.width / 2, r.y + r.height / 2]; }})()"
        ));
        (r[0].as_f64().unwrap(), r[1].as_f64().unwrap())
    }

    fn mouse(&mut self, kind: &str, x: f64, y: f64) {
        self.call(
            "Input.dispatchMouseEvent",
            json!({ "type": kind, "x": x, "y": y, "button": "left", "clickCount": 1 }),
        );
    }

    /// The drawn frame index right after seeking to the start with the time slider, and the
    /// first other one drawn from half a second later on, within 10 s (the playback loops,
    /// so a check that does not seek first could see it wrap around).
    fn frames_from_start(&mut self) -> (i64, i64) {
        // Rewind and read the frame in one evaluation: a second round trip lets animation
        // frames run in between on a loaded machine (CI once read frame 4 here).
        let a = self
            .eval("(() => { const s = document.getElementById('time'); s.value = '0'; s.dispatchEvent(new Event('input')); return window.modevoView.state.frame; })()")
            .as_i64()
            .unwrap();
        // Then up to 10 s for the next frame: software GL draws slowly when every core is
        // busy (a 500 ms wait read "frame 0 then 0" on a loaded machine).
        let mut b = self.frame_after(500);
        for _ in 0..19 {
            if b != a {
                break;
            }
            b = self.frame_after(500);
        }
        (a, b)
    }

    /// The player's drawn frame index after `ms` milliseconds.
    fn frame_after(&mut self, ms: u64) -> i64 {
        std::thread::sleep(Duration::from_millis(ms));
        self.eval("window.modevoView.state.frame").as_i64().unwrap()
    }
}

impl Drop for Chrome {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    } as u32;
    let bytes: Vec<u8> = s.bytes().filter(|&c| c != b'=').collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let n = chunk
            .iter()
            .enumerate()
            .fold(0u32, |n, (k, &c)| n | val(c) << (18 - 6 * k));
        for k in 0..chunk.len() - 1 {
            out.push((n >> (16 - 8 * k)) as u8);
        }
    }
    out
}

fn rgb_pixels(png_bytes: &[u8]) -> Vec<[u8; 3]> {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// Distinct colours (at 4 bits a channel) and the standard deviation of the luminance.
fn pixel_stats(px: &[[u8; 3]]) -> (usize, f64) {
    let colours: std::collections::HashSet<[u8; 3]> =
        px.iter().map(|p| p.map(|c| c >> 4)).collect();
    let lum: Vec<f64> = px
        .iter()
        .map(|p| 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64)
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    (colours.len(), var.sqrt())
}

fn assert_not_blank(px: &[[u8; 3]], what: &str) {
    let (colours, sd) = pixel_stats(px);
    assert!(
        colours >= 40 && sd > 8.0,
        "{what} looks blank: {colours} colours, luminance sd {sd:.1}"
    );
}

/// A short config for the pages of the tests: 2 s runs.
const SHORT: &str = r#"
[experiment]
name = "browser"
seed = 3
runs = 1
population = 4
generations = 1
[evaluation]
settle_time = 0.5
duration = 2.0
[development]
max_modules = 8
"#;

fn walker() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/walker_genome.json")
}

#[test]
fn a_robot_page_plays_its_runs_in_chromium() {
    let mut c = browser();
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("short.toml");
    std::fs::write(&cfg, SHORT).unwrap();
    let page = tmp.path().join("robot.html");
    ok(&modevo(&[
        "view",
        walker().to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]));
    let secs = c.open(&page);
    eprintln!("robot page opened in {secs:.2} s");
    c.assert_no_errors();
    let art = artifacts();
    let px = c.shoot("#view", &art.join("robot_intact.png"));
    assert_not_blank(&px, "the robot page's canvas");
    // Playback advances.
    let (a, b) = c.frames_from_start();
    assert!(
        a == 0 && b > a,
        "playback did not advance: frame {a} then {b}"
    );
    // Another failure draws another path.
    let intact = c.eval("window.modevoView.drawnPath()");
    let runs = c
        .eval("document.getElementById('run').options.length")
        .as_u64()
        .unwrap();
    assert!(runs >= 2, "{runs} runs in the selector");
    c.eval("(() => { const s = document.getElementById('run'); s.value = '2'; s.dispatchEvent(new Event('change')); })()");
    assert_eq!(c.eval("window.modevoView.state.run"), json!(2));
    let failed = c.eval("window.modevoView.drawnPath()");
    assert_ne!(
        intact, failed,
        "choosing a failure left the drawn path as it was"
    );
    assert_eq!(
        c.eval("document.getElementById('info').textContent.startsWith('passive 1')"),
        json!(true)
    );
    // Pause stops the clock; the slider moves it.
    c.click("#play");
    let p = c.frame_after(100);
    assert_eq!(c.frame_after(500), p, "playback went on while paused");
    c.eval("(() => { const s = document.getElementById('time'); s.value = '500'; s.dispatchEvent(new Event('input')); })()");
    let mid = c.eval("window.modevoView.state.time").as_f64().unwrap();
    assert!(
        (mid - 1.0).abs() < 0.01,
        "the slider put the clock at {mid} s"
    );
    let px = c.shoot("#view", &art.join("robot_failure.png"));
    assert_not_blank(&px, "the failure playback");
    assert_eq!(
        c.eval("window.modevoView.groundVertices()"),
        json!(0),
        "flat ground is the floor, not a mesh"
    );
    c.assert_no_errors();
}

/// On a rugged field (config `[environment]`) the page draws the ground's mesh in place of
/// the floor, and the robot plays on it.
#[test]
fn a_robot_on_rugged_ground_is_drawn_on_its_ground() {
    let mut c = browser();
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("rugged.toml");
    std::fs::write(
        &cfg,
        format!("{SHORT}[environment]\nterrain = \"rugged\"\namplitude = 0.05\n"),
    )
    .unwrap();
    let page = tmp.path().join("rugged.html");
    ok(&modevo(&[
        "view",
        walker().to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]));
    c.open(&page);
    c.assert_no_errors();
    let n = (2.0 * modevo::report::view::GROUND_HALF / modevo::report::view::GROUND_STEP).round()
        as u64
        + 1;
    assert_eq!(c.eval("window.modevoView.groundVertices()"), json!(n * n));
    let px = c.shoot("#view", &artifacts().join("robot_rugged.png"));
    assert_not_blank(&px, "the rugged page's canvas");
    let (a, b) = c.frames_from_start();
    assert!(
        a == 0 && b > a,
        "playback did not advance: frame {a} then {b}"
    );
    c.assert_no_errors();
}

/// A finished run folder whose front holds three different robots.
fn run_folder(dir: &Path) {
    start_run(
        dir,
        "browser",
        0,
        3,
        &Config::from_toml(SHORT, "short").unwrap(),
    );
    let mut csv = format!("{CSV_HEADER}\n");
    for g in 0..2 {
        csv.push_str(&format!(
            "{g},{},0.3,3,0.5,0.1,0.9,0.6,0.2,0.4,0.1,1.2,0.01,40,10\n",
            4 * (g + 1)
        ));
    }
    std::fs::write(dir.join("generations.csv"), csv).unwrap();
    let walker = Genome::load(walker()).unwrap();
    let front = vec![
        front_robot(walker, 0.50, 0.10),
        front_robot(quadruped_genome(), 0.30, 0.25),
        front_robot(snake_genome(), 0.10, 0.08),
    ];
    // The history files, consistent with the rows (front_size 3).
    let fronts: String = (0..2)
        .flat_map(|g| front.iter().enumerate().map(move |(k, ind)| (g, k, ind)))
        .map(|(g, k, ind)| front_line(g, k, ind))
        .collect();
    std::fs::write(dir.join("fronts.jsonl"), fronts).unwrap();
    write_costs(dir, 0..2);
    std::fs::write(
        dir.join("final_front.json"),
        serde_json::to_string_pretty(&front).unwrap(),
    )
    .unwrap();
}

#[test]
fn the_report_page_explores_the_front_and_plays_its_robots() {
    let mut c = browser();
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run_000");
    run_folder(&run);
    let out = tmp.path().join("report");
    let stdout = ok(&modevo(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(stdout.contains("index.html"), "{stdout}");
    let page = out.join("index.html");
    let secs = c.open(&page);
    eprintln!("report page opened in {secs:.2} s");
    c.assert_no_errors();
    let art = artifacts();
    // Three recorded robots, three points; the first (the fastest) is playing.
    assert_eq!(c.eval("document.querySelectorAll('.pt').length"), json!(3));
    assert_eq!(c.eval("window.modevoView.state.robot"), json!(0));
    let px = c.shoot("#view", &art.join("report_player.png"));
    assert_not_blank(&px, "the report's canvas");
    let (a, b) = c.frames_from_start();
    assert!(
        a == 0 && b > a,
        "the report's playback did not advance: frame {a} then {b}"
    );
    // Every figure is inlined and drawn.
    assert_eq!(
        c.eval("[...document.images].filter(i => i.src.startsWith('data:image/png') && i.naturalWidth > 100).length"),
        json!(4)
    );
    // Hovering a point shows its numbers; clicking it loads its robot.
    let target = c
        .eval("[...document.querySelectorAll('.pt')].find(p => p.dataset.robot !== '0' && p.dataset.robot !== '-1').dataset.robot")
        .as_str()
        .unwrap()
        .to_string();
    let sel = format!(".pt[data-robot=\"{target}\"]");
    let (x, y) = c.centre(&sel);
    c.mouse("mouseMoved", x, y);
    let tip = c.eval("document.getElementById('tooltip').hidden ? '' : document.getElementById('tooltip').textContent");
    assert_eq!(
        c.eval("window.modevoView.state.hovered !== null"),
        json!(true),
        "hover did not register"
    );
    assert!(tip.as_str().unwrap().contains("dis 0."), "tooltip: {tip}");
    let before = c.eval("window.modevoView.drawnPath()");
    c.click(&sel);
    assert_eq!(
        c.eval("String(window.modevoView.state.robot)"),
        json!(target),
        "clicking a front point did not load its robot"
    );
    assert_ne!(c.eval("window.modevoView.drawnPath()"), before);
    let px = c.shoot("#explorer", &art.join("report_explorer.png"));
    assert_not_blank(&px, "the explorer");
    // A failure of the new robot.
    c.eval("(() => { const s = document.getElementById('run'); s.value = '1'; s.dispatchEvent(new Event('change')); })()");
    std::thread::sleep(Duration::from_millis(300));
    let px = c.shoot("#explorer", &art.join("report_failure.png"));
    assert_not_blank(&px, "the failure playback");
    c.assert_no_errors();
}

/// The first genome, over seeds, that develops into `modules` modules.
fn genome_with(modules: usize, config: &Config) -> Genome {
    use rand::SeedableRng;
    for seed in 0..10_000u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let g = Genome::random(&mut rng, &config.genome);
        if modevo::phenotype::develop(&g, &config.develop())
            .modules
            .len()
            == modules
        {
            return g;
        }
    }
    panic!("no random genome of {modules} modules");
}

#[test]
fn a_20_module_robot_with_every_failure_run_makes_a_small_page_that_opens_fast() {
    let tmp = tempfile::tempdir().unwrap();
    // The paper's protocol: 10 s runs, every single joint failed.
    let config = Config::default();
    assert_eq!(config.development.max_modules, 20);
    let g = genome_with(20, &config);
    let genome = tmp.path().join("big.json");
    g.save(&genome).unwrap();
    let page = tmp.path().join("big.html");
    let t = Instant::now();
    let o = modevo(&[
        "view",
        genome.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]);
    // 0 or 2 (a failure run may blow up); the page is written either way.
    assert!(matches!(o.status.code(), Some(0 | 2)), "{o:?}");
    let bytes = std::fs::metadata(&page).unwrap().len();
    eprintln!(
        "20-module robot, 20 runs of 10 s: page {:.2} MB, written in {:.1} s",
        bytes as f64 / 1e6,
        t.elapsed().as_secs_f64()
    );
    assert!(bytes < 5_000_000, "the page is {bytes} bytes");
    let mut c = browser();
    let secs = c.open(&page);
    let own = c.eval("window.modevoView.state.openedMs").as_f64().unwrap();
    eprintln!(
        "20-module page opened in headless Chromium in {secs:.2} s (ready {:.0} ms after navigation start)",
        own
    );
    c.assert_no_errors();
    assert_eq!(
        c.eval("document.getElementById('run').options.length"),
        json!(20)
    );
    let px = c.shoot("#view", &artifacts().join("big_robot.png"));
    assert_not_blank(&px, "the 20-module robot's canvas");
}
