//! The case study's claims (`../shared/CASE-STUDY.md`, Figs. 5-10) evaluated on a run's
//! recorded time history: one definition shared by the tests and the report, so the report's
//! table says what the tests assert.

use crate::contact::PadReference;
use crate::model::JointLimits;
use crate::planner::StackEvent;
use crate::record::TimeSeries;
use crate::scenario::file::TaskSection;
use crate::scenario::Scenario;
use crate::sim::closed_loop::ClosedLoopRecord;
use crate::sim::SimEvent;

/// One claim of the paper, checked on a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The figure it belongs to ("Fig. 5", "Fig. 6(a)", ...).
    pub figure: &'static str,
    /// What the paper shows, as the test states it.
    pub statement: String,
    /// What this run measured.
    pub measured: String,
    /// Whether the run meets it.
    pub pass: bool,
}

/// Numbers the claims need besides the time history.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimSettings {
    /// Desired manipulabilities w_di of the manipulability task.
    pub desired_manipulability: Vec<f64>,
    /// Each joint's mechanical range and effort, in the model's order.
    pub joints: Vec<JointLimits>,
    /// Smallest tip-to-tip distance allowed (m).
    pub clearance: f64,
    /// Desired normal forces f_d per finger (N; their magnitudes are used).
    pub desired_forces: Vec<f64>,
    /// A hand-to-hand passing's schedule, if the scenario has one (then its claims are checked
    /// too).
    pub passing: Option<PassingSettings>,
    /// Which of the case study's secondary tasks the scenario's stack has: the claims of
    /// Figs. 6(a), 6(d) and 6(e) are about them, and are left out of a run without them.
    pub tasks: CaseStudyTasks,
}

/// The case study's secondary tasks a scenario has (see [`ClaimSettings::tasks`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CaseStudyTasks {
    /// The stack is the case study's: equilibrium, symmetric placement, manipulability, in
    /// this priority order (Fig. 6(a) names them as tasks 2, 3 and 4).
    pub stack: bool,
    /// A frictionless-equilibrium task with the moment residual ε_m (Fig. 6(d)).
    pub moment: bool,
    /// A symmetric-placement task (Fig. 6(e)).
    pub symmetric: bool,
}

impl CaseStudyTasks {
    /// The tasks of a scenario's `[[planner.tasks]]`.
    fn of(tasks: &[TaskSection]) -> Self {
        Self {
            stack: matches!(
                tasks,
                [
                    TaskSection::FrictionlessEquilibrium { .. },
                    TaskSection::SymmetricPlacement { .. },
                    TaskSection::Manipulability { .. },
                ]
            ),
            moment: tasks.iter().any(|t| {
                matches!(t, TaskSection::FrictionlessEquilibrium { residuals, .. }
                    if residuals.iter().any(|r| r == "moment"))
            }),
            symmetric: tasks
                .iter()
                .any(|t| matches!(t, TaskSection::SymmetricPlacement { .. })),
        }
    }
}

/// What the claims of a hand-to-hand passing read from the scenario's pad references.
#[derive(Debug, Clone, PartialEq)]
pub struct PassingSettings {
    /// When the passing starts: the first knot of any force or stand-off schedule (s).
    pub start: f64,
    /// Per finger: its name, when it starts to let go (`None`: it holds on) and its final
    /// |f_d| (N).
    pub fingers: Vec<(String, Option<f64>, f64)>,
}

impl PassingSettings {
    /// The passing of `scenario`, if any of its pad references changes over time.
    pub fn of(scenario: &Scenario) -> Option<Self> {
        let refs = &scenario.pad_references;
        let start = refs
            .iter()
            .filter_map(PadReference::start_time)
            .reduce(f64::min)?;
        Some(Self {
            start,
            fingers: scenario
                .grasp
                .fingers
                .iter()
                .zip(refs)
                .map(|(f, r)| {
                    (
                        f.name.clone(),
                        r.release_time(),
                        r.force.final_value().abs(),
                    )
                })
                .collect(),
        })
    }
}

impl ClaimSettings {
    /// The case study's numbers.
    pub fn paper() -> Self {
        Self {
            desired_manipulability: vec![1.80, 1.30, 1.80, 1.30],
            joints: vec![
                JointLimits {
                    lower: -1.74,
                    upper: 1.74,
                    effort: 1.5,
                    velocity: 6.0,
                };
                14
            ],
            clearance: 0.02,
            desired_forces: vec![2.0, -2.0, 0.2, -0.2],
            passing: None,
            tasks: CaseStudyTasks {
                stack: true,
                moment: true,
                symmetric: true,
            },
        }
    }

    /// The claims' numbers from `scenario` itself: its w_d (of a manipulability task), its
    /// robot's joint ranges and efforts, its physical clearance (the paper's 0.02 m if it sets
    /// none), its f_d (on a passing, each finger's final f_d, or the force it let go from) and its
    /// passing, and which of the case study's tasks it has. For the case study they are the
    /// paper's numbers.
    pub fn for_scenario(scenario: &Scenario) -> Self {
        let paper = Self::paper();
        let planner = scenario.file.planner.as_ref();
        let desired_manipulability = planner
            .into_iter()
            .flat_map(|p| &p.tasks)
            .find_map(|t| match t {
                TaskSection::Manipulability { desired, .. } => Some(desired.clone()),
                _ => None,
            })
            .unwrap_or_default();
        Self {
            desired_manipulability,
            joints: scenario.model.joints.iter().map(|j| j.limits).collect(),
            clearance: planner
                .and_then(|p| p.physical_clearance)
                .unwrap_or(paper.clearance),
            desired_forces: scenario
                .pad_references
                .iter()
                .map(PadReference::reference_force)
                .collect(),
            passing: PassingSettings::of(scenario),
            tasks: CaseStudyTasks::of(planner.map_or(&[][..], |p| &p.tasks)),
        }
    }
}

struct Columns<'a>(&'a TimeSeries);

impl Columns<'_> {
    fn get(&self, name: &str) -> Option<Vec<f64>> {
        self.0.column(name)
    }
    fn last(&self, name: &str) -> Option<f64> {
        self.0.last(name)
    }
    fn peak(&self, name: &str) -> Option<(usize, f64)> {
        let c = self.get(name)?;
        c.iter()
            .enumerate()
            .fold(None, |b: Option<(usize, f64)>, (i, x)| match b {
                Some((_, m)) if *x <= m => b,
                _ => Some((i, *x)),
            })
    }
    fn abs_max(&self, name: &str) -> Option<f64> {
        Some(self.get(name)?.iter().map(|x| x.abs()).fold(0.0, f64::max))
    }
}

fn claim(
    figure: &'static str,
    statement: impl Into<String>,
    measured: String,
    pass: bool,
) -> Claim {
    Claim {
        figure,
        statement: statement.into(),
        measured,
        pass,
    }
}

/// The planner's claims (Figs. 5, 6, no constraint violated) on a planner history (the
/// columns of `ambidex run --planner-only`). Claims whose columns are missing, or about a task
/// the scenario does not have ([`ClaimSettings::tasks`]), are left out.
pub fn planner_claims(
    series: &TimeSeries,
    events: &[StackEvent],
    settings: &ClaimSettings,
) -> Vec<Claim> {
    let c = Columns(series);
    let mut out = Vec::new();
    let fingers = (1..)
        .take_while(|i| c.get(&format!("obj_err_pos_{i}")).is_some())
        .count();
    if fingers > 0 {
        let worst_end = (1..=fingers)
            .flat_map(|i| [format!("obj_err_pos_{i}"), format!("obj_err_ori_{i}")])
            .filter_map(|n| c.last(&n))
            .fold(0.0, f64::max);
        let worst_peak = (1..=fingers)
            .flat_map(|i| [format!("obj_err_pos_{i}"), format!("obj_err_ori_{i}")])
            .filter_map(|n| c.abs_max(&n))
            .fold(0.0, f64::max);
        out.push(claim(
            "Fig. 5",
            "every extended finger's object pose error stays small (< 1e-4) and ends below 1e-6 m and 1e-6 rad",
            format!("peak {worst_peak:.2e}, final {worst_end:.2e}"),
            worst_peak < 1e-4 && worst_end < 1e-6,
        ));
    }
    let removed = |h: usize| events.iter().filter(|e| e.task == h && e.removed).count();
    let inserted = |h: usize| events.iter().filter(|e| e.task == h && !e.removed).count();
    if c.get("stack_2").is_some() && settings.tasks.stack {
        let list: Vec<String> = events
            .iter()
            .map(|e| {
                format!(
                    "{}{}@{:.3}s",
                    if e.removed { "-" } else { "+" },
                    e.task,
                    e.t
                )
            })
            .collect();
        let list = if list.is_empty() {
            "no stack change".into()
        } else {
            list.join(" ")
        };
        let reinserted = (2..=4).all(|h| inserted(h) == removed(h));
        out.push(claim(
            "Fig. 6(a)",
            "the main task is never removed; secondary tasks are removed as a constraint nears violation (its cost positive) and all reinserted",
            list.clone(),
            !events.is_empty() && reinserted && removals_under_a_constraint(&c, events),
        ));
        out.push(claim(
            "Fig. 6(a) pattern",
            "tasks 2 and 4 are removed and reinserted, task 3 never removed",
            list,
            removed(2) >= 1 && removed(4) >= 1 && removed(3) == 0 && reinserted,
        ));
    }
    if let (Some((k, peak)), Some(first), Some(end)) = (
        c.peak("cost_joint_limits"),
        c.get("cost_joint_limits").and_then(|v| v.first().copied()),
        c.last("cost_joint_limits"),
    ) {
        out.push(claim(
            "Fig. 6(b)",
            "the joint-limit cost first rises, then returns below 1e-3 of its peak",
            format!("{first:.2e} at start, peak {peak:.2e} at sample {k}, final {end:.2e}"),
            peak > first && k > 0 && end < 1e-3 * peak,
        ));
    }
    if let (Some((k, peak)), Some(first), Some(end)) = (
        c.peak("cost_collision"),
        c.get("cost_collision").and_then(|v| v.first().copied()),
        c.last("cost_collision"),
    ) {
        out.push(claim(
            "Fig. 6(c)",
            "the collision cost first rises, then returns below 1e-3 of its peak",
            format!("{first:.2e} at start, peak {peak:.2e} at sample {k}, final {end:.2e}"),
            peak > first && k > 0 && end < 1e-3 * peak,
        ));
    }
    if let (Some(v), Some(end), true) = (c.get("eps_m"), c.last("eps_m"), settings.tasks.moment) {
        let first = v.first().copied().unwrap_or(0.0);
        out.push(claim(
            "Fig. 6(d)",
            "the moment residual ε_m converges (final below 1e-3 of its initial value)",
            format!("{first:.2e} → {end:.2e}"),
            end < 1e-3 * first,
        ));
    }
    if let (Some(a), Some(b), true) = (
        c.last("sigma_s3"),
        c.last("sigma_s4"),
        settings.tasks.symmetric,
    ) {
        out.push(claim(
            "Fig. 6(e)",
            "σ_s3 and σ_s4 converge to zero (below 0.5 mm)",
            format!("{a:.2e} m, {b:.2e} m"),
            a < 5e-4 && b < 5e-4,
        ));
    }
    let w: Vec<(f64, f64)> = settings
        .desired_manipulability
        .iter()
        .enumerate()
        .filter_map(|(i, wd)| c.last(&format!("w_{}", i + 1)).map(|w| (w, *wd)))
        .collect();
    if !w.is_empty() {
        out.push(claim(
            "Fig. 6(f)",
            "every manipulability w_i ends at or above its desired w_di (within 0.01)",
            w.iter()
                .map(|(w, wd)| format!("{w:.3}/{wd:.2}"))
                .collect::<Vec<_>>()
                .join(", "),
            w.iter().all(|(w, wd)| *w >= wd - 0.01),
        ));
    }
    if let (Some(min_d), Some((range, measured, within))) = (
        c.get("min_finger_distance")
            .map(|v| v.iter().copied().fold(f64::INFINITY, f64::min)),
        joint_range_check(&c, "q", &settings.joints),
    ) {
        out.push(claim(
            "no violation",
            format!(
                "no joint passes {range}, tips never closer than {} m",
                settings.clearance
            ),
            format!("{measured}, min tip distance {min_d:.4} m"),
            within && min_d > settings.clearance,
        ));
    }
    out
}

/// Whether every removal in `events` happened where a constraint cost (the `cost_*` columns, at
/// the removal's sample, or the first recorded after it) was positive: the supervisor (32)-(35)
/// removed the task because a constraint was about to be violated.
fn removals_under_a_constraint(c: &Columns, events: &[StackEvent]) -> bool {
    let Some(t) = c.get("t") else {
        return false;
    };
    let costs: Vec<Vec<f64>> =
        c.0.columns()
            .iter()
            .filter(|n| n.starts_with("cost_"))
            .filter_map(|n| c.get(n))
            .collect();
    events.iter().filter(|e| e.removed).all(|e| {
        t.iter()
            .position(|x| *x >= e.t - 1e-9)
            .is_some_and(|k| costs.iter().any(|v| v[k] > 0.0))
    })
}

/// Whether the recorded joints `{prefix}_1`, `{prefix}_2`, ... stay inside their mechanical
/// ranges: (what the range is, what was measured, whether they do), or `None` without such
/// columns. One symmetric range shared by every joint (the case study's ±1.74 rad) is checked
/// on max |q|; otherwise each joint against its own, on the smallest margin.
fn joint_range_check(
    c: &Columns,
    prefix: &str,
    joints: &[JointLimits],
) -> Option<(String, String, bool)> {
    let columns: Vec<Vec<f64>> = (1..=joints.len())
        .map_while(|j| c.get(&format!("{prefix}_{j}")))
        .collect();
    let bounded = |l: &JointLimits| l.lower.is_finite() || l.upper.is_finite();
    if columns.is_empty() || !joints.iter().any(bounded) {
        return None;
    }
    let limit = joints[0].upper;
    if joints.iter().all(|l| l.upper == limit && l.lower == -limit) {
        let q_max = columns
            .iter()
            .flatten()
            .fold(0.0_f64, |m, q| m.max(q.abs()));
        return Some((
            format!("±{limit} rad"),
            format!("max |q| {q_max:.3} rad"),
            q_max < limit,
        ));
    }
    let (margin, joint) = columns
        .iter()
        .zip(joints)
        .enumerate()
        .filter(|(_, (_, l))| bounded(l))
        .map(|(j, (q, l))| {
            let m = q
                .iter()
                .fold(f64::INFINITY, |m, q| m.min(q - l.lower).min(l.upper - q));
            (m, j + 1)
        })
        .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
    Some((
        "its own mechanical range (the model's limits)".into(),
        format!("smallest margin {margin:.3} (rad or m, joint {joint})"),
        margin > 0.0,
    ))
}

/// Every claim of a closed-loop run: the planner's (Figs. 5-6) on the plan its online planner
/// made, then the closed loop's (Figs. 7-9).
pub fn run_claims(record: &ClosedLoopRecord, settings: &ClaimSettings) -> Vec<Claim> {
    let mut claims = planner_claims(&record.series, &record.stack_events, settings);
    claims.extend(closed_loop_claims(
        &record.series,
        record.contact_breaks.len(),
        record.saturated_steps,
        settings,
    ));
    if let Some(passing) = &settings.passing {
        claims.extend(passing_claims(record, passing));
    }
    claims
}

/// The claims of a hand-to-hand passing (with Fig. 8's "every contact holds", which counts the
/// contacts lost except the planned releases): each releasing finger lets go and stays off,
/// the holding fingers reach their final forces, and the object keeps to its planned pose
/// x_od(t) as well as it did when the passing began.
pub fn passing_claims(record: &ClosedLoopRecord, passing: &PassingSettings) -> Vec<Claim> {
    let c = Columns(&record.series);
    let mut out = vec![
        release_claim(record, passing),
        holding_force_claim(&c, passing),
    ];
    out.extend(held_object_claim(&c, passing));
    out
}

/// Each releasing finger's contact is lost as its release (the first in `record.releases`) and
/// never made again.
fn release_claim(record: &ClosedLoopRecord, passing: &PassingSettings) -> Claim {
    let mut measured = Vec::new();
    let mut pass = true;
    for (i, (name, release, _)) in passing.fingers.iter().enumerate() {
        if release.is_none() {
            continue;
        }
        let first_loss = record
            .releases
            .iter()
            .find(|b| &b.finger == name)
            .map(|b| b.t);
        let touched_again = first_loss.is_some_and(|lost| {
            record
                .contact_events
                .iter()
                .any(|e| matches!(e, SimEvent::Made { finger, t } if *finger == i && *t > lost))
        });
        measured.push(match first_loss {
            Some(t) if touched_again => format!("{name} off at {t:.3} s, touched again"),
            Some(t) => format!("{name} off at {t:.3} s"),
            None => format!("{name} never let go"),
        });
        pass &= first_loss.is_some() && !touched_again;
    }
    claim(
        "Passing",
        "each releasing finger lets go once its force is unloaded and does not touch again",
        measured.join("; "),
        pass,
    )
}

/// The fingers that hold on reach their final f_d; not met when none holds on.
fn holding_force_claim(c: &Columns, passing: &PassingSettings) -> Claim {
    let holding: Vec<(usize, f64)> = passing
        .fingers
        .iter()
        .enumerate()
        .filter(|(_, (_, release, _))| release.is_none())
        .map(|(i, (_, _, fd))| (i, *fd))
        .collect();
    let statement = "the holding fingers' normal-force errors over the last 0.5 s are below 5 % of their final |f_d|";
    force_error_claim(c, "Passing", statement, &holding)
        .unwrap_or_else(|| claim("Passing", statement, "no finger holds on".into(), false))
}

/// From the start of the passing the simulated object's error against the planned pose x_od(t)
/// grows less than 1 mm and 0.01 rad (held, or carried on by the taking hand); `None` without
/// the object's columns (a plan alone).
fn held_object_claim(c: &Columns, passing: &PassingSettings) -> Option<Claim> {
    let t = c.get("t").unwrap_or_default();
    let since_start = |name: &str| -> Vec<f64> {
        c.get(name)
            .unwrap_or_default()
            .into_iter()
            .zip(&t)
            .filter(|(_, ti)| **ti >= passing.start)
            .map(|(x, _)| x)
            .collect()
    };
    let pos = since_start("obj_sim_err_pos");
    let ori = since_start("obj_sim_err_ori");
    if pos.is_empty() || ori.is_empty() {
        return None;
    }
    let grown = |v: &[f64]| v.iter().map(|e| e - v[0]).fold(0.0, f64::max);
    let (moved, turned) = (grown(&pos), grown(&ori));
    Some(claim(
        "Passing",
        "the object stays held: from the start of the passing its pose error (against the planned x_od(t)) grows < 1 mm and < 0.01 rad",
        format!("position error +{moved:.2e} m, orientation error +{turned:.2e} rad"),
        moved < 1e-3 && turned < 0.01,
    ))
}

/// The claim that each listed finger's normal-force error `force_err_{i+1}` over the last 0.5 s
/// is below 5 % of its |f_d|, over the fingers whose column the history has; `None` when it has
/// none of them.
fn force_error_claim(
    c: &Columns,
    figure: &'static str,
    statement: &str,
    fingers: &[(usize, f64)],
) -> Option<Claim> {
    let t = c.get("t").unwrap_or_default();
    let t_end = t.last().copied().unwrap_or(0.0);
    let errs: Vec<(f64, f64)> = fingers
        .iter()
        .filter_map(|(i, fd)| {
            let column = c.get(&format!("force_err_{}", i + 1))?;
            let worst = column
                .iter()
                .zip(&t)
                .filter(|(_, ti)| **ti >= t_end - 0.5)
                .map(|(x, _)| x.abs())
                .fold(0.0, f64::max);
            Some((worst, fd.abs()))
        })
        .collect();
    if errs.is_empty() {
        return None;
    }
    // A finger with f_d = 0 is measured in newtons against 5 % of the grasp's largest f_d.
    let largest = errs.iter().map(|(_, fd)| *fd).fold(0.0, f64::max);
    let scale = |fd: f64| if fd > 0.0 { fd } else { largest };
    let statement = if errs.iter().any(|(_, fd)| *fd == 0.0) {
        format!("{statement} (a finger with f_d = 0: below 5 % of the largest |f_d|)")
    } else {
        statement.to_string()
    };
    Some(claim(
        figure,
        statement,
        errs.iter()
            .map(|(e, fd)| {
                if *fd > 0.0 {
                    format!("{:.1}%", 100.0 * e / fd)
                } else {
                    format!("{e:.3} N (f_d = 0)")
                }
            })
            .collect::<Vec<_>>()
            .join(", "),
        errs.iter().all(|(e, fd)| *e < 0.05 * scale(*fd)),
    ))
}

/// The closed loop's claims (Figs. 7-9) on a closed-loop history.
pub fn closed_loop_claims(
    series: &TimeSeries,
    contact_breaks: usize,
    saturated_steps: usize,
    settings: &ClaimSettings,
) -> Vec<Claim> {
    let c = Columns(series);
    let mut out = Vec::new();
    let t = c.get("t").unwrap_or_default();
    let t_end = t.last().copied().unwrap_or(0.0);
    let tail = |name: &str| -> Option<Vec<f64>> {
        let v = c.get(name)?;
        Some(
            v.iter()
                .zip(&t)
                .filter(|(_, ti)| **ti >= t_end - 0.5)
                .map(|(x, _)| *x)
                .collect(),
        )
    };
    out.push(claim(
        "Fig. 8",
        if settings.passing.is_some() {
            "every contact holds for the whole task (planned releases apart)"
        } else {
            "every contact holds for the whole task"
        },
        format!("{contact_breaks} contact breaks"),
        contact_breaks == 0,
    ));
    let fingers: Vec<(usize, f64)> = settings
        .desired_forces
        .iter()
        .copied()
        .enumerate()
        .collect();
    out.extend(force_error_claim(
        &c,
        "Fig. 8",
        "every normal-force error over the last 0.5 s is below 5 % of |f_d|",
        &fingers,
    ));
    if let (Some(pos), Some(ori)) = (tail("obj_sim_err_pos"), tail("obj_sim_err_ori")) {
        let spread = |v: &[f64]| {
            let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min = v.iter().copied().fold(f64::INFINITY, f64::min);
            (max - min, max)
        };
        let (dp, p) = spread(&pos);
        let (da, a) = spread(&ori);
        out.push(claim(
            "Fig. 7",
            "the object pose error settles to a small constant offset (last 0.5 s: varies by < 10 % of its size, below 5 mm and 0.05 rad)",
            format!("{p:.2e} m (±{dp:.1e}), {a:.2e} rad (±{da:.1e})"),
            p < 5e-3 && a < 0.05 && dp <= 0.1 * p.max(1e-9) && da <= 0.1 * a.max(1e-9),
        ));
    }
    out.extend(torque_claim(&c, &settings.joints, saturated_steps));
    if let Some((range, measured, within)) = joint_range_check(&c, "q_sim", &settings.joints) {
        out.push(claim(
            "no violation",
            format!("no simulated joint passes {range}"),
            measured,
            within,
        ));
    }
    out
}

/// Fig. 9: the applied torques within the actuators' efforts: one effort shared by every joint
/// (the case study's AX-12 servos, 1.5 N m) on max |τ|, otherwise each joint against its own
/// (joints without a finite effort are not checked). The applied torques cannot exceed a
/// controller's torque limit, so a command the limit clipped (`saturated_steps` control steps)
/// fails the claim too.
fn torque_claim(c: &Columns, joints: &[JointLimits], saturated_steps: usize) -> Option<Claim> {
    let mut claim = efforts_claim(c, joints)?;
    if saturated_steps > 0 {
        claim.measured = format!(
            "{}; the torque limit clipped the command in {saturated_steps} control steps",
            claim.measured
        );
        claim.pass = false;
    }
    Some(claim)
}

/// The applied torques `tau_j` against the joints' efforts, for [`torque_claim`].
fn efforts_claim(c: &Columns, joints: &[JointLimits]) -> Option<Claim> {
    let taus: Vec<f64> = (1..=joints.len())
        .map_while(|j| c.abs_max(&format!("tau_{j}")))
        .collect();
    if taus.is_empty() || !joints.iter().any(|l| l.effort.is_finite()) {
        return None;
    }
    let effort = joints[0].effort;
    if joints.iter().all(|l| l.effort == effort) {
        let max = taus.iter().copied().fold(0.0, f64::max);
        return Some(claim(
            "Fig. 9",
            format!("joint torques within a servo's range (|τ| ≤ {effort} N m)"),
            format!("max |τ| {max:.3} N m"),
            max <= effort,
        ));
    }
    let (ratio, joint) = taus
        .iter()
        .zip(joints)
        .enumerate()
        .filter(|(_, (_, l))| l.effort.is_finite() && l.effort > 0.0)
        .map(|(j, (t, l))| (t / l.effort, j + 1))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
    Some(claim(
        "Fig. 9",
        "every joint torque within its actuator's effort (the model's limits)",
        format!("largest |τ_j| / effort_j {ratio:.3} (joint {joint})"),
        ratio <= 1.0,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fig. 6(a)'s two claims on a hand-built history: samples at t = 0, 1, 2, 3 ms, a
    /// joint-limit cost `cost`, and `events`.
    fn fig6a(cost: [f64; 4], events: &[(usize, f64, bool)]) -> (bool, bool) {
        let mut series = TimeSeries::new(
            ["t", "stack_2", "cost_joint_limits"]
                .map(String::from)
                .to_vec(),
            4,
        );
        for (k, c) in cost.iter().enumerate() {
            series.push_row(&[k as f64 * 1e-3, 1.0, *c]);
        }
        let events: Vec<StackEvent> = events
            .iter()
            .map(|&(task, t, removed)| StackEvent { task, t, removed })
            .collect();
        let claims = planner_claims(&series, &events, &ClaimSettings::paper());
        let pass = |figure: &str| claims.iter().find(|c| c.figure == figure).unwrap().pass;
        (pass("Fig. 6(a)"), pass("Fig. 6(a) pattern"))
    }

    #[test]
    fn fig6a_needs_removals_under_a_constraint_and_every_task_back_its_pattern_tasks_2_and_4() {
        let up = [0.0, 1e-3, 1e-3, 0.0];
        // The paper's pattern.
        let paper = [
            (2, 1e-3, true),
            (4, 2e-3, true),
            (4, 3e-3, false),
            (2, 3e-3, false),
        ];
        assert_eq!(fig6a(up, &paper), (true, true));
        // Tasks 2 and 3: the supervisor works, the pattern is not the paper's.
        let other = [
            (2, 1e-3, true),
            (3, 2e-3, true),
            (2, 3e-3, false),
            (3, 3e-3, false),
        ];
        assert_eq!(fig6a(up, &other), (true, false));
        // A removal with every constraint cost zero is not the supervisor's doing (the pattern
        // is only which tasks).
        assert_eq!(fig6a([0.0; 4], &paper), (false, true));
        // The cost positive elsewhere, but zero where the task was removed.
        assert_eq!(fig6a([0.0, 0.0, 1e-3, 0.0], &paper), (false, true));
        // A removal between samples reads the sample after it.
        let between = [
            (2, 0.5e-3, true),
            (4, 1.5e-3, true),
            (4, 3e-3, false),
            (2, 3e-3, false),
        ];
        assert_eq!(fig6a([0.0, 1e-3, 1e-3, 0.0], &between), (true, true));
        assert_eq!(fig6a([1e-3, 0.0, 1e-3, 0.0], &between), (false, true));
        // A task never reinserted fails both.
        assert_eq!(fig6a(up, &paper[..3]), (false, false));
        // No stack change at all.
        assert_eq!(fig6a(up, &[]), (false, false));
    }
}
