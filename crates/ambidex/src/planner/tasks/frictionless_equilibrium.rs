use nalgebra::{DMatrix, Vector3};

use super::{SecondaryTask, TaskContext};

/// Unit frictionless equilibrium (68)-(70): the force residual ε_f = ½fᵀf with f = Σ n̂°_i and
/// the moment residual ε_m = ½mᵀm with m = Σ c°_i × n̂°_i (object frame). Both vanish at a
/// force-closure placement of the contacts. They depend on the chart coordinates ξ only:
/// J_ε = fᵀ ∂f/∂ξ ∂ξ/∂q̃ (69) and mᵀ ∂m/∂ξ ∂ξ/∂q̃ (70).
#[derive(Debug, Clone)]
pub struct FrictionlessEquilibrium {
    /// Include ε_f as a task row.
    pub force: bool,
    /// Include ε_m as a task row.
    pub moment: bool,
    desired: Vec<f64>,
    gain: Vec<f64>,
}

impl FrictionlessEquilibrium {
    /// The task with the chosen residuals and scalar gain k_t.
    pub fn new(force: bool, moment: bool, gain: f64) -> Self {
        let dim = usize::from(force) + usize::from(moment);
        Self {
            force,
            moment,
            desired: vec![0.0; dim],
            gain: vec![gain; dim],
        }
    }

    /// (f, m) of (68).
    fn resultants(ctx: &TaskContext) -> (Vector3<f64>, Vector3<f64>) {
        let mut f = Vector3::zeros();
        let mut m = Vector3::zeros();
        for fk in &ctx.kinematics.fingers {
            let cp = &fk.chart_point;
            f += cp.normal;
            m += cp.position.cross(&cp.normal);
        }
        (f, m)
    }
}

impl SecondaryTask for FrictionlessEquilibrium {
    fn name(&self) -> &str {
        "frictionless equilibrium"
    }

    fn dim(&self) -> usize {
        self.desired.len()
    }

    fn evaluate(&self, ctx: &TaskContext, sigma: &mut [f64], jacobian: &mut DMatrix<f64>) {
        let (f, m) = Self::resultants(ctx);
        let mut row = 0;
        for (on, resultant, is_moment) in [(self.force, f, false), (self.moment, m, true)] {
            if !on {
                continue;
            }
            sigma[row] = 0.5 * resultant.norm_squared();
            for i in 0..ctx.grasp.fingers.len() {
                let cp = &ctx.kinematics.fingers[i].chart_point;
                // Only the chart coordinates ξ = (u, v) move n̂° and c°.
                for (var, col) in ctx.grasp.free_columns(i).filter(|(var, _)| *var < 2) {
                    let dn = cp.normal_jacobian.column(var).into_owned();
                    let d = if is_moment {
                        cp.tangents.column(var).cross(&cp.normal) + cp.position.cross(&dn)
                    } else {
                        dn
                    };
                    jacobian[(row, col)] = resultant.dot(&d);
                }
            }
            row += 1;
        }
    }

    fn desired(&self) -> &[f64] {
        &self.desired
    }

    fn gain(&self) -> &[f64] {
        &self.gain
    }

    fn channels(&self) -> Vec<String> {
        vec!["eps_f".into(), "eps_m".into()]
    }

    fn record(&self, ctx: &TaskContext, out: &mut [f64]) {
        let (f, m) = Self::resultants(ctx);
        out[0] = 0.5 * f.norm_squared();
        out[1] = 0.5 * m.norm_squared();
    }
}
