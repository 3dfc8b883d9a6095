//! Latency and jitter of the plant↔controller loop, measured the way real-time engineers do:
//! real processes in realtime mode, hdrhistogram percentiles, iceoryx2 against Unix-socket and
//! UDP baselines and zenoh (loopback TCP) in the same run with the same messages, each next to
//! its transport's bare floor (a ping-pong of the same messages, no controller: `transport-floor`).
//!
//! `cargo run --release -p tests --bin latency-report -- [--period 1ms,100us] [--duration 10s]
//!  [--wait spin,spin-yield,event] [--transport iceoryx2,uds,udp,zenoh] [--warmup 200] [--pin]
//!  [--rt-priority 80] [--mlock] [--rounds 3] [--out DIR]`
//!
//! `--rounds N` measures every configuration N times, alternating the loop and its floor
//! (loop, floor, loop, floor, …) and timing the controller's law in this process in each
//! round, and reports the median and range of the per-round ratios (loop p50 / floor p50,
//! in-loop compute p50 / the law's step): on a shared VM single runs swing by several times,
//! ratios of neighbouring runs much less.

use serde_json::json;
use std::path::PathBuf;
use tests::latency::{
    draw_cdf, law_bench, machine, rounds_summary, rounds_table, rtt_samples, run, run_floor, table,
    Config,
};

/// A positive time (`1ms`, `100us`, `10s`, plain seconds), the syntax of every binary.
fn parse_time(s: &str) -> Result<f64, String> {
    match shared_io::cli::parse_time(s)? {
        v if v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} must be a positive time")),
    }
}

/// Latency and jitter of the plant-controller loop over iceoryx2 and the socket baselines
/// (real processes, realtime mode, hdrhistogram percentiles).
#[derive(clap::Parser, Debug)]
#[command(name = "latency-report")]
struct Cli {
    /// Control periods, comma-separated (e.g. 1ms,100us; plain numbers are seconds).
    #[arg(long, value_delimiter = ',', value_parser = parse_time, default_value = "1ms,100us")]
    period: Vec<f64>,
    /// Duration of every configuration (e.g. 10s).
    #[arg(long, value_parser = parse_time, default_value = "10s")]
    duration: f64,
    /// Wait strategies, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "spin,spin-yield,event",
          value_parser = ["spin", "spin-yield", "event"])]
    wait: Vec<String>,
    /// Transports, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "iceoryx2,uds,udp",
          value_parser = ["iceoryx2", "uds", "udp", "zenoh"])]
    transport: Vec<String>,
    /// Steps at the start excluded from the statistics (fewer than the steps of a run).
    #[arg(long, default_value_t = 200)]
    warmup: u64,
    /// Pin the plant to core 0 and the controller to core 1.
    #[arg(long)]
    pin: bool,
    /// Ask for SCHED_FIFO at this priority (1..=99).
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    rt_priority: Option<i32>,
    /// Lock all memory (mlockall).
    #[arg(long)]
    mlock: bool,
    /// Rounds per configuration, alternating the loop and its floor; the report gives the
    /// median and range of the per-round ratios.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=99))]
    rounds: u32,
    /// Threads that only spin beside the measurement (a machine under load).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=64))]
    busy_loops: u32,
    /// Output directory.
    #[arg(long, default_value = "results/latency")]
    out: PathBuf,
}

fn main() {
    let cli = <Cli as clap::Parser>::parse();
    let fail = |msg: String| -> ! {
        eprintln!("error: {msg}");
        std::process::exit(2);
    };
    let (periods, duration, waits, transports) =
        (cli.period, cli.duration, cli.wait, cli.transport);
    let (warmup, out, pin, mlock, rt_priority) =
        (cli.warmup, cli.out, cli.pin, cli.mlock, cli.rt_priority);
    // Refuse a configuration that would measure nothing (every step a warm-up step) instead of
    // printing an empty row.
    for &period in &periods {
        let steps = (duration / period).round();
        if steps <= warmup as f64 {
            fail(format!(
                "--period {period} s with --duration {duration} s gives {steps} steps, not more than \
                 --warmup {warmup}: nothing would be measured (lengthen --duration or shorten --period)"
            ));
        }
        if !(1e-6..=1.0).contains(&period) {
            fail(format!("--period {period} s: must be between 1us and 1s"));
        }
    }
    let busy = tests::latency::BusyLoops::start(cli.busy_loops);
    let mut configs = Vec::new();
    let mut floors = Vec::new();
    let mut summaries = Vec::new();
    let rounds = cli.rounds;
    for &period in &periods {
        for wait in &waits {
            for transport in &transports {
                let cfg = Config {
                    transport: transport.clone(),
                    wait: wait.clone(),
                    period_s: period,
                    duration_s: duration,
                    warmup_steps: warmup,
                    pin,
                    rt_priority,
                    mlock,
                    scenario: tests::scenario_path("ex4_3_1_two_layer_nn"),
                };
                let mut measured = Vec::new();
                for round in 1..=rounds {
                    let name = if rounds > 1 {
                        format!("{}-round{round}", cfg.label())
                    } else {
                        cfg.label()
                    };
                    let dir = out.join(&name);
                    let run_id = format!("lat-{}-{}", std::process::id(), name.replace('.', "_"));
                    eprintln!("measuring {name} for {duration} s ...");
                    let mut entry = match run(&cfg, &dir, &run_id) {
                        Ok(entry) => {
                            let png = out.join(format!("{name}.png"));
                            if let Err(e) = draw_cdf(
                                &png,
                                &format!("round trip, {name}"),
                                &rtt_samples(&dir),
                                &entry,
                            ) {
                                eprintln!("warning: {e}");
                            }
                            entry
                        }
                        Err(e) => {
                            eprintln!("warning: {e}");
                            json!({ "label": cfg.label(), "transport": cfg.transport, "wait": cfg.wait, "period_s": period, "error": e })
                        }
                    };
                    eprintln!("measuring the bare floor of {name} for {duration} s ...");
                    let mut floor = match run_floor(
                        &cfg,
                        &dir.join("floor"),
                        &format!("{run_id}-floor"),
                    ) {
                        Ok(f) => f,
                        Err(e) => {
                            eprintln!("warning: {e}");
                            json!({ "label": format!("{}-floor", cfg.label()), "transport": cfg.transport, "wait": cfg.wait, "period_s": period, "error": e })
                        }
                    };
                    // The law in this process, in the same round (the same load).
                    let law = law_bench(&cfg.scenario, 21)
                        .unwrap_or_else(|e| fail(format!("timing the law: {e}")));
                    entry["round"] = json!(round);
                    floor["round"] = json!(round);
                    entry["law_step_ns"] = json!(law.step_ns);
                    entry["law_control_ns"] = json!(law.control_ns);
                    measured.push((entry.clone(), floor.clone(), law));
                    configs.push(entry);
                    floors.push(floor);
                }
                summaries.push(rounds_summary(&cfg.label(), &measured));
            }
        }
    }
    // Ratios of iceoryx2's p50 to each baseline with the same wait and period.
    let mut ratios = Vec::new();
    for c in &configs {
        if c["transport"] != "iceoryx2" {
            continue;
        }
        for b in &configs {
            if b["transport"] != "iceoryx2"
                && b["wait"] == c["wait"]
                && b["period_s"] == c["period_s"]
                && b["round"] == c["round"]
            {
                let (a, bb) = (
                    c["rtt_ns"]["p50"].as_f64().unwrap_or(0.0),
                    b["rtt_ns"]["p50"].as_f64().unwrap_or(0.0),
                );
                if a > 0.0 {
                    ratios.push(json!({
                        "wait": c["wait"], "period_s": c["period_s"], "baseline": b["transport"],
                        "baseline_p50_over_iceoryx2_p50": bb / a,
                    }));
                }
            }
        }
    }
    // Each loop over its own transport's floor (same wait, same period): what the plant, the
    // controller and the recording add to the bare exchange.
    let mut overheads = Vec::new();
    for c in &configs {
        let Some(f) = floors.iter().find(|f| {
            f["transport"] == c["transport"]
                && f["wait"] == c["wait"]
                && f["period_s"] == c["period_s"]
                && f["round"] == c["round"]
                && f.get("error").is_none()
        }) else {
            continue;
        };
        let ratio = |q: &str| {
            let (l, b) = (
                c["rtt_ns"][q].as_f64().unwrap_or(0.0),
                f["rtt_ns"][q].as_f64().unwrap_or(0.0),
            );
            if b > 0.0 {
                json!(l / b)
            } else {
                serde_json::Value::Null
            }
        };
        overheads.push(json!({
            "transport": c["transport"], "wait": c["wait"], "period_s": c["period_s"],
            "round": c["round"],
            "loop_p50_ns": c["rtt_ns"]["p50"], "floor_p50_ns": f["rtt_ns"]["p50"],
            "loop_p99_ns": c["rtt_ns"]["p99"], "floor_p99_ns": f["rtt_ns"]["p99"],
            "p50_over_floor": ratio("p50"), "p99_over_floor": ratio("p99"),
        }));
    }
    drop(busy);
    eprintln!("probing how often this machine stalls a busy thread (5 s) ...");
    let stalls = tests::latency::stall_probe(5.0);
    let mut machine = machine();
    machine["stall_probe"] = stalls.clone();
    let report = json!({
        "machine": machine,
        "command": std::env::args().collect::<Vec<_>>().join(" "),
        "duration_s": duration,
        "configs": configs,
        "floors": floors,
        "overheads": overheads,
        "ratios": ratios,
        "rounds": rounds,
        "busy_loops": cli.busy_loops,
        "round_summaries": summaries,
    });
    std::fs::create_dir_all(&out).unwrap_or_else(|e| fail(format!("{}: {e}", out.display())));
    let path = out.join("report.json");
    std::fs::write(&path, serde_json::to_string_pretty(&report).unwrap() + "\n")
        .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    print!("{}", table(report["configs"].as_array().unwrap()));
    println!("bare floors (ping-pong of the same messages, same wait and period, no controller):");
    for f in report["floors"].as_array().unwrap() {
        match f.get("error").and_then(|e| e.as_str()) {
            Some(e) => println!(
                "  {:<34} failed: {}",
                f["label"].as_str().unwrap_or("?"),
                e.lines().next().unwrap_or("")
            ),
            None => println!(
                "  {:<34} rtt p50 {:>8.1}µs  p99 {:>8.1}µs  missed {}",
                f["label"].as_str().unwrap_or("?"),
                f["rtt_ns"]["p50"].as_f64().unwrap_or(0.0) / 1e3,
                f["rtt_ns"]["p99"].as_f64().unwrap_or(0.0) / 1e3,
                f["missed_deadlines"]
            ),
        }
    }
    for o in report["overheads"].as_array().unwrap() {
        println!(
            "{} loop / its floor ({}, {} s, round {}): p50 {:.2}x, p99 {:.2}x",
            o["transport"].as_str().unwrap_or("?"),
            o["wait"].as_str().unwrap_or("?"),
            o["period_s"],
            o["round"],
            o["p50_over_floor"].as_f64().unwrap_or(f64::NAN),
            o["p99_over_floor"].as_f64().unwrap_or(f64::NAN)
        );
    }
    if rounds > 1 {
        println!("alternated rounds (loop, floor, loop, …; the law timed in this process in each round):");
        print!(
            "{}",
            rounds_table(report["round_summaries"].as_array().unwrap())
        );
    }
    for r in report["ratios"].as_array().unwrap() {
        println!(
            "{} p50 / iceoryx2 p50 ({}, {} s): {:.1}x",
            r["baseline"].as_str().unwrap_or("?"),
            r["wait"].as_str().unwrap_or("?"),
            r["period_s"],
            r["baseline_p50_over_iceoryx2_p50"].as_f64().unwrap_or(0.0)
        );
    }
    println!(
        "machine stall probe: a lone busy thread was stopped {} times for > 100 µs ({} > 1 ms, longest {:.0} µs) in {} s",
        stalls["gaps_over_100us"], stalls["gaps_over_1ms"], stalls["max_gap_us"].as_f64().unwrap_or(0.0), stalls["duration_s"]
    );
    println!("report: {}", path.display());
}
