//! The lab's measurements, one integrator at a time (see the module above).

use super::{LabRow, LabSettings, WorldSource};
use crate::Analytic;
use sprung::real::to_f64;
use sprung::{IntegratorKind, World};

/// A position and a velocity.
pub type PhasePoint = ([f64; 3], [f64; 3]);

/// What the finest run measures: (drift per second, energy curve, largest error,
/// reversibility error).
type Finest = (f64, Vec<(f64, f64)>, f64, f64);

/// Expected positions and velocities at the end time, per particle (`None`: not described
/// by the reference), and the time τ that weighs velocity errors against position errors.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The sample times, in coarse steps (increasing; the last is the end time).
    pub samples: Vec<u64>,
    /// (x, v) per sample, per particle.
    pub states: Vec<Vec<Option<PhasePoint>>>,
    /// Seconds: the error is sqrt(|Δx|² + τ²·|Δv|²).
    pub tau: f64,
}

/// A world of `source` with integrator `kind` and step `dt`.
fn world(source: &dyn WorldSource, kind: IntegratorKind, dt: f64) -> Result<World<f64>, String> {
    let mut w = source.world()?;
    if w.integrator() != kind {
        w.set_integrator(kind);
    }
    if w.dt() != dt {
        w.set_dt(dt).map_err(|e| e.to_string())?;
    }
    Ok(w)
}

/// The closed form at time `t` for every particle of `base` (at its start state).
/// Velocities by the five-point central difference of the closed form, step h = 10⁻³·τ:
/// truncation ~(h/τ)⁴/30 and rounding ~10⁻¹⁶·|x|/h, both near 10⁻¹³ of the motion, below
/// the methods' errors measured here.
pub fn closed_form(
    base: &mut World<f64>,
    a: &Analytic,
    samples: Vec<u64>,
    dt: f64,
    tau: f64,
) -> Reference {
    let x = base.positions().to_vec();
    let v = base.velocities();
    let states = samples
        .iter()
        .map(|&s| {
            let t = s as f64 * dt;
            let h = 1e-3 * tau;
            x.iter()
                .zip(&v)
                .enumerate()
                .map(|(i, (p, q))| {
                    let (p, q) = (to_f64::<f64>(*p), to_f64::<f64>(*q));
                    let at = |s: f64| a.position(i, p, q, s);
                    let (x, a1, b1, a2, b2) = (
                        at(t)?,
                        at(t + h)?,
                        at(t - h)?,
                        at(t + 2.0 * h)?,
                        at(t - 2.0 * h)?,
                    );
                    let v =
                        [0, 1, 2].map(|c| (8.0 * (a1[c] - b1[c]) - (a2[c] - b2[c])) / (12.0 * h));
                    Some((x, v))
                })
                .collect()
        })
        .collect();
    Reference {
        samples,
        states,
        tau,
    }
}

/// Positions after `steps` steps of RK4 at `dt`.
/// RK4 at dt/`refine` (dt the coarsest step) sampled at `samples`.
pub fn reference_run(
    source: &dyn WorldSource,
    samples: Vec<u64>,
    dt: f64,
    refine: u64,
    tau: f64,
) -> Result<Reference, String> {
    let h = dt / refine as f64;
    let mut w = world(source, IntegratorKind::Rk4, h)?;
    w.set_energy_tracking(false);
    let mut states = Vec::new();
    let mut at = 0;
    for &s in &samples {
        w.step_n((s - at) * refine)
            .map_err(|e| format!("the rk4 reference run (dt = {h:.4e} s) failed: {e}"))?;
        at = s;
        let v = w.velocities();
        states.push(
            w.positions()
                .iter()
                .zip(&v)
                .map(|(&p, &q)| Some((to_f64::<f64>(p), to_f64::<f64>(q))))
                .collect(),
        );
    }
    Ok(Reference {
        samples,
        states,
        tau,
    })
}

/// The largest error over the reference's sample times of a run from the start with
/// `refine` steps per coarse step; `each` is called at every sample (after the error).
fn run_error(
    w: &mut World<f64>,
    reference: &Reference,
    refine: u64,
    each: &mut dyn FnMut(&mut World<f64>),
) -> sprung::Result<f64> {
    let mut worst: f64 = 0.0;
    let mut at = 0;
    for (j, &s) in reference.samples.iter().enumerate() {
        w.step_n((s - at) * refine)?;
        at = s;
        worst = worst.max(error(w, reference, j));
        each(w);
    }
    Ok(worst)
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The largest phase-space error sqrt(|x − x_ref|² + τ²·|v − v_ref|²) over the particles
/// the reference describes. (Positions alone can hide errors: on an oscillator at a whole
/// number of periods the phase error barely moves the position.)
fn error(w: &mut World<f64>, reference: &Reference, sample: usize) -> f64 {
    let v = w.velocities();
    w.positions()
        .iter()
        .zip(&v)
        .zip(&reference.states[sample])
        .filter_map(|((p, q), r)| {
            r.map(|(x, u)| {
                let dx = distance(to_f64::<f64>(*p), x);
                let dv = distance(to_f64::<f64>(*q), u) * reference.tau;
                dx.hypot(dv)
            })
        })
        .fold(0.0, f64::max)
}

/// The scene's size: the largest |coordinate| at the start (1 m when all are 0).
fn size(w: &World<f64>) -> f64 {
    let s = w
        .positions()
        .iter()
        .flat_map(|&p| to_f64::<f64>(p))
        .map(f64::abs)
        .fold(0.0, f64::max);
    if s > 0.0 { s } else { 1.0 }
}

/// The observed order: log₂ of the ratio of the finest two consecutive errors whose finer
/// one is above the rounding floor `floor` (a coarser pair is used only when the finer
/// errors are lost in rounding); NaN when a run blew up or there is no such pair.
#[must_use]
pub fn observed_order(errors: &[(f64, f64)], floor: f64) -> f64 {
    for j in (0..errors.len().saturating_sub(1)).rev() {
        let (a, b) = (errors[j].1, errors[j + 1].1);
        if !(a.is_finite() && b.is_finite()) {
            return f64::NAN;
        }
        if b > floor && a > 0.0 {
            return (a / b).log2();
        }
    }
    f64::NAN
}

/// The stiffest spring's prediction of the largest stable dt for `kind`.
fn predicted(kind: IntegratorKind, omega: Option<f64>) -> Option<f64> {
    let w = omega?;
    match kind {
        IntegratorKind::Rk4 => Some(2.0 * std::f64::consts::SQRT_2 / w),
        IntegratorKind::Euler => None,
        k if sprung::stability::is_explicit(k) => Some(2.0 / w),
        _ => None,
    }
}

/// Measures one row; `progress` gets the work done so far within it.
#[allow(clippy::too_many_arguments)]
pub fn row(
    source: &dyn WorldSource,
    kind: IntegratorKind,
    ladder: &[f64],
    reference: &Reference,
    omega: Option<f64>,
    dt_cap: f64,
    settings: &LabSettings,
    fine_steps: u64,
    progress: &mut dyn FnMut(u64),
) -> Result<LabRow, String> {
    let coarse = fine_steps >> (ladder.len() - 1);
    let mut errors = Vec::new();
    let mut note = None;
    let mut floor = 0.0;
    let mut done = 0;
    let (mut drift, mut curve, mut rev, mut rev_steps) = (f64::NAN, Vec::new(), f64::NAN, 0);
    for (j, &dt) in ladder.iter().enumerate() {
        let steps = coarse << j;
        let mut w = world(source, kind, dt)?;
        floor = 1e-12 * size(&w);
        let finest = j + 1 == ladder.len();
        if !finest {
            w.set_energy_tracking(false);
            match run_error(&mut w, reference, 1 << j, &mut |_| {}) {
                Ok(e) => errors.push((dt, e)),
                Err(e) => {
                    errors.push((dt, f64::NAN));
                    note.get_or_insert(format!("dt = {dt:.4e} s: {e}"));
                }
            }
        } else {
            match finest_run(&mut w, steps, 1 << j, reference) {
                Ok((d, c, e, r)) => {
                    errors.push((dt, e));
                    (drift, curve, rev, rev_steps) = (d, c, r, steps);
                }
                Err(e) => {
                    errors.push((dt, f64::NAN));
                    note.get_or_insert(format!("dt = {dt:.4e} s: {e}"));
                }
            }
        }
        done += steps;
        progress(done / 8 * if finest { 2 } else { 1 });
    }
    let start = ladder[ladder.len() - 1];
    let stable = stable_dt(source, kind, start, dt_cap, settings.trial_steps)?;
    progress(u64::MAX);
    Ok(LabRow {
        integrator: kind,
        expected_order: kind.order(),
        observed_order: observed_order(&errors, floor),
        errors,
        energy_drift_per_second: drift,
        energy_curve: curve,
        reversibility_error: rev,
        reversal_steps: rev_steps,
        stable_dt: stable,
        predicted_dt: predicted(kind, omega),
        note,
    })
}

/// The finest run (`refine` steps per coarse step, `steps` in all): (drift per second,
/// energy curve at the sample times, largest error, reversibility error).
fn finest_run(
    w: &mut World<f64>,
    steps: u64,
    refine: u64,
    reference: &Reference,
) -> Result<Finest, String> {
    let x0 = w.positions().to_vec();
    let t0 = w.time();
    // The balance without what implicit Euler books as its own numerical loss: the drift
    // is the method's, not the scene's damping.
    let method = |w: &mut World<f64>| {
        let e = w.energy();
        (e.balance() - w.numerical_dissipated(), e.kinetic, e.total)
    };
    let (b0, k0, e0) = method(w);
    let mut scale = e0.abs().max(k0);
    let mut raw = vec![(0.0, 0.0)];
    let worst = run_error(w, reference, refine, &mut |w| {
        let (b, k, _) = method(w);
        scale = scale.max(k);
        raw.push((w.time() - t0, b - b0));
    })
    .map_err(|e| e.to_string())?;
    let scale = if scale > 0.0 { scale } else { 1.0 };
    let t = w.time() - t0;
    let drift = raw.last().map_or(0.0, |r| r.1) / scale / t;
    let curve = raw.iter().map(|&(t, d)| (t, d / scale)).collect();
    w.reverse();
    w.step_n(steps).map_err(|e| format!("reversed run: {e}"))?;
    let rev = w
        .positions()
        .iter()
        .zip(&x0)
        .map(|(p, q)| distance(to_f64::<f64>(*p), to_f64::<f64>(*q)))
        .fold(0.0, f64::max);
    Ok((drift, curve, worst, rev))
}

/// How a trial run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Blowup {
    /// It did not blow up.
    No,
    /// It blew up: why.
    Yes(String),
}

/// Whether `trial` steps at `dt` blow up: the step fails (not finite, runaway) or the energy
/// error exceeds 10⁴ times the energy scale.
fn blows_up(
    source: &dyn WorldSource,
    kind: IntegratorKind,
    dt: f64,
    trial: u64,
) -> Result<Blowup, String> {
    let mut w = world(source, kind, dt)?;
    let e = w.energy();
    let potential: f64 = e.potential.iter().map(|(_, p)| p.abs()).sum();
    let scale = e.total.abs().max(e.kinetic).max(potential).max(1e-300);
    let b0 = e.balance();
    let mut done = 0;
    while done < trial {
        let n = 50.min(trial - done);
        if let Err(err) = w.step_n(n) {
            return Ok(Blowup::Yes(err.to_string()));
        }
        done += n;
        let b = w.energy().balance();
        if !b.is_finite() || (b - b0).abs() > 1e4 * scale {
            return Ok(Blowup::Yes(format!("energy error 10^4 × at step {done}")));
        }
    }
    Ok(Blowup::No)
}

/// The largest dt at which `trial` steps do not blow up, by doubling from `start` (or halving
/// when `start` blows up) and then ten bisections (0.1 %); `None` when nothing blew up up to
/// `cap`.
pub fn stable_dt(
    source: &dyn WorldSource,
    kind: IntegratorKind,
    start: f64,
    cap: f64,
    trial: u64,
) -> Result<Option<f64>, String> {
    let blows = |dt: f64| blows_up(source, kind, dt, trial).map(|b| b != Blowup::No);
    let (mut lo, mut hi);
    if blows(start)? {
        hi = start;
        lo = start;
        let mut found = false;
        for _ in 0..40 {
            lo *= 0.5;
            if !blows(lo)? {
                found = true;
                break;
            }
            hi = lo;
        }
        if !found {
            return Ok(Some(0.0));
        }
    } else {
        lo = start;
        loop {
            let next = lo * 2.0;
            if next > cap {
                return Ok(None);
            }
            if blows(next)? {
                hi = next;
                break;
            }
            lo = next;
        }
    }
    for _ in 0..10 {
        let mid = 0.5 * (lo + hi);
        if blows(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(lo))
}
