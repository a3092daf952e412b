//! `sprung run SCENE.toml`: run a scene and write its outputs.

use super::{default_out, execute, exit_code, load, print_files, resolve, write_outputs};
use crate::Overrides;
use crate::output::set::OutputSet;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn run(
    path: &Path,
    o: &Overrides,
    out: Option<PathBuf>,
    quiet: bool,
) -> Result<ExitCode, String> {
    let scene = load(path)?;
    let plan = resolve(&scene, o)?;
    let dir = match out {
        Some(d) => d,
        None => default_out(&scene)?,
    };
    // Locked and checked writable before the simulation starts.
    let mut set = OutputSet::begin(&dir)?;
    let outcome = execute(&scene, &plan, quiet)?;
    let files = write_outputs(&mut set, &outcome)?;
    set.commit()?;
    print!("{}", outcome.summary().table());
    print_files(&files);
    Ok(exit_code(&outcome.rec))
}
