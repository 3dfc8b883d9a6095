//! The latency harness: runs the real plant-service and controller-service processes in
//! realtime mode for each transport × wait strategy × period, and collects what the plant
//! measured (hdrhistogram percentiles in summary.json, per-step rows in latency.csv).

use plotters::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

/// One configuration to measure.
#[derive(Debug, Clone)]
pub struct Config {
    pub transport: String,
    pub wait: String,
    pub period_s: f64,
    pub duration_s: f64,
    pub warmup_steps: u64,
    /// Pin the plant to core 0 and the controller to core 1.
    pub pin: bool,
    pub rt_priority: Option<i32>,
    pub mlock: bool,
    pub scenario: PathBuf,
}

impl Config {
    /// A short name: `iceoryx2-spin-1ms`.
    pub fn label(&self) -> String {
        let p = if self.period_s >= 1e-3 {
            format!("{}ms", (self.period_s * 1e3).round())
        } else {
            format!("{}us", (self.period_s * 1e6).round())
        };
        format!("{}-{}-{p}", self.transport, self.wait)
    }
}

/// Round-trip times (ns) of every measured step, from latency.csv (missed steps left out).
pub fn rtt_samples(dir: &Path) -> Vec<u64> {
    let Ok(text) = std::fs::read_to_string(dir.join("latency.csv")) else {
        return Vec::new();
    };
    text.lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(1).and_then(|v| v.parse().ok()))
        .collect()
}

/// Runs one configuration; returns its `configs` entry of report.json.
pub fn run(cfg: &Config, out: &Path, run_id: &str) -> Result<Value, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut cmd = Command::new(crate::binary("plant-service"));
    cmd.arg("launch")
        .arg(&cfg.scenario)
        .args([
            "--mode",
            "realtime",
            "--transport",
            &cfg.transport,
            "--wait",
            &cfg.wait,
        ])
        .args(["--run-id", run_id, "--peer-timeout", "2"])
        .arg("--period")
        .arg(format!("{}", cfg.period_s))
        .arg("--duration")
        .arg(format!("{}", cfg.duration_s))
        .arg("--warmup-steps")
        .arg(format!("{}", cfg.warmup_steps))
        .arg("--out")
        .arg(out)
        .env("RUST_LOG", "warn");
    if cfg.pin {
        cmd.args(["--pin-core", "0"]);
    }
    if let Some(p) = cfg.rt_priority {
        cmd.arg("--rt-priority").arg(format!("{p}"));
    }
    if cfg.mlock {
        cmd.arg("--mlock");
    }
    let result = cmd
        .output()
        .map_err(|e| format!("cannot run plant-service: {e}"))?;
    if !result.status.success() {
        return Err(format!(
            "{}: plant-service launch failed: {}",
            cfg.label(),
            String::from_utf8_lossy(&result.stderr)
        ));
    }
    let read = |p: PathBuf| -> Result<Value, String> {
        let text = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
    };
    let plant = read(out.join("summary.json"))?;
    let ctrl = read(out.join("controller").join("summary.json"))?;
    let lat = &plant["latency"];
    let rt = &plant["realtime_setup"];
    Ok(json!({
        "label": cfg.label(),
        "transport": cfg.transport,
        "wait": cfg.wait,
        "period_s": cfg.period_s,
        "steps": plant["steps"],
        "samples": plant["samples"],
        "warmup_steps": lat["warmup_steps"],
        "rtt_ns": lat["rtt_ns"],
        "compute_ns": lat["compute_ns"],
        "lateness_ns": lat["lateness_ns"],
        "missed_deadlines": plant["missed_deadlines"],
        "seq_gaps": plant["seq_gaps"].as_u64().unwrap_or(0) + ctrl["seq_gaps"].as_u64().unwrap_or(0),
        "stale_messages": plant["stale_messages"],
        "rejected_messages": plant["rejected_messages"],
        "pinned": rt["pinned"],
        "rt_priority": rt["rt_priority"],
        "memory_locked": rt["memory_locked"],
        "setup_notes": rt["notes"],
        "ended": plant["ended"],
    }))
}

/// Runs the bare floor of `cfg`'s transport (`transport-floor`: a ping-pong of the same
/// messages with the same wait strategy and period, no plant, no controller); returns its
/// `floors` entry of report.json.
pub fn run_floor(cfg: &Config, out: &Path, run_id: &str) -> Result<Value, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let json_path = out.join("floor.json");
    let mut cmd = Command::new(crate::binary("transport-floor"));
    cmd.args(["--transport", &cfg.transport, "--wait", &cfg.wait])
        .args(["--run-id", run_id])
        .arg("--period")
        .arg(format!("{}", cfg.period_s))
        .arg("--duration")
        .arg(format!("{}", cfg.duration_s))
        .arg("--warmup")
        .arg(format!("{}", cfg.warmup_steps))
        .arg("--out")
        .arg(&json_path)
        .env("RUST_LOG", "warn");
    if cfg.pin {
        cmd.arg("--pin");
    }
    let result = cmd
        .output()
        .map_err(|e| format!("cannot run transport-floor: {e}"))?;
    if !result.status.success() {
        return Err(format!(
            "{} floor: transport-floor failed: {}",
            cfg.label(),
            String::from_utf8_lossy(&result.stderr)
        ));
    }
    let text =
        std::fs::read_to_string(&json_path).map_err(|e| format!("{}: {e}", json_path.display()))?;
    let mut v: Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", json_path.display()))?;
    v["label"] = json!(format!("{}-floor", cfg.label()));
    Ok(v)
}

/// How often this machine stops a busy thread: spins for `seconds` reading the clock and
/// records every gap between two reads longer than 100 µs. On a shared VM these stalls (vCPU
/// steal, host scheduling) bound what any transport can achieve.
pub fn stall_probe(seconds: f64) -> Value {
    let start = std::time::Instant::now();
    let mut last = start;
    let (mut gaps, mut over_1ms, mut max_gap) = (0u64, 0u64, std::time::Duration::ZERO);
    while last.duration_since(start).as_secs_f64() < seconds {
        let now = std::time::Instant::now();
        let gap = now - last;
        if gap > std::time::Duration::from_micros(100) {
            gaps += 1;
            if gap > std::time::Duration::from_millis(1) {
                over_1ms += 1;
            }
            max_gap = max_gap.max(gap);
        }
        last = now;
    }
    json!({
        "duration_s": seconds,
        "gaps_over_100us": gaps,
        "gaps_over_1ms": over_1ms,
        "max_gap_us": max_gap.as_secs_f64() * 1e6,
    })
}

/// CPU model, core count and kernel of this machine.
pub fn machine() -> Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".into());
    let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease")
        .map(|s| s.trim().to_owned())
        .unwrap_or_else(|_| "unknown".into());
    json!({
        "cpu_model": cpu,
        "cores": std::thread::available_parallelism().map_or(1, |n| n.get()),
        "kernel": kernel,
    })
}

/// Draws the round-trip CDF of one configuration with p50/p99/p99.9 marked.
pub fn draw_cdf(path: &Path, title: &str, samples: &[u64], entry: &Value) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut us: Vec<f64> = samples.iter().map(|&ns| ns as f64 / 1e3).collect();
    us.sort_by(|a, b| a.total_cmp(b));
    let root = BitMapBackend::new(path, (1000, 1100)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (top, bottom) = root.split_vertically(560);
    let lo = us.first().copied().unwrap_or(1.0).max(0.1);
    let hi = us.last().copied().unwrap_or(10.0).max(lo * 2.0);
    let n = us.len().max(1) as f64;
    // the distribution: fraction of steps at or below x
    let mut chart = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("round trip (µs, log scale)")
        .y_desc("fraction of steps ≤ x")
        .draw()
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(
            us.iter()
                .enumerate()
                .map(|(i, &v)| (v.max(lo), (i + 1) as f64 / n)),
            BLUE.stroke_width(2),
        ))
        .map_err(|e| err(&e))?;
    percentile_marks(&mut chart, entry, (lo, hi), (0.0, 1.0), false).map_err(|e| err(&e))?;
    // the tail: fraction of steps at or above x on log-log axes, down to one step in n, so
    // p99.9 and the maximum are visible
    let floor = 1.0 / n;
    let mut tail = ChartBuilder::on(&bottom)
        .caption("tail: 1 − CDF (log–log)", ("sans-serif", 18))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((lo..hi).log_scale(), (floor * 0.5..1.0).log_scale())
        .map_err(|e| err(&e))?;
    tail.configure_mesh()
        .x_desc("round trip (µs, log scale)")
        .y_desc("fraction of steps ≥ x")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| err(&e))?;
    tail.draw_series(LineSeries::new(
        us.iter()
            .enumerate()
            .map(|(i, &v)| (v.max(lo), (n - i as f64) / n)),
        BLUE.stroke_width(2),
    ))
    .map_err(|e| err(&e))?;
    percentile_marks(&mut tail, entry, (lo, hi), (floor * 0.5, 1.0), true).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

/// Vertical lines at the report's p50, p99, p99.9 (and the maximum) with their legend.
fn percentile_marks<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
    entry: &Value,
    (lo, hi): (f64, f64),
    (y0, y1): (f64, f64),
    with_max: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64>,
{
    let mut keys = vec![("p50", GREEN), ("p99", RED), ("p999", MAGENTA)];
    if with_max {
        keys.push(("max", BLACK));
    }
    for (key, color) in keys {
        if let Some(v) = entry["rtt_ns"][key].as_f64() {
            let x = (v / 1e3).clamp(lo, hi);
            chart
                .draw_series(LineSeries::new([(x, y0), (x, y1)], color.stroke_width(1)))?
                .label(format!("{key} = {:.1} µs", v / 1e3))
                .legend(move |(a, b)| PathElement::new(vec![(a, b), (a + 20, b)], color));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
}

/// The table the report prints.
pub fn table(configs: &[Value]) -> String {
    let mut s = format!(
        "{:<28} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>8} {:>6}\n",
        "config", "rtt p50", "rtt p99", "p99.9", "max", "compute50", "late p99", "missed", "gaps"
    );
    let us = |v: &Value| {
        v.as_f64()
            .map_or("-".to_owned(), |ns| format!("{:.1}µs", ns / 1e3))
    };
    for c in configs {
        if let Some(e) = c.get("error").and_then(Value::as_str) {
            // A failed configuration: say why instead of a row of placeholders.
            let first = e.lines().next().unwrap_or("");
            s += &format!(
                "{:<28} failed: {first}\n",
                c["label"].as_str().unwrap_or("?")
            );
            continue;
        }
        s += &format!(
            "{:<28} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>8} {:>6}\n",
            c["label"].as_str().unwrap_or("?"),
            us(&c["rtt_ns"]["p50"]),
            us(&c["rtt_ns"]["p99"]),
            us(&c["rtt_ns"]["p999"]),
            us(&c["rtt_ns"]["max"]),
            us(&c["compute_ns"]["p50"]),
            us(&c["lateness_ns"]["p99"]),
            c["missed_deadlines"],
            c["seq_gaps"],
        );
    }
    s
}
