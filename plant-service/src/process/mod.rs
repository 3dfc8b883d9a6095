//! The runs with outputs and transports (the `process` feature): [`simulate`] in process with
//! its outputs, [`serve`] the plant process over iceoryx2, zenoh or the socket baselines, and
//! [`contract`] what a plant of another language needs to take this one's place,
//! [`deadline`] the realtime deadline accounting, [`figures`] the plant families' own summary.json keys, for every transport.

pub mod contract;
pub mod deadline;
pub mod figures;
pub mod serve;
pub mod simulate;
