//! `sprung demo`: the embedded demo scene, its outputs and demo.gif.

use super::{execute, exit_code, print_files, resolve, write_outputs};
use crate::Overrides;
use crate::output::set::OutputSet;
use sprung_scene::{EMBEDDED_DEMO, Scene};
use std::path::PathBuf;
use std::process::ExitCode;

pub fn run(out: Option<PathBuf>, quiet: bool) -> Result<ExitCode, String> {
    let scene = Scene::from_str(EMBEDDED_DEMO, "demo.toml").map_err(|e| e.to_string())?;
    let plan = resolve(&scene, &Overrides::default())?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join("demo"));
    let mut set = OutputSet::begin(&dir)?;
    let outcome = execute(&scene, &plan, quiet)?;
    let mut files = write_outputs(&mut set, &outcome)?;
    let gif = set.file("demo.gif");
    let opts = sprung_render::ViewOptions {
        title: Some("sprung demo: cloth pinned at two corners".into()),
        ..Default::default()
    };
    let topos = outcome.rec.timeline.views();
    let frames = outcome.frames();
    let bar = super::render::frame_bar(
        sprung_render::gif_frame_count(frames.len(), opts.max_frames),
        quiet,
    );
    let mut tick = |done: usize, _: usize| bar.set_position(done as u64);
    let drawn = sprung_render::render_gif_timed(&gif, &topos, &frames, &opts, &mut tick);
    bar.finish_and_clear();
    drawn.map_err(|e| e.to_string())?;
    files.push(set.final_path("demo.gif"));
    set.commit()?;
    print!("{}", outcome.summary().table());
    print_files(&files);
    Ok(exit_code(&outcome.rec))
}
