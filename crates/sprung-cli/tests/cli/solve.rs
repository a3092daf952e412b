//! `sprung solve`: the table, summary.json, rest_positions.npz and rest.png as one set; the
//! closed form of a hanging mass; Newton's refusal of colliders; the errors and exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sprung(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(args)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
        .output()
        .expect("the sprung binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-cli-solve-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// A 0.3 kg mass on a spring of 40 N/m (rest 1 m) from a pin, starting sideways; `pinned`
/// false leaves nothing holding it.
fn hanging_scene(dir: &Path, pinned: bool) -> String {
    let pin = if pinned { "\npinned = true" } else { "" };
    let text = format!(
        "name = \"hanging\"\n[simulation]\nintegrator = \"leapfrog\"\ndt = 0.001\nsteps = 10\nrecord_every = 1\n\
         [[particles]]\nx = [0, 0, 0]\nmass = 0.3{pin}\n\
         [[particles]]\nx = [0.7, 0.1, 0]\nmass = 0.3\n\
         [[springs]]\na = 0\nb = 1\nstiffness = 40.0\nrest_length = 1.0\n\
         [[forces]]\ntype = \"gravity\"\n"
    );
    let path = dir.join("hanging.toml");
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn a_hanging_mass_rests_at_mg_over_k_by_both_methods() {
    let dir = tmp("hanging");
    let scene = hanging_scene(&dir, true);
    let out = dir.join("out");
    let o = out.to_string_lossy().into_owned();
    let r = sprung(&["solve", &scene, "--tol", "1e-9", "--out", &o]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let table = String::from_utf8_lossy(&r.stdout);
    assert!(
        table.starts_with("solve: hanging — rest state, tolerance 1e-9 N"),
        "{table}"
    );
    let json = summary(&out);
    let rows = json["methods"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(names, ["newton", "damped"]);
    // At rest e = mg/k below the pin: U = ½k·e² − m·g·(ℓ + e) = −m·g·ℓ − (m·g)²/(2k).
    let (m, g, k) = (0.3, 9.81, 40.0);
    let u = -m * g - (m * g) * (m * g) / (2.0 * k);
    for row in rows {
        assert_eq!(row["converged"], true, "{row}");
        assert!(row["residual"].as_f64().unwrap() <= 1e-9, "{row}");
        let got = row["potential_energy"].as_f64().unwrap();
        assert!((got - u).abs() <= 1e-9, "{row}: {got} against {u}");
    }
    assert!(json["max_difference"].as_f64().unwrap() < 1e-9, "{json}");
    for f in ["summary.json", "rest_positions.npz", "rest.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn the_hanging_rope_and_the_frictionless_jelly_agree_and_friction_is_not_compared() {
    let dir = tmp("rope");
    let out = dir.join("rope");
    let o = out.to_string_lossy().into_owned();
    let r = sprung(&["solve", "scenes/hanging_rope.toml", "--out", &o]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let json = summary(&out);
    assert_eq!(json["converged"], true);
    assert!(json["max_difference"].as_f64().unwrap() < 1e-3, "{json}");
    let newton = &json["methods"][0];
    assert!(newton["iterations"].as_u64().unwrap() <= 50, "{newton}");

    // The jelly on a frictionless ground: one rest state, which both methods find.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("scenes/jelly.toml")).unwrap();
    assert!(text.contains("friction = 0.6"));
    let scene = dir.join("jelly0.toml");
    std::fs::write(&scene, text.replace("friction = 0.6", "friction = 0.0")).unwrap();
    let out = dir.join("jelly0");
    let o = out.to_string_lossy().into_owned();
    let r = sprung(&["solve", &scene.to_string_lossy(), "--out", &o]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let json = summary(&out);
    assert_eq!(json["methods"][0]["method"], "newton");
    assert_eq!(json["methods"][1]["method"], "damped");
    assert_eq!(json["converged"], true);
    assert!(json["held_by_friction"].is_null(), "{json}");
    // A residual of 1e-6 N on springs of 80 N/m and up moves no particle by 1e-6 m.
    assert!(json["max_difference"].as_f64().unwrap() < 1e-6, "{json}");
    let newton = &json["methods"][0];
    assert!(newton["iterations"].as_u64().unwrap() <= 30, "{newton}");

    // With its friction of 0.6, damping stops where friction holds it, and Newton finds
    // the frictionless rest state: converged, but not compared.
    let out = dir.join("jelly");
    let o = out.to_string_lossy().into_owned();
    let r = sprung(&["solve", "scenes/jelly.toml", "--out", &o]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let json = summary(&out);
    assert_eq!(json["converged"], true);
    assert!(json["max_difference"].is_null(), "{json}");
    assert_eq!(json["held_by_friction"]["method"], "damped");
    let f = json["held_by_friction"]["frictionless_residual"]
        .as_f64()
        .unwrap();
    assert!(f > 1e-6, "{json}");
    assert_eq!(
        json["methods"][1]["frictionless_residual"].as_f64(),
        Some(f)
    );
    let table = String::from_utf8_lossy(&r.stdout);
    let line = format!(
        "  not compared: friction holds the damped rest state (without friction its residual is {f:.3e} N), and Newton finds the frictionless one"
    );
    assert!(table.contains(&line), "{table}");
}

#[test]
fn no_rest_state_bad_options_and_a_cap_are_errors() {
    let dir = tmp("errors");
    let out = dir.join("out");
    let o = out.to_string_lossy().into_owned();
    let falling = hanging_scene(&dir, false);
    let r = sprung(&["solve", &falling, "--out", &o]);
    assert_eq!(r.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&r.stderr),
        "error: solve: the scene has no pinned particle and no collider: a net force of 5.8860 N pulls it (gravity?), so it falls forever and has no rest state; pin a particle or add a collider\n"
    );
    assert!(!out.join("summary.json").exists());

    let scene = hanging_scene(&dir, true);
    for (args, message) in [
        (
            vec!["--method", "gradient"],
            "error: --method: unknown method 'gradient'; expected one of: damped, newton, both\n",
        ),
        (
            vec!["--tol", "0"],
            "error: --tol: must be a finite force in newtons > 0, got 0\n",
        ),
        (
            vec!["--tol", "-1"],
            "error: --tol: must be a finite force in newtons > 0, got -1\n",
        ),
        (
            vec!["--max-iterations", "0"],
            "error: --max-iterations: must be at least 1, got 0\n",
        ),
    ] {
        let mut all = vec!["solve", scene.as_str(), "--out", o.as_str()];
        all.extend(args);
        let r = sprung(&all);
        assert_eq!(r.status.code(), Some(1), "{all:?}");
        assert_eq!(String::from_utf8_lossy(&r.stderr), message);
    }

    // A cap too small: the set is written (saying so) and the exit status is 2.
    let r = sprung(&[
        "solve",
        &scene,
        "--method",
        "newton",
        "--tol",
        "1e-12",
        "--max-iterations",
        "1",
        "--out",
        &o,
    ]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.starts_with("error: newton: did not converge in 1 iterations: the residual reached "),
        "{err}"
    );
    assert!(
        err.ends_with("above the tolerance 1e-12 N; raise --max-iterations or the tolerance\n"),
        "{err}"
    );
    let json = summary(&out);
    assert_eq!(json["converged"], false);
}
