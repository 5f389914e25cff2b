//! One formula at any lane width (Mitsuba 3's `Float`): every formula of penumbra that runs both
//! for one point and for sixteen at once is written once over [`Float`], which is either one
//! `f32` or sixteen lanes of `wide::f32x16`. A branch becomes a [`Float::select`] on a mask;
//! operations keep their order, so the scalar instance and each lane of the wide one give the
//! same bits. Vectors are rows, one per axis or channel ([`V3`]), with the helpers of [`v3`].
//! Also here, as the one copy the crates share: lane masks ([`mask`]), sixteen loads at once
//! ([`gather`]), powers ([`pow`]) and the seeded generator [`SplitMix64`].

#![deny(missing_docs)]

mod float;
pub mod gather;
pub mod mask;
pub mod pow;
mod rng;
pub mod v3;

pub use float::Float;
pub use mask::{lane_mask, lanes};
pub use rng::SplitMix64;
pub use v3::V3;

/// Lanes in a wide batch.
pub const WIDTH: usize = 16;

/// Sixteen lanes of f32: the wide instance of [`Float`].
pub use wide::f32x16 as F16;
