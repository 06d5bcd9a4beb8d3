//! The planner of a scenario, from its `[planner]` table.

use nalgebra::DVector;

use super::build::Check;
use super::file::{ConstraintSection, TaskSection, TrajectorySection};
use super::{Scenario, ScenarioError};
use crate::contact::ContactVariable;
use crate::input::number;
use crate::kinematics::MotionSpace;
use crate::planner::constraints::{
    Constraint, FingerCollision, FingerPoints, JointLimitCost, ObjectClearance,
};
use crate::planner::tasks::{
    FrictionlessEquilibrium, Manipulability, ManipulabilityIndex, SecondaryTask, SymmetricPlacement,
};
use crate::planner::{
    ObjectTrajectory, Planner, PriorityScheme, SupervisorSettings, TransitionProfile,
};
use crate::spatial::wrap_angle;

/// How far (rad) an object pose's XYZ Euler pitch must keep from ±π/2.
const GIMBAL_MARGIN: f64 = 0.05;

/// In the spatial motion space, the pose coordinates `x` (of the pose in `field`) keep their XYZ
/// Euler pitch [`GIMBAL_MARGIN`] from ±π/2, where the rate map Γ of (26) is singular.
fn check_pitch(c: &Check, space: MotionSpace, field: &str, x: &[f64]) -> Result<(), ScenarioError> {
    if space == MotionSpace::Spatial && x[4].abs() > std::f64::consts::FRAC_PI_2 - GIMBAL_MARGIN {
        return Err(c.invalid(
            format!("{field}.rpy"),
            format!("a rotation with XYZ Euler pitch {}", number(x[4])),
            format!(
                "a rotation whose XYZ Euler pitch keeps {GIMBAL_MARGIN} rad from ±π/2, where the pose coordinates of (26) are singular"
            ),
        ));
    }
    Ok(())
}

impl Scenario {
    /// [`Self::planner`] for a task of `duration` s instead of `planner.duration` (checked as
    /// [`Self::task_duration`]).
    pub fn planner_for(&self, duration: Option<f64>) -> Result<Planner, ScenarioError> {
        let mut planner = self.planner()?;
        if let Some(d) = duration {
            planner.duration = self.task_duration(d, planner.period)?;
        }
        Ok(planner)
    }

    /// A requested run length `duration` (s) checked for a planner stepping at `period` (s): a
    /// whole number (>= 1) of periods, at most [`MAX_PLANNER_STEPS`]; the error names the field
    /// `duration` of this scenario.
    pub fn task_duration(&self, duration: f64, period: f64) -> Result<f64, ScenarioError> {
        task_duration(&Check { file: &self.name }, "duration", duration, period)
    }

    /// The planner (39) the scenario describes, every value checked.
    pub fn planner(&self) -> Result<Planner, ScenarioError> {
        let c = Check { file: &self.name };
        let p = self.file.planner.as_ref().ok_or_else(|| {
            c.invalid(
                "planner",
                "(missing)",
                "a [planner] table (see scenarios/paper.toml)",
            )
        })?;
        c.positive("planner.period", p.period)?;
        task_duration(&c, "planner.duration", p.duration, p.period)?;
        c.positive("planner.object_gain", p.object_gain)?;
        c.positive("planner.default_weight", p.default_weight)?;
        c.non_negative("planner.damping", p.damping)?;
        c.non_negative("planner.constraint_gain", p.constraint_gain)?;
        c.non_negative("planner.task_damping", p.task_damping)?;
        let s = &p.supervisor;
        c.non_negative("planner.supervisor.remove_threshold", s.remove_threshold)?;
        c.non_negative("planner.supervisor.insert_threshold", s.insert_threshold)?;
        c.non_negative("planner.supervisor.transition_rate", s.transition_rate)?;
        if s.insert_threshold >= s.remove_threshold {
            return Err(c.invalid(
                "planner.supervisor.insert_threshold",
                s.insert_threshold,
                format!(
                    "a value below remove_threshold = {} (C̲ < C̄)",
                    s.remove_threshold
                ),
            ));
        }
        if let Some(d) = p.physical_clearance {
            c.positive("planner.physical_clearance", d)?;
        }
        let mut weights = DVector::from_element(self.grasp.n_tilde(), p.default_weight);
        if let Some(w) = p.contact_weight {
            c.positive("planner.contact_weight", w)?;
            weights
                .rows_mut(self.model.nq(), self.grasp.n_free())
                .fill(w);
        }
        for (name, w) in &p.joint_weights {
            let field = format!("planner.joint_weights.{name}");
            let j = self.model.joint_id(name).map_err(|_| {
                c.invalid(&field, w, format!("a joint name: {}", joint_names(self)))
            })?;
            weights[j.0] = c.positive(&field, *w)?;
        }
        let tasks = p
            .tasks
            .iter()
            .enumerate()
            .map(|(k, t)| self.task(&c, k, t))
            .collect::<Result<Vec<_>, _>>()?;
        let constraints = p
            .constraints
            .iter()
            .enumerate()
            .map(|(k, s)| self.constraint(&c, k, s))
            .collect::<Result<Vec<_>, _>>()?;
        let priority = match p.priority.as_str() {
            "augmented" => PriorityScheme::Augmented,
            "successive" => PriorityScheme::Successive,
            other => {
                return Err(c.invalid(
                    "planner.priority",
                    format!("\"{other}\""),
                    "\"augmented\" (the paper's (28)) or \"successive\"",
                ))
            }
        };
        let transition_profile = match s.transition_profile.as_str() {
            "exponential" => TransitionProfile::Exponential,
            "critically_damped" => TransitionProfile::CriticallyDamped,
            other => {
                return Err(c.invalid(
                    "planner.supervisor.transition_profile",
                    format!("\"{other}\""),
                    "\"exponential\" (the paper's (38)) or \"critically_damped\"",
                ))
            }
        };
        self.check_schedules(&c, p.period, p.duration)?;
        Ok(Planner {
            priority,
            period: p.period,
            duration: p.duration,
            object_gain: p.object_gain,
            weights,
            damping: p.damping,
            task_damping: p.task_damping,
            constraint_gain: p.constraint_gain,
            supervisor: SupervisorSettings {
                remove_threshold: s.remove_threshold,
                insert_threshold: s.insert_threshold,
                transition_rate: s.transition_rate,
                transition_profile,
            },
            tasks,
            constraints,
            trajectory: self.object_trajectory(&c, p.duration)?,
            pad_references: self.pad_references.clone(),
            hazards: self.hazard_policy(),
        })
    }

    /// The desired object motion of `object.trajectory` (held at `object.pose` without one).
    /// Each goal coordinate is taken within π of the start's (each Euler angle turns the short
    /// way; near the pitch ±π/2 that is not the shortest rotation); the XYZ Euler angles of (26)
    /// must keep away from the pitch ±π/2 where their rate map is singular, for the object's
    /// pose (held or at the start) and the goal (the pitch moves linearly between them). In the planar motion space the goal must stay in the plane (same z, roll and
    /// pitch), since the planar pose coordinates (x, y, ψ) could not follow anything else. A
    /// finger detached from the object (its stand-off done) keeps the pose of that instant, so
    /// no detachment may fall inside the motion. A run shorter than the motion (`--duration`)
    /// ends partway along it.
    fn object_trajectory(
        &self,
        c: &Check,
        duration: f64,
    ) -> Result<ObjectTrajectory, ScenarioError> {
        let space = self.grasp.motion_space;
        let mut start = vec![0.0; space.dim()];
        space.pose_coordinates(&self.object_pose, &mut start);
        check_pitch(c, space, "object.pose", &start)?;
        let Some(TrajectorySection::MinimumJerk {
            goal,
            start_time,
            end_time,
        }) = &self.file.object.trajectory
        else {
            return Ok(ObjectTrajectory::hold(space, &self.object_pose));
        };
        let field = "object.trajectory";
        let goal_pose = c.origin(&format!("{field}.goal"), goal)?;
        c.non_negative(format!("{field}.start_time"), *start_time)?;
        if !(end_time.is_finite() && end_time > start_time) {
            return Err(c.invalid(
                format!("{field}.end_time"),
                number(*end_time),
                format!("a time after start_time = {} s", number(*start_time)),
            ));
        }
        if *end_time > duration + 1e-12 {
            return Err(c.invalid(
                format!("{field}.end_time"),
                number(*end_time),
                format!(
                    "a time within planner.duration = {} s (or a longer planner.duration)",
                    number(duration)
                ),
            ));
        }
        for (i, r) in self.pad_references.iter().enumerate() {
            if let Some(detach) = r
                .detach_time()
                .filter(|t| (*start_time..*end_time).contains(t) && t > start_time)
            {
                return Err(c.invalid(
                    format!("{field}.start_time"),
                    number(*start_time),
                    format!(
                        "a motion that does not overlap contacts[{i}]'s detachment at {} s (the end of its standoff_schedule): start at or after it, or end by it",
                        number(detach)
                    ),
                ));
            }
        }
        if space == MotionSpace::Planar {
            let pose = &self.file.object.pose;
            let off_plane = (goal.xyz[2] - pose.xyz[2]).abs() > 1e-12
                || (0..2).any(|k| wrap_angle(goal.rpy[k] - pose.rpy[k]).abs() > 1e-12);
            if off_plane {
                return Err(c.invalid(
                    format!("{field}.goal"),
                    format!("{{ xyz = {:?}, rpy = {:?} }}", goal.xyz, goal.rpy),
                    format!(
                        "a pose in the plane of object.pose (z = {}, roll = {}, pitch = {}): the planar motion space moves only x, y and the angle about z",
                        number(pose.xyz[2]),
                        number(pose.rpy[0]),
                        number(pose.rpy[1])
                    ),
                ));
            }
        }
        let mut end = vec![0.0; space.dim()];
        space.pose_coordinates(&goal_pose, &mut end);
        check_pitch(c, space, "object.trajectory.goal", &end)?;
        let mut delta = vec![0.0; space.dim()];
        space.pose_error(&end, &start, &mut delta);
        let goal = start.iter().zip(&delta).map(|(s, d)| s + d).collect();
        Ok(ObjectTrajectory::MinimumJerk {
            start,
            goal,
            t0: *start_time,
            t1: *end_time,
        })
    }

    /// Every schedule's knots at least [`MIN_KNOT_PERIODS`] planner periods apart (the main
    /// task (26) follows Δl_d(t) sample by sample, and a change faster than that would be a
    /// step between two samples: its feedforward rate read at one point of a spike), and
    /// within planner.duration, as the object trajectory's (a knot after the task's end would
    /// never act; a shorter `--duration` run ends partway, as asked).
    fn check_schedules(&self, c: &Check, period: f64, duration: f64) -> Result<(), ScenarioError> {
        let least = MIN_KNOT_PERIODS * period;
        for (i, contact) in self.file.contacts.iter().enumerate() {
            for (name, knots) in [
                ("force_schedule", &contact.force_schedule),
                ("standoff_schedule", &contact.standoff_schedule),
            ] {
                if let Some(k) = knots.iter().position(|[t, _]| *t > duration + 1e-12) {
                    return Err(c.invalid(
                        format!("contacts[{i}].{name}[{k}][0]"),
                        number(knots[k][0]),
                        format!(
                            "a time within planner.duration = {} s (or a longer planner.duration)",
                            number(duration)
                        ),
                    ));
                }
                for (k, pair) in knots.windows(2).enumerate() {
                    if pair[1][0] - pair[0][0] < least {
                        return Err(c.invalid(
                            format!("contacts[{i}].{name}[{}][0]", k + 1),
                            number(pair[1][0]),
                            format!(
                                "a time at least {MIN_KNOT_PERIODS} planner periods ({} s) after the previous knot's {}, so the planner follows the change",
                                number(least),
                                number(pair[0][0])
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    fn finger_index(&self, c: &Check, field: &str, name: &str) -> Result<usize, ScenarioError> {
        self.grasp
            .fingers
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| {
                c.invalid(
                    field,
                    format!("\"{name}\""),
                    format!(
                        "a finger of [[contacts]]: {}",
                        self.grasp
                            .fingers
                            .iter()
                            .map(|f| f.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
    }

    fn task(
        &self,
        c: &Check,
        k: usize,
        t: &TaskSection,
    ) -> Result<Box<dyn SecondaryTask>, ScenarioError> {
        let field = format!("planner.tasks[{k}]");
        let lengths = |name: &str, got: usize, want: usize| {
            c.len(
                format!("{field}.{name}"),
                got,
                want,
                "one per finger or index of the task",
            )
        };
        Ok(match t {
            TaskSection::FrictionlessEquilibrium { residuals, gain } => {
                c.positive(format!("{field}.gain"), *gain)?;
                c.no_repeat(&format!("{field}.residuals"), residuals, "a residual")?;
                let mut force = false;
                let mut moment = false;
                for (r, name) in residuals.iter().enumerate() {
                    match name.as_str() {
                        "force" => force = true,
                        "moment" => moment = true,
                        _ => {
                            return Err(c.invalid(
                                format!("{field}.residuals[{r}]"),
                                format!("\"{name}\""),
                                "\"force\" (ε_f) or \"moment\" (ε_m)",
                            ))
                        }
                    }
                }
                if !force && !moment {
                    return Err(c.invalid(
                        format!("{field}.residuals"),
                        "[]",
                        "at least one of \"force\", \"moment\"",
                    ));
                }
                Box::new(FrictionlessEquilibrium::new(force, moment, *gain))
            }
            TaskSection::SymmetricPlacement {
                fingers,
                coordinate,
                desired,
                thresholds,
                gain,
            } => {
                c.positive(format!("{field}.gain"), *gain)?;
                if !matches!(coordinate, ContactVariable::U | ContactVariable::V) {
                    return Err(c.invalid(
                        format!("{field}.coordinate"),
                        format!("\"{}\"", coordinate.name()),
                        "a chart coordinate: \"u\" or \"v\"",
                    ));
                }
                lengths("desired", desired.len(), fingers.len())?;
                lengths("thresholds", thresholds.len(), fingers.len())?;
                c.finite_all(&format!("{field}.desired"), desired)?;
                for (r, x) in thresholds.iter().enumerate() {
                    c.non_negative(format!("{field}.thresholds[{r}]"), *x)?;
                }
                c.no_repeat(&format!("{field}.fingers"), fingers, "a finger")?;
                if fingers.is_empty() {
                    return Err(c.invalid(
                        format!("{field}.fingers"),
                        "[]",
                        "at least one sliding finger (a task of no finger does nothing)",
                    ));
                }
                let mut idx = Vec::new();
                for (r, name) in fingers.iter().enumerate() {
                    let f = format!("{field}.fingers[{r}]");
                    let i = self.finger_index(c, &f, name)?;
                    if !self.grasp.fingers[i].mask.is_free(*coordinate) {
                        return Err(c.invalid(
                            f,
                            format!("\"{name}\""),
                            format!(
                                "a finger whose contact variable \"{}\" is free (a sliding finger)",
                                coordinate.name()
                            ),
                        ));
                    }
                    idx.push(i);
                }
                Box::new(
                    SymmetricPlacement::new(idx, desired.clone(), thresholds.clone(), *gain)
                        .on(*coordinate),
                )
            }
            TaskSection::Manipulability {
                index,
                groups,
                desired,
                thresholds,
                gain,
            } => {
                c.positive(format!("{field}.gain"), *gain)?;
                if groups.is_empty() {
                    return Err(c.invalid(
                        format!("{field}.groups"),
                        "[]",
                        "at least one index (a task of no index does nothing)",
                    ));
                }
                lengths("desired", desired.len(), groups.len())?;
                lengths("thresholds", thresholds.len(), groups.len())?;
                c.finite_all(&format!("{field}.desired"), desired)?;
                for (r, x) in thresholds.iter().enumerate() {
                    c.non_negative(format!("{field}.thresholds[{r}]"), *x)?;
                }
                let index = match index.as_str() {
                    "simplified" => {
                        let mut out = Vec::new();
                        for (g, group) in groups.iter().enumerate() {
                            let f = format!("{field}.groups[{g}]");
                            c.no_repeat(&f, group, "a joint")?;
                            if group.is_empty() {
                                return Err(c.invalid(
                                    f,
                                    "[]",
                                    "at least one joint (the index (73) of no joint is 0, below any w_d)",
                                ));
                            }
                            let mut ids = Vec::new();
                            for (r, name) in group.iter().enumerate() {
                                let f = format!("{field}.groups[{g}][{r}]");
                                ids.push(self.model.joint_id(name).map_err(|_| {
                                    c.invalid(
                                        f,
                                        format!("\"{name}\""),
                                        format!("a joint name: {}", joint_names(self)),
                                    )
                                })?);
                            }
                            out.push(ids);
                        }
                        ManipulabilityIndex::Simplified(out)
                    }
                    "full" => {
                        let mut out = Vec::new();
                        for (g, group) in groups.iter().enumerate() {
                            let f = format!("{field}.groups[{g}]");
                            let [name] = group.as_slice() else {
                                return Err(c.invalid(
                                    f,
                                    format!("{group:?}"),
                                    "one finger name per group for the full index (72)",
                                ));
                            };
                            out.push(self.finger_index(c, &f, name)?);
                        }
                        ManipulabilityIndex::Full(out)
                    }
                    other => {
                        return Err(c.invalid(
                            format!("{field}.index"),
                            format!("\"{other}\""),
                            "\"full\" (72) or \"simplified\" (73)",
                        ))
                    }
                };
                Box::new(Manipulability::new(
                    index,
                    desired.clone(),
                    thresholds.clone(),
                    *gain,
                ))
            }
        })
    }

    /// The safe ranges [q̲_j, q̄_j] of (75) per joint: the paper's `lower`/`upper` for every
    /// joint, or each joint's mechanical range shrunk by `margin` at both ends.
    fn safe_ranges(
        &self,
        c: &Check,
        field: &str,
        lower: Option<f64>,
        upper: Option<f64>,
        margin: Option<f64>,
    ) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
        let n = self.model.nq();
        match (lower, upper, margin) {
            (Some(lower), Some(upper), None) => {
                c.finite(format!("{field}.lower"), lower)?;
                c.finite(format!("{field}.upper"), upper)?;
                if lower >= upper {
                    return Err(c.invalid(
                        format!("{field}.lower"),
                        lower,
                        format!("a value below upper = {upper}"),
                    ));
                }
                Ok((vec![lower; n], vec![upper; n]))
            }
            (None, None, Some(margin)) => {
                c.positive(format!("{field}.margin"), margin)?;
                let mut ranges = (Vec::with_capacity(n), Vec::with_capacity(n));
                for j in &self.model.joints {
                    let l = &j.limits;
                    if l.upper - l.lower <= 2.0 * margin {
                        return Err(c.invalid(
                            format!("{field}.margin"),
                            margin,
                            format!(
                                "less than half of joint '{}''s range [{}, {}]",
                                j.name, l.lower, l.upper
                            ),
                        ));
                    }
                    ranges.0.push(l.lower + margin);
                    ranges.1.push(l.upper - margin);
                }
                Ok(ranges)
            }
            _ => Err(c.invalid(
                field,
                format!(
                    "lower = {}, upper = {}, margin = {}",
                    opt(lower),
                    opt(upper),
                    opt(margin)
                ),
                "either lower and upper (one safe range for every joint, the paper's) or \
                 margin (each joint's own limits shrunk by it)",
            )),
        }
    }

    fn constraint(
        &self,
        c: &Check,
        k: usize,
        s: &ConstraintSection,
    ) -> Result<Box<dyn Constraint>, ScenarioError> {
        let field = format!("planner.constraints[{k}]");
        Ok(match s {
            ConstraintSection::JointLimits {
                lower,
                upper,
                margin,
                delta,
                k: kj,
                weight,
            } => {
                c.positive(format!("{field}.delta"), *delta)?;
                c.positive(format!("{field}.k"), *kj)?;
                c.positive(format!("{field}.weight"), *weight)?;
                let (lower, upper) = self.safe_ranges(c, &field, *lower, *upper, *margin)?;
                Box::new(JointLimitCost {
                    lower,
                    upper,
                    delta: *delta,
                    k: *kj,
                    weight: *weight,
                })
            }
            ConstraintSection::FingerCollision {
                safety_distance,
                gain,
                weight,
                points,
            } => {
                c.positive(format!("{field}.safety_distance"), *safety_distance)?;
                c.positive(format!("{field}.gain"), *gain)?;
                c.positive(format!("{field}.weight"), *weight)?;
                let points = match points.as_str() {
                    "tips" => FingerPoints::TipFrames,
                    "on_object" => {
                        FingerPoints::on_object(self.grasp.motion_space, self.object_pose)
                    }
                    other => {
                        return Err(c.invalid(
                            format!("{field}.points"),
                            format!("\"{other}\""),
                            "\"tips\" or \"on_object\"",
                        ))
                    }
                };
                Box::new(FingerCollision {
                    safety_distance: *safety_distance,
                    gain: *gain,
                    weight: *weight,
                    points,
                })
            }
            ConstraintSection::ObjectClearance {
                clearance,
                gain,
                weight,
                points_per_link,
            } => {
                c.positive(format!("{field}.clearance"), *clearance)?;
                c.positive(format!("{field}.gain"), *gain)?;
                c.positive(format!("{field}.weight"), *weight)?;
                if !(1..=MAX_POINTS_PER_LINK).contains(points_per_link) {
                    return Err(c.invalid(
                        format!("{field}.points_per_link"),
                        points_per_link.to_string(),
                        format!("a whole number from 1 to {MAX_POINTS_PER_LINK}"),
                    ));
                }
                Box::new(ObjectClearance::new(
                    &self.model,
                    &self.grasp,
                    self.object_pose,
                    *clearance,
                    *gain,
                    *weight,
                    *points_per_link,
                ))
            }
        })
    }
}

fn joint_names(s: &Scenario) -> String {
    s.model
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// An optional number for a message ("(none)" when absent).
fn opt(x: Option<f64>) -> String {
    x.map_or("(none)".into(), |v| v.to_string())
}

/// The most points `object_clearance` measures per finger link.
const MAX_POINTS_PER_LINK: usize = 16;

/// The most planner steps a run may take: its plan keeps q̃_d and q̃̇_d at every step (about
/// 0.4 kB a step for the case study), so a million steps (1000 s at 1 ms) stay within memory.
pub const MAX_PLANNER_STEPS: f64 = 1e6;

/// A task duration (`field`): finite, positive, a whole number of planner periods (the plan
/// ends at a sample; a run that rounded it would end at another time than asked) and at most
/// [`MAX_PLANNER_STEPS`] of them.
fn task_duration(c: &Check, field: &str, duration: f64, period: f64) -> Result<f64, ScenarioError> {
    c.positive(field, duration)?;
    let steps = (duration / period).round();
    if steps < 1.0 || (duration - steps * period).abs() > 1e-9 * duration {
        return Err(c.invalid(
            field,
            number(duration),
            format!(
                "a whole number (>= 1) of planner periods (planner.period = {} s)",
                number(period)
            ),
        ));
    }
    if steps > MAX_PLANNER_STEPS {
        return Err(c.invalid(
            field,
            number(duration),
            format!(
                "at most {MAX_PLANNER_STEPS:e} planner periods ({} s at planner.period = {} s): a plan keeps every step in memory",
                number(MAX_PLANNER_STEPS * period),
                number(period)
            ),
        ));
    }
    Ok(duration)
}

/// The least spacing of a schedule's knots, in planner periods.
const MIN_KNOT_PERIODS: f64 = 10.0;
