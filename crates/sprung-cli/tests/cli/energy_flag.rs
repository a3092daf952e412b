//! `--energy on|off` (sprung run, sprung bench cloth) and the scene's `[simulation] energy`:
//! the energy account on or off, the same trajectory either way, and a clear error for
//! any other value.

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
    let d = std::env::temp_dir().join(format!("sprung-energy-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The last value of the `dissipated` column of energy.csv.
fn last_dissipated(dir: &Path) -> f64 {
    let csv = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "dissipated").unwrap();
    let last = lines.last().unwrap();
    last.split(',').nth(col).unwrap().parse().unwrap()
}

#[test]
fn run_with_energy_off_writes_the_same_trajectory_and_books_nothing() {
    let run = |energy: &str| {
        let out = tmp(energy);
        let o = sprung(&[
            "-q",
            "run",
            "scenes/cloth.toml",
            "--steps",
            "40",
            "--record-every",
            "20",
            "--energy",
            energy,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (on, off) = (run("on"), run("off"));
    let npz = |d: &Path| std::fs::read(d.join("trajectory.npz")).unwrap();
    assert!(
        npz(&on) == npz(&off),
        "the books change no position or velocity"
    );
    // scenes/cloth.toml has spring and velocity damping: on, they are booked.
    assert!(last_dissipated(&on) > 0.0);
    assert_eq!(last_dissipated(&off), 0.0);
    let bad = sprung(&["run", "scenes/cloth.toml", "--energy", "maybe"]);
    assert_eq!(bad.status.code(), Some(1));
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(
        msg.contains("--energy: unknown value 'maybe'; expected one of: on, off"),
        "{msg}"
    );
}

#[test]
fn bench_reports_the_energy_setting_and_steps_the_same_cloth() {
    let row = |energy: &str| {
        let o = sprung(&[
            "bench",
            "cloth",
            "--n",
            "16",
            "--steps",
            "20",
            "--no-stream",
            "--json",
            "--energy",
            energy,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let line = String::from_utf8(o.stdout).unwrap();
        serde_json::from_str::<serde_json::Value>(line.lines().next().unwrap()).unwrap()
    };
    let (on, off) = (row("on"), row("off"));
    assert_eq!(on["energy"], true);
    assert_eq!(off["energy"], false);
    assert_eq!(on["sag_m"], off["sag_m"], "the same cloth, bit for bit");
    let bad = sprung(&["bench", "cloth", "--energy", "yes"]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--energy: unknown value 'yes'"));
}
