//! Video through ffmpeg: frames are drawn here and piped to `ffmpeg` as raw RGBA, which
//! encodes them as H.264 in an MP4 file (written beside the target, then renamed).

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::{Frame, RenderError, TimedTopology, ViewOptions, draw_frame, prepare};

/// The `ffmpeg` executable on the `PATH`, as `which ffmpeg` finds it, if there is one.
pub fn find_ffmpeg() -> Option<PathBuf> {
    find_on_path("ffmpeg")
}

/// The first executable file called `name` in a folder of the `PATH`.
pub(crate) fn find_on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}

/// Renders `frames` (subsampled to at most `opts.max_frames`) into an H.264 MP4 at `path`
/// at `fps` frames a second with the `ffmpeg` at `ffmpeg`; odd image sides are padded by
/// one pixel (H.264 needs even ones). `progress(done, total)` is called after each frame.
/// Returns how many frames were drawn.
pub fn render_video(
    path: &Path,
    ffmpeg: &Path,
    topos: &[TimedTopology],
    frames: &[Frame],
    opts: &ViewOptions,
    fps: f64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<usize, RenderError> {
    if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
        return Err(RenderError::InvalidInput(format!(
            "frame rate {fps} is not usable (allowed: more than 0, at most 1000 frames a second)"
        )));
    }
    let (picked, camera) = prepare(topos, frames, opts)?;
    let (tmp, _) = crate::io::temp_path(path)?;
    let io_err = |source| RenderError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut child = Command::new(ffmpeg)
        .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
        .args(["-f", "rawvideo", "-pix_fmt", "rgba"])
        .args(["-s", &format!("{}x{}", opts.width, opts.height)])
        .args(["-framerate", &format!("{fps}"), "-i", "pipe:0"])
        .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        .args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "20"])
        .args([
            "-threads",
            "1",
            "-fflags",
            "+bitexact",
            "-flags:v",
            "+bitexact",
        ])
        .args(["-map_metadata", "-1", "-f", "mp4"])
        .arg(&tmp)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| RenderError::Encode(format!("cannot start {}: {e}", ffmpeg.display())))?;
    let mut stderr = child.stderr.take();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(e) = stderr.as_mut() {
            let _ = e.read_to_string(&mut s);
        }
        s
    });
    let mut written = Ok(());
    if let Some(mut stdin) = child.stdin.take() {
        for (k, &i) in picked.iter().enumerate() {
            let rgba = draw_frame(topos, frames, i, k + 1 == picked.len(), &camera, opts);
            if let Err(e) = stdin.write_all(&rgba) {
                written = Err(e);
                break;
            }
            progress(k + 1, picked.len());
        }
    }
    let status = child.wait().map_err(io_err);
    let messages = reader.join().unwrap_or_default();
    let fail = |why: String| {
        let _ = std::fs::remove_file(&tmp);
        let said = messages.trim();
        Err(RenderError::Encode(if said.is_empty() {
            why
        } else {
            format!("{why}; ffmpeg said: {said}")
        }))
    };
    match status {
        Err(e) => return fail(e.to_string()),
        Ok(s) if !s.success() => return fail(format!("ffmpeg exited with {s}")),
        Ok(_) => {}
    }
    if let Err(e) = written {
        return fail(format!("sending frames to ffmpeg: {e}"));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(e)
    })?;
    Ok(picked.len())
}
