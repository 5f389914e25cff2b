//! Helpers the command-line tests share: running the binary, the Cornell box scene, a small
//! frame.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs `penumbra` with `args`.
pub fn penumbra(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_penumbra"))
        .args(args)
        .output()
        .expect("run penumbra")
}

/// The Cornell box scene file.
pub fn cornell() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/cornell-box.toml")
        .display()
        .to_string()
}

/// The command's standard error.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small frame.
pub const SMALL: [&str; 6] = ["--width", "48", "--height", "40", "--spp", "2"];
