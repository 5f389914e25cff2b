//! The film: per pixel, the mean over its samples of the shadowed colour (the picture), and, when
//! all layers are kept, of each part of the lighting model and for each light the fraction of
//! samples that reached it. The pictures are sums of those layers:
//!
//! - shadowed (RGB) = ambient + emission + diffuse + specular
//! - unshadowed     = ambient + emission + unshadowed diffuse + unshadowed specular
//!
//! (the parts of [`Part`]), so every layer adds up exactly to the pictures: the picture is that sum of the stored parts,
//! bit for bit, whichever layers are kept. The background colour, where a primary ray misses,
//! counts as emission: light that arrives unlit and unshadowed.

use crate::parts::Part;
use geometry::huge_vec;
use glam::Vec3;

/// Which layers a render keeps, beyond the picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layers {
    /// The shadowed picture only (what a PNG shows): one RGB value per pixel.
    Image,
    /// Every part of the lighting model and the per-light layers (for EXR and `compare`).
    All,
}

/// The layers of one rendered frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Where the film's first pixel lies in the image (0, 0 unless a region was rendered).
    pub origin: [u32; 2],
    /// The whole image's width and height.
    pub display: [u32; 2],
    /// The layers kept: with [`Layers::Image`] every field below `image` is empty.
    pub layers: Layers,
    /// The shadowed colour, per pixel (row-major, top row first).
    pub image: Vec<Vec3>,
    /// Each part's layer, in the order of [`Part::ALL`] (see [`Film::part`]).
    pub parts: [Vec<Vec3>; Part::COUNT],
    /// Per light, per pixel: the fraction of samples that reached the light.
    pub visibility: Vec<Vec<f32>>,
    /// Per light, per pixel: the luminance its shadows took away (Σ (1 − v)·(diffuse + specular)).
    pub blocked: Vec<Vec<f32>>,
}

/// A pixel's means, one per part in the order of [`Part::ALL`].
pub(crate) type Parts = [Vec3; Part::COUNT];

/// The sum of `parts` named by `which`, added in that order.
#[inline(always)]
pub(crate) fn sum_of(parts: &Parts, which: &[Part]) -> Vec3 {
    let mut it = which.iter();
    let first = it.next().map_or(Vec3::ZERO, |p| parts[p.index()]);
    it.fold(first, |s, p| s + parts[p.index()])
}

impl Film {
    /// An all-black film with no per-light layers yet (the render loop adds them).
    pub(crate) fn new(width: u32, height: u32, layers: Layers) -> Self {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            origin: [0, 0],
            display: [width, height],
            layers,
            image: huge_vec(n, Vec3::ZERO),
            parts: std::array::from_fn(|_| match layers {
                Layers::Image => Vec::new(),
                Layers::All => huge_vec(n, Vec3::ZERO),
            }),
            visibility: Vec::new(),
            blocked: Vec::new(),
        }
    }

    /// Stores pixel `i`'s means: the picture always, the parts if all layers are kept.
    #[cfg(test)]
    pub(crate) fn set(&mut self, i: usize, parts: &Parts) {
        self.image[i] = sum_of(parts, &Part::SHADOWED);
        if self.layers == Layers::All {
            for (layer, &v) in self.parts.iter_mut().zip(parts) {
                layer[i] = v;
            }
        }
    }

    /// One part's layer (empty unless [`Layers::All`] is kept).
    pub fn part(&self, part: Part) -> &[Vec3] {
        &self.parts[part.index()]
    }

    /// Pixels in the frame.
    pub fn pixels(&self) -> usize {
        self.image.len()
    }

    /// Pixel `i`'s means, one per part (needs [`Layers::All`]).
    fn means(&self, i: usize) -> Parts {
        self.parts.each_ref().map(|layer| layer[i])
    }

    /// The shadowed colour of pixel `i`.
    pub fn shadowed(&self, i: usize) -> Vec3 {
        self.image[i]
    }

    /// The unshadowed colour of pixel `i` (needs [`Layers::All`]).
    pub fn unshadowed(&self, i: usize) -> Vec3 {
        sum_of(&self.means(i), &Part::UNSHADOWED)
    }

    /// The shadowed image.
    pub fn shadowed_image(&self) -> &[Vec3] {
        &self.image
    }

    /// The unshadowed image (needs [`Layers::All`]).
    pub fn unshadowed_image(&self) -> Vec<Vec3> {
        (0..self.part(Part::Ambient).len())
            .map(|i| self.unshadowed(i))
            .collect()
    }
}

/// Rec. 709 luminance of a linear RGB colour.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}
