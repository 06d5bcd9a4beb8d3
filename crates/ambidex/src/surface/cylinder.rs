//! The lateral surface of a cylinder of radius r and half length h, axis along z of Σ_o.
//!
//! c°(u, v) = (r cos u, r sin u, v), u ∈ [−π, π] periodic, v ∈ [−h, h] (metres). Orthogonal and
//! right-handed: c_u × c_v = r n̂. The end caps are not charted.

use nalgebra::{Matrix3x2, Vector2, Vector3};

use super::chart::{Chart, ChartDomain, ChartPoint, Projection, SurfaceDerivatives};
use super::error::{positive_length, SurfaceError};

/// The side of a cylinder with radius r and half length h (metres), centred at the origin of
/// Σ_o with its axis along z; it is its own single chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    radius: f64,
    half_length: f64,
}

impl Cylinder {
    /// A cylinder side of radius `radius` and half length `half_length` (positive, finite, m).
    pub fn new(radius: f64, half_length: f64) -> Result<Self, SurfaceError> {
        Ok(Self {
            radius: positive_length("radius", radius)?,
            half_length: positive_length("half_length", half_length)?,
        })
    }

    /// The radius r (metres).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The half length h (metres).
    pub fn half_length(&self) -> f64 {
        self.half_length
    }
}

impl Chart for Cylinder {
    fn name(&self) -> &'static str {
        "side"
    }

    /// n̂ = (cos u, sin u, 0), ∂n̂/∂ξ = [c_u/r, 0]; the Gauss frame (9) is
    /// [(−sin u, cos u, 0), e_z, n̂] and C(ξ) = [e_z, 0]: only u turns the frame, about the axis.
    fn eval(&self, xi: &Vector2<f64>) -> ChartPoint {
        let r = self.radius;
        let (su, cu) = xi.x.sin_cos();
        let normal = Vector3::new(cu, su, 0.0);
        let axis = Vector3::new(-su, cu, 0.0);
        ChartPoint::from_derivatives(&SurfaceDerivatives {
            position: Vector3::new(r * cu, r * su, xi.y),
            tangents: Matrix3x2::from_columns(&[axis * r, Vector3::z()]),
            normal,
            normal_jacobian: Matrix3x2::from_columns(&[axis, Vector3::zeros()]),
            frame_axis: axis,
            frame_axis_jacobian: Matrix3x2::from_columns(&[-normal, Vector3::zeros()]),
        })
    }

    fn domain(&self) -> ChartDomain {
        ChartDomain {
            u_min: -std::f64::consts::PI,
            u_max: std::f64::consts::PI,
            v_min: -self.half_length,
            v_max: self.half_length,
            u_periodic: true,
        }
    }

    /// Projects onto the infinite extension of the side: ξ = (atan2(y, x), z) and
    /// d = √(x² + y²) − r (radial; a point on the axis maps to u = 0). `inside_domain` is false
    /// beyond the ends |z| > h.
    fn project(&self, p: &Vector3<f64>) -> Projection {
        let xi = Vector2::new(p.y.atan2(p.x), p.z);
        Projection {
            xi,
            signed_distance: p.x.hypot(p.y) - self.radius,
            inside_domain: self.domain().contains(&xi),
        }
    }
}
