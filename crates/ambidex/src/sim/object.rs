//! The manipulated object: a free rigid body, Newton-Euler equations in Σ_b, held to the plane
//! (x, y, rotation about z) in the planar motion space.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::SimError;
use crate::kinematics::MotionSpace;
use crate::surface::Shape;

/// A rigid object whose frame Σ_o sits at its centre of mass with its principal axes.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidObject {
    /// The surface, in Σ_o.
    pub shape: Shape,
    /// Mass (kg).
    pub mass: f64,
    /// Principal moments of inertia about the centre of mass, along Σ_o's axes (kg m²).
    pub inertia: Vector3<f64>,
}

impl RigidObject {
    pub(crate) fn check(&self) -> Result<(), SimError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(SimError::BadWorld {
                field: "object.mass".into(),
                value: self.mass.to_string(),
                expected: "a finite mass > 0 (kg)".into(),
            });
        }
        if !self.inertia.iter().all(|i| i.is_finite() && *i > 0.0) {
            return Err(SimError::BadWorld {
                field: "object.inertia".into(),
                value: format!("{:?}", self.inertia.as_slice()),
                expected: "three finite principal moments > 0 (kg m²)".into(),
            });
        }
        Ok(())
    }

    /// The inertia about the centre of mass in Σ_b axes, `R I_o Rᵀ` (kg m²).
    pub fn world_inertia(&self, rotation: &Matrix3<f64>) -> Matrix3<f64> {
        rotation * Matrix3::from_diagonal(&self.inertia) * rotation.transpose()
    }

    /// Newton-Euler accelerations of the object under the resultant `force` (N, Σ_b, through
    /// the centre of mass, gravity excluded) and `moment` (N m, about the centre of mass):
    /// `a = f/m + g`, `α = I_w⁻¹ (m_c − ω × I_w ω)`. In the planar motion space only a_x, a_y and
    /// α_z survive (the constraint forces of the plane take the rest) and, ω being along z,
    /// `α_z = m_z / I_zz`. Returns (a, α) in Σ_b.
    pub fn accelerations(
        &self,
        space: MotionSpace,
        rotation: &Matrix3<f64>,
        angular_velocity: &Vector3<f64>,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
        gravity: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let inertia = self.world_inertia(rotation);
        let mut a = force / self.mass + gravity;
        match space {
            MotionSpace::Planar => {
                a.z = 0.0;
                (a, Vector3::new(0.0, 0.0, moment.z / inertia[(2, 2)]))
            }
            MotionSpace::Spatial => {
                let gyro = angular_velocity.cross(&(inertia * angular_velocity));
                let alpha = inertia
                    .cholesky()
                    .map(|c| c.solve(&(moment - gyro)))
                    .unwrap_or_else(|| Vector3::repeat(f64::NAN));
                (a, alpha)
            }
        }
    }
}

/// The rate of the orientation quaternion for an angular velocity ω in Σ_b: `q̇ = ½ [0; ω] ⊗ q`.
/// Works on the raw (not necessarily unit) quaternion the integrator carries.
#[inline]
pub(crate) fn quaternion_rate(q: &Quaternion<f64>, omega: &Vector3<f64>) -> Quaternion<f64> {
    Quaternion::from_parts(0.0, *omega) * q * 0.5
}

/// The rotation matrix of a raw quaternion (normalised first).
#[inline]
pub(crate) fn rotation_of(q: &Quaternion<f64>) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(*q)
        .to_rotation_matrix()
        .into_inner()
}
