//! Fuzz targets for ambidex's input handling and a seeded mutator for a stable-toolchain
//! fuzzing loop (`src/main.rs`). The same targets back the libFuzzer binaries under
//! `fuzz_targets/` (`cargo fuzz`, nightly).
//!
//! A target returns normally for every input, accepted or refused with an error; a panic is
//! the bug being hunted.

use std::path::Path;

use ambidex::dynamics::{bias, crba, DynamicsData};
use ambidex::grasp::{classify, GraspKinematics};
use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData};
use ambidex::model::{model_from_urdf_str, FrameId};
use ambidex::scenario::Scenario;
use nalgebra::{DVector, Matrix6xX, Vector3};

/// The inputs each target takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// `Scenario::from_toml`, then what `ambidex classify`, the planner and the simulation do
    /// with it.
    Scenario,
    /// `model_from_urdf_str`, then what `ambidex fk` and `ambidex dynamics` do with it.
    Urdf,
}

impl Target {
    /// Its name, as on the command line and in corpus/ and crashes/.
    pub fn name(self) -> &'static str {
        match self {
            Target::Scenario => "scenario",
            Target::Urdf => "urdf",
        }
    }

    /// The file extension of its inputs.
    pub fn extension(self) -> &'static str {
        match self {
            Target::Scenario => "toml",
            Target::Urdf => "urdf",
        }
    }

    /// Runs the target on one input; returns what became of it (see [`scenario`]).
    pub fn run(self, data: &[u8], base_dir: &Path) -> String {
        match self {
            Target::Scenario => scenario(data, base_dir),
            Target::Urdf => urdf(data),
        }
    }

    /// Tokens the mutator splices in: syntax, names of fields and elements, awkward numbers.
    pub fn dictionary(self) -> &'static [&'static str] {
        match self {
            Target::Scenario => TOML_TOKENS,
            Target::Urdf => URDF_TOKENS,
        }
    }
}

/// Parses and builds a scenario; when it loads, classifies its initial grasp and builds its
/// world, controller and planner, as the commands do.
///
/// Returns a signature of the outcome: the error message with its numbers removed, or "ok".
/// The fuzzing loop keeps the inputs whose signature is new, a cheap stand-in for coverage.
pub fn scenario(data: &[u8], base_dir: &Path) -> String {
    let text = String::from_utf8_lossy(data);
    let s = match Scenario::from_toml(&text, "fuzz.toml", base_dir) {
        Ok(s) => s,
        Err(e) => return signature(&e.to_string()),
    };
    let mut gk = GraspKinematics::new(&s.model, &s.grasp);
    if let Err(e) = gk.update(&s.model, &s.grasp, &s.initial_state) {
        return signature(&e.to_string());
    }
    let class = classify(&s.model, &s.grasp, &gk);
    // The lazily checked tables: the simulated world and the controller.
    if let Err(e) = s.world() {
        return signature(&e.to_string());
    }
    if let Err(e) = s.controller() {
        return signature(&e.to_string());
    }
    match s.planner() {
        Ok(_) => format!("ok, indeterminate {}", class.indeterminate()),
        Err(e) => signature(&e.to_string()),
    }
}

/// A message without its digits and quoted parts, cut to 100 characters: what kind of
/// outcome it is rather than which value caused it.
fn signature(message: &str) -> String {
    let mut out = String::new();
    let mut quote = None;
    for c in message.chars() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if matches!(c, '\'' | '"' | '`') => quote = Some(c),
            None if c.is_ascii_digit() => {}
            None => out.push(c),
        }
        if out.len() >= 100 {
            break;
        }
    }
    out
}

/// Loads a URDF; when it loads, runs forward kinematics, every frame Jacobian, the mass
/// matrix and the bias forces at q = 0 and at q = 0.3, as `fk` and `dynamics` do.
pub fn urdf(data: &[u8]) -> String {
    let text = String::from_utf8_lossy(data);
    let urdf = match model_from_urdf_str(&text, "fuzz.urdf") {
        Ok(u) => u,
        Err(e) => return signature(&e.to_string()),
    };
    let model = &urdf.model;
    let mut kin = KinematicsData::new(model);
    let mut jac = Matrix6xX::zeros(model.nq());
    let mut dyn_data = DynamicsData::new(model);
    for x in [0.0, 0.3] {
        let q = DVector::from_element(model.nq(), x);
        if forward_kinematics(model, &mut kin, &q).is_ok() {
            for f in 0..model.frames.len() {
                frame_jacobian(model, &kin, FrameId(f), &mut jac);
            }
        }
        let _ = crba(model, &mut dyn_data, &q);
        let v = DVector::from_element(model.nq(), 0.1);
        let _ = bias(model, &mut dyn_data, &q, &v, &Vector3::new(0.0, 0.0, -9.81));
    }
    format!("ok, {} joints, {} frames", model.nq(), model.frames.len())
}

const TOML_TOKENS: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "5e-324",
    "-1",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999",
    "0x10",
    "1_000",
    "true",
    "false",
    "\"\"",
    "\"x\"",
    "''",
    "'''",
    "\"\"\"",
    "[]",
    "{}",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    ".",
    "\n",
    "#",
    "\\",
    "\\u0000",
    "\"\\u00e9\"",
    "1979-05-27T07:32:00Z",
    "[[contacts]]",
    "[robot]",
    "[[robot.joints]]",
    "[[robot.frames]]",
    "[object]",
    "[initial]",
    "[planner]",
    "[planner.supervisor]",
    "[[planner.tasks]]",
    "[[planner.constraints]]",
    "[controller]",
    "[simulation]",
    "name",
    "motion_space",
    "\"spatial\"",
    "\"planar\"",
    "gravity",
    "urdf",
    "\"two_gripper.urdf\"",
    "\"missing.urdf\"",
    "joints",
    "frames",
    "type",
    "\"prismatic\"",
    "\"revolute\"",
    "parent",
    "origin",
    "xyz",
    "rpy",
    "axis",
    "limits",
    "lower",
    "upper",
    "effort",
    "velocity",
    "inertia",
    "mass",
    "com",
    "diagonal",
    "shape",
    "kind",
    "\"box\"",
    "\"sphere\"",
    "\"ellipsoid\"",
    "\"cylinder\"",
    "radius",
    "half_length",
    "semi_axes",
    "half_extents",
    "face_origins",
    "\"+x\"",
    "\"-z\"",
    "pose",
    "friction",
    "finger",
    "tip_frame",
    "palm_frame",
    "chart",
    "pad",
    "rest_length",
    "stiffness",
    "damping",
    "desired_force",
    "free",
    "\"u\"",
    "\"v\"",
    "\"theta1\"",
    "\"theta3\"",
    "xi",
    "q",
    "solve",
    "duration",
    "period",
    "object_gain",
    "joint_weights",
    "default_weight",
    "contact_weight",
    "priority",
    "\"successive\"",
    "\"augmented\"",
    "task_damping",
    "constraint_gain",
    "supervisor",
    "remove_threshold",
    "insert_threshold",
    "transition_rate",
    "tasks",
    "constraints",
    "residuals",
    "\"force\"",
    "\"moment\"",
    "gain",
    "fingers",
    "desired",
    "thresholds",
    "index",
    "\"full\"",
    "\"simplified\"",
    "groups",
    "\"manipulability\"",
    "\"joint_limits\"",
    "\"finger_collision\"",
    "delta",
    "weight",
    "safety_distance",
    "physical_clearance",
    "kp",
    "kd",
    "force_gains",
    "integral_gain",
    "step",
    "control_period",
    "record_every",
];

const URDF_TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1e-320",
    "-1",
    "0 0 0",
    "nan 0 0",
    "1 0",
    "1 0 0 0",
    "1e308 1e308 1e308",
    "\"",
    "'",
    "<",
    ">",
    "/>",
    "</",
    "=",
    "&amp;",
    "&lt;",
    "&#0;",
    "&unknown;",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "<?xml",
    "?>",
    "<!DOCTYPE robot>",
    "\n",
    "<robot name=\"r\">",
    "</robot>",
    "<link name=\"x\"/>",
    "<link name=\"x\">",
    "</link>",
    "<joint name=\"j\" type=\"revolute\">",
    "</joint>",
    "type=\"floating\"",
    "type=\"planar\"",
    "type=\"spherical\"",
    "type=\"continuous\"",
    "type=\"prismatic\"",
    "type=\"fixed\"",
    "type=\"screw\"",
    "<parent link=\"x\"/>",
    "<child link=\"x\"/>",
    "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>",
    "<origin quat_xyzw=\"0 0 0 0\"/>",
    "version=\"1.1\"",
    "<axis xyz=\"0 0 1\"/>",
    "<axis xyz=\"0 0 0\"/>",
    "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>",
    "<mimic joint=\"j\"/>",
    "<inertial>",
    "</inertial>",
    "<mass value=\"1\"/>",
    "<mass value=\"-1\"/>",
    "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>",
    "<visual>",
    "<geometry><box size=\"1 1 1\"/></geometry>",
    "<material name=\"m\"/>",
    "<collision>",
    "<dynamics damping=\"1\"/>",
    "<safety_controller k_velocity=\"1\"/>",
    "<calibration/>",
    "name",
    "link",
    "joint",
    "xyz",
    "rpy",
    "lower",
    "upper",
    "effort",
    "velocity",
    "ixx",
    "ixy",
    "izz",
    "value",
];

/// A small, seeded pseudo-random generator (SplitMix64): reproducible runs without a
/// dependency.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (`0` when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }

    /// One of the items (`None` when empty).
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> Option<&'a T> {
        items.get(self.below(items.len()))
    }
}

/// Applies 1 (or up to 8) random mutations to `input`: byte flips, random and dictionary insertions,
/// deletions, duplications, splices from `corpus`, and numbers replaced by awkward ones.
pub fn mutate(input: &[u8], corpus: &[Vec<u8>], dictionary: &[&str], rng: &mut Rng) -> Vec<u8> {
    let mut out = input.to_vec();
    // Mostly one mutation (inputs stay close to valid and reach the range checks), sometimes a
    // burst of up to 8.
    let count = if rng.below(4) == 0 {
        1 + rng.below(8)
    } else {
        1
    };
    for _ in 0..count {
        let len = out.len();
        let at = rng.below(len + 1);
        // A third of the mutations replace a number.
        match rng.below(12) {
            0 if len > 0 => {
                let i = rng.below(len);
                out[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                out[i] = rng.next_u64() as u8;
            }
            2 => {
                let n = 1 + rng.below(8);
                let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
                out.splice(at..at, bytes);
            }
            3 | 4 => {
                if let Some(token) = rng.pick(dictionary) {
                    out.splice(at..at, token.bytes());
                }
            }
            5 if len > 0 => {
                let end = (at + 1 + rng.below(64)).min(len);
                out.drain(at.min(end)..end);
            }
            6 if len > 0 => {
                let start = rng.below(len);
                let end = (start + 1 + rng.below(256)).min(len);
                let piece = out[start..end].to_vec();
                out.splice(at..at, piece);
            }
            7 => {
                if let Some(other) = rng.pick(corpus) {
                    let start = rng.below(other.len());
                    let end = (start + 1 + rng.below(512)).min(other.len());
                    let cut = (at + rng.below(512)).min(len);
                    out.splice(at..cut, other[start.min(end)..end].iter().copied());
                }
            }
            _ => replace_a_number(&mut out, rng),
        }
    }
    out
}

const AWKWARD_NUMBERS: &[&str] = &[
    "nan", "inf", "-inf", "0", "-0", "0.0", "-1", "-1.0", "1e308", "-1e308", "1e-320", "1e300",
    "2", "1000000", "3.2", "-3.2", "1.74", "0.5", "100",
];

/// Replaces one number of the text (a run of digits, signs, dots and exponents) by an awkward
/// one: the most productive mutation for range checks.
fn replace_a_number(out: &mut Vec<u8>, rng: &mut Rng) {
    let starts: Vec<usize> = (0..out.len())
        .filter(|&i| out[i].is_ascii_digit() && (i == 0 || !is_number_byte(out[i - 1])))
        .collect();
    let Some(&start) = rng.pick(&starts) else {
        return;
    };
    let start = if start > 0 && out[start - 1] == b'-' {
        start - 1
    } else {
        start
    };
    let mut end = start + 1;
    while end < out.len() && is_number_byte(out[end]) {
        end += 1;
    }
    if let Some(n) = rng.pick(AWKWARD_NUMBERS) {
        out.splice(start..end, n.bytes());
    }
}

fn is_number_byte(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'-' | b'+' | b'_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutation_is_reproducible_and_changes_the_input() {
        let corpus = vec![b"a = 1.5\nb = [2, 3]\n".to_vec()];
        let run = |seed| {
            let mut rng = Rng::new(seed);
            (0..20)
                .map(|_| mutate(&corpus[0], &corpus, TOML_TOKENS, &mut rng))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(1), run(1));
        assert!(run(1).iter().any(|m| m != &corpus[0]));
    }
}
