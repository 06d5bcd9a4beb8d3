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
