//! From a parsed [`ScenarioFile`] to the library's objects: the robot [`Model`], the
//! [`Grasp`], the initial [`GraspState`] — checking every value on the way.

use std::path::Path;

use nalgebra::{DVector, Matrix3, Vector2, Vector3};

use super::file::{
    ContactSection, JointKindName, MotionSpaceName, OriginSection, RobotSection, ScenarioFile,
    ShapeSection,
};
use super::{Scenario, ScenarioError};
use crate::contact::{
    ContactMask, ContactVariable, ElasticPad, ExtendedFinger, PadReference, Schedule,
};
use crate::grasp::{initial_contacts, solve_grasp_configuration, Grasp, GraspState};
use crate::input::number;
use crate::kinematics::{forward_kinematics, KinematicsData, MotionSpace};
use crate::model::{
    model_from_urdf_file, Inertia, Joint, JointKind, JointLimits, Model, ModelBuilder,
};
use crate::spatial::{euler_xyz, placement, Placement};
use crate::surface::{BoxFace, BoxShape, Shape};

/// Range checks that name the file and the field.
pub(crate) struct Check<'a> {
    pub file: &'a str,
}

impl Check<'_> {
    pub fn invalid(
        &self,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    pub fn positive(&self, field: impl Into<String>, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.invalid(field, number(x), "a finite number > 0"))
        }
    }

    pub fn non_negative(&self, field: impl Into<String>, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(self.invalid(field, number(x), "a finite number >= 0"))
        }
    }

    pub fn finite(&self, field: impl Into<String>, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.invalid(field, number(x), "a finite number"))
        }
    }

    pub fn finite_all(&self, field: &str, xs: &[f64]) -> Result<(), ScenarioError> {
        for (k, x) in xs.iter().enumerate() {
            self.finite(format!("{field}[{k}]"), *x)?;
        }
        Ok(())
    }

    pub fn len(
        &self,
        field: impl Into<String>,
        got: usize,
        expected: usize,
        what: &str,
    ) -> Result<(), ScenarioError> {
        if got == expected {
            Ok(())
        } else {
            Err(self.invalid(
                field,
                format!("a list of {got}"),
                format!("{expected} entries ({what})"),
            ))
        }
    }

    /// A name that other fields can refer to: non-empty and not taken by an earlier entry.
    /// The first repeat in `items` (the entries of the array `field`), as an error naming it.
    pub fn no_repeat(
        &self,
        field: &str,
        items: &[String],
        what: &str,
    ) -> Result<(), ScenarioError> {
        match (1..items.len()).find(|&k| items[..k].contains(&items[k])) {
            Some(k) => Err(self.invalid(
                format!("{field}[{k}]"),
                format!("\"{}\"", items[k]),
                format!("{what} not listed above: each may appear once"),
            )),
            None => Ok(()),
        }
    }

    fn unique_name<'n>(
        &self,
        field: impl Into<String>,
        name: &str,
        taken: impl IntoIterator<Item = &'n str>,
        what: &str,
    ) -> Result<(), ScenarioError> {
        let field = field.into();
        if name.trim().is_empty() {
            return Err(self.invalid(
                field,
                format!("\"{name}\""),
                format!("a non-empty {what} name"),
            ));
        }
        if taken.into_iter().any(|t| t == name) {
            return Err(self.invalid(
                field,
                format!("\"{name}\""),
                format!("a {what} name not used above; every {what} needs its own name"),
            ));
        }
        Ok(())
    }

    pub(super) fn origin(
        &self,
        field: &str,
        o: &OriginSection,
    ) -> Result<Placement, ScenarioError> {
        self.finite_all(&format!("{field}.xyz"), &o.xyz)?;
        self.finite_all(&format!("{field}.rpy"), &o.rpy)?;
        Ok(origin_placement(o))
    }
}

/// The placement of an [`OriginSection`] (URDF roll-pitch-yaw: R = R_z R_y R_x).
pub fn origin_placement(o: &OriginSection) -> Placement {
    let rx = euler_xyz(&Vector3::new(o.rpy[0], 0.0, 0.0));
    let ry = euler_xyz(&Vector3::new(0.0, o.rpy[1], 0.0));
    let rz = euler_xyz(&Vector3::new(0.0, 0.0, o.rpy[2]));
    placement(rz * ry * rx, Vector3::from(o.xyz))
}

/// Builds everything a run needs from a parsed file. `base_dir` resolves relative paths.
pub fn build(file: ScenarioFile, name: &str, base_dir: &Path) -> Result<Scenario, ScenarioError> {
    let c = Check { file: name };
    check_name(&c, &file.name)?;
    c.finite_all("gravity", &file.gravity)?;
    let model = build_model(&c, &file.robot, base_dir)?;
    let motion_space = match file.motion_space {
        MotionSpaceName::Planar => MotionSpace::Planar,
        MotionSpaceName::Spatial => MotionSpace::Spatial,
    };
    let object = build_shape(&c, &file.object.shape)?;
    c.positive("object.mass", file.object.mass)?;
    c.non_negative("object.friction", file.object.friction)?;
    let object_pose = c.origin("object.pose", &file.object.pose)?;
    let object_inertia = match file.object.inertia {
        Some(i) => {
            for (k, x) in i.iter().enumerate() {
                c.positive(format!("object.inertia[{k}]"), *x)?;
            }
            Vector3::from(i)
        }
        None => {
            let i = solid_inertia(&object, file.object.mass);
            for (k, x) in i.iter().enumerate() {
                c.positive(
                    format!("object.inertia[{k}] (of a solid of the shape and mass)"),
                    *x,
                )?;
            }
            i
        }
    };
    if file.contacts.is_empty() {
        return Err(c.invalid("contacts", "[]", "at least one [[contacts]] entry"));
    }
    for (i, s) in file.contacts.iter().enumerate() {
        let above = file.contacts[..i].iter().map(|s| s.finger.as_str());
        c.unique_name(format!("contacts[{i}].finger"), &s.finger, above, "finger")?;
        if let Some(j) = file.contacts[..i]
            .iter()
            .position(|t| t.tip_frame == s.tip_frame)
        {
            return Err(c.invalid(
                format!("contacts[{i}].tip_frame"),
                format!("\"{}\"", s.tip_frame),
                format!(
                    "a tip frame no other finger uses (contacts[{j}] touches with it): one fingertip makes one contact"
                ),
            ));
        }
    }
    let fingers = file
        .contacts
        .iter()
        .enumerate()
        .map(|(i, s)| build_finger(&c, i, s, &model, &object))
        .collect::<Result<Vec<_>, _>>()?;
    let mut grasp = Grasp {
        object,
        fingers,
        motion_space,
        nq: model.nq(),
    };
    let desired_forces: Vec<f64> = file.contacts.iter().map(|s| s.desired_force).collect();
    for (i, f) in desired_forces.iter().enumerate() {
        c.finite(format!("contacts[{i}].desired_force"), *f)?;
    }
    let pad_references = file
        .contacts
        .iter()
        .zip(&grasp.fingers)
        .enumerate()
        .map(|(i, (s, f))| pad_reference(&c, i, s, f.pad))
        .collect::<Result<Vec<_>, _>>()?;
    // Δl_d = |f_d| / k at the start, where the initial configuration is solved.
    let delta_l_d: Vec<f64> = pad_references
        .iter()
        .map(|r| r.compression(0.0).0)
        .collect();

    // The initial configuration: given, or solved so each tip touches its ξ.
    let joint_names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    c.len(
        "initial.q",
        file.initial.q.len(),
        model.nq(),
        &format!("one per joint, in order: {}", joint_names.join(", ")),
    )?;
    c.finite_all("initial.q", &file.initial.q)?;
    if let Some((k, x, j)) = first_past_limit(&model, &file.initial.q) {
        return Err(c.invalid(
            format!("initial.q[{k}]"),
            number(x),
            format!(
                "a value within the limits [{}, {}] of joint '{}'",
                number(j.limits.lower),
                number(j.limits.upper),
                j.name
            ),
        ));
    }
    let mut q = DVector::from_column_slice(&file.initial.q);
    if file.initial.solve {
        let xi = file
            .contacts
            .iter()
            .enumerate()
            .map(|(i, s)| {
                s.xi.map(Vector2::from).ok_or_else(|| {
                    c.invalid(
                        format!("contacts[{i}].xi"),
                        "(missing)",
                        "the initial contact point [u, v], needed by initial.solve = true",
                    )
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        q = solve_grasp_configuration(&model, &grasp, &object_pose, &xi, &delta_l_d, &q).map_err(
            |source| ScenarioError::Grasp {
                file: name.to_string(),
                source,
            },
        )?;
        check_solved_within_limits(&c, &model, &q)?;
    }
    let mut data = KinematicsData::new(&model);
    forward_kinematics(&model, &mut data, &q).map_err(|source| ScenarioError::Model {
        file: name.to_string(),
        source,
    })?;
    let contacts =
        initial_contacts(&grasp, &data, &object_pose).map_err(|source| ScenarioError::Grasp {
            file: name.to_string(),
            source,
        })?;
    for (finger, contact) in grasp.fingers.iter_mut().zip(&contacts) {
        finger.alignment = contact.alignment;
    }
    let initial_state = GraspState {
        q,
        eta: contacts.iter().map(|k| k.eta).collect(),
        delta_l: contacts.iter().map(|k| k.delta_l).collect(),
    };
    Ok(Scenario {
        name: name.to_string(),
        gravity: Vector3::from(file.gravity),
        object_pose,
        object_inertia,
        desired_forces,
        pad_references,
        model,
        grasp,
        initial_state,
        file,
    })
}

/// Contact `i`'s pad reference from its `force_schedule` and `standoff_schedule`: knot times
/// increasing, the force starting at `desired_force`, keeping its sign and a compression below
/// the rest length; the stand-off starting at 0, never negative, and only once the force has
/// reached 0 for good.
fn pad_reference(
    c: &Check,
    i: usize,
    s: &ContactSection,
    pad: ElasticPad,
) -> Result<PadReference, ScenarioError> {
    let scheduled = !s.force_schedule.is_empty() || !s.standoff_schedule.is_empty();
    if scheduled && s.desired_force == 0.0 {
        return Err(c.invalid(
            format!("contacts[{i}].desired_force"),
            number(s.desired_force),
            "a nonzero force for a contact with a schedule: the finger starts pressing on the object, and the sign says on which side",
        ));
    }
    within_pad(
        c,
        format!("contacts[{i}].desired_force"),
        s.desired_force,
        pad,
    )?;
    let force = schedule(
        c,
        &format!("contacts[{i}].force_schedule"),
        &s.force_schedule,
        s.desired_force,
        "desired_force",
    )?;
    check_scheduled_forces(c, i, s, pad)?;
    let standoff = schedule(
        c,
        &format!("contacts[{i}].standoff_schedule"),
        &s.standoff_schedule,
        0.0,
        "0",
    )?;
    for (k, [_, x]) in s.standoff_schedule.iter().enumerate() {
        c.non_negative(format!("contacts[{i}].standoff_schedule[{k}][1]"), *x)?;
    }
    if let Some([t, _]) = s.standoff_schedule.first() {
        let unloaded =
            force.final_value() == 0.0 && force.last_time().is_none_or(|last| *t >= last);
        if !unloaded {
            return Err(c.invalid(
                format!("contacts[{i}].standoff_schedule[0][0]"),
                number(*t),
                "a time at or after the force schedule's last knot, whose force must be 0: a tip backs off only once its pad is unloaded",
            ));
        }
    }
    Ok(PadReference {
        force,
        standoff,
        pad,
    })
}

/// Every scheduled force of contact `i` keeps `desired_force`'s sign (or is 0) and compresses
/// the pad less than its rest length.
fn check_scheduled_forces(
    c: &Check,
    i: usize,
    s: &ContactSection,
    pad: ElasticPad,
) -> Result<(), ScenarioError> {
    for (k, [_, f]) in s.force_schedule.iter().enumerate() {
        let field = format!("contacts[{i}].force_schedule[{k}][1]");
        if *f != 0.0 && f.signum() != s.desired_force.signum() {
            return Err(c.invalid(
                field,
                number(*f),
                format!(
                    "a force of desired_force's sign ({}) or 0: the sign says which side the finger pushes on",
                    number(s.desired_force)
                ),
            ));
        }
        within_pad(c, field, *f, pad)?;
    }
    Ok(())
}

/// A force `f` whose compression |f|/k is below the pad's rest length.
fn within_pad(c: &Check, field: String, f: f64, pad: ElasticPad) -> Result<(), ScenarioError> {
    if pad.compression_for(f) >= pad.rest_length {
        return Err(c.invalid(
            field,
            number(f),
            format!(
                "a force whose compression |f_d|/k is below the pad's rest length {} m",
                number(pad.rest_length)
            ),
        ));
    }
    Ok(())
}

/// The scenario's `name`: a plain file name (letters, digits, `_`, `-`, `.`, not starting
/// with `.`), since `ambidex run` writes into `out/<name>/` by default.
fn check_name(c: &Check, name: &str) -> Result<(), ScenarioError> {
    let plain = !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || matches!(ch, '_' | '-' | '.'));
    if plain {
        return Ok(());
    }
    Err(c.invalid(
        "name",
        format!("\"{name}\""),
        "a plain file name (letters, digits, '_', '-', '.'; not starting with '.'): runs write into out/<name>/",
    ))
}

/// One schedule's knots: finite, times ≥ 0 and strictly increasing, the first value `start`.
fn schedule(
    c: &Check,
    field: &str,
    knots: &[[f64; 2]],
    start: f64,
    start_name: &str,
) -> Result<Schedule, ScenarioError> {
    let mut last = -1.0;
    for (k, [t, x]) in knots.iter().enumerate() {
        c.non_negative(format!("{field}[{k}][0]"), *t)?;
        c.finite(format!("{field}[{k}][1]"), *x)?;
        if *t <= last {
            return Err(c.invalid(
                format!("{field}[{k}][0]"),
                number(*t),
                format!("a time after the previous knot's {}", number(last)),
            ));
        }
        last = *t;
    }
    if let Some([_, x]) = knots.first() {
        if *x != start {
            return Err(c.invalid(format!("{field}[0][1]"), number(*x), format!("{start_name} ({}): the schedule starts from the value it holds before, so it has no step", number(start))));
        }
    }
    Ok(Schedule::new(
        start,
        knots.iter().map(|[t, x]| (*t, *x)).collect(),
    ))
}

/// The solved initial configuration must respect the mechanical limits as the guess does: a
/// solution past them (a guess nearer another, unreachable, branch of the inverse kinematics)
/// would start the task with a joint the robot cannot reach.
fn check_solved_within_limits(
    c: &Check,
    model: &Model,
    q: &DVector<f64>,
) -> Result<(), ScenarioError> {
    match first_past_limit(model, q.as_slice()) {
        None => Ok(()),
        Some((k, x, j)) => Err(c.invalid(
            format!("initial.q[{k}]"),
            format!("a guess that initial.solve takes to {}", number(x)),
            format!(
                "a guess from which the solved joint '{}' stays within its limits [{}, {}]: \
                 start nearer a reachable configuration, or move the contacts' xi",
                j.name,
                number(j.limits.lower),
                number(j.limits.upper)
            ),
        )),
    }
}

/// The first joint of `q` past its position limits ([`JointLimits::passed`]): its index, value
/// and joint.
fn first_past_limit<'m>(model: &'m Model, q: &[f64]) -> Option<(usize, f64, &'m Joint)> {
    q.iter()
        .zip(&model.joints)
        .enumerate()
        .find(|(_, (x, j))| j.limits.passed(**x).is_some())
        .map(|(k, (x, j))| (k, *x, j))
}

fn build_model(c: &Check, robot: &RobotSection, base_dir: &Path) -> Result<Model, ScenarioError> {
    let model_err = |source| ScenarioError::Model {
        file: c.file.to_string(),
        source,
    };
    let mut builder = match (&robot.urdf, robot.joints.is_empty()) {
        (Some(_), false) => {
            return Err(c.invalid(
                "robot",
                "both `urdf` and [[robot.joints]]",
                "either a URDF file or inline joints, not both",
            ))
        }
        (None, true) => {
            return Err(c.invalid(
                "robot",
                "neither `urdf` nor [[robot.joints]]",
                "a URDF file (robot.urdf = \"...\") or inline [[robot.joints]]",
            ))
        }
        (Some(path), true) => {
            let full = base_dir.join(path);
            if !full.is_file() {
                return Err(c.invalid(
                    "robot.urdf",
                    format!("\"{path}\""),
                    format!(
                        "an existing URDF file, relative to the scenario file's folder ({} was not found)",
                        full.display()
                    ),
                ));
            }
            let urdf = model_from_urdf_file(&full).map_err(model_err)?;
            ModelBuilder::from_model(urdf.model)
        }
        (None, false) => ModelBuilder::new("inline"),
    };
    for (k, j) in robot.joints.iter().enumerate() {
        let field = format!("robot.joints[{k}]");
        let above = robot.joints[..k].iter().map(|j| j.name.as_str());
        c.unique_name(format!("{field}.name"), &j.name, above, "joint")?;
        let parent = match &j.parent {
            None => None,
            Some(p) => Some(builder.joint_id(p).ok_or_else(|| {
                c.invalid(
                    format!("{field}.parent"),
                    format!("\"{p}\""),
                    "the name of a joint defined above this one",
                )
            })?),
        };
        let origin = c.origin(&format!("{field}.origin"), &j.origin)?;
        c.finite_all(&format!("{field}.axis"), &j.axis)?;
        let norm = Vector3::from(j.axis).norm();
        if !(norm.is_finite() && norm >= 1e-9) {
            return Err(c.invalid(
                format!("{field}.axis"),
                format!("{:?}", j.axis),
                "a non-zero direction, e.g. [0.0, 0.0, 1.0]",
            ));
        }
        let limits = match &j.limits {
            None => JointLimits::NONE,
            Some(l) => {
                c.finite(format!("{field}.limits.lower"), l.lower)?;
                c.finite(format!("{field}.limits.upper"), l.upper)?;
                if l.lower > l.upper {
                    return Err(c.invalid(
                        format!("{field}.limits"),
                        format!("[{}, {}]", number(l.lower), number(l.upper)),
                        "lower <= upper",
                    ));
                }
                JointLimits {
                    lower: l.lower,
                    upper: l.upper,
                    effort: l
                        .effort
                        .map(|e| c.positive(format!("{field}.limits.effort"), e))
                        .transpose()?
                        .unwrap_or(f64::INFINITY),
                    velocity: l
                        .velocity
                        .map(|v| c.positive(format!("{field}.limits.velocity"), v))
                        .transpose()?
                        .unwrap_or(f64::INFINITY),
                }
            }
        };
        let inertia = match &j.inertia {
            None => Inertia::zero(),
            Some(i) => {
                c.non_negative(format!("{field}.inertia.mass"), i.mass)?;
                c.finite_all(&format!("{field}.inertia.com"), &i.com)?;
                for (n, x) in i.diagonal.iter().enumerate() {
                    c.non_negative(format!("{field}.inertia.diagonal[{n}]"), *x)?;
                }
                Inertia {
                    mass: i.mass,
                    com: Vector3::from(i.com),
                    rotational: Matrix3::from_diagonal(&Vector3::from(i.diagonal)),
                }
            }
        };
        let kind = match j.kind {
            JointKindName::Revolute => JointKind::Revolute,
            JointKindName::Prismatic => JointKind::Prismatic,
        };
        let armature = c.non_negative(format!("{field}.armature"), j.armature)?;
        let id = builder
            .add_joint(
                &j.name,
                kind,
                parent,
                origin,
                Vector3::from(j.axis),
                limits,
                inertia,
            )
            .map_err(model_err)?;
        builder.set_armature(id, armature).map_err(model_err)?;
    }
    for (k, f) in robot.frames.iter().enumerate() {
        let field = format!("robot.frames[{k}]");
        if builder.frame(&f.name).is_some() {
            return Err(c.invalid(
                format!("{field}.name"),
                format!("\"{}\"", f.name),
                "a frame name not used by an earlier frame or a URDF link",
            ));
        }
        c.unique_name(format!("{field}.name"), &f.name, [], "frame")?;
        let origin = c.origin(&format!("{field}.origin"), &f.origin)?;
        let (parent, base) = if let Some(frame) = builder.frame(&f.parent) {
            (frame.parent, frame.placement)
        } else if let Some(joint) = builder.joint_id(&f.parent) {
            (Some(joint), Placement::identity())
        } else {
            return Err(c.invalid(
                format!("{field}.parent"),
                format!("\"{}\"", f.parent),
                "the name of a joint, a URDF link or a frame defined above",
            ));
        };
        builder
            .add_frame(&f.name, parent, base * origin)
            .map_err(model_err)?;
    }
    Ok(builder.build())
}

fn build_shape(c: &Check, s: &ShapeSection) -> Result<Shape, ScenarioError> {
    let surf = |source| ScenarioError::Surface {
        file: c.file.to_string(),
        source,
    };
    match s {
        ShapeSection::Box {
            half_extents,
            face_origins,
        } => {
            let mut b = BoxShape::new(Vector3::from(*half_extents)).map_err(surf)?;
            for (face, u0) in face_origins {
                let f = BoxFace::from_name(face).ok_or_else(|| {
                    c.invalid(
                        format!("object.shape.face_origins.\"{face}\""),
                        number(*u0),
                        "a face name: \"+x\", \"-x\", \"+y\", \"-y\", \"+z\" or \"-z\"",
                    )
                })?;
                b = b.with_face_origin(f, *u0).map_err(surf)?;
            }
            Ok(Shape::Box(b))
        }
        ShapeSection::Sphere { radius } => Shape::sphere(*radius).map_err(surf),
        ShapeSection::Ellipsoid { semi_axes } => {
            Shape::ellipsoid(Vector3::from(*semi_axes)).map_err(surf)
        }
        ShapeSection::Cylinder {
            radius,
            half_length,
        } => Shape::cylinder(*radius, *half_length).map_err(surf),
    }
}

/// Principal moments of a homogeneous solid of the shape (kg m²).
fn solid_inertia(shape: &Shape, m: f64) -> Vector3<f64> {
    match shape {
        Shape::Box(b) => {
            let e = b.half_extents() * 2.0;
            Vector3::new(
                e.y * e.y + e.z * e.z,
                e.x * e.x + e.z * e.z,
                e.x * e.x + e.y * e.y,
            ) * (m / 12.0)
        }
        Shape::Sphere(s) => Vector3::repeat(0.4 * m * s.radius() * s.radius()),
        Shape::Ellipsoid(e) => {
            let a = e.semi_axes();
            Vector3::new(
                a.y * a.y + a.z * a.z,
                a.x * a.x + a.z * a.z,
                a.x * a.x + a.y * a.y,
            ) * (m / 5.0)
        }
        Shape::Cylinder(cyl) => {
            let (r, l) = (cyl.radius(), 2.0 * cyl.half_length());
            let side = m * (3.0 * r * r + l * l) / 12.0;
            Vector3::new(side, side, 0.5 * m * r * r)
        }
    }
}

fn build_finger(
    c: &Check,
    i: usize,
    s: &ContactSection,
    model: &Model,
    object: &Shape,
) -> Result<ExtendedFinger, ScenarioError> {
    let field = format!("contacts[{i}]");
    let frame = |what: &str, name: &str| {
        model.frame_id(name).map_err(|_| {
            c.invalid(
                format!("{field}.{what}"),
                format!("\"{name}\""),
                format!(
                    "a frame of the robot: {}",
                    model
                        .frames
                        .iter()
                        .map(|f| f.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
    };
    let tip_frame = frame("tip_frame", &s.tip_frame)?;
    let palm_frame = frame("palm_frame", &s.palm_frame)?;
    let carries_tip = match (
        model.frame(palm_frame).parent,
        model.frame(tip_frame).parent,
    ) {
        (None, _) => true,
        (Some(palm), Some(tip)) => model.supports(palm, tip),
        (Some(_), None) => false,
    };
    if !carries_tip {
        return Err(c.invalid(
            format!("{field}.palm_frame"),
            format!("\"{}\"", s.palm_frame),
            format!(
                "a frame on the path from the robot's root to tip_frame \"{}\" (the palm that carries the finger)",
                s.tip_frame
            ),
        ));
    }
    let chart = object.chart_by_name(&s.chart).ok_or_else(|| {
        c.invalid(
            format!("{field}.chart"),
            format!("\"{}\"", s.chart),
            format!(
                "a chart of the object: {}",
                object
                    .charts()
                    .filter_map(|(id, _)| object.chart_name(id))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })?;
    if let (Some(xi), Some(ch)) = (s.xi, object.chart(chart)) {
        c.finite_all(&format!("{field}.xi"), &xi)?;
        let d = ch.domain();
        if !d.contains(&Vector2::from(xi)) {
            return Err(c.invalid(
                format!("{field}.xi"),
                format!("{xi:?}"),
                format!(
                    "a point of chart \"{}\": u in [{}, {}]{}, v in [{}, {}]",
                    s.chart,
                    number(d.u_min),
                    number(d.u_max),
                    if d.u_periodic { " (periodic)" } else { "" },
                    number(d.v_min),
                    number(d.v_max)
                ),
            ));
        }
    }
    let pad = ElasticPad {
        rest_length: c.positive(format!("{field}.pad.rest_length"), s.pad.rest_length)?,
        stiffness: c.positive(format!("{field}.pad.stiffness"), s.pad.stiffness)?,
        damping: c.non_negative(format!("{field}.pad.damping"), s.pad.damping)?,
    };
    let mut vars = Vec::new();
    for (k, name) in s.free.iter().enumerate() {
        let v = ContactVariable::ALL
            .iter()
            .find(|v| v.name() == name)
            .ok_or_else(|| {
                c.invalid(
                    format!("{field}.free[{k}]"),
                    format!("\"{name}\""),
                    "one of \"u\", \"v\", \"theta1\", \"theta2\", \"theta3\"",
                )
            })?;
        if vars.contains(v) {
            return Err(c.invalid(
                format!("{field}.free[{k}]"),
                format!("\"{name}\""),
                "each variable once",
            ));
        }
        vars.push(*v);
    }
    Ok(ExtendedFinger {
        name: s.finger.clone(),
        tip_frame,
        palm_frame,
        alignment: Matrix3::identity(),
        chart,
        pad,
        mask: ContactMask::new(&vars),
    })
}
