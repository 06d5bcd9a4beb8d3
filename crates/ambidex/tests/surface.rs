//! Tests of `ambidex::surface`: the charts of Section II-B, (9)–(14).
//!
//! Derivatives are checked against central finite differences with step H; the truncation error
//! is O(H²) and the rounding error O(ε/H) ≈ 1e-10 at unit scale, so FD_TOL = 1e-7 (relative to
//! 1 + the analytic norm) passes every correct term while a wrong sign or a dropped term, whose
//! error is the size of the term itself, fails. Analytic quantities that should not vanish are
//! also asserted to be non-zero, so an all-zero implementation cannot pass.

use std::f64::consts::{FRAC_PI_2, PI};

use ambidex::surface::{
    BoxFace, BoxShape, Chart, ChartDomain, ChartId, ChartPoint, Cylinder, Ellipsoid, Shape, Sphere,
    SurfaceError,
};
use nalgebra::{Matrix3, Matrix3x2, Vector2, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Finite-difference step (units of ξ).
const H: f64 = 1e-6;
/// Tolerance of a finite-difference comparison, relative to 1 + ‖analytic‖.
const FD_TOL: f64 = 1e-7;
/// Tolerance of identities that hold to rounding (orthogonality, unit length, ...).
const EXACT_TOL: f64 = 1e-12;

fn ok<T>(r: Result<T, SurfaceError>) -> T {
    match r {
        Ok(t) => t,
        Err(e) => panic!("unexpected error: {e}"),
    }
}

/// vee(S(ω)) = ω.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
}

/// A few random shapes of every kind, with sizes 2 cm – 50 cm, distinct ellipsoid axes and
/// random box face origins.
fn random_shapes(rng: &mut ChaCha8Rng) -> Vec<Shape> {
    let mut shapes = Vec::new();
    for _ in 0..3 {
        let mut size = || rng.random_range(0.02..0.5);
        let half = Vector3::new(size(), size(), size());
        let mut b = ok(BoxShape::new(half));
        for face in BoxFace::ALL {
            b = ok(b.with_face_origin(face, rng.random_range(-0.05..0.05)));
        }
        shapes.push(Shape::from(b));
        shapes.push(ok(Shape::sphere(rng.random_range(0.02..0.5))));
        let axes = Vector3::new(
            rng.random_range(0.02..0.5),
            rng.random_range(0.02..0.5),
            rng.random_range(0.02..0.5),
        );
        shapes.push(ok(Shape::ellipsoid(axes)));
        shapes.push(ok(Shape::cylinder(
            rng.random_range(0.02..0.5),
            rng.random_range(0.02..0.5),
        )));
    }
    shapes
}

/// ξ uniform in the chart domain, shrunk by `inset` on every bounded side.
fn random_xi(domain: &ChartDomain, inset: f64, rng: &mut ChaCha8Rng) -> Vector2<f64> {
    let u = if domain.u_periodic {
        rng.random_range(domain.u_min..domain.u_max)
    } else {
        rng.random_range(domain.u_min + inset..=domain.u_max - inset)
    };
    let v = rng.random_range(domain.v_min + inset..=domain.v_max - inset);
    Vector2::new(u, v)
}

fn is_planar(shape: &Shape) -> bool {
    matches!(shape, Shape::Box(_))
}

fn assert_close_mat(analytic: &Matrix3x2<f64>, fd: &Matrix3x2<f64>, what: &str, ctx: &str) {
    let err = (analytic - fd).norm();
    let tol = FD_TOL * (1.0 + analytic.norm());
    assert!(
        err <= tol,
        "{what}: |analytic − FD| = {err:e} > {tol:e} ({ctx})\n{analytic}{fd}"
    );
}

/// Checks one chart point against finite differences and the frame identities.
fn check_chart_point(shape: &Shape, chart: &dyn Chart, xi: &Vector2<f64>) {
    let ctx = format!("{shape:?} chart {} at ξ = {xi:?}", chart.name());
    let c = chart.eval(xi);
    let mut fd_tangents = Matrix3x2::zeros();
    let mut fd_normal = Matrix3x2::zeros();
    let mut fd_angular = Matrix3x2::zeros();
    for k in 0..2 {
        let mut step = Vector2::zeros();
        step[k] = H;
        let plus: ChartPoint = chart.eval(&(xi + step));
        let minus: ChartPoint = chart.eval(&(xi - step));
        fd_tangents.set_column(k, &((plus.position - minus.position) / (2.0 * H)));
        fd_normal.set_column(k, &((plus.normal - minus.normal) / (2.0 * H)));
        let dr = (plus.rotation - minus.rotation) / (2.0 * H);
        fd_angular.set_column(k, &vee(&(dr * c.rotation.transpose())));
    }
    assert_close_mat(&c.tangents, &fd_tangents, "∂c/∂ξ", &ctx);
    assert_close_mat(&c.normal_jacobian, &fd_normal, "∂n̂/∂ξ", &ctx);
    assert_close_mat(&c.angular_jacobian, &fd_angular, "C(ξ)", &ctx);

    // Non-trivial where it must be (and exactly zero on planar faces).
    assert!(
        c.c_u().norm() > 1e-3 && c.c_v().norm() > 1e-3,
        "tangents vanish: {ctx}"
    );
    if is_planar(shape) {
        assert_eq!(c.normal_jacobian, Matrix3x2::zeros(), "{ctx}");
        assert_eq!(c.angular_jacobian, Matrix3x2::zeros(), "{ctx}");
    } else {
        assert!(c.normal_jacobian.norm() > 1e-3, "∂n̂/∂ξ vanishes: {ctx}");
        assert!(c.angular_jacobian.norm() > 1e-3, "C(ξ) vanishes: {ctx}");
    }

    // n̂ unit, ⟂ tangents; chart right-handed; orthogonal except the ellipsoid.
    let n = c.normal;
    let (c_u, c_v) = (c.c_u(), c.c_v());
    assert!((n.norm() - 1.0).abs() < EXACT_TOL, "{ctx}");
    assert!(
        n.dot(&c_u).abs() < EXACT_TOL * c_u.norm(),
        "n̂·c_u ≠ 0: {ctx}"
    );
    assert!(
        n.dot(&c_v).abs() < EXACT_TOL * c_v.norm(),
        "n̂·c_v ≠ 0: {ctx}"
    );
    assert!(c_u.cross(&c_v).dot(&n) > 0.0, "left-handed: {ctx}");
    let orthogonal = !matches!(shape, Shape::Ellipsoid(_));
    if orthogonal {
        assert!(
            c_u.dot(&c_v).abs() < EXACT_TOL * c_u.norm() * c_v.norm(),
            "{ctx}"
        );
    }

    // R°_c is a rotation with x ∥ c_u and z = n̂; on orthogonal charts it is exactly (9).
    let r = c.rotation;
    assert!(
        (r.transpose() * r - Matrix3::identity()).norm() < EXACT_TOL,
        "{ctx}"
    );
    assert!((r.determinant() - 1.0).abs() < EXACT_TOL, "{ctx}");
    assert!((r.column(2) - n).norm() < EXACT_TOL, "{ctx}");
    assert!((r.column(0) - c_u.normalize()).norm() < EXACT_TOL, "{ctx}");
    if orthogonal {
        let eq9 = Matrix3::from_columns(&[
            c_u.normalize(),
            c_v.normalize(),
            c_u.cross(&c_v).normalize(),
        ]);
        assert!((r - eq9).norm() < EXACT_TOL, "R ≠ (9): {ctx}");
    }
}

#[test]
fn every_chart_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let shapes = random_shapes(&mut rng);
    for shape in &shapes {
        for (_, chart) in shape.charts() {
            let domain = chart.domain();
            for _ in 0..40 {
                let xi = random_xi(&domain, 0.0, &mut rng);
                check_chart_point(shape, chart, &xi);
            }
        }
    }
}

#[test]
fn ellipsoid_chart_is_not_orthogonal_but_frame_is_a_rotation() {
    let e = ok(Ellipsoid::new(Vector3::new(0.3, 0.1, 0.2)));
    let c = e.eval(&Vector2::new(0.7, 0.4));
    assert!(c.c_u().dot(&c.c_v()).abs() > 1e-3);
    let shape = Shape::from(e);
    check_chart_point(&shape, &e, &Vector2::new(0.7, 0.4));
}

/// Sphere closed forms. n̂ = c/r, so ∂n̂/∂ξ = [c_u c_v]/r. The Gauss frame is
/// x = (−sin u, cos u, 0), y = (−sin v cos u, −sin v sin u, cos v), z = n̂. Turning u rotates the
/// whole frame about e_z (ω = e_z u̇); raising v leaves x fixed and turns z towards y, i.e.
/// ż = y = −x × z, so ω = −x v̇. Hence C(ξ) = [e_z, (sin u, −cos u, 0)].
#[test]
fn sphere_closed_forms() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let r = 0.17;
    let s = ok(Sphere::new(r));
    for _ in 0..50 {
        let xi = random_xi(&s.domain(), 0.0, &mut rng);
        let c = s.eval(&xi);
        assert!((c.normal_jacobian - c.tangents / r).norm() < EXACT_TOL);
        let (su, cu) = xi.x.sin_cos();
        let expected = Matrix3x2::from_columns(&[Vector3::z(), Vector3::new(su, -cu, 0.0)]);
        assert!((c.angular_jacobian - expected).norm() < EXACT_TOL, "{xi:?}");
        assert!((c.position.norm() - r).abs() < EXACT_TOL);
        // A round ellipsoid is the same chart.
        let round = ok(Ellipsoid::new(Vector3::repeat(r))).eval(&xi);
        assert!((round.rotation - c.rotation).norm() < EXACT_TOL);
        assert!((round.angular_jacobian - c.angular_jacobian).norm() < EXACT_TOL);
        assert!((round.normal_jacobian - c.normal_jacobian).norm() < EXACT_TOL);
    }
}

/// Cylinder closed form: the frame [(−sin u, cos u, 0), e_z, n̂] turns about e_z with u only.
#[test]
fn cylinder_closed_forms() {
    let cyl = ok(Cylinder::new(0.05, 0.2));
    let c = cyl.eval(&Vector2::new(1.1, 0.03));
    let expected = Matrix3x2::from_columns(&[Vector3::z(), Vector3::zeros()]);
    assert!((c.angular_jacobian - expected).norm() < EXACT_TOL);
    assert!(
        (c.position - Vector3::new(0.05 * 1.1f64.cos(), 0.05 * 1.1f64.sin(), 0.03)).norm() < 1e-15
    );
}

#[test]
fn box_face_conventions() {
    let b = ok(Shape::new_box(Vector3::new(0.3, 0.2, 0.1)));
    let names = ["+x", "-x", "+y", "-y", "+z", "-z"];
    for (i, name) in names.iter().enumerate() {
        let id = b.chart_by_name(name);
        assert_eq!(id, Some(ChartId::new(i)));
        assert_eq!(b.chart_name(ChartId::new(i)), Some(*name));
    }
    assert!(b.chart(ChartId::new(6)).is_none());
    assert_eq!(b.chart_by_name("top"), None);
    let px = b
        .eval(ChartId::new(0), &Vector2::zeros())
        .map(|c| c.position);
    assert_eq!(px, Some(Vector3::new(0.3, 0.0, 0.0)));
    // Side faces: c_v = +z, c_u = e_z × n̂.
    for face in [BoxFace::PosX, BoxFace::NegX, BoxFace::PosY, BoxFace::NegY] {
        let c = b
            .eval(face.into(), &Vector2::zeros())
            .map(|c| (c.c_u(), c.c_v(), c.normal));
        let Some((c_u, c_v, n)) = c else {
            panic!("no chart")
        };
        assert_eq!(c_v, Vector3::z());
        assert_eq!(c_u, Vector3::z().cross(&n));
    }
    let s = ok(Shape::sphere(0.1));
    assert_eq!(s.chart_count(), 1);
    assert!(s.chart(ChartId::new(1)).is_none());
    assert_eq!(s.chart_by_name("sphere"), Some(ChartId::new(0)));
    assert_eq!(
        ok(Shape::cylinder(0.1, 0.1)).chart_name(ChartId::new(0)),
        Some("side")
    );
    assert_eq!(
        ok(Shape::ellipsoid(Vector3::repeat(0.1))).chart_name(ChartId::new(0)),
        Some("ellipsoid")
    );
}

/// Dense samples of the whole surface (positions only).
fn surface_samples(shape: &Shape) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    match shape {
        Shape::Box(_) => {
            let n = 31;
            for (_, chart) in shape.charts() {
                let d = chart.domain();
                for i in 0..n {
                    for j in 0..n {
                        let u = d.u_min + (d.u_max - d.u_min) * i as f64 / (n - 1) as f64;
                        let v = d.v_min + (d.v_max - d.v_min) * j as f64 / (n - 1) as f64;
                        out.push(chart.eval(&Vector2::new(u, v)).position.into());
                    }
                }
            }
        }
        _ => {
            let Some(chart) = shape.chart(ChartId::new(0)) else {
                panic!("no chart")
            };
            let d = chart.domain();
            // Sphere and ellipsoid: all latitudes up to the poles; cylinder: its domain.
            let (v0, v1) = if matches!(shape, Shape::Cylinder(_)) {
                (d.v_min, d.v_max)
            } else {
                (-FRAC_PI_2, FRAC_PI_2)
            };
            let (nu, nv) = (120, 61);
            for i in 0..nu {
                for j in 0..nv {
                    let u = -PI + 2.0 * PI * i as f64 / nu as f64;
                    let v = v0 + (v1 - v0) * j as f64 / (nv - 1) as f64;
                    out.push(chart.eval(&Vector2::new(u, v)).position.into());
                }
            }
        }
    }
    out
}

/// Whether `p` is strictly inside the solid (for the cylinder: inside the infinite cylinder).
fn strictly_inside(shape: &Shape, p: &Vector3<f64>) -> bool {
    match shape {
        Shape::Box(b) => (0..3).all(|i| p[i].abs() < b.half_extents()[i]),
        Shape::Sphere(s) => p.norm() < s.radius(),
        Shape::Ellipsoid(e) => p.component_div(&e.semi_axes()).norm() < 1.0,
        Shape::Cylinder(c) => p.x.hypot(p.y) < c.radius(),
    }
}

/// Residual of the surface equation at `c` (zero on the surface; metres).
fn off_surface(shape: &Shape, c: &Vector3<f64>) -> f64 {
    match shape {
        Shape::Box(b) => {
            let h = b.half_extents();
            let outside = (0..3)
                .map(|i| (c[i].abs() - h[i]).max(0.0))
                .fold(0.0, f64::max);
            let on_a_face = (0..3).map(|i| c[i].abs() - h[i]).fold(f64::MIN, f64::max);
            outside.max(on_a_face.abs())
        }
        Shape::Sphere(s) => c.norm() - s.radius(),
        Shape::Ellipsoid(e) => {
            let a = e.semi_axes();
            (c.component_div(&a).norm() - 1.0) * a.min()
        }
        Shape::Cylinder(cy) => c.x.hypot(c.y) - cy.radius(),
    }
}

/// The size of the shape (metres), for sampling boxes and tolerances.
fn extent(shape: &Shape) -> f64 {
    match shape {
        Shape::Box(b) => b.half_extents().max(),
        Shape::Sphere(s) => s.radius(),
        Shape::Ellipsoid(e) => e.semi_axes().max(),
        Shape::Cylinder(c) => c.radius().max(c.half_length()),
    }
}

fn check_projection(shape: &Shape, p: &Vector3<f64>, samples: &[[f64; 3]], spacing: f64) {
    let proj = shape.project(p);
    let ctx = format!("{shape:?}, p = {p:?}, projection = {proj:?}");
    let Some(chart) = shape.chart(proj.chart) else {
        panic!("bad chart id: {ctx}")
    };
    let c = chart.eval(&proj.xi);
    let d = proj.signed_distance;
    let scale = extent(shape);
    assert!(
        off_surface(shape, &c.position).abs() < 1e-12 * scale.max(1.0),
        "not on surface: {ctx}"
    );
    assert!(
        ((p - c.position).norm() - d.abs()).abs() < 1e-12,
        "|p − c| ≠ |d|: {ctx}"
    );
    assert_eq!(
        d < 0.0,
        strictly_inside(shape, p) && d != 0.0,
        "sign: {ctx}"
    );
    assert!((shape.signed_distance(p) - d).abs() == 0.0);
    let in_face_interior = chart.domain().margin(&proj.xi) > 1e-9;
    if !is_planar(shape) || in_face_interior {
        let off_normal = (p - c.position - c.normal * d).norm();
        assert!(
            off_normal < 1e-9 * scale.max(1.0),
            "p − c not along n̂ ({off_normal:e}): {ctx}"
        );
    }
    if is_planar(shape) {
        assert!(proj.inside_domain, "{ctx}");
    }
    // Plain arrays: nalgebra is slow in debug builds and this loop is the hot spot of the suite.
    let q = [p.x, p.y, p.z];
    let nearest_sample = samples
        .iter()
        .map(|s| (s[0] - q[0]).powi(2) + (s[1] - q[1]).powi(2) + (s[2] - q[2]).powi(2))
        .fold(f64::INFINITY, f64::min)
        .sqrt();
    assert!(
        nearest_sample >= d.abs() - 1e-12,
        "a sample is closer ({nearest_sample}): {ctx}"
    );
    assert!(
        nearest_sample <= d.abs() + spacing,
        "no sample near ({nearest_sample}): {ctx}"
    );
}

#[test]
fn projection_is_the_closest_surface_point() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let shapes = random_shapes(&mut rng);
    for shape in &shapes {
        let samples = surface_samples(shape);
        let scale = extent(shape);
        let spacing = match shape {
            Shape::Box(b) => b.half_extents().norm() * 2.0 / 30.0,
            _ => scale * 2.0 * PI / 60.0,
        };
        let mut points: Vec<Vector3<f64>> = Vec::new();
        for _ in 0..40 {
            let mut q = || rng.random_range(-2.0..2.0);
            let mut p = Vector3::new(q(), q(), q()) * scale;
            if let Shape::Cylinder(c) = shape {
                p.z = rng.random_range(-1.0..1.0) * c.half_length();
            }
            points.push(p);
        }
        match shape {
            Shape::Box(b) => {
                // Edge and corner regions: beyond the box on two or three axes.
                let h = b.half_extents();
                for _ in 0..30 {
                    let mut p = Vector3::zeros();
                    let inside_axis = rng.random_range(0..4); // 3 means a corner region
                    for i in 0..3 {
                        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                        p[i] = if i == inside_axis {
                            rng.random_range(-h[i]..h[i])
                        } else {
                            side * (h[i] + rng.random_range(0.0..0.2))
                        };
                    }
                    points.push(p);
                }
            }
            _ => {
                // Near the surface, both sides, and near the centre.
                for _ in 0..20 {
                    let proj = shape.project(&points[rng.random_range(0..points.len())]);
                    let Some(c) = shape.eval(proj.chart, &proj.xi) else {
                        panic!()
                    };
                    points.push(c.position + c.normal * rng.random_range(-1e-3..1e-3) * scale);
                }
                points.push(Vector3::zeros());
                points.push(Vector3::new(1e-9, -2e-9, 0.0));
            }
        }
        for p in &points {
            check_projection(shape, p, &samples, spacing);
        }
    }
}

#[test]
fn cylinder_projection_beyond_the_ends_is_outside_the_domain() {
    let s = ok(Shape::cylinder(0.05, 0.1));
    let proj = s.project(&Vector3::new(0.2, 0.0, 0.3));
    assert!(!proj.inside_domain);
    assert!((proj.signed_distance - 0.15).abs() < 1e-15);
    assert!((proj.xi - Vector2::new(0.0, 0.3)).norm() < 1e-15);
}

#[test]
fn box_inside_points_go_to_the_nearest_face() {
    let s = ok(Shape::new_box(Vector3::new(0.3, 0.2, 0.1)));
    let proj = s.project(&Vector3::new(0.0, -0.15, 0.02));
    assert_eq!(s.chart_name(proj.chart), Some("-y"));
    assert!((proj.signed_distance + 0.05).abs() < 1e-15);
    // −y face: c_u = +x, so u = x; v = z.
    assert!((proj.xi - Vector2::new(0.0, 0.02)).norm() < 1e-15);
}

#[test]
fn bad_sizes_are_rejected() {
    for bad in [0.0, -0.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let check = |r: Result<Shape, SurfaceError>, parameter: &str| match r {
            Err(SurfaceError::InvalidParameter {
                parameter: p,
                value,
                ..
            }) => {
                assert_eq!(p, parameter);
                assert!(value == bad || (value.is_nan() && bad.is_nan()));
            }
            Ok(s) => panic!("accepted {bad} for {parameter}: {s:?}"),
        };
        check(Shape::sphere(bad), "radius");
        check(Shape::cylinder(bad, 0.1), "radius");
        check(Shape::cylinder(0.1, bad), "half_length");
        check(
            Shape::new_box(Vector3::new(0.1, bad, 0.1)),
            "half_extents.y",
        );
        check(Shape::ellipsoid(Vector3::new(0.1, 0.1, bad)), "semi_axes.z");
        assert!(ok(Sphere::new(0.1)).with_pole_margin(bad).is_err());
    }
    assert!(ok(Sphere::new(0.1)).with_pole_margin(FRAC_PI_2).is_err());
    assert!(ok(BoxShape::new(Vector3::repeat(0.1)))
        .with_face_origin(BoxFace::PosX, f64::INFINITY)
        .is_err());
    let msg = match Shape::sphere(-1.0) {
        Err(e) => e.to_string(),
        Ok(_) => String::new(),
    };
    assert!(
        msg.contains("radius") && msg.contains("-1") && msg.contains("positive"),
        "{msg}"
    );
}

#[test]
fn non_finite_inputs_do_not_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for shape in random_shapes(&mut rng) {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for (_, chart) in shape.charts() {
                let c = chart.eval(&Vector2::new(bad, 0.1));
                assert!(c.position.iter().any(|x| !x.is_finite()));
                let _ = chart.eval(&Vector2::new(0.1, bad));
                let _ = chart.project(&Vector3::new(0.1, bad, 0.0));
            }
            let proj = shape.project(&Vector3::new(bad, 0.0, 0.1));
            assert!(!proj.inside_domain && proj.signed_distance.is_nan());
            let _ = shape.signed_distance(&Vector3::repeat(bad));
        }
    }
}

/// A random shape of any kind for proptest: kind, three sizes and an offset seed.
fn shape_strategy() -> impl Strategy<Value = Shape> {
    (
        0usize..4,
        0.02f64..0.5,
        0.02f64..0.5,
        0.02f64..0.5,
        -0.05f64..0.05,
    )
        .prop_map(|(kind, a, b, c, u0)| match kind {
            0 => {
                let mut bx = ok(BoxShape::new(Vector3::new(a, b, c)));
                for (i, face) in BoxFace::ALL.into_iter().enumerate() {
                    bx = ok(bx.with_face_origin(face, u0 * (i as f64 - 2.5)));
                }
                Shape::from(bx)
            }
            1 => ok(Shape::sphere(a)),
            2 => ok(Shape::ellipsoid(Vector3::new(a, b, c))),
            _ => ok(Shape::cylinder(a, b)),
        })
}

/// Wrapped difference of two angles, in (−π, π].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI {
        d - 2.0 * PI
    } else {
        d
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// n̂ ⟂ ∂c/∂ξ on every chart, also slightly outside the domain (the extended chart).
    #[test]
    fn normal_is_orthogonal_to_tangents(
        shape in shape_strategy(), chart in 0usize..6, s in -0.05f64..1.05, t in -0.05f64..1.05,
    ) {
        let id = ChartId::new(chart % shape.chart_count());
        let Some(ch) = shape.chart(id) else { panic!() };
        let d = ch.domain();
        let xi = Vector2::new(d.u_min + s * (d.u_max - d.u_min), d.v_min + t * (d.v_max - d.v_min));
        let c = ch.eval(&xi);
        prop_assert!(c.normal.dot(&c.c_u()).abs() <= EXACT_TOL * c.c_u().norm());
        prop_assert!(c.normal.dot(&c.c_v()).abs() <= EXACT_TOL * c.c_v().norm());
        prop_assert!((c.normal.norm() - 1.0).abs() <= EXACT_TOL);
    }

    /// project(c(ξ) + d n̂(ξ)) = (ξ, d) for offsets well inside the local reach of the surface.
    #[test]
    fn projection_round_trips(
        shape in shape_strategy(), chart in 0usize..6,
        s in 0.0f64..1.0, t in 0.0f64..1.0, frac in -1.0f64..1.0,
    ) {
        let id = ChartId::new(chart % shape.chart_count());
        let Some(ch) = shape.chart(id) else { panic!() };
        // Offset bound: the inward reach of the surface (box: the face half size; ellipsoid:
        // the least radius of curvature e_min²/e_max).
        let reach = match &shape {
            Shape::Box(b) => b.half_extents().min(),
            Shape::Sphere(sp) => sp.radius(),
            Shape::Ellipsoid(e) => e.semi_axes().min().powi(2) / e.semi_axes().max(),
            Shape::Cylinder(c) => c.radius(),
        };
        let d = 0.2 * frac * reach;
        let dom = ch.domain();
        // Box: keep ξ farther from the face edges than |d|, so the face stays the nearest.
        let inset = if is_planar(&shape) { 1.5 * d.abs() + 1e-9 } else { 0.0 };
        let lerp = |lo: f64, hi: f64, x: f64| lo + inset + x * (hi - lo - 2.0 * inset);
        let xi = Vector2::new(
            if dom.u_periodic { dom.u_min + s * (dom.u_max - dom.u_min) } else { lerp(dom.u_min, dom.u_max, s) },
            lerp(dom.v_min, dom.v_max, t),
        );
        let c = ch.eval(&xi);
        let proj = shape.project(&(c.position + c.normal * d));
        prop_assert_eq!(proj.chart, id);
        prop_assert!((proj.signed_distance - d).abs() <= 1e-12, "d {} vs {}", proj.signed_distance, d);
        let du = if dom.u_periodic { angle_diff(proj.xi.x, xi.x) } else { proj.xi.x - xi.x };
        prop_assert!(du.abs() <= 1e-9 && (proj.xi.y - xi.y).abs() <= 1e-9, "ξ {:?} vs {:?}", proj.xi, xi);
        prop_assert!(proj.inside_domain);
    }
}
