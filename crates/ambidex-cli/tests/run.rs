//! `ambidex run`: the main job writes its files; `--quiet` prints nothing, and a standard error
//! that is not a terminal gets no progress bar.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::Command;

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("run")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_default_run_writes_data_figures_animation_and_report_without_progress_on_a_pipe() {
    let out = out_dir("default");
    let run = succeeding([OsStr::new("run"), OsStr::new("--out"), out.as_os_str()]);
    // Standard error is a pipe here: no progress bar, nothing at all.
    assert!(
        run.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("closed loop:") && stdout.contains("report:"),
        "{stdout}"
    );
    // The one claim the built-in start does not meet, and where the other start is.
    let unmet: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("  claim not met:"))
        .collect();
    assert!(
        unmet.len() == 1 && unmet[0].contains("Fig. 6(c)"),
        "{unmet:?}"
    );
    assert!(
        stdout.contains("scenarios/paper_collision.toml"),
        "{stdout}"
    );
    for f in [
        "timeseries.csv",
        "summary.json",
        "report.html",
        "animation.html",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for fig in [
        "fig5_position",
        "fig6a_stack",
        "fig7_position",
        "fig8_force_errors",
        "fig9a_torques",
        "fig10b_final",
    ] {
        assert!(
            out.join("figures").join(format!("{fig}.png")).is_file(),
            "{fig}.png missing"
        );
        assert!(
            out.join("figures").join(format!("{fig}.svg")).is_file(),
            "{fig}.svg missing"
        );
    }
    let header = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = header.lines().next().unwrap();
    for c in [
        "t",
        "obj_err_pos_1",
        "cost_collision",
        "eps_m",
        "f_n_4",
        "force_err_1",
        "obj_sim_err_pos",
        "tau_14",
        "q_sim_14",
    ] {
        assert!(header.split(',').any(|h| h == c), "column {c} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["closed_loop"]["contact_breaks"]
        .as_array()
        .unwrap()
        .is_empty());
    assert!(summary["claims"].as_array().unwrap().len() >= 13);
}

#[test]
fn quiet_prints_nothing() {
    let out = out_dir("quiet");
    let run = succeeding([
        OsStr::new("run"),
        OsStr::new("--planner-only"),
        OsStr::new("--quiet"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert!(run.stdout.is_empty() && run.stderr.is_empty());
    assert!(out.join("report.html").is_file());
}

#[test]
fn the_figures_draw_the_scenarios_own_references_w_d_and_the_supervisors_thresholds() {
    let out = out_dir("desired_manipulability");
    let args = [
        "run",
        "--planner-only",
        "--quiet",
        "--duration",
        "0.05",
        "--set",
        "planner.tasks[2].desired=[1.7, 1.25, 1.7, 1.25]",
        "--set",
        "planner.supervisor.remove_threshold=0.003",
        "--out",
    ];
    succeeding(args.iter().map(OsStr::new).chain([out.as_os_str()]));
    let svg = std::fs::read_to_string(out.join("figures/fig6f_manipulability.svg")).unwrap();
    assert!(
        svg.contains("w_d1, w_d3 = 1.70") && svg.contains("w_d2, w_d4 = 1.25"),
        "the dashed references are not the scenario's"
    );
    assert!(!svg.contains("1.80"), "the paper's w_d is drawn");
    let svg = std::fs::read_to_string(out.join("figures/fig6_supervisor.svg")).unwrap();
    assert!(
        svg.contains("= 3e-3") && svg.contains("= 2e-4") && !svg.contains("= 2e-3"),
        "the thresholds drawn are not the scenario's"
    );
}

#[test]
fn the_plots_come_from_the_run_a_changed_scenario_changes_them() {
    let paper = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let text = std::fs::read_to_string(&paper).unwrap();
    // Tip 3 starts 5 mm further right: its sliding history, hence Fig. 6(e), changes.
    let changed = text.replacen("xi = [-0.015, 0.0]", "xi = [-0.02, 0.0]", 1);
    assert_ne!(text, changed);
    let dir = out_dir("changed_scenario");
    std::fs::create_dir_all(&dir).unwrap();
    let variant = dir.join("variant.toml");
    std::fs::write(&variant, changed).unwrap();
    let mut pngs = Vec::new();
    for (name, scenario) in [("a", paper), ("b", variant)] {
        let out = dir.join(name);
        let run = Command::new(env!("CARGO_BIN_EXE_ambidex"))
            .args(["run", "--planner-only", "--quiet"])
            .arg(&scenario)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        pngs.push(std::fs::read(out.join("figures/fig6e_sigma.png")).unwrap());
    }
    assert_ne!(
        pngs[0], pngs[1],
        "the plot did not change with the scenario"
    );
}

#[test]
fn a_bad_scenario_gives_exit_code_2_and_one_paragraph() {
    let dir = out_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\nmotion_space = \"planer\"\n").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_ambidex"))
        .args(["run"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.starts_with("error: ") && err.contains("bad.toml") && !err.trim().contains("\n\n"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
}

/// `ambidex run` twice, and once more with a different number of worker threads, writes a
/// byte-equal `timeseries.csv` (and `summary.json` apart from its wall times); `ambidex
/// robustness` prints the same table with one thread as with four.
#[test]
fn runs_are_bit_for_bit_repeatable_whatever_the_thread_count() {
    let csv_of = |name: &str, threads: &str| {
        let out = out_dir(name);
        let status = Command::new(env!("CARGO_BIN_EXE_ambidex"))
            .args(["run", "--quiet", "--duration", "0.5", "--out"])
            .arg(&out)
            .env("RAYON_NUM_THREADS", threads)
            .status()
            .unwrap();
        assert!(status.success());
        std::fs::read(out.join("timeseries.csv")).unwrap()
    };
    let a = csv_of("repeat_a", "1");
    let b = csv_of("repeat_b", "1");
    let c = csv_of("repeat_c", "2");
    assert!(a.len() > 10_000);
    assert!(a == b, "two runs differ");
    assert!(a == c, "a run with another thread count differs");

    let table = |threads: &str| succeeding(["robustness", "--threads", threads]).stdout;
    let one = table("1");
    assert!(String::from_utf8_lossy(&one).contains("| nominal |"));
    assert!(
        one == table("4"),
        "the robustness table depends on the thread count"
    );
}

/// The README's robustness table is what `ambidex robustness` prints, row for row (so a change
/// that moves a figure has to update the README).
#[test]
fn the_readme_robustness_table_is_the_commands_output() {
    let out = succeeding(["robustness", "--threads", "2"]);
    let table = |text: &str| -> Vec<String> {
        text.lines()
            .skip_while(|l| !l.starts_with("| fault | size |"))
            .take_while(|l| l.starts_with('|'))
            .map(str::to_string)
            .collect()
    };
    let printed = table(&String::from_utf8_lossy(&out.stdout));
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    assert!(printed.len() > 10, "{printed:?}");
    assert_eq!(
        table(&readme),
        printed,
        "README.md's robustness table is stale"
    );
}

/// `ambidex ARGS`, which must exit 0 (its standard error shown if not).
fn succeeding<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_ambidex"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

// ---------------------------------------------------------------------------------------------
// ambidex sweep: the runs of `ambidex run` over a grid of field overrides.

#[test]
fn a_sweep_point_that_sets_a_field_to_its_value_is_the_plain_run_byte_for_byte() {
    // The override rewrites the TOML (comments gone, tables reordered): the scenario must not
    // change with it.
    let (sweep, plain) = (out_dir("sweep_same"), out_dir("sweep_same_plain"));
    succeeding([
        OsStr::new("sweep"),
        OsStr::new("--planner-only"),
        OsStr::new("--set"),
        OsStr::new("planner.period=0.001"),
        OsStr::new("--out"),
        sweep.as_os_str(),
    ]);
    succeeding([
        OsStr::new("run"),
        OsStr::new("--planner-only"),
        OsStr::new("--quiet"),
        OsStr::new("--out"),
        plain.as_os_str(),
    ]);
    let read = |p: PathBuf| std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(
        read(sweep.join("run_0/timeseries.csv")) == read(plain.join("timeseries.csv")),
        "the swept plan differs from the plain one"
    );
    assert!(sweep.join("sweep.md").is_file() && sweep.join("run_0/report.html").is_file());
    // The rows as JSON: the overrides as written and the run's own claims.
    let json = |p: PathBuf| -> serde_json::Value {
        serde_json::from_slice(&read(p)).unwrap_or_else(|e| panic!("{e}"))
    };
    let rows = json(sweep.join("sweep.json"));
    assert_eq!(
        rows[0]["set"],
        serde_json::json!({"planner.period": "0.001"})
    );
    assert_eq!(
        rows[0]["claims"],
        json(sweep.join("run_0/summary.json"))["claims"]
    );
    assert_eq!(rows.as_array().map(Vec::len), Some(1));
}

#[test]
fn a_sweep_runs_every_combination_in_grid_order_whatever_the_thread_count() {
    let table = |threads: &str| {
        let out = succeeding([
            "sweep",
            "--duration",
            "0.05",
            "--set",
            "controller.kp=2e4,5e4",
            "--set",
            "contacts[2].pad.stiffness=800,1000",
            "--threads",
            threads,
        ]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        // The rows without their wall-time cell.
        text.lines()
            .skip(2)
            .filter(|l| l.starts_with('|'))
            .map(|l| l.rsplitn(3, '|').nth(2).unwrap_or("").to_string())
            .collect::<Vec<_>>()
    };
    let rows = table("2");
    assert_eq!(rows.len(), 4, "{rows:#?}");
    for (row, (kp, k)) in rows.iter().zip([
        ("2e4", "800"),
        ("2e4", "1000"),
        ("5e4", "800"),
        ("5e4", "1000"),
    ]) {
        assert!(row.contains(&format!(" {kp} | {k} |")), "{row}");
        assert!(row.contains(" mm, ") && row.contains(" N m "), "{row}");
    }
    // The stiffer controller tracks differently: its results (the cells after run, kp and k)
    // are not the softer one's.
    let results = |row: &str| row.split('|').skip(4).collect::<Vec<_>>().join("|");
    assert_ne!(results(&rows[0]), results(&rows[2]), "{rows:#?}");
    // ... and so does the pad stiffness of the second axis.
    assert_ne!(results(&rows[0]), results(&rows[1]), "{rows:#?}");
    assert_eq!(rows, table("1"));
}

#[test]
fn a_bad_sweep_names_the_field_and_the_fix() {
    for (set, parts) in [
        (
            "controller.kq=1",
            &["with controller.kq = 1", "did you mean `kp`"][..],
        ),
        (
            "contacts[2].pad.stiffness=-5",
            &["contacts[2].pad.stiffness = -5 is invalid", "> 0"][..],
        ),
        (
            "contacts[9].pad.stiffness=5",
            &["an index below 4", "4 [[contacts]]"][..],
        ),
        ("planer.period=1", &["no table planer"][..]),
        ("controller.kp=1,,2", &["an empty value"][..]),
        ("controller.kp", &["PATH=VALUE"][..]),
        ("controller.kp=fast", &["one TOML value"][..]),
        (
            "planner.supervisor.transition_profile=\"smooth\"",
            &["transition_profile = \"smooth\" is invalid"][..],
        ),
        ("simulation.step=-1", &["simulation.step = -1"][..]),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_ambidex"))
            .args(["sweep", "--planner-only", "--set", set])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(out.stdout.is_empty(), "{set}: ran anyway");
        for p in parts {
            assert!(err.contains(p), "{set}: {p:?} missing from {err}");
        }
    }
}

#[test]
fn run_set_overrides_a_field_and_names_a_bad_one() {
    // --set planner.duration=0.1: 101 samples of the 1 ms planner, and the run is the sweep's
    // point with the same override.
    let (run, sweep) = (out_dir("run_set"), out_dir("run_set_sweep"));
    succeeding([
        OsStr::new("run"),
        OsStr::new("--planner-only"),
        OsStr::new("--quiet"),
        OsStr::new("--set"),
        OsStr::new("planner.duration=0.1"),
        OsStr::new("--out"),
        run.as_os_str(),
    ]);
    succeeding([
        OsStr::new("sweep"),
        OsStr::new("--planner-only"),
        OsStr::new("--set"),
        OsStr::new("planner.duration=0.1"),
        OsStr::new("--out"),
        sweep.as_os_str(),
    ]);
    let read = |p: PathBuf| std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let csv = read(run.join("timeseries.csv"));
    assert_eq!(csv.iter().filter(|b| **b == b'\n').count(), 1 + 101);
    assert!(csv == read(sweep.join("run_0/timeseries.csv")));
    for (set, parts) in [
        ("controller.kq=1", &["controller.kq", "kp"][..]),
        ("planner.duration", &["PATH=VALUE"][..]),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_ambidex"))
            .args(["run", "--planner-only", "--quiet", "--set", set])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "--set {set}");
        let err = String::from_utf8_lossy(&out.stderr);
        for p in parts {
            assert!(err.contains(p), "{p:?} missing from: {err}");
        }
    }
}

/// `ambidex ARGS`, which must exit 2 without running (nothing on standard output) and name
/// every part on standard error.
fn refused(args: &[&str], parts: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_ambidex"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}: ran anyway");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    for p in parts {
        assert!(err.contains(p), "{args:?}: {p:?} missing from {err}");
    }
}

#[test]
fn threads_must_be_between_1_and_256() {
    let plan = [
        "--planner-only",
        "--duration",
        "0.002",
        "--set",
        "planner.object_gain=400",
    ];
    for n in ["0", "257"] {
        let args = [&["sweep"][..], &plan, &["--threads", n]].concat();
        refused(&args, &[&format!("--threads {n}"), "1 to 256"]);
    }
    // Checked before the scenario (a bad one here), so before any run.
    refused(
        &[
            "robustness",
            "--threads",
            "100000",
            "--set",
            "controller.kp=0",
        ],
        &["--threads 100000", "1 to 256"],
    );
}

/// The planner alone for 2 ms: a run that would start is over at once.
const SHORT_PLAN: [&str; 3] = ["--planner-only", "--duration", "0.002"];

#[test]
fn a_field_set_twice_is_refused_not_half_dropped() {
    let sweep = |extra: &[&str], parts: &[&str]| {
        refused(&[&["sweep"][..], &SHORT_PLAN, extra].concat(), parts);
    };
    // One field, two axes (also written differently, or as the table holding it).
    sweep(
        &["--set", "controller.kp=1e4", "--set", "controller.kp=2e4"],
        &["controller.kp is given twice", "--set controller.kp=V1,V2"],
    );
    sweep(
        &[
            "--set",
            "contacts[2].pad.stiffness=800",
            "--set",
            "contacts[02].pad.stiffness=900",
        ],
        &["contacts[2].pad.stiffness is given twice"],
    );
    sweep(
        &[
            "--set",
            "contacts[2].pad={ stiffness = 800.0, damping = 1.0 }",
            "--set",
            "contacts[2].pad.stiffness=900",
        ],
        &["both set contacts[2].pad.stiffness"],
    );
    // The holder is the path of fewer steps, however its index is written.
    sweep(
        &[
            "--set",
            "contacts[0000002].pad={ stiffness = 800.0, damping = 1.0 }",
            "--set",
            "contacts[2].pad.stiffness=900",
        ],
        &["both set contacts[2].pad.stiffness (contacts[0000002].pad holds it)"],
    );
    // run's --set: the same rule.
    let out = out_dir("set_twice_run");
    refused(
        &[
            &["run", "--quiet", "--out", out.to_str().unwrap()][..],
            &SHORT_PLAN,
            &["--set", "controller.kd=10", "--set", "controller.kd=20"],
        ]
        .concat(),
        &["controller.kd is given twice"],
    );
    // Distinct fields still run.
    succeeding(
        [
            &["sweep"][..],
            &SHORT_PLAN,
            &[
                "--set",
                "planner.object_gain=400",
                "--set",
                "planner.supervisor.transition_rate=20",
            ],
        ]
        .concat(),
    );
}

#[test]
fn a_grid_too_large_to_hold_is_refused() {
    // Three axes of 1000 values: 1e9 scenarios built up front aborted on memory.
    let values = (0..1000)
        .map(|k| format!("{}", 400 + k))
        .collect::<Vec<_>>()
        .join(",");
    let axis = |field: &str| format!("{field}={values}");
    let (a, b, c) = (
        axis("planner.object_gain"),
        axis("planner.supervisor.transition_rate"),
        axis("planner.constraint_gain"),
    );
    refused(
        &[
            &["sweep"][..],
            &SHORT_PLAN,
            &["--set", &a, "--set", &b, "--set", &c],
        ]
        .concat(),
        &["the grid has 1000000000 points, more than 10000"],
    );
}

#[test]
fn a_field_no_plan_reads_is_refused_for_a_plan() {
    // Every kp gave the same plan: the sweep's rows differed only in the column that said so.
    for set in [
        "controller.kp=1e4,2e4",
        "contacts[2].pad.damping=5",
        "gravity=[0.0, 0.0, -1.0]",
        "object.mass=0.1",
    ] {
        let path = set.split_once('=').unwrap().0;
        let said = format!("--set {set} does not change a --planner-only run");
        let field = format!("never reads {path}");
        refused(
            &[&["sweep"][..], &SHORT_PLAN, &["--set", set]].concat(),
            &[&said, &field],
        );
    }
    // Refused after the first point loads and before the others do: a large grid is refused
    // at once, not after every point's scenario is built. Here the second point could not
    // load (kp < 0); that error would come first if every point loaded before the check.
    refused(
        &[
            &["sweep"][..],
            &SHORT_PLAN,
            &["--set", "controller.kp=1e4,-5"],
        ]
        .concat(),
        &["--set controller.kp=1e4,-5 does not change a --planner-only run"],
    );
    let out = out_dir("plan_ignores_run");
    refused(
        &[
            &["run", "--quiet", "--out", out.to_str().unwrap()][..],
            &SHORT_PLAN,
            &["--set", "simulation.step=1e-4"],
        ]
        .concat(),
        &["never reads simulation.step", "drop --planner-only"],
    );
    // A table holding read fields is read (the pad's stiffness sets Δl_d = f_d / k).
    succeeding(
        [
            &["sweep"][..],
            &SHORT_PLAN,
            &["--set", "contacts[2].pad.stiffness=800,900"],
        ]
        .concat(),
    );
}

#[test]
fn duration_beside_a_set_planner_duration_is_refused() {
    refused(
        &[
            &["sweep"][..],
            &SHORT_PLAN,
            &["--set", "planner.duration=0.002,0.003"],
        ]
        .concat(),
        &["--duration 0.002 conflicts with --set planner.duration=0.002,0.003"],
    );
    let out = out_dir("duration_twice_run");
    refused(
        &[
            &["run", "--quiet", "--out", out.to_str().unwrap()][..],
            &SHORT_PLAN,
            &["--set", "planner.duration=0.003"],
        ]
        .concat(),
        &["--duration 0.002 conflicts with --set planner.duration=0.003"],
    );
}

#[test]
fn object_feedback_is_refused_without_the_simulation() {
    for command in ["run", "sweep"] {
        let out = Command::new(env!("CARGO_BIN_EXE_ambidex"))
            .args([command, "--object-feedback", "--set", "controller.kp=1e4"])
            .arg("--out")
            .arg(out_dir(&format!("feedback_{command}")))
            .args(SHORT_PLAN)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command}: {err}");
        assert!(out.stdout.is_empty(), "{command}: ran anyway");
        assert!(
            err.contains("'--planner-only' cannot be used with '--object-feedback'")
                || err.contains("'--object-feedback' cannot be used with '--planner-only'"),
            "{command}: {err}"
        );
    }
}
