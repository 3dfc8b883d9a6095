//! The controller process: runs the scenario's controller against a plant process over iceoryx2.

use clap::Parser;
use controller_service::serve::{run_controller, ControllerOptions};
use shared_types::cli::{parse_seconds, scenario_path};
use shared_types::ipc::WaitStrategy;
use shared_types::recorder::OutputPaths;
use shared_types::rt::RtRequest;
use shared_types::transport::TransportKind;
use shared_types::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(
    name = "controller-service",
    version,
    about = "Controller side of the NN robot-control co-simulation (Lewis, Jagannathan & Yeşildirek 1999)",
    long_about = "Waits for the plant process of the same run id (plant-service serve), answers every \
                  state with a torque over iceoryx2 shared memory, and exits when the plant ends the run.\n\
                  Start order does not matter. Writes what it saw to --out (trajectory.csv, summary.json, \
                  tracking.png). Exit codes: 0 completed, 1 plant lost, 2 bad input or mismatch, 130 interrupted.\n\
                  Logging honours RUST_LOG."
)]
struct Cli {
    /// Scenario file (TOML); must be the plant's. Default: scenarios/ex4_3_1_two_layer_nn.toml.
    scenario: Option<PathBuf>,
    /// Run id naming the iceoryx2 services (nncontrol/<ID>/...). Default: the scenario name.
    #[arg(long)]
    run_id: Option<String>,
    /// Wait strategy: spin (busy polling), spin-yield, or event (blocking WaitSet). Must match the plant's.
    #[arg(long, default_value = "spin-yield")]
    wait: WaitStrategy,
    /// Output directory. Default: results/<run id>/controller/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seconds to wait for the plant to appear.
    #[arg(long, default_value = "30", value_parser = parse_seconds)]
    connect_timeout: Duration,
    /// Seconds the plant may stay silent (plus two periods) before the run is declared lost.
    #[arg(long, default_value = "0.1", value_parser = parse_seconds)]
    peer_timeout: Duration,
    /// Override the scenario's run.period (must match the plant's).
    #[arg(long, allow_negative_numbers = true)]
    period: Option<f64>,
    /// Transport: iceoryx2, uds or udp (must match the plant's).
    #[arg(long, default_value = "iceoryx2")]
    transport: TransportKind,
    /// Pin this process to a core.
    #[arg(long)]
    pin_core: Option<usize>,
    /// Run with SCHED_FIFO at this priority (1..=99) if the system allows it.
    #[arg(long)]
    rt_priority: Option<i32>,
    /// Lock all memory (mlockall) if the system allows it.
    #[arg(long)]
    mlock: bool,
}

fn main() -> ExitCode {
    shared_types::cli::init_logging();
    shared_types::ipc::quiet_iceoryx2_logging();
    let cli = Cli::parse();
    let path = scenario_path(cli.scenario);
    let loaded = Scenario::load(&path).and_then(|mut s| {
        if let Some(p) = cli.period {
            s.run.period = p;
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
    );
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
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
