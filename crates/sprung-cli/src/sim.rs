//! Running a world and recording what the outputs need.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sprung::{EnergyGrowth, EnergyMonitor, EnergyReport, Real, World};
use std::time::Instant;

/// What a run recorded, in f64 whatever the precision.
pub struct Recording {
    /// Time of each frame, seconds.
    pub t: Vec<f64>,
    /// Positions, frames × particles × 3, metres.
    pub positions: Vec<f64>,
    /// Whole-step velocities, frames × particles × 3, m/s.
    pub velocities: Vec<f64>,
    /// Particles.
    pub n: usize,
    /// Energy at each frame.
    pub energy: Vec<EnergyReport>,
    /// Steps run.
    pub steps: u64,
    /// Seconds of wall time spent stepping (recording excluded).
    pub wall_seconds: f64,
    /// Set when the energy grew although nothing adds energy.
    pub growth: Option<EnergyGrowth>,
    /// Set when the run stopped early (e.g. it blew up).
    pub error: Option<String>,
    /// Whether something in the scene puts energy in.
    pub adds_energy: bool,
    /// The topology of each frame (springs broken, rest lengths, pins released).
    pub timeline: crate::timeline::Timeline,
}

impl Recording {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.t.len()
    }
    /// Positions of frame `f` as f32 triples (for drawing).
    pub fn frame_positions(&self, f: usize) -> Vec<[f32; 3]> {
        let s = &self.positions[f * self.n * 3..(f + 1) * self.n * 3];
        s.chunks_exact(3)
            .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
            .collect()
    }
    /// Energy figures of the run.
    pub fn energy_stats(&self) -> EnergyStats {
        EnergyStats::of(&self.energy)
    }
}

/// Drift and largest error of total + dissipated − injected, relative to the run's energy
/// scale (largest kinetic energy, or largest change of a potential term).
#[derive(Clone, Copy, Debug, Default)]
pub struct EnergyStats {
    /// Final minus initial balance, relative.
    pub drift: f64,
    /// Largest |balance − initial| over the run, relative.
    pub max_error: f64,
    /// The scale, joules.
    pub scale: f64,
}

impl EnergyStats {
    /// Figures for a sequence of reports.
    pub fn of(rows: &[EnergyReport]) -> Self {
        let Some(first) = rows.first() else {
            return Self::default();
        };
        let mut scale: f64 = 0.0;
        for r in rows {
            scale = scale.max(r.kinetic.abs());
            for (name, e) in &r.potential {
                if let Some(e0) = first.potential_term(name) {
                    scale = scale.max((e - e0).abs());
                }
            }
        }
        let scale = if scale > 0.0 {
            scale
        } else {
            first.total.abs().max(f64::MIN_POSITIVE)
        };
        let b0 = first.balance();
        let max_error = rows
            .iter()
            .map(|r| (r.balance() - b0).abs())
            .fold(0.0, f64::max)
            / scale;
        let drift = (rows.last().map_or(b0, EnergyReport::balance) - b0) / scale;
        Self {
            drift,
            max_error,
            scale,
        }
    }
}

/// How to run.
pub struct RunPlan {
    /// Steps to run.
    pub steps: u64,
    /// Steps between frames.
    pub record_every: u64,
    /// Draw no progress bar.
    pub quiet: bool,
    /// Shown before the bar.
    pub label: String,
}

fn record<R: Real>(world: &mut World<R>, rec: &mut Recording, monitor: &mut EnergyMonitor) {
    rec.t.push(world.time());
    rec.positions.extend(
        world
            .positions()
            .iter()
            .flat_map(|&p| sprung::real::to_f64::<R>(p)),
    );
    let v = world.velocities();
    rec.velocities
        .extend(v.iter().flat_map(|&p| sprung::real::to_f64::<R>(p)));
    let e = world.energy();
    if !world.adds_energy() && rec.growth.is_none() {
        rec.growth = monitor.observe(&e);
    }
    rec.energy.push(e);
    rec.timeline.observe(world, rec.t.len() - 1);
}

/// Runs `plan.steps` steps, recording frame 0, every `record_every` steps, and the last.
pub fn simulate<R: Real>(world: &mut World<R>, plan: &RunPlan) -> Recording {
    let n = world.model().particle_count();
    let frames = (plan.steps / plan.record_every.max(1) + 2) as usize;
    let mut rec = Recording {
        t: Vec::with_capacity(frames),
        positions: Vec::with_capacity(frames * n * 3),
        velocities: Vec::with_capacity(frames * n * 3),
        n,
        energy: Vec::with_capacity(frames),
        steps: 0,
        wall_seconds: 0.0,
        growth: None,
        error: None,
        adds_energy: world.adds_energy(),
        timeline: Default::default(),
    };
    let mut monitor = EnergyMonitor::default();
    let bar = if plan.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(Some(plan.steps), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(
            "{prefix} [{bar:40.cyan/blue}] {pos}/{len} steps {per_sec} eta {eta}",
        ) {
            b.set_style(style.progress_chars("=> "));
        }
        b.set_prefix(plan.label.clone());
        b
    };
    record(world, &mut rec, &mut monitor);
    let every = plan.record_every.max(1);
    let mut done = 0u64;
    while done < plan.steps {
        let chunk = (every - done % every).min(plan.steps - done);
        let start = Instant::now();
        let result = world.step_n(chunk);
        rec.wall_seconds += start.elapsed().as_secs_f64();
        if let Err(e) = result {
            rec.steps = world.steps();
            rec.error = Some(e.to_string());
            break;
        }
        done += chunk;
        rec.steps = done;
        bar.set_position(done);
        record(world, &mut rec, &mut monitor);
    }
    bar.finish_and_clear();
    rec.adds_energy |= world.adds_energy();
    rec
}
