//! `sprung compare` across an explicit, the implicit and the XPBD solver on one stiff
//! scene: the explicit one is refused by the stability check and shown as refused (with
//! the check's reason, exit status 2), the other two run to the end with energy books that
//! balance, and the picture is written.

use std::path::Path;
use std::process::Command;

#[test]
fn compare_shows_a_refused_explicit_integrator_and_runs_the_stiff_ones() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = std::env::temp_dir().join(format!("sprung-cli-compare-stiff-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args([
            "--quiet",
            "compare",
            "scenes/stiff_springs.toml",
            "--integrators",
            "symplectic_euler,implicit_euler,xpbd",
            "--duration",
            "0.5",
            "--out",
            dir.to_str().unwrap(),
        ])
        .current_dir(&root)
        .output()
        .expect("the sprung binary runs");
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{out}\n{err}");
    let row = |name: &str| -> Vec<String> {
        out.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row {name} in {out}"))
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    assert_eq!(row("symplectic_euler").last().unwrap(), "refused", "{out}");
    assert!(
        err.contains("refused: symplectic_euler: ")
            && err.contains("symplectic_euler blows up at ω·dt >= 2"),
        "{err}"
    );
    for name in ["implicit_euler", "xpbd"] {
        let r = row(name);
        assert_eq!(r.last().unwrap(), "ok", "{out}");
        // Both solvers dissipate, and both book what they remove: total + dissipated
        // stays where it started (drift and largest error relative to the energy scale).
        let drift: f64 = r[1].parse().unwrap();
        let max_error: f64 = r[2].parse().unwrap();
        assert!(drift.abs() < 1e-9 && max_error < 1e-9, "{name}: {out}");
    }
    assert!(dir.join("compare.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// compare.png is part of an output set: an `--out` that cannot be a folder is refused
/// before any integrator runs, a set left by an earlier run keeps its files, and no
/// temporary folder or lock stays behind.
#[test]
fn compare_writes_its_picture_as_an_output_set() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let base = std::env::temp_dir().join(format!("sprung-cli-compare-set-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let file = base.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let compare = |out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_sprung"))
            .args([
                "--quiet",
                "compare",
                "scenes/oscillator.toml",
                "--integrators",
                "leapfrog,rk4",
                "--duration",
                "0.5",
                "--out",
                out.to_str().unwrap(),
            ])
            .current_dir(&root)
            .output()
            .expect("the sprung binary runs")
    };
    let o = compare(&file);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{out}\n{err}");
    assert!(
        err.contains(&format!(
            "--out {}: exists and is not a folder",
            file.display()
        )),
        "{err}"
    );
    assert!(!out.contains("leapfrog"), "nothing ran: {out}");
    let dir = base.join("set");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("earlier.txt"), "kept").unwrap();
    let o = compare(&dir);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let png = std::fs::read(dir.join("compare.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert_eq!(
        std::fs::read_to_string(dir.join("earlier.txt")).unwrap(),
        "kept"
    );
    let left: Vec<String> = std::fs::read_dir(&base)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "temporaries or locks left: {left:?}");
    let _ = std::fs::remove_dir_all(&base);
}
