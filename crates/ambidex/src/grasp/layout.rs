use nalgebra::{DVector, Vector5};

use crate::contact::{ExtendedFinger, ETA_DIM};
use crate::kinematics::MotionSpace;
use crate::surface::Shape;

/// A grasp: the object's surface, the extended fingers touching it and the motion space the
/// task lives in. Fixed during a run.
#[derive(Debug, Clone)]
pub struct Grasp {
    /// The object surface, in the object frame Σ_o.
    pub object: Shape,
    /// The extended fingers, in the paper's numbering order (finger 1 first).
    pub fingers: Vec<ExtendedFinger>,
    /// Which twist components count (planar in the case study).
    pub motion_space: MotionSpace,
    /// Number of robot joints (the size of q).
    pub nq: usize,
}

/// The configuration of a grasp: joints q, all five contact variables of every finger (the
/// locked ones keep their value), and every pad's compression Δl.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspState {
    /// Joint positions (rad or m), nq.
    pub q: DVector<f64>,
    /// η_i = [u, v, θ₁, θ₂, θ₃] per finger.
    pub eta: Vec<Vector5<f64>>,
    /// Pad compression Δl_i (m) per finger.
    pub delta_l: Vec<f64>,
}

impl GraspState {
    /// Copies another state of the same sizes into this one without allocating.
    pub fn copy_from(&mut self, other: &GraspState) {
        self.q.copy_from(&other.q);
        self.eta.copy_from_slice(&other.eta);
        self.delta_l.copy_from_slice(&other.delta_l);
    }
}

impl Grasp {
    /// Number of free contact variables over all fingers.
    pub fn n_free(&self) -> usize {
        self.fingers.iter().map(|f| f.mask.count()).sum()
    }

    /// Size of q̃ = [q; η] of (25): joints plus free contact variables.
    pub fn n_tilde(&self) -> usize {
        self.nq + self.n_free()
    }

    /// Column in q̃ of finger `i`'s first free contact variable.
    pub fn eta_offset(&self, i: usize) -> usize {
        self.nq
            + self.fingers[..i]
                .iter()
                .map(|f| f.mask.count())
                .sum::<usize>()
    }

    /// Finger `i`'s free contact variables as (index in η_i, column in q̃) pairs.
    pub fn free_columns(&self, i: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let offset = self.eta_offset(i);
        self.fingers[i]
            .mask
            .free_indices()
            .enumerate()
            .map(move |(k, var)| (var, offset + k))
    }

    /// Rows of the main task: the motion space's dimension times the number of fingers.
    pub fn task_rows(&self) -> usize {
        self.motion_space.dim() * self.fingers.len()
    }

    /// Packs q and the free contact variables into q̃.
    pub fn pack(&self, state: &GraspState, q_tilde: &mut DVector<f64>) {
        q_tilde.rows_mut(0, self.nq).copy_from(&state.q);
        let mut c = self.nq;
        for (f, eta) in self.fingers.iter().zip(&state.eta) {
            for k in f.mask.free_indices() {
                q_tilde[c] = eta[k];
                c += 1;
            }
        }
    }

    /// Unpacks q̃ into q and the free contact variables (the locked ones are left as they are).
    pub fn unpack(&self, q_tilde: &DVector<f64>, state: &mut GraspState) {
        state.q.copy_from(&q_tilde.rows(0, self.nq));
        let mut c = self.nq;
        for (f, eta) in self.fingers.iter().zip(state.eta.iter_mut()) {
            for k in f.mask.free_indices() {
                eta[k] = q_tilde[c];
                c += 1;
            }
        }
    }

    /// A zero state of the right sizes.
    pub fn zero_state(&self) -> GraspState {
        GraspState {
            q: DVector::zeros(self.nq),
            eta: vec![Vector5::zeros(); self.fingers.len()],
            delta_l: vec![0.0; self.fingers.len()],
        }
    }

    /// Name of free variable `c - nq` of q̃ (e.g. "finger3.u"), or the joint index for c < nq.
    pub fn eta_name(&self, c: usize) -> Option<String> {
        let mut k = self.nq;
        for f in &self.fingers {
            for idx in f.mask.free_indices() {
                if k == c {
                    return Some(format!(
                        "{}.{}",
                        f.name,
                        crate::contact::ContactVariable::ALL[idx % ETA_DIM].name()
                    ));
                }
                k += 1;
            }
        }
        None
    }
}
