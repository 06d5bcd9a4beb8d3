use nalgebra::{DVector, Matrix3x2, Point3, Vector2, Vector3};

use super::{object_pose, Constraint};
use crate::kinematics::MotionSpace;
use crate::planner::tasks::TaskContext;
use crate::spatial::Placement;

/// Where a finger is, for the distances d_{ii'} of (76)-(77).
#[derive(Debug, Clone, PartialEq)]
pub enum FingerPoints {
    /// The finger frame origins o_{f_i} from the robot's forward kinematics: functions of q.
    TipFrames,
    /// The finger frame origins as the contact variables place them on the object at its desired
    /// pose: `T_od,i (c°(ξ_i) + (l_i − Δl_i) n̂°(ξ_i))`, equal to o_{f_i} wherever the main task
    /// holds, but functions of the chart coordinates ξ: the cost then pulls on the sliding
    /// contacts, so the supervisor's metric (35) sees the sliding tasks (their Jacobians act on ξ
    /// alone, so ∇C J_h† would vanish for a cost of q only).
    /// T_od,i is finger i's main-task target ([`TaskContext::object_targets`]: the object's
    /// x_od(t), or a detached finger's own), `initial` where the context has none.
    OnObject {
        /// The object's initial pose (the desired one while it is held, as in the case study).
        initial: Placement,
        /// Its pose coordinates in the grasp's motion space (the first dim entries).
        coordinates: [f64; 6],
    },
}

impl FingerPoints {
    /// [`FingerPoints::OnObject`] for an object starting at `initial`, in the grasp's motion
    /// space `space`.
    pub fn on_object(space: MotionSpace, initial: Placement) -> Self {
        let mut coordinates = [0.0; 6];
        space.pose_coordinates(&initial, &mut coordinates[..space.dim()]);
        FingerPoints::OnObject {
            initial,
            coordinates,
        }
    }
}

/// A finger's point and, for [`FingerPoints::OnObject`], its derivative with respect to ξ_i.
type FingerPoint = (Vector3<f64>, Option<Matrix3x2<f64>>);

/// How many fingers' points one pass over the pairs keeps; the points of fingers past these
/// are recomputed for each pair (the same values, only slower).
const KEPT_POINTS: usize = 8;

/// The fingers' points of one pass over the pairs, each computed once.
struct PointCache<'c, 'a> {
    constraint: &'c FingerCollision,
    ctx: &'c TaskContext<'a>,
    kept: [Option<FingerPoint>; KEPT_POINTS],
}

impl<'c, 'a> PointCache<'c, 'a> {
    fn new(constraint: &'c FingerCollision, ctx: &'c TaskContext<'a>) -> Self {
        Self {
            constraint,
            ctx,
            kept: [None; KEPT_POINTS],
        }
    }

    /// Finger i's point.
    fn get(&mut self, i: usize) -> FingerPoint {
        let (constraint, ctx) = (self.constraint, self.ctx);
        match self.kept.get_mut(i) {
            Some(slot) => *slot.get_or_insert_with(|| constraint.point(ctx, i)),
            None => constraint.point(ctx, i),
        }
    }
}

/// Finger collision avoidance (76)-(77): over every pair of fingers,
/// `c_{ii'} = k_{ii'} (d_s − d_{ii'}) / d_{ii'}²` when they are closer than d_s, else 0.
#[derive(Debug, Clone)]
pub struct FingerCollision {
    /// d_s (m).
    pub safety_distance: f64,
    /// k_{ii'}.
    pub gain: f64,
    /// γ of (30).
    pub weight: f64,
    /// Which points d_{ii'} measures between.
    pub points: FingerPoints,
}

impl FingerCollision {
    /// (c, ∂c/∂d) for one pair at distance d.
    fn term(&self, d: f64) -> (f64, f64) {
        if d > self.safety_distance || d <= 0.0 {
            return (0.0, 0.0);
        }
        let ds = self.safety_distance;
        (
            self.gain * (ds - d) / (d * d),
            -self.gain * (2.0 * ds - d) / (d * d * d),
        )
    }

    /// Finger i's point and, for [`FingerPoints::OnObject`], its derivative with respect to ξ_i.
    fn point(&self, ctx: &TaskContext, i: usize) -> FingerPoint {
        match &self.points {
            FingerPoints::TipFrames => (ctx.kinematics.fingers[i].finger_position, None),
            FingerPoints::OnObject {
                initial,
                coordinates,
            } => {
                let object = object_pose(ctx, i, initial, coordinates);
                let f = &ctx.grasp.fingers[i];
                let Some(chart) = ctx.grasp.object.chart(f.chart) else {
                    return (ctx.kinematics.fingers[i].finger_position, None);
                };
                let eta = &ctx.state.eta[i];
                let cp = chart.eval(&Vector2::new(eta[0], eta[1]));
                let arm = f.pad.rest_length - ctx.state.delta_l[i];
                let local = cp.position + cp.normal * arm;
                let r = object.rotation.matrix();
                let d = r * (cp.tangents + cp.normal_jacobian * arm);
                (object.transform_point(&Point3::from(local)).coords, Some(d))
            }
        }
    }

    /// The smallest distance between two fingers' points (m).
    pub fn min_point_distance(&self, ctx: &TaskContext) -> f64 {
        let n = ctx.grasp.fingers.len();
        let mut points = PointCache::new(self, ctx);
        let mut min = f64::INFINITY;
        for i in 0..n {
            for k in i + 1..n {
                min = min.min((points.get(i).0 - points.get(k).0).norm());
            }
        }
        min
    }

    /// The smallest tip-to-tip distance of the grasp (m), between the finger frames.
    pub fn min_distance(ctx: &TaskContext) -> f64 {
        let f = &ctx.kinematics.fingers;
        let mut min = f64::INFINITY;
        for i in 0..f.len() {
            for k in i + 1..f.len() {
                min = min.min((f[i].finger_position - f[k].finger_position).norm());
            }
        }
        min
    }
}

impl Constraint for FingerCollision {
    fn name(&self) -> &str {
        "collision"
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn cost(&self, ctx: &TaskContext) -> f64 {
        let n = ctx.grasp.fingers.len();
        let mut points = PointCache::new(self, ctx);
        let mut c = 0.0;
        for i in 0..n {
            let p_i = points.get(i).0;
            for k in i + 1..n {
                c += self.term((p_i - points.get(k).0).norm()).0;
            }
        }
        c
    }

    fn reads_finger_frames(&self) -> bool {
        // The on-object points come from the state alone (a chart the grasp lacks, their one
        // use of the frames, is rejected by GraspKinematics::update before any cost).
        self.points == FingerPoints::TipFrames
    }

    fn add_gradient(&self, ctx: &TaskContext, scale: f64, gradient: &mut DVector<f64>) -> f64 {
        let n = ctx.grasp.fingers.len();
        let jf = &ctx.kinematics.finger_jacobians;
        let mut points = PointCache::new(self, ctx);
        let mut cost = 0.0;
        for i in 0..n {
            let (p_i, d_i) = points.get(i);
            for k in i + 1..n {
                let (p_k, d_k) = points.get(k);
                let diff = p_i - p_k;
                let d = diff.norm();
                let (c, dc_dd) = self.term(d);
                cost += c;
                if dc_dd == 0.0 {
                    continue;
                }
                // ∂d/∂q̃ = (p_i − p_k)ᵀ (∂p_i/∂q̃ − ∂p_k/∂q̃) / d.
                let u = diff / d;
                for (finger, sign, d_xi) in [(i, 1.0, d_i), (k, -1.0, d_k)] {
                    match d_xi {
                        None => {
                            for c in 0..ctx.grasp.nq {
                                let dp = jf[finger][(0, c)] * u.x
                                    + jf[finger][(1, c)] * u.y
                                    + jf[finger][(2, c)] * u.z;
                                gradient[c] += scale * dc_dd * sign * dp;
                            }
                        }
                        Some(dxi) => {
                            for (var, col) in ctx.grasp.free_columns(finger).filter(|(v, _)| *v < 2)
                            {
                                gradient[col] += scale * dc_dd * sign * u.dot(&dxi.column(var));
                            }
                        }
                    }
                }
            }
        }
        cost
    }
}
