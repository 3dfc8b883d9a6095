//! Latency and jitter of the plant↔controller loop, measured the way real-time engineers do:
//! real processes in realtime mode, hdrhistogram percentiles, iceoryx2 against Unix-socket and
//! UDP baselines in the same run with the same messages.
//!
//! `cargo run --release -p tests --bin latency-report -- [--period 1ms,100us] [--duration 10s]
//!  [--wait spin,spin-yield,event] [--transport iceoryx2,uds,udp] [--warmup 200] [--pin]
//!  [--rt-priority 80] [--mlock] [--out DIR]`

use serde_json::json;
use std::path::PathBuf;
use tests::latency::{draw_cdf, machine, rtt_samples, run, table, Config};

fn parse_time(s: &str) -> Result<f64, String> {
    let (num, scale) = if let Some(v) = s.strip_suffix("us") {
        (v, 1e-6)
    } else if let Some(v) = s.strip_suffix("ms") {
        (v, 1e-3)
    } else if let Some(v) = s.strip_suffix('s') {
        (v, 1.0)
    } else {
        (s, 1.0)
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("{s:?} is not a time (e.g. 1ms, 100us, 10s)"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v * scale)
    } else {
        Err(format!("{s:?} must be positive"))
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!(
            "{}",
            include_str!("latency-report.rs")
                .lines()
                .take(8)
                .map(|l| l.trim_start_matches("//!").trim_start())
                .collect::<Vec<_>>()
                .join("\n")
        );
        return;
    }
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let fail = |msg: String| -> ! {
        eprintln!("error: {msg}");
        std::process::exit(2);
    };
    let periods: Vec<f64> = value("--period")
        .unwrap_or_else(|| "1ms,100us".into())
        .split(',')
        .map(|p| parse_time(p).unwrap_or_else(|e| fail(format!("--period: {e}"))))
        .collect();
    let duration = parse_time(&value("--duration").unwrap_or_else(|| "10s".into()))
        .unwrap_or_else(|e| fail(format!("--duration: {e}")));
    let waits: Vec<String> = value("--wait")
        .unwrap_or_else(|| "spin,spin-yield,event".into())
        .split(',')
        .map(str::to_owned)
        .collect();
    for w in &waits {
        if !["spin", "spin-yield", "event"].contains(&w.as_str()) {
            fail(format!("--wait: unknown strategy {w:?}"));
        }
    }
    let transports: Vec<String> = value("--transport")
        .unwrap_or_else(|| "iceoryx2,uds,udp".into())
        .split(',')
        .map(str::to_owned)
        .collect();
    for t in &transports {
        if !["iceoryx2", "uds", "udp"].contains(&t.as_str()) {
            fail(format!("--transport: unknown transport {t:?}"));
        }
    }
    let warmup: u64 = value("--warmup").map_or(200, |v| {
        v.parse()
            .unwrap_or_else(|_| fail(format!("--warmup: {v:?}")))
    });
    let out = PathBuf::from(value("--out").unwrap_or_else(|| "results/latency".into()));
    let pin = args.iter().any(|a| a == "--pin");
    let mlock = args.iter().any(|a| a == "--mlock");
    let rt_priority = value("--rt-priority").map(|v| {
        v.parse()
            .unwrap_or_else(|_| fail(format!("--rt-priority: {v:?}")))
    });

    let mut configs = Vec::new();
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
                let dir = out.join(cfg.label());
                eprintln!("measuring {} for {duration} s ...", cfg.label());
                let run_id = format!(
                    "lat-{}-{}",
                    std::process::id(),
                    cfg.label().replace('.', "_")
                );
                match run(&cfg, &dir, &run_id) {
                    Ok(entry) => {
                        let png = out.join(format!("{}.png", cfg.label()));
                        if let Err(e) = draw_cdf(
                            &png,
                            &format!("round trip, {}", cfg.label()),
                            &rtt_samples(&dir),
                            &entry,
                        ) {
                            eprintln!("warning: {e}");
                        }
                        configs.push(entry);
                    }
                    Err(e) => {
                        eprintln!("warning: {e}");
                        configs.push(json!({ "label": cfg.label(), "transport": cfg.transport, "wait": cfg.wait, "period_s": period, "error": e }));
                    }
                }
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
    eprintln!("probing how often this machine stalls a busy thread (5 s) ...");
    let stalls = tests::latency::stall_probe(5.0);
    let mut machine = machine();
    machine["stall_probe"] = stalls.clone();
    let report = json!({
        "machine": machine,
        "command": std::env::args().collect::<Vec<_>>().join(" "),
        "duration_s": duration,
        "configs": configs,
        "ratios": ratios,
    });
    std::fs::create_dir_all(&out).unwrap_or_else(|e| fail(format!("{}: {e}", out.display())));
    let path = out.join("report.json");
    std::fs::write(&path, serde_json::to_string_pretty(&report).unwrap() + "\n")
        .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    print!("{}", table(report["configs"].as_array().unwrap()));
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
