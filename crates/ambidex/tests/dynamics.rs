//! Rigid-body dynamics, `M q̈ + C q̇ + g = τ` and Properties 1-2 (43)-(44) of Section III-B:
//! identities between the algorithms, finite differences of energies computed from kinematics
//! alone, the closed form of a planar 2R arm, and the no-allocation contract. On seeded random
//! trees (revolute and prismatic, branched) and on the shared URDF models.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use ambidex::dynamics::{
    bias, coriolis_matrix, crba, forward_dynamics, gravity, operational_space_inertia, rnea,
    DynamicsData, DynamicsError,
};
use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData};
use ambidex::model::{
    model_from_urdf_str, random::random_tree, FrameId, Inertia, JointId, JointKind, JointLimits,
    Model, ModelBuilder, ModelError,
};
use ambidex::spatial::{placement, vee};
use approx::assert_relative_eq;
use common::allocations_in;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3};

// ---------------------------------------------------------------------------------------------
// Fixtures.

const TWO_GRIPPER: &str = include_str!("../../../../shared/models/two_gripper.urdf");
const ARM_HAND: &str = include_str!("../../../../shared/models/arm_hand.urdf");
const DUAL_ARM_HAND: &str = include_str!("../../../../shared/models/dual_arm_hand.urdf");

/// Seeded random trees (6-14 joints, mixed kinds, branched; every third joint with an armature)
/// and the three shared URDF models.
fn models() -> Vec<Model> {
    let mut out: Vec<Model> = (0..10)
        .map(|seed| with_armature(random_tree(6 + (seed as usize % 9), seed)))
        .collect();
    for (text, name) in [
        (TWO_GRIPPER, "two_gripper.urdf"),
        (ARM_HAND, "arm_hand.urdf"),
        (DUAL_ARM_HAND, "dual_arm_hand.urdf"),
    ] {
        out.push(model_from_urdf_str(text, name).unwrap().model);
    }
    assert!(out
        .iter()
        .any(|m| m.joints.iter().any(|j| j.kind == JointKind::Prismatic)));
    out
}

/// `model` with an armature on every third joint (0.01-0.03 kg m² or kg).
fn with_armature(mut model: Model) -> Model {
    for (k, j) in model
        .joints
        .iter_mut()
        .enumerate()
        .filter(|(k, _)| k % 3 == 1)
    {
        j.armature = 0.01 * (1.0 + (k % 3) as f64 + 0.5 * (k as f64).sin().abs());
    }
    model
}

/// Uniform in [-scale, scale), from a small LCG.
fn seeded(n: usize, seed: u64, scale: f64) -> DVector<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    DVector::from_fn(n, |_, _| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 * scale - scale
    })
}

fn seeded_gravity(seed: u64) -> Vector3<f64> {
    let g = seeded(3, seed ^ 0x9e37, 1.0);
    Vector3::new(g[0], g[1], g[2]).normalize() * 9.81
}

fn mass_matrix(model: &Model, data: &mut DynamicsData, q: &DVector<f64>) -> DMatrix<f64> {
    crba(model, data, q).unwrap();
    data.mass_matrix.clone()
}

/// The largest |a_ij − b_ij| relative to max(1, max |b|).
fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).abs().max() / b.abs().max().max(1e-300)
}

// ---------------------------------------------------------------------------------------------
// Identities between the algorithms.

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for model in models() {
        let mut data = DynamicsData::new(&model);
        for sample in 0..3 {
            let q = seeded(model.nq(), sample, 2.0);
            let m = mass_matrix(&model, &mut data, &q);
            assert_eq!(m, m.transpose(), "{}", model.name);
            let eig = m.clone().symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{}: λ_m = {}", model.name, eig.min());
            assert!(m.clone().cholesky().is_some());
        }
    }
}

#[test]
fn rnea_with_unit_accelerations_gives_the_mass_matrix_columns() {
    let zero_g = Vector3::zeros();
    for model in models() {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        let q = seeded(n, 11, 2.0);
        let m = mass_matrix(&model, &mut data, &q);
        let mut from_rnea = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut e = DVector::zeros(n);
            e[k] = 1.0;
            rnea(&model, &mut data, &q, &DVector::zeros(n), &e, &zero_g).unwrap();
            from_rnea.set_column(k, &data.tau);
        }
        assert!(rel_err(&from_rnea, &m) < 1e-12, "{}", model.name);
    }
}

#[test]
fn rnea_is_mass_matrix_times_acceleration_plus_bias() {
    for model in models() {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        let (q, v, a) = (seeded(n, 1, 2.0), seeded(n, 2, 1.5), seeded(n, 3, 1.0));
        let g = seeded_gravity(4);
        let m = mass_matrix(&model, &mut data, &q);
        bias(&model, &mut data, &q, &v, &g).unwrap();
        let b = data.bias.clone();
        rnea(&model, &mut data, &q, &v, &a, &g).unwrap();
        let expected = &m * &a + &b;
        assert_relative_eq!(
            data.tau,
            expected,
            epsilon = 1e-11 * expected.amax().max(1.0)
        );
        // bias at v = 0 is the gravity.
        gravity(&model, &mut data, &q, &g).unwrap();
        let gq = data.gravity.clone();
        bias(&model, &mut data, &q, &DVector::zeros(n), &g).unwrap();
        assert_relative_eq!(data.bias, gq, epsilon = 1e-12 * gq.amax().max(1.0));
        assert!(gq.amax() > 1e-3, "{}: gravity trivially zero", model.name);
    }
}

#[test]
fn bias_is_coriolis_matrix_times_velocity_plus_gravity() {
    for model in models() {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        for sample in 0..2 {
            let (q, v) = (seeded(n, 10 + sample, 2.0), seeded(n, 20 + sample, 2.0));
            let g = seeded_gravity(sample);
            coriolis_matrix(&model, &mut data, &q, &v).unwrap();
            let c = data.coriolis.clone();
            gravity(&model, &mut data, &q, &g).unwrap();
            let gq = data.gravity.clone();
            bias(&model, &mut data, &q, &v, &g).unwrap();
            let expected = &c * &v + &gq;
            let scale = expected.amax().max(1e-6);
            assert_relative_eq!(data.bias, expected, epsilon = 1e-11 * scale);
            assert!(
                (&c * &v).amax() > 1e-6,
                "{}: C q̇ trivially zero",
                model.name
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Property 2 (44): Ṁ = C + Cᵀ, and C from the Christoffel symbols of M.

#[test]
fn mass_matrix_rate_minus_twice_coriolis_is_skew_symmetric() {
    let h = 1e-6;
    for model in models() {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        for sample in 0..2 {
            let (q, v) = (seeded(n, 30 + sample, 2.0), seeded(n, 40 + sample, 2.0));
            let m_dot = (mass_matrix(&model, &mut data, &(&q + &v * h))
                - mass_matrix(&model, &mut data, &(&q - &v * h)))
                / (2.0 * h);
            coriolis_matrix(&model, &mut data, &q, &v).unwrap();
            let c = data.coriolis.clone();
            let skew = &m_dot - &c * 2.0;
            let scale = m_dot.abs().max();
            assert!(scale > 1e-4, "{}: Ṁ trivially zero", model.name);
            assert!(
                (&skew + skew.transpose()).abs().max() < 1e-7 * scale,
                "{}: Ṁ − 2C not skew: {:e}",
                model.name,
                (&skew + skew.transpose()).abs().max()
            );
            // C itself is not symmetric (else C = Ṁ/2 would do and C q̇ would be wrong).
            assert!((&c - c.transpose()).abs().max() > 1e-3 * scale);
        }
    }
}

#[test]
fn coriolis_matrix_matches_the_christoffel_symbols() {
    // C_ij = Σ_k Γ_ijk q̇_k, Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i).
    let h = 1e-6;
    for model in models().into_iter().filter(|m| m.nq() <= 23) {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        let (q, v) = (seeded(n, 50, 2.0), seeded(n, 51, 2.0));
        let dm: Vec<DMatrix<f64>> = (0..n)
            .map(|k| {
                let mut e = DVector::zeros(n);
                e[k] = h;
                (mass_matrix(&model, &mut data, &(&q + &e))
                    - mass_matrix(&model, &mut data, &(&q - &e)))
                    / (2.0 * h)
            })
            .collect();
        let christoffel = DMatrix::from_fn(n, n, |i, j| {
            (0..n)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * v[k])
                .sum::<f64>()
        });
        coriolis_matrix(&model, &mut data, &q, &v).unwrap();
        let scale = christoffel.abs().max();
        assert!(
            (&data.coriolis - &christoffel).abs().max() < 1e-7 * scale,
            "{}",
            model.name
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Energies computed from forward kinematics alone.

/// Each body's centre of mass in Σ_b, from `kinematics::forward_kinematics`.
fn body_coms(model: &Model, kin: &mut KinematicsData, q: &DVector<f64>) -> Vec<Vector3<f64>> {
    forward_kinematics(model, kin, q).unwrap();
    model
        .joints
        .iter()
        .enumerate()
        .map(|(k, j)| {
            kin.joint_placements[k]
                .transform_point(&j.inertia.com.into())
                .coords
        })
        .collect()
}

#[test]
fn gravity_is_the_gradient_of_the_potential_energy() {
    // U(q) = −Σ_k m_k gᵀ c_k(q), g(q) = ∂U/∂q.
    let h = 1e-6;
    for model in models() {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        let mut kin = KinematicsData::new(&model);
        let g = seeded_gravity(7);
        let q = seeded(n, 60, 2.0);
        let mut potential = |q: &DVector<f64>| -> f64 {
            let coms = body_coms(&model, &mut kin, q);
            -model
                .joints
                .iter()
                .zip(&coms)
                .map(|(j, c)| j.inertia.mass * g.dot(c))
                .sum::<f64>()
        };
        let fd = DVector::from_fn(n, |k, _| {
            let mut e = DVector::zeros(n);
            e[k] = h;
            (potential(&(&q + &e)) - potential(&(&q - &e))) / (2.0 * h)
        });
        gravity(&model, &mut data, &q, &g).unwrap();
        assert_relative_eq!(data.gravity, fd, epsilon = 1e-7 * fd.amax());
        assert!(fd.amax() > 1e-3);
    }
}

#[test]
fn kinetic_energy_is_the_sum_over_bodies() {
    // ½ q̇ᵀ M q̇ = Σ_k ½ (m_k |v_ck|² + ω_kᵀ R_k I_k R_kᵀ ω_k + armature_k q̇_k²), body
    // velocities by central differences of forward kinematics along q̇.
    let h = 1e-6;
    for model in models() {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        let mut kin = KinematicsData::new(&model);
        let (q, v) = (seeded(n, 70, 2.0), seeded(n, 71, 2.0));
        forward_kinematics(&model, &mut kin, &(&q + &v * h)).unwrap();
        let plus = kin.joint_placements.clone();
        forward_kinematics(&model, &mut kin, &(&q - &v * h)).unwrap();
        let minus = kin.joint_placements.clone();
        forward_kinematics(&model, &mut kin, &q).unwrap();
        let mut t_bodies = 0.0;
        for (k, j) in model.joints.iter().enumerate() {
            let x = &kin.joint_placements[k];
            let r = x.rotation.matrix();
            let o_dot = (plus[k].translation.vector - minus[k].translation.vector) / (2.0 * h);
            let r_dot: Matrix3<f64> =
                (plus[k].rotation.matrix() - minus[k].rotation.matrix()) / (2.0 * h);
            let w = vee(&(r_dot * r.transpose()));
            let v_c = o_dot + w.cross(&(r * j.inertia.com));
            let i_world = r * j.inertia.rotational * r.transpose();
            t_bodies += 0.5
                * (j.inertia.mass * v_c.norm_squared()
                    + w.dot(&(i_world * w))
                    + j.armature * v[k] * v[k]);
        }
        let m = mass_matrix(&model, &mut data, &q);
        let t = 0.5 * v.dot(&(&m * &v));
        assert_relative_eq!(t, t_bodies, max_relative = 1e-8);
        assert!(t > 1e-6);
    }
}

#[test]
fn armature_adds_to_the_mass_matrix_diagonal_and_to_the_torque_only() {
    for model in models().into_iter().take(10) {
        assert!(model.joints.iter().any(|j| j.armature > 0.0));
        let n = model.nq();
        let mut bare = model.clone();
        bare.joints.iter_mut().for_each(|j| j.armature = 0.0);
        let (q, v, a) = (seeded(n, 80, 1.5), seeded(n, 81, 2.0), seeded(n, 82, 3.0));
        let g = seeded_gravity(83);
        let mut data = DynamicsData::new(&model);
        let m = mass_matrix(&model, &mut data, &q);
        let m0 = mass_matrix(&bare, &mut data, &q);
        let diag = DVector::from_iterator(n, model.joints.iter().map(|j| j.armature));
        assert_relative_eq!(m - m0, DMatrix::from_diagonal(&diag), epsilon = 1e-15);
        rnea(&model, &mut data, &q, &v, &a, &g).unwrap();
        let tau = data.tau.clone();
        rnea(&bare, &mut data, &q, &v, &a, &g).unwrap();
        assert_relative_eq!(tau, &data.tau + diag.component_mul(&a), epsilon = 1e-12);
        // Bias and gravity do not see it (a constant inertia on the joint's own rate).
        bias(&model, &mut data, &q, &v, &g).unwrap();
        let b = data.bias.clone();
        bias(&bare, &mut data, &q, &v, &g).unwrap();
        assert_eq!(b, data.bias);
    }
}

// ---------------------------------------------------------------------------------------------
// Forward dynamics.

#[test]
fn forward_dynamics_inverts_rnea() {
    for model in models() {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        let (q, v, a) = (seeded(n, 80, 2.0), seeded(n, 81, 1.5), seeded(n, 82, 3.0));
        let g = seeded_gravity(8);
        rnea(&model, &mut data, &q, &v, &a, &g).unwrap();
        let tau = data.tau.clone();
        forward_dynamics(&model, &mut data, &q, &v, &tau, &g).unwrap();
        let m = data.mass_matrix.clone();
        // Relative to the conditioning of M.
        let eig = m.symmetric_eigenvalues();
        let cond = eig.max() / eig.min();
        assert!(
            (&data.ddq - &a).amax() < 1e-13 * cond * a.amax(),
            "{}: cond {cond:e}, err {:e}",
            model.name,
            (&data.ddq - &a).amax()
        );
    }
}

#[test]
fn forward_dynamics_reports_a_mass_matrix_that_is_not_positive_definite() {
    // The second joint of a 2R arm moves nothing: M_22 = 0.
    let mut b = ModelBuilder::new("2R-massless");
    let link = Inertia {
        mass: 1.0,
        com: Vector3::new(0.1, 0.0, 0.0),
        rotational: Matrix3::identity() * 0.01,
    };
    let at = |x: f64| placement(Matrix3::identity(), Vector3::new(x, 0.0, 0.0));
    let j1 = b
        .add_joint(
            "q1",
            JointKind::Revolute,
            None,
            at(0.0),
            Vector3::z(),
            JointLimits::NONE,
            link,
        )
        .unwrap();
    b.add_joint(
        "q2",
        JointKind::Revolute,
        Some(j1),
        at(0.3),
        Vector3::z(),
        JointLimits::NONE,
        Inertia::zero(),
    )
    .unwrap();
    let model = b.build();
    let mut data = DynamicsData::new(&model);
    let z = DVector::zeros(2);
    let err = forward_dynamics(&model, &mut data, &z, &z, &z, &Vector3::zeros()).unwrap_err();
    assert!(
        matches!(
            err,
            DynamicsError::NotPositiveDefinite {
                joint: JointId(1),
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("q2"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Closed form: the planar 2R arm.

#[test]
fn planar_2r_arm_has_its_textbook_dynamics() {
    // Links of length l1 (and l2, unused), mass m_i, centre of mass at lc_i along the link,
    // inertia I_i about z at the centre of mass; axes along z, gravity g along −y. With
    // c2 = cos q2, c1 = cos q1, c12 = cos(q1 + q2), h = −m2 l1 lc2 sin q2 (Spong, §7.3):
    //   M11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 c2) + I1 + I2
    //   M12 = m2 (lc2² + l1 lc2 c2) + I2,  M22 = m2 lc2² + I2
    //   C = [[h q̇2, h (q̇1 + q̇2)], [−h q̇1, 0]]  (the Christoffel one)
    //   g1 = (m1 lc1 + m2 l1) g c1 + m2 lc2 g c12,  g2 = m2 lc2 g c12.
    // The inertias get off-diagonal terms that planar motion about z must not see.
    let (l1, lc1, lc2) = (0.4, 0.15, 0.12);
    let (m1, m2) = (1.3, 0.7);
    let (i1, i2) = (0.021, 0.008);
    let g = 9.81;
    let inertia = |m: f64, lc: f64, izz: f64| Inertia {
        mass: m,
        com: Vector3::new(lc, 0.0, 0.0),
        rotational: Matrix3::new(0.05, 0.001, 0.003, 0.001, 0.04, -0.002, 0.003, -0.002, izz),
    };
    let at = |x: f64| placement(Matrix3::identity(), Vector3::new(x, 0.0, 0.0));
    let mut b = ModelBuilder::new("2R");
    let j1 = b
        .add_joint(
            "q1",
            JointKind::Revolute,
            None,
            at(0.0),
            Vector3::z(),
            JointLimits::NONE,
            inertia(m1, lc1, i1),
        )
        .unwrap();
    b.add_joint(
        "q2",
        JointKind::Revolute,
        Some(j1),
        at(l1),
        Vector3::z(),
        JointLimits::NONE,
        inertia(m2, lc2, i2),
    )
    .unwrap();
    let model = b.build();
    let mut data = DynamicsData::new(&model);
    let gravity_vec = Vector3::new(0.0, -g, 0.0);
    for (q1, q2, v1, v2) in [(0.7_f64, -0.4_f64, 1.3, -0.8), (-2.1, 1.9, -0.5, 2.2)] {
        let q = DVector::from_vec(vec![q1, q2]);
        let v = DVector::from_vec(vec![v1, v2]);
        let (c1, c2, c12) = (q1.cos(), q2.cos(), (q1 + q2).cos());
        let h = -m2 * l1 * lc2 * q2.sin();
        let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        let m_expected = DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]);
        let c_expected = DMatrix::from_row_slice(2, 2, &[h * v2, h * (v1 + v2), -h * v1, 0.0]);
        let g_expected = DVector::from_vec(vec![
            (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12,
            m2 * lc2 * g * c12,
        ]);
        crba(&model, &mut data, &q).unwrap();
        assert_relative_eq!(data.mass_matrix, m_expected, epsilon = 1e-14);
        coriolis_matrix(&model, &mut data, &q, &v).unwrap();
        assert_relative_eq!(data.coriolis, c_expected, epsilon = 1e-14);
        gravity(&model, &mut data, &q, &gravity_vec).unwrap();
        assert_relative_eq!(data.gravity, g_expected, epsilon = 1e-13);
        bias(&model, &mut data, &q, &v, &gravity_vec).unwrap();
        assert_relative_eq!(data.bias, &c_expected * &v + &g_expected, epsilon = 1e-13);
    }
}

// ---------------------------------------------------------------------------------------------
// Operational space (43).

/// Λ = (J_S M_A⁻¹ J_Sᵀ)⁻¹ the dense way: J from `kinematics::frame_jacobian`, restricted to the
/// rows `rows` and the joint set `active` (M_A the block of M).
fn dense_inverse_inertia(
    model: &Model,
    q: &DVector<f64>,
    frame: FrameId,
    rows: &[usize],
    active: &[usize],
) -> DMatrix<f64> {
    let mut kin = KinematicsData::new(model);
    forward_kinematics(model, &mut kin, q).unwrap();
    let mut j = Matrix6xX::zeros(model.nq());
    frame_jacobian(model, &kin, frame, &mut j);
    let mut data = DynamicsData::new(model);
    let m = mass_matrix(model, &mut data, q);
    let js = DMatrix::from_fn(rows.len(), active.len(), |r, c| j[(rows[r], active[c])]);
    let ma = DMatrix::from_fn(active.len(), active.len(), |r, c| m[(active[r], active[c])]);
    let ma_inv = ma.try_inverse().unwrap();
    &js * ma_inv * js.transpose()
}

fn check_against_dense(
    model: &Model,
    q: &DVector<f64>,
    frame: FrameId,
    base: Option<FrameId>,
    rows: &[usize],
) -> bool {
    let above: Vec<JointId> = base
        .map(|b| model.frame_support(b).to_vec())
        .unwrap_or_default();
    let active: Vec<usize> = match base {
        None => (0..model.nq()).collect(),
        Some(_) => model
            .frame_support(frame)
            .iter()
            .filter(|j| !above.contains(j))
            .map(|j| j.0)
            .collect(),
    };
    let a = dense_inverse_inertia(model, q, frame, rows, &active);
    let eig = a.clone().symmetric_eigenvalues();
    let (mu_min, mu_max) = (eig.min(), eig.max());
    let mut data = DynamicsData::new(model);
    let os = operational_space_inertia(model, &mut data, q, frame, rows, base).unwrap();
    let k = rows.len();
    let got_inv = data.os_inverse_inertia.view((0, 0), (k, k)).into_owned();
    assert_relative_eq!(got_inv, a, epsilon = 1e-12 * mu_max);
    if mu_min > 1e-6 * mu_max {
        assert_eq!(os.damping, None);
        let lambda = a.clone().try_inverse().unwrap();
        let got = data.os_inertia.view((0, 0), (k, k)).into_owned();
        assert!(rel_err(&got, &lambda) < 1e-9, "{}", model.name);
        assert_relative_eq!(os.lambda_min, 1.0 / mu_max, max_relative = 1e-9);
        assert_relative_eq!(os.lambda_max, 1.0 / mu_min, max_relative = 1e-9);
        true
    } else {
        if mu_min < 1e-12 * mu_max {
            assert!(
                os.damping.is_some(),
                "{}: singular Λ⁻¹ not reported",
                model.name
            );
            assert!(os.lambda_max.is_finite() && os.lambda_max > 1e3 * os.lambda_min);
        }
        false
    }
}

#[test]
fn operational_space_inertia_matches_the_dense_formula() {
    let mut exact = 0;
    for model in models().into_iter().take(11) {
        let q = seeded(model.nq(), 90, 2.0);
        for f in 0..model.frames.len() {
            if !model.frames[f].name.starts_with("tip_") && !model.frames[f].name.contains("tip") {
                continue;
            }
            for rows in [&[0usize, 1, 5][..], &[0, 1, 2], &[0, 1, 2, 3, 4, 5], &[3]] {
                exact += usize::from(check_against_dense(&model, &q, FrameId(f), None, rows));
            }
        }
    }
    assert!(exact > 20, "{exact}");
}

#[test]
fn finger_operational_space_inertia_locks_the_arm() {
    // The finger model (41): Λ of a tip relative to its palm, with the arm joints locked.
    let model = model_from_urdf_str(TWO_GRIPPER, "two_gripper.urdf")
        .unwrap()
        .model;
    let q = seeded(model.nq(), 5, 1.5);
    for (tip, palm) in [
        ("L_tipA", "L_palm"),
        ("R_tipA", "R_palm"),
        ("L_tipB", "L_palm"),
    ] {
        let (tip, palm) = (model.frame_id(tip).unwrap(), model.frame_id(palm).unwrap());
        assert!(check_against_dense(&model, &q, tip, Some(palm), &[0, 1]));
    }
    // Three finger joints move tip A in the plane: Λ is 3 × 3 and exact; two joints cannot
    // give tip B three planar directions: damped, and said so.
    let (tip_a, tip_b, palm) = (
        model.frame_id("L_tipA").unwrap(),
        model.frame_id("L_tipB").unwrap(),
        model.frame_id("L_palm").unwrap(),
    );
    assert!(check_against_dense(
        &model,
        &q,
        tip_a,
        Some(palm),
        &[0, 1, 5]
    ));
    let mut data = DynamicsData::new(&model);
    let os =
        operational_space_inertia(&model, &mut data, &q, tip_b, &[0, 1, 5], Some(palm)).unwrap();
    assert!(os.damping.is_some());
    // Locking the arm changes Λ: the whole-body one is different.
    let whole = operational_space_inertia(&model, &mut data, &q, tip_a, &[0, 1, 5], None).unwrap();
    let finger =
        operational_space_inertia(&model, &mut data, &q, tip_a, &[0, 1, 5], Some(palm)).unwrap();
    assert!((whole.lambda_max - finger.lambda_max).abs() > 1e-6 * finger.lambda_max);
    // A palm of the other gripper is not on the tip's path.
    let other = model.frame_id("R_palm").unwrap();
    assert!(matches!(
        operational_space_inertia(&model, &mut data, &q, tip_a, &[0, 1], Some(other)),
        Err(DynamicsError::NotAnAncestor { .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Errors.

#[test]
fn wrong_sizes_and_rows_are_reported() {
    let model = random_tree(7, 3);
    let mut data = DynamicsData::new(&model);
    let (q, short) = (DVector::zeros(7), DVector::zeros(6));
    let g = Vector3::zeros();
    let err = rnea(&model, &mut data, &q, &short, &q, &g).unwrap_err();
    assert_eq!(
        err,
        DynamicsError::Model(Box::new(ModelError::WrongLength {
            what: "v",
            got: 6,
            expected: 7
        }))
    );
    assert!(crba(&model, &mut data, &short).is_err());
    assert!(forward_dynamics(&model, &mut data, &q, &q, &short, &g).is_err());
    let other = random_tree(6, 3);
    assert!(matches!(
        crba(&other, &mut data, &short),
        Err(DynamicsError::WorkspaceMismatch { data: 7, model: 6 })
    ));
    for rows in [&[][..], &[0, 0], &[6], &[0, 1, 2, 3, 4, 5, 0]] {
        let err =
            operational_space_inertia(&model, &mut data, &q, FrameId(0), rows, None).unwrap_err();
        assert!(matches!(err, DynamicsError::BadRows { .. }), "{err:?}");
        assert!(err.to_string().contains("hint"));
    }
}

// ---------------------------------------------------------------------------------------------
// No allocation after DynamicsData::new.

#[test]
fn algorithms_allocate_nothing_after_new() {
    // The counter works.
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1.0_f64; 8]))) > 0);
    for model in [
        model_from_urdf_str(TWO_GRIPPER, "two_gripper.urdf")
            .unwrap()
            .model,
        random_tree(12, 5),
    ] {
        let n = model.nq();
        let mut data = DynamicsData::new(&model);
        let (q, v, a) = (seeded(n, 1, 1.0), seeded(n, 2, 1.0), seeded(n, 3, 1.0));
        let g = Vector3::new(0.0, 0.0, -9.81);
        let tip = FrameId(model.frames.len() - 1);
        let palm = model.frame_id("L_palm").ok();
        let tip_a = model.frame_id("L_tipA").unwrap_or(tip);
        let count = allocations_in(|| {
            crba(&model, &mut data, &q).unwrap();
            rnea(&model, &mut data, &q, &v, &a, &g).unwrap();
            bias(&model, &mut data, &q, &v, &g).unwrap();
            gravity(&model, &mut data, &q, &g).unwrap();
            let tau = std::mem::replace(&mut data.tau, DVector::zeros(0));
            forward_dynamics(&model, &mut data, &q, &v, &tau, &g).unwrap();
            data.tau = tau;
            coriolis_matrix(&model, &mut data, &q, &v).unwrap();
            operational_space_inertia(&model, &mut data, &q, tip_a, &[0, 1, 5], palm).unwrap();
            operational_space_inertia(&model, &mut data, &q, tip, &[0, 1, 2, 3, 4, 5], None)
                .unwrap();
        });
        assert_eq!(count, 0, "{}", model.name);
    }
}
