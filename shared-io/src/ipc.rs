//! The iceoryx2 link between the plant and the controller process.
//!
//! Per run id there are four services: `nncontrol/<run_id>/state` and
//! `nncontrol/<run_id>/command` (publish-subscribe), and `…/state_event`, `…/command_event`
//! (event, used by the `event` wait strategy to block instead of polling). Both sides open them
//! with the same settings via `open_or_create`, so either may start first.
//!
//! Liveness: while waiting, a side checks every [`LIVENESS_CHECK`] whether the peer's node is
//! dead (iceoryx2 dead-node detection: the process holding it is gone, e.g. `kill -9`) or has
//! left (its ports are gone), and gives up after the caller's timeout. Detection only looks: the
//! dead peer's resources are removed when this process's node is dropped, after its outputs are
//! written, and by the next start. Opening a run first repairs what a process killed during
//! start-up left half-created ([`crate::stale`]), so a restart with the same run id works without
//! touching /dev/shm by hand.
//!
//! Ownership: every publish-subscribe service allows one publisher and one subscriber, so a run
//! id has exactly one plant and one controller; a second one is refused with
//! [`IpcError::RunIdTaken`] naming the process that holds the run id.

use crate::messages::{CommandMsg, StateMsg};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventService;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubService;
use iceoryx2::waitset::{WaitSet, WaitSetGuard, WaitSetRunResult};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

pub use crate::service_flavour::Svc;

/// How often a waiting side checks the peer's liveness.
pub const LIVENESS_CHECK: Duration = Duration::from_millis(5);

/// How a side waits for the peer's message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WaitStrategy {
    /// Busy polling: lowest latency, one core busy per process.
    #[default]
    Spin,
    /// Polling with `sched_yield` between polls: shares the core with other runnable threads.
    /// When a yield shows that other work holds the cores ([`crate::contention`]), the wait
    /// blocks on the event service instead (the sender always notifies), so a busy machine
    /// slows the loop down instead of stalling it.
    SpinYield,
    /// Event-driven: the sender notifies an iceoryx2 event service; the receiver blocks in a
    /// WaitSet until notified (or a timeout).
    Event,
}

impl WaitStrategy {
    pub fn code(self) -> u32 {
        match self {
            WaitStrategy::Spin => 0,
            WaitStrategy::SpinYield => 1,
            WaitStrategy::Event => 2,
        }
    }
    pub fn from_code(c: u32) -> Option<Self> {
        match c {
            0 => Some(WaitStrategy::Spin),
            1 => Some(WaitStrategy::SpinYield),
            2 => Some(WaitStrategy::Event),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            WaitStrategy::Spin => "spin",
            WaitStrategy::SpinYield => "spin-yield",
            WaitStrategy::Event => "event",
        }
    }
}

impl std::str::FromStr for WaitStrategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "spin" => Ok(WaitStrategy::Spin),
            "spin-yield" => Ok(WaitStrategy::SpinYield),
            "event" => Ok(WaitStrategy::Event),
            other => Err(format!(
                "unknown wait strategy {other:?} (expected spin, spin-yield or event)"
            )),
        }
    }
}

/// Errors of the link.
#[derive(Debug, Error)]
pub enum IpcError {
    #[error("invalid run id {0:?}: use ASCII letters, digits, '_' or '-' (at most 64)")]
    InvalidRunId(String),
    #[error(
        "schema version mismatch on service {service}: this binary uses {ours} ({our_size} bytes), \
         the running peer uses {theirs}; rebuild both binaries from the same version"
    )]
    SchemaMismatch {
        service: String,
        ours: String,
        our_size: usize,
        theirs: String,
    },
    #[error("iceoryx2 failed to {what}: {detail}")]
    Iceoryx { what: String, detail: String },
    #[error(
        "run id {run_id} already has a {role}: {holder} holds {service}; a run id has exactly one \
         plant and one controller (stop that process or choose another --run-id)"
    )]
    RunIdTaken {
        run_id: String,
        role: &'static str,
        holder: String,
        service: String,
    },
    #[error(
        "iceoryx2 service {service} stays half-created (left by a process that died while creating \
         it) and could not be repaired: {detail}"
    )]
    StaleService { service: String, detail: String },
    #[error("iceoryx2 was interrupted by a signal while opening {service}: {detail}")]
    OpenInterrupted { service: String, detail: String },
    #[error("socket transport failed to {what}: {detail}")]
    Socket { what: String, detail: String },
    #[error("zenoh failed to {what}: {detail}")]
    Zenoh { what: String, detail: String },
    #[error("zenoh endpoint {endpoint:?} (from {origin}) refused: {why}")]
    BadEndpoint {
        endpoint: String,
        /// Where it was given: `--listen`, `listen.endpoints in FILE`, the run id's default.
        origin: String,
        why: String,
    },
    #[error("zenoh config file {file}: {why}")]
    ZenohConfig { file: String, why: String },
    /// This user's iceoryx2 namespace cannot be used (another user's file in it, …).
    #[error(transparent)]
    Namespace(#[from] crate::ipc_namespace::NamespaceError),
}

fn iox(what: impl Into<String>, e: impl Debug) -> IpcError {
    IpcError::Iceoryx {
        what: what.into(),
        detail: format!("{e:?}"),
    }
}

/// Which side of the link this process is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Plant,
    Controller,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
        }
    }
}

/// How often opening a run is tried: a service still in creation makes each attempt wait
/// iceoryx2's creation timeout (1 s). One left by a dead process is removed before the second
/// attempt; one a live process is still creating (stopped, or slowed by fsyncs under load) gets
/// the remaining attempts.
pub const OPEN_ATTEMPTS: u32 = 10;

/// The service names of a run.
#[derive(Debug, Clone)]
pub struct ServiceNames {
    pub state: String,
    pub command: String,
    pub state_event: String,
    pub command_event: String,
}

impl ServiceNames {
    pub fn new(run_id: &str) -> Result<Self, IpcError> {
        if run_id.is_empty()
            || run_id.len() > 64
            || !run_id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(IpcError::InvalidRunId(run_id.to_owned()));
        }
        Ok(Self {
            state: format!("nncontrol/{run_id}/state"),
            command: format!("nncontrol/{run_id}/command"),
            state_event: format!("nncontrol/{run_id}/state_event"),
            command_event: format!("nncontrol/{run_id}/command_event"),
        })
    }

    /// The four services as the repair sees them.
    pub fn services(&self) -> [crate::stale::RunService; 4] {
        use crate::stale::RunService;
        let ps = |n: &String| RunService {
            name: n.clone(),
            pattern: MessagingPattern::PublishSubscribe,
        };
        let ev = |n: &String| RunService {
            name: n.clone(),
            pattern: MessagingPattern::Event,
        };
        [
            ps(&self.state),
            ps(&self.command),
            ev(&self.state_event),
            ev(&self.command_event),
        ]
    }

    /// The run id these names were made from.
    pub fn run_id(&self) -> &str {
        self.state
            .strip_prefix("nncontrol/")
            .and_then(|s| s.strip_suffix("/state"))
            .unwrap_or(&self.state)
    }
}

/// True once SIGINT or SIGTERM was received (iceoryx2's handler, installed with the node).
/// Sticky: stays true once seen.
pub fn termination_requested() -> bool {
    use std::sync::atomic::{AtomicBool, Ordering};
    static SEEN: AtomicBool = AtomicBool::new(false);
    if SEEN.load(Ordering::Relaxed) {
        return true;
    }
    if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
        SEEN.store(true, Ordering::Relaxed);
        return true;
    }
    false
}

/// Creates this process's node (which installs the SIGINT/SIGTERM handler; iceoryx2 removes the
/// resources of dead nodes of crashed processes on creation) and starts loading the plot's font.
pub fn create_node(name: &str) -> Result<Node<Svc>, IpcError> {
    // This user's namespace (crate::ipc_namespace); iceoryx2 cleans up no dead node inside its
    // own calls there (its cleanup can wait without a bound): the cleanup runs on a helper
    // thread instead, through a node of its own; if it hangs there, it hangs alone and ends
    // with the process. This run's own services are repaired by `Endpoint::open`.
    let config = crate::ipc_namespace::iceoryx2_config()?;
    crate::ipc_namespace::defend_shared_memory()?;
    bounded_cleanup(Duration::ZERO, cleanup_all_dead_nodes);
    let node = NodeBuilder::new()
        .config(config)
        .name(&NodeName::new(name).map_err(|e| iox("name the node", e))?)
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<Svc>()
        .map_err(|e| iox("create the node", e))?;
    // iceoryx2 creates the node counter world-writable
    crate::ipc_namespace::defend_shared_memory()?;
    // Installs iceoryx2's SIGINT/SIGTERM handler now (it is otherwise installed lazily), so
    // Ctrl-C ends the run cleanly instead of killing the process mid-write.
    let _ = termination_requested();
    crate::plot::warm_up_fonts();
    Ok(node)
}

/// What a plant or controller process tells the host about itself through its iceoryx2 node
/// name, so that `plant-service list` can show the co-simulations running here from iceoryx2's
/// own discovery (no registry file to go stale: a node of a killed process shows as dead).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeLabel {
    /// `plant` or `controller`.
    pub role: String,
    pub pid: u32,
    pub run_id: String,
    /// `lockstep` or `realtime`.
    pub mode: String,
    /// The scenario's name (cut to fit iceoryx2's 128-byte node names).
    pub scenario: String,
}

impl NodeLabel {
    const PREFIX: &'static str = "nncontrol ";

    /// The node name: `nncontrol <role> pid=<pid> run=<run id> mode=<mode> scenario=<name>`.
    pub fn node_name(&self) -> String {
        let mut s = format!(
            "{}{} pid={} run={} mode={} scenario={}",
            Self::PREFIX,
            self.role,
            self.pid,
            self.run_id,
            self.mode,
            self.scenario
        );
        let max = iceoryx2::prelude::NodeName::max_len();
        if s.len() > max {
            let mut cut = max;
            while !s.is_char_boundary(cut) {
                cut -= 1;
            }
            s.truncate(cut);
        }
        s
    }

    /// Reads a name [`NodeLabel::node_name`] wrote; `None` for any other node.
    pub fn parse(name: &str) -> Option<Self> {
        let rest = name.strip_prefix(Self::PREFIX)?;
        let (role, rest) = rest.split_once(' ')?;
        fn field<'a>(rest: &'a str, key: &str) -> Option<(&'a str, &'a str)> {
            let rest = rest.strip_prefix(key)?.strip_prefix('=')?;
            Some(rest.split_once(' ').unwrap_or((rest, "")))
        }
        let (pid, rest) = field(rest, "pid")?;
        let (run_id, rest) = field(rest, "run")?;
        let (mode, rest) = field(rest, "mode")?;
        let scenario = rest.strip_prefix("scenario=")?.to_owned();
        Some(NodeLabel {
            role: role.to_owned(),
            pid: pid.parse().ok()?,
            run_id: run_id.to_owned(),
            mode: mode.to_owned(),
            scenario,
        })
    }
}

/// The node name of this process's `role` in `run_id` (see [`NodeLabel`]).
pub fn node_label(role: &str, scenario: &shared_types::config::Scenario, run_id: &str) -> String {
    let mode = match scenario.run.mode {
        shared_types::config::TimingMode::Lockstep => "lockstep",
        shared_types::config::TimingMode::Realtime => "realtime",
    };
    NodeLabel {
        role: role.to_owned(),
        pid: std::process::id(),
        run_id: run_id.to_owned(),
        mode: mode.to_owned(),
        scenario: scenario.name.clone(),
    }
    .node_name()
}

/// One process of a co-simulation found on this host.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ListedNode {
    pub label: NodeLabel,
    /// False for the node of a process that died without removing it.
    pub alive: bool,
}

/// The plant and controller processes of this host's co-simulations over iceoryx2, from
/// iceoryx2's node discovery, sorted by run id and role.
pub fn list_nodes() -> Result<Vec<ListedNode>, IpcError> {
    use iceoryx2::node::NodeView;
    let mut found = Vec::new();
    Node::<Svc>::list(crate::ipc_namespace::iceoryx2_config()?, |state| {
        let (details, alive) = match &state {
            NodeState::Alive(v) => (v.details(), true),
            NodeState::Dead(v) => (v.details(), false),
            _ => return CallbackProgression::Continue,
        };
        if let Some(label) = details
            .as_ref()
            .and_then(|d| NodeLabel::parse(d.name().as_str()))
        {
            found.push(ListedNode { label, alive });
        }
        CallbackProgression::Continue
    })
    .map_err(|e| iox("list the nodes", e))?;
    found.sort_by(|a, b| {
        (&a.label.run_id, &a.label.role, a.label.pid).cmp(&(
            &b.label.run_id,
            &b.label.role,
            b.label.pid,
        ))
    });
    Ok(found)
}

/// How long opening a run waits for a dead-node cleanup before going on without it.
const CLEANUP_WAIT: Duration = Duration::from_millis(300);
/// Clears its flag when dropped.
struct ClearOnDrop(Arc<AtomicBool>);

impl Drop for ClearOnDrop {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

/// How often [`Endpoint::wait_for_peer`] starts a cleanup of a dead peer's ports.
const PEER_CLEANUP_INTERVAL: Duration = Duration::from_millis(100);

/// The one way every dead-node cleanup runs: `cleanup` on a helper thread, with a node of its
/// own, waited for at most `wait` (not at all for `Duration::ZERO`). iceoryx2 0.10 can wait
/// without a bound inside a cleanup (see [`create_node`]); such a cleanup is left running
/// alone and ends with the process, so no start is ever held up longer than `wait`.
fn bounded_cleanup(wait: Duration, cleanup: impl FnOnce(&Node<Svc>) + Send + 'static) {
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    let spawned = std::thread::Builder::new()
        .name("iceoryx2-cleanup".into())
        .spawn(move || {
            if let Some(node) = cleanup_node() {
                // what would make the cleanup wait forever goes first
                crate::stale::remove_abandoned_dynamic_configs(
                    node.config(),
                    crate::stale::ABANDONED_AFTER,
                );
                cleanup(&node);
            }
            // The receiver is gone when nobody waits (any more): nothing to tell.
            let _ = done_tx.send(());
        });
    match spawned {
        Err(e) => tracing::debug!("no dead-node cleanup thread: {e}"),
        Ok(_) if wait.is_zero() => {}
        Ok(_) => {
            if done_rx.recv_timeout(wait).is_err() {
                tracing::debug!(
                    "dead-node cleanup still waiting on a resource a crashed process left half-created; going on without it"
                );
            }
        }
    }
}

/// Removes the resources of every dead node (of any run) that can be removed.
fn cleanup_all_dead_nodes(node: &Node<Svc>) {
    let state = node.try_cleanup_dead_nodes();
    tracing::debug!(
        cleaned = state.cleanups,
        failed = state.failed_cleanups,
        "dead-node cleanup on the helper thread"
    );
}

/// A node for cleanups only (no signal handling, no cleanup of its own).
fn cleanup_node() -> Option<Node<Svc>> {
    NodeBuilder::new()
        .config(crate::ipc_namespace::iceoryx2_config().ok()?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .ok()
}

/// Opens (or creates) a publish-subscribe service with the settings both sides must share.
/// Public so that tools and tests open services exactly as the binaries do.
pub fn open_pubsub<T: Debug + ZeroCopySend>(
    node: &Node<Svc>,
    name: &str,
) -> Result<PubSubService<Svc, T, ()>, IpcError> {
    use iceoryx2::service::builder::publish_subscribe::{
        PublishSubscribeOpenError as OpenErr, PublishSubscribeOpenOrCreateError as Err,
    };
    let service_name =
        ServiceName::new(name).map_err(|e| iox(format!("name service {name}"), e))?;
    let result = node
        .service_builder(&service_name)
        .publish_subscribe::<T>()
        // One plant and one controller per run id: a second one is refused (RunIdTaken).
        .max_publishers(1)
        .max_subscribers(1)
        .max_nodes(4)
        .history_size(0)
        // Deep enough to ride out a 256-period stall of the receiver (seen on shared VMs)
        // without dropping states: a late controller then answers stale states, which the
        // plant counts, instead of silently skipping some.
        .subscriber_max_buffer_size(256)
        .enable_safe_overflow(true)
        .open_or_create();
    match result {
        Ok(s) => Ok(s),
        Err(Err::PublishSubscribeOpenError(OpenErr::IncompatibleTypes)) => {
            Err(IpcError::SchemaMismatch {
                service: name.to_owned(),
                // SAFETY: type_name only reads the type's const name.
                ours: unsafe { <T as ZeroCopySend>::type_name() }.to_owned(),
                our_size: std::mem::size_of::<T>(),
                theirs: existing_payload(&service_name),
            })
        }
        Err(e) => Err(open_error(name, e)),
    }
}

/// A service that hangs in creation (or is left corrupted) is the repairable kind.
fn open_error(name: &str, e: impl Debug) -> IpcError {
    let detail = format!("{e:?}");
    if ["HangsInCreation", "CorruptedState", "MarkedForDestruction"]
        .iter()
        .any(|k| detail.contains(k))
    {
        IpcError::StaleService {
            service: name.to_owned(),
            detail,
        }
    } else if detail.contains("Interrupt") {
        // EINTR, e.g. from a SIGSTOP/SIGCONT while creating the service: retried unless a
        // termination was requested.
        IpcError::OpenInterrupted {
            service: name.to_owned(),
            detail,
        }
    } else {
        iox(format!("open service {name}"), detail)
    }
}

/// Who holds a port of `service` that this node cannot get: the live nodes attached to it.
fn holders(
    node: &Node<Svc>,
    service: &impl iceoryx2::service::port_factory::PortFactory<Service = Svc>,
    role: Role,
) -> Option<String> {
    use iceoryx2::node::NodeView;
    let own = node.id().value();
    let mut found = Vec::new();
    let _ = service.nodes(|state| {
        if let NodeState::Alive(v) = state {
            if v.id().value() != own {
                let name = v
                    .details()
                    .as_ref()
                    .map_or_else(|| "?".to_owned(), |d| d.name().as_str().to_owned());
                found.extend(slot_holder(&name, role));
            }
        }
        CallbackProgression::Continue
    });
    (!found.is_empty()).then(|| found.join(", "))
}

/// The live node `name` as the holder of a `role` port of a run, or None if it cannot be one:
/// the only other port on a service is the peer's, so a node labelled with the other role is
/// the peer, not the holder of this side's port (which then belongs to a dead process).
fn slot_holder(name: &str, role: Role) -> Option<String> {
    match NodeLabel::parse(name) {
        Some(l) if l.role == role.name() => Some(format!(
            "{} process {} (scenario {})",
            l.role, l.pid, l.scenario
        )),
        Some(_) => None,
        None => Some(format!("process {name}")),
    }
}

/// Describes the payload type of an existing service (to explain a mismatch).
fn existing_payload(name: &ServiceName) -> String {
    use iceoryx2::service::Service as _;
    let Ok(config) = crate::ipc_namespace::iceoryx2_config() else {
        return "an unreadable service".to_owned();
    };
    match Svc::details(name, config, MessagingPattern::PublishSubscribe) {
        Ok(Some(d)) => {
            let p = &d
                .static_details
                .publish_subscribe()
                .message_type_details()
                .payload;
            format!("{} ({} bytes)", p.type_name(), p.size())
        }
        Ok(None) => "a service that has disappeared".to_owned(),
        Err(e) => format!("an unreadable service ({e:?})"),
    }
}

fn open_event(node: &Node<Svc>, name: &str) -> Result<EventService<Svc>, IpcError> {
    let service_name =
        ServiceName::new(name).map_err(|e| iox(format!("name service {name}"), e))?;
    node.service_builder(&service_name)
        .event()
        .max_notifiers(2)
        .max_listeners(2)
        .max_nodes(4)
        .open_or_create()
        .map_err(|e| open_error(name, e))
}

/// What a wait ended with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WaitOutcome<T> {
    /// An accepted message.
    Message(T),
    /// Nothing accepted before the deadline, peer still alive.
    TimedOut,
    /// The peer's process died (dead node detected).
    PeerDied,
    /// The peer closed its ports.
    PeerLeft,
    /// SIGINT/SIGTERM received.
    Interrupted,
}

/// One side of the link: publishes `Tx`, subscribes to `Rx`.
pub struct Endpoint<
    Tx: Debug + ZeroCopySend + Copy + 'static,
    Rx: Debug + ZeroCopySend + Copy + 'static,
> {
    pub names: ServiceNames,
    pub wait: WaitStrategy,
    tx_service: PubSubService<Svc, Tx, ()>,
    rx_service: PubSubService<Svc, Rx, ()>,
    tx_event: EventService<Svc>,
    /// Kept open for the life of the endpoint (its listener is the one used).
    #[allow(dead_code)]
    rx_event: EventService<Svc>,
    publisher: Publisher<Svc, Tx, ()>,
    subscriber: Subscriber<Svc, Rx, ()>,
    notifier: Notifier<Svc>,
    listener: Listener<Svc>,
    /// `spin-yield`: whether the cores were seen busy recently.
    contention: crate::contention::Contention,
}

/// The plant's endpoint.
pub type PlantEndpoint = Endpoint<StateMsg, CommandMsg>;
/// The controller's endpoint.
pub type ControllerEndpoint = Endpoint<CommandMsg, StateMsg>;

/// A WaitSet with the endpoint's listener attached (used by the `event` strategy). Create it
/// with [`Endpoint::event_waiter`] and keep it next to the endpoint.
pub struct EventWaiter<'a> {
    waitset: &'a WaitSet<Svc>,
    guard: Option<WaitSetGuard<'a, 'a, Svc>>,
}

impl<Tx: Debug + ZeroCopySend + Copy + 'static, Rx: Debug + ZeroCopySend + Copy + 'static>
    Endpoint<Tx, Rx>
{
    /// Opens the run: repairs what a process killed during start-up left half-created, then
    /// opens the services and ports, at most [`OPEN_ATTEMPTS`] times.
    #[allow(clippy::too_many_arguments)]
    fn open(
        node: &Node<Svc>,
        role: Role,
        names: ServiceNames,
        tx: &str,
        rx: &str,
        tx_ev: &str,
        rx_ev: &str,
        wait: WaitStrategy,
    ) -> Result<Self, IpcError> {
        let services = names.services();
        // the repair and the opens below can wait on what a killed creator left (see
        // `AbandonedSweeper`); sweeping beside them bounds that wait
        let _sweeper = crate::stale::AbandonedSweeper::start();
        let mut attempt = 1;
        loop {
            let repaired = crate::stale::repair(node, &services);
            if !repaired.is_empty() {
                tracing::info!(
                    run_id = names.run_id(),
                    services = ?repaired.services,
                    dead_node_tags = repaired.dead_node_tags,
                    "removed what a process killed during start-up left half-created"
                );
            }
            if attempt == 1 || !repaired.is_empty() {
                let services = services.clone();
                bounded_cleanup(CLEANUP_WAIT, move |n| {
                    crate::stale::cleanup_dead_nodes(n, &services)
                });
            }
            match Self::open_once(node, role, names.clone(), tx, rx, tx_ev, rx_ev, wait) {
                Err(IpcError::StaleService { service, .. }) if attempt < OPEN_ATTEMPTS => {
                    tracing::info!(%service, attempt, "service hangs in creation; repairing and retrying");
                    attempt += 1;
                }
                Err(IpcError::OpenInterrupted { service, .. })
                    if attempt < OPEN_ATTEMPTS && !termination_requested() =>
                {
                    tracing::info!(%service, attempt, "opening was interrupted by a signal; retrying");
                    attempt += 1;
                }
                other => return other,
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn open_once(
        node: &Node<Svc>,
        role: Role,
        names: ServiceNames,
        tx: &str,
        rx: &str,
        tx_ev: &str,
        rx_ev: &str,
        wait: WaitStrategy,
    ) -> Result<Self, IpcError> {
        use iceoryx2::port::publisher::PublisherCreateError as PubErr;
        use iceoryx2::port::subscriber::SubscriberCreateError as SubErr;
        let tx_service = open_pubsub::<Tx>(node, tx)?;
        let rx_service = open_pubsub::<Rx>(node, rx)?;
        let tx_event = open_event(node, tx_ev)?;
        let rx_event = open_event(node, rx_ev)?;
        let taken = |service: &str, holder: Option<String>| IpcError::RunIdTaken {
            run_id: names.run_id().to_owned(),
            role: role.name(),
            holder: holder.unwrap_or_else(|| {
                "a process that died without its resources being removable".to_owned()
            }),
            service: service.to_owned(),
        };
        // A port left by a dead holder is removed with it; a live holder keeps the run id.
        let publisher = match tx_service.publisher_builder().create() {
            Err(PubErr::ExceedsMaxSupportedPublishers)
                if holders(node, &tx_service, role).is_none() =>
            {
                bounded_cleanup(CLEANUP_WAIT, cleanup_all_dead_nodes);
                tx_service.publisher_builder().create()
            }
            r => r,
        }
        .map_err(|e| match e {
            PubErr::ExceedsMaxSupportedPublishers => taken(tx, holders(node, &tx_service, role)),
            e => iox(format!("create a publisher on {tx}"), e),
        })?;
        let subscriber = match rx_service.subscriber_builder().create() {
            Err(SubErr::ExceedsMaxSupportedSubscribers)
                if holders(node, &rx_service, role).is_none() =>
            {
                bounded_cleanup(CLEANUP_WAIT, cleanup_all_dead_nodes);
                rx_service.subscriber_builder().create()
            }
            r => r,
        }
        .map_err(|e| match e {
            SubErr::ExceedsMaxSupportedSubscribers => taken(rx, holders(node, &rx_service, role)),
            e => iox(format!("create a subscriber on {rx}"), e),
        })?;
        let notifier = tx_event
            .notifier_builder()
            .create()
            .map_err(|e| iox(format!("create a notifier on {tx_ev}"), e))?;
        let listener = rx_event
            .listener_builder()
            .create()
            .map_err(|e| iox(format!("create a listener on {rx_ev}"), e))?;
        Ok(Self {
            names,
            wait,
            tx_service,
            rx_service,
            tx_event,
            rx_event,
            publisher,
            subscriber,
            notifier,
            listener,
            contention: crate::contention::Contention::new(),
        })
    }

    /// The WaitSet for the `event` strategy (a no-op holder for the others).
    pub fn event_waiter<'a>(
        &'a self,
        waitset: &'a WaitSet<Svc>,
    ) -> Result<EventWaiter<'a>, IpcError> {
        // spin-yield blocks on the same WaitSet when the cores are busy
        let guard = if self.wait != WaitStrategy::Spin {
            Some(
                waitset
                    .attach_notification(&self.listener)
                    .map_err(|e| iox("attach the listener to a WaitSet", e))?,
            )
        } else {
            None
        };
        Ok(EventWaiter { waitset, guard })
    }

    /// The peer's publisher and subscriber are connected (and its listener, for `event`).
    pub fn peer_present(&self) -> bool {
        let tx = self.tx_service.dynamic_config();
        let rx = self.rx_service.dynamic_config();
        tx.number_of_subscribers() >= 1
            && rx.number_of_publishers() >= 1
            && (self.wait == WaitStrategy::Spin
                || self.tx_event.dynamic_config().number_of_listeners() >= 1)
    }

    /// The peer closed its publisher (clean exit).
    pub fn peer_left(&self) -> bool {
        self.rx_service.dynamic_config().number_of_publishers() == 0
    }

    /// Some node attached to our services is dead (its process is gone). Only looks: the
    /// cleanup (file removals with fsyncs, tens of ms) is left to the end of the run, after the
    /// outputs are written, so the safe torque is never delayed by it.
    pub fn peer_dead(&self) -> bool {
        let mut dead = false;
        let _ = self.rx_service.nodes(|state| {
            if let NodeState::Dead(_) = state {
                dead = true;
                return CallbackProgression::Stop;
            }
            CallbackProgression::Continue
        });
        dead
    }

    /// Waits until the peer is connected, logging what it waits for every 2 s. Returns the
    /// outcome `Message(())` when connected.
    pub fn wait_for_peer(&self, timeout: Duration, peer: &str) -> WaitOutcome<()> {
        let start = Instant::now();
        let mut last_log = start;
        tracing::info!(
            state = %self.names.state,
            command = %self.names.command,
            "waiting for the {peer} (timeout {:.1} s)",
            timeout.as_secs_f64()
        );
        // one cleanup at a time, on a helper thread: iceoryx2's cleanup can wait without a
        // bound (see `create_node`), and this thread must keep its timeout
        let cleaning = Arc::new(AtomicBool::new(false));
        let mut last_try: Option<Instant> = None;
        let mut sweeper = None;
        loop {
            if self.peer_dead() {
                // Ports of a crashed earlier run are no peer: remove them (before the run, so
                // the file removals cost nothing that matters) and keep waiting.
                // frees a cleanup stuck on what a killed creator left
                sweeper.get_or_insert_with(crate::stale::AbandonedSweeper::start);
                if last_try.is_none_or(|t| t.elapsed() >= PEER_CLEANUP_INTERVAL) {
                    last_try = Some(Instant::now());
                    if !cleaning.swap(true, Ordering::AcqRel) {
                        // cleared when the cleanup ends or is dropped unrun (no thread, no node)
                        let done = ClearOnDrop(Arc::clone(&cleaning));
                        bounded_cleanup(Duration::ZERO, move |n| {
                            let _done = done;
                            cleanup_all_dead_nodes(n);
                        });
                    }
                }
            } else if self.peer_present() {
                return WaitOutcome::Message(());
            }
            if termination_requested() {
                return WaitOutcome::Interrupted;
            }
            if crate::rt::watched_child_exited() {
                return WaitOutcome::PeerDied;
            }
            if start.elapsed() >= timeout {
                return WaitOutcome::TimedOut;
            }
            if last_log.elapsed() >= Duration::from_secs(2) {
                tracing::info!("still waiting for the {peer} on {}", self.names.state);
                last_log = Instant::now();
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Publishes `msg` (and notifies the peer's listener under the `event` strategy).
    #[inline]
    pub fn send(&self, msg: Tx) -> Result<(), IpcError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| iox("loan a sample", e))?;
        sample
            .write_payload(msg)
            .send()
            .map_err(|e| iox("send a sample", e))?;
        match self.wait {
            WaitStrategy::Event => {
                self.notifier
                    .notify()
                    .map_err(|e| iox("notify the peer", e))?;
            }
            // After the sample is out: the peer polls for it, and only if it found the cores
            // busy does it block on this notification. While the peer has not blocked since
            // the last notification, iceoryx2 sends nothing (an atomic compare), so a quiet
            // machine pays no system call. A failed notification costs the peer at most its
            // liveness-check timeout, never the run.
            WaitStrategy::SpinYield => {
                if let Err(e) = self.notifier.notify() {
                    tracing::debug!("could not notify the peer: {e:?}");
                }
            }
            WaitStrategy::Spin => {}
        }
        Ok(())
    }

    /// Takes the oldest queued message, if any.
    #[inline]
    pub fn try_receive(&self) -> Result<Option<Rx>, IpcError> {
        match self.subscriber.receive() {
            Ok(Some(s)) => Ok(Some(*s.payload())),
            Ok(None) => Ok(None),
            Err(e) => Err(iox("receive a sample", e)),
        }
    }

    /// Waits until a message for which `accept` returns true arrives, the `deadline` passes, the
    /// peer dies or leaves, or a termination signal arrives. Messages `accept` rejects are
    /// dropped (stale or duplicate).
    pub fn wait_for(
        &self,
        waiter: &EventWaiter<'_>,
        deadline: Instant,
        mut accept: impl FnMut(&Rx) -> bool,
    ) -> Result<WaitOutcome<Rx>, IpcError> {
        let mut polls: u32 = 0;
        let mut next_check = Instant::now() + LIVENESS_CHECK;
        let mut yielding = (self.wait == WaitStrategy::SpinYield).then(|| self.contention.begin());
        loop {
            while let Some(m) = self.try_receive()? {
                if accept(&m) {
                    return Ok(WaitOutcome::Message(m));
                }
            }
            let block = match self.wait {
                WaitStrategy::Spin => {
                    std::hint::spin_loop();
                    polls = polls.wrapping_add(1);
                    if polls % 64 != 0 {
                        continue;
                    }
                    false
                }
                WaitStrategy::SpinYield => {
                    let blocking = yielding.as_mut().is_some_and(|y| y.yield_once());
                    polls = polls.wrapping_add(1);
                    if !blocking && polls % 8 != 0 {
                        continue;
                    }
                    blocking
                }
                WaitStrategy::Event => true,
            };
            if block {
                let now = Instant::now();
                let until = deadline.min(next_check);
                if until > now {
                    if let Some(guard) = &waiter.guard {
                        let result = waiter
                            .waitset
                            .wait_and_process_once_with_timeout(
                                |id| {
                                    if id.has_event_from(guard) {
                                        // Drain, or the fd stays readable.
                                        let _ = self.listener.try_wait(|_| {});
                                    }
                                    CallbackProgression::Continue
                                },
                                until - now,
                            )
                            .map_err(|e| iox("wait on the WaitSet", e))?;
                        // EINTR of any other signal (SIGCONT after a SIGSTOP) only ends this
                        // wait early
                        if result == WaitSetRunResult::TerminationRequest
                            || (result == WaitSetRunResult::Interrupt && termination_requested())
                        {
                            return Ok(WaitOutcome::Interrupted);
                        }
                    }
                }
            }
            let now = Instant::now();
            if now >= next_check {
                next_check = now + LIVENESS_CHECK;
                if termination_requested() {
                    return Ok(WaitOutcome::Interrupted);
                }
                // One more look before declaring the peer gone: its last message may have
                // arrived just before it exited.
                let dead = self.peer_dead();
                let left = !dead && self.peer_left();
                if dead || left {
                    while let Some(m) = self.try_receive()? {
                        if accept(&m) {
                            return Ok(WaitOutcome::Message(m));
                        }
                    }
                    return Ok(if dead {
                        WaitOutcome::PeerDied
                    } else {
                        WaitOutcome::PeerLeft
                    });
                }
            }
            if now >= deadline {
                // One last receive: the message may have arrived during the wait above.
                while let Some(m) = self.try_receive()? {
                    if accept(&m) {
                        return Ok(WaitOutcome::Message(m));
                    }
                }
                return Ok(WaitOutcome::TimedOut);
            }
        }
    }
}

impl PlantEndpoint {
    /// Opens the plant side of run `run_id`.
    pub fn plant(node: &Node<Svc>, run_id: &str, wait: WaitStrategy) -> Result<Self, IpcError> {
        let n = ServiceNames::new(run_id)?;
        let (tx, rx, txe, rxe) = (
            n.state.clone(),
            n.command.clone(),
            n.state_event.clone(),
            n.command_event.clone(),
        );
        Self::open(node, Role::Plant, n, &tx, &rx, &txe, &rxe, wait)
    }
}

impl ControllerEndpoint {
    /// Opens the controller side of run `run_id`.
    pub fn controller(
        node: &Node<Svc>,
        run_id: &str,
        wait: WaitStrategy,
    ) -> Result<Self, IpcError> {
        let n = ServiceNames::new(run_id)?;
        let (tx, rx, txe, rxe) = (
            n.command.clone(),
            n.state.clone(),
            n.command_event.clone(),
            n.state_event.clone(),
        );
        Self::open(node, Role::Controller, n, &tx, &rx, &txe, &rxe, wait)
    }
}

/// A fresh WaitSet for [`Endpoint::event_waiter`].
pub fn new_waitset() -> Result<WaitSet<Svc>, IpcError> {
    WaitSetBuilder::new()
        .create::<Svc>()
        .map_err(|e| iox("create a WaitSet", e))
}

/// Silences iceoryx2's own console logger below errors unless IOX2_LOG_LEVEL says otherwise
/// (its "no config file was loaded" warning is expected: we use the defaults).
pub fn quiet_iceoryx2_logging() {
    set_log_level_from_env_or(LogLevel::Error);
}

#[cfg(test)]
mod tests {
    use super::{slot_holder, NodeLabel, Role};

    #[test]
    fn the_peer_is_never_named_as_the_holder_of_this_sides_port() {
        let plant = label("ex4_3_1_two_layer_nn").node_name();
        // a restarted controller whose publisher slot is held: the live plant on the service
        // is its peer, so the slot belongs to a dead controller (cleanup and retry)
        assert_eq!(slot_holder(&plant, Role::Controller), None);
        assert_eq!(
            slot_holder(&plant, Role::Plant).as_deref(),
            Some("plant process 4242 (scenario ex4_3_1_two_layer_nn)")
        );
        // a node of another program may hold anything
        assert_eq!(
            slot_holder("someone-else", Role::Controller).as_deref(),
            Some("process someone-else")
        );
    }

    fn label(scenario: &str) -> NodeLabel {
        NodeLabel {
            role: "plant".into(),
            pid: 4242,
            run_id: "lab-1".into(),
            mode: "realtime".into(),
            scenario: scenario.into(),
        }
    }

    #[test]
    fn node_label_reads_back_what_it_wrote() {
        let l = label("ex4_3_1_two_layer_nn");
        assert_eq!(NodeLabel::parse(&l.node_name()), Some(l));
        assert_eq!(NodeLabel::parse("plant-4242"), None);
        assert_eq!(
            NodeLabel::parse("nncontrol plant pid=x run=a mode=b scenario=c"),
            None
        );
    }

    #[test]
    fn node_label_cuts_a_long_scenario_name_to_the_node_name_limit() {
        let l = label(&"é".repeat(100));
        let name = l.node_name();
        assert!(name.len() <= iceoryx2::prelude::NodeName::max_len());
        let back = NodeLabel::parse(&name).unwrap();
        assert_eq!((back.pid, back.run_id.as_str()), (4242, "lab-1"));
        assert!(l.scenario.starts_with(&back.scenario));
    }

    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{mpsc, Arc};
    use std::time::Instant;

    #[test]
    fn a_cleanup_is_waited_for_up_to_its_bound_and_never_longer() {
        // One that finishes in time has done its work when the caller goes on.
        let done = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&done);
        bounded_cleanup(Duration::from_secs(20), move |_| {
            flag.store(true, Ordering::SeqCst)
        });
        assert!(
            done.load(Ordering::SeqCst),
            "the cleanup was not waited for"
        );

        // One that hangs (as iceoryx2 0.10's can) holds the caller for its bound only, or not
        // at all with a zero bound; both hang until released at the end.
        let (release, hang) = mpsc::channel::<()>();
        let (release_too, hang_too) = mpsc::channel::<()>();
        let start = Instant::now();
        bounded_cleanup(Duration::from_millis(200), move |_| {
            let _ = hang.recv();
        });
        let waited = start.elapsed();
        assert!(
            waited >= Duration::from_millis(200) && waited < Duration::from_secs(5),
            "waited {waited:?} for a hanging cleanup bounded at 200 ms"
        );
        let start = Instant::now();
        bounded_cleanup(Duration::ZERO, move |_| {
            let _ = hang_too.recv();
        });
        let waited = start.elapsed();
        assert!(
            waited < Duration::from_millis(150),
            "waited {waited:?} for a cleanup that is never to be waited for"
        );
        drop((release, release_too));
    }
}
