//! Benchmark (not a test): lockstep steps per second of a scenario over iceoryx2, UDS and zenoh
//! (loopback TCP) against the in-process `simulate` of the same scenario, in the same run.
//!
//! `cargo run --release -p tests --bin lockstep-throughput -- [SCENARIO] [--wait spin] [--transport iceoryx2,uds,zenoh] [--repeat 5] [--busy-loops 2] [--out FILE.json]`
//!
//! Beside every transport it measures that transport's bare lockstep floor (`transport-floor
//! --lockstep`: a ping-pong of the same messages with the same wait strategy, no plant, no
//! controller, no recording) and reports steps/s as a fraction of the floor's round trips/s.
//! `--busy-loops N` runs N threads that only spin beside the measurement (a loaded machine).

use std::process::Command;
use std::time::Instant;

/// Lockstep steps per second of a scenario over iceoryx2 against the in-process `simulate` of
/// the same scenario, in the same run (a benchmark, not a test).
#[derive(clap::Parser, Debug)]
#[command(name = "lockstep-throughput")]
struct Cli {
    /// Scenario file. Default: scenarios/ex4_3_1_two_layer_nn.toml.
    scenario: Option<std::path::PathBuf>,
    /// Wait strategy of both processes.
    #[arg(long, default_value = "spin", value_parser = ["spin", "spin-yield", "event"])]
    wait: String,
    /// Transports to measure, comma-separated (zenoh: loopback TCP).
    #[arg(long, value_delimiter = ',', default_value = "iceoryx2,uds,zenoh",
          value_parser = ["iceoryx2", "uds", "udp", "zenoh"])]
    transport: Vec<String>,
    /// Runs of each side; the best is reported.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    repeat: u64,
    /// Override the scenario's run.duration (e.g. 2s): a shorter run under load.
    #[arg(long, value_parser = shared_io::cli::parse_time)]
    duration: Option<f64>,
    /// Without --duration, a scenario of fewer steps runs this many (its run.duration
    /// lengthened): the steady state, not the first milliseconds of warm-up (10,000 steps of
    /// Ex 4.3.1 last ~15 ms). 0 keeps the scenario's duration.
    #[arg(long, default_value_t = 100_000)]
    min_steps: u64,
    /// Seconds of each floor run.
    #[arg(long, default_value_t = 2.0)]
    floor_duration: f64,
    /// Threads that only spin beside the measurement (a machine under load).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=64))]
    busy_loops: u32,
    /// Also write the figures as JSON here.
    #[arg(long)]
    out: Option<std::path::PathBuf>,
}

fn main() {
    let cli = <Cli as clap::Parser>::parse();
    let fail = |msg: String| -> ! {
        eprintln!("error: {msg}");
        std::process::exit(2);
    };
    let scenario = cli
        .scenario
        .unwrap_or_else(|| tests::scenario_path("ex4_3_1_two_layer_nn"))
        .display()
        .to_string();
    let wait = cli.wait;
    let repeat = cli.repeat as usize;
    let loaded = shared_types::Scenario::load(&scenario).unwrap_or_else(|e| fail(e.to_string()));
    let duration = cli
        .duration
        .or((loaded.steps() < cli.min_steps).then_some(cli.min_steps as f64 * loaded.run.period));
    let s = plant_service::process::simulate::with_overrides(
        loaded,
        duration,
        None,
        std::path::Path::new(&scenario),
    )
    .unwrap_or_else(|e| fail(e.to_string()));
    if !(cli.floor_duration > 0.0 && cli.floor_duration <= 600.0) {
        fail(format!(
            "--floor-duration {}: must be in (0, 600] s",
            cli.floor_duration
        ));
    }
    let _busy = tests::latency::BusyLoops::start(cli.busy_loops);

    // In process, no file output (best of `repeat`).
    let mut best_sim = f64::MAX;
    for _ in 0..repeat {
        let t = Instant::now();
        let sum = plant_service::process::simulate::simulate(&s, None, |_| {})
            .unwrap_or_else(|e| fail(format!("simulate: {e}")));
        best_sim = best_sim.min(t.elapsed().as_secs_f64());
        if sum.ended != "completed" {
            fail(format!("simulate of {scenario}: {}", sum.ended));
        }
    }
    let steps = s.steps() as f64;
    let sim_rate = steps / best_sim;

    let bin = tests::binary("plant-service");
    let mut rows = Vec::new();
    println!(
        "scenario {} ({} steps), best of {repeat}",
        s.name,
        s.steps()
    );
    println!(
        "  simulate (in process)      : {:>10.0} steps/s  ({:.2} µs/step)",
        sim_rate,
        1e6 / sim_rate
    );
    for transport in &cli.transport {
        let mut best_ipc = f64::MAX;
        let mut rtt_p50 = 0;
        for i in 0..repeat {
            let out = tests::temp_dir(&format!("throughput-{transport}-{i}"));
            let run_id = format!("bench-{}-{transport}-{i}", std::process::id());
            let status = Command::new(&bin)
                .args([
                    "launch",
                    &scenario,
                    "--run-id",
                    &run_id,
                    "--wait",
                    &wait,
                    "--transport",
                    transport,
                    "--peer-timeout",
                    "5",
                ])
                .args(
                    duration
                        .map(|d| vec!["--duration".to_owned(), format!("{d}")])
                        .unwrap_or_default(),
                )
                .arg("--out")
                .arg(&out)
                .env("RUST_LOG", "warn")
                .output()
                .unwrap_or_else(|e| fail(format!("cannot run {}: {e}", bin.display())));
            if !status.status.success() {
                fail(format!(
                    "plant-service launch over {transport} failed: {}",
                    String::from_utf8_lossy(&status.stderr)
                ));
            }
            let sum: serde_json::Value = std::fs::read_to_string(out.join("summary.json"))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
                .unwrap_or_else(|| fail(format!("no readable summary.json in {}", out.display())));
            let loop_s = sum["loop_s"].as_f64().unwrap_or(f64::MAX);
            if loop_s < best_ipc {
                best_ipc = loop_s;
                rtt_p50 = sum["latency"]["rtt_ns"]["p50"].as_u64().unwrap_or(0);
            }
            std::fs::remove_dir_all(&out).ok();
        }
        let ipc_rate = steps / best_ipc;
        let mut floor_rate = 0.0f64;
        let mut floor_p50 = 0;
        for i in 0..repeat {
            let run_id = format!("bench-floor-{}-{transport}-{i}", std::process::id());
            let json = std::env::temp_dir().join(format!("{run_id}.json"));
            let out = Command::new(tests::binary("transport-floor"))
                .args(["--lockstep", "--transport", transport, "--wait", &wait])
                .args(["--run-id", &run_id, "--warmup", "200"])
                .arg("--duration")
                .arg(format!("{}", cli.floor_duration))
                .arg("--out")
                .arg(&json)
                .env("RUST_LOG", "warn")
                .output()
                .unwrap_or_else(|e| fail(format!("cannot run transport-floor: {e}")));
            if !out.status.success() {
                fail(format!(
                    "transport-floor --lockstep over {transport} failed: {}",
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
            let v: serde_json::Value = std::fs::read_to_string(&json)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
                .unwrap_or_else(|| fail(format!("no readable {}", json.display())));
            std::fs::remove_file(&json).ok();
            let rate = v["round_trips_per_s"].as_f64().unwrap_or(0.0);
            if rate > floor_rate {
                floor_rate = rate;
                floor_p50 = v["rtt_ns"]["p50"].as_u64().unwrap_or(0);
            }
        }
        println!(
            "  {transport:<8} bare floor ({wait:<5}): {:>10.0} round trips/s ({:.2} µs each, p50 {} ns); lockstep / floor = {:.2}",
            floor_rate,
            1e6 / floor_rate,
            floor_p50,
            ipc_rate / floor_rate
        );
        rows.push(serde_json::json!({
            "transport": transport, "wait": wait, "steps_per_s": ipc_rate,
            "rtt_p50_ns": rtt_p50, "floor_round_trips_per_s": floor_rate,
            "floor_rtt_p50_ns": floor_p50, "steps_over_floor": ipc_rate / floor_rate,
        }));
        println!(
            "  {transport:<8} lockstep ({wait:<5}): {:>10.0} steps/s  ({:.2} µs/step, round trip p50 {} ns, incl. CSV recording; simulate / it: {:.2})",
            ipc_rate,
            1e6 / ipc_rate,
            rtt_p50,
            sim_rate / ipc_rate
        );
    }
    if let Some(path) = cli.out {
        let report = serde_json::json!({
            "scenario": s.name, "steps": s.steps(), "repeat": repeat,
            "busy_loops": cli.busy_loops, "simulate_steps_per_s": sim_rate,
            "machine": tests::latency::machine(), "transports": rows,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&report).unwrap() + "\n")
            .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    }
}
