use std::collections::HashMap;

use nalgebra::{Matrix3, Unit, Vector3};

use super::{Inertia, ModelError};
use crate::input::number;
use crate::spatial::Placement;

/// Index of a joint in [`Model::joints`]; also its index in q, q̇ and τ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct JointId(pub usize);

/// Index of a named frame in [`Model::frames`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FrameId(pub usize);

/// The one-degree-of-freedom joints of the tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis by q (rad).
    Revolute,
    /// Translation along the joint axis by q (m).
    Prismatic,
}

/// Position, velocity and effort limits of a joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m); `-inf` for a continuous joint.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for a continuous joint.
    pub upper: f64,
    /// Largest |τ| (N m or N); `inf` where unknown.
    pub effort: f64,
    /// Largest |q̇| (rad/s or m/s); `inf` where unknown.
    pub velocity: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: Self = Self {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        effort: f64::INFINITY,
        velocity: f64::INFINITY,
    };

    /// The position limit `q` is past, if any (`lower` below it, `upper` above it).
    pub fn passed(&self, q: f64) -> Option<f64> {
        if q < self.lower {
            Some(self.lower)
        } else if q > self.upper {
            Some(self.upper)
        } else {
            None
        }
    }
}

/// A joint and the body it moves.
///
/// The joint frame sits at `parent frame * placement * motion(q)`, where the motion is a
/// rotation about (revolute) or a translation along (prismatic) `axis`, given in the joint
/// frame. The parent frame is the parent joint's frame, or the base frame Σ_b at the root.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Unique name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint whose body carries this joint; `None` at the base.
    pub parent: Option<JointId>,
    /// Placement of the joint frame at q = 0 in the parent's frame.
    pub placement: Placement,
    /// Unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
    /// The inertia of the body moved by this joint, in the joint frame (merged with every body
    /// fixed to it).
    pub inertia: Inertia,
    /// Armature: the inertia the joint's actuator reflects onto it (a rotor turning N times
    /// faster behind an N:1 gear: N² J_rotor; kg m², or kg for a prismatic joint). It adds to
    /// M's diagonal entry only, as MuJoCo's and Pinocchio's `armature` do; 0 by default.
    pub armature: f64,
}

/// A named frame rigidly attached to a joint's body (or to the base): a link frame, a palm
/// frame Σ_h, a finger frame Σ_f.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Unique name.
    pub name: String,
    /// The joint whose body carries the frame; `None` for frames fixed to the base.
    pub parent: Option<JointId>,
    /// Placement in the parent joint's frame (or in Σ_b).
    pub placement: Placement,
}

/// An immutable kinematic tree. Joints are stored parents first: `parent < child`.
///
/// Algorithms never modify the model; they write into a workspace (see
/// [`crate::kinematics::KinematicsData`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The model's name.
    pub name: String,
    /// Joints, parents before children.
    pub joints: Vec<Joint>,
    /// Named frames.
    pub frames: Vec<Frame>,
    /// For each joint, the joints from the root down to and including it (its support).
    support: Vec<Vec<JointId>>,
}

impl Model {
    /// Number of joints, the size of q, q̇ and τ.
    pub fn nq(&self) -> usize {
        self.joints.len()
    }

    /// The joint with this name.
    pub fn joint_id(&self, name: &str) -> Result<JointId, ModelError> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .map(JointId)
            .ok_or_else(|| ModelError::UnknownName {
                what: "joint",
                name: name.to_string(),
                known: join_names(self.joints.iter().map(|j| j.name.as_str())),
            })
    }

    /// The frame with this name.
    pub fn frame_id(&self, name: &str) -> Result<FrameId, ModelError> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .map(FrameId)
            .ok_or_else(|| ModelError::UnknownName {
                what: "frame",
                name: name.to_string(),
                known: join_names(self.frames.iter().map(|f| f.name.as_str())),
            })
    }

    /// The joint.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.0]
    }

    /// The frame.
    pub fn frame(&self, id: FrameId) -> &Frame {
        &self.frames[id.0]
    }

    /// The joints that move a frame, root first: the non-zero columns of its Jacobian.
    pub fn frame_support(&self, id: FrameId) -> &[JointId] {
        match self.frames[id.0].parent {
            Some(j) => &self.support[j.0],
            None => &[],
        }
    }

    /// The joints from the root down to and including `id`.
    pub fn joint_support(&self, id: JointId) -> &[JointId] {
        &self.support[id.0]
    }

    /// Whether joint `ancestor` moves joint `id` (a joint supports itself).
    pub fn supports(&self, ancestor: JointId, id: JointId) -> bool {
        self.support[id.0].contains(&ancestor)
    }

    /// Checks a configuration-sized vector's length.
    pub fn check_len(&self, what: &'static str, len: usize) -> Result<(), ModelError> {
        if len == self.nq() {
            Ok(())
        } else {
            Err(ModelError::WrongLength {
                what,
                got: len,
                expected: self.nq(),
            })
        }
    }
}

fn join_names<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let all: Vec<&str> = names.collect();
    if all.is_empty() {
        "(none)".to_string()
    } else {
        all.join(", ")
    }
}

/// Builds a [`Model`] joint by joint, checking every value.
#[derive(Debug, Clone, Default)]
pub struct ModelBuilder {
    name: String,
    joints: Vec<Joint>,
    frames: Vec<Frame>,
    /// The joints' and the frames' indices by name (a URDF may have many thousand links).
    joint_index: HashMap<String, usize>,
    frame_index: HashMap<String, usize>,
}

impl ModelBuilder {
    /// A new, empty tree.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            ..Self::default()
        }
    }

    /// Reopens a finished model to add joints and frames.
    pub fn from_model(model: Model) -> Self {
        // The first of two equal names, as `Model::joint_id` and `frame_id` find.
        let index = |names: Vec<&String>| {
            let mut index = HashMap::new();
            for (k, n) in names.into_iter().enumerate() {
                index.entry(n.clone()).or_insert(k);
            }
            index
        };
        Self {
            joint_index: index(model.joints.iter().map(|j| &j.name).collect()),
            frame_index: index(model.frames.iter().map(|f| &f.name).collect()),
            name: model.name,
            joints: model.joints,
            frames: model.frames,
        }
    }

    /// The frame with this name, if added already.
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frame_index.get(name).map(|&k| &self.frames[k])
    }

    /// The joint with this name, if added already.
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name).map(JointId)
    }

    /// Adds a joint under `parent` (a joint added before, or `None` for the base).
    ///
    #[allow(clippy::too_many_arguments)]
    pub fn add_joint(
        &mut self,
        name: &str,
        kind: JointKind,
        parent: Option<JointId>,
        placement: Placement,
        axis: Vector3<f64>,
        limits: JointLimits,
        inertia: Inertia,
    ) -> Result<JointId, ModelError> {
        if self.joint_index.contains_key(name) {
            return Err(ModelError::DuplicateName {
                what: "joint",
                name: name.to_string(),
            });
        }
        if let Some(p) = parent {
            if p.0 >= self.joints.len() {
                return Err(ModelError::UnknownParent {
                    what: "joint",
                    name: name.to_string(),
                    parent: format!("joint #{}", p.0),
                });
            }
        }
        check_placement("joint", name, &placement)?;
        let bad =
            |field: &'static str, value: String, expected: &'static str| ModelError::BadValue {
                element: "joint",
                name: name.to_string(),
                field,
                value,
                expected,
            };
        let norm = axis.norm();
        if !norm.is_finite() || norm < 1e-9 {
            return Err(bad(
                "axis",
                format!("{:?}", axis.as_slice()),
                "a finite, non-zero vector",
            ));
        }
        if limits.lower.is_nan() || limits.upper.is_nan() || limits.lower > limits.upper {
            return Err(bad(
                "limits",
                format!("[{}, {}]", limits.lower, limits.upper),
                "lower <= upper",
            ));
        }
        if limits.effort.is_nan() || limits.effort < 0.0 {
            return Err(bad("effort", limits.effort.to_string(), "a value >= 0"));
        }
        if limits.velocity.is_nan() || limits.velocity < 0.0 {
            return Err(bad("velocity", limits.velocity.to_string(), "a value >= 0"));
        }
        check_inertia("joint", name, &inertia)?;
        let id = JointId(self.joints.len());
        self.joint_index.insert(name.to_string(), id.0);
        self.joints.push(Joint {
            name: name.to_string(),
            kind,
            parent,
            placement,
            axis: Unit::new_normalize(axis),
            limits,
            inertia,
            armature: 0.0,
        });
        Ok(id)
    }

    /// Adds a frame fixed to a joint's body (or to the base).
    pub fn add_frame(
        &mut self,
        name: &str,
        parent: Option<JointId>,
        placement: Placement,
    ) -> Result<FrameId, ModelError> {
        if self.frame_index.contains_key(name) {
            return Err(ModelError::DuplicateName {
                what: "frame",
                name: name.to_string(),
            });
        }
        if let Some(p) = parent {
            if p.0 >= self.joints.len() {
                return Err(ModelError::UnknownParent {
                    what: "frame",
                    name: name.to_string(),
                    parent: format!("joint #{}", p.0),
                });
            }
        }
        check_placement("frame", name, &placement)?;
        self.frame_index.insert(name.to_string(), self.frames.len());
        self.frames.push(Frame {
            name: name.to_string(),
            parent,
            placement,
        });
        Ok(FrameId(self.frames.len() - 1))
    }

    /// Adds inertia to the body of a joint (bodies fixed to it, merged).
    pub fn add_inertia(&mut self, joint: JointId, inertia: &Inertia) -> Result<(), ModelError> {
        let Some(j) = self.joints.get_mut(joint.0) else {
            return Err(ModelError::UnknownParent {
                what: "inertia",
                name: format!("joint #{}", joint.0),
                parent: format!("joint #{}", joint.0),
            });
        };
        check_inertia("joint", &j.name.clone(), inertia)?;
        j.inertia = j.inertia.combined(inertia);
        Ok(())
    }

    /// Sets a joint's armature (see [`Joint::armature`]): finite and ≥ 0.
    pub fn set_armature(&mut self, joint: JointId, armature: f64) -> Result<(), ModelError> {
        let Some(j) = self.joints.get_mut(joint.0) else {
            return Err(ModelError::UnknownParent {
                what: "armature",
                name: format!("joint #{}", joint.0),
                parent: format!("joint #{}", joint.0),
            });
        };
        if !(armature.is_finite() && armature >= 0.0) {
            return Err(ModelError::BadValue {
                element: "joint",
                name: j.name.clone(),
                field: "armature",
                value: number(armature),
                expected: "a finite value >= 0 (kg m², or kg for a prismatic joint)",
            });
        }
        j.armature = armature;
        Ok(())
    }

    /// The finished model.
    pub fn build(self) -> Model {
        let mut support: Vec<Vec<JointId>> = Vec::with_capacity(self.joints.len());
        for (i, j) in self.joints.iter().enumerate() {
            let mut s = j.parent.map(|p| support[p.0].clone()).unwrap_or_default();
            s.push(JointId(i));
            support.push(s);
        }
        Model {
            name: self.name,
            joints: self.joints,
            frames: self.frames,
            support,
        }
    }
}

fn check_placement(element: &'static str, name: &str, p: &Placement) -> Result<(), ModelError> {
    let finite = p.translation.vector.iter().all(|x| x.is_finite())
        && p.rotation.matrix().iter().all(|x| x.is_finite());
    if finite {
        Ok(())
    } else {
        Err(ModelError::BadValue {
            element,
            name: name.to_string(),
            field: "origin",
            value: format!(
                "translation {:?}, rotation {:?}",
                p.translation.vector.as_slice(),
                p.rotation.matrix().as_slice()
            ),
            expected: "finite numbers (check the origins of this element and its parents)",
        })
    }
}

fn check_inertia(element: &'static str, name: &str, i: &Inertia) -> Result<(), ModelError> {
    let bad = |field: &'static str, value: String, expected: &'static str| ModelError::BadValue {
        element,
        name: name.to_string(),
        field,
        value,
        expected,
    };
    if !i.mass.is_finite() || i.mass < 0.0 {
        return Err(bad("mass", i.mass.to_string(), "a finite value >= 0 (kg)"));
    }
    if !i.com.iter().all(|x| x.is_finite()) {
        return Err(bad(
            "com",
            format!("{:?}", i.com.as_slice()),
            "finite numbers",
        ));
    }
    if !positive_semi_definite(&i.rotational) {
        return Err(bad(
            "inertia",
            format!("{:?}", i.rotational.as_slice()),
            "a finite, symmetric, positive semi-definite 3x3 matrix (kg m^2)",
        ));
    }
    Ok(())
}

/// Whether a 3x3 matrix is finite, symmetric and positive semi-definite, up to rounding (an
/// eigenvalue down to -1e-12 (1 + the largest entry) passes).
pub(crate) fn positive_semi_definite(r: &Matrix3<f64>) -> bool {
    let finite = r.iter().all(|x| x.is_finite());
    let scale = r.abs().max();
    let symmetric = finite && (r - r.transpose()).abs().max() <= 1e-9 * (1.0 + scale);
    // Eigenvalues of the matrix scaled to entries of at most 1, with a bounded iteration: a
    // finite but huge tensor can neither overflow nor loop.
    symmetric
        && (scale == 0.0
            || nalgebra::SymmetricEigen::try_new(r / scale, 1e-14, 1000).is_some_and(|e| {
                e.eigenvalues
                    .iter()
                    .all(|&x| x >= -1e-12 * (1.0 + 1.0 / scale))
            }))
}
