//! [`SimulationSettings`]: the timing of a simulated run.

/// The integration step, the control period and how often to record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationSettings {
    /// Runge-Kutta 4 step h (s).
    pub step: f64,
    /// Control period (s), a whole number of steps; torques are held over it.
    pub control_period: f64,
    /// Record every this many control periods.
    pub record_every: usize,
}

impl SimulationSettings {
    /// The paper's set-up: RK4 at 0.2 ms (Section IV-D), control at every step, record every
    /// step.
    pub const PAPER: Self = Self {
        step: 2e-4,
        control_period: 2e-4,
        record_every: 1,
    };

    /// Integration steps per control period.
    pub fn steps_per_control(&self) -> usize {
        (self.control_period / self.step).round().max(1.0) as usize
    }
}

/// How many `base` periods make one `period`, when `period` is a whole multiple (≥ 1) of
/// `base` to a relative 1e-6 (a sum of periods read from a file is not exact); `None` otherwise.
pub fn whole_multiple(period: f64, base: f64) -> Option<usize> {
    let ratio = period / base;
    (ratio.is_finite() && ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() <= 1e-6 * ratio)
        .then(|| ratio.round() as usize)
}
