//! Checks of the numeric command-line flags, one message shape for every command:
//! `--kappa must be a finite number ≥ 0, got NaN`. Each command checks its flags before it
//! reads a file or starts a thread, so a bad flag costs nothing and is what is reported.

use anyhow::{bail, Context, Result};
use modevo::base::num;

/// `--engine`: an engine's name (`modevo::sim::Engine`), the same names as Python's
/// `engine=` and the run folders'.
pub(crate) fn engine(s: &str) -> Result<modevo::sim::Engine, modevo::sim::UnknownEngine> {
    s.parse()
}

/// `of metres` after "number" where a unit is given.
fn unit(of: &str) -> String {
    if of.is_empty() {
        String::new()
    } else {
        format!(" of {of}")
    }
}

/// `flag` must be a finite number (any sign): NaN and ±∞ are refused.
/// The index of one job of a job array (`run --array-index`, `study --array-index`): the
/// flag's value, else `$SLURM_ARRAY_TASK_ID` when that is set, else none (every run).
pub(crate) fn array_index(flag: Option<usize>) -> Result<Option<usize>> {
    match flag {
        Some(k) => Ok(Some(k)),
        None => match std::env::var("SLURM_ARRAY_TASK_ID") {
            Ok(v) => Ok(Some(v.trim().parse::<usize>().with_context(|| {
                format!("SLURM_ARRAY_TASK_ID={v:?} is not an array index")
            })?)),
            Err(_) => Ok(None),
        },
    }
}

pub(crate) fn finite(flag: &str, v: f64, of: &str) -> Result<()> {
    if !v.is_finite() {
        bail!("{flag} must be a finite number{}, got {}", unit(of), num(v));
    }
    Ok(())
}

/// `flag` must be a finite number > 0.
pub(crate) fn positive(flag: &str, v: f64, of: &str) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!(
            "{flag} must be a finite number{} > 0, got {}",
            unit(of),
            num(v)
        );
    }
    Ok(())
}

/// `flag` must be a finite number ≥ 0.
pub(crate) fn non_negative(flag: &str, v: f64, of: &str) -> Result<()> {
    if !(v.is_finite() && v >= 0.0) {
        bail!(
            "{flag} must be a finite number{} ≥ 0, got {}",
            unit(of),
            num(v)
        );
    }
    Ok(())
}

/// `flag` must be a number in [lo, hi] (NaN is refused).
pub(crate) fn within(flag: &str, v: f64, lo: f64, hi: f64, of: &str) -> Result<()> {
    if !(lo..=hi).contains(&v) {
        bail!(
            "{flag} must be a number{} in [{}, {}], got {}",
            unit(of),
            num(lo),
            num(hi),
            num(v)
        );
    }
    Ok(())
}

/// `flag` must be at most `max`; `why` says where the bound comes from.
pub(crate) fn at_most(flag: &str, v: f64, max: f64, of: &str, why: &str) -> Result<()> {
    if v > max {
        bail!(
            "{flag} must be at most {}{}{why}, got {}",
            num(max),
            if of.is_empty() {
                String::new()
            } else {
                format!(" {of}")
            },
            num(v)
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{dispatch, Cli};
    use clap::{CommandFactory, Parser};

    /// Float flags where a negative value means something: camera angles.
    const NEGATIVE_ALLOWED: &[(&str, &str)] = &[("render", "--azimuth"), ("render", "--elevation")];

    /// Float flags checked after something the flag test cannot give them cheaply:
    /// `compare --min-dis` is checked (NaN, ∞ and negatives are refused) once the study
    /// folder has been found (src/cli/study.rs).
    const CHECKED_LATER: &[(&str, &str)] = &[("compare", "--min-dis")];

    /// Every float flag of every subcommand, from the clap definitions: NaN, ±∞ and (but
    /// where [`NEGATIVE_ALLOWED`]) −1 are refused with exit code 1 and a message naming the
    /// flag, before any file is read (the required arguments name files that do not exist).
    /// A new float flag is covered without a new test.
    #[test]
    fn every_float_flag_refuses_nan_infinity_and_negatives() {
        let cli = Cli::command();
        let mut checked = 0;
        for sub in cli.get_subcommands() {
            let name = sub.get_name().to_owned();
            let mut required = vec!["modevo".to_owned(), name.clone()];
            for a in sub.get_arguments().filter(|a| a.is_required_set()) {
                let value = if a.get_id() == "fail" {
                    "0".to_owned()
                } else {
                    "/nonexistent/modevo-flag-test".to_owned()
                };
                match a.get_long() {
                    Some(long) => required.push(format!("--{long}={value}")),
                    None => required.push(value),
                }
            }
            for a in sub.get_arguments() {
                if a.get_value_parser().type_id() != std::any::TypeId::of::<f64>() {
                    continue;
                }
                let flag = format!("--{}", a.get_long().expect("float flags are named"));
                if CHECKED_LATER.contains(&(name.as_str(), flag.as_str())) {
                    continue;
                }
                let mut bad = vec!["nan", "inf", "-inf"];
                if !NEGATIVE_ALLOWED.contains(&(name.as_str(), flag.as_str())) {
                    bad.push("-1");
                }
                for v in bad {
                    let mut args = required.clone();
                    args.push(format!("{flag}={v}"));
                    let cli = Cli::try_parse_from(&args)
                        .unwrap_or_else(|e| panic!("{args:?} does not parse: {e}"));
                    let e = match dispatch(cli.command) {
                        Ok(_) => panic!("{args:?} was accepted"),
                        Err(e) => modevo::base::error_message(&e),
                    };
                    assert!(
                        e.starts_with(&format!("{flag} must be")) && !e.contains('\n'),
                        "{args:?}: {e}"
                    );
                    checked += 1;
                }
            }
        }
        // sim 2, bench 2, repertoire 1, recover 2, render 4, view 1 float flags.
        assert!(checked >= 12 * 3, "only {checked} cases");
    }

    #[test]
    fn messages_name_the_flag_the_bound_and_the_value() {
        let e = super::non_negative("--kappa", f64::NAN, "").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--kappa must be a finite number ≥ 0, got NaN"
        );
        let e = super::positive("--range", f64::INFINITY, "metres").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--range must be a finite number of metres > 0, got inf"
        );
        let e = super::at_most("--range", 1e308, 1000.0, "m", ": why").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--range must be at most 1000 m: why, got 1e308"
        );
        assert!(super::within("--alpha", 1.0, 0.0, 1.0, "").is_ok());
        assert!(super::within("--alpha", f64::NAN, 0.0, 1.0, "").is_err());
    }
}
