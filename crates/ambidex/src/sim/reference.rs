//! The controller's reference between planner samples: the planner (39) gives q_d(κ) and the
//! rate q̇_d(κ) of its Euler step at each period T; the controller runs faster.

use nalgebra::DVector;

/// How q_d is filled in between planner samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// The planner's own Euler segment, `q_d(t) = q_d(κ) + (t − κT) q̇_d(κ)`, `q̇_d(t) = q̇_d(κ)`:
    /// the plan exactly, but q̇_d steps at every sample (and so does `K_D Δẋ`).
    Segment,
    /// A cubic Hermite segment from q_d(κ−1) to q_d(κ) over [κT, (κ+1)T), with the sample
    /// velocities `½ (q̇_d(κ−2) + q̇_d(κ−1))` and `½ (q̇_d(κ−1) + q̇_d(κ))`: continuous q̇_d through
    /// the same samples, one planner period late (it needs the next sample's rate).
    #[default]
    Hermite,
}

/// The reference generator: the last planner samples and the segment they define. Allocates
/// nothing after [`ReferenceGenerator::new`].
#[derive(Debug, Clone)]
pub struct ReferenceGenerator {
    kind: Interpolation,
    period: f64,
    /// Start time of the active segment (s).
    t0: f64,
    /// q_d(κ−1), q_d(κ).
    q_prev: DVector<f64>,
    q_curr: DVector<f64>,
    /// q̇_d(κ−2), q̇_d(κ−1), q̇_d(κ).
    v_prev2: DVector<f64>,
    v_prev: DVector<f64>,
    v_curr: DVector<f64>,
}

impl ReferenceGenerator {
    /// A generator at rest at `q` (the reference before the first sample), planner period `T`.
    pub fn new(kind: Interpolation, period: f64, q: &DVector<f64>) -> Self {
        let n = q.len();
        Self {
            kind,
            period,
            t0: 0.0,
            q_prev: q.clone(),
            q_curr: q.clone(),
            v_prev2: DVector::zeros(n),
            v_prev: DVector::zeros(n),
            v_curr: DVector::zeros(n),
        }
    }

    /// A new planner sample at time `t`: `q` = q_d(κ) (the state the step started from) and
    /// `v` = q̇_d(κ) (its rate). The active segment starts at `t`.
    pub fn push(&mut self, t: f64, q: &DVector<f64>, v: &DVector<f64>) {
        std::mem::swap(&mut self.q_prev, &mut self.q_curr);
        self.q_curr.copy_from(q);
        std::mem::swap(&mut self.v_prev2, &mut self.v_prev);
        std::mem::swap(&mut self.v_prev, &mut self.v_curr);
        self.v_curr.copy_from(v);
        self.t0 = t;
    }

    /// q_d and q̇_d at time `t` (within the active segment) into `q`, `v`.
    pub fn sample(&self, t: f64, q: &mut DVector<f64>, v: &mut DVector<f64>) {
        let s = t - self.t0;
        match self.kind {
            Interpolation::Segment => {
                for j in 0..q.len() {
                    v[j] = self.v_curr[j];
                    q[j] = self.q_curr[j] + s * v[j];
                }
            }
            Interpolation::Hermite => {
                let h = self.period;
                let x = (s / h).clamp(0.0, 1.0);
                let (x2, x3) = (x * x, x * x * x);
                let (h00, h10, h01, h11) = (
                    2.0 * x3 - 3.0 * x2 + 1.0,
                    x3 - 2.0 * x2 + x,
                    -2.0 * x3 + 3.0 * x2,
                    x3 - x2,
                );
                let (d00, d10, d01, d11) = (
                    6.0 * x2 - 6.0 * x,
                    3.0 * x2 - 4.0 * x + 1.0,
                    -6.0 * x2 + 6.0 * x,
                    3.0 * x2 - 2.0 * x,
                );
                for j in 0..q.len() {
                    let m0 = 0.5 * (self.v_prev2[j] + self.v_prev[j]);
                    let m1 = 0.5 * (self.v_prev[j] + self.v_curr[j]);
                    let (p0, p1) = (self.q_prev[j], self.q_curr[j]);
                    q[j] = h00 * p0 + h10 * h * m0 + h01 * p1 + h11 * h * m1;
                    v[j] = (d00 * p0 + d01 * p1) / h + d10 * m0 + d11 * m1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_passes_through_the_samples_with_continuous_velocity() {
        // Samples of q = t² at T = 0.1: the segment [κT, (κ+1)T) runs from q(κ−1) to q(κ).
        let t_s = 0.1;
        let q_at = |k: f64| DVector::from_element(1, (k * t_s).powi(2));
        let rate = |k: f64| {
            DVector::from_element(1, ((k + 1.0) * t_s).powi(2) / t_s - (k * t_s).powi(2) / t_s)
        };
        let mut g = ReferenceGenerator::new(Interpolation::Hermite, t_s, &q_at(0.0));
        let (mut q, mut v) = (DVector::zeros(1), DVector::zeros(1));
        let mut last_v: Option<f64> = None;
        for k in 0..5 {
            g.push(k as f64 * t_s, &q_at(k as f64), &rate(k as f64));
            g.sample(k as f64 * t_s, &mut q, &mut v);
            let expected = q_at((k as f64 - 1.0).max(0.0))[0];
            assert!(
                (q[0] - expected).abs() < 1e-15,
                "k {k}: {} vs {expected}",
                q[0]
            );
            if let Some(lv) = last_v {
                assert!((v[0] - lv).abs() < 1e-12, "velocity jumps at sample {k}");
            }
            g.sample((k as f64 + 1.0) * t_s, &mut q, &mut v);
            assert!((q[0] - q_at(k as f64)[0]).abs() < 1e-15);
            last_v = Some(v[0]);
        }
        let mut s = ReferenceGenerator::new(Interpolation::Segment, t_s, &q_at(0.0));
        s.push(0.0, &q_at(1.0), &rate(1.0));
        s.sample(0.05, &mut q, &mut v);
        assert!((q[0] - (0.01 + 0.05 * 0.3)).abs() < 1e-15 && (v[0] - 0.3).abs() < 1e-15);
    }
}
