//! Time histories: named columns of samples, written as CSV. Rows are stored flat, reserved
//! up front, so recording during a run does not allocate.

use std::io::{self, Write};

/// A table of samples: one row per recorded instant, one column per named quantity.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimeSeries {
    columns: Vec<String>,
    data: Vec<f64>,
}

impl TimeSeries {
    /// An empty series with these columns, room reserved for `rows` rows.
    pub fn new(columns: Vec<String>, rows: usize) -> Self {
        let n = columns.len();
        Self {
            columns,
            data: Vec::with_capacity(rows * n),
        }
    }

    /// The column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Appends a row (as many values as columns; missing ones are NaN, extra ones ignored).
    pub fn push_row(&mut self, row: &[f64]) {
        let n = self.columns.len();
        for k in 0..n {
            self.data.push(row.get(k).copied().unwrap_or(f64::NAN));
        }
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f64] {
        let n = self.columns.len();
        &self.data[r * n..(r + 1) * n]
    }

    /// The index of a column.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// A column's values.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.index(name)?;
        Some((0..self.len()).map(|r| self.row(r)[k]).collect())
    }

    /// The last value of a column.
    pub fn last(&self, name: &str) -> Option<f64> {
        let k = self.index(name)?;
        (!self.is_empty()).then(|| self.row(self.len() - 1)[k])
    }

    /// Writes the series as CSV: a header of column names, then one line per row. Numbers use
    /// Rust's shortest round-trip formatting (with an exponent for small and large values),
    /// so the same data always give the same bytes and parse back to the same numbers. Flushes
    /// `w` at the end, so a buffered writer's last error is returned too.
    pub fn write_csv<W: Write>(&self, mut w: W) -> io::Result<()> {
        writeln!(w, "{}", self.columns.join(","))?;
        for r in 0..self.len() {
            let row = self.row(r);
            for (k, x) in row.iter().enumerate() {
                if k > 0 {
                    w.write_all(b",")?;
                }
                write!(w, "{x:?}")?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_columns_and_rows() {
        let mut s = TimeSeries::new(vec!["t".into(), "x".into()], 2);
        s.push_row(&[0.0, 1.5]);
        s.push_row(&[0.1, -2.0]);
        let mut out = Vec::new();
        s.write_csv(&mut out).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "t,x\n0.0,1.5\n0.1,-2.0\n");
        assert_eq!(s.column("x").unwrap(), vec![1.5, -2.0]);
        assert_eq!(s.last("t"), Some(0.1));
    }
}
