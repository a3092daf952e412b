//! A world in either precision, for front ends that pick it at run time (a scene file's
//! `precision`, Python's `dtype`, the viewer's switch).

use super::{StepSettings, World};
use crate::builder::ModelBuilder;
use crate::energy::EnergyReport;
use crate::error::Result;
use crate::fixed_step::{FixedStepLoop, FrameSteps};
use crate::integrators::IntegratorKind;
use crate::real::Precision;
use crate::snapshot::Snapshot;
use crate::with_world;

/// A [`World`] in the precision chosen at run time. [`with_world!`](crate::with_world) runs
/// the same code on either.
pub enum AnyWorld {
    /// Single precision.
    F32(World<f32>),
    /// Double precision.
    F64(World<f64>),
}

// The operations below are written here, not generic, for their callers' convenience and
// for compile time: they compile the world's step, energy, snapshot and construction for
// both precisions in this crate, and crates built at opt-level 1 or below (the dev and test
// profiles) reuse those copies instead of compiling their own (rustc shares generic code
// between crates at those levels).
impl AnyWorld {
    /// A world of `model` and `state` (built in `precision` by the builder) with `integrator`
    /// and `settings`, as [`World::with_settings`].
    pub fn build(
        builder: ModelBuilder,
        precision: Precision,
        integrator: IntegratorKind,
        settings: StepSettings,
    ) -> Result<Self> {
        Ok(match precision {
            Precision::F32 => {
                let (model, state) = builder.finalize::<f32>()?;
                AnyWorld::F32(World::with_settings(model, state, integrator, settings)?)
            }
            Precision::F64 => {
                let (model, state) = builder.finalize::<f64>()?;
                AnyWorld::F64(World::with_settings(model, state, integrator, settings)?)
            }
        })
    }

    /// The precision it runs in.
    #[must_use]
    pub fn precision(&self) -> Precision {
        match self {
            AnyWorld::F32(_) => Precision::F32,
            AnyWorld::F64(_) => Precision::F64,
        }
    }

    /// One step ([`World::step`]).
    pub fn step(&mut self) -> Result<()> {
        with_world!(self, w => w.step())
    }

    /// `n` steps ([`World::step_n`]).
    pub fn step_n(&mut self, n: u64) -> Result<()> {
        with_world!(self, w => w.step_n(n))
    }

    /// The steps a frame of `frame_time` seconds takes on `lp` ([`World::advance_frame`]).
    pub fn advance_frame(&mut self, lp: &mut FixedStepLoop, frame_time: f64) -> Result<FrameSteps> {
        with_world!(self, w => w.advance_frame(lp, frame_time))
    }

    /// The energy report ([`World::energy`]).
    pub fn energy(&mut self) -> EnergyReport {
        with_world!(self, w => w.energy())
    }

    /// The whole state as bytes ([`World::snapshot`]).
    #[must_use]
    pub fn snapshot(&self) -> Snapshot {
        with_world!(self, w => w.snapshot())
    }

    /// Goes back to a snapshot ([`World::restore`]).
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<()> {
        with_world!(self, w => w.restore(snapshot))
    }

    /// Simulated time, seconds.
    #[must_use]
    pub fn time(&self) -> f64 {
        with_world!(self, w => w.time())
    }

    /// Steps taken.
    #[must_use]
    pub fn steps(&self) -> u64 {
        with_world!(self, w => w.steps())
    }

    /// Changes the integrator ([`World::set_integrator`]).
    pub fn set_integrator(&mut self, kind: IntegratorKind) {
        with_world!(self, w => w.set_integrator(kind));
    }

    /// Changes the step ([`World::set_dt`]).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        with_world!(self, w => w.set_dt(dt))
    }
}

impl From<World<f32>> for AnyWorld {
    fn from(w: World<f32>) -> Self {
        AnyWorld::F32(w)
    }
}

impl From<World<f64>> for AnyWorld {
    fn from(w: World<f64>) -> Self {
        AnyWorld::F64(w)
    }
}

/// Runs `$body` with `$w` bound to the `World<R>` inside an [`AnyWorld`] (by value, `&` or
/// `&mut`, as the expression gives it), in either precision.
///
/// ```
/// use sprung::{AnyWorld, ModelBuilder, Particle, World, IntegratorKind, with_world};
/// let mut b = ModelBuilder::new();
/// b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0));
/// let (model, state) = b.finalize::<f32>().unwrap();
/// let mut any = AnyWorld::from(World::new(model, state, IntegratorKind::Leapfrog, 1e-3).unwrap());
/// with_world!(&mut any, w => w.step_n(10)).unwrap();
/// any.step().unwrap();
/// assert_eq!(with_world!(&any, w => w.steps()), 11);
/// ```
#[macro_export]
macro_rules! with_world {
    ($world:expr, $w:ident => $body:expr) => {
        match $world {
            $crate::AnyWorld::F32($w) => $body,
            $crate::AnyWorld::F64($w) => $body,
        }
    };
}
