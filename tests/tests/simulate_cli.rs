//! The `simulate` command as a user runs it: outputs, exit codes, error messages.

use std::process::Command;
use tests::{binary, scenario_path, temp_dir};

#[test]
fn simulate_writes_csv_summary_and_plot() {
    let out = temp_dir("sim-cli");
    let status = Command::new(binary("plant-service"))
        .args(["simulate"])
        .arg(scenario_path("ex3_4_1_adaptive"))
        .arg("--out")
        .arg(&out)
        .arg("--duration")
        .arg("2")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "plant",
        "controller",
        "transport",
        "period_s",
        "duration_s",
        "steps",
        "rms_error",
        "rms_error_late",
        "max_abs_error_late",
        "max_abs_torque",
        "controller_state",
        "trajectory_digest",
        "ended",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["transport"], "in-process");
    assert_eq!(summary["steps"], 2000);
    assert_eq!(summary["ended"], "completed");
    assert_eq!(
        summary["controller_state"]["phi"].as_array().unwrap().len(),
        2
    );
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("t,q1,q2,dq1,dq2,q1_d,q2_d,e_q1,e_q2,tau1,tau2,r_norm"),
        "{header}"
    );
    assert_eq!(lines.count(), 2001);
    let png = std::fs::read(out.join("tracking.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 20_000, "plot suspiciously small");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_scenario_exits_two_naming_file_key_and_value() {
    let dir = temp_dir("bad-cli");
    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(scenario_path("ex4_3_1_two_layer_nn"))
        .unwrap()
        .replace("hidden = 10", "hidden = 0");
    std::fs::write(&bad, text).unwrap();
    let out = Command::new(binary("plant-service"))
        .arg("simulate")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("controller.hidden") && err.contains("= 0"),
        "{err}"
    );

    let out = Command::new(binary("plant-service"))
        .args(["simulate", "/nonexistent.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent.toml"));

    let out = Command::new(binary("plant-service"))
        .arg("simulate")
        .arg(scenario_path("ex4_no_nn"))
        .args(["--duration", "-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_explains_every_flag() {
    let out = Command::new(binary("plant-service"))
        .args(["simulate", "--help"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for flag in ["--out", "--duration", "SCENARIO"] {
        assert!(text.contains(flag), "help lacks {flag}: {text}");
    }
}

#[test]
fn mcap_log_in_an_unwritable_place_is_refused_naming_the_file() {
    let out = temp_dir("sim-mcap-bad");
    let mcap = out.join("no-such-dir").join("run.mcap");
    let run = Command::new(binary("plant-service"))
        .args(["simulate", "--duration", "0.1", "--mcap"])
        .arg(&mcap)
        .arg(scenario_path("ex4_no_nn"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        err.contains(&format!("cannot write the MCAP log {}", mcap.display())),
        "{err}"
    );
    std::fs::remove_dir_all(&out).ok();
}
