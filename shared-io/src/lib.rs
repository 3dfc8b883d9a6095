//! The I/O side of the project, kept out of the pure core (`shared-types`, the controllers and
//! the plants), shared by the plant and the controller processes:
//!
//! * [`messages`]: the versioned `#[repr(C)]` messages exchanged every control period.
//! * [`ipc`]: the iceoryx2 link (publish-subscribe, events, dead-node detection).
//! * [`service_flavour`]: the iceoryx2 service type of every run.
//! * [`ipc_namespace`]: this user's own iceoryx2 namespace and the one iceoryx2 config.
//! * [`stale`]: repair of services left half-created by a process killed during start-up.
//! * [`transport`]: the [`transport::Link`] trait over iceoryx2 and the socket baselines.
//! * [`contention`]: how the `spin-yield` wait notices busy cores and blocks instead.
//! * [`rt`]: real-time settings (CPU pinning, SCHED_FIFO, mlockall).
//! * [`recorder`] and [`plot`]: trajectory.csv, summary.json, the digest, tracking.png; the
//!   column layout and plot points they share ([`series`]).
//! * [`mcap_log`]: the same run as an MCAP file (`--mcap FILE`) for robotics viewers.
//! * `zenoh_link` (the `zenoh` feature): zenoh between two hosts (TCP or mutual TLS), its
//!   certificates; [`zenoh_args`]: its command-line flags, in every build.
//! * [`cli`]: what both binaries' command lines share.

pub mod cli;
pub mod contention;
pub mod csv_float;
pub mod ipc;
pub mod ipc_namespace;
pub mod mcap_log;
pub mod messages;
pub mod peer_facts;
pub mod plot;
pub mod recorder;
mod replace;
pub mod rt;
pub mod series;
pub mod service_flavour;
pub mod stale;
pub mod transport;
pub mod zenoh_args;
#[cfg(feature = "zenoh")]
pub mod zenoh_link;
