//! An ellipsoid with semi-axes (a, b, c) along the axes of Σ_o, centred at its origin.
//!
//! c°(u, v) = (a cos v cos u, b cos v sin u, c sin v): u is the longitude about z, v the
//! (parametric) latitude. Right-handed for |v| < π/2 but not orthogonal unless a = b:
//! c_u · c_v = (a² − b²) sin u cos u sin v cos v. Its Gauss frame therefore uses the
//! Gram–Schmidt form documented on [`ChartPoint::rotation`]. The normal is exact:
//! n̂ = ∇F/‖∇F‖ with F = (x/a)² + (y/b)² + (z/c)² − 1.

use nalgebra::{Matrix3x2, Vector2, Vector3};

use super::chart::{Chart, ChartDomain, ChartPoint, Projection, SurfaceDerivatives};
use super::error::{pole_margin, positive_length, SurfaceError};
use super::sphere::{latitude_longitude_domain, DEFAULT_POLE_MARGIN};

/// An ellipsoid with semi-axes (a, b, c) (metres) along x, y, z of Σ_o; its own single chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    semi_axes: Vector3<f64>,
    pole_margin: f64,
}

impl Ellipsoid {
    /// An ellipsoid with semi-axes (a, b, c), all positive and finite (metres), with the
    /// default pole margin [`DEFAULT_POLE_MARGIN`].
    pub fn new(semi_axes: Vector3<f64>) -> Result<Self, SurfaceError> {
        positive_length("semi_axes.x", semi_axes.x)?;
        positive_length("semi_axes.y", semi_axes.y)?;
        positive_length("semi_axes.z", semi_axes.z)?;
        Ok(Self {
            semi_axes,
            pole_margin: DEFAULT_POLE_MARGIN,
        })
    }

    /// Sets the margin (radians, in (0, π/2)) by which the chart domain excludes the poles.
    pub fn with_pole_margin(mut self, margin: f64) -> Result<Self, SurfaceError> {
        self.pole_margin = pole_margin(margin)?;
        Ok(self)
    }

    /// The semi-axes (a, b, c) (metres).
    pub fn semi_axes(&self) -> Vector3<f64> {
        self.semi_axes
    }

    /// The pole margin (radians).
    pub fn pole_margin(&self) -> f64 {
        self.pole_margin
    }

    /// The closest point of the ellipsoid surface to `p` (Σ_o, metres), by Eberly's robust
    /// bisection on the first-octant problem, with axes sorted.
    pub fn closest_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let e = self.semi_axes;
        // Sort the axes so that e0 ≥ e1 ≥ e2 and work in the first octant.
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| e[j].total_cmp(&e[i]));
        let sorted_e = [e[order[0]], e[order[1]], e[order[2]]];
        let sorted_y = [p[order[0]].abs(), p[order[1]].abs(), p[order[2]].abs()];
        let x = closest_point_first_octant(sorted_e, sorted_y);
        let mut closest = Vector3::zeros();
        for (k, &axis) in order.iter().enumerate() {
            closest[axis] = if p[axis] < 0.0 { -x[k] } else { x[k] };
        }
        closest
    }
}

impl Chart for Ellipsoid {
    fn name(&self) -> &'static str {
        "ellipsoid"
    }

    /// With g = abc ∇F/2 at c°(ξ) = (bc cos v cos u, ac cos v sin u, ab sin v) (never zero),
    /// n̂ = g/‖g‖ and ∂n̂/∂ξ_k = (I − n̂ n̂ᵀ) g_k/‖g‖. The first Gauss axis is
    /// t = (−a sin u, b cos u, 0) = c_u/cos v, defined at the poles too.
    fn eval(&self, xi: &Vector2<f64>) -> ChartPoint {
        let (a, b, c) = (self.semi_axes.x, self.semi_axes.y, self.semi_axes.z);
        let (su, cu) = xi.x.sin_cos();
        let (sv, cv) = xi.y.sin_cos();
        let position = Vector3::new(a * cv * cu, b * cv * su, c * sv);
        let c_u = Vector3::new(-a * cv * su, b * cv * cu, 0.0);
        let c_v = Vector3::new(-a * sv * cu, -b * sv * su, c * cv);
        let g = Vector3::new(b * c * cv * cu, a * c * cv * su, a * b * sv);
        let g_u = Vector3::new(-b * c * cv * su, a * c * cv * cu, 0.0);
        let g_v = Vector3::new(-b * c * sv * cu, -a * c * sv * su, a * b * cv);
        let g_norm = g.norm();
        let normal = g / g_norm;
        let tangential = |g_k: Vector3<f64>| (g_k - normal * normal.dot(&g_k)) / g_norm;
        ChartPoint::from_derivatives(&SurfaceDerivatives {
            position,
            tangents: Matrix3x2::from_columns(&[c_u, c_v]),
            normal,
            normal_jacobian: Matrix3x2::from_columns(&[tangential(g_u), tangential(g_v)]),
            frame_axis: Vector3::new(-a * su, b * cu, 0.0),
            frame_axis_jacobian: Matrix3x2::from_columns(&[
                Vector3::new(-a * cu, -b * su, 0.0),
                Vector3::zeros(),
            ]),
        })
    }

    fn domain(&self) -> ChartDomain {
        latitude_longitude_domain(self.pole_margin)
    }

    /// The true closest point ([`Ellipsoid::closest_point`]) mapped back to ξ, with
    /// d = ±‖p − c°(ξ)‖ (negative when F(p) < 0).
    fn project(&self, p: &Vector3<f64>) -> Projection {
        let e = self.semi_axes;
        let x = self.closest_point(p);
        let s = x.component_div(&e);
        let xi = Vector2::new(s.y.atan2(s.x), s.z.atan2(s.x.hypot(s.y)));
        let f = p.component_div(&e).norm_squared() - 1.0;
        let distance = (p - x).norm();
        Projection {
            xi,
            signed_distance: if f < 0.0 { -distance } else { distance },
            inside_domain: self.domain().contains(&xi),
        }
    }
}

/// Bisection steps cap: enough to shrink any bracket to adjacent doubles (≈ 1075 halvings).
const MAX_BISECTIONS: usize = 1100;

/// √(Σ vᵢ²) without overflow or underflow.
fn robust_length(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        return 0.0;
    }
    m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// Root σ̄ of f(σ) = Σ (rᵢ zᵢ/(σ + qᵢ))² − 1 = 0 (Eberly's secular equation), where
/// rᵢ = (eᵢ/e_N)², qᵢ = rᵢ − 1 ≥ 0 (q_N = 0), zᵢ = yᵢ/eᵢ > 0 and `g` = Σ zᵢ² − 1.
///
/// Eberly bisects in s = t/e_N²; this bisects in σ = s + 1 = (t + e_N²)/e_N² > 0, so that a tiny σ
/// (a query deep inside, near the shortest semi-axis) keeps full relative precision. f decreases
/// on σ > 0; f(z_N) ≥ 0 (its last term is 1), and f ≤ 0 at σ = ‖r z‖ outside (g ≥ 0) or at
/// σ = 1 (t = 0, f = g) inside.
fn get_root<const N: usize>(r: [f64; N], q: [f64; N], z: [f64; N], g: f64) -> f64 {
    let n: [f64; N] = std::array::from_fn(|i| r[i] * z[i]);
    let mut lo = z[N - 1];
    let mut hi = if g < 0.0 { 1.0 } else { robust_length(&n) };
    let mut sigma = lo;
    for _ in 0..MAX_BISECTIONS {
        sigma = 0.5 * (lo + hi);
        if sigma == lo || sigma == hi {
            break;
        }
        let f = (0..N).map(|i| (n[i] / (sigma + q[i])).powi(2)).sum::<f64>() - 1.0;
        if f > 0.0 {
            lo = sigma;
        } else if f < 0.0 {
            hi = sigma;
        } else {
            break;
        }
    }
    sigma
}

/// rᵢ = (eᵢ/e_N)² and qᵢ = rᵢ − 1 = (eᵢ − e_N)(eᵢ + e_N)/e_N², computed without cancellation.
fn ratios<const N: usize>(e: [f64; N]) -> ([f64; N], [f64; N]) {
    let last = e[N - 1];
    let r = std::array::from_fn(|i| (e[i] / last).powi(2));
    let q = std::array::from_fn(|i| (e[i] - last) * (e[i] + last) / (last * last));
    (r, q)
}

/// Closest point of the ellipse (x0/e0)² + (x1/e1)² = 1, e0 ≥ e1, to (y0, y1) with y ≥ 0.
fn closest_point_ellipse(e: [f64; 2], y: [f64; 2]) -> [f64; 2] {
    let [e0, e1] = e;
    let [y0, y1] = y;
    if y1 > 0.0 {
        if y0 > 0.0 {
            let z = [y0 / e0, y1 / e1];
            let g = z[0] * z[0] + z[1] * z[1] - 1.0;
            if g == 0.0 {
                return y;
            }
            let (r, q) = ratios(e);
            let sigma = get_root(r, q, z, g);
            [r[0] * y0 / (sigma + q[0]), y1 / sigma]
        } else {
            [0.0, e1]
        }
    } else {
        // y1 = 0: the closest point leaves the axis when y0 is inside the evolute.
        let numer0 = e0 * y0;
        let denom0 = e0 * e0 - e1 * e1;
        if numer0 < denom0 {
            let xde0 = numer0 / denom0;
            [e0 * xde0, e1 * (1.0 - xde0 * xde0).max(0.0).sqrt()]
        } else {
            [e0, 0.0]
        }
    }
}

/// Closest point of the ellipsoid Σ (xᵢ/eᵢ)² = 1, e0 ≥ e1 ≥ e2, to y with y ≥ 0 componentwise.
///
/// D. Eberly, "Distance from a Point to an Ellipse, an Ellipsoid, or a Hyperellipsoid"
/// (Geometric Tools, 2020): the closest point is xᵢ = eᵢ² yᵢ/(t + eᵢ²) with t the unique root of
/// Σ (eᵢ yᵢ/(t + eᵢ²))² = 1 on (−e2², ∞), found by bisection (monotone, so robust; see
/// `get_root` for the change of variable that keeps precision deep inside); points on a
/// coordinate plane reduce to the ellipse case unless the closest point leaves the plane.
/// Where the closest point is not unique (e.g. at the centre) one is chosen deterministically.
fn closest_point_first_octant(e: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    let [e0, e1, e2] = e;
    let [y0, y1, y2] = y;
    if y2 > 0.0 {
        if y1 > 0.0 {
            if y0 > 0.0 {
                let z = [y0 / e0, y1 / e1, y2 / e2];
                let g = z.iter().map(|v| v * v).sum::<f64>() - 1.0;
                if g == 0.0 {
                    return y;
                }
                let (r, q) = ratios(e);
                let sigma = get_root(r, q, z, g);
                [
                    r[0] * y0 / (sigma + q[0]),
                    r[1] * y1 / (sigma + q[1]),
                    y2 / sigma,
                ]
            } else {
                let [x1, x2] = closest_point_ellipse([e1, e2], [y1, y2]);
                [0.0, x1, x2]
            }
        } else if y0 > 0.0 {
            let [x0, x2] = closest_point_ellipse([e0, e2], [y0, y2]);
            [x0, 0.0, x2]
        } else {
            [0.0, 0.0, e2]
        }
    } else {
        // y2 = 0: the closest point leaves the x0-x1 plane when y is inside the evolute.
        let denom0 = e0 * e0 - e2 * e2;
        let denom1 = e1 * e1 - e2 * e2;
        let numer0 = e0 * y0;
        let numer1 = e1 * y1;
        if numer0 < denom0 && numer1 < denom1 {
            let xde0 = numer0 / denom0;
            let xde1 = numer1 / denom1;
            let discr = 1.0 - xde0 * xde0 - xde1 * xde1;
            if discr > 0.0 {
                return [e0 * xde0, e1 * xde1, e2 * discr.sqrt()];
            }
        }
        let [x0, x1] = closest_point_ellipse([e0, e1], [y0, y1]);
        [x0, x1, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on_surface(e: [f64; 3], x: [f64; 3]) -> f64 {
        (0..3).map(|i| (x[i] / e[i]).powi(2)).sum::<f64>() - 1.0
    }

    #[test]
    fn degenerate_query_points() {
        let e = [0.3, 0.2, 0.1];
        // Centre: nearest is the end of the shortest axis.
        assert_eq!(closest_point_first_octant(e, [0.0; 3]), [0.0, 0.0, 0.1]);
        // On the long axis, outside: its end.
        assert_eq!(
            closest_point_first_octant(e, [0.5, 0.0, 0.0]),
            [0.3, 0.0, 0.0]
        );
        // On the long axis, inside near the centre: leaves the axis.
        let x = closest_point_first_octant(e, [0.05, 0.0, 0.0]);
        assert!(x[2] > 0.0 && on_surface(e, x).abs() < 1e-12);
        // In a coordinate plane.
        let x = closest_point_first_octant(e, [0.0, 0.15, 0.2]);
        assert!(x[0] == 0.0 && on_surface(e, x).abs() < 1e-12);
        // On the surface.
        let s = [0.3 * 0.6, 0.2 * 0.0, 0.1 * 0.8];
        let x = closest_point_first_octant(e, [s[0], 0.0, s[2]]);
        assert!((x[0] - s[0]).abs() < 1e-15 && (x[2] - s[2]).abs() < 1e-15);
    }

    #[test]
    fn non_finite_query_does_not_panic() {
        let e = match Ellipsoid::new(Vector3::new(0.3, 0.2, 0.1)) {
            Ok(e) => e,
            Err(err) => panic!("{err}"),
        };
        for p in [
            Vector3::new(f64::NAN, 0.1, 0.1),
            Vector3::new(f64::INFINITY, 0.1, 0.1),
            Vector3::new(f64::NEG_INFINITY, f64::INFINITY, 0.0),
        ] {
            let _ = e.project(&p);
        }
    }
}
