use nalgebra::DMatrix;

use super::{thresholded_distance, SecondaryTask, TaskContext};
use crate::contact::ContactVariable;

/// Grasp quality by symmetric placement (71): for each sliding finger i,
/// σ_{s_i} = |ξ_{d_i} − ξ_i| above the threshold ξ̄_i (else 0), desired 0; ξ_i is the finger's
/// first chart coordinate u (the paper's), or v ([`Self::on`]).
#[derive(Debug, Clone)]
pub struct SymmetricPlacement {
    /// The fingers (grasp indices).
    pub fingers: Vec<usize>,
    /// The chart coordinate placed: u or v.
    pub coordinate: ContactVariable,
    /// ξ_{d_i} (m).
    pub targets: Vec<f64>,
    /// ξ̄_i (m).
    pub thresholds: Vec<f64>,
    desired: Vec<f64>,
    gain: Vec<f64>,
}

impl SymmetricPlacement {
    /// The task for `fingers` with targets, thresholds and scalar gain (K_t = gain · I).
    pub fn new(fingers: Vec<usize>, targets: Vec<f64>, thresholds: Vec<f64>, gain: f64) -> Self {
        let n = fingers.len();
        Self {
            fingers,
            coordinate: ContactVariable::U,
            targets,
            thresholds,
            desired: vec![0.0; n],
            gain: vec![gain; n],
        }
    }
}

impl SymmetricPlacement {
    /// The same task on chart coordinate `coordinate` (u or v; the fingers must have it free).
    pub fn on(mut self, coordinate: ContactVariable) -> Self {
        self.coordinate = coordinate;
        self
    }
}

impl SecondaryTask for SymmetricPlacement {
    fn name(&self) -> &str {
        "symmetric placement"
    }

    fn dim(&self) -> usize {
        self.fingers.len()
    }

    fn evaluate(&self, ctx: &TaskContext, sigma: &mut [f64], jacobian: &mut DMatrix<f64>) {
        for (row, &i) in self.fingers.iter().enumerate() {
            let k = self.coordinate.index();
            let d = self.targets[row] - ctx.state.eta[i][k];
            let (value, slope) = thresholded_distance(d, self.thresholds[row]);
            sigma[row] = value;
            // ξ_i is a column of q̃ only if it is free (checked when the task is built).
            let finger = &ctx.grasp.fingers[i];
            if let Some(pos) = finger.mask.free_indices().position(|free| free == k) {
                jacobian[(row, ctx.grasp.eta_offset(i) + pos)] = slope;
            }
        }
    }

    fn desired(&self) -> &[f64] {
        &self.desired
    }

    fn gain(&self) -> &[f64] {
        &self.gain
    }

    /// `sigma_s<i>` per finger i (the paper's, on u); `sigma_s<i>_v` on v.
    fn channels(&self) -> Vec<String> {
        let suffix = match self.coordinate {
            ContactVariable::U => "",
            _ => "_v",
        };
        self.fingers
            .iter()
            .map(|i| format!("sigma_s{}{suffix}", i + 1))
            .collect()
    }

    fn record(&self, ctx: &TaskContext, out: &mut [f64]) {
        let k = self.coordinate.index();
        for (row, &i) in self.fingers.iter().enumerate() {
            out[row] = (self.targets[row] - ctx.state.eta[i][k]).abs();
        }
    }
}
