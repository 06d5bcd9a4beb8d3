//! Malformed scenario files and URDF models: each is refused with an error that names the
//! file, the place in it (TOML path or URDF element), the value and what was expected, and
//! nothing panics. Most cases are one small text edit of a valid input: the built-in case
//! study `scenarios/paper.toml` or `tests/fixtures/two_link.urdf`.
//!
//! An input that crashes the fuzzers of `fuzz/` (see fuzz/README.md) becomes a case here; so
//! far they have found none. The last section holds what probing for them did find.

use std::path::{Path, PathBuf};

use ambidex::model::{model_from_urdf_file, model_from_urdf_str, ModelError, UrdfModel};
use ambidex::scenario::{FieldOverride, Scenario, ScenarioError, PAPER_SCENARIO};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions};

const TWO_LINK: &str = include_str!("fixtures/two_link.urdf");

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// `text` with the first `old` replaced by `new` (which must be there: a guard against the
/// base file drifting away from the edit).
fn edited(text: &str, old: &str, new: &str) -> String {
    assert!(text.contains(old), "the base text has no {old:?}");
    text.replacen(old, new, 1)
}

fn paper_with(old: &str, new: &str) -> String {
    edited(PAPER_SCENARIO, old, new)
}

/// The paper without the table `header` (up to the next section rule).
fn paper_without(header: &str) -> String {
    let start = PAPER_SCENARIO
        .find(header)
        .unwrap_or_else(|| panic!("no {header} in paper.toml"));
    let end = PAPER_SCENARIO[start..]
        .find("\n# ----")
        .map_or(PAPER_SCENARIO.len(), |e| start + e);
    format!("{}{}", &PAPER_SCENARIO[..start], &PAPER_SCENARIO[end..])
}

fn scenario_error(text: &str) -> ScenarioError {
    match Scenario::from_toml(text, "bad.toml", &fixtures()) {
        Ok(_) => panic!("the scenario was accepted"),
        Err(e) => e,
    }
}

/// The message of the error of a scenario, checked to name the file and every `part`.
fn scenario_message(text: &str, parts: &[&str]) -> String {
    let msg = scenario_error(text).to_string();
    assert!(msg.starts_with("bad.toml"), "no file name in: {msg}");
    for p in parts {
        assert!(msg.contains(p), "{p:?} missing from: {msg}");
    }
    msg
}

fn urdf_error(text: &str) -> ModelError {
    match model_from_urdf_str(text, "bad.urdf") {
        Ok(m) => panic!("the URDF was accepted: {} joints", m.model.nq()),
        Err(e) => e,
    }
}

/// The message of the error of a URDF, checked to name the file and every `part`.
fn urdf_message(text: &str, parts: &[&str]) -> String {
    let msg = urdf_error(text).to_string();
    assert!(msg.starts_with("bad.urdf"), "no file name in: {msg}");
    for p in parts {
        assert!(msg.contains(p), "{p:?} missing from: {msg}");
    }
    msg
}

fn two_link_with(old: &str, new: &str) -> String {
    edited(TWO_LINK, old, new)
}

#[test]
fn the_unedited_inputs_load() {
    // The base of every edit below is valid, so each error is the edit's.
    if let Err(e) = Scenario::from_toml(PAPER_SCENARIO, "paper.toml", Path::new(".")) {
        panic!("{e}");
    }
    match model_from_urdf_str(TWO_LINK, "two_link.urdf") {
        Ok(UrdfModel { model, .. }) => assert_eq!(model.nq(), 2),
        Err(e) => panic!("{e}"),
    }
}

// ---------------------------------------------------------------------------------------------
// Scenario: empty, garbage, syntax.

#[test]
fn empty_scenario() {
    scenario_message("", &["1:1", "empty", "scenarios/paper.toml"]);
    scenario_message(" \n\t\n", &["empty"]);
}

#[test]
fn binary_garbage_scenario_file() {
    let path = fixtures().join("garbage.bin");
    let msg = match Scenario::from_path(&path) {
        Ok(_) => panic!("garbage accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains("garbage.bin") && msg.contains("UTF-8"),
        "{msg}"
    );
}

#[test]
fn control_characters_in_text() {
    let msg = scenario_message("\u{1}\u{2}\u{7f}@@ = = [", &["1:"]);
    assert!(
        matches!(
            scenario_error("\u{1}\u{2}@@ = = ["),
            ScenarioError::Syntax { .. }
        ),
        "{msg}"
    );
}

#[test]
fn missing_scenario_file() {
    let msg = match Scenario::from_path(&fixtures().join("no_such.toml")) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains("no_such.toml") && msg.contains("cannot read"),
        "{msg}"
    );
}

#[test]
fn unterminated_string() {
    scenario_message(
        &paper_with("name = \"paper\"", "name = \"paper"),
        &["bad.toml:9:"],
    );
}

#[test]
fn duplicate_key() {
    scenario_message(
        &paper_with("solve = true", "solve = true\nsolve = false"),
        &["duplicate key"],
    );
}

#[test]
fn unknown_field_with_nearest_name() {
    let text = paper_with("stiffness = 1000.0", "stifness = 1000.0");
    scenario_message(
        &text,
        &["contacts[0].pad.stifness", "did you mean `stiffness`?"],
    );
}

#[test]
fn unknown_table_with_nearest_name() {
    scenario_message(
        &paper_with("[initial]", "[initiall]"),
        &["initiall", "did you mean `initial`?"],
    );
}

#[test]
fn unknown_joint_field_with_nearest_name() {
    let text = paper_with("axis = [0.0, 0.0, 1.0]", "axes = [0.0, 0.0, 1.0]");
    scenario_message(&text, &["robot.joints[0].axes", "did you mean `axis`?"]);
}

#[test]
fn unknown_shape_kind() {
    scenario_message(
        &paper_with("kind = \"box\"", "kind = \"boxx\""),
        &["object.shape", "did you mean `box`?"],
    );
}

#[test]
fn unknown_motion_space() {
    let text = paper_with("motion_space = \"planar\"", "motion_space = \"planer\"");
    scenario_message(&text, &["motion_space", "did you mean `planar`?"]);
}

// ---------------------------------------------------------------------------------------------
// Scenario: wrong types and missing sections.

#[test]
fn string_for_a_number() {
    let text = paper_with("\nmass = 0.03\npose", "\nmass = \"heavy\"\npose");
    scenario_message(&text, &["object.mass", "invalid type", "expected f64"]);
}

#[test]
fn string_for_a_list() {
    let text = paper_with("q = [1.2003", "q = \"zero\"\nqq = [1.2003");
    scenario_message(&text, &["initial.q", "invalid type"]);
}

#[test]
fn string_for_a_bool() {
    scenario_message(
        &paper_with("solve = true", "solve = \"yes\""),
        &["initial.solve", "invalid type"],
    );
}

#[test]
fn missing_object_section() {
    scenario_message(
        &paper_without("[object]"),
        &["missing field `object`", "add `object` to the file"],
    );
}

#[test]
fn missing_initial_section() {
    scenario_message(&paper_without("[initial]"), &["missing field `initial`"]);
}

#[test]
fn missing_field_in_an_inline_table() {
    let text = paper_with(", damping = 20.0 }", " }");
    scenario_message(
        &text,
        &[
            "contacts[0].pad: missing field `damping`",
            "add `damping` to `contacts[0].pad`",
        ],
    );
}

#[test]
fn gravity_of_two_components() {
    let text = paper_with("gravity = [-9.81, 0.0, 0.0]", "gravity = [0.0, -9.81]");
    scenario_message(&text, &["gravity", "expected 3 numbers, found 2"]);
}

// ---------------------------------------------------------------------------------------------
// Scenario: out-of-range and non-finite values.

#[test]
fn negative_stiffness() {
    let text = paper_with("stiffness = 1000.0", "stiffness = -1.0");
    scenario_message(&text, &["contacts[0].pad.stiffness = -1", "> 0"]);
}

#[test]
fn nan_and_infinite_stiffness() {
    let text = paper_with("stiffness = 1000.0", "stiffness = nan");
    scenario_message(&text, &["contacts[0].pad.stiffness = NaN", "finite"]);
    let text = paper_with("stiffness = 1000.0", "stiffness = inf");
    scenario_message(&text, &["contacts[0].pad.stiffness = inf", "finite"]);
}

#[test]
fn zero_rest_length() {
    let text = paper_with("rest_length = 0.0245", "rest_length = 0.0");
    scenario_message(&text, &["contacts[0].pad.rest_length = 0"]);
}

#[test]
fn negative_damping() {
    let text = paper_with("damping = 20.0 }", "damping = -1.0 }");
    scenario_message(&text, &["contacts[0].pad.damping = -1", ">= 0"]);
}

#[test]
fn negative_object_mass_and_friction() {
    let text = paper_with("\nmass = 0.03\npose", "\nmass = -0.03\npose");
    scenario_message(&text, &["object.mass = -0.03"]);
    scenario_message(
        &paper_with("friction = 0.8", "friction = -0.8"),
        &["object.friction = -0.8"],
    );
}

#[test]
fn negative_box_extent() {
    let text = paper_with("half_extents = [0.0545,", "half_extents = [-0.0545,");
    scenario_message(&text, &["object.shape", "half_extents.x", "-0.0545"]);
}

#[test]
fn nan_gravity_and_infinite_pose() {
    let text = paper_with("gravity = [-9.81, 0.0, 0.0]", "gravity = [0.0, nan, 0.0]");
    scenario_message(&text, &["gravity[1] = NaN"]);
    let text = paper_with(
        "pose = { xyz = [0.0, 0.1, 0.0]",
        "pose = { xyz = [-inf, 0.1, 0.0]",
    );
    scenario_message(&text, &["object.pose.xyz[0] = -inf"]);
}

#[test]
fn non_finite_and_too_large_desired_force() {
    let text = paper_with("desired_force = -2.0", "desired_force = nan");
    scenario_message(&text, &["contacts[1].desired_force = NaN"]);
    // 100 N compresses the 1000 N/m pad by 0.1 m, beyond its 24.5 mm.
    let text = paper_with("desired_force = -2.0", "desired_force = -100.0");
    scenario_message(&text, &["contacts[1].desired_force = -100", "rest length"]);
}

#[test]
fn bad_joint_limits() {
    let limits = "limits = { lower = -1.74, upper = 1.74, effort = 1.5";
    let text = paper_with(
        limits,
        "limits = { lower = 1.74, upper = -1.74, effort = 1.5",
    );
    scenario_message(&text, &["robot.joints[0].limits", "lower <= upper"]);
    let text = paper_with(
        limits,
        "limits = { lower = -1.74, upper = 1.74, effort = -1.5",
    );
    scenario_message(&text, &["robot.joints[0].limits.effort = -1.5"]);
    let text = paper_with(limits, "limits = { lower = nan, upper = 1.74, effort = 1.5");
    scenario_message(&text, &["robot.joints[0].limits.lower = NaN"]);
}

#[test]
fn bad_joint_inertia() {
    let text = paper_with("inertia = { mass = 0.055", "inertia = { mass = -0.055");
    scenario_message(&text, &["robot.joints[0].inertia.mass = -0.055"]);
    let text = paper_with("diagonal = [3.667e-06", "diagonal = [-3.667e-06");
    scenario_message(&text, &["robot.joints[0].inertia.diagonal[0]"]);
}

#[test]
fn zero_and_nan_joint_axis() {
    let text = paper_with("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 0.0, 0.0]");
    scenario_message(&text, &["robot.joints[0].axis", "non-zero"]);
    let text = paper_with("axis = [0.0, 0.0, 1.0]", "axis = [0.0, nan, 1.0]");
    scenario_message(&text, &["robot.joints[0].axis[1] = NaN"]);
}

#[test]
fn infinite_joint_origin() {
    let text = paper_with("rpy = [0, 0, 0] }", "rpy = [inf, 0, 0] }");
    scenario_message(&text, &["robot.joints[0].origin.rpy[0] = inf"]);
}

// ---------------------------------------------------------------------------------------------
// Scenario: wrong vector lengths.

#[test]
fn initial_q_too_short_and_too_long() {
    let text = paper_with("q = [1.2003, ", "q = [");
    scenario_message(
        &text,
        &["initial.q", "a list of 13", "14 entries", "j1, j2"],
    );
    let text = paper_with("q = [1.2003, ", "q = [0.0, 1.2003, ");
    scenario_message(&text, &["initial.q", "a list of 15"]);
}

#[test]
fn initial_q_non_finite_or_outside_the_limits() {
    scenario_message(
        &paper_with("q = [1.2003, ", "q = [nan, "),
        &["initial.q[0] = NaN"],
    );
    let text = paper_with("q = [1.2003, ", "q = [3.0, ");
    scenario_message(&text, &["initial.q[0] = 3", "[-1.74, 1.74] of joint 'j1'"]);
}

#[test]
fn xi_of_one_component() {
    let text = paper_with("xi = [0.03, 0.0]", "xi = [0.03]");
    scenario_message(&text, &["contacts[0].xi", "expected 2 numbers, found 1"]);
}

// ---------------------------------------------------------------------------------------------
// Scenario: names that do not exist or are used twice.

#[test]
fn unknown_tip_and_palm_frames() {
    let text = paper_with("tip_frame = \"tip1\"", "tip_frame = \"tip9\"");
    scenario_message(&text, &["contacts[0].tip_frame = \"tip9\"", "palm1, tip1"]);
    let text = paper_with("palm_frame = \"palm1\"", "palm_frame = \"palm9\"");
    scenario_message(&text, &["contacts[0].palm_frame = \"palm9\""]);
}

#[test]
fn palm_that_does_not_carry_the_tip() {
    let text = paper_with("palm_frame = \"palm1\"", "palm_frame = \"palm2\"");
    scenario_message(
        &text,
        &["contacts[0].palm_frame = \"palm2\"", "tip_frame \"tip1\""],
    );
}

#[test]
fn unknown_chart() {
    scenario_message(
        &paper_with("chart = \"+y\"", "chart = \"+w\""),
        &["contacts[0].chart = \"+w\"", "+x"],
    );
}

#[test]
fn unknown_and_repeated_free_variables() {
    let text = paper_with("free = [\"theta2\"]", "free = [\"w\"]");
    scenario_message(&text, &["contacts[0].free[0] = \"w\"", "theta1"]);
    let text = paper_with("free = [\"theta2\"]", "free = [\"theta2\", \"theta2\"]");
    scenario_message(&text, &["contacts[0].free[1] = \"theta2\"", "once"]);
}

#[test]
fn duplicate_finger_names() {
    let text = paper_with("finger = \"finger2\"", "finger = \"finger1\"");
    scenario_message(&text, &["contacts[1].finger = \"finger1\"", "its own name"]);
}

#[test]
fn no_contacts() {
    let text = r#"
name = "no_contacts"
motion_space = "planar"
contacts = []
[[robot.joints]]
name = "j1"
type = "revolute"
axis = [0.0, 0.0, 1.0]
[object]
shape = { kind = "sphere", radius = 0.02 }
mass = 0.01
pose = {}
[initial]
q = [0.0]
"#;
    scenario_message(text, &["contacts = []", "at least one"]);
}

#[test]
fn xi_outside_its_chart_or_missing() {
    let text = paper_with("xi = [0.03, 0.0]", "xi = [0.5, 0.0]");
    scenario_message(
        &text,
        &["contacts[0].xi = [0.5, 0.0]", "chart \"+y\"", "u in ["],
    );
    let text = paper_with("xi = [0.03, 0.0]", "");
    scenario_message(&text, &["contacts[0].xi = (missing)", "initial.solve"]);
}

#[test]
fn solved_initial_configuration_past_a_joint_limit() {
    // Tip 4 at x = 45 mm with the paper's guess: the solution puts j14 at 1.87 rad.
    let text = paper_with("xi = [0.0665, 0.0]", "xi = [0.0995, 0.0]");
    scenario_message(
        &text,
        &[
            "initial.q[13]",
            "initial.solve takes to 1.87",
            "'j14'",
            "[-1.74, 1.74]",
        ],
    );
}

#[test]
fn joint_armature_is_read_and_checked() {
    let line = "limits = { lower = -1.74, upper = 1.74, effort = 1.5, velocity = 6.0 }";
    let with = |a: &str| paper_with(line, &format!("{line}\narmature = {a}"));
    let s = match Scenario::from_toml(&with("2e-4"), "ok.toml", &fixtures()) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(s.model.joints[0].armature, 2e-4);
    assert!(s.model.joints[1..].iter().all(|j| j.armature == 0.0));
    scenario_message(&with("-1e-3"), &["robot.joints[0].armature", "-0.001"]);
}

#[test]
fn duplicate_joint_name() {
    let text = paper_with("name = \"j2\"", "name = \"j1\"");
    scenario_message(&text, &["robot.joints[1].name = \"j1\"", "its own name"]);
}

#[test]
fn unknown_parent_joint() {
    let text = paper_with("parent = \"j1\"", "parent = \"j99\"");
    scenario_message(
        &text,
        &["robot.joints[1].parent = \"j99\"", "defined above"],
    );
}

#[test]
fn frame_on_an_unknown_parent_and_duplicate_frame() {
    let text = paper_with(
        "name = \"palm1\"\nparent = \"j2\"",
        "name = \"palm1\"\nparent = \"wrist\"",
    );
    scenario_message(&text, &["robot.frames[0].parent = \"wrist\""]);
    let text = paper_with("name = \"tip2\"", "name = \"tip1\"");
    scenario_message(&text, &["robot.frames[2].name = \"tip1\""]);
}

#[test]
fn unknown_box_face() {
    let text = paper_with("face_origins = { \"-y\"", "face_origins = { \"-q\"");
    scenario_message(&text, &["object.shape.face_origins.\"-q\"", "a face name"]);
}

// ---------------------------------------------------------------------------------------------
// Scenario: the robot from a URDF file, found relative to the scenario file.

#[test]
fn both_urdf_and_inline_joints() {
    let text = paper_with(
        "[[robot.joints]]",
        "[robot]\nurdf = \"two_link.urdf\"\n\n[[robot.joints]]",
    );
    scenario_message(&text, &["robot = both `urdf` and [[robot.joints]]"]);
}

#[test]
fn urdf_path_that_does_not_exist() {
    let path = fixtures().join("urdf_scenario/missing_urdf.toml");
    let msg = match Scenario::from_path(&path) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    for p in [
        "missing_urdf.toml",
        "robot.urdf = \"no_such_robot.urdf\"",
        "urdf_scenario/no_such_robot.urdf",
    ] {
        assert!(msg.contains(p), "{p:?} missing from: {msg}");
    }
}

#[test]
fn urdf_relative_to_the_scenario_file() {
    // ../two_link.urdf is found from the scenario's folder, whatever the working directory: the
    // error is the contact's, naming the URDF's link frames.
    let path = fixtures().join("urdf_scenario/unknown_tip.toml");
    let msg = match Scenario::from_path(&path) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains("contacts[0].tip_frame = \"fingertip\""),
        "{msg}"
    );
    assert!(msg.contains("base, l1, l2, tip"), "{msg}");
}

#[test]
fn urdf_with_a_cycle_in_a_scenario() {
    let path = fixtures().join("urdf_scenario/cycle_urdf.toml");
    let msg = match Scenario::from_path(&path) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains("robot:") && msg.contains("cycle.urdf") && msg.contains("cycle"),
        "{msg}"
    );
    // Said once, not repeated by a chained source.
    assert_eq!(msg.matches("no root link").count(), 1, "{msg}");
}

// ---------------------------------------------------------------------------------------------
// URDF: structure.

#[test]
fn empty_and_garbage_urdf() {
    urdf_message("", &["cannot read URDF"]);
    urdf_message("\u{0}\u{1}not xml at all <<<", &["cannot read URDF"]);
    let msg = match model_from_urdf_file(&fixtures().join("garbage.bin")) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains("garbage.bin") && msg.contains("cannot read URDF"),
        "{msg}"
    );
}

#[test]
fn missing_urdf_file() {
    let msg = match model_from_urdf_file(&fixtures().join("no_such.urdf")) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(msg.contains("no_such.urdf"), "{msg}");
}

#[test]
fn robot_without_links() {
    urdf_message("<robot name=\"empty\"></robot>", &["no <link>"]);
}

#[test]
fn robot_without_movable_joints() {
    let text = r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
    urdf_message(text, &["no movable joint"]);
    urdf_message(
        "<robot name=\"r\"><link name=\"a\"/></robot>",
        &["no movable joint"],
    );
}

#[test]
fn cycle_of_joints() {
    let text = include_str!("fixtures/cycle.urdf");
    urdf_message(text, &["cycle"]);
    // A cycle below a proper root.
    let text = two_link_with(
        "<joint name=\"tip_fixed\"",
        "<joint name=\"back\" type=\"revolute\"><parent link=\"l2\"/><child link=\"l1\"/>\
         <axis xyz=\"0 0 1\"/></joint>\n  <joint name=\"tip_fixed\"",
    );
    urdf_message(&text, &["link 'l1' is the child of more than one joint"]);
}

#[test]
fn joint_whose_parent_is_its_child() {
    let text = two_link_with(
        "<parent link=\"l1\"/><child link=\"l2\"/>",
        "<parent link=\"l2\"/><child link=\"l2\"/>",
    );
    urdf_message(&text, &["joint 'j2'", "link 'l2' as both"]);
}

#[test]
fn joint_naming_an_undefined_link() {
    let text = two_link_with("<child link=\"l2\"/>", "<child link=\"l3\"/>");
    urdf_message(&text, &["joint 'j2'", "'l3'", "not defined"]);
}

#[test]
fn two_roots() {
    let text = two_link_with(
        "<link name=\"base\"/>",
        "<link name=\"base\"/><link name=\"stray\"/>",
    );
    urdf_message(&text, &["several root links", "stray"]);
}

#[test]
fn duplicate_link_and_joint_names() {
    let text = two_link_with(
        "<link name=\"tip\"/>",
        "<link name=\"tip\"/><link name=\"l1\"/>",
    );
    urdf_message(&text, &["two <link> elements are named 'l1'"]);
    let text = two_link_with("<joint name=\"tip_fixed\"", "<joint name=\"j1\"");
    urdf_message(&text, &["two <joint> elements are named 'j1'"]);
}

#[test]
fn unsupported_joint_types() {
    for kind in ["floating", "planar", "spherical"] {
        let text = std::fs::read_to_string(fixtures().join(format!("{kind}.urdf")))
            .unwrap_or_else(|e| panic!("{e}"));
        urdf_message(
            &text,
            &[
                "joint 'j2'",
                &format!("type '{kind}'"),
                "revolute, continuous, prismatic or fixed",
            ],
        );
    }
    let text = two_link_with("type=\"revolute\"", "type=\"screw\"");
    urdf_message(
        &text,
        &["cannot read URDF", "type=\"screw\" is not a joint type"],
    );
}

#[test]
fn a_urdf_the_parser_refuses_is_located_by_element_and_line() {
    // The parser alone said "custom: missing field `link`", of no element.
    let text = two_link_with("<parent link=\"base\"/>", "<parent/>");
    let line_of = |needle: &str| {
        let at = text
            .find(needle)
            .unwrap_or_else(|| panic!("no {needle} in the URDF"));
        1 + text[..at].matches('\n').count()
    };
    let line = line_of("<parent/>");
    assert!(line_of("<joint") < line);
    urdf_message(
        &text,
        &[
            "bad.urdf: cannot read URDF",
            &format!("line {line}: <joint name=\"j1\"> <parent>: missing the attribute link"),
            "the parser: ",
        ],
    );
}

#[test]
fn mimic_joint() {
    let text = two_link_with(
        "<joint name=\"j2\" type=\"revolute\">",
        "<joint name=\"j2\" type=\"revolute\"><mimic joint=\"j1\"/>",
    );
    urdf_message(&text, &["joint 'j2'", "'mimic'"]);
}

// ---------------------------------------------------------------------------------------------
// URDF: values.

#[test]
fn nan_and_infinite_joint_origin() {
    let text = two_link_with(
        "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>",
        "<origin xyz=\"0 nan 0\" rpy=\"0 0 0\"/>",
    );
    urdf_message(&text, &["joint 'j1'", "<origin xyz=\"0 NaN 0\">", "finite"]);
    let text = two_link_with(
        "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>",
        "<origin xyz=\"0 0 0\" rpy=\"inf 0 0\"/>",
    );
    urdf_message(&text, &["joint 'j1'", "<origin rpy=\"inf 0 0\">"]);
}

#[test]
fn zero_and_nan_axis() {
    let text = two_link_with("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>");
    urdf_message(
        &text,
        &["joint 'j1'", "<axis xyz=\"0 0 0\">", "not all zero"],
    );
    let text = two_link_with("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"NaN 0 1\"/>");
    urdf_message(&text, &["joint 'j1'", "<axis xyz=\"NaN 0 1\">"]);
}

#[test]
fn bad_limits() {
    let limit = "<limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"5\"/>";
    let text = two_link_with(
        limit,
        "<limit lower=\"nan\" upper=\"2\" effort=\"1\" velocity=\"5\"/>",
    );
    urdf_message(&text, &["joint 'j1'", "<limit lower=\"NaN\">"]);
    let text = two_link_with(
        limit,
        "<limit lower=\"2\" upper=\"-2\" effort=\"1\" velocity=\"5\"/>",
    );
    urdf_message(&text, &["joint 'j1'", "lower <= upper"]);
    let text = two_link_with(
        limit,
        "<limit lower=\"-2\" upper=\"2\" effort=\"-1\" velocity=\"5\"/>",
    );
    urdf_message(&text, &["joint 'j1'", "<limit effort=\"-1\">"]);
    let text = two_link_with(
        limit,
        "<limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"inf\"/>",
    );
    urdf_message(&text, &["joint 'j1'", "<limit velocity=\"inf\">"]);
}

#[test]
fn negative_and_nan_mass() {
    let text = two_link_with("<mass value=\"0.1\"/>", "<mass value=\"-0.1\"/>");
    urdf_message(
        &text,
        &["link 'l1'", "<inertial><mass value=\"-0.1\">", ">= 0"],
    );
    let text = two_link_with("<mass value=\"0.1\"/>", "<mass value=\"nan\"/>");
    urdf_message(&text, &["link 'l1'", "<inertial><mass value=\"NaN\">"]);
}

#[test]
fn negative_nan_and_indefinite_inertia() {
    let text = two_link_with("ixx=\"1e-5\"", "ixx=\"-1e-5\"");
    urdf_message(
        &text,
        &["link 'l1'", "<inertial><inertia", "positive semi-definite"],
    );
    // Products too large for the moments: eigenvalues 1e-4 +- 5e-3.
    let text = two_link_with("ixy=\"0\"", "ixy=\"5e-3\"");
    urdf_message(&text, &["link 'l1'", "positive semi-definite"]);
    let text = two_link_with("izz=\"1e-4\"", "izz=\"inf\"");
    urdf_message(&text, &["link 'l1'", "<inertial><inertia izz=\"inf\">"]);
}

#[test]
fn nan_inertial_origin() {
    let text = two_link_with("<origin xyz=\"0.05 0 0\"", "<origin xyz=\"0.05 0 nan\"");
    urdf_message(
        &text,
        &["link 'l1'", "<inertial><origin xyz=\"0.05 0 NaN\">"],
    );
}

#[test]
fn vector_of_two_numbers() {
    let text = two_link_with("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 1\"/>");
    urdf_message(&text, &["cannot read URDF", "expected 3"]);
}

#[test]
fn origin_overflowing_when_composed() {
    // Each origin is finite; the links fixed one to the other end up at 2e308 m = inf.
    let text = two_link_with(
        "<link name=\"tip\"/>",
        "<link name=\"tip\"/><link name=\"tip2\"/>\n  <joint name=\"f2\" type=\"fixed\">\
         <parent link=\"tip\"/><child link=\"tip2\"/><origin xyz=\"1e308 0 0\"/></joint>",
    );
    let text = edited(
        &text,
        "<origin xyz=\"0.1 0 0\" rpy=\"0 0 0\"/>\n  </joint>\n  <link name=\"tip\"/>",
        "<origin xyz=\"1e308 0 0\"/>\n  </joint>\n  <link name=\"tip\"/>",
    );
    urdf_message(
        &text,
        &["joint 'f2'", "<origin xyz=\"1e308 0 0\">", "stays finite"],
    );
}

// ---------------------------------------------------------------------------------------------
// Finite values whose derived quantities overflow (found while probing for the fuzzer).

#[test]
fn joint_axis_whose_norm_overflows() {
    let text = paper_with("axis = [0.0, 0.0, 1.0]", "axis = [1e300, 1e300, 0.0]");
    scenario_message(&text, &["robot.joints[0].axis", "non-zero direction"]);
    let text = two_link_with("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"1e300 1e300 0\"/>");
    urdf_message(&text, &["joint 'j1'", "<axis xyz=\"1e300 1e300 0\">"]);
}

#[test]
fn object_inertia_that_overflows() {
    let shape = "kind = \"box\", half_extents = [0.0545, 0.0143, 0.02]";
    let text = paper_with(
        shape,
        "kind = \"box\", half_extents = [1e200, 0.0143, 0.02]",
    );
    scenario_message(
        &text,
        &["object.inertia[1] (of a solid of the shape and mass) = inf"],
    );
}

#[test]
fn tiny_and_huge_numbers_are_printed_short() {
    let text = paper_with("rest_length = 0.0245", "rest_length = 1e-300");
    scenario_message(
        &text,
        &["contacts[0].desired_force = 2", "rest length 1e-300 m"],
    );
    let text = paper_with("stiffness = 1000.0", "stiffness = -1e300");
    scenario_message(&text, &["contacts[0].pad.stiffness = -1e300 is invalid"]);
}

#[test]
fn planner_scheme_names_are_checked() {
    // The planner's tables are checked on loading (the planner is built then).
    scenario_message(
        &paper_with(
            "transition_rate = 20.0",
            "transition_rate = 20.0\ntransition_profile = \"smooth\"",
        ),
        &[
            "bad.toml",
            "planner.supervisor.transition_profile = \"smooth\"",
            "\"critically_damped\"",
        ],
    );
    scenario_message(
        &paper_with("priority = \"successive\"", "priority = \"nested\""),
        &["bad.toml", "planner.priority = \"nested\"", "\"augmented\""],
    );
}

#[test]
fn joint_limit_ranges_are_one_range_or_a_margin() {
    let planner_error = |text: &str| scenario_error(text).to_string();
    let both = planner_error(&paper_with(
        "lower = -1.6\n",
        "lower = -1.6\nmargin = 0.1\n",
    ));
    assert!(
        both.contains("margin = 0.1") && both.contains("either lower and upper"),
        "{both}"
    );
    let neither = planner_error(&paper_with("lower = -1.6\nupper = 1.6\n", ""));
    assert!(neither.contains("lower = (none)"), "{neither}");
    let wide = planner_error(&paper_with("lower = -1.6\nupper = 1.6\n", "margin = 2.0\n"));
    assert!(
        wide.contains("less than half of joint 'j1''s range [-1.74, 1.74]"),
        "{wide}"
    );
    // A margin gives each joint its own safe range: 0.14 rad inside ±1.74 is the paper's ±1.6,
    // so the first 0.1 s of the plan (the joint-limit cost rises at 20 ms) is the same.
    let cost = |text: &str| {
        let s =
            Scenario::from_toml(text, "margin.toml", &fixtures()).unwrap_or_else(|e| panic!("{e}"));
        let mut p = s.planner().unwrap_or_else(|e| panic!("{e}"));
        p.duration = 0.1;
        let r = ambidex::planner::plan(&s.model, &s.grasp, &p, &s.initial_state, 1)
            .unwrap_or_else(|e| panic!("{e}"));
        r.series
            .column("cost_joint_limits")
            .unwrap_or_else(|| panic!("no cost column"))
    };
    let (paper, margin) = (
        cost(PAPER_SCENARIO),
        cost(&paper_with(
            "lower = -1.6\nupper = 1.6\n",
            "margin = 0.14\n",
        )),
    );
    assert!(paper.iter().copied().fold(0.0, f64::max) > 1e-3);
    for (a, b) in paper.iter().zip(&margin) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

// ---------------------------------------------------------------------------------------------
// Force and stand-off schedules (hand-to-hand passing) and files layered on a base.

/// The paper with finger 2's contact given `schedules` after its desired force.
/// The paper with a 6 s task and finger 2's `schedules` (a passing after the 4 s regrasp).
fn finger2_with(schedules: &str) -> String {
    edited(
        &paper_with(
            "desired_force = -2.0",
            &format!("desired_force = -2.0\n{schedules}"),
        ),
        "duration = 4.0",
        "duration = 6.0",
    )
}

#[test]
fn a_force_schedule_that_steps_reverses_or_overloads() {
    // Its first force is not desired_force: a step at the first knot.
    scenario_message(
        &finger2_with("force_schedule = [[4.0, -1.0], [5.0, 0.0]]"),
        &[
            "contacts[1].force_schedule[0][1] = -1",
            "desired_force (-2)",
            "no step",
        ],
    );
    // Knot times that do not increase.
    scenario_message(
        &finger2_with("force_schedule = [[4.0, -2.0], [4.0, 0.0]]"),
        &[
            "contacts[1].force_schedule[1][0] = 4",
            "after the previous knot's 4",
        ],
    );
    scenario_message(
        &finger2_with("force_schedule = [[-1.0, -2.0]]"),
        &["contacts[1].force_schedule[0][0] = -1", ">= 0"],
    );
    // The other side's sign: the finger would pull.
    scenario_message(
        &finger2_with("force_schedule = [[4.0, -2.0], [5.0, 1.0]]"),
        &[
            "contacts[1].force_schedule[1][1] = 1",
            "desired_force's sign (-2) or 0",
        ],
    );
    // A compression past the pad's rest length.
    scenario_message(
        &finger2_with("force_schedule = [[4.0, -2.0], [5.0, -30.0]]"),
        &["contacts[1].force_schedule[1][1] = -30", "rest length"],
    );
    scenario_message(
        &finger2_with("force_schedule = [[4.0, -2.0], [5.0, nan]]"),
        &["contacts[1].force_schedule[1][1] = NaN", "finite"],
    );
}

#[test]
fn a_standoff_before_the_pad_is_unloaded_or_below_zero() {
    // The force never reaches 0: the tip would back off while pressing.
    scenario_message(
        &finger2_with("standoff_schedule = [[5.0, 0.0], [5.5, 0.01]]"),
        &[
            "contacts[1].standoff_schedule[0][0] = 5",
            "whose force must be 0",
        ],
    );
    // It starts before the force's last knot.
    scenario_message(
        &finger2_with(
            "force_schedule = [[4.0, -2.0], [5.0, 0.0]]\nstandoff_schedule = [[4.5, 0.0], [5.5, 0.01]]",
        ),
        &["contacts[1].standoff_schedule[0][0] = 4.5", "at or after the force schedule's last knot"],
    );
    scenario_message(
        &finger2_with(
            "force_schedule = [[4.0, -2.0], [5.0, 0.0]]\nstandoff_schedule = [[5.0, 0.0], [5.5, -0.01]]",
        ),
        &["contacts[1].standoff_schedule[1][1] = -0.01", ">= 0"],
    );
    scenario_message(
        &finger2_with(
            "force_schedule = [[4.0, -2.0], [5.0, 0.0]]\nstandoff_schedule = [[5.0, 0.01]]",
        ),
        &["contacts[1].standoff_schedule[0][1] = 0.01", "0 (0)"],
    );
    // A schedule on a contact that starts without pressing.
    scenario_message(
        &paper_with(
            "desired_force = -2.0",
            "desired_force = 0.0\nforce_schedule = [[4.0, 0.0], [5.0, -2.0]]",
        ),
        &[
            "contacts[1].desired_force = 0",
            "a nonzero force for a contact with a schedule",
        ],
    );
    // Knots closer than 10 planner periods.
    scenario_message(
        &finger2_with("force_schedule = [[4.0, -2.0], [4.005, 0.0]]"),
        &[
            "contacts[1].force_schedule[1][0] = 4.005",
            "10 planner periods (0.01 s)",
        ],
    );
    // The valid form loads.
    let text = finger2_with(
        "force_schedule = [[4.0, -2.0], [5.0, 0.0]]\nstandoff_schedule = [[5.0, 0.0], [5.5, 0.01]]",
    );
    let s = Scenario::from_toml(&text, "good.toml", &fixtures()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.pad_references[1].release_time(), Some(4.0));
}

/// `files` (name, text) written into a fresh temporary folder beside a copy of the paper, the
/// first one loaded, the folder removed; the error as its message.
fn layered_files(files: &[(&str, &str)]) -> Result<Scenario, String> {
    let dir = std::env::temp_dir().join(format!(
        "ambidex-layered-{}-{}",
        std::process::id(),
        files[0].0
    ));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(dir.join("paper.toml"), PAPER_SCENARIO).unwrap_or_else(|e| panic!("{e}"));
    for (name, text) in files {
        std::fs::write(dir.join(format!("{name}.toml")), text).unwrap_or_else(|e| panic!("{e}"));
    }
    let loaded = Scenario::from_path(&dir.join(format!("{}.toml", files[0].0)));
    std::fs::remove_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    loaded.map_err(|e| e.to_string())
}

/// A file layered on the paper, loaded.
fn layered(name: &str, text: &str) -> Result<Scenario, String> {
    layered_files(&[(name, text)])
}

fn layered_message(name: &str, text: &str, parts: &[&str]) -> String {
    let msg = match layered(name, text) {
        Ok(_) => panic!("the layered scenario was accepted"),
        Err(e) => e,
    };
    assert!(
        msg.contains(&format!("{name}.toml")),
        "no file name in: {msg}"
    );
    for p in parts {
        assert!(msg.contains(p), "{p:?} missing from: {msg}");
    }
    msg
}

#[test]
fn a_layered_file_sets_each_field_once() {
    // The table replaced the field: kp = 2e4 was silently dropped.
    let e = match layered(
        "twice",
        "base = \"paper.toml\"\n[overrides]\n\"controller.kp\" = 2e4\n\"controller\" = { kp = 3e4, kd = 15.0 }\n",
    ) {
        Ok(_) => panic!("a field set twice was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("twice.toml (on ")
            && e.contains("controller = { kp = 3e4, kd = 15.0 } is invalid")
            && e.contains("`controller.kp = 2e4` sets it"),
        "{e}"
    );
}

#[test]
fn a_layered_file_is_its_base_with_the_overrides() {
    let s = layered(
        "good",
        "base = \"paper.toml\"\n[overrides]\n\"planner.duration\" = 6.0\n\"contacts[2].pad.stiffness\" = 800.0\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.file.planner.as_ref().map(|p| p.duration), Some(6.0));
    assert_eq!(s.grasp.fingers[2].pad.stiffness, 800.0);
    assert_eq!(s.grasp.fingers[1].pad.stiffness, 1000.0);
    assert!(
        s.name.contains("good.toml (on ") && s.name.contains("paper.toml)"),
        "{}",
        s.name
    );
    // A base that is layered itself.
    let top = layered_files(&[
        (
            "top",
            "base = \"good.toml\"\n[overrides]\n\"planner.period\" = 0.002\n",
        ),
        (
            "good",
            "base = \"paper.toml\"\n[overrides]\n\"planner.duration\" = 6.0\n",
        ),
    ])
    .unwrap_or_else(|e| panic!("{e}"));
    let p = top
        .file
        .planner
        .as_ref()
        .unwrap_or_else(|| panic!("no planner"));
    assert_eq!((p.duration, p.period), (6.0, 0.002));
    assert!(
        top.name.contains("top.toml (on ") && top.name.contains("good.toml (on "),
        "{}",
        top.name
    );
}

#[test]
fn a_layered_file_with_a_bad_base_or_overrides() {
    layered_message(
        "nobase",
        "base = \"missing.toml\"\n",
        &["missing.toml (the base of", "No such file"],
    );
    layered_message(
        "device",
        "base = \"/dev/zero\"\n",
        &["/dev/zero (the base of", "not a regular file"],
    );
    // The scenario and a URDF themselves: /dev/zero filled the memory.
    if Path::new("/dev/zero").exists() {
        let e = match Scenario::from_path(Path::new("/dev/zero")) {
            Ok(_) => panic!("/dev/zero read as a scenario"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("/dev/zero") && e.contains("not a regular file"),
            "{e}"
        );
        let e = match model_from_urdf_file(Path::new("/dev/zero")) {
            Ok(_) => panic!("/dev/zero read as a URDF"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("/dev/zero") && e.contains("not a regular file"),
            "{e}"
        );
    }
    layered_message("notstring", "base = 3\n", &["base = 3", "in quotes"]);
    layered_message(
        "beside",
        "base = \"paper.toml\"\nname = \"x\"\n",
        &[
            "name",
            "only base and [overrides]",
            "\"name\" = ... in [overrides]",
        ],
    );
    layered_message(
        "table",
        "base = \"paper.toml\"\n[overrides.planner]\nduration = 6.0\n",
        &["overrides.planner", "its whole path in quotes"],
    );
    // An override the base refuses names the field and the layered file.
    layered_message(
        "badvalue",
        "base = \"paper.toml\"\n[overrides]\n\"contacts[2].pad.stiffness\" = -1.0\n",
        &["contacts[2].pad.stiffness = -1"],
    );
    layered_message(
        "nopath",
        "base = \"paper.toml\"\n[overrides]\n\"planner.nothing.here\" = 1.0\n",
        &["planner.nothing.here", "no table planner.nothing"],
    );
    // A file that is its own base.
    layered_message(
        "cycle",
        "base = \"cycle.toml\"\n",
        &["a chain of at most 8 base files"],
    );
}

// Found by a black-box probe of the command line (2026-12-22): values that loaded without a
// word and were then dropped, rounded or never used.

#[test]
fn a_fixed_length_array_with_more_entries_than_its_length() {
    // serde's arrays take the first N entries of a longer array: [0.03, 0.0, 5.0] loaded
    // as [0.03, 0.0].
    scenario_message(
        &paper_with("xi = [0.03, 0.0]", "xi = [0.03, 0.0, 5.0]"),
        &["contacts[0].xi", "expected 2 numbers, found 3"],
    );
    scenario_message(
        &paper_with(
            "gravity = [-9.81, 0.0, 0.0]",
            "gravity = [-9.81, 0.0, 0.0, 1.0]",
        ),
        &["gravity", "expected 3 numbers, found 4"],
    );
    let handover = |old: &str, new: &str| {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/handover.toml"),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        match Scenario::from_toml(&edited(&text, old, new), "bad.toml", &dir) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        }
    };
    let msg = handover("[[4.5, 2.0], [5.0, 0.0]]", "[[4.5, 2.0, 7.0], [5.0, 0.0]]");
    assert!(
        msg.contains("force_schedule: expected 2 numbers, found 3"),
        "{msg}"
    );
    // A knot after the task's end would never act.
    let msg = handover("\"planner.duration\" = 6.0", "\"planner.duration\" = 4.2");
    assert!(
        msg.contains("contacts[0].force_schedule[0][0] = 4.5")
            && msg.contains("within planner.duration = 4.2 s"),
        "{msg}"
    );
}

#[test]
fn a_duration_that_is_not_a_whole_number_of_periods_or_too_long() {
    // The plan ran to the nearest sample (0.0015 s ended at 0.002 s, the closed loop at
    // 0.0016 s); 1e30 s hung, 1e5 s aborted on memory.
    for (d, expected) in [
        ("0.0015", "a whole number (>= 1) of planner periods"),
        ("1e-9", "a whole number (>= 1) of planner periods"),
        ("1e30", "at most 1e6 planner periods"),
    ] {
        scenario_message(
            &paper_with("duration = 4.0", &format!("duration = {d}")),
            &["planner.duration", expected],
        );
    }
    let s = Scenario::paper().unwrap_or_else(|e| panic!("{e}"));
    let e = match s.planner_for(Some(0.0015)) {
        Ok(_) => panic!("a duration of 1.5 periods was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("duration = 0.0015"), "{e}");
    assert!(s.planner_for(Some(0.05)).is_ok());
    // A record that would not fit in memory is refused before it is allocated (1000 s at a
    // 20 µs control period, every period recorded, aborted on a 42 GB allocation).
    let fine = [
        "simulation.step=0.00002",
        "simulation.control_period=0.00002",
        "simulation.record_every=1",
    ]
    .map(|o| FieldOverride::parse(o, "test").unwrap_or_else(|e| panic!("{e}")));
    let fine = Scenario::paper_with(&fine).unwrap_or_else(|e| panic!("{e}"));
    let long = ClosedLoopOptions {
        duration: Some(1000.0),
        ..ClosedLoopOptions::default()
    };
    match closed_loop::run(&fine, &long) {
        Ok(_) => panic!("a 42 GB record was allocated"),
        Err(e) => {
            let e = e.to_string();
            assert!(
                e.contains("the record would hold 50000002 rows")
                    && e.contains("simulation.record_every = 1"),
                "{e}"
            );
        }
    }
    // A run of more RK4 steps than `simulate` takes is refused before it starts (1e-300 s
    // steps validated and then ran 2e296 steps per control period).
    let tiny =
        FieldOverride::parse("simulation.step=1e-300", "test").unwrap_or_else(|e| panic!("{e}"));
    let e = match Scenario::paper_with(&[tiny]) {
        Ok(_) => panic!("a 1e-300 s step was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("simulation.step = 1e-300 is invalid: expected at most 10000 RK4 steps per control period"),
        "{e}"
    );
    let fine_steps = ["simulation.step=0.000004", "simulation.record_every=1000"]
        .map(|o| FieldOverride::parse(o, "test").unwrap_or_else(|e| panic!("{e}")));
    let fine_steps = Scenario::paper_with(&fine_steps).unwrap_or_else(|e| panic!("{e}"));
    match closed_loop::run(&fine_steps, &long) {
        Ok(_) => panic!("5e6 controls of 50 steps ran"),
        Err(e) => {
            let e = e.to_string();
            assert!(e.contains("the run would take 250000000 RK4 steps"), "{e}");
        }
    }
    // The closed loop takes the same rule (it ran 1e30 s forever, 0.0015 s to 0.0016 s).
    for (d, expected) in [
        (0.0015, "a whole number (>= 1) of planner periods"),
        (1e30, "at most 1e6 planner periods"),
    ] {
        let options = ClosedLoopOptions {
            duration: Some(d),
            ..ClosedLoopOptions::default()
        };
        match closed_loop::run(&s, &options) {
            Ok(_) => panic!("the closed loop ran for {d} s"),
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("duration = ") && e.contains(expected), "{e}");
            }
        }
    }
}

#[test]
fn repeated_names_in_a_list_or_one_tip_for_two_fingers() {
    scenario_message(
        &paper_with(
            "residuals = [\"moment\"]",
            "residuals = [\"moment\", \"moment\"]",
        ),
        &["planner.tasks[0].residuals[1]", "each may appear once"],
    );
    scenario_message(
        &paper_with(
            "fingers = [\"finger3\", \"finger4\"]",
            "fingers = [\"finger3\", \"finger3\"]",
        ),
        &["planner.tasks[1].fingers[1]", "each may appear once"],
    );
    scenario_message(
        &paper_with("tip_frame = \"tip2\"", "tip_frame = \"tip1\""),
        &["contacts[1].tip_frame", "contacts[0] touches with it"],
    );
    // A joint twice in one simplified index, and lists that would make a task of nothing
    // (an empty group's w_i stayed 0 below its w_d; all validated).
    let groups = "groups = [[\"j2\", \"j3\", \"j4\", \"j5\"],";
    scenario_message(
        &paper_with(groups, "groups = [[\"j2\", \"j3\", \"j3\", \"j5\"],"),
        &["planner.tasks[2].groups[0][2]", "a joint not listed above"],
    );
    scenario_message(
        &paper_with(groups, "groups = [[],"),
        &[
            "planner.tasks[2].groups[0] = [] is invalid",
            "at least one joint",
        ],
    );
    scenario_message(
        &paper_with(
            "fingers = [\"finger3\", \"finger4\"]\ndesired = [-0.03, 0.0845]\nthresholds = [0.0, 0.0]",
            "fingers = []\ndesired = []\nthresholds = []",
        ),
        &["planner.tasks[1].fingers = [] is invalid", "at least one sliding finger"],
    );
    // (71) on v needs v free (the case study's tips slide along u only), and a coordinate is
    // u or v, not an angle.
    let fingers = "fingers = [\"finger3\", \"finger4\"]";
    scenario_message(
        &paper_with(fingers, &format!("coordinate = \"v\"\n{fingers}")),
        &[
            "planner.tasks[1].fingers[0] = \"finger3\" is invalid",
            "contact variable \"v\" is free",
        ],
    );
    scenario_message(
        &paper_with(fingers, &format!("coordinate = \"theta1\"\n{fingers}")),
        &[
            "planner.tasks[1].coordinate = \"theta1\" is invalid",
            "\"u\" or \"v\"",
        ],
    );
}

#[test]
fn a_name_that_is_not_a_plain_file_name() {
    // `ambidex run` writes into out/<name>/: "../x" wrote outside it.
    for name in ["../x", "/tmp/x", "", ".hidden", "a b"] {
        scenario_message(
            &paper_with("name = \"paper\"", &format!("name = {name:?}")),
            &["name", "a plain file name"],
        );
    }
}

#[test]
fn every_table_is_checked_on_loading() {
    // A bad controller gain used to load, and `run --planner-only` ran with it.
    scenario_message(
        &paper_with("kp = 5e4", "kp = -5e4"),
        &["controller.kp = -50000"],
    );
}

#[test]
fn an_unknown_field_in_a_later_table_of_a_tagged_array() {
    // The error named planner.tasks[0] and its line for a field of planner.tasks[1].
    let text = paper_with("gain = 73.5", "gain = 73.5\nbogus = 1");
    let line = text
        .lines()
        .position(|l| l == "bogus = 1")
        .unwrap_or_else(|| panic!("no bogus line"))
        + 1;
    let msg = scenario_message(&text, &["planner.tasks[1].bogus", "unknown field"]);
    assert!(msg.contains(&format!(":{line}:")), "line {line}: {msg}");
}

#[test]
fn a_scenario_without_a_controller_plans_and_says_how_to() {
    // Only the closed loop needs [controller]: the message says how to plan without one.
    let text = paper_without("[controller]");
    let s =
        Scenario::from_toml(&text, "plan_only.toml", &fixtures()).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.planner_for(Some(0.01)).is_ok());
    let e = match s.controller() {
        Ok(_) => panic!("a controller from no [controller]"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("plan_only.toml: controller = (missing)")
            && e.contains("--planner-only")
            && e.contains("Scenario.plan()"),
        "{e}"
    );
}
