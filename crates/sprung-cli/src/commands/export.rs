//! `sprung export SCENE.toml --format obj-pc2|obj-seq|ply-seq --out DIR`: run a scene and
//! write its surface for Blender and other tools.
//!
//! - `obj-pc2`: `<scene>.obj` (the first frame: the model's triangles as faces, every spring
//!   not on a triangle edge as a line, vertices in particle order) and `<scene>.pc2`, a point
//!   cache of every recorded frame for Blender's Mesh Cache modifier. One topology for the
//!   whole run, so a scene whose springs can break is refused (use a sequence).
//! - `obj-seq`, `ply-seq`: `frame_00000.obj` (or `.ply`, binary little-endian) and so on, one
//!   file per recorded frame, each with the springs and triangles of its own frame.

use super::{default_out, execute, load, resolve};
use crate::Overrides;
use sprung_render::export::{self, PlyFormat};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The formats `--format` takes.
pub const FORMATS: [&str; 3] = ["obj-pc2", "obj-seq", "ply-seq"];

/// The arguments of `sprung export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// obj-pc2 (one OBJ and a PC2 point cache), obj-seq or ply-seq (one file per frame).
    #[arg(long)]
    pub format: String,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output folder (default out/<scene name>/export/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// What `--format` asked for.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Format {
    ObjPc2,
    ObjSeq,
    PlySeq,
}

fn format(name: &str) -> Result<Format, String> {
    match name {
        "obj-pc2" => Ok(Format::ObjPc2),
        "obj-seq" => Ok(Format::ObjSeq),
        "ply-seq" => Ok(Format::PlySeq),
        _ => Err(format!(
            "--format: unknown format '{name}'; expected one of: {}",
            FORMATS.join(", ")
        )),
    }
}

/// Whether some spring of the scene can break (then its topology can change during a run).
fn can_break(scene: &sprung_scene::Scene) -> Result<bool, String> {
    let world = scene.build::<f64>().map_err(|e| e.to_string())?;
    Ok(world.model().springs.limits.iter().any(|l| l.can_break()))
}

/// The name of frame `k`'s file of a sequence.
pub fn frame_name(k: usize, ext: &str) -> String {
    format!("frame_{k:05}.{ext}")
}

/// Removes `frame_NNNNN.ext` files of an earlier, longer export: those numbered `from` on.
fn remove_stale_frames(dir: &Path, ext: &str, from: usize) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(num) = name
            .strip_prefix("frame_")
            .and_then(|s| s.strip_suffix(&format!(".{ext}")))
        else {
            continue;
        };
        if num.len() >= 5
            && num.bytes().all(|b| b.is_ascii_digit())
            && num.parse::<usize>().is_ok_and(|k| k >= from)
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

pub fn run(a: &ExportArgs, quiet: bool) -> Result<ExitCode, String> {
    let scene = load(&a.scene)?;
    let fmt = format(&a.format)?;
    if fmt == Format::ObjPc2 && can_break(&scene)? {
        return Err(format!(
            "--format obj-pc2: scene '{}' has springs that can break (break_strain), so its springs and triangles can change during the run, and a PC2 point cache needs one fixed topology; use --format obj-seq (or ply-seq), one file per frame",
            scene.name
        ));
    }
    let plan = resolve(&scene, &a.overrides)?;
    let outcome = execute(&scene, &plan, quiet)?;
    let dir = a
        .out
        .clone()
        .map_or_else(|| default_out(&scene).map(|d| d.join("export")), Ok)?;
    let rec = &outcome.rec;
    let frames: Vec<Vec<[f32; 3]>> = (0..rec.frames()).map(|f| rec.frame_positions(f)).collect();
    if frames.is_empty() {
        return Err("the run recorded no frame".into());
    }
    let timeline = &rec.timeline;
    let topo_at = |f: usize| timeline.at(f).unwrap_or(&outcome.topology);
    let comment = |f: usize| {
        format!(
            "sprung export of scene '{}' ({}, dt = {} s)\nframe {f}, t = {} s",
            scene.name, outcome.integrator, outcome.dt, rec.t[f]
        )
    };
    let err = |e: sprung_render::RenderError| e.to_string();
    let mut written = Vec::new();
    match fmt {
        Format::ObjPc2 => {
            let t = topo_at(0);
            let lines = export::loose_edges(&t.edges, &t.triangles);
            let obj = dir.join(format!("{}.obj", scene.name));
            export::write_obj(&obj, &comment(0), &frames[0], &t.triangles, &lines).map_err(err)?;
            let pc2 = dir.join(format!("{}.pc2", scene.name));
            let views: Vec<&[[f32; 3]]> = frames.iter().map(Vec::as_slice).collect();
            export::write_pc2(&pc2, &views, 0.0, 1.0).map_err(err)?;
            println!(
                "  wrote {} ({} vertices, {} faces, {} lines)",
                obj.display(),
                rec.n,
                t.triangles.len(),
                lines.len()
            );
            written.push(pc2);
        }
        Format::ObjSeq | Format::PlySeq => {
            let ext = if fmt == Format::ObjSeq { "obj" } else { "ply" };
            for (f, pos) in frames.iter().enumerate() {
                let t = topo_at(f);
                let lines = export::loose_edges(&t.edges, &t.triangles);
                let path = dir.join(frame_name(f, ext));
                if fmt == Format::ObjSeq {
                    export::write_obj(&path, &comment(f), pos, &t.triangles, &lines)
                } else {
                    export::write_ply(
                        &path,
                        PlyFormat::BinaryLittleEndian,
                        &comment(f),
                        pos,
                        &t.triangles,
                        &lines,
                    )
                }
                .map_err(err)?;
            }
            remove_stale_frames(&dir, ext, frames.len());
            written.push(dir.join(format!("frame_*.{ext}")));
        }
    }
    let every = plan.record_every as f64 * outcome.dt;
    for w in &written {
        println!(
            "  wrote {} ({} frames, one every {every} s: {:.4} frames a second)",
            w.display(),
            frames.len(),
            1.0 / every
        );
    }
    if let Some(e) = &rec.error {
        eprintln!("warning: the run stopped early; exported the frames before it: {e}");
        return Ok(ExitCode::from(2));
    }
    Ok(ExitCode::SUCCESS)
}
