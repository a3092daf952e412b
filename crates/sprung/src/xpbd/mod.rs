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
//!    (Δx: the motion of the substep so far); then the tethers (`tethers.rs`), if on;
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

mod colour;
mod snapshot;
mod tethers;

use crate::error::{Error, Result};
use crate::integrators::{Finite, Integrator, IntegratorKind, SpringConstraints, System, scratch};
use crate::model::{Model, Springs};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
use crate::state::{State, VelocityLayout};
use colour::Coloured;
use tethers::Tethers;

/// Constraints per parallel task: a colour is cut into chunks of this many, whatever the
/// thread count.
const TASK: usize = 2048;

/// The settings of the XPBD solver.
#[derive(Clone, Debug, PartialEq)]
pub struct XpbdSettings {
    /// Substeps per step (≥ 1).
    pub substeps: u32,
    /// Projections of every constraint per substep (≥ 1).
    pub iterations: u32,
    /// Long-range attachments: each free particle at most its rest distance along the
    /// springs from its nearest pin.
    pub tethers: bool,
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
struct Built<R: Real> {
    constraints: Coloured<R>,
    tethers: Tethers<R>,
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
            let alpha: Vec<f64> = (0..sp.len())
                .map(
                    |s| match self.settings.compliance.get(s).copied().flatten() {
                        Some(a) => a,
                        None => 1.0 / sp.stiffness[s].as_f64(),
                    },
                )
                .collect();
            let n = model.particle_count();
            let constraints = Coloured::build(n, sp, &alpha);
            assert!(
                constraints
                    .a
                    .iter()
                    .chain(&constraints.b)
                    .all(|&p| (p as usize) < n),
                "spring ends are particles"
            );
            let tethers = if self.settings.tethers {
                Tethers::build(model)
            } else {
                Tethers::default()
            };
            self.built = Some(Built {
                constraints,
                tethers,
                a: sp.a.clone(),
                b: sp.b.clone(),
            });
            return;
        }
        let built = self.built.as_mut().expect("built above");
        if self.settings.tethers && !built.tethers.pins_match(model) {
            built.tethers = Tethers::build(model);
        }
        if !sp.limits.is_empty() {
            built.constraints.refresh_rest_lengths(sp);
        }
    }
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

/// A shared view of the flat position array that tasks write at disjoint particles.
#[derive(Clone, Copy)]
struct Shared<R>(*mut R);
// SAFETY: the tasks sharing it write disjoint particles (a colour has each particle at most
// once; a tether's free particle has one tether), and read only particles no task writes.
unsafe impl<R> Sync for Shared<R> {}
// SAFETY: as above.
unsafe impl<R> Send for Shared<R> {}

impl<R> Shared<R> {
    /// The pointer (a method, so that closures capture the whole `Shared`).
    fn get(self) -> *mut R {
        self.0
    }
}

/// What one projection pass needs.
#[derive(Clone, Copy)]
struct Pass<'a, R: Real> {
    w: &'a [R],
    x_prev: &'a [R],
    inv_h: R,
    inv_h2: R,
    /// Whether λ starts at 0 (the first iteration of a substep).
    first: bool,
    /// Whether to keep λ (more iterations follow).
    store: bool,
}

/// Projects constraints `range` of `c` once.
///
/// # Safety
/// `x` points to the flat positions of `pass.w.len()` particles, every end of `c` is below
/// that, and no other task writes the particles of `range` while this runs.
#[inline(always)]
unsafe fn project_range<R: Real>(
    c: &Coloured<R>,
    range: std::ops::Range<usize>,
    x: Shared<R>,
    lambda: *mut R,
    pass: Pass<R>,
) {
    let x = x.get();
    let zero = R::zero();
    let one = R::one();
    for k in range {
        let (ia, ib) = (c.a[k] as usize, c.b[k] as usize);
        let (wa, wb) = (pass.w[ia], pass.w[ib]);
        let wsum = wa + wb;
        if wsum == zero {
            continue;
        }
        // SAFETY: the caller's contract: indices in bounds, particles owned by this task.
        unsafe {
            let pa = x.add(3 * ia);
            let pb = x.add(3 * ib);
            let d = [*pa - *pb, *pa.add(1) - *pb.add(1), *pa.add(2) - *pb.add(2)];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if len2 == zero {
                continue;
            }
            let len = len2.sqrt();
            let cval = len - c.rest[k];
            let at = c.alpha[k] * pass.inv_h2;
            let lam = if pass.first { zero } else { *lambda.add(k) };
            let dl = if c.damped && c.beta[k] > zero && c.alpha[k] > zero {
                let gamma = c.alpha[k] * c.beta[k] * pass.inv_h;
                let (qa, qb) = (
                    &pass.x_prev[3 * ia..3 * ia + 3],
                    &pass.x_prev[3 * ib..3 * ib + 3],
                );
                let rel = (d[0] - (qa[0] - qb[0])) * d[0]
                    + (d[1] - (qa[1] - qb[1])) * d[1]
                    + (d[2] - (qa[2] - qb[2])) * d[2];
                (-cval - at * lam - gamma * rel / len) / ((one + gamma) * wsum + at)
            } else {
                (-cval - at * lam) / (wsum + at)
            };
            if pass.store {
                *lambda.add(k) = lam + dl;
            }
            let s = dl / len;
            let (sa, sb) = (wa * s, wb * s);
            *pa += sa * d[0];
            *pa.add(1) += sa * d[1];
            *pa.add(2) += sa * d[2];
            *pb -= sb * d[0];
            *pb.add(1) -= sb * d[1];
            *pb.add(2) -= sb * d[2];
        }
    }
}

/// Runs `f(start, end)` over `0..len` cut into chunks of [`TASK`], in parallel when `par`.
fn for_chunks(par: bool, len: usize, f: impl Fn(usize, usize) + Sync + Send) {
    use rayon::prelude::*;
    let chunks = len.div_ceil(TASK);
    let run = |c: usize| f(c * TASK, ((c + 1) * TASK).min(len));
    if par && chunks > 1 {
        (0..chunks).into_par_iter().for_each(run);
    } else {
        (0..chunks).for_each(run);
    }
}

/// Projects every constraint once, colour by colour, then the tethers.
fn project_all<R: Real>(built: &mut Built<R>, x: &mut [Vec3<R>], pass: Pass<R>, par: bool) {
    // The ends were checked against the particle count when built.
    assert_eq!(x.len(), pass.w.len(), "one inverse mass per particle");
    let c = &mut built.constraints;
    let xs = Shared(crate::integrators::flat_mut::<R>(x).as_mut_ptr());
    let lam = Shared(c.lambda.as_mut_ptr());
    let c = &*c;
    for col in 0..c.colours() {
        let (lo, hi) = (c.offsets[col], c.offsets[col + 1]);
        for_chunks(par, hi - lo, |s, e| {
            // SAFETY: ends checked above; one colour has each particle at most once, and
            // the chunks of a colour are disjoint ranges of λ.
            unsafe { project_range(c, lo + s..lo + e, xs, lam.get(), pass) }
        });
    }
    let t = &built.tethers;
    if t.len() > 0 {
        for_chunks(par, t.len(), |s, e| {
            let x = xs.get();
            for k in s..e {
                let (i, p) = (t.particle[k] as usize, t.pin[k] as usize);
                // SAFETY: tether particles are distinct and free, pins are never written.
                unsafe {
                    let pi = x.add(3 * i);
                    let pp = x.add(3 * p);
                    let d = [*pi - *pp, *pi.add(1) - *pp.add(1), *pi.add(2) - *pp.add(2)];
                    let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    let l = t.length[k];
                    if len2 > l * l {
                        let len = len2.sqrt();
                        let f = (len - l) / len;
                        *pi -= f * d[0];
                        *pi.add(1) -= f * d[1];
                        *pi.add(2) -= f * d[2];
                    }
                }
            }
        });
    }
}

/// ½·Σ C²/α over the constraints with α > 0, joules.
fn constraint_potential<R: Real>(c: &Coloured<R>, x: &[Vec3<R>]) -> f64 {
    parallel::sum(c.len(), |k| {
        let alpha = c.alpha[k].as_f64();
        if alpha == 0.0 {
            return 0.0;
        }
        let d = x[c.a[k] as usize] - x[c.b[k] as usize];
        let cval = d.length().as_f64() - c.rest[k].as_f64();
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
            kinetic(model, &state.v) + constraint_potential(&built.constraints, &state.x)
        } else {
            0.0
        };
        let mut work = 0.0;
        for s in 0..subs {
            let t = state.t + f64::from(s) * h.as_f64();
            sys.acceleration_without_springs(t, &state.x, &state.v, &mut self.a);
            let a = &self.a;
            parallel::for_each3(
                &mut state.x,
                &mut state.v,
                &mut self.x_prev,
                |i, x, v, xp| {
                    *xp = *x;
                    *v += a[i] * h;
                    *x += *v * h;
                },
            );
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
                project_all(built, &mut state.x, pass, par);
            }
            // v = (x − x_prev)/h, written as the predicted velocity plus what the projection
            // moved (x − x*, x* recomputed bit for bit as above), so that a particle no
            // constraint moved keeps its velocity exactly.
            let (x, xp) = (&state.x, &self.x_prev);
            parallel::for_each(&mut state.v, |i, v| {
                *v += (x[i] - (xp[i] + *v * h)) * inv_h;
            });
            if self.tracking {
                let m = &model.mass;
                work += parallel::sum(n, |i| (a[i] * m[i]).dot(x[i] - xp[i]).as_f64());
            }
        }
        if self.tracking {
            let after =
                kinetic(model, &state.v) + constraint_potential(&built.constraints, &state.x);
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
        self.built
            .as_ref()
            .map_or(0.0, |b| constraint_potential(&b.constraints, x))
    }

    fn take_dissipated(&mut self) -> f64 {
        std::mem::take(&mut self.dissipated)
    }

    fn set_energy_tracking(&mut self, on: bool) {
        self.tracking = on;
        self.dissipated = 0.0;
    }
}
