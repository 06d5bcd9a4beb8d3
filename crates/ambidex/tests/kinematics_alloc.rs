//! A kinematics update and a grasp-kinematics update allocate nothing once their workspaces
//! exist (a counting global allocator watches).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::grasp::GraspKinematics;
use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData};
use ambidex::scenario::Scenario;
use nalgebra::Matrix6xX;

mod common;

use common::allocations_in;

#[test]
fn kinematics_and_grasp_kinematics_updates_allocate_nothing() {
    let s = Scenario::paper().unwrap();
    let mut data = KinematicsData::new(&s.model);
    let mut jac = Matrix6xX::zeros(s.model.nq());
    let mut gk = GraspKinematics::new(&s.model, &s.grasp);
    let tip = s.grasp.fingers[0].tip_frame;
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1.0_f64; 8]))) > 0);
    let n = allocations_in(|| {
        for _ in 0..100 {
            forward_kinematics(&s.model, &mut data, &s.initial_state.q).unwrap();
            frame_jacobian(&s.model, &data, tip, &mut jac);
            gk.update(&s.model, &s.grasp, &s.initial_state).unwrap();
        }
    });
    assert_eq!(n, 0);
}
