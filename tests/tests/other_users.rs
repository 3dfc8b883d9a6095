//! Another local user against this user's co-simulations: over iceoryx2 each user has its own
//! namespace (another user can neither write into its shared memory nor enter its directory,
//! and can run co-simulations of its own); an object another user plants under this user's
//! prefix refuses the start with an error naming the file and its owner.
//!
//! The other user is created by the test (`useradd`) and removed at the end; its processes are
//! run with `setpriv`. Skipped with a message when not root or without `useradd`/`setpriv`.
//! What the other user created (its namespace, its planted file) is removed by that user's own
//! processes; every process is waited for by its id.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;
use tests::{binary, scenario_path, temp_dir, wait_within};

/// A local user made for one test; removed (with what it created) when dropped.
struct OtherUser {
    name: String,
    uid: u32,
    gid: u32,
    /// A directory it owns, its working directory.
    home: PathBuf,
}

impl OtherUser {
    fn create(tag: &str) -> Result<Self, String> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            return Err("not root: cannot create a second user".into());
        }
        for tool in ["useradd", "userdel", "setpriv"] {
            let found = Command::new("sh")
                .args(["-c", &format!("command -v {tool}")])
                .stdout(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            if !found {
                return Err(format!("{tool} is not available"));
            }
        }
        let name = format!("nnc{tag}{}", std::process::id() % 100_000);
        let o = Command::new("useradd")
            .args(["--no-create-home", "--shell", "/usr/sbin/nologin", &name])
            .output()
            .map_err(|e| format!("useradd: {e}"))?;
        if !o.status.success() {
            return Err(format!(
                "useradd {name} failed: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        let id = |flag: &str| -> u32 {
            let o = Command::new("id").args([flag, &name]).output().unwrap();
            String::from_utf8_lossy(&o.stdout).trim().parse().unwrap()
        };
        let (uid, gid) = (id("-u"), id("-g"));
        let home = temp_dir(&format!("user-{tag}"));
        std::os::unix::fs::chown(&home, Some(uid), Some(gid)).unwrap();
        Ok(Self {
            name,
            uid,
            gid,
            home,
        })
    }

    /// `program args…` as this user, in its directory.
    fn command(&self, program: &Path) -> Command {
        let mut c = Command::new("setpriv");
        c.arg(format!("--reuid={}", self.uid))
            .arg(format!("--regid={}", self.gid))
            .arg("--clear-groups")
            .arg("--")
            .arg(program)
            .current_dir(&self.home)
            .env("HOME", &self.home);
        c
    }

    /// A shell command as this user (`$1`… are `args`).
    fn sh(&self, script: &str, args: &[&str]) -> Output {
        let mut c = self.command(Path::new("/bin/sh"));
        c.args(["-c", script, "sh"]).args(args);
        c.output().unwrap()
    }
}

impl Drop for OtherUser {
    fn drop(&mut self) {
        // what it created, removed by its own process: its namespace directory, its shared
        // memory (the node counter iceoryx2 keeps), its files
        let own = format!("/tmp/nncontrol-{}", self.uid);
        let shm = format!("/dev/shm/nnc{}_", self.uid);
        let _ = self.sh(
            r#"rm -rf "$1"; for f in "$2"*; do [ -O "$f" ] && rm -f "$f"; done; rm -rf "$3"/*"#,
            &[&own, &shm, &self.home.display().to_string()],
        );
        let _ = Command::new("userdel").arg(&self.name).status();
        let _ = std::fs::remove_dir_all(&self.home);
    }
}

/// The iceoryx2 namespace of this test (uid 0, its own name): its prefix in /dev/shm.
fn namespace(tag: &str) -> (String, String) {
    let name = format!("{tag}{}", std::process::id() % 100_000);
    // SAFETY: geteuid has no preconditions.
    let prefix = format!("nnc{}_{name}_", unsafe { libc::geteuid() });
    (name, prefix)
}

/// Removes what this test's own runs left of their namespace once they have exited: the node
/// counter (through iceoryx2's own removal) and the namespace's directory.
fn remove_namespace(ns: &str) {
    let n = shared_io::ipc_namespace::Namespace::of(Some(ns)).unwrap();
    let config = n.config().unwrap();
    // SAFETY: every process of this namespace (this test's own) has exited.
    let _ = unsafe {
        iceoryx2::testing::remove_global_mgmt_segment::<shared_io::service_flavour::Svc>(&config)
    };
    let _ = std::fs::remove_dir_all(&n.root);
}

fn launch(ns: &str, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(binary("plant-service"));
    c.arg("launch")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--run-id", &format!("users-{ns}")])
        .arg("--out")
        .arg(out)
        .args(extra)
        .env("NNCONTROL_IPC_NAMESPACE", ns);
    c
}

fn shm_objects(prefix: &str) -> Vec<PathBuf> {
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
        .collect()
}

#[test]
fn another_user_can_neither_write_into_nor_enter_a_running_namespace_and_has_its_own() {
    let other = match OtherUser::create("a") {
        Ok(u) => u,
        Err(why) => {
            eprintln!("skipped: {why}");
            return;
        }
    };
    let (ns, prefix) = namespace("u");
    let out = temp_dir("users-run");
    let mut run = launch(&ns, &out, &["--mode", "realtime", "--duration", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    tests::wait_until_recording(&out, 1, &mut run);
    let objects = shm_objects(&prefix);
    assert!(
        objects.len() >= 5,
        "the run's shared memory is not in its namespace ({prefix}…): {objects:?}"
    );
    for f in &objects {
        let meta = std::fs::metadata(f).unwrap();
        assert_eq!(meta.mode() & 0o077, 0, "{} is open to others", f.display());
        // the probe opens for appending and writes nothing: it damages nothing if it succeeds
        let probe = other.sh(r#": >> "$1""#, &[f.to_str().unwrap()]);
        assert!(
            !probe.status.success(),
            "{} could write into {}",
            other.name,
            f.display()
        );
    }
    // SAFETY: geteuid has no preconditions.
    let private = format!("/tmp/nncontrol-{}", unsafe { libc::geteuid() });
    let enter = other.sh(r#"ls "$1""#, &[&private]);
    assert!(
        !enter.status.success(),
        "{} could enter {private}",
        other.name
    );
    let (status, _) = wait_within(&mut run, Duration::from_secs(60), "launch");
    remove_namespace(&ns);
    assert_eq!(status.code(), Some(0), "{}", tests::stderr_of(run));

    // the other user has a namespace of its own: list, and a run of its own
    let plant = binary("plant-service");
    let list = other.command(&plant).arg("list").output().unwrap();
    assert_eq!(
        list.status.code(),
        Some(0),
        "list as {}: {}",
        other.name,
        String::from_utf8_lossy(&list.stderr)
    );
    let own = other
        .command(&plant)
        .arg("launch")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--duration", "0.2", "--out", "run"])
        .output()
        .unwrap();
    assert_eq!(
        own.status.code(),
        Some(0),
        "launch as {}: {}",
        other.name,
        String::from_utf8_lossy(&own.stderr)
    );
    assert!(!shm_objects(&format!("nnc{}_", other.uid)).is_empty());
}

#[test]
fn an_object_another_user_plants_under_the_prefix_refuses_the_start_naming_it() {
    let other = match OtherUser::create("b") {
        Ok(u) => u,
        Err(why) => {
            eprintln!("skipped: {why}");
            return;
        }
    };
    let (ns, prefix) = namespace("p");
    let planted = format!("/dev/shm/{prefix}planted");
    let made = other.sh(r#": > "$1""#, &[&planted]);
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let out = temp_dir("users-planted");
    let o = launch(&ns, &out, &["--duration", "0.2"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    // removed by the user who made it, before any assertion can fail
    let removed = other.sh(r#"rm -f "$1""#, &[&planted]);
    assert!(removed.status.success());
    eprintln!("refused: {err}");
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("permission")
            && err.contains(&planted)
            && err.contains(&format!("user {}", other.name)),
        "{err}"
    );
    // gone again: the namespace works
    let o = launch(&ns, &out, &["--duration", "0.2"]).output().unwrap();
    remove_namespace(&ns);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `plant-service serve` over zenoh as `user` (None: this test's own user).
fn zenoh_serve(user: Option<&OtherUser>, id: &str, out: &str, extra: &[&str]) -> Command {
    let plant = binary("plant-service");
    let mut c = match user {
        Some(u) => u.command(&plant),
        None => Command::new(&plant),
    };
    c.arg("serve")
        .arg(scenario_path("ex4_no_nn"))
        .args(["--transport", "zenoh", "--run-id", id, "--out", out])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

#[test]
fn another_user_can_act_as_neither_side_of_a_one_host_zenoh_run() {
    let other = match OtherUser::create("z") {
        Ok(u) => u,
        Err(why) => {
            eprintln!("skipped: {why}");
            return;
        }
    };
    let id = format!("users-zenoh-{}", std::process::id());
    let out = temp_dir("users-zenoh");

    // 1. The other user's plant listens first where the old default was (the run id's
    //    loopback port): this user's pair meets on its private socket and completes without it.
    let mut intruder = zenoh_serve(
        Some(&other),
        &id,
        "intruder",
        &["--insecure", "--connect-timeout", "20"],
    )
    .spawn()
    .unwrap();
    tests::wait_for_stderr_line(
        &mut intruder,
        "waiting for the controller",
        Duration::from_secs(20),
        "the other user's plant never listened",
    );
    let own = Command::new(binary("plant-service"))
        .arg("launch")
        .arg(scenario_path("ex4_no_nn"))
        .args(["--transport", "zenoh", "--run-id", &id, "--duration", "0.3"])
        .arg("--out")
        .arg(out.join("own"))
        .output()
        .unwrap();
    // SAFETY: SIGINT to the child this test started, by its id.
    unsafe { libc::kill(intruder.id() as i32, libc::SIGINT) };
    let _ = wait_within(
        &mut intruder,
        Duration::from_secs(20),
        "the other user's plant",
    );
    assert_eq!(
        own.status.code(),
        Some(0),
        "this user's launch did not complete beside the other user's plant: {}",
        String::from_utf8_lossy(&own.stderr)
    );
    assert_eq!(tests::summary(&out.join("own"))["ended"], "completed");

    // 2. The other user's controller aimed at this user's plant cannot reach it: the plant ends
    //    for want of a controller, never driven by it.
    let mut plant = zenoh_serve(
        None,
        &id,
        out.join("lonely").to_str().unwrap(),
        &["--connect-timeout", "3"],
    )
    .spawn()
    .unwrap();
    tests::wait_for_stderr_line(
        &mut plant,
        "waiting for the controller",
        Duration::from_secs(20),
        "this user's plant never listened",
    );
    // SAFETY: geteuid has no preconditions.
    let socket = format!(
        "unixsock-stream//tmp/nncontrol-{}/zenoh/{id}.sock",
        unsafe { libc::geteuid() }
    );
    let intruder = other
        .command(&binary("controller-service"))
        .arg(scenario_path("ex4_no_nn"))
        .args(["--transport", "zenoh", "--run-id", &id, "--out", "ctrl"])
        .args(["--connect", &socket, "--insecure", "--connect-timeout", "2"])
        .output()
        .unwrap();
    let (status, _) = wait_within(&mut plant, Duration::from_secs(20), "this user's plant");
    assert_ne!(
        intruder.status.code(),
        Some(0),
        "the other user's controller ran"
    );
    assert_eq!(status.code(), Some(1));
    let lonely = tests::summary(&out.join("lonely"));
    assert!(
        lonely["ended"]
            .as_str()
            .is_some_and(|e| e.starts_with("no controller connected")),
        "{}",
        lonely["ended"]
    );
    assert_eq!(lonely["steps"], 0);
}
