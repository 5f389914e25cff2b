//! `penumbra`: render stills with the classic local lighting model and ray-traced shadows,
//! compare shadowed with unshadowed lighting, inspect scenes and measure rays per second.
//! Exit codes: 0 done, 2 bad input or usage, 1 any other failure.

mod bench;
mod cli;
mod commands;
mod progress;

use clap::Parser;
use std::process::ExitCode;

/// A failure with the exit code it deserves.
pub struct Failure {
    /// 2 for bad input or usage, 1 otherwise.
    pub code: u8,
    /// The message printed after `error: `.
    pub message: String,
}

impl From<tracer::TracerError> for Failure {
    fn from(e: tracer::TracerError) -> Self {
        Failure {
            code: if e.is_input_error() { 2 } else { 1 },
            message: e.to_string(),
        }
    }
}

impl Failure {
    /// A bad-input failure (exit code 2).
    pub fn input(message: impl Into<String>) -> Self {
        Failure {
            code: 2,
            message: message.into(),
        }
    }
}

/// Large blocks on transparent huge pages ([`geometry::HugeBlocks`]).
#[global_allocator]
static ALLOCATOR: geometry::HugeBlocks = geometry::HugeBlocks;

fn main() -> ExitCode {
    geometry::map_large_blocks();
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Render(args) => commands::render(&args),
        cli::Command::Compare(args) => commands::compare(&args),
        cli::Command::Info(args) => commands::info(&args),
        cli::Command::Bench(args) => bench::run(&args),
        cli::Command::Assemble(args) => commands::assemble(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
