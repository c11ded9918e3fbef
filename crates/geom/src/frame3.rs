//! Rigid 3-D frames on glam's `f64` types: where a child frame sits in its parent
//! (a rotation and a translation, m), composed, inverted and applied to points.

use glam::{DMat3, DQuat, DVec3};

/// The pose of a child frame in a parent frame, as the rigid transform
/// `parent_from_child`: a child point `p` is `rotation * p + translation` in the parent.
///
/// Name instances after what they map, e.g. `map_from_camera`, so that compositions
/// read right to left: `map_from_camera.compose(&camera_from_body)` is `map_from_body`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame3 {
    /// The child's axes in the parent, a unit quaternion.
    pub rotation: DQuat,
    /// The child's origin in the parent, m.
    pub translation: DVec3,
}

impl Default for Frame3 {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Frame3 {
    /// The child frame coincides with its parent.
    pub const IDENTITY: Frame3 = Frame3 {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// A frame from its rotation (unit quaternion) and its origin in the parent, m.
    pub const fn new(rotation: DQuat, translation: DVec3) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A frame shifted by `translation` m, axes parallel to the parent's.
    pub const fn from_translation(translation: DVec3) -> Self {
        Self::new(DQuat::IDENTITY, translation)
    }

    /// A frame turned by `rotation` about the parent's origin.
    pub const fn from_rotation(rotation: DQuat) -> Self {
        Self::new(rotation, DVec3::ZERO)
    }

    /// A frame turned by `angle` rad about the parent's +x (right-handed).
    pub fn rotation_x(angle: f64) -> Self {
        Self::from_rotation(DQuat::from_rotation_x(angle))
    }

    /// A frame turned by `angle` rad about the parent's +y (right-handed).
    pub fn rotation_y(angle: f64) -> Self {
        Self::from_rotation(DQuat::from_rotation_y(angle))
    }

    /// A frame turned by `angle` rad about the parent's +z (right-handed).
    pub fn rotation_z(angle: f64) -> Self {
        Self::from_rotation(DQuat::from_rotation_z(angle))
    }

    /// A frame turned by `yaw` about +z, then `pitch` about the turned +y, then `roll`
    /// about the twice-turned +x, rad (intrinsic Z-Y'-X'', the aerospace convention):
    /// `rotation = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_yaw_pitch_roll(yaw: f64, pitch: f64, roll: f64) -> Self {
        Self::from_rotation(
            DQuat::from_rotation_z(yaw)
                * DQuat::from_rotation_y(pitch)
                * DQuat::from_rotation_x(roll),
        )
    }

    /// A frame whose axes, in the parent, are the orthonormal right-handed columns
    /// `x`, `y`, `z`, with its origin at `origin` m. The axes are trusted to be
    /// orthonormal (a rotation matrix's columns).
    pub fn from_axes(x: DVec3, y: DVec3, z: DVec3, origin: DVec3) -> Self {
        Self::new(DQuat::from_mat3(&DMat3::from_cols(x, y, z)), origin)
    }

    /// `self * child`: the frame `child` (given in this frame) in this frame's parent.
    pub fn compose(&self, child: &Frame3) -> Frame3 {
        Frame3 {
            rotation: self.rotation * child.rotation,
            translation: self.transform_point(child.translation),
        }
    }

    /// The inverse transform, `child_from_parent`: `self.compose(&self.inverse())` is
    /// the identity (to rounding).
    pub fn inverse(&self) -> Frame3 {
        let rotation = self.rotation.inverse();
        Frame3 {
            rotation,
            translation: -(rotation * self.translation),
        }
    }

    /// A point of the child frame in the parent frame, m.
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// A direction (or displacement) of the child frame in the parent frame: rotated,
    /// not shifted.
    pub fn transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }

    /// The child's axes as the columns of a rotation matrix (for rotating covariances).
    pub fn rotation_matrix(&self) -> DMat3 {
        DMat3::from_quat(self.rotation)
    }

    /// The yaw of the child's x axis about the parent's +z, rad in (-pi, pi] (the Z of
    /// a Z-Y-X Euler decomposition).
    pub fn yaw(&self) -> f64 {
        quat_yaw(self.rotation)
    }
}

/// The yaw of a unit quaternion's rotation about +z, rad in (-pi, pi] (the Z of a
/// Z-Y-X Euler decomposition).
pub fn quat_yaw(q: DQuat) -> f64 {
    let siny = 2.0 * (q.w * q.z + q.x * q.y);
    let cosy = 1.0 - 2.0 * (q.y * q.y + q.z * q.z);
    siny.atan2(cosy)
}

impl core::ops::Mul for Frame3 {
    type Output = Frame3;

    /// [`Frame3::compose`].
    fn mul(self, child: Frame3) -> Frame3 {
        self.compose(&child)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::{FRAC_PI_2, PI};

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn axis_rotations_are_right_handed() {
        let (x, y, z) = (DVec3::X, DVec3::Y, DVec3::Z);
        assert!(close(Frame3::rotation_z(FRAC_PI_2).transform_vector(x), y));
        assert!(close(Frame3::rotation_x(FRAC_PI_2).transform_vector(y), z));
        assert!(close(Frame3::rotation_y(FRAC_PI_2).transform_vector(z), x));
    }

    #[test]
    fn yaw_pitch_roll_turns_yaw_last_in_the_parent() {
        // Pitch 90 deg points x down; yaw 90 deg then swings nothing about the
        // vertical for it, but takes y (untouched by pitch) to -x.
        let f = Frame3::from_yaw_pitch_roll(FRAC_PI_2, FRAC_PI_2, 0.0);
        assert!(close(f.transform_vector(DVec3::X), -DVec3::Z));
        assert!(close(f.transform_vector(DVec3::Y), -DVec3::X));
        // Roll alone is about x.
        let r = Frame3::from_yaw_pitch_roll(0.0, 0.0, FRAC_PI_2);
        assert!(close(r.transform_vector(DVec3::Y), DVec3::Z));
        assert!((Frame3::from_yaw_pitch_roll(2.5, 0.0, 0.0).yaw() - 2.5).abs() < 1e-12);
        assert!((Frame3::from_yaw_pitch_roll(-PI + 0.1, 0.3, -0.2).yaw() + PI - 0.1).abs() < 1e-12);
    }

    #[test]
    fn compose_then_inverse_is_identity() {
        let a = Frame3::new(
            DQuat::from_rotation_z(0.7) * DQuat::from_rotation_x(-0.4),
            DVec3::new(1.0, -2.0, 0.5),
        );
        let b = Frame3::new(DQuat::from_rotation_y(1.1), DVec3::new(0.2, 0.3, -0.4));
        let p = DVec3::new(0.3, 4.0, -1.5);
        // Composition applies the child first.
        assert!(close(
            (a * b).transform_point(p),
            a.transform_point(b.transform_point(p))
        ));
        let back = a.inverse().transform_point(a.transform_point(p));
        assert!(close(back, p), "{back}");
        let id = a.compose(&a.inverse());
        assert!(close(id.translation, DVec3::ZERO));
        assert!(
            id.rotation.abs_diff_eq(DQuat::IDENTITY, 1e-12)
                || id.rotation.abs_diff_eq(-DQuat::IDENTITY, 1e-12)
        );
        assert_eq!(Frame3::default(), Frame3::IDENTITY);
    }

    #[test]
    fn vectors_rotate_and_points_also_shift() {
        let f = Frame3::new(DQuat::from_rotation_z(FRAC_PI_2), DVec3::new(1.0, 2.0, 3.0));
        assert!(close(f.transform_vector(DVec3::X), DVec3::Y));
        assert!(close(
            f.transform_point(DVec3::X),
            DVec3::new(1.0, 3.0, 3.0)
        ));
        assert!(close(
            Frame3::from_translation(DVec3::Z).transform_point(DVec3::X),
            DVec3::new(1.0, 0.0, 1.0)
        ));
    }

    #[test]
    fn from_axes_uses_the_columns() {
        // Kinect axes (x left, y up, z forward) in a forward-left-up frame.
        let f = Frame3::from_axes(DVec3::Y, DVec3::Z, DVec3::X, DVec3::new(0.0, 0.0, 1.0));
        assert!(close(
            f.transform_point(DVec3::new(0.0, 0.0, 2.0)),
            DVec3::new(2.0, 0.0, 1.0)
        ));
        assert!(close(f.transform_vector(DVec3::X), DVec3::Y));
        let m = f.rotation_matrix();
        assert!(
            close(m.x_axis, DVec3::Y) && close(m.y_axis, DVec3::Z) && close(m.z_axis, DVec3::X)
        );
    }
}
