//! A [`SavedState`] as bytes: bincode of the struct, the state the controller process's
//! `controller_state.bin` carries after its header (`shared_types::state_file`; the FMU state
//! carries the same `SavedState` inside its blob).
//! Decoding is bounded by the input length and refuses trailing bytes.

use crate::failure::Failure;
use bincode::Options;
use shared_types::saved_state::SavedState;

/// The same options `bincode::serialize` uses (fixed-width integers, little endian), with a
/// size limit for decoding.
fn options(limit: u64) -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
        .with_limit(limit)
        .reject_trailing_bytes()
}

pub fn to_bytes(s: &SavedState) -> Result<Vec<u8>, Failure> {
    bincode::serialize(s).map_err(|e| Failure::State(format!("state could not be encoded: {e}")))
}

pub fn from_bytes(b: &[u8]) -> Result<SavedState, Failure> {
    options(b.len() as u64)
        .deserialize(b)
        .map_err(|e| Failure::State(format!("saved state does not decode: {e}")))
}
