//! GIF encoding with one global palette shared by all frames (no flicker, deterministic).

use std::borrow::Cow;

use crate::{Camera, Frame, RenderError, TimedTopology, ViewOptions, draw_frame};

/// How many frames are sampled to build the palette.
const PALETTE_SAMPLE_FRAMES: usize = 6;
/// At most this many pixels feed the palette quantiser.
const PALETTE_SAMPLE_PIXELS: usize = 2_000_000;
/// NeuQuant speed (1 = best quality, 30 = fastest).
const QUANT_SPEED: i32 = 10;

/// Indices of at most `max` frames out of `n`, evenly spread, first and last included.
pub(crate) fn subsample(n: usize, max: usize) -> Vec<usize> {
    let m = max.max(1);
    if n <= m {
        return (0..n).collect();
    }
    if m == 1 {
        return vec![0];
    }
    let mut out: Vec<usize> = (0..m)
        .map(|k| ((k as f64) * ((n - 1) as f64) / ((m - 1) as f64)).round() as usize)
        .map(|i| i.min(n - 1))
        .collect();
    out.dedup();
    out
}

/// Maps colours to the nearest palette entry, caching by 6 bits per channel.
struct Mapper {
    palette: Vec<[u8; 3]>,
    cache: Vec<u16>,
}

impl Mapper {
    /// A mapper for a packed `[r, g, b, ...]` palette.
    fn new(packed: &[u8]) -> Mapper {
        let palette: Vec<[u8; 3]> = packed.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Mapper {
            palette,
            cache: vec![u16::MAX; 1 << 18],
        }
    }

    /// Palette index nearest to an RGB colour.
    fn index(&mut self, r: u8, g: u8, b: u8) -> u8 {
        let key = (usize::from(r >> 2) << 12) | (usize::from(g >> 2) << 6) | usize::from(b >> 2);
        let cached = self.cache[key];
        if cached != u16::MAX {
            return cached as u8;
        }
        let q = [(r & 0xFC) | 2, (g & 0xFC) | 2, (b & 0xFC) | 2].map(i32::from);
        let mut best = (i32::MAX, 0usize);
        for (i, c) in self.palette.iter().enumerate() {
            let d: i32 = (0..3).map(|k| (i32::from(c[k]) - q[k]).pow(2)).sum();
            if d < best.0 {
                best = (d, i);
            }
        }
        let idx = best.1.min(255) as u16;
        self.cache[key] = idx;
        idx as u8
    }
}

/// Builds a palette from a few evenly spread frames.
fn build_palette(
    topos: &[TimedTopology],
    frames: &[Frame],
    picked: &[usize],
    camera: &Camera,
    opts: &ViewOptions,
) -> Vec<u8> {
    let samples = subsample(picked.len(), PALETTE_SAMPLE_FRAMES);
    let per_frame = opts.width as usize * opts.height as usize;
    let total = per_frame * samples.len();
    let stride = total.div_ceil(PALETTE_SAMPLE_PIXELS).max(1);
    let mut pixels: Vec<u8> = Vec::with_capacity(total / stride * 4 + 4);
    let mut k = 0usize;
    for &s in &samples {
        let last = s + 1 == picked.len();
        let rgba = draw_frame(topos, frames, picked[s], last, camera, opts);
        for px in rgba.chunks_exact(4) {
            if k % stride == 0 {
                pixels.extend_from_slice(px);
            }
            k += 1;
        }
    }
    let n = pixels.len() / 4;
    if n == 0 {
        return vec![0, 0, 0, 255, 255, 255];
    }
    let width = n.min(4096);
    let height = n / width;
    pixels.truncate(width * height * 4);
    // width <= 4096 and height <= PALETTE_SAMPLE_PIXELS / 1 / width + 1, both fit u16.
    let (Ok(w16), Ok(h16)) = (u16::try_from(width), u16::try_from(height)) else {
        return vec![0, 0, 0, 255, 255, 255];
    };
    let quantised = gif::Frame::from_rgba_speed(w16, h16, &mut pixels, QUANT_SPEED);
    match quantised.palette {
        Some(p) if p.len() >= 3 => p,
        _ => vec![0, 0, 0, 255, 255, 255],
    }
}

/// Renders the `picked` frames and encodes them as an infinitely looping GIF; a banner's last
/// frame is held for two seconds.
pub(crate) fn encode(
    topos: &[TimedTopology],
    frames: &[Frame],
    picked: &[usize],
    camera: &Camera,
    opts: &ViewOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<u8>, RenderError> {
    let (Ok(w), Ok(h)) = (u16::try_from(opts.width), u16::try_from(opts.height)) else {
        return Err(RenderError::Encode(format!(
            "GIF size {}x{} exceeds 65535",
            opts.width, opts.height
        )));
    };
    let enc_err = |e: gif::EncodingError| RenderError::Encode(e.to_string());
    let palette = build_palette(topos, frames, picked, camera, opts);
    let mut mapper = Mapper::new(&palette);
    let mut out = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut out, w, h, &palette).map_err(enc_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(enc_err)?;
        for (k, &i) in picked.iter().enumerate() {
            let last = k + 1 == picked.len();
            let rgba = draw_frame(topos, frames, i, last, camera, opts);
            let indices: Vec<u8> = rgba
                .chunks_exact(4)
                .map(|p| mapper.index(p[0], p[1], p[2]))
                .collect();
            let frame = gif::Frame {
                width: w,
                height: h,
                delay: if last && opts.banner.is_some() {
                    opts.frame_delay_cs.max(200)
                } else {
                    opts.frame_delay_cs
                },
                buffer: Cow::Owned(indices),
                ..gif::Frame::default()
            };
            encoder.write_frame(&frame).map_err(enc_err)?;
            progress(k + 1, picked.len());
        }
        encoder.into_inner().map_err(enc_err)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsample_spreads_evenly() {
        assert_eq!(subsample(5, 150), vec![0, 1, 2, 3, 4]);
        assert_eq!(subsample(11, 3), vec![0, 5, 10]);
        assert_eq!(subsample(10, 1), vec![0]);
        assert_eq!(subsample(10, 0), vec![0]);
        let s = subsample(1000, 150);
        assert_eq!(s.len(), 150);
        assert_eq!((s[0], s[149]), (0, 999));
    }

    #[test]
    fn mapper_finds_nearest() {
        let mut m = Mapper::new(&[0, 0, 0, 255, 255, 255, 250, 0, 0]);
        assert_eq!(m.index(10, 10, 10), 0);
        assert_eq!(m.index(240, 250, 240), 1);
        assert_eq!(m.index(200, 30, 20), 2);
    }
}
