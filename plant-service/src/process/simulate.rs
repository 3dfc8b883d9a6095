//! `simulate`: the closed loop in one process, with outputs.

use crate::closed_loop::{run_in_process, LoopEnd};
use crate::from_scenario::{build_controller, build_plant};
use crate::process::figures::FamilyFigures;
use controller_service::process::initial_state::{
    write_state_file, InitialState, InitialStateError, STATE_FILE_NAME,
};
use shared_io::recorder::{Layout, Recorder, RunInfo, Summary};
use shared_types::reference::Reference;
use shared_types::Scenario;
use std::ops::ControlFlow;
use std::path::Path;

pub use shared_io::recorder::OutputError;

/// Why a run with outputs failed.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scenario's controller cannot be built.
    #[error("cannot build the controller: {0}")]
    Build(#[from] controller_service::BuildError),
    /// The recorder's: a path that cannot be written, or the plot.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The `--initial-state` file does not fit this controller.
    #[error(transparent)]
    InitialState(#[from] InitialStateError),
}
pub use shared_io::recorder::{write_outputs, OutputPaths};

/// The run identification of `scenario` over `transport`.
pub fn run_info(scenario: &Scenario, transport: &str) -> RunInfo {
    RunInfo {
        scenario: scenario.name.clone(),
        plant: scenario.plant.kind().to_owned(),
        controller: scenario.controller.kind().to_owned(),
        transport: transport.to_owned(),
        period_s: scenario.run.period,
        duration_s: scenario.run.steps() as f64 * scenario.run.period,
    }
}

/// Runs `scenario` in process. With `out`, writes trajectory.csv (every `out.record_every`-th
/// sample), summary.json and tracking.png there. `on_progress(k)` is called every 1024 samples.
///
/// A non-finite state, input or controller value stops the run: summary.json's `ended` is then
/// `diverged at t = …: <signal> = <value>` ([`shared_types::sample::is_divergence`]) and the
/// outputs hold the samples before it.
pub fn simulate(
    scenario: &Scenario,
    out: Option<&OutputPaths>,
    on_progress: impl FnMut(u64),
) -> Result<Summary, SimError> {
    simulate_observed(scenario, out, on_progress, |_| ControlFlow::Continue(()))
        .map(|run| run.summary)
}

/// What [`simulate_observed`] returns.
#[derive(Debug, Clone)]
pub struct ObservedRun {
    pub summary: Summary,
    /// How the run ended, with the [`Divergence`](crate::closed_loop::Divergence) of a
    /// diverged run.
    pub end: LoopEnd,
    /// The names of the samples' values.
    pub layout: Layout,
}

/// [`simulate`], with `on_sample` seeing every sample after the recorder (the Python package
/// keeps the trajectory in memory this way) and able to stop the run
/// (`ControlFlow::Break(reason)`: summary.json's `ended` is then `reason`).
pub fn simulate_observed(
    scenario: &Scenario,
    out: Option<&OutputPaths>,
    on_progress: impl FnMut(u64),
    on_sample: impl FnMut(&crate::closed_loop::SampleView<'_>) -> ControlFlow<String>,
) -> Result<ObservedRun, SimError> {
    simulate_from(scenario, None, out, on_progress, on_sample)
}

/// [`simulate_observed`] with the controller's learned state first restored from `initial`
/// (the warm start, `--initial-state`; summary.json's `initial_state` names its file). With
/// `out`, the learned state at the end is written to `controller_state.bin` beside
/// summary.json.
pub fn simulate_from(
    scenario: &Scenario,
    initial: Option<&InitialState>,
    out: Option<&OutputPaths>,
    mut on_progress: impl FnMut(u64),
    mut on_sample: impl FnMut(&crate::closed_loop::SampleView<'_>) -> ControlFlow<String>,
) -> Result<ObservedRun, SimError> {
    let mut plant = build_plant(scenario);
    let mut controller = build_controller(scenario)?;
    if let Some(initial) = initial {
        initial.apply(controller.as_mut())?;
    }
    let layout = Layout {
        state_names: plant.state_names(),
        output_names: plant.output_names(),
        input_names: plant.input_names(),
        controller_state_names: controller.state_names(),
    };
    let steps = scenario.run.steps();
    let csv = out.map(|o| o.trajectory());
    if let Some(o) = out {
        o.create()?;
    }
    let mut rec = Recorder::new(
        run_info(scenario, "in-process"),
        layout,
        Reference::from_config(&scenario.reference),
        steps,
        csv.as_deref(),
    )
    .map_err(|source| OutputError::Io {
        path: csv.clone().unwrap_or_default(),
        source,
    })?
    .with_csv_every(out.map_or(1, |o| o.record_every))
    .with_mcap(out.and_then(|o| o.mcap.as_deref()), false)
    .map_err(OutputError::from)?;
    let mut figures = FamilyFigures::new(scenario);
    // §7.4 passivity on the teacher plant, under summary.json's `passivity`.
    let mut passivity = crate::discrete_passivity::OneLayerPassivity::for_scenario(scenario);
    let observe = |s: &crate::closed_loop::SampleView<'_>| {
        rec.record(s);
        figures.record(s);
        if s.k % 1024 == 0 {
            on_progress(s.k);
        }
        if let Some(f) = rec.write_failure() {
            // The first failed write (a full disk) ends the run, as under `serve`.
            let why = format!("{}{f}", shared_io::recorder::OUTPUT_ERROR);
            tracing::error!(k = s.k, "{why}; stopping the run");
            return ControlFlow::Break(why);
        }
        on_sample(s)
    };
    let end = match passivity.as_mut() {
        Some(monitor) => run_in_process(
            plant.as_mut(),
            &mut crate::discrete_passivity::Monitored {
                inner: controller.as_mut(),
                monitor,
                on_step: |_: &crate::discrete_passivity::StepBalance| {},
            },
            scenario.run.period,
            steps,
            observe,
        ),
        None => run_in_process(
            plant.as_mut(),
            controller.as_mut(),
            scenario.run.period,
            steps,
            observe,
        ),
    };
    let ended = end.describe();
    if let LoopEnd::Diverged(d) = &end {
        tracing::warn!(k = d.k, "stopping: {d}");
    }
    let mut extra = serde_json::Map::new();
    if let Some(initial) = initial {
        extra.insert(
            "initial_state".into(),
            serde_json::json!(initial.file.display().to_string()),
        );
    }
    figures.sample_figures(&mut extra);
    if let Some(m) = &passivity {
        if let Ok(value) = serde_json::to_value(m.figures()) {
            extra.insert("passivity".into(), value);
        }
    }
    // The plant's whole-run figures (e.g. the URDF arm's effort clips).
    plant.run_figures(&mut |name, value| {
        extra.insert(name.into(), serde_json::json!(value));
    });
    // The controller's whole-run figures (e.g. Theorem 8.3.2's condition counts).
    controller.run_figures(&mut |name, value| {
        extra.insert(name.into(), serde_json::json!(value));
    });
    let mut summary = rec
        .finish(&ended, extra)
        .map_err(|source| OutputError::Io {
            path: csv.clone().unwrap_or_default(),
            source,
        })?;
    figures.summary_figures(&mut summary);
    if let Some(o) = out {
        // The learned state before summary.json, which is written last with every outcome.
        let state = write_state_file(&o.dir, scenario, controller.as_ref());
        match &state {
            Ok(true) => summary.output_written(STATE_FILE_NAME),
            Ok(false) => {}
            Err(e) => summary.output_failed(STATE_FILE_NAME, e),
        }
        write_outputs(o, &mut summary, &rec)?;
        state?;
    }
    Ok(ObservedRun {
        summary,
        end,
        layout: rec.layout().clone(),
    })
}

/// Applies `--duration` and `--period` overrides and re-validates; errors name the flag.
pub fn with_overrides(
    mut scenario: Scenario,
    duration: Option<f64>,
    period: Option<f64>,
    file: &Path,
) -> Result<Scenario, shared_types::ConfigError> {
    if duration.is_none() && period.is_none() {
        return Ok(scenario);
    }
    if let Some(d) = duration {
        scenario.run.duration = d;
    }
    if let Some(p) = period {
        scenario.run.period = p;
    }
    scenario.validate(file).map_err(|e| match e {
        shared_types::ConfigError::InvalidValue {
            file,
            key,
            value,
            reason,
        } if (key == "run.duration" && duration.is_some())
            || (key == "run.period" && period.is_some()) =>
        {
            let flag = if key == "run.duration" {
                "--duration"
            } else {
                "--period"
            };
            shared_types::ConfigError::InvalidValue {
                file,
                key: flag.into(),
                value,
                reason,
            }
        }
        other => other,
    })?;
    Ok(scenario)
}
