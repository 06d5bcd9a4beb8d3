//! `report.html`: one offline page with the paper's claims (measured, pass/fail), the run's
//! summary, every figure (inline PNG), the animation (inline) and the scenario's settings.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::animation::animation_fragment;
use crate::figures::{Figure, SkippedFigure};
use crate::geometry::SceneFrames;
use crate::html::{base64, escape};
use crate::ReportError;

/// One row of the claims table: a claim of the paper, what the paper shows, what the run
/// measured, and whether the run meets it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimRow {
    /// The claim (e.g. "Fig. 5: the object pose error goes to zero").
    pub claim: String,
    /// What the paper gives.
    pub paper: String,
    /// What the run measured.
    pub measured: String,
    /// Whether the run meets the claim.
    pub pass: bool,
}

/// Everything the report shows.
#[derive(Debug, Clone, Default)]
pub struct ReportInput<'a> {
    /// The scenario's name.
    pub scenario_name: String,
    /// The scenario file's text (shown folded).
    pub settings_toml: String,
    /// The run's `summary.json`.
    pub summary_json: Value,
    /// The figures to show, in order (from [`crate::write_figures`] and
    /// [`crate::write_configurations`]); their PNGs are inlined.
    pub figures: Vec<Figure>,
    /// Figures that were skipped, listed with their missing columns.
    pub skipped: Vec<SkippedFigure>,
    /// The animation's drawings, inlined into the page.
    pub animation: Option<&'a SceneFrames>,
    /// The standalone animation page, linked (relative to the report) when given.
    pub animation_path: Option<PathBuf>,
    /// The claims table, one row per claim.
    pub claims: Vec<ClaimRow>,
}

const CSS: &str = r#"
body { font-family: sans-serif; margin: 20px auto; max-width: 1160px; color: #222; line-height: 1.4; }
h1 { font-size: 24px; } h2 { font-size: 20px; border-bottom: 1px solid #ccc; padding-bottom: 3px; margin-top: 32px; }
h3 { font-size: 17px; margin-bottom: 4px; }
table { border-collapse: collapse; margin: 6px 0; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; font-size: 14px; }
th { background: #f2f2f2; }
td.num { font-family: monospace; }
table.claims td.pass { background: #d8f5d0; color: #185c10; font-weight: bold; }
table.claims td.fail { background: #fbd5d5; color: #8a1010; font-weight: bold; }
.verdict { font-size: 16px; font-weight: bold; }
figure { margin: 10px 0 22px 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 14px; color: #444; max-width: 900px; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 8px; overflow-x: auto; font-size: 12px; }
nav a { margin-right: 12px; }
"#;

/// A number as the summary shows it.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else if v != 0.0 && !(1e-3..1e5).contains(&v.abs()) {
        format!("{v:.4e}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn scalar(v: &Value) -> String {
    match v {
        Value::Null => "—".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => n.as_f64().map(number).unwrap_or_else(|| n.to_string()),
        Value::String(s) => escape(s),
        _ => String::new(),
    }
}

/// A JSON value as HTML: objects as key/value tables, lists of objects as tables with one
/// column per key, large objects folded.
fn json_html(v: &Value, out: &mut String) {
    match v {
        Value::Object(map) => {
            out.push_str("<table class=\"kv\">");
            for (k, v) in map {
                let _ = write!(out, "<tr><th>{}</th><td class=\"num\">", escape(k));
                match v {
                    Value::Object(inner) if inner.len() > 12 => {
                        let _ = write!(out, "<details><summary>{} values</summary>", inner.len());
                        json_html(v, out);
                        out.push_str("</details>");
                    }
                    _ => json_html(v, out),
                }
                out.push_str("</td></tr>");
            }
            out.push_str("</table>");
        }
        Value::Array(items) if !items.is_empty() && items.iter().all(Value::is_object) => {
            let keys: BTreeSet<&String> = items
                .iter()
                .filter_map(Value::as_object)
                .flat_map(|m| m.keys())
                .collect();
            out.push_str("<table><tr>");
            for k in &keys {
                let _ = write!(out, "<th>{}</th>", escape(k));
            }
            out.push_str("</tr>");
            for item in items {
                out.push_str("<tr>");
                for k in &keys {
                    let cell = item.get(k.as_str()).map(scalar).unwrap_or_default();
                    let _ = write!(out, "<td class=\"num\">{cell}</td>");
                }
                out.push_str("</tr>");
            }
            out.push_str("</table>");
        }
        Value::Array(items) if items.is_empty() => out.push_str("(none)"),
        Value::Array(items) => {
            let parts: Vec<String> = items
                .iter()
                .map(|v| {
                    if v.is_object() || v.is_array() {
                        v.to_string()
                    } else {
                        scalar(v)
                    }
                })
                .collect();
            out.push_str(&escape(&parts.join(", ")));
        }
        other => out.push_str(&scalar(other)),
    }
}

/// The path of `target` relative to the folder of `from` when `target` lies under it.
fn relative(target: &Path, from: &Path) -> String {
    let dir = from.parent().unwrap_or(Path::new(""));
    target
        .strip_prefix(dir)
        .unwrap_or(target)
        .display()
        .to_string()
}

/// The report page as HTML; `out_path` is where it will be written (for relative links).
pub fn report_html(input: &ReportInput, out_path: &Path) -> Result<String, ReportError> {
    let mut h = String::with_capacity(1 << 20);
    let name = escape(&input.scenario_name);
    let passed = input.claims.iter().filter(|c| c.pass).count();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>ambidex report: {name}</title><style>{CSS}</style></head><body>\n\
         <h1>ambidex report: {name}</h1>\n\
         <p>Reproduction of the case study of Caccavale et al. (2013), Section IV. \
         This page is self-contained: it loads nothing from the network or from other files.</p>\n\
         <nav><a href=\"#claims\">Claims</a><a href=\"#summary\">Summary</a><a href=\"#figures\">Figures</a>\
         <a href=\"#animation\">Animation</a><a href=\"#settings\">Settings</a></nav>\n"
    );

    // Claims.
    let _ = write!(
        h,
        "<h2 id=\"claims\">The paper's claims</h2>\n<p class=\"verdict\">{passed} of {} claims pass.</p>\n\
         <table class=\"claims\"><tr><th>#</th><th>claim</th><th>paper</th><th>measured</th><th>result</th></tr>\n",
        input.claims.len()
    );
    for (k, c) in input.claims.iter().enumerate() {
        let (class, word) = if c.pass {
            ("pass", "pass")
        } else {
            ("fail", "FAIL")
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"{class}\">{word}</td></tr>",
            k + 1,
            escape(&c.claim),
            escape(&c.paper),
            escape(&c.measured)
        );
    }
    h.push_str("</table>\n");

    // Summary.
    h.push_str("<h2 id=\"summary\">Summary</h2>\n");
    json_html(&input.summary_json, &mut h);

    // Figures, grouped by the paper's figure.
    h.push_str("\n<h2 id=\"figures\">Figures</h2>\n");
    let mut group = String::new();
    for f in &input.figures {
        if f.paper_figure != group {
            group = f.paper_figure.clone();
            let _ = writeln!(h, "<h3>{}</h3>", escape(&group));
        }
        let bytes = std::fs::read(&f.png).map_err(|e| ReportError::io(&f.png, e))?;
        let _ = writeln!(
            h,
            "<figure id=\"{id}\"><img alt=\"{id}\" src=\"data:image/png;base64,{data}\">\
             <figcaption><b>{id}</b> ({svg}): {caption}</figcaption></figure>",
            id = escape(&f.name),
            data = base64(&bytes),
            svg = escape(&relative(&f.svg, out_path)),
            caption = escape(&f.caption),
        );
    }
    if !input.skipped.is_empty() {
        h.push_str(
            "<h3>Skipped figures</h3>\n<table><tr><th>figure</th><th>missing columns</th></tr>\n",
        );
        for s in &input.skipped {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td class=\"num\">{}</td></tr>",
                escape(&s.name),
                escape(&s.missing.join(", "))
            );
        }
        h.push_str("</table>\n");
    }

    // Animation.
    h.push_str("<h2 id=\"animation\">Fig. 10: the whole run</h2>\n");
    if let Some(p) = &input.animation_path {
        let rel = escape(&relative(p, out_path));
        let _ = writeln!(h, "<p>Standalone page: <a href=\"{rel}\">{rel}</a>.</p>");
    }
    match input.animation {
        Some(frames) => h.push_str(&animation_fragment(frames, "report-animation")),
        None => h.push_str("<p>(no animation)</p>"),
    }

    // Settings.
    let _ = write!(
        h,
        "\n<h2 id=\"settings\">Settings</h2>\n<details><summary>Scenario file ({} lines)</summary><pre>{}</pre></details>\n</body></html>\n",
        input.settings_toml.lines().count(),
        escape(&input.settings_toml)
    );
    Ok(h)
}

/// Writes the report page to `out_path`.
pub fn write_report(input: &ReportInput, out_path: &Path) -> Result<(), ReportError> {
    let html = report_html(input, out_path)?;
    if let Some(dir) = out_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    }
    std::fs::write(out_path, html).map_err(|e| ReportError::io(out_path, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(number(4.0), "4");
        assert_eq!(number(0.025000000000000015), "0.025");
        assert_eq!(number(2.96e-17), "2.9600e-17");
        assert_eq!(number(14.62238639837626), "14.622386");
    }

    #[test]
    fn summary_tables_escape_and_fold() {
        let v: Value = serde_json::from_str(
            r#"{"scenario":"<x>","events":[{"task":4,"t":0.025,"kind":"removal"}],"final":{"a":1}}"#,
        )
        .unwrap();
        let mut h = String::new();
        json_html(&v, &mut h);
        assert!(h.contains("&lt;x&gt;") && h.contains("<th>kind</th>") && h.contains("removal"));
    }
}
