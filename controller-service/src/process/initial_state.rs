//! The warm start and its file: `controller_state.bin` is written at the end of every run with
//! outputs (the controller's learned state and the scenario it was learned in,
//! [`shared_types::state_file`]), and `--initial-state FILE` loads one into the controller of a
//! new run before its first sample — only if it was learned in the same scenario (period,
//! sub-steps, plant, reference, controller); otherwise the run is refused before it starts,
//! naming the file and what differs.

use crate::saved_state::{SavedState, StateError};
use crate::{build_loop_controller, BuildError, LoopController};
use shared_io::recorder::OutputError;
use shared_types::state_file::{StateFileBody, StateFileError};
use shared_types::Scenario;
use std::path::{Path, PathBuf};

/// The file name of the saved learned state in a run's output folder.
pub const STATE_FILE_NAME: &str = "controller_state.bin";

/// A learned state read from `file` and checked against the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialState {
    /// Where it was read from (summary.json's `initial_state`).
    pub file: PathBuf,
    /// The name of the scenario that learned it.
    pub learned_in: String,
    /// The state.
    pub state: SavedState,
}

/// Why `--initial-state FILE` is refused (every message names the file).
#[derive(Debug, thiserror::Error)]
pub enum InitialStateError {
    #[error("--initial-state {}: cannot read it: {source}", file.display())]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    /// Not a state file, damaged, or learned in another scenario.
    #[error("--initial-state {}: {source}", file.display())]
    File {
        file: PathBuf,
        source: StateFileError,
    },
    /// The state does not fit this scenario's controller (another kind, other sizes, a
    /// non-finite number).
    #[error("--initial-state {}: {source}", file.display())]
    State { file: PathBuf, source: StateError },
    /// This scenario's controller cannot be built to check the state against.
    #[error("--initial-state {}: {source}", file.display())]
    Build { file: PathBuf, source: BuildError },
}

impl InitialState {
    /// Reads `file` and checks it against `scenario`: the file's header and checksum, the
    /// scenario's fingerprint, then a trial restore into a fresh controller of `scenario` (the
    /// kind, the sizes, every number finite).
    pub fn load(file: &Path, scenario: &Scenario) -> Result<Self, InitialStateError> {
        let file = file.to_path_buf();
        let bytes = std::fs::read(&file).map_err(|source| InitialStateError::Read {
            file: file.clone(),
            source,
        })?;
        let body = StateFileBody::decode(&bytes)
            .and_then(|b| b.check_scenario(scenario).map(|()| b))
            .map_err(|source| InitialStateError::File {
                file: file.clone(),
                source,
            })?;
        if body.scenario != scenario.name {
            tracing::warn!(
                file = %file.display(),
                learned_in = %body.scenario,
                scenario = %scenario.name,
                "the initial state was learned in a scenario of another name with the same design"
            );
        }
        let loaded = Self {
            file,
            learned_in: body.scenario,
            state: body.state,
        };
        let mut trial =
            build_loop_controller(scenario).map_err(|source| InitialStateError::Build {
                file: loaded.file.clone(),
                source,
            })?;
        loaded.apply(trial.as_mut())?;
        Ok(loaded)
    }

    /// Restores the state into `ctrl` (built from the scenario it was checked against) and
    /// starts a new run from it ([`LoopController::begin_new_run`]: no update pending from the
    /// saved run's last sample, the run's counts afresh); on an error `ctrl` is unchanged.
    pub fn apply(&self, ctrl: &mut dyn LoopController) -> Result<(), InitialStateError> {
        ctrl.restore_state(&self.state)
            .map_err(|source| InitialStateError::State {
                file: self.file.clone(),
                source,
            })?;
        ctrl.begin_new_run();
        Ok(())
    }
}

/// Writes `ctrl`'s learned state, with `scenario`, to `dir/controller_state.bin` (atomically,
/// like summary.json). `Ok(false)`: nothing to keep (a diverged state holds a non-finite
/// number, which no state file may).
pub fn write_state_file(
    dir: &Path,
    scenario: &Scenario,
    ctrl: &dyn LoopController,
) -> Result<bool, OutputError> {
    let path = dir.join(STATE_FILE_NAME);
    let io = |source| OutputError::Io {
        path: path.clone(),
        source,
    };
    let saved = match ctrl.save_state() {
        Ok(saved) => saved,
        Err(StateError::NonFinite { .. }) => {
            tracing::warn!("no {STATE_FILE_NAME}: the controller's state is not finite");
            return Ok(false);
        }
        Err(e) => return Err(io(std::io::Error::other(e.to_string()))),
    };
    let bytes = StateFileBody::new(scenario, saved)
        .encode()
        .map_err(|e| io(std::io::Error::other(e.to_string())))?;
    shared_io::recorder::write_atomically(&path, &bytes).map_err(io)?;
    Ok(true)
}
