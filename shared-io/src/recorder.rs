//! Records a run: streams trajectory.csv, accumulates the summary statistics, hashes the
//! trajectory digest and keeps a bounded, decimated copy of the trajectory for the plot.
//!
//! The digest is SHA-256 over the little-endian bytes of every sample's t_k, x_k (for the arm
//! q_k then q̇_k) and u_k (τ_k), in sample order: two transports that produce the same
//! trajectory bit for bit produce the same digest.
//!
//! The digest and every statistic cover every recorded sample, also when trajectory.csv is
//! decimated ([`OutputPaths::record_every`]: only every N-th row, and the last, is written).
//! A non-finite value never hides in a statistic: maxima propagate NaN (serialized as `null`)
//! and `non_finite_samples` counts the samples that had one (the runners stop before recording
//! such a sample, so it is 0 for every run they produce).

use crate::plot::{
    book_figure, draw_figure, draw_identifier, draw_tracking, PlotError, TrackingFigure,
};
pub use crate::series::{Layout, PlotPoint};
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
    /// Samples with a non-finite state, input, error or controller value (0 unless a runner
    /// recorded one).
    pub non_finite_samples: u64,
    /// trajectory.csv holds every `csv_every`-th sample and the last (1: every sample).
    pub csv_every: u64,
    /// The outcome of each output file written beside summary.json (`trajectory.csv`,
    /// `tracking.png`, …): `"written"` or `"failed: <why>"`. summary.json is written last, so
    /// every outcome is final.
    pub files: serde_json::Map<String, serde_json::Value>,
    pub ended: String,
    /// Table 6.3.1 runs only (the controller reports `I` and `g_hat`): how often the NN
    /// controller u_c was in control and how low ĝ went.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub indicator: Option<IndicatorSummary>,
    /// Transport-specific additions (e.g. `latency`, `missed_deadlines`).
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// The prefix of `ended` when an output could not be written (exit code 1).
pub const OUTPUT_ERROR: &str = "output error: ";

impl Summary {
    /// Records that `file` was written.
    pub fn output_written(&mut self, file: &str) {
        self.files.insert(file.to_owned(), "written".into());
    }

    /// Records that `file` could not be written, and makes `ended` say so: a run whose outputs
    /// are incomplete never reads as completed (the process exits 1 with it). The run's own
    /// ending, if it was not a completion, is kept after it.
    pub fn output_failed(&mut self, file: &str, error: &dyn std::fmt::Display) {
        self.files
            .insert(file.to_owned(), format!("failed: {error}").into());
        if self.ended.starts_with(OUTPUT_ERROR) {
            return;
        }
        self.ended = if self.ended == "completed" {
            format!("{OUTPUT_ERROR}{error}")
        } else {
            format!("{OUTPUT_ERROR}{error} (the run itself: {})", self.ended)
        };
    }
}

/// The indicator statistics of a Table 6.3.1 run (eq. 6.3.18: I = 1 when ĝ ≥ g_low and
/// |u_c| ≤ s), over every sample like every other statistic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IndicatorSummary {
    /// Fraction of all samples with I = 1.
    pub indicator_on_fraction: f64,
    /// Fraction of the samples with t_k ≥ 1 (s, or the model's time unit) with I = 1; `null`
    /// for a run shorter than that.
    pub indicator_on_fraction_after_1s: Option<f64>,
    /// Smallest ĝ over all samples.
    pub g_hat_min: f64,
    /// Smallest ĝ over the samples with t_k ≥ 1; `null` for a shorter run.
    pub g_hat_min_after_1s: Option<f64>,
}

/// Start of the "after the first second" window of [`IndicatorSummary`] (Ex 6.3.1's claim:
/// "almost perfect tracking is obtained in less than one second").
pub const INDICATOR_SETTLE_TIME: f64 = 1.0;

/// Running sums behind [`IndicatorSummary`].
#[derive(Debug, Clone, Copy)]
struct IndicatorStats {
    indicator_index: usize,
    g_hat_index: usize,
    on: u64,
    on_after: u64,
    samples_after: u64,
    g_hat_min: f64,
    g_hat_min_after: f64,
}

impl IndicatorStats {
    /// Present when the controller's state values include `I` and `g_hat` (Table 6.3.1).
    fn for_layout(names: &[&str]) -> Option<Self> {
        let find = |name: &str| names.iter().position(|n| *n == name);
        Some(Self {
            indicator_index: find("I")?,
            g_hat_index: find("g_hat")?,
            on: 0,
            on_after: 0,
            samples_after: 0,
            g_hat_min: f64::INFINITY,
            g_hat_min_after: f64::INFINITY,
        })
    }

    #[inline]
    fn record(&mut self, t: f64, state: &[f64]) {
        let (Some(&i), Some(&g)) = (state.get(self.indicator_index), state.get(self.g_hat_index))
        else {
            return;
        };
        let on = u64::from(i == 1.0);
        self.on += on;
        self.g_hat_min = min_nan(self.g_hat_min, g);
        if t >= INDICATOR_SETTLE_TIME {
            self.on_after += on;
            self.samples_after += 1;
            self.g_hat_min_after = min_nan(self.g_hat_min_after, g);
        }
    }

    fn summary(&self, samples: u64) -> IndicatorSummary {
        let fraction = |on: u64, n: u64| (n > 0).then(|| on as f64 / n as f64);
        let after = self.samples_after > 0;
        IndicatorSummary {
            indicator_on_fraction: fraction(self.on, samples).unwrap_or(0.0),
            indicator_on_fraction_after_1s: fraction(self.on_after, self.samples_after),
            g_hat_min: self.g_hat_min,
            g_hat_min_after_1s: after.then_some(self.g_hat_min_after),
        }
    }
}

/// Streams and summarises one run.
pub struct Recorder {
    info: RunInfo,
    layout: Layout,
    reference: Reference,
    late_from: f64,
    csv: Option<BufWriter<File>>,
    /// An earlier run's trajectory.csv, moved aside, removed when the run is finished.
    replaced: crate::replace::Replaced,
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
    /// The first failed write (of trajectory.csv or the MCAP log): nothing is written after it.
    io_error: Option<WriteFailure>,
    /// trajectory.csv's path, to name it in a failure.
    csv_path: Option<PathBuf>,
    /// summary.json's space, taken when the run starts (see [`SummarySlot`]).
    summary_slot: std::sync::Mutex<Option<SummarySlot>>,
    /// Samples of a complete run (N + 1).
    expected_samples: u64,
    csv_every: u64,
    non_finite: u64,
    indicator: Option<IndicatorStats>,
    /// `--mcap FILE`: the recorded samples (and latency rows) as an MCAP log as well.
    mcap: Option<crate::mcap_log::McapLog>,
}

/// min that propagates NaN (see [`max_nan`]).
#[inline]
fn min_nan(m: f64, v: f64) -> f64 {
    if m.is_nan() || v.is_nan() {
        f64::NAN
    } else {
        m.min(v)
    }
}

/// max that propagates NaN (f64::max would drop it and hide a divergence).
#[inline]
fn max_nan(m: f64, v: f64) -> f64 {
    if m.is_nan() || v.is_nan() {
        f64::NAN
    } else {
        m.max(v)
    }
}

/// Every how many samples the figure keeps one, and how many points it keeps, for a run of
/// `steps` steps (at most [`MAX_PLOT_POINTS`] + 1).
fn plot_points(steps: u64) -> (u64, usize) {
    let samples = steps.saturating_add(1);
    let every = samples.div_ceil(MAX_PLOT_POINTS as u64).max(1);
    (every, (samples / every + 1) as usize)
}

/// The figure's buffer of a run, written once when it is made so that its pages are faulted in
/// then and not one by one while recording (about one page fault every five steps otherwise;
/// up to 12 MB, some milliseconds on a VM). A process that learns the run's length only from its
/// first sample — the controller, from the plant's first state — makes it before the run for the
/// length it expects ([`Recorder::made_in_run`]), so that the first step does not wait for it.
pub struct PlotBuffer(Vec<PlotPoint>);

impl PlotBuffer {
    /// A buffer for a run of `steps` steps, its memory touched.
    pub fn for_steps(steps: u64) -> Self {
        let (_, points) = plot_points(steps);
        let mut plot = Vec::with_capacity(points);
        plot.resize(points, PlotPoint::default());
        plot.clear();
        Self(plot)
    }
}

impl Recorder {
    /// A recorder for a run of `steps` steps. With `csv_path`, trajectory.csv is streamed there
    /// (an earlier file there is truncated: this is made before the run).
    pub fn new(
        info: RunInfo,
        layout: Layout,
        reference: Reference,
        steps: u64,
        csv_path: Option<&Path>,
    ) -> std::io::Result<Self> {
        let open = |p: &Path| Ok((File::create(p)?, crate::replace::Replaced::none()));
        Self::build(info, layout, reference, steps, csv_path, open, None)
    }

    /// [`Recorder::new`] for a process that makes its recorder once the run has started (the
    /// controller, at the plant's first state, which says how long the run is): with the
    /// figure's buffer made beforehand (replaced if it is too small for `steps`), and an
    /// earlier run's trajectory.csv at `csv_path` moved aside and removed after the run
    /// instead of truncated now (`.trajectory.csv.previous-<pid>`).
    pub fn made_in_run(
        info: RunInfo,
        layout: Layout,
        reference: Reference,
        steps: u64,
        csv_path: Option<&Path>,
        plot: PlotBuffer,
    ) -> std::io::Result<Self> {
        let open = crate::replace::create_replacing;
        Self::build(info, layout, reference, steps, csv_path, open, Some(plot))
    }

    /// `open` creates trajectory.csv (truncating or replacing an earlier one); `plot` is the
    /// figure buffer made beforehand, if any.
    fn build(
        info: RunInfo,
        layout: Layout,
        reference: Reference,
        steps: u64,
        csv_path: Option<&Path>,
        open: impl FnOnce(&Path) -> std::io::Result<(File, crate::replace::Replaced)>,
        plot: Option<PlotBuffer>,
    ) -> std::io::Result<Self> {
        let (csv, replaced) = match csv_path {
            Some(p) => {
                let (file, replaced) = open(p)?;
                let mut w = BufWriter::with_capacity(1 << 16, file);
                write_header(&mut w, &layout)?;
                (Some(w), replaced)
            }
            None => (None, crate::replace::Replaced::none()),
        };
        let (plot_every, points) = plot_points(steps);
        let late_from = info.duration_s / 2.0;
        let indicator = IndicatorStats::for_layout(layout.controller_state_names);
        let plot = match plot {
            Some(PlotBuffer(p)) if p.capacity() >= points => p,
            _ => PlotBuffer::for_steps(steps).0,
        };
        Ok(Self {
            info,
            layout,
            reference,
            late_from,
            csv,
            replaced,
            digest: Sha256::new(),
            samples: 0,
            sum_sq: [0.0; MAX_DIM],
            sum_sq_late: [0.0; MAX_DIM],
            n_late: 0,
            max_abs_late: [0.0; MAX_DIM],
            max_abs_u: [0.0; MAX_DIM],
            last_controller_state: [0.0; MAX_STATE_VALUES],
            plot_every,
            plot,
            io_error: None,
            csv_path: csv_path.map(Path::to_path_buf),
            summary_slot: std::sync::Mutex::new(
                csv_path.and_then(|p| SummarySlot::reserve(&p.with_file_name("summary.json"))),
            ),
            expected_samples: steps.saturating_add(1),
            csv_every: 1,
            non_finite: 0,
            indicator,
            mcap: None,
        })
    }

    /// Also writes every sample trajectory.csv gets to an MCAP log at `path`
    /// ([`crate::mcap_log`]); `latency` adds the realtime latency channel.
    pub fn with_mcap(
        mut self,
        path: Option<&Path>,
        latency: bool,
    ) -> Result<Self, crate::mcap_log::McapError> {
        let Some(path) = path else {
            return Ok(self);
        };
        let l = &self.layout;
        let mut trajectory = vec!["t".to_owned()];
        trajectory.extend(l.state_names.iter().map(|n| (*n).to_owned()));
        trajectory.extend(l.output_names.iter().map(|n| format!("{n}_d")));
        trajectory.extend(l.output_names.iter().map(|n| format!("e_{n}")));
        trajectory.extend(l.input_names.iter().map(|n| (*n).to_owned()));
        let columns = crate::mcap_log::McapColumns {
            trajectory,
            controller: l
                .controller_state_names
                .iter()
                .map(|n| (*n).to_owned())
                .collect(),
        };
        let i = &self.info;
        let run = [
            ("scenario", i.scenario.clone()),
            ("plant", i.plant.clone()),
            ("controller", i.controller.clone()),
            ("transport", i.transport.clone()),
            ("period_s", format!("{:?}", i.period_s)),
            ("duration_s", format!("{:?}", i.duration_s)),
        ];
        self.mcap = Some(crate::mcap_log::McapLog::create(
            path, columns, latency, &run,
        )?);
        Ok(self)
    }

    /// Writes latency.csv's row of step `k` to the MCAP log's `/latency` channel (if any).
    pub fn record_latency(
        &mut self,
        k: u64,
        rtt_ns: Option<u64>,
        compute_ns: Option<u64>,
        lateness_ns: u64,
    ) {
        let t = k as f64 * self.info.period_s;
        if let (Some(m), None) = (self.mcap.as_mut(), self.io_error.as_ref()) {
            if let Err(e) = m.write_latency(k, t, rtt_ns, compute_ns, lateness_ns) {
                self.io_error = Some(WriteFailure::mcap(&e));
            }
        }
    }

    /// Writes only every `n`-th sample (and the last) to trajectory.csv; the digest and the
    /// statistics still cover every sample. `n = 0` is taken as 1.
    pub fn with_csv_every(mut self, n: u64) -> Self {
        self.csv_every = n.max(1);
        self
    }

    /// Records one sample. The first failed write is kept ([`write_failure`](Self::write_failure):
    /// the runners stop there) and reported in the summary by [`finish`](Self::finish); nothing is
    /// written after it.
    pub fn record(&mut self, s: &SampleView<'_>) {
        let index = self.samples;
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
        let mut finite =
            s.x.iter()
                .chain(s.u)
                .chain(s.controller_state)
                .all(|v| v.is_finite());
        for (i, ei) in e.iter().enumerate().take(n_y) {
            finite &= ei.is_finite();
            self.sum_sq[i] += ei * ei;
            if late {
                self.sum_sq_late[i] += ei * ei;
                self.max_abs_late[i] = max_nan(self.max_abs_late[i], ei.abs());
            }
        }
        if !finite {
            self.non_finite += 1;
        }
        if late {
            self.n_late += 1;
        }
        for (m, v) in self.max_abs_u.iter_mut().zip(s.u) {
            *m = max_nan(*m, v.abs());
        }
        if let Some(stats) = self.indicator.as_mut() {
            stats.record(s.t, s.controller_state);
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
        let write = index % self.csv_every == 0 || index + 1 >= self.expected_samples;
        if let (true, Some(w)) = (write, self.csv.as_mut()) {
            if self.io_error.is_none() {
                if let Err(err) = write_row(w, s, &yd[..n_y], &e[..n_y]) {
                    self.io_error = Some(WriteFailure::csv(self.csv_path.as_deref(), err));
                }
            }
        }
        if let (true, Some(m)) = (write, self.mcap.as_mut()) {
            if self.io_error.is_none() {
                let values = s.x.iter().chain(&yd[..n_y]).chain(&e[..n_y]).chain(s.u);
                if let Err(err) =
                    m.write_sample(index, s.t, values.copied(), s.r_norm, s.controller_state)
                {
                    self.io_error = Some(WriteFailure::mcap(&err));
                }
            }
        }
    }

    /// The first write that failed (a full disk, a file size limit), if any: a runner stops the
    /// run there ("output error: …") instead of going on without its outputs.
    pub fn write_failure(&self) -> Option<&WriteFailure> {
        self.io_error.as_ref()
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

    /// Flushes trajectory.csv and the MCAP log and returns the summary. A write that failed,
    /// during the run or in this flush, is in the summary: `files` says `failed: …` and `ended`
    /// `output error: …` (see [`Summary::output_failed`]); the process then exits 1.
    pub fn finish(
        &mut self,
        ended: &str,
        extra: serde_json::Map<String, serde_json::Value>,
    ) -> std::io::Result<Summary> {
        if self.io_error.is_none() {
            if let Some(w) = self.csv.as_mut() {
                if let Err(err) = w.flush() {
                    self.io_error = Some(WriteFailure::csv(self.csv_path.as_deref(), err));
                }
            }
        }
        self.replaced.remove();
        if self.io_error.is_none() {
            if let Some(m) = self.mcap.as_mut() {
                if let Err(err) = m.finish() {
                    self.io_error = Some(WriteFailure::mcap(&err));
                }
            }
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
            non_finite_samples: self.non_finite,
            csv_every: self.csv_every,
            files: serde_json::Map::new(),
            ended: ended.to_owned(),
            indicator: self.indicator.map(|stats| stats.summary(self.samples)),
            extra,
        })
        .map(|mut summary| {
            if let Some(f) = &self.io_error {
                summary.output_failed(&f.file, &f.message);
            }
            summary
        })
    }
}

/// A write of a run's streamed outputs that failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriteFailure {
    /// The file as summary.json's `files` names it (`trajectory.csv`, the MCAP log's path).
    pub file: String,
    /// `cannot write <path>: <the OS's reason>`, e.g. `… No space left on device (os error 28)`.
    pub message: String,
    /// The OS error's kind.
    pub kind: std::io::ErrorKind,
}

impl WriteFailure {
    fn csv(path: Option<&Path>, err: std::io::Error) -> Self {
        let shown = path.map_or_else(|| "trajectory.csv".into(), |p| p.display().to_string());
        Self {
            file: "trajectory.csv".to_owned(),
            message: format!("cannot write {shown}: {err}"),
            kind: err.kind(),
        }
    }

    fn mcap(err: &crate::mcap_log::McapError) -> Self {
        Self {
            file: err.path.display().to_string(),
            message: err.to_string(),
            kind: std::io::ErrorKind::Other,
        }
    }
}

impl std::fmt::Display for WriteFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// summary.json's space, taken when a run starts: its temporary file (as [`write_atomically`]
/// names it), with [`SUMMARY_RESERVE`] bytes allocated. A disk that fills during the run then
/// still takes the summary that says so: it is written into space the file already holds,
/// truncated to its length, synced and renamed over summary.json.
struct SummarySlot {
    tmp: PathBuf,
    file: File,
}

/// Bytes reserved for summary.json (a summary is a few KiB).
const SUMMARY_RESERVE: usize = 256 * 1024;

impl SummarySlot {
    /// `None` if the space cannot be taken (the summary is then written the ordinary way).
    fn reserve(summary: &Path) -> Option<Self> {
        let tmp = temporary_sibling(summary);
        let reserved = (|| {
            let file = File::create(&tmp)?;
            let zeros = vec![0u8; SUMMARY_RESERVE];
            (&file).write_all(&zeros)?;
            Ok::<_, std::io::Error>(file)
        })();
        match reserved {
            Ok(file) => Some(Self { tmp, file }),
            Err(e) => {
                tracing::debug!("no reserved space for {}: {e}", summary.display());
                let _ = std::fs::remove_file(&tmp);
                None
            }
        }
    }

    /// Writes `bytes` as `path` (the summary this slot was reserved for).
    fn write(self, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
        use std::os::unix::fs::FileExt;
        let written = (|| {
            self.file.write_all_at(bytes, 0)?;
            self.file.set_len(bytes.len() as u64)?;
            self.file.sync_all()?;
            std::fs::rename(&self.tmp, path)
        })();
        if written.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        written
    }
}

impl Drop for SummarySlot {
    fn drop(&mut self) {
        // renamed away when used; removed when the run wrote no summary
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// The temporary file beside `path` that [`write_atomically`] writes first.
fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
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
    use crate::csv_float::write_f64;
    write_f64(w, s.t)?;
    for &v in s.x.iter().chain(yd).chain(e).chain(s.u) {
        w.write_all(b",")?;
        write_f64(w, v)?;
    }
    w.write_all(b",")?;
    write_f64(w, s.r_norm)?;
    for &v in s.controller_state {
        w.write_all(b",")?;
        write_f64(w, v)?;
    }
    w.write_all(b"\n")
}

/// Writes `summary` as pretty JSON to `path`, atomically: into a temporary file in the same
/// directory, synced, then renamed over `path`. A failure (a full disk) leaves no partial or
/// empty summary.json, only the one before if there was one.
pub fn write_summary(path: &Path, summary: &Summary) -> std::io::Result<()> {
    write_summary_into(path, summary, None)
}

/// [`write_summary`], into the space `slot` holds if it was reserved for `path`.
fn write_summary_into(
    path: &Path,
    summary: &Summary,
    slot: Option<SummarySlot>,
) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(summary).map_err(std::io::Error::other)? + "\n";
    match slot {
        Some(slot) if slot.tmp == temporary_sibling(path) => slot.write(path, text.as_bytes()),
        _ => write_atomically(path, text.as_bytes()),
    }
}

/// Writes `bytes` to `path` through a temporary sibling and a rename (same file system, so the
/// rename is atomic); the temporary file is removed on any failure.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temporary_sibling(path);
    let written = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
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
    #[error(transparent)]
    Mcap(#[from] crate::mcap_log::McapError),
    /// A streamed output (trajectory.csv, the MCAP log) stopped being written during the run.
    #[error("{0}")]
    Write(WriteFailure),
}

/// Where a run writes: trajectory.csv, summary.json, tracking.png.
#[derive(Debug, Clone)]
pub struct OutputPaths {
    pub dir: PathBuf,
    /// trajectory.csv keeps every `record_every`-th sample and the last (default 1: all).
    pub record_every: u64,
    /// `--mcap FILE`: the same samples as an MCAP log ([`crate::mcap_log`]).
    pub mcap: Option<PathBuf>,
}

impl OutputPaths {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            record_every: 1,
            mcap: None,
        }
    }
    /// Also writes the run as an MCAP log to `path` (see [`Recorder::with_mcap`]).
    pub fn with_mcap(mut self, path: Option<PathBuf>) -> Self {
        self.mcap = path;
        self
    }
    /// Decimates trajectory.csv to every `n`-th sample (and the last); see [`Recorder::with_csv_every`].
    pub fn with_record_every(mut self, n: u64) -> Self {
        self.record_every = n.max(1);
        self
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

/// Writes tracking.png, then summary.json, of a finished recorder (the book's figure layout for
/// the plants [`book_figure`] names, the four tracking panels otherwise).
///
/// summary.json comes last, atomically, with the outcome of every output in `files`
/// (trajectory.csv and the MCAP log were flushed by [`Recorder::finish`]; a caller records its
/// own files with [`Summary::output_written`] / [`Summary::output_failed`] first). If the
/// figure cannot be drawn, `ended` says so and the figure's error is returned after the
/// summary is written, so the summary and the exit code (1) agree.
pub fn write_outputs(
    out: &OutputPaths,
    summary: &mut Summary,
    rec: &Recorder,
) -> Result<(), OutputError> {
    // a failed one was recorded by `Recorder::finish`
    let mut written = |file: String| {
        if !summary.files.contains_key(&file) {
            summary.output_written(&file);
        }
    };
    if rec.csv.is_some() {
        written("trajectory.csv".to_owned());
    }
    if let Some(m) = &out.mcap {
        written(m.display().to_string());
    }
    let figure = draw_outputs_figure(out, summary, rec);
    match &figure {
        Ok(()) => summary.output_written("tracking.png"),
        Err(e) => summary.output_failed("tracking.png", e),
    }
    let path = out.summary();
    let slot = rec.summary_slot.lock().ok().and_then(|mut s| s.take());
    write_summary_into(&path, summary, slot).map_err(|source| OutputError::Io { path, source })?;
    figure.map_err(OutputError::from)?;
    match rec.write_failure() {
        Some(f) => Err(OutputError::Write(f.clone())),
        None => Ok(()),
    }
}

fn draw_outputs_figure(
    out: &OutputPaths,
    summary: &Summary,
    rec: &Recorder,
) -> Result<(), PlotError> {
    let title = format!(
        "{} — {} on {} ({})",
        summary.scenario, summary.controller, summary.plant, summary.transport
    );
    match book_figure(&summary.plant) {
        Some(panels) => draw_figure(&out.plot(), &title, panels, rec.layout(), rec.plot_points()),
        // Table 9.3.1: x against x̂ and x̃ (nothing is tracked).
        None if summary.controller == "discrete_identifier" => {
            draw_identifier(&out.plot(), &title, rec.layout(), rec.plot_points())
        }
        None => draw_tracking(
            &out.plot(),
            &title,
            rec.layout(),
            rec.plot_points(),
            TrackingFigure::of(&summary.plant, &summary.controller),
        ),
    }
}

/// Default limit of a run's estimated output (trajectory.csv, latency.csv, the controller's
/// record): 2 GiB. Beyond it a run is refused unless decimated (`--record-every N`) or allowed
/// (`--allow-large-output`).
pub const DEFAULT_OUTPUT_LIMIT_BYTES: u64 = 2 << 30;
/// Estimated bytes per CSV value (shortest round-trip f64, sign, exponent and comma).
pub const CSV_BYTES_PER_VALUE: u64 = 22;

/// Estimated size of a trajectory.csv with `columns` columns for `samples` samples, keeping
/// every `every`-th row (and the last) plus the header.
pub fn estimate_csv_bytes(columns: u64, samples: u64, every: u64) -> u64 {
    let rows = samples.div_ceil(every.max(1)).saturating_add(2);
    rows.saturating_mul(columns)
        .saturating_mul(CSV_BYTES_PER_VALUE)
}

/// Why a run's outputs are refused before it starts.
#[derive(Debug, thiserror::Error)]
pub enum OutputSizeError {
    #[error(
        "the run would write about {} of output to {dir} ({samples} samples), above the limit of {}: \
         decimate trajectory.csv with --record-every N (e.g. --record-every {suggest}) or pass \
         --allow-large-output",
        human_bytes(*estimated), human_bytes(*limit)
    )]
    TooLarge {
        dir: PathBuf,
        estimated: u64,
        limit: u64,
        samples: u64,
        suggest: u64,
    },
    #[error(
        "the run would write about {} of output to {dir}, but only {} are free there: \
         decimate trajectory.csv with --record-every N or free disk space",
        human_bytes(*estimated), human_bytes(*available)
    )]
    NoSpace {
        dir: PathBuf,
        estimated: u64,
        available: u64,
    },
}

/// `1.5 GiB`, `20.0 MiB`, `512 B`.
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 5] = ["KiB", "MiB", "GiB", "TiB", "PiB"];
    if b < 1024 {
        return format!("{b} B");
    }
    let mut v = b as f64 / 1024.0;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    format!("{v:.1} {}", UNITS[unit])
}

/// Checks a run's estimated output before it starts: refused above `limit` unless
/// `allow_large`, and always refused if the file system of `dir` (or of its nearest existing
/// ancestor) has less free space than the estimate. A file system whose free space cannot be
/// read is not refused (the recorder still reports a write error).
pub fn check_output_size(
    dir: &Path,
    estimated: u64,
    samples: u64,
    limit: u64,
    allow_large: bool,
) -> Result<(), OutputSizeError> {
    if estimated > limit && !allow_large {
        return Err(OutputSizeError::TooLarge {
            dir: dir.to_path_buf(),
            estimated,
            limit,
            samples,
            suggest: estimated.div_ceil(limit.max(1)).max(2),
        });
    }
    if let Ok(available) = available_bytes(dir) {
        if estimated > available {
            return Err(OutputSizeError::NoSpace {
                dir: dir.to_path_buf(),
                estimated,
                available,
            });
        }
    }
    Ok(())
}

/// Bytes available to an unprivileged user on the file system holding `path` (or its nearest
/// existing ancestor), from statvfs(3).
pub fn available_bytes(path: &Path) -> std::io::Result<u64> {
    use std::os::unix::ffi::OsStrExt;
    let mut p = if path.as_os_str().is_empty() {
        Path::new(".")
    } else {
        path
    };
    while !p.exists() {
        p = match p.parent() {
            Some(q) if !q.as_os_str().is_empty() => q,
            _ => Path::new("."),
        };
        if p == Path::new(".") {
            break;
        }
    }
    let c = std::ffi::CString::new(p.as_os_str().as_bytes())
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    let mut st = std::mem::MaybeUninit::<libc::statvfs>::zeroed();
    // SAFETY: `c` is a NUL-terminated path that outlives the call, and `st` points to writable
    // memory of the size and alignment of `struct statvfs`, which statvfs fills on success; it
    // is read only after a return value of 0.
    let rc = unsafe { libc::statvfs(c.as_ptr(), st.as_mut_ptr()) };
    if rc != 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: statvfs returned 0, so it initialised the whole struct (and it was zeroed before).
    let st = unsafe { st.assume_init() };
    // fsblkcnt_t and c_ulong are 32 bits wide on some targets.
    #[allow(clippy::unnecessary_cast)]
    let (blocks, block_size) = (st.f_bavail as u64, st.f_frsize as u64);
    Ok(blocks.saturating_mul(block_size))
}
