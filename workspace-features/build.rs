//! Empty: cargo resolves a package's build-dependencies (the host crates listed in Cargo.toml,
//! whose features this crate unifies) only for a package with a build script.
fn main() {}
