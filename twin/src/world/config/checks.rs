//! The checks every section's `validate` is made of: each names the key at
//! fault and why.

use crate::world::error::ConfigError;

/// `Ok` when `ok`, else the error naming `key` and `reason`.
pub(super) fn check(ok: bool, key: &'static str, reason: &'static str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid { key, reason })
    }
}

/// `key` must be finite and above zero.
pub(super) fn positive(v: f32, key: &'static str) -> Result<(), ConfigError> {
    check(
        v.is_finite() && v > 0.0,
        key,
        "must be a finite number above zero",
    )
}

/// `key` must be finite and zero or more.
pub(super) fn non_negative(v: f32, key: &'static str) -> Result<(), ConfigError> {
    check(
        v.is_finite() && v >= 0.0,
        key,
        "must be a finite number, zero or more",
    )
}
