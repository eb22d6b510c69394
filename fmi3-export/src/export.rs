//! [`export_fmi3!`](crate::export_fmi3): the `#[no_mangle]` FMI 3.0 entry points of an FMU,
//! each a one-line forward to the generic implementation (this crate or `fmi2-export`).

/// Export every FMI 3.0 function (`fmi3Functions.h`) for the model type `$model`.
///
/// Use once, beside `fmi2_export::export_fmi2!`, at the root of an FMU `cdylib` crate:
/// `fmi3_export::export_fmi3!(MyModel);`. Also generates
/// `pub fn fmu_instantiation_token() -> Result<&'static str, &'static str>`.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        /// The FMI 3.0 instantiation token of this FMU, derived from its generated model description.
        pub fn fmu_instantiation_token() -> ::core::result::Result<&'static str, &'static str> {
            // a fixed array, not a heap String: no leak at dlclose (as fmu_guid)
            static TOKEN: ::std::sync::OnceLock<::core::option::Option<[u8; 38]>> = ::std::sync::OnceLock::new();
            let t = TOKEN.get_or_init(|| {
                let s = $crate::instantiation_token_of::<$model>().ok()?;
                <[u8; 38]>::try_from(s.as_bytes()).ok()
            });
            match t {
                Some(bytes) => ::core::str::from_utf8(bytes).map_err(|_| "the instantiation token is not UTF-8"),
                None => Err("the variable table does not render to a valid FMI 3.0 model description (run the packager with --fmi3 for details)"),
            }
        }

        /// The C entry points, `fmi3Functions.h` names and signatures.
        pub mod fmi3_functions {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use $crate::types::*;
            type M = $model;
            type VR = fmi3ValueReference;
            use $crate::fmi2_export as f2;
            use $crate::fmi2_export::state::allowed as A;
            fn c2(c: fmi3Instance) -> f2::types::fmi2Component { c as f2::types::fmi2Component }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> fmi3String {
                c"3.0".as_ptr()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(instance: fmi3Instance, loggingOn: fmi3Boolean, nCategories: usize, categories: *const fmi3String) -> fmi3Status {
                unsafe { f2::lifecycle::set_debug_logging::<M>(c2(instance), loggingOn as i32, nCategories, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback) -> fmi3Instance {
                unsafe { $crate::lifecycle::instantiate_model_exchange::<M>(super::fmu_instantiation_token(), instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, eventModeUsed: fmi3Boolean, earlyReturnAllowed: fmi3Boolean, requiredIntermediateVariables: *const VR, nRequiredIntermediateVariables: usize, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, intermediateUpdate: fmi3IntermediateUpdateCallback) -> fmi3Instance {
                unsafe { $crate::lifecycle::instantiate_co_simulation::<M>(super::fmu_instantiation_token(), instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables, nRequiredIntermediateVariables, instanceEnvironment, logMessage, intermediateUpdate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(_instanceName: fmi3String, _instantiationToken: fmi3String, _resourcePath: fmi3String, _visible: fmi3Boolean, _loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, _clockUpdate: fmi3ClockUpdateCallback, _lockPreemption: fmi3LockPreemptionCallback, _unlockPreemption: fmi3UnlockPreemptionCallback) -> fmi3Instance {
                unsafe { $crate::lifecycle::instantiate_scheduled_execution::<M>(instanceEnvironment, logMessage) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
                unsafe { f2::lifecycle::free_instance::<M>(c2(instance)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(instance: fmi3Instance, toleranceDefined: fmi3Boolean, tolerance: fmi3Float64, startTime: fmi3Float64, stopTimeDefined: fmi3Boolean, stopTime: fmi3Float64) -> fmi3Status {
                unsafe { $crate::lifecycle::enter_initialization_mode::<M>(instance, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { f2::lifecycle::exit_initialization_mode::<M>(c2(instance)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::model_exchange::enter_event_mode::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
                unsafe { f2::lifecycle::terminate::<M>(c2(instance)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
                unsafe { f2::lifecycle::reset::<M>(c2(instance)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, values: *mut fmi3Float64, nValues: usize) -> fmi3Status {
                unsafe { $crate::values::get_float64::<M>(instance, valueReferences, nValueReferences, values, nValues) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, values: *const fmi3Float64, nValues: usize) -> fmi3Status {
                unsafe { $crate::values::set_float64::<M>(instance, valueReferences, nValueReferences, values, nValues) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, values: *mut fmi3Int32, nValues: usize) -> fmi3Status {
                unsafe { $crate::values::get_int32::<M>(instance, valueReferences, nValueReferences, values, nValues) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, values: *const fmi3Int32, nValues: usize) -> fmi3Status {
                unsafe { $crate::values::set_int32::<M>(instance, valueReferences, nValueReferences, values, nValues) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, values: *mut fmi3Boolean, nValues: usize) -> fmi3Status {
                unsafe { $crate::values::get_boolean::<M>(instance, valueReferences, nValueReferences, values, nValues) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, values: *const fmi3Boolean, nValues: usize) -> fmi3Status {
                unsafe { $crate::values::set_boolean::<M>(instance, valueReferences, nValueReferences, values, nValues) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3Float32, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetFloat32", A::GET_VARIABLE, "Float32", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3Float32, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetFloat32", A::SET_DISCRETE, "Float32", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3Int8, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetInt8", A::GET_VARIABLE, "Int8", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3Int8, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetInt8", A::SET_DISCRETE, "Int8", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3UInt8, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetUInt8", A::GET_VARIABLE, "UInt8", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3UInt8, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetUInt8", A::SET_DISCRETE, "UInt8", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3Int16, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetInt16", A::GET_VARIABLE, "Int16", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3Int16, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetInt16", A::SET_DISCRETE, "Int16", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3UInt16, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetUInt16", A::GET_VARIABLE, "UInt16", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3UInt16, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetUInt16", A::SET_DISCRETE, "UInt16", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3UInt32, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetUInt32", A::GET_VARIABLE, "UInt32", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3UInt32, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetUInt32", A::SET_DISCRETE, "UInt32", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3Int64, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetInt64", A::GET_VARIABLE, "Int64", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3Int64, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetInt64", A::SET_DISCRETE, "Int64", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3UInt64, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetUInt64", A::GET_VARIABLE, "UInt64", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3UInt64, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetUInt64", A::SET_DISCRETE, "UInt64", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *mut fmi3String, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetString", A::GET_VARIABLE, "String", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _values: *const fmi3String, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetString", A::SET_DISCRETE, "String", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _valueSizes: *mut usize, _values: *mut fmi3Binary, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3GetBinary", A::GET_VARIABLE, "Binary", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, _valueSizes: *const usize, _values: *const fmi3Binary, _nValues: usize) -> fmi3Status {
                unsafe { $crate::values::no_such_type::<M>(instance, "fmi3SetBinary", A::SET_DISCRETE, "Binary", valueReferences, nValueReferences) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _values: *mut fmi3Clock) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3GetClock") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _values: *const fmi3Clock) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3SetClock") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(instance: fmi3Instance, _valueReference: VR, _nDependencies: *mut usize) -> fmi3Status {
                unsafe { $crate::unsupported::variable_dependencies::<M>(instance, "fmi3GetNumberOfVariableDependencies") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(instance: fmi3Instance, _dependent: VR, _elementIndicesOfDependent: *mut usize, _independents: *mut VR, _elementIndicesOfIndependents: *mut usize, _dependencyKinds: *mut fmi3DependencyKind, _nDependencies: usize) -> fmi3Status {
                unsafe { $crate::unsupported::variable_dependencies::<M>(instance, "fmi3GetVariableDependencies") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
                unsafe { f2::fmu_state::get_fmu_state::<M>(c2(instance), FMUState) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
                unsafe { f2::fmu_state::set_fmu_state::<M>(c2(instance), FMUState) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
                unsafe { f2::fmu_state::free_fmu_state::<M>(c2(instance), FMUState) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(instance: fmi3Instance, FMUState: fmi3FMUState, size: *mut usize) -> fmi3Status {
                unsafe { f2::fmu_state::serialized_fmu_state_size::<M>(c2(instance), FMUState, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(instance: fmi3Instance, FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: usize) -> fmi3Status {
                unsafe { f2::fmu_state::serialize_fmu_state::<M>(c2(instance), FMUState, serializedState as *mut f2::types::fmi2Byte, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(instance: fmi3Instance, serializedState: *const fmi3Byte, size: usize, FMUState: *mut fmi3FMUState) -> fmi3Status {
                unsafe { f2::fmu_state::deserialize_fmu_state::<M>(c2(instance), serializedState as *const f2::types::fmi2Byte, size, FMUState) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(instance: fmi3Instance, unknowns: *const VR, nUnknowns: usize, knowns: *const VR, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status {
                unsafe { $crate::derivatives::get_directional_derivative::<M>(instance, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(instance: fmi3Instance, unknowns: *const VR, nUnknowns: usize, knowns: *const VR, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status {
                unsafe { $crate::derivatives::get_adjoint_derivative::<M>(instance, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::lifecycle::configuration_mode::<M>(instance, "fmi3EnterConfigurationMode") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::lifecycle::configuration_mode::<M>(instance, "fmi3ExitConfigurationMode") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _intervals: *mut fmi3Float64, _qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3GetIntervalDecimal") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64, _qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3GetIntervalFraction") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _shifts: *mut fmi3Float64) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3GetShiftDecimal") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3GetShiftFraction") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _intervals: *const fmi3Float64) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3SetIntervalDecimal") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3SetIntervalFraction") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _shifts: *const fmi3Float64) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3SetShiftDecimal") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(instance: fmi3Instance, _valueReferences: *const VR, _nValueReferences: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3SetShiftFraction") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::model_exchange::evaluate_discrete_states::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(instance: fmi3Instance, discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, nominalsOfContinuousStatesChanged: *mut fmi3Boolean, valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean, nextEventTime: *mut fmi3Float64) -> fmi3Status {
                unsafe { $crate::model_exchange::update_discrete_states::<M>(instance, discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { f2::model_exchange::enter_continuous_time_mode::<M>(c2(instance)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(instance: fmi3Instance, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean) -> fmi3Status {
                unsafe { $crate::model_exchange::completed_integrator_step::<M>(instance, noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
                unsafe { f2::model_exchange::set_time::<M>(c2(instance), time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(instance: fmi3Instance, continuousStates: *const fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { f2::model_exchange::set_continuous_states::<M>(c2(instance), continuousStates, nContinuousStates) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(instance: fmi3Instance, derivatives: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { f2::model_exchange::get_derivatives::<M>(c2(instance), derivatives, nContinuousStates) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(instance: fmi3Instance, eventIndicators: *mut fmi3Float64, nEventIndicators: usize) -> fmi3Status {
                unsafe { f2::model_exchange::get_event_indicators::<M>(c2(instance), eventIndicators, nEventIndicators) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(instance: fmi3Instance, continuousStates: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { f2::model_exchange::get_continuous_states::<M>(c2(instance), continuousStates, nContinuousStates) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(instance: fmi3Instance, nominals: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status {
                unsafe { f2::model_exchange::get_nominals_of_continuous_states::<M>(c2(instance), nominals, nContinuousStates) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(instance: fmi3Instance, nEventIndicators: *mut usize) -> fmi3Status {
                unsafe { $crate::model_exchange::get_number::<M>(instance, "fmi3GetNumberOfEventIndicators", <M as f2::Model>::NUMBER_OF_EVENT_INDICATORS, nEventIndicators) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(instance: fmi3Instance, nContinuousStates: *mut usize) -> fmi3Status {
                unsafe { $crate::model_exchange::get_number::<M>(instance, "fmi3GetNumberOfContinuousStates", <M as f2::Model>::NUMBER_OF_STATES, nContinuousStates) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
                unsafe { $crate::cosim::enter_step_mode::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(instance: fmi3Instance, valueReferences: *const VR, nValueReferences: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: usize) -> fmi3Status {
                unsafe { $crate::cosim::get_output_derivatives::<M>(instance, valueReferences, nValueReferences, orders, values, nValues) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(instance: fmi3Instance, currentCommunicationPoint: fmi3Float64, communicationStepSize: fmi3Float64, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, eventHandlingNeeded: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, earlyReturn: *mut fmi3Boolean, lastSuccessfulTime: *mut fmi3Float64) -> fmi3Status {
                unsafe { $crate::cosim::do_step::<M>(instance, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(instance: fmi3Instance, _clockReference: VR, _activationTime: fmi3Float64) -> fmi3Status {
                unsafe { $crate::unsupported::clocks::<M>(instance, "fmi3ActivateModelPartition") }
            }
        }
    };
}
