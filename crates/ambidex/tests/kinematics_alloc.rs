//! A kinematics update and a grasp-kinematics update allocate nothing once their workspaces
//! exist (a counting global allocator watches).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use ambidex::grasp::GraspKinematics;
use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData};
use ambidex::scenario::Scenario;
use nalgebra::Matrix6xX;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn kinematics_and_grasp_kinematics_updates_allocate_nothing() {
    let s = Scenario::paper().unwrap();
    let mut data = KinematicsData::new(&s.model);
    let mut jac = Matrix6xX::zeros(s.model.nq());
    let mut gk = GraspKinematics::new(&s.model, &s.grasp);
    let tip = s.grasp.fingers[0].tip_frame;
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..100 {
        forward_kinematics(&s.model, &mut data, &s.initial_state.q).unwrap();
        frame_jacobian(&s.model, &data, tip, &mut jac);
        gk.update(&s.model, &s.grasp, &s.initial_state).unwrap();
    }
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst) - before, 0);
}
