//! Coordinate charts of an object surface, Section II-B of the paper.
//!
//! A chart c°: U ⊂ ℝ² → ℝ³ maps ξ = [u, v]ᵀ to a point of the object surface expressed in the
//! object frame Σ_o (metres). At every ξ it yields the quantities the contact kinematics
//! (8)–(24) needs: the point c°(ξ), the tangents ∂c°/∂ξ of (10), the outward unit normal n̂°(ξ)
//! of (8) and its Jacobian ∂n̂°/∂ξ of (17), the Gauss frame R°_c(ξ) of (9) and the matrix C(ξ)
//! of (12).

use nalgebra::{Matrix3, Matrix3x2, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Everything the contact kinematics needs of a chart at one point ξ = [u, v]ᵀ, all in Σ_o.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartPoint {
    /// c°(ξ): the surface point, relative to the origin of Σ_o (metres).
    pub position: Vector3<f64>,
    /// [c_u  c_v] = ∂c°/∂ξ, the tangent vectors of (9) and (10) (3 × 2; metres per unit of ξ).
    pub tangents: Matrix3x2<f64>,
    /// n̂°(ξ): the unit outward normal of (8), (16).
    pub normal: Vector3<f64>,
    /// ∂n̂°/∂ξ of (17) and (21) (3 × 2; per unit of ξ). Its columns lie in the tangent plane.
    pub normal_jacobian: Matrix3x2<f64>,
    /// R°_c(ξ): the Gauss frame of (9), the orientation of the contact frame Σ_c in Σ_o.
    ///
    /// Columns: x = c_u/‖c_u‖, y = n̂ × x, z = n̂. On an orthogonal right-handed chart
    /// (c_u · c_v = 0) this is exactly (9), since then y = c_v/‖c_v‖. On a non-orthogonal
    /// chart (the ellipsoid) (9) would not be a rotation; this Gram–Schmidt form keeps x along
    /// c_u and z along the normal and is always a proper rotation.
    pub rotation: Matrix3<f64>,
    /// C(ξ) of (12): ω°_{o,c} = C(ξ) ξ̇ is the angular velocity of the Gauss frame relative to
    /// Σ_o, expressed in Σ_o (3 × 2; rad per unit of ξ). Column k is vee(∂R°_c/∂ξ_k · R°_cᵀ).
    /// It is the null matrix on a planar face.
    pub angular_jacobian: Matrix3x2<f64>,
}

/// First- and second-order data of a smooth chart at one ξ, from which [`ChartPoint::from_derivatives`]
/// builds the Gauss frame (9) and C(ξ) (12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceDerivatives {
    /// c°(ξ) (metres).
    pub position: Vector3<f64>,
    /// [c_u  c_v] = ∂c°/∂ξ.
    pub tangents: Matrix3x2<f64>,
    /// n̂°(ξ), unit and outward.
    pub normal: Vector3<f64>,
    /// ∂n̂°/∂ξ.
    pub normal_jacobian: Matrix3x2<f64>,
    /// t(ξ): any positive multiple of c_u, so that x = t/‖t‖ is the first Gauss axis. The plain
    /// choice is t = c_u; a chart whose c_u vanishes at a pole may cancel the vanishing factor
    /// (e.g. cos v on a sphere) to keep the frame defined there.
    pub frame_axis: Vector3<f64>,
    /// ∂t/∂ξ (for t = c_u this is [c_uu  c_uv]).
    pub frame_axis_jacobian: Matrix3x2<f64>,
}

impl ChartPoint {
    /// The default construction of the Gauss frame R°_c of (9) and of C(ξ) of (12).
    ///
    /// Derivation. Write R = [x y z] with x = t/‖t‖, z = n̂, y = z × x. Because R is a rotation,
    /// Ṙ = S(ω) R, i.e. ė = ω × e for each column e. Projecting on the frame:
    /// ω·x = ẏ·z = −ż·y, ω·y = ż·x and ω·z = ẋ·y (e.g. (ω × x)·y = ω·(x × y) = ω·z). Since ż ⟂ z,
    /// −(ż·y) x + (ż·x) y = n̂ × ż, so
    ///
    /// ω = n̂ × ṅ + (ẋ·y) n̂,   with ẋ = (I − x xᵀ) ṫ/‖t‖ ⇒ ẋ·y = (ṫ·y)/‖t‖.
    ///
    /// Setting ξ̇ = e_k gives column k of C(ξ) = vee(∂R/∂ξ_k Rᵀ):
    ///
    /// C_k = n̂ × ∂n̂/∂ξ_k + ((y · ∂t/∂ξ_k)/‖t‖) n̂.
    ///
    /// The first term is the rolling of the tangent plane, the second the spin of the frame about
    /// the normal. Allocation-free; non-finite input gives non-finite output.
    pub fn from_derivatives(d: &SurfaceDerivatives) -> Self {
        let n = d.normal;
        let t_norm = d.frame_axis.norm();
        let x = d.frame_axis / t_norm;
        let y = n.cross(&x);
        let rotation = Matrix3::from_columns(&[x, y, n]);
        let column = |k: usize| -> Vector3<f64> {
            let n_k: Vector3<f64> = d.normal_jacobian.column(k).into_owned();
            let t_k: Vector3<f64> = d.frame_axis_jacobian.column(k).into_owned();
            n.cross(&n_k) + n * (y.dot(&t_k) / t_norm)
        };
        let angular_jacobian = Matrix3x2::from_columns(&[column(0), column(1)]);
        Self {
            position: d.position,
            tangents: d.tangents,
            normal: n,
            normal_jacobian: d.normal_jacobian,
            rotation,
            angular_jacobian,
        }
    }

    /// c_u = ∂c°/∂u, the first column of [`Self::tangents`].
    pub fn c_u(&self) -> Vector3<f64> {
        self.tangents.column(0).into_owned()
    }

    /// c_v = ∂c°/∂v, the second column of [`Self::tangents`].
    pub fn c_v(&self) -> Vector3<f64> {
        self.tangents.column(1).into_owned()
    }
}

/// The chart domain U of Section II-B: the rectangle [u_min, u_max] × [v_min, v_max] of ξ.
///
/// When `u_periodic` is set, u is an angle of period u_max − u_min and every finite u is inside;
/// only v is bounded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChartDomain {
    /// Lower bound of u.
    pub u_min: f64,
    /// Upper bound of u.
    pub u_max: f64,
    /// Lower bound of v.
    pub v_min: f64,
    /// Upper bound of v.
    pub v_max: f64,
    /// Whether u wraps around with period u_max − u_min (longitude on a sphere or cylinder).
    pub u_periodic: bool,
}

impl ChartDomain {
    /// Whether ξ lies in the closed domain (false for non-finite ξ).
    pub fn contains(&self, xi: &Vector2<f64>) -> bool {
        self.margin(xi) >= 0.0
    }

    /// Signed distance, in chart coordinates, from ξ to the domain boundary: positive inside,
    /// zero on the boundary, negative outside (minus the Euclidean distance to the rectangle).
    /// Lets a caller report that a contact point left its chart. NaN for non-finite ξ.
    pub fn margin(&self, xi: &Vector2<f64>) -> f64 {
        let (u, v) = (xi.x, xi.y);
        if !(u.is_finite() && v.is_finite()) {
            return f64::NAN;
        }
        let dv_low = v - self.v_min;
        let dv_high = self.v_max - v;
        if self.u_periodic {
            return dv_low.min(dv_high);
        }
        let du_low = u - self.u_min;
        let du_high = self.u_max - u;
        let inside = du_low.min(du_high).min(dv_low.min(dv_high));
        if inside >= 0.0 {
            return inside;
        }
        // Outside: distance to the rectangle from the per-axis excesses.
        let ex_u = (-du_low).max(-du_high).max(0.0);
        let ex_v = (-dv_low).max(-dv_high).max(0.0);
        -ex_u.hypot(ex_v)
    }

    /// ξ with u wrapped into [u_min, u_max) when u is periodic; ξ unchanged otherwise.
    pub fn wrap(&self, xi: &Vector2<f64>) -> Vector2<f64> {
        if !self.u_periodic {
            return *xi;
        }
        let period = self.u_max - self.u_min;
        Vector2::new(self.u_min + (xi.x - self.u_min).rem_euclid(period), xi.y)
    }

    /// ξ moved to the nearest point of the closed domain (u untouched when periodic).
    pub fn clamp(&self, xi: &Vector2<f64>) -> Vector2<f64> {
        let u = if self.u_periodic {
            xi.x
        } else {
            xi.x.clamp(self.u_min, self.u_max)
        };
        Vector2::new(u, xi.y.clamp(self.v_min, self.v_max))
    }
}

/// The closest point of one chart's surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Chart coordinates ξ of the closest point.
    pub xi: Vector2<f64>,
    /// Signed distance (metres) from the surface to the query point: positive on the side the
    /// normal points to (outside), negative inside. p = c°(ξ) + d n̂°(ξ) on smooth surfaces.
    pub signed_distance: f64,
    /// Whether ξ lies in the chart's [`ChartDomain`].
    pub inside_domain: bool,
}

/// A coordinate chart c°: U ⊂ ℝ² → ℝ³ of an object surface (Section II-B), in Σ_o.
///
/// Charts are right-handed ((c_u × c_v) · n̂ > 0); all but the ellipsoid are orthogonal.
pub trait Chart: std::fmt::Debug + Send + Sync {
    /// A short stable name, e.g. `"+x"` for a box face.
    fn name(&self) -> &'static str;

    /// Evaluates the chart at ξ: c°(ξ), ∂c°/∂ξ, n̂°(ξ), ∂n̂°/∂ξ, R°_c(ξ) of (9) and C(ξ) of (12).
    ///
    /// Analytic and allocation-free. Defined on the extended chart (also slightly outside the
    /// domain). Non-finite ξ gives non-finite numbers, never a panic.
    fn eval(&self, xi: &Vector2<f64>) -> ChartPoint;

    /// The chart domain U.
    fn domain(&self) -> ChartDomain;

    /// The closest point of this chart's (extended) surface to `p` (in Σ_o, metres). A box face
    /// projects onto its whole plane; `inside_domain` tells whether the point is on the face.
    fn project(&self, p: &Vector3<f64>) -> Projection;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect() -> ChartDomain {
        ChartDomain {
            u_min: -1.0,
            u_max: 1.0,
            v_min: -0.5,
            v_max: 0.5,
            u_periodic: false,
        }
    }

    #[test]
    fn margin_is_signed_distance_to_rectangle() {
        let d = rect();
        assert_eq!(d.margin(&Vector2::new(0.0, 0.0)), 0.5);
        assert_eq!(d.margin(&Vector2::new(0.9, 0.0)), 0.09999999999999998);
        assert_eq!(d.margin(&Vector2::new(1.0, 0.5)), 0.0);
        assert_eq!(d.margin(&Vector2::new(0.0, 0.75)), -0.25);
        assert!((d.margin(&Vector2::new(4.0, 4.5)) + 5.0).abs() < 1e-12);
        assert!(d.contains(&Vector2::new(1.0, -0.5)));
        assert!(!d.contains(&Vector2::new(1.0 + 1e-12, 0.0)));
        assert!(!d.contains(&Vector2::new(f64::NAN, 0.0)));
        assert!(d.margin(&Vector2::new(0.0, f64::INFINITY)).is_nan());
    }

    #[test]
    fn periodic_domain_bounds_only_v() {
        let d = ChartDomain {
            u_min: -std::f64::consts::PI,
            u_max: std::f64::consts::PI,
            u_periodic: true,
            ..rect()
        };
        assert!(d.contains(&Vector2::new(100.0, 0.0)));
        assert_eq!(d.margin(&Vector2::new(100.0, 0.25)), 0.25);
        assert!(!d.contains(&Vector2::new(0.0, 0.6)));
        let w = d.wrap(&Vector2::new(3.0 * std::f64::consts::PI, 0.1));
        assert!((w.x + std::f64::consts::PI).abs() < 1e-12 && w.y == 0.1);
        assert!(!d.contains(&Vector2::new(f64::NAN, 0.0)));
    }
}
