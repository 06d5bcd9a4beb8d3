//! Numerical trouble in a command's result: a number that overflowed f64 (or became NaN) is an
//! error naming the quantity and the inputs it comes from, never a `null` in the JSON.

use std::path::Path;

use crate::cli_error::CliError;

/// The first entry of `values` that is not finite: its index and value.
pub fn first_non_finite<'a>(values: impl IntoIterator<Item = &'a f64>) -> Option<(usize, f64)> {
    values
        .into_iter()
        .copied()
        .enumerate()
        .find(|(_, x)| !x.is_finite())
}

/// Checks that every entry of `quantity` is finite; `entry(k)` names the k-th entry
/// ("joint 'j1'") and `inputs` the inputs the quantity comes from. The error names the URDF
/// `file`, the quantity, the entry and its value, and says why: the inputs are too large for f64.
pub fn require_finite<'a>(
    file: &Path,
    quantity: &str,
    values: impl IntoIterator<Item = &'a f64>,
    entry: impl Fn(usize) -> String,
    inputs: &str,
) -> Result<(), CliError> {
    match first_non_finite(values) {
        None => Ok(()),
        Some((k, x)) => Err(CliError::input(anyhow::anyhow!(
            "{}: the {quantity} is not finite ({} is {x}): {inputs} are too large for f64 \
             arithmetic (the result overflows); give values of physical size",
            file.display(),
            entry(k)
        ))),
    }
}

/// An error of a computation on the URDF `file`, the file named first (once).
pub fn on_urdf(file: &Path, e: impl std::fmt::Display) -> CliError {
    let (file, message) = (file.display().to_string(), e.to_string());
    if message.contains(&file) {
        CliError::input(anyhow::anyhow!(message))
    } else {
        CliError::input(anyhow::anyhow!("{file}: {message}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_first_inf_or_nan() {
        assert_eq!(first_non_finite(&[1.0, 2.0]), None);
        let found = first_non_finite(&[1.0, f64::NAN, f64::INFINITY]);
        assert!(matches!(found, Some((1, x)) if x.is_nan()));
        assert_eq!(
            first_non_finite(&[0.0, f64::NEG_INFINITY]),
            Some((1, f64::NEG_INFINITY))
        );
    }
}
