//! Benchmark (not a test): lockstep steps per second of a scenario over iceoryx2, UDS and zenoh
//! (loopback TCP) against the in-process `simulate` of the same scenario, in the same run.
//!
//! `cargo run --release -p tests --bin lockstep-throughput -- [SCENARIO] [--wait spin] [--transport iceoryx2,uds,zenoh] [--rounds 5] [--busy-loops 2] [--out FILE.json]`
//!
//! Beside every transport it measures that transport's bare lockstep floor (`transport-floor
//! --lockstep`: a ping-pong of the same messages with the same wait strategy, no plant, no
//! controller, no recording) and reports steps/s as a fraction of the floor's round trips/s.
//! The two alternate (floor, loop, floor, …, floor) and each loop run is divided by the faster
//! of the floors measured just before and after it: on the 2-vCPU VMs the floor changes mode
//! (≈ 0.8 against ≈ 2.5 µs per round trip) within seconds, and a best-of-N loop over a
//! best-of-N floor measured minutes apart gave 0.33× and 2.08× in two runs of one build. A
//! round whose two floors differ by more than 15 % is marked unsettled; the report gives the
//! median and range over all rounds and over the settled ones.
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
    /// Rounds per transport, alternated with its floor (floor, loop, floor, …, floor): each
    /// round's loop against the faster of the two floors around it; the medians are reported.
    #[arg(long, alias = "repeat", default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    rounds: u64,
    /// Override the scenario's run.duration (e.g. 2s): a shorter run under load.
    #[arg(long, value_parser = shared_io::cli::parse_time)]
    duration: Option<f64>,
    /// Without --duration, a scenario of fewer steps runs this many (its run.duration
    /// lengthened): the steady state, not the first milliseconds of warm-up (10,000 steps of
    /// Ex 4.3.1 last ~15 ms). 0 keeps the scenario's duration.
    #[arg(long, default_value_t = 100_000)]
    min_steps: u64,
    /// Seconds of each floor run: about as long as a loop run (100,000 steps of Ex 4.3.1 take
    /// 0.1–0.3 s), so that the floors around a round see the machine the loop saw.
    #[arg(long, default_value_t = 0.25)]
    floor_duration: f64,
    /// Threads that only spin beside the measurement (a machine under load).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=64))]
    busy_loops: u32,
    /// Passed to both sides of the loop: write every N-th sample to trajectory.csv (the digest
    /// and statistics still cover every sample). A run's length makes it off: what the rows
    /// cost the loop.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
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
    let rounds = cli.rounds as usize;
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

    // In process, no file output (best of `rounds`).
    let mut best_sim = f64::MAX;
    for _ in 0..rounds {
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
        "scenario {} ({} steps), {rounds} rounds alternated with the floor",
        s.name,
        s.steps()
    );
    println!(
        "  simulate (in process)      : {:>10.0} steps/s  ({:.2} µs/step)",
        sim_rate,
        1e6 / sim_rate
    );
    for transport in &cli.transport {
        // One loop run: its steps/s and round-trip p50.
        let run_loop = |i: usize| -> (f64, u64) {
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
                    "--record-every",
                    &cli.record_every.to_string(),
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
            std::fs::remove_dir_all(&out).ok();
            // what was measured is what was asked for: the plant's decimation is in its summary
            if sum["csv_every"].as_u64() != Some(cli.record_every) {
                fail(format!(
                    "plant-service launch over {transport} ran with csv_every {}, not --record-every {}",
                    sum["csv_every"], cli.record_every
                ));
            }
            let loop_s = sum["loop_s"].as_f64().unwrap_or(f64::NAN);
            let p50 = sum["latency"]["rtt_ns"]["p50"].as_u64().unwrap_or(0);
            (steps / loop_s, p50)
        };
        // One floor run: its round trips/s and round-trip p50.
        let run_floor = |i: usize| -> (f64, u64) {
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
            let rate = v["round_trips_per_s"].as_f64().unwrap_or(f64::NAN);
            (rate, v["rtt_ns"]["p50"].as_u64().unwrap_or(0))
        };
        // Alternated: floor, loop, floor, …, floor. The VM's cross-core latency changes mode
        // within seconds, so a loop is only compared with floors measured right around it.
        let (mut loops, mut floors) = (Vec::new(), vec![run_floor(0)]);
        for i in 0..rounds {
            loops.push(run_loop(i));
            floors.push(run_floor(i + 1));
        }
        let loop_rates: Vec<f64> = loops.iter().map(|l| l.0).collect();
        let floor_rates: Vec<f64> = floors.iter().map(|f| f.0).collect();
        let summary =
            tests::latency::lockstep_rounds(&loop_rates, &floor_rates).unwrap_or_else(|e| fail(e));
        let median =
            |v: &serde_json::Value, key: &str| v[key]["median"].as_f64().unwrap_or(f64::NAN);
        let ratio = &summary["steps_over_floor"];
        let settled = &summary["steps_over_floor_settled"];
        let (ipc_rate, floor_rate) = (
            median(&summary, "steps_per_s"),
            median(&summary, "floor_round_trips_per_s"),
        );
        let p50 = |v: &[(f64, u64)]| {
            let mut p: Vec<u64> = v.iter().map(|x| x.1).collect();
            p.sort_unstable();
            p[p.len() / 2]
        };
        println!(
            "  {transport:<8} bare floor ({wait:<5}): {:>10.0} round trips/s median of {} ({:.2} µs each, p50 {} ns)",
            floor_rate,
            floors.len(),
            1e6 / floor_rate,
            p50(&floors),
        );
        println!(
            "  {transport:<8} lockstep ({wait:<5}): {:>10.0} steps/s median of {rounds} ({:.2} µs/step, round trip p50 {} ns, {}; simulate / it: {:.2})",
            ipc_rate,
            1e6 / ipc_rate,
            p50(&loops),
            if cli.record_every == 1 {
                "both sides writing trajectory.csv".to_owned()
            } else {
                format!("trajectory.csv: every {}-th sample", cli.record_every)
            },
            sim_rate / ipc_rate
        );
        let spread = |v: &serde_json::Value| match (
            v["median"].as_f64(),
            v["min"].as_f64(),
            v["max"].as_f64(),
        ) {
            (Some(m), Some(lo), Some(hi)) => {
                format!("{m:.2} [{lo:.2}-{hi:.2}] over {} rounds", v["n"])
            }
            _ => "- (no round)".to_owned(),
        };
        println!(
            "  {transport:<8} lockstep / the faster floor around each round: {}; settled rounds (floors within {:.0} %): {}",
            spread(ratio),
            tests::latency::UNSETTLED_FLOOR_CHANGE * 100.0,
            spread(settled),
        );
        for r in summary["rounds"].as_array().into_iter().flatten() {
            println!(
                "    round {}: {:>9.0} steps/s between floors of {:>9.0} and {:>9.0} round trips/s: {:.3}{}",
                r["round"],
                r["steps_per_s"].as_f64().unwrap_or(f64::NAN),
                r["floor_before_round_trips_per_s"].as_f64().unwrap_or(f64::NAN),
                r["floor_after_round_trips_per_s"].as_f64().unwrap_or(f64::NAN),
                r["steps_over_floor"].as_f64().unwrap_or(f64::NAN),
                if r["settled"] == true { "" } else { " (unsettled: the floor changed mode)" }
            );
        }
        rows.push(serde_json::json!({
            "transport": transport, "wait": wait, "steps_per_s": ipc_rate,
            "rtt_p50_ns": p50(&loops), "floor_round_trips_per_s": floor_rate,
            "floor_rtt_p50_ns": p50(&floors),
            "steps_over_floor": ratio["median"],
            "steps_over_floor_range": [ratio["min"], ratio["max"]],
            "steps_over_floor_settled": settled,
            "rounds": summary["rounds"],
        }));
    }
    if let Some(path) = cli.out {
        let report = serde_json::json!({
            "scenario": s.name, "steps": s.steps(), "rounds": rounds,
            "busy_loops": cli.busy_loops, "record_every": cli.record_every,
            "simulate_steps_per_s": sim_rate,
            "machine": tests::latency::machine(), "transports": rows,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&report).unwrap() + "\n")
            .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    }
}
