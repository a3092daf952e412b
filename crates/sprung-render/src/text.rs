//! Text drawing that works around plotters clipping glyphs which reach left of their origin.
//!
//! plotters rasterises each glyph into a canvas starting at the glyph origin, so a glyph with
//! a negative left side bearing (DejaVu Sans "J") loses its hook. Such characters are drawn
//! with the monospace face, whose glyphs stay right of the origin.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::RenderError;

/// Turns a plotters error into `RenderError::Encode`.
fn draw_err<E: std::fmt::Display>(e: E) -> RenderError {
    RenderError::Encode(format!("drawing text: {e}"))
}

/// Characters that the sans-serif face draws clipped.
const CLIPPED: &[char] = &['J'];

/// Splits `text` into runs, each flagged with whether it needs the monospace face.
fn runs(text: &str) -> Vec<(&str, bool)> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut mono = false;
    for (i, c) in text.char_indices() {
        let m = CLIPPED.contains(&c);
        if m != mono && i > start {
            out.push((&text[start..i], mono));
            start = i;
        }
        if i == start {
            mono = m;
        }
    }
    if start < text.len() {
        out.push((&text[start..], mono));
    }
    out
}

/// The style for a run.
fn font(size: f64, mono: bool, colour: RGBColor) -> TextStyle<'static> {
    let family = if mono { "monospace" } else { "sans-serif" };
    (family, size).into_font().color(&colour)
}

/// Width in pixels of `text` drawn at `size` by [`draw_text`]; 0 when no font is available.
pub(crate) fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
) -> u32 {
    runs(text)
        .iter()
        .map(|(s, mono)| {
            area.estimate_text_size(s, &font(size, *mono, BLACK))
                .map_or(0, |d| d.0)
        })
        .sum()
}

/// Draws `text` with its top-left corner at `pos`; returns whether every run was drawn.
pub(crate) fn draw_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
    colour: RGBColor,
    pos: (i32, i32),
) -> bool {
    let mut x = pos.0;
    let mut ok = true;
    for (s, mono) in runs(text) {
        let f = font(size, mono, colour);
        ok &= area.draw_text(s, &f, (x, pos.1)).is_ok();
        x += area.estimate_text_size(s, &f).map_or(0, |d| d.0 as i32);
    }
    ok
}

/// Draws `text` centred at the top of `area` and returns the area below it.
pub(crate) fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
) -> DrawingArea<DB, Shift> {
    let w = area.dim_in_pixel().0 as i32;
    let tw = text_width(area, text, size) as i32;
    let pad = (size * 0.3) as i32;
    draw_text(area, text, size, RGBColor(20, 20, 20), ((w - tw) / 2, pad));
    area.clone().split_vertically((size * 1.3) as i32 + pad).1
}

/// Draws `text` reading bottom to top, centred on `(cx, cy)` of `area`.
pub(crate) fn draw_vertical_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
    cx: i32,
    cy: i32,
) -> Result<(), RenderError>
where
    DB::ErrorType: 'static,
{
    let (tw, th) = (text_width(area, text, size) + 4, size as u32 + 4);
    if tw > 4096 || th > 1024 {
        return Ok(());
    }
    let mut buf = vec![255u8; tw as usize * th as usize * 3];
    {
        let tmp = BitMapBackend::with_buffer(&mut buf, (tw, th)).into_drawing_area();
        draw_text(&tmp, text, size, RGBColor(0, 0, 0), (2, 2));
        tmp.present().map_err(draw_err)?;
    }
    let (x0, y0) = (cx - th as i32 / 2, cy + tw as i32 / 2);
    for ty in 0..th as usize {
        for tx in 0..tw as usize {
            let i = (ty * tw as usize + tx) * 3;
            let c = RGBColor(buf[i], buf[i + 1], buf[i + 2]);
            if c != WHITE {
                area.draw_pixel((x0 + ty as i32, y0 - tx as i32), &c)
                    .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::runs;

    #[test]
    fn splits_clipped_characters_into_their_own_runs() {
        assert_eq!(
            runs("energy [J]"),
            vec![("energy [", false), ("J", true), ("]", false)]
        );
        assert_eq!(runs("JJa"), vec![("JJ", true), ("a", false)]);
        assert_eq!(runs(""), Vec::<(&str, bool)>::new());
        assert_eq!(runs("t = 1 s"), vec![("t = 1 s", false)]);
    }
}
