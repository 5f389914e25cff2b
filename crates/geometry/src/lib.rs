//! Geometry for penumbra: triangle meshes (from OBJ/MTL or generated), their placement in one
//! scene, and a bounding volume hierarchy answering the two questions a ray tracer asks: what does
//! this ray hit first ([`Bvh::closest_hit`]), and is anything between here and there
//! ([`Bvh::occluded`]). This crate knows nothing of light.

#![deny(missing_docs)]

mod block_cache;
mod bvh;
mod bvh_cache;
mod cache;
mod cache_size;
mod collapse;
mod collapse_plan;
mod creases;
mod error;
mod filtered;
mod filtered_closest;
mod frustum;
mod grain;
mod hit;
mod hit_rows;
mod huge;
mod huge_blocks;
mod key_sort;
mod lane_info;
mod lane_reduce;
mod mesh;
mod morton;
mod mtl;
mod mtl_maps;
mod mtl_text;
mod near_far;
mod normals;
mod obj;
mod obj_cache;
mod obj_chunk;
mod obj_corners;
mod obj_fast;
mod obj_models;
mod offset;
mod packet;
mod packet_leaf;
mod packet_query;
mod packet_walk;
mod ploc;
mod ply;
mod ply_errors;
mod preset;
pub mod primitives;
mod scene;
mod stats;
mod stream;
#[cfg(test)]
mod test_rng;
mod transform;
mod tri4;
mod triangle;
mod uv_frame;
mod walk;
mod wide;

pub use bvh::{Bvh, MAX_TRAVERSAL_DEPTH};
pub use cache::Cache;
pub use creases::{CREASE_DEGREES, keep_creases};
pub use error::{BvhError, ObjError};
pub use filtered::Candidate;
pub use hit::{Hit, Ray, RayHit};
pub use hit_rows::{FEW_LANES, HitRows};
pub use huge::{huge_vec, keep_freed_memory, map_large_blocks, release_free_memory};
pub use huge_blocks::HugeBlocks;
pub use mesh::{Group, Mesh};
pub use mtl::{MtlMaterial, MtlSource};
pub use mtl_maps::{MtlMaps, TextureRef, parse_map};
pub use normals::angle_weighted_normals;
pub use obj::{
    LoadedObj, load_mesh_cached, load_mesh_for, load_obj, load_obj_cached, load_obj_str,
};
pub use offset::{offset_ray_origin, offset_ray_origins};
pub use packet::RayPacket;
pub use ply::load_ply;
pub use preset::BuildPreset;
pub use scene::{SceneGeometry, TriangleInfo};
pub use stats::BvhStats;
pub use stream::{STREAM, stream_above_bytes};
pub use transform::Transform;
pub use uv_frame::UvFrame;

/// Re-exported so that users of this crate name the same vector types.
pub use glam::{Vec2, Vec3};

/// Rays in a packet.
pub const PACKET: usize = lanes::WIDTH;
