//! Placement of an object: p' = T · R · S · p, scale first, then rotation (about x, then y, then
//! z, in degrees), then translation. Normals transform by the inverse transpose of the linear part.

use glam::{Affine3A, EulerRot, Mat3, Quat, Vec3};

/// An affine placement built from translation, rotation (degrees, XYZ order) and scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation added last.
    pub translate: Vec3,
    /// Rotation in degrees about x, then y, then z.
    pub rotate_degrees: Vec3,
    /// Per-axis scale applied first.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translate: Vec3::ZERO,
            rotate_degrees: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    /// The identity placement.
    pub fn identity() -> Self {
        Self::default()
    }

    /// A pure translation.
    pub fn translation(t: Vec3) -> Self {
        Transform {
            translate: t,
            ..Self::default()
        }
    }

    /// The rotation as a quaternion (x first, then y, then z).
    fn rotation(&self) -> Quat {
        let r = self.rotate_degrees * std::f32::consts::PI / 180.0;
        Quat::from_euler(EulerRot::ZYX, r.z, r.y, r.x)
    }

    /// The affine matrix T · R · S.
    pub fn matrix(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation(), self.translate)
    }

    /// The matrix that carries normals: the inverse transpose of the linear part.
    pub fn normal_matrix(&self) -> Mat3 {
        Mat3::from(self.matrix().matrix3).inverse().transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_then_rotate_then_translate() {
        let t = Transform {
            translate: Vec3::new(1.0, 2.0, 3.0),
            rotate_degrees: Vec3::new(0.0, 0.0, 90.0),
            scale: Vec3::new(2.0, 1.0, 1.0),
        };
        // x=1 scaled to 2, rotated 90° about z to (0,2,0), then translated.
        let p = t.matrix().transform_point3(Vec3::X);
        assert!((p - Vec3::new(1.0, 4.0, 3.0)).length() < 1e-5, "{p}");
    }

    #[test]
    fn normals_stay_perpendicular_under_non_uniform_scale() {
        let t = Transform {
            scale: Vec3::new(3.0, 1.0, 1.0),
            rotate_degrees: Vec3::new(10.0, 20.0, 30.0),
            ..Transform::default()
        };
        let tangent = Vec3::new(1.0, -1.0, 0.0);
        let normal = Vec3::new(1.0, 1.0, 0.0);
        let t2 = t.matrix().transform_vector3(tangent);
        let n2 = t.normal_matrix() * normal;
        assert!(t2.dot(n2).abs() < 1e-5);
    }
}
