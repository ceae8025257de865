//! Random FMI call sequences against the built binaries, FMI 2.0 and FMI 3.0
//! (one generator of calls, each applied in its version's terms): any order, null
//! pointers, unknown and duplicated value references, wrong types, NaN/Inf/huge
//! values, bad step sizes and communication points, foreign and freed FMU
//! states, truncated and random serialized states, and parameter values drawn
//! inside the ranges the modelDescription declares (so random parameter sets
//! really initialize). Every call must return a status the standard allows; none
//! may crash, abort or take longer than `FUZZ_CALL_LIMIT_MS` (default 2000 ms of
//! the calling thread's CPU time; a failure names the call, the sequence and its
//! replay seed).
//!
//! `FUZZ_CASES` sets the number of sequences per FMU (default [`DEFAULT_CASES`]). Each
//! campaign prints its seed at the start (to stderr, uncaptured), and sequence `k`
//! is generated from the seed and `k` alone, so one failing sequence replays on its
//! own: a failure names both, as in
//!
//! ```text
//! FUZZ_SEED=1234 FUZZ_CASE=567 cargo test --release -p fmu-conformance \
//!     --test random_calls piezo_beam_survives_random_call_sequences
//! ```
//!
//! `FUZZ_SEED` alone reruns a whole campaign; `FUZZ_CASE` runs only that sequence.

// Test helpers fail the test by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::ffi::CString;
use std::hash::{BuildHasher, RandomState};
use std::io::Write;
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};

use fmu_conformance::{callbacks, fmu_path, sys, sys3, LoadedFmu, LoadedFmu3};
use model_description::ModelDescription;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// A value an importer might pass for a Real.
fn real_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e308),
        Just(-1e308),
        Just(f64::MIN_POSITIVE),
        -10.0..10.0f64,
    ]
}

/// Start and stop times: the edges, and one ordinary stop time (the
/// controller's envelope depends on the stop time, so ordinary values are kept
/// to a few to let valid initializations reuse it).
fn time_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(10.0),
        Just(-1.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1e308),
        Just(1e308),
    ]
}

#[derive(Clone, Debug)]
enum Op {
    Instantiate {
        bad_guid: bool,
        model_exchange: bool,
        null_name: bool,
    },
    Free(usize),
    Setup(usize, f64, Option<f64>),
    Enter(usize),
    Exit(usize),
    Terminate(usize),
    Reset(usize),
    SetReal(usize, Vec<u32>, Vec<f64>, bool),
    SetInteger(usize, Vec<u32>, Vec<i32>),
    SetBoolean(usize, Vec<u32>, Vec<i32>),
    GetReal(usize, Vec<u32>, bool),
    GetInteger(usize, Vec<u32>),
    GetBoolean(usize, Vec<u32>),
    Strings(usize, usize),
    DoStep(usize, f64, f64),
    DoStepAtTime(usize, f64),
    GetState(usize, bool),
    SetState(usize, usize),
    FreeState(usize, usize),
    Serialize(usize, usize),
    Deserialize(usize, Vec<u8>, Option<usize>),
    Logging(usize, bool, Vec<u8>),
    Status(usize, u8, u32),
    Unsupported(usize, u8),
    /// A Model Exchange function (FMI 2.0, where offered): which, values, the
    /// array length passed, a null array or out-argument.
    ModelExchange(usize, u8, Vec<f64>, usize, bool),
}

/// The value references of one FMU plus out-of-range ones.
fn vrs(known: Vec<u32>) -> impl Strategy<Value = Vec<u32>> {
    let pick = prop_oneof![
        proptest::sample::select(known),
        Just(u32::MAX),
        Just(1000u32),
    ];
    proptest::collection::vec(pick, 0..4)
}

fn op(known: Vec<u32>, integer_values: Vec<i32>) -> impl Strategy<Value = Op> {
    let i = 0usize..3;
    let ints = proptest::collection::vec(proptest::sample::select(integer_values), 0..4);
    prop_oneof![
        3 => (any::<bool>(), prop::bool::weighted(0.05), prop::bool::weighted(0.05))
            .prop_map(|(g, m, n)| Op::Instantiate { bad_guid: g && m, model_exchange: m, null_name: n }),
        1 => i.clone().prop_map(Op::Free),
        2 => (i.clone(), time_value(), prop::option::of(time_value())).prop_map(|(a, b, c)| Op::Setup(a, b, c)),
        3 => i.clone().prop_map(Op::Enter),
        3 => i.clone().prop_map(Op::Exit),
        1 => i.clone().prop_map(Op::Terminate),
        1 => i.clone().prop_map(Op::Reset),
        4 => (i.clone(), vrs(known.clone()), proptest::collection::vec(real_value(), 0..4), prop::bool::weighted(0.1))
            .prop_map(|(a, v, x, null)| Op::SetReal(a, v, x, null)),
        2 => (i.clone(), vrs(known.clone()), ints.clone()).prop_map(|(a, v, x)| Op::SetInteger(a, v, x)),
        1 => (i.clone(), vrs(known.clone()), ints).prop_map(|(a, v, x)| Op::SetBoolean(a, v, x)),
        3 => (i.clone(), vrs(known.clone()), prop::bool::weighted(0.1)).prop_map(|(a, v, n)| Op::GetReal(a, v, n)),
        1 => (i.clone(), vrs(known.clone())).prop_map(|(a, v)| Op::GetInteger(a, v)),
        1 => (i.clone(), vrs(known)).prop_map(|(a, v)| Op::GetBoolean(a, v)),
        1 => (i.clone(), 0usize..3).prop_map(|(a, n)| Op::Strings(a, n)),
        3 => (i.clone(), real_value(), prop_oneof![Just(1e-4), Just(1e-3), real_value()]).prop_map(|(a, t, h)| Op::DoStep(a, t, h)),
        6 => (i.clone(), prop_oneof![Just(1e-4), Just(1e-2), Just(0.37), real_value()]).prop_map(|(a, h)| Op::DoStepAtTime(a, h)),
        2 => (i.clone(), any::<bool>()).prop_map(|(a, r)| Op::GetState(a, r)),
        2 => (i.clone(), 0usize..4).prop_map(|(a, s)| Op::SetState(a, s)),
        1 => (i.clone(), 0usize..4).prop_map(|(a, s)| Op::FreeState(a, s)),
        1 => (i.clone(), 0usize..4).prop_map(|(a, s)| Op::Serialize(a, s)),
        1 => (i.clone(), proptest::collection::vec(any::<u8>(), 0..64), prop::option::of(0usize..4)).prop_map(|(a, b, t)| Op::Deserialize(a, b, t)),
        1 => (i.clone(), any::<bool>(), proptest::collection::vec(0u8..6, 0..3)).prop_map(|(a, on, c)| Op::Logging(a, on, c)),
        1 => (i.clone(), 0u8..4, 0u32..5).prop_map(|(a, w, k)| Op::Status(a, w, k)),
        1 => (i.clone(), 0u8..4).prop_map(|(a, w)| Op::Unsupported(a, w)),
        6 => (i, 0u8..10, proptest::collection::vec(real_value(), 5), 0usize..6, prop::bool::weighted(0.05))
            .prop_map(|(a, w, x, n, null)| Op::ModelExchange(a, w, x, n, null)),
    ]
}

/// Parameter values the fuzzer passes: the edges (NaN, infinities, huge, 0, -1)
/// as drawn, and every ordinary draw (`v` in -10..10, uniform) mapped into the
/// parameter's declared range as the modelDescription states it
/// ([`in_range`]), so valid initializations run on random parameter sets, each
/// a miss of the controller's envelope memo; inputs get every value.
fn parameter_value(description: &ModelDescription, vr: u32, v: f64) -> f64 {
    let Some(var) = description.model_variables.iter().find(|x| {
        x.value_reference == vr && x.causality == model_description::Causality::Parameter
    }) else {
        return v;
    };
    let edge = !v.is_finite() || v.abs() > 1e300 || v == 0.0 || v == -1.0;
    if edge {
        return v;
    }
    // Uniform in [0, 1).
    let u = ((v + 10.0) / 20.0).clamp(0.0, 1.0 - f64::EPSILON);
    match &var.kind {
        model_description::VariableKind::Real(r) => {
            in_range(u, r.min, r.max, r.start.unwrap_or(1.0))
        }
        model_description::VariableKind::Integer(i) => in_range(
            u,
            i.min.map(f64::from),
            i.max.map(f64::from),
            i.start.map_or(1.0, f64::from),
        )
        .round(),
        model_description::VariableKind::Enumeration(e) => {
            let items = description
                .type_definitions
                .iter()
                .find(|t| t.name == e.declared_type)
                .map_or(1, |t| match &t.kind {
                    model_description::SimpleTypeKind::Enumeration { items, .. } => items.len(),
                    _ => 1,
                });
            1.0 + (u * items as f64).floor()
        }
        _ => v,
    }
}

/// A value of `[min, max]` for `u` in `[0, 1)`: a tenth of the draws at each edge
/// (the extreme finite values where no bound is declared) and one in twenty at
/// the start value; the rest log-uniform over `start · 1e±4` (1 for a start of
/// 0) clipped to the range for a non-negative scale parameter, uniform over
/// `start ± 10 (|start| + 1)` clipped to the range for a signed one.
fn in_range(u: f64, min: Option<f64>, max: Option<f64>, start: f64) -> f64 {
    let lo = min.unwrap_or(-f64::MAX);
    let hi = max.unwrap_or(f64::MAX);
    if u < 0.1 {
        return lo;
    }
    if u < 0.2 {
        return hi;
    }
    if u < 0.25 {
        return start;
    }
    let w = (u - 0.25) / 0.75;
    let x = if lo >= 0.0 {
        let scale = if start > 0.0 { start } else { 1.0 };
        let (a, b) = ((scale * 1e-4).ln(), (scale * 1e4).ln());
        (a + w * (b - a)).exp()
    } else {
        let span = 10.0 * (start.abs() + 1.0);
        start - span + 2.0 * span * w
    };
    x.clamp(lo, hi)
}

/// The binary a sequence calls, in its FMI version.
#[derive(Clone, Copy)]
enum Binary<'a> {
    Fmi2(&'a LoadedFmu),
    Fmi3(&'a LoadedFmu3),
}

/// Instances and states alive during one sequence, with each instance's time.
struct World<'a> {
    binary: Binary<'a>,
    description: &'a ModelDescription,
    guid: CString,
    resources: CString,
    callbacks: Box<sys::fmi2CallbackFunctions>,
    instances: Vec<(sys::fmi2Component, f64)>,
    /// FMU states: (owner index, pointer); pointers of freed states are kept to
    /// be passed again (the FMU must refuse them without touching them).
    states: Vec<(usize, sys::fmi2FMUstate)>,
    serialized: Option<Vec<u8>>,
}

fn allowed(status: sys::fmi2Status) -> Result<(), TestCaseError> {
    prop_assert!(status <= sys::fmi2Status_fmi2Fatal, "status {status}");
    prop_assert!(
        status != sys::fmi2Status_fmi2Pending,
        "fmi2Pending from a synchronous FMU"
    );
    Ok(())
}

/// The FMI 3.0 statuses are FMI 2.0's first five.
fn allowed3(status: sys3::fmi3Status) -> Result<(), TestCaseError> {
    prop_assert!(status <= sys3::fmi3Status_fmi3Fatal, "status {status}");
    Ok(())
}

impl<'a> World<'a> {
    fn new(binary: Binary<'a>) -> Self {
        let (description, guid, resources) = match binary {
            Binary::Fmi2(fmu) => (&fmu.description, &fmu.description.guid, &fmu.resources_uri),
            Binary::Fmi3(fmu) => (&fmu.description, &fmu.token, &fmu.resources_path),
        };
        World {
            binary,
            description,
            guid: CString::new(guid.clone()).unwrap_or_default(),
            resources: CString::new(resources.clone()).unwrap_or_default(),
            callbacks: Box::new(callbacks()),
            instances: Vec::new(),
            states: Vec::new(),
            serialized: None,
        }
    }

    fn inst(&self, i: usize) -> Option<(sys::fmi2Component, f64)> {
        self.instances.get(i % self.instances.len().max(1)).copied()
    }

    fn state(&self, s: usize) -> sys::fmi2FMUstate {
        self.states.get(s).map(|(_, p)| *p).unwrap_or(null_mut())
    }

    /// The instance `op` addresses (null when there is none: null-instance
    /// calls must be refused too) and its time.
    fn target(&self, op: &Op) -> (*mut std::ffi::c_void, f64) {
        match op {
            Op::Instantiate { .. } => (null_mut(), 0.0),
            Op::Free(i)
            | Op::Setup(i, ..)
            | Op::Enter(i)
            | Op::Exit(i)
            | Op::Terminate(i)
            | Op::Reset(i)
            | Op::SetReal(i, ..)
            | Op::SetInteger(i, ..)
            | Op::SetBoolean(i, ..)
            | Op::GetReal(i, ..)
            | Op::GetInteger(i, ..)
            | Op::GetBoolean(i, ..)
            | Op::Strings(i, ..)
            | Op::DoStep(i, ..)
            | Op::DoStepAtTime(i, ..)
            | Op::GetState(i, ..)
            | Op::SetState(i, ..)
            | Op::FreeState(i, ..)
            | Op::Serialize(i, ..)
            | Op::Deserialize(i, ..)
            | Op::Logging(i, ..)
            | Op::Status(i, ..)
            | Op::Unsupported(i, ..)
            | Op::ModelExchange(i, ..) => self.inst(*i).unwrap_or((null_mut(), 0.0)),
        }
    }

    fn apply(&mut self, op: &Op) -> Result<(), TestCaseError> {
        match self.binary {
            Binary::Fmi2(fmu) => self.apply2(fmu, op),
            Binary::Fmi3(fmu) => self.apply3(fmu, op),
        }
    }

    /// Forgets instance `k`, freed, and the states it owned.
    fn forget(&mut self, k: usize) {
        self.instances.remove(k);
        self.states.retain(|(o, _)| *o != k);
        for (o, _) in self.states.iter_mut() {
            if *o > k {
                *o -= 1;
            }
        }
    }

    /// Records a state `c` handed out, unless known already.
    fn keep_state(&mut self, c: *mut std::ffi::c_void, s: *mut std::ffi::c_void) {
        if !s.is_null() && !self.states.iter().any(|(_, p)| *p == s) {
            let owner = self
                .instances
                .iter()
                .position(|(x, _)| *x == c)
                .unwrap_or(0);
            self.states.push((owner, s));
        }
    }

    /// The bytes a deserialization is given: the last serialized state, a
    /// truncation of it, or random bytes.
    fn state_bytes(&self, random: &[u8], truncate: &Option<usize>) -> Vec<u8> {
        match (&self.serialized, truncate) {
            (Some(b), Some(k)) => b[..b.len() * k / 4].to_vec(),
            (Some(b), None) if random.is_empty() => b.clone(),
            _ => random.to_vec(),
        }
    }

    fn apply2(&mut self, fmu: &LoadedFmu, op: &Op) -> Result<(), TestCaseError> {
        let f = &fmu.f;
        let (c, t) = self.target(op);
        // SAFETY (whole match): every pointer passed is valid for the length
        // passed, or null, which the FMU must refuse; instances and states are
        // live ones or states the FMU itself must recognise as not live.
        unsafe {
            match op {
                Op::Instantiate {
                    bad_guid,
                    model_exchange,
                    null_name,
                } => {
                    if self.instances.len() >= 3 {
                        return Ok(());
                    }
                    let name = c"fuzz";
                    let guid = if *bad_guid {
                        c"{bad}".as_ptr()
                    } else {
                        self.guid.as_ptr()
                    };
                    let kind = if *model_exchange {
                        sys::fmi2Type_fmi2ModelExchange
                    } else {
                        sys::fmi2Type_fmi2CoSimulation
                    };
                    let c = (f.instantiate)(
                        if *null_name { null() } else { name.as_ptr() },
                        kind,
                        guid,
                        self.resources.as_ptr(),
                        &*self.callbacks,
                        0,
                        1,
                    );
                    // Model Exchange where the FMI 2.0 description offers it
                    let offered = !*model_exchange || self.description.model_exchange.is_some();
                    let should_work = !*bad_guid && offered && !*null_name;
                    prop_assert_eq!(!c.is_null(), should_work);
                    if !c.is_null() {
                        self.instances.push((c, 0.0));
                    }
                }
                Op::Free(i) => {
                    if !self.instances.is_empty() {
                        let k = i % self.instances.len();
                        (f.free_instance)(self.instances[k].0);
                        self.forget(k);
                    } else {
                        (f.free_instance)(null_mut());
                    }
                }
                Op::Setup(_, start, stop) => {
                    let s = (f.setup_experiment)(
                        c,
                        0,
                        0.0,
                        *start,
                        i32::from(stop.is_some()),
                        stop.unwrap_or(0.0),
                    );
                    allowed(s)?;
                    if s == sys::fmi2Status_fmi2OK {
                        self.set_time(c, *start);
                    }
                }
                Op::Enter(_) => allowed((f.enter_initialization_mode)(c))?,
                Op::Exit(_) => allowed((f.exit_initialization_mode)(c))?,
                Op::Terminate(_) => allowed((f.terminate)(c))?,
                Op::Reset(_) => {
                    let s = (f.reset)(c);
                    allowed(s)?;
                    if s == sys::fmi2Status_fmi2OK {
                        self.set_time(c, 0.0);
                    }
                }
                Op::SetReal(_, vr, v, null_values) => {
                    let n = vr.len().min(v.len());
                    let v: Vec<f64> = vr
                        .iter()
                        .zip(v)
                        .map(|(r, x)| parameter_value(self.description, *r, *x))
                        .collect();
                    allowed((f.set_real)(
                        c,
                        vr.as_ptr(),
                        n,
                        if *null_values { null() } else { v.as_ptr() },
                    ))?;
                }
                Op::SetInteger(_, vr, v) => {
                    let v: Vec<i32> = vr
                        .iter()
                        .zip(v)
                        .map(|(r, x)| parameter_value(self.description, *r, f64::from(*x)) as i32)
                        .collect();
                    allowed((f.set_integer)(
                        c,
                        vr.as_ptr(),
                        vr.len().min(v.len()),
                        v.as_ptr(),
                    ))?;
                }
                Op::SetBoolean(_, vr, v) => {
                    allowed((f.set_boolean)(
                        c,
                        vr.as_ptr(),
                        vr.len().min(v.len()),
                        v.as_ptr(),
                    ))?;
                }
                Op::GetReal(_, vr, null_values) => {
                    let mut out = vec![0.0; vr.len()];
                    let p = if *null_values {
                        null_mut()
                    } else {
                        out.as_mut_ptr()
                    };
                    allowed((f.get_real)(c, vr.as_ptr(), vr.len(), p))?;
                }
                Op::GetInteger(_, vr) => {
                    let mut out = vec![0; vr.len()];
                    allowed((f.get_integer)(c, vr.as_ptr(), vr.len(), out.as_mut_ptr()))?;
                }
                Op::GetBoolean(_, vr) => {
                    let mut out = vec![0; vr.len()];
                    allowed((f.get_boolean)(c, vr.as_ptr(), vr.len(), out.as_mut_ptr()))?;
                }
                Op::Strings(_, n) => {
                    let vr = [0u32; 2];
                    let mut out: [sys::fmi2String; 2] = [null(); 2];
                    let n = (*n).min(2);
                    allowed((f.get_string)(c, vr.as_ptr(), n, out.as_mut_ptr()))?;
                    let vals = [c"x".as_ptr(); 2];
                    allowed((f.set_string)(c, vr.as_ptr(), n, vals.as_ptr()))?;
                }
                Op::DoStep(_, t, h) => allowed((f.do_step)(c, *t, *h, 1))?,
                Op::DoStepAtTime(_, h) => {
                    let s = (f.do_step)(c, t, *h, 1);
                    allowed(s)?;
                    if s == sys::fmi2Status_fmi2OK {
                        self.set_time(c, t + h);
                    }
                }
                Op::GetState(_, reuse) => {
                    let mut s: sys::fmi2FMUstate = if *reuse { self.state(0) } else { null_mut() };
                    let status = (f.get_fmu_state)(c, &mut s);
                    allowed(status)?;
                    if status == sys::fmi2Status_fmi2OK {
                        self.keep_state(c, s);
                    }
                }
                Op::SetState(_, s) => allowed((f.set_fmu_state)(c, self.state(*s)))?,
                Op::FreeState(_, s) => {
                    let mut p = self.state(*s);
                    allowed((f.free_fmu_state)(c, &mut p))?;
                    // A freed state stays in the list: passing it again must be refused.
                }
                Op::Serialize(_, s) => {
                    let state = self.state(*s);
                    let mut size = 0usize;
                    let st = (f.serialized_fmu_state_size)(c, state, &mut size);
                    allowed(st)?;
                    if st == sys::fmi2Status_fmi2OK {
                        prop_assert!(size < 1 << 20, "serialized state of {size} bytes");
                        let mut buf = vec![0u8; size];
                        let st =
                            (f.serialize_fmu_state)(c, state, buf.as_mut_ptr() as *mut _, size);
                        allowed(st)?;
                        if st == sys::fmi2Status_fmi2OK {
                            self.serialized = Some(buf);
                        }
                        // A wrong size must be refused, not overrun.
                        let mut small = vec![0u8; size / 2];
                        allowed((f.serialize_fmu_state)(
                            c,
                            state,
                            small.as_mut_ptr() as *mut _,
                            small.len(),
                        ))?;
                    }
                }
                Op::Deserialize(_, random, truncate) => {
                    let bytes = self.state_bytes(random, truncate);
                    let mut s: sys::fmi2FMUstate = null_mut();
                    let st = (f.deserialize_fmu_state)(
                        c,
                        bytes.as_ptr() as *const _,
                        bytes.len(),
                        &mut s,
                    );
                    allowed(st)?;
                    if st == sys::fmi2Status_fmi2OK {
                        self.keep_state(c, s);
                    }
                }
                Op::Logging(_, on, cats) => {
                    let ptrs = category_pointers(cats);
                    allowed((f.set_debug_logging)(
                        c,
                        i32::from(*on),
                        ptrs.len(),
                        ptrs.as_ptr(),
                    ))?;
                    allowed((f.set_debug_logging)(c, 1, 2, null()))?;
                }
                Op::Status(_, which, kind) => {
                    let mut st: sys::fmi2Status = 0;
                    let mut r = 0.0;
                    let mut i = 0;
                    let mut b = 0;
                    let mut s: sys::fmi2String = null();
                    let status = match which {
                        0 => (f.get_status)(c, *kind, &mut st),
                        1 => (f.get_real_status)(c, *kind, &mut r),
                        2 => (f.get_integer_status)(c, *kind, &mut i),
                        _ => (f.get_boolean_status)(c, *kind, &mut b),
                    };
                    allowed(status)?;
                    allowed((f.get_string_status)(c, *kind, &mut s))?;
                    allowed((f.get_real_status)(c, *kind, null_mut()))?;
                }
                Op::Unsupported(_, which) => {
                    let vr = [0u32];
                    let order = [1i32];
                    let mut v = [0.0];
                    let status = match which {
                        0 => (f.get_directional_derivative)(
                            c,
                            vr.as_ptr(),
                            1,
                            vr.as_ptr(),
                            1,
                            v.as_ptr(),
                            v.as_mut_ptr(),
                        ),
                        1 => (f.set_real_input_derivatives)(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            v.as_ptr(),
                        ),
                        2 => (f.get_real_output_derivatives)(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            v.as_mut_ptr(),
                        ),
                        _ => (f.cancel_step)(c),
                    };
                    prop_assert!(
                        status == sys::fmi2Status_fmi2Error
                            || status == sys::fmi2Status_fmi2Fatal
                            || c.is_null()
                    );
                    allowed(status)?;
                }
                Op::ModelExchange(_, which, x, n, null) => {
                    let Some(me) = &fmu.me else {
                        return Ok(());
                    };
                    // `n` elements, or null
                    let mut buf = x[..*n].to_vec();
                    let p = if *null { null_mut() } else { buf.as_mut_ptr() };
                    let mut info = sys::fmi2EventInfo {
                        newDiscreteStatesNeeded: 0,
                        terminateSimulation: 0,
                        nominalsOfContinuousStatesChanged: 0,
                        valuesOfContinuousStatesChanged: 0,
                        nextEventTimeDefined: 0,
                        nextEventTime: 0.0,
                    };
                    let (mut enter, mut terminate) = (0, 0);
                    let status = match which {
                        0 => (me.set_time)(c, x[0]),
                        1 => (me.set_continuous_states)(c, p, *n),
                        2 => (me.get_continuous_states)(c, p, *n),
                        3 => (me.get_derivatives)(c, p, *n),
                        4 => (me.get_nominals)(c, p, *n),
                        5 => (me.get_event_indicators)(c, p, *n),
                        6 => (me.enter_event_mode)(c),
                        7 => {
                            (me.new_discrete_states)(c, if *null { null_mut() } else { &mut info })
                        }
                        8 => (me.enter_continuous_time_mode)(c),
                        _ => (me.completed_integrator_step)(
                            c,
                            1,
                            if *null { null_mut() } else { &mut enter },
                            &mut terminate,
                        ),
                    };
                    allowed(status)?;
                    if status == sys::fmi2Status_fmi2OK && !*null {
                        // states and nominals are finite (derivatives of huge states may overflow)
                        prop_assert!(buf.iter().all(|v| v.is_finite()) || !matches!(*which, 2 | 4));
                        if *which == 7 && info.nextEventTimeDefined != 0 {
                            prop_assert!(info.nextEventTime.is_finite());
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// `op` in FMI 3.0's terms: `Setup` is the experiment of
    /// `fmi3EnterInitializationMode`, Integer calls go to `Int32` and `Int64`
    /// (Enumerations), `Strings` to every type these models lack, `Status` to the
    /// dependency queries, `Unsupported` to the event, clock, configuration,
    /// derivative and Model Exchange functions.
    fn apply3(&mut self, fmu: &LoadedFmu3, op: &Op) -> Result<(), TestCaseError> {
        let f = &fmu.f;
        let (c, t) = self.target(op);
        const OK: sys3::fmi3Status = sys3::fmi3Status_fmi3OK;
        // SAFETY (whole match): as in `apply2`.
        unsafe {
            match op {
                // the FMI 3.0 binaries offer no Model Exchange (`Unsupported` calls it)
                Op::ModelExchange(..) => {}
                Op::Instantiate {
                    bad_guid,
                    model_exchange,
                    null_name,
                } => {
                    if self.instances.len() >= 3 {
                        return Ok(());
                    }
                    let name = if *null_name { null() } else { c"fuzz".as_ptr() };
                    let token = if *bad_guid {
                        c"{bad}".as_ptr()
                    } else {
                        self.guid.as_ptr()
                    };
                    let c = if *model_exchange {
                        f.fmi3InstantiateModelExchange(
                            name,
                            token,
                            self.resources.as_ptr(),
                            false,
                            true,
                            null_mut(),
                            Some(fmu_conformance::checking_logger3),
                        )
                    } else {
                        fmu.instantiate(name, token)
                    };
                    let offered = !*model_exchange || self.description.model_exchange.is_some();
                    let should_work = !*bad_guid && offered && !*null_name;
                    prop_assert_eq!(!c.is_null(), should_work);
                    if !c.is_null() {
                        self.instances.push((c, 0.0));
                    }
                }
                Op::Free(i) => {
                    if !self.instances.is_empty() {
                        let k = i % self.instances.len();
                        f.fmi3FreeInstance(self.instances[k].0);
                        self.forget(k);
                    } else {
                        f.fmi3FreeInstance(null_mut());
                    }
                }
                Op::Setup(_, start, stop) => {
                    let s = f.fmi3EnterInitializationMode(
                        c,
                        true,
                        1e-6,
                        *start,
                        stop.is_some(),
                        stop.unwrap_or(0.0),
                    );
                    allowed3(s)?;
                    if s == OK {
                        self.set_time(c, *start);
                    }
                }
                Op::Enter(_) => {
                    let s = f.fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0);
                    allowed3(s)?;
                    if s == OK {
                        self.set_time(c, 0.0);
                    }
                }
                Op::Exit(_) => allowed3(f.fmi3ExitInitializationMode(c))?,
                Op::Terminate(_) => allowed3(f.fmi3Terminate(c))?,
                Op::Reset(_) => {
                    let s = f.fmi3Reset(c);
                    allowed3(s)?;
                    if s == OK {
                        self.set_time(c, 0.0);
                    }
                }
                Op::SetReal(_, vr, v, null_values) => {
                    let n = vr.len().min(v.len());
                    let v: Vec<f64> = vr
                        .iter()
                        .zip(v)
                        .map(|(r, x)| parameter_value(self.description, *r, *x))
                        .collect();
                    let p = if *null_values { null() } else { v.as_ptr() };
                    allowed3(f.fmi3SetFloat64(c, vr.as_ptr(), n, p, n))?;
                    // nValues must match.
                    allowed3(f.fmi3SetFloat64(c, vr.as_ptr(), n, p, n + 1))?;
                }
                Op::SetInteger(_, vr, v) => {
                    let v: Vec<f64> = vr
                        .iter()
                        .zip(v)
                        .map(|(r, x)| parameter_value(self.description, *r, f64::from(*x)))
                        .collect();
                    let n = vr.len().min(v.len());
                    let v32: Vec<i32> = v.iter().map(|x| *x as i32).collect();
                    let v64: Vec<i64> = v.iter().map(|x| *x as i64).collect();
                    allowed3(f.fmi3SetInt32(c, vr.as_ptr(), n, v32.as_ptr(), n))?;
                    allowed3(f.fmi3SetInt64(c, vr.as_ptr(), n, v64.as_ptr(), n))?;
                }
                Op::SetBoolean(_, vr, v) => {
                    let n = vr.len().min(v.len());
                    // Bytes other than 0 and 1 too, as a C caller may pass them.
                    let bytes: Vec<u8> = v.iter().map(|x| *x as u8).collect();
                    allowed3(f.fmi3SetBoolean(
                        c,
                        vr.as_ptr(),
                        n,
                        bytes.as_ptr() as *const bool,
                        n,
                    ))?;
                }
                Op::GetReal(_, vr, null_values) => {
                    let mut out = vec![0.0; vr.len()];
                    let p = if *null_values {
                        null_mut()
                    } else {
                        out.as_mut_ptr()
                    };
                    allowed3(f.fmi3GetFloat64(c, vr.as_ptr(), vr.len(), p, vr.len()))?;
                }
                Op::GetInteger(_, vr) => {
                    let n = vr.len();
                    let mut a = vec![0i32; n];
                    let mut b = vec![0i64; n];
                    allowed3(f.fmi3GetInt32(c, vr.as_ptr(), n, a.as_mut_ptr(), n))?;
                    allowed3(f.fmi3GetInt64(c, vr.as_ptr(), n, b.as_mut_ptr(), n))?;
                }
                Op::GetBoolean(_, vr) => {
                    let mut out = vec![false; vr.len()];
                    allowed3(f.fmi3GetBoolean(
                        c,
                        vr.as_ptr(),
                        vr.len(),
                        out.as_mut_ptr(),
                        vr.len(),
                    ))?;
                }
                Op::Strings(_, n) => {
                    let vr = [0u32, u32::MAX];
                    let n = (*n).min(2);
                    let mut buf = [0u64; 2];
                    let out = buf.as_mut_ptr();
                    let mut sizes = [0usize; 2];
                    let mut clocks = [false; 2];
                    let mut strings: [sys3::fmi3String; 2] = [null(); 2];
                    let mut binaries: [sys3::fmi3Binary; 2] = [null(); 2];
                    let results = [
                        f.fmi3GetFloat32(c, vr.as_ptr(), n, out as *mut f32, n),
                        f.fmi3GetInt8(c, vr.as_ptr(), n, out as *mut i8, n),
                        f.fmi3GetUInt8(c, vr.as_ptr(), n, out as *mut u8, n),
                        f.fmi3GetInt16(c, vr.as_ptr(), n, out as *mut i16, n),
                        f.fmi3GetUInt16(c, vr.as_ptr(), n, out as *mut u16, n),
                        f.fmi3GetUInt32(c, vr.as_ptr(), n, out as *mut u32, n),
                        f.fmi3GetUInt64(c, vr.as_ptr(), n, out, n),
                        f.fmi3GetString(c, vr.as_ptr(), n, strings.as_mut_ptr(), n),
                        f.fmi3GetBinary(
                            c,
                            vr.as_ptr(),
                            n,
                            sizes.as_mut_ptr(),
                            binaries.as_mut_ptr(),
                            n,
                        ),
                        f.fmi3GetClock(c, vr.as_ptr(), n, clocks.as_mut_ptr()),
                        f.fmi3SetFloat32(c, vr.as_ptr(), n, out as *const f32, n),
                        f.fmi3SetInt8(c, vr.as_ptr(), n, out as *const i8, n),
                        f.fmi3SetUInt64(c, vr.as_ptr(), n, out, n),
                        f.fmi3SetString(c, vr.as_ptr(), n, [c"x".as_ptr(); 2].as_ptr(), n),
                        f.fmi3SetBinary(c, vr.as_ptr(), n, sizes.as_ptr(), binaries.as_ptr(), n),
                        f.fmi3SetClock(c, vr.as_ptr(), n, clocks.as_ptr()),
                    ];
                    for s in results {
                        allowed3(s)?;
                        prop_assert!(n == 0 || s != OK, "a type no variable has was accepted");
                    }
                }
                Op::DoStep(_, t, h) => {
                    let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
                    allowed3(
                        f.fmi3DoStep(c, *t, *h, true, &mut e, &mut term, &mut early, &mut last),
                    )?;
                }
                Op::DoStepAtTime(_, h) => {
                    let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
                    let s = f.fmi3DoStep(c, t, *h, true, &mut e, &mut term, &mut early, &mut last);
                    allowed3(s)?;
                    if s == OK {
                        prop_assert!(
                            !e && !term && !early,
                            "an event, termination or early return"
                        );
                        prop_assert_eq!(last, t + h);
                        self.set_time(c, t + h);
                    }
                }
                Op::GetState(_, reuse) => {
                    let mut s: sys3::fmi3FMUState = if *reuse { self.state(0) } else { null_mut() };
                    let status = f.fmi3GetFMUState(c, &mut s);
                    allowed3(status)?;
                    if status == OK {
                        self.keep_state(c, s);
                    }
                }
                Op::SetState(_, s) => allowed3(f.fmi3SetFMUState(c, self.state(*s)))?,
                Op::FreeState(_, s) => {
                    let mut p = self.state(*s);
                    allowed3(f.fmi3FreeFMUState(c, &mut p))?;
                }
                Op::Serialize(_, s) => {
                    let state = self.state(*s);
                    let mut size = 0usize;
                    let st = f.fmi3SerializedFMUStateSize(c, state, &mut size);
                    allowed3(st)?;
                    if st == OK {
                        prop_assert!(size < 1 << 20, "serialized state of {size} bytes");
                        let mut buf = vec![0u8; size];
                        let st = f.fmi3SerializeFMUState(c, state, buf.as_mut_ptr(), size);
                        allowed3(st)?;
                        if st == OK {
                            self.serialized = Some(buf);
                        }
                        let mut small = vec![0u8; size / 2];
                        allowed3(f.fmi3SerializeFMUState(
                            c,
                            state,
                            small.as_mut_ptr(),
                            small.len(),
                        ))?;
                    }
                }
                Op::Deserialize(_, random, truncate) => {
                    let bytes = self.state_bytes(random, truncate);
                    let mut s: sys3::fmi3FMUState = null_mut();
                    let st = f.fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), &mut s);
                    allowed3(st)?;
                    if st == OK {
                        self.keep_state(c, s);
                    }
                }
                Op::Logging(_, on, cats) => {
                    let ptrs = category_pointers(cats);
                    allowed3(f.fmi3SetDebugLogging(c, *on, ptrs.len(), ptrs.as_ptr()))?;
                    allowed3(f.fmi3SetDebugLogging(c, true, 2, null()))?;
                }
                Op::Status(_, which, kind) => {
                    let mut n = 0usize;
                    let mut e = [0usize; 2];
                    let mut i = [0u32; 2];
                    let mut k = [0 as sys3::fmi3DependencyKind; 2];
                    let vr = *kind;
                    let s = match which {
                        0 => f.fmi3GetNumberOfVariableDependencies(c, vr, &mut n),
                        1 => f.fmi3GetNumberOfVariableDependencies(c, vr, null_mut()),
                        _ => f.fmi3GetVariableDependencies(
                            c,
                            vr,
                            e.as_mut_ptr(),
                            i.as_mut_ptr(),
                            e.as_mut_ptr(),
                            k.as_mut_ptr(),
                            2,
                        ),
                    };
                    allowed3(s)?;
                    prop_assert!(s != OK || c.is_null());
                }
                Op::Unsupported(_, which) => {
                    let vr = [0u32];
                    let order = [1i32];
                    let mut v = [0.0];
                    let mut b = [false; 6];
                    let mut n = 0usize;
                    let [b0, b1, b2, b3, b4, b5] = &mut b;
                    let status = match which {
                        0 => f.fmi3GetDirectionalDerivative(
                            c,
                            vr.as_ptr(),
                            1,
                            vr.as_ptr(),
                            1,
                            v.as_ptr(),
                            1,
                            v.as_mut_ptr(),
                            1,
                        ),
                        1 => f.fmi3EnterEventMode(c),
                        2 => f.fmi3EnterConfigurationMode(c),
                        3 => f.fmi3GetOutputDerivatives(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            v.as_mut_ptr(),
                            1,
                        ),
                        _ => [
                            f.fmi3UpdateDiscreteStates(c, b0, b1, b2, b3, b4, v.as_mut_ptr()),
                            f.fmi3CompletedIntegratorStep(c, true, b5, b0),
                            f.fmi3GetNumberOfContinuousStates(c, &mut n),
                            f.fmi3SetTime(c, 0.0),
                            f.fmi3EnterStepMode(c),
                            f.fmi3ActivateModelPartition(c, 0, 0.0),
                            f.fmi3SetIntervalDecimal(c, vr.as_ptr(), 1, v.as_ptr()),
                        ]
                        .into_iter()
                        .max()
                        .unwrap_or(OK),
                    };
                    // fmi3EnterEventMode serves a Model Exchange instance
                    let offered = *which == 1 && self.description.model_exchange.is_some();
                    prop_assert!(
                        status == sys3::fmi3Status_fmi3Error
                            || status == sys3::fmi3Status_fmi3Fatal
                            || c.is_null()
                            || offered
                    );
                    allowed3(status)?;
                    // The out-arguments of a refused step are not required, but
                    // a null one must be refused, not written.
                    allowed3(f.fmi3DoStep(
                        c,
                        t,
                        1e-4,
                        true,
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                    ))?;
                }
            }
        }
        Ok(())
    }

    fn set_time(&mut self, c: *mut std::ffi::c_void, t: f64) {
        if let Some(entry) = self.instances.iter_mut().find(|(x, _)| *x == c) {
            entry.1 = t;
        }
    }
}

impl Drop for World<'_> {
    fn drop(&mut self) {
        for (c, _) in self.instances.drain(..) {
            // SAFETY: live instances, freed once; their states go with them.
            match self.binary {
                Binary::Fmi2(fmu) => unsafe { (fmu.f.free_instance)(c) },
                Binary::Fmi3(fmu) => unsafe { fmu.f.fmi3FreeInstance(c) },
            }
        }
    }
}

/// Log category names a call passes: the four declared, an unknown and an empty one.
fn category_pointers(cats: &[u8]) -> Vec<*const std::ffi::c_char> {
    const NAMES: [&std::ffi::CStr; 6] = [
        c"logEvents",
        c"logStatusWarning",
        c"logStatusError",
        c"logAll",
        c"bogus",
        c"",
    ];
    cats.iter().map(|k| NAMES[*k as usize].as_ptr()).collect()
}

/// The shrinking budget of a failing sequence: what one runner over the default
/// 100000 sequences had, and the same for a replay, which then shrinks alike.
const SHRINK_ITERATIONS: u32 = 400_000;
/// The shrinking time of a failing sequence (ms).
const SHRINK_MILLISECONDS: u32 = 120_000;

/// Sequences per FMU unless `FUZZ_CASES` says otherwise: what fits the CI's time
/// now that parameter draws really initialize.
const DEFAULT_CASES: u64 = 100_000;

/// A `u64` from the environment variable `name`, if set; a malformed value fails
/// the test rather than silently fuzzing something else.
fn env_u64(name: &str) -> Option<u64> {
    let text = std::env::var(name).ok()?;
    match text.trim().parse() {
        Ok(v) => Some(v),
        Err(e) => panic!("{name}={text}: {e}"),
    }
}

/// A call's limit holds for the CPU time of the calling thread (the FMU computes
/// on it), which does not grow when other processes share the cores; a call
/// blocked without computing fails at this multiple of the limit in wall time.
const WALL_FACTOR: u32 = 5;

/// CPU time consumed by the calling thread.
fn thread_cpu_time() -> Duration {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid pointer to a timespec the call fills.
    if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) } != 0 {
        return Duration::ZERO;
    }
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// The generator of sequence `case` of the campaign `seed`: independent of every
/// other sequence, so one can be replayed alone.
fn case_rng(seed: u64, case: u64) -> TestRng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&case.to_le_bytes());
    TestRng::from_seed(RngAlgorithm::ChaCha, &key)
}

fn fuzz(model_identifier: &str, version: u8, test_name: &str) {
    let (fmu2, fmu3);
    let binary = if version == 3 {
        fmu3 = LoadedFmu3::open(model_identifier).unwrap_or_else(|e| panic!("{e}"));
        Binary::Fmi3(&fmu3)
    } else {
        fmu2 = LoadedFmu::open(&fmu_path(model_identifier)).unwrap_or_else(|e| panic!("{e}"));
        Binary::Fmi2(&fmu2)
    };
    let description = match binary {
        Binary::Fmi2(f) => &f.description,
        Binary::Fmi3(f) => &f.description,
    };
    // FMI 3.0 adds `time`, the first reference after the table's.
    let mut known: Vec<u32> = description
        .model_variables
        .iter()
        .map(|v| v.value_reference)
        .collect();
    if version == 3 {
        known.push(known.len() as u32);
    }
    // Integer values: enumeration items, edges and garbage.
    let integer_values = vec![-1, 0, 1, 2, 3, 4, i32::MAX, i32::MIN];
    let seed = env_u64("FUZZ_SEED").unwrap_or_else(|| RandomState::new().hash_one(test_name));
    let cases = match env_u64("FUZZ_CASE") {
        Some(case) => case..case + 1,
        None => 0..env_u64("FUZZ_CASES").unwrap_or(DEFAULT_CASES),
    };
    // Straight to stderr: the test harness captures `eprintln!` until a failure.
    let _ = writeln!(
        std::io::stderr(),
        "{model_identifier} (FMI {version}): FUZZ_SEED={seed}, sequences {cases:?}"
    );
    let limit = Duration::from_millis(env_u64("FUZZ_CALL_LIMIT_MS").unwrap_or(2000));
    let strategy = proptest::collection::vec(op(known, integer_values), 1..40);
    let count = cases.end - cases.start;
    let campaign = Instant::now();
    let slowest = std::cell::Cell::new(Duration::ZERO);
    for case in cases {
        let config = Config {
            cases: 1,
            failure_persistence: None,
            max_shrink_iters: SHRINK_ITERATIONS,
            // Shrinking a slow sequence repeats its slow calls.
            max_shrink_time: SHRINK_MILLISECONDS,
            ..Config::default()
        };
        let mut runner = TestRunner::new_with_rng(config, case_rng(seed, case));
        let result = runner.run(&strategy, |ops| {
            let mut world = World::new(binary);
            for op in &ops {
                let (started, cpu) = (Instant::now(), thread_cpu_time());
                world.apply(op)?;
                let (wall, took) = (started.elapsed(), thread_cpu_time().saturating_sub(cpu));
                slowest.set(slowest.get().max(took));
                prop_assert!(
                    took <= limit && wall <= WALL_FACTOR * limit,
                    "{op:?} took {:.3} s of CPU time ({:.3} s of wall-clock time), over the \
                     per-call limit of {:.3} s",
                    took.as_secs_f64(),
                    wall.as_secs_f64(),
                    limit.as_secs_f64()
                );
            }
            Ok(())
        });
        if let Err(e) = result {
            panic!(
                "{model_identifier} (FMI {version}): sequence {case} of seed {seed}: {e}\n\
                 replay it: FUZZ_SEED={seed} FUZZ_CASE={case} cargo test --release \
                 -p fmu-conformance --test random_calls {test_name}"
            );
        }
    }
    let took = campaign.elapsed().as_secs_f64();
    eprintln!(
        "{model_identifier} (FMI {version}): {count} random call sequences in {took:.1} s ({:.0} per second, \
         slowest call {:.3} s of CPU time), {} log messages checked",
        count as f64 / took,
        slowest.get().as_secs_f64(),
        fmu_conformance::MESSAGES.load(std::sync::atomic::Ordering::Relaxed)
    );
}

#[test]
fn piezo_beam_survives_random_call_sequences() {
    fuzz("PiezoBeam", 2, "piezo_beam_survives_random_call_sequences");
}

#[test]
fn scheduling_qft_survives_random_call_sequences() {
    fuzz(
        "SchedulingQFT",
        2,
        "scheduling_qft_survives_random_call_sequences",
    );
}

#[test]
fn piezo_beam_fmi3_survives_random_call_sequences() {
    fuzz(
        "PiezoBeam",
        3,
        "piezo_beam_fmi3_survives_random_call_sequences",
    );
}

#[test]
fn scheduling_qft_fmi3_survives_random_call_sequences() {
    fuzz(
        "SchedulingQFT",
        3,
        "scheduling_qft_fmi3_survives_random_call_sequences",
    );
}
