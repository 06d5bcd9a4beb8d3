//! Reading the files a user names (scenarios, their bases, URDFs): a regular file of bounded
//! size only, so a device that never ends (`/dev/zero`) or a huge file is an error, not a
//! process that fills the memory. And [`number`], for quoting a user's value in a message.

use std::path::Path;

/// The largest input file read (bytes): a URDF of 80,000 links is about 20 MB.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// The text of the file at `path`, or why it cannot be read (the message names no file: the
/// caller's error does).
pub(crate) fn read_text(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file (a folder or a device?)".into());
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(format!(
            "{} bytes, more than the {} MB an input file may have",
            meta.len(),
            MAX_INPUT_BYTES >> 20
        ));
    }
    std::fs::read_to_string(path).map_err(|e| e.to_string())
}

/// A number for a message: plain, or in exponent notation when that is much shorter
/// (1e308 rather than 309 digits, 1e-300 rather than 301).
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e9).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}
