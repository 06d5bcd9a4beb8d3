//! The robot as URDF, so other tools (Pinocchio, MuJoCo) load the same model: one link per
//! joint body (named after the frame that sits at the joint, if any), one fixed joint per
//! other named frame.

use std::fmt::Write;

use nalgebra::Matrix3;

use super::{Inertia, JointKind, Model};
use crate::spatial::Placement;

/// URDF roll-pitch-yaw of a rotation, `R = R_z(y) R_y(p) R_x(r)`.
fn rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let p = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    if p.cos().abs() > 1e-12 {
        [r[(2, 1)].atan2(r[(2, 2)]), p, r[(1, 0)].atan2(r[(0, 0)])]
    } else {
        // Gimbal lock: put the whole rotation about z into yaw.
        [0.0, p, (-r[(0, 1)]).atan2(r[(1, 1)])]
    }
}

fn origin(p: &Placement) -> String {
    let t = p.translation.vector;
    let [r, pi, y] = rpy(p.rotation.matrix());
    format!(
        "<origin xyz=\"{:?} {:?} {:?}\" rpy=\"{r:?} {pi:?} {y:?}\"/>",
        t.x, t.y, t.z
    )
}

fn inertial(i: &Inertia) -> String {
    let m = &i.rotational;
    format!(
        "<inertial><origin xyz=\"{:?} {:?} {:?}\" rpy=\"0 0 0\"/><mass value=\"{:?}\"/><inertia ixx=\"{:?}\" ixy=\"{:?}\" ixz=\"{:?}\" iyy=\"{:?}\" iyz=\"{:?}\" izz=\"{:?}\"/></inertial>",
        i.com.x, i.com.y, i.com.z, i.mass, m[(0, 0)], m[(0, 1)], m[(0, 2)], m[(1, 1)], m[(1, 2)], m[(2, 2)]
    )
}

/// Writes `model` as URDF text. Joint order in the file is the model's (so q is the same
/// vector in both); continuous joints are revolute joints without position limits. URDF has no
/// armature: a joint's is written as a comment after it.
pub fn model_to_urdf(model: &Model) -> String {
    let is_identity = |p: &Placement| {
        p.translation.vector.norm() < 1e-15
            && (p.rotation.matrix() - Matrix3::identity()).norm() < 1e-15
    };
    // The link of each body: the first frame at the joint itself, else "<joint>_link".
    let body_link: Vec<String> = model
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            model
                .frames
                .iter()
                .find(|f| f.parent.map(|p| p.0) == Some(j) && is_identity(&f.placement))
                .map(|f| f.name.clone())
                .unwrap_or_else(|| format!("{}_link", joint.name))
        })
        .collect();
    let base = model
        .frames
        .iter()
        .find(|f| f.parent.is_none() && is_identity(&f.placement))
        .map(|f| f.name.clone())
        .unwrap_or_else(|| "base".to_string());
    let link_of = |parent: Option<super::JointId>| match parent {
        Some(p) => body_link[p.0].clone(),
        None => base.clone(),
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "<?xml version=\"1.0\"?>\n<robot name=\"{}\">",
        model.name
    );
    let _ = writeln!(out, "  <link name=\"{base}\"/>");
    for (j, joint) in model.joints.iter().enumerate() {
        let _ = writeln!(
            out,
            "  <link name=\"{}\">{}</link>",
            body_link[j],
            inertial(&joint.inertia)
        );
        let l = &joint.limits;
        let kind = match joint.kind {
            JointKind::Revolute if !(l.lower.is_finite() && l.upper.is_finite()) => "continuous",
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        };
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        let limit = format!(
            "<limit lower=\"{:?}\" upper=\"{:?}\" effort=\"{:?}\" velocity=\"{:?}\"/>",
            finite(l.lower),
            finite(l.upper),
            finite(l.effort),
            finite(l.velocity)
        );
        let a = joint.axis.into_inner();
        let _ = writeln!(
            out,
            "  <joint name=\"{}\" type=\"{kind}\"><parent link=\"{}\"/><child link=\"{}\"/>{}<axis xyz=\"{:?} {:?} {:?}\"/>{limit}</joint>",
            joint.name,
            link_of(joint.parent),
            body_link[j],
            origin(&joint.placement),
            a.x,
            a.y,
            a.z
        );
        if joint.armature > 0.0 {
            // URDF has no field for it; say so in the file rather than drop it unseen.
            let _ = writeln!(
                out,
                "  <!-- joint {} armature {:?} (URDF has no field for it: set MuJoCo's joint armature or Pinocchio's model.armature to it) -->",
                joint.name, joint.armature
            );
        }
    }
    for f in &model.frames {
        let at_body = f
            .parent
            .map(|p| body_link[p.0] == f.name)
            .unwrap_or(f.name == base);
        if at_body {
            continue;
        }
        let _ = writeln!(out, "  <link name=\"{}\"/>", f.name);
        let _ = writeln!(
            out,
            "  <joint name=\"{}_fixed\" type=\"fixed\"><parent link=\"{}\"/><child link=\"{}\"/>{}</joint>",
            f.name,
            link_of(f.parent),
            f.name,
            origin(&f.placement)
        );
    }
    out.push_str("</robot>\n");
    out
}
