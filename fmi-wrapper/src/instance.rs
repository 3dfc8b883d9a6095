//! Interface-independent instance core: state machine, logging, checked
//! variable access, stepping and FMU state handling. The `fmi2` and `fmi3`
//! modules are thin C-ABI adapters on top of this.

use crate::model::*;
use crate::registry::*;
use crate::state_blob;

/// FMI status (numbering identical in FMI 2.0 and FMI 3.0; FMI 2.0's
/// `fmi2Pending` is never returned).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// A failure whose message has already been logged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fail(pub Status);
pub type R<T = ()> = Result<T, Fail>;

/// Interface state. FMI 2.0 CS uses Instantiated, InitializationMode,
/// StepMode (= "stepComplete"/"slaveInitialized"), Terminated, Error, Fatal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum St {
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    StepMode,
    ReconfigurationMode,
    Terminated,
    Error,
    Fatal,
}

impl St {
    pub fn code(self) -> u8 {
        self as u8
    }
    pub fn from_code(c: u8) -> Option<St> {
        use St::*;
        [
            Instantiated,
            ConfigurationMode,
            InitializationMode,
            StepMode,
            ReconfigurationMode,
            Terminated,
            Error,
            Fatal,
        ]
        .get(c as usize)
        .copied()
    }
}

/// Where log messages go: (status, category, message). Built by the C adapters.
pub type Sink = Box<dyn Fn(Status, &str, &str)>;

pub struct Logger {
    sink: Sink,
    pub logging_on: bool,
    pub cats: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    pub fn enabled(&self, cat: usize) -> bool {
        // Errors and fatal errors are always reported so failures are never silent.
        cat == CAT_ERROR || cat == CAT_FATAL || (self.logging_on && self.cats[cat])
    }
    pub fn log(&self, status: Status, cat: usize, msg: &str) {
        if self.enabled(cat) {
            (self.sink)(status, LOG_CATEGORIES[cat].0, msg);
        }
    }
}

/// A value passed to/from the typed accessors.
#[derive(Debug, Clone, PartialEq)]
pub enum Val {
    F64(f64),
    I32(i32),
    Bool(bool),
    Str(String),
}

/// Snapshot created by Get/DeSerialize FMUstate; owned by the instance.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedState {
    pub fmi: u8,
    pub token: String,
    pub st: St,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub model: Vec<u8>,
}

pub const INSTANCE_MAGIC: u64 = 0x464d_4957_494e_5354; // "FMIWINST"

pub struct Core {
    /// Checked on every call to catch stale/foreign pointers early.
    pub magic: u64,
    pub fmi: u8,
    pub name: String,
    pub entry: &'static ModelEntry,
    pub layout: Layout,
    pub ctx: InstanceContext,
    model: Box<dyn DynModel>,
    pub st: St,
    pub logger: Logger,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Current communication point (= last `t + h`, taken from the importer's arguments).
    pub time: f64,
    /// Storage for strings returned by GetString (valid until the next call).
    pub string_buf: Vec<std::ffi::CString>,
    /// FMU states owned by this instance; pointers handed out are `&*box`.
    pub states: Vec<Box<SavedState>>,
}

impl Core {
    /// Create an instance. Errors are logged through `sink`.
    pub fn new(
        fmi: u8,
        name: &str,
        entry: &'static ModelEntry,
        ctx: InstanceContext,
        sink: Sink,
        logging_on: bool,
    ) -> Option<Core> {
        let logger = Logger {
            sink,
            logging_on,
            cats: [true; LOG_CATEGORIES.len()],
        };
        let problems = validate_model(entry);
        if !problems.is_empty() {
            logger.log(
                Status::Error,
                CAT_ERROR,
                &format!(
                    "model {} has an invalid variable table: {}",
                    entry.name,
                    problems.join("; ")
                ),
            );
            return None;
        }
        let model = match (entry.create)(&ctx) {
            Ok(m) => m,
            Err(e) => {
                logger.log(
                    Status::Error,
                    CAT_ERROR,
                    &format!("model {} could not be created: {e}", entry.name),
                );
                return None;
            }
        };
        let de = (entry.default_experiment)();
        Some(Core {
            magic: INSTANCE_MAGIC,
            fmi,
            name: name.to_string(),
            entry,
            layout: Layout::new((entry.variables)()),
            ctx,
            model,
            st: St::Instantiated,
            logger,
            start_time: de.start_time,
            stop_time: None,
            time: de.start_time,
            string_buf: Vec::new(),
            states: Vec::new(),
        })
    }

    // ---- logging -------------------------------------------------------

    pub fn trace(&self, f: impl FnOnce() -> String) {
        if self.logger.enabled(CAT_CALLS) {
            self.logger.log(Status::Ok, CAT_CALLS, &f());
        }
    }

    /// Log an error (state unchanged) and return the failure.
    pub fn fail(&self, fname: &str, msg: impl AsRef<str>) -> Fail {
        self.logger.log(
            Status::Error,
            CAT_ERROR,
            &format!("{fname}: {}", msg.as_ref()),
        );
        Fail(Status::Error)
    }

    /// A model method failed: log and move to the Error state.
    fn model_fail(&mut self, fname: &str, msg: String) -> Fail {
        self.st = St::Error;
        self.fail(fname, format!("model error: {msg}"))
    }

    pub fn fatal(&mut self, fname: &str, msg: &str) -> Fail {
        self.st = St::Fatal;
        self.logger
            .log(Status::Fatal, CAT_FATAL, &format!("{fname}: {msg}"));
        Fail(Status::Fatal)
    }

    pub fn require(&self, fname: &str, allowed: &[St]) -> R {
        if allowed.contains(&self.st) {
            Ok(())
        } else {
            Err(self.fail(
                fname,
                format!(
                    "illegal call in state {:?} (allowed in {:?})",
                    self.st, allowed
                ),
            ))
        }
    }

    pub fn set_debug_logging(&mut self, fname: &str, on: bool, cats: &[String]) -> R {
        let mut mask = [cats.is_empty(); LOG_CATEGORIES.len()];
        for c in cats {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => mask[i] = true,
                None => return Err(self.fail(fname, format!("unknown log category {c:?}"))),
            }
        }
        self.logger.logging_on = on;
        if on {
            self.logger.cats = mask;
        } else if !cats.is_empty() {
            // switching listed categories off
            for (i, m) in mask.iter().enumerate() {
                if *m {
                    self.logger.cats[i] = false;
                }
            }
            self.logger.logging_on = true;
        }
        Ok(())
    }

    // ---- life cycle ----------------------------------------------------

    pub fn enter_initialization(&mut self, fname: &str, start: f64, stop: Option<f64>) -> R {
        self.require(fname, &[St::Instantiated])?;
        if !start.is_finite() {
            return Err(self.fail(fname, "startTime is not finite"));
        }
        if let Some(s) = stop {
            if s.is_nan() || s < start {
                return Err(self.fail(fname, format!("stopTime {s} < startTime {start}")));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        let lg = &self.logger;
        let sink = |l: LogLevel, m: &str| model_log(lg, l, m);
        let log = Log { sink: &sink };
        match self.model.enter_initialization(start, stop, &log) {
            Ok(()) => {
                self.st = St::InitializationMode;
                Ok(())
            }
            Err(e) => Err(self.model_fail(fname, e)),
        }
    }

    pub fn exit_initialization(&mut self, fname: &str) -> R {
        self.require(fname, &[St::InitializationMode])?;
        let lg = &self.logger;
        let sink = |l: LogLevel, m: &str| model_log(lg, l, m);
        let log = Log { sink: &sink };
        match self.model.exit_initialization(&log) {
            Ok(()) => {
                self.st = St::StepMode;
                Ok(())
            }
            Err(e) => Err(self.model_fail(fname, e)),
        }
    }

    pub fn terminate(&mut self, fname: &str) -> R {
        self.require(fname, &[St::StepMode])?;
        let lg = &self.logger;
        let sink = |l: LogLevel, m: &str| model_log(lg, l, m);
        let log = Log { sink: &sink };
        match self.model.terminate(&log) {
            Ok(()) => {
                self.st = St::Terminated;
                Ok(())
            }
            Err(e) => Err(self.model_fail(fname, e)),
        }
    }

    /// Back to Instantiated with a freshly created model (all start values).
    pub fn reset(&mut self, fname: &str) -> R {
        self.require(
            fname,
            &[
                St::Instantiated,
                St::ConfigurationMode,
                St::InitializationMode,
                St::StepMode,
                St::ReconfigurationMode,
                St::Terminated,
                St::Error,
            ],
        )?;
        match (self.entry.create)(&self.ctx) {
            Ok(m) => {
                self.model = m;
                let de = (self.entry.default_experiment)();
                self.st = St::Instantiated;
                self.start_time = de.start_time;
                self.stop_time = None;
                self.time = de.start_time;
                Ok(())
            }
            Err(e) => Err(self.model_fail(fname, e)),
        }
    }

    pub fn has_structural(&self, tunable_only: bool) -> bool {
        self.layout.vars.iter().any(|v| {
            v.causality == Causality::StructuralParameter
                && (!tunable_only || v.variability == Variability::Tunable)
        })
    }

    pub fn enter_configuration(&mut self, fname: &str) -> R {
        self.require(fname, &[St::Instantiated, St::StepMode])?;
        let from_step = self.st == St::StepMode;
        if !self.has_structural(from_step) {
            return Err(self.fail(
                fname,
                if from_step {
                    "the model has no tunable structural parameters"
                } else {
                    "the model has no structural parameters"
                },
            ));
        }
        self.st = if from_step {
            St::ReconfigurationMode
        } else {
            St::ConfigurationMode
        };
        Ok(())
    }

    pub fn exit_configuration(&mut self, fname: &str) -> R {
        self.require(fname, &[St::ConfigurationMode, St::ReconfigurationMode])?;
        self.st = if self.st == St::ConfigurationMode {
            St::Instantiated
        } else {
            St::StepMode
        };
        Ok(())
    }

    /// Advance from `t` to `t + h`.
    pub fn do_step(&mut self, fname: &str, t: f64, h: f64) -> R {
        self.require(fname, &[St::StepMode])?;
        if !h.is_finite() || h <= 0.0 {
            return Err(self.fail(
                fname,
                format!("communicationStepSize must be positive and finite, got {h}"),
            ));
        }
        if !t.is_finite() {
            return Err(self.fail(
                fname,
                format!("currentCommunicationPoint must be finite, got {t}"),
            ));
        }
        let expected = self.time;
        let tol = (1e-6 * h).max(8.0 * f64::EPSILON * expected.abs());
        if (t - expected).abs() > tol {
            return Err(self.fail(
                fname,
                format!("currentCommunicationPoint {t} does not match the expected communication point {expected} (tolerance {tol:e})"),
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return Err(self.fail(
                    fname,
                    format!("step to {} would exceed stopTime {stop}", t + h),
                ));
            }
        }
        let lg = &self.logger;
        let sink = |l: LogLevel, m: &str| model_log(lg, l, m);
        let log = Log { sink: &sink };
        match self.model.do_step(t, h, &log) {
            Ok(()) => {
                self.time = t + h;
                Ok(())
            }
            Err(e) => Err(self.model_fail(fname, e)),
        }
    }

    // ---- variable access -------------------------------------------------

    fn states_for_get(&self) -> &'static [St] {
        if self.fmi == 2 {
            &[
                St::InitializationMode,
                St::StepMode,
                St::Terminated,
                St::Error,
            ]
        } else {
            &[
                St::Instantiated,
                St::ConfigurationMode,
                St::InitializationMode,
                St::StepMode,
                St::ReconfigurationMode,
                St::Terminated,
                St::Error,
            ]
        }
    }

    pub fn check_get(&self, fname: &str) -> R {
        let allowed = self.states_for_get();
        self.require(fname, allowed)
    }

    /// Is variable `var` settable in the current state? (Causality /
    /// variability / initial rules of FMI 2.0 §4.2.4 and FMI 3.0 §2.3.)
    pub fn check_settable(&self, fname: &str, var: usize) -> R {
        let v = &self.layout.vars[var];
        let why = |s: &str| {
            Err(self.fail(
                fname,
                format!(
                    "variable {:?} ({:?}, {:?}) cannot be set {s}",
                    v.name, v.causality, v.variability
                ),
            ))
        };
        if v.variability == Variability::Constant {
            return why("(constant)");
        }
        if matches!(v.causality, Causality::Output | Causality::Local) && v.start == Start::None {
            return why("(it is calculated by the model)");
        }
        let structural = v.causality == Causality::StructuralParameter && self.fmi == 3;
        let param = matches!(
            v.causality,
            Causality::Parameter | Causality::StructuralParameter
        );
        let ok = match self.st {
            // initial = exact or approx, variability != constant
            St::Instantiated => true,
            St::ConfigurationMode => structural,
            St::ReconfigurationMode => structural && v.variability == Variability::Tunable,
            // initial = exact, or inputs; structural parameters only in configuration mode
            St::InitializationMode => !structural,
            St::StepMode => {
                v.causality == Causality::Input
                    || (param && !structural && v.variability == Variability::Tunable)
            }
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            why(&format!("in state {:?}", self.st))
        }
    }

    pub fn kind_name(k: VarKind) -> &'static str {
        match k {
            VarKind::Float64 => "Float64",
            VarKind::Int32 => "Int32",
            VarKind::Boolean => "Boolean",
            VarKind::String => "String",
        }
    }

    /// Read one element. Kind must have been checked by the caller.
    pub fn get_elem(&mut self, fname: &str, var: usize, elem: usize) -> R<Val> {
        let kind = self.layout.vars[var].kind;
        let r = match kind {
            VarKind::Float64 => self.model.get_f64(var, elem).map(Val::F64),
            VarKind::Int32 => self.model.get_i32(var, elem).map(Val::I32),
            VarKind::Boolean => self.model.get_bool(var, elem).map(Val::Bool),
            VarKind::String => self.model.get_str(var, elem).map(Val::Str),
        };
        r.map_err(|e| self.model_fail(fname, e))
    }

    /// Write one element. Kind and settability must have been checked.
    pub fn set_elem(&mut self, fname: &str, var: usize, elem: usize, v: Val) -> R {
        let r = match v {
            Val::F64(x) => self.model.set_f64(var, elem, x),
            Val::I32(x) => self.model.set_i32(var, elem, x),
            Val::Bool(x) => self.model.set_bool(var, elem, x),
            Val::Str(x) => self.model.set_str(var, elem, &x),
        };
        r.map_err(|e| self.model_fail(fname, e))
    }

    // ---- FMU state -------------------------------------------------------

    pub fn snapshot(&mut self, fname: &str) -> R<SavedState> {
        let bytes = self
            .model
            .save_state()
            .map_err(|e| self.model_fail(fname, e))?;
        Ok(SavedState {
            fmi: self.fmi,
            token: self.entry.token.to_string(),
            st: self.st,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            model: bytes,
        })
    }

    pub fn restore(&mut self, fname: &str, s: &SavedState) -> R {
        if s.token != self.entry.token || s.fmi != self.fmi {
            return Err(self.fail(
                fname,
                "the FMU state belongs to a different model or FMI version",
            ));
        }
        if let Err(e) = self.model.load_state(&s.model) {
            // load_state is atomic by contract: the model is unchanged
            return Err(self.fail(fname, format!("model refused the state: {e}")));
        }
        self.st = s.st;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        Ok(())
    }

    pub fn find_state(&self, p: *const std::ffi::c_void) -> Option<usize> {
        self.states
            .iter()
            .position(|b| std::ptr::eq(&**b as *const SavedState as *const std::ffi::c_void, p))
    }

    pub fn serialize_state(&self, s: &SavedState) -> Vec<u8> {
        state_blob::encode(s)
    }

    pub fn deserialize_state(&self, fname: &str, bytes: &[u8]) -> R<SavedState> {
        let s = state_blob::decode(bytes)
            .map_err(|e| self.fail(fname, format!("invalid serialized FMU state: {e}")))?;
        if s.token != self.entry.token {
            return Err(self.fail(
                fname,
                format!(
                    "serialized FMU state is for instantiation token {:?}, not {:?}",
                    s.token, self.entry.token
                ),
            ));
        }
        if s.fmi != self.fmi {
            return Err(self.fail(
                fname,
                format!(
                    "serialized FMU state is for FMI {}, not FMI {}",
                    s.fmi, self.fmi
                ),
            ));
        }
        Ok(s)
    }
}

fn model_log(lg: &Logger, level: LogLevel, msg: &str) {
    match level {
        LogLevel::Info => lg.log(Status::Ok, CAT_MODEL, msg),
        LogLevel::Warning => lg.log(Status::Warning, CAT_WARNING, msg),
        LogLevel::Error => lg.log(Status::Error, CAT_ERROR, msg),
    }
}
