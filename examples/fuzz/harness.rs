//! The driver: makes cases (seeded per case, so case N of seed S is always the same
//! input), runs the real `modevo` binary on each with a timeout, classifies the outcome
//! and counts it per input kind. Shared by `examples/fuzz` and `tests/fuzz.rs`.

use crate::history;
use crate::inputs::{self, Case, Check, Kind, Shared};
use rand::SeedableRng;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How one case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Class {
    /// Exit 0 (or 2: ran and reported a problem, e.g. an unstable model).
    Ok,
    /// Exit 1 (or 2) with one `error:` paragraph of at most [`MAX_MESSAGE`] characters.
    CleanError,
    /// Failed without that: no `error:`, other text first, several paragraphs, too long,
    /// another exit code, or MuJoCo wrote MUJOCO_LOG.TXT.
    UnclearError,
    /// Past the timeout after a mutation that asked for more work within what a user may
    /// mean (a budget, docs/fuzz.md): not a failure.
    Slow,
    /// Past the timeout otherwise: the input should have been refused.
    Hang,
    /// Killed by a signal, or exit ≥ 128.
    Crash,
    /// "panicked" or "RUST_BACKTRACE" in the output (or exit 101).
    Panic,
    /// Exit 0 on a run folder whose history the harness finds inconsistent (before
    /// status/report, after resume), on a record edited to another valid value, or after a
    /// non-finite value: what a correct modevo refuses.
    Silent,
    /// A study killed in its first second that resume (or study again) did not finish, or
    /// finished with other results than the uninterrupted study's.
    Diverged,
}

impl Class {
    pub const ALL: [Class; 9] = [
        Class::Ok,
        Class::CleanError,
        Class::UnclearError,
        Class::Slow,
        Class::Hang,
        Class::Crash,
        Class::Panic,
        Class::Silent,
        Class::Diverged,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Class::Ok => "ok",
            Class::CleanError => "clean error",
            Class::UnclearError => "unclear error",
            Class::Slow => "slow",
            Class::Hang => "hang",
            Class::Crash => "crash",
            Class::Panic => "panic",
            Class::Silent => "silent acceptance",
            Class::Diverged => "diverged",
        }
    }
}

/// Longest error message (from `error:` to the end) that still counts as clean.
pub const MAX_MESSAGE: usize = 600;

/// Address-space limit of a bounded case (device files): a read without a bound ends in an
/// allocation failure within seconds instead of taking the machine's memory (modevo's own
/// commands need well under 1 GiB).
pub const BOUNDED_MEMORY_KIB: u64 = 2 << 20;

/// Timeout of a bounded case (or the session's, if shorter): refusing a device file takes
/// milliseconds.
pub const BOUNDED_TIMEOUT: Duration = Duration::from_secs(10);

/// What to run.
#[derive(Clone, Debug)]
pub struct Options {
    pub bin: PathBuf,
    /// The repository (seeds: tests/golden, configs, mjcf_templates, benches/models).
    pub root: PathBuf,
    /// Scratch folder: `shared/` (made once) and one folder per case, removed unless kept.
    pub work: PathBuf,
    pub seed: u64,
    /// Stop starting cases after this long (the session's setup included).
    pub seconds: f64,
    /// Stop after this many cases (whichever comes first).
    pub max_cases: Option<usize>,
    /// Only case number N (reproduce a finding).
    pub only_case: Option<usize>,
    pub case_timeout: Duration,
    pub kinds: Vec<Kind>,
    /// Cases run side by side.
    pub jobs: usize,
    /// Keep the folders of findings (crash, panic, hang, silent, unclear) under
    /// `work/findings/`.
    pub keep: bool,
    /// Print every case.
    pub verbose: bool,
    /// Do not run budget cases (counted as `skipped`): they can only end ok, as errors or
    /// slow, and a slow one costs the whole timeout (the test suite's short pass).
    pub skip_budget: bool,
}

/// One case that did not end ok or as a clean error.
#[derive(Clone, Debug)]
pub struct Finding {
    pub case: usize,
    pub kind: Kind,
    pub class: Class,
    pub what: String,
    pub args: Vec<String>,
    pub detail: String,
}

/// Counts per kind and class, and the findings.
#[derive(Debug, Default)]
pub struct Report {
    pub counts: BTreeMap<(Kind, Class), usize>,
    pub findings: Vec<Finding>,
    pub cases: usize,
    /// Budget cases not run ([`Options::skip_budget`]).
    pub skipped: usize,
    pub seconds: f64,
}

impl Report {
    pub fn count(&self, class: Class) -> usize {
        self.counts
            .iter()
            .filter(|((_, c), _)| *c == class)
            .map(|(_, n)| n)
            .sum()
    }

    /// Crashes, panics, hangs and diverged studies, and with `silent` also silent
    /// acceptances.
    pub fn failures(&self, silent: bool) -> usize {
        self.count(Class::Crash)
            + self.count(Class::Panic)
            + self.count(Class::Hang)
            + self.count(Class::Diverged)
            + if silent { self.count(Class::Silent) } else { 0 }
    }

    /// A Markdown table: one row per kind, one column per class, and the findings.
    pub fn table(&self) -> String {
        let mut s = String::from("| kind | cases |");
        for c in Class::ALL {
            s.push_str(&format!(" {} |", c.name()));
        }
        s.push_str("\n|---|---:|");
        s.push_str(&"---:|".repeat(Class::ALL.len()));
        s.push('\n');
        let mut kinds: Vec<Kind> = self.counts.keys().map(|(k, _)| *k).collect();
        kinds.dedup();
        let mut total = [0usize; Class::ALL.len()];
        for k in &kinds {
            let row: Vec<usize> = Class::ALL
                .iter()
                .map(|c| self.counts.get(&(*k, *c)).copied().unwrap_or(0))
                .collect();
            s.push_str(&format!("| {} | {} |", k.name(), row.iter().sum::<usize>()));
            for (i, n) in row.iter().enumerate() {
                total[i] += n;
                s.push_str(&format!(" {n} |"));
            }
            s.push('\n');
        }
        s.push_str(&format!("| all | {} |", total.iter().sum::<usize>()));
        for n in total {
            s.push_str(&format!(" {n} |"));
        }
        s.push('\n');
        s
    }
}

/// Output and status of one command.
struct Ran {
    code: Option<i32>,
    timed_out: bool,
    stdout: String,
    stderr: String,
    log_written: bool,
}

/// Runs `bin args` in `cwd` with `timeout`, killing its process group after it; with
/// `bounded`, under the address-space limit [`BOUNDED_MEMORY_KIB`].
fn run_command(bin: &Path, args: &[String], cwd: &Path, timeout: Duration, bounded: bool) -> Ran {
    use std::os::unix::process::CommandExt;
    let out = cwd.join(".stdout");
    let err = cwd.join(".stderr");
    let mut command = if bounded {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(format!(
                "ulimit -v {BOUNDED_MEMORY_KIB} && exec \"$0\" \"$@\""
            ))
            .arg(bin);
        c
    } else {
        Command::new(bin)
    };
    let mut child = match command
        .args(args)
        .current_dir(cwd)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).expect("stdout file"))
        .stderr(std::fs::File::create(&err).expect("stderr file"))
        .process_group(0)
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            return Ran {
                code: Some(127),
                timed_out: false,
                stdout: String::new(),
                stderr: format!("cannot start {}: {e}", bin.display()),
                log_written: false,
            }
        }
    };
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) if start.elapsed() > timeout => {
                timed_out = true;
                // The whole group: modevo may have started ffmpeg or mujoco-testspeed.
                let _ = Command::new("kill")
                    .args(["-KILL", "--", &format!("-{}", child.id())])
                    .status();
                let _ = child.kill();
                break child.wait().ok();
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(_) => break None,
        }
    };
    let read = |p: &Path| {
        let mut s = Vec::new();
        if let Ok(f) = std::fs::File::open(p) {
            let _ = f.take(256 * 1024).read_to_end(&mut s);
        }
        String::from_utf8_lossy(&s).into_owned()
    };
    use std::os::unix::process::ExitStatusExt;
    let code = status.and_then(|s| s.code().or_else(|| s.signal().map(|sig| 128 + sig)));
    Ran {
        code,
        timed_out,
        stdout: read(&out),
        stderr: read(&err),
        log_written: cwd.join("MUJOCO_LOG.TXT").exists(),
    }
}

/// Whether stderr is clap's usage error (`error: …`, blank line, `Usage: …`).
fn is_usage_error(stderr: &str) -> bool {
    stderr.contains("Usage: modevo") || stderr.contains("For more information, try '--help'")
}

/// Whether stderr is one clean `error:` paragraph: warnings may come first; clap's usage
/// errors (`error: …`, blank line, `Usage: …`) count as clean.
fn clean_message(stderr: &str) -> Result<(), String> {
    let body: Vec<&str> = stderr
        .lines()
        .skip_while(|l| l.starts_with("warning:") || l.starts_with("  "))
        .collect();
    let Some(first) = body.first() else {
        return Err("no error message".into());
    };
    if !first.starts_with("error:") {
        return Err(format!("stderr does not start with error: {first:?}"));
    }
    let text = body.join("\n");
    if is_usage_error(&text) {
        return Ok(()); // clap's own format
    }
    if text.trim_end().contains("\n\n") {
        return Err("the message has several paragraphs".into());
    }
    if text.chars().count() > MAX_MESSAGE {
        return Err(format!(
            "the message is {} characters long",
            text.chars().count()
        ));
    }
    Ok(())
}

/// Whether `stderr` says an allocation failed: a bounded case read without a bound.
fn out_of_memory(stderr: &str) -> bool {
    let e = stderr.to_ascii_lowercase();
    e.contains("out of memory")
        || e.contains("memory allocation of")
        || e.contains("cannot allocate memory")
        || e.contains("capacity overflow")
}

/// Every classification rule (docs/fuzz.md, "What the classes mean"). `follow` is the
/// output of the check's follow-up command (`status` after `resume --accept-edits`).
fn classify(case: &Case, ran: &Ran, follow: Option<&Ran>) -> (Class, String) {
    let tail = |s: &str| {
        let t: String = s.chars().rev().take(400).collect();
        t.chars().rev().collect::<String>()
    };
    if ran.timed_out {
        let class = if case.budget {
            Class::Slow
        } else {
            Class::Hang
        };
        return (class, "past the timeout".into());
    }
    if case.bounded && out_of_memory(&ran.stderr) {
        return (
            Class::Hang,
            format!(
                "ran out of the harness's {} GiB of address space (the input read whole, without a bound): {}",
                BOUNDED_MEMORY_KIB >> 20,
                tail(&ran.stderr)
            ),
        );
    }
    let all = format!("{}{}", ran.stdout, ran.stderr);
    if all.contains("panicked") || all.contains("RUST_BACKTRACE") || ran.code == Some(101) {
        return (Class::Panic, tail(&ran.stderr));
    }
    let code = ran.code.unwrap_or(-1);
    if !(0..128).contains(&code) {
        return (Class::Crash, format!("exit {code}: {}", tail(&ran.stderr)));
    }
    if let Check::SameAs { dir, reference } = &case.check {
        // A killed study must always be continued, to the uninterrupted study's results.
        return match code {
            0 => match history::same_study(dir, reference) {
                Ok(()) => (Class::Ok, String::new()),
                Err(why) => (Class::Diverged, why),
            },
            c => (
                Class::Diverged,
                format!(
                    "exit {c} continuing the killed study: {}",
                    tail(&ran.stderr)
                ),
            ),
        };
    }
    if ran.log_written {
        return (Class::UnclearError, "MuJoCo wrote MUJOCO_LOG.TXT".into());
    }
    let error_line = || {
        ran.stderr
            .lines()
            .find(|l| l.starts_with("error:"))
            .unwrap_or_default()
            .to_string()
    };
    if let Check::Edited { file, what, accept } = &case.check {
        return match (code, accept, follow) {
            (0, None, _) => (Class::Silent, format!("exit 0 after the edit {what}")),
            (0, Some(_), Some(f)) => {
                let said = format!("{}{}", f.stdout, f.stderr).to_ascii_lowercase();
                if said.contains("amend") || said.contains("edit") {
                    (Class::Ok, String::new())
                } else {
                    (
                        Class::Silent,
                        format!("resume --accept-edits exit 0, but status does not mention the edit {what}"),
                    )
                }
            }
            (0, Some(_), None) => (
                Class::Silent,
                "no status after resume --accept-edits".into(),
            ),
            // status reported the problem
            (2, _, _) if !ran.stderr.contains("error:") => (Class::Ok, String::new()),
            (1 | 2, _, _) => match clean_message(&ran.stderr) {
                // a usage error (e.g. a binary without --accept-edits) names no file
                Ok(()) if ran.stderr.contains(file.as_str()) || is_usage_error(&ran.stderr) => {
                    (Class::CleanError, error_line())
                }
                Ok(()) => (
                    Class::UnclearError,
                    format!("the error does not name {file}: {}", error_line()),
                ),
                Err(why) => (Class::UnclearError, format!("{why}: {}", tail(&ran.stderr))),
            },
            (c, _, _) => (
                Class::UnclearError,
                format!("exit {c}: {}", tail(&ran.stderr)),
            ),
        };
    }
    match code {
        0 => match &case.check {
            Check::Before(Err(why)) => (Class::Silent, format!("exit 0, but {why}")),
            Check::Refuse(why) => (Class::Silent, format!("exit 0: {why}")),
            Check::After(dir) => match history::check(dir, true) {
                Ok(()) => (Class::Ok, String::new()),
                Err(why) => (Class::Silent, format!("exit 0, but after it {why}")),
            },
            _ => (Class::Ok, String::new()),
        },
        2 if !ran.stderr.contains("error:") => (Class::Ok, String::new()),
        1 | 2 => match clean_message(&ran.stderr) {
            Ok(()) => (Class::CleanError, error_line()),
            Err(why) => (Class::UnclearError, format!("{why}: {}", tail(&ran.stderr))),
        },
        c => (
            Class::UnclearError,
            format!("exit {c}: {}", tail(&ran.stderr)),
        ),
    }
}

/// The seed of case `n` of session seed `seed` (SplitMix64 of both).
fn case_seed(seed: u64, n: usize) -> u64 {
    let mut z = seed ^ (n as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Runs the session; progress and findings go to stderr as they happen.
pub fn run(opts: &Options) -> Result<Report, String> {
    let start = Instant::now();
    let kinds = if opts.kinds.is_empty() {
        Kind::ALL.to_vec()
    } else {
        opts.kinds.clone()
    };
    let shared = inputs::setup(&opts.root, &opts.work.join("shared"), &opts.bin, &kinds)?;
    let next = AtomicUsize::new(opts.only_case.unwrap_or(0));
    let report = Mutex::new(Report::default());
    let deadline = Duration::from_secs_f64(opts.seconds.max(0.0));
    std::thread::scope(|scope| {
        for _ in 0..opts.jobs.max(1) {
            scope.spawn(|| loop {
                if start.elapsed() >= deadline {
                    break;
                }
                let n = next.fetch_add(1, Ordering::SeqCst);
                if opts.max_cases.is_some_and(|m| n >= m) || opts.only_case.is_some_and(|c| n != c)
                {
                    break;
                }
                let kind = kinds[n % kinds.len()];
                let slot = n / kinds.len();
                let Some((class, finding)) = one_case(opts, &shared, n, kind, slot) else {
                    report.lock().expect("report lock").skipped += 1;
                    continue;
                };
                let mut r = report.lock().expect("report lock");
                *r.counts.entry((kind, class)).or_default() += 1;
                r.cases += 1;
                if let Some(f) = finding {
                    r.findings.push(f);
                }
            });
        }
    });
    let mut r = report.into_inner().expect("report lock");
    r.findings.sort_by_key(|f| f.case);
    r.seconds = start.elapsed().as_secs_f64();
    Ok(r)
}

fn one_case(
    opts: &Options,
    shared: &Shared,
    n: usize,
    kind: Kind,
    slot: usize,
) -> Option<(Class, Option<Finding>)> {
    let dir = opts.work.join(format!("case_{n:06}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("case folder");
    let mut rng = inputs_rng(opts.seed, n);
    let mut case = inputs::make(kind, &mut rng, shared, &dir, slot);
    if case.budget && opts.skip_budget {
        let _ = std::fs::remove_dir_all(&dir);
        return None;
    }
    let timeout = if case.bounded {
        opts.case_timeout.min(BOUNDED_TIMEOUT)
    } else {
        opts.case_timeout
    };
    if let Some(pre) = case.pre.clone() {
        // Started and killed -9 (with its process group) after its moment.
        let killed = run_command(&opts.bin, &pre.args, &dir, pre.kill_after, false);
        case.what.push_str(if killed.timed_out {
            ""
        } else {
            " (it had finished before the kill)"
        });
        if let Some((path, fallback)) = pre.fallback {
            if !path.exists() {
                case.what.push_str(&format!(
                    "; no {} yet, so started again",
                    path.file_name().unwrap_or_default().to_string_lossy()
                ));
                case.args = fallback;
            }
        }
    }
    let ran = run_command(&opts.bin, &case.args, &dir, timeout, case.bounded);
    let follow = match (&case.check, ran.code) {
        (
            Check::Edited {
                accept: Some(a), ..
            },
            Some(0),
        ) => Some(run_command(&opts.bin, a, &dir, timeout, false)),
        _ => None,
    };
    let (class, detail) = classify(&case, &ran, follow.as_ref());
    let notable = !matches!(class, Class::Ok | Class::CleanError | Class::Slow);
    if opts.verbose || notable {
        eprintln!(
            "case {n} [{}] {}: {} | {}{}",
            kind.name(),
            class.name(),
            clip(&case.what, 300),
            clip(&case.args.join(" "), 300),
            if detail.is_empty() {
                String::new()
            } else {
                format!("\n    {}", clip(&detail, 500).replace('\n', "\n    "))
            }
        );
    }
    let finding = notable.then(|| Finding {
        case: n,
        kind,
        class,
        what: case.what.clone(),
        args: case.args.clone(),
        detail,
    });
    if notable && opts.keep {
        let keep = opts.work.join("findings").join(format!("case_{n:06}"));
        let _ = std::fs::remove_dir_all(&keep);
        let _ = std::fs::create_dir_all(keep.parent().expect("has parent"));
        let _ = std::fs::write(
            dir.join("CASE.txt"),
            format!(
                "class: {}\nwhat: {}\ncommand (cwd = this folder): modevo {}\nreproduce: cargo run --release --example fuzz -- --seed {} --case {n}\n",
                class.name(),
                case.what,
                case.args.join(" "),
                opts.seed
            ),
        );
        let _ = std::fs::rename(&dir, &keep);
    } else {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Some((class, finding))
}

fn inputs_rng(seed: u64, n: usize) -> crate::mutate::Rng8 {
    crate::mutate::Rng8::seed_from_u64(case_seed(seed, n))
}

fn clip(s: &str, n: usize) -> String {
    if s.chars().count() > n {
        format!("{}…", s.chars().take(n).collect::<String>())
    } else {
        s.to_string()
    }
}
