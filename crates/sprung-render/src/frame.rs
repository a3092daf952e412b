//! Rasterising one frame: background, ground grid, cloth faces, springs and particles.

use plotters::prelude::*;
use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

use crate::text::draw_text;
use crate::{Camera, Frame, Topology, ViewOptions};

/// Strain at which edge colours saturate (10 %).
const STRAIN_SATURATION: f32 = 0.10;
/// Edge colour at rest.
const NEUTRAL: [f32; 3] = [115.0, 115.0, 122.0];
/// Edge colour when fully compressed.
const COMPRESSED: [f32; 3] = [25.0, 85.0, 235.0];
/// Edge colour when fully stretched.
const STRETCHED: [f32; 3] = [225.0, 35.0, 25.0];
/// Edge colour when no rest lengths are known.
const PLAIN_EDGE: [f32; 3] = [65.0, 75.0, 95.0];
/// Cloth face colour before shading.
const CLOTH: [f32; 3] = [150.0, 196.0, 168.0];

/// Something drawn in the depth-sorted pass.
enum Item {
    /// Spring between two projected points, with its colour.
    Edge([f32; 2], [f32; 2], [f32; 3], f32),
    /// Particle at a projected point: disc radius in pixels, depth, `true` when pinned.
    Particle([f32; 2], f32, f32, bool),
}

/// Linear interpolation between two colours.
fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t)
}

/// A paint of the given colour and opacity (0..=255), anti-aliased.
fn paint(c: [f32; 3], alpha: f32) -> Paint<'static> {
    let mut p = Paint::default();
    let ch = |v: f32| v.round().clamp(0.0, 255.0) as u8;
    p.set_color_rgba8(ch(c[0]), ch(c[1]), ch(c[2]), ch(alpha));
    p.anti_alias = true;
    p
}

/// Colour of an edge of world length `len` and rest length `rest` (blue..grey..red).
fn strain_colour(len: f32, rest: Option<f32>) -> [f32; 3] {
    match rest {
        Some(r) if r > 0.0 && r.is_finite() && len.is_finite() => {
            let s = ((len / r - 1.0) / STRAIN_SATURATION).clamp(-1.0, 1.0);
            if s < 0.0 {
                mix(NEUTRAL, COMPRESSED, -s)
            } else {
                mix(NEUTRAL, STRETCHED, s)
            }
        }
        Some(_) => NEUTRAL,
        None => PLAIN_EDGE,
    }
}

/// Whether a projected point is close enough to the image to be drawn safely.
fn on_canvas(p: [f32; 3], w: f32, h: f32) -> bool {
    let slack = 4.0 * w.max(h);
    p[0] > -slack && p[0] < w + slack && p[1] > -slack && p[1] < h + slack
}

/// Renders one frame to straight RGBA bytes (`opts.width * opts.height * 4`); never panics,
/// skipping non-finite particles and any edge or triangle whose indices are out of range.
pub fn render_rgba(topo: &Topology, frame: &Frame, camera: &Camera, opts: &ViewOptions) -> Vec<u8> {
    render_full(topo, frame, &[], None, camera, opts)
}

/// [`render_rgba`] with the frames before it drawn as trails behind the particles on no
/// spring, and an optional banner across the bottom.
pub(crate) fn render_full(
    topo: &Topology,
    frame: &Frame,
    trail: &[Frame],
    banner: Option<&str>,
    camera: &Camera,
    opts: &ViewOptions,
) -> Vec<u8> {
    let Some(mut pm) = Pixmap::new(opts.width, opts.height) else {
        return Vec::new();
    };
    let (w, h) = (opts.width as f32, opts.height as f32);
    draw_background(&mut pm);
    draw_grid(&mut pm, camera);

    let proj: Vec<Option<[f32; 3]>> = frame
        .positions
        .iter()
        .map(|&p| {
            camera
                .project(p, opts.width, opts.height)
                .filter(|q| on_canvas(*q, w, h))
        })
        .collect();
    let get = |i: u32| proj.get(i as usize).copied().flatten();
    let (near, far) = camera.depth_range();
    let span = (far - near).max(f32::MIN_POSITIVE);
    // 0 at the nearest possible depth, 1 at the farthest.
    let depth01 = |z: f32| ((z - near) / span).clamp(0.0, 1.0);
    let mid = (near + far) / 2.0;
    let scale = |z: f32| (mid / z).clamp(0.5, 2.0);

    crate::colliders::draw(&mut pm, topo, frame, camera, &depth01);
    if let Some(level) = topo.water_level {
        draw_water(&mut pm, level, camera, false);
    }
    if !trail.is_empty() {
        draw_trails(&mut pm, topo, frame, trail, camera);
    }
    draw_triangles(&mut pm, topo, frame, camera, &get, &depth01);

    let mut items: Vec<(f32, usize, Item)> = Vec::with_capacity(topo.edges.len() + proj.len());
    for (i, e) in topo.edges.iter().enumerate() {
        let (Some(a), Some(b)) = (get(e[0]), get(e[1])) else {
            continue;
        };
        let (pa, pb) = (
            frame.positions[e[0] as usize],
            frame.positions[e[1] as usize],
        );
        let len = [0, 1, 2]
            .map(|k| pa[k] - pb[k])
            .iter()
            .map(|d| d * d)
            .sum::<f32>()
            .sqrt();
        let rest = topo
            .rest_lengths
            .map(|r| r.get(i).copied().unwrap_or(f32::NAN));
        let colour = mix(
            strain_colour(len, rest),
            [235.0, 238.0, 242.0],
            0.45 * depth01(a[2].max(b[2])),
        );
        let width = (1.6 * scale((a[2] + b[2]) / 2.0)).clamp(0.6, 3.5);
        // Key by the farther end, so both end discs are drawn over the edge.
        items.push((
            a[2].max(b[2]),
            0,
            Item::Edge([a[0], a[1]], [b[0], b[1]], colour, width),
        ));
    }
    // Discs shrink for dense meshes so that neighbours do not merge.
    let mut lens: Vec<f32> = items
        .iter()
        .filter_map(|(_, _, it)| match it {
            Item::Edge(a, b, _, _) => Some(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()),
            Item::Particle(..) => None,
        })
        .collect();
    let mut base_r = (opts.width.min(opts.height) as f32 / 160.0).clamp(1.5, 6.0);
    // In a mesh, discs stay under a fifth of the typical spring so the springs still show
    // (a soft body's contact radius can be half its spacing).
    let mut cap = f32::INFINITY;
    if !lens.is_empty() {
        let half = lens.len() / 2;
        let (_, median, _) = lens.select_nth_unstable_by(half, f32::total_cmp);
        base_r = base_r.min(*median * 0.2);
        cap = (*median * 0.18).max(1.2);
    }
    for (i, p) in proj.iter().enumerate() {
        if let Some(p) = p {
            let pinned = topo.pinned.get(i).copied().unwrap_or(false);
            let world_r = topo
                .radii
                .get(i)
                .copied()
                .filter(|r| *r > 0.0 && r.is_finite());
            let r = match (opts.point_px, world_r) {
                (Some(px), _) => px.max(0.0),
                // Drawn at its radius, but never smaller than a visible dot.
                (None, Some(wr)) => (wr * camera.pixels_per_metre(p[2], opts.width, opts.height))
                    .clamp(1.2, w.max(h))
                    .min(cap),
                (None, None) => base_r * scale(p[2]),
            };
            items.push((p[2], 1, Item::Particle([p[0], p[1]], r, p[2], pinned)));
        }
    }
    // Back to front; at equal depth edges first. Stable sort keeps the order deterministic.
    items.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));

    let transform = Transform::identity();
    for (_, _, item) in &items {
        match *item {
            Item::Edge(a, b, colour, width) => {
                let mut pb = PathBuilder::new();
                pb.move_to(a[0], a[1]);
                pb.line_to(b[0], b[1]);
                if let Some(path) = pb.finish() {
                    let stroke = Stroke {
                        width,
                        line_cap: LineCap::Round,
                        ..Stroke::default()
                    };
                    pm.stroke_path(&path, &paint(colour, 235.0), &stroke, transform, None);
                }
            }
            Item::Particle(c, r, z, pinned) => {
                let d = depth01(z);
                if pinned {
                    let s = r * 1.3 + 1.0;
                    if let Some(rect) = Rect::from_ltrb(c[0] - s, c[1] - s, c[0] + s, c[1] + s) {
                        pm.fill_rect(rect, &paint([30.0, 30.0, 34.0], 255.0), transform, None);
                    }
                } else if r < 0.8 {
                    // Too dense to show particles; the mesh says enough.
                } else if let Some(path) = PathBuilder::from_circle(c[0], c[1], r) {
                    // Nearer particles are lighter.
                    let fill = mix([170.0, 205.0, 245.0], [35.0, 60.0, 110.0], d);
                    pm.fill_path(
                        &path,
                        &paint(fill, 255.0),
                        FillRule::Winding,
                        transform,
                        None,
                    );
                    if r >= 2.0 {
                        let stroke = Stroke {
                            width: 0.8,
                            ..Stroke::default()
                        };
                        let outline = paint([20.0, 30.0, 50.0], 200.0);
                        pm.stroke_path(&path, &outline, &stroke, transform, None);
                    }
                }
            }
        }
    }

    if let Some(level) = topo.water_level {
        draw_water(&mut pm, level, camera, true);
    }
    let mut rgba = pm.take_demultiplied();
    overlay_text(&mut rgba, opts, frame.t);
    if let Some(text) = banner {
        overlay_banner(&mut rgba, opts, text);
    }
    rgba
}

/// Draws the water below y = `level` as a translucent box under the camera's bounding box:
/// the faces turned away from the camera and the surface first (`front` false), then the
/// faces turned towards it over the bodies (`front` true), so what is under water is tinted.
fn draw_water(pm: &mut Pixmap, level: f32, camera: &Camera, front: bool) {
    let (lo, hi) = camera.bounds();
    let ext = (hi[0] - lo[0])
        .max(hi[2] - lo[2])
        .max(hi[1] - lo[1])
        .max(1e-6);
    let m = 0.15 * ext;
    let (x0, x1, z0, z1) = (lo[0] - m, hi[0] + m, lo[2] - m, hi[2] + m);
    let bottom = lo[1].min(level) - m;
    let eye = camera.eye();
    let (w, h) = (pm.width(), pm.height());
    // Each face: corners and outward normal.
    let faces: [([[f32; 3]; 4], [f32; 3]); 5] = [
        (
            [
                [x0, level, z0],
                [x1, level, z0],
                [x1, level, z1],
                [x0, level, z1],
            ],
            [0.0, 1.0, 0.0],
        ),
        (
            [
                [x0, bottom, z1],
                [x1, bottom, z1],
                [x1, level, z1],
                [x0, level, z1],
            ],
            [0.0, 0.0, 1.0],
        ),
        (
            [
                [x0, bottom, z0],
                [x1, bottom, z0],
                [x1, level, z0],
                [x0, level, z0],
            ],
            [0.0, 0.0, -1.0],
        ),
        (
            [
                [x1, bottom, z0],
                [x1, bottom, z1],
                [x1, level, z1],
                [x1, level, z0],
            ],
            [1.0, 0.0, 0.0],
        ),
        (
            [
                [x0, bottom, z0],
                [x0, bottom, z1],
                [x0, level, z1],
                [x0, level, z0],
            ],
            [-1.0, 0.0, 0.0],
        ),
    ];
    for (k, (corners, n)) in faces.iter().enumerate() {
        let c = corners[0];
        let towards = (0..3).map(|i| (eye[i] - c[i]) * n[i]).sum::<f32>() > 0.0;
        // The surface is always drawn behind the bodies, as are the faces turned away.
        let late = towards && k != 0;
        if late != front {
            continue;
        }
        let pts: Option<Vec<[f32; 3]>> = corners.iter().map(|&p| camera.project(p, w, h)).collect();
        let Some(pts) = pts else { continue };
        if !pts.iter().all(|p| on_canvas(*p, w as f32, h as f32)) {
            continue;
        }
        let mut pb = PathBuilder::new();
        pb.move_to(pts[0][0], pts[0][1]);
        for p in &pts[1..] {
            pb.line_to(p[0], p[1]);
        }
        pb.close();
        if let Some(path) = pb.finish() {
            let (colour, alpha) = if k == 0 {
                ([90.0, 160.0, 220.0], 110.0)
            } else {
                ([40.0, 110.0, 190.0], 70.0)
            };
            pm.fill_path(
                &path,
                &paint(colour, alpha),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
            if k == 0 {
                let stroke = Stroke {
                    width: 1.2,
                    ..Stroke::default()
                };
                pm.stroke_path(
                    &path,
                    &paint([30.0, 90.0, 160.0], 200.0),
                    &stroke,
                    Transform::identity(),
                    None,
                );
            }
        }
    }
}

/// Draws each particle on no spring as a line through its positions in `trail` and now,
/// fading towards the oldest.
fn draw_trails(pm: &mut Pixmap, topo: &Topology, frame: &Frame, trail: &[Frame], camera: &Camera) {
    let n = frame.positions.len();
    let mut on_spring = vec![false; n];
    for e in topo.edges {
        for &p in e {
            if let Some(s) = on_spring.get_mut(p as usize) {
                *s = true;
            }
        }
    }
    let (w, h) = (pm.width(), pm.height());
    let steps = trail.len();
    // Four bands of age, each stroked once, lighter for older.
    let bands = 4usize;
    for band in 0..bands {
        let mut pb = PathBuilder::new();
        let from = steps * band / bands;
        let to = (steps * (band + 1) / bands + 1).min(steps + 1);
        for (i, on) in on_spring.iter().enumerate() {
            if *on {
                continue;
            }
            let mut pen = false;
            let past = trail[from.min(steps)..to.min(steps)]
                .iter()
                .map(|f| f.positions.get(i));
            let now = (to > steps).then(|| frame.positions.get(i));
            for p in past.chain(now) {
                match p
                    .and_then(|&p| camera.project(p, w, h))
                    .filter(|q| on_canvas(*q, w as f32, h as f32))
                {
                    Some(q) if pen => pb.line_to(q[0], q[1]),
                    Some(q) => {
                        pb.move_to(q[0], q[1]);
                        pen = true;
                    }
                    None => pen = false,
                }
            }
        }
        if let Some(path) = pb.finish() {
            let alpha = 60.0 + 150.0 * (band + 1) as f32 / bands as f32;
            let stroke = Stroke {
                width: 1.2,
                line_cap: LineCap::Round,
                ..Stroke::default()
            };
            pm.stroke_path(
                &path,
                &paint([70.0, 90.0, 140.0], alpha),
                &stroke,
                Transform::identity(),
                None,
            );
        }
    }
}

/// Draws `text` in white on a red band across the bottom of the image.
fn overlay_banner(rgba: &mut [u8], opts: &ViewOptions, text: &str) {
    let (w, h) = (opts.width, opts.height);
    if w < 40 || h < 30 || rgba.len() != w as usize * h as usize * 4 {
        return;
    }
    let size = (f64::from(h) / 18.0).clamp(10.0, 48.0);
    let band_h = ((size * 1.8) as u32).min(h);
    let start = (h - band_h) as usize * w as usize * 4;
    let band = &mut rgba[start..];
    let mut rgb: Vec<u8> = band.chunks_exact(4).flat_map(|_| [190u8, 30, 30]).collect();
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (w, band_h));
        let area = backend.into_drawing_area();
        let tw = crate::text::text_width(&area, text, size) as i32;
        let x = ((w as i32 - tw) / 2).max((size * 0.4) as i32);
        draw_text(
            &area,
            text,
            size,
            RGBColor(255, 255, 255),
            (x, (size * 0.35) as i32),
        );
        let _ = area.present();
    }
    for (dst, src) in band.chunks_exact_mut(4).zip(rgb.chunks_exact(3)) {
        dst[..3].copy_from_slice(src);
        dst[3] = 255;
    }
}

/// Fills a light vertical gradient.
fn draw_background(pm: &mut Pixmap) {
    pm.fill(Color::from_rgba8(246, 247, 250, 255));
    let h = pm.height() as f32;
    let stops = vec![
        tiny_skia::GradientStop::new(0.0, Color::from_rgba8(250, 251, 253, 255)),
        tiny_skia::GradientStop::new(1.0, Color::from_rgba8(224, 228, 235, 255)),
    ];
    let shader = tiny_skia::LinearGradient::new(
        tiny_skia::Point::from_xy(0.0, 0.0),
        tiny_skia::Point::from_xy(0.0, h),
        stops,
        tiny_skia::SpreadMode::Pad,
        Transform::identity(),
    );
    if let (Some(shader), Some(rect)) = (shader, Rect::from_xywh(0.0, 0.0, pm.width() as f32, h)) {
        let p = Paint {
            shader,
            ..Paint::default()
        };
        pm.fill_rect(rect, &p, Transform::identity(), None);
    }
}

/// A "nice" grid step (1, 2 or 5 times a power of ten) giving roughly `extent / 8`.
fn nice_step(extent: f32) -> f32 {
    let raw = (extent / 8.0).max(f32::MIN_POSITIVE);
    let mag = 10f32.powf(raw.log10().floor());
    let n = raw / mag;
    let k = if n < 1.5 {
        1.0
    } else if n < 3.5 {
        2.0
    } else if n < 7.5 {
        5.0
    } else {
        10.0
    };
    k * mag
}

/// Draws a faint grid on the plane y = lowest y of the camera's bounding box.
fn draw_grid(pm: &mut Pixmap, camera: &Camera) {
    let (lo, hi) = camera.bounds();
    let extent = (hi[0] - lo[0]).max(hi[2] - lo[2]);
    let step = nice_step(extent);
    if !(step.is_finite() && step > 0.0) {
        return;
    }
    let (w, h) = (pm.width(), pm.height());
    let cx = ((lo[0] + hi[0]) / 2.0 / step).round() * step;
    let cz = ((lo[2] + hi[2]) / 2.0 / step).round() * step;
    let n = ((extent / 2.0 / step).ceil() as i32 + 1).clamp(1, 40);
    let (a, b) = (-(n as f32) * step, n as f32 * step);
    let y = lo[1];
    let mut pb = PathBuilder::new();
    let mut line = |p: [f32; 3], q: [f32; 3]| {
        if let (Some(p), Some(q)) = (camera.project(p, w, h), camera.project(q, w, h)) {
            if on_canvas(p, w as f32, h as f32) && on_canvas(q, w as f32, h as f32) {
                pb.move_to(p[0], p[1]);
                pb.line_to(q[0], q[1]);
            }
        }
    };
    for i in -n..=n {
        let o = i as f32 * step;
        line([cx + o, y, cz + a], [cx + o, y, cz + b]);
        line([cx + a, y, cz + o], [cx + b, y, cz + o]);
    }
    if let Some(path) = pb.finish() {
        let stroke = Stroke {
            width: 1.0,
            ..Stroke::default()
        };
        let p = paint([120.0, 130.0, 150.0], 70.0);
        pm.stroke_path(&path, &p, &stroke, Transform::identity(), None);
    }
}

/// Fills cloth triangles back to front, shaded by facing and depth, semi-transparent.
fn draw_triangles(
    pm: &mut Pixmap,
    topo: &Topology,
    frame: &Frame,
    camera: &Camera,
    get: &dyn Fn(u32) -> Option<[f32; 3]>,
    depth01: &dyn Fn(f32) -> f32,
) {
    let fwd = camera.forward();
    let mut tris: Vec<(f32, [[f32; 3]; 3], [f32; 3])> = Vec::new();
    for tri in topo.triangles {
        let (Some(a), Some(b), Some(c)) = (get(tri[0]), get(tri[1]), get(tri[2])) else {
            continue;
        };
        let p = tri.map(|i| frame.positions[i as usize]);
        let u = [0, 1, 2].map(|k| p[1][k] - p[0][k]);
        let v = [0, 1, 2].map(|k| p[2][k] - p[0][k]);
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        // Two-sided lighting from the camera's direction, slightly from above.
        let facing = if len > 0.0 && len.is_finite() {
            let l = [-fwd[0], -fwd[1] + 0.6, -fwd[2]];
            let ll = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt().max(1e-6);
            ((n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / (len * ll)).abs()
        } else {
            0.5
        };
        let z = (a[2] + b[2] + c[2]) / 3.0;
        let shade = 0.55 + 0.45 * facing;
        let colour = mix(
            CLOTH.map(|v| v * shade),
            [236.0, 239.0, 244.0],
            0.5 * depth01(z),
        );
        tris.push((z, [a, b, c], colour));
    }
    tris.sort_by(|x, y| y.0.total_cmp(&x.0));
    for (_, pts, colour) in &tris {
        let mut pb = PathBuilder::new();
        pb.move_to(pts[0][0], pts[0][1]);
        pb.line_to(pts[1][0], pts[1][1]);
        pb.line_to(pts[2][0], pts[2][1]);
        pb.close();
        if let Some(path) = pb.finish() {
            let p = paint(*colour, 165.0);
            pm.fill_path(&path, &p, FillRule::Winding, Transform::identity(), None);
        }
    }
}

/// Draws the title and "t = ... s" top-left using plotters' text rendering on an RGB copy.
fn overlay_text(rgba: &mut [u8], opts: &ViewOptions, t: f64) {
    let (w, h) = (opts.width, opts.height);
    if w < 40 || h < 30 || rgba.len() != w as usize * h as usize * 4 {
        return;
    }
    let size = (f64::from(h) / 22.0).clamp(10.0, 40.0);
    // Only the band at the top that holds the text goes through plotters.
    let band_h = ((size * 3.2) as u32).min(h);
    let band = &mut rgba[..w as usize * band_h as usize * 4];
    let mut rgb: Vec<u8> = band
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (w, band_h));
        let area = backend.into_drawing_area();
        let mut y = (size * 0.4) as i32;
        let x = (size * 0.6) as i32;
        // A missing font only loses the text; the picture is still useful.
        if let Some(title) = &opts.title {
            draw_text(&area, title, size, RGBColor(25, 28, 35), (x, y));
            y += (size * 1.25) as i32;
        }
        let time = format!("t = {t:.3} s");
        draw_text(&area, &time, size * 0.85, RGBColor(60, 65, 75), (x, y));
        let _ = area.present();
    }
    for (dst, src) in band.chunks_exact_mut(4).zip(rgb.chunks_exact(3)) {
        dst[..3].copy_from_slice(src);
    }
}
