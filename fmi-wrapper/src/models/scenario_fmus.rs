//! `ScenarioController` and `ScenarioPlant`: the controller and the plant of ANY scenario as
//! co-simulation FMUs, with a variable table computed from the scenario
//! ([`super::scenario_table`]) instead of a hand-written one per plant.
//!
//! `fmu-package --scenario FILE --generic [--name NAME]` packs the scenario as
//! `resources/<stem>.toml` with the marker [`GENERIC_SCENARIO_FILE`] naming it, writes
//! modelDescription.xml from the table the builder computes from it, and gives the FMU the
//! instantiation token `<model token>/<table fingerprint>`. At instantiation the model reads the
//! same resources, builds the same table (the generic layer takes its value references from it)
//! and the token is checked against it, so the XML and the binary cannot disagree.
//!
//! # Behaviour (the sampled-data contract of `docs/semantics.md`)
//!
//! * **Controller**: inputs x (the plant's state names), outputs u (the plant's input names;
//!   direct feed-through), `r_norm` and the controller's named state values
//!   (`LoopController::state_names`, e.g. `W_norm`, `V_norm`, `f_hat`, `g_hat`) and learned-weight
//!   norms (`LoopController::weight_norm_names`: `W_f_norm` … of Table 6.3.1). It owns its
//!   scenario's reference: there are no reference inputs. After the master sets x at t_k,
//!   reading u returns `LoopController::control(t_k, x_k)` (once per step); `DoStep(t_k, h)`
//!   computes it if never read, refuses a non-finite u or ‖r‖ without advancing, then calls
//!   `LoopController::advance(h)`. For a discrete-time controller one DoStep is one sample.
//! * **Plant**: inputs u, outputs x (and any tracked output y that is not a state entry).
//!   `DoStep(t_k, h)` is `Plant::step(t_k, h, u)`: RK4 with u held (the scenario's sub-steps),
//!   or one sample of a discrete-time plant.
//! * A communication step other than the scenario's period is reported once (the loop then
//!   runs at the master's step).
//!
//! # Parameters
//!
//! `scenario` (String, start = the packaged scenario's stem): another scenario of
//! `resources/` (or of the embedded copies of `scenarios/`) may be chosen if its plant and
//! controller have exactly the packaged one's signals (else ExitInitializationMode fails and
//! names the difference). The gains are not FMU parameters: a generic FMU's gains are its
//! packaged scenario's — re-package with another scenario file to change them (NnController
//! and NnBrunovsky expose theirs).
//!
//! # State
//!
//! FMU states hold the scenario text, the inputs, the clock, the cached outputs and the
//! controller's or plant's own `SavedState`; restoring rebuilds the law or the plant from the
//! text (refused unless it has the packaged signals) and then restores its mutable state.

use super::scenario_table::{controller_table, plant_table, Role, ScenarioTable, MAX_WEIGHT_NORMS};
use super::{scenarios, ModelError, SampleClock};
use crate::model::variables::VariableTable;
use crate::model::{codec, FmuModel, InstanceContext, Log, VariableDesc};
use controller_service::{LoopController, SavedState, MAX_STATE_VALUES};
use plant_service::plant::Plant;
use serde::{Deserialize, Serialize};
use shared_types::sample::MAX_DIM;
use shared_types::Scenario;
use std::path::{Path, PathBuf};

/// The resource file of a generic FMU naming its packaged scenario, `resources/<stem>.toml`
/// beside it.
pub const GENERIC_SCENARIO_FILE: &str = "generic_scenario.txt";

/// A scenario file and its parsed, validated content.
#[derive(Debug, Clone)]
pub struct ScenarioSource {
    /// `<stem>.toml`.
    pub file: String,
    pub text: String,
    pub scenario: Scenario,
}

impl ScenarioSource {
    /// Parses `text` as `<dir>/<file>` (`resources/<file>` without a folder): the files the
    /// scenario names (a URDF plant's description) are read relative to `dir`.
    pub fn parse(file: &str, text: &str, dir: Option<&Path>) -> Result<ScenarioSource, ModelError> {
        let shown = dir.unwrap_or(Path::new("resources")).join(file);
        let scenario = Scenario::from_toml_str(text, &shown, file.trim_end_matches(".toml"))
            .map_err(|source| ModelError::Config {
                source,
                hint: String::new(),
            })?;
        Ok(ScenarioSource {
            file: file.to_owned(),
            text: text.to_owned(),
            scenario,
        })
    }

    /// Scenario `name` from `resource_dir` (else the embedded copies).
    pub fn read(name: &str, resource_dir: Option<&Path>) -> Result<ScenarioSource, ModelError> {
        let (file, text) = scenarios::read(name, resource_dir)?;
        // The files it names are beside it when it came from the resources.
        let dir = resource_dir.filter(|d| d.join(&file).is_file());
        Self::parse(&file, &text, dir)
    }

    /// The scenario a generic FMU unpacked at `resource_dir` was packaged with.
    pub fn packaged(resource_dir: Option<&Path>) -> Result<ScenarioSource, ModelError> {
        let marker = resource_dir.map(|d| d.join(GENERIC_SCENARIO_FILE));
        let Some(marker) = marker.filter(|m| m.is_file()) else {
            return Err(ModelError::Resource {
                file: format!("resources/{GENERIC_SCENARIO_FILE}"),
                message: "missing (or the importer gave no resource location): a generic scenario FMU takes its variables from the scenario it was packaged with (fmu-package --scenario FILE --generic)".to_owned(),
            });
        };
        let name = std::fs::read_to_string(&marker).map_err(|e| ModelError::Resource {
            file: marker.display().to_string(),
            message: e.to_string(),
        })?;
        Self::read(name.trim(), resource_dir)
    }

    /// The file stem, the `scenario` parameter's value.
    pub fn stem(&self) -> &str {
        self.file.trim_end_matches(".toml")
    }

    fn build_plant(&self) -> Box<dyn Plant> {
        plant_service::from_scenario::build_plant(&self.scenario)
    }

    fn build_controller(&self) -> Result<Box<dyn LoopController>, ModelError> {
        Ok(controller_service::build_loop_controller(&self.scenario)?)
    }

    /// The controller FMU's table of this scenario.
    pub fn controller_table(&self) -> Result<ScenarioTable, ModelError> {
        controller_table(
            self.stem(),
            self.build_plant().as_ref(),
            self.build_controller()?.as_ref(),
        )
    }

    /// The plant FMU's table of this scenario.
    pub fn plant_table(&self) -> Result<ScenarioTable, ModelError> {
        plant_table(self.stem(), self.build_plant().as_ref())
    }
}

/// Refuses `other` (a chosen or restored scenario) unless its table has exactly the rows of
/// `packaged` (the scenario start aside, which is a table string).
fn same_signals(
    packaged: &ScenarioTable,
    other: &ScenarioTable,
    name: &str,
) -> Result<(), ModelError> {
    let rows = |t: &ScenarioTable| format!("{:?}", t.table.vars);
    if rows(packaged) == rows(other) {
        return Ok(());
    }
    let names = |t: &ScenarioTable| {
        t.table
            .vars
            .iter()
            .map(|v| v.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    Err(ModelError::UnsupportedScenario {
        scenario: name.to_owned(),
        reason: format!(
            "its signals ({}) are not this FMU's ({}); package a generic FMU of it instead",
            names(other),
            names(packaged)
        ),
    })
}

/// The packaged scenario, its stem and table, and the `scenario` the master chose.
#[derive(Debug, Clone)]
struct Packaging {
    resource_dir: Option<PathBuf>,
    source: ScenarioSource,
    table: ScenarioTable,
    chosen: Option<String>,
}

impl Packaging {
    fn scenario_name(&self) -> &str {
        self.chosen.as_deref().unwrap_or(self.source.stem())
    }

    /// The scenario to run: the packaged one, or the chosen one if it has the same signals.
    fn scenario_to_run(
        &self,
        table_of: fn(&ScenarioSource) -> Result<ScenarioTable, ModelError>,
    ) -> Result<ScenarioSource, ModelError> {
        match &self.chosen {
            None => Ok(self.source.clone()),
            Some(name) => {
                let s = ScenarioSource::read(name, self.resource_dir.as_deref())?;
                same_signals(&self.table, &table_of(&s)?, name)?;
                Ok(s)
            }
        }
    }

    /// A scenario text from a saved state, refused unless it has the packaged signals.
    fn restored(
        &self,
        file: &str,
        text: &str,
        table_of: fn(&ScenarioSource) -> Result<ScenarioTable, ModelError>,
    ) -> Result<ScenarioSource, ModelError> {
        let s = ScenarioSource::parse(file, text, self.resource_dir.as_deref())?;
        same_signals(&self.table, &table_of(&s)?, s.stem())?;
        Ok(s)
    }

    fn role(&self, var: usize) -> Option<Role> {
        self.table.roles.get(var).copied()
    }

    fn set_scenario(&mut self, var: usize, v: &str) -> Result<(), ModelError> {
        match self.role(var) {
            Some(Role::Scenario) => {
                // FMI: setting a parameter to its start value changes nothing
                self.chosen = (v != self.source.stem()).then(|| v.to_owned());
                Ok(())
            }
            _ => Err(ModelError::Access {
                var,
                kind: "String",
            }),
        }
    }

    fn get_scenario(&self, var: usize) -> Result<String, ModelError> {
        match self.role(var) {
            Some(Role::Scenario) => Ok(self.scenario_name().to_owned()),
            _ => Err(ModelError::Access {
                var,
                kind: "String",
            }),
        }
    }
}

/// Reports once per run a communication step other than the scenario's period.
fn report_step(reported: &mut bool, who: &str, h: f64, period: f64, log: &Log) {
    if !*reported && (h - period).abs() > 1e-9 * period {
        *reported = true;
        log.warning(&format!(
            "{who}: communication step {h} s differs from the scenario's period {period} s: the loop runs at the step (pass output_interval = {period} to fmpy.simulate_fmu, which otherwise picks its own)"
        ));
    }
}

fn float_access(var: usize) -> ModelError {
    ModelError::Access {
        var,
        kind: "Float64",
    }
}

/// The part of [`FmuModel`] both generic models share: no static table, the instance's table
/// (`self.packaging`), creation from the packaged resources (`Self::of`).
macro_rules! table_from_packaged_scenario {
    () => {
        const TABLE_FROM_RESOURCES: bool = true;

        /// No static table: every instance's comes from its packaged scenario
        /// ([`FmuModel::table`]).
        fn variables() -> &'static [VariableDesc] {
            &[]
        }
        fn table(&self) -> VariableTable {
            self.packaging.table.table.clone()
        }
        fn new(ctx: &InstanceContext) -> Result<Self, ModelError> {
            let source = ScenarioSource::packaged(ctx.resource_dir.as_deref())?;
            Self::of(source, ctx.resource_dir.clone())
        }
    };
}

// ---- the controller -----------------------------------------------------------------------

struct RunningController {
    source: ScenarioSource,
    lp: Box<dyn LoopController>,
}

/// What [`ScenarioController`]'s `save_state` writes (bincode).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct ControllerSnapshot {
    x: Vec<f64>,
    chosen: Option<String>,
    /// (file, scenario text, the loop's saved state) once initialized.
    running: Option<(String, String, SavedState)>,
    clock: SampleClock,
    u: Vec<f64>,
    r_norm: f64,
    values: Vec<f64>,
    is_current: bool,
    step_reported: bool,
}

/// The controller of any scenario. See the [module docs](self).
pub struct ScenarioController {
    packaging: Packaging,
    x: [f64; MAX_DIM],
    running: Option<RunningController>,
    clock: SampleClock,
    u: [f64; MAX_DIM],
    r_norm: f64,
    values: [f64; MAX_STATE_VALUES],
    /// u_k and the diagnostics have been computed from the current x at the current t_k.
    is_current: bool,
    step_reported: bool,
}

impl ScenarioController {
    /// The controller FMU of `source` (what `new` builds from the packaged resources).
    pub fn of(source: ScenarioSource, resource_dir: Option<PathBuf>) -> Result<Self, ModelError> {
        let table = source.controller_table()?;
        Ok(ScenarioController {
            packaging: Packaging {
                resource_dir,
                source,
                table,
                chosen: None,
            },
            x: [0.0; MAX_DIM],
            running: None,
            clock: SampleClock::new(0.0),
            u: [0.0; MAX_DIM],
            r_norm: 0.0,
            values: [0.0; MAX_STATE_VALUES],
            is_current: false,
            step_reported: false,
        })
    }

    #[inline]
    fn ensure_control(&mut self) {
        if self.is_current {
            return;
        }
        let Some(run) = self.running.as_mut() else {
            return;
        };
        let t = &self.packaging.table;
        run.lp.control(
            self.clock.now(),
            &self.x[..t.n_state],
            &mut self.u[..t.n_input],
        );
        self.r_norm = run.lp.r_norm();
        run.lp.state_values(&mut self.values);
        self.is_current = true;
    }
}

impl FmuModel for ScenarioController {
    const MODEL_NAME: &'static str = "ScenarioController";
    const INSTANTIATION_TOKEN: &'static str = "{8d3f1a62-5c47-4e19-a0b2-7f6e94c1d835}";
    const DESCRIPTION: &'static str = "The controller of a scenario of Lewis, Jagannathan & Yesildirek (1999), with inputs, outputs and diagnostics computed from the scenario's plant and controller";
    table_from_packaged_scenario!();

    fn set_f64(&mut self, var: usize, elem: usize, v: f64) -> Result<(), ModelError> {
        match self.packaging.role(var) {
            Some(Role::PlantState { first }) => self.x[first + elem] = v,
            _ => return Err(float_access(var)),
        }
        self.is_current = false;
        Ok(())
    }

    #[inline]
    fn get_f64(&mut self, var: usize, elem: usize) -> Result<f64, ModelError> {
        let role = self.packaging.role(var);
        if !matches!(role, Some(Role::PlantState { .. })) {
            self.ensure_control();
        }
        Ok(match role {
            Some(Role::PlantState { first }) => self.x[first + elem],
            Some(Role::PlantInput { first }) => self.u[first + elem],
            Some(Role::RNorm) => self.r_norm,
            Some(Role::ControllerState { first }) => self.values[first + elem],
            Some(Role::WeightNorm { first }) => {
                let mut norms = [0.0; MAX_WEIGHT_NORMS];
                if let Some(run) = self.running.as_ref() {
                    run.lp.weight_norms(&mut norms);
                }
                norms[first + elem]
            }
            _ => return Err(float_access(var)),
        })
    }

    fn set_str(&mut self, var: usize, _elem: usize, v: &str) -> Result<(), ModelError> {
        self.packaging.set_scenario(var, v)
    }
    fn get_str(&mut self, var: usize, _elem: usize) -> Result<String, ModelError> {
        self.packaging.get_scenario(var)
    }

    fn enter_initialization(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _log: &Log,
    ) -> Result<(), ModelError> {
        self.clock = SampleClock::new(start_time);
        self.is_current = false;
        Ok(())
    }

    fn exit_initialization(&mut self, log: &Log) -> Result<(), ModelError> {
        let source = self
            .packaging
            .scenario_to_run(ScenarioSource::controller_table)?;
        let lp = source.build_controller()?;
        log.info(&format!(
            "ScenarioController: scenario {}, controller {}, state values {:?}",
            source.file,
            lp.kind(),
            lp.state_names()
        ));
        self.running = Some(RunningController { source, lp });
        self.is_current = false;
        self.step_reported = false;
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64, log: &Log) -> Result<(), ModelError> {
        if let Some(run) = self.running.as_ref() {
            let period = run.source.scenario.run.period;
            report_step(
                &mut self.step_reported,
                "ScenarioController",
                h,
                period,
                log,
            );
        }
        self.ensure_control();
        let n_u = self.packaging.table.n_input;
        if !(self.u[..n_u].iter().all(|v| v.is_finite()) && self.r_norm.is_finite()) {
            // Never let a non-finite sample into the learned state.
            return Err(ModelError::NonFiniteStep {
                t,
                h,
                what: format!(
                    "the control u = {:?} (|r| = {})",
                    &self.u[..n_u],
                    self.r_norm
                ),
                kept: "the controller is not advanced",
            });
        }
        if let Some(run) = self.running.as_mut() {
            run.lp.advance(h);
        }
        self.clock.advance(t, h);
        self.is_current = false;
        Ok(())
    }

    fn save_state(&self) -> Result<Vec<u8>, ModelError> {
        let running = match &self.running {
            None => None,
            Some(r) => Some((
                r.source.file.clone(),
                r.source.text.clone(),
                r.lp.save_state()?,
            )),
        };
        codec::encode(&ControllerSnapshot {
            x: self.x.to_vec(),
            chosen: self.packaging.chosen.clone(),
            running,
            clock: self.clock,
            u: self.u.to_vec(),
            r_norm: self.r_norm,
            values: self.values.to_vec(),
            is_current: self.is_current,
            step_reported: self.step_reported,
        })
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let s: ControllerSnapshot = codec::decode(bytes)?;
        super::check_finite_state("x", &s.x)?;
        super::check_finite_state("u", &s.u)?;
        super::check_finite_state("diagnostics", &[s.r_norm])?;
        super::check_finite_state("state values", &s.values)?;
        s.clock.check_finite()?;
        if s.x.len() != MAX_DIM || s.u.len() != MAX_DIM || s.values.len() != MAX_STATE_VALUES {
            return Err(ModelError::InvalidState(format!(
                "state holds {} / {} / {} values of x / u / state values, expected {MAX_DIM} / {MAX_DIM} / {MAX_STATE_VALUES}",
                s.x.len(),
                s.u.len(),
                s.values.len()
            )));
        }
        let running = match s.running {
            None => None,
            Some((file, text, state)) => {
                let source =
                    self.packaging
                        .restored(&file, &text, ScenarioSource::controller_table)?;
                let mut lp = source.build_controller()?;
                lp.restore_state(&state)?;
                Some(RunningController { source, lp })
            }
        };
        // assign only once everything decoded (atomic)
        self.x.copy_from_slice(&s.x);
        self.packaging.chosen = s.chosen;
        self.running = running;
        self.clock = s.clock;
        self.u.copy_from_slice(&s.u);
        self.r_norm = s.r_norm;
        self.values.copy_from_slice(&s.values);
        self.is_current = s.is_current;
        self.step_reported = s.step_reported;
        Ok(())
    }
}

// ---- the plant ----------------------------------------------------------------------------

/// What [`ScenarioPlant`]'s `save_state` writes (bincode).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct PlantSnapshot {
    u: Vec<f64>,
    chosen: Option<String>,
    /// The scenario the plant was built from: (file, text).
    file: String,
    text: String,
    state: SavedState,
    step_reported: bool,
}

/// The plant of any scenario. See the [module docs](self).
pub struct ScenarioPlant {
    packaging: Packaging,
    u: [f64; MAX_DIM],
    /// The scenario the plant was built from (the packaged one until ExitInitializationMode).
    built_from: ScenarioSource,
    plant: Box<dyn Plant>,
    /// The plant's state and tracked outputs after the last accepted step.
    x: [f64; MAX_DIM],
    y: [f64; MAX_DIM],
    step_reported: bool,
}

impl ScenarioPlant {
    /// The plant FMU of `source` in its initial state (what `new` builds from the resources).
    pub fn of(source: ScenarioSource, resource_dir: Option<PathBuf>) -> Result<Self, ModelError> {
        let table = source.plant_table()?;
        let plant = source.build_plant();
        let mut p = ScenarioPlant {
            packaging: Packaging {
                resource_dir,
                source: source.clone(),
                table,
                chosen: None,
            },
            u: [0.0; MAX_DIM],
            built_from: source,
            plant,
            x: [0.0; MAX_DIM],
            y: [0.0; MAX_DIM],
            step_reported: false,
        };
        p.refresh();
        Ok(p)
    }

    /// Copies the plant's state and outputs into the values the getters read.
    fn refresh(&mut self) {
        let t = &self.packaging.table;
        self.x[..t.n_state].copy_from_slice(&self.plant.state()[..t.n_state]);
        self.plant.outputs(&mut self.y[..t.n_output]);
    }
}

impl FmuModel for ScenarioPlant {
    const MODEL_NAME: &'static str = "ScenarioPlant";
    const INSTANTIATION_TOKEN: &'static str = "{2b7e9c04-d18a-4f63-95e1-c4a0f3b86d27}";
    const DESCRIPTION: &'static str = "The plant of a scenario of Lewis, Jagannathan & Yesildirek (1999), with inputs and outputs computed from the scenario's plant: RK4 with u held over each step (one sample for a discrete-time plant)";
    table_from_packaged_scenario!();

    fn set_f64(&mut self, var: usize, elem: usize, v: f64) -> Result<(), ModelError> {
        match self.packaging.role(var) {
            Some(Role::PlantInput { first }) => {
                self.u[first + elem] = v;
                Ok(())
            }
            _ => Err(float_access(var)),
        }
    }

    #[inline]
    fn get_f64(&mut self, var: usize, elem: usize) -> Result<f64, ModelError> {
        Ok(match self.packaging.role(var) {
            Some(Role::PlantInput { first }) => self.u[first + elem],
            Some(Role::PlantState { first }) => self.x[first + elem],
            Some(Role::PlantOutput { first }) => self.y[first + elem],
            _ => return Err(float_access(var)),
        })
    }

    fn set_str(&mut self, var: usize, _elem: usize, v: &str) -> Result<(), ModelError> {
        self.packaging.set_scenario(var, v)
    }
    fn get_str(&mut self, var: usize, _elem: usize) -> Result<String, ModelError> {
        self.packaging.get_scenario(var)
    }

    fn exit_initialization(&mut self, log: &Log) -> Result<(), ModelError> {
        let source = self
            .packaging
            .scenario_to_run(ScenarioSource::plant_table)?;
        self.plant = source.build_plant();
        log.info(&format!(
            "ScenarioPlant: scenario {}, plant {}, state {:?}",
            source.file,
            self.plant.kind(),
            self.plant.state_names()
        ));
        self.built_from = source;
        self.refresh();
        self.step_reported = false;
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64, log: &Log) -> Result<(), ModelError> {
        let period = self.built_from.scenario.run.period;
        report_step(&mut self.step_reported, "ScenarioPlant", h, period, log);
        let n_u = self.packaging.table.n_input;
        self.plant.step(t, h, &self.u[..n_u]);
        if !self.plant.state().iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFiniteStep {
                t,
                h,
                what: format!("the state it reached {:?}", self.plant.state()),
                kept: "the outputs keep the last finite state and the instance is in the Error state (a plant of any kind cannot be copied before each step without allocating: Reset, or set a saved FMU state, to go on)",
            });
        }
        self.refresh();
        Ok(())
    }

    fn save_state(&self) -> Result<Vec<u8>, ModelError> {
        codec::encode(&PlantSnapshot {
            u: self.u.to_vec(),
            chosen: self.packaging.chosen.clone(),
            file: self.built_from.file.clone(),
            text: self.built_from.text.clone(),
            state: self.plant.save_state(),
            step_reported: self.step_reported,
        })
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let s: PlantSnapshot = codec::decode(bytes)?;
        super::check_finite_state("u", &s.u)?;
        if s.u.len() != MAX_DIM {
            return Err(ModelError::InvalidState(format!(
                "state holds {} inputs, expected {MAX_DIM}",
                s.u.len()
            )));
        }
        let source = self
            .packaging
            .restored(&s.file, &s.text, ScenarioSource::plant_table)?;
        let mut plant = source.build_plant();
        plant.restore_state(&s.state)?;
        // assign only once everything decoded (atomic)
        self.u.copy_from_slice(&s.u);
        self.packaging.chosen = s.chosen;
        self.built_from = source;
        self.plant = plant;
        self.step_reported = s.step_reported;
        self.refresh();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn source(name: &str) -> ScenarioSource {
        ScenarioSource::read(name, None).unwrap()
    }

    fn var(t: &ScenarioTable, name: &str) -> usize {
        t.table.vars.iter().position(|v| v.name == name).unwrap()
    }

    /// A few periods of the generic pair in the master order of docs/semantics.md against the
    /// in-process runner's trajectory, bit for bit.
    #[test]
    fn the_generic_pair_reproduces_the_in_process_loop() {
        for name in [
            "ex5_4_1_rled_backstepping_nn",
            "ex5_2_1_flexible_link_open_loop",
            "ex6_3_1_van_der_pol",
        ] {
            let s = source(name);
            let h = s.scenario.run.period;
            let mut c = ScenarioController::of(s.clone(), None).unwrap();
            let mut p = ScenarioPlant::of(s.clone(), None).unwrap();
            for m in [&mut c as &mut dyn crate::model::registry::DynModel, &mut p] {
                m.enter_initialization(0.0, None, &Log::discard()).unwrap();
                m.exit_initialization(&Log::discard()).unwrap();
            }
            let (ct, pt) = (c.packaging.table.clone(), p.packaging.table.clone());
            let mut plant = s.build_plant();
            let mut lp = s.build_controller().unwrap();
            let mut u = [0.0; MAX_DIM];
            for k in 0..200 {
                let t = k as f64 * h;
                // the reference loop
                lp.control(t, plant.state(), &mut u[..ct.n_input]);
                // the FMUs: x from the plant FMU into the controller FMU, u back
                for (i, role) in pt.roles.iter().enumerate() {
                    if let Role::PlantState { first } = role {
                        for e in 0..pt.table.vars[i].len {
                            let v = p.get_f64(i, e).unwrap();
                            assert_eq!(
                                v.to_bits(),
                                plant.state()[first + e].to_bits(),
                                "{name} k={k}"
                            );
                            c.set_f64(var(&ct, pt.table.vars[i].name), e, v).unwrap();
                        }
                    }
                }
                for (i, role) in ct.roles.iter().enumerate() {
                    if let Role::PlantInput { first } = role {
                        for e in 0..ct.table.vars[i].len {
                            let v = c.get_f64(i, e).unwrap();
                            assert_eq!(v.to_bits(), u[first + e].to_bits(), "{name} k={k}");
                            p.set_f64(var(&pt, ct.table.vars[i].name), e, v).unwrap();
                        }
                    }
                }
                assert_eq!(
                    c.get_f64(var(&ct, "r_norm"), 0).unwrap().to_bits(),
                    lp.r_norm().to_bits()
                );
                lp.advance(h);
                plant.step(t, h, &u[..ct.n_input]);
                p.do_step(t, h, &Log::discard()).unwrap();
                c.do_step(t, h, &Log::discard()).unwrap();
            }
        }
    }

    #[test]
    fn a_chosen_scenario_must_have_the_packaged_signals() {
        let mut c = ScenarioController::of(source("ex5_4_1_rled_backstepping_nn"), None).unwrap();
        let scenario_var = var(&c.packaging.table, "scenario");
        // the PD-only baseline has the same plant but other controller state values
        c.set_str(scenario_var, 0, "ex4_3_1_two_layer_nn").unwrap();
        let e = c
            .exit_initialization(&Log::discard())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ex4_3_1_two_layer_nn") && e.contains("not this FMU's"),
            "{e}"
        );
        // the same scenario under its own name is no change
        c.set_str(scenario_var, 0, "ex5_4_1_rled_backstepping_nn")
            .unwrap();
        assert!(c.packaging.chosen.is_none());
        c.exit_initialization(&Log::discard()).unwrap();
        // the Table 5.4.1 K_T-unknown variant would be accepted: same signals
        let mut p = ScenarioPlant::of(source("ex5_4_1_rled_backstepping_nn"), None).unwrap();
        p.set_str(var(&p.packaging.table, "scenario"), 0, "ex5_4_1_rled_pd")
            .unwrap();
        p.exit_initialization(&Log::discard()).unwrap();
        assert_eq!(p.built_from.stem(), "ex5_4_1_rled_pd");
    }

    #[test]
    fn states_round_trip_and_a_state_of_other_signals_is_refused() {
        let s = source("ex4_4_partitioned_nn");
        let mut a = ScenarioController::of(s.clone(), None).unwrap();
        a.exit_initialization(&Log::discard()).unwrap();
        let ct = a.packaging.table.clone();
        let drive = |c: &mut ScenarioController, k: usize| {
            let t = k as f64 * 1e-3;
            c.set_f64(var(&ct, "q1"), 0, 0.1 * t.sin()).unwrap();
            c.set_f64(var(&ct, "dq2"), 0, 0.2).unwrap();
            let tau = c.get_f64(var(&ct, "tau1"), 0).unwrap();
            c.do_step(t, 1e-3, &Log::discard()).unwrap();
            tau
        };
        for k in 0..50 {
            drive(&mut a, k);
        }
        let blob = a.save_state().unwrap();
        let mut b = ScenarioController::of(s, None).unwrap();
        b.load_state(&blob).unwrap();
        for k in 50..100 {
            assert_eq!(drive(&mut a, k).to_bits(), drive(&mut b, k).to_bits());
        }
        // a snapshot whose scenario text has other signals
        let other = ScenarioController::of(source("ex5_4_1_rled_backstepping_nn"), None).unwrap();
        let mut other = other;
        other.exit_initialization(&Log::discard()).unwrap();
        let e = b
            .load_state(&other.save_state().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("not this FMU's"), "{e}");
    }

    #[test]
    fn a_plant_step_to_a_non_finite_state_is_refused() {
        let mut p = ScenarioPlant::of(source("ex6_3_1_van_der_pol"), None).unwrap();
        p.exit_initialization(&Log::discard()).unwrap();
        let x1 = var(&p.packaging.table, "x1");
        let before = p.get_f64(x1, 0).unwrap();
        let e = p.do_step(0.0, 1e300, &Log::discard()).unwrap_err();
        assert!(matches!(e, ModelError::NonFiniteStep { .. }), "{e}");
        assert_eq!(p.get_f64(x1, 0).unwrap(), before);
    }

    #[test]
    fn without_resources_the_model_says_what_is_missing() {
        let ctx = InstanceContext {
            instance_name: "x".into(),
            resource_dir: None,
            fmi_version: 2,
        };
        let e = ScenarioController::new(&ctx).err().unwrap().to_string();
        assert!(e.contains(GENERIC_SCENARIO_FILE), "{e}");
    }

    /// Every float field of a running generic controller's and plant's state, in turn NaN,
    /// +inf and -inf: refused naming the field.
    #[test]
    fn a_non_finite_value_in_any_field_of_a_state_is_refused_naming_it() {
        let mut c = ScenarioController::of(source("ex4_4_partitioned_nn"), None).unwrap();
        c.exit_initialization(&Log::discard()).unwrap();
        c.do_step(0.0, 1e-3, &Log::discard()).unwrap();
        assert!(
            super::super::assert_every_float_field_refuses_non_finite::<ControllerSnapshot, _>(
                &mut c
            ) > 0
        );
        let mut p = ScenarioPlant::of(source("ex6_3_1_van_der_pol"), None).unwrap();
        p.exit_initialization(&Log::discard()).unwrap();
        p.do_step(0.0, 1e-3, &Log::discard()).unwrap();
        assert!(
            super::super::assert_every_float_field_refuses_non_finite::<PlantSnapshot, _>(&mut p)
                > 0
        );
    }
}
