//! `sprung run SCENE.toml`: run a scene and write its outputs.

use super::{default_out, execute, load, print_files, resolve, write_outputs};
use crate::Overrides;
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
    let outcome = execute(&scene, &plan, quiet)?;
    let dir = out.unwrap_or_else(|| default_out(&scene));
    let files = write_outputs(&dir, &outcome)?;
    print!("{}", outcome.summary().table());
    print_files(&files);
    Ok(if outcome.rec.error.is_some() {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}
