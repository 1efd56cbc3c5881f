//! Running the `modevo` binary from integration tests.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// Runs the built `modevo` binary with `args`.
pub fn modevo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(args)
        .output()
        .expect("run modevo")
}

/// stdout and stderr as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

/// Asserts success (printing both streams otherwise) and returns stdout.
pub fn ok(o: &Output) -> String {
    let (out, err) = text(o);
    assert!(
        o.status.success(),
        "status {:?}\nstdout: {out}\nstderr: {err}",
        o.status
    );
    out
}

/// Exit code 1, `needle` in stderr, and no panic or backtrace.
pub fn assert_clean_failure(o: &Output, needle: &str) {
    let (out, err) = text(o);
    assert_eq!(o.status.code(), Some(1), "stdout: {out}\nstderr: {err}");
    assert!(
        err.contains(needle),
        "stderr should mention {needle:?}: {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

/// Starts `modevo args…` and kills it with SIGKILL after `after`; whether it had ended.
/// (Without `$SLURM_ARRAY_TASK_ID`, which would pick one run of an experiment.)
pub fn kill_after(args: &[&str], after: Duration) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let done = child.try_wait().unwrap().is_some();
    let _ = child.kill(); // SIGKILL
    let _ = child.wait();
    done
}

/// A stand-in `sbatch` in `dir/bin/` (returned) that does what Slurm does with the array's
/// task 0: runs the batch script in its `--chdir` folder (its output in `OUT/task.log`),
/// then prints the job id `4242`. Each call's arguments are appended to
/// `dir/bin/sbatch.args`, one line per call.
pub fn stand_in_sbatch(dir: &std::path::Path) -> std::path::PathBuf {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::write(
        bin.join("sbatch"),
        "#!/bin/sh\necho \"$*\" >> \"$(dirname \"$0\")/sbatch.args\"\ndir=\nwhile [ $# -gt 0 ]; do\n  case $1 in\n    --chdir=*) dir=${1#--chdir=}; shift ;;\n    --*) shift ;;\n    *) break ;;\n  esac\ndone\ncd \"$dir\" && SLURM_ARRAY_TASK_ID=0 SLURM_CPUS_PER_TASK=1 bash \"$@\" > \"$dir/task.log\" 2>&1\necho '4242;cluster'\n",
    )
    .unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(bin.join("sbatch"))
        .status()
        .unwrap();
    bin
}

/// `scripts/slurm/submit.sh CONFIG OUT` run in `dir` with the stand-in `sbatch` of
/// [`stand_in_sbatch`].
pub fn submit_task_0(dir: &std::path::Path, config: &str, out: &str) -> Output {
    let bin = stand_in_sbatch(dir);
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm/submit.sh");
    Command::new("bash")
        .arg(script)
        .args([config, out])
        .env("PATH", path)
        .env("MODEVO", env!("CARGO_BIN_EXE_modevo"))
        .current_dir(dir)
        .output()
        .unwrap()
}

/// `modevo eval GENOME --config CONFIG --json [extra]`: exit code and the printed object.
pub fn eval_json(genome: &Path, config: &Path, extra: &[&str]) -> (Option<i32>, serde_json::Value) {
    let mut args = vec![
        "eval",
        genome.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--json",
    ];
    args.extend(extra);
    let o = modevo(&args);
    let v = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        let (out, err) = text(&o);
        panic!("{e}: {out}{err}")
    });
    (o.status.code(), v)
}
