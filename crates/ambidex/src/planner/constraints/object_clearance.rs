use nalgebra::{DVector, Point3, Vector3};

use super::{object_pose, Constraint};
use crate::grasp::Grasp;
use crate::kinematics::{point_velocity, KinematicsData};
use crate::model::{FrameId, JointId, Model};
use crate::planner::tasks::TaskContext;
use crate::spatial::Placement;

/// Below this fraction of the clearance the cost goes on linearly (see [`ObjectClearance`]).
const LINEAR_BELOW: f64 = 0.25;

/// Where a finger link ends: at the next joint of the finger (its frame before that joint's
/// motion, which is rigid on this link, even for a prismatic next joint), or at the fingertip
/// frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LinkEnd {
    Joint(JointId),
    Frame(FrameId),
}

/// A point on a finger link: `fraction` of the way from the origin of `joint` (the joint that
/// moves the link) to the link's `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LinkPoint {
    finger: usize,
    joint: JointId,
    end: LinkEnd,
    fraction: f64,
}

/// Finger–object clearance, beyond the paper's two constraints: (30) names the grasped object
/// among the obstacles a cost can keep the fingers from, and on a curved object a finger's
/// links can wrap into it while its tip slides. Over points spread along every finger link
/// (the joints between the palm frame and the tip frame: `points_per_link` per link, from the
/// joint's origin towards the next joint or the tip, the tip itself excluded, as its pad
/// touches the object by design), with d the signed distance from the object's surface at its
/// desired pose T_od,i (the finger's main-task target, as the on-object points of
/// [`super::FingerCollision`]): `c = k (d_s/d − 1)²` for `d_s/4 ≤ d ≤ d_s`, and 0 beyond d_s.
/// Like (77) it grows as 1/d² as d falls (to 9k at d_s/4), but its slope is zero at d_s, so
/// the planned joint rates stay continuous when a point comes within d_s ((77)'s slope there,
/// k/d_s², is large at a clearance of millimetres). Below d_s/4 it goes on along its tangent
/// there (33k at the surface, more inside), so it stays finite and its gradient keeps pushing
/// the link out.
///
/// What it does not cover: the palm and arm links; a detached finger's links are measured
/// against the pose the object had when it let go (its own main-task target); a cylinder's
/// distance is to its side extended past the ends. The distal link's points near the tip lie
/// about the pad's length l − Δl off the surface, so d_s must stay well below it, or the cost
/// never returns to zero.
#[derive(Debug, Clone)]
pub struct ObjectClearance {
    /// d_s (m).
    pub clearance: f64,
    /// k.
    pub gain: f64,
    /// γ of (30).
    pub weight: f64,
    initial: Placement,
    coordinates: [f64; 6],
    points: Vec<LinkPoint>,
}

impl ObjectClearance {
    /// The cost d_s = `clearance`, k = `gain`, γ = `weight` over `points_per_link` points of
    /// every link of every finger of `grasp`, the object starting at `initial`.
    pub fn new(
        model: &Model,
        grasp: &Grasp,
        initial: Placement,
        clearance: f64,
        gain: f64,
        weight: f64,
        points_per_link: usize,
    ) -> Self {
        let space = grasp.motion_space;
        let mut coordinates = [0.0; 6];
        space.pose_coordinates(&initial, &mut coordinates[..space.dim()]);
        let mut points = Vec::new();
        for (i, f) in grasp.fingers.iter().enumerate() {
            let palm = model.frame_support(f.palm_frame);
            let chain: Vec<JointId> = model
                .frame_support(f.tip_frame)
                .iter()
                .copied()
                .filter(|j| !palm.contains(j))
                .collect();
            for (k, &joint) in chain.iter().enumerate() {
                let end = chain
                    .get(k + 1)
                    .map_or(LinkEnd::Frame(f.tip_frame), |&next| LinkEnd::Joint(next));
                for s in 0..points_per_link {
                    points.push(LinkPoint {
                        finger: i,
                        joint,
                        end,
                        fraction: s as f64 / points_per_link as f64,
                    });
                }
            }
        }
        Self {
            clearance,
            gain,
            weight,
            initial,
            coordinates,
            points,
        }
    }

    /// How many points the cost measures.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// (c, ∂c/∂d) at signed distance d.
    fn term(&self, d: f64) -> (f64, f64) {
        let ds = self.clearance;
        if d > ds {
            return (0.0, 0.0);
        }
        let at = |d: f64| {
            let excess = ds / d - 1.0;
            (
                self.gain * excess * excess,
                -2.0 * self.gain * excess * ds / (d * d),
            )
        };
        let floor = LINEAR_BELOW * ds;
        if d >= floor {
            return at(d);
        }
        let (c, slope) = at(floor);
        (c + slope * (d - floor), slope)
    }

    /// The point `p` (Σ_b), its signed distance from the object and the unit gradient of that
    /// distance with respect to `p`.
    fn distance(&self, ctx: &TaskContext, point: &LinkPoint) -> (Vector3<f64>, f64, Vector3<f64>) {
        let data: &KinematicsData = &ctx.kinematics.kinematics;
        let start = data.joint_placements[point.joint.0].translation.vector;
        let end = match point.end {
            LinkEnd::Joint(j) => {
                let origin = ctx.model.joint(j).placement.translation.vector;
                data.joint_placements[point.joint.0]
                    .transform_point(&Point3::from(origin))
                    .coords
            }
            LinkEnd::Frame(f) => data.frame_placements[f.0].translation.vector,
        };
        let p = start + (end - start) * point.fraction;
        let object = object_pose(ctx, point.finger, &self.initial, &self.coordinates);
        let local = object.inverse_transform_point(&Point3::from(p)).coords;
        let shape = &ctx.grasp.object;
        let proj = shape.project(&local);
        let d = proj.signed_distance;
        let closest = shape.eval(proj.chart, &proj.xi);
        let away = match closest {
            Some(c) if d.abs() > 1e-12 => (local - c.position) / d,
            Some(c) => c.normal,
            None => Vector3::zeros(),
        };
        (p, d, object.rotation * away)
    }

    /// The smallest signed distance of a link point from the object (m).
    pub fn min_clearance(&self, ctx: &TaskContext) -> f64 {
        self.points
            .iter()
            .map(|pt| self.distance(ctx, pt).1)
            .fold(f64::INFINITY, f64::min)
    }
}

impl Constraint for ObjectClearance {
    fn name(&self) -> &str {
        "object_clearance"
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn cost(&self, ctx: &TaskContext) -> f64 {
        self.points
            .iter()
            .map(|pt| self.term(self.distance(ctx, pt).1).0)
            .sum()
    }

    fn reads_finger_frames(&self) -> bool {
        true
    }

    fn add_gradient(&self, ctx: &TaskContext, scale: f64, gradient: &mut DVector<f64>) -> f64 {
        let data = &ctx.kinematics.kinematics;
        let mut cost = 0.0;
        for pt in &self.points {
            let (p, d, away) = self.distance(ctx, pt);
            let (c, dc_dd) = self.term(d);
            cost += c;
            if dc_dd == 0.0 {
                continue;
            }
            // ∂d/∂q_k = awayᵀ ∂p/∂q_k: the point rides on the link of `pt.joint`.
            for &k in ctx.model.joint_support(pt.joint) {
                let dp = point_velocity(ctx.model, data, k, &p);
                gradient[k.0] += scale * dc_dd * away.dot(&dp);
            }
        }
        cost
    }

    fn channels(&self) -> Vec<String> {
        vec!["min_link_clearance".into()]
    }

    fn record(&self, ctx: &TaskContext, out: &mut [f64]) {
        out[0] = self.min_clearance(ctx);
    }
}
