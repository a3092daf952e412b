//! End-to-end tests of the public API: files written, decoded back, errors reported.

use std::path::PathBuf;

use sprung_render::{
    Camera, Frame, Panel, RenderError, Series, Topology, ViewOptions, plot_panels, plot_series,
    render_gif, render_png, render_rgba,
};

/// A fresh, empty directory for one test.
fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-render-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create temp dir");
    d
}

/// An n x n cloth: structural edges (with rest lengths), triangles and two pinned corners.
struct Cloth {
    edges: Vec<[u32; 2]>,
    rest: Vec<f32>,
    triangles: Vec<[u32; 3]>,
    pinned: Vec<bool>,
    frames: Vec<Frame>,
}

impl Cloth {
    fn new(n: usize, frames: usize) -> Cloth {
        let id = |i: usize, j: usize| (i * n + j) as u32;
        let (mut edges, mut rest, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            for j in 0..n {
                if j + 1 < n {
                    edges.push([id(i, j), id(i, j + 1)]);
                    rest.push(0.1);
                }
                if i + 1 < n {
                    edges.push([id(i, j), id(i + 1, j)]);
                    rest.push(0.1);
                }
                if i + 1 < n && j + 1 < n {
                    triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                    triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        }
        let mut pinned = vec![false; n * n];
        pinned[0] = true;
        pinned[n - 1] = true;
        let frames = (0..frames)
            .map(|k| {
                let s = k as f32 / frames.max(2) as f32;
                let positions = (0..n * n)
                    .map(|p| {
                        let (i, j) = ((p / n) as f32, (p % n) as f32);
                        let u = j / (n - 1) as f32 - 0.5;
                        [
                            j * 0.1,
                            -i * 0.1 * s - 0.3 * s * (0.25 - u * u),
                            i * 0.1 * (1.0 - s),
                        ]
                    })
                    .collect();
                Frame {
                    t: k as f64 * 0.1,
                    positions,
                }
            })
            .collect();
        Cloth {
            edges,
            rest,
            triangles,
            pinned,
            frames,
        }
    }

    fn topo(&self) -> Topology<'_> {
        Topology {
            edges: &self.edges,
            rest_lengths: Some(&self.rest),
            triangles: &self.triangles,
            pinned: &self.pinned,
            ..Topology::default()
        }
    }
}

fn small_opts() -> ViewOptions {
    ViewOptions {
        width: 160,
        height: 120,
        title: Some("test".into()),
        ..ViewOptions::default()
    }
}

#[test]
fn gif_decodes_with_right_frame_count_and_size() {
    let cloth = Cloth::new(6, 9);
    let path = tmp_dir("gif").join("nested/dir/anim.gif");
    let opts = ViewOptions {
        max_frames: 5,
        ..small_opts()
    };
    render_gif(&path, &cloth.topo(), &cloth.frames, &opts).expect("render gif");
    let mut dec = gif::DecodeOptions::new();
    dec.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = dec
        .read_info(std::fs::File::open(&path).expect("open"))
        .expect("decode header");
    assert_eq!((dec.width(), dec.height()), (160, 120));
    let mut n = 0;
    let mut first: Option<Vec<u8>> = None;
    let mut differs = false;
    while let Some(f) = dec.read_next_frame().expect("decode frame") {
        assert_eq!((f.width, f.height, f.delay), (160, 120, 4));
        match &first {
            None => first = Some(f.buffer.to_vec()),
            Some(b) => differs |= *b != f.buffer.as_ref(),
        }
        n += 1;
    }
    assert_eq!(n, 5, "9 frames subsampled to max_frames = 5");
    assert!(differs, "the cloth moves, so frames must differ");
    // No temporary file is left next to the output.
    let leftovers: Vec<_> = std::fs::read_dir(path.parent().expect("parent"))
        .expect("read dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn same_input_gives_identical_bytes() {
    let cloth = Cloth::new(5, 4);
    let dir = tmp_dir("determinism");
    let (a, b) = (dir.join("a.gif"), dir.join("b.gif"));
    render_gif(&a, &cloth.topo(), &cloth.frames, &small_opts()).expect("a");
    render_gif(&b, &cloth.topo(), &cloth.frames, &small_opts()).expect("b");
    assert_eq!(
        std::fs::read(&a).expect("read a"),
        std::fs::read(&b).expect("read b")
    );
    let (pa, pb) = (dir.join("a.png"), dir.join("b.png"));
    render_png(&pa, &cloth.topo(), &cloth.frames[2], &small_opts()).expect("png a");
    render_png(&pb, &cloth.topo(), &cloth.frames[2], &small_opts()).expect("png b");
    assert_eq!(
        std::fs::read(&pa).expect("read"),
        std::fs::read(&pb).expect("read")
    );
}

#[test]
fn bad_indices_give_invalid_topology() {
    let frames = vec![Frame {
        t: 0.0,
        positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    }];
    let dir = tmp_dir("badtopo");
    let edges = [[0, 1], [1, 7]];
    let topo = Topology {
        edges: &edges,
        ..Topology::default()
    };
    let err = render_gif(&dir.join("x.gif"), &topo, &frames, &small_opts()).unwrap_err();
    match err {
        RenderError::InvalidTopology(msg) => {
            assert!(
                msg.contains("edge 1") && msg.contains('7') && msg.contains('3'),
                "{msg}"
            )
        }
        other => panic!("expected InvalidTopology, got {other:?}"),
    }
    let tris = [[0, 1, 3]];
    let topo = Topology {
        triangles: &tris,
        ..Topology::default()
    };
    let err = render_png(&dir.join("x.png"), &topo, &frames[0], &small_opts()).unwrap_err();
    assert!(
        matches!(err, RenderError::InvalidTopology(ref m) if m.contains("triangle 0")),
        "{err}"
    );
    let rest = [1.0];
    let topo = Topology {
        edges: &edges[..1],
        rest_lengths: Some(&rest[..0]),
        ..Topology::default()
    };
    let err = render_png(&dir.join("x.png"), &topo, &frames[0], &small_opts()).unwrap_err();
    assert!(matches!(err, RenderError::InvalidTopology(_)), "{err}");
    assert!(!dir.join("x.gif").exists() && !dir.join("x.png").exists());
    // render_rgba cannot fail: it skips what it cannot draw.
    let cam = Camera::fit(&frames, &small_opts());
    let topo = Topology {
        edges: &edges,
        triangles: &tris,
        ..Topology::default()
    };
    assert_eq!(
        render_rgba(&topo, &frames[0], &cam, &small_opts()).len(),
        160 * 120 * 4
    );
}

#[test]
fn no_frames_is_an_error() {
    let dir = tmp_dir("noframes");
    let err = render_gif(&dir.join("x.gif"), &Topology::default(), &[], &small_opts()).unwrap_err();
    assert!(matches!(err, RenderError::NoFrames));
}

#[test]
fn non_finite_positions_do_not_panic() {
    let mut cloth = Cloth::new(4, 3);
    cloth.frames[1].positions[5] = [f32::NAN, 0.0, 0.0];
    cloth.frames[1].positions[6] = [0.0, f32::INFINITY, 0.0];
    cloth.frames[2].positions[0] = [f32::NEG_INFINITY, f32::NAN, 1e38];
    let dir = tmp_dir("nan");
    render_gif(
        &dir.join("nan.gif"),
        &cloth.topo(),
        &cloth.frames,
        &small_opts(),
    )
    .expect("gif");
    let all_nan = Frame {
        t: f64::NAN,
        positions: vec![[f32::NAN; 3]; 16],
    };
    render_png(&dir.join("nan.png"), &cloth.topo(), &all_nan, &small_opts()).expect("png");
    let cam = Camera::fit(std::slice::from_ref(&all_nan), &small_opts());
    assert_eq!(
        render_rgba(&cloth.topo(), &all_nan, &cam, &small_opts()).len(),
        160 * 120 * 4
    );
}

#[test]
fn edges_are_coloured_by_strain() {
    // One long horizontal edge; its middle pixel shows the strain colour.
    let frames = vec![Frame {
        t: 0.0,
        positions: vec![[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
    }];
    let edges = [[0, 1]];
    let opts = ViewOptions {
        azimuth_deg: 0.0,
        elevation_deg: 0.0,
        ..small_opts()
    };
    let cam = Camera::fit(&frames, &opts);
    let centre = |rest: f32| {
        let r = [rest];
        let topo = Topology {
            edges: &edges,
            rest_lengths: Some(&r),
            ..Topology::default()
        };
        let img = render_rgba(&topo, &frames[0], &cam, &opts);
        let i = (60 * 160 + 80) * 4;
        [img[i], img[i + 1], img[i + 2]].map(i32::from)
    };
    let stretched = centre(1.0); // length 2, rest 1: strain +100 %
    let compressed = centre(4.0); // strain -50 %
    let neutral = centre(2.0);
    assert!(
        stretched[0] > stretched[2] + 80,
        "stretched should be red: {stretched:?}"
    );
    assert!(
        compressed[2] > compressed[0] + 80,
        "compressed should be blue: {compressed:?}"
    );
    assert!(
        (neutral[0] - neutral[2]).abs() < 30,
        "at rest should be grey: {neutral:?}"
    );
}

#[test]
fn plot_series_writes_png() {
    let dir = tmp_dir("plot");
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
    let ke = Series {
        name: "kinetic".into(),
        values: t.iter().map(|t| t.sin()).collect(),
    };
    let mut pe = Series {
        name: "potential".into(),
        values: t.iter().map(|t| t.cos()).collect(),
    };
    pe.values[40] = f64::NAN;
    pe.values[41] = f64::INFINITY;
    let path = dir.join("energy.png");
    plot_series(&path, "energy", &t, &[ke, pe]).expect("plot");
    let bytes = std::fs::read(&path).expect("read");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
    let img = tiny_skia::Pixmap::decode_png(&bytes).expect("decode");
    assert_eq!((img.width(), img.height()), (900, 500));
    // Degenerate y range, empty input and all-NaN input still plot.
    let flat = Series {
        name: "flat".into(),
        values: vec![3.0; 100],
    };
    plot_series(&dir.join("flat.png"), "flat", &t, &[flat]).expect("flat");
    plot_series(&dir.join("empty.png"), "empty", &[], &[]).expect("empty");
    let nan = Series {
        name: "nan".into(),
        values: vec![f64::NAN; 100],
    };
    plot_series(&dir.join("nan.png"), "nan", &t, &[nan]).expect("nan");
}

#[test]
fn series_length_mismatch_errors() {
    let dir = tmp_dir("mismatch");
    let t = [0.0, 1.0, 2.0];
    let s = Series {
        name: "short".into(),
        values: vec![1.0, 2.0],
    };
    let err = plot_series(&dir.join("x.png"), "x", &t, std::slice::from_ref(&s)).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("short") && msg.contains('2') && msg.contains('3'),
        "{msg}"
    );
    let panel = Panel {
        title: "p".into(),
        t: t.to_vec(),
        series: vec![s],
    };
    assert!(plot_panels(&dir.join("y.png"), "y", &[panel]).is_err());
    assert!(plot_panels(&dir.join("z.png"), "z", &[]).is_err());
    assert!(!dir.join("x.png").exists() && !dir.join("y.png").exists());
}

#[test]
fn plot_panels_writes_png_wide_enough() {
    let dir = tmp_dir("panels");
    let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let panels: Vec<Panel> = ["euler", "verlet", "rk4"]
        .iter()
        .enumerate()
        .map(|(k, name)| Panel {
            title: name.to_string(),
            t: t.clone(),
            series: vec![Series {
                name: "total".into(),
                values: t.iter().map(|t| t * k as f64).collect(),
            }],
        })
        .collect();
    let path = dir.join("compare.png");
    plot_panels(&path, "compare", &panels).expect("panels");
    let img = tiny_skia::Pixmap::load_png(&path).expect("decode");
    assert!(img.width() >= 900 && img.height() == 500);
}

#[test]
fn unwritable_path_gives_io_error() {
    let dir = tmp_dir("io");
    let file = dir.join("a_file");
    std::fs::write(&file, b"x").expect("write");
    let t = [0.0];
    let err = plot_series(&file.join("under_a_file.png"), "x", &t, &[]).unwrap_err();
    assert!(matches!(err, RenderError::Io { .. }), "{err}");
}

#[test]
fn odd_inputs_do_not_panic() {
    let dir = tmp_dir("odd");
    let cloth = Cloth::new(3, 2);
    for (w, h) in [(1, 1), (2, 3), (39, 29), (1000, 10)] {
        let opts = ViewOptions {
            width: w,
            height: h,
            ..small_opts()
        };
        render_gif(&dir.join("s.gif"), &cloth.topo(), &cloth.frames, &opts).expect("small gif");
    }
    let zero = ViewOptions {
        width: 0,
        ..small_opts()
    };
    let cam = Camera::fit(&cloth.frames, &zero);
    assert!(render_rgba(&cloth.topo(), &cloth.frames[0], &cam, &zero).is_empty());
    let err = render_png(&dir.join("z.png"), &cloth.topo(), &cloth.frames[0], &zero).unwrap_err();
    assert!(matches!(err, RenderError::Encode(_)), "{err}");
    // Camera fitted for one size, used for another; odd angles; huge and tiny coordinates.
    let wild = ViewOptions {
        azimuth_deg: f32::NAN,
        elevation_deg: 90.0,
        max_frames: 0,
        ..small_opts()
    };
    let cam = Camera::fit(&cloth.frames, &small_opts());
    assert_eq!(
        render_rgba(
            &cloth.topo(),
            &cloth.frames[0],
            &cam,
            &ViewOptions::default()
        )
        .len(),
        640 * 480 * 4
    );
    let huge = Frame {
        t: 1e300,
        positions: vec![
            [1e38, -1e38, 0.0],
            [1e-38, 0.0, 0.0],
            [0.0; 3],
            [f32::MAX; 3],
        ],
    };
    let edges = [[0, 1], [1, 2], [2, 3], [0, 3]];
    let topo = Topology {
        edges: &edges,
        rest_lengths: Some(&[0.0, -1.0, f32::NAN, 1.0]),
        ..Topology::default()
    };
    render_gif(
        &dir.join("h.gif"),
        &topo,
        &[huge.clone(), huge.clone()],
        &wild,
    )
    .expect("huge gif");
    render_png(&dir.join("h.png"), &topo, &huge, &wild).expect("huge png");
    // Plots with extreme values, many panels and empty series.
    let t = [0.0, 1.0, f64::NAN, 3.0];
    let s = Series {
        name: "x".into(),
        values: vec![f64::MAX, -f64::MAX, 1.0, 1e-300],
    };
    plot_series(&dir.join("e.png"), "", &t, std::slice::from_ref(&s)).expect("extreme plot");
    let panels: Vec<Panel> = (0..40)
        .map(|i| Panel {
            title: format!("p{i}"),
            t: t.to_vec(),
            series: vec![s.clone()],
        })
        .collect();
    plot_panels(&dir.join("many.png"), "many", &panels).expect("many panels");
    let empty = Panel {
        title: "empty".into(),
        t: vec![],
        series: vec![],
    };
    plot_panels(&dir.join("empty.png"), "empty", &[empty]).expect("empty panel");
}
