//! A disk that fills during a run, and a file size limit: the first failed write stops the run
//! (the plant with the safe torque), is logged, and the summary says why (`ended: "output
//! error: … No space left on device …"`); `launch`, `serve`, the controller and `simulate` exit 1.
//!
//! The full disk is a small tmpfs this test mounts (root only: skipped with a message
//! otherwise), filled by the test once the run is recording; the size limit is RLIMIT_FSIZE on
//! the child (SIGXFSZ ignored, so that the write fails with EFBIG instead of killing it).

use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;
use tests::{binary, scenario_path, summary, temp_dir, wait_until_recording, wait_within};

/// A tmpfs of `megabytes` mounted at a fresh directory; unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(tag: &str, megabytes: u32) -> Result<Self, String> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            return Err("not root: cannot mount a tmpfs".into());
        }
        let dir = temp_dir(tag);
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={megabytes}m"), "tmpfs"])
            .arg(&dir)
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !o.status.success() {
            return Err(format!(
                "mount -t tmpfs failed: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        Ok(Self(dir))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir(&self.0);
    }
}

/// Fills the file system of `dir` to the last byte (the test's own file, on its own tmpfs).
fn fill(dir: &Path) {
    let mut f = std::fs::File::create(dir.join("filler")).unwrap();
    let block = vec![0xa5u8; 64 * 1024];
    while f.write_all(&block).is_ok() {}
    let byte = [0u8; 1];
    while f.write_all(&byte).is_ok() {}
}

fn ended(s: &Value) -> &str {
    s["ended"].as_str().unwrap_or_default()
}

#[test]
fn a_disk_that_fills_under_launch_stops_the_run_with_a_summary_that_says_why() {
    let disk = match Tmpfs::mount("disk-full-launch", 16) {
        Ok(d) => d,
        Err(why) => {
            eprintln!("skipped: {why}");
            return;
        }
    };
    let out = disk.0.join("run");
    // realtime: the run lasts until the disk is full (lockstep would be over before that)
    let mut child = Command::new(binary("plant-service"))
        .arg("launch")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args([
            "--mode",
            "realtime",
            "--duration",
            "8",
            "--wait",
            "spin-yield",
        ])
        .args(["--run-id", &format!("disk-full-{}", std::process::id())])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until_recording(&out, 64 * 1024, &mut child);
    fill(&disk.0);
    let (status, after) = wait_within(&mut child, Duration::from_secs(20), "launch");
    let err = tests::stderr_of(child);
    eprintln!("launch exited {after:?} after the disk was full: {status}");
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        after < Duration::from_secs(5),
        "exited {after:?} after the disk filled (the run is 8 s): it did not stop there"
    );
    assert!(err.contains("No space left on device"), "{err}");
    let plant = summary(&out);
    assert!(
        ended(&plant).starts_with("output error: cannot write ")
            && ended(&plant).contains("No space left on device"),
        "{}",
        plant["ended"]
    );
    assert!(
        plant["steps"].as_u64().unwrap() < 8000,
        "{}",
        plant["steps"]
    );
    eprintln!("plant: {} steps, ended {}", plant["steps"], plant["ended"]);
    eprintln!(
        "controller: ended {}",
        summary(&out.join("controller"))["ended"]
    );
    let failed = plant["files"]
        .as_object()
        .unwrap()
        .values()
        .filter(|v| v.as_str().is_some_and(|v| v.starts_with("failed: ")))
        .count();
    assert!(failed >= 1, "{}", plant["files"]);
    // the controller ended too, and said so
    let controller = summary(&out.join("controller"));
    assert_ne!(ended(&controller), "completed", "{}", controller["ended"]);
    assert!(
        ended(&controller).contains("output")
            || ended(&controller).contains("could not write its outputs"),
        "{}",
        controller["ended"]
    );
    // what was written before the failure is complete rows
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = csv.lines().next().unwrap().split(',').count();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() > 100, "{} rows", rows.len());
    let whole = rows[..rows.len() - 1]
        .iter()
        .all(|r| r.split(',').count() == header);
    assert!(whole, "a row before the last one is cut");
}

#[test]
fn simulate_stops_at_the_first_write_beyond_the_file_size_limit_and_exits_1() {
    use std::os::unix::process::CommandExt;
    let out = temp_dir("file-size-limit");
    let mut cmd = Command::new(binary("plant-service"));
    cmd.arg("simulate")
        .arg(scenario_path("ex4_3_1_two_layer_nn"))
        .args(["--duration", "600", "--out"])
        .arg(&out);
    // SAFETY: setrlimit and signal are async-signal-safe; nothing else runs between fork and
    // exec.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: 1 << 20,
                rlim_max: 1 << 20,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            Ok(())
        });
    }
    let started = std::time::Instant::now();
    let o = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("File too large"), "{err}");
    let s = summary(&out);
    assert!(
        ended(&s).starts_with("output error: cannot write ")
            && ended(&s).contains("File too large"),
        "{}",
        s["ended"]
    );
    assert!(s["files"]["trajectory.csv"]
        .as_str()
        .is_some_and(|v| v.starts_with("failed: ")));
    // stopped at the limit: a few thousand of the 600,000 samples
    assert!(s["samples"].as_u64().unwrap() < 20_000, "{}", s["samples"]);
    assert!(started.elapsed() < Duration::from_secs(60));
}
