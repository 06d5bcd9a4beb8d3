//! URDF import with `urdf-rs`: revolute, continuous and prismatic joints become tree joints;
//! fixed joints are merged, their links becoming frames and their inertias joining the body
//! they are fixed to. Floating, planar, spherical and mimic joints are refused. Every number
//! ambidex uses is checked first (finite origins, non-zero axes, ordered finite limits,
//! non-negative mass, positive semi-definite inertia) with an error naming the file, the
//! element and the attribute; so are the names and the tree (one root, no cycle, unique names).

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, HashSet};
use std::path::Path;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::tree::positive_semi_definite;
use super::{Inertia, JointId, JointKind, JointLimits, Model, ModelBuilder, ModelError};
use crate::input::number;
use crate::spatial::{euler_xyz, placement, Placement};

/// A model read from URDF, with the URDF file's order of its movable joints.
#[derive(Debug, Clone)]
pub struct UrdfModel {
    /// The kinematic tree (joints stored parents first).
    pub model: Model,
    /// The movable joints in the order they appear in the URDF file: the q order users of
    /// other tools expect. `file_order[k]` is the model joint of the k-th movable joint.
    pub file_order: Vec<JointId>,
}

impl UrdfModel {
    /// A model whose own joint order is the users' (a scenario's robot: q in model order).
    pub fn in_model_order(model: Model) -> Self {
        let file_order = (0..model.nq()).map(JointId).collect();
        Self { model, file_order }
    }

    /// The movable joints' names in file order.
    pub fn joint_names(&self) -> Vec<String> {
        self.file_order
            .iter()
            .map(|id| self.model.joint(*id).name.clone())
            .collect()
    }

    /// Per-joint values given in file order, in model order; `None` unless there is one value
    /// per joint.
    pub fn to_model_order(&self, values: &[f64]) -> Option<DVector<f64>> {
        if values.len() != self.model.nq() {
            return None;
        }
        let mut out = DVector::zeros(values.len());
        for (k, id) in self.file_order.iter().enumerate() {
            out[id.0] = values[k];
        }
        Some(out)
    }

    /// A per-joint vector in model order, in file order.
    pub fn to_file_order(&self, x: &DVector<f64>) -> Vec<f64> {
        self.file_order.iter().map(|id| x[id.0]).collect()
    }

    /// A joint-space matrix (M(q)) in model order, rows and columns in file order.
    pub fn matrix_to_file_order(&self, m: &DMatrix<f64>) -> Vec<Vec<f64>> {
        self.file_order
            .iter()
            .map(|r| self.file_order.iter().map(|c| m[(r.0, c.0)]).collect())
            .collect()
    }

    /// The same robot with each joint's armature (see [`super::Joint::armature`]), one per
    /// joint in model order (as [`Self::to_model_order`] gives them).
    pub fn with_armature(&self, armature: &DVector<f64>) -> Result<Self, ModelError> {
        let mut builder = ModelBuilder::from_model(self.model.clone());
        for (i, a) in armature.iter().enumerate() {
            builder.set_armature(JointId(i), *a)?;
        }
        Ok(Self {
            model: builder.build(),
            file_order: self.file_order.clone(),
        })
    }
}

/// Reads a URDF file.
pub fn model_from_urdf_file(path: &Path) -> Result<UrdfModel, ModelError> {
    let file = path.display().to_string();
    let text = crate::input::read_text(path).map_err(|message| ModelError::Urdf {
        file: file.clone(),
        message,
    })?;
    model_from_urdf_str(&text, &file)
}

/// Reads URDF text; `file` names its origin in error messages.
pub fn model_from_urdf_str(text: &str, file: &str) -> Result<UrdfModel, ModelError> {
    if let Some(message) = super::urdf_locate::too_deep(text) {
        return Err(ModelError::Urdf {
            file: file.to_string(),
            message,
        });
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Urdf {
        file: file.to_string(),
        // The parser names the field, not the element: find the element and its line.
        message: match super::urdf_locate::locate(text) {
            Some(place) => format!("{place} (the parser: {e})"),
            None => e.to_string(),
        },
    })?;
    check_values(&robot, file)?;
    build(&robot, file).map_err(|e| in_file(e, file))
}

/// Names the file in a builder error that does not name it already (the checks above leave
/// only the unexpected ones, e.g. an origin that overflows once composed with its parents').
fn in_file(e: ModelError, file: &str) -> ModelError {
    match e {
        ModelError::DuplicateName { .. }
        | ModelError::UnknownParent { .. }
        | ModelError::BadValue { .. }
        | ModelError::UnknownName { .. }
        | ModelError::WrongLength { .. } => ModelError::Urdf {
            file: file.to_string(),
            message: e.to_string(),
        },
        other => other,
    }
}

/// The URDF `rpy` convention: fixed-axis roll, pitch, yaw, i.e. `R = R_z(y) R_y(p) R_x(r)`.
fn rpy_rotation(rpy: &[f64; 3]) -> Matrix3<f64> {
    let rx = euler_xyz(&Vector3::new(rpy[0], 0.0, 0.0));
    let ry = euler_xyz(&Vector3::new(0.0, rpy[1], 0.0));
    let rz = euler_xyz(&Vector3::new(0.0, 0.0, rpy[2]));
    rz * ry * rx
}

fn pose(p: &urdf_rs::Pose) -> Placement {
    placement(rpy_rotation(&p.rpy.0), Vector3::from(p.xyz.0))
}

fn link_inertia(link: &urdf_rs::Link) -> Inertia {
    let i = &link.inertial.inertia;
    let local = Inertia {
        mass: link.inertial.mass.value,
        com: Vector3::zeros(),
        rotational: Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        ),
    };
    local.transformed(&pose(&link.inertial.origin))
}

/// Where a URDF link ended up: the model joint that carries it and its placement there.
#[derive(Clone, Copy)]
struct Body {
    joint: Option<JointId>,
    placement: Placement,
}

fn build(robot: &urdf_rs::Robot, file: &str) -> Result<UrdfModel, ModelError> {
    let not_a_tree = |message: String| ModelError::NotATree {
        file: file.to_string(),
        message,
    };
    if robot.links.is_empty() {
        return Err(not_a_tree(
            "the robot has no <link>: a URDF needs at least its root link, \
             e.g. <robot name=\"r\"><link name=\"base\"/></robot>"
                .into(),
        ));
    }
    let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &robot.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(not_a_tree(format!(
                "two <link> elements are named '{}': every link needs a unique name",
                l.name
            )));
        }
    }
    let mut joint_names: HashSet<&str> = HashSet::new();
    for j in &robot.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(not_a_tree(format!(
                "two <joint> elements are named '{}': every joint needs a unique name",
                j.name
            )));
        }
        if j.parent.link == j.child.link {
            return Err(not_a_tree(format!(
                "joint '{}' has link '{}' as both its <parent> and its <child>: \
                 a joint connects two different links",
                j.name, j.child.link
            )));
        }
    }
    if !robot.joints.iter().any(|j| movable_kind(j).is_some()) {
        // Unsupported kinds are reported by name before this.
        for j in &robot.joints {
            check_joint(j, file)?;
        }
        return Err(ModelError::NoMovableJoint {
            file: file.to_string(),
        });
    }
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        for l in [&j.parent.link, &j.child.link] {
            if !links.contains_key(l.as_str()) {
                return Err(not_a_tree(format!(
                    "joint '{}' names link '{}', which is not defined",
                    j.name, l
                )));
            }
        }
        if parent_joint.insert(j.child.link.as_str(), k).is_some() {
            return Err(not_a_tree(format!(
                "link '{}' is the child of more than one joint",
                j.child.link
            )));
        }
        check_joint(j, file)?;
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_joint.contains_key(n))
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(not_a_tree(
                "no root link: the joints form a cycle (every link is some joint's child); \
                 one link must be the child of no joint"
                    .into(),
            ))
        }
        many => {
            return Err(not_a_tree(format!(
                "several root links ({}): a URDF must be one tree",
                many.join(", ")
            )))
        }
    };

    // Place joints parents first, taking at each step the earliest joint (in file order) whose
    // parent link is placed, so a file already in tree order keeps its order.
    let mut builder = ModelBuilder::new(robot.name.clone());
    let mut bodies: HashMap<&str, Body> = HashMap::new();
    bodies.insert(
        root,
        Body {
            joint: None,
            placement: Placement::identity(),
        },
    );
    builder.add_frame(root, None, Placement::identity())?;
    let mut placed = vec![false; robot.joints.len()];
    let mut urdf_to_model: Vec<Option<JointId>> = vec![None; robot.joints.len()];
    // The joints below each link, and those whose parent link is placed (smallest index first).
    let mut below: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        below.entry(j.parent.link.as_str()).or_default().push(k);
    }
    let mut ready: BinaryHeap<Reverse<usize>> = below
        .get(root)
        .into_iter()
        .flatten()
        .map(|&k| Reverse(k))
        .collect();
    for _ in 0..robot.joints.len() {
        let Some(Reverse(k)) = ready.pop() else {
            let stuck: Vec<&str> = (0..robot.joints.len())
                .filter(|&k| !placed[k])
                .map(|k| robot.joints[k].name.as_str())
                .collect();
            return Err(not_a_tree(format!(
                "joints {} are not connected to the root link '{root}' (a cycle?)",
                stuck.join(", ")
            )));
        };
        placed[k] = true;
        let j = &robot.joints[k];
        ready.extend(
            below
                .get(j.child.link.as_str())
                .into_iter()
                .flatten()
                .map(|&k| Reverse(k)),
        );
        let parent = bodies[j.parent.link.as_str()];
        let origin = parent.placement * pose(&j.origin);
        if !origin.translation.vector.iter().all(|x| x.is_finite()) {
            return Err(ModelError::BadUrdfValue {
                file: file.to_string(),
                element: format!("joint '{}'", j.name),
                attribute: format!("<origin xyz=\"{}\">", vec3_text(&j.origin.xyz.0)),
                expected: "an origin that stays finite once added to the fixed joints' origins \
                           above it",
            });
        }
        let child = j.child.link.as_str();
        let body = match movable_kind(j) {
            Some(kind) => {
                let limits = limits(j);
                let id = builder.add_joint(
                    &j.name,
                    kind,
                    parent.joint,
                    origin,
                    Vector3::from(j.axis.xyz.0),
                    limits,
                    Inertia::zero(),
                )?;
                urdf_to_model[k] = Some(id);
                Body {
                    joint: Some(id),
                    placement: Placement::identity(),
                }
            }
            None => Body {
                joint: parent.joint,
                placement: origin,
            },
        };
        if let Some(joint) = body.joint {
            builder.add_inertia(
                joint,
                &link_inertia(links[child]).transformed(&body.placement),
            )?;
        }
        builder.add_frame(child, body.joint, body.placement)?;
        bodies.insert(child, body);
    }
    Ok(UrdfModel {
        model: builder.build(),
        file_order: urdf_to_model.into_iter().flatten().collect(),
    })
}

fn movable_kind(j: &urdf_rs::Joint) -> Option<JointKind> {
    match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Some(JointKind::Revolute),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
        _ => None,
    }
}

fn check_joint(j: &urdf_rs::Joint, file: &str) -> Result<(), ModelError> {
    let kind = match j.joint_type {
        urdf_rs::JointType::Floating => Some("floating"),
        urdf_rs::JointType::Planar => Some("planar"),
        urdf_rs::JointType::Spherical => Some("spherical"),
        _ => None,
    };
    if let Some(kind) = kind {
        return Err(ModelError::UnsupportedJoint {
            file: file.to_string(),
            joint: j.name.clone(),
            kind: kind.to_string(),
        });
    }
    if j.mimic.is_some() {
        return Err(ModelError::UnsupportedJoint {
            file: file.to_string(),
            joint: j.name.clone(),
            kind: "mimic".to_string(),
        });
    }
    Ok(())
}

fn limits(j: &urdf_rs::Joint) -> JointLimits {
    // URDF files often write effort="0" or velocity="0" for "unknown"; negative and
    // non-finite values were refused by `check_values`.
    let positive_or_inf = |x: f64| if x > 0.0 { x } else { f64::INFINITY };
    let l = &j.limit;
    let unbounded =
        j.joint_type == urdf_rs::JointType::Continuous || (l.lower == 0.0 && l.upper == 0.0);
    JointLimits {
        lower: if unbounded {
            f64::NEG_INFINITY
        } else {
            l.lower
        },
        upper: if unbounded { f64::INFINITY } else { l.upper },
        effort: positive_or_inf(l.effort),
        velocity: positive_or_inf(l.velocity),
    }
}

/// Range checks of every number ambidex uses, naming the file, the element, the tag and the
/// attribute; run before the tree is built so no bad value reaches it.
fn check_values(robot: &urdf_rs::Robot, file: &str) -> Result<(), ModelError> {
    for l in &robot.links {
        let bad = |place: &str, value: String, expected| ModelError::BadUrdfValue {
            file: file.to_string(),
            element: format!("link '{}'", l.name),
            attribute: format!("<{place}=\"{value}\">"),
            expected,
        };
        let inertial = &l.inertial;
        let origin = &inertial.origin;
        check_vec3(&origin.xyz.0, || {
            bad(
                "inertial><origin xyz",
                vec3_text(&origin.xyz.0),
                FINITE_VEC3,
            )
        })?;
        check_vec3(&origin.rpy.0, || {
            bad(
                "inertial><origin rpy",
                vec3_text(&origin.rpy.0),
                FINITE_VEC3,
            )
        })?;
        let mass = inertial.mass.value;
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(bad(
                "inertial><mass value",
                number(mass),
                "a finite mass >= 0 (kg)",
            ));
        }
        let i = &inertial.inertia;
        let moments = [
            ("inertial><inertia ixx", i.ixx),
            ("inertial><inertia ixy", i.ixy),
            ("inertial><inertia ixz", i.ixz),
            ("inertial><inertia iyy", i.iyy),
            ("inertial><inertia iyz", i.iyz),
            ("inertial><inertia izz", i.izz),
        ];
        for (place, x) in moments {
            if !x.is_finite() {
                return Err(bad(place, number(x), "a finite number (kg m^2)"));
            }
        }
        let rotational = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        if !positive_semi_definite(&rotational) {
            return Err(bad(
                "inertial><inertia ixx..izz",
                [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz]
                    .map(number)
                    .join(" "),
                "a positive semi-definite inertia tensor (ixx, iyy, izz >= 0 and large \
                 enough for the products ixy, ixz, iyz)",
            ));
        }
    }
    for j in &robot.joints {
        let bad = |place: &str, value: String, expected| ModelError::BadUrdfValue {
            file: file.to_string(),
            element: format!("joint '{}'", j.name),
            attribute: format!("<{place}=\"{value}\">"),
            expected,
        };
        let origin = &j.origin;
        check_vec3(&origin.xyz.0, || {
            bad("origin xyz", vec3_text(&origin.xyz.0), FINITE_VEC3)
        })?;
        check_vec3(&origin.rpy.0, || {
            bad("origin rpy", vec3_text(&origin.rpy.0), FINITE_VEC3)
        })?;
        if movable_kind(j).is_none() {
            continue;
        }
        let axis = Vector3::from(j.axis.xyz.0);
        if !axis.norm().is_finite() || axis.norm() < 1e-9 {
            return Err(bad(
                "axis xyz",
                vec3_text(&j.axis.xyz.0),
                "three finite numbers, not all zero: the joint's axis direction, \
                 e.g. <axis xyz=\"0 0 1\">",
            ));
        }
        let l = &j.limit;
        let bounded = j.joint_type != urdf_rs::JointType::Continuous;
        for (place, x) in [("limit lower", l.lower), ("limit upper", l.upper)] {
            if bounded && !x.is_finite() {
                return Err(bad(
                    place,
                    number(x),
                    "a finite position limit (rad or m); for a joint without limits use \
                     type=\"continuous\"",
                ));
            }
        }
        if bounded && l.lower > l.upper {
            return Err(bad(
                "limit lower",
                number(l.lower),
                "lower <= upper; swap the two limits",
            ));
        }
        for (place, x) in [("limit effort", l.effort), ("limit velocity", l.velocity)] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(bad(
                    place,
                    number(x),
                    "a finite number >= 0 (0 means unknown)",
                ));
            }
        }
    }
    Ok(())
}

const FINITE_VEC3: &str = "three finite numbers separated by spaces, e.g. \"0 0 0.1\"";

fn check_vec3(v: &[f64; 3], bad: impl Fn() -> ModelError) -> Result<(), ModelError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(bad())
    }
}

fn vec3_text(v: &[f64; 3]) -> String {
    format!("{} {} {}", number(v[0]), number(v[1]), number(v[2]))
}
