//! `sprung lab`: the table, lab.json with every integrator asked for (and only those, in
//! that order) and its measured orders, lab.png, and the error for an unknown name.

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
    let d = std::env::temp_dir().join(format!("sprung-cli-lab-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn lab_writes_every_integrator_asked_for() {
    let out = tmp("osc");
    let o = out.to_string_lossy().into_owned();
    let asked = ["rk4", "symplectic_euler", "reversible_leapfrog", "euler"];
    let names = asked.join(",");
    let r = sprung(&[
        "lab",
        "scenes/oscillator.toml",
        "--integrators",
        &names,
        "--duration",
        "1",
        "--out",
        &o,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let table = String::from_utf8_lossy(&r.stdout);
    assert!(table.contains("errors against the closed form"), "{table}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("lab.json")).unwrap()).unwrap();
    let rows = json["integrators"].as_array().unwrap();
    let got: Vec<&str> = rows
        .iter()
        .map(|r| r["integrator"].as_str().unwrap())
        .collect();
    assert_eq!(got, asked);
    for row in rows {
        let (want, seen) = (
            row["expected_order"].as_f64().unwrap(),
            row["observed_order"].as_f64().unwrap(),
        );
        assert!((want - seen).abs() <= 0.3, "{row}");
        assert_eq!(row["errors"].as_array().unwrap().len(), 4);
    }
    // The reversible leapfrog comes back exactly; forward Euler does not.
    assert_eq!(rows[2]["reversibility_error"], 0.0);
    assert!(rows[3]["reversibility_error"].as_f64().unwrap() > 1e-4);
    // Symplectic Euler's limit is 2/ω = 1/π s (ω = 2π), within 5 %.
    let dt = rows[1]["stable_dt"].as_f64().unwrap();
    assert!((dt * std::f64::consts::PI - 1.0).abs() < 0.05, "{dt}");
    let png = std::fs::read(out.join("lab.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn an_unknown_integrator_is_named_with_the_allowed_ones() {
    let out = tmp("bad");
    let o = out.to_string_lossy().into_owned();
    let r = sprung(&[
        "lab",
        "scenes/oscillator.toml",
        "--integrators",
        "leapfrog,rk5",
        "--out",
        &o,
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&r.stderr),
        "error: --integrators: unknown integrator 'rk5'; expected one of: euler, symplectic_euler, leapfrog, velocity_verlet, verlet, rk4, boris, implicit_euler, xpbd, reversible_leapfrog\n"
    );
    assert!(!out.exists(), "nothing is written for a bad command line");
}
