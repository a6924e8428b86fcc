//! The canonical encoding of an [`OrganismConfig`]: what a configure
//! transfer carries and what the native backend is configured through, so
//! the serial and native backends cannot drift apart.
//!
//! Layout: postcard of `(CONFIG_FORMAT, schema, couplings, params,
//! ablations, seed)`, each part with its own serde derive, in that order.
//!
//! What it must not know: whether the configuration makes sense. Decoding
//! checks the encoding only; [`crate::organism::Organism::configure`]
//! validates the body and couplings.
//!
//! Invariants: decoding never panics on any bytes; `decode(encode(c)) == c`;
//! an encoding is at most [`super::sizes::config_max_len`] bytes.

use super::WireError;
use crate::organism::OrganismConfig;
use postcard::take_from_bytes;

/// Format tag of the configuration encoding this build writes and reads
/// (3: `taxis_keep` and `taxis_return_tau_ticks` in the parameters).
pub const CONFIG_FORMAT: u8 = 3;

/// Writes the canonical encoding of `config` into `out`; returns its length.
pub fn encode_config<const S: usize, const A: usize>(
    config: &OrganismConfig<S, A>,
    out: &mut [u8],
) -> Result<usize, WireError> {
    let parts = (
        CONFIG_FORMAT,
        &config.schema,
        &config.couplings,
        &config.params,
        &config.ablations,
        config.seed,
    );
    postcard::to_slice(&parts, out)
        .map(|b| b.len())
        .map_err(|_| WireError::BufferTooSmall)
}

/// Decodes a canonical encoding into `dest`, part by part, so no more than
/// one part (the body schema, at most) is ever on the stack at once.
///
/// On error `dest` may hold some parts of the new configuration and some of
/// the old: it is a well-formed value, but not one to configure with.
pub fn decode_config_into<const S: usize, const A: usize>(
    bytes: &[u8],
    dest: &mut OrganismConfig<S, A>,
) -> Result<(), WireError> {
    let bad = |_| WireError::Postcard;
    let (format, rest): (u8, _) = take_from_bytes(bytes).map_err(bad)?;
    if format != CONFIG_FORMAT {
        return Err(WireError::UnsupportedConfigFormat(format));
    }
    let rest = take_into(rest, &mut dest.schema)?;
    let rest = take_into(rest, &mut dest.couplings)?;
    let rest = take_into(rest, &mut dest.params)?;
    let rest = take_into(rest, &mut dest.ablations)?;
    let rest = take_into(rest, &mut dest.seed)?;
    if rest.is_empty() {
        Ok(())
    } else {
        Err(WireError::TrailingBytes)
    }
}

/// Decodes a canonical encoding into a new configuration. Returns a value
/// of a few KiB; on a small stack prefer [`decode_config_into`].
pub fn decode_config<const S: usize, const A: usize>(
    bytes: &[u8],
) -> Result<OrganismConfig<S, A>, WireError> {
    let mut config = OrganismConfig::empty();
    decode_config_into(bytes, &mut config)?;
    Ok(config)
}

fn take_into<'b, T: serde::de::DeserializeOwned>(
    bytes: &'b [u8],
    dest: &mut T,
) -> Result<&'b [u8], WireError> {
    let (value, rest) = take_from_bytes(bytes).map_err(|_| WireError::Postcard)?;
    *dest = value;
    Ok(rest)
}
