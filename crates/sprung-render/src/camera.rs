//! A perspective camera that frames the bounding box of a whole animation.

use crate::{Frame, ViewOptions};

/// Fraction of the half image kept free around the fitted bounding box.
const MARGIN: f64 = 0.08;
/// Camera distance from the box centre, in bounding-sphere radii (mild perspective).
const DISTANCE_RADII: f64 = 3.0;

/// A named camera direction, looking at the centre of what is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NamedView {
    /// From +z towards −z, level (x to the right, y up).
    Front,
    /// From +x towards −x, level.
    Side,
    /// Straight down from +y (x to the right, −z up the image).
    Top,
    /// From the (+x, +y, +z) diagonal: azimuth 45°, elevation 35.26°.
    Iso,
}

impl NamedView {
    /// The names accepted by [`NamedView::from_name`].
    pub const NAMES: [&'static str; 4] = ["front", "side", "top", "iso"];

    /// The view called `name` (`front`, `side`, `top`, `iso`).
    pub fn from_name(name: &str) -> Option<NamedView> {
        match name {
            "front" => Some(NamedView::Front),
            "side" => Some(NamedView::Side),
            "top" => Some(NamedView::Top),
            "iso" => Some(NamedView::Iso),
            _ => None,
        }
    }

    /// Azimuth about +y and elevation, degrees.
    pub fn angles(self) -> (f32, f32) {
        match self {
            NamedView::Front => (0.0, 0.0),
            NamedView::Side => (90.0, 0.0),
            NamedView::Top => (0.0, 90.0),
            NamedView::Iso => (45.0, 35.264_39),
        }
    }
}

/// Where the camera of a picture is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CameraView {
    /// Fitted to the bounding box from `ViewOptions::azimuth_deg` and `elevation_deg`.
    Fit,
    /// Fitted to the bounding box from a named direction.
    Named(NamedView),
    /// At `eye`, looking at `target` (metres), zoomed so the bounding box fits.
    LookAt {
        /// Camera position.
        eye: [f64; 3],
        /// The point at the image centre.
        target: [f64; 3],
    },
}

/// How many leading frames to fit a camera to when a run blew up: the frames before the
/// first whose extent exceeds 20 times the first frame's (at least one frame).
pub(crate) fn before_runaway(frames: &[Frame]) -> usize {
    let extent = |f: &Frame| {
        bounding_box(std::slice::from_ref(f)).map_or(f64::INFINITY, |(lo, hi)| {
            (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max)
        })
    };
    let Some(first) = frames.first() else {
        return 0;
    };
    let limit = extent(first).max(1e-3) * 20.0;
    frames
        .iter()
        .position(|f| extent(f).partial_cmp(&limit) != Some(std::cmp::Ordering::Less))
        .unwrap_or(frames.len())
        .max(1)
}

/// A perspective camera looking at the centre of a bounding box (y is up).
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    forward: [f64; 3],
    /// Focal length in pixels for an image of `width` x `height`.
    focal: f64,
    width: u32,
    height: u32,
    bbox_min: [f64; 3],
    bbox_max: [f64; 3],
    near_depth: f64,
    far_depth: f64,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    if l > 0.0 && l.is_finite() {
        [a[0] / l, a[1] / l, a[2] / l]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Bounding box of all finite positions in `frames`, or `None` when there is none.
fn bounding_box(frames: &[Frame]) -> Option<([f64; 3], [f64; 3])> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut any = false;
    for p in frames.iter().flat_map(|f| f.positions.iter()) {
        if p.iter().all(|c| c.is_finite()) {
            any = true;
            for k in 0..3 {
                lo[k] = lo[k].min(f64::from(p[k]));
                hi[k] = hi[k].max(f64::from(p[k]));
            }
        }
    }
    any.then_some((lo, hi))
}

impl Camera {
    /// Frames the bounding box of all `frames` from `opts`' azimuth and elevation, with a margin.
    pub fn fit(frames: &[Frame], opts: &ViewOptions) -> Camera {
        let (mut lo, mut hi) = bounding_box(frames).unwrap_or(([-1.0; 3], [1.0; 3]));
        // Give flat or point-like boxes some thickness so the fit stays well defined.
        let mut largest = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        if !(largest > 1e-12 && largest.is_finite()) {
            largest = 1.0;
        }
        for k in 0..3 {
            let pad = (largest * 0.01 - (hi[k] - lo[k])).max(0.0) / 2.0;
            lo[k] -= pad;
            hi[k] += pad;
        }
        let centre = [
            lo[0] / 2.0 + hi[0] / 2.0,
            lo[1] / 2.0 + hi[1] / 2.0,
            lo[2] / 2.0 + hi[2] / 2.0,
        ];
        let half = [
            hi[0] / 2.0 - lo[0] / 2.0,
            hi[1] / 2.0 - lo[1] / 2.0,
            hi[2] / 2.0 - lo[2] / 2.0,
        ];
        let radius = dot(half, half).sqrt().max(1e-30);
        let (az_deg, el_deg) = match opts.camera {
            CameraView::Named(v) => v.angles(),
            _ => (opts.azimuth_deg, opts.elevation_deg),
        };
        let az = f64::from(az_deg).to_radians();
        let mut el = f64::from(el_deg).to_radians();
        if !az.is_finite() || !el.is_finite() {
            el = 20f64.to_radians();
        }
        let az = if az.is_finite() {
            az
        } else {
            35f64.to_radians()
        };
        el = el.clamp(-90f64.to_radians(), 90f64.to_radians());
        let dir = [el.cos() * az.sin(), el.sin(), el.cos() * az.cos()];
        let dist = radius * DISTANCE_RADII;
        let (eye, target) = match opts.camera {
            CameraView::LookAt { eye, target }
                if eye.iter().chain(&target).all(|c| c.is_finite()) && eye != target =>
            {
                (eye, target)
            }
            _ => (
                [
                    centre[0] + dir[0] * dist,
                    centre[1] + dir[1] * dist,
                    centre[2] + dir[2] * dist,
                ],
                centre,
            ),
        };
        let forward = normalize(sub(target, eye));
        // Looking straight up or down, "up" in the image is −z (x stays to the right).
        let side = cross(forward, [0.0, 1.0, 0.0]);
        let right = if dot(side, side) > 1e-12 {
            normalize(side)
        } else {
            [1.0, 0.0, 0.0]
        };
        let up = cross(right, forward);
        // Largest normalised extent of the box corners, horizontally and vertically.
        let (mut ex, mut ey) = (1e-12f64, 1e-12f64);
        for i in 0..8 {
            let c = [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ];
            let v = sub(c, eye);
            let z = dot(v, forward);
            if z <= 1e-9 * radius {
                // A corner behind a placed camera: frame what is in front.
                continue;
            }
            ex = ex.max((dot(v, right) / z).abs());
            ey = ey.max((dot(v, up) / z).abs());
        }
        let (w, h) = (opts.width.max(1), opts.height.max(1));
        let usable = 1.0 - MARGIN;
        let focal = (f64::from(w) / 2.0 * usable / ex).min(f64::from(h) / 2.0 * usable / ey);
        // With the whole box behind a placed camera nothing bounds the zoom: cap it.
        let focal = focal.min(f64::from(w.min(h)) / 2.0 * 8.0).max(1e-9);
        let to_centre = dot(sub(centre, eye), forward);
        Camera {
            eye,
            right,
            up,
            forward,
            focal,
            width: w,
            height: h,
            bbox_min: lo,
            bbox_max: hi,
            near_depth: (to_centre - radius).max(radius * 1e-3),
            far_depth: (to_centre + radius).max(radius * 2e-3),
        }
    }

    /// Projects a world point to pixel coordinates `[x, y, depth]` in an image of
    /// `width` x `height`; `None` for non-finite points or points behind the camera.
    pub fn project(&self, p: [f32; 3], width: u32, height: u32) -> Option<[f32; 3]> {
        if !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        let v = sub(
            [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])],
            self.eye,
        );
        let z = dot(v, self.forward);
        if z.is_nan() || z <= self.near_depth * 1e-3 || z <= 0.0 {
            return None;
        }
        // Scale the fitted focal length if the image size differs from the fitted one.
        let scale = (f64::from(width) / f64::from(self.width))
            .min(f64::from(height) / f64::from(self.height));
        let f = self.focal * scale;
        let x = f64::from(width) / 2.0 + f * dot(v, self.right) / z;
        let y = f64::from(height) / 2.0 - f * dot(v, self.up) / z;
        let out = [x as f32, y as f32, z as f32];
        out.iter().all(|c| c.is_finite()).then_some(out)
    }

    /// The fitted bounding box as `(min, max)` corners.
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let f = |a: [f64; 3]| [a[0] as f32, a[1] as f32, a[2] as f32];
        (f(self.bbox_min), f(self.bbox_max))
    }

    /// Depth range `(nearest, farthest)` that the fitted bounding box can occupy.
    pub fn depth_range(&self) -> (f32, f32) {
        (self.near_depth as f32, self.far_depth as f32)
    }

    /// Pixels per metre at depth `z` in an image of `width` x `height`.
    pub fn pixels_per_metre(&self, z: f32, width: u32, height: u32) -> f32 {
        let scale = (f64::from(width) / f64::from(self.width))
            .min(f64::from(height) / f64::from(self.height));
        (self.focal * scale / f64::from(z).max(1e-30)) as f32
    }

    /// The camera position.
    pub fn eye(&self) -> [f32; 3] {
        self.eye.map(|c| c as f32)
    }

    /// Unit vector from the eye towards the box centre.
    pub fn forward(&self) -> [f32; 3] {
        let f = self.forward;
        [f[0] as f32, f[1] as f32, f[2] as f32]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud() -> Vec<Frame> {
        let mut frames = Vec::new();
        for k in 0..5 {
            let positions = (0..50)
                .map(|i| {
                    let a = i as f32 * 0.37 + k as f32;
                    [
                        3.0 + 2.0 * a.sin(),
                        -1.0 + 0.5 * a.cos(),
                        10.0 + (a * 1.7).sin(),
                    ]
                })
                .collect();
            frames.push(Frame {
                t: k as f64,
                positions,
            });
        }
        frames
    }

    #[test]
    fn centre_projects_to_image_centre_and_points_inside() {
        for (az, el) in [(35.0, 20.0), (0.0, 0.0), (-120.0, 60.0), (90.0, -30.0)] {
            let opts = ViewOptions {
                azimuth_deg: az,
                elevation_deg: el,
                ..ViewOptions::default()
            };
            let frames = cloud();
            let cam = Camera::fit(&frames, &opts);
            let (lo, hi) = bounding_box(&frames).expect("finite points");
            let c = [0, 1, 2].map(|k| ((lo[k] + hi[k]) / 2.0) as f32);
            let p = cam
                .project(c, opts.width, opts.height)
                .expect("centre visible");
            assert!((p[0] - 320.0).abs() < 1.0, "{p:?}");
            assert!((p[1] - 240.0).abs() < 1.0, "{p:?}");
            for f in &frames {
                for &q in &f.positions {
                    let s = cam.project(q, opts.width, opts.height).expect("visible");
                    assert!(s[0] >= 0.0 && s[0] <= 640.0, "{s:?}");
                    assert!(s[1] >= 0.0 && s[1] <= 480.0, "{s:?}");
                }
            }
        }
    }

    #[test]
    fn degenerate_inputs_give_finite_camera() {
        let opts = ViewOptions::default();
        let one = vec![Frame {
            t: 0.0,
            positions: vec![[1.0, 2.0, 3.0]],
        }];
        let nan = vec![Frame {
            t: 0.0,
            positions: vec![[f32::NAN, 0.0, f32::INFINITY]],
        }];
        for frames in [one, nan, Vec::new()] {
            let cam = Camera::fit(&frames, &opts);
            assert!(cam.focal.is_finite() && cam.focal > 0.0);
        }
        let cam = Camera::fit(&[], &opts);
        assert!(cam.project([f32::NAN, 0.0, 0.0], 640, 480).is_none());
    }
}

#[cfg(test)]
mod view_tests {
    use super::*;

    fn box_frames() -> Vec<Frame> {
        vec![Frame {
            t: 0.0,
            positions: vec![[-1.0, 0.0, -1.0], [1.0, 0.2, 1.0], [2.0, 0.1, 0.0]],
        }]
    }

    fn cam(view: CameraView) -> Camera {
        let opts = ViewOptions {
            camera: view,
            ..ViewOptions::default()
        };
        Camera::fit(&box_frames(), &opts)
    }

    #[test]
    fn named_views_look_along_their_axes() {
        let f = |v| cam(CameraView::Named(v)).forward();
        let near = |a: [f32; 3], b: [f32; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-5);
        assert!(near(f(NamedView::Front), [0.0, 0.0, -1.0]));
        assert!(near(f(NamedView::Side), [-1.0, 0.0, 0.0]));
        assert!(near(f(NamedView::Top), [0.0, -1.0, 0.0]));
        let s = 1.0 / 3f32.sqrt();
        assert!(
            near(f(NamedView::Iso), [-s, -s, -s]),
            "{:?}",
            f(NamedView::Iso)
        );
        // From the top, +x is to the right and −z up the image.
        let top = cam(CameraView::Named(NamedView::Top));
        let c = top.project([0.5, 0.1, 0.0], 640, 480).unwrap();
        let right = top.project([1.5, 0.1, 0.0], 640, 480).unwrap();
        let ahead = top.project([0.5, 0.1, -1.0], 640, 480).unwrap();
        assert!(right[0] > c[0] + 10.0 && (right[1] - c[1]).abs() < 1e-3);
        assert!(ahead[1] < c[1] - 10.0 && (ahead[0] - c[0]).abs() < 1e-3);
    }

    #[test]
    fn a_placed_camera_centres_its_target_and_fits_the_box() {
        let c = cam(CameraView::LookAt {
            eye: [0.0, 5.0, 10.0],
            target: [1.0, 0.0, 0.0],
        });
        let p = c.project([1.0, 0.0, 0.0], 640, 480).unwrap();
        assert!(
            (p[0] - 320.0).abs() < 1e-3 && (p[1] - 240.0).abs() < 1e-3,
            "{p:?}"
        );
        for q in &box_frames()[0].positions {
            let s = c.project(*q, 640, 480).unwrap();
            assert!(
                (0.0..=640.0).contains(&s[0]) && (0.0..=480.0).contains(&s[1]),
                "{s:?}"
            );
        }
        assert_eq!(c.eye(), [0.0, 5.0, 10.0]);
        // Across the view, 0.1 m at depth z spans 0.1 · pixels_per_metre(z) pixels.
        let front = cam(CameraView::Named(NamedView::Front));
        let a = front.project([0.5, 0.1, 0.0], 640, 480).unwrap();
        let b = front.project([0.6, 0.1, 0.0], 640, 480).unwrap();
        let want = 0.1 * front.pixels_per_metre(a[2], 640, 480);
        assert!(
            ((b[0] - a[0]) - want).abs() < 1e-3 * want,
            "{} {want}",
            b[0] - a[0]
        );
    }

    #[test]
    fn runaway_frames_are_left_out_of_the_fit() {
        let f = |s: f32| Frame {
            t: 0.0,
            positions: vec![[0.0, 0.0, 0.0], [s, 0.0, 0.0]],
        };
        assert_eq!(
            before_runaway(&[f(1.0), f(2.0), f(15.0), f(1e6), f(1.0)]),
            3
        );
        assert_eq!(before_runaway(&[f(1.0), f(1.5)]), 2);
        assert_eq!(before_runaway(&[f(1.0)]), 1);
    }
}
