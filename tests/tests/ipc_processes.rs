//! The plant and the controller as real, separate processes over iceoryx2.
//!
//! Every test uses its own run id, so the tests can run in parallel. Timing figures are never
//! asserted beyond generous bounds: the benchmark reports them.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Duration;
use tests::{binary, load_scenario, scenario_path, stderr_of, summary, temp_dir, wait_within};

fn run_id(tag: &str) -> String {
    format!("t-{tag}-{}", std::process::id())
}

/// `plant-service <subcommand> --run-id <run_id> <extra…> <scenario> --out <out>`, output piped.
fn plant(subcommand: &str, run_id: &str, scenario: &str, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(binary("plant-service"));
    c.args([subcommand, "--run-id", run_id])
        .args(extra)
        .arg(scenario_path(scenario))
        .arg("--out")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// `controller-service <scenario> --run-id <run_id> --out <out> <extra…>`, output piped.
fn controller(run_id: &str, scenario: &str, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(binary("controller-service"));
    c.arg(scenario_path(scenario))
        .args(["--run-id", run_id])
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// A plant `serve` writing to `out` and its controller writing to `out/controller`, both on
/// run id `run_id`, started in that order.
fn start_pair(
    run_id: &str,
    scenario: &str,
    out: &Path,
    plant_extra: &[&str],
    controller_extra: &[&str],
) -> (Child, Child) {
    let p = plant("serve", run_id, scenario, out, plant_extra)
        .spawn()
        .unwrap();
    let c = controller(run_id, scenario, &out.join("controller"), controller_extra)
        .spawn()
        .unwrap();
    (p, c)
}

/// How both processes of a run ended.
struct PairEnd {
    plant: ExitStatus,
    controller: ExitStatus,
    plant_stderr: String,
    controller_stderr: String,
}

impl PairEnd {
    fn both_succeeded(&self) -> bool {
        self.plant.success() && self.controller.success()
    }
}

impl std::fmt::Display for PairEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "plant {:?} ({}), controller {:?} ({})",
            self.plant, self.plant_stderr, self.controller, self.controller_stderr
        )
    }
}

/// Waits for the plant `p` and the controller `c` of `what` to exit, each within `limit` (see
/// [`wait_within`]), and collects what they wrote to stderr.
fn finish_pair(mut p: Child, mut c: Child, limit: Duration, what: &str) -> PairEnd {
    let (plant, _) = wait_within(&mut p, limit, &format!("the plant of {what}"));
    let (controller, _) = wait_within(&mut c, limit, &format!("the controller of {what}"));
    PairEnd {
        plant,
        controller,
        plant_stderr: stderr_of(p),
        controller_stderr: stderr_of(c),
    }
}

fn simulate_summary(name: &str) -> plant_service::recorder::Summary {
    plant_service::process::simulate::simulate(&load_scenario(name), None, |_| {}).unwrap()
}

/// The plant families' own summary.json keys (docs/reference/outputs.md): Ex 5.1.1's force/position
/// figures, Table 5.3.1's tip/mode figures, the RLED arm's currents.
const FAMILY_KEYS: [&str; 12] = [
    "position_error_max_late",
    "position_error_rms_late",
    "force_error_max_late",
    "force_error_rms_late",
    "force_unit",
    "max_abs_tip_error",
    "rms_tip_error",
    "max_abs_tip_error_late",
    "rms_tip_error_late",
    "residual_mode_amplitude_late",
    "max_abs_current",
    "max_abs_current_late",
];

/// Checks that trajectory.csv has a header and `rows` complete, parseable rows.
fn assert_valid_csv(dir: &Path, rows: u64) {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let cols = header.split(',').count();
    let mut n = 0;
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), cols, "ragged row {n}: {line}");
        for f in fields {
            f.parse::<f64>()
                .unwrap_or_else(|_| panic!("bad number {f:?} in row {n}"));
        }
        n += 1;
    }
    assert_eq!(n, rows, "rows in {}", dir.display());
}

/// `launch` of scenario `name` over iceoryx2 on its own run id: completes with `steps` steps,
/// both sides' trajectory digests equal `simulate`'s, no rejected command, no sequence gap, and
/// the plant side's family figures ([`FAMILY_KEYS`]) equal `simulate`'s. Returns how many family
/// keys the scenario has.
fn assert_launch_matches_simulate(name: &str, steps: u64) -> usize {
    let out = temp_dir(&format!("lockstep-{name}"));
    let id = run_id(&format!("ls-{name}"));
    let result = plant("launch", &id, name, &out, &["--peer-timeout", "5"])
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let plant_side = summary(&out);
    let ctrl_side = summary(&out.join("controller"));
    let in_process = simulate_summary(name);
    let expected = in_process.trajectory_digest.clone();
    // The family's figures come from the plant side of a transport run too, equal to simulate's.
    let mut family_keys = 0;
    for key in FAMILY_KEYS {
        if let Some(value) = in_process.extra.get(key) {
            assert_eq!(&plant_side[key], value, "{name}: plant side's {key}");
            family_keys += 1;
        }
    }
    assert_eq!(plant_side["transport"], "iceoryx2");
    assert_eq!(plant_side["ended"], "completed");
    assert_eq!(
        plant_side["trajectory_digest"],
        expected.as_str(),
        "{name}: plant side"
    );
    assert_eq!(
        ctrl_side["trajectory_digest"],
        expected.as_str(),
        "{name}: controller side"
    );
    assert_eq!(plant_side["steps"], steps);
    assert_eq!(plant_side["rejected_messages"], 0);
    assert_eq!(ctrl_side["seq_gaps"], 0);
    assert!(out.join("tracking.png").exists());
    std::fs::remove_dir_all(&out).ok();
    family_keys
}

#[test]
fn lockstep_matches_in_process_digest() {
    // Each scenario on its own run id (§4.4's partitioned NN, the §5.2.1 flexible link under
    // its scheduled open-loop torque and under Table 5.3.1 included).
    for name in [
        "ex4_3_1_two_layer_nn",
        "ex3_4_1_adaptive",
        "ex4_4_partitioned_nn",
        "ex5_2_1_flexible_link_open_loop",
        "ex5_3_1_flexible_link_eps026",
    ] {
        let family_keys = assert_launch_matches_simulate(name, 10_000);
        // Table 5.3.1's five tip/mode keys, from the plant process as from simulate.
        let expected = if name.starts_with("ex5_3_1") { 5 } else { 0 };
        assert_eq!(family_keys, expected, "{name}: family keys");
    }
}

/// Chapters 8 and 9 (issue 10, Part B) over iceoryx2 in lockstep, equal to `simulate` bit for
/// bit: Table 8.3.1 (the u_c/u_r switching, the g-net tuned only when I = 1) and the Table 9.3.1
/// identifier, a controller that drives the plant with its exogenous input and identifies it.
#[test]
fn lockstep_discrete_ch8_and_ch9_match_in_process_digest() {
    for name in ["ex8_3_1_one_layer_pe", "ex9_3_1_identifier"] {
        assert_launch_matches_simulate(name, 5_000);
    }
}

/// §5.4: the RLED arm (state 6, input 2: inside the message layout's MAX_DIM = 8) under
/// Table 5.4.1, 50 000 lockstep periods of 0.2 ms, equal to `simulate` bit for bit.
#[test]
fn lockstep_rled_backstepping_matches_in_process_digest() {
    // The currents (max_abs_current, _late) come from the plant process as from simulate.
    assert_eq!(
        assert_launch_matches_simulate("ex5_4_1_rled_backstepping_nn", 50_000),
        2
    );
}

/// Chapter 7: the discrete plant (one map step per period) under Table 7.3.2, whose tuning
/// runs at the start of each `control` (pending update), 5000 lockstep samples equal to
/// `simulate` bit for bit.
#[test]
fn lockstep_discrete_three_layer_matches_in_process_digest() {
    assert_launch_matches_simulate("ex7_3_2_three_layer", 5_000);
}

/// Ex 5.1.1: the constrained arm (state [q1, λ, q̇1], input τ: inside the message layout)
/// under Table 5.1.1, 5000 lockstep periods, equal to `simulate` bit for bit.
#[test]
fn lockstep_force_position_matches_in_process_digest() {
    // The four position/force figures and force_unit, from the plant process as from simulate.
    assert_eq!(
        assert_launch_matches_simulate("ex5_1_1_force_position", 5_000),
        5
    );
}

#[test]
fn either_start_order_works() {
    for plant_first in [true, false] {
        let out = temp_dir(&format!("order-{plant_first}"));
        let id = run_id(&format!("order-{plant_first}"));
        let name = "ex4_3_1_two_layer_nn";
        let start_plant = || {
            plant(
                "serve",
                &id,
                name,
                &out,
                &["--duration", "2", "--peer-timeout", "5"],
            )
            .spawn()
            .unwrap()
        };
        let start_ctrl = || {
            controller(&id, name, &out.join("controller"), &["--peer-timeout", "5"])
                .spawn()
                .unwrap()
        };
        let (p, c) = if plant_first {
            let p = start_plant();
            std::thread::sleep(Duration::from_millis(300));
            (p, start_ctrl())
        } else {
            let c = start_ctrl();
            std::thread::sleep(Duration::from_millis(300));
            (start_plant(), c)
        };
        let what = format!("the run with the plant first: {plant_first}");
        let end = finish_pair(p, c, Duration::from_secs(60), &what);
        assert!(end.both_succeeded(), "{what}: {end}");
        let s = summary(&out);
        assert_eq!(s["ended"], "completed");
        assert_eq!(s["steps"], 2000);
        assert_eq!(
            summary(&out.join("controller"))["trajectory_digest"],
            s["trajectory_digest"]
        );
        std::fs::remove_dir_all(&out).ok();
    }
}

/// Starts a long run, kills one side with SIGKILL mid-run, and checks the survivor.
fn kill_one_side(kill_plant: bool) {
    let out = temp_dir(&format!("kill-{kill_plant}"));
    let id = run_id(&format!("kill-{kill_plant}"));
    let name = "ex4_3_1_two_layer_nn";
    // A generous silence timeout: a loaded CI machine must not end the run before the kill;
    // a killed peer is detected as a dead node within milliseconds anyway.
    let (mut p, mut c) = start_pair(
        &id,
        name,
        &out,
        &["--duration", "3600", "--peer-timeout", "5"],
        &["--peer-timeout", "5"],
    );
    let ctrl_out = out.join("controller");
    // Let it run until both sides have done real work.
    // (not a fixed sleep: a slow start on a loaded machine would turn this into a connect-timeout test)
    tests::wait_until_recording(&out, 4 << 16, &mut p);
    let (victim, survivor, survivor_out) = if kill_plant {
        (&mut p, c, ctrl_out.clone())
    } else {
        (&mut c, p, out.clone())
    };
    victim.kill().unwrap(); // SIGKILL
    victim.wait().unwrap();
    let mut survivor = survivor;
    let (status, took) = wait_within(&mut survivor, Duration::from_secs(5), "survivor");
    let err = stderr_of(survivor);
    assert!(!status.success(), "survivor must exit non-zero");
    assert!(
        took < Duration::from_secs(1),
        "survivor noticed after {took:?}"
    );
    let who = if kill_plant { "plant" } else { "controller" };
    assert!(
        err.contains(&format!("the {who} process died")),
        "survivor must name the cause: {err}"
    );
    let s = summary(&survivor_out);
    let ended = s["ended"].as_str().unwrap();
    assert!(
        ended.contains(&format!("the {who} process died")),
        "{ended}"
    );
    let samples = s["samples"].as_u64().unwrap();
    assert!(samples > 1000, "only {samples} samples before the kill");
    assert_valid_csv(&survivor_out, samples);

    // A restart with the same run id right after the crash works without manual cleanup.
    let out2 = temp_dir(&format!("restart-{kill_plant}"));
    let (p, c) = start_pair(
        &id,
        name,
        &out2,
        &["--duration", "1", "--peer-timeout", "5"],
        &["--peer-timeout", "5"],
    );
    let end = finish_pair(p, c, Duration::from_secs(60), "the restart");
    assert!(end.both_succeeded(), "restart: {end}");
    assert_eq!(summary(&out2)["ended"], "completed");
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_dir_all(&out2).ok();
}

#[test]
fn killed_controller_is_noticed_and_restart_completes() {
    kill_one_side(false);
}

#[test]
fn killed_plant_is_noticed_and_restart_completes() {
    kill_one_side(true);
}

#[test]
fn silent_controller_is_noticed_within_the_peer_timeout() {
    let id = run_id("stop");
    let out = temp_dir("stop");
    let name = "ex4_3_1_two_layer_nn";
    let (mut p, mut c) = start_pair(
        &id,
        name,
        &out,
        &["--duration", "3600", "--peer-timeout", "0.1"],
        &["--peer-timeout", "5"],
    );
    // (not a fixed sleep: a slow start on a loaded machine would turn this into a connect-timeout test)
    tests::wait_until_recording(&out, 4 << 16, &mut p);
    // SAFETY: stops our own child process (it stays alive but silent).
    unsafe { libc::kill(c.id() as i32, libc::SIGSTOP) };
    let (status, took) = wait_within(&mut p, Duration::from_secs(5), "plant");
    unsafe { libc::kill(c.id() as i32, libc::SIGCONT) };
    let err = stderr_of(p);
    assert_eq!(status.code(), Some(1));
    assert!(took < Duration::from_secs(1), "noticed after {took:?}");
    assert!(err.contains("the controller stopped answering"), "{err}");
    let s = summary(&out);
    assert!(s["ended"].as_str().unwrap().contains("stopped answering"));
    assert_valid_csv(&out, s["samples"].as_u64().unwrap());
    // The controller learns the run is over from the plant's final message.
    let (cs, _) = wait_within(&mut c, Duration::from_secs(10), "controller");
    assert!(!cs.success());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn two_runs_side_by_side_do_not_cross_talk() {
    let a_out = temp_dir("side-a");
    let b_out = temp_dir("side-b");
    let a_id = run_id("side-a");
    let b_id = run_id("side-b");
    let mut a = plant(
        "launch",
        &a_id,
        "ex4_3_1_two_layer_nn",
        &a_out,
        &["--duration", "3", "--peer-timeout", "5"],
    )
    .spawn()
    .unwrap();
    let mut b = plant(
        "launch",
        &b_id,
        "ex3_4_1_adaptive",
        &b_out,
        &["--duration", "3", "--peer-timeout", "5"],
    )
    .spawn()
    .unwrap();
    let (sa, _) = wait_within(&mut a, Duration::from_secs(60), "run a");
    let (sb, _) = wait_within(&mut b, Duration::from_secs(60), "run b");
    assert!(sa.success() && sb.success());
    let mut nn = load_scenario("ex4_3_1_two_layer_nn");
    nn.run.duration = 3.0;
    let mut ad = load_scenario("ex3_4_1_adaptive");
    ad.run.duration = 3.0;
    let d = |s: &shared_types::Scenario| {
        plant_service::process::simulate::simulate(s, None, |_| {})
            .unwrap()
            .trajectory_digest
    };
    assert_eq!(summary(&a_out)["trajectory_digest"], d(&nn).as_str());
    assert_eq!(summary(&b_out)["trajectory_digest"], d(&ad).as_str());
    std::fs::remove_dir_all(&a_out).ok();
    std::fs::remove_dir_all(&b_out).ok();
}

#[test]
fn other_schema_version_is_refused_with_a_clear_error() {
    let id = run_id("schema");
    let out = temp_dir("schema");
    let mut peer = Command::new(binary("ipc-test-peer"))
        .args(["schema-v0", &id, "10"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the v0 service exists.
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(peer.stdout.take().unwrap()),
        &mut line,
    )
    .unwrap();
    assert_eq!(line.trim(), "ready");
    let result = plant(
        "serve",
        &id,
        "ex4_3_1_two_layer_nn",
        &out,
        &["--connect-timeout", "2"],
    )
    .output()
    .unwrap();
    let _ = peer.kill();
    let _ = peer.wait();
    assert_eq!(result.status.code(), Some(2));
    let err = String::from_utf8_lossy(&result.stderr);
    assert!(err.contains("schema version mismatch"), "{err}");
    assert!(
        err.contains("nncontrol.StateMsg.v3") && err.contains("nncontrol.StateMsg.v0"),
        "{err}"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn non_finite_torques_are_rejected_and_counted() {
    let id = run_id("nan");
    let out = temp_dir("nan");
    let mut p = plant(
        "serve",
        &id,
        "ex4_no_nn",
        &out,
        &["--duration", "1", "--peer-timeout", "5"],
    )
    .spawn()
    .unwrap();
    let mut peer = Command::new(binary("ipc-test-peer"))
        .args(["nan-controller", &id])
        .spawn()
        .unwrap();
    let (status, _) = wait_within(&mut p, Duration::from_secs(60), "plant");
    wait_within(&mut peer, Duration::from_secs(10), "nan controller");
    assert!(status.success());
    let s = summary(&out);
    // States 5, 15, …, 995 got a NaN torque: 100 of the 1001.
    assert_eq!(s["rejected_messages"], 100);
    assert_eq!(s["ended"], "completed");
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(
        !text.contains("NaN") && !text.contains("nan"),
        "a NaN torque reached the trajectory"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn sigint_ends_both_sides_cleanly_with_outputs() {
    let id = run_id("sigint");
    let out = temp_dir("sigint");
    let (mut p, c) = start_pair(
        &id,
        "ex4_3_1_two_layer_nn",
        &out,
        &["--duration", "3600", "--peer-timeout", "5"],
        &["--peer-timeout", "5"],
    );
    let ctrl_out = out.join("controller");
    // (not a fixed sleep: a slow start on a loaded machine would turn this into a connect-timeout test)
    tests::wait_until_recording(&out, 4 << 16, &mut p);
    // SAFETY: sends SIGINT to our own child process.
    unsafe { libc::kill(p.id() as i32, libc::SIGINT) };
    let end = finish_pair(p, c, Duration::from_secs(5), "the interrupted run");
    assert_eq!(end.plant.code(), Some(130), "{end}");
    assert!(!end.controller.success(), "{end}");
    let s = summary(&out);
    assert_eq!(s["ended"], "interrupted (SIGINT/SIGTERM)");
    assert_valid_csv(&out, s["samples"].as_u64().unwrap());
    let cs = summary(&ctrl_out);
    assert!(
        cs["ended"].as_str().unwrap().contains("interrupted"),
        "{}",
        cs["ended"]
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn realtime_run_completes_and_reports_latency() {
    let id = run_id("rt");
    let out = temp_dir("rt");
    let result = plant(
        "launch",
        &id,
        "ex4_3_1_two_layer_nn",
        &out,
        &[
            "--mode",
            "realtime",
            "--wait",
            "event",
            "--duration",
            "2",
            "--peer-timeout",
            "2",
        ],
    )
    .output()
    .unwrap();
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    // (its MCAP log, read by the standard reader: tests/python/test_mcap_logs.py)
    let s = summary(&out);
    assert_eq!(s["ended"], "completed");
    assert_eq!(s["mode"], "realtime");
    assert_eq!(s["samples"], 2001);
    let rtt = &s["latency"]["rtt_ns"];
    let warmup = s["latency"]["warmup_steps"].as_u64().unwrap();
    let missed = s["missed_deadlines"].as_u64().unwrap();
    // Every step after the warm-up either measured a round trip or counted a miss.
    let measured = 2001 - warmup;
    let count = rtt["count"].as_u64().unwrap();
    assert_eq!(
        count + missed,
        measured,
        "{count} round trips + {missed} misses"
    );
    let p = |k: &str| rtt[k].as_u64().unwrap();
    assert!(p("p50") > 0 && p("p50") <= p("p99") && p("p99") <= p("p999") && p("p999") <= p("max"));
    // Generous: the figures themselves come from the benchmark, and a loaded shared machine
    // legitimately misses deadlines; a broken loop would measure no round trip at all.
    assert!(count > 0, "no round trip measured ({missed} misses)");
    assert!(p("p50") < 500_000, "p50 {} ns", p("p50"));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_run_id_and_missing_peer_are_reported() {
    let out = temp_dir("badid");
    let r = plant("serve", "has space", "ex4_no_nn", &out, &[])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("invalid run id"));
    let id = run_id("lonely");
    let r = plant(
        "serve",
        &id,
        "ex4_no_nn",
        &out,
        &["--connect-timeout", "0.3"],
    )
    .output()
    .unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no controller connected"));
    std::fs::remove_dir_all(&out).ok();
}

/// Kills one side (alternating) with SIGKILL at a pseudo-random instant of its first 60 ms —
/// while it creates its node and services — then starts both with the same run id: the run
/// must complete every time (no run id left poisoned by a half-created service).
fn startup_kills_never_poison(tries: u32) {
    let name = "ex4_no_nn";
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15 ^ u64::from(std::process::id());
    for i in 0..tries {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let at = Duration::from_micros(seed % 60_000);
        let id = run_id(&format!("startup-{i}"));
        let out = temp_dir(&format!("startup-{i}"));
        let kill_plant = i % 2 == 0;
        let mut victim = if kill_plant {
            plant("serve", &id, name, &out, &[]).spawn().unwrap()
        } else {
            controller(&id, name, &out.join("controller"), &[])
                .spawn()
                .unwrap()
        };
        std::thread::sleep(at);
        victim.kill().unwrap(); // SIGKILL
        victim.wait().unwrap();
        let (p, c) = start_pair(
            &id,
            name,
            &out,
            &["--duration", "0.2", "--connect-timeout", "20"],
            &["--connect-timeout", "20"],
        );
        let end = finish_pair(
            p,
            c,
            Duration::from_secs(60),
            "a start after a start-up kill",
        );
        let who = if kill_plant { "plant" } else { "controller" };
        assert!(
            end.both_succeeded(),
            "run id {id} poisoned by a kill of the {who} after {at:?}: {end}"
        );
        assert_eq!(summary(&out)["ended"], "completed");
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn startup_kills_never_poison_the_run_id() {
    startup_kills_never_poison(12);
}

/// The long count of the issue (≥ 50 tries); about a minute: `cargo test --release -p tests
/// --test ipc_processes -- --ignored startup_kills`.
#[test]
#[ignore]
fn startup_kills_never_poison_the_run_id_60_tries() {
    startup_kills_never_poison(60);
}

#[test]
fn both_sides_frozen_for_300ms_complete_with_the_same_digest() {
    let name = "ex4_3_1_two_layer_nn";
    let duration = 100.0;
    let mut s = load_scenario(name);
    s.run.duration = duration;
    let expected = plant_service::process::simulate::simulate(&s, None, |_| {})
        .unwrap()
        .trajectory_digest;
    // 30 runs on two threads: each thread's 300 ms freezes overlap the other's runs.
    std::thread::scope(|scope| {
        for half in 0..2 {
            let expected = &expected;
            scope.spawn(move || {
                (half * 15..half * 15 + 15).for_each(|i| frozen_run(i, name, expected))
            });
        }
    });
}

/// One run of [`both_sides_frozen_for_300ms_complete_with_the_same_digest`].
fn frozen_run(i: usize, name: &str, expected: &str) {
    let id = run_id(&format!("freeze-{i}"));
    let out = temp_dir(&format!("freeze-{i}"));
    // The default peer timeout (0.1 s): a stall of both must not count as silence.
    let (mut p, c) = start_pair(&id, name, &out, &["--duration", "100"], &[]);
    tests::wait_until_recording(&out, 64 * 1024, &mut p);
    // SAFETY: stops and continues our own child processes.
    unsafe {
        libc::kill(p.id() as i32, libc::SIGSTOP);
        libc::kill(c.id() as i32, libc::SIGSTOP);
    }
    std::thread::sleep(Duration::from_millis(300));
    unsafe {
        libc::kill(p.id() as i32, libc::SIGCONT);
        libc::kill(c.id() as i32, libc::SIGCONT);
    }
    let end = finish_pair(p, c, Duration::from_secs(120), "a frozen run");
    let s = summary(&out);
    assert!(end.both_succeeded(), "run {i}: {end}: {}", s["ended"]);
    assert_eq!(s["ended"], "completed", "run {i}");
    assert_eq!(s["trajectory_digest"], expected, "run {i}");
    assert_eq!(
        summary(&out.join("controller"))["trajectory_digest"],
        expected,
        "run {i}: controller side"
    );
    std::fs::remove_dir_all(&out).ok();
}

/// A pair on `run_id` with an hour to run and 5 s peer timeouts, returned once it records.
fn start_hour_long_pair(run_id: &str, scenario: &str, out: &Path) -> (Child, Child) {
    let (mut p, c) = start_pair(
        run_id,
        scenario,
        out,
        &["--duration", "3600", "--peer-timeout", "5"],
        &["--peer-timeout", "5"],
    );
    tests::wait_until_recording(out, 64 * 1024, &mut p);
    (p, c)
}

#[test]
fn second_controller_on_a_run_id_is_refused() {
    let id = run_id("second-ctrl");
    let out = temp_dir("second-ctrl");
    let name = "ex4_3_1_two_layer_nn";
    let (p, c) = start_hour_long_pair(&id, name, &out);
    let second = controller(&id, name, &out.join("second"), &["--connect-timeout", "2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("run id {id} already has a controller")),
        "{err}"
    );
    assert!(
        err.contains(&format!("controller process {}", c.id())),
        "{err}"
    );
    // The first pair is unaffected and ends cleanly.
    // SAFETY: sends SIGINT to our own child process.
    unsafe { libc::kill(p.id() as i32, libc::SIGINT) };
    let end = finish_pair(p, c, Duration::from_secs(10), "the first pair");
    assert_eq!(end.plant.code(), Some(130), "{end}");
    assert_eq!(summary(&out)["stale_messages"], 0);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn second_plant_on_a_run_id_is_refused() {
    let id = run_id("second-plant");
    let out = temp_dir("second-plant");
    let name = "ex4_no_nn";
    let mut first = plant("serve", &id, name, &out, &["--connect-timeout", "30"])
        .spawn()
        .unwrap();
    // The second plant starts only once the first holds the run id: it logs its wait for the
    // controller after its ports exist (started earlier, the second would simply be first).
    tests::wait_for_stderr_line(
        &mut first,
        "waiting for the controller",
        Duration::from_secs(30),
        "the first plant never waited for its controller",
    );
    let second = plant(
        "serve",
        &id,
        name,
        &out.join("second"),
        &["--connect-timeout", "0.5"],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("run id {id} already has a plant")),
        "{err}"
    );
    assert!(
        err.contains(&format!("plant process {}", first.id())),
        "{err}"
    );
    unsafe { libc::kill(first.id() as i32, libc::SIGINT) };
    let (s, _) = wait_within(&mut first, Duration::from_secs(10), "first plant");
    assert_eq!(s.code(), Some(130));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn list_shows_a_running_pair_with_both_pids_and_its_scenario() {
    let id = run_id("list");
    let out = temp_dir("list");
    let name = "ex4_3_1_two_layer_nn";
    let (p, c) = start_hour_long_pair(&id, name, &out);
    let listed = Command::new(binary("plant-service"))
        .arg("list")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&listed.stdout).into_owned();
    assert!(listed.status.success(), "{text}");
    let line = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some(id.as_str()))
        .unwrap_or_else(|| panic!("run id {id} not listed:\n{text}"));
    let cols: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(
        cols,
        [
            id.as_str(),
            name,
            "lockstep",
            &p.id().to_string(),
            &c.id().to_string()
        ],
        "{text}"
    );
    // SAFETY: sends SIGINT to our own child process.
    unsafe { libc::kill(p.id() as i32, libc::SIGINT) };
    let end = finish_pair(p, c, Duration::from_secs(10), "the listed pair");
    assert_eq!(end.plant.code(), Some(130), "{end}");
    // Gone once both have exited.
    let after = Command::new(binary("plant-service"))
        .arg("list")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&after.stdout);
    assert!(
        !text.lines().any(|l| l.starts_with(&format!("{id} "))),
        "{text}"
    );
    std::fs::remove_dir_all(&out).ok();
}
