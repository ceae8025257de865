//! The FMI 3.0 Co-Simulation symbols of [`export_fmu!`](crate::export_fmu).

/// Exports every FMI 3.0 function for `$model`, each checked against its
/// `fmi3*TYPE` typedef at compile time. Part of [`export_fmu!`](crate::export_fmu).
#[doc(hidden)]
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        /// The FMI 3.0 C symbols of this FMU.
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi3_exports {
            use super::*;
            use $crate::abi as a2;
            use $crate::abi3 as a;
            use $crate::abi3::why;
            use $crate::abi3::{
                fmi3Binary, fmi3Boolean, fmi3Byte, fmi3Clock, fmi3DependencyKind, fmi3FMUState,
                fmi3Float32, fmi3Float64, fmi3Instance, fmi3InstanceEnvironment, fmi3Int16,
                fmi3Int32, fmi3Int64, fmi3Int8, fmi3IntermediateUpdateCallback,
                fmi3IntervalQualifier, fmi3LogMessageCallback, fmi3Status, fmi3String, fmi3UInt16,
                fmi3UInt32, fmi3UInt64, fmi3UInt8, fmi3ValueReference,
            };
            use $crate::sys3 as t;
            type M = $model;

            fn token() -> &'static str {
                static TOKEN: ::std::sync::OnceLock<String> = ::std::sync::OnceLock::new();
                TOKEN.get_or_init($crate::instantiation_token::<M>).as_str()
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
                a::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                cats: *const fmi3String,
            ) -> fmi3Status {
                unsafe { a2::set_debug_logging::<M>("fmi3SetDebugLogging", c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: fmi3String,
                token_in: fmi3String,
                resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                logger: fmi3LogMessageCallback,
            ) -> fmi3Instance {
                unsafe {
                    a::instantiate::<M>(
                        true,
                        token(),
                        name,
                        token_in,
                        resources,
                        logging_on,
                        env,
                        logger,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token_in: fmi3String,
                resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                _event_mode_used: fmi3Boolean,
                _early_return_allowed: fmi3Boolean,
                _required_intermediate: *const fmi3ValueReference,
                _n_required_intermediate: usize,
                env: fmi3InstanceEnvironment,
                logger: fmi3LogMessageCallback,
                _intermediate_update: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance {
                unsafe {
                    a::instantiate::<M>(
                        false,
                        token(),
                        name,
                        token_in,
                        resources,
                        logging_on,
                        env,
                        logger,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: fmi3String,
                _token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                logger: fmi3LogMessageCallback,
                _clock_update: t::fmi3ClockUpdateCallback,
                _lock: t::fmi3LockPreemptionCallback,
                _unlock: t::fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                unsafe {
                    a::refuse_instantiation::<M>(
                        "fmi3InstantiateScheduledExecution",
                        "Scheduled Execution",
                        env,
                        logger,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                unsafe { a2::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                _tolerance_defined: fmi3Boolean,
                _tolerance: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::enter_initialization_mode::<M>(c, start, stop_defined, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a2::exit_initialization_mode::<M>("fmi3ExitInitializationMode", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                unsafe { a2::terminate::<M>("fmi3Terminate", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                unsafe { a2::reset::<M>("fmi3Reset", c) }
            }
            // Getters and setters of the types no variable has.
            $crate::__fmi3_no_variable_of_type! {
                fmi3GetFloat32(_v: *mut fmi3Float32, _nv: usize) => Float32;
                fmi3GetInt8(_v: *mut fmi3Int8, _nv: usize) => Int8;
                fmi3GetUInt8(_v: *mut fmi3UInt8, _nv: usize) => UInt8;
                fmi3GetInt16(_v: *mut fmi3Int16, _nv: usize) => Int16;
                fmi3GetUInt16(_v: *mut fmi3UInt16, _nv: usize) => UInt16;
                fmi3GetUInt32(_v: *mut fmi3UInt32, _nv: usize) => UInt32;
                fmi3GetUInt64(_v: *mut fmi3UInt64, _nv: usize) => UInt64;
                fmi3GetString(_v: *mut fmi3String, _nv: usize) => String;
                fmi3SetFloat32(_v: *const fmi3Float32, _nv: usize) => Float32;
                fmi3SetInt8(_v: *const fmi3Int8, _nv: usize) => Int8;
                fmi3SetUInt8(_v: *const fmi3UInt8, _nv: usize) => UInt8;
                fmi3SetInt16(_v: *const fmi3Int16, _nv: usize) => Int16;
                fmi3SetUInt16(_v: *const fmi3UInt16, _nv: usize) => UInt16;
                fmi3SetUInt32(_v: *const fmi3UInt32, _nv: usize) => UInt32;
                fmi3SetUInt64(_v: *const fmi3UInt64, _nv: usize) => UInt64;
                fmi3SetString(_v: *const fmi3String, _nv: usize) => String;
                fmi3GetBinary(_sizes: *mut usize, _v: *mut fmi3Binary, _nv: usize) => Binary;
                fmi3SetBinary(
                    _sizes: *const usize,
                    _v: *const fmi3Binary,
                    _nv: usize,
                ) => Binary;
                fmi3GetClock(_v: *mut fmi3Clock) => Clock;
                fmi3SetClock(_v: *const fmi3Clock) => Clock;
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *mut fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::get_float64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *mut fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::get_int32::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *mut fmi3Int64,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::get_int64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *mut fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::get_boolean::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *const fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::set_float64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *const fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::set_int32::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *const fmi3Int64,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::set_int64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *const fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::set_boolean::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { a2::get_fmu_state::<M>("fmi3GetFMUState", c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
            ) -> fmi3Status {
                unsafe { a2::set_fmu_state::<M>("fmi3SetFMUState", c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { a2::free_fmu_state::<M>("fmi3FreeFMUState", c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                unsafe {
                    a2::serialized_fmu_state_size::<M>("fmi3SerializedFMUStateSize", c, s, size)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                bytes: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                unsafe {
                    a2::serialize_fmu_state::<M>(
                        "fmi3SerializeFMUState",
                        c,
                        s,
                        bytes as *mut _,
                        size,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                bytes: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe {
                    a2::deserialize_fmu_state::<M>(
                        "fmi3DeserializeFMUState",
                        c,
                        bytes as *const _,
                        size,
                        s,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                _no_prior: fmi3Boolean,
                event: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                early: *mut fmi3Boolean,
                last: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::do_step::<M>(c, t, h, event, terminate, early, last) }
            }
            // Model Exchange (FMI 2.0's bodies); a Co-Simulation instance is
            // never in the states these are allowed in.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a2::enter_event_mode::<M>("fmi3EnterEventMode", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: fmi3Instance,
                need_update: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                nominals_changed: *mut fmi3Boolean,
                values_changed: *mut fmi3Boolean,
                next_defined: *mut fmi3Boolean,
                next: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe {
                    a::update_discrete_states::<M>(
                        c,
                        [
                            need_update,
                            terminate,
                            nominals_changed,
                            values_changed,
                            next_defined,
                        ],
                        next,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a2::enter_continuous_time_mode::<M>("fmi3EnterContinuousTimeMode", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: fmi3Instance,
                _no_prior: fmi3Boolean,
                enter_event_mode: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
            ) -> fmi3Status {
                unsafe {
                    a2::completed_integrator_step::<M, _>(
                        "fmi3CompletedIntegratorStep",
                        c,
                        enter_event_mode,
                        terminate,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, t: fmi3Float64) -> fmi3Status {
                unsafe { a2::set_time::<M>("fmi3SetTime", c, t) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: fmi3Instance,
                x: *const fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { a2::set_continuous_states::<M>("fmi3SetContinuousStates", c, x, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: fmi3Instance,
                x: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { a2::get_continuous_states::<M>("fmi3GetContinuousStates", c, x, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: fmi3Instance,
                dx: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { a2::get_derivatives::<M>("fmi3GetContinuousStateDerivatives", c, dx, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: fmi3Instance,
                nominals: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe {
                    a2::get_nominals::<M>("fmi3GetNominalsOfContinuousStates", c, nominals, n)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: fmi3Instance,
                z: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { a2::get_event_indicators::<M>("fmi3GetEventIndicators", c, z, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: fmi3Instance,
                n: *mut usize,
            ) -> fmi3Status {
                unsafe { a::number_of::<M>("fmi3GetNumberOfContinuousStates", c, true, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: fmi3Instance,
                n: *mut usize,
            ) -> fmi3Status {
                unsafe { a::number_of::<M>("fmi3GetNumberOfEventIndicators", c, false, n) }
            }
            // The functions of what these FMUs do not offer.
            $crate::__fmi3_not_provided! {
                fmi3GetVariableDependencies(
                    _dependent: fmi3ValueReference,
                    _element_dependent: *mut usize,
                    _independents: *mut fmi3ValueReference,
                    _element_independents: *mut usize,
                    _kinds: *mut fmi3DependencyKind,
                    _n: usize,
                ) => DEPENDENCIES;
                fmi3GetDirectionalDerivative(
                    _unknowns: *const fmi3ValueReference,
                    _n_unknowns: usize,
                    _knowns: *const fmi3ValueReference,
                    _n_knowns: usize,
                    _seed: *const fmi3Float64,
                    _n_seed: usize,
                    _sensitivity: *mut fmi3Float64,
                    _n_sensitivity: usize,
                ) => DERIVATIVES;
                fmi3GetAdjointDerivative(
                    _unknowns: *const fmi3ValueReference,
                    _n_unknowns: usize,
                    _knowns: *const fmi3ValueReference,
                    _n_knowns: usize,
                    _seed: *const fmi3Float64,
                    _n_seed: usize,
                    _sensitivity: *mut fmi3Float64,
                    _n_sensitivity: usize,
                ) => DERIVATIVES;
                fmi3GetIntervalDecimal(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _intervals: *mut fmi3Float64,
                    _qualifiers: *mut fmi3IntervalQualifier,
                ) => CLOCKS;
                fmi3GetIntervalFraction(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _counters: *mut fmi3UInt64,
                    _resolutions: *mut fmi3UInt64,
                    _qualifiers: *mut fmi3IntervalQualifier,
                ) => CLOCKS;
                fmi3GetShiftDecimal(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _shifts: *mut fmi3Float64,
                ) => CLOCKS;
                fmi3GetShiftFraction(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _counters: *mut fmi3UInt64,
                    _resolutions: *mut fmi3UInt64,
                ) => CLOCKS;
                fmi3SetIntervalDecimal(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _intervals: *const fmi3Float64,
                ) => CLOCKS;
                fmi3SetIntervalFraction(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _counters: *const fmi3UInt64,
                    _resolutions: *const fmi3UInt64,
                ) => CLOCKS;
                fmi3SetShiftDecimal(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _shifts: *const fmi3Float64,
                ) => CLOCKS;
                fmi3SetShiftFraction(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _counters: *const fmi3UInt64,
                    _resolutions: *const fmi3UInt64,
                ) => CLOCKS;
                fmi3ActivateModelPartition(
                    _clock: fmi3ValueReference,
                    _time: fmi3Float64,
                ) => SCHEDULED;
                fmi3GetNumberOfVariableDependencies(
                    _vr: fmi3ValueReference,
                    _n: *mut usize,
                ) => DEPENDENCIES;
                fmi3EnterConfigurationMode() => CONFIGURATION;
                fmi3ExitConfigurationMode() => CONFIGURATION;
                fmi3EvaluateDiscreteStates() => EVENT_MODE;
                fmi3EnterStepMode() => EVENT_MODE;
                fmi3GetOutputDerivatives(
                    _vr: *const fmi3ValueReference,
                    _n: usize,
                    _orders: *const fmi3Int32,
                    _v: *mut fmi3Float64,
                    _nv: usize,
                ) => OUTPUT_DERIVATIVES;
            }

            // Each symbol against the standard's typedef.
            const _: t::fmi3GetVersionTYPE = Some(fmi3GetVersion);
            const _: t::fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
            const _: t::fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
            const _: t::fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
            const _: t::fmi3InstantiateScheduledExecutionTYPE =
                Some(fmi3InstantiateScheduledExecution);
            const _: t::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
            const _: t::fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
            const _: t::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
            const _: t::fmi3TerminateTYPE = Some(fmi3Terminate);
            const _: t::fmi3ResetTYPE = Some(fmi3Reset);
            const _: t::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
            const _: t::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
            const _: t::fmi3GetInt8TYPE = Some(fmi3GetInt8);
            const _: t::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
            const _: t::fmi3GetInt16TYPE = Some(fmi3GetInt16);
            const _: t::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
            const _: t::fmi3GetInt32TYPE = Some(fmi3GetInt32);
            const _: t::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
            const _: t::fmi3GetInt64TYPE = Some(fmi3GetInt64);
            const _: t::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
            const _: t::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
            const _: t::fmi3GetStringTYPE = Some(fmi3GetString);
            const _: t::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
            const _: t::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
            const _: t::fmi3SetInt8TYPE = Some(fmi3SetInt8);
            const _: t::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
            const _: t::fmi3SetInt16TYPE = Some(fmi3SetInt16);
            const _: t::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
            const _: t::fmi3SetInt32TYPE = Some(fmi3SetInt32);
            const _: t::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
            const _: t::fmi3SetInt64TYPE = Some(fmi3SetInt64);
            const _: t::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
            const _: t::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
            const _: t::fmi3SetStringTYPE = Some(fmi3SetString);
            const _: t::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
            const _: t::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
            const _: t::fmi3GetClockTYPE = Some(fmi3GetClock);
            const _: t::fmi3SetClockTYPE = Some(fmi3SetClock);
            const _: t::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
            const _: t::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
            const _: t::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
            const _: t::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
            const _: t::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
            const _: t::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
            const _: t::fmi3DoStepTYPE = Some(fmi3DoStep);
            const _: t::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
            const _: t::fmi3GetNumberOfVariableDependenciesTYPE =
                Some(fmi3GetNumberOfVariableDependencies);
            const _: t::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
            const _: t::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
            const _: t::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
            const _: t::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
            const _: t::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
            const _: t::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
            const _: t::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
            const _: t::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
            const _: t::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
            const _: t::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
            const _: t::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
            const _: t::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
            const _: t::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
            const _: t::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
            const _: t::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
            const _: t::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
            const _: t::fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
            const _: t::fmi3SetTimeTYPE = Some(fmi3SetTime);
            const _: t::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
            const _: t::fmi3GetContinuousStateDerivativesTYPE =
                Some(fmi3GetContinuousStateDerivatives);
            const _: t::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
            const _: t::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
            const _: t::fmi3GetNominalsOfContinuousStatesTYPE =
                Some(fmi3GetNominalsOfContinuousStates);
            const _: t::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
            const _: t::fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
            const _: t::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
            const _: t::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
            const _: t::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);
        }
    };
}

/// `fmi3Error` functions with a log message saying why, one per line:
/// `name(arguments after the instance) => reason in abi3::why;`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_not_provided {
    ($($name:ident($($arg:ident: $ty:ty),* $(,)?) => $why:ident;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
                unsafe { a::not_provided::<M>(c, stringify!($name), why::$why) }
            }
        )*
    };
}

/// Getters and setters of a type no variable has, one per line:
/// `name(arguments after instance, valueReferences, nValueReferences) => Type;`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_variable_of_type {
    ($($name:ident($($arg:ident: $ty:ty),* $(,)?) => $type:ident;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                $($arg: $ty),*
            ) -> fmi3Status {
                unsafe { a::no_variable_of_type::<M>(c, stringify!($name), stringify!($type), vr, n) }
            }
        )*
    };
}
