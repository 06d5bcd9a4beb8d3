use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Matrix6xX, Rotation3, Vector3, Vector6};

use super::{DynamicsError, Force, Motion, SpatialInertia};
use crate::model::{JointKind, Model};

/// Per-joint constants derived from the model once, by [`DynamicsData::new`].
///
/// Internally each joint frame is re-expressed in its *motion frame*, the joint frame rotated by
/// `alignment` so that the joint axis is +z: then every revolute joint is a rotation about z and
/// every prismatic joint a translation along z, and a joint's world rotation costs one 3 × 3
/// product and a plane rotation of two columns.
#[derive(Debug, Clone)]
pub(crate) struct JointConstants {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Index of the parent joint.
    pub parent: Option<usize>,
    /// `P_i`: joint frame from motion frame; `P_i e_z` is the joint axis.
    pub alignment: Matrix3<f64>,
    /// `P_λᵀ R_placement P_i`: the motion frame at q = 0 in the parent's motion frame.
    pub rotation_in_parent: Matrix3<f64>,
    /// Whether `rotation_in_parent` is exactly the identity (common in URDFs: no `rpy`, axes
    /// along z), which saves a 3 × 3 product per joint.
    pub rotation_in_parent_is_identity: bool,
    /// `P_λᵀ t_placement`: the joint origin in the parent's motion frame (m).
    pub position_in_parent: Vector3<f64>,
    /// Body mass (kg).
    pub mass: f64,
    /// Centre of mass in the motion frame (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, motion-frame axes (kg m²).
    pub inertia_about_com: Matrix3<f64>,
    /// Whether `inertia_about_com` is exactly diagonal (common in URDFs: inertias given in
    /// principal axes aligned with the link), which makes its rotation to Σ_b cheaper.
    pub inertia_is_diagonal: bool,
}

/// The dynamics workspace of one [`Model`]: every buffer the dynamics algorithms write,
/// allocated once by [`DynamicsData::new`]; the algorithms allocate nothing.
///
/// Spatial quantities are in Σ_b at Σ_b's origin (see [`Motion`]); joint-space quantities are
/// indexed like q (model order, parents first). `n` below is the number of joints.
#[derive(Debug, Clone)]
pub struct DynamicsData {
    /// Model constants (n), written by [`DynamicsData::new`].
    pub(crate) joints: Vec<JointConstants>,

    // --- Position stage: written by every algorithm from q. ---
    /// World rotation of each joint's motion frame (the joint frame turned so its axis is z;
    /// column 2 is the joint axis in Σ_b) (n).
    pub rotations: Vec<Matrix3<f64>>,
    /// World position of each joint frame's origin (m) (n).
    pub origins: Vec<Vector3<f64>>,
    /// Motion subspace `S_i` of each joint in Σ_b: revolute `[o_i × z_i; z_i]`, prismatic
    /// `[z_i; 0]` (n).
    pub motion_subspaces: Vec<Motion>,
    /// Spatial inertia of each joint's body about Σ_b's origin (n).
    pub body_inertias: Vec<SpatialInertia>,

    // --- Velocity / acceleration stage: written by `rnea`, `bias`, `gravity`, `coriolis_matrix`. ---
    /// Twist `v_i` of each body (n). Zero after `gravity`.
    pub velocities: Vec<Motion>,
    /// Spatial acceleration `a_i` of each body, gravity included as a base acceleration `−g` (n).
    /// Written by `rnea`, `bias`, `gravity`.
    pub accelerations: Vec<Motion>,
    /// After the backward pass: the force the parent exerts on the subtree of each joint
    /// through the joint (n). Written by `rnea`, `bias`, `gravity`.
    pub forces: Vec<Force>,
    /// `τ = M q̈ + C q̇ + g` (n). Written by `rnea`.
    pub tau: DVector<f64>,
    /// `b = C(q, q̇) q̇ + g(q)`, the nonlinear effects (n). Written by `bias` and
    /// `forward_dynamics`.
    pub bias: DVector<f64>,
    /// Generalized gravity `g(q)` (n). Written by `gravity`.
    pub gravity: DVector<f64>,

    // --- Mass matrix: written by `crba`, `forward_dynamics`, `coriolis_matrix`, `operational_space_inertia`. ---
    /// Composite inertia of each joint's subtree about Σ_b's origin (n).
    pub composite_inertias: Vec<SpatialInertia>,
    /// Joint-space inertia `M(q)`, full and symmetric (n × n). Written by `crba`,
    /// `forward_dynamics` and `operational_space_inertia`.
    pub mass_matrix: DMatrix<f64>,

    // --- Forward dynamics: written by `forward_dynamics` (and `operational_space_inertia`). ---
    /// The tree-sparse factorization `M = Lᵀ D L` (Featherstone's LTDL): D on the diagonal,
    /// `L_ij` (j supporting i, unit diagonal implied) at (j, i) above it; below the diagonal, M
    /// (n × n).
    pub mass_matrix_factor: DMatrix<f64>,
    /// Joint accelerations `q̈ = M⁻¹ (τ − b)` (n). Written by `forward_dynamics`.
    pub ddq: DVector<f64>,

    // --- Coriolis matrix: written by `coriolis_matrix`. ---
    /// `Ṡ_i = v_i × S_i`, the rate of each motion subspace (n).
    pub motion_subspace_rates: Vec<Motion>,
    /// Composite `Σ_k B_k` over each joint's subtree, `B_k = ½ (v_k ×* I_k − I_k v_k× + (I_k v_k)×̄)`,
    /// 6 × 6 on `[v; ω]` (n).
    pub composite_coriolis: Vec<Matrix6<f64>>,
    /// The Coriolis matrix `C(q, q̇)` with `Ṁ = C + Cᵀ`, (44) (n × n).
    pub coriolis: DMatrix<f64>,

    // --- Operational space: written by `operational_space_inertia`. ---
    /// Whether each joint took part in the last factorization of M: all of them after
    /// `forward_dynamics`; for `operational_space_inertia` with a base frame, the joints between
    /// the base and the frame (the others locked) (n).
    pub active_joints: Vec<bool>,
    /// The selected twist rows of the frame Jacobian in its first `k` rows, Σ_b axes, linear
    /// part at the frame origin (6 × n).
    pub os_jacobian: Matrix6xX<f64>,
    /// `M⁻¹ Jᵀ` in its first `k` columns (n × 6).
    pub os_minv_jt: DMatrix<f64>,
    /// `Λ⁻¹ = J M⁻¹ Jᵀ` in its top-left `k × k` block, zero elsewhere (6 × 6).
    pub os_inverse_inertia: Matrix6<f64>,
    /// `Λ` (damped if `Λ⁻¹` is singular) in its top-left `k × k` block, zero elsewhere (6 × 6).
    pub os_inertia: Matrix6<f64>,
    /// Eigenvalues of `Λ⁻¹`, ascending, in the first `k` entries (6).
    pub os_inverse_eigenvalues: Vector6<f64>,
    /// Matching eigenvectors (columns) of `Λ⁻¹` (and of `Λ`) (6 × 6).
    pub os_eigenvectors: Matrix6<f64>,
}

impl DynamicsData {
    /// A workspace sized for `model`, with the per-joint constants derived from it. Use it only
    /// with this model.
    pub fn new(model: &Model) -> Self {
        let n = model.nq();
        let alignments: Vec<Matrix3<f64>> = model
            .joints
            .iter()
            .map(|j| z_to_axis(&j.axis.into_inner()))
            .collect();
        let joints = model
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let p = alignments[i];
                let p_parent_t = j
                    .parent
                    .map_or_else(Matrix3::identity, |k| alignments[k.0].transpose());
                let rotation_in_parent = p_parent_t * j.placement.rotation.matrix() * p;
                let inertia_about_com = p.transpose() * j.inertia.rotational * p;
                JointConstants {
                    kind: j.kind,
                    parent: j.parent.map(|k| k.0),
                    alignment: p,
                    rotation_in_parent,
                    rotation_in_parent_is_identity: rotation_in_parent == Matrix3::identity(),
                    position_in_parent: p_parent_t * j.placement.translation.vector,
                    mass: j.inertia.mass,
                    com: p.transpose() * j.inertia.com,
                    inertia_about_com,
                    inertia_is_diagonal: inertia_about_com
                        == Matrix3::from_diagonal(&inertia_about_com.diagonal()),
                }
            })
            .collect();
        Self {
            joints,
            rotations: vec![Matrix3::identity(); n],
            origins: vec![Vector3::zeros(); n],
            motion_subspaces: vec![Motion::zero(); n],
            body_inertias: vec![SpatialInertia::zero(); n],
            velocities: vec![Motion::zero(); n],
            accelerations: vec![Motion::zero(); n],
            forces: vec![Force::zero(); n],
            tau: DVector::zeros(n),
            bias: DVector::zeros(n),
            gravity: DVector::zeros(n),
            composite_inertias: vec![SpatialInertia::zero(); n],
            mass_matrix: DMatrix::zeros(n, n),
            mass_matrix_factor: DMatrix::zeros(n, n),
            ddq: DVector::zeros(n),
            motion_subspace_rates: vec![Motion::zero(); n],
            composite_coriolis: vec![Matrix6::zeros(); n],
            coriolis: DMatrix::zeros(n, n),
            active_joints: vec![true; n],
            os_jacobian: Matrix6xX::zeros(n),
            os_minv_jt: DMatrix::zeros(n, 6),
            os_inverse_inertia: Matrix6::zeros(),
            os_inertia: Matrix6::zeros(),
            os_inverse_eigenvalues: Vector6::zeros(),
            os_eigenvectors: Matrix6::identity(),
        }
    }

    /// Number of joints the workspace is sized for.
    pub fn nq(&self) -> usize {
        self.joints.len()
    }

    /// Checks that the workspace was built for a model of this size.
    pub(crate) fn check(&self, model: &Model) -> Result<(), DynamicsError> {
        if self.nq() == model.nq() {
            Ok(())
        } else {
            Err(DynamicsError::WorkspaceMismatch {
                data: self.nq(),
                model: model.nq(),
            })
        }
    }
}

/// A rotation taking +z to the unit vector `axis` (exactly the identity for +z).
fn z_to_axis(axis: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    if (axis - z).norm() < 1e-15 {
        Matrix3::identity()
    } else if (axis + z).norm() < 1e-9 {
        Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
    } else {
        Rotation3::rotation_between(&z, axis).map_or_else(Matrix3::identity, |r| r.into_inner())
    }
}
