//! The closed-loop inverse kinematics of the extended fingers, (26)-(31) and (39), with the
//! two-layer supervisor (32)-(37) and smooth transitions (38): one planner step.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use super::constraints::Constraint;
use super::kernels::{axpy, dot};
use super::main_task_qr::MainTaskQr;
use super::row_space::RowSpace;
use super::tasks::{SecondaryTask, TaskContext};
use super::trajectory::ObjectTrajectory;
use super::transition::{TaskStatus, TransitionProfile};
use crate::contact::PadReference;
use crate::grasp::{Grasp, GraspKinematics, GraspState};
use crate::hazards::{HazardPolicy, HazardStop, OnHazard};
use crate::kinematics::MotionSpace;
use crate::model::{Model, ModelError};

/// Relative size below which a row of an augmented Jacobian counts as dependent on the rows
/// before it (the truncation of [`MainTaskQr`] and [`RowSpace`]).
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Relative size of a main-task row's independent part below which a step is reported as
/// (near) singular ([`StepReport::singular`]): a ratio r bounds the smallest singular
/// value of the W-scaled J̃ by about r times a row norm, so below 1e-3 the step's joint rates
/// grow by three orders of magnitude over a well-conditioned grasp's (the case study never
/// reaches it: no step reported), well before the truncation at [`RANK_TOLERANCE`] drops the
/// row.
pub const SINGULAR_RATIO: f64 = 1e-3;

/// How singular the main task of a flagged step was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MainTaskSingularity {
    /// The smallest ratio of a row's part independent of the rows before it to its norm.
    pub ratio: f64,
    /// The smallest singular value of the W-scaled J̃ W^{-1/2}; 0 when a row was dropped as
    /// dependent (the step then truncates it).
    pub sigma_min: f64,
}

/// Supervisor settings, (33), (37), (38).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorSettings {
    /// C̄ of (33).
    pub remove_threshold: f64,
    /// C̲ of (37), below C̄.
    pub insert_threshold: f64,
    /// μ of (38) (1/s); 0: instant switching.
    pub transition_rate: f64,
    /// The shape of ρ_h: the paper's exponential (38) or critically damped.
    pub transition_profile: TransitionProfile,
}

/// How a secondary task is placed below the tasks above it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PriorityScheme {
    /// The augmented projection method of (28): `ρ_h N(J^A_h) J_h† K_h e_h`. Never disturbs
    /// the tasks above; a task poorly aligned with the null space N(J^A_h) progresses only by
    /// its projection (slowly, for the sliding tasks of the case study).
    #[default]
    Augmented,
    /// The successive (Nakamura-Siciliano) form: `ρ_h (J_h N(J^A_h))† (K_h e_h − J_h q̃̇_above)`,
    /// the task's exact rate within the null space above it, damped by λ_t where J_h N(J^A_h)
    /// loses rank (an algorithmic singularity). Equally never disturbs the tasks above.
    Successive,
}

/// The planner (39): gains, weights, tasks in priority order, constraints, supervisor.
#[derive(Debug)]
pub struct Planner {
    /// Planner period T (s).
    pub period: f64,
    /// Task duration (s).
    pub duration: f64,
    /// K_o = object_gain · I.
    pub object_gain: f64,
    /// The diagonal of W in J̃† = W⁻¹J̃ᵀ(J̃W⁻¹J̃ᵀ)⁻¹ (n_tilde).
    pub weights: DVector<f64>,
    /// Damping λ of the main task's pseudo-inverse, J̃ᵀ(J̃W⁻¹J̃ᵀ + λ²I)⁻¹ in W-scaled form; 0
    /// gives the paper's exact inverse (truncated at dependent rows).
    pub damping: f64,
    /// Damping λ_t of the secondary tasks' rows in the augmented projectors N(J^A) (W-scaled
    /// units): a task row of norm s projects with weight s²/(s² + λ_t²), so a fading task
    /// releases its directions continuously; 0 gives exact projectors.
    pub task_damping: f64,
    /// How secondary tasks are projected below the ones above.
    pub priority: PriorityScheme,
    /// k_∇ of (31).
    pub constraint_gain: f64,
    /// Supervisor settings.
    pub supervisor: SupervisorSettings,
    /// Secondary tasks, priority 2, 3, ... (the main task is 1).
    pub tasks: Vec<Box<dyn SecondaryTask>>,
    /// Constraints of (30).
    pub constraints: Vec<Box<dyn Constraint>>,
    /// The desired object motion.
    pub trajectory: ObjectTrajectory,
    /// Each finger's pad reference: Δl_d(t) = |f_d(t)| / k − s(t) of the main task (26)
    /// (constant f_d / k in the paper).
    pub pad_references: Vec<PadReference>,
    /// What a run does on each hazard (the scenario's `[hazards]`).
    pub hazards: HazardPolicy,
}

/// The planner's state: time, q̃_d, the stack and the poses detached fingers keep.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerState {
    /// Time (s).
    pub t: f64,
    /// q_d, η_d and Δl_d.
    pub grasp: GraspState,
    /// q̃_d packed (n_tilde).
    pub q_tilde: DVector<f64>,
    /// q̃̇_d of the last step (n_tilde).
    pub q_tilde_dot: DVector<f64>,
    /// Stack status per secondary task.
    pub tasks: Vec<TaskStatus>,
    /// Per finger, the object pose coordinates its main-task rows keep once it is detached
    /// ([`PadReference::detach_time`]): x_od at its first step past the detachment, the object
    /// feedback's correction of that instant included; `None` while it moves with the object.
    pub detached: Vec<Option<[f64; 6]>>,
}

impl PlannerState {
    /// Copies another state of the same grasp into this one without allocating.
    pub fn copy_from(&mut self, other: &PlannerState) {
        self.t = other.t;
        self.grasp.copy_from(&other.grasp);
        self.q_tilde.copy_from(&other.q_tilde);
        self.q_tilde_dot.copy_from(&other.q_tilde_dot);
        self.tasks.copy_from_slice(&other.tasks);
        self.detached.copy_from_slice(&other.detached);
    }
}

/// A change of the stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StackEvent {
    /// The task's priority number (2 = the first secondary task).
    pub task: usize,
    /// When (s).
    pub t: f64,
    /// Removed (true) or reinserted (false).
    pub removed: bool,
}

/// What one step did besides integrating.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// A task removed at this step (its priority number).
    pub removed: Option<usize>,
    /// A task reinserted at this step (its priority number).
    pub inserted: Option<usize>,
    /// The main task's Jacobian was (near) singular (a row's independent part below
    /// [`SINGULAR_RATIO`] of its norm).
    pub singular: Option<MainTaskSingularity>,
    /// A task in the stack with something to do (K e ≠ 0) but no row left in the main task's
    /// null space — its Jacobian of zero rank there (the first such, its priority number); it
    /// contributes nothing at this step.
    pub rankless_task: Option<usize>,
    /// A sliding contact the step would have carried off its chart, held at its edge instead
    /// (`hazards.left_chart = "continue"`): the first such finger's index.
    pub held_at_edge: Option<usize>,
    /// C_Σ at the step's start.
    pub cost: f64,
}

/// Numerical trouble that stops the planner.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlannerError {
    /// The model rejected the state (wrong sizes).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A reference became non-finite.
    #[error("t = {t:.4} s: the planned {field} became non-finite (NaN or inf); the step before it was the last valid one")]
    NonFinite {
        /// Time.
        t: f64,
        /// Which quantity.
        field: &'static str,
    },
    /// A sliding contact left its chart (e.g. slid off a box face).
    #[error("t = {t:.4} s: finger '{finger}' left its chart (margin {margin:.3e}): its contact point slid off the surface patch; lower the task gains or move the targets inside the face, or set hazards.left_chart = \"continue\" to hold it at the edge")]
    LeftChart {
        /// Time.
        t: f64,
        /// The finger.
        finger: String,
        /// Domain margin (negative outside).
        margin: f64,
    },
    /// A hazard the policy says to stop on.
    #[error(transparent)]
    Stopped(#[from] HazardStop),
    /// A plan would keep more than [`super::plan::MAX_PLAN_VALUES`] values.
    #[error("the plan would keep {values:e} values (about {rows:e} recorded rows of {columns} columns, and q̃_d and q̃̇_d of {n_tilde} values at each of {samples:e} samples), more than {max:e}; hint: shorten the duration or lengthen planner.period", max = super::plan::MAX_PLAN_VALUES)]
    PlanTooLarge {
        /// Values asked for.
        values: f64,
        /// Recorded rows.
        rows: f64,
        /// Recorded columns.
        columns: usize,
        /// Values of q̃_d per sample.
        n_tilde: usize,
        /// Planner samples kept.
        samples: f64,
    },
    /// The planner has not one pad reference per finger of the grasp.
    #[error("the planner has {got} pad references for a grasp of {expected} fingers: give one per finger (Planner::pad_references)")]
    PadReferences {
        /// References given.
        got: usize,
        /// Fingers of the grasp.
        expected: usize,
    },
}

/// Every buffer a step needs, allocated once (n = n_tilde, m = main-task rows, p = the
/// dimension of the main task's null space, at most n).
#[derive(Debug, Clone)]
pub struct PlannerWorkspace {
    /// Grasp kinematics at q̃_d.
    pub kinematics: GraspKinematics,
    /// Grasp kinematics at a predicted q̃ (32), (36).
    prediction: GraspKinematics,
    /// The predicted state.
    predicted: GraspState,
    /// The main task's factorization (26) and the basis Z of its null space, W-scaled.
    main: MainTaskQr,
    /// Row space of the secondary tasks of the augmented Jacobian (29), in the coordinates
    /// of Z (the main task's rows are Z's complement).
    rows: RowSpace,
    /// Row space of one task's own Jacobian, for J_h†.
    task_rows: RowSpace,
    /// W^{-1/2} and W^{1/2} (n).
    w_inv_sqrt: DVector<f64>,
    w_sqrt: DVector<f64>,
    /// Ĵᵀ = W^{-1/2} J̃ᵀ (n × m), for the damped main task.
    j_scaled_t: DMatrix<f64>,
    /// The main task's right-hand side Gᵀ Γ̃ (ẋ_od + K_o ẽ_o) (m).
    b: DVector<f64>,
    /// ẽ_o of (27) (m).
    pub e_o: DVector<f64>,
    /// x_od, ẋ_od (dim).
    x_od: Vec<f64>,
    x_od_dot: Vec<f64>,
    /// Each finger's main-task x_od at this step (fingers × dim): the object's, or a detached
    /// finger's own (for the finger points of the collision cost (77)).
    pub object_targets: Vec<f64>,
    /// The same one planner period ahead, for the supervisor's prediction (32), (36).
    predicted_targets: Vec<f64>,
    /// Per task: σ, J (dim × n), the W-scaled J by rows, `(J W^{-1/2})ᵀ` (n × dim: row k of
    /// the scaled J is column k, contiguous), e = σ_d − σ.
    pub sigma: Vec<DVector<f64>>,
    jac: Vec<DMatrix<f64>>,
    jac_scaled: Vec<DMatrix<f64>>,
    err: Vec<DVector<f64>>,
    /// ŷ: the main task's term, then all of (39) (n).
    y: DVector<f64>,
    /// The terms of (39) below the main task, summed in the coordinates of Z (n, first p
    /// entries).
    null_sum: DVector<f64>,
    /// Scratch: one such term (n, first p entries).
    null_term: DVector<f64>,
    /// Scratch (n): one vector of q̃'s W-scaled coordinates, the gradient.
    u: DVector<f64>,
    grad: DVector<f64>,
    /// Scratch (dim_max) for K e.
    ke: DVector<f64>,
    /// One task's W-scaled rows x_k in the coordinates of Z, as columns (n × dim_max, first
    /// p entries), their norms ‖x_k‖ and the products x_k · ŷ with the main task's term.
    reduced: DMatrix<f64>,
    reduced_norms: DVector<f64>,
    main_products: DVector<f64>,
    /// Scratch: those rows projected into N(J^A_h), as columns (n × dim_max), and their Gram
    /// matrix (dim_max × dim_max), for the successive scheme.
    projected: DMatrix<f64>,
    gram: DMatrix<f64>,
    /// Scratch: the Gram matrix of the damped main task (m × m) and a solve vector (max(m, dim)).
    main_gram: DMatrix<f64>,
    solve: DVector<f64>,
}

/// Every finger's x_od(0) (fingers × dim), the targets before the first step.
fn held_targets(grasp: &Grasp, planner: &Planner) -> Vec<f64> {
    let d = grasp.motion_space.dim();
    let (mut x, mut x_dot) = (vec![0.0; d], vec![0.0; d]);
    planner.trajectory.sample(0.0, &mut x, &mut x_dot);
    x.repeat(grasp.fingers.len())
}

impl PlannerWorkspace {
    /// The norms of finger i's object position (m) and orientation (rad) error in ẽ_o of (27),
    /// as the last step left it (Fig. 5).
    pub fn object_error_norms(&self, space: MotionSpace, i: usize) -> (f64, f64) {
        let d = space.dim();
        let e = &self.e_o.as_slice()[d * i..d * (i + 1)];
        let (lin, ang) = e.split_at(if d == 3 { 2 } else { 3 });
        let norm = |s: &[f64]| s.iter().map(|x| x * x).sum::<f64>().sqrt();
        (norm(lin), norm(ang))
    }

    /// A workspace for this planner and grasp.
    pub fn new(model: &Model, grasp: &Grasp, planner: &Planner) -> Self {
        let n = grasp.n_tilde();
        let m = grasp.task_rows();
        let dims: Vec<usize> = planner.tasks.iter().map(|t| t.dim()).collect();
        let dim_max = dims.iter().copied().max().unwrap_or(1).max(1);
        Self {
            kinematics: GraspKinematics::new(model, grasp),
            prediction: GraspKinematics::new(model, grasp),
            predicted: grasp.zero_state(),
            main: MainTaskQr::new(model, grasp, RANK_TOLERANCE),
            rows: RowSpace::new(n, dims.iter().sum(), RANK_TOLERANCE),
            task_rows: RowSpace::new(n, dim_max, RANK_TOLERANCE),
            w_inv_sqrt: planner.weights.map(|w| 1.0 / w.sqrt()),
            w_sqrt: planner.weights.map(f64::sqrt),
            j_scaled_t: DMatrix::zeros(n, m),
            b: DVector::zeros(m),
            e_o: DVector::zeros(m),
            x_od: vec![0.0; grasp.motion_space.dim()],
            x_od_dot: vec![0.0; grasp.motion_space.dim()],
            object_targets: held_targets(grasp, planner),
            predicted_targets: held_targets(grasp, planner),
            sigma: dims.iter().map(|d| DVector::zeros(*d)).collect(),
            jac: dims.iter().map(|d| DMatrix::zeros(*d, n)).collect(),
            jac_scaled: dims.iter().map(|d| DMatrix::zeros(n, *d)).collect(),
            err: dims.iter().map(|d| DVector::zeros(*d)).collect(),
            y: DVector::zeros(n),
            null_sum: DVector::zeros(n),
            null_term: DVector::zeros(n),
            u: DVector::zeros(n),
            grad: DVector::zeros(n),
            ke: DVector::zeros(dim_max),
            reduced: DMatrix::zeros(n, dim_max),
            reduced_norms: DVector::zeros(dim_max),
            main_products: DVector::zeros(dim_max),
            projected: DMatrix::zeros(n, dim_max),
            gram: DMatrix::zeros(dim_max, dim_max),
            main_gram: DMatrix::zeros(m, m),
            solve: DVector::zeros(m.max(dim_max)),
        }
    }
}

impl Planner {
    /// The initial planner state at a grasp state, with Δl set to Δl_d and every task in the
    /// stack (gains rising from 0 per (38)).
    pub fn initial_state(&self, grasp: &Grasp, start: &GraspState) -> PlannerState {
        let mut state = start.clone();
        self.set_compressions(&mut state, 0.0);
        let mut q_tilde = DVector::zeros(grasp.n_tilde());
        grasp.pack(&state, &mut q_tilde);
        PlannerState {
            t: 0.0,
            grasp: state,
            q_tilde_dot: DVector::zeros(q_tilde.len()),
            q_tilde,
            tasks: vec![TaskStatus::inserted_at_start(); self.tasks.len()],
            detached: vec![None; grasp.fingers.len()],
        }
    }

    /// One planner step: (39) at q̃_d(κ), the supervisor's removal (33) and reinsertion
    /// (37), then q̃_d(κ+1) = q̃_d(κ) + T q̃̇_d(κ) and the gains (38). Allocates nothing.
    pub fn step(
        &self,
        model: &Model,
        grasp: &Grasp,
        ws: &mut PlannerWorkspace,
        st: &mut PlannerState,
    ) -> Result<StepReport, PlannerError> {
        if self.pad_references.len() != grasp.fingers.len() {
            return Err(PlannerError::PadReferences {
                got: self.pad_references.len(),
                expected: grasp.fingers.len(),
            });
        }
        let mut report = StepReport::default();
        ws.kinematics.update(model, grasp, &st.grasp)?;
        self.check_charts(grasp, st)?;
        self.main_task_rhs(grasp, ws, st);
        self.evaluate_tasks(model, grasp, ws, st);
        report.cost = self.compose(model, grasp, ws, st, &mut report);
        let mut locked = false;
        while self.hazards.left_chart == OnHazard::Continue
            && self.lock_leaving_coordinates(grasp, ws, st, &mut report)
        {
            locked = true;
            self.scale_task_jacobians(ws);
            report.cost = self.compose(model, grasp, ws, st, &mut report);
        }

        // Layer 1 (32)-(35): remove the least compatible task if the next step would reach C̄
        // — and the cost is rising: a cost above C̄ that the current stack already brings down
        // (a start inside a constraint's margin) needs no task removed.
        let predicted = self.predicted_cost(model, grasp, ws, st, None)?;
        if predicted >= self.supervisor.remove_threshold && predicted > report.cost {
            if let Some(h) = self.least_compatible(ws, st) {
                st.tasks[h].in_stack = false;
                report.removed = Some(h + 2);
            }
        }
        // Layer 2 (36)-(37): once the system is safe (the next sample's predicted cost is at
        // or below C̲ too, so a reinsertion cannot be undone at the next step), reinsert, at
        // its old priority, a removed task whose own step keeps the cost at or below C̲.
        let safe = report.removed.is_none() && predicted <= self.supervisor.insert_threshold;
        for h in 0..self.tasks.len() {
            if !safe || st.tasks[h].in_stack {
                continue;
            }
            if self.predicted_cost(model, grasp, ws, st, Some(h))?
                <= self.supervisor.insert_threshold
            {
                st.tasks[h].in_stack = true;
                report.inserted = Some(h + 2);
                break;
            }
        }

        if !st.q_tilde_dot.iter().all(|x| x.is_finite()) {
            return Err(PlannerError::NonFinite {
                t: st.t,
                field: "joint and contact velocity q̃̇_d",
            });
        }
        st.q_tilde.axpy(self.period, &st.q_tilde_dot, 1.0);
        grasp.unpack(&st.q_tilde, &mut st.grasp);
        self.set_compressions(&mut st.grasp, st.t + self.period);
        if locked {
            for (c, w) in self.weights.iter().enumerate() {
                ws.w_inv_sqrt[c] = 1.0 / w.sqrt();
            }
        }
        for s in &mut st.tasks {
            s.advance(
                self.supervisor.transition_rate,
                self.supervisor.transition_profile,
                self.period,
            );
        }
        st.t += self.period;
        Ok(report)
    }

    /// Δl_i = Δl_d(t) for every finger: the state at t holds the pad reference of t.
    fn set_compressions(&self, state: &mut GraspState, t: f64) {
        for (dl, r) in state.delta_l.iter_mut().zip(&self.pad_references) {
            *dl = r.compression(t).0;
        }
    }

    fn check_charts(&self, grasp: &Grasp, st: &PlannerState) -> Result<(), PlannerError> {
        for (i, f) in grasp.fingers.iter().enumerate() {
            if !f.mask.slides() {
                continue;
            }
            if let Some(chart) = grasp.object.chart(f.chart) {
                let eta = &st.grasp.eta[i];
                let margin = chart
                    .domain()
                    .margin(&nalgebra::Vector2::new(eta[0], eta[1]));
                if margin.is_nan() || margin < 0.0 {
                    return Err(PlannerError::LeftChart {
                        t: st.t,
                        finger: f.name.clone(),
                        margin,
                    });
                }
            }
        }
        Ok(())
    }

    /// The degraded mode of `hazards.left_chart = "continue"`, an active set on the charts'
    /// bounds: every chart coordinate of a sliding contact that the composed step would carry
    /// past its chart's edge is locked for this step — its column weighted out of (39) (W^{-1/2}
    /// = 0 there, as an infinite weight), for [`Self::step`] to compose again. Returns whether it
    /// locked any; the first such finger in `report.held_at_edge`.
    fn lock_leaving_coordinates(
        &self,
        grasp: &Grasp,
        ws: &mut PlannerWorkspace,
        st: &PlannerState,
        report: &mut StepReport,
    ) -> bool {
        let mut locked = false;
        for (i, f) in grasp.fingers.iter().enumerate() {
            if !f.mask.slides() {
                continue;
            }
            let Some(chart) = grasp.object.chart(f.chart) else {
                continue;
            };
            let d = chart.domain();
            for (k, c) in grasp.free_columns(i) {
                let (lo, hi) = match k {
                    0 if !d.u_periodic => (d.u_min, d.u_max),
                    1 => (d.v_min, d.v_max),
                    _ => continue,
                };
                let next = st.grasp.eta[i][k] + self.period * st.q_tilde_dot[c];
                if ws.w_inv_sqrt[c] != 0.0 && !(lo..=hi).contains(&next) {
                    ws.w_inv_sqrt[c] = 0.0;
                    locked = true;
                    report.held_at_edge.get_or_insert(i);
                }
            }
        }
        locked
    }

    /// b = Gᵀ Γ̃(x̃_o) (ẋ̃_od + K_o ẽ_o) − J_Δl Δl̇_d of (26), and ẽ_o. The last term is zero
    /// in the paper (constant Δl_d); with a pad reference that moves it keeps the object where
    /// it is while the pad's length changes, by (23). A finger detached from the object (its
    /// stand-off done, [`PadReference::detach_time`]) keeps the object pose of its first step past
    /// the detachment ([`PlannerState::detached`]) with zero rate: it stays where it let go while
    /// the object moves on. Each finger's x_od goes to [`PlannerWorkspace::object_targets`].
    fn main_task_rhs(&self, grasp: &Grasp, ws: &mut PlannerWorkspace, st: &mut PlannerState) {
        let space = grasp.motion_space;
        let d = space.dim();
        let t = st.t;
        self.trajectory.sample(t, &mut ws.x_od, &mut ws.x_od_dot);
        let mut rate = [0.0f64; 6];
        for i in 0..grasp.fingers.len() {
            let (mut x_od, mut x_od_dot) = ([0.0; 6], [0.0; 6]);
            x_od[..d].copy_from_slice(&ws.x_od);
            x_od_dot[..d].copy_from_slice(&ws.x_od_dot);
            let past_detach = self.pad_references[i]
                .detach_time()
                .is_some_and(|detach| t > detach);
            if past_detach {
                x_od = *st.detached[i].get_or_insert(x_od);
                x_od_dot = [0.0; 6];
            }
            ws.object_targets[d * i..d * (i + 1)].copy_from_slice(&x_od[..d]);
            let x = &ws.kinematics.x_o.as_slice()[d * i..d * (i + 1)];
            space.pose_error(
                &x_od[..d],
                x,
                &mut ws.e_o.as_mut_slice()[d * i..d * (i + 1)],
            );
            let gamma = space.pose_rate_map(x);
            for (r, rate_r) in rate.iter_mut().enumerate().take(d) {
                *rate_r = x_od_dot[r] + self.object_gain * ws.e_o[d * i + r];
            }
            // v_i = Γ(x_oi) ẋ (planar Γ = I); then b_i = G_iᵀ v_i (the reduced block).
            let mut v = [0.0f64; 6];
            for r in 0..d {
                v[r] = (0..d).map(|c| gamma[(r, c)] * rate[c]).sum();
            }
            let pad_rate = self.pad_references[i].compression(t).1;
            let j_delta_l = &ws.kinematics.fingers[i].j_delta_l;
            for (r, &row) in space.twist_rows().iter().enumerate() {
                ws.b[d * i + r] = (0..d)
                    .map(|c| ws.kinematics.grasp_transpose[(d * i + r, d * i + c)] * v[c])
                    .sum::<f64>()
                    - j_delta_l[row] * pad_rate;
            }
        }
        // One period ahead: the object's x_od(t + T), a detached finger's kept pose.
        self.trajectory
            .sample(t + self.period, &mut ws.x_od, &mut ws.x_od_dot);
        for i in 0..grasp.fingers.len() {
            let target = &mut ws.predicted_targets[d * i..d * (i + 1)];
            match &st.detached[i] {
                Some(kept) => target.copy_from_slice(&kept[..d]),
                None => target.copy_from_slice(&ws.x_od),
            }
        }
    }

    fn evaluate_tasks(
        &self,
        model: &Model,
        grasp: &Grasp,
        ws: &mut PlannerWorkspace,
        st: &PlannerState,
    ) {
        let ctx = TaskContext {
            model,
            grasp,
            state: &st.grasp,
            kinematics: &ws.kinematics,
            object_targets: &ws.object_targets,
        };
        for (h, task) in self.tasks.iter().enumerate() {
            ws.jac[h].as_mut_slice().fill(0.0);
            task.evaluate(&ctx, ws.sigma[h].as_mut_slice(), &mut ws.jac[h]);
            for k in 0..task.dim() {
                ws.err[h][k] = task.desired()[k] - ws.sigma[h][k];
            }
        }
        self.scale_task_jacobians(ws);
    }

    /// Each task's W-scaled Jacobian `J_h W^{-1/2}` from its Jacobian, by rows.
    fn scale_task_jacobians(&self, ws: &mut PlannerWorkspace) {
        for h in 0..self.tasks.len() {
            scale_columns_by_rows(&ws.jac[h], ws.w_inv_sqrt.as_slice(), &mut ws.jac_scaled[h]);
        }
    }

    /// Composes q̃̇_d of (39) in W-scaled coordinates from the current stack; returns C_Σ.
    /// The main task's term is found in q̃'s coordinates; every term below it lies in the main
    /// task's null space, `N(J̃) = W^{-1/2} Z Zᵀ W^{1/2}`, and is composed in the p coordinates
    /// of Z, then mapped back once.
    fn compose(
        &self,
        model: &Model,
        grasp: &Grasp,
        ws: &mut PlannerWorkspace,
        st: &mut PlannerState,
        report: &mut StepReport,
    ) -> f64 {
        // Main task: ŷ = Ĵ⁺ b, Ĵ = J̃ W^{-1/2}, and the basis Z of N(Ĵ).
        ws.main.factorize(&ws.kinematics.j_tilde, &ws.w_inv_sqrt);
        if ws.main.min_ratio < SINGULAR_RATIO {
            report.singular = Some(MainTaskSingularity {
                ratio: ws.main.min_ratio,
                sigma_min: ws.main.smallest_singular_value(),
            });
        }
        if self.damping > 0.0 {
            self.damped_main_task(grasp, ws);
        } else {
            ws.main.solve(&ws.b, &mut ws.y);
        }
        let p = ws.main.nullity();
        ws.rows.clear(p);
        ws.null_sum.fill(0.0);
        // Secondary tasks (28): ρ_h N(J^A_h) J_h† K_h e_h (or its successive form), J^A_h the
        // main task and the tasks above h that are in the stack.
        for (h, task) in self.tasks.iter().enumerate() {
            let status = st.tasks[h];
            if !status.active() {
                continue;
            }
            let dim = task.dim();
            for k in 0..dim {
                ws.ke[k] = task.gain()[k] * ws.err[h][k];
            }
            reduce_task_rows(ws, h, dim);
            if status.in_stack && report.rankless_task.is_none() && has_no_rank_left(ws, dim, p) {
                report.rankless_task = Some(h + 2);
            }
            match self.priority {
                PriorityScheme::Augmented => {
                    own_pseudo_inverse_times(
                        &mut ws.task_rows,
                        &ws.jac_scaled[h],
                        dim,
                        &ws.ke,
                        &mut ws.u,
                    );
                    ws.main.reduce(ws.u.as_slice(), ws.null_term.as_mut_slice());
                    ws.rows.project_out(ws.null_term.as_mut_slice());
                }
                PriorityScheme::Successive => self.successive_term(ws, dim, p),
            }
            axpy(
                status.rho,
                ws.null_term.as_slice(),
                &mut ws.null_sum.as_mut_slice()[..p],
            );
            // The task's rows enter the projectors below it with its gain ρ_h, so the tasks
            // below and the constraint term see it fade in and out as smoothly as (38) makes
            // its own term (a task in the stack at full gain projects exactly).
            for k in 0..dim {
                ws.rows.add_row(
                    &ws.reduced.as_slice()[k * ws.reduced.nrows()..],
                    ws.reduced_norms[k],
                    self.task_damping,
                    status.rho,
                );
            }
        }
        // Constraints (31): −k_∇ N(J^A_{m+1}) ∇C_Σᵀ, i.e. −k_∇ P W^{1/2} ∇C_Σ when scaled.
        let cost = self.constraint_gradient(
            model,
            grasp,
            &ws.kinematics,
            &st.grasp,
            &ws.object_targets,
            &mut ws.grad,
        );
        let u = ws.u.as_mut_slice().iter_mut();
        for ((u, w), g) in u.zip(ws.w_sqrt.as_slice()).zip(ws.grad.as_slice()) {
            *u = w * g;
        }
        ws.main.reduce(ws.u.as_slice(), ws.null_term.as_mut_slice());
        ws.rows.project_out(ws.null_term.as_mut_slice());
        axpy(
            -self.constraint_gain,
            ws.null_term.as_slice(),
            &mut ws.null_sum.as_mut_slice()[..p],
        );
        ws.main
            .expand_add(&ws.null_sum.as_slice()[..p], ws.y.as_mut_slice());
        let v = st.q_tilde_dot.as_mut_slice().iter_mut();
        for ((v, w), y) in v.zip(ws.w_inv_sqrt.as_slice()).zip(ws.y.as_slice()) {
            *v = w * y;
        }
        cost
    }

    /// The main task's damped term `ŷ = Ĵᵀ(ĴĴᵀ + λ²I)⁻¹ b`, into `ws.y`.
    fn damped_main_task(&self, grasp: &Grasp, ws: &mut PlannerWorkspace) {
        let m = grasp.task_rows();
        let j = &ws.kinematics.j_tilde;
        for r in 0..m {
            for c in 0..j.ncols() {
                ws.j_scaled_t[(c, r)] = j[(r, c)] * ws.w_inv_sqrt[c];
            }
        }
        damped_rows_solve(
            &ws.j_scaled_t,
            m,
            j.ncols(),
            &ws.b,
            self.damping,
            &mut ws.main_gram,
            &mut ws.solve,
            ws.y.as_mut_slice(),
        );
    }

    /// The successive scheme's term of one task, into `ws.null_term`:
    /// `(Ĵ_h P)ᵀ (Ĵ_h P (Ĵ_h P)ᵀ + λ_t² I)⁻¹ (K e − Ĵ_h ŷ)`, P the projector of everything
    /// above (in the coordinates of Z), ŷ the sum of the terms above.
    fn successive_term(&self, ws: &mut PlannerWorkspace, dim: usize, p: usize) {
        let stride = ws.reduced.nrows();
        for k in 0..dim {
            let x = &ws.reduced.as_slice()[k * stride..k * stride + p];
            // Ĵ_h ŷ = x · ŷ_main + (Zᵀx) · (the terms in Z's coordinates).
            ws.ke[k] -= ws.main_products[k] + dot(x, ws.null_sum.as_slice());
            let a = &mut ws.projected.as_mut_slice()[k * stride..k * stride + p];
            a.copy_from_slice(x);
            ws.rows.project_out(a);
        }
        damped_rows_solve(
            &ws.projected,
            dim,
            p,
            &ws.ke,
            self.task_damping,
            &mut ws.gram,
            &mut ws.solve,
            ws.null_term.as_mut_slice(),
        );
    }

    /// C_Σ and ∇C_Σ (30) at a state.
    fn constraint_gradient(
        &self,
        model: &Model,
        grasp: &Grasp,
        kinematics: &GraspKinematics,
        state: &GraspState,
        object_targets: &[f64],
        grad: &mut DVector<f64>,
    ) -> f64 {
        let ctx = TaskContext {
            model,
            grasp,
            state,
            kinematics,
            object_targets,
        };
        grad.as_mut_slice().fill(0.0);
        let mut cost = 0.0;
        for c in &self.constraints {
            cost += c.weight() * c.add_gradient(&ctx, c.weight(), grad);
        }
        cost
    }

    /// C_Σ at the state predicted by (32) (`task = None`: q̃ + T q̃̇) or by (36)
    /// (`Some(h)`: q̃ + J_h† e_h).
    fn predicted_cost(
        &self,
        model: &Model,
        grasp: &Grasp,
        ws: &mut PlannerWorkspace,
        st: &PlannerState,
        task: Option<usize>,
    ) -> Result<f64, PlannerError> {
        match task {
            None => ws.u.copy_from(&st.q_tilde_dot),
            Some(h) => {
                let dim = self.tasks[h].dim();
                own_pseudo_inverse_times(
                    &mut ws.task_rows,
                    &ws.jac_scaled[h],
                    dim,
                    &ws.err[h],
                    &mut ws.u,
                );
                for c in 0..ws.u.len() {
                    ws.u[c] *= ws.w_inv_sqrt[c];
                }
            }
        }
        let step = if task.is_none() { self.period } else { 1.0 };
        ws.predicted.copy_from(&st.grasp);
        // Unpack q̃ + step·u without allocating: reuse y as the packed buffer.
        ws.y.copy_from(&st.q_tilde);
        ws.y.axpy(step, &ws.u, 1.0);
        grasp.unpack(&ws.y, &mut ws.predicted);
        if self.constraints.iter().any(|c| c.reads_finger_frames()) {
            ws.prediction
                .update_finger_frames(model, grasp, &ws.predicted)?;
        }
        let ctx = TaskContext {
            model,
            grasp,
            state: &ws.predicted,
            kinematics: &ws.prediction,
            object_targets: &ws.predicted_targets,
        };
        Ok(self
            .constraints
            .iter()
            .map(|c| c.weight() * c.cost(&ctx))
            .sum())
    }

    /// The task in the stack with the largest compatibility metric (35),
    /// M_h = ‖∇C_Σ J_h†‖ (the current gradient, in ws.grad); none if every M_h vanishes (no
    /// task works against the constraints, so removing one would not help).
    fn least_compatible(&self, ws: &mut PlannerWorkspace, st: &PlannerState) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (h, task) in self.tasks.iter().enumerate() {
            if !st.tasks[h].in_stack {
                continue;
            }
            // ∇C J_h† e_k = (W^{-1/2} ∇C) · (Ĵ_h⁺ e_k) for each column k.
            let mut sq = 0.0;
            for k in 0..task.dim() {
                ws.ke.fill(0.0);
                ws.ke[k] = 1.0;
                own_pseudo_inverse_times(
                    &mut ws.task_rows,
                    &ws.jac_scaled[h],
                    task.dim(),
                    &ws.ke,
                    &mut ws.u,
                );
                let dot: f64 = (0..ws.u.len())
                    .map(|c| ws.grad[c] * ws.w_inv_sqrt[c] * ws.u[c])
                    .sum();
                sq += dot * dot;
            }
            let metric = sq.sqrt();
            if best.is_none_or(|(_, m)| metric > m) {
                best = Some((h, metric));
            }
        }
        best.filter(|(_, m)| *m > 1e-12).map(|(h, _)| h)
    }
}

/// out = (J · diag(s))ᵀ (column scaling, stored by rows: `out` is J's transpose in shape).
fn scale_columns_by_rows(j: &DMatrix<f64>, s: &[f64], out: &mut DMatrix<f64>) {
    let (dim, j) = (j.nrows(), j.as_slice());
    for (k, row) in out.as_mut_slice().chunks_exact_mut(s.len()).enumerate() {
        for (c, (d, sc)) in row.iter_mut().zip(s).enumerate() {
            *d = j[c * dim + k] * sc;
        }
    }
}

/// Task h's W-scaled rows x_k in the coordinates of Z (`ws.reduced`), with ‖x_k‖ and
/// x_k · ŷ, ŷ the main task's term (`ws.y` as [`Planner::compose`] leaves it then).
fn reduce_task_rows(ws: &mut PlannerWorkspace, h: usize, dim: usize) {
    let stride = ws.reduced.nrows();
    let rows = ws.jac_scaled[h].as_slice().chunks_exact(ws.y.len());
    let reduced = ws.reduced.as_mut_slice().chunks_exact_mut(stride);
    for (k, (x, out)) in rows.zip(reduced).enumerate().take(dim) {
        ws.reduced_norms[k] = dot(x, x).sqrt();
        ws.main_products[k] = dot(x, ws.y.as_slice());
        ws.main.reduce(x, out);
    }
}

/// Whether the task just reduced by [`reduce_task_rows`] has something to do (K e ≠ 0 in
/// `ws.ke`) and none of its rows keeps a part in N(J̃) above [`RANK_TOLERANCE`] of its norm (a
/// zero Jacobian, or rows the main task's already span).
fn has_no_rank_left(ws: &PlannerWorkspace, dim: usize, p: usize) -> bool {
    let stride = ws.reduced.nrows();
    let reduced = ws.reduced.as_slice();
    (0..dim).any(|k| ws.ke[k] != 0.0)
        && (0..dim).all(|k| {
            let r = &reduced[k * stride..k * stride + p];
            dot(r, r).sqrt() <= RANK_TOLERANCE * ws.reduced_norms[k]
        })
}

/// u = Ĵ⁺ v for a task's own W-scaled Jacobian (its first `dim` rows, held by rows as
/// [`PlannerWorkspace`]'s `jac_scaled`), rank-robust.
fn own_pseudo_inverse_times(
    rows: &mut RowSpace,
    j_by_rows: &DMatrix<f64>,
    dim: usize,
    v: &DVector<f64>,
    u: &mut DVector<f64>,
) {
    rows.clear(j_by_rows.nrows());
    rows.add_columns_as_rows(j_by_rows, dim, true, 0.0, 1.0);
    rows.solve_first_block(v, u);
}

/// u = Aᵀ(AAᵀ + λ²I)⁻¹ r for the `dim` rows of A held as the columns of `at` (their first
/// `len` entries; u has `len`), the damped least-squares solution (the main task's damped
/// option, and the successive scheme's task step), by an in-place LDLᵀ factorization of the
/// Gram matrix (allocation-free, no square roots; `x` is scratch of at least `dim`). A row
/// whose pivot vanishes is dropped; no row left gives u = 0.
#[allow(clippy::too_many_arguments)]
fn damped_rows_solve(
    at: &DMatrix<f64>,
    dim: usize,
    len: usize,
    r: &DVector<f64>,
    lambda: f64,
    gram: &mut DMatrix<f64>,
    x: &mut DVector<f64>,
    u: &mut [f64],
) {
    let stride = at.nrows();
    let row = |i: usize| &at.as_slice()[i * stride..i * stride + len];
    // G (dim × dim) in `gram`'s column-major storage, entry (i, k) at `ik(i, k)`.
    let gs = gram.nrows();
    let ik = |i: usize, k: usize| i + k * gs;
    let g = gram.as_mut_slice();
    for i in 0..dim {
        for k in 0..=i {
            g[ik(i, k)] = dot(row(i), row(k)) + if i == k { lambda * lambda } else { 0.0 };
        }
    }
    // G = L D Lᵀ, L unit lower triangular: the lower triangle holds E = L D (E_jk = L_jk D_k,
    // k < j), the diagonal 1/D_jj; a zero there marks a dropped row.
    let max_diag = (0..dim)
        .map(|j| g[ik(j, j)])
        .fold(f64::MIN_POSITIVE, f64::max);
    for j in 0..dim {
        for k in 0..j {
            let mut e = g[ik(j, k)];
            for l in 0..k {
                e -= g[ik(j, l)] * g[ik(k, l)] * g[ik(l, l)];
            }
            g[ik(j, k)] = e;
        }
        let mut d = g[ik(j, j)];
        for k in 0..j {
            d -= g[ik(j, k)] * g[ik(j, k)] * g[ik(k, k)];
        }
        // A pivot below 1e-12 of the largest diagonal is a dependent row: dropped.
        g[ik(j, j)] = if d > 1e-12 * max_diag { 1.0 / d } else { 0.0 };
    }
    // Solve L z = r, then Lᵀ x = D⁻¹ z, in `x` (a dropped row's entry is 0).
    let x = &mut x.as_mut_slice()[..dim];
    for i in 0..dim {
        let mut s = r[i];
        for k in 0..i {
            s -= g[ik(i, k)] * g[ik(k, k)] * x[k];
        }
        x[i] = s;
    }
    for i in (0..dim).rev() {
        let mut s = x[i];
        for k in i + 1..dim {
            s -= g[ik(k, i)] * x[k];
        }
        x[i] = s * g[ik(i, i)];
    }
    let u = &mut u[..len];
    u.fill(0.0);
    for (i, xi) in x.iter().enumerate() {
        axpy(*xi, row(i), u);
    }
}
