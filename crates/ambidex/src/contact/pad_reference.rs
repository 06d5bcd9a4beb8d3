//! The pad's reference over time: the desired normal force f_d(t) and, once a finger lets go,
//! the stand-off s(t) of its tip from the surface. The paper holds f_d constant and sets the
//! pad compression of the main task (26) to Δl_d = f_d / k; a hand-to-hand passing changes
//! f_d (the taking fingers load, the releasing ones unload) and then backs the released tips
//! off: Δl_d(t) = |f_d(t)| / k − s(t), negative once the pad no longer touches.

use super::ElasticPad;

/// A value that moves between knots `(t_k, x_k)` along quintic smoothsteps (zero velocity and
/// acceleration at every knot), constant before the first and after the last knot.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// The value before the first knot.
    start: f64,
    /// The knots, times strictly increasing.
    knots: Vec<(f64, f64)>,
}

impl Schedule {
    /// A constant value.
    pub fn constant(value: f64) -> Self {
        Self {
            start: value,
            knots: Vec::new(),
        }
    }

    /// `start` until the first knot, then through the knots. The caller checks that the times
    /// increase strictly and that the first knot's value is `start` (the scenario does).
    pub fn new(start: f64, knots: Vec<(f64, f64)>) -> Self {
        Self { start, knots }
    }

    /// The value and its rate at `t`.
    pub fn sample(&self, t: f64) -> (f64, f64) {
        let mut previous = (f64::NEG_INFINITY, self.start);
        for &(tk, xk) in &self.knots {
            if t < tk {
                let (t0, x0) = previous;
                if !t0.is_finite() {
                    return (x0, 0.0);
                }
                let span = tk - t0;
                let s = (t - t0) / span;
                // 10s³ − 15s⁴ + 6s⁵ and its derivative 30s²(1 − s)².
                let blend = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
                let rate = 30.0 * s * s * (1.0 - s) * (1.0 - s) / span;
                return (x0 + (xk - x0) * blend, (xk - x0) * rate);
            }
            previous = (tk, xk);
        }
        (previous.1, 0.0)
    }

    /// The last value.
    pub fn final_value(&self) -> f64 {
        self.knots.last().map_or(self.start, |k| k.1)
    }

    /// The time of the first knot (when the value starts to move), if any.
    pub fn first_time(&self) -> Option<f64> {
        self.knots.first().map(|k| k.0)
    }

    /// The time of the last knot whose value is not zero, if any.
    fn last_nonzero_time(&self) -> Option<f64> {
        self.knots.iter().rev().find(|k| k.1 != 0.0).map(|k| k.0)
    }

    /// The time of the last knot, if any.
    pub fn last_time(&self) -> Option<f64> {
        self.knots.last().map(|k| k.0)
    }
}

/// One finger's pad reference: f_d(t) with the paper's sign, and the stand-off s(t) ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct PadReference {
    /// f_d(t) (N), the paper's sign convention.
    pub force: Schedule,
    /// s(t) (m): how far the tip backs off beyond the unloaded pad.
    pub standoff: Schedule,
    /// The pad the force compresses.
    pub pad: ElasticPad,
}

impl PadReference {
    /// The paper's constant reference f_d.
    pub fn constant(pad: ElasticPad, force: f64) -> Self {
        Self {
            force: Schedule::constant(force),
            standoff: Schedule::constant(0.0),
            pad,
        }
    }

    /// |f_d(t)| (N), the magnitude the force loop of (40) regulates.
    pub fn force_magnitude(&self, t: f64) -> f64 {
        self.force.sample(t).0.abs()
    }

    /// Δl_d(t) = |f_d(t)| / k − s(t) and its rate (m, m/s): the pad length the main task (26)
    /// keeps between the tip and the surface is l − Δl_d.
    pub fn compression(&self, t: f64) -> (f64, f64) {
        let (f, f_rate) = self.force.sample(t);
        let (s, s_rate) = self.standoff.sample(t);
        let k = self.pad.stiffness;
        (
            self.pad.compression_for(f) - s,
            f.signum() * f_rate / k - s_rate,
        )
    }

    /// The time the finger is detached, if it is: the end of a stand-off that leaves its pad off
    /// the object (its last knot, with a value > 0). From then on the finger no longer moves with
    /// the object: its extended finger holds the object pose it had (see
    /// [`crate::planner::Planner`]'s main task).
    pub fn detach_time(&self) -> Option<f64> {
        if self.standoff.final_value() > 0.0 {
            self.standoff.last_time()
        } else {
            None
        }
    }

    /// The time the finger starts to let go, if it does: the last knot with a nonzero force,
    /// after which the force falls to zero for good.
    pub fn release_time(&self) -> Option<f64> {
        if self.force.final_value() != 0.0 {
            return None;
        }
        self.force.last_nonzero_time()
    }

    /// Whether losing the contact at `t` is the planned release: the finger is letting go and
    /// its f_d(t) has fallen to at most `RELEASED_FRACTION` (10 %) of the force it let go from. A
    /// loss earlier in the unloading, with the pad still meant to press, is a contact break.
    pub fn released_at(&self, t: f64) -> bool {
        self.release_time().is_some_and(|release| {
            let from = self.force_magnitude(release);
            t >= release && self.force_magnitude(t) <= RELEASED_FRACTION * from
        })
    }

    /// The force a final force error is measured against (N): f_d at the end, or, for a finger
    /// that lets go (f_d ends at 0), the force it let go from.
    pub fn reference_force(&self) -> f64 {
        match self.release_time() {
            Some(release) => self.force_magnitude(release),
            None => self.force.final_value().abs(),
        }
    }

    /// When the reference starts to change (the first knot of either schedule), if it does.
    pub fn start_time(&self) -> Option<f64> {
        match (self.force.first_time(), self.standoff.first_time()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

/// The fraction of its force a releasing finger's f_d(t) has fallen to when losing the contact
/// counts as the release (the pad's last 10 % of load goes as the tip lifts off).
pub const RELEASED_FRACTION: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;

    fn pad() -> ElasticPad {
        ElasticPad {
            rest_length: 0.0245,
            stiffness: 1000.0,
            damping: 20.0,
        }
    }

    #[test]
    fn a_schedule_passes_its_knots_and_its_rate_is_the_derivative() {
        let s = Schedule::new(2.0, vec![(4.0, 2.0), (5.0, 0.5), (5.5, 1.0)]);
        for (t, x) in [(0.0, 2.0), (4.0, 2.0), (5.0, 0.5), (5.5, 1.0), (9.0, 1.0)] {
            let (v, r) = s.sample(t);
            assert!((v - x).abs() < 1e-15, "at {t}: {v} vs {x}");
            assert!(r.abs() < 1e-12, "at a knot the rate vanishes, at {t}: {r}");
        }
        let h = 1e-6;
        for k in 0..200 {
            let t = 3.9 + 1.7 * f64::from(k) / 200.0;
            let fd = (s.sample(t + h).0 - s.sample(t - h).0) / (2.0 * h);
            let (_, r) = s.sample(t);
            assert!(
                (fd - r).abs() < 1e-6 * (1.0 + r.abs()),
                "at {t}: {r} vs {fd}"
            );
        }
        assert_eq!(s.final_value(), 1.0);
        assert_eq!(s.first_time(), Some(4.0));
        assert_eq!(s.last_time(), Some(5.5));
    }

    #[test]
    fn the_compression_unloads_then_backs_off() {
        let r = PadReference {
            force: Schedule::new(-2.0, vec![(4.0, -2.0), (5.0, 0.0)]),
            standoff: Schedule::new(0.0, vec![(5.0, 0.0), (5.5, 0.015)]),
            pad: pad(),
        };
        assert!((r.compression(0.0).0 - 0.002).abs() < 1e-15);
        assert!((r.compression(5.0).0).abs() < 1e-15);
        assert!((r.compression(6.0).0 + 0.015).abs() < 1e-15);
        assert_eq!(r.release_time(), Some(4.0));
        assert_eq!(r.start_time(), Some(4.0));
        assert_eq!(r.reference_force(), 2.0);
        // A loss while f_d is still above 10 % of the 2 N it lets go from is not the release.
        assert!(!r.released_at(3.9) && !r.released_at(4.5) && !r.released_at(4.7));
        assert!(r.released_at(4.95) && r.released_at(5.0) && r.released_at(9.0));
        // The rate is the derivative of the compression, the force's sign included.
        let h = 1e-6;
        for t in [4.3, 4.7, 5.2, 5.4] {
            let fd = (r.compression(t + h).0 - r.compression(t - h).0) / (2.0 * h);
            assert!((fd - r.compression(t).1).abs() < 1e-8, "at {t}");
        }
        let held = PadReference::constant(pad(), 0.2);
        assert_eq!(held.release_time(), None);
        assert_eq!(held.start_time(), None);
        assert!(!held.released_at(5.0));
        // Loaded, then unloaded: the release starts at the last nonzero knot, and a loss at the
        // peak of the load is not it.
        let r = PadReference {
            force: Schedule::new(2.0, vec![(4.0, 2.0), (4.5, 3.0), (6.0, 0.0)]),
            standoff: Schedule::constant(0.0),
            pad: pad(),
        };
        assert_eq!(r.release_time(), Some(4.5));
        assert!(!r.released_at(4.6) && r.released_at(6.0));
        assert_eq!(r.reference_force(), 3.0);
        let loaded = PadReference {
            force: Schedule::new(0.2, vec![(4.0, 0.2), (4.5, 2.0)]),
            standoff: Schedule::constant(0.0),
            pad: pad(),
        };
        assert_eq!(loaded.reference_force(), 2.0);
        assert_eq!(held.compression(3.0), (0.0002, 0.0));
    }
}
