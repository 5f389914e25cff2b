//! Each triangle's texture frame, worked out once per scene ([`frames_of`], with
//! [`geometry::UvFrame`]'s formulas sixteen triangles at once) and kept as one 64-byte record:
//! its corners' (u, v), ∂p/∂u, ∂p/∂v and (u, v) units per unit of length, so that a hit reads
//! one cache line instead of its triangle's record, three positions and three (u, v).
//! [`frame_rows`] turns sixteen hits' records into rows, one per field: an 8 × 8 transpose of
//! the records' two halves where AVX is there, a loop of loads otherwise; the same values.

use geometry::PACKET;
use glam::Vec3;
use lanes::{Float, V3, lanes, v3};
use wide::f32x16;

/// A triangle's texture frame: its corners' (u, v), ∂p/∂u, ∂p/∂v and (u, v) units per unit of
/// length, in one cache line (the module's record: fields 0–5, 6–8, 9–11 and 12 of sixteen).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(crate) struct TriangleFrame {
    uv: [[f32; 2]; 3],
    dpdu: [f32; 3],
    dpdv: [f32; 3],
    per_length: f32,
}

/// A scene's triangle frames, worked out once (at load, or when first asked for).
#[derive(Debug, Default)]
pub struct TriangleFrames(pub(crate) std::sync::OnceLock<Vec<TriangleFrame>>);

/// The texture frames of every triangle of `scene`'s geometry, sixteen at a time through the
/// formulas of [`frame16`].
pub(crate) fn frames_of(scene_geometry: &geometry::SceneGeometry) -> Vec<TriangleFrame> {
    let g = scene_geometry;
    let n = g.triangles.len();
    let mut frames = vec![TriangleFrame::default(); n];
    for (chunk, out) in frames.chunks_mut(PACKET).enumerate() {
        let first = chunk * PACKET;
        let mask = lanes::mask::first(out.len());
        let (mut p, mut t) = ([[[0.0f32; PACKET]; 3]; 3], [[[0.0f32; PACKET]; 2]; 3]);
        for k in lanes(mask) {
            let info = &g.triangles[first + k];
            for (c, &v) in info.vertices.iter().enumerate() {
                let q = g.positions[v as usize];
                (p[c][0][k], p[c][1][k], p[c][2][k]) = (q.x, q.y, q.z);
                if info.textured {
                    let uv = g.uvs[v as usize];
                    (t[c][0][k], t[c][1][k]) = (uv.x, uv.y);
                }
            }
        }
        let corners = t.map(|r| r.map(f32x16::new));
        let (dpdu, dpdv, per_length) = frame16(p.map(|r| v3::rows(&r)), &corners, mask);
        let (u, v, per_length) = (v3::arrays(&dpdu), v3::arrays(&dpdv), per_length.to_array());
        for (k, f) in out.iter_mut().enumerate() {
            *f = TriangleFrame {
                uv: std::array::from_fn(|c| [t[c][0][k], t[c][1][k]]),
                dpdu: [u[0][k], u[1][k], u[2][k]],
                dpdv: [v[0][k], v[1][k], v[2][k]],
                per_length: per_length[k],
            };
        }
    }
    frames
}

/// Sixteen triangles' texture frames from their corners' positions and (u, v)
/// ([`geometry::UvFrame`]'s formulas): ∂p/∂u, ∂p/∂v (a frame around the normal where the
/// corners' (u, v) give none) and the (u, v) units per unit of length.
fn frame16(
    [p0, p1, p2]: [V3<f32x16>; 3],
    [t0, t1, t2]: &[[f32x16; 2]; 3],
    mask: u32,
) -> (V3<f32x16>, V3<f32x16>, f32x16) {
    let (d02, d12) = (
        [t0[0] - t2[0], t0[1] - t2[1]],
        [t1[0] - t2[0], t1[1] - t2[1]],
    );
    let (dp02, dp12) = (v3::sub(&p0, &p2), v3::sub(&p1, &p2));
    let det = d02[0] * d12[1] - d02[1] * d12[0];
    let e1 = v3::sub(&p1, &p0);
    let e2 = v3::sub(&p2, &p0);
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let area = v3::dot(&n, &n).sqrt();
    let finite = det.is_finite();
    let ok = det.abs().gt(f32x16::splat(1e-12)) & finite;
    let inv = f32x16::ONE / det;
    let mut dpdu = v3::scale(
        &v3::sub(&v3::scale(&dp02, d12[1]), &v3::scale(&dp12, d02[1])),
        inv,
    );
    let mut dpdv = v3::scale(
        &v3::sub(&v3::scale(&dp12, d02[0]), &v3::scale(&dp02, d12[0])),
        inv,
    );
    let flat = !f32x16::bits(ok) & mask;
    if flat != 0 {
        // No texture frame (no coordinates, or corners sharing one): a frame around the normal.
        let (mut u, mut v) = (v3::arrays(&dpdu), v3::arrays(&dpdv));
        for k in lanes(flat) {
            let normal = v3::lane(&n, k).normalize_or(Vec3::Z);
            let (a, b) = normal.any_orthonormal_pair();
            (u[0][k], u[1][k], u[2][k]) = (a.x, a.y, a.z);
            (v[0][k], v[1][k], v[2][k]) = (b.x, b.y, b.z);
        }
        (dpdu, dpdv) = (v3::rows(&u), v3::rows(&v));
    }
    let has_area = area.gt(f32x16::ZERO) & finite;
    let per_length = f32x16::select(has_area, (det.abs() / area).sqrt(), f32x16::ZERO);
    (dpdu, dpdv, per_length)
}

/// The fields of a record as rows: row j is field j of every lane (0–5 the corners' (u, v),
/// 6–8 ∂p/∂u, 9–11 ∂p/∂v, 12 the units per length), zero in the lanes outside `mask`.
pub(crate) type FrameRows = [f32x16; 13];

/// A record of zeros, read by the lanes outside the mask.
static NO_FRAME: TriangleFrame = TriangleFrame {
    uv: [[0.0; 2]; 3],
    dpdu: [0.0; 3],
    dpdv: [0.0; 3],
    per_length: 0.0,
};

/// The records of the triangles of the lanes of `mask`, as rows.
#[inline(always)]
pub(crate) fn frame_rows(
    frames: &[TriangleFrame],
    triangle: &[u32; PACKET],
    mask: u32,
) -> FrameRows {
    // Each lane's record found once (both halves of it are read).
    let records = records(frames, triangle, mask);
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        transposed(&records)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        one_by_one(&records)
    }
}

/// The records of the triangles of the lanes of `mask`, [`NO_FRAME`] in the others.
#[inline(always)]
fn records<'f>(
    frames: &'f [TriangleFrame],
    triangle: &[u32; PACKET],
    mask: u32,
) -> [&'f TriangleFrame; PACKET] {
    std::array::from_fn(|k| {
        if mask & (1 << k) != 0 {
            &frames[triangle[k] as usize]
        } else {
            &NO_FRAME
        }
    })
}

/// The record's sixteen floats (the last three zero).
#[inline(always)]
fn floats(f: &TriangleFrame) -> [f32; 16] {
    let mut x = [0.0f32; 16];
    for c in 0..3 {
        (x[2 * c], x[2 * c + 1]) = (f.uv[c][0], f.uv[c][1]);
        (x[6 + c], x[9 + c]) = (f.dpdu[c], f.dpdv[c]);
    }
    x[12] = f.per_length;
    x
}

/// [`frame_rows`] lane by lane.
#[cfg_attr(all(target_arch = "x86_64", target_feature = "avx"), allow(dead_code))]
#[inline(always)]
fn one_by_one(records: &[&TriangleFrame; PACKET]) -> FrameRows {
    let mut rows = [[0.0f32; PACKET]; 13];
    for (k, record) in records.iter().enumerate() {
        for (row, v) in rows.iter_mut().zip(floats(record)) {
            row[k] = v;
        }
    }
    rows.map(f32x16::new)
}

/// [`frame_rows`] by AVX: each half of the lanes' records loaded as eight rows of eight floats
/// and transposed (unpack, shuffle, lane permute), twice; the rows stay in registers.
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
#[inline(always)]
fn transposed(records: &[&TriangleFrame; PACKET]) -> FrameRows {
    use std::arch::x86_64::*;
    let halves: [[[__m256; 8]; 2]; 2] = std::array::from_fn(|half| {
        std::array::from_fn(|part| {
            // SAFETY: the build targets AVX (this function's cfg); each load reads eight of the
            // sixteen floats of a live record, 64-byte aligned (`repr(C, align(64))`: thirteen
            // fields, then padding that is read but not kept).
            let r: [__m256; 8] = std::array::from_fn(|k| unsafe {
                let at = std::ptr::from_ref(records[8 * half + k]).cast::<f32>();
                _mm256_load_ps(at.add(8 * part))
            });
            // SAFETY: register arithmetic only, on a build that targets AVX.
            unsafe { transpose8(r) }
        })
    });
    std::array::from_fn(|field| {
        let (part, j) = (field / 8, field % 8);
        // SAFETY: an `f32x16` is two registers of eight floats, lanes 0–7 then 8–15.
        unsafe {
            std::mem::transmute::<[__m256; 2], f32x16>([halves[0][part][j], halves[1][part][j]])
        }
    })
}

/// An 8 × 8 transpose: row j of the result is element j of each input.
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
#[inline(always)]
unsafe fn transpose8(r: [std::arch::x86_64::__m256; 8]) -> [std::arch::x86_64::__m256; 8] {
    use std::arch::x86_64::*;
    // SAFETY: the caller's: the build targets AVX.
    unsafe {
        let t: [__m256; 8] = [
            _mm256_unpacklo_ps(r[0], r[1]),
            _mm256_unpackhi_ps(r[0], r[1]),
            _mm256_unpacklo_ps(r[2], r[3]),
            _mm256_unpackhi_ps(r[2], r[3]),
            _mm256_unpacklo_ps(r[4], r[5]),
            _mm256_unpackhi_ps(r[4], r[5]),
            _mm256_unpacklo_ps(r[6], r[7]),
            _mm256_unpackhi_ps(r[6], r[7]),
        ];
        let u: [__m256; 8] = [
            _mm256_shuffle_ps::<0x44>(t[0], t[2]),
            _mm256_shuffle_ps::<0xEE>(t[0], t[2]),
            _mm256_shuffle_ps::<0x44>(t[1], t[3]),
            _mm256_shuffle_ps::<0xEE>(t[1], t[3]),
            _mm256_shuffle_ps::<0x44>(t[4], t[6]),
            _mm256_shuffle_ps::<0xEE>(t[4], t[6]),
            _mm256_shuffle_ps::<0x44>(t[5], t[7]),
            _mm256_shuffle_ps::<0xEE>(t[5], t[7]),
        ];
        [
            _mm256_permute2f128_ps::<0x20>(u[0], u[4]),
            _mm256_permute2f128_ps::<0x20>(u[1], u[5]),
            _mm256_permute2f128_ps::<0x20>(u[2], u[6]),
            _mm256_permute2f128_ps::<0x20>(u[3], u[7]),
            _mm256_permute2f128_ps::<0x31>(u[0], u[4]),
            _mm256_permute2f128_ps::<0x31>(u[1], u[5]),
            _mm256_permute2f128_ps::<0x31>(u[2], u[6]),
            _mm256_permute2f128_ps::<0x31>(u[3], u[7]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_records_become_rows_as_one_by_one_loads_give() {
        let frames: Vec<TriangleFrame> = (0..40)
            .map(|i| {
                let x = |j: usize| (i * 16 + j) as f32 * 0.5 - 3.0;
                TriangleFrame {
                    uv: [[x(0), x(1)], [x(2), x(3)], [x(4), x(5)]],
                    dpdu: [x(6), x(7), x(8)],
                    dpdv: [x(9), x(10), x(11)],
                    per_length: x(12),
                }
            })
            .collect();
        let triangle = std::array::from_fn(|k| (k as u32 * 7 + 3) % 40);
        for mask in [0xffff, 0b1001_0110_0000_1111, 1 << 9] {
            let rows = frame_rows(&frames, &triangle, mask).map(|r| r.to_array());
            for k in 0..PACKET {
                let want = if mask & (1 << k) != 0 {
                    floats(&frames[triangle[k] as usize])
                } else {
                    [0.0; 16]
                };
                for (j, row) in rows.iter().enumerate() {
                    assert_eq!(row[k].to_bits(), want[j].to_bits(), "lane {k} field {j}");
                }
            }
            let one = one_by_one(&records(&frames, &triangle, mask)).map(|r| r.to_array());
            assert_eq!(one, rows);
        }
    }
}
