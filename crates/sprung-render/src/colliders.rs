//! Drawing colliders (planes, spheres, boxes, capsules) as shaded, semi-transparent solids
//! behind the simulated bodies, moved along their keyframes to each frame's time.

use tiny_skia::{FillRule, PathBuilder, Pixmap, Transform};

use crate::{Camera, Frame, Topology};

/// The shape of a collider to draw (world coordinates, metres, y up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColliderShape {
    /// An infinite plane, drawn as a square patch around the bodies.
    Plane {
        /// A point of the plane.
        point: [f32; 3],
        /// Its normal.
        normal: [f32; 3],
    },
    /// A ball.
    Sphere {
        /// Centre.
        center: [f32; 3],
        /// Radius.
        radius: f32,
    },
    /// A box.
    Box {
        /// Centre.
        center: [f32; 3],
        /// Half extents along its axes.
        half_extents: [f32; 3],
        /// Its axes (unit vectors) in world coordinates.
        axes: [[f32; 3]; 3],
    },
    /// All points within `radius` of the segment a–b.
    Capsule {
        /// One end of the axis.
        a: [f32; 3],
        /// Other end.
        b: [f32; 3],
        /// Radius.
        radius: f32,
    },
}

/// A collider to draw: its shape and how it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct ColliderView {
    /// The shape at offset zero.
    pub shape: ColliderShape,
    /// `(time s, offset m)` keys, linear in between, held outside; empty: it does not move.
    pub keyframes: Vec<(f64, [f32; 3])>,
}

impl ColliderView {
    /// Offset at time `t`.
    fn offset(&self, t: f64) -> [f32; 3] {
        let k = &self.keyframes;
        match k.iter().position(|(tk, _)| *tk > t) {
            None => k.last().map_or([0.0; 3], |e| e.1),
            Some(0) => k[0].1,
            Some(i) => {
                let ((ta, a), (tb, b)) = (k[i - 1], k[i]);
                let s = ((t - ta) / (tb - ta)) as f32;
                [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * s)
            }
        }
    }
}

type V = [f32; 3];

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V, s: f32) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: V) -> V {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if l > 0.0 && l.is_finite() {
        scale(a, 1.0 / l)
    } else {
        [0.0, 1.0, 0.0]
    }
}

/// Two unit vectors perpendicular to `n` and to each other.
fn basis(n: V) -> (V, V) {
    let h = if n[1].abs() < 0.9 {
        [0.0, 1.0, 0.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let u = unit(cross(n, h));
    (u, cross(n, u))
}

/// Triangles of a sphere-like surface: `f(θ, φ)` over a latitude–longitude grid.
fn grid(out: &mut Vec<[V; 3]>, rows: usize, cols: usize, f: impl Fn(f32, f32) -> V) {
    let pi = std::f32::consts::PI;
    for i in 0..rows {
        for j in 0..cols {
            let (t0, t1) = (
                pi * i as f32 / rows as f32,
                pi * (i + 1) as f32 / rows as f32,
            );
            let (p0, p1) = (
                2.0 * pi * j as f32 / cols as f32,
                2.0 * pi * (j + 1) as f32 / cols as f32,
            );
            let (a, b, c, d) = (f(t0, p0), f(t0, p1), f(t1, p1), f(t1, p0));
            out.push([a, b, c]);
            out.push([a, c, d]);
        }
    }
}

/// The surface of `shape` moved by `off`, as triangles; planes span `extent` around `mid`.
fn tessellate(shape: &ColliderShape, off: V, mid: V, extent: f32) -> Vec<[V; 3]> {
    let mut out = Vec::new();
    match *shape {
        ColliderShape::Plane { point, normal } => {
            let n = unit(normal);
            let p = add(point, off);
            // The point of the plane nearest the bodies' centre.
            let d = (mid[0] - p[0]) * n[0] + (mid[1] - p[1]) * n[1] + (mid[2] - p[2]) * n[2];
            let c = sub(mid, scale(n, d));
            let (u, v) = basis(n);
            let (u, v) = (scale(u, extent), scale(v, extent));
            let q = [
                add(add(c, u), v),
                add(sub(c, u), v),
                sub(sub(c, u), v),
                sub(add(c, u), v),
            ];
            out.push([q[0], q[1], q[2]]);
            out.push([q[0], q[2], q[3]]);
        }
        ColliderShape::Sphere { center, radius } => {
            let c = add(center, off);
            grid(&mut out, 12, 24, |t, p| {
                add(
                    c,
                    [
                        radius * t.sin() * p.cos(),
                        radius * t.cos(),
                        radius * t.sin() * p.sin(),
                    ],
                )
            });
        }
        ColliderShape::Capsule { a, b, radius } => {
            let (a, b) = (add(a, off), add(b, off));
            let axis = sub(b, a);
            let n = unit(axis);
            let (u, v) = basis(n);
            let half = std::f32::consts::FRAC_PI_2;
            // A sphere split at its equator, the halves moved to the two ends.
            grid(&mut out, 12, 24, |t, p| {
                let end = if t < half { b } else { a };
                let r = add(
                    scale(u, radius * t.sin() * p.cos()),
                    scale(v, radius * t.sin() * p.sin()),
                );
                add(add(end, r), scale(n, radius * t.cos()))
            });
        }
        ColliderShape::Box {
            center,
            half_extents,
            axes,
        } => {
            let c = add(center, off);
            let e = [0, 1, 2].map(|k| scale(axes[k], half_extents[k]));
            let corner = |sx: f32, sy: f32, sz: f32| {
                add(
                    add(add(c, scale(e[0], sx)), scale(e[1], sy)),
                    scale(e[2], sz),
                )
            };
            for (k, s) in [
                (0, 1.0),
                (0, -1.0),
                (1, 1.0),
                (1, -1.0),
                (2, 1.0),
                (2, -1.0),
            ] {
                let (i1, i2) = ((k + 1) % 3, (k + 2) % 3);
                let q = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)].map(|(a, b)| {
                    let mut m = [0.0f32; 3];
                    (m[k], m[i1], m[i2]) = (s, a, b);
                    corner(m[0], m[1], m[2])
                });
                out.push([q[0], q[1], q[2]]);
                out.push([q[0], q[2], q[3]]);
            }
        }
    }
    out
}

/// Draws the colliders of `topo` at the time of `frame`, back to front, before the bodies.
pub(crate) fn draw(
    pm: &mut Pixmap,
    topo: &Topology,
    frame: &Frame,
    camera: &Camera,
    depth01: &dyn Fn(f32) -> f32,
) {
    if topo.colliders.is_empty() {
        return;
    }
    let (w, h) = (pm.width(), pm.height());
    let (lo, hi) = camera.bounds();
    let mid = [0, 1, 2].map(|k| (lo[k] + hi[k]) / 2.0);
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f32::max).max(1e-3) * 0.6;
    let fwd = camera.forward();
    let mut tris: Vec<(f32, [[f32; 2]; 3], [f32; 3])> = Vec::new();
    for c in topo.colliders {
        if let ColliderShape::Plane { normal, .. } = c.shape {
            // Seen from its solid side (a wall between the camera and the bodies): left out.
            if normal[0] * fwd[0] + normal[1] * fwd[1] + normal[2] * fwd[2] > 0.0 {
                continue;
            }
        }
        for t in tessellate(&c.shape, c.offset(frame.t), mid, extent) {
            let Some(p) = t
                .iter()
                .map(|&q| camera.project(q, w, h))
                .collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            if p.iter().any(|q| {
                !q.iter().all(|v| v.is_finite())
                    || q[0].abs() > 8.0 * w as f32
                    || q[1].abs() > 8.0 * h as f32
            }) {
                continue;
            }
            let n = unit(cross(sub(t[1], t[0]), sub(t[2], t[0])));
            let l = unit([-fwd[0], -fwd[1] + 0.8, -fwd[2]]);
            let facing = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]).abs();
            let shade = 0.45 + 0.55 * facing;
            let z = (p[0][2] + p[1][2] + p[2][2]) / 3.0;
            let base = [150.0, 160.0, 185.0].map(|v| v * shade);
            let colour = [0, 1, 2].map(|k| base[k] + (236.0 - base[k]) * 0.5 * depth01(z));
            tris.push((
                z,
                [[p[0][0], p[0][1]], [p[1][0], p[1][1]], [p[2][0], p[2][1]]],
                colour,
            ));
        }
    }
    tris.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, p, colour) in &tris {
        let mut pb = PathBuilder::new();
        pb.move_to(p[0][0], p[0][1]);
        pb.line_to(p[1][0], p[1][1]);
        pb.line_to(p[2][0], p[2][1]);
        pb.close();
        if let Some(path) = pb.finish() {
            let mut paint = tiny_skia::Paint::default();
            let ch = |v: f32| v.round().clamp(0.0, 255.0) as u8;
            paint.set_color_rgba8(ch(colour[0]), ch(colour[1]), ch(colour[2]), 140);
            paint.anti_alias = true;
            pm.fill_path(
                &path,
                &paint,
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
}
