//! # fuzz-cases — the bodies of the project's fuzz targets
//!
//! One function per target, each taking the fuzzer's bytes and panicking only when an
//! invariant of the project breaks (a panic of the code under test, an error without a cause,
//! an accepted input that misbehaves). The same functions run
//!
//! * under libFuzzer: `tests/fuzz/fuzz_targets/<target>.rs` (nightly, `cargo +nightly fuzz`,
//!   see `tests/fuzz/run.sh`), and
//! * on stable: `tests/corpus_replay.rs` replays every committed corpus and regression input.
//!
//! Targets: [`scenario_text`] (scenario parsing and validation, then a few closed-loop
//! periods), [`state_blob`] (FMU state decoding and restoring into every model), [`fmi_calls`]
//! (FMI 2.0 / 3.0 call sequences through the exported C ABI).

pub mod bytes;
pub mod capi;
pub mod fmi_calls;
pub mod scenario_text;
pub mod state_blob;

pub use fmi_calls::fmi_calls;
pub use scenario_text::scenario_text;
pub use state_blob::state_blob;

/// A target's body.
pub type Target = fn(&[u8]);

/// Every target by the name of its corpus directory (`tests/fuzz/corpus/<name>/`).
pub const TARGETS: &[(&str, Target)] = &[
    ("scenario_text", scenario_text),
    ("state_blob", state_blob),
    ("fmi_calls", fmi_calls),
];
