//! `sprung run SCENE --checkpoint-every T` and `sprung run --resume FILE`.
//!
//! With `--checkpoint-every T` (seconds of simulated time), the run writes
//! `OUT/checkpoints/latest.ckpt` at the first recorded frame at or after each multiple of T,
//! and when a signal stops it; each write replaces the last one whole (a temporary file,
//! synced, renamed), so a run killed at any moment leaves the previous checkpoint intact.
//! The file (sprung-scene's checkpoint.rs) holds the scene's text, the world's snapshot and
//! the run so far (run/state.rs): `--resume FILE` rebuilds the world from that text,
//! restores it, and goes on with the frames recorded so far, writing the outputs the run
//! would have written had it never stopped (trajectory.npz and energy.csv bit for bit).

use super::super::{Outcome, Resolved, default_out, exit_code, print_files, write_outputs};
use super::state::{self, RunState};
use crate::Overrides;
use crate::output::set::OutputSet;
use crate::sim::{Progress, RunPlan, run_from};
use sprung::{Real, Snapshot, World};
use sprung_scene::{Checkpoint, Precision, Scene};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The checkpoint file of an output folder.
pub fn checkpoint_file(out: &Path) -> PathBuf {
    out.join("checkpoints").join("latest.ckpt")
}

/// Checks a `--checkpoint-every` value.
pub fn check_every(every: f64) -> Result<f64, String> {
    if every.is_finite() && every > 0.0 {
        Ok(every)
    } else {
        Err(format!(
            "--checkpoint-every must be a positive number of seconds of simulated time, got {every}"
        ))
    }
}

/// Where checkpoints go and what they are of.
pub struct Checkpoints<'a> {
    pub every: f64,
    pub file: PathBuf,
    pub scene_path: &'a str,
    pub scene_text: &'a str,
}

/// The first multiple of `every` after `t` (with room for the rounding of t).
fn next_time(t: f64, every: f64) -> f64 {
    every * ((t / every + 1e-9).floor() + 1.0)
}

/// Runs `scene` as resolved, writing checkpoints; from `resume` (a snapshot and the run so
/// far) when given.
pub fn execute_in<R: Real>(
    scene: &Scene,
    r: &Resolved,
    quiet: bool,
    ck: Option<&Checkpoints>,
    resume: Option<(&Snapshot, RunState)>,
) -> Result<Outcome, String> {
    let mut world: World<R> = scene.build::<R>().map_err(|e| e.to_string())?;
    if world.integrator() != r.integrator {
        world.set_integrator(r.integrator);
    }
    if world.dt() != r.dt {
        world.set_dt(r.dt).map_err(|e| e.to_string())?;
    }
    let (start, springs) = match resume {
        Some((snapshot, run)) => {
            world
                .restore(snapshot)
                .map_err(|e| format!("the checkpoint does not fit its scene: {e}"))?;
            (Some(run.progress), run.springs)
        }
        None => {
            super::super::check_stability(&world, r)?;
            (None, world.model().springs.len())
        }
    };
    crate::sim::check_memory(
        world.model().particle_count(),
        r.steps,
        r.record_every,
        std::mem::size_of::<R>() as u64,
        crate::sim::memory_limit(),
    )?;
    let plan = RunPlan {
        steps: r.steps,
        record_every: r.record_every,
        quiet,
        label: format!("{} ({})", scene.name, r.integrator),
        reverse_at: r.reverse_at,
    };
    let mut next = ck.map(|c| next_time(world.time(), c.every));
    let mut hook = |w: &World<R>, p: &Progress| -> Result<(), String> {
        let (Some(c), Some(t_next)) = (ck, next) else {
            return Ok(());
        };
        let stopped = p.rec.interrupted.is_some();
        if !stopped && w.time() < t_next - 1e-9 * r.dt {
            return Ok(());
        }
        let extra = state::encode(r, Some(c.every), springs, p);
        Checkpoint::new(c.scene_path, c.scene_text, w.snapshot(), extra)
            .write(&c.file)
            .map_err(|e| e.to_string())?;
        next = Some(next_time(w.time(), c.every));
        if stopped {
            eprintln!(
                "checkpoint at t = {} s: go on with `sprung run --resume {}`",
                sprung::error::seconds(w.time()),
                c.file.display()
            );
        }
        Ok(())
    };
    let rec = run_from(&mut world, &plan, start, &mut hook);
    let topology = crate::draw::topology(&world, springs);
    Ok(Outcome {
        scene: scene.name.clone(),
        integrator: r.integrator,
        precision: r.precision,
        dt: r.dt,
        rec,
        topology,
    })
}

/// Runs in the resolved precision.
pub fn execute(
    scene: &Scene,
    r: &Resolved,
    quiet: bool,
    ck: Option<&Checkpoints>,
    resume: Option<(&Snapshot, RunState)>,
) -> Result<Outcome, String> {
    match r.precision {
        Precision::F32 => execute_in::<f32>(scene, r, quiet, ck, resume),
        Precision::F64 => execute_in::<f64>(scene, r, quiet, ck, resume),
    }
}

/// The flags that change the run, which a resumed run takes from its checkpoint.
fn overrides_given(o: &Overrides) -> Vec<&'static str> {
    let mut v = Vec::new();
    let flags = [
        ("--integrator", o.integrator.is_some()),
        ("--dt", o.dt.is_some()),
        ("--steps", o.steps.is_some()),
        ("--duration", o.duration.is_some()),
        ("--record-every", o.record_every.is_some()),
        ("--precision", o.precision.is_some()),
        ("--force", o.force),
    ];
    for (name, given) in flags {
        if given {
            v.push(name);
        }
    }
    v
}

/// `sprung run [SCENE] --resume FILE`: goes on with the run FILE was written by.
pub fn resume(
    file: &Path,
    scene_file: Option<&Path>,
    o: &Overrides,
    out: Option<PathBuf>,
    quiet: bool,
    every: Option<f64>,
) -> Result<ExitCode, String> {
    let given = overrides_given(o);
    if !given.is_empty() {
        return Err(format!(
            "--resume goes on with the settings the run was started with; {} cannot be given with it",
            given.join(", ")
        ));
    }
    let ck = Checkpoint::read(file).map_err(|e| e.to_string())?;
    if let Some(p) = scene_file {
        let text = std::fs::read_to_string(p)
            .map_err(|e| format!("{}: cannot read the scene file: {e}", p.display()))?;
        ck.check_scene(&text, &p.display().to_string())
            .map_err(|e| format!("{}: {e}", file.display()))?;
    }
    if ck.sprung_version != sprung_scene::checkpoint::SPRUNG_VERSION {
        eprintln!(
            "warning: {} was written by sprung {}; this is {}: the run may not go on bit for bit",
            file.display(),
            ck.sprung_version,
            sprung_scene::checkpoint::SPRUNG_VERSION
        );
    }
    let run = state::decode(&ck.extra).map_err(|e| format!("{}: {e}", file.display()))?;
    let scene = ck
        .scene()
        .map_err(|e| format!("{}: its scene: {e}", file.display()))?;
    let dir = match out {
        Some(d) => d,
        None => default_out(&scene)?,
    };
    let every = match every {
        Some(t) => Some(check_every(t)?),
        None => run.checkpoint_every,
    };
    let cks = every.map(|every| Checkpoints {
        every,
        file: checkpoint_file(&dir),
        scene_path: &ck.scene_path,
        scene_text: &ck.scene_text,
    });
    let mut set = OutputSet::begin(&dir)?;
    let resolved = run.resolved.clone();
    let outcome = execute(
        &scene,
        &resolved,
        quiet,
        cks.as_ref(),
        Some((&ck.snapshot, run)),
    )
    .map_err(|e| format!("{}: {e}", file.display()))?;
    let files = write_outputs(&mut set, &outcome)?;
    set.commit()?;
    print!("{}", outcome.summary().table());
    print_files(&files);
    Ok(exit_code(&outcome.rec))
}
