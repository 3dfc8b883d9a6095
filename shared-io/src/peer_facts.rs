//! What a peer written in another language must match besides the message bytes, as plain
//! strings (`plant-service contract` prints them): the payload type names iceoryx2 compares
//! (with size and alignment) when a service is opened, and the iceoryx2 namespace (root path
//! and prefix) this process's nodes live in.

use crate::ipc::{create_node, IpcError};
use crate::messages::{CommandMsg, StateMsg};
use iceoryx2::prelude::{SemanticString, ZeroCopySend};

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

/// The iceoryx2 root path and prefix every node of this process lives in: read from a node
/// made by [`crate::ipc::create_node`] itself, so that it is whatever configuration the plant
/// and controller processes use. A peer must use the same, or it never sees the run's services.
pub fn iceoryx2_namespace() -> Result<(String, String), IpcError> {
    let node = create_node(&format!("nncontrol contract pid={}", std::process::id()))?;
    let global = &node.config().global;
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    Ok((
        text(global.root_path().as_bytes()),
        text(global.prefix.as_bytes()),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::SCHEMA_VERSION;

    #[test]
    fn the_namespace_is_the_one_nodes_are_made_with() {
        let (root, prefix) = iceoryx2_namespace().unwrap();
        assert!(root.starts_with('/') && root.ends_with('/'), "{root}");
        assert!(!prefix.is_empty() && !prefix.contains('/'), "{prefix}");
    }

    #[test]
    fn the_type_names_carry_the_schema_version() {
        let v = format!(".v{SCHEMA_VERSION}");
        assert_eq!(state_type_name(), format!("nncontrol.StateMsg{v}"));
        assert_eq!(command_type_name(), format!("nncontrol.CommandMsg{v}"));
    }
}
