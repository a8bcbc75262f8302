//! Rigid-body fitting for the wrist tracker, on glam's f64 types: the rotation that best maps the glove's LED
//! layout onto the measured LEDs, and the yaw-pitch-roll convention of [`crate::Orientation`].

use glam::{DMat3, DQuat, DVec3, EulerRot};

/// The rotation of a wrist orientation: `R = Ry(yaw) * Rx(pitch) * Rz(roll)`, angles in radians (y up).
pub fn from_yaw_pitch_roll(yaw: f64, pitch: f64, roll: f64) -> DMat3 {
    DMat3::from_euler(EulerRot::YXZ, yaw, pitch, roll)
}

/// The inverse of [`from_yaw_pitch_roll`]: (yaw, pitch, roll) in radians.
pub fn to_yaw_pitch_roll(rotation: &DMat3) -> (f64, f64, f64) {
    rotation.to_euler(EulerRot::YXZ)
}

/// Mean of a set of points (zero for an empty set).
pub fn centroid(points: &[DVec3]) -> DVec3 {
    if points.is_empty() {
        return DVec3::ZERO;
    }
    points.iter().sum::<DVec3>() / points.len() as f64
}

/// The rotation that best maps the centred `reference` points onto the centred `measured` points (least
/// squares, Horn's closed-form quaternion method). `None` for fewer than three pairs or a degenerate set.
pub fn rotation_from_point_pairs(reference: &[DVec3], measured: &[DVec3]) -> Option<DMat3> {
    if reference.len() != measured.len() || reference.len() < 3 {
        return None;
    }
    let cr = centroid(reference);
    let cm = centroid(measured);
    let mut s = [[0.0; 3]; 3];
    for (a, b) in reference.iter().zip(measured) {
        let a = (*a - cr).to_array();
        let b = (*b - cm).to_array();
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
    // Horn's eigenvector is (w, x, y, z).
    let q = DQuat::from_xyzw(
        vectors[1][best],
        vectors[2][best],
        vectors[3][best],
        vectors[0][best],
    );
    let norm = q.length();
    if !(norm.is_finite() && norm > 1e-12) {
        return None;
    }
    Some(DMat3::from_quat(q / norm))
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
    fn yaw_pitch_roll_is_yaw_then_pitch_then_roll() {
        let (y, p, r) = (0.4, -0.3, 0.2);
        let m = from_yaw_pitch_roll(y, p, r);
        let composed =
            DMat3::from_rotation_y(y) * DMat3::from_rotation_x(p) * DMat3::from_rotation_z(r);
        assert!(m.abs_diff_eq(composed, 1e-12));
        let (y2, p2, r2) = to_yaw_pitch_roll(&m);
        assert!((y - y2).abs() < 1e-12 && (p - p2).abs() < 1e-12 && (r - r2).abs() < 1e-12);
    }

    #[test]
    fn horn_recovers_a_rotation() {
        let rot = from_yaw_pitch_roll(1.0, 0.3, -0.7);
        let reference = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.0, 0.0, 3.0),
            DVec3::new(1.0, 1.0, 1.0),
        ];
        let shift = DVec3::new(5.0, -2.0, 1.0);
        let measured: Vec<DVec3> = reference.iter().map(|p| rot * *p + shift).collect();
        let got = rotation_from_point_pairs(&reference, &measured).unwrap();
        assert!(got.abs_diff_eq(rot, 1e-9), "{got:?} vs {rot:?}");
        assert!(rotation_from_point_pairs(&reference[..2], &measured[..2]).is_none());
        let same = [DVec3::ZERO; 3];
        assert!(rotation_from_point_pairs(&same, &same).is_none());
    }
}
