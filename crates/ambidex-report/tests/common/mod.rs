//! Shared fixtures: a short planner run of the paper's case study, closed-loop columns added
//! to it, scratch folders and PNG inspection.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use ambidex::planner::{plan, StackEvent};
use ambidex::record::TimeSeries;
use ambidex::scenario::Scenario;

/// A scratch folder for one test, removed when the test passes (kept for a look when it fails).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("test files kept in {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("ambidex-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// The built-in case study.
pub fn paper() -> Scenario {
    Scenario::paper().unwrap()
}

/// The planner's run of the case study over its first `duration` seconds (the stack changes
/// happen before 0.1 s), recorded at every planner step (1 kHz).
pub fn planner_run(scenario: &Scenario, duration: f64) -> (TimeSeries, Vec<StackEvent>) {
    let mut planner = scenario.planner().unwrap();
    planner.duration = duration;
    let rec = plan(
        &scenario.model,
        &scenario.grasp,
        &planner,
        &scenario.initial_state,
        1,
    )
    .unwrap();
    (rec.series, rec.events)
}

/// `series` with the closed-loop columns of `ambidex run` added (synthetic values of the right
/// size: forces settling to the paper's |f_d|, a small object offset, servo-sized torques, the
/// simulated joints close to the planned ones).
pub fn with_closed_loop(series: &TimeSeries) -> TimeSeries {
    let desired = [2.0, 2.0, 0.2, 0.2];
    let mut columns: Vec<String> = series.columns().to_vec();
    for i in 1..=4 {
        columns.push(format!("f_n_{i}"));
    }
    for i in 1..=4 {
        columns.push(format!("force_err_{i}"));
    }
    for name in [
        "obj_sim_x",
        "obj_sim_y",
        "obj_sim_err_pos",
        "obj_sim_err_ori",
    ] {
        columns.push(name.into());
    }
    for j in 1..=14 {
        columns.push(format!("tau_{j}"));
    }
    for j in 1..=14 {
        columns.push(format!("q_sim_{j}"));
    }
    let t_col = series.index("t").unwrap();
    let q_cols: Vec<usize> = (1..=14)
        .map(|j| series.index(&format!("q_{j}")).unwrap())
        .collect();
    let mut out = TimeSeries::new(columns, series.len());
    for r in 0..series.len() {
        let mut row = series.row(r).to_vec();
        let t = row[t_col];
        let settle = 1.0 - (-t / 0.05).exp();
        let f: Vec<f64> = desired
            .iter()
            .enumerate()
            .map(|(i, d)| d * settle * (1.0 + 0.02 * (i as f64 + 20.0 * t).sin()))
            .collect();
        row.extend(&f);
        row.extend(desired.iter().zip(&f).map(|(d, f)| d - f));
        let offset = 4e-4 * settle;
        row.extend([offset, 0.1, offset, 2e-3 * settle]);
        row.extend((1..=14).map(|j| 0.3 * (j as f64 * 0.7 + 3.0 * t).sin()));
        row.extend(
            q_cols
                .iter()
                .map(|&c| series.row(r)[c] + 1e-3 * (5.0 * t).sin()),
        );
        out.push_row(&row);
    }
    out
}

/// A copy of `series` with `column` changed by `f(t, value)`.
pub fn with_column_changed(
    series: &TimeSeries,
    column: &str,
    f: impl Fn(f64, f64) -> f64,
) -> TimeSeries {
    let k = series.index(column).unwrap();
    let t = series.index("t").unwrap();
    let mut out = TimeSeries::new(series.columns().to_vec(), series.len());
    for r in 0..series.len() {
        let mut row = series.row(r).to_vec();
        row[k] = f(row[t], row[k]);
        out.push_row(&row);
    }
    out
}

/// Decodes a PNG into (width, height, RGBA pixels).
pub fn decode_png(path: &Path) -> (u32, u32, Vec<[u8; 4]>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..info.buffer_size()];
    let pixels = match info.color_type {
        png::ColorType::Rgba => bytes.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
        png::ColorType::Rgb => bytes.chunks(3).map(|c| [c[0], c[1], c[2], 255]).collect(),
        png::ColorType::GrayscaleAlpha => {
            bytes.chunks(2).map(|c| [c[0], c[0], c[0], c[1]]).collect()
        }
        png::ColorType::Grayscale => bytes.iter().map(|&g| [g, g, g, 255]).collect(),
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    (info.width, info.height, pixels)
}

/// The number of distinct colours of a PNG.
pub fn distinct_colors(path: &Path) -> usize {
    let (_, _, pixels) = decode_png(path);
    pixels.into_iter().collect::<HashSet<_>>().len()
}
