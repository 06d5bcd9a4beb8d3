use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Point3, Vector2, Vector5};
use thiserror::Error;

use super::Grasp;
use crate::contact::ExtendedFinger;
use crate::kinematics::{forward_kinematics, frame_jacobian, KinematicsData, MotionSpace};
use crate::model::{Model, ModelError};
use crate::spatial::Placement;
use crate::surface::Chart;

/// Why a grasp could not be set up at a configuration.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GraspSetupError {
    /// The robot model rejected the configuration.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A finger's chart id is not one of the object's charts.
    #[error("finger '{finger}': its chart is not a chart of the object")]
    UnknownChart {
        /// The finger.
        finger: String,
    },
    /// The finger frame is farther from the surface than the unloaded pad reaches.
    #[error("finger '{finger}' does not touch the object: its finger frame is {distance:.6} m from the surface, beyond the pad's rest length {rest_length} m; move the finger closer or lengthen the pad")]
    NotTouching {
        /// The finger.
        finger: String,
        /// Signed distance of o_f from the surface (m).
        distance: f64,
        /// The pad's rest length (m).
        rest_length: f64,
    },
    /// The finger frame is inside the object (the pad would be compressed beyond its length).
    #[error("finger '{finger}' penetrates the object: its finger frame is {distance:.6} m from the surface (a pad compressed beyond its length); move the finger out")]
    Penetrating {
        /// The finger.
        finger: String,
        /// Signed distance of o_f from the surface (m).
        distance: f64,
    },
    /// The contact point lies outside the chart's domain (e.g. past a box edge).
    #[error("finger '{finger}' touches its chart outside its domain (margin {margin:.6}); choose a contact point on the chart")]
    OutsideChart {
        /// The finger.
        finger: String,
        /// Signed distance to the domain boundary in chart coordinates (negative outside).
        margin: f64,
    },
    /// Newton's method did not place the fingers on their contact points.
    #[error("could not place the fingers on their contact points: residual {residual:.3e} m after {iterations} iterations; start from a closer initial guess")]
    NoConvergence {
        /// The remaining position error (m).
        residual: f64,
        /// Iterations run.
        iterations: usize,
    },
    /// Object motions are possible with every active joint locked (Section II-C), so the
    /// object pose cannot be planned from the joints: the planner's precondition fails.
    #[error("the grasp is indeterminate: {dim} object motion(s) are possible with every active joint locked, so the object pose cannot be planned from the joints; lock contact variables (the `free` lists of [[contacts]]) or add contacts (see `ambidex classify`)")]
    Indeterminate {
        /// The dimension of the object motions possible with the joints locked.
        dim: usize,
    },
}

/// The contact of one finger at a configuration and object pose: the contact variables
/// "uniquely determined for a given object pose and fingers configuration" (Section II-C).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialContact {
    /// η_i = [ξ_i; θ_i], with θ_i = 0 by the choice of `alignment`.
    pub eta: Vector5<f64>,
    /// The pad compression Δl_i = l_i − (distance of o_f from the surface) (m).
    pub delta_l: f64,
    /// The finger frame alignment R^{tip}_f making Σ_f parallel to the contact frame here.
    pub alignment: Matrix3<f64>,
}

/// The chart finger `finger` touches, or [`GraspSetupError::UnknownChart`] naming it.
fn finger_chart<'g>(
    grasp: &'g Grasp,
    finger: &ExtendedFinger,
) -> Result<&'g dyn Chart, GraspSetupError> {
    grasp
        .object
        .chart(finger.chart)
        .ok_or_else(|| GraspSetupError::UnknownChart {
            finger: finger.name.clone(),
        })
}

/// The contact variables of every finger at the forward kinematics `data` with the object at
/// `object` (Σ_o in Σ_b): ξ_i from projecting o_{f_i} onto the finger's chart, Δl_i from the
/// distance, and the finger-frame alignment that makes θ_i = 0.
pub fn initial_contacts(
    grasp: &Grasp,
    data: &KinematicsData,
    object: &Placement,
) -> Result<Vec<InitialContact>, GraspSetupError> {
    grasp
        .fingers
        .iter()
        .map(|finger| {
            let chart = finger_chart(grasp, finger)?;
            let tip = &data.frame_placements[finger.tip_frame.0];
            let p = object
                .inverse_transform_point(&Point3::from(tip.translation.vector))
                .coords;
            let proj = chart.project(&p);
            let d = proj.signed_distance;
            if d > finger.pad.rest_length {
                return Err(GraspSetupError::NotTouching {
                    finger: finger.name.clone(),
                    distance: d,
                    rest_length: finger.pad.rest_length,
                });
            }
            if d < 0.0 {
                return Err(GraspSetupError::Penetrating {
                    finger: finger.name.clone(),
                    distance: d,
                });
            }
            let margin = chart.domain().margin(&proj.xi);
            if margin.is_nan() || margin < 0.0 {
                return Err(GraspSetupError::OutsideChart {
                    finger: finger.name.clone(),
                    margin,
                });
            }
            let r_c = object.rotation.matrix() * chart.eval(&proj.xi).rotation;
            Ok(InitialContact {
                eta: Vector5::new(proj.xi.x, proj.xi.y, 0.0, 0.0, 0.0),
                delta_l: finger.pad.rest_length - d,
                alignment: tip.rotation.matrix().transpose() * r_c,
            })
        })
        .collect()
}

/// Solves for joint positions that put every finger frame where its pad, compressed by
/// `delta_l[i]`, touches the object at chart point `xi[i]`: `o_{f_i} = T_o (c°(ξ_i) +
/// (l_i − Δl_i) n̂°(ξ_i))`. Damped Newton from `q_guess` on the fingers' position rows in the
/// motion space; the minimum-norm step keeps the solution near the guess.
pub fn solve_grasp_configuration(
    model: &Model,
    grasp: &Grasp,
    object: &Placement,
    xi: &[Vector2<f64>],
    delta_l: &[f64],
    q_guess: &DVector<f64>,
) -> Result<DVector<f64>, GraspSetupError> {
    let lin_rows: &[usize] = match grasp.motion_space {
        MotionSpace::Planar => &[0, 1],
        MotionSpace::Spatial => &[0, 1, 2],
    };
    let mut targets = Vec::with_capacity(grasp.fingers.len());
    for (i, finger) in grasp.fingers.iter().enumerate() {
        let chart = finger_chart(grasp, finger)?;
        let cp = chart.eval(&xi[i]);
        let local = cp.position + cp.normal * (finger.pad.rest_length - delta_l[i]);
        targets.push(object.transform_point(&Point3::from(local)).coords);
    }
    let m = lin_rows.len() * grasp.fingers.len();
    let mut q = q_guess.clone();
    let mut data = KinematicsData::new(model);
    let mut jf = Matrix6xX::zeros(model.nq());
    let mut jac = DMatrix::zeros(m, model.nq());
    let mut r = DVector::zeros(m);
    const MAX_ITER: usize = 200;
    for iter in 0..MAX_ITER {
        forward_kinematics(model, &mut data, &q)?;
        for (i, finger) in grasp.fingers.iter().enumerate() {
            let o_f = data.frame_placements[finger.tip_frame.0].translation.vector;
            frame_jacobian(model, &data, finger.tip_frame, &mut jf);
            for (k, &row) in lin_rows.iter().enumerate() {
                let out = lin_rows.len() * i + k;
                r[out] = targets[i][row] - o_f[row];
                jac.row_mut(out).copy_from(&jf.row(row));
            }
        }
        let residual = r.norm();
        if residual < 1e-13 {
            return Ok(q);
        }
        let lambda2 = 1e-10;
        let jjt = &jac * jac.transpose() + DMatrix::identity(m, m) * lambda2;
        let Some(chol) = jjt.cholesky() else {
            return Err(GraspSetupError::NoConvergence {
                residual,
                iterations: iter,
            });
        };
        let step = jac.transpose() * chol.solve(&r);
        q += step;
        if iter + 1 == MAX_ITER {
            return Err(GraspSetupError::NoConvergence {
                residual,
                iterations: MAX_ITER,
            });
        }
    }
    Err(GraspSetupError::NoConvergence {
        residual: f64::NAN,
        iterations: MAX_ITER,
    })
}
