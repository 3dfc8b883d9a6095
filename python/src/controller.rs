//! `nncontrol.Controller`: a scenario's controller with its reference, stepped from Python
//! under the sampled-data contract (docs/semantics.md): `control(t_k, x_k)` gives u_k, then
//! `advance(h)` moves the learned state to t_{k+1}.

use crate::failure::{guarded, Failure};
use crate::scenario_source::load_scenario;
use crate::state_bytes;
use crate::test_hooks;
use crate::vectors::{check_finite, check_step, check_time, read_vector};
use controller_service::{LoopController, MAX_STATE_VALUES};
use numpy::{PyArray1, PyArrayMethods};
use plant_service::from_scenario::{build_controller, build_plant};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use shared_types::sample::MAX_DIM;
use std::sync::Mutex;

struct Core {
    controller: Box<dyn LoopController>,
    /// A panic left the controller in an unknown state: every later call is refused.
    poisoned: bool,
}

/// The controller of a scenario (any plant kind), with its reference trajectory.
///
/// Build it with ``Controller.from_scenario(path_or_toml_or_dict)``. Each control period:
/// ``u = ctrl.control(t, x)`` with the plant state ``x`` (``state_names``) at time ``t``,
/// then ``ctrl.advance(h)``. ``save_state()`` / ``restore_state(blob)`` carry the learned
/// state (NN weights, estimates, integrals) in the same SavedState encoding as the
/// controller process's controller_state.bin and the FMU state. NaN or inf in any argument is
/// refused with ``InputError``; a non-finite control raises ``Diverged``.
#[pyclass(module = "nncontrol", name = "Controller", frozen)]
pub struct Controller {
    core: Mutex<Core>,
    kind: &'static str,
    scenario: String,
    state_names: &'static [&'static str],
    input_names: &'static [&'static str],
    controller_state_names: &'static [&'static str],
}

impl Controller {
    fn with_core<T>(
        &self,
        f: impl FnOnce(&mut dyn LoopController) -> Result<T, Failure>,
    ) -> Result<T, Failure> {
        let mut core = self.core.lock().unwrap_or_else(|p| p.into_inner());
        if core.poisoned {
            return Err(Failure::Panic(
                "this controller panicked earlier and can no longer be used".to_owned(),
            ));
        }
        let r = guarded(|| f(core.controller.as_mut()));
        if matches!(r, Err(Failure::Panic(_))) {
            core.poisoned = true;
        }
        r
    }
}

#[pymethods]
impl Controller {
    /// The controller of a scenario: a file path, a TOML string (text holding a newline) or
    /// a dict of the scenario's tables. Raises ConfigError naming the file, key and value.
    #[staticmethod]
    fn from_scenario(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = load_scenario(scenario, None, None).map_err(|f| f.into_pyerr(py))?;
        let built = guarded(|| Ok((build_plant(&s), build_controller(&s)?)));
        let (plant, controller) = built.map_err(|f| f.into_pyerr(py))?;
        let names = controller.state_names();
        Ok(Self {
            kind: controller.kind(),
            scenario: s.name.clone(),
            state_names: plant.state_names(),
            input_names: plant.input_names(),
            controller_state_names: &names[..names.len().min(MAX_STATE_VALUES)],
            core: Mutex::new(Core {
                controller,
                poisoned: false,
            }),
        })
    }

    /// u_k for the plant state ``x`` (1-D, ``state_names``) at time ``t`` = t_k. Returns a
    /// new float64 array (``input_names``), or writes into ``out`` (a float64 array of that
    /// length) and returns it.
    #[pyo3(signature = (t, x, out=None))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        x: &Bound<'py, PyAny>,
        out: Option<Bound<'py, PyArray1<f64>>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut xb = [0.0; MAX_DIM];
        let mut u = [0.0; MAX_DIM];
        let n_u = self.input_names.len();
        check_time(t)
            .and_then(|_| read_vector(x, "x", self.state_names, &mut xb))
            .and_then(|_| {
                self.with_core(|c| {
                    test_hooks::maybe_panic(test_hooks::CONTROL);
                    c.control(t, &xb[..self.state_names.len()], &mut u[..n_u]);
                    Ok(())
                })
            })
            .and_then(|_| {
                check_finite(&u[..n_u], "u", self.input_names).map_err(|_| {
                    let i = u[..n_u].iter().position(|v| !v.is_finite()).unwrap_or(0);
                    Failure::Diverged {
                        k: None,
                        t,
                        signal: format!("controller output {}", self.input_names[i]),
                        value: u[i],
                    }
                })
            })
            .map_err(|f| f.into_pyerr(py))?;
        match out {
            None => Ok(PyArray1::from_slice(py, &u[..n_u])),
            Some(o) => {
                {
                    let mut w = o.readwrite();
                    let s = w.as_slice_mut().map_err(|_| {
                        Failure::Input("out is a contiguous float64 array".to_owned())
                            .into_pyerr(py)
                    })?;
                    if s.len() != n_u {
                        return Err(Failure::Input(format!(
                            "out has {} values, {n_u} expected",
                            s.len()
                        ))
                        .into_pyerr(py));
                    }
                    s.copy_from_slice(&u[..n_u]);
                }
                Ok(o)
            }
        }
    }

    /// Moves the internal state from t_k to t_{k+1} (forward Euler, step ``h`` > 0) with the
    /// derivatives of the last ``control`` sample.
    fn advance(&self, py: Python<'_>, h: f64) -> PyResult<()> {
        check_step(h)
            .and_then(|_| {
                self.with_core(|c| {
                    c.advance(h);
                    Ok(())
                })
            })
            .map_err(|f| f.into_pyerr(py))
    }

    /// The learned state as bytes (a bincode SavedState, the state controller_state.bin carries
    /// after its header).
    fn save_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = self
            .with_core(|c| state_bytes::to_bytes(&c.save_state()?))
            .map_err(|f| f.into_pyerr(py))?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Restores a state ``save_state`` (or the controller process) wrote for a controller of
    /// the same configuration. A state of another kind, a corrupted one or one holding a
    /// non-finite number raises StateError and leaves the controller unchanged.
    fn restore_state(&self, py: Python<'_>, blob: &[u8]) -> PyResult<()> {
        state_bytes::from_bytes(blob)
            .and_then(|s| self.with_core(|c| Ok(c.restore_state(&s)?)))
            .map_err(|f| f.into_pyerr(py))
    }

    /// ‖r‖ (or the law's error norm) of the last ``control`` sample.
    #[getter]
    fn r_norm(&self, py: Python<'_>) -> PyResult<f64> {
        self.with_core(|c| Ok(c.r_norm()))
            .map_err(|f| f.into_pyerr(py))
    }

    /// The controller's internal values now (``controller_state_names``), a new array.
    #[getter]
    fn controller_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut cs = [0.0; MAX_STATE_VALUES];
        let n = self.controller_state_names.len();
        self.with_core(|c| {
            c.state_values(&mut cs);
            Ok(())
        })
        .map_err(|f| f.into_pyerr(py))?;
        Ok(PyArray1::from_slice(py, &cs[..n]))
    }

    /// The scenario ``kind`` of the controller.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> &str {
        &self.scenario
    }

    /// Names of the plant state entries ``control`` takes.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.state_names.to_vec()
    }

    /// Names of the entries of the control ``control`` returns.
    #[getter]
    fn input_names(&self) -> Vec<&'static str> {
        self.input_names.to_vec()
    }

    /// Names of ``controller_state``'s entries.
    #[getter]
    fn controller_state_names(&self) -> Vec<&'static str> {
        self.controller_state_names.to_vec()
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(kind={:?}, scenario={:?}, state={:?}, inputs={:?})",
            self.kind, self.scenario, self.state_names, self.input_names
        )
    }
}
