//! The film: per pixel, the mean over its samples of each part of the lighting model, and for
//! each light the fraction of samples that reached it. The images are sums of those layers:
//!
//! - shadowed (RGB) = ambient + emission + diffuse + specular
//! - unshadowed     = ambient + emission + unshadowed diffuse + unshadowed specular
//!
//! so every layer adds up exactly to the pictures. The background colour, where a primary ray
//! misses, counts as emission: light that arrives unlit and unshadowed.

use geometry::huge_vec;
use glam::Vec3;

/// The layers of one rendered frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// ka·Ia, per pixel (row-major, top row first).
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

/// The sum of one pixel's samples, before division by their number.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PixelSum {
    pub ambient: Vec3,
    pub emission: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub unshadowed_diffuse: Vec3,
    pub unshadowed_specular: Vec3,
}

impl PixelSum {
    /// Adds one sample's parts.
    pub fn add(&mut self, s: &lighting::Shaded) {
        self.ambient += s.ambient;
        self.emission += s.emission;
        self.diffuse += s.diffuse;
        self.specular += s.specular;
        self.unshadowed_diffuse += s.unshadowed_diffuse;
        self.unshadowed_specular += s.unshadowed_specular;
    }
}

impl Film {
    /// An all-black film with no per-light layers yet (the render loop adds them).
    pub(crate) fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            ambient: huge_vec(n, Vec3::ZERO),
            emission: huge_vec(n, Vec3::ZERO),
            diffuse: huge_vec(n, Vec3::ZERO),
            specular: huge_vec(n, Vec3::ZERO),
            unshadowed_diffuse: huge_vec(n, Vec3::ZERO),
            unshadowed_specular: huge_vec(n, Vec3::ZERO),
            visibility: Vec::new(),
            blocked: Vec::new(),
        }
    }

    /// The shadowed colour of pixel `i`.
    pub fn shadowed(&self, i: usize) -> Vec3 {
        self.ambient[i] + self.emission[i] + self.diffuse[i] + self.specular[i]
    }

    /// The unshadowed colour of pixel `i`.
    pub fn unshadowed(&self, i: usize) -> Vec3 {
        self.ambient[i]
            + self.emission[i]
            + self.unshadowed_diffuse[i]
            + self.unshadowed_specular[i]
    }

    /// The shadowed image.
    pub fn shadowed_image(&self) -> Vec<Vec3> {
        (0..self.ambient.len()).map(|i| self.shadowed(i)).collect()
    }

    /// The unshadowed image.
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
