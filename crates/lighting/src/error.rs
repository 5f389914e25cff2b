//! Invalid light or material parameters, each naming the field and what was expected.

use thiserror::Error;

/// A parameter outside its valid range.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{field}: {message}")]
pub struct LightingError {
    /// The parameter's name, as in the scene format (`cutoff`, `attenuation.a1`, `kd`, …).
    pub field: String,
    /// What was wrong and what was expected.
    pub message: String,
}

impl LightingError {
    /// An error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        LightingError {
            field: field.into(),
            message: message.into(),
        }
    }
}
