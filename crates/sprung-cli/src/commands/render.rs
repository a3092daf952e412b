//! `sprung render SCENE.toml [--out FILE.gif|FILE.png]`: draw a scene.

use super::{default_out, execute, load, resolve};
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
    let out = match out {
        Some(o) => o,
        None => default_out(&scene)?.join(format!("{}.gif", scene.name)),
    };
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("gif" | "png")) {
        return Err(format!(
            "--out {}: the file must end in .gif (animation) or .png (last frame)",
            out.display()
        ));
    }
    let plan = resolve(&scene, o)?;
    let outcome = execute(&scene, &plan, quiet)?;
    let frames = outcome.frames();
    let opts = sprung_render::ViewOptions {
        title: Some(format!("{} ({})", scene.name, outcome.integrator)),
        ..Default::default()
    };
    let topo = outcome.topology.view();
    let result = if ext.as_deref() == Some("png") {
        match frames.last() {
            Some(last) => sprung_render::render_png(&out, &topo, last, &opts),
            None => Err(sprung_render::RenderError::NoFrames),
        }
    } else {
        sprung_render::render_gif(&out, &topo, &frames, &opts)
    };
    result.map_err(|e| e.to_string())?;
    println!(
        "  wrote {} ({} frames, t = 0..{:.3} s)",
        out.display(),
        frames.len(),
        outcome.rec.t.last().unwrap_or(&0.0)
    );
    if let Some(e) = &outcome.rec.error {
        eprintln!("warning: the run stopped early: {e}");
    }
    Ok(super::exit_code(&outcome.rec))
}
