//! `sprung check SCENE.toml`: validate a scene and say what it contains.

use super::load;
use sprung::StabilityVerdict;
use std::path::Path;
use std::process::ExitCode;

pub fn run(path: &Path) -> Result<ExitCode, String> {
    let scene = load(path)?;
    // Building checks what parsing cannot (indices, the core's own rules).
    let world = scene.build::<f64>().map_err(|e| e.to_string())?;
    println!("{}: ok", path.display());
    print!("{}", scene.summary());
    if !scene.summary().ends_with('\n') {
        println!();
    }
    let (kind, dt) = (scene.simulation.integrator, scene.simulation.dt);
    match sprung::stability::check(world.model(), kind, dt) {
        None if !sprung::stability::is_explicit(kind) => {
            println!("stability: {kind} has no ω·dt limit");
        }
        None => println!("stability: no spring limits the time step"),
        Some(rep) => match rep.verdict() {
            StabilityVerdict::Stable => println!("stability: ok, {rep}"),
            StabilityVerdict::Marginal => {
                println!("stability: marginal, {rep}; {}", rep.advice());
            }
            StabilityVerdict::Unstable => {
                println!("stability: UNSTABLE, {rep}; {}", rep.advice());
                eprintln!(
                    "error: {kind} at dt = {dt} s blows up ({rep}); {}",
                    rep.advice()
                );
                return Ok(ExitCode::from(2));
            }
        },
    }
    Ok(ExitCode::SUCCESS)
}
