//! Small 3D math for the wrist tracker (f64, no dependencies).

use std::ops::{Add, Mul, Sub};

/// A 3D vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vec3 {
    /// A vector from components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3 { x, y, z }
    }

    /// Dot product.
    pub fn dot(self, o: Vec3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Euclidean length.
    pub fn length(self) -> f64 {
        self.dot(self).sqrt()
    }

    /// Distance to another point.
    pub fn distance(self, o: Vec3) -> f64 {
        (self - o).length()
    }

    /// Mean of a set of points (zero for an empty set).
    pub fn centroid(points: &[Vec3]) -> Vec3 {
        if points.is_empty() {
            return Vec3::default();
        }
        let sum = points.iter().fold(Vec3::default(), |a, b| a + *b);
        sum * (1.0 / points.len() as f64)
    }

    /// As an `f32` array.
    pub fn to_f32(self) -> [f32; 3] {
        [self.x as f32, self.y as f32, self.z as f32]
    }
}

impl From<[f64; 3]> for Vec3 {
    fn from(a: [f64; 3]) -> Self {
        Vec3::new(a[0], a[1], a[2])
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, s: f64) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}

/// A 3x3 matrix, row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3(pub [[f64; 3]; 3]);

impl Mat3 {
    /// The identity.
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);

    /// Matrix times vector.
    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3::new(
            m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
        )
    }

    /// Matrix product.
    pub fn mul_mat(&self, o: &Mat3) -> Mat3 {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = (0..3).map(|k| self.0[i][k] * o.0[k][j]).sum();
            }
        }
        Mat3(r)
    }

    /// `R = Ry(yaw) * Rx(pitch) * Rz(roll)`, angles in radians (y up).
    pub fn from_yaw_pitch_roll(yaw: f64, pitch: f64, roll: f64) -> Mat3 {
        let (sa, ca) = yaw.sin_cos();
        let (sb, cb) = pitch.sin_cos();
        let (sc, cc) = roll.sin_cos();
        let ry = Mat3([[ca, 0.0, sa], [0.0, 1.0, 0.0], [-sa, 0.0, ca]]);
        let rx = Mat3([[1.0, 0.0, 0.0], [0.0, cb, -sb], [0.0, sb, cb]]);
        let rz = Mat3([[cc, -sc, 0.0], [sc, cc, 0.0], [0.0, 0.0, 1.0]]);
        ry.mul_mat(&rx).mul_mat(&rz)
    }

    /// The inverse of [`Mat3::from_yaw_pitch_roll`]: (yaw, pitch, roll) in radians.
    pub fn to_yaw_pitch_roll(&self) -> (f64, f64, f64) {
        let m = &self.0;
        let pitch = (-m[1][2]).clamp(-1.0, 1.0).asin();
        let yaw = m[0][2].atan2(m[2][2]);
        let roll = m[1][0].atan2(m[1][1]);
        (yaw, pitch, roll)
    }

    /// The rotation of a unit quaternion (w, x, y, z).
    pub fn from_quaternion(q: [f64; 4]) -> Mat3 {
        let [w, x, y, z] = q;
        Mat3([
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ])
    }
}

/// The rotation that best maps the centred `reference` points onto the centred `measured` points (least
/// squares, Horn's closed-form quaternion method). `None` for fewer than three pairs or a degenerate set.
pub fn rotation_from_point_pairs(reference: &[Vec3], measured: &[Vec3]) -> Option<Mat3> {
    if reference.len() != measured.len() || reference.len() < 3 {
        return None;
    }
    let cr = Vec3::centroid(reference);
    let cm = Vec3::centroid(measured);
    let mut s = [[0.0; 3]; 3];
    for (a, b) in reference.iter().zip(measured) {
        let a = *a - cr;
        let b = *b - cm;
        let a = [a.x, a.y, a.z];
        let b = [b.x, b.y, b.z];
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] += a[i] * b[j];
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let n = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let scale: f64 = n.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    if !(scale.is_finite() && scale > 1e-12) {
        return None;
    }
    let (values, vectors) = symmetric_eigen4(n);
    let best = (0..4).max_by(|&a, &b| values[a].total_cmp(&values[b]))?;
    let q = [
        vectors[0][best],
        vectors[1][best],
        vectors[2][best],
        vectors[3][best],
    ];
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 1e-12) {
        return None;
    }
    Some(Mat3::from_quaternion(q.map(|v| v / norm)))
}

/// Eigen-decomposition of a symmetric 4x4 matrix by cyclic Jacobi rotations: (eigenvalues, eigenvectors as
/// columns).
#[expect(
    clippy::needless_range_loop,
    reason = "a Jacobi rotation updates two rows and two columns by index"
)]
fn symmetric_eigen4(mut a: [[f64; 4]; 4]) -> ([f64; 4], [[f64; 4]; 4]) {
    let mut v = [[0.0; 4]; 4];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..50 {
        let off: f64 = (0..4)
            .flat_map(|i| (0..4).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-22 {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..4 {
                    let akp = a[k][p];
                    let akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..4 {
                    let apk = a[p][k];
                    let aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let vp = row[p];
                    let vq = row[q];
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2], a[3][3]], v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_pitch_roll_round_trip() {
        let (y, p, r) = (0.4, -0.3, 0.2);
        let m = Mat3::from_yaw_pitch_roll(y, p, r);
        let (y2, p2, r2) = m.to_yaw_pitch_roll();
        assert!((y - y2).abs() < 1e-12 && (p - p2).abs() < 1e-12 && (r - r2).abs() < 1e-12);
    }

    #[test]
    fn horn_recovers_a_rotation() {
        let rot = Mat3::from_yaw_pitch_roll(1.0, 0.3, -0.7);
        let reference = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(0.0, 0.0, 3.0),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        let shift = Vec3::new(5.0, -2.0, 1.0);
        let measured: Vec<Vec3> = reference.iter().map(|p| rot.mul_vec(*p) + shift).collect();
        let got = rotation_from_point_pairs(&reference, &measured).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (got.0[i][j] - rot.0[i][j]).abs() < 1e-9,
                    "{got:?} vs {rot:?}"
                );
            }
        }
        assert!(rotation_from_point_pairs(&reference[..2], &measured[..2]).is_none());
        let same = [Vec3::default(); 3];
        assert!(rotation_from_point_pairs(&same, &same).is_none());
    }
}
