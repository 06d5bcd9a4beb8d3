//! [`Shape`]: an object surface as the set of charts covering it, Section II-B.
//!
//! A shape owns its charts, names them, and projects a point onto the whole surface, choosing
//! the chart the closest point is reported on.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::box_shape::{BoxFace, BoxShape};
use super::chart::{Chart, ChartPoint};
use super::cylinder::Cylinder;
use super::ellipsoid::Ellipsoid;
use super::error::SurfaceError;
use super::sphere::Sphere;

/// Typed index of a chart within one [`Shape`] (a box face, or 0 for single-chart shapes).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize,
)]
pub struct ChartId(usize);

impl ChartId {
    /// The chart with index `index` (its position in [`Shape::charts`]).
    pub const fn new(index: usize) -> Self {
        Self(index)
    }

    /// The index of the chart in its shape.
    pub const fn index(self) -> usize {
        self.0
    }
}

impl From<BoxFace> for ChartId {
    fn from(face: BoxFace) -> Self {
        Self(face.index())
    }
}

/// The closest point of a whole [`Shape`] surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceProjection {
    /// The chart the closest point is reported on.
    pub chart: ChartId,
    /// Its chart coordinates ξ.
    pub xi: Vector2<f64>,
    /// Signed distance (metres): positive outside, negative inside.
    pub signed_distance: f64,
    /// Whether ξ lies in the chart's domain. Always true on a box; false near a pole of a sphere
    /// or ellipsoid (inside the pole margin) and beyond the ends of a cylinder.
    pub inside_domain: bool,
}

/// An object surface in Σ_o, as the charts of Section II-B that cover it.
///
/// Chart ids and names:
/// - `Box`: six planar faces, ids 0–5 named `"+x"`, `"-x"`, `"+y"`, `"-y"`, `"+z"`, `"-z"`;
/// - `Sphere`: one chart, id 0, `"sphere"`;
/// - `Ellipsoid`: one chart, id 0, `"ellipsoid"`;
/// - `Cylinder`: the side only, id 0, `"side"`.
#[derive(Debug, Clone, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "built once per object and borrowed afterwards; the six precomputed box faces stay inline"
)]
pub enum Shape {
    /// A box centred at the origin ([`BoxShape`]).
    Box(BoxShape),
    /// A sphere centred at the origin ([`Sphere`]).
    Sphere(Sphere),
    /// An ellipsoid centred at the origin ([`Ellipsoid`]).
    Ellipsoid(Ellipsoid),
    /// The side of a cylinder with axis z ([`Cylinder`]).
    Cylinder(Cylinder),
}

impl Shape {
    /// A box with half extents (a, b, c) (positive, finite, metres).
    pub fn new_box(half_extents: Vector3<f64>) -> Result<Self, SurfaceError> {
        BoxShape::new(half_extents).map(Self::Box)
    }

    /// A sphere of radius `radius` (positive, finite, metres).
    pub fn sphere(radius: f64) -> Result<Self, SurfaceError> {
        Sphere::new(radius).map(Self::Sphere)
    }

    /// An ellipsoid with semi-axes (a, b, c) (positive, finite, metres).
    pub fn ellipsoid(semi_axes: Vector3<f64>) -> Result<Self, SurfaceError> {
        Ellipsoid::new(semi_axes).map(Self::Ellipsoid)
    }

    /// A cylinder side of radius `radius` and half length `half_length` (positive, finite, m).
    pub fn cylinder(radius: f64, half_length: f64) -> Result<Self, SurfaceError> {
        Cylinder::new(radius, half_length).map(Self::Cylinder)
    }

    /// Number of charts (6 for a box, 1 otherwise).
    pub fn chart_count(&self) -> usize {
        match self {
            Shape::Box(_) => BoxFace::ALL.len(),
            Shape::Sphere(_) | Shape::Ellipsoid(_) | Shape::Cylinder(_) => 1,
        }
    }

    /// The chart with id `id`, or `None` if the shape has no such chart.
    pub fn chart(&self, id: ChartId) -> Option<&dyn Chart> {
        match self {
            Shape::Box(b) => b.faces().get(id.0).map(|f| f as &dyn Chart),
            Shape::Sphere(s) => (id.0 == 0).then_some(s as &dyn Chart),
            Shape::Ellipsoid(e) => (id.0 == 0).then_some(e as &dyn Chart),
            Shape::Cylinder(c) => (id.0 == 0).then_some(c as &dyn Chart),
        }
    }

    /// All charts with their ids, in id order.
    pub fn charts(&self) -> impl Iterator<Item = (ChartId, &dyn Chart)> + '_ {
        (0..self.chart_count()).filter_map(move |i| self.chart(ChartId(i)).map(|c| (ChartId(i), c)))
    }

    /// The id of the chart named `name` (see [`Shape`] for the names).
    pub fn chart_by_name(&self, name: &str) -> Option<ChartId> {
        self.charts()
            .find(|(_, c)| c.name() == name)
            .map(|(id, _)| id)
    }

    /// The name of chart `id`, or `None` if the shape has no such chart.
    pub fn chart_name(&self, id: ChartId) -> Option<&'static str> {
        self.chart(id).map(|c| c.name())
    }

    /// Evaluates chart `id` at ξ ([`Chart::eval`]), or `None` if there is no such chart.
    pub fn eval(&self, id: ChartId, xi: &Vector2<f64>) -> Option<ChartPoint> {
        self.chart(id).map(|c| c.eval(xi))
    }

    /// The closest point of the whole surface to `p` (Σ_o, metres).
    ///
    /// Box: see [`BoxShape::project`] (nearest face inside; the true closest point, possibly on
    /// an edge or corner, outside). Sphere and ellipsoid: the exact closest point. Cylinder: the
    /// closest point of the infinitely extended side (radial distance), with `inside_domain`
    /// false beyond the ends. Non-finite `p` gives NaN ξ and distance on chart 0.
    pub fn project(&self, p: &Vector3<f64>) -> SurfaceProjection {
        if !p.iter().all(|x| x.is_finite()) {
            return SurfaceProjection {
                chart: ChartId(0),
                xi: Vector2::repeat(f64::NAN),
                signed_distance: f64::NAN,
                inside_domain: false,
            };
        }
        let (chart, projection) = match self {
            Shape::Box(b) => {
                let (face, projection) = b.project(p);
                (ChartId::from(face), projection)
            }
            Shape::Sphere(s) => (ChartId(0), s.project(p)),
            Shape::Ellipsoid(e) => (ChartId(0), e.project(p)),
            Shape::Cylinder(c) => (ChartId(0), c.project(p)),
        };
        SurfaceProjection {
            chart,
            xi: projection.xi,
            signed_distance: projection.signed_distance,
            inside_domain: projection.inside_domain,
        }
    }

    /// Signed distance from the surface to `p` (metres): positive outside, negative inside.
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        self.project(p).signed_distance
    }
}

impl From<BoxShape> for Shape {
    fn from(b: BoxShape) -> Self {
        Shape::Box(b)
    }
}

impl From<Sphere> for Shape {
    fn from(s: Sphere) -> Self {
        Shape::Sphere(s)
    }
}

impl From<Ellipsoid> for Shape {
    fn from(e: Ellipsoid) -> Self {
        Shape::Ellipsoid(e)
    }
}

impl From<Cylinder> for Shape {
    fn from(c: Cylinder) -> Self {
        Shape::Cylinder(c)
    }
}
