//! The paper's hybrid loop in the core: the energy model's gradient of every particle, computed
//! in Rust ([`crate::ebm`]), drives [`SteinIcp::step_hybrid`] (or [`SteinIcp::step`] for the
//! energy alone) with no round trip to Python per iteration.

use crate::ebm::{Ebm, ObjectFeatures};
use crate::error::{CoreError, Result};
use crate::planner::SteinIcp;
use crate::pose::State;

/// How the energy enters the Stein update.
#[derive(Clone, Copy, Debug)]
pub struct EnergyTerm {
    /// The model's preshape index the particles are scored with.
    pub preshape: usize,
    /// Scale of `∇E` (an inverse temperature).
    pub weight: f64,
    /// Power `p` of the fade `(1 − k/K)^p` over iterations `k` of `K`; 0 keeps it constant.
    pub decay: f64,
    /// With the matching gradient (the hybrid, dynamic weight) or without (the energy alone).
    pub with_matching: bool,
}

impl EnergyTerm {
    fn validate(&self, ebm: &Ebm) -> Result<()> {
        if self.preshape >= ebm.widths().len() {
            return Err(CoreError::invalid(format!(
                "preshape {} out of range 0..{}",
                self.preshape,
                ebm.widths().len()
            )));
        }
        for (name, v) in [("energy_weight", self.weight), ("energy_decay", self.decay)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CoreError::invalid(format!(
                    "{name} must be finite and >= 0, got {v}"
                )));
            }
        }
        Ok(())
    }
}

impl SteinIcp {
    /// Runs up to `steps` more iterations (never past the planned count) with the energy of
    /// `ebm` on the object `obj`: each iteration scales `∇E` of every particle by
    /// `weight · (1 − k/K)^decay` and takes one hybrid step (or one plain step with `−∇E` as
    /// the extra score). Returns the iterations run and the seconds spent on the energy.
    pub fn run_with_energy(
        &mut self,
        ebm: &Ebm,
        obj: &ObjectFeatures,
        term: EnergyTerm,
        steps: usize,
    ) -> Result<(usize, f64)> {
        term.validate(ebm)?;
        let mut energy_s = 0.0;
        let total = self.planned_iterations();
        let mut done = 0;
        while done < steps && self.iteration() < total {
            let states: Vec<State> = self.states().to_vec();
            let preshapes = vec![term.preshape; states.len()];
            let started = std::time::Instant::now();
            let (_, grad) = ebm.energy(obj, &states, &preshapes, true)?;
            energy_s += started.elapsed().as_secs_f64();
            let fade = if term.decay != 0.0 {
                (1.0 - self.iteration() as f64 / total as f64).powf(term.decay)
            } else {
                1.0
            };
            let scale = term.weight * fade;
            if term.with_matching {
                let scaled: Vec<State> = grad.iter().map(|g| g.map(|v| scale * v)).collect();
                self.step_hybrid(&scaled)?;
            } else {
                let score: Vec<State> = grad.iter().map(|g| g.map(|v| -(scale * v))).collect();
                self.step(Some(&score))?;
            }
            done += 1;
        }
        Ok((done, energy_s))
    }
}
