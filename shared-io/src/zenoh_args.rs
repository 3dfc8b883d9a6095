//! The zenoh flags of the command lines, in every build: a build without the `zenoh` feature
//! still parses them, and refuses `--transport zenoh` with [`unavailable`] instead of an
//! unknown-flag error.

use crate::ipc::IpcError;
use std::path::PathBuf;

/// The zenoh flags `serve`, `launch` and `controller-service` share.
///
/// Precedence, setting by setting: a flag given on the command line wins; otherwise the
/// `--zenoh-config` file's value is kept; this program's defaults (the run id's loopback
/// endpoint, peer mode, multicast scouting off, fast connect retries, the lease) fill only what
/// neither sets. The security rules apply to every endpoint, wherever it came from.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ZenohArgs {
    /// zenoh: an endpoint to listen on, e.g. tcp/127.0.0.1:7447 or tls/0.0.0.0:7447 (repeatable;
    /// `none`: listen nowhere). Replaces the --zenoh-config file's listen.endpoints. Default
    /// (no endpoint given by a flag or the file): the plant listens on a Unix socket in
    /// /tmp/nncontrol-<uid>/zenoh/, which only this user can reach (with --insecure: on a
    /// loopback TCP port derived from the run id, which every local user can reach).
    #[arg(long = "listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// zenoh: an endpoint of the peer to connect to, e.g. tls/192.0.2.10:7447 (repeatable;
    /// `none`: connect nowhere). Replaces the --zenoh-config file's connect.endpoints. Default
    /// (no endpoint given by a flag or the file): the controller connects to the plant's
    /// default endpoint (see --listen).
    #[arg(long = "connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// zenoh: a zenoh JSON5 configuration file. Its listen/connect endpoints, mode (peer or
    /// client), scouting and transport.link.tls settings are kept unless --listen, --connect or
    /// --tls-dir is given (the flag then wins); the defaults fill only what it leaves unset. Its
    /// endpoints obey the same security rules as the flags'.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// zenoh: the folder made by `plant-service certs` (ca.pem, <role>.pem, <role>-key.pem):
    /// mutual TLS for tls/ endpoints (replaces the --zenoh-config file's transport.link.tls
    /// certificates).
    #[arg(long, value_name = "DIR")]
    pub tls_dir: Option<PathBuf>,
    /// zenoh: allow plaintext tcp/ endpoints that are not loopback, TLS without client
    /// certificates, Unix sockets in a directory others can enter and multicast scouting from a
    /// --zenoh-config file (each logs a warning): anyone on the network could then read the
    /// state and send torques. Without endpoints: the run id's loopback TCP port (every local
    /// user can connect to it) instead of the private Unix socket.
    #[arg(long)]
    pub insecure: bool,
}

/// The `--listen` / `--connect` value that means "no endpoint of this kind" (overriding the
/// file's; `launch` gives it to its controller so that it does not bind the plant's endpoints
/// from the same file).
pub const NO_ENDPOINT: &str = "none";

/// Files `plant-service certs` (`zenoh_link::write_certificates`) made.
#[derive(Debug, Clone)]
pub struct CertificateFiles {
    pub ca: PathBuf,
    pub ca_key: PathBuf,
    pub plant: (PathBuf, PathBuf),
    pub controller: (PathBuf, PathBuf),
}

/// The refusal of `--transport zenoh` (and `plant-service certs`) by a build without the
/// `zenoh` feature.
pub fn unavailable() -> IpcError {
    IpcError::Zenoh {
        what: "start".into(),
        detail: "this build has no zenoh transport: build with `--features zenoh` \
                 (e.g. `cargo run --release -p plant-service --features zenoh -- …`)"
            .into(),
    }
}
