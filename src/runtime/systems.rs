//! An effect of several particle systems in one [`Simulation`]: the first
//! system is the simulation itself, the others ride in it
//! (`Simulation::others`) and are stepped after it in every step, in file
//! order, sharing its `Events` buffer. The rule: whatever an app does to
//! the simulation (step, parameters, the camera) it does to every system;
//! what names a node (emitters, colliders) goes to the system that has it.

use super::simulation::Simulation;

impl Simulation {
    /// Every system of the effect: this one, then the others, in file
    /// order (one for an effect in the one-system form).
    pub fn systems(&self) -> impl Iterator<Item = &Simulation> {
        std::iter::once(self).chain(&self.others)
    }

    /// The system called `name` (`None`: the one-system form's only
    /// system).
    pub fn system(&self, name: Option<&str>) -> Option<&Simulation> {
        self.systems()
            .find(|s| s.compiled().ir.system.as_deref() == name)
    }

    /// The system called `name`, mutably: to read its particles or stats
    /// (stepping it alone would put it out of step with the others: step
    /// the effect's simulation instead).
    pub fn system_mut(&mut self, name: Option<&str>) -> Option<&mut Simulation> {
        if self.compiled().ir.system.as_deref() == name {
            return Some(self);
        }
        self.others
            .iter_mut()
            .find(|s| s.compiled().ir.system.as_deref() == name)
    }

    /// Runs `f` on every system in turn, this one first (the blocking
    /// forms' waits).
    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn each_mut<E>(
        &mut self,
        mut f: impl FnMut(&mut Simulation) -> Result<(), E>,
    ) -> Result<(), E> {
        f(self)?;
        self.others.iter_mut().try_for_each(f)
    }
}
