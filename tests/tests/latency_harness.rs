//! The latency harness measures what it claims: a short realtime run (2 s at 1 kHz) over
//! iceoryx2 with busy polling, and one over the Unix-socket baseline. Only generous bounds on
//! the figures themselves: those come from `latency-report`, not from a timed test.

use serde_json::Value;
use tests::latency::{draw_cdf, rtt_samples, run, table, Config};

/// The harness tests run one at a time: two realtime co-simulations on a 2-core machine would
/// measure each other.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn measure(transport: &str, wait: &str) -> (Value, std::path::PathBuf) {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let cfg = Config {
        transport: transport.into(),
        wait: wait.into(),
        period_s: 1e-3,
        duration_s: 2.0,
        warmup_steps: 100,
        // No SCHED_FIFO here: two FIFO spinners pinned to the two cores of a CI machine would
        // starve every other test process. The report binary offers it (--rt-priority).
        pin: false,
        rt_priority: None,
        mlock: true,
        // The PD-only loop (Kv r): these tests check the harness's accounting, and on a loaded
        // machine a run with many missed deadlines holds stale torques for long stretches, which
        // the learning loop of Ex 4.3.1 did not always survive (ended "diverged"); the PD loop
        // has no learned state to wind up. latency-report keeps the Ex 4.3.1 default.
        scenario: tests::scenario_path("ex4_no_nn"),
    };
    let dir = tests::temp_dir(&format!("latency-{transport}-{wait}"));
    let entry = run(
        &cfg,
        &dir,
        &format!("t-lat-{transport}-{}", std::process::id()),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (entry, dir)
}

fn check_entry(e: &Value) {
    for key in [
        "transport",
        "wait",
        "period_s",
        "steps",
        "warmup_steps",
        "rtt_ns",
        "compute_ns",
        "lateness_ns",
        "missed_deadlines",
        "seq_gaps",
        "pinned",
        "rt_priority",
    ] {
        assert!(e.get(key).is_some(), "entry lacks {key}: {e}");
    }
    assert_eq!(e["ended"], "completed");
    let samples = e["samples"].as_u64().unwrap();
    assert_eq!(samples, 2001);
    let measured = samples - e["warmup_steps"].as_u64().unwrap();
    let missed = e["missed_deadlines"].as_u64().unwrap();
    let rtt = e["rtt_ns"]["count"].as_u64().unwrap();
    // Every measured step is either a round trip or a missed deadline, never both or neither.
    assert_eq!(
        rtt + missed,
        measured,
        "{rtt} round trips + {missed} misses vs {measured} steps"
    );
    assert_eq!(e["compute_ns"]["count"].as_u64().unwrap(), rtt);
    assert_eq!(e["lateness_ns"]["count"].as_u64().unwrap(), measured);
    assert_eq!(e["seq_gaps"], 0);
    for h in ["rtt_ns", "compute_ns", "lateness_ns"] {
        let p = |k: &str| e[h][k].as_u64().unwrap();
        assert!(
            p("p50") <= p("p90")
                && p("p90") <= p("p99")
                && p("p99") <= p("p999")
                && p("p999") <= p("max"),
            "{h} percentiles out of order: {}",
            e[h]
        );
    }
    // Pinning/priority are tried; what was obtained is recorded (null if refused).
    assert!(e["pinned"].is_null() || e["pinned"].is_u64());
    assert!(e["rt_priority"].is_null() || e["rt_priority"].is_i64());
}

#[test]
fn harness_counts_every_step_over_iceoryx2_busy_polling() {
    let (e, dir) = measure("iceoryx2", "spin");
    check_entry(&e);
    // No latency bound here: timing is a benchmark's job (latency-report), and a loaded 2-core
    // machine stalls busy threads for milliseconds. The p50 must exist and be a real round trip.
    assert!(
        e["rtt_ns"]["p50"].as_u64().unwrap() > 0,
        "p50 {}",
        e["rtt_ns"]["p50"]
    );
    // latency.csv has one row per step (warm-up included); misses have no round trip.
    let rows = std::fs::read_to_string(dir.join("latency.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 2001);
    let samples = rtt_samples(&dir);
    let counted = e["rtt_ns"]["count"].as_u64().unwrap() as usize;
    assert!(samples.len() >= counted && samples.len() <= counted + 100);
    let png = dir.join("cdf.png");
    draw_cdf(&png, "test", &samples, &e).unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() > 5_000);
    assert!(table(std::slice::from_ref(&e)).contains("iceoryx2-spin-1ms"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn harness_counts_every_step_over_the_unix_socket_baseline() {
    let (e, dir) = measure("uds", "event");
    check_entry(&e);
    assert_eq!(e["transport"], "uds");
    std::fs::remove_dir_all(&dir).ok();
}

/// `transport-floor --lockstep` (the floor `lockstep-throughput` prints beside its steps/s):
/// back-to-back round trips for the duration, counted after the warm-up, as a rate.
#[test]
fn the_lockstep_floor_counts_its_round_trips() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tests::temp_dir("lockstep-floor");
    let json = dir.join("floor.json");
    let o = std::process::Command::new(tests::binary("transport-floor"))
        .args([
            "--lockstep",
            "--transport",
            "iceoryx2",
            "--wait",
            "spin-yield",
        ])
        .args(["--duration", "0.3", "--warmup", "50"])
        .args(["--run-id", &format!("t-lsfloor-{}", std::process::id())])
        .arg("--out")
        .arg(&json)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["mode"], "lockstep");
    let n = v["round_trips"].as_u64().unwrap();
    let secs = v["seconds"].as_f64().unwrap();
    assert!(n > 0 && secs > 0.0, "{v}");
    let rate = v["round_trips_per_s"].as_f64().unwrap();
    assert!((rate - n as f64 / secs).abs() < 1e-6 * rate, "{v}");
    // every counted round trip is in the histogram
    assert_eq!(v["rtt_ns"]["count"].as_u64().unwrap(), n, "{v}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `lockstep-throughput`'s length: a scenario of fewer than `--min-steps` steps runs that many
/// (Ex 4.3.1 has 10,000), `--duration` sets the length instead; the report's figures are rates
/// over the steps run, with the floor beside.
#[test]
fn lockstep_throughput_runs_at_least_min_steps_unless_told_a_duration() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tests::temp_dir("lockstep-throughput");
    let run = |tag: &str, length: &[&str]| -> Value {
        let json = dir.join(format!("{tag}.json"));
        let o = std::process::Command::new(tests::binary("lockstep-throughput"))
            .args([
                "--transport",
                "iceoryx2",
                "--wait",
                "spin-yield",
                "--rounds",
                "2",
            ])
            .args(["--floor-duration", "0.2"])
            .args(length)
            .arg("--out")
            .arg(&json)
            .env("RUST_LOG", "warn")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{tag}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let lengthened = run("min-steps", &["--min-steps", "12000"]);
    assert_eq!(lengthened["steps"], 12000, "{lengthened}");
    let as_is = run("as-is", &["--min-steps", "0"]);
    assert_eq!(as_is["steps"], 10000, "{as_is}");
    // --record-every reaches the plant (the tool checks its summary's csv_every)
    let told = run(
        "duration",
        &[
            "--duration",
            "2s",
            "--min-steps",
            "12000",
            "--record-every",
            "7",
        ],
    );
    assert_eq!(told["record_every"], 7, "{told}");
    assert_eq!(told["steps"], 2000, "{told}");
    for v in [&lengthened, &as_is, &told] {
        let row = &v["transports"][0];
        assert_eq!(row["transport"], "iceoryx2", "{v}");
        let (steps, floor) = (
            row["steps_per_s"].as_f64().unwrap(),
            row["floor_round_trips_per_s"].as_f64().unwrap(),
        );
        assert!(steps > 0.0 && floor > 0.0, "{v}");
        // alternated: two rounds, each its loop against the faster floor around it (three
        // floors in all), and the headline the median of the two
        let rounds = row["rounds"].as_array().unwrap();
        assert_eq!(rounds.len(), 2, "{v}");
        let mut ratios = Vec::new();
        for r in rounds {
            let g = |k: &str| r[k].as_f64().unwrap();
            let faster =
                g("floor_before_round_trips_per_s").max(g("floor_after_round_trips_per_s"));
            assert!(
                (g("steps_over_floor") - g("steps_per_s") / faster).abs() < 1e-12,
                "{v}"
            );
            ratios.push(g("steps_over_floor"));
        }
        assert_eq!(
            rounds[0]["floor_after_round_trips_per_s"], rounds[1]["floor_before_round_trips_per_s"],
            "{v}"
        );
        let median = (ratios[0] + ratios[1]) / 2.0;
        assert!(
            (row["steps_over_floor"].as_f64().unwrap() - median).abs() < 1e-12,
            "{v}"
        );
        assert_eq!(
            row["steps_over_floor_range"][0].as_f64().unwrap(),
            ratios[0].min(ratios[1]),
            "{v}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
