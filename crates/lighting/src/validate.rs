//! Shared checks: finite numbers, non-zero vectors, non-negative colours.

use crate::error::LightingError;
use glam::Vec3;

/// The value must be a finite number.
pub(crate) fn finite(field: &str, x: f32) -> Result<f32, LightingError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(LightingError::new(
            field,
            format!("expected a finite number, found {x}"),
        ))
    }
}

/// Every component must be finite.
pub(crate) fn finite3(field: &str, v: Vec3) -> Result<Vec3, LightingError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(LightingError::new(
            field,
            format!("expected finite numbers, found {v}"),
        ))
    }
}

/// A finite, non-zero vector, returned normalised.
pub(crate) fn direction(field: &str, v: Vec3) -> Result<Vec3, LightingError> {
    finite3(field, v)?
        .try_normalize()
        .ok_or_else(|| LightingError::new(field, "expected a non-zero vector, found (0, 0, 0)"))
}

/// A finite colour with no negative channel.
pub(crate) fn colour(field: &str, c: Vec3) -> Result<Vec3, LightingError> {
    finite3(field, c)?;
    if c.min_element() < 0.0 {
        return Err(LightingError::new(
            field,
            format!("expected non-negative channels, found {c}"),
        ));
    }
    Ok(c)
}
