//! Beyond the paper: the planner on curved objects with a 3D hand: an arm-mounted
//! four-fingered hand, the spatial motion space (24 main-task rows).
//! - `scenarios/ball.toml`: two fingertips slide in both coordinates of a sphere's chart to a
//!   frictionless equilibrium (the force residual; the moment residual is zero on a sphere).
//! - `scenarios/egg.toml`: on an ellipsoid, three fingertips slide until both residuals of (68)
//!   vanish.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::OnceLock;

use ambidex::claims::{planner_claims, ClaimSettings};
use ambidex::planner::{plan, PlanRecord};
use ambidex::scenario::file::ShapeSection;
use ambidex::scenario::Scenario;

/// A scenario of `scenarios/` and its planner-only run, planned once per test binary.
fn planned(
    cell: &'static OnceLock<(Scenario, PlanRecord)>,
    file: &str,
) -> &'static (Scenario, PlanRecord) {
    cell.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(file);
        let s = Scenario::from_path(&path).unwrap();
        let p = s.planner().unwrap();
        let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
        (s, r)
    })
}

fn ball() -> &'static (Scenario, PlanRecord) {
    static RUN: OnceLock<(Scenario, PlanRecord)> = OnceLock::new();
    planned(&RUN, "ball.toml")
}

fn egg() -> &'static (Scenario, PlanRecord) {
    static RUN: OnceLock<(Scenario, PlanRecord)> = OnceLock::new();
    planned(&RUN, "egg.toml")
}

fn column_of(run: &(Scenario, PlanRecord), name: &str) -> Vec<f64> {
    run.1
        .series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn column(name: &str) -> Vec<f64> {
    column_of(ball(), name)
}

/// Every extended finger's object pose error peaks below 1e-4 (m and rad, the case study's
/// bound) while the tips slide and ends below 1e-9; no step is singular, no hazard met and no
/// constraint approached.
fn assert_object_held(run: &(Scenario, PlanRecord)) {
    let (s, r) = run;
    assert_eq!(s.grasp.task_rows(), 24);
    assert_eq!(s.model.nq(), 23);
    for i in 1..=4 {
        for name in [format!("obj_err_pos_{i}"), format!("obj_err_ori_{i}")] {
            let v = column_of(run, &name);
            let peak = v.iter().copied().fold(0.0, f64::max);
            assert!(peak < 1e-4, "{}: {name} peaks at {peak}", s.name);
            assert!(*v.last().unwrap() < 1e-9, "{name} ends at {:?}", v.last());
        }
    }
    assert_eq!(r.hazards.singular_steps, 0);
    assert!(r.hazards.hazards.is_empty(), "{:?}", r.hazards.hazards);
    assert!(
        r.events.is_empty(),
        "no constraint is approached: {:?}",
        r.events
    );
}

/// Each finger's chart coordinates at recorded sample `k` (the last if beyond): the held
/// fingers' from the scenario, the sliding ones' from the recorded η.
fn chart_coordinates(run: &(Scenario, PlanRecord), sliding: &[&str], k: usize) -> Vec<(f64, f64)> {
    let s = &run.0;
    s.grasp
        .fingers
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if sliding.contains(&f.name.as_str()) {
                let at = |c: &str| {
                    let x = column_of(run, &format!("eta_{}.{c}", f.name));
                    x[k.min(x.len() - 1)]
                };
                (at("u"), at("v"))
            } else {
                (s.initial_state.eta[i][0], s.initial_state.eta[i][1])
            }
        })
        .collect()
}

/// How far finger `f`'s chart coordinates (u, v) moved over the run (rad).
fn chart_travel(run: &(Scenario, PlanRecord), f: &str) -> [f64; 2] {
    ["u", "v"].map(|coord| {
        let x = column_of(run, &format!("eta_{f}.{coord}"));
        (x.last().unwrap() - x[0]).abs()
    })
}

/// The sliding fingers move on the surface (0.05 rad at least), away from the poles; the
/// others hold their points; every planned joint stays inside its own mechanical range.
fn assert_sliding(run: &(Scenario, PlanRecord), sliding: &[&str], held: &[&str]) {
    let (s, r) = run;
    let columns = r.series.columns();
    for f in held {
        assert!(
            !columns.iter().any(|c| c == &format!("eta_{f}.u")),
            "{f}'s contact point is held"
        );
    }
    for f in sliding {
        let moved = chart_travel(run, f);
        assert!(
            moved[0].hypot(moved[1]) > 0.05,
            "{f} moved {moved:?} rad only"
        );
        let v = column_of(run, &format!("eta_{f}.v"));
        let v_max = v.iter().copied().fold(0.0, |m: f64, x| m.max(x.abs()));
        assert!(v_max < std::f64::consts::FRAC_PI_2 - 0.1, "{f} near a pole");
    }
    for (j, joint) in s.model.joints.iter().enumerate() {
        let q = column_of(run, &format!("q_{}", j + 1));
        let (lo, hi) = (joint.limits.lower, joint.limits.upper);
        assert!(
            q.iter().all(|x| (lo..=hi).contains(x)),
            "{} leaves [{lo}, {hi}]",
            joint.name
        );
    }
}

/// The unit normal n̂° of the sphere chart at (u, v), in the object frame.
fn normal(u: f64, v: f64) -> [f64; 3] {
    [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()]
}

#[test]
fn every_extended_finger_sees_the_held_ball_in_all_six_pose_coordinates() {
    assert_object_held(ball());
}

#[test]
fn the_sliding_fingertips_reach_a_frictionless_equilibrium_on_the_sphere() {
    let eps = column("eps_f");
    let (first, end) = (eps[0], *eps.last().unwrap());
    assert!(
        first > 2.0,
        "the normals start far from balance: ε_f = {first}"
    );
    assert!(end < 1e-6 * first, "ε_f {first} → {end}");
    // Independently: the unit normals of the sphere chart at the final contact points sum to
    // ~0, and ε_f is ½|Σ n̂|².
    let mut sum = [0.0; 3];
    for (u, v) in chart_coordinates(ball(), &["middle", "ring"], usize::MAX) {
        for (k, n) in normal(u, v).iter().enumerate() {
            sum[k] += n;
        }
    }
    let norm2: f64 = sum.iter().map(|x| x * x).sum();
    assert!(norm2.sqrt() < 2e-3, "|Σ n̂| = {}", norm2.sqrt());
    assert!(
        (0.5 * norm2 - end).abs() < 1e-9,
        "½|Σ n̂|² = {} vs ε_f {end}",
        0.5 * norm2
    );
}

#[test]
fn only_the_sliding_fingers_slide_and_in_both_directions_within_the_chart() {
    assert_sliding(ball(), &["middle", "ring"], &["index", "thumb"]);
    for f in ["middle", "ring"] {
        let moved = chart_travel(ball(), f);
        assert!(
            moved.iter().all(|&x| x > 0.05),
            "{f} moved {moved:?} rad only"
        );
    }
}

#[test]
fn every_extended_finger_sees_the_held_egg_in_all_six_pose_coordinates() {
    assert_object_held(egg());
}

#[test]
fn three_fingertips_slide_on_the_egg_and_the_index_holds_its_point() {
    assert_sliding(egg(), &["middle", "ring", "thumb"], &["index"]);
}

/// The ellipsoid's surface point c°(u, v) = (a cos v cos u, b cos v sin u, c sin v) and its
/// outward unit normal, from the parametrisation alone: n̂ ∝ ∂c/∂u × ∂c/∂v, oriented away from
/// the centre (independent of the library's chart, which takes n̂ from the implicit equation).
fn ellipsoid_point(semi: [f64; 3], u: f64, v: f64) -> ([f64; 3], [f64; 3]) {
    let [a, b, c] = semi;
    let (su, cu, sv, cv) = (u.sin(), u.cos(), v.sin(), v.cos());
    let point = [a * cv * cu, b * cv * su, c * sv];
    let c_u = [-a * cv * su, b * cv * cu, 0.0];
    let c_v = [-a * sv * cu, -b * sv * su, c * cv];
    let n = cross(c_u, c_v);
    let outward = if (0..3).map(|k| n[k] * point[k]).sum::<f64>() < 0.0 {
        -1.0
    } else {
        1.0
    };
    let norm = n.iter().map(|x| x * x).sum::<f64>().sqrt();
    (point, n.map(|x| outward * x / norm))
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// ε_f = ½|Σ n̂_i|² and ε_m = ½|Σ c_i × n̂_i|² of (68) (about the object frame's origin, the
/// ellipsoid's centre) from each finger's chart coordinates.
fn residuals(semi: [f64; 3], coordinates: &[(f64, f64)]) -> (f64, f64) {
    let (mut sum_n, mut sum_m) = ([0.0; 3], [0.0; 3]);
    for &(u, v) in coordinates {
        let (c, n) = ellipsoid_point(semi, u, v);
        let moment = cross(c, n);
        for k in 0..3 {
            sum_n[k] += n[k];
            sum_m[k] += moment[k];
        }
    }
    let half_sq = |x: [f64; 3]| 0.5 * x.iter().map(|e| e * e).sum::<f64>();
    (half_sq(sum_n), half_sq(sum_m))
}

#[test]
fn the_egg_grasp_reaches_a_frictionless_equilibrium_in_force_and_moment() {
    // (68) in full: off a sphere the normals miss the centre, so the moment residual starts
    // well away from zero (it is identically zero on ball.toml's sphere), and both converge.
    let (f, m) = (column_of(egg(), "eps_f"), column_of(egg(), "eps_m"));
    let (f0, f1, m0, m1) = (f[0], *f.last().unwrap(), m[0], *m.last().unwrap());
    assert!(f0 > 2.0, "ε_f starts at {f0}");
    assert!(
        m0 > 1e-5,
        "ε_m starts at {m0}: the moment residual is not trivial here"
    );
    assert!(f1 < 1e-8 * f0, "ε_f {f0} → {f1}");
    assert!(m1 < 1e-3 * m0, "ε_m {m0} → {m1}");
    // Independently, from the chart coordinates at the start and at the end and the
    // ellipsoid's parametrisation: the recorded residuals are ½ of |Σ n̂|² and |Σ c × n̂|².
    let semi = match &egg().0.file.object.shape {
        ShapeSection::Ellipsoid { semi_axes } => *semi_axes,
        other => panic!("egg.toml's object is {other:?}"),
    };
    let sliding = ["middle", "ring", "thumb"];
    for (at, coordinates, recorded) in [
        ("start", chart_coordinates(egg(), &sliding, 0), (f0, m0)),
        (
            "end",
            chart_coordinates(egg(), &sliding, usize::MAX),
            (f1, m1),
        ),
    ] {
        let (eps_f, eps_m) = residuals(semi, &coordinates);
        assert!(
            (eps_f - recorded.0).abs() < 1e-6 * recorded.0 + 1e-15,
            "{at}: ½|Σ n̂|² = {eps_f} vs ε_f {}",
            recorded.0
        );
        assert!(
            (eps_m - recorded.1).abs() < 1e-6 * recorded.1 + 1e-15,
            "{at}: ½|Σ c × n̂|² = {eps_m} vs ε_m {}",
            recorded.1
        );
    }
    // A moment arm of unit forces below 0.1 mm.
    assert!(
        (2.0 * m1).sqrt() < 1e-4,
        "|Σ c × n̂| = {}",
        (2.0 * m1).sqrt()
    );
}

#[test]
fn every_recorded_column_is_named_once() {
    // egg.toml has two frictionless-equilibrium tasks; each could record ε_f and ε_m, which
    // are the same quantities: they are recorded once.
    for run in [ball(), egg()] {
        let columns = run.1.series.columns();
        let mut sorted = columns.to_vec();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), columns.len(), "{}: {columns:?}", run.0.name);
        assert_eq!(columns.iter().filter(|c| *c == "eps_m").count(), 1);
    }
}

#[test]
fn the_case_study_claims_about_tasks_a_scenario_lacks_are_left_out() {
    // The ball's one task (the force residual) is none of Fig. 6(a)'s tasks 2-4, nor the
    // moment residual of 6(d): those claims were reported as not met. The egg adds ε_m.
    let figures = |run: &(Scenario, PlanRecord)| -> Vec<&'static str> {
        let settings = ClaimSettings::for_scenario(&run.0);
        planner_claims(&run.1.series, &run.1.events, &settings)
            .iter()
            .map(|c| c.figure)
            .collect()
    };
    let ball = figures(ball());
    for absent in ["Fig. 6(a)", "Fig. 6(a) pattern", "Fig. 6(d)", "Fig. 6(e)"] {
        assert!(!ball.contains(&absent), "{absent} in {ball:?}");
    }
    for present in ["Fig. 5", "Fig. 6(b)", "Fig. 6(c)", "no violation"] {
        assert!(ball.contains(&present), "{present} not in {ball:?}");
    }
    let egg = figures(egg());
    assert!(egg.contains(&"Fig. 6(d)"), "{egg:?}");
    assert!(
        !egg.contains(&"Fig. 6(a)") && !egg.contains(&"Fig. 6(a) pattern"),
        "{egg:?}"
    );
}
