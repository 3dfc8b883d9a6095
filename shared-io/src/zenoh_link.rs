//! zenoh as the transport between two hosts (issue 12): the same `#[repr(C)]` messages as over
//! iceoryx2, published on `nncontrol/<run id>/state` and `…/command` between two zenoh peers
//! (no router, multicast scouting off, explicit `--listen` / `--connect` endpoints).
//!
//! * **Schema**: every message carries its versioned type name (`nncontrol.StateMsg.v3`) as a
//!   zenoh attachment; the first one received is checked against ours (name and size), so a
//!   peer built with another [`crate::messages::SCHEMA_VERSION`] is refused with
//!   [`IpcError::SchemaMismatch`] naming both versions.
//! * **Liveness**: each process declares a liveliness token `nncontrol/<run id>/alive/<role>/<id>`
//!   and subscribes to its peer's. A killed peer (its TCP connection closes) or a link silent
//!   longer than the zenoh lease drops the token: the loop sees [`WaitOutcome::PeerDied`]. The
//!   caller's silence timeout still applies on top.
//! * **One plant, one controller**: a process accepts the first peer token it sees; a second
//!   process of that role on the same run id is sent `nncontrol/<run id>/refused/<its id>` and
//!   stops with [`IpcError::RunIdTaken`].
//! * **Security**: by default (no endpoint given) the pair meets on a Unix socket in a directory
//!   only this user can enter ([`private_endpoint`]), so another local user can act as neither
//!   side; plaintext TCP only between loopback endpoints (logged as reachable by every local
//!   user), or anywhere with `--insecure` (logged as a warning; with no endpoint given it also
//!   brings back the run id's loopback TCP port, [`default_endpoint`]); otherwise `tls/…`
//!   endpoints with mutual TLS from `--tls-dir` (a CA and the two certificates made by
//!   [`write_certificates`]).
//! * **Configuration**: a `--zenoh-config` file's settings stand unless the matching flag is
//!   given; our defaults fill only what neither sets ([`resolve`], [`session_config`]). The
//!   file's endpoints and TLS settings obey the same security rules as the flags'.
//!
//! The zenoh runtime is async (tokio threads inside); this module uses its blocking API
//! (`.wait()`). zenoh allocates per message on both ends (the payload buffer it sends from and
//! the `Sample` it delivers): the per-step path here adds no allocation of its own beyond the
//! payload `Vec` zenoh takes ownership of.

use crate::ipc::{IpcError, Role, WaitOutcome, WaitStrategy, LIVENESS_CHECK};
use crate::transport::{Link, Pod, TransportKind};
use iceoryx2::prelude::ZeroCopySend;
use std::cell::{Cell, RefCell};
use std::marker::PhantomData;
use std::net::IpAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

/// How long a process waits, once it sees its peer, for a refusal (the peer already has a
/// process of our role) before it starts the run.
const ADMISSION_SETTLE: Duration = Duration::from_millis(100);

/// The zenoh link lease: a peer whose link stays silent this long (a cut cable, a downed
/// interface) is dropped by zenoh and its token with it. Keep-alives go 4× per lease.
pub const DEFAULT_LEASE: Duration = Duration::from_millis(1000);

pub use crate::zenoh_args::{CertificateFiles, ZenohArgs, NO_ENDPOINT};

impl ZenohArgs {
    /// The flags as a command line, for the controller `launch` spawns: it connects to what the
    /// plant listens on (from `--listen`, the file or the default; a wildcard address becomes
    /// loopback) and, given the plant's file, listens nowhere itself.
    pub fn for_launched_controller(&self, run_id: &str) -> Result<Vec<String>, IpcError> {
        let plant = resolve(self, run_id, Role::Plant)?;
        let mut args = Vec::new();
        for ep in &plant.listen {
            args.push("--connect".to_owned());
            args.push(ep.replace("0.0.0.0", "127.0.0.1").replace("[::]", "[::1]"));
        }
        if let Some(f) = &self.zenoh_config {
            args.push("--zenoh-config".to_owned());
            args.push(f.display().to_string());
            args.push("--listen".to_owned());
            args.push(NO_ENDPOINT.to_owned());
        }
        if let Some(d) = &self.tls_dir {
            args.push("--tls-dir".to_owned());
            args.push(d.display().to_string());
        }
        if self.insecure {
            args.push("--insecure".to_owned());
        }
        Ok(args)
    }
}

/// The plant's default endpoint: a Unix socket `<private dir>/zenoh/<run id>.sock`, in the
/// directory only this user can enter (`/tmp/nncontrol-<uid>`, see
/// [`crate::ipc_namespace::private_dir`]): no other local user can listen there first or connect.
pub fn private_endpoint(run_id: &str) -> Result<String, IpcError> {
    use std::os::unix::fs::DirBuilderExt;
    let dir = crate::ipc_namespace::private_dir()?.join("zenoh");
    match std::fs::DirBuilder::new().mode(0o700).create(&dir) {
        Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => {
            return Err(zerr(format!("create {}", dir.display()), e))
        }
        _ => {}
    }
    Ok(format!(
        "{UNIXSOCK}/{}",
        dir.join(format!("{run_id}.sock")).display()
    ))
}

/// zenoh's Unix-socket protocol.
const UNIXSOCK: &str = "unixsock-stream";

/// The run id's loopback TCP port: the default endpoint with `--insecure` (the behaviour before
/// [`private_endpoint`]; parallel runs with different ids rarely collide).
pub fn default_endpoint(run_id: &str) -> String {
    let mut h: u32 = 2166136261;
    for b in run_id.bytes() {
        h = (h ^ b as u32).wrapping_mul(16777619);
    }
    format!("tcp/127.0.0.1:{}", 40000 + h % 20000)
}

fn zerr(what: impl Into<String>, e: impl std::fmt::Display) -> IpcError {
    IpcError::Zenoh {
        what: what.into(),
        detail: e.to_string(),
    }
}

/// Protocol and host of a zenoh endpoint `proto/host:port[?…][#…]`.
fn split_endpoint<'a>(ep: &'a str, origin: &Origin) -> Result<(&'a str, &'a str), IpcError> {
    let bad = || IpcError::BadEndpoint {
        endpoint: ep.to_owned(),
        origin: origin.to_string(),
        why: "expected PROTOCOL/HOST:PORT, e.g. tcp/127.0.0.1:7447 or tls/192.0.2.10:7447".into(),
    };
    let (proto, rest) = ep.split_once('/').ok_or_else(bad)?;
    let addr = rest.split(['?', '#']).next().unwrap_or(rest);
    let host = if let Some(v6) = addr.strip_prefix('[') {
        v6.split_once(']').map(|(h, _)| h).ok_or_else(bad)?
    } else {
        addr.rsplit_once(':').map(|(h, _)| h).ok_or_else(bad)?
    };
    if host.is_empty() {
        return Err(bad());
    }
    Ok((proto, host))
}

/// A Unix socket at `path` can be reached by this user only: its directory is ours and closed to
/// everyone else, and the directory above cannot be replaced by someone else (ours or root's
/// without write access for others, or sticky like /tmp). Otherwise the reason.
fn private_socket_dir(path: &Path) -> Result<(), String> {
    use std::os::unix::fs::MetadataExt;
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    let dir = path.parent().unwrap_or(Path::new("/"));
    let meta = std::fs::symlink_metadata(dir)
        .map_err(|e| format!("the socket's directory {}: {e}", dir.display()))?;
    if !meta.is_dir() || meta.uid() != uid || meta.mode() & 0o077 != 0 {
        return Err(format!(
            "the socket's directory {} is not yours alone (mode {:o}, uid {}): other local users \
             could connect to it or listen there first",
            dir.display(),
            meta.mode() & 0o7777,
            meta.uid()
        ));
    }
    if let Some(up) = dir.parent() {
        if let Ok(m) = std::fs::metadata(up) {
            let sticky = m.mode() & 0o1000 != 0;
            if !sticky && m.mode() & 0o022 != 0 && m.uid() != uid {
                return Err(format!(
                    "{} above the socket's directory is writable by others: they could replace it",
                    up.display()
                ));
            }
        }
    }
    Ok(())
}

fn is_loopback(host: &str) -> bool {
    host == "localhost"
        || host
            .parse::<IpAddr>()
            .map(|ip| ip.is_loopback())
            .unwrap_or(false)
}

/// Where an endpoint list came from, as error messages name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// `--listen` or `--connect`.
    Flag(&'static str),
    /// `listen.endpoints` or `connect.endpoints` of a `--zenoh-config` file.
    File { file: PathBuf, key: &'static str },
    /// The run id's loopback endpoint (neither a flag nor the file gave one).
    RunIdDefault,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Flag(flag) => write!(f, "{flag}"),
            Origin::File { file, key } => write!(f, "{key} in {}", file.display()),
            Origin::RunIdDefault => write!(f, "the run id's default endpoint"),
        }
    }
}

/// A `--zenoh-config` file as read: its JSON value (which keys it sets) and the zenoh
/// configuration made from it.
pub struct ConfigFile {
    pub path: PathBuf,
    value: serde_json::Value,
    config: zenoh::Config,
}

impl ConfigFile {
    /// Reads and checks `path`: unreadable, not JSON5, or refused by zenoh (an unknown key, a
    /// value of the wrong type) is an [`IpcError::ZenohConfig`] naming the file.
    pub fn read(path: &Path) -> Result<Self, IpcError> {
        let err = |why: String| IpcError::ZenohConfig {
            file: path.display().to_string(),
            why,
        };
        if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("yaml" | "yml")
        ) {
            return Err(err(
                "only JSON5 zenoh configurations are read (a .json5 or .json file)".into(),
            ));
        }
        let text =
            std::fs::read_to_string(path).map_err(|e| err(format!("cannot read it: {e}")))?;
        let value: serde_json::Value =
            json5::from_str(&text).map_err(|e| err(format!("not valid JSON5: {e}")))?;
        if !value.is_object() {
            return Err(err("expected a JSON5 object { … }".into()));
        }
        // zenoh refuses unknown keys itself (its configuration structs deny them).
        let config = zenoh::Config::from_json5(&value.to_string())
            .map_err(|e| err(format!("zenoh refuses it: {e}")))?;
        Ok(Self {
            path: path.to_owned(),
            value,
            config,
        })
    }

    /// The file's value at a dotted key (`listen.endpoints`); `None` if it does not set it.
    fn get(&self, key: &str) -> Option<&serde_json::Value> {
        key.split('.')
            .try_fold(&self.value, |v, k| v.get(k))
            .filter(|v| !v.is_null())
    }

    fn sets(&self, key: &str) -> bool {
        self.get(key).is_some()
    }

    /// The file's endpoints at `key` for `mode`: a list, or zenoh's per-mode form
    /// `{ peer: [...], client: [...] }`.
    fn endpoints(&self, key: &str, mode: &str) -> Option<Vec<String>> {
        let v = self.get(key)?;
        let list = if v.is_object() { v.get(mode)? } else { v };
        Some(
            list.as_array()?
                .iter()
                .filter_map(|e| e.as_str().map(str::to_owned))
                .collect(),
        )
    }

    /// Whether the file sets `transport.link.tls.<name>` (or its `_base64` form).
    fn sets_tls(&self, name: &str) -> bool {
        self.sets(&format!("transport.link.tls.{name}"))
            || self.sets(&format!("transport.link.tls.{name}_base64"))
    }
}

/// The endpoints of one side once the flags, the file and the defaults are combined (see
/// [`ZenohArgs`] for the precedence).
pub struct Resolved {
    pub listen: Vec<String>,
    pub listen_origin: Origin,
    pub connect: Vec<String>,
    pub connect_origin: Origin,
    /// zenoh's mode: the file's (`peer` or `client`) or `peer`.
    pub mode: String,
    pub file: Option<ConfigFile>,
}

impl Resolved {
    /// Each endpoint with where it came from, and whether it is listened on.
    fn endpoints(&self) -> Vec<Endpoint<'_>> {
        let listen = self.listen.iter().map(|ep| Endpoint {
            endpoint: ep,
            origin: &self.listen_origin,
            listening: true,
        });
        let connect = self.connect.iter().map(|ep| Endpoint {
            endpoint: ep,
            origin: &self.connect_origin,
            listening: false,
        });
        listen.chain(connect).collect()
    }
}

/// One endpoint to check against the security rules.
#[derive(Debug, Clone, Copy)]
pub struct Endpoint<'a> {
    pub endpoint: &'a str,
    pub origin: &'a Origin,
    pub listening: bool,
}

/// A flag's endpoints: `None` if not given, empty for `none`.
fn flag_endpoints(values: &[String]) -> Option<Vec<String>> {
    (!values.is_empty()).then(|| {
        values
            .iter()
            .filter(|v| v.as_str() != NO_ENDPOINT)
            .cloned()
            .collect()
    })
}

/// Combines the flags, the `--zenoh-config` file and the defaults for `role` of `run_id`.
pub fn resolve(args: &ZenohArgs, run_id: &str, role: Role) -> Result<Resolved, IpcError> {
    let file = args
        .zenoh_config
        .as_deref()
        .map(ConfigFile::read)
        .transpose()?;
    let mode = match file.as_ref().and_then(|f| f.get("mode")) {
        None => "peer".to_owned(),
        Some(serde_json::Value::String(m)) if m == "peer" || m == "client" => m.clone(),
        Some(other) => {
            return Err(IpcError::ZenohConfig {
                file: args
                    .zenoh_config
                    .as_deref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default(),
                why: format!(
                    "mode {other} is not supported: the plant and the controller are zenoh \
                     \"peer\"s (or \"client\"s of a router)"
                ),
            })
        }
    };
    let pick = |flag: &'static str, given: &[String], key: &'static str| {
        if let Some(v) = flag_endpoints(given) {
            return (v, Origin::Flag(flag));
        }
        match file
            .as_ref()
            .and_then(|f| Some((f, f.endpoints(key, &mode)?)))
        {
            Some((f, v)) => (
                v,
                Origin::File {
                    file: f.path.clone(),
                    key,
                },
            ),
            None => (Vec::new(), Origin::RunIdDefault),
        }
    };
    let (mut listen, listen_origin) = pick("--listen", &args.listen, "listen.endpoints");
    let (mut connect, connect_origin) = pick("--connect", &args.connect, "connect.endpoints");
    if listen_origin == Origin::RunIdDefault && connect_origin == Origin::RunIdDefault {
        let endpoint = if args.insecure {
            default_endpoint(run_id)
        } else {
            private_endpoint(run_id)?
        };
        match role {
            Role::Plant => listen.push(endpoint),
            Role::Controller => connect.push(endpoint),
        }
    }
    Ok(Resolved {
        listen,
        listen_origin,
        connect,
        connect_origin,
        mode,
        file,
    })
}

/// Checks the endpoints against the security rules: plaintext `tcp/` only on loopback or with
/// `insecure` (warned); `tls/` only with TLS material: `--tls-dir`, or the file's
/// `transport.link.tls` with a CA, this side's certificate and `enable_mtls: true` (without
/// client certificates only with `insecure`). Returns whether TLS is used.
pub fn check_security(
    args: &ZenohArgs,
    endpoints: &[Endpoint<'_>],
    file: Option<&ConfigFile>,
) -> Result<bool, IpcError> {
    let mut tls = false;
    for ep in endpoints {
        let refuse = |why: String| IpcError::BadEndpoint {
            endpoint: ep.endpoint.to_owned(),
            origin: ep.origin.to_string(),
            why,
        };
        if let Some(path) = ep
            .endpoint
            .strip_prefix(UNIXSOCK)
            .and_then(|r| r.strip_prefix('/'))
        {
            match private_socket_dir(Path::new(path)) {
                Ok(()) => {}
                Err(why) if args.insecure => tracing::warn!(
                    endpoint = %ep.endpoint,
                    "--insecure: {why}"
                ),
                Err(why) => return Err(refuse(format!("{why}; or pass --insecure"))),
            }
            continue;
        }
        let (proto, host) = split_endpoint(ep.endpoint, ep.origin)?;
        match proto {
            "tcp" if is_loopback(host) => {
                if !args.insecure {
                    tracing::warn!(
                        endpoint = %ep.endpoint,
                        "plaintext tcp/ on loopback: every local user can connect to it as the \
                         peer (the default, a Unix socket only you can reach, or tls/ keeps them out)"
                    );
                }
            }
            "tcp" if args.insecure => {
                tracing::warn!(
                    endpoint = %ep.endpoint,
                    from = %ep.origin,
                    "--insecure: plaintext zenoh over the network; anyone who can reach it can read \
                     the state and send torques"
                );
            }
            "tcp" => {
                return Err(refuse(
                    "plaintext tcp/ is only allowed on loopback: use tls/HOST:PORT with \
                     --tls-dir DIR (make it with `plant-service certs --out DIR`), or pass \
                     --insecure"
                        .into(),
                ))
            }
            "tls" => {
                if args.tls_dir.is_none() {
                    match file {
                        Some(f) => {
                            check_file_tls(f, ep.listening, args.insecure).map_err(refuse)?
                        }
                        None => {
                            return Err(refuse(
                                "tls/ needs --tls-dir DIR (ca.pem and this side's certificate; \
                                 make them with `plant-service certs --out DIR`)"
                                    .into(),
                            ))
                        }
                    }
                }
                tls = true;
            }
            other => {
                return Err(refuse(format!(
                    "protocol {other:?} is not built in (use tcp or tls)"
                )))
            }
        }
    }
    if let Some(f) = file {
        if f.get("scouting.multicast.enabled") == Some(&serde_json::Value::Bool(true)) {
            if !args.insecure {
                return Err(IpcError::ZenohConfig {
                    file: f.path.display().to_string(),
                    why: "scouting.multicast.enabled is true: zenoh would connect to whatever \
                          peer answers on the local network, over plaintext tcp/ too; set it to \
                          false, or pass --insecure"
                        .into(),
                });
            }
            tracing::warn!(
                file = %f.path.display(),
                "--insecure: multicast scouting on; zenoh connects to any peer that answers"
            );
        }
    }
    Ok(tls)
}

/// The file's TLS settings for one tls/ endpoint (no `--tls-dir`): the reason it is refused.
fn check_file_tls(file: &ConfigFile, listening: bool, insecure: bool) -> Result<(), String> {
    let missing = |name: &str| {
        format!(
            "tls/ needs --tls-dir DIR or transport.link.tls.{name} in {}",
            file.path.display()
        )
    };
    if !file.sets_tls("root_ca_certificate") {
        return Err(missing("root_ca_certificate"));
    }
    let mutual = file.get("transport.link.tls.enable_mtls") == Some(&serde_json::Value::Bool(true));
    if !mutual {
        if !insecure {
            return Err(format!(
                "transport.link.tls.enable_mtls is not true in {}: a listener would accept peers \
                 without a certificate (set it to true, or pass --insecure)",
                file.path.display()
            ));
        }
        tracing::warn!(
            file = %file.path.display(),
            "--insecure: TLS without client certificates; anyone who can reach the listener can \
             read the state and send torques"
        );
    }
    let side = if listening { "listen" } else { "connect" };
    if listening || mutual {
        for name in [format!("{side}_certificate"), format!("{side}_private_key")] {
            if !file.sets_tls(&name) {
                return Err(missing(&name));
            }
        }
    }
    Ok(())
}

/// Paths of the TLS files for `role` in `dir`.
pub fn tls_files(dir: &Path, role: Role) -> (PathBuf, PathBuf, PathBuf) {
    (
        dir.join("ca.pem"),
        dir.join(format!("{}.pem", role.name())),
        dir.join(format!("{}-key.pem", role.name())),
    )
}

/// The zenoh configuration of one side, and its endpoints: the file (if any); our defaults
/// where it is silent (peer mode, multicast scouting off, fast connect retries, the lease);
/// the endpoints as [`resolve`]d; mutual TLS from `--tls-dir` over the file's TLS settings.
pub fn session_config(
    args: &ZenohArgs,
    run_id: &str,
    role: Role,
    lease: Duration,
) -> Result<(zenoh::Config, Resolved), IpcError> {
    let mut resolved = resolve(args, run_id, role)?;
    let endpoints = resolved.endpoints();
    let tls = check_security(args, &endpoints, resolved.file.as_ref())?;
    let all = endpoints
        .iter()
        .map(|e| e.endpoint)
        .collect::<Vec<_>>()
        .join(" ");
    drop(endpoints);
    let file = resolved.file.take();
    let sets = |key: &str| {
        file.as_ref()
            .is_some_and(|f| f.sets(&key.replace('/', ".")))
    };
    let mut config = match &file {
        Some(f) => f.config.clone(),
        None => zenoh::Config::default(),
    };
    let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
    let mut set = |key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| zerr(format!("set the zenoh option {key} = {value}"), e))
    };
    let defaults = [
        ("mode", "\"peer\"".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
        // Nothing is scouted: open() need not wait the scouting delay for it.
        ("open/return_conditions/connect_scouted", "false".to_owned()),
        // Open returns at once; connecting is retried in the background (either start
        // order), fast.
        ("connect/timeout_ms", "-1".to_owned()),
        ("connect/exit_on_failure", "false".to_owned()),
        (
            "connect/retry",
            "{ period_init_ms: 20, period_max_ms: 200, period_increase_factor: 1.5 }".to_owned(),
        ),
        (
            "transport/link/tx/lease",
            lease.as_millis().max(10).to_string(),
        ),
        ("transport/link/tx/keep_alive", "4".to_owned()),
    ];
    for (key, value) in defaults {
        if !sets(key) {
            set(key, value)?;
        }
    }
    // Always written (the flag's, the file's or the default): zenoh's own default would listen
    // on every interface.
    set("listen/endpoints", json(&resolved.listen))?;
    set("connect/endpoints", json(&resolved.connect))?;
    if tls {
        if let Some(dir) = &args.tls_dir {
            let (ca, cert, key) = tls_files(dir, role);
            for f in [&ca, &cert, &key] {
                if !f.is_file() {
                    return Err(IpcError::BadEndpoint {
                        endpoint: all,
                        origin: "--tls-dir".into(),
                        why: format!(
                            "{} is missing (make the certificates with `plant-service certs --out {}`)",
                            f.display(),
                            dir.display()
                        ),
                    });
                }
            }
            let path = |p: &PathBuf| serde_json::to_string(&p.display().to_string()).unwrap();
            set("transport/link/tls/root_ca_certificate", path(&ca))?;
            set("transport/link/tls/listen_certificate", path(&cert))?;
            set("transport/link/tls/listen_private_key", path(&key))?;
            set("transport/link/tls/connect_certificate", path(&cert))?;
            set("transport/link/tls/connect_private_key", path(&key))?;
            set("transport/link/tls/enable_mtls", "true".into())?;
            set("transport/link/tls/verify_name_on_connect", "true".into())?;
        }
    }
    resolved.file = file;
    Ok((config, resolved))
}

/// Where the accepted peer stands, from its liveliness token.
#[derive(Debug, Default)]
struct PeerTrack {
    /// The id of the first peer token seen: the one peer of this run.
    accepted: Option<String>,
    /// When it was seen (admission waits [`ADMISSION_SETTLE`] after it).
    seen_at: Option<Instant>,
    /// Its token was undeclared (the process died, left, or its link timed out).
    gone: bool,
    /// Set when our peer told us it already has a process of our role.
    refused: Option<String>,
}

/// One side of a plant↔controller link over zenoh.
pub struct ZenohLink<Tx: Pod + ZeroCopySend, Rx: Pod + ZeroCopySend> {
    session: Session,
    publisher: Publisher<'static>,
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    peers: Subscriber<FifoChannelHandler<Sample>>,
    refusals: Subscriber<FifoChannelHandler<Sample>>,
    _token: LivelinessToken,
    wait: WaitStrategy,
    run_id: String,
    role: Role,
    own_id: String,
    rx_key: String,
    tx_type: &'static str,
    rx_type: &'static str,
    track: RefCell<PeerTrack>,
    next_poll: Cell<Instant>,
    schema_checked: Cell<bool>,
    _msgs: PhantomData<(Tx, Rx)>,
}

impl<Tx: Pod + ZeroCopySend, Rx: Pod + ZeroCopySend> ZenohLink<Tx, Rx> {
    /// Opens our side of run `run_id` as `role` (the plant sends states, the controller
    /// commands).
    pub fn open(
        args: &ZenohArgs,
        run_id: &str,
        role: Role,
        wait: WaitStrategy,
        lease: Duration,
    ) -> Result<Self, IpcError> {
        let names = crate::ipc::ServiceNames::new(run_id)?;
        let (config, resolved) = session_config(args, run_id, role, lease)?;
        let (tx_key, rx_key) = match role {
            Role::Plant => (names.state, names.command),
            Role::Controller => (names.command, names.state),
        };
        let session = zenoh::open(config).wait().map_err(|e| {
            let detail = e.to_string();
            // Only the plant listens by default: a second plant of this run id finds the run
            // id's port taken, and says so as over iceoryx2 (one plant per run id).
            // (a Unix socket's listener holds a lock beside it)
            if detail.contains("Address already in use")
                || detail.contains("Unable to acquire lock")
            {
                return IpcError::RunIdTaken {
                    run_id: run_id.to_owned(),
                    role: role.name(),
                    holder: format!(
                        "a process listening on {} (its port is in use)",
                        resolved.listen.join(", ")
                    ),
                    service: tx_key.clone(),
                };
            }
            zerr("open the session", detail)
        })?;
        let peer_role = match role {
            Role::Plant => Role::Controller,
            Role::Controller => Role::Plant,
        };
        let own_id = format!("{}-{}-{}", role.name(), std::process::id(), session.zid());
        let publisher = session
            .declare_publisher(tx_key.clone())
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(|e| zerr(format!("declare the publisher {tx_key}"), e))?;
        let subscriber = session
            .declare_subscriber(rx_key.clone())
            .wait()
            .map_err(|e| zerr(format!("declare the subscriber {rx_key}"), e))?;
        let refused_key = format!("nncontrol/{run_id}/refused/{own_id}");
        let refusals = session
            .declare_subscriber(refused_key.clone())
            .wait()
            .map_err(|e| zerr(format!("declare the subscriber {refused_key}"), e))?;
        let peers_key = format!("nncontrol/{run_id}/alive/{}/*", peer_role.name());
        let peers = session
            .liveliness()
            .declare_subscriber(peers_key.clone())
            .history(true)
            .wait()
            .map_err(|e| zerr(format!("watch the liveliness of {peers_key}"), e))?;
        // Declared last: a peer that sees our token also has our subscriptions.
        let token_key = format!("nncontrol/{run_id}/alive/{}/{own_id}", role.name());
        let token = session
            .liveliness()
            .declare_token(token_key.clone())
            .wait()
            .map_err(|e| zerr(format!("declare the liveliness token {token_key}"), e))?;
        Ok(Self {
            session,
            publisher,
            subscriber,
            peers,
            refusals,
            _token: token,
            wait,
            run_id: run_id.to_owned(),
            role,
            own_id,
            rx_key,
            // SAFETY: type_name only reads the type's const name.
            tx_type: unsafe { <Tx as ZeroCopySend>::type_name() },
            // SAFETY: as above.
            rx_type: unsafe { <Rx as ZeroCopySend>::type_name() },
            track: RefCell::new(PeerTrack::default()),
            next_poll: Cell::new(Instant::now()),
            schema_checked: Cell::new(false),
            _msgs: PhantomData,
        })
    }

    /// The peer's role name.
    fn peer_name(&self) -> &'static str {
        match self.role {
            Role::Plant => "controller",
            Role::Controller => "plant",
        }
    }

    /// Takes the liveliness and refusal news in; refuses a second peer of the same role.
    fn poll_peers(&self) {
        while let Ok(Some(s)) = self.refusals.try_recv() {
            let holder = s
                .payload()
                .try_to_string()
                .map(|c| c.into_owned())
                .unwrap_or_default();
            self.track.borrow_mut().refused = Some(holder);
        }
        while let Ok(Some(s)) = self.peers.try_recv() {
            let id = s
                .key_expr()
                .as_str()
                .rsplit('/')
                .next()
                .unwrap_or_default()
                .to_owned();
            let mut t = self.track.borrow_mut();
            match (s.kind(), &t.accepted) {
                (SampleKind::Put, None) => {
                    tracing::debug!(peer = %id, "zenoh: {} token seen", self.peer_name());
                    t.accepted = Some(id);
                    t.seen_at = Some(Instant::now());
                }
                (SampleKind::Put, Some(a)) if *a != id => {
                    // <role>-<process id>-<zenoh id>, as the refused process reports it.
                    let reply = format!("{a} (accepted by {})", self.own_id);
                    tracing::warn!(
                        intruder = %id,
                        "a second {} joined run {}; refusing it",
                        self.peer_name(),
                        self.run_id
                    );
                    let key = format!("nncontrol/{}/refused/{id}", self.run_id);
                    if let Err(e) = self.session.put(key, reply).wait() {
                        tracing::debug!("could not send the refusal: {e}");
                    }
                }
                (SampleKind::Delete, Some(a)) if *a == id => t.gone = true,
                _ => {}
            }
        }
    }

    fn poll_peers_now_and_then(&self) {
        let now = Instant::now();
        if now >= self.next_poll.get() {
            self.next_poll.set(now + LIVENESS_CHECK);
            self.poll_peers();
        }
    }

    /// Checks the first message against our type name and size (see the module doc).
    fn check_schema(&self, s: &Sample, len: usize) -> Result<(), IpcError> {
        let size = std::mem::size_of::<Rx>();
        let theirs = s
            .attachment()
            .and_then(|a| a.try_to_string().ok().map(|c| c.into_owned()));
        if theirs.as_deref() == Some(self.rx_type) && len == size {
            self.schema_checked.set(true);
            return Ok(());
        }
        Err(IpcError::SchemaMismatch {
            service: self.rx_key.clone(),
            ours: self.rx_type.to_owned(),
            our_size: size,
            theirs: format!(
                "{} ({len} bytes)",
                theirs.unwrap_or_else(|| "no type name".into())
            ),
        })
    }

    /// One receive in the way of the wait strategy (at most until `deadline`).
    fn receive(&self, deadline: Instant) -> Option<Sample> {
        match self.wait {
            WaitStrategy::Event => {
                let until = deadline.min(Instant::now() + LIVENESS_CHECK);
                self.subscriber.recv_deadline(until).ok().flatten()
            }
            _ => self.subscriber.try_recv().ok().flatten(),
        }
    }
}

impl<Tx: Pod + ZeroCopySend, Rx: Pod + ZeroCopySend> Link<Tx, Rx> for ZenohLink<Tx, Rx> {
    fn transport(&self) -> TransportKind {
        TransportKind::Zenoh
    }

    fn wait_for_peer(&self, timeout: Duration, peer: &str) -> WaitOutcome<()> {
        tracing::info!(
            run_id = %self.run_id,
            id = %self.own_id,
            "waiting for the {peer} over zenoh (timeout {:.1} s)",
            timeout.as_secs_f64()
        );
        let start = Instant::now();
        loop {
            if crate::ipc::termination_requested() {
                return WaitOutcome::Interrupted;
            }
            if crate::rt::watched_child_exited() {
                return WaitOutcome::PeerDied;
            }
            self.poll_peers();
            {
                let t = self.track.borrow();
                if t.refused.is_some() {
                    return WaitOutcome::TimedOut;
                }
                let matched = self
                    .publisher
                    .matching_status()
                    .wait()
                    .map(|m| m.matching())
                    .unwrap_or(false);
                if let (Some(seen), false, true) = (t.seen_at, t.gone, matched) {
                    if seen.elapsed() >= ADMISSION_SETTLE {
                        return WaitOutcome::Message(());
                    }
                }
            }
            if start.elapsed() >= timeout {
                return WaitOutcome::TimedOut;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn send(&self, msg: Tx) -> Result<(), IpcError> {
        // zenoh takes ownership of the payload buffer: one Vec per message (see the module doc).
        self.publisher
            .put(bytemuck::bytes_of(&msg).to_vec())
            .attachment(self.tx_type)
            .wait()
            .map_err(|e| zerr("publish", e))
    }

    fn wait_for(
        &self,
        deadline: Instant,
        accept: &mut dyn FnMut(&Rx) -> bool,
    ) -> Result<WaitOutcome<Rx>, IpcError> {
        let size = std::mem::size_of::<Rx>();
        let mut polls: u32 = 0;
        loop {
            if let Some(s) = self.receive(deadline) {
                let bytes = s.payload().to_bytes();
                if !self.schema_checked.get() {
                    self.check_schema(&s, bytes.len())?;
                }
                if bytes.len() == size {
                    let m: Rx = bytemuck::pod_read_unaligned(&bytes);
                    if accept(&m) {
                        return Ok(WaitOutcome::Message(m));
                    }
                }
                continue;
            }
            self.poll_peers_now_and_then();
            if self.track.borrow().gone {
                return Ok(WaitOutcome::PeerDied);
            }
            match self.wait {
                WaitStrategy::Spin => std::hint::spin_loop(),
                WaitStrategy::SpinYield => std::thread::yield_now(),
                WaitStrategy::Event => {}
            }
            polls = polls.wrapping_add(1);
            if polls % 64 == 0 && crate::ipc::termination_requested() {
                return Ok(WaitOutcome::Interrupted);
            }
            if Instant::now() >= deadline {
                return Ok(WaitOutcome::TimedOut);
            }
        }
    }

    fn peer_dead(&self) -> bool {
        self.poll_peers();
        self.track.borrow().gone
    }

    fn refusal(&self) -> Option<IpcError> {
        self.poll_peers();
        let Some(holder) = self.track.borrow().refused.clone() else {
            // No peer came: say why if zenoh refused a TLS link meanwhile.
            let last = LAST_LINK_ERROR.lock().ok()?.clone()?;
            return Some(zerr(
                format!("connect the {} of run {}", self.peer_name(), self.run_id),
                format!(
                    "{last} (both sides need certificates from the same CA: \
                     `plant-service certs`, the same folder on both machines)"
                ),
            ));
        };
        Some(IpcError::RunIdTaken {
            run_id: self.run_id.clone(),
            role: self.role.name(),
            holder,
            service: format!("nncontrol/{}/alive/{}", self.run_id, self.role.name()),
        })
    }
}

/// The last failed link zenoh reported (see [`LinkErrorCapture`]).
static LAST_LINK_ERROR: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// A tracing layer that keeps zenoh's last report of a failed link: a refused TLS handshake is
/// only logged, at debug level, by the connecting side ("invalid peer certificate: …") and as a
/// "fatal alert" by the listening side, while the session itself just keeps retrying. The link
/// reports it when no peer arrived ([`Link::refusal`]), so a wrong certificate ends with a
/// clear error instead of a bare connect timeout. Install it with [`link_error_filter`].
pub struct LinkErrorCapture;

struct MessageText(String);

impl tracing::field::Visit for MessageText {
    fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.0 = format!("{value:?}");
        }
    }
}

impl<S: tracing::Subscriber> tracing_subscriber::Layer<S> for LinkErrorCapture {
    fn on_event(
        &self,
        event: &tracing::Event<'_>,
        _ctx: tracing_subscriber::layer::Context<'_, S>,
    ) {
        let mut text = MessageText(String::new());
        event.record(&mut text);
        if let Some(what) = describe_link_error(&text.0) {
            if let Ok(mut last) = LAST_LINK_ERROR.lock() {
                *last = Some(what);
            }
        }
    }
}

/// The zenoh events [`LinkErrorCapture`] looks at: the connection retries (debug) and the TLS
/// listener's warnings.
pub fn link_error_filter() -> tracing_subscriber::filter::Targets {
    tracing_subscriber::filter::Targets::new()
        .with_target("zenoh::net::runtime::orchestrator", tracing::Level::DEBUG)
        .with_target("zenoh_link_tls", tracing::Level::WARN)
}

/// A TLS failure in one of zenoh's link messages, without its source locations; `None` for
/// anything else (a peer not up yet is no error).
fn describe_link_error(message: &str) -> Option<String> {
    let m = message.to_lowercase();
    if !(m.contains("certificate") || m.contains("alert") || m.contains("handshake")) {
        return None;
    }
    // zenoh appends " at /path/file.rs:line" to each error in the chain.
    let mut clean = String::new();
    for part in message.split(" at /") {
        let rest = part.find(char::is_whitespace).map_or("", |i| &part[i..]);
        if clean.is_empty() {
            clean.push_str(part);
        } else {
            clean.push_str(rest.trim_start_matches(['.', ']']));
        }
    }
    let clean = clean
        .replace(". Hint: increase the system open file limit.", "")
        .replace("!.", "!");
    Some(format!(
        "TLS refused: {}",
        clean.trim().trim_end_matches('.')
    ))
}

/// Makes a CA and two certificates (plant, controller) signed by it in `dir`, each valid for
/// `hosts` (DNS names or IP addresses the peers connect to; both certificates serve as TLS
/// server and client, so either side may listen). Private keys are written with mode 0600.
pub fn write_certificates(dir: &Path, hosts: &[String]) -> Result<CertificateFiles, IpcError> {
    use rcgen::{
        BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, KeyPair,
        KeyUsagePurpose,
    };
    let cert_err = |e: rcgen::Error| zerr("make the certificates", e);
    let io = |p: &Path, e: std::io::Error| zerr(format!("write {}", p.display()), e);
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let write = |name: &str, text: &str, secret: bool| -> Result<PathBuf, IpcError> {
        use std::io::Write;
        use std::os::unix::fs::OpenOptionsExt;
        let p = dir.join(name);
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .mode(if secret { 0o600 } else { 0o644 })
            .open(&p)
            .map_err(|e| io(&p, e))?;
        f.write_all(text.as_bytes()).map_err(|e| io(&p, e))?;
        Ok(p)
    };
    let mut ca_params = CertificateParams::new(Vec::<String>::new()).map_err(cert_err)?;
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca_params
        .distinguished_name
        .push(DnType::CommonName, "nncontrol CA");
    ca_params.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::CrlSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    let ca_key = KeyPair::generate().map_err(cert_err)?;
    let ca_cert = ca_params.self_signed(&ca_key).map_err(cert_err)?;
    let ca = write("ca.pem", &ca_cert.pem(), false)?;
    let ca_key_path = write("ca-key.pem", &ca_key.serialize_pem(), true)?;
    let issue = |role: Role| -> Result<(PathBuf, PathBuf), IpcError> {
        let mut p = CertificateParams::new(hosts.to_vec()).map_err(cert_err)?;
        p.distinguished_name
            .push(DnType::CommonName, format!("nncontrol {}", role.name()));
        p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        p.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        p.use_authority_key_identifier_extension = true;
        let key = KeyPair::generate().map_err(cert_err)?;
        let cert = p.signed_by(&key, &ca_cert, &ca_key).map_err(cert_err)?;
        Ok((
            write(&format!("{}.pem", role.name()), &cert.pem(), false)?,
            write(
                &format!("{}-key.pem", role.name()),
                &key.serialize_pem(),
                true,
            )?,
        ))
    };
    let plant = issue(Role::Plant)?;
    let controller = issue(Role::Controller)?;
    Ok(CertificateFiles {
        ca,
        ca_key: ca_key_path,
        plant,
        controller,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(insecure: bool, tls: bool) -> ZenohArgs {
        ZenohArgs {
            insecure,
            tls_dir: tls.then(|| PathBuf::from("/nonexistent")),
            ..ZenohArgs::default()
        }
    }

    #[test]
    fn plaintext_only_on_loopback_or_insecure() {
        let flag = Origin::Flag("--listen");
        let ok = |a: &ZenohArgs, ep: &str| {
            let one = Endpoint {
                endpoint: ep,
                origin: &flag,
                listening: true,
            };
            check_security(a, &[one], None)
        };
        assert!(!ok(&args(false, false), "tcp/127.0.0.1:7447").unwrap());
        assert!(ok(&args(false, false), "tcp/[::1]:7447").is_ok());
        assert!(ok(&args(false, false), "tcp/localhost:7447").is_ok());
        let refused = ok(&args(false, false), "tcp/0.0.0.0:7447").unwrap_err();
        assert!(refused.to_string().contains("--insecure"), "{refused}");
        assert!(ok(&args(false, false), "tcp/192.0.2.10:7447").is_err());
        assert!(ok(&args(true, false), "tcp/192.0.2.10:7447").is_ok());
        let no_certs = ok(&args(false, false), "tls/192.0.2.10:7447").unwrap_err();
        assert!(no_certs.to_string().contains("--tls-dir"), "{no_certs}");
        assert!(ok(&args(false, true), "tls/192.0.2.10:7447").unwrap());
        assert!(ok(&args(true, false), "udp/127.0.0.1:7447").is_err());
        assert!(ok(&args(true, false), "127.0.0.1:7447").is_err());
        assert!(ok(&args(true, false), "tcp/7447").is_err());
    }

    #[test]
    fn tls_failures_are_described_without_source_locations() {
        let connect = "Unable to connect to configured peer tls/localhost:17452! Can not create a \
            new TLS link bound to DnsName(\"localhost\"): invalid peer certificate: BadSignature at \
            /root/.cargo/registry/src/x/zenoh-link-tls-1.10.2/src/unicast.rs:378.. Retry in 100ms.";
        let d = describe_link_error(connect).unwrap();
        assert!(d.contains("invalid peer certificate: BadSignature"), "{d}");
        assert!(!d.contains("/root/.cargo"), "{d}");
        let listen =
            "received fatal alert: DecryptError. Hint: increase the system open file limit.";
        assert_eq!(
            describe_link_error(listen).unwrap(),
            "TLS refused: received fatal alert: DecryptError"
        );
        let not_up = "Unable to connect to configured peer tls/localhost:1! Connection refused";
        assert_eq!(describe_link_error(not_up), None);
    }

    #[test]
    fn default_endpoints_are_loopback_and_differ_by_run_id() {
        let a = default_endpoint("run-a");
        assert!(a.starts_with("tcp/127.0.0.1:"), "{a}");
        assert_ne!(a, default_endpoint("run-b"));
        // without --insecure: a socket in the directory only this user can enter
        let private = private_endpoint("run-a").unwrap();
        // SAFETY: geteuid has no preconditions.
        let uid = unsafe { libc::geteuid() };
        assert_eq!(
            private,
            format!("unixsock-stream//tmp/nncontrol-{uid}/zenoh/run-a.sock")
        );
        let launched = ZenohArgs {
            listen: vec!["tls/0.0.0.0:7000".into()],
            tls_dir: Some("/c".into()),
            ..ZenohArgs::default()
        }
        .for_launched_controller("x")
        .unwrap();
        assert_eq!(
            launched,
            ["--connect", "tls/127.0.0.1:7000", "--tls-dir", "/c"]
        );
    }

    /// A config file in a fresh temporary folder.
    fn config_file(tag: &str, name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("nncontrol-zcfg-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    fn with_file(path: &Path) -> ZenohArgs {
        ZenohArgs {
            zenoh_config: Some(path.to_owned()),
            ..ZenohArgs::default()
        }
    }

    #[test]
    fn a_config_files_endpoints_are_kept_unless_a_flag_is_given() {
        let f = config_file(
            "keep",
            "z.json5",
            "{ mode: 'peer', listen: { endpoints: ['tcp/127.0.0.1:7001'] },
               connect: { endpoints: { peer: ['tcp/127.0.0.1:7002'], router: [] } } }",
        );
        let r = resolve(&with_file(&f), "run", Role::Plant).unwrap();
        assert_eq!(r.listen, ["tcp/127.0.0.1:7001"]);
        assert_eq!(r.connect, ["tcp/127.0.0.1:7002"]);
        assert_eq!(
            r.listen_origin.to_string(),
            format!("listen.endpoints in {}", f.display())
        );
        // A flag wins for its own key only.
        let flags = ZenohArgs {
            listen: vec!["tcp/127.0.0.1:7003".into()],
            ..with_file(&f)
        };
        let r = resolve(&flags, "run", Role::Plant).unwrap();
        assert_eq!(r.listen, ["tcp/127.0.0.1:7003"]);
        assert_eq!(r.listen_origin, Origin::Flag("--listen"));
        assert_eq!(r.connect, ["tcp/127.0.0.1:7002"]);
        // `none` empties it, whatever the file says.
        let none = ZenohArgs {
            connect: vec![NO_ENDPOINT.into()],
            ..with_file(&f)
        };
        assert!(resolve(&none, "run", Role::Plant)
            .unwrap()
            .connect
            .is_empty());
        // The session config carries the file's endpoints and its own lease, our defaults else.
        let f2 = config_file(
            "keep",
            "lease.json5",
            "{ listen: { endpoints: ['tcp/127.0.0.1:7001'] }, transport: { link: { tx: { lease: 5000 } } } }",
        );
        let (config, _) =
            session_config(&with_file(&f2), "run", Role::Plant, DEFAULT_LEASE).unwrap();
        assert_eq!(config.get_json("transport/link/tx/lease").unwrap(), "5000");
        assert_eq!(
            config.get_json("listen/endpoints").unwrap(),
            r#"["tcp/127.0.0.1:7001"]"#
        );
        assert_eq!(
            config.get_json("scouting/multicast/enabled").unwrap(),
            "false"
        );
        let _ = std::fs::remove_dir_all(f.parent().unwrap());
    }

    #[test]
    fn defaults_fill_only_what_neither_the_file_nor_a_flag_sets() {
        let f = config_file("defaults", "z.json5", "{ mode: 'peer' }");
        let plant = resolve(&with_file(&f), "run-d", Role::Plant).unwrap();
        assert_eq!(plant.listen, [private_endpoint("run-d").unwrap()]);
        assert_eq!(plant.listen_origin, Origin::RunIdDefault);
        let ctrl = resolve(&with_file(&f), "run-d", Role::Controller).unwrap();
        assert_eq!(ctrl.connect, [private_endpoint("run-d").unwrap()]);
        let insecure = ZenohArgs {
            insecure: true,
            ..ZenohArgs::default()
        };
        let old = resolve(&insecure, "run-d", Role::Plant).unwrap();
        assert_eq!(old.listen, [default_endpoint("run-d")]);
        assert!(ctrl.listen.is_empty());
        // A file that connects only: the plant does not also listen on the default.
        let c = config_file(
            "defaults",
            "c.json5",
            "{ connect: { endpoints: ['tcp/127.0.0.1:7009'] } }",
        );
        let plant = resolve(&with_file(&c), "run-d", Role::Plant).unwrap();
        assert!(plant.listen.is_empty());
        // launch: its controller connects to the file's listen endpoint and listens nowhere.
        let l = config_file(
            "defaults",
            "l.json5",
            "{ listen: { endpoints: ['tcp/0.0.0.0:7010'] } }",
        );
        let launched = with_file(&l).for_launched_controller("run-d").unwrap();
        let file = l.display().to_string();
        assert_eq!(
            launched,
            [
                "--connect",
                "tcp/127.0.0.1:7010",
                "--zenoh-config",
                &file,
                "--listen",
                "none"
            ]
        );
        let _ = std::fs::remove_dir_all(f.parent().unwrap());
    }

    #[test]
    fn a_config_file_obeys_the_security_rules() {
        let check = |text: &str| {
            let f = config_file("security", "z.json5", text);
            session_config(&with_file(&f), "run-s", Role::Plant, DEFAULT_LEASE)
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        let err = check("{ listen: { endpoints: ['tcp/192.0.2.10:7447'] } }").unwrap_err();
        assert!(err.contains("listen.endpoints in "), "{err}");
        assert!(err.contains("z.json5"), "{err}");
        assert!(
            err.contains("plaintext tcp/ is only allowed on loopback"),
            "{err}"
        );
        let err = check("{ connect: { endpoints: ['tls/192.0.2.10:7447'] } }").unwrap_err();
        assert!(
            err.contains("transport.link.tls.root_ca_certificate"),
            "{err}"
        );
        let err = check(
            "{ connect: { endpoints: ['tls/192.0.2.10:7447'] },
               transport: { link: { tls: { root_ca_certificate: '/ca.pem' } } } }",
        )
        .unwrap_err();
        assert!(err.contains("enable_mtls"), "{err}");
        let err = check(
            "{ connect: { endpoints: ['tls/192.0.2.10:7447'] },
               transport: { link: { tls: { root_ca_certificate: '/ca.pem', enable_mtls: true } } } }",
        )
        .unwrap_err();
        assert!(
            err.contains("transport.link.tls.connect_certificate"),
            "{err}"
        );
        assert!(check(
            "{ connect: { endpoints: ['tls/192.0.2.10:7447'] },
               transport: { link: { tls: { root_ca_certificate: '/ca.pem', enable_mtls: true,
                 connect_certificate: '/c.pem', connect_private_key: '/c-key.pem' } } } }",
        )
        .is_ok());
        let err = check("{ scouting: { multicast: { enabled: true } } }").unwrap_err();
        assert!(err.contains("scouting.multicast.enabled"), "{err}");
        let err = check("{ mode: 'router' }").unwrap_err();
        assert!(err.contains("mode \"router\" is not supported"), "{err}");
        let _ = std::fs::remove_dir_all(
            std::env::temp_dir().join(format!("nncontrol-zcfg-security-{}", std::process::id())),
        );
    }

    #[test]
    fn bad_config_files_are_refused_naming_the_file() {
        let err = |path: &Path| match resolve(&with_file(path), "run-b", Role::Plant) {
            Err(e @ IpcError::ZenohConfig { .. }) => e.to_string(),
            Err(other) => panic!("wrong error: {other}"),
            Ok(_) => panic!("{} was accepted", path.display()),
        };
        let missing = std::env::temp_dir().join("nncontrol-no-such-zenoh-config.json5");
        let e = err(&missing);
        assert!(
            e.contains(&missing.display().to_string()) && e.contains("cannot read"),
            "{e}"
        );
        let syntax = config_file("bad", "syntax.json5", "{ listen: { endpoints: [ }");
        let e = err(&syntax);
        assert!(
            e.contains("syntax.json5") && e.contains("not valid JSON5"),
            "{e}"
        );
        let unknown = config_file("bad", "unknown.json5", "{ listen: { endpoint: [] } }");
        let e = err(&unknown);
        assert!(
            e.contains("unknown.json5") && e.contains("zenoh refuses it"),
            "{e}"
        );
        assert!(e.contains("endpoint"), "{e}");
        let yaml = config_file("bad", "z.yaml", "mode: peer");
        assert!(err(&yaml).contains("only JSON5"));
        let _ = std::fs::remove_dir_all(syntax.parent().unwrap());
    }

    #[test]
    fn certificates_are_written_with_private_keys_unreadable_to_others() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join(format!("nncontrol-certs-{}", std::process::id()));
        let files = write_certificates(&dir, &["localhost".into(), "127.0.0.1".into()]).unwrap();
        for p in [&files.ca, &files.plant.0, &files.controller.0] {
            let text = std::fs::read_to_string(p).unwrap();
            assert!(
                text.starts_with("-----BEGIN CERTIFICATE-----"),
                "{}",
                p.display()
            );
        }
        for p in [&files.ca_key, &files.plant.1, &files.controller.1] {
            let mode = std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o600, "{}", p.display());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
