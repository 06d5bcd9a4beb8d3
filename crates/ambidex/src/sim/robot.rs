//! The robot's stages: the position and velocity of each finger point, M(q) and b(q, q̇) (from
//! [`crate::dynamics::mass_matrix_and_bias`], or from [`super::planar_tree`] when every joint turns
//! about ±ẑ), the joint torques of the contact forces, and the tree-sparse factor of M that turns
//! `τ + τ_c − b` into q̈.

use nalgebra::{DMatrix, DVector, Vector3};

use super::contact::ContactState;
use super::planar_tree::{PlanarData, PlanarTree};
use super::world::{EndStops, TipMount, World};
use super::SimData;
use crate::dynamics::{mass_matrix_and_bias, DynamicsData, DynamicsError, Force};

/// Which implementation of the robot's dynamics the simulator uses (the same M and b).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Engine {
    /// [`crate::dynamics`] (any tree).
    General,
    /// [`PlanarTree`] (every joint revolute about ±ẑ).
    Planar(PlanarTree),
}

/// The position and velocity (Σ_b) of contact `i`'s finger point after [`robot_stage`].
#[inline]
pub(crate) fn finger_point(
    world: &World,
    data: &SimData,
    i: usize,
) -> (Vector3<f64>, Vector3<f64>) {
    match (&world.engine, &world.mounts[i]) {
        (_, TipMount::Base(p)) => (*p, Vector3::zeros()),
        (Engine::Planar(_), TipMount::Body { planar, .. }) => {
            PlanarTree::point_kinematics(&data.planar, planar)
        }
        (Engine::General, TipMount::Body { joint, offset, .. }) => {
            let d = &data.dynamics;
            let p = d.origins[*joint] + d.rotations[*joint] * offset;
            // `velocities` are body twists at Σ_b's origin: the point velocity is v + ω × p.
            let twist = &d.velocities[*joint];
            (p, twist.linear + twist.angular.cross(&p))
        }
    }
}

/// The position and velocity stages and M(q), b(q, q̇) at (q, q̇), then the factor of M
/// (`data.factor`). Allocates nothing.
pub(crate) fn robot_stage(
    world: &World,
    data: &mut SimData,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), DynamicsError> {
    match &world.engine {
        Engine::General => {
            mass_matrix_and_bias(&world.model, &mut data.dynamics, q, v, &world.gravity)?;
            factor_mass_matrix(world, &data.dynamics.mass_matrix, &mut data.factor)
        }
        Engine::Planar(tree) => {
            tree.evaluate(&mut data.planar, q, v, &world.gravity);
            factor_mass_matrix(world, &data.planar.mass_matrix, &mut data.factor)
        }
    }
}

/// `τ_c = Σ_i J_{f_i}ᵀ (−F_i)`: the joint torques of the pad forces on the fingers, each F_i the
/// force on the object acting through the finger point (so −F_i on the finger, no moment). With
/// the motion subspaces S_j at Σ_b's origin: `τ_j = S_jᵀ [−F; p × (−F)]`.
pub(crate) fn contact_torques(
    world: &World,
    dynamics: &DynamicsData,
    planar: &PlanarData,
    contacts: &[ContactState],
    out: &mut DVector<f64>,
) {
    out.fill(0.0);
    for (c, state) in world.contacts.iter().zip(contacts) {
        if !state.in_contact {
            continue;
        }
        let f = -state.force;
        let p = state.finger_point;
        let support = world.model.frame_support(c.tip_frame);
        match &world.engine {
            Engine::General => {
                let wrench = Force {
                    linear: f,
                    angular: p.cross(&f),
                };
                for &j in support {
                    out[j.0] += dynamics.motion_subspaces[j.0].dot(&wrench);
                }
            }
            Engine::Planar(_) => {
                for &j in support {
                    out[j.0] += PlanarTree::joint_torque(planar, j.0, &p, &f);
                }
            }
        }
    }
}

/// Adds the end stops' torques ([`super::EndStops`]) at (q, q̇) to `out`.
pub(crate) fn add_end_stop_torques(
    world: &World,
    q: &DVector<f64>,
    v: &DVector<f64>,
    out: &mut DVector<f64>,
) {
    let EndStops { stiffness, damping } = world.end_stops;
    for (j, joint) in world.model.joints.iter().enumerate() {
        let (lo, hi) = (joint.limits.lower, joint.limits.upper);
        if q[j] < lo {
            out[j] += (stiffness * (lo - q[j]) - damping * v[j]).max(0.0);
        } else if q[j] > hi {
            out[j] += (stiffness * (hi - q[j]) - damping * v[j]).min(0.0);
        }
    }
}

/// Factorizes `m` (the full, symmetric M(q) of [`DynamicsData::mass_matrix`]) into
/// `M = Lᵀ D L` in `factor`: D on the diagonal, L (unit diagonal implied) strictly below it, with
/// the sparsity of the tree (Featherstone's LTDL, RBDA §6.5: no fill-in, O(n d²) for depth d).
/// The dynamics module keeps its own factor's layout private, so the simulator factorizes the
/// documented M itself; a second right-hand side then costs O(n d) ([`solve_mass_matrix`]).
/// Fails on a pivot that is not positive.
pub(crate) fn factor_mass_matrix(
    world: &World,
    m: &DMatrix<f64>,
    factor: &mut DMatrix<f64>,
) -> Result<(), DynamicsError> {
    let parents = &world.parents;
    let n = parents.len();
    let (m, h) = (m.as_slice(), factor.as_mut_slice());
    // Column-major: entry (r, c) at c n + r. Only the tree's entries (k, ancestor of k) matter.
    for k in 0..n {
        h[k * n + k] = m[k * n + k];
        let mut i = parents[k];
        while i != ROOT {
            h[i * n + k] = m[i * n + k];
            i = parents[i];
        }
    }
    for k in (0..n).rev() {
        let d = h[k * n + k];
        if d.is_nan() || d <= 0.0 {
            return Err(DynamicsError::NotPositiveDefinite {
                joint: crate::model::JointId(k),
                name: world.model.joints[k].name.clone(),
                pivot: d,
            });
        }
        // Remove row k's contribution L_kᵀ D_k L_k from its ancestors' rows.
        let mut i = parents[k];
        while i != ROOT {
            let a = h[i * n + k] / d;
            let mut j = i;
            while j != ROOT {
                h[j * n + i] -= h[j * n + k] * a;
                j = parents[j];
            }
            h[i * n + k] = a;
            i = parents[i];
        }
    }
    Ok(())
}

/// `x ← M⁻¹ x` with the factor of [`factor_mass_matrix`]: `x ← L⁻ᵀ x` (leaves first),
/// `x ← D⁻¹ x`, `x ← L⁻¹ x` (parents first). Allocates nothing.
pub(crate) fn solve_mass_matrix(world: &World, factor: &DMatrix<f64>, x: &mut DVector<f64>) {
    let parents = &world.parents;
    let n = parents.len();
    let h = factor.as_slice();
    let x = x.as_mut_slice();
    for i in (0..n).rev() {
        let xi = x[i];
        let mut j = parents[i];
        while j != ROOT {
            x[j] -= h[j * n + i] * xi;
            j = parents[j];
        }
    }
    for i in 0..n {
        x[i] /= h[i * n + i];
    }
    for i in 0..n {
        let mut xi = x[i];
        let mut j = parents[i];
        while j != ROOT {
            xi -= h[j * n + i] * x[j];
            j = parents[j];
        }
        x[i] = xi;
    }
}

/// The parent index of a root joint in [`World::parents`].
pub(crate) const ROOT: usize = usize::MAX;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::random::random_tree;
    use crate::sim::RigidObject;
    use crate::surface::Shape;
    use nalgebra::Vector3;

    #[test]
    fn the_sparse_solve_inverts_the_mass_matrix() {
        for seed in 0..6 {
            let model = random_tree(7 + seed as usize, seed);
            let n = model.nq();
            let object = RigidObject {
                shape: match Shape::sphere(0.1) {
                    Ok(s) => s,
                    Err(e) => panic!("{e}"),
                },
                mass: 1.0,
                inertia: Vector3::repeat(0.01),
            };
            let world = match World::new(
                model,
                object,
                Vec::new(),
                Vector3::new(0.0, 0.0, -9.81),
                crate::kinematics::MotionSpace::Spatial,
                1e-3,
            ) {
                Ok(w) => w,
                Err(e) => panic!("{e}"),
            };
            let mut data = DynamicsData::new(&world.model);
            let q = DVector::from_fn(n, |i, _| 0.3 * (i as f64 + 1.0).sin());
            let v = DVector::from_fn(n, |i, _| 0.2 * (i as f64).cos());
            let zero = DVector::zeros(n);
            if let Err(e) = crate::dynamics::forward_dynamics(
                &world.model,
                &mut data,
                &q,
                &v,
                &zero,
                &world.gravity,
            ) {
                panic!("{e}");
            }
            let mut factor = DMatrix::zeros(n, n);
            if let Err(e) = factor_mass_matrix(&world, &data.mass_matrix, &mut factor) {
                panic!("{e}");
            }
            let b = DVector::from_fn(n, |i, _| 1.0 + i as f64);
            let mut x = b.clone();
            solve_mass_matrix(&world, &factor, &mut x);
            let residual = &data.mass_matrix * &x - &b;
            assert!(
                residual.norm() < 1e-9 * b.norm(),
                "seed {seed}: residual {}",
                residual.norm()
            );
        }
    }
}
