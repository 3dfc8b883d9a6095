//! The plant process: `simulate` (one process), `serve` and `launch` (two processes over
//! iceoryx2).

use clap::{Args, Parser, Subcommand};
use controller_service::process::initial_state::InitialState;
use plant_service::process::serve::{serve, ServeOptions};
use plant_service::process::simulate::{simulate_from, with_overrides, OutputPaths};
use shared_io::cli::{parse_seconds, scenario_path};
use shared_io::ipc::WaitStrategy;
use shared_io::rt::RtRequest;
use shared_io::transport::TransportKind;
use shared_types::config::TimingMode;
use shared_types::Scenario;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, ExitCode};
use std::time::{Duration, Instant};

#[derive(Parser, Debug)]
#[command(
    name = "plant-service",
    version,
    about = "Plant side of the NN robot-control co-simulation (Lewis, Jagannathan & Yeşildirek 1999)",
    long_about = "Runs the plant of a scenario.\n\
                  simulate: the closed loop in this one process (the reference for every transport).\n\
                  serve:    the plant alone; the controller runs as `controller-service` (either start order).\n\
                  launch:   serve, with the controller spawned as a child process (this binary's own controller side).\n\
                  Outputs: trajectory.csv, summary.json and tracking.png in --out.\n\
                  Exit codes: 0 completed, 1 peer lost, fault or an output not written, 2 bad input or mismatch, 3 diverged \
                  (a non-finite state, input or controller value), 130 interrupted.\n\
                  Logging honours RUST_LOG (e.g. RUST_LOG=debug)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Closed loop in one process.
    Simulate(CommonArgs),
    /// The plant process; talks to `controller-service` with the same run id over iceoryx2.
    Serve(ServeArgs),
    /// `serve` with the controller spawned beside it as a child process.
    Launch(ServeArgs),
    /// The controller process, exactly as `controller-service` runs it: `launch` spawns this
    /// binary with it, so the controller is always built from the same sources as the plant.
    #[command(hide = true)]
    Controller(controller_service::process::ControllerCli),
    /// The co-simulations running on this host over iceoryx2: run ids, scenario, which sides
    /// are up, mode (from iceoryx2's node discovery; socket transports are not listed).
    List(ListArgs),
    /// What a plant written elsewhere (another language, MuJoCo) needs to take this plant's
    /// place in a run of the scenario, as JSON on stdout: the scenario fingerprint, period,
    /// sub-steps, steps, signal names, initial state and message types (docs/guide/foreign-plant.md).
    Contract(ContractArgs),
    /// Makes a CA and the plant's and controller's certificates for `--transport zenoh` with
    /// tls/ endpoints (mutual TLS): copy the folder to both machines, pass it as --tls-dir.
    Certs(CertsArgs),
}

#[derive(Args, Debug)]
struct ListArgs {
    /// Also show the nodes of processes that died without removing them.
    #[arg(long)]
    all: bool,
}

#[derive(Args, Debug)]
struct CertsArgs {
    /// Folder to write ca.pem, ca-key.pem, plant.pem, plant-key.pem, controller.pem and
    /// controller-key.pem to (keys mode 0600).
    #[arg(long)]
    out: PathBuf,
    /// A DNS name or IP address the peers reach each other by (repeatable; the certificates
    /// are valid for these). localhost, 127.0.0.1 and ::1 are always included.
    #[arg(long = "host", value_name = "NAME_OR_IP")]
    hosts: Vec<String>,
}

#[derive(Args, Debug)]
struct ContractArgs {
    /// Scenario file (TOML). Default: scenarios/ex4_3_1_two_layer_nn.toml.
    scenario: Option<PathBuf>,
    /// Override the scenario's run.duration, as the plant's and controller's --duration.
    #[arg(long, allow_negative_numbers = true, value_parser = shared_io::cli::parse_time)]
    duration: Option<f64>,
    /// Override the scenario's run.period, as the plant's and controller's --period.
    #[arg(long, allow_negative_numbers = true, value_parser = shared_io::cli::parse_time)]
    period: Option<f64>,
}

#[derive(Args, Debug)]
struct CommonArgs {
    /// Scenario file (TOML). Default: scenarios/ex4_3_1_two_layer_nn.toml.
    scenario: Option<PathBuf>,
    /// Output directory. Default: results/<scenario name>/ (serve, launch: results/<run id>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenario's run.duration (> 0; e.g. 10s, 500ms; a plain number is seconds).
    #[arg(long, allow_negative_numbers = true, value_parser = shared_io::cli::parse_time)]
    duration: Option<f64>,
    /// Override the scenario's run.period, the control period h (> 0; e.g. 1ms, 100us, 0.0001).
    #[arg(long, allow_negative_numbers = true, value_parser = shared_io::cli::parse_time)]
    period: Option<f64>,
    /// Write only every N-th sample (and the last) to trajectory.csv. summary.json's statistics
    /// and trajectory_digest still cover every sample.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
    /// Run even if the estimated output exceeds the 2 GiB limit (free disk space is still
    /// checked).
    #[arg(long)]
    allow_large_output: bool,
    /// Also write the run as an MCAP file (Foxglove and other robotics viewers): the
    /// trajectory, the controller state and, in realtime mode, the latency samples.
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
    /// Warm start: load this controller_state.bin (written at the end of a run of the same
    /// scenario) into the controller before the first sample. A file of another scenario,
    /// controller or size, a damaged one or one holding a non-finite number is refused (exit
    /// 2). serve: the controller process loads it (pass it to controller-service).
    #[arg(long, value_name = "FILE")]
    initial_state: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct ServeArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Run id naming the iceoryx2 services (nncontrol/<ID>/...). Default: the scenario name
    /// (launch: the scenario name and this process id, so parallel launches never collide).
    #[arg(long)]
    run_id: Option<String>,
    /// Timing mode: lockstep (exact, as fast as possible) or realtime (wall-clock deadlines).
    /// Default: the scenario's run.mode.
    #[arg(long, value_parser = parse_mode)]
    mode: Option<TimingMode>,
    /// Wait strategy: spin (busy polling), spin-yield (polling that yields), or event
    /// (iceoryx2 event service + WaitSet). Both sides must use the same.
    #[arg(long, default_value = "spin-yield")]
    wait: WaitStrategy,
    /// Seconds to wait for the controller to appear.
    #[arg(long, default_value = "30", value_parser = parse_seconds)]
    connect_timeout: Duration,
    /// Seconds the controller may stay silent, counted in this process's own running time,
    /// before the plant stops with the safe torque (a dead controller is detected at once).
    /// Default: 2 in lockstep (no deadline: only a hung controller ends the run), 5 in realtime
    /// (a slow or stalled controller costs missed deadlines and the safe torque while silent).
    #[arg(long, value_parser = parse_seconds)]
    peer_timeout: Option<Duration>,
    /// Realtime steps excluded from the latency statistics.
    #[arg(long, default_value_t = 100)]
    warmup_steps: u64,
    /// Transport: iceoryx2 (shared memory), zenoh (two hosts: TCP or mutual TLS), or the
    /// measured baselines uds (Unix datagram sockets) and udp (loopback). Both sides must use
    /// the same.
    #[arg(long, default_value = "iceoryx2")]
    transport: TransportKind,
    #[command(flatten)]
    zenoh: shared_io::zenoh_args::ZenohArgs,
    /// Pin this process to a core (launch: the plant to core N, the controller to core N+1).
    #[arg(long)]
    pin_core: Option<usize>,
    /// Run with SCHED_FIFO at this priority (1..=99) if the system allows it.
    #[arg(long)]
    rt_priority: Option<i32>,
    /// Lock all memory (mlockall) if the system allows it.
    #[arg(long)]
    mlock: bool,
}

fn parse_mode(s: &str) -> Result<TimingMode, String> {
    match s {
        "lockstep" => Ok(TimingMode::Lockstep),
        "realtime" => Ok(TimingMode::Realtime),
        other => Err(format!(
            "unknown mode {other:?} (expected lockstep or realtime)"
        )),
    }
}

fn main() -> ExitCode {
    shared_io::cli::init_logging();
    shared_io::ipc::quiet_iceoryx2_logging();
    let cli = Cli::parse();
    match cli.command {
        Command::Simulate(args) => run_simulate(args),
        Command::Serve(args) => run_serve(args, false),
        Command::Launch(args) => run_serve(args, true),
        Command::List(args) => run_list(&args),
        Command::Controller(args) => {
            // Spawned by `launch`: end with the parent even if it is killed with SIGKILL.
            shared_io::rt::exit_with_parent(PARENT_PID_ENV);
            controller_service::process::run(args)
        }
        Command::Certs(args) => run_certs(args),
        Command::Contract(args) => run_contract(args),
    }
}

fn run_contract(args: ContractArgs) -> ExitCode {
    let path = scenario_path(args.scenario);
    match Scenario::load(&path).and_then(|s| with_overrides(s, args.duration, args.period, &path)) {
        Ok(s) => match plant_service::process::contract::contract(&s) {
            Ok(contract) => {
                println!("{contract:#}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run_certs(args: CertsArgs) -> ExitCode {
    let mut hosts: Vec<String> = ["localhost", "127.0.0.1", "::1"]
        .iter()
        .map(|h| h.to_string())
        .collect();
    for h in args.hosts {
        if !hosts.contains(&h) {
            hosts.push(h);
        }
    }
    #[cfg(not(feature = "zenoh"))]
    let written =
        Err::<shared_io::zenoh_args::CertificateFiles, _>(shared_io::zenoh_args::unavailable());
    #[cfg(feature = "zenoh")]
    let written = shared_io::zenoh_link::write_certificates(&args.out, &hosts);
    match written {
        Ok(files) => {
            println!(
                "CA {} (keep {} private), plant {} + key, controller {} + key; valid for {}",
                files.ca.display(),
                files.ca_key.display(),
                files.plant.0.display(),
                files.controller.0.display(),
                hosts.join(", ")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `plant-service list`: one line per run id with the plant's and controller's pids (or `-`).
fn run_list(args: &ListArgs) -> ExitCode {
    let nodes = match shared_io::ipc::list_nodes() {
        Ok(n) => n,
        Err(e) => {
            eprintln!("error: cannot list this host's iceoryx2 nodes: {e}");
            return ExitCode::FAILURE;
        }
    };
    print!("{}", format_run_list(&nodes, args.all));
    ExitCode::SUCCESS
}

/// The table `list` prints: a run whose processes are all dead is shown only with `all`.
fn format_run_list(nodes: &[shared_io::ipc::ListedNode], all: bool) -> String {
    use std::collections::BTreeMap;
    use std::fmt::Write;
    #[derive(Default)]
    struct Run<'a> {
        scenario: &'a str,
        mode: &'a str,
        plant: Vec<String>,
        controller: Vec<String>,
    }
    let mut runs: BTreeMap<&str, Run> = BTreeMap::new();
    for n in nodes.iter().filter(|n| all || n.alive) {
        let run = runs.entry(&n.label.run_id).or_default();
        run.scenario = &n.label.scenario;
        run.mode = &n.label.mode;
        let pid = if n.alive {
            n.label.pid.to_string()
        } else {
            format!("{} (dead)", n.label.pid)
        };
        match n.label.role.as_str() {
            "plant" => run.plant.push(pid),
            _ => run.controller.push(pid),
        }
    }
    if runs.is_empty() {
        return "no co-simulation is running on this host (over iceoryx2)\n".to_owned();
    }
    let side = |v: &[String]| {
        if v.is_empty() {
            "-".to_owned()
        } else {
            v.join(",")
        }
    };
    let mut out = format!(
        "{:<24} {:<36} {:<9} {:<14} {:<14}\n",
        "RUN ID", "SCENARIO", "MODE", "PLANT", "CONTROLLER"
    );
    for (id, r) in &runs {
        let _ = writeln!(
            out,
            "{:<24} {:<36} {:<9} {:<14} {:<14}",
            id,
            r.scenario,
            r.mode,
            side(&r.plant),
            side(&r.controller)
        );
    }
    out
}

/// Realtime's default `--peer-timeout`: longer than any stall of a live controller seen under
/// load on a 2-core machine (seconds under parallel builds), short enough that a hung one does
/// not hold the plant for long.
const REALTIME_PEER_TIMEOUT: Duration = Duration::from_secs(5);

/// Environment variable through which `launch` tells its controller child the parent's pid.
const PARENT_PID_ENV: &str = "NNCONTROL_LAUNCH_PARENT_PID";

/// Refuses (exit 2) a run whose estimated output is above the limit or the free disk space.
/// `csv_files`: trajectory.csv files written (launch: the plant's and the controller's);
/// `latency_csv`: realtime mode's latency.csv.
fn check_output(
    scenario: &Scenario,
    dir: &Path,
    args: &CommonArgs,
    csv_files: u64,
    latency_csv: bool,
) -> Result<(), ExitCode> {
    let layout = scenario.plant.layout();
    let columns = 2
        + layout.state_names.len() as u64
        + 2 * layout.output_names.len() as u64
        + layout.input_names.len() as u64
        + shared_types::sample::MAX_STATE_VALUES as u64;
    let samples = scenario.steps() + 1;
    let mut estimated = csv_files.saturating_mul(shared_io::recorder::estimate_csv_bytes(
        columns,
        samples,
        args.record_every,
    ));
    if latency_csv {
        estimated =
            estimated.saturating_add(shared_io::recorder::estimate_csv_bytes(4, samples, 1));
    }
    tracing::debug!(
        samples,
        columns,
        record_every = args.record_every,
        estimated_bytes = estimated,
        limit_bytes = shared_io::recorder::DEFAULT_OUTPUT_LIMIT_BYTES,
        dir = %dir.display(),
        "output size estimate"
    );
    shared_io::recorder::check_output_size(
        dir,
        estimated,
        samples,
        shared_io::recorder::DEFAULT_OUTPUT_LIMIT_BYTES,
        args.allow_large_output,
    )
    .map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

fn load_scenario(path: &Path, args: &CommonArgs) -> Result<Scenario, ExitCode> {
    let scenario = Scenario::load(path)
        .and_then(|s| with_overrides(s, args.duration, args.period, path))
        .map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(2)
        })?;
    tracing::debug!(
        file = %path.display(),
        plant = scenario.plant.kind(),
        controller = scenario.controller.kind(),
        period_s = scenario.run.period,
        duration_s = scenario.run.duration,
        substeps = scenario.run.substeps,
        mode = ?scenario.run.mode,
        overridden_period = args.period.is_some(),
        overridden_duration = args.duration.is_some(),
        fingerprint = format_args!("{:016x}", scenario.fingerprint()),
        "scenario loaded"
    );
    Ok(scenario)
}

/// The `--initial-state` file checked against `scenario` (exit 2 naming the file and what
/// differs).
fn load_initial_state(
    args: &CommonArgs,
    scenario: &Scenario,
) -> Result<Option<InitialState>, ExitCode> {
    args.initial_state
        .as_deref()
        .map(|f| InitialState::load(f, scenario))
        .transpose()
        .map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(2)
        })
}

fn run_simulate(args: CommonArgs) -> ExitCode {
    let path = scenario_path(args.scenario.clone());
    let scenario = match load_scenario(&path, &args) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let initial = match load_initial_state(&args, &scenario) {
        Ok(i) => i,
        Err(code) => return code,
    };
    let out = OutputPaths::new(
        args.out
            .clone()
            .unwrap_or_else(|| PathBuf::from("results").join(&scenario.name)),
    )
    .with_record_every(args.record_every)
    .with_mcap(args.mcap.clone());
    if let Err(code) = check_output(&scenario, &out.dir, &args, 1, false) {
        return code;
    }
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
    let progress = |k| {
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
    };
    let result = simulate_from(&scenario, initial.as_ref(), Some(&out), progress, |_| {
        std::ops::ControlFlow::Continue(())
    })
    .map(|run| run.summary);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    match result {
        Ok(summary) if shared_types::sample::is_divergence(&summary.ended) => {
            eprintln!("plant-service: {}", summary.ended);
            eprintln!(
                "partial outputs (the {} samples before it) in {}",
                summary.samples,
                out.dir.display()
            );
            ExitCode::from(3)
        }
        Ok(summary) => {
            println!(
                "{}: {} steps in {:.3} s, rms error late {:?}, max |e| late {:?} (output units), ended: {}",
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

fn run_serve(args: ServeArgs, launch: bool) -> ExitCode {
    let path = scenario_path(args.common.scenario.clone());
    let scenario = match load_scenario(&path, &args.common) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if !launch && args.common.initial_state.is_some() {
        eprintln!(
            "error: --initial-state: the plant has no learned state to load; pass it to \
             controller-service (launch passes it to the controller it spawns)"
        );
        return ExitCode::from(2);
    }
    // Checked here, so that a refused file ends the run before a controller is spawned.
    if let Err(code) = load_initial_state(&args.common, &scenario) {
        return code;
    }
    let run_id = args.run_id.clone().unwrap_or_else(|| {
        if launch {
            format!("{}-{}", scenario.name, std::process::id())
        } else {
            scenario.name.clone()
        }
    });
    if let Err(e) = shared_io::ipc::ServiceNames::new(&run_id) {
        eprintln!("error: --run-id: {e}");
        return ExitCode::from(2);
    }
    let out_dir = args
        .common
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&run_id));
    let mode = args.mode.unwrap_or(scenario.run.mode);
    let csv_files = if launch { 2 } else { 1 };
    if let Err(code) = check_output(
        &scenario,
        &out_dir,
        &args.common,
        csv_files,
        mode == TimingMode::Realtime,
    ) {
        return code;
    }
    let peer_timeout = args.peer_timeout.unwrap_or(match mode {
        TimingMode::Lockstep => Duration::from_secs(2),
        // Generous: a live controller stalled by load, a page-in or a debugger costs missed
        // deadlines and the safe torque, not the run; a dead one is noticed at once anyway.
        TimingMode::Realtime => REALTIME_PEER_TIMEOUT,
    });
    let opts = ServeOptions {
        run_id: run_id.clone(),
        transport: args.transport,
        realtime_setup: RtRequest {
            pin_core: args.pin_core,
            fifo_priority: args.rt_priority,
            mlock: args.mlock,
        },
        mode,
        wait: args.wait,
        out: OutputPaths::new(&out_dir)
            .with_record_every(args.common.record_every)
            .with_mcap(args.common.mcap.clone()),
        connect_timeout: args.connect_timeout,
        peer_timeout,
        warmup_steps: args.warmup_steps,
        zenoh: args.zenoh.clone(),
    };
    let mut child = None;
    if launch && args.transport == TransportKind::Zenoh {
        // The controller gets its endpoints from the plant's: a bad file or a refused endpoint
        // ends here (exit 2), before a controller is started.
        #[cfg(not(feature = "zenoh"))]
        let checked = Err::<(), _>(shared_io::zenoh_args::unavailable());
        #[cfg(feature = "zenoh")]
        let checked = shared_io::zenoh_link::session_config(
            &args.zenoh,
            &run_id,
            shared_io::ipc::Role::Plant,
            shared_io::zenoh_link::DEFAULT_LEASE,
        );
        if let Err(e) = checked {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    if launch {
        match spawn_controller(
            &path,
            &args,
            &run_id,
            &out_dir.join("controller"),
            peer_timeout,
        ) {
            Ok(c) => {
                // A child that exits before connecting ends the wait at once.
                shared_io::rt::watch_child(c.id());
                child = Some(c)
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let started = Instant::now();
    let result = serve(&scenario, &opts);
    let child_status = child.map(wait_child);
    match result {
        Ok(report) => {
            let s = &report.summary;
            let code = report.end.exit_code();
            if code == 0 {
                let rtt = &s.extra["latency"]["rtt_ns"];
                println!(
                    "{} over {} ({:?}, {}): {} steps in {:.3} s, round trip p50 {} ns, p99 {} ns; max |e| late {:?}; digest {}",
                    s.scenario,
                    s.transport,
                    opts.mode,
                    opts.wait.name(),
                    s.steps,
                    started.elapsed().as_secs_f64(),
                    rtt["p50"],
                    rtt["p99"],
                    s.max_abs_error_late,
                    &s.trajectory_digest[..16]
                );
                println!("outputs in {}", opts.out.dir.display());
            } else {
                eprintln!("plant-service: {}", report.end.describe());
                eprintln!("partial outputs in {}", opts.out.dir.display());
            }
            match child_status {
                Some(Err(e)) => {
                    eprintln!("controller-service: {e}");
                    ExitCode::from(code.max(1))
                }
                Some(Ok(c)) if code == 0 && c != 0 => {
                    eprintln!("controller-service exited with code {c}");
                    ExitCode::from(c.clamp(1, 255) as u8)
                }
                Some(Ok(c)) if c != 0 => {
                    eprintln!("controller-service exited with code {c}");
                    ExitCode::from(code)
                }
                _ => ExitCode::from(code),
            }
        }
        // An output that could not be written: 1, as `simulate` (summary.json says which).
        Err(e @ plant_service::process::serve::ServeError::Output(_)) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The zenoh flags of the controller `launch` spawns (it connects to what the plant listens on).
#[cfg(feature = "zenoh")]
fn zenoh_controller_args(
    zenoh: &shared_io::zenoh_args::ZenohArgs,
    run_id: &str,
) -> Result<Vec<String>, String> {
    zenoh
        .for_launched_controller(run_id)
        .map_err(|e| e.to_string())
}

#[cfg(not(feature = "zenoh"))]
fn zenoh_controller_args(
    _zenoh: &shared_io::zenoh_args::ZenohArgs,
    _run_id: &str,
) -> Result<Vec<String>, String> {
    Err(shared_io::zenoh_args::unavailable().to_string())
}

fn spawn_controller(
    scenario: &Path,
    args: &ServeArgs,
    run_id: &str,
    out: &Path,
    peer_timeout: Duration,
) -> Result<Child, String> {
    // This very binary's hidden `controller` subcommand: the same build as the plant, never a
    // stale controller-service binary and never a nested cargo build.
    let bin = std::env::current_exe().map_err(|e| format!("cannot locate this binary: {e}"))?;
    let mut cmd = Process::new(&bin);
    cmd.arg("controller")
        .arg(scenario)
        .args(["--run-id", run_id, "--wait", args.wait.name()])
        .args(["--transport", args.transport.name()])
        .args(if args.transport == TransportKind::Zenoh {
            zenoh_controller_args(&args.zenoh, run_id)?
        } else {
            Vec::new()
        })
        .arg("--out")
        .arg(out)
        .arg("--connect-timeout")
        .arg(format!("{}", args.connect_timeout.as_secs_f64()))
        .arg("--peer-timeout")
        .arg(format!("{}", peer_timeout.as_secs_f64()));
    // Every run override, so that the child sizes and checks its outputs for this run.
    if let Some(d) = args.common.duration {
        cmd.arg("--duration").arg(format!("{d}"));
    }
    if let Some(p) = args.common.period {
        cmd.arg("--period").arg(format!("{p}"));
    }
    cmd.arg("--record-every")
        .arg(format!("{}", args.common.record_every));
    if args.common.allow_large_output {
        cmd.arg("--allow-large-output");
    }
    if let Some(f) = &args.common.initial_state {
        cmd.arg("--initial-state").arg(f);
    }
    cmd.env(PARENT_PID_ENV, format!("{}", std::process::id()));
    if let Some(c) = args.pin_core {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        cmd.arg("--pin-core").arg(format!("{}", (c + 1) % cores));
    }
    if let Some(p) = args.rt_priority {
        cmd.arg("--rt-priority").arg(format!("{p}"));
    }
    if args.mlock {
        cmd.arg("--mlock");
    }
    tracing::info!(controller = %bin.display(), run_id, "spawning the controller process");
    cmd.spawn()
        .map_err(|e| format!("cannot start {}: {e}", bin.display()))
}

/// Waits up to 5 s for the child to exit (it exits on the plant's END/ABORT message); kills it
/// after that.
fn wait_child(mut child: Child) -> Result<i32, String> {
    let until = Instant::now() + Duration::from_secs(5);
    loop {
        match child.try_wait() {
            Ok(Some(status)) => {
                return Ok(status.code().unwrap_or(128 + 9));
            }
            Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(5)),
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err("did not exit within 5 s after the run; killed".into());
            }
            Err(e) => return Err(format!("cannot wait for it: {e}")),
        }
    }
}
