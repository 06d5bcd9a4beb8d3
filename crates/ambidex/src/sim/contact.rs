//! One fingertip contact of the simulated world: the elastic pad of (8) with Coulomb friction.
//!
//! **Normal.** The pad hangs from the finger point o_f along the object's outward normal, (8):
//! `o_f − o_k = (l − Δl) R_o n̂°`. The simulator finds the closest point c of the surface to o_f
//! (the projection of [`crate::surface::Shape::project`]) at signed distance d; the unit normal
//! is `n̂ = (o_f − c)/d` (the face normal on a face, the rounded normal past an edge). The pad
//! touches when `d < l`, with compression `Δl = l − d`, so contact is made and broken by
//! geometry alone. Its force is `f_n = max(0, k Δl + d_p Δl̇)`, never pulling
//! ([`crate::contact::ElasticPad::normal_force`]), `Δl̇ = −n̂ᵀ (ȯ_f − v_o(o_f))` with `v_o(p)` the
//! object's velocity field. It is the gradient of `½ k Δl²` when d_p = 0, so a world without
//! damping and friction conserves energy.
//!
//! **Friction: stick-slip with a tangential spring** (an elasto-plastic anchor, the
//! pad's shear compliance). Each touching pad keeps an anchor A, a point fixed to the object
//! where o_f was when the contact was made. The tangential stretch `s = P_t (o_f − A)` (P_t the
//! projection on the tangent plane) and slip velocity `v_t = P_t (ȯ_f − v_o(o_f))` give the trial
//! force `f_t = k_t s + d_t v_t`, clamped to the Coulomb cone `|f_t| ≤ μ f_n`. Between steps the
//! anchor is dragged so that `k_t |s| ≤ μ f_n` (the return map of plasticity): a sliding pad
//! keeps pulling with exactly μ f_n, a sticking one holds a static load without drift. Why this
//! model: regularised Coulomb (`f_t ∝ v_t/√(|v_t|² + ε²)`) cannot hold a load still (it creeps at
//! `v_t ≈ ε f_t/μ f_n`, millimetres over the task for a usable ε) and its slope μ f_n/ε is stiff
//! for an explicit step; a complementarity (LCP) solve belongs to rigid contacts and an implicit
//! step, whereas these pads are compliant and the force is already a function of the state. The
//! spring model keeps the force a continuous, Lipschitz function of the state, so RK4 works
//! unchanged, and it needs no parameter the pad does not have: `k_t = k`, `d_t = d_p`.
//!
//! **Where the forces act.** The pad pivots freely at o_f (the paper's rotational joint) and is
//! held along the object's normal by the object, so the whole pad force, normal and tangential,
//! has its line of action through o_f: the object receives F at o_f, the finger −F at o_f and no
//! moment (the finger's contact wrench is a pure force, as `Δf_n = [Δf_n n̂ᵀ 0ᵀ]ᵀ` of (40) has it).

use nalgebra::{Matrix3, Vector3};

use super::SimError;
use crate::contact::ElasticPad;
use crate::model::FrameId;
use crate::surface::Shape;

/// Coulomb friction with the pad's tangential (shear) compliance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Friction coefficient μ (0: frictionless).
    pub coefficient: f64,
    /// Tangential stiffness k_t of the pad (N/m).
    pub stiffness: f64,
    /// Tangential damping d_t of the pad (N s/m).
    pub damping: f64,
}

impl Friction {
    /// No friction at all.
    pub const NONE: Self = Self {
        coefficient: 0.0,
        stiffness: 0.0,
        damping: 0.0,
    };
}

/// One fingertip contact: the finger point o_f (the origin of `tip_frame`), its pad and the
/// friction of pad on object.
#[derive(Debug, Clone, PartialEq)]
pub struct PadContact {
    /// The finger's name (for reports).
    pub name: String,
    /// The robot frame whose origin is o_f of (8).
    pub tip_frame: FrameId,
    /// The elastic pad: rest length l, stiffness k, damping d_p.
    pub pad: ElasticPad,
    /// Friction of the pad on the object.
    pub friction: Friction,
}

impl PadContact {
    pub(crate) fn check(&self, i: usize) -> Result<(), SimError> {
        let field = |f: &str| format!("contacts[{i}].{f}");
        let bad = |f: &str, x: f64, expected: &str| SimError::BadWorld {
            field: field(f),
            value: x.to_string(),
            expected: expected.to_string(),
        };
        let p = &self.pad;
        if !(p.rest_length.is_finite() && p.rest_length > 0.0) {
            return Err(bad(
                "pad.rest_length",
                p.rest_length,
                "a finite length > 0 (m)",
            ));
        }
        for (name, x) in [
            ("pad.stiffness", p.stiffness),
            ("pad.damping", p.damping),
            ("friction.coefficient", self.friction.coefficient),
            ("friction.stiffness", self.friction.stiffness),
            ("friction.damping", self.friction.damping),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(bad(name, x, "a finite value >= 0"));
            }
        }
        if self.friction.coefficient > 0.0 && self.friction.stiffness <= 0.0 {
            return Err(bad(
                "friction.stiffness",
                self.friction.stiffness,
                "a tangential stiffness > 0 when the friction coefficient is > 0",
            ));
        }
        Ok(())
    }
}

/// The geometry and force of one contact at one instant, all in Σ_b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactState {
    /// Whether the pad touches: `d < l`, i.e. Δl > 0.
    pub in_contact: bool,
    /// The finger point o_f (m).
    pub finger_point: Vector3<f64>,
    /// The closest surface point c to o_f (m); the pad's tip o_k while touching.
    pub contact_point: Vector3<f64>,
    /// The object's outward unit normal n̂ at c.
    pub normal: Vector3<f64>,
    /// Signed distance d from the surface to o_f (m), negative inside the object.
    pub distance: f64,
    /// Pad compression Δl = l − d (m); 0 out of contact.
    pub compression: f64,
    /// Δl̇ (m/s); 0 out of contact.
    pub compression_rate: f64,
    /// The pad's normal force f_n ≥ 0 (N).
    pub normal_force: f64,
    /// The tangential stretch s of the friction spring (m); 0 out of contact.
    pub stretch: Vector3<f64>,
    /// The friction force on the object (N), tangential, |·| ≤ μ f_n.
    pub friction_force: Vector3<f64>,
    /// Whether the friction force is on the Coulomb cone (sliding).
    pub sliding: bool,
    /// The whole force of the pad on the object, `−f_n n̂ + f_t` (N), acting through o_f; the
    /// finger receives its opposite.
    pub force: Vector3<f64>,
}

impl Default for ContactState {
    fn default() -> Self {
        Self {
            in_contact: false,
            finger_point: Vector3::zeros(),
            contact_point: Vector3::zeros(),
            normal: Vector3::z(),
            distance: f64::INFINITY,
            compression: 0.0,
            compression_rate: 0.0,
            normal_force: 0.0,
            stretch: Vector3::zeros(),
            friction_force: Vector3::zeros(),
            sliding: false,
            force: Vector3::zeros(),
        }
    }
}

/// The object's pose and twist as the contact stage reads them (Σ_b).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ObjectKinematics {
    /// R_o.
    pub rotation: Matrix3<f64>,
    /// o_o, the centre of mass (m).
    pub position: Vector3<f64>,
    /// ȯ_o (m/s).
    pub velocity: Vector3<f64>,
    /// ω_o (rad/s).
    pub angular_velocity: Vector3<f64>,
}

impl ObjectKinematics {
    /// The velocity of the object point at p: `v_o + ω_o × (p − o_o)`.
    #[inline]
    pub fn velocity_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.velocity + self.angular_velocity.cross(&(p - self.position))
    }
}

/// The closest surface point c to `p` (Σ_o), the outward unit normal there and the signed
/// distance d. Outside a box the closest point is the clamp of p to the box, found directly (the
/// hot path of the case study; [`Shape::project`] gives the same point); otherwise the shape's
/// projection and chart. Outside, n̂ = (p − c)/d (the face normal over a face, rounded past an
/// edge); on or inside the surface, the chart's normal.
fn closest_point(shape: &Shape, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, f64) {
    if let Shape::Box(b) = shape {
        let h = b.half_extents();
        let c = p.zip_map(&h, |x, half| x.clamp(-half, half));
        let off = p - c;
        let d = off.norm();
        if d > 1e-12 {
            return (c, off / d, d);
        }
    }
    let projection = shape.project(p);
    let d = projection.signed_distance;
    match shape.eval(projection.chart, &projection.xi) {
        Some(cp) => {
            let off = p - cp.position;
            let norm = off.norm();
            let n = if d > 0.0 && norm > 1e-12 {
                off / norm
            } else {
                cp.normal
            };
            (cp.position, n, d)
        }
        None => (*p, Vector3::z(), d),
    }
}

/// The contact's geometry and pad force for the finger point `o_f` moving at `v_f`, with the
/// friction anchor `anchor` (a point in Σ_o; `None` before the contact has one), into `out`.
/// Allocates nothing.
pub(crate) fn evaluate(
    contact: &PadContact,
    shape: &Shape,
    object: &ObjectKinematics,
    o_f: &Vector3<f64>,
    v_f: &Vector3<f64>,
    anchor: Option<&Vector3<f64>>,
    out: &mut ContactState,
) {
    // Closest point and normal, in Σ_o, then in Σ_b.
    let p_local = object.rotation.transpose() * (o_f - object.position);
    let (c_local, n_local, d) = closest_point(shape, &p_local);
    let normal = object.rotation * n_local;
    let contact_point = object.position + object.rotation * c_local;
    *out = ContactState {
        finger_point: *o_f,
        contact_point,
        normal,
        distance: d,
        ..ContactState::default()
    };
    let l = contact.pad.rest_length;
    if d.is_nan() || d >= l {
        return;
    }
    // (8): compression from the distance; its rate from the relative velocity along n̂.
    let v_rel = v_f - object.velocity_at(o_f);
    let compression = l - d;
    let compression_rate = -normal.dot(&v_rel);
    let f_n = contact.pad.normal_force(compression, compression_rate);
    out.in_contact = true;
    out.compression = compression;
    out.compression_rate = compression_rate;
    out.normal_force = f_n;

    // Stick-slip friction: the tangential spring from the anchor to o_f, clamped to the cone.
    let fr = &contact.friction;
    if let (Some(a), true) = (anchor, fr.coefficient > 0.0) {
        let a_world = object.position + object.rotation * a;
        let tangential = |x: Vector3<f64>| x - normal * normal.dot(&x);
        let s = tangential(o_f - a_world);
        let v_t = tangential(v_rel);
        let trial = s * fr.stiffness + v_t * fr.damping;
        let limit = fr.coefficient * f_n;
        let size = trial.norm();
        let (f_t, sliding) = if size > limit {
            (
                if size > 0.0 {
                    trial * (limit / size)
                } else {
                    trial
                },
                true,
            )
        } else {
            (trial, false)
        };
        out.stretch = s;
        out.friction_force = f_t;
        out.sliding = sliding;
    }
    out.force = -normal * f_n + out.friction_force;
}

/// The return map of the friction spring, between steps: a new contact anchors where o_f is, a
/// lost one drops its anchor, and a stretch beyond the cone `k_t |s| ≤ μ f_n` drags the anchor
/// along s until it is on the cone. Returns whether the anchor changed.
pub(crate) fn update_anchor(
    contact: &PadContact,
    object: &ObjectKinematics,
    state: &ContactState,
    anchor: &mut Option<Vector3<f64>>,
) -> bool {
    let to_object = |p: Vector3<f64>| object.rotation.transpose() * (p - object.position);
    if !state.in_contact {
        let had = anchor.is_some();
        *anchor = None;
        return had;
    }
    let fr = &contact.friction;
    match anchor {
        None => {
            *anchor = Some(to_object(state.finger_point));
            true
        }
        Some(a) => {
            let stretch = state.stretch.norm();
            let allowed = if fr.stiffness > 0.0 {
                fr.coefficient * state.normal_force / fr.stiffness
            } else {
                0.0
            };
            if stretch > allowed {
                let s = state.stretch * (allowed / stretch);
                *a = to_object(state.finger_point - s);
                true
            } else {
                false
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`evaluate`] into a fresh state.
    fn eval(
        c: &PadContact,
        shape: &Shape,
        object: &ObjectKinematics,
        o_f: &Vector3<f64>,
        v_f: &Vector3<f64>,
        anchor: Option<&Vector3<f64>>,
    ) -> ContactState {
        let mut s = ContactState::default();
        evaluate(c, shape, object, o_f, v_f, anchor, &mut s);
        s
    }

    fn pad_contact(mu: f64) -> PadContact {
        PadContact {
            name: "f".into(),
            tip_frame: FrameId(0),
            pad: ElasticPad {
                rest_length: 0.02,
                stiffness: 1000.0,
                damping: 0.0,
            },
            friction: Friction {
                coefficient: mu,
                stiffness: 1000.0,
                damping: 0.0,
            },
        }
    }

    fn still_object() -> ObjectKinematics {
        ObjectKinematics {
            rotation: Matrix3::identity(),
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }

    fn unit_box() -> Shape {
        match Shape::new_box(Vector3::new(0.05, 0.01, 0.02)) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn compression_comes_from_the_distance_and_the_force_never_pulls() {
        let c = pad_contact(0.0);
        let obj = still_object();
        let shape = unit_box();
        // 15 mm above the +y face: Δl = 5 mm, f_n = 5 N, along -n on the object.
        let s = eval(
            &c,
            &shape,
            &obj,
            &Vector3::new(0.01, 0.025, 0.0),
            &Vector3::zeros(),
            None,
        );
        assert!(s.in_contact);
        assert!((s.compression - 0.005).abs() < 1e-15);
        assert!((s.normal_force - 5.0).abs() < 1e-12);
        assert!((s.force - Vector3::new(0.0, -5.0, 0.0)).norm() < 1e-12);
        // 25 mm above: no contact.
        let s = eval(
            &c,
            &shape,
            &obj,
            &Vector3::new(0.01, 0.035, 0.0),
            &Vector3::zeros(),
            None,
        );
        assert!(!s.in_contact && s.normal_force == 0.0);
        // Leaving fast with damping: the force clamps at zero instead of pulling.
        let mut damped = c.clone();
        damped.pad.damping = 20.0;
        let s = eval(
            &damped,
            &shape,
            &obj,
            &Vector3::new(0.01, 0.029, 0.0),
            &Vector3::new(0.0, 1.0, 0.0),
            None,
        );
        assert!(s.in_contact && s.normal_force == 0.0);
    }

    #[test]
    fn past_an_edge_the_normal_rounds_the_corner() {
        let c = pad_contact(0.0);
        let s = eval(
            &c,
            &unit_box(),
            &still_object(),
            &Vector3::new(0.06, 0.02, 0.0),
            &Vector3::zeros(),
            None,
        );
        let expected = Vector3::new(0.01, 0.01, 0.0).normalize();
        assert!((s.normal - expected).norm() < 1e-12);
        assert!((s.distance - 0.01 * 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn friction_sticks_inside_the_cone_and_slides_on_it() {
        let c = pad_contact(0.5);
        let obj = still_object();
        let shape = unit_box();
        // f_n = 5 N; μ f_n = 2.5 N; the anchor 1 mm behind o_f along x: 1 N, sticking.
        let p = Vector3::new(0.01, 0.025, 0.0);
        let anchor = Vector3::new(0.009, 0.025, 0.0);
        let s = eval(&c, &shape, &obj, &p, &Vector3::zeros(), Some(&anchor));
        assert!(!s.sliding);
        assert!((s.friction_force - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        // 4 mm: 4 N > 2.5 N, sliding, the force on the cone along the stretch.
        let anchor = Vector3::new(0.006, 0.025, 0.0);
        let s = eval(&c, &shape, &obj, &p, &Vector3::zeros(), Some(&anchor));
        assert!(s.sliding);
        assert!((s.friction_force - Vector3::new(2.5, 0.0, 0.0)).norm() < 1e-12);
        // The return map drags the anchor onto the cone: 2.5 mm behind o_f.
        let mut a = Some(anchor);
        update_anchor(&c, &obj, &s, &mut a);
        let a = a.unwrap_or_else(Vector3::zeros);
        assert!((a - Vector3::new(0.0075, 0.025, 0.0)).norm() < 1e-12);
    }
}
