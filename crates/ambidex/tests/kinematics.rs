//! Forward kinematics and frame Jacobians, (1)-(7): finite differences on seeded random trees,
//! the closed form of a planar 2R arm, and the decomposition (4)-(5) on the two-gripper model.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::kinematics::{
    forward_kinematics, frame_jacobian, frame_jacobian_in_parent, system_jacobian, KinematicsData,
};
use ambidex::model::{
    model_from_urdf_str, random::random_tree, FrameId, Inertia, JointId, JointKind, JointLimits,
    Model, ModelBuilder,
};
use ambidex::spatial::{placement, skew, vee};
use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3};

fn seeded_q(model: &Model, seed: u64) -> DVector<f64> {
    // A small LCG is enough for test configurations.
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    DVector::from_fn(model.nq(), |_, _| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    })
}

/// Central differences of the frame placement along each joint: [ȯ; ω] per column.
fn fd_jacobian(model: &Model, q: &DVector<f64>, frame: FrameId) -> Matrix6xX<f64> {
    let h = 1e-6;
    let mut data = KinematicsData::new(model);
    let mut out = Matrix6xX::zeros(model.nq());
    for j in 0..model.nq() {
        let mut qp = q.clone();
        qp[j] += h;
        let mut qm = q.clone();
        qm[j] -= h;
        forward_kinematics(model, &mut data, &qp).unwrap();
        let tp = data.frame_placements[frame.0];
        forward_kinematics(model, &mut data, &qm).unwrap();
        let tm = data.frame_placements[frame.0];
        forward_kinematics(model, &mut data, q).unwrap();
        let t0 = data.frame_placements[frame.0];
        let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let dr: Matrix3<f64> = (tp.rotation.matrix() - tm.rotation.matrix()) / (2.0 * h);
        let w = vee(&(dr * t0.rotation.matrix().transpose()));
        out.fixed_view_mut::<3, 1>(0, j).copy_from(&dp);
        out.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
    }
    out
}

#[test]
fn frame_jacobians_match_finite_differences_on_random_trees() {
    for seed in 0..12 {
        let model = random_tree(6 + (seed as usize % 9), seed);
        let mut data = KinematicsData::new(&model);
        for sample in 0..3 {
            let q = seeded_q(&model, seed * 10 + sample);
            forward_kinematics(&model, &mut data, &q).unwrap();
            for f in 0..model.frames.len() {
                let mut j = Matrix6xX::zeros(model.nq());
                frame_jacobian(&model, &data, FrameId(f), &mut j);
                let fd = fd_jacobian(&model, &q, FrameId(f));
                assert_relative_eq!(j, fd, epsilon = 1e-7);
                if !model.frame_support(FrameId(f)).is_empty() {
                    assert!(j.norm() > 1e-3, "analytic Jacobian trivially zero");
                }
            }
        }
    }
}

#[test]
fn random_trees_mix_joint_kinds_and_branch() {
    let mut prismatic = 0;
    let mut branched = 0;
    for seed in 0..12 {
        let model = random_tree(6 + (seed as usize % 9), seed);
        prismatic += model
            .joints
            .iter()
            .filter(|j| j.kind == JointKind::Prismatic)
            .count();
        let tips = model
            .frames
            .iter()
            .filter(|f| f.name.starts_with("tip_"))
            .count();
        branched += usize::from(tips > 1);
    }
    assert!(prismatic >= 6, "{prismatic}");
    assert!(branched >= 6, "{branched}");
}

#[test]
fn planar_2r_arm_has_its_textbook_jacobian() {
    // Links a1, a2 along x, axes along z. Tip: p = (a1 c1 + a2 c12, a1 s1 + a2 s12), so
    // ∂p/∂q1 = (-a1 s1 - a2 s12, a1 c1 + a2 c12), ∂p/∂q2 = (-a2 s12, a2 c12), ω = (1, 1) along z.
    let (a1, a2) = (0.3, 0.2);
    let mut b = ModelBuilder::new("2R");
    let none = Inertia::zero();
    let id = |x: f64| placement(Matrix3::identity(), Vector3::new(x, 0.0, 0.0));
    let j1 = b
        .add_joint(
            "q1",
            JointKind::Revolute,
            None,
            id(0.0),
            Vector3::z(),
            JointLimits::NONE,
            none,
        )
        .unwrap();
    let j2 = b
        .add_joint(
            "q2",
            JointKind::Revolute,
            Some(j1),
            id(a1),
            Vector3::z(),
            JointLimits::NONE,
            none,
        )
        .unwrap();
    let tip = b.add_frame("tip", Some(j2), id(a2)).unwrap();
    let model = b.build();
    let q = DVector::from_vec(vec![0.7, -0.4]);
    let mut data = KinematicsData::new(&model);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let mut j = Matrix6xX::zeros(2);
    frame_jacobian(&model, &data, tip, &mut j);
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    let expected = Matrix6xX::from_column_slice(&[
        -a1 * s1 - a2 * s12,
        a1 * c1 + a2 * c12,
        0.0,
        0.0,
        0.0,
        1.0,
        -a2 * s12,
        a2 * c12,
        0.0,
        0.0,
        0.0,
        1.0,
    ]);
    assert_relative_eq!(j, expected, epsilon = 1e-14);
    let p = data.frame_placements[tip.0].translation.vector;
    assert_relative_eq!(
        p,
        Vector3::new(a1 * c1 + a2 * c12, a1 * s1 + a2 * s12, 0.0),
        epsilon = 1e-14
    );
}

const TWO_GRIPPER: &str = include_str!("../../../../shared/models/two_gripper.urdf");

#[test]
fn finger_jacobian_decomposes_as_in_eq_4() {
    // J_F = [G_hᵀ(o_{f,h}) J_h , R̄_h J^h_f] (4)-(5).
    let urdf = model_from_urdf_str(TWO_GRIPPER, "two_gripper.urdf").unwrap();
    let model = urdf.model;
    let palm = model.frame_id("L_palm").unwrap();
    let mut data = KinematicsData::new(&model);
    for tip_name in ["L_tipA", "L_tipB", "R_tipA", "R_tipB"] {
        let tip = model.frame_id(tip_name).unwrap();
        let palm = if tip_name.starts_with('R') {
            model.frame_id("R_palm").unwrap()
        } else {
            palm
        };
        let q = seeded_q(&model, 7);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let n = model.nq();
        let (mut j_f, mut j_h, mut j_fh) = (
            Matrix6xX::zeros(n),
            Matrix6xX::zeros(n),
            Matrix6xX::zeros(n),
        );
        frame_jacobian(&model, &data, tip, &mut j_f);
        frame_jacobian(&model, &data, palm, &mut j_h);
        frame_jacobian_in_parent(&model, &data, tip, palm, &mut j_fh);
        let o_fh = data.frame_placements[tip.0].translation.vector
            - data.frame_placements[palm.0].translation.vector;
        let mut g_t = nalgebra::Matrix6::identity();
        g_t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&o_fh)));
        let r_h = *data.frame_placements[palm.0].rotation.matrix();
        let mut r_bar = nalgebra::Matrix6::zeros();
        r_bar.fixed_view_mut::<3, 3>(0, 0).copy_from(&r_h);
        r_bar.fixed_view_mut::<3, 3>(3, 3).copy_from(&r_h);
        let assembled = g_t * &j_h + r_bar * &j_fh;
        assert_relative_eq!(j_f, assembled, epsilon = 1e-13);
        assert!(j_fh.norm() > 1e-3 && j_h.norm() > 1e-3);
    }
}

#[test]
fn system_jacobian_stacks_finger_jacobians_with_zero_blocks() {
    let model = model_from_urdf_str(TWO_GRIPPER, "two_gripper.urdf")
        .unwrap()
        .model;
    let tips: Vec<FrameId> = ["L_tipA", "L_tipB", "R_tipA", "R_tipB"]
        .iter()
        .map(|n| model.frame_id(n).unwrap())
        .collect();
    let mut data = KinematicsData::new(&model);
    forward_kinematics(&model, &mut data, &seeded_q(&model, 3)).unwrap();
    let mut j = DMatrix::zeros(24, model.nq());
    system_jacobian(&model, &data, &tips, &mut j);
    for (i, &tip) in tips.iter().enumerate() {
        for c in 0..model.nq() {
            let moves = model.frame_support(tip).iter().any(|s| s.0 == c);
            let block = j.view((6 * i, c), (6, 1));
            assert_eq!(block.norm() > 0.0, moves, "tip {i} joint {c}");
        }
    }
}

#[test]
fn jacobian_derivative_matches_finite_differences_of_the_jacobian() {
    use ambidex::kinematics::frame_jacobian_derivative;
    for seed in 0..6 {
        let model = random_tree(8, 40 + seed);
        let q = seeded_q(&model, seed);
        let mut data = KinematicsData::new(&model);
        for f in 0..model.frames.len() {
            let frame = FrameId(f);
            let support = model.frame_support(frame).to_vec();
            for &k in &support {
                let h = 1e-6;
                let jac_at = |dq: f64| {
                    let mut qq = q.clone();
                    qq[k.0] += dq;
                    let mut d = KinematicsData::new(&model);
                    forward_kinematics(&model, &mut d, &qq).unwrap();
                    let mut j = Matrix6xX::zeros(model.nq());
                    frame_jacobian(&model, &d, frame, &mut j);
                    j
                };
                let fd = (jac_at(h) - jac_at(-h)) / (2.0 * h);
                forward_kinematics(&model, &mut data, &q).unwrap();
                let p = data.frame_placements[f].translation.vector;
                for &j in &support {
                    let analytic = frame_jacobian_derivative(&model, &data, &p, j, k);
                    assert_relative_eq!(analytic, fd.column(j.0).into_owned(), epsilon = 1e-7);
                }
            }
        }
    }
}

#[test]
fn urdf_joints_are_placed_parents_first_earliest_in_the_file_first() {
    // The file lists a child before its parent and a fixed joint between two movable ones:
    // the model takes, at each step, the earliest joint (file order) whose parent is placed.
    let link = |n: &str| format!("<link name=\"{n}\"/>");
    let joint = |n: &str, kind: &str, parent: &str, child: &str| {
        format!(
            "<joint name=\"{n}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/>\
             <origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        )
    };
    let text = format!(
        "<robot name=\"r\">{}{}{}{}{}{}</robot>",
        ["base", "a", "b", "c", "d"].map(link).concat(),
        joint("j_c", "revolute", "b", "c"),
        joint("fixed_ab", "fixed", "a", "b"),
        joint("j_a", "revolute", "base", "a"),
        joint("j_d", "revolute", "base", "d"),
        "",
    );
    let urdf = model_from_urdf_str(&text, "order.urdf").unwrap();
    let model_order: Vec<&str> = urdf.model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(model_order, ["j_a", "j_c", "j_d"]);
    assert_eq!(urdf.joint_names(), ["j_c", "j_a", "j_d"]);
    // j_c hangs below j_a through the fixed joint: 0.1 + 0.1 m out along j_a's link.
    let j_c = &urdf.model.joints[1];
    assert_eq!(j_c.parent, Some(urdf.model.joint_id("j_a").unwrap()));
    assert_relative_eq!(j_c.placement.translation.x, 0.2, epsilon = 1e-15);
    let c = urdf.model.frame_id("c").unwrap();
    assert_eq!(urdf.model.frame(c).parent, Some(JointId(1)));
}
