//! Dynamics and kinematics timings on the shared reference models, to compare with Pinocchio
//! C++'s figures in `shared/models/README.md` (two_gripper: FK + 4 tip Jacobians 0.86 µs, CRBA
//! 0.73 µs, RNEA 1.8 µs). Run: `cargo bench -p ambidex --bench dynamics`.

// `criterion_group!` defines an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use ambidex::dynamics::{
    bias, coriolis_matrix, crba, forward_dynamics, gravity, operational_space_inertia, rnea,
    DynamicsData,
};
use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData};
use ambidex::model::{model_from_urdf_str, FrameId, Model};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Matrix6xX, Vector3};

const TWO_GRIPPER: &str = include_str!("../../../../shared/models/two_gripper.urdf");
const DUAL_ARM_HAND: &str = include_str!("../../../../shared/models/dual_arm_hand.urdf");

fn load(text: &str, name: &str) -> Model {
    match model_from_urdf_str(text, name) {
        Ok(u) => u.model,
        Err(e) => panic!("{name}: {e}"),
    }
}

/// Seeded values in [-1, 1).
fn seeded(n: usize, seed: u64) -> DVector<f64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    DVector::from_fn(n, |_, _| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    })
}

fn bench_model(c: &mut Criterion, model: &Model, suffix: &str) {
    let n = model.nq();
    let (q, v, a) = (seeded(n, 1), seeded(n, 2), seeded(n, 3));
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut data = DynamicsData::new(model);
    let mut group = c.benchmark_group("dynamics");
    group.bench_function(format!("crba{suffix}"), |b| {
        b.iter(|| crba(model, &mut data, black_box(&q)))
    });
    group.bench_function(format!("rnea{suffix}"), |b| {
        b.iter(|| {
            rnea(
                model,
                &mut data,
                black_box(&q),
                black_box(&v),
                black_box(&a),
                &g,
            )
        })
    });
    group.bench_function(format!("bias{suffix}"), |b| {
        b.iter(|| bias(model, &mut data, black_box(&q), black_box(&v), &g))
    });
    group.bench_function(format!("gravity{suffix}"), |b| {
        b.iter(|| gravity(model, &mut data, black_box(&q), &g))
    });
    let tau = seeded(n, 4);
    group.bench_function(format!("forward_dynamics{suffix}"), |b| {
        b.iter(|| forward_dynamics(model, &mut data, black_box(&q), black_box(&v), &tau, &g))
    });
    group.bench_function(format!("coriolis{suffix}"), |b| {
        b.iter(|| coriolis_matrix(model, &mut data, black_box(&q), black_box(&v)))
    });
    if let Ok(tip) = model.frame_id("L_tipA") {
        group.bench_function(format!("operational_space{suffix}"), |b| {
            b.iter(|| {
                operational_space_inertia(model, &mut data, black_box(&q), tip, &[0, 1, 5], None)
            })
        });
    }
    group.finish();
}

fn fk_4_tip_jacobians(c: &mut Criterion, model: &Model) {
    let tips: Vec<FrameId> = ["L_tipA", "L_tipB", "R_tipA", "R_tipB"]
        .iter()
        .filter_map(|name| model.frame_id(name).ok())
        .collect();
    assert_eq!(tips.len(), 4);
    let q = seeded(model.nq(), 1);
    let mut kin = KinematicsData::new(model);
    let mut jacobians: Vec<Matrix6xX<f64>> = (0..4).map(|_| Matrix6xX::zeros(model.nq())).collect();
    let mut group = c.benchmark_group("kinematics");
    group.bench_function("fk_4_tip_jacobians", |b| {
        b.iter(|| {
            let _ = forward_kinematics(model, &mut kin, black_box(&q));
            for (tip, jac) in tips.iter().zip(jacobians.iter_mut()) {
                frame_jacobian(model, &kin, *tip, jac);
            }
        })
    });
    group.bench_function("fk", |b| {
        b.iter(|| forward_kinematics(model, &mut kin, black_box(&q)).is_ok())
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    let two_gripper = load(TWO_GRIPPER, "two_gripper.urdf");
    bench_model(c, &two_gripper, "");
    fk_4_tip_jacobians(c, &two_gripper);
    let dual = load(DUAL_ARM_HAND, "dual_arm_hand.urdf");
    bench_model(c, &dual, "_dual_arm_hand");
}

criterion_group!(dynamics_benches, benches);
criterion_main!(dynamics_benches);
