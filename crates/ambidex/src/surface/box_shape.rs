//! A box centred at the origin of Σ_o, charted by its six planar faces.
//!
//! Face conventions (other modules rely on them; planar motion lives in the x-y plane of Σ_o):
//! - side faces ±x, ±y (normal n̂ ⟂ z): c_v = +z and c_u = e_z × n̂, so c_u × c_v = n̂;
//! - top and bottom faces ±z: c_u = +x, c_v = ±y.
//!
//! ξ is in metres, with ξ = 0 at the face centre shifted by an optional in-plane origin offset
//! u0 along c_u (see [`BoxShape::with_face_origin`]). Every face chart is orthogonal, with unit
//! tangents, a constant normal, ∂n̂/∂ξ = 0 and C(ξ) = 0 (the paper: C is null on planar surfaces).

use nalgebra::{Matrix3, Matrix3x2, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::chart::{Chart, ChartDomain, ChartPoint, Projection};
use super::error::{finite, positive_length, SurfaceError};

/// One of the six faces of a [`BoxShape`], in chart order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum BoxFace {
    /// The face x = +a, named `"+x"`.
    PosX,
    /// The face x = −a, named `"-x"`.
    NegX,
    /// The face y = +b, named `"+y"`.
    PosY,
    /// The face y = −b, named `"-y"`.
    NegY,
    /// The face z = +c, named `"+z"`.
    PosZ,
    /// The face z = −c, named `"-z"`.
    NegZ,
}

impl BoxFace {
    /// All faces in chart order: +x, −x, +y, −y, +z, −z (the chart index is the position here).
    pub const ALL: [BoxFace; 6] = [
        BoxFace::PosX,
        BoxFace::NegX,
        BoxFace::PosY,
        BoxFace::NegY,
        BoxFace::PosZ,
        BoxFace::NegZ,
    ];

    /// Index of the face in [`BoxFace::ALL`], which is also its chart index in a box shape.
    pub fn index(self) -> usize {
        match self {
            BoxFace::PosX => 0,
            BoxFace::NegX => 1,
            BoxFace::PosY => 2,
            BoxFace::NegY => 3,
            BoxFace::PosZ => 4,
            BoxFace::NegZ => 5,
        }
    }

    /// The chart name: `"+x"`, `"-x"`, `"+y"`, `"-y"`, `"+z"` or `"-z"`.
    pub fn name(self) -> &'static str {
        match self {
            BoxFace::PosX => "+x",
            BoxFace::NegX => "-x",
            BoxFace::PosY => "+y",
            BoxFace::NegY => "-y",
            BoxFace::PosZ => "+z",
            BoxFace::NegZ => "-z",
        }
    }

    /// The face with the given chart name, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The face normal to Σ_o axis `axis` (0, 1, 2) on the side of `positive`.
    fn from_axis(axis: usize, positive: bool) -> Self {
        match (axis, positive) {
            (0, true) => BoxFace::PosX,
            (0, false) => BoxFace::NegX,
            (1, true) => BoxFace::PosY,
            (1, false) => BoxFace::NegY,
            (_, true) => BoxFace::PosZ,
            (_, false) => BoxFace::NegZ,
        }
    }

    /// The Σ_o axis the face is normal to (0, 1, 2) and the sign of its outward normal.
    fn axis(self) -> (usize, f64) {
        match self {
            BoxFace::PosX => (0, 1.0),
            BoxFace::NegX => (0, -1.0),
            BoxFace::PosY => (1, 1.0),
            BoxFace::NegY => (1, -1.0),
            BoxFace::PosZ => (2, 1.0),
            BoxFace::NegZ => (2, -1.0),
        }
    }

    /// The outward unit normal n̂° of the face.
    pub fn normal(self) -> Vector3<f64> {
        let (axis, sign) = self.axis();
        let mut n = Vector3::zeros();
        n[axis] = sign;
        n
    }

    /// The unit tangents (c_u, c_v) of the face chart (see the module docs).
    pub fn tangents(self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.normal();
        match self {
            BoxFace::PosZ => (Vector3::x(), Vector3::y()),
            BoxFace::NegZ => (Vector3::x(), -Vector3::y()),
            _ => (Vector3::z().cross(&n), Vector3::z()),
        }
    }
}

/// The chart of one planar box face: c°(ξ) = centre + (u + u0) c_u + v c_v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxFaceChart {
    face: BoxFace,
    /// Face centre in Σ_o (metres).
    centre: Vector3<f64>,
    /// Unit tangent c_u.
    c_u: Vector3<f64>,
    /// Unit tangent c_v.
    c_v: Vector3<f64>,
    /// Outward unit normal.
    normal: Vector3<f64>,
    /// Half size of the face along c_u (metres).
    half_u: f64,
    /// Half size of the face along c_v (metres).
    half_v: f64,
    /// In-plane origin offset along c_u: ξ = 0 sits at centre + u0 c_u (metres).
    u0: f64,
}

impl BoxFaceChart {
    fn new(face: BoxFace, half_extents: &Vector3<f64>, u0: f64) -> Self {
        let (axis, sign) = face.axis();
        let (c_u, c_v) = face.tangents();
        let normal = face.normal();
        let mut centre = Vector3::zeros();
        centre[axis] = sign * half_extents[axis];
        // The half size along a unit axis tangent t is the half extent of the axis t points along.
        let half_along = |t: &Vector3<f64>| t.abs().dot(half_extents);
        Self {
            face,
            centre,
            c_u,
            c_v,
            normal,
            half_u: half_along(&c_u),
            half_v: half_along(&c_v),
            u0,
        }
    }

    /// Which face this chart covers.
    pub fn face(&self) -> BoxFace {
        self.face
    }

    /// The in-plane origin offset u0 (metres): ξ = 0 is at the face centre + u0 c_u.
    pub fn origin_offset(&self) -> f64 {
        self.u0
    }

    /// Chart coordinates of the foot of `p` on the face plane.
    fn coordinates(&self, p: &Vector3<f64>) -> Vector2<f64> {
        let r = p - self.centre;
        Vector2::new(r.dot(&self.c_u) - self.u0, r.dot(&self.c_v))
    }
}

impl Chart for BoxFaceChart {
    fn name(&self) -> &'static str {
        self.face.name()
    }

    fn eval(&self, xi: &Vector2<f64>) -> ChartPoint {
        ChartPoint {
            position: self.centre + self.c_u * (xi.x + self.u0) + self.c_v * xi.y,
            tangents: Matrix3x2::from_columns(&[self.c_u, self.c_v]),
            normal: self.normal,
            normal_jacobian: Matrix3x2::zeros(),
            // (9) with unit orthogonal tangents: [c_u c_v n̂].
            rotation: Matrix3::from_columns(&[self.c_u, self.c_v, self.normal]),
            // (12): a planar face does not rotate the Gauss frame, C = 0.
            angular_jacobian: Matrix3x2::zeros(),
        }
    }

    fn domain(&self) -> ChartDomain {
        ChartDomain {
            u_min: -self.half_u - self.u0,
            u_max: self.half_u - self.u0,
            v_min: -self.half_v,
            v_max: self.half_v,
            u_periodic: false,
        }
    }

    /// Projects onto the face's whole plane; `inside_domain` says whether the foot is on the face.
    fn project(&self, p: &Vector3<f64>) -> Projection {
        let xi = self.coordinates(p);
        Projection {
            xi,
            signed_distance: (p - self.centre).dot(&self.normal),
            inside_domain: self.domain().contains(&xi),
        }
    }
}

/// A box with half extents (a, b, c) (metres) centred at the origin of Σ_o, axes along Σ_o.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxShape {
    half_extents: Vector3<f64>,
    faces: [BoxFaceChart; 6],
}

impl BoxShape {
    /// A box with half extents (a, b, c), all positive and finite (metres).
    pub fn new(half_extents: Vector3<f64>) -> Result<Self, SurfaceError> {
        positive_length("half_extents.x", half_extents.x)?;
        positive_length("half_extents.y", half_extents.y)?;
        positive_length("half_extents.z", half_extents.z)?;
        Ok(Self {
            half_extents,
            faces: BoxFace::ALL.map(|f| BoxFaceChart::new(f, &half_extents, 0.0)),
        })
    }

    /// Moves the chart origin of `face` to face centre + u0 ĉ_u (u0 in metres, finite; the
    /// default is 0). The domain moves with it: u ∈ [−half − u0, half − u0].
    pub fn with_face_origin(mut self, face: BoxFace, u0: f64) -> Result<Self, SurfaceError> {
        let u0 = finite("face_origin", u0)?;
        self.faces[face.index()] = BoxFaceChart::new(face, &self.half_extents, u0);
        Ok(self)
    }

    /// Half extents (a, b, c) in metres.
    pub fn half_extents(&self) -> Vector3<f64> {
        self.half_extents
    }

    /// The six face charts, in [`BoxFace::ALL`] order.
    pub fn faces(&self) -> &[BoxFaceChart; 6] {
        &self.faces
    }

    /// The chart of one face.
    pub fn face(&self, face: BoxFace) -> &BoxFaceChart {
        &self.faces[face.index()]
    }

    /// The closest point of the box surface to `p` (Σ_o, metres) and the face it is reported on.
    ///
    /// Inside, the nearest face (negative distance). Outside, the true closest point, the
    /// clamp of `p` to the box, which lies on an edge or corner near them. Either way the face
    /// is the one normal to the axis where |p_i| − h_i is largest (the first of x, y, z on a
    /// tie), on the side of the sign of p_i (+ for ±0); its chart contains the point, so
    /// `inside_domain` is true. Non-finite `p` gives NaN coordinates and distance on +x.
    pub fn project(&self, p: &Vector3<f64>) -> (BoxFace, Projection) {
        if !p.iter().all(|x| x.is_finite()) {
            let nan = Projection {
                xi: Vector2::repeat(f64::NAN),
                signed_distance: f64::NAN,
                inside_domain: false,
            };
            return (BoxFace::PosX, nan);
        }
        let h = &self.half_extents;
        let excess = p.abs() - h;
        let axis = (1..3).fold(0, |best, i| if excess[i] > excess[best] { i } else { best });
        let face = BoxFace::from_axis(axis, p[axis] >= 0.0);
        let (closest, signed_distance) = if excess[axis] > 0.0 {
            // Outside: the closest point is the clamp of p, on the chosen face.
            let q = p.zip_map(h, |x, half| x.clamp(-half, half));
            (q, (p - q).norm())
        } else {
            // Inside or on the surface: the foot on the nearest face.
            let mut q = *p;
            q[axis] = face.axis().1 * h[axis];
            (q, excess[axis])
        };
        let chart = self.face(face);
        let xi = chart.coordinates(&closest);
        let projection = Projection {
            xi,
            signed_distance,
            inside_domain: chart.domain().contains(&xi),
        };
        (face, projection)
    }

    /// Signed distance from the box surface to `p`: positive outside, negative inside (metres).
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        self.project(p).1.signed_distance
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> BoxShape {
        match BoxShape::new(Vector3::new(0.3, 0.2, 0.1)) {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn side_faces_follow_the_convention() {
        for face in BoxFace::ALL {
            let (c_u, c_v) = face.tangents();
            let n = face.normal();
            assert_eq!(c_u.cross(&c_v), n, "{}", face.name());
            if n.z == 0.0 {
                assert_eq!(c_v, Vector3::z());
                assert_eq!(c_u, Vector3::z().cross(&n));
            }
            assert_eq!(BoxFace::from_name(face.name()), Some(face));
        }
        assert_eq!(BoxFace::PosX.tangents().0, Vector3::y());
        assert_eq!(BoxFace::PosY.tangents().0, -Vector3::x());
    }

    #[test]
    fn face_origin_shifts_xi_and_domain() {
        let b = match unit_box().with_face_origin(BoxFace::PosX, 0.05) {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        };
        let chart = b.face(BoxFace::PosX);
        let c = chart.eval(&Vector2::zeros());
        assert!((c.position - Vector3::new(0.3, 0.05, 0.0)).norm() < 1e-15);
        let d = chart.domain();
        assert!((d.u_min + 0.25).abs() < 1e-15 && (d.u_max - 0.15).abs() < 1e-15);
        assert!(unit_box()
            .with_face_origin(BoxFace::PosX, f64::NAN)
            .is_err());
    }

    #[test]
    fn corner_projection_is_the_corner() {
        let b = unit_box();
        // Excesses (0.7, 0.8, 0.9): reported on +z.
        let (face, proj) = b.project(&Vector3::new(1.0, 1.0, 1.0));
        assert_eq!(face, BoxFace::PosZ);
        let c = b.face(face).eval(&proj.xi).position;
        assert!((c - Vector3::new(0.3, 0.2, 0.1)).norm() < 1e-15);
        assert!(proj.inside_domain);
        let (_, nan) = b.project(&Vector3::new(f64::NAN, 0.0, 0.0));
        assert!(nan.signed_distance.is_nan());
    }
}
