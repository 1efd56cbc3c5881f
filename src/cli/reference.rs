//! The CLI reference (docs/reference/cli.md), written from the clap definitions themselves,
//! so the page cannot drift from the flags: the test below fails when the page and the
//! definitions differ, and `MODEVO_BLESS=1 cargo test --release --bin modevo reference`
//! rewrites it (refused under CI, like the golden files).

use clap::{Arg, ArgAction, Command};
use std::fmt::Write as _;

/// The page for the whole tool: one section per subcommand, in the order `--help` lists
/// them.
pub fn markdown(cli: &Command) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# CLI reference\n");
    let _ = writeln!(
        out,
        "Every subcommand of `{}`, its arguments and their defaults, as `modevo <command> \
         --help` prints them. This page is generated from the definitions in `src/cli/` \
         and checked by `cargo test`; edit the definitions, not the page.\n",
        cli.get_name()
    );
    if let Some(about) = cli.get_about() {
        let _ = writeln!(out, "{about}\n");
    }
    let _ = writeln!(out, "| command | what it does |\n|---|---|");
    for sub in visible(cli) {
        let _ = writeln!(
            out,
            "| [`{0}`](#modevo-{0}) | {1} |",
            sub.get_name(),
            one_line(sub.get_about().map(|s| s.to_string()).unwrap_or_default())
        );
    }
    let _ = writeln!(
        out,
        "\nExit codes: 0 success; 1 bad input or failure (one paragraph on stderr); 2 the \
         command ran but found a problem it reports (`status`, `sim`)."
    );
    for sub in visible(cli) {
        section(&mut out, cli.get_name(), sub);
    }
    out
}

fn visible(cmd: &Command) -> impl Iterator<Item = &Command> {
    cmd.get_subcommands().filter(|s| !s.is_hide_set())
}

fn section(out: &mut String, parent: &str, cmd: &Command) {
    let name = format!("{parent} {}", cmd.get_name());
    let _ = writeln!(out, "\n## {name}\n");
    let about = cmd
        .get_long_about()
        .or(cmd.get_about())
        .map(|s| s.to_string());
    if let Some(about) = about {
        let _ = writeln!(out, "{}\n", about.trim_end());
    }
    let aliases: Vec<&str> = cmd.get_visible_aliases().collect();
    if !aliases.is_empty() {
        let _ = writeln!(out, "Also: `{}`.\n", aliases.join("`, `"));
    }
    let mut usage_cmd = cmd.clone().bin_name(&name);
    let usage = usage_cmd.render_usage().to_string();
    let usage = usage.trim_start_matches("Usage: ").trim();
    let _ = writeln!(out, "```text\n{usage}\n```\n");
    let args: Vec<&Arg> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set() && a.get_id() != "help" && a.get_id() != "version")
        .collect();
    if !args.is_empty() {
        let _ = writeln!(out, "| argument | default | meaning |\n|---|---|---|");
        for a in args {
            let _ = writeln!(
                out,
                "| {} | {} | {} |",
                spelling(a),
                default(a),
                cell(&help(a))
            );
        }
    }
    for sub in visible(cmd) {
        section(out, &name, sub);
    }
}

/// `--out <DIR>`, `-q, --quiet`, `<CONFIG>`, with visible aliases.
fn spelling(a: &Arg) -> String {
    let value = value_names(a);
    let mut forms = Vec::new();
    if let Some(s) = a.get_short() {
        forms.push(format!("-{s}"));
    }
    if let Some(l) = a.get_long() {
        forms.push(format!("--{l}"));
    }
    if let Some(aliases) = a.get_visible_aliases() {
        forms.extend(aliases.into_iter().map(|l| format!("--{l}")));
    }
    if forms.is_empty() {
        let v = if value.is_empty() {
            format!("<{}>", a.get_id().as_str().to_uppercase())
        } else {
            value
        };
        let more = if matches!(a.get_action(), ArgAction::Append) {
            "…"
        } else {
            ""
        };
        return format!("`{v}{more}`");
    }
    let takes_value = matches!(a.get_action(), ArgAction::Set | ArgAction::Append);
    let mut s = forms.join(", ");
    if takes_value && !value.is_empty() {
        s = format!("{s} {value}");
    }
    format!("`{s}`")
}

fn value_names(a: &Arg) -> String {
    match a.get_value_names() {
        Some(names) => names
            .iter()
            .map(|n| format!("<{n}>"))
            .collect::<Vec<_>>()
            .join(" "),
        None if matches!(a.get_action(), ArgAction::Set | ArgAction::Append) => {
            format!("<{}>", a.get_id().as_str().to_uppercase())
        }
        None => String::new(),
    }
}

fn default(a: &Arg) -> String {
    let d: Vec<String> = a
        .get_default_values()
        .iter()
        .map(|v| v.to_string_lossy().into_owned())
        .collect();
    if d.is_empty() {
        if a.is_required_set() {
            "required".into()
        } else {
            String::new()
        }
    } else {
        format!("`{}`", d.join(" "))
    }
}

fn help(a: &Arg) -> String {
    let mut h = a
        .get_long_help()
        .or(a.get_help())
        .map(|s| s.to_string())
        .unwrap_or_default();
    let values: Vec<String> = a
        .get_possible_values()
        .iter()
        .filter(|v| !v.is_hide_set())
        .map(|v| format!("`{}`", v.get_name()))
        .collect();
    if !values.is_empty() && matches!(a.get_action(), ArgAction::Set | ArgAction::Append) {
        let _ = write!(h, " One of {}.", values.join(", "));
    }
    h
}

fn one_line(s: String) -> String {
    cell(s.lines().next().unwrap_or(""))
}

/// Text fit for one table cell: paragraphs joined, pipes escaped.
fn cell(s: &str) -> String {
    s.split("\n\n")
        .map(|p| p.split_whitespace().collect::<Vec<_>>().join(" "))
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("<br>")
        .replace('|', "\\|")
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// The page in the repository is the one the definitions write.
    #[test]
    fn reference_page_matches_the_definitions() {
        let page = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/reference/cli.md");
        let want = markdown(&super::super::Cli::command());
        if std::env::var_os("MODEVO_BLESS").is_some() {
            assert!(
                std::env::var_os("CI").is_none(),
                "MODEVO_BLESS is set under CI: the CLI reference is checked there, never rewritten"
            );
            std::fs::write(&page, &want).unwrap();
            return;
        }
        let have = std::fs::read_to_string(&page).unwrap_or_default();
        assert!(
            have == want,
            "docs/reference/cli.md differs from the CLI's definitions: rewrite it with \
             `MODEVO_BLESS=1 cargo test --release --bin modevo reference` and commit it"
        );
    }

    #[test]
    fn every_subcommand_and_flag_is_on_the_page() {
        let cli = super::super::Cli::command();
        let page = markdown(&cli);
        for sub in cli.get_subcommands() {
            assert!(page.contains(&format!("## modevo {}", sub.get_name())));
            for a in sub.get_arguments().filter(|a| !a.is_hide_set()) {
                if let Some(l) = a.get_long() {
                    assert!(
                        page.contains(&format!("--{l}")),
                        "--{l} of {}",
                        sub.get_name()
                    );
                }
            }
        }
    }
}
