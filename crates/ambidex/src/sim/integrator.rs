//! The derivative of the packed state and the Runge-Kutta 4 combination.
//!
//! Packed state y (see [`SimState::pack`]): `[q; q̇; o_o; quaternion (i, j, k, w); ȯ_o; ω_o]`.
//! Its derivative: `[q̇; q̈; ȯ_o; ½ [0; ω_o] ⊗ quaternion; a_o; α_o]`.
//!
//! The derivative splits into a passive part, which does not depend on the torques (positions,
//! velocities, contact forces, M and its factor, `M⁻¹ (τ_c − b)`, the object's accelerations),
//! and `M⁻¹ τ`. The passive part at the end of a step is what the sensors read and what stage 1
//! of the next step needs, so each step evaluates it four times, not five.

use nalgebra::{DVector, Quaternion, Vector3};

use super::contact::{self, ObjectKinematics};
use super::object::{quaternion_rate, rotation_of};
use super::robot::{self, contact_torques, finger_point, solve_mass_matrix, Engine};
use super::state::SimState;
use super::{SimData, SimError, World};

/// The object's kinematics read from a packed state.
pub(crate) fn object_kinematics(y: &DVector<f64>, nq: usize) -> ObjectKinematics {
    let o = 2 * nq;
    let quat = Quaternion::from(y.fixed_rows::<4>(o + 3).into_owned());
    ObjectKinematics {
        rotation: rotation_of(&quat),
        position: y.fixed_rows::<3>(o).into_owned(),
        velocity: y.fixed_rows::<3>(o + 7).into_owned(),
        angular_velocity: y.fixed_rows::<3>(o + 10).into_owned(),
    }
}

/// Robot stage of the passive part at `y`: positions, velocities, M, b and the factor of M
/// (`data.factor`).
pub(crate) fn robot_stage(
    world: &World,
    data: &mut SimData,
    y: &DVector<f64>,
    t: f64,
) -> Result<(), SimError> {
    let n = world.nq();
    data.q.copy_from(&y.rows(0, n));
    data.v.copy_from(&y.rows(n, n));
    let (q, v) = (std::mem::take(&mut data.q), std::mem::take(&mut data.v));
    let result = robot::robot_stage(world, data, &q, &v);
    data.q = q;
    data.v = v;
    result.map_err(|source| SimError::Dynamics { t, source })
}

/// Contact stage of the passive part at `y` (after [`robot_stage`]): every pad's geometry and
/// force, τ_c and the object's accelerations.
pub(crate) fn contact_stage(
    world: &World,
    data: &mut SimData,
    y: &DVector<f64>,
    anchors: &[Option<Vector3<f64>>],
) {
    let object = object_kinematics(y, world.nq());
    evaluate_contacts(world, data, &object, anchors, None);
    assemble_contact_forces(world, data, &object);
}

/// Each pad's geometry and force into `data.contacts` (only those flagged in `only`, if given).
pub(crate) fn evaluate_contacts(
    world: &World,
    data: &mut SimData,
    object: &ObjectKinematics,
    anchors: &[Option<Vector3<f64>>],
    only: Option<&[bool]>,
) {
    for (i, c) in world.contacts.iter().enumerate() {
        if only.is_some_and(|o| !o[i]) {
            continue;
        }
        let (p, v) = finger_point(world, data, i);
        contact::evaluate(
            c,
            &world.object.shape,
            object,
            &p,
            &v,
            anchors[i].as_ref(),
            &mut data.contacts[i],
        );
    }
}

/// τ_c and the object's accelerations from the pad forces in `data.contacts` (each acting on the
/// object through its finger point); τ_c also carries the joints' end-stop torques at the
/// stage's (q, q̇).
pub(crate) fn assemble_contact_forces(
    world: &World,
    data: &mut SimData,
    object: &ObjectKinematics,
) {
    let mut force = Vector3::zeros();
    let mut moment = Vector3::zeros();
    for s in &data.contacts {
        force += s.force;
        moment += (s.finger_point - object.position).cross(&s.force);
    }
    let SimData {
        dynamics,
        planar,
        contacts,
        contact_torques: tau_c,
        ..
    } = data;
    contact_torques(world, dynamics, planar, contacts, tau_c);
    robot::add_end_stop_torques(world, &data.q, &data.v, &mut data.contact_torques);
    data.object_accelerations = world.object.accelerations(
        world.motion_space,
        &object.rotation,
        &object.angular_velocity,
        &force,
        &moment,
        &world.gravity,
    );
}

/// `data.joint_accelerations = M⁻¹ (τ_c − b + τ)` with the factor of the last robot stage (one
/// sparse solve; `tau = None` for the torque-free accelerations).
pub(crate) fn joint_accelerations(world: &World, data: &mut SimData, tau: Option<&DVector<f64>>) {
    let SimData {
        dynamics,
        planar,
        contact_torques: tau_c,
        factor,
        joint_accelerations: out,
        ..
    } = data;
    let b = match &world.engine {
        Engine::General => &dynamics.bias,
        Engine::Planar(_) => &planar.bias,
    };
    out.copy_from(tau_c);
    *out -= b;
    if let Some(tau) = tau {
        *out += tau;
    }
    solve_mass_matrix(world, factor, out);
}

/// Writes ẏ at `y` into `out`, given the joint accelerations `ddq` and the object's.
fn write_derivative(
    nq: usize,
    y: &DVector<f64>,
    ddq: &DVector<f64>,
    object: &(Vector3<f64>, Vector3<f64>),
    out: &mut DVector<f64>,
) {
    out.rows_mut(0, nq).copy_from(&y.rows(nq, nq));
    out.rows_mut(nq, nq).copy_from(ddq);
    let o = 2 * nq;
    let quat = Quaternion::from(y.fixed_rows::<4>(o + 3).into_owned());
    let omega: Vector3<f64> = y.fixed_rows::<3>(o + 10).into_owned();
    out.fixed_rows_mut::<3>(o)
        .copy_from(&y.fixed_rows::<3>(o + 7));
    out.fixed_rows_mut::<4>(o + 3)
        .copy_from(&quaternion_rate(&quat, &omega).coords);
    out.fixed_rows_mut::<3>(o + 7).copy_from(&object.0);
    out.fixed_rows_mut::<3>(o + 10).copy_from(&object.1);
}

/// One classical Runge-Kutta 4 step of size h = `world.step` from `state` under the torques
/// `tau` (held over the step), the friction anchors held too. Stage 1 reuses the passive part
/// cached at `state`; stages 2-4 evaluate it. Leaves the new packed state in `data.y_stage`
/// (the state itself is not touched). Allocates nothing.
pub(crate) fn rk4(
    world: &World,
    data: &mut SimData,
    state: &SimState,
    tau: &DVector<f64>,
) -> Result<(), SimError> {
    let n = world.nq();
    let h = world.step;
    state.pack(&mut data.y0);
    // Stage 1 at y0: q̈ = M⁻¹ (τ_c − b + τ) from the cached passive part and factor.
    data.scratch.copy_from(tau);
    data.scratch += &data.cached_rhs;
    solve_mass_matrix(world, &data.cached_factor, &mut data.scratch);
    {
        let SimData {
            y0,
            k,
            scratch,
            cached_object_accelerations,
            ..
        } = data;
        write_derivative(n, y0, scratch, cached_object_accelerations, &mut k[0]);
    }
    // Stages 2-4 at y0 + c h k_{s-1}, c = ½, ½, 1.
    for (s, c) in [(1usize, 0.5), (2, 0.5), (3, 1.0)] {
        data.y_stage.copy_from(&data.y0);
        data.y_stage.axpy(c * h, &data.k[s - 1], 1.0);
        let y = std::mem::take(&mut data.y_stage);
        let result = stage(world, data, &y, tau, &state.anchors, state.t + c * h, s);
        data.y_stage = y;
        result?;
    }
    // y1 = y0 + h/6 (k1 + 2 k2 + 2 k3 + k4).
    data.y_stage.copy_from(&data.y0);
    data.y_stage.axpy(h / 6.0, &data.k[0], 1.0);
    data.y_stage.axpy(h / 3.0, &data.k[1], 1.0);
    data.y_stage.axpy(h / 3.0, &data.k[2], 1.0);
    data.y_stage.axpy(h / 6.0, &data.k[3], 1.0);
    Ok(())
}

/// Stage `s` (1-3, 0-based slot in `data.k`) of RK4 at `y`.
fn stage(
    world: &World,
    data: &mut SimData,
    y: &DVector<f64>,
    tau: &DVector<f64>,
    anchors: &[Option<Vector3<f64>>],
    t: f64,
    s: usize,
) -> Result<(), SimError> {
    let n = world.nq();
    // A non-finite stage state either fails the dynamics (named here, not as an indefinite
    // mass matrix) or reaches the step's end, where `step` checks the new state.
    if let Err(e) = robot_stage(world, data, y, t) {
        check_finite(world, y, t)?;
        return Err(e);
    }
    contact_stage(world, data, y, anchors);
    joint_accelerations(world, data, Some(tau));
    let SimData {
        k,
        joint_accelerations,
        object_accelerations,
        ..
    } = data;
    write_derivative(n, y, joint_accelerations, object_accelerations, &mut k[s]);
    Ok(())
}

/// Every entry of a packed state finite, else the first offending part, named, at time `t`.
pub(crate) fn check_finite(world: &World, y: &DVector<f64>, t: f64) -> Result<(), SimError> {
    // One pass in the common case; the part is named only when something is wrong.
    if y.iter().all(|x| x.is_finite()) {
        return Ok(());
    }
    let n = world.nq();
    let parts: [(&'static str, usize, usize); 6] = [
        ("the joint positions q", 0, n),
        ("the joint velocities q̇", n, n),
        ("the object position", 2 * n, 3),
        ("the object orientation", 2 * n + 3, 4),
        ("the object velocity", 2 * n + 7, 3),
        ("the object angular velocity", 2 * n + 10, 3),
    ];
    for (field, start, len) in parts {
        if !y.rows(start, len).iter().all(|x| x.is_finite()) {
            return Err(SimError::NonFinite { field, t });
        }
    }
    Ok(())
}
