use serde::{Deserialize, Serialize};

/// Number of contact variables of a point contact: η_i = [u, v, θ₁, θ₂, θ₃] (Section II-B).
pub const ETA_DIM: usize = 5;

/// One of the contact variables η_i = [ξ_i; θ_i] of (23).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactVariable {
    /// ξ₁ = u, the first chart coordinate: sliding along c_u.
    U,
    /// ξ₂ = v, the second chart coordinate: sliding along c_v.
    V,
    /// θ₁, the first XYZ Euler angle of the ball-and-socket pair R^{f}_{c}(θ).
    Theta1,
    /// θ₂, the second XYZ Euler angle.
    Theta2,
    /// θ₃, the third XYZ Euler angle (the twist about the normal).
    Theta3,
}

impl ContactVariable {
    /// All five, in η order.
    pub const ALL: [ContactVariable; ETA_DIM] = [
        ContactVariable::U,
        ContactVariable::V,
        ContactVariable::Theta1,
        ContactVariable::Theta2,
        ContactVariable::Theta3,
    ];

    /// u, the first chart coordinate (a serde default).
    pub fn first() -> Self {
        ContactVariable::U
    }

    /// Index in η_i.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            ContactVariable::U => "u",
            ContactVariable::V => "v",
            ContactVariable::Theta1 => "theta1",
            ContactVariable::Theta2 => "theta2",
            ContactVariable::Theta3 => "theta3",
        }
    }
}

/// Which contact variables of a finger are free (move with the grasp) and which are held
/// constant: "depending on the considered contact type, some of the parameters ξ_i and θ_i are
/// constant" (Section II-B). A planar sliding tip frees one chart coordinate and one angle; a
/// tip that must not slide frees only the angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContactMask {
    free: [bool; ETA_DIM],
}

impl ContactMask {
    /// A mask freeing exactly `vars`.
    pub fn new(vars: &[ContactVariable]) -> Self {
        let mut free = [false; ETA_DIM];
        for v in vars {
            free[v.index()] = true;
        }
        Self { free }
    }

    /// Whether `v` is free.
    pub fn is_free(&self, v: ContactVariable) -> bool {
        self.free[v.index()]
    }

    /// Number of free variables n_{c_i} ≤ 5.
    pub fn count(&self) -> usize {
        self.free.iter().filter(|f| **f).count()
    }

    /// The free variables' indices in η_i, in order.
    pub fn free_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..ETA_DIM).filter(|&k| self.free[k])
    }

    /// Whether a chart coordinate is free (the tip may slide).
    pub fn slides(&self) -> bool {
        self.free[0] || self.free[1]
    }
}
