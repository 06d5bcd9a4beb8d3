//! Spatial motion and force vectors and spatial inertias, all expressed in Σ_b at Σ_b's origin
//! (Featherstone's "world" coordinates, Pinocchio's `WORLD` reference frame).
//!
//! Convention, the paper's twist ordering: a motion vector is `[linear; angular]`, where `linear`
//! is the velocity of the body point that passes through Σ_b's origin (not of the body's own
//! origin); a force vector is `[force; moment about Σ_b's origin]`. Expressing everything at one
//! fixed point makes composite inertias plain sums and removes every transform from the
//! recursions: the motion subspace of a joint and the inertia of a body are computed once per
//! configuration, in Σ_b.

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::spatial::skew;

/// A spatial motion vector (twist, spatial acceleration, joint motion subspace) in Σ_b at Σ_b's
/// origin. Units: m/s and rad/s (or their rates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Velocity of the body point at Σ_b's origin.
    pub linear: Vector3<f64>,
    /// Angular velocity.
    pub angular: Vector3<f64>,
}

/// A spatial force vector (wrench, momentum rate) in Σ_b, moment about Σ_b's origin. Units: N
/// and N m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force {
    /// Force.
    pub linear: Vector3<f64>,
    /// Moment about Σ_b's origin.
    pub angular: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    /// The motion cross product `self × m` (Featherstone's `crm(self) m`): the rate of change of
    /// a motion vector `m` fixed in a body moving with twist `self`.
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            angular: self.angular.cross(&m.angular),
        }
    }

    /// The force cross product `self ×* f` (Featherstone's `crf(self) f = −crm(self)ᵀ f`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.linear.cross(&f.linear) + self.angular.cross(&f.angular),
        }
    }

    /// The power pairing `selfᵀ f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }

    /// The same motion seen at point `p` (in Σ_b) with Σ_b's axes: `[v + ω × p; ω]`, the
    /// `LOCAL_WORLD_ALIGNED` twist of a frame whose origin is at `p`.
    #[inline]
    pub fn at_point(&self, p: &Vector3<f64>) -> Motion {
        Motion {
            linear: self.linear + self.angular.cross(p),
            angular: self.angular,
        }
    }

    /// As a 6-vector `[linear; angular]`.
    pub fn to_vector(&self) -> Vector6<f64> {
        let l = &self.linear;
        let a = &self.angular;
        Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
    }

    /// The 6 × 6 matrix of `m ↦ self × m`.
    pub fn cross_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let w = skew(&self.angular);
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
        out.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&skew(&self.linear));
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
        out
    }

    /// The 6 × 6 matrix of `f ↦ self ×* f`.
    pub fn cross_force_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let w = skew(&self.angular);
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
        out.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&skew(&self.linear));
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
        out
    }
}

impl Force {
    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    /// As a 6-vector `[force; moment]`.
    pub fn to_vector(&self) -> Vector6<f64> {
        let l = &self.linear;
        let a = &self.angular;
        Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
    }

    /// The 6 × 6 matrix of `m ↦ m ×* self` (Featherstone's `×̄` operator). It is
    /// skew-symmetric, which is what makes the Coriolis matrix satisfy (44).
    pub fn cross_bar_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let f = -skew(&self.linear);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&f);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&f);
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-skew(&self.angular)));
        out
    }
}

macro_rules! vector_ops {
    ($t:ident) => {
        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t {
                    linear: self.linear + o.linear,
                    angular: self.angular + o.angular,
                }
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                $t {
                    linear: self.linear - o.linear,
                    angular: self.angular - o.angular,
                }
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.linear += o.linear;
                self.angular += o.angular;
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                $t {
                    linear: -self.linear,
                    angular: -self.angular,
                }
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
                $t {
                    linear: self.linear * s,
                    angular: self.angular * s,
                }
            }
        }
    };
}

vector_ops!(Motion);
vector_ops!(Force);

/// The spatial inertia of a body (or of a set of bodies) about Σ_b's origin, in Σ_b's axes,
/// stored as its ten inertial parameters: mass m, first moment `h = m c` (c the centre of mass)
/// and rotational inertia about Σ_b's origin `I_O = I_c + m (|c|² I₃ − c cᵀ)`. As a matrix on
/// `[v; ω]`: `[[m I₃, −S(h)], [S(h), I_O]]`. Inertias of bodies expressed this way add.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia {
    /// Mass m (kg).
    pub mass: f64,
    /// First moment of mass `h = m c` (kg m), c the centre of mass in Σ_b.
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about Σ_b's origin, Σ_b axes (kg m²).
    pub rotational: Matrix3<f64>,
}

impl SpatialInertia {
    /// A massless body.
    #[inline]
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// The inertia of a body of mass `mass`, centre of mass `com` (in Σ_b) and rotational
    /// inertia `inertia_about_com` (about the centre of mass, Σ_b axes): the parallel-axis shift
    /// to Σ_b's origin.
    #[inline]
    pub fn from_body(mass: f64, com: &Vector3<f64>, inertia_about_com: &Matrix3<f64>) -> Self {
        let h = com * mass;
        // m (|c|² I − c cᵀ) = −m S(c) S(c), written out.
        let (x, y, z) = (com.x, com.y, com.z);
        let shift = Matrix3::new(
            h.y * y + h.z * z,
            -h.x * y,
            -h.x * z,
            -h.y * x,
            h.x * x + h.z * z,
            -h.y * z,
            -h.z * x,
            -h.z * y,
            h.x * x + h.y * y,
        );
        Self {
            mass,
            first_moment: h,
            rotational: inertia_about_com + shift,
        }
    }

    /// The momentum `I m` of a body moving with twist `m`:
    /// `[m v − h × ω; h × v + I_O ω]`.
    #[inline]
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            linear: m.linear * self.mass - self.first_moment.cross(&m.angular),
            angular: self.first_moment.cross(&m.linear) + self.rotational * m.angular,
        }
    }

    /// The centre of mass (Σ_b); the origin for a massless body.
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.first_moment / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// The 6 × 6 matrix `[[m I₃, −S(h)], [S(h), I_O]]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let h = skew(&self.first_moment);
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-h));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&h);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotational);
        out
    }
}

impl AddAssign for SpatialInertia {
    #[inline]
    fn add_assign(&mut self, o: SpatialInertia) {
        self.mass += o.mass;
        self.first_moment += o.first_moment;
        self.rotational += o.rotational;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn motion(a: [f64; 6]) -> Motion {
        Motion {
            linear: Vector3::new(a[0], a[1], a[2]),
            angular: Vector3::new(a[3], a[4], a[5]),
        }
    }

    #[test]
    fn cross_products_match_their_matrices_and_duality() {
        let v = motion([0.3, -1.0, 0.2, 0.7, 0.1, -0.4]);
        let m = motion([-0.5, 0.8, 1.1, 0.2, -0.9, 0.3]);
        let f = Force {
            linear: Vector3::new(1.0, 2.0, -0.5),
            angular: Vector3::new(-0.3, 0.4, 0.9),
        };
        assert_relative_eq!(v.cross(&m).to_vector(), v.cross_matrix() * m.to_vector());
        assert_relative_eq!(
            v.cross_force(&f).to_vector(),
            v.cross_force_matrix() * f.to_vector()
        );
        assert_relative_eq!(v.cross_force_matrix(), -v.cross_matrix().transpose());
        // (v × m)ᵀ f = −mᵀ (v ×* f).
        assert_relative_eq!(
            v.cross(&m).dot(&f),
            -m.dot(&v.cross_force(&f)),
            epsilon = 1e-14
        );
        let bar = f.cross_bar_matrix();
        assert_relative_eq!(bar * m.to_vector(), m.cross_force(&f).to_vector());
        assert_relative_eq!(bar, -bar.transpose());
    }

    #[test]
    fn inertia_is_the_parallel_axis_shift() {
        let c = Vector3::new(0.2, -0.1, 0.4);
        let ic = Matrix3::new(0.3, 0.01, 0.0, 0.01, 0.2, 0.02, 0.0, 0.02, 0.1);
        let i = SpatialInertia::from_body(2.0, &c, &ic);
        assert_relative_eq!(
            i.rotational,
            ic - 2.0 * skew(&c) * skew(&c),
            epsilon = 1e-15
        );
        let m = motion([0.3, -1.0, 0.2, 0.7, 0.1, -0.4]);
        assert_relative_eq!(i.apply(&m).to_vector(), i.to_matrix() * m.to_vector());
        assert_relative_eq!(i.com(), c, epsilon = 1e-15);
        // Kinetic energy ½ mᵀ I m = ½ (m |v_c|² + ωᵀ I_c ω).
        let v_c = m.linear + m.angular.cross(&c);
        let t = 0.5 * (2.0 * v_c.norm_squared() + m.angular.dot(&(ic * m.angular)));
        assert_relative_eq!(0.5 * m.dot(&i.apply(&m)), t, epsilon = 1e-14);
    }
}
