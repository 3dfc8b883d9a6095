//! The controller as its own process: receives the plant state x_k over iceoryx2, answers with
//! u_k, then advances its internal state — the sampled-data contract of docs/semantics.md with a
//! transport in the middle. The torque is sent *before* the weight update, so the update is off
//! the plant's round-trip path.
//!
//! The controller also records what it saw (trajectory.csv, summary.json, tracking.png with
//! `transport` "iceoryx2"), so that if the plant dies, the survivor still leaves every sample
//! computed so far.

use crate::from_scenario::build_loop_controller;
use crate::loop_controller::LoopController;
use serde_json::{json, Map};
use shared_io::ipc::{
    create_node, new_waitset, node_label, quiet_iceoryx2_logging, termination_requested,
    ControllerEndpoint, IpcError, WaitOutcome, WaitStrategy,
};
use shared_io::messages::{
    monotonic_ns, reason, CommandMsg, StateMsg, ABORT, COMMAND_REJECTED_STATE, MAX_INPUT_DIM,
    STATE_END,
};
use shared_io::recorder::{
    write_outputs, Layout, OutputError, OutputPaths, PlotBuffer, Recorder, RunInfo, SampleView,
    Summary,
};
use shared_io::rt::{RtReport, RtRequest};
use shared_io::transport::{wait_while_alive, IceoryxLink, Link, SocketLink, TransportKind};
use shared_types::reference::Reference;
use shared_types::sample::MAX_STATE_VALUES;
use shared_types::sample::{Divergence, SignalNames};
use shared_types::Scenario;
use std::time::Duration;

/// How to run the controller process.
#[derive(Debug, Clone)]
pub struct ControllerOptions {
    pub run_id: String,
    pub transport: TransportKind,
    /// Core pinning, SCHED_FIFO, mlockall (measurements; refusals are reported, not fatal).
    pub realtime_setup: RtRequest,
    pub wait: WaitStrategy,
    pub out: OutputPaths,
    pub connect_timeout: Duration,
    /// How long the plant may stay silent (beyond two periods) before the controller gives up.
    pub peer_timeout: Duration,
    /// Endpoints and security of `--transport zenoh`.
    pub zenoh: shared_io::zenoh_args::ZenohArgs,
    /// The learned state to start from (`--initial-state`, checked against the scenario).
    pub initial_state: Option<crate::process::initial_state::InitialState>,
}

/// How long a controller that sent the plant an ABORT waits for it to read it and leave.
pub const ABORT_LINGER: Duration = Duration::from_millis(200);

/// How the controller's run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerEnd {
    Completed,
    PeerLost(String),
    Interrupted,
    Mismatch(String),
    /// A value this controller computed, or the plant state, became non-finite.
    Diverged(String),
    /// This side's outputs could not be written (a full disk): `output error: cannot write …`.
    /// The run stops at the first failed write.
    Output(String),
}

impl ControllerEnd {
    pub fn describe(&self) -> String {
        match self {
            ControllerEnd::Completed => "completed".into(),
            ControllerEnd::PeerLost(s)
            | ControllerEnd::Mismatch(s)
            | ControllerEnd::Diverged(s)
            | ControllerEnd::Output(s) => s.clone(),
            ControllerEnd::Interrupted => "interrupted (SIGINT/SIGTERM)".into(),
        }
    }
    /// 0 completed, 1 peer lost or an output not written, 2 configuration mismatch,
    /// 3 diverged, 130 interrupted.
    pub fn exit_code(&self) -> u8 {
        match self {
            ControllerEnd::Completed => 0,
            ControllerEnd::PeerLost(_) | ControllerEnd::Output(_) => 1,
            ControllerEnd::Mismatch(_) => 2,
            ControllerEnd::Diverged(_) => 3,
            ControllerEnd::Interrupted => 130,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// The scenario's controller cannot be built.
    #[error("cannot build the controller: {0}")]
    Build(#[from] crate::build_error::BuildError),
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The `--initial-state` file does not fit this controller.
    #[error(transparent)]
    InitialState(#[from] crate::process::initial_state::InitialStateError),
}

/// The outcome; `summary` is `None` if no state ever arrived (nothing to record).
#[derive(Debug)]
pub struct ControllerReport {
    pub end: ControllerEnd,
    pub summary: Option<Summary>,
    pub answered: u64,
}

struct Run {
    rec: Recorder,
    rejected: u64,
    seq_gaps: u64,
}

/// Runs the controller side of `scenario` until the plant ends the run or a fault occurs.
pub fn run_controller(
    scenario: &Scenario,
    opts: &ControllerOptions,
) -> Result<ControllerReport, ControllerError> {
    let rt = shared_io::rt::apply(&opts.realtime_setup);
    // Everything before the first state is done before this side's ports exist: the plant
    // starts its run (its first deadline 2 ms on) as soon as it sees them.
    let ready = Ready::new(scenario, opts)?;
    match opts.transport {
        TransportKind::Iceoryx2 => {
            quiet_iceoryx2_logging();
            let node = create_node(&node_label("controller", scenario, &opts.run_id))?;
            let ep = ControllerEndpoint::controller(&node, &opts.run_id, opts.wait)?;
            let waitset = new_waitset()?;
            let link = IceoryxLink {
                endpoint: &ep,
                waiter: ep.event_waiter(&waitset)?,
            };
            control_over(&link, ready, scenario, opts, rt)
        }
        #[cfg(not(feature = "zenoh"))]
        TransportKind::Zenoh => Err(shared_io::zenoh_args::unavailable().into()),
        #[cfg(feature = "zenoh")]
        TransportKind::Zenoh => {
            let link = shared_io::zenoh_link::ZenohLink::<CommandMsg, StateMsg>::open(
                &opts.zenoh,
                &opts.run_id,
                shared_io::ipc::Role::Controller,
                opts.wait,
                shared_io::zenoh_link::DEFAULT_LEASE,
            )?;
            control_over(&link, ready, scenario, opts, rt)
        }
        kind => {
            let link =
                SocketLink::<CommandMsg, StateMsg>::open(kind, &opts.run_id, false, opts.wait)?;
            control_over(&link, ready, scenario, opts, rt)
        }
    }
}

/// The controller, built and warm-started, and what the run's first state would otherwise
/// wait for.
struct Ready {
    ctrl: Box<dyn LoopController>,
    /// The recorder is made with the plant's first state, which says how long the run is; its
    /// figure buffer (up to 12 MB to fault in) is made beforehand for the run this side
    /// expects, or the plant would wait for it on the first step (a realtime run's first
    /// deadlines missed).
    plot_buffer: Option<PlotBuffer>,
}

impl Ready {
    fn new(scenario: &Scenario, opts: &ControllerOptions) -> Result<Self, ControllerError> {
        let mut ctrl = build_loop_controller(scenario)?;
        if let Some(initial) = &opts.initial_state {
            initial.apply(ctrl.as_mut())?;
            tracing::info!(file = %initial.file.display(), "warm start: the learned state loaded");
        }
        // The figure's fonts now, before the run: not after a fault, on the way out.
        shared_io::plot::warm_up_fonts();
        Ok(Self {
            ctrl,
            plot_buffer: Some(PlotBuffer::for_steps(scenario.steps())),
        })
    }
}

fn control_over(
    ep: &dyn Link<CommandMsg, StateMsg>,
    ready: Ready,
    scenario: &Scenario,
    opts: &ControllerOptions,
    rt: RtReport,
) -> Result<ControllerReport, ControllerError> {
    let Ready {
        mut ctrl,
        mut plot_buffer,
    } = ready;
    let layout = scenario.plant.layout();
    let fingerprint = scenario.fingerprint();
    let h = scenario.run.period;
    let n_c = ctrl.state_names().len().min(MAX_STATE_VALUES);
    let n_u = layout.input_names.len().min(MAX_INPUT_DIM);
    let n_x = layout.state_names.len();
    tracing::debug!(
        controller = ctrl.kind(),
        states = n_x,
        inputs = n_u,
        state_values = n_c,
        period_s = h,
        fingerprint = format_args!("{fingerprint:016x}"),
        connect_timeout_s = opts.connect_timeout.as_secs_f64(),
        peer_timeout_s = opts.peer_timeout.as_secs_f64(),
        "controller built; waiting for the plant"
    );

    match ep.wait_for_peer(opts.connect_timeout, "plant") {
        WaitOutcome::Message(()) => tracing::info!(run_id = %opts.run_id, "plant connected"),
        WaitOutcome::Interrupted => {
            return Ok(ControllerReport {
                end: ControllerEnd::Interrupted,
                summary: None,
                answered: 0,
            })
        }
        _ => {
            if let Some(refused) = ep.refusal() {
                return Err(refused.into());
            }
            return Ok(ControllerReport {
                end: ControllerEnd::PeerLost(format!(
                    "no plant connected to run {} over {} within {:.1} s",
                    opts.run_id,
                    opts.transport.name(),
                    opts.connect_timeout.as_secs_f64()
                )),
                summary: None,
                answered: 0,
            });
        }
    }

    let mut run: Option<Run> = None;
    let mut expected: u64 = 0;
    let mut answered: u64 = 0;
    let mut u = [0.0; MAX_INPUT_DIM];
    let mut values = [0.0; MAX_STATE_VALUES];
    // The plant sends every period (realtime) or at once (lockstep).
    let silence = opts.peer_timeout + Duration::from_secs_f64(2.0 * h);
    let abort = |code: u32, seq: u64| CommandMsg {
        seq,
        flags: ABORT,
        reason: code,
        ..CommandMsg::default()
    };

    let end = loop {
        if answered % 256 == 0 && termination_requested() {
            let _ = ep.send(abort(reason::INTERRUPTED, expected));
            break ControllerEnd::Interrupted;
        }
        // No deadline: the plant is given up only if it died, left, or stayed silent for
        // `silence` of this process's own running time.
        let outcome = wait_while_alive(ep, silence, &mut |s: &StateMsg| {
            s.seq >= expected || s.flags & (STATE_END | ABORT) != 0
        })?;
        let s = match outcome {
            WaitOutcome::Message(s) => s,
            WaitOutcome::TimedOut => {
                let _ = ep.send(abort(reason::PEER_LOST, expected));
                break ControllerEnd::PeerLost(format!(
                    "the plant stopped sending: no state {expected} within {:.0} ms of running time",
                    silence.as_secs_f64() * 1e3
                ));
            }
            WaitOutcome::PeerDied => {
                break ControllerEnd::PeerLost(format!(
                    "the plant process died ({}) before sending state {expected}",
                    ep.death_evidence()
                ))
            }
            WaitOutcome::PeerLeft => {
                break ControllerEnd::PeerLost(format!(
                    "the plant closed its connection before sending state {expected}"
                ))
            }
            WaitOutcome::Interrupted => {
                let _ = ep.send(abort(reason::INTERRUPTED, expected));
                break ControllerEnd::Interrupted;
            }
        };
        if s.flags & STATE_END != 0 {
            break ControllerEnd::Completed;
        }
        if s.flags & ABORT != 0 && s.reason == reason::DIVERGED {
            break ControllerEnd::Diverged(format!(
                "diverged at t = {}: the plant state became non-finite (named in the plant's summary.json)",
                s.t
            ));
        }
        if s.flags & ABORT != 0 {
            break ControllerEnd::PeerLost(format!(
                "the plant {} and ended the run after {expected} states",
                reason::describe(s.reason)
            ));
        }
        if s.dim as usize != n_x {
            // Another arm (or another plant) on the other side: its state is not ours to read.
            let _ = ep.send(abort(reason::MISMATCH, s.seq));
            break ControllerEnd::Mismatch(format!(
                "the plant sends states of {} values; this controller's plant ({} of {}) has {n_x} ({}): start both sides with the same scenario file",
                s.dim,
                scenario.plant.kind(),
                scenario.name,
                layout.state_names.join(", ")
            ));
        }
        if s.scenario_fingerprint != fingerprint {
            let (code, msg) = mismatch(scenario, &s);
            let _ = ep.send(abort(code, s.seq));
            break ControllerEnd::Mismatch(msg);
        }
        if s.wait_strategy != opts.wait.code() {
            let _ = ep.send(abort(reason::MISMATCH_WAIT, s.seq));
            break ControllerEnd::Mismatch(format!(
                "the plant waits with --wait {}, this controller with --wait {}: use the same on both sides",
                WaitStrategy::from_code(s.wait_strategy).map_or("?", |w| w.name()),
                opts.wait.name()
            ));
        }
        let recv = monotonic_ns();
        let r = run.get_or_insert_with(|| Run {
            rec: new_recorder(
                scenario,
                ctrl.state_names(),
                s.steps,
                &opts.out,
                opts.transport,
                // made by Ready, taken at the one first state
                plot_buffer
                    .take()
                    .unwrap_or_else(|| PlotBuffer::for_steps(s.steps)),
            ),
            rejected: 0,
            seq_gaps: 0,
        });
        if s.seq > expected {
            r.seq_gaps += s.seq - expected;
        }
        if !s.is_finite() || s.dim as usize != n_x {
            // Never fed to the controller: hold the previous command and say so.
            r.rejected += 1;
            tracing::warn!(
                k = s.seq,
                "rejected a state with non-finite or missing values"
            );
            let mut c = CommandMsg {
                seq: s.seq,
                flags: COMMAND_REJECTED_STATE,
                dim: n_u as u32,
                recv_time_ns: recv,
                ..CommandMsg::default()
            };
            c.u[..n_u].copy_from_slice(&u[..n_u]);
            c.send_time_ns = monotonic_ns();
            ep.send(c)?;
            expected = s.seq + 1;
            continue;
        }
        let x = &s.x[..s.dim as usize];
        ctrl.control(s.t, x, &mut u[..n_u]);
        ctrl.state_values(&mut values);
        let view = SampleView {
            k: s.seq,
            t: s.t,
            x,
            u: &u[..n_u],
            r_norm: ctrl.r_norm(),
            controller_state: &values[..n_c],
        };
        if let Some(which) = view.first_non_finite() {
            // Never sent as a command: the ABORT carries the non-finite values so that the
            // plant can name them; the sample is not recorded.
            let mut c = abort(reason::DIVERGED, s.seq);
            c.u[..n_u].copy_from_slice(&u[..n_u]);
            c.r_norm = view.r_norm;
            c.state_values = values;
            c.dim = n_u as u32;
            c.n_state_values = n_c as u32;
            let _ = ep.send(c);
            let names = SignalNames {
                state: layout.state_names,
                input: layout.input_names,
                controller_state: ctrl.state_names(),
            };
            break ControllerEnd::Diverged(
                Divergence {
                    k: s.seq,
                    t: s.t,
                    signal: names.describe(which),
                    value: view.value(which),
                }
                .to_string(),
            );
        }
        let mut c = CommandMsg {
            seq: s.seq,
            dim: n_u as u32,
            n_state_values: n_c as u32,
            r_norm: ctrl.r_norm(),
            state_values: values,
            recv_time_ns: recv,
            ..CommandMsg::default()
        };
        c.u[..n_u].copy_from_slice(&u[..n_u]);
        c.send_time_ns = monotonic_ns();
        ep.send(c)?;
        answered += 1;
        // Off the round-trip path: record, then advance the weights to t_{k+1}.
        r.rec.record(&SampleView {
            k: s.seq,
            t: s.t,
            x,
            u: &u[..n_u],
            r_norm: c.r_norm,
            controller_state: &values[..n_c],
        });
        if let Some(f) = r.rec.write_failure() {
            // The first failed write ends the run: the plant applies the safe torque.
            let why = format!("{}{f}", shared_io::recorder::OUTPUT_ERROR);
            tracing::error!(k = s.seq, "{why}; stopping the run");
            let _ = ep.send(abort(reason::OUTPUT, s.seq + 1));
            break ControllerEnd::Output(why);
        }
        if s.seq < s.steps {
            ctrl.advance(h);
            // t_{k+1} as the plant forms it (k·h): what depends on t alone, before x_{k+1}
            ctrl.prepare((s.seq + 1) as f64 * h);
        }
        expected = s.seq + 1;
    };

    // CLOCK_MONOTONIC (ns) at which this side stopped (the fault campaign's detection time).
    let stopped_at_ns = monotonic_ns();
    let summary = match run.as_mut() {
        Some(r) => {
            let mut extra = Map::new();
            extra.insert("side".into(), json!("controller"));
            extra.insert("stopped_at_ns".into(), json!(stopped_at_ns));
            extra.insert("run_id".into(), json!(opts.run_id));
            extra.insert("realtime_setup".into(), json!(rt));
            extra.insert("wait".into(), json!(opts.wait.name()));
            extra.insert("rejected_messages".into(), json!(r.rejected));
            extra.insert("seq_gaps".into(), json!(r.seq_gaps));
            extra.insert(
                "initial_state".into(),
                json!(opts
                    .initial_state
                    .as_ref()
                    .map(|i| i.file.display().to_string())),
            );
            ctrl.run_figures(&mut |name, value| {
                extra.insert(name.into(), json!(value));
            });
            let mut summary =
                r.rec
                    .finish(&end.describe(), extra)
                    .map_err(|source| OutputError::Io {
                        path: opts.out.trajectory(),
                        source,
                    })?;
            // The checkpoint before summary.json, which is written last with every outcome.
            let checkpoint = crate::process::initial_state::write_state_file(
                &opts.out.dir,
                scenario,
                ctrl.as_ref(),
            );
            match &checkpoint {
                Ok(true) => summary.output_written("controller_state.bin"),
                Ok(false) => {}
                Err(e) => summary.output_failed("controller_state.bin", e),
            }
            write_outputs(&opts.out, &mut summary, &r.rec)?;
            checkpoint?;
            Some(summary)
        }
        None => None,
    };
    // Every end but these two sent the plant an ABORT. Keep the ports open until the plant has
    // read it and left (or ABORT_LINGER at most): iceoryx2 drops a gone publisher's unread
    // samples, and a plant that misses the ABORT only sees this side leave (a mismatch, refused
    // at the first state with nothing to write, lost it that way).
    if !matches!(end, ControllerEnd::Completed | ControllerEnd::PeerLost(_)) {
        let _ = ep.wait_for(std::time::Instant::now() + ABORT_LINGER, &mut |_| false);
    }
    Ok(ControllerReport {
        end,
        summary,
        answered,
    })
}

/// The abort code and message of a state whose scenario fingerprint differs from ours: names the
/// control period or sub-steps when only they differ.
fn mismatch(scenario: &Scenario, s: &StateMsg) -> (u32, String) {
    let mut theirs = scenario.clone();
    theirs.run.period = s.period;
    theirs.run.substeps = s.substeps;
    let only_timing = theirs.fingerprint() == s.scenario_fingerprint;
    if only_timing && s.period != scenario.run.period {
        return (
            reason::MISMATCH_PERIOD,
            format!(
                "the plant runs run.period = {} s, this controller {} s: pass the same --period to \
                 both sides (or to neither)",
                s.period, scenario.run.period
            ),
        );
    }
    if only_timing {
        return (
            reason::MISMATCH_SUBSTEPS,
            format!(
                "the plant runs run.substeps = {}, this controller {}: start both sides with the \
                 same scenario file",
                s.substeps, scenario.run.substeps
            ),
        );
    }
    (
        reason::MISMATCH,
        format!(
            "the plant runs a different scenario than {} (fingerprint {:016x}, ours {:016x}; \
             its run.period = {} s, ours {} s): start both sides with the same scenario file",
            scenario.name,
            s.scenario_fingerprint,
            scenario.fingerprint(),
            s.period,
            scenario.run.period
        ),
    )
}

fn new_recorder(
    scenario: &Scenario,
    controller_state_names: &'static [&'static str],
    steps: u64,
    out: &OutputPaths,
    transport: TransportKind,
    plot: PlotBuffer,
) -> Recorder {
    let info = RunInfo {
        scenario: scenario.name.clone(),
        plant: scenario.plant.kind().to_owned(),
        controller: scenario.controller.kind().to_owned(),
        transport: transport.name().to_owned(),
        period_s: scenario.run.period,
        duration_s: steps as f64 * scenario.run.period,
    };
    let layout = Layout {
        state_names: scenario.plant.layout().state_names,
        output_names: scenario.plant.layout().output_names,
        input_names: scenario.plant.layout().input_names,
        controller_state_names,
    };
    let csv = out.trajectory();
    let attempt = out.create().map_err(|e| e.to_string()).and_then(|_| {
        Recorder::made_in_run(
            info.clone(),
            layout.clone(),
            Reference::from_config(&scenario.reference),
            steps,
            Some(&csv),
            plot,
        )
        .map(|r| r.with_csv_every(out.record_every))
        .map_err(|e| format!("cannot write {}: {e}", csv.display()))
    });
    attempt.unwrap_or_else(|e| {
        // Keep controlling: the plant's outputs matter more than ours. Record without a CSV.
        tracing::error!("{e}; recording this side's summary without trajectory.csv");
        Recorder::new(
            info,
            layout,
            Reference::from_config(&scenario.reference),
            steps,
            None,
        )
        .expect("a recorder without a file cannot fail")
    })
}
