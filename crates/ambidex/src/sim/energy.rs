//! The mechanical energy of the simulated world, for conservation checks.

use super::state::SimState;
use super::{SimData, SimError, World};
use crate::dynamics::crba;

/// The parts of the world's mechanical energy (J). Without control, pad damping and friction
/// their sum is conserved: the pad force is the gradient of `½ k Δl²`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energy {
    /// `½ q̇ᵀ M(q) q̇`.
    pub robot_kinetic: f64,
    /// `−Σ_k m_k gᵀ c_k` over the robot's bodies.
    pub robot_potential: f64,
    /// `½ m |ȯ_o|² + ½ ω_oᵀ I_w ω_o`.
    pub object_kinetic: f64,
    /// `−m gᵀ o_o`.
    pub object_potential: f64,
    /// `Σ_i ½ k_i Δl_i²` over the touching pads.
    pub pad_elastic: f64,
    /// `Σ_i ½ k_t |s_i|²` over the friction springs.
    pub friction_elastic: f64,
}

impl Energy {
    /// The total (J).
    pub fn total(&self) -> f64 {
        self.robot_kinetic
            + self.robot_potential
            + self.object_kinetic
            + self.object_potential
            + self.pad_elastic
            + self.friction_elastic
    }

    /// The kinetic part (J).
    pub fn kinetic(&self) -> f64 {
        self.robot_kinetic + self.object_kinetic
    }
}

/// The energy of `state`, whose contact stage `data.contacts` holds (as after [`super::step`]
/// or [`super::forward`]). Overwrites the mass matrix in `data.dynamics`.
pub fn energy(world: &World, data: &mut SimData, state: &SimState) -> Result<Energy, SimError> {
    crba(&world.model, &mut data.dynamics, &state.q)
        .map_err(|source| SimError::Dynamics { t: state.t, source })?;
    let m = &data.dynamics.mass_matrix;
    let robot_kinetic = 0.5 * state.v.dot(&(m * &state.v));
    let robot_potential: f64 = data
        .dynamics
        .body_inertias
        .iter()
        .map(|b| -world.gravity.dot(&b.first_moment))
        .sum();
    let pose = state.object_pose();
    let inertia = world.object.world_inertia(pose.rotation.matrix());
    let w = state.object_angular_velocity;
    let object_kinetic = 0.5 * world.object.mass * state.object_velocity.norm_squared()
        + 0.5 * w.dot(&(inertia * w));
    let object_potential = -world.object.mass * world.gravity.dot(&state.object_position);
    let mut pad_elastic = 0.0;
    let mut friction_elastic = 0.0;
    for (c, s) in world.contacts.iter().zip(&data.contacts) {
        if s.in_contact {
            pad_elastic += 0.5 * c.pad.stiffness * s.compression * s.compression;
            friction_elastic += 0.5 * c.friction.stiffness * s.stretch.norm_squared();
        }
    }
    Ok(Energy {
        robot_kinetic,
        robot_potential,
        object_kinetic,
        object_potential,
        pad_elastic,
        friction_elastic,
    })
}
