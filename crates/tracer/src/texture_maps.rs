//! A material's texture maps and what they make of a hit (the MTL convention: a map multiplies
//! its constant):
//!
//! - colours: kd·map_Kd, ks·map_Ks, ke·map_Ke, ka·map_Ka (ka·map_Kd where the material gives
//!   neither Ka nor map_Ka, since ka then follows kd); ns·map_Ns (a scalar map: the mean of its
//!   RGB);
//! - a map is read at (s, t) = (u·scale + offset), repeating or clamped, trilinearly at the level
//!   of the ray cone's footprint ([`crate::texture`]): a cone of width W meeting the surface at
//!   cos θ = |N_g·D| spans W/cos θ of it, so W·uv_per_length/cos θ in (u, v) units
//!   ([`geometry::UvFrame`]), times √|scale_u·scale_v| in (s, t);
//! - bump: heights h = bump_scale · (the map's RGB mean) displace the surface along the shading
//!   normal N (pbrt's bump mapping, without the ∂N terms):
//!   ∂p/∂u' = ∂p/∂u + (∂h/∂u)·N, ∂p/∂v' = ∂p/∂v + (∂h/∂v)·N, N' = ∂p/∂u' × ∂p/∂v' / |…| turned
//!   to N's side, with ∂p/∂u and ∂p/∂v first turned into N's tangent plane, and ∂h/∂u =
//!   bump_scale · scale_u · ∂h/∂s, the slope read with the height at the footprint's level
//!   ([`crate::texture::Texture::height`]). A ramp h = k·u
//!   on a flat quad tilts N by atan(k/|∂p/∂u|);
//! - alpha (cut-outs): where map_d reads below ½ (its alpha channel if it has one, else its RGB
//!   mean, bilinearly in the full image) the surface is not there.

use crate::settings::TextureMode;
use crate::texture::{Texture, Wrap};
use geometry::UvFrame;
use glam::{Vec2, Vec3};
use lighting::Material;
use std::sync::Arc;

/// One map of a material: its texture and how (u, v) reach it.
#[derive(Clone, Debug)]
pub struct MapRef {
    /// The shared texture.
    pub texture: Arc<Texture>,
    /// (u, v) are scaled by this …
    pub scale: Vec2,
    /// … then offset by this.
    pub offset: Vec2,
    /// Repeat or clamp.
    pub wrap: Wrap,
}

impl MapRef {
    /// The pyramid level a footprint `width` wide in (u, v) units reads: its width in (s, t),
    /// width·√|scale_u·scale_v|, in texels.
    #[inline]
    pub fn level(&self, width: f32) -> f32 {
        let stretch = (self.scale.x * self.scale.y).abs().sqrt();
        self.texture.level_of(width * stretch)
    }

    /// The map at (u, v) for a footprint `width` wide in (u, v) units.
    #[inline]
    pub fn lookup(&self, uv: Vec2, width: f32, mode: TextureMode) -> [f32; 4] {
        let st = uv * self.scale + self.offset;
        match mode {
            TextureMode::Mipmap => {
                let level = self.level(width);
                self.texture.trilinear(st.x, st.y, level, self.wrap)
            }
            _ => self.texture.bilinear(st.x, st.y, self.wrap),
        }
    }

    /// The map's height and slope (h, ∂h/∂s, ∂h/∂t) at (u, v), as [`MapRef::lookup`] reads.
    #[inline]
    pub fn height(&self, uv: Vec2, width: f32, mode: TextureMode) -> [f32; 3] {
        let st = uv * self.scale + self.offset;
        let level = match mode {
            TextureMode::Mipmap => self.level(width),
            _ => 0.0,
        };
        self.texture.height(st.x, st.y, level, self.wrap)
    }

    /// True when `other` reads the same texture the same way.
    fn same(&self, other: &MapRef) -> bool {
        Arc::ptr_eq(&self.texture, &other.texture)
            && (self.scale, self.offset, self.wrap) == (other.scale, other.offset, other.wrap)
    }

    /// The map's RGB at (u, v), as a colour.
    #[inline]
    fn rgb(&self, uv: Vec2, width: f32, mode: TextureMode) -> Vec3 {
        let [r, g, b, _] = self.lookup(uv, width, mode);
        Vec3::new(r, g, b)
    }

    /// The mean of the map's RGB at (u, v): a scalar map's value.
    #[inline]
    fn scalar(&self, uv: Vec2, width: f32, mode: TextureMode) -> f32 {
        let [r, g, b, _] = self.lookup(uv, width, mode);
        (r + g + b) / 3.0
    }

    /// A cut-out's alpha at (u, v): the alpha channel, or the RGB mean of an image without one,
    /// read bilinearly in the full image.
    pub fn alpha(&self, uv: Vec2) -> f32 {
        let st = uv * self.scale + self.offset;
        let [r, g, b, a] = self.texture.bilinear(st.x, st.y, self.wrap);
        if self.texture.has_alpha {
            a
        } else {
            (r + g + b) / 3.0
        }
    }
}

/// Every map a material has.
#[derive(Clone, Debug, Default)]
pub struct MaterialMaps {
    /// Ambient colour.
    pub ka: Option<MapRef>,
    /// Diffuse colour.
    pub kd: Option<MapRef>,
    /// Specular colour.
    pub ks: Option<MapRef>,
    /// Emission.
    pub ke: Option<MapRef>,
    /// Shininess.
    pub ns: Option<MapRef>,
    /// Cut-out alpha.
    pub alpha: Option<MapRef>,
    /// Heights.
    pub bump: Option<MapRef>,
    /// Heights are the map's values times this.
    pub bump_scale: f32,
    /// True when ka follows kd (the material gave neither ka nor an ambient map).
    pub ka_follows_kd: bool,
}

impl MaterialMaps {
    /// True when the maps change the shading (colour, shininess or normal); a cut-out alone does
    /// not.
    pub fn shade(&self) -> bool {
        [&self.ka, &self.kd, &self.ks, &self.ke, &self.ns, &self.bump]
            .iter()
            .any(|m| m.is_some())
    }

    /// Whether the surface is there at (u, v): false in a cut-out's holes.
    pub fn present(&self, uv: Vec2) -> bool {
        self.alpha.as_ref().is_none_or(|a| a.alpha(uv) >= 0.5)
    }
}

/// A hit's material after its maps, and its shading normal after the bump map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Textured {
    pub ka: Vec3,
    pub kd: Vec3,
    pub ks: Vec3,
    pub ke: Vec3,
    pub ns: f32,
    pub normal: Vec3,
}

/// What a hit reads of its maps: where it is in texture space, how wide its ray cone is there
/// (world units), the ray's direction and the hit's normals.
pub(crate) struct Lookup {
    pub frame: UvFrame,
    pub cone_width: f32,
    pub direction: Vec3,
    pub geometric: Vec3,
    pub shading: Vec3,
}

/// The footprint's width in (u, v) units (the module's formula).
pub(crate) fn footprint(at: &Lookup) -> f32 {
    let cos = at.geometric.dot(at.direction).abs().max(1e-4);
    at.cone_width / cos * at.frame.uv_per_length
}

/// The module's rules applied to material `m` at a hit.
pub(crate) fn textured(
    maps: &MaterialMaps,
    m: &Material,
    at: &Lookup,
    mode: TextureMode,
) -> Textured {
    let uv = at.frame.uv;
    let width = footprint(at);
    let colour =
        |map: &Option<MapRef>, k: Vec3| map.as_ref().map_or(k, |t| k * t.rgb(uv, width, mode));
    let kd_map = maps.kd.as_ref().map(|t| t.rgb(uv, width, mode));
    let kd = kd_map.map_or(m.kd, |c| m.kd * c);
    let ka = match (&maps.ka, maps.ka_follows_kd) {
        // The same image read the same way as kd's (as MTL files often have it): its value.
        (Some(t), _) if maps.kd.as_ref().is_some_and(|d| d.same(t)) => m.ka * kd_map.unwrap(),
        (Some(t), _) => m.ka * t.rgb(uv, width, mode),
        (None, true) => kd_map.map_or(m.ka, |c| m.ka * c),
        (None, false) => m.ka,
    };
    let ns = maps
        .ns
        .as_ref()
        .map_or(m.ns, |t| m.ns * t.scalar(uv, width, mode));
    let normal = match &maps.bump {
        Some(b) => bumped(b, maps.bump_scale, at, width, mode),
        None => at.shading,
    };
    Textured {
        ka,
        kd,
        ks: colour(&maps.ks, m.ks),
        ke: colour(&maps.ke, m.ke),
        ns,
        normal,
    }
}

/// The shading normal after the bump map `b` (the module's formula).
fn bumped(b: &MapRef, scale: f32, at: &Lookup, width: f32, mode: TextureMode) -> Vec3 {
    let [_, ds, dt] = b.height(at.frame.uv, width, mode);
    let dhdu = scale * b.scale.x * ds;
    let dhdv = scale * b.scale.y * dt;
    let n = at.shading;
    // The frame turned into the shading normal's plane, so that a flat map leaves N as it is.
    let (su, sv) = (at.frame.dpdu, at.frame.dpdv);
    let dpdu = su - n * n.dot(su) + dhdu * n;
    let dpdv = sv - n * n.dot(sv) + dhdv * n;
    match dpdu.cross(dpdv).try_normalize() {
        Some(b) if b.dot(n) < 0.0 => -b,
        Some(b) => b,
        None => n,
    }
}
