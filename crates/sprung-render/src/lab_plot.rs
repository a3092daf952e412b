//! The integrator lab's one-page picture (lab.png): the observed convergence (error against
//! dt, log–log), the relative energy error along the finest run, and the largest stable dt
//! found beside the predicted one, as bars (log scale).

use std::path::Path;

use plotters::prelude::*;

use crate::RenderError;

/// One integrator's measurements, as the lab gives them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabCurve {
    /// The integrator's name (legend).
    pub name: String,
    /// (dt, error) pairs; non-finite errors are left out.
    pub errors: Vec<(f64, f64)>,
    /// (t, relative energy error) along the finest run.
    pub energy: Vec<(f64, f64)>,
    /// The largest stable dt found, seconds (`None`: none found below the cap).
    pub stable_dt: Option<f64>,
    /// The predicted largest stable dt, seconds, if any.
    pub predicted_dt: Option<f64>,
}

const SIZE: (u32, u32) = (1500, 520);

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

fn err<E: std::fmt::Display>(e: E) -> RenderError {
    RenderError::Encode(format!("drawing the lab plot: {e}"))
}

/// A positive log range over the finite positive values (1..10 when there are none).
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return 1.0..10.0;
    }
    if lo == hi {
        return lo / 2.0..hi * 2.0;
    }
    lo / 1.5..hi * 1.5
}

fn lin_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.05)
        .max(1e-300)
        .max(hi.abs().max(lo.abs()) * 1e-12);
    lo - pad..hi + pad
}

/// Writes the lab's page to `path` (PNG), whole or not at all.
pub fn plot_lab(path: &Path, title: &str, curves: &[LabCurve]) -> Result<(), RenderError> {
    if curves.is_empty() {
        return Err(RenderError::InvalidInput(
            "plot_lab needs at least one integrator".into(),
        ));
    }
    let mut rgb = vec![255u8; SIZE.0 as usize * SIZE.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let panels = root.split_evenly((1, 3));
        order_panel(&panels[0], curves)?;
        energy_panel(&panels[1], curves)?;
        stability_panel(&panels[2], curves)?;
        root.present().map_err(err)?;
    }
    let png = crate::io::encode_png_rgb(&rgb, SIZE.0, SIZE.1)?;
    crate::io::write_atomic(path, &png)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn order_panel(area: &Area, curves: &[LabCurve]) -> Result<(), RenderError> {
    let pts = || curves.iter().flat_map(|c| c.errors.iter());
    let x = log_range(pts().map(|p| p.0));
    let y = log_range(pts().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption("convergence: error against dt", ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(x.log_scale(), y.log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("dt [s]")
        .y_desc("error")
        .x_labels(4)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .light_line_style(WHITE)
        .draw()
        .map_err(err)?;
    for (i, c) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let p: Vec<(f64, f64)> = c
            .errors
            .iter()
            .copied()
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
            .collect();
        chart
            .draw_series(LineSeries::new(p.clone(), colour.stroke_width(2)))
            .map_err(err)?
            .label(c.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(3))
            });
        chart
            .draw_series(p.into_iter().map(|q| Circle::new(q, 3, colour.filled())))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(RGBColor(200, 200, 200))
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    Ok(())
}

fn energy_panel(area: &Area, curves: &[LabCurve]) -> Result<(), RenderError> {
    let pts = || curves.iter().flat_map(|c| c.energy.iter());
    let x = lin_range(pts().map(|p| p.0));
    let y = lin_range(pts().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption("energy error (E − E₀)/scale, finest dt", ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(x, y.clone())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .light_line_style(WHITE)
        .draw()
        .map_err(err)?;
    for (i, c) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let p: Vec<(f64, f64)> = c
            .energy
            .iter()
            .copied()
            .filter(|p| p.1.is_finite() && y.contains(&p.1))
            .collect();
        chart
            .draw_series(LineSeries::new(p, colour.stroke_width(2)))
            .map_err(err)?;
    }
    Ok(())
}

fn stability_panel(area: &Area, curves: &[LabCurve]) -> Result<(), RenderError> {
    let y = log_range(
        curves
            .iter()
            .flat_map(|c| [c.stable_dt, c.predicted_dt])
            .flatten(),
    );
    let n = curves.len();
    let mut chart = ChartBuilder::on(area)
        .caption(
            "largest stable dt: found (bar), predicted (line)",
            ("sans-serif", 17),
        )
        .margin(8)
        .x_label_area_size(20)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..n as f64, y.clone().log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc("dt [s]")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .light_line_style(WHITE)
        .draw()
        .map_err(err)?;
    for (i, c) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let x0 = i as f64 + 0.15;
        if let Some(d) = c.stable_dt.filter(|d| *d > 0.0) {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y.start), (x0 + 0.7, d)],
                    colour.filled(),
                )))
                .map_err(err)?;
        }
        // The name, upwards from the foot of the bar.
        let font = ("sans-serif", 13)
            .into_font()
            .transform(FontTransform::Rotate270)
            .color(&RGBColor(20, 20, 20));
        chart
            .draw_series(std::iter::once(Text::new(
                c.name.clone(),
                (x0 + 0.2, y.start * 1.15),
                font,
            )))
            .map_err(err)?;
        if let Some(p) = c.predicted_dt {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x0 - 0.05, p), (x0 + 0.75, p)],
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
        }
    }
    Ok(())
}
