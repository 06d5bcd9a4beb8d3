//! A planner-only run: q̃_d integrated over the task duration at the planner period, with the
//! time histories of Figs. 5-6 recorded.

use nalgebra::DVector;

use super::constraints::FingerCollision;
use super::tasks::TaskContext;
use super::{Planner, PlannerError, PlannerState, PlannerWorkspace, StackEvent, StepReport};
use crate::grasp::{Grasp, GraspState};
use crate::hazards::{Hazard, HazardLog, HazardStop};
use crate::model::Model;
use crate::record::TimeSeries;

/// The outcome of a planner run.
#[derive(Debug, Clone)]
pub struct PlanRecord {
    /// The recorded time histories (columns documented in the README).
    pub series: TimeSeries,
    /// Every removal and insertion.
    pub events: Vec<StackEvent>,
    /// The hazards met (singular steps, planned joints past their limits), each logged under
    /// the planner's [`crate::hazards::HazardPolicy`] "continue".
    pub hazards: HazardLog,
    /// The planned q̃_d at every planner sample (n_tilde each), for the controller.
    pub q_tilde: Vec<DVector<f64>>,
    /// The planned q̃̇_d at every planner sample.
    pub q_tilde_dot: Vec<DVector<f64>>,
}

/// The column names of a planner run's time history.
pub fn plan_columns(model: &Model, grasp: &Grasp, planner: &Planner) -> Vec<String> {
    let mut c = state_columns(grasp, planner);
    c.extend(numbered(
        planner
            .constraints
            .iter()
            .map(|k| format!("cost_{}", k.name())),
    ));
    if !planner.constraints.is_empty() {
        c.push("c_sigma".into());
    }
    c.extend(numbered(
        planner.constraints.iter().flat_map(|k| k.channels()),
    ));
    c.extend(task_channels(planner).0);
    c.extend(joint_columns(model, grasp));
    c.push("min_finger_distance".into());
    c
}

/// `names` with every repeat of a name numbered from its second occurrence (`cost_x`,
/// `cost_x_2`, ...): two constraints of one kind measure different things (their own ranges,
/// points or gains), so each keeps its column.
fn numbered(names: impl Iterator<Item = String>) -> Vec<String> {
    let names: Vec<String> = names.collect();
    names
        .iter()
        .enumerate()
        .map(
            |(i, name)| match names[..i].iter().filter(|n| *n == name).count() {
                0 => name.clone(),
                seen => format!("{name}_{}", seen + 1),
            },
        )
        .collect()
}

/// The tasks' recorded channels, each name once, and per task which of its channels are
/// recorded. A channel is named by what it measures: a second task with a channel of the same
/// name (the frictionless residuals `eps_f`, `eps_m` of a second equilibrium task, which are
/// functions of the state alone) records the same quantity, so only the first is kept.
fn task_channels(planner: &Planner) -> (Vec<String>, Vec<Vec<bool>>) {
    let mut names: Vec<String> = Vec::new();
    let keep = planner
        .tasks
        .iter()
        .map(|t| {
            t.channels()
                .into_iter()
                .map(|name| {
                    let new = !names.contains(&name);
                    if new {
                        names.push(name);
                    }
                    new
                })
                .collect()
        })
        .collect();
    (names, keep)
}

/// The planner-state columns every history starts with: `t`, `obj_err_pos_i`,
/// `obj_err_ori_i`, `stack_h`, `rho_h`.
fn state_columns(grasp: &Grasp, planner: &Planner) -> Vec<String> {
    let n = grasp.fingers.len();
    let mut c = vec!["t".to_string()];
    c.extend((1..=n).map(|i| format!("obj_err_pos_{i}")));
    c.extend((1..=n).map(|i| format!("obj_err_ori_{i}")));
    c.extend((0..planner.tasks.len()).map(|h| format!("stack_{}", h + 2)));
    c.extend((0..planner.tasks.len()).map(|h| format!("rho_{}", h + 2)));
    c
}

/// The planned joint columns: `q_j`, `qdot_j` and the free contact variables `eta_<finger>.<var>`.
fn joint_columns(model: &Model, grasp: &Grasp) -> Vec<String> {
    let mut c: Vec<String> = (1..=model.nq()).map(|j| format!("q_{j}")).collect();
    c.extend((1..=model.nq()).map(|j| format!("qdot_{j}")));
    c.extend(
        (model.nq()..grasp.n_tilde())
            .map(|k| format!("eta_{}", grasp.eta_name(k).unwrap_or_else(|| k.to_string()))),
    );
    c
}

/// The most values a plan keeps (8 bytes each: 1.6 GB), checked before it allocates them: its
/// record and every step's q̃_d and q̃̇_d. The case study's longest plan (1e6 steps, the most a
/// scenario allows) keeps 1e8.
pub const MAX_PLAN_VALUES: usize = 200_000_000;

/// Refuses, before anything is allocated, a plan of `planner` over its duration, recording
/// every `record_every`-th sample, that would keep more than [`MAX_PLAN_VALUES`] values.
/// [`plan`] checks this itself; a caller may check first, before it writes anything.
pub fn check_plan_fits(
    model: &Model,
    grasp: &Grasp,
    planner: &Planner,
    record_every: usize,
) -> Result<(), PlannerError> {
    let columns = plan_columns(model, grasp, planner).len();
    check_record_fits(planner, record_every, columns, grasp.n_tilde())
}

/// [`check_plan_fits`] for a record of `columns` columns and q̃ of `n_tilde` values.
fn check_record_fits(
    planner: &Planner,
    record_every: usize,
    columns: usize,
    n_tilde: usize,
) -> Result<(), PlannerError> {
    let samples = (planner.duration / planner.period).round() + 1.0;
    let rows = (samples - 1.0) / record_every.max(1) as f64 + 2.0;
    check_plan_size(samples, rows.floor(), columns, n_tilde)
}

/// Refuses a plan of `samples` kept samples of `n_tilde` values each (twice: q̃_d and q̃̇_d)
/// and `rows` recorded rows of `columns` columns, if it would hold more than
/// [`MAX_PLAN_VALUES`]. In f64 throughout: a huge model's or duration's product must not wrap.
fn check_plan_size(
    samples: f64,
    rows: f64,
    columns: usize,
    n_tilde: usize,
) -> Result<(), PlannerError> {
    let values = rows * columns as f64 + samples * 2.0 * n_tilde as f64;
    if values.is_nan() || values > MAX_PLAN_VALUES as f64 {
        return Err(PlannerError::PlanTooLarge {
            values,
            rows,
            columns,
            n_tilde,
            samples,
        });
    }
    Ok(())
}

/// Runs the planner from `start` over its duration, recording every `record_every`-th
/// sample (and the last one).
pub fn plan(
    model: &Model,
    grasp: &Grasp,
    planner: &Planner,
    start: &GraspState,
    record_every: usize,
) -> Result<PlanRecord, PlannerError> {
    let columns = plan_columns(model, grasp, planner);
    check_record_fits(planner, record_every, columns.len(), grasp.n_tilde())?;
    let steps = (planner.duration / planner.period).round() as usize;
    let every = record_every.max(1);
    let mut row = vec![0.0; columns.len()];
    let mut recorder = PlanRow::new(model, grasp, planner);
    let mut series = TimeSeries::new(columns, steps / every + 2);
    let mut ws = PlannerWorkspace::new(model, grasp, planner);
    let mut st = planner.initial_state(grasp, start);
    let mut before: PlannerState = st.clone();
    let mut events = Vec::with_capacity(64);
    let mut hazards = HazardLog::new(planner.hazards);
    let mut past_limits = vec![false; model.nq()];
    let mut q_tilde = Vec::with_capacity(steps + 1);
    let mut q_tilde_dot = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        before.copy_from(&st);
        let report = planner.step(model, grasp, &mut ws, &mut st)?;
        if let Some(task) = report.removed {
            events.push(StackEvent {
                task,
                t: before.t,
                removed: true,
            });
        }
        if let Some(task) = report.inserted {
            events.push(StackEvent {
                task,
                t: before.t,
                removed: false,
            });
        }
        log_step_hazards(
            model,
            grasp,
            &report,
            before.t,
            &before.q_tilde,
            &mut past_limits,
            &mut hazards,
        )?;
        q_tilde.push(before.q_tilde.clone());
        q_tilde_dot.push(st.q_tilde_dot.clone());
        if k % every == 0 || k == steps {
            recorder.fill(model, grasp, planner, &ws, &before, &st, &mut row);
            series.push_row(&row);
        }
    }
    Ok(PlanRecord {
        series,
        events,
        hazards,
        q_tilde,
        q_tilde_dot,
    })
}

/// Logs the hazards of the planner step that started at time `t` from q_d = `q` (the joints of
/// q̃_d, or all of it), under `log`'s policy: a (near) singular main task, a task with no rank
/// left, a contact held at its chart's edge, and each joint of q_d that left its limits at this step (`past` holds, per joint,
/// whether it already was outside). Fails where the policy says stop.
pub fn log_step_hazards(
    model: &Model,
    grasp: &Grasp,
    report: &StepReport,
    t: f64,
    q: &DVector<f64>,
    past: &mut [bool],
    log: &mut HazardLog,
) -> Result<(), HazardStop> {
    if let Some(s) = report.singular {
        log.report(Hazard::SingularStep {
            t,
            ratio: s.ratio,
            sigma_min: s.sigma_min,
        })?;
    }
    if let Some(task) = report.rankless_task {
        log.report(Hazard::TaskRank { t, task })?;
    }
    if let Some(i) = report.held_at_edge {
        log.report(Hazard::LeftChart {
            t,
            finger: grasp.fingers[i].name.clone(),
        })?;
    }
    for (j, joint) in model.joints.iter().enumerate() {
        let q = q[j];
        let limit = joint.limits.passed(q);
        if let (Some(limit), false) = (limit, past[j]) {
            log.report(Hazard::PlannedJointLimit {
                t,
                joint: joint.name.clone(),
                q,
                limit,
            })?;
        }
        past[j] = limit.is_some();
    }
    Ok(())
}

/// Writes the [`plan_columns`] of one planner sample into a row; the room for the tasks'
/// channels is allocated once.
#[derive(Debug, Clone)]
pub struct PlanRow {
    /// Per task, which of its channels are recorded ([`task_channels`]).
    channels: Vec<Vec<bool>>,
    /// Per constraint, how many channels it records beside its cost.
    constraint_channels: Vec<usize>,
    /// Room for the largest.
    scratch: Vec<f64>,
    /// The number of columns written.
    columns: usize,
}

impl PlanRow {
    /// A recorder of `planner`'s columns on `grasp`.
    pub fn new(model: &Model, grasp: &Grasp, planner: &Planner) -> Self {
        let channels = task_channels(planner).1;
        let constraint_channels: Vec<usize> = planner
            .constraints
            .iter()
            .map(|k| k.channels().len())
            .collect();
        let widest = channels
            .iter()
            .map(Vec::len)
            .chain(constraint_channels.iter().copied())
            .max()
            .unwrap_or(0);
        Self {
            channels,
            constraint_channels,
            scratch: vec![0.0; widest],
            columns: plan_columns(model, grasp, planner).len(),
        }
    }

    /// The number of [`plan_columns`] it writes.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// The first `plan_columns().len()` entries of `row`, for the state `at` (whose kinematics
    /// `ws` holds: the state a step started from) and the velocity and stack of `after` (the
    /// state that step left). Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn fill(
        &mut self,
        model: &Model,
        grasp: &Grasp,
        planner: &Planner,
        ws: &PlannerWorkspace,
        at: &PlannerState,
        after: &PlannerState,
        row: &mut [f64],
    ) {
        let n = grasp.fingers.len();
        let mut c = 0;
        let mut put = |x: f64| {
            row[c] = x;
            c += 1;
        };
        put(at.t);
        for i in 0..n {
            put(ws.object_error_norms(grasp.motion_space, i).0);
        }
        for i in 0..n {
            put(ws.object_error_norms(grasp.motion_space, i).1);
        }
        for s in &after.tasks {
            put(if s.in_stack { 1.0 } else { 0.0 });
        }
        for s in &at.tasks {
            put(s.rho);
        }
        let ctx = TaskContext {
            model,
            grasp,
            state: &at.grasp,
            kinematics: &ws.kinematics,
            object_targets: &ws.object_targets,
        };
        // Each C_c unweighted, then C_Σ = Σ γ_c C_c of (30), what the supervisor compares with
        // C̄ and C̲ (32)-(37) (there predicted one step ahead).
        let mut c_sigma = 0.0;
        for k in &planner.constraints {
            let cost = k.cost(&ctx);
            c_sigma += k.weight() * cost;
            put(cost);
        }
        if !planner.constraints.is_empty() {
            put(c_sigma);
        }
        for (k, &nc) in planner.constraints.iter().zip(&self.constraint_channels) {
            k.record(&ctx, &mut self.scratch[..nc]);
            for x in &self.scratch[..nc] {
                put(*x);
            }
        }
        for (t, keep) in planner.tasks.iter().zip(&self.channels) {
            let nc = keep.len();
            t.record(&ctx, &mut self.scratch[..nc]);
            for (x, _) in self.scratch[..nc].iter().zip(keep).filter(|(_, &k)| k) {
                put(*x);
            }
        }
        for j in 0..model.nq() {
            put(at.q_tilde[j]);
        }
        for j in 0..model.nq() {
            put(after.q_tilde_dot[j]);
        }
        for k in model.nq()..grasp.n_tilde() {
            put(at.q_tilde[k]);
        }
        put(FingerCollision::min_distance(&ctx));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn a_plan_too_large_to_keep_is_refused_before_it_allocates() {
        // The case study at the longest duration a scenario allows (1e6 steps) keeps about
        // 1e8 values, as the README says.
        let s = Scenario::paper().unwrap_or_else(|e| panic!("{e}"));
        let mut planner = s.planner_for(None).unwrap_or_else(|e| panic!("{e}"));
        planner.duration = 1e6 * planner.period;
        let columns = plan_columns(&s.model, &s.grasp, &planner).len();
        let values = (1e6 + 2.0) * columns as f64 + (1e6 + 1.0) * 2.0 * s.grasp.n_tilde() as f64;
        assert!((0.9e8..1.1e8).contains(&values), "{values:e}");
        assert!(check_plan_fits(&s.model, &s.grasp, &planner, 1).is_ok());
        // Twice as long would not fit.
        planner.duration *= 2.0;
        let err = check_plan_fits(&s.model, &s.grasp, &planner, 1).unwrap_err();
        let text = err.to_string();
        assert!(
            matches!(err, PlannerError::PlanTooLarge { .. })
                && text.contains("more than 2e8")
                && text.contains("shorten the duration"),
            "{text}"
        );
        // Recording less often does not shrink q̃_d and q̃̇_d, which every step keeps: 8e6
        // steps of 2 × 20 values.
        planner.duration *= 4.0;
        assert!(check_plan_fits(&s.model, &s.grasp, &planner, 1000).is_err());
        // Sizes whose usize product would wrap to 0, and a duration of no finite step count.
        assert!(check_plan_size(1.0, (1u64 << 32) as f64, 1 << 32, 1).is_err());
        planner.duration = f64::INFINITY;
        assert!(check_plan_fits(&s.model, &s.grasp, &planner, 1).is_err());
    }
}
