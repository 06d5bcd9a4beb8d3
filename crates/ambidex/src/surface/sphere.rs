//! A sphere of radius r centred at the origin of Σ_o, charted by longitude and latitude.
//!
//! c°(u, v) = r (cos v cos u, cos v sin u, sin v): u is the longitude about z, v the latitude;
//! the equator v = 0 lies in the x-y plane of Σ_o. The chart is orthogonal and right-handed for
//! |v| < π/2; its domain excludes the poles, where c_u vanishes, by a margin.

use nalgebra::{Matrix3x2, Vector2, Vector3};

use super::chart::{Chart, ChartDomain, ChartPoint, Projection, SurfaceDerivatives};
use super::error::{pole_margin, positive_length, SurfaceError};

/// Default angular margin (radians) by which sphere and ellipsoid chart domains stop short of
/// the poles: v ∈ [−π/2 + margin, π/2 − margin].
pub const DEFAULT_POLE_MARGIN: f64 = 0.1;

/// The latitude-longitude chart domain shared by the sphere and the ellipsoid.
pub(crate) fn latitude_longitude_domain(margin: f64) -> ChartDomain {
    use std::f64::consts::{FRAC_PI_2, PI};
    ChartDomain {
        u_min: -PI,
        u_max: PI,
        v_min: -FRAC_PI_2 + margin,
        v_max: FRAC_PI_2 - margin,
        u_periodic: true,
    }
}

/// A sphere of radius r (metres) centred at the origin of Σ_o; it is its own single chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    radius: f64,
    pole_margin: f64,
}

impl Sphere {
    /// A sphere of radius `radius` (positive, finite, metres), with [`DEFAULT_POLE_MARGIN`].
    pub fn new(radius: f64) -> Result<Self, SurfaceError> {
        Ok(Self {
            radius: positive_length("radius", radius)?,
            pole_margin: DEFAULT_POLE_MARGIN,
        })
    }

    /// Sets the margin (radians, in (0, π/2)) by which the chart domain excludes the poles.
    pub fn with_pole_margin(mut self, margin: f64) -> Result<Self, SurfaceError> {
        self.pole_margin = pole_margin(margin)?;
        Ok(self)
    }

    /// The radius r (metres).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The pole margin (radians).
    pub fn pole_margin(&self) -> f64 {
        self.pole_margin
    }
}

impl Chart for Sphere {
    fn name(&self) -> &'static str {
        "sphere"
    }

    /// c° = r n̂ with n̂ = (cos v cos u, cos v sin u, sin v), so ∂n̂/∂ξ = [c_u c_v]/r.
    ///
    /// The Gauss frame (9) is x = (−sin u, cos u, 0) (c_u/‖c_u‖ for cos v > 0, and still defined
    /// at the poles), y = c_v/r, z = n̂; its C(ξ) works out to [e_z, −x]: turning u spins the
    /// frame about the polar axis, raising v tilts it about −x.
    fn eval(&self, xi: &Vector2<f64>) -> ChartPoint {
        let r = self.radius;
        let (su, cu) = xi.x.sin_cos();
        let (sv, cv) = xi.y.sin_cos();
        let normal = Vector3::new(cv * cu, cv * su, sv);
        let c_u = Vector3::new(-r * cv * su, r * cv * cu, 0.0);
        let c_v = Vector3::new(-r * sv * cu, -r * sv * su, r * cv);
        ChartPoint::from_derivatives(&SurfaceDerivatives {
            position: normal * r,
            tangents: Matrix3x2::from_columns(&[c_u, c_v]),
            normal,
            normal_jacobian: Matrix3x2::from_columns(&[c_u / r, c_v / r]),
            frame_axis: Vector3::new(-su, cu, 0.0),
            frame_axis_jacobian: Matrix3x2::from_columns(&[
                Vector3::new(-cu, -su, 0.0),
                Vector3::zeros(),
            ]),
        })
    }

    fn domain(&self) -> ChartDomain {
        latitude_longitude_domain(self.pole_margin)
    }

    /// Closed form: ξ = (atan2(y, x), atan2(z, √(x² + y²))), d = ‖p‖ − r. The centre maps to
    /// ξ = 0, d = −r.
    fn project(&self, p: &Vector3<f64>) -> Projection {
        let xi = Vector2::new(p.y.atan2(p.x), p.z.atan2(p.x.hypot(p.y)));
        Projection {
            xi,
            signed_distance: p.norm() - self.radius,
            inside_domain: self.domain().contains(&xi),
        }
    }
}
