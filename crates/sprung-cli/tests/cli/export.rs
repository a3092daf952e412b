//! `sprung export` and `sprung render` end to end: the PC2 point cache read back against
//! the trajectory, OBJ faces and lines against the model, a tearing cloth's sequence losing
//! faces, PLY sizes, GIF frame counts and sizes, MP4 through ffmpeg, clear errors.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sprung_env(args: &[&str], path_var: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sprung"));
    c.args(args).current_dir(workspace());
    if let Some(p) = path_var {
        c.env("PATH", p);
    }
    c.output().expect("the sprung binary runs")
}

fn sprung(args: &[&str]) -> Output {
    sprung_env(args, None)
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-export-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The `positions` array of a trajectory.npz as f64 values, with its shape.
fn npz_positions(path: &Path) -> (Vec<usize>, Vec<f64>) {
    let file = std::fs::File::open(path).expect("npz exists");
    let mut zip = zip::ZipArchive::new(file).expect("npz is a zip");
    let mut entry = zip.by_name("positions.npy").expect("positions entry");
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).expect("entry reads");
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = String::from_utf8_lossy(&bytes[10..10 + hlen]).to_string();
    let shape: Vec<usize> = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .unwrap()
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let data = &bytes[10 + hlen..];
    let values = if header.contains("<f4") {
        data.chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap())))
            .collect()
    } else {
        data.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    (shape, values)
}

/// Counts of `v`, `f` and `l` lines of an OBJ, and its vertices.
fn obj_counts(path: &Path) -> (usize, usize, usize, Vec<[f32; 3]>) {
    let text = std::fs::read_to_string(path).expect("obj exists");
    let (mut f, mut l) = (0, 0);
    let mut v = Vec::new();
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                let c: Vec<f32> = w.map(|s| s.parse().unwrap()).collect();
                v.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                assert_eq!(w.count(), 3, "triangles only: {line}");
                f += 1;
            }
            Some("l") => {
                assert_eq!(w.count(), 2, "two-point lines: {line}");
                l += 1;
            }
            _ => {}
        }
    }
    (v.len(), f, l, v)
}

fn i32_at(b: &[u8], at: usize) -> i32 {
    i32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

#[test]
fn pc2_holds_every_recorded_position_and_obj_the_cloth_surface() {
    let dir = tmp("pc2");
    let run_dir = dir.join("run");
    let exp = dir.join("exp");
    let common = ["--steps", "400", "--record-every", "50"];
    let mut args = vec![
        "--quiet",
        "export",
        "scenes/cloth.toml",
        "--format",
        "obj-pc2",
    ];
    args.extend(common);
    args.extend(["--out", exp.to_str().unwrap()]);
    ok(&sprung(&args));
    let mut args = vec!["--quiet", "run", "scenes/cloth.toml"];
    args.extend(common);
    args.extend(["--out", run_dir.to_str().unwrap()]);
    ok(&sprung(&args));

    let (shape, x) = npz_positions(&run_dir.join("trajectory.npz"));
    let (frames, n) = (shape[0], shape[1]);
    assert_eq!((frames, n), (9, 24 * 24), "frames 0, 50, ..., 400");
    let pc2 = std::fs::read(exp.join("cloth.pc2")).expect("pc2 written");
    assert_eq!(&pc2[..12], b"POINTCACHE2\0");
    assert_eq!(i32_at(&pc2, 12), 1, "version");
    assert_eq!(i32_at(&pc2, 16) as usize, n, "vertex count");
    assert_eq!(f32_at(&pc2, 20), 0.0, "start frame");
    assert_eq!(f32_at(&pc2, 24), 1.0, "sampling");
    assert_eq!(i32_at(&pc2, 28) as usize, frames, "frame count");
    assert_eq!(pc2.len(), 32 + frames * n * 12);
    for (k, &want) in x.iter().enumerate() {
        assert_eq!(f32_at(&pc2, 32 + 4 * k), want as f32, "value {k}");
    }
    // The positions move: the cache is not one frame repeated.
    // The positions move (the far free corner falls): not one frame repeated.
    let y_far = |f: usize| f32_at(&pc2, 32 + (f * n + n - 1) * 12 + 4);
    assert!(y_far(frames - 1) < y_far(0) - 1e-3);

    // A 24 × 24 cloth: two triangles per quad; the lines are the springs on no triangle edge,
    // the other shear diagonal of each quad and the bending springs two apart along rows and
    // columns.
    let (v, f, l, verts) = obj_counts(&exp.join("cloth.obj"));
    assert_eq!(v, n);
    assert_eq!(f, 2 * 23 * 23);
    assert_eq!(l, 23 * 23 + 2 * 22 * 24);
    for (i, p) in verts.iter().enumerate() {
        for c in 0..3 {
            assert_eq!(
                p[c],
                x[3 * i + c] as f32,
                "OBJ vertex {i} is frame 0's particle {i}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_rope_exports_as_lines() {
    let dir = tmp("rope");
    ok(&sprung(&[
        "--quiet",
        "export",
        "scenes/hanging_rope.toml",
        "--format",
        "obj-seq",
        "--steps",
        "20",
        "--record-every",
        "10",
        "--out",
        dir.to_str().unwrap(),
    ]));
    for k in 0..3 {
        let (v, f, l, _) = obj_counts(&dir.join(format!("frame_{k:05}.obj")));
        // 30 segments and 29 bending springs (i to i + 2), no faces.
        assert_eq!((v, f, l), (31, 0, 30 + 29), "frame {k}");
    }
    assert!(!dir.join("frame_00003.obj").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_tearing_cloth_is_refused_as_pc2_and_loses_faces_frame_by_frame() {
    let dir = tmp("tear");
    let o = sprung(&[
        "--quiet",
        "export",
        "scenes/tearing_cloth.toml",
        "--format",
        "obj-pc2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("springs that can break") && err.contains("use --format obj-seq"),
        "{err}"
    );
    assert!(!dir.exists(), "nothing written");

    ok(&sprung(&[
        "--quiet",
        "export",
        "scenes/tearing_cloth.toml",
        "--format",
        "obj-seq",
        "--record-every",
        "300",
        "--out",
        dir.to_str().unwrap(),
    ]));
    let mut faces = Vec::new();
    while let Ok(true) = dir
        .join(format!("frame_{:05}.obj", faces.len()))
        .try_exists()
    {
        let (v, f, _, _) = obj_counts(&dir.join(format!("frame_{:05}.obj", faces.len())));
        assert_eq!(v, 20 * 14);
        faces.push(f);
    }
    assert_eq!(faces.len(), 21, "6000 steps, a frame every 300");
    assert_eq!(faces[0], 2 * 19 * 13, "whole at t = 0");
    assert!(faces.windows(2).all(|w| w[1] <= w[0]), "{faces:?}");
    assert!(faces[20] < faces[0], "it tore: {faces:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ply_sequence_headers_match_their_binary_bodies() {
    let dir = tmp("ply");
    ok(&sprung(&[
        "--quiet",
        "export",
        "scenes/cloth.toml",
        "--format",
        "ply-seq",
        "--steps",
        "10",
        "--record-every",
        "10",
        "--out",
        dir.to_str().unwrap(),
    ]));
    let b = std::fs::read(dir.join("frame_00001.ply")).expect("second frame");
    let end = b"end_header\n";
    let at = b.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let head = String::from_utf8_lossy(&b[..at]).to_string();
    assert!(
        head.starts_with("ply\nformat binary_little_endian 1.0\n"),
        "{head}"
    );
    let count = |el: &str| -> usize {
        head.lines()
            .find_map(|l| l.strip_prefix(&format!("element {el} ")))
            .unwrap()
            .parse()
            .unwrap()
    };
    let (v, f, e) = (count("vertex"), count("face"), count("edge"));
    assert_eq!((v, f, e), (576, 2 * 23 * 23, 23 * 23 + 2 * 22 * 24));
    assert_eq!(b.len() - at, v * 12 + f * 13 + e * 8);
    assert!(!dir.join("frame_00002.ply").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_draws_the_frames_asked_for_at_the_size_asked_for() {
    let dir = tmp("gif");
    let gif = dir.join("rope.gif");
    let o = sprung(&[
        "--quiet",
        "render",
        "scenes/hanging_rope.toml",
        "--steps",
        "300",
        "--record-every",
        "10",
        "--size",
        "200x150",
        "--frames",
        "7",
        "--fps",
        "20",
        "--camera",
        "1,2,5:0.75,1.5,0",
        "--out",
        gif.to_str().unwrap(),
    ]);
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("7 frames drawn of 31 recorded"), "{out}");
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::fs::File::open(&gif).unwrap())
        .expect("a gif");
    assert_eq!((dec.width(), dec.height()), (200, 150));
    let mut n = 0;
    while let Some(f) = dec.read_next_frame().expect("frame") {
        assert_eq!(f.delay, 5, "20 frames a second");
        n += 1;
    }
    assert_eq!(n, 7);
    let _ = std::fs::remove_dir_all(&dir);
}

fn on_path(name: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
}

#[test]
fn render_writes_an_mp4_through_ffmpeg() {
    if !(on_path("ffmpeg") && on_path("ffprobe")) {
        println!("skipped: ffmpeg and ffprobe are not both on the PATH (apt-get install ffmpeg)");
        return;
    }
    let dir = tmp("mp4");
    let mp4 = dir.join("rope.mp4");
    ok(&sprung(&[
        "--quiet",
        "render",
        "scenes/hanging_rope.toml",
        "--steps",
        "300",
        "--record-every",
        "10",
        "--size",
        "161x121",
        "--frames",
        "12",
        "--out",
        mp4.to_str().unwrap(),
    ]));
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-count_frames"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(&mp4)
        .output()
        .expect("ffprobe runs");
    let text = String::from_utf8_lossy(&probe.stdout).trim().to_string();
    // Odd sides are padded to even ones for H.264.
    assert_eq!(text, "162,122,12");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_export_and_render_options_are_clear_errors() {
    let err = |args: &[&str], path: Option<&str>| {
        let o = sprung_env(args, path);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let e = err(&["export", "scenes/cloth.toml", "--format", "fbx"], None);
    assert!(
        e.contains("unknown format 'fbx'; expected one of: obj-pc2, obj-seq, ply-seq"),
        "{e}"
    );
    let r = |flag: &str, v: &str| {
        err(
            &[
                "render",
                "scenes/oscillator.toml",
                flag,
                v,
                "--out",
                "/tmp/never.gif",
            ],
            None,
        )
    };
    let e = r("--size", "640by480");
    assert!(
        e.contains("--size '640by480': expected WIDTHxHEIGHT"),
        "{e}"
    );
    let e = r("--size", "8x8");
    assert!(e.contains("each 16 to 8192"), "{e}");
    let e = r("--camera", "above");
    assert!(
        e.contains("--camera 'above'") && e.contains("front, side, top, iso"),
        "{e}"
    );
    let e = r("--camera", "1,2:0,0,0");
    assert!(e.contains("'1,2' is not three numbers"), "{e}");
    let e = r("--fps", "0");
    assert!(e.contains("between 1 and 100"), "{e}");
    let e = r("--frames", "0");
    assert!(e.contains("--frames must be at least 1"), "{e}");
    let empty = tmp("nopath");
    std::fs::create_dir_all(&empty).unwrap();
    let e = err(
        &[
            "render",
            "scenes/oscillator.toml",
            "--out",
            "/tmp/never.mp4",
        ],
        Some(empty.to_str().unwrap()),
    );
    assert!(
        e.contains("needs ffmpeg") && e.contains("or write a .gif"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&empty);
}
