//! `sprung render SCENE.toml [--out FILE.gif|FILE.png|FILE.mp4] [--size WxH] [--fps F]
//! [--frames N] [--camera VIEW]`: draw a scene, each frame with its own springs.

use super::{Outcome, default_out, execute, load, resolve};
use crate::Overrides;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sprung_render::{CameraView, NamedView, ViewOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Frames drawn at most unless `--frames` says otherwise.
const DEFAULT_FRAMES: usize = 150;
/// Frame rate unless `--fps` says otherwise.
const DEFAULT_FPS: f64 = 25.0;
/// More particles than this on no spring are drawn as small points.
const MANY_POINTS: usize = 500;
/// At most this many particles on no spring get trails.
const FEW_POINTS: usize = 50;

/// The arguments of `sprung render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output file: .gif (animation), .png (last frame) or .mp4 (video, needs ffmpeg);
    /// default out/<scene name>/<scene name>.gif.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Image size in pixels, WIDTHxHEIGHT (default 640x480).
    #[arg(long)]
    pub size: Option<String>,
    /// Frames a second of the animation (default 25; a GIF keeps 1/100 s steps).
    #[arg(long, allow_negative_numbers = true)]
    pub fps: Option<f64>,
    /// Draw at most this many frames, spread evenly over the run (default 150).
    #[arg(long)]
    pub frames: Option<usize>,
    /// Camera: front, side, top, iso, or a position and target `px,py,pz:tx,ty,tz` (metres).
    #[arg(long, allow_hyphen_values = true)]
    pub camera: Option<String>,
}

/// What kind of file to write.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Gif,
    Png,
    Mp4,
}

/// Parses `--size WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad =
        || format!("--size '{s}': expected WIDTHxHEIGHT in pixels, each 16 to 8192 (e.g. 640x480)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (16..=8192).contains(v))
    };
    match (side(w), side(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(bad()),
    }
}

/// Parses `--camera`: a named view or `px,py,pz:tx,ty,tz`.
pub fn parse_camera(s: &str) -> Result<CameraView, String> {
    if let Some(v) = NamedView::from_name(s.trim()) {
        return Ok(CameraView::Named(v));
    }
    let bad = |why: &str| {
        format!(
            "--camera '{s}': {why}; expected one of {} or a position and target px,py,pz:tx,ty,tz (metres)",
            NamedView::NAMES.join(", ")
        )
    };
    let Some((eye, target)) = s.split_once(':') else {
        return Err(bad("not a view name"));
    };
    let point = |p: &str| -> Result<[f64; 3], String> {
        let v: Vec<f64> = p
            .split(',')
            .map(|c| c.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad(&format!("'{p}' is not three numbers")))?;
        match v[..] {
            [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
            [_, _, _] => Err(bad(&format!("'{p}' is not three finite numbers"))),
            _ => Err(bad(&format!("'{p}' is not three numbers"))),
        }
    };
    let (eye, target) = (point(eye)?, point(target)?);
    if eye == target {
        return Err(bad("the position and the target are the same point"));
    }
    Ok(CameraView::LookAt { eye, target })
}

/// Particles on no spring, of `n`.
fn free_particles(o: &Outcome) -> usize {
    let mut on = vec![false; o.rec.n];
    for e in &o.topology.edges {
        for &p in e {
            if let Some(s) = on.get_mut(p as usize) {
                *s = true;
            }
        }
    }
    on.iter().filter(|s| !**s).count()
}

/// Whether every recorded position lies close to one horizontal plane (a disc or orbits):
/// its height range is under 5 % of its horizontal extent.
fn flat_horizontal(frames: &[sprung_render::Frame]) -> bool {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in frames.iter().flat_map(|f| &f.positions) {
        if p.iter().all(|c| c.is_finite()) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let flat = (hi[0] - lo[0]).max(hi[2] - lo[2]);
    flat > 0.0 && hi[1] - lo[1] < 0.05 * flat
}

/// The view a scene gets unless `--camera` says otherwise, from what it contains: discs
/// and orbits (no springs, flat in y) are seen from above, with small points when there
/// are many; few free particles get trails (paths, orbits); many particles on springs
/// with no faces (hair) are drawn as lines only.
pub fn scene_view(o: &Outcome, frames: &[sprung_render::Frame], opts: &mut ViewOptions) {
    let free = free_particles(o);
    let all_free = free == o.rec.n && o.topology.edges.is_empty();
    if all_free && flat_horizontal(frames) {
        opts.camera = CameraView::Named(NamedView::Top);
    }
    if all_free && free > MANY_POINTS {
        opts.point_px = Some(1.0);
    }
    // Many particles all on springs and no faces (hair, bundles of ropes): the strands are
    // the picture, so they are drawn as lines without discs.
    if free == 0 && o.rec.n > MANY_POINTS && o.topology.triangles.is_empty() {
        opts.point_px = Some(0.0);
    }
    if free > 0 && free <= FEW_POINTS {
        opts.trail_frames = frames.len();
    }
}

/// The banner of a run that stopped early.
pub fn blow_up_banner(o: &Outcome) -> Option<String> {
    o.rec
        .error
        .as_ref()
        .map(|_| format!("blew up at t = {:.3} s", o.rec.steps as f64 * o.dt))
}

/// A progress bar over `n` frames drawn; hidden when `quiet` (and, by indicatif, when
/// stderr is not a terminal).
pub fn frame_bar(n: usize, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("drawing [{bar:40.cyan/blue}] {pos}/{len} frames eta {eta}")
    {
        b.set_style(style.progress_chars("=> "));
    }
    b
}

pub fn run(a: &RenderArgs, quiet: bool) -> Result<ExitCode, String> {
    let scene = load(&a.scene)?;
    let out = a.out.clone().map_or_else(
        || default_out(&scene).map(|d| d.join(format!("{}.gif", scene.name))),
        Ok,
    )?;
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let kind = match ext.as_deref() {
        Some("gif") => Kind::Gif,
        Some("png") => Kind::Png,
        Some("mp4") => Kind::Mp4,
        _ => {
            return Err(format!(
                "--out {}: the file must end in .gif (animation) or .png (last frame), or .mp4 (video, needs ffmpeg)",
                out.display()
            ));
        }
    };
    let ffmpeg = if kind == Kind::Mp4 {
        Some(sprung_render::find_ffmpeg().ok_or_else(|| {
            format!(
                "--out {}: writing .mp4 needs ffmpeg, which is not on the PATH; install it (Debian/Ubuntu: apt-get install ffmpeg) or write a .gif",
                out.display()
            )
        })?)
    } else {
        None
    };
    let (width, height) = match &a.size {
        Some(s) => parse_size(s)?,
        None => (640, 480),
    };
    let fps = a.fps.unwrap_or(DEFAULT_FPS);
    if !(fps.is_finite() && (1.0..=100.0).contains(&fps)) {
        return Err(format!(
            "--fps {fps}: the frame rate must be between 1 and 100 frames a second"
        ));
    }
    let max_frames = a.frames.unwrap_or(DEFAULT_FRAMES);
    if max_frames == 0 {
        return Err("--frames must be at least 1".into());
    }
    let camera = a.camera.as_deref().map(parse_camera).transpose()?;
    let plan = resolve(&scene, &a.overrides)?;
    let outcome = execute(&scene, &plan, quiet)?;
    let frames = outcome.frames();
    let mut opts = ViewOptions {
        width,
        height,
        title: Some(format!("{} ({})", scene.name, outcome.integrator)),
        frame_delay_cs: (100.0 / fps).round().max(2.0) as u16,
        max_frames,
        banner: blow_up_banner(&outcome),
        ..Default::default()
    };
    scene_view(&outcome, &frames, &mut opts);
    if let Some(c) = camera {
        opts.camera = c;
    }
    let topos = outcome.rec.timeline.views();
    let drawn = if kind == Kind::Png {
        let last = frames.len().saturating_sub(1);
        sprung_render::render_png_of(&out, &topos, &frames, last, &opts)
            .map(|()| usize::from(!frames.is_empty()))
    } else {
        let n = sprung_render::gif_frame_count(frames.len(), max_frames);
        let bar = frame_bar(n, quiet);
        let mut tick = |done: usize, _: usize| bar.set_position(done as u64);
        let r = match &ffmpeg {
            Some(ff) => {
                sprung_render::render_video(&out, ff, &topos, &frames, &opts, fps, &mut tick)
            }
            None => sprung_render::render_gif_timed(&out, &topos, &frames, &opts, &mut tick),
        };
        bar.finish_and_clear();
        r
    };
    let drawn = drawn.map_err(|e| e.to_string())?;
    report(&out, drawn, &outcome);
    if let Some(e) = &outcome.rec.error {
        eprintln!("warning: the run stopped early: {e}");
    }
    Ok(super::exit_code(&outcome.rec))
}

/// Prints what was written.
fn report(out: &Path, drawn: usize, o: &Outcome) {
    println!(
        "  wrote {} ({drawn} frame{} drawn of {} recorded, t = 0..{:.3} s)",
        out.display(),
        if drawn == 1 { "" } else { "s" },
        o.rec.frames(),
        o.rec.t.last().unwrap_or(&0.0)
    );
}
