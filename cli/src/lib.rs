//! The drumvib command-line front end: argument parsing, terminal output and exit codes
//! over the `fem`, `multibody` and `coupling` libraries. The binaries in `src/bin` are
//! one-line wrappers around [`fem_main`] and [`couple_main`].

use std::process::ExitCode;

pub mod couple;
pub mod fem;
mod output;

pub use couple::couple_main;
pub use fem::fem_main;

/// Print an error and its chain of causes to stderr, ripgrep style, and return the exit
/// code for a failed run.
pub fn report_error(program: &str, err: &anyhow::Error) -> ExitCode {
    eprintln!("{program}: error: {err}");
    for cause in err.chain().skip(1) {
        eprintln!("  caused by: {cause}");
    }
    ExitCode::from(1)
}
