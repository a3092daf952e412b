//! Pictures for sprung: animated GIFs and PNGs of particles and springs, and line plots.
//!
//! This crate knows nothing about the simulation: it takes plain arrays of positions,
//! edges and triangles, and plain series of numbers.

#![warn(missing_docs)]

mod camera;
mod colliders;
mod frame;
mod gif_out;
mod io;
mod plot;
mod text;

use std::path::{Path, PathBuf};

pub use camera::Camera;
pub use colliders::{ColliderShape, ColliderView};
pub use frame::render_rgba;
pub use plot::{Panel, Series, plot_panels, plot_series};

/// What stays the same across frames: springs, cloth triangles and pinned particles.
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
    if frames.is_empty() {
        return Err(RenderError::NoFrames);
    }
    check_size(opts)?;
    for f in frames {
        validate_topology(topo, f.positions.len())?;
    }
    let picked = gif_out::subsample(frames.len(), opts.max_frames);
    let camera = Camera::fit(frames, opts);
    let bytes = gif_out::encode(topo, frames, &picked, &camera, opts)?;
    io::write_atomic(path, &bytes)
}

/// Renders one frame to a PNG at `path`, with the camera fitted to that frame.
pub fn render_png(
    path: &Path,
    topo: &Topology,
    frame: &Frame,
    opts: &ViewOptions,
) -> Result<(), RenderError> {
    check_size(opts)?;
    validate_topology(topo, frame.positions.len())?;
    let camera = Camera::fit(std::slice::from_ref(frame), opts);
    let rgba = render_rgba(topo, frame, &camera, opts);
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
    if !topo.pinned.is_empty() && topo.pinned.len() != n {
        return Err(RenderError::InvalidTopology(format!(
            "pinned has {} entries, but there are {n} particles",
            topo.pinned.len()
        )));
    }
    Ok(())
}
