//! Real-time process settings for measurements: core pinning, SCHED_FIFO priority and locked
//! memory. Each is tried only when asked for, and a refusal (no privilege, one core) is
//! reported, never fatal: the run goes on without it.

use serde::Serialize;

/// What was asked for.
#[derive(Debug, Clone, Copy, Default)]
pub struct RtRequest {
    pub pin_core: Option<usize>,
    pub fifo_priority: Option<i32>,
    pub mlock: bool,
}

/// What was actually obtained (recorded in summary.json as `realtime_setup`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct RtReport {
    /// The core this process is pinned to, if pinning succeeded.
    pub pinned: Option<usize>,
    /// The SCHED_FIFO priority obtained, if any.
    pub rt_priority: Option<i32>,
    /// mlockall(MCL_CURRENT | MCL_FUTURE) succeeded.
    pub memory_locked: bool,
    /// Why a request was not granted.
    pub notes: Vec<String>,
}

/// Applies `req` to the calling process.
pub fn apply(req: &RtRequest) -> RtReport {
    let mut rep = RtReport::default();
    if let Some(core) = req.pin_core {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        if core >= cores {
            rep.notes
                .push(format!("cannot pin to core {core}: only {cores} cores"));
        } else {
            // SAFETY: cpu_set_t is plain data; CPU_ZERO/CPU_SET write within it; the call only
            // reads the set.
            let ok = unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_ZERO(&mut set);
                libc::CPU_SET(core, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
            };
            if ok {
                rep.pinned = Some(core);
            } else {
                rep.notes.push(format!(
                    "sched_setaffinity(core {core}) refused: {}",
                    std::io::Error::last_os_error()
                ));
            }
        }
    }
    if let Some(prio) = req.fifo_priority {
        let param = libc::sched_param {
            sched_priority: prio,
        };
        // SAFETY: passes a valid sched_param for the calling process.
        let ok = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) == 0 };
        if ok {
            rep.rt_priority = Some(prio);
        } else {
            rep.notes.push(format!(
                "SCHED_FIFO priority {prio} refused: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    if req.mlock {
        // SAFETY: mlockall has no memory-safety preconditions.
        let ok = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0 };
        if ok {
            rep.memory_locked = true;
        } else {
            rep.notes.push(format!(
                "mlockall refused: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    for n in &rep.notes {
        tracing::warn!("{n}; continuing without it");
    }
    rep
}
