//! FMI 2.0 Co-Simulation C API adapter.
//!
//! Type definitions follow the official headers `fmi2TypesPlatform.h`
//! ("default" platform) and `fmi2FunctionTypes.h` of FMI 2.0 (2.0.x, as
//! shipped with the Modelica Reference-FMUs). The `#[no_mangle]` symbols are
//! generated in the model crate by [`crate::export_fmus!`]; they forward to
//! the functions in [`imp`].
#![allow(
    non_camel_case_types,
    non_snake_case,
    non_upper_case_globals,
    clippy::missing_safety_doc,
    clippy::too_many_arguments
)]

use std::ffi::{c_char, c_int, c_uint, c_void};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;
pub type fmi2Status = c_int;
pub type fmi2Type = c_int;
pub type fmi2StatusKind = c_int;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;
pub const fmi2ModelExchange: fmi2Type = 0;
pub const fmi2CoSimulation: fmi2Type = 1;
pub const fmi2OK: fmi2Status = 0;
pub const fmi2Warning: fmi2Status = 1;
pub const fmi2Discard: fmi2Status = 2;
pub const fmi2Error: fmi2Status = 3;
pub const fmi2Fatal: fmi2Status = 4;
pub const fmi2Pending: fmi2Status = 5;
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2Terminated: fmi2StatusKind = 3;

/// `fmi2CallbackLogger` — variadic; we always pass `"%s"` as the format.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    ),
>;
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>;

#[repr(C)]
#[derive(Clone, Copy)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

#[repr(C)]
#[derive(Clone, Copy)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

/// Names of every function declared in `fmi2Functions.h` (44).
pub const FMI2_FUNCTIONS: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

pub mod imp {
    use super::*;
    use crate::ffi::*;
    use crate::instance::*;
    use crate::model::{InstanceContext, VarKind};
    use crate::registry::{find_model, ModelEntry, VR_TIME};
    use std::panic::{catch_unwind, AssertUnwindSafe};

    const PLATFORM: &[u8] = b"default\0";
    const VERSION: &[u8] = b"2.0\0";

    pub unsafe fn fmi2GetTypesPlatform() -> *const c_char {
        PLATFORM.as_ptr() as *const c_char
    }
    pub unsafe fn fmi2GetVersion() -> *const c_char {
        VERSION.as_ptr() as *const c_char
    }

    fn make_sink(cb: &fmi2CallbackFunctions, name: &str) -> Sink {
        let logger = cb.logger;
        let env = cb.componentEnvironment;
        let cname = c_string(name);
        Box::new(move |status: Status, cat: &str, msg: &str| {
            if let Some(f) = logger {
                let c = c_string(cat);
                let m = c_string(msg);
                // user text is never used as the format string
                unsafe {
                    f(
                        env,
                        cname.as_ptr(),
                        status as fmi2Status,
                        c.as_ptr(),
                        c"%s".as_ptr(),
                        m.as_ptr(),
                    )
                };
            }
        })
    }

    pub unsafe fn fmi2Instantiate(
        models: &'static [ModelEntry],
        instanceName: fmi2String,
        fmuType: fmi2Type,
        fmuGUID: fmi2String,
        fmuResourceLocation: fmi2String,
        functions: *const fmi2CallbackFunctions,
        _visible: fmi2Boolean,
        loggingOn: fmi2Boolean,
    ) -> fmi2Component {
        let r = catch_unwind(AssertUnwindSafe(|| {
            if functions.is_null() {
                return std::ptr::null_mut();
            }
            let cb = *functions; // copy: the struct need not outlive this call
            let name = match str_arg(instanceName, "instanceName") {
                Ok(n) => n.to_string(),
                Err(_) => String::from("?"),
            };
            let sink = make_sink(&cb, &name);
            let err = |m: String| {
                sink(
                    Status::Error,
                    "logStatusError",
                    &format!("fmi2Instantiate: {m}"),
                );
                std::ptr::null_mut()
            };
            if instanceName.is_null() {
                return err("instanceName is NULL".into());
            }
            if fmuType != fmi2CoSimulation {
                return err(format!("fmuType {fmuType} is not supported: this FMU only implements Co-Simulation (fmi2CoSimulation = 1)"));
            }
            let guid = match str_arg(fmuGUID, "fmuGUID") {
                Ok(g) => g,
                Err(e) => return err(e),
            };
            let Some(entry) = find_model(models, guid) else {
                let known: Vec<&str> = models.iter().map(|m| m.token).collect();
                return err(format!(
                    "unknown GUID {guid:?}; this library provides {known:?}"
                ));
            };
            let resource_dir = if fmuResourceLocation.is_null() {
                None
            } else {
                match str_arg(fmuResourceLocation, "fmuResourceLocation") {
                    Ok(u) => file_uri_to_path(u).filter(|p| p.is_dir()),
                    Err(e) => return err(e),
                }
            };
            let ctx = InstanceContext {
                instance_name: name.clone(),
                resource_dir,
                fmi_version: 2,
            };
            match Core::new(2, &name, entry, ctx, sink, loggingOn != fmi2False) {
                Some(core) => Box::into_raw(Box::new(core)) as fmi2Component,
                None => std::ptr::null_mut(),
            }
        }));
        r.unwrap_or(std::ptr::null_mut())
    }

    pub unsafe fn fmi2FreeInstance(c: fmi2Component) {
        if c.is_null() {
            return;
        }
        let _ = catch_unwind(AssertUnwindSafe(|| {
            let p = c as *mut Core;
            if (*p).magic != INSTANCE_MAGIC {
                return;
            }
            (*p).trace(|| "fmi2FreeInstance".into());
            (*p).magic = 0;
            drop(Box::from_raw(p));
        }));
    }

    pub unsafe fn fmi2SetDebugLogging(
        c: fmi2Component,
        loggingOn: fmi2Boolean,
        nCategories: usize,
        categories: *const fmi2String,
    ) -> fmi2Status {
        with_core(c, "fmi2SetDebugLogging", |core| {
            let f = "fmi2SetDebugLogging";
            let cats = arg(core, f, slice_arg(categories, nCategories, "categories"))?;
            let mut names = Vec::with_capacity(cats.len());
            for &p in cats {
                names.push(arg(core, f, str_arg(p, "category"))?.to_string());
            }
            core.set_debug_logging(f, loggingOn != fmi2False, &names)
        }) as fmi2Status
    }

    pub unsafe fn fmi2SetupExperiment(
        c: fmi2Component,
        _toleranceDefined: fmi2Boolean,
        _tolerance: fmi2Real,
        startTime: fmi2Real,
        stopTimeDefined: fmi2Boolean,
        stopTime: fmi2Real,
    ) -> fmi2Status {
        with_core(c, "fmi2SetupExperiment", |core| {
            let f = "fmi2SetupExperiment";
            core.require(f, &[St::Instantiated])?;
            if !startTime.is_finite() {
                return Err(core.fail(f, "startTime is not finite"));
            }
            if stopTimeDefined != fmi2False && (stopTime.is_nan() || stopTime < startTime) {
                return Err(core.fail(f, format!("stopTime {stopTime} < startTime {startTime}")));
            }
            core.start_time = startTime;
            core.time = startTime;
            core.stop_time = if stopTimeDefined != fmi2False {
                Some(stopTime)
            } else {
                None
            };
            Ok(())
        }) as fmi2Status
    }

    pub unsafe fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
        with_core(c, "fmi2EnterInitializationMode", |core| {
            let (s, e) = (core.start_time, core.stop_time);
            core.enter_initialization("fmi2EnterInitializationMode", s, e)
        }) as fmi2Status
    }
    pub unsafe fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
        with_core(c, "fmi2ExitInitializationMode", |core| {
            core.exit_initialization("fmi2ExitInitializationMode")
        }) as fmi2Status
    }
    pub unsafe fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
        with_core(c, "fmi2Terminate", |core| core.terminate("fmi2Terminate")) as fmi2Status
    }
    pub unsafe fn fmi2Reset(c: fmi2Component) -> fmi2Status {
        with_core(c, "fmi2Reset", |core| core.reset("fmi2Reset")) as fmi2Status
    }

    // ---- get / set ----------------------------------------------------------

    /// Resolve and type-check all VRs; `None` entries mean `time`.
    fn resolve(
        core: &Core,
        f: &str,
        vrs: &[fmi2ValueReference],
        kind: VarKind,
    ) -> R<Vec<Option<(usize, usize)>>> {
        let mut out = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            if vr == VR_TIME {
                if kind != VarKind::Float64 {
                    return Err(core.fail(
                        f,
                        format!(
                            "value reference {vr} (time) is a Real, not {}",
                            Core::kind_name(kind)
                        ),
                    ));
                }
                out.push(None);
                continue;
            }
            match core.layout.fmi2_lookup(vr) {
                None => return Err(core.fail(f, format!("unknown value reference {vr}"))),
                Some((var, e)) => {
                    let k = core.layout.vars[var].kind;
                    if k != kind {
                        return Err(core.fail(
                            f,
                            format!(
                                "value reference {vr} ({}) is of type {}, not {}",
                                core.layout.fmi2_name(var, e),
                                Core::kind_name(k),
                                Core::kind_name(kind)
                            ),
                        ));
                    }
                    out.push(Some((var, e)));
                }
            }
        }
        Ok(out)
    }

    unsafe fn get_values<T>(
        c: fmi2Component,
        f: &'static str,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *mut T,
        kind: VarKind,
        conv: impl Fn(Val) -> T,
    ) -> fmi2Status {
        with_core(c, f, |core| {
            core.check_get(f)?;
            let vrs = arg(core, f, slice_arg(vr, nvr, "vr"))?;
            let out = arg(core, f, slice_mut_arg(value, nvr, "value"))?;
            let targets = resolve(core, f, vrs, kind)?;
            for (i, t) in targets.into_iter().enumerate() {
                let v = match t {
                    None => Val::F64(core.time),
                    Some((var, e)) => core.get_elem(f, var, e)?,
                };
                out[i] = conv(v);
            }
            Ok(())
        }) as fmi2Status
    }

    unsafe fn set_values<T: Copy>(
        c: fmi2Component,
        f: &'static str,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *const T,
        kind: VarKind,
        conv: impl Fn(&Core, T) -> R<Val>,
    ) -> fmi2Status {
        with_core(c, f, |core| {
            let vrs = arg(core, f, slice_arg(vr, nvr, "vr"))?;
            let vals = arg(core, f, slice_arg(value, nvr, "value"))?;
            let targets = resolve(core, f, vrs, kind)?;
            let mut staged = Vec::with_capacity(nvr);
            for (i, t) in targets.iter().enumerate() {
                match t {
                    None => return Err(core.fail(
                        f,
                        "time (value reference 0) is the independent variable and cannot be set",
                    )),
                    Some((var, e)) => {
                        core.check_settable(f, *var)?;
                        staged.push((*var, *e, conv(core, vals[i])?));
                    }
                }
            }
            for (var, e, v) in staged {
                core.set_elem(f, var, e, v)?;
            }
            Ok(())
        }) as fmi2Status
    }

    pub unsafe fn fmi2GetReal(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *mut fmi2Real,
    ) -> fmi2Status {
        get_values(c, "fmi2GetReal", vr, nvr, value, VarKind::Float64, |v| {
            if let Val::F64(x) = v {
                x
            } else {
                f64::NAN
            }
        })
    }
    pub unsafe fn fmi2GetInteger(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *mut fmi2Integer,
    ) -> fmi2Status {
        get_values(c, "fmi2GetInteger", vr, nvr, value, VarKind::Int32, |v| {
            if let Val::I32(x) = v {
                x
            } else {
                0
            }
        })
    }
    pub unsafe fn fmi2GetBoolean(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *mut fmi2Boolean,
    ) -> fmi2Status {
        get_values(c, "fmi2GetBoolean", vr, nvr, value, VarKind::Boolean, |v| {
            if let Val::Bool(true) = v {
                fmi2True
            } else {
                fmi2False
            }
        })
    }
    pub unsafe fn fmi2GetString(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *mut fmi2String,
    ) -> fmi2Status {
        let f = "fmi2GetString";
        with_core(c, f, |core| {
            core.check_get(f)?;
            let vrs = arg(core, f, slice_arg(vr, nvr, "vr"))?;
            let out = arg(core, f, slice_mut_arg(value, nvr, "value"))?;
            let targets = resolve(core, f, vrs, VarKind::String)?;
            let mut buf = Vec::with_capacity(nvr);
            for t in targets.into_iter().flatten() {
                let (var, e) = t;
                if let Val::Str(s) = core.get_elem(f, var, e)? {
                    buf.push(c_string(&s));
                }
            }
            // strings stay valid until the next GetString call on this instance
            core.string_buf = buf;
            for (i, s) in core.string_buf.iter().enumerate() {
                out[i] = s.as_ptr();
            }
            Ok(())
        }) as fmi2Status
    }

    pub unsafe fn fmi2SetReal(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *const fmi2Real,
    ) -> fmi2Status {
        set_values(
            c,
            "fmi2SetReal",
            vr,
            nvr,
            value,
            VarKind::Float64,
            |_, x| Ok(Val::F64(x)),
        )
    }
    pub unsafe fn fmi2SetInteger(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *const fmi2Integer,
    ) -> fmi2Status {
        set_values(
            c,
            "fmi2SetInteger",
            vr,
            nvr,
            value,
            VarKind::Int32,
            |_, x| Ok(Val::I32(x)),
        )
    }
    pub unsafe fn fmi2SetBoolean(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *const fmi2Boolean,
    ) -> fmi2Status {
        set_values(
            c,
            "fmi2SetBoolean",
            vr,
            nvr,
            value,
            VarKind::Boolean,
            |_, x| Ok(Val::Bool(x != fmi2False)),
        )
    }
    pub unsafe fn fmi2SetString(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *const fmi2String,
    ) -> fmi2Status {
        set_values(
            c,
            "fmi2SetString",
            vr,
            nvr,
            value,
            VarKind::String,
            |core, p| {
                Ok(Val::Str(
                    arg(core, "fmi2SetString", str_arg(p, "value"))?.to_string(),
                ))
            },
        )
    }

    // ---- FMU state ----------------------------------------------------------

    pub unsafe fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
        let f = "fmi2GetFMUstate";
        with_core(c, f, |core| {
            if FMUstate.is_null() {
                return Err(core.fail(f, "FMUstate is NULL"));
            }
            let existing = *FMUstate;
            let idx = if existing.is_null() {
                None
            } else {
                match core.find_state(existing) {
                    Some(i) => Some(i),
                    None => {
                        return Err(
                            core.fail(f, "*FMUstate is neither NULL nor a state of this instance")
                        )
                    }
                }
            };
            let snap = core.snapshot(f)?;
            match idx {
                Some(i) => *core.states[i] = snap,
                None => {
                    let b = Box::new(snap);
                    let p = &*b as *const SavedState as fmi2FMUstate;
                    core.states.push(b);
                    *FMUstate = p;
                }
            }
            Ok(())
        }) as fmi2Status
    }

    pub unsafe fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
        let f = "fmi2SetFMUstate";
        with_core(c, f, |core| {
            let Some(i) = core.find_state(FMUstate) else {
                return Err(core.fail(f, "FMUstate is not a state of this instance"));
            };
            let s = (*core.states[i]).clone();
            core.restore(f, &s)
        }) as fmi2Status
    }

    pub unsafe fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
        let f = "fmi2FreeFMUstate";
        with_core(c, f, |core| {
            if FMUstate.is_null() {
                return Err(core.fail(f, "FMUstate is NULL"));
            }
            if (*FMUstate).is_null() {
                return Ok(());
            }
            let Some(i) = core.find_state(*FMUstate) else {
                return Err(core.fail(f, "*FMUstate is not a state of this instance"));
            };
            core.states.remove(i);
            *FMUstate = std::ptr::null_mut();
            Ok(())
        }) as fmi2Status
    }

    pub unsafe fn fmi2SerializedFMUstateSize(
        c: fmi2Component,
        FMUstate: fmi2FMUstate,
        size: *mut usize,
    ) -> fmi2Status {
        let f = "fmi2SerializedFMUstateSize";
        with_core(c, f, |core| {
            if size.is_null() {
                return Err(core.fail(f, "size is NULL"));
            }
            let Some(i) = core.find_state(FMUstate) else {
                return Err(core.fail(f, "FMUstate is not a state of this instance"));
            };
            *size = core.serialize_state(&core.states[i]).len();
            Ok(())
        }) as fmi2Status
    }

    pub unsafe fn fmi2SerializeFMUstate(
        c: fmi2Component,
        FMUstate: fmi2FMUstate,
        serializedState: *mut fmi2Byte,
        size: usize,
    ) -> fmi2Status {
        let f = "fmi2SerializeFMUstate";
        with_core(c, f, |core| {
            let Some(i) = core.find_state(FMUstate) else {
                return Err(core.fail(f, "FMUstate is not a state of this instance"));
            };
            let bytes = core.serialize_state(&core.states[i]);
            if size != bytes.len() {
                return Err(core.fail(f, format!("size is {size}, but the serialized state has {} bytes (see SerializedFMUstateSize)", bytes.len())));
            }
            let out = arg(
                core,
                f,
                slice_mut_arg(serializedState as *mut u8, size, "serializedState"),
            )?;
            out.copy_from_slice(&bytes);
            Ok(())
        }) as fmi2Status
    }

    pub unsafe fn fmi2DeSerializeFMUstate(
        c: fmi2Component,
        serializedState: *const fmi2Byte,
        size: usize,
        FMUstate: *mut fmi2FMUstate,
    ) -> fmi2Status {
        let f = "fmi2DeSerializeFMUstate";
        with_core(c, f, |core| {
            if FMUstate.is_null() {
                return Err(core.fail(f, "FMUstate is NULL"));
            }
            let bytes = arg(
                core,
                f,
                slice_arg(serializedState as *const u8, size, "serializedState"),
            )?;
            let s = core.deserialize_state(f, bytes)?;
            let existing = *FMUstate;
            if !existing.is_null() {
                if let Some(i) = core.find_state(existing) {
                    *core.states[i] = s;
                    return Ok(());
                }
            }
            let b = Box::new(s);
            *FMUstate = &*b as *const SavedState as fmi2FMUstate;
            core.states.push(b);
            Ok(())
        }) as fmi2Status
    }

    // ---- unsupported ----------------------------------------------------------

    unsafe fn unsupported(c: fmi2Component, f: &'static str, why: &'static str) -> fmi2Status {
        with_core(c, f, |core| {
            Err(core.fail(f, format!("not supported: {why}")))
        }) as fmi2Status
    }
    const ME: &str = "this FMU implements Co-Simulation only (no Model Exchange)";

    pub unsafe fn fmi2GetDirectionalDerivative(
        c: fmi2Component,
        _vUnknown_ref: *const fmi2ValueReference,
        _nUnknown: usize,
        _vKnown_ref: *const fmi2ValueReference,
        _nKnown: usize,
        _dvKnown: *const fmi2Real,
        _dvUnknown: *mut fmi2Real,
    ) -> fmi2Status {
        unsupported(
            c,
            "fmi2GetDirectionalDerivative",
            "providesDirectionalDerivative=false",
        )
    }
    pub unsafe fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
        unsupported(c, "fmi2EnterEventMode", ME)
    }
    pub unsafe fn fmi2NewDiscreteStates(
        c: fmi2Component,
        _eventInfo: *mut fmi2EventInfo,
    ) -> fmi2Status {
        unsupported(c, "fmi2NewDiscreteStates", ME)
    }
    pub unsafe fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
        unsupported(c, "fmi2EnterContinuousTimeMode", ME)
    }
    pub unsafe fn fmi2CompletedIntegratorStep(
        c: fmi2Component,
        _noSet: fmi2Boolean,
        _enterEventMode: *mut fmi2Boolean,
        _terminateSimulation: *mut fmi2Boolean,
    ) -> fmi2Status {
        unsupported(c, "fmi2CompletedIntegratorStep", ME)
    }
    pub unsafe fn fmi2SetTime(c: fmi2Component, _time: fmi2Real) -> fmi2Status {
        unsupported(c, "fmi2SetTime", ME)
    }
    pub unsafe fn fmi2SetContinuousStates(
        c: fmi2Component,
        _x: *const fmi2Real,
        _nx: usize,
    ) -> fmi2Status {
        unsupported(c, "fmi2SetContinuousStates", ME)
    }
    pub unsafe fn fmi2GetDerivatives(
        c: fmi2Component,
        _derivatives: *mut fmi2Real,
        _nx: usize,
    ) -> fmi2Status {
        unsupported(c, "fmi2GetDerivatives", ME)
    }
    pub unsafe fn fmi2GetEventIndicators(
        c: fmi2Component,
        _eventIndicators: *mut fmi2Real,
        _ni: usize,
    ) -> fmi2Status {
        unsupported(c, "fmi2GetEventIndicators", ME)
    }
    pub unsafe fn fmi2GetContinuousStates(
        c: fmi2Component,
        _x: *mut fmi2Real,
        _nx: usize,
    ) -> fmi2Status {
        unsupported(c, "fmi2GetContinuousStates", ME)
    }
    pub unsafe fn fmi2GetNominalsOfContinuousStates(
        c: fmi2Component,
        _x_nominal: *mut fmi2Real,
        _nx: usize,
    ) -> fmi2Status {
        unsupported(c, "fmi2GetNominalsOfContinuousStates", ME)
    }
    pub unsafe fn fmi2SetRealInputDerivatives(
        c: fmi2Component,
        _vr: *const fmi2ValueReference,
        _nvr: usize,
        _order: *const fmi2Integer,
        _value: *const fmi2Real,
    ) -> fmi2Status {
        unsupported(
            c,
            "fmi2SetRealInputDerivatives",
            "canInterpolateInputs=false",
        )
    }
    pub unsafe fn fmi2GetRealOutputDerivatives(
        c: fmi2Component,
        _vr: *const fmi2ValueReference,
        _nvr: usize,
        _order: *const fmi2Integer,
        _value: *mut fmi2Real,
    ) -> fmi2Status {
        unsupported(
            c,
            "fmi2GetRealOutputDerivatives",
            "maxOutputDerivativeOrder=0",
        )
    }

    // ---- co-simulation ----------------------------------------------------------

    pub unsafe fn fmi2DoStep(
        c: fmi2Component,
        currentCommunicationPoint: fmi2Real,
        communicationStepSize: fmi2Real,
        _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    ) -> fmi2Status {
        with_core(c, "fmi2DoStep", |core| {
            core.do_step(
                "fmi2DoStep",
                currentCommunicationPoint,
                communicationStepSize,
            )
        }) as fmi2Status
    }
    pub unsafe fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
        unsupported(
            c,
            "fmi2CancelStep",
            "fmi2DoStep is synchronous and never returns fmi2Pending",
        )
    }

    fn status_kind_check(core: &Core, f: &str, s: fmi2StatusKind) -> R {
        core.require(f, &[St::StepMode, St::Terminated, St::Error])?;
        if !(0..=3).contains(&s) {
            return Err(core.fail(f, format!("invalid fmi2StatusKind {s}")));
        }
        Ok(())
    }

    pub unsafe fn fmi2GetStatus(
        c: fmi2Component,
        s: fmi2StatusKind,
        value: *mut fmi2Status,
    ) -> fmi2Status {
        let f = "fmi2GetStatus";
        with_core(c, f, |core| {
            status_kind_check(core, f, s)?;
            if value.is_null() {
                return Err(core.fail(f, "value is NULL"));
            }
            // only meaningful after fmi2Pending, which this FMU never returns
            Err(Fail(Status::Discard))
        }) as fmi2Status
    }
    pub unsafe fn fmi2GetRealStatus(
        c: fmi2Component,
        s: fmi2StatusKind,
        value: *mut fmi2Real,
    ) -> fmi2Status {
        let f = "fmi2GetRealStatus";
        with_core(c, f, |core| {
            status_kind_check(core, f, s)?;
            if value.is_null() {
                return Err(core.fail(f, "value is NULL"));
            }
            if s == fmi2LastSuccessfulTime {
                *value = core.time;
                Ok(())
            } else {
                Err(Fail(Status::Discard))
            }
        }) as fmi2Status
    }
    pub unsafe fn fmi2GetIntegerStatus(
        c: fmi2Component,
        s: fmi2StatusKind,
        value: *mut fmi2Integer,
    ) -> fmi2Status {
        let f = "fmi2GetIntegerStatus";
        with_core(c, f, |core| {
            status_kind_check(core, f, s)?;
            let _ = value;
            Err(Fail(Status::Discard))
        }) as fmi2Status
    }
    pub unsafe fn fmi2GetBooleanStatus(
        c: fmi2Component,
        s: fmi2StatusKind,
        value: *mut fmi2Boolean,
    ) -> fmi2Status {
        let f = "fmi2GetBooleanStatus";
        with_core(c, f, |core| {
            status_kind_check(core, f, s)?;
            if value.is_null() {
                return Err(core.fail(f, "value is NULL"));
            }
            if s == fmi2Terminated {
                *value = fmi2False; // the slave never requests termination
                Ok(())
            } else {
                Err(Fail(Status::Discard))
            }
        }) as fmi2Status
    }
    pub unsafe fn fmi2GetStringStatus(
        c: fmi2Component,
        s: fmi2StatusKind,
        value: *mut fmi2String,
    ) -> fmi2Status {
        let f = "fmi2GetStringStatus";
        with_core(c, f, |core| {
            status_kind_check(core, f, s)?;
            let _ = value;
            Err(Fail(Status::Discard))
        }) as fmi2Status
    }
}
