//! Pictures for sprung: animated GIFs and PNGs of particles and springs, and line plots.
//!
//! This crate knows nothing about the simulation: it takes plain arrays of positions,
//! edges and triangles, and plain series of numbers.

#![warn(missing_docs)]

mod camera;
mod colliders;
pub mod export;
mod frame;
mod gif_out;
mod io;
mod lab_plot;
mod plot;
mod text;
mod video;

use std::path::{Path, PathBuf};

pub use camera::{Camera, CameraView, NamedView};
pub use colliders::{ColliderShape, ColliderView};
pub use frame::render_rgba;
pub use lab_plot::{LabCurve, plot_lab};
pub use plot::{Panel, Series, plot_panels, plot_series};
pub use video::{find_ffmpeg, render_video};

/// What is drawn besides the positions: springs, cloth triangles, pinned particles, radii,
/// colliders and water. A run whose springs break gives one per change ([`TimedTopology`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Topology<'a> {
    /// Springs as pairs of particle indices, drawn as lines.
    pub edges: &'a [[u32; 2]],
    /// Rest length per edge; when given, edges are coloured by strain (blue compressed, red stretched).
    pub rest_lengths: Option<&'a [f32]>,
    /// Cloth triangles, drawn as filled, depth-shaded, semi-transparent faces under the edges.
    pub triangles: &'a [[u32; 3]],
    /// Per particle: whether it is pinned (drawn as a small dark square); empty means none.
    pub pinned: &'a [bool],
    /// Obstacles drawn as grey solids behind the bodies (moved to each frame's time); empty
    /// means none.
    pub colliders: &'a [ColliderView],
    /// Per particle: its radius in metres, drawn projected (at least a small dot); empty, or
    /// a radius of 0, means a size picked from the image and the mesh density.
    pub radii: &'a [f32],
    /// Height y of a water surface (fluid below it), drawn as a translucent blue body.
    pub water_level: Option<f32>,
}

/// A topology and the first frame it holds for: it is in force until the next one's frame.
pub type TimedTopology<'a> = (usize, Topology<'a>);

/// The topology in force at `frame` among `topos` (sorted by first frame; before the first
/// one, the first one).
pub fn topology_at<'t, 'a>(topos: &'t [TimedTopology<'a>], frame: usize) -> &'t Topology<'a> {
    let k = topos.partition_point(|(f, _)| *f <= frame);
    &topos[k.saturating_sub(1)].1
}

/// Particle positions at one instant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Simulation time of this frame in seconds.
    pub t: f64,
    /// Position of every particle (y is up).
    pub positions: Vec<[f32; 3]>,
}

/// How to draw frames: image size, overlay text, GIF timing and camera angles.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewOptions {
    /// Image width in pixels (default 640).
    pub width: u32,
    /// Image height in pixels (default 480).
    pub height: u32,
    /// Title drawn top-left, with the frame time under it.
    pub title: Option<String>,
    /// GIF delay per frame in 1/100 s (default 4).
    pub frame_delay_cs: u16,
    /// Subsample evenly to at most this many frames (default 150; 0 counts as 1).
    pub max_frames: usize,
    /// Camera azimuth about +y in degrees (default 35).
    pub azimuth_deg: f32,
    /// Camera elevation above the horizon in degrees (default 20).
    pub elevation_deg: f32,
    /// Where the camera is: fitted from `azimuth_deg`/`elevation_deg` (the default), a
    /// named view, or a given position and target.
    pub camera: CameraView,
    /// Particle disc radius in pixels for every particle, instead of their radii.
    pub point_px: Option<f32>,
    /// Frames of past positions drawn as a fading trail behind each particle on no spring
    /// (orbits); 0 draws none.
    pub trail_frames: usize,
    /// Text drawn in a red band across the last frame (e.g. "blew up at t = 1.2 s"); the
    /// camera is then fitted to the frames before the positions ran away.
    pub banner: Option<String>,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            width: 640,
            height: 480,
            title: None,
            frame_delay_cs: 4,
            max_frames: 150,
            azimuth_deg: 35.0,
            elevation_deg: 20.0,
            camera: CameraView::Fit,
            point_px: None,
            trail_frames: 0,
            banner: None,
        }
    }
}

/// Everything that can go wrong while rendering or plotting.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Reading or writing a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file that could not be written.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// An image could not be encoded or drawn (also: unusable image size).
    #[error("encoding failed: {0}")]
    Encode(String),
    /// There was no frame to render.
    #[error("no frames to render")]
    NoFrames,
    /// The topology does not fit the frames (index out of range, wrong array length).
    #[error("invalid topology: {0}")]
    InvalidTopology(String),
    /// Plot data is inconsistent (series length differs from t, no panels).
    #[error("invalid input: {0}")]
    InvalidInput(String),
}

/// Largest image side accepted by `render_gif` and `render_png` (GIF's limit is 65535).
const MAX_SIDE: u32 = 16384;

/// Renders `frames` (subsampled to at most `opts.max_frames`) into a looping GIF at `path`.
pub fn render_gif(
    path: &Path,
    topo: &Topology,
    frames: &[Frame],
    opts: &ViewOptions,
) -> Result<(), RenderError> {
    render_gif_timed(path, &[(0, *topo)], frames, opts, &mut |_, _| {}).map(|_| ())
}

/// Renders `frames` (subsampled to at most `opts.max_frames`) into a looping GIF at `path`,
/// each frame with the topology in force at it; `progress(done, total)` is called after each
/// drawn frame. Returns how many frames were drawn.
pub fn render_gif_timed(
    path: &Path,
    topos: &[TimedTopology],
    frames: &[Frame],
    opts: &ViewOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<usize, RenderError> {
    let (picked, camera) = prepare(topos, frames, opts)?;
    let bytes = gif_out::encode(topos, frames, &picked, &camera, opts, progress)?;
    io::write_atomic(path, &bytes)?;
    Ok(picked.len())
}

/// Checks the input and picks the frames to draw and the camera for them.
pub(crate) fn prepare(
    topos: &[TimedTopology],
    frames: &[Frame],
    opts: &ViewOptions,
) -> Result<(Vec<usize>, Camera), RenderError> {
    if frames.is_empty() {
        return Err(RenderError::NoFrames);
    }
    if topos.is_empty() {
        return Err(RenderError::InvalidTopology("no topology given".into()));
    }
    check_size(opts)?;
    for (i, f) in frames.iter().enumerate() {
        validate_topology(topology_at(topos, i), f.positions.len())?;
    }
    let picked = gif_out::subsample(frames.len(), opts.max_frames);
    let fit: &[Frame] = if opts.banner.is_some() {
        &frames[..camera::before_runaway(frames)]
    } else {
        frames
    };
    Ok((picked, Camera::fit(fit, opts)))
}

/// The picture of frame `i` of `frames`, with its trail, banner and topology.
pub(crate) fn draw_frame(
    topos: &[TimedTopology],
    frames: &[Frame],
    i: usize,
    last: bool,
    camera: &Camera,
    opts: &ViewOptions,
) -> Vec<u8> {
    let trail = &frames[i.saturating_sub(opts.trail_frames)..i];
    let banner = if last { opts.banner.as_deref() } else { None };
    frame::render_full(
        topology_at(topos, i),
        &frames[i],
        trail,
        banner,
        camera,
        opts,
    )
}

/// Renders one frame to a PNG at `path`, with the camera fitted to that frame.
pub fn render_png(
    path: &Path,
    topo: &Topology,
    frame: &Frame,
    opts: &ViewOptions,
) -> Result<(), RenderError> {
    render_png_of(path, &[(0, *topo)], std::slice::from_ref(frame), 0, opts)
}

/// Renders frame `index` of `frames` to a PNG at `path` with the topology in force then; the
/// camera is fitted to that frame alone, or to all frames when a trail is drawn.
pub fn render_png_of(
    path: &Path,
    topos: &[TimedTopology],
    frames: &[Frame],
    index: usize,
    opts: &ViewOptions,
) -> Result<(), RenderError> {
    let Some(frame) = frames.get(index) else {
        return Err(RenderError::NoFrames);
    };
    if topos.is_empty() {
        return Err(RenderError::InvalidTopology("no topology given".into()));
    }
    check_size(opts)?;
    validate_topology(topology_at(topos, index), frame.positions.len())?;
    let camera = if opts.trail_frames > 0 {
        Camera::fit(
            &frames[index.saturating_sub(opts.trail_frames)..=index],
            opts,
        )
    } else if opts.banner.is_some() {
        Camera::fit(&frames[..camera::before_runaway(frames)], opts)
    } else {
        Camera::fit(std::slice::from_ref(frame), opts)
    };
    let rgba = draw_frame(topos, frames, index, true, &camera, opts);
    let bytes = io::encode_png_rgba(rgba, opts.width, opts.height)?;
    io::write_atomic(path, &bytes)
}

/// Rejects image sizes that cannot be rendered or encoded.
fn check_size(opts: &ViewOptions) -> Result<(), RenderError> {
    let ok = |s: u32| (1..=MAX_SIDE).contains(&s);
    if ok(opts.width) && ok(opts.height) {
        Ok(())
    } else {
        Err(RenderError::Encode(format!(
            "image size {}x{} is not usable (each side must be 1..={MAX_SIDE})",
            opts.width, opts.height
        )))
    }
}

/// Checks that every index in `topo` refers to one of `n` particles and array lengths agree.
fn validate_topology(topo: &Topology, n: usize) -> Result<(), RenderError> {
    for (i, e) in topo.edges.iter().enumerate() {
        if let Some(&bad) = e.iter().find(|&&p| p as usize >= n) {
            return Err(RenderError::InvalidTopology(format!(
                "edge {i} = [{}, {}] refers to particle {bad}, but there are only {n} particles",
                e[0], e[1]
            )));
        }
    }
    for (i, tri) in topo.triangles.iter().enumerate() {
        if let Some(&bad) = tri.iter().find(|&&p| p as usize >= n) {
            return Err(RenderError::InvalidTopology(format!(
                "triangle {i} = [{}, {}, {}] refers to particle {bad}, but there are only {n} particles",
                tri[0], tri[1], tri[2]
            )));
        }
    }
    if let Some(rest) = topo.rest_lengths {
        if rest.len() != topo.edges.len() {
            return Err(RenderError::InvalidTopology(format!(
                "{} rest lengths given for {} edges",
                rest.len(),
                topo.edges.len()
            )));
        }
    }
    if !topo.radii.is_empty() && topo.radii.len() != n {
        return Err(RenderError::InvalidTopology(format!(
            "radii has {} entries, but there are {n} particles",
            topo.radii.len()
        )));
    }
    if !topo.pinned.is_empty() && topo.pinned.len() != n {
        return Err(RenderError::InvalidTopology(format!(
            "pinned has {} entries, but there are {n} particles",
            topo.pinned.len()
        )));
    }
    Ok(())
}

/// How many of `recorded` frames an animation with `max_frames` draws (evenly spread, the
/// first and last included).
pub fn gif_frame_count(recorded: usize, max_frames: usize) -> usize {
    gif_out::subsample(recorded, max_frames).len()
}
