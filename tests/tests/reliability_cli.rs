//! Reliability of the command lines (issue 11, items 4, 6 and 11), with real processes: a
//! diverging run ends with exit 3 and names the signal; the output size guard; a period mismatch
//! is named and exits 2 on both sides; launch's controller child ends with its parent; every
//! harness binary parses its flags with clap.
//!
//! Each test uses its own run id and output folder. No timing is asserted beyond generous
//! liveness bounds.

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use tests::{binary, scenario_path, temp_dir};

fn run_id(tag: &str) -> String {
    format!("rel-{tag}-{}", std::process::id())
}

fn summary(dir: &Path) -> Value {
    let p = dir.join("summary.json");
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn csv_rows(dir: &Path) -> u64 {
    std::fs::read_to_string(dir.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count() as u64
        - 1
}

#[test]
fn a_diverging_simulation_exits_3_naming_the_signal_and_keeps_its_finite_rows() {
    let out = temp_dir("rel-diverge");
    let o = Command::new(binary("plant-service"))
        .arg("simulate")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--period", "0.5", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("diverged at t = "), "{}", stderr(&o));
    let s = summary(&out);
    let ended = s["ended"].as_str().unwrap();
    assert!(
        ended.starts_with("diverged at t = ") && ended.contains("plant state q"),
        "{ended}"
    );
    assert_eq!(csv_rows(&out), s["samples"].as_u64().unwrap());
    for key in ["rms_error", "max_abs_error_late", "max_abs_torque"] {
        for v in s[key].as_array().unwrap() {
            assert!(v.is_number(), "{key} = {}", s[key]);
        }
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn an_oversized_run_is_refused_before_it_writes_anything() {
    let out = temp_dir("rel-size").join("run");
    let o = Command::new(binary("plant-service"))
        .arg("simulate")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--period", "1e-6", "--duration", "1000", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("--record-every")
            && err.contains("--allow-large-output")
            && err.contains("GiB"),
        "{err}"
    );
    assert!(!out.join("trajectory.csv").exists());
    // The controller process applies the same guard.
    let o = Command::new(binary("controller-service"))
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--period", "1e-6", "--run-id", &run_id("size"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--record-every"), "{}", stderr(&o));
}

#[test]
fn record_every_decimates_the_csv_but_not_the_digest() {
    let (full, dec) = (temp_dir("rel-full"), temp_dir("rel-dec"));
    for (dir, extra) in [(&full, None), (&dec, Some("10"))] {
        let mut c = Command::new(binary("plant-service"));
        c.arg("simulate")
            .arg(scenario_path("ex3_4_1_adaptive"))
            .args(["--duration", "2", "--out"])
            .arg(dir);
        if let Some(n) = extra {
            c.args(["--record-every", n]);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (a, b) = (summary(&full), summary(&dec));
    assert_eq!(a["trajectory_digest"], b["trajectory_digest"]);
    assert_eq!(a["max_abs_error_late"], b["max_abs_error_late"]);
    assert_eq!(b["csv_every"], 10);
    assert_eq!(csv_rows(&full), 2001);
    assert_eq!(csv_rows(&dec), 201);
    let o = Command::new(binary("plant-service"))
        .args(["simulate", "--record-every", "0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&full).ok();
    std::fs::remove_dir_all(&dec).ok();
}

#[test]
fn a_period_given_to_the_plant_only_is_named_and_both_sides_exit_2() {
    let out = temp_dir("rel-period");
    let id = run_id("period");
    let plant = Command::new(binary("plant-service"))
        .arg("serve")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--period", "0.002", "--run-id", &id, "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let ctrl = Command::new(binary("controller-service"))
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--run-id", &id, "--out"])
        .arg(out.join("controller"))
        .output()
        .unwrap();
    let plant = plant.wait_with_output().unwrap();
    assert_eq!(ctrl.status.code(), Some(2), "{}", stderr(&ctrl));
    assert_eq!(plant.status.code(), Some(2), "{}", stderr(&plant));
    let c = stderr(&ctrl);
    assert!(
        c.contains("run.period = 0.002 s") && c.contains("0.001 s"),
        "{c}"
    );
    assert!(!c.contains("different scenario"), "{c}");
    let p = stderr(&plant);
    assert!(
        p.contains("run.period = 0.002 s") && p.contains("--period"),
        "{p}"
    );
    let ended = summary(&out)["ended"].as_str().unwrap().to_owned();
    assert!(ended.contains("run.period"), "{ended}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_diverging_launch_exits_3_on_both_sides() {
    let out = temp_dir("rel-launch-diverge");
    let o = Command::new(binary("plant-service"))
        .arg("launch")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--period", "0.5", "--run-id", &run_id("ldiv"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let plant = summary(&out);
    let ended = plant["ended"].as_str().unwrap();
    assert!(
        ended.starts_with("diverged at t = ") && ended.contains("plant state"),
        "{ended}"
    );
    assert_eq!(csv_rows(&out), plant["samples"].as_u64().unwrap());
    let ctrl = summary(&out.join("controller"));
    assert!(
        ctrl["ended"]
            .as_str()
            .unwrap()
            .starts_with("diverged at t = "),
        "{}",
        ctrl["ended"]
    );
    std::fs::remove_dir_all(&out).ok();
}

/// Realtime mode takes the same check: h = 0.5 s diverges at the third state (1.5 s of wall
/// clock).
#[test]
fn a_diverging_realtime_launch_exits_3() {
    let out = temp_dir("rel-rt-diverge");
    let o = Command::new(binary("plant-service"))
        .arg("launch")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args([
            "--mode",
            "realtime",
            "--period",
            "0.5",
            "--run-id",
            &run_id("rtdiv"),
        ])
        .args(["--peer-timeout", "5", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let s = summary(&out);
    assert_eq!(s["mode"], "realtime");
    let ended = s["ended"].as_str().unwrap();
    assert!(
        ended.starts_with("diverged at t = ") && ended.contains("plant state"),
        "{ended}"
    );
    assert_eq!(csv_rows(&out), s["samples"].as_u64().unwrap());
    std::fs::remove_dir_all(&out).ok();
}

/// `launch`'s child (the hidden `controller` subcommand) must not outlive a parent killed with
/// SIGKILL. Here the parent is a shell that starts it exactly as launch does (the parent pid in
/// the environment) and no plant ever comes: without the fix the child waits out its 600 s
/// connect timeout.
#[test]
fn the_launch_controller_child_ends_when_its_parent_is_killed() {
    let out = temp_dir("rel-orphan");
    let mut shell = Command::new("sh")
        .arg("-c")
        .arg(
            "NNCONTROL_LAUNCH_PARENT_PID=$$ \"$0\" controller \"$1\" --run-id \"$2\" \
             --connect-timeout 600 --out \"$3\" & echo $!; wait",
        )
        .arg(binary("plant-service"))
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .arg(run_id("orphan"))
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(shell.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let child: u32 = line.trim().parse().unwrap();
    let stat = format!("/proc/{child}/stat");
    let alive = || {
        std::fs::read_to_string(&stat).is_ok_and(|s| {
            // The state follows the parenthesised command name; a zombie has exited.
            s.rsplit_once(')')
                .is_some_and(|(_, rest)| !rest.trim_start().starts_with('Z'))
        })
    };
    // Let it get past its start-up (it is waiting for a plant).
    std::thread::sleep(Duration::from_millis(300));
    assert!(alive(), "the controller child did not start");
    shell.kill().unwrap();
    shell.wait().unwrap();
    let start = Instant::now();
    while alive() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let still = alive();
    if still {
        // SAFETY-free cleanup through the kill command: never leave the orphan behind.
        let _ = Command::new("kill")
            .arg("-9")
            .arg(child.to_string())
            .status();
    }
    assert!(!still, "the controller child outlived its killed parent");
    std::fs::remove_dir_all(&out).ok();
}

/// Every binary: --help prints usage and exits 0 without running anything, an unknown flag or
/// a bad value exits 2 with clap's message, never a panic.
#[test]
fn every_binary_parses_its_flags_with_clap() {
    let run = |bin: &str, args: &[&str]| -> Output {
        Command::new(binary(bin))
            .args(args)
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap()
    };
    for (bin, sub) in [
        ("plant-service", vec![]),
        ("plant-service", vec!["simulate"]),
        ("plant-service", vec!["launch"]),
        ("controller-service", vec![]),
        ("lockstep-throughput", vec![]),
        ("latency-report", vec![]),
        ("ipc-test-peer", vec![]),
    ] {
        let mut help = sub.clone();
        help.push("--help");
        let o = run(bin, &help);
        assert_eq!(o.status.code(), Some(0), "{bin} {help:?}: {}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("Usage:"), "{bin} {help:?}: {text}");
        assert!(
            !text.contains("steps/s"),
            "{bin} --help ran the benchmark: {text}"
        );
        let mut bad = sub.clone();
        bad.push("--no-such-flag");
        let o = run(bin, &bad);
        assert_eq!(o.status.code(), Some(2), "{bin} {bad:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("--no-such-flag"),
            "{bin}: {}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"), "{bin}: {}", stderr(&o));
    }
    for (bin, args, says) in [
        ("lockstep-throughput", vec!["--wait", "bogus"], "bogus"),
        ("lockstep-throughput", vec!["--rounds", "x"], "--rounds"),
        ("latency-report", vec!["--periods", "5ms"], "--periods"),
        (
            "latency-report",
            vec!["--period", "1"],
            "nothing would be measured",
        ),
        ("latency-report", vec!["--period", "5parsecs"], "5parsecs"),
        ("latency-report", vec!["--wait", "bogus"], "bogus"),
        ("ipc-test-peer", vec!["schema-v0", "x", "soon"], "soon"),
        ("plant-service", vec!["serve", "--wait", "bogus"], "bogus"),
        (
            "controller-service",
            vec!["--record-every", "0"],
            "--record-every",
        ),
    ] {
        let o = run(bin, &args);
        assert_eq!(o.status.code(), Some(2), "{bin} {args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(says) && !err.contains("panicked"),
            "{bin} {args:?}: {err}"
        );
    }
}

/// A finite but huge state makes the controller's own torque overflow: the controller must not
/// send it, but stop with `diverged` (exit 3) and tell the plant why in its ABORT.
#[test]
fn a_controller_whose_torque_overflows_stops_as_diverged() {
    let out = temp_dir("rel-ctrl-diverge");
    let id = run_id("cdiv");
    let ctrl = Command::new(binary("controller-service"))
        .arg(scenario_path("ex4_no_nn"))
        .args(["--run-id", &id, "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let peer = Command::new(binary("ipc-test-peer"))
        .args(["huge-plant", &id])
        .arg(scenario_path("ex4_no_nn"))
        .output()
        .unwrap();
    let ctrl = ctrl.wait_with_output().unwrap();
    assert_eq!(ctrl.status.code(), Some(3), "{}", stderr(&ctrl));
    let err = stderr(&ctrl);
    assert!(
        err.contains("diverged at t = 0: control input tau"),
        "{err}"
    );
    let answer = String::from_utf8_lossy(&peer.stdout);
    assert!(
        answer.contains(&format!(
            "abort reason={}",
            shared_io::messages::reason::DIVERGED
        )),
        "{answer} {}",
        stderr(&peer)
    );
    let s = summary(&out);
    assert!(s["ended"]
        .as_str()
        .unwrap()
        .starts_with("diverged at t = 0: control input"));
    assert_eq!(s["samples"], 0);
    std::fs::remove_dir_all(&out).ok();
}
