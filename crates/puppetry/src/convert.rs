//! The one conversion from the core's f64 types (glam's `DQuat`, `DVec3`, and the `[f64; 3]` translations of
//! a [`Pose`](puppetry_core::Pose)) to Bevy's f32 types. Both are the same glam release, so this is a cast,
//! plus a renormalization of rotations (an f32 cast leaves a quaternion a few ulps off unit length).

use bevy::math::{DQuat, DVec3, Quat, Vec3};

/// Into Bevy's f32 math type.
pub trait ToBevy {
    /// The Bevy type.
    type Output;
    /// Convert.
    fn to_bevy(self) -> Self::Output;
}

impl ToBevy for DQuat {
    type Output = Quat;
    fn to_bevy(self) -> Quat {
        self.as_quat().normalize()
    }
}

impl ToBevy for DVec3 {
    type Output = Vec3;
    fn to_bevy(self) -> Vec3 {
        self.as_vec3()
    }
}

impl ToBevy for [f64; 3] {
    type Output = Vec3;
    fn to_bevy(self) -> Vec3 {
        DVec3::from_array(self).as_vec3()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_stay_unit_and_equal() {
        let q = DQuat::from_euler(bevy::math::EulerRot::YXZ, 0.3, -1.2, 2.0);
        let b = q.to_bevy();
        assert!((b.length() - 1.0).abs() < 1e-6);
        assert!((f64::from(b.x) - q.x).abs() < 1e-6 && (f64::from(b.w) - q.w).abs() < 1e-6);
        assert_eq!([1.5, -2.0, 0.25].to_bevy(), Vec3::new(1.5, -2.0, 0.25));
        assert_eq!(
            DVec3::new(1.0, 2.0, 3.0).to_bevy(),
            Vec3::new(1.0, 2.0, 3.0)
        );
    }
}
