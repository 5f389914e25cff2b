//! `penumbra bench`: rays per second on the Embree peer's workloads (see BENCHMARKS.md).

use crate::Failure;
use clap::Args;
use std::path::PathBuf;

/// `penumbra bench`.
#[derive(Args)]
pub struct BenchArgs {
    /// An OBJ mesh or a scene file.
    pub input: PathBuf,
}

/// Runs the benchmark.
pub fn run(_args: &BenchArgs) -> Result<(), Failure> {
    Err(Failure {
        code: 1,
        message: "bench is not implemented yet".into(),
    })
}
