//! CRC-valid FMU state blobs with a NaN or an infinity written into the model payload, restored
//! through the C ABI (DeSerializeFMUstate + SetFMUstate) into every registered model.
//!
//! Two genuine states per model and FMI version: one saved before initialization with every
//! Float64 parameter and input set (so the parameter overrides hold floats), one after
//! initialization and three steps (learned weights, plant states, clocks). For every byte
//! offset of a state's model payload and each of NaN, +inf and -inf, the 8 bytes there are
//! overwritten and the blob re-checksummed. A restore the wrapper accepts must leave every
//! Float64 finite, and a DoStep (after initializing, for the early state) must answer with
//! finite outputs or refuse; where the poke lands on a float field the refusal is logged and
//! names the field.

use fmi_wrapper::instance::state_blob::{decode, encode};
use fmi_wrapper::{Causality, VarKind};
use fuzz_cases::capi::{assert_finite, models, Fmu, FmuState, Resources, OK};
use std::ptr;

const STEP: f64 = 1e-3;

/// Every Float64 parameter and input set to the value it holds (it then counts as set).
fn set_every_float(fmu: &Fmu) {
    for (var, desc) in fmu.layout.vars.iter().enumerate() {
        let settable = matches!(
            desc.causality,
            Causality::Parameter | Causality::StructuralParameter | Causality::Input
        );
        if desc.kind != VarKind::Float64 || !settable {
            continue;
        }
        let vrs: Vec<u32> = if fmu.fmi == 2 {
            (0..desc.len).map(|e| fmu.layout.fmi2_vr(var, e)).collect()
        } else {
            vec![fmu.layout.fmi3_vr(var)]
        };
        let mut v = vec![0.0; desc.len];
        if fmu.get_f64(&vrs, &mut v) == OK {
            fmu.set_f64(&vrs, &v);
        }
    }
}

fn saved_blob(fmu: &Fmu) -> Vec<u8> {
    let mut state = ptr::null_mut();
    assert_eq!(fmu.get_state(&mut state), OK);
    let blob = fmu.serialize(FmuState(state), 0).unwrap();
    assert_eq!(fmu.free_state(&mut state), OK);
    blob
}

/// The early (parameters set, not initialized) and the running state of `fmu`.
fn genuine_blobs(fmu: &Fmu) -> [Vec<u8>; 2] {
    set_every_float(fmu);
    let early = saved_blob(fmu);
    assert_eq!(fmu.enter_initialization(0.0, None), OK);
    assert_eq!(fmu.exit_initialization(), OK, "{:?}", fmu.take_messages());
    for k in 0..3 {
        assert_eq!(fmu.do_step(k as f64 * STEP, STEP), OK);
    }
    [early, saved_blob(fmu)]
}

fn restore(fmu: &Fmu, blob: &[u8]) -> i32 {
    let mut state = ptr::null_mut();
    assert_eq!(fmu.deserialize(blob, &mut state), OK);
    let status = fmu.set_state(FmuState(state));
    assert_eq!(fmu.free_state(&mut state), OK);
    status
}

fn names_a_non_finite_field(messages: &[String]) -> bool {
    messages.iter().any(|m| {
        [
            "holds NaN",
            "holds inf",
            "holds -inf",
            "non-finite number in",
        ]
        .iter()
        .any(|p| m.contains(p))
    })
}

// One test per FMI version, so that the harness runs the two on both cores.
#[test]
fn non_finite_values_in_a_checksummed_fmi2_state_are_refused() {
    non_finite_values_are_refused_naming_the_field(2);
}

#[test]
fn non_finite_values_in_a_checksummed_fmi3_state_are_refused_naming_the_field() {
    non_finite_values_are_refused_naming_the_field(3);
}

fn non_finite_values_are_refused_naming_the_field(fmi: u8) {
    for entry in models() {
        let fmu =
            Fmu::instantiate(fmi, entry, entry.token, Resources::None, true).expect("instantiates");
        for (which, blob) in ["early", "running"].iter().zip(genuine_blobs(&fmu)) {
            let saved = decode(&blob).unwrap();
            let (mut named, mut accepted) = (0usize, 0usize);
            for at in 0..saved.model.len().saturating_sub(7) {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut s = saved.clone();
                    s.model[at..at + 8].copy_from_slice(&bad.to_le_bytes());
                    if restore(&fmu, &encode(&s)) == OK {
                        accepted += 1;
                        let at_byte = format!("{} {which} state, {bad} at byte {at}", entry.name);
                        assert_finite(&at_byte, &fmu.read_all_f64());
                        if *which == "early" {
                            fmu.enter_initialization(0.0, None);
                            fmu.exit_initialization();
                        }
                        if fmu.do_step(if *which == "early" { 0.0 } else { saved.time }, STEP) == OK
                        {
                            assert_finite(&at_byte, &fmu.read_all_f64());
                        }
                    } else if names_a_non_finite_field(&fmu.last_refusal()) {
                        named += 1;
                    }
                    // Back to the genuine state for the next poke.
                    assert_eq!(restore(&fmu, &blob), OK);
                }
            }
            eprintln!(
                "{} / FMI {fmi}, {which} state: {} payload bytes, {named} refusals naming a non-finite field, {accepted} accepted (all finite)",
                entry.name,
                saved.model.len()
            );
            // FMI 2.0 runs without a logger (its logger is variadic): only FMI 3.0 logs.
            if fmi == 3 {
                assert!(
                    named > 0,
                    "{}: no refusal named a non-finite field",
                    entry.name
                );
            }
        }
    }
}
