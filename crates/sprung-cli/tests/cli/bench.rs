//! `sprung bench` end to end: one JSON object per size with the figures the peers' harness
//! reads, counts that match the cloth, a sag that matches the discrete free fall, and clear
//! errors on bad options.

use std::process::{Command, Output};

fn sprung(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(args)
        .output()
        .expect("the sprung binary runs")
}

fn rows(out: &Output) -> Vec<serde_json::Value> {
    assert!(
        out.status.success(),
        "sprung bench failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone())
        .expect("utf-8")
        .lines()
        .map(|l| serde_json::from_str(l).expect("each line is a JSON object"))
        .collect()
}

#[test]
fn json_rows_count_the_cloth_and_its_free_fall() {
    let steps = 10u64;
    for precision in ["f32", "f64"] {
        let out = sprung(&[
            "--threads",
            "2",
            "bench",
            "cloth",
            "--n",
            "16,24",
            "--steps",
            &steps.to_string(),
            "--precision",
            precision,
            "--no-stream",
            "--json",
        ]);
        let rows = rows(&out);
        assert_eq!(rows.len(), 2);
        for (r, n) in rows.iter().zip([16u64, 24]) {
            assert_eq!(r["engine"], "sprung");
            assert_eq!(r["n"], n);
            assert_eq!(r["particles"], n * n);
            // Structural, shear and bending springs of an n × n grid.
            let springs = 2 * n * (n - 1) + 2 * (n - 1) * (n - 1) + 2 * n * (n - 2);
            assert_eq!(r["springs"], springs);
            assert_eq!(r["steps"], steps);
            assert_eq!(r["threads"], 2);
            assert_eq!(r["precision"], precision);
            assert_eq!(r["fused"], true);
            let ms = r["ms_per_step"].as_f64().unwrap();
            let ns = r["ns_per_particle_step"].as_f64().unwrap();
            assert!(ms > 0.0);
            assert!((ns - ms * 1e6 / (n * n) as f64).abs() <= 1e-9 * ns);
            // The free corners are far from the pins: after 10 steps (1/60 s) no wave along
            // the springs has reached them, so they fall freely. Symplectic Euler's discrete
            // free fall: v_k = k·g·dt, y_N = −g·dt²·N(N + 1)/2.
            let dt = 1.0 / 600.0;
            let free = 9.81 * dt * dt * (steps * (steps + 1)) as f64 / 2.0;
            let sag = r["sag_m"].as_f64().unwrap();
            assert!(
                (sag - free).abs() <= 1e-5 * free,
                "{precision} n={n}: sag {sag} vs free fall {free}"
            );
            let bytes = r["bytes_per_step"].as_f64().unwrap();
            let word = if precision == "f32" { 4.0 } else { 8.0 };
            let expect = (n * n) as f64 * 13.0 * word + springs as f64 * (8.0 + 3.0 * word);
            assert_eq!(bytes, expect);
        }
    }
}

#[test]
fn every_simd_level_gives_the_same_sag_bits() {
    // A cloth of two chunks (segments, gathered and crossing springs), in f32 and f64, at
    // each level, long enough (400 steps) for the waves from the pins to reach the free
    // corners, whose sag then depends on every spring sum; SPRUNG_SIMD never goes wider than
    // the CPU, which the row reports.
    let run = |level: &str, precision: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_sprung"))
            .env("SPRUNG_SIMD", level)
            .args([
                "bench",
                "cloth",
                "--n",
                "100",
                "--steps",
                "400",
                "--precision",
                precision,
                "--no-stream",
                "--json",
            ])
            .output()
            .expect("the sprung binary runs");
        rows(&out).remove(0)
    };
    for precision in ["f32", "f64"] {
        let portable = run("portable", precision);
        assert_eq!(portable["simd"], "portable");
        for level in ["avx2", "avx512"] {
            let r = run(level, precision);
            let got = r["simd"].as_str().unwrap().to_string();
            assert!(
                ["portable", "avx2", "avx512"].contains(&got.as_str()),
                "{got}"
            );
            assert_eq!(
                r["sag_m"], portable["sag_m"],
                "{precision} {level} (ran as {got})"
            );
        }
    }
}

#[test]
fn generic_step_gives_the_same_sag() {
    let args = [
        "bench",
        "cloth",
        "--n",
        "20",
        "--steps",
        "40",
        "--no-stream",
        "--json",
    ];
    let fused = rows(&sprung(&args));
    let mut g = args.to_vec();
    g.push("--generic");
    let generic = rows(&sprung(&g));
    assert_eq!(generic[0]["fused"], false);
    assert_eq!(fused[0]["sag_m"], generic[0]["sag_m"]);
}

#[test]
fn bad_options_are_named() {
    let err = |args: &[&str]| {
        let out = sprung(args);
        assert!(!out.status.success(), "{args:?} should fail");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    assert!(
        err(&["bench", "cloth", "--n", "2"]).contains("--n: every grid size must be at least 3")
    );
    assert!(
        err(&["bench", "cloth", "--precision", "f16"])
            .contains("invalid value 'f16' for '--precision <PRECISION>': unknown precision 'f16'; expected one of: f32, f64")
    );
    assert!(err(&["bench", "rope"]).contains("unknown benchmark scene \"rope\""));
    assert!(err(&["bench", "cloth", "--steps", "1"]).contains("--steps must be at least 2"));
    assert!(err(&["bench", "cloth", "--integrator", "midpoint"]).contains("midpoint"));
}
