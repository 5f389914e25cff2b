//! Ray batches with payloads, the work items of the render loop (pbrt-v4's wavefront queues, at
//! the size of one packet). A batch is up to sixteen rays in structure-of-arrays form with what
//! its stage needs and where its result goes:
//!
//! - a [`RayBatch`] (camera rays, and the mirror and refracted rays their hits send on) carries
//!   per lane its throughput `weight` (RGB) and image pixel, and for the batch the lanes it
//!   uses, its camera sample index, its bounce depth, its [`Purpose`] (which the statistics
//!   count by) and the branch it belongs to (which part of the picture it adds to);
//! - a [`ShadowBatch`] carries one light sample's shadow rays, each with its reach and the
//!   contribution it adds if nothing blocks it (Ld: the light's diffuse and specular terms,
//!   already weighted), so shading happens before the visibility test: the unshadowed parts
//!   take the contribution at once, the shadowed parts when the shadow ray comes back clear.
//!
//! Lane k of every batch made from a tile's camera batch stands for the tile's pixel k (the
//! tile keeps which pixel that is); a batch's `used` mask says which lanes hold rays. Queues are
//! allocated once per band and cleared per sample: no allocation per ray or per pixel.

use geometry::{PACKET, RayPacket};
use lanes::V3;
use lighting::Illumination;
use wide::f32x16;

/// What a ray batch's rays are for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Purpose {
    /// Rays from the camera through the tile's sample positions.
    Camera,
    /// Rays along the mirror direction from a hit.
    Reflected,
    /// Rays refracted through a hit's surface.
    Refracted,
}

/// Rays whose closest hits are to be shaded.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayBatch {
    /// The rays, lane k for the tile's pixel k (lanes from `rays.len` on unused).
    pub rays: RayPacket,
    /// The lanes that hold a ray.
    pub used: u32,
    /// Per lane, the throughput per channel: what the shaded colour is multiplied by.
    pub weight: V3<f32x16>,
    /// Per lane, the image pixel (y·width + x) the ray adds to.
    pub pixel: [u32; PACKET],
    /// The camera sample index the rays belong to.
    pub sample: u32,
    /// What the rays are for.
    pub purpose: Purpose,
    /// Bounces from the camera: 0 for camera rays.
    pub depth: u32,
    /// Per lane, the ray cone's width where the ray begins (0 at the pinhole).
    pub cone: [f32; PACKET],
    /// The purpose of the batch's first secondary ancestor (itself, if a camera batch's
    /// child): whether it adds to the reflection or the transmission part.
    pub branch: Purpose,
}

impl RayBatch {
    /// No rays.
    pub const EMPTY: RayBatch = RayBatch {
        rays: RayPacket::EMPTY,
        used: 0,
        weight: [f32x16::ONE; 3],
        pixel: [0; PACKET],
        sample: 0,
        purpose: Purpose::Camera,
        depth: 0,
        cone: [0.0; PACKET],
        branch: Purpose::Camera,
    };
}

/// One light sample's shadow rays from a batch's hits, with what each adds if unblocked. The
/// rays and their reach hold meaning in the `traced` lanes only.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShadowBatch {
    /// The shadow rays (origins offset off the surface, unit directions towards the light).
    pub rays: RayPacket,
    /// Per lane, how far the ray may go before it reaches the light.
    pub reach: [f32; PACKET],
    /// Which of the scene's lights the rays test.
    pub light: usize,
    /// Which of the light's samples this is, of how many.
    pub index: u32,
    /// The light's samples per point.
    pub samples: u32,
    /// The sample's weight relative to the samples' mean: 1, or a grid point's
    /// ([`lighting::Area::grid_weight`]).
    pub weight: f32,
    /// Where the light's terms come from.
    pub mode: Illumination,
    /// Lanes the light arrives at: their contribution counts, shadowed or not.
    pub lit: u32,
    /// Lanes whose ray is traced (the light adds something there, and casts shadows).
    pub traced: u32,
    /// Per lane, the diffuse contribution if the ray comes back clear.
    pub diffuse: V3<f32x16>,
    /// Per lane, the specular contribution if the ray comes back clear.
    pub specular: V3<f32x16>,
}

impl ShadowBatch {
    /// No rays, no contribution.
    const EMPTY: ShadowBatch = ShadowBatch {
        rays: RayPacket::EMPTY,
        reach: [0.0; PACKET],
        light: 0,
        index: 0,
        samples: 1,
        weight: 1.0,
        mode: Illumination::Centre,
        lit: 0,
        traced: 0,
        diffuse: [f32x16::ZERO; 3],
        specular: [f32x16::ZERO; 3],
    };
}

/// The shadow batches of one sample, in the order their contributions are added: filled in
/// place and read in place (a batch is a kilobyte; it is never copied), its room grown to the
/// number of light samples by the first tile and kept.
pub(crate) struct ShadowQueue {
    batches: Vec<ShadowBatch>,
    len: usize,
}

impl ShadowQueue {
    /// A queue with room for `capacity` batches (one per light sample), allocated once.
    pub fn with_capacity(capacity: usize) -> Self {
        ShadowQueue {
            batches: Vec::with_capacity(capacity),
            len: 0,
        }
    }

    /// Empties the queue, keeping its room.
    #[inline]
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The next batch at the end of the queue, to be filled in (holding an earlier sample's
    /// values until it is).
    #[inline]
    pub fn push(&mut self) -> &mut ShadowBatch {
        if self.len == self.batches.len() {
            self.batches.push(ShadowBatch::EMPTY);
        }
        self.len += 1;
        &mut self.batches[self.len - 1]
    }

    /// The queued batches, in order.
    #[inline]
    pub fn batches(&self) -> &[ShadowBatch] {
        &self.batches[..self.len]
    }

    /// The last `n` batches queued, to be finished in place.
    #[inline]
    pub fn last_mut(&mut self, n: usize) -> &mut [ShadowBatch] {
        &mut self.batches[self.len - n..self.len]
    }
}
