//! `sprung run SCENE.toml`: run a scene and write its outputs (with checkpoints and resuming:
//! run/checkpoint.rs). With `--reverse-at T`, the velocities flip at time T and the run
//! continues as many steps again, so that it retraces its path to the start (physics.md
//! §2.10, §2.13): the summary gives the distance from the start state, exactly 0 under
//! `reversible_leapfrog`.

mod checkpoint;
mod state;

use super::{default_out, execute, exit_code, load, print_files, resolve, write_outputs};
use crate::Overrides;
use crate::output::set::OutputSet;
use crate::sim::Recording;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Checkpoints of `sprung run`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct CheckpointArgs {
    /// Write OUT/checkpoints/latest.ckpt every this many seconds of simulated time (and when
    /// a signal stops the run).
    #[arg(long, allow_negative_numbers = true)]
    pub checkpoint_every: Option<f64>,
    /// Go on with the run a checkpoint was written by (its scene and settings), bit for bit.
    #[arg(long)]
    pub resume: Option<PathBuf>,
}

pub fn run(
    path: Option<&Path>,
    o: &Overrides,
    out: Option<PathBuf>,
    reverse_at: Option<f64>,
    quiet: bool,
    ck: &CheckpointArgs,
) -> Result<ExitCode, String> {
    if let Some(file) = &ck.resume {
        return checkpoint::resume(file, path, o, out, quiet, ck.checkpoint_every);
    }
    let path = path.ok_or("a scene file is needed (or --resume CHECKPOINT)")?;
    let every = ck
        .checkpoint_every
        .map(checkpoint::check_every)
        .transpose()?;
    let scene = load(path)?;
    let mut plan = resolve(&scene, o)?;
    if let Some(t) = reverse_at {
        let k = reversal_step(t, plan.dt)?;
        plan.reverse_at = Some(k);
        plan.steps = 2 * k;
    }
    let dir = match out {
        Some(d) => d,
        None => default_out(&scene)?,
    };
    // Locked and checked writable before the simulation starts.
    let mut set = OutputSet::begin(&dir)?;
    let outcome = match every {
        None => execute(&scene, &plan, quiet)?,
        Some(every) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("{}: cannot read the scene file: {e}", path.display()))?;
            let scene_path = path.display().to_string();
            let cks = checkpoint::Checkpoints {
                every,
                file: checkpoint::checkpoint_file(&dir),
                scene_path: &scene_path,
                scene_text: &text,
            };
            checkpoint::execute(&scene, &plan, quiet, Some(&cks), None)?
        }
    };
    let files = write_outputs(&mut set, &outcome)?;
    set.commit()?;
    print!("{}", outcome.summary().table());
    print_files(&files);
    Ok(exit_code(&outcome.rec))
}

/// The step count at time `t` for `--reverse-at`: a positive whole number of steps.
fn reversal_step(t: f64, dt: f64) -> Result<u64, String> {
    if !(t.is_finite() && t > 0.0) {
        return Err(format!(
            "--reverse-at must be a positive time in seconds, got {t}"
        ));
    }
    let k = (t / dt).round();
    if (k * dt - t).abs() > 1e-9 * t.max(dt) || k < 1.0 {
        return Err(format!(
            "--reverse-at {t} s is not a whole number of steps of dt = {dt} s (the nearest are {} s and {} s)",
            (k.max(1.0) - 1.0).max(1.0) * dt,
            k.max(1.0) * dt
        ));
    }
    if k > 1e12 {
        return Err(format!(
            "--reverse-at {t} s is {k} steps of dt = {dt} s; allowed are at most 10^12"
        ));
    }
    Ok(k as u64)
}

/// How far a reversed run came back: its last frame against its first.
#[derive(Serialize, Clone, Debug)]
pub struct Reversal {
    /// The step after which the velocities flipped.
    pub at_step: u64,
    /// Steps run after it.
    pub steps_back: u64,
    /// Largest |x_end − x_start| over the particles, metres.
    pub position_error: f64,
    /// Largest |v_end + v_start| (the velocities come back flipped), m/s.
    pub velocity_error: f64,
    /// Whether every position and flipped velocity is the start's, bit for bit.
    pub bit_identical: bool,
}

impl Reversal {
    /// The reversal of a recording, if it was reversed and ran back all its steps.
    pub fn of(rec: &Recording) -> Option<Self> {
        let k = rec.reversed_at?;
        let f = rec.frames();
        if f < 2 || rec.error.is_some() || rec.interrupted.is_some() {
            return None;
        }
        let n3 = rec.n * 3;
        let (x0, x1) = (&rec.positions[..n3], &rec.positions[(f - 1) * n3..f * n3]);
        let (v0, v1) = (&rec.velocities[..n3], &rec.velocities[(f - 1) * n3..f * n3]);
        let largest = |a: &[f64], b: &[f64], sign: f64| {
            a.chunks_exact(3)
                .zip(b.chunks_exact(3))
                .map(|(p, q)| {
                    let d = [0, 1, 2].map(|c| p[c] + sign * q[c]);
                    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
                })
                .fold(0.0, f64::max)
        };
        let bits = x0.iter().zip(x1).all(|(a, b)| a.to_bits() == b.to_bits())
            && v0.iter().zip(v1).all(|(a, b)| *a == -*b);
        Some(Self {
            at_step: k,
            steps_back: rec.steps - k,
            position_error: largest(x1, x0, -1.0),
            velocity_error: largest(v1, v0, 1.0),
            bit_identical: bits,
        })
    }

    /// The row of the summary table.
    pub fn row(&self) -> String {
        let what = if self.bit_identical {
            "bit for bit".to_string()
        } else {
            "not bit for bit".to_string()
        };
        format!(
            "  {:<20} {:.3e} m, velocity {:.3e} m/s after {} steps forward and {} back ({what})\n",
            "back to start",
            self.position_error,
            self.velocity_error,
            self.at_step,
            self.steps_back
        )
    }
}
