//! The report and the animation in a real browser: headless Chromium loads them offline, takes
//! screenshots (not blank), logs no script error, and the animation's time fragment (#t=0 vs
//! #t=last) changes the drawing.
//!
//! Skipped (with a note) when /usr/bin/chromium is absent. On Debian:
//! `apt-get update && apt-get install -y --no-install-recommends chromium`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ambidex::scenario::PAPER_SCENARIO;
use ambidex_report::{
    write_animation, write_configurations, write_figures, write_report, ClaimRow, FigureStyle,
    ReportInput, SceneGeometry,
};
use common::*;

const CHROMIUM: &str = "/usr/bin/chromium";

/// What one headless load gave: the screenshot and Chromium's log.
struct Load {
    screenshot: PathBuf,
    log: String,
}

/// Loads `url` in headless Chromium and screenshots it (1200 x 900), within 90 s.
fn load(url: &str, dir: &Path, name: &str) -> Load {
    let profile = dir.join(format!("profile-{name}"));
    let screenshot = dir.join(format!("{name}.png"));
    let log_path = dir.join(format!("{name}.log"));
    let log_file = std::fs::File::create(&log_path).unwrap();
    let mut child = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1200,900",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", screenshot.display()))
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log_file)
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if started.elapsed() > Duration::from_secs(90) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish loading {url} within 90 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let log = std::fs::read_to_string(&log_path).unwrap_or_default();
    assert!(
        screenshot.exists(),
        "no screenshot of {url}; chromium said:\n{log}"
    );
    Load { screenshot, log }
}

/// The page's script errors in a Chromium log.
fn script_errors(log: &str) -> Vec<&str> {
    log.lines()
        .filter(|l| l.contains("Uncaught") || l.contains("ERROR:CONSOLE"))
        .collect()
}

fn file_url(path: &Path, fragment: &str) -> String {
    format!(
        "file://{}{fragment}",
        path.canonicalize().unwrap().display()
    )
}

#[test]
fn report_and_animation_render_in_headless_chromium() {
    if !Path::new(CHROMIUM).exists() {
        println!(
            "note: {CHROMIUM} is absent, browser check skipped \
             (apt-get update && apt-get install -y --no-install-recommends chromium)"
        );
        return;
    }
    let dir = scratch("chromium");
    let scenario = paper();
    let (series, events) = planner_run(&scenario, 0.3);
    let series = with_closed_loop(&series);
    let style = FigureStyle::default();
    let set = write_figures(&series, &events, &dir.join("figures"), &style).unwrap();
    let anim = dir.join("animation.html");
    let frames = write_animation(&SceneGeometry::from_scenario(&scenario), &series, &anim).unwrap();
    let mut figures = set.figures.clone();
    figures.extend(write_configurations(&frames, &dir.join("figures"), &style).unwrap());
    let report = dir.join("report.html");
    let input = ReportInput {
        scenario_name: "paper".into(),
        settings_toml: PAPER_SCENARIO.into(),
        summary_json: serde_json::json!({"scenario": "paper"}),
        figures,
        skipped: set.skipped.clone(),
        animation: Some(&frames),
        animation_path: Some(anim.clone()),
        claims: vec![ClaimRow {
            claim: "Fig. 5: the object pose error goes to zero".into(),
            paper: "→ 0".into(),
            measured: "3e-17 m".into(),
            pass: true,
        }],
    };
    write_report(&input, &report).unwrap();

    // The log scan catches a script error (a control page that throws).
    let broken = dir.join("broken.html");
    std::fs::write(
        &broken,
        "<html><body><p>x</p><script>undefinedFunction();</script></body></html>",
    )
    .unwrap();
    let control = load(&file_url(&broken, ""), &dir, "control");
    assert!(
        !script_errors(&control.log).is_empty(),
        "the log scan missed an uncaught error:\n{}",
        control.log
    );

    // The report: rendered, and its inline animation script ran without error.
    let page = load(&file_url(&report, ""), &dir, "report");
    let colors = distinct_colors(&page.screenshot);
    assert!(
        colors > 50,
        "the report's screenshot looks blank ({colors} colours)"
    );
    assert!(
        script_errors(&page.log).is_empty(),
        "script errors:\n{:?}",
        script_errors(&page.log)
    );
    assert!(
        page.log.contains("ambidex animation ready"),
        "the report's animation script did not run:\n{}",
        page.log
    );

    // The animation at its first and its last instant.
    let first = load(&file_url(&anim, "#t=0"), &dir, "anim-first");
    let last = load(&file_url(&anim, "#t=last"), &dir, "anim-last");
    for l in [&first, &last] {
        assert!(
            script_errors(&l.log).is_empty(),
            "script errors:\n{:?}",
            script_errors(&l.log)
        );
        assert!(
            l.log.contains("ambidex animation ready"),
            "the animation script did not run:\n{}",
            l.log
        );
        let colors = distinct_colors(&l.screenshot);
        assert!(
            colors > 20,
            "{} looks blank ({colors} colours)",
            l.screenshot.display()
        );
    }
    // Compare the scene only (rows 100-580 of the 1200 x 900 window hold the SVG; the
    // slider and the time label above it differ anyway).
    let (w, _, a) = decode_png(&first.screenshot);
    let (_, _, b) = decode_png(&last.screenshot);
    let w = w as usize;
    let differing = (100..580)
        .flat_map(|row| row * w..(row + 1) * w)
        .filter(|&k| a.get(k) != b.get(k))
        .count();
    assert!(
        differing > 200,
        "#t=0 and #t=last draw the same scene ({differing} pixels differ)"
    );
}
