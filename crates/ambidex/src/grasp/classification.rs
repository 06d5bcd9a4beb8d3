use nalgebra::DMatrix;

use super::{Grasp, GraspKinematics};
use crate::model::Model;

/// Redundancy of one extended finger, Section II-C.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerRedundancy {
    /// The finger's name.
    pub finger: String,
    /// Active joints that move the finger plus its free contact variables.
    pub columns: usize,
    /// Rank of [J_{F_i}  J_{η_i}] on the motion space's rows.
    pub rank: usize,
    /// Dimension of its null space: motions of the extended finger with the object locked.
    pub null_space_dim: usize,
    /// Rank of J_{η_i} alone (equal to the number of free contact variables for point
    /// contacts: passive joints cannot move with the active ones and the object locked).
    pub j_eta_rank: usize,
}

/// The kinematic classification of a grasp at one configuration, Section II-C.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspClass {
    /// Per finger redundancy.
    pub fingers: Vec<FingerRedundancy>,
    /// Whether any extended finger is redundant.
    pub redundant: bool,
    /// Dimension of the object motions possible with every active joint locked: > 0 means
    /// the grasp is indeterminate.
    pub indeterminate_dim: usize,
    /// A basis of those object twists (columns; motion-space components of v_o), orthonormal.
    pub indeterminate_motions: DMatrix<f64>,
}

impl GraspClass {
    /// Whether the grasp is indeterminate (the planner's precondition fails).
    pub fn indeterminate(&self) -> bool {
        self.indeterminate_dim > 0
    }
}

/// As `ambidex classify --json` writes it: the fields, `redundant` per finger
/// (`null_space_dim > 0`), `indeterminate`, and the motions as a list of columns.
impl serde::Serialize for GraspClass {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let motions: Vec<Vec<f64>> = self
            .indeterminate_motions
            .column_iter()
            .map(|c| c.iter().copied().collect())
            .collect();
        let mut st = s.serialize_struct("GraspClass", 5)?;
        st.serialize_field("redundant", &self.redundant)?;
        st.serialize_field("indeterminate", &self.indeterminate())?;
        st.serialize_field("indeterminate_dim", &self.indeterminate_dim)?;
        st.serialize_field("indeterminate_motions", &motions)?;
        st.serialize_field("fingers", &self.fingers)?;
        st.end()
    }
}

impl serde::Serialize for FingerRedundancy {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("FingerRedundancy", 6)?;
        st.serialize_field("finger", &self.finger)?;
        st.serialize_field("columns", &self.columns)?;
        st.serialize_field("rank", &self.rank)?;
        st.serialize_field("null_space_dim", &self.null_space_dim)?;
        st.serialize_field("redundant", &(self.null_space_dim > 0))?;
        st.serialize_field("j_eta_rank", &self.j_eta_rank)?;
        st.end()
    }
}

const RANK_TOL: f64 = 1e-9;

fn rank(m: &DMatrix<f64>) -> usize {
    if m.is_empty() {
        return 0;
    }
    let sv = m.clone().svd(false, false).singular_values;
    let scale = sv.max().max(1.0);
    sv.iter().filter(|s| **s > RANK_TOL * scale).count()
}

/// Classifies the grasp whose kinematics `gk` was last updated (Section II-C):
/// - *redundant* if the null space of `[J_{F_i}  J_{η_i}]` is non-trivial for some finger;
/// - *indeterminate* if object motions are possible with all active joints locked, i.e. the
///   intersection over i of the null spaces of `[−J_{η_i}  G_iᵀ]` has a non-null object part:
///   `v_o` such that every `G_iᵀ v_o` lies in the range of `J_{η_i}`.
pub fn classify(model: &Model, grasp: &Grasp, gk: &GraspKinematics) -> GraspClass {
    let rows = grasp.motion_space.twist_rows();
    let d = rows.len();
    let mut fingers = Vec::with_capacity(grasp.fingers.len());
    let mut constraints: Vec<DMatrix<f64>> = Vec::new();
    for (i, finger) in grasp.fingers.iter().enumerate() {
        let support = model.frame_support(finger.tip_frame);
        let free: Vec<usize> = finger.mask.free_indices().collect();
        let j_eta = DMatrix::from_fn(d, free.len(), |r, c| {
            gk.fingers[i].j_eta[(rows[r], free[c])]
        });
        let extended = DMatrix::from_fn(d, support.len() + free.len(), |r, c| {
            if c < support.len() {
                gk.finger_jacobians[i][(rows[r], support[c].0)]
            } else {
                j_eta[(r, c - support.len())]
            }
        });
        let r = rank(&extended);
        fingers.push(FingerRedundancy {
            finger: finger.name.clone(),
            columns: extended.ncols(),
            rank: r,
            null_space_dim: extended.ncols() - r,
            j_eta_rank: rank(&j_eta),
        });
        // The part of G_iᵀ v_o that J_η cannot absorb: project onto range(J_η)^⊥.
        let g_t = DMatrix::from_fn(d, d, |r, c| {
            gk.fingers[i].grasp_transpose[(rows[r], rows[c])]
        });
        let perp = range_complement(&j_eta, d);
        constraints.push(perp.transpose() * g_t);
    }
    let total: usize = constraints.iter().map(|c| c.nrows()).sum();
    let mut a = DMatrix::zeros(total, d);
    let mut r0 = 0;
    for c in &constraints {
        a.view_mut((r0, 0), (c.nrows(), d)).copy_from(c);
        r0 += c.nrows();
    }
    let indeterminate_motions = null_space(&a, d);
    GraspClass {
        redundant: fingers.iter().any(|f| f.null_space_dim > 0),
        fingers,
        indeterminate_dim: indeterminate_motions.ncols(),
        indeterminate_motions,
    }
}

/// An orthonormal basis (columns) of the orthogonal complement of the range of `m` (d rows).
fn range_complement(m: &DMatrix<f64>, d: usize) -> DMatrix<f64> {
    if m.ncols() == 0 {
        return DMatrix::identity(d, d);
    }
    // Full U from the SVD of [m | 0] padded to square, so U has d columns.
    let mut padded = DMatrix::zeros(d, d.max(m.ncols()));
    padded.view_mut((0, 0), (d, m.ncols())).copy_from(m);
    let svd = padded.svd(true, false);
    let (Some(u), sv) = (svd.u, svd.singular_values) else {
        return DMatrix::zeros(d, 0);
    };
    let scale = sv.max().max(1.0);
    let keep: Vec<usize> = (0..d)
        .filter(|&k| sv.get(k).is_none_or(|s| *s <= RANK_TOL * scale))
        .collect();
    DMatrix::from_fn(d, keep.len(), |r, c| u[(r, keep[c])])
}

/// An orthonormal basis (columns) of the null space of `a` (n columns).
fn null_space(a: &DMatrix<f64>, n: usize) -> DMatrix<f64> {
    // Pad with zero rows so the SVD yields a full n × n Vᵀ.
    let mut padded = DMatrix::zeros(a.nrows().max(n), n);
    padded.view_mut((0, 0), (a.nrows(), n)).copy_from(a);
    let svd = padded.svd(false, true);
    let (Some(v_t), sv) = (svd.v_t, svd.singular_values) else {
        return DMatrix::zeros(n, 0);
    };
    let scale = sv.max().max(1.0);
    let keep: Vec<usize> = (0..n).filter(|&k| sv[k] <= RANK_TOL * scale).collect();
    DMatrix::from_fn(n, keep.len(), |r, c| v_t[(keep[c], r)])
}
