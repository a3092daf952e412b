//! The `sprung` command end to end: files written, shapes stated, GIF animated,
//! outputs bit-identical across runs and thread counts, clear errors on bad input.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sprung(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(args)
        .current_dir(workspace())
        .output()
        .expect("the sprung binary runs")
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Reads the shapes and dtypes of the arrays in an .npz (parsing the .npy headers).
fn npz_arrays(path: &Path) -> Vec<(String, String, Vec<usize>, Vec<u8>)> {
    let file = std::fs::File::open(path).expect("npz exists");
    let mut zip = zip::ZipArchive::new(file).expect("npz is a zip");
    let mut out = Vec::new();
    for k in 0..zip.len() {
        let mut entry = zip.by_index(k).expect("entry");
        let name = entry
            .name()
            .expect("entry name")
            .trim_end_matches(".npy")
            .to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).expect("entry reads");
        assert_eq!(&bytes[..6], b"\x93NUMPY", "{name} is an npy array");
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        let header = String::from_utf8_lossy(&bytes[10..10 + hlen]).to_string();
        let descr = header
            .split("'descr': '")
            .nth(1)
            .and_then(|s| s.split('\'').next())
            .unwrap()
            .to_string();
        let shape_txt = header
            .split("'shape': (")
            .nth(1)
            .and_then(|s| s.split(')').next())
            .unwrap();
        let shape: Vec<usize> = shape_txt
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        out.push((name, descr, shape, bytes[10 + hlen..].to_vec()));
    }
    out
}

#[test]
fn demo_writes_every_file_with_the_stated_shapes() {
    let dir = tmp("demo");
    let o = sprung(&["--quiet", "demo", "--out", dir.to_str().unwrap()]);
    assert!(
        o.status.success(),
        "demo failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in [
        "trajectory.npz",
        "energy.csv",
        "energy.png",
        "summary.json",
        "demo.gif",
    ] {
        let p = dir.join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{f} missing or empty"
        );
    }
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty());

    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let n = summary["particles"].as_u64().unwrap() as usize;
    let frames = summary["frames"].as_u64().unwrap() as usize;
    assert!(n >= 100, "the demo has a few hundred particles, got {n}");
    assert!(frames > 10);
    assert_eq!(summary["status"], "ok");

    let arrays = npz_arrays(&dir.join("trajectory.npz"));
    let get = |name: &str| {
        arrays
            .iter()
            .find(|a| a.0 == name)
            .unwrap_or_else(|| panic!("no array {name}"))
    };
    assert_eq!(get("t").2, vec![frames]);
    assert_eq!(get("positions").2, vec![frames, n, 3]);
    assert_eq!(get("velocities").2, vec![frames, n, 3]);
    let t = &get("t").3;
    assert_eq!(t.len(), frames * 8, "t is float64");
    let t_last = f64::from_le_bytes(t[t.len() - 8..].try_into().unwrap());
    assert!((t_last - summary["simulated_seconds"].as_f64().unwrap()).abs() < 1e-12);

    // The cloth falls: the mean height of the last frame is below the first.
    let pos = &get("positions");
    let width = if pos.1 == "<f4" { 4 } else { 8 };
    let y = |f: usize, i: usize| -> f64 {
        let off = ((f * n + i) * 3 + 1) * width;
        if width == 4 {
            f32::from_le_bytes(pos.3[off..off + 4].try_into().unwrap()) as f64
        } else {
            f64::from_le_bytes(pos.3[off..off + 8].try_into().unwrap())
        }
    };
    let mean = |f: usize| (0..n).map(|i| y(f, i)).sum::<f64>() / n as f64;
    assert!(mean(frames - 1) < mean(0) - 0.05, "the cloth should fall");

    // The GIF is an animation.
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(dir.join("demo.gif")).unwrap())
        .unwrap();
    let mut count = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        count += 1;
    }
    assert!(count > 1, "demo.gif has {count} frames");

    // energy.csv: header and one row per frame, with the columns named.
    let csv = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t,kinetic,"), "{header}");
    assert!(
        header.contains("gravity")
            && header.contains("spring")
            && header.contains(",total,dissipated"),
        "{header}"
    );
    assert_eq!(lines.count(), frames);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn same_scene_gives_identical_files_for_any_thread_count() {
    let scene = "scenes/cloth.toml";
    let mut outputs = Vec::new();
    for (k, threads) in ["1", "2", "2"].iter().enumerate() {
        let dir = tmp(&format!("det{k}"));
        let o = sprung(&[
            "--quiet",
            "--threads",
            threads,
            "run",
            scene,
            "--steps",
            "300",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push((
            std::fs::read(dir.join("trajectory.npz")).unwrap(),
            std::fs::read(dir.join("energy.csv")).unwrap(),
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(outputs[0] == outputs[1], "1 and 2 threads differ");
    assert!(outputs[1] == outputs[2], "two runs differ");
}

#[test]
fn check_describes_a_scene_and_rejects_a_bad_one() {
    let o = sprung(&["check", "scenes/hanging_rope.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("ok"), "{text}");

    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[simulation]\nintegrator = \"leapfrg\"\ndt = 0.001\nsteps = 10\n",
    )
    .unwrap();
    let o = sprung(&["check", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml:2:"), "names file and line: {err}");
    assert!(
        err.contains("leapfrg") && err.contains("symplectic_euler") && err.contains("rk4"),
        "lists the allowed: {err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_command_line_values_are_clear_errors() {
    let o = sprung(&[
        "run",
        "scenes/oscillator.toml",
        "--integrator",
        "midpoint",
        "--out",
        "/tmp/never",
    ]);
    // A usage error (clap's exit status 2), naming the option and every integrator.
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "invalid value 'midpoint' for '--integrator <INTEGRATOR>': unknown integrator 'midpoint'; expected one of: {}",
            sprung::IntegratorKind::names().join(", ")
        )),
        "{err}"
    );

    let o = sprung(&["run", "scenes/oscillator.toml", "--dt", "-1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--dt must be a positive"));

    let o = sprung(&["run", "no/such/scene.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/scene.toml"));

    let o = sprung(&["render", "scenes/oscillator.toml", "--out", "/tmp/x.bmp"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".gif (animation) or .png"));
}

#[test]
fn compare_ranks_the_integrators_on_the_oscillator() {
    let dir = tmp("compare");
    let o = sprung(&[
        "--quiet",
        "compare",
        "scenes/oscillator.toml",
        "--integrators",
        "euler,leapfrog,rk4",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let row = |name: &str| -> Vec<String> {
        text.lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("no row {name} in {text}"))
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    let drift = |name: &str| row(name)[1].parse::<f64>().unwrap();
    let pos_err = |name: &str| row(name)[4].parse::<f64>().unwrap();
    // Forward Euler gains energy; leapfrog keeps it; rk4 is the most accurate.
    assert!(drift("euler") > 0.01, "{text}");
    assert!(drift("leapfrog").abs() < 1e-2, "{text}");
    assert!(
        pos_err("rk4") < pos_err("leapfrog") && pos_err("leapfrog") < pos_err("euler"),
        "{text}"
    );
    assert!(dir.join("compare.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_writes_a_png_of_the_last_frame() {
    let dir = tmp("render");
    let png = dir.join("rope.png");
    let o = sprung(&[
        "--quiet",
        "render",
        "scenes/hanging_rope.toml",
        "--steps",
        "200",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_that_blows_up_says_where_and_exits_2() {
    // The oscillator with a step far beyond ω·dt = 2 diverges.
    let dir = tmp("blowup");
    let o = sprung(&[
        "--quiet",
        "run",
        "scenes/oscillator.toml",
        "--integrator",
        "symplectic_euler",
        "--dt",
        "2.0",
        "--steps",
        "5000",
        "--force",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "unstable");
    let err = summary["error"].as_str().unwrap();
    // Still finite when the runaway check sees it grow (step 1 or 64), or non-finite.
    assert!(
        (err.contains("unstable at step") || err.contains("ran away at step"))
            && err.contains("particle 1"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn summary_of(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).expect("summary.json"))
        .expect("summary.json parses")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_blow_up_in_contact_is_unstable_not_a_panic() {
    // jelly at dt = 0.01: ω·dt ≈ 4.9 for its structural springs. Refused up front, and with
    // --force it blows up on the ground: exit 2, "unstable", never the clamp panic (101).
    let dir = tmp("jelly");
    let out = dir.to_str().unwrap();
    let o = sprung(&[
        "--quiet",
        "run",
        "scenes/jelly.toml",
        "--dt",
        "0.01",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    for part in ["largest ω·dt = 4.", "body 'jelly'", "use dt <= ", "--force"] {
        assert!(err.contains(part), "{part:?} missing: {err}");
    }
    assert!(!dir.exists(), "a refused run writes nothing");
    for args in [
        ["scenes/jelly.toml", "--dt", "0.01"],
        ["scenes/soft_brick.toml", "--dt", "0.005"],
        ["scenes/jelly.toml", "--dt", "4000000000"],
    ] {
        let mut a = vec!["--quiet", "run"];
        a.extend(args);
        a.extend(["--force", "--out", out]);
        let o = sprung(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        let s = summary_of(&dir);
        assert_eq!(s["status"], "unstable", "{args:?}");
        let e = s["error"].as_str().unwrap();
        assert!(e.contains("at step") && e.contains("particle"), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn finite_blow_ups_are_runaways_and_energetic_scenes_are_not() {
    let dir = tmp("runaway");
    let out = dir.to_str().unwrap();
    let o = sprung(&[
        "--quiet",
        "run",
        "scenes/pendulum.toml",
        "--integrator",
        "euler",
        "--steps",
        "3000",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let s = summary_of(&dir);
    assert_eq!(s["status"], "unstable");
    let e = s["error"].as_str().unwrap();
    for part in [
        "ran away at step",
        "particle 1",
        "energy grew from",
        "forward Euler",
    ] {
        assert!(e.contains(part), "{part:?} missing: {e}");
    }
    // The tearing cloth at dt = 0.02 (forced past the check): its paths put energy in, so
    // it is the distance that trips.
    let o = sprung(&[
        "--quiet",
        "run",
        "scenes/tearing_cloth.toml",
        "--dt",
        "0.02",
        "--force",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = summary_of(&dir)["error"].as_str().unwrap().to_string();
    assert!(e.contains("times the scene's size"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_reports_the_stability_limit() {
    let o = sprung(&["check", "scenes/pendulum.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // ω = sqrt(1e4 · 1/1 kg) = 100 rad/s (the anchor is pinned), dt = 1 ms.
    assert!(
        text.contains("stability: ok, largest ω·dt = 0.100"),
        "{text}"
    );

    let dir = tmp("stiff");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("stiff.toml");
    std::fs::write(
        &scene,
        "name = \"stiff\"\n[simulation]\nintegrator = \"symplectic_euler\"\ndt = 0.01\nsteps = 100\n\
         [[particles]]\nx = [0, 0, 0]\nmass = 1.0\npinned = true\n\
         [[particles]]\nx = [1, 0, 0]\nmass = 1.0\n\
         [[springs]]\na = 0\nb = 1\nstiffness = 1e9\n",
    )
    .unwrap();
    let o = sprung(&["check", scene.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // ω = sqrt(1e9) = 31623 rad/s: ω·dt = 316; dt <= 1.5/ω = 4.743e-5 s, 211 substeps.
    for part in [
        "UNSTABLE",
        "ω·dt = 316.228",
        "dt <= 4.743e-5 s",
        "211 substeps",
    ] {
        assert!(text.contains(part), "{part:?} missing: {text}");
    }
    let o = sprung(&[
        "--quiet",
        "run",
        scene.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--force runs it anyway"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn hostile_command_lines_are_refused_up_front() {
    let dir = tmp("hostile");
    std::fs::create_dir_all(&dir).unwrap();
    // A recording too big for memory: refused with the estimate and a --record-every.
    for extra in [["--steps", "1000000000000"], ["--duration", "1e9"]] {
        let mut a = vec!["--quiet", "run", "scenes/oscillator.toml"];
        a.extend(extra);
        a.extend(["--out", dir.to_str().unwrap()]);
        let o = sprung(&a);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("the recording would need about") && e.contains("--record-every"),
            "{e}"
        );
    }
    // Thread counts beyond 4 per core.
    let o = sprung(&["--threads", "100000", "check", "scenes/oscillator.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--threads 100000: allowed are 1 to"),
        "{}",
        stderr(&o)
    );
    // A scene name that climbs out of out/.
    let scene = dir.join("evil.toml");
    std::fs::write(
        &scene,
        "name = \"../../../sprung-evil\"\n[simulation]\nintegrator = \"leapfrog\"\ndt = 0.01\nsteps = 2\n\
         [[particles]]\nx = [0, 0, 0]\nmass = 1.0\n",
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(["--quiet", "run", scene.to_str().unwrap()])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("scene key `name` = \"../../../sprung-evil\""),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("../../../sprung-evil").exists() && !dir.join("out").exists());
    // An --out that cannot be written is found before the run.
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let bad = file.join("sub");
    let o = sprung(&[
        "--quiet",
        "run",
        "scenes/cloth.toml",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
    // A closed stdout ends quietly (exit 0, or the conventional SIGPIPE death), no panic.
    let o = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "{} check scenes/cloth.toml | true; echo \"status=${{PIPESTATUS[0]}}\"",
            env!("CARGO_BIN_EXE_sprung")
        ))
        .current_dir(workspace())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("status=0") || text.contains("status=141"),
        "{text} {}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Starts a long run writing to `out`; waits until it holds the lock.
fn start_long_run(out: &Path) -> std::process::Child {
    let child = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args([
            "--quiet",
            "run",
            "scenes/cloth.toml",
            "--steps",
            "100000000",
            "--record-every",
            "20000",
        ])
        .args(["--out", out.to_str().unwrap()])
        .current_dir(workspace())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let lock = out.parent().unwrap().join(format!(
        ".{}.lock",
        out.file_name().unwrap().to_string_lossy()
    ));
    for _ in 0..200 {
        if lock.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // Into the stepping loop.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    child
}

#[test]
fn signals_stop_a_run_cleanly_and_a_second_writer_is_refused() {
    let base = tmp("signals");
    std::fs::create_dir_all(&base).unwrap();
    let out = base.join("run");
    // A stray temporary of a killed run, and an old output set with a file of the user's.
    std::fs::create_dir_all(base.join(".run.tmp-4000000")).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("energy.csv"), "old").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    for (sig, code) in [("-INT", 130), ("-TERM", 143)] {
        let child = start_long_run(&out);
        let o = sprung(&[
            "--quiet",
            "run",
            "scenes/cloth.toml",
            "--steps",
            "10",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("another sprung process (pid {})", child.id())),
            "{}",
            stderr(&o)
        );
        let k = Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(code), "{sig}: {}", stderr(&o));
        let s = summary_of(&out);
        assert_eq!(s["status"], "interrupted");
        assert_eq!(s["signal"], if code == 130 { "SIGINT" } else { "SIGTERM" });
        let steps = s["steps"].as_u64().unwrap();
        assert!(steps > 0 && steps < 100_000_000, "{steps}");
        // One consistent set: the frames of the npz, the csv and the summary agree, and
        // the last frame is the step reached.
        let frames = s["frames"].as_u64().unwrap() as usize;
        let arrays = npz_arrays(&out.join("trajectory.npz"));
        let t = arrays.iter().find(|a| a.0 == "t").unwrap();
        assert_eq!(t.2, vec![frames]);
        let csv = std::fs::read_to_string(out.join("energy.csv")).unwrap();
        assert_eq!(
            csv.lines().count(),
            frames + 1,
            "header + one row per frame"
        );
        let last_t = f64::from_le_bytes(t.3[t.3.len() - 8..].try_into().unwrap());
        let dt = s["dt"].as_f64().unwrap();
        assert!(
            (last_t - steps as f64 * dt).abs() < 1e-9,
            "{last_t} vs {steps} x {dt}"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("notes.txt")).unwrap(),
            "mine"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&base)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, vec!["run".to_string()], "no temporary, no lock left");
    let _ = std::fs::remove_dir_all(&base);
}
