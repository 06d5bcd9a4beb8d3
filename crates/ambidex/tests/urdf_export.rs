//! `model_to_urdf`: the exported URDF loads back into the same kinematic tree (same q order,
//! every frame at the same place, same inertias), for random trees and the case study's robot.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::kinematics::{forward_kinematics, KinematicsData};
use ambidex::model::{model_from_urdf_str, model_to_urdf, random::random_tree, Model};
use ambidex::scenario::Scenario;
use approx::assert_relative_eq;
use nalgebra::DVector;

fn round_trip(model: &Model) {
    let text = model_to_urdf(model);
    let back = model_from_urdf_str(&text, "exported").unwrap();
    assert_eq!(back.model.nq(), model.nq());
    for (k, id) in back.file_order.iter().enumerate() {
        assert_eq!(id.0, k, "q order changed");
        assert_eq!(back.model.joint(*id).name, model.joints[k].name);
    }
    let q = DVector::from_fn(model.nq(), |i, _| 0.7 * ((i * 13 + 5) as f64).sin());
    let mut a = KinematicsData::new(model);
    let mut b = KinematicsData::new(&back.model);
    forward_kinematics(model, &mut a, &q).unwrap();
    forward_kinematics(&back.model, &mut b, &q).unwrap();
    for (f, frame) in model.frames.iter().enumerate() {
        let g = back.model.frame_id(&frame.name).unwrap();
        let (pa, pb) = (a.frame_placements[f], b.frame_placements[g.0]);
        assert_relative_eq!(
            pa.translation.vector,
            pb.translation.vector,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            *pa.rotation.matrix(),
            *pb.rotation.matrix(),
            epsilon = 1e-12
        );
    }
    for (ja, jb) in model.joints.iter().zip(&back.model.joints) {
        assert_relative_eq!(ja.inertia.mass, jb.inertia.mass, epsilon = 1e-12);
        assert_relative_eq!(ja.inertia.com, jb.inertia.com, epsilon = 1e-12);
        assert_relative_eq!(
            ja.inertia.rotational,
            jb.inertia.rotational,
            epsilon = 1e-12
        );
    }
}

#[test]
fn random_trees_round_trip_through_urdf() {
    for seed in 0..6 {
        round_trip(&random_tree(9, 200 + seed));
    }
}

#[test]
fn an_armature_urdf_cannot_hold_is_written_as_a_comment() {
    let mut model = random_tree(4, 7);
    model.joints[2].armature = 2.5e-3;
    let text = model_to_urdf(&model);
    let name = &model.joints[2].name;
    assert!(
        text.contains(&format!("<!-- joint {name} armature 0.0025 ")),
        "{text}"
    );
    assert_eq!(
        text.matches("armature").count(),
        3,
        "one comment only: {text}"
    );
    round_trip(&model);
}

#[test]
fn the_case_study_robot_round_trips_through_urdf() {
    round_trip(&Scenario::paper().unwrap().model);
}
