//! No code: see Cargo.toml (the features both README commands build their shared crates with).
#![no_std]
