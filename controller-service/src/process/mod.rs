//! The controller process's command line: `controller-service` runs it, and so does
//! `plant-service launch` (as its own hidden `controller` subcommand, so the controller it
//! spawns is always built from the same sources as the plant).

pub mod initial_state;
pub mod serve;

use crate::process::serve::{run_controller, ControllerOptions};
use clap::Parser;
use shared_io::cli::{parse_seconds, scenario_path};
use shared_io::ipc::WaitStrategy;
use shared_io::recorder::OutputPaths;
use shared_io::rt::RtRequest;
use shared_io::transport::TransportKind;
use shared_types::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// The controller process's flags.
#[derive(Parser, Debug, Clone)]
#[command(
    name = "controller-service",
    version,
    about = "Controller side of the NN robot-control co-simulation (Lewis, Jagannathan & Yeşildirek 1999)",
    long_about = "Waits for the plant process of the same run id (plant-service serve), answers every \
                  state with a torque over iceoryx2 shared memory, and exits when the plant ends the run.\n\
                  Start order does not matter. Writes what it saw to --out (trajectory.csv, summary.json, \
                  tracking.png). Exit codes: 0 completed, 1 plant lost or an output not written, 2 bad input or mismatch, 3 diverged \
                  (a non-finite state, torque or controller value), 130 interrupted.\n\
                  Logging honours RUST_LOG."
)]
pub struct ControllerCli {
    /// Scenario file (TOML); must be the plant's. Default: scenarios/ex4_3_1_two_layer_nn.toml.
    pub scenario: Option<PathBuf>,
    /// Run id naming the iceoryx2 services (nncontrol/<ID>/...). Default: the scenario name.
    #[arg(long)]
    pub run_id: Option<String>,
    /// Wait strategy: spin (busy polling), spin-yield, or event (blocking WaitSet). Must match the plant's.
    #[arg(long, default_value = "spin-yield")]
    pub wait: WaitStrategy,
    /// Output directory. Default: results/<run id>/controller/.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seconds to wait for the plant to appear.
    #[arg(long, default_value = "30", value_parser = parse_seconds)]
    pub connect_timeout: Duration,
    /// Seconds the plant may stay silent (plus two periods), counted in this process's own
    /// running time, before the run is declared lost (a dead plant is detected at once).
    #[arg(long, default_value = "2", value_parser = parse_seconds)]
    pub peer_timeout: Duration,
    /// Override the scenario's run.period (must match the plant's; e.g. 1ms, 0.001).
    #[arg(long, allow_negative_numbers = true, value_parser = shared_io::cli::parse_time)]
    pub period: Option<f64>,
    /// Override the scenario's run.duration (the plant's, which ends the run; this sizes the
    /// output check; e.g. 10s, 500ms).
    #[arg(long, allow_negative_numbers = true, value_parser = shared_io::cli::parse_time)]
    pub duration: Option<f64>,
    /// Transport: iceoryx2, zenoh, uds or udp (must match the plant's).
    #[arg(long, default_value = "iceoryx2")]
    pub transport: TransportKind,
    #[command(flatten)]
    pub zenoh: shared_io::zenoh_args::ZenohArgs,
    /// Pin this process to a core.
    #[arg(long)]
    pub pin_core: Option<usize>,
    /// Run with SCHED_FIFO at this priority (1..=99) if the system allows it.
    #[arg(long)]
    pub rt_priority: Option<i32>,
    /// Lock all memory (mlockall) if the system allows it.
    #[arg(long)]
    pub mlock: bool,
    /// Write only every N-th sample (and the last) to trajectory.csv; the statistics and
    /// trajectory_digest still cover every sample.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub record_every: u64,
    /// Run even if the estimated output exceeds the 2 GiB limit (free disk space is still
    /// checked).
    #[arg(long)]
    pub allow_large_output: bool,
    /// Warm start: load this controller_state.bin (written at the end of a run of the same
    /// scenario) before the first sample. A file of another scenario, controller or size, a
    /// damaged one or one holding a non-finite number is refused (exit 2).
    #[arg(long, value_name = "FILE")]
    pub initial_state: Option<PathBuf>,
}

/// Parses the process's command line and runs it.
pub fn main() -> ExitCode {
    shared_io::cli::init_logging();
    shared_io::ipc::quiet_iceoryx2_logging();
    run(ControllerCli::parse())
}

/// Runs the controller process with parsed flags (logging already set up); the exit code is
/// 0 completed, 1 plant lost, 2 bad input or mismatch, 3 diverged, 130 interrupted.
pub fn run(cli: ControllerCli) -> ExitCode {
    let path = scenario_path(cli.scenario);
    let loaded = Scenario::load(&path).and_then(|mut s| {
        if let Some(p) = cli.period {
            s.run.period = p;
        }
        if let Some(d) = cli.duration {
            s.run.duration = d;
        }
        if cli.period.is_some() || cli.duration.is_some() {
            s.validate(&path)?;
        }
        Ok(s)
    });
    let scenario = match loaded {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let run_id = cli.run_id.unwrap_or_else(|| scenario.name.clone());
    let out = OutputPaths::new(
        cli.out
            .unwrap_or_else(|| PathBuf::from("results").join(&run_id).join("controller")),
    )
    .with_record_every(cli.record_every);
    let layout = scenario.plant.layout();
    let columns = 2
        + layout.state_names.len() as u64
        + 2 * layout.output_names.len() as u64
        + layout.input_names.len() as u64
        + shared_types::sample::MAX_STATE_VALUES as u64;
    let samples = scenario.steps() + 1;
    if let Err(e) = shared_io::recorder::check_output_size(
        &out.dir,
        shared_io::recorder::estimate_csv_bytes(columns, samples, cli.record_every),
        samples,
        shared_io::recorder::DEFAULT_OUTPUT_LIMIT_BYTES,
        cli.allow_large_output,
    ) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let initial_state = match cli
        .initial_state
        .as_deref()
        .map(|f| initial_state::InitialState::load(f, &scenario))
        .transpose()
    {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let opts = ControllerOptions {
        run_id,
        transport: cli.transport,
        realtime_setup: RtRequest {
            pin_core: cli.pin_core,
            fifo_priority: cli.rt_priority,
            mlock: cli.mlock,
        },
        wait: cli.wait,
        out,
        connect_timeout: cli.connect_timeout,
        peer_timeout: cli.peer_timeout,
        zenoh: cli.zenoh,
        initial_state,
    };
    match run_controller(&scenario, &opts) {
        Ok(report) => {
            let code = report.end.exit_code();
            if code == 0 {
                tracing::info!(answered = report.answered, out = %opts.out.dir.display(), "run completed");
            } else {
                eprintln!("controller-service: {}", report.end.describe());
            }
            ExitCode::from(code)
        }
        // An output that could not be written: 1, as the plant's (summary.json says which).
        Err(e @ crate::process::serve::ControllerError::Output(_)) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
