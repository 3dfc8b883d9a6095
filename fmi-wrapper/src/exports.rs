//! The `export_fmus!` macro: generates the `#[no_mangle]` FMI 2.0 and
//! FMI 3.0 entry points in the final cdylib. (Generated list; every
//! function forwards to `fmi2::imp` / `fmi3::imp`, where the checks live.)

/// Register the models of this library and export the complete FMI 2.0 and
/// FMI 3.0 C APIs (plus `fmiw_manifest` for `fmu-package`).
///
/// ```ignore
/// fmi_wrapper::export_fmus!(Gain, Integrator);
/// ```
/// Invoke exactly once, in the crate that is built as `cdylib`. The model is
/// selected at instantiation by the instantiation token (GUID).
#[macro_export]
macro_rules! export_fmus {
    ($($model:ty),+ $(,)?) => {
        #[doc(hidden)]
        pub static __FMIW_MODELS: &[$crate::ModelEntry] = &[$($crate::ModelEntry::of::<$model>()),+];

        /// The models registered in this library.
        pub fn fmi_models() -> &'static [$crate::ModelEntry] {
            __FMIW_MODELS
        }

        #[doc(hidden)]
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments, unused_imports)]
        pub mod __fmi_exports {
            use $crate::fmi2::*;
            use $crate::fmi3::*;
            use std::ffi::c_char;

            #[no_mangle]
            pub unsafe extern "C" fn fmiw_manifest(buf: *mut u8, cap: usize) -> usize {
                unsafe { $crate::manifest::write_manifest(super::__FMIW_MODELS, buf, cap) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(instanceName: fmi2String, fmuType: fmi2Type, fmuGUID: fmi2String, fmuResourceLocation: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, loggingOn: fmi2Boolean) -> fmi2Component {
                unsafe { $crate::fmi2::imp::fmi2Instantiate(super::__FMIW_MODELS, instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, eventModeUsed: fmi3Boolean, earlyReturnAllowed: fmi3Boolean, requiredIntermediateVariables: *const fmi3ValueReference, nRequiredIntermediateVariables: usize, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, intermediateUpdate: fmi3IntermediateUpdateCallback) -> fmi3Instance {
                unsafe { $crate::fmi3::imp::fmi3InstantiateCoSimulation(super::__FMIW_MODELS, instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables, nRequiredIntermediateVariables, instanceEnvironment, logMessage, intermediateUpdate) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                unsafe { $crate::fmi2::imp::fmi2GetTypesPlatform() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
                unsafe { $crate::fmi2::imp::fmi2GetVersion() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component)  {
                unsafe { $crate::fmi2::imp::fmi2FreeInstance(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: fmi2Component, loggingOn: fmi2Boolean, nCategories: usize, categories: *const fmi2String) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetDebugLogging(c, loggingOn, nCategories, categories) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(c: fmi2Component, toleranceDefined: fmi2Boolean, tolerance: fmi2Real, startTime: fmi2Real, stopTimeDefined: fmi2Boolean, stopTime: fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetupExperiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2EnterInitializationMode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2ExitInitializationMode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2Terminate(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2Reset(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetReal(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetInteger(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetBoolean(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetString(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetReal(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetInteger(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetBoolean(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetString(c, vr, nvr, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetFMUstate(c, FMUstate) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetFMUstate(c, FMUstate) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2FreeFMUstate(c, FMUstate) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SerializedFMUstateSize(c, FMUstate, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SerializeFMUstate(c, FMUstate, serializedState, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: fmi2Component, serializedState: *const fmi2Byte, size: usize, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2DeSerializeFMUstate(c, serializedState, size, FMUstate) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: fmi2Component, vUnknown_ref: *const fmi2ValueReference, nUnknown: usize, vKnown_ref: *const fmi2ValueReference, nKnown: usize, dvKnown: *const fmi2Real, dvUnknown: *mut fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetDirectionalDerivative(c, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2EnterEventMode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, eventInfo: *mut fmi2EventInfo) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2NewDiscreteStates(c, eventInfo) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2EnterContinuousTimeMode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(c: fmi2Component, noSet: fmi2Boolean, enterEventMode: *mut fmi2Boolean, terminateSimulation: *mut fmi2Boolean) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2CompletedIntegratorStep(c, noSet, enterEventMode, terminateSimulation) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetTime(c, time) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetContinuousStates(c, x, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetDerivatives(c, derivatives, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(c: fmi2Component, eventIndicators: *mut fmi2Real, ni: usize) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetEventIndicators(c, eventIndicators, ni) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetContinuousStates(c, x, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: fmi2Component, x_nominal: *mut fmi2Real, nx: usize) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetNominalsOfContinuousStates(c, x_nominal, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2SetRealInputDerivatives(c, vr, nvr, order, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetRealOutputDerivatives(c, vr, nvr, order, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(c: fmi2Component, currentCommunicationPoint: fmi2Real, communicationStepSize: fmi2Real, noSetFMUStatePriorToCurrentPoint: fmi2Boolean) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2DoStep(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2CancelStep(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetStatus(c, s, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetRealStatus(c, s, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetIntegerStatus(c, s, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetBooleanStatus(c, s, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
                unsafe { $crate::fmi2::imp::fmi2GetStringStatus(c, s, value) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVersion() -> *const c_char {
                unsafe { $crate::fmi3::imp::fmi3GetVersion() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback) -> fmi3Instance {
                unsafe { $crate::fmi3::imp::fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, clockUpdate: fmi3ClockUpdateCallback, lockPreemption: fmi3LockPreemptionCallback, unlockPreemption: fmi3UnlockPreemptionCallback) -> fmi3Instance {
                unsafe { $crate::fmi3::imp::fmi3InstantiateScheduledExecution(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage, clockUpdate, lockPreemption, unlockPreemption) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance)  {
                unsafe { $crate::fmi3::imp::fmi3FreeInstance(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(instance: fmi3Instance, loggingOn: fmi3Boolean, nCategories: usize, categories: *const fmi3String) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetDebugLogging(instance, loggingOn, nCategories, categories) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(instance: fmi3Instance, toleranceDefined: fmi3Boolean, tolerance: fmi3Float64, startTime: fmi3Float64, stopTimeDefined: fmi3Boolean, stopTime: fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3EnterInitializationMode(instance, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3ExitInitializationMode(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3Terminate(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3Reset(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3EnterConfigurationMode(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3ExitConfigurationMode(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Float64, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetFloat64(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Int32, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetInt32(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Boolean, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetBoolean(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3String, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetString(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, valueSizes: *mut usize, values: *mut fmi3Binary, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetBinary(instance, vr, nvr, valueSizes, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Float64, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetFloat64(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Int32, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetInt32(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Boolean, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetBoolean(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3String, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetString(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, valueSizes: *const usize, values: *const fmi3Binary, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetBinary(instance, vr, nvr, valueSizes, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Clock) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetClock(instance, vr, nvr, values) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Clock) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetClock(instance, vr, nvr, values) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetIntervalDecimal(instance, vr, nvr, intervals, qualifiers) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetIntervalFraction(instance, vr, nvr, counters, resolutions, qualifiers) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, shifts: *mut fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetShiftDecimal(instance, vr, nvr, shifts) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftFraction(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetShiftFraction(instance, vr, nvr, counters, resolutions) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, intervals: *const fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetIntervalDecimal(instance, vr, nvr, intervals) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetIntervalFraction(instance, vr, nvr, counters, resolutions) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, shifts: *const fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetShiftDecimal(instance, vr, nvr, shifts) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftFraction(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetShiftFraction(instance, vr, nvr, counters, resolutions) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(instance: fmi3Instance, valueReference: fmi3ValueReference, nDependencies: *mut usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetNumberOfVariableDependencies(instance, valueReference, nDependencies) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(instance: fmi3Instance, dependent: fmi3ValueReference, elementIndicesOfDependent: *mut usize, independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut usize, dependencyKinds: *mut fmi3DependencyKind, nDependencies: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetVariableDependencies(instance, dependent, elementIndicesOfDependent, independents, elementIndicesOfIndependents, dependencyKinds, nDependencies) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetFMUState(instance, FMUState) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetFMUState(instance, FMUState) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3FreeFMUState(instance, FMUState) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(instance: fmi3Instance, FMUState: fmi3FMUState, size: *mut usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SerializedFMUStateSize(instance, FMUState, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(instance: fmi3Instance, FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SerializeFMUState(instance, FMUState, serializedState, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(instance: fmi3Instance, serializedState: *const fmi3Byte, size: usize, FMUState: *mut fmi3FMUState) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3DeserializeFMUState(instance, serializedState, size, FMUState) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(instance: fmi3Instance, currentCommunicationPoint: fmi3Float64, communicationStepSize: fmi3Float64, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, eventHandlingNeeded: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, earlyReturn: *mut fmi3Boolean, lastSuccessfulTime: *mut fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3DoStep(instance, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3EnterEventMode(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3EvaluateDiscreteStates(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(instance: fmi3Instance, discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, nominalsOfContinuousStatesChanged: *mut fmi3Boolean, valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean, nextEventTime: *mut fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3UpdateDiscreteStates(instance, discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3EnterStepMode(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetDirectionalDerivative(instance, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetAdjointDerivative(instance, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetOutputDerivatives(instance, vr, nvr, orders, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(instance: fmi3Instance, clockReference: fmi3ValueReference, activationTime: fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3ActivateModelPartition(instance, clockReference, activationTime) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3EnterContinuousTimeMode(instance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(instance: fmi3Instance, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3CompletedIntegratorStep(instance, noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetTime(instance, time) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetContinuousStates(instance: fmi3Instance, continuousStates: *const fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetContinuousStates(instance, continuousStates, nContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(instance: fmi3Instance, derivatives: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetContinuousStateDerivatives(instance, derivatives, nContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetEventIndicators(instance: fmi3Instance, eventIndicators: *mut fmi3Float64, nEventIndicators: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetEventIndicators(instance, eventIndicators, nEventIndicators) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStates(instance: fmi3Instance, continuousStates: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetContinuousStates(instance, continuousStates, nContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(instance: fmi3Instance, nominals: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetNominalsOfContinuousStates(instance, nominals, nContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(instance: fmi3Instance, nEventIndicators: *mut usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetNumberOfEventIndicators(instance, nEventIndicators) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(instance: fmi3Instance, nContinuousStates: *mut usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetNumberOfContinuousStates(instance, nContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat32(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Float32, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetFloat32(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat32(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Float32, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetFloat32(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt8(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Int8, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetInt8(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt8(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Int8, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetInt8(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt8(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3UInt8, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetUInt8(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt8(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3UInt8, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetUInt8(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt16(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Int16, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetInt16(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt16(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Int16, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetInt16(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt16(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3UInt16, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetUInt16(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt16(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3UInt16, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetUInt16(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt32(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3UInt32, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetUInt32(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt32(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3UInt32, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetUInt32(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt64(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Int64, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetInt64(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt64(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Int64, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetInt64(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt64(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3UInt64, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3GetUInt64(instance, vr, nvr, values, nValues) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt64(instance: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3UInt64, nValues: usize) -> fmi3Status {
                unsafe { $crate::fmi3::imp::fmi3SetUInt64(instance, vr, nvr, values, nValues) }
            }
        }
    };
}
