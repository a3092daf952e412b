//! `sprung check SCENE.toml`: validate a scene and say what it contains.

use super::load;
use std::path::Path;
use std::process::ExitCode;

pub fn run(path: &Path) -> Result<ExitCode, String> {
    let scene = load(path)?;
    // Building checks what parsing cannot (indices, the core's own rules).
    scene.build::<f64>().map_err(|e| e.to_string())?;
    println!("{}: ok", path.display());
    print!("{}", scene.summary());
    if !scene.summary().ends_with('\n') {
        println!();
    }
    Ok(ExitCode::SUCCESS)
}
