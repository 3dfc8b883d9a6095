//! zenoh as the transport between two hosts (issue 12): the same `#[repr(C)]` messages as over
//! iceoryx2, published on `nncontrol/<run id>/state` and `…/command` between two zenoh peers
//! (no router, multicast scouting off, explicit `--listen` / `--connect` endpoints).
//!
//! * **Schema**: every message carries its versioned type name (`nncontrol.StateMsg.v2`) as a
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
//! * **Security**: plaintext TCP only between loopback endpoints, or with `--insecure` (logged as
//!   a warning); otherwise `tls/…` endpoints with mutual TLS from `--tls-dir` (a CA and the two
//!   certificates made by [`write_certificates`]).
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

/// The zenoh flags `serve`, `launch` and `controller-service` share.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ZenohArgs {
    /// zenoh: an endpoint to listen on, e.g. tcp/127.0.0.1:7447 or tls/0.0.0.0:7447 (repeatable).
    /// Default: the plant listens on a loopback port derived from the run id.
    #[arg(long = "listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// zenoh: an endpoint of the peer to connect to, e.g. tls/192.0.2.10:7447 (repeatable).
    /// Default: the controller connects to the plant's default loopback port.
    #[arg(long = "connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// zenoh: a zenoh JSON5 configuration file for everything else (the flags above, the peer
    /// mode and multicast scouting off are applied on top of it).
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// zenoh: the folder made by `plant-service certs` (ca.pem, <role>.pem, <role>-key.pem):
    /// mutual TLS for tls/ endpoints.
    #[arg(long, value_name = "DIR")]
    pub tls_dir: Option<PathBuf>,
    /// zenoh: allow plaintext tcp/ endpoints that are not loopback (logs a warning): anyone on
    /// the network could then read the state and send torques.
    #[arg(long)]
    pub insecure: bool,
}

impl ZenohArgs {
    /// The flags as a command line, for the controller `launch` spawns: it connects to what the
    /// plant listens on (a wildcard address becomes loopback).
    pub fn for_launched_controller(&self, run_id: &str) -> Vec<String> {
        let mut args = Vec::new();
        let listen = if self.listen.is_empty() {
            vec![default_endpoint(run_id)]
        } else {
            self.listen.clone()
        };
        for ep in listen {
            args.push("--connect".to_owned());
            args.push(ep.replace("0.0.0.0", "127.0.0.1").replace("[::]", "[::1]"));
        }
        if let Some(f) = &self.zenoh_config {
            args.push("--zenoh-config".to_owned());
            args.push(f.display().to_string());
        }
        if let Some(d) = &self.tls_dir {
            args.push("--tls-dir".to_owned());
            args.push(d.display().to_string());
        }
        if self.insecure {
            args.push("--insecure".to_owned());
        }
        args
    }
}

/// The plant's default endpoint: a loopback TCP port derived from the run id (parallel runs
/// with different ids rarely collide; give --listen/--connect to be sure).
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
fn split_endpoint(ep: &str) -> Result<(&str, &str), IpcError> {
    let bad = || IpcError::BadEndpoint {
        endpoint: ep.to_owned(),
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

fn is_loopback(host: &str) -> bool {
    host == "localhost"
        || host
            .parse::<IpAddr>()
            .map(|ip| ip.is_loopback())
            .unwrap_or(false)
}

/// Checks the endpoints against the security rules: plaintext `tcp/` only on loopback or with
/// `insecure` (warned), `tls/` only with TLS material (`--tls-dir` or a zenoh config file).
/// Returns whether TLS is used.
pub fn check_security(args: &ZenohArgs, endpoints: &[String]) -> Result<bool, IpcError> {
    let mut tls = false;
    for ep in endpoints {
        let (proto, host) = split_endpoint(ep)?;
        match proto {
            "tcp" if is_loopback(host) => {}
            "tcp" if args.insecure => {
                tracing::warn!(
                    endpoint = %ep,
                    "--insecure: plaintext zenoh over the network; anyone who can reach it can read \
                     the state and send torques"
                );
            }
            "tcp" => {
                return Err(IpcError::BadEndpoint {
                    endpoint: ep.clone(),
                    why: "plaintext tcp/ is only allowed on loopback: use tls/HOST:PORT with \
                          --tls-dir DIR (make it with `plant-service certs --out DIR`), or pass \
                          --insecure"
                        .into(),
                })
            }
            "tls" => {
                if args.tls_dir.is_none() && args.zenoh_config.is_none() {
                    return Err(IpcError::BadEndpoint {
                        endpoint: ep.clone(),
                        why: "tls/ needs --tls-dir DIR (ca.pem and this side's certificate; make \
                              them with `plant-service certs --out DIR`)"
                            .into(),
                    });
                }
                tls = true;
            }
            other => {
                return Err(IpcError::BadEndpoint {
                    endpoint: ep.clone(),
                    why: format!("protocol {other:?} is not built in (use tcp or tls)"),
                })
            }
        }
    }
    Ok(tls)
}

/// Paths of the TLS files for `role` in `dir`.
pub fn tls_files(dir: &Path, role: Role) -> (PathBuf, PathBuf, PathBuf) {
    (
        dir.join("ca.pem"),
        dir.join(format!("{}.pem", role.name())),
        dir.join(format!("{}-key.pem", role.name())),
    )
}

/// The zenoh configuration of one side: the file (if any), then peer mode, multicast scouting
/// off, our endpoints, the lease, and mutual TLS from `--tls-dir`.
pub fn session_config(
    args: &ZenohArgs,
    run_id: &str,
    role: Role,
    lease: Duration,
) -> Result<zenoh::Config, IpcError> {
    let (mut listen, mut connect) = (args.listen.clone(), args.connect.clone());
    if listen.is_empty() && connect.is_empty() {
        match role {
            Role::Plant => listen.push(default_endpoint(run_id)),
            Role::Controller => connect.push(default_endpoint(run_id)),
        }
    }
    let all: Vec<String> = listen.iter().chain(connect.iter()).cloned().collect();
    let tls = check_security(args, &all)?;
    let mut config = match &args.zenoh_config {
        Some(f) => zenoh::Config::from_file(f)
            .map_err(|e| zerr(format!("read the zenoh config {}", f.display()), e))?,
        None => zenoh::Config::default(),
    };
    let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
    let mut set = |key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| zerr(format!("set the zenoh option {key} = {value}"), e))
    };
    set("mode", "\"peer\"".into())?;
    set("scouting/multicast/enabled", "false".into())?;
    // Nothing is scouted: open() need not wait the scouting delay for it.
    set("open/return_conditions/connect_scouted", "false".into())?;
    // Explicit endpoints only: zenoh's default would listen on every interface.
    set("listen/endpoints", json(&listen))?;
    set("connect/endpoints", json(&connect))?;
    // Open returns at once; connecting is retried in the background (either start order), fast.
    set("connect/timeout_ms", "-1".into())?;
    set("connect/exit_on_failure", "false".into())?;
    set(
        "connect/retry",
        "{ period_init_ms: 20, period_max_ms: 200, period_increase_factor: 1.5 }".into(),
    )?;
    set(
        "transport/link/tx/lease",
        lease.as_millis().max(10).to_string(),
    )?;
    set("transport/link/tx/keep_alive", "4".into())?;
    if tls {
        if let Some(dir) = &args.tls_dir {
            let (ca, cert, key) = tls_files(dir, role);
            for f in [&ca, &cert, &key] {
                if !f.is_file() {
                    return Err(IpcError::BadEndpoint {
                        endpoint: all.join(" "),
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
    Ok(config)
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
        let config = session_config(args, run_id, role, lease)?;
        let (tx_key, rx_key) = match role {
            Role::Plant => (names.state, names.command),
            Role::Controller => (names.command, names.state),
        };
        let session = zenoh::open(config).wait().map_err(|e| {
            let detail = e.to_string();
            // Only the plant listens by default: a second plant of this run id finds the run
            // id's port taken, and says so as over iceoryx2 (one plant per run id).
            if detail.contains("Address already in use") {
                let endpoints = if args.listen.is_empty() {
                    vec![default_endpoint(run_id)]
                } else {
                    args.listen.clone()
                };
                return IpcError::RunIdTaken {
                    run_id: run_id.to_owned(),
                    role: role.name(),
                    holder: format!(
                        "a process listening on {} (its port is in use)",
                        endpoints.join(", ")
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

/// Files [`write_certificates`] made.
#[derive(Debug, Clone)]
pub struct CertificateFiles {
    pub ca: PathBuf,
    pub ca_key: PathBuf,
    pub plant: (PathBuf, PathBuf),
    pub controller: (PathBuf, PathBuf),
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
        let ok = |a: &ZenohArgs, ep: &str| check_security(a, &[ep.to_owned()]);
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
        let launched = ZenohArgs {
            listen: vec!["tls/0.0.0.0:7000".into()],
            tls_dir: Some("/c".into()),
            ..ZenohArgs::default()
        }
        .for_launched_controller("x");
        assert_eq!(
            launched,
            ["--connect", "tls/127.0.0.1:7000", "--tls-dir", "/c"]
        );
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
