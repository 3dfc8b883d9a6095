//! `controller_state.bin`: a controller's learned state ([`SavedState`]) together with the
//! scenario it was learned in, so that a warm start (`--initial-state FILE`) loads it only into
//! a controller of the same scenario and otherwise names what differs. Pure: bytes in, bytes out
//! (the processes read and write the file).
//!
//! "The same scenario" is the scenario's [`Scenario::fingerprint`]: period, sub-steps, plant,
//! reference and controller. The name, the duration and the timing mode may differ (a warm start
//! may run longer or shorter than the run that learned). The file keeps the fingerprinted text
//! itself ([`Scenario::design_toml`]), so a refusal lists the differing keys with both values.
//!
//! Layout (little endian):
//!
//! ```text
//! offset  size  what
//! 0       8     magic "NNCSTATE"
//! 8       4     format version (FILE_VERSION = 1)
//! 12      8     body length n
//! 20      n     body: bincode of StateFileBody { scenario, fingerprint, design, state }
//! 20 + n  8     FNV-1a 64 of bytes 0 .. 20 + n (a flipped bit is refused, never loaded)
//! ```
//!
//! Decoding is bounded by the input length, refuses trailing bytes and checks the checksum
//! before it decodes the body; the state's own numbers are checked (finite, kind, sizes) when
//! it is restored into a controller ([`crate::saved_state::decode`]).

use crate::config::fnv1a;
use crate::saved_state::SavedState;
use crate::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use thiserror::Error;

/// The file's first eight bytes.
pub const MAGIC: [u8; 8] = *b"NNCSTATE";
/// The layout version this build writes and reads.
pub const FILE_VERSION: u32 = 1;
/// Magic, version and body length.
const HEADER: usize = 20;
/// The checksum after the body.
const CHECKSUM: usize = 8;
/// How many differing keys a refusal lists.
const MAX_LISTED: usize = 6;

/// What `controller_state.bin` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateFileBody {
    /// The scenario's `name`.
    pub scenario: String,
    /// [`Scenario::fingerprint`] of the scenario the state was learned in.
    pub fingerprint: u64,
    /// [`Scenario::design_toml`] of that scenario (what the fingerprint hashes).
    pub design: String,
    /// The controller's learned state.
    pub state: SavedState,
}

/// Why bytes are not a controller state file of this scenario.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StateFileError {
    /// No magic. `bare` when the bytes are a bare [`SavedState`] (older builds and the Python
    /// package's `Controller.save_state()` write those), which carries no scenario to check.
    #[error("not a controller state file (no NNCSTATE header){}", if *.bare {
        ": it is a bare controller state, which carries no scenario to check it against \
         (write the file with this build's simulate, launch or controller-service)"
    } else { "" })]
    NotAStateFile { bare: bool },
    /// Another layout version.
    #[error("file format version {saved}, this build reads version {FILE_VERSION}")]
    Version { saved: u32 },
    /// Shorter than its header says.
    #[error("truncated: {len} bytes, its header promises {expected}")]
    Truncated { len: usize, expected: usize },
    /// Bytes after the checksum.
    #[error("{extra} bytes after the end of the saved state")]
    Trailing { extra: usize },
    /// The checksum does not match.
    #[error("corrupt: the checksum does not match the contents")]
    Checksum,
    /// The body does not decode.
    #[error("does not decode: {0}")]
    Decode(String),
    /// The body could not be encoded.
    #[error("cannot be encoded: {0}")]
    Encode(String),
    /// Learned in another scenario (another fingerprint).
    #[error(
        "learned in scenario {saved:?}, which differs from this scenario {ours:?}: {differences}"
    )]
    OtherScenario {
        saved: String,
        ours: String,
        /// The differing keys, e.g. `controller.hidden = 10 in the file, 20 here`.
        differences: String,
    },
}

impl StateFileBody {
    /// The state `state` of a controller of `scenario`.
    pub fn new(scenario: &Scenario, state: SavedState) -> Self {
        Self {
            scenario: scenario.name.clone(),
            fingerprint: scenario.fingerprint(),
            design: scenario.design_toml(),
            state,
        }
    }

    /// The file's bytes.
    pub fn encode(&self) -> Result<Vec<u8>, StateFileError> {
        let body = bincode::serialize(self).map_err(|e| StateFileError::Encode(e.to_string()))?;
        let mut out = Vec::with_capacity(HEADER + body.len() + CHECKSUM);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FILE_VERSION.to_le_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&body);
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Reads the file's bytes: magic, version, length, checksum, then the body.
    pub fn decode(bytes: &[u8]) -> Result<Self, StateFileError> {
        if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
            return Err(StateFileError::NotAStateFile {
                bare: is_bare_saved_state(bytes),
            });
        }
        if bytes.len() < HEADER {
            return Err(StateFileError::Truncated {
                len: bytes.len(),
                expected: HEADER + CHECKSUM,
            });
        }
        let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if version != FILE_VERSION {
            return Err(StateFileError::Version { saved: version });
        }
        let mut n = [0u8; 8];
        n.copy_from_slice(&bytes[12..HEADER]);
        let n = u64::from_le_bytes(n);
        // A length beyond the input is a truncation, never an allocation.
        let expected = usize::try_from(n)
            .ok()
            .and_then(|n| n.checked_add(HEADER + CHECKSUM))
            .unwrap_or(usize::MAX);
        if bytes.len() < expected {
            return Err(StateFileError::Truncated {
                len: bytes.len(),
                expected,
            });
        }
        if bytes.len() > expected {
            return Err(StateFileError::Trailing {
                extra: bytes.len() - expected,
            });
        }
        let end = expected - CHECKSUM;
        let mut sum = [0u8; 8];
        sum.copy_from_slice(&bytes[end..]);
        if u64::from_le_bytes(sum) != fnv1a(&bytes[..end]) {
            return Err(StateFileError::Checksum);
        }
        use bincode::Options;
        bincode::DefaultOptions::new()
            .with_fixint_encoding()
            .with_little_endian()
            .with_limit(n)
            .reject_trailing_bytes()
            .deserialize(&bytes[HEADER..end])
            .map_err(|e| StateFileError::Decode(e.to_string()))
    }

    /// Refuses a state learned in another scenario than `scenario` (another fingerprint),
    /// naming the keys that differ.
    pub fn check_scenario(&self, scenario: &Scenario) -> Result<(), StateFileError> {
        if self.fingerprint == scenario.fingerprint() {
            return Ok(());
        }
        Err(StateFileError::OtherScenario {
            saved: self.scenario.clone(),
            ours: scenario.name.clone(),
            differences: differences(&self.design, &scenario.design_toml()),
        })
    }
}

/// Whether `bytes` decode exactly as a bincode [`SavedState`] (the pre-header format).
fn is_bare_saved_state(bytes: &[u8]) -> bool {
    use bincode::Options;
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
        .with_limit(bytes.len() as u64)
        .reject_trailing_bytes()
        .deserialize::<SavedState>(bytes)
        .is_ok()
}

/// The keys whose values differ between two design texts, `key = saved in the file, ours
/// here`, at most [`MAX_LISTED`] of them.
fn differences(saved: &str, ours: &str) -> String {
    let (Ok(a), Ok(b)) = (saved.parse::<toml::Table>(), ours.parse::<toml::Table>()) else {
        return "its design does not parse".to_owned();
    };
    let (mut fa, mut fb) = (BTreeMap::new(), BTreeMap::new());
    flatten("", &toml::Value::Table(a), &mut fa);
    flatten("", &toml::Value::Table(b), &mut fb);
    let mut keys: Vec<&String> = fa.keys().chain(fb.keys()).collect();
    keys.sort();
    keys.dedup();
    // Another plant or controller kind first: it explains the other differences.
    keys.sort_by_key(|k| !k.ends_with(".kind"));
    let absent = "(absent)".to_owned();
    let listed: Vec<String> = keys
        .iter()
        .filter(|k| fa.get(**k) != fb.get(**k))
        .map(|k| {
            format!(
                "{k} = {} in the file, {} here",
                fa.get(*k).unwrap_or(&absent),
                fb.get(*k).unwrap_or(&absent)
            )
        })
        .collect();
    match listed.len() {
        0 => "the designs differ in formatting only (another build?)".to_owned(),
        n if n > MAX_LISTED => format!(
            "{}; and {} more keys",
            listed[..MAX_LISTED].join("; "),
            n - MAX_LISTED
        ),
        _ => listed.join("; "),
    }
}

/// `value` as `dotted.key → value text` (arrays as one value); the top-level `period` and
/// `substeps` are spelled `run.period`, `run.substeps`, as in the scenario file.
fn flatten(prefix: &str, value: &toml::Value, out: &mut BTreeMap<String, String>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = match (prefix, k.as_str()) {
                    ("", "period" | "substeps") => format!("run.{k}"),
                    ("", _) => k.clone(),
                    _ => format!("{prefix}.{k}"),
                };
                flatten(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.to_string());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(hidden: usize) -> Scenario {
        let text = format!(
            r#"
name = "ex4_3_1_two_layer_nn"
[run]
period = 0.001
duration = 10.0
[plant]
kind = "two_link_arm"
m1 = 0.8
m2 = 2.3
a1 = 1.0
a2 = 1.0
g = 9.8
q0 = [0.0, 0.0]
dq0 = [0.0, 0.0]
[reference]
kind = "sinusoid"
amplitude = [1.0, 1.0]
omega = [1.0, 1.0]
phase = [0.0, 1.5707963267948966]
[controller]
kind = "two_layer_nn"
tuning = "augmented_backprop"
kv = 20.0
lambda = 5.0
hidden = {hidden}
f = 10.0
g = 10.0
kappa = 0.01
kz = 0.1
zb = 10.0
init = "deterministic"
"#
        );
        Scenario::from_toml_str(&text, std::path::Path::new("t.toml"), "t").unwrap()
    }

    fn body() -> StateFileBody {
        let state = crate::saved_state::encode("two_layer_nn", &(1.5f64, [2.0f64, -3.0])).unwrap();
        StateFileBody::new(&scenario(10), state)
    }

    #[test]
    fn round_trips_and_accepts_its_own_scenario_with_another_duration() {
        let b = body();
        let bytes = b.encode().unwrap();
        assert_eq!(&bytes[..8], b"NNCSTATE");
        let back = StateFileBody::decode(&bytes).unwrap();
        assert_eq!(back, b);
        let mut longer = scenario(10);
        longer.run.duration = 100.0;
        assert_eq!(back.check_scenario(&longer), Ok(()));
    }

    #[test]
    fn another_scenario_is_refused_naming_the_key_and_both_values() {
        let err = body().check_scenario(&scenario(20)).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("controller.hidden = 10 in the file, 20 here"),
            "{text}"
        );
        let mut other_period = scenario(10);
        other_period.run.period = 0.002;
        let text = body()
            .check_scenario(&other_period)
            .unwrap_err()
            .to_string();
        assert!(
            text.contains("run.period = 0.001 in the file, 0.002 here"),
            "{text}"
        );
    }

    #[test]
    fn every_damaged_file_is_refused_with_its_reason() {
        let bytes = body().encode().unwrap();
        let n = bytes.len();
        assert!(matches!(
            StateFileBody::decode(&bytes[..n - 1]),
            Err(StateFileError::Truncated { .. })
        ));
        assert!(matches!(
            StateFileBody::decode(&bytes[..10]),
            Err(StateFileError::Truncated { .. })
        ));
        let mut trailing = bytes.clone();
        trailing.push(0);
        assert_eq!(
            StateFileBody::decode(&trailing),
            Err(StateFileError::Trailing { extra: 1 })
        );
        // Any flipped bit of the body or the checksum is refused.
        for i in [HEADER, HEADER + 40, n - 12, n - 1] {
            let mut flipped = bytes.clone();
            flipped[i] ^= 0x10;
            assert_eq!(
                StateFileBody::decode(&flipped),
                Err(StateFileError::Checksum),
                "byte {i}"
            );
        }
        let mut version = bytes.clone();
        version[8] = 7;
        assert_eq!(
            StateFileBody::decode(&version),
            Err(StateFileError::Version { saved: 7 })
        );
        // A length that promises more than the input is a truncation, not an allocation.
        let mut lying = bytes.clone();
        lying[12..20].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(
            StateFileBody::decode(&lying),
            Err(StateFileError::Truncated { .. })
        ));
        assert_eq!(
            StateFileBody::decode(b"hello"),
            Err(StateFileError::NotAStateFile { bare: false })
        );
        let bare = bincode::serialize(&body().state).unwrap();
        let err = StateFileBody::decode(&bare).unwrap_err();
        assert_eq!(err, StateFileError::NotAStateFile { bare: true });
        assert!(err.to_string().contains("bare controller state"), "{err}");
    }
}
