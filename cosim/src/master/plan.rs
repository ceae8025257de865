//! The connection plan: which values each instance sets and reads every step, and
//! where they live in the system's value buffers. Resolved once, so a step makes
//! no allocation and no name lookup.

use std::ops::Range;

use super::SystemSpec;
use crate::error::Result;
use crate::fmi::{VarInfo, WireType};

/// A variable read every step: its type and slot in the value buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Probe {
    /// The C type of the variable.
    pub wire: WireType,
    pub(super) slot: usize,
}

/// Inputs of one type an instance takes from the system's value buffer every
/// step: slot `slots[k]` goes to `vrs[k]`.
pub(super) struct Inputs<T> {
    pub(super) vrs: Vec<u32>,
    slots: Vec<usize>,
    /// `slots` as one increasing run, when it is one: the values are then
    /// passed straight from the buffer, with no copy.
    run: Option<Range<usize>>,
    /// The gathered values otherwise.
    scratch: Vec<T>,
}

impl<T: Copy + Default> Inputs<T> {
    fn push(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.slots.push(slot);
        self.scratch.push(T::default());
        let first = self.slots[0];
        let consecutive = self.slots.iter().enumerate().all(|(k, &s)| s == first + k);
        self.run = consecutive.then(|| first..first + self.slots.len());
    }

    /// The value references and their values from `buffer`.
    #[inline(always)]
    pub(super) fn take<'a>(&'a mut self, buffer: &'a [T]) -> (&'a [u32], &'a [T]) {
        match &self.run {
            Some(run) => (&self.vrs, &buffer[run.clone()]),
            None => {
                for (dst, &src) in self.scratch.iter_mut().zip(&self.slots) {
                    *dst = buffer[src];
                }
                (&self.vrs, &self.scratch)
            }
        }
    }
}

impl<T> Default for Inputs<T> {
    fn default() -> Self {
        Inputs {
            vrs: Vec::new(),
            slots: Vec::new(),
            run: None,
            scratch: Vec::new(),
        }
    }
}

/// Outputs of one type an instance writes into the slots `slots` of the
/// system's value buffer every step, in `vrs` order.
#[derive(Default)]
pub(super) struct Outputs {
    pub(super) vrs: Vec<u32>,
    pub(super) slots: Range<usize>,
}

/// What one instance exchanges every step.
#[derive(Default)]
pub(super) struct Plan {
    pub(super) real_in: Inputs<f64>,
    pub(super) int_in: Inputs<i32>,
    pub(super) bool_in: Inputs<i32>,
    pub(super) real_out: Outputs,
    pub(super) int_out: Outputs,
    pub(super) bool_out: Outputs,
    /// Any Integer or Boolean exchange at all (one test skips the four lists).
    pub(super) discrete: bool,
}

/// What a system exchanges, resolved from its spec before any instance exists.
pub(super) struct Layout {
    /// One plan per instance, in stepping order.
    pub plans: Vec<Plan>,
    /// Sizes of the Real, Integer and Boolean value buffers.
    pub reals: usize,
    pub ints: usize,
    pub bools: usize,
    /// `(qualified name, probe)` for every variable read each step.
    pub probes: Vec<(String, Probe)>,
}

impl Layout {
    /// The plans of `spec`: every output read each step (connected outputs and
    /// probes, de-duplicated) gets a slot, and every connected input the slot of
    /// its output.
    pub(super) fn of(spec: &SystemSpec) -> Result<Layout> {
        let n = spec.instances.len();
        let mut plans: Vec<Plan> = (0..n).map(|_| Plan::default()).collect();

        let mut outs: Vec<Vec<(WireType, u32, String)>> = vec![Vec::new(); n];
        let mut add_out = |index: usize, var: &VarInfo, qualified: &str| {
            let key = (var.base.wire(), var.vr);
            if !outs[index].iter().any(|(w, vr, _)| (*w, *vr) == key) {
                outs[index].push((key.0, key.1, qualified.to_owned()));
            }
        };
        let mut resolved_connections = Vec::with_capacity(spec.connections.len());
        for (from, to) in &spec.connections {
            let what = format!("connection {from} -> {to}");
            let (fi, fv) = spec.resolve(from, &what)?;
            let (ti, tv) = spec.resolve(to, &what)?;
            add_out(fi, &fv, from);
            resolved_connections.push((fi, fv, ti, tv));
        }
        for probe in &spec.probes {
            let (i, v) = spec.resolve(probe, "recorded variable")?;
            add_out(i, &v, probe);
        }

        let (mut nr, mut ni, mut nb) = (0usize, 0usize, 0usize);
        let mut slot_of: Vec<(usize, WireType, u32, usize)> = Vec::new();
        let mut probes = Vec::new();
        for (index, list) in outs.iter().enumerate() {
            let plan = &mut plans[index];
            let (r0, i0, b0) = (nr, ni, nb);
            for (wire, vr, qualified) in list {
                let slot = match wire {
                    WireType::Real => {
                        plan.real_out.vrs.push(*vr);
                        nr += 1;
                        nr - 1
                    }
                    WireType::Integer => {
                        plan.int_out.vrs.push(*vr);
                        ni += 1;
                        ni - 1
                    }
                    WireType::Boolean | WireType::String => {
                        plan.bool_out.vrs.push(*vr);
                        nb += 1;
                        nb - 1
                    }
                };
                slot_of.push((index, *wire, *vr, slot));
                probes.push((qualified.clone(), Probe { wire: *wire, slot }));
            }
            plan.real_out.slots = r0..nr;
            plan.int_out.slots = i0..ni;
            plan.bool_out.slots = b0..nb;
        }
        let find_slot = |index: usize, wire: WireType, vr: u32| {
            slot_of
                .iter()
                .find(|(i, w, v, _)| *i == index && *w == wire && *v == vr)
                .map(|s| s.3)
                .unwrap_or(0)
        };
        for (fi, fv, ti, tv) in &resolved_connections {
            let src = find_slot(*fi, fv.base.wire(), fv.vr);
            let plan = &mut plans[*ti];
            match fv.base.wire() {
                WireType::Real => plan.real_in.push(tv.vr, src),
                WireType::Integer => plan.int_in.push(tv.vr, src),
                WireType::Boolean | WireType::String => plan.bool_in.push(tv.vr, src),
            }
        }
        for plan in &mut plans {
            plan.discrete = !(plan.int_in.vrs.is_empty()
                && plan.bool_in.vrs.is_empty()
                && plan.int_out.vrs.is_empty()
                && plan.bool_out.vrs.is_empty());
        }

        Ok(Layout {
            plans,
            reals: nr,
            ints: ni,
            bools: nb,
            probes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(slots: &[usize]) -> Inputs<f64> {
        let mut inputs = Inputs::default();
        for (k, &slot) in slots.iter().enumerate() {
            inputs.push(10 + k as u32, slot);
        }
        inputs
    }

    #[test]
    fn inputs_pass_a_run_of_slots_straight_and_gather_the_others() {
        let buffer = [0.5, 1.5, 2.5, 3.5, 4.5, 5.5];
        for (slots, run) in [
            (&[3][..], Some(3..4)),
            (&[3, 4, 5][..], Some(3..6)),
            (&[3, 5][..], None),
            (&[4, 3][..], None),
            (&[2, 2][..], None),
        ] {
            let mut inputs = inputs(slots);
            assert_eq!(inputs.run, run, "{slots:?}");
            let (vrs, values) = inputs.take(&buffer);
            let expected: Vec<f64> = slots.iter().map(|&s| buffer[s]).collect();
            assert_eq!(values, &expected[..], "{slots:?}");
            assert_eq!(vrs, &(10..10 + slots.len() as u32).collect::<Vec<_>>()[..]);
        }
    }
}
