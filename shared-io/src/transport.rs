//! The transports the two processes can talk over: iceoryx2 shared memory (the product) and,
//! as measured baselines with the same messages and the same loop, Unix domain datagram
//! sockets and UDP on loopback.
//!
//! [`Link`] is what the plant and controller loops use; it is object safe, so a loop is written
//! once for every transport.

use crate::ipc::{Endpoint, EventWaiter, IpcError, WaitOutcome, WaitStrategy, LIVENESS_CHECK};
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::fmt::Debug;
use std::io::ErrorKind;
use std::marker::PhantomData;
use std::net::UdpSocket;
use std::os::unix::net::UnixDatagram;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Which transport a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransportKind {
    /// iceoryx2 zero-copy shared memory.
    #[default]
    Iceoryx2,
    /// Unix domain datagram sockets (baseline).
    Uds,
    /// UDP on 127.0.0.1 (baseline).
    Udp,
    /// zenoh peers over TCP or mutual TLS: the two-host transport ([`crate::zenoh_link`]).
    Zenoh,
}

impl TransportKind {
    pub fn name(self) -> &'static str {
        match self {
            TransportKind::Iceoryx2 => "iceoryx2",
            TransportKind::Uds => "uds",
            TransportKind::Udp => "udp",
            TransportKind::Zenoh => "zenoh",
        }
    }
}

impl std::str::FromStr for TransportKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "iceoryx2" => Ok(TransportKind::Iceoryx2),
            "uds" => Ok(TransportKind::Uds),
            "udp" => Ok(TransportKind::Udp),
            "zenoh" => Ok(TransportKind::Zenoh),
            other => Err(format!(
                "unknown transport {other:?} (expected iceoryx2, uds, udp or zenoh)"
            )),
        }
    }
}

/// One side of a plant↔controller link, sending `Tx` and receiving `Rx`.
pub trait Link<Tx, Rx> {
    /// The transport's name for summary.json.
    fn transport(&self) -> TransportKind;
    /// Waits until the peer is there (logging what it waits for).
    fn wait_for_peer(&self, timeout: Duration, peer: &str) -> WaitOutcome<()>;
    /// Sends one message.
    fn send(&self, msg: Tx) -> Result<(), IpcError>;
    /// Waits for a message `accept` takes, until `deadline`; see [`Endpoint::wait_for`].
    fn wait_for(
        &self,
        deadline: Instant,
        accept: &mut dyn FnMut(&Rx) -> bool,
    ) -> Result<WaitOutcome<Rx>, IpcError>;
    /// The peer is known to be gone (dead node, refused socket).
    fn peer_dead(&self) -> bool;
    /// How this transport learns that the peer died (for messages).
    fn death_evidence(&self) -> &'static str {
        match self.transport() {
            TransportKind::Iceoryx2 => "dead iceoryx2 node detected",
            TransportKind::Uds => "its Unix socket refuses messages",
            TransportKind::Udp => "its UDP port is unreachable",
            TransportKind::Zenoh => "its zenoh liveliness token is gone",
        }
    }
    /// Why the peer refused this process (zenoh: the run id already has a process of our
    /// role); checked when [`Link::wait_for_peer`] did not connect.
    fn refusal(&self) -> Option<IpcError> {
        None
    }
}

/// How long one slice of [`wait_while_alive`] waits before it looks at the clock again.
pub const WAIT_SLICE: Duration = Duration::from_millis(10);

/// Silence measured in this process's own running time: a gap between two [`tick`]s longer
/// than `max_step` means this process was not running (SIGSTOP, a vCPU stall, heavy load) and
/// counts as `max_step` only. A peer that was stopped together with us is therefore not given
/// up when both resume, while a peer that stays silent while we run still is.
///
/// [`tick`]: SilenceClock::tick
#[derive(Debug, Clone, Copy)]
pub struct SilenceClock {
    last: Instant,
    counted: Duration,
    max_step: Duration,
}

impl SilenceClock {
    pub fn new(max_step: Duration) -> Self {
        Self {
            last: Instant::now(),
            counted: Duration::ZERO,
            max_step,
        }
    }

    /// Adds the time since the last tick (at most `max_step`); returns the silence so far.
    pub fn tick(&mut self) -> Duration {
        let now = Instant::now();
        self.counted += (now - self.last).min(self.max_step);
        self.last = now;
        self.counted
    }
}

/// Waits for a message `accept` takes with no deadline (lockstep): the peer is given up only if
/// it died, left, or stayed silent for `silence` of this process's own running time
/// ([`SilenceClock`]), after one last receive.
pub fn wait_while_alive<Tx, Rx>(
    link: &dyn Link<Tx, Rx>,
    silence: Duration,
    accept: &mut dyn FnMut(&Rx) -> bool,
) -> Result<WaitOutcome<Rx>, IpcError> {
    let mut clock: Option<SilenceClock> = None;
    loop {
        match link.wait_for(Instant::now() + WAIT_SLICE, accept)? {
            WaitOutcome::TimedOut => {
                let c = clock.get_or_insert_with(|| SilenceClock::new(2 * WAIT_SLICE));
                if c.tick() + WAIT_SLICE >= silence {
                    // One last look before giving up.
                    return Ok(match link.wait_for(Instant::now(), accept)? {
                        WaitOutcome::TimedOut if link.peer_dead() => WaitOutcome::PeerDied,
                        other => other,
                    });
                }
            }
            other => return Ok(other),
        }
    }
}

/// The iceoryx2 endpoint with its WaitSet, as a [`Link`].
pub struct IceoryxLink<
    'a,
    Tx: Debug + ZeroCopySend + Copy + 'static,
    Rx: Debug + ZeroCopySend + Copy + 'static,
> {
    pub endpoint: &'a Endpoint<Tx, Rx>,
    pub waiter: EventWaiter<'a>,
}

impl<Tx: Debug + ZeroCopySend + Copy + 'static, Rx: Debug + ZeroCopySend + Copy + 'static>
    Link<Tx, Rx> for IceoryxLink<'_, Tx, Rx>
{
    fn transport(&self) -> TransportKind {
        TransportKind::Iceoryx2
    }
    fn wait_for_peer(&self, timeout: Duration, peer: &str) -> WaitOutcome<()> {
        self.endpoint.wait_for_peer(timeout, peer)
    }
    #[inline]
    fn send(&self, msg: Tx) -> Result<(), IpcError> {
        self.endpoint.send(msg)
    }
    #[inline]
    fn wait_for(
        &self,
        deadline: Instant,
        accept: &mut dyn FnMut(&Rx) -> bool,
    ) -> Result<WaitOutcome<Rx>, IpcError> {
        self.endpoint.wait_for(&self.waiter, deadline, accept)
    }
    fn peer_dead(&self) -> bool {
        self.endpoint.peer_dead()
    }
}

/// Messages sent as their bytes: `bytemuck::Pod`, whose derive on [`StateMsg`] and
/// [`CommandMsg`] refuses padding and non-POD fields at compile time.
pub trait Pod: bytemuck::Pod {}
impl<T: bytemuck::Pod> Pod for T {}

/// Handshake datagrams (shorter than any message, so they never parse as one).
const HELLO: &[u8] = b"H";
const ACK: &[u8] = b"A";

enum Socket {
    Unix(UnixDatagram),
    Udp(UdpSocket),
}

impl Socket {
    fn send(&self, b: &[u8]) -> std::io::Result<usize> {
        match self {
            Socket::Unix(s) => s.send(b),
            Socket::Udp(s) => s.send(b),
        }
    }
    fn recv(&self, b: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Socket::Unix(s) => s.recv(b),
            Socket::Udp(s) => s.recv(b),
        }
    }
    fn set_nonblocking(&self, on: bool) -> std::io::Result<()> {
        match self {
            Socket::Unix(s) => s.set_nonblocking(on),
            Socket::Udp(s) => s.set_nonblocking(on),
        }
    }
    fn set_read_timeout(&self, d: Option<Duration>) -> std::io::Result<()> {
        match self {
            Socket::Unix(s) => s.set_read_timeout(d),
            Socket::Udp(s) => s.set_read_timeout(d),
        }
    }
    /// Blocks until a datagram can be read or `timeout` passes (the `spin-yield` wait on busy
    /// cores; the socket itself stays non-blocking).
    fn wait_readable(&self, timeout: Duration) {
        use std::os::fd::AsRawFd;
        let fd = match self {
            Socket::Unix(s) => s.as_raw_fd(),
            Socket::Udp(s) => s.as_raw_fd(),
        };
        let mut pfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let ts = libc::timespec {
            tv_sec: timeout.as_secs() as libc::time_t,
            tv_nsec: timeout.subsec_nanos() as libc::c_long,
        };
        // SAFETY: one valid pollfd and a valid timespec, both live for the call; no signal
        // mask is passed. An error (EINTR) only ends the wait early.
        unsafe {
            libc::ppoll(&mut pfd, 1, &ts, std::ptr::null());
        }
    }
}

/// A datagram-socket link (UDS or UDP) carrying the same messages as iceoryx2.
pub struct SocketLink<Tx: Pod, Rx: Pod> {
    kind: TransportKind,
    socket: Socket,
    wait: WaitStrategy,
    peer: String,
    /// Our own socket file (UDS), removed on drop.
    own_path: Option<PathBuf>,
    peer_gone: Cell<bool>,
    /// `spin-yield`: whether the cores were seen busy recently.
    contention: crate::contention::Contention,
    _msgs: PhantomData<(Tx, Rx)>,
}

/// Socket addresses of a run: file paths for UDS, loopback ports for UDP (derived from the run
/// id so that parallel runs do not collide).
fn addresses(kind: TransportKind, run_id: &str) -> (String, String) {
    match kind {
        TransportKind::Uds => {
            let dir = std::env::temp_dir();
            (
                dir.join(format!("nncontrol-{run_id}-plant.sock"))
                    .display()
                    .to_string(),
                dir.join(format!("nncontrol-{run_id}-controller.sock"))
                    .display()
                    .to_string(),
            )
        }
        _ => {
            let mut h: u32 = 2166136261;
            for b in run_id.bytes() {
                h = (h ^ b as u32).wrapping_mul(16777619);
            }
            let port = 20000 + (h % 10000) as u16 * 2;
            (
                format!("127.0.0.1:{port}"),
                format!("127.0.0.1:{}", port + 1),
            )
        }
    }
}

fn io_err(kind: TransportKind, what: &str, e: std::io::Error) -> IpcError {
    IpcError::Socket {
        what: format!("{what} ({})", kind.name()),
        detail: e.to_string(),
    }
}

impl<Tx: Pod, Rx: Pod> SocketLink<Tx, Rx> {
    /// Opens our side of run `run_id`; `plant` chooses which of the two addresses is ours.
    pub fn open(
        kind: TransportKind,
        run_id: &str,
        plant: bool,
        wait: WaitStrategy,
    ) -> Result<Self, IpcError> {
        let (plant_addr, ctrl_addr) = addresses(kind, run_id);
        let (ours, peer) = if plant {
            (plant_addr, ctrl_addr)
        } else {
            (ctrl_addr, plant_addr)
        };
        let (socket, own_path) = match kind {
            TransportKind::Uds => {
                // Our own socket file left by a crashed run would block bind.
                let _ = std::fs::remove_file(&ours);
                let s = UnixDatagram::bind(&ours)
                    .map_err(|e| io_err(kind, &format!("bind {ours}"), e))?;
                (Socket::Unix(s), Some(PathBuf::from(&ours)))
            }
            _ => {
                let s =
                    UdpSocket::bind(&ours).map_err(|e| io_err(kind, &format!("bind {ours}"), e))?;
                s.connect(&peer)
                    .map_err(|e| io_err(kind, &format!("connect {peer}"), e))?;
                (Socket::Udp(s), None)
            }
        };
        let nonblocking = wait != WaitStrategy::Event;
        socket
            .set_nonblocking(nonblocking)
            .map_err(|e| io_err(kind, "configure the socket", e))?;
        Ok(Self {
            kind,
            socket,
            wait,
            peer,
            own_path,
            peer_gone: Cell::new(false),
            contention: crate::contention::Contention::new(),
            _msgs: PhantomData,
        })
    }

    fn connect(&self) -> bool {
        match &self.socket {
            Socket::Unix(s) => s.connect(&self.peer).is_ok(),
            Socket::Udp(_) => true,
        }
    }

    /// One non-blocking or timed receive: Ok(Some(len)) with data in `buf`.
    fn recv_once(&self, buf: &mut [u8], timeout: Duration) -> std::io::Result<Option<usize>> {
        if self.wait == WaitStrategy::Event {
            self.socket
                .set_read_timeout(Some(timeout.max(Duration::from_micros(1))))?;
        }
        match self.socket.recv(buf) {
            Ok(n) => Ok(Some(n)),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                Ok(None)
            }
            Err(e) => Err(e),
        }
    }
}

impl<Tx: Pod, Rx: Pod> Drop for SocketLink<Tx, Rx> {
    fn drop(&mut self) {
        if let Some(p) = &self.own_path {
            let _ = std::fs::remove_file(p);
        }
    }
}

impl<Tx: Pod, Rx: Pod> Link<Tx, Rx> for SocketLink<Tx, Rx> {
    fn transport(&self) -> TransportKind {
        self.kind
    }

    fn wait_for_peer(&self, timeout: Duration, peer: &str) -> WaitOutcome<()> {
        tracing::info!(socket = %self.peer, "waiting for the {peer} over {} (timeout {:.1} s)", self.kind.name(), timeout.as_secs_f64());
        let start = Instant::now();
        let mut buf = [0u8; 512];
        let mut last_hello = start - Duration::from_secs(1);
        loop {
            if crate::ipc::termination_requested() {
                return WaitOutcome::Interrupted;
            }
            if crate::rt::watched_child_exited() {
                return WaitOutcome::PeerDied;
            }
            if start.elapsed() >= timeout {
                return WaitOutcome::TimedOut;
            }
            // The peer's socket may not exist yet: connect until it does.
            let connected = self.connect();
            if connected && last_hello.elapsed() >= Duration::from_millis(5) {
                let _ = self.socket.send(HELLO);
                last_hello = Instant::now();
            }
            match self.recv_once(&mut buf, Duration::from_millis(1)) {
                Ok(Some(n)) if &buf[..n] == HELLO && self.connect() => {
                    let _ = self.socket.send(ACK);
                    return WaitOutcome::Message(());
                }
                Ok(Some(n)) if &buf[..n] == ACK && self.connect() => {
                    return WaitOutcome::Message(())
                }
                _ => std::thread::sleep(Duration::from_micros(200)),
            }
        }
    }

    #[inline]
    fn send(&self, msg: Tx) -> Result<(), IpcError> {
        let give_up = Instant::now() + Duration::from_millis(5);
        loop {
            match self.socket.send(bytemuck::bytes_of(&msg)) {
                Ok(_) => return Ok(()),
                Err(e)
                    if matches!(e.kind(), ErrorKind::ConnectionRefused | ErrorKind::NotFound) =>
                {
                    self.peer_gone.set(true);
                    return Ok(());
                }
                // The peer's receive queue is full (it is behind): retry briefly, then drop the
                // message — the peer then misses that step, which the statistics show.
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    if Instant::now() >= give_up {
                        tracing::debug!("{}: peer queue full, message dropped", self.kind.name());
                        return Ok(());
                    }
                    std::thread::yield_now();
                }
                Err(e) => return Err(io_err(self.kind, "send", e)),
            }
        }
    }

    fn wait_for(
        &self,
        deadline: Instant,
        accept: &mut dyn FnMut(&Rx) -> bool,
    ) -> Result<WaitOutcome<Rx>, IpcError> {
        let mut buf = [0u8; 512];
        let size = std::mem::size_of::<Rx>();
        let mut polls: u32 = 0;
        let mut yielding = (self.wait == WaitStrategy::SpinYield).then(|| self.contention.begin());
        loop {
            if self.peer_gone.get() {
                return Ok(WaitOutcome::PeerDied);
            }
            let now = Instant::now();
            let left = deadline.saturating_duration_since(now).min(LIVENESS_CHECK);
            match self.recv_once(&mut buf, left) {
                Ok(Some(n)) if n == size => {
                    let m: Rx = bytemuck::pod_read_unaligned(&buf[..n]);
                    if accept(&m) {
                        return Ok(WaitOutcome::Message(m));
                    }
                    continue;
                }
                // A late handshake datagram: answer and go on.
                Ok(Some(n)) if &buf[..n] == HELLO => {
                    let _ = self.socket.send(ACK);
                    continue;
                }
                Ok(Some(_)) => continue,
                Ok(None) => {}
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                    self.peer_gone.set(true);
                    return Ok(WaitOutcome::PeerDied);
                }
                Err(e) => return Err(io_err(self.kind, "receive", e)),
            }
            match self.wait {
                WaitStrategy::Spin => std::hint::spin_loop(),
                WaitStrategy::SpinYield => {
                    // busy cores: block in poll(2) until the peer's datagram is there
                    if yielding.as_mut().is_some_and(|y| y.yield_once()) {
                        let left = deadline.saturating_duration_since(Instant::now());
                        self.socket.wait_readable(left.min(LIVENESS_CHECK));
                    }
                }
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
        self.peer_gone.get()
    }
}
