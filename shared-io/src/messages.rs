//! The messages plant and controller exchange every control period over iceoryx2.
//!
//! Both are `#[repr(C)]` with fixed-size arrays only (nalgebra types cannot be shared memory
//! payloads; convert at the edges) and carry an explicit, versioned `type_name`: iceoryx2 compares
//! type name, size and alignment when a process opens a service, so a binary built with another
//! [`SCHEMA_VERSION`] is refused instead of misreading memory. Bump the version (in both type
//! names) whenever a field changes.

use iceoryx2::prelude::*;

/// Version of the message layout; part of every type name.
pub const SCHEMA_VERSION: u32 = 3;
/// Most plant state entries a message carries (arm: 4; Brunovsky plants up to 8).
pub const MAX_STATE_DIM: usize = shared_types::sample::MAX_DIM;
/// Most control inputs a message carries.
pub const MAX_INPUT_DIM: usize = shared_types::sample::MAX_INPUTS;
/// Most controller state values (weight norms, estimates) a command carries.
pub const MAX_DIAG: usize = shared_types::sample::MAX_STATE_VALUES;

/// [`StateMsg::flags`]: the run is over; no answer is expected.
pub const STATE_END: u32 = 1;
/// [`StateMsg::flags`] / [`CommandMsg::flags`]: the sender stops early (fault or Ctrl-C);
/// the reason code is in `reason`.
pub const ABORT: u32 = 2;
/// [`CommandMsg::flags`]: the state was rejected (non-finite); `u` holds the previous command.
pub const COMMAND_REJECTED_STATE: u32 = 4;

/// Abort reason codes (`reason` field).
pub mod reason {
    pub const NONE: u32 = 0;
    /// The sender was interrupted (SIGINT/SIGTERM).
    pub const INTERRUPTED: u32 = 1;
    /// The sender's peer stopped answering or died.
    pub const PEER_LOST: u32 = 2;
    /// The sender hit an error (see its own log).
    pub const FAULT: u32 = 3;
    /// The peer's configuration does not match (the scenario: plant, reference, controller).
    pub const MISMATCH: u32 = 4;
    /// The sender stopped because a value became non-finite (NaN/inf). A controller's ABORT
    /// command then carries the non-finite values it computed.
    pub const DIVERGED: u32 = 5;
    /// The peer runs another control period (`run.period`, `--period`).
    pub const MISMATCH_PERIOD: u32 = 6;
    /// The peer runs another number of RK4 sub-steps (`run.substeps`).
    pub const MISMATCH_SUBSTEPS: u32 = 7;
    /// The peer uses another `--wait` strategy.
    pub const MISMATCH_WAIT: u32 = 8;
    /// The sender could not write its outputs (a full disk) and stopped at the first failed
    /// write.
    pub const OUTPUT: u32 = 9;

    /// True for every mismatch code.
    pub fn is_mismatch(code: u32) -> bool {
        matches!(
            code,
            MISMATCH | MISMATCH_PERIOD | MISMATCH_SUBSTEPS | MISMATCH_WAIT
        )
    }

    pub fn describe(code: u32) -> &'static str {
        match code {
            INTERRUPTED => "interrupted (SIGINT/SIGTERM)",
            PEER_LOST => "lost its peer",
            FAULT => "hit an error",
            MISMATCH => "found a configuration mismatch (another scenario)",
            DIVERGED => "diverged (a non-finite value)",
            MISMATCH_PERIOD => "found a configuration mismatch (another run.period)",
            MISMATCH_SUBSTEPS => "found a configuration mismatch (another run.substeps)",
            MISMATCH_WAIT => "found a configuration mismatch (another --wait)",
            OUTPUT => "could not write its outputs",
            _ => "stopped",
        }
    }
}

/// Plant → controller: the state x_k at t_k.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("nncontrol.StateMsg.v3")]
#[repr(C)]
pub struct StateMsg {
    /// Sequence number k.
    pub seq: u64,
    /// t_k = k·h (s).
    pub t: f64,
    /// N, the number of steps of the run.
    pub steps: u64,
    /// Fingerprint of the scenario the plant runs (see `Scenario::fingerprint`).
    pub scenario_fingerprint: u64,
    /// Wait strategy code of the plant (both sides must use the same).
    pub wait_strategy: u32,
    /// [`STATE_END`], [`ABORT`].
    pub flags: u32,
    /// Abort reason code.
    pub reason: u32,
    /// Used entries of `x`.
    pub dim: u32,
    /// The plant state (arm: q1, q2, q̇1, q̇2).
    pub x: [f64; MAX_STATE_DIM],
    /// CLOCK_MONOTONIC time of sending (ns).
    pub send_time_ns: u64,
    /// The plant's control period h (s), so that a mismatch names the differing value.
    pub period: f64,
    /// The plant's RK4 sub-steps per period.
    pub substeps: u32,
    /// Zero (keeps the layout free of padding).
    pub reserved: u32,
}

impl Default for StateMsg {
    fn default() -> Self {
        Self {
            seq: 0,
            t: 0.0,
            steps: 0,
            scenario_fingerprint: 0,
            wait_strategy: 0,
            flags: 0,
            reason: 0,
            dim: 0,
            x: [0.0; MAX_STATE_DIM],
            send_time_ns: 0,
            period: 0.0,
            substeps: 0,
            reserved: 0,
        }
    }
}

/// Controller → plant: u_k answering state k, with diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("nncontrol.CommandMsg.v3")]
#[repr(C)]
pub struct CommandMsg {
    /// Sequence number of the state this answers.
    pub seq: u64,
    /// [`ABORT`], [`COMMAND_REJECTED_STATE`].
    pub flags: u32,
    /// Abort reason code.
    pub reason: u32,
    /// Used entries of `u`.
    pub dim: u32,
    /// Used entries of `state_values`.
    pub n_state_values: u32,
    /// The control u_k (arm: τ1, τ2).
    pub u: [f64; MAX_INPUT_DIM],
    /// ‖r‖ of the sample.
    pub r_norm: f64,
    /// Controller state values (W_norm, V_norm, φ̂, …) at t_k.
    pub state_values: [f64; MAX_DIAG],
    /// CLOCK_MONOTONIC time the state was received (ns).
    pub recv_time_ns: u64,
    /// CLOCK_MONOTONIC time this command was sent (ns).
    pub send_time_ns: u64,
}

impl Default for CommandMsg {
    fn default() -> Self {
        Self {
            seq: 0,
            flags: 0,
            reason: 0,
            dim: 0,
            n_state_values: 0,
            u: [0.0; MAX_INPUT_DIM],
            r_norm: 0.0,
            state_values: [0.0; MAX_DIAG],
            recv_time_ns: 0,
            send_time_ns: 0,
        }
    }
}

impl StateMsg {
    /// True if every used state entry and t are finite.
    pub fn is_finite(&self) -> bool {
        self.t.is_finite()
            && (self.dim as usize) <= MAX_STATE_DIM
            && self.x[..self.dim as usize].iter().all(|v| v.is_finite())
    }
}

impl CommandMsg {
    /// True if every used control entry is finite.
    pub fn is_finite(&self) -> bool {
        (self.dim as usize) <= MAX_INPUT_DIM
            && self.u[..self.dim as usize].iter().all(|v| v.is_finite())
    }
}

/// CLOCK_MONOTONIC in nanoseconds: the same clock in every process of the machine, so send and
/// receive times of the two processes can be compared.
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the valid timespec we pass; CLOCK_MONOTONIC always exists
    // on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}
