//! Helpers for the cross-crate integration tests: where the workspace, its scenarios and its
//! binaries are; the latency harness ([`latency`]); chapter 8's long runs ([`ch8_long_run`]).

pub mod ch8_long_run;
pub mod latency;
pub mod soak;

use shared_types::Scenario;
use std::path::PathBuf;

/// The workspace root (the folder holding `scenarios/`).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// Path of `scenarios/<name>.toml`.
pub fn scenario_path(name: &str) -> PathBuf {
    workspace_root()
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// Loads `scenarios/<name>.toml`, panicking with the error (tests only).
pub fn load_scenario(name: &str) -> Scenario {
    Scenario::load(scenario_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Path of a workspace binary built in the same profile as the running test
/// (`target/<profile>/<name>`).
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    // Tests live in target/<profile>/deps/, harness binaries in target/<profile>/.
    let mut dir = exe.parent().expect("binary has a folder");
    if dir.ends_with("deps") {
        dir = dir.parent().expect("deps has a parent");
    }
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is missing: build the workspace binaries first (cargo build --release --workspace --bins)",
        path.display()
    );
    path
}

/// A fresh, empty temporary directory unique to this process and `tag`.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nncontrol-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// summary.json of the run in `dir`, parsed (panics naming the file; tests only).
pub fn summary(dir: &std::path::Path) -> serde_json::Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Waits for `child` to exit within `limit`; kills it and panics otherwise.
pub fn wait_within(
    child: &mut std::process::Child,
    limit: std::time::Duration,
    what: &str,
) -> (std::process::ExitStatus, std::time::Duration) {
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return (status, start.elapsed());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not exit within {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// Everything an exited (or exiting) child wrote to its piped stderr.
pub fn stderr_of(child: std::process::Child) -> String {
    let out = child.wait_with_output().unwrap();
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Waits until `child` (stderr piped) writes a line containing `needle`; panics with `what`
/// after `limit`. Takes its stderr: a reader thread keeps draining it afterwards.
pub fn wait_for_stderr_line(
    child: &mut std::process::Child,
    needle: &'static str,
    limit: std::time::Duration,
    what: &str,
) {
    use std::io::BufRead;
    let stderr = child.stderr.take().expect("stderr piped");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            if line.contains(needle) {
                let _ = tx.send(());
            }
        }
    });
    rx.recv_timeout(limit).unwrap_or_else(|_| panic!("{what}"));
}

/// Waits until the plant's trajectory.csv in `dir` holds `bytes` (its loop is under way);
/// panics if `child` exits first (with what it wrote to stderr, when piped) or after 30 s.
pub fn wait_until_recording(dir: &std::path::Path, bytes: u64, child: &mut std::process::Child) {
    let start = std::time::Instant::now();
    while std::fs::metadata(dir.join("trajectory.csv")).map_or(0, |m| m.len()) < bytes {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut stderr) = child.stderr.take() {
                use std::io::Read;
                stderr.read_to_string(&mut err).ok();
            }
            panic!("the plant exited ({status}) before recording: {err}");
        }
        assert!(
            start.elapsed() < std::time::Duration::from_secs(30),
            "the plant never started recording"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}
