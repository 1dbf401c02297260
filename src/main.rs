//! The `mediancut` binary: see `mediancut --help`.

use std::process::ExitCode;

fn main() -> ExitCode {
    match mediancut_app::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}
