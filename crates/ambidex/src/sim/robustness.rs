//! Faults in closed loop: the case study re-run with the simulated world, or the sensors the
//! controller reads, differing from the model the planner and the controller use.

use super::closed_loop::{
    run_with, ClosedLoopOptions, EncoderFault, LoopParts, SensorFault, TimingFault,
};
use crate::scenario::Scenario;

/// One injected fault and its size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// No fault: the reference run.
    Nominal,
    /// White Gaussian noise on every measured normal force (standard deviation, N).
    ForceNoise(f64),
    /// A bias on every measured normal force (N).
    ForceBias(f64),
    /// The true link masses and inertias are this many times the model's.
    MassScale(f64),
    /// The true pad stiffnesses are this many times the model's.
    StiffnessScale(f64),
    /// The true friction coefficient.
    Friction(f64),
    /// White Gaussian noise on every joint encoder: position (rad) and velocity (rad/s)
    /// standard deviations.
    EncoderNoise(f64, f64),
    /// Every torque applied this many control periods late.
    ControlDelay(usize),
    /// Each control sample lost with this probability (the actuators hold the last torque).
    DroppedSamples(f64),
}

impl Fault {
    /// The fault's name for tables.
    pub fn name(&self) -> &'static str {
        match self {
            Fault::Nominal => "nominal",
            Fault::ForceNoise(_) => "force-sensor noise",
            Fault::ForceBias(_) => "force-sensor bias",
            Fault::MassScale(_) => "link mass mismatch",
            Fault::StiffnessScale(_) => "pad stiffness mismatch",
            Fault::Friction(_) => "friction coefficient",
            Fault::EncoderNoise(..) => "joint-encoder noise",
            Fault::ControlDelay(_) => "late control samples",
            Fault::DroppedSamples(_) => "dropped control samples",
        }
    }

    /// The fault's size, with its unit.
    pub fn size(&self) -> String {
        match self {
            Fault::Nominal => "-".into(),
            Fault::ForceNoise(s) => format!("σ = {s} N"),
            Fault::ForceBias(b) => format!("{b:+} N"),
            Fault::MassScale(k) | Fault::StiffnessScale(k) => {
                format!("{:+.0} %", 100.0 * (k - 1.0))
            }
            Fault::Friction(mu) => format!("μ = {mu}"),
            Fault::EncoderNoise(q, v) => format!("σ_q = {q} rad, σ_v = {v} rad/s"),
            Fault::ControlDelay(d) => format!("{d} period(s) late"),
            Fault::DroppedSamples(p) => format!("{:.0} % lost", 100.0 * p),
        }
    }
}

/// The faults of the robustness table: force-sensor noise and bias, mass (±20 %), stiffness
/// (±30 %) and friction mismatch, joint-encoder noise (from a 14-bit encoder's 0.02° up to an
/// AX-12's 0.29° resolution), late and dropped control samples.
pub fn standard_faults() -> Vec<Fault> {
    vec![
        Fault::Nominal,
        Fault::ForceNoise(0.01),
        Fault::ForceNoise(0.05),
        Fault::ForceBias(0.02),
        Fault::ForceBias(-0.05),
        Fault::MassScale(0.8),
        Fault::MassScale(1.2),
        Fault::StiffnessScale(0.7),
        Fault::StiffnessScale(1.3),
        Fault::Friction(0.4),
        Fault::Friction(1.2),
        Fault::EncoderNoise(0.0001, 0.01),
        Fault::EncoderNoise(0.001, 0.05),
        Fault::EncoderNoise(0.005, 0.2),
        Fault::ControlDelay(1),
        Fault::ControlDelay(5),
        Fault::DroppedSamples(0.05),
        Fault::DroppedSamples(0.3),
    ]
}

/// What a faulty run gave.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultOutcome {
    /// The fault.
    pub fault: Fault,
    /// Whether every contact held for the whole task.
    pub contacts_held: bool,
    /// Per finger, the final |f_d − f_n| over |f_d| at the end (over the force it let go from,
    /// for a finger that lets go in a passing).
    pub final_force_errors: Vec<f64>,
    /// The final object position (m) and orientation (rad) error.
    pub final_object_error: (f64, f64),
    /// The largest applied |τ| (N m).
    pub worst_torque: f64,
    /// Why the run stopped, if it did.
    pub failure: Option<String>,
}

/// Runs the scenario's closed loop with `fault` (noise seeded with `seed`).
pub fn run_fault(scenario: &Scenario, fault: Fault, seed: u64) -> FaultOutcome {
    let failed = |message: String| FaultOutcome {
        fault,
        contacts_held: false,
        final_force_errors: Vec::new(),
        final_object_error: (f64::NAN, f64::NAN),
        worst_torque: f64::NAN,
        failure: Some(message),
    };
    // The true world: the scenario with the fault applied; the planner and controller keep
    // the nominal model.
    let mut truth = scenario.clone();
    match fault {
        Fault::MassScale(k) => {
            for j in &mut truth.model.joints {
                j.inertia.mass *= k;
                j.inertia.rotational *= k;
            }
        }
        Fault::StiffnessScale(k) => {
            for f in &mut truth.grasp.fingers {
                f.pad.stiffness *= k;
            }
        }
        Fault::Friction(mu) => truth.file.object.friction = mu,
        _ => {}
    }
    let options = ClosedLoopOptions {
        sensor_fault: match fault {
            Fault::ForceNoise(noise) => Some(SensorFault { bias: 0.0, noise }),
            Fault::ForceBias(bias) => Some(SensorFault { bias, noise: 0.0 }),
            _ => None,
        },
        encoder_fault: match fault {
            Fault::EncoderNoise(position_noise, velocity_noise) => Some(EncoderFault {
                position_noise,
                velocity_noise,
            }),
            _ => None,
        },
        timing_fault: match fault {
            Fault::ControlDelay(delay) => Some(TimingFault {
                delay,
                drop_probability: 0.0,
            }),
            Fault::DroppedSamples(drop_probability) => Some(TimingFault {
                delay: 0,
                drop_probability,
            }),
            _ => None,
        },
        fault_seed: seed,
        ..ClosedLoopOptions::default()
    };
    let parts = match (
        scenario.planner(),
        scenario.controller(),
        truth.world(),
        scenario.simulation_settings(),
    ) {
        (Ok(planner), Ok(controller), Ok(world), Ok(settings)) => LoopParts {
            planner,
            controller,
            world,
            settings,
        },
        (Err(e), ..) | (_, Err(e), ..) | (_, _, Err(e), _) | (.., Err(e)) => {
            return failed(e.to_string())
        }
    };
    match run_with(scenario, parts, &options) {
        Err(e) => failed(e.to_string()),
        Ok(r) => FaultOutcome {
            fault,
            contacts_held: r.contact_breaks.is_empty(),
            final_force_errors: r
                .final_force_errors
                .iter()
                .zip(&scenario.pad_references)
                .map(|(e, r)| e.abs() / r.reference_force())
                .collect(),
            final_object_error: r.final_object_error,
            worst_torque: r.max_abs_tau.iter().copied().fold(0.0, f64::max),
            failure: None,
        },
    }
}
