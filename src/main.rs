//! The `modevo` command-line tool: each subcommand parses its arguments, calls the library
//! (the `modevo` crate and the layers it re-exports) and prints.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
