//! [`export_fmu!`]: the standard's symbol names bound to one model.

/// Exports every FMI 2.0 and every FMI 3.0 function (Co-Simulation and Model
/// Exchange) for `$model` (a type
/// implementing [`Model`](crate::Model)), so one binary serves both archives.
/// Invoke once, in the model's cdylib crate. Each symbol is checked against its
/// `fmi2*TYPE` / `fmi3*TYPE` typedef at compile time.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        /// The FMI 2.0 C symbols of this FMU.
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        pub mod fmi2_exports {
            use super::*;
            use $crate::abi as a;
            use $crate::abi::{
                fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2EventInfo,
                fmi2FMUstate, fmi2Integer, fmi2Real, fmi2Status, fmi2StatusKind, fmi2String,
                fmi2Type, fmi2ValueReference,
            };
            use $crate::sys as t;
            type M = $model;

            fn guid() -> &'static str {
                static GUID: ::std::sync::OnceLock<String> = ::std::sync::OnceLock::new();
                GUID.get_or_init($crate::guid::<M>).as_str()
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                a::get_types_platform()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                a::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                unsafe { a::set_debug_logging::<M>("fmi2SetDebugLogging", c, on != 0, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                kind: fmi2Type,
                guid_in: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                unsafe {
                    a::instantiate::<M>(
                        guid(),
                        name,
                        kind,
                        guid_in,
                        resources,
                        functions,
                        visible,
                        logging_on,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { a::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { a::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { a::enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { a::exit_initialization_mode::<M>("fmi2ExitInitializationMode", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { a::terminate::<M>("fmi2Terminate", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { a::reset::<M>("fmi2Reset", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { a::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { a::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { a::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                n: usize,
                _v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { a::no_strings::<M>(c, "fmi2GetString", n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { a::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { a::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { a::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                n: usize,
                _v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { a::no_strings::<M>(c, "fmi2SetString", n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { a::get_fmu_state::<M>("fmi2GetFMUstate", c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { a::set_fmu_state::<M>("fmi2SetFMUstate", c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { a::free_fmu_state::<M>("fmi2FreeFMUstate", c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe {
                    a::serialized_fmu_state_size::<M>("fmi2SerializedFMUstateSize", c, s, size)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { a::serialize_fmu_state::<M>("fmi2SerializeFMUstate", c, s, bytes, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe {
                    a::deserialize_fmu_state::<M>("fmi2DeSerializeFMUstate", c, bytes, size, s)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _unknown: *const fmi2ValueReference,
                _n_unknown: usize,
                _known: *const fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const fmi2Real,
                _dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { a::unsupported::<M>(c, "fmi2GetDirectionalDerivative") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { a::unsupported::<M>(c, "fmi2SetRealInputDerivatives") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { a::unsupported::<M>(c, "fmi2GetRealOutputDerivatives") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { a::do_step::<M>(c, t, h, no_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { a::unsupported::<M>(c, "fmi2CancelStep") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { a::get_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { a::get_real_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                _k: fmi2StatusKind,
                _v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { a::status_not_provided::<M>(c, "fmi2GetIntegerStatus") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { a::get_boolean_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                _k: fmi2StatusKind,
                _v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { a::status_not_provided::<M>(c, "fmi2GetStringStatus") }
            }

            // Model Exchange; a Co-Simulation instance is never in the states
            // these are allowed in.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, t: fmi2Real) -> fmi2Status {
                unsafe { a::set_time::<M>("fmi2SetTime", c, t) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                x: *const fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { a::set_continuous_states::<M>("fmi2SetContinuousStates", c, x, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { a::get_continuous_states::<M>("fmi2GetContinuousStates", c, x, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                dx: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { a::get_derivatives::<M>("fmi2GetDerivatives", c, dx, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                nominals: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe {
                    a::get_nominals::<M>("fmi2GetNominalsOfContinuousStates", c, nominals, nx)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                z: *mut fmi2Real,
                ni: usize,
            ) -> fmi2Status {
                unsafe { a::get_event_indicators::<M>("fmi2GetEventIndicators", c, z, ni) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                unsafe { a::enter_event_mode::<M>("fmi2EnterEventMode", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                info: *mut fmi2EventInfo,
            ) -> fmi2Status {
                unsafe { a::new_discrete_states::<M>(c, info) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                unsafe { a::enter_continuous_time_mode::<M>("fmi2EnterContinuousTimeMode", c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                _no_prior: fmi2Boolean,
                enter_event_mode: *mut fmi2Boolean,
                terminate: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    a::completed_integrator_step::<M, _>(
                        "fmi2CompletedIntegratorStep",
                        c,
                        enter_event_mode,
                        terminate,
                    )
                }
            }

            // Each symbol against the standard's typedef.
            const _: t::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
            const _: t::fmi2GetVersionTYPE = Some(fmi2GetVersion);
            const _: t::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
            const _: t::fmi2InstantiateTYPE = Some(fmi2Instantiate);
            const _: t::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
            const _: t::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
            const _: t::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
            const _: t::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
            const _: t::fmi2TerminateTYPE = Some(fmi2Terminate);
            const _: t::fmi2ResetTYPE = Some(fmi2Reset);
            const _: t::fmi2GetRealTYPE = Some(fmi2GetReal);
            const _: t::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
            const _: t::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
            const _: t::fmi2GetStringTYPE = Some(fmi2GetString);
            const _: t::fmi2SetRealTYPE = Some(fmi2SetReal);
            const _: t::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
            const _: t::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
            const _: t::fmi2SetStringTYPE = Some(fmi2SetString);
            const _: t::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
            const _: t::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
            const _: t::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
            const _: t::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
            const _: t::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
            const _: t::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
            const _: t::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
            const _: t::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
            const _: t::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
            const _: t::fmi2DoStepTYPE = Some(fmi2DoStep);
            const _: t::fmi2CancelStepTYPE = Some(fmi2CancelStep);
            const _: t::fmi2GetStatusTYPE = Some(fmi2GetStatus);
            const _: t::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
            const _: t::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
            const _: t::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
            const _: t::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
            const _: t::fmi2SetTimeTYPE = Some(fmi2SetTime);
            const _: t::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
            const _: t::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
            const _: t::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
            const _: t::fmi2GetNominalsOfContinuousStatesTYPE =
                Some(fmi2GetNominalsOfContinuousStates);
            const _: t::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
            const _: t::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
            const _: t::fmi2NewDiscreteStatesTYPE = Some(fmi2NewDiscreteStates);
            const _: t::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
            const _: t::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
        }

        $crate::export_fmi3!($model);
    };
}
