//! Quaternions and rotation vectors in f64, and the Euler channel conversions BVH needs.

pub use glove_device::math::Vec3;

/// A unit quaternion `w + xi + yj + zk`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Quat {
    /// Real part.
    pub w: f64,
    /// i.
    pub x: f64,
    /// j.
    pub y: f64,
    /// k.
    pub z: f64,
}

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
    pub fn unit(self) -> Vec3 {
        match self {
            Axis::X => Vec3::new(1.0, 0.0, 0.0),
            Axis::Y => Vec3::new(0.0, 1.0, 0.0),
            Axis::Z => Vec3::new(0.0, 0.0, 1.0),
        }
    }

    /// Index 0..3.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl Quat {
    /// No rotation.
    pub const IDENTITY: Quat = Quat {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// From components (not normalized).
    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quat { w, x, y, z }
    }

    /// Rotation by `angle` radians about a unit `axis`.
    pub fn from_axis_angle(axis: Vec3, angle: f64) -> Quat {
        let (s, c) = (angle * 0.5).sin_cos();
        Quat::new(c, axis.x * s, axis.y * s, axis.z * s)
    }

    /// Hamilton product `self * o` (apply `o` first, then `self`).
    pub fn mul_quat(self, o: Quat) -> Quat {
        Quat::new(
            self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
            self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
        )
    }

    /// Inverse of a unit quaternion.
    pub fn conjugate(self) -> Quat {
        Quat::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Dot product of the components.
    pub fn dot(self, o: Quat) -> f64 {
        self.w * o.w + self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Unit length (identity for a zero or non-finite quaternion).
    pub fn normalize(self) -> Quat {
        let n = self.dot(self).sqrt();
        if n.is_finite() && n > 1e-300 {
            Quat::new(self.w / n, self.x / n, self.y / n, self.z / n)
        } else {
            Quat::IDENTITY
        }
    }

    /// The same rotation with a non-negative real part.
    pub fn canonical(self) -> Quat {
        if self.w < 0.0 {
            Quat::new(-self.w, -self.x, -self.y, -self.z)
        } else {
            self
        }
    }

    /// Rotate a vector.
    pub fn rotate(self, v: Vec3) -> Vec3 {
        let q = Vec3::new(self.x, self.y, self.z);
        let t = cross(q, v) * 2.0;
        v + t * self.w + cross(q, t)
    }

    /// Rotation vector (axis times angle, radians) of the shortest-arc form.
    pub fn to_rotation_vector(self) -> Vec3 {
        let q = self.canonical();
        let s = (q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
        if s < 1e-12 {
            return Vec3::new(2.0 * q.x, 2.0 * q.y, 2.0 * q.z);
        }
        let angle = 2.0 * s.atan2(q.w);
        Vec3::new(q.x / s * angle, q.y / s * angle, q.z / s * angle)
    }

    /// The rotation of a rotation vector.
    pub fn from_rotation_vector(v: Vec3) -> Quat {
        let angle = v.length();
        if angle < 1e-12 {
            return Quat::new(1.0, v.x * 0.5, v.y * 0.5, v.z * 0.5).normalize();
        }
        Quat::from_axis_angle(v * (1.0 / angle), angle)
    }

    /// Angle of this rotation, radians (0..=pi).
    pub fn angle(self) -> f64 {
        2.0 * self.canonical().w.clamp(-1.0, 1.0).acos()
    }

    /// Spherical interpolation.
    pub fn slerp(self, mut o: Quat, t: f64) -> Quat {
        let mut d = self.dot(o);
        if d < 0.0 {
            o = Quat::new(-o.w, -o.x, -o.y, -o.z);
            d = -d;
        }
        if d > 0.9995 {
            return Quat::new(
                self.w + (o.w - self.w) * t,
                self.x + (o.x - self.x) * t,
                self.y + (o.y - self.y) * t,
                self.z + (o.z - self.z) * t,
            )
            .normalize();
        }
        let theta = d.clamp(-1.0, 1.0).acos();
        let s = theta.sin();
        let a = ((1.0 - t) * theta).sin() / s;
        let b = (t * theta).sin() / s;
        Quat::new(
            a * self.w + b * o.w,
            a * self.x + b * o.x,
            a * self.y + b * o.y,
            a * self.z + b * o.z,
        )
    }

    /// Rotation from Euler angles (degrees) applied as BVH does: for channels `[A, B, C]` the rotation is
    /// `R_A(a) * R_B(b) * R_C(c)` (intrinsic, in the order listed).
    pub fn from_euler(order: [Axis; 3], degrees: [f64; 3]) -> Quat {
        let mut q = Quat::IDENTITY;
        for (axis, d) in order.iter().zip(degrees) {
            q = q.mul_quat(Quat::from_axis_angle(axis.unit(), d.to_radians()));
        }
        q
    }

    /// Euler angles (degrees) in `order` that give this rotation, choosing of the two solutions the one nearest
    /// `hint` (e.g. the previous frame's angles) so that curves stay continuous.
    pub fn to_euler(self, order: [Axis; 3], hint: [f64; 3]) -> [f64; 3] {
        let m = self.to_matrix();
        let (i, j, k) = (order[0].index(), order[1].index(), order[2].index());
        if i == k || i == j || j == k {
            // Proper Euler orders (e.g. ZXZ) are not used by BVH files; fall back to rotation about the axes.
            return hint;
        }
        // Sign of the permutation (i, j, k).
        let parity = if (i + 1) % 3 == j { 1.0 } else { -1.0 };
        // For R = R_i(a) R_j(b) R_k(c):  m[i][k] = parity * sin(b).
        let sb = (parity * m[i][k]).clamp(-1.0, 1.0);
        let b = sb.asin();
        let (a, c) = if sb.abs() < 1.0 - 1e-12 {
            let a = (-parity * m[j][k]).atan2(m[k][k]);
            let c = (-parity * m[i][j]).atan2(m[i][i]);
            (a, c)
        } else {
            // Gimbal lock: keep c from the hint, solve a.
            let c = hint[2].to_radians();
            let a = (parity * m[k][j]).atan2(m[j][j]) - parity * sb * c;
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

    /// Rotation matrix, row-major.
    pub fn to_matrix(self) -> [[f64; 3]; 3] {
        glove_device::math::Mat3::from_quaternion([self.w, self.x, self.y, self.z]).0
    }
}

/// `d` wrapped into (-180, 180]. Values within a few turns (the per-frame case) are wrapped by adding or
/// subtracting whole turns, which is much cheaper than the floating remainder used for the rest.
pub fn wrap_degrees(d: f64) -> f64 {
    if d.abs() < 3600.0 {
        let mut r = d;
        while r > 180.0 {
            r -= 360.0;
        }
        while r <= -180.0 {
            r += 360.0;
        }
        return r;
    }
    let r = (d + 180.0).rem_euclid(360.0) - 180.0;
    if r == -180.0 { 180.0 } else { r }
}

/// Cross product.
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// The mean of unit quaternions (normalized sum after aligning hemispheres with the first); good for the
/// clustered rotations of one joint over a clip.
pub fn mean_rotation(qs: impl IntoIterator<Item = Quat>) -> Quat {
    let mut acc = Quat::new(0.0, 0.0, 0.0, 0.0);
    let mut first: Option<Quat> = None;
    for q in qs {
        let r = *first.get_or_insert(q);
        let q = if q.dot(r) < 0.0 {
            Quat::new(-q.w, -q.x, -q.y, -q.z)
        } else {
            q
        };
        acc = Quat::new(acc.w + q.w, acc.x + q.x, acc.y + q.y, acc.z + q.z);
    }
    acc.normalize()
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
                let q = Quat::from_euler(order, angles);
                let back = q.to_euler(order, angles);
                for n in 0..3 {
                    assert!(
                        (back[n] - angles[n]).abs() < 1e-9,
                        "{order:?} {angles:?} -> {back:?}"
                    );
                }
                // Without a useful hint the rotation is still the same.
                let other = q.to_euler(order, [0.0; 3]);
                assert!(Quat::from_euler(order, other).dot(q).abs() > 1.0 - 1e-12);
            }
        }
    }

    #[test]
    fn wraps_degrees_into_the_half_open_turn() {
        for (d, w) in [
            (0.0, 0.0),
            (180.0, 180.0),
            (-180.0, 180.0),
            (190.0, -170.0),
            (-190.0, 170.0),
            (725.0, 5.0),
            (10_810.0, 10.0),
        ] {
            assert!(
                (wrap_degrees(d) - w).abs() < 1e-6,
                "{d} -> {}",
                wrap_degrees(d)
            );
        }
    }

    #[test]
    fn rotation_vectors_round_trip() {
        for v in [
            Vec3::new(0.3, -0.2, 1.0),
            Vec3::new(1e-9, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 0.0),
        ] {
            let q = Quat::from_rotation_vector(v);
            let back = q.to_rotation_vector();
            assert!(back.distance(v) < 1e-9, "{v:?} -> {back:?}");
        }
    }

    #[test]
    fn rotate_matches_matrix() {
        let q = Quat::from_euler([Axis::Z, Axis::Y, Axis::X], [30.0, 40.0, 50.0]);
        let v = Vec3::new(1.0, 2.0, 3.0);
        let m = q.to_matrix();
        let r = q.rotate(v);
        let mv = Vec3::new(
            m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
        );
        assert!(r.distance(mv) < 1e-12);
    }
}
