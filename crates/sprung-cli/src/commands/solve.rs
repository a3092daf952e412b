//! `sprung solve SCENE.toml [--method damped|newton|both] [--tol N] [--max-iterations N]
//! [--out DIR]`: the rest state of a pinned structure (sprung::statics, physics.md §8) by
//! critical damping, by Newton's method, or both; a table, and summary.json,
//! rest_positions.npz and rest.png in DIR (default out/solve/<scene name>/), written as one
//! output set. A method that does not converge within the cap exits with status 2 and says
//! the residual it reached (the set is still written, saying so).

use super::{check_name, load};
use crate::output::{self, npz, set::OutputSet};
use sprung::statics::{StaticResult, StaticSettings};
use sprung_scene::solve::{SolveReport, parse_methods, solve_scene};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The command's arguments.
#[derive(clap::Args, Debug)]
pub struct SolveArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// damped (explicit steps, critical damping), newton (Newton's method on the potential
    /// energy) or both.
    #[arg(long, default_value = "both")]
    pub method: String,
    /// Stop when the largest net force on a free particle is at most this, newtons.
    #[arg(long, default_value_t = 1e-6, allow_negative_numbers = true)]
    pub tol: f64,
    /// At most this many Newton iterations or damped steps (default 200 and 1,000,000).
    #[arg(long)]
    pub max_iterations: Option<u64>,
    /// Output folder (default out/solve/<scene name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn row_json(r: &StaticResult) -> serde_json::Value {
    serde_json::json!({
        "method": r.method.name(),
        "converged": r.converged,
        "iterations": r.iterations,
        "linear_iterations": r.linear_iterations,
        "residual": r.residual,
        "residual_particle": r.residual_particle,
        "frictionless_residual": r.frictionless_residual,
        "potential_energy": r.potential_energy,
        "dt": r.dt,
        "wall_seconds": r.wall_seconds,
        "positions": format!("rest_positions.npz:{}", r.method.name()),
    })
}

/// The report as JSON (summary.json).
pub fn to_json(r: &SolveReport) -> serde_json::Value {
    serde_json::json!({
        "scene": r.scene,
        "tolerance": r.tolerance,
        "residual": "the largest net force on a free particle at rest, N (less what a touched collider takes)",
        "converged": r.converged(),
        "methods": r.rows.iter().map(row_json).collect::<Vec<_>>(),
        "refused": r.refused.iter().map(|(m, why)| serde_json::json!({"method": m.name(), "reason": why})).collect::<Vec<_>>(),
        "max_difference": r.max_difference,
        "held_by_friction": r.held_by_friction.map(|(m, f)| serde_json::json!({"method": m.name(), "frictionless_residual": f})),
    })
}

pub fn run(args: &SolveArgs, _quiet: bool) -> Result<ExitCode, String> {
    let scene = load(&args.scene)?;
    let methods = parse_methods(&args.method).map_err(|e| format!("--method: {e}"))?;
    let settings = StaticSettings {
        tolerance: args.tol,
        max_iterations: args.max_iterations,
    };
    settings.validate().map_err(|e| {
        let e = e.to_string();
        e.replace("solve tolerance", "--tol")
            .replace("solve max_iterations", "--max-iterations")
    })?;
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => {
            check_name(&scene.name)?;
            Path::new("out").join("solve").join(&scene.name)
        }
    };
    let mut set = OutputSet::begin(&dir)?;
    let report = solve_scene(&scene, &methods, &settings)?;

    let json = set.file("summary.json");
    let value = to_json(&report);
    output::write_atomic(&json, |w| {
        serde_json::to_writer_pretty(&mut *w, &value).map_err(std::io::Error::other)?;
        writeln!(w)
    })?;
    let n = report.rows.first().map_or(0, |r| r.positions.len());
    let flat: Vec<Vec<f64>> = report
        .rows
        .iter()
        .map(|r| r.positions.iter().flatten().copied().collect())
        .collect();
    let npz_path = set.file("rest_positions.npz");
    output::write_atomic(&npz_path, |w| {
        let arrays: Vec<npz::Array> = report
            .rows
            .iter()
            .zip(&flat)
            .map(|(r, data)| npz::Array {
                name: r.method.name(),
                shape: vec![n, 3],
                data,
                dtype: npz::Dtype::F64,
            })
            .collect();
        let mut buf = std::io::Cursor::new(Vec::new());
        npz::write_npz(&mut buf, &arrays)?;
        w.write_all(buf.get_ref())
    })?;
    let mut wrote = vec!["summary.json", "rest_positions.npz"];
    if let Some(best) = report
        .rows
        .iter()
        .find(|r| r.converged)
        .or(report.rows.first())
    {
        let world = scene.build::<f64>().map_err(|e| e.to_string())?;
        let topology = crate::draw::topology(&world, world.model().springs.len());
        let frame = sprung_render::Frame {
            t: 0.0,
            positions: best.positions.iter().map(|p| p.map(|c| c as f32)).collect(),
        };
        let opts = sprung_render::ViewOptions {
            title: Some(format!(
                "{}: rest state ({})",
                scene.name,
                best.method.name()
            )),
            ..Default::default()
        };
        sprung_render::render_png(&set.file("rest.png"), &topology.view(), &frame, &opts)
            .map_err(|e| e.to_string())?;
        wrote.push("rest.png");
    }
    set.commit()?;
    print!("{}", report.table());
    for name in wrote {
        println!("  wrote {}", dir.join(name).display());
    }
    if let Some(failure) = report.failure() {
        eprintln!("error: {failure}");
        return Ok(ExitCode::from(2));
    }
    Ok(ExitCode::SUCCESS)
}
