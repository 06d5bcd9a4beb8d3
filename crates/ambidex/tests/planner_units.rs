//! Unit tests of the motion planner of Section III-A, (25)-(39), and of the tasks and
//! constraints of Section IV-C, (68)-(77):
//! 1. every task Jacobian against central differences of its value over q̃;
//! 2. every constraint gradient against central differences of its cost;
//! 3. the W-weighted pseudo-inverse and the null projectors of [`RowSpace`] and of the main
//!    task's block factorization [`MainTaskQr`];
//! 4. strict priority: a lower task never disturbs the main task or a higher task;
//! 5. the two-layer supervisor (32)-(37) on a hand-built grasp with known answers;
//! 6. the smooth transitions (38) against instant switching on the case study.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod fixtures;

use std::sync::OnceLock;

use ambidex::contact::{ContactMask, ContactVariable, ElasticPad, ExtendedFinger, PadReference};
use ambidex::grasp::{Grasp, GraspKinematics, GraspState};
use ambidex::kinematics::MotionSpace;
use ambidex::model::{FrameId, JointId, Model};
use ambidex::planner::constraints::{Constraint, FingerCollision, FingerPoints, JointLimitCost};
use ambidex::planner::tasks::{
    FrictionlessEquilibrium, Manipulability, ManipulabilityIndex, SecondaryTask,
    SymmetricPlacement, TaskContext,
};
use ambidex::planner::{
    plan, MainTaskQr, ObjectTrajectory, Planner, PlannerState, PlannerWorkspace, PriorityScheme,
    RowSpace, StepReport, SupervisorSettings, TransitionProfile, RANK_TOLERANCE,
};
use ambidex::scenario::Scenario;
use ambidex::spatial::Placement;
use ambidex::surface::{ChartId, Shape};
use fixtures::{cartesian_fingers, two_point_grasp, XYZ};
use nalgebra::{DMatrix, DVector, Matrix3, Point3, Vector2, Vector3, Vector5};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Shared helpers.

fn scenario() -> &'static Scenario {
    static S: OnceLock<Scenario> = OnceLock::new();
    S.get_or_init(|| Scenario::paper().unwrap())
}

/// Central-difference step over q̃ (rad, m).
const H: f64 = 1e-6;

/// A case-study state perturbed with a seed: joints by ±`dq` rad, the free contact variables
/// (u of tips 3, 4 and every free angle) by ±`deta`.
fn perturbed(s: &Scenario, seed: u64, dq: f64, deta: f64) -> GraspState {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = s.initial_state.clone();
    st.delta_l = s
        .pad_references
        .iter()
        .map(|r| r.compression(0.0).0)
        .collect();
    for q in st.q.iter_mut() {
        *q += rng.random_range(-dq..dq);
    }
    for (f, eta) in s.grasp.fingers.iter().zip(st.eta.iter_mut()) {
        for k in f.mask.free_indices() {
            eta[k] += rng.random_range(-deta..deta);
        }
    }
    st
}

/// [`perturbed`], with tip 4 moved back along the bottom face to x = +5 mm (u = 59.5 mm).
/// The case study starts with the tips at x = −30, +15 mm (top) and −30, +12 mm (bottom), so
/// m = x₃ − x₄ = 3 mm and ε_m = ½m² = 4.5e-6 only: the ±`deta` of u can nearly cancel it. With
/// x₄ = +5 mm, |m| = 10 mm ± 2·`deta`: ε_m ≥ 8e-6 for `deta` ≤ 3 mm.
fn off_balance(s: &Scenario, seed: u64, dq: f64, deta: f64) -> GraspState {
    let mut st = perturbed(s, seed, dq, deta);
    st.eta[3][0] += 0.0595 - s.initial_state.eta[3][0];
    st
}

/// Kinematics at a state.
fn kinematics(model: &Model, grasp: &Grasp, state: &GraspState) -> GraspKinematics {
    let mut gk = GraspKinematics::new(model, grasp);
    gk.update(model, grasp, state).unwrap();
    gk
}

/// σ_t and J_t at a state, J_t into a zeroed dim × n_tilde matrix as the planner does.
fn task_eval(
    model: &Model,
    grasp: &Grasp,
    task: &dyn SecondaryTask,
    state: &GraspState,
) -> (Vec<f64>, DMatrix<f64>) {
    let gk = kinematics(model, grasp, state);
    let ctx = TaskContext {
        model,
        grasp,
        state,
        kinematics: &gk,
        object_targets: &[],
    };
    let mut sigma = vec![f64::NAN; task.dim()];
    let mut jac = DMatrix::zeros(task.dim(), grasp.n_tilde());
    task.evaluate(&ctx, &mut sigma, &mut jac);
    (sigma, jac)
}

/// C_s and ∇C_s at a state (the gradient added into zeros with scale 1).
fn constraint_eval(
    model: &Model,
    grasp: &Grasp,
    c: &dyn Constraint,
    state: &GraspState,
) -> (f64, DVector<f64>) {
    let gk = kinematics(model, grasp, state);
    let ctx = TaskContext {
        model,
        grasp,
        state,
        kinematics: &gk,
        object_targets: &[],
    };
    let mut g = DVector::zeros(grasp.n_tilde());
    c.add_gradient(&ctx, 1.0, &mut g);
    (c.cost(&ctx), g)
}

/// Central differences of `f` (a vector function of the state) over every column of q̃,
/// moving q̃ through `grasp.pack` / `grasp.unpack`.
fn fd_jacobian(
    grasp: &Grasp,
    state: &GraspState,
    rows: usize,
    mut f: impl FnMut(&GraspState) -> Vec<f64>,
) -> DMatrix<f64> {
    let n = grasp.n_tilde();
    let mut q0 = DVector::zeros(n);
    grasp.pack(state, &mut q0);
    let mut out = DMatrix::zeros(rows, n);
    let mut st = state.clone();
    for c in 0..n {
        let mut q = q0.clone();
        q[c] += H;
        grasp.unpack(&q, &mut st);
        let plus = f(&st);
        q[c] = q0[c] - H;
        grasp.unpack(&q, &mut st);
        let minus = f(&st);
        for r in 0..rows {
            out[(r, c)] = (plus[r] - minus[r]) / (2.0 * H);
        }
    }
    out
}

/// Analytic vs finite differences, row by row (relative to the row's largest entry), plus the
/// MuJoCo-style check that the analytic Jacobian is not trivially small: every entry that the
/// differences see as non-zero is non-zero analytically and at least `min_nonzero` entries are.
/// Returns the number of non-zero entries.
fn assert_jacobian(
    name: &str,
    analytic: &DMatrix<f64>,
    fd: &DMatrix<f64>,
    min_nonzero: usize,
) -> usize {
    assert_eq!(analytic.shape(), fd.shape());
    let mut nonzero = 0;
    for r in 0..fd.nrows() {
        let scale = fd.row(r).amax().max(analytic.row(r).amax());
        for c in 0..fd.ncols() {
            let (a, d) = (analytic[(r, c)], fd[(r, c)]);
            assert!(
                (a - d).abs() <= 1e-6 * scale + 1e-10,
                "{name}: J[{r},{c}] analytic {a:.9e} vs differences {d:.9e} (row scale {scale:.3e})\nanalytic {analytic}\ndifferences {fd}"
            );
            if d.abs() > 1e-4 * scale && scale > 1e-9 {
                assert!(
                    a != 0.0,
                    "{name}: J[{r},{c}] is zero, differences give {d:e}"
                );
                nonzero += 1;
            }
        }
    }
    assert!(
        nonzero >= min_nonzero,
        "{name}: only {nonzero} non-zero entries, expected at least {min_nonzero}\n{analytic}"
    );
    nonzero
}

fn joint(model: &Model, name: &str) -> usize {
    model.joint_id(name).unwrap().0
}

/// The simplified manipulability groups of the case study (73).
fn simplified_groups(model: &Model) -> Vec<Vec<JointId>> {
    [
        vec!["j2", "j3", "j4", "j5"],
        vec!["j2", "j6", "j7"],
        vec!["j9", "j10", "j11", "j12"],
        vec!["j9", "j13", "j14"],
    ]
    .iter()
    .map(|g| g.iter().map(|n| model.joint_id(n).unwrap()).collect())
    .collect()
}

/// The u column of finger `i` in q̃ (tips 3, 4 of the case study).
fn u_column(grasp: &Grasp, i: usize) -> usize {
    let f = &grasp.fingers[i];
    grasp.eta_offset(i) + f.mask.free_indices().position(|k| k == 0).unwrap()
}

// ---------------------------------------------------------------------------------------------
// 1. Task Jacobians against central differences of the task values.

#[test]
fn symmetric_placement_jacobian_matches_differences_and_formula_71() {
    let s = scenario();
    let p = s.planner().unwrap();
    let task = p.tasks[1].as_ref();
    assert_eq!(task.name(), "symmetric placement");
    for seed in 0..3 {
        let st = perturbed(s, seed, 0.03, 0.003);
        let (sigma, jac) = task_eval(&s.model, &s.grasp, task, &st);
        // (71) with ξ̄ = 0: σ = |ξ_d − ξ| of u (tips 3, 4; targets -30 mm and 84.5 mm).
        for (row, (i, target)) in [(2usize, -0.03), (3, 0.0845)].into_iter().enumerate() {
            let d = target - st.eta[i][0];
            assert!(
                d.abs() > 100.0 * H,
                "seed {seed}: too close to the kink of (71)"
            );
            assert!((sigma[row] - d.abs()).abs() < 1e-15);
            // ∂σ/∂u = −sign(ξ_d − ξ): the only entry of the row.
            assert_eq!(jac[(row, u_column(&s.grasp, i))], -d.signum());
        }
        let fd = fd_jacobian(&s.grasp, &st, 2, |x| {
            task_eval(&s.model, &s.grasp, task, x).0
        });
        assert_eq!(assert_jacobian("symmetric placement", &jac, &fd, 2), 2);
    }
    // Both signs of the slope occur at the initial state (tip 3 moves to −u, tip 4 to +u).
    let (_, jac) = task_eval(&s.model, &s.grasp, task, &s.initial_state);
    assert_eq!(jac[(0, u_column(&s.grasp, 2))], 1.0);
    assert_eq!(jac[(1, u_column(&s.grasp, 3))], -1.0);
}

#[test]
fn symmetric_placement_on_v_places_the_second_chart_coordinate() {
    // Beyond the paper: (71) on ξ_i = v, for fingers sliding on a 2D chart (the right pinch of
    // scenarios/dual_hand.toml, u and v free).
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/dual_hand.toml");
    let s = Scenario::from_path(&path).unwrap();
    let st = &s.initial_state;
    let task = SymmetricPlacement::new(vec![2, 3], vec![0.02, -0.03], vec![0.0, 0.0], 1.0)
        .on(ContactVariable::V);
    let (sigma, jac) = task_eval(&s.model, &s.grasp, &task, st);
    for (row, (i, target)) in [(2usize, 0.02), (3, -0.03)].into_iter().enumerate() {
        let d = target - st.eta[i][1];
        assert!((sigma[row] - d.abs()).abs() < 1e-15, "{sigma:?}");
        let f = &s.grasp.fingers[i];
        let v_column = s.grasp.eta_offset(i) + f.mask.free_indices().position(|k| k == 1).unwrap();
        assert_eq!(jac[(row, v_column)], -d.signum());
    }
    let fd = fd_jacobian(&s.grasp, st, 2, |x| {
        task_eval(&s.model, &s.grasp, &task, x).0
    });
    assert_eq!(assert_jacobian("symmetric placement on v", &jac, &fd, 2), 2);
    // Its recorded columns are its own, beside a task on u of the same fingers.
    assert_eq!(task.channels(), ["sigma_s3_v", "sigma_s4_v"]);
    let gk = kinematics(&s.model, &s.grasp, st);
    let ctx = TaskContext {
        model: &s.model,
        grasp: &s.grasp,
        state: st,
        kinematics: &gk,
        object_targets: &[],
    };
    let mut recorded = [0.0; 2];
    task.record(&ctx, &mut recorded);
    assert_eq!(recorded.to_vec(), sigma);
}

#[test]
fn activation_thresholds_switch_rows_off_inside_the_band() {
    // (71), (74): σ = 0 and no Jacobian while |σ_d − σ| ≤ threshold, |·| above it.
    let s = scenario();
    let st = &s.initial_state;
    let d3 = (-0.03 - st.eta[2][0]).abs();
    let wide = SymmetricPlacement::new(vec![2, 3], vec![-0.03, 0.0845], vec![d3 + 1e-3, 0.0], 1.0);
    let (sigma, jac) = task_eval(&s.model, &s.grasp, &wide, st);
    assert_eq!(sigma[0], 0.0);
    assert!(jac.row(0).iter().all(|x| *x == 0.0));
    assert!(sigma[1] > 0.0 && jac.row(1).amax() == 1.0);
    let narrow =
        SymmetricPlacement::new(vec![2, 3], vec![-0.03, 0.0845], vec![d3 - 1e-3, 0.0], 1.0);
    let (sigma, _) = task_eval(&s.model, &s.grasp, &narrow, st);
    assert!((sigma[0] - d3).abs() < 1e-15);

    let groups = simplified_groups(&s.model);
    let w1 = 0.5
        * groups[0]
            .iter()
            .map(|j| st.q[j.0].sin().powi(2))
            .sum::<f64>();
    let m = Manipulability::new(
        ManipulabilityIndex::Simplified(vec![groups[0].clone()]),
        vec![w1 + 0.1],
        vec![0.2],
        1.0,
    );
    let (sigma, jac) = task_eval(&s.model, &s.grasp, &m, st);
    assert_eq!(sigma[0], 0.0);
    assert!(jac.iter().all(|x| *x == 0.0));
}

#[test]
fn simplified_manipulability_jacobian_matches_differences_and_formula_73() {
    let s = scenario();
    let groups = simplified_groups(&s.model);
    // The case study's targets, plus targets on the other side of w_i (the other slope sign).
    let st0 = perturbed(s, 11, 0.05, 0.002);
    let w: Vec<f64> = groups
        .iter()
        .map(|g| 0.5 * g.iter().map(|j| st0.q[j.0].sin().powi(2)).sum::<f64>())
        .collect();
    let mixed = vec![w[0] + 0.3, w[1] - 0.3, w[2] - 0.2, w[3] + 0.2];
    for targets in [vec![1.80, 1.30, 1.80, 1.30], mixed] {
        let task = Manipulability::new(
            ManipulabilityIndex::Simplified(groups.clone()),
            targets.clone(),
            vec![0.0; 4],
            180.0,
        );
        for seed in [11u64, 12, 13] {
            let st = perturbed(s, seed, 0.05, 0.002);
            let (sigma, jac) = task_eval(&s.model, &s.grasp, &task, &st);
            let mut rec = vec![0.0; 4];
            let gk = kinematics(&s.model, &s.grasp, &st);
            task.record(
                &TaskContext {
                    model: &s.model,
                    grasp: &s.grasp,
                    state: &st,
                    kinematics: &gk,
                    object_targets: &[],
                },
                &mut rec,
            );
            for i in 0..4 {
                // (73): w_i = ½ Σ sin² q_j over the group; (74): σ = |w_d − w|.
                let wi = 0.5
                    * groups[i]
                        .iter()
                        .map(|j| st.q[j.0].sin().powi(2))
                        .sum::<f64>();
                assert!((rec[i] - wi).abs() < 1e-15);
                assert!(
                    (targets[i] - wi).abs() > 1e-4,
                    "seed {seed}: w_{} at the kink of (74)",
                    i + 1
                );
                assert!((sigma[i] - (targets[i] - wi).abs()).abs() < 1e-15);
            }
            let fd = fd_jacobian(&s.grasp, &st, 4, |x| {
                task_eval(&s.model, &s.grasp, &task, x).0
            });
            // Every group joint of every row (4 + 3 + 4 + 3) and nothing else.
            assert_eq!(
                assert_jacobian("simplified manipulability", &jac, &fd, 14),
                14
            );
        }
    }
}

#[test]
fn full_manipulability_jacobian_matches_differences_and_formula_72() {
    let s = scenario();
    let rows = s.grasp.motion_space.twist_rows();
    for seed in [21u64, 22] {
        let st = perturbed(s, seed, 0.08, 0.002);
        let gk = kinematics(&s.model, &s.grasp, &st);
        // (72) by hand: sqrt(det(J_F J_Fᵀ)) on the planar rows and the finger's support.
        let w: Vec<f64> = (0..4)
            .map(|i| {
                let support = s.model.frame_support(s.grasp.fingers[i].tip_frame);
                let jf = DMatrix::from_fn(rows.len(), support.len(), |r, c| {
                    gk.finger_jacobians[i][(rows[r], support[c].0)]
                });
                (&jf * jf.transpose()).determinant().sqrt()
            })
            .collect();
        assert!(w.iter().all(|x| *x > 1e-4), "{w:?}");
        // Targets above and below w_i, so both slope signs of (74) are exercised.
        let targets: Vec<f64> = w
            .iter()
            .enumerate()
            .map(|(i, x)| if i % 2 == 0 { 1.5 * x } else { 0.5 * x })
            .collect();
        let task = Manipulability::new(
            ManipulabilityIndex::Full(vec![0, 1, 2, 3]),
            targets.clone(),
            vec![0.0; 4],
            1.0,
        );
        let mut rec = vec![0.0; 4];
        task.record(
            &TaskContext {
                model: &s.model,
                grasp: &s.grasp,
                state: &st,
                kinematics: &gk,
                object_targets: &[],
            },
            &mut rec,
        );
        for i in 0..4 {
            assert!(
                (rec[i] - w[i]).abs() < 1e-12 * w[i].max(1.0),
                "w_{}: {} vs (72) {}",
                i + 1,
                rec[i],
                w[i]
            );
        }
        let (sigma, jac) = task_eval(&s.model, &s.grasp, &task, &st);
        for i in 0..4 {
            assert!((sigma[i] - (targets[i] - w[i]).abs()).abs() < 1e-12);
        }
        let fd = fd_jacobian(&s.grasp, &st, 4, |x| {
            task_eval(&s.model, &s.grasp, &task, x).0
        });
        // In the plane, w is invariant to rotating the whole finger (its base joint j1 / j8)
        // and to moving the point the Jacobian refers to (a shear of the rows [x; y] by the
        // all-ones ω row), hence to its last joint (j5, j7, j12, j14): w_1 depends on j2-j4,
        // w_2 on j2, j6, w_3 on j9-j11, w_4 on j9, j13 — 10 entries.
        assert_eq!(assert_jacobian("full manipulability", &jac, &fd, 10), 10);
        let deps = [
            vec!["j2", "j3", "j4"],
            vec!["j2", "j6"],
            vec!["j9", "j10", "j11"],
            vec!["j9", "j13"],
        ];
        for (i, d) in deps.iter().enumerate() {
            let scale = jac.row(i).amax();
            for c in 0..s.grasp.n_tilde() {
                let expected = d.iter().any(|n| joint(&s.model, n) == c);
                assert_eq!(
                    jac[(i, c)].abs() > 1e-9 * scale,
                    expected,
                    "w_{} column {c}: {}",
                    i + 1,
                    jac[(i, c)]
                );
            }
        }
    }
}

#[test]
fn moment_residual_jacobian_matches_differences_on_the_case_study() {
    let s = scenario();
    let p = s.planner().unwrap();
    let task = p.tasks[0].as_ref();
    assert_eq!(task.name(), "frictionless equilibrium");
    let both = FrictionlessEquilibrium::new(true, true, 1.0);
    // ε_m of the start (4.5e-6) is within reach of the perturbation of u: move tip 4 so that
    // it is clearly non-zero (≥ 8e-6) whatever the seed.
    for seed in [31u64, 32, 33] {
        let st = off_balance(s, seed, 0.03, 0.003);
        let (sigma, jac) = task_eval(&s.model, &s.grasp, task, &st);
        // (68) by hand: m = Σ c°_i × n̂°_i from the charts at ξ_i.
        let m: Vector3<f64> = s
            .grasp
            .fingers
            .iter()
            .zip(&st.eta)
            .map(|(f, eta)| {
                let cp = s
                    .grasp
                    .object
                    .eval(f.chart, &Vector2::new(eta[0], eta[1]))
                    .unwrap();
                cp.position.cross(&cp.normal)
            })
            .sum();
        assert!((sigma[0] - 0.5 * m.norm_squared()).abs() < 1e-15);
        assert!(sigma[0] > 1e-6);
        let fd = fd_jacobian(&s.grasp, &st, 1, |x| {
            task_eval(&s.model, &s.grasp, task, x).0
        });
        // Only the u columns of tips 3 and 4 (ε_m depends on the chart coordinates only).
        assert_eq!(assert_jacobian("moment residual", &jac, &fd, 2), 2);
        assert!(jac[(0, u_column(&s.grasp, 2))] != 0.0 && jac[(0, u_column(&s.grasp, 3))] != 0.0);
        // ε_f is identically zero on the box, and so is its Jacobian.
        let (sigma, jac) = task_eval(&s.model, &s.grasp, &both, &st);
        assert!(sigma[0].abs() < 1e-28 && jac.row(0).amax() < 1e-14);
    }
}

/// Three Cartesian (prismatic x, y, z) fingers sliding freely (u, v) on an ellipsoid: the
/// normal varies with ξ, so ∂n̂/∂ξ and the `c × ∂n̂` term of (70) are exercised (they vanish
/// on the case study's box faces).
fn ellipsoid_grasp() -> (Model, Grasp, GraspState) {
    let bases = [0.1, 0.2, 0.3].map(|x| Vector3::new(x, 0.0, 0.0));
    let (model, tips) = cartesian_fingers("three-cartesian", &bases, &XYZ);
    let shape = Shape::ellipsoid(Vector3::new(0.05, 0.03, 0.04)).unwrap();
    let fingers = tips
        .iter()
        .enumerate()
        .map(|(k, tip)| ExtendedFinger {
            name: format!("f{k}"),
            tip_frame: *tip,
            palm_frame: FrameId(0),
            alignment: Matrix3::identity(),
            chart: ChartId::new(0),
            pad: ElasticPad {
                rest_length: 0.0245,
                stiffness: 1000.0,
                damping: 20.0,
            },
            mask: ContactMask::new(&[
                ContactVariable::U,
                ContactVariable::V,
                ContactVariable::Theta2,
            ]),
        })
        .collect();
    let grasp = Grasp {
        object: shape,
        fingers,
        motion_space: MotionSpace::Spatial,
        nq: model.nq(),
    };
    let xi = [(0.3, 0.2), (2.4, -0.5), (-1.9, 0.6)];
    let state = GraspState {
        q: DVector::from_fn(model.nq(), |i, _| 0.01 * (i as f64).sin()),
        eta: xi
            .iter()
            .map(|(u, v)| Vector5::new(*u, *v, 0.0, 0.1, 0.0))
            .collect(),
        delta_l: vec![0.002; 3],
    };
    (model, grasp, state)
}

#[test]
fn force_and_moment_residual_jacobians_match_differences_on_a_curved_object() {
    let (model, grasp, st) = ellipsoid_grasp();
    let task = FrictionlessEquilibrium::new(true, true, 1.0);
    let (sigma, jac) = task_eval(&model, &grasp, &task, &st);
    assert!(sigma[0] > 1e-3 && sigma[1] > 1e-8, "{sigma:?}");
    let fd = fd_jacobian(&grasp, &st, 2, |x| task_eval(&model, &grasp, &task, x).0);
    // Both rows depend on u and v of all three fingers: 2 × 6 entries.
    assert_eq!(
        assert_jacobian("force + moment residual (ellipsoid)", &jac, &fd, 12),
        12
    );
    // Dropping the `c° × ∂n̂°/∂ξ` term of ∂m/∂ξ would be visible: it is not small here.
    let gk = kinematics(&model, &grasp, &st);
    let (_, m) = grasp.fingers.iter().enumerate().fold(
        (Vector3::zeros(), Vector3::zeros()),
        |(f, m), (i, _)| {
            let cp = &gk.fingers[i].chart_point;
            (f + cp.normal, m + cp.position.cross(&cp.normal))
        },
    );
    let cp = &gk.fingers[0].chart_point;
    let c_dn = m.dot(
        &cp.position
            .cross(&cp.normal_jacobian.column(0).into_owned()),
    );
    assert!(
        c_dn.abs() > 1e-3 * jac.row(1).amax(),
        "the c × ∂n term is negligible here: {c_dn:e}"
    );
}

// ---------------------------------------------------------------------------------------------
// 2. Constraint gradients against central differences of the costs, where they are active.

#[test]
fn joint_limit_gradient_matches_differences_past_the_safe_bounds() {
    let s = scenario();
    let p = s.planner().unwrap();
    let c = p.constraints[0].as_ref();
    assert_eq!(c.name(), "joint_limits");
    let mut st = perturbed(s, 41, 0.02, 0.001);
    // Push j3 and j11 above +1.6, j4 and j13 below −1.6; j2 just inside (inactive).
    let (j2, j3, j4, j11, j13) = (
        joint(&s.model, "j2"),
        joint(&s.model, "j3"),
        joint(&s.model, "j4"),
        joint(&s.model, "j11"),
        joint(&s.model, "j13"),
    );
    st.q[j3] = 1.65;
    st.q[j11] = 1.72;
    st.q[j4] = -1.68;
    st.q[j13] = -1.61;
    st.q[j2] = 1.59;
    let (cost, grad) = constraint_eval(&s.model, &s.grasp, c, &st);
    // (75) with the −1 inside the factor: Σ k (e^{δ(q − q̄)²} − 1), k = 2, δ = 2.2.
    let term = |x: f64| 2.0 * ((2.2 * x * x).exp() - 1.0);
    let expected = term(0.05) + term(0.12) + term(0.08) + term(0.01);
    assert!((cost - expected).abs() < 1e-14, "{cost} vs (75) {expected}");
    let fd = fd_jacobian(&s.grasp, &st, 1, |x| {
        vec![constraint_eval(&s.model, &s.grasp, c, x).0]
    });
    let g = DMatrix::from_row_slice(1, grad.len(), grad.as_slice());
    assert_eq!(assert_jacobian("joint limits", &g, &fd, 4), 4);
    // Signs: the cost grows away from the safe range on either side.
    assert!(
        grad[j3] > 0.0 && grad[j11] > 0.0 && grad[j4] < 0.0 && grad[j13] < 0.0 && grad[j2] == 0.0
    );
    // The weighted cost: scale multiplies the gradient.
    let gk = kinematics(&s.model, &s.grasp, &st);
    let mut g2 = DVector::zeros(s.grasp.n_tilde());
    c.add_gradient(
        &TaskContext {
            model: &s.model,
            grasp: &s.grasp,
            state: &st,
            kinematics: &gk,
            object_targets: &[],
        },
        0.25,
        &mut g2,
    );
    assert!((g2 - grad * 0.25).amax() < 1e-15);

    // Per-joint, asymmetric bounds: each joint's own q̲_j, q̄_j are used (not the first one's).
    let n = s.model.nq();
    let own = JointLimitCost {
        lower: (0..n).map(|j| -1.0 - 0.05 * j as f64).collect(),
        upper: (0..n).map(|j| 0.5 + 0.1 * j as f64).collect(),
        delta: 3.0,
        k: 0.5,
        weight: 1.0,
    };
    let st = perturbed(s, 42, 0.05, 0.001);
    let (cost, grad) = constraint_eval(&s.model, &s.grasp, &own, &st);
    let expected: f64 = (0..n)
        .map(|j| {
            let q = st.q[j];
            let x = if q > own.upper[j] {
                q - own.upper[j]
            } else if q < own.lower[j] {
                q - own.lower[j]
            } else {
                0.0
            };
            0.5 * ((3.0 * x * x).exp() - 1.0)
        })
        .sum();
    assert!(
        (cost - expected).abs() < 1e-14 && cost > 0.0,
        "{cost} vs {expected}"
    );
    let fd = fd_jacobian(&s.grasp, &st, 1, |x| {
        vec![constraint_eval(&s.model, &s.grasp, &own, x).0]
    });
    let g = DMatrix::from_row_slice(1, grad.len(), grad.as_slice());
    let active = (0..n)
        .filter(|j| st.q[*j] > own.upper[*j] || st.q[*j] < own.lower[*j])
        .count();
    assert!(active >= 3, "{active}");
    assert_eq!(
        assert_jacobian("joint limits (per joint)", &g, &fd, active),
        active
    );
}

/// The case study's collision constraint (76)-(77) (d_s = 50 mm, k = 1), measured between
/// `points`.
fn collision(s: &Scenario, points: FingerPoints) -> FingerCollision {
    let p = s.planner().unwrap();
    FingerCollision {
        safety_distance: 0.05,
        gain: 1.0,
        weight: p.constraints[1].weight(),
        points,
    }
}

#[test]
fn finger_collision_gradient_matches_differences_inside_the_safety_distance() {
    let s = scenario();
    let p = s.planner().unwrap();
    assert_eq!(p.constraints[1].name(), "collision");
    // (77) between the tip frames o_{f_i} (functions of q): the scenario measures it between the
    // finger points on the object instead (see the next test), so build the tip-frame variant.
    let tip_frames = collision(s, FingerPoints::TipFrames);
    let c: &dyn Constraint = &tip_frames;
    for seed in [51u64, 52] {
        let st = perturbed(s, seed, 0.02, 0.002);
        let gk = kinematics(&s.model, &s.grasp, &st);
        // (76)-(77) by hand over all pairs, k = 1, d_s = 50 mm.
        let tips: Vec<Vector3<f64>> = gk.fingers.iter().map(|f| f.finger_position).collect();
        let mut expected = 0.0;
        let mut active = 0;
        for i in 0..4 {
            for k in i + 1..4 {
                let d = (tips[i] - tips[k]).norm();
                if d <= 0.05 {
                    expected += (0.05 - d) / (d * d);
                    active += 1;
                }
            }
        }
        assert!(active >= 2, "seed {seed}: only {active} pairs inside d_s");
        let (cost, grad) = constraint_eval(&s.model, &s.grasp, c, &st);
        assert!(
            (cost - expected).abs() < 1e-12 * expected,
            "{cost} vs (77) {expected}"
        );
        let fd = fd_jacobian(&s.grasp, &st, 1, |x| {
            vec![constraint_eval(&s.model, &s.grasp, c, x).0]
        });
        let g = DMatrix::from_row_slice(1, grad.len(), grad.as_slice());
        // Tips 3 and 4 near tips 1 and 2: the joints of both grippers carry the gradient.
        assert_jacobian("finger collision", &g, &fd, 8);
        // Functions of q only: no contact-variable column.
        assert!(grad
            .rows(s.grasp.nq, s.grasp.n_tilde() - s.grasp.nq)
            .iter()
            .all(|x| *x == 0.0));
        // Pushing tips apart lowers the cost: moving along −∇C increases the smallest distance.
        let mut q = DVector::zeros(s.grasp.n_tilde());
        s.grasp.pack(&st, &mut q);
        q.axpy(-1e-6 / grad.norm(), &grad, 1.0);
        let mut moved = st.clone();
        s.grasp.unpack(&q, &mut moved);
        assert!(constraint_eval(&s.model, &s.grasp, c, &moved).0 < cost);
        // A wider safety distance brings more pairs in, the gradient still matching.
        let wide = FingerCollision {
            safety_distance: 0.08,
            gain: 2.0,
            weight: 1.0,
            points: FingerPoints::TipFrames,
        };
        let (cost_w, grad_w) = constraint_eval(&s.model, &s.grasp, &wide, &st);
        assert!(cost_w > 2.0 * cost);
        let fd = fd_jacobian(&s.grasp, &st, 1, |x| {
            vec![constraint_eval(&s.model, &s.grasp, &wide, x).0]
        });
        assert_jacobian(
            "finger collision (d_s = 80 mm)",
            &DMatrix::from_row_slice(1, grad_w.len(), grad_w.as_slice()),
            &fd,
            8,
        );
        let ctx = TaskContext {
            model: &s.model,
            grasp: &s.grasp,
            state: &st,
            kinematics: &gk,
            object_targets: &[],
        };
        let min_tips = (0..4)
            .flat_map(|i| (i + 1..4).map(move |k| (i, k)))
            .map(|(i, k)| (tips[i] - tips[k]).norm())
            .fold(f64::INFINITY, f64::min);
        assert!((FingerCollision::min_distance(&ctx) - min_tips).abs() < 1e-15);
        assert!((tip_frames.min_point_distance(&ctx) - min_tips).abs() < 1e-15);
    }
}

#[test]
fn on_object_finger_collision_gradient_matches_differences_in_the_sliding_coordinates() {
    // The scenario's (77) (`points = "on_object"`): d_{ii'} between the finger frames as the
    // contact variables place them on the object at the desired pose T_o,
    // p_i = T_o (c°(ξ_i) + (l_i − Δl_i) n̂°(ξ_i)): functions of ξ only, so the gradient lives in
    // the free u columns of η (tips 3 and 4) and nowhere else.
    let s = scenario();
    let p = s.planner().unwrap();
    let c = p.constraints[1].as_ref();
    assert_eq!(c.name(), "collision");
    let on_object = collision(
        s,
        FingerPoints::on_object(s.grasp.motion_space, s.object_pose),
    );
    let (u3, u4) = (u_column(&s.grasp, 2), u_column(&s.grasp, 3));
    for seed in [51u64, 52, 53] {
        let st = perturbed(s, seed, 0.02, 0.002);
        // The scenario's constraint is the on-object variant at the object's initial pose.
        let (cost, grad) = constraint_eval(&s.model, &s.grasp, c, &st);
        let (cost_o, grad_o) = constraint_eval(&s.model, &s.grasp, &on_object, &st);
        assert_eq!((cost, &grad), (cost_o, &grad_o));
        // (76)-(77) by hand between the points on the object.
        let points: Vec<Vector3<f64>> = s
            .grasp
            .fingers
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let cp = s
                    .grasp
                    .object
                    .eval(f.chart, &Vector2::new(st.eta[i][0], st.eta[i][1]))
                    .unwrap();
                let local = cp.position + cp.normal * (f.pad.rest_length - st.delta_l[i]);
                s.object_pose.transform_point(&Point3::from(local)).coords
            })
            .collect();
        let mut expected = 0.0;
        let mut active = Vec::new();
        for i in 0..4 {
            for k in i + 1..4 {
                let d = (points[i] - points[k]).norm();
                if d <= 0.05 {
                    assert!(
                        (0.05 - d).abs() > 100.0 * H,
                        "seed {seed}: pair {i}-{k} at the kink of (77)"
                    );
                    expected += (0.05 - d) / (d * d);
                    active.push((i, k));
                }
            }
        }
        // Tip 3 beside tip 1 on the top face, tip 4 beside tip 2 on the bottom one.
        assert_eq!(active, vec![(0, 2), (1, 3)], "seed {seed}");
        assert!(
            (cost - expected).abs() < 1e-12 * expected,
            "{cost} vs (77) {expected}"
        );
        // Not the tip-frame cost: q is perturbed, so the tips are off the object's points.
        let (cost_t, _) = constraint_eval(
            &s.model,
            &s.grasp,
            &collision(s, FingerPoints::TipFrames),
            &st,
        );
        assert!(
            (cost - cost_t).abs() > 1e-3 * cost,
            "seed {seed}: {cost} vs tip frames {cost_t}"
        );
        let fd = fd_jacobian(&s.grasp, &st, 1, |x| {
            vec![constraint_eval(&s.model, &s.grasp, c, x).0]
        });
        let g = DMatrix::from_row_slice(1, grad.len(), grad.as_slice());
        assert_eq!(
            assert_jacobian("finger collision (on object)", &g, &fd, 2),
            2
        );
        // Only the u columns of tips 3 and 4: no joint, no angle θ₂.
        for col in 0..s.grasp.n_tilde() {
            assert_eq!(
                grad[col] != 0.0,
                col == u3 || col == u4,
                "column {col}: {}",
                grad[col]
            );
        }
        // Signs: tip 3 (u = −x on the top face) right of tip 1 moves away as u falls; tip 4
        // (u = x + 54.5 mm on the bottom face) right of tip 2 moves away as u rises.
        assert!(
            grad[u3] > 0.0 && grad[u4] < 0.0,
            "{} {}",
            grad[u3],
            grad[u4]
        );
        // Moving along −∇C separates the points: the cost falls, the smallest distance grows.
        let gk = kinematics(&s.model, &s.grasp, &st);
        let ctx = TaskContext {
            model: &s.model,
            grasp: &s.grasp,
            state: &st,
            kinematics: &gk,
            object_targets: &[],
        };
        let min = (0..4)
            .flat_map(|i| (i + 1..4).map(move |k| (i, k)))
            .map(|(i, k)| (points[i] - points[k]).norm())
            .fold(f64::INFINITY, f64::min);
        assert!((on_object.min_point_distance(&ctx) - min).abs() < 1e-15);
        let mut q = DVector::zeros(s.grasp.n_tilde());
        s.grasp.pack(&st, &mut q);
        q.axpy(-1e-6 / grad.norm(), &grad, 1.0);
        let mut moved = st.clone();
        s.grasp.unpack(&q, &mut moved);
        assert!(constraint_eval(&s.model, &s.grasp, c, &moved).0 < cost);
        let gk = kinematics(&s.model, &s.grasp, &moved);
        assert!(
            on_object.min_point_distance(&TaskContext {
                model: &s.model,
                grasp: &s.grasp,
                state: &moved,
                kinematics: &gk,
                object_targets: &[],
            }) > min
        );
    }
    // Where the main task holds (the solved start), the points on the object are the tip frames.
    let mut st = s.initial_state.clone();
    st.delta_l = s
        .pad_references
        .iter()
        .map(|r| r.compression(0.0).0)
        .collect();
    let (cost_o, _) = constraint_eval(&s.model, &s.grasp, c, &st);
    let (cost_t, _) = constraint_eval(
        &s.model,
        &s.grasp,
        &collision(s, FingerPoints::TipFrames),
        &st,
    );
    assert!(
        cost_t > 0.0 && (cost_o - cost_t).abs() < 1e-12 * cost_t,
        "on object {cost_o} vs tip frames {cost_t}"
    );
}

#[test]
fn constraint_costs_need_only_the_finger_frames() {
    // The prediction (32) updates only FK and the finger frames (GraspKinematics::
    // update_finger_frames); the costs must equal those of a full update (Constraint::cost's
    // contract), from kinematics last fully updated at another state.
    let s = scenario();
    let p = s.planner().unwrap();
    let (a, b) = (perturbed(s, 71, 0.05, 0.002), perturbed(s, 72, 0.05, 0.002));
    let mut partial = kinematics(&s.model, &s.grasp, &a);
    partial
        .update_finger_frames(&s.model, &s.grasp, &b)
        .unwrap();
    let full = kinematics(&s.model, &s.grasp, &b);
    for c in &p.constraints {
        // The cost at state b, read through the kinematics `kin`.
        let cost_with = |kin: &GraspKinematics| {
            c.cost(&TaskContext {
                model: &s.model,
                grasp: &s.grasp,
                state: &b,
                kinematics: kin,
                object_targets: &[],
            })
        };
        let cf = cost_with(&full);
        assert_eq!(cost_with(&partial), cf, "{}", c.name());
        // A constraint that does not read the finger frames (the prediction then skips them)
        // gives the same cost from kinematics of another state altogether.
        if !c.reads_finger_frames() {
            let stale = kinematics(&s.model, &s.grasp, &a);
            assert_eq!(cost_with(&stale), cf, "{}", c.name());
        }
        // The gradient's pass returns the same cost.
        let mut g = DVector::zeros(s.grasp.n_tilde());
        let ctx = TaskContext {
            model: &s.model,
            grasp: &s.grasp,
            state: &b,
            kinematics: &full,
            object_targets: &[],
        };
        assert_eq!(c.add_gradient(&ctx, 1.0, &mut g), cf, "{}", c.name());
    }
    assert!(
        p.constraints.iter().any(|c| !c.reads_finger_frames()),
        "the case study's costs (joint limits, on-object collision) read no finger frames"
    );
    let ca = p.constraints[1].cost(&TaskContext {
        model: &s.model,
        grasp: &s.grasp,
        state: &a,
        kinematics: &kinematics(&s.model, &s.grasp, &a),
        object_targets: &[],
    });
    let cb = p.constraints[1].cost(&TaskContext {
        model: &s.model,
        grasp: &s.grasp,
        state: &b,
        kinematics: &full,
        object_targets: &[],
    });
    assert!(
        ca > 0.0 && cb > 0.0 && (ca - cb).abs() > 1e-6,
        "the two states must differ in cost: {ca} {cb}"
    );
}

// ---------------------------------------------------------------------------------------------
// 3. The weighted pseudo-inverse J† = W^{-1/2} Ĵ⁺ (Ĵ = J W^{-1/2}) through RowSpace.

/// J† and the number of independent rows, column by column through `solve_first_block`.
fn weighted_pinv(j: &DMatrix<f64>, w: &DVector<f64>) -> (DMatrix<f64>, usize) {
    let (m, n) = j.shape();
    let w_is = w.map(|x| 1.0 / x.sqrt());
    let jh = DMatrix::from_fn(m, n, |r, c| j[(r, c)] * w_is[c]);
    let mut rs = RowSpace::new(n, m, ambidex::planner::RANK_TOLERANCE);
    let rank = rs.add_rows(&jh, m, true, 0.0, 1.0);
    assert_eq!(rs.rank(), rank);
    let mut pinv = DMatrix::zeros(n, m);
    let mut e = DVector::zeros(m);
    let mut out = DVector::zeros(n);
    for k in 0..m {
        e.fill(0.0);
        e[k] = 1.0;
        rs.solve_first_block(&e, &mut out);
        pinv.set_column(k, &out.component_mul(&w_is));
    }
    (pinv, rank)
}

fn random_matrix(rng: &mut ChaCha8Rng, m: usize, n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0))
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / a.norm().max(b.norm()).max(1e-300)
}

#[test]
fn weighted_pseudo_inverse_satisfies_the_penrose_conditions_in_the_w_metric() {
    let mut rng = ChaCha8Rng::seed_from_u64(2013);
    for trial in 0..200 {
        let m = rng.random_range(1..=8);
        let n = rng.random_range(m..=14);
        let j = random_matrix(&mut rng, m, n);
        let w = DVector::from_fn(n, |_, _| rng.random_range(0.2..5.0));
        let wm = DMatrix::from_diagonal(&w);
        let (p, rank) = weighted_pinv(&j, &w);
        assert_eq!(
            rank, m,
            "trial {trial}: a random {m}×{n} matrix has full row rank"
        );
        let tol = 1e-9;
        assert!(rel(&(&j * &p * &j), &j) < tol, "trial {trial}: J J† J ≠ J");
        assert!(
            rel(&(&p * &j * &p), &p) < tol,
            "trial {trial}: J† J J† ≠ J†"
        );
        let jp = &j * &p;
        assert!(
            rel(&jp.transpose(), &jp) < tol,
            "trial {trial}: J J† not symmetric"
        );
        let wpj = &wm * &p * &j;
        assert!(
            rel(&wpj.transpose(), &wpj) < tol,
            "trial {trial}: W J† J not symmetric"
        );
        // The paper's closed form W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹.
        let w_inv = DMatrix::from_diagonal(&w.map(|x| 1.0 / x));
        let closed = &w_inv * j.transpose() * (&j * &w_inv * j.transpose()).try_inverse().unwrap();
        assert!(
            rel(&closed, &p) < 1e-8,
            "trial {trial}: J† ≠ W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ ({:e})",
            rel(&closed, &p)
        );
        // The W-metric matters: with W ≠ I the ordinary pseudo-inverse differs.
        if n > m {
            let plain = j.clone().pseudo_inverse(1e-12).unwrap();
            assert!(rel(&plain, &p) > 1e-3, "trial {trial}: W had no effect");
        }
    }
}

#[test]
fn truncated_pseudo_inverse_of_dependent_rows_is_a_reflexive_minimum_norm_inverse() {
    // More rows than columns, or deliberately dependent rows: the dropped rows make J† a
    // {1, 2, 4}-inverse (J J† J = J, J† J J† = J†, W J† J symmetric) that solves every
    // consistent system with the W-minimum norm.
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for trial in 0..100 {
        let n = rng.random_range(2..=8);
        let r = rng.random_range(1..=n);
        let m = rng.random_range(r + 1..=r + 5);
        let j = random_matrix(&mut rng, m, r) * random_matrix(&mut rng, r, n);
        let w = DVector::from_fn(n, |_, _| rng.random_range(0.2..5.0));
        let wm = DMatrix::from_diagonal(&w);
        let (p, rank) = weighted_pinv(&j, &w);
        assert_eq!(rank, r, "trial {trial}");
        assert!(
            rel(&(&j * &p * &j), &j) < 1e-8,
            "trial {trial}: J J† J ≠ J ({:e})",
            rel(&(&j * &p * &j), &j)
        );
        assert!(
            rel(&(&p * &j * &p), &p) < 1e-8,
            "trial {trial}: J† J J† ≠ J†"
        );
        let wpj = &wm * &p * &j;
        assert!(
            rel(&wpj.transpose(), &wpj) < 1e-8,
            "trial {trial}: W J† J not symmetric"
        );
        // A consistent right-hand side is met exactly, with the W-minimum-norm solution.
        let x0 = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        let b = &j * &x0;
        let x = &p * &b;
        assert!(
            (&j * &x - &b).norm() < 1e-8 * b.norm().max(1.0),
            "trial {trial}"
        );
        // W-minimum norm ⟺ W^{1/2} x ⊥ null(Ĵ), Ĵ = J W^{-1/2}. (nalgebra 0.35's SVD, hence
        // its pseudo_inverse, is unreliable on rank-deficient matrices — nalgebra issue
        // #1172 — so the null space comes from the symmetric eigenproblem of ĴᵀĴ.)
        let w_is = DMatrix::from_diagonal(&w.map(|x| 1.0 / x.sqrt()));
        let js = &j * &w_is;
        let eig = (js.transpose() * &js).symmetric_eigen();
        let y = DVector::from_fn(n, |i, _| w[i].sqrt() * x[i]);
        let top = eig.eigenvalues.amax();
        let mut null_dim = 0;
        for k in 0..n {
            if eig.eigenvalues[k] < 1e-10 * top {
                null_dim += 1;
                let v = eig.eigenvectors.column(k);
                assert!(
                    v.dot(&y).abs() < 1e-8 * y.norm().max(1e-3),
                    "trial {trial}: W^(1/2) x has {:e} along null(Ĵ)",
                    v.dot(&y)
                );
            }
        }
        assert_eq!(null_dim, n - r, "trial {trial}");
    }
}

/// The main task's factorization by blocks ([`MainTaskQr`], what the planner uses) against the
/// dense [`RowSpace`] on random block-sparse matrices: groups of rows on random columns (groups
/// sharing a column make one block), some rows combinations of earlier rows of their group, or
/// more rows than columns. Same rank and conditioning indicator, the same truncated solution
/// and the same null projector `Z Zᵀ = I − Ĵ⁺Ĵ`.
#[test]
fn main_task_blocks_factorize_like_the_dense_row_space() {
    let mut rng = ChaCha8Rng::seed_from_u64(25);
    let mut dropped = 0;
    for trial in 0..300 {
        let n = rng.random_range(3..=16);
        let mut groups: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
        let mut rows: Vec<DVector<f64>> = Vec::new();
        for _ in 0..rng.random_range(1..=4) {
            let cols: Vec<usize> = (0..n).filter(|_| rng.random_bool(0.3)).collect();
            if cols.is_empty() {
                continue;
            }
            let first = rows.len();
            for r in 0..rng.random_range(1..=4) {
                let row = if r >= 2 && rng.random_bool(0.4) {
                    let (a, b) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
                    &rows[rows.len() - 1] * a + &rows[rows.len() - 2] * b
                } else {
                    let mut row = DVector::zeros(n);
                    for &c in &cols {
                        row[c] = rng.random_range(-1.0..1.0);
                    }
                    row
                };
                rows.push(row);
            }
            groups.push(((first..rows.len()).collect(), cols));
        }
        let m = rows.len();
        if m == 0 {
            continue;
        }
        let j = DMatrix::from_fn(m, n, |r, c| rows[r][c]);
        let w_is = DVector::from_fn(n, |_, _| 1.0 / rng.random_range(0.2..5.0f64).sqrt());
        let jh = DMatrix::from_fn(m, n, |r, c| j[(r, c)] * w_is[c]);
        let mut qr = MainTaskQr::from_row_groups(n, &groups, RANK_TOLERANCE);
        qr.factorize(&j, &w_is);
        let mut rs = RowSpace::new(n, m, RANK_TOLERANCE);
        let rank = rs.add_rows(&jh, m, true, 0.0, 1.0);
        dropped += m - rank;
        assert_eq!(qr.rank(), rank, "trial {trial}");
        assert_eq!(qr.nullity(), n - rank, "trial {trial}");
        assert!(
            (qr.min_ratio - rs.first_block_min_ratio).abs() < 1e-9,
            "trial {trial}: {} vs {}",
            qr.min_ratio,
            rs.first_block_min_ratio
        );
        let b = DVector::from_fn(m, |_, _| rng.random_range(-1.0..1.0));
        let (mut y_qr, mut y_rs) = (DVector::zeros(n), DVector::zeros(n));
        qr.solve(&b, &mut y_qr);
        rs.solve_first_block(&b, &mut y_rs);
        assert!(
            (&y_qr - &y_rs).norm() <= 1e-9 * y_rs.norm().max(1.0),
            "trial {trial}: {y_qr} vs {y_rs}"
        );
        let x = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        let mut z = vec![0.0; n];
        qr.reduce(x.as_slice(), &mut z);
        let mut px = DVector::zeros(n);
        qr.expand_add(&z, px.as_mut_slice());
        let mut expected = x.clone();
        rs.project_out(expected.as_mut_slice());
        assert!(
            (&px - &expected).norm() <= 1e-9 * x.norm(),
            "trial {trial}: Z Zᵀ x = {px} vs {expected}"
        );
    }
    assert!(dropped > 50, "only {dropped} dependent rows in all trials");
}

/// `solve_first_block` with a dependent row (its documented truncated solution): the kept
/// rows are met exactly and the dropped row is ignored — J J† is not symmetric, so it is not
/// the least-squares (Moore-Penrose) solution for an inconsistent right-hand side.
#[test]
fn dependent_rows_are_ignored_by_the_truncated_solution() {
    let mut j = DMatrix::from_fn(3, 5, |i, k| ((i + 2 * k) as f64).cos());
    let (r0, r1) = (j.row(0).into_owned(), j.row(1).into_owned());
    j.set_row(2, &(r0 * 2.0 - r1));
    let (p, rank) = weighted_pinv(&j, &DVector::from_element(5, 1.0));
    assert_eq!(rank, 2);
    let b = DVector::from_vec(vec![1.0, 0.0, 0.0]);
    let r = &j * (&p * &b) - &b;
    assert!(r[0].abs() < 1e-12 && r[1].abs() < 1e-12, "{r}");
    // The dropped row's residual is left over: 2·1 − 0 − 0 = 2, where least squares leaves
    // 2/√6 ≈ 0.82 (range(J) = {y : y₂ = 2y₀ − y₁}, normal (2, −1, −1)/√6).
    assert!((r[2] - 2.0).abs() < 1e-12, "{r}");
    assert!(r.norm() > 2.0 / 6f64.sqrt() + 1.0);
    let jp = &j * &p;
    assert!(rel(&jp.transpose(), &jp) > 0.1, "J J† = {jp}");
}

/// n, blocks of rows (each a Vec of rows), a vector y (n) and coefficients z.
type Stack = (usize, Vec<Vec<Vec<f64>>>, Vec<f64>, Vec<f64>);

/// Random row stacks: blocks of random rows, some rows exact combinations of earlier ones, the
/// total possibly above n.
fn stack_strategy() -> impl Strategy<Value = Stack> {
    (2usize..8).prop_flat_map(|n| {
        let row = prop::collection::vec(-1.0f64..1.0, n);
        // A row is either random or (flag) a combination of the two previous rows.
        let entry = (row, any::<bool>(), -2.0f64..2.0, -2.0f64..2.0);
        let block = prop::collection::vec(entry, 1..5);
        (
            Just(n),
            prop::collection::vec(block, 1..4),
            prop::collection::vec(-1.0f64..1.0, n),
            prop::collection::vec(-1.0f64..1.0, 12),
        )
            .prop_map(|(n, blocks, y, z)| {
                let mut all: Vec<Vec<f64>> = Vec::new();
                let mut out = Vec::new();
                for b in blocks {
                    let mut rows = Vec::new();
                    for (r, dependent, a, c) in b {
                        let r = if dependent && all.len() >= 2 {
                            let (p, q) = (&all[all.len() - 1], &all[all.len() - 2]);
                            (0..n).map(|k| a * p[k] + c * q[k]).collect()
                        } else {
                            r
                        };
                        all.push(r.clone());
                        rows.push(r);
                    }
                    out.push(rows);
                }
                (n, out, y, z)
            })
    })
}

fn build_space(
    n: usize,
    blocks: &[Vec<Vec<f64>>],
    lambda: f64,
    weight: f64,
) -> (RowSpace, DMatrix<f64>) {
    let total: usize = blocks.iter().map(|b| b.len()).sum();
    let mut rs = RowSpace::new(n, total, ambidex::planner::RANK_TOLERANCE);
    let mut stacked = DMatrix::zeros(total, n);
    let mut r0 = 0;
    for (k, b) in blocks.iter().enumerate() {
        let m = DMatrix::from_fn(b.len(), n, |r, c| b[r][c]);
        stacked.view_mut((r0, 0), (b.len(), n)).copy_from(&m);
        r0 += b.len();
        rs.add_rows(&m, b.len(), k == 0, lambda, weight);
    }
    (rs, stacked)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn null_projector_annihilates_the_stack_and_is_idempotent((n, blocks, y, z) in stack_strategy()) {
        let (rs, ja) = build_space(n, &blocks, 0.0, 1.0);
        prop_assert!(rs.rank() <= n.min(ja.nrows()));
        let jnorm = ja.norm();
        let y = DVector::from_vec(y);
        let mut py = y.clone();
        rs.project_out(py.as_mut_slice());
        // J_A N(J_A) y = 0 and N² = N, N symmetric (orthogonal projector).
        prop_assert!((&ja * &py).norm() <= 1e-9 * jnorm * y.norm() + 1e-14, "J_A P y = {:e}", (&ja * &py).norm());
        let mut ppy = py.clone();
        rs.project_out(ppy.as_mut_slice());
        prop_assert!((&ppy - &py).norm() <= 1e-12 * y.norm() + 1e-15);
        prop_assert!((py.dot(&(&y - &py))).abs() <= 1e-12 * y.norm_squared() + 1e-15);
        // A vector of the row space is removed entirely.
        let z = DVector::from_fn(ja.nrows(), |i, _| z[i % z.len()]);
        let x = ja.transpose() * &z;
        prop_assume!(x.norm() > 1e-6);
        let mut px = x.clone();
        rs.project_out(px.as_mut_slice());
        prop_assert!(px.norm() <= 1e-9 * x.norm(), "P Jᵀz = {:e}", px.norm());
        // The rank is the true one.
        let sv = ja.clone().svd(false, false).singular_values;
        let true_rank = sv.iter().filter(|s| **s > 1e-7 * sv.max()).count();
        prop_assert_eq!(rs.rank(), true_rank);
    }

    #[test]
    fn weighted_or_damped_rows_project_inexactly((n, blocks, _y, z) in stack_strategy()) {
        let (_, ja) = build_space(n, &blocks, 0.0, 1.0);
        let z = DVector::from_fn(ja.nrows(), |i, _| z[i % z.len()]);
        let x = ja.transpose() * &z;
        prop_assume!(x.norm() > 1e-6);
        // Weight ½ on every row: on the row space P = ½ I, so J_A P x = ½ J_A x ≠ 0 and
        // P² x = ¼ x ≠ P x.
        let (half, _) = build_space(n, &blocks, 0.0, 0.5);
        let mut px = x.clone();
        half.project_out(px.as_mut_slice());
        prop_assert!((&px - &x * 0.5).norm() <= 1e-9 * x.norm());
        prop_assert!((&ja * &px).norm() >= 0.49 * (&ja * &x).norm());
        let mut ppx = px.clone();
        half.project_out(ppx.as_mut_slice());
        prop_assert!((&ppx - &px).norm() >= 0.2 * x.norm());
        // Damping λ = 1 (rows of norm ≤ √n ≤ 2.7 here): each direction keeps λ²/(s² + λ²) ≥ 0.1
        // of itself, so xᵀ P x ≥ 0.1 ‖x‖² instead of 0.
        let (damped, _) = build_space(n, &blocks, 1.0, 1.0);
        let mut dx = x.clone();
        damped.project_out(dx.as_mut_slice());
        prop_assert!(x.dot(&dx) >= 0.1 * x.norm_squared() * (1.0 - 1e-9), "xᵀPx = {:e}, ‖x‖² = {:e}", x.dot(&dx), x.norm_squared());
        prop_assert!((&ja * &dx).norm() > 1e-6 * ja.norm() * x.norm());
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Strict priority on the case study.

/// The case study's planner with task gains scaled (tasks 2, 3, 4) and, for `retarget`,
/// task 4's targets moved; projectors damped by `task_damping` (0: exact); a supervisor that
/// never acts: C̄ = +∞ (never reached by a finite prediction), C̲ = −1 (never safe), and a
/// period of 1 µs so that the prediction (32), C_Σ(q̃ + T q̃̇), stays finite. With the case
/// study's T = 1 ms it does not: the successive scheme without damping plans up to 4e4 rad/s at
/// the perturbed state below once a gain is multiplied by 10 (the exact step of a task within
/// the few directions left to it), a 40 rad step over which e^{δ Δq²} of (75) overflows to +∞,
/// which reaches any C̄, and task 4 is removed. q̃̇ itself does not depend on T.
fn priority_planner(
    s: &Scenario,
    scheme: PriorityScheme,
    task_damping: f64,
    scale: [f64; 3],
    retarget: bool,
) -> Planner {
    let mut p = s.planner().unwrap();
    p.priority = scheme;
    p.task_damping = task_damping;
    p.period = 1e-6;
    p.supervisor = SupervisorSettings {
        remove_threshold: f64::INFINITY,
        insert_threshold: -1.0,
        transition_rate: 10.0,
        transition_profile: TransitionProfile::Exponential,
    };
    p.tasks = vec![
        Box::new(FrictionlessEquilibrium::new(false, true, 30.0 * scale[0])),
        Box::new(SymmetricPlacement::new(
            vec![2, 3],
            vec![-0.03, 0.0845],
            vec![0.0, 0.0],
            73.5 * scale[1],
        )),
        Box::new(Manipulability::new(
            ManipulabilityIndex::Simplified(simplified_groups(&s.model)),
            if retarget {
                vec![1.0, 1.9, 0.5, 1.6]
            } else {
                vec![1.80, 1.30, 1.80, 1.30]
            },
            vec![0.0; 4],
            180.0 * scale[2],
        )),
    ];
    p
}

/// States along the case study's own run at the steps `ks`, every task put back in the stack
/// at full gain.
fn run_states(s: &Scenario, ks: &[usize]) -> Vec<PlannerState> {
    let p = s.planner().unwrap();
    let mut ws = PlannerWorkspace::new(&s.model, &s.grasp, &p);
    let mut st = p.initial_state(&s.grasp, &s.initial_state);
    let mut out = Vec::new();
    for k in 0..=ks.iter().copied().max().unwrap_or(0) {
        if ks.contains(&k) {
            out.push(st.clone());
        }
        p.step(&s.model, &s.grasp, &mut ws, &mut st).unwrap();
    }
    for st in &mut out {
        for t in &mut st.tasks {
            t.rho = 1.0;
            t.in_stack = true;
        }
    }
    out
}

/// States along the case study's own run (k = 90, 130, 200) and a perturbed one, with tip 4
/// moved so that ε_m is clearly non-zero ([`off_balance`]). States where every task's change
/// has an effect in all four settings (two schemes, λ_t = 0 or 1e-3): before k ≈ 80, and at
/// the perturbed state without the move, |m| ≤ 3 mm, task 2's W-scaled row (m ∂m/∂u) is below
/// λ_t = 1e-3 and the damped successive scheme damps task 2 away by design (10× its gain then
/// changes q̃̇ by 1e-6 relative at k = 0 and 30, 1e-9 at the unmoved perturbed state). Every
/// one of them has the algorithmic singularity of task 3 below task 2 (task 2's row lies in
/// the span of task 3's rows, the u of tips 3 and 4): J_3 N([J̃; J_2]) has rank 1, not 2.
fn priority_states(s: &Scenario) -> Vec<PlannerState> {
    let p = s.planner().unwrap();
    let mut out = run_states(s, &[90, 130, 200]);
    let mut pert = p.initial_state(&s.grasp, &off_balance(s, 61, 0.02, 0.002));
    pert.t = 0.05;
    for t in &mut pert.tasks {
        t.rho = 1.0;
        t.in_stack = true;
    }
    out.push(pert);
    out
}

/// Singular values of task `h`'s W-scaled rows (h = 0: task 2) projected into the null space of
/// the main task and the tasks above it, N([J̃; J_2; …]) (exact projectors).
fn projected_singular_values(
    s: &Scenario,
    p: &Planner,
    st: &PlannerState,
    h: usize,
) -> DVector<f64> {
    let jacs = stack_jacobians(s, p, st);
    let n = s.grasp.n_tilde();
    let scaled: Vec<DMatrix<f64>> = jacs
        .iter()
        .map(|j| DMatrix::from_fn(j.nrows(), n, |r, c| j[(r, c)] / p.weights[c].sqrt()))
        .collect();
    let mut rs = RowSpace::new(
        n,
        scaled.iter().map(|j| j.nrows()).sum(),
        ambidex::planner::RANK_TOLERANCE,
    );
    for (k, j) in scaled.iter().enumerate().take(h + 1) {
        rs.add_rows(j, j.nrows(), k == 0, 0.0, 1.0);
    }
    let jh = &scaled[h + 1];
    let mut projected = jh.clone();
    for r in 0..jh.nrows() {
        let mut row = jh.row(r).transpose();
        rs.project_out(row.as_mut_slice());
        projected.set_row(r, &row.transpose());
    }
    projected.singular_values()
}

/// q̃̇_d of one step from `st` (the state is not advanced).
fn rate(s: &Scenario, p: &Planner, st: &PlannerState) -> (DVector<f64>, StepReport) {
    let mut ws = PlannerWorkspace::new(&s.model, &s.grasp, p);
    let mut x = st.clone();
    let report = p.step(&s.model, &s.grasp, &mut ws, &mut x).unwrap();
    assert!(
        report.removed.is_none() && report.inserted.is_none(),
        "the supervisor acted at t = {}: {report:?}",
        st.t
    );
    assert!(x.q_tilde_dot.iter().all(|v| v.is_finite()));
    (x.q_tilde_dot, report)
}

/// Task Jacobians at a state: J̃ first, then every task's (in priority order).
fn stack_jacobians(s: &Scenario, p: &Planner, st: &PlannerState) -> Vec<DMatrix<f64>> {
    let gk = kinematics(&s.model, &s.grasp, &st.grasp);
    let ctx = TaskContext {
        model: &s.model,
        grasp: &s.grasp,
        state: &st.grasp,
        kinematics: &gk,
        object_targets: &[],
    };
    let mut jacs = vec![gk.j_tilde.clone()];
    for t in &p.tasks {
        let mut sigma = vec![0.0; t.dim()];
        let mut j = DMatrix::zeros(t.dim(), s.grasp.n_tilde());
        t.evaluate(&ctx, &mut sigma, &mut j);
        jacs.push(j);
    }
    jacs
}

/// ‖J Δ‖, Δ = q̇_b − q̇_a, relative to max(‖J q̇_a‖, ‖J‖_F ‖Δ‖): round-off leaks ~ε ‖J‖ ‖Δ‖,
/// a missing or wrong projection O(‖J‖ ‖Δ‖).
fn rate_change(j: &DMatrix<f64>, qa: &DVector<f64>, qb: &DVector<f64>) -> f64 {
    let delta = qb - qa;
    (j * &delta).norm() / (j * qa).norm().max(j.norm() * delta.norm())
}

/// Changing task h (its gain, or task 4's targets) leaves J̃ q̃̇ and J_t q̃̇ of every task above
/// it unchanged and changes its own rate; returns the worst relative change above.
fn check_strict_priority(
    scheme: PriorityScheme,
    task_damping: f64,
    states: &[PlannerState],
    tasks_above_exact: bool,
) -> f64 {
    let s = scenario();
    let base = priority_planner(s, scheme, task_damping, [1.0, 1.0, 1.0], false);
    let changes: [(usize, [f64; 3], bool); 4] = [
        (2, [1.0, 1.0, 10.0], false),
        (2, [1.0, 1.0, 1.0], true),
        (1, [1.0, 10.0, 1.0], false),
        (0, [10.0, 1.0, 1.0], false),
    ];
    let mut worst = 0.0f64;
    for (which, scale, retarget) in changes {
        let changed = priority_planner(s, scheme, task_damping, scale, retarget);
        for (k, st) in states.iter().enumerate() {
            let (qa, _) = rate(s, &base, st);
            let (qb, _) = rate(s, &changed, st);
            let jacs = stack_jacobians(s, &base, st);
            assert!(
                (&qb - &qa).norm() > 1e-6 * qa.norm(),
                "{scheme:?} task {}: the change had no effect",
                which + 2
            );
            // Level 0 is the main task; with damped projectors only it stays exact.
            let levels = if tasks_above_exact { which + 1 } else { 1 };
            for (level, j) in jacs.iter().enumerate().take(levels) {
                let err = rate_change(j, &qa, &qb);
                worst = worst.max(err);
                assert!(err < 1e-9, "{scheme:?} λ_t = {task_damping} state {k}: changing task {} moved level {} (1 = main) by {err:e}:\n{} vs {}", which + 2, level + 1, j * &qa, j * &qb);
            }
            // The changed task's own rate does change, by far more than the tolerance above
            // (with λ_t > 0 a task whose projected rows are below λ_t is damped away by design).
            if !tasks_above_exact {
                continue;
            }
            let j = &jacs[which + 1];
            let own = (j * (&qb - &qa)).norm() / (j * &qa).norm().max(1e-300);
            // (ε_m's own term is small beside the main task's share of J_2 q̃̇: ≥ 4.5e-4 measured.)
            assert!(
                own > 1e-5,
                "{scheme:?} state {k}: task {} rate changed by only {own:e}",
                which + 2
            );
        }
    }
    worst
}

/// Secondary tasks at full gain never change J̃ q̃̇ (the main task is met whatever they do):
/// q̃̇ with every task vs with every ρ = 0; returns the relative change.
fn main_task_change_by_tasks(scheme: PriorityScheme, task_damping: f64, st: &PlannerState) -> f64 {
    let s = scenario();
    let p = priority_planner(s, scheme, task_damping, [1.0, 1.0, 1.0], false);
    let (q_all, _) = rate(s, &p, st);
    let mut off = st.clone();
    for t in &mut off.tasks {
        t.rho = 0.0;
    }
    let (q_none, _) = rate(s, &p, &off);
    rate_change(&stack_jacobians(s, &p, st)[0], &q_none, &q_all)
}

#[test]
fn lower_tasks_never_disturb_higher_ones_augmented() {
    let states = priority_states(scenario());
    let worst = check_strict_priority(PriorityScheme::Augmented, 0.0, &states, true);
    assert!(worst < 1e-9, "{worst:e}");
    for st in &states {
        assert!(main_task_change_by_tasks(PriorityScheme::Augmented, 0.0, st) < 1e-9);
    }
}

#[test]
fn lower_tasks_never_disturb_higher_ones_successive() {
    // Every state, each with the algorithmic singularity of task 3 below task 2 (λ_t = 0: the
    // dependent row is dropped by the relative pivot tolerance; see also the test below).
    let states = priority_states(scenario());
    check_strict_priority(PriorityScheme::Successive, 0.0, &states, true);
    for st in &states {
        assert!(main_task_change_by_tasks(PriorityScheme::Successive, 0.0, st) < 1e-9);
    }
}

#[test]
fn damped_task_rows_still_never_disturb_the_main_task() {
    // The scenario's λ_t = 1e-3 makes the projectors between secondary tasks approximate, but
    // the main task's rows are exact in both schemes, at every state (the main-task check also
    // at k = 0 and 30, where task 2's row is damped away).
    let states = priority_states(scenario());
    for scheme in [PriorityScheme::Augmented, PriorityScheme::Successive] {
        check_strict_priority(scheme, 1e-3, &states, false);
        for st in states.iter().chain(&run_states(scenario(), &[0, 30])) {
            let e = main_task_change_by_tasks(scheme, 1e-3, st);
            assert!(e < 1e-9, "{scheme:?}: {e:e}");
        }
    }
}

/// Task 3's two rows projected into N([J̃; J_2]) have one singular value at round-off (task 2's
/// row spans one of the two u directions). With λ_t = 0, `damped_rows_solve` (clik.rs) used to
/// keep that direction (its pivot test was the absolute `d > 1e-300`), divide by ~1e-28, and
/// the amplified round-off broke the main task (‖J̃ q̃̇ − b‖ ≈ 2e2 at k = 30 of the former
/// case study); the pivot tolerance is now relative (1e-12 of the largest Gram diagonal).
#[test]
fn successive_without_damping_keeps_the_main_task_at_an_algorithmic_singularity() {
    let s = scenario();
    let p = priority_planner(s, PriorityScheme::Successive, 0.0, [1.0, 1.0, 1.0], false);
    for (k, st) in [0, 30, 90].into_iter().zip(run_states(s, &[0, 30, 90])) {
        let sv = projected_singular_values(s, &p, &st, 1);
        assert!(
            sv.min() < 1e-12 * sv.max() && sv.max() > 1e-3,
            "k = {k}: task 3 projected below task 2 has singular values {sv}"
        );
        let e = main_task_change_by_tasks(PriorityScheme::Successive, 0.0, &st);
        assert!(
            e < 1e-9,
            "k = {k}: secondary tasks changed J̃ q̃̇ by {e:e} (relative)"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 5. The supervisor on a hand-built grasp.

/// Two Cartesian fingers (prismatic x, y, z) pinching a box on its ±x faces, planar motion
/// space, the angle θ₂ (about the plane normal) free: the main task locks x, y of both fingers
/// and θ₂, leaving the z joints (q[2] of finger 0, q[5] of finger 1) entirely free.
fn pinch() -> (Model, Grasp, GraspState) {
    two_point_grasp(0.0735, &[ContactVariable::Theta2], MotionSpace::Planar)
}

/// σ = q[joint], driven toward `target` (desired value) with gain `gain`.
#[derive(Debug)]
struct JointTask {
    joint: usize,
    target: [f64; 1],
    gain: [f64; 1],
}

impl SecondaryTask for JointTask {
    fn name(&self) -> &str {
        "joint"
    }
    fn dim(&self) -> usize {
        1
    }
    fn evaluate(&self, ctx: &TaskContext, sigma: &mut [f64], jacobian: &mut DMatrix<f64>) {
        sigma[0] = ctx.state.q[self.joint];
        jacobian[(0, self.joint)] = 1.0;
    }
    fn desired(&self) -> &[f64] {
        &self.target
    }
    fn gain(&self) -> &[f64] {
        &self.gain
    }
    fn channels(&self) -> Vec<String> {
        vec!["q".into()]
    }
    fn record(&self, ctx: &TaskContext, out: &mut [f64]) {
        out[0] = ctx.state.q[self.joint];
    }
}

/// A wall on q[joint] beyond `at`: C = k (q − at)² past it, 0 before; if `gate` is set, the
/// wall exists only while q[gate] < 0.5 (an obstacle that another motion clears; the gate is
/// a step, so ∇C has no component along q[gate]).
#[derive(Debug)]
struct Wall {
    joint: usize,
    at: f64,
    k: f64,
    gate: Option<usize>,
}

impl Wall {
    fn excess(&self, q: &DVector<f64>) -> f64 {
        if self.gate.is_some_and(|g| q[g] >= 0.5) {
            return 0.0;
        }
        (q[self.joint] - self.at).max(0.0)
    }
}

impl Constraint for Wall {
    fn name(&self) -> &str {
        "wall"
    }
    fn weight(&self) -> f64 {
        1.0
    }
    fn cost(&self, ctx: &TaskContext) -> f64 {
        self.k * self.excess(&ctx.state.q).powi(2)
    }
    fn reads_finger_frames(&self) -> bool {
        false
    }
    fn add_gradient(&self, ctx: &TaskContext, scale: f64, gradient: &mut DVector<f64>) -> f64 {
        gradient[self.joint] += scale * 2.0 * self.k * self.excess(&ctx.state.q);
        self.cost(ctx)
    }
}

const Z0: usize = 2; // finger 0's z joint: task A's
const Z1: usize = 5; // finger 1's z joint: task B's

fn pinch_planner(
    grasp: &Grasp,
    state: &GraspState,
    target_a: f64,
    gate: bool,
    mu: f64,
    scheme: PriorityScheme,
) -> Planner {
    Planner {
        period: 1e-3,
        duration: if gate { 0.7 } else { 0.6 },
        object_gain: 50.0,
        weights: DVector::from_fn(grasp.n_tilde(), |i, _| 1.0 + 0.5 * i as f64),
        damping: 0.0,
        task_damping: 0.0,
        priority: scheme,
        constraint_gain: 20.0,
        supervisor: SupervisorSettings {
            remove_threshold: 1e-3,
            insert_threshold: 1e-4,
            transition_rate: mu,
            transition_profile: TransitionProfile::Exponential,
        },
        tasks: vec![
            Box::new(JointTask {
                joint: Z0,
                target: [target_a],
                gain: [10.0],
            }),
            Box::new(JointTask {
                joint: Z1,
                target: [1.0],
                gain: [if gate { 4.0 } else { 10.0 }],
            }),
        ],
        constraints: vec![Box::new(Wall {
            joint: Z0,
            at: 0.5,
            k: 1.0,
            gate: gate.then_some(Z1),
        })],
        trajectory: ObjectTrajectory::hold(MotionSpace::Planar, &Placement::identity()),
        pad_references: grasp
            .fingers
            .iter()
            .zip(&state.delta_l)
            .map(|(f, dl)| PadReference::constant(f.pad, f.pad.stiffness * dl))
            .collect(),
        hazards: ambidex::hazards::HazardPolicy::default(),
    }
}

/// A main task with dependent rows (the pinch with finger 0 listed twice, the copy's contact
/// locked: its x, y rows repeat finger 0's and its ω_z row is zero) is reported singular at
/// every step and solved on its independent rows: the object pose error of every finger stays
/// at zero while a secondary task moves a free joint, and every rate stays finite, with the
/// exact and with the damped inverse.
#[test]
fn a_dependent_main_task_is_reported_and_met_on_its_independent_rows() {
    let (model, mut grasp, mut state) = pinch();
    let mut copy = grasp.fingers[0].clone();
    copy.name = "-x copy".into();
    copy.mask = ContactMask::new(&[]);
    grasp.fingers.push(copy);
    state.eta.push(state.eta[0]);
    state.delta_l.push(state.delta_l[0]);
    for damping in [0.0, 1e-3] {
        let mut p = pinch_planner(&grasp, &state, 0.3, false, 20.0, PriorityScheme::Successive);
        p.damping = damping;
        let mut ws = PlannerWorkspace::new(&model, &grasp, &p);
        let mut st = p.initial_state(&grasp, &state);
        for k in 0..100 {
            let report = p.step(&model, &grasp, &mut ws, &mut st).unwrap();
            let singular = report.singular.expect("a singular main task is reported");
            assert!(
                singular.ratio < 1e-9,
                "λ = {damping}, step {k}: ratio {:e}",
                singular.ratio
            );
            assert_eq!(singular.sigma_min, 0.0, "the copy's rows are dropped");
            assert!(st.q_tilde_dot.iter().all(|x| x.is_finite()));
            assert!(
                ws.e_o.amax() < 1e-9,
                "λ = {damping}, step {k}: object pose error {}",
                ws.e_o
            );
        }
        assert!(
            st.grasp.q[Z0] > 0.1,
            "λ = {damping}: the task on q[{Z0}] did not move it ({})",
            st.grasp.q[Z0]
        );
    }
}

/// One run of the pinch: per step the pre-step state, the report and the post-step rate.
struct PinchRun {
    states: Vec<PlannerState>,
    reports: Vec<StepReport>,
}

fn run_pinch(p: &Planner, model: &Model, grasp: &Grasp, start: &GraspState) -> PinchRun {
    let mut ws = PlannerWorkspace::new(model, grasp, p);
    let mut st = p.initial_state(grasp, start);
    let mut run = PinchRun {
        states: Vec::new(),
        reports: Vec::new(),
    };
    for _ in 0..(p.duration / p.period).round() as usize {
        run.states.push(st.clone());
        run.reports
            .push(p.step(model, grasp, &mut ws, &mut st).unwrap());
    }
    run.states.push(st);
    run
}

/// M_h = ‖∇C_Σ J_h†‖ of (35) by hand (J_h† = W⁻¹J_hᵀ(J_hW⁻¹J_hᵀ)⁻¹ of a one-row task).
fn metric(p: &Planner, model: &Model, grasp: &Grasp, st: &GraspState, h: usize) -> f64 {
    let gk = kinematics(model, grasp, st);
    let ctx = TaskContext {
        model,
        grasp,
        state: st,
        kinematics: &gk,
        object_targets: &[],
    };
    let mut g = DVector::zeros(grasp.n_tilde());
    for c in &p.constraints {
        c.add_gradient(&ctx, c.weight(), &mut g);
    }
    let mut sigma = [0.0];
    let mut j = DMatrix::zeros(1, grasp.n_tilde());
    p.tasks[h].evaluate(&ctx, &mut sigma, &mut j);
    let w_inv = DMatrix::from_diagonal(&p.weights.map(|x| 1.0 / x));
    let pinv = &w_inv * j.transpose() * (&j * &w_inv * j.transpose()).try_inverse().unwrap();
    (g.transpose() * pinv).norm()
}

fn check_supervisor_removes_the_conflicting_task(mu: f64, scheme: PriorityScheme) {
    let (model, grasp, start) = pinch();
    // Run 1: A's target (q = 1) lies behind the wall at 0.5.
    let p = pinch_planner(&grasp, &start, 1.0, false, mu, scheme);
    let run = run_pinch(&p, &model, &grasp, &start);
    let removed: Vec<(usize, usize)> = run
        .reports
        .iter()
        .enumerate()
        .filter_map(|(k, r)| r.removed.map(|h| (k, h)))
        .collect();
    let inserted: Vec<usize> = run.reports.iter().filter_map(|r| r.inserted).collect();
    assert!(
        !removed.is_empty(),
        "μ = {mu}, {scheme:?}: task A was never removed"
    );
    assert!(
        removed.iter().all(|(_, h)| *h == 2),
        "μ = {mu}, {scheme:?}: removals {removed:?} (task B = 3 must never be)"
    );
    // A is removed when (33) predicts C ≥ C̄: q[Z0] just past 0.5 + sqrt(C̄/k) ≈ 0.532, and
    // because its metric (35) is the largest: M_A > 0 = M_B.
    let (k, _) = removed[0];
    let st = &run.states[k];
    let next = st.q_tilde[Z0] + p.period * run.states[k + 1].q_tilde_dot[Z0];
    assert!(
        (next - 0.5).powi(2) >= 1e-3 * (1.0 - 1e-9) && st.q_tilde[Z0] < 0.5 + 1e-3f64.sqrt(),
        "removed at q = {}",
        st.q_tilde[Z0]
    );
    let (ma, mb) = (
        metric(&p, &model, &grasp, &st.grasp, 0),
        metric(&p, &model, &grasp, &st.grasp, 1),
    );
    assert!(ma > 1e-3 && mb == 0.0, "M_A = {ma:e}, M_B = {mb:e}");
    // (36) always predicts q[Z0] = 1 for A (behind the wall): A is never reinserted.
    assert!(
        inserted.is_empty(),
        "μ = {mu}, {scheme:?}: task A reinserted while its step (36) hits the wall: {inserted:?}"
    );
    let end = run.states.last().unwrap();
    assert!(!end.tasks[0].in_stack && end.tasks[1].in_stack);
    // The constraint term brings q[Z0] back to the wall; B reaches its target; the object
    // stays put (the main task's rows are untouched: x, y joints and θ₂ at rest).
    assert!(
        end.q_tilde[Z0] < 0.5 + 1e-3 && end.q_tilde[Z0] > 0.45,
        "q_A = {}",
        end.q_tilde[Z0]
    );
    assert!(
        (end.q_tilde[Z1] - 1.0).abs() < 1e-2,
        "q_B = {}",
        end.q_tilde[Z1]
    );
    for c in [0, 1, 3, 4, 6, 7] {
        assert!(
            end.q_tilde[c].abs() < 1e-9,
            "column {c} moved to {}",
            end.q_tilde[c]
        );
    }
    // The cost never went far past C̄.
    let wall = |st: &PlannerState| (st.q_tilde[Z0] - 0.5).max(0.0).powi(2);
    assert!(run.states.iter().map(wall).fold(0.0, f64::max) < 5.0 * 1e-3);
    // With μ > 0, A fades out over ~1/μ after its removal and drives q[Z0] on into the wall:
    // at later steps layer 1's condition (the predicted cost, here the next state's, ≥ C̄ and
    // rising) holds again while only B, whose metric is 0, is left in the stack — B must stay.
    let rising_after = (k + 1..run.reports.len())
        .filter(|&j| {
            wall(&run.states[j + 1]) >= 1e-3 && wall(&run.states[j + 1]) > wall(&run.states[j])
        })
        .count();
    if mu > 0.0 {
        assert!(
            rising_after > 0,
            "μ = {mu}, {scheme:?}: the cost never rose past C̄ after the removal"
        );
    }

    // Run 2: A's target (0.3) is inside the free region: nothing is ever removed.
    let p = pinch_planner(&grasp, &start, 0.3, false, mu, scheme);
    let run = run_pinch(&p, &model, &grasp, &start);
    assert!(run
        .reports
        .iter()
        .all(|r| r.removed.is_none() && r.inserted.is_none() && r.cost == 0.0));
    let end = run.states.last().unwrap();
    assert!((end.q_tilde[Z0] - 0.3).abs() < 1e-3 && (end.q_tilde[Z1] - 1.0).abs() < 1e-2);
}

#[test]
fn supervisor_removes_the_least_compatible_task_instant_switching() {
    check_supervisor_removes_the_conflicting_task(0.0, PriorityScheme::Successive);
    check_supervisor_removes_the_conflicting_task(0.0, PriorityScheme::Augmented);
}

/// With μ > 0 the removed task A fades out over ~1/μ, so the predicted cost of the next steps
/// is still ≥ C̄ and rising; layer 1 used to remove the only task left, B, whose metric (35) is
/// 0 — removing it cannot lower the cost (`least_compatible` picked the largest M_h even when
/// it was 0; it now picks none when every M_h vanishes). μ = 100 /s (a 10 ms fade): the fading
/// A also overshoots the wall by about its rate/μ, which at μ = 20 /s alone takes the cost to
/// 8.3e-3, past the 5 C̄ that the check allows (measured at 100 /s, both schemes: 2.7e-3, and
/// layer 1's condition holds again at 11 steps after the removal).
#[test]
fn supervisor_removes_the_least_compatible_task_smooth_switching() {
    check_supervisor_removes_the_conflicting_task(100.0, PriorityScheme::Successive);
    check_supervisor_removes_the_conflicting_task(100.0, PriorityScheme::Augmented);
}

#[test]
fn supervisor_reinserts_a_task_exactly_when_its_own_step_becomes_safe() {
    // Run 3: the wall exists while q[Z1] < 0.5; B (slower) clears it at t ≈ 0.17 s. A hits the
    // wall first and is removed; (36)-(37) keep it out while q[Z1] < 0.5 and reinsert it at the
    // first step with q[Z1] ≥ 0.5; then A reaches its target.
    check_reinsertion(0.0);
}

/// As above with μ = 20 /s; task B (metric 0) used to be removed right after A (see
/// supervisor_removes_the_least_compatible_task_smooth_switching).
#[test]
fn supervisor_reinserts_a_task_exactly_when_its_own_step_becomes_safe_smooth_switching() {
    check_reinsertion(20.0);
}

fn check_reinsertion(mu: f64) {
    let (model, grasp, start) = pinch();
    {
        let p = pinch_planner(&grasp, &start, 1.0, true, mu, PriorityScheme::Successive);
        let run = run_pinch(&p, &model, &grasp, &start);
        let removed: Vec<(usize, usize)> = run
            .reports
            .iter()
            .enumerate()
            .filter_map(|(k, r)| r.removed.map(|h| (k, h)))
            .collect();
        let inserted: Vec<(usize, usize)> = run
            .reports
            .iter()
            .enumerate()
            .filter_map(|(k, r)| r.inserted.map(|h| (k, h)))
            .collect();
        assert_eq!(removed.len(), 1, "μ = {mu}: {removed:?}");
        assert_eq!(removed[0].1, 2);
        assert_eq!(inserted.len(), 1, "μ = {mu}: {inserted:?}");
        assert_eq!(inserted[0].1, 2);
        let k = inserted[0].0;
        let first_clear = run
            .states
            .iter()
            .position(|s| s.q_tilde[Z1] >= 0.5)
            .unwrap();
        assert_eq!(
            k, first_clear,
            "μ = {mu}: reinserted at step {k}, the wall cleared at step {first_clear}"
        );
        assert!(removed[0].0 < k);
        let end = run.states.last().unwrap();
        assert!(end.tasks.iter().all(|t| t.in_stack));
        assert!(
            (end.q_tilde[Z0] - 1.0).abs() < 1e-2,
            "q_A = {}",
            end.q_tilde[Z0]
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Smooth transitions (38) on the case study.

struct Transitions {
    /// |q̃̇_d(k+1) − q̃̇_d(k)| at every stack change k.
    jumps: Vec<f64>,
    /// The largest one-step change of any ρ_h.
    max_rho_step: f64,
}

fn transitions(mu: f64) -> Transitions {
    let s = scenario();
    let mut p = s.planner().unwrap();
    p.supervisor.transition_rate = mu;
    // Every stack change of the case study happens before 0.1 s.
    p.duration = 0.3;
    let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
    assert!(r.events.len() >= 4, "μ = {mu}: {:?}", r.events);
    let jumps = r
        .events
        .iter()
        .map(|e| {
            let k = (e.t / p.period).round() as usize;
            (&r.q_tilde_dot[k + 1] - &r.q_tilde_dot[k]).norm()
        })
        .collect();
    let mut max_rho_step = 0.0f64;
    for h in 2..=4 {
        let rho = r.series.column(&format!("rho_{h}")).unwrap();
        // From the first sample on (ρ starts at 0 and rises per (38) as well).
        for w in rho.windows(2) {
            max_rho_step = max_rho_step.max((w[1] - w[0]).abs());
        }
    }
    Transitions {
        jumps,
        max_rho_step,
    }
}

#[test]
fn smooth_transitions_keep_the_planned_velocity_continuous_at_stack_changes() {
    // The case study's μ = 20 /s (at 10 /s its run has only 2 stack changes).
    let mu = scenario().planner().unwrap().supervisor.transition_rate;
    assert_eq!(mu, 20.0);
    let smooth = transitions(mu);
    let instant = transitions(0.0);
    // Measured: the smooth run's jumps at its 4 stack changes are 0.48 to 1.04 (rad/s, m/s
    // mixed, 2-norm of q̃̇_d); the bound is 1.5 times the largest.
    const BOUND: f64 = 1.6;
    let smooth_max = smooth.jumps.iter().copied().fold(0.0, f64::max);
    assert!(smooth_max < BOUND, "smooth jumps {:?}", smooth.jumps);
    // (38): ρ moves by at most 1 − e^{−μT} per step (0.0198 at μ = 20 /s, T = 1 ms).
    assert!(
        smooth.max_rho_step <= 1.0 - (-mu * 1e-3).exp() + 1e-12,
        "{}",
        smooth.max_rho_step
    );
    assert_eq!(instant.max_rho_step, 1.0);
    // Instant switching jumps (measured: 0.45 to 254 at its 4 changes, the upper median 216):
    // the largest exceeds the bound by 20×, the median by 4×.
    let mut sorted = instant.jumps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let max = *sorted.last().unwrap();
    assert!(max > 20.0 * BOUND, "instant jumps {:?}", instant.jumps);
    assert!(median > 4.0 * BOUND, "instant jumps {:?}", instant.jumps);
}

#[test]
fn on_object_finger_points_follow_each_fingers_own_object_target() {
    // Finger i's point is placed on the object at its own main-task target T_od,i: moving every
    // target alike moves every point alike (distances, hence (77), unchanged); moving one
    // finger's target (a detached finger staying behind) moves its point alone.
    let s = scenario();
    let c = FingerCollision {
        safety_distance: 0.05,
        gain: 1.0,
        weight: 1.0,
        points: FingerPoints::on_object(s.grasp.motion_space, s.object_pose),
    };
    let st = &s.initial_state;
    let gk = kinematics(&s.model, &s.grasp, st);
    let held = [0.0, 0.1, 0.0].repeat(4);
    let min_at = |targets: &[f64]| {
        let ctx = TaskContext {
            model: &s.model,
            grasp: &s.grasp,
            state: st,
            kinematics: &gk,
            object_targets: targets,
        };
        (c.min_point_distance(&ctx), c.cost(&ctx))
    };
    let (d0, cost0) = min_at(&held);
    assert_eq!((d0, cost0), min_at(&[]));
    // All four targets 10 mm along +x: the same distances (to round-off).
    let moved: Vec<f64> = [0.01, 0.1, 0.0].repeat(4);
    let (d1, cost1) = min_at(&moved);
    assert!((d1 - d0).abs() < 1e-15 && (cost1 - cost0).abs() < 1e-12 * cost0);
    // Tips 3 and 4 (gripper 2) carried 10 mm along +x, tips 1 and 2 left behind: the closest
    // pair, tip 4 beside tip 2 on the bottom face, goes from 42 mm to 52 mm (10 mm along x;
    // their pads' compressions differ by 1.8 mm across it).
    let mut apart = held.clone();
    for i in [2, 3] {
        apart[3 * i] = 0.01;
    }
    let (d2, _) = min_at(&apart);
    assert!(d2 > d0 + 0.0099 && d2 < d0 + 0.01, "{d0} -> {d2}");
}
