//! The time-history figures of the paper (Figs. 5-9), one PNG and one SVG per panel, named
//! after the paper's figures: which columns each panel reads, its labels, colours and scale.

use std::path::{Path, PathBuf};

use ambidex::planner::StackEvent;
use ambidex::record::TimeSeries;
use plotters::prelude::*;

use crate::plot::{draw_panel, reduce, CurveData, PanelData, Scale};
use crate::style::{ensure_font, finger_color, FigureStyle};
use crate::ReportError;

/// A figure panel written to disk.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Its name, after the paper's figure (`fig5_position`, ..., `fig10b_final`).
    pub name: String,
    /// The paper figure it reproduces (`Fig. 5`, ..., `Fig. 10`).
    pub paper_figure: String,
    /// The title drawn on it.
    pub title: String,
    /// What it shows and the paper's claim it is checked against.
    pub caption: String,
    /// The PNG file.
    pub png: PathBuf,
    /// The SVG file.
    pub svg: PathBuf,
}

/// A figure that was not drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedFigure {
    /// Its name.
    pub name: String,
    /// The columns it needs that the time history lacks.
    pub missing: Vec<String>,
}

/// The figures written by [`write_figures`] and those skipped for want of columns.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FigureSet {
    /// The figures written, in the paper's order.
    pub figures: Vec<Figure>,
    /// The figures skipped.
    pub skipped: Vec<SkippedFigure>,
}

impl FigureSet {
    /// Every file written (PNG and SVG of each figure).
    pub fn paths(&self) -> Vec<PathBuf> {
        self.figures
            .iter()
            .flat_map(|f| [f.png.clone(), f.svg.clone()])
            .collect()
    }
}

/// Where a curve's values come from.
#[derive(Debug, Clone)]
enum Source {
    /// A column of the time history.
    Column(String),
    /// A constant (the main task's priority, a desired value).
    Constant(f64),
    /// `level` while the 0/1 stack membership column is 1, else 0 (Fig. 6(a)).
    StackLevel { column: String, level: f64 },
}

#[derive(Debug, Clone)]
struct Curve {
    label: String,
    source: Source,
    color: RGBColor,
    dashed: bool,
}

impl Curve {
    fn column(label: impl Into<String>, column: impl Into<String>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            source: Source::Column(column.into()),
            color,
            dashed: false,
        }
    }

    /// A dashed horizontal reference at `value` (a desired value or a threshold).
    fn reference(label: impl Into<String>, value: f64, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            source: Source::Constant(value),
            color,
            dashed: true,
        }
    }
}

/// A panel of a figure: its name, labels and curves.
#[derive(Debug, Clone)]
struct PanelSpec {
    name: &'static str,
    paper_figure: &'static str,
    title: String,
    caption: &'static str,
    y_label: &'static str,
    curves: Vec<Curve>,
    scale: Scale,
    y_fixed: Option<(f64, f64)>,
}

fn finger_curves(prefix: &str) -> Vec<Curve> {
    (1..=4)
        .map(|i| {
            Curve::column(
                format!("finger {i}"),
                format!("{prefix}{i}"),
                finger_color(i),
            )
        })
        .collect()
}

/// Fig. 9's grouping and colours (caption): (a) τ1 τ2, (b) τ3 τ4 τ5, (c) τ6 τ7, (d) τ8 τ9,
/// (e) τ10 τ11 τ12, (f) τ13 τ14; in each panel blue, red, black in joint order.
const FIG9_GROUPS: [(&str, &[usize]); 6] = [
    ("a", &[1, 2]),
    ("b", &[3, 4, 5]),
    ("c", &[6, 7]),
    ("d", &[8, 9]),
    ("e", &[10, 11, 12]),
    ("f", &[13, 14]),
];

/// Every panel of Figs. 5-9, in the paper's order.
fn panel_specs(series: &TimeSeries, style: &FigureStyle) -> Vec<PanelSpec> {
    let errors = if style.log_scale_errors {
        Scale::Log
    } else {
        Scale::Linear
    };
    let mut specs = vec![
        PanelSpec {
            name: "fig5_position",
            paper_figure: "Fig. 5",
            title: "Fig. 5 (left): object position error per extended finger".into(),
            caption: "Norm of the object's position error computed from each extended finger's \
                      kinematics (planner). Claim: it goes to zero for all four fingers; peaks at \
                      stack changes.",
            y_label: "‖position error‖ (m)",
            curves: finger_curves("obj_err_pos_"),
            scale: errors,
            y_fixed: None,
        },
        PanelSpec {
            name: "fig5_orientation",
            paper_figure: "Fig. 5",
            title: "Fig. 5 (right): object orientation error per extended finger".into(),
            caption: "Object's orientation error computed from each extended finger's kinematics \
                      (planner). Claim: it goes to zero for all four fingers.",
            y_label: "‖orientation error‖ (rad)",
            curves: finger_curves("obj_err_ori_"),
            scale: errors,
            y_fixed: None,
        },
    ];

    // Fig. 6(a): the main task always at priority 1; secondary task h at h while in the stack.
    let mut stack = vec![Curve {
        label: "task 1 (object pose)".into(),
        source: Source::Constant(1.0),
        color: finger_color(1),
        dashed: false,
    }];
    // Secondary tasks: those with a `stack_h` column (the paper's 2, 3, 4 when there is none,
    // so the panel is reported as skipped with its missing columns).
    let mut tasks: Vec<usize> = (2..)
        .take_while(|h| series.index(&format!("stack_{h}")).is_some())
        .collect();
    if tasks.is_empty() {
        tasks = vec![2, 3, 4];
    }
    for &h in &tasks {
        stack.push(Curve {
            label: format!("task {h}"),
            source: Source::StackLevel {
                column: format!("stack_{h}"),
                level: h as f64,
            },
            color: finger_color(h),
            dashed: false,
        });
    }
    let top = tasks.last().copied().unwrap_or(1) as f64;
    specs.push(PanelSpec {
        name: "fig6a_stack",
        paper_figure: "Fig. 6",
        title: "Fig. 6(a): stack status".into(),
        caption: "Priority of each task in the stack (0 = removed). Claim: the main task (1) is \
                  never removed; tasks 2 and 4 are removed near a constraint and reinserted at \
                  their old priority; task 3 is never removed.",
        y_label: "priority in the stack (0 = removed)",
        curves: stack,
        scale: Scale::Linear,
        y_fixed: Some((-0.3, top + 0.6)),
    });
    specs.push(PanelSpec {
        name: "fig6b_joint_limits",
        paper_figure: "Fig. 6",
        title: "Fig. 6(b): joint-limit cost (75)".into(),
        caption: "Joint-limit avoidance cost (75). Claim: it first rises, then returns to about \
                  zero.",
        y_label: "joint-limit cost (75) (–)",
        curves: vec![Curve::column(
            "joint limits",
            "cost_joint_limits",
            finger_color(1),
        )],
        scale: Scale::Linear,
        y_fixed: None,
    });
    specs.push(PanelSpec {
        name: "fig6c_collision",
        paper_figure: "Fig. 6",
        title: "Fig. 6(c): collision-avoidance cost (77)".into(),
        caption: "Finger collision-avoidance cost (76)-(77). Claim: it first rises, then returns \
                  to about zero.",
        y_label: "collision cost (77) (1/m)",
        curves: vec![Curve::column(
            "finger collision",
            "cost_collision",
            finger_color(1),
        )],
        scale: Scale::Linear,
        y_fixed: None,
    });
    let (c_bar, c_low) = style.supervisor_thresholds;
    specs.push(PanelSpec {
        name: "fig6_supervisor",
        paper_figure: "Fig. 6",
        title: "Fig. 6(b)-(c) weighted: C_Σ (30) against the supervisor's thresholds".into(),
        caption: "Beyond the paper's panels: the weighted constraint cost C_Σ = Σ γ_c C_c of (30) \
                  that the supervisor (32)-(37) predicts one step ahead. A task is removed when \
                  the prediction reaches C̄ and reinserted when its own prediction stays at or \
                  below C̲ (both dashed).",
        y_label: "C_Σ (–)",
        curves: vec![
            Curve::column("C_Σ", "c_sigma", finger_color(1)),
            Curve::reference(format!("C̄ = {c_bar:e}"), c_bar, RGBColor(90, 90, 90)),
            Curve::reference(format!("C̲ = {c_low:e}"), c_low, RGBColor(150, 150, 150)),
        ],
        scale: Scale::Linear,
        y_fixed: None,
    });
    specs.push(PanelSpec {
        name: "fig6d_eps_m",
        paper_figure: "Fig. 6",
        title: "Fig. 6(d): moment residual ε_m".into(),
        caption: "Moment residual ε_m of the unit frictionless equilibrium (68). Claim: it \
                  converges to zero (tips 3 and 4 reach force closure).",
        y_label: "ε_m (m²)",
        curves: vec![Curve::column("ε_m", "eps_m", finger_color(1))],
        scale: errors,
        y_fixed: None,
    });
    specs.push(PanelSpec {
        name: "fig6e_sigma",
        paper_figure: "Fig. 6",
        title: "Fig. 6(e): grasp quality σ_s3, σ_s4".into(),
        caption: "Symmetric-placement indices σ_s3, σ_s4 (71), finger colours of Fig. 5. Claim: \
                  both converge to zero.",
        y_label: "σ_s (m)",
        curves: vec![
            Curve::column("σ_s3 (finger 3)", "sigma_s3", finger_color(3)),
            Curve::column("σ_s4 (finger 4)", "sigma_s4", finger_color(4)),
        ],
        scale: Scale::Linear,
        y_fixed: None,
    });
    let mut manip = Vec::new();
    for i in 1..=4 {
        manip.push(Curve::column(
            format!("w_{i}"),
            format!("w_{i}"),
            finger_color(i),
        ));
    }
    // One dashed reference per distinct desired value, dark grey on top of the curves (which
    // converge onto it, so a finger-coloured dash would vanish in its own curve).
    let mut refs: Vec<(f64, Vec<usize>)> = Vec::new();
    for (k, w) in style.desired_manipulability.iter().enumerate() {
        match refs.iter_mut().find(|(v, _)| (v - w).abs() < 1e-12) {
            Some((_, fingers)) => fingers.push(k + 1),
            None => refs.push((*w, vec![k + 1])),
        }
    }
    for (w, fingers) in refs {
        let names: Vec<String> = fingers.iter().map(|i| format!("w_d{i}")).collect();
        manip.push(Curve::reference(
            format!("{} = {w:.2}", names.join(", ")),
            w,
            RGBColor(90, 90, 90),
        ));
    }
    specs.push(PanelSpec {
        name: "fig6f_manipulability",
        paper_figure: "Fig. 6",
        title: "Fig. 6(f): manipulability w_i and desired w_di".into(),
        caption: "Simplified manipulability indices w_i (73), desired values dashed. Claim: every \
                  w_i ends at or above its w_di.",
        y_label: "manipulability w_i (–)",
        curves: manip,
        scale: Scale::Linear,
        y_fixed: None,
    });
    specs.push(PanelSpec {
        name: "fig7_position",
        paper_figure: "Fig. 7",
        title: "Fig. 7 (left): simulated object position error".into(),
        caption: "Norm of the simulated object's position error (closed loop). Claim: it settles \
                  to a small constant offset (the off-line planner has no object feedback).",
        y_label: "‖position error‖ (m)",
        curves: vec![Curve::column("object", "obj_sim_err_pos", finger_color(1))],
        scale: Scale::Linear,
        y_fixed: None,
    });
    specs.push(PanelSpec {
        name: "fig7_orientation",
        paper_figure: "Fig. 7",
        title: "Fig. 7 (right): simulated object orientation error".into(),
        caption: "Simulated object's orientation error (closed loop). Claim: a small constant \
                  offset.",
        y_label: "‖orientation error‖ (rad)",
        curves: vec![Curve::column("object", "obj_sim_err_ori", finger_color(1))],
        scale: Scale::Linear,
        y_fixed: None,
    });
    specs.push(PanelSpec {
        name: "fig8_force_errors",
        paper_figure: "Fig. 8",
        title: "Fig. 8: normal contact force errors".into(),
        caption: "Normal-force errors |f_d| − f_n per finger (closed loop). Claim: all converge \
                  to zero; peaks at stack changes.",
        y_label: "force error |f_d| − f_n (N)",
        curves: finger_curves("force_err_"),
        scale: Scale::Linear,
        y_fixed: None,
    });
    let tau_colors = [finger_color(1), finger_color(2), finger_color(4)];
    for (panel, joints) in FIG9_GROUPS {
        let curves = joints
            .iter()
            .zip(tau_colors)
            .map(|(j, c)| Curve::column(format!("τ{j}"), format!("tau_{j}"), c))
            .collect();
        let list: Vec<String> = joints.iter().map(|j| format!("τ{j}")).collect();
        specs.push(PanelSpec {
            name: match panel {
                "a" => "fig9a_torques",
                "b" => "fig9b_torques",
                "c" => "fig9c_torques",
                "d" => "fig9d_torques",
                "e" => "fig9e_torques",
                _ => "fig9f_torques",
            },
            paper_figure: "Fig. 9",
            title: format!("Fig. 9({panel}): joint torques {}", list.join(", ")),
            caption: "Joint torques (closed loop); colours of the Fig. 9 caption (blue, red, \
                      black in joint order). Claim: smooth, of a size common servos deliver.",
            y_label: "joint torque (N m)",
            curves,
            scale: Scale::Linear,
            y_fixed: None,
        });
    }
    specs
}

/// The names of the panels [`write_figures`] can write, in order.
pub fn figure_names() -> Vec<&'static str> {
    panel_specs(&TimeSeries::default(), &FigureStyle::default())
        .iter()
        .map(|s| s.name)
        .collect()
}

/// The columns `spec` reads.
fn needed_columns(spec: &PanelSpec) -> Vec<String> {
    let mut c = vec!["t".to_string()];
    for curve in &spec.curves {
        match &curve.source {
            Source::Column(name) | Source::StackLevel { column: name, .. } => c.push(name.clone()),
            Source::Constant(_) => {}
        }
    }
    c
}

/// The curves of `spec` from the series (all columns present).
fn curve_data(spec: &PanelSpec, series: &TimeSeries, style: &FigureStyle) -> Vec<CurveData> {
    let t = series.column("t").unwrap_or_default();
    spec.curves
        .iter()
        .map(|curve| {
            let values: Vec<f64> = match &curve.source {
                Source::Column(name) => series.column(name).unwrap_or_default(),
                Source::Constant(v) => vec![*v; t.len()],
                Source::StackLevel { column, level } => series
                    .column(column)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|s| if s > 0.5 { *level } else { 0.0 })
                    .collect(),
            };
            let points: Vec<(f64, f64)> = t
                .iter()
                .zip(values)
                .filter(|(t, v)| t.is_finite() && v.is_finite())
                .map(|(t, v)| (*t, if spec.scale == Scale::Log { v.abs() } else { v }))
                .collect();
            let points = if matches!(curve.source, Source::Constant(_)) {
                match (points.first(), points.last()) {
                    (Some(a), Some(b)) => vec![*a, *b],
                    _ => points,
                }
            } else {
                reduce(points, style.max_points)
            };
            CurveData {
                label: curve.label.clone(),
                color: curve.color,
                dashed: curve.dashed,
                points,
            }
        })
        .collect()
}

/// Writes `panel` as `<dir>/<name>.png` and `.svg`.
pub(crate) fn write_panel(
    panel: &PanelData,
    name: &str,
    dir: &Path,
    style: &FigureStyle,
) -> Result<(PathBuf, PathBuf), ReportError> {
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    let size = (style.width, style.height);
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| ReportError::draw(name, e))?;
        draw_panel(&root, panel, true).map_err(|e| ReportError::draw(name, e))?;
        root.present().map_err(|e| ReportError::draw(name, e))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| ReportError::draw(name, e))?;
        draw_panel(&root, panel, false).map_err(|e| ReportError::draw(name, e))?;
        root.present().map_err(|e| ReportError::draw(name, e))?;
    }
    Ok((png, svg))
}

/// Writes every panel of Figs. 5-9 whose columns `series` has into `out_dir` (created if
/// needed), as `<name>.png` and `<name>.svg`; the stack changes `events` are marked on each
/// time axis. Panels lacking a column are listed in [`FigureSet::skipped`], not an error.
pub fn write_figures(
    series: &TimeSeries,
    events: &[StackEvent],
    out_dir: &Path,
    style: &FigureStyle,
) -> Result<FigureSet, ReportError> {
    ensure_font()?;
    std::fs::create_dir_all(out_dir).map_err(|e| ReportError::io(out_dir, e))?;
    let mut set = FigureSet::default();
    for spec in panel_specs(series, style) {
        let missing: Vec<String> = needed_columns(&spec)
            .into_iter()
            .filter(|c| series.index(c).is_none())
            .collect();
        if !missing.is_empty() || series.is_empty() {
            set.skipped.push(SkippedFigure {
                name: spec.name.to_string(),
                missing,
            });
            continue;
        }
        let panel = PanelData {
            title: spec.title.clone(),
            x_label: "t (s)".into(),
            y_label: spec.y_label.into(),
            curves: curve_data(&spec, series, style),
            scale: spec.scale,
            y_fixed: spec.y_fixed,
            events,
        };
        let (png, svg) = write_panel(&panel, spec.name, out_dir, style)?;
        set.figures.push(Figure {
            name: spec.name.to_string(),
            paper_figure: spec.paper_figure.to_string(),
            title: spec.title,
            caption: spec.caption.to_string(),
            png,
            svg,
        });
    }
    Ok(set)
}
