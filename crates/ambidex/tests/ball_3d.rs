//! Beyond the paper: the planner on a curved object with a 3D hand (`scenarios/ball.toml`): an
//! arm-mounted four-fingered hand, the spatial motion space (24 main-task rows), two
//! fingertips sliding in both coordinates of a sphere's chart to a frictionless equilibrium.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::OnceLock;

use ambidex::planner::{plan, PlanRecord};
use ambidex::scenario::Scenario;

fn ball() -> &'static (Scenario, PlanRecord) {
    static RUN: OnceLock<(Scenario, PlanRecord)> = OnceLock::new();
    RUN.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/ball.toml");
        let s = Scenario::from_path(&path).unwrap();
        let p = s.planner().unwrap();
        let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
        (s, r)
    })
}

fn column(name: &str) -> Vec<f64> {
    ball()
        .1
        .series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// The unit normal n̂° of the sphere chart at (u, v), in the object frame.
fn normal(u: f64, v: f64) -> [f64; 3] {
    [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()]
}

#[test]
fn every_extended_finger_sees_the_held_ball_in_all_six_pose_coordinates() {
    // The CLIK lag while the tips slide stays below 0.1 mm and 0.1 mrad (the case study's
    // bound) and ends below 1e-9 (the case study's end bound is 1e-6).
    let (s, r) = ball();
    assert_eq!(s.grasp.task_rows(), 24);
    assert_eq!(s.model.nq(), 23);
    for i in 1..=4 {
        for name in [format!("obj_err_pos_{i}"), format!("obj_err_ori_{i}")] {
            let v = column(&name);
            let peak = v.iter().copied().fold(0.0, f64::max);
            assert!(peak < 1e-4, "{name} peaks at {peak}");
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

#[test]
fn the_sliding_fingertips_reach_a_frictionless_equilibrium_on_the_sphere() {
    let (s, _) = ball();
    let eps = column("eps_f");
    let (first, end) = (eps[0], *eps.last().unwrap());
    assert!(
        first > 2.0,
        "the normals start far from balance: ε_f = {first}"
    );
    assert!(end < 1e-6 * first, "ε_f {first} → {end}");
    // Independently: the unit normals of the sphere chart at the final contact points (the
    // held fingers' from the scenario, the sliding ones' from the recorded η) sum to ~0, and
    // ε_f is ½|Σ n̂|².
    let mut sum = [0.0; 3];
    for (i, f) in s.grasp.fingers.iter().enumerate() {
        let (u, v) = match f.name.as_str() {
            "middle" | "ring" => (
                *column(&format!("eta_{}.u", f.name)).last().unwrap(),
                *column(&format!("eta_{}.v", f.name)).last().unwrap(),
            ),
            _ => (s.initial_state.eta[i][0], s.initial_state.eta[i][1]),
        };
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
    let (s, _) = ball();
    let columns = ball().1.series.columns();
    for held in ["index", "thumb"] {
        assert!(
            !columns.iter().any(|c| c == &format!("eta_{held}.u")),
            "{held}'s contact point is held"
        );
    }
    for slider in ["middle", "ring"] {
        for coord in ["u", "v"] {
            let x = column(&format!("eta_{slider}.{coord}"));
            let moved = (x.last().unwrap() - x[0]).abs();
            assert!(moved > 0.05, "{slider}.{coord} moved {moved} rad only");
        }
        let v = column(&format!("eta_{slider}.v"));
        let v_max = v.iter().copied().fold(0.0, |m: f64, x| m.max(x.abs()));
        assert!(
            v_max < std::f64::consts::FRAC_PI_2 - 0.1,
            "{slider} near a pole"
        );
    }
    // Every planned joint stays inside its own mechanical range.
    for (j, joint) in s.model.joints.iter().enumerate() {
        let q = column(&format!("q_{}", j + 1));
        let (lo, hi) = (joint.limits.lower, joint.limits.upper);
        assert!(
            q.iter().all(|x| (lo..=hi).contains(x)),
            "{} leaves [{lo}, {hi}]",
            joint.name
        );
    }
}
