//! The simulation pipeline, read top to bottom like MuJoCo's `mj_step`: [`step`] calls the
//! stages of one step in order; [`forward`] evaluates the current state without advancing it.

use nalgebra::DVector;

use super::contact::update_anchor;
use super::integrator::{
    assemble_contact_forces, check_finite, evaluate_contacts, object_kinematics, rk4, robot_stage,
};
use super::robot::Engine;
use super::state::SimState;
use super::{SimData, SimError, SimEvent, World};

/// What one step did besides integrating.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepReport {
    /// Contacts made during the step.
    pub contacts_made: usize,
    /// Contacts lost during the step (each also a [`SimEvent::Lost`] in `data.events`).
    pub contacts_lost: usize,
    /// Pads sliding at the step's end.
    pub sliding: usize,
    /// Joints that entered their end stops during the step (each also a [`SimEvent::AtLimit`]).
    pub joints_at_limit: usize,
}

/// Advances `state` by one Runge-Kutta 4 step of `world.step` under the joint torques `tau`
/// (N m or N, held over the step). Allocates nothing. The stages, in order:
/// 1. check the torques (length, finite);
/// 2. integrate: RK4, four evaluations of the dynamics (robot forward dynamics with the pads'
///    torques, the object's Newton-Euler equations);
/// 3. check the new state is finite (else [`SimError::NonFinite`] with the time; `state` keeps
///    its last valid value);
/// 4. accept it (t += h) and evaluate it: positions, contacts, the friction return map, the
///    sensors (`data.sensors`), and the passive dynamics the next step starts from;
/// 5. record contacts made and lost and joints entering their end stops (`data.events`).
pub fn step(
    world: &World,
    data: &mut SimData,
    state: &mut SimState,
    tau: &DVector<f64>,
) -> Result<StepReport, SimError> {
    check_controls(world, state, tau)?;
    if !data.cache_valid {
        forward(world, data, state)?;
    }
    rk4(world, data, state, tau)?;
    check_finite(world, &data.y_stage, state.t + world.step)?;
    state.unpack(&data.y_stage);
    state.t += world.step;
    sense(world, data, state)?;
    let mut report = record_contact_events(world, data, state.t);
    report.joints_at_limit = record_limit_events(world, data, state);
    Ok(report)
}

/// Evaluates `state` without advancing it: positions, contact forces, the friction return map
/// (a touching pad without an anchor anchors where it is), the sensors and the passive
/// dynamics the next [`step`] starts from. Call it after changing `state` by hand; [`step`]
/// calls it itself when needed. Allocates nothing.
pub fn forward(world: &World, data: &mut SimData, state: &mut SimState) -> Result<(), SimError> {
    data.cache_valid = false;
    state.pack(&mut data.y0);
    check_finite(world, &data.y0, state.t)?;
    sense(world, data, state)?;
    for (flag, c) in data.in_contact.iter_mut().zip(&data.contacts) {
        *flag = c.in_contact;
    }
    for (j, joint) in world.model.joints.iter().enumerate() {
        data.at_limit[j] = joint.limits.passed(state.q[j]).is_some();
    }
    Ok(())
}

/// Stage 1: the torques must have one finite entry per joint.
fn check_controls(world: &World, state: &SimState, tau: &DVector<f64>) -> Result<(), SimError> {
    if tau.len() != world.nq() {
        return Err(SimError::WrongLength {
            what: "tau",
            got: tau.len(),
            expected: world.nq(),
            per: "joint of the robot",
        });
    }
    if !tau.iter().all(|x| x.is_finite()) {
        return Err(SimError::NonFinite {
            field: "the joint torques tau",
            t: state.t,
        });
    }
    Ok(())
}

/// Stage 4: the passive evaluation of the accepted state, with the friction return map between
/// two passes of the contact stage, cached for the next step's stage 1, and the sensors.
fn sense(world: &World, data: &mut SimData, state: &mut SimState) -> Result<(), SimError> {
    state.pack(&mut data.y0);
    let y = std::mem::take(&mut data.y0);
    let result = robot_stage(world, data, &y, state.t);
    if result.is_ok() {
        let object = object_kinematics(&y, world.nq());
        evaluate_contacts(world, data, &object, &state.anchors, None);
        // The friction return map; the pads whose anchor moved are evaluated again.
        let mut moved = std::mem::take(&mut data.anchor_moved);
        for (i, c) in world.contacts.iter().enumerate() {
            moved[i] = update_anchor(c, &object, &data.contacts[i], &mut state.anchors[i]);
        }
        if moved.iter().any(|m| *m) {
            evaluate_contacts(world, data, &object, &state.anchors, Some(&moved));
        }
        data.anchor_moved = moved;
        assemble_contact_forces(world, data, &object);
    }
    data.y0 = y;
    if let Err(e) = result {
        data.cache_valid = false;
        return Err(e);
    }
    // τ_c − b for the next step's stage 1.
    let b = match &world.engine {
        Engine::General => &data.dynamics.bias,
        Engine::Planar(_) => &data.planar.bias,
    };
    data.cached_rhs.copy_from(&data.contact_torques);
    data.cached_rhs -= b;
    // The next evaluation overwrites the factor: swapping it into the cache copies nothing.
    std::mem::swap(&mut data.cached_factor, &mut data.factor);
    data.cached_object_accelerations = data.object_accelerations;
    data.cache_valid = true;
    data.sensors.read(state, &data.contacts);
    Ok(())
}

/// Stage 5: joints that entered an end stop since the last step.
fn record_limit_events(world: &World, data: &mut SimData, state: &SimState) -> usize {
    let mut entered = 0;
    for (j, joint) in world.model.joints.iter().enumerate() {
        let passed = joint.limits.passed(state.q[j]);
        if let (Some(limit), false) = (passed, data.at_limit[j]) {
            entered += 1;
            data.push_event(SimEvent::AtLimit {
                joint: j,
                t: state.t,
                q: state.q[j],
                limit,
            });
        }
        data.at_limit[j] = passed.is_some();
    }
    entered
}

/// Stage 5: contacts made and lost since the last step.
fn record_contact_events(world: &World, data: &mut SimData, t: f64) -> StepReport {
    let mut report = StepReport::default();
    for i in 0..world.contacts.len() {
        let now = data.contacts[i].in_contact;
        if now != data.in_contact[i] {
            if now {
                report.contacts_made += 1;
                data.push_event(SimEvent::Made { finger: i, t });
            } else {
                report.contacts_lost += 1;
                data.push_event(SimEvent::Lost { finger: i, t });
            }
            data.in_contact[i] = now;
        }
        report.sliding += usize::from(data.contacts[i].sliding);
    }
    report
}
