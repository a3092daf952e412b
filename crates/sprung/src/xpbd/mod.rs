//! XPBD with small steps: springs solved as compliant distance constraints (Macklin, Müller
//! and Chentanez 2016, "XPBD: position-based simulation of compliant constrained dynamics";
//! Macklin et al. 2019, "Small steps in physics simulation").
//!
//! One step of dt is `substeps` substeps of h = dt/substeps. Each substep
//! 1. predicts x* = x + h·v + h²·a_ext, where a_ext is the acceleration of every force but
//!    the springs ([`System::acceleration_without_springs`]);
//! 2. projects every constraint `iterations` times, one colour at a time: for
//!    C = |x_a − x_b| − ℓ with gradient n = (x_a − x_b)/|x_a − x_b|, α̃ = α/h² and
//!    γ = α·β/h (β the spring's damping k_D),
//!    Δλ = (−C − α̃·λ − γ·n·(Δx_a − Δx_b)) / ((1 + γ)·(w_a + w_b) + α̃),
//!    x_a += w_a·Δλ·n, x_b −= w_b·Δλ·n, λ += Δλ, with λ = 0 at the start of each substep
//!    (Δx: the motion of the substep so far), after, if tethers are on, the long-range
//!    limits along rows, columns and ropes (`limits.rs`) and the tethers to the pins
//!    (`tethers.rs`); with chains on, the structural springs along cloth rows and
//!    columns, ropes and strands are not projected one by one but solved chain by chain,
//!    directly (`chains.rs`), before and after the rest;
//! 3. sets v = (x − x_prev)/h (as v* + (x − x*)/h: exact for a particle nothing moved).
//!
//! The compliance is α = 1/k unless set per spring ([`XpbdSettings::compliance`]), so a scene
//! made for the explicit integrators runs unchanged; α = 0 is inextensible. As h → 0 the
//! solution tends to that of the springs with k = 1/α; unlike an explicit step it is
//! stable for any stiffness, and its stiffness does not depend on the iteration count.
//!
//! Colours (`colour.rs`) make it parallel and deterministic: the constraints of one colour
//! share no particle, so they are projected in parallel, in fixed chunks, each writing only
//! its own particles; colours run one after another. The result is the same bits for any
//! thread count.
//!
//! Energy: the solver dissipates. With tracking on it books, per step,
//! (K + U_c) before − (K + U_c) after + Σ over substeps of Σ_i m_i·a_ext,i·(x_i − x_prev,i)
//! as dissipated, where U_c = Σ ½·C²/α over the compliant constraints: for uniform gravity
//! that is exactly the energy the step lost; other non-spring forces are booked by the world
//! as with every integrator.

mod chains;
mod colour;
mod limits;
mod project;
mod snapshot;
mod substep;
mod tethers;

use crate::error::{Error, Result};
use crate::integrators::{Finite, Integrator, IntegratorKind, SpringConstraints, System, scratch};
use crate::model::{Model, Springs};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
use crate::state::{State, VelocityLayout};
use colour::Coloured;
use limits::Limits;
use project::{Pass, project_all};
use substep::{predict, velocities};
use tethers::Tethers;

/// The settings of the XPBD solver.
#[derive(Clone, Debug, PartialEq)]
pub struct XpbdSettings {
    /// Substeps per step (≥ 1).
    pub substeps: u32,
    /// Projections of every constraint per substep (≥ 1).
    pub iterations: u32,
    /// Long-range constraints: each free particle at most its rest distance from the pins
    /// (every pin, up to four; else the nearest), and particles 2, 4, 8, … apart along a
    /// cloth's rows and columns or a rope at most the rest lengths between them apart.
    pub tethers: bool,
    /// Chains solved directly: the structural springs along each cloth row and column,
    /// rope and hair strand are solved together as one tridiagonal system per chain, before
    /// and after the other constraints of each iteration, instead of one by one. A load
    /// then reaches the pins within one substep, so an inextensible cloth or rope stays at
    /// its length with a few substeps (the long-range limits of `tethers` are not built
    /// with them: the chains hold what they would).
    pub chains: bool,
    /// Compliance α (m/N) of each spring, in spring order; `None` (or an empty list) means
    /// 1/k. 0 makes a spring inextensible.
    pub compliance: Vec<Option<f64>>,
}

impl Default for XpbdSettings {
    fn default() -> Self {
        Self {
            substeps: 1,
            iterations: 1,
            tethers: false,
            chains: false,
            compliance: Vec::new(),
        }
    }
}

impl XpbdSettings {
    /// Checks the settings against a model with `springs` springs.
    pub fn validate(&self, springs: usize) -> Result<()> {
        if self.substeps < 1 {
            return Err(Error::invalid("xpbd substeps", "must be at least 1, got 0"));
        }
        if self.iterations < 1 {
            return Err(Error::invalid(
                "xpbd iterations",
                "must be at least 1, got 0",
            ));
        }
        if !self.compliance.is_empty() && self.compliance.len() != springs {
            return Err(Error::invalid(
                "xpbd compliance",
                format!(
                    "expected one entry per spring ({springs}) or none, got {}",
                    self.compliance.len()
                ),
            ));
        }
        if let Some((s, a)) = self
            .compliance
            .iter()
            .enumerate()
            .find_map(|(s, a)| a.filter(|a| !(a.is_finite() && *a >= 0.0)).map(|a| (s, a)))
        {
            return Err(Error::invalid(
                format!("xpbd compliance of spring {s}"),
                format!("must be finite and >= 0 (m/N), got {a}"),
            ));
        }
        Ok(())
    }
}

/// What the solver built from the model.
#[derive(Debug, Default)]
pub(crate) struct Built<R: Real> {
    constraints: Coloured<R>,
    tethers: Tethers<R>,
    /// The long-range limits along rows, columns and ropes (with the tethers; `None` until
    /// built, and after a snapshot is restored: they follow from the model alone).
    limits: Option<Limits<R>>,
    /// The chains solved directly (with chains on; `None` until built, and after a snapshot
    /// is restored: they follow from the model and the compliances alone).
    chains: Option<chains::Chains<R>>,
    /// The spring ends it was built for (to follow the compliances when springs break).
    a: Vec<u32>,
    b: Vec<u32>,
}

/// The XPBD solver, as an integrator.
#[derive(Debug)]
pub struct Xpbd<R: Real> {
    settings: XpbdSettings,
    built: Option<Built<R>>,
    x_prev: Vec<Vec3<R>>,
    a: Vec<Vec3<R>>,
    tracking: bool,
    dissipated: f64,
}

impl<R: Real> Default for Xpbd<R> {
    fn default() -> Self {
        Self::new(XpbdSettings::default())
    }
}

impl<R: Real> Xpbd<R> {
    /// A solver with these settings (check them with [`XpbdSettings::validate`]).
    #[must_use]
    pub fn new(settings: XpbdSettings) -> Self {
        Self {
            settings,
            built: None,
            x_prev: Vec::new(),
            a: Vec::new(),
            tracking: true,
            dissipated: 0.0,
        }
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &XpbdSettings {
        &self.settings
    }

    /// Number of colours of the distance constraints (0 before the first use).
    #[must_use]
    pub fn colours(&self) -> usize {
        self.built.as_ref().map_or(0, |b| b.constraints.colours())
    }

    /// Number of tethers (0 before the first use or when they are off).
    #[must_use]
    pub fn tether_count(&self) -> usize {
        self.built.as_ref().map_or(0, |b| b.tethers.len())
    }

    /// Number of constraints solved chain by chain (0 before the first use or when chains
    /// are off).
    #[must_use]
    pub fn chain_constraint_count(&self) -> usize {
        self.built
            .as_ref()
            .and_then(|b| b.chains.as_ref())
            .map_or(0, chains::Chains::len)
    }

    /// Number of long-range limits along rows, columns and ropes (0 before the first use
    /// or when tethers are off).
    #[must_use]
    pub fn limit_count(&self) -> usize {
        self.built
            .as_ref()
            .and_then(|b| b.limits.as_ref())
            .map_or(0, Limits::len)
    }

    /// Builds (or rebuilds, when springs were removed or pins changed) what the solver
    /// needs; refreshes the rest lengths when the springs have plastic limits.
    fn prepare(&mut self, model: &Model<R>) {
        let sp = &model.springs;
        let stale = match &self.built {
            None => true,
            // Springs are only ever removed once a world has them (breaking).
            Some(b) => b.a.len() != sp.len(),
        };
        if stale {
            if let Some(old) = &self.built
                && !self.settings.compliance.is_empty()
            {
                self.settings.compliance = follow(&old.a, &old.b, &self.settings.compliance, sp);
            }
            let mut alpha = self.alpha(model);
            let chains = self
                .settings
                .chains
                .then(|| chains::Chains::build(model, &alpha));
            // The springs of the chains are not coloured (infinite compliance: no constraint).
            for &s in chains.iter().flat_map(|c| &c.spring) {
                alpha[s as usize] = f64::INFINITY;
            }
            let n = model.particle_count();
            let constraints = Coloured::build(n, sp, &alpha);
            assert!(
                constraints.ends.iter().flatten().all(|&p| (p as usize) < n),
                "spring ends are particles"
            );
            let tethers = if self.settings.tethers {
                Tethers::build(model)
            } else {
                Tethers::default()
            };
            let limits = self.long_range_limits().then(|| Limits::build(model));
            self.built = Some(Built {
                constraints,
                tethers,
                limits,
                chains,
                a: sp.a.clone(),
                b: sp.b.clone(),
            });
            return;
        }
        if self.settings.chains && self.built.as_ref().is_some_and(|b| b.chains.is_none()) {
            let ch = chains::Chains::build(model, &self.alpha(model));
            self.built.as_mut().expect("built").chains = Some(ch);
        }
        let long_range = self.long_range_limits();
        let built = self.built.as_mut().expect("built above");
        if self.settings.tethers && !built.tethers.pins_match(model) {
            built.tethers = Tethers::build(model);
        }
        if long_range && built.limits.is_none() {
            built.limits = Some(Limits::build(model));
        }
        if !sp.limits.is_empty() {
            built.constraints.refresh_rest_lengths(sp);
            if let Some(l) = &mut built.limits {
                l.refresh(model);
            }
            if let Some(c) = &mut built.chains {
                c.refresh_rest_lengths(model);
            }
        }
    }

    /// The compliance α of each spring: as set, else 1/k.
    fn alpha(&self, model: &Model<R>) -> Vec<f64> {
        let sp = &model.springs;
        (0..sp.len())
            .map(
                |s| match self.settings.compliance.get(s).copied().flatten() {
                    Some(a) => a,
                    None => 1.0 / sp.stiffness[s].as_f64(),
                },
            )
            .collect()
    }

    /// Whether the long-range limits along rows, columns and ropes are built: with tethers,
    /// unless chains hold the rows and columns.
    fn long_range_limits(&self) -> bool {
        self.settings.tethers && !self.settings.chains
    }
}

/// ½·Σ C²/α over every compliant constraint, joules.
fn potential<R: Real>(b: &Built<R>, x: &[Vec3<R>]) -> f64 {
    constraint_potential(&b.constraints, x) + b.chains.as_ref().map_or(0.0, |c| c.potential(x))
}

/// The compliances of the springs that remain, in order, when some of those with ends
/// (`a`, `b`) were removed (removal keeps the order of the rest).
fn follow<R: Real>(
    a: &[u32],
    b: &[u32],
    compliance: &[Option<f64>],
    now: &Springs<R>,
) -> Vec<Option<f64>> {
    let mut j = 0;
    (0..now.len())
        .map(|s| {
            while j < a.len() && (a[j], b[j]) != (now.a[s], now.b[s]) {
                j += 1;
            }
            let c = compliance.get(j).copied().flatten();
            j += 1;
            c
        })
        .collect()
}

/// The springs joining particles `p` and `q`.
fn springs_between<R: Real>(model: &Model<R>, p: u32, q: u32) -> impl Iterator<Item = usize> + '_ {
    let inc = model.incidence();
    let sp = &model.springs;
    let p = p as usize;
    inc.entries[inc.offsets[p] as usize..inc.offsets[p + 1] as usize]
        .iter()
        .filter_map(move |&e| {
            let s = (e >> 1) as usize;
            let other = if e & 1 == 1 { sp.a[s] } else { sp.b[s] };
            (other == q).then_some(s)
        })
}

/// ½·Σ C²/α over the constraints with α > 0, joules.
fn constraint_potential<R: Real>(c: &Coloured<R>, x: &[Vec3<R>]) -> f64 {
    parallel::sum(c.len(), |i| {
        let (k, alpha) = c.listed[i];
        let alpha = alpha.as_f64();
        if alpha == 0.0 {
            return 0.0;
        }
        let [a, b] = c.ends[k as usize];
        let d = x[a as usize] - x[b as usize];
        let cval = d.length().as_f64() - c.rest[k as usize].as_f64();
        0.5 * cval * cval / alpha
    })
}

/// ½·Σ m|v|² over moving particles.
fn kinetic<R: Real>(model: &Model<R>, v: &[Vec3<R>]) -> f64 {
    parallel::sum(v.len(), |i| {
        if model.inv_mass[i] == R::zero() {
            0.0
        } else {
            0.5 * model.mass[i].as_f64() * v[i].length_squared().as_f64()
        }
    })
}

impl<R: Real> Integrator<R> for Xpbd<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::Xpbd
    }

    fn save_state(&self, w: &mut crate::snapshot::SnapshotWriter) {
        snapshot::save(self, w);
    }

    fn load_state(&mut self, r: &mut crate::snapshot::SnapshotReader, n: usize) -> Result<()> {
        snapshot::load(self, r, n)
    }

    fn start(&mut self, sys: &mut System<R>, state: &mut State<R>, _dt: R) {
        state.layout = VelocityLayout::WholeStep;
        state.x_prev.clear();
        self.prepare(sys.model);
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        self.prepare(sys.model);
        let n = state.len();
        scratch(&mut self.a, n);
        scratch(&mut self.x_prev, n);
        let subs = self.settings.substeps;
        let h = dt / R::lit(f64::from(subs));
        let inv_h = R::one() / h;
        let par = n >= parallel::threshold();
        let model = sys.model;
        let built = self.built.as_mut().expect("prepared");
        let before = if self.tracking {
            kinetic(model, &state.v) + potential(built, &state.x)
        } else {
            0.0
        };
        let mut work = 0.0;
        for s in 0..subs {
            let t = state.t + f64::from(s) * h.as_f64();
            sys.acceleration_without_springs(t, &state.x, &state.v, &mut self.a);
            let a = &self.a;
            predict(&mut state.x, &mut state.v, &mut self.x_prev, a, h, par);
            let iters = self.settings.iterations;
            for it in 0..iters {
                let pass = Pass {
                    w: &model.inv_mass,
                    x_prev: crate::integrators::flat::<R>(&self.x_prev),
                    inv_h,
                    inv_h2: inv_h * inv_h,
                    first: it == 0,
                    store: it + 1 < iters,
                };
                if let Some(ch) = &mut built.chains {
                    let s = chains::Solve {
                        w: &model.inv_mass,
                        inv_h2: inv_h * inv_h,
                        first: it == 0,
                    };
                    chains::solve_all(ch, &mut state.x, s, par);
                }
                project_all(built, &mut state.x, pass, par);
                if let Some(ch) = &mut built.chains {
                    let s = chains::Solve {
                        w: &model.inv_mass,
                        inv_h2: inv_h * inv_h,
                        first: false,
                    };
                    chains::solve_all(ch, &mut state.x, s, par);
                }
            }
            velocities(&mut state.v, &state.x, &self.x_prev, h, inv_h, par);
            let (x, xp) = (&state.x, &self.x_prev);
            if self.tracking {
                let m = &model.mass;
                work += parallel::sum(n, |i| (a[i] * m[i]).dot(x[i] - xp[i]).as_f64());
            }
        }
        if self.tracking {
            let after = kinetic(model, &state.v) + potential(built, &state.x);
            self.dissipated += before - after + work;
        }
        if damping != R::one() {
            parallel::for_each(&mut state.v, |_, v| *v *= damping);
        }
        Finite::Unchecked
    }

    fn constraints(&self) -> Option<&dyn SpringConstraints<R>> {
        Some(self)
    }

    fn constraints_mut(&mut self) -> Option<&mut dyn SpringConstraints<R>> {
        Some(self)
    }
}

impl<R: Real> SpringConstraints<R> for Xpbd<R> {
    fn potential(&self, x: &[Vec3<R>]) -> f64 {
        self.built.as_ref().map_or(0.0, |b| potential(b, x))
    }

    fn take_dissipated(&mut self) -> f64 {
        std::mem::take(&mut self.dissipated)
    }

    fn set_energy_tracking(&mut self, on: bool) {
        self.tracking = on;
        self.dissipated = 0.0;
    }

    fn chain_constraints(&self) -> usize {
        self.chain_constraint_count()
    }
}
