//! The film: per pixel, the mean over its samples of the shadowed colour (the picture), and, when
//! all layers are kept, of each part of the lighting model and for each light the fraction of
//! samples that reached it. The pictures are sums of those layers:
//!
//! - shadowed (RGB) = ambient + emission + diffuse + specular
//! - unshadowed     = ambient + emission + unshadowed diffuse + unshadowed specular
//!
//! so every layer adds up exactly to the pictures: the picture is that sum of the stored parts,
//! bit for bit, whichever layers are kept. The background colour, where a primary ray misses,
//! counts as emission: light that arrives unlit and unshadowed.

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
    /// The layers kept: with [`Layers::Image`] every field below `image` is empty.
    pub layers: Layers,
    /// The shadowed colour, per pixel (row-major, top row first).
    pub image: Vec<Vec3>,
    /// ka·Ia.
    pub ambient: Vec<Vec3>,
    /// ke and background.
    pub emission: Vec<Vec3>,
    /// Σ v_l·diffuse_l.
    pub diffuse: Vec<Vec3>,
    /// Σ v_l·specular_l.
    pub specular: Vec<Vec3>,
    /// Σ diffuse_l.
    pub unshadowed_diffuse: Vec<Vec3>,
    /// Σ specular_l.
    pub unshadowed_specular: Vec<Vec3>,
    /// Per light, per pixel: the fraction of samples that reached the light.
    pub visibility: Vec<Vec<f32>>,
    /// Per light, per pixel: the luminance its shadows took away (Σ (1 − v)·(diffuse + specular)).
    pub blocked: Vec<Vec<f32>>,
}

/// The sum of one pixel's samples, before division by their number: the one-ray-at-a-time
/// oracle's (the render loop keeps a tile's sums as rows of sixteen lanes, with the same
/// additions in the same order).
#[cfg(test)]
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PixelSum {
    pub ambient: Vec3,
    pub emission: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub unshadowed_diffuse: Vec3,
    pub unshadowed_specular: Vec3,
}

/// A pixel's means, in the order of the film's part layers (ambient … unshadowed specular).
#[cfg(test)]
pub(crate) type Parts = [Vec3; 6];

#[cfg(test)]
impl PixelSum {
    /// Adds one sample's parts.
    pub fn add(&mut self, s: &lighting::Shaded) {
        self.add_shadowed(s);
        self.unshadowed_diffuse += s.unshadowed_diffuse;
        self.unshadowed_specular += s.unshadowed_specular;
    }

    /// Adds one sample's shadowed parts only (ambient, emission, diffuse, specular): all the
    /// picture needs.
    pub fn add_shadowed(&mut self, s: &lighting::Shaded) {
        self.ambient += s.ambient;
        self.emission += s.emission;
        self.diffuse += s.diffuse;
        self.specular += s.specular;
    }

    /// The means over `1 / inv` samples.
    pub fn means(&self, inv: f32) -> Parts {
        [
            self.ambient * inv,
            self.emission * inv,
            self.diffuse * inv,
            self.specular * inv,
            self.unshadowed_diffuse * inv,
            self.unshadowed_specular * inv,
        ]
    }
}

/// The shadowed colour of a pixel's means.
#[cfg(test)]
pub(crate) fn shadowed(parts: &Parts) -> Vec3 {
    parts[0] + parts[1] + parts[2] + parts[3]
}

impl Film {
    /// An all-black film with no per-light layers yet (the render loop adds them).
    pub(crate) fn new(width: u32, height: u32, layers: Layers) -> Self {
        let n = width as usize * height as usize;
        let part = || match layers {
            Layers::Image => Vec::new(),
            Layers::All => huge_vec(n, Vec3::ZERO),
        };
        Film {
            width,
            height,
            layers,
            image: huge_vec(n, Vec3::ZERO),
            ambient: part(),
            emission: part(),
            diffuse: part(),
            specular: part(),
            unshadowed_diffuse: part(),
            unshadowed_specular: part(),
            visibility: Vec::new(),
            blocked: Vec::new(),
        }
    }

    /// Stores pixel `i`'s means: the picture always, the parts if all layers are kept.
    #[cfg(test)]
    pub(crate) fn set(&mut self, i: usize, parts: &Parts) {
        self.image[i] = shadowed(parts);
        if self.layers == Layers::All {
            for (layer, &v) in self.parts_mut().into_iter().zip(parts) {
                layer[i] = v;
            }
        }
    }

    /// The six part layers, ambient … unshadowed specular (the order of `Parts`).
    pub(crate) fn parts_mut(&mut self) -> [&mut Vec<Vec3>; 6] {
        [
            &mut self.ambient,
            &mut self.emission,
            &mut self.diffuse,
            &mut self.specular,
            &mut self.unshadowed_diffuse,
            &mut self.unshadowed_specular,
        ]
    }

    /// The shadowed colour of pixel `i`.
    pub fn shadowed(&self, i: usize) -> Vec3 {
        self.image[i]
    }

    /// The unshadowed colour of pixel `i` (needs [`Layers::All`]).
    pub fn unshadowed(&self, i: usize) -> Vec3 {
        self.ambient[i]
            + self.emission[i]
            + self.unshadowed_diffuse[i]
            + self.unshadowed_specular[i]
    }

    /// The shadowed image.
    pub fn shadowed_image(&self) -> &[Vec3] {
        &self.image
    }

    /// The unshadowed image (needs [`Layers::All`]).
    pub fn unshadowed_image(&self) -> Vec<Vec3> {
        (0..self.ambient.len())
            .map(|i| self.unshadowed(i))
            .collect()
    }
}

/// Rec. 709 luminance of a linear RGB colour.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}
