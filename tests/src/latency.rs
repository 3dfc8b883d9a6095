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
        "safe_torque_steps": plant["safe_torque_steps"],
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

/// The load average over 1, 5 and 15 minutes ("0.42 0.61 0.70"), "unknown" without /proc: what
/// the long-run harnesses print beside their figures.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".to_owned())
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

/// The controller law of a scenario timed in this process, the way its criterion bench times
/// it (`controller_step`: one step = the law and its update, here through the same
/// [`LoopController`](controller_service::LoopController) the controller process drives):
/// `step_ns` = `control` + `advance`, `control_ns` = `control` alone, with the reference
/// evaluated inside it (the process evaluates it after the send, `LoopController::prepare`,
/// and calls `state_values` before it sends, so its part between receiving x_k and sending
/// u_k is this less the reference, plus the state values). Medians of `batches` batches of
/// 2000 steps each, so a loaded machine shifts them less than a single timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawBench {
    pub step_ns: f64,
    pub control_ns: f64,
}

/// Times the law of `scenario` ([`LawBench`]).
pub fn law_bench(scenario: &Path, batches: usize) -> Result<LawBench, String> {
    use std::hint::black_box;
    let s = shared_types::Scenario::load(scenario).map_err(|e| e.to_string())?;
    let mut ctrl =
        controller_service::from_scenario::build_loop_controller(&s).map_err(|e| e.to_string())?;
    let n_x = s.plant.layout().state_names.len();
    let n_u = s.plant.layout().input_names.len();
    let h = s.run.period;
    const N: usize = 2000;
    let mut x = [0.0; shared_io::messages::MAX_STATE_DIM];
    let mut u = [0.0; shared_io::messages::MAX_INPUT_DIM];
    let mut k = 0u64;
    // A state that moves like a tracked trajectory (the bench's q = 0.9 sin t, q̇ = 0.9 cos t).
    let state_at = |k: u64, x: &mut [f64]| {
        let t = k as f64 * h;
        for (i, v) in x.iter_mut().enumerate().take(n_x) {
            *v = 0.9 * (t + i as f64).sin();
        }
        t
    };
    let (mut steps, mut controls) = (Vec::new(), Vec::new());
    for _ in 0..batches.max(1) {
        let t0 = std::time::Instant::now();
        for _ in 0..N {
            let t = state_at(k, &mut x);
            ctrl.control(t, black_box(&x[..n_x]), &mut u[..n_u]);
            ctrl.advance(h);
            black_box(&u);
            k += 1;
        }
        let with_update = t0.elapsed().as_secs_f64();
        let t0 = std::time::Instant::now();
        for _ in 0..N {
            let t = state_at(k, &mut x);
            ctrl.control(t, black_box(&x[..n_x]), &mut u[..n_u]);
            black_box(&u);
            k += 1;
        }
        let control_only = t0.elapsed().as_secs_f64();
        // the state of the same batch alone, taken off both: what the harness adds
        let t0 = std::time::Instant::now();
        for _ in 0..N {
            black_box(state_at(k, &mut x));
            black_box(&x);
            k += 1;
        }
        let harness = t0.elapsed().as_secs_f64();
        steps.push((with_update - harness).max(0.0) / N as f64 * 1e9);
        controls.push((control_only - harness).max(0.0) / N as f64 * 1e9);
    }
    Ok(LawBench {
        step_ns: Spread::of(&steps).median,
        control_ns: Spread::of(&controls).median,
    })
}

/// The median and the range of a figure over rounds (`latency-report --rounds`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
    pub n: usize,
}

impl Spread {
    /// Over the finite values of `v` (NaN for none); the median of an even count is the mean of
    /// the two middle values.
    pub fn of(v: &[f64]) -> Spread {
        let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        if n == 0 {
            return Spread {
                median: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
                n,
            };
        }
        let median = if n % 2 == 1 {
            s[n / 2]
        } else {
            (s[n / 2 - 1] + s[n / 2]) / 2.0
        };
        Spread {
            median,
            min: s[0],
            max: s[n - 1],
            n,
        }
    }

    pub fn json(&self) -> Value {
        let num = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
        json!({ "median": num(self.median), "min": num(self.min), "max": num(self.max), "n": self.n })
    }
}

/// One configuration measured over alternated rounds (loop, its floor, loop, …): per round the
/// loop's and the floor's round-trip p50, the loop's compute p50, and the law's bench time
/// taken in the same round; the medians and ranges of their ratios.
pub fn rounds_summary(label: &str, rounds: &[(Value, Value, LawBench)]) -> Value {
    let f = |v: &Value, a: &str, b: &str| v[a][b].as_f64().unwrap_or(f64::NAN);
    let mut per_round = Vec::new();
    let (mut rtt_ratio, mut p99_ratio, mut compute_ratio, mut compute_control_ratio) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut loop_p50, mut floor_p50, mut compute_p50, mut law_ns, mut missed) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, (l, fl, law)) in rounds.iter().enumerate() {
        let failed = l.get("error").is_some() || fl.get("error").is_some();
        let (lp, fp) = (f(l, "rtt_ns", "p50"), f(fl, "rtt_ns", "p50"));
        let (lp99, fp99) = (f(l, "rtt_ns", "p99"), f(fl, "rtt_ns", "p99"));
        let cp = f(l, "compute_ns", "p50");
        let r = if failed { f64::NAN } else { lp / fp };
        let r99 = if failed { f64::NAN } else { lp99 / fp99 };
        rtt_ratio.push(r);
        p99_ratio.push(r99);
        compute_ratio.push(cp / law.step_ns);
        compute_control_ratio.push(cp / law.control_ns);
        loop_p50.push(lp);
        floor_p50.push(fp);
        compute_p50.push(cp);
        law_ns.push(law.step_ns);
        missed.push(l["missed_deadlines"].as_f64().unwrap_or(f64::NAN));
        let num = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
        per_round.push(json!({
            "round": i + 1,
            "loop_p50_ns": num(lp), "floor_p50_ns": num(fp), "p50_over_floor": num(r),
            "loop_p99_ns": num(lp99), "floor_p99_ns": num(fp99), "p99_over_floor": num(r99),
            "compute_p50_ns": num(cp), "law_step_ns": law.step_ns, "law_control_ns": law.control_ns,
            "compute_over_law_step": num(cp / law.step_ns),
            "missed_deadlines": l["missed_deadlines"],
            "error": l.get("error").or(fl.get("error")),
        }));
    }
    json!({
        "label": label,
        "rounds": per_round,
        "p50_over_floor": Spread::of(&rtt_ratio).json(),
        "p99_over_floor": Spread::of(&p99_ratio).json(),
        "loop_p50_ns": Spread::of(&loop_p50).json(),
        "floor_p50_ns": Spread::of(&floor_p50).json(),
        "compute_p50_ns": Spread::of(&compute_p50).json(),
        "law_step_ns": Spread::of(&law_ns).json(),
        "compute_over_law_step": Spread::of(&compute_ratio).json(),
        "compute_over_law_control": Spread::of(&compute_control_ratio).json(),
        "missed_deadlines": Spread::of(&missed).json(),
    })
}

/// The table of [`rounds_summary`] entries latency-report prints.
pub fn rounds_table(summaries: &[Value]) -> String {
    let x = |v: &Value| {
        let g = |k: &str| v[k].as_f64();
        match (g("median"), g("min"), g("max")) {
            (Some(m), Some(lo), Some(hi)) => format!("{m:.2}x [{lo:.2}-{hi:.2}]"),
            _ => "-".to_owned(),
        }
    };
    let us = |v: &Value| {
        v["median"]
            .as_f64()
            .map_or("-".to_owned(), |ns| format!("{:.1}µs", ns / 1e3))
    };
    let mut s = format!(
        "{:<26} {:>6} {:>9} {:>9} {:>20} {:>9} {:>8} {:>20}\n",
        "config (median of rounds)",
        "rounds",
        "loop p50",
        "floor p50",
        "loop/floor [range]",
        "compute",
        "law",
        "compute/law [range]"
    );
    for v in summaries {
        s += &format!(
            "{:<26} {:>6} {:>9} {:>9} {:>20} {:>9} {:>8} {:>20}\n",
            v["label"].as_str().unwrap_or("?"),
            v["rounds"].as_array().map_or(0, Vec::len),
            us(&v["loop_p50_ns"]),
            us(&v["floor_p50_ns"]),
            x(&v["p50_over_floor"]),
            us(&v["compute_p50_ns"]),
            v["law_step_ns"]["median"]
                .as_f64()
                .map_or("-".to_owned(), |ns| format!("{ns:.0}ns")),
            x(&v["compute_over_law_step"]),
        );
    }
    s
}

/// Floors either side of a lockstep round that differ by more than this fraction of the faster
/// one: the VM changed its cross-core mode during the round (on the 2-vCPU EPYC VMs the floor
/// flips between ≈ 0.8 and ≈ 2.5 µs per round trip within seconds), so the round's ratio mixes
/// two machines.
pub const UNSETTLED_FLOOR_CHANGE: f64 = 0.15;

/// `lockstep-throughput`'s rounds: `floors` has one entry more than `loops`, measured in the
/// order floor, loop, floor, loop, …, floor. Round i compares its loop with the **faster** of
/// the floors just before and after it (the conservative choice: a floor that turned slow
/// during the round never flatters the loop). A round whose two floors differ by more than
/// [`UNSETTLED_FLOOR_CHANGE`] is marked unsettled; the medians are over all rounds and, apart,
/// over the settled ones. Non-finite or non-positive rates count as failed rounds (no ratio).
pub fn lockstep_rounds(loops: &[f64], floors: &[f64]) -> Result<Value, String> {
    if floors.len() != loops.len() + 1 {
        return Err(format!(
            "{} loop runs need {} floor runs around them, got {}",
            loops.len(),
            loops.len() + 1,
            floors.len()
        ));
    }
    let ok = |v: f64| v.is_finite() && v > 0.0;
    let num = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    let (mut all, mut settled_ratios) = (Vec::new(), Vec::new());
    let mut per_round = Vec::new();
    for (i, &steps) in loops.iter().enumerate() {
        let (before, after) = (floors[i], floors[i + 1]);
        let (ratio, settled) = if ok(steps) && ok(before) && ok(after) {
            let faster = before.max(after);
            let change = (before - after).abs() / faster;
            (steps / faster, change <= UNSETTLED_FLOOR_CHANGE)
        } else {
            (f64::NAN, false)
        };
        all.push(ratio);
        if settled {
            settled_ratios.push(ratio);
        }
        per_round.push(json!({
            "round": i + 1,
            "steps_per_s": num(steps),
            "floor_before_round_trips_per_s": num(before),
            "floor_after_round_trips_per_s": num(after),
            "steps_over_floor": num(ratio),
            "settled": settled,
        }));
    }
    Ok(json!({
        "rounds": per_round,
        "steps_over_floor": Spread::of(&all).json(),
        "steps_over_floor_settled": Spread::of(&settled_ratios).json(),
        "steps_per_s": Spread::of(loops).json(),
        "floor_round_trips_per_s": Spread::of(floors).json(),
    }))
}

/// Threads that only spin (a machine under load) until dropped: `--busy-loops N` of the
/// harnesses, and the load of the degradation tests.
pub struct BusyLoops {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    threads: Vec<std::thread::JoinHandle<u64>>,
}

impl BusyLoops {
    pub fn start(n: u32) -> BusyLoops {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let threads = (0..n)
            .map(|_| {
                let stop = std::sync::Arc::clone(&stop);
                std::thread::spawn(move || {
                    let mut spins = 0u64;
                    while !stop.load(Ordering::Relaxed) {
                        spins = std::hint::black_box(spins.wrapping_add(1));
                    }
                    spins
                })
            })
            .collect();
        BusyLoops { stop, threads }
    }
}

impl Drop for BusyLoops {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spread_is_the_median_and_range_of_the_finite_values() {
        let s = Spread::of(&[3.0, 1.0, f64::NAN, 2.0]);
        assert_eq!((s.median, s.min, s.max, s.n), (2.0, 1.0, 3.0, 3));
        let s = Spread::of(&[4.0, 1.0, 2.0, 3.0]);
        assert_eq!((s.median, s.min, s.max, s.n), (2.5, 1.0, 4.0, 4));
        let s = Spread::of(&[]);
        assert!(s.median.is_nan() && s.n == 0);
        assert_eq!(s.json()["median"], Value::Null);
    }

    #[test]
    fn rounds_summary_takes_the_median_of_the_per_round_ratios() {
        let l = |p50: f64, c: f64| json!({"rtt_ns": {"p50": p50, "p99": 2.0 * p50}, "compute_ns": {"p50": c}, "missed_deadlines": 1});
        let fl = |p50: f64| json!({"rtt_ns": {"p50": p50, "p99": p50}});
        let law = LawBench {
            step_ns: 100.0,
            control_ns: 50.0,
        };
        let rounds = vec![
            (l(30.0, 200.0), fl(10.0), law),
            (l(12.0, 100.0), fl(10.0), law),
            (l(20.0, 150.0), fl(10.0), law),
            (json!({"error": "diverged"}), fl(10.0), law),
        ];
        let s = rounds_summary("iceoryx2-spin-1ms", &rounds);
        // the failed round has no ratio: the median of 3.0, 1.2, 2.0
        assert_eq!(s["p50_over_floor"]["median"], 2.0);
        assert_eq!(s["p50_over_floor"]["min"], 1.2);
        assert_eq!(s["p50_over_floor"]["max"], 3.0);
        assert_eq!(s["p50_over_floor"]["n"], 3);
        assert_eq!(s["p99_over_floor"]["median"], 4.0);
        assert_eq!(s["compute_over_law_step"]["median"], 1.5);
        assert_eq!(s["compute_over_law_control"]["median"], 3.0);
        assert_eq!(s["rounds"].as_array().unwrap().len(), 4);
        assert_eq!(s["rounds"][3]["error"], "diverged");
        let t = rounds_table(&[s]);
        assert!(
            t.contains("iceoryx2-spin-1ms") && t.contains("2.00x [1.20-3.00]"),
            "{t}"
        );
    }

    #[test]
    fn a_lockstep_round_is_its_loop_against_the_faster_floor_around_it() {
        // floor, loop, floor, loop, floor, loop, floor
        let floors = [1000.0, 1100.0, 400.0, 1000.0];
        let loops = [770.0, 700.0, f64::NAN];
        let v = lockstep_rounds(&loops, &floors).unwrap();
        let r = v["rounds"].as_array().unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(r[0]["steps_over_floor"], 0.7); // 770 / max(1000, 1100)
        assert_eq!(r[0]["settled"], true); // 100 / 1100 ≤ 0.15
        assert_eq!(r[1]["steps_over_floor"], 700.0 / 1100.0);
        assert_eq!(r[1]["settled"], false); // the floor fell to 400 during the round
        assert_eq!(r[2]["steps_over_floor"], Value::Null); // a failed run has no ratio
        assert_eq!(r[2]["settled"], false);
        assert_eq!(v["steps_over_floor"]["n"], 2);
        assert_eq!(
            v["steps_over_floor"]["median"],
            (0.7 + 700.0 / 1100.0) / 2.0
        );
        assert_eq!(v["steps_over_floor"]["min"], 700.0 / 1100.0);
        assert_eq!(v["steps_over_floor_settled"]["n"], 1);
        assert_eq!(v["steps_over_floor_settled"]["median"], 0.7);
        assert!(lockstep_rounds(&[1.0], &[1.0])
            .unwrap_err()
            .contains("2 floor runs"));
    }

    #[test]
    fn the_law_bench_times_the_scenarios_law() {
        let b = law_bench(&crate::scenario_path("ex4_3_1_two_layer_nn"), 3).unwrap();
        assert!(b.step_ns > 0.0 && b.control_ns > 0.0, "{b:?}");
        assert!(law_bench(Path::new("/nonexistent.toml"), 1).is_err());
    }
}
