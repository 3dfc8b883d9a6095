//! FMI 3.0 Co-Simulation C API adapter.
//!
//! Type definitions follow the official headers `fmi3PlatformTypes.h` and
//! `fmi3FunctionTypes.h` of FMI 3.0 (`fmi3Version "3.0"`, as shipped with the
//! Modelica Reference-FMUs). The `#[no_mangle]` symbols are generated in the
//! model crate by [`crate::export_fmus!`]; they forward to [`imp`].
#![allow(
    non_camel_case_types,
    non_snake_case,
    non_upper_case_globals,
    clippy::missing_safety_doc,
    clippy::too_many_arguments
)]

use std::ffi::{c_char, c_int, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C `bool` (1 byte).
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;
/// C enums are `int`-sized on the supported platforms.
pub type fmi3Status = c_int;
pub type fmi3DependencyKind = c_int;
pub type fmi3IntervalQualifier = c_int;

pub const fmi3OK: fmi3Status = 0;
pub const fmi3Warning: fmi3Status = 1;
pub const fmi3Discard: fmi3Status = 2;
pub const fmi3Error: fmi3Status = 3;
pub const fmi3Fatal: fmi3Status = 4;
pub const fmi3Dependent: fmi3DependencyKind = 5;

pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// Names of every function declared in `fmi3Functions.h` (75).
pub const FMI3_FUNCTIONS: &[&str] = &[
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

pub mod imp {
    use super::*;
    use crate::ffi::*;
    use crate::instance::*;
    use crate::model::{Causality, InstanceContext, VarKind};
    use crate::registry::{find_model, ModelEntry, VR_TIME};
    use std::panic::{catch_unwind, AssertUnwindSafe};

    const VERSION: &[u8] = b"3.0\0";

    pub unsafe fn fmi3GetVersion() -> *const c_char {
        VERSION.as_ptr() as *const c_char
    }

    fn make_sink(cb: fmi3LogMessageCallback, env: fmi3InstanceEnvironment) -> Sink {
        Box::new(move |status: Status, cat: &str, msg: &str| {
            if let Some(f) = cb {
                let c = c_string(cat);
                let m = c_string(msg);
                unsafe { f(env, status as fmi3Status, c.as_ptr(), m.as_ptr()) };
            }
        })
    }

    fn refuse(
        logMessage: fmi3LogMessageCallback,
        env: fmi3InstanceEnvironment,
        f: &str,
        why: &str,
    ) -> fmi3Instance {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            make_sink(logMessage, env)(Status::Error, "logStatusError", &format!("{f}: {why}"))
        }));
        std::ptr::null_mut()
    }

    pub unsafe fn fmi3InstantiateModelExchange(
        _instanceName: fmi3String,
        _instantiationToken: fmi3String,
        _resourcePath: fmi3String,
        _visible: fmi3Boolean,
        _loggingOn: fmi3Boolean,
        instanceEnvironment: fmi3InstanceEnvironment,
        logMessage: fmi3LogMessageCallback,
    ) -> fmi3Instance {
        refuse(
            logMessage,
            instanceEnvironment,
            "fmi3InstantiateModelExchange",
            "not supported: this FMU implements Co-Simulation only",
        )
    }

    pub unsafe fn fmi3InstantiateScheduledExecution(
        _instanceName: fmi3String,
        _instantiationToken: fmi3String,
        _resourcePath: fmi3String,
        _visible: fmi3Boolean,
        _loggingOn: fmi3Boolean,
        instanceEnvironment: fmi3InstanceEnvironment,
        logMessage: fmi3LogMessageCallback,
        _clockUpdate: fmi3ClockUpdateCallback,
        _lockPreemption: fmi3LockPreemptionCallback,
        _unlockPreemption: fmi3UnlockPreemptionCallback,
    ) -> fmi3Instance {
        refuse(
            logMessage,
            instanceEnvironment,
            "fmi3InstantiateScheduledExecution",
            "not supported: this FMU implements Co-Simulation only",
        )
    }

    pub unsafe fn fmi3InstantiateCoSimulation(
        models: &'static [ModelEntry],
        instanceName: fmi3String,
        instantiationToken: fmi3String,
        resourcePath: fmi3String,
        _visible: fmi3Boolean,
        loggingOn: fmi3Boolean,
        eventModeUsed: fmi3Boolean,
        _earlyReturnAllowed: fmi3Boolean,
        _requiredIntermediateVariables: *const fmi3ValueReference,
        _nRequiredIntermediateVariables: usize,
        instanceEnvironment: fmi3InstanceEnvironment,
        logMessage: fmi3LogMessageCallback,
        _intermediateUpdate: fmi3IntermediateUpdateCallback,
    ) -> fmi3Instance {
        let f = "fmi3InstantiateCoSimulation";
        let r = catch_unwind(AssertUnwindSafe(|| {
            let name = match str_arg(instanceName, "instanceName") {
                Ok(n) => n.to_string(),
                Err(e) => return refuse(logMessage, instanceEnvironment, f, &e),
            };
            if eventModeUsed {
                return refuse(
                    logMessage,
                    instanceEnvironment,
                    f,
                    "eventModeUsed=true is not supported (hasEventMode=false)",
                );
            }
            let token = match str_arg(instantiationToken, "instantiationToken") {
                Ok(t) => t,
                Err(e) => return refuse(logMessage, instanceEnvironment, f, &e),
            };
            let Some(entry) = find_model(models, token) else {
                let known: Vec<&str> = models.iter().map(|m| m.token).collect();
                return refuse(
                    logMessage,
                    instanceEnvironment,
                    f,
                    &format!(
                        "unknown instantiationToken {token:?}; this library provides {known:?}"
                    ),
                );
            };
            let resource_dir = if resourcePath.is_null() {
                None
            } else {
                match str_arg(resourcePath, "resourcePath") {
                    Ok(p) => Some(std::path::PathBuf::from(p)).filter(|p| p.is_dir()),
                    Err(e) => return refuse(logMessage, instanceEnvironment, f, &e),
                }
            };
            let ctx = InstanceContext {
                instance_name: name.clone(),
                resource_dir,
                fmi_version: 3,
            };
            match Core::new(
                3,
                &name,
                entry,
                ctx,
                make_sink(logMessage, instanceEnvironment),
                loggingOn,
            ) {
                Some(core) => Box::into_raw(Box::new(core)) as fmi3Instance,
                None => std::ptr::null_mut(),
            }
        }));
        r.unwrap_or(std::ptr::null_mut())
    }

    pub unsafe fn fmi3FreeInstance(instance: fmi3Instance) {
        if instance.is_null() {
            return;
        }
        let _ = catch_unwind(AssertUnwindSafe(|| {
            let p = instance as *mut Core;
            if (*p).magic != INSTANCE_MAGIC {
                return;
            }
            (*p).trace(|| "fmi3FreeInstance".into());
            (*p).magic = 0;
            drop(Box::from_raw(p));
        }));
    }

    pub unsafe fn fmi3SetDebugLogging(
        instance: fmi3Instance,
        loggingOn: fmi3Boolean,
        nCategories: usize,
        categories: *const fmi3String,
    ) -> fmi3Status {
        let f = "fmi3SetDebugLogging";
        with_core(instance, f, |core| {
            let cats = arg(core, f, slice_arg(categories, nCategories, "categories"))?;
            let mut names = Vec::with_capacity(cats.len());
            for &p in cats {
                names.push(arg(core, f, str_arg(p, "category"))?.to_string());
            }
            core.set_debug_logging(f, loggingOn, &names)
        }) as fmi3Status
    }

    pub unsafe fn fmi3EnterInitializationMode(
        instance: fmi3Instance,
        _toleranceDefined: fmi3Boolean,
        _tolerance: fmi3Float64,
        startTime: fmi3Float64,
        stopTimeDefined: fmi3Boolean,
        stopTime: fmi3Float64,
    ) -> fmi3Status {
        let f = "fmi3EnterInitializationMode";
        with_core(instance, f, |core| {
            core.enter_initialization(
                f,
                startTime,
                if stopTimeDefined {
                    Some(stopTime)
                } else {
                    None
                },
            )
        }) as fmi3Status
    }
    pub unsafe fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
        with_core(instance, "fmi3ExitInitializationMode", |core| {
            core.exit_initialization("fmi3ExitInitializationMode")
        }) as fmi3Status
    }
    pub unsafe fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
        with_core(instance, "fmi3Terminate", |core| {
            core.terminate("fmi3Terminate")
        }) as fmi3Status
    }
    pub unsafe fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
        with_core(instance, "fmi3Reset", |core| core.reset("fmi3Reset")) as fmi3Status
    }
    pub unsafe fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
        with_core(instance, "fmi3EnterConfigurationMode", |core| {
            core.enter_configuration("fmi3EnterConfigurationMode")
        }) as fmi3Status
    }
    pub unsafe fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
        with_core(instance, "fmi3ExitConfigurationMode", |core| {
            core.exit_configuration("fmi3ExitConfigurationMode")
        }) as fmi3Status
    }

    // ---- get / set ----------------------------------------------------------

    /// Resolve VRs to variables (None = time) for the requested type; returns
    /// the targets and their total element count.
    fn resolve(
        core: &Core,
        f: &str,
        vrs: &[fmi3ValueReference],
        kind: Option<VarKind>,
        type_name: &str,
    ) -> R<(Vec<Option<usize>>, usize)> {
        let mut out = Vec::with_capacity(vrs.len());
        let mut n = 0usize;
        for &vr in vrs {
            if vr == VR_TIME {
                if kind != Some(VarKind::Float64) {
                    return Err(core.fail(
                        f,
                        format!("value reference {vr} (time) is a Float64, not {type_name}"),
                    ));
                }
                out.push(None);
                n += 1;
                continue;
            }
            match core.layout.fmi3_lookup(vr) {
                None => return Err(core.fail(f, format!("unknown value reference {vr}"))),
                Some(var) => {
                    let v = &core.layout.vars[var];
                    if Some(v.kind) != kind {
                        return Err(core.fail(
                            f,
                            format!(
                                "value reference {vr} ({}) is of type {}, not {type_name}",
                                v.name,
                                Core::kind_name(v.kind)
                            ),
                        ));
                    }
                    out.push(Some(var));
                    n += v.len;
                }
            }
        }
        Ok((out, n))
    }

    unsafe fn get_values<T>(
        instance: fmi3Instance,
        f: &'static str,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *mut T,
        nValues: usize,
        kind: Option<VarKind>,
        type_name: &'static str,
        conv: impl Fn(Val) -> T,
    ) -> fmi3Status {
        with_core(instance, f, |core| {
            core.check_get(f)?;
            let vrs = arg(core, f, slice_arg(vr, nvr, "valueReferences"))?;
            let (targets, n) = resolve(core, f, vrs, kind, type_name)?;
            if n != nValues {
                return Err(core.fail(
                    f,
                    format!("nValues is {nValues}, but the value references have {n} elements"),
                ));
            }
            let out = arg(core, f, slice_mut_arg(values, nValues, "values"))?;
            let mut k = 0;
            for t in targets {
                match t {
                    None => {
                        out[k] = conv(Val::F64(core.time));
                        k += 1;
                    }
                    Some(var) => {
                        for e in 0..core.layout.vars[var].len {
                            out[k] = conv(core.get_elem(f, var, e)?);
                            k += 1;
                        }
                    }
                }
            }
            Ok(())
        }) as fmi3Status
    }

    unsafe fn set_values<T: Copy>(
        instance: fmi3Instance,
        f: &'static str,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *const T,
        nValues: usize,
        kind: Option<VarKind>,
        type_name: &'static str,
        conv: impl Fn(&Core, T) -> R<Val>,
    ) -> fmi3Status {
        with_core(instance, f, |core| {
            let vrs = arg(core, f, slice_arg(vr, nvr, "valueReferences"))?;
            let (targets, n) = resolve(core, f, vrs, kind, type_name)?;
            if n != nValues {
                return Err(core.fail(
                    f,
                    format!("nValues is {nValues}, but the value references have {n} elements"),
                ));
            }
            let vals = arg(core, f, slice_arg(values, nValues, "values"))?;
            let mut staged = Vec::with_capacity(nValues);
            let mut k = 0;
            for t in targets {
                let Some(var) = t else {
                    return Err(core.fail(
                        f,
                        "time (value reference 0) is the independent variable and cannot be set",
                    ));
                };
                core.check_settable(f, var)?;
                for e in 0..core.layout.vars[var].len {
                    staged.push((var, e, conv(core, vals[k])?));
                    k += 1;
                }
            }
            for (var, e, v) in staged {
                core.set_elem(f, var, e, v)?;
            }
            Ok(())
        }) as fmi3Status
    }

    macro_rules! absent_type {
        ($get:ident, $set:ident, $t:ty, $name:literal) => {
            pub unsafe fn $get(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                values: *mut $t,
                nValues: usize,
            ) -> fmi3Status {
                get_values(
                    instance,
                    stringify!($get),
                    vr,
                    nvr,
                    values,
                    nValues,
                    None,
                    $name,
                    |_| <$t>::default(),
                )
            }
            pub unsafe fn $set(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                values: *const $t,
                nValues: usize,
            ) -> fmi3Status {
                set_values(
                    instance,
                    stringify!($set),
                    vr,
                    nvr,
                    values,
                    nValues,
                    None,
                    $name,
                    |core, _| {
                        Err(core.fail(
                            stringify!($set),
                            concat!("this FMU has no ", $name, " variables"),
                        ))
                    },
                )
            }
        };
    }
    absent_type!(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, "Float32");
    absent_type!(fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8");
    absent_type!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8");
    absent_type!(fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16");
    absent_type!(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, "UInt16");
    absent_type!(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, "UInt32");
    absent_type!(fmi3GetInt64, fmi3SetInt64, fmi3Int64, "Int64");
    absent_type!(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, "UInt64");

    pub unsafe fn fmi3GetFloat64(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *mut fmi3Float64,
        nValues: usize,
    ) -> fmi3Status {
        get_values(
            instance,
            "fmi3GetFloat64",
            vr,
            nvr,
            values,
            nValues,
            Some(VarKind::Float64),
            "Float64",
            |v| if let Val::F64(x) = v { x } else { f64::NAN },
        )
    }
    pub unsafe fn fmi3GetInt32(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *mut fmi3Int32,
        nValues: usize,
    ) -> fmi3Status {
        get_values(
            instance,
            "fmi3GetInt32",
            vr,
            nvr,
            values,
            nValues,
            Some(VarKind::Int32),
            "Int32",
            |v| if let Val::I32(x) = v { x } else { 0 },
        )
    }
    pub unsafe fn fmi3GetBoolean(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *mut fmi3Boolean,
        nValues: usize,
    ) -> fmi3Status {
        get_values(
            instance,
            "fmi3GetBoolean",
            vr,
            nvr,
            values,
            nValues,
            Some(VarKind::Boolean),
            "Boolean",
            |v| matches!(v, Val::Bool(true)),
        )
    }
    pub unsafe fn fmi3GetString(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *mut fmi3String,
        nValues: usize,
    ) -> fmi3Status {
        let f = "fmi3GetString";
        with_core(instance, f, |core| {
            core.check_get(f)?;
            let vrs = arg(core, f, slice_arg(vr, nvr, "valueReferences"))?;
            let (targets, n) = resolve(core, f, vrs, Some(VarKind::String), "String")?;
            if n != nValues {
                return Err(core.fail(
                    f,
                    format!("nValues is {nValues}, but the value references have {n} elements"),
                ));
            }
            let out = arg(core, f, slice_mut_arg(values, nValues, "values"))?;
            let mut buf = Vec::with_capacity(n);
            for var in targets.into_iter().flatten() {
                for e in 0..core.layout.vars[var].len {
                    if let Val::Str(s) = core.get_elem(f, var, e)? {
                        buf.push(c_string(&s));
                    }
                }
            }
            core.string_buf = buf;
            for (i, s) in core.string_buf.iter().enumerate() {
                out[i] = s.as_ptr();
            }
            Ok(())
        }) as fmi3Status
    }
    pub unsafe fn fmi3GetBinary(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _valueSizes: *mut usize,
        values: *mut fmi3Binary,
        nValues: usize,
    ) -> fmi3Status {
        get_values(
            instance,
            "fmi3GetBinary",
            vr,
            nvr,
            values,
            nValues,
            None,
            "Binary",
            |_| std::ptr::null(),
        )
    }

    pub unsafe fn fmi3SetFloat64(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *const fmi3Float64,
        nValues: usize,
    ) -> fmi3Status {
        set_values(
            instance,
            "fmi3SetFloat64",
            vr,
            nvr,
            values,
            nValues,
            Some(VarKind::Float64),
            "Float64",
            |_, x| Ok(Val::F64(x)),
        )
    }
    pub unsafe fn fmi3SetInt32(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *const fmi3Int32,
        nValues: usize,
    ) -> fmi3Status {
        set_values(
            instance,
            "fmi3SetInt32",
            vr,
            nvr,
            values,
            nValues,
            Some(VarKind::Int32),
            "Int32",
            |_, x| Ok(Val::I32(x)),
        )
    }
    pub unsafe fn fmi3SetBoolean(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *const fmi3Boolean,
        nValues: usize,
    ) -> fmi3Status {
        // read as bytes: a C caller may pass values other than 0/1, which would be UB as Rust bool
        set_values(
            instance,
            "fmi3SetBoolean",
            vr,
            nvr,
            values as *const u8,
            nValues,
            Some(VarKind::Boolean),
            "Boolean",
            |_, x| Ok(Val::Bool(x != 0)),
        )
    }
    pub unsafe fn fmi3SetString(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        values: *const fmi3String,
        nValues: usize,
    ) -> fmi3Status {
        set_values(
            instance,
            "fmi3SetString",
            vr,
            nvr,
            values,
            nValues,
            Some(VarKind::String),
            "String",
            |core, p| {
                Ok(Val::Str(
                    arg(core, "fmi3SetString", str_arg(p, "value"))?.to_string(),
                ))
            },
        )
    }
    pub unsafe fn fmi3SetBinary(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _valueSizes: *const usize,
        values: *const fmi3Binary,
        nValues: usize,
    ) -> fmi3Status {
        set_values(
            instance,
            "fmi3SetBinary",
            vr,
            nvr,
            values,
            nValues,
            None,
            "Binary",
            |core, _| Err(core.fail("fmi3SetBinary", "this FMU has no Binary variables")),
        )
    }

    // ---- clocks (none) -------------------------------------------------------------

    /// Clock functions: OK for an empty list, otherwise every VR is unknown
    /// or not a clock (this FMU declares no clocks).
    unsafe fn no_clocks(
        instance: fmi3Instance,
        f: &'static str,
        vr: *const fmi3ValueReference,
        nvr: usize,
    ) -> fmi3Status {
        with_core(instance, f, |core| {
            let vrs = arg(core, f, slice_arg(vr, nvr, "valueReferences"))?;
            if let Some(&v) = vrs.first() {
                let what = if v == VR_TIME || core.layout.fmi3_lookup(v).is_some() {
                    "is not a clock"
                } else {
                    "is unknown"
                };
                return Err(core.fail(
                    f,
                    format!("value reference {v} {what}; this FMU declares no clocks"),
                ));
            }
            Ok(())
        }) as fmi3Status
    }

    pub unsafe fn fmi3GetClock(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _values: *mut fmi3Clock,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3GetClock", vr, nvr)
    }
    pub unsafe fn fmi3SetClock(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _values: *const fmi3Clock,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3SetClock", vr, nvr)
    }
    pub unsafe fn fmi3GetIntervalDecimal(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _intervals: *mut fmi3Float64,
        _qualifiers: *mut fmi3IntervalQualifier,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3GetIntervalDecimal", vr, nvr)
    }
    pub unsafe fn fmi3GetIntervalFraction(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64,
        _qualifiers: *mut fmi3IntervalQualifier,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3GetIntervalFraction", vr, nvr)
    }
    pub unsafe fn fmi3GetShiftDecimal(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _shifts: *mut fmi3Float64,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3GetShiftDecimal", vr, nvr)
    }
    pub unsafe fn fmi3GetShiftFraction(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3GetShiftFraction", vr, nvr)
    }
    pub unsafe fn fmi3SetIntervalDecimal(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _intervals: *const fmi3Float64,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3SetIntervalDecimal", vr, nvr)
    }
    pub unsafe fn fmi3SetIntervalFraction(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3SetIntervalFraction", vr, nvr)
    }
    pub unsafe fn fmi3SetShiftDecimal(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _shifts: *const fmi3Float64,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3SetShiftDecimal", vr, nvr)
    }
    pub unsafe fn fmi3SetShiftFraction(
        instance: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64,
    ) -> fmi3Status {
        no_clocks(instance, "fmi3SetShiftFraction", vr, nvr)
    }

    // ---- dependencies ------------------------------------------------------------------

    /// Variable-level dependencies (providesPerElementDependencies=false):
    /// one entry per independent variable, element indices 0.
    fn deps_of(core: &Core, f: &str, vr: fmi3ValueReference) -> R<Vec<fmi3ValueReference>> {
        if vr == VR_TIME {
            return Ok(Vec::new());
        }
        let Some(var) = core.layout.fmi3_lookup(vr) else {
            return Err(core.fail(f, format!("unknown value reference {vr}")));
        };
        let v = &core.layout.vars[var];
        if v.causality != Causality::Output {
            return Ok(Vec::new());
        }
        let mut d: Vec<u32> = v
            .depends_on
            .iter()
            .map(|&i| core.layout.fmi3_vr(i))
            .collect();
        d.sort_unstable();
        d.dedup();
        Ok(d)
    }

    pub unsafe fn fmi3GetNumberOfVariableDependencies(
        instance: fmi3Instance,
        valueReference: fmi3ValueReference,
        nDependencies: *mut usize,
    ) -> fmi3Status {
        let f = "fmi3GetNumberOfVariableDependencies";
        with_core(instance, f, |core| {
            if nDependencies.is_null() {
                return Err(core.fail(f, "nDependencies is NULL"));
            }
            *nDependencies = deps_of(core, f, valueReference)?.len();
            Ok(())
        }) as fmi3Status
    }

    pub unsafe fn fmi3GetVariableDependencies(
        instance: fmi3Instance,
        dependent: fmi3ValueReference,
        elementIndicesOfDependent: *mut usize,
        independents: *mut fmi3ValueReference,
        elementIndicesOfIndependents: *mut usize,
        dependencyKinds: *mut fmi3DependencyKind,
        nDependencies: usize,
    ) -> fmi3Status {
        let f = "fmi3GetVariableDependencies";
        with_core(instance, f, |core| {
            let d = deps_of(core, f, dependent)?;
            if d.len() != nDependencies {
                return Err(core.fail(
                    f,
                    format!("nDependencies is {nDependencies}, expected {}", d.len()),
                ));
            }
            let a = arg(
                core,
                f,
                slice_mut_arg(
                    elementIndicesOfDependent,
                    nDependencies,
                    "elementIndicesOfDependent",
                ),
            )?;
            let b = arg(
                core,
                f,
                slice_mut_arg(independents, nDependencies, "independents"),
            )?;
            let c = arg(
                core,
                f,
                slice_mut_arg(
                    elementIndicesOfIndependents,
                    nDependencies,
                    "elementIndicesOfIndependents",
                ),
            )?;
            let k = arg(
                core,
                f,
                slice_mut_arg(dependencyKinds, nDependencies, "dependencyKinds"),
            )?;
            for (i, vr) in d.into_iter().enumerate() {
                a[i] = 0;
                b[i] = vr;
                c[i] = 0;
                k[i] = fmi3Dependent;
            }
            Ok(())
        }) as fmi3Status
    }

    // ---- FMU state ----------------------------------------------------------------------

    pub unsafe fn fmi3GetFMUState(
        instance: fmi3Instance,
        FMUState: *mut fmi3FMUState,
    ) -> fmi3Status {
        let f = "fmi3GetFMUState";
        with_core(instance, f, |core| {
            if FMUState.is_null() {
                return Err(core.fail(f, "FMUState is NULL"));
            }
            let existing = *FMUState;
            let idx = if existing.is_null() {
                None
            } else {
                match core.find_state(existing) {
                    Some(i) => Some(i),
                    None => {
                        return Err(
                            core.fail(f, "*FMUState is neither NULL nor a state of this instance")
                        )
                    }
                }
            };
            let snap = core.snapshot(f)?;
            match idx {
                Some(i) => *core.states[i] = snap,
                None => {
                    let b = Box::new(snap);
                    *FMUState = &*b as *const SavedState as fmi3FMUState;
                    core.states.push(b);
                }
            }
            Ok(())
        }) as fmi3Status
    }

    pub unsafe fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
        let f = "fmi3SetFMUState";
        with_core(instance, f, |core| {
            let Some(i) = core.find_state(FMUState) else {
                return Err(core.fail(f, "FMUState is not a state of this instance"));
            };
            let s = (*core.states[i]).clone();
            core.restore(f, &s)
        }) as fmi3Status
    }

    pub unsafe fn fmi3FreeFMUState(
        instance: fmi3Instance,
        FMUState: *mut fmi3FMUState,
    ) -> fmi3Status {
        let f = "fmi3FreeFMUState";
        with_core(instance, f, |core| {
            if FMUState.is_null() {
                return Err(core.fail(f, "FMUState is NULL"));
            }
            if (*FMUState).is_null() {
                return Ok(());
            }
            let Some(i) = core.find_state(*FMUState) else {
                return Err(core.fail(f, "*FMUState is not a state of this instance"));
            };
            core.states.remove(i);
            *FMUState = std::ptr::null_mut();
            Ok(())
        }) as fmi3Status
    }

    pub unsafe fn fmi3SerializedFMUStateSize(
        instance: fmi3Instance,
        FMUState: fmi3FMUState,
        size: *mut usize,
    ) -> fmi3Status {
        let f = "fmi3SerializedFMUStateSize";
        with_core(instance, f, |core| {
            if size.is_null() {
                return Err(core.fail(f, "size is NULL"));
            }
            let Some(i) = core.find_state(FMUState) else {
                return Err(core.fail(f, "FMUState is not a state of this instance"));
            };
            *size = core.serialize_state(&core.states[i]).len();
            Ok(())
        }) as fmi3Status
    }

    pub unsafe fn fmi3SerializeFMUState(
        instance: fmi3Instance,
        FMUState: fmi3FMUState,
        serializedState: *mut fmi3Byte,
        size: usize,
    ) -> fmi3Status {
        let f = "fmi3SerializeFMUState";
        with_core(instance, f, |core| {
            let Some(i) = core.find_state(FMUState) else {
                return Err(core.fail(f, "FMUState is not a state of this instance"));
            };
            let bytes = core.serialize_state(&core.states[i]);
            if size != bytes.len() {
                return Err(core.fail(f, format!("size is {size}, but the serialized state has {} bytes (see SerializedFMUStateSize)", bytes.len())));
            }
            let out = arg(
                core,
                f,
                slice_mut_arg(serializedState, size, "serializedState"),
            )?;
            out.copy_from_slice(&bytes);
            Ok(())
        }) as fmi3Status
    }

    pub unsafe fn fmi3DeserializeFMUState(
        instance: fmi3Instance,
        serializedState: *const fmi3Byte,
        size: usize,
        FMUState: *mut fmi3FMUState,
    ) -> fmi3Status {
        let f = "fmi3DeserializeFMUState";
        with_core(instance, f, |core| {
            if FMUState.is_null() {
                return Err(core.fail(f, "FMUState is NULL"));
            }
            let bytes = arg(core, f, slice_arg(serializedState, size, "serializedState"))?;
            let s = core.deserialize_state(f, bytes)?;
            let existing = *FMUState;
            if !existing.is_null() {
                if let Some(i) = core.find_state(existing) {
                    *core.states[i] = s;
                    return Ok(());
                }
            }
            let b = Box::new(s);
            *FMUState = &*b as *const SavedState as fmi3FMUState;
            core.states.push(b);
            Ok(())
        }) as fmi3Status
    }

    // ---- co-simulation ---------------------------------------------------------------------

    pub unsafe fn fmi3DoStep(
        instance: fmi3Instance,
        currentCommunicationPoint: fmi3Float64,
        communicationStepSize: fmi3Float64,
        _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        eventHandlingNeeded: *mut fmi3Boolean,
        terminateSimulation: *mut fmi3Boolean,
        earlyReturn: *mut fmi3Boolean,
        lastSuccessfulTime: *mut fmi3Float64,
    ) -> fmi3Status {
        let f = "fmi3DoStep";
        with_core(instance, f, |core| {
            if eventHandlingNeeded.is_null()
                || terminateSimulation.is_null()
                || earlyReturn.is_null()
                || lastSuccessfulTime.is_null()
            {
                return Err(core.fail(f, "an output argument is NULL"));
            }
            let r = core.do_step(f, currentCommunicationPoint, communicationStepSize);
            *eventHandlingNeeded = false;
            *terminateSimulation = false;
            *earlyReturn = false;
            *lastSuccessfulTime = core.time;
            r
        }) as fmi3Status
    }

    // ---- unsupported -----------------------------------------------------------------------

    unsafe fn unsupported(
        instance: fmi3Instance,
        f: &'static str,
        why: &'static str,
    ) -> fmi3Status {
        with_core(instance, f, |core| {
            Err(core.fail(f, format!("not supported: {why}")))
        }) as fmi3Status
    }
    const ME: &str = "Model Exchange function; this FMU implements Co-Simulation only";
    const EV: &str = "this FMU has no event mode (hasEventMode=false) and no clocks";

    pub unsafe fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
        unsupported(instance, "fmi3EnterEventMode", EV)
    }
    pub unsafe fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
        unsupported(
            instance,
            "fmi3EvaluateDiscreteStates",
            "providesEvaluateDiscreteStates=false",
        )
    }
    pub unsafe fn fmi3UpdateDiscreteStates(
        instance: fmi3Instance,
        _discreteStatesNeedUpdate: *mut fmi3Boolean,
        _terminateSimulation: *mut fmi3Boolean,
        _nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
        _valuesOfContinuousStatesChanged: *mut fmi3Boolean,
        _nextEventTimeDefined: *mut fmi3Boolean,
        _nextEventTime: *mut fmi3Float64,
    ) -> fmi3Status {
        unsupported(instance, "fmi3UpdateDiscreteStates", EV)
    }
    pub unsafe fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
        unsupported(
            instance,
            "fmi3EnterStepMode",
            "only used with event mode; ExitInitializationMode enters Step Mode directly",
        )
    }
    pub unsafe fn fmi3GetDirectionalDerivative(
        instance: fmi3Instance,
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize,
    ) -> fmi3Status {
        unsupported(
            instance,
            "fmi3GetDirectionalDerivative",
            "providesDirectionalDerivatives=false",
        )
    }
    pub unsafe fn fmi3GetAdjointDerivative(
        instance: fmi3Instance,
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize,
    ) -> fmi3Status {
        unsupported(
            instance,
            "fmi3GetAdjointDerivative",
            "providesAdjointDerivatives=false",
        )
    }
    pub unsafe fn fmi3GetOutputDerivatives(
        instance: fmi3Instance,
        _vr: *const fmi3ValueReference,
        _nvr: usize,
        _orders: *const fmi3Int32,
        _values: *mut fmi3Float64,
        _nValues: usize,
    ) -> fmi3Status {
        unsupported(
            instance,
            "fmi3GetOutputDerivatives",
            "maxOutputDerivativeOrder=0",
        )
    }
    pub unsafe fn fmi3ActivateModelPartition(
        instance: fmi3Instance,
        _clockReference: fmi3ValueReference,
        _activationTime: fmi3Float64,
    ) -> fmi3Status {
        unsupported(
            instance,
            "fmi3ActivateModelPartition",
            "Scheduled Execution is not supported",
        )
    }
    pub unsafe fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
        unsupported(instance, "fmi3EnterContinuousTimeMode", ME)
    }
    pub unsafe fn fmi3CompletedIntegratorStep(
        instance: fmi3Instance,
        _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        _enterEventMode: *mut fmi3Boolean,
        _terminateSimulation: *mut fmi3Boolean,
    ) -> fmi3Status {
        unsupported(instance, "fmi3CompletedIntegratorStep", ME)
    }
    pub unsafe fn fmi3SetTime(instance: fmi3Instance, _time: fmi3Float64) -> fmi3Status {
        unsupported(instance, "fmi3SetTime", ME)
    }
    pub unsafe fn fmi3SetContinuousStates(
        instance: fmi3Instance,
        _continuousStates: *const fmi3Float64,
        _nContinuousStates: usize,
    ) -> fmi3Status {
        unsupported(instance, "fmi3SetContinuousStates", ME)
    }
    pub unsafe fn fmi3GetContinuousStateDerivatives(
        instance: fmi3Instance,
        _derivatives: *mut fmi3Float64,
        _nContinuousStates: usize,
    ) -> fmi3Status {
        unsupported(instance, "fmi3GetContinuousStateDerivatives", ME)
    }
    pub unsafe fn fmi3GetEventIndicators(
        instance: fmi3Instance,
        _eventIndicators: *mut fmi3Float64,
        _nEventIndicators: usize,
    ) -> fmi3Status {
        unsupported(instance, "fmi3GetEventIndicators", ME)
    }
    pub unsafe fn fmi3GetContinuousStates(
        instance: fmi3Instance,
        _continuousStates: *mut fmi3Float64,
        _nContinuousStates: usize,
    ) -> fmi3Status {
        unsupported(instance, "fmi3GetContinuousStates", ME)
    }
    pub unsafe fn fmi3GetNominalsOfContinuousStates(
        instance: fmi3Instance,
        _nominals: *mut fmi3Float64,
        _nContinuousStates: usize,
    ) -> fmi3Status {
        unsupported(instance, "fmi3GetNominalsOfContinuousStates", ME)
    }
    pub unsafe fn fmi3GetNumberOfEventIndicators(
        instance: fmi3Instance,
        _nEventIndicators: *mut usize,
    ) -> fmi3Status {
        unsupported(instance, "fmi3GetNumberOfEventIndicators", ME)
    }
    pub unsafe fn fmi3GetNumberOfContinuousStates(
        instance: fmi3Instance,
        _nContinuousStates: *mut usize,
    ) -> fmi3Status {
        unsupported(instance, "fmi3GetNumberOfContinuousStates", ME)
    }
}
