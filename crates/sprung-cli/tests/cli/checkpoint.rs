//! `sprung run --checkpoint-every` and `--resume`: a run resumed from its checkpoint writes
//! the trajectory.npz and energy.csv of the run that never stopped, byte for byte; bad
//! checkpoints and bad flags are refused with exact messages.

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
    let d = std::env::temp_dir().join(format!("sprung-ckpt-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The tearing cloth for 0.7 s (its first tear is at t ≈ 0.54 s) with a checkpoint at the
/// first frame after t = 0.5 s.
const RUN: [&str; 6] = [
    "--quiet",
    "run",
    "scenes/tearing_cloth.toml",
    "--duration",
    "0.7",
    "--out",
];

#[test]
fn a_resumed_run_writes_the_uninterrupted_runs_trajectory_bit_for_bit() {
    let root = tmp("resume");
    let (plain, ckpt, resumed) = (root.join("plain"), root.join("ckpt"), root.join("resumed"));
    let o = sprung(&[&RUN[..], &[plain.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = sprung(
        &[
            &RUN[..],
            &[
                ckpt.to_str().unwrap(),
                "--checkpoint-every",
                "0.5",
                "--threads",
                "2",
            ],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let file = ckpt.join("checkpoints/latest.ckpt");
    assert!(file.is_file(), "no checkpoint written");
    // Writing checkpoints changes nothing.
    for f in ["trajectory.npz", "energy.csv"] {
        assert!(read(&plain.join(f)) == read(&ckpt.join(f)), "{f} differs");
    }
    // The run went on from t = 0.5115 s (step 1023), through the tear, to the end.
    let o = sprung(&[
        "--quiet",
        "--threads",
        "1",
        "run",
        "--resume",
        file.to_str().unwrap(),
        "--checkpoint-every",
        "0.1",
        "--out",
        resumed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["trajectory.npz", "energy.csv"] {
        assert!(
            read(&plain.join(f)) == read(&resumed.join(f)),
            "{f} of the resumed run differs from the uninterrupted run's"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&resumed.join("summary.json"))).unwrap();
    assert_eq!(summary["steps"], 1400);
    assert_eq!(summary["status"], "ok");
    // The resumed run wrote checkpoints at the new interval (t = 0.6 s): its folder has one.
    assert!(resumed.join("checkpoints/latest.ckpt").is_file());
    // Naming the scene checks it: the same scene goes on, another is refused.
    let again = root.join("again");
    let o = sprung(&[
        "--quiet",
        "run",
        "scenes/tearing_cloth.toml",
        "--resume",
        file.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(read(&plain.join("trajectory.npz")) == read(&again.join("trajectory.npz")));
    let o = sprung(&[
        "--quiet",
        "run",
        "scenes/pendulum.toml",
        "--resume",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        format!(
            "error: {}: the checkpoint was written for another scene: scenes/pendulum.toml differs from the scene file it was written for (scenes/tearing_cloth.toml)\n",
            file.display()
        )
    );
    bad_checkpoints(&root, &read(&file));
    let _ = std::fs::remove_dir_all(&root);
}

/// Another version, truncated, corrupted, not a checkpoint: each refused, exit status 1.
fn bad_checkpoints(root: &Path, good: &[u8]) {
    let resume = |bytes: &[u8], name: &str| -> String {
        let f = root.join(name);
        std::fs::write(&f, bytes).unwrap();
        let o = sprung(&["--quiet", "run", "--resume", f.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        stderr(&o).replace(&format!("{}", f.display()), name)
    };
    let mut other = good.to_vec();
    other[8..12].copy_from_slice(&7u32.to_le_bytes());
    assert_eq!(
        resume(&other, "v7.ckpt"),
        format!(
            "error: v7.ckpt: is a checkpoint of format version 7; this sprung ({}) reads version 1 only\n",
            env!("CARGO_PKG_VERSION")
        )
    );
    let half = &good[..good.len() / 2];
    let stored = u32::from_le_bytes(half[half.len() - 4..].try_into().unwrap());
    let computed = crc32fast_hash(&half[..half.len() - 4]);
    assert_eq!(
        resume(half, "cut.ckpt"),
        format!(
            "error: cut.ckpt: is truncated or corrupted: its checksum does not match (stored {stored:08x}, computed {computed:08x})\n"
        )
    );
    let mut flipped = good.to_vec();
    let k = flipped.len() / 3;
    flipped[k] ^= 0x10;
    let stored = u32::from_le_bytes(good[good.len() - 4..].try_into().unwrap());
    let computed = crc32fast_hash(&flipped[..flipped.len() - 4]);
    assert_eq!(
        resume(&flipped, "flip.ckpt"),
        format!(
            "error: flip.ckpt: is truncated or corrupted: its checksum does not match (stored {stored:08x}, computed {computed:08x})\n"
        )
    );
    assert_eq!(
        resume(b"name = \"pendulum\"\n", "scene.ckpt"),
        "error: scene.ckpt: is not a sprung checkpoint (it does not start with SPRUNGCK)\n"
    );
}

/// CRC-32 (IEEE), bit by bit: the checksum the file's last four bytes hold.
fn crc32fast_hash(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn bad_checkpoint_flags_are_refused() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["run", "scenes/pendulum.toml", "--checkpoint-every", "0"],
            "error: --checkpoint-every must be a positive number of seconds of simulated time, got 0\n",
        ),
        (
            &["run", "scenes/pendulum.toml", "--checkpoint-every", "-1"],
            "error: --checkpoint-every must be a positive number of seconds of simulated time, got -1\n",
        ),
        (
            &["run", "scenes/pendulum.toml", "--checkpoint-every", "nan"],
            "error: --checkpoint-every must be a positive number of seconds of simulated time, got NaN\n",
        ),
        (
            &["run", "--resume", "x.ckpt", "--dt", "0.1", "--force"],
            "error: --resume goes on with the settings the run was started with; --dt, --force cannot be given with it\n",
        ),
        (
            &["run", "--resume", "/nonexistent/x.ckpt"],
            "error: /nonexistent/x.ckpt: cannot read the checkpoint: No such file or directory (os error 2)\n",
        ),
    ];
    for (args, want) in cases {
        let o = sprung(&[&["--quiet"], args].concat());
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert_eq!(stderr(&o), want, "{args:?}");
    }
    // No scene and no checkpoint: clap's usage error.
    let o = sprung(&["--quiet", "run"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("the following required arguments were not provided"));
}

#[cfg(unix)]
#[test]
fn a_run_stopped_by_a_signal_leaves_a_checkpoint_that_goes_on_to_the_same_end() {
    let root = tmp("signal");
    let (plain, stopped, resumed) = (
        root.join("plain"),
        root.join("stopped"),
        root.join("resumed"),
    );
    let args = |out: &Path| {
        vec![
            "--quiet".to_string(),
            "run".into(),
            "scenes/tearing_cloth.toml".into(),
            "--duration".into(),
            "1.2".into(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let o = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(args(&plain))
        .current_dir(workspace())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let child = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(args(&stopped))
        .args(["--checkpoint-every", "0.05"])
        .current_dir(workspace())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let file = stopped.join("checkpoints/latest.ckpt");
    let start = std::time::Instant::now();
    while !file.exists() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SAFETY: sends SIGINT to the child this test started.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    if o.status.success() {
        // The run ended before the signal came (a very fast machine): nothing to resume.
        let _ = std::fs::remove_dir_all(&root);
        return;
    }
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            ": go on with `sprung run --resume {}`",
            file.display()
        )),
        "{}",
        stderr(&o)
    );
    let o = sprung(&[
        "--quiet",
        "run",
        "--resume",
        file.to_str().unwrap(),
        "--out",
        resumed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The same frames, and one more: the one recorded when the signal came.
    let lines = |d: &Path| -> Vec<String> {
        String::from_utf8(read(&d.join("energy.csv")))
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    };
    let (a, b) = (lines(&plain), lines(&resumed));
    if b.len() == a.len() {
        // The signal came between two frames' steps, at a frame: no extra frame.
        assert_eq!(a, b);
        let _ = std::fs::remove_dir_all(&root);
        return;
    }
    assert_eq!(b.len(), a.len() + 1);
    let extra = (0..a.len())
        .find(|&i| a[i] != b[i])
        .expect("one extra frame");
    assert_eq!(&b[..extra], &a[..extra]);
    assert_eq!(&b[extra + 1..], &a[extra..]);
    let _ = std::fs::remove_dir_all(&root);
}
