//! `simulate` and `simulate_many`: plant-service's in-process runner
//! ([`plant_service::process::simulate::simulate_observed`], the very function behind
//! `plant-service simulate`) on rayon worker threads with the GIL released, keeping every sample
//! in memory for numpy. The calling thread waits attached only every 100 ms, to report progress
//! and to notice Ctrl-C (the runs then stop at their next sample).

use crate::failure::{guarded, Failure};
use crate::scenario_source::load_scenario;
use crate::test_hooks;
use controller_service::process::initial_state::InitialState;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use plant_service::closed_loop::LoopEnd;
use plant_service::closed_loop::SampleView;
use plant_service::process::simulate::{simulate_from, OutputPaths, SimError};
use plant_service::recorder::Layout;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use shared_types::Scenario;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// One run's samples (row-major: sample k's values at `k * width`).
#[derive(Default)]
struct Samples {
    t: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    r_norm: Vec<f64>,
    controller_state: Vec<f64>,
}

impl Samples {
    /// Room for `rows` samples shaped like `v`, reserved once so that recording never
    /// reallocates; a run too long to keep in memory is refused (an allocation failure would
    /// abort the interpreter).
    fn reserve(&mut self, rows: usize, v: &SampleView<'_>) -> Result<(), Failure> {
        for (buf, width) in [
            (&mut self.t, 1),
            (&mut self.x, v.x.len()),
            (&mut self.u, v.u.len()),
            (&mut self.r_norm, 1),
            (&mut self.controller_state, v.controller_state.len()),
        ] {
            rows.checked_mul(width)
                .and_then(|n| buf.try_reserve_exact(n).ok())
                .ok_or_else(|| {
                    Failure::Input(format!(
                        "{rows} samples do not fit in memory: shorten the run (duration) or use \
                         the command line's trajectory.csv"
                    ))
                })?;
        }
        Ok(())
    }

    fn push(&mut self, v: &SampleView<'_>) {
        self.t.push(v.t);
        self.x.extend_from_slice(v.x);
        self.u.extend_from_slice(v.u);
        self.r_norm.push(v.r_norm);
        self.controller_state.extend_from_slice(v.controller_state);
    }
}

/// A finished run.
struct RawRun {
    summary_json: String,
    end: LoopEnd,
    samples: Samples,
    layout: Layout,
}

/// The Python exception of a run that could not run or write its outputs.
fn sim_failure(e: SimError) -> Failure {
    match e {
        SimError::Build(b) => Failure::Build(b),
        SimError::Output(o) => Failure::Output(o.to_string()),
        SimError::InitialState(i) => Failure::State(i.to_string()),
    }
}

fn run_one(
    scenario: &Scenario,
    initial: Option<&InitialState>,
    out: Option<&PathBuf>,
    cancel: &AtomicBool,
) -> Result<RawRun, Failure> {
    guarded(|| {
        let rows = usize::try_from(scenario.run.steps())
            .unwrap_or(usize::MAX)
            .saturating_add(1);
        let mut s = Samples::default();
        let mut refused = None;
        let out = out.map(OutputPaths::new);
        let run = simulate_from(
            scenario,
            initial,
            out.as_ref(),
            |_| {},
            |v| {
                test_hooks::maybe_panic(test_hooks::SIMULATE);
                if cancel.load(Ordering::Relaxed) {
                    return ControlFlow::Break("interrupted".to_owned());
                }
                if v.k == 0 {
                    if let Err(f) = s.reserve(rows, v) {
                        refused = Some(f);
                        return ControlFlow::Break("refused".to_owned());
                    }
                }
                s.push(v);
                ControlFlow::Continue(())
            },
        )
        .map_err(sim_failure)?;
        if let Some(f) = refused {
            return Err(f);
        }
        let summary_json = serde_json::to_string(&run.summary)
            .map_err(|e| Failure::Output(format!("summary does not serialize: {e}")))?;
        Ok(RawRun {
            summary_json,
            end: run.end,
            samples: s,
            layout: run.layout,
        })
    })
}

/// `_simulate_batch(scenarios, duration, period, outs, workers, progress, initial_state)`: runs
/// every scenario and returns, in order, a dict of arrays per run or the exception of a failed
/// one. `progress` is called with the number of finished runs (from the calling thread).
/// `initial_state`: a controller_state.bin every run starts from (checked against each scenario
/// before anything runs; a refusal raises StateError naming the file and what differs).
#[pyfunction]
#[pyo3(signature = (scenarios, duration=None, period=None, outs=None, workers=None, progress=None, initial_state=None))]
#[allow(clippy::too_many_arguments)] // Python's keyword arguments, each with its default
pub fn _simulate_batch<'py>(
    py: Python<'py>,
    scenarios: Vec<Bound<'py, PyAny>>,
    duration: Option<f64>,
    period: Option<f64>,
    outs: Option<Vec<Option<PathBuf>>>,
    workers: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
    initial_state: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let mut jobs = Vec::with_capacity(scenarios.len());
    for (i, obj) in scenarios.iter().enumerate() {
        let scenario = load_scenario(obj, duration, period).map_err(|f| {
            let e = f.into_pyerr(py);
            let _ = e.value(py).setattr("index", i);
            e
        })?;
        let out = outs.as_ref().and_then(|o| o.get(i).cloned().flatten());
        let initial = match &initial_state {
            Some(f) => Some(InitialState::load(f, &scenario).map_err(|e| {
                let e = Failure::State(e.to_string()).into_pyerr(py);
                let _ = e.value(py).setattr("index", i);
                e
            })?),
            None => None,
        };
        jobs.push((scenario, initial, out));
    }
    if workers == Some(0) {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "workers is a number of threads >= 1 (or None: one per core)",
        ));
    }
    // One run (simulate) needs no pool: it runs on the waiting thread's one helper.
    let pool = if jobs.len() > 1 && workers != Some(1) {
        Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(workers.unwrap_or(0))
                .thread_name(|i| format!("nncontrol-{i}"))
                .build()
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
        )
    } else {
        None
    };
    let cancel = AtomicBool::new(false);
    let finished = AtomicUsize::new(0);
    let all_done = (Mutex::new(false), Condvar::new());
    let mut raised: Option<PyErr> = None;
    let results = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let one = |(s, initial, out): &(Scenario, Option<InitialState>, Option<PathBuf>)| {
                let r = run_one(s, initial.as_ref(), out.as_ref(), &cancel);
                finished.fetch_add(1, Ordering::Relaxed);
                r
            };
            let r: Vec<Result<RawRun, Failure>> = match &pool {
                Some(pool) => pool.install(|| jobs.par_iter().map(one).collect()),
                None => jobs.iter().map(one).collect(),
            };
            let (lock, cvar) = &all_done;
            *lock.lock().unwrap_or_else(|p| p.into_inner()) = true;
            cvar.notify_all();
            r
        });
        let mut reported = usize::MAX;
        loop {
            let done = py.detach(|| {
                let (lock, cvar) = &all_done;
                let guard = lock.lock().unwrap_or_else(|p| p.into_inner());
                let (guard, _) = cvar
                    .wait_timeout_while(guard, Duration::from_millis(100), |done| !*done)
                    .unwrap_or_else(|p| p.into_inner());
                *guard
            });
            let n = finished.load(Ordering::Relaxed);
            if let (Some(cb), None) = (&progress, &raised) {
                if n != reported {
                    reported = n;
                    if let Err(e) = cb.call1((n,)) {
                        cancel.store(true, Ordering::Relaxed);
                        raised = Some(e);
                    }
                }
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
            if done {
                break;
            }
        }
        py.detach(|| worker.join())
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let results = results.map_err(|_| {
        Failure::Panic("a simulate worker thread panicked".to_owned()).into_pyerr(py)
    })?;
    let list = PyList::empty(py);
    for r in results {
        match r {
            Ok(run) => list.append(to_python(py, run)?)?,
            Err(f) => list.append(f.into_pyerr(py).into_value(py))?,
        }
    }
    Ok(list)
}

/// `v` (row-major) as a (rows, cols) array, without a copy.
fn matrix<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = Array2::from_shape_vec((rows, cols), v)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

fn to_python<'py>(py: Python<'py>, run: RawRun) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let s = run.samples;
    let rows = s.t.len();
    d.set_item("summary_json", run.summary_json)?;
    d.set_item("t", s.t.into_pyarray(py))?;
    let names = &run.layout;
    d.set_item("x", matrix(py, s.x, rows, names.state_names.len())?)?;
    d.set_item("u", matrix(py, s.u, rows, names.input_names.len())?)?;
    d.set_item("r_norm", s.r_norm.into_pyarray(py))?;
    // The runner reports at most MAX_STATE_VALUES controller values per sample.
    let cs_names = &names.controller_state_names[..names
        .controller_state_names
        .len()
        .min(controller_service::MAX_STATE_VALUES)];
    d.set_item(
        "controller_state",
        matrix(py, s.controller_state, rows, cs_names.len())?,
    )?;
    d.set_item("state_names", names.state_names.to_vec())?;
    d.set_item("input_names", names.input_names.to_vec())?;
    d.set_item("output_names", names.output_names.to_vec())?;
    d.set_item("controller_state_names", cs_names.to_vec())?;
    match run.end {
        LoopEnd::Diverged(div) => {
            let e = Failure::Diverged {
                k: Some(div.k),
                t: div.t,
                signal: div.signal,
                value: div.value,
            };
            d.set_item("diverged", e.into_pyerr(py).into_value(py))?;
        }
        _ => d.set_item("diverged", py.None())?,
    }
    Ok(d)
}

/// `_time_rust_simulate(scenario, duration=None) -> seconds`: the wall time of plant-service's
/// `simulate(&scenario, None, ..)` alone (no samples kept, no Python), measured in Rust with
/// the GIL released: the reference the benchmark compares `simulate` with in one process.
#[pyfunction]
#[pyo3(signature = (scenario, duration=None))]
pub fn _time_rust_simulate(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    duration: Option<f64>,
) -> PyResult<f64> {
    let s = load_scenario(scenario, duration, None).map_err(|f| f.into_pyerr(py))?;
    py.detach(|| {
        guarded(|| {
            let started = std::time::Instant::now();
            plant_service::process::simulate::simulate(&s, None, |_| {}).map_err(sim_failure)?;
            Ok(started.elapsed().as_secs_f64())
        })
    })
    .map_err(|f| f.into_pyerr(py))
}
