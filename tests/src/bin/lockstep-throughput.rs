//! Benchmark (not a test): lockstep steps per second of a scenario over iceoryx2 against the
//! in-process `simulate` of the same scenario, in the same run.
//!
//! `cargo run --release -p tests --bin lockstep-throughput -- [SCENARIO] [--wait spin] [--repeat 5]`

use std::process::Command;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |name: &str, default: &str| -> String {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
            .unwrap_or_else(|| default.to_owned())
    };
    let scenario = args
        .first()
        .filter(|a| !a.starts_with("--"))
        .cloned()
        .unwrap_or_else(|| {
            tests::scenario_path("ex4_3_1_two_layer_nn")
                .display()
                .to_string()
        });
    let wait = flag("--wait", "spin");
    let repeat: usize = flag("--repeat", "5").parse().expect("--repeat N");
    let s = shared_types::Scenario::load(&scenario).unwrap_or_else(|e| panic!("{e}"));

    // In process, no file output (best of `repeat`).
    let mut best_sim = f64::MAX;
    for _ in 0..repeat {
        let t = Instant::now();
        let sum = plant_service::simulate::simulate(&s, None, |_| {}).expect("simulate");
        best_sim = best_sim.min(t.elapsed().as_secs_f64());
        assert_eq!(sum.ended, "completed");
    }
    let steps = s.steps() as f64;
    let sim_rate = steps / best_sim;

    let bin = tests::binary("plant-service");
    let mut best_ipc = f64::MAX;
    let mut rtt_p50 = 0;
    for i in 0..repeat {
        let out = tests::temp_dir(&format!("throughput-{i}"));
        let run_id = format!("bench-{}-{i}", std::process::id());
        let status = Command::new(&bin)
            .args([
                "launch",
                &scenario,
                "--run-id",
                &run_id,
                "--wait",
                &wait,
                "--peer-timeout",
                "5",
            ])
            .arg("--out")
            .arg(&out)
            .env("RUST_LOG", "warn")
            .output()
            .expect("launch");
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        let sum: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let loop_s = sum["loop_s"].as_f64().unwrap();
        if loop_s < best_ipc {
            best_ipc = loop_s;
            rtt_p50 = sum["latency"]["rtt_ns"]["p50"].as_u64().unwrap();
        }
        std::fs::remove_dir_all(&out).ok();
    }
    let ipc_rate = steps / best_ipc;
    println!(
        "scenario {} ({} steps), best of {repeat}",
        s.name,
        s.steps()
    );
    println!(
        "  simulate (in process)   : {:>10.0} steps/s  ({:.2} µs/step)",
        sim_rate,
        1e6 / sim_rate
    );
    println!(
        "  iceoryx2 lockstep ({wait:<5}): {:>10.0} steps/s  ({:.2} µs/step, round trip p50 {} ns, incl. CSV recording)",
        ipc_rate,
        1e6 / ipc_rate,
        rtt_p50
    );
    println!("  ratio simulate / iceoryx2: {:.2}", sim_rate / ipc_rate);
}
