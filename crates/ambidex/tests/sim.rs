//! The simulator (Section IV-B): energy conservation with control, damping and friction off;
//! the elastic pad (8) and stick-slip Coulomb friction against closed forms; Runge-Kutta 4's
//! order; numerical trouble and lost contacts reported, not panics; determinism; and the
//! no-allocation contract of a step.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use ambidex::contact::ElasticPad;
use ambidex::kinematics::MotionSpace;
use ambidex::model::{FrameId, Inertia, JointKind, JointLimits, Model, ModelBuilder};
use ambidex::scenario::Scenario;
use ambidex::sim::{
    energy, forward, step, EndStops, Friction, PadContact, RigidObject, SimData, SimError,
    SimEvent, SimState, World,
};
use ambidex::spatial::{placement, Placement};
use ambidex::surface::Shape;
use common::allocations_in;
use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};

const STEP: f64 = 2e-4;
const BOX_HALF: [f64; 3] = [0.0545, 0.0143, 0.02];
const BOX_MASS: f64 = 0.03;

// ---------------------------------------------------------------------------------------------
// Fixtures.

fn paper() -> Scenario {
    Scenario::paper().unwrap()
}

/// The case study's world with the pads' damping, the friction and the joints' end stops
/// switched off.
fn conservative_paper_world() -> World {
    let mut w = paper()
        .world()
        .unwrap()
        .with_end_stops(EndStops::NONE)
        .unwrap();
    for c in &mut w.contacts {
        c.pad.damping = 0.0;
        c.friction = Friction::NONE;
    }
    w
}

fn box_object() -> RigidObject {
    let h = Vector3::from(BOX_HALF);
    let e = h * 2.0;
    RigidObject {
        shape: Shape::new_box(h).unwrap(),
        mass: BOX_MASS,
        inertia: Vector3::new(
            e.y * e.y + e.z * e.z,
            e.x * e.x + e.z * e.z,
            e.x * e.x + e.y * e.y,
        ) * (BOX_MASS / 12.0),
    }
}

fn pad(damping: f64) -> ElasticPad {
    ElasticPad {
        rest_length: 0.0245,
        stiffness: 1000.0,
        damping,
    }
}

/// A robot without joints whose frames `tips` are fixed points of the base.
fn fixed_tips(tips: &[Vector3<f64>]) -> (Model, Vec<FrameId>) {
    let mut b = ModelBuilder::new("fixed tips");
    let ids = tips
        .iter()
        .enumerate()
        .map(|(i, p)| {
            b.add_frame(&format!("tip{i}"), None, placement(Matrix3::identity(), *p))
                .unwrap()
        })
        .collect();
    (b.build(), ids)
}

/// Relative drift `max |E(t) − E(0)| / max KE(t)` over `steps` steps under zero torque, and the
/// largest kinetic energy.
fn energy_drift(world: &World, state: &mut SimState, steps: usize) -> (f64, f64) {
    let mut data = SimData::new(world);
    forward(world, &mut data, state).unwrap();
    let e0 = energy(world, &mut data, state).unwrap().total();
    let tau = DVector::zeros(world.nq());
    let mut worst = 0.0_f64;
    let mut ke_max = 0.0_f64;
    for _ in 0..steps {
        step(world, &mut data, state, &tau).unwrap();
        let e = energy(world, &mut data, state).unwrap();
        worst = worst.max((e.total() - e0).abs());
        ke_max = ke_max.max(e.kinetic());
    }
    assert!(ke_max > 0.0, "nothing moved");
    (worst / ke_max, ke_max)
}

// ---------------------------------------------------------------------------------------------
// Energy.

#[test]
fn a_free_swinging_robot_conserves_energy() {
    // The case study's two grippers, no object contact, gravity on, no torque, started moving.
    let s = paper();
    let mut world = conservative_paper_world();
    world.contacts.clear();
    let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    for j in 0..world.nq() {
        state.v[j] = 0.5 * ((j as f64) * 0.7).sin();
    }
    let (drift, ke) = energy_drift(&world, &mut state, 5000);
    assert!(ke > 1e-4, "the robot barely moved: KE {ke}");
    assert!(drift < 1e-6, "relative energy drift {drift:e} over 1 s");
}

#[test]
fn the_object_alone_conserves_energy_and_angular_momentum() {
    // Tumbling about a non-principal axis (the intermediate axis is unstable) while falling.
    let (model, _) = fixed_tips(&[]);
    let world = World::new(
        model,
        box_object(),
        Vec::new(),
        Vector3::new(0.0, -9.81, 0.0),
        MotionSpace::Spatial,
        STEP,
    )
    .unwrap();
    let mut state = SimState::at_rest(&world, &DVector::zeros(0), &Placement::identity());
    state.object_velocity = Vector3::new(0.3, 1.0, -0.2);
    // Σ_o's z is the box's intermediate principal axis.
    state.object_angular_velocity = Vector3::new(0.1, 0.4, 12.0);
    let pose = state.object_pose();
    let l0 = world.object.world_inertia(pose.rotation.matrix()) * state.object_angular_velocity;
    let (drift, _) = energy_drift(&world, &mut state, 5000);
    assert!(drift < 1e-6, "relative energy drift {drift:e} over 1 s");
    let pose = state.object_pose();
    let l1 = world.object.world_inertia(pose.rotation.matrix()) * state.object_angular_velocity;
    assert!(
        (l1 - l0).norm() < 1e-8 * l0.norm(),
        "angular momentum {l0:?} -> {l1:?}"
    );
    // It tumbled: the body's spin axis moved away from the intermediate axis.
    assert!(
        state
            .object_angular_velocity
            .normalize()
            .dot(&l0.normalize())
            < 0.999
    );
}

#[test]
fn pads_making_and_breaking_contact_conserve_energy() {
    // The case study's world with undamped, frictionless pads and no torque: the grippers sag
    // under gravity, the box falls, contacts come and go. The pad force is the gradient of
    // ½ k Δl², continuous where contact is made or broken; only RK4's local error at those
    // kinks (of order k (Δl̇ h)² per event) remains.
    let s = paper();
    let world = conservative_paper_world();
    let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    let mut data = SimData::new(&world);
    forward(&world, &mut data, &mut state).unwrap();
    let (drift, _) = energy_drift(&world, &mut state.clone(), 5000);
    let mut events = 0;
    let tau = DVector::zeros(world.nq());
    for _ in 0..5000 {
        let r = step(&world, &mut data, &mut state, &tau).unwrap();
        events += r.contacts_made + r.contacts_lost;
    }
    assert!(
        events > 0,
        "no contact was made or broken: the test would not test that"
    );
    assert!(
        drift < 1e-5,
        "relative energy drift {drift:e} over 1 s ({events} contact events)"
    );
}

// ---------------------------------------------------------------------------------------------
// Pads and friction against closed forms.

#[test]
fn the_initial_grasp_reads_the_desired_forces() {
    // Solved so every pad is compressed by Δl_d = |f_d|/k: the sensors read f_d along −n̂.
    let s = paper();
    let world = s.world().unwrap();
    let mut data = SimData::new(&world);
    let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    forward(&world, &mut data, &mut state).unwrap();
    for (i, c) in data.sensors.contacts.iter().enumerate() {
        let fd = s.desired_forces[i].abs();
        assert!(c.in_contact);
        assert!(
            (c.normal_force - fd).abs() < 1e-9 * fd,
            "finger {i}: {} vs {fd}",
            c.normal_force
        );
        assert!((c.force + c.normal * fd).norm() < 1e-9 * fd);
        assert!(
            (c.normal.y.abs() - 1.0).abs() < 1e-12,
            "a ±y face normal: {:?}",
            c.normal
        );
        assert!(
            state.anchors[i].is_some(),
            "a touching pad sticks where it is"
        );
    }
}

#[test]
fn a_dropped_object_comes_to_rest_on_a_fingertip_with_its_weight() {
    // A fingertip at the origin, the box dropped from 5 mm above first touch, gravity −y:
    // at rest the pad carries the weight, f_n = m g, compressed by m g / k.
    let (model, tips) = fixed_tips(&[Vector3::zeros()]);
    let contact = PadContact {
        name: "tip".into(),
        tip_frame: tips[0],
        pad: pad(20.0),
        friction: Friction {
            coefficient: 0.8,
            stiffness: 1000.0,
            damping: 20.0,
        },
    };
    let g = 9.81;
    let world = World::new(
        model,
        box_object(),
        vec![contact],
        Vector3::new(0.0, -g, 0.0),
        MotionSpace::Planar,
        STEP,
    )
    .unwrap();
    let touch = 0.0245 + BOX_HALF[1];
    let pose = placement(Matrix3::identity(), Vector3::new(0.0, touch + 0.005, 0.0));
    let mut state = SimState::at_rest(&world, &DVector::zeros(0), &pose);
    let mut data = SimData::new(&world);
    forward(&world, &mut data, &mut state).unwrap();
    assert!(!data.contacts[0].in_contact);
    let tau = DVector::zeros(0);
    for _ in 0..10_000 {
        step(&world, &mut data, &mut state, &tau).unwrap();
    }
    assert!(
        matches!(data.events.first(), Some(SimEvent::Made { finger: 0, .. })),
        "{:?}",
        data.events
    );
    let weight = BOX_MASS * g;
    let c = &data.sensors.contacts[0];
    assert!(c.in_contact);
    assert!(
        (c.normal_force - weight).abs() < 1e-6 * weight,
        "f_n {} vs m g {weight}",
        c.normal_force
    );
    assert!((c.compression - weight / 1000.0).abs() < 1e-9);
    assert!((state.object_position.y - (touch - weight / 1000.0)).abs() < 1e-9);
    assert!(
        state.object_velocity.norm() < 1e-9,
        "still moving: {:?}",
        state.object_velocity
    );
}

/// A box squeezed between two fixed fingertips on its ±y faces (2 N each), gravity along the
/// faces (−x): friction alone holds it. Returns the box's x position and velocity after `t` s.
fn squeezed_box_under_tangential_gravity(mu: f64, t: f64) -> (f64, f64, usize) {
    let squeeze = 2.0;
    let y = BOX_HALF[1] + 0.0245 - squeeze / 1000.0;
    let (model, tips) = fixed_tips(&[Vector3::new(0.0, y, 0.0), Vector3::new(0.0, -y, 0.0)]);
    let contacts = tips
        .iter()
        .map(|&tip| PadContact {
            name: "tip".into(),
            tip_frame: tip,
            pad: pad(20.0),
            friction: Friction {
                coefficient: mu,
                stiffness: 1000.0,
                damping: 20.0,
            },
        })
        .collect();
    let world = World::new(
        model,
        box_object(),
        contacts,
        Vector3::new(-9.81, 0.0, 0.0),
        MotionSpace::Planar,
        STEP,
    )
    .unwrap();
    let mut state = SimState::at_rest(&world, &DVector::zeros(0), &Placement::identity());
    let mut data = SimData::new(&world);
    forward(&world, &mut data, &mut state).unwrap();
    let tau = DVector::zeros(0);
    let mut sliding = 0;
    for _ in 0..(t / STEP).round() as usize {
        sliding += step(&world, &mut data, &mut state, &tau).unwrap().sliding;
    }
    (state.object_position.x, state.object_velocity.x, sliding)
}

#[test]
fn friction_holds_a_load_inside_the_cone_without_creep() {
    // μ f_n = 1.6 N per pad ≫ the 0.29 N weight: the pads stick, each spring deflected by
    // m g / (2 k_t) = 0.147 mm, and the box then stays put (no creep of a regularised law).
    let (x1, _, _) = squeezed_box_under_tangential_gravity(0.8, 1.0);
    let (x2, v2, sliding) = squeezed_box_under_tangential_gravity(0.8, 2.0);
    let expected = -BOX_MASS * 9.81 / 2000.0;
    assert!(
        (x2 - expected).abs() < 1e-9,
        "deflection {x2} vs {expected}"
    );
    assert!((x2 - x1).abs() < 1e-12, "creep {} m in 1 s", x2 - x1);
    assert!(v2.abs() < 1e-9);
    assert_eq!(sliding, 0);
}

#[test]
fn friction_slides_with_the_coulomb_force_outside_the_cone() {
    // μ f_n = 0.1 N per pad < the 0.29 N weight: the box slides, decelerated by exactly 2 μ f_n.
    // After 0.1 s (the pads' transient is ~1 ms) the velocity is (g − 2 μ f_n / m) t, up to the
    // spring's presliding start.
    let mu = 0.05;
    let t = 0.1;
    let (_, v, sliding) = squeezed_box_under_tangential_gravity(mu, t);
    let a = 9.81 - 2.0 * mu * 2.0 / BOX_MASS;
    assert!(sliding > 0);
    assert!(
        (v + a * t).abs() < 0.01 * a * t,
        "v = {v}, expected {}",
        -a * t
    );
}

// ---------------------------------------------------------------------------------------------
// The integrator.

/// A pendulum: one revolute joint about z with a 0.1 kg point-like bob 0.1 m away.
fn pendulum() -> World {
    pendulum_with_limits(JointLimits::NONE)
}

fn pendulum_with_limits(limits: JointLimits) -> World {
    let mut b = ModelBuilder::new("pendulum");
    let inertia = Inertia {
        mass: 0.1,
        com: Vector3::new(0.1, 0.0, 0.0),
        rotational: Matrix3::from_diagonal(&Vector3::repeat(1e-6)),
    };
    b.add_joint(
        "j",
        JointKind::Revolute,
        None,
        Placement::identity(),
        Vector3::z(),
        limits,
        inertia,
    )
    .unwrap();
    World::new(
        b.build(),
        box_object(),
        Vec::new(),
        Vector3::new(0.0, -9.81, 0.0),
        MotionSpace::Planar,
        STEP,
    )
    .unwrap()
}

fn pendulum_angle_after(h: f64, t: f64) -> f64 {
    let mut world = pendulum();
    world.step = h;
    let far = placement(Matrix3::identity(), Vector3::new(0.0, 5.0, 0.0));
    let mut state = SimState::at_rest(&world, &DVector::from_element(1, 0.3), &far);
    let mut data = SimData::new(&world);
    forward(&world, &mut data, &mut state).unwrap();
    let tau = DVector::zeros(1);
    for _ in 0..(t / h).round() as usize {
        step(&world, &mut data, &mut state, &tau).unwrap();
    }
    state.q[0]
}

#[test]
fn runge_kutta_4_is_fourth_order() {
    // Halving the step divides the error by 2⁴ = 16 (here against a step of h/8).
    let h = 4e-3;
    let reference = pendulum_angle_after(h / 8.0, 0.48);
    let e1 = (pendulum_angle_after(h, 0.48) - reference).abs();
    let e2 = (pendulum_angle_after(h / 2.0, 0.48) - reference).abs();
    let ratio = e1 / e2;
    assert!(
        e2 > 0.0 && (13.0..19.0).contains(&ratio),
        "error ratio {ratio} ({e1:e}, {e2:e})"
    );
}

#[test]
fn the_planar_fast_path_simulates_what_the_general_dynamics_do() {
    // The case study's grippers turn about ±z only: the simulator takes the planar path; the
    // general path (crate::dynamics) gives the same trajectory, contacts and friction included.
    let s = paper();
    let planar = s.world().unwrap();
    assert!(planar.uses_planar_dynamics());
    let general = planar.clone().with_general_dynamics();
    assert!(!general.uses_planar_dynamics());
    let run = |world: &World| {
        let mut data = SimData::new(world);
        let mut state = SimState::at_rest(world, &s.initial_state.q, &s.object_pose);
        forward(world, &mut data, &mut state).unwrap();
        let tau = DVector::from_fn(world.nq(), |j, _| 0.02 * (j as f64).cos());
        for _ in 0..1000 {
            step(world, &mut data, &mut state, &tau).unwrap();
        }
        state
    };
    let (a, b) = (run(&planar), run(&general));
    assert!(
        (&a.q - &b.q).amax() < 1e-9,
        "q differs by {}",
        (&a.q - &b.q).amax()
    );
    assert!(
        (&a.v - &b.v).amax() < 1e-7,
        "q̇ differs by {}",
        (&a.v - &b.v).amax()
    );
    assert!((a.object_position - b.object_position).norm() < 1e-10);
    assert!(a.v.amax() > 0.1, "nothing moved");
}

#[test]
fn the_same_run_twice_is_bit_identical() {
    let s = paper();
    let world = s.world().unwrap();
    let run = || {
        let mut data = SimData::new(&world);
        let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
        forward(&world, &mut data, &mut state).unwrap();
        let tau = DVector::from_fn(world.nq(), |j, _| 0.01 * (j as f64).cos());
        for _ in 0..500 {
            step(&world, &mut data, &mut state, &tau).unwrap();
        }
        state
    };
    assert_eq!(run(), run());
}

// ---------------------------------------------------------------------------------------------
// Trouble is reported.

#[test]
fn non_finite_torques_and_states_are_errors_with_the_time() {
    let s = paper();
    let world = s.world().unwrap();
    let mut data = SimData::new(&world);
    let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    forward(&world, &mut data, &mut state).unwrap();
    let zero = DVector::zeros(world.nq());
    for _ in 0..10 {
        step(&world, &mut data, &mut state, &zero).unwrap();
    }
    let before = state.clone();
    let mut nan = zero.clone();
    nan[3] = f64::NAN;
    match step(&world, &mut data, &mut state, &nan) {
        Err(SimError::NonFinite { field, t }) => {
            assert!(field.contains("tau"));
            assert!((t - 10.0 * STEP).abs() < 1e-12);
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert_eq!(state, before, "a refused step leaves the state as it was");
    // A torque so large that the state overflows.
    let huge = DVector::from_element(world.nq(), 1e300);
    match step(&world, &mut data, &mut state, &huge) {
        Err(SimError::NonFinite { field, t }) => {
            assert!(field.contains("joint"), "{field}");
            assert!(t > 10.0 * STEP && t <= 11.0 * STEP + 1e-12, "t = {t}");
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert_eq!(state, before);
    let short = DVector::zeros(3);
    assert!(matches!(
        step(&world, &mut data, &mut state, &short),
        Err(SimError::WrongLength { got: 3, .. })
    ));
}

#[test]
fn a_finger_pulled_off_loses_contact_and_the_run_goes_on() {
    // Finger 3's joints (j10-j12) driven hard away from the box: ContactLost is recorded.
    let s = paper();
    let world = s.world().unwrap();
    let mut data = SimData::new(&world);
    let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    forward(&world, &mut data, &mut state).unwrap();
    let mut tau = DVector::zeros(world.nq());
    for j in [9, 10, 11] {
        tau[j] = 0.05;
    }
    let mut lost = None;
    for _ in 0..2000 {
        let r = step(&world, &mut data, &mut state, &tau).unwrap();
        if r.contacts_lost > 0 && lost.is_none() {
            lost = data.events.iter().find_map(|e| match e {
                SimEvent::Lost { finger, t } => Some((*finger, *t)),
                _ => None,
            });
        }
    }
    let (finger, t) = lost.expect("finger 3 never lost contact");
    assert!(t > 0.0 && t < 0.4);
    assert!(finger < world.contacts.len());
    assert!(data
        .events
        .iter()
        .any(|e| matches!(e, SimEvent::Lost { finger: 2, .. })));
    assert!(!data.sensors.contacts[2].in_contact);
    assert_eq!(data.sensors.contacts[2].normal_force, 0.0);
}

#[test]
fn a_joint_driven_into_its_end_stop_is_held_there_and_reported() {
    // The pendulum, gravity off, limits ±0.2 rad, pushed by 0.5 N m: it comes to rest
    // τ / k = 0.01 rad past the upper limit, and the entry is one AtLimit event.
    let limits = JointLimits {
        lower: -0.2,
        upper: 0.2,
        ..JointLimits::NONE
    };
    let mut world = pendulum_with_limits(limits);
    world.gravity = Vector3::zeros();
    let k = world.end_stops.stiffness;
    let far = placement(Matrix3::identity(), Vector3::new(0.0, 5.0, 0.0));
    let mut state = SimState::at_rest(&world, &DVector::zeros(1), &far);
    let mut data = SimData::new(&world);
    forward(&world, &mut data, &mut state).unwrap();
    let tau = DVector::from_element(1, 0.5);
    let mut entered = 0;
    for _ in 0..10_000 {
        entered += step(&world, &mut data, &mut state, &tau)
            .unwrap()
            .joints_at_limit;
    }
    assert!(
        (state.q[0] - (0.2 + 0.5 / k)).abs() < 1e-6,
        "q = {}, expected {}",
        state.q[0],
        0.2 + 0.5 / k
    );
    assert!(state.v[0].abs() < 1e-6);
    let at_limit: Vec<_> = data
        .events
        .iter()
        .filter_map(|e| match e {
            SimEvent::AtLimit {
                joint, t, limit, ..
            } => Some((*joint, *t, *limit)),
            _ => None,
        })
        .collect();
    // Every entry is one event (this heavy bob bounces out a few times before it settles).
    assert_eq!(entered, at_limit.len());
    assert!(!at_limit.is_empty());
    let (joint, t, limit) = at_limit[0];
    assert_eq!((joint, limit), (0, 0.2));
    // From rest under 0.5 N m (inertia 0.1 · 0.1² + 1e-6): q = ½ α t² reaches 0.2 at t ≈ 0.09 s.
    let alpha: f64 = 0.5 / (0.1 * 0.01 + 1e-6);
    let expected = (2.0 * 0.2 / alpha).sqrt();
    assert!(
        (t - expected).abs() < 2e-3,
        "entered at {t}, expected {expected}"
    );

    // Without the stops (k = d = 0) the same push goes straight through.
    let free = pendulum_with_limits(limits)
        .with_end_stops(EndStops::NONE)
        .unwrap();
    let mut state = SimState::at_rest(&free, &DVector::zeros(1), &far);
    let mut data = SimData::new(&free);
    forward(&free, &mut data, &mut state).unwrap();
    for _ in 0..2_500 {
        step(&free, &mut data, &mut state, &tau).unwrap();
    }
    assert!(state.q[0] > 1.0, "q = {}", state.q[0]);
    // Bad end stops are refused.
    assert!(pendulum()
        .with_end_stops(EndStops {
            stiffness: f64::NAN,
            damping: 0.0,
        })
        .is_err());
}

// ---------------------------------------------------------------------------------------------
// No allocation in a step.

#[test]
fn steps_allocate_nothing() {
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1.0_f64; 8]))) > 0);
    let s = paper();
    let world = s.world().unwrap();
    let mut data = SimData::new(&world);
    let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    let tau = DVector::from_fn(world.nq(), |j, _| 0.02 * (j as f64).sin());
    let n = allocations_in(|| {
        forward(&world, &mut data, &mut state).unwrap();
        for _ in 0..200 {
            step(&world, &mut data, &mut state, &tau).unwrap();
        }
    });
    assert_eq!(n, 0, "{n} allocations in 200 steps");
}

#[test]
fn the_object_quaternion_stays_unit_and_matches_the_pose() {
    let (model, _) = fixed_tips(&[]);
    let world = World::new(
        model,
        box_object(),
        Vec::new(),
        Vector3::zeros(),
        MotionSpace::Spatial,
        STEP,
    )
    .unwrap();
    let mut state = SimState::at_rest(&world, &DVector::zeros(0), &Placement::identity());
    state.object_angular_velocity = Vector3::new(0.0, 0.0, 2.0);
    let mut data = SimData::new(&world);
    forward(&world, &mut data, &mut state).unwrap();
    let tau = DVector::zeros(0);
    for _ in 0..5000 {
        step(&world, &mut data, &mut state, &tau).unwrap();
    }
    // A spin about a principal axis: 2 rad in 1 s.
    let expected = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.0);
    assert!((state.object_orientation.norm() - 1.0).abs() < 1e-15);
    let q = UnitQuaternion::from_quaternion(state.object_orientation);
    assert!(q.angle_to(&expected) < 1e-9, "{}", q.angle_to(&expected));
}
