//! The warm start (`--initial-state FILE`): a run that starts from the learned state a first run
//! wrote (`controller_state.bin`) tracks far better from its first second, through `simulate`
//! and through `launch` and `serve` + `controller-service` (two processes, bit for bit the same
//! run), and a file of another scenario, another controller kind or size, a damaged file or one
//! holding a NaN is refused with exit 2 naming the file and what differs.
//!
//! Scenario: Ex 6.3.3 case 1 (the CSTR under the Table 6.3.1 NN with unknown f and g), which
//! starts on its set-point, so its first second's error is what the untrained nets cost. The
//! first run is 20 s (before the inlet step at t = 40 s), the warm runs 2 s. (Ex 4.3.1 does not
//! show it: its q2 starts 1 rad off q_d, a transient the learned weights cannot remove; its
//! first second's rms error falls only from 0.48 to 0.40 rad.)

use controller_service::build_loop_controller;
use controller_service::saved_state::StateError;
use shared_types::state_file::StateFileBody;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use tests::{binary, load_scenario, scenario_path, summary, temp_dir};

const SCENARIO: &str = "ex6_3_3_cstr_case1";

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Runs `simulate` of the scenario for `duration`, optionally from `initial`, into `out`.
fn simulate(duration: &str, out: &Path, initial: Option<&Path>) -> Output {
    let mut cmd = Command::new(binary("plant-service"));
    cmd.arg("simulate")
        .arg(scenario_path(SCENARIO))
        .args(["--duration", duration])
        .arg("--out")
        .arg(out);
    if let Some(i) = initial {
        cmd.arg("--initial-state").arg(i);
    }
    cmd.output().unwrap()
}

/// `launch` of the scenario for `duration` with its own run id, optionally from `initial`.
fn launch(tag: &str, duration: &str, out: &Path, initial: Option<&Path>) -> Output {
    let id = format!("t-warm-{tag}-{}", std::process::id());
    let mut cmd = Command::new(binary("plant-service"));
    cmd.arg("launch")
        .arg(scenario_path(SCENARIO))
        .args([
            "--run-id",
            &id,
            "--duration",
            duration,
            "--peer-timeout",
            "5",
        ])
        .arg("--out")
        .arg(out);
    if let Some(i) = initial {
        cmd.arg("--initial-state").arg(i);
    }
    cmd.output().unwrap()
}

/// rms and max |e| over the samples with t < 1 s (every `e_*` column of trajectory.csv).
fn first_second_error(dir: &Path) -> (f64, f64) {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let errors: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("e_"))
        .collect();
    assert!(!errors.is_empty(), "no error column in {header:?}");
    let (mut sq, mut n, mut max) = (0.0, 0usize, 0.0f64);
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        if v[0] >= 1.0 {
            break;
        }
        for &i in &errors {
            sq += v[i] * v[i];
            max = max.max(v[i].abs());
            n += 1;
        }
    }
    assert!(n >= 999, "{n} error samples in the first second");
    ((sq / n as f64).sqrt(), max)
}

fn assert_five_times_better(cold: (f64, f64), warm: (f64, f64), how: &str) {
    assert!(
        cold.0 >= 5.0 * warm.0 && cold.1 >= 5.0 * warm.1,
        "{how}: first second rms/max |e| cold {cold:?}, warm {warm:?}: not 5x better"
    );
}

#[test]
fn a_warm_start_cuts_the_first_seconds_error_fivefold_through_simulate_launch_and_serve() {
    let dir = temp_dir("warm-start");
    // The learning run, in process and over two processes: the same learned state, byte for byte.
    ok(&simulate("20", &dir.join("cold"), None));
    let state = dir.join("cold").join("controller_state.bin");
    assert_eq!(
        summary(&dir.join("cold"))["files"]["controller_state.bin"],
        "written"
    );
    ok(&launch("cold", "20", &dir.join("cold-launch"), None));
    let launched_state = dir
        .join("cold-launch")
        .join("controller")
        .join("controller_state.bin");
    assert_eq!(
        std::fs::read(&state).unwrap(),
        std::fs::read(&launched_state).unwrap(),
        "simulate and launch learned different states"
    );
    let cold = first_second_error(&dir.join("cold"));

    ok(&simulate("2", &dir.join("warm"), Some(&state)));
    let warm = first_second_error(&dir.join("warm"));
    assert_five_times_better(cold, warm, "simulate");
    let s = summary(&dir.join("warm"));
    assert_eq!(s["initial_state"], state.display().to_string());

    // Over two processes, from the file the launched controller wrote: the same run bit for bit.
    ok(&launch(
        "warm",
        "2",
        &dir.join("warm-launch"),
        Some(&launched_state),
    ));
    let plant = summary(&dir.join("warm-launch"));
    assert_eq!(plant["trajectory_digest"], s["trajectory_digest"]);
    let controller = summary(&dir.join("warm-launch").join("controller"));
    assert_eq!(
        controller["initial_state"],
        launched_state.display().to_string()
    );
    assert_five_times_better(cold, first_second_error(&dir.join("warm-launch")), "launch");
    // serve and controller-service started on their own: the controller loads the file.
    let id = format!("t-warm-serve-{}", std::process::id());
    let controller = Command::new(binary("controller-service"))
        .arg(scenario_path(SCENARIO))
        .args(["--run-id", &id, "--duration", "2", "--peer-timeout", "5"])
        .arg("--out")
        .arg(dir.join("warm-serve").join("controller"))
        .arg("--initial-state")
        .arg(&state)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let served = Command::new(binary("plant-service"))
        .arg("serve")
        .arg(scenario_path(SCENARIO))
        .args(["--run-id", &id, "--duration", "2", "--peer-timeout", "5"])
        .arg("--out")
        .arg(dir.join("warm-serve"))
        .output()
        .unwrap();
    let controller = controller.wait_with_output().unwrap();
    ok(&served);
    assert!(
        controller.status.success(),
        "controller-service: {controller:?}"
    );
    assert_eq!(
        summary(&dir.join("warm-serve"))["trajectory_digest"],
        s["trajectory_digest"]
    );
    // A cold run of the same length is not warm: the gain is the learned state's.
    ok(&simulate("2", &dir.join("cold-short"), None));
    assert_eq!(first_second_error(&dir.join("cold-short")), cold);
    eprintln!("first second rms/max |e|: cold {cold:?}, warm {warm:?}");
}

/// The file's bytes with a NaN in the first learned number (found by trying each offset
/// until the controller refuses the state as non-finite), the checksum valid.
fn with_nan_inside(good: &[u8]) -> Vec<u8> {
    let mut body = StateFileBody::decode(good).unwrap();
    let s = load_scenario(SCENARIO);
    let data = body.state.data.clone();
    for i in 0..data.len().saturating_sub(8) {
        let mut d = data.clone();
        d[i..i + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        let mut trial = body.state.clone();
        trial.data = d.clone();
        let mut c = build_loop_controller(&s).unwrap();
        if matches!(c.restore_state(&trial), Err(StateError::NonFinite { .. })) {
            body.state.data = d;
            return body.encode().unwrap();
        }
    }
    panic!("no float found in the saved state");
}

fn refused(o: &Output, file: &Path, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&file.display().to_string()),
        "the error does not name {}: {err}",
        file.display()
    );
    for n in needles {
        assert!(err.contains(n), "the error does not say {n:?}: {err}");
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn a_state_of_another_scenario_kind_or_size_or_a_damaged_one_is_refused_naming_what_differs() {
    let dir = temp_dir("warm-start-refused");
    ok(&simulate("1", &dir.join("cold"), None));
    let state = dir.join("cold").join("controller_state.bin");
    let good = std::fs::read(&state).unwrap();
    let simulate_with = |scenario: &Path, file: &Path| {
        Command::new(binary("plant-service"))
            .arg("simulate")
            .arg(scenario)
            .args(["--duration", "0.1"])
            .arg("--out")
            .arg(dir.join("run"))
            .arg("--initial-state")
            .arg(file)
            .output()
            .unwrap()
    };
    let ours = scenario_path(SCENARIO);

    // Another scenario of the same controller kind: the plant's parameters differ.
    refused(
        &simulate_with(&scenario_path("ex6_3_3_cstr_case2"), &state),
        &state,
        &[
            "learned in scenario \"ex6_3_3_cstr_case1\"",
            "plant.b = 7.0 in the file, 8.0 here",
        ],
    );
    // Another controller kind.
    refused(
        &simulate_with(&scenario_path("ex4_3_1_two_layer_nn"), &state),
        &state,
        &["controller.kind = \"nn_unknown_g\" in the file, \"two_layer_nn\" here"],
    );
    // The same scenario with nets of another size.
    let text = std::fs::read_to_string(&ours).unwrap();
    assert!(text.contains("hidden = 6 "));
    let wider = write(
        &dir,
        "ex6_3_3_cstr_case1_wide.toml",
        text.replace("hidden = 6 ", "hidden = 8 ").as_bytes(),
    );
    refused(
        &simulate_with(&wider, &state),
        &state,
        &["controller.hidden = 6 in the file, 8 here"],
    );
    // Damaged files.
    let truncated = write(&dir, "truncated.bin", &good[..good.len() - 5]);
    refused(
        &simulate_with(&ours, &truncated),
        &truncated,
        &["truncated"],
    );
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x04;
    let corrupt = write(&dir, "corrupt.bin", &flipped);
    refused(
        &simulate_with(&ours, &corrupt),
        &corrupt,
        &["corrupt", "checksum"],
    );
    let nan = write(&dir, "nan.bin", &with_nan_inside(&good));
    refused(&simulate_with(&ours, &nan), &nan, &["non-finite"]);
    let body = StateFileBody::decode(&good).unwrap();
    let bare = write(&dir, "bare.bin", &bincode::serialize(&body.state).unwrap());
    refused(
        &simulate_with(&ours, &bare),
        &bare,
        &["bare controller state"],
    );
    let missing = dir.join("missing.bin");
    refused(
        &simulate_with(&ours, &missing),
        &missing,
        &["cannot read it"],
    );
    assert!(
        !dir.join("run").join("summary.json").exists(),
        "a refused run ran"
    );

    // The controller process refuses it before it waits for a plant, launch before it spawns
    // one, and serve (the plant alone) says where the file belongs.
    let id = format!("t-warm-refused-{}", std::process::id());
    let o = Command::new(binary("controller-service"))
        .arg(&ours)
        .args(["--run-id", &id, "--connect-timeout", "30"])
        .arg("--out")
        .arg(dir.join("controller"))
        .arg("--initial-state")
        .arg(&nan)
        .output()
        .unwrap();
    refused(&o, &nan, &["non-finite"]);
    let o = Command::new(binary("plant-service"))
        .arg("launch")
        .arg(scenario_path("ex6_3_3_cstr_case2"))
        .args(["--run-id", &id, "--connect-timeout", "30"])
        .arg("--out")
        .arg(dir.join("launch"))
        .arg("--initial-state")
        .arg(&state)
        .output()
        .unwrap();
    refused(&o, &state, &["plant.b = 7.0 in the file, 8.0 here"]);
    let o = Command::new(binary("plant-service"))
        .arg("serve")
        .arg(&ours)
        .args(["--run-id", &id])
        .arg("--out")
        .arg(dir.join("serve"))
        .arg("--initial-state")
        .arg(&state)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("controller-service"));
}

/// A discrete law (chapters 7–9) leaves an update waiting for r(k+1) after its last sample: a
/// warm start begins a new run, so the saved run's last sample is not paired with the new run's
/// first (which would be a spurious update), and the run's counts start afresh.
#[test]
fn a_warm_start_of_a_discrete_law_does_not_apply_the_saved_runs_pending_update() {
    use controller_service::process::initial_state::InitialState;
    let mut s = load_scenario("ex8_3_1_one_layer_pe");
    s.run.duration = 200.0;
    let mut plant = plant_service::from_scenario::build_plant(&s);
    let mut cold = build_loop_controller(&s).unwrap();
    plant_service::closed_loop::run_in_process(
        plant.as_mut(),
        cold.as_mut(),
        s.run.period,
        s.run.steps(),
        |_| std::ops::ControlFlow::Continue(()),
    );
    let initial = InitialState {
        file: PathBuf::from("in-memory"),
        learned_in: s.name.clone(),
        state: cold.save_state().unwrap(),
    };
    let names = cold.state_names();
    let w_f = names.iter().position(|n| *n == "W_f_norm").unwrap();
    let mut saved = vec![0.0; names.len()];
    cold.state_values(&mut saved);
    let first = |c: &mut dyn controller_service::LoopController| {
        let x0 = plant_service::from_scenario::build_plant(&s)
            .state()
            .to_vec();
        let mut u = [0.0; 12];
        c.control(0.0, &x0, &mut u);
        let mut v = vec![0.0; names.len()];
        c.state_values(&mut v);
        v[w_f]
    };
    let mut warm = build_loop_controller(&s).unwrap();
    initial.apply(warm.as_mut()).unwrap();
    assert_eq!(
        first(warm.as_mut()),
        saved[w_f],
        "an update ran at the first sample"
    );
    // A plain restore (the FMU state: the same run continued) applies the pending update.
    let mut continued = build_loop_controller(&s).unwrap();
    continued.restore_state(&initial.state).unwrap();
    assert_ne!(first(continued.as_mut()), saved[w_f]);
}
