//! Typed errors at the crate boundary: what went wrong, in which file, on which line.

use std::path::PathBuf;
use thiserror::Error;

/// Why an OBJ file could not be loaded.
#[derive(Debug, Error)]
pub enum ObjError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A binary file's content is malformed (no line to name).
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What was found and what was expected.
        message: String,
    },
    /// A statement on a given line is malformed or refers to something that does not exist.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line number.
        line: usize,
        /// What was found and what was expected.
        message: String,
    },
}

/// Why a BVH could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum BvhError {
    /// The built hierarchy is deeper than the fixed traversal stack can hold.
    #[error(
        "BVH depth {depth} reaches the traversal stack limit of {limit}; the geometry is \
         degenerate (try another build preset or remove coincident triangles)"
    )]
    TooDeep {
        /// Depth of the deepest node.
        depth: u32,
        /// The largest depth the traversal can handle, plus one.
        limit: u32,
    },
    /// The scene has more triangles than a leaf reference can address.
    #[error("{triangles} triangles: more than the BVH can address (2^26)")]
    TooLarge {
        /// The number of triangles.
        triangles: usize,
    },
}
