//! The pinhole camera: rays from the eye through a virtual screen at unit distance whose half
//! height is tan(fov/2). Image rows run top to bottom and x runs to the right of the view
//! direction (along forward × up), as in OpenGL's gluLookAt and gluPerspective.

use geometry::{Ray, RayPacket};
use glam::Vec3;
use lanes::{Float, V3, v3};
use wide::f32x16;

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half_fov: f32,
}

impl Camera {
    /// A camera at `eye` looking at `target`; `None` if the eye is at the target, `up` is
    /// parallel to the view direction, or the field of view is outside (0°, 180°).
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, fov_degrees: f32) -> Option<Self> {
        let forward = (target - eye).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        (fov_degrees > 0.0 && fov_degrees < 180.0).then(|| Camera {
            eye,
            forward,
            right,
            up,
            tan_half_fov: (fov_degrees.to_radians() * 0.5).tan(),
        })
    }

    /// World to camera space (x right, y up, looking down −z), as gluLookAt makes it.
    pub fn world_to_camera(&self) -> glam::Mat4 {
        use glam::Vec4;
        let (r, u, f, e) = (self.right, self.up, self.forward, self.eye);
        glam::Mat4::from_cols(
            Vec4::new(r.x, u.x, -f.x, 0.0),
            Vec4::new(r.y, u.y, -f.y, 0.0),
            Vec4::new(r.z, u.z, -f.z, 0.0),
            Vec4::new(-r.dot(e), -u.dot(e), f.dot(e), 1.0),
        )
    }

    /// A ray cone's spread angle for an image `height` pixels high: the angle one pixel
    /// subtends at the centre of the screen, 2·tan(fov/2)/height (ray cones' γ).
    pub fn pixel_spread(&self, height: u32) -> f32 {
        2.0 * self.tan_half_fov / height as f32
    }

    /// The vertical field of view in radians.
    pub fn fov_y(&self) -> f32 {
        2.0 * self.tan_half_fov.atan()
    }

    /// The ray through image position (x, y) in pixels (continuous: the centre of pixel (i, j)
    /// is (i + 0.5, j + 0.5)) of a `width` × `height` image; the direction is unit length.
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> Ray {
        self.raster(width, height).ray(x, y)
    }

    /// The camera's rays for a `width` × `height` image, with the per-image factors worked out
    /// once: the direction through (x, y) is unit(corner + x·step_x + y·step_y).
    pub fn raster(&self, width: u32, height: u32) -> Raster {
        let (w, h) = (width as f32, height as f32);
        let (half_w, half_h) = (self.tan_half_fov * w / h, self.tan_half_fov);
        Raster {
            eye: self.eye,
            corner: self.forward - self.right * half_w + self.up * half_h,
            step_x: self.right * (2.0 * half_w / w),
            step_y: self.up * (-2.0 * half_h / h),
        }
    }
}

/// A camera's rays for one image size: screen position (x, y) in pixels to a unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Raster {
    eye: Vec3,
    corner: Vec3,
    step_x: Vec3,
    step_y: Vec3,
}

impl Raster {
    /// The unit directions through image positions (x, y) in pixels, one or sixteen at once:
    /// unit(corner + x·step_x + y·step_y).
    #[inline(always)]
    pub fn directions<F: Float>(&self, x: F, y: F) -> V3<F> {
        let s = F::splat;
        let d = std::array::from_fn(|a| {
            s(self.corner[a]) + s(self.step_x[a]) * x + s(self.step_y[a]) * y
        });
        v3::normalize(&d)
    }

    /// The ray through image position (x, y) in pixels, unit direction.
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        Ray::new(self.eye, Vec3::from_array(self.directions(x, y)))
    }

    /// The rays through the first `len` of sixteen image positions `(x[k], y[k])`, as a
    /// [`RayPacket`] (in structure-of-arrays form, handed to the BVH as they are).
    pub fn packet(&self, x: &[f32; 16], y: &[f32; 16], len: usize) -> RayPacket {
        let d = self.directions(f32x16::new(*x), f32x16::new(*y));
        RayPacket::from_origin(self.eye, v3::arrays(&d), len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_at_the_target_and_corners_follow_the_fov() {
        let c = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 90.0).unwrap();
        assert!((c.ray(50.0, 50.0, 100, 100).direction - -Vec3::Z).length() < 1e-6);
        // Top edge centre: 45° up. Right edge centre: 45° right (+x when looking down −z).
        let top = c.ray(50.0, 0.0, 100, 100).direction;
        assert!((top - Vec3::new(0.0, 1.0, -1.0).normalize()).length() < 1e-6);
        let right = c.ray(100.0, 50.0, 100, 100).direction;
        assert!((right - Vec3::new(1.0, 0.0, -1.0).normalize()).length() < 1e-6);
        assert!(Camera::look_at(Vec3::ZERO, Vec3::ZERO, Vec3::Y, 40.0).is_none());
        assert!(Camera::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y, 40.0).is_none());
        assert!(Camera::look_at(Vec3::ZERO, Vec3::X, Vec3::Y, 180.0).is_none());
    }

    #[test]
    fn a_packets_rays_are_the_unit_directions_through_their_positions() {
        let c = Camera::look_at(
            Vec3::new(1.0, 2.0, 5.0),
            Vec3::new(-0.3, 0.1, 0.0),
            Vec3::Y,
            40.0,
        )
        .unwrap();
        let raster = c.raster(1023, 517);
        for base in [0.0f32, 0.37, 511.5, 1022.99] {
            let x = std::array::from_fn(|k| base + k as f32 * 0.731);
            let y = std::array::from_fn(|k| (base * 0.5 + k as f32 * 3.17) % 517.0);
            let packet = raster.packet(&x, &y, 16);
            assert_eq!(packet.len, 16);
            for k in 0..16 {
                // The pinhole in f64: forward + (2x/W − 1)·tan·W/H·right + (1 − 2y/H)·tan·up.
                let (w, h) = (1023.0f64, 517.0f64);
                let t = c.tan_half_fov as f64;
                let sx = (2.0 * x[k] as f64 / w - 1.0) * t * w / h;
                let sy = (1.0 - 2.0 * y[k] as f64 / h) * t;
                let want = (c.forward.as_dvec3() + c.right.as_dvec3() * sx + c.up.as_dvec3() * sy)
                    .normalize();
                let out = packet.ray(k);
                assert_eq!(out.origin, c.eye);
                assert!(
                    (out.direction.as_dvec3() - want).length() < 1e-6,
                    "lane {k}"
                );
                let one = raster.ray(x[k], y[k]).direction;
                assert_eq!(one, out.direction);
            }
        }
    }
}
