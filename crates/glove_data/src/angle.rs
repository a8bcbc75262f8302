//! Angle wrapping: the one implementation every crate of the project uses.

/// `d` degrees wrapped into (-180, 180].
pub fn wrap_degrees(d: f64) -> f64 {
    wrap(d, 180.0)
}

/// `a` radians wrapped into (-pi, pi].
pub fn wrap_radians(a: f64) -> f64 {
    wrap(a, std::f64::consts::PI)
}

/// `x` wrapped into (-half_turn, half_turn]. Values within a few turns (the per-frame case) are wrapped by
/// adding or subtracting whole turns, which is cheaper than the floating remainder used for the rest.
fn wrap(x: f64, half_turn: f64) -> f64 {
    let turn = 2.0 * half_turn;
    if x.abs() < 10.0 * turn {
        let mut r = x;
        while r > half_turn {
            r -= turn;
        }
        while r <= -half_turn {
            r += turn;
        }
        return r;
    }
    if !x.is_finite() {
        return x;
    }
    let r = (x + half_turn).rem_euclid(turn) - half_turn;
    if r == -half_turn { half_turn } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            (-10_790.0, 10.0),
        ] {
            assert!(
                (wrap_degrees(d) - w).abs() < 1e-6,
                "{d} -> {}",
                wrap_degrees(d)
            );
        }
        assert!(wrap_degrees(f64::NAN).is_nan());
    }

    #[test]
    fn wraps_radians_like_degrees() {
        for d in [-900.0, -181.0, -45.0, 0.0, 179.0, 181.0, 540.0, 7201.0] {
            let r = wrap_radians(f64::to_radians(d));
            assert!((r.to_degrees() - wrap_degrees(d)).abs() < 1e-9, "{d}");
        }
    }
}
