//! The payload type names iceoryx2 compares (with size and alignment) when a process opens a
//! service of a run, as plain strings: what a peer written in another language must declare
//! (`plant-service contract` prints them).

use crate::messages::{CommandMsg, StateMsg};
use iceoryx2::prelude::ZeroCopySend;

/// `T`'s iceoryx2 type name (`#[type_name(...)]` of its definition).
pub fn type_name_of<T: ZeroCopySend>() -> &'static str {
    // SAFETY: type_name only reads the type's const name.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// The state message's type name, e.g. `nncontrol.StateMsg.v3`.
pub fn state_type_name() -> &'static str {
    type_name_of::<StateMsg>()
}

/// The command message's type name, e.g. `nncontrol.CommandMsg.v3`.
pub fn command_type_name() -> &'static str {
    type_name_of::<CommandMsg>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::SCHEMA_VERSION;

    #[test]
    fn the_type_names_carry_the_schema_version() {
        let v = format!(".v{SCHEMA_VERSION}");
        assert_eq!(state_type_name(), format!("nncontrol.StateMsg{v}"));
        assert_eq!(command_type_name(), format!("nncontrol.CommandMsg{v}"));
    }
}
