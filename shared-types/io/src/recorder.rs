//! Records a run: streams trajectory.csv, accumulates the summary statistics, hashes the
//! trajectory digest and keeps a bounded, decimated copy of the trajectory for the plot.
//!
//! The digest is SHA-256 over the little-endian bytes of every sample's t_k, x_k (for the arm
//! q_k then q̇_k) and u_k (τ_k), in sample order: two transports that produce the same
//! trajectory bit for bit produce the same digest.

use crate::plot::{draw_tracking, PlotError};
use serde::Serialize;
use sha2::{Digest, Sha256};
use shared_types::reference::Reference;
use shared_types::sample::MAX_STATE_VALUES;
pub use shared_types::sample::{SampleView, MAX_DIM};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Most points kept for the plot.
pub const MAX_PLOT_POINTS: usize = 20_000;

/// Column layout of a run (all names are `'static`, taken from the plant and controller).
#[derive(Debug, Clone)]
pub struct Layout {
    pub state_names: &'static [&'static str],
    pub output_names: &'static [&'static str],
    pub input_names: &'static [&'static str],
    pub controller_state_names: &'static [&'static str],
}

/// One kept point of the plot series.
#[derive(Debug, Clone, Copy)]
pub struct PlotPoint {
    pub t: f64,
    pub y: [f64; MAX_DIM],
    pub yd: [f64; MAX_DIM],
    pub u: [f64; MAX_DIM],
    pub r_norm: f64,
    pub controller_state: [f64; MAX_STATE_VALUES],
}

/// Identification of a run in summary.json.
#[derive(Debug, Clone)]
pub struct RunInfo {
    pub scenario: String,
    pub plant: String,
    pub controller: String,
    pub transport: String,
    pub period_s: f64,
    pub duration_s: f64,
}

/// The contents of summary.json.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub plant: String,
    pub controller: String,
    pub transport: String,
    pub period_s: f64,
    pub duration_s: f64,
    /// Control steps completed (N for a completed run).
    pub steps: u64,
    /// Samples recorded (N + 1 for a completed run).
    pub samples: u64,
    pub outputs: Vec<String>,
    pub rms_error: Vec<f64>,
    pub rms_error_late: Vec<f64>,
    pub max_abs_error_late: Vec<f64>,
    pub max_abs_torque: Vec<f64>,
    pub controller_state: serde_json::Map<String, serde_json::Value>,
    pub trajectory_digest: String,
    pub ended: String,
    /// Transport-specific additions (e.g. `latency`, `missed_deadlines`).
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// Streams and summarises one run.
pub struct Recorder {
    info: RunInfo,
    layout: Layout,
    reference: Reference,
    late_from: f64,
    csv: Option<BufWriter<File>>,
    digest: Sha256,
    samples: u64,
    sum_sq: [f64; MAX_DIM],
    sum_sq_late: [f64; MAX_DIM],
    n_late: u64,
    max_abs_late: [f64; MAX_DIM],
    max_abs_u: [f64; MAX_DIM],
    last_controller_state: [f64; MAX_STATE_VALUES],
    plot_every: u64,
    plot: Vec<PlotPoint>,
    io_error: Option<std::io::Error>,
}

impl Recorder {
    /// A recorder for a run of `steps` steps. With `csv_path`, trajectory.csv is streamed there.
    pub fn new(
        info: RunInfo,
        layout: Layout,
        reference: Reference,
        steps: u64,
        csv_path: Option<&Path>,
    ) -> std::io::Result<Self> {
        let csv = match csv_path {
            Some(p) => {
                let mut w = BufWriter::with_capacity(1 << 16, File::create(p)?);
                write_header(&mut w, &layout)?;
                Some(w)
            }
            None => None,
        };
        let samples = steps + 1;
        let plot_every = samples.div_ceil(MAX_PLOT_POINTS as u64).max(1);
        let late_from = info.duration_s / 2.0;
        Ok(Self {
            info,
            layout,
            reference,
            late_from,
            csv,
            digest: Sha256::new(),
            samples: 0,
            sum_sq: [0.0; MAX_DIM],
            sum_sq_late: [0.0; MAX_DIM],
            n_late: 0,
            max_abs_late: [0.0; MAX_DIM],
            max_abs_u: [0.0; MAX_DIM],
            last_controller_state: [0.0; MAX_STATE_VALUES],
            plot_every,
            plot: Vec::with_capacity((samples / plot_every + 1) as usize),
            io_error: None,
        })
    }

    /// Records one sample. I/O errors are kept and reported by [`finish`](Self::finish) so that
    /// the loop itself never stops on a full disk without saying so.
    pub fn record(&mut self, s: &SampleView<'_>) {
        let n_y = self.layout.output_names.len();
        let mut yd = [0.0; MAX_DIM];
        let mut e = [0.0; MAX_DIM];
        // Outputs are the first n_y states for every plant of this project (q for the arm).
        for i in 0..n_y {
            yd[i] = self.reference.value(i, 0, s.t);
            e[i] = yd[i] - s.x[i];
        }
        self.digest.update(s.t.to_le_bytes());
        for v in s.x {
            self.digest.update(v.to_le_bytes());
        }
        for v in s.u {
            self.digest.update(v.to_le_bytes());
        }
        let late = s.t >= self.late_from;
        for (i, ei) in e.iter().enumerate().take(n_y) {
            self.sum_sq[i] += ei * ei;
            if late {
                self.sum_sq_late[i] += ei * ei;
                self.max_abs_late[i] = self.max_abs_late[i].max(ei.abs());
            }
        }
        if late {
            self.n_late += 1;
        }
        for (m, v) in self.max_abs_u.iter_mut().zip(s.u) {
            *m = m.max(v.abs());
        }
        let n_c = s.controller_state.len();
        self.last_controller_state[..n_c].copy_from_slice(s.controller_state);
        if self.samples % self.plot_every == 0 {
            let mut p = PlotPoint {
                t: s.t,
                y: [0.0; MAX_DIM],
                yd,
                u: [0.0; MAX_DIM],
                r_norm: s.r_norm,
                controller_state: [0.0; MAX_STATE_VALUES],
            };
            p.y[..n_y].copy_from_slice(&s.x[..n_y]);
            p.u[..s.u.len()].copy_from_slice(s.u);
            p.controller_state[..n_c].copy_from_slice(s.controller_state);
            self.plot.push(p);
        }
        self.samples += 1;
        if let Some(w) = self.csv.as_mut() {
            if self.io_error.is_none() {
                if let Err(err) = write_row(w, s, &yd[..n_y], &e[..n_y]) {
                    self.io_error = Some(err);
                }
            }
        }
    }

    /// Samples recorded so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The decimated trajectory kept for plotting.
    pub fn plot_points(&self) -> &[PlotPoint] {
        &self.plot
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Flushes trajectory.csv and returns the summary.
    pub fn finish(
        &mut self,
        ended: &str,
        extra: serde_json::Map<String, serde_json::Value>,
    ) -> std::io::Result<Summary> {
        if let Some(err) = self.io_error.take() {
            return Err(err);
        }
        if let Some(w) = self.csv.as_mut() {
            w.flush()?;
        }
        let n_y = self.layout.output_names.len();
        let n_u = self.layout.input_names.len();
        let rms = |sum: &[f64; MAX_DIM], n: u64| -> Vec<f64> {
            (0..n_y)
                .map(|i| {
                    if n > 0 {
                        (sum[i] / n as f64).sqrt()
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        Ok(Summary {
            scenario: self.info.scenario.clone(),
            plant: self.info.plant.clone(),
            controller: self.info.controller.clone(),
            transport: self.info.transport.clone(),
            period_s: self.info.period_s,
            duration_s: self.info.duration_s,
            steps: self.samples.saturating_sub(1),
            samples: self.samples,
            outputs: self
                .layout
                .output_names
                .iter()
                .map(|s| s.to_string())
                .collect(),
            rms_error: rms(&self.sum_sq, self.samples),
            rms_error_late: rms(&self.sum_sq_late, self.n_late),
            max_abs_error_late: self.max_abs_late[..n_y].to_vec(),
            max_abs_torque: self.max_abs_u[..n_u].to_vec(),
            controller_state: group_state(
                self.layout.controller_state_names,
                &self.last_controller_state,
            ),
            trajectory_digest: hex(&self.digest.clone().finalize()),
            ended: ended.to_owned(),
            extra,
        })
    }
}

/// Groups `x[1]`, `x[2]` names into an array `x`; other names map to numbers.
fn group_state(names: &[&str], values: &[f64]) -> serde_json::Map<String, serde_json::Value> {
    let mut map = serde_json::Map::new();
    for (name, v) in names.iter().zip(values) {
        match name.split_once('[') {
            Some((base, _)) => {
                let entry = map
                    .entry(base.to_owned())
                    .or_insert_with(|| serde_json::Value::Array(Vec::new()));
                if let serde_json::Value::Array(a) = entry {
                    a.push(serde_json::json!(v));
                }
            }
            None => {
                map.insert((*name).to_owned(), serde_json::json!(v));
            }
        }
    }
    map
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn write_header(w: &mut impl Write, l: &Layout) -> std::io::Result<()> {
    write!(w, "t")?;
    for n in l.state_names {
        write!(w, ",{n}")?;
    }
    for n in l.output_names {
        write!(w, ",{n}_d")?;
    }
    for n in l.output_names {
        write!(w, ",e_{n}")?;
    }
    for n in l.input_names {
        write!(w, ",{n}")?;
    }
    write!(w, ",r_norm")?;
    for n in l.controller_state_names {
        write!(w, ",{n}")?;
    }
    writeln!(w)
}

/// One CSV row. Rust's `{}` for f64 prints the shortest text that parses back to the same
/// bits, so the CSV is exact.
fn write_row(w: &mut impl Write, s: &SampleView<'_>, yd: &[f64], e: &[f64]) -> std::io::Result<()> {
    write!(w, "{}", s.t)?;
    for v in s.x.iter().chain(yd).chain(e).chain(s.u) {
        write!(w, ",{v}")?;
    }
    write!(w, ",{}", s.r_norm)?;
    for v in s.controller_state {
        write!(w, ",{v}")?;
    }
    writeln!(w)
}

/// Writes `summary` as pretty JSON to `path`.
pub fn write_summary(path: &Path, summary: &Summary) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(summary).map_err(std::io::Error::other)?;
    std::fs::write(path, text + "\n")
}

/// Errors of writing a run's outputs.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Where a run writes: trajectory.csv, summary.json, tracking.png.
#[derive(Debug, Clone)]
pub struct OutputPaths {
    pub dir: PathBuf,
}

impl OutputPaths {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }
    pub fn trajectory(&self) -> PathBuf {
        self.dir.join("trajectory.csv")
    }
    pub fn summary(&self) -> PathBuf {
        self.dir.join("summary.json")
    }
    pub fn plot(&self) -> PathBuf {
        self.dir.join("tracking.png")
    }
    /// Creates the directory.
    pub fn create(&self) -> Result<(), OutputError> {
        std::fs::create_dir_all(&self.dir).map_err(|source| OutputError::Io {
            path: self.dir.clone(),
            source,
        })
    }
}

/// Writes summary.json and tracking.png of a finished recorder.
pub fn write_outputs(
    out: &OutputPaths,
    summary: &Summary,
    rec: &Recorder,
) -> Result<(), OutputError> {
    let path = out.summary();
    write_summary(&path, summary).map_err(|source| OutputError::Io { path, source })?;
    let title = format!(
        "{} — {} on {} ({})",
        summary.scenario, summary.controller, summary.plant, summary.transport
    );
    draw_tracking(&out.plot(), &title, rec.layout(), rec.plot_points())?;
    Ok(())
}
