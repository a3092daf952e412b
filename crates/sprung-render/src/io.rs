//! Whole-or-nothing file writing and PNG encoding.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::RenderError;

/// Distinguishes temporary files of concurrent writes from one process.
static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Wraps an I/O error with the path it concerns.
fn io_err(path: &Path, source: std::io::Error) -> RenderError {
    RenderError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` via a temporary file in the same directory and a rename,
/// so the file is either written whole or left untouched; creates missing parent directories.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    write_atomic_with(path, &mut |w: &mut dyn Write| {
        w.write_all(bytes).map_err(|e| io_err(path, e))
    })
}

/// Encodes straight (non-premultiplied) opaque RGBA pixels as a PNG.
pub(crate) fn encode_png_rgba(
    rgba: Vec<u8>,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, RenderError> {
    let size = tiny_skia::IntSize::from_wh(width, height)
        .ok_or_else(|| RenderError::Encode(format!("bad image size {width}x{height}")))?;
    let pixmap = tiny_skia::Pixmap::from_vec(rgba, size)
        .ok_or_else(|| RenderError::Encode("pixel buffer does not match image size".into()))?;
    pixmap
        .encode_png()
        .map_err(|e| RenderError::Encode(e.to_string()))
}

/// Encodes RGB pixels (as plotters draws them) as a PNG.
pub(crate) fn encode_png_rgb(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, RenderError> {
    let mut rgba = Vec::with_capacity(rgb.len() / 3 * 4);
    for px in rgb.chunks_exact(3) {
        rgba.extend_from_slice(&[px[0], px[1], px[2], 255]);
    }
    encode_png_rgba(rgba, width, height)
}

/// Streams a file to `path` through `write` into a temporary file in the same directory,
/// then renames it, so the file is either written whole or left untouched; creates missing
/// parent directories. Nothing is left behind when `write` fails.
pub(crate) fn write_atomic_with(
    path: &Path,
    write: &mut dyn FnMut(&mut dyn Write) -> Result<(), RenderError>,
) -> Result<(), RenderError> {
    let (tmp, _) = temp_path(path)?;
    let result = (|| {
        let f = std::fs::File::create(&tmp).map_err(|e| io_err(path, e))?;
        let mut bw = std::io::BufWriter::new(f);
        write(&mut bw)?;
        let f = bw.into_inner().map_err(|e| io_err(path, e.into_error()))?;
        f.sync_all().map_err(|e| io_err(path, e))?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A temporary file name beside `path` (`.<name>.tmp-<pid>-<n>`), creating the directory;
/// also returns the directory.
pub(crate) fn temp_path(path: &Path) -> Result<(PathBuf, PathBuf), RenderError> {
    let name = path.file_name().ok_or_else(|| {
        io_err(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
    let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    Ok((dir.join(tmp_name), dir))
}
