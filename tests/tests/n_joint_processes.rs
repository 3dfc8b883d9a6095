//! n-joint arms as two processes over iceoryx2: a 3-joint URDF run gives `simulate`'s trajectory
//! bit for bit, and a controller refuses a plant whose state has another dimension, naming both.

use std::process::{Command, Stdio};
use std::time::Duration;
use tests::{binary, load_scenario, scenario_path, stderr_of, summary, temp_dir, wait_within};

fn run_id(tag: &str) -> String {
    format!("t-nj-{tag}-{}", std::process::id())
}

#[test]
fn a_three_joint_urdf_arm_over_iceoryx2_matches_simulate() {
    let out = temp_dir("nj-launch");
    let id = run_id("launch");
    let mut s = load_scenario("arm3_two_layer_nn");
    s.run.duration = 2.0;
    let result = Command::new(binary("plant-service"))
        .args([
            "launch",
            "--run-id",
            &id,
            "--duration",
            "2",
            "--peer-timeout",
            "5",
        ])
        .arg(scenario_path("arm3_two_layer_nn"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let expected = plant_service::process::simulate::simulate(&s, None, |_| {}).unwrap();
    let (plant_side, ctrl_side) = (summary(&out), summary(&out.join("controller")));
    assert_eq!(plant_side["outputs"], serde_json::json!(["q1", "q2", "q3"]));
    assert_eq!(
        plant_side["trajectory_digest"],
        expected.trajectory_digest.as_str()
    );
    assert_eq!(
        ctrl_side["trajectory_digest"],
        expected.trajectory_digest.as_str()
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_plant_state_of_another_dimension_is_refused_naming_both() {
    let out = temp_dir("nj-dim");
    let id = run_id("dim");
    let mut p = Command::new(binary("plant-service"))
        .args(["serve", "--run-id", &id, "--peer-timeout", "5"])
        .arg(scenario_path("arm3_two_layer_nn"))
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut c = Command::new(binary("controller-service"))
        .arg(scenario_path("arm6_pd"))
        .args(["--run-id", &id, "--peer-timeout", "5"])
        .arg("--out")
        .arg(out.join("controller"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (cs, _) = wait_within(&mut c, Duration::from_secs(60), "the controller");
    let (ps, _) = wait_within(&mut p, Duration::from_secs(60), "the plant");
    let err = stderr_of(c);
    assert_eq!(cs.code(), Some(2), "{err}");
    assert!(
        err.contains("states of 6 values") && err.contains("has 12 (q1, q2, q3, q4, q5, q6, dq1"),
        "{err}"
    );
    assert!(!ps.success(), "the plant ended {ps:?}: {}", stderr_of(p));
    std::fs::remove_dir_all(&out).ok();
}
