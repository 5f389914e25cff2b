//! Errors of the tracer: bad input (a scene, a mesh, a parameter) kept apart from failures of the
//! machine (writing output), so the command can exit 2 for the first and 1 for the second.

use std::path::PathBuf;
use thiserror::Error;

/// Why a scene could not be loaded, rendered or written.
#[derive(Debug, Error)]
pub enum TracerError {
    /// The scene file is malformed or has an invalid value; names the file, line, column and key.
    #[error("{}{}", location(path, *line, *column), keyed(key, message))]
    Scene {
        /// The scene file.
        path: PathBuf,
        /// 1-based line (0 when unknown).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
        /// The offending key, as a dotted path (`lights[1].cutoff`).
        key: String,
        /// What was found and what was expected.
        message: String,
    },
    /// A mesh file referenced by the scene could not be loaded.
    #[error("{0}")]
    Mesh(#[from] geometry::ObjError),
    /// The BVH could not be built.
    #[error("{0}")]
    Bvh(#[from] geometry::BvhError),
    /// A render setting given on the command line or through the API is out of range.
    #[error("{key}: {message}")]
    Setting {
        /// The setting (`--width`, `image.spp`, …).
        key: String,
        /// What was expected.
        message: String,
    },
    /// Writing an output file failed.
    #[error("{path}: cannot write: {message}")]
    Output {
        /// The output file.
        path: PathBuf,
        /// The reason.
        message: String,
    },
}

impl TracerError {
    /// True for errors caused by the input (exit code 2), false for failures of the system (1).
    pub fn is_input_error(&self) -> bool {
        !matches!(self, TracerError::Output { .. })
    }
}

/// `file:line:column: ` or, when the line is unknown, `file: `.
fn location(path: &std::path::Path, line: usize, column: usize) -> String {
    match (line, column) {
        (0, _) => format!("{}: ", path.display()),
        (l, 0) => format!("{}:{l}: ", path.display()),
        (l, c) => format!("{}:{l}:{c}: ", path.display()),
    }
}

/// `key: message`, or the message alone when no key is known.
fn keyed(key: &str, message: &str) -> String {
    if key.is_empty() {
        message.to_string()
    } else {
        format!("{key}: {message}")
    }
}
