//! `sprung lab SCENE.toml [--integrators a,b,...] [--duration T] [--out DIR]`: the
//! integrator laboratory (sprung_scene::lab): for every integrator the observed order, the
//! energy drift per second, the reversibility error and the largest stable dt beside the
//! prediction; printed as a table, written as lab.json and lab.png (an output set: whole or
//! not at all).

use super::{check_name, load};
use crate::output::{self, set::OutputSet};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sprung_scene::lab::{LabReport, LabSettings, default_integrators, parse_integrators, run_lab};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The command's arguments.
#[derive(clap::Args, Debug)]
pub struct LabArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Comma-separated integrator names (default: every one but xpbd).
    #[arg(long)]
    pub integrators: Option<String>,
    /// End time of the convergence runs, seconds (default: the scene's duration).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Output folder (default out/<scene name>/lab/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The report as JSON (non-finite numbers as null).
pub fn to_json(r: &LabReport) -> serde_json::Value {
    let rows: Vec<_> = r
        .rows
        .iter()
        .map(|row| {
            serde_json::json!({
                "integrator": row.integrator.name(),
                "expected_order": row.expected_order,
                "observed_order": finite(row.observed_order),
                "errors": row.errors.iter().map(|&(dt, e)| serde_json::json!({"dt": dt, "error": finite(e)})).collect::<Vec<_>>(),
                "energy_drift_per_second": finite(row.energy_drift_per_second),
                "energy_curve": row.energy_curve.iter().map(|&(t, e)| serde_json::json!([t, finite(e)])).collect::<Vec<_>>(),
                "reversibility_error": finite(row.reversibility_error),
                "reversal_steps": row.reversal_steps,
                "stable_dt": row.stable_dt,
                "predicted_dt": row.predicted_dt,
                "note": row.note,
            })
        })
        .collect();
    serde_json::json!({
        "scene": r.scene,
        "duration": r.duration,
        "dt": r.dt,
        "reference": r.reference,
        "omega_max": r.omega_max,
        "dt_cap": r.dt_cap,
        "integrators": rows,
    })
}

pub fn run(args: &LabArgs, quiet: bool) -> Result<ExitCode, String> {
    let scene = load(&args.scene)?;
    let integrators = match &args.integrators {
        Some(names) => parse_integrators(names).map_err(|e| format!("--integrators: {e}"))?,
        None => default_integrators(),
    };
    if let Some(d) = args.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(format!(
            "--duration must be a positive number of seconds, got {d}"
        ));
    }
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => {
            check_name(&scene.name)?;
            Path::new("out").join(&scene.name).join("lab")
        }
    };
    let mut set = OutputSet::begin(&dir)?;
    let settings = LabSettings {
        integrators,
        duration: args.duration,
        ..LabSettings::default()
    };
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::stderr())
    };
    if let Ok(style) = ProgressStyle::with_template("lab [{bar:40.cyan/blue}] {percent}% {msg}") {
        bar.set_style(style.progress_chars("=> "));
    }
    let report = run_lab(&scene, &settings, &mut |done, total, what| {
        bar.set_length(total.max(1));
        bar.set_position(done);
        bar.set_message(what.to_string());
    })?;
    bar.finish_and_clear();
    let json = set.file("lab.json");
    let value = to_json(&report);
    output::write_atomic(&json, |w| {
        serde_json::to_writer_pretty(&mut *w, &value).map_err(std::io::Error::other)?;
        writeln!(w)
    })?;
    let png = set.file("lab.png");
    let curves: Vec<_> = report
        .rows
        .iter()
        .map(|r| sprung_render::LabCurve {
            name: r.integrator.name().to_string(),
            errors: r.errors.clone(),
            energy: r.energy_curve.clone(),
            stable_dt: r.stable_dt,
            predicted_dt: r.predicted_dt,
        })
        .collect();
    sprung_render::plot_lab(
        &png,
        &format!(
            "{}: the integrator lab (T = {} s)",
            report.scene, report.duration
        ),
        &curves,
    )
    .map_err(|e| e.to_string())?;
    set.commit()?;
    print!("{}", report.table());
    for name in ["lab.json", "lab.png"] {
        println!("  wrote {}", dir.join(name).display());
    }
    Ok(ExitCode::SUCCESS)
}
