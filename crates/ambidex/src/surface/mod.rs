//! Object surfaces as coordinate charts, Section II-B, equations (9)–(14) of the paper.
//!
//! A [`Chart`] maps ξ = [u, v]ᵀ to a surface point c°(ξ) in the object frame Σ_o and yields, at
//! each ξ, the tangents ∂c°/∂ξ of (10), the outward normal n̂° of (8) and ∂n̂°/∂ξ of (17), the
//! Gauss frame R°_c of (9) and C(ξ) of (12). A [`Shape`] owns the charts covering one surface
//! (box, sphere, ellipsoid, cylinder side) and projects points onto it. All quantities are in
//! Σ_o, SI units (metres, radians).

mod box_shape;
mod chart;
mod cylinder;
mod ellipsoid;
mod error;
mod shape;
mod sphere;

pub use box_shape::{BoxFace, BoxFaceChart, BoxShape};
pub use chart::{Chart, ChartDomain, ChartPoint, Projection, SurfaceDerivatives};
pub use cylinder::Cylinder;
pub use ellipsoid::Ellipsoid;
pub use error::SurfaceError;
pub use shape::{ChartId, Shape, SurfaceProjection};
pub use sphere::{Sphere, DEFAULT_POLE_MARGIN};
