//! The plant and the controller as real processes over zenoh (issue 12): lockstep equal to
//! `simulate` on loopback, peer loss by liveliness, one controller per run id, mutual TLS.
//!
//! Every test has its own run id and its own TCP ports, so the tests run in parallel.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tests::{binary, load_scenario, scenario_path, stderr_of, summary, temp_dir, wait_within};

fn run_id(tag: &str) -> String {
    format!("z-{tag}-{}", std::process::id())
}

/// A loopback port free right now (the OS picks it; the test binds it again at once).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `plant-service <subcommand> <scenario> --transport zenoh --run-id <id> --out <out> <extra…>`.
fn plant(subcommand: &str, id: &str, scenario: &str, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(binary("plant-service"));
    c.args([subcommand, "--transport", "zenoh", "--run-id", id])
        .args(extra)
        .arg(scenario_path(scenario))
        .arg("--out")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// `controller-service <scenario> --transport zenoh --run-id <id> --out <out> <extra…>`.
fn controller(id: &str, scenario: &str, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(binary("controller-service"));
    c.arg(scenario_path(scenario))
        .args(["--transport", "zenoh", "--run-id", id])
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// `launch` of scenario `name` over zenoh on loopback TCP: both sides' digests equal
/// `simulate`'s, `steps` steps, nothing rejected, no sequence gap.
fn assert_launch_over_zenoh_matches_simulate(name: &str, steps: u64) {
    let out = temp_dir(&format!("zenoh-lockstep-{name}"));
    let id = run_id(&format!("ls-{name}"));
    let listen = format!("tcp/127.0.0.1:{}", free_port());
    let result = plant(
        "launch",
        &id,
        name,
        &out,
        &["--listen", &listen, "--peer-timeout", "5"],
    )
    .output()
    .unwrap();
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let expected = plant_service::process::simulate::simulate(&load_scenario(name), None, |_| {})
        .unwrap()
        .trajectory_digest;
    let plant_side = summary(&out);
    let ctrl_side = summary(&out.join("controller"));
    assert_eq!(plant_side["transport"], "zenoh");
    assert_eq!(plant_side["ended"], "completed");
    assert_eq!(
        plant_side["trajectory_digest"],
        expected.as_str(),
        "{name}: plant"
    );
    assert_eq!(
        ctrl_side["trajectory_digest"],
        expected.as_str(),
        "{name}: controller"
    );
    assert_eq!(plant_side["steps"], steps);
    assert_eq!(plant_side["rejected_messages"], 0);
    assert_eq!(ctrl_side["seq_gaps"], 0);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn lockstep_over_zenoh_matches_simulate_ex4_3_1() {
    assert_launch_over_zenoh_matches_simulate("ex4_3_1_two_layer_nn", 10_000);
}

#[test]
fn lockstep_over_zenoh_matches_simulate_ex6_3_1() {
    assert_launch_over_zenoh_matches_simulate("ex6_3_1_van_der_pol", 20_000);
}

/// A plant `serve` listening on `endpoint` and its controller connecting to it.
fn start_pair(
    id: &str,
    name: &str,
    out: &Path,
    endpoint: &str,
    plant_extra: &[&str],
    ctrl_extra: &[&str],
) -> (Child, Child) {
    let p = plant(
        "serve",
        id,
        name,
        out,
        &[&["--listen", endpoint], plant_extra].concat(),
    )
    .spawn()
    .unwrap();
    let c = controller(
        id,
        name,
        &out.join("controller"),
        &[&["--connect", endpoint], ctrl_extra].concat(),
    )
    .spawn()
    .unwrap();
    (p, c)
}

fn kill_one_side(kill_plant: bool) {
    let tag = if kill_plant {
        "kill-plant"
    } else {
        "kill-ctrl"
    };
    let out = temp_dir(&format!("zenoh-{tag}"));
    let id = run_id(tag);
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let name = "ex4_3_1_two_layer_nn";
    let (mut p, mut c) = start_pair(
        &id,
        name,
        &out,
        &ep,
        &["--duration", "3600", "--peer-timeout", "5"],
        &["--peer-timeout", "5"],
    );
    tests::wait_until_recording(&out, 1 << 16, &mut p);
    let (victim, mut survivor, survivor_out) = if kill_plant {
        (&mut p, c, out.join("controller"))
    } else {
        (&mut c, p, out.clone())
    };
    victim.kill().unwrap(); // SIGKILL: the kernel closes its TCP connection
    victim.wait().unwrap();
    let (status, took) = wait_within(&mut survivor, Duration::from_secs(10), "survivor");
    let err = stderr_of(survivor);
    assert!(!status.success(), "survivor must exit non-zero: {err}");
    // Well under the 5 s silence timeout: the liveliness token went with the connection.
    assert!(
        took < Duration::from_secs(2),
        "survivor noticed after {took:?}"
    );
    let who = if kill_plant { "plant" } else { "controller" };
    assert!(
        err.contains(&format!("the {who} process died")) && err.contains("zenoh liveliness"),
        "survivor must name the cause: {err}"
    );
    let s = summary(&survivor_out);
    assert!(
        s["ended"].as_str().unwrap().contains("died"),
        "{}",
        s["ended"]
    );
    assert!(s["samples"].as_u64().unwrap() > 100);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn killed_controller_is_noticed_over_zenoh() {
    kill_one_side(false);
}

#[test]
fn killed_plant_is_noticed_over_zenoh() {
    kill_one_side(true);
}

#[test]
fn second_controller_on_a_run_id_is_refused_over_zenoh() {
    let id = run_id("second");
    let out = temp_dir("zenoh-second");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let name = "ex4_3_1_two_layer_nn";
    let (mut p, c) = start_pair(
        &id,
        name,
        &out,
        &ep,
        &["--duration", "3600", "--peer-timeout", "5"],
        &["--peer-timeout", "5"],
    );
    tests::wait_until_recording(&out, 1 << 16, &mut p);
    let second = controller(
        &id,
        name,
        &out.join("second"),
        &["--connect", &ep, "--connect-timeout", "5"],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("run id {id} already has a controller")),
        "{err}"
    );
    assert!(err.contains(&format!("controller-{}-", c.id())), "{err}");
    // The first pair is unaffected and ends cleanly on SIGINT.
    // SAFETY: sends SIGINT to our own child process.
    unsafe { libc::kill(p.id() as i32, libc::SIGINT) };
    let (status, _) = wait_within(&mut p, Duration::from_secs(10), "first plant");
    assert_eq!(status.code(), Some(130), "{}", stderr_of(p));
    let mut c = c;
    wait_within(&mut c, Duration::from_secs(10), "first controller");
    assert_eq!(summary(&out)["seq_gaps"], 0);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn second_plant_on_a_run_id_is_refused_over_zenoh() {
    let id = run_id("second-plant");
    let out = temp_dir("zenoh-second-plant");
    let name = "ex4_no_nn";
    // Both on the run id's default endpoint. The second starts once the first holds its port:
    // the first logs its wait for the controller after the session (and its listener) is up.
    let mut first = plant("serve", &id, name, &out, &["--connect-timeout", "20"])
        .spawn()
        .unwrap();
    tests::wait_for_stderr_line(
        &mut first,
        "waiting for the controller",
        Duration::from_secs(20),
        "the first plant never waited for its controller",
    );
    let r = plant(
        "serve",
        &id,
        name,
        &out.join("second"),
        &["--connect-timeout", "0.5"],
    )
    .output()
    .unwrap();
    let second = (r.status, String::from_utf8_lossy(&r.stderr).into_owned());
    let (status, err) = second;
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("run id {id} already has a plant")),
        "{err}"
    );
    assert!(err.contains("its port is in use"), "{err}");
    // SAFETY: sends SIGINT to our own child process.
    unsafe { libc::kill(first.id() as i32, libc::SIGINT) };
    let (s, _) = wait_within(&mut first, Duration::from_secs(10), "first plant");
    assert_eq!(s.code(), Some(130));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn plaintext_to_a_non_loopback_endpoint_needs_insecure() {
    let out = temp_dir("zenoh-plaintext");
    let r = plant(
        "serve",
        &run_id("plain"),
        "ex4_no_nn",
        &out,
        &["--listen", "tcp/0.0.0.0:1", "--connect-timeout", "1"],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("plaintext tcp/ is only allowed on loopback"),
        "{err}"
    );
    assert!(err.contains("--insecure"), "{err}");
    let r = plant(
        "serve",
        &run_id("tls-no-dir"),
        "ex4_no_nn",
        &out,
        &["--listen", "tls/127.0.0.1:1", "--connect-timeout", "1"],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("--tls-dir"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}

/// `plant-service certs --out <dir>`.
fn make_certs(dir: &Path) {
    let r = Command::new(binary("plant-service"))
        .args(["certs", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn mutual_tls_run_completes_and_a_wrong_certificate_is_refused() {
    let out = temp_dir("zenoh-tls");
    let (good, other) = (out.join("certs"), out.join("other-ca"));
    make_certs(&good);
    make_certs(&other);
    let name = "ex4_3_1_two_layer_nn";
    let id = run_id("tls");
    let ep = format!("tls/localhost:{}", free_port());
    let tls = good.display().to_string();
    let (p, c) = start_pair(
        &id,
        name,
        &out.join("ok"),
        &ep,
        &["--tls-dir", &tls, "--duration", "1"],
        &["--tls-dir", &tls],
    );
    let (mut p, mut c) = (p, c);
    let (ps, _) = wait_within(&mut p, Duration::from_secs(30), "TLS plant");
    let (cs, _) = wait_within(&mut c, Duration::from_secs(30), "TLS controller");
    assert!(
        ps.success() && cs.success(),
        "{} / {}",
        stderr_of(p),
        stderr_of(c)
    );
    assert_eq!(summary(&out.join("ok"))["ended"], "completed");

    // A controller whose certificate another CA signed: the TLS handshake fails on both sides,
    // the plant never sees a controller, and both name the certificate problem.
    let id = run_id("tls-wrong");
    let ep = format!("tls/localhost:{}", free_port());
    let wrong = other.display().to_string();
    let (mut p, mut c) = start_pair(
        &id,
        name,
        &out.join("wrong"),
        &ep,
        &["--tls-dir", &tls, "--connect-timeout", "2"],
        &["--tls-dir", &wrong, "--connect-timeout", "2"],
    );
    let (ps, _) = wait_within(&mut p, Duration::from_secs(20), "plant");
    let (cs, _) = wait_within(&mut c, Duration::from_secs(20), "controller");
    let (perr, cerr) = (stderr_of(p), stderr_of(c));
    // Exit 2 (bad input) with zenoh's reason, not a bare connect timeout.
    assert_eq!(cs.code(), Some(2), "{cerr}");
    assert!(
        cerr.contains("TLS refused: ") && cerr.contains("invalid peer certificate"),
        "the controller must name the certificate problem: {cerr}"
    );
    assert_eq!(ps.code(), Some(2), "{perr}");
    assert!(perr.contains("TLS refused: "), "{perr}");
    assert!(!perr.contains("open file limit"), "{perr}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_peer_without_credentials_cannot_connect_or_publish_a_command() {
    use zenoh::Wait;
    let out = temp_dir("zenoh-nocred");
    let certs = out.join("certs");
    make_certs(&certs);
    let id = run_id("nocred");
    let port = free_port();
    let mut p = plant(
        "serve",
        &id,
        "ex4_3_1_two_layer_nn",
        &out.join("plant"),
        &[
            "--listen",
            &format!("tls/localhost:{port}"),
            "--tls-dir",
            &certs.display().to_string(),
            "--connect-timeout",
            "3",
        ],
    )
    .spawn()
    .unwrap();
    // Two intruders: plaintext TCP to the TLS port, and TLS trusting the CA but without a
    // client certificate. Each declares a controller token and publishes a command.
    let sessions: Vec<zenoh::Session> = [
        format!(r#"{{ mode: "peer", scouting: {{ multicast: {{ enabled: false }} }}, listen: {{ endpoints: [] }}, connect: {{ endpoints: ["tcp/127.0.0.1:{port}"], timeout_ms: -1, exit_on_failure: false }} }}"#),
        format!(r#"{{ mode: "peer", scouting: {{ multicast: {{ enabled: false }} }}, listen: {{ endpoints: [] }}, connect: {{ endpoints: ["tls/localhost:{port}"], timeout_ms: -1, exit_on_failure: false }}, transport: {{ link: {{ tls: {{ root_ca_certificate: "{}" }} }} }} }}"#, certs.join("ca.pem").display()),
    ]
    .iter()
    .map(|c| zenoh::open(zenoh::Config::from_json5(c).unwrap()).wait().unwrap())
    .collect();
    let command = bytemuck::bytes_of(&shared_io::messages::CommandMsg::default()).to_vec();
    let started = Instant::now();
    let mut tokens = Vec::new();
    for (i, s) in sessions.iter().enumerate() {
        tokens.push(
            s.liveliness()
                .declare_token(format!("nncontrol/{id}/alive/controller/intruder-{i}"))
                .wait()
                .unwrap(),
        );
    }
    while started.elapsed() < Duration::from_secs(2) {
        for s in &sessions {
            s.put(format!("nncontrol/{id}/command"), command.clone())
                .attachment("nncontrol.CommandMsg.v3")
                .wait()
                .unwrap();
            assert_eq!(
                s.info().peers_zid().wait().count(),
                0,
                "a peer without credentials got a session with the plant"
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let (status, _) = wait_within(&mut p, Duration::from_secs(20), "plant");
    let err = stderr_of(p);
    // Never connected: it ends on its connect timeout, naming the refused TLS handshakes.
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("TLS refused: "), "{err}");
    assert!(!err.contains("controller connected"), "{err}");
    drop(tokens);
    for s in sessions {
        s.close().wait().ok();
    }
    std::fs::remove_dir_all(&out).ok();
}

/// Two network namespaces joined by a veth pair (10.<a>.<b>.1 ↔ 10.<a>.<b>.2), removed on drop
/// even when the test fails. `None` (with the reason) where namespaces cannot be made (not
/// root, no `ip`, a container without CAP_SYS_ADMIN).
struct NetnsPair {
    names: [String; 2],
    veth: [String; 2],
    addrs: [String; 2],
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl NetnsPair {
    fn new(tag: u8) -> Result<Self, String> {
        let pid = std::process::id();
        let names = [format!("nnz{pid}{tag}a"), format!("nnz{pid}{tag}b")];
        let veth = [
            format!("vz{}{tag}a", pid % 100_000),
            format!("vz{}{tag}b", pid % 100_000),
        ];
        let subnet = format!(
            "10.{}.{}",
            100 + (pid % 100),
            tag as u32 * 10 + (pid / 100) % 10
        );
        let addrs = [format!("{subnet}.1"), format!("{subnet}.2")];
        let pair = NetnsPair { names, veth, addrs };
        ip(&["netns", "add", &pair.names[0]])?;
        ip(&["netns", "add", &pair.names[1]])?;
        ip(&[
            "link",
            "add",
            &pair.veth[0],
            "type",
            "veth",
            "peer",
            "name",
            &pair.veth[1],
        ])?;
        for ((ns, dev), addr) in pair.names.iter().zip(&pair.veth).zip(&pair.addrs) {
            ip(&["link", "set", dev, "netns", ns])?;
            ip(&["-n", ns, "addr", "add", &format!("{addr}/24"), "dev", dev])?;
            ip(&["-n", ns, "link", "set", dev, "up"])?;
            ip(&["-n", ns, "link", "set", "lo", "up"])?;
        }
        Ok(pair)
    }

    /// `cmd` run inside namespace `i` (`ip netns exec` execs it: the child is the process).
    fn exec(&self, i: usize, cmd: &Command) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.names[i]])
            .arg(cmd.get_program())
            .args(cmd.get_args())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        c
    }
}

impl Drop for NetnsPair {
    fn drop(&mut self) {
        // Deleting a namespace deletes the veth end inside it (and so the pair).
        for ns in &self.names {
            let _ = ip(&["netns", "del", ns]);
        }
    }
}

/// The pair, or a printed reason to skip.
fn netns_or_skip(tag: u8, test: &str) -> Option<NetnsPair> {
    match NetnsPair::new(tag) {
        Ok(p) => Some(p),
        Err(e) => {
            println!("SKIPPED {test}: network namespaces unavailable here ({e})");
            None
        }
    }
}

/// Plant in namespace 0 listening on tls/<addr0>:7447, controller in namespace 1 connecting.
fn netns_pair_run(
    pair: &NetnsPair,
    id: &str,
    out: &Path,
    plant_extra: &[&str],
    ctrl_extra: &[&str],
) -> (Child, Child) {
    let certs = out.join("certs");
    let r = Command::new(binary("plant-service"))
        .args(["certs", "--out"])
        .arg(&certs)
        .args(["--host", &pair.addrs[0], "--host", &pair.addrs[1]])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let name = "ex4_3_1_two_layer_nn";
    let tls = certs.display().to_string();
    let ep = format!("tls/{}:7447", pair.addrs[0]);
    let p = pair
        .exec(
            0,
            &plant(
                "serve",
                id,
                name,
                out,
                &[&["--listen", &ep, "--tls-dir", &tls], plant_extra].concat(),
            ),
        )
        .spawn()
        .unwrap();
    let c = pair
        .exec(
            1,
            &controller(
                id,
                name,
                &out.join("controller"),
                &[&["--connect", &ep, "--tls-dir", &tls], ctrl_extra].concat(),
            ),
        )
        .spawn()
        .unwrap();
    (p, c)
}

#[test]
fn lockstep_across_two_network_namespaces_matches_simulate() {
    let Some(pair) = netns_or_skip(1, "lockstep_across_two_network_namespaces") else {
        return;
    };
    let out = temp_dir("zenoh-netns-digest");
    let id = run_id("netns");
    let (p, c) = netns_pair_run(&pair, &id, &out, &["--peer-timeout", "5"], &[]);
    assert_pair_matches_simulate(p, c, &out, "ex4_3_1_two_layer_nn");
    std::fs::remove_dir_all(&out).ok();
}

/// Waits for a plant (outputs in `out`) and its controller (`out/controller`) to complete
/// scenario `name`; both trajectory digests must equal `simulate`'s.
fn assert_pair_matches_simulate(mut p: Child, mut c: Child, out: &Path, name: &str) {
    let (ps, _) = wait_within(&mut p, Duration::from_secs(60), "plant");
    let (cs, _) = wait_within(&mut c, Duration::from_secs(60), "controller");
    assert!(
        ps.success() && cs.success(),
        "{} / {}",
        stderr_of(p),
        stderr_of(c)
    );
    let expected = plant_service::process::simulate::simulate(&load_scenario(name), None, |_| {})
        .unwrap()
        .trajectory_digest;
    assert_eq!(summary(out)["trajectory_digest"], expected.as_str());
    assert_eq!(
        summary(&out.join("controller"))["trajectory_digest"],
        expected.as_str()
    );
}

#[test]
fn a_cut_link_between_namespaces_is_noticed_within_the_peer_timeout() {
    let Some(pair) = netns_or_skip(2, "a_cut_link_between_namespaces") else {
        return;
    };
    let out = temp_dir("zenoh-netns-cut");
    let id = run_id("netns-cut");
    let (mut p, mut c) = netns_pair_run(
        &pair,
        &id,
        &out,
        &["--duration", "3600", "--peer-timeout", "1"],
        &["--peer-timeout", "1"],
    );
    tests::wait_until_recording(&out, 1 << 16, &mut p);
    ip(&["-n", &pair.names[1], "link", "set", &pair.veth[1], "down"]).unwrap();
    let (ps, took_p) = wait_within(&mut p, Duration::from_secs(10), "plant after the cut");
    let (cs, took_c) = wait_within(&mut c, Duration::from_secs(10), "controller after the cut");
    let (perr, cerr) = (stderr_of(p), stderr_of(c));
    assert_eq!(ps.code(), Some(1), "{perr}");
    assert_eq!(cs.code(), Some(1), "{cerr}");
    // The 1 s silence timeout (or the 1 s zenoh lease, whichever first), plus slack for a
    // loaded machine.
    assert!(
        took_p < Duration::from_secs(3),
        "plant noticed after {took_p:?}: {perr}"
    );
    assert!(
        took_c < Duration::from_secs(3),
        "controller noticed after {took_c:?}: {cerr}"
    );
    assert!(perr.contains("applying the safe torque"), "{perr}");
    let s = summary(&out);
    assert!(
        s["ended"].as_str().unwrap().contains("controller"),
        "{}",
        s["ended"]
    );
    assert!(out.join("controller").join("summary.json").exists());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn realtime_at_1khz_over_zenoh_completes_with_missed_deadlines_counted() {
    let out = temp_dir("zenoh-realtime");
    let id = run_id("rt");
    let listen = format!("tcp/127.0.0.1:{}", free_port());
    let r = plant(
        "launch",
        &id,
        "ex4_3_1_two_layer_nn",
        &out,
        &[
            "--listen",
            &listen,
            "--mode",
            "realtime",
            "--period",
            "1ms",
            "--duration",
            "2",
            "--peer-timeout",
            "2",
        ],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    let s = summary(&out);
    assert_eq!(s["transport"], "zenoh");
    assert_eq!(s["mode"], "realtime");
    let missed = s["missed_deadlines"]
        .as_u64()
        .expect("missed_deadlines counted");
    let measured = s["latency"]["rtt_ns"]["count"].as_u64().unwrap();
    // Every step after the 100 warm-up steps is either measured or missed.
    assert_eq!(measured + missed, 2000 + 1 - 100, "{s}");
    assert!(
        measured > 1000,
        "only {measured} of 1901 steps answered in time"
    );
    assert!(out.join("latency.csv").exists());
    std::fs::remove_dir_all(&out).ok();
}

/// Holds the run id's default loopback port (when free), so that a pair can only meet on the
/// endpoints its config files name: with the files overridden by the defaults, the plant could
/// not bind the default and the controller would find no zenoh there.
fn block_default_endpoint(id: &str) -> Option<std::net::TcpListener> {
    let ep = shared_io::zenoh_link::default_endpoint(id);
    std::net::TcpListener::bind(ep.trim_start_matches("tcp/")).ok()
}

/// Writes `text` to `dir/name` and returns its path as a string.
fn write_config(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn endpoints_from_config_files_are_kept_and_the_run_matches_simulate() {
    let out = temp_dir("zenoh-config-files");
    let id = run_id("cfg");
    // A free port, not the run id's default: the pair meets only if both files are honoured.
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    assert_ne!(ep, shared_io::zenoh_link::default_endpoint(&id));
    let _default_taken = block_default_endpoint(&id);
    let plant_cfg = write_config(
        &out,
        "plant.json5",
        &format!("{{ mode: 'peer', listen: {{ endpoints: ['{ep}'] }} }}"),
    );
    let ctrl_cfg = write_config(
        &out,
        "controller.json5",
        &format!("{{ connect: {{ endpoints: ['{ep}'] }} }}"),
    );
    let name = "ex4_3_1_two_layer_nn";
    let p = plant(
        "serve",
        &id,
        name,
        &out,
        &["--zenoh-config", &plant_cfg, "--peer-timeout", "5"],
    )
    .spawn()
    .unwrap();
    let c = controller(
        &id,
        name,
        &out.join("controller"),
        &["--zenoh-config", &ctrl_cfg],
    )
    .spawn()
    .unwrap();
    assert_pair_matches_simulate(p, c, &out, name);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn launch_gives_its_controller_the_endpoint_of_the_plants_config_file() {
    let out = temp_dir("zenoh-config-launch");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let cfg = write_config(
        &out,
        "plant.json5",
        &format!("{{ listen: {{ endpoints: ['{ep}'] }} }}"),
    );
    let id = run_id("cfg-launch");
    let _default_taken = block_default_endpoint(&id);
    let r = plant(
        "launch",
        &id,
        "ex4_no_nn",
        &out.join("run"),
        &["--zenoh-config", &cfg, "--peer-timeout", "5"],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert_eq!(summary(&out.join("run"))["ended"], "completed");
    assert_eq!(
        summary(&out.join("run").join("controller"))["ended"],
        "completed"
    );
    std::fs::remove_dir_all(&out).ok();
}

/// Runs `cmd` to its end; it must exit 2 (bad input). Its stderr.
fn refused_with_exit_2(mut cmd: Command) -> String {
    let r = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr).into_owned();
    assert_eq!(r.status.code(), Some(2), "{:?}: {err}", cmd.get_args());
    err
}

#[test]
fn a_config_file_with_a_plaintext_network_endpoint_is_refused() {
    let out = temp_dir("zenoh-config-plaintext");
    let cfg = write_config(
        &out,
        "open.json5",
        "{ listen: { endpoints: ['tcp/192.0.2.10:7447'] } }",
    );
    let err = refused_with_exit_2(plant(
        "serve",
        &run_id("cfg-plain"),
        "ex4_no_nn",
        &out.join("run"),
        &["--zenoh-config", &cfg, "--connect-timeout", "1"],
    ));
    assert!(
        err.contains(&format!("from listen.endpoints in {cfg}")),
        "must name the file and the key: {err}"
    );
    assert!(
        err.contains("plaintext tcp/ is only allowed on loopback"),
        "{err}"
    );
    // The same endpoint on the command line is refused the same way, naming the flag.
    let err = refused_with_exit_2(controller(
        &run_id("cfg-plain-c"),
        "ex4_no_nn",
        &out.join("ctrl"),
        &[
            "--zenoh-config",
            &cfg,
            "--connect",
            "tcp/192.0.2.10:7447",
            "--listen",
            "none",
            "--connect-timeout",
            "1",
        ],
    ));
    assert!(err.contains("(from --connect) refused"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn malformed_or_unreadable_config_files_are_refused_naming_the_file() {
    let out = temp_dir("zenoh-config-bad");
    let syntax = write_config(&out, "syntax.json5", "{ listen: { endpoints: [ }");
    let unknown = write_config(&out, "unknown.json5", "{ listen: { endpoint: [] } }");
    let missing = out.join("missing.json5").display().to_string();
    for (file, why) in [
        (&syntax, "not valid JSON5"),
        (&unknown, "zenoh refuses it"),
        (&missing, "cannot read it"),
    ] {
        let err = refused_with_exit_2(plant(
            "serve",
            &run_id("cfg-bad"),
            "ex4_no_nn",
            &out.join("run"),
            &["--zenoh-config", file, "--connect-timeout", "1"],
        ));
        assert!(
            err.contains(&format!("zenoh config file {file}: {why}")),
            "{err}"
        );
    }
    // The controller refuses it too.
    let err = refused_with_exit_2(controller(
        &run_id("cfg-bad-c"),
        "ex4_no_nn",
        &out.join("ctrl"),
        &["--zenoh-config", &unknown, "--connect-timeout", "1"],
    ));
    assert!(err.contains("unknown.json5: zenoh refuses it"), "{err}");
    assert!(
        err.contains("unknown field `endpoint`"),
        "zenoh names the key: {err}"
    );
    std::fs::remove_dir_all(&out).ok();
}

/// A hand-made zenoh peer of run `id` posing as `role` (a liveliness token, a subscriber on
/// `listen_key`, what the real side publishes), connected to `endpoint`: it publishes `payload`
/// with the type name `type_name` on `key`.
struct Impostor<'a> {
    id: &'a str,
    endpoint: &'a str,
    role: &'a str,
    listen_key: &'a str,
    key: &'a str,
    type_name: &'a str,
    payload: &'a [u8],
}

/// Runs `imp` every 20 ms until `real` exits (at most 30 s): the real side's exit status and how
/// long it took.
fn impostor_until_exit(
    imp: &Impostor<'_>,
    real: &mut Child,
) -> (std::process::ExitStatus, Duration) {
    use zenoh::Wait;
    let Impostor {
        id,
        endpoint,
        role,
        listen_key,
        key,
        type_name,
        payload,
    } = *imp;
    let config = format!(
        r#"{{ mode: "peer", scouting: {{ multicast: {{ enabled: false }} }}, listen: {{ endpoints: [] }}, connect: {{ endpoints: ["{endpoint}"], timeout_ms: -1, exit_on_failure: false, retry: {{ period_init_ms: 20, period_max_ms: 200 }} }} }}"#
    );
    let session = zenoh::open(zenoh::Config::from_json5(&config).unwrap())
        .wait()
        .unwrap();
    // The real side starts once its publisher has a match and our token is seen.
    let _sub = session
        .declare_subscriber(format!("nncontrol/{id}/{listen_key}"))
        .wait()
        .unwrap();
    let _token = session
        .liveliness()
        .declare_token(format!("nncontrol/{id}/alive/{role}/{role}-impostor"))
        .wait()
        .unwrap();
    let started = Instant::now();
    let status = loop {
        if let Some(s) = real.try_wait().unwrap() {
            break s;
        }
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the real side did not stop within 30 s of a wrong-schema peer"
        );
        session
            .put(format!("nncontrol/{id}/{key}"), payload.to_vec())
            .attachment(type_name)
            .wait()
            .unwrap();
        std::thread::sleep(Duration::from_millis(20));
    };
    let took = started.elapsed();
    session.close().wait().ok();
    (status, took)
}

#[test]
fn a_controller_of_another_schema_version_is_refused_by_the_plant() {
    use shared_io::messages::{CommandMsg, SCHEMA_VERSION};
    let out = temp_dir("zenoh-schema-ctrl");
    let id = run_id("schema-c");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut p = plant(
        "serve",
        &id,
        "ex4_no_nn",
        &out,
        &["--listen", &ep, "--connect-timeout", "20"],
    )
    .spawn()
    .unwrap();
    let theirs = format!("nncontrol.CommandMsg.v{}", SCHEMA_VERSION + 1);
    let ours = format!("nncontrol.CommandMsg.v{SCHEMA_VERSION}");
    let size = std::mem::size_of::<CommandMsg>();
    let command = CommandMsg::default();
    let impostor = Impostor {
        id: &id,
        endpoint: &ep,
        role: "controller",
        listen_key: "state",
        key: "command",
        type_name: &theirs,
        payload: bytemuck::bytes_of(&command),
    };
    let (status, took) = impostor_until_exit(&impostor, &mut p);
    let err = stderr_of(p);
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "schema version mismatch on service nncontrol/{id}/command: this binary uses \
             {ours} ({size} bytes), the running peer uses {theirs} ({size} bytes)"
        )),
        "{err}"
    );
    assert!(took < Duration::from_secs(10), "refused after {took:?}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_plant_sending_states_of_another_size_is_refused_by_the_controller() {
    use shared_io::messages::{StateMsg, SCHEMA_VERSION};
    let out = temp_dir("zenoh-schema-plant");
    let id = run_id("schema-p");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    // The real controller listens; the impostor plant connects to it.
    let mut c = controller(
        &id,
        "ex4_no_nn",
        &out,
        &["--listen", &ep, "--connect-timeout", "20"],
    )
    .spawn()
    .unwrap();
    let name = format!("nncontrol.StateMsg.v{SCHEMA_VERSION}");
    let size = std::mem::size_of::<StateMsg>();
    // The right name, 8 bytes short: a peer whose layout changed without a version bump.
    let state = StateMsg::default();
    let short = &bytemuck::bytes_of(&state)[..size - 8];
    let impostor = Impostor {
        id: &id,
        endpoint: &ep,
        role: "plant",
        listen_key: "command",
        key: "state",
        type_name: &name,
        payload: short,
    };
    let (status, took) = impostor_until_exit(&impostor, &mut c);
    let err = stderr_of(c);
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "schema version mismatch on service nncontrol/{id}/state: this binary uses {name} \
             ({size} bytes), the running peer uses {name} ({} bytes)",
            size - 8
        )),
        "{err}"
    );
    assert!(took < Duration::from_secs(10), "refused after {took:?}");
    std::fs::remove_dir_all(&out).ok();
}
