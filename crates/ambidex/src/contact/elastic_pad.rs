use serde::{Deserialize, Serialize};

/// The elastic pad of a sharp fingertip, a spring-damper along the object normal, (8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ElasticPad {
    /// Rest length l_i (m): the distance from the finger frame origin o_f to the tip point
    /// o_k with the pad unloaded.
    pub rest_length: f64,
    /// Stiffness k_i (N/m).
    pub stiffness: f64,
    /// Damping (N s/m).
    pub damping: f64,
}

impl ElasticPad {
    /// The compression Δl_d = f_d / k_i that gives the normal force `force` at steady state
    /// (Section II-B, used in (26)). The sign of the paper's f_d only says which side of the
    /// object the finger pushes on: the compression takes |f_d|.
    pub fn compression_for(&self, force: f64) -> f64 {
        force.abs() / self.stiffness
    }

    /// The normal force of the pad, `k Δl + d Δl̇`, never pulling (Assumption 3, plus the
    /// damper of the simulator).
    pub fn normal_force(&self, compression: f64, compression_rate: f64) -> f64 {
        if compression <= 0.0 {
            return 0.0;
        }
        (self.stiffness * compression + self.damping * compression_rate).max(0.0)
    }
}
