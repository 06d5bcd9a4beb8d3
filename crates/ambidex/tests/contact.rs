//! Contact kinematics (8)-(24) and the grasp (25): the extended-finger Jacobians J_η, G_i and
//! J_Δl against finite differences of the object pose seen through the finger, on random
//! trees and every kind of chart; the grasp classification of Section II-C; the case study's
//! initial grasp.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod fixtures;

use ambidex::contact::{ContactMask, ContactVariable, ElasticPad, ExtendedFinger};
use ambidex::grasp::{classify, GraspKinematics};
use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData, MotionSpace};
use ambidex::model::random::random_tree;
use ambidex::scenario::Scenario;
use ambidex::spatial::{euler_xyz, vee, Placement};
use ambidex::surface::{ChartId, Shape};
use approx::assert_relative_eq;
use fixtures::two_point_grasp;
use nalgebra::{DVector, Matrix3, Matrix6xX, Vector2, Vector3, Vector5, Vector6};

fn shapes() -> Vec<(Shape, Vector2<f64>)> {
    vec![
        (
            Shape::new_box(Vector3::new(0.05, 0.03, 0.02)).unwrap(),
            Vector2::new(0.01, -0.005),
        ),
        (Shape::sphere(0.04).unwrap(), Vector2::new(0.4, 0.3)),
        (
            Shape::ellipsoid(Vector3::new(0.05, 0.03, 0.04)).unwrap(),
            Vector2::new(-0.7, 0.4),
        ),
        (
            Shape::cylinder(0.03, 0.05).unwrap(),
            Vector2::new(1.1, 0.01),
        ),
    ]
}

/// v_o = [ȯ_o; ω_o] from central differences of the object placement along a parameter.
fn fd_twist(f: impl Fn(f64) -> Placement) -> Vector6<f64> {
    let h = 1e-6;
    let (p, m, c) = (f(h), f(-h), f(0.0));
    let dp = (p.translation.vector - m.translation.vector) / (2.0 * h);
    let dr: Matrix3<f64> = (p.rotation.matrix() - m.rotation.matrix()) / (2.0 * h);
    let w = vee(&(dr * c.rotation.matrix().transpose()));
    Vector6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z)
}

#[test]
fn extended_finger_jacobians_match_finite_differences() {
    for (seed, (shape, xi)) in shapes().into_iter().enumerate() {
        let model = random_tree(7, 100 + seed as u64);
        let tip = model.frame_id("tip_0").unwrap();
        let finger = ExtendedFinger {
            name: "f".into(),
            tip_frame: tip,
            palm_frame: tip,
            alignment: euler_xyz(&Vector3::new(0.3, -0.5, 1.2)),
            chart: ChartId::new(if matches!(shape, Shape::Box(_)) { 2 } else { 0 }),
            pad: ElasticPad {
                rest_length: 0.0245,
                stiffness: 1000.0,
                damping: 20.0,
            },
            mask: ContactMask::new(&ContactVariable::ALL),
        };
        let chart = shape.chart(finger.chart).unwrap();
        let q0 = DVector::from_fn(model.nq(), |i, _| 0.3 * (i as f64 + 1.0).sin());
        let eta0 = Vector5::new(xi.x, xi.y, 0.2, -0.4, 0.7);
        let dl0 = 0.003;
        let pose = |q: &DVector<f64>, eta: &Vector5<f64>, dl: f64| {
            let mut data = KinematicsData::new(&model);
            forward_kinematics(&model, &mut data, q).unwrap();
            finger.kinematics(chart, &data, eta, dl).object_placement()
        };
        let mut data = KinematicsData::new(&model);
        forward_kinematics(&model, &mut data, &q0).unwrap();
        let fk = finger.kinematics(chart, &data, &eta0, dl0);
        let mut j_f = Matrix6xX::zeros(model.nq());
        frame_jacobian(&model, &data, tip, &mut j_f);
        // (23) with only q̇_j: G_iᵀ v_o = J_F e_j.
        for j in 0..model.nq() {
            let v = fd_twist(|h| {
                let mut q = q0.clone();
                q[j] += h;
                pose(&q, &eta0, dl0)
            });
            assert_relative_eq!(
                fk.grasp_transpose * v,
                j_f.column(j).into_owned(),
                epsilon = 1e-7
            );
            assert_relative_eq!(
                fk.object_twist_from(&j_f.column(j).into_owned()),
                v,
                epsilon = 1e-7
            );
        }
        // Only η̇_k: G_iᵀ v_o = J_η e_k.
        for k in 0..5 {
            let v = fd_twist(|h| {
                let mut eta = eta0;
                eta[k] += h;
                pose(&q0, &eta, dl0)
            });
            let col = fk.j_eta.column(k).into_owned();
            assert_relative_eq!(fk.grasp_transpose * v, col, epsilon = 1e-7);
            assert!(col.norm() > 1e-3, "J_eta column {k} trivially zero");
        }
        // Only Δl̇: G_iᵀ v_o = J_Δl.
        let v = fd_twist(|h| pose(&q0, &eta0, dl0 + h));
        assert_relative_eq!(fk.grasp_transpose * v, fk.j_delta_l, epsilon = 1e-7);
        // The pad lies along the normal (8) and the contact point is on the surface.
        let l = finger.pad.rest_length - dl0;
        assert_relative_eq!(
            fk.finger_position - fk.contact_point,
            fk.normal * l,
            epsilon = 1e-14
        );
        let local = fk
            .object_placement()
            .inverse_transform_point(&fk.contact_point.into());
        assert!(shape.signed_distance(&local.coords).abs() < 1e-9);
    }
}

#[test]
fn planar_pose_rate_map_is_identity_and_spatial_is_euler() {
    let x = [0.1, 0.2, 0.3, 0.4, -0.5, 0.6];
    assert_eq!(
        MotionSpace::Planar
            .pose_rate_map(&x[..3])
            .fixed_view::<3, 3>(0, 0)
            .into_owned(),
        Matrix3::identity()
    );
    // Spatial Γ: ω = H(φ) φ̇, checked against differences of the Euler rotation.
    let g = MotionSpace::Spatial.pose_rate_map(&x);
    let phi = Vector3::new(x[3], x[4], x[5]);
    let h = 1e-6;
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = h;
        let dr = (euler_xyz(&(phi + e)) - euler_xyz(&(phi - e))) / (2.0 * h);
        let w = vee(&(dr * euler_xyz(&phi).transpose()));
        assert_relative_eq!(
            w,
            g.fixed_view::<3, 1>(3, 3 + k).into_owned(),
            epsilon = 1e-9
        );
    }
}

#[test]
fn case_study_initial_grasp_is_consistent_and_not_indeterminate() {
    let s = Scenario::paper().unwrap();
    let mut gk = GraspKinematics::new(&s.model, &s.grasp);
    gk.update(&s.model, &s.grasp, &s.initial_state).unwrap();
    // Every extended finger sees the object at the desired pose [0, 0.1] m, 0 rad.
    for i in 0..4 {
        let x = gk.x_o.rows(3 * i, 3);
        assert!(
            (x[0] - 0.0).abs() < 1e-9 && (x[1] - 0.1).abs() < 1e-9 && x[2].abs() < 1e-9,
            "finger {i}: {x}"
        );
        let desired = s.pad_references[i].compression(0.0).0;
        assert!((s.initial_state.delta_l[i] - desired).abs() < 1e-9);
    }
    assert_eq!(gk.j_tilde.shape(), (12, 14 + 6));
    let class = classify(&s.model, &s.grasp, &gk);
    assert!(!class.indeterminate(), "{class:?}");
    assert!(class.redundant);
    for f in &class.fingers {
        assert_eq!(
            f.j_eta_rank,
            s.grasp
                .fingers
                .iter()
                .find(|g| g.name == f.finger)
                .unwrap()
                .mask
                .count()
        );
    }
}

#[test]
fn box_held_by_two_opposite_point_contacts_is_indeterminate_about_their_line() {
    use ContactVariable::*;
    let (model, grasp, state) =
        two_point_grasp(0.0745, &[Theta1, Theta2, Theta3], MotionSpace::Spatial);
    let mut gk = GraspKinematics::new(&model, &grasp);
    gk.update(&model, &grasp, &state).unwrap();
    let class = classify(&model, &grasp, &gk);
    assert!(class.indeterminate());
    assert_eq!(class.indeterminate_dim, 1);
    // The one motion: rotation about the x axis, the line through both contacts.
    let v = class.indeterminate_motions.column(0);
    let expected = Vector6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
    assert!((v.dot(&expected)).abs() > 1.0 - 1e-9, "{v}");
    // Locking the contact angles (no ball-and-socket freedom) removes the indeterminacy.
    let (model, grasp, state) = two_point_grasp(0.0745, &[], MotionSpace::Spatial);
    let mut gk = GraspKinematics::new(&model, &grasp);
    gk.update(&model, &grasp, &state).unwrap();
    assert!(!classify(&model, &grasp, &gk).indeterminate());
    // Each Cartesian finger with three free angles is redundant: 6 columns, rank 6 → no;
    // with sliding too (5 free variables + 3 joints = 8 columns) it is.
    let (model, grasp, state) =
        two_point_grasp(0.0745, &ContactVariable::ALL, MotionSpace::Spatial);
    let mut gk = GraspKinematics::new(&model, &grasp);
    gk.update(&model, &grasp, &state).unwrap();
    let class = classify(&model, &grasp, &gk);
    assert!(class.redundant);
    assert_eq!(class.fingers[0].null_space_dim, 2);
}
