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
    /// The signal (SIGINT, SIGTERM) that stopped the run, if one did.
    pub interrupted: Option<i32>,
    /// Whether something in the scene puts energy in.
    pub adds_energy: bool,
    /// The topology of each frame (springs broken, rest lengths, pins released).
    pub timeline: crate::timeline::Timeline,
    /// The step after which time was reversed (`sprung run --reverse-at`), if it was.
    pub reversed_at: Option<u64>,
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
    /// Reverse time (`World::reverse`) after this many steps.
    pub reverse_at: Option<u64>,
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
    run_from(world, plan, None, &mut |_, _| Ok(()))
}

/// Where a run is: its recording so far, the energy monitor and the steps done (a
/// checkpoint keeps it, world/snapshot.rs keeps the world).
pub struct Progress {
    /// The frames recorded so far.
    pub rec: Recording,
    /// The monitor that watches for energy growth.
    pub monitor: EnergyMonitor,
    /// Steps done of the plan's.
    pub done: u64,
}

/// What a run calls after each frame: a checkpoint (its error stops the run).
pub type OnFrame<'a, R> = dyn FnMut(&World<R>, &Progress) -> Result<(), String> + 'a;

/// [`simulate`], going on from `start` (a resumed run: its frames so far, the last one being
/// the world's present state) or from frame 0; `on_frame` is called after each frame is
/// recorded (a checkpoint); its error stops the run as an error.
pub fn run_from<R: Real>(
    world: &mut World<R>,
    plan: &RunPlan,
    start: Option<Progress>,
    on_frame: &mut OnFrame<R>,
) -> Recording {
    let n = world.model().particle_count();
    let frames = (plan.steps / plan.record_every.max(1) + 2) as usize;
    let resumed = start.is_some();
    let mut p = start.unwrap_or_else(|| Progress {
        rec: Recording {
            t: Vec::with_capacity(frames),
            positions: Vec::with_capacity(frames * n * 3),
            velocities: Vec::with_capacity(frames * n * 3),
            n,
            energy: Vec::with_capacity(frames),
            steps: 0,
            wall_seconds: 0.0,
            growth: None,
            error: None,
            interrupted: None,
            adds_energy: world.adds_energy(),
            timeline: Default::default(),
            reversed_at: None,
        },
        monitor: EnergyMonitor::default(),
        done: 0,
    });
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
        b.set_position(p.done);
        b
    };
    if !resumed {
        record(world, &mut p.rec, &mut p.monitor);
    }
    let every = plan.record_every.max(1);
    while p.done < plan.steps {
        let mut chunk = (every - p.done % every).min(plan.steps - p.done);
        if let Some(k) = plan.reverse_at.filter(|&k| k > p.done) {
            chunk = chunk.min(k - p.done);
        }
        let start = Instant::now();
        // One step at a time, so that a SIGINT or SIGTERM stops the run at the next step.
        let mut result = Ok(());
        let mut taken = 0;
        while taken < chunk {
            if let Some(sig) = crate::interrupt::pending() {
                p.rec.interrupted = Some(sig);
                break;
            }
            result = world.step();
            if result.is_err() {
                break;
            }
            taken += 1;
        }
        p.rec.wall_seconds += start.elapsed().as_secs_f64();
        if let Err(e) = result {
            p.rec.steps = world.steps();
            p.rec.error = Some(e.to_string());
            break;
        }
        p.done += taken;
        p.rec.steps = p.done;
        bar.set_position(p.done);
        if p.rec.interrupted.is_some() {
            // The state reached is the last frame (unless it is already recorded).
            if taken > 0 {
                record(world, &mut p.rec, &mut p.monitor);
            }
            if let Err(e) = on_frame(world, &p) {
                p.rec.error = Some(e);
            }
            break;
        }
        record(world, &mut p.rec, &mut p.monitor);
        // Reversed before the checkpoint, so that a resumed run goes on backwards.
        if plan.reverse_at == Some(p.done) && p.rec.reversed_at.is_none() {
            world.reverse();
            p.rec.reversed_at = Some(p.done);
        }
        if let Err(e) = on_frame(world, &p) {
            p.rec.error = Some(e);
            break;
        }
    }
    bar.finish_and_clear();
    p.rec.adds_energy |= world.adds_energy();
    p.rec
}

/// Bytes a run records per particle and frame: positions and velocities in f64 (48), plus
/// the .npz image of both built in memory when writing (6 values of `value_bytes`).
pub fn bytes_per_particle_frame(value_bytes: u64) -> u64 {
    48 + 6 * value_bytes
}

/// Bytes the recording may use: half the memory available now (Linux: `MemAvailable`), or
/// 8 GiB where that is unknown.
pub fn memory_limit() -> u64 {
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<u64>().ok())
            .map(|kb| kb.saturating_mul(1024))
    });
    available.map_or(8 << 30, |b| b / 2)
}

fn gib(b: f64) -> String {
    format!("{:.3} GiB", b / (1u64 << 30) as f64)
}

/// Refuses, before anything is allocated, a run whose recording would not fit in `limit`
/// bytes; suggests the `--record-every` that would.
pub fn check_memory(
    particles: usize,
    steps: u64,
    record_every: u64,
    value_bytes: u64,
    limit: u64,
) -> Result<(), String> {
    let per_frame = particles as f64 * bytes_per_particle_frame(value_bytes) as f64 + 256.0;
    let frames = (steps / record_every.max(1)) as f64 + 2.0;
    let need = frames * per_frame;
    if need <= limit as f64 {
        return Ok(());
    }
    let fit = ((limit as f64 / per_frame) - 2.0).floor();
    let hint = if fit >= 1.0 {
        let every = (steps as f64 / fit).ceil().max(1.0);
        format!(
            "record fewer frames (--record-every {every:.0} or more keeps at most {fit:.0}) or run fewer steps"
        )
    } else {
        "not even one frame fits: run a smaller scene".to_string()
    };
    Err(format!(
        "the recording would need about {} ({frames:.0} frames x {particles} particles x {} bytes), more than the {} allowed (half the memory available); {hint}",
        gib(need),
        bytes_per_particle_frame(value_bytes),
        gib(limit as f64)
    ))
}
