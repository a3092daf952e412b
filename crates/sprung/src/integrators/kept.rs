//! What leapfrog, Verlet, velocity Verlet and Boris keep from one step's force evaluation
//! for the next: one vector per particle (an acceleration; Boris: a velocity change), valid
//! while `fresh`, and written into snapshots as it is.

use super::{System, scratch};
use crate::error::Result;
use crate::real::{Real, Vec3};
use crate::snapshot::{SnapshotReader, SnapshotWriter, load_cached, save_cached};
use crate::state::State;

/// One vector per particle kept between steps.
#[derive(Debug, Default)]
pub(super) struct Kept<R: Real> {
    /// The vectors, one per particle while `fresh`.
    pub(super) values: Vec<Vec3<R>>,
    /// Whether `values` holds what the next step may use.
    pub(super) fresh: bool,
}

impl<R: Real> Kept<R> {
    /// Keeps the accelerations at (t, x, v).
    pub(super) fn compute(&mut self, sys: &mut System<R>, t: f64, x: &[Vec3<R>], v: &[Vec3<R>]) {
        scratch(&mut self.values, x.len());
        sys.acceleration(t, x, v, &mut self.values);
        self.fresh = true;
    }

    /// Keeps the accelerations at the state, unless those kept are fresh.
    pub(super) fn ensure(&mut self, sys: &mut System<R>, state: &State<R>) {
        if !self.fresh {
            self.compute(sys, state.t, &state.x, &state.v);
        }
    }

    /// Writes what is kept into a snapshot (`Integrator::save_state`).
    pub(super) fn save(&self, w: &mut SnapshotWriter) {
        save_cached::<R>(w, &self.values, self.fresh);
    }

    /// Reads what [`save`](Self::save) wrote for `particles` particles; `what` names it in
    /// errors.
    pub(super) fn load(
        &mut self,
        r: &mut SnapshotReader,
        what: &str,
        particles: usize,
    ) -> Result<()> {
        (self.values, self.fresh) = load_cached::<R>(r, what, particles)?;
        Ok(())
    }
}
