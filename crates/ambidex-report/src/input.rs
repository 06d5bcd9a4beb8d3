//! Reading a run folder back: `timeseries.csv` into a [`TimeSeries`] and the stack events of
//! `summary.json`.

use std::path::Path;

use ambidex::planner::StackEvent;
use ambidex::record::TimeSeries;
use serde_json::Value;

use crate::ReportError;

/// Parses the CSV that [`TimeSeries::write_csv`] writes: a header of column names, then one
/// line of numbers per row (`NaN` and `inf` accepted). `file` names the source in errors.
pub fn parse_timeseries_csv(text: &str, file: &str) -> Result<TimeSeries, ReportError> {
    let csv_error = |line: usize, message: String| ReportError::Csv {
        file: file.to_string(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate();
    let (_, header) = lines
        .next()
        .ok_or_else(|| csv_error(1, "the file is empty, expected a header line".into()))?;
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    if columns.iter().any(String::is_empty) {
        return Err(csv_error(1, "the header has an empty column name".into()));
    }
    let n = columns.len();
    let rows = text.len() / (n * 8).max(1);
    let mut series = TimeSeries::new(columns, rows);
    let mut row = Vec::with_capacity(n);
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        row.clear();
        for (c, cell) in line.split(',').enumerate() {
            let value: f64 = cell.trim().parse().map_err(|_| {
                csv_error(
                    k + 1,
                    format!("column {} holds `{cell}`, expected a number", c + 1),
                )
            })?;
            row.push(value);
        }
        if row.len() != n {
            return Err(csv_error(
                k + 1,
                format!(
                    "expected {n} values (as many as header names), got {}",
                    row.len()
                ),
            ));
        }
        series.push_row(&row);
    }
    Ok(series)
}

/// Reads a `timeseries.csv`.
pub fn read_timeseries_csv(path: &Path) -> Result<TimeSeries, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
    parse_timeseries_csv(&text, &path.display().to_string())
}

/// The planner's stack changes listed in a `summary.json` (`"events": [{"task", "t", "kind":
/// "removal" | "insertion"}]`); a summary without `events` has none.
pub fn stack_events_from_summary(
    summary: &Value,
    file: &str,
) -> Result<Vec<StackEvent>, ReportError> {
    let bad = |message: String| ReportError::Summary {
        file: file.to_string(),
        message,
    };
    let Some(events) = summary.get("events") else {
        return Ok(Vec::new());
    };
    let events = events
        .as_array()
        .ok_or_else(|| bad("`events` is not a list".into()))?;
    events
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let task = e
                .get("task")
                .and_then(Value::as_u64)
                .ok_or_else(|| bad(format!("events[{k}].task is not a task number")))?;
            let t = e
                .get("t")
                .and_then(Value::as_f64)
                .ok_or_else(|| bad(format!("events[{k}].t is not a time")))?;
            let removed = match e.get("kind").and_then(Value::as_str) {
                Some("removal") => true,
                Some("insertion") => false,
                other => {
                    return Err(bad(format!(
                        "events[{k}].kind is {other:?}, expected \"removal\" or \"insertion\""
                    )))
                }
            };
            Ok(StackEvent {
                task: task as usize,
                t,
                removed,
            })
        })
        .collect()
}

/// Reads a `summary.json`: its parsed value and its stack events.
pub fn read_summary(path: &Path) -> Result<(Value, Vec<StackEvent>), ReportError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
    let value: Value = serde_json::from_str(&text).map_err(|e| ReportError::Summary {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let events = stack_events_from_summary(&value, &file)?;
    Ok((value, events))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_through_the_library_writer() {
        let mut s = TimeSeries::new(vec!["t".into(), "x".into()], 3);
        s.push_row(&[0.0, 1.5e-17]);
        s.push_row(&[0.001, f64::NAN]);
        let mut text = Vec::new();
        s.write_csv(&mut text).unwrap();
        let back = parse_timeseries_csv(std::str::from_utf8(&text).unwrap(), "<text>").unwrap();
        assert_eq!(back.columns(), s.columns());
        assert_eq!(back.row(0), s.row(0));
        assert!(back.row(1)[1].is_nan());
    }

    #[test]
    fn csv_errors_name_the_line() {
        let e = parse_timeseries_csv("t,x\n0,1\n0.1,abc\n", "run.csv").unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = parse_timeseries_csv("t,x\n0,1,2\n", "run.csv").unwrap_err();
        assert!(e.to_string().contains("expected 2 values"), "{e}");
    }

    #[test]
    fn summary_events_are_read() {
        let v: Value = serde_json::from_str(
            r#"{"events":[{"kind":"removal","t":0.025,"task":4},{"kind":"insertion","t":0.08,"task":4}]}"#,
        )
        .unwrap();
        let e = stack_events_from_summary(&v, "s.json").unwrap();
        assert_eq!(e.len(), 2);
        assert!(e[0].removed && !e[1].removed && e[1].task == 4);
        let bad: Value =
            serde_json::from_str(r#"{"events":[{"kind":"gone","t":0,"task":2}]}"#).unwrap();
        assert!(stack_events_from_summary(&bad, "s.json").is_err());
    }
}
