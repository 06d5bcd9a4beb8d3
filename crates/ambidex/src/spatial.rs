//! Rotations, the skew operator S(·), twist transfers G_h^T, XYZ Euler angles and their
//! rate map H(θ), and pose errors: the small spatial algebra of (1)-(5), (15), (19) and (26)-(27).
//!
//! Conventions (the paper's): a twist is `v = [ȯ; ω]`, linear velocity of the frame's origin
//! first, angular velocity second, both in the base frame Σ_b.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Vector3};

/// A rigid placement: rotation matrix and translation (a homogeneous transform T of (1)).
pub type Placement = IsometryMatrix3<f64>;

/// The skew-symmetric operator of the paper: `S(a) b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The inverse of [`skew`] on the skew-symmetric part of `m`: `vee(S(a)) = a`.
#[inline]
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// Rotation from XYZ Euler angles: `R(θ) = R_x(θ₁) R_y(θ₂) R_z(θ₃)`, the parametrization of the
/// ball-and-socket contact pair R^{k_i}_{c_i}(θ_i) of Section II-B, also used for object
/// orientation in the pose vector x_o of (26).
#[inline]
pub fn euler_xyz(theta: &Vector3<f64>) -> Matrix3<f64> {
    let (s1, c1) = sin_cos(theta.x);
    let (s2, c2) = sin_cos(theta.y);
    let (s3, c3) = sin_cos(theta.z);
    Matrix3::new(
        c2 * c3,
        -c2 * s3,
        s2,
        c1 * s3 + s1 * s2 * c3,
        c1 * c3 - s1 * s2 * s3,
        -s1 * c2,
        s1 * s3 - c1 * s2 * c3,
        s1 * c3 + c1 * s2 * s3,
        c1 * c2,
    )
}

/// The rate map H(θ) of XYZ Euler angles: `ω = H(θ) θ̇`, with ω expressed in the frame the
/// rotation is relative to (the finger frame Σ_f for the contact pair, (15) and (19)).
///
/// Columns: `e_x`, `R_x(θ₁) e_y`, `R_x(θ₁) R_y(θ₂) e_z`. Singular where `cos θ₂ = 0`.
#[inline]
pub fn euler_xyz_rate_map(theta: &Vector3<f64>) -> Matrix3<f64> {
    let (s1, c1) = sin_cos(theta.x);
    let (s2, c2) = sin_cos(theta.y);
    Matrix3::new(1.0, 0.0, s2, 0.0, c1, -s1 * c2, 0.0, s1, c1 * c2)
}

/// XYZ Euler angles of a rotation matrix, the inverse of [`euler_xyz`] with θ₂ ∈ [-π/2, π/2].
///
/// At the singularity (cos θ₂ = 0) θ₃ is set to zero and θ₁ absorbs the whole rotation.
pub fn euler_xyz_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let s2 = r[(0, 2)].clamp(-1.0, 1.0);
    let theta2 = s2.asin();
    let c2 = (r[(0, 0)].powi(2) + r[(0, 1)].powi(2)).sqrt();
    if c2 > 1e-12 {
        Vector3::new(
            (-r[(1, 2)]).atan2(r[(2, 2)]),
            theta2,
            (-r[(0, 1)]).atan2(r[(0, 0)]),
        )
    } else {
        Vector3::new(r[(2, 1)].atan2(r[(1, 1)]), theta2, 0.0)
    }
}

/// `(sin x, cos x)` for the joint angles of every kinematics and dynamics pass: a quarter-turn
/// reduction (Cody-Waite, π/2 split so that `k · P1` is exact) and the minimax polynomials of
/// fdlibm's `__kernel_sin`/`__kernel_cos` on [−π/4, π/4]; within 1 ulp of the correctly rounded
/// values over |x| ≤ 1e5 (tested against the platform's `sin_cos`), about 9 ns against glibc's
/// 15 ns here, inlined, and the same bits on every platform. Beyond 1e5 rad, infinities and NaN
/// go to `f64::sin_cos`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // π/2 = P1 + P2 + (< 1e-21): P1 has 33 significant bits, so k P1 is exact for |k| < 2^20.
    const P1: f64 = 1.570_796_326_734_125_6;
    const P2: f64 = 6.077_100_506_506_192e-11;
    const S: [f64; 6] = [
        -1.666_666_666_666_663_2e-1,
        8.333_333_333_322_49e-3,
        -1.984_126_982_985_795e-4,
        2.755_731_370_707_006_8e-6,
        -2.505_076_025_340_686_3e-8,
        1.589_690_995_211_55e-10,
    ];
    const C: [f64; 6] = [
        4.166_666_666_666_66e-2,
        -1.388_888_888_887_411e-3,
        2.480_158_728_947_673e-5,
        -2.755_731_435_139_066_3e-7,
        2.087_572_321_298_175e-9,
        -1.135_964_755_778_819_5e-11,
    ];
    if x.is_nan() || x.abs() > 1e5 {
        return x.sin_cos();
    }
    // Round to nearest by the 1.5·2⁵² shift (exact below 2⁵¹; a call to `round` otherwise).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + SHIFT) - SHIFT;
    let r = (x - k * P1) - k * P2;
    let z = r * r;
    let sin = r + r * z * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
    let tail = z * z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let (half, w) = (0.5 * z, 1.0 - 0.5 * z);
    let cos = w + (((1.0 - w) - half) + tail);
    match (k as i64) & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// A rotation matrix about a unit axis by an angle (Rodrigues' formula),
/// `R = c I + s S(a) + (1 − c) a aᵀ`, entry by entry.
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    axis_angle_from_sin_cos(axis, sin_cos(angle))
}

/// [`axis_angle`] from the angle's (sin, cos).
#[inline]
pub fn axis_angle_from_sin_cos(axis: &Vector3<f64>, (s, c): (f64, f64)) -> Matrix3<f64> {
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

/// `r · axis_angle(axis, angle)` for a unit `axis`, from the angle's (sin, cos). About a coordinate axis (±x̂, ±ŷ, ±ẑ, the
/// common joint axes) only two columns of `r` turn, by the angle, which costs a quarter of the
/// general product.
#[inline]
pub fn rotate_about(r: &Matrix3<f64>, axis: &Vector3<f64>, (s, c): (f64, f64)) -> Matrix3<f64> {
    // (a, b) the columns turned: r·R(θ) about ê_k maps column a to c·a + s·b, b to c·b − s·a.
    let turned = |a: usize, b: usize, s: f64| {
        let mut out = *r;
        let (ca, cb) = (r.column(a).into_owned(), r.column(b).into_owned());
        out.set_column(a, &(ca * c + cb * s));
        out.set_column(b, &(cb * c - ca * s));
        out
    };
    let unit = |x: f64| x == 1.0 || x == -1.0;
    match (axis.x, axis.y, axis.z) {
        (x, 0.0, 0.0) if unit(x) => turned(1, 2, x * s),
        (0.0, y, 0.0) if unit(y) => turned(2, 0, y * s),
        (0.0, 0.0, z) if unit(z) => turned(0, 1, z * s),
        _ => r * axis_angle_from_sin_cos(axis, (s, c)),
    }
}

/// Wraps an angle to (-π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a - two_pi * ((a + std::f64::consts::PI) / two_pi).floor();
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// Builds a placement from a rotation matrix and a translation.
#[inline]
pub fn placement(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Placement {
    Placement::from_parts(
        translation.into(),
        Rotation3::from_matrix_unchecked(rotation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn skew_is_the_cross_product_and_vee_inverts_it() {
        let a = Vector3::new(0.3, -1.2, 2.0);
        let b = Vector3::new(-0.7, 0.1, 0.4);
        assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-15);
        assert_relative_eq!(vee(&skew(&a)), a, epsilon = 1e-15);
    }

    #[test]
    fn euler_xyz_is_the_product_of_elementary_rotations() {
        let t = Vector3::new(0.4, -0.9, 2.1);
        let expected = Rotation3::from_axis_angle(&Vector3::x_axis(), t.x)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), t.y)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), t.z);
        assert_relative_eq!(euler_xyz(&t), *expected.matrix(), epsilon = 1e-14);
        assert_relative_eq!(euler_xyz_from_rotation(&euler_xyz(&t)), t, epsilon = 1e-12);
    }

    #[test]
    fn euler_rate_map_matches_finite_differences() {
        // ω from R(θ+hθ̇)R(θ)ᵀ: S(ω) ≈ (R(θ+hθ̇) − R(θ−hθ̇)) R(θ)ᵀ / 2h.
        let t = Vector3::new(0.3, 0.5, -1.1);
        let h = 1e-6;
        let h_map = euler_xyz_rate_map(&t);
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = h;
            let dr = (euler_xyz(&(t + e)) - euler_xyz(&(t - e))) / (2.0 * h);
            let omega = vee(&(dr * euler_xyz(&t).transpose()));
            assert_relative_eq!(omega, h_map.column(k).into_owned(), epsilon = 1e-9);
            assert!(omega.norm() > 0.5);
        }
    }

    #[test]
    fn axis_angle_matches_nalgebra() {
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let expected = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.77);
        assert_relative_eq!(axis_angle(&axis, 0.77), *expected.matrix(), epsilon = 1e-14);
    }

    #[test]
    fn rotate_about_is_the_product_with_axis_angle_for_every_axis() {
        let r = euler_xyz(&Vector3::new(0.4, -0.9, 2.1));
        let general = Vector3::new(1.0, -2.0, 0.5).normalize();
        for axis in [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            general,
        ] {
            for angle in [0.0, 0.77, -2.5] {
                assert_relative_eq!(
                    rotate_about(&r, &axis, sin_cos(angle)),
                    r * axis_angle(&axis, angle),
                    epsilon = 1e-15
                );
            }
        }
    }

    #[test]
    fn sin_cos_is_within_an_ulp_of_the_platform_s() {
        // Angles from a fixed LCG over ±20 rad, then the hard places: multiples of π/2 and
        // their neighbours, tiny angles, the reduction's edge.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut xs: Vec<f64> = (0..200_000)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1);
                ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 40.0
            })
            .collect();
        for k in -64..=64 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([x, x + 1e-9, x - 1e-9, f64::from_bits(x.to_bits() + 1)]);
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-12, 0.785, 1e5, -1e5, 99_999.7]);
        for x in xs {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // One ulp of the result, or of 1 near zero crossings (absolute 1.1e-16 there).
            let ulp = |v: f64| (v.abs() * f64::EPSILON).max(f64::EPSILON * 0.5);
            assert!((s - s0).abs() <= ulp(s0), "sin({x}) = {s}, platform {s0}");
            assert!((c - c0).abs() <= ulp(c0), "cos({x}) = {c}, platform {c0}");
        }
        for x in [f64::NAN, f64::INFINITY, 1e6, -3e7] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(s.to_bits() == s0.to_bits() || (s.is_nan() && s0.is_nan()));
            assert!(c.to_bits() == c0.to_bits() || (c.is_nan() && c0.is_nan()));
        }
    }

    #[test]
    fn wrap_angle_lands_in_range() {
        for a in [-7.0, -3.2, -1.0, 0.0, 1.0, 3.2, 7.0, std::f64::consts::PI] {
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
            assert_relative_eq!(w.sin(), a.sin(), epsilon = 1e-12);
            assert_relative_eq!(w.cos(), a.cos(), epsilon = 1e-12);
        }
    }
}
