//! `serve`: the plant as its own process, exchanging state and torque with the controller
//! process over iceoryx2 every control period (docs/semantics.md, "Over a transport").
//!
//! * **lockstep**: publish x_k, wait for the command answering k, integrate, repeat — as fast as
//!   possible; the trajectory equals `simulate`'s bit for bit.
//! * **realtime**: publish x_k at the absolute deadline t_start + k·h; the command answering k
//!   must arrive before t_start + (k+1)·h. A late command is a **missed deadline**: the previous
//!   command is held for that period (at k = 0: zero) and the late one is dropped as stale; a
//!   second missed period in a row and every further one apply the safe torque (zero) until the
//!   controller answers again (a slow controller costs deadlines, not the run).
//!
//! Faults: if the controller dies (dead iceoryx2 node), leaves, or stops answering for
//! `peer_timeout`, the plant applies the safe torque (zero: it stops integrating and commands
//! nothing further), writes trajectory.csv up to the last completed step and summary.json with
//! `ended` naming the cause. A received command with a non-finite torque is rejected, counted in
//! `rejected_messages`, and never integrated: the previous torque is held instead.

use crate::from_scenario::{build_controller, build_plant};
use crate::plant::Plant;
use crate::process::figures::FamilyFigures;
use crate::process::simulate::{run_info, write_outputs, OutputError, OutputPaths};
use hdrhistogram::Histogram;
use serde_json::{json, Map, Value};
use shared_io::ipc::{
    create_node, new_waitset, node_label, quiet_iceoryx2_logging, termination_requested, IpcError,
    PlantEndpoint, WaitOutcome, WaitStrategy,
};
use shared_io::messages::{
    monotonic_ns, reason, CommandMsg, StateMsg, ABORT, COMMAND_REJECTED_STATE, MAX_INPUT_DIM,
    MAX_STATE_DIM, STATE_END,
};
use shared_io::recorder::{Layout, Recorder, Summary};
use shared_io::rt::{RtReport, RtRequest};
use shared_io::transport::{
    wait_while_alive, IceoryxLink, Link, SilenceClock, SocketLink, TransportKind, WAIT_SLICE,
};
use shared_types::config::TimingMode;
use shared_types::reference::Reference;
use shared_types::sample::{first_non_finite, Divergence, NonFinite, SignalNames};
use shared_types::Scenario;
use std::io::Write;
use std::time::{Duration, Instant};

/// How to serve a scenario.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    pub run_id: String,
    pub transport: TransportKind,
    /// Core pinning, SCHED_FIFO, mlockall (measurements; refusals are reported, not fatal).
    pub realtime_setup: RtRequest,
    pub mode: TimingMode,
    pub wait: WaitStrategy,
    pub out: OutputPaths,
    /// How long to wait for the controller to appear.
    pub connect_timeout: Duration,
    /// How long the controller may stay silent (lockstep) before the plant gives up.
    pub peer_timeout: Duration,
    /// Realtime steps at the start excluded from the latency statistics.
    pub warmup_steps: u64,
    /// Endpoints and security of `--transport zenoh`.
    pub zenoh: shared_io::zenoh_args::ZenohArgs,
}

/// How a served run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ServeEnd {
    Completed,
    /// The controller died, left or stopped answering.
    PeerLost(String),
    /// SIGINT/SIGTERM.
    Interrupted,
    /// Anything else (an error the peer reported).
    Fault(String),
    /// The plant state, or a value the controller computed, became non-finite:
    /// `diverged at t = …: <signal> = <value>`.
    Diverged(String),
    /// The controller refused this plant's configuration (period, sub-steps, scenario, wait).
    Mismatch(String),
    /// An output could not be written (a full disk): `output error: cannot write …`. The run
    /// stops at the first failed write.
    Output(String),
}

impl ServeEnd {
    /// summary.json's `ended`.
    pub fn describe(&self) -> String {
        match self {
            ServeEnd::Completed => "completed".to_owned(),
            ServeEnd::PeerLost(s)
            | ServeEnd::Fault(s)
            | ServeEnd::Diverged(s)
            | ServeEnd::Mismatch(s)
            | ServeEnd::Output(s) => s.clone(),
            ServeEnd::Interrupted => "interrupted (SIGINT/SIGTERM)".to_owned(),
        }
    }
    /// The process exit code: 0, 1 (peer lost, fault, an output not written), 2 (mismatch),
    /// 3 (diverged), 130 (interrupted).
    pub fn exit_code(&self) -> u8 {
        match self {
            ServeEnd::Completed => 0,
            ServeEnd::Mismatch(_) => 2,
            ServeEnd::Diverged(_) => 3,
            ServeEnd::Interrupted => 130,
            _ => 1,
        }
    }
}

/// Errors that prevent serving at all.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The scenario's controller cannot be built.
    #[error("cannot build the controller: {0}")]
    Build(#[from] controller_service::BuildError),
}

/// The outcome of a served run (outputs are written in every case).
#[derive(Debug, Clone)]
pub struct ServeReport {
    pub end: ServeEnd,
    pub summary: Summary,
}

/// Counters of the link, reported in summary.json.
struct LinkStats {
    rtt: Histogram<u64>,
    compute: Histogram<u64>,
    seq_gaps: u64,
    last_lateness: u64,
    /// latency.csv (realtime): one row per step.
    per_step: Option<std::io::BufWriter<std::fs::File>>,
    lateness: Histogram<u64>,
    missed_deadlines: u64,
    /// Realtime steps integrated with the safe torque (zero) because the controller had been
    /// silent for more than one period.
    safe_torque_steps: u64,
    stale_messages: u64,
    rejected_messages: u64,
    /// The first failed write of latency.csv (nothing is written after it).
    latency_error: Option<std::io::Error>,
    warmup_steps: u64,
    loop_seconds: f64,
    /// CLOCK_MONOTONIC (ns) at which the loop stopped commanding: from then on the safe torque
    /// (zero, nothing integrated) applies. The fault campaign measures detection with it.
    stopped_at_ns: u64,
}

impl LinkStats {
    fn new(warmup_steps: u64) -> Self {
        Self {
            rtt: Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds"),
            compute: Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds"),
            seq_gaps: 0,
            last_lateness: 0,
            per_step: None,
            lateness: Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds"),
            missed_deadlines: 0,
            safe_torque_steps: 0,
            stale_messages: 0,
            rejected_messages: 0,
            latency_error: None,
            warmup_steps,
            loop_seconds: 0.0,
            stopped_at_ns: 0,
        }
    }

    /// Step k's row of latency.csv and its latency record in the MCAP log (realtime; neither
    /// is kept in lockstep): the rtt and compute of the command that came, or blanks for a
    /// missed deadline. Nothing more is written to latency.csv after a failed write.
    fn record_step_latency(&mut self, rec: &mut Recorder, k: u64, measured: Option<(u64, u64)>) {
        let Some(w) = self.per_step.as_mut() else {
            return;
        };
        if self.latency_error.is_none() {
            let row = match measured {
                Some((rtt, compute)) => writeln!(w, "{k},{rtt},{compute},{}", self.last_lateness),
                None => writeln!(w, "{k},,,{}", self.last_lateness),
            };
            self.latency_error = row.err();
        }
        let (rtt, compute) = measured.unzip();
        rec.record_latency(k, rtt, compute, self.last_lateness);
    }

    fn summary_fields(
        &mut self,
        opts: &ServeOptions,
        samples: u64,
        rt: &RtReport,
    ) -> Map<String, Value> {
        let (mode, wait) = (opts.mode, opts.wait);
        if let Some(w) = self.per_step.as_mut() {
            let _ = w.flush();
        }
        let mut m = Map::new();
        m.insert("run_id".into(), json!(opts.run_id));
        m.insert("seq_gaps".into(), json!(self.seq_gaps));
        m.insert("realtime_setup".into(), json!(rt));
        m.insert("loop_s".into(), json!(self.loop_seconds));
        m.insert("stopped_at_ns".into(), json!(self.stopped_at_ns));
        let steps = samples.saturating_sub(1);
        let rate = if self.loop_seconds > 0.0 {
            steps as f64 / self.loop_seconds
        } else {
            0.0
        };
        m.insert("steps_per_s".into(), json!(rate));
        m.insert("mode".into(), json!(mode));
        m.insert("wait".into(), json!(wait.name()));
        m.insert(
            "latency".into(),
            json!({
                "rtt_ns": percentiles(&self.rtt),
            "compute_ns": percentiles(&self.compute),
                "lateness_ns": percentiles(&self.lateness),
                "warmup_steps": self.warmup_steps,
            }),
        );
        m.insert("missed_deadlines".into(), json!(self.missed_deadlines));
        m.insert("safe_torque_steps".into(), json!(self.safe_torque_steps));
        m.insert("stale_messages".into(), json!(self.stale_messages));
        m.insert("rejected_messages".into(), json!(self.rejected_messages));
        m
    }
}

/// p50/p90/p99/p99.9/max/count of a histogram (ns).
pub fn percentiles(h: &Histogram<u64>) -> Value {
    json!({
        "p50": h.value_at_quantile(0.5),
        "p90": h.value_at_quantile(0.9),
        "p99": h.value_at_quantile(0.99),
        "p999": h.value_at_quantile(0.999),
        "max": h.max(),
        "count": h.len(),
    })
}

/// Serves `scenario` until it completes or fails; always writes the outputs.
pub fn serve(scenario: &Scenario, opts: &ServeOptions) -> Result<ServeReport, ServeError> {
    let rt = shared_io::rt::apply(&opts.realtime_setup);
    match opts.transport {
        TransportKind::Iceoryx2 => {
            quiet_iceoryx2_logging();
            let node = create_node(&node_label("plant", scenario, &opts.run_id))?;
            let ep = PlantEndpoint::plant(&node, &opts.run_id, opts.wait)?;
            let waitset = new_waitset()?;
            let link = IceoryxLink {
                endpoint: &ep,
                waiter: ep.event_waiter(&waitset)?,
            };
            serve_over(&link, scenario, opts, rt)
        }
        #[cfg(not(feature = "zenoh"))]
        TransportKind::Zenoh => Err(shared_io::zenoh_args::unavailable().into()),
        #[cfg(feature = "zenoh")]
        TransportKind::Zenoh => {
            let link = shared_io::zenoh_link::ZenohLink::<StateMsg, CommandMsg>::open(
                &opts.zenoh,
                &opts.run_id,
                shared_io::ipc::Role::Plant,
                opts.wait,
                shared_io::zenoh_link::DEFAULT_LEASE,
            )?;
            serve_over(&link, scenario, opts, rt)
        }
        kind => {
            let link =
                SocketLink::<StateMsg, CommandMsg>::open(kind, &opts.run_id, true, opts.wait)?;
            serve_over(&link, scenario, opts, rt)
        }
    }
}

/// [`serve`] over an open link (any [`Link`]: the transports, or a test's).
pub fn serve_over(
    link: &dyn Link<StateMsg, CommandMsg>,
    scenario: &Scenario,
    opts: &ServeOptions,
    rt: RtReport,
) -> Result<ServeReport, ServeError> {
    let mut plant = build_plant(scenario);
    let layout = Layout {
        state_names: plant.state_names(),
        output_names: plant.output_names(),
        input_names: plant.input_names(),
        controller_state_names: build_controller(scenario)?.state_names(),
    };
    let steps = scenario.steps();
    opts.out.create()?;
    let csv = opts.out.trajectory();
    let mut rec = Recorder::new(
        run_info(scenario, opts.transport.name()),
        layout,
        Reference::from_config(&scenario.reference),
        steps,
        Some(&csv),
    )
    .map_err(|source| OutputError::Io {
        path: csv.clone(),
        source,
    })?
    .with_csv_every(opts.out.record_every)
    .with_mcap(opts.out.mcap.as_deref(), opts.mode == TimingMode::Realtime)
    .map_err(OutputError::from)?;
    let mut figures = FamilyFigures::new(scenario);
    let mut stats = LinkStats::new(if opts.mode == TimingMode::Realtime {
        opts.warmup_steps.min(steps)
    } else {
        0
    });

    let latency_csv = opts.out.dir.join("latency.csv");
    if opts.mode == TimingMode::Realtime {
        let file = std::fs::File::create(&latency_csv).map_err(|source| OutputError::Io {
            path: latency_csv.clone(),
            source,
        })?;
        let mut w = std::io::BufWriter::new(file);
        let _ = writeln!(w, "k,rtt_ns,compute_ns,lateness_ns");
        stats.per_step = Some(w);
    }
    tracing::debug!(
        run_id = %opts.run_id,
        transport = opts.transport.name(),
        steps,
        connect_timeout_s = opts.connect_timeout.as_secs_f64(),
        peer_timeout_s = opts.peer_timeout.as_secs_f64(),
        out = %opts.out.dir.display(),
        "plant ready; waiting for the controller"
    );
    // The figure's fonts now, while the controller starts: not after a fault, on the way out.
    shared_io::plot::warm_up_fonts();
    let end = match link.wait_for_peer(opts.connect_timeout, "controller") {
        WaitOutcome::Message(()) => {
            tracing::info!(run_id = %opts.run_id, mode = ?opts.mode, wait = opts.wait.name(), steps, "controller connected; running");
            let started = Instant::now();
            let end = run_loop(
                scenario,
                opts,
                link,
                plant.as_mut(),
                &mut rec,
                &mut stats,
                &mut figures,
            )?;
            stats.stopped_at_ns = monotonic_ns();
            stats.loop_seconds = started.elapsed().as_secs_f64();
            end
        }
        WaitOutcome::Interrupted => ServeEnd::Interrupted,
        // Only `launch` watches its controller child (shared_io::rt::watch_child).
        WaitOutcome::PeerDied => ServeEnd::PeerLost(format!(
            "the controller process exited before it connected to run {} (its own message says why)",
            opts.run_id
        )),
        _ => match link.refusal() {
            Some(refused) => return Err(refused.into()),
            None => ServeEnd::PeerLost(format!(
                "no controller connected to run {} over {} within {:.1} s",
                opts.run_id,
                opts.transport.name(),
                opts.connect_timeout.as_secs_f64()
            )),
        },
    };

    // Tell the controller how it ended (it exits on END; on ABORT it reports the reason).
    let last = StateMsg {
        seq: rec.samples(),
        t: rec.samples() as f64 * scenario.run.period,
        steps,
        scenario_fingerprint: scenario.fingerprint(),
        wait_strategy: opts.wait.code(),
        flags: if end == ServeEnd::Completed {
            STATE_END
        } else {
            ABORT
        },
        reason: match &end {
            ServeEnd::Completed => reason::NONE,
            ServeEnd::Interrupted => reason::INTERRUPTED,
            ServeEnd::PeerLost(_) => reason::PEER_LOST,
            ServeEnd::Fault(_) => reason::FAULT,
            ServeEnd::Diverged(_) => reason::DIVERGED,
            ServeEnd::Mismatch(_) => reason::MISMATCH,
            ServeEnd::Output(_) => reason::OUTPUT,
        },
        ..StateMsg::default()
    };
    if let Err(e) = link.send(last) {
        tracing::debug!("could not send the final state message: {e}");
    }
    if end != ServeEnd::Completed {
        tracing::warn!(
            "applying the safe torque (zero) and stopping: {}",
            end.describe()
        );
    }
    let latency_written = match stats.latency_error.take() {
        Some(e) => Some(Err(e)),
        None => stats.per_step.as_mut().map(|w| w.flush()),
    };
    let mut extra = stats.summary_fields(opts, rec.samples(), &rt);
    figures.sample_figures(&mut extra);
    let mut summary = rec
        .finish(&end.describe(), extra)
        .map_err(|source| OutputError::Io { path: csv, source })?;
    figures.summary_figures(&mut summary);
    let latency_failed = match latency_written {
        Some(Ok(())) => {
            summary.output_written("latency.csv");
            None
        }
        Some(Err(source)) => {
            let e = OutputError::Io {
                path: latency_csv,
                source,
            };
            summary.output_failed("latency.csv", &e);
            Some(e)
        }
        None => None,
    };
    write_outputs(&opts.out, &mut summary, &rec)?;
    if let Some(e) = latency_failed {
        return Err(e.into());
    }
    Ok(ServeReport { end, summary })
}

fn run_loop(
    scenario: &Scenario,
    opts: &ServeOptions,
    link: &dyn Link<StateMsg, CommandMsg>,
    plant: &mut dyn Plant,
    rec: &mut Recorder,
    stats: &mut LinkStats,
    figures: &mut FamilyFigures,
) -> Result<ServeEnd, ServeError> {
    let h = scenario.run.period;
    let steps = scenario.steps();
    let n_u = plant.input_names().len().min(MAX_INPUT_DIM);
    let fingerprint = scenario.fingerprint();
    let realtime = opts.mode == TimingMode::Realtime;
    let mut u = [0.0; MAX_INPUT_DIM];
    // Start a little after now so the first deadline is not already late.
    let t_start = Instant::now() + Duration::from_millis(2);
    let deadline = |k: u64| t_start + Duration::from_secs_f64(k as f64 * h);
    // Realtime: silence in this process's own running time (a stall of our own is no miss of
    // the controller's); ticks come once per period.
    let mut silence: Option<SilenceClock> = None;
    let max_step = Duration::from_secs_f64(2.0 * h).max(2 * WAIT_SLICE);
    let mut r_norm = f64::NAN;
    let mut values = [0.0; shared_io::messages::MAX_DIAG];
    let mut sent_ns = 0;
    let names = SignalNames {
        state: plant.state_names(),
        input: plant.input_names(),
        controller_state: rec.layout().controller_state_names,
    };
    // Sends x_k; returns its send time, or the divergence if the state is no longer finite.
    let publish = |k: u64, x: &[f64]| -> Result<Result<u64, ServeEnd>, ServeError> {
        if let Some(i) = first_non_finite(x) {
            let d = Divergence {
                k,
                t: k as f64 * h,
                signal: names.describe(NonFinite::State(i)),
                value: x[i],
            };
            return Ok(Err(ServeEnd::Diverged(d.to_string())));
        }
        let mut msg = StateMsg {
            seq: k,
            t: k as f64 * h,
            steps,
            scenario_fingerprint: fingerprint,
            wait_strategy: opts.wait.code(),
            dim: x.len().min(MAX_STATE_DIM) as u32,
            period: h,
            substeps: scenario.run.substeps,
            ..StateMsg::default()
        };
        msg.x[..x.len()].copy_from_slice(x);
        msg.send_time_ns = monotonic_ns();
        link.send(msg)?;
        Ok(Ok(msg.send_time_ns))
    };

    // When the plant woke for the current realtime step (deadline accounting).
    let mut woke = Instant::now();
    // Realtime periods in a row without a command in time: the first holds the last command
    // (sample and hold), every further one applies the safe torque (zero) until it answers.
    let mut missed_in_a_row: u64 = 0;
    let mut last_death_check = Instant::now();
    // Silences shorter than 100 ms are only counted (summary.json), not logged: under load
    // they come by the thousand.
    let quiet_misses = ((0.1 / h).ceil() as u64).max(2);
    for k in 0..=steps {
        let t = k as f64 * h;
        // Messages arrive within microseconds in lockstep, so the waits rarely reach their own
        // signal check: look here too (an atomic load).
        if k % 256 == 0 && termination_requested() {
            return Ok(ServeEnd::Interrupted);
        }
        if realtime {
            stats.last_lateness = wait_until(deadline(k), opts.wait);
            woke = Instant::now();
        }
        // Lockstep publishes x_{k+1} right after integrating (below), so that recording sample
        // k overlaps with the controller's computation; realtime publishes at the deadline.
        if realtime || k == 0 {
            match publish(k, plant.state())? {
                Ok(ns) => sent_ns = ns,
                Err(fault) => return Ok(fault),
            }
        }
        // the statistics after the state is out: nothing but the check and the message
        // between the deadline and the send
        if realtime && k >= stats.warmup_steps {
            stats.lateness.saturating_record(stats.last_lateness.max(1));
        }

        // x_k is out and u_k not yet in: what the step needs from t_k and x_k alone, now
        plant.prepare(t);
        let mut stale = 0;
        let mut ahead = 0;
        let mut accept = |c: &CommandMsg| {
            let ok = c.seq == k || c.flags & ABORT != 0;
            if c.seq < k {
                stale += 1;
            } else if !ok {
                ahead += 1;
            }
            ok
        };
        // Realtime keeps its deadline; lockstep has none and waits while the controller lives.
        let outcome = if realtime {
            link.wait_for(deadline(k + 1), &mut accept)?
        } else {
            wait_while_alive(link, opts.peer_timeout, &mut accept)?
        };
        // A command held only after the step's deadline (or for a step the plant woke for
        // after it) is a missed deadline, whenever the wait noticed the clock: it is dropped as
        // stale and the previous command held, as for one that never came. The peer is alive.
        let outcome = match outcome {
            WaitOutcome::Message(c)
                if realtime
                    && c.flags & ABORT == 0
                    && !crate::process::deadline::deadline_met(
                        deadline(k + 1),
                        woke,
                        Some(Instant::now()),
                    ) =>
            {
                stale += 1;
                silence = None;
                WaitOutcome::TimedOut
            }
            other => other,
        };
        stats.stale_messages += stale;
        stats.seq_gaps += ahead;
        let mut cmd = None;
        let mut latency = None;
        match outcome {
            WaitOutcome::Message(c) if c.flags & ABORT != 0 => {
                return Ok(peer_abort(&c, k, scenario, &names));
            }
            WaitOutcome::Message(c) => {
                silence = None;
                if missed_in_a_row >= quiet_misses {
                    tracing::info!(
                        k,
                        missed = missed_in_a_row,
                        "the controller answers again; its commands apply from this step"
                    );
                }
                missed_in_a_row = 0;
                let received = monotonic_ns();
                let rtt = received.saturating_sub(sent_ns).max(1);
                let compute = c.send_time_ns.saturating_sub(c.recv_time_ns).max(1);
                // recorded after x_{k+1} is out (lockstep): only the clock read is on the path
                latency = Some((rtt, compute));
                if c.flags & COMMAND_REJECTED_STATE != 0 || !c.is_finite() || c.dim as usize != n_u
                {
                    stats.rejected_messages += 1;
                    tracing::warn!(k, "rejected a command with a non-finite or malformed torque; holding the previous one");
                } else {
                    u[..n_u].copy_from_slice(&c.u[..n_u]);
                }
                cmd = Some(c);
            }
            WaitOutcome::TimedOut if realtime => {
                // Warm-up steps are excluded from every statistic (their count is reported).
                if k >= stats.warmup_steps {
                    stats.missed_deadlines += 1;
                }
                stats.record_step_latency(rec, k, None);
                let silent = silence
                    .get_or_insert_with(|| SilenceClock::new(max_step))
                    .tick();
                missed_in_a_row += 1;
                if missed_in_a_row == quiet_misses {
                    tracing::warn!(
                        k,
                        "the controller is silent: missed deadlines, the safe torque (zero) until it answers"
                    );
                }
                if missed_in_a_row >= 2 {
                    u[..n_u].fill(0.0);
                    // Counted like missed_deadlines: warm-up steps are in no statistic.
                    if k >= stats.warmup_steps {
                        stats.safe_torque_steps += 1;
                    }
                }
                // Only a dead controller, or one silent beyond --peer-timeout, ends the run. The
                // death check reads files (iceoryx2's node state): at most every LIVENESS_CHECK,
                // or a plant that fell behind would never catch up.
                let look = last_death_check.elapsed() >= shared_io::ipc::LIVENESS_CHECK;
                if look {
                    last_death_check = Instant::now();
                }
                if look && link.peer_dead() {
                    return Ok(lost(format!(
                        "the controller process died ({}) before answering state {k}",
                        link.death_evidence()
                    )));
                }
                if silent >= opts.peer_timeout {
                    return Ok(lost(format!(
                        "the controller stopped answering: no command for {:.0} ms of running time (from state {k})",
                        silent.as_secs_f64() * 1e3
                    )));
                }
            }
            WaitOutcome::TimedOut => {
                return Ok(lost(format!(
                    "the controller stopped answering: no command for state {k} within {:.0} ms of running time",
                    opts.peer_timeout.as_secs_f64() * 1e3
                )));
            }
            WaitOutcome::PeerDied => {
                return Ok(lost(format!(
                    "the controller process died ({}) before answering state {k}",
                    link.death_evidence()
                )));
            }
            WaitOutcome::PeerLeft => {
                return Ok(lost(format!(
                    "the controller closed its connection before answering state {k}"
                )));
            }
            WaitOutcome::Interrupted => return Ok(ServeEnd::Interrupted),
        }
        // A missed command leaves the diagnostics of the last one received.
        if let Some(c) = &cmd {
            r_norm = c.r_norm;
            values = c.state_values;
        }
        let n_values = rec.layout().controller_state_names.len().min(values.len());
        let n_x = plant.state().len().min(MAX_STATE_DIM);
        let mut xk = [0.0; MAX_STATE_DIM];
        xk[..n_x].copy_from_slice(&plant.state()[..n_x]);
        let mut fault = None;
        if k < steps {
            plant.step(t, h, &u[..n_u]);
            if !realtime {
                match publish(k + 1, plant.state())? {
                    Ok(ns) => sent_ns = ns,
                    Err(f) => fault = Some(f),
                }
            }
        }
        if let Some((rtt, compute)) = latency {
            if k >= stats.warmup_steps {
                stats.rtt.saturating_record(rtt);
                stats.compute.saturating_record(compute);
            }
            stats.record_step_latency(rec, k, Some((rtt, compute)));
        }
        let sample = crate::closed_loop::SampleView {
            k,
            t,
            x: &xk[..n_x],
            u: &u[..n_u],
            r_norm,
            controller_state: &values[..n_values],
        };
        rec.record(&sample);
        figures.record(&sample);
        if let Some(f) = fault {
            return Ok(f);
        }
        if let Some(why) = output_failure(rec, stats, opts) {
            // The first failed write ends the run (safe torque, the controller told why): a
            // run that goes on without its outputs would end with nothing to show for it.
            tracing::error!(k, "{why}; stopping the run");
            return Ok(ServeEnd::Output(why));
        }
    }
    Ok(ServeEnd::Completed)
}

/// `output error: …` once a write of trajectory.csv, the MCAP log or latency.csv has failed.
#[inline]
fn output_failure(rec: &Recorder, stats: &LinkStats, opts: &ServeOptions) -> Option<String> {
    if let Some(f) = rec.write_failure() {
        return Some(format!("{}{f}", shared_io::recorder::OUTPUT_ERROR));
    }
    stats.latency_error.as_ref().map(|e| {
        format!(
            "{}cannot write {}: {e}",
            shared_io::recorder::OUTPUT_ERROR,
            opts.out.dir.join("latency.csv").display()
        )
    })
}

/// How the run ends when the controller sends ABORT before answering state `k`.
fn peer_abort(c: &CommandMsg, k: u64, scenario: &Scenario, names: &SignalNames) -> ServeEnd {
    let h = scenario.run.period;
    match c.reason {
        reason::MISMATCH_PERIOD => ServeEnd::Mismatch(format!(
            "the controller runs another control period than this plant's run.period = {h} s: \
             pass the same --period to both sides (or to neither)"
        )),
        reason::MISMATCH_SUBSTEPS => ServeEnd::Mismatch(format!(
            "the controller runs another run.substeps than this plant's {}: start both sides \
             with the same scenario file",
            scenario.run.substeps
        )),
        reason::MISMATCH_WAIT => ServeEnd::Mismatch(
            "the controller uses another --wait strategy: use the same on both sides".to_owned(),
        ),
        code if reason::is_mismatch(code) => ServeEnd::Mismatch(format!(
            "the controller runs a different scenario than this plant's {}: start both sides \
             with the same scenario file",
            scenario.name
        )),
        reason::DIVERGED => {
            // The controller's ABORT carries the values it computed; name the first bad one.
            let n_u = names.input.len().min(MAX_INPUT_DIM);
            let n_c = names.controller_state.len().min(c.state_values.len());
            let view = crate::closed_loop::SampleView {
                k,
                t: k as f64 * h,
                x: &[],
                u: &c.u[..n_u],
                r_norm: c.r_norm,
                controller_state: &c.state_values[..n_c],
            };
            let (signal, value) = view.first_non_finite().map_or_else(
                || ("a controller value".to_owned(), f64::NAN),
                |w| (names.describe(w), view.value(w)),
            );
            let d = Divergence {
                k,
                t: view.t,
                signal,
                value,
            };
            ServeEnd::Diverged(format!("{d} (computed by the controller)"))
        }
        other => ServeEnd::PeerLost(format!(
            "the controller {} and stopped before answering state {k}",
            reason::describe(other)
        )),
    }
}

fn lost(msg: String) -> ServeEnd {
    ServeEnd::PeerLost(msg)
}

/// Waits until `deadline` in the way the wait strategy allows; returns the lateness (ns).
/// `spin-yield` sleeps most of the way as `event` does once a yield shows the cores busy
/// ([`shared_io::contention`]).
pub fn wait_until(deadline: Instant, wait: WaitStrategy) -> u64 {
    static CONTENTION: shared_io::contention::Contention = shared_io::contention::Contention::new();
    let mut yielding = (wait == WaitStrategy::SpinYield).then(|| CONTENTION.begin());
    loop {
        let now = Instant::now();
        if now >= deadline {
            return (now - deadline).as_nanos() as u64;
        }
        let left = deadline - now;
        match wait {
            WaitStrategy::Spin => std::hint::spin_loop(),
            // polls by yielding; once the cores are seen busy, as `event`
            WaitStrategy::SpinYield if !yielding.as_mut().is_some_and(|y| y.yield_once()) => {}
            WaitStrategy::SpinYield | WaitStrategy::Event => {
                if left > Duration::from_micros(200) {
                    std::thread::sleep(left - Duration::from_micros(150));
                } else {
                    std::thread::yield_now();
                }
            }
        }
    }
}
