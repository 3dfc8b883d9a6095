//! The `spin-yield` wait's way of noticing that the cores are busy, so that it degrades instead
//! of collapsing.
//!
//! Polling with `sched_yield` costs ~1 µs per poll while this process has a core to itself, so
//! a wait first polls without yielding for [`FIRST_SPIN`], in which a round trip's reply comes.
//! When other runnable work competes for the cores (builds, busy loops), each yield hands the
//! core away for a whole scheduler slice (milliseconds), and two processes that ping-pong by
//! yielding get one exchange per slice: lockstep falls from ~10⁵ to ~10² steps/s. A yield that
//! took longer than [`YIELD_STOLEN`] is the sign: the wait then blocks (on the iceoryx2 event
//! service, a socket's `poll`, or a sleep to the deadline) and the peer's notification wakes it,
//! which the scheduler serves at once (a woken sleeper preempts a busy loop). For the next
//! waits it polls only [`CONTENDED_SPIN`], without yielding (each yield would hand the core
//! away again), before blocking; then one wait polls with yields again, as a probe. The
//! number of blocking waits doubles with every probe that finds the cores still busy
//! ([`MIN_CONTENDED_WAITS`] up to [`MAX_CONTENDED_WAITS`]) and falls back to the minimum after
//! a probe that polled undisturbed: a machine that has become quiet gets the polling latency
//! back within a few waits, a busy one loses a slice only every few thousand waits, and a
//! machine with occasional competition (a build in the background) keeps polling.

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// A yield that returned later than this handed the core to other work.
pub const YIELD_STOLEN: Duration = Duration::from_micros(50);
/// How long a wait polls before blocking while the machine is known to be busy.
pub const CONTENDED_SPIN: Duration = Duration::from_micros(2);
/// How long a wait on a quiet machine polls without yielding before its first yield: the reply
/// of a round trip (two hops and the peer's step: 1–3 µs on the 2-vCPU VMs) comes within it,
/// and a reply that came during a yield (≈ 0.5–1 µs each) was seen only when the yield
/// returned — half the replies of a realtime loop at the fast floor took 0.5 µs longer than
/// the others.
pub const FIRST_SPIN: Duration = Duration::from_micros(5);
/// Waits that block after a first stolen yield.
pub const MIN_CONTENDED_WAITS: u32 = 16;
/// The most waits that block in a row before a probe polls with yields again.
pub const MAX_CONTENDED_WAITS: u32 = 4096;

/// Whether the cores were seen busy recently (one per endpoint, or per waiting loop).
#[derive(Debug, Default)]
pub struct Contention {
    /// Waits left that block early.
    remaining: AtomicU32,
    /// How many waits the next stolen yield makes block early.
    window: AtomicU32,
}

impl Contention {
    pub const fn new() -> Self {
        Self {
            remaining: AtomicU32::new(0),
            window: AtomicU32::new(MIN_CONTENDED_WAITS),
        }
    }

    /// Starts one wait: polls freely, or (busy machine) only for [`CONTENDED_SPIN`].
    pub fn begin(&self) -> YieldingWait<'_> {
        let left = self.remaining.load(Ordering::Relaxed);
        if left > 0 {
            self.remaining.store(left - 1, Ordering::Relaxed);
        }
        YieldingWait {
            contention: self,
            started: Instant::now(),
            contended: left > 0,
            blocking: false,
            spinning: left == 0,
            free_yields: 0,
        }
    }

    /// Whether the next waits start blocking early (the cores were seen busy).
    pub fn busy(&self) -> bool {
        self.remaining.load(Ordering::Relaxed) > 0
    }
}

/// One wait of the `spin-yield` strategy.
#[derive(Debug)]
pub struct YieldingWait<'a> {
    contention: &'a Contention,
    started: Instant,
    contended: bool,
    blocking: bool,
    /// Still in the first [`FIRST_SPIN`] of a wait on a quiet machine: polls without yielding.
    spinning: bool,
    /// Yields that came back in time.
    free_yields: u32,
}

impl YieldingWait<'_> {
    /// Yields the core once while polling (a pause instruction instead during the first
    /// [`FIRST_SPIN`] of the wait, and while the machine is known to be busy); returns true
    /// once the wait should block instead (a yield was stolen, or the machine is busy and the
    /// short poll is over). Sticky.
    pub fn yield_once(&mut self) -> bool {
        if self.blocking {
            return true;
        }
        if self.contended {
            std::hint::spin_loop();
            self.blocking = self.started.elapsed() > CONTENDED_SPIN;
            return self.blocking;
        }
        if self.spinning {
            std::hint::spin_loop();
            self.spinning = self.started.elapsed() < FIRST_SPIN;
            return false;
        }
        let before = Instant::now();
        std::thread::yield_now();
        let after = Instant::now();
        if after - before > YIELD_STOLEN {
            let c = self.contention;
            let window = c.window.load(Ordering::Relaxed);
            c.remaining.store(window, Ordering::Relaxed);
            c.window
                .store((window * 2).min(MAX_CONTENDED_WAITS), Ordering::Relaxed);
            self.blocking = true;
        } else {
            self.free_yields += 1;
        }
        self.blocking
    }

    /// The wait has switched to blocking.
    pub fn blocking(&self) -> bool {
        self.blocking
    }
}

impl Drop for YieldingWait<'_> {
    /// A wait that yielded and never had a yield stolen: the cores are free again.
    fn drop(&mut self) {
        if !self.contended && !self.blocking && self.free_yields > 0 {
            self.contention
                .window
                .store(MIN_CONTENDED_WAITS, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quiet_wait_keeps_polling_and_a_busy_machine_makes_the_next_waits_block_early() {
        let c = Contention::new();
        let mut w = c.begin();
        // On a quiet core yields return at once; a loaded test machine may steal one, which is
        // exactly the switch under test, so only the stolen case's consequences are asserted.
        let mut stolen = false;
        while w.spinning {
            assert!(!w.yield_once(), "no switch while it polls freely");
        }
        for _ in 0..100 {
            if w.yield_once() {
                stolen = true;
                break;
            }
        }
        assert_eq!(stolen, c.busy(), "a stolen yield marks the machine busy");
        drop(w);
        // A busy mark: the next wait polls for CONTENDED_SPIN at most, then blocks.
        c.remaining.store(2, Ordering::Relaxed);
        let mut w = c.begin();
        let t0 = Instant::now();
        while !w.yield_once() {
            assert!(t0.elapsed() < Duration::from_secs(1), "never switched");
        }
        assert!(w.blocking() && w.yield_once(), "blocking is sticky");
        drop(w);
        // the mark wears off wait by wait
        let _ = c.begin();
        assert!(!c.busy());
        assert!(!c.begin().contended);
    }

    /// A quiet wait polls without yielding for FIRST_SPIN (a round trip's reply comes within
    /// it), then yields; a wait on a machine known to be busy never polls freely.
    #[test]
    fn a_quiet_wait_polls_without_yielding_for_its_first_microseconds() {
        let c = Contention::new();
        let mut w = c.begin();
        assert!(w.spinning);
        let t0 = Instant::now();
        while w.spinning {
            assert!(!w.yield_once());
            assert_eq!(w.free_yields, 0, "a yield within FIRST_SPIN");
            assert!(
                t0.elapsed() < Duration::from_secs(1),
                "never stopped spinning"
            );
        }
        assert!(w.started.elapsed() >= FIRST_SPIN);
        let stolen = w.yield_once();
        assert!(stolen || w.free_yields == 1, "it yields after FIRST_SPIN");
        drop(w);
        c.remaining.store(2, Ordering::Relaxed);
        let busy = c.begin();
        assert!(busy.contended && !busy.spinning);
    }

    #[test]
    fn the_blocking_window_doubles_while_the_cores_stay_busy_and_resets_when_they_are_free() {
        let c = Contention::new();
        let steal = |c: &Contention| {
            // what yield_once does on a stolen yield
            let mut w = c.begin();
            w.contended = false;
            let window = c.window.load(Ordering::Relaxed);
            c.remaining.store(window, Ordering::Relaxed);
            c.window
                .store((window * 2).min(MAX_CONTENDED_WAITS), Ordering::Relaxed);
            w.blocking = true;
        };
        steal(&c);
        assert_eq!(c.remaining.load(Ordering::Relaxed), MIN_CONTENDED_WAITS);
        for _ in 0..20 {
            steal(&c);
        }
        assert_eq!(c.window.load(Ordering::Relaxed), MAX_CONTENDED_WAITS);
        // a wait that never yielded says nothing; one whose yields came back resets the window
        c.remaining.store(0, Ordering::Relaxed);
        drop(c.begin());
        assert_eq!(c.window.load(Ordering::Relaxed), MAX_CONTENDED_WAITS);
        let mut w = c.begin();
        w.free_yields = 1;
        drop(w);
        assert_eq!(c.window.load(Ordering::Relaxed), MIN_CONTENDED_WAITS);
    }
}
