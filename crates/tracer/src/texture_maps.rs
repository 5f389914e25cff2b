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
//! - normal map (tangent space, OpenGL's convention, as Blender bakes them): n = 2·rgb − 1
//!   read linear at the footprint, N' = normalize(n_x·T + n_y·B + n_z·N) turned to N's side,
//!   with T = ∂p/∂u in N's tangent plane and B = ∂p/∂v in that plane made orthogonal to T
//!   (each unit), so green points along +v; it takes the place of a bump map where both are
//!   given;
//! - alpha (cut-outs): where map_d reads below ½ (its alpha channel if it has one, else its RGB
//!   mean, bilinearly in the full image) the surface is not there.

use crate::settings::TextureMode;
use crate::texture::{Texture, Wrap};
use crate::texture_simd;
use glam::{Vec2, Vec3};
use lanes::{Float, V3, v3};
use lighting::Material;
use std::collections::HashMap;
use std::sync::Arc;
use wide::f32x16;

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
    /// The pyramid levels footprints `width` wide in (u, v) units read: log2 of their widths
    /// in (s, t), width·√|scale_u·scale_v|, in texels.
    #[inline(always)]
    pub(crate) fn level16(&self, width: f32x16) -> f32x16 {
        let stretch = (self.scale.x * self.scale.y).abs().sqrt();
        texture_simd::log2(width * f32x16::splat(stretch * self.texture.texels_across()))
    }

    /// True when `other` reads a texture of the same size the same way (so at the same
    /// places: a colour map and its bump map, as MTL files pair them).
    fn same_places(&self, other: &MapRef) -> bool {
        self.texture.size() == other.texture.size()
            && (self.scale, self.offset, self.wrap) == (other.scale, other.offset, other.wrap)
    }

    /// True when `other` reads the same texture the same way.
    fn same(&self, other: &MapRef) -> bool {
        Arc::ptr_eq(&self.texture, &other.texture)
            && (self.scale, self.offset, self.wrap) == (other.scale, other.offset, other.wrap)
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
    /// A tangent-space normal map (it takes the place of the bump map where both are given).
    pub normal: Option<MapRef>,
    /// True when ka follows kd (the material gave neither ka nor an ambient map).
    pub ka_follows_kd: bool,
}

impl MaterialMaps {
    /// True when the maps change the shading (colour, shininess or normal); a cut-out alone does
    /// not.
    pub fn shade(&self) -> bool {
        [
            &self.ka,
            &self.kd,
            &self.ks,
            &self.ke,
            &self.ns,
            &self.bump,
            &self.normal,
        ]
        .iter()
        .any(|m| m.is_some())
    }

    /// Whether the surface is there at (u, v): false in a cut-out's holes.
    pub fn present(&self, uv: Vec2) -> bool {
        self.alpha.as_ref().is_none_or(|a| a.alpha(uv) >= 0.5)
    }
}

/// Gives each material whose colour map and bump map are read at the same places
/// ([`MapRef::same_places`]) a colour map that holds the heights too
/// ([`Texture::with_heights`]): one load a tap for both. Its other colour maps of the same
/// image (ka, ks, ke: RGB only) read the new texture too, so the old one is not kept for them;
/// the bump map and a cut-out map keep theirs. Materials that share maps share the new texture.
pub(crate) fn pair_heights(maps: &mut [Option<Arc<MaterialMaps>>]) {
    let key = |t: &Arc<Texture>| Arc::as_ptr(t) as usize;
    let mut made: HashMap<(usize, usize), Option<Arc<Texture>>> = HashMap::new();
    for m in maps.iter_mut().flatten() {
        let (Some(kd), Some(bump)) = (&m.kd, &m.bump) else {
            continue;
        };
        if !kd.same_places(bump) || kd.texture.heights_in_alpha {
            continue;
        }
        let old = kd.texture.clone();
        let both = made
            .entry((key(&old), key(&bump.texture)))
            .or_insert_with(|| Texture::with_heights(&old, &bump.texture).map(Arc::new));
        let Some(both) = both else {
            continue;
        };
        let mut paired = (**m).clone();
        for map in [
            &mut paired.kd,
            &mut paired.ka,
            &mut paired.ks,
            &mut paired.ke,
        ]
        .into_iter()
        .flatten()
        {
            if Arc::ptr_eq(&map.texture, &old) {
                map.texture = both.clone();
            }
        }
        *m = Arc::new(paired);
    }
}

/// The distinct textures `maps` read: how many, and their bytes.
pub(crate) fn texture_bytes(maps: &[Option<Arc<MaterialMaps>>]) -> (usize, usize) {
    let mut seen = std::collections::HashSet::new();
    let mut bytes = 0;
    for m in maps.iter().flatten() {
        let all = [
            &m.ka, &m.kd, &m.ks, &m.ke, &m.ns, &m.alpha, &m.bump, &m.normal,
        ];
        for t in all.into_iter().flatten() {
            if seen.insert(Arc::as_ptr(&t.texture)) {
                bytes += t.texture.bytes();
            }
        }
    }
    (seen.len(), bytes)
}

/// A hit's material after its maps, and its shading normal after the bump map (the oracle's).
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Textured {
    pub ka: Vec3,
    pub kd: Vec3,
    pub ks: Vec3,
    pub ke: Vec3,
    pub ns: f32,
    pub normal: Vec3,
}

/// Sixteen lanes' hits on one material, as the maps read them: texture coordinates, the
/// footprint's width in (u, v) units (the module's formula), the shading normal and the
/// triangles' texture frames.
pub(crate) struct LaneLookup {
    pub uv: [f32x16; 2],
    pub width: f32x16,
    pub shading: V3<f32x16>,
    pub dpdu: V3<f32x16>,
    pub dpdv: V3<f32x16>,
}

/// A material's values after its maps for the lanes of `mask`, one row per channel.
pub(crate) struct LaneMaterial {
    pub ka: V3<f32x16>,
    pub kd: V3<f32x16>,
    pub ks: V3<f32x16>,
    pub ke: V3<f32x16>,
    pub ns: f32x16,
    pub normal: V3<f32x16>,
}

impl MapRef {
    /// The lookups of the lanes of `mask` at `at`'s coordinates and footprints.
    fn lookup16(&self, at: &LaneLookup, mode: TextureMode, mask: u32) -> [f32x16; 4] {
        let (s, t, level) = self.place16(at, mode);
        texture_simd::trilinear(&self.texture, (s, t), level, self.wrap, mask)
    }

    /// (s, t) and the pyramid level of sixteen lookups.
    #[inline(always)]
    fn place16(&self, at: &LaneLookup, mode: TextureMode) -> (f32x16, f32x16, f32x16) {
        let s = at.uv[0] * f32x16::splat(self.scale.x) + f32x16::splat(self.offset.x);
        let t = at.uv[1] * f32x16::splat(self.scale.y) + f32x16::splat(self.offset.y);
        let level = match mode {
            TextureMode::Mipmap => self.level16(at.width),
            _ => f32x16::ZERO,
        };
        (s, t, level)
    }

    /// The map's RGB for the lanes of `mask`.
    fn rgb16(&self, at: &LaneLookup, mode: TextureMode, mask: u32) -> V3<f32x16> {
        let [r, g, b, _] = self.lookup16(at, mode, mask);
        [r, g, b]
    }
}

/// Each channel of `k` times the map's (k where there is no map).
fn times(k: Vec3, map: Option<&V3<f32x16>>) -> V3<f32x16> {
    let k = v3::splat(k);
    map.map_or(k, |m| v3::mul(&k, m))
}

/// The module's rules applied to material `m` at the lanes of `mask`.
#[inline(always)]
pub(crate) fn textured16(
    maps: &MaterialMaps,
    m: &Material,
    at: &LaneLookup,
    mode: TextureMode,
    mask: u32,
) -> LaneMaterial {
    // A bump map read where the colour map is read shares its placement.
    let (kd_map, slopes) = match (&maps.kd, &maps.bump) {
        (Some(kd), Some(b)) if kd.same_places(b) => {
            let (s, t, level) = kd.place16(at, mode);
            let ([r, g, bl, _], h) = if kd.texture.heights_in_alpha {
                // The colour map holds the heights too ([`pair_heights`]).
                texture_simd::trilinear_rgbh(&kd.texture, (s, t), level, kd.wrap, mask)
            } else {
                texture_simd::trilinear_with_heights(
                    &kd.texture,
                    &b.texture,
                    (s, t),
                    level,
                    kd.wrap,
                    mask,
                )
            };
            (Some([r, g, bl]), Some(h))
        }
        (kd, _) => (kd.as_ref().map(|t| t.rgb16(at, mode, mask)), None),
    };
    let ka = match (&maps.ka, maps.ka_follows_kd) {
        // The same image read the same way as kd's (as MTL files often have it): its value.
        (Some(t), _) if maps.kd.as_ref().is_some_and(|d| d.same(t)) => times(m.ka, kd_map.as_ref()),
        (Some(t), _) => times(m.ka, Some(&t.rgb16(at, mode, mask))),
        (None, true) => times(m.ka, kd_map.as_ref()),
        (None, false) => v3::splat(m.ka),
    };
    let colour = |map: &Option<MapRef>, k: Vec3| match map {
        Some(t) => times(k, Some(&t.rgb16(at, mode, mask))),
        None => v3::splat(k),
    };
    let ns = match &maps.ns {
        Some(t) => {
            let [r, g, b, _] = t.lookup16(at, mode, mask);
            f32x16::splat(m.ns) * ((r + g + b) / f32x16::splat(3.0))
        }
        None => f32x16::splat(m.ns),
    };
    let normal = match (&maps.normal, &maps.bump) {
        (Some(map), _) => normal_mapped16(map.rgb16(at, mode, mask), at),
        (None, Some(b)) => {
            let [_, ds, dt] = slopes.unwrap_or_else(|| {
                let (s, t, level) = b.place16(at, mode);
                texture_simd::trilinear_heights(&b.texture, (s, t), level, b.wrap, mask)
            });
            bumped16(b, maps.bump_scale, at, (ds, dt))
        }
        (None, None) => at.shading,
    };
    LaneMaterial {
        ka,
        kd: times(m.kd, kd_map.as_ref()),
        ks: colour(&maps.ks, m.ks),
        ke: colour(&maps.ke, m.ke),
        ns,
        normal,
    }
}

/// a × b, lane by lane.
fn cross(a: &V3<f32x16>, b: &V3<f32x16>) -> V3<f32x16> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `d` less its part along `n`: brought into the plane `n` is normal to, lane by lane.
#[inline(always)]
fn in_plane(n: &V3<f32x16>, d: &V3<f32x16>) -> V3<f32x16> {
    v3::sub(d, &v3::scale(n, v3::dot(n, d)))
}

/// `c` made unit (`n` where it has no length) and turned to `n`'s side.
#[inline(always)]
fn unit_beside(c: &V3<f32x16>, n: &V3<f32x16>) -> V3<f32x16> {
    let unit = v3::normalize_or(c, n);
    let behind = v3::dot(&unit, n).lt(f32x16::ZERO);
    v3::select(behind, &v3::neg(&unit), &unit)
}

/// The shading normals a tangent-space normal map gives, from its RGB `rgb` (the module's
/// formula).
fn normal_mapped16(rgb: V3<f32x16>, at: &LaneLookup) -> V3<f32x16> {
    let n = &at.shading;
    let (one, two) = (f32x16::ONE, f32x16::splat(2.0));
    let [x, y, z] = rgb.map(|c| c * two - one);
    // T: ∂p/∂u in N's plane, made unit; B: ∂p/∂v in the plane of N and T's normal, made unit.
    let none = [f32x16::ZERO; 3];
    let t = v3::normalize_or(&in_plane(n, &at.dpdu), &none);
    let b = v3::normalize_or(&in_plane(&t, &in_plane(n, &at.dpdv)), &none);
    let c = v3::add(
        &v3::add(&v3::scale(&t, x), &v3::scale(&b, y)),
        &v3::scale(n, z),
    );
    // A normal turned behind the surface (a map's z below 0) is turned back to N's side.
    unit_beside(&c, n)
}

/// The shading normals after the bump map `b`, whose slopes along s and t are `(ds, dt)` (the
/// module's formula).
fn bumped16(b: &MapRef, scale: f32, at: &LaneLookup, (ds, dt): (f32x16, f32x16)) -> V3<f32x16> {
    let dhdu = f32x16::splat(scale * b.scale.x) * ds;
    let dhdv = f32x16::splat(scale * b.scale.y) * dt;
    let n = &at.shading;
    // The frame turned into the shading normal's plane, so that a flat map leaves N as it is.
    let tangent = |d: &V3<f32x16>, dh: f32x16| v3::add(&in_plane(n, d), &v3::scale(n, dh));
    let c = cross(&tangent(&at.dpdu, dhdu), &tangent(&at.dpdv, dhdv));
    unit_beside(&c, n)
}
