//! The one state-save mechanism of every controller and every plant: [`SavedState`], what
//! `LoopController::save_state` (controller-service) and `Plant::save_state` (plant-service)
//! write and their `restore_state` reads — for the FMU state (get/set/serialize FMU state), the
//! controller process's checkpoint and any other snapshot.
//!
//! A saved state holds only what changes after construction (a controller's NN weights,
//! estimates, integrals and the diagnostics of the last sample; a plant's integrated state
//! vector), never the design (gains, sizes, the reference, the plant's parameters): it is
//! restored into an object built from the same configuration, so a crafted state can never
//! change a hidden size, a gain or a mass. Decoding is bounded by the input size, rejects
//! trailing bytes, checks the kind and the version and refuses any non-finite number.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Version of the encoding inside [`SavedState::data`].
pub const STATE_VERSION: u32 = 1;

/// A controller's mutable state, tagged with its kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedState {
    /// The scenario `kind` of the controller that saved it.
    pub kind: String,
    /// [`STATE_VERSION`] of `data`.
    pub version: u32,
    /// The state (bincode, little endian, fixed-width integers).
    pub data: Vec<u8>,
}

/// Why a state cannot be saved or restored.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StateError {
    /// The state does not decode (truncated, corrupted, trailing bytes).
    #[error("saved state does not decode: {0}")]
    Decode(String),
    /// The state could not be encoded.
    #[error("state could not be encoded: {0}")]
    Encode(String),
    /// The state was saved by another controller or plant kind.
    #[error("saved state of kind {saved} cannot be restored into a {ours}")]
    KindMismatch { saved: String, ours: &'static str },
    /// The state was saved with another encoding version.
    #[error("saved state version {saved}, this build reads version {STATE_VERSION}")]
    Version { saved: u32 },
    /// A plant's saved state vector has another length than the plant's state.
    #[error("saved state of a {kind} holds {saved} values, its state has {expected}")]
    Dimension {
        kind: &'static str,
        saved: usize,
        expected: usize,
    },
    /// The state holds a NaN or an infinity.
    #[error("saved state holds a non-finite number")]
    NonFinite,
}

fn options() -> impl bincode::Options {
    use bincode::Options;
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
        .reject_trailing_bytes()
}

/// Encodes `value` as the state of a `kind` controller or plant; a value holding a NaN or an
/// infinity is refused.
pub fn encode<T: Serialize>(kind: &'static str, value: &T) -> Result<SavedState, StateError> {
    use bincode::Options;
    if !finite::all_finite(value) {
        return Err(StateError::NonFinite);
    }
    Ok(SavedState {
        kind: kind.to_owned(),
        version: STATE_VERSION,
        data: options()
            .serialize(value)
            .map_err(|e| StateError::Encode(e.to_string()))?,
    })
}

/// Decodes the state of a `kind` controller or plant: the kind and the version must be this
/// build's, the bytes must decode exactly (no trailing bytes) and every number must be finite.
pub fn decode<T: DeserializeOwned + Serialize>(
    kind: &'static str,
    s: &SavedState,
) -> Result<T, StateError> {
    use bincode::Options;
    if s.kind != kind {
        return Err(StateError::KindMismatch {
            saved: s.kind.clone(),
            ours: kind,
        });
    }
    if s.version != STATE_VERSION {
        return Err(StateError::Version { saved: s.version });
    }
    let value: T = options()
        .with_limit(s.data.len() as u64 + 64)
        .deserialize(&s.data)
        .map_err(|e| StateError::Decode(e.to_string()))?;
    if !finite::all_finite(&value) {
        return Err(StateError::NonFinite);
    }
    Ok(value)
}

/// The saved state of a `kind` plant: its integrated state vector `x`, all a plant holds that
/// changes after construction (plants keep no clock: t is an argument of every step).
///
/// Unlike [`encode`] this never fails, so a plant can always be saved: a non-finite `x` (a
/// diverged plant) is written as it is, for inspection, and [`restore_state_vector`] refuses
/// it. The bytes are bincode's encoding of the sequence `x` (its length as a little-endian
/// u64, then every entry as a little-endian f64), the format [`decode`] reads (tested).
pub fn save_state_vector(kind: &'static str, x: &[f64]) -> SavedState {
    let mut data = Vec::with_capacity(8 + 8 * x.len());
    data.extend_from_slice(&(x.len() as u64).to_le_bytes());
    for v in x {
        data.extend_from_slice(&v.to_le_bytes());
    }
    SavedState {
        kind: kind.to_owned(),
        version: STATE_VERSION,
        data,
    }
}

/// The state vector of a `kind` plant with `N` states from a state [`save_state_vector`]
/// wrote: refused with a typed error unless the kind, the version and the length `N` are the
/// plant's and every entry is finite.
pub fn restore_state_vector<const N: usize>(
    kind: &'static str,
    s: &SavedState,
) -> Result<[f64; N], StateError> {
    let values: Vec<f64> = decode(kind, s)?;
    <[f64; N]>::try_from(values.as_slice()).map_err(|_| StateError::Dimension {
        kind,
        saved: values.len(),
        expected: N,
    })
}

/// A serializer that only looks at every float of a value: no NaN or infinity may enter a
/// saved state.
mod finite {
    use serde::ser::{self, Serialize};
    use std::fmt;

    pub(super) fn all_finite<T: Serialize>(v: &T) -> bool {
        v.serialize(Finite).is_ok()
    }

    #[derive(Debug)]
    pub(super) struct NotFinite;
    impl fmt::Display for NotFinite {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("non-finite number")
        }
    }
    impl std::error::Error for NotFinite {}
    impl ser::Error for NotFinite {
        fn custom<T: fmt::Display>(_: T) -> Self {
            NotFinite
        }
    }

    struct Finite;

    type R = Result<(), NotFinite>;

    macro_rules! ok {
        ($($name:ident: $t:ty),*) => { $(fn $name(self, _: $t) -> R { Ok(()) })* };
    }

    impl ser::Serializer for Finite {
        type Ok = ();
        type Error = NotFinite;
        type SerializeSeq = Finite;
        type SerializeTuple = Finite;
        type SerializeTupleStruct = Finite;
        type SerializeTupleVariant = Finite;
        type SerializeMap = Finite;
        type SerializeStruct = Finite;
        type SerializeStructVariant = Finite;

        ok!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
            serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
            serialize_u64: u64, serialize_char: char, serialize_str: &str,
            serialize_bytes: &[u8]);

        fn serialize_f32(self, v: f32) -> R {
            if v.is_finite() {
                Ok(())
            } else {
                Err(NotFinite)
            }
        }
        fn serialize_f64(self, v: f64) -> R {
            if v.is_finite() {
                Ok(())
            } else {
                Err(NotFinite)
            }
        }
        fn serialize_none(self) -> R {
            Ok(())
        }
        fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> R {
            v.serialize(Finite)
        }
        fn serialize_unit(self) -> R {
            Ok(())
        }
        fn serialize_unit_struct(self, _: &'static str) -> R {
            Ok(())
        }
        fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> R {
            Ok(())
        }
        fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, v: &T) -> R {
            v.serialize(Finite)
        }
        fn serialize_newtype_variant<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            v: &T,
        ) -> R {
            v.serialize(Finite)
        }
        fn serialize_seq(self, _: Option<usize>) -> Result<Finite, NotFinite> {
            Ok(Finite)
        }
        fn serialize_tuple(self, _: usize) -> Result<Finite, NotFinite> {
            Ok(Finite)
        }
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Finite, NotFinite> {
            Ok(Finite)
        }
        fn serialize_tuple_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Finite, NotFinite> {
            Ok(Finite)
        }
        fn serialize_map(self, _: Option<usize>) -> Result<Finite, NotFinite> {
            Ok(Finite)
        }
        fn serialize_struct(self, _: &'static str, _: usize) -> Result<Finite, NotFinite> {
            Ok(Finite)
        }
        fn serialize_struct_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Finite, NotFinite> {
            Ok(Finite)
        }
    }

    macro_rules! compound {
        ($($tr:ident :: $m:ident),*) => {$(
            impl ser::$tr for Finite {
                type Ok = ();
                type Error = NotFinite;
                fn $m<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
                    v.serialize(Finite)
                }
                fn end(self) -> R {
                    Ok(())
                }
            }
        )*};
    }
    compound!(
        SerializeSeq::serialize_element,
        SerializeTuple::serialize_element,
        SerializeTupleStruct::serialize_field,
        SerializeTupleVariant::serialize_field
    );

    impl ser::SerializeMap for Finite {
        type Ok = ();
        type Error = NotFinite;
        fn serialize_key<T: ?Sized + Serialize>(&mut self, k: &T) -> R {
            k.serialize(Finite)
        }
        fn serialize_value<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
            v.serialize(Finite)
        }
        fn end(self) -> R {
            Ok(())
        }
    }

    macro_rules! fields {
        ($($tr:ident),*) => {$(
            impl ser::$tr for Finite {
                type Ok = ();
                type Error = NotFinite;
                fn serialize_field<T: ?Sized + Serialize>(&mut self, _: &'static str, v: &T) -> R {
                    v.serialize(Finite)
                }
                fn end(self) -> R {
                    Ok(())
                }
            }
        )*};
    }
    fields!(SerializeStruct, SerializeStructVariant);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_every_refusal_has_its_reason() {
        let v = (1.5f64, [2.0f64, -3.0], Some(4u32));
        let s = encode("two_layer_nn", &v).unwrap();
        assert_eq!(
            decode::<(f64, [f64; 2], Option<u32>)>("two_layer_nn", &s).unwrap(),
            v
        );
        assert!(matches!(
            decode::<(f64, [f64; 2], Option<u32>)>("no_nn", &s),
            Err(StateError::KindMismatch { .. })
        ));
        let mut truncated = s.clone();
        truncated.data.pop();
        assert!(matches!(
            decode::<(f64, [f64; 2], Option<u32>)>("two_layer_nn", &truncated),
            Err(StateError::Decode(_))
        ));
        let mut trailing = s.clone();
        trailing.data.push(0);
        assert!(matches!(
            decode::<(f64, [f64; 2], Option<u32>)>("two_layer_nn", &trailing),
            Err(StateError::Decode(_))
        ));
        let mut other_version = s.clone();
        other_version.version = 99;
        assert!(matches!(
            decode::<(f64, [f64; 2], Option<u32>)>("two_layer_nn", &other_version),
            Err(StateError::Version { saved: 99 })
        ));
        // A NaN written into the bytes of the second float is refused on decoding.
        let mut nan = s.clone();
        nan.data[8..16].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(
            decode::<(f64, [f64; 2], Option<u32>)>("two_layer_nn", &nan),
            Err(StateError::NonFinite)
        );
        assert_eq!(
            encode("two_layer_nn", &(f64::INFINITY, 0u8)),
            Err(StateError::NonFinite)
        );
    }

    #[test]
    fn a_plant_state_vector_is_bincodes_sequence_and_round_trips_exactly() {
        let x = [0.1, -2.5e-300, 3.0, f64::MIN_POSITIVE];
        let s = save_state_vector("two_link_arm", &x);
        // The hand-written bytes are exactly what the checked encoder writes for the sequence.
        assert_eq!(s, encode("two_link_arm", &x.to_vec()).unwrap());
        let back: [f64; 4] = restore_state_vector("two_link_arm", &s).unwrap();
        assert!(x.iter().zip(&back).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn a_plant_state_vector_of_another_kind_version_length_or_not_finite_is_refused() {
        let s = save_state_vector("van_der_pol", &[1.0, 2.0]);
        assert!(matches!(
            restore_state_vector::<2>("cstr", &s),
            Err(StateError::KindMismatch { ours: "cstr", .. })
        ));
        let mut other_version = s.clone();
        other_version.version = 0;
        assert_eq!(
            restore_state_vector::<2>("van_der_pol", &other_version),
            Err(StateError::Version { saved: 0 })
        );
        assert_eq!(
            restore_state_vector::<3>("van_der_pol", &s),
            Err(StateError::Dimension {
                kind: "van_der_pol",
                saved: 2,
                expected: 3
            })
        );
        // A length prefix that promises more values than the bytes hold does not decode.
        let mut lying = s.clone();
        lying.data[..8].copy_from_slice(&3u64.to_le_bytes());
        assert!(matches!(
            restore_state_vector::<3>("van_der_pol", &lying),
            Err(StateError::Decode(_))
        ));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let diverged = save_state_vector("van_der_pol", &[1.0, bad]);
            assert_eq!(
                restore_state_vector::<2>("van_der_pol", &diverged),
                Err(StateError::NonFinite)
            );
        }
    }
}
