//! The robot's dynamics when every joint turns about an axis normal to the x-y plane of Σ_b
//! (the case study's grippers): the same M(q) and b(q, q̇) as [`crate::dynamics`], computed with
//! planar spatial algebra (3-vectors `[v_x, v_y, ω]`, 3 × 3 inertias) instead of 6-D.
//!
//! Why it is exact: if every joint axis is ±ẑ at q = 0 it stays ±ẑ (rotations about ẑ keep ẑ),
//! so a body's rotation is `R_i(q) = R_z(φ_i) R_i(0)` with `φ_i = Σ_{k ∈ support(i)} s_k q_k`
//! (s_k = ±1 the sign of joint k's axis along ẑ), every twist is planar, and `τ_i = S_iᵀ f_i`
//! only reads the planar part of each force: the out-of-plane parts of inertias, placements and
//! gravity do not enter M, b or the planar motion. Point positions move as
//! `p(q) = o_i(q) + R_z(φ_i) (p(0) − o_i(0))`.
//!
//! Planar motion vectors are at Σ_b's origin, like [`crate::dynamics::Motion`]: `[v_O; ω]` with
//! v_O the velocity of the body point at the origin. A revolute joint at o with axis s ẑ has
//! `S = s [o_y, −o_x, 1]`. An inertia about the origin is (m, h = m c, I_O = I_c,zz + m |c|²),
//! acting on a twist as the planar rows of `[m v − h × ω; h × v + I_O ω]` (see `momentum`).

use nalgebra::{DMatrix, DVector, Vector2, Vector3};

use crate::kinematics::{forward_kinematics, KinematicsData};
use crate::model::{JointKind, Model};

/// Per-joint constants of a planar tree.
#[derive(Debug, Clone, PartialEq)]
struct PlanarJoint {
    parent: Option<usize>,
    /// s_i: the joint axis is s_i ẑ.
    sign: f64,
    /// o_i(0) − o_parent(0) in Σ_b's x-y (the base's origin for a root joint) (m).
    offset: Vector2<f64>,
    /// c_i(0) − o_i(0) (m).
    com: Vector2<f64>,
    /// Mass (kg).
    mass: f64,
    /// The z-z moment of inertia about the centre of mass, Σ_b axes (kg m²), constant.
    inertia_zz: f64,
    /// The joint's armature (kg m²), on M's diagonal.
    armature: f64,
}

/// A kinematic tree of revolute joints about ±ẑ, for the simulator's fast path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlanarTree {
    joints: Vec<PlanarJoint>,
}

/// A point fixed to a body of a planar tree: its joint and `p(0) − o_joint(0)` (m), and its
/// constant z (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PlanarPoint {
    pub joint: usize,
    pub offset: Vector2<f64>,
    pub z: f64,
}

/// The buffers of one evaluation (n joints).
#[derive(Debug, Clone)]
pub(crate) struct PlanarData {
    /// φ_i.
    angle: Vec<f64>,
    /// The last φ_i whose sine and cosine were computed exactly, with them (see
    /// [`PlanarTree::evaluate`]).
    base: Vec<(f64, f64, f64)>,
    /// cos φ_i, sin φ_i.
    pub rotation: Vec<(f64, f64)>,
    /// o_i (m).
    pub origin: Vec<Vector2<f64>>,
    /// S_i at the origin.
    pub subspace: Vec<Vector3<f64>>,
    /// Body twists at the origin.
    pub velocity: Vec<Vector3<f64>>,
    /// Body spatial accelerations (gravity as a base acceleration), then forces.
    acceleration: Vec<Vector3<f64>>,
    force: Vec<Vector3<f64>>,
    /// Body inertias about the origin (m, h_x, h_y, I_O), then composites.
    inertia: Vec<[f64; 4]>,
    composite: Vec<[f64; 4]>,
    /// M(q) (n × n), full and symmetric.
    pub mass_matrix: DMatrix<f64>,
    /// b(q, q̇) = C q̇ + g (n).
    pub bias: DVector<f64>,
}

impl PlanarData {
    /// Buffers for `n` joints.
    pub fn new(n: usize) -> Self {
        Self {
            angle: vec![0.0; n],
            base: vec![(0.0, 0.0, 1.0); n],
            rotation: vec![(1.0, 0.0); n],
            origin: vec![Vector2::zeros(); n],
            subspace: vec![Vector3::zeros(); n],
            velocity: vec![Vector3::zeros(); n],
            acceleration: vec![Vector3::zeros(); n],
            force: vec![Vector3::zeros(); n],
            inertia: vec![[0.0; 4]; n],
            composite: vec![[0.0; 4]; n],
            mass_matrix: DMatrix::zeros(n, n),
            bias: DVector::zeros(n),
        }
    }
}

/// (cos φ, sin φ), from `base` = (φ₀, sin φ₀, cos φ₀) by the angle-addition formulas with the
/// Taylor series of sin δ, cos δ (δ = φ − φ₀, truncation below 10⁻¹⁸ for |δ| ≤ 10⁻²), else
/// exactly (then φ becomes the base). The integrator's stages sit within h q̇ of each other, so
/// most evaluations skip `sin_cos`, a third of the planar dynamics' cost.
#[inline]
fn rotation_of(base: &mut (f64, f64, f64), phi: f64) -> (f64, f64) {
    let d = phi - base.0;
    if d.abs() <= 1e-2 {
        let d2 = d * d;
        let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
        let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
        (base.2 * cd - base.1 * sd, base.1 * cd + base.2 * sd)
    } else {
        let (sin, cos) = crate::spatial::sin_cos(phi);
        *base = (phi, sin, cos);
        (cos, sin)
    }
}

/// `R_z(φ) p` with (cos φ, sin φ).
#[inline]
fn rotate((c, s): (f64, f64), p: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// The momentum `I m` of a planar inertia (m, h_x, h_y, I_O) moving with twist m = [v; ω]:
/// the planar rows of `[m v − h × ω; h × v + I_O ω]`.
#[inline]
fn momentum(i: &[f64; 4], m: &Vector3<f64>) -> Vector3<f64> {
    let [mass, hx, hy, io] = *i;
    Vector3::new(
        mass * m.x - hy * m.z,
        mass * m.y + hx * m.z,
        hx * m.y - hy * m.x + io * m.z,
    )
}

/// The planar motion cross product `a × b`: `[ω_a ẑ × v_b − ω_b ẑ × v_a; 0]`.
#[inline]
fn cross_motion(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-a.z * b.y + b.z * a.y, a.z * b.x - b.z * a.x, 0.0)
}

/// The planar force cross product `a ×* f`: `[ω_a ẑ × f; (v_a × f)_z]`.
#[inline]
fn cross_force(a: &Vector3<f64>, f: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-a.z * f.y, a.z * f.x, a.x * f.y - a.y * f.x)
}

impl PlanarTree {
    /// The planar form of `model`, if every joint is revolute about ±ẑ (at q = 0, hence always).
    pub fn new(model: &Model) -> Option<Self> {
        let q0 = DVector::zeros(model.nq());
        let mut kin = KinematicsData::new(model);
        forward_kinematics(model, &mut kin, &q0).ok()?;
        let mut joints = Vec::with_capacity(model.nq());
        for (i, j) in model.joints.iter().enumerate() {
            let axis = kin.joint_axes[i];
            if j.kind != JointKind::Revolute || (axis.z.abs() - 1.0).abs() > 1e-12 {
                return None;
            }
            let place = &kin.joint_placements[i];
            let o = place.translation.vector;
            let o_parent = j.parent.map_or(Vector3::zeros(), |p| {
                kin.joint_placements[p.0].translation.vector
            });
            let r = place.rotation.matrix();
            let com = r * j.inertia.com;
            let inertia_zz = (r * j.inertia.rotational * r.transpose())[(2, 2)];
            joints.push(PlanarJoint {
                parent: j.parent.map(|p| p.0),
                sign: axis.z.signum(),
                offset: (o - o_parent).xy(),
                com: com.xy(),
                mass: j.inertia.mass,
                inertia_zz,
                armature: j.armature,
            });
        }
        Some(Self { joints })
    }

    /// A point given in Σ_b at q = 0, fixed to joint `joint`'s body (origins from `kin` at q = 0).
    pub fn point(model: &Model, joint: usize, p0: &Vector3<f64>) -> PlanarPoint {
        let mut kin = KinematicsData::new(model);
        let origin = match forward_kinematics(model, &mut kin, &DVector::zeros(model.nq())) {
            Ok(()) => kin.joint_placements[joint].translation.vector,
            Err(_) => Vector3::zeros(),
        };
        PlanarPoint {
            joint,
            offset: (p0 - origin).xy(),
            z: p0.z,
        }
    }

    /// Positions, twists, M(q) and b(q, q̇) for gravity `g` (Σ_b; only its x-y part acts).
    /// Allocates nothing.
    pub fn evaluate(
        &self,
        data: &mut PlanarData,
        q: &DVector<f64>,
        v: &DVector<f64>,
        g: &Vector3<f64>,
    ) {
        let n = self.joints.len();
        // Position and velocity, parents first; the RNEA's forward pass with q̈ = 0.
        let base_acc = Vector3::new(-g.x, -g.y, 0.0);
        for i in 0..n {
            let j = &self.joints[i];
            let (phi_p, rot_p, o_p, v_p, a_p) = match j.parent {
                Some(p) => (
                    data.angle[p],
                    data.rotation[p],
                    data.origin[p],
                    data.velocity[p],
                    data.acceleration[p],
                ),
                None => (
                    0.0,
                    (1.0, 0.0),
                    Vector2::zeros(),
                    Vector3::zeros(),
                    base_acc,
                ),
            };
            let phi = phi_p + j.sign * q[i];
            let rot = rotation_of(&mut data.base[i], phi);
            let o = o_p + rotate(rot_p, &j.offset);
            let c = o + rotate(rot, &j.com);
            let s = Vector3::new(o.y, -o.x, 1.0) * j.sign;
            let s_qd = s * v[i];
            let vel = v_p + s_qd;
            let acc = a_p + cross_motion(&vel, &s_qd);
            let h = c * j.mass;
            let inertia = [j.mass, h.x, h.y, j.inertia_zz + j.mass * c.norm_squared()];
            data.force[i] = momentum(&inertia, &acc) + cross_force(&vel, &momentum(&inertia, &vel));
            data.angle[i] = phi;
            data.rotation[i] = rot;
            data.origin[i] = o;
            data.subspace[i] = s;
            data.velocity[i] = vel;
            data.acceleration[i] = acc;
            data.inertia[i] = inertia;
        }
        // Backward pass: b_i = S_iᵀ f_i, forces and composite inertias to the parents; M.
        data.composite.copy_from_slice(&data.inertia);
        data.mass_matrix.as_mut_slice().fill(0.0);
        for i in (0..n).rev() {
            let f = data.force[i];
            data.bias[i] = data.subspace[i].dot(&f);
            let ic = data.composite[i];
            let fi = momentum(&ic, &data.subspace[i]);
            let mut k = Some(i);
            while let Some(kk) = k {
                let mki = data.subspace[kk].dot(&fi);
                data.mass_matrix[(kk, i)] = mki;
                data.mass_matrix[(i, kk)] = mki;
                k = self.joints[kk].parent;
            }
            data.mass_matrix[(i, i)] += self.joints[i].armature;
            if let Some(p) = self.joints[i].parent {
                data.force[p] += f;
                for (a, b) in data.composite[p].iter_mut().zip(ic) {
                    *a += b;
                }
            }
        }
    }

    /// The position and velocity (Σ_b) of a body point after [`Self::evaluate`].
    pub fn point_kinematics(
        data: &PlanarData,
        point: &PlanarPoint,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let j = point.joint;
        let p = data.origin[j] + rotate(data.rotation[j], &point.offset);
        let tw = &data.velocity[j];
        (
            Vector3::new(p.x, p.y, point.z),
            Vector3::new(tw.x - tw.z * p.y, tw.y + tw.z * p.x, 0.0),
        )
    }

    /// `S_jᵀ [f; (p × f)_z]`: the torque of joint j for a force f (Σ_b) at point p.
    #[inline]
    pub fn joint_torque(data: &PlanarData, j: usize, p: &Vector3<f64>, f: &Vector3<f64>) -> f64 {
        let s = &data.subspace[j];
        s.x * f.x + s.y * f.y + s.z * (p.x * f.y - p.y * f.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{forward_dynamics, DynamicsData};
    use crate::model::{Inertia, JointLimits, ModelBuilder};
    use crate::spatial::{euler_xyz, placement};
    use nalgebra::Matrix3;

    /// A branched tree of revolute joints about ±ẑ, some placements flipped about x or y,
    /// with generic (off-axis, non-diagonal) inertias and every other joint with armature.
    fn planar_model(seed: u64) -> Model {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut b = ModelBuilder::new("planar");
        for i in 0..9 {
            let parent = if i == 0 {
                None
            } else {
                Some(crate::model::JointId(
                    ((rnd() + 1.0) * 0.5 * i as f64) as usize % i,
                ))
            };
            let flip = match i % 3 {
                0 => Vector3::new(std::f64::consts::PI, 0.0, 0.0),
                1 => Vector3::new(0.0, std::f64::consts::PI, 0.3 * rnd()),
                _ => Vector3::new(0.0, 0.0, rnd()),
            };
            let place = placement(
                euler_xyz(&flip),
                Vector3::new(0.05 * rnd(), 0.05 * rnd(), 0.01 * rnd()),
            );
            let a = Matrix3::new(
                1.0,
                0.1 * rnd(),
                0.1 * rnd(),
                0.0,
                1.0,
                0.1 * rnd(),
                0.0,
                0.0,
                1.0,
            );
            let inertia = Inertia {
                mass: 0.05 + 0.05 * rnd().abs(),
                com: Vector3::new(0.02 * rnd(), 0.02 * rnd(), 0.01 * rnd()),
                rotational: a * a.transpose() * 1e-5,
            };
            let axis = if rnd() > 0.0 {
                Vector3::z()
            } else {
                -Vector3::z()
            };
            let joint = match b.add_joint(
                &format!("j{i}"),
                JointKind::Revolute,
                parent,
                place,
                axis,
                JointLimits::NONE,
                inertia,
            ) {
                Ok(j) => j,
                Err(e) => panic!("{e}"),
            };
            if i % 2 == 1 {
                if let Err(e) = b.set_armature(joint, 1e-4 * (1.0 + rnd().abs())) {
                    panic!("{e}");
                }
            }
        }
        b.build()
    }

    #[test]
    fn the_planar_tree_matches_the_general_dynamics() {
        let g = Vector3::new(0.3, -9.81, 2.0);
        for seed in 0..8 {
            let model = planar_model(seed);
            let Some(tree) = PlanarTree::new(&model) else {
                panic!("seed {seed}: not recognised as planar");
            };
            let n = model.nq();
            let q = DVector::from_fn(n, |i, _| {
                0.7 * ((i as f64 + 1.3) * (seed as f64 + 1.0)).sin()
            });
            let v = DVector::from_fn(n, |i, _| 1.5 * ((i as f64) * 0.9 + seed as f64).cos());
            let mut general = DynamicsData::new(&model);
            if let Err(e) = forward_dynamics(&model, &mut general, &q, &v, &DVector::zeros(n), &g) {
                panic!("{e}");
            }
            let mut data = PlanarData::new(n);
            tree.evaluate(&mut data, &q, &v, &g);
            let scale = general.mass_matrix.abs().max();
            assert!(
                (&data.mass_matrix - &general.mass_matrix).abs().max() < 1e-12 * scale,
                "seed {seed}: M"
            );
            let bscale = general.bias.abs().max();
            assert!(
                (&data.bias - &general.bias).abs().max() < 1e-11 * bscale,
                "seed {seed}: b {} vs {}",
                data.bias,
                general.bias
            );
            assert!(bscale > 1e-3 && scale > 1e-6);
            // A point on the last body: position and velocity against the general twists.
            let j = n - 1;
            let mut kin = KinematicsData::new(&model);
            if let Err(e) = forward_kinematics(&model, &mut kin, &DVector::zeros(n)) {
                panic!("{e}");
            }
            let p0 = kin.joint_placements[j] * nalgebra::Point3::new(0.01, -0.02, 0.005);
            let point = PlanarTree::point(&model, j, &p0.coords);
            let (p, pv) = PlanarTree::point_kinematics(&data, &point);
            if let Err(e) = forward_kinematics(&model, &mut kin, &q) {
                panic!("{e}");
            }
            let body = kin.joint_placements[j] * kin_placement_at_zero(&model, j).inverse();
            let p_true = body * p0;
            assert!(
                (p - p_true.coords).norm() < 1e-12,
                "seed {seed}: point {p} vs {}",
                p_true.coords
            );
            let tw = &general.velocities[j];
            let v_true = tw.linear + tw.angular.cross(&p_true.coords);
            assert!((pv - v_true).norm() < 1e-12, "seed {seed}: velocity");
        }
    }

    fn kin_placement_at_zero(model: &Model, j: usize) -> crate::spatial::Placement {
        let mut kin = KinematicsData::new(model);
        match forward_kinematics(model, &mut kin, &DVector::zeros(model.nq())) {
            Ok(()) => kin.joint_placements[j],
            Err(e) => panic!("{e}"),
        }
    }
}
