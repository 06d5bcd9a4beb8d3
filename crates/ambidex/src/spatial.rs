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
    let (s1, c1) = theta.x.sin_cos();
    let (s2, c2) = theta.y.sin_cos();
    let (s3, c3) = theta.z.sin_cos();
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
    let (s1, c1) = theta.x.sin_cos();
    let (s2, c2) = theta.y.sin_cos();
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

/// A rotation matrix about a unit axis by an angle (Rodrigues' formula),
/// `R = c I + s S(a) + (1 − c) a aᵀ`, entry by entry.
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    axis_angle_from_sin_cos(axis, s, c)
}

/// [`axis_angle`] from the angle's sine `s` and cosine `c`.
#[inline]
pub fn axis_angle_from_sin_cos(axis: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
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
    fn wrap_angle_lands_in_range() {
        for a in [-7.0, -3.2, -1.0, 0.0, 1.0, 3.2, 7.0, std::f64::consts::PI] {
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
            assert_relative_eq!(w.sin(), a.sin(), epsilon = 1e-12);
            assert_relative_eq!(w.cos(), a.cos(), epsilon = 1e-12);
        }
    }
}
