//! Implicit (backward) Euler for stiff springs, linearised once per step (Baraff and Witkin
//! 1998, "Large steps in cloth simulation"): one Newton step of
//! v₁ = v₀ + dt·M⁻¹·f(x₀ + dt·v₁, v₁), x₁ = x₀ + dt·v₁.
//!
//! With the spring Jacobians ∂f/∂x and ∂f/∂v at (x₀, v₀), the velocity change Δv solves
//!
//! (M − dt²·∂f/∂x − dt·∂f/∂v)·Δv = dt·(f₀ + dt·∂f/∂x·v₀),
//!
//! then v₁ = c·v₀ + Δv (c: the velocity damping factor of the step) and x₁ = x₀ + dt·v₁. Only
//! the springs are implicit: every other force is in f₀ (the accelerations the system gives
//! at the start of the step). The matrix is symmetric and, with the clamp below, positive
//! definite, so the system is solved by conjugate gradients preconditioned with the inverse
//! of each particle's 3×3 diagonal block, matrix-free: each product sums the springs' 3×3
//! blocks. Pinned and kinematic particles (w = 0) are filtered out of the system (their Δv is
//! zero), as Baraff and Witkin do. Where no spring joins a free particle to a pinned one, a
//! uniform Δv is an eigenvector of the matrix (A·c = M·c), and the mean of the residual the
//! iterations leave is taken out exactly afterwards: the momentum then changes by
//! dt·Σ f₀ to rounding, whatever the tolerance.
//!
//! A spring from a to b with d = x_b − x_a, L = |d|, d̂ = d/L gives f_a = [k(L − ℓ) +
//! k_D·d̂·(v_b − v_a)]·d̂ (forces/springs.rs), whose blocks are
//! ∂f_a/∂x_b = K = k·[(1 − ℓ/L)·(I − d̂d̂ᵀ) + d̂d̂ᵀ] and ∂f_a/∂v_b = D = k_D·d̂d̂ᵀ
//! (∂f_a/∂x_a = −K, and so on; the damping force's change with the direction is left out).
//! Under compression (L < ℓ) the transverse term (1 − ℓ/L) is negative and K indefinite; it
//! is clamped at 0 (the standard definiteness fix), which keeps the system positive
//! definite and the step stable, at the price of treating the transverse stiffness of a
//! compressed spring as zero (the step is still consistent: the force f₀ is exact).
//!
//! The solve runs in `f64` whatever the precision of the world. Each spring's block is
//! computed into a per-spring array and each particle gathers its springs through the
//! model's incidence in a fixed order; dot products are the chunked sums of
//! [`crate::parallel`]: the result is the same bits for any thread count.
//!
//! Implicit Euler removes energy (order 1, amplification 1/(1 + ω²dt²) per step on an
//! undamped oscillator's energy, roughly): the world counts what a step loses beyond the
//! other books as dissipated (world/energy.rs).

use glam::{DMat3, DVec3};

use super::{Finite, Integrator, IntegratorKind, System, scratch};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, to_f64, vec3_from};
use crate::state::State;

/// Settings of the linear solve of [`ImplicitEuler`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSettings {
    /// The solve stops when |r| ≤ tolerance·|b| (relative residual).
    pub tolerance: f64,
    /// At most this many conjugate-gradient iterations per step.
    pub max_iterations: u32,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: 200,
        }
    }
}

impl SolverSettings {
    /// Checks that the tolerance is in (0, 1) and the cap at least 1.
    pub fn validate(&self) -> Result<()> {
        let in_range = self.tolerance > 0.0 && self.tolerance < 1.0;
        if !in_range {
            return Err(Error::invalid(
                "solver tolerance",
                format!(
                    "must be a relative residual in (0, 1), got {}",
                    self.tolerance
                ),
            ));
        }
        if self.max_iterations == 0 {
            return Err(Error::invalid(
                "solver max_iterations",
                "must be at least 1, got 0",
            ));
        }
        Ok(())
    }
}

/// What the linear solve of the last step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolverReport {
    /// Conjugate-gradient iterations taken (0 when the right-hand side was zero).
    pub iterations: u32,
    /// Relative residual |b − A·Δv| / |b| at the end (0 when b was zero).
    pub residual: f64,
    /// Whether the residual reached the tolerance within the iteration cap.
    pub converged: bool,
}

/// Implicit Euler with a preconditioned conjugate-gradient solve.
#[derive(Debug, Default)]
pub struct ImplicitEuler<R: Real> {
    settings: SolverSettings,
    report: SolverReport,
    /// Accelerations at the start of the step.
    a: Vec<Vec3<R>>,
    work: Work,
}

/// Scratch arrays of the solve, reused every step; also the Newton solve of the static
/// problem (statics/newton.rs, physics.md §8.3), which fills `s` with the stiffness blocks K
/// and sets `mass_scale` to its shift μ.
#[derive(Debug, Default)]
pub(crate) struct Work {
    /// Per spring: S = dt²·K + dt·D, the block the system adds for it.
    pub(crate) s: Vec<DMat3>,
    /// Per spring: a spring's term of a product, or of the right-hand side.
    pub(crate) t: Vec<DVec3>,
    /// Per particle: the inverse of its diagonal block (zero for filtered particles).
    pub(crate) pinv: Vec<DMat3>,
    pub(crate) b: Vec<DVec3>,
    /// The solution (Δv here, Δx for Newton).
    pub(crate) dv: Vec<DVec3>,
    pub(crate) r: Vec<DVec3>,
    z: Vec<DVec3>,
    p: Vec<DVec3>,
    q: Vec<DVec3>,
    /// The matrix is `mass_scale`·M + Σ S (implicit Euler sets 1 each step).
    pub(crate) mass_scale: f64,
}

impl<R: Real> ImplicitEuler<R> {
    /// An implicit Euler with these solver settings.
    #[must_use]
    pub fn new(settings: SolverSettings) -> Self {
        Self {
            settings,
            ..Self::default()
        }
    }
}

/// The blocks K (stiffness) and S = dt²·K + dt·D of spring `s` at `x`.
fn spring_blocks<R: Real>(model: &Model<R>, x: &[Vec3<R>], s: usize, dt: f64) -> (DMat3, DMat3) {
    let Some((kk, nn)) = spring_stiffness(model, x, s, true) else {
        return (DMat3::ZERO, DMat3::ZERO);
    };
    let kd = model.springs.damping[s].as_f64();
    let ss = kk * (dt * dt) + nn * (kd * dt);
    (kk, ss)
}

/// The stiffness block K = ∂f_a/∂x_b of spring `s` at `x` and d̂d̂ᵀ; with `clamp`, the
/// transverse term (1 − ℓ/L) clamped at 0 (see below). `None` for a spring of zero or
/// non-finite length.
pub(crate) fn spring_stiffness<R: Real>(
    model: &Model<R>,
    x: &[Vec3<R>],
    s: usize,
    clamp: bool,
) -> Option<(DMat3, DMat3)> {
    let sp = &model.springs;
    let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
    let d = DVec3::from(to_f64::<R>(x[b])) - DVec3::from(to_f64::<R>(x[a]));
    let len = d.length();
    if len == 0.0 || !len.is_finite() {
        return None;
    }
    let n = d / len;
    let nn = DMat3::from_cols(n * n.x, n * n.y, n * n.z);
    let (k, rest) = (sp.stiffness[s].as_f64(), sp.rest_length[s].as_f64());
    // The standard definiteness fix: under compression (L < ℓ) the transverse term would be
    // negative; it is clamped at 0 so that K stays positive semi-definite.
    let transverse = if clamp {
        (1.0 - rest / len).max(0.0)
    } else {
        1.0 - rest / len
    };
    Some(((DMat3::IDENTITY - nn) * (k * transverse) + nn * k, nn))
}

/// `out[i] = Σ_{springs s of i} ± t[s]`: + where i is the spring's `a` end, − where it is `b`.
pub(crate) fn gather<R: Real>(model: &Model<R>, t: &[DVec3], out: &mut [DVec3]) {
    let inc = model.incidence();
    parallel::for_each(out, |i, o| {
        let mut sum = DVec3::ZERO;
        for &e in &inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize] {
            let ts = t[(e >> 1) as usize];
            if e & 1 == 0 {
                sum += ts;
            } else {
                sum -= ts;
            }
        }
        *o = sum;
    });
}

pub(crate) fn dot(a: &[DVec3], b: &[DVec3]) -> f64 {
    parallel::sum(a.len(), |i| a[i].dot(b[i]))
}

impl Work {
    /// Sizes every per-particle array to `n` and every per-spring one to `ns`.
    pub(crate) fn resize(&mut self, n: usize, ns: usize) {
        for buf in [
            &mut self.b,
            &mut self.dv,
            &mut self.r,
            &mut self.z,
            &mut self.p,
            &mut self.q,
        ] {
            scratch(buf, n);
        }
        scratch(&mut self.pinv, n);
        scratch(&mut self.s, ns);
        scratch(&mut self.t, ns);
    }
}

impl<R: Real> Integrator<R> for ImplicitEuler<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::ImplicitEuler
    }

    fn save_state(&self, w: &mut crate::snapshot::SnapshotWriter) {
        w.u32(self.report.iterations);
        w.f64(self.report.residual);
        w.bool(self.report.converged);
    }

    fn load_state(&mut self, r: &mut crate::snapshot::SnapshotReader, _n: usize) -> Result<()> {
        self.report = SolverReport {
            iterations: r.u32("implicit_euler report")?,
            residual: r.f64("implicit_euler report")?,
            converged: r.bool("implicit_euler report")?,
        };
        Ok(())
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let n = state.len();
        let h = dt.as_f64();
        scratch(&mut self.a, n);
        sys.acceleration(state.t, &state.x, &state.v, &mut self.a);
        let model = sys.model;
        let ns = model.springs.len();
        let w = &mut self.work;
        w.resize(n, ns);
        w.mass_scale = 1.0;

        // The blocks of every spring, and its term dt²·K·(v_b − v_a) of the right-hand side.
        let (x, v) = (&state.x, &state.v);
        let sp = &model.springs;
        parallel::for_each2(&mut w.s, &mut w.t, |k, sk, tk| {
            let (kk, ss) = spring_blocks(model, x, k, h);
            *sk = ss;
            let dv = DVec3::from(to_f64::<R>(v[sp.b[k] as usize]))
                - DVec3::from(to_f64::<R>(v[sp.a[k] as usize]));
            *tk = kk * dv * (h * h);
        });
        gather(model, &w.t, &mut w.b);
        // b = dt·m·a₀ + dt²·(∂f/∂x·v₀); the diagonal blocks m·I + Σ S_s, inverted.
        let inc = model.incidence();
        let (a, s) = (&self.a, &w.s);
        parallel::for_each2(&mut w.b, &mut w.pinv, |i, bi, pi| {
            if model.inv_mass[i] == R::zero() {
                *bi = DVec3::ZERO;
                *pi = DMat3::ZERO;
                return;
            }
            let m = model.mass[i].as_f64();
            *bi += DVec3::from(to_f64::<R>(a[i])) * (m * h);
            let mut diag = DMat3::IDENTITY * m;
            for &e in &inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize] {
                diag += s[(e >> 1) as usize];
            }
            *pi = diag.inverse();
        });

        self.report = self.work.solve(model, self.settings);
        // Without a spring to a pinned particle, A·c = M·c for a uniform c: the exact Δv
        // changes the momentum by exactly Σ b, and the residual's sum is what the
        // iterations left of that. Taking it out (a uniform correction) makes the momentum
        // change dt·Σ f₀ to rounding, as for the explicit methods.
        let sp = &model.springs;
        let w = &model.inv_mass;
        let held = (0..ns)
            .any(|k| (w[sp.a[k] as usize] == R::zero()) != (w[sp.b[k] as usize] == R::zero()));
        if !held && self.report.iterations > 0 {
            self.remove_mean_residual(model);
        }

        // v₁ = c·v₀ + Δv, x₁ = x₀ + dt·v₁.
        let dv = &self.work.dv;
        let State { x, v, .. } = state;
        parallel::for_each2(x, v, |i, xi, vi| {
            *vi = *vi * damping + vec3_from::<R>(dv[i].to_array());
            *xi += *vi * dt;
        });
        Finite::Unchecked
    }

    fn solver_report(&self) -> Option<SolverReport> {
        Some(self.report)
    }

    fn set_solver(&mut self, settings: SolverSettings) -> bool {
        self.settings = settings;
        true
    }
}

impl<R: Real> ImplicitEuler<R> {
    /// Δv += ρ/Σm and r −= m·ρ/Σm over the free particles, ρ = Σ r: the residual then sums
    /// to zero; the report's residual is updated.
    fn remove_mean_residual(&mut self, model: &Model<R>) {
        let w = &mut self.work;
        let (inv, mass) = (&model.inv_mass, &model.mass);
        let free_mass = |i: usize| {
            if inv[i] == R::zero() {
                0.0
            } else {
                mass[i].as_f64()
            }
        };
        let total = parallel::sum(w.r.len(), free_mass);
        if total == 0.0 {
            return;
        }
        let r = &w.r;
        let rho = DVec3::new(
            parallel::sum(r.len(), |i| r[i].x),
            parallel::sum(r.len(), |i| r[i].y),
            parallel::sum(r.len(), |i| r[i].z),
        );
        let delta = rho / total;
        parallel::for_each2(&mut w.dv, &mut w.r, |i, dvi, ri| {
            let m = free_mass(i);
            if m > 0.0 {
                *dvi += delta;
                *ri -= delta * m;
            }
        });
        let b_norm = dot(&w.b, &w.b).sqrt();
        let residual = dot(&w.r, &w.r).sqrt() / b_norm;
        self.report.residual = residual;
        self.report.converged = residual <= self.settings.tolerance;
    }
}

impl Work {
    /// Preconditioned conjugate gradients on A·Δv = b from Δv = 0 (`work.b` and `work.pinv`
    /// filled); leaves Δv in `work.dv`.
    pub(crate) fn solve<R: Real>(
        &mut self,
        model: &Model<R>,
        settings: SolverSettings,
    ) -> SolverReport {
        let Work {
            s,
            t,
            pinv,
            b,
            dv,
            r,
            z,
            p,
            q,
            mass_scale,
        } = self;
        r.copy_from_slice(b);
        let mut op = Blocks {
            model,
            s,
            t,
            pinv,
            mass_scale: *mass_scale,
        };
        let v = super::cg::Vectors { x: dv, r, z, p, q };
        let out = super::cg::solve(&mut op, v, settings.tolerance, settings.max_iterations);
        SolverReport {
            iterations: out.iterations,
            residual: out.residual,
            converged: out.residual <= settings.tolerance,
        }
    }
}

/// A = μ·M + Σ_s S_s ⊗ [[1, −1], [−1, 1]], rows and columns of the filtered particles
/// dropped (their `p` is zero, their `q` set to zero), with the block-Jacobi preconditioner.
struct Blocks<'a, R: Real> {
    model: &'a Model<R>,
    s: &'a [DMat3],
    t: &'a mut [DVec3],
    pinv: &'a [DMat3],
    mass_scale: f64,
}

impl<R: Real> super::cg::Operator for Blocks<'_, R> {
    fn product(&mut self, p: &[DVec3], q: &mut [DVec3]) {
        let model = self.model;
        let sp = &model.springs;
        let s = self.s;
        // S_s·(p_b − p_a) is the force-like term on the a end (and minus it on b); A·p has
        // S_s·(p_a − p_b) on a, so the gather subtracts.
        parallel::for_each(self.t, |k, tk| {
            *tk = s[k] * (p[sp.a[k] as usize] - p[sp.b[k] as usize]);
        });
        gather(model, self.t, q);
        let w = &model.inv_mass;
        let m = &model.mass;
        let mass_scale = self.mass_scale;
        parallel::for_each(q, |i, qi| {
            *qi = if w[i] == R::zero() {
                DVec3::ZERO
            } else {
                *qi + p[i] * (m[i].as_f64() * mass_scale)
            };
        });
    }

    fn precondition(&self, r: &[DVec3], z: &mut [DVec3]) {
        let pinv = self.pinv;
        parallel::for_each(z, |i, zi| *zi = pinv[i] * r[i]);
    }
}
