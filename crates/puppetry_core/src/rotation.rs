//! Rotations on glam's f64 types: the Euler channel conversions BVH needs, rotation vectors, the mean of a
//! joint's rotations, and the calibration file's quaternion format.

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

pub use glove_data::angle::wrap_degrees;

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// Unit vector.
    pub fn unit(self) -> DVec3 {
        match self {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
        }
    }

    /// Index 0..3.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// What the puppetry core needs of a rotation beyond glam's [`DQuat`].
pub trait RotationExt: Sized {
    /// Unit length; the identity for a zero or non-finite quaternion (where glam's `normalize` gives NaN).
    fn unit_or_identity(self) -> Self;
    /// The same rotation with a non-negative real part.
    fn canonical(self) -> Self;
    /// Angle of this rotation, radians (0..=pi).
    fn rotation_angle(self) -> f64;
    /// Rotation vector (axis times angle, radians) of the shortest-arc form.
    fn to_rotation_vector(self) -> DVec3;
    /// Rotation from Euler angles (degrees) applied as BVH does: for channels `[A, B, C]` the rotation is
    /// `R_A(a) * R_B(b) * R_C(c)` (intrinsic, in the order listed).
    fn from_bvh_euler(order: [Axis; 3], degrees: [f64; 3]) -> Self;
    /// Euler angles (degrees) in `order` that give this rotation, choosing of the two solutions the one
    /// nearest `hint` (e.g. the previous frame's angles) so that curves stay continuous.
    fn to_bvh_euler(self, order: [Axis; 3], hint: [f64; 3]) -> [f64; 3];
}

impl RotationExt for DQuat {
    fn unit_or_identity(self) -> DQuat {
        let n = self.length();
        if n.is_finite() && n > 1e-300 {
            self / n
        } else {
            DQuat::IDENTITY
        }
    }

    fn canonical(self) -> DQuat {
        if self.w < 0.0 { -self } else { self }
    }

    fn rotation_angle(self) -> f64 {
        2.0 * self.canonical().w.clamp(-1.0, 1.0).acos()
    }

    fn to_rotation_vector(self) -> DVec3 {
        let q = self.canonical();
        let v = q.xyz();
        let s = v.length();
        if s < 1e-12 {
            return 2.0 * v;
        }
        v * (2.0 * s.atan2(q.w) / s)
    }

    fn from_bvh_euler(order: [Axis; 3], degrees: [f64; 3]) -> DQuat {
        order
            .iter()
            .zip(degrees)
            .fold(DQuat::IDENTITY, |q, (axis, d)| {
                q * DQuat::from_axis_angle(axis.unit(), d.to_radians())
            })
    }

    fn to_bvh_euler(self, order: [Axis; 3], hint: [f64; 3]) -> [f64; 3] {
        // Row i, column k of the rotation matrix.
        let m = DMat3::from_quat(self);
        let at = |row: usize, col: usize| m.col(col)[row];
        let (i, j, k) = (order[0].index(), order[1].index(), order[2].index());
        if i == k || i == j || j == k {
            // Proper Euler orders (e.g. ZXZ) are not used by BVH files; fall back to rotation about the axes.
            return hint;
        }
        // Sign of the permutation (i, j, k).
        let parity = if (i + 1) % 3 == j { 1.0 } else { -1.0 };
        // For R = R_i(a) R_j(b) R_k(c):  m[i][k] = parity * sin(b).
        let sb = (parity * at(i, k)).clamp(-1.0, 1.0);
        let b = sb.asin();
        let (a, c) = if sb.abs() < 1.0 - 1e-12 {
            let a = (-parity * at(j, k)).atan2(at(k, k));
            let c = (-parity * at(i, j)).atan2(at(i, i));
            (a, c)
        } else {
            // Gimbal lock: keep c from the hint, solve a.
            let c = hint[2].to_radians();
            let a = (parity * at(k, j)).atan2(at(j, j)) - parity * sb * c;
            (a, c)
        };
        let first = [a.to_degrees(), b.to_degrees(), c.to_degrees()];
        let second = [
            (a + std::f64::consts::PI).to_degrees(),
            (std::f64::consts::PI - b).to_degrees(),
            (c + std::f64::consts::PI).to_degrees(),
        ];
        let near = |s: [f64; 3]| -> ([f64; 3], f64) {
            let mut out = s;
            let mut dist = 0.0;
            for n in 0..3 {
                out[n] = hint[n] + wrap_degrees(s[n] - hint[n]);
                dist += (out[n] - hint[n]).powi(2);
            }
            (out, dist)
        };
        let (p, dp) = near(first);
        let (q, dq) = near(second);
        if dq < dp { q } else { p }
    }
}

/// The mean of unit quaternions (normalized sum after aligning hemispheres with the first); good for the
/// clustered rotations of one joint over a clip.
pub fn mean_rotation(qs: impl IntoIterator<Item = DQuat>) -> DQuat {
    let mut acc = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let mut first: Option<DQuat> = None;
    for q in qs {
        let r = *first.get_or_insert(q);
        acc += if q.dot(r) < 0.0 { -q } else { q };
    }
    acc.unit_or_identity()
}

/// How a quaternion is written in the project's files: `(w: .., x: .., y: .., z: ..)`, the format calibration
/// files had before glam (glam's own serde writes `(x, y, z, w)` as a tuple).
#[derive(Serialize, Deserialize)]
struct StoredQuat {
    w: f64,
    x: f64,
    y: f64,
    z: f64,
}

impl From<DQuat> for StoredQuat {
    fn from(q: DQuat) -> Self {
        StoredQuat {
            w: q.w,
            x: q.x,
            y: q.y,
            z: q.z,
        }
    }
}

/// `#[serde(with = "stored_quat")]` for one quaternion in the file format.
pub mod stored_quat {
    use super::*;

    /// Serialize as `(w, x, y, z)` fields.
    pub fn serialize<S: Serializer>(q: &DQuat, s: S) -> Result<S::Ok, S::Error> {
        StoredQuat::from(*q).serialize(s)
    }

    /// Deserialize from `(w, x, y, z)` fields.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DQuat, D::Error> {
        let q = StoredQuat::deserialize(d)?;
        Ok(DQuat::from_xyzw(q.x, q.y, q.z, q.w))
    }
}

/// `#[serde(with = "stored_quats")]` for a list of quaternions in the file format.
pub mod stored_quats {
    use super::*;

    /// Serialize as a list of `(w, x, y, z)` structs.
    pub fn serialize<S: Serializer>(qs: &[DQuat], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(qs.iter().map(|q| StoredQuat::from(*q)))
    }

    /// Deserialize a list of `(w, x, y, z)` structs.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<DQuat>, D::Error> {
        let qs = Vec::<StoredQuat>::deserialize(d)?;
        Ok(qs
            .into_iter()
            .map(|q| DQuat::from_xyzw(q.x, q.y, q.z, q.w))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORDERS: [[Axis; 3]; 6] = [
        [Axis::Z, Axis::Y, Axis::X],
        [Axis::X, Axis::Y, Axis::Z],
        [Axis::Y, Axis::X, Axis::Z],
        [Axis::Z, Axis::X, Axis::Y],
        [Axis::X, Axis::Z, Axis::Y],
        [Axis::Y, Axis::Z, Axis::X],
    ];

    #[test]
    fn euler_round_trips_in_every_order() {
        for order in ORDERS {
            for angles in [
                [10.0, 20.0, 30.0],
                [-170.0, 45.0, 100.0],
                [5.0, -80.0, -60.0],
                [0.0, 0.0, 0.0],
            ] {
                let q = DQuat::from_bvh_euler(order, angles);
                let back = q.to_bvh_euler(order, angles);
                for n in 0..3 {
                    assert!(
                        (back[n] - angles[n]).abs() < 1e-9,
                        "{order:?} {angles:?} -> {back:?}"
                    );
                }
                // Without a useful hint the rotation is still the same.
                let other = q.to_bvh_euler(order, [0.0; 3]);
                assert!(DQuat::from_bvh_euler(order, other).dot(q).abs() > 1.0 - 1e-12);
            }
        }
    }

    #[test]
    fn bvh_euler_is_intrinsic_in_the_listed_order() {
        let q = DQuat::from_bvh_euler([Axis::Z, Axis::X, Axis::Y], [30.0, 40.0, 50.0]);
        let want = DQuat::from_euler(
            glam::EulerRot::ZXY,
            30f64.to_radians(),
            40f64.to_radians(),
            50f64.to_radians(),
        );
        assert!(q.dot(want).abs() > 1.0 - 1e-12, "{q:?} vs {want:?}");
    }

    #[test]
    fn rotation_vectors_round_trip() {
        for v in [
            DVec3::new(0.3, -0.2, 1.0),
            DVec3::new(1e-9, 0.0, 0.0),
            DVec3::new(0.0, 3.0, 0.0),
        ] {
            let q = DQuat::from_scaled_axis(v);
            let back = q.to_rotation_vector();
            assert!(back.distance(v) < 1e-9, "{v:?} -> {back:?}");
            // The other hemisphere gives the same vector.
            assert!((-q).to_rotation_vector().distance(v) < 1e-9);
        }
    }

    #[test]
    fn degenerate_quaternions_become_the_identity() {
        for q in [
            DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0),
        ] {
            assert_eq!(q.unit_or_identity(), DQuat::IDENTITY);
        }
        assert_eq!(mean_rotation([]), DQuat::IDENTITY);
    }

    #[test]
    fn quaternions_keep_the_file_format() {
        #[derive(Serialize, Deserialize)]
        struct Holder {
            #[serde(with = "stored_quat")]
            one: DQuat,
            #[serde(with = "stored_quats")]
            many: Vec<DQuat>,
        }
        let q = DQuat::from_xyzw(0.1, 0.2, 0.3, 0.9).normalize();
        let text = ron::to_string(&Holder {
            one: q,
            many: vec![q, DQuat::IDENTITY],
        })
        .unwrap();
        assert!(text.starts_with("(one:(w:"), "{text}");
        let back: Holder = ron::from_str(&text).unwrap();
        assert_eq!(back.one, q);
        assert_eq!(back.many, vec![q, DQuat::IDENTITY]);
    }
}
