//! `sprung compare SCENE.toml --integrators a,b,c`: the same scene with several
//! integrators, side by side: energy drift, largest energy error, wall time, and where the
//! scene has a closed-form solution, the position error at the end.

use super::{Outcome, default_out, energy_series, execute, load, resolve};
use crate::Overrides;
use crate::output::set::OutputSet;
use sprung::IntegratorKind;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn position_error(scene: &sprung_scene::Scene, o: &Outcome) -> Option<f64> {
    let analytic = scene.analytic()?;
    let rec = &o.rec;
    let last = rec.frames().checked_sub(1)?;
    let t = rec.t[last];
    let n = rec.n;
    let mut worst: f64 = 0.0;
    let mut any = false;
    for i in 0..n {
        let p0 = [
            rec.positions[3 * i],
            rec.positions[3 * i + 1],
            rec.positions[3 * i + 2],
        ];
        let v0 = [
            rec.velocities[3 * i],
            rec.velocities[3 * i + 1],
            rec.velocities[3 * i + 2],
        ];
        if let Some(exact) = analytic.position(i, p0, v0, t) {
            let b = last * n * 3 + 3 * i;
            let got = &rec.positions[b..b + 3];
            let e = ((got[0] - exact[0]).powi(2)
                + (got[1] - exact[1]).powi(2)
                + (got[2] - exact[2]).powi(2))
            .sqrt();
            worst = worst.max(e);
            any = true;
        }
    }
    any.then_some(worst)
}

pub fn run(
    path: &Path,
    names: &str,
    o: &Overrides,
    out: Option<PathBuf>,
    quiet: bool,
) -> Result<ExitCode, String> {
    let scene = load(path)?;
    let mut kinds = Vec::new();
    for name in names.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        kinds.push(IntegratorKind::from_name(name).map_err(|e| format!("--integrators: {e}"))?);
    }
    if kinds.is_empty() {
        return Err(format!(
            "--integrators: name at least one of: {}",
            IntegratorKind::names().join(", ")
        ));
    }
    let dir = match out {
        Some(d) => d,
        None => default_out(&scene)?,
    };
    // Locked and checked writable before anything runs; compare.png appears whole or not at all.
    let mut set = OutputSet::begin(&dir)?;
    let has_analytic = scene.analytic().is_some();
    let mut panels = Vec::new();
    println!(
        "{:<18} {:>13} {:>13} {:>10} {:>14}  status",
        "integrator",
        "energy drift",
        "max |error|",
        "wall s",
        if has_analytic {
            "position err m"
        } else {
            "position err"
        },
    );
    let mut unstable = false;
    let mut refused = Vec::new();
    for kind in kinds {
        let mut over = o.clone();
        over.integrator = Some(kind);
        // An integrator the scene cannot run (the stability check refuses an explicit one
        // on stiff springs) is a row of its own; the others still run.
        let run = resolve(&scene, &over).and_then(|plan| execute(&scene, &plan, quiet));
        let outcome = match run {
            Ok(outcome) => outcome,
            Err(e) => {
                println!(
                    "{:<18} {:>13} {:>13} {:>10} {:>14}  refused",
                    kind.name(),
                    "-",
                    "-",
                    "-",
                    "-"
                );
                refused.push(format!("{}: {e}", kind.name()));
                continue;
            }
        };
        let stats = outcome.rec.energy_stats();
        let pos =
            position_error(&scene, &outcome).map_or("n/a".to_string(), |e| format!("{e:.3e}"));
        let interrupted = outcome.rec.interrupted;
        let status = match &outcome.rec.error {
            Some(_) => {
                unstable = true;
                "blew up".to_string()
            }
            None if interrupted.is_some() => "interrupted".to_string(),
            None if outcome.rec.growth.is_some() => "energy grew".to_string(),
            None => "ok".to_string(),
        };
        println!(
            "{:<18} {:>+13.3e} {:>13.3e} {:>10.3} {:>14}  {}",
            kind.name(),
            stats.drift,
            stats.max_error,
            outcome.rec.wall_seconds,
            pos,
            status
        );
        let (t, series) = energy_series(&outcome.rec);
        panels.push(sprung_render::Panel {
            title: kind.name().to_string(),
            t,
            series,
        });
        if let Some(sig) = interrupted {
            eprintln!(
                "interrupted by {}: no compare.png",
                crate::interrupt::name(sig)
            );
            return Ok(ExitCode::from(crate::interrupt::exit_status(sig)));
        }
    }
    for why in &refused {
        eprintln!("refused: {why}");
    }
    if panels.is_empty() {
        return Err("no integrator ran: no compare.png".to_string());
    }
    let png = set.file("compare.png");
    sprung_render::plot_panels(
        &png,
        &format!("{}: energy by integrator", scene.name),
        &panels,
    )
    .map_err(|e| e.to_string())?;
    let png = set.final_path("compare.png");
    set.commit()?;
    println!("  wrote {}", png.display());
    Ok(if unstable || !refused.is_empty() {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}
