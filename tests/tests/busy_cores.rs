//! The default wait strategy (`spin-yield`) on busy cores: two threads that only spin run beside
//! both processes (on a 2-core machine: every core taken). A realtime run keeps running to its
//! end with its missed deadlines counted, never an abort while both processes live; a lockstep
//! run still gives the in-process trajectory bit for bit. Throughput itself is the
//! `lockstep-throughput --busy-loops 2` benchmark's; the one bound asserted (ignored by
//! default) is far below what the blocking fallback gives and far above the collapse without
//! it (130–190 steps/s measured on the 2-vCPU VM under two busy loops).

use serde_json::Value;
use std::process::Command;
use tests::latency::BusyLoops;
use tests::{binary, scenario_path, temp_dir};

/// The tests here load the machine on purpose: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn launch(tag: &str, mode: &str, duration: &str) -> (Value, std::path::PathBuf) {
    let out = temp_dir(&format!("busy-{tag}"));
    let o = Command::new(binary("plant-service"))
        .arg("launch")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args([
            "--mode",
            mode,
            "--wait",
            "spin-yield",
            "--duration",
            duration,
        ])
        .args(["--run-id", &format!("t-busy-{tag}-{}", std::process::id())])
        .args(["--warmup-steps", "100"])
        .arg("--out")
        .arg(&out)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{tag}: launch exited {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (s, out)
}

#[test]
fn a_realtime_run_on_busy_cores_keeps_running_and_counts_its_missed_deadlines() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let busy = BusyLoops::start(2);
    let (s, out) = launch("rt", "realtime", "1.5s");
    drop(busy);
    assert_eq!(s["ended"], "completed", "{s}");
    assert_eq!(s["samples"], 1501);
    let measured = 1501 - s["latency"]["warmup_steps"].as_u64().unwrap();
    let missed = s["missed_deadlines"].as_u64().unwrap();
    let answered = s["latency"]["rtt_ns"]["count"].as_u64().unwrap();
    // every measured step is a round trip or a counted miss
    assert_eq!(answered + missed, measured, "{s}");
    assert!(answered > 0, "no command arrived in time at all: {s}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_lockstep_run_on_busy_cores_gives_the_in_process_trajectory() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let busy = BusyLoops::start(2);
    let (s, out) = launch("lock", "lockstep", "1s");
    drop(busy);
    assert_eq!(s["ended"], "completed", "{s}");
    let mut sc = tests::load_scenario("ex4_3_1_two_layer_nn");
    sc.run.duration = 1.0;
    let reference = plant_service::process::simulate::simulate(&sc, None, |_| {}).unwrap();
    assert_eq!(s["trajectory_digest"], reference.trajectory_digest.as_str());
    std::fs::remove_dir_all(&out).ok();
}

/// The degradation's figure as a bound: ≥ 300 lockstep steps/s under two busy loops (the
/// collapse without the blocking fallback: 130–190). Ignored by default: a figure, on a
/// machine the test command shares.
#[test]
#[ignore]
fn lockstep_on_busy_cores_does_not_collapse() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let busy = BusyLoops::start(2);
    let (s, out) = launch("rate", "lockstep", "1s");
    drop(busy);
    let rate = s["steps_per_s"].as_f64().unwrap();
    assert!(rate >= 300.0, "{rate:.0} steps/s under two busy loops");
    std::fs::remove_dir_all(&out).ok();
}
