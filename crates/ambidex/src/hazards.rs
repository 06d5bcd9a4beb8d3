//! The numerical hazards of the method and what a run does on each.
//!
//! Every hazard is detected where it arises and reported with its time and cause:
//! - a (near) singular J̃W⁻¹J̃ᵀ of the main task (26), e.g. a stretched finger — the planner;
//! - a secondary task with an error to correct whose Jacobian has no rank in the main task's
//!   null space — the planner;
//! - a planned joint outside its mechanical limits — the planner;
//! - a simulated joint pressed into its end stop — the simulator;
//! - a contact lost in the simulator;
//! - a sliding contact leaving its chart (a tip sliding off a face) — the planner.
//!
//! For each the scenario's `[hazards]` section says whether the run stops (a
//! [`HazardStop`] error naming the hazard, its time and the setting that stopped it) or continues
//! in the documented degraded mode, the occurrence logged ([`HazardLog`]):
//! - `singular_step = "continue"`: the rank-robust step (dependent rows dropped, or damped
//!   with `planner.damping`); the main task is met in the directions that remain;
//! - `task_rank = "continue"`: the task contributes nothing at that step (its rows are dropped)
//!   and stays in the stack;
//! - `joint_limit = "continue"`: the planned reference goes on (the controller tracks it as far
//!   as the simulator's end stops let the joint go; see [`crate::sim::EndStops`]);
//! - `contact_lost = "continue"`: the pad's force is zero until geometry makes the contact again;
//!   the controller keeps its force loop;
//! - `left_chart = "continue"` (default "stop", which ends the run when a contact is found off
//!   its chart): a chart coordinate the step would carry past the chart's edge is locked for that
//!   step — its column weighted out of (39), the step composed again — so the contact stays on
//!   the face while the main task holds; the tasks that push it out keep their error.
//!
//! A non-finite value anywhere always stops, with a clear error: the step before it was the last
//! valid state, and no degraded mode means anything.

use thiserror::Error;

/// What a run does on a hazard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnHazard {
    /// Stop with a [`HazardStop`].
    Stop,
    /// Log it and go on in the hazard's degraded mode.
    #[default]
    Continue,
}

/// The scenario's `[hazards]` section: one [`OnHazard`] per hazard that has a degraded mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HazardPolicy {
    /// A (near) singular main-task Jacobian.
    pub singular_step: OnHazard,
    /// A secondary task's Jacobian of zero rank.
    pub task_rank: OnHazard,
    /// A planned or simulated joint at its mechanical limit.
    pub joint_limit: OnHazard,
    /// A contact lost in the simulator.
    pub contact_lost: OnHazard,
    /// A sliding contact about to leave its chart (default: stop).
    pub left_chart: OnHazard,
}

impl Default for HazardPolicy {
    /// Every hazard continues, except a contact leaving its chart, which usually means a target
    /// off the face: it stops.
    fn default() -> Self {
        Self {
            singular_step: OnHazard::Continue,
            task_rank: OnHazard::Continue,
            joint_limit: OnHazard::Continue,
            contact_lost: OnHazard::Continue,
            left_chart: OnHazard::Stop,
        }
    }
}

/// One hazard, with its time and cause.
#[derive(Debug, Clone, PartialEq)]
pub enum Hazard {
    /// The main task's J̃ W⁻¹ J̃ᵀ was (near) singular: `ratio` is the smallest ratio of a row's
    /// part independent of the rows before it to its norm.
    SingularStep {
        /// When (s).
        t: f64,
        /// The conditioning indicator.
        ratio: f64,
        /// The smallest singular value of J̃ W^{-1/2} (0: a dependent row was dropped).
        sigma_min: f64,
    },
    /// A secondary task with an error to correct had a Jacobian of rank zero in the main task's
    /// null space (its rows zero, or in the main task's span).
    TaskRank {
        /// When (s).
        t: f64,
        /// The task's priority number (2 = the first secondary task).
        task: usize,
    },
    /// A planned joint outside its mechanical limits.
    PlannedJointLimit {
        /// When (s).
        t: f64,
        /// The joint's name.
        joint: String,
        /// Its planned value (rad or m).
        q: f64,
        /// The limit it passed (rad or m).
        limit: f64,
    },
    /// A simulated joint entered its end stop.
    SimulatedJointLimit {
        /// When (s).
        t: f64,
        /// The joint's name.
        joint: String,
        /// Its value (rad or m).
        q: f64,
        /// The limit it passed (rad or m).
        limit: f64,
    },
    /// A sliding contact the step would have carried out of its chart, held at its edge.
    LeftChart {
        /// When (s).
        t: f64,
        /// The finger's name.
        finger: String,
    },
    /// A simulated contact was lost.
    ContactLost {
        /// When (s).
        t: f64,
        /// The finger's name.
        finger: String,
    },
}

impl Hazard {
    /// The `[hazards]` field that decides what happens.
    pub fn setting(&self) -> &'static str {
        match self {
            Hazard::SingularStep { .. } => "singular_step",
            Hazard::TaskRank { .. } => "task_rank",
            Hazard::PlannedJointLimit { .. } | Hazard::SimulatedJointLimit { .. } => "joint_limit",
            Hazard::ContactLost { .. } => "contact_lost",
            Hazard::LeftChart { .. } => "left_chart",
        }
    }

    /// When it happened (s).
    pub fn time(&self) -> f64 {
        match self {
            Hazard::SingularStep { t, .. }
            | Hazard::TaskRank { t, .. }
            | Hazard::PlannedJointLimit { t, .. }
            | Hazard::SimulatedJointLimit { t, .. }
            | Hazard::ContactLost { t, .. }
            | Hazard::LeftChart { t, .. } => *t,
        }
    }

    /// What the policy says for this hazard.
    pub fn action(&self, policy: &HazardPolicy) -> OnHazard {
        match self {
            Hazard::SingularStep { .. } => policy.singular_step,
            Hazard::TaskRank { .. } => policy.task_rank,
            Hazard::PlannedJointLimit { .. } | Hazard::SimulatedJointLimit { .. } => {
                policy.joint_limit
            }
            Hazard::ContactLost { .. } => policy.contact_lost,
            Hazard::LeftChart { .. } => policy.left_chart,
        }
    }
}

impl std::fmt::Display for Hazard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Hazard::SingularStep {
                t,
                ratio,
                sigma_min,
            } => write!(
                f,
                "t = {t:.4} s: the main task's J̃W⁻¹J̃ᵀ is (near) singular (smallest singular value of J̃W^(-1/2) {sigma_min:.3e}, smallest independent-row ratio {ratio:.3e}): a finger is stretched or the grasp lost a direction"
            ),
            Hazard::TaskRank { t, task } => write!(
                f,
                "t = {t:.4} s: task {task} has an error to correct but its Jacobian has rank zero in the main task's null space (its rows vanish or lie in the main task's): it contributes nothing"
            ),
            Hazard::PlannedJointLimit { t, joint, q, limit } => write!(
                f,
                "t = {t:.4} s: the planned joint '{joint}' is at {q:.4}, past its mechanical limit {limit}"
            ),
            Hazard::SimulatedJointLimit { t, joint, q, limit } => write!(
                f,
                "t = {t:.4} s: the simulated joint '{joint}' reached its end stop ({q:.4} past the limit {limit})"
            ),
            Hazard::ContactLost { t, finger } => {
                write!(f, "t = {t:.4} s: finger '{finger}' lost its contact")
            }
            Hazard::LeftChart { t, finger } => write!(
                f,
                "t = {t:.4} s: finger '{finger}' would slide off its chart: held at the edge"
            ),
        }
    }
}

/// A run stopped by a hazard its policy says to stop on.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{hazard}; the scenario's hazards.{} = \"stop\" stopped the run (\"continue\" goes on in its degraded mode)", hazard.setting())]
pub struct HazardStop {
    /// The hazard.
    pub hazard: Hazard,
}

/// Room for hazards kept in [`HazardLog::hazards`]; later ones are only counted.
pub const HAZARD_CAPACITY: usize = 256;

/// The hazards of a run: the first [`HAZARD_CAPACITY`] in time order, and counts by setting.
#[derive(Debug, Clone, PartialEq)]
pub struct HazardLog {
    /// The policy the log applies.
    pub policy: HazardPolicy,
    /// The first hazards, in time order.
    pub hazards: Vec<Hazard>,
    /// Singular main-task steps in all.
    pub singular_steps: usize,
    /// Zero-rank task steps in all.
    pub task_rank_losses: usize,
    /// Joint-limit hazards in all (planned and simulated).
    pub joint_limits: usize,
    /// Contacts lost in all.
    pub contacts_lost: usize,
    /// Steps that held a contact at its chart's edge, in all.
    pub chart_holds: usize,
}

impl HazardLog {
    /// An empty log applying `policy`; allocates its room once.
    pub fn new(policy: HazardPolicy) -> Self {
        Self {
            policy,
            hazards: Vec::with_capacity(HAZARD_CAPACITY),
            singular_steps: 0,
            task_rank_losses: 0,
            joint_limits: 0,
            contacts_lost: 0,
            chart_holds: 0,
        }
    }

    /// Logs `hazard`, or stops if the policy says so. Allocates nothing (beyond what the
    /// hazard itself carries).
    pub fn report(&mut self, hazard: Hazard) -> Result<(), HazardStop> {
        if hazard.action(&self.policy) == OnHazard::Stop {
            return Err(HazardStop { hazard });
        }
        let count = match hazard {
            Hazard::SingularStep { .. } => &mut self.singular_steps,
            Hazard::TaskRank { .. } => &mut self.task_rank_losses,
            Hazard::PlannedJointLimit { .. } | Hazard::SimulatedJointLimit { .. } => {
                &mut self.joint_limits
            }
            Hazard::ContactLost { .. } => &mut self.contacts_lost,
            Hazard::LeftChart { .. } => &mut self.chart_holds,
        };
        *count += 1;
        if self.hazards.len() < HAZARD_CAPACITY {
            self.hazards.push(hazard);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_policy_decides_stop_or_log() {
        let mut log = HazardLog::new(HazardPolicy {
            contact_lost: OnHazard::Stop,
            ..HazardPolicy::default()
        });
        log.report(Hazard::SingularStep {
            t: 0.1,
            ratio: 1e-9,
            sigma_min: 1e-9,
        })
        .unwrap();
        assert_eq!(log.singular_steps, 1);
        let stop = log
            .report(Hazard::ContactLost {
                t: 0.2,
                finger: "tip3".into(),
            })
            .unwrap_err();
        let message = stop.to_string();
        assert!(message.contains("t = 0.2000 s"), "{message}");
        assert!(message.contains("'tip3'"), "{message}");
        assert!(message.contains("hazards.contact_lost"), "{message}");
        assert_eq!(log.contacts_lost, 0);
        assert_eq!(log.hazards.len(), 1);
    }
}
