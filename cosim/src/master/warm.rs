//! Systems kept between runs, returned to their state after initialization.

use super::system::{new_instance, System};
use super::SystemSpec;
use crate::error::{Error, Result};
use crate::fmi::{FmuState, Instance};

/// A system kept between runs of similar specs: an instance whose spec (FMU and
/// start values) is unchanged since the last run is returned to its state right
/// after initialization (`fmi2SetFMUstate`) instead of being created and
/// initialized again; the others are created anew. The system structure
/// (instances, connections, probes, ordering) must be the same, else everything
/// is rebuilt. Restoring a snapshot must give the same run as a fresh
/// initialization; FMUs without `canGetAndSetFMUstate` are always re-created.
#[derive(Default)]
pub struct WarmSystem {
    current: Option<Warm>,
}

struct Warm {
    spec: SystemSpec,
    times: (f64, Option<f64>, Option<f64>),
    system: System,
    /// Snapshot of each instance right after initialization.
    states: Vec<Option<FmuState>>,
}

impl Drop for Warm {
    fn drop(&mut self) {
        for (instance, state) in self.system.instances.iter_mut().zip(self.states.iter_mut()) {
            if let Some(s) = state.take() {
                // A failure to free only leaks the snapshot.
                let _ = instance.free_fmu_state(s);
            }
        }
    }
}

fn same_shape(a: &SystemSpec, b: &SystemSpec) -> bool {
    a.connections == b.connections
        && a.probes == b.probes
        && a.ordering == b.ordering
        && a.options.debug_logging == b.options.debug_logging
        && a.instances.len() == b.instances.len()
        && a.instances
            .iter()
            .zip(&b.instances)
            .all(|(x, y)| x.name == y.name && x.fmu == y.fmu)
}

fn snapshot(instance: &mut Instance) -> Option<FmuState> {
    if instance.can_get_and_set_state() {
        instance.get_fmu_state().ok()
    } else {
        None
    }
}

impl WarmSystem {
    /// A warm system that holds nothing yet.
    pub fn new() -> WarmSystem {
        WarmSystem::default()
    }

    /// Forgets the kept system (after a failed run, whose instances may be in
    /// an error state).
    pub fn discard(&mut self) {
        self.current = None;
    }

    /// Runs `run` on this warm system and discards what it kept if the run
    /// fails, so the next run starts from fresh instances.
    pub fn run_or_discard<T>(
        &mut self,
        run: impl FnOnce(&mut WarmSystem) -> Result<T>,
    ) -> Result<T> {
        let result = run(self);
        if result.is_err() {
            self.discard();
        }
        result
    }

    /// A system for `spec`, initialized at `start` with its outputs read.
    pub fn prepare(
        &mut self,
        spec: &SystemSpec,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<&mut System> {
        let times = (start, stop, tolerance);
        let reusable = self
            .current
            .as_ref()
            .is_some_and(|w| w.times == times && same_shape(&w.spec, spec));
        if !reusable {
            self.current = None;
            let mut system = System::instantiate(spec, start, stop, tolerance)?;
            system.initialize()?;
            let states = system.instances.iter_mut().map(snapshot).collect();
            self.current = Some(Warm {
                spec: spec.clone(),
                times,
                system,
                states,
            });
        } else if let Some(warm) = self.current.as_mut() {
            let result = warm.refit(spec, start, stop, tolerance);
            if let Err(e) = result {
                self.current = None;
                return Err(e);
            }
        }
        match self.current.as_mut() {
            Some(warm) => Ok(&mut warm.system),
            None => Err(Error::config(&spec.context, "no system could be prepared")),
        }
    }
}

impl Warm {
    fn refit(
        &mut self,
        spec: &SystemSpec,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<()> {
        for i in 0..spec.instances.len() {
            let unchanged = spec.instances[i] == self.spec.instances[i];
            if unchanged {
                if let Some(state) = &self.states[i] {
                    self.system.instances[i].set_fmu_state(state)?;
                    continue;
                }
            }
            if let Some(old) = self.states[i].take() {
                let _ = self.system.instances[i].free_fmu_state(old);
            }
            let mut fresh = new_instance(spec, &spec.instances[i], start, stop, tolerance)?;
            fresh.enter_initialization_mode()?;
            fresh.exit_initialization_mode()?;
            self.states[i] = snapshot(&mut fresh);
            self.system.instances[i] = fresh;
            self.spec.instances[i] = spec.instances[i].clone();
        }
        self.spec.context = spec.context.clone();
        self.system.context = spec.context.clone();
        self.system.refresh_outputs()
    }
}
