//! The `modevo` command-line tool; all logic lives in the library (`modevo::cli`).
fn main() -> std::process::ExitCode {
    modevo::cli::main()
}
