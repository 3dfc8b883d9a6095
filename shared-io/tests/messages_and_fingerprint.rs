//! Message schema and scenario fingerprint properties.

use iceoryx2::prelude::ZeroCopySend;
use shared_io::messages::{CommandMsg, StateMsg, SCHEMA_VERSION};
use shared_types::Scenario;
use std::path::Path;

#[test]
fn message_type_names_carry_the_schema_version() {
    let suffix = format!(".v{SCHEMA_VERSION}");
    // SAFETY: type_name only returns the type's constant name.
    let (s, c) = unsafe { (StateMsg::type_name(), CommandMsg::type_name()) };
    assert!(
        s.starts_with("nncontrol.StateMsg") && s.ends_with(&suffix),
        "{s}"
    );
    assert!(
        c.starts_with("nncontrol.CommandMsg") && c.ends_with(&suffix),
        "{c}"
    );
    // Fixed layout: no padding surprises between separately built binaries.
    assert_eq!(
        std::mem::size_of::<StateMsg>(),
        8 * 4 + 4 * 4 + 8 * 24 + 8 + 8 + 4 * 2
    );
    assert_eq!(
        std::mem::size_of::<CommandMsg>(),
        8 + 4 * 4 + 8 * 12 + 8 + 8 * 4 + 8 + 8
    );
}

fn load(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    Scenario::load(p).unwrap()
}

#[test]
fn fingerprint_ignores_duration_and_name_but_not_the_numbers() {
    let a = load("ex4_3_1_two_layer_nn");
    let mut b = a.clone();
    b.run.duration = 2.0;
    b.name = "other".into();
    assert_eq!(a.fingerprint(), b.fingerprint());
    let mut c = a.clone();
    c.run.period = 0.002;
    assert_ne!(a.fingerprint(), c.fingerprint());
    assert_ne!(a.fingerprint(), load("ex4_3_1_hebbian").fingerprint());
    assert_eq!(a.fingerprint(), load("ex4_3_1_two_layer_nn").fingerprint());
}
