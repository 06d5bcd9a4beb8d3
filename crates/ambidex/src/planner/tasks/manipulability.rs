use nalgebra::{DMatrix, Matrix6};

use super::{thresholded_distance, SecondaryTask, TaskContext};
use crate::kinematics::frame_jacobian_derivative;
use crate::model::JointId;

/// Which manipulability index.
#[derive(Debug, Clone, PartialEq)]
pub enum ManipulabilityIndex {
    /// (72): w_i = sqrt(det(J_{F_i} J_{F_i}ᵀ)) of each finger (grasp indices), on the motion
    /// space's rows.
    Full(Vec<usize>),
    /// (73): w_i = ½ Σ_{j ∈ group_i} sin²(q_j), e.g. w₁ = ½(s₂² + s₃² + s₄² + s₅²).
    Simplified(Vec<Vec<JointId>>),
}

/// The manipulability task (74): σ_{w_i} = |w_{d_i} − w_i| above the threshold w̄_i (else 0),
/// desired 0, one row per index.
#[derive(Debug, Clone)]
pub struct Manipulability {
    /// The index and its groups.
    pub index: ManipulabilityIndex,
    /// w_{d_i}.
    pub targets: Vec<f64>,
    /// w̄_i.
    pub thresholds: Vec<f64>,
    desired: Vec<f64>,
    gain: Vec<f64>,
}

impl Manipulability {
    /// The task with targets, thresholds and scalar gain (K_t = gain · I).
    pub fn new(
        index: ManipulabilityIndex,
        targets: Vec<f64>,
        thresholds: Vec<f64>,
        gain: f64,
    ) -> Self {
        let n = targets.len();
        Self {
            index,
            targets,
            thresholds,
            desired: vec![0.0; n],
            gain: vec![gain; n],
        }
    }

    /// Number of indices.
    fn count(&self) -> usize {
        match &self.index {
            ManipulabilityIndex::Full(f) => f.len(),
            ManipulabilityIndex::Simplified(g) => g.len(),
        }
    }

    /// w_i, and if `gradient` is given, ∂w_i/∂q written into its row `row` (q columns).
    fn index_value(
        &self,
        ctx: &TaskContext,
        i: usize,
        gradient: Option<(&mut DMatrix<f64>, usize, f64)>,
    ) -> f64 {
        match &self.index {
            ManipulabilityIndex::Simplified(groups) => {
                // sin q_j and cos q_j as the forward kinematics found them.
                let sin_cos = &ctx.kinematics.kinematics.joint_sin_cos;
                let mut w = 0.0;
                let mut gradient = gradient;
                for j in &groups[i] {
                    let (s, c) = sin_cos[j.0];
                    w += 0.5 * s * s;
                    if let Some((jac, row, scale)) = gradient.as_mut() {
                        // ∂(½ sin² q)/∂q = sin q cos q.
                        jac[(*row, j.0)] += *scale * s * c;
                    }
                }
                w
            }
            ManipulabilityIndex::Full(fingers) => full_index(ctx, fingers[i], gradient),
        }
    }
}

/// (72) for one finger, and its gradient `∂w/∂q_k = w · Σ_j (A⁻¹ J)_j · (∂J/∂q_k)_j` with
/// A = J Jᵀ (from ∂ log det A = tr(A⁻¹ ∂A)). Rows outside the motion space are replaced by
/// identity rows of A so the determinant is that of the selected block.
fn full_index(
    ctx: &TaskContext,
    finger: usize,
    gradient: Option<(&mut DMatrix<f64>, usize, f64)>,
) -> f64 {
    let f = &ctx.grasp.fingers[finger];
    let jf = &ctx.kinematics.finger_jacobians[finger];
    let rows = ctx.grasp.motion_space.twist_rows();
    let selected = |r: usize| rows.contains(&r);
    let support = ctx.model.frame_support(f.tip_frame);
    let mut a = Matrix6::<f64>::identity();
    for r in 0..6 {
        for c in 0..6 {
            if selected(r) && selected(c) {
                a[(r, c)] = support.iter().map(|j| jf[(r, j.0)] * jf[(c, j.0)]).sum();
            }
        }
    }
    let det = a.determinant();
    let w = det.max(0.0).sqrt();
    if let Some((jac, row, scale)) = gradient {
        let Some(a_inv) = a.try_inverse() else {
            return w;
        };
        let data = &ctx.kinematics.kinematics;
        let p = data.frame_placements[f.tip_frame.0].translation.vector;
        for &k in support {
            let mut tr = 0.0;
            for &j in support {
                let d = frame_jacobian_derivative(ctx.model, data, &p, j, k);
                for r in rows {
                    let a_inv_j: f64 = rows.iter().map(|c| a_inv[(*r, *c)] * jf[(*c, j.0)]).sum();
                    tr += a_inv_j * d[*r];
                }
            }
            jac[(row, k.0)] += scale * w * tr;
        }
    }
    w
}

impl SecondaryTask for Manipulability {
    fn name(&self) -> &str {
        "manipulability"
    }

    fn dim(&self) -> usize {
        self.count()
    }

    fn evaluate(&self, ctx: &TaskContext, sigma: &mut [f64], jacobian: &mut DMatrix<f64>) {
        for (i, s) in sigma.iter_mut().enumerate().take(self.count()) {
            let w = self.index_value(ctx, i, None);
            let (value, slope) = thresholded_distance(self.targets[i] - w, self.thresholds[i]);
            *s = value;
            if slope != 0.0 {
                self.index_value(ctx, i, Some((jacobian, i, slope)));
            }
        }
    }

    fn desired(&self) -> &[f64] {
        &self.desired
    }

    fn gain(&self) -> &[f64] {
        &self.gain
    }

    fn channels(&self) -> Vec<String> {
        (1..=self.count()).map(|i| format!("w_{i}")).collect()
    }

    fn record(&self, ctx: &TaskContext, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.count()) {
            *o = self.index_value(ctx, i, None);
        }
    }
}
