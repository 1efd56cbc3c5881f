//! Errors as one paragraph, for the CLI and the Python package alike.

/// Longest stretch of an input that an error message repeats (a bad value, a line of a
/// file); the rest is cut, saying how much.
pub const ECHO_LIMIT: usize = 200;

/// An error as one paragraph: its causes joined by ": " like `{:#}`, but each said once
/// (a cause whose text its parent already shows, e.g. an OS error a file error quotes, is
/// not repeated), and any quoted stretch of input longer than [`ECHO_LIMIT`] characters cut
/// to its start and end, so a 3 MB bad value does not make a 3 MB message.
pub fn error_message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if text.is_empty() || out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    cut_echoes(&out)
}

/// Cuts every run of more than [`ECHO_LIMIT`] characters without a space or between
/// quotes, keeping its first and last 80.
fn cut_echoes(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len().min(4096));
    let mut i = 0;
    while i < chars.len() {
        // A quoted stretch (", ', `) or a stretch without whitespace.
        let c = chars[i];
        let end = if matches!(c, '"' | '`' | '\'') {
            let mut j = i + 1;
            while j < chars.len() && chars[j] != c {
                j += if chars[j] == '\\' { 2 } else { 1 };
            }
            (j + 1).min(chars.len())
        } else {
            let mut j = i;
            while j < chars.len() && !chars[j].is_whitespace() && !matches!(chars[j], '"' | '`') {
                j += 1;
            }
            j.max(i + 1)
        };
        let run = &chars[i..end];
        if run.len() > ECHO_LIMIT {
            let keep = 80;
            out.extend(&run[..keep]);
            out.push_str(&format!("…[{} characters cut]…", run.len() - 2 * keep));
            out.extend(&run[run.len() - keep..]);
        } else {
            out.extend(run);
        }
        i = end;
    }
    out
}
