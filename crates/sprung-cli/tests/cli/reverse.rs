//! `sprung run --reverse-at T`: the velocities flip at T and the run goes back as many steps;
//! under `reversible_leapfrog` it ends on its start state bit for bit (physics.md §2.13),
//! for any thread count; the float leapfrog's distance from the start is reported, nonzero.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sprung(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(args)
        .output()
        .expect("the sprung binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-cli-reverse-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An 8 × 8 cloth pinned at two corners under gravity, no damping anywhere.
const CLOTH: &str = r#"
name = "undamped_cloth"
[simulation]
integrator = "reversible_leapfrog"
dt = 0.001
duration = 1.0
record_every = 100
precision = "f64"
[[cloths]]
name = "cloth"
origin = [-0.2, 1.0, -0.1]
plane = "xz"
width = 8
height = 8
spacing = 0.05
particle_mass = 0.01
structural = { stiffness = 50.0 }
shear = { stiffness = 10.0 }
bending = { stiffness = 1.0 }
pins = [[0, 0], [7, 0]]
[[forces]]
type = "gravity"
"#;

fn scene(dir: &Path, text: &str) -> String {
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

fn reversal(out: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    v["reversal"].clone()
}

fn run(scene: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", scene, "--reverse-at", "1.5", "--out"];
    let o = out.to_string_lossy().into_owned();
    args.push(&o);
    args.extend_from_slice(extra);
    let r = sprung(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    r
}

#[test]
fn reversible_leapfrog_comes_back_bit_for_bit_on_1_and_2_threads() {
    let d = tmp("exact");
    let s = scene(&d, CLOTH);
    let (a, b) = (d.join("one"), d.join("two"));
    let out = run(&s, &a, &["--threads", "1"]);
    run(&s, &b, &["--threads", "2"]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("back to start        0.000e0 m, velocity 0.000e0 m/s after 1500 steps forward and 1500 back (bit for bit)"),
        "{table}"
    );
    for dir in [&a, &b] {
        let r = reversal(dir);
        assert_eq!(r["bit_identical"], true, "{r}");
        assert_eq!(r["position_error"], 0.0);
        assert_eq!(r["velocity_error"], 0.0);
        assert_eq!(r["at_step"], 1500);
        assert_eq!(r["steps_back"], 1500);
    }
    let npz = |p: &Path| std::fs::read(p.join("trajectory.npz")).unwrap();
    assert_eq!(
        npz(&a),
        npz(&b),
        "the recordings differ between 1 and 2 threads"
    );
}

#[test]
fn the_float_leapfrog_reports_its_distance_from_the_start() {
    let d = tmp("float");
    let s = scene(&d, CLOTH);
    run(&s, &d.join("out"), &["--integrator", "leapfrog"]);
    let r = reversal(&d.join("out"));
    assert_eq!(r["bit_identical"], false, "{r}");
    let e = r["position_error"].as_f64().unwrap();
    assert!(e > 0.0, "{r}");
}

#[test]
fn bad_reversals_are_named() {
    let d = tmp("bad");
    let s = scene(&d, CLOTH);
    let o = d.join("out").to_string_lossy().into_owned();
    let err = |args: &[&str]| {
        let r = sprung(args);
        assert_eq!(r.status.code(), Some(1), "{args:?}");
        String::from_utf8_lossy(&r.stderr).into_owned()
    };
    assert_eq!(
        err(&["run", &s, "--reverse-at", "-1", "--out", &o]),
        "error: --reverse-at must be a positive time in seconds, got -1\n"
    );
    assert_eq!(
        err(&["run", &s, "--reverse-at", "0.0015", "--out", &o]),
        "error: --reverse-at 0.0015 s is not a whole number of steps of dt = 0.001 s (the nearest are 0.001 s and 0.002 s)\n"
    );
    // Damping depends on velocity: refused, naming it.
    let damped = scene(
        &d,
        &CLOTH.replace(
            "structural = { stiffness = 50.0 }",
            "structural = { stiffness = 50.0, damping = 0.1 }",
        ),
    );
    let e = err(&["run", &damped, "--reverse-at", "1", "--out", &o]);
    assert!(
        e.starts_with("error: reversible_leapfrog: spring 0 has damping 0.1 N·s/m, which depends on velocity, so reversing time does not retrace the run; allowed are"),
        "{e}"
    );
}
