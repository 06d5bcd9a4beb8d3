//! Seeded random kinematic trees, for tests and benchmarks (Pinocchio's
//! `buildModels::humanoidRandom` plays this part there).

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Inertia, JointId, JointKind, JointLimits, Model, ModelBuilder};
use crate::spatial::{euler_xyz, placement};

/// A random tree of `n` joints (revolute and prismatic mixed, several branches), with a frame
/// `tip_k` on each leaf body and random inertias. The same seed gives the same tree.
pub fn random_tree(n: usize, seed: u64) -> Model {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut b = ModelBuilder::new(format!("random_{n}_{seed}"));
    let mut has_child = vec![false; n];
    for i in 0..n {
        // Mostly chains, sometimes a branch off an earlier joint.
        let parent = match i {
            0 => None,
            _ if rng.random_bool(0.3) => Some(JointId(rng.random_range(0..i))),
            _ => Some(JointId(i - 1)),
        };
        if let Some(p) = parent {
            has_child[p.0] = true;
        }
        let kind = if rng.random_bool(0.25) {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        };
        let origin = placement(
            euler_xyz(&random_vec(&mut rng, 3.0)),
            random_vec(&mut rng, 0.2),
        );
        let axis = random_vec(&mut rng, 1.0) + Vector3::new(0.0, 0.0, 0.2);
        let inertia = random_inertia(&mut rng);
        // `add_joint` only fails on invalid input, which this generator never makes.
        if b.add_joint(
            &format!("j{i}"),
            kind,
            parent,
            origin,
            axis,
            JointLimits {
                lower: -2.5,
                upper: 2.5,
                effort: 10.0,
                velocity: 10.0,
            },
            inertia,
        )
        .is_err()
        {
            continue;
        }
    }
    let mut k = 0;
    for (i, leaf) in has_child.iter().map(|c| !c).enumerate() {
        if leaf {
            let p = placement(
                euler_xyz(&random_vec(&mut rng, 3.0)),
                random_vec(&mut rng, 0.1),
            );
            if b.add_frame(&format!("tip_{k}"), Some(JointId(i)), p)
                .is_ok()
            {
                k += 1;
            }
        }
    }
    b.build()
}

fn random_vec(rng: &mut ChaCha8Rng, scale: f64) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(-scale..scale),
        rng.random_range(-scale..scale),
        rng.random_range(-scale..scale),
    )
}

fn random_inertia(rng: &mut ChaCha8Rng) -> Inertia {
    let r = euler_xyz(&random_vec(rng, 3.0));
    let d = Matrix3::from_diagonal(&Vector3::new(
        rng.random_range(1e-4..1e-3),
        rng.random_range(1e-4..1e-3),
        rng.random_range(1e-4..1e-3),
    ));
    Inertia {
        mass: rng.random_range(0.05..1.0),
        com: random_vec(rng, 0.05),
        rotational: r * d * r.transpose(),
    }
}
