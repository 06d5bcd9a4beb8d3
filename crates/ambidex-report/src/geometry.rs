//! The drawing of the system at an instant (Fig. 10), computed with the library's forward
//! kinematics: joint origins, link segments, the object's outline, each pad from the tip frame
//! to its contact point, the contact normal and the measured normal force. Coordinates are the
//! x-y plane of Σ_b (the case study's plane), in metres.

use ambidex::grasp::Grasp;
use ambidex::kinematics::{forward_kinematics, KinematicsData};
use ambidex::model::Model;
use ambidex::planner::{desired_placement, ObjectTrajectory};
use ambidex::record::TimeSeries;
use ambidex::scenario::Scenario;
use ambidex::spatial::Placement;
use ambidex::surface::Shape;
use nalgebra::{DVector, Point3, Rotation3, Translation3, Vector3};

use crate::ReportError;

/// What the drawing needs from the scenario: the robot, the grasp (object shape, fingers'
/// tip frames and pads) and the object's initial (desired) pose.
#[derive(Debug, Clone)]
pub struct SceneGeometry<'a> {
    /// The robot.
    pub model: &'a Model,
    /// The grasp.
    pub grasp: &'a Grasp,
    /// The object's initial pose.
    pub object_pose: Placement,
    /// The desired object motion (T_od, v_od) of (26): drawn when the time history has no
    /// simulated object position (`obj_sim_x`, `obj_sim_y`), as the planner moves the object
    /// along it. `None`: held at `object_pose`.
    pub trajectory: Option<ObjectTrajectory>,
}

impl<'a> SceneGeometry<'a> {
    /// The geometry of a scenario.
    pub fn from_scenario(scenario: &'a Scenario) -> Self {
        Self {
            model: &scenario.model,
            grasp: &scenario.grasp,
            object_pose: scenario.object_pose,
            trajectory: scenario.planner().ok().map(|p| p.trajectory),
        }
    }
}

/// One finger's contact at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSnapshot {
    /// The tip frame's origin o_f (m).
    pub tip: [f64; 2],
    /// The closest point of the object's surface to the tip: the contact point (m).
    pub contact: [f64; 2],
    /// The outward unit normal there.
    pub normal: [f64; 2],
    /// Whether the pad touches: the measured normal force is not zero or, without a force
    /// column, the tip is closer to the surface than the pad's rest length.
    pub touching: bool,
    /// The measured normal force f_n (N), when the history has it.
    pub force: Option<f64>,
}

/// The system at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Time (s).
    pub t: f64,
    /// Joint origins (one per joint, in model order), then frame origins (one per model
    /// frame), in metres.
    pub points: Vec<[f64; 2]>,
    /// The object's outline (a closed polygon), in metres.
    pub object: Vec<[f64; 2]>,
    /// One contact per finger of the grasp.
    pub contacts: Vec<ContactSnapshot>,
}

/// What stays fixed from instant to instant: which points are joined and drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Link segments, as pairs of indices into [`Snapshot::points`].
    pub links: Vec<[usize; 2]>,
    /// Indices of the points drawn as joints (circles).
    pub joints: Vec<usize>,
    /// Indices of the joints fixed to the base (drawn as a base mark).
    pub bases: Vec<usize>,
    /// Finger names, in grasp order.
    pub fingers: Vec<String>,
}

/// The whole run as drawings at a fixed frame rate.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFrames {
    /// What is joined.
    pub topology: Topology,
    /// The instants, in time order (the first and the last row of the history included).
    pub snapshots: Vec<Snapshot>,
    /// Which joint columns were drawn: `q_sim` (simulated) or `q` (planned).
    pub q_source: String,
}

impl SceneFrames {
    /// The bounding box (x_min, y_min, x_max, y_max) of everything drawn, over all instants.
    pub fn bounds(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut add = |p: &[f64; 2]| {
            if p[0].is_finite() && p[1].is_finite() {
                b[0] = b[0].min(p[0]);
                b[1] = b[1].min(p[1]);
                b[2] = b[2].max(p[0]);
                b[3] = b[3].max(p[1]);
            }
        };
        for s in &self.snapshots {
            s.points.iter().for_each(&mut add);
            s.object.iter().for_each(&mut add);
            for c in &s.contacts {
                add(&c.tip);
                add(&c.contact);
            }
        }
        if !b[0].is_finite() {
            return [-0.1, -0.1, 0.1, 0.1];
        }
        b
    }
}

/// The object's outline in its own x-y plane (a box's rectangle, a sphere's or cylinder's
/// circle, an ellipsoid's ellipse).
fn outline(shape: &Shape) -> Vec<Vector3<f64>> {
    let ellipse = |a: f64, b: f64| -> Vec<Vector3<f64>> {
        (0..48)
            .map(|k| {
                let s = std::f64::consts::TAU * k as f64 / 48.0;
                Vector3::new(a * s.cos(), b * s.sin(), 0.0)
            })
            .collect()
    };
    match shape {
        Shape::Box(b) => {
            let h = b.half_extents();
            vec![
                Vector3::new(-h.x, -h.y, 0.0),
                Vector3::new(h.x, -h.y, 0.0),
                Vector3::new(h.x, h.y, 0.0),
                Vector3::new(-h.x, h.y, 0.0),
            ]
        }
        Shape::Sphere(s) => ellipse(s.radius(), s.radius()),
        Shape::Ellipsoid(e) => ellipse(e.semi_axes().x, e.semi_axes().y),
        Shape::Cylinder(c) => ellipse(c.radius(), c.radius()),
    }
}

fn xy(p: &Vector3<f64>) -> [f64; 2] {
    [p.x, p.y]
}

/// The joint columns to draw: `q_sim_1..n` when all are present, else `q_1..n`.
fn joint_columns(series: &TimeSeries, nq: usize) -> Result<(String, Vec<usize>), ReportError> {
    for prefix in ["q_sim", "q"] {
        let idx: Option<Vec<usize>> = (1..=nq)
            .map(|j| series.index(&format!("{prefix}_{j}")))
            .collect();
        if let Some(idx) = idx {
            return Ok((prefix.to_string(), idx));
        }
    }
    Err(ReportError::MissingColumn {
        column: "q_1".into(),
        needed_for: format!("the configuration drawing ({nq} joints)"),
        hint:
            "the history of `ambidex run` has q_1..q_n (planned) and, closed loop, q_sim_1..q_sim_n"
                .into(),
    })
}

/// The rows drawn at `frames_per_second`: the first row at or after each multiple of the frame
/// period, and the last row.
fn frame_rows(t: &[f64], frames_per_second: f64) -> Vec<usize> {
    let dt = 1.0 / frames_per_second.max(1e-9);
    let mut rows = Vec::new();
    let mut next = f64::NEG_INFINITY;
    for (r, &tr) in t.iter().enumerate() {
        if tr >= next - 1e-9 * dt {
            rows.push(r);
            next = if next.is_finite() { next + dt } else { tr + dt };
            while next <= tr {
                next += dt;
            }
        }
    }
    if let Some(last) = t.len().checked_sub(1) {
        if rows.last() != Some(&last) {
            rows.push(last);
        }
    }
    rows
}

/// The drawings of the run at about `frames_per_second` (100 gives a smooth animation), from
/// the joint history (`q_sim_*` if present, else the planned `q_*`) and, when present, the
/// simulated object position (`obj_sim_x`, `obj_sim_y`, with `obj_sim_theta` in rad if the
/// history has it) and the normal forces `f_n_i`.
pub fn scene_frames(
    geometry: &SceneGeometry,
    series: &TimeSeries,
    frames_per_second: f64,
) -> Result<SceneFrames, ReportError> {
    let model = geometry.model;
    let grasp = geometry.grasp;
    let nq = model.nq();
    if series.is_empty() {
        return Err(ReportError::EmptySeries {
            needed_for: "the configuration drawing".into(),
        });
    }
    let t_col = series
        .index("t")
        .ok_or_else(|| ReportError::MissingColumn {
            column: "t".into(),
            needed_for: "the configuration drawing".into(),
            hint: "every history of `ambidex run` starts with t".into(),
        })?;
    let (q_source, q_cols) = joint_columns(series, nq)?;
    let obj_cols = (series.index("obj_sim_x"), series.index("obj_sim_y"));
    let theta_col = series.index("obj_sim_theta");
    let force_cols: Vec<Option<usize>> = (1..=grasp.fingers.len())
        .map(|i| series.index(&format!("f_n_{i}")))
        .collect();
    for f in &grasp.fingers {
        if f.tip_frame.0 >= model.frames.len() {
            return Err(ReportError::Geometry {
                message: format!(
                    "finger {} names frame {} of a model with {} frames",
                    f.name,
                    f.tip_frame.0,
                    model.frames.len()
                ),
            });
        }
    }

    let topology = Topology {
        links: model
            .joints
            .iter()
            .enumerate()
            .filter_map(|(j, joint)| joint.parent.map(|p| [p.0, j]))
            .chain(
                model
                    .frames
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| f.placement.translation.vector.norm() > 1e-9)
                    .filter_map(|(k, f)| f.parent.map(|p| [p.0, nq + k])),
            )
            .collect(),
        joints: (0..nq).collect(),
        bases: (0..nq)
            .filter(|&j| model.joints[j].parent.is_none())
            .collect(),
        fingers: grasp.fingers.iter().map(|f| f.name.clone()).collect(),
    };

    let t: Vec<f64> = (0..series.len()).map(|r| series.row(r)[t_col]).collect();
    let local_outline = outline(&grasp.object);
    let mut data = KinematicsData::new(model);
    let mut q = DVector::zeros(nq);
    let mut snapshots = Vec::new();
    let (mut x_od, mut x_od_dot) = (
        vec![0.0; grasp.motion_space.dim()],
        vec![0.0; grasp.motion_space.dim()],
    );
    for r in frame_rows(&t, frames_per_second) {
        let row = series.row(r);
        for (j, &c) in q_cols.iter().enumerate() {
            q[j] = row[c];
        }
        if !q.iter().all(|v| v.is_finite()) {
            continue;
        }
        forward_kinematics(model, &mut data, &q).map_err(|e| ReportError::Geometry {
            message: e.to_string(),
        })?;
        let object_pose = match obj_cols {
            (Some(x), Some(y)) if row[x].is_finite() && row[y].is_finite() => {
                let rotation = match theta_col {
                    Some(k) if row[k].is_finite() => {
                        Rotation3::from_axis_angle(&Vector3::z_axis(), row[k])
                    }
                    _ => geometry.object_pose.rotation,
                };
                let z = geometry.object_pose.translation.vector.z;
                Placement::from_parts(Translation3::new(row[x], row[y], z), rotation)
            }
            _ => match &geometry.trajectory {
                Some(trajectory) => {
                    trajectory.sample(row[t_col], &mut x_od, &mut x_od_dot);
                    desired_placement(grasp.motion_space, &x_od, &geometry.object_pose)
                }
                None => geometry.object_pose,
            },
        };
        let mut points: Vec<[f64; 2]> = data
            .joint_placements
            .iter()
            .map(|p| xy(&p.translation.vector))
            .collect();
        points.extend(
            data.frame_placements
                .iter()
                .map(|p| xy(&p.translation.vector)),
        );
        let object = local_outline
            .iter()
            .map(|p| xy(&(object_pose * Point3::from(*p)).coords))
            .collect();
        let contacts = grasp
            .fingers
            .iter()
            .zip(&force_cols)
            .map(|(f, force_col)| {
                let tip = data.frame_placements[f.tip_frame.0].translation.vector;
                let local = object_pose
                    .inverse_transform_point(&Point3::from(tip))
                    .coords;
                let proj = grasp.object.project(&local);
                let (contact, normal) = match grasp.object.eval(proj.chart, &proj.xi) {
                    Some(cp) => (
                        (object_pose * Point3::from(cp.position)).coords,
                        object_pose.rotation * cp.normal,
                    ),
                    None => (tip, Vector3::zeros()),
                };
                // The measured force says whether the pad touches; without it, the geometry
                // does (the drawn object pose may lack the simulated object's small rotation).
                let force = force_col.map(|c| row[c]).filter(|v| v.is_finite());
                let touching = match force {
                    Some(f) => f.abs() > 1e-9,
                    None => proj.signed_distance < f.pad.rest_length + 1e-6,
                };
                ContactSnapshot {
                    tip: xy(&tip),
                    contact: xy(&contact),
                    normal: xy(&normal),
                    touching,
                    force,
                }
            })
            .collect();
        snapshots.push(Snapshot {
            t: t[r],
            points,
            object,
            contacts,
        });
    }
    if snapshots.is_empty() {
        return Err(ReportError::Geometry {
            message: format!("no row of the history has finite {q_source}_* values"),
        });
    }
    Ok(SceneFrames {
        topology,
        snapshots,
        q_source,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn frame_rows_sample_the_grid_and_keep_the_last_row() {
        let t: Vec<f64> = (0..=4000).map(|k| k as f64 * 1e-3).collect();
        let rows = frame_rows(&t, 100.0);
        assert_eq!(rows.first(), Some(&0));
        assert_eq!(rows.last(), Some(&4000));
        assert!((399..=402).contains(&rows.len()), "{}", rows.len());
        assert_eq!(rows[1], 10);
    }
}
