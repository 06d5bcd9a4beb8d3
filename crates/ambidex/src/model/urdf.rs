//! URDF import with `urdf-rs`: revolute, continuous and prismatic joints become tree joints;
//! fixed joints are merged, their links becoming frames and their inertias joining the body
//! they are fixed to. Floating, planar, spherical and mimic joints are refused.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::{Inertia, JointId, JointKind, JointLimits, Model, ModelBuilder, ModelError};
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

/// Reads a URDF file.
pub fn model_from_urdf_file(path: &Path) -> Result<UrdfModel, ModelError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ModelError::Urdf {
        file: file.clone(),
        message: e.to_string(),
    })?;
    model_from_urdf_str(&text, &file)
}

/// Reads URDF text; `file` names its origin in error messages.
pub fn model_from_urdf_str(text: &str, file: &str) -> Result<UrdfModel, ModelError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Urdf {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    build(&robot, file)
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
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    if links.len() != robot.links.len() {
        return Err(not_a_tree("two links share a name".into()));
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
        [] => return Err(not_a_tree("no root link: the joints form a cycle".into())),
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
    for _ in 0..robot.joints.len() {
        let Some(k) = (0..robot.joints.len())
            .find(|&k| !placed[k] && bodies.contains_key(robot.joints[k].parent.link.as_str()))
        else {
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
        let parent = bodies[j.parent.link.as_str()];
        let origin = parent.placement * pose(&j.origin);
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
            builder.add_inertia(joint, &link_inertia(links[child]).transformed(&body.placement))?;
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
    let positive_or_inf = |x: f64| if x > 0.0 { x } else { f64::INFINITY };
    let l = &j.limit;
    let unbounded = j.joint_type == urdf_rs::JointType::Continuous || (l.lower == 0.0 && l.upper == 0.0);
    JointLimits {
        lower: if unbounded { f64::NEG_INFINITY } else { l.lower },
        upper: if unbounded { f64::INFINITY } else { l.upper },
        effort: positive_or_inf(l.effort),
        velocity: positive_or_inf(l.velocity),
    }
}
