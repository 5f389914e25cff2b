//! Shared helpers for the geometry tests: the shared data folder and a seeded ray generator.
#![allow(dead_code)]

use geometry::{BuildPreset, Bvh, Mesh, SceneGeometry, load_obj};
use std::path::PathBuf;

/// `../shared/data` seen from the repository root.
pub fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel)
}

/// A BVH over one mesh.
pub fn bvh_of(mesh: &Mesh) -> Bvh {
    let mut g = SceneGeometry::new();
    g.add("mesh", mesh, 0);
    Bvh::new(g).expect("build")
}

/// A BVH over an OBJ from the shared data.
pub fn bvh_of_obj(rel: &str) -> Bvh {
    bvh_of_obj_with(rel, BuildPreset::Medium)
}

/// A BVH over an OBJ from the shared data, built with `preset`.
pub fn bvh_of_obj_with(rel: &str, preset: BuildPreset) -> Bvh {
    let mut g = SceneGeometry::new();
    g.add("mesh", &load_obj(data(rel)).expect("load").mesh, 0);
    Bvh::build(g, preset).expect("build")
}

/// The project's seeded generator (SplitMix64), with the draws the tests use.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut g = lanes::SplitMix64(self.0);
        let x = g.next_u64();
        self.0 = g.0;
        x
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform on the unit sphere.
    pub fn dir(&mut self) -> glam::Vec3 {
        let z = 1.0 - 2.0 * self.f32();
        let phi = 2.0 * std::f32::consts::PI * self.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        glam::Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}
