use nalgebra::{Matrix3, Point3, Vector3};

use crate::spatial::{skew, Placement};

/// The inertia of a rigid body: mass, centre of mass and rotational inertia about the centre
/// of mass, all expressed in the body's (joint) frame. SI units: kg, m, kg m².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body-frame axes (kg m²).
    pub rotational: Matrix3<f64>,
}

impl Inertia {
    /// A massless body.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// This inertia seen in a parent frame, the body being placed at `parent_from_body`.
    pub fn transformed(&self, parent_from_body: &Placement) -> Self {
        let r = parent_from_body.rotation.matrix();
        Self {
            mass: self.mass,
            com: parent_from_body
                .transform_point(&Point3::from(self.com))
                .coords,
            rotational: r * self.rotational * r.transpose(),
        }
    }

    /// The sum of two inertias expressed in the same frame (parallel-axis theorem).
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |i: &Self| {
            let d = skew(&(i.com - com));
            i.rotational - i.mass * d * d
        };
        Self {
            mass,
            com,
            rotational: shift(self) + shift(other),
        }
    }
}
