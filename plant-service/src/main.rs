//! The plant process: `simulate` (one process), `serve` and `launch` (two processes).

use clap::{Parser, Subcommand};
use plant_service::simulate::{simulate, with_duration, OutputPaths};
use shared_types::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The default scenario (the two-layer NN of Table 4.3.2).
const DEFAULT_SCENARIO: &str = "scenarios/ex4_3_1_two_layer_nn.toml";

#[derive(Parser, Debug)]
#[command(
    name = "plant-service",
    version,
    about = "Plant side of the NN robot-control co-simulation (Lewis, Jagannathan & Yeşildirek 1999)",
    long_about = "Runs the plant of a scenario. `simulate` closes the loop in this one process.\n\
                  Outputs: trajectory.csv, summary.json and tracking.png in --out.\n\
                  Logging honours RUST_LOG (e.g. RUST_LOG=debug)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Closed loop in one process (the reference for every other transport).
    Simulate(CommonArgs),
}

#[derive(clap::Args, Debug)]
struct CommonArgs {
    /// Scenario file (TOML). Default: scenarios/ex4_3_1_two_layer_nn.toml.
    scenario: Option<PathBuf>,
    /// Output directory. Default: results/<scenario name>/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenario's run.duration (seconds, > 0).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    init_logging();
    let cli = Cli::parse();
    match cli.command {
        Command::Simulate(args) => run_simulate(args),
    }
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
}

/// The scenario path given, or the default one (relative to the working directory, then to
/// the source tree this binary was built from).
fn scenario_path(arg: Option<PathBuf>) -> PathBuf {
    if let Some(p) = arg {
        return p;
    }
    let cwd = PathBuf::from(DEFAULT_SCENARIO);
    if cwd.exists() {
        return cwd;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(DEFAULT_SCENARIO)
}

fn load_scenario(path: &Path, duration: Option<f64>) -> Result<Scenario, ExitCode> {
    Scenario::load(path)
        .and_then(|s| with_duration(s, duration, path))
        .map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(2)
        })
}

fn run_simulate(args: CommonArgs) -> ExitCode {
    let path = scenario_path(args.scenario);
    let scenario = match load_scenario(&path, args.duration) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let out = OutputPaths::new(
        args.out
            .unwrap_or_else(|| PathBuf::from("results").join(&scenario.name)),
    );
    tracing::info!(
        scenario = %scenario.name,
        controller = scenario.controller.kind(),
        steps = scenario.steps(),
        out = %out.dir.display(),
        "simulating in process"
    );
    let steps = scenario.steps();
    let started = Instant::now();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let result = simulate(&scenario, Some(&out), |k| {
        // Show a progress bar only for runs that take longer than about a second.
        if bar.is_none() && started.elapsed() > Duration::from_millis(700) {
            let b = indicatif::ProgressBar::new(steps + 1);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} samples {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_position(k);
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    match result {
        Ok(summary) => {
            println!(
                "{}: {} steps in {:.3} s, rms error late {:?} rad, max |e| late {:?} rad, ended: {}",
                summary.scenario,
                summary.steps,
                started.elapsed().as_secs_f64(),
                summary.rms_error_late,
                summary.max_abs_error_late,
                summary.ended
            );
            println!("outputs in {}", out.dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
