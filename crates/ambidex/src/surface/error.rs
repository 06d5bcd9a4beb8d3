//! Errors raised when a surface is built from bad parameters.

use thiserror::Error;

use crate::input::number;

/// A surface could not be built: a size or option was outside its valid range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SurfaceError {
    /// A scalar parameter was out of range (zero, negative, NaN or infinite size, ...).
    #[error("invalid surface parameter `{parameter}` = {}: expected {expected}", number(*.value))]
    InvalidParameter {
        /// Name of the parameter, e.g. `"radius"` or `"half_extents.x"`.
        parameter: &'static str,
        /// The value that was given.
        value: f64,
        /// What the parameter must be, e.g. `"a positive finite length in metres"`.
        expected: &'static str,
    },
}

/// Expected-value text shared by every size check.
const POSITIVE_LENGTH: &str = "a positive finite length in metres";

/// Checks that `value` is a positive, finite length (metres).
pub(crate) fn positive_length(parameter: &'static str, value: f64) -> Result<f64, SurfaceError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SurfaceError::InvalidParameter {
            parameter,
            value,
            expected: POSITIVE_LENGTH,
        })
    }
}

/// Checks that `value` is finite (an offset in metres).
pub(crate) fn finite(parameter: &'static str, value: f64) -> Result<f64, SurfaceError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SurfaceError::InvalidParameter {
            parameter,
            value,
            expected: "a finite offset in metres",
        })
    }
}

/// Checks that a pole margin (radians) lies in the open interval (0, π/2).
pub(crate) fn pole_margin(value: f64) -> Result<f64, SurfaceError> {
    if value.is_finite() && value > 0.0 && value < std::f64::consts::FRAC_PI_2 {
        Ok(value)
    } else {
        Err(SurfaceError::InvalidParameter {
            parameter: "pole_margin",
            value,
            expected: "an angle in radians strictly between 0 and pi/2",
        })
    }
}
