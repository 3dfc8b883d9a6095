//! The controller process keeps what it learned: at the end of a run over iceoryx2 it writes
//! `controller/controller_state.bin`, the same `SavedState` the FMU state uses (with the
//! scenario it was learned in, `shared_types::state_file`), and a fresh
//! controller of the same scenario restored from it holds exactly those weights.

use controller_service::{build_loop_controller, SavedState};
use shared_types::state_file::StateFileBody;
use std::process::{Command, Stdio};
use tests::{binary, load_scenario, scenario_path, temp_dir};

#[test]
fn launch_writes_a_controller_checkpoint_that_restores() {
    let name = "ex4_3_1_two_layer_nn";
    let out = temp_dir("controller-checkpoint");
    let id = format!("t-checkpoint-{}", std::process::id());
    let result = Command::new(binary("plant-service"))
        .args([
            "launch",
            "--run-id",
            &id,
            "--peer-timeout",
            "5",
            "--duration",
            "0.5",
        ])
        .arg(scenario_path(name))
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let bytes = std::fs::read(out.join("controller").join("controller_state.bin")).unwrap();
    let s = load_scenario(name);
    let body = StateFileBody::decode(&bytes).unwrap();
    assert_eq!(body.check_scenario(&s), Ok(()));
    assert_eq!(body.scenario, name);
    let saved: SavedState = body.state;
    assert_eq!(saved.kind, "two_layer_nn");
    let mut fresh = build_loop_controller(&s).unwrap();
    let untrained = fresh.save_state().unwrap();
    assert_ne!(untrained, saved, "the run learned nothing");
    fresh.restore_state(&saved).unwrap();
    assert_eq!(fresh.save_state().unwrap(), saved);
    // The weight norms the controller reports match the checkpoint's (W_norm, V_norm > 0).
    let mut values = [0.0; 4];
    fresh.state_values(&mut values);
    assert!(values[0] > 0.0 && values[1] > 0.0, "{values:?}");
}
