//! Line plots of series against time (energy.png) and side-by-side panels (compare.png).

use std::ops::Range;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::RenderError;
use crate::text::{draw_text, draw_vertical_label, titled};

/// One named curve; `values[i]` belongs to `t[i]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// One value per time sample.
    pub values: Vec<f64>,
}

/// One panel of `plot_panels`: its own title, time axis and series.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Panel {
    /// Panel title (e.g. the integrator's name).
    pub title: String,
    /// Time samples in seconds.
    pub t: Vec<f64>,
    /// Curves, each as long as `t`.
    pub series: Vec<Series>,
}

/// Size of `plot_series` pictures.
const SERIES_SIZE: (u32, u32) = (900, 500);
/// Height of `plot_panels` pictures.
const PANEL_HEIGHT: u32 = 500;

/// Line colours, cycled (Tableau 10).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Turns any plotters error into `RenderError::Encode`.
fn draw_err<E: std::fmt::Display>(e: E) -> RenderError {
    RenderError::Encode(format!("drawing plot: {e}"))
}

/// Checks that every series has exactly one value per time sample.
fn check_lengths(where_: &str, t: &[f64], series: &[Series]) -> Result<(), RenderError> {
    for s in series {
        if s.values.len() != t.len() {
            return Err(RenderError::InvalidInput(format!(
                "{where_}series '{}' has {} values but t has {} samples",
                s.name,
                s.values.len(),
                t.len()
            )));
        }
    }
    Ok(())
}

/// A plottable range covering the finite values, padded; degenerate or empty input still works.
fn padded_range(values: impl Iterator<Item = f64>, pad_frac: f64) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return 0.0..1.0;
    }
    // Keep clear of the ends of f64 so spans and ticks stay finite.
    let (lo, hi) = (lo.max(-1e300), hi.min(1e300));
    let span = hi - lo;
    if span <= hi.abs().max(lo.abs()) * 1e-12 || span == 0.0 {
        let rel = lo.abs() * 0.05;
        let pad = if rel > 1e-300 { rel } else { 1.0 };
        return (lo - pad)..(hi + pad);
    }
    (lo - span * pad_frac)..(hi + span * pad_frac)
}

/// Axis tick text: plain decimals for ordinary magnitudes, scientific otherwise.
fn fmt_tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Finite `(t, value)` points of a series as polylines clipped to the plotted ranges: a
/// line leaving the panel is cut where it crosses the border and resumes where it comes
/// back; non-finite samples break the line.
fn segments(t: &[f64], values: &[f64], xr: &Range<f64>, yr: &Range<f64>) -> Vec<Vec<(f64, f64)>> {
    let inside =
        |p: (f64, f64)| xr.start <= p.0 && p.0 <= xr.end && yr.start <= p.1 && p.1 <= yr.end;
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    let mut prev: Option<(f64, f64)> = None;
    for (&x, &y) in t.iter().zip(values) {
        if !(x.is_finite() && y.is_finite()) {
            prev = None;
            out.push(Vec::new());
            continue;
        }
        let p = (x, y);
        match prev {
            None => {
                if inside(p) {
                    out.push(vec![p]);
                }
            }
            Some(q) => {
                if let Some((a, b)) = clip(q, p, xr, yr) {
                    let last = out.last_mut().filter(|s| s.last() == Some(&a));
                    match last {
                        Some(seg) => seg.push(b),
                        None => out.push(vec![a, b]),
                    }
                }
            }
        }
        prev = Some(p);
    }
    out.retain(|s| !s.is_empty());
    out
}

/// The part of the segment `a`–`b` inside the rectangle `xr` × `yr` (Liang–Barsky), if any.
fn clip(
    a: (f64, f64),
    b: (f64, f64),
    xr: &Range<f64>,
    yr: &Range<f64>,
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - xr.start),
        (dx, xr.end - a.0),
        (-dy, a.1 - yr.start),
        (dy, yr.end - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if !r.is_finite() {
                return None;
            }
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Supersampling factor: plots are drawn this much larger, then averaged down (anti-aliasing).
const SS: u32 = 2;

/// A pixel size scaled for the supersampled canvas.
fn px(v: u32) -> u32 {
    v * SS
}

/// A font size scaled for the supersampled canvas.
fn pt(v: f64) -> f64 {
    v * f64::from(SS)
}

/// Names of all series in order of first appearance; a name's position picks its colour.
fn legend_names<'a>(lists: impl Iterator<Item = &'a [Series]>) -> Vec<&'a str> {
    let mut names: Vec<&str> = Vec::new();
    for s in lists.flatten() {
        if !names.contains(&s.name.as_str()) {
            names.push(&s.name);
        }
    }
    names
}

/// Colour of the series called `name`.
fn colour_of(names: &[&str], name: &str) -> RGBColor {
    let i = names.iter().position(|n| *n == name).unwrap_or(0);
    COLOURS[i % COLOURS.len()]
}

/// Draws one chart (no legend) into `area`.
#[allow(clippy::too_many_arguments)]
fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: Option<&str>,
    names: &[&str],
    t: &[f64],
    series: &[Series],
    x: Range<f64>,
    y: Range<f64>,
) -> Result<(), RenderError>
where
    DB::ErrorType: 'static,
{
    let area = match caption {
        Some(c) => titled(area, c, pt(18.0)),
        None => area.clone(),
    };
    let area = &area;
    let mut chart = ChartBuilder::on(area)
        .margin(px(10))
        .x_label_area_size(px(40))
        .y_label_area_size(px(62))
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .x_label_formatter(&fmt_tick)
        .y_label_formatter(&fmt_tick)
        .label_style(("sans-serif", pt(13.0)))
        .axis_desc_style(("sans-serif", pt(15.0)))
        .bold_line_style(RGBColor(228, 228, 228).stroke_width(SS))
        .light_line_style(WHITE)
        .axis_style(RGBColor(90, 90, 90).stroke_width(SS))
        .draw()
        .map_err(draw_err)?;
    // plotters clips some glyphs of rotated text ("J"), so the y label is drawn by hand.
    let (_, ys) = chart.plotting_area().get_pixel_range();
    let base = area.get_base_pixel();
    let cy = (ys.start + ys.end) / 2 - base.1;
    draw_vertical_label(
        area,
        "energy [J]",
        pt(15.0),
        px(10) as i32 + px(9) as i32,
        cy,
    )?;
    for s in series {
        let colour = colour_of(names, &s.name);
        for seg in segments(t, &s.values, &x, &y) {
            if seg.len() == 1 {
                let dot = seg
                    .into_iter()
                    .map(|p| Circle::new(p, px(2), colour.filled()));
                chart.draw_series(dot).map_err(draw_err)?;
            } else {
                let line = LineSeries::new(seg, colour.stroke_width(px(2)));
                chart.draw_series(line).map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

/// Draws a legend column: a coloured line and the name for every series.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    names: &[&str],
) -> Result<(), RenderError>
where
    DB::ErrorType: 'static,
{
    for (i, name) in names.iter().enumerate() {
        let y = (px(40) + px(24) * i as u32) as i32;
        let x0 = px(6) as i32;
        let colour = COLOURS[i % COLOURS.len()];
        area.draw(&PathElement::new(
            vec![(x0, y), (x0 + px(24) as i32, y)],
            colour.stroke_width(px(3)),
        ))
        .map_err(draw_err)?;
        let size = pt(14.0);
        draw_text(
            area,
            name,
            size,
            RGBColor(30, 30, 30),
            (x0 + px(32) as i32, y - size as i32 / 2),
        );
    }
    Ok(())
}

/// Width of the legend column for these names, in final pixels.
fn legend_width(names: &[&str]) -> u32 {
    if names.is_empty() {
        return 0;
    }
    let longest = names.iter().map(|n| n.chars().count()).max().unwrap_or(0) as u32;
    (50 + 8 * longest).clamp(100, 260)
}

/// Draws a supersampled figure of final size `size` with `draw`, then writes it as a PNG at `path`.
fn write_plot(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), RenderError>,
) -> Result<(), RenderError> {
    let big = (px(size.0), px(size.1));
    let mut rgb = vec![255u8; big.0 as usize * big.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, big).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    let small = downsample(&rgb, big.0 as usize, big.1 as usize);
    let png = crate::io::encode_png_rgb(&small, size.0, size.1)?;
    crate::io::write_atomic(path, &png)
}

/// Averages `SS` x `SS` blocks of an RGB image.
fn downsample(rgb: &[u8], w: usize, h: usize) -> Vec<u8> {
    let ss = SS as usize;
    let (sw, sh) = (w / ss, h / ss);
    let mut out = vec![0u8; sw * sh * 3];
    for y in 0..sh {
        for x in 0..sw {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..ss {
                    for dx in 0..ss {
                        sum += u32::from(rgb[((y * ss + dy) * w + x * ss + dx) * 3 + c]);
                    }
                }
                out[(y * sw + x) * 3 + c] = ((sum + (ss * ss / 2) as u32) / (ss * ss) as u32) as u8;
            }
        }
    }
    out
}

/// Finite values of `series` at finite times.
fn values_at_finite_t<'a>(t: &'a [f64], series: &'a [Series]) -> impl Iterator<Item = f64> + 'a {
    series.iter().flat_map(move |s| {
        t.iter()
            .zip(&s.values)
            .filter(|p| p.0.is_finite())
            .map(|p| *p.1)
    })
}

/// Line plot of several series against t (energy.png): title, axis labels "t \[s\]" and
/// "energy \[J\]", a legend, 900x500.
pub fn plot_series(
    path: &Path,
    title: &str,
    t: &[f64],
    series: &[Series],
) -> Result<(), RenderError> {
    check_lengths("", t, series)?;
    let x = padded_range(t.iter().copied(), 0.0);
    let y = padded_range(values_at_finite_t(t, series), 0.05);
    let names = legend_names(std::iter::once(series));
    write_plot(path, SERIES_SIZE, |root| {
        let body = titled(root, title, pt(22.0));
        let split = body
            .dim_in_pixel()
            .0
            .saturating_sub(px(legend_width(&names)));
        let (chart_area, legend_area) = body.split_horizontally(split);
        draw_chart(&chart_area, None, &names, t, series, x, y)?;
        draw_legend(&legend_area, &names)
    })
}

/// Several panels side by side (compare.png), sharing the time axis; each panel has its own
/// y range (one integrator's blow-up does not flatten the others' curves).
pub fn plot_panels(path: &Path, title: &str, panels: &[Panel]) -> Result<(), RenderError> {
    if panels.is_empty() {
        return Err(RenderError::InvalidInput(
            "plot_panels needs at least one panel".into(),
        ));
    }
    for p in panels {
        check_lengths(&format!("panel '{}': ", p.title), &p.t, &p.series)?;
    }
    let x = padded_range(panels.iter().flat_map(|p| p.t.iter().copied()), 0.0);
    let names = legend_names(panels.iter().map(|p| p.series.as_slice()));
    // At most three panels a row, so six integrators read as a 2 × 3 grid.
    let count = panels.len().min(16);
    let cols = count.min(3);
    let rows = count.div_ceil(cols);
    let lw = legend_width(&names);
    let width = (420 * cols as u32 + lw).clamp(900, 6400);
    let height = (PANEL_HEIGHT * rows as u32).min(6400);
    write_plot(path, (width, height), |root| {
        let body = titled(root, title, pt(22.0));
        let split = body.dim_in_pixel().0.saturating_sub(px(lw));
        let (charts, legend_area) = body.split_horizontally(split);
        let areas = charts.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(panels) {
            draw_chart(
                area,
                Some(&p.title),
                &names,
                &p.t,
                &p.series,
                x.clone(),
                padded_range(values_at_finite_t(&p.t, &p.series), 0.05),
            )?;
        }
        draw_legend(&legend_area, &names)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_cut_at_the_panel_border() {
        let (xr, yr) = (0.0..10.0, 0.0..1.0);
        // Up through the top at t = 1.5, back in at t = 3.5.
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let v = [0.0, 0.5, 1.5, 1.5, 0.5, 0.5];
        let segs = segments(&t, &v, &xr, &yr);
        assert_eq!(
            segs,
            vec![
                vec![(0.0, 0.0), (1.0, 0.5), (1.5, 1.0)],
                vec![(3.5, 1.0), (4.0, 0.5), (5.0, 0.5)]
            ]
        );
        // Every point drawn lies inside the panel, even for values far outside.
        let v = [0.0, 1e200, -1e200, 0.2, f64::NAN, 0.3];
        for s in segments(&t, &v, &xr, &yr) {
            for p in s {
                assert!(xr.contains(&p.0) && (0.0..=1.0).contains(&p.1), "{p:?}");
            }
        }
        assert_eq!(clip((0.0, 2.0), (5.0, 3.0), &xr, &yr), None);
    }
}
