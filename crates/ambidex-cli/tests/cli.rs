//! The built `ambidex` binary on bad input: exit code 2, a one-paragraph error on standard
//! error that names the place (file, option, field or element), and never a panic. Plus the
//! command-line contract's shapes on good input (`--q -0.5,1.2` and `--q=-0.5,1.2`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_ambidex");

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../ambidex/tests/fixtures")
        .join(name)
}

fn paper_toml() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml")
}

fn run(args: &[&str]) -> Output {
    match Command::new(BIN).args(args).output() {
        Ok(out) => out,
        Err(e) => panic!("cannot run {BIN}: {e}"),
    }
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Runs `args`, checks exit code 2, no panic, nothing on stdout and a one-paragraph
/// `error: ...` naming every `part`; returns the message.
fn bad_input(args: &[&str], parts: &[&str]) -> String {
    let out = run(args);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "args {args:?}, stderr: {err}");
    assert!(!err.contains("panicked"), "a panic: {err}");
    assert!(out.stdout.is_empty(), "stdout: {}", text(&out.stdout));
    let msg = err.trim();
    assert!(msg.starts_with("error: "), "{msg}");
    assert!(!msg.contains("\n\n"), "more than one paragraph: {msg}");
    for p in parts {
        assert!(msg.contains(p), "{p:?} missing from: {msg}");
    }
    msg.to_string()
}

/// Runs `args`, checks success, returns stdout parsed as JSON.
fn json_output(args: &[&str]) -> Value {
    let out = run(args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    match serde_json::from_slice(&out.stdout) {
        Ok(v) => v,
        Err(e) => panic!("not JSON ({e}): {}", text(&out.stdout)),
    }
}

/// A scenario file: paper.toml with the first `old` replaced by `new`, in a per-test folder.
fn paper_variant(test: &str, old: &str, new: &str) -> PathBuf {
    let paper = std::fs::read_to_string(paper_toml()).unwrap_or_else(|e| panic!("{e}"));
    assert!(paper.contains(old), "paper.toml has no {old:?}");
    write_file(
        test,
        "scenario.toml",
        paper.replacen(old, new, 1).as_bytes(),
    )
}

fn write_file(test: &str, name: &str, bytes: &[u8]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli")
        .join(test);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("{e}"));
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap_or_else(|| panic!("non-UTF-8 path {p:?}"))
}

// ---------------------------------------------------------------------------------------------
// fk: good input, the contract's shape.

fn check_fk_shape(doc: &Value, frames: &[&str]) {
    assert_eq!(doc["joints"], serde_json::json!(["j1", "j2"]));
    let Some(map) = doc["frames"].as_object() else {
        panic!("no frames object: {doc}");
    };
    assert_eq!(map.len(), frames.len(), "{doc}");
    for name in frames {
        let f = &map[*name];
        assert_eq!(f["position"].as_array().map(Vec::len), Some(3), "{f}");
        let rows = f["rotation"].as_array().map(|r| {
            r.iter()
                .map(|x| x.as_array().map(Vec::len))
                .collect::<Vec<_>>()
        });
        assert_eq!(rows, Some(vec![Some(3); 3]), "{f}");
        let rows = f["jacobian"].as_array().map(|r| {
            r.iter()
                .map(|x| x.as_array().map(Vec::len))
                .collect::<Vec<_>>()
        });
        assert_eq!(rows, Some(vec![Some(2); 6]), "{f}");
    }
}

#[test]
fn fk_negative_q_as_separate_and_joined_value() {
    let urdf = fixture("two_link.urdf");
    let separate = json_output(&[
        "fk",
        "--urdf",
        s(&urdf),
        "--q",
        "-0.5,1.2",
        "--frame",
        "tip",
    ]);
    let joined = json_output(&["fk", "--urdf", s(&urdf), "--q=-0.5,1.2", "--frame", "tip"]);
    check_fk_shape(&separate, &["tip"]);
    assert_eq!(separate, joined);
    // 2R arm, 0.1 m links: tip at l (cos q1 + cos(q1 + q2), sin q1 + sin(q1 + q2)).
    let p = &separate["frames"]["tip"]["position"];
    let x = 0.1 * ((-0.5f64).cos() + 0.7f64.cos());
    let y = 0.1 * ((-0.5f64).sin() + 0.7f64.sin());
    assert!((p[0].as_f64().unwrap_or(f64::NAN) - x).abs() < 1e-12, "{p}");
    assert!((p[1].as_f64().unwrap_or(f64::NAN) - y).abs() < 1e-12, "{p}");
}

#[test]
fn fk_every_frame_by_default() {
    let doc = json_output(&["fk", "--urdf", s(&fixture("two_link.urdf")), "--q", "0,0"]);
    check_fk_shape(&doc, &["base", "l1", "l2", "tip"]);
}

// ---------------------------------------------------------------------------------------------
// fk: bad values.

#[test]
fn fk_wrong_q_length() {
    let urdf = fixture("two_link.urdf");
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", "0.1"],
        &["--q has 1 values", "2 movable joints", "j1, j2"],
    );
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", "0.1,0.2,0.3"],
        &["--q has 3 values"],
    );
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", ""],
        &["--q has 0 values"],
    );
}

#[test]
fn fk_unknown_frame() {
    let urdf = fixture("two_link.urdf");
    bad_input(
        &[
            "fk",
            "--urdf",
            s(&urdf),
            "--q",
            "0,0",
            "--frame",
            "tip",
            "--frame",
            "nope",
        ],
        &["frame named 'nope'", "base, l1, l2, tip"],
    );
}

#[test]
fn fk_non_numeric_q() {
    let urdf = fixture("two_link.urdf");
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", "0.1,abc"],
        &["--q", "entry 2", "'abc'", "not a number"],
    );
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q=0.1,,0.2"],
        &["--q", "entry 2"],
    );
}

#[test]
fn fk_non_finite_q() {
    let urdf = fixture("two_link.urdf");
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", "nan,0"],
        &["--q", "entry 1", "not finite"],
    );
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q=0,-inf"],
        &["--q", "entry 2", "not finite"],
    );
}

#[test]
fn fk_missing_option_is_a_usage_error() {
    let out = run(&["fk", "--urdf", s(&fixture("two_link.urdf"))]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--q") && !err.contains("panicked"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// fk: bad URDF files.

#[test]
fn fk_missing_urdf_file() {
    let urdf = fixture("no_such.urdf");
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", "0"],
        &["no_such.urdf", "cannot read URDF"],
    );
}

#[test]
fn fk_empty_and_garbage_urdf() {
    bad_input(
        &["fk", "--urdf", s(&fixture("empty.urdf")), "--q", "0"],
        &["empty.urdf", "cannot read URDF"],
    );
    bad_input(
        &["fk", "--urdf", s(&fixture("garbage.bin")), "--q", "0"],
        &["garbage.bin", "cannot read URDF"],
    );
}

#[test]
fn fk_urdf_with_a_cycle() {
    bad_input(
        &["fk", "--urdf", s(&fixture("cycle.urdf")), "--q", "0,0"],
        &["cycle.urdf", "cycle"],
    );
}

#[test]
fn fk_unsupported_joint_types() {
    for kind in ["floating", "planar", "spherical"] {
        let urdf = fixture(&format!("{kind}.urdf"));
        bad_input(
            &["fk", "--urdf", s(&urdf), "--q", "0,0"],
            &[
                &format!("{kind}.urdf"),
                "joint 'j2'",
                &format!("type '{kind}'"),
            ],
        );
    }
}

#[test]
fn fk_urdf_with_nan_origin() {
    let good = std::fs::read_to_string(fixture("two_link.urdf")).unwrap_or_else(|e| panic!("{e}"));
    let bad = good.replacen("<origin xyz=\"0 0 0\"", "<origin xyz=\"0 0 nan\"", 1);
    let urdf = write_file("fk_urdf_with_nan_origin", "robot.urdf", bad.as_bytes());
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", "0,0"],
        &["robot.urdf", "joint 'j1'", "<origin xyz=\"0 0 NaN\">"],
    );
}

#[test]
fn fk_urdf_with_negative_mass() {
    let good = std::fs::read_to_string(fixture("two_link.urdf")).unwrap_or_else(|e| panic!("{e}"));
    let bad = good.replacen("<mass value=\"0.1\"/>", "<mass value=\"-1\"/>", 1);
    let urdf = write_file("fk_urdf_with_negative_mass", "robot.urdf", bad.as_bytes());
    bad_input(
        &["fk", "--urdf", s(&urdf), "--q", "0,0"],
        &["robot.urdf", "link 'l1'", "<inertial><mass value=\"-1\">"],
    );
}

// ---------------------------------------------------------------------------------------------
// dynamics (the same URDF loading and value parsing).

#[test]
fn dynamics_good_input_shape() {
    let urdf = fixture("two_link.urdf");
    let doc = json_output(&[
        "dynamics",
        "--urdf",
        s(&urdf),
        "--q",
        "-0.5,1.2",
        "--v=-0.1,0.2",
        "--gravity",
        "0,-9.81,0",
    ]);
    assert_eq!(doc["joints"], serde_json::json!(["j1", "j2"]));
    let m = doc["mass_matrix"].as_array().map(|r| {
        r.iter()
            .map(|x| x.as_array().map(Vec::len))
            .collect::<Vec<_>>()
    });
    assert_eq!(m, Some(vec![Some(2); 2]), "{doc}");
    assert_eq!(doc["bias"].as_array().map(Vec::len), Some(2), "{doc}");
    assert_eq!(doc["gravity"].as_array().map(Vec::len), Some(2), "{doc}");
}

#[test]
fn dynamics_wrong_v_length_and_bad_gravity() {
    let urdf = fixture("two_link.urdf");
    bad_input(
        &["dynamics", "--urdf", s(&urdf), "--q", "0,0", "--v", "0"],
        &["--v has 1 values"],
    );
    bad_input(
        &[
            "dynamics",
            "--urdf",
            s(&urdf),
            "--q",
            "0,0",
            "--v",
            "0,0",
            "--gravity",
            "0,-9.81",
        ],
        &["--gravity has 2 values"],
    );
    bad_input(
        &["dynamics", "--urdf", s(&urdf), "--q", "0,0", "--v", "0,x"],
        &["--v", "'x'"],
    );
    bad_input(
        &[
            "dynamics",
            "--urdf",
            s(&urdf),
            "--q",
            "0,0",
            "--v",
            "0,0",
            "--gravity=0,0,inf",
        ],
        &["--gravity", "not finite"],
    );
}

/// A JSON array of numbers as a Vec (panics, naming the key, otherwise).
fn numbers(doc: &Value, key: &str) -> Vec<f64> {
    match doc[key].as_array() {
        Some(a) => a
            .iter()
            .map(|x| {
                x.as_f64()
                    .unwrap_or_else(|| panic!("{key}: {x} is not a number"))
            })
            .collect(),
        None => panic!("no array {key:?} in {doc}"),
    }
}

/// The rows of a JSON matrix.
fn matrix(doc: &Value, key: &str) -> Vec<Vec<f64>> {
    match doc[key].as_array() {
        Some(rows) => rows
            .iter()
            .map(|r| match r.as_array() {
                Some(row) => row.iter().filter_map(Value::as_f64).collect(),
                None => panic!("{key}: a row is not an array: {doc}"),
            })
            .collect(),
        None => panic!("no matrix {key:?} in {doc}"),
    }
}

/// mixed_joints.urdf with its `<joint>` elements in reverse order, written for `test`: children
/// come before their parents in the file, so the file order (the user's) is not the model's
/// (parents first): c_lift, y_roll, a_side, b_tilt, m_spin, z_slide.
fn reversed_mixed_joints(test: &str) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tools/crosscheck/fixtures/mixed_joints.urdf"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let (head, rest) = text.split_at(text.find("<joint").unwrap_or(0));
    let (joints, others): (Vec<&str>, Vec<&str>) = rest
        .split_inclusive("</joint>")
        .partition(|part| part.contains("<joint"));
    let reversed: String = joints
        .iter()
        .rev()
        .map(|j| format!("{}\n", j.trim()))
        .collect();
    write_file(
        test,
        "reversed.urdf",
        format!("{head}{reversed}{}", others.concat()).as_bytes(),
    )
}

#[test]
fn dynamics_inverse_dynamics_and_armature() {
    // mixed_joints.urdf with its <joint> elements in reverse order: children come before
    // their parents in the file, so the file order (the user's) is not the model's (parents
    // first) and a mapping mistake permutes the per-joint values below.
    let urdf = reversed_mixed_joints("dynamics_armature");
    let names = json_output(&["fk", "--urdf", s(&urdf), "--q=0,0,0,0,0,0"])["joints"].clone();
    assert_eq!(
        names,
        serde_json::json!(["c_lift", "y_roll", "a_side", "b_tilt", "m_spin", "z_slide"])
    );
    let base = [
        "dynamics",
        "--urdf",
        s(&urdf),
        "--q=0.3,-0.7,0.2,0.05,1.1,-0.4",
        "--v=0.4,-1.1,0.3,0.2,-0.6,0.9",
    ];
    let a = [1.5, -2.0, 0.7, -0.3, 2.2, 1.1];
    let armature = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06];
    let a_arg = "--a=1.5,-2.0,0.7,-0.3,2.2,1.1";
    let with = |extra: &[&str]| json_output(&[&base[..], extra].concat());
    let plain = with(&[a_arg]);
    let armed = with(&[a_arg, "--armature=0.01,0.02,0.03,0.04,0.05,0.06"]);
    assert!(with(&[]).get("tau").is_none(), "tau without --a");
    let (m0, tau0) = (matrix(&plain, "mass_matrix"), numbers(&plain, "tau"));
    for doc in [&plain, &armed] {
        let (m, bias, tau) = (
            matrix(doc, "mass_matrix"),
            numbers(doc, "bias"),
            numbers(doc, "tau"),
        );
        for i in 0..6 {
            // τ = M a + b.
            let ma: f64 = (0..6).map(|k| m[i][k] * a[k]).sum();
            assert!((tau[i] - ma - bias[i]).abs() < 1e-12, "{doc}");
        }
        assert_eq!(bias, numbers(&plain, "bias"), "armature changed the bias");
    }
    // Joint k's armature (file order) on M's k-th diagonal entry and in τ_k only.
    let (m1, tau1) = (matrix(&armed, "mass_matrix"), numbers(&armed, "tau"));
    for i in 0..6 {
        for k in 0..6 {
            let expected = if i == k { armature[i] } else { 0.0 };
            assert!(
                (m1[i][k] - m0[i][k] - expected).abs() < 1e-15,
                "M[{i}][{k}]"
            );
        }
        assert!(
            (tau1[i] - tau0[i] - armature[i] * a[i]).abs() < 1e-12,
            "tau[{i}]"
        );
    }
    bad_input(
        &[&base[..], &["--armature=0.1,-0.2,0,0,0,0"]].concat(),
        &["--armature", "joint 'y_roll'", "armature = -0.2", ">= 0"],
    );
    bad_input(
        &[&base[..], &["--armature", "-0.1,0,0,0,0,0"]].concat(),
        &["--armature", "joint 'c_lift'", ">= 0"],
    );
    bad_input(
        &[&base[..], &["--armature=0.1"]].concat(),
        &["--armature has 1 values", "6 movable joints"],
    );
    bad_input(&[&base[..], &["--a=1,2,3"]].concat(), &["--a has 3 values"]);

    // --tau: the forward dynamics inverts the inverse dynamics, joint by joint in file order
    // (τ from --a fed back gives a), with and without armature.
    for (doc, arm) in [
        (&plain, None),
        (&armed, Some("--armature=0.01,0.02,0.03,0.04,0.05,0.06")),
    ] {
        let tau = numbers(doc, "tau");
        let tau_arg = format!(
            "--tau={}",
            tau.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(",")
        );
        let mut extra = vec![tau_arg.as_str()];
        extra.extend(arm);
        let back = numbers(&with(&extra), "acceleration");
        for k in 0..6 {
            assert!(
                (back[k] - a[k]).abs() < 1e-9,
                "acceleration[{k}]: {} vs {}",
                back[k],
                a[k]
            );
        }
    }
    assert!(
        plain.get("acceleration").is_none(),
        "acceleration without --tau"
    );
    bad_input(
        &[&base[..], &["--tau=1,2"]].concat(),
        &["--tau has 2 values"],
    );
}

#[test]
fn simulate_integrates_the_robot_alone() {
    // The reversed file (file order ≠ model order), every limited joint inside its limits.
    let urdf = reversed_mixed_joints("simulate");
    let q0 = "--q=0.05,-0.7,0.3,0.2,1.1,0.05";
    let v0 = [0.1, -0.8, 0.5, 0.3, -0.6, 0.2];
    let v_arg = "--v=0.1,-0.8,0.5,0.3,-0.6,0.2";
    let sim = |extra: &[&str]| {
        let base = [
            "simulate",
            "--urdf",
            s(&urdf),
            q0,
            "--step=0.0001",
            "--no-end-stops",
        ];
        json_output(&[&base[..], extra].concat())
    };
    // Without gravity or efforts the kinetic energy ½ vᵀ M(q) v is conserved (to RK4's error)
    // while the robot moves: M from `ambidex dynamics` at the first and the last state, the
    // states in file order. A permuted q or v would change it.
    let free = sim(&[v_arg, "--gravity=0,0,0", "--duration=0.05", "--every=100"]);
    let (qs, vs) = (matrix(&free, "q"), matrix(&free, "v"));
    assert_eq!(numbers(&free, "t").len(), 6);
    assert_eq!(vs[0], v0);
    let energy = |q: &[f64], v: &[f64]| {
        let list = |x: &[f64]| x.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
        let (q_arg, v_arg) = (format!("--q={}", list(q)), format!("--v={}", list(v)));
        let m = matrix(
            &json_output(&["dynamics", "--urdf", s(&urdf), &q_arg, &v_arg]),
            "mass_matrix",
        );
        0.5 * (0..6)
            .map(|i| (0..6).map(|k| v[i] * m[i][k] * v[k]).sum::<f64>())
            .sum::<f64>()
    };
    let (e0, e1) = (energy(&qs[0], &vs[0]), energy(&qs[5], &vs[5]));
    assert!((e1 - e0).abs() < 1e-9 * e0, "{e0} → {e1}");
    assert!(
        qs[5].iter().zip(&qs[0]).any(|(a, b)| (a - b).abs() > 1e-3),
        "it moved"
    );
    // At rest under gravity it falls; without gravity it stays where it is.
    let rest = sim(&[
        "--v=0,0,0,0,0,0",
        "--gravity=0,0,0",
        "--duration=0.01",
        "--every=50",
    ]);
    assert!(matrix(&rest, "v").iter().flatten().all(|x| *x == 0.0));
    let falling = sim(&["--v=0,0,0,0,0,0", "--duration=0.01", "--every=50"]);
    assert!(matrix(&falling, "v")[2].iter().any(|x| *x != 0.0));
    let bad = |extra: &[&str], parts: &[&str]| {
        let base = ["simulate", "--urdf", s(&urdf), q0, v_arg];
        bad_input(&[&base[..], extra].concat(), parts);
    };
    bad(&["--duration=1", "--every=0"], &["--every 0", "at least 1"]);
    bad(&["--duration=-1"], &["--duration -1", "> 0"]);
    bad(
        &["--duration=1e-300", "--step=3e-301"],
        &["--duration 1e-300 is not a whole number of --step 3e-301"],
    );
    bad(&["--duration=1", "--step=0"], &["--step 0", "> 0"]);
    bad(
        &["--duration=0.0101", "--step=0.001"],
        &["not a whole number of --step"],
    );
    bad(&["--duration=1e6"], &["5e9 steps", "at most 1e8"]);
    bad(
        &["--duration=10", "--step=1e-6"],
        &["at most 1000000", "record less often"],
    );
    bad_input(
        &[
            "simulate",
            "--urdf",
            s(&urdf),
            q0,
            "--v=0,0",
            "--duration=1",
        ],
        &["--v has 2 values", "6 movable joints"],
    );
}

#[test]
fn dynamics_bad_urdf() {
    bad_input(
        &[
            "dynamics",
            "--urdf",
            s(&fixture("cycle.urdf")),
            "--q",
            "0,0",
            "--v",
            "0,0",
        ],
        &["cycle.urdf", "cycle"],
    );
}

// ---------------------------------------------------------------------------------------------
// classify.

#[test]
fn classify_the_paper_as_json() {
    let doc = json_output(&["classify", s(&paper_toml()), "--json"]);
    for key in [
        "scenario",
        "redundant",
        "indeterminate",
        "indeterminate_dim",
        "indeterminate_motions",
        "fingers",
    ] {
        assert!(doc.get(key).is_some(), "no {key}: {doc}");
    }
    assert_eq!(doc["fingers"].as_array().map(Vec::len), Some(4));
}

#[test]
fn an_indeterminate_grasp_is_classified_but_not_run() {
    // Every tip free to slide along its face: the box can slide between them with the joints
    // locked (one object motion).
    let paper = std::fs::read_to_string(paper_toml()).unwrap_or_else(|e| panic!("{e}"));
    let sliding = paper.replace(r#"free = ["theta2"]"#, r#"free = ["u", "theta2"]"#);
    let path = write_file("indeterminate", "sliding.toml", sliding.as_bytes());
    let doc = json_output(&["classify", s(&path), "--json"]);
    assert_eq!(doc["indeterminate"], serde_json::json!(true), "{doc}");
    assert_eq!(doc["indeterminate_dim"], serde_json::json!(1), "{doc}");
    let out = path.with_file_name("out");
    let parts = [
        "sliding.toml",
        "indeterminate: 1 object motion(s)",
        "lock contact variables",
    ];
    bad_input(
        &["run", "--planner-only", s(&path), "--out", s(&out)],
        &parts,
    );
    // Every command that plans refuses it before it starts.
    bad_input(&["run", s(&path), "--out", s(&out)], &parts);
    bad_input(&["check-gains", s(&path)], &parts);
    bad_input(&["robustness", s(&path)], &parts);
    bad_input(
        &["sweep", s(&path), "--set", "planner.period=0.001"],
        &parts,
    );
}

#[test]
fn classify_check_gains_and_robustness_take_set_as_run_does() {
    // Every tip sliding, set on the command line instead of in a file: the same
    // classification as the edited file above, and the same refusal to plan.
    let mut args = vec!["classify", "--json"];
    let sets: Vec<String> = (0..4)
        .map(|i| format!(r#"contacts[{i}].free=["u", "theta2"]"#))
        .collect();
    for set in &sets {
        args.extend(["--set", set.as_str()]);
    }
    let doc = json_output(&args);
    assert_eq!(doc["indeterminate"], serde_json::json!(true), "{doc}");
    assert_eq!(doc["indeterminate_dim"], serde_json::json!(1), "{doc}");
    let mut gains = vec!["check-gains"];
    let mut robust = vec!["robustness"];
    for set in &sets {
        gains.extend(["--set", set.as_str()]);
        robust.extend(["--set", set.as_str()]);
    }
    bad_input(&gains, &["indeterminate: 1 object motion(s)"]);
    bad_input(&robust, &["indeterminate: 1 object motion(s)"]);
    // A misspelled field is named, with the valid one.
    bad_input(
        &["check-gains", "--set", "controller.kq=1"],
        &["controller.kq", "did you mean `kp`"],
    );
    bad_input(
        &["classify", "--set", "contacts[0].fre=[]"],
        &["contacts[0].fre", "did you mean `free`"],
    );
}

#[test]
fn set_changes_what_the_commands_see() {
    // check-gains: --set controller.kp is --kp (Φ given, so no closed-loop run).
    let json_of = |args: &[&str]| {
        let out = run(args);
        assert_eq!(out.status.code(), Some(1), "stderr: {}", text(&out.stderr));
        serde_json::from_slice::<Value>(&out.stdout).unwrap_or_else(|e| panic!("{e}"))
    };
    let by_set = json_of(&[
        "check-gains",
        "--json",
        "--phi",
        "1e-3",
        "--set",
        "controller.kp=2e5",
    ]);
    let by_flag = json_of(&["check-gains", "--json", "--phi", "1e-3", "--kp", "2e5"]);
    assert_eq!(by_set, by_flag);
    assert_eq!(by_set["fingers"][0]["gains"]["kp"], serde_json::json!(2e5));
    // scenario show prints the overridden field.
    let out = run(&["scenario", "show", "--set", "controller.kd=30"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("kd = 30.0"),
        "{}",
        text(&out.stdout)
    );
    // scenario validate checks the closed loop's period nesting.
    bad_input(
        &[
            "scenario",
            "validate",
            s(&paper_toml()),
            "--set",
            "planner.period=0.00125",
        ],
        &[
            "planner.period = 0.00125 is invalid",
            "whole multiple (>= 1) of simulation.control_period = 0.0002 s",
        ],
    );
}

#[test]
fn classify_missing_empty_and_garbage_files() {
    bad_input(
        &["classify", s(&fixture("no_such.toml"))],
        &["no_such.toml", "cannot read the scenario"],
    );
    let empty = write_file("classify_empty", "empty.toml", b"");
    bad_input(&["classify", s(&empty)], &["empty.toml:1:1", "empty"]);
    bad_input(
        &["classify", s(&fixture("garbage.bin")), "--json"],
        &["garbage.bin", "UTF-8"],
    );
}

#[test]
fn classify_syntax_error_with_line_and_hint() {
    let path = paper_variant("classify_syntax", "stiffness = 1000.0", "stifness = 1000.0");
    // The line of the first pad in the scenario, wherever the file puts it.
    let paper = std::fs::read_to_string(&path).unwrap();
    let line = paper.lines().position(|l| l.contains("stifness")).unwrap() + 1;
    let place = format!("scenario.toml:{line}:");
    bad_input(
        &["classify", s(&path)],
        &[
            &place,
            "contacts[0].pad.stifness",
            "did you mean `stiffness`?",
        ],
    );
    let path = paper_variant("classify_syntax2", "\nmass = 0.03\n", "\nmass = [0.03]\n");
    bad_input(
        &["classify", s(&path)],
        &["scenario.toml:", "object.mass", "invalid type"],
    );
}

#[test]
fn classify_out_of_range_value() {
    let path = paper_variant("classify_range", "stiffness = 1000.0", "stiffness = -1.0");
    bad_input(
        &["classify", s(&path), "--json"],
        &["scenario.toml", "contacts[0].pad.stiffness = -1", "> 0"],
    );
}

#[test]
fn classify_wrong_q_length() {
    let path = paper_variant("classify_q", "q = [1.2003, ", "q = [");
    bad_input(&["classify", s(&path)], &["initial.q", "14 entries"]);
}

#[test]
fn classify_unknown_frame_and_duplicate_finger() {
    let path = paper_variant(
        "classify_frame",
        "tip_frame = \"tip3\"",
        "tip_frame = \"tip33\"",
    );
    bad_input(
        &["classify", s(&path)],
        &["contacts[2].tip_frame = \"tip33\""],
    );
    let path = paper_variant(
        "classify_finger",
        "finger = \"finger4\"",
        "finger = \"finger3\"",
    );
    bad_input(
        &["classify", s(&path)],
        &["contacts[3].finger = \"finger3\""],
    );
}

#[test]
fn classify_urdf_error_said_once() {
    let path = fixture("urdf_scenario/cycle_urdf.toml");
    let msg = bad_input(
        &["classify", s(&path)],
        &["cycle_urdf.toml", "robot:", "cycle.urdf", "cycle"],
    );
    assert_eq!(msg.matches("no root link").count(), 1, "{msg}");
}

#[test]
fn classify_duplicate_key() {
    let path = paper_variant(
        "classify_duplicate_key",
        "name = \"j3\"",
        "name = \"j3\"\nname = \"j33\"",
    );
    bad_input(
        &["classify", s(&path)],
        &["scenario.toml:", "duplicate key"],
    );
}

#[test]
fn classify_urdf_that_does_not_exist() {
    let path = fixture("urdf_scenario/missing_urdf.toml");
    bad_input(
        &["classify", s(&path)],
        &["robot.urdf = \"no_such_robot.urdf\"", "not found"],
    );
}

#[test]
fn unknown_command_is_a_usage_error() {
    let out = run(&["frobnicate"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("frobnicate") && !err.contains("panicked"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// Numerical trouble: a result that overflows f64 is an error naming the quantity, never a null.

/// two_link.urdf with every `old` replaced by `new`, written for `test`.
fn two_link_variant(test: &str, old: &str, new: &str) -> PathBuf {
    let text = std::fs::read_to_string(fixture("two_link.urdf")).unwrap();
    assert!(text.contains(old), "two_link.urdf has no {old:?}");
    write_file(test, "robot.urdf", text.replace(old, new).as_bytes())
}

#[test]
fn dynamics_fk_and_simulate_refuse_results_that_overflow() {
    let urdf = fixture("two_link.urdf");
    let dynamics = |extra: &[&str], parts: &[&str]| {
        let base = ["dynamics", "--urdf", s(&urdf), "--q", "0.1,0.2"];
        bad_input(&[&base[..], extra].concat(), parts)
    };
    let why = "too large for f64";
    dynamics(
        &["--v", "1e300,1e300"],
        &[
            "two_link.urdf",
            "bias",
            "not finite",
            "joint 'j1'",
            "--v",
            why,
        ],
    );
    dynamics(
        &["--v", "0,0", "--a", "1e308,1e308"],
        &[
            "two_link.urdf",
            "inverse dynamics",
            "not finite",
            "--a",
            why,
        ],
    );
    dynamics(
        &["--v", "0,0", "--tau", "1e308,1e308"],
        &[
            "two_link.urdf",
            "forward dynamics",
            "not finite",
            "--tau",
            why,
        ],
    );
    dynamics(
        &["--v", "0,0", "--armature", "1e308,1e308", "--a", "10,10"],
        &["inverse dynamics", "--armature", why],
    );
    // Gravity: a 6-joint robot whose bias overflows.
    let mixed = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tools/crosscheck/fixtures/mixed_joints.urdf");
    bad_input(
        &[
            "dynamics",
            "--urdf",
            s(&mixed),
            "--q=0,0,0,0,0,0",
            "--v=0,0,0,0,0,0",
            "--gravity=0,0,-1e308",
        ],
        &["mixed_joints.urdf", "bias", "not finite", "--gravity", why],
    );
    // A URDF whose joint origins overflow: the mass matrix in dynamics and simulate (not a
    // "pivot NaN"), the frame positions in fk.
    let far = two_link_variant("overflow", "xyz=\"0.1 0 0\"", "xyz=\"1e200 0 0\"");
    let msg = bad_input(
        &[
            "dynamics",
            "--urdf",
            s(&far),
            "--q",
            "0.1,0.2",
            "--v",
            "0,0",
        ],
        &[
            "overflow/robot.urdf",
            "mass matrix M(q) is not finite",
            "origins",
            why,
        ],
    );
    assert!(!msg.contains("pivot"), "{msg}");
    bad_input(
        &[
            "simulate",
            "--urdf",
            s(&far),
            "--q",
            "0.1,0.2",
            "--v",
            "0,0",
            "--duration",
            "0.001",
        ],
        &["overflow/robot.urdf", "mass matrix M(q) is not finite", why],
    );
    let huge = two_link_variant("fk_overflow", "xyz=\"0.1 0 0\"", "xyz=\"1.7e308 0 0\"");
    bad_input(
        &["fk", "--urdf", s(&huge), "--q", "0,0"],
        &[
            "fk_overflow/robot.urdf",
            "position of frame 'tip'",
            "not finite",
            "--q",
            why,
        ],
    );
    // Good input still prints plain numbers.
    let doc = json_output(&["dynamics", "--urdf", s(&urdf), "--q", "0.1,0.2", "--v=1,1"]);
    assert!(!doc.to_string().contains("null"), "{doc}");
}

#[test]
fn a_mass_matrix_that_is_not_positive_definite_names_the_urdf() {
    // l2 without mass or inertia: joint j2 moves nothing.
    let text = std::fs::read_to_string(fixture("two_link.urdf")).unwrap();
    let at = text.find("<link name=\"l2\">").unwrap();
    let (head, tail) = text.split_at(at);
    let tail = tail.replacen(
        "<mass value=\"0.1\"/><inertia ixx=\"1e-5\" ixy=\"0\" ixz=\"0\" iyy=\"1e-4\" iyz=\"0\" izz=\"1e-4\"/>",
        "<mass value=\"0\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>",
        1,
    );
    let urdf = write_file(
        "zero_mass",
        "robot.urdf",
        format!("{head}{tail}").as_bytes(),
    );
    let state = ["--urdf", s(&urdf), "--q", "0.1,0.2", "--v", "0,0"];
    let parts = [
        "zero_mass/robot.urdf",
        "not positive definite",
        "joint 'j2'",
    ];
    bad_input(
        &[&["dynamics"][..], &state, &["--tau", "0,0"]].concat(),
        &parts,
    );
    bad_input(
        &[&["simulate"][..], &state, &["--duration", "0.001"]].concat(),
        &parts,
    );
}

// ---------------------------------------------------------------------------------------------
// check-gains: the options follow the scenario's rules, and the JSON has no null margins.

#[test]
fn check_gains_options_follow_the_scenario_fields_rules() {
    let gains = |extra: &[&str], parts: &[&str]| {
        bad_input(
            &[&["check-gains", "--phi", "1e-3"][..], extra].concat(),
            parts,
        )
    };
    gains(&["--kd", "0"], &["--kd 0", "> 0", "controller.kd"]);
    gains(&["--kp", "0"], &["--kp 0", "> 0", "controller.kp"]);
    gains(&["--kp=-2"], &["--kp -2", "> 0"]);
    gains(&["--kd", "nan"], &["--kd NaN", "finite"]);
    // A value quoted back is short: 1e-200, not 201 digits.
    gains(&["--kp=-1e-200"], &["--kp -1e-200 is invalid"]);
    gains(
        &["--ki=-1"],
        &["--ki -1", ">= 0", "controller.integral_gain"],
    );
    gains(&["--every", "0"], &["--every 0", "at least 1"]);
    // Numbers that overflow are numerical trouble, named.
    gains(
        &["--kd", "1e305", "--rho", "1e6"],
        &[
            "numerical trouble",
            "finger1",
            "condition_56",
            "left side is inf",
        ],
    );
}

#[test]
fn check_gains_text_writes_extreme_numbers_in_exponent_form() {
    // k_I = 1e200 puts (56)'s right side at 1e203: its margin is a 200-digit percentage in
    // plain notation, and k_I itself 201 digits. K_P = 1e100 makes the sampled loop's spectral
    // radius finite and huge (4.1e94).
    let report = |gain: &str, value: &str| {
        let out = run(&["check-gains", gain, value, "--every", "100"]);
        let stdout = text(&out.stdout);
        assert!(stdout.lines().all(|l| l.len() < 400), "{stdout}");
        stdout
    };
    let stdout = report("--ki", "1e200");
    assert!(
        stdout.contains("k_I = 1e200") && stdout.contains("margin -2.00e200%"),
        "{stdout}"
    );
    let stdout = report("--kp", "1e100");
    let radius = stdout
        .split("worst spectral radius ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(radius.contains("e9"), "{radius}: {stdout}");
}

#[test]
fn check_gains_sampled_loop_finishes_where_qr_iteration_stalls() {
    // K_P = 1 N/m: nalgebra's unbounded QR iteration never converged on one of these
    // sampled-loop matrices and check-gains hung; the bounded Schur form falls back to
    // Gelfand's formula.
    let out = run(&["check-gains", "--kp", "1"]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}{}", text(&out.stderr));
    assert!(
        stdout.contains("worst spectral radius") && stdout.contains("(stable;"),
        "{stdout}"
    );
}

#[test]
fn check_gains_json_has_no_null_margins() {
    // k_I = 0: (56)'s right side is infinite (P's corner ρ k_I / k must be positive), so the
    // condition cannot hold: "inf" and "-inf", not null. Likewise an extreme ρ.
    for extra in [&["--ki", "0"][..], &["--rho", "1e300"], &["--every", "7"]] {
        let args = [&["check-gains", "--json", "--phi", "1e-3"][..], extra].concat();
        let out = run(&args);
        assert_eq!(out.status.code(), Some(1), "stderr: {}", text(&out.stderr));
        let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
        let fingers = doc["fingers"].as_array().unwrap();
        assert_eq!(fingers.len(), 4, "{doc}");
        for f in fingers {
            for key in ["condition_56", "condition_65"] {
                let c = &f[key];
                for side in ["lhs", "rhs", "margin"] {
                    assert!(!c[side].is_null(), "{args:?}: {key}.{side} is null: {doc}");
                }
                if c["rhs"] == "inf" {
                    assert_eq!(c["margin"], "-inf", "{doc}");
                }
            }
            assert!(f["rho"].is_number(), "{doc}");
        }
        if extra[0] == "--ki" {
            assert_eq!(fingers[0]["condition_56"]["rhs"], "inf", "{doc}");
        }
    }
}

#[test]
fn a_closed_or_full_standard_output_ends_the_command_without_a_panic() {
    // `ambidex simulate ... | head -c 10` panicked with "failed printing to stdout".
    let urdf = reversed_mixed_joints("closed_stdout");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ambidex"))
        .args([
            "simulate",
            "--urdf",
            s(&urdf),
            "--q=0,0,0,0,0,0",
            "--v=0,0,0,0,0,0",
        ])
        .args(["--duration=1", "--every=1", "--step=0.0001"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away at once: the 10,000 states (about 1 MB) meet the closed pipe, or
    // fill it and then meet it.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(err.is_empty(), "{err}");
    if Path::new("/dev/full").exists() {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_ambidex"))
            .args(["scenario", "show"])
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("cannot write to standard output"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn check_gains_refuses_a_gain_given_twice() {
    // --kp 20000 beside --set controller.kp=3e4 checked 20000 and dropped the --set.
    for (option, set) in [
        (["--kp", "20000"], "controller.kp=3e4"),
        (["--kd", "10"], "controller={ kp = 5e4, kd = 12.0 }"),
        (["--ki", "5"], "controller.integral_gain=4"),
    ] {
        bad_input(
            &[&["check-gains"][..], &option, &["--set", set]].concat(),
            &[
                &format!(
                    "--{} {} conflicts with --set {set}",
                    &option[0][2..],
                    option[1]
                ),
                "give the gain one way only",
            ],
        );
    }
}
