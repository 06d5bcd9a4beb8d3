//! Beyond the paper: the finger–object clearance cost (`kind = "object_clearance"`), on the 3D
//! hand holding the ball of `scenarios/ball.toml`: its value against the sphere's distance
//! computed here from the link points, its gradient against finite differences, the scenario
//! field's checks, and the plan of `scenarios/ball_clearance.toml`, in which it keeps the
//! finger links off the ball.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
mod fixtures;

use std::path::{Path, PathBuf};

use ambidex::grasp::{Grasp, GraspKinematics, GraspState};
use ambidex::kinematics::MotionSpace;
use ambidex::model::Model;
use ambidex::planner::constraints::{Constraint, ObjectClearance};
use ambidex::planner::tasks::TaskContext;
use ambidex::planner::{plan, PlanRecord};
use ambidex::scenario::Scenario;
use ambidex::spatial::Placement;
use nalgebra::{DVector, Vector3};

fn ball_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/ball.toml")
}

fn ball() -> Scenario {
    Scenario::from_path(&ball_path()).unwrap()
}

/// The cost with clearance `ds` (k = 1, γ = 1) over `per_link` points a link.
fn clearance(s: &Scenario, ds: f64, per_link: usize) -> ObjectClearance {
    ObjectClearance::new(&s.model, &s.grasp, s.object_pose, ds, 1.0, 1.0, per_link)
}

/// (C, ∇C, the smallest clearance) at a state, the gradient added into zeros.
fn eval(s: &Scenario, c: &ObjectClearance, st: &GraspState) -> (f64, DVector<f64>, f64) {
    eval_on(&s.model, &s.grasp, c, st)
}

fn eval_on(
    model: &Model,
    grasp: &Grasp,
    c: &ObjectClearance,
    st: &GraspState,
) -> (f64, DVector<f64>, f64) {
    let mut gk = GraspKinematics::new(model, grasp);
    gk.update(model, grasp, st).unwrap();
    let ctx = TaskContext {
        model,
        grasp,
        state: st,
        kinematics: &gk,
        object_targets: &[],
    };
    let mut g = DVector::zeros(grasp.n_tilde());
    let cost = c.add_gradient(&ctx, 1.0, &mut g);
    assert_eq!(cost, c.cost(&ctx));
    (cost, g, c.min_clearance(&ctx))
}

/// The ball's start with the finger joints bent a little further in, so more link points come
/// near the surface.
fn squeezed(s: &Scenario, by: f64) -> GraspState {
    let mut st = s.initial_state.clone();
    for (j, joint) in s.model.joints.iter().enumerate() {
        if !joint.name.starts_with("joint") {
            st.q[j] += by;
        }
    }
    st
}

/// The link points and their distance from the sphere, computed here: per finger, the joints
/// between its palm frame and its tip frame, `per_link` points from each joint's origin towards
/// the next joint (the tip frame after the last).
fn sphere_distances(s: &Scenario, st: &GraspState, per_link: usize) -> Vec<f64> {
    let mut gk = GraspKinematics::new(&s.model, &s.grasp);
    gk.update(&s.model, &s.grasp, st).unwrap();
    let data = &gk.kinematics;
    let centre = s.object_pose.translation.vector;
    let radius = match &s.file.object.shape {
        ambidex::scenario::file::ShapeSection::Sphere { radius } => *radius,
        other => panic!("not a sphere: {other:?}"),
    };
    let mut out = Vec::new();
    for f in &s.grasp.fingers {
        let palm = s.model.frame_support(f.palm_frame);
        let chain: Vec<_> = s
            .model
            .frame_support(f.tip_frame)
            .iter()
            .filter(|j| !palm.contains(j))
            .copied()
            .collect();
        for (k, j) in chain.iter().enumerate() {
            let a: Vector3<f64> = data.joint_placements[j.0].translation.vector;
            let b = match chain.get(k + 1) {
                Some(n) => data.joint_placements[n.0].translation.vector,
                None => data.frame_placements[f.tip_frame.0].translation.vector,
            };
            for p in 0..per_link {
                let x = a + (b - a) * (p as f64 / per_link as f64);
                out.push((x - centre).norm() - radius);
            }
        }
    }
    out
}

/// (d_s/d − 1)², and its tangent below a quarter of d_s (where d_s/d − 1 = 3 and the slope
/// is −2 · 3 · d_s/(d_s/4)² = −96/d_s).
fn term(ds: f64, d: f64) -> f64 {
    let floor = 0.25 * ds;
    if d > ds {
        0.0
    } else if d >= floor {
        (ds / d - 1.0).powi(2)
    } else {
        9.0 - 96.0 / ds * (d - floor)
    }
}

#[test]
fn the_cost_sums_the_barrier_over_the_link_points() {
    let s = ball();
    for (ds, per_link, by) in [(0.02, 2, 0.0), (0.03, 3, 0.1), (0.04, 1, 0.2)] {
        let c = clearance(&s, ds, per_link);
        let st = squeezed(&s, by);
        let d = sphere_distances(&s, &st, per_link);
        // Four fingers of four joints below the palm.
        assert_eq!(c.point_count(), 16 * per_link);
        assert_eq!(d.len(), c.point_count());
        let expected: f64 = d.iter().map(|&d| term(ds, d)).sum();
        let (cost, _, min) = eval(&s, &c, &st);
        assert!(
            (cost - expected).abs() <= 1e-12 * expected.max(1.0),
            "d_s {ds}: {cost} vs {expected}"
        );
        let nearest = d.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((min - nearest).abs() < 1e-12, "{min} vs {nearest}");
        assert!(
            d.iter().filter(|&&d| d < ds).count() >= 3,
            "d_s {ds}: {d:?}"
        );
    }
    // Bent in by 0.2 rad some link points are within a quarter of d_s = 40 mm: the linear
    // continuation is in use.
    let d = sphere_distances(&s, &squeezed(&s, 0.2), 1);
    assert!(d.iter().any(|&d| d < 0.01), "{d:?}");
}

/// ∇C against central differences over every column of q̃, at `st`; returns the number of
/// non-zero entries. The contact-variable columns must be zero (a cost of q).
fn assert_gradient(model: &Model, grasp: &Grasp, c: &ObjectClearance, st: &GraspState) -> usize {
    const H: f64 = 1e-6;
    let (_, g, _) = eval_on(model, grasp, c, st);
    let n = grasp.n_tilde();
    let mut q0 = DVector::zeros(n);
    grasp.pack(st, &mut q0);
    let mut moved = st.clone();
    let mut at = |q: &DVector<f64>| {
        grasp.unpack(q, &mut moved);
        eval_on(model, grasp, c, &moved).0
    };
    let scale = g.amax();
    let mut nonzero = 0;
    for k in 0..n {
        let (mut plus, mut minus) = (q0.clone(), q0.clone());
        plus[k] += H;
        minus[k] -= H;
        let fd = (at(&plus) - at(&minus)) / (2.0 * H);
        assert!(
            (g[k] - fd).abs() <= 1e-6 * scale + 1e-9,
            "∂C/∂q̃[{k}] {} vs differences {fd}",
            g[k]
        );
        if g[k].abs() > 1e-6 * scale {
            nonzero += 1;
        }
    }
    assert!(g.rows(grasp.nq, n - grasp.nq).iter().all(|x| *x == 0.0));
    nonzero
}

#[test]
fn the_gradient_matches_central_differences() {
    // The ball: the finger joints (and the arm's, which move every link) carry it.
    let s = ball();
    for (ds, per_link, by) in [(0.03, 3, 0.1), (0.04, 2, 0.2)] {
        let c = clearance(&s, ds, per_link);
        let nonzero = assert_gradient(&s.model, &s.grasp, &c, &squeezed(&s, by));
        assert!(nonzero >= 12, "d_s {ds}: {nonzero} non-zero entries");
    }
    // The egg's ellipsoid (scenarios/egg.toml), its distance by the closest-point projection.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/egg.toml");
    let egg = Scenario::from_path(&path).unwrap();
    let c = clearance(&egg, 0.03, 2);
    assert!(assert_gradient(&egg.model, &egg.grasp, &c, &squeezed(&egg, 0.1)) >= 12);
    // Cartesian fingers of prismatic joints at a box: finger 1's links end at prismatic joints,
    // whose frames after their motion are not on the link before them.
    // Finger 1 (x, y, z joints) moved 120 mm along y and 90 mm along z, past the +x face's
    // edges (the box is 100 x 60 x 40 mm): the points along its links are off the face, and
    // every joint changes their distance (with the after-motion frame of the next joint as a
    // link's end, ∂C/∂q_y came out 178 against the differences' 421).
    let (model, grasp, mut st) = fixtures::two_point_grasp(0.0745, &[], MotionSpace::Spatial);
    st.q[3] = 0.002;
    st.q[4] = 0.12;
    st.q[5] = 0.09;
    let c = ObjectClearance::new(&model, &grasp, Placement::identity(), 0.2, 1.0, 1.0, 3);
    assert_eq!(c.point_count(), 9);
    assert!(assert_gradient(&model, &grasp, &c, &st) >= 3);
}

/// `scenarios/ball.toml` with one more constraint table, `fields` its lines after the kind.
fn with_clearance(fields: &str) -> Result<Scenario, String> {
    let path = ball_path();
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[planner.constraints]]\nkind = \"object_clearance\"\n"
        + fields;
    let dir = path.parent().unwrap();
    let s = Scenario::from_toml(&text, "ball.toml", dir).map_err(|e| e.to_string())?;
    s.planner().map_err(|e| e.to_string())?;
    Ok(s)
}

#[test]
fn two_clearance_constraints_record_two_columns_each() {
    let text = std::fs::read_to_string(ball_path()).unwrap()
        + "\n[[planner.constraints]]\nkind = \"object_clearance\"\nclearance = 0.006\ngain = 1.0\n"
        + "\n[[planner.constraints]]\nkind = \"object_clearance\"\nclearance = 0.004\ngain = 1.0\npoints_per_link = 4\n";
    let s = Scenario::from_toml(&text, "ball.toml", ball_path().parent().unwrap()).unwrap();
    let p = s.planner().unwrap();
    let columns = ambidex::planner::plan_columns(&s.model, &s.grasp, &p);
    let named = |prefix: &str| {
        columns
            .iter()
            .filter(|c| c.starts_with(prefix))
            .cloned()
            .collect::<Vec<_>>()
    };
    assert_eq!(
        named("cost_object_clearance"),
        ["cost_object_clearance", "cost_object_clearance_2"]
    );
    assert_eq!(
        named("min_link_clearance"),
        ["min_link_clearance", "min_link_clearance_2"]
    );
    // Each column is its own constraint's: a finer sampling finds the links no farther off.
    let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 100).unwrap();
    let first = r.series.column("min_link_clearance").unwrap();
    let second = r.series.column("min_link_clearance_2").unwrap();
    assert!(
        first.iter().zip(second.iter()).all(|(a, b)| b <= a),
        "{first:?} {second:?}"
    );
    assert!(
        first.iter().zip(second.iter()).any(|(a, b)| b < a),
        "{first:?} {second:?}"
    );
}

#[test]
fn the_scenario_field_builds_the_cost_and_names_bad_values() {
    let s = with_clearance("clearance = 0.006\ngain = 1.0\n").unwrap();
    let p = s.planner().unwrap();
    assert_eq!(p.constraints[2].name(), "object_clearance");
    assert_eq!(p.constraints[2].weight(), 1.0);
    for (fields, field) in [
        (
            "clearance = 0.006\ngain = 1.0\npoints_per_link = 0\n",
            "planner.constraints[2].points_per_link",
        ),
        (
            "clearance = -0.006\ngain = 1.0\n",
            "planner.constraints[2].clearance",
        ),
        (
            "clearance = 0.006\ngain = 1.0\nweight = 0.0\n",
            "planner.constraints[2].weight",
        ),
        ("clearance = 0.006\n", "gain"),
    ] {
        let e = with_clearance(fields).err().unwrap_or_default();
        assert!(e.contains(field), "{fields}: {e}");
    }
}

/// The plan of `scenarios/<file>` and the smallest link clearance along it (2 points a link).
fn plan_of(file: &str) -> (PlanRecord, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    let s = Scenario::from_path(&path).unwrap();
    let p = s.planner().unwrap();
    let c = clearance(&s, 0.006, 2);
    let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
    let mut st = s.initial_state.clone();
    let min = r
        .q_tilde
        .iter()
        .map(|q| {
            s.grasp.unpack(q, &mut st);
            eval(&s, &c, &st).2
        })
        .fold(f64::INFINITY, f64::min);
    (r, min)
}

#[test]
fn the_cost_keeps_the_finger_links_off_the_ball() {
    // scenarios/ball_clearance.toml: ball.toml with the cost, d_s = 6 mm, k = 1, γ = 0.1.
    let (free, free_min) = plan_of("ball.toml");
    let (kept, kept_min) = plan_of("ball_clearance.toml");
    // ball_clearance.toml's [2] appended the cost after ball.toml's two constraints.
    let costs = |r: &PlanRecord| {
        r.series
            .columns()
            .iter()
            .filter(|n| n.starts_with("cost_"))
            .cloned()
            .collect::<Vec<_>>()
    };
    let mut expected = costs(&free);
    expected.push("cost_object_clearance".into());
    assert_eq!(costs(&kept), expected);
    assert!(free.series.column("cost_object_clearance").is_none());
    let cost = kept.series.column("cost_object_clearance").unwrap();
    let peak = cost.iter().copied().fold(0.0, f64::max);
    // Measured: 0 at the start (every link point 6 mm or more off the ball), a peak of 2.6e-3
    // as the sliding tips draw the links in, 1e-7 at the end.
    assert_eq!(cost[0], 0.0);
    assert!(peak > 1e-3, "{peak}");
    assert!(*cost.last().unwrap() < 1e-3 * peak, "{cost:?}");
    // Measured: the links come within 2.5 mm of the ball without the cost, 5.8 mm with it.
    assert!(free_min < 0.003, "{free_min}");
    assert!(kept_min > 0.0055, "{kept_min}");
    // The history records that clearance (the scenario's constraint measures the same
    // points), so the figures above can be read off the CSV.
    assert!(free.series.column("min_link_clearance").is_none());
    let recorded = kept.series.column("min_link_clearance").unwrap();
    let recorded_min = recorded.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        (recorded_min - kept_min).abs() < 1e-12,
        "{recorded_min} {kept_min}"
    );
    // (35) never blames the task: it acts on the contact variables alone, the cost on q.
    assert!(kept.events.is_empty(), "{:?}", kept.events);
    // The task still finishes: measured ε_f 1.4e-6 at 2 s (8.5e-7 without the cost).
    let eps = *kept.series.column("eps_f").unwrap().last().unwrap();
    assert!(eps < 3e-6, "{eps}");
    // The barrier's zero slope at d_s keeps q̃̇_d continuous as points come within d_s: the
    // largest change of a planned joint rate from one 1 ms step to the next is 0.25 rad/s
    // (0.09 without the cost). (77)'s form k (d_s − d)/d², whose slope jumps to k/d_s² there,
    // gave 2.4 rad/s, at γ = 3e-5, where it held the links about as far off (5.6 mm).
    let jump = (1..)
        .map_while(|j| kept.series.column(&format!("qdot_{j}")))
        .map(|v| {
            v.windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(jump < 0.5, "{jump}");
}

#[test]
fn the_cost_reads_only_the_forward_kinematics_and_allocates_nothing() {
    // The prediction (32) updates only the forward kinematics and the finger frames
    // (GraspKinematics::update_finger_frames) for a cost that reads them.
    let s = ball();
    let c = clearance(&s, 0.03, 2);
    assert!(c.reads_finger_frames());
    let (a, b) = (squeezed(&s, 0.1), squeezed(&s, 0.2));
    let mut partial = GraspKinematics::new(&s.model, &s.grasp);
    partial.update(&s.model, &s.grasp, &a).unwrap();
    partial
        .update_finger_frames(&s.model, &s.grasp, &b)
        .unwrap();
    let ctx = TaskContext {
        model: &s.model,
        grasp: &s.grasp,
        state: &b,
        kinematics: &partial,
        object_targets: &[],
    };
    assert_eq!(c.cost(&ctx), eval(&s, &c, &b).0);
    let mut g = DVector::zeros(s.grasp.n_tilde());
    let allocations = common::allocations_in(|| {
        c.add_gradient(&ctx, 1.0, &mut g);
        c.cost(&ctx);
    });
    assert_eq!(allocations, 0);
}
