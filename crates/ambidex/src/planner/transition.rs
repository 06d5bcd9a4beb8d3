//! Smooth task transitions (38): each secondary task's gain ρ_h rises as `1 − e^{−μ(t−τ)}`
//! after its insertion at τ and falls as `e^{−μ(t−τ')}` after its removal at τ', so q̃̇_d stays
//! continuous when the stack changes.

/// The stack status of one secondary task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskStatus {
    /// Whether the task is in the stack.
    pub in_stack: bool,
    /// Its transition gain ρ_h ∈ [0, 1] of (38).
    pub rho: f64,
}

impl TaskStatus {
    /// A task in the stack from t = 0, its gain starting at 0 as (38) with τ = 0 gives.
    pub fn inserted_at_start() -> Self {
        Self {
            in_stack: true,
            rho: 0.0,
        }
    }

    /// Advances ρ_h by one period `dt` with rate μ (1/s): exactly the exponentials of (38),
    /// continued from the current value (so a removal before the rise has finished does not
    /// jump: ρ ← ρ e^{−μ dt} out of the stack, 1 − (1 − ρ) e^{−μ dt} in it). μ = 0 switches
    /// instantly (ρ = 1 in the stack, 0 out of it).
    pub fn advance(&mut self, mu: f64, dt: f64) {
        if mu <= 0.0 {
            self.rho = if self.in_stack { 1.0 } else { 0.0 };
            return;
        }
        let decay = (-mu * dt).exp();
        self.rho = if self.in_stack {
            1.0 - (1.0 - self.rho) * decay
        } else {
            self.rho * decay
        };
    }

    /// Whether the task contributes to (39) at all.
    pub fn active(&self) -> bool {
        self.in_stack || self.rho > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_follow_the_exponentials_of_eq_38() {
        let mu = 20.0;
        let dt = 1e-3;
        let mut s = TaskStatus::inserted_at_start();
        for _ in 0..100 {
            s.advance(mu, dt);
        }
        assert!((s.rho - (1.0 - (-mu * 0.1f64).exp())).abs() < 1e-12);
        s.in_stack = false;
        let rho0 = s.rho;
        for _ in 0..50 {
            s.advance(mu, dt);
        }
        assert!((s.rho - rho0 * (-mu * 0.05f64).exp()).abs() < 1e-12);
        let mut instant = TaskStatus::inserted_at_start();
        instant.advance(0.0, dt);
        assert_eq!(instant.rho, 1.0);
    }
}
