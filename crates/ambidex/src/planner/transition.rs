//! Smooth task transitions (38): each secondary task's gain ρ_h rises as `1 − e^{−μ(t−τ)}`
//! after its insertion at τ and falls as `e^{−μ(t−τ')}` after its removal at τ', so q̃̇_d stays
//! continuous when the stack changes. Beyond the paper, a critically damped profile also keeps
//! ρ̇_h, and so q̃̈_d, continuous.

/// The shape of the transition gains ρ_h.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TransitionProfile {
    /// The paper's (38): first order, `ρ̇ = μ (target − ρ)`. ρ is continuous but ρ̇ steps to μ
    /// at a stack change, so the planned accelerations step too.
    #[default]
    Exponential,
    /// Critically damped second order, `ρ̈ = μ² (target − ρ) − 2 μ ρ̇`: from rest
    /// `ρ = 1 − (1 + μ t) e^{−μ t}` (insertion) or `(1 + μ t) e^{−μ t}` (removal). ρ and ρ̇ are
    /// continuous, ρ never leaves [0, 1], and the rise is slower: 90 % at 3.9/μ instead of
    /// (38)'s 2.3/μ.
    CriticallyDamped,
}

/// The stack status of one secondary task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskStatus {
    /// Whether the task is in the stack.
    pub in_stack: bool,
    /// Its transition gain ρ_h ∈ [0, 1] of (38).
    pub rho: f64,
    /// dρ_h/dt (1/s), kept by the [`TransitionProfile::CriticallyDamped`] profile (0 for the
    /// paper's).
    pub rho_rate: f64,
}

impl TaskStatus {
    /// A task in the stack from t = 0, its gain starting at 0 as (38) with τ = 0 gives.
    pub fn inserted_at_start() -> Self {
        Self {
            in_stack: true,
            rho: 0.0,
            rho_rate: 0.0,
        }
    }

    /// Advances ρ_h by one period `dt` with rate μ (1/s) along `profile`, exactly (the
    /// closed-form solution over the period), continued from the current state: a removal
    /// before the rise has finished does not jump. For (38): ρ ← ρ e^{−μ dt} out of the stack,
    /// 1 − (1 − ρ) e^{−μ dt} in it. μ = 0 switches instantly (ρ = 1 in the stack, 0 out).
    pub fn advance(&mut self, mu: f64, profile: TransitionProfile, dt: f64) {
        let target = if self.in_stack { 1.0 } else { 0.0 };
        if mu <= 0.0 {
            (self.rho, self.rho_rate) = (target, 0.0);
            return;
        }
        let decay = (-mu * dt).exp();
        let e = self.rho - target;
        match profile {
            TransitionProfile::Exponential => self.rho = target + e * decay,
            TransitionProfile::CriticallyDamped => {
                // e(t) = (e₀ + (ė₀ + μ e₀) t) e^{−μt}, ė(t) = (ė₀ − μ (ė₀ + μ e₀) t) e^{−μt}.
                let k = self.rho_rate + mu * e;
                self.rho = target + (e + k * dt) * decay;
                self.rho_rate = (self.rho_rate - mu * k * dt) * decay;
            }
        }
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
            s.advance(mu, TransitionProfile::Exponential, dt);
        }
        assert!((s.rho - (1.0 - (-mu * 0.1f64).exp())).abs() < 1e-12);
        s.in_stack = false;
        let rho0 = s.rho;
        for _ in 0..50 {
            s.advance(mu, TransitionProfile::Exponential, dt);
        }
        assert!((s.rho - rho0 * (-mu * 0.05f64).exp()).abs() < 1e-12);
        for profile in [
            TransitionProfile::Exponential,
            TransitionProfile::CriticallyDamped,
        ] {
            let mut instant = TaskStatus::inserted_at_start();
            instant.advance(0.0, profile, dt);
            assert_eq!((instant.rho, instant.rho_rate), (1.0, 0.0));
        }
    }

    #[test]
    fn the_critically_damped_gains_follow_their_closed_form_with_continuous_rate() {
        let (mu, dt) = (20.0, 1e-3);
        let cd = TransitionProfile::CriticallyDamped;
        let mut s = TaskStatus::inserted_at_start();
        let mut rates = vec![0.0];
        for k in 1..=60 {
            s.advance(mu, cd, dt);
            let t = k as f64 * dt;
            let rho = 1.0 - (1.0 + mu * t) * (-mu * t).exp();
            let rate = mu * mu * t * (-mu * t).exp();
            assert!((s.rho - rho).abs() < 1e-12 && (s.rho_rate - rate).abs() < 1e-9);
            rates.push(s.rho_rate);
        }
        // Removed mid-rise: ρ and ρ̇ carry on (no step), ρ̇ turns negative smoothly and ρ
        // never leaves [0, 1]; the paper's profile steps ρ̇ at once.
        s.in_stack = false;
        for _ in 0..400 {
            let before = s;
            s.advance(mu, cd, dt);
            rates.push(s.rho_rate);
            assert!((0.0..=1.0).contains(&s.rho), "{s:?}");
            assert!(
                (s.rho_rate - before.rho_rate).abs() < 2.0 * mu * mu * dt,
                "{s:?}"
            );
        }
        assert!(rates.iter().any(|r| *r > 2.0) && rates.iter().any(|r| *r < -2.0));
        assert!(s.rho < 1e-2, "{s:?}");
        let mut first = TaskStatus::inserted_at_start();
        first.advance(mu, TransitionProfile::Exponential, dt);
        assert!(first.rho / dt > 0.9 * mu, "(38) starts at slope μ");
    }
}
