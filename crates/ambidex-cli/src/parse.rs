//! Parsing of command-line values the way users type them.

use anyhow::{anyhow, Result};

/// Parses a comma-separated list of numbers, e.g. `-0.5,1.2,3e-2`. `what` names the option in
/// the error message.
pub fn numbers(what: &str, text: &str) -> Result<Vec<f64>> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    text.split(',')
        .enumerate()
        .map(|(k, s)| {
            let s = s.trim();
            let x: f64 = s.parse().map_err(|_| {
                anyhow!("--{what}: entry {} is '{s}', which is not a number; write numbers separated by commas, e.g. --{what}=0.1,-0.5", k + 1)
            })?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(anyhow!("--{what}: entry {} is '{s}', which is not finite", k + 1))
            }
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn parses_negative_and_exponent_numbers() {
        assert_eq!(
            numbers("q", "-0.5,1.2, 3e-2").unwrap(),
            vec![-0.5, 1.2, 0.03]
        );
        assert!(numbers("q", "1,x").is_err());
        assert!(numbers("q", "1,inf").is_err());
        assert!(numbers("q", "").unwrap().is_empty());
    }
}
