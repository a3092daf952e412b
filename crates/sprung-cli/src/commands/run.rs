//! `sprung run SCENE.toml`: run a scene and write its outputs (with checkpoints and resuming:
//! run/checkpoint.rs).

mod checkpoint;
mod state;

use super::{default_out, execute, exit_code, load, print_files, resolve, write_outputs};
use crate::Overrides;
use crate::output::set::OutputSet;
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
    let plan = resolve(&scene, o)?;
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
